"""The one exception base of pa10_lab and its cases."""
from __future__ import annotations


class LabError(ValueError):
    """The lab cannot run what was asked; the message names the argument and the problem."""


class ExperimentError(LabError):
    """A configuration that names something that does not exist, or an impossible value (also a
    campaign that cannot be run: no Dask, an unreachable scheduler)."""
