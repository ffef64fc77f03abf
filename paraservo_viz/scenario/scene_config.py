"""The scenario's ``"scene"`` key (format version 2): the textured quads a camera image shows.

``{"quads": [{"corners": [P1, P2, P3, P4], "albedo": 0.7, "texture": "uniform" | "checker" |
"noise" | "wood" | PATH, "texture_scale": 0.1}], "background": 0.5}`` or ``"auto"``.

* ``corners``: world [m], a planar convex quadrilateral, corners in order around it;
* ``albedo`` 0..1 (the grey of the surface under a uniform texture);
* ``texture``: a procedural texture (seeded, deterministic: :mod:`paraservo_viz.imaging.textures`)
  or an image file (PNG, JPEG, ...: a regular file of at most :data:`MAX_TEXTURE_BYTES`, relative to
  the scenario file's folder, decoded by OpenCV when the image is rendered; a scenario that did not
  come from a file, e.g. a browser upload, may not name one);
* ``texture_scale`` [m]: the side of one texture tile on the quad (1e-4..1e3);
* ``background`` 0..1: the grey of rays that meet no quad.

``"auto"`` (and a scenario without the key, when a camera image is asked for) builds, for every
line of the scenario, a dark strip :data:`AUTO_STRIP_PX` px wide in the camera image (its width
[m] ``AUTO_STRIP_PX / (px per m)`` at the line's point nearest the camera at the initial pose, in
[:data:`AUTO_STRIP_RANGE_M`]; :data:`AUTO_STRIP_M` where that point has no image) with one long
edge on the line, between two light textured bands :data:`AUTO_BAND_M` wide, all in the plane
through the line that faces the camera (:func:`auto_scene`): each line is a contrast edge.
A line that lies on no edge of the scene is reported by :func:`scene_warnings` (no contrast along its image).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..core.kernels import FloatArray
from ..core.lines import Lines
from ..core.scene import TEXTURE_NAMES, Quad, Scene, lines_on_no_edge
from ..core.se3 import pose_to_matrix
from ..errors import ScenarioError
from ..inputs import LIMITS, describe, printable, read_input
from .imaging_config import imaging_from_json
from .validate import check_range, numbers

#: At most this many quads (a room, furniture, tape: a real scene needs tens).
MAX_QUADS = 1000
#: Texture image files larger than this are refused unread.
MAX_TEXTURE_BYTES = LIMITS["texture"][0]
SCENE_KEYS = ("quads", "background")
QUAD_KEYS = ("corners", "albedo", "texture", "texture_scale")
TEXTURE_SCALE_RANGE = (1e-4, 1e3)
#: The ``"auto"`` scene: strip width, band width on each side [m], albedos and the length [m] of
#: the strip of an infinite line (centred on the line's point nearest the cameras).
AUTO_STRIP_M = 0.04
#: The auto strip's width in the image [px] (at the line's point nearest the initial camera) and
#: the range [m] its width is kept in: a few px, so that its far edge is apart from the line's.
AUTO_STRIP_PX = 6.0
AUTO_STRIP_RANGE_M = (0.005, 0.5)
AUTO_BAND_M = 0.3
AUTO_STRIP_ALBEDO = 0.15
AUTO_BAND_ALBEDO = 0.75
AUTO_LENGTH_M = 10.0
AUTO_TEXTURE_SCALE_M = 0.5
AUTO = "auto"


def scene_from_json(raw: Any, version: Any, base_dir: Path | None) -> Scene | str:
    """The ``scene`` value of a scenario file: :data:`AUTO` or a :class:`~paraservo_viz.core.scene.Scene`.
    ``base_dir``: the scenario file's folder (None: no texture file may be named)."""
    if version != 2:
        raise ScenarioError("scene", 'needs format version 2 ("version": 2)')
    if raw == AUTO:
        return AUTO
    if not isinstance(raw, dict):
        raise ScenarioError("scene", f'must be "auto" or an object with quads, got {_kind(raw)}')
    _check_keys(raw, "scene", SCENE_KEYS)
    quads = raw.get("quads")
    if not isinstance(quads, list) or not quads:
        raise ScenarioError("scene.quads", f"must be a non-empty array of quads, got {_kind(quads)}")
    if len(quads) > MAX_QUADS:
        raise ScenarioError("scene.quads", f"at most {MAX_QUADS} quads, got {len(quads)}")
    background = _unit(raw.get("background", 0.5), "scene.background")
    return Scene(tuple(_quad(q, f"scene.quads[{i}]", base_dir) for i, q in enumerate(quads)), background)


