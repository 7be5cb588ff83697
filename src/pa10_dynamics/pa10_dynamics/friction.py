"""Non-parametric, asymmetric, velocity-only friction look-up table (thesis eq. 3.19, section 4.3.2).

Per joint i the table holds measured points (v_k, F_k) at velocities of both signs. Between two
points the friction is the linear interpolation of eq. 3.19; outside the measured range it is the
linear extrapolation of the two boundary points (section 4.3.2, "extrapolated based on two
subsequent boundary measurements"); at zero velocity it is zero (the thesis' assumption "to assure
stability of the model"), so the point (0, 0) is part of every table. Torques are joint side, N m,
with the sign of the velocity (friction opposes motion when subtracted: u - F(qd)).

Stiction is separate: static friction levels ``static_positive`` (>= 0) and ``static_negative``
(<= 0) per joint, the torque needed to start a joint from rest in each direction, and
``stick_velocity``, below which a joint counts as at rest (FRICT_VEL_LIMIT of Appendix C.2).
The simulator uses them; the table itself never produces a discontinuity.

File format (YAML, ``format: pa10-friction-table/1``)::

    format: pa10-friction-table/1
    units: {velocity: rad/s, torque: N m joint side}
    stick_velocity: 0.0095
    joints:
      S1:
        velocity: [-0.95, ..., -0.01, 0.01, ..., 1.5]   # strictly increasing, no 0
        torque:   [-20.1, ...,  -13.0, 13.1, ..., 25.0]  # same sign as velocity
        samples:  [4000, ...]                           # optional: measurements behind each point
        static_positive: 14.0
        static_negative: -14.5
      S2: ...

A table identified from measurements (``pa10 identify friction``) is written in this format and
drops in with ``FrictionTable.load(path)`` and ``PA10Model(friction=table)``.
"""
from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from .errors import ParameterError
from .parameters import JOINT_NAMES, YAML_LOADER

FORMAT = "pa10-friction-table/1"
_FAR = 1.0e6  # rad/s: padding points on the extrapolation lines, far outside any real velocity


@dataclass(frozen=True)
class JointFriction:
    """One joint's measured friction curve (velocities rad/s, torques N m joint side)."""

    velocity: np.ndarray
    torque: np.ndarray
    static_positive: float
    static_negative: float
    samples: np.ndarray | None = None


