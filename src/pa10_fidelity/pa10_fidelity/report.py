"""Markdown and CSV of a FidelityReport (the figures `pa10 fidelity` prints and writes)."""
from __future__ import annotations

import csv
import io
from pathlib import Path

from .compare import BASE_JOINTS, FAMILY_RULES, SPLITS, CellComparison, FidelityReport, Figures, Summary
from .errors import UnknownNameError
from .real_arm import JOINTS

SPLIT_TITLES = {"train": "training (E.1-E.6: zero, sin_r2p0, sin_r0p2)",
                "heldout": "held-out (E.7-E.14: sin_r1p2_pi2, sin2_s20, sin2_s20_2, sea_all_2)",
                "all": "all tables (E.1-E.14)"}


def _f(value: float | None, fmt: str = "{:.2f}") -> str:
    return "n/a" if value is None else fmt.format(value)


def _pct(value: float | None) -> str:
    return "n/a" if value is None else f"{100.0 * value:.0f} %"


def _splits(split: str) -> tuple[str, ...]:
    if split not in SPLITS:
        raise UnknownNameError(f"unknown split {split!r}; valid: {', '.join(SPLITS)}")
    return ("train", "heldout", "all") if split == "all" else (split,)


def figures_cells(f: Figures) -> list[str]:
    """A Figures' table cells as `pa10 fidelity` prints them: cells, missing, median factor,
    within 2x, within 3x, bias (also the torque section's, pa10_fidelity.torque)."""
    return [str(f.cells), str(f.missing), _f(f.median_factor), _pct(f.within_2x), _pct(f.within_3x),
            _f(f.bias, "{:+.2f}")]


def to_markdown(report: FidelityReport, split: str = "all") -> str:
    """The report: summary per split, per-table figures, bias per joint / family / gravity source."""
    splits = _splits(split)
    out = [f"# Fidelity: {report.source} against the real arm (Appendix E, angle WMISE)\n",
           "Cell by cell, r = log10(sim / real). Median factor = 10^median|r|; bias = median r "
           "(negative: the simulation tracks better than the real arm); Spearman of the controller "
           "rankings per table, of the sums over all joints and over S1+S2+E1 (mean over tables). "
           f"Left out: {', '.join(report.excluded) or 'nothing'}.\n"]
    missing = report.summary(split).figures.missing
    if report.missing:
        out.append(f"**{len(report.missing)} Appendix E cells are missing from the results** "
                   f"({missing} in the splits shown); they are not in any statistic (see the "
                   "`missing` column).\n")
    if report.unmatched_rows:
        out.append(f"{report.unmatched_rows} result rows have no Appendix E cell "
                   f"({len(report.unmatched_runs)} runs: other platforms, arms or controllers).\n")
    out += ["## Summary\n", "| split | tables | cells | missing | median factor | within 2x | within 3x | "
            "bias | Spearman (sum) | Spearman (S1+S2+E1) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for s in splits:
        m = report.summary(s)
        out.append(f"| {SPLIT_TITLES[s]} | {len(m.tables)} | " + " | ".join(figures_cells(m.figures))
                   + f" | {_f(m.mean_spearman_sum)} | {_f(m.mean_spearman_base)} |")
    out += ["\n## Per table\n", "| table | platform | arm | split | cells | missing | median factor | "
            "within 2x | within 3x | bias | Spearman (sum) | Spearman (S1+S2+E1) |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for t in report.tables_of(split):
        out.append(f"| {t.table} | {t.platform} | {t.arm} | {t.split} | " + " | ".join(figures_cells(t.figures))
                   + f" | {_f(t.spearman_sum)} | {_f(t.spearman_base)} |")
    for title, attr, names in (("joint", "bias_per_joint", JOINTS), ("family", "bias_per_family", None),
                               ("gravity source", "bias_per_gravity", None)):
        columns = list(names or dict.fromkeys(k for s in splits for k in getattr(report.summary(s), attr)))
        out += [f"\n## Bias (median log10 sim/real) per {title}\n",
                "| split | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
        for s in splits:
            values = getattr(report.summary(s), attr)
            out.append(f"| {s} | " + " | ".join(_f(values.get(c), "{:+.2f}") for c in columns) + " |")
    out += ["\nFamilies (pa10_controllers' registry: feedback x feed-forward model):\n"]
    out += [f"- {name}: {rule}" for name, rule in FAMILY_RULES.items()]
    out.append(f"\nBase joints of the second ranking: {'+'.join(BASE_JOINTS)}.")
    return "\n".join(out) + "\n"


def cells_csv(cells: tuple[CellComparison, ...]) -> str:
    """One row per compared cell."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["table", "platform", "arm", "split", "controller", "family", "gravity", "joint",
                "real_wmise", "sim_wmise", "log10_ratio"])
    for c in cells:
        w.writerow([c.table, c.platform, c.arm, c.split, c.controller, c.family, c.gravity, c.joint,
                    f"{c.real:.3e}", f"{c.sim:.6e}", f"{c.log_ratio:+.4f}"])
    return buf.getvalue()


def tables_csv(report: FidelityReport, split: str = "all") -> str:
    """One row per Appendix E table, then one per split summary (table = the split's name)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["table", "platform", "arm", "split", "cells", "missing", "median_factor", "within_2x",
                "within_3x", "bias", "spearman_sum", "spearman_base"])

    def num(v: float | None) -> str:
        return "" if v is None else f"{v:.6g}"

    for t in report.tables_of(split):
        f = t.figures
        w.writerow([t.table, t.platform, t.arm, t.split, f.cells, f.missing, num(f.median_factor),
                    num(f.within_2x), num(f.within_3x), num(f.bias), num(t.spearman_sum), num(t.spearman_base)])
    for s in _splits(split):
        m: Summary = report.summary(s)
        f = m.figures
        w.writerow([s, "", "", s, f.cells, f.missing, num(f.median_factor), num(f.within_2x), num(f.within_3x),
                    num(f.bias), num(m.mean_spearman_sum), num(m.mean_spearman_base)])
    return buf.getvalue()


def missing_csv(report: FidelityReport, split: str = "all") -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["table", "platform", "arm", "split", "controller", "joint"])
    for m in report.missing:
        if split == "all" or m.split == split:
            w.writerow([m.table, m.platform, m.arm, m.split, m.controller, m.joint])
    return buf.getvalue()


def write_report(report: FidelityReport, out_dir: str | Path, split: str = "all") -> list[Path]:
    """DIR/fidelity.md, fidelity_tables.csv, fidelity_cells.csv, fidelity_missing.csv (when any)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {"fidelity.md": to_markdown(report, split), "fidelity_tables.csv": tables_csv(report, split),
             "fidelity_cells.csv": cells_csv(report.cells_of(split))}
    if report.missing:
        files["fidelity_missing.csv"] = missing_csv(report, split)
    paths = []
    for name, text in files.items():
        (out / name).write_text(text)
        paths.append(out / name)
    return paths
