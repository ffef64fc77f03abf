"""Each pixel's ray of a central camera, computed once per camera (the pose only moves them).

``camera.lift`` of every pixel centre (integer pixel coordinates, as ``K`` and OpenCV use), through
the model's own inverse (eq. 3 inverted for the paper's camera, the unified model's lift after
undistortion): unit rays in the camera frame. A ray is *seen* when it is finite and in the field
(``camera.ray_visible``: between the blind centre and the mirror rim); the others image black.

The rays are kept twice:

* ``spread``: each pixel's angular size [rad] (the larger of |d(ray)/dx|, |d(ray)/dy| by central
  differences on a one-pixel-wider grid), the footprint that textures are filtered to; the rays of
  supersampling are lifted exactly (:meth:`RayTable.subpixel_rays`);
* in tiles of :data:`TILE` x :data:`TILE` pixels (``columns`` (3, NT * P) float32: x, y, z rows,
  pixels tile by tile), with each tile's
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
    seen: NDArray[np.bool_] = field(init=False, repr=False)
    #: (3, NT * P) float32: the rays' x, y, z rows, pixels in tile order (NaN: unseen)
    columns: NDArray[np.float32] = field(init=False, repr=False)
    tile_seen: NDArray[np.bool_] = field(init=False, repr=False)
    centre: FloatArray = field(init=False, repr=False)
    radius: FloatArray = field(init=False, repr=False)
    #: (NT,) every pixel of the tile is inside the image and seen
    tile_full: NDArray[np.bool_] = field(init=False, repr=False)
    #: (NT * P,) float32: each pixel's ray spread [rad], ``max(|d_x|, |d_y|)`` (texture filtering)
    spread: NDArray[np.float32] = field(init=False, repr=False)
    #: (H, W) the same in image layout
    spread_image: NDArray[np.float32] = field(init=False, repr=False)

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
        count = tile_seen.sum(axis=1)
        c = np.where(tile_seen[..., None], tiles, 0.0).sum(axis=1)
        c = np.where(count[:, None] > 0, c, [0.0, 0.0, 1.0])
        c /= np.linalg.norm(c, axis=-1, keepdims=True).clip(1e-300)
        chord = np.linalg.norm(np.nan_to_num(tiles - c[:, None]), axis=-1)
        radius = np.where(tile_seen, chord, 0.0).max(axis=1) * (1.0 + 1e-6) + 1e-7
        gx = np.linalg.norm(_derivative(rays, 1), axis=-1)
        gy = np.linalg.norm(_derivative(rays, 0), axis=-1)
        spread = np.zeros((Hp, Wp), dtype=np.float32)
        spread[:H, :W] = np.nan_to_num(np.maximum(gx, gy))
        for name, value in (
            ("spread", to_tiles(spread).reshape(-1)),
            ("spread_image", spread[:H, :W].copy()),
            ("seen", seen[1:-1, 1:-1].copy()),
            ("columns", np.ascontiguousarray(tiles.reshape(-1, 3).T, dtype=np.float32)),
            ("tile_seen", tile_seen),
            ("centre", c),
            ("radius", radius),
            ("tile_full", tile_seen.all(axis=1)),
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
        """Unit rays (3, E, S) float32 (x, y, z rows) of pixels (xs, ys) (E,) at sub-pixel offsets
        (S, 2) [px], by the camera's exact lift, and whether each is seen (E, S) (finite, in the field)."""
        uv = np.stack([xs[:, None] + offsets[None, :, 0], ys[:, None] + offsets[None, :, 1]], axis=-1)
        lo, hi = self.camera.dz_band
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            d = self.camera.lift(uv)  # unit rays: seen iff d_z is in the field's band (NaN: not)
            seen = (d[..., 2] >= lo) & (d[..., 2] <= hi)
        return np.ascontiguousarray(np.moveaxis(d, -1, 0), dtype=np.float32), seen


def _derivative(rays: FloatArray, axis: int) -> FloatArray:
    """d(ray)/d(pixel) along ``axis`` (0: y, 1: x) at the inner pixels of the bordered grid ``rays``:
    central differences, one-sided where a neighbour has no ray (the edge of the model's validity)."""
    inner = rays[1:-1, 1:-1]
    if axis == 1:
        before, after = rays[1:-1, :-2], rays[1:-1, 2:]
    else:
        before, after = rays[:-2, 1:-1], rays[2:, 1:-1]
    central = 0.5 * (after - before)
    d = np.where(np.isfinite(central), central, after - inner)
    return np.where(np.isfinite(d), d, inner - before)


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
