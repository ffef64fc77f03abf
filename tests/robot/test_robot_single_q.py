"""The single-q fast path (generated straight-line Python) equals the vectorised numpy path."""

import numpy as np
import pytest

from paraservo_viz.robot import Arm, camera_kinematics


@pytest.mark.parametrize("name", ["ur5e", "panda"])
def test_single_q_camera_state_equals_the_numpy_path(name):
    rng = np.random.default_rng(7)
    arm = Arm.load(name, eMc=[0.01, -0.02, 0.1, 0.1, 0.2, -0.3], base_pose=[0.3, -0.2, 0.5, 0.4, -0.1, 0.2])
    qs = rng.uniform(-3.0, 3.0, (100, arm.n_joints))
    cMw_batch, J_batch = arm.camera_state(qs)  # (100, 4, 4), (100, 6, n): the numpy path
    cMb, J_np = camera_kinematics(arm.chain, qs, arm.eMc)
    assert np.allclose(cMw_batch, cMb @ np.linalg.inv(arm.wMb), rtol=0, atol=1e-12)
    for q, cMw_ref, J_ref in zip(qs, cMw_batch, J_batch):
        cMw, J = arm.camera_state(q)
        assert cMw.shape == (4, 4) and J.shape == (6, arm.n_joints)
        assert np.max(np.abs(cMw - cMw_ref)) <= 1e-12 * np.max(np.abs(cMw_ref))
        assert np.max(np.abs(J - J_ref)) <= 1e-12 * np.max(np.abs(J_ref))


@pytest.mark.parametrize("name", ["ur5e", "panda"])
def test_certified_joint_velocities_equal_the_svd_pseudo_inverse(name):
    rng = np.random.default_rng(3)
    arm = Arm.load(name, velocity_limits=False)
    for _ in range(50):
        q = rng.uniform(-2.0, 2.0, arm.n_joints)
        T = rng.normal(size=6)
        v = arm.joint_velocities(T, q)
        J = arm.camera_jacobian(q)
        if v.damping == 0.0:
            ref = np.linalg.pinv(J) @ T
            assert np.max(np.abs(v.qdot - ref)) <= 1e-12 * np.max(np.abs(ref)) * max(1.0, np.linalg.cond(J) / 10)
        assert v.sigma_min == pytest.approx(np.linalg.svd(J, compute_uv=False)[-1], rel=1e-12)
