"""The reproduction report (issue 5 section 4): every quantitative conclusion of sections 5.3,
7.5, 8.4 and 8.5 of the thesis beside the figure measured here, with a verdict.

``collect(duration_s, seed, jobs)`` runs what the claims need: the campaign groups of the data
file (data/model_eval_report.yaml, ``report.groups``) through ``campaign.run_campaign`` and the
model evaluations (``report.model_evals``) through ``model_eval.evaluate_models``.
``evaluate_claims(inputs)`` turns them into ``Claim``s; ``write_report(out_dir, ...)`` writes
DIR/REPORT.md (claims, model-evaluation tables, the Appendix E/F tables), DIR/results.csv,
DIR/model_eval.csv and DIR/plots/*.png.

Angle figures are sums over S1, S2 and E1 of the angle WMISE (eq. 5.22), the quantity the thesis
orders and compares in chapter 8 (Figs. 8.1-8.9: "ordered by sum for S1, S2, E1"); noise figures
the same sum of WMCNR (eq. 5.23). Verdicts: "reproduced", "partly", "not reproduced", or
"not evaluated" (a run it needs failed); thresholds in the data file.
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pa10_lab import ExperimentError
from pa10_lab.campaign import make_matrix, rows_of, run_campaign
from pa10_metrics.run import ResultRow

from .errors import ReportError
from .model_eval import ModelEvalError, ModelEvalResult, evaluate_models, load_data, thesis_table
from .tables import rows_to_csv, rows_to_markdown

SUM_JOINTS = ("S1", "S2", "E1")  # section 8.4.1: "only joints S1, S2 and E1 need to be analysed"
BASE_JOINTS, WRIST_JOINTS = ("S1", "S2", "E1"), ("E2", "W1", "W2")
VERDICTS = ("reproduced", "partly", "not reproduced", "not evaluated")
# Why a simulated figure may differ from the thesis' experiment (used in the verdicts' reasons).
WHY_PLANT = ("the simulated plant's differences from the model (payload, +5 % link masses, friction per joint "
             "calibrated to Appendix E's training tables, harmonic-drive compliance, torque/velocity noise: "
             "pa10_sim data/plant.yaml) are guesses or fits, not the real arm's measured properties")
WHY_FRICTION = ("the friction table is an approximation of Fig. 4.4 (no numbers in the text), so the friction "
                "compensation is only as wrong as that guess (here: wrong by the plant's per-joint factors, "
                "1.2-1.3x on S1-E1 and 1.7-1.8x on the wrist since the calibration)")
WHY_SENSORS = ("the accelerometer and clinometer are emulated (noise, 16-sample average, 0.3 s clinometer lag), "
               "and the real mounting-plate vibration that the thesis blames for accelerometer noise is absent")
WHY_INTEGRATION = ("the clean simulated plant (semi-implicit Euler, 2^n sub-steps) is not the real arm, and "
                   "without motor inertia the Table 5.1 PID at 500 Hz drives the light links unstable")


@dataclass(frozen=True)
class Claim:
    """One conclusion of the thesis: where it is (section/figure), what it says, the thesis'
    figure, the figure measured here, the verdict and, unless reproduced, why."""

    key: str
    source: str
    statement: str
    thesis: str
    measured: str
    verdict: str
    why: str = ""


@dataclass
class ReportInputs:
    """What the claims are computed from: campaign rows and model evaluations by (arm, platform)."""

    rows: list[ResultRow]
    evals: dict[tuple[str, str], ModelEvalResult]
    duration_s: float
    seed: int
    errors: list[str] = field(default_factory=list)
    plant: str | None = None  # ExperimentConfig.plant of every run (None: the default plant)


def _settings() -> dict:
    return load_data()["report"]


def report_configs(duration_s: float, seed: int = 0, plant: str | None = None):
    """The campaign runs the claims need (data file `report.groups`), one ExperimentConfig each,
    on ``plant`` (ExperimentConfig.plant: a preset or a plant file; None = the default plant)."""
    configs = []
    for group in _settings()["groups"]:
        configs += make_matrix(group["controllers"], [group["platform"]], group["arms"], duration_s, seed, plant=plant)
    return configs


def collect(duration_s: float, seed: int = 0, jobs: int = 2, progress: bool = False,
            plant: str | None = None) -> ReportInputs:
    """Run the report's campaign subset and model evaluations (module docstring)."""
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
        raise ReportError(f"duration_s must be a finite number > 0, got {duration_s!r}")
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ReportError(f"jobs must be an integer >= 1, got {jobs!r}")
    try:
        configs = report_configs(duration_s, seed, plant)
    except ExperimentError as error:  # a bad plant file or preset
        raise ReportError(str(error)) from None
    outcomes = run_campaign(configs, jobs=jobs, progress=progress)
    errors = [f"{o.config.name}: {o.error}" for o in outcomes if o.error]
    evals = {}
    for case in _settings()["model_evals"]:
        try:
            evals[(case["arm"], case["platform"])] = evaluate_models(
                case["arm"], case["platform"], duration_s=duration_s, seed=seed, jobs=jobs, plant=plant)
        except ModelEvalError as error:
            errors.append(f"model-eval {case['arm']}/{case['platform']}: {error}")
    return ReportInputs(rows_of(outcomes), evals, float(duration_s), seed, errors, configs[0].plant if configs else plant)


# --- figures from the results ---------------------------------------------------------------
class _Missing(KeyError):
    """A figure whose run is not in the results (the claim becomes "not evaluated")."""


