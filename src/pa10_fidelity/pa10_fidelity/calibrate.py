"""`pa10 calibrate`'s engine: fit the plant's per-joint friction to the real arm's training tables.

What is fitted (pa10_sim/data/plant.yaml, ``parameter_errors`` and ``bounds``): per joint the
friction table's scale (``joint_friction_scale``: lubrication, temperature, wear of each harmonic
drive) and optionally the static (breakaway) levels' scale (``joint_static_scale``), each inside
its physical bounds. The issue's probe found friction to be what moves the cells (noise levels
move none by more than 0.1 decade), so friction per joint is fitted first and alone by default.

Loss. The residuals are r = log10(sim / real) of the Appendix E cells of a subset of the TRAINING
tables (E.1-E.6, never a held-out one; default E.1, E.2, E.5, E.6 = zero and sin_r0p2 x sine and
ssine) and controllers (default one or two per family, ``DEFAULT_CONTROLLERS``), each run for
20 s at seed 0; the loss is the mean of soft-l1(r) with scale log10(2) (robust: a cell a factor 2
off weighs about r^2, a cell no friction can fix weighs about |r|, not r^2):
loss = mean(2 (sqrt(1 + (r/f)^2) - 1)) f^2, f = log10 2 (scipy's soft_l1).

Torque cells (``Subset.torque_tables``, default the training Tables 7.x of the subset's platform
motions: 7.1-7.4). The real arm's model matched its torques (section 7.4) to within Tables 7.x'
full-model row; a plant whose friction is far from the identified table cannot. Per table, the
PID experiment (sections 5.2.1, 7.4) runs on every candidate plant and the full model once on a
clean plant under the same PID (it does not depend on the candidate); r = log10(sim / real) of
the torque WMISE per joint (pa10_metrics.run.torque_wmise, as `pa10 model-eval`). The loss is
then the mean of the angle cells' soft-l1 and the torque cells' soft-l1, weighted
(1 - TORQUE_WEIGHT, TORQUE_WEIGHT): the two kinds of measurement count alike, however many
cells each has (288 angle cells against 24 torque cells for all six training tables).

Optimisers (``OPTIMISERS``, chosen by name). ``profile`` (the default): a per-joint profile
search. One campaign call runs 2K+1 candidates whose group values are the current ones shifted
by the same offset d in {-K..K} h on every joint; each joint takes the offset of its own lowest
loss (the loss of its own cells), the combination is run, and it is kept only when the whole
loss falls by more than PROFILE_MIN_GAIN (the coupling between joints is real but second-order;
a flat direction stops instead of drifting to its bounds). The grid re-centres when a
joint's best offset is on its edge and halves h otherwise, down to ``PROFILE_MIN_STEP``. It needs
no gradient: the cells are not smooth in the wrist friction (stiction: a joint either breaks
away at a sine reversal or stays held), which is what stalled the gradient fit in 6
evaluations. ``trf``: ``scipy.optimize.least_squares`` (trust-region reflective, bounds) on the parameters'
logarithms (a scale of 0.5 and 2 are the same step from 1). Its Jacobian is per joint: one run
of the subset with every joint's parameter of a group (friction, static) perturbed together, the
change of each joint's cells put on that joint's own parameter. A joint's friction acts on its
own tracking error first (the issue's probe: the wrist scale moved the wrist cells by a decade),
so an iteration costs 1 + groups campaigns instead of 1 + 6 groups; the trust region then
accepts a step only when the true loss falls. Every evaluation is a campaign of the subset
through ONE function, ``CampaignFunction`` (default ``lab_campaign``: pa10_lab.campaign.run_campaign
on local processes), so a batched lab can replace it without touching the rest.

Budget and state. Every evaluation is appended to a JSON state file (parameters, residuals); a
rerun with the same settings replays the optimiser through the stored evaluations (it is
deterministic) and goes on where it stopped, so an interrupted calibration resumes with nothing
lost. The time budget covers the calibration as a whole, resumed runs included; when it is spent
(or the optimiser converges) the best point is written as a plant file (PlantConfig.save) with
its provenance: data file sha256, split, tables, controllers, loss before and after, date, seed,
budget, evaluations. Pure library: no rclpy.
"""
from __future__ import annotations

import datetime
import hashlib
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .compare import DEFAULT_EXCLUDE, compare
from .errors import FidelityError, UnknownNameError
from .real_arm import DATA_FILE, JOINTS, RealArmData
from .real_arm import load as load_real_arm
from .results import SimResults, results_from_rows
from .torque import EXPERIMENT_CONTROLLER, FULL_MODEL_ROW

