"""Tables of results (Appendices E and F): CSV, JSON and Markdown rows, and the analysis of bags
(`pa10 analyze`): each bag read into a RunData, analysed, a bad bag named with its problem."""
from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field

from pa10_bags import BagError
from pa10_metrics.errors import AnalysisError
from pa10_metrics.run import ResultRow, RunData, analyze_run, run_data_from_bag

CSV_COLUMNS = ("controller", "platform", "arm", "joint", "wmise", "wmcnr", "samples", "expected_samples",
               "complete")


def rows_to_csv(rows: Iterable[ResultRow]) -> str:
    """CSV with the columns controller,platform,arm,joint,wmise,wmcnr (one row per run and joint),
    then samples (matched states used), expected_samples (states t_0..t_N of the configured
    duration, 0 unknown) and complete (true/false): a number is never shown without its basis."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for row in rows:
        writer.writerow([row.controller, row.platform, row.arm, row.joint,
                         f"{row.wmise:.6e}", f"{row.wmcnr:.6e}", row.samples, row.expected_samples,
                         "true" if row.complete else "false"])
    return out.getvalue()


def rows_to_json(rows: Iterable[ResultRow]) -> str:
    """JSON list of every row with its diagnostics."""
    return json.dumps([asdict(r) for r in rows], indent=2)


def _thesis_number(value: float) -> str:
    """3 significant digits in the thesis' notation: 2.76e-4 (not 2.76e-04)."""
    mantissa, exponent = f"{value:.2e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def rows_to_markdown(rows: Sequence[ResultRow]) -> str:
    """Tables in the layout of Appendices E (angle WMISE) and F (WMCNR): one table per platform
    and arm trajectory, controllers as rows (in order of appearance), joints as columns."""
    groups: dict[tuple[str, str], list[ResultRow]] = {}
    for row in rows:
        groups.setdefault((row.platform, row.arm), []).append(row)
    sections = []
    for metric, title in (("wmise", "Angle WMISE (eq. 5.22, Appendix E layout)"),
                          ("wmcnr", "Control noise ratio WMCNR (eq. 5.23, Appendix F layout)")):
        sections.append(f"## {title}\n")
        for (platform, arm), members in groups.items():
            joints = list(dict.fromkeys(r.joint for r in members))
            table: dict[str, dict[str, float]] = {}
            for r in members:
                label = r.controller
                while label in table and r.joint in table[label]:  # a second run of one controller
                    label += "'"
                table.setdefault(label, {})[r.joint] = getattr(r, metric)
            lines = [f"Platform trajectory: {platform}, PA10 trajectory: {arm}.\n",
                     "| controller | " + " | ".join(joints) + " |",
                     "|---|" + "---|" * len(joints)]
            for label, values in table.items():
                lines.append(f"| {label} | " + " | ".join(
                    _thesis_number(values[j]) if j in values else "" for j in joints) + " |")
            sections.append("\n".join(lines) + "\n")
    sections.append(_samples_section(rows))
    return "\n".join(sections)


def _samples_section(rows: Sequence[ResultRow]) -> str:
    """The basis of every number above: per run, samples used of expected, complete or not, and
    what the guards left out (pa10_metrics.run module docstring)."""
    lines = ["## Samples\n", "| run | controller | samples | expected | complete | left out |", "|---|---|---|---|---|---|"]
    seen: dict[str, ResultRow] = {}
    for row in rows:
        seen.setdefault(row.run, row)
    for row in seen.values():
        left_out = []
        if row.rejected_stamps:
            left_out.append(f"{row.rejected_stamps} stamped outside the span or out of order")
        if row.duplicate_messages:
            left_out.append(f"{row.duplicate_messages} repeating a stamp")
        if row.velocity_commands:
            left_out.append(f"{row.velocity_commands} velocity-mode commands (WMCNR over the torque part)")
        lines.append(f"| {row.run} | {row.controller} | {row.samples} | {row.expected_samples or '?'} | "
                     f"{'yes' if row.complete else 'NO'} | {'; '.join(left_out) or '-'} |")
    return "\n".join(lines) + "\n"


@dataclass
class BagOutcome:
    """The analysis of one bag: its rows, its RunData, or the error that stopped it."""

    path: str
    rows: list[ResultRow] = field(default_factory=list)
    run: RunData | None = None
    error: str = ""


def analyze_bags(paths: Iterable[str], *, sensors: bool = False) -> list[BagOutcome]:
    """Analyse each bag; a bad bag yields an outcome with its error and the others go on.

    sensors=True also reads the gravity estimate and the IMU into each RunData (for plots)."""
    outcomes = []
    for path in paths:
        try:
            run = run_data_from_bag(path, sensors=sensors)
            outcomes.append(BagOutcome(str(path), analyze_run(run), run))
        except (BagError, AnalysisError) as error:
            outcomes.append(BagOutcome(str(path), error=str(error)))
    return outcomes