class _Results:
    def __init__(self, inputs: ReportInputs):
        self.inputs = inputs
        self.table: dict[tuple[str, str, str, str], ResultRow] = {
            (r.platform, r.arm, r.controller, r.joint): r for r in inputs.rows}

    def total(self, metric: str, platform: str, arm: str, controller: str, joints=SUM_JOINTS) -> float:
        try:
            return float(sum(getattr(self.table[(platform, arm, controller, j)], metric) for j in joints))
        except KeyError:
            raise _Missing(f"no run {controller} / {platform} / {arm}") from None

    def angle(self, platform, arm, controller, joints=SUM_JOINTS) -> float:
        return self.total("wmise", platform, arm, controller, joints)

    def noise(self, platform, arm, controller, joints=SUM_JOINTS) -> float:
        return self.total("wmcnr", platform, arm, controller, joints)

    def controllers(self, platform: str, arm: str) -> list[str]:
        return list(dict.fromkeys(r.controller for r in self.inputs.rows if (r.platform, r.arm) == (platform, arm)))

    def ranking(self, metric: str, platform: str, arm: str) -> list[tuple[str, float]]:
        values = [(c, self.total(metric, platform, arm, c)) for c in self.controllers(platform, arm)]
        if len(values) < 2:
            raise _Missing(f"fewer than 2 controllers run on {platform} / {arm}")
        return sorted(values, key=lambda item: item[1])

    def model_eval(self, arm: str, platform: str) -> ModelEvalResult:
        try:
            return self.inputs.evals[(arm, platform)]
        except KeyError:
            raise _Missing(f"no model evaluation {arm} / {platform}") from None


def _n(value: float) -> str:
    """A figure in the thesis' notation, 3 significant digits."""
    if value == 0 or not math.isfinite(value):
        return str(value)
    if 1e-2 <= abs(value) < 1e3:
        return f"{value:.3g}"
    mantissa, exponent = f"{value:.2e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def ratio_verdict(measured: float, thesis: float, *, as_change: bool = False) -> str:
    """The verdict rule (``verdict_rule``): "reproduced" when the measured figure is within the data
    file's factor f = 1.5 of the thesis' figure, "partly" when only the direction agrees
    (ln measured / ln thesis > 0), else "not reproduced". The figure is the ratio (before / after)
    as the thesis states a multiple ("four-fold" against a measured 7.1x is 1.78x off: partly), or
    with ``as_change`` the relative change 1/ratio - 1 as it states a percentage ("about -30 %"
    against a measured -43 % is 1.43x off: reproduced; -2 % is not)."""
    if not (measured > 0 and math.isfinite(measured)) or thesis <= 0 or thesis == 1.0:
        raise ReportError(f"ratio_verdict needs positive ratios and a thesis ratio != 1, got {measured}, {thesis}")
    tolerance = float(_settings()["figure_tolerance_factor"])
    if math.log(measured) / math.log(thesis) <= 0:
        return "not reproduced"
    figure, reference = (1.0 / measured - 1.0, 1.0 / thesis - 1.0) if as_change else (measured, thesis)
    return "reproduced" if 1 / tolerance <= figure / reference <= tolerance else "partly"


def count_verdict(hits: int, total: int) -> str:
    """All of `total` checks hold: reproduced; at least half: partly; fewer: not reproduced."""
    if hits == total:
        return "reproduced"
    return "partly" if 2 * hits >= total else "not reproduced"


# --- the claims -------------------------------------------------------------------------------
ClaimFn = Callable[[_Results], tuple[str, str, str]]  # -> (measured, verdict, why if not reproduced)
_CLAIMS: list[tuple[str, str, str, str, ClaimFn]] = []  # key, source, statement, thesis figure, fn


def _claim(key: str, source: str, statement: str, thesis: str):
    def register(fn: ClaimFn) -> ClaimFn:
        _CLAIMS.append((key, source, statement, thesis, fn))
        return fn
    return register


def _ratios(result: ModelEvalResult, variant: str, reference: str, joints) -> dict[str, float]:
    return {j: result.value(variant, j) / result.value(reference, j) for j in joints}


def _fmt_ratios(ratios: dict[str, float]) -> str:
    return ", ".join(f"{j} {_n(v)}" for j, v in ratios.items())


# Section 5.2.1 (Fig. 5.4), fixed base, PA10 sine.
@_claim("fig5.4-gravity", "5.2.1, Fig. 5.4",
        "\"the S2 and E1 joint control torques are significantly affected by the presence of gravity terms\"",
        "no gravity >> full on S2, E1")
def _gravity_terms(r: _Results):
    ratios = _ratios(r.model_eval("sine", "zero"), "no gravity", "full", ("S2", "E1"))
    significant = float(_settings()["significant_ratio"])
    hits = sum(v >= significant for v in ratios.values())
    return (f"no gravity / full torque WMISE: {_fmt_ratios(ratios)}", count_verdict(hits, 2), WHY_PLANT)


@_claim("fig5.4-friction", "5.2.1, Fig. 5.4", "\"The friction is an important term for each joint\"",
        "no friction >> full, every joint")
def _friction_term(r: _Results):
    result = r.model_eval("sine", "zero")
    ratios = _ratios(result, "no friction", "full", result.joint_names)
    hits = sum(v >= float(_settings()["significant_ratio"]) for v in ratios.values())
    return (f"no friction / full: {_fmt_ratios(ratios)}", count_verdict(hits, len(ratios)), WHY_FRICTION)


@_claim("fig5.4-inertias", "5.2.1, Fig. 5.4",
        "\"Motor inertias are more significant for the wrist joints (E2, W1, W2) and joint inertias for the "
        "base joints (S1, S2, E1)\"", "wrist: no motor inertia > no joint inertia; base: the reverse")
def _inertias(r: _Results):
    result = r.model_eval("sine", "zero")
    motor, joint = result.joint_values("no motor inertia"), result.joint_values("no joint inertia")
    hits = sum(motor[j] > joint[j] for j in WRIST_JOINTS) + sum(joint[j] > motor[j] for j in BASE_JOINTS)
    measured = "; ".join(f"{j}: no motor {_n(motor[j])} / no joint {_n(joint[j])}" for j in result.joint_names)
    return (measured, count_verdict(hits, 6), WHY_INTEGRATION)