def _kind(v: Any) -> str:
    """A value for a message: numbers and short JSON as they are, a string only as its type and length."""
    return describe(v)


def _check_keys(d: dict, where: str, keys: tuple[str, ...]) -> None:
    for k in d:
        if k not in keys and not str(k).startswith("_") and k != "description":
            raise ScenarioError(f"{where}.{printable(str(k))}", f"unknown key (expected one of: {', '.join(keys)})")


def _unit(v: Any, where: str) -> float:
    value = float(numbers(v, where, ()))
    check_range(value, where, 0.0, 1.0)
    return value


def _quad(raw: Any, where: str, base_dir: Path | None) -> Quad:
    if not isinstance(raw, dict):
        raise ScenarioError(where, f"must be an object with corners, got {_kind(raw)}")
    _check_keys(raw, where, QUAD_KEYS)
    if "corners" not in raw:
        raise ScenarioError(f"{where}.corners", "missing required key")
    corners = numbers(raw["corners"], f"{where}.corners", (4, 3))
    scale = float(numbers(raw.get("texture_scale", 0.1), f"{where}.texture_scale", ()))
    check_range(scale, f"{where}.texture_scale", *TEXTURE_SCALE_RANGE, unit="m")
    texture = raw.get("texture", "uniform")
    if not isinstance(texture, str) or not texture:
        raise ScenarioError(
            f"{where}.texture", f"must be {', '.join(TEXTURE_NAMES)} or an image file, got {_kind(texture)}"
        )
    path = None if texture in TEXTURE_NAMES else texture_file(texture, f"{where}.texture", base_dir)
    return Quad(corners, _unit(raw.get("albedo", 0.7), f"{where}.albedo"), texture, scale, where, path)


def texture_file(texture: str, where: str, base_dir: Path | None) -> str:
    """The path a texture names, checked to be a regular file of at most :data:`MAX_TEXTURE_BYTES`
    (read once through the bounded reader; decoded when rendered). Messages never quote the path."""
    if base_dir is None:
        raise ScenarioError(
            where, "a texture image file needs a scenario file (an uploaded scenario may not name a file)"
        )
    p = Path(texture).expanduser()
    p = p if p.is_absolute() else base_dir / p
    if not read_input(p, "texture", where):
        raise ScenarioError(where, "the texture image file is empty")
    return str(p.resolve())


def scene_to_json(scene: Scene | str) -> Any:
    """The ``scene`` value to save: ``"auto"`` or the quads (file textures by their absolute path)."""
    if isinstance(scene, str) or scene.auto:
        return AUTO
    return {
        "quads": [
            {
                "corners": q.corners.tolist(),
                "albedo": q.albedo,
                "texture": q.texture_path or q.texture,
                "texture_scale": q.texture_scale,
            }
            for q in scene.quads
        ],
        "background": scene.background,
    }


def camera_centres(scenario: Any) -> FloatArray:
    """(2, 3) world positions [m] of the camera at the initial and desired poses: ``-R^T t``."""
    out = []
    for pose in (scenario.initial_pose, scenario.desired_pose):
        M = pose_to_matrix(pose)
        out.append(-M[:3, :3].T @ M[:3, 3])
    return np.array(out)


def strip_width_m(camera: Any, cMo: FloatArray, A: FloatArray, B: FloatArray, w: FloatArray) -> float:
    """Width [m] of an auto strip across direction ``w`` (world, unit) that is :data:`AUTO_STRIP_PX`
    px wide in ``camera``'s image at pose ``cMo``, at the point of segment AB (world [m]) nearest the
    camera: ``AUTO_STRIP_PX / |d uv / d x|`` (a 1 mm finite difference along w), clipped to
    :data:`AUTO_STRIP_RANGE_M`; :data:`AUTO_STRIP_M` when that point has no image."""
    R, t = cMo[:3, :3], cMo[:3, 3]
    centre = -R.T @ t
    d = B - A
    s = float(np.clip((centre - A) @ d / max(float(d @ d), 1e-300), 0.0, 1.0))
    P = A + s * d
    eps = 1e-3
    uv = camera.project(np.array([R @ P + t, R @ (P + eps * w) + t]))
    scale = float(np.linalg.norm(uv[1] - uv[0])) / eps  # px per m
    if not np.isfinite(scale) or scale <= 0.0:
        return AUTO_STRIP_M
    return float(np.clip(AUTO_STRIP_PX / scale, *AUTO_STRIP_RANGE_M))