STATE_FORMAT = "pa10_fidelity.calibrate_state/1"
# The parameter groups (PlantConfig fields, six joints each) `pa10 calibrate` can fit.
GROUPS: dict[str, str] = {"friction": "joint_friction_scale", "static": "joint_static_scale"}
DEFAULT_GROUPS: tuple[str, ...] = ("friction",)
DEFAULT_TABLES: tuple[str, ...] = ("E.1", "E.2", "E.5", "E.6")
# One or two per family (compare.FAMILIES) and every gravity source once: the families' bias
# differs (model-based laws about 10x better than the real arm, PD-family within 1.5-2x).
DEFAULT_CONTROLLERS: tuple[str, ...] = ("PD", "sat_sl", "grv_frc_PD", "grv_frc_sat_sl_s_acc", "lin_FULL_s_rp",
                                        "W-B_FULL_s_acc", "W-B_noCC", "S-L_FULL_adap")
SOFT_L1_SCALE = math.log10(2.0)  # decades: a cell off by a factor 2
DEFAULT_OPTIMISER = "profile"
PROFILE_STEP = 0.2  # ln units: the profile grid's first spacing (about 22 %)
PROFILE_HALF_WIDTH = 3  # K: 2K+1 offsets per grid, +-0.6 ln (x0.55..x1.8) at the first spacing
PROFILE_MIN_STEP = 0.025  # ln units: the grid stops refining at 2.5 % (below the cells' run-to-run noise)
# A point is taken only when it lowers the loss by more than this share: a flat direction (a
# parameter the cells do not identify) then refines and stops instead of drifting to its bounds.
PROFILE_MIN_GAIN = 0.002
PERTURBATION = 0.08  # ln units: the Jacobian's step, 8 % on every joint of a group
MISSING_RESIDUAL = 2.0  # decades: a cell whose run failed under a candidate plant (100x off)
# The torque cells' share of the loss (module docstring): the angle and the torque measurements
# of the real arm count alike.
TORQUE_WEIGHT = 0.5


class CalibrationError(FidelityError):
    """A bad calibration input (names, bounds, a state file of another calibration or corrupt)."""


class StateFileError(CalibrationError):
    """The state file is corrupt or belongs to a different calibration (the file is kept)."""


@dataclass(frozen=True)
class Subset:
    """The training cells of the loss: Appendix E tables x controllers, runs of duration_s at seed."""

    tables: tuple[str, ...] = DEFAULT_TABLES
    controllers: tuple[str, ...] = DEFAULT_CONTROLLERS
    duration_s: float = 20.0
    seed: int = 0
    torque_tables: tuple[str, ...] = ()  # training Tables 7.x ("7.1".."7.4"): their full-model row

    def runs(self, real: RealArmData) -> list[tuple[str, str, str]]:
        """(controller, platform, arm) of every run."""
        return [(c, real.table(t).platform or "", real.table(t).arm) for t in self.tables for c in self.controllers]

    def torque_cases(self, real: RealArmData) -> list[tuple[str, str, str]]:
        """(table, platform, arm) of every torque table."""
        return [(t, real.table(t).platform or "", real.table(t).arm) for t in self.torque_tables]


def auto_torque_tables(tables: Sequence[str], real: RealArmData | None = None) -> tuple[str, ...]:
    """The training Tables 7.x of the platform motions and arm trajectories of Appendix E tables
    ``tables`` (E.3-E.6 -> 7.1-7.4; the fixed base, E.1/E.2, has none)."""
    real = load_real_arm() if real is None else real
    cases = {(real.table(t).platform, real.table(t).arm) for t in tables}
    return tuple(t.number for t in real.tables_of("torque_wmise", "train") if (t.platform, t.arm) in cases)


