"""Model evaluation by PID control (issue 5 section 3; thesis sections 5.2.1 and 7.4).

How the thesis did it (section 5.2.1): "the PA10 manipulator and the model in Matlab were
controlled in a closed-loop configuration using a PID controller ... the resulting control torques
are compared"; section 7.4 repeats it on the moving platform: the arm "is controlled with a PID
controller, and all the manipulator control variables and the platform trajectory are recorded.
The derived equations ... have been used in a Matlab simulation ... The simulation results have
been compared to filtered (figure 5.3) experimental torques using the WMISE (equation 5.22)".

So a model variant is *simulated in closed loop*, not evaluated by inverse dynamics along the
measured path: here

- the experiment is ``run_in_process`` of the PID (Table 5.1 gains) on the true plant (the
  plant effects of pa10_sim: payload, parameter errors, compliance, noise; None = its defaults);
- each variant is ``run_in_process`` of the same PID, reference, platform trajectory and seed on a
  clean plant (``plant_effects=()``) whose model is ``PA10Model(terms=variant)``: the plant then
  integrates exactly that model (with the Appendix C stiction, limits and saturation, like the
  thesis' solver). The platform emulator is deterministic in the platform trajectory and seed and
  does not depend on the arm, so the model sees the very platform motion of the experiment
  (PF, PV and g_p from the true platform-centre motion, as lab.py builds it);
- per joint, torque WMISE (eq. 5.22) with x = the experiment's commanded torque low-passed by
  the section 5.2 filter (zero-phase 9th-order Butterworth, Fig. 5.3) and y = the variant's
  commanded torque (the simulation has no control noise to filter, as in the thesis).

Variant sets (data/model_eval_report.yaml): "fixed" = Fig. 5.4, "moving" = Tables 7.1-7.12.
"""
from __future__ import annotations

import csv
import io
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources

import numpy as np
import yaml

from pa10_dynamics import JOINT_NAMES, ModelTerms, PA10Model
from pa10_fidelity.torque import EXPERIMENT_CONTROLLER
from pa10_lab.lab import ExperimentConfig, ExperimentError, run_in_process
from pa10_metrics import MetricsError
from pa10_metrics import run as run_metrics
from pa10_metrics.run import RunData

from .errors import ModelEvalError


@lru_cache(maxsize=1)
def load_data() -> dict:
    """data/model_eval_report.yaml (model evaluation and report numbers, with their sources)."""
    text = resources.files("pa10_analysis").joinpath("data/model_eval_report.yaml").read_text()
    return yaml.safe_load(text)


def variant_sets() -> dict[str, dict[str, ModelTerms]]:
    """{"fixed": {variant name: ModelTerms}, "moving": {...}} in the thesis' row order."""
    sets = {}
    for set_name, variants in load_data()["model_eval"]["variant_sets"].items():
        sets[set_name] = {name: ModelTerms(**switches) for name, switches in variants.items()}
    return sets


def default_variant_set(platform: str) -> str:
    """"fixed" on the level platform (Fig. 5.4), "moving" on any moving one (Tables 7.1-7.12)."""
    return "fixed" if platform == load_data()["model_eval"]["fixed_base_platform"] else "moving"


def torque_wmise(experiment: RunData, simulation: RunData) -> np.ndarray:
    """pa10_metrics.run.torque_wmise (the experiment's filtered commanded torque against the
    simulation's), its MetricsError as a ModelEvalError."""
    try:
        return run_metrics.torque_wmise(experiment, simulation)
    except MetricsError as error:
        raise ModelEvalError(f"torque WMISE of {simulation.name}: {error}") from None


