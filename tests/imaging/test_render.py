"""The synthetic paracatadioptric image (issue 3): lines where the camera sees them, exact conics,
safe clipping of every degenerate input, caching and encoding."""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest
from scipy.spatial import cKDTree

from paraservo_viz import ParaCatadioptricCamera, Scenario, simulate
from paraservo_viz.core.arcs import sample_visible_arc
from paraservo_viz.core.features import conic_circle, conic_to_pixel, line_conic
from paraservo_viz.core.lines import Lines, lines_from_points
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.imaging.background import background
from paraservo_viz.imaging.curves import conic_centres_px, conic_polylines, line_arc_polylines
from paraservo_viz.imaging.draw import dashes, encode_jpeg, encode_png
from paraservo_viz.imaging.omni import format_status, render_image, render_lines_only, render_scenario
from paraservo_viz.imaging.style import FIGURE_STYLE, RenderStyle, line_colors
from paraservo_viz.sensors import Measurement
from paraservo_viz.sensors.noise import measure_features

#: Only the lines (no overlay, label, legend or marker can cover or imitate a line pixel).
LINES_ONLY = RenderStyle(
    show_conics=False,
    show_desired=False,
    show_estimated=False,
    show_noise=False,
    show_trails=False,
    show_feature_points=False,
    show_legend=False,
    label_lines=False,
)
#: Only the full conics (lines not drawn).
CONICS_ONLY = dataclasses.replace(LINES_ONLY, show_lines=False, show_conics=True, conic_dim=0.0)


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.paper()


@pytest.fixture(scope="module")
def paper_poses(paper: Scenario) -> list[np.ndarray]:
    """cMo along a real servo run: initial, two intermediate, desired."""
    traj = simulate(paper, steps=300)
    return [
        pose_to_matrix(paper.initial_pose),
        pose_to_matrix(traj.pose[40]),
        pose_to_matrix(traj.pose[150]),
        pose_to_matrix(paper.desired_pose),
    ]


def arc_pixels(
    cam: ParaCatadioptricCamera, n: np.ndarray, u: np.ndarray, count: int = 80
) -> tuple[np.ndarray, np.ndarray]:
    """Projections (N, count, 2) of points evenly sampled on each line's visible arc, and mask."""
    rays, mask = sample_visible_arc(cam, n, u, count)
    return cam.project(rays), mask


def pixel_at(img: np.ndarray, uv: np.ndarray) -> np.ndarray:
    x, y = np.rint(uv).astype(int).T
    return img[y, x].astype(int)


def away_from_others(pts: np.ndarray, dense: np.ndarray, dmask: np.ndarray, i: int, dist: float) -> np.ndarray:
    """Which points of line i are farther than ``dist`` px from every other line's arc."""
    keep = np.ones(len(pts), bool)
    for j in range(len(dense)):
        if j != i and dmask[j].any():
            d, _ = cKDTree(dense[j][dmask[j]]).query(pts)
            keep &= d > dist
    return keep


def distance_to_polylines(pts: np.ndarray, runs: list[np.ndarray]) -> np.ndarray:
    """Exact distance [px] of points (P, 2) to a set of polylines (point-to-segment)."""
    a = np.concatenate([r[:-1] for r in runs])
    b = np.concatenate([r[1:] for r in runs])
    ab = b - a
    t = np.clip(np.einsum("psi,si->ps", pts[:, None] - a[None], ab) / np.sum(ab * ab, -1), 0.0, 1.0)
    return np.min(np.linalg.norm(pts[:, None] - (a[None] + t[..., None] * ab[None]), axis=-1), axis=1)


# ---- the lines --------------------------------------------------------------------------------
def test_pixels_on_each_line_carry_its_colour(paper: Scenario, paper_poses: list[np.ndarray]) -> None:
    cam = paper.camera
    colors = line_colors(len(paper.lines)).astype(int)
    for cMo in paper_poses:
        n, u = paper.lines.in_camera(cMo)
        img = render_image(cam, (n, u), style=LINES_ONLY)
        uv, mask = arc_pixels(cam, n, u)
        dense, dmask = arc_pixels(cam, n, u, 2000)
        checked = 0
        for i in range(len(n)):
            pts = uv[i][mask[i]]
            pts = pts[away_from_others(pts, dense, dmask, i, 4.0)]
            got = pixel_at(img, pts)
            # the nearest pixel of a 2 px anti-aliased line is fully covered: exactly its colour
            assert np.abs(got - colors[i]).max() <= 6, (i, got[np.abs(got - colors[i]).max(1) > 6][:3])
            checked += len(pts)
        assert checked > 150