def checked_subset(tables: Sequence[str], controllers: Sequence[str], duration_s: float = 20.0, seed: int = 0,
                   real: RealArmData | None = None, torque_tables: Sequence[str] = ()) -> Subset:
    """A Subset of training tables (numbers "E.1".."E.6"), Appendix E controllers (thesis
    spellings accepted) and training torque tables ("7.1".."7.4"); UnknownNameError /
    CalibrationError naming a bad or held-out one."""
    real = load_real_arm() if real is None else real
    torque_training = [t.number for t in real.tables_of("torque_wmise", "train")]
    torque_numbers = []
    for name in torque_tables:
        table = real.table(name)  # UnknownNameError listing the tables
        if table.kind != "torque_wmise":
            raise UnknownNameError(f"table {name!r} is not one of Tables 7.1-7.12; training torque tables: "
                                   f"{', '.join(torque_training)}")
        if table.split != "train":
            raise CalibrationError(f"table {table.number} ({table.platform}/{table.arm}) is held out: the "
                                   f"calibration fits on the training tables only ({', '.join(torque_training)})")
        torque_numbers.append(table.number)
    training = [t.number for t in real.appendix_e("train")]
    numbers = []
    for name in tables:
        table = real.table(name)  # UnknownNameError listing the tables
        if table.number not in [t.number for t in real.appendix_e()]:
            raise UnknownNameError(f"table {name!r} is not an Appendix E table; training tables: {', '.join(training)}")
        if table.split != "train":
            raise CalibrationError(f"table {table.number} ({table.platform}/{table.arm}) is held out: the "
                                   f"calibration fits on the training tables only ({', '.join(training)})")
        numbers.append(table.number)
    from pa10_controllers import canonical_name

    valid = [c for c in real.appendix_e_controllers if c not in DEFAULT_EXCLUDE]
    names = []
    for name in controllers:
        try:
            canonical = str(canonical_name(name))
        except ValueError:
            canonical = ""
        if canonical not in valid:
            raise UnknownNameError(f"unknown controller {name!r} for the calibration; valid: {', '.join(valid)}")
        names.append(canonical)
    if not numbers or not names:
        raise CalibrationError("the subset needs at least one table and one controller")
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise CalibrationError(f"duration must be > 0 s, got {duration_s}")
    return Subset(tuple(dict.fromkeys(numbers)), tuple(dict.fromkeys(names)), float(duration_s), int(seed),
                  tuple(dict.fromkeys(torque_numbers)))


# -- the one place a campaign is run -----------------------------------------------------------
# (plant files, one per candidate; subset) -> one SimResults per candidate. A batched lab
# (issue 11) replaces ``lab_campaign`` here and nowhere else.
CampaignFunction = Callable[[Sequence[Path], Subset, RealArmData], list[SimResults]]


def lab_campaign(jobs: int = 2) -> CampaignFunction:
    """The campaign of today's lab: every candidate's runs in ONE pa10_lab.campaign.run_campaign
    call on ``jobs`` local processes (the candidates share the workers' platform tapes)."""
    def run(plant_files: Sequence[Path], subset: Subset, real: RealArmData) -> list[SimResults]:
        from pa10_lab.campaign import rows_of, run_campaign
        from pa10_lab.lab import ExperimentConfig

        configs = [ExperimentConfig(controller=c, platform=p, arm=a, duration_s=subset.duration_s, seed=subset.seed,
                                    plant=str(f), name=f"{c}__{p}__{a}__{i}")
                   for i, f in enumerate(plant_files) for c, p, a in subset.runs(real)]
        outcomes = run_campaign(configs, jobs=jobs, progress=False)
        per_candidate: list[list[Any]] = [[] for _ in plant_files]
        for outcome in outcomes:
            index = int(outcome.config.name.rsplit("__", 1)[1])
            if not outcome.error:
                per_candidate[index].append(outcome)
        return [results_from_rows(rows_of(o), str(f)) for o, f in zip(per_candidate, plant_files)]

    return run


# (plant files, one per candidate; subset) -> per candidate {(torque table, joint): torque WMISE}
# of the subset's torque tables (a failed run: its table's cells missing).
TorqueFunction = Callable[[Sequence[Path], Subset, RealArmData], list[dict[tuple[str, str], float]]]


def lab_torque(jobs: int = 2) -> TorqueFunction:
    """Tables 7.x' full-model cells as `pa10 model-eval` computes them: per torque table, the PID
    experiment on every candidate plant (batched, ``jobs`` processes) against the full model
    simulated once under the same PID on a clean plant (kept for the calibration's life)."""
    models: dict[tuple[str, str, float, int], Any] = {}

    def run(plant_files: Sequence[Path], subset: Subset, real: RealArmData) -> list[dict[tuple[str, str], float]]:
        from pa10_lab.lab import ExperimentConfig, run_in_process
        from pa10_metrics.run import torque_wmise

        cases = subset.torque_cases(real)
        for _, platform, arm in cases:
            key = (platform, arm, subset.duration_s, subset.seed)
            if key not in models:  # the model's run: same PID, reference, platform and seed, clean plant
                models[key] = run_in_process(ExperimentConfig(
                    controller=EXPERIMENT_CONTROLLER, platform=platform, arm=arm, duration_s=subset.duration_s,
                    seed=subset.seed, plant_effects=(), name=f"calibrate__model__{platform}__{arm}"))
        configs = [ExperimentConfig(controller=EXPERIMENT_CONTROLLER, platform=p, arm=a, duration_s=subset.duration_s,
                                    seed=subset.seed, plant=str(f), name=f"calibrate__experiment__{p}__{a}__{i}")
                   for i, f in enumerate(plant_files) for _, p, a in cases]
        runs = _run_batches(configs, jobs)
        out: list[dict[tuple[str, str], float]] = [{} for _ in plant_files]
        for n, run_data in enumerate(runs):
            i, c = divmod(n, len(cases))
            table, platform, arm = cases[c]
            if run_data is None:
                continue
            values = torque_wmise(run_data, models[(platform, arm, subset.duration_s, subset.seed)])
            for joint, value in zip(JOINTS, values.tolist()):
                if math.isfinite(value) and value > 0.0:
                    out[i][(table, joint)] = float(value)
        return out

    return run


