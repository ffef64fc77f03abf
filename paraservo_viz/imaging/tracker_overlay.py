"""What the tracker saw, drawn (issue 21 item 4, the app's tracked overlay): the grey camera image
with each line's fitted image (the conic of the tracker's normal n_hat, eq. 10 / the unified
model's, through ``camera.project``) and its moving-edge sites, good (the fit's inliers) and
rejected (no edge passed the tests there, or an outlier of the fit) in distinct colours.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..core.unified import CentralCamera
from ..sensors import Measurement
from .curves import bounded_runs, conic_polylines, field_radii
from .draw import draw_dots, draw_polylines, label_lines, put_text
from .style import TEXT_SCALE

#: RGB colours: the fitted conics, the good sites, the rejected sites.
FITTED = (40, 230, 60)
GOOD = (255, 220, 0)
REJECTED = (255, 40, 200)
SITE_RADIUS = 2.5
LEGEND = (("fitted conic", FITTED), ("good site", GOOD), ("rejected site", REJECTED))


def draw_tracked(
    grey: NDArray[np.uint8],
    camera: CentralCamera,
    measurement: Measurement,
    status_text: str | None = None,
    font_scale: float = 0.8,
) -> NDArray[np.uint8]:
    """RGB uint8 (H, W, 3): ``grey`` (H, W) with the tracker's ``measurement`` over it (its fitted
    normals ``n_hat`` (N, 3) as conics, its sites ``pixels`` (N, M, 2) [px] with ``mask`` (N, M)
    True for the good ones), each conic's line number (as the schematic image and the tracker panel
    number them), a legend and ``status_text`` at the top."""
    img = np.repeat(np.asarray(grey, dtype=np.uint8)[..., None], 3, axis=-1)
    bound = field_radii(camera)[0]
    n = np.asarray(measurement.n_hat, dtype=float).reshape(-1, 3)
    arcs = [bounded_runs(camera, runs) for runs in conic_polylines(camera, n, bound, 0.2)]
    for runs in arcs:
        draw_polylines(img, runs, FITTED, 2)
    pix = np.asarray(measurement.pixels, dtype=float)
    mask = np.asarray(measurement.mask, dtype=bool)
    finite = np.isfinite(pix).all(axis=-1)
    draw_dots(img, pix[finite & ~mask], REJECTED, SITE_RADIUS)
    draw_dots(img, pix[finite & mask], GOOD, SITE_RADIUS)
    # the schematic image's sizes at the same font_scale (its line numbers and status line: 1.1 x)
    label_lines(img, camera, arcs, n, [FITTED] * len(n), TEXT_SCALE * font_scale)
    h = img.shape[0]
    y = h - 12.0
    for label, colour in reversed(LEGEND):
        put_text(img, label, (12.0, y), 0.9 * font_scale, colour)
        y -= 30.0 * font_scale
    if status_text:
        put_text(img, status_text, (12.0, 34.0 * font_scale), TEXT_SCALE * font_scale, (255, 255, 255), fit=True)
    return img
