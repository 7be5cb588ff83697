"""The one exception base of pa10_dynamics."""


class DynamicsError(ValueError):
    """Any bad input to pa10_dynamics: wrong shape, NaN/Inf, inconsistent parameters."""


class ParameterError(DynamicsError):
    """A parameter or friction-table file, or an override, that fails its checks."""
