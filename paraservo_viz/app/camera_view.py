"""The app's image view (issue 21): the schematic omnidirectional image or the camera image.

"image view" (beside the image): ``schematic`` (today's image: the mirror field and the lines'
conics) or ``camera``: the image the camera would deliver of the scenario's scene at the current
pose (:class:`~paraservo_viz.imaging.camera_image.CameraRenderer`: grey, with the scenario's
``imaging`` effects, the noise seeded by the step), with the current and desired conics and the
status line drawn over it. The renderer is built once per camera, lines, scene and imaging key
(the pixel rays are cached per camera), in the viewer thread.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..imaging.camera_image import CameraRenderer
from ..imaging.omni import render_scenario
from ..imaging.style import RenderStyle
from ..live.session import SessionState
from .images import status_line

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
    """The "image view" dropdown and the camera image of a session state (:meth:`render`)."""

    def __init__(self, gui: Any = None) -> None:
        # no ``gui``: the renderer only (the app's pages each have their own "image view": .page_display)
        self.choice = None if gui is None else gui.add_dropdown("image view", IMAGE_VIEWS, initial_value=IMAGE_VIEWS[0])
        self._key: tuple[Any, ...] | None = None
        self._renderer: CameraRenderer | None = None

    @property
    def active(self) -> bool:
        """Whether the camera image is the one shown."""
        return self.choice is not None and self.choice.value == "camera"

    def renderer(self, state: SessionState) -> CameraRenderer:
        sc = state.scenario
        key = (id(sc.camera), id(sc.lines), id(sc.scene), sc.imaging)
        if self._renderer is None or key != self._key:
            self._renderer, self._key = CameraRenderer(sc), key
        return self._renderer

    def render(self, state: SessionState) -> np.ndarray:
        """The camera image (H, W, 3) RGB at the state's pose, conics and status line over it."""
        grey = self.renderer(state).render(state.cMo, frame=state.k)
        overlay = render_scenario(state.scenario, state.cMo, style=OVERLAY_STYLE, status_text=status_line(state))
        return composite(grey, overlay)