def _run_batch_chunk(configs: list[Any]) -> list[Any]:
    """One process's share of lab_torque's experiments: their RunData (None for a failed run)."""
    from pa10_lab.batch import BatchFailure, run_batch

    return [None if isinstance(r, BatchFailure) else r for r in run_batch(configs)]


def _run_batches(configs: list[Any], jobs: int) -> list[Any]:
    if jobs <= 1 or len(configs) < 2:
        return _run_batch_chunk(configs)
    from concurrent.futures import ProcessPoolExecutor

    n = min(jobs, len(configs))
    with ProcessPoolExecutor(max_workers=n) as pool:
        parts = list(pool.map(_run_batch_chunk, [configs[k::n] for k in range(n)]))
    out: list[Any] = [None] * len(configs)
    for k, part in enumerate(parts):
        out[k::n] = part
    return out


# -- the parameter vector -------------------------------------------------------------------------
@dataclass(frozen=True)
class ParameterSpace:
    """The fitted groups; x = ln(scale), six entries per group in JOINTS order; bounds in ln."""

    groups: tuple[str, ...]

    @property
    def names(self) -> list[str]:
        return [f"{GROUPS[g]}[{j}]" for g in self.groups for j in JOINTS]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        from pa10_sim import PARAMETER_BOUNDS

        low = [math.log(PARAMETER_BOUNDS[GROUPS[g]][0]) for g in self.groups for _ in JOINTS]
        high = [math.log(PARAMETER_BOUNDS[GROUPS[g]][1]) for g in self.groups for _ in JOINTS]
        return np.array(low), np.array(high)

    def x_of(self, plant: Any) -> np.ndarray:
        """ln of the plant's current values (PlantConfig); CalibrationError when out of bounds."""
        x: np.ndarray = np.log(np.array([getattr(plant, GROUPS[g]) for g in self.groups], dtype=float).ravel())
        low, high = self.bounds()
        if np.any(x < low - 1e-12) or np.any(x > high + 1e-12):
            raise CalibrationError("the base plant's fitted parameters lie outside their bounds")
        return x

    def plant_of(self, base: Any, x: np.ndarray) -> Any:
        """The base PlantConfig with the group values exp(x) (rounded to 6 digits: files round-trip)."""
        values = np.exp(np.asarray(x, dtype=float)).reshape(len(self.groups), len(JOINTS))
        changes = {GROUPS[g]: tuple(float(f"{v:.6g}") for v in row) for g, row in zip(self.groups, values)}
        return replace(base, **changes)


def soft_l1_loss(residuals: np.ndarray) -> float:
    """mean of scipy's soft_l1 rho at scale f = log10(2): 2 f^2 (sqrt(1 + (r/f)^2) - 1)."""
    z = (np.asarray(residuals) / SOFT_L1_SCALE) ** 2
    return float(np.mean(2.0 * (np.sqrt(1.0 + z) - 1.0)) * SOFT_L1_SCALE ** 2)


@dataclass
class Evaluation:
    """One candidate: x, its residuals (the angle cells, then the torque cells), the loss, and the
    angle cells' median factor and share within 2x (the torque cells' median factor, if any)."""

    x: list[float]
    residuals: list[float]
    loss: float
    median_factor: float
    within_2x: float
    torque_median_factor: float | None = None