def auto_scene(
    lines: Lines, viewpoint: FloatArray, background: float = 0.35, camera: Any = None, cMo: FloatArray | None = None
) -> Scene:
    """For every line a dark strip with one long edge on the line, between two light textured bands,
    in the plane through the line whose normal points most toward ``viewpoint`` (world [m]); an
    infinite line's strip is :data:`AUTO_LENGTH_M` long, centred on its point nearest ``viewpoint``.
    The strip is :data:`AUTO_STRIP_M` wide, or with ``camera`` and ``cMo`` (a pose that sees the
    lines) :data:`AUTO_STRIP_PX` px wide in that camera's image (:func:`strip_width_m`)."""
    quads: list[Quad] = []
    for i, (n, u) in enumerate(zip(lines.n, lines.u)):
        if lines.segments is not None and lines.finite[i]:
            A, B = lines.segments[i]
        else:
            P0 = np.cross(u, n)  # the point of the line nearest the origin
            Pc = P0 + ((viewpoint - P0) @ u) * u
            A, B = Pc - 0.5 * AUTO_LENGTH_M * u, Pc + 0.5 * AUTO_LENGTH_M * u
        v = viewpoint - 0.5 * (A + B)
        m = v - (v @ u) * u
        if np.linalg.norm(m) < 1e-9:  # the viewpoint on the line: any plane through it
            m = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
        w = np.cross(m / np.linalg.norm(m), u)
        strip = AUTO_STRIP_M if camera is None or cMo is None else strip_width_m(camera, cMo, A, B, w)
        where = f"scene (auto, line {i + 1})"
        for lo, hi, albedo in (
            (-AUTO_BAND_M, 0.0, AUTO_BAND_ALBEDO),
            (0.0, strip, AUTO_STRIP_ALBEDO),
            (strip, strip + AUTO_BAND_M, AUTO_BAND_ALBEDO),
        ):
            corners = np.array([A + lo * w, B + lo * w, B + hi * w, A + hi * w])
            quads.append(Quad(corners, albedo, "noise", AUTO_TEXTURE_SCALE_M, where))
    return Scene(tuple(quads), background, auto=True)


def scene_of(scenario: Any) -> Scene:
    """The scene a camera image of ``scenario`` shows: its ``scene`` key, or the auto scene."""
    scene = getattr(scenario, "scene", None)
    if isinstance(scene, Scene):
        return scene
    camera = getattr(scenario, "camera", None)
    cMo = pose_to_matrix(scenario.initial_pose)
    return auto_scene(scenario.lines, camera_centres(scenario).mean(axis=0), camera=camera, cMo=cMo)


def scene_warnings(scenario: Any) -> list[str]:
    """One line for each scenario line that lies on no edge of its scene (no contrast along its image)."""
    return [
        f"line {i + 1}: lies on no edge of the scene: no contrast along its image (a tracker cannot follow it)"
        for i in lines_on_no_edge(scene_of(scenario), scenario.lines.n, scenario.lines.u)
    ]


def with_image_keys(d: dict[str, Any], scene: Scene | str | None, imaging: Any) -> dict[str, Any]:
    """A scenario's JSON object ``d`` with its ``scene`` and ``imaging`` keys (format version 2) when set."""
    if scene is None and imaging is None:
        return d
    d = {**d, "version": 2}
    if scene is not None:
        d["scene"] = scene_to_json(scene)
    if imaging is not None:
        d["imaging"] = imaging.to_dict()
    return d


def image_keys_from_json(top: dict[str, Any], version: Any, base_dir: Path | None) -> dict[str, Any]:
    """The Scenario fields ``scene`` and ``imaging`` of a scenario file's top-level object ``top``."""
    return {
        "scene": scene_from_json(top["scene"], version, base_dir) if "scene" in top else None,
        "imaging": imaging_from_json(top["imaging"], version) if "imaging" in top else None,
    }
