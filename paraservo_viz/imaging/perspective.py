"""Image of the perspective camera (issue 6), OpenCV: what a classical camera would see of the
same lines, with lost lines marked. Colours are the omni image's (:func:`render.line_colors`)."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..sensors.perspective import PerspectiveCamera, image_segment
from .draw import FONT, STATUS_MARGIN_PX, dashes, draw_polylines, put_text
from .style import line_colors

Image = NDArray[np.uint8]


def _segments_px(
    camera: PerspectiveCamera, n: ArrayLike, u: ArrayLike, ends: ArrayLike | None
) -> tuple[np.ndarray, np.ndarray]:
    seg, seen = image_segment(
        camera,
        np.asarray(n, dtype=float),
        np.asarray(u, dtype=float),
        None if ends is None else np.asarray(ends, dtype=float),
    )
    return seg * camera.K[0, 0] + camera.K[:2, 2], seen


def render_perspective(
    camera: PerspectiveCamera,
    lines: tuple[ArrayLike, ArrayLike],
    *,
    desired: tuple[ArrayLike, ArrayLike] | None = None,
    segments_c: ArrayLike | None = None,
    desired_segments_c: ArrayLike | None = None,
    status_text: str | None = None,
) -> Image:
    """RGB image (H, W, 3) of lines (n_c, u_c) (N, 3) seen by the pinhole camera; the desired
    lines dashed; a banner names the lines whose image left the frame."""
    w, h = camera.image_size
    img = np.full((h, w, 3), 34, np.uint8)
    n_c = np.atleast_2d(np.asarray(lines[0], dtype=float))
    colors = line_colors(len(n_c))
    if desired is not None:
        dpx, dseen = _segments_px(camera, desired[0], desired[1], desired_segments_c)
        for i in np.flatnonzero(dseen):
            c = tuple(int(v) for v in (0.5 * colors[i] + 0.5 * 255).astype(int))
            draw_polylines(img, dashes([dpx[i]], 10.0), c, 1)
    px, seen = _segments_px(camera, n_c, lines[1], segments_c)
    for i in np.flatnonzero(seen):
        draw_polylines(img, [px[i]], tuple(int(v) for v in colors[i]), 2)
    cv2.putText(
        img,
        f"perspective camera, {camera.fov_deg:g} deg field of view",
        (10, 22),
        FONT,
        0.5,
        (220, 220, 220),
        1,
        cv2.LINE_AA,
    )
    lost = np.flatnonzero(~seen)
    if len(lost):
        msg = "LOST: line " + ", ".join(str(i + 1) for i in lost) + " out of the field of view"
        cv2.rectangle(img, (0, 32), (w, 62), (150, 20, 20), -1)
        cv2.putText(img, msg, (10, 53), FONT, 0.55, (255, 255, 255), 1, cv2.LINE_AA)
    if status_text:
        put_text(img, status_text, (10.0, h - STATUS_MARGIN_PX), 0.45, (220, 220, 220), backdrop=False, fit=True)
    return img
