"""The moving-edge tracker of line images (paraservo_viz.imaging.tracker) on analytic images: a
step edge exactly on each line's image (``n . lift(pixel) > 0``, anti-aliased), blur, noise; for
every central camera model. Errors are measured against the true line in pixels: the RMS distance
of the true arc's points to the tracked line's image."""

from __future__ import annotations

import numpy as np
import pytest

from paraservo_viz.core.arcs import sample_visible_arc
from paraservo_viz.core.camera import ParaCatadioptricCamera
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.core.unified import UnifiedCamera
from paraservo_viz.errors import ParaservoError
from paraservo_viz.imaging.image_features import conic_distance_px
from paraservo_viz.imaging.tracker import LineTracker, TrackerConfig
from paraservo_viz.imaging.tracker_synth import PixelRays, edge_image
from paraservo_viz.scenario.scenario import Scenario

SIZE = 320
F = 120.0  # px per normalised unit: the horizon at 120 px radius
CONTRAST = np.array([50.0, -60.0, 70.0])


def _cameras() -> dict[str, object]:
    K = [[F, 0.0, (SIZE - 1) / 2], [0.0, F, (SIZE - 1) / 2], [0.0, 0.0, 1.0]]
    para_K = [[F / 0.05, 0.0, (SIZE - 1) / 2], [0.0, F / 0.05, (SIZE - 1) / 2], [0.0, 0.0, 1.0]]
    return {
        "paracatadioptric": ParaCatadioptricCamera(image_size=(SIZE, SIZE), K=para_K),
        "unified xi 0.6": UnifiedCamera(0.6, K=K, image_size=(SIZE, SIZE)),
        "hyperbolic": UnifiedCamera.hyperbolic(0.1, 0.02, K=K, image_size=(SIZE, SIZE)),
        "distorted": UnifiedCamera(0.9, K=K, image_size=(SIZE, SIZE), distortion=(-0.05, 0.01, 0.001, -0.001)),
    }


CAMERAS = _cameras()


@pytest.fixture(scope="module")
def rays() -> dict[str, PixelRays]:
    return {name: PixelRays(cam, 2) for name, cam in CAMERAS.items()}


