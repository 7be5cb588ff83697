"""The generated URDF is the arm of pa10_dynamics: Pinocchio's URDF parser on it gives the same
inverse dynamics and gravity as PA10Model to 1e-9 at random states (fixed base)."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from pa10_description import BASE_LINK, ROOT_LINK, robot_description
from pa10_description.urdf import matrix_to_rpy
from pa10_dynamics import JOINT_NAMES, ModelTerms, PA10Model, PA10Parameters

pytestmark = pytest.mark.parallel

TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def urdf() -> str:
    return robot_description()


def _states(count: int, seed: int = 7):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(-np.pi, np.pi, 6), rng.uniform(-2.0, 2.0, 6), rng.uniform(-10.0, 10.0, 6)


def test_urdf_is_well_formed_with_the_platform_root_and_six_revolute_joints(urdf: str) -> None:
    robot = ET.fromstring(urdf)
    joints = {j.get("name"): j for j in robot.findall("joint")}
    revolute = [name for name, j in joints.items() if j.get("type") == "revolute"]
    assert revolute == list(JOINT_NAMES)
    children = {j.find("child").get("link") for j in joints.values()}
    roots = {link.get("name") for link in robot.findall("link")} - children
    assert roots == {ROOT_LINK}
    base = joints["pa10_base_joint"]
    assert base.find("parent").get("link") == ROOT_LINK and base.find("child").get("link") == BASE_LINK
    params = PA10Parameters.load()
    assert [float(v) for v in base.find("origin").get("xyz").split()] == [params.offset_x, 0.0, 0.0]
    for i, name in enumerate(JOINT_NAMES):
        limit = joints[name].find("limit")
        assert float(limit.get("effort")) == pytest.approx(params.rated_torque[i])
        assert float(limit.get("velocity")) == params.velocity_limit[i]
    masses = [float(m.get("value")) for m in robot.iter("mass")]
    assert masses == pytest.approx(params.masses.tolist(), abs=0)


@pytest.mark.parametrize("motor_inertia", [True, False], ids=["armature-matched", "no-motor-inertia"])
def test_pinocchio_model_from_urdf_matches_pa10model(urdf: str, motor_inertia: bool) -> None:
    model = pin.buildModelFromXML(urdf)
    assert (model.nq, model.nv) == (6, 6)
    assert list(model.names)[1:] == list(JOINT_NAMES)
    reference = PA10Model(terms=ModelTerms(motor_inertia=motor_inertia))
    # URDF has no armature element that Pinocchio reads: the motor inertia comes from the parameters
    model.armature = reference.params.motor_inertia.copy() if motor_inertia else np.zeros(6)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -reference.params.gravity, 0.0, 0.0, 0.0]))
    data = model.createData()
    worst_tau = worst_gravity = 0.0
    for q, qd, qdd in _states(200):
        tau = pin.rnea(model, data, q, qd, qdd)
        worst_tau = max(worst_tau, float(np.abs(tau - reference.inverse_dynamics(q, qd, qdd)).max()))
        gravity = pin.computeGeneralizedGravity(model, data, q)
        worst_gravity = max(worst_gravity, float(np.abs(gravity - reference.gravity(q)).max()))
    assert worst_tau < TOLERANCE, worst_tau
    assert worst_gravity < TOLERANCE, worst_gravity


def test_dh_frames_of_the_urdf_are_pa10model_frames(urdf: str) -> None:
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    reference = PA10Model()
    offset = np.eye(4)
    offset[0, 3] = reference.params.offset_x
    for q, _, _ in _states(20, seed=3):
        pin.framesForwardKinematics(model, data, q)
        expected = reference.forward_kinematics(q)
        for i in range(7):
            name = BASE_LINK if i == 0 else f"pa10_frame{i}"
            got = data.oMf[model.getFrameId(name)].homogeneous
            np.testing.assert_allclose(got, offset @ expected[i], atol=1e-12)


def test_payload_is_merged_into_link_6() -> None:
    params = PA10Parameters.load(payload_mass=0.5, payload_com=[0.0, 0.0, 0.05], payload_inertia=1e-4)
    model = pin.buildModelFromXML(robot_description(params))
    model.armature = params.motor_inertia.copy()
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.gravity, 0.0, 0.0, 0.0]))
    data = model.createData()
    reference = PA10Model(params)
    for q, qd, qdd in _states(20, seed=5):
        np.testing.assert_allclose(pin.rnea(model, data, q, qd, qdd), reference.inverse_dynamics(q, qd, qdd),
                                   atol=TOLERANCE, rtol=0)


def test_rpy_round_trips_through_pinocchio() -> None:
    rng = np.random.default_rng(1)
    for _ in range(50):
        rotation = pin.Quaternion(*rng.normal(size=4)).normalized().matrix()
        np.testing.assert_allclose(pin.rpy.rpyToMatrix(*matrix_to_rpy(rotation)), rotation, atol=1e-12)


def test_moving_platform_free_flyer_root_matches_pa10model_moving_base(urdf: str) -> None:
    """The URDF behind a free-flyer root at the platform centre (the platform's motion) gives the
    joint torques of eq. 7.32 that PA10Model computes for the arm base at Trans(rX) on it."""
    from pa10_dynamics import BaseMotion

    model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    reference = PA10Model()
    armature = np.zeros(model.nv)
    armature[6:] = reference.params.motor_inertia
    model.armature = armature
    model.gravity = pin.Motion(np.array([0.0, 0.0, -reference.params.gravity, 0.0, 0.0, 0.0]))
    data = model.createData()
    rng = np.random.default_rng(11)
    worst = 0.0
    for q, qd, qdd in _states(50, seed=13):
        rotation = pin.Quaternion(*rng.normal(size=4)).normalized().matrix()
        position, v, w, a, dw = (rng.uniform(-1.0, 1.0, 3) for _ in range(5))
        base = BaseMotion.from_platform(rotation, position, v, w, a, dw)
        v_local, w_local = rotation.T @ v, rotation.T @ w
        configuration = np.concatenate([position, pin.Quaternion(rotation).coeffs(), q])
        velocity = np.concatenate([v_local, w_local, qd])
        acceleration = np.concatenate([rotation.T @ a - np.cross(w_local, v_local), rotation.T @ dw, qdd])
        tau = pin.rnea(model, data, configuration, velocity, acceleration)[6:]
        worst = max(worst, float(np.abs(tau - reference.inverse_dynamics(q, qd, qdd, base)).max()))
    assert worst < TOLERANCE, worst
