"""Cell-by-cell comparison of a simulated campaign with the real arm's Appendix E (issue 12).

For every cell of Tables E.1-E.14 (controller x joint x platform motion x arm trajectory) the log
ratio r = log10(sim / real). Per table, per split (training E.1-E.6 = motions zero, sin_r2p0,
sin_r0p2; held-out E.7-E.14) and overall:

- median factor: 10 ** median(|r|) (geometric: a cell 2x too high and one 2x too low both count 2);
- share within 2x and 3x: the fraction of cells with |r| <= log10(2), log10(3);
- bias: median(r) (negative = the simulated arm tracks better than the real one);
- Spearman correlation, per table, of the controller rankings: of the per-controller sums over
  the six joints, and of the S1+S2+E1 sums (the joints the thesis ranks by); the summaries give
  the mean over the tables where it is defined;
- bias per joint, per controller family and per gravity source (families from the composition in
  pa10_controllers' registry, see `family_of`).

PA10_vel is left out by default (issue 12: the native velocity mode is a different loop; its S1
WMISE of 1e-2 is a velocity-limit effect). Cells absent from the results are listed as missing
and counted in every statistic's `missing`, never silently dropped. Simulated rows that have no
Appendix E cell (other platforms, arms or controllers) are counted as `unmatched_rows`.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np

from .errors import UnknownNameError
from .real_arm import JOINTS, RealArmData, Table
from .real_arm import load as load_real_arm
from .results import SimResults

SPLITS: tuple[str, ...] = ("train", "heldout", "all")
BASE_JOINTS: tuple[str, ...] = ("S1", "S2", "E1")
DEFAULT_EXCLUDE: tuple[str, ...] = ("PA10_vel",)
LOG2, LOG3 = math.log10(2.0), math.log10(3.0)
_TOL = 1e-9  # a cell exactly 2x off counts as within 2x despite rounding in log10

# Families: feedback x feed-forward model (pa10_controllers.LawSpec.feedback / model / model_state)
FAMILIES: tuple[str, ...] = ("PD", "sliding", "grv PD", "grv_frc PD", "grv_frc sliding",
                             "linearisation", "Wen-Bayard", "Slotine-Li", "PA10_vel")
FAMILY_RULES: Mapping[str, str] = MappingProxyType({
    "PD": "no model, PD or PID feedback (PD, PID)",
    "sliding": "no model, sliding feedback (sat_sl, slid)",
    "grv PD": "gravity model, PD feedback (grv_PD)",
    "grv_frc PD": "gravity + friction model, PD feedback (grv_frc_PD*)",
    "grv_frc sliding": "gravity + friction model, sliding feedback (grv_frc_sat_sl*, grv_frc_slid*)",
    "linearisation": "full / no-C+C model, linearised PD outer loop (lin_*)",
    "Wen-Bayard": "full / no-C+C model on the reference state, PD feedback (W-B_*)",
    "Slotine-Li": "full / no-C+C model on the sliding state, sliding feedback (S-L_*)",
    "PA10_vel": "the servo's native velocity mode",
})


def _spec(controller: str) -> Any:  # pa10_controllers.LawSpec
    from pa10_controllers import spec

    try:
        return spec(controller)
    except ValueError:
        from pa10_controllers import controller_names

        raise UnknownNameError(f"unknown controller {controller!r}; valid: {', '.join(controller_names())}") from None


def family_of(controller: str) -> str:
    """The controller's family (one of FAMILIES) from its registry composition."""
    s = _spec(controller)
    if s.feedback == "velocity":
        return "PA10_vel"
    if s.model == "none":
        return "PD" if s.feedback in ("pd", "pid") else "sliding"
    if s.model == "gravity":
        return "grv PD"
    if s.model == "gravity_friction":
        return "grv_frc PD" if s.feedback == "pd" else "grv_frc sliding"
    if s.feedback == "linearised_pd":
        return "linearisation"
    return "Wen-Bayard" if s.model_state == "reference" else "Slotine-Li"


def gravity_source_of(controller: str) -> str:
    """constant, roll_pitch, accelerometer or adaptive (pa10_controllers.LawSpec.gravity)."""
    return str(_spec(controller).gravity)