def test_pixels_far_from_every_line_do_not(paper: Scenario, paper_poses: list[np.ndarray]) -> None:
    cam = paper.camera
    w, h = cam.image_size
    colors = line_colors(len(paper.lines)).astype(int)
    yy, xx = np.mgrid[0:h, 0:w]
    grid = np.stack([xx.ravel(), yy.ravel()], -1).astype(float)
    for cMo in paper_poses[::3]:
        n, u = paper.lines.in_camera(cMo)
        img = render_image(cam, (n, u), style=LINES_ONLY).reshape(-1, 3).astype(int)
        dense, dmask = arc_pixels(cam, n, u, 3000)
        d, _ = cKDTree(dense[dmask]).query(grid)
        far = d > 4.0
        for c in colors:
            assert not np.any(np.abs(img[far] - c).max(axis=1) < 60)
        near = d < 0.5
        assert np.mean(np.abs(img[near][:, None, :] - colors[None]).max(-1).min(-1) < 10) > 0.97


def test_lines_cross_the_rim_and_blind_centre_exactly() -> None:
    """A line through the blind centre and out past the rim: no line pixel inside the blind disc or
    outside the rim, line pixels right up to both borders (bisection-refined arc ends)."""
    cam = ParaCatadioptricCamera()
    # passes ~0.015 a_p from the image centre; its vanishing point +u images beyond the rim
    n, u = lines_from_points([[0.03, 0.0, 1.0]], [[0.03, 1.0, 0.5]])
    img = render_image(cam, (n, u), style=LINES_ONLY)
    col = line_colors(1)[0].astype(int)
    w, h = cam.image_size
    yy, xx = np.mgrid[0:h, 0:w]
    r_px = np.linalg.norm(cam.pixel_to_metric(np.stack([xx, yy], -1).astype(float)), axis=-1) * cam.K[0, 0]
    is_line = np.abs(img.astype(int) - col).max(-1) < 60
    blind_px, rim_px = cam.blind_radius * cam.K[0, 0], cam.rim_radius * cam.K[0, 0]
    assert not np.any(is_line & (r_px < blind_px - 1.5))
    assert not np.any(is_line & (r_px > rim_px + 1.5))
    assert np.any(is_line & (np.abs(r_px - blind_px) < 1.0))
    assert np.any(is_line & (np.abs(r_px - rim_px) < 1.0))
    runs = line_arc_polylines(cam, n, u)[0]
    assert len(runs) == 2  # vanishing point -u .. blind circle, blind circle .. rim
    ends = np.concatenate([[r[0], r[-1]] for r in runs])
    radii = np.linalg.norm(cam.pixel_to_metric(ends), axis=-1) * cam.K[0, 0]
    assert np.sum(np.abs(radii - blind_px) < 0.01) == 2 and np.sum(np.abs(radii - rim_px) < 0.01) == 1


def test_segments_show_only_their_part_of_the_arc() -> None:
    cam = ParaCatadioptricCamera()
    P1, P2 = np.array([[0.5, -0.2, 0.6]]), np.array([[0.5, 0.4, 0.6]])
    n, u = lines_from_points(P1, P2)
    img = render_image(cam, (n, u), style=LINES_ONLY, segments_c=np.stack([P1, P2], 1))
    col = line_colors(1)[0].astype(int)
    t = np.linspace(0, 1, 50)[:, None]
    inside = cam.project(P1 + 0.05 * (P2 - P1) + 0.9 * t * (P2 - P1))
    outside = cam.project(np.concatenate([P1 - (0.1 + 2 * t) * (P2 - P1), P2 + (0.1 + 2 * t) * (P2 - P1)]))
    outside = outside[np.linalg.norm(outside - cam.project(P1), axis=1) > 4]
    outside = outside[np.linalg.norm(outside - cam.project(P2), axis=1) > 4]
    assert np.abs(pixel_at(img, inside) - col).max() <= 6
    assert np.all(np.abs(pixel_at(img, outside) - col).max(axis=1) > 60)


