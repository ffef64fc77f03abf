"""The image of a unified (xi) camera: arcs drawn where the model's conics are, clipped to the field,
with the field disc, horizon r = 1/xi and elevation rings of the model; conic centres; the mirror mesh."""

from __future__ import annotations

import numpy as np
import pytest
from test_render import LINES_ONLY  # lines only: nothing can cover or imitate a line pixel

from paraservo_viz import ParaCatadioptricCamera, Scenario, UnifiedCamera, simulate
from paraservo_viz.core.arcs import sample_visible_arc
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.imaging import make_sensor
from paraservo_viz.imaging.background import background
from paraservo_viz.imaging.curves import (
    conic_centres_px,
    conic_polylines,
    elevation_radius,
    field_radii,
    line_arc_polylines,
    normal_conic_centres_px,
)
from paraservo_viz.imaging.mesh import camera_body_mesh, mirror_mesh, mirror_points
from paraservo_viz.imaging.omni import render_image, render_scenario
from paraservo_viz.imaging.style import RenderStyle, line_colors

CAMERAS = {
    "xi0.3": UnifiedCamera(0.3),
    "xi0.8": UnifiedCamera(0.8, field_deg=100),
    "xi0.8-distorted": UnifiedCamera(0.8, field_deg=100, distortion=(-0.08, 0.01, 1e-3, -5e-4)),
    "hyperbolic": UnifiedCamera.hyperbolic(0.1, 0.025),
}


@pytest.fixture(scope="module")
def poses() -> list[np.ndarray]:
    paper = Scenario.paper()
    tr = simulate(paper.replace(camera=CAMERAS["xi0.8"], noise_px=0.0), steps=150)
    return [pose_to_matrix(paper.initial_pose), pose_to_matrix(tr.pose[60]), pose_to_matrix(paper.desired_pose)]


@pytest.mark.parametrize("name", list(CAMERAS))
def test_line_pixels_carry_their_colour_at_the_models_projection(name, poses):
    """The nearest pixel of each projected arc point (the band sampler + the camera's projection,
    distortion included) is the line's colour: the arcs are drawn on the model's conics."""
    cam, paper = CAMERAS[name], Scenario.paper()
    colors = line_colors(3).astype(int)
    checked = 0
    for cMo in poses:
        n, u = paper.lines.in_camera(cMo)
        img = render_image(cam, (n, u), style=LINES_ONLY)
        rays, mask = sample_visible_arc(cam, n, u, 80)
        uv = cam.project(rays)
        dense = cam.project(sample_visible_arc(cam, n, u, 3000)[0])
        for i in range(3):
            pts = uv[i][mask[i] & np.isfinite(uv[i]).all(-1)]
            pts = pts[np.all((pts >= 2) & (pts < 798), axis=-1)]  # in the image
            others = np.concatenate([dense[j] for j in range(3) if j != i])
            far = np.min(np.linalg.norm(pts[:, None] - others[None], axis=-1), axis=1) > 4.0
            pts = pts[far]
            x, y = np.rint(pts).astype(int).T
            got = img[y, x].astype(int)
            assert np.abs(got - colors[i]).max() <= 6, (name, i, got[:3])
            checked += len(pts)
    assert checked > 200


@pytest.mark.parametrize("xi", [0.3, 0.8])
def test_full_conics_lie_on_omega(xi, poses):
    """Every vertex of the drawn full conic satisfies (m, 1)^T Omega (m, 1) = 0 (normalised units)."""
    cam, paper = UnifiedCamera(xi), Scenario.paper()
    for cMo in poses:
        n, _ = paper.lines.in_camera(cMo)
        W = cam.line_conic(n)
        for i, runs in enumerate(conic_polylines(cam, n)):
            assert runs
            m = cam.pixel_to_metric(np.concatenate(runs))
            mh = np.concatenate([m, np.ones((len(m), 1))], 1)
            res = np.einsum("pi,ij,pj->p", mh, W[i], mh)
            assert np.abs(res).max() < 1e-9 * max(1.0, np.abs(mh).max() ** 2), (xi, i)


@pytest.mark.parametrize("name", ["xi0.3", "hyperbolic", "xi0.8-distorted"])
def test_arcs_are_clipped_to_the_field(name, poses):
    """No drawn vertex of a line's arc lifts to a direction outside [blind_deg, field_deg]."""
    cam, paper = CAMERAS[name], Scenario.paper()
    lo, hi = cam.dz_band
    for cMo in poses:
        n, u = paper.lines.in_camera(cMo)
        for runs in line_arc_polylines(cam, n, u):
            for p in runs:
                dz = cam.lift(p)[:, 2]
                assert np.all((dz >= lo - 1e-6) & (dz <= hi + 1e-6)), (name, dz.min(), dz.max())


