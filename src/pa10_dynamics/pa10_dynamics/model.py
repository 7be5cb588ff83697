"""The PA10-6CE dynamic model on a fixed or moving base (thesis eqs. 3.9, 4.1, 7.30-7.32, 8.1), on Pinocchio.

    PF(base) + PV(base) qd + (Q(q) + Q_M) qdd + C(q, qd) qd + g_p(q, base) + F(qd) = u      (7.32)

Two Pinocchio models are built in code from the data file: the fixed-base arm (6 revolute joints
on the Table 4.4 DH chain) and the same arm behind a free-flyer root that carries the prescribed
base motion. Pinocchio's gravity is kept at zero in both; gravity enters as the equivalent upward
acceleration of the base (a_0 = -g, exactly what rnea does with model.gravity), so one rnea call on
the floating model gives every term of eq. 7.32 but friction. The motor inertias (Table 4.9) are
Pinocchio's ``armature``: rnea, crba and aba add them on the diagonal, as eq. 3.12 does.

Every term can be switched off (``ModelTerms``): the thesis' controllers (no-C+C variants) and its
model evaluations (Fig. 5.4, Tables 7.1-7.12) need exactly these ablations.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from .base_motion import BaseMotion
from .errors import DynamicsError
from .friction import FrictionTable
from .parameters import JOINT_NAMES, PA10Parameters


@dataclass(frozen=True)
class ModelTerms:
    """Which terms of eq. 7.32 the model includes (all on = the thesis' full model).

    gravity: g(q) / g_p(q); friction: F(qd); motor_inertia: Q_M; link_inertia: Q(q);
    unity_inertia: replace Q + Q_M by the identity (Fig. 5.4 "unity inertia"); coriolis: C(q, qd) qd;
    platform_force: PF; platform_velocity: PV qd; platform_gravity: gravity rotated by the platform
    (off: the level-base gravity even on a tilted base, i.e. "no platform" of Tables 7.1-7.12 with
    PF and PV off too).
    """

    gravity: bool = True
    friction: bool = True
    motor_inertia: bool = True
    link_inertia: bool = True
    unity_inertia: bool = False
    coriolis: bool = True
    platform_force: bool = True
    platform_velocity: bool = True
    platform_gravity: bool = True

    @property
    def is_full(self) -> bool:
        """True when every rigid-body term is on (friction aside): the one-rnea-call fast path."""
        return (self.gravity and self.motor_inertia and self.link_inertia and not self.unity_inertia
                and self.coriolis and self.platform_force and self.platform_velocity and self.platform_gravity)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))


class PlatformTerms(NamedTuple):
    """The moving-base terms of eq. 7.30 at one state, joint side N m."""

    pf: np.ndarray  # PF(base): free term, independent of the joint velocities (eq. 7.27)
    pv: np.ndarray  # PV(base) qd: the whole factor-2 term linear in qd (eqs. 7.23, 7.28)
    gp: np.ndarray  # g_p(q, base): gravity rotated into the base frame (eq. 7.31)


def dh_transform(theta: float, d: float, a: float, alpha: float) -> pin.SE3:
    """Standard DH: Rz(theta) Tz(d) Tx(a) Rx(alpha) (eq. 3.4)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    rotation = np.array([[ct, -st * ca, st * sa], [st, ct * ca, -ct * sa], [0.0, sa, ca]])
    return pin.SE3(rotation, np.array([a * ct, a * st, d]))


def build_pinocchio_model(params: PA10Parameters, floating: bool, armature: np.ndarray) -> pin.Model:
    """The PA10 as a Pinocchio model (gravity zero), optionally behind a free-flyer root.

    Joint i turns about z of DH frame i-1; the constant part of A_i (theta offset, d, a, alpha) is the
    placement from joint i to DH frame i, where link i's body (Table 4.2 / eq. 4.4) and the frame
    "frame_i" are attached; joint i+1 is placed there too. "tool" = frame 6 (the tool mount).
    """
    model = pin.Model()
    model.name = "pa10_6ce_floating" if floating else "pa10_6ce"
    parent = 0
    if floating:
        parent = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    model.addFrame(pin.Frame("frame_0", parent, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    placement = pin.SE3.Identity()
    for i, (name, link) in enumerate(zip(JOINT_NAMES, params.links())):
        joint = model.addJoint(parent, pin.JointModelRZ(), placement, name)
        to_frame = dh_transform(params.dh_theta_offset[i], params.dh_d[i], params.dh_a[i], params.dh_alpha[i])
        body = pin.Inertia(link.mass, link.com, link.inertia_com)
        model.appendBodyToJoint(joint, to_frame.act(body), pin.SE3.Identity())
        model.addFrame(pin.Frame(f"frame_{i + 1}", joint, to_frame, pin.FrameType.OP_FRAME))
        parent, placement = joint, to_frame
    model.addFrame(pin.Frame("tool", parent, placement, pin.FrameType.OP_FRAME))
    model.gravity = pin.Motion.Zero()
    full_armature = np.zeros(model.nv)
    full_armature[model.nv - 6:] = armature
    model.armature = full_armature
    return model


class PA10Model:
    """The PA10-6CE rigid-body model with friction, on a fixed or moving base.

    Joint-side N m, radians, vectors in the arm base frame (frame 0) unless named otherwise.
    ``base=None`` everywhere means the level fixed base; otherwise a ``BaseMotion``.
    """

    def __init__(self, params: PA10Parameters | None = None, friction: FrictionTable | None = None,
                 terms: ModelTerms = ModelTerms()):
        self.params = params if params is not None else PA10Parameters.default()
        self.friction_table = friction if friction is not None else FrictionTable.load(self.params.friction_table)
        self.terms = terms
        if not (terms.unity_inertia or terms.link_inertia or terms.motor_inertia):
            raise DynamicsError("ModelTerms: with link and motor inertia both off the inertia matrix is zero; "
                                "use unity_inertia=True instead")
        armature = self.params.motor_inertia if terms.motor_inertia else np.zeros(6)
        self.pin_model = build_pinocchio_model(self.params, floating=False, armature=armature)
        self.pin_floating = build_pinocchio_model(self.params, floating=True, armature=armature)
        self._data = self.pin_model.createData()
        self._fdata = self.pin_floating.createData()
        self._g_level = np.array([0.0, 0.0, -self.params.gravity])
        self._armature = armature.copy()
        self._tool_frame = self.pin_model.getFrameId("tool")
        self._dh_frames = [self.pin_model.getFrameId(f"frame_{i}") for i in range(7)]
        # preallocated buffers of the floating model (configuration 7 + 6, velocity 6 + 6)
        self._fq = np.zeros(13)
        self._fv = np.zeros(12)
        self._fa = np.zeros(12)
        self._zero6 = np.zeros(6)
        self._loaded_base = None
        self._full = terms.is_full
        # the fixed-base hot path: the same arm with level gravity, one rnea call
        self._gravity_model = build_pinocchio_model(self.params, floating=False, armature=armature)
        self._gravity_model.gravity = pin.Motion(np.concatenate([self._g_level, np.zeros(3)]))
        self._gdata = self._gravity_model.createData()
        # inertia_solve's copy of the arm: its armature is set per call (motor + added inertia)
        self._solve_model = pin.Model(self.pin_model)
        self._solve_data = self._solve_model.createData()
        self._solve_added = [0.0] * 6  # the added inertia now in _solve_model.armature

    def with_terms(self, **changes) -> PA10Model:
        """The same arm with some terms switched (e.g. ``m.with_terms(coriolis=False)``)."""
        unknown = sorted(set(changes) - set(ModelTerms.names()))
        if unknown:
            raise DynamicsError(f"unknown model term(s) {unknown}; valid: {list(ModelTerms.names())}")
        return PA10Model(self.params, self.friction_table, replace(self.terms, **changes))

    def __repr__(self) -> str:
        off = [name for name in ModelTerms.names() if getattr(self.terms, name) is (name == "unity_inertia")]
        return f"PA10Model(source={self.params.source!r}, terms off={off})"

    # -- kinematics (Table 4.4) ----------------------------------------------------------------
    def forward_kinematics(self, q) -> list[np.ndarray]:
        """Homogeneous transforms of DH frames 0..6 in the arm base frame (7 arrays 4x4)."""
        q = _joint_vector("q", q)
        pin.framesForwardKinematics(self.pin_model, self._data, q)
        return [self._data.oMf[f].homogeneous for f in self._dh_frames]

    def tool_pose(self, q) -> np.ndarray:
        """Pose of the tool frame (frame 6, the tool mount) in the arm base frame, 4x4."""
        q = _joint_vector("q", q)
        pin.framesForwardKinematics(self.pin_model, self._data, q)
        return self._data.oMf[self._tool_frame].homogeneous

    def jacobian(self, q) -> np.ndarray:
        """Geometric Jacobian (6, 6) of the tool frame: [linear; angular] velocity in the base frame."""
        q = _joint_vector("q", q)
        return pin.computeFrameJacobian(self.pin_model, self._data, q, self._tool_frame,
                                        pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).copy()

    # -- fixed-base terms ----------------------------------------------------------------------
    def gravity_matrix(self, q) -> np.ndarray:
        """G(q) (6, 3) of eq. 8.1: gravity(q, g) = G(q) g for any gravity vector g in the base frame.

        g(q) = dV/dq with V = -M g . c(q) (eq. 3.14), c the centre of mass: G(q) = -M J_c(q)^T.
        Independent of ModelTerms (it is the structure the gravity sources of chapter 8 use).
        """
        q = _joint_vector("q", q)
        jacobian_com = pin.jacobianCenterOfMass(self.pin_model, self._data, q, False)
        return -self._data.mass[0] * jacobian_com.T

    def gravity(self, q, g=None) -> np.ndarray:
        """Gravity torque g(q) (6,) N m that holds the arm still (eq. 4.1 corrected, eq. 8.1).

        g: gravity vector in the arm base frame, m/s^2; default (0, 0, -gravity), the level base.
        """
        g = self._g_level if g is None else _vector("g", g, 3)
        tau = self.gravity_matrix(q) @ g
        return tau if self.terms.gravity else np.zeros(6)

    def mass_matrix(self, q) -> np.ndarray:
        """Inertia matrix (6, 6): Q(q) + Q_M (eqs. 3.10, 3.12), per ModelTerms (unity: identity)."""
        q = _joint_vector("q", q)
        if self.terms.unity_inertia:
            return np.eye(6)
        if not self.terms.link_inertia:
            return np.diag(self._armature)
        mass = pin.crba(self.pin_model, self._data, q).copy()
        mass[_LOWER] = mass.T[_LOWER]  # crba fills the upper triangle only
        return mass

    def coriolis(self, q, qd) -> np.ndarray:
        """Coriolis and centrifugal torque C(q, qd) qd (6,) N m (eq. 3.13); zero if switched off."""
        q, qd = _joint_vector_checked_later("q", q), _joint_vector_checked_later("qd", qd)
        if not self.terms.coriolis:
            return np.zeros(6)
        return _finite(pin.rnea(self.pin_model, self._data, q, qd, self._zero6).copy(), "coriolis", q=q, qd=qd)

    def coriolis_matrix(self, q, qd) -> np.ndarray:
        """C(q, qd) (6, 6) with C qd = coriolis(q, qd) and dQ/dt - 2 C skew-symmetric (Christoffel form)."""
        q, qd = _joint_vector("q", q), _joint_vector("qd", qd)
        return pin.computeCoriolisMatrix(self.pin_model, self._data, q, qd).copy()

    def friction(self, qd) -> np.ndarray:
        """Friction torque F(qd) (6,) N m of the look-up table (eq. 3.19); zero if switched off."""
        qd = _joint_vector_checked_later("qd", qd)
        if not self.terms.friction:
            _finite(qd, "friction", qd=qd)  # the switched-off term still refuses a NaN velocity
            return np.zeros(6)
        return _finite(self.friction_table(qd), "friction", qd=qd)

    def inertia_solve(self, q, rhs, added_inertia=None) -> np.ndarray:
        """x (6,) with (Q(q) + Q_M + diag(added_inertia)) x = rhs (per ModelTerms; unity: I + diag).

        rhs: (6,) joint torques N m; added_inertia: (6,) kg m^2 >= 0 added on the diagonal (default
        none), e.g. the implicit spring-damper of a compliant joint; x in rad/s^2. Pinocchio's aba at
        zero velocity and zero gravity with the added inertia as extra armature: O(n), no matrix
        formed (eqs. 3.10, 3.12).
        """
        q, rhs = _joint_vector_checked_later("q", q), _joint_vector_checked_later("rhs", rhs)
        if added_inertia is None:
            added = self._zero6
        else:
            added = _joint_vector_checked_later("added_inertia", added_inertia)
        if self.terms.unity_inertia:
            x = rhs / (1.0 + added)
        elif not self.terms.link_inertia:
            x = rhs / (self._armature + added)  # > 0: motor inertia is on when link inertia is off
        else:
            values = added.tolist()
            if values != self._solve_added:  # a simulator passes the same inertia step after step
                if not min(values) >= 0.0:  # (also False for NaN)
                    raise DynamicsError(f"added_inertia must be finite and >= 0, got {values}")
                self._solve_model.armature = self._armature + added
                self._solve_added = values
            x = pin.aba(self._solve_model, self._solve_data, q, self._zero6, rhs).copy()
        return _finite(x, "inertia_solve", q=q, rhs=rhs, added_inertia=added)

    # -- moving-base terms ---------------------------------------------------------------------
    def _load_floating(self, q, qd, base: BaseMotion) -> None:
        self._loaded_base = None  # the buffers no longer hold the gravity-loaded base of _full_rnea
        self._fq[:7] = base.ff_configuration
        self._fq[7:] = q
        self._fv[:6] = base.ff_velocity
        self._fv[6:] = qd
        self._fa[:6] = base.ff_acceleration
        self._fa[6:] = 0.0

    def platform_terms(self, q, qd, base: BaseMotion) -> PlatformTerms:
        """PF, PV qd and g_p (eqs. 7.27-7.29, 7.31) for a prescribed base motion, N m each.

        rnea on the floating model is quadratic in the velocity (v_base, qd): its value at
        (v_base, 0) is PF, the part bilinear in v_base and qd is PV qd, the part quadratic in qd is
        C qd; the base acceleration (no gravity) enters PF only.
        """
        q, qd = _joint_vector_checked_later("q", q), _joint_vector_checked_later("qd", qd)
        base = _base(base)
        self._load_floating(q, self._zero6, base)
        pf = pin.rnea(self.pin_floating, self._fdata, self._fq, self._fv, self._fa)[6:].copy()
        self._fv[6:] = qd
        with_qd = pin.rnea(self.pin_floating, self._fdata, self._fq, self._fv, self._fa)[6:]
        cqd = pin.rnea(self.pin_model, self._data, q, qd, self._zero6)
        pv = with_qd - pf - cqd
        gp = self.gravity_matrix(q) @ base.gravity_in_base(self._g_level)
        return PlatformTerms(_finite(pf, "PF", q=q), _finite(pv, "PV", q=q, qd=qd), _finite(gp, "g_p", q=q))

    def inverse_dynamics(self, q, qd, qdd, base: BaseMotion | None = None) -> np.ndarray:
        """Joint torques u (6,) N m of eq. 7.32 without friction (eq. 3.9 when base is None).

        u = PF + PV qd + (Q + Q_M) qdd + C qd + g_p, each per ModelTerms.
        """
        if self._full:
            tau = self._full_rnea(q, qd, qdd, base)
            if tau is not None:
                return tau
        q, qd, qdd = _joint_vector_checked_later("q", q), _joint_vector_checked_later("qd", qd), _joint_vector_checked_later("qdd", qdd)
        tau = self._inertial_term(q, qdd) + self.bias(q, qd, base)
        return _finite(tau, "inverse_dynamics", q=q, qd=qd, qdd=qdd)

    def _full_rnea(self, q, qd, qdd, base):
        """The hot path: every term of eq. 7.32 (friction aside) in ONE rnea call.

        Fixed base: the 6-DOF model with level gravity. Moving base: the free-flyer model, the base
        motion (with gravity as an upward base acceleration) loaded into the preallocated buffers
        once per BaseMotion object. Returns None on malformed input, for the checked slow path to name it.
        """
        try:
            if len(q) != 6 or len(qd) != 6 or len(qdd) != 6:
                return None
            if base is None:
                tau = pin.rnea(self._gravity_model, self._gdata, q, qd, qdd)
            else:
                if base is not self._loaded_base:
                    self._load_base(base)
                fq, fv, fa = self._fq, self._fv, self._fa
                fq[7:] = q
                fv[6:] = qd
                fa[6:] = qdd
                tau = pin.rnea(self.pin_floating, self._fdata, fq, fv, fa)[6:]
        except (TypeError, ValueError):
            return None
        if not math.isfinite(tau @ tau):
            return None  # the checked path names the non-finite argument
        return tau

    def _load_base(self, base) -> None:
        base = _base(base)
        self._fq[:7] = base.ff_configuration
        self._fv[:6] = base.ff_velocity
        self._fa[:6] = base.ff_acceleration
        self._fa[:3] -= base.rotation_base_in_world.T @ self._g_level  # gravity = base accelerating upwards
        self._loaded_base = base

    def bias(self, q, qd, base: BaseMotion | None = None) -> np.ndarray:
        """Everything of eq. 7.32 but the inertial term and friction: PF + PV qd + C qd + g_p (per ModelTerms)."""
        q, qd = _joint_vector("q", q), _joint_vector("qd", qd)
        t = self.terms
        tau = self.coriolis(q, qd) if t.coriolis else np.zeros(6)
        if t.gravity:
            g = self._g_level if (base is None or not t.platform_gravity) else _base(base).gravity_in_base(self._g_level)
            tau = tau + self.gravity_matrix(q) @ g
        if base is not None and (t.platform_force or t.platform_velocity):
            pf, pv, _ = self.platform_terms(q, qd, base)
            tau = tau + (pf if t.platform_force else 0.0) + (pv if t.platform_velocity else 0.0)
        return tau

    def rigid_body_terms(self, q, qd, base: BaseMotion | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(bias, inertia) at one state: bias (6,) N m = PF + PV qd + C qd + g_p (what
        ``inverse_dynamics`` gives at zero acceleration) and inertia (6, 6) kg m^2 = Q(q) + Q_M
        (``mass_matrix``), each per ModelTerms (eq. 7.32 without friction: u = inertia qdd + bias).

        The simulator's once-per-step call: with every term on, one rnea and one crba and no other
        work (the checked per-term path otherwise). Fresh arrays, never views of Pinocchio's data.
        """
        q, qd = _joint_vector_checked_later("q", q), _joint_vector_checked_later("qd", qd)
        bias = self._full_rnea(q, qd, self._zero6, base) if self._full else None
        if bias is None:
            bias = self.bias(q, qd, base)
            mass = self.mass_matrix(q)
        else:
            bias = bias.copy()
            mass = pin.crba(self.pin_model, self._data, q)  # a new array (upper triangle computed)
            mass[_LOWER] = mass.T[_LOWER]
        return _finite(bias, "bias", q=q, qd=qd), _finite(mass.ravel(), "inertia", q=q).reshape(6, 6)

    def _inertial_term(self, q, qdd) -> np.ndarray:
        if self.terms.unity_inertia:
            return qdd.copy()
        if not self.terms.link_inertia:
            return self._armature * qdd
        return pin.rnea(self.pin_model, self._data, q, self._zero6, qdd).copy()

    def forward_dynamics(self, q, qd, u, base: BaseMotion | None = None) -> np.ndarray:
        """Joint accelerations qdd (6,) rad/s^2 = (Q + Q_M)^-1 (u - PF - PV qd - C qd - g_p - F(qd)).

        Friction included (per ModelTerms); stiction and limits are the simulator's business.
        """
        q, qd, u = _joint_vector_checked_later("q", q), _joint_vector_checked_later("qd", qd), _joint_vector_checked_later("u", u)
        rhs = u - self.friction(qd)
        bias = self._full_rnea(q, qd, self._zero6, base) if self._full else None
        rhs -= bias if bias is not None else self.bias(q, qd, base)
        if self.terms.unity_inertia:
            qdd = rhs
        elif not self.terms.link_inertia:
            qdd = rhs / self._armature
        else:
            # aba at zero velocity and zero gravity is exactly (Q + Q_M)^-1 rhs
            qdd = pin.aba(self.pin_model, self._data, q, self._zero6, rhs).copy()
        return _finite(qdd, "forward_dynamics", q=q, qd=qd, u=u)


_LOWER = np.tril_indices(6, -1)


def _vector(name: str, value, n: int) -> np.ndarray:
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (n,):
        array = value  # the per-cycle case (asarray would not copy it either)
    else:
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as error:
            raise DynamicsError(f"{name} must be {n} numbers, got {value!r}") from error
        if array.shape != (n,):
            raise DynamicsError(f"{name} must have shape ({n},), got {array.shape}")
    if not all(map(math.isfinite, array.tolist())):  # Python floats: 3x cheaper than np.isfinite().all()
        raise DynamicsError(f"{name} must be finite, got {array.tolist()}")
    return array


def _joint_vector(name: str, value) -> np.ndarray:
    return _vector(name, value, 6)


def _joint_vector_checked_later(name: str, value) -> np.ndarray:
    """Fast path of the hot calls: a float (6,) array passes untouched, since the caller checks its
    RESULT with _finite (a NaN or Inf input never leaves silently, and is then named)."""
    if type(value) is np.ndarray and value.shape == (6,) and value.dtype == np.float64:
        return value
    return _vector(name, value, 6)


def _base(base) -> BaseMotion:
    if not isinstance(base, BaseMotion):
        raise DynamicsError(f"base must be a BaseMotion or None, got {type(base).__name__}")
    return base


def _finite(tau: np.ndarray, what: str, **inputs) -> np.ndarray:
    """Never return NaN silently: a non-finite result names the term and the inputs."""
    if not all(map(math.isfinite, tau.tolist())):  # Python floats: 3x cheaper than np.isfinite().all()
        for name, value in inputs.items():
            if not np.isfinite(value).all():
                raise DynamicsError(f"{name} must be finite, got {np.asarray(value).tolist()}")
        shown = ", ".join(f"{k}={np.asarray(v).round(4).tolist()}" for k, v in inputs.items())
        raise DynamicsError(f"{what} is not finite for {shown}")
    return tau
