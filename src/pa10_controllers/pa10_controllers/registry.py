"""The one registry of the laws: `names()` and `make(name, **params)` (and their longer spellings
`controller_names`, `make_controller`), built from the table of `specs`."""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .config import ControllerConfig
from .errors import ControllerError
from .laws import Controller, Trajectory, default_model
from .specs import controller_names, spec
from .trajectories import make_trajectory

if TYPE_CHECKING:
    from pa10_dynamics import PA10Model

_CONFIG: ControllerConfig | None = None


def _default_config() -> ControllerConfig:
    global _CONFIG
    if _CONFIG is None:
        _CONFIG = ControllerConfig.defaults()
    return _CONFIG


def make_controller(name: str, model: PA10Model | None = None, trajectory: Trajectory | None = None,
                    **params: Any) -> Controller:
    """Build the law `name` (canonical or thesis spelling, see `controller_names()`).

    model: a pa10_dynamics.PA10Model (default: the thesis model). trajectory: an object with
    sample(t) -> (q_d, qd_d, qdd_d) (default: hold at zero). params: overrides of the data-file
    values, the fields of ControllerConfig (e.g. kp_motor=..., velocity_filter='median',
    adaptation_start_mps2=(5.66, -5.66, -5.66)); an unknown key raises ControllerError.
    An unknown name raises ControllerError listing the valid names.
    """
    law = spec(name)
    config = ControllerConfig.defaults().replace(**params) if params else _default_config()
    if model is None:
        model = default_model()
    if trajectory is None:
        trajectory = make_trajectory("hold")
    if not callable(getattr(trajectory, "sample", None)):
        raise ControllerError(f"trajectory: expected an object with sample(t), got {trajectory!r}")
    return Controller(law, model, trajectory, config)


def names() -> tuple[str, ...]:
    """The canonical name of every registered law (as `controller_names`)."""
    return controller_names()


def make(name: str, **params: Any) -> Controller:
    """Build a registered law by name: `make_controller(name, **params)` (model=, trajectory= and
    the ControllerConfig fields as keywords)."""
    return make_controller(name, **params)