@_claim("fig5.4-unity", "5.2.1, Fig. 5.4",
        "\"The replacement of inertia values with a unity matrix mostly affects the lighter wrist joints\"",
        "unity / full larger on the wrist joints")
def _unity(r: _Results):
    result = r.model_eval("sine", "zero")
    ratios = _ratios(result, "unity inertia", "full", result.joint_names)
    wrist = float(np.mean([ratios[j] for j in WRIST_JOINTS]))
    base = float(np.mean([ratios[j] for j in BASE_JOINTS]))
    return (f"unity / full: {_fmt_ratios(ratios)} (mean wrist {_n(wrist)}, base {_n(base)})",
            "reproduced" if wrist > base else "not reproduced", WHY_INTEGRATION)


@_claim("fig5.4-coriolis", "5.2.1, Fig. 5.4 and 5.3",
        "\"The Coriolis and Centrifugal term ... has only a minimal effect on the joint torques for S1 and E1, "
        "and could be considered negligible for all other joints\"", "no C+C ~ full (within 25 %)")
def _coriolis_model(r: _Results):
    result = r.model_eval("sine", "zero")
    ratios = _ratios(result, "no C+C", "full", result.joint_names)
    limit = float(_settings()["negligible_relative_change"])
    hits = sum(abs(v - 1.0) <= limit for v in ratios.values())
    return (f"no C+C / full: {_fmt_ratios(ratios)}", count_verdict(hits, len(ratios)),
            "the simulated torques are nearly noise-free, so the small C+C torque is a large share of the "
            "residual on S1; " + WHY_PLANT)


# Section 5.3 (control experiments on the fixed base, PA10 sine).
@_claim("5.3-grav-frict", "5.3",
        "\"The gravity and friction terms play the most important role in decreasing the angle tracking "
        "errors\"", "PD > grv_PD > grv_frc_PD (angle WMISE)")
def _grav_frict_control(r: _Results):
    pd, grv, frc = (r.angle("zero", "sine", c) for c in ("PD", "grv_PD", "grv_frc_PD"))
    hits = (pd > grv) + (grv > frc)
    return (f"PD {_n(pd)}, grv_PD {_n(grv)}, grv_frc_PD {_n(frc)} (PD / grv_frc_PD = {_n(pd / frc)})",
            count_verdict(hits, 2), WHY_FRICTION)


@_claim("5.3-coriolis-control", "5.3",
        "\"The Coriolis and centrifugal model term in feedback control of the PA10-6CE can be omitted without "
        "significant sacrifice of tracking quality\"", "noCC / FULL ~ 1 (within 25 %)")
def _coriolis_control(r: _Results):
    pairs = (("lin_noCC", "lin_FULL"), ("W-B_noCC", "W-B_FULL"), ("S-L_noCC", "S-L_FULL"))
    ratios = {a: r.angle("zero", "sine", a) / r.angle("zero", "sine", b) for a, b in pairs}
    limit = float(_settings()["negligible_relative_change"])
    hits = sum(v <= 1.0 + limit for v in ratios.values())
    return (", ".join(f"{a}/FULL {_n(v)}" for a, v in ratios.items()), count_verdict(hits, 3), WHY_PLANT)


@_claim("5.3-wb-noise", "5.3 and 8.4.2",
        "\"good immunity of the Wen-Bayard to measurement noise\"; \"Wen-Bayard controllers generate less torque "
        "noise energy than the Slotine-Li\"", "WMCNR W-B < S-L")
def _wb_noise(r: _Results):
    pairs = (("W-B_FULL", "S-L_FULL"), ("W-B_noCC", "S-L_noCC"), ("W-B_FULL_adap", "S-L_FULL_adap"))
    values = [(a, r.noise("zero", "sine", a), b, r.noise("zero", "sine", b)) for a, b in pairs]
    hits = sum(wa < wb for _, wa, _, wb in values)
    return ("; ".join(f"{a} {_n(wa)} vs {b} {_n(wb)}" for a, wa, b, wb in values), count_verdict(hits, 3),
            "the emulated velocity noise (pa10_sim) is white; the real one and its effect on the "
            "Slotine-Li sliding term differ")


# Section 7.5 / 7.4 (model on the moving base, PID experiment).
_FAST, _SLOW = ("sine", "sin_r2p0"), ("ssine", "sin_r2p2")


@_claim("7.5-gravity", "7.5 (Tables 7.1-7.12)",
        "\"The gravity term significantly improves the model for any tested trajectory\"",
        "no platform >> no mPV no mPF on S1, S2, E1 (Table 7.1: 4.2x, 3.3x, 3.1x)")
def _platform_gravity(r: _Results):
    parts, hits = [], 0
    for case in (_FAST, _SLOW):
        ratios = _ratios(r.model_eval(*case), "no platform", "no mPV no mPF", BASE_JOINTS)
        hits += sum(v >= float(_settings()["significant_ratio"]) for v in ratios.values())
        parts.append(f"{case[1]}: {_fmt_ratios(ratios)}")
    return ("no platform / no mPV no mPF: " + "; ".join(parts), count_verdict(hits, 6), WHY_PLANT)


@_claim("7.5-pf", "7.5, 7.4.2",
        "\"The PF term ... improves the model mostly for fast changing (containing high angular accelerations) "
        "trajectories\"", "no mPF / full > 1, larger on roll sin (T 2.25 s) than roll+pitch equal periods (4.5 s)")
def _pf_term(r: _Results):
    fast = _ratios(r.model_eval(*_FAST), "no mPF", "full model", BASE_JOINTS)
    slow = _ratios(r.model_eval(*_SLOW), "no mPF", "full model", BASE_JOINTS)
    mean_fast, mean_slow = float(np.mean(list(fast.values()))), float(np.mean(list(slow.values())))
    hits = (mean_fast > 1.0) + (mean_slow >= 1.0) + (mean_fast > mean_slow)
    return (f"no mPF / full, mean S1-E1: fast {_n(mean_fast)} ({_fmt_ratios(fast)}), slow {_n(mean_slow)}",
            count_verdict(hits, 3), WHY_PLANT)


