"""Each pixel's ray of a central camera, computed once per camera (the pose only moves them).

``camera.lift`` of every pixel centre (integer pixel coordinates, as ``K`` and OpenCV use), through
the model's own inverse (eq. 3 inverted for the paper's camera, the unified model's lift after
undistortion): unit rays in the camera frame. A ray is *seen* when it is finite and in the field
(``camera.ray_visible``: between the blind centre and the mirror rim); the others image black.

The rays are kept twice:

* ``bordered`` (H + 2, W + 2, 3) float64, the image plus a one-pixel ring, for the sub-pixel rays of
  supersampling (:meth:`RayTable.subpixel_rays`: bilinear interpolation of the four neighbouring
  pixel rays, normalised; the pixel-to-ray map is smooth, so this departs from the exact lift by
  ~1e-6 px at the scale here: tested against ``camera.lift``);
* in tiles of :data:`TILE` x :data:`TILE` pixels (``tiles`` (NT, P, 3) float32), with each tile's
  bounding cone: its mean direction ``centre`` (unit) and ``radius`` = the largest chord
  ``|d - centre|`` of its seen rays, so that ``g . d`` is within ``g . centre +- radius`` for every
  unit g (the renderer's tile classification).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..core.kernels import FloatArray
from ..core.unified import CentralCamera

#: Tile side [px] of the renderer's classification.
TILE = 16


@dataclass(frozen=True, eq=False)
class RayTable:
    """The rays of ``camera``'s pixels (module docstring)."""

    camera: CentralCamera
    bordered: FloatArray = field(init=False, repr=False)
    seen: NDArray[np.bool_] = field(init=False, repr=False)
    tiles: NDArray[np.float32] = field(init=False, repr=False)
    tile_seen: NDArray[np.bool_] = field(init=False, repr=False)
    centre: FloatArray = field(init=False, repr=False)
    radius: FloatArray = field(init=False, repr=False)
    #: (NT,) every pixel of the tile is inside the image and seen
    tile_full: NDArray[np.bool_] = field(init=False, repr=False)
    #: (H, W, 3, 3) float32 per pixel: its ray and the central differences d(ray)/dx, d(ray)/dy [1/px]
    jet: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        W, H = self.camera.image_size
        ys, xs = np.mgrid[-1 : H + 1, -1 : W + 1].astype(float)
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            rays = self.camera.lift(np.stack([xs, ys], axis=-1))
            seen = self.camera.ray_visible(rays) & np.all(np.isfinite(rays), axis=-1)
        rays = np.where(np.all(np.isfinite(rays), axis=-1)[..., None], rays, np.nan)
        Hp, Wp = -(-H // TILE) * TILE, -(-W // TILE) * TILE
        inner = np.full((Hp, Wp, 3), np.nan)
        inner[:H, :W] = np.where(seen[1:-1, 1:-1, None], rays[1:-1, 1:-1], np.nan)
        tiles = to_tiles(inner)
        tile_seen = np.all(np.isfinite(tiles), axis=-1)
        with np.errstate(invalid="ignore"):
            c = np.nanmean(np.where(tile_seen[..., None], tiles, np.nan), axis=1) if tile_seen.any() else None
        any_seen = tile_seen.any(axis=1)
        c = np.where(any_seen[:, None], np.nan_to_num(c), [0.0, 0.0, 1.0])
        c /= np.linalg.norm(c, axis=-1, keepdims=True).clip(1e-300)
        chord = np.linalg.norm(np.nan_to_num(tiles - c[:, None]), axis=-1)
        radius = np.where(tile_seen, chord, 0.0).max(axis=1) * (1.0 + 1e-6) + 1e-7
        for name, value in (
            ("bordered", rays),
            ("seen", seen[1:-1, 1:-1].copy()),
            ("tiles", np.ascontiguousarray(tiles, dtype=np.float32)),
            ("tile_seen", tile_seen),
            ("centre", c),
            ("radius", radius),
            ("tile_full", tile_seen.all(axis=1)),
            (
                "jet",
                np.stack(
                    [
                        rays[1:-1, 1:-1],
                        0.5 * (rays[1:-1, 2:] - rays[1:-1, :-2]),
                        0.5 * (rays[2:, 1:-1] - rays[:-2, 1:-1]),
                    ],
                    axis=2,
                ).astype(np.float32),
            ),
        ):
            object.__setattr__(self, name, value)

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of the image."""
        W, H = self.camera.image_size
        return H, W

    def subpixel_rays(
        self, xs: NDArray[np.intp], ys: NDArray[np.intp], offsets: FloatArray
    ) -> tuple[FloatArray, NDArray[np.bool_]]:
        """Unit rays (E, S, 3) of pixels (xs, ys) (E,) at sub-pixel offsets (S, 2) [px] (within half a
        pixel), by the first-order expansion of the pixel rays (:attr:`jet`), and whether each is
        seen (finite, in the field). The pixel-to-ray map is smooth: the expansion is within ~1e-3 px
        of the exact lift (tested)."""
        J = self.jet[ys, xs]  # (E, 3, 3) float32
        o = offsets.astype(np.float32)
        d = J[:, None, 0] + o[None, :, :1] * J[:, None, 1] + o[None, :, 1:] * J[:, None, 2]
        lo, hi = self.camera.dz_band
        with np.errstate(invalid="ignore"):
            d *= (1.0 / np.sqrt(np.einsum("esj,esj->es", d, d)))[..., None]
            seen = (d[..., 2] >= lo) & (d[..., 2] <= hi)  # NaN: not seen
        return d, seen


def to_tiles(img: NDArray) -> NDArray:
    """(Hp, Wp, ...) -> (NT, TILE * TILE, ...), tiles in row-major order, pixels row-major in each."""
    Hp, Wp = img.shape[:2]
    rest = img.shape[2:]
    t = img.reshape(Hp // TILE, TILE, Wp // TILE, TILE, *rest).swapaxes(1, 2)
    return t.reshape((Hp // TILE) * (Wp // TILE), TILE * TILE, *rest)


def from_tiles(t: NDArray, shape: tuple[int, int]) -> NDArray:
    """Inverse of :func:`to_tiles`, cropped to ``shape`` (H, W)."""
    H, W = shape
    Hp, Wp = -(-H // TILE) * TILE, -(-W // TILE) * TILE
    rest = t.shape[2:]
    img = t.reshape(Hp // TILE, Wp // TILE, TILE, TILE, *rest).swapaxes(1, 2).reshape(Hp, Wp, *rest)
    return img[:H, :W]


@functools.lru_cache(maxsize=8)
def _table(camera: CentralCamera) -> RayTable:
    return RayTable(camera)


def ray_table(camera: CentralCamera) -> RayTable:
    """The (cached) :class:`RayTable` of ``camera`` (cameras are frozen: cached by identity)."""
    return _table(camera)
