"""Features measured from the rendered image (issue 3): accuracy against the analytic features,
robustness to outliers and clipped lines, and convergence of the paper's servo from them.

Error measure: the pixel distance, over the line's visible arc, between the conic of the fitted
normal (eq. 10-11, ``features.conic_circle``) and the true arc points. Tolerances:

* no noise: 0.05 px. The lines-only image is drawn with 1/16 px fixed-point vertices, chords
  within 0.05 px of the curve and 8-bit anti-aliasing; the weighted least squares over ~1000 pixels
  per line averages those quantisations (observed <= 0.011 px over the paper's run).
* 1 px noise (the paper's): 0.5 px. Each polyline vertex (~11 px apart, ~100 a line) moves by
  U(-1, 1) px (sigma 0.58 px); a 3-parameter fit to ~100 independent errors gives a conic error of
  roughly 0.58 * sqrt(3/100) ~ 0.1 px, a few times that at the arc ends (observed <= 0.16 px). The
  analytic sensor (50 points, same noise) is compared on the same measure.
"""

from __future__ import annotations

import numpy as np
import pytest

from paraservo_viz import ParaCatadioptricCamera, Scenario, simulate
from paraservo_viz.control import control_law
from paraservo_viz.core.arcs import sample_visible_arc, segment_phi_range
from paraservo_viz.core.features import conic_circle, line_features, line_interaction, stack_interaction
from paraservo_viz.core.lines import lines_from_points
from paraservo_viz.core.se3 import integrate_twist, pose_error, pose_to_matrix
from paraservo_viz.imaging.image_features import (
    ExtractionConfig,
    conic_distance_px,
    fit_normal_robust,
    line_pixels,
    measure_features_from_image,
    measure_image,
)
from paraservo_viz.imaging.omni import render_lines_only
from paraservo_viz.imaging.style import line_colors
from paraservo_viz.sensors.noise import fit_line_normals, measure_features


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.paper()


@pytest.fixture(scope="module")
def run_poses(paper: Scenario) -> list[np.ndarray]:
    traj = simulate(paper, steps=400)
    return [pose_to_matrix(p) for p in traj.pose[::40]] + [pose_to_matrix(paper.desired_pose)]


def conic_error_px(
    cam: ParaCatadioptricCamera, n: np.ndarray, u: np.ndarray, n_hat: np.ndarray, seg: np.ndarray | None = None
) -> np.ndarray:
    """Max distance [px] from the true visible arc (of the segments ``seg``) to the circle of each
    fitted normal (N,)."""
    pr = None if seg is None else segment_phi_range(n, u, seg[:, 0], seg[:, 1])
    rays, mask = sample_visible_arc(cam, n, u, 200, pr)
    xy = cam.project_metric(rays)
    c, r = conic_circle(n_hat, cam.a_p)
    d = np.abs(np.linalg.norm(xy - c[:, None], axis=-1) - r[:, None]) * np.sqrt(cam.K[0, 0] * cam.K[1, 1])
    return np.where(mask, d, 0.0).max(axis=1)


def test_noise_free_image_features_are_exact_to_sub_pixel(paper: Scenario, run_poses: list[np.ndarray]) -> None:
    cam = paper.camera
    rng = np.random.default_rng(0)
    for cMo in run_poses:
        n, u = paper.lines.in_camera(cMo)
        m = measure_features_from_image(cam, n, u, rng)
        assert conic_error_px(cam, n, u, m.n_hat).max() < 0.05
        s_true = line_features(n, cam.a_p)
        assert np.allclose(m.s, s_true, rtol=0, atol=2e-3 * np.abs(s_true).max())
        # structure of the Measurement: fitted unit normals oriented like n, s from n_hat (eq. 17)
        assert np.allclose(np.linalg.norm(m.n_hat, axis=1), 1.0) and np.all(np.sum(m.n_hat * n, 1) > 0)
        assert np.allclose(m.s, line_features(m.n_hat, cam.a_p))
        assert m.pixels.shape[:2] == m.mask.shape and np.array_equal(np.isfinite(m.pixels).all(-1), m.mask)
        assert np.all(m.mask.sum(1) > 300)