@_claim("7.5-pv", "7.5", "\"The PV term has the least contribution ... in any case\"",
        "abs(no mPV - full) smallest of the platform terms on S1, S2, E1")
def _pv_term(r: _Results):
    parts, hits = [], 0
    for case in (_FAST, _SLOW):
        result = r.model_eval(*case)
        change = {v: sum(abs(result.value(v, j) - result.value("full model", j)) for j in BASE_JOINTS)
                  for v in ("no mPV", "no mPF", "no platform")}
        hits += change["no mPV"] < min(change["no mPF"], change["no platform"])
        parts.append(f"{case[1]}: " + ", ".join(f"{v} +{_n(c)}" for v, c in change.items()))
    return ("sum over S1-E1 of the WMISE change from full: " + "; ".join(parts), count_verdict(hits, 2), WHY_PLANT)


@_claim("7.4-wrist", "7.4.1",
        "\"Joints E2, W1 and W2 can be considered to be unaffected by the platform model\"",
        "wrist WMISE within 25 % across the variants")
def _wrist_unaffected(r: _Results):
    parts, hits = [], 0
    limit = float(_settings()["negligible_relative_change"])
    for case in (_FAST, _SLOW):
        result = r.model_eval(*case)
        for j in WRIST_JOINTS:
            column = [result.value(v, j) for v in result.variants]
            spread = max(column) / min(column) - 1.0
            hits += spread <= limit
            parts.append(f"{case[1]} {j} +{spread:.0%}")
    return ("max/min - 1 over the variants: " + ", ".join(parts), count_verdict(hits, 6), WHY_PLANT)


@_claim("7.1-ordering", "Tables 7.1-7.12",
        "ordering of the model variants by torque WMISE (S1+S2+E1)",
        "full < no mPV < no mPF < no mPV no mPF < no platform (Table 7.1)")
def _ordering(r: _Results):
    expected = ("full model", "no mPV", "no mPF", "no mPV no mPF", "no platform")
    parts, hits, total = [], 0, 0
    for case in (_FAST, _SLOW):
        result = r.model_eval(*case)
        sums = {v: sum(result.value(v, j) for j in BASE_JOINTS) for v in expected}
        order = sorted(expected, key=lambda variant: sums[variant])
        hits += sum(sums[a] < sums[b] for a, b in itertools.pairwise(expected))
        total += len(expected) - 1
        parts.append(f"{case[1]}/{case[0]}: " + " < ".join(order))
    return ("; ".join(parts), count_verdict(hits, total),
            "in the thesis too the order of no mPF and no mPV no mPF swaps on some tables (7.6, 7.8); " + WHY_PLANT)


# Section 8.4.1 angle tracking.
_ADAPTIVE = "_adap"


@_claim("8.4.1-adaptive-best", "8.4.1, Fig. 8.1 and 8.5.1",
        "\"The adaptive controllers ... perform best, even though the gravity vector is constant\" (zero platform)",
        "best four of Fig. 8.1 all adaptive: W-B_FULL_adap, grv_frc_sat_sl_adap, grv_frc_PD_adap, W-B_noCC_adap")
def _adaptive_best(r: _Results):
    ranking = r.ranking("wmise", "zero", "sine")
    top = [c for c, _ in ranking[:4]]
    hits = sum(_ADAPTIVE in c for c in top)
    return (f"best four: {', '.join(f'{c} {_n(v)}' for c, v in ranking[:4])}", count_verdict(hits, 4),
            "the simulated plant's unmodelled dynamics (the thesis' explanation of the adaptive gain) are "
            "guessed; " + WHY_PLANT)


@_claim("8.4.1-wb-adaptive", "8.4.1", "\"The angle WMISE is twice as small for the adaptive version of the "
        "Wen-Bayard controller compared to the constant (actual) gravity based Wen-Bayard controller\"",
        "W-B_FULL / W-B_FULL_adap = 2 (zero platform)")
def _wb_adaptive(r: _Results):
    ratio = r.angle("zero", "sine", "W-B_FULL") / r.angle("zero", "sine", "W-B_FULL_adap")
    return (f"W-B_FULL / W-B_FULL_adap = {_n(ratio)}",
            ratio_verdict(ratio, _settings()["thesis"]["wb_const_over_adap"]), WHY_PLANT)


@_claim("8.4.1-sl-adaptive", "8.4.1", "\"The ratio for the Slotine-Li controllers is 1.5\"",
        "S-L_FULL / S-L_FULL_adap = 1.5 (zero platform)")
def _sl_adaptive(r: _Results):
    ratio = r.angle("zero", "sine", "S-L_FULL") / r.angle("zero", "sine", "S-L_FULL_adap")
    return (f"S-L_FULL / S-L_FULL_adap = {_n(ratio)}",
            ratio_verdict(ratio, _settings()["thesis"]["sl_const_over_adap"]), WHY_PLANT)


@_claim("8.4.1-linearisation", "8.4.1, Fig. 8.1",
        "\"the version based on the roll/pitch sensor is marginally better than the static gravity controller, "
        "and the one based on a noisy accelerometer reading is the worst from this set\"",
        "lin_FULL_s_rp <= lin_FULL < lin_FULL_s_acc (zero platform)")
def _linearisation(r: _Results):
    const, rp, acc = (r.angle("zero", "sine", c) for c in ("lin_FULL", "lin_FULL_s_rp", "lin_FULL_s_acc"))
    hits = (rp <= const) + (acc > max(const, rp))
    return (f"lin_FULL {_n(const)}, lin_FULL_s_rp {_n(rp)}, lin_FULL_s_acc {_n(acc)}", count_verdict(hits, 2),
            WHY_SENSORS)