@dataclass(frozen=True)
class ModelEvalResult:
    """Torque WMISE per model variant (rows, thesis order) and joint (columns, S1..W2)."""

    arm: str
    platform: str
    variant_set: str
    duration_s: float
    seed: int
    variants: tuple[str, ...]
    joint_names: tuple[str, ...]
    wmise: np.ndarray  # (variants, joints), dimensionless
    experiment: RunData | None = field(default=None, repr=False, compare=False)  # the PID run itself

    def value(self, variant: str, joint: str) -> float:
        try:
            return float(self.wmise[self.variants.index(variant), self.joint_names.index(joint)])
        except ValueError:
            raise ModelEvalError(f"no variant {variant!r} / joint {joint!r}; variants: {', '.join(self.variants)}; "
                                 f"joints: {', '.join(self.joint_names)}") from None

    def joint_values(self, variant: str) -> dict[str, float]:
        return {joint: self.value(variant, joint) for joint in self.joint_names}

    def to_markdown(self, thesis: dict | None = None) -> str:
        """The thesis' layout (Tables 7.1-7.12, Fig. 5.4): variants as rows, joints as columns;
        with `thesis` ({variant: 6 values, "source": ...}) the thesis' row beside each."""
        header = ("| model \\ joint | " + " | ".join(self.joint_names) + " |\n"
                  "|---|" + "---|" * len(self.joint_names) + "\n")
        lines = [f"Torque WMISE (eq. 5.22), experiment: PID, PA10: {self.arm}, PLAT: {self.platform}, "
                 f"{self.duration_s:g} s, seed {self.seed} ({self.variant_set}-base variants).\n", header.rstrip("\n")]
        for i, variant in enumerate(self.variants):
            lines.append(f"| {variant} | " + " | ".join(f"{v:.5f}" for v in self.wmise[i]) + " |")
            if thesis and variant in thesis:
                lines.append(f"| *{thesis.get('source', 'thesis')}* | " +
                             " | ".join(f"*{v:.5f}*" for v in thesis[variant]) + " |")
        return "\n".join(lines) + "\n"

    def to_csv(self) -> str:
        """CSV: arm,platform,variant,joint,torque_wmise (one row per variant and joint)."""
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(("arm", "platform", "variant", "joint", "torque_wmise"))
        for i, variant in enumerate(self.variants):
            for j, joint in enumerate(self.joint_names):
                writer.writerow((self.arm, self.platform, variant, joint, f"{self.wmise[i, j]:.6e}"))
        return out.getvalue()


def thesis_table(arm: str, platform: str) -> dict | None:
    """The thesis' table for this case, if the data file has it (e.g. Table 7.1 for sine/sin_r2p0)."""
    return load_data()["model_eval"]["thesis_tables"].get(f"{arm}/{platform}")


def _simulate(config: ExperimentConfig, terms: ModelTerms | None) -> RunData:
    """The experiment (terms None: the true plant) or one model variant (a clean plant of it)."""
    if terms is None:
        return run_in_process(config)
    return run_in_process(config, PA10Model(terms=terms))


def evaluate_models(arm: str = "sine", platform: str = "sin_r2p0", *, duration_s: float = 20.0, seed: int = 0,
                    variant_set: str | None = None, plant_effects: tuple | None = None, plant: str | None = None,
                    jobs: int = 1) -> ModelEvalResult:
    """Run the PID experiment and every variant of `variant_set` (None: by platform) in closed loop,
    and compare their torques (module docstring). plant: the experiment's (the true arm's) plant, a
    preset or a plant file (ExperimentConfig.plant). jobs > 1 runs the simulations in processes."""
    variant_set = variant_set or default_variant_set(platform)
    sets = variant_sets()
    if variant_set not in sets:
        raise ModelEvalError(f"unknown variant set {variant_set!r}; valid: {', '.join(sets)}")
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ModelEvalError(f"jobs must be an integer >= 1, got {jobs!r}")
    controller = EXPERIMENT_CONTROLLER
    try:
        experiment = ExperimentConfig(controller=controller, arm=arm, platform=platform, duration_s=duration_s,
                                      seed=seed, plant_effects=plant_effects, plant=plant,
                                      name=f"model_eval__experiment__{platform}__{arm}")
        # The model runs: same controller, reference, platform and seed; the plant is the model.
        model_config = ExperimentConfig(controller=controller, arm=arm, platform=platform, duration_s=duration_s,
                                        seed=seed, plant_effects=(), name=f"model_eval__model__{platform}__{arm}")
    except ExperimentError as error:
        raise ModelEvalError(str(error)) from None
    variants = sets[variant_set]
    tasks = [(experiment, None)] + [(model_config, terms) for terms in variants.values()]
    if jobs == 1:
        runs = [_simulate(*task) for task in tasks]
    else:
        with ProcessPoolExecutor(max_workers=min(jobs, len(tasks))) as pool:
            runs = list(pool.map(_simulate, *zip(*tasks)))
    measured, simulations = runs[0], runs[1:]
    wmise = np.vstack([torque_wmise(measured, run) for run in simulations])
    if not np.all(np.isfinite(wmise)):
        raise ModelEvalError(f"non-finite torque WMISE for {arm}/{platform}: {wmise.tolist()}")
    return ModelEvalResult(arm=arm, platform=platform, variant_set=variant_set, duration_s=float(duration_s),
                           seed=seed, variants=tuple(variants), joint_names=tuple(JOINT_NAMES), wmise=wmise,
                           experiment=measured)


def default_jobs() -> int:
    return max(1, min(2, os.cpu_count() or 1))


__all__ = ["ModelEvalError", "ModelEvalResult", "default_variant_set", "evaluate_models",
           "load_data", "thesis_table", "torque_wmise", "variant_sets"]

