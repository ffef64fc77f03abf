"""Every formula of Section 2-3 checked numerically (sampled points, finite differences)."""

import numpy as np
import pytest
from geometry import random_lines, random_pose

from paraservo_viz import line_conic, line_features, line_interaction, pose_to_matrix, transform_lines
from paraservo_viz.core.features import conic_circle, conic_to_pixel, normal_interaction, normals_from_features
from paraservo_viz.core.lines import points_on_lines
from paraservo_viz.core.se3 import integrate_twist


def _homog(xy):
    return np.concatenate([xy, np.ones(xy.shape[:-1] + (1,))], axis=-1)


def test_points_of_random_lines_satisfy_their_conic(camera, rng):
    n, u = random_lines(rng, 50)
    X = points_on_lines(n, u, rng.uniform(-20, 20, size=(50, 20)))  # 1000 points
    xy = camera.project_metric(X.reshape(-1, 3)).reshape(50, 20, 2)
    ok = np.all(np.isfinite(xy), axis=-1)
    A = line_conic(n / np.linalg.norm(n, axis=1, keepdims=True), camera.a_p)
    p = _homog(xy)
    res = np.einsum("nmi,nij,nmj->nm", p, A, p)
    assert ok.sum() > 900
    assert np.max(np.abs(res[ok])) < 1e-9


def test_printed_conic_of_eq10_is_wrong(camera, rng):
    """Erratum: eq. (10) as printed (positive off-diagonal terms) misses the projected points."""
    n, u = random_lines(rng, 20)
    xy = camera.project_metric(points_on_lines(n, u, rng.uniform(-5, 5, size=(20, 10))).reshape(-1, 3)).reshape(
        20, 10, 2
    )
    A = line_conic(n, camera.a_p)
    A_printed = A * np.array([[1, 1, -1], [1, 1, -1], [-1, -1, 1]])
    p = _homog(xy)
    res_printed = np.abs(np.einsum("nmi,nij,nmj->nm", p, A_printed, p))
    scale = np.abs(np.einsum("nmi,nij,nmj->nm", np.abs(p), np.abs(A), np.abs(p)))
    assert np.median(res_printed / scale) > 1e-2


def test_pixel_conic_eq11(camera, rng):
    n, u = random_lines(rng, 10)
    uv = camera.project(points_on_lines(n, u, rng.uniform(-3, 3, size=(10, 30))).reshape(-1, 3)).reshape(10, 30, 2)
    Ap = conic_to_pixel(line_conic(n, camera.a_p), camera.K)
    p = _homog(uv)
    res = np.einsum("nmi,nij,nmj->nm", p, Ap, p)
    scale = np.einsum("nmi,nij,nmj->nm", np.abs(p), np.abs(Ap), np.abs(p))
    good = np.isfinite(res)
    assert np.max(np.abs(res[good]) / scale[good]) < 1e-12


def test_conic_circle_and_features(camera, rng):
    n, u = random_lines(rng, 10)
    centre, radius = conic_circle(n, camera.a_p)
    s = line_features(n, camera.a_p)
    # s = (A3/A5, A4/A5) from the conic matrix; the circle centre is a_p^2 s
    A = line_conic(n, camera.a_p)
    assert np.allclose(s[:, 0], A[:, 0, 2] / A[:, 2, 2])
    assert np.allclose(s[:, 1], A[:, 1, 2] / A[:, 2, 2])
    assert np.allclose(centre, camera.a_p**2 * s)
    xy = camera.project_metric(points_on_lines(n, u, rng.uniform(-3, 3, size=(10, 5))).reshape(-1, 3)).reshape(10, 5, 2)
    assert np.allclose(np.linalg.norm(xy - centre[:, None], axis=-1), radius[:, None])
    # features are independent of the scale and sign of n, and invertible up to scale
    assert np.allclose(line_features(-3 * n, camera.a_p), s)
    n_back = normals_from_features(s, camera.a_p)
    assert np.allclose(np.abs(np.sum(n_back * n / np.linalg.norm(n, axis=1, keepdims=True), axis=1)), 1)


def _features_at(cMo, n_w, u_w, a_p):
    n_c, _ = transform_lines(cMo, n_w, u_w)
    return line_features(n_c, a_p)


