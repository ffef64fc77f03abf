"""OpenCV drawing primitives: anti-aliased subpixel polylines, dashes, dots, markers, text, line numbers, encoding
and decoding.

Coordinates are given to cv2 in fixed point with :data:`SHIFT` fractional bits (1/16 px); inputs
must be bounded (:func:`~paraservo_viz.imaging.curves.bounded_runs`).
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from ..core.camera import IMAGE_SIZE_RANGE
from ..core.kernels import FloatArray
from ..core.unified import CentralCamera
from .curves import Polylines, normal_conic_centres_px
from .style import RGB

Image = NDArray[np.uint8]

#: Fractional bits of the fixed-point coordinates given to cv2 (1/16 px).
SHIFT = 4
_SCALE = float(1 << SHIFT)
FONT = cv2.FONT_HERSHEY_SIMPLEX


def _fixed(polylines: Polylines | FloatArray) -> list[NDArray[np.int32]]:
    """Subpixel coordinates -> cv2 fixed point (int32, :data:`SHIFT` bits). Inputs must be bounded."""
    if isinstance(polylines, np.ndarray):  # (D, k, 2): one conversion, cheap views
        return list(np.rint(polylines * _SCALE).astype(np.int32))
    return [np.rint(p * _SCALE).astype(np.int32) for p in polylines]


def draw_polylines(img: Image, polylines: Polylines | FloatArray, color: RGB, width: int) -> None:
    """Anti-aliased open polylines (already bounded, see :func:`bounded_runs`)."""
    if len(polylines):
        cv2.polylines(img, _fixed(polylines), False, color, max(int(width), 1), cv2.LINE_AA, SHIFT)


def dashes(polylines: Polylines, dash_px: float) -> FloatArray:
    """Dashes along polylines: pieces of ``dash_px`` px of arc length, as many gaps between.

    Each dash is returned as its chord, an array (D, 2, 2) of end points (interpolated on the
    polyline): on curves of curvature radius R the chord is off by ``dash^2 / (8 R)`` px at most.
    """
    dash = max(float(dash_px), 1.0)
    out = []
    for p in polylines:
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=-1))])
        if not s[-1] > 0:
            continue
        a = np.arange(0.0, s[-1], 2.0 * dash)
        b = np.minimum(a + dash, s[-1])
        ends = np.concatenate([a, b])
        q = np.stack([np.interp(ends, s, p[:, 0]), np.interp(ends, s, p[:, 1])], axis=-1)
        out.append(np.stack([q[: len(a)], q[len(a) :]], axis=1))
    return np.concatenate(out) if out else np.zeros((0, 2, 2))


#: A trailing degree sign in :func:`put_text`'s text (OpenCV's Hershey fonts have only ASCII): drawn
#: as a small ring after the text.
DEGREE = "\u00b0"


#: The status line's baseline, this many px above the image's bottom edge (:func:`status_top`).
STATUS_MARGIN_PX = 12.0


def status_top(height: int, scale: float) -> float:
    """The top [px] of a status line of font ``scale`` on an image ``height`` px tall (its backdrop
    included, baseline :data:`STATUS_MARGIN_PX` above the bottom): what the field's labels keep above."""
    (_, th), _ = cv2.getTextSize("0", FONT, scale, 1)
    return height - STATUS_MARGIN_PX - th - 3.0


def put_text(
    img: Image,
    text: str,
    org: tuple[float, float],
    scale: float,
    color: RGB,
    backdrop: bool = True,
    fit: bool = False,
) -> None:
    """Anti-aliased text at a pixel position (skipped when far outside), on a darkened box; a
    trailing :data:`DEGREE` is drawn as a ring of radius ~0.2 of the text's height. ``fit``: a
    smaller ``scale`` where the text would run past the image's right edge (a status line with a
    5-digit step), the same margin on the right as ``org``'s on the left."""
    h, w = img.shape[:2]
    x, y = org
    if not (np.isfinite(x) and np.isfinite(y)) or not (-w < x < 2 * w and -h < y < 2 * h):
        return
    p = (int(round(x)), int(round(y)))
    degree = text.endswith(DEGREE)
    text = text.removesuffix(DEGREE)
    (tw, th), base = cv2.getTextSize(text, FONT, scale, 1)
    room = w - 2 * max(p[0], 0)
    for _ in range(8 if fit and room > 0 else 0):  # Hershey widths are not linear in the scale
        if tw <= room:
            break
        scale *= 0.99 * room / tw
        (tw, th), base = cv2.getTextSize(text, FONT, scale, 1)
    r = max(int(round(0.2 * th)), 1)
    if backdrop:
        y0, y1 = max(p[1] - th - 3, 0), min(p[1] + base + 1, h)
        x0, x1 = max(p[0] - 3, 0), min(p[0] + tw + 3 + (2 * r + 2 if degree else 0), w)
        if y1 > y0 and x1 > x0:
            box = img[y0:y1, x0:x1]
            box[:] = box // 3
    cv2.putText(img, text, p, FONT, scale, color, 1, cv2.LINE_AA)
    if degree:
        cv2.circle(img, (p[0] + tw + r + 1, p[1] - th + r), r, color, 1, cv2.LINE_AA)


