"""The unified central camera (xi model): projection, lift, validity region, distortion, line
conics, features and their interaction matrices, checked numerically."""

import math

import numpy as np
import pytest
from geometry import random_lines, random_pose

from paraservo_viz import ParaCatadioptricCamera, ParaservoError, ScenarioError, pose_to_matrix, transform_lines
from paraservo_viz.core.features import normal_interaction, stack_interaction
from paraservo_viz.core.lines import points_on_lines
from paraservo_viz.core.se3 import integrate_twist, skew
from paraservo_viz.core.unified import UnifiedCamera, undistort
from paraservo_viz.core.unified_features import (
    sphere_features,
    sphere_interaction,
    unified_line_conic,
    unified_line_features,
    unified_line_interaction,
)

XIS = [0.0, 0.3, 0.8, 1.0]
DISTORTION = (-0.3, 0.1, 1e-3, -5e-4)


def _directions(rng, count):
    d = rng.normal(size=(count, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def _inside(camera, d, margin_deg=0.5):
    return np.degrees(np.arccos(np.clip(d[:, 2], -1, 1))) < camera.limit_deg - margin_deg


@pytest.mark.parametrize("xi", XIS)
def test_projection_closed_form(xi, rng):
    cam = UnifiedCamera(xi)
    X = rng.normal(size=(500, 3)) * rng.uniform(0.1, 10, size=(500, 1))
    m = cam.project_metric(X)
    uv = cam.project(X)
    f, (cx, cy) = cam.K[0, 0], cam.K[:2, 2]
    for i in range(500):  # scalar reference
        x, y, z = X[i]
        rho = math.sqrt(x * x + y * y + z * z)
        if z + xi * rho > 1e-9 * rho:
            assert m[i, 0] == pytest.approx(x / (z + xi * rho), rel=1e-12)
            assert m[i, 1] == pytest.approx(y / (z + xi * rho), rel=1e-12)
            assert uv[i, 0] == pytest.approx(f * x / (z + xi * rho) + cx, rel=1e-12)
            assert uv[i, 1] == pytest.approx(f * y / (z + xi * rho) + cy, rel=1e-12)
        elif z + xi * rho < -1e-9 * rho:
            assert np.all(np.isnan(m[i])) and np.all(np.isnan(uv[i]))


@pytest.mark.parametrize("xi", [0.3, 0.8, 1.0, 1.5, 3.0])
def test_horizon_radius_and_axis(xi):
    cam = UnifiedCamera(xi)
    m = cam.project_metric(np.array([[2.0, 0, 0], [0, -0.5, 0], [0, 0, 3.0], [0, 0, -1.0], [0, 0, 0]]))
    assert np.hypot(*m[0]) == pytest.approx(1 / xi) and np.hypot(*m[1]) == pytest.approx(1 / xi)
    assert np.allclose(m[2], 0)
    assert np.all(np.isnan(m[3])) and np.all(np.isnan(m[4]))  # -Z and X = 0 have no image
    assert np.allclose(cam.project(np.array([[0, 0, 1.0]])), [[399.5, 399.5]])  # the default K: the centre


@pytest.mark.parametrize("xi", [0.0, 0.3, 0.8])
def test_points_behind_the_projection_centre_are_nan_not_ghosts(xi, rng):
    """For xi <= 1 the only condition is Z + xi rho > 0: the formula's finite value below it is the
    image of the other intersection of the same ray (a ghost), and the lift returns that other point."""
    cam = UnifiedCamera(xi)
    d = _directions(rng, 4000)
    behind = d[d[:, 2] + xi < -1e-3]
    assert len(behind) > 100
    assert np.all(np.isnan(cam.project_metric(behind)))
    ghost = behind[:, :2] / (behind[:, 2:] + xi)  # the raw formula
    other = cam.lift_metric(ghost)
    assert np.all(other[:, 2] + xi > 0)  # a visible point ...
    C = np.array([0, 0, -xi])  # ... on the same line through the projection centre
    assert np.allclose(np.cross(other - C, behind - C), 0, atol=1e-9)
    # inside the region there is no other condition: every point is imaged and lifts back to itself
    front = d[d[:, 2] + xi > 1e-3]
    assert np.allclose(cam.lift_metric(cam.project_metric(front)), front, atol=1e-9)


def test_fisheye_xi_above_one_sees_the_far_intersection(rng):
    xi = 1.5
    cam = UnifiedCamera(xi)
    assert cam.kind == "fisheye" and cam.limit_deg == pytest.approx(math.degrees(math.acos(-1 / xi)))
    d = _directions(rng, 4000)
    near = d[d[:, 2] < -1 / xi - 1e-3]  # Z + xi rho > 0 holds, but it is the ray's near point
    assert np.all(d[:, 2] + xi > 0) and len(near) > 50
    assert np.all(np.isnan(cam.project_metric(near)))
    far = d[d[:, 2] > -1 / xi + 1e-3]
    assert np.allclose(cam.lift_metric(cam.project_metric(far)), far, atol=1e-9)
    assert np.all(np.isnan(cam.lift_metric(np.array([[1.0 / math.sqrt(xi * xi - 1) + 1e-3, 0.0]]))))


@pytest.mark.parametrize("distortion", [(0.0, 0.0, 0.0, 0.0), DISTORTION])
@pytest.mark.parametrize("xi", XIS + [1.5])
def test_lift_round_trip(xi, distortion, rng):
    cam = UnifiedCamera(xi, distortion=distortion)
    d = _directions(rng, 5000)
    d = d[_inside(cam, d) & (np.linalg.norm(UnifiedCamera(xi).project_metric(d), axis=1) < 3)]
    X = d * rng.uniform(0.1, 10, size=(len(d), 1))
    assert len(X) > 1000
    rays = cam.lift(cam.project(X))
    assert np.max(np.abs(rays - d)) < 1e-9
    assert np.max(np.abs(np.linalg.norm(rays, axis=1) - 1)) < 1e-12


def test_distortion_is_opencv_omnidir(rng):
    """Pixels as cv::omnidir::projectPoints computes them (xi, K with skew, k1 k2 p1 p2)."""
    K = np.array([[310.0, 0.4, 402.0], [0.0, 305.0, 396.0], [0.0, 0.0, 1.0]])
    cam = UnifiedCamera(0.8, K=K, distortion=DISTORTION)
    X = _directions(rng, 200) * 2.0
    X = X[X[:, 2] > 0]
    uv = cam.project(X)
    k1, k2, p1, p2 = DISTORTION
    for i, Xc in enumerate(X):
        Xs = Xc / np.linalg.norm(Xc)
        xu = Xs[:2] / (Xs[2] + 0.8)
        r2 = xu @ xu
        r4 = r2 * r2
        xd0 = xu[0] * (1 + k1 * r2 + k2 * r4) + 2 * p1 * xu[0] * xu[1] + p2 * (r2 + 2 * xu[0] * xu[0])
        xd1 = xu[1] * (1 + k1 * r2 + k2 * r4) + p1 * (r2 + 2 * xu[1] * xu[1]) + 2 * p2 * xu[0] * xu[1]
        assert uv[i] == pytest.approx([K[0, 0] * xd0 + K[0, 1] * xd1 + K[0, 2], K[1, 1] * xd1 + K[1, 2]], rel=1e-12)
    # where the polynomial folds (det J <= 0) there is no image and no lift
    folding = UnifiedCamera(1.0, field_deg=70, distortion=(-0.5, 0.0, 0.0, 0.0))  # r (1 - 0.5 r^2) folds at 0.816
    assert np.all(np.isnan(folding.metric_to_pixel(np.array([[0.9, 0.0]]))))
    assert np.all(np.isnan(undistort(np.array([[0.6, 0.0]]), (-0.5, 0.0, 0.0, 0.0))))  # beyond the fold's 0.544


@pytest.mark.parametrize("p", [0.01, 0.025, 0.08])
def test_xi_one_equals_paracatadioptric_pixel_for_pixel(p, rng):
    K = np.array([[9000.0, 3.0, 410.0], [0.0, 8800.0, 390.0], [0.0, 0.0, 1.0]])
    for para in (ParaCatadioptricCamera(p=p), ParaCatadioptricCamera(p=p, K=K, rim_ratio=1.4, blind_ratio=0.2)):
        cam = UnifiedCamera.from_paracatadioptric(para)
        assert cam.xi == 1.0 and np.allclose(cam.K, para.K @ np.diag([para.a_p, para.a_p, 1]))
        X = rng.normal(size=(2000, 3)) * rng.uniform(0.05, 20, size=(2000, 1))
        X = np.concatenate([X, [[0, 0, -1.0], [0, 0, 0]]])
        uv, uv_para = cam.project(X), para.project(X)
        assert np.array_equal(np.isnan(uv), np.isnan(uv_para))
        good = np.all(np.isfinite(uv_para), axis=1) & (np.linalg.norm(uv_para, axis=1) < 1e5)
        assert np.max(np.abs(uv[good] - uv_para[good])) < 1e-9
        pix = rng.uniform(-200, 1000, size=(2000, 2))
        assert np.max(np.abs(cam.lift(pix) - para.lift(pix))) < 1e-12
        d = _directions(rng, 5000)
        r = np.linalg.norm(para.project_metric(d), axis=1) / para.a_p
        clear = (np.abs(r - para.rim_ratio) > 1e-9) & (np.abs(r - para.blind_ratio) > 1e-9)
        assert np.array_equal(cam.ray_visible(d)[clear], para.ray_visible(d)[clear])


def _hyperbola(d, p):
    """Semi-axes of the hyperbola of foci distance d and latus rectum 4 p = 2 b^2 / a."""
    c = d / 2
    a = -p + math.sqrt(p * p + c * c)
    return a, math.sqrt(c * c - a * a), c


@pytest.mark.parametrize("d, p", [(0.1, 0.01), (0.05, 0.02), (0.3, 0.005), (0.02, 0.05)])
def test_hyperbolic_xi_from_a_ray_traced_mirror(d, p, rng):
    """xi = d / sqrt(d^2 + 4 p^2): trace rays aimed at the inner focus F1 (the viewpoint, origin),
    reflect them on the hyperboloid (law of reflection), and check they reach the outer focus F2
    = (0, 0, d) where a pinhole looking down -Z images them at radius proportional to the model's r."""
    cam = UnifiedCamera.hyperbolic(d, p)
    a, b, c = _hyperbola(d, p)
    e = c / a
    assert cam.xi == pytest.approx(d / math.sqrt(d * d + 4 * p * p), rel=1e-15)
    assert cam.xi == pytest.approx(2 * e / (1 + e * e), rel=1e-12)
    assert cam.mirror_limit_deg == pytest.approx(math.degrees(math.acos(-1 / e)))
    F2 = np.array([0.0, 0.0, d])
    dirs = _directions(rng, 300)
    dirs = dirs[dirs[:, 2] > -1 / e + 0.05]  # directions the (infinite) mirror reflects
    ratios = []
    for v in dirs:
        t = b * b / (a + c * v[2])  # |P - F2| - |P| = 2a on the ray P = t v (branch around F1)
        P = t * v
        assert np.linalg.norm(P - F2) - np.linalg.norm(P) == pytest.approx(2 * a, abs=1e-12)
        normal = (P - F2) / np.linalg.norm(P - F2) - P / np.linalg.norm(P)  # gradient of the mirror equation
        normal /= np.linalg.norm(normal)
        incoming = -v  # from the scene point towards F1
        reflected = incoming - 2 * (incoming @ normal) * normal
        to_F2 = (F2 - P) / np.linalg.norm(F2 - P)
        assert np.allclose(reflected, to_F2, atol=1e-9)
        tan_alpha = np.hypot(*(P - F2)[:2]) / (F2 - P)[2]
        ratios.append(tan_alpha / np.hypot(*cam.project_metric(v[None])[0]))
    assert np.allclose(ratios, b * b / (a * a + c * c), rtol=1e-9)


def _homog(m):
    return np.concatenate([m, np.ones(m.shape[:-1] + (1,))], axis=-1)


@pytest.mark.parametrize("xi", XIS + [1.5])
def test_points_of_random_lines_satisfy_omega(xi, rng):
    cam = UnifiedCamera(xi)
    n, u = random_lines(rng, 50)
    X = points_on_lines(n, u, rng.uniform(-20, 20, size=(50, 20)))  # 1000 points
    m = cam.project_metric(X.reshape(-1, 3)).reshape(50, 20, 2)
    ok = np.all(np.isfinite(m), axis=-1)
    Omega = cam.line_conic(n)
    p = _homog(m)
    res = np.einsum("nmi,nij,nmj->nm", p, Omega, p) / np.sum(p * p, axis=-1)  # |h| = 1, p scaled to unit
    assert ok.sum() > 400
    assert np.max(np.abs(res[ok])) < 1e-9
    # in pixels (no distortion): K^-T Omega K^-1
    uv = cam.project(X.reshape(-1, 3)).reshape(50, 20, 2)
    Ap = cam.pixel_conic(n)
    q = _homog(uv)
    scale = np.einsum("nmi,nij,nmj->nm", np.abs(q), np.abs(Ap), np.abs(q))
    assert np.max(np.abs(np.einsum("nmi,nij,nmj->nm", q, Ap, q)[ok]) / scale[ok]) < 1e-12
    with pytest.raises(ParaservoError, match="camera.distortion"):
        UnifiedCamera(xi, distortion=DISTORTION).pixel_conic(n)


def test_omega_shapes_and_features(rng):
    n, _ = random_lines(rng, 20)
    h = n / np.linalg.norm(n, axis=1, keepdims=True)
    line = unified_line_conic(n, 0.0)  # xi = 0: the double straight line h h^T
    assert np.allclose(line, h[:, :, None] * h[:, None, :])
    circle = unified_line_conic(n, 1.0)  # xi = 1: a circle
    assert np.allclose(circle[:, 0, 0], circle[:, 1, 1]) and np.allclose(circle[:, 0, 1], 0)
    for xi in XIS:
        Omega = unified_line_conic(3.7 * n, xi)  # any scale of n
        s = unified_line_features(n)
        assert np.allclose(s, Omega[:, :2, 2] / Omega[:, 2:, 2])  # s = (Omega_13, Omega_23)/Omega_33
        assert np.allclose(s, n[:, :2] / n[:, 2:])
    for i in range(5):  # vectorised equals one by one
        assert np.array_equal(unified_line_conic(n, 0.8)[i], unified_line_conic(n[i], 0.8))


def _fd(feature, n_w, u_w, cMo, step=1e-6):
    fd = []
    for j in range(6):
        T = np.zeros(6)
        T[j] = 1.0
        sp = feature(*transform_lines(integrate_twist(cMo, T, step), n_w, u_w))
        sm = feature(*transform_lines(integrate_twist(cMo, T, -step), n_w, u_w))
        fd.append((sp - sm) / (2 * step))
    return np.stack(fd, axis=-1)


@pytest.mark.parametrize("seed", range(5))
def test_ratio_interaction_matches_finite_differences(seed):
    rng = np.random.default_rng(seed)
    n_w, u_w = random_lines(rng, 8)
    cMo = pose_to_matrix(random_pose(rng))
    n, u = transform_lines(cMo, n_w, u_w)
    L = unified_line_interaction(n, u)
    s = unified_line_features(n)
    G = np.stack([[np.ones(8), np.zeros(8), -s[:, 0]], [np.zeros(8), np.ones(8), -s[:, 1]]]).transpose(2, 0, 1)
    assert np.allclose(L, (G / n[:, 2, None, None]) @ normal_interaction(n, u), rtol=1e-13, atol=1e-13)
    fd = _fd(lambda nc, uc: unified_line_features(nc), n_w, u_w, cMo)
    rel = np.abs(fd - L) / np.abs(L).max(axis=(1, 2), keepdims=True)
    assert rel.max() < 1e-6
    assert np.array_equal(stack_interaction(L[None]), L.reshape(1, 16, 6))


@pytest.mark.parametrize("seed", range(5))
def test_sphere_interaction_matches_finite_differences(seed):
    rng = np.random.default_rng(seed)
    n_w, u_w = random_lines(rng, 8)
    cMo = pose_to_matrix(random_pose(rng))
    n, u = transform_lines(cMo, n_w, u_w)
    L = sphere_interaction(n, u)
    fd = _fd(lambda nc, uc: sphere_features(nc), n_w, u_w, cMo)
    rel = np.abs(fd - L) / np.abs(L).max(axis=(1, 2), keepdims=True)
    assert L.shape == (8, 3, 6) and rel.max() < 1e-6
    h = sphere_features(n)
    assert np.allclose(L[..., 3:], skew(h), atol=1e-15)  # the rotation block is [h]x: depth-free
    assert np.allclose(sphere_interaction(2.5 * n, u)[..., :3], L[..., :3] / 2.5)  # translation block ~ 1/|n|
    assert all(np.linalg.matrix_rank(Li) == 2 for Li in L)  # h is on the sphere: 2 DOF per line
    assert np.linalg.matrix_rank(stack_interaction(L[:3])) == 6


def test_defaults_and_field():
    cam = UnifiedCamera(0.8)
    assert cam.kind == "hyperbolic" and np.allclose(cam.K, [[300, 0, 399.5], [0, 300, 399.5], [0, 0, 1]])
    for xi in (0.3, 0.8, 1.0):
        c = UnifiedCamera(xi)
        rim = c.project_metric(
            np.array([[math.sin(math.radians(c.field_deg)), 0, math.cos(math.radians(c.field_deg))]])
        )
        assert np.hypot(*rim[0]) == pytest.approx(1.25)  # the rim images at 1.25 f = 375 px
        assert c.ray_visible(np.array([[0, 1.0, 0.5]])) and not c.ray_visible(np.array([[0, 0, 1.0]]))
    para = UnifiedCamera.from_paracatadioptric(ParaCatadioptricCamera())
    assert para.field_deg == pytest.approx(UnifiedCamera(1.0).field_deg)
    assert para.blind_deg == pytest.approx(UnifiedCamera(1.0).blind_deg)
    assert UnifiedCamera(0.0).blind_deg == 0 and UnifiedCamera(0.0).field_deg == pytest.approx(51.34, abs=0.01)
    assert UnifiedCamera(3.0).field_deg == pytest.approx(UnifiedCamera(3.0).limit_deg - 1)
    assert UnifiedCamera(0.8).mirror_limit_deg == pytest.approx(120.0)  # e = 2: asymptote at acos(-1/2)
    assert UnifiedCamera(0.8, field_deg=100).to_dict() == {
        "model": "unified",
        "xi": 0.8,
        "K": cam.K.tolist(),
        "image_size": [800, 800],
        "field_deg": 100.0,
        "blind_deg": cam.blind_deg,
        "distortion": [0.0, 0.0, 0.0, 0.0],
    }


@pytest.mark.parametrize(
    "kwargs, where",
    [
        ({"xi": -0.1}, r"camera.xi: must be in \[0, 10\]"),
        ({"xi": 11}, "camera.xi: must be in"),
        ({"xi": float("nan")}, "camera.xi: must be a finite number"),
        ({"xi": True}, "camera.xi: must be a finite number"),
        ({"xi": "0.8"}, "camera.xi: must be a finite number"),
        ({"xi": 0.0, "field_deg": 90}, r"camera.field_deg: must be in \(0, 90\)"),
        ({"xi": 0.8, "field_deg": 150}, "camera.field_deg: must be in"),
        ({"xi": 0.8, "field_deg": 60, "blind_deg": 60}, "camera.blind_deg: must be in"),
        ({"xi": 0.8, "blind_deg": -1}, "camera.blind_deg"),
        ({"xi": 0.8, "image_size": (8, 800)}, "camera.image_size"),
        ({"xi": 0.8, "image_size": "big"}, "camera.image_size"),
        ({"xi": 0.8, "distortion": (0.1, 0.2)}, "camera.distortion: must be 4 numbers"),
        ({"xi": 0.8, "distortion": (0.1, 0.2, 0, float("inf"))}, "camera.distortion: must be a finite"),
        ({"xi": 0.8, "K": np.eye(2)}, "camera.K: must be a finite 3x3"),
        ({"xi": 0.8, "K": [[300, 0, 1], [0, -3, 1], [0, 0, 1]]}, r"camera.K\[1\]\[1\]: focal length must be > 0"),
        ({"xi": 0.8, "K": [[300, 0, 1], [1, 300, 1], [0, 0, 1]]}, "camera.K: must be upper triangular"),
    ],
)
def test_bad_parameters_are_refused_in_one_line(kwargs, where):
    with pytest.raises(ScenarioError, match=where) as err:
        UnifiedCamera(**kwargs)
    assert "\n" not in str(err.value)


def test_hyperbolic_constructor_checks():
    for d, p, where in ((0, 0.01, "camera.d"), (0.1, -1, "camera.p"), (float("nan"), 0.01, "camera.d")):
        with pytest.raises(ScenarioError, match=where):
            UnifiedCamera.hyperbolic(d, p)
    with pytest.raises(ScenarioError, match="camera.field_deg: .*asymptote"):
        UnifiedCamera.hyperbolic(0.1, 0.025, field_deg=130)  # xi = 0.894, e = 1.62: the mirror ends at 128 deg
    assert UnifiedCamera.hyperbolic(0.1, 0.025, field_deg=120).field_deg == 120


def test_calibration_files():
    kalibr = {
        "camera_model": "omni",
        "intrinsics": [0.9, 310.0, 305.0, 402.0, 396.0],
        "distortion_model": "radtan",
        "distortion_coeffs": list(DISTORTION),
        "resolution": [752, 480],
    }
    cam = UnifiedCamera.from_calibration({"cam0": kalibr})
    assert cam.xi == 0.9 and cam.image_size == (752, 480) and cam.distortion == DISTORTION
    assert np.allclose(cam.K, [[310, 0, 402], [0, 305, 396], [0, 0, 1]])
    pin = UnifiedCamera.from_calibration({"camera_model": "pinhole", "intrinsics": [300, 300, 399.5, 399.5]})
    assert pin.xi == 0 and pin.kind == "perspective"
    opencv = {
        "xi": {"rows": 1, "cols": 1, "dt": "d", "data": [1.2]},
        "camera_matrix": {"rows": 3, "cols": 3, "dt": "d", "data": [310, 0.5, 402, 0, 305, 396, 0, 0, 1]},
        "distortion_coefficients": {"rows": 1, "cols": 4, "dt": "d", "data": list(DISTORTION)},
        "image_width": 640,
        "image_height": 480,
    }
    cv = UnifiedCamera.from_calibration(opencv, field_deg=110)
    assert cv.xi == 1.2 and cv.K[0, 1] == 0.5 and cv.image_size == (640, 480) and cv.field_deg == 110
    bad = [
        ({**kalibr, "camera_model": "ds"}, "calibration.camera_model: only Kalibr 'omni'"),
        ({**kalibr, "distortion_model": "equidistant"}, "calibration.distortion_model: only 'radtan'"),
        ({**kalibr, "intrinsics": [1, 2, 3]}, "calibration.camera_model"),
        ({**opencv, "distortion_coefficients": [0, 0, 0, 0, 0.1]}, "only k1, k2, p1, p2 are supported"),
        ({**opencv, "camera_matrix": {"rows": 3, "cols": 3, "data": [1, 2]}}, "calibration.camera_matrix"),
        ({"xi": 0.5}, "calibration.camera_matrix: is missing"),
        ({"fx": 1}, "calibration: neither an OpenCV omnidir"),
        ({**kalibr, "intrinsics": [12.0, 310.0, 305.0, 402.0, 396.0]}, "camera.xi: must be in"),
    ]
    for data, where in bad:
        with pytest.raises(ScenarioError, match=where):
            UnifiedCamera.from_calibration(data)
