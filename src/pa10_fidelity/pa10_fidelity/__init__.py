"""The real PA10-6CE's measurements (Wronka 2010) as data, and a campaign's comparison with them.

    from pa10_fidelity import load_real_arm, read_results, compare
    report = compare(read_results("results/results.csv"))
    report.summary("heldout").median_factor

Pure library (never imports rclpy); matplotlib only inside `plot`. The `pa10 fidelity` verb is
pa10_fidelity.cli.register.
"""
from .compare import (
    FAMILIES,
    CellComparison,
    FidelityReport,
    Summary,
    TableStats,
    compare,
    family_of,
)
from .errors import DataFileError, FidelityError, ResultsFileError, UnknownNameError
from .real_arm import JOINTS, Cell, Erratum, RealArmData, Table
from .real_arm import load as load_real_arm
from .results import SimCell, SimResults, parse_results, read_results, results_from_rows

__all__ = [
    "FAMILIES",
    "JOINTS",
    "Cell",
    "CellComparison",
    "DataFileError",
    "Erratum",
    "FidelityError",
    "FidelityReport",
    "RealArmData",
    "ResultsFileError",
    "SimCell",
    "SimResults",
    "Summary",
    "Table",
    "TableStats",
    "UnknownNameError",
    "compare",
    "family_of",
    "load_real_arm",
    "parse_results",
    "read_results",
    "results_from_rows",
]
