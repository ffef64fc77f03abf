"""The arm: camera pose, damped least squares, velocity and position limits, singularities."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from paraservo_viz.core.se3 import inverse, matrix_to_pose, pose_to_matrix
from paraservo_viz.robot import MAX_DAMPING, SINGULAR_THRESHOLD, Arm, forward_kinematics

Q_GOOD = np.array([0.3, -1.2, 1.5, -1.9, -1.4, 0.4])  # sigma_min(J_c) ~ 0.21
EMC = [0.0, 0.0, 0.1, 0.0, 0.0, 0.0]
BASE = [0.4, -0.2, 0.3, 0.2, -0.1, 0.3]


@pytest.fixture
def arm() -> Arm:
    return Arm.load("ur5e", "tool0", eMc=EMC, base_pose=BASE)


def test_camera_pose_is_the_inverse_of_base_fk_and_emc(arm, rng):
    qs = rng.uniform(-math.pi, math.pi, (10, 6))
    batch = arm.camera_pose(qs)
    for q, cMw in zip(qs, batch):
        expected = inverse(pose_to_matrix(BASE) @ forward_kinematics(arm.chain, q) @ pose_to_matrix(EMC))
        np.testing.assert_allclose(arm.camera_pose(q), expected, atol=1e-12)
        np.testing.assert_allclose(cMw, expected, atol=1e-12)
        state_pose, J = arm.camera_state(q)
        np.testing.assert_array_equal(state_pose, arm.camera_pose(q))
        np.testing.assert_array_equal(J, arm.camera_jacobian(q))
        np.testing.assert_allclose(arm.world_camera(q) @ cMw, np.eye(4), atol=1e-12)


def test_away_from_singularities_qdot_is_the_exact_pseudo_inverse(arm):
    T = np.array([0.02, -0.01, 0.03, 0.05, -0.02, 0.04])
    v = arm.joint_velocities(T, Q_GOOD)
    assert v.damping == 0.0 and v.scale == 1.0 and v.warnings == () and not v.singular
    assert v.sigma_min > SINGULAR_THRESHOLD
    np.testing.assert_allclose(arm.camera_jacobian(Q_GOOD) @ v.qdot, T, atol=1e-12)
    np.testing.assert_allclose(v.qdot, np.linalg.pinv(arm.camera_jacobian(Q_GOOD)) @ T, atol=1e-12)


def test_velocity_limits_scale_every_joint_by_one_factor(arm):
    T = np.array([0.5, -0.3, 0.4, 2.0, -1.0, 3.0])  # far beyond pi rad/s in joint space
    free = dataclasses.replace(arm, velocity_limits=False).joint_velocities(T, Q_GOOD)
    v = arm.joint_velocities(T, Q_GOOD)
    ratio = np.abs(free.qdot) / arm.max_velocity
    assert ratio.max() > 1.0
    assert v.scale == pytest.approx(1.0 / ratio.max(), rel=1e-12)
    np.testing.assert_allclose(v.qdot, free.qdot * v.scale, atol=1e-15)  # direction kept
    assert np.abs(v.qdot).max() == pytest.approx(math.pi, rel=1e-12)
    worst = arm.joint_names[int(np.argmax(ratio))]
    assert any(f"joint velocities scaled by {v.scale:.3g} ({worst} at its limit 3.142 rad/s)" in w for w in v.warnings)


def test_position_limits_are_never_exceeded_over_random_runs(rng):
    """Random twists for many steps with tight limits: every q stays inside, and each clamp is named."""
    arm = Arm.load("ur5e", eMc=EMC)
    tight = dataclasses.replace(arm.robot, lower=Q_GOOD - 0.3, upper=Q_GOOD + 0.3)
    arm = dataclasses.replace(arm, robot=tight)
    stopped_seen = set()
    for _run in range(5):
        q = Q_GOOD.copy()
        for _ in range(300):
            step = arm.servo_step(rng.normal(size=6) * 0.3, q, 0.05)
            assert np.all(step.q >= tight.lower) and np.all(step.q <= tight.upper)
            for name in step.motion.stopped:
                i = arm.joint_names.index(name)
                assert step.q[i] in (tight.lower[i], tight.upper[i])
                assert any(f"joint {name} stopped at its" in w for w in step.warnings)
                stopped_seen.add(name)
            inside = [n for n in arm.joint_names if n not in step.motion.stopped]
            for name in inside:  # joints not stopped moved by exactly qdot dt
                i = arm.joint_names.index(name)
                assert step.q[i] == pytest.approx(q[i] + step.velocities.qdot[i] * 0.05, abs=1e-15)
            q = step.q
    assert stopped_seen  # the runs did hit limits


def pose_servo(arm, q, target, steps, gain=2.0, dt=0.02):
    """A pose-based servo through the arm: T = gain (t, theta u) of the target camera in the current one."""
    last = None
    for _ in range(steps):
        cMw, J = arm.camera_state(q)
        T = gain * matrix_to_pose(cMw @ inverse(target))
        last = arm.servo_step(T, q, dt, J)
        q = last.q
    return q, last


def test_a_target_beyond_a_joint_limit_stops_that_joint_at_the_limit(arm):
    """The target needs the elbow at 1.8 rad, its limit is 1.6: the elbow ends exactly at 1.6, named."""
    upper = arm.upper.copy()
    upper[2] = 1.6
    limited = dataclasses.replace(arm, robot=dataclasses.replace(arm.robot, upper=upper))
    q_target = Q_GOOD.copy()
    q_target[2] = 1.8
    target = arm.camera_pose(q_target)
    q, last = pose_servo(limited, Q_GOOD, target, 400)
    assert q[2] == 1.6
    assert last.motion.stopped == ("elbow_joint",)
    assert "joint elbow_joint stopped at its upper limit 1.6" in last.warnings
    free_q, _ = pose_servo(arm, Q_GOOD, target, 400)  # without the limit it gets there
    np.testing.assert_allclose(free_q, q_target, atol=1e-6)


@pytest.mark.parametrize("joint, name", [(4, "wrist singularity q5 = 0"), (2, "elbow stretched q3 = 0")])
def test_a_singular_configuration_warns_and_stays_bounded(arm, joint, name):
    T = np.array([0.05, 0.02, -0.03, 0.1, 0.05, -0.1])
    for offset in (0.0, 1e-9, 1e-6, 1e-3):
        q = Q_GOOD.copy()
        q[joint] = offset
        v = dataclasses.replace(arm, velocity_limits=False).joint_velocities(T, q)
        assert v.sigma_min < 1e-2
        assert v.damping > 0.9 * MAX_DAMPING
        assert v.singular
        assert v.warnings and v.warnings[0].startswith(f"near a singularity: sigma_min(J_c) = {v.sigma_min:.3g} < 0.02")
        assert np.linalg.norm(v.qdot) <= np.linalg.norm(T) / (2 * v.damping) * (1 + 1e-9)
        if offset > 0:
            undamped = np.linalg.pinv(arm.camera_jacobian(q), rcond=1e-15) @ T
            assert np.linalg.norm(undamped) > 10 * np.linalg.norm(v.qdot)


def test_damping_rule_is_continuous_at_the_threshold(arm):
    """lambda^2 = (1 - (sigma_min / eps)^2) lambda_max^2 below eps: lambda -> 0 as sigma_min -> eps."""
    T = np.ones(6) * 0.01
    q = Q_GOOD.copy()
    eps = 1.001 * arm.joint_velocities(T, q).sigma_min
    v = dataclasses.replace(arm, singular_threshold=eps).joint_velocities(T, q)
    expected = math.sqrt(1 - (v.sigma_min / eps) ** 2) * MAX_DAMPING
    assert v.damping == pytest.approx(expected, rel=1e-9) and v.damping < 0.05 * MAX_DAMPING
    exact = arm.joint_velocities(T, q).qdot
    assert np.linalg.norm(v.qdot - exact) < 1e-3 * np.linalg.norm(exact)


def test_step_integrates_exactly_and_limits_can_be_switched_off(arm):
    q = Q_GOOD.copy()
    qdot = np.array([0.1, -0.2, 0.3, 0.0, 0.5, -0.6])
    st = arm.step(q, qdot, 0.1)
    np.testing.assert_array_equal(st.q, q + qdot * 0.1)
    assert st.stopped == () and st.warnings == ()
    over = arm.step(q, np.array([0.0, 0.0, 100.0, 0, 0, 0]), 0.1)
    assert over.q[2] == math.pi and over.stopped == ("elbow_joint",)
    assert over.qdot[2] == pytest.approx((math.pi - q[2]) / 0.1)
    free = dataclasses.replace(arm, position_limits=False).step(q, np.array([0.0, 0.0, 100.0, 0, 0, 0]), 0.1)
    assert free.q[2] == q[2] + 10.0 and free.stopped == ()


def test_a_users_urdf_joints_are_named_by_their_number_in_the_warnings(tmp_path):
    """Joint names are the URDF file's content: a user's file's joints are "<joint> k" in every
    warning (the velocity scale named "sk-live-SECRET at its limit"), the built-ins' by name."""
    from paraservo_viz.robot import robots_dir

    text = (robots_dir() / "ur5e.urdf").read_text()
    names = Arm.load("ur5e").joint_names
    for i, name in enumerate(names):
        text = text.replace(f'"{name}"', f'"sk-live-SECRET{i}"')
    (tmp_path / "mine.urdf").write_text(text)
    mine = Arm.load(str(tmp_path / "mine.urdf"), "tool0", eMc=EMC, base_pose=BASE)
    T = np.array([0.5, -0.3, 0.4, 2.0, -1.0, 3.0])
    warned = (
        mine.joint_velocities(T, Q_GOOD).warnings
        + Arm.load("ur5e", "tool0", eMc=EMC).joint_velocities(T, Q_GOOD).warnings
    )
    upper = mine.upper.copy()
    upper[2] = 1.6
    limited = dataclasses.replace(mine, robot=dataclasses.replace(mine.robot, upper=upper))
    q_target = Q_GOOD.copy()
    q_target[2] = 1.8
    _, last = pose_servo(limited, Q_GOOD, limited.camera_pose(q_target), 400)
    warned += last.warnings
    assert not [w for w in warned if "SECRET" in w], warned
    assert any("(<joint> " in w and "at its limit" in w for w in warned), warned
    assert any(w.startswith("<joint> ") and "stopped at its upper limit 1.6" in w for w in last.warnings), warned
    assert any(f"({n} at its limit" in w for w in warned for n in names)  # the built-in: by name