def test_field_disc_horizon_and_elevation_rings_of_the_model():
    cam = UnifiedCamera(0.8, field_deg=85, blind_deg=15)
    rim, blind, horizon = field_radii(cam)
    t = np.radians([85.0, 15.0])
    assert np.allclose([rim, blind], np.sin(t) / (np.cos(t) + 0.8)) and horizon == 1 / 0.8
    assert elevation_radius(cam, 0.0) == pytest.approx(1 / 0.8)
    assert elevation_radius(cam, np.radians(30)) == pytest.approx(np.cos(np.radians(30)) / (0.5 + 0.8))
    # the paper's camera and its unified twin give the same radii in their own units
    para = ParaCatadioptricCamera()
    twin = UnifiedCamera.from_paracatadioptric(para)
    assert np.allclose(np.array(field_radii(para)) / para.a_p, field_radii(twin))
    # the background: the usable disc up to the rim, dark outside it, dark blind centre
    bg = background(cam, RenderStyle()).astype(int)
    c = cam.K[:2, 2]
    f = cam.K[0, 0]
    inside, outside = c + [0.0, 0.9 * rim * f], c + [0.0, 1.05 * rim * f]
    x = np.rint([inside[0], outside[0], c[0]]).astype(int)
    y = np.rint([inside[1], outside[1], c[1] + 0.5 * blind * f]).astype(int)
    px = bg[y, x].sum(-1)
    assert px[0] > px[1] + 40 and px[0] > px[2] + 40
    assert field_radii(UnifiedCamera(0.0))[2] == np.inf  # a pinhole has no horizon circle: not drawn
    background(UnifiedCamera(0.0), RenderStyle())


def test_conic_centres_are_the_conics_own_centres():
    rng = np.random.default_rng(3)
    n = rng.normal(size=(50, 3))
    # xi = 1: the circle's centre (n_x, n_y)/n_z, as the paper's a_p (n_x, n_y)/n_z with a_p = 1
    cam1 = UnifiedCamera(1.0)
    assert np.allclose(normal_conic_centres_px(cam1, n), cam1.metric_to_pixel(n[:, :2] / n[:, 2:]), atol=1e-9)
    cam = UnifiedCamera(0.6)
    c = cam.pixel_to_metric(normal_conic_centres_px(cam, n))
    W = cam.line_conic(n)
    ok = np.isfinite(c).all(-1)
    assert ok.sum() > 40
    # the gradient of the conic vanishes at its centre: A c + b = 0
    grad = np.einsum("nij,nj->ni", W[ok, :2, :2], c[ok]) + W[ok, :2, 2]
    assert np.abs(grad).max() < 1e-9 * np.abs(W[ok]).max()
    assert np.allclose(conic_centres_px(cam, n[:, :2] / n[:, 2:]), normal_conic_centres_px(cam, n), equal_nan=True)
    # a straight line (xi = 0) has no centre: no marker
    assert np.isnan(normal_conic_centres_px(UnifiedCamera(0.0), n)).all()


def test_full_overlay_render_of_a_unified_scenario():
    sc = Scenario.paper().replace(camera=CAMERAS["hyperbolic"])
    tr = simulate(sc, steps=40)
    from paraservo_viz.imaging.style import FIGURE_STYLE

    meas = make_sensor(sc).measure(*sc.lines.in_camera(pose_to_matrix(tr.final_pose)), 1.0, np.random.default_rng(0))
    img = render_scenario(sc, pose_to_matrix(tr.final_pose), trajectory=tr, measurement=meas, style=FIGURE_STYLE)
    assert img.shape == (800, 800, 3) and img.std() > 10


@pytest.mark.parametrize("name", ["xi0.3", "hyperbolic"])
def test_mirror_mesh_of_the_camera(name):
    cam = CAMERAS[name]
    mesh = mirror_mesh(cam)
    assert len(mesh.vertices) > 100 and np.isfinite(mesh.vertices).all()
    assert len(camera_body_mesh(cam).vertices) > 8
    if cam.mirror is not None:  # a hyperboloid sheet with its focus at the origin: the rays reflect to (0, 0, d)
        d, p = cam.mirror
        rays = np.array([[np.sin(t), 0.0, np.cos(t)] for t in np.radians([0, 30, 60, 90])])
        P = mirror_points(cam, rays)
        # |P - F'| - |P| = const = 2a for a hyperbola with foci 0 and F' = (0, 0, d)
        diff = np.linalg.norm(P - [0, 0, d], axis=1) - np.linalg.norm(P, axis=1)
        assert np.allclose(diff, diff[0], atol=1e-12) and diff[0] > 0
        # its rim at the field limit
        rim = mirror_points(cam, np.array([[np.sin(np.radians(cam.field_deg)), 0, np.cos(np.radians(cam.field_deg))]]))
        r_mesh = np.hypot(mesh.vertices[:, 0], mesh.vertices[:, 1]).max()
        assert r_mesh >= np.hypot(*rim[0, :2]) * 0.999


def test_print_figure_of_a_unified_scenario():
    from paraservo_viz.imaging.omni_figure import omni_figure

    sc = Scenario.paper().replace(camera=CAMERAS["hyperbolic"])
    tr = simulate(sc, steps=30)
    fig = omni_figure(sc, pose_to_matrix(tr.final_pose), trajectory=tr)
    assert "hyperbolic image" in fig.axes[0].get_title(loc="left")
