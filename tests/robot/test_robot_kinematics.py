"""Forward kinematics and Jacobians of the robot layer against independent computations.

Oracles: the UR5e's standard DH and the Panda's modified DH written out here, yourdfpy's own
forward kinematics, and finite differences of the forward kinematics (central, h = 1e-6)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yourdfpy

from paraservo_viz.core.se3 import exp_twist, inverse, matrix_to_pose, pose_to_matrix, thetau_from_rotation
from paraservo_viz.robot import Arm, base_jacobian, camera_kinematics, forward_kinematics, load_robot

PI = math.pi
UR5E_D = (0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996)
UR5E_A = (0.0, -0.425, -0.3922, 0.0, 0.0, 0.0)
UR5E_ALPHA = (PI / 2, 0.0, 0.0, PI / 2, -PI / 2, 0.0)
PANDA_A = (0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088)
PANDA_D = (0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0)
PANDA_ALPHA = (0.0, -PI / 2, PI / 2, PI / 2, -PI / 2, PI / 2, PI / 2)
H = 1e-6


def dh_standard(theta, d, a, alpha):
    """Standard DH: Rz(theta) Tz(d) Tx(a) Rx(alpha), written out."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


def dh_modified(theta, d, a, alpha):
    """Craig's modified DH: Rx(alpha) Tx(a) Rz(theta) Tz(d), written out."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st, 0, a], [st * ca, ct * ca, -sa, -d * sa], [st * sa, ct * sa, ca, d * ca], [0, 0, 0, 1]])


def ur5e_dh(q):
    M = np.eye(4)
    for i in range(6):
        M = M @ dh_standard(q[i], UR5E_D[i], UR5E_A[i], UR5E_ALPHA[i])
    return M


def panda_dh(q):
    M = np.eye(4)
    for i in range(7):
        M = M @ dh_modified(q[i], PANDA_D[i], PANDA_A[i], PANDA_ALPHA[i])
    return M @ np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.107], [0, 0, 0, 1.0]])


def random_q(robot, rng, count):
    lo = np.maximum(robot.lower, -PI)
    hi = np.minimum(robot.upper, PI)
    return rng.uniform(lo, hi, (count, robot.n_joints))


@pytest.mark.parametrize("name, ee, oracle", [("ur5e", "tool0", ur5e_dh), ("panda", "panda_link8", panda_dh)])
def test_forward_kinematics_matches_the_published_dh(rng, name, ee, oracle):
    robot = load_robot(name, ee)
    qs = random_q(robot, rng, 50)
    batch = forward_kinematics(robot.chain, qs)
    for q, M in zip(qs, batch):
        np.testing.assert_allclose(forward_kinematics(robot.chain, q), oracle(q), atol=1e-12)
        np.testing.assert_array_equal(M, forward_kinematics(robot.chain, q))  # batch == single


@pytest.mark.parametrize("name, ee", [("ur5e", "tool0"), ("panda", "panda_link8")])
def test_forward_kinematics_matches_yourdfpy(rng, name, ee):
    robot = load_robot(name, ee)
    urdf = yourdfpy.URDF.load(str(robot.path), load_meshes=False)
    for q in random_q(robot, rng, 20):
        urdf.update_cfg(q)
        np.testing.assert_allclose(
            forward_kinematics(robot.chain, q), urdf.get_transform(ee, urdf.base_link), atol=1e-12
        )


def fd_base_jacobian(chain, q):
    """Central differences: v from the end-effector origin, w from R(q+h) R(q-h)^T = exp(2h [w]x)."""
    n = len(q)
    J = np.zeros((6, n))
    for i in range(n):
        dq = np.zeros(n)
        dq[i] = H
        Mp, Mm = forward_kinematics(chain, q + dq), forward_kinematics(chain, q - dq)
        J[:3, i] = (Mp[:3, 3] - Mm[:3, 3]) / (2 * H)
        J[3:, i] = thetau_from_rotation(Mp[:3, :3] @ Mm[:3, :3].T) / (2 * H)
    return J


def fd_camera_jacobian(chain, q, eMc):
    """Central differences of the camera motion bMc(q)^-1 bMc(q +- h e_i), as (t, theta u)."""
    bMc = inverse(camera_kinematics(chain, q, eMc)[0])
    n = len(q)
    J = np.zeros((6, n))
    for i in range(n):
        dq = np.zeros(n)
        dq[i] = H
        plus = matrix_to_pose(inverse(bMc) @ inverse(camera_kinematics(chain, q + dq, eMc)[0]))
        minus = matrix_to_pose(inverse(bMc) @ inverse(camera_kinematics(chain, q - dq, eMc)[0]))
        J[:, i] = (plus - minus) / (2 * H)
    return J


def relative_error(A, B):
    return np.linalg.norm(A - B) / np.linalg.norm(B)


@pytest.mark.parametrize("name, ee", [("ur5e", "tool0"), ("panda", "panda_link8")])
def test_base_jacobian_matches_finite_differences(rng, name, ee):
    robot = load_robot(name, ee)
    qs = random_q(robot, rng, 20)
    batch = base_jacobian(robot.chain, qs)
    for q, J in zip(qs, batch):
        assert relative_error(J, fd_base_jacobian(robot.chain, q)) < 1e-6
        np.testing.assert_allclose(J, base_jacobian(robot.chain, q), atol=1e-14)


@pytest.mark.parametrize("name, ee", [("ur5e", "tool0"), ("panda", "panda_link8")])
def test_camera_jacobian_matches_finite_differences_of_the_camera_pose(rng, name, ee):
    robot = load_robot(name, ee)
    for q in random_q(robot, rng, 20):
        eMc = pose_to_matrix(np.concatenate((rng.uniform(-0.2, 0.2, 3), rng.uniform(-1, 1, 3))))
        J = camera_kinematics(robot.chain, q, eMc)[1]
        assert relative_error(J, fd_camera_jacobian(robot.chain, q, eMc)) < 1e-6


def test_camera_motion_is_the_exponential_of_jc_dq(rng):
    """bMc(q)^-1 bMc(q + dq) = exp(J_c dq) up to O(|dq|^2): the camera twist convention of the paper README."""
    arm = Arm.load("ur5e", eMc=[0.02, -0.01, 0.1, 0.3, -0.2, 0.1], base_pose=[0.5, 0.2, -0.1, 0.1, 0.2, 0.3])
    for q in random_q(arm.robot, rng, 20):
        dq = rng.normal(size=6)
        dq *= 1e-7 / np.linalg.norm(dq)
        wMc = inverse(arm.camera_pose(q))
        motion = inverse(wMc) @ inverse(arm.camera_pose(q + dq))
        predicted = exp_twist(arm.camera_jacobian(q) @ dq)
        step = np.linalg.norm(arm.camera_jacobian(q) @ dq)
        assert np.abs(motion - predicted).max() < 1e-6 * step


def test_jacobian_equals_the_adjoint_of_the_base_jacobian(rng):
    """J_c = [[cRb, -cRb [p_c - p_e]x], [0, cRb]] J (the formula of the kinematics docstring)."""
    robot = load_robot("ur5e")
    eMc = pose_to_matrix([0.03, 0.02, 0.12, 0.4, 0.1, -0.2])
    for q in random_q(robot, rng, 10):
        bMe = forward_kinematics(robot.chain, q)
        bMc = bMe @ eMc
        cRb = bMc[:3, :3].T
        r = bMc[:3, 3] - bMe[:3, 3]
        skew_r = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        X = np.block([[cRb, -cRb @ skew_r], [np.zeros((3, 3)), cRb]])
        np.testing.assert_allclose(
            camera_kinematics(robot.chain, q, eMc)[1], X @ base_jacobian(robot.chain, q), atol=1e-12
        )


GENERIC_URDF = """<?xml version="1.0"?>
<robot name="generic">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="side"/><link name="tip"/>
  <joint name="fixed_mount" type="fixed"><parent link="base"/><child link="a"/>
    <origin xyz="0.1 0 0.2" rpy="0.3 0 0.1"/></joint>
  <joint name="j_side" type="revolute"><parent link="a"/><child link="side"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0.1 0.3" rpy="0 0.5 0"/><axis xyz="0 2 1"/>
    <limit lower="-3" upper="3" velocity="2" effort="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="b"/><child link="c"/>
    <origin xyz="0.2 0 0" rpy="0 0 0.7"/><axis xyz="0.6 0.8 0"/>
    <limit lower="-0.5" upper="0.5" velocity="0.3" effort="1"/></joint>
  <joint name="spin" type="continuous"><parent link="c"/><child link="tip"/>
    <origin xyz="0 0 0.1" rpy="0.2 0.1 0"/><axis xyz="0 0 -1"/></joint>
