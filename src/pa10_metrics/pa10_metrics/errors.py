"""The one exception base of pa10_metrics and its cases."""
from __future__ import annotations


class MetricsError(ValueError):
    """Bad input to a metric: the message names the argument and what is wrong."""


class AnalysisError(MetricsError):
    """A run cannot be analysed; the message names the run (bag) and the problem."""
