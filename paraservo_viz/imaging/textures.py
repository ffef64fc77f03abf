"""Textures of the scene's quads (issue 21): procedural ones, seeded, and image files (OpenCV).

A texture is a float32 image (S, S, 3) RGB in 0..1 that tiles the plane: one copy covers
``texture_scale x texture_scale`` metres of the quad (plane coordinates ``(a, b)`` from its first
corner, :mod:`paraservo_viz.core.scene`), sampled bilinearly with wrap-around. A surface's
radiance is ``albedo x texture``:

* ``uniform``: 1 everywhere (the surface is its albedo);
* ``checker``: 2 x 2 squares of 1 and :data:`CHECKER_DARK` per tile;
* ``noise``: smooth 1/f noise in ``[1 - NOISE_DEPTH, 1]`` (FFT-filtered white noise: periodic);
* ``wood``: rings of a warm tint perturbed by the same noise;
* a file: the image's pixels / 255 (PNG, JPEG, ... decoded by ``cv2.imdecode``; read through the
  bounded reader, at most 64 MB; a file OpenCV cannot decode, or whose header gives a size over
  8192 px a side, is refused with the key path before decoding).

Procedural textures are deterministic: the generator is seeded by the texture's name and the quad's
index (:func:`texture_for`), so an image is the same on every run and machine.
"""

from __future__ import annotations

import functools

import cv2
import numpy as np
from numpy.typing import NDArray

from ..core.scene import TEXTURE_NAMES, Quad
from ..errors import ScenarioError
from ..inputs import read_input
from .draw import MAX_DECODED_SIDE, ImageTooLarge, decode_image

#: Side [texels] of a procedural texture.
TEXTURE_SIZE = 256
CHECKER_DARK = 0.35
NOISE_DEPTH = 0.35
#: A texture image file's sides must be in this range [px] (memory: at most 4096^2 x 3 floats; one
#: over :data:`~.draw.MAX_DECODED_SIDE` is refused before it is decoded).
TEXTURE_SIDE_RANGE = (2, 4096)
Texture = NDArray[np.float32]
#: Columns of the sample maps given to ``cv2.remap``.
REMAP_WIDTH = 4096


def _noise(rng: np.random.Generator, size: int, beta: float = 1.6) -> NDArray[np.float64]:
    """Periodic smooth noise in [0, 1]: white noise filtered by ``1/f^beta`` in the Fourier domain."""
    white = rng.standard_normal((size, size))
    f = np.fft.fftfreq(size)
    r = np.hypot(f[:, None], f[None, :])
    r[0, 0] = 1.0
    spec = np.fft.fft2(white) / r**beta
    spec[0, 0] = 0.0
    field = np.real(np.fft.ifft2(spec))
    lo, hi = field.min(), field.max()
    return (field - lo) / (hi - lo)


