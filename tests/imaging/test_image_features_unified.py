"""Features measured from the rendered image for any central camera (issue 12): the unified (xi)
camera, with or without distortion.

Error measure (undistorted cameras): the first-order (Sampson) pixel distance
``|p^T C p| / (2 |(C p)_xy|)`` from the true visible arc's pixels p to the pixel conic C =
``camera.pixel_conic(n_hat)`` of the fitted normal: independent of the fit's own distance model.
Tolerance, noise-free: 0.05 px, as for the paper's camera (tests/imaging/test_image_features.py):
the same 1 px anti-aliased drawing with 1/16 px fixed-point vertices and chords within 0.05 px of
the curve; the weighted least squares over ~1000 pixels a line averages those quantisations.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from paraservo_viz import ControlLaw, ParaCatadioptricCamera, Scenario, ScenarioError, UnifiedCamera, simulate
from paraservo_viz.core.arcs import sample_visible_arc
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.core.unified_features import sphere_features, unified_line_features
from paraservo_viz.imaging import make_sensor
from paraservo_viz.imaging.image_features import conic_distance_px, measure_features_from_image, measure_image
from paraservo_viz.imaging.omni import render_lines_only
from paraservo_viz.sensors import UnifiedLineSensor

CAMERAS = {
    "hyperbolic": UnifiedCamera.hyperbolic(0.1, 0.025),  # xi = 0.894
    "xi0.8": UnifiedCamera(0.8, field_deg=100),
    "xi0.3": UnifiedCamera(0.3),
    "xi0.8-distorted": UnifiedCamera(0.8, field_deg=100, distortion=(-0.08, 0.01, 1e-3, -5e-4)),
    "xi1-paper": UnifiedCamera.from_paracatadioptric(ParaCatadioptricCamera()),
}


@pytest.fixture(scope="module")
def poses() -> list[np.ndarray]:
    paper = Scenario.paper()
    tr = simulate(paper.replace(camera=CAMERAS["hyperbolic"], noise_px=0.0), steps=300)
    return [pose_to_matrix(p) for p in tr.pose[::60]] + [pose_to_matrix(paper.desired_pose)]


def sampson_error_px(cam: UnifiedCamera, n: np.ndarray, u: np.ndarray, n_hat: np.ndarray) -> np.ndarray:
    """Max first-order pixel distance (N,) from the true visible arc of each line to the pixel
    conic of its fitted normal."""
    rays, mask = sample_visible_arc(cam, n, u, 200)
    uv = cam.project(rays)
    p = np.concatenate([uv, np.ones(uv.shape[:-1] + (1,))], -1)
    C = cam.pixel_conic(n_hat)  # (N, 3, 3)
    Cp = np.einsum("nij,nmj->nmi", C, p)
    d = np.abs(np.einsum("nmi,nmi->nm", p, Cp)) / (2.0 * np.linalg.norm(Cp[..., :2], axis=-1))
    return np.where(mask & np.isfinite(d), d, 0.0).max(axis=1)


@pytest.mark.parametrize("name", ["hyperbolic", "xi0.8", "xi0.3"])
def test_noise_free_image_conics_of_a_unified_camera_are_sub_pixel(name, poses):
    cam, paper = CAMERAS[name], Scenario.paper()
    rng = np.random.default_rng(0)
    for cMo in poses:
        n, u = paper.lines.in_camera(cMo)
        m = measure_features_from_image(cam, n, u, rng)
        assert np.all(m.mask.sum(1) > 200)
        assert sampson_error_px(cam, n, u, m.n_hat).max() < 0.05
        assert np.all(np.sum(m.n_hat * n, 1) > 0) and np.allclose(np.linalg.norm(m.n_hat, axis=1), 1.0)
        # the unified camera's features s = (n_x, n_y)/n_z of the fitted normal
        assert np.allclose(m.s, unified_line_features(m.n_hat))
        s_true = unified_line_features(n)
        assert np.allclose(m.s, s_true, rtol=0, atol=2e-3 * np.abs(s_true).max())


def test_one_pixel_noise_gives_sub_pixel_conics_for_a_hyperbolic_camera(poses):
    """The paper's 1 px vertex noise: 0.5 px, as for the paper's camera (observed <= 0.2 px)."""
    cam, paper = CAMERAS["hyperbolic"], Scenario.paper()
    rng = np.random.default_rng(1)
    for cMo in poses:
        n, u = paper.lines.in_camera(cMo)
        assert sampson_error_px(cam, n, u, measure_features_from_image(cam, n, u, rng, noise_px=1.0).n_hat).max() < 0.5


def test_distorted_camera_image_normals_match_the_true_ones(poses):
    """With distortion the image is no conic: the fitted normal's great circle against the true one."""
    cam, paper = CAMERAS["xi0.8-distorted"], Scenario.paper()
    for cMo in poses:
        n, u = paper.lines.in_camera(cMo)
        m = measure_features_from_image(cam, n, u, np.random.default_rng(0))
        rays, mask = sample_visible_arc(cam, n, u, 200)
        err = np.stack([conic_distance_px(cam, m.n_hat[i], rays[i][mask[i]]).max() for i in range(len(n))])
        assert err.max() < 0.05