@dataclass
class CalibrationState:
    """Everything a calibration did so far (the JSON state file)."""

    settings: dict[str, Any]
    evaluations: list[Evaluation] = field(default_factory=list)
    elapsed_s: float = 0.0
    started: str = ""
    finished: bool = False

    def to_json(self) -> str:
        return json.dumps({"format": STATE_FORMAT, "settings": self.settings, "elapsed_s": self.elapsed_s,
                           "started": self.started, "finished": self.finished,
                           "evaluations": [asdict(e) for e in self.evaluations]}, indent=1)

    @classmethod
    def read(cls, path: Path) -> CalibrationState:
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
            if not isinstance(doc, dict) or doc.get("format") != STATE_FORMAT:
                raise ValueError(f"not a {STATE_FORMAT} file")
            evaluations = [Evaluation([float(v) for v in e["x"]], [float(v) for v in e["residuals"]],
                                      float(e["loss"]), float(e["median_factor"]), float(e["within_2x"]),
                                      None if e.get("torque_median_factor") is None
                                      else float(e["torque_median_factor"]))
                           for e in doc["evaluations"]]
            return cls(dict(doc["settings"]), evaluations, float(doc["elapsed_s"]), str(doc["started"]),
                       bool(doc["finished"]))
        except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError) as error:
            raise StateFileError(f"state file {path} is corrupt ({type(error).__name__}: {error}); it is kept: "
                                 f"move it away to start afresh") from None

    def write(self, path: Path) -> None:
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(self.to_json(), encoding="utf-8")
        os.replace(tmp, path)  # atomic: an interruption leaves the previous state whole


class _BudgetSpent(Exception):
    pass


def data_sha256() -> str:
    """sha256 of the packaged real-arm data file (the provenance of every fitted number)."""
    return hashlib.sha256(resources.files("pa10_fidelity").joinpath(DATA_FILE).read_bytes()).hexdigest()


@dataclass(frozen=True)
class CalibrationResult:
    plant: Any               # the fitted PlantConfig
    provenance: dict[str, Any]
    before: Evaluation
    best: Evaluation
    evaluations: int
    resumed: int             # evaluations the state file held when the run started (replayed)
    converged: bool