@_claim("8.4.1-sliding", "8.4.1, Fig. 8.1", "\"The non-saturated sliding based controller is the poorest scheme\"",
        "grv_frc_slid worst of the model-based set (zero platform)")
def _sliding(r: _Results):
    robust = ("PD", "grv_PD", "PA10_vel")  # excluded from Fig. 8.1 (its footnote 3)
    ranking = [(c, v) for c, v in r.ranking("wmise", "zero", "sine") if c not in robust]
    worst = ranking[-1]
    return (f"worst: {worst[0]} {_n(worst[1])}; grv_frc_slid {_n(r.angle('zero', 'sine', 'grv_frc_slid'))}, "
            f"rank {[c for c, _ in ranking].index('grv_frc_slid') + 1} of {len(ranking)}",
            "reproduced" if worst[0] == "grv_frc_slid" else "not reproduced", WHY_PLANT)


@_claim("8.4.1-sl-vs-wb", "8.4.1 and 8.5.2",
        "\"The Slotine-Li controllers, on average, perform worse than the Wen-Bayard\"; \"The Wen-Bayard "
        "controllers outperformed the Slotine-Li ones\"", "mean angle WMISE S-L > W-B")
def _sl_vs_wb(r: _Results):
    parts, hits, total = [], 0, 0
    for platform, arm in (("zero", "sine"), ("sin_r0p2", "sine"), ("sin_r0p2", "ssine"), ("sea_all_2", "sine")):
        names = r.controllers(platform, arm)
        wb = [r.angle(platform, arm, c) for c in names if c.startswith("W-B")]
        sl = [r.angle(platform, arm, c) for c in names if c.startswith("S-L")]
        if not wb or not sl:
            continue
        total += 1
        hits += np.mean(sl) > np.mean(wb)
        parts.append(f"{platform}/{arm}: W-B {_n(float(np.mean(wb)))}, S-L {_n(float(np.mean(sl)))}")
    if not total:
        raise _Missing("no W-B and S-L runs")
    return ("mean angle WMISE: " + "; ".join(parts), count_verdict(hits, total),
            "the velocity noise that the thesis says the Slotine-Li passes through is emulated (white, pa10_sim)")


@_claim("8.4.1-pitch-adaptive", "8.4.1, Fig. 8.2",
        "\"For the ssine trajectory the adaptive controllers outperform the accelerometer based ones\" (pitch sine)",
        "X_adap < X_s_acc for grv_frc_PD, W-B_FULL, S-L_FULL")
def _pitch_adaptive(r: _Results):
    families = ("grv_frc_PD", "W-B_FULL", "S-L_FULL")
    values = [(f, r.angle("sin_r0p2", "ssine", f + "_adap"), r.angle("sin_r0p2", "ssine", f + "_s_acc"))
              for f in families]
    hits = sum(a < s for _, a, s in values)
    return ("; ".join(f"{f}: adap {_n(a)} vs s_acc {_n(s)}" for f, a, s in values), count_verdict(hits, 3),
            WHY_SENSORS)


_FIG85 = ("sin_r1p2_pi2", "ssine")


def _fig85(r: _Results, a: str, b: str, key: str, joints=SUM_JOINTS):
    ratio = r.angle(*_FIG85, a, joints) / r.angle(*_FIG85, b, joints)
    return ratio, ratio_verdict(ratio, _settings()["thesis"][key], as_change=key in _settings()["stated_as_change"])


@_claim("8.4.1-pd-vs-grv-frc", "8.4.1 beside Fig. 8.5",
        "\"with the introduction of gravity and friction models (based on constant gravity vector) the error "
        "reduces ten-fold\" (S2 and E1 in Fig. 8.5)", "PD / grv_frc_PD = 10")
def _pd_vs_grv_frc(r: _Results):
    total, verdict = _fig85(r, "PD", "grv_frc_PD", "pd_over_grv_frc_pd")
    s2, _ = _fig85(r, "PD", "grv_frc_PD", "pd_over_grv_frc_pd", ("S2",))
    e1, _ = _fig85(r, "PD", "grv_frc_PD", "pd_over_grv_frc_pd", ("E1",))
    return (f"PD / grv_frc_PD: S1+S2+E1 {_n(total)}, S2 {_n(s2)}, E1 {_n(e1)}", verdict, WHY_FRICTION)


@_claim("8.4.1-rp", "8.4.1 beside Fig. 8.5",
        "\"it further reduces by approximately 30% when deriving the gravity values from the roll+pitch "
        "clinometers\"", "grv_frc_PD -> grv_frc_PD_s_rp: -30 % (ratio 1.43)")
def _rp(r: _Results):
    ratio, verdict = _fig85(r, "grv_frc_PD", "grv_frc_PD_s_rp", "grv_frc_pd_over_s_rp")
    return (f"grv_frc_PD / grv_frc_PD_s_rp = {_n(ratio)} ({1 / ratio - 1:+.0%} change)",
            verdict, WHY_SENSORS)


@_claim("8.4.1-acc", "8.4.1 beside Fig. 8.5", "\"Accelerometer sensors reduce the figure by another 30%\"",
        "grv_frc_PD_s_rp -> grv_frc_PD_s_acc: -30 % (ratio 1.43)")
def _acc(r: _Results):
    ratio, verdict = _fig85(r, "grv_frc_PD_s_rp", "grv_frc_PD_s_acc", "s_rp_over_s_acc")
    return (f"grv_frc_PD_s_rp / grv_frc_PD_s_acc = {_n(ratio)} ({1 / ratio - 1:+.0%} change)", verdict,
            WHY_SENSORS)


@_claim("8.4.1-adap", "8.4.1 beside Fig. 8.5",
        "\"the adaptive gravity algorithm gives a further four-fold tracking error reduction\"",
        "grv_frc_PD_s_acc / grv_frc_PD_adap = 4")