def test_scenario_segments_are_drawn_as_segments() -> None:
    pts = np.array(
        [
            [[-0.3, -0.3, 1.0], [0.3, -0.3, 1.0]],
            [[0.3, -0.2, 1.0], [0.3, 0.3, 1.0]],
            [[0.2, 0.3, 0.8], [-0.3, 0.2, 1.2]],
        ]
    )
    n, u = lines_from_points(pts[:, 0], pts[:, 1])
    sc = Scenario(
        lines=Lines(n=n, u=u, segments=pts), initial_pose=np.zeros(6), desired_pose=np.array([0.0, 0, 0.1, 0, 0, 0.1])
    )
    cMo = pose_to_matrix(sc.initial_pose)
    full = render_image(sc.camera, sc.lines.in_camera(cMo), style=LINES_ONLY)
    seg = render_scenario(sc, cMo, style=LINES_ONLY)
    background_only = render_image(sc.camera, (np.zeros((0, 3)), np.zeros((0, 3))), style=LINES_ONLY)
    drawn_full = np.sum(np.any(full != background_only, -1))
    drawn_seg = np.sum(np.any(seg != background_only, -1))
    assert 0 < drawn_seg < 0.8 * drawn_full


# ---- the conics -------------------------------------------------------------------------------
def test_conic_polylines_lie_on_the_conic_of_eq_10_11(paper: Scenario, paper_poses: list[np.ndarray]) -> None:
    cam = paper.camera
    for cMo in paper_poses:
        n, _ = paper.lines.in_camera(cMo)
        Apix = conic_to_pixel(line_conic(n, cam.a_p), cam.K)
        c, r = conic_circle(n, cam.a_p)
        for i, runs in enumerate(conic_polylines(cam, n)):
            assert runs
            p = np.concatenate(runs)
            xy = cam.pixel_to_metric(p)
            assert np.abs(np.linalg.norm(xy - c[i], axis=1) - r[i]).max() * cam.K[0, 0] < 1e-6
            ph = np.concatenate([p, np.ones((len(p), 1))], 1)
            alg = np.einsum("pi,ij,pj->p", ph, Apix[i], ph)
            assert np.abs(alg).max() < 1e-9 * np.abs(Apix[i]).max() * np.max(np.abs(ph)) ** 2


def test_drawn_conic_passes_through_the_line_arc(paper: Scenario, paper_poses: list[np.ndarray]) -> None:
    """Conics only (no line drawn): every sampled point of the arc has a lit conic pixel within
    1 px, and the polylines pass within 0.05 px (the chord tolerance) of every arc point."""
    cam = paper.camera
    for cMo in paper_poses:
        n, u = paper.lines.in_camera(cMo)
        img = render_image(cam, (n, u), style=CONICS_ONLY)
        bg = background(cam, CONICS_ONLY)
        lit = np.abs(img.astype(int) - bg.astype(int)).max(-1) > 40
        uv, mask = arc_pixels(cam, n, u, 60)
        polys = conic_polylines(cam, n)
        for i in range(len(n)):
            pts = uv[i][mask[i]]
            x, y = np.rint(pts).astype(int).T
            near = np.zeros(len(pts), bool)
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    near |= lit[y + dy, x + dx]
            assert near.all()
            assert distance_to_polylines(pts, polys[i]).max() < 0.05


def test_near_axis_plane_is_a_straight_line_through_the_centre() -> None:
    """n_z = 0 (and 1e-12): the circle of eq. (10) has infinite radius; the image of the plane is
    the straight line through the image centre, drawn without huge coordinates."""
    cam = ParaCatadioptricCamera()
    w, h = cam.image_size
    for nz in (0.0, 1e-12, -1e-9):
        n = np.array([[0.0, -0.5, nz]])
        u = np.array([[0.0, 0.0, 1.0]])
        runs = conic_polylines(cam, n)[0]
        assert runs and all(np.all(np.isfinite(r)) and np.abs(r).max() < 3 * max(w, h) for r in runs)
        p = np.concatenate(runs)
        assert np.abs(p[:, 1] - cam.K[1, 2]).max() < 1e-3  # the x axis of the image
        img = render_image(cam, (n, u), style=dataclasses.replace(LINES_ONLY, show_conics=True))
        col = line_colors(1)[0].astype(int)
        xs = np.arange(
            int(cam.K[0, 2] + cam.blind_radius * cam.K[0, 0]) + 3, int(cam.K[0, 2] + cam.rim_radius * cam.K[0, 0]) - 3
        )
        assert np.abs(img[int(round(cam.K[1, 2])), xs].astype(int) - col).max() <= 6