class Calibration:
    """One calibration: the subset, the groups, the base plant, a state file and a campaign."""

    def __init__(self, subset: Subset, groups: Sequence[str] = DEFAULT_GROUPS, *, base_plant: str | None = None,
                 state_path: str | Path, budget_s: float, campaign: CampaignFunction | None = None,
                 torque: TorqueFunction | None = None, jobs: int = 2, max_evaluations: int = 200, real: RealArmData | None = None,
                 progress: Callable[[Evaluation, int, float], None] | None = None,
                 optimiser: str = DEFAULT_OPTIMISER) -> None:
        from pa10_sim import PlantError, load_plant

        unknown = [g for g in groups if g not in GROUPS]
        if unknown or not groups:
            raise UnknownNameError(f"unknown parameter group(s) {unknown or list(groups)}; valid: {', '.join(GROUPS)}")
        if not (math.isfinite(budget_s) and budget_s > 0):
            raise CalibrationError(f"the budget must be > 0, got {budget_s} s")
        if optimiser not in OPTIMISERS:
            raise UnknownNameError(f"unknown optimiser {optimiser!r}; valid: {', '.join(OPTIMISERS)}")
        if optimiser == "trf" and subset.torque_tables:
            # least_squares has one loss over all residuals; it cannot weigh the two kinds alike.
            raise CalibrationError("the trf optimiser fits the Appendix E cells only: give no torque tables "
                                   "(--torque-tables none) or use --optimiser profile")
        self.optimiser = optimiser
        self.real = load_real_arm() if real is None else real
        self.subset = subset
        self.space = ParameterSpace(tuple(dict.fromkeys(groups)))
        try:
            self.base = load_plant(base_plant)
        except PlantError as error:
            raise CalibrationError(str(error)) from None
        self.base_plant = base_plant or "default"
        self.x0 = self.space.x_of(self.base)
        self.state_path = Path(state_path)
        self.work_dir = self.state_path.with_name(self.state_path.name + ".plants")
        self.budget_s = float(budget_s)
        self.campaign = campaign if campaign is not None else lab_campaign(jobs)
        self.torque = torque if torque is not None else lab_torque(jobs)
        self.max_evaluations = int(max_evaluations)
        self.progress = progress
        self.settings = {"subset": asdict(subset), "groups": list(self.space.groups), "base_plant": self.base_plant,
                         "x0": [round(float(v), 12) for v in self.x0], "data_sha256": data_sha256(),
                         "perturbation": PERTURBATION, "loss": "soft_l1", "loss_scale": SOFT_L1_SCALE,
                         "optimiser": optimiser}
        if subset.torque_tables:
            self.settings["torque_weight"] = TORQUE_WEIGHT
        self.state = self._open_state()
        self._cache = {self._key(e.x): e for e in self.state.evaluations}
        # The joint and the weight of each residual (angle cells, then torque cells): the loss is
        # sum(weight * soft_l1(r)), the two kinds averaged alike (module docstring).
        angle_cells, torque_cells = self._cells(), self._torque_cells()
        self._cell_joints = np.array([JOINTS.index(c[4]) for c in angle_cells]
                                     + [JOINTS.index(c[1]) for c in torque_cells])
        self._is_torque: np.ndarray = np.array([False] * len(angle_cells) + [True] * len(torque_cells), dtype=bool)
        self._resumed = len(self.state.evaluations)
        self._clock = time.monotonic()
        self._elapsed0 = self.state.elapsed_s

    # -- state --------------------------------------------------------------------------------
    def _open_state(self) -> CalibrationState:
        if self.state_path.exists():
            state = CalibrationState.read(self.state_path)
            if state.settings != json.loads(json.dumps(self.settings)):
                differ = sorted(k for k in set(state.settings) | set(self.settings)
                                if state.settings.get(k) != json.loads(json.dumps(self.settings)).get(k))
                raise StateFileError(f"state file {self.state_path} belongs to another calibration (different "
                                     f"{', '.join(differ)}); it is kept: use another --state or move it away")
            return state
        self.state_path.parent.mkdir(parents=True, exist_ok=True)
        return CalibrationState(dict(self.settings), started=_now())

    @staticmethod
    def _key(x: Sequence[float] | np.ndarray) -> tuple[float, ...]:
        return tuple(round(float(v), 9) for v in x)

    def elapsed(self) -> float:
        return self._elapsed0 + (time.monotonic() - self._clock)

    def _save(self) -> None:
        self.state.elapsed_s = self.elapsed()
        self.state.write(self.state_path)

    # -- evaluations ----------------------------------------------------------------------------
    def _cells(self) -> list[tuple[str, str, str, str, str]]:
        """(table, controller, platform, arm, joint) of every residual, in a fixed order."""
        return [(t, c, self.real.table(t).platform or "", self.real.table(t).arm, j)
                for t in self.subset.tables for c in self.subset.controllers for j in JOINTS]

    def _torque_cells(self) -> list[tuple[str, str]]:
        """(torque table, joint) of every torque residual, after the angle cells."""
        return [(t, j) for t in self.subset.torque_tables for j in JOINTS]

    def _loss(self, r: np.ndarray, is_torque: np.ndarray) -> float:
        """(1 - w) mean soft-l1 of the angle residuals + w that of the torque residuals (w =
        TORQUE_WEIGHT; the angle mean alone without torque cells)."""
        angle, torque = r[~is_torque], r[is_torque]
        if torque.size == 0:
            return soft_l1_loss(angle)
        if angle.size == 0:
            return soft_l1_loss(torque)
        return (1.0 - TORQUE_WEIGHT) * soft_l1_loss(angle) + TORQUE_WEIGHT * soft_l1_loss(torque)

    def evaluate(self, xs: Sequence[np.ndarray]) -> list[Evaluation]:
        """The residuals of each candidate (cached ones from the state file; the others in ONE
        campaign call); _BudgetSpent when the budget (time or evaluations) is spent before new
        runs are needed, except for the very first evaluation (the starting point)."""
        keys = [self._key(x) for x in xs]
        todo = [i for i, k in enumerate(keys) if k not in self._cache]
        if todo:
            spent = self.elapsed() >= self.budget_s or len(self.state.evaluations) + len(todo) > self.max_evaluations
            if spent and self.state.evaluations:  # the starting point always runs: the "loss before"
                raise _BudgetSpent
            self.work_dir.mkdir(parents=True, exist_ok=True)
            files = []
            for n, i in enumerate(todo):
                path = self.work_dir / f"candidate_{len(self.state.evaluations) + n:04d}.yaml"
                self.space.plant_of(self.base, xs[i]).save(path, "pa10 calibrate: a candidate plant")
                files.append(path)
            results = self.campaign(files, self.subset, self.real)
            torques = (self.torque(files, self.subset, self.real) if self.subset.torque_tables
                       else [{} for _ in files])
            for i, sim, torque in zip(todo, results, torques):
                e = self._evaluation(xs[i], sim, torque)
                self.state.evaluations.append(e)
                self._cache[keys[i]] = e
                if self.progress is not None:
                    self.progress(e, len(self.state.evaluations), self.elapsed())
            self._save()
        return [self._cache[k] for k in keys]

    def _evaluation(self, x: np.ndarray, sim: SimResults, torque: dict[tuple[str, str], float]) -> Evaluation:
        report = compare(sim, self.real)
        found = {(c.table, c.controller, c.joint): c.log_ratio for c in report.cells}
        residuals = [found.get((t, c, j), MISSING_RESIDUAL) for t, c, _, _, j in self._cells()]
        for table, joint in self._torque_cells():
            value = torque.get((table, joint))
            real = self.real.value(table, FULL_MODEL_ROW, joint)
            residuals.append(MISSING_RESIDUAL if value is None else math.log10(value / real))
        r = np.array(residuals)
        angle, torque_r = np.abs(r[~self._is_torque]), np.abs(r[self._is_torque])
        return Evaluation([float(v) for v in x], residuals, self._loss(r, self._is_torque),
                          float(10.0 ** np.median(angle)), float(np.mean(angle <= SOFT_L1_SCALE + 1e-9)),
                          float(10.0 ** np.median(torque_r)) if torque_r.size else None)

    def _jacobian(self, x: np.ndarray, at: Evaluation) -> np.ndarray:
        """Per-joint Jacobian d r / d x (module docstring): one perturbed campaign per group."""
        low, high = self.space.bounds()
        cells = self._cells()
        n = len(JOINTS)
        perturbed, steps = [], []
        for g in range(len(self.space.groups)):
            xp = np.array(x, dtype=float)
            part = slice(g * n, (g + 1) * n)
            up = xp[part] + PERTURBATION <= high[part]  # step down where the upper bound is near
            step = np.where(up, PERTURBATION, -PERTURBATION)
            xp[part] = np.clip(xp[part] + step, low[part], high[part])
            perturbed.append(xp)
            steps.append(xp[part] - np.asarray(x)[part])
        evaluations = self.evaluate(perturbed)
        r0 = np.array(at.residuals)
        jac = np.zeros((len(cells), len(x)))
        for g, (e, step) in enumerate(zip(evaluations, steps)):
            dr = np.array(e.residuals) - r0
            for row, j in enumerate(self._cell_joints):
                if step[j] != 0.0:
                    jac[row, g * n + j] = dr[row] / step[j]
        return jac

    # -- the fit ----------------------------------------------------------------------------------
    def run(self) -> CalibrationResult:
        """Fit (resuming from the state file), then the best point's plant and its provenance."""
        low, high = self.space.bounds()
        x0 = np.clip(self.x0, low, high)
        converged = False
        try:
            self.evaluate([x0])  # the "before": an optimiser may start just inside a bound instead
            converged = OPTIMISERS[self.optimiser](self, x0)
        except _BudgetSpent:
            pass
        self.state.finished = True
        self._save()
        before = self._cache[self._key(x0)]
        best = min(self.state.evaluations, key=lambda e: e.loss)
        plant = self.space.plant_of(self.base, np.array(best.x))
        provenance = self._provenance(before, best, converged)
        return CalibrationResult(plant, provenance, before, best, len(self.state.evaluations), self._resumed, converged)

    def joint_losses(self, e: Evaluation) -> np.ndarray:
        """The soft-l1 loss of each joint's own cells, JOINTS order (the profile search's per-joint
        objective; their mean weighted by cell counts is ``e.loss``)."""
        r = np.array(e.residuals)
        return np.array([self._loss(r[self._cell_joints == j], self._is_torque[self._cell_joints == j])
                         for j in range(len(JOINTS))])

    def _provenance(self, before: Evaluation, best: Evaluation, converged: bool) -> dict[str, Any]:
        s = self.subset
        return {
            "written_by": "pa10 calibrate (pa10_fidelity.calibrate)",
            "date": _now(),
            "started": self.state.started,
            "data": {"file": f"pa10_fidelity/{DATA_FILE}", "sha256": data_sha256()},
            "split": "train",
            "tables": [f"{t} ({self.real.table(t).platform}/{self.real.table(t).arm})" for t in s.tables],
            "controllers": list(s.controllers),
            "runs": {"duration_s": s.duration_s, "seed": s.seed, "per_evaluation": len(s.runs(self.real))},
            "base_plant": self.base_plant,
            "fitted": {GROUPS[g]: list(getattr(self.space.plant_of(self.base, np.array(best.x)), GROUPS[g]))
                       for g in self.space.groups},
            "optimiser": OPTIMISER_DESCRIPTIONS[self.optimiser],
            "loss": {"definition": ("mean soft_l1 of log10(sim/real), scale log10(2) decades" if not s.torque_tables
                                    else f"{1 - TORQUE_WEIGHT:g} x mean soft_l1 of the angle cells' log10(sim/real) + "
                                         f"{TORQUE_WEIGHT:g} x that of the torque cells, scale log10(2) decades"),
                     "before": round(before.loss, 6), "after": round(best.loss, 6),
                     "median_factor_before": round(before.median_factor, 4),
                     "median_factor_after": round(best.median_factor, 4),
                     "within_2x_before": round(before.within_2x, 4), "within_2x_after": round(best.within_2x, 4),
                     "cells": len(self._cells()),
                     **({"torque_median_factor_before": round(before.torque_median_factor or 0.0, 4),
                         "torque_median_factor_after": round(best.torque_median_factor or 0.0, 4),
                         "torque_cells": len(self._torque_cells())} if s.torque_tables else {})},
            "torque_tables": [f"{t} ({p}/{a}), row {FULL_MODEL_ROW!r}" for t, p, a in s.torque_cases(self.real)],
            "budget_min": round(self.budget_s / 60.0, 3),
            "elapsed_min": round(self.elapsed() / 60.0, 3),
            "evaluations": len(self.state.evaluations),
            "converged": converged,
            "state_file": str(self.state_path),
        }