def _adap(r: _Results):
    ratio, verdict = _fig85(r, "grv_frc_PD_s_acc", "grv_frc_PD_adap", "s_acc_over_adap")
    return (f"grv_frc_PD_s_acc / grv_frc_PD_adap = {_n(ratio)}", verdict,
            "the thesis ascribes the adaptive gain to unmodelled dynamics of the real arm (harmonic-drive "
            "compliance, 8.5.4), which the plant only guesses; " + WHY_SENSORS)


@_claim("8.4.1-pd-vs-adap", "8.4.1, Fig. 8.5",
        "\"the PD controller angle WMISE are two orders of magnitude higher than the adaptive controller using "
        "only gravity and friction models with PD error feedback\"", "PD / grv_frc_PD_adap = 100")
def _pd_vs_adap(r: _Results):
    ratio, verdict = _fig85(r, "PD", "grv_frc_PD_adap", "pd_over_adap")
    return (f"PD / grv_frc_PD_adap = {_n(ratio)}", verdict, WHY_PLANT)


@_claim("8.4.1-vessel", "8.4.1, Fig. 8.4",
        "\"The adaptive controllers still perform best of all (even in conditions not considered in the design "
        "step)\" (vessel at sea, 6-DOF)", "best controller adaptive")
def _vessel(r: _Results):
    ranking = r.ranking("wmise", "sea_all_2", "sine")
    best = ranking[0]
    return (f"ranking: {', '.join(f'{c} {_n(v)}' for c, v in ranking)}",
            "reproduced" if _ADAPTIVE in best[0] else "not reproduced", WHY_PLANT)


# Section 8.4.2 control noise.
@_claim("8.4.2-lowest-noise", "8.4.2, Figs. 8.6-8.9",
        "\"The lowest noise energy occurs for the feedback linearisation algorithm\"",
        "lowest WMCNR (S1+S2+E1): a lin_* controller")
def _lowest_noise(r: _Results):
    ranking = r.ranking("wmcnr", "zero", "sine")
    best = ranking[0]
    return (f"lowest WMCNR: {best[0]} {_n(best[1])}; then {', '.join(f'{c} {_n(v)}' for c, v in ranking[1:4])}",
            "reproduced" if best[0].startswith("lin_") else "not reproduced",
            "the emulated torque and velocity noise (pa10_sim) set the WMCNR floor, not the controllers' own "
            "high-frequency content as on the real arm")


@_claim("8.4.2-accelerometer-noise", "8.4.2",
        "\"Accelerometer sensor measurements generate additional noise energy in comparison to adaptation or "
        "roll+pitch sensors\"", "WMCNR X_s_acc > X_s_rp and > X_adap (pitch sine)")
def _accelerometer_noise(r: _Results):
    parts, hits, total = [], 0, 0
    for family in ("grv_frc_PD", "W-B_FULL"):
        for arm in ("sine", "ssine"):
            acc, rp, adap = (r.noise("sin_r0p2", arm, family + s) for s in ("_s_acc", "_s_rp", "_adap"))
            hits += (acc > rp) + (acc > adap)
            total += 2
            parts.append(f"{family}/{arm}: s_acc {_n(acc)}, s_rp {_n(rp)}, adap {_n(adap)}")
    return ("; ".join(parts), count_verdict(hits, total), WHY_SENSORS)


@_claim("8.4.2-dynamic-base", "8.4.2", "\"More dynamic base trajectories result in less relative torque noise\"",
        "mean WMCNR on pitch sine < on the zero platform (same controllers, PA10 sine)")
def _dynamic_base(r: _Results):
    common = [c for c in r.controllers("zero", "sine") if c in r.controllers("sin_r0p2", "sine")]
    if not common:
        raise _Missing("no controller run on both zero and sin_r0p2")
    zero = float(np.mean([r.noise("zero", "sine", c) for c in common]))
    moving = float(np.mean([r.noise("sin_r0p2", "sine", c) for c in common]))
    return (f"mean WMCNR of {', '.join(common)}: zero {_n(zero)}, pitch sine {_n(moving)}",
            "reproduced" if moving < zero else "not reproduced",
            "cause not established here: the emulated plant adds torque noise of fixed size whatever the motion, "
            "and the emulated platform (33 Hz commands, pa10 base motion extrapolated per 2 ms step) may add "
            "high-frequency base forcing that the real platform's smooth motion did not")


@_claim("8.4.2-adaptive-middle", "8.4.2 and 8.5.1",
        "\"Adaptive gravity based controllers are generally scattered in the middle of the relative torque noise "
        "ranking\"; \"Adaptive controllers deliver ... average torque noise generation\"",
        "adaptive controllers' mean WMCNR rank in the middle third")
def _adaptive_middle(r: _Results):
    ranking = [c for c, _ in r.ranking("wmcnr", "zero", "sine")]
    ranks = [i / (len(ranking) - 1) for i, c in enumerate(ranking) if _ADAPTIVE in c]
    if not ranks:
        raise _Missing("no adaptive controller on the zero platform")
    mean = float(np.mean(ranks))
    return (f"adaptive ranks (0 = least noise, 1 = most) {', '.join(f'{x:.2f}' for x in ranks)}; mean {mean:.2f}",
            "reproduced" if 1 / 3 <= mean <= 2 / 3 else "not reproduced", WHY_PLANT)


# Section 8.5 and Table 8.2.
@_claim("8.5-velocities", "8.5.2, Table 8.2",
        "\"the sine trajectory velocities are within 55-126% of the PA10-6CE rated velocities ... and the torques "
        "do not saturate\"", "max abs(qd_d) / rated: S1 126 %, S2 98 %, E1 55 %; no saturation")