</robot>
"""


def test_generic_chain_prismatic_continuous_off_path_and_tilted_axes(tmp_path, rng):
    """Any URDF: a fixed mount, a joint off the path (its column is 0), a tilted non-unit axis, a
    prismatic joint, a continuous joint with a -z axis; FK vs yourdfpy, Jacobians vs differences."""
    path = tmp_path / "generic.urdf"
    path.write_text(GENERIC_URDF)
    robot = load_robot(str(path), "tip")
    assert robot.joint_names == ("j_side", "j1", "slide", "spin")
    assert [j.name for j in robot.path_joints] == ["fixed_mount", "j1", "slide", "spin"]
    assert robot.max_velocity[3] == np.inf and robot.upper[3] == np.inf
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False)
    eMc = pose_to_matrix([0.01, 0.02, 0.05, 0.1, 0.2, 0.3])
    for _ in range(10):
        q = rng.uniform(-0.5, 0.5, 4)
        urdf.update_cfg(q)
        np.testing.assert_allclose(forward_kinematics(robot.chain, q), urdf.get_transform("tip", "base"), atol=1e-12)
        J = base_jacobian(robot.chain, q)
        assert np.all(J[:, 0] == 0.0)
        assert relative_error(J, fd_base_jacobian(robot.chain, q)) < 1e-6
        Jc = camera_kinematics(robot.chain, q, eMc)[1]
        assert relative_error(Jc, fd_camera_jacobian(robot.chain, q, eMc)) < 1e-6
