"""The camera-image renderer (issue 21): against per-pixel ray casting, edges on the model's conics,
every central camera model."""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest

from paraservo_viz import Scenario
from paraservo_viz.core.camera import ParaCatadioptricCamera
from paraservo_viz.core.features import conic_to_pixel, line_conic
from paraservo_viz.core.scene import Quad, Scene
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.core.unified import UnifiedCamera
from paraservo_viz.errors import ScenarioError
from paraservo_viz.imaging.camera_image import UNSEEN, CameraRenderer
from paraservo_viz.imaging.camera_rays import ray_table
from paraservo_viz.imaging.quad_hits import QuadFrame
from paraservo_viz.scenario.imaging_config import IDEAL
from paraservo_viz.scenario.scene_config import camera_centres

SMALL = 72


def small_cameras() -> dict[str, object]:
    """Every central camera model at SMALL x SMALL px (unit circle / horizon at 30 px)."""
    c = (SMALL - 1) / 2.0
    K1 = [[30.0, 0.0, c], [0.0, 30.0, c], [0.0, 0.0, 1.0]]
    Kp = [[30.0 / 0.05, 0.0, c], [0.0, 30.0 / 0.05, c], [0.0, 0.0, 1.0]]
    size = (SMALL, SMALL)
    return {
        "paracatadioptric": ParaCatadioptricCamera(p=0.025, K=Kp, image_size=size),
        "unified xi 0.5": UnifiedCamera(0.5, K=K1, image_size=size),
        "hyperbolic": UnifiedCamera.hyperbolic(0.1, 0.025, K=K1, image_size=size),
        "unified xi 0.8 distorted": UnifiedCamera(0.8, K=K1, image_size=size, distortion=(-0.08, 0.01, 0.002, -0.001)),
        "fisheye xi 1.5": UnifiedCamera(1.5, K=K1, image_size=size),
    }


def make_scene(textured: bool = True) -> Scene:
    """Overlapping and intersecting quads in front of a camera at the origin (cMo = I), one across
    the field's edge, textured (or all uniform), with background between them."""

    def quad(corners, albedo, texture="uniform", scale=0.1):
        return Quad(np.array(corners, dtype=float), albedo, texture if textured else "uniform", scale)

    return Scene(
        (
            quad([[-1.5, -1.5, 1.0], [1.5, -1.5, 1.0], [1.5, 0.2, 1.0], [-1.5, 0.2, 1.0]], 0.8, "checker", 0.25),
            quad([[-0.6, -0.3, 0.6], [0.4, -0.3, 1.4], [0.4, 0.6, 1.4], [-0.6, 0.6, 0.6]], 0.3),  # cuts the first
            quad([[0.1, 0.1, 0.51], [0.5, 0.15, 0.515], [0.45, 0.5, 0.55], [0.05, 0.4, 0.54]], 0.55, "noise", 0.2),
            quad([[-2.0, 0.5, -0.3], [2.0, 0.5, -0.3], [2.0, 0.5, 1.5], [-2.0, 0.5, 1.5]], 0.95),  # past the rim
            quad([[0.6, -0.8, 0.2], [1.2, -0.8, 0.2], [1.2, -0.2, 0.9], [0.6, -0.2, 0.9]], 0.1, "wood", 0.3),
        ),
        background=0.45,
    )


def scenario_with(camera, scene) -> Scenario:
    paper = Scenario.paper()
    return paper.replace(camera=camera, scene=scene, imaging=IDEAL)


