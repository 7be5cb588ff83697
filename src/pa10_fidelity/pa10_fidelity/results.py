"""Read a campaign's results table (the `results.csv` that `pa10 campaign` writes) strictly.

The format (pa10_analysis.tables.rows_to_csv): a header
``controller,platform,arm,joint,wmise,wmcnr`` and one row per run and joint. Every problem is
refused with ONE ResultsFileError naming the file, the line and what is wrong: a missing or wrong
header, a row with the wrong number of cells (a truncated file), an unknown controller or joint,
a non-finite or non-positive WMISE (a WMISE of 0 has no log ratio), the same (controller,
platform, arm, joint) twice, or a run that has some joints but not all six (an incomplete run).
Runs that are simply absent are not an error here: the comparison reports their cells as missing.
"""
from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from .errors import ResultsFileError
from .real_arm import JOINTS

REQUIRED_COLUMNS: tuple[str, ...] = ("controller", "platform", "arm", "joint", "wmise")
CSV_COLUMNS: tuple[str, ...] = ("controller", "platform", "arm", "joint", "wmise", "wmcnr")

Key = tuple[str, str, str, str]  # (controller, platform, arm, joint)


@dataclass(frozen=True)
class SimCell:
    """One simulated number: a run (controller, platform, arm) and a joint."""

    controller: str
    platform: str
    arm: str
    joint: str
    wmise: float
    wmcnr: float | None
    line: int


@dataclass(frozen=True)
class SimResults:
    """A campaign results table, keyed by (controller, platform, arm, joint); controllers canonical."""

    source: str
    cells: Mapping[Key, SimCell]

    def get(self, controller: str, platform: str, arm: str, joint: str) -> SimCell | None:
        return self.cells.get((controller, platform, arm, joint))

    @property
    def runs(self) -> tuple[tuple[str, str, str], ...]:
        return tuple(dict.fromkeys(k[:3] for k in self.cells))

    def __len__(self) -> int:
        return len(self.cells)


def _canonical(name: str) -> str | None:
    from pa10_controllers import canonical_name

    try:
        return str(canonical_name(name))
    except ValueError:
        return None


def _number(text: str, where: str, column: str, *, positive: bool) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ResultsFileError(f"{where}: {column} {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ResultsFileError(f"{where}: {column} is {value} (must be finite)")
    if positive and value <= 0.0:
        raise ResultsFileError(f"{where}: {column} is {value:g} (must be > 0: a log ratio needs it)")
    return value


def parse_results(text: str, source: str = "results") -> SimResults:
    """SimResults of a results table's text; ResultsFileError naming the first problem."""
    if not text.strip():
        raise ResultsFileError(f"{source}: empty file (expected the header {','.join(CSV_COLUMNS)})")
    text = text.removeprefix("\ufeff")  # a spreadsheet's byte-order mark
    if "\x00" in text:
        raise ResultsFileError(f"{source}: binary data (NUL bytes): not a results CSV")
    reader = csv.reader(io.StringIO(text))
    try:
        header = [c.strip() for c in next(reader)]
    except csv.Error as error:
        raise ResultsFileError(f"{source}: line 1: {error}") from None
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing or len(set(header)) != len(header):
        raise ResultsFileError(f"{source}: line 1: header {','.join(header)!r} lacks {', '.join(missing) or 'unique names'}; "
                               f"expected {','.join(CSV_COLUMNS)} (pa10 campaign's results.csv)")
    index = {c: header.index(c) for c in header}
    cells: dict[Key, SimCell] = {}
    names: dict[str, str] = {}
    try:
        for row in reader:
            line = reader.line_num
            where = f"{source}: line {line}"
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != len(header):
                raise ResultsFileError(f"{where}: {len(row)} cells, expected {len(header)} (truncated or corrupt row)")
            cell = {c: row[i].strip() for c, i in index.items()}
            label = cell["controller"]
            if label not in names:
                found = _canonical(label)
                if found is None:
                    from pa10_controllers import controller_names

                    raise ResultsFileError(f"{where}: unknown controller {label!r}; valid: {', '.join(controller_names())}")
                names[label] = found
            if cell["joint"] not in JOINTS:
                raise ResultsFileError(f"{where}: unknown joint {cell['joint']!r}; valid: {', '.join(JOINTS)}")
            if not cell["platform"] or not cell["arm"]:
                raise ResultsFileError(f"{where}: empty platform or arm")
            wmise = _number(cell["wmise"], where, "wmise", positive=True)
            wmcnr = (_number(cell["wmcnr"], where, "wmcnr", positive=False)
                     if "wmcnr" in cell and cell["wmcnr"] != "" else None)
            key = (names[label], cell["platform"], cell["arm"], cell["joint"])
            if key in cells:
                raise ResultsFileError(f"{where}: {'/'.join(key)} already on line {cells[key].line} "
                                       f"(two runs of one cell: which one to compare is ambiguous)")
            cells[key] = SimCell(*key, wmise, wmcnr, line)
    except csv.Error as error:
        raise ResultsFileError(f"{source}: line {reader.line_num}: {error}") from None
    if not cells:
        raise ResultsFileError(f"{source}: header only, no rows")
    joints: dict[tuple[str, str, str], set[str]] = {}
    for key in cells:
        joints.setdefault(key[:3], set()).add(key[3])
    for run, have in joints.items():
        if len(have) != len(JOINTS):
            lacking = [j for j in JOINTS if j not in have]
            raise ResultsFileError(f"{source}: run {'/'.join(run)} is incomplete: no row for joint(s) "
                                   f"{', '.join(lacking)}")
    return SimResults(source, MappingProxyType(cells))


def results_from_rows(rows: Iterable[Any], source: str = "campaign") -> SimResults:
    """SimResults of a campaign's rows in memory (pa10_metrics.ResultRow: controller, platform,
    arm, joint, wmise, wmcnr), without the CSV round trip. Rows with a non-finite or non-positive
    WMISE (no log ratio) are left out: their cells count as missing in the comparison."""
    cells: dict[Key, SimCell] = {}
    for line, r in enumerate(rows, 1):
        name = _canonical(str(r.controller))
        if name is None or not (math.isfinite(r.wmise) and r.wmise > 0.0):
            continue
        wmcnr = float(r.wmcnr) if r.wmcnr is not None and math.isfinite(r.wmcnr) else None
        cells[(name, r.platform, r.arm, r.joint)] = SimCell(name, r.platform, r.arm, r.joint, float(r.wmise), wmcnr, line)
    return SimResults(source, MappingProxyType(cells))


def read_results(path: str | Path) -> SimResults:
    """SimResults of a results CSV file (ResultsFileError for an unreadable or bad file)."""
    p = Path(path)
    if p.is_dir():
        p = p / "results.csv"
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ResultsFileError(f"{p}: not UTF-8 text: not a results CSV") from None
    except OSError as error:
        raise ResultsFileError(f"{p}: cannot read ({error.strerror or error})") from None
    return parse_results(text, str(p))
