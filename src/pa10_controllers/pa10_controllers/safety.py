"""The safe command published when the loop cannot run a law (stale or non-finite input)."""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from .errors import ControllerError

if TYPE_CHECKING:
    from pa10_dynamics import PA10Model

SAFE_COMMANDS = ("gravity_hold", "zero")


def safe_torque(kind: str, model: PA10Model | None = None, q: Any = None,
                gravity_base_mps2: Any = None) -> npt.NDArray[np.float64]:
    """Safe joint torque (6,) N m, always finite.

    kind 'zero': zero torque (the servo's brakes/friction hold the arm). kind 'gravity_hold':
    the torque that holds the arm still at q [rad] against gravity_base_mps2 (3,) (default the
    level base), saturated at the rated torques; falls back to zero without a finite q.
    """
    if kind not in SAFE_COMMANDS:
        raise ControllerError(f"safe command: unknown {kind!r}; valid: {', '.join(SAFE_COMMANDS)}")
    if kind == "zero" or model is None or q is None:
        return np.zeros(6)
    q = np.asarray(q, dtype=float)
    g = None if gravity_base_mps2 is None else np.asarray(gravity_base_mps2, dtype=float)
    if q.shape != (6,) or not np.isfinite(q).all() or (g is not None and not np.isfinite(g).all()):
        return np.zeros(6)
    rated = np.asarray(model.params.rated_torque, dtype=float)
    torque: npt.NDArray[np.float64] = np.clip(model.gravity_matrix(q) @ (g if g is not None else
                     np.array([0.0, 0.0, -float(model.params.gravity)])), -rated, rated)
    return torque if np.isfinite(torque).all() else np.zeros(6)
