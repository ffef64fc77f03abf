"""The image view's "camera" choice (issue 21): the page shows a camera-like image of the scene."""

from __future__ import annotations

import numpy as np
from pages import mean_diff, own_image, shown_image
from playwright.sync_api import Error as PlaywrightError

LABEL = "omnidirectional image"


def grey_fraction(img: np.ndarray, mask: np.ndarray) -> float:
    """Share of the pixels in ``mask`` whose R, G and B agree within 6 levels (JPEG chroma)."""
    rgb = img[mask].astype(int)
    return float(np.mean(rgb.max(axis=1) - rgb.min(axis=1) <= 6))


def test_camera_view_shows_a_camera_like_image(app, ui):
    schematic = own_image(ui, LABEL)  # not the shared preview a new page shows first (another size)
    h, w = schematic.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w]
    r = np.hypot(xx - (w - 1) / 2, yy - (h - 1) / 2) / (w / 800)
    field = (r > 80) & (r < 330)  # inside the mirror rim, outside the blind centre
    ui.select("image view", "camera")
    ui.wait(lambda: app.pages.of(ui.client_id).key.view == "camera", what="the camera view on the server")
    seen: list[np.ndarray] = []

    def camera_like() -> bool:
        try:
            seen.append(shown_image(ui, LABEL)[1])
        except PlaywrightError:  # the image changed while it was read (its blob: URL revoked)
            return False
        return mean_diff(seen[-1], schematic) > 5 and grey_fraction(seen[-1], field) > 0.75

    ui.wait(camera_like, timeout=30, what="the camera image in the page")
    camera = seen[-1]
    ui.shot("camera_view")
    # grey levels of a scene (textured strips, background), not the schematic's tinted field
    assert grey_fraction(camera, field) > 0.75 and grey_fraction(schematic, field) < 0.5
    values = camera[field].astype(int).max(axis=1)
    assert len(np.unique(values)) > 40 and values.std() > 5
    # sensor noise: neighbouring pixels differ, the rim's surround is black
    both = field[:, :-1] & field[:, 1:]
    step = np.abs(camera[:, 1:, 0].astype(int) - camera[:, :-1, 0])[both]
    assert np.mean(step) > 0.5
    assert camera[:40, :40].max() < 20
    ui.select("image view", "schematic")
    ui.wait(lambda: mean_diff(shown_image(ui, LABEL)[1], schematic) < 5, timeout=30, what="the schematic back")