def test_desired_conic_is_dashed_and_estimated_conic_follows_n_hat(paper: Scenario) -> None:
    cam = paper.camera
    cMo, cdMo = pose_to_matrix(paper.initial_pose), pose_to_matrix(paper.desired_pose)
    n, u = paper.lines.in_camera(cMo)
    desired = paper.lines.in_camera(cdMo)
    style = dataclasses.replace(LINES_ONLY, show_lines=False, show_desired=True)
    img = render_image(cam, (n, u), style=style, desired=desired)
    bg = background(cam, style)
    lit = np.abs(img.astype(int) - bg.astype(int)).max(-1) > 40
    w, h = cam.image_size
    for run in conic_polylines(cam, desired[0][:1])[0]:
        dense = np.concatenate([np.linspace(a, b, 20) for a, b in zip(run[:-1], run[1:])])
        x, y = np.rint(dense).astype(int).T
        ok = (x > 2) & (x < w - 3) & (y > 2) & (y < h - 3)
        frac = lit[y[ok], x[ok]].mean()
        assert 0.3 < frac < 0.7  # dashes: about half of the curve
    # the fitted conic is drawn from n_hat, not from the true n: move n_hat and the drawing follows
    meas = measure_features(cam, n, u, 0.0, np.random.default_rng(0))
    moved = Measurement(s=meas.s, n_hat=meas.n_hat + np.array([0.0, 0.0, 0.3]), pixels=meas.pixels, mask=meas.mask)
    style = dataclasses.replace(LINES_ONLY, show_lines=False, show_estimated=True)
    a = render_image(cam, (n, u), style=style, measurement=meas)
    b = render_image(cam, (n, u), style=style, measurement=moved)
    assert np.any(a != b)
    lit_b = np.abs(b.astype(int) - background(cam, style).astype(int)).max(-1) > 40
    on = np.concatenate(conic_polylines(cam, moved.n_hat[:1])[0])
    on = on[(on[:, 0] > 2) & (on[:, 0] < w - 3) & (on[:, 1] > 2) & (on[:, 1] < h - 3)]
    x, y = np.rint(on).astype(int).T
    near = np.zeros(len(on), bool)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            near |= lit_b[y + dy, x + dx]
    assert near.mean() > 0.4  # dotted


def test_dashes_have_the_requested_length() -> None:
    t = np.linspace(0, np.pi, 400)
    arc = np.stack([300 * np.cos(t), 300 * np.sin(t)], -1)
    d = dashes([arc], 9.0)
    lengths = np.linalg.norm(d[:, 1] - d[:, 0], axis=-1)
    assert d.shape[1:] == (2, 2) and len(d) == int(np.ceil(300 * np.pi / 18))
    assert np.allclose(lengths[:-1], 9.0, atol=0.01)  # chords of 9 px arcs on a 300 px circle


def test_trail_is_drawn_at_the_conic_centres(paper: Scenario) -> None:
    cam = paper.camera
    n, u = paper.lines.in_camera(pose_to_matrix(paper.initial_pose))
    s0 = n[:, :2] / (cam.a_p * n[:, 2:3])
    trail = np.stack([s0, 0.5 * s0, 0.25 * s0])  # (K, N, 2): centres move towards the image centre
    style = dataclasses.replace(LINES_ONLY, show_lines=False, show_trails=True)
    img = render_image(cam, (n, u), style=style, feature_trails=trail)
    bg = background(cam, style)
    centres = conic_centres_px(cam, trail)  # = K (a_p^2 s, 1)
    c_metric, _ = conic_circle(n, cam.a_p)
    assert np.allclose(centres[0], cam.metric_to_pixel(c_metric))
    for i in range(len(n)):
        mid = 0.5 * (centres[0, i] + centres[1, i])
        x, y = np.rint(mid).astype(int)
        assert np.abs(img[y - 1 : y + 2, x - 1 : x + 2].astype(int) - bg[y - 1 : y + 2, x - 1 : x + 2]).max() > 60