def reference(camera, scene: Scene, cMo: np.ndarray, s: int, renderer: CameraRenderer) -> np.ndarray:
    """Per-pixel ray casting, independent of the renderer's geometry: s x s exact lifts per pixel,
    every ray against every quad's plane through three corners, inside by two triangles'
    barycentric coordinates; the nearest hit shaded by the renderer's ``shade``."""
    W, H = camera.image_size
    off = (np.arange(s) + 0.5) / s - 0.5
    ys, xs = np.mgrid[0:H, 0:W].astype(float)
    ox, oy = np.meshgrid(off, off)
    uv = np.stack([xs[..., None] + ox.reshape(-1), ys[..., None] + oy.reshape(-1)], axis=-1).reshape(-1, 2)
    with np.errstate(invalid="ignore"):
        d = camera.lift(uv)
        seen = camera.ray_visible(d) & np.all(np.isfinite(d), axis=-1)
    d = np.nan_to_num(d)
    R, t = cMo[:3, :3], cMo[:3, 3]
    best = np.full(len(d), np.inf)
    ids = np.full(len(d), -1)
    for q, quad in enumerate(scene.quads):
        V = quad.corners @ R.T + t
        nrm = np.cross(V[1] - V[0], V[2] - V[0])
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = (nrm @ V[0]) / (d @ nrm)
            X = lam[:, None] * d
        inside = np.zeros(len(d), dtype=bool)
        for a, b, c in ((0, 1, 2), (0, 2, 3)):  # barycentric coordinates in each triangle
            v0, v1 = V[b] - V[a], V[c] - V[a]
            v2 = X - V[a]
            d00, d01, d11 = v0 @ v0, v0 @ v1, v1 @ v1
            d20, d21 = v2 @ v0, v2 @ v1
            den = d00 * d11 - d01 * d01
            with np.errstate(invalid="ignore"):
                bv, bw = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
                inside |= (bv >= 0) & (bw >= 0) & (bv + bw <= 1)
        hit = inside & (lam > 0) & (lam < best)
        best[hit], ids[hit] = lam[hit], q
    ids[~seen] = UNSEEN
    frame = QuadFrame.at(scene.arrays(), cMo)
    spread = np.repeat(ray_table(camera).spread_image.reshape(-1) / s, s * s)
    rad = renderer.shade(frame, ids, np.ascontiguousarray(d.T, dtype=np.float32), spread)
    return rad.reshape(H, W, s * s).mean(axis=-1)


@pytest.mark.parametrize("textured", [False, True], ids=["uniform", "textured"])
@pytest.mark.parametrize("name", list(small_cameras()))
def test_renderer_matches_per_pixel_ray_casting(name: str, textured: bool) -> None:
    """1 sample: the same pixels (the same first hit); 4 x 4 samples: the renderer supersamples only
    where the surface changes, the reference everywhere: uniform surfaces agree to 1/16 of a step at
    the rarest pixels; textures (mip-filtered to the sample's footprint) to a few grey levels."""
    camera = small_cameras()[name]
    scene = make_scene(textured)
    r = CameraRenderer(scenario_with(camera, scene), imaging=IDEAL)
    for cMo in (np.eye(4), pose_to_matrix([0.05, -0.1, 0.05, 0.2, -0.1, 0.3])):
        one = r.render_ideal(cMo, supersample=1)
        ref1 = reference(camera, scene, cMo, 1, r)
        same = np.abs(one - ref1) < 1e-5
        assert same.mean() > 0.999, f"{name}: {np.count_nonzero(~same)} pixels differ at 1 sample"
        four = r.render_ideal(cMo, supersample=4)
        ref4 = reference(camera, scene, cMo, 4, r)
        err = np.abs(four - ref4)
        tol = (6e-3, 0.13, 0.2) if textured else (5e-4, 1e-3, 0.07)
        assert err.mean() < tol[0] and np.quantile(err, 0.995) < tol[1] and err.max() < tol[2], (
            name,
            err.mean(),
            np.quantile(err, 0.995),
            err.max(),
        )
        seen = ray_table(camera).seen
        assert np.all(one[~seen] == 0)  # rim and blind centre black
        assert len(np.unique(np.round(one[seen], 3))) >= (9 if textured else 6)  # every quad, the background


def test_unseen_and_no_quad_ids() -> None:
    camera = small_cameras()["paracatadioptric"]
    r = CameraRenderer(scenario_with(camera, make_scene()), imaging=IDEAL)
    ids = r.first_hit_ids(np.eye(4))
    seen = ray_table(camera).seen
    assert np.all(ids[~seen] == UNSEEN) and np.all(ids[seen] >= -1)
    assert set(np.unique(ids[seen])) == {-1, 0, 1, 2, 3, 4}


