"""From the ideal radiance to the 8-bit image a camera delivers (the scenario's ``imaging`` key).

In this order (:mod:`paraservo_viz.scenario.imaging_config`): exposure ``E`` (a factor), vignetting
``max(0, 1 - v (r/r_rim)^2)`` (r [px] from the principal point, r_rim the farthest seen pixel: the rim),
Gaussian blur of sigma ``blur_px`` [px] (``cv2.GaussianBlur``, reflected borders), the grey scale
(radiance 1 = 255), Gaussian sensor noise of sigma ``noise`` [grey levels], rounding and clipping to
0..255, then JPEG at ``jpeg_quality`` (``cv2.imencode``/``imdecode``). The noise of image ``frame``
is drawn from ``SeedSequence(seed, spawn_key=(frame,))``: reproducible, independent per image.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from ..core.unified import CentralCamera
from ..scenario.imaging_config import ImagingConfig


def gain_map(camera: CentralCamera, seen: NDArray[np.bool_], config: ImagingConfig) -> NDArray[np.float32]:
    """Grey levels per unit radiance (H, W) float32: ``255 E max(0, 1 - v (r/r_rim)^2)``, r [px] from
    the principal point, r_rim the largest r of a seen pixel (exposure and vignetting in one map)."""
    H, W = seen.shape
    ys, xs = np.mgrid[0:H, 0:W].astype(np.float64)
    r2 = (xs - camera.K[0, 2]) ** 2 + (ys - camera.K[1, 2]) ** 2
    rim2 = float(r2[seen].max()) if seen.any() else float(r2.max())
    vignette = np.clip(1.0 - config.vignetting * r2 / max(rim2, 1e-12), 0.0, 1.0)
    return (255.0 * config.exposure * vignette).astype(np.float32)


def noise_rng(config: ImagingConfig, frame: int) -> np.random.Generator:
    """The noise generator of image ``frame``: ``SeedSequence(seed, spawn_key=(frame,))``."""
    return np.random.default_rng(np.random.SeedSequence(config.seed, spawn_key=(int(frame),)))


def apply_effects(
    radiance: NDArray[np.float32], config: ImagingConfig, gain: NDArray[np.float32], frame: int
) -> NDArray[np.uint8]:
    """The 8-bit image (H, W) or (H, W, 3) RGB of the radiance (0..1) with the effects of ``config``
    (module docstring); ``gain`` is :func:`gain_map`. ``radiance`` is overwritten."""
    img = radiance
    img *= gain if img.ndim == 2 else gain[..., None]
    if config.blur_px > 0:
        img = cv2.GaussianBlur(img, (0, 0), config.blur_px, borderType=cv2.BORDER_REFLECT)
    if config.noise > 0:
        noise = noise_rng(config, frame).standard_normal(img.shape, dtype=np.float32)
        noise *= np.float32(config.noise)
        img += noise
    np.clip(img, 0.0, 255.0, out=img)
    out = cv2.convertScaleAbs(img)  # rounds to the nearest grey level (the values are in 0..255)
    if config.jpeg_quality is not None:
        out = jpeg_round_trip(out, config.jpeg_quality)
    return out


def encode_image(img: NDArray[np.uint8], extension: str, quality: int = 95) -> bytes:
    """A grey (H, W) or RGB (H, W, 3) camera image as PNG or JPEG (``extension`` png, jpg or jpeg) bytes."""
    bgr = img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    ext = extension.lower().lstrip(".")
    params = [cv2.IMWRITE_PNG_COMPRESSION, 3] if ext == "png" else [cv2.IMWRITE_JPEG_QUALITY, int(quality)]
    ok, buf = cv2.imencode(".png" if ext == "png" else ".jpg", bgr, params)
    if not ok:  # pragma: no cover - OpenCV encodes every 8-bit image
        raise RuntimeError(f"{ext} encoding failed")
    return buf.tobytes()


def jpeg_round_trip(img: NDArray[np.uint8], quality: int) -> NDArray[np.uint8]:
    """``img`` (grey or RGB) encoded as JPEG at ``quality`` (1..100) and decoded again."""
    buf = np.frombuffer(encode_image(img, "jpg", quality), np.uint8)
    dec = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE if img.ndim == 2 else cv2.IMREAD_COLOR)
    return dec if img.ndim == 2 else cv2.cvtColor(dec, cv2.COLOR_BGR2RGB)