def test_paper_noise_gives_sub_pixel_conics(paper: Scenario, run_poses: list[np.ndarray]) -> None:
    cam = paper.camera
    rng = np.random.default_rng(1)
    img_err, ana_err = [], []
    for cMo in run_poses:
        n, u = paper.lines.in_camera(cMo)
        img_err.append(conic_error_px(cam, n, u, measure_features_from_image(cam, n, u, rng, noise_px=1.0).n_hat))
        ana_err.append(conic_error_px(cam, n, u, measure_features(cam, n, u, 1.0, rng, 50).n_hat))
    img_err, ana_err = np.array(img_err), np.array(ana_err)
    assert img_err.max() < 0.5
    assert img_err.mean() < 0.15
    assert img_err.mean() < 2.0 * ana_err.mean()  # as good as the analytic sensor's 50 noisy points


def test_noise_actually_perturbs_the_image(paper: Scenario) -> None:
    cam = paper.camera
    n, u = paper.lines.in_camera(pose_to_matrix(paper.initial_pose))
    clean = render_lines_only(cam, n, u)
    noisy = render_lines_only(cam, n, u, jitter_px=1.0, rng=np.random.default_rng(0))
    assert np.sum(np.any(clean != noisy, -1)) > 1000
    e0 = conic_error_px(cam, n, u, measure_features_from_image(cam, n, u, np.random.default_rng(0)).n_hat)
    e1 = conic_error_px(cam, n, u, measure_features_from_image(cam, n, u, np.random.default_rng(0), noise_px=3.0).n_hat)
    assert e1.max() > 3 * e0.max()


def test_robust_fit_rejects_outliers_of_the_same_colour(paper: Scenario) -> None:
    """Outliers in line 0's colour inside its search band: a blob, a stray stroke across the arc
    and a 4 px-shifted copy of half the arc (a double edge). Plain least squares is pulled off by
    pixels; the RANSAC fit keeps the true arc (the larger consensus)."""
    cam = paper.camera
    n, u = paper.lines.in_camera(pose_to_matrix(paper.initial_pose))
    img = render_lines_only(cam, n, u).copy()
    col = line_colors(3)[0]
    rays, mask = sample_visible_arc(cam, n[:1], u[:1], 20)
    uv = cam.project(rays[0])
    x, y = np.rint(uv[10]).astype(int)
    img[y - 6 : y + 6, x + 3 : x + 9] = col  # blob 3..9 px beside the arc
    x2, y2 = np.rint(uv[5]).astype(int)
    img[y2 + 4 : y2 + 6, x2 - 30 : x2 + 30] = col  # stroke crossing the arc
    ghost = np.roll(render_lines_only(cam, n[:1], u[:1]), 4, axis=1)
    ghost[:400] = 0
    img = np.maximum(img, ghost)  # lower half of the arc doubled, 4 px to the right
    found = line_pixels(img, cam, n)
    plain = fit_line_normals(cam.lift(found[0][0])[None], found[0][1][None])[0]
    robust, inliers = fit_normal_robust(
        cam, found[0][0], found[0][1], np.random.default_rng(0), ExtractionConfig(), n[0]
    )
    assert conic_error_px(cam, n[:1], u[:1], plain[None])[0] > 1.0
    assert conic_error_px(cam, n[:1], u[:1], robust[None])[0] < 0.05
    assert (~inliers).sum() > 300  # the outlier pixels were rejected
    # without the prediction among the hypotheses, random minimal samples find it as well
    alone, _ = fit_normal_robust(cam, found[0][0], found[0][1], np.random.default_rng(1), ExtractionConfig(), None)
    assert conic_error_px(cam, n[:1], u[:1], alone[None])[0] < 0.05


def test_pixels_go_to_the_right_line_at_crossings(paper: Scenario) -> None:
    cam = paper.camera
    n, u = paper.lines.in_camera(pose_to_matrix(paper.initial_pose))
    img = render_lines_only(cam, n, u)
    found = line_pixels(img, cam, n)
    for i, (uv, w) in enumerate(found):
        assert len(uv) > 300 and np.all((w > 0) & (w <= 1.01))
        d = conic_distance_px(cam, n, cam.lift(uv))  # (N, P)
        assert np.all(d[i] < 1.6)  # its own conic: within the 1 px line's footprint
        assert np.mean(np.argmin(d, axis=0) == i) > 0.97