# ---- edges on the model's line images ---------------------------------------------------------------
DARK, LIGHT = 0.2, 0.8


def edge_scene(scenario: Scenario, width: float = 0.3) -> Scene:
    """For every line a dark quad on one side and a light one on the other, uniform, in the plane
    through the line that faces the cameras: each line is a step edge of the ideal image."""
    view = camera_centres(scenario).mean(axis=0)
    quads = []
    for n, u in zip(scenario.lines.n, scenario.lines.u):
        P0 = np.cross(u, n)
        Pc = P0 + ((view - P0) @ u) * u
        A, B = Pc - 4.0 * u, Pc + 4.0 * u
        v = view - Pc
        m = v - (v @ u) * u
        w = np.cross(m / np.linalg.norm(m), u)
        quads.append(Quad(np.array([A, B, B + width * w, A + width * w]), DARK))
        quads.append(Quad(np.array([A - width * w, B - width * w, B, A]), LIGHT))
    return Scene(tuple(quads), background=0.5)


def edge_offsets(img: np.ndarray, scenario: Scenario, cMo: np.ndarray, ids: np.ndarray) -> list[np.ndarray]:
    """Per line: the signed distances [px] from the model's image of the line (camera.project of its
    points, normal by finite differences) to the 50 % crossing of the ideal image along that normal,
    where the profile is a clean step (both plateaus within 0.02 of DARK and LIGHT) between the
    line's own two quads (``ids``: the first-hit map; elsewhere another line's quad hides it)."""
    camera = scenario.camera
    R, t = cMo[:3, :3], cMo[:3, 3]
    view = camera_centres(scenario).mean(axis=0)
    out = []
    H, W = ids.shape
    for i, (n, u) in enumerate(zip(scenario.lines.n, scenario.lines.u)):
        P0 = np.cross(u, n)
        Pc = P0 + ((view - P0) @ u) * u
        ts = np.linspace(-3.8, 3.8, 3000)
        P = (Pc + ts[:, None] * u) @ R.T + t
        du = 1e-4 * (R @ u)
        p, pa, pb = camera.project(P), camera.project(P - du), camera.project(P + du)
        tan = pb - pa
        nrm = np.stack([-tan[:, 1], tan[:, 0]], axis=-1) / np.linalg.norm(tan, axis=-1, keepdims=True)
        ok = np.all(np.isfinite(p), axis=-1) & np.all(np.isfinite(nrm), axis=-1) & camera.ray_visible(P)
        p, nrm = p[ok], nrm[ok]
        own = np.ones(len(p), dtype=bool)
        for o in np.linspace(-3.0, 3.0, 13):
            x, y = np.rint(p + o * nrm).astype(int).T
            inside = (x >= 0) & (x < W) & (y >= 0) & (y < H)
            own &= inside
            own[inside] &= np.isin(ids[y[inside], x[inside]], (2 * i, 2 * i + 1))
        p, nrm = p[own], nrm[own]
        offs = np.linspace(-3.0, 3.0, 301)
        q = p[:, None, :] + offs[None, :, None] * nrm[:, None, :]
        prof = cv2.remap(
            img,
            q[..., 0].astype(np.float32),
            q[..., 1].astype(np.float32),
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=-1.0,
        )
        flip = prof[:, 0] > prof[:, -1]
        prof = np.where(flip[:, None], prof[:, ::-1], prof)
        clean = (np.abs(prof[:, :20] - DARK).max(axis=1) < 0.02) & (np.abs(prof[:, -20:] - LIGHT).max(axis=1) < 0.02)
        found = []
        for row, f in zip(prof[clean], flip[clean]):
            k = int(np.argmax(row >= 0.5 * (DARK + LIGHT)))
            x = offs[k - 1] + (0.5 * (DARK + LIGHT) - row[k - 1]) / (row[k] - row[k - 1]) * (offs[k] - offs[k - 1])
            found.append(-x if f else x)
        found = np.array(found)
        out.append((found, p[clean] + found[:, None] * nrm[clean]))
    return out


