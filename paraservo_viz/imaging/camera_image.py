"""The camera image of a scenario's scene (issue 21): what the camera would deliver, in grey levels.

Public API (used by the moving-edge tracker and the closed loop)::

    renderer = CameraRenderer(scenario)           # rays, textures, imaging settings: built once
    img = renderer.render(cMo, frame=k)           # uint8 (H, W) grey (color=True: (H, W, 3) RGB)
    img = render_camera_image(scenario, cMo)      # one image (builds a renderer each call)

``cMo`` is the 4x4 pose of the world in the camera frame (as everywhere in the package).
``frame`` seeds the sensor noise of that image (``SeedSequence(imaging.seed, spawn_key=(frame,))``):
the same (scenario, cMo, frame) gives the same bytes. The scene is the scenario's ``scene`` key
(``"auto"`` when absent) and the effects its ``imaging`` key (README "Scenario files").
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ScenarioError
from ..scenario.imaging_config import ImagingConfig
from ..scenario.scene_config import scene_of, scene_warnings
from .camera_effects import apply_effects, gain_map
from .camera_rays import from_tiles, ray_table
from .quad_hits import QuadFrame, tile_candidates
from .textures import as_grey, mipmaps, sample_mipmapped, texture_for

if TYPE_CHECKING:
    from ..scenario import Scenario

#: Unseen pixels (outside the mirror rim, in the blind centre) and rays that meet no quad.
UNSEEN, NO_QUAD = -2, -1
#: Largest camera image rendered [px] (the per-pixel ray tables take ~60 bytes a pixel).
MAX_PIXELS = 2048 * 2048


class CameraRenderer:
    """Renders the scenario's scene through its central camera (any model, with distortion).

    Construction does the per-camera work once (each pixel's ray, the field mask, the textures);
    :meth:`render` then costs one ray-quad pass per image. Raises ScenarioError (one line, the key
    path) for a texture file that cannot be decoded. ``imaging`` overrides the scenario's key
    (default: the scenario's, else :class:`ImagingConfig`'s camera-like defaults). ``warnings``: one
    line per scenario line that lies on no scene edge.

    Method (README "Camera images"): the rays are cached per camera; at each pose every quad is
    moved to the camera frame and each ray's first hit is found by exact ray-plane intersection,
    restricted by tiles of 16 x 16 pixels whose bounding cones decide which quads may cover them
    (a tile wholly covered by one quad and by nothing nearer needs no per-pixel test). Pixels where
    the first surface changes (edges, the rim) are then supersampled ``supersample^2`` times.
    """

    def __init__(self, scenario: Scenario, color: bool = False, imaging: ImagingConfig | None = None) -> None:
        self.camera = scenario.camera
        W, H = self.camera.image_size
        if W * H > MAX_PIXELS:
            raise ScenarioError(
                "camera.image_size", f"{W}x{H} px: the camera image renderer takes at most {MAX_PIXELS} pixels"
            )
        self.color = bool(color)
        self.imaging = imaging or getattr(scenario, "imaging", None) or ImagingConfig()
        self.scene = scene_of(scenario)
        self.warnings = scene_warnings(scenario)
        self.rays = ray_table(self.camera)
        self._arrays = self.scene.arrays()
        self._albedo = np.array([q.albedo for q in self.scene.quads], dtype=np.float32)
        self._scale = np.array([q.texture_scale for q in self.scene.quads])
        textures = [texture_for(q, i) for i, q in enumerate(self.scene.quads)]
        self._textures = [mipmaps(t if self.color else as_grey(t)) for t in textures]
        self._gain = gain_map(self.camera, self.rays.seen, self.imaging)
        self._uniform = [q.texture == "uniform" and q.texture_path is None for q in self.scene.quads]
        self._pixel_seen = self.rays.tile_seen.reshape(-1)

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of the images."""
        return self.rays.shape

    def render(self, cMo: ArrayLike, frame: int = 0) -> NDArray[np.uint8]:
        """The camera image at pose ``cMo`` (4x4): uint8 (H, W), or (H, W, 3) RGB with ``color``."""
        return apply_effects(self.render_ideal(cMo), self.imaging, self._gain, frame)

    def render_ideal(self, cMo: ArrayLike, supersample: int | None = None) -> NDArray[np.float32]:
        """The ideal radiance (albedo x texture of the first surface each pixel's ray meets, mirror
        rim and blind centre 0), float32 (H, W) (RGB: (H, W, 3)) in 0..1, before exposure, vignetting,
        blur, noise and JPEG; edges supersampled ``supersample`` (default: the imaging key's) per side."""
        frame = QuadFrame.at(self._arrays, np.asarray(cMo, dtype=float))
        ids_t = self._first_hits(frame)
        flat = ids_t.reshape(-1)
        rad = self.shade(frame, flat, self.rays.columns, self.rays.spread).reshape(ids_t.shape + rad_tail(self.color))
        img = np.ascontiguousarray(from_tiles(rad, self.shape))
        s = self.imaging.supersample if supersample is None else int(supersample)
        if s > 1 and len(frame):
            self._antialias(frame, from_tiles(ids_t, self.shape), img, s)
        return img

    # ---- the first quad each pixel ray meets -------------------------------------------------
    def first_hit_ids(self, cMo: ArrayLike) -> NDArray[np.int16]:
        """(H, W) index of the quad each pixel centre's ray meets first (-1 none, -2 unseen)."""
        frame = QuadFrame.at(self._arrays, np.asarray(cMo, dtype=float))
        return np.ascontiguousarray(from_tiles(self._first_hits(frame), self.shape))

    def _first_hits(self, frame: QuadFrame) -> NDArray[np.int16]:
        rays = self.rays
        ids = np.where(rays.tile_seen, NO_QUAD, UNSEEN).astype(np.int16)
        if not len(frame):
            return ids
        cand = tile_candidates(frame, rays.centre, rays.radius, rays.tile_full)
        cand[~rays.tile_seen.any(axis=1)] = 0
        sole = (np.count_nonzero(cand, axis=1) == 1) & (cand.max(axis=1) == 2)
        ids[sole] = np.argmax(cand[sole], axis=1).astype(np.int16)[:, None]
        busy = (cand > 0) & ~sole[:, None]
        tiles_busy = np.flatnonzero(busy.any(axis=1))
        if not len(tiles_busy):
            return ids
        sub = ids[tiles_busy].reshape(-1)
        depth = np.full(sub.shape, np.inf, dtype=np.float32)
        P = ids.shape[1]
        D = rays.columns.reshape(3, -1, P)[:, tiles_busy]  # (3, k, P)
        for q in np.flatnonzero(busy.any(axis=0)):
            rows = np.flatnonzero(busy[tiles_busy, q])
            if len(rows) == len(tiles_busy):
                lam = frame.depth(int(q), D.reshape(3, -1))
                hit = lam < depth
                depth[hit], sub[hit] = lam[hit], q
                continue
            pix = (rows[:, None] * P + np.arange(P)).reshape(-1)
            lam = frame.depth(int(q), D[:, rows].reshape(3, -1))
            hit = lam < depth[pix]
            depth[pix[hit]], sub[pix[hit]] = lam[hit], q
        ids[tiles_busy] = sub.reshape(-1, P)
        return ids

    # ---- shading ------------------------------------------------------------------------------
    def shade(self, frame: QuadFrame, ids: NDArray, d3: NDArray, spread: NDArray) -> NDArray[np.float32]:
        """Radiance (N,) (RGB: (N, 3)) of unit rays d3 (3, N) whose first quad is ``ids`` (N,) (-1: the
        background, -2: unseen), each ray standing for a cone of ``spread`` (N,) [rad] (the texture
        is filtered to that footprint: :func:`~.textures.sample_mipmapped`)."""
        out = np.zeros((len(ids),) + rad_tail(self.color), dtype=np.float32)
        out[ids == NO_QUAD] = self.scene.background
        on = np.flatnonzero(ids >= 0)
        order = on[np.argsort(ids[on], kind="stable")]
        bounds = np.searchsorted(ids[order], np.arange(len(frame) + 1))
        for q in range(len(frame)):
            idx = order[bounds[q] : bounds[q + 1]]
            if not len(idx):
                continue
            if self._uniform[q]:  # no texture to sample
                out[idx] = self._albedo[q] * self._textures[q][-1][0, 0]
                continue
            a, b, per_rad = frame.plane_coords(q, d3[:, idx])
            k = np.float32(1.0 / self._scale[q])
            uv = (a * k, b * k)
            out[idx] = self._albedo[q] * sample_mipmapped(self._textures[q], uv, per_rad * spread[idx] * k)
        return out

    # ---- anti-aliasing ------------------------------------------------------------------------
    def _antialias(self, frame: QuadFrame, ids: NDArray[np.int16], img: NDArray[np.float32], s: int) -> None:
        """Supersample (s x s) the pixels whose 4-neighbours see another surface, in place: each
        sample's first hit among the quads seen in the pixel's 3 x 3 neighbourhood."""
        edge = np.zeros(ids.shape, dtype=bool)
        dx, dy = ids[:, 1:] != ids[:, :-1], ids[1:] != ids[:-1]
        edge[:, 1:] |= dx
        edge[:, :-1] |= dx
        edge[1:] |= dy
        edge[:-1] |= dy
        ys, xs = np.nonzero(edge)
        if not len(ys):
            return
        pad = np.pad(ids, 1, mode="edge")
        neigh = np.stack([pad[ys + 1 + j, xs + 1 + i] for j in (-1, 0, 1) for i in (-1, 0, 1)], axis=1)
        neigh = np.sort(neigh.astype(np.intp), axis=1)
        neigh[:, 1:][neigh[:, 1:] == neigh[:, :-1]] = -1  # repeated ids -> none
        off = (np.arange(s) + 0.5) / s - 0.5
        offsets = np.stack(np.meshgrid(off, off), axis=-1).reshape(-1, 2)
        d, seen = self.rays.subpixel_rays(xs, ys, offsets)  # (3, E, S), (E, S)
        spread = np.repeat(self.rays.spread_image[ys, xs] / np.float32(s), s * s)
        d = np.nan_to_num(d)
        best = np.full(seen.shape, np.inf, dtype=np.float32)
        sid = np.full(seen.shape, NO_QUAD, dtype=np.intp)
        pix, slot = np.nonzero(neigh >= 0)
        qs = neigh[pix, slot]
        order = np.argsort(qs, kind="stable")
        pix, qs = pix[order], qs[order]
        starts = np.flatnonzero(np.r_[True, qs[1:] != qs[:-1]]) if len(qs) else np.zeros(0, dtype=np.intp)
        for a, b in zip(starts, np.r_[starts[1:], len(qs)]):
            p = pix[a:b]
            lam = frame.depth(int(qs[a]), d[:, p].reshape(3, -1)).reshape(len(p), -1)
            hit = lam < best[p]
            best[p] = np.where(hit, lam, best[p])
            sid[p] = np.where(hit, qs[a], sid[p])
        sid[~seen] = UNSEEN
        rad = self.shade(frame, sid.reshape(-1), d.reshape(3, -1), spread)
        img[ys, xs] = rad.reshape(seen.shape + rad_tail(self.color)).mean(axis=1)


def rad_tail(color: bool) -> tuple[int, ...]:
    """The trailing shape of one radiance value: () grey, (3,) RGB."""
    return (3,) if color else ()


def render_camera_image(scenario: Scenario, cMo: ArrayLike, frame: int = 0, color: bool = False) -> NDArray[np.uint8]:
    """One camera image of ``scenario`` at ``cMo`` (:class:`CameraRenderer` for many)."""
    return CameraRenderer(scenario, color=color).render(cMo, frame)
