"""What every named law is made of: one row per name of Table 8.1 (plus chapter 5's grv_PD and
the arm's own velocity mode PA10_vel), and the thesis spellings of those names.

A law is error feedback x model feedforward (evaluated at a model state) x gravity source; the
terms themselves are in `terms` and `gravity`, the law that binds them in `laws`.
"""
from __future__ import annotations

import dataclasses
import re
from typing import Literal

from .errors import ControllerError

Feedback = Literal["pd", "pid", "sat_sliding", "sliding", "linearised_pd", "velocity"]
Model = Literal["none", "gravity", "gravity_friction", "full", "no_cc"]
ModelState = Literal["measured", "reference", "sliding"]
GravityKind = Literal["constant", "roll_pitch", "accelerometer", "adaptive"]
Need = Literal["specific_force", "roll_pitch"]

FEEDBACKS: tuple[Feedback, ...] = ("pd", "pid", "sat_sliding", "sliding", "linearised_pd", "velocity")
MODELS: tuple[Model, ...] = ("none", "gravity", "gravity_friction", "full", "no_cc")
MODEL_STATES: tuple[ModelState, ...] = ("measured", "reference", "sliding")


@dataclasses.dataclass(frozen=True)
class LawSpec:
    """What a named law is made of (one row of Table 8.1, or a chapter 5 law)."""

    name: str
    feedback: Feedback
    model: Model
    model_state: ModelState
    gravity: GravityKind
    equations: str

    @property
    def model_based(self) -> bool:
        return self.model != "none"

    @property
    def command(self) -> Literal["torque", "velocity"]:
        """'torque' or 'velocity' (PA10_vel)."""
        return "velocity" if self.feedback == "velocity" else "torque"

    @property
    def needs(self) -> Need | None:
        """The base sensor input the law needs: None, 'specific_force' or 'roll_pitch'."""
        if self.gravity == "accelerometer":
            return "specific_force"
        if self.gravity == "roll_pitch":
            return "roll_pitch"
        return None


_SUFFIX: dict[GravityKind, str] = {"constant": "", "roll_pitch": "_s_rp", "accelerometer": "_s_acc",
                                   "adaptive": "_adap"}
_ALL: tuple[GravityKind, ...] = ("constant", "roll_pitch", "accelerometer", "adaptive")
_SENSED: tuple[GravityKind, ...] = ("constant", "roll_pitch", "accelerometer")
_CONSTANT: tuple[GravityKind, ...] = ("constant",)
# family, feedback, model, model state, gravity sources, thesis equations
_FAMILIES: tuple[tuple[str, Feedback, Model, ModelState, tuple[GravityKind, ...], str], ...] = (
    ("PD", "pd", "none", "measured", _CONSTANT, "5.3"),
    ("PID", "pid", "none", "measured", _CONSTANT, "5.5, 5.6"),
    ("sat_sl", "sat_sliding", "none", "measured", _CONSTANT, "5.7, 5.8"),
    ("slid", "sliding", "none", "measured", _CONSTANT, "5.7, 5.20"),
    ("grv_PD", "pd", "gravity", "measured", _CONSTANT, "5.9"),
    ("grv_frc_PD", "pd", "gravity_friction", "measured", _ALL, "5.10, 8.2, 8.3, 8.13"),
    ("grv_frc_sat_sl", "sat_sliding", "gravity_friction", "measured", _ALL, "8.15, 8.2, 8.3"),
    ("grv_frc_slid", "sliding", "gravity_friction", "measured", _ALL, "8.14, 8.2, 8.3"),
    ("lin_FULL", "linearised_pd", "full", "measured", _SENSED, "5.12, 5.14, 8.2, 8.3"),
    ("lin_noCC", "linearised_pd", "no_cc", "measured", _SENSED, "5.12, 5.14 without C"),
    ("W-B_FULL", "pd", "full", "reference", _ALL, "5.17, 8.8, 8.9"),
    ("W-B_noCC", "pd", "no_cc", "reference", _ALL, "5.17 without C, 8.8, 8.9"),
    ("S-L_FULL", "sliding", "full", "sliding", _ALL, "5.21, 8.10, 8.11"),
    ("S-L_noCC", "sliding", "no_cc", "sliding", _ALL, "5.21 without C, 8.10, 8.11"),
    ("PA10_vel", "velocity", "none", "measured", _CONSTANT, "section 5.2.2 footnote 3"),
)
REGISTRY: dict[str, LawSpec] = {
    family + _SUFFIX[source]: LawSpec(family + _SUFFIX[source], fb, model, state, source, eqs)
    for family, fb, model, state, sources, eqs in _FAMILIES for source in sources
}
# Other spellings in the thesis (chapter 5 tables, Table 8.1, Appendix E).
_ALIASES: dict[str, str] = {
    "PD+gravity": "grv_PD", "PD+grav": "grv_PD", "PD+grav+frict": "grv_frc_PD",
    "Wen-Bayard": "W-B_FULL", "Wen-B": "W-B_FULL", "Wen-B (no C+C)": "W-B_noCC",
    "Wen-Bayard (no C+C)": "W-B_noCC", "Slotine-Li": "S-L_FULL", "S-Li": "S-L_FULL",
    "S-Li (no C+C)": "S-L_noCC", "Slotine-Li (no C+C)": "S-L_noCC",
    "linearisation": "lin_FULL", "lin": "lin_FULL", "lin (no C+C)": "lin_noCC",
    "linearisation (no C+C)": "lin_noCC", "PA10 velocity": "PA10_vel",
    "saturated sliding": "sat_sl", "sliding": "slid",
}
for _name in list(REGISTRY):  # Table 8.1 writes grv_frc_PD_rp / grv_frc_PD_acc (no "_s")
    if _name.endswith("_s_rp") or _name.endswith("_s_acc"):
        _ALIASES.setdefault(_name.replace("_s_rp", "_rp").replace("_s_acc", "_acc"), _name)


def _key(text: str) -> str:
    return re.sub(r"[\s_\-+()]", "", text).lower()


_LOOKUP = {_key(name): name for name in REGISTRY}
_LOOKUP.update({_key(alias): target for alias, target in _ALIASES.items()})


def controller_names() -> tuple[str, ...]:
    """The canonical name of every law (Table 8.1, chapter 5's grv_PD, and PA10_vel)."""
    return tuple(REGISTRY)


def aliases() -> dict[str, str]:
    """Thesis spellings accepted by `canonical_name`, mapped to canonical names."""
    return dict(_ALIASES)


def canonical_name(name: object) -> str:
    """The canonical law name of `name` or one of its thesis spellings (case, spaces, '-', '_',
    '+' and brackets ignored); ControllerError listing the valid names otherwise."""
    if isinstance(name, str):
        if name in REGISTRY:
            return name
        found = _LOOKUP.get(_key(name))
        if found is not None:
            return found
    raise ControllerError(f"unknown controller {name!r}; valid: {', '.join(REGISTRY)}")


def spec(name: object) -> LawSpec:
    """The LawSpec of a law name or alias."""
    return REGISTRY[canonical_name(name)]
