"""Display settings per browser (issue 20): each page has its own image, image style and layout.

The servo, its controls and the 3D scene's content are shared by every browser; what a page shows
of the image, and how often its 3D view follows the servo, are its own (viser's per-client GUI,
``client.gui``, placed in the server's panel):

* at the top of the control panel: the omnidirectional image (in the panel or large, docked or
  floating: :class:`~.display.ImageViews`), its "image view" (schematic / camera) and the
  perspective image;
* in the Sensor folder: "show perspective image";
* under the status line: the no-GPU hint (:class:`~.display.GpuHint`), shown while the page's
  3D rate is above 1 Hz;
* in the Display folder, under "this browser only": the 3D view's update rate ("3D view updates
  [Hz]": this page's moving 3D nodes, :mod:`.page_scene`), the image's elevation grid and noise
  overlays, where the image is shown and the two panel widths.

A choice made in one page changes that page only. A page's own elements exist only once it has
connected (viser: its first camera message, after it has applied the replay of the shared GUI):
until then it shows the shared **preview** (the latest default image, at most
:data:`PREVIEW_PERIOD_S` old), which comes with the replay, so that a new tab shows an image at
once; its attach hides the preview for that page alone (a ``visible`` update sent to it only).

A choice made in one page changes that page only. The viewer draws each distinct image once per
state (pages that show the same view and overlays share one render and one JPEG encoding:
:meth:`PageDisplays.draw`). Every per-page control is declared to the app's
:class:`~.controls.Controls` (checked on the server like the shared ones) and forgotten when the
page leaves.
"""

from __future__ import annotations

import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser
from viser._messages import GuiUpdateMessage

from ..live.session import SessionState
from .accepts import Choice, Flag, Number
from .camera_view import IMAGE_VIEWS
from .config import SCENE_HZ_RANGE
from .controls import Controls
from .display import (
    CONTROL_WIDTH,
    CONTROL_WIDTH_RANGE,
    IMAGE_LAYOUTS,
    LARGE_IMAGE_WIDTH,
    LARGE_IMAGE_WIDTH_RANGE,
    NO_GPU_SCENE_HZ,
    GpuHint,
    ImageViews,
    encode,
    put_encoded,
)


@dataclass(frozen=True)
class ImageKey:
    """What an image looks like: its view (:data:`~.camera_view.IMAGE_VIEWS`) and overlays."""

    view: str = IMAGE_VIEWS[0]
    grid: bool = True
    noise: bool = True


#: the image a page shows before it changes anything (and the one drawn without a page)
DEFAULT_KEY = ImageKey()
#: [s] the shared preview a new page shows until its own image comes is updated this often
PREVIEW_PERIOD_S = 1.0


@dataclass
class Places:
    """Where a page's elements go in the shared panel: ``top`` (an order below the status line's),
    the Sensor folder (its elements after the order ``sensor_after``), the Display folder and
    ``hint`` (the no-GPU hint's order, just after the status line's)."""

    top: float
    sensor: viser.GuiFolderHandle
    sensor_after: float
    display: viser.GuiFolderHandle
    hint: float | None = None


def ignore_left_page_warnings() -> None:
    """Silence, for the process, viser's two warnings about a page that just left: a message queued
    on its closed connection, a removal of its already removed handles (a push or a chart rebuild
    that races its detach). Installed once, not around each push: ``warnings.catch_warnings`` is
    not thread-safe, and a thread leaving it restored the filters while another pushed (a warning
    on the console in the five-browser test)."""
    warnings.filterwarnings("ignore", "Queued a .* on a closed connection", UserWarning)
    warnings.filterwarnings("ignore", "Attempted to remove an already removed", UserWarning)


def pushed(push: Callable[..., None], *args: Any) -> None:
    """Push to one page; a page that just left (its handles removed or its connection closed before
    its detach) is skipped (and not warned of: :func:`ignore_left_page_warnings`)."""
    try:
        push(*args)
    except RuntimeError:  # "Cannot assign to '_image' on a removed GuiImageHandle"
        pass