def _fit_trf(calibration: Calibration, x0: np.ndarray) -> bool:
    """scipy's trust-region reflective least squares with the per-joint Jacobian; True if it
    converged (xtol 1e-3, ftol 1e-4)."""
    from scipy.optimize import least_squares

    low, high = calibration.space.bounds()

    def fun(x: np.ndarray) -> np.ndarray:
        return np.array(calibration.evaluate([x])[0].residuals)

    def jac(x: np.ndarray) -> np.ndarray:
        return calibration._jacobian(x, calibration.evaluate([x])[0])

    solution = least_squares(fun, x0, jac=jac, bounds=(low, high), loss="soft_l1", f_scale=SOFT_L1_SCALE,
                             x_scale=1.0, max_nfev=calibration.max_evaluations, xtol=1e-3, ftol=1e-4)
    return bool(solution.success)


def _fit_profile(calibration: Calibration, x0: np.ndarray) -> bool:
    """The per-joint profile search of the module docstring; True once every group's grid
    spacing is below PROFILE_MIN_STEP (converged), the budget ends it otherwise (_BudgetSpent).

    Deterministic in the evaluations it asks for, so a resumed run replays it from the cache."""
    low, high = calibration.space.bounds()
    n = len(JOINTS)
    best = calibration.evaluate([x0])[0]
    steps = [PROFILE_STEP] * len(calibration.space.groups)
    offsets = np.arange(-PROFILE_HALF_WIDTH, PROFILE_HALF_WIDTH + 1)
    while max(steps) >= PROFILE_MIN_STEP:
        for g, step in enumerate(steps):
            if step < PROFILE_MIN_STEP:
                continue
            part = slice(g * n, (g + 1) * n)
            x = np.array(best.x)
            grid = []
            for d in offsets:
                candidate = x.copy()
                candidate[part] = np.clip(x[part] + d * step, low[part], high[part])
                grid.append(candidate)
            evaluations = calibration.evaluate(grid)
            per_joint = np.array([calibration.joint_losses(e) for e in evaluations])  # (2K+1, 6)
            choice = np.argmin(per_joint, axis=0)  # each joint's offset index
            combined = x.copy()
            combined[part] = np.array([grid[k][part][j] for j, k in enumerate(choice)])
            trial = min([calibration.evaluate([combined])[0], *evaluations], key=lambda e: e.loss)
            moved = trial.loss < best.loss * (1.0 - PROFILE_MIN_GAIN)
            if moved:
                best = trial
            on_edge = bool(np.any(np.abs(offsets[choice]) == PROFILE_HALF_WIDTH))
            if not (moved and on_edge):  # re-centre on an edge; refine otherwise
                steps[g] = step / 2.0
    return True