# ---- safety: degenerate inputs never crash nor draw garbage --------------------------------------
def test_undefined_lines_draw_nothing_and_do_not_disturb_others() -> None:
    cam = ParaCatadioptricCamera()
    good_n, good_u = lines_from_points([[0.2, -1, 0.5]], [[0.2, 1, 0.5]])
    bad = [
        (np.full(3, np.nan), np.array([0.0, 1, 0])),  # NaN normal
        (np.zeros(3), np.array([0.0, 1, 0])),  # through the focus
        (np.array([0.0, 0, 1]), np.full(3, np.nan)),  # NaN direction
        (np.array([np.inf, 0, 1]), np.array([0.0, 1, 0])),
    ]
    ref = render_image(
        cam, (good_n, good_u), style=dataclasses.replace(LINES_ONLY, show_conics=True, show_feature_points=True)
    )
    for bn, bu in bad:
        n = np.concatenate([good_n, bn[None]])
        u = np.concatenate([good_u, bu[None]])
        img = render_image(
            cam, (n, u), style=dataclasses.replace(LINES_ONLY, show_conics=True, show_feature_points=True)
        )
        assert np.array_equal(img, ref)


def test_line_behind_the_mirror_is_clipped() -> None:
    """A segment below the mirror (images beyond the rim): nothing drawn. The infinite line only
    shows near its vanishing points, inside the rim."""
    cam = ParaCatadioptricCamera()
    P1, P2 = np.array([[0.3, -0.2, -1.0]]), np.array([[0.3, 0.2, -1.0]])
    n, u = lines_from_points(P1, P2)
    assert np.all(render_lines_only(cam, n, u, segments_c=np.stack([P1, P2], 1)) == 0)
    img = render_lines_only(cam, n, u)
    ys, xs = np.nonzero(img.max(-1) > 0)
    r = np.linalg.norm(cam.pixel_to_metric(np.stack([xs, ys], -1).astype(float)), axis=-1)
    assert len(r) > 0 and r.max() < cam.rim_radius + 1.5 / cam.K[0, 0] and r.min() > cam.a_p - 1.5 / cam.K[0, 0]


def test_garbage_overlay_inputs_are_clipped() -> None:
    cam = ParaCatadioptricCamera()
    n, u = lines_from_points([[0.2, -1, 0.5], [-0.4, 0.1, 0.2]], [[0.2, 1, 0.5], [0.4, 0.3, 0.2]])
    pix = np.array([[[1e30, 5.0], [np.inf, np.nan], [400.0, 400.0]], [[-1e300, 1e300], [np.nan, 1.0], [2e9, -2e9]]])
    meas = Measurement(
        s=np.full((2, 2), np.nan),
        n_hat=np.array([[np.nan, 0, 1], [1e-300, 0, 0]]),
        pixels=pix,
        mask=np.ones((2, 3), bool),
    )
    trails = np.array([[[1e300, 0], [np.nan, np.inf]], [[0.1, 0.1], [-np.inf, 1.0]], [[1e12, -1e12], [0.0, 0.0]]])
    desired = (np.array([[0.0, 0, 0], [np.nan, 1, 1]]), np.array([[0, 1.0, 0], [0, 0, 1.0]]))
    img = render_image(cam, (n, u), desired=desired, measurement=meas, feature_trails=trails, status_text="x" * 500)
    assert img.shape == (800, 800, 3) and img.dtype == np.uint8