@dataclass(frozen=True)
class CellComparison:
    """One Appendix E cell and its simulated counterpart."""

    table: str
    platform: str
    arm: str
    split: str
    controller: str
    family: str
    gravity: str
    joint: str
    real: float
    sim: float

    @property
    def log_ratio(self) -> float:
        """log10(sim / real): > 0 the simulation tracks worse than the real arm."""
        return math.log10(self.sim / self.real)

    @property
    def factor(self) -> float:
        """10 ** |log_ratio| (>= 1)."""
        return float(10.0 ** abs(self.log_ratio))


@dataclass(frozen=True)
class MissingCell:
    """An Appendix E cell the results do not have."""

    table: str
    platform: str
    arm: str
    split: str
    controller: str
    joint: str


@dataclass(frozen=True)
class Figures:
    """Median factor, shares within 2x / 3x and bias of a set of cells (None when it is empty)."""

    cells: int
    missing: int
    median_factor: float | None
    within_2x: float | None
    within_3x: float | None
    bias: float | None


class HasLogRatio(Protocol):
    @property
    def log_ratio(self) -> float: ...


def figures(cells: Sequence[HasLogRatio], missing: int = 0) -> Figures:
    if not cells:
        return Figures(0, missing, None, None, None, None)
    r = np.array([c.log_ratio for c in cells])
    a = np.abs(r)
    return Figures(len(cells), missing, float(10.0 ** np.median(a)), float(np.mean(a <= LOG2 + _TOL)),
                   float(np.mean(a <= LOG3 + _TOL)), float(np.median(r)))


def spearman(x: Sequence[float], y: Sequence[float]) -> float | None:
    """Spearman's rank correlation (ties get average ranks); None with < 3 pairs or a constant side."""
    if len(x) != len(y) or len(x) < 3:
        return None
    from scipy.stats import rankdata

    rx, ry = rankdata(x), rankdata(y)
    if np.ptp(rx) == 0 or np.ptp(ry) == 0:
        return None
    return float(np.corrcoef(rx, ry)[0, 1])


@dataclass(frozen=True)
class TableStats:
    """The figures of one Appendix E table."""

    table: str
    platform: str
    arm: str
    split: str
    figures: Figures
    spearman_sum: float | None    # rankings of the per-controller sums over the six joints
    spearman_base: float | None   # rankings of the S1+S2+E1 sums
    ranked_controllers: int       # controllers with all six joints in the results


@dataclass(frozen=True)
class Summary:
    """The figures of a split (train, heldout or all)."""

    split: str
    tables: tuple[str, ...]
    figures: Figures
    mean_spearman_sum: float | None
    mean_spearman_base: float | None
    bias_per_joint: Mapping[str, float | None]
    bias_per_family: Mapping[str, float | None]
    bias_per_gravity: Mapping[str, float | None]
    cells_per_family: Mapping[str, int]

    @property
    def median_factor(self) -> float | None:
        return self.figures.median_factor


@dataclass(frozen=True)
class FidelityReport:
    """Everything `compare` found; `summary(split)` for the figures of one split."""

    source: str
    excluded: tuple[str, ...]
    cells: tuple[CellComparison, ...]
    missing: tuple[MissingCell, ...]
    tables: tuple[TableStats, ...]
    summaries: Mapping[str, Summary]
    unmatched_rows: int
    unmatched_runs: tuple[tuple[str, str, str], ...] = field(default=())

    def summary(self, split: str = "all") -> Summary:
        if split not in self.summaries:
            raise UnknownNameError(f"unknown split {split!r}; valid: {', '.join(SPLITS)}")
        return self.summaries[split]

    def cells_of(self, split: str = "all") -> tuple[CellComparison, ...]:
        self.summary(split)
        return tuple(c for c in self.cells if split == "all" or c.split == split)

    def tables_of(self, split: str = "all") -> tuple[TableStats, ...]:
        self.summary(split)
        return tuple(t for t in self.tables if split == "all" or t.split == split)


