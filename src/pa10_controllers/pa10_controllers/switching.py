"""Run-time switching of control laws without a torque step.

`LawSwitch.switch(new)` hands the running law's state to `new` (`Controller.reset_from`) and,
for `blend_time_s` after the switch, runs both laws on the same inputs and blends their torque
linearly from the old to the new one; after that only the new law runs. With blend_time_s = 0
the new law takes over at once (like the C code of Appendix D). A switch during a blend blends
from the running blend, so even rapid switching never steps the torque.

Leaving PA10_vel: a velocity law commands no torque (its torque field is zero), the arm's servo
makes it. The blend back to a torque law therefore starts from the last APPLIED torque, the
measured effort of the state the switch is taken at (`applied_torque_nm`), held over the blend;
without a measurement it starts from zero (the velocity law's torque field).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import _checks
from .laws import Controller, ControlResult
from .specs import Need
from .terms import Vec


class LawSwitch:
    """Holds the active law and, during a blend, the outgoing one."""

    def __init__(self, controller: Controller, blend_time_s: float = 0.0):
        self.active = controller
        self.blend_time_s = _checks.scalar("blend_time_s", blend_time_s, minimum=0.0, maximum=10.0)
        self._outgoing: LawSwitch | None = None
        self._blend_start: float | None = None
        self._from_torque: Vec | None = None    # applied torque at the blend's start [N m]

    @property
    def blending(self) -> bool:
        return self._outgoing is not None

    @property
    def needs(self) -> tuple[Need, ...]:
        """The base-sensor inputs ('specific_force', 'roll_pitch') the running laws need,
        the outgoing ones of a blend included."""
        if self._outgoing is None:
            return self.active.needs
        needs: set[Need | None] = {self.active.spec.needs}
        needs |= set(self._outgoing.needs)
        return tuple(sorted(need for need in needs if need))

    def switch(self, controller: Controller) -> None:
        """Make `controller` the active law from the next compute on (state carried over)."""
        controller.reset_from(self.active)
        if self.blend_time_s > 0.0 and self.active.t_prev_s is not None:
            # the outgoing side is what ran so far, itself possibly still blending
            previous = LawSwitch(self.active, self.blend_time_s)
            previous._outgoing, previous._blend_start = self._outgoing, self._blend_start
            previous._from_torque = self._from_torque
            self._outgoing = previous
            self._blend_start = None
            self._from_torque = None
        else:
            self._outgoing = None
        self.active = controller

    def compute(self, t: float, q: Any, qd: Any, specific_force: Any = None, roll_pitch: Any = None,
                applied_torque_nm: Vec | None = None) -> ControlResult:
        """`Controller.compute` of the active law, blended with the outgoing one while switching.

        The blend weight of the new law grows from 0 (first cycle after the switch: exactly the old
        law's torque) to 1 after blend_time_s; the result is the new law's with the blended torque.
        applied_torque_nm (6,) [N m]: the torque the arm applied up to this state (the measured
        effort); the start of a blend out of a velocity law.
        """
        new = self.active.compute(t, q, qd, specific_force, roll_pitch)
        old_law = self._outgoing
        if old_law is None:
            return new
        if self._blend_start is None:
            self._blend_start = float(t)
            self._from_torque = _finite_copy(applied_torque_nm)
        weight = (float(t) - self._blend_start) / self.blend_time_s
        try:
            old = old_law.compute(t, q, qd, specific_force, roll_pitch, applied_torque_nm)
        except ValueError:
            # the outgoing law lacks an input the new one does not need: no blend possible
            weight = 1.0
            old = new
        if weight >= 1.0:
            self._outgoing = None
            return new
        old_torque = old.torque_nm
        if old.velocity_command_radps is not None and self._from_torque is not None:
            old_torque = self._from_torque        # out of PA10_vel: from the applied torque
        torque = (1.0 - weight) * old_torque + weight * new.torque_nm
        return new._replace(torque_nm=torque, saturated=new.saturated | old.saturated)


def _finite_copy(torque: Vec | None) -> Vec | None:
    """A (6,) float copy of a finite measured torque, else None."""
    if torque is None:
        return None
    array = np.array(torque, dtype=float).reshape(-1)
    return array if array.shape == (6,) and math.isfinite(sum(array.tolist())) else None
