"""Where camera rays meet the scene's quads: exact ray-plane intersection (pure numpy).

At pose cMo (``X_c = R X_w + t``) a quad's corners are ``V_k = R P_k + t`` and its plane is
``m . X = h`` with ``m = R m_w``, ``h = m . V_1``. A ray ``X = lambda d`` from the focus (the single
viewpoint of every central camera) passes through the quad iff ``g_k . d <= 0`` for its four edge
planes ``g_k = +-(V_k x V_k+1)/|V_k x V_k+1|`` (signed so that the quad's centroid is inside: a convex
quad's cone of rays is the intersection of the four half-spaces, one-sided); it meets the plane at
``lambda = h / (m . d)`` (> 0 inside the cone), and its plane coordinates there are
``a = lambda (e1 . d) - e1 . V_1``, ``b = lambda (e2 . d) - e2 . V_1`` (the texture coordinates).
A quad whose plane passes within :data:`EDGE_ON_M` of the focus is seen edge-on and skipped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..core.kernels import FloatArray

#: A quad whose plane is nearer the focus than this [m] is seen edge-on: it covers no pixel.
EDGE_ON_M = 1e-9


@dataclass(frozen=True, eq=False)
class QuadFrame:
    """The scene's quads in the camera frame at one pose: ``planes`` (Q, 5, 3) = the four edge-plane
    normals and m; ``h`` (Q,); ``e`` (Q, 2, 3) the plane axes; ``e_origin`` (Q, 2) = e . V_1;
    ``usable`` (Q,) not edge-on."""

    planes: FloatArray
    h: FloatArray
    e: FloatArray
    e_origin: FloatArray
    usable: NDArray[np.bool_]

    @classmethod
    def at(cls, scene_arrays: dict[str, FloatArray], cMo: FloatArray) -> QuadFrame:
        R, t = cMo[:3, :3], cMo[:3, 3]
        V = scene_arrays["corners"] @ R.T + t  # (Q, 4, 3)
        m = scene_arrays["normal"] @ R.T
        g = np.cross(V, np.roll(V, -1, axis=1))
        g /= np.linalg.norm(g, axis=-1, keepdims=True).clip(1e-300)
        centroid = V.mean(axis=1)
        g *= np.where(np.einsum("qkj,qj->qk", g, centroid) > 0, -1.0, 1.0)[..., None]
        h = np.einsum("qj,qj->q", m, V[:, 0])
        e = np.stack([scene_arrays["e1"] @ R.T, scene_arrays["e2"] @ R.T], axis=1)
        e_origin = np.einsum("qij,qj->qi", e, V[:, 0])
        return cls(np.concatenate([g, m[:, None]], axis=1), h, e, e_origin, np.abs(h) > EDGE_ON_M)

    def __len__(self) -> int:
        return len(self.h)

    def depth(self, q: int, d: NDArray) -> NDArray:
        """lambda [m] along rays d (N, 3) to quad q, +inf where the ray misses it (the dtype of d)."""
        s = self.planes[q].astype(d.dtype) @ d.T  # (5, N): one small matrix product
        inside = np.maximum(np.maximum(s[0], s[1]), np.maximum(s[2], s[3])) <= 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = d.dtype.type(self.h[q]) / s[4]
        return np.where(inside & (lam > 0), lam, d.dtype.type(np.inf))

    def plane_coords(self, q: int, d: NDArray) -> tuple[NDArray, NDArray]:
        """(a, b) (N, 2) [m] on quad q's plane of the unit rays d (N, 3), and ``lambda / |m . d|``
        [m per rad] (N,): the length on the plane that one radian of ray spread covers there."""
        M = np.concatenate([self.planes[q, 4:], self.e[q]]).astype(d.dtype)
        s = d @ M.T  # (N, 3): m . d, e1 . d, e2 . d
        lam = d.dtype.type(self.h[q]) / s[:, 0]
        return lam[:, None] * s[:, 1:] - self.e_origin[q].astype(d.dtype), np.abs(lam / s[:, 0])


def nearest_hits(frame: QuadFrame, d: FloatArray, quads: NDArray[np.intp] | None = None) -> tuple[NDArray, FloatArray]:
    """The first quad each ray d (N, 3) meets among ``quads`` (default: all) and its lambda:
    (ids (N,) int, -1 for none; lambda (N,), +inf for none). Brute force (every ray, every quad)."""
    ids = np.full(len(d), -1, dtype=np.intp)
    best = np.full(len(d), np.inf)
    for q in range(len(frame)) if quads is None else quads:
        if not frame.usable[q]:
            continue
        lam = frame.depth(int(q), d)
        hit = lam < best
        ids[hit], best[hit] = q, lam[hit]
    return ids, best


def tile_candidates(frame: QuadFrame, centre: FloatArray, radius: FloatArray, seen: NDArray[np.bool_]) -> NDArray:
    """Which quads may cover part of each tile, (NT, Q) int8: 0 none, 1 partly, 2 every ray of it.

    From the tiles' bounding cones (``centre`` (NT, 3) unit, chord ``radius`` (NT,)): ``g . d`` lies
    in ``g . centre +- radius`` for every ray of the tile; a quad is out when one edge plane is
    certainly positive, covers the tile when all four are certainly negative (and the tile is all
    ``seen``); then the quads certainly behind a covering quad (their least depth over the tile
    beyond its greatest) are dropped too.
    """
    P = frame.planes  # (Q, 5, 3)
    s = (centre @ P.reshape(-1, 3).T).reshape(len(centre), *P.shape[:2])  # (NT, Q, 5)
    r = radius[:, None, None]
    out = np.any(s[..., :4] > r, axis=-1) | ~frame.usable[None]
    full = np.all(s[..., :4] < -r, axis=-1) & seen[:, None] & ~out
    # depth bounds over the cone: m . d in [s_m - r, s_m + r]; lambda = h / (m . d) > 0
    sm = s[..., 4] * np.sign(frame.h)[None]
    ah = np.abs(frame.h)[None]
    with np.errstate(divide="ignore", invalid="ignore"):
        near = np.where(sm + r[..., 0] > 0, ah / (sm + r[..., 0]), np.inf)
        far = np.where(sm - r[..., 0] > 0, ah / (sm - r[..., 0]), np.inf)
    cover_far = np.where(full, far, np.inf).min(axis=1, keepdims=True)  # the nearest covering quad's far depth
    behind = near > cover_far
    cand = np.where(out | behind, 0, np.where(full, 2, 1)).astype(np.int8)
    return cand