def test_an_arm_of_no_known_home_starts_well_conditioned(tmp_path):
    """An uploaded URDF started at the middle of its limits: q = 0 for the UR5e's symmetric ones, a
    singularity (sigma_min(J_c) ~ 1e-17: "near a singularity" at the first step). The start is the
    best-conditioned of seeded draws in the middle half of each range, the same on every call."""
    from paraservo_viz.app.robot_panel import placed_robot
    from paraservo_viz.robot import robots_dir
    from paraservo_viz.scenario import Scenario

    (tmp_path / "myarm.urdf").write_text((robots_dir() / "ur5e.urdf").read_text())
    arm = Arm.load(str(tmp_path / "myarm.urdf"), eMc=EMC)
    sigma = lambda q: np.linalg.svd(arm.camera_jacobian(q), compute_uv=False)[-1]  # noqa: E731
    assert sigma((arm.lower + arm.upper) / 2) < 1e-12
    q = arm.well_conditioned_q()
    assert np.array_equal(q, arm.well_conditioned_q()) and sigma(q) > 5 * SINGULAR_THRESHOLD
    span = arm.upper - arm.lower
    assert np.all(q >= arm.lower + span / 4 - 1e-12) and np.all(q <= arm.upper - span / 4 + 1e-12)
    robot = placed_robot(Scenario.paper(), str(tmp_path / "myarm.urdf"))
    assert np.array_equal(robot.q0, q)
    start = pose_to_matrix(Scenario.paper().initial_pose)
    np.testing.assert_allclose(robot.arm.camera_pose(robot.q0), start, atol=1e-9)  # the camera where it was