_BUILD_LOCK = threading.Lock()  # a server folder takes one `with` at a time (pages connect in parallel)


class PageDisplay:
    """One page's image views and display choices (see the module doc)."""

    def __init__(
        self, client: viser.ClientHandle, size: tuple[int, int], jpeg_quality: int, places: Places, scene_hz: float
    ) -> None:
        gui = client.gui
        self.client = client
        w, h = size
        with _BUILD_LOCK:
            self.image = ImageViews(gui, size, jpeg_quality, order=places.top)
            self.view = gui.add_dropdown(
                "image view", IMAGE_VIEWS, initial_value=IMAGE_VIEWS[0], order=places.top + 0.1
            )
            self.perspective = gui.add_image(
                np.zeros((h, w, 3), np.uint8),
                label="perspective image",
                format="jpeg",
                jpeg_quality=jpeg_quality,
                visible=False,
                order=places.top + 0.2,
            )
            with places.sensor:
                self.show_perspective = gui.add_checkbox(
                    "show perspective image", False, order=places.sensor_after + 0.5, hint="in this browser"
                )
            self.gpu_hint = GpuHint(gui, order=places.hint)
            with places.display:
                self.scene_rate = gui.add_slider(
                    "3D view updates [Hz]", *SCENE_HZ_RANGE, step=0.1, initial_value=scene_hz, hint="in this browser"
                )
                self.show_grid = gui.add_checkbox("elevation grid", True)
                self.show_noise = gui.add_checkbox("noise points and fitted conics", True)
                self.layout = gui.add_dropdown("image", IMAGE_LAYOUTS, initial_value=IMAGE_LAYOUTS[0])
                self.image_width = gui.add_slider(
                    "large image width [px]", *LARGE_IMAGE_WIDTH_RANGE, step=10.0, initial_value=LARGE_IMAGE_WIDTH
                )
                self.control_width = gui.add_slider(
                    "control panel width [px]", *CONTROL_WIDTH_RANGE, step=10.0, initial_value=CONTROL_WIDTH
                )
        #: draw this page's images at the next viewer pass even if the state is the same
        self.dirty = True
        #: the view this page showed before the app turned it to the tracker's (``camera``), put
        #: back when the features are no longer tracked (:meth:`PageDisplays.follow_tracked`)
        self.view_before_tracked: str | None = None
        #: this page's own 3D nodes, a :class:`~.page_scene.PageScene` made at its first 3D update
        #: (typed Any: page_scene imports this module)
        self.scene: Any = None

    @property
    def key(self) -> ImageKey:
        return ImageKey(str(self.view.value), bool(self.show_grid.value), bool(self.show_noise.value))

    def handles(self) -> tuple[Any, ...]:
        """The page's controls (what :class:`~.controls.Controls` checks)."""
        return (
            self.view,
            self.show_perspective,
            self.show_grid,
            self.show_noise,
            self.layout,
            self.image_width,
            self.control_width,
            self.scene_rate,
            self.image.enlarge,
            self.image.shrink,
            self.gpu_hint.button,
        )