def _lines(pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n, u = Scenario.paper().lines.in_camera(pose_to_matrix(pose)[None])
    return n[0], u[0]


def _error_px(camera, n_hat: np.ndarray, n: np.ndarray, u: np.ndarray) -> np.ndarray:
    """RMS pixel distance of 100 points of each true visible arc to the tracked line's image (N,)."""
    arc, mask = sample_visible_arc(camera, n, u, 100)
    dist = [conic_distance_px(camera, n_hat[i], arc[i][mask[i]]) for i in range(len(n))]
    return np.array([np.sqrt(np.mean(d**2)) for d in dist])


START = np.array(Scenario.paper().initial_pose)
#: A pose a few mm / mrad off the start: the tracker's prediction is 1-3 px off the image.
NEAR = START + np.array([0.012, -0.009, 0.009, 0.012, -0.009, 0.006])


@pytest.mark.parametrize("name", list(CAMERAS))
@pytest.mark.parametrize(("noise", "blur", "limit"), [(0.0, 0.0, 0.08), (2.0, 1.0, 0.12), (5.0, 2.0, 0.3)])
def test_tracked_normal_matches_the_true_one(rays, name, noise, blur, limit):
    cam = CAMERAS[name]
    n, u = _lines(START)
    img = edge_image(rays[name], n, CONTRAST, base=80, blur_px=blur, noise=noise, rng=np.random.default_rng(1))
    tracker = LineTracker.from_model(cam, *_lines(NEAR))
    before = _error_px(cam, tracker.normals, n, u)
    assert before.max() > 0.8  # the prediction is really off
    for _ in range(2):
        frame = tracker.track(img)
    err = _error_px(cam, frame.n, n, u)
    assert not frame.lost.any()
    assert err.max() < limit, err
    assert np.all(frame.good >= 20)
    # the fit's residual is the sites' scatter: small on a clean edge, growing with the noise
    assert np.all(frame.rms_px < 0.2 + 0.12 * noise)
    assert np.all(frame.site_good <= frame.site_found)


@pytest.mark.parametrize("name", list(CAMERAS))
def test_follows_moving_lines(rays, name):
    cam = CAMERAS[name]
    step = np.array([0.008, -0.006, 0.004, 0.008, 0.004, -0.006])  # 1-3 px of image motion per frame
    tracker = LineTracker.from_model(cam, *_lines(START))
    for k in range(12):
        n, u = _lines(START + k * step)
        img = edge_image(rays[name], n, CONTRAST, base=80, blur_px=1.0, noise=2.0, rng=np.random.default_rng(k))
        frame = tracker.track(img)
        assert not frame.lost.any(), frame.lost_message()
        assert _error_px(cam, frame.n, n, u).max() < 0.2
    assert frame.frame == 11
    # the image moved by far more than the tracker's error over the run
    assert _error_px(cam, _lines(START)[0], n, u).max() > 6


def test_polarity_learnt_then_kept(rays):
    """Each line's polarity is the sign of its contrast; a stronger edge of the other polarity
    crossing the line's image (up to 5 px off) does not capture it, and the same edge inverted
    is not the line."""
    name = "paracatadioptric"
    cam = CAMERAS[name]
    n, u = _lines(START)
    tracker = LineTracker.from_model(cam, n, u)
    tracker.track(edge_image(rays[name], n, CONTRAST, base=80, blur_px=1.0))
    assert [t.polarity for t in tracker.tracks] == [1, -1, 1]
    n_near, _ = _lines(START + np.array([0.0, 0.0, 0.0, 0.07, 0.0, 0.0]))
    assert _error_px(cam, n_near[:1], n[:1], u[:1])[0] > 2.0  # the decoy is really off the line
    decoy = -1.8 * CONTRAST[:1]
    both = np.concatenate([n, n_near[:1]])
    img = edge_image(rays[name], both, np.concatenate([CONTRAST, decoy]), base=100, blur_px=1.0)
    frame = tracker.track(img)
    assert _error_px(cam, frame.n, n, u)[0] < 0.3
    inverted = edge_image(rays[name], n, CONTRAST * [-1, 1, 1], base=100, blur_px=1.0)
    assert tracker.track(inverted).lost.tolist() == [True, False, False]
    told = LineTracker.from_model(cam, n, u, config=TrackerConfig(polarity=-1))
    assert told.track(edge_image(rays[name], n, CONTRAST, base=80, blur_px=1.0)).lost.tolist() == [True, False, True]


def test_a_line_without_its_edge_is_reported_lost(rays):
    name = "unified xi 0.6"
    cam = CAMERAS[name]
    n, u = _lines(START)
    tracker = LineTracker.from_model(cam, n, u, names=["floor", "wall", "door"])
    assert not tracker.track(edge_image(rays[name], n, CONTRAST, base=80, blur_px=1.0)).lost.any()
    kept = tracker.normals[1].copy()
    frame = tracker.track(edge_image(rays[name], n, CONTRAST * [1, 0, 1], base=80, blur_px=1.0, noise=2.0))
    assert frame.lost.tolist() == [False, True, False]
    assert frame.lost_message() == f"line 2 (wall) lost at frame 1: {frame.good[1]} good sites < 10"
    assert frame.good[1] < 10 and np.isnan(frame.rms_px[1])
    np.testing.assert_array_equal(frame.n[1], kept)  # not refit from what little it saw
    assert _error_px(cam, frame.n, n, u)[[0, 2]].max() < 0.15


def test_contrast_consistency_test(rays):
    """An edge whose contrast drops to a fifth of the site's previous one is rejected (mu1 = 0.5);
    with mu1 = 1 (any weaker contrast accepted) it is still tracked."""
    name = "paracatadioptric"
    cam = CAMERAS[name]
    n, u = _lines(START)
    strong = edge_image(rays[name], n, CONTRAST, base=80, blur_px=1.0)
    weak = edge_image(rays[name], n, CONTRAST / 5, base=80, blur_px=1.0)
    for mu, lost in (((0.5, 0.5), True), ((1.0, 0.5), False)):
        tracker = LineTracker.from_model(cam, n, u, config=TrackerConfig(mu=mu))
        tracker.track(strong)
        assert tracker.track(weak).lost.all() == lost


def test_from_points_converges_and_grows_its_arc(rays):
    name = "hyperbolic"
    cam = CAMERAS[name]
    n, u = _lines(START)
    img = edge_image(rays[name], n, CONTRAST, base=80, blur_px=1.0, noise=2.0)
    arc, mask = sample_visible_arc(cam, *_lines(NEAR), 40)
    points = [cam.project(arc[i][mask[i]][18:23:2]) for i in range(3)]  # 3 points in the middle
    tracker = LineTracker.from_points(cam, points)
    counts = [tracker.track(img).good for _ in range(8)]
    assert np.all(counts[-1] > 2 * counts[0])  # the arc grew past the points
    assert _error_px(cam, tracker.normals, n, u).max() < 0.15


def test_bad_initialisations_and_images():
    cam = CAMERAS["paracatadioptric"]
    with pytest.raises(ParaservoError, match="line 1: needs 2 or more"):
        LineTracker.from_points(cam, [[[100.0, 100.0]]])
    with pytest.raises(ParaservoError, match="door: its points are one image point"):
        LineTracker.from_points(cam, [[[100.0, 100.0], [100.0, 100.0]]], names=["door"])
    tracker = LineTracker.from_model(cam, *_lines(START))
    with pytest.raises(ParaservoError, match="the image is 10x20 px, the camera's 320x320"):
        tracker.track(np.zeros((20, 10), dtype=np.uint8))
    with pytest.raises(ParaservoError, match="8-bit"):
        tracker.track(np.zeros((SIZE, SIZE)))
    with pytest.raises(ParaservoError, match="tracker.range_px"):
        TrackerConfig(range_px=0)
