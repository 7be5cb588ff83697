"""The one exception family of pa10_fidelity: every refusal is a FidelityError (a ValueError)."""
from __future__ import annotations


class FidelityError(ValueError):
    """Base of every pa10_fidelity refusal; the message names what is wrong and where."""


class UnknownNameError(FidelityError):
    """A table, controller, joint, platform, arm or split name that does not exist (valid ones listed)."""


class ResultsFileError(FidelityError):
    """A campaign results file that is corrupt, incomplete or holds a non-finite / non-positive number."""


class DataFileError(FidelityError):
    """The packaged real-arm data file is missing or does not have the expected layout."""