def draw_dots(img: Image, uv: FloatArray, color: RGB, radius: float) -> None:
    """Round anti-aliased dots at pixel positions (P, 2), one cv2 call (zero-length segments)."""
    pts = np.asarray(uv, dtype=float).reshape(-1, 2)
    w, h = img.shape[1], img.shape[0]
    with np.errstate(invalid="ignore"):
        keep = (
            np.isfinite(pts).all(-1)
            & (pts[:, 0] > -10)
            & (pts[:, 0] < w + 10)
            & (pts[:, 1] > -10)
            & (pts[:, 1] < h + 10)
        )
    pts = pts[keep]
    if len(pts):
        segs = _fixed([np.stack([pts, pts], axis=1)])[0]
        cv2.polylines(img, list(segs), False, color, max(int(round(2 * radius)), 1), cv2.LINE_AA, SHIFT)


def subsample(points: FloatArray, limit: int) -> FloatArray:
    """At most ``limit`` points evenly spread over the sequence."""
    if len(points) <= limit:
        return points
    return points[np.round(np.linspace(0, len(points) - 1, max(limit, 1))).astype(int)]


def draw_marker(img: Image, uv: FloatArray, color: RGB, filled: bool) -> None:
    """Feature-point marker: filled dot (current) or ring (desired), dark-outlined."""
    if not (np.isfinite(uv).all() and -20 < uv[0] < img.shape[1] + 20 and -20 < uv[1] < img.shape[0] + 20):
        return
    c = (int(round(uv[0] * _SCALE)), int(round(uv[1] * _SCALE)))
    r = int(round((3.5 if filled else 6.0) * _SCALE))
    cv2.circle(img, c, r, (0, 0, 0), -1 if filled else 3, cv2.LINE_AA, SHIFT)
    cv2.circle(img, c, int(round(r * (0.75 if filled else 1.0))), color, -1 if filled else 1, cv2.LINE_AA, SHIFT)


def encode_jpeg(img: Image, quality: int = 80) -> bytes:
    """RGB uint8 image -> JPEG bytes (quality 0..100)."""
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()


def encode_png(img: Image, compression: int = 3) -> bytes:
    """RGB uint8 image -> PNG bytes (zlib compression 0..9)."""
    ok, buf = cv2.imencode(
        ".png", cv2.cvtColor(img, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, int(compression)]
    )
    if not ok:
        raise ValueError("PNG encoding failed")
    return buf.tobytes()


#: The largest image :func:`decode_image` decodes [px a side, and its square in all]: the limits
#: :mod:`paraservo_viz.imaging` gives OpenCV before loading it (a camera's largest image).
MAX_DECODED_SIDE = IMAGE_SIZE_RANGE[1]


class ImageTooLarge(Exception):
    """An image file whose header gives more than :data:`MAX_DECODED_SIDE` px a side (or its
    square in all): OpenCV refused to decode it (:func:`decode_image`)."""


def decode_image(data: bytes, flags: int) -> NDArray | None:
    """``cv2.imdecode`` of an image file's bytes: None for bytes OpenCV cannot decode (an error of its
    decoder included); :class:`ImageTooLarge` for an image over the limits set in
    :mod:`paraservo_viz.imaging`, refused from its header before any pixel is decoded (memory bounded)."""
    if not data:
        return None
    try:
        return cv2.imdecode(np.frombuffer(data, np.uint8), flags)
    except cv2.error as exc:
        if "validateInputImageSize" in str(exc):
            raise ImageTooLarge from None
        return None


def label_lines(
    img: Image, camera: CentralCamera, arcs: list[Polylines], n: FloatArray, colors: list[RGB], fs: float
) -> None:
    """Line number (1-based, in ``colors[i]``) next to the middle of each line's longest run of
    ``arcs`` (per line, pixel polylines), outside its conic (of normal ``n[i]``, eq. 10) [px]."""
    centres = normal_conic_centres_px(camera, n)
    for i, runs in enumerate(arcs):
        if not runs:
            continue
        p = max(runs, key=len)
        mid = p[len(p) // 2]
        away = mid - centres[i] if np.isfinite(centres[i]).all() else mid - camera.K[:2, 2]
        norm = np.linalg.norm(away)
        off = 13.0 * away / norm if norm > 1e-9 else np.array([0.0, -13.0])
        put_text(img, str(i + 1), (mid[0] + off[0] - 4, mid[1] + off[1] + 5), fs, colors[i])