def test_measure_image_is_line_pixels_then_fit_normal_robust(paper: Scenario, run_poses: list[np.ndarray]) -> None:
    """measure_image lifts each candidate pixel once and fits on those rays (issue 11, speed): it
    must give what the public steps give, line_pixels then fit_normal_robust (which lifts the
    pixels itself), with the same random stream, at every pose of the run, with and without noise."""
    cam = paper.camera
    for k, cMo in enumerate(run_poses):
        n, u = paper.lines.in_camera(cMo)
        img = render_lines_only(cam, n, u, jitter_px=float(k % 2), rng=np.random.default_rng(k))
        m = measure_image(cam, img, n, np.random.default_rng(k))
        rng = np.random.default_rng(k)
        for i, ((uv, w), prior) in enumerate(zip(line_pixels(img, cam, n), n)):
            normal, inliers = fit_normal_robust(cam, uv, w, rng, ExtractionConfig(), prior)
            assert abs(abs(normal @ m.n_hat[i]) - 1.0) < 1e-12
            assert np.array_equal(m.pixels[i][m.mask[i]], uv[inliers])


def test_conic_distance_px_is_the_pixel_distance() -> None:
    cam = ParaCatadioptricCamera()
    n = np.array([0.3, -0.2, 0.8])
    c, r = conic_circle(n[None], cam.a_p)
    a = np.linspace(0, 2 * np.pi, 50)
    for off in (0.5, 2.0, -3.0):
        xy = c[0] + (r[0] + off / cam.K[0, 0]) * np.stack([np.cos(a), np.sin(a)], -1)
        xy = xy[np.linalg.norm(xy, axis=1) < 3 * cam.a_p]
        d = conic_distance_px(cam, n, cam.lift_metric(xy))
        assert np.allclose(d, abs(off), rtol=0.02)


def test_clipped_and_degenerate_lines() -> None:
    cam = ParaCatadioptricCamera()
    P1 = np.array([[0.03, 0.0, 1.0], [0.3, -0.2, -1.0], [0.5, 0.0, 0.0], [-0.4, -1.0, 0.3]])
    P2 = np.array([[0.03, 1.0, 0.5], [0.3, 0.2, -1.0], [0.5, 0.0, 1.0], [-0.4, 1.0, 0.3]])
    # 0: through the blind centre and out past the rim; 1: below the mirror; 2: n_z = 0; 3: plain
    n, u = lines_from_points(P1, P2)
    m = measure_features_from_image(cam, n, u, np.random.default_rng(0))
    assert conic_error_px(cam, n[[0, 1, 3]], u[[0, 1, 3]], m.n_hat[[0, 1, 3]]).max() < 0.05
    # line 2: plane through the mirror axis: s is infinite but the normal is found
    unit = n[2] / np.linalg.norm(n[2])
    assert abs(m.n_hat[2] @ unit) > 1 - 1e-6
    # as segments, line 1 lies entirely beyond the rim: no pixel, undefined features, no crash
    m = measure_features_from_image(cam, n, u, np.random.default_rng(0), segments_c=np.stack([P1, P2], 1))
    assert not m.mask[1].any() and np.all(np.isnan(m.n_hat[1])) and np.all(np.isnan(m.s[1]))
    assert m.mask[[0, 2, 3]].sum(1).min() > 100
    # an empty image and a NaN prediction give NaN features, no exception
    m = measure_image(cam, np.zeros((800, 800, 3), np.uint8), n, np.random.default_rng(0))
    assert np.all(np.isnan(m.s)) and not m.mask.any()
    m = measure_image(cam, render_lines_only(cam, n, u), np.full_like(n, np.nan), np.random.default_rng(0))
    assert np.all(np.isnan(m.s))


def test_paper_scenario_converges_from_image_features(paper: Scenario) -> None:
    """The paper's servo (eq. 16, L at the current pose, lambda = 0.5, dt = 0.02 s), every feature
    measured from the rendered image with the paper's 1 px noise."""
    cam, a = paper.camera, paper.camera.a_p
    cdMo = pose_to_matrix(paper.desired_pose)
    n_d, u_d = paper.lines.in_camera(cdMo)
    s_star = line_features(n_d, a).reshape(-1)
    L_star = stack_interaction(line_interaction(n_d, u_d, a))
    cMo = pose_to_matrix(paper.initial_pose)
    rng = np.random.default_rng(0)
    norms = []
    for _ in range(800):
        n, u = paper.lines.in_camera(cMo)
        m = measure_features_from_image(cam, n, u, rng, noise_px=paper.noise_px)
        error = m.s.reshape(-1) - s_star
        out = control_law(paper.control, error, stack_interaction(line_interaction(n, u, a)), L_star)
        cMo = integrate_twist(cMo, out.T, paper.dt)
        norms.append(np.linalg.norm(error))
    dt, dr = pose_error(cMo, cdMo)
    assert norms[-1] < 1e-2 * norms[0]
    assert float(dt) < 2e-3 and float(dr) < np.radians(0.2)
