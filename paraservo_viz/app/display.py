"""Where the omnidirectional image is shown, how wide the panels are, and the no-GPU hint.

* :class:`ImageViews`: the live image in the control panel (default) or large in a panel of its
  own, docked left of the 3D view or floating over it (viser 1.1.1's dock: the user drags its
  edge to resize it, its bar to move it). One image is encoded per frame, for the view shown.
* :class:`GpuHint`: a line at the top of the control panel with a one-click "3D view at 1 Hz".
  Every 3D update costs a browser without a GPU (software WebGL) a frame of 60-150 ms during
  which no image is drawn, so the default 3D rate halves the image rate there. The server cannot
  see a page's frame pace: the one client round trip viser 1.1.1 has (a localStorage read) is
  answered between frames, and its median was 35 ms at 1 Hz and 40 ms at 10 Hz of 3D updates
  (12 reads each, headless Chromium, 2 cores; issue 11), too close to adapt the rate on.
"""

from __future__ import annotations

import numpy as np
import viser
from viser._scene_api import _encode_image_binary

#: Choices of the "image" dropdown: in the control panel, or large in its own panel.
IMAGE_LAYOUTS = ("control panel", "large, docked left", "large, floating")
#: Initial width [px] of the large image's panel, and the range of its slider.
LARGE_IMAGE_WIDTH = 640.0
LARGE_IMAGE_WIDTH_RANGE = (300.0, 1600.0)
#: Range and initial value [px] of the control panel's width slider.
CONTROL_WIDTH_RANGE = (300.0, 1000.0)
CONTROL_WIDTH = 384.0  # viser's control_width="large" (24 em)
#: The 3D rate [Hz] the hint's button sets, and above which the hint is shown.
NO_GPU_SCENE_HZ = 1.0


class ImageViews:
    """The omnidirectional image in the control panel or in a large panel (``layout``).

    Assigning :attr:`image` pushes it to the view that is shown (JPEG, ``jpeg_quality``)."""

    def __init__(self, gui: viser.GuiApi, size: tuple[int, int], jpeg_quality: int, order: float | None = None) -> None:
        w, h = size
        blank = np.zeros((h, w, 3), np.uint8)
        o = (lambda i: None) if order is None else (lambda i: order + 0.01 * i)  # at ``order`` in the panel
        self.small = gui.add_image(
            blank, label="omnidirectional image", format="jpeg", jpeg_quality=jpeg_quality, order=o(0)
        )
        self.enlarge = gui.add_button("Large image (docked left)", icon=viser.Icon.ARROWS_MAXIMIZE, order=o(1))
        self.panel = gui.add_panel(visible=False)
        with self.panel.add_tab("omnidirectional image", icon=viser.Icon.PHOTO):
            self.large = gui.add_image(blank, label=None, format="jpeg", jpeg_quality=jpeg_quality)
            self.shrink = gui.add_button("Image back into the control panel", icon=viser.Icon.ARROWS_MINIMIZE)
        self.layout = IMAGE_LAYOUTS[0]
        self.width = LARGE_IMAGE_WIDTH
        self._image = blank
        self._encoded: tuple[str, bytes] | None = None

    @property
    def shown(self) -> viser.GuiImageHandle:
        """The image handle the browser shows."""
        return self.small if self.layout == IMAGE_LAYOUTS[0] else self.large

    @property
    def image(self) -> np.ndarray:
        return self._image

    @image.setter
    def image(self, image: np.ndarray) -> None:
        self._image, self._encoded = image, None
        self.shown.image = image

    def show(self, image: np.ndarray, encoded: tuple[str, bytes]) -> None:
        """Push an image already encoded (``(format, bytes)``, see :func:`encode`) to the view shown."""
        self._image, self._encoded = image, encoded
        put_encoded(self.shown, image, encoded)

    def jpeg(self) -> bytes:
        """The encoded bytes of the image shown, as sent to the browsers."""
        return bytes(self.shown._data)

    def set_layout(self, layout: str) -> None:
        """Show the image in the control panel or large (docked left or floating, ``width`` px)."""
        if layout not in IMAGE_LAYOUTS:
            raise ValueError(f"image layout must be one of {IMAGE_LAYOUTS}, got {layout!r}")
        if layout == self.layout:
            return
        self.layout = layout
        large = layout != IMAGE_LAYOUTS[0]
        if self._encoded is not None:  # the view that appears shows the present at once
            put_encoded(self.shown, self._image, self._encoded)
        else:
            self.shown.image = self._image
        if large:
            if layout == IMAGE_LAYOUTS[1]:
                self.panel.dock_left()
            else:
                self.panel.float(x=16, y=16)
            self.panel.set_width(self.width)
        self.panel.visible = large
        self.small.visible = self.enlarge.visible = not large

    def set_width(self, width: float) -> None:
        self.width = float(width)
        if self.layout != IMAGE_LAYOUTS[0]:
            self.panel.set_width(self.width)


def encode(image: np.ndarray, jpeg_quality: int) -> tuple[str, bytes]:
    """(format, bytes) of an RGB image as viser sends it (JPEG): encoded once for every page
    that shows it (viser's ``GuiImageHandle.image`` encodes again for each handle)."""
    return _encode_image_binary(image, "jpeg", jpeg_quality=jpeg_quality)


def put_encoded(handle: viser.GuiImageHandle, image: np.ndarray, encoded: tuple[str, bytes]) -> None:
    """What ``handle.image = image`` does, with the bytes already encoded (viser 1.1.1's setter)."""
    handle._image = image
    handle._format, handle._data = encoded


class GpuHint:
    """The no-GPU hint and its button, shown while the 3D rate is above :data:`NO_GPU_SCENE_HZ`
    (each page's own, for its own 3D rate: :mod:`.page_display`)."""

    TEXT = (
        "<small>Image stuttering? A browser without a GPU draws no image while it draws the 3D view: "
        "update the 3D view once a second.</small>"
    )

    def __init__(self, gui: viser.GuiApi, order: float | None = None) -> None:
        o = (lambda i: None) if order is None else (lambda i: order + 0.01 * i)  # at ``order`` in the panel
        self.text = gui.add_markdown(self.TEXT, order=o(0))
        label = f"3D view at {NO_GPU_SCENE_HZ:g} Hz (no GPU)"
        self.button = gui.add_button(label, icon=viser.Icon.GAUGE, hint="in this browser", order=o(1))

    def follow(self, scene_hz: float) -> None:
        """Show the hint only while the 3D rate is above the no-GPU rate."""
        show = scene_hz > NO_GPU_SCENE_HZ
        self.text.visible = self.button.visible = show
