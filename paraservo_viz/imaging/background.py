"""The static part of the omni image, computed once per camera and style and cached: the mirror
field (usable disc up to the rim, dark surround, blind centre), horizon, elevation / azimuth grid,
and the legend.
"""

from __future__ import annotations

import json
import threading
from collections import OrderedDict
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ..core.unified import CentralCamera, UnifiedCamera
from .curves import elevation_radius, field_radii, mean_focal_px, metric_circle
from .draw import DEGREE, Image, dashes, draw_dots, draw_marker, draw_polylines, put_text, status_top
from .style import RenderStyle, line_colors, mix_rgb

# ---- the static background: mirror field, horizon, grid, legend (cached) ----------------------
_CACHE: OrderedDict[tuple, Image] = OrderedDict()
_CACHE_LOCK = threading.Lock()
_CACHE_SIZE = 16


def camera_key(camera: CentralCamera) -> tuple:
    """Hashable identity of a camera's imaging parameters (its model and every parameter: p or xi,
    K, image size, field, distortion)."""
    if isinstance(camera, UnifiedCamera):
        return ("unified", camera.K.tobytes(), json.dumps(camera.to_dict(), sort_keys=True))
    return (camera.p, camera.K.tobytes(), tuple(camera.image_size), camera.rim_ratio, camera.blind_ratio)


#: Pixels shaded at a time by :func:`_mirror_field` (a band of whole rows): its float temporaries
#: (~100 bytes a pixel) stay ~100 MB whatever the image size (an 8192 x 8192 image is 67 M pixels).
BAND_PIXELS = 1 << 20


def _radius_map(camera: CentralCamera, rows: slice) -> NDArray[np.float32]:
    """Metric image radius ``|K^-1 u|`` of every pixel centre of image rows ``rows``, (rows, W)
    float32 (a distorted unified camera: the undistorted radius, inf where the distortion cannot
    be undone)."""
    w, _ = camera.image_size
    v = np.arange(rows.start, rows.stop, dtype=np.float32)
    if isinstance(camera, UnifiedCamera) and camera.distorted:
        uv = np.stack(np.meshgrid(np.arange(w, dtype=float), v.astype(float)), axis=-1)
        r = np.linalg.norm(camera.pixel_to_metric(uv), axis=-1)
        return np.where(np.isfinite(r), r, np.inf).astype(np.float32)
    Ki = camera.K_inv
    x = Ki[0, 0] * np.arange(w, dtype=np.float32)[None, :] + Ki[0, 1] * v[:, None] + Ki[0, 2]
    y = (Ki[1, 1] * v + Ki[1, 2])[:, None]
    return np.sqrt(x * x + y * y).astype(np.float32)


def _coverage(signed_px: NDArray[np.float32]) -> NDArray[np.float32]:
    """Anti-aliased coverage of a pixel whose centre is ``signed_px`` pixels inside an edge."""
    return np.clip(np.nan_to_num(signed_px + 0.5, nan=0.0), 0.0, 1.0)  # NaN (inf - inf): not covered


