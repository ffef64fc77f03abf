"""Meshes of the sensor for the 3D view (trimesh), in the camera frame, metres.

With the projection of eq. (3) the mirror is ``z = a_p/2 - r^2/(2 a_p)`` (focus at the origin,
vertex towards +Z, where the orthographic camera looks down the axis), cut at the rim radius
``camera.rim_radius``. The camera body is a cylinder on the +Z axis.
"""

from __future__ import annotations

import numpy as np
import trimesh

from ..core.camera import ParaCatadioptricCamera


def mirror_profile(camera: ParaCatadioptricCamera, samples: int = 48) -> np.ndarray:
    """(radius, z) points of the mirror's profile from the vertex to the rim, (samples, 2) [m]."""
    a = camera.a_p
    r = np.linspace(0.0, camera.rim_radius, samples)
    return np.column_stack([r, a / 2.0 - r * r / (2.0 * a)])


def mirror_mesh(camera: ParaCatadioptricCamera, sections: int = 64) -> trimesh.Trimesh:
    """The parabolic mirror surface (both sides visible) with a thin rim ring."""
    prof = mirror_profile(camera)
    surface = trimesh.creation.revolve(prof, sections=sections)
    surface.visual.face_colors = (200, 205, 215, 255)
    z_rim = float(prof[-1, 1])
    ring = trimesh.creation.annulus(
        r_min=camera.rim_radius,
        r_max=camera.rim_radius * 1.08,
        height=0.04 * camera.a_p,
        sections=sections,
        transform=trimesh.transformations.translation_matrix([0, 0, z_rim]),
    )
    ring.visual.face_colors = (60, 60, 70, 255)
    return trimesh.util.concatenate([surface, ring])


def camera_body_mesh(camera: ParaCatadioptricCamera) -> trimesh.Trimesh:
    """The orthographic camera above the mirror: a lens barrel and a body on the +Z axis."""
    a = camera.a_p
    lens = trimesh.creation.cylinder(
        radius=0.35 * a,
        height=1.2 * a,
        sections=32,
        transform=trimesh.transformations.translation_matrix([0, 0, 1.4 * a]),
    )
    body = trimesh.creation.box(
        extents=(1.1 * a, 1.1 * a, 1.0 * a), transform=trimesh.transformations.translation_matrix([0, 0, 2.5 * a])
    )
    lens.visual.face_colors = (40, 40, 45, 255)
    body.visual.face_colors = (70, 70, 80, 255)
    return trimesh.util.concatenate([lens, body])
