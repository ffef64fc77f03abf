import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import RigidTransform, Rotation

from paraservo_viz.core import se3


def test_rotation_matches_scipy(rng):
    w = rng.normal(size=(200, 3)) * rng.uniform(0, 3, size=(200, 1))
    w[:5] *= 1e-7  # the small-angle branch
    assert np.allclose(se3.rotation_from_thetau(w), Rotation.from_rotvec(w).as_matrix(), atol=1e-13)


def test_thetau_round_trip_including_near_pi(rng):
    axis = rng.normal(size=(300, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    theta = np.concatenate(
        [rng.uniform(0, np.pi, 290), [0, 1e-9, 1e-5, np.pi - 1e-9, np.pi - 1e-6, np.pi, 2.0, 3.0, 3.14, 1.0]]
    )
    w = axis * theta[:, None]
    back = se3.thetau_from_rotation(se3.rotation_from_thetau(w))
    # theta u and -theta u are the same rotation at theta = pi
    same = np.linalg.norm(back - w, axis=1) < 1e-8
    flipped = (np.abs(theta - np.pi) < 1e-5) & (np.linalg.norm(back + w, axis=1) < 1e-5)
    assert np.all(same | flipped)


def test_exp_matches_scipy_and_expm(rng):
    T = rng.normal(size=(100, 6))
    T[:3, 3:] *= 1e-6  # small rotations
    dt = 0.37
    M = se3.exp_twist(T, dt)
    ref = RigidTransform.from_exp_coords(np.concatenate([T[:, 3:], T[:, :3]], axis=1) * dt).as_matrix()
    assert np.max(np.abs(M - ref)) < 1e-12
    for i in range(5):  # and the single-twist path against the matrix exponential of the twist
        xi = np.zeros((4, 4))
        xi[:3, :3] = se3.skew(T[i, 3:])
        xi[:3, 3] = T[i, :3]
        assert np.max(np.abs(se3.exp_twist(T[i], dt) - expm(xi * dt))) < 1e-12


def test_integrate_moves_camera_in_its_own_frame():
    # moving along the camera's +Z at 1 m/s for 0.5 s brings world points 0.5 m closer in Z
    cMo = se3.pose_to_matrix([0, 0, 1.0, 0, 0, 0])
    out = se3.integrate_twist(cMo, [0, 0, 1.0, 0, 0, 0], 0.5)
    assert np.allclose(out[:3, 3], [0, 0, 0.5])
    # integrating T then -T returns to the start (exactness of the exponential)
    T = np.array([0.1, -0.2, 0.3, 0.4, -0.5, 0.6])
    back = se3.integrate_twist(se3.integrate_twist(cMo, T, 0.7), -T, 0.7)
    assert np.allclose(back, cMo, atol=1e-14)


def test_pose_matrix_is_vispstyle():
    # cMo = vpHomogeneousMatrix(tx..tuz): X_c = R X_w + t
    r = np.array([0.1, 0.2, 0.3, 0.0, 0.0, np.pi / 2])
    M = se3.pose_to_matrix(r)
    assert np.allclose(M @ [1, 0, 0, 1], [0.1, 1.2, 0.3, 1])
    assert np.allclose(se3.matrix_to_pose(M), r)


def test_pose_error():
    a = se3.pose_to_matrix([0, 0, 1, 0, 0, 0])
    b = se3.pose_to_matrix([0.3, 0, 1, 0, 0.2, 0])
    dt, dr = se3.pose_error(a, b)
    assert dr == pytest.approx(0.2)
    assert dt > 0
    assert se3.pose_error(a, a) == (0.0, 0.0)


def test_one_and_many_are_bit_for_bit_equal(rng):
    """One pose / twist (Python floats) and a batch (arrays) run the same arithmetic: the batched
    simulator's trajectories are the single simulator's bit for bit only if these agree exactly."""
    T = rng.normal(size=(200, 6)) * rng.uniform(0, 2, size=(200, 1))
    T[:50, 3:] *= 1e-3  # small angles (Taylor branch)
    axis = rng.normal(size=(100, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    theta = np.concatenate(
        [rng.uniform(0, np.pi, 90), [0, 1e-9, 1e-4, np.pi - 1e-9, np.pi - 1e-6, np.pi, 3.1, 1e-13, 2.0, 0.5]]
    )
    poses = np.concatenate([rng.normal(size=(100, 3)), axis * theta[:, None]], axis=1)
    M = se3.pose_to_matrix(poses)
    E = se3.exp_twist(T, 0.02)
    moved = se3.integrate_twist(M[:1].repeat(200, 0), T, 0.02)
    back = se3.matrix_to_pose(M)
    R = se3.rotation_from_thetau(poses[:, 3:])
    dt, dr = se3.pose_error(M, M[0])
    for i in range(100):
        assert np.array_equal(se3.pose_to_matrix(poses[i]), M[i])
        assert np.array_equal(se3.matrix_to_pose(M[i]), back[i])
        assert np.array_equal(se3.rotation_from_thetau(poses[i, 3:]), R[i])
        assert np.array_equal(se3.thetau_from_rotation(R[i]), se3.thetau_from_rotation(R)[i])
        assert se3.pose_error(M[i], M[0]) == (dt[i], dr[i])
    for i in range(200):
        assert np.array_equal(se3.exp_twist(T[i], 0.02), E[i])
        assert np.array_equal(se3.integrate_twist(M[0][None], T[i][None], 0.02)[0], moved[i])


def test_compose_entries_is_the_matrix_product(rng):
    """The written-out product of two rigid transforms (R | t entries) is A @ B to rounding, gives
    the same bits on floats and on arrays, and integrate_twist with it is exp(-T dt) @ cMo to
    rounding, for a scalar dt and per-pose dts alike."""
    A = se3.pose_to_matrix(rng.normal(size=(50, 6)))
    B = se3.pose_to_matrix(rng.normal(size=(50, 6)))
    rows = se3.compose_entries(
        [A.reshape(-1, 16)[:, k] for k in range(12)], [B.reshape(-1, 16)[:, k] for k in range(12)]
    )
    product = np.stack(rows, axis=-1).reshape(-1, 3, 4)
    assert np.max(np.abs(product - (A @ B)[:, :3])) < 1e-14
    for i in range(50):
        one = se3.compose_entries(A[i].reshape(16)[:12].tolist(), B[i].reshape(16)[:12].tolist())
        assert all(isinstance(x, float) for x in one) and np.array_equal(one, product[i].reshape(12))
    T = rng.normal(size=(50, 6))
    moved = se3.integrate_twist(A, T, 0.05)
    assert np.max(np.abs(moved - se3.exp_twist(T, -0.05) @ A)) < 1e-14
    assert np.array_equal(moved[:, 3], np.tile([0.0, 0.0, 0.0, 1.0], (50, 1)))
    assert np.array_equal(se3.integrate_twist(A, T, np.full(50, 0.05)), moved)
    assert np.array_equal(se3.integrate_twist(A[0], T[0], 0.05), moved[0])