class FrictionTable:
    """Friction F(qd) of all six joints; ``table(qd)`` returns the (6,) torque in N m.

    Evaluation is vectorised over the joints: every joint's curve, with (0, 0) inserted, is padded
    to a common length with points on its own extrapolation lines, so one interpolation formula
    covers interpolation, extrapolation and the zero at zero velocity.
    """

    def __init__(self, joints: dict[str, JointFriction] | list[JointFriction], stick_velocity: float = 9.5e-3):
        if isinstance(joints, dict):
            missing = [name for name in JOINT_NAMES if name not in joints]
            if missing:
                raise ParameterError(f"friction table: no curve for joint(s) {missing}")
            joints = [joints[name] for name in JOINT_NAMES]
        if len(joints) != 6:
            raise ParameterError(f"friction table: needs 6 joint curves, got {len(joints)}")
        if not (np.isfinite(stick_velocity) and stick_velocity >= 0.0):
            raise ParameterError(f"friction table: stick_velocity must be >= 0, got {stick_velocity}")
        self.joints = tuple(_checked(name, j) for name, j in zip(JOINT_NAMES, joints))
        self.stick_velocity = float(stick_velocity)
        self.static_positive = np.array([j.static_positive for j in self.joints])
        self.static_negative = np.array([j.static_negative for j in self.joints])
        v, f = _padded(self.joints)
        slope = np.diff(f, axis=1) / np.diff(v, axis=1)
        # plain lists: bisect on six short curves beats any vectorised numpy form at this size
        self._curves = [(list(v[i]), list(f[i]), list(slope[i]), v.shape[1] - 1) for i in range(6)]
        # the same curves as arrays, for evaluate_rows: the searched breakpoints v[:, 1:last] and
        # the flat (v, f, slope) of every segment, joint i's segments from i * segments on
        self._inner = v[:, 1:v.shape[1] - 1].copy()
        self._segments = v.shape[1] - 1
        self._flat = (v[:, :-1].ravel().copy(), f[:, :-1].ravel().copy(), slope.ravel().copy())
        self._joint_offset = np.arange(6) * self._segments
        # the padded curves for the compiled kernels (pa10_controllers.law_kernel): breakpoints
        # (6, P) rad/s, torques (6, P) N m, slopes (6, P - 1); segment k of x is
        # compiled.segment_of(v[j], P - 1, x), the search of ``evaluate``
        self.segment_arrays = (np.ascontiguousarray(v), np.ascontiguousarray(f), np.ascontiguousarray(slope))

    def __call__(self, qd) -> np.ndarray:
        """Friction torque (6,) N m at joint velocities qd (6,) rad/s (eq. 3.19)."""
        qd = np.asarray(qd, dtype=float)
        if qd.shape != (6,):
            raise ParameterError(f"friction: qd must have shape (6,), got {qd.shape}")
        return np.array(self.evaluate(qd.tolist()))

    def evaluate(self, qd: list) -> list:
        """``table(qd)`` on six Python floats (rad/s) -> six floats (N m), unchecked: the hot
        path of callers that already hold floats (a NaN velocity gives a NaN torque)."""
        out = []
        for x, (v, f, slope, last) in zip(qd, self._curves):
            k = bisect_right(v, x, 1, last) - 1  # segment [v_k, v_k+1] holding x; the padded ends extrapolate
            out.append(f[k] + slope[k] * (x - v[k]))
        return out

    def evaluate_rows(self, qd: np.ndarray) -> np.ndarray:
        """``evaluate`` on a batch: qd (N, 6) rad/s -> (N, 6) N m, row i what ``evaluate`` gives for
        row i (the same segment search and the same float operations per element), unchecked."""
        # segment k of each element: bisect_right(v, x, 1, last) - 1 of ``evaluate``, the count
        # of searched breakpoints <= x (exact: comparisons only); counted at once for a few rows,
        # by one binary search per joint for many
        if qd.shape[0] <= 16:
            k = (self._inner <= qd[:, :, None]).sum(axis=2) + self._joint_offset
        else:
            k = np.stack([np.searchsorted(self._inner[i], qd[:, i], side="right") for i in range(6)],
                         axis=1) + self._joint_offset
        v, f, slope = self._flat
        return f[k] + slope[k] * (qd - v[k])

    def scaled(self, factor) -> FrictionTable:
        """A table with every torque and static level multiplied by ``factor`` (scalar or (6,))."""
        factor = np.broadcast_to(np.asarray(factor, dtype=float), (6,))
        return FrictionTable(
            [
                JointFriction(j.velocity, j.torque * s, j.static_positive * s, j.static_negative * s, j.samples)
                for j, s in zip(self.joints, factor)
            ],
            self.stick_velocity,
        )

    # -- files ---------------------------------------------------------------------------------
    @classmethod
    def default(cls) -> FrictionTable:
        """The shipped approximation of Fig. 4.4 (see the header of data/friction_default.yaml)."""
        return cls.load(Path(__file__).parent / "data" / "friction_default.yaml")

    @classmethod
    def load(cls, path) -> FrictionTable:
        """Read a table file; any malformed content raises ParameterError naming the file and field."""
        path = Path(path)
        try:
            document = yaml.load(path.read_text(), Loader=YAML_LOADER)
        except (OSError, yaml.YAMLError) as error:
            raise ParameterError(f"friction table {path}: cannot read: {error}") from error
        if not isinstance(document, dict) or document.get("format") != FORMAT:
            raise ParameterError(f"friction table {path}: not a '{FORMAT}' file (missing or wrong 'format')")
        joints_doc = document.get("joints")
        if not isinstance(joints_doc, dict):
            raise ParameterError(f"friction table {path}: 'joints' must map joint names to curves")
        joints = {}
        for name in JOINT_NAMES:
            entry = joints_doc.get(name)
            if not isinstance(entry, dict):
                raise ParameterError(f"friction table {path}: no curve for joint {name}")
            try:
                joints[name] = JointFriction(
                    velocity=np.asarray(entry["velocity"], dtype=float),
                    torque=np.asarray(entry["torque"], dtype=float),
                    static_positive=float(entry["static_positive"]),
                    static_negative=float(entry["static_negative"]),
                    samples=None if entry.get("samples") is None else np.asarray(entry["samples"], dtype=float),
                )
            except (KeyError, TypeError, ValueError) as error:
                raise ParameterError(f"friction table {path}: joint {name}: bad or missing field {error}") from error
        try:
            return cls(joints, float(document.get("stick_velocity", 9.5e-3)))
        except ParameterError as error:
            raise ParameterError(f"friction table {path}: {error}") from error

    def save(self, path, header: str = "") -> None:
        """Write the table in the documented format (round-trips exactly through ``load``)."""
        joints = {}
        for name, j in zip(JOINT_NAMES, self.joints):
            entry = {
                "velocity": [float(v) for v in j.velocity],
                "torque": [float(f) for f in j.torque],
                "static_positive": float(j.static_positive),
                "static_negative": float(j.static_negative),
            }
            if j.samples is not None:
                entry["samples"] = [float(s) for s in j.samples]
            joints[name] = entry
        document = {
            "format": FORMAT,
            "units": {"velocity": "rad/s", "torque": "N m joint side"},
            "stick_velocity": self.stick_velocity,
            "joints": joints,
        }
        comment = "".join(f"# {line}\n" for line in header.splitlines())
        Path(path).write_text(comment + yaml.safe_dump(document, sort_keys=False, width=120, default_flow_style=None))


