"""The thesis' metrics and the one run type (pure Python, never imports rclpy).

    from pa10_metrics import metrics                    # wmise (eq. 5.22), wmcnr (eq. 5.23), filters
    from pa10_metrics.run import RunData, analyze_run   # one run as arrays -> ResultRow per joint
    from pa10_metrics.run import run_data_from_bag, write_run_bag

The numbers of section 5.2 are in `data/metrics.yaml` (`metrics.settings()`).
"""
from .errors import AnalysisError, MetricsError

__all__ = ["AnalysisError", "MetricsError"]
