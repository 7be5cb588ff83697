"""Table 6.1 envelope of the CueSim platform: position box and peak rates, and a limiter that
clamps and rate-limits a stream of pose commands and counts what it limited, per axis.

Position ranges of Table 6.1 are total travel about the neutral pose (limit +-range/2); angles are
+-limits. The envelope is treated as a box (one limit per axis): the real platform's envelope is
coupled (section 6.2 mentions its "range envelope shape"), which the thesis does not give.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .config import AXES, as_pose, load_data
from .errors import CueSimError

_RATE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Envelope:
    """Per-axis limits, (x, y, z, roll, pitch, yaw): position_limit (6,) m/rad (+-),
    rate_limit (6,) m/s, rad/s."""

    position_limit: np.ndarray
    rate_limit: np.ndarray

    def __post_init__(self):
        for name in ("position_limit", "rate_limit"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (6,) or not np.all(np.isfinite(value)) or np.any(value <= 0.0):
                raise CueSimError(f"{name} must be 6 finite values > 0, got {value.tolist()}")
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @classmethod
    def default(cls) -> Envelope:
        """Table 6.1, from the data file."""
        e = load_data()["envelope"]
        deg = math.pi / 180.0
        position = [e["surge_range_m"] / 2, e["sway_range_m"] / 2, e["heave_range_m"] / 2,
                    e["roll_limit_deg"] * deg, e["pitch_limit_deg"] * deg, e["yaw_limit_deg"] * deg]
        rate = [e["surge_sway_velocity_m_s"], e["surge_sway_velocity_m_s"], e["heave_velocity_m_s"],
                e["roll_pitch_rate_deg_s"] * deg, e["roll_pitch_rate_deg_s"] * deg, e["yaw_rate_deg_s"] * deg]
        return cls(np.array(position, dtype=float), np.array(rate, dtype=float))

    def contains(self, pose, tolerance: float = 1e-12) -> bool:
        """True if every coordinate of ``pose`` is within +-position_limit."""
        return bool(np.all(np.abs(as_pose("pose", pose)) <= self.position_limit + tolerance))


@dataclass(frozen=True)
class LimitResult:
    """One limited command: pose (6,) sent; position_clamped, rate_limited: (6,) bool per axis."""

    pose: np.ndarray
    position_clamped: np.ndarray
    rate_limited: np.ndarray

    @property
    def limited(self) -> bool:
        return bool(self.position_clamped.any() or self.rate_limited.any())


@dataclass
class LimitCounts:
    """How many commands were limited, per axis (x, y, z, roll, pitch, yaw)."""

    commands: int = 0
    limited_commands: int = 0
    position_clamped: np.ndarray = field(default_factory=lambda: np.zeros(6, dtype=np.int64))
    rate_limited: np.ndarray = field(default_factory=lambda: np.zeros(6, dtype=np.int64))

    def as_dict(self) -> dict[str, int]:
        """Flat name -> count (for logs and diagnostics)."""
        out = {"commands": self.commands, "limited_commands": self.limited_commands}
        for index, axis in enumerate(AXES):
            out[f"position_clamped_{axis}"] = int(self.position_clamped[index])
            out[f"rate_limited_{axis}"] = int(self.rate_limited[index])
        return out


class EnvelopeLimiter:
    """Clamps each pose to the envelope, then limits its change from the previous output to
    rate_limit * dt, so neither the poses sent nor the rate they imply ever exceed Table 6.1.

    The result stays inside the box: the previous output is inside, and a step toward a point
    inside a box stays inside it.
    """

    def __init__(self, envelope: Envelope | None = None, initial_pose=np.zeros(6)):
        self.envelope = envelope or Envelope.default()
        initial = as_pose("initial_pose", initial_pose)
        if not self.envelope.contains(initial):
            raise CueSimError(f"initial_pose {initial.tolist()} is outside the envelope")
        self.previous = initial.copy()
        self.counts = LimitCounts()

    def limit(self, pose, dt_s: float) -> LimitResult:
        """Limit one command ``pose`` (6,) (m, rad) that follows the previous output by dt_s (s, > 0).

        Raises CueSimError (nothing is counted or remembered) for a non-finite pose or a bad dt.
        """
        pose = as_pose("pose", pose)
        dt_s = float(dt_s)
        if not (dt_s > 0.0 and math.isfinite(dt_s)):
            raise CueSimError(f"dt must be finite and > 0 s, got {dt_s}")
        limit = self.envelope.position_limit
        position_clamped = np.abs(pose) > limit
        clamped = np.clip(pose, -limit, limit)
        max_step = self.envelope.rate_limit * dt_s
        delta = clamped - self.previous
        # Relative tolerance 1e-9: a stream already limited upstream (the bridge, then the platform
        # again) passes unchanged although prev + step - prev differs from step by round-off.
        rate_limited = np.abs(delta) > max_step * (1.0 + _RATE_TOLERANCE)
        # Where not limited the clamped value passes unchanged (no round-off from prev + delta).
        out = np.where(rate_limited, self.previous + np.sign(delta) * max_step, clamped)
        counts = self.counts
        counts.commands += 1
        counts.position_clamped += position_clamped
        counts.rate_limited += rate_limited
        result = LimitResult(out, position_clamped, rate_limited)
        counts.limited_commands += result.limited
        self.previous = out
        return result
