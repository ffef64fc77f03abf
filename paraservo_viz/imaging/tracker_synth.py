"""Analytic test images of line edges for the tracker (:mod:`.tracker`): for lines of normals n_i,
a pixel's intensity is ``base + sum_i contrast_i [n_i . lift(x) > 0]`` averaged over
``supersample^2`` points of the pixel (so each step edge lies exactly on the line's image, eq. 7,
under any central camera model, and is anti-aliased), then a Gaussian blur of ``blur_px`` and
Gaussian noise of ``noise`` grey levels, rounded to 8 bits. The pixels' rays are computed once per
camera (:class:`PixelRays`); each image is then a matrix product.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.kernels import FloatArray
from ..core.unified import CentralCamera


@dataclass(frozen=True, eq=False)
class PixelRays:
    """The unit rays (H W s^2, 3) of ``supersample^2`` points in each pixel of ``camera`` (NaN rows
    where a point has no lift), pixel centres at integer coordinates."""

    camera: CentralCamera
    supersample: int = 3
    rays: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        w, h = self.camera.image_size
        s = int(self.supersample)
        sub = (np.arange(s) + 0.5) / s - 0.5
        x = (np.arange(w)[None, :, None, None] + sub[None, None, None, :]) + np.zeros((h, 1, s, 1))
        y = (np.arange(h)[:, None, None, None] + sub[None, None, :, None]) + np.zeros((1, w, 1, s))
        uv = np.stack([x, y], axis=-1).reshape(-1, 2)
        object.__setattr__(self, "rays", self.camera.lift(uv))


def edge_image(
    rays: PixelRays,
    normals: ArrayLike,
    contrast: ArrayLike,
    base: float = 60.0,
    blur_px: float = 0.0,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
) -> NDArray[np.uint8]:
    """The grey image (H, W) (module doc) of edges along the images of the lines of ``normals``
    (N, 3), each ``contrast`` (N,) grey levels brighter on its +n side."""
    w, h = rays.camera.image_size
    s = rays.supersample
    n = np.atleast_2d(np.asarray(normals, dtype=float))
    c = np.asarray(contrast, dtype=float).reshape(-1)
    with np.errstate(invalid="ignore"):
        side = (np.nan_to_num(rays.rays, nan=0.0) @ n.T > 0).astype(np.float32)
    value = base + side @ c.astype(np.float32)
    img = value.reshape(h, w, s * s).mean(axis=-1, dtype=np.float32)
    if blur_px > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur_px)
    if noise > 0:
        img = img + (rng or np.random.default_rng(0)).normal(0.0, noise, img.shape).astype(np.float32)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)
