"""Run-time switching of control laws without a torque step.

`LawSwitch.switch(new)` hands the running law's state to `new` (`Controller.reset_from`) and,
for `blend_time_s` after the switch, runs both laws on the same inputs and blends their torque
linearly from the old to the new one; after that only the new law runs. With blend_time_s = 0
the new law takes over at once (like the C code of Appendix D). A switch during a blend blends
from the running blend, so even rapid switching never steps the torque.
"""

from . import _checks


class LawSwitch:
    """Holds the active law and, during a blend, the outgoing one."""

    def __init__(self, controller, blend_time_s=0.0):
        self.active = controller
        self.blend_time_s = _checks.scalar("blend_time_s", blend_time_s, minimum=0.0, maximum=10.0)
        self._outgoing = None
        self._blend_start = None

    @property
    def blending(self):
        return self._outgoing is not None

    @property
    def needs(self):
        """The base-sensor inputs ('specific_force', 'roll_pitch') the running laws need,
        the outgoing ones of a blend included."""
        needs = {self.active.spec.needs}
        if self._outgoing is not None:
            needs |= set(self._outgoing.needs)
        return tuple(sorted(need for need in needs if need))

    def switch(self, controller):
        """Make `controller` the active law from the next compute on (state carried over)."""
        controller.reset_from(self.active)
        if self.blend_time_s > 0.0 and self.active._t_prev is not None:
            # the outgoing side is what ran so far, itself possibly still blending
            previous = LawSwitch(self.active, self.blend_time_s)
            previous._outgoing, previous._blend_start = self._outgoing, self._blend_start
            self._outgoing = previous
            self._blend_start = None
        else:
            self._outgoing = None
        self.active = controller

    def compute(self, t, q, qd, specific_force=None, roll_pitch=None):
        """`Controller.compute` of the active law, blended with the outgoing one while switching.

        The blend weight of the new law grows from 0 (first cycle after the switch: exactly the old
        law's torque) to 1 after blend_time_s; the result is the new law's with the blended torque.
        """
        new = self.active.compute(t, q, qd, specific_force, roll_pitch)
        old_law = self._outgoing
        if old_law is None:
            return new
        if self._blend_start is None:
            self._blend_start = float(t)
        weight = (float(t) - self._blend_start) / self.blend_time_s
        try:
            old = old_law.compute(t, q, qd, specific_force, roll_pitch)
        except ValueError:
            # the outgoing law lacks an input the new one does not need: no blend possible
            weight = 1.0
            old = new
        if weight >= 1.0:
            self._outgoing = None
            return new
        torque = (1.0 - weight) * old.torque_nm + weight * new.torque_nm
        return new._replace(torque_nm=torque, saturated=new.saturated | old.saturated)