# The optimisers by name (--optimiser); each takes the calibration and x0, returns converged.
OPTIMISERS: dict[str, Callable[[Calibration, np.ndarray], bool]] = {"profile": _fit_profile, "trf": _fit_trf}
OPTIMISER_DESCRIPTIONS = {
    "profile": f"per-joint profile search (2K+1 = {2 * PROFILE_HALF_WIDTH + 1} common offsets per grid, from "
               f"{PROFILE_STEP} ln halving to {PROFILE_MIN_STEP}; a point kept only when it lowers the loss by more "
               f"than {100 * PROFILE_MIN_GAIN:g} %)",
    "trf": "scipy.optimize.least_squares (trf, bounds, soft_l1 loss, per-joint Jacobian)",
}


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def write_plant(result: CalibrationResult, path: str | Path) -> Path:
    """The fitted plant as a plant file (pa10_sim.PlantConfig.save) with its provenance."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    header = ("A calibrated PA10 plant, written by `pa10 calibrate` (pa10_fidelity.calibrate): the layout of\n"
              "pa10_sim/data/plant.yaml (see its comments for what every number means), the fitted per-joint\n"
              "friction of parameter_errors, and where they came from (provenance). Load it with --plant FILE\n"
              "(pa10 experiment, pa10 campaign) or the sim node's plant_file parameter.")
    result.plant.save(p, header, result.provenance)
    return p
