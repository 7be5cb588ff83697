"""The lab in one process (pure Python, never imports rclpy): ExperimentConfig, the one lockstep
cycle of docs/ARCHITECTURE.md on the very library objects the nodes wrap, the platform tape and
campaigns.

    from pa10_lab.lab import ExperimentConfig, run_in_process, platform_side
    from pa10_lab.config import ExperimentConfig        # the configuration alone (light: pa10 experiment)
    from pa10_lab.campaign import make_matrix, run_campaign, rows_of
"""
from .errors import ExperimentError, LabError

__all__ = ["ExperimentError", "LabError"]
