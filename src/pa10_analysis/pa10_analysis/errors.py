"""The one exception base of pa10_analysis and its cases."""
from __future__ import annotations


class ResultsError(ValueError):
    """Results that cannot be tabled, plotted, evaluated or reported; the message says why."""


class PlotError(ResultsError):
    """A plot that cannot be drawn (an unknown metric, ...)."""


class ModelEvalError(ResultsError):
    """A model evaluation that names something that does not exist, or bad run data."""


class ReportError(ResultsError):
    """A report that cannot be made: bad arguments, or a results set without what a claim needs."""