def _velocities(r: _Results):
    from pa10_dynamics import PA10Model

    run = r.model_eval("sine", "zero").experiment
    if run is None:
        raise _Missing("the model evaluation kept no experiment run")
    params = PA10Model().params
    fraction = np.max(np.abs(run.reference_velocity), axis=0) / params.rated_velocity
    torque = np.max(np.abs(run.command_torque), axis=0) / params.rated_torque
    thesis = _settings()["thesis"]["sine_velocity_fraction"]
    tolerance = float(_settings()["negligible_relative_change"])
    hits = sum(abs(f / t - 1.0) <= tolerance for f, t in zip(fraction[:3], thesis)) + bool(np.all(torque < 1.0))
    return (f"max abs(qd_d) / rated: S1 {fraction[0]:.0%}, S2 {fraction[1]:.0%}, E1 {fraction[2]:.0%}; "
            f"PID peak abs(u) / rated torque up to {float(np.max(torque)):.0%}", count_verdict(hits, 4),
            "a run shorter than the trajectory periods (--quick) does not reach the peak velocities")


@_claim("8.4.3-convergence", "8.4.3, Figs. 8.10-8.13",
        "\"The gravity estimates reach the actual values within 1.5 s for the sine trajectory and within 1.8 s for "
        "the ssine\" (from the wrong start (5.66, -5.66, -5.66))", "1.5 s (sine), 1.8 s (ssine)")
def _convergence(r: _Results):
    """First time the adaptive estimate comes within tolerance of the true gravity, from the thesis'
    deliberately wrong start, on a level base (in-process runs of their own: a start option)."""
    from pa10_lab.lab import ExperimentConfig, run_in_process

    c = _settings()["convergence"]
    duration = min(float(c["duration_s"]), r.inputs.duration_s)
    g_true = np.array([0.0, 0.0, -float(c["gravity_mps2"])])
    times, parts = {}, []
    for arm in c["thesis_s"]:
        config = ExperimentConfig(controller=c["controller"], arm=arm, platform="zero", duration_s=duration,
                                  seed=r.inputs.seed, plant=r.inputs.plant,
                                  controller_params=(("adaptation_start_mps2", tuple(c["wrong_start_mps2"])),))
        run = run_in_process(config)
        assert run.gravity_estimate is not None and run.gravity_stamp_s is not None   # the lab records them
        inside = np.linalg.norm(run.gravity_estimate - g_true, axis=1) < float(c["tolerance_mps2"])
        times[arm] = float(run.gravity_stamp_s[np.argmax(inside)]) if inside.any() else math.inf
        parts.append(f"{arm} {times[arm]:.2f} s" if inside.any() else f"{arm} not within {duration:g} s")
    factor = float(_settings()["figure_tolerance_factor"])
    within = [1.0 / factor <= times[a] / t <= factor for a, t in c["thesis_s"].items() if math.isfinite(times[a])]
    verdict = ("reproduced" if len(within) == len(times) and all(within)
               else "partly" if any(within) else "not reproduced")
    why = ("" if verdict == "reproduced" else
           f"a run of {duration:g} s is too short to converge" if not any(math.isfinite(t) for t in times.values())
           else "the estimate also absorbs the plant's unmodelled payload and mass errors")
    return (f"{c['controller']} from {tuple(c['wrong_start_mps2'])}, first within {c['tolerance_mps2']} m/s^2: "
            + ", ".join(parts), verdict, why)


def evaluate_claims(inputs: ReportInputs) -> list[Claim]:
    """Every claim of the thesis (this module, in order) against `inputs`."""
    results = _Results(inputs)
    claims = []
    for key, source, statement, thesis, fn in _CLAIMS:
        try:
            measured, verdict, why = fn(results)
        except (_Missing, ModelEvalError, ReportError) as error:  # a figure that cannot be formed
            claims.append(Claim(key, source, statement, thesis, "-", "not evaluated", str(error).strip("'\"")))
            continue
        claims.append(Claim(key, source, statement, thesis, measured, verdict, "" if verdict == "reproduced" else why))
    return claims


def claim_keys() -> tuple[str, ...]:
    return tuple(key for key, *_ in _CLAIMS)


# --- output -------------------------------------------------------------------------------------
def render_report(inputs: ReportInputs, claims: Sequence[Claim], plots: Sequence[Path] = (), *,
                  quick: bool = False) -> str:
    """REPORT.md: the claims table, the model evaluations, the Appendix E/F tables and the plots."""
    counts = {v: sum(c.verdict == v for c in claims) for v in VERDICTS}
    lines = ["# Reproduction report: Wronka (2010) against this simulation", "",
             f"Every run {inputs.duration_s:g} s of simulated time, seed {inputs.seed}"
             f"{' (--quick: short runs, figures are a smoke test, not a reproduction)' if quick else ''}; "
             f"{len({r.run for r in inputs.rows})} campaign runs, {len(inputs.evals)} model evaluations. "
             "Angle figures: S1+S2+E1 sum of angle WMISE (eq. 5.22); noise: the same sum of WMCNR (eq. 5.23); "
             "model figures: torque WMISE of the PID-controlled model against the filtered PID experiment "
             "(sections 5.2.1, 7.4).", "",
             f"Plant: {inputs.plant or 'default (pa10_sim/data/plant.yaml)'}.", "",
             "Verdicts: " + ", ".join(f"{counts[v]} {v}" for v in VERDICTS) + ". " + verdict_rule(), "",
             "## Conclusions of the thesis and the figures measured here", "",
             "| # | section | thesis says | thesis figure | measured here | verdict | why not (if not reproduced) |",
             "|---|---|---|---|---|---|---|"]
    for i, c in enumerate(claims, 1):
        cells = [str(i), c.source, c.statement, c.thesis, c.measured, f"**{c.verdict}**", c.why]
        lines.append("| " + " | ".join(cell.replace("|", "/").replace("\n", " ") for cell in cells) + " |")
    if inputs.errors:
        lines += ["", "## Runs that failed", ""] + [f"- {e}" for e in inputs.errors]
    lines += ["", *fidelity_section(inputs.rows)]
    lines += ["", "## Model evaluation (Fig. 5.4, Tables 7.1-7.12 layout)", ""]
    for (arm, platform), result in inputs.evals.items():
        lines += [result.to_markdown(thesis_table(arm, platform)), ""]
    # rows_to_markdown's own "## " headings become sub-headings of this section
    tables = ("\n" + rows_to_markdown(inputs.rows)).replace("\n## ", "\n### ").lstrip("\n")
    lines += ["## Appendix E and F tables of the runs", "", tables]
    if plots:
        lines += ["## Plots", ""] + [f"![{p.stem}](plots/{p.name})" for p in plots]
    return "\n".join(lines) + "\n"