def test_random_inputs_never_crash() -> None:
    rng = np.random.default_rng(7)
    for k in range(40):
        fx, fy = rng.uniform(500, 20000, 2)
        K = np.array([[fx, rng.uniform(-300, 300), rng.uniform(-200, 900)], [0, fy, rng.uniform(-200, 900)], [0, 0, 1]])
        cam = ParaCatadioptricCamera(
            p=rng.uniform(0.005, 0.05),
            K=K,
            image_size=tuple(rng.integers(16, 700, 2)),
            rim_ratio=rng.uniform(0.5, 5),
            blind_ratio=rng.uniform(0, 0.4),
        )
        N = int(rng.integers(0, 6))
        n = rng.normal(size=(N, 3)) * 10.0 ** rng.uniform(-8, 2, (N, 1))
        u = rng.normal(size=(N, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        n -= np.sum(n * u, 1, keepdims=True) * u
        if N and k % 3 == 0:
            n[0, 2] = 0.0
        seg = rng.normal(size=(N, 2, 3)) if k % 2 else None
        meas = measure_features(cam, n, u, 1.0, rng) if N and k % 4 == 1 else None
        img = render_image(
            cam,
            (n, u),
            desired=(n[::-1], u[::-1]) if N else None,
            measurement=meas,
            feature_trails=rng.normal(size=(5, N, 2)) * 1e3 if N else None,
            segments_c=seg,
            status_text=f"case {k}",
        )
        assert img.shape == (cam.image_size[1], cam.image_size[0], 3) and img.dtype == np.uint8


# ---- background, palette, encoding, figures -----------------------------------------------------
def test_background_shows_the_mirror_field_and_is_cached() -> None:
    cam = ParaCatadioptricCamera()
    style = RenderStyle(show_grid=False, show_horizon=False)
    bg = background(cam, style)
    assert bg is background(ParaCatadioptricCamera(), style)  # equal parameters share the cache
    plain = dataclasses.replace(style, show_legend=False)
    # toggling overlays does not rebuild the (expensive) mirror field
    assert background(cam, plain) is background(
        cam, dataclasses.replace(plain, show_conics=False, show_noise=False, line_width=3)
    )
    assert not bg.flags.writeable
    c = cam.K[:2, 2]
    f = cam.K[0, 0]
    at = lambda r: bg[int(round(c[1])), int(round(c[0] + r * f))].astype(int)  # noqa: E731
    outside, disc, blind = at(cam.rim_radius * 1.05), at(cam.a_p * 0.6), at(cam.blind_radius * 0.3)
    assert disc.sum() > outside.sum() + 60 and disc.sum() > blind.sum() + 60
    other = ParaCatadioptricCamera(
        K=np.diag([4500.0, 6000.0, 1.0]) + np.array([[0, 0, 399.5], [0, 0, 399.5], [0, 0, 0]])
    )
    assert not np.array_equal(background(other, style), bg)
    # fx != fy: the rim is an ellipse through K
    obg = background(other, style)
    for d, fd in ((np.array([1.0, 0]), 4500.0), (np.array([0, 1.0]), 6000.0)):
        inside = obg[tuple(np.rint(np.array([399.5, 399.5]) + 0.97 * cam.rim_radius * fd * d).astype(int)[::-1])]
        beyond = obg[tuple(np.rint(np.array([399.5, 399.5]) + 1.03 * cam.rim_radius * fd * d).astype(int)[::-1])]
        assert inside.astype(int).sum() > beyond.astype(int).sum() + 60


def test_line_colors_are_stable_and_distinct() -> None:
    c = line_colors(25)
    assert c.shape == (25, 3) and c.dtype == np.uint8
    assert np.array_equal(line_colors(3), c[:3])
    d = np.abs(c[:, None].astype(int) - c[None].astype(int)).max(-1)
    assert np.all(d[~np.eye(25, dtype=bool)] > 0)
    assert line_colors(0).shape == (0, 3)


def test_encoders_round_trip() -> None:
    cam = ParaCatadioptricCamera(image_size=(320, 240))
    n, u = lines_from_points([[0.2, -1, 0.5]], [[0.2, 1, 0.5]])
    img = render_image(cam, (n, u), status_text=format_status(3, 0.5, 12.0))
    png = encode_png(img)
    back = cv2.cvtColor(cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and np.array_equal(back, img)
    jpg = encode_jpeg(img, 90)
    back = cv2.cvtColor(cv2.imdecode(np.frombuffer(jpg, np.uint8), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    assert jpg[:2] == b"\xff\xd8" and back.shape == img.shape
    assert np.abs(back.astype(int) - img).mean() < 4  # RGB order kept (a swap would be far off)


def test_paper_figure_with_trajectory(paper: Scenario) -> None:
    traj = simulate(paper, steps=200)
    img = render_scenario(
        paper, pose_to_matrix(paper.initial_pose), trajectory=traj, style=FIGURE_STYLE, status_text="Fig. 3"
    )
    plain = render_scenario(paper, pose_to_matrix(paper.initial_pose))
    assert img.shape == plain.shape and np.sum(np.any(img != plain, -1)) > 2000
    assert format_status(12, 0.0123, 14.2) == "step 12   |e| = 1.230e-02   cond(L) = 14.2"


def test_a_trailing_degree_sign_is_drawn_as_a_ring_after_the_text():
    """OpenCV's Hershey fonts have no degree sign (it would draw "?"): put_text draws it as a ring
    right of the text's box, at its top; the text itself is drawn as without it."""
    from paraservo_viz.imaging.draw import DEGREE, FONT, put_text

    (tw, th), _ = cv2.getTextSize("270", FONT, 0.5, 1)
    plain = np.zeros((40, 80, 3), np.uint8)
    ringed = plain.copy()
    put_text(plain, "270", (10, 25), 0.5, (255, 255, 255), backdrop=False)
    put_text(ringed, "270" + DEGREE, (10, 25), 0.5, (255, 255, 255), backdrop=False)
    right = (slice(25 - th - 1, 25), slice(10 + tw, 80))  # right of the text, above its baseline
    assert not plain[right].any()
    assert ringed[right].max() > 100
    assert np.array_equal(plain[:, : 10 + tw], ringed[:, : 10 + tw])
    rows = np.flatnonzero(ringed[:, 10 + tw :].any(axis=(1, 2)))
    assert rows.max() <= 25 - th / 2 + 1  # in the text's upper half, as a degree sign


def test_a_status_line_too_long_for_the_image_is_shrunk_to_fit():
    """The app's status line at its panel font (0.88) with a 5-digit step ran past the image's right
    edge (the time cut off): ``fit`` scales it down to keep the left margin on the right too."""
    from paraservo_viz.imaging.draw import put_text
    from paraservo_viz.imaging.omni import format_status

    text = format_status(10844, 6.397e-2, 13.7, "t = 216.88 s", 10843)
    cut, fitted = (np.zeros((60, 800, 3), np.uint8) for _ in range(2))
    put_text(cut, text, (10.0, 40.0), 0.88, (255, 255, 255), backdrop=False)
    put_text(fitted, text, (10.0, 40.0), 0.88, (255, 255, 255), backdrop=False, fit=True)
    assert cut[:, 790:].any()  # as before: over the edge
    cols = np.flatnonzero(fitted.any(axis=(0, 2)))
    assert cols.min() >= 9 and cols.max() <= 791 and cols.max() > 700  # shrunk to the margins, not more
    short = np.zeros_like(fitted)
    put_text(short, "step 1", (10.0, 40.0), 0.88, (255, 255, 255), backdrop=False, fit=True)
    plain = np.zeros_like(fitted)
    put_text(plain, "step 1", (10.0, 40.0), 0.88, (255, 255, 255), backdrop=False)
    assert np.array_equal(short, plain)  # a text that fits: as drawn without fit


def test_the_azimuth_labels_stay_above_the_status_line():
    """The unified cameras of the app's Sensor folder and the hyperbolic preset have their rim
    ~25 px above the image's bottom: the 90 deg label sat on the app's status line (panel font 0.8)
    and its bottom was under the line's backdrop."""
    from paraservo_viz.app.config import PANEL_FONT_SCALE, hyperbolic_paper
    from paraservo_viz.app.sensor_panel import build_camera
    from paraservo_viz.core.unified import normalised_K
    from paraservo_viz.imaging.background import azimuth_labels
    from paraservo_viz.imaging.draw import STATUS_MARGIN_PX, put_text

    paper = Scenario.paper().camera
    unified = build_camera("unified", 1.0, 0.1, 0.025, normalised_K(paper), paper.image_size)
    for camera in (hyperbolic_paper().camera, unified):
        w, h = camera.image_size
        for style in (RenderStyle(font_scale=PANEL_FONT_SCALE), RenderStyle()):
            for status in ("step 1", format_status(10844, 6.397e-2, 13.7, "t = 216.88 s", 10843)):
                strip = np.full((h, w, 3), 90, np.uint8)
                put_text(strip, status, (10.0, h - STATUS_MARGIN_PX), style.status_scale, (255, 255, 255), fit=True)
                top = np.flatnonzero((strip != 90).any(axis=(1, 2))).min()  # the backdrop's first row
                labels = azimuth_labels(camera, style)
                assert [t[:-1] for t, _ in labels] == ["0", "90", "180", "270"]
                for text, org in labels:
                    drawn = np.zeros((h, w, 3), np.uint8)
                    put_text(drawn, text, org, 0.8 * style.font_scale, (255, 255, 255), backdrop=False)
                    assert np.flatnonzero(drawn.any(axis=(1, 2))).max() < top, (text, status)
