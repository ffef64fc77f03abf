"""The app's image view (issue 21): the schematic omnidirectional image or the camera image.

"image view" (beside the image): ``schematic`` (today's image: the mirror field and the lines'
conics) or ``camera``: the image the camera would deliver of the scenario's scene at the current
pose (:class:`~paraservo_viz.imaging.camera_image.CameraRenderer`: grey, with the scenario's
``imaging`` effects, the noise seeded by the step), with the current and desired conics and the
status line drawn over it. The renderer is built once per camera, lines, scene and imaging key
(the pixel rays are cached per camera), in the viewer thread.

With tracked features (feature source ``"tracked"``) the camera view shows what the tracker saw
(choosing that source turns every page's view to ``camera``): the image of the last measured step (the one
the servo rendered, kept by the sensor, else rendered again with the same noise seed) with the
fitted conics and the good and rejected sites over it
(:func:`~paraservo_viz.imaging.tracker_overlay.draw_tracked`); the Sensor folder's tracker panel
(:mod:`.tracker_panel`) re-initialises a line from two clicked points.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..imaging.camera_image import CameraRenderer
from ..imaging.omni import render_scenario
from ..imaging.style import RenderStyle
from ..imaging.tracker_overlay import draw_tracked
from ..live.session import ServoSession, SessionState
from .config import PANEL_FONT_SCALE
from .images import status_line
from .tracker_panel import TrackerPanel

IMAGE_VIEWS = ("schematic", "camera")
_BLACK = (0, 0, 0)
#: The overlays alone, on black (composited over the camera image by :func:`composite`).
OVERLAY_STYLE = RenderStyle(
    background=_BLACK,
    mirror_center=_BLACK,
    mirror_edge=_BLACK,
    mirror_behind_tint=_BLACK,
    rim_color=_BLACK,
    blind_color=_BLACK,
    blind_ring_color=_BLACK,
    show_horizon=False,
    show_grid=False,
    show_legend=False,
    show_trails=False,
    show_noise=False,
    show_estimated=False,
    show_feature_points=False,
    font_scale=PANEL_FONT_SCALE,
)
#: An overlay pixel this bright (its largest channel) covers the camera image fully.
OPAQUE_LEVEL = 160.0


def composite(grey: np.ndarray, overlay: np.ndarray) -> np.ndarray:
    """RGB uint8: the grey camera image under the overlays drawn on black (coverage from their brightness)."""
    base = np.repeat(grey[..., None], 3, axis=-1).astype(np.float32) if grey.ndim == 2 else grey.astype(np.float32)
    alpha = np.clip(overlay.max(axis=-1, keepdims=True) / OPAQUE_LEVEL, 0.0, 1.0)
    out = base * (1.0 - alpha) + overlay * np.minimum(1.0, alpha * 2.0)
    return np.clip(out, 0, 255).astype(np.uint8)


class CameraView:
    """The camera image of a session state (:meth:`render`), the tracker's view and its panel."""

    def __init__(self, session: ServoSession, on_tracked: Callable[[bool], None] | None = None) -> None:
        # the renderer and the tracker's panel; each page has its own "image view" (.page_display):
        # ``on_tracked(True)`` turns them to ``camera`` when the features become tracked,
        # ``on_tracked(False)`` when they no longer are (:meth:`sync`)
        self.session = session
        self.on_tracked = on_tracked
        self.tracker: TrackerPanel | None = None
        self._synced: tuple[str | None, int] = (None, -1)  # (feature source, lines) last followed
        self._key: tuple[Any, ...] | None = None
        self._renderer: CameraRenderer | None = None

    def add_tracker_panel(self, server: Any, guard: Any, notify: Any, frame_view: Any) -> TrackerPanel:
        """The tracker's controls (call inside the Sensor folder); its board shows :meth:`tracked_pair`."""
        self.tracker = TrackerPanel(server, self.session, guard, notify, self.tracked_pair, frame_view)
        server.on_client_disconnect(self.tracker.forget)
        return self.tracker

    def sync(self) -> None:
        """Follow the session (after a load, a change of feature source; also at each
        :meth:`render`, the viewer's): the view turns to ``camera`` when the features become tracked
        (and new pages start there only while they are), the tracker panel shows while they are."""
        sc = self.session.scenario
        key = (sc.feature_source, len(sc.lines))
        if key == self._synced:
            return
        was, now = self._synced[0] == "tracked", key[0] == "tracked"
        if was != now and self.on_tracked is not None:
            self.on_tracked(now)
        self._synced = key
        if self.tracker is not None:
            self.tracker.sync()

    def renderer(self, state: SessionState) -> CameraRenderer:
        sc = state.scenario
        key = (id(sc.camera), id(sc.lines), id(sc.scene), sc.imaging)
        if self._renderer is None or key != self._key:
            self._renderer, self._key = CameraRenderer(sc), key
        return self._renderer

    def render(self, state: SessionState) -> np.ndarray:
        """The camera image (H, W, 3) RGB at the state's pose, conics and status line over it; with
        tracked features, the tracker's view of the last measured step (:meth:`tracked`)."""
        self.sync()
        tracked = self.tracked(state)
        if tracked is not None:
            return tracked[0]
        grey = self.renderer(state).render(state.cMo, frame=state.k)
        overlay = render_scenario(state.scenario, state.cMo, style=OVERLAY_STYLE, status_text=status_line(state))
        return composite(grey, overlay)

    def tracked(self, state: SessionState) -> tuple[np.ndarray, np.ndarray] | None:
        """(RGB overlay, grey image) of what the tracker saw at the state's last measured step, or
        None when that step was not measured by the tracker."""
        last = state.last
        m = last.measurement if last is not None else None
        if m is None or m.good_sites is None:
            return None
        run = getattr(self.session.sensor, "run", None)
        grey = run.image_at(last.k) if run is not None else None
        if grey is None:  # the servo moved on: the same image again (same pose, same noise seed)
            grey = self.renderer(state).render(last.cMo, frame=last.k)
        return draw_tracked(grey, state.scenario.camera, m, status_line(state), PANEL_FONT_SCALE), grey

    def tracked_pair(self) -> tuple[np.ndarray, np.ndarray] | None:
        """:meth:`tracked` of the session's current state (the tracker panel's board)."""
        return self.tracked(self.session.state())