def verdict_rule() -> str:
    """The rule every verdict holds to, stated in the report (numbers from the data file)."""
    f = float(_settings()["figure_tolerance_factor"])
    return (f"Rule: a figure is reproduced when it is within a factor {f:g} of the thesis' figure "
            f"(1/{f:g} <= measured / thesis <= {f:g}; the figure as the thesis states it: a multiple as the ratio, "
            "a percentage as the change, so 'four-fold' against 7.1x is not, 'about -30 %' against -43 % is), "
            "partly when only its direction agrees; an ordering claim is reproduced when the ordering holds "
            "(all its checks; partly for at least half of them).")


def fidelity_section(rows: Sequence[ResultRow]) -> list[str]:
    """Markdown lines: the fidelity of this report's campaign to the real arm (pa10_fidelity:
    Appendix E cell by cell, training tables E.1-E.6 and held-out E.7-E.14 apart). The report's
    campaign covers only the cells its claims need: the figures are of those cells (the full
    matrix: `pa10 campaign --controllers all --platforms all --arms all`, then `pa10 fidelity`)."""
    from pa10_fidelity import compare, results_from_rows

    lines = ["## Fidelity to the real arm (Appendix E, angle WMISE cell by cell)", "",
             "r = log10(sim / real) per cell; median factor = 10^median|r|; bias = median r (negative: the "
             "simulation tracks better than the real arm); Spearman: of the controller rankings by S1+S2+E1 per "
             "table, mean over the tables with at least three controllers. PA10_vel left out.", ""]
    report = compare(results_from_rows(rows, "this report's campaign"))
    lines += ["| split | cells | median factor | within 2x | within 3x | bias | Spearman (S1+S2+E1) | tables ranked |",
              "|---|---|---|---|---|---|---|---|"]
    for split, title in (("train", "training (E.1-E.6)"), ("heldout", "held-out (E.7-E.14)"), ("all", "all")):
        s = report.summary(split)
        f = s.figures
        ranked = sum(t.spearman_base is not None for t in report.tables_of(split))
        lines.append(f"| {title} | {f.cells} | {_fmt(f.median_factor, '{:.2f}')} | {_fmt(f.within_2x, '{:.0%}')} | "
                     f"{_fmt(f.within_3x, '{:.0%}')} | {_fmt(f.bias, '{:+.2f}')} | "
                     f"{_fmt(s.mean_spearman_base, '{:.2f}')} | {ranked} |")
    return lines + [""]


def _fmt(value: float | None, fmt: str) -> str:
    return "n/a" if value is None else fmt.format(value)


def plot_model_eval(result: ModelEvalResult, out_dir: Path) -> Path:
    """Grouped bars of torque WMISE per joint (variants side by side), like Figs. 7.4, 7.7, 7.10."""
    from . import plots  # sets the Agg backend

    figure, axis = plots.plt.subplots(figsize=(9, 4.5))
    x = np.arange(len(result.joint_names))
    width = 0.8 / len(result.variants)
    for i, variant in enumerate(result.variants):
        axis.bar(x + (i - (len(result.variants) - 1) / 2) * width, result.wmise[i], width, label=variant)
    axis.set_yscale("log")
    axis.set_xticks(x, result.joint_names)
    axis.set_ylabel("torque WMISE")
    axis.set_title(f"model variants, PID experiment, PA10 {result.arm}, platform {result.platform}")
    axis.legend(fontsize="small", ncol=2)
    path = out_dir / f"model_eval_{result.arm}_{result.platform}.png"
    figure.tight_layout()
    figure.savefig(path, dpi=90)
    plots.plt.close(figure)
    return path


def write_report(out_dir, *, duration_s: float | None = None, quick: bool = False, jobs: int = 2, seed: int = 0,
                 progress: bool = False, plant: str | None = None) -> Path:
    """Run everything the claims need and write DIR/REPORT.md, results.csv, model_eval.csv, plots/."""
    settings = _settings()
    if duration_s is None:
        duration_s = float(settings["quick_duration_s"] if quick else settings["duration_s"])
    inputs = collect(duration_s, seed, jobs, progress, plant)
    claims = evaluate_claims(inputs)
    out = Path(out_dir)
    (out / "plots").mkdir(parents=True, exist_ok=True)
    (out / "results.csv").write_text(rows_to_csv(inputs.rows))
    (out / "model_eval.csv").write_text("".join(
        result.to_csv() if i == 0 else result.to_csv().split("\n", 1)[1]
        for i, result in enumerate(inputs.evals.values())))
    written: list[Path] = []
    if inputs.rows:
        from .plots import plot_bars

        for metric in ("wmise", "wmcnr"):
            written += plot_bars(inputs.rows, out / "plots", metric)
    written += [plot_model_eval(result, out / "plots") for result in inputs.evals.values()]
    path = out / "REPORT.md"
    path.write_text(render_report(inputs, claims, written, quick=quick))
    return path


__all__ = [
    "VERDICTS",
    "Claim",
    "ReportError",
    "ReportInputs",
    "claim_keys",
    "collect",
    "count_verdict",
    "evaluate_claims",
    "fidelity_section",
    "plot_model_eval",
    "ratio_verdict",
    "render_report",
    "report_configs",
    "verdict_rule",
    "write_report",
]
