"""The viz node's policy, pure: which states become a MarkerArray, paired with which platform pose.

A state is drawn when its stamp is a multiple of ``every_ns`` (25 Hz of simulated time at 500 Hz:
every 20th state), on the platform pose of the /platform/motion message with the SAME stamp (the
graph pairs by stamp, so a run draws the same frames whatever the timing). With ``platform``
false the arm stands on the level platform at the world origin. States and motions may arrive
in either order; what waits for its partner is bounded (``max_pending``), oldest dropped first.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

IDENTITY_POSE = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)  # x y z qx qy qz qw


@dataclass(frozen=True)
class Frame:
    """One drawing: stamp (ns), joint angles q (rad, S1..W2), platform pose (x y z qx qy qz qw)."""

    stamp_ns: int
    q: tuple[float, ...]
    platform_pose: tuple[float, ...]


class MarkerSchedule:
    """Pairs drawn states with their platform motion by stamp (module docstring)."""

    def __init__(self, every_ns: int, *, platform: bool = True, max_pending: int = 1000) -> None:
        if every_ns <= 0:
            raise ValueError(f"every_ns must be > 0, got {every_ns!r}")
        if max_pending < 1:
            raise ValueError(f"max_pending must be >= 1, got {max_pending!r}")
        self.every_ns, self.platform, self.max_pending = int(every_ns), bool(platform), int(max_pending)
        self._states: dict[int, tuple[float, ...]] = {}
        self._poses: dict[int, tuple[float, ...]] = {}
        self.dropped = 0  # states or poses dropped unpaired (bounded buffers)

    def wants(self, stamp_ns: int) -> bool:
        """Is a message of this stamp drawn? (Decide before decoding: most are not.)"""
        return stamp_ns % self.every_ns == 0

    def on_state(self, stamp_ns: int, q: Sequence[float]) -> list[Frame]:
        """A drawn state arrived (``wants(stamp_ns)`` true); the frames now complete."""
        q = tuple(float(x) for x in q)
        if not self.platform:
            return [Frame(stamp_ns, q, IDENTITY_POSE)]
        pose = self._poses.pop(stamp_ns, None)
        if pose is not None:
            return [Frame(stamp_ns, q, pose)]
        self._keep(self._states, stamp_ns, q)
        return []

    def on_motion(self, stamp_ns: int, pose: Sequence[float]) -> list[Frame]:
        """The platform pose of a drawn stamp arrived; the frames now complete."""
        if not self.platform:
            return []
        pose = tuple(float(x) for x in pose)
        q = self._states.pop(stamp_ns, None)
        if q is not None:
            return [Frame(stamp_ns, q, pose)]
        self._keep(self._poses, stamp_ns, pose)
        return []

    def _keep(self, table: dict[int, tuple[float, ...]], stamp_ns: int, value: tuple[float, ...]) -> None:
        table[stamp_ns] = value
        while len(table) > self.max_pending:
            del table[min(table)]
            self.dropped += 1
