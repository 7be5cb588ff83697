"""`pa10 model-eval`'s torque WMISE against the thesis' Tables 7.1-7.12 (real arm vs model variant).

`pa10 model-eval --arm ARM --platform P` writes model_eval.csv with the columns
arm,platform,variant,joint,torque_wmise; each (arm, platform) of Tables 7.x is one table of five
variants x six joints. `compare_torque` gives per table the same figures as `compare` (median
factor, within 2x / 3x, bias of log10 sim/real) and the cells it found and missed.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

from .compare import Figures, figures
from .errors import ResultsFileError
from .real_arm import JOINTS, RealArmData
from .real_arm import load as load_real_arm

COLUMNS: tuple[str, ...] = ("arm", "platform", "variant", "joint", "torque_wmise")


@dataclass(frozen=True)
class TorqueCell:
    table: str
    arm: str
    platform: str
    variant: str
    joint: str
    real: float
    sim: float

    @property
    def log_ratio(self) -> float:
        return math.log10(self.sim / self.real)


@dataclass(frozen=True)
class TorqueTableStats:
    table: str
    arm: str
    platform: str
    split: str
    figures: Figures
    cells: tuple[TorqueCell, ...]


def parse_model_eval(text: str, source: str = "model_eval.csv") -> dict[tuple[str, str, str, str], float]:
    """{(arm, platform, variant, joint): torque WMISE}; ResultsFileError naming the first problem."""
    rows = list(csv.reader(io.StringIO(text.removeprefix("\ufeff"))))
    if not rows or [c.strip() for c in rows[0]] != list(COLUMNS):
        raise ResultsFileError(f"{source}: line 1: expected the header {','.join(COLUMNS)} (pa10 model-eval)")
    out: dict[tuple[str, str, str, str], float] = {}
    for line, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        if len(row) != len(COLUMNS):
            raise ResultsFileError(f"{source}: line {line}: {len(row)} cells, expected {len(COLUMNS)}")
        arm, platform, variant, joint, value = (c.strip() for c in row)
        if joint not in JOINTS:
            raise ResultsFileError(f"{source}: line {line}: unknown joint {joint!r}; valid: {', '.join(JOINTS)}")
        try:
            number = float(value)
        except ValueError:
            raise ResultsFileError(f"{source}: line {line}: torque_wmise {value!r} is not a number") from None
        if not (math.isfinite(number) and number > 0):
            raise ResultsFileError(f"{source}: line {line}: torque_wmise is {value} (must be finite and > 0)")
        key = (arm, platform, variant, joint)
        if key in out:
            raise ResultsFileError(f"{source}: line {line}: {'/'.join(key)} twice")
        out[key] = number
    if not out:
        raise ResultsFileError(f"{source}: no rows")
    return out


def compare_torque(sim: dict[tuple[str, str, str, str], float],
                   real: RealArmData | None = None) -> tuple[TorqueTableStats, ...]:
    """Per Table 7.x that the model evaluation covers (any of its cells), its figures."""
    real = load_real_arm() if real is None else real
    stats = []
    for table in real.tables_of("torque_wmise"):
        platform = table.platform or ""
        cells = [TorqueCell(table.number, table.arm, platform, variant, joint, value,
                            sim[(table.arm, platform, variant, joint)])
                 for variant, values in table.rows.items() for joint, value in zip(JOINTS, values)
                 if (table.arm, platform, variant, joint) in sim]
        if cells:
            stats.append(TorqueTableStats(table.number, table.arm, platform, table.split or "heldout",
                                          figures(cells, table.cell_count - len(cells)), tuple(cells)))
    return tuple(stats)
