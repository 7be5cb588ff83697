"""Results as the thesis shows them: tables (Appendices E/F), plots, model evaluation (sections
5.2.1, 7.4) and the reproduction report (pure Python, never imports rclpy).

    from pa10_analysis.tables import analyze_bags, rows_to_csv, rows_to_markdown
    from pa10_analysis.plots import plot_all, plot_bars            # matplotlib (Agg)
    from pa10_analysis.model_eval import evaluate_models
    from pa10_analysis.report import write_report
"""
from .errors import ModelEvalError, PlotError, ReportError, ResultsError

__all__ = ["ModelEvalError", "PlotError", "ReportError", "ResultsError"]
