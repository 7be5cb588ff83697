"""Before/after fidelity tables of issue 12 (bench/results/fidelity_calibration.md), as Markdown.

    python src/pa10_fidelity/tools/fidelity_before_after.py \
        uncalibrated:before/results.csv:before/results.csv calibrated:after_train/:after_heldout/

Each argument is LABEL:TRAIN:HELDOUT, two campaign results (files or directories; one file may
hold both splits): the training figures are taken from TRAIN, the held-out ones from HELDOUT.
Prints the summary per split, the bias per joint and per family, and the figures per table.
"""
from __future__ import annotations

import sys

from pa10_fidelity import FidelityReport, compare, read_results
from pa10_fidelity.compare import FAMILIES, Summary, TableStats
from pa10_fidelity.real_arm import JOINTS


def _line(name: str, s: Summary) -> str:
    f = s.figures
    assert f.median_factor is not None and f.within_2x is not None and f.within_3x is not None and f.bias is not None
    return (f"| {name} | {f.cells} | {f.missing} | {f.median_factor:.2f} | {100 * f.within_2x:.0f} % | "
            f"{100 * f.within_3x:.0f} % | {f.bias:+.2f} | {s.mean_spearman_base or float('nan'):.2f} | "
            f"{s.mean_spearman_sum or float('nan'):.2f} |")


def _signed(value: float | None) -> str:
    return "n/a" if value is None else f"{value:+.2f}"


def main(argv: list[str]) -> int:
    plants: dict[str, tuple[FidelityReport, FidelityReport]] = {}
    for argument in argv:
        label, train, heldout = argument.split(":")
        plants[label] = (compare(read_results(train)), compare(read_results(heldout)))
    out = ["| plant, split | cells | missing | median factor | within 2x | within 3x | bias | "
           "mean Spearman S1+S2+E1 | mean Spearman all joints |", "|---|---|---|---|---|---|---|---|---|"]
    for label, (train, heldout) in plants.items():
        out.append(_line(f"{label}, training E.1-E.6", train.summary("train")))
        out.append(_line(f"{label}, held-out E.7-E.14", heldout.summary("heldout")))
    out += ["", "| plant, split | " + " | ".join(JOINTS) + " |", "|---|" + "---|" * len(JOINTS)]
    families = [f for f in FAMILIES if f not in ("PA10_vel", "grv PD")]
    family_rows = ["", "| plant, split | " + " | ".join(families) + " |", "|---|" + "---|" * len(families)]
    for label, (train, heldout) in plants.items():
        for split, report in (("train", train), ("heldout", heldout)):
            s = report.summary(split)
            out.append(f"| {label}, {split} | " + " | ".join(_signed(s.bias_per_joint.get(j)) for j in JOINTS) + " |")
            family_rows.append(f"| {label}, {split} | "
                               + " | ".join(_signed(s.bias_per_family.get(f)) for f in families) + " |")
    out += family_rows
    out += ["", "| table | " + " | ".join(f"{label}: median factor, within 2x, Spearman S1+S2+E1" for label in plants)
            + " |", "|---|" + "---|" * len(plants)]
    first_train, first_heldout = next(iter(plants.values()))
    for number in [t.table for t in first_train.tables_of("train")] + [t.table for t in first_heldout.tables_of("heldout")]:
        cells = []
        for train, heldout in plants.values():
            report = train if number in [t.table for t in train.tables_of("train")] else heldout
            t: TableStats = next(x for x in report.tables if x.table == number)
            f = t.figures
            spearman = "n/a" if t.spearman_base is None else f"{t.spearman_base:.2f}"
            cells.append(f"{f.median_factor or float('nan'):.2f}, {100 * (f.within_2x or 0.0):.0f} %, {spearman}")
        out.append(f"| {number} | " + " | ".join(cells) + " |")
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