def _checked(name: str, j: JointFriction) -> JointFriction:
    v, f = np.asarray(j.velocity, dtype=float), np.asarray(j.torque, dtype=float)
    if v.ndim != 1 or v.shape != f.shape or v.size < 2:
        raise ParameterError(f"joint {name}: velocity and torque must be 1-D of equal length >= 2, got {v.shape} and {f.shape}")
    if not (np.all(np.isfinite(v)) and np.all(np.isfinite(f))):
        raise ParameterError(f"joint {name}: velocity and torque must be finite")
    if np.any(v == 0.0):
        raise ParameterError(f"joint {name}: velocity 0 is implicit (F(0) = 0) and must not be listed")
    if np.any(np.diff(v) <= 0.0):
        raise ParameterError(f"joint {name}: velocities must be strictly increasing")
    if np.any(f * v < 0.0):
        raise ParameterError(f"joint {name}: friction torque must have the sign of the velocity")
    if not (j.static_positive >= 0.0 and j.static_negative <= 0.0):
        raise ParameterError(f"joint {name}: static_positive must be >= 0 and static_negative <= 0")
    samples = None if j.samples is None else np.asarray(j.samples, dtype=float)
    if samples is not None and samples.shape != v.shape:
        raise ParameterError(f"joint {name}: samples must have one entry per velocity")
    return JointFriction(v, f, float(j.static_positive), float(j.static_negative), samples)


def _padded(joints) -> tuple[np.ndarray, np.ndarray]:
    """(6, N) breakpoints with (0, 0) inserted and both ends extended on the extrapolation lines."""
    curves = []
    for j in joints:
        v = np.concatenate([j.velocity[j.velocity < 0], [0.0], j.velocity[j.velocity > 0]])
        f = np.concatenate([j.torque[j.velocity < 0], [0.0], j.torque[j.velocity > 0]])
        curves.append((v, f))
    n = max(v.size for v, _ in curves) + 2
    v_out, f_out = np.empty((6, n)), np.empty((6, n))
    for row, (v, f) in enumerate(curves):
        pad = n - v.size  # >= 2: one far point below, the rest far above
        lo_slope = (f[1] - f[0]) / (v[1] - v[0])
        hi_slope = (f[-1] - f[-2]) / (v[-1] - v[-2])
        far_hi = v[-1] + _FAR * np.arange(1, pad)
        v_out[row] = np.concatenate([[v[0] - _FAR], v, far_hi])
        f_out[row] = np.concatenate([[f[0] - lo_slope * _FAR], f, f[-1] + hi_slope * (far_hi - v[-1])])
    return v_out, f_out