class PageDisplays:
    """The connected pages' displays: made at a page's connection (:meth:`attach`), dropped when
    it leaves (:meth:`detach`), drawn by the viewer (:meth:`draw`).

    ``size()``: the image size [px] now (a new page's blank image); ``guard(fn)``: the app's
    callback wrapper (a refusal shown, never a traceback); ``wake()``: the viewer draws at once;
    ``servo_perspective()``: whether the servo camera is the perspective one (every page then
    shows the perspective image); ``scene_hz``: a new page's 3D rate [Hz]."""

    def __init__(
        self,
        size: Callable[[], tuple[int, int]],
        jpeg_quality: int,
        places: Places,
        controls: Controls,
        guard: Callable[[Callable[[Any], None]], Callable[[Any], None]],
        wake: Callable[[], None],
        servo_perspective: Callable[[], bool],
        scene_hz: float,
    ) -> None:
        self.size, self.jpeg_quality, self.places, self.scene_hz = size, jpeg_quality, places, scene_hz
        self._controls, self._guard, self._wake, self._servo_perspective = controls, guard, wake, servo_perspective
        self._pages: dict[int, PageDisplay] = {}
        self._lock = threading.Lock()
        #: bench hook: called with the bytes of each image encoded for the pages
        self.on_push: Callable[[bytes], None] | None = None
        self.preview: viser.GuiImageHandle | None = None
        self._preview_t = -float("inf")
        #: the image view a new page starts with (:meth:`show_view`)
        self.initial_view = IMAGE_VIEWS[0]

    @staticmethod
    def make_preview(gui: viser.GuiApi, size: tuple[int, int], jpeg_quality: int) -> viser.GuiImageHandle:
        """The shared preview (see the module doc), made before anything else of the app: a new
        page's replay holds the GUI and scene messages in the order they were made, sent in
        windows of at most 128 messages, so it comes in the first one (its default order puts it
        above the status line, where the page's own image goes)."""
        w, h = size
        return gui.add_image(np.zeros((h, w, 3), np.uint8), label=None, format="jpeg", jpeg_quality=jpeg_quality)

    # ---- pages --------------------------------------------------------------------------------
    def attach(self, client: viser.ClientHandle) -> PageDisplay:
        page = PageDisplay(client, self.size(), self.jpeg_quality, self.places, self.scene_hz)
        c, g = self._controls, self._guard
        c.bind(page.scene_rate, Number(*SCENE_HZ_RANGE, "Hz"))
        c.bind(page.view, Choice(IMAGE_VIEWS))
        c.bind(page.layout, Choice(IMAGE_LAYOUTS))
        c.bind(page.image_width, Number(*LARGE_IMAGE_WIDTH_RANGE, "px"))
        c.bind(page.control_width, Number(*CONTROL_WIDTH_RANGE, "px"))
        for flag in (page.show_perspective, page.show_grid, page.show_noise):
            c.bind(flag, Flag())
        for h in (page.view, page.show_perspective, page.show_grid, page.show_noise):
            h.on_update(g(lambda e, p=page: self.changed(p)))
        page.layout.on_update(g(lambda e, p=page: p.image.set_layout(p.layout.value)))
        page.image.enlarge.on_click(g(lambda e, p=page: setattr(p.layout, "value", IMAGE_LAYOUTS[1])))
        page.image.shrink.on_click(g(lambda e, p=page: setattr(p.layout, "value", IMAGE_LAYOUTS[0])))
        page.image_width.on_update(g(lambda e, p=page: p.image.set_width(float(p.image_width.value))))
        page.control_width.on_update(
            g(lambda e, p=page: p.client.gui.main_panel.set_width(float(p.control_width.value)))
        )
        page.scene_rate.on_update(lambda e, p=page: p.gpu_hint.follow(float(p.scene_rate.value)))
        page.gpu_hint.button.on_click(g(lambda e, p=page: setattr(p.scene_rate, "value", NO_GPU_SCENE_HZ)))
        page.gpu_hint.follow(float(page.scene_rate.value))
        page.view.value = self.initial_view
        if self.initial_view != IMAGE_VIEWS[0]:  # on the tracker's view because the features are tracked
            page.view_before_tracked = IMAGE_VIEWS[0]
        self._follow(page)
        if self.preview is not None:  # this page has its own image now: the preview hidden for it alone
            client.gui._websock_interface.queue_message(GuiUpdateMessage(self.preview._impl.uuid, {"visible": False}))
        with self._lock:
            self._pages[client.client_id] = page
        self._wake()
        return page

    def detach(self, client: viser.ClientHandle) -> None:
        with self._lock:
            page = self._pages.pop(client.client_id, None)
        if page is not None:
            for h in page.handles():
                self._controls.unbind(h)

    def of(self, client_id: int) -> PageDisplay | None:
        """A page's display (None: not connected, or not attached yet)."""
        with self._lock:
            return self._pages.get(client_id)

    def key_of(self, client: Any) -> ImageKey:
        """The image a page shows (:data:`DEFAULT_KEY` for none)."""
        page = self.of(getattr(client, "client_id", -1))
        return page.key if page is not None else DEFAULT_KEY

    def pages(self) -> list[PageDisplay]:
        with self._lock:
            return list(self._pages.values())

    def any_dirty(self) -> bool:
        return any(p.dirty for p in self.pages())

    def changed(self, page: PageDisplay) -> None:
        """A page's image choice changed: its images again (also while paused)."""
        self._follow(page)
        page.dirty = True
        self._wake()

    def show_view(self, view: str) -> None:
        """Every page turns to the image view ``view``, and each new page starts with it (the camera
        view when the features become tracked: the tracker's image)."""
        self.initial_view = view
        for page in self.pages():
            page.view.value = view  # (its update callback draws it again)

    def follow_tracked(self, tracked: bool) -> None:
        """The features became tracked: every page shows the tracker's image (:meth:`show_view`);
        they no longer are: new pages start with the default view again, and each page the app had
        turned goes back to the view it showed (one still on ``camera``: a page whose user chose
        another view since, or chose ``camera`` before, keeps it)."""
        if tracked:
            for page in self.pages():
                if page.view.value != "camera":
                    page.view_before_tracked = str(page.view.value)
            self.show_view("camera")
            return
        self.initial_view = IMAGE_VIEWS[0]
        for page in self.pages():
            before, page.view_before_tracked = page.view_before_tracked, None
            if before is not None and page.view.value == "camera":
                page.view.value = before

    def follow_servo_camera(self) -> None:
        """The servo camera changed: every page shows or hides its perspective image."""
        for page in self.pages():
            self.changed(page)

    def _follow(self, page: PageDisplay) -> None:
        page.perspective.visible = bool(page.show_perspective.value) or self._servo_perspective()

    # ---- drawing ------------------------------------------------------------------------------
    def draw(
        self,
        new_state: bool,
        state: SessionState,
        render: Callable[[SessionState, ImageKey], np.ndarray],
        render_perspective: Callable[[SessionState], np.ndarray],
    ) -> int:
        """Push the images to the pages that need them (all on a ``new_state``, else those whose
        choices changed): one render and one encoding per distinct :class:`ImageKey`, one
        perspective image for all that show it. Returns the number of pages drawn."""
        pages = [p for p in self.pages() if new_state or p.dirty]
        groups: dict[ImageKey, list[PageDisplay]] = {}
        for p in pages:
            p.dirty = False  # before drawing: a change made meanwhile draws again at the next pass
            groups.setdefault(p.key, []).append(p)
        preview = self.preview is not None and new_state and time.monotonic() - self._preview_t >= PREVIEW_PERIOD_S
        if preview:
            groups.setdefault(DEFAULT_KEY, [])
        for key, group in groups.items():
            image = render(state, key)
            encoded = self._encode(image)
            for p in group:
                pushed(p.image.show, image, encoded)
            if preview and key == DEFAULT_KEY:
                assert self.preview is not None
                put_encoded(self.preview, image, encoded)
                self._preview_t = time.monotonic()
        shown = [p for p in pages if p.perspective.visible]
        if shown:
            image = render_perspective(state)
            encoded = self._encode(image)
            for p in shown:
                pushed(put_encoded, p.perspective, image, encoded)
        return len(pages)

    def _encode(self, image: np.ndarray) -> tuple[str, bytes]:
        encoded = encode(image, self.jpeg_quality)
        if self.on_push is not None:
            self.on_push(encoded[1])
        return encoded