@functools.lru_cache(maxsize=64)
def procedural_texture(name: str, seed: int, size: int = TEXTURE_SIZE) -> Texture:
    """The procedural texture ``name`` (module docstring) of generator seed ``seed``; read-only."""
    rng = np.random.default_rng([TEXTURE_NAMES.index(name), seed])
    tint = np.ones(3)
    if name == "uniform":
        grey = np.ones((size, size))
    elif name == "checker":
        y, x = np.mgrid[0:size, 0:size]
        grey = np.where(((2 * x // size) + (2 * y // size)) % 2 == 0, 1.0, CHECKER_DARK)
    elif name == "noise":
        grey = 1.0 - NOISE_DEPTH * _noise(rng, size)
    else:  # wood: 6 rings per tile along b, warped by noise
        y = np.arange(size)[:, None] / size
        rings = 0.5 + 0.5 * np.cos(2.0 * np.pi * (6.0 * y + 0.8 * _noise(rng, size)))
        grey = 0.6 + 0.4 * rings
        tint = np.array([1.0, 0.78, 0.55])
    tex = (grey[..., None] * tint).astype(np.float32)
    tex.setflags(write=False)
    return tex


def file_texture(path: str, where: str) -> Texture:
    """The texture of an image file (RGB / 255), read through the bounded reader; ScenarioError
    ``where`` for a file that is missing, not regular, over 64 MB, or that OpenCV cannot decode
    (the file's name is the scenario file's content: not echoed)."""
    data = read_input(path, "texture", where)
    lo, hi = TEXTURE_SIDE_RANGE
    try:
        img = decode_image(data, cv2.IMREAD_COLOR)
    except ImageTooLarge:  # refused from its header: a 1 MB PNG can hold 30000 x 30000 px
        side = MAX_DECODED_SIDE
        raise ScenarioError(
            where, f"the texture image is over {side}x{side} px (not decoded): each side must be {lo}..{hi}"
        ) from None
    if img is None:
        raise ScenarioError(where, "the texture file is not an image OpenCV can decode")
    if not all(lo <= s <= hi for s in img.shape[:2]):
        raise ScenarioError(
            where, f"the texture image is {img.shape[1]}x{img.shape[0]} px: each side must be {lo}..{hi}"
        )
    tex = cv2.cvtColor(img, cv2.COLOR_BGR2RGB).astype(np.float32) / 255.0
    tex.setflags(write=False)
    return tex


def texture_for(quad: Quad, index: int) -> Texture:
    """The texture of ``quad`` (the ``index``-th of its scene: the procedural seed)."""
    if quad.texture_path is not None:
        return file_texture(quad.texture_path, f"{quad.where}.texture")
    return procedural_texture(quad.texture, index)


def as_grey(tex: Texture) -> Texture:
    """Luminance (ITU-R BT.601, as ``cv2.COLOR_RGB2GRAY``) of an RGB texture, (S, S) float32."""
    return np.ascontiguousarray(cv2.cvtColor(tex, cv2.COLOR_RGB2GRAY))


def mipmaps(tex: Texture) -> tuple[Texture, ...]:
    """The texture and its halvings (``cv2.INTER_AREA``) down to 1 texel: the levels of
    :func:`sample_mipmapped`."""
    levels = [np.ascontiguousarray(tex)]
    while max(levels[-1].shape[:2]) > 1:
        h, w = levels[-1].shape[:2]
        levels.append(cv2.resize(levels[-1], (max(1, w // 2), max(1, h // 2)), interpolation=cv2.INTER_AREA))
    return tuple(levels)


def sample_texture(tex: Texture, uv: tuple[NDArray, NDArray]) -> NDArray[np.float32]:
    """Bilinear, wrapped sampling of a tiling texture (h, w[, 3]) at tile coordinates uv = (u, v) (N,)
    (1 = one tile; texel centres at (i + 0.5)/w), by ``cv2.remap`` (maps of :data:`REMAP_WIDTH`
    columns: OpenCV's remap takes maps of fewer than 32767 rows and columns)."""
    h, w = tex.shape[:2]
    n = len(uv[0])
    rows = -(-n // REMAP_WIDTH)
    maps = np.zeros((2, rows * REMAP_WIDTH), dtype=np.float32)
    for row, c, side in ((0, uv[0], w), (1, uv[1], h)):
        m = maps[row, :n]
        np.subtract(c, np.floor(c), out=m)  # the fraction of a tile, in [0, 1)
        m *= np.float32(side)
        m -= np.float32(0.5)
    shape = (rows, REMAP_WIDTH) if rows > 1 else (1, max(n, 1))
    x, y = maps[0, : shape[0] * shape[1]].reshape(shape), maps[1, : shape[0] * shape[1]].reshape(shape)
    out = cv2.remap(tex, x, y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
    return out.reshape((-1,) + tex.shape[2:])[:n]


def sample_mipmapped(
    levels: tuple[Texture, ...], uv: tuple[NDArray, NDArray], footprint: NDArray
) -> NDArray[np.float32]:
    """Mip-mapped sampling at tile coordinates uv = (u, v) (N,), each sample covering ``footprint``
    (N,) tiles: bilinear in the level nearest ``log2(footprint x size)`` (0 = full resolution when a
    texel covers at least the footprint; OpenGL's LINEAR_MIPMAP_NEAREST)."""
    size = max(levels[0].shape[:2])
    lev = np.rint(np.log2(np.maximum(footprint * np.float32(size), np.float32(1.0)))).astype(np.intp)
    np.minimum(lev, len(levels) - 1, out=lev)
    lo, hi = int(lev.min()), int(lev.max())
    if lo == hi:
        return sample_texture(levels[lo], uv)
    out = np.empty((len(lev),) + levels[0].shape[2:], dtype=np.float32)
    for k in range(lo, hi + 1):
        sel = np.flatnonzero(lev == k)
        if len(sel):
            out[sel] = sample_texture(levels[k], (uv[0][sel], uv[1][sel]))
    return out
