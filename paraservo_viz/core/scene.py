"""A scene of textured planar quads (issue 21): what a camera image is rendered from.

Each quad is a planar convex quadrilateral of world corners P1..P4 [m] with an albedo (0..1), a
texture (a name or an image file, resolved by the imaging layer) and a texture scale [m: the
side of one texture tile on the quad]. Geometry as planes + 2D bounds: the quad's plane
``m . X = h`` (m unit), in-plane axes e1, e2 (``e1 = (P2 - P1)/|P2 - P1|``, ``e2 = m x e1``) with
origin P1, and the corners' plane coordinates ``(a, b) = (e1 . (P - P1), e2 . (P - P1))``.

Pure numpy; refuses (ScenarioError, key path ``scene.quads[i]...``) corners that are not finite,
a quad that is not planar (a corner farther than :data:`PLANAR_TOLERANCE` relative to the quad's
size from the plane of the others) or not strictly convex (or degenerate).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ScenarioError
from .kernels import FloatArray

#: Texture names generated procedurally (any other string is an image file).
TEXTURE_NAMES: tuple[str, ...] = ("uniform", "checker", "noise", "wood")
#: A corner may be off the quad's plane by this fraction of the quad's diagonal (rounded input).
PLANAR_TOLERANCE = 1e-4
#: A scenario line lies on a quad's edge when both edge ends are within this distance [m] of it.
EDGE_TOLERANCE_M = 1e-4


@dataclass(frozen=True, eq=False)
class Quad:
    """One planar convex quad: ``corners`` (4, 3) world [m], ``albedo`` 0..1, ``texture`` (a name
    of :data:`TEXTURE_NAMES` or an image file path as given), ``texture_scale`` [m]. ``where`` is
    the key path used in messages (``scene.quads[i]``)."""

    corners: FloatArray
    albedo: float = 0.7
    texture: str = "uniform"
    texture_scale: float = 0.1
    where: str = "scene.quads[0]"
    #: the image file a texture path names (resolved from the scenario's folder), else None
    texture_path: str | None = None
    normal: FloatArray = field(init=False, repr=False)
    e1: FloatArray = field(init=False, repr=False)
    e2: FloatArray = field(init=False, repr=False)
    plane_xy: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        c = np.array(self.corners, dtype=float)
        if c.shape != (4, 3) or not np.all(np.isfinite(c)):
            raise ScenarioError(f"{self.where}.corners", "must be 4 finite corners [x, y, z] [m]")
        if float(np.max(np.abs(c))) > 1e3:
            raise ScenarioError(f"{self.where}.corners", "a corner is over 1 km from the origin")
        m = _newell_normal(c)
        size = float(np.max(np.linalg.norm(c[:, None] - c[None], axis=-1)))
        area2 = float(np.linalg.norm(m))
        if size <= 0 or area2 <= 1e-12 * size * size:
            raise ScenarioError(f"{self.where}.corners", "the quad has no area (corners coincide or are collinear)")
        m = m / area2
        off = (c - c.mean(axis=0)) @ m
        if float(np.max(np.abs(off))) > PLANAR_TOLERANCE * size:
            raise ScenarioError(
                f"{self.where}.corners",
                f"not planar: a corner is {float(np.max(np.abs(off))):.3g} m off the quad's plane",
            )
        c = c - off[:, None] * m  # onto the plane (within the tolerance)
        e1 = c[1] - c[0]
        e1 = e1 / np.linalg.norm(e1)
        e2 = np.cross(m, e1)
        xy = np.stack([(c - c[0]) @ e1, (c - c[0]) @ e2], axis=-1)
        edges = np.roll(xy, -1, axis=0) - xy
        turn = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
        if not (np.all(turn > 1e-9 * size * size) or np.all(turn < -1e-9 * size * size)):
            raise ScenarioError(f"{self.where}.corners", "not convex (or the corners are not in order around the quad)")
        for name, value in (("corners", c), ("normal", m), ("e1", e1), ("e2", e2), ("plane_xy", xy)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def offset(self) -> float:
        """h of the plane ``normal . X = h`` [m]."""
        return float(self.normal @ self.corners[0])


def _newell_normal(c: FloatArray) -> FloatArray:
    """Newell's normal of a polygon (twice its area times the unit normal when planar)."""
    nxt = np.roll(c, -1, axis=0)
    return np.array(
        [
            np.sum((c[:, 1] - nxt[:, 1]) * (c[:, 2] + nxt[:, 2])),
            np.sum((c[:, 2] - nxt[:, 2]) * (c[:, 0] + nxt[:, 0])),
            np.sum((c[:, 0] - nxt[:, 0]) * (c[:, 1] + nxt[:, 1])),
        ]
    )


@dataclass(frozen=True, eq=False)
class Scene:
    """Quads and the ``background`` grey (0..1) of rays that meet none. ``auto`` records that the
    scene was built from the scenario's lines (``"scene": "auto"``), so that it is saved as such."""

    quads: tuple[Quad, ...]
    background: float = 0.5
    auto: bool = False

    def arrays(self) -> dict[str, FloatArray]:
        """Stacked geometry: ``corners`` (Q, 4, 3), ``normal``, ``e1``, ``e2`` (Q, 3), ``origin`` (Q, 3)
        (P1), ``offset`` (Q,), ``plane_xy`` (Q, 4, 2)."""
        q = self.quads
        return {
            "corners": np.stack([x.corners for x in q]),
            "normal": np.stack([x.normal for x in q]),
            "e1": np.stack([x.e1 for x in q]),
            "e2": np.stack([x.e2 for x in q]),
            "origin": np.stack([x.corners[0] for x in q]),
            "offset": np.array([x.offset for x in q]),
            "plane_xy": np.stack([x.plane_xy for x in q]),
        }


def lines_on_no_edge(scene: Scene, n: FloatArray, u: FloatArray) -> list[int]:
    """Indices of the lines (Pluecker n, unit u, world frame) that lie on no quad edge: no edge has
    both ends within :data:`EDGE_TOLERANCE_M` of the line (distance of P to the line: ``|P x u - n|``).
    Such a line has no contrast along its image: a tracker cannot follow it."""
    corners = np.stack([q.corners for q in scene.quads])  # (Q, 4, 3)
    P = corners.reshape(-1, 3)
    d = np.linalg.norm(np.cross(P[None, :, :], u[:, None, :]) - n[:, None, :], axis=-1)  # (N, 4Q)
    near = (d <= EDGE_TOLERANCE_M).reshape(len(n), -1, 4)
    on_edge = np.any(near & np.roll(near, -1, axis=-1), axis=(-1, -2))
    return [int(i) for i in np.flatnonzero(~on_edge)]
