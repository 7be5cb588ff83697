"""The one exception base of pa10_controllers."""


class ControllerError(ValueError):
    """Bad controller name, parameter or input (wrong shape, NaN/Inf, out of range).

    The message names the argument that was wrong and, for unknown names, lists the valid ones.
    """
