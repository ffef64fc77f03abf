"""Meshes of the sensor for the 3D view (trimesh), in the camera frame, metres.

With the projection of eq. (3) the mirror is ``z = a_p/2 - r^2/(2 a_p)`` (focus at the origin,
vertex towards +Z, where the orthographic camera looks down the axis), cut at the rim radius
``camera.rim_radius``. The camera body is a cylinder on the +Z axis.

A unified camera built from a hyperbolic mirror (``UnifiedCamera.hyperbolic(d, p)``, ``mirror``
set) draws that mirror: the sheet of the hyperboloid of foci 0 (the single viewpoint) and
(0, 0, d) (the pinhole, looking down -Z at it) around the focus at the origin, in polar form
``rho(t) = 2p/(1 + e cos t)`` (t the angle from +Z, e = (1 + sqrt(1 - xi^2))/xi the
eccentricity, 2p the semi-latus rectum; e = 1 is the paraboloid above), cut at the rim
t = ``field_deg`` (below the asymptote ``mirror_limit_deg``). A unified camera without mirror
parameters (a fisheye or a calibrated camera) draws a generic lens: a spherical front element of
radius :data:`LENS_RADIUS` over its field and a barrel behind it.
"""

from __future__ import annotations

import math

import numpy as np
import trimesh

from ..core.camera import ParaCatadioptricCamera
from ..core.kernels import FloatArray
from ..core.scene import Scene
from ..core.unified import CentralCamera, UnifiedCamera

#: Radius [m] of the generic lens drawn for a unified camera without mirror parameters.
LENS_RADIUS = 0.025


def _eccentricity(xi: float) -> float:
    """e of the mirror of parameter xi: ``xi = 2 e/(1 + e^2)``, e >= 1."""
    return (1.0 + math.sqrt(max(0.0, 1.0 - xi * xi))) / xi


def sensor_scale(camera: CentralCamera) -> float:
    """A length [m] of the sensor for the 3D view (axes, body): the paper's a_p; a hyperbolic
    mirror's focal distance to its vertex, 2p/(1 + e), times 2; a plain lens :data:`LENS_RADIUS` times 2."""
    if isinstance(camera, UnifiedCamera):
        if camera.mirror is None:
            return 2.0 * LENS_RADIUS
        return 4.0 * camera.mirror[1] / (1.0 + _eccentricity(camera.xi))
    return camera.a_p


def mirror_points(camera: CentralCamera, rays: FloatArray) -> FloatArray:
    """The points of the mirror (or lens) surface along unit rays (..., 3) from the focus [m]:
    ``a_p d/(1 + d_z)`` (the paraboloid), ``2p d/(1 + e d_z)`` (a hyperbolic mirror), ``R d`` (the lens)."""
    rays = np.asarray(rays, dtype=float)
    if isinstance(camera, UnifiedCamera):
        if camera.mirror is None:
            return LENS_RADIUS * rays
        return 2.0 * camera.mirror[1] * rays / (1.0 + _eccentricity(camera.xi) * rays[..., 2:3])
    return camera.a_p * rays / (1.0 + rays[..., 2:3])


def mirror_profile(camera: CentralCamera, samples: int = 48) -> np.ndarray:
    """(radius, z) points of the mirror's profile from the vertex to the rim, (samples, 2) [m]."""
    if isinstance(camera, UnifiedCamera):
        t = np.linspace(0.0, math.radians(camera.field_deg), samples)
        p = mirror_points(camera, np.stack([np.sin(t), np.zeros_like(t), np.cos(t)], axis=-1))
        return np.column_stack([p[:, 0], p[:, 2]])
    a = camera.a_p
    r = np.linspace(0.0, camera.rim_radius, samples)
    return np.column_stack([r, a / 2.0 - r * r / (2.0 * a)])


def mirror_mesh(camera: CentralCamera, sections: int = 64) -> trimesh.Trimesh:
    """The mirror surface (both sides visible; a lens' front element) with a thin rim ring."""
    prof = mirror_profile(camera)
    surface = trimesh.creation.revolve(prof, sections=sections)
    lens = isinstance(camera, UnifiedCamera) and camera.mirror is None
    surface.visual.face_colors = (120, 150, 190, 200) if lens else (200, 205, 215, 255)
    rim, z_rim = float(np.max(prof[:, 0])), float(prof[-1, 1])
    scale = sensor_scale(camera)
    ring = trimesh.creation.annulus(
        r_min=rim,
        r_max=rim * 1.08,
        height=0.04 * scale,
        sections=sections,
        transform=trimesh.transformations.translation_matrix([0, 0, z_rim]),
    )
    ring.visual.face_colors = (60, 60, 70, 255)
    return trimesh.util.concatenate([surface, ring])


def camera_body_mesh(camera: CentralCamera) -> trimesh.Trimesh:
    """The camera that looks at the mirror: the paper's orthographic camera above it on the +Z
    axis; a hyperbolic mirror's pinhole camera at its second focus (0, 0, d); a lens' barrel behind it (-Z)."""
    if isinstance(camera, ParaCatadioptricCamera):
        a, z_lens, z_body = camera.a_p, 1.4 * camera.a_p, 2.5 * camera.a_p
    elif camera.mirror is not None:
        a = sensor_scale(camera)
        z_lens, z_body = camera.mirror[0] + 0.6 * a, camera.mirror[0] + 1.7 * a
    else:
        a = sensor_scale(camera)
        z_lens, z_body = -0.6 * a, -1.7 * a
    lens = trimesh.creation.cylinder(
        radius=0.35 * a,
        height=1.2 * a,
        sections=32,
        transform=trimesh.transformations.translation_matrix([0, 0, z_lens]),
    )
    body = trimesh.creation.box(
        extents=(1.1 * a, 1.1 * a, 1.0 * a), transform=trimesh.transformations.translation_matrix([0, 0, z_body])
    )
    lens.visual.face_colors = (40, 40, 45, 255)
    body.visual.face_colors = (70, 70, 80, 255)
    return trimesh.util.concatenate([lens, body])


#: Albedo steps the 3D view groups a scene's quads by (one mesh per grey level).
SCENE_GREY_LEVELS = 32


def scene_quad_meshes(scene: Scene) -> list[tuple[int, FloatArray, np.ndarray]]:
    """A scene's quads for the 3D view, world [m]: ``(grey 0-255, vertices (4 Q, 3), faces (2 Q, 3))``
    per albedo level (albedo rounded to 1/:data:`SCENE_GREY_LEVELS`), two triangles per quad
    (corners 0-1-2 and 0-2-3: a convex quad's corners go round it). Textures are not drawn."""
    groups: dict[int, list[FloatArray]] = {}
    for q in scene.quads:
        groups.setdefault(round(q.albedo * SCENE_GREY_LEVELS), []).append(q.corners)
    out = []
    for level, corners in sorted(groups.items()):
        vertices = np.concatenate(corners).astype(float)
        base = 4 * np.arange(len(corners))[:, None]
        faces = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]]).astype(np.int32)
        out.append((round(255 * level / SCENE_GREY_LEVELS), vertices, faces))
    return out