def _median(values: Iterable[float]) -> float | None:
    v = list(values)
    return float(np.median(v)) if v else None


def _mean(values: Iterable[float | None]) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None


def _table_stats(table: Table, split: str, cells: list[CellComparison], missing: int) -> TableStats:
    by_controller: dict[str, dict[str, CellComparison]] = {}
    for c in cells:
        by_controller.setdefault(c.controller, {})[c.joint] = c
    full = {k: v for k, v in by_controller.items() if len(v) == len(JOINTS)}
    sums = [(sum(v[j].sim for j in JOINTS), sum(v[j].real for j in JOINTS)) for v in full.values()]
    base = [(sum(v[j].sim for j in BASE_JOINTS), sum(v[j].real for j in BASE_JOINTS)) for v in full.values()]
    return TableStats(table.number, table.platform or "", table.arm, split, figures(cells, missing),
                      spearman([s for s, _ in sums], [r for _, r in sums]),
                      spearman([s for s, _ in base], [r for _, r in base]), len(full))


def _summary(split: str, stats: Sequence[TableStats], cells: Sequence[CellComparison], missing: int) -> Summary:
    def by(key: str, names: Sequence[str]) -> dict[str, float | None]:
        return {n: _median(c.log_ratio for c in cells if getattr(c, key) == n) for n in names}

    families = [f for f in FAMILIES if any(c.family == f for c in cells)]
    gravity = [g for g in ("constant", "roll_pitch", "accelerometer", "adaptive") if any(c.gravity == g for c in cells)]
    return Summary(split, tuple(t.table for t in stats), figures(cells, missing),
                   _mean(t.spearman_sum for t in stats), _mean(t.spearman_base for t in stats),
                   MappingProxyType(by("joint", JOINTS)), MappingProxyType(by("family", families)),
                   MappingProxyType(by("gravity", gravity)),
                   MappingProxyType({f: sum(c.family == f for c in cells) for f in families}))


def compare(results: SimResults, real: RealArmData | None = None, *,
            exclude: Sequence[str] = DEFAULT_EXCLUDE) -> FidelityReport:
    """Compare a campaign's results with Appendix E cell by cell (see the module docstring).

    exclude: controllers left out (default PA10_vel; names or thesis spellings)."""
    real = load_real_arm() if real is None else real
    excluded = tuple(dict.fromkeys(_spec(name).name for name in exclude))
    compared: list[CellComparison] = []
    missing: list[MissingCell] = []
    stats: list[TableStats] = []
    used: set[tuple[str, str, str, str]] = set()
    families = {c: family_of(c) for c in real.appendix_e_controllers}
    sources = {c: gravity_source_of(c) for c in real.appendix_e_controllers}
    for table in real.appendix_e():
        split = table.split or "heldout"
        platform = table.platform or ""
        cells: list[CellComparison] = []
        lost = 0
        for controller, values in table.rows.items():
            if controller in excluded:
                continue
            for joint, value in zip(JOINTS, values):
                sim = results.get(controller, platform, table.arm, joint)
                if sim is None:
                    missing.append(MissingCell(table.number, platform, table.arm, split, controller, joint))
                    lost += 1
                    continue
                used.add((controller, platform, table.arm, joint))
                cells.append(CellComparison(table.number, platform, table.arm, split, controller,
                                            families[controller], sources[controller], joint, value, sim.wmise))
        stats.append(_table_stats(table, split, cells, lost))
        compared.extend(cells)
    excluded_keys = {k for k in results.cells if k[0] in excluded}
    unmatched = [k for k in results.cells if k not in used and k not in excluded_keys]
    summaries = {}
    for split in SPLITS:
        s_stats = [t for t in stats if split == "all" or t.split == split]
        s_cells = [c for c in compared if split == "all" or c.split == split]
        s_missing = sum(1 for m in missing if split == "all" or m.split == split)
        summaries[split] = _summary(split, s_stats, s_cells, s_missing)
    return FidelityReport(results.source, excluded, tuple(compared), tuple(missing), tuple(stats),
                          MappingProxyType(summaries), len(unmatched),
                          tuple(dict.fromkeys(k[:3] for k in unmatched)))