def _mirror_field(camera: CentralCamera, style: RenderStyle, band_pixels: int = BAND_PIXELS) -> Image:
    """The sensor's view of the mirror: dark surround, shaded usable disc, blind centre; shaded
    in bands of about ``band_pixels`` pixels straight into the uint8 image (memory: the image
    plus one band's float temporaries; every pixel is computed alone, so the bands change no bit)."""
    w, h = camera.image_size
    img = np.empty((h, w, 3), dtype=np.uint8)
    step = max(1, band_pixels // max(w, 1))
    for y0 in range(0, h, step):
        rows = slice(y0, min(y0 + step, h))
        img[rows] = _field_band(camera, style, rows)
    return img


def _field_band(camera: CentralCamera, style: RenderStyle, rows: slice) -> Image:
    """:func:`_mirror_field` of image rows ``rows`` (uint8, (rows, W, 3))."""
    r = _radius_map(camera, rows)
    f = np.float32(mean_focal_px(camera))
    rim, blind, a = (np.float32(v) for v in field_radii(camera))
    t = np.clip((r - blind) / max(rim - blind, 1e-12), 0.0, 1.0)[..., None] ** 1.3
    disc = (1.0 - t) * np.float32(style.mirror_center) + t * np.float32(style.mirror_edge)
    disc += _coverage((r - a) * f)[..., None] * np.float32(style.mirror_behind_tint)  # below the horizon
    c_rim = _coverage((rim - r) * f)[..., None]
    c_blind = _coverage((r - blind) * f)[..., None]
    img = (1.0 - c_rim) * np.float32(style.background) + c_rim * disc
    img = c_blind * img + (1.0 - c_blind) * np.float32(style.blind_color)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def azimuth_labels(camera: CentralCamera, style: RenderStyle) -> list[tuple[str, tuple[float, float]]]:
    """The azimuth labels (0, 90, 180, 270 deg) and their text origins [px]: just inside the rim,
    centred on their spoke (the degree ring included), and above the status line (:func:`status_top`:
    a rim near the image's bottom put the 90 deg label under it)."""
    rim = field_radii(camera)[0]
    inner = rim - 16.0 / mean_focal_px(camera)
    lowest = status_top(camera.image_size[1], style.status_scale) - 3.0
    out = []
    for az in range(0, 360, 90):
        uv = camera.metric_to_pixel(inner * np.array([np.cos(np.radians(az)), np.sin(np.radians(az))]))
        out.append((f"{az}{DEGREE}", (uv[0] - 4.0 * len(str(az)) - 3, min(uv[1] + 4, lowest))))
    return out


def _draw_field_lines(img: Image, camera: CentralCamera, style: RenderStyle) -> None:
    """Rim, blind-centre lens rings, elevation circles, azimuth spokes and their labels."""
    (rim, blind, horizon), seg = field_radii(camera), style.curve_tolerance_px
    fs = 0.8 * style.font_scale
    if style.show_grid:
        for e in style.grid_elevations_deg:
            r = elevation_radius(camera, np.radians(e))
            if blind < r < rim:
                draw_polylines(img, [metric_circle(camera, r, seg)], style.grid_color, 1)
                uv = camera.metric_to_pixel(np.array([r * np.cos(-0.3), r * np.sin(-0.3)]))
                put_text(img, f"{e:+.0f}{DEGREE}", (uv[0] + 3, uv[1] - 3), fs, style.label_color, backdrop=False)
        step = style.grid_azimuth_step_deg
        if step > 0:
            spokes = []
            for az in np.radians(np.arange(0.0, 360.0 - 1e-9, step)):
                d = np.array([np.cos(az), np.sin(az)])
                spokes.append(camera.metric_to_pixel(np.outer(np.linspace(blind, rim, 2), d)))
            draw_polylines(img, spokes, style.grid_color, 1)
            for text, org in azimuth_labels(camera, style):
                put_text(img, text, org, fs, style.label_color, backdrop=False)
    if style.show_horizon and np.isfinite(horizon):
        draw_polylines(img, [metric_circle(camera, horizon, seg)], style.horizon_color, 1)
        uv = camera.metric_to_pixel(np.array([horizon * np.cos(-0.3), horizon * np.sin(-0.3)]))
        put_text(img, "horizon", (uv[0] + 4, uv[1] - 4), fs, style.label_color, backdrop=False)
    draw_polylines(img, [metric_circle(camera, rim, seg)], style.rim_color, 1)
    if blind > 0:
        draw_polylines(img, [metric_circle(camera, blind, seg)], style.blind_ring_color, 1)
        draw_polylines(
            img, [metric_circle(camera, 0.55 * blind, seg)], mix_rgb(style.blind_ring_color, style.blind_color, 0.5), 1
        )


#: Legend entries, in order: overlay flag -> label.
LEGEND_LABELS = {
    "conic": "conic (current pose)",
    "desired": "desired conic",
    "estimated": "fitted conic (noisy points)",
    "noise": "noisy image points",
    "trail": "trail of conic centres",
    "centres": "conic centre a_p^2 s, desired",
}


def legend_box(style: RenderStyle, n_lines: int, flags: tuple[str, ...]) -> tuple[slice, slice]:
    """Rows and columns of the legend box (top left; numpy clips it to the image)."""
    if not style.show_legend or not (n_lines or flags):
        return slice(0, 0), slice(0, 0)
    row, k = _legend_row(style), _legend_scale(style)
    entries = sum(key in flags for key in LEGEND_LABELS)
    width = int(round(k * (250 if entries else 52 + 18 * min(n_lines, 10))))
    height = row * (entries + (1 if n_lines else 0)) + 8
    return slice(_LEGEND_XY, _LEGEND_XY + height), slice(_LEGEND_XY, _LEGEND_XY + width)


_LEGEND_XY = 8


def _legend_row(style: RenderStyle) -> int:
    return int(round(34 * style.font_scale + 6))


def _legend_scale(style: RenderStyle) -> float:
    """The legend's horizontal sizes relative to those of the default font scale (0.42)."""
    return style.font_scale / RenderStyle.font_scale


def _draw_legend(img: Image, style: RenderStyle, n_lines: int, flags: tuple[str, ...]) -> None:
    """Top-left legend: the line colours and one sample of each overlay present."""
    fs, grey = style.font_scale, (205, 205, 205)
    row, sx = _legend_row(style), _legend_scale(style)
    entries = [k for k in LEGEND_LABELS if k in flags]
    x0 = y0 = _LEGEND_XY
    box = img[legend_box(style, n_lines, flags)]
    box[:] = (0.45 * box).astype(np.uint8)
    y = y0 + row - 4
    if n_lines:
        put_text(img, "lines", (x0 + 6, y), fs, grey, backdrop=False)
        for i, c in enumerate(line_colors(n_lines)[:10]):
            put_text(img, str(i + 1), (x0 + sx * (52 + 18 * i), y), fs, tuple(int(v) for v in c), backdrop=False)
        y += row
    for k in entries:
        a, b = np.array([x0 + 8.0 * sx, y - 4.0]), np.array([x0 + 34.0 * sx, y - 4.0])
        seg = [np.linspace(a, b, 8)]
        if k == "conic":
            draw_polylines(img, seg, mix_rgb(grey, style.mirror_edge, style.conic_dim), style.conic_width)
        elif k == "desired":
            draw_polylines(img, dashes(seg, 6.0), grey, style.conic_width)
        elif k == "estimated":
            draw_polylines(img, dashes(seg, style.dot_px), (255, 255, 255), 1)
        elif k == "noise":
            draw_dots(img, np.linspace(a, b, 4), grey, style.noise_dot_radius)
        elif k == "trail":
            draw_polylines(img, seg, grey, 1)
            draw_polylines(
                img, [np.linspace(a + (0, 5), b + (0, 5), 8)], mix_rgb(grey, style.mirror_edge, style.ghost_dim), 1
            )
        elif k == "centres":
            draw_marker(img, a + (4, 0), grey, filled=True)
            draw_marker(img, b - (4, 0), grey, filled=False)
        label = LEGEND_LABELS[k] + (", past conics" if k == "trail" and style.trail_conics > 0 else "")
        put_text(img, label, (x0 + 42 * sx, y), fs, grey, backdrop=False)
        y += row


#: Largest image the cache keeps [pixels] (12 MB an entry): a larger one (e.g. ``render`` of an
#: 8192 x 8192 camera, 201 MB an image) is built each time, so it is never held twice.
CACHE_MAX_PIXELS = 2048 * 2048


def _cached(key: tuple, build: Callable[[], Image], pixels: int = 0) -> Image:
    """LRU cache of read-only images (thread-safe; a miss may build twice, harmlessly); an image
    of over :data:`CACHE_MAX_PIXELS` ``pixels`` is built and returned, not kept."""
    if pixels > CACHE_MAX_PIXELS:
        img = build()
        img.setflags(write=False)
        return img
    with _CACHE_LOCK:
        img = _CACHE.get(key)
        if img is not None:
            _CACHE.move_to_end(key)
            return img
    img = build()
    img.setflags(write=False)
    with _CACHE_LOCK:
        _CACHE[key] = img
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return img


def _field(camera: CentralCamera, style: RenderStyle) -> Image:
    """Mirror field + rim, horizon, grid (the expensive part: per-pixel shading), cached."""

    def build() -> Image:
        img = _mirror_field(camera, style)
        _draw_field_lines(img, camera, style)
        return img

    key = ("field", camera_key(camera), tuple(getattr(style, k) for k in _FIELD_STYLE))
    return _cached(key, build, _pixels(camera))


def _pixels(camera: CentralCamera) -> int:
    w, h = camera.image_size
    return int(w) * int(h)


#: The style fields the mirror field depends on (toggling an overlay does not rebuild it).
_FIELD_STYLE = (
    "background",
    "mirror_center",
    "mirror_edge",
    "mirror_behind_tint",
    "rim_color",
    "blind_color",
    "blind_ring_color",
    "horizon_color",
    "grid_color",
    "label_color",
    "show_horizon",
    "show_grid",
    "grid_elevations_deg",
    "grid_azimuth_step_deg",
    "curve_tolerance_px",
    "font_scale",
)


def background(camera: CentralCamera, style: RenderStyle, n_lines: int = 0, flags: tuple[str, ...] = ()) -> Image:
    """The static part of the image (read-only, cached per camera, style and legend content):
    :func:`_field` plus the legend of ``n_lines`` lines and the overlays named in ``flags``
    (keys of :data:`LEGEND_LABELS`). Callers copy it before drawing on it."""
    if not style.show_legend or not (n_lines or flags):
        return _field(camera, style)

    def build() -> Image:
        field = _field(camera, style)
        img = field.copy() if _pixels(camera) <= CACHE_MAX_PIXELS else _writable(field)  # not cached: no copy
        _draw_legend(img, style, n_lines, tuple(flags))
        return img

    return _cached(("legend", camera_key(camera), style, n_lines, tuple(flags)), build, _pixels(camera))


def _writable(img: Image) -> Image:
    """A read-only image no one else holds (built, not cached), made writable in place."""
    img.setflags(write=True)
    return img
