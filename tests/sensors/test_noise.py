import numpy as np
import pytest
from geometry import random_lines

from paraservo_viz import Simulator, line_features
from paraservo_viz.core.arcs import arc_directions, sample_visible_arc, visible, visible_arc_intervals
from paraservo_viz.sensors.noise import fit_line_normals, measure_features


def test_infinite_lines_always_reach_the_horizon(camera, rng):
    # the arc of an infinite line runs from -u to +u: it always crosses the visible band near Z = 0
    n, u = random_lines(rng, 400)
    assert visible(camera, n, u).all()


def test_visible_closed_form_matches_dense_sampling(camera, rng):
    n, u = random_lines(rng, 400)
    lo = rng.uniform(-np.pi / 2, np.pi / 2, 400)
    hi = np.minimum(lo + rng.uniform(0.01, 0.6, 400), np.pi / 2)
    w = np.linspace(0, 1, 20001)
    phi = lo[:, None] + (hi - lo)[:, None] * w
    dense = camera.ray_visible(arc_directions(n, u, phi)).any(axis=1)
    closed = visible(camera, n, u, np.stack([lo, hi], axis=1))
    assert 50 < closed.sum() < 350  # the random set has both kinds
    assert np.array_equal(closed, dense)


def test_visible_segments(camera):
    # a line at Z = 1 crossing the field; only its part near x = 0 is visible
    n, u = np.array([[0.0, 1.0, 0.0]]), np.array([[1.0, 0.0, 0.0]])  # points (t, 0, 1)... n = P x u
    n = np.cross([[0.0, 0.0, 1.0]], u)
    assert visible(camera, n, u)[0]
    assert visible(camera, n, u, np.array([[0.6, 0.7]]))[0]
    assert not visible(camera, n, u, np.array([[-0.05, 0.05]]))[0]  # straight above: in the blind centre


def test_samples_lie_on_visible_arc(camera, rng):
    n, u = random_lines(rng, 30)
    rays, mask = sample_visible_arc(camera, n, u, 40)
    seen = visible(camera, n, u)
    assert np.array_equal(mask.any(axis=1), seen)
    assert np.all(camera.ray_visible(rays[mask]))
    assert np.max(np.abs(np.einsum("nmi,ni->nm", rays, n)[mask])) < 1e-12  # in the interpretation plane


@pytest.mark.parametrize("segments", [False, True])
def test_visible_arc_intervals_are_the_visible_directions(camera, rng, segments):
    """The closed-form visible intervals agree with a dense search of visible directions (every
    grid direction not within 1e-6 rad of an interval end), and the samples are spread evenly."""
    n, u = random_lines(rng, 60)
    pr = np.sort(rng.uniform(-np.pi / 2, np.pi / 2, size=(60, 2)), axis=-1) if segments else None
    starts, length = visible_arc_intervals(camera, n, u, pr)
    w = np.linspace(0.0, 1.0, 20001)[1:-1]
    lo, hi = (pr[:, :1], pr[:, 1:]) if segments else (-np.pi / 2, np.pi / 2)
    grid = lo + (hi - lo) * w  # (60, M) or (M,)
    grid = np.broadcast_to(grid, (60, len(w)))
    ok = camera.ray_visible(arc_directions(n, u, grid))
    a, b = starts[:, :, None], (starts + length)[:, :, None]
    inside = ((grid[:, None, :] >= a) & (grid[:, None, :] <= b) & (length[:, :, None] > 0)).any(axis=1)
    clear = (np.abs(grid[:, None, :] - a).min(axis=1) > 1e-6) & (np.abs(grid[:, None, :] - b).min(axis=1) > 1e-6)
    assert ok.any() and (~ok).any()
    assert np.array_equal(inside[clear], ok[clear])
    rays, mask = sample_visible_arc(camera, n, u, 25, pr)
    phi = np.arctan2(
        np.einsum("nmi,ni->nm", rays, u),
        np.einsum("nmi,ni->nm", rays, np.cross(u, n) / np.linalg.norm(n, axis=1)[:, None]),
    )
    single = np.flatnonzero(mask[:, 0] & (np.count_nonzero(length > 0, axis=1) == 1))
    assert len(single) > 10
    for i in single:  # one interval: equal steps
        steps = np.diff(phi[i])
        assert np.allclose(steps, length[i].sum() / 25, rtol=1e-9, atol=1e-12)


def test_noise_free_fit_recovers_the_normal(camera, rng):
    n, u = random_lines(rng, 30)
    keep = visible(camera, n, u)
    n, u = n[keep], u[keep]
    m = measure_features(camera, n, u, 0.0, rng)
    assert np.allclose(m.s, line_features(n, camera.a_p), rtol=1e-8, atol=1e-8)


def test_noise_is_bounded_seeded_and_reproducible(paper):
    sc = paper.replace(noise_px=1.0)
    sim = Simulator(sc)
    n_c, u_c = sim.lines_in_camera()
    clean = measure_features(sc.camera, n_c, u_c, 0.0, np.random.default_rng(0))
    a = measure_features(sc.camera, n_c, u_c, 1.0, np.random.default_rng(7))
    b = measure_features(sc.camera, n_c, u_c, 1.0, np.random.default_rng(7))
    d = a.pixels - clean.pixels
    assert np.nanmax(np.abs(d)) <= 1.0 and np.nanmax(np.abs(d)) > 0.9
    assert np.array_equal(a.pixels, b.pixels, equal_nan=True)
    assert not np.allclose(a.s, clean.s)
    # the constrained fit averages the noise: conic centres within a fraction of a pixel... of error
    assert np.max(np.abs(a.s - clean.s) / np.abs(clean.s).max()) < 0.05


def test_fit_needs_points():
    rays = np.zeros((1, 5, 3))
    assert np.all(np.isnan(fit_line_normals(rays, np.zeros((1, 5), bool))))
