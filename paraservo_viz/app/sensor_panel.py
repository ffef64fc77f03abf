"""The Sensor folder's camera model: paracatadioptric (the paper's), hyperbolic mirror (d, p) or
unified (xi), changed live: the session's scenario gets the new camera (s*, L* recomputed at the
current pose, recording kept), the image and the 3D mirror follow.

The image scale is kept across models: the unified camera's K (pixels per normalised unit) is the
paper's ``K diag(a_p, a_p, 1)`` (the same pixels at xi = 1, ``UnifiedCamera.from_paracatadioptric``),
so only the mirror's shape changes the picture. The field of a new model is its default (the
direction imaged at r = 1.25: the paper's rim, 12.7 degrees below the horizon at xi = 1).

The "features" dropdown picks the unified (and hyperbolic) camera's feature set live
(``session.update(feature_set=...)``): ``normal_ratio`` s = (n_x, n_y)/n_z [1] (2 per line) or
``sphere`` h = n/|n| [1] (3 per line; the recording starts anew, the plots get 3 series per line).
It is hidden for the paracatadioptric camera, whose features are the paper's (eq. 17). Switching a
sphere scenario to the paracatadioptric model goes back to normal_ratio (with a notification
saying so) rather than refusing the model: the user asked for that camera, and the paper's
camera has only one feature set, so there is nothing to choose; a refusal would make the user
change two controls in a set order for one intent.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from ..core.camera import ParaCatadioptricCamera
from ..core.unified import XI_MAX, CentralCamera, UnifiedCamera, model_summary, normalised_K
from ..errors import ScenarioError
from ..live.session import ServoSession
from ..sensors import PARACATADIOPTRIC_FEATURES, RHO_THETA_FEATURES, PerspectiveLineSensor, camera_sensor
from ..sensors.unified import FEATURE_SETS
from .controls import add_number_box, number_text

#: The camera models of the dropdown (a scenario file's ``camera.model``).
MODELS: tuple[str, ...] = ("paracatadioptric", "hyperbolic", "unified")
#: xi slider range (0 pinhole, < 1 hyperbolic, 1 parabolic, > 1 fisheye).
XI_RANGE = (0.0, 2.0)
#: Mirror parameters [m] accepted from the panel: foci distance d and p (latus rectum / 4).
D_RANGE = (1e-3, 1.0)
P_RANGE = (1e-4, 1.0)
#: The features dropdown: a scenario's ``feature_set`` -> the label shown (the unified camera's
#: feature sets, :data:`~paraservo_viz.sensors.unified.FEATURE_SETS`).
FEATURE_LABELS: dict[str, str] = {"normal_ratio": "normal ratio (n_x, n_y)/n_z", "sphere": "sphere h = n/|n|"}


def feature_set_of(label: str) -> str:
    """The ``feature_set`` of a features dropdown label; ScenarioError naming the label otherwise."""
    for feature_set, shown in FEATURE_LABELS.items():
        if shown == label:
            return feature_set
    raise ScenarioError("features", f"must be one of {', '.join(map(repr, FEATURE_LABELS.values()))}, got {label!r}")


def features_for(model: str, feature_set: str) -> str:
    """The feature set a camera of ``model`` servoes with when the scenario has ``feature_set``:
    the paracatadioptric camera has only ``normal_ratio`` (the paper's eq. 17), the unified and
    hyperbolic ones keep the scenario's."""
    return "normal_ratio" if model == "paracatadioptric" else feature_set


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
        confirm: Callable[[Any, str, str, Callable[[], None], Callable[[], None] | None], None],
        notify: Callable[[Any, str, str], None] | None = None,
    ) -> None:
        """``confirm(event, title, what, action, cancel)``: the app's question before a change that
        starts a new recording (:mod:`.confirm`); ``notify(client, title, body)``: a message to the
        page that made a change (here: the features set back to normal ratio for the
        paracatadioptric camera)."""
        self.session = session
        self._on_camera_changed = on_camera_changed
        self._confirm = confirm
        self._notify = notify
        cam = session.scenario.camera
        self.model = gui.add_dropdown("camera model", MODELS, initial_value=model_of(cam))
        self.xi = gui.add_slider("xi (unified model)", min=XI_RANGE[0], max=XI_RANGE[1], step=0.01, initial_value=0.8)
        self.d = add_number_box(gui, "mirror foci distance d", "m", 0.1, *D_RANGE)
        self.p = add_number_box(gui, "mirror p", "m", 0.025, *P_RANGE, "latus rectum / 4")
        self.features = gui.add_dropdown(
            "features",
            tuple(FEATURE_LABELS.values()),
            initial_value=FEATURE_LABELS[session.scenario.feature_set],
            hint="the omni camera's line features (the perspective servo camera has rho, theta)",
        )
        self.info = gui.add_markdown("")
        for handle in (self.model, self.xi, self.d, self.p):
            handle.on_update(guard(self._changed, refused="Refused: camera unchanged"))
        self.features.on_update(guard(self._features_changed, refused="Refused: features unchanged"))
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
            model = self.model.value
            cam = build_camera(model, xi, d, p, normalised_K(sc.camera), sc.camera.image_size)
            feature_set = features_for(model, sc.feature_set)
        except BaseException:
            self.sync()  # the controls snap back to the session's camera
            raise

        def apply() -> None:
            try:
                self.session.update(camera=cam, feature_set=feature_set)
            except BaseException:
                self.sync()
                raise
            self._on_camera_changed()
            self.sync()
            if feature_set != sc.feature_set and self._notify is not None:
                self._notify(
                    event.client,
                    f"Features: {FEATURE_LABELS[feature_set]}",
                    f"the {model} camera has only the paper's features (eq. 17); the {sc.feature_set} features "
                    "need the unified or hyperbolic model",
                )

        self._ask_if_new_recording(event, cam, feature_set, "Change the camera model?", apply)

    def _features_changed(self, event: Any) -> None:
        if getattr(event, "client", None) is None:  # set by the server itself (sync)
            return
        try:
            feature_set = feature_set_of(self.features.value)
        except BaseException:
            self.sync()
            raise
        if feature_set == self.session.scenario.feature_set:
            return

        def apply() -> None:
            try:
                self.session.update(feature_set=feature_set)
            finally:
                self.sync()  # the dropdown shows the session's features (the new ones, or the old on refusal)

        self._ask_if_new_recording(event, self.session.scenario.camera, feature_set, "Switch the features?", apply)

    def _ask_if_new_recording(
        self, event: Any, camera: CentralCamera, feature_set: str, title: str, apply: Callable[[], None]
    ) -> None:
        """``apply()`` at once when the servo's features per line stay (the recording is kept), else
        after the page's confirmation (the change starts a new recording: its columns differ);
        Cancel shows the session's camera and features again."""
        sensor = self.session.sensor
        if isinstance(sensor, PerspectiveLineSensor):  # (rho, theta) whatever the omni camera's features
            apply()
            return
        per_line = camera_sensor("omni", camera, feature_set=feature_set).features_per_line
        if per_line == sensor.features_per_line:
            apply()
        else:
            self._confirm(event, title, "Switch", apply, self.sync)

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
                self.d.value, self.p.value = (number_text(v) for v in cam.mirror)
        else:
            self.p.value = number_text(cam.p)
            self.xi.value = 1.0
        self.xi.visible = model == "unified"
        self.d.visible = model == "hyperbolic"
        self.p.visible = model != "unified"
        feature_set = self.session.scenario.feature_set
        self.features.value = FEATURE_LABELS[feature_set]
        self.features.visible = model != "paracatadioptric"
        sensor = self.session.sensor
        fov = float(sensor.camera.fov_deg) if isinstance(sensor, PerspectiveLineSensor) else None
        self.info.content = describe(cam, feature_set, fov)


def describe(camera: CentralCamera, feature_set: str = "normal_ratio", perspective_fov: float | None = None) -> str:
    """The panel's line under the controls: the camera, its field and its features (with units);
    ``perspective_fov`` [deg]: the servo runs on the perspective camera instead, whose features say so."""
    if isinstance(camera, ParaCatadioptricCamera):
        what, features = model_summary(camera), PARACATADIOPTRIC_FEATURES.definition
    else:
        field = f"field {camera.field_deg:.1f} deg, blind {camera.blind_deg:.1f} deg"
        what, features = f"{model_summary(camera)}; {field}", FEATURE_SETS[feature_set].definition
    if perspective_fov is not None:
        servo = f"the servo camera is the perspective one (fov {perspective_fov:g} deg)"
        return f"{what}  \n{servo}: {RHO_THETA_FEATURES.definition}"
    return f"{what}  \nfeatures: {features}"