@pytest.mark.parametrize("seed", range(5))
def test_interaction_matches_finite_differences(camera, seed):
    rng = np.random.default_rng(seed)
    n_w, u_w = random_lines(rng, 8)
    cMo = pose_to_matrix(random_pose(rng))
    n_c, u_c = transform_lines(cMo, n_w, u_w)
    L = line_interaction(n_c, u_c, camera.a_p)
    h = 1e-6
    fd = np.zeros_like(L)
    for j in range(6):
        T = np.zeros(6)
        T[j] = 1.0
        sp = _features_at(integrate_twist(cMo, T, h), n_w, u_w, camera.a_p)
        sm = _features_at(integrate_twist(cMo, T, -h), n_w, u_w, camera.a_p)
        fd[:, :, j] = (sp - sm) / (2 * h)
    rel = np.abs(fd - L) / np.maximum(np.abs(L).max(axis=(1, 2), keepdims=True), 1e-12)
    assert rel.max() < 1e-6


def test_normal_kinematics_eq19_20(rng):
    n_w, u_w = random_lines(rng, 4)
    cMo = pose_to_matrix(random_pose(rng))
    n_c, u_c = transform_lines(cMo, n_w, u_w)
    T = rng.normal(size=6)
    h = 1e-6
    n_p, _ = transform_lines(integrate_twist(cMo, T, h), n_w, u_w)
    n_m, _ = transform_lines(integrate_twist(cMo, T, -h), n_w, u_w)
    assert np.allclose((n_p - n_m) / (2 * h), normal_interaction(n_c, u_c) @ T, atol=1e-8)


def test_printed_blocks_and_errata(camera, rng):
    """A is as printed; B is printed with '1 +' where 'n_z +' belongs; (21)'s sign is flipped."""
    n, u = random_lines(rng, 1)
    n, u = n[0] * 1.7, u[0]  # |n| != 1 makes the '1 +' typo visible
    nx, ny, nz = n
    ux, uy, uz = u
    c = -1.0 / (camera.a_p * nz)
    A = c * np.array([[-nx * uy / nz, uz + nx * ux / nz, -uy], [-uz - ny * uy / nz, ny * ux / nz, ux]])
    B_fixed = c * np.array([[-nx * ny / nz, nz + nx**2 / nz, -ny], [-nz - ny**2 / nz, nx * ny / nz, nx]])
    B_printed = c * np.array([[-nx * ny / nz, 1 + nx**2 / nz, -ny], [-1 - ny**2 / nz, nx * ny / nz, nx]])
    L = line_interaction(n, u, camera.a_p)
    assert np.allclose(L[:, :3], A)
    assert np.allclose(L[:, 3:], B_fixed)
    assert not np.allclose(L[:, 3:], B_printed)


def test_rank_two_and_paper_kernel(camera, rng):
    n, u = random_lines(rng, 20)
    L = line_interaction(n, u, camera.a_p)
    assert all(np.linalg.matrix_rank(Li) == 2 for Li in L)
    for (nx, ny, nz), (u1, u2, u3), Li in zip(n, u, L):
        D = ny * (u3 * nx - u1 * nz)
        kernel = np.array(
            [
                [
                    1,
                    -(u3 * nz**2 + u3 * nx**2 + ny * nz * u2) / D,
                    0,
                    0,
                    (u3 * nx * u1 + u3 * ny * u2 + u3**2 * nz) / D,
                    0,
                ],
                [0, (nx**3 + nx * ny**2 + nx * nz**2) / D, 0, 0, -(u3 * nx * nz + ny**2 * u1 + nx**2 * u1) / D, 1],
                [
                    0,
                    (nx * ny * u2 + nx**2 * u1 + u1 * nz**2) / D,
                    1,
                    0,
                    -(nz * u3 * u1 + ny * u1 * u2 + nx * u1**2) / D,
                    0,
                ],
                [0, -(nz**3 + ny**2 * nz + nz * nx**2) / D, 0, 1, (u3 * nz**2 + nx * u1 * nz + u3 * ny**2) / D, 0],
            ]
        )
        assert np.linalg.matrix_rank(kernel) == 4
        assert np.max(np.abs(Li @ kernel.T)) < 1e-9 * np.abs(Li).max() * np.abs(kernel).max()


def test_vectorised_equals_single(camera, rng):
    n, u = random_lines(rng, 6)
    L = line_interaction(n, u, camera.a_p)
    for i in range(6):
        assert np.array_equal(L[i], line_interaction(n[i], u[i], camera.a_p))
        assert np.array_equal(line_features(n, camera.a_p)[i], line_features(n[i], camera.a_p))
