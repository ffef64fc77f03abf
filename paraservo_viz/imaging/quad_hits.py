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

#: Quads classified against the tiles at once (bounds the memory of :func:`tile_candidates`).
QUAD_CHUNK = 64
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

    def _dots(self, q: int, d3: NDArray, rows: range) -> list[NDArray]:
        """``planes[q, k] . d`` for k in ``rows``, rays as columns d3 (3, N) (written out: no BLAS call)."""
        P = self.planes[q].astype(d3.dtype)
        return [P[k, 0] * d3[0] + P[k, 1] * d3[1] + P[k, 2] * d3[2] for k in rows]

    def depth(self, q: int, d3: NDArray) -> NDArray:
        """lambda [m] along the rays d3 (3, N) (columns x, y, z) to quad q, +inf where a ray misses it."""
        g0, g1, g2, g3, md = self._dots(q, d3, range(5))
        inside = np.maximum(np.maximum(g0, g1), np.maximum(g2, g3)) <= 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = d3.dtype.type(self.h[q]) / md
        inside &= lam > 0
        return np.where(inside, lam, d3.dtype.type(np.inf))

    def plane_coords(self, q: int, d3: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        """(a, b) [m] on quad q's plane of the unit rays d3 (3, N), and ``lambda / |m . d|`` [m per rad]:
        the length on the plane that one radian of ray spread covers there."""
        (md,) = self._dots(q, d3, range(4, 5))
        e = self.e[q].astype(d3.dtype)
        lam = d3.dtype.type(self.h[q]) / md
        a = lam * (e[0, 0] * d3[0] + e[0, 1] * d3[1] + e[0, 2] * d3[2]) - d3.dtype.type(self.e_origin[q, 0])
        b = lam * (e[1, 0] * d3[0] + e[1, 1] * d3[1] + e[1, 2] * d3[2]) - d3.dtype.type(self.e_origin[q, 1])
        return a, b, np.abs(lam / md)


def nearest_hits(frame: QuadFrame, d3: FloatArray, quads: NDArray[np.intp] | None = None) -> tuple[NDArray, FloatArray]:
    """The first quad each ray of d3 (3, N) meets among ``quads`` (default: all) and its lambda:
    (ids (N,) int, -1 for none; lambda (N,), +inf for none). Brute force (every ray, every quad)."""
    ids = np.full(d3.shape[1], -1, dtype=np.intp)
    best = np.full(d3.shape[1], np.inf)
    for q in range(len(frame)) if quads is None else quads:
        if not frame.usable[q]:
            continue
        lam = frame.depth(int(q), d3)
        hit = lam < best
        ids[hit], best[hit] = q, lam[hit]
    return ids, best


def tile_candidates(frame: QuadFrame, centre: FloatArray, radius: FloatArray, seen: NDArray[np.bool_]) -> NDArray:
    """Which quads may cover part of each tile, (NT, Q) int8: 0 none, 1 partly, 2 every ray of it.

    From the tiles' bounding cones (``centre`` (NT, 3) unit, chord ``radius`` (NT,)): ``g . d`` lies
    in ``g . centre +- radius`` for every ray of the tile; a quad is out when one edge plane is
    certainly positive, covers the tile when all four are certainly negative (and the tile is all
    ``seen``); then the quads certainly behind a covering quad (their least depth over the tile
    beyond its greatest) are dropped too. Arrays (Q, NT): one row per quad, contiguous.
    """
    Q, NT = len(frame), len(centre)
    r = radius[None]
    cand = np.zeros((Q, NT), dtype=np.int8)  # 1 partly or 2 fully before the depth test
    near = np.empty((Q, NT), dtype=np.float32)
    cover_far = np.full(NT, np.inf)  # the nearest covering quad's far depth
    for q0 in range(0, Q, QUAD_CHUNK):  # bounded memory: (QUAD_CHUNK, 5, NT) at a time
        q = slice(q0, min(Q, q0 + QUAD_CHUNK))
        s = (frame.planes[q].reshape(-1, 3) @ centre.T).reshape(-1, 5, NT)
        hi = np.maximum(np.maximum(s[:, 0], s[:, 1]), np.maximum(s[:, 2], s[:, 3]))
        out = (hi > r) | ~frame.usable[q, None]
        full = (hi < -r) & seen[None] & ~out
        # depth bounds over the cone: m . d in [s_m - r, s_m + r]; lambda = h / (m . d) > 0
        sm = s[:, 4] * np.sign(frame.h[q])[:, None]
        ah = np.abs(frame.h[q])[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            near[q] = np.where(sm + r > 0, ah / (sm + r), np.inf)
            far = np.where(sm - r > 0, ah / (sm - r), np.inf)
        np.minimum(cover_far, np.where(full, far, np.inf).min(axis=0), out=cover_far)
        cand[q] = np.where(out, 0, np.where(full, 2, 1))
    cand[near > cover_far[None]] = 0
    return np.ascontiguousarray(cand.T)
