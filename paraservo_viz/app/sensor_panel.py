"""The Sensor folder's camera model: paracatadioptric (the paper's), hyperbolic mirror (d, p) or
unified (xi), changed live: the session's scenario gets the new camera (s*, L* recomputed at the
current pose, recording kept), the image and the 3D mirror follow.

The image scale is kept across models: the unified camera's K (pixels per normalised unit) is the
paper's ``K diag(a_p, a_p, 1)`` (the same pixels at xi = 1, ``UnifiedCamera.from_paracatadioptric``),
so only the mirror's shape changes the picture. The field of a new model is its default (the
direction imaged at r = 1.25: the paper's rim, 12.7 degrees below the horizon at xi = 1).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from ..core.camera import ParaCatadioptricCamera
from ..core.unified import XI_MAX, CentralCamera, UnifiedCamera, normalised_K
from ..errors import ScenarioError
from ..live.session import ServoSession

#: The camera models of the dropdown (a scenario file's ``camera.model``).
MODELS: tuple[str, ...] = ("paracatadioptric", "hyperbolic", "unified")
#: xi slider range (0 pinhole, < 1 hyperbolic, 1 parabolic, > 1 fisheye).
XI_RANGE = (0.0, 2.0)
#: Mirror parameters [m] accepted from the panel: foci distance d and p (latus rectum / 4).
D_RANGE = (1e-3, 1.0)
P_RANGE = (1e-4, 1.0)


def model_of(camera: CentralCamera) -> str:
    """The dropdown entry of a camera."""
    if isinstance(camera, ParaCatadioptricCamera):
        return "paracatadioptric"
    return "hyperbolic" if camera.mirror is not None else "unified"


def build_camera(model: str, xi: float, d: float, p: float, K: np.ndarray, size: tuple[int, int]) -> CentralCamera:
    """The camera of the panel's values; ScenarioError naming the control for a bad value."""
    if model == "paracatadioptric":
        a_p = 2.0 * p
        return ParaCatadioptricCamera(p=p, K=K @ np.diag([1.0 / a_p, 1.0 / a_p, 1.0]), image_size=size)
    if model == "hyperbolic":
        return UnifiedCamera.hyperbolic(d, p, K=K, image_size=size)
    if model == "unified":
        return UnifiedCamera(xi, K=K, image_size=size)
    raise ScenarioError("camera model", f"must be one of {', '.join(MODELS)}, got {model!r}")


class SensorPanel:
    """Camera model controls inside the Sensor folder (call within ``gui.add_folder("Sensor")``)."""

    def __init__(
        self,
        gui: viser.GuiApi,
        session: ServoSession,
        on_camera_changed: Callable[[], None],
        guard: Callable[..., Callable[[Any], None]],
    ) -> None:
        self.session = session
        self._on_camera_changed = on_camera_changed
        cam = session.scenario.camera
        self.model = gui.add_dropdown("camera model", MODELS, initial_value=model_of(cam))
        self.xi = gui.add_slider("xi (unified model)", min=XI_RANGE[0], max=XI_RANGE[1], step=0.01, initial_value=0.8)
        self.d = gui.add_number("mirror foci distance d [m]", 0.1, min=D_RANGE[0], max=D_RANGE[1], step=0.001)
        self.p = gui.add_number("mirror p [m] (latus rectum / 4)", 0.025, min=P_RANGE[0], max=P_RANGE[1], step=0.001)
        self.info = gui.add_markdown("")
        for handle in (self.model, self.xi, self.d, self.p):
            handle.on_update(guard(self._changed, refused="Refused: camera unchanged"))
        self.sync()

    def _changed(self, event: Any) -> None:
        if getattr(event, "client", None) is None:  # set by the server itself (sync)
            return
        try:
            sc = self.session.scenario
            xi, d, p = float(self.xi.value), float(self.d.value), float(self.p.value)
            for name, v, (lo, hi) in (("xi", xi, XI_RANGE), ("d", d, D_RANGE), ("p", p, P_RANGE)):
                if not lo <= v <= hi:
                    raise ScenarioError(name, f"must be in [{lo:g}, {hi:g}], got {v:g}")
            cam = build_camera(self.model.value, xi, d, p, normalised_K(sc.camera), sc.camera.image_size)
            self.session.update(camera=cam)
        except BaseException:
            self.sync()  # the controls snap back to the session's camera
            raise
        self._on_camera_changed()
        self.sync()

    def sync(self) -> None:
        """Show the session's camera (after a load, a refusal, or for a page opened late: GUI
        values are the server's, so every page sees them)."""
        cam = self.session.scenario.camera
        model = model_of(cam)
        self.model.value = model
        if isinstance(cam, UnifiedCamera):
            self.xi.max = max(XI_RANGE[1], min(cam.xi, XI_MAX))
            self.xi.value = round(cam.xi, 6)
            if cam.mirror is not None:
                self.d.value, self.p.value = cam.mirror
        else:
            self.p.value = cam.p
            self.xi.value = 1.0
        self.xi.visible = model == "unified"
        self.d.visible = model == "hyperbolic"
        self.p.visible = model != "unified"
        self.info.content = _describe(cam)


def _describe(camera: CentralCamera) -> str:
    if isinstance(camera, ParaCatadioptricCamera):
        return f"parabolic mirror, a_p = {camera.a_p:g} m (xi = 1)"
    field = f"field {camera.field_deg:.1f} deg, blind {camera.blind_deg:.1f} deg"
    return f"{camera.kind}, xi = {camera.xi:.4g}; {field}"