def _pixel_normal(cam: UnifiedCamera, rays: np.ndarray, t: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """Unit pixel normals (P, 2) of the image curve through the images of rays, tangent t on the
    sphere, by central finite differences of camera.project."""
    tan = cam.project(rays + eps * t) - cam.project(rays - eps * t)
    tan /= np.linalg.norm(tan, axis=-1, keepdims=True)
    return np.stack([-tan[:, 1], tan[:, 0]], -1)


@pytest.mark.parametrize("name", list(CAMERAS))
def test_conic_distance_px_is_the_pixel_distance_for_any_central_camera(name):
    """Pixels moved off a line's image by a known distance along its pixel normal (finite
    differences of project): conic_distance_px gives that distance back (first order: 1 %)."""
    cam = CAMERAS[name]
    n = np.array([0.8, -0.3, 0.4])  # a plane 25 deg from the axis: its image crosses every field
    h = n / np.linalg.norm(n)
    a = np.linspace(0.0, 2.0 * np.pi, 73)
    e1 = np.cross(h, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(h, e1)
    rays = np.cos(a)[:, None] * e1 + np.sin(a)[:, None] * e2  # the great circle n . d = 0
    rays = rays[cam.ray_visible(rays)]
    assert len(rays) > 20
    t = np.cross(h, rays)
    normal = _pixel_normal(cam, rays, t)
    uv = cam.project(rays)
    for off in (0.5, 2.0, -3.0):
        d = conic_distance_px(cam, n, cam.lift(uv + off * normal))
        assert np.allclose(d, abs(off), rtol=0.01), (off, d.min(), d.max())


def test_paper_camera_as_xi_1_measures_the_same_normals(poses):
    """On one lines-only image, UnifiedCamera.from_paracatadioptric (the same pixels) keeps the
    paper camera's pixels and finds its normals (its scale g is the conformal one to rounding);
    its features are ``a_p`` times the paper's (s = (n_x, n_y)/n_z against eq. 17). (The two
    cameras' renders differ by a few polyline vertices, so the image is rendered once.)"""
    paper = Scenario.paper()
    pc = paper.camera
    uc = UnifiedCamera.from_paracatadioptric(pc)
    for k, cMo in enumerate(poses):
        n, u = paper.lines.in_camera(cMo)
        img = render_lines_only(pc, n, u, jitter_px=float(k % 2), rng=np.random.default_rng(k))
        a = measure_image(pc, img, n, np.random.default_rng(k))
        b = measure_image(uc, img, n, np.random.default_rng(k))
        assert np.array_equal(a.mask, b.mask) and np.array_equal(a.pixels, b.pixels, equal_nan=True)
        assert np.allclose(a.n_hat, b.n_hat, rtol=0, atol=1e-12)
        assert np.allclose(b.s, pc.a_p * a.s, rtol=1e-9)


def test_hyperbolic_scenario_converges_from_image_features():
    sc = Scenario.paper().replace(
        camera=CAMERAS["hyperbolic"], feature_source="image", control=ControlLaw(gain=1.0), max_steps=400
    )
    sensor = make_sensor(sc)
    assert sensor.feature_source == "image" and isinstance(sensor, UnifiedLineSensor)
    tr = simulate(sc, sensor=sensor)  # the paper's 1 px noise on the drawn arcs
    te, re = tr.final_pose_error  # at 400 steps (8 s at gain 1) 0.42 mm, 0.011 deg (700: 0.09 mm)
    assert te < 2e-3 and np.degrees(re) < 0.2, (te, np.degrees(re))
    assert tr.error_norm[-1] < tr.error_norm[0] / 100


def test_image_sensor_of_a_unified_camera_keeps_its_feature_set_and_refuses_the_perspective_camera():
    sc = dataclasses.replace(Scenario.paper().replace(camera=CAMERAS["xi0.8"]), feature_source="image")
    with pytest.raises(ScenarioError, match="features: features from the image need the omni camera"):
        make_sensor(sc, "perspective")
    sensor = dataclasses.replace(make_sensor(sc), feature_set="sphere")
    assert sensor.feature_source == "image" and sensor.features_per_line == 3
    n, u = sc.lines.in_camera(pose_to_matrix(sc.initial_pose))
    m = sensor.measure(n, u, 0.0, np.random.default_rng(0))
    assert m.s.shape == (3, 3) and np.allclose(m.s, sphere_features(n), atol=2e-3)