def edge_scenarios() -> dict[str, Scenario]:
    """The paper's scenario through each camera model, 400 x 400 px (horizon / unit circle at 150 px)."""
    paper = Scenario.paper()
    K1 = [[150.0, 0.0, 199.5], [0.0, 150.0, 199.5], [0.0, 0.0, 1.0]]
    Kp = [[150.0 / 0.05, 0.0, 199.5], [0.0, 150.0 / 0.05, 199.5], [0.0, 0.0, 1.0]]
    size = (400, 400)
    return {
        "paracatadioptric": paper.replace(camera=ParaCatadioptricCamera(K=Kp, image_size=size)),
        "hyperbolic": paper.replace(camera=UnifiedCamera.hyperbolic(0.1, 0.025, K=K1, image_size=size)),
        "unified xi 0.5": paper.replace(camera=UnifiedCamera(0.5, K=K1, image_size=size)),
        "distorted": paper.replace(
            camera=UnifiedCamera(0.8, K=K1, image_size=size, distortion=(-0.05, 0.01, 0.001, 0.0))
        ),
    }


@pytest.mark.parametrize("name", list(edge_scenarios()))
def test_edges_lie_on_the_model_line_images(name: str) -> None:
    """Ideal image, supersample 4: each line's edge is within 0.25 px of the model's image of the line
    (the 50 % crossing along the normal) at the initial and desired poses."""
    sc = edge_scenarios()[name]
    sc = sc.replace(scene=edge_scene(sc))
    r = CameraRenderer(sc, imaging=dataclasses.replace(IDEAL, supersample=4))
    for pose in (sc.initial_pose, sc.desired_pose):
        cMo = pose_to_matrix(pose)
        img = r.render_ideal(cMo)
        for i, (off, _) in enumerate(edge_offsets(img, sc, cMo, r.first_hit_ids(cMo))):
            assert len(off) > 100, (name, i, len(off))
            assert np.max(np.abs(off)) < 0.25, (name, i, np.max(np.abs(off)))
            assert abs(np.median(off)) < 0.05


def test_edges_lie_on_the_line_conic() -> None:
    """The 50 % crossing points of the paper camera's ideal image lie on the pixel conic of eq.
    (9)-(11) (core.features) to 0.25 px (first-order geometric distance f / |grad f|)."""
    sc = edge_scenarios()["paracatadioptric"]
    sc = sc.replace(scene=edge_scene(sc))
    r = CameraRenderer(sc, imaging=dataclasses.replace(IDEAL, supersample=4))
    cMo = pose_to_matrix(sc.initial_pose)
    img = r.render_ideal(cMo)
    n_c, _ = sc.lines.in_camera(cMo)
    for n, (_, px) in zip(n_c, edge_offsets(img, sc, cMo, r.first_hit_ids(cMo))):
        C = conic_to_pixel(line_conic(n, sc.camera.a_p), sc.camera.K)
        h = np.concatenate([px, np.ones((len(px), 1))], axis=1)
        f = np.einsum("ni,ij,nj->n", h, C, h)
        g = np.linalg.norm(2.0 * (h @ C)[:, :2], axis=-1)
        assert len(px) > 100 and np.max(np.abs(f) / g) < 0.25


def test_every_scenario_line_is_on_an_auto_scene_edge_and_warnings_name_the_others() -> None:
    sc = Scenario.paper()
    r = CameraRenderer(sc)
    assert r.warnings == [] and len(r.scene.quads) == 9
    off = sc.replace(scene=Scene((Quad(np.array([[-5, -5, 0.5], [5, -5, 0.5], [5, 5, 0.5], [-5, 5, 0.5]]), 0.5),)))
    assert len(CameraRenderer(off).warnings) == 3


def test_images_over_the_pixel_limit_are_refused_before_any_work() -> None:
    big = Scenario.paper().replace(camera=ParaCatadioptricCamera(image_size=(4096, 4096)))
    with pytest.raises(ScenarioError, match=r"camera.image_size: 4096x4096 px: .* at most 4194304 pixels"):
        CameraRenderer(big)
