"""The one table from camera names to analytic line sensors (the image-measured variant is built on
top of it by :func:`paraservo_viz.imaging.image_sensor.make_sensor`)."""

from __future__ import annotations

from ..core.unified import CentralCamera, UnifiedCamera
from ..errors import ScenarioError
from ..inputs import describe
from .base import LineSensor
from .omni import OmniLineSensor
from .perspective import PerspectiveCamera, PerspectiveLineSensor
from .unified import FEATURE_SETS, UnifiedLineSensor

#: The servo cameras: the scenario's own central camera, or a pinhole camera at the same place.
CAMERAS: tuple[str, ...] = ("omni", "perspective")
#: Default horizontal field of view of the perspective camera [deg].
DEFAULT_FOV_DEG = 100.0


def check_feature_set(feature_set: object, camera: CentralCamera) -> str:
    """``feature_set`` (the scenario's ``camera.feature_set``), refused (ScenarioError naming the key
    and the choices) unless one of :data:`~.unified.FEATURE_SETS`, and ``normal_ratio`` for the
    paper's paracatadioptric camera (its features are eq. 17's)."""
    if not isinstance(feature_set, str) or feature_set not in FEATURE_SETS:
        raise ScenarioError(
            "camera.feature_set", f"must be one of {', '.join(FEATURE_SETS)}, got {describe(feature_set)}"
        )
    if feature_set != "normal_ratio" and not isinstance(camera, UnifiedCamera):
        raise ScenarioError(
            "camera.feature_set",
            f"{feature_set!r} needs a unified or hyperbolic camera (camera.model): the paracatadioptric camera "
            "has only normal_ratio (the paper's eq. 17)",
        )
    return feature_set


def camera_sensor(
    name: str, camera: CentralCamera, fov_deg: float = DEFAULT_FOV_DEG, feature_set: str = "normal_ratio"
) -> LineSensor:
    """The analytic sensor of camera ``name``: ``omni`` = the scenario's own central ``camera``
    (whatever its model) with its features: the paper's eq. (17) for a
    :class:`ParaCatadioptricCamera`, for a :class:`UnifiedCamera` the ``feature_set`` (the
    scenario's ``camera.feature_set``): ``normal_ratio`` ``s = (n_x, n_y)/n_z`` or ``sphere`` h;
    ``perspective`` = a pinhole camera of horizontal field of view ``fov_deg`` [deg] and the same
    image size, with (rho, theta) features (``feature_set`` does not apply)."""
    if name == "omni":
        check_feature_set(feature_set, camera)
        if isinstance(camera, UnifiedCamera):
            return UnifiedLineSensor(camera, feature_set, name="omni")
        return OmniLineSensor(camera)
    if name == "perspective":
        return PerspectiveLineSensor(PerspectiveCamera(fov_deg=fov_deg, image_size=camera.image_size))
    raise ScenarioError("camera", f"must be one of {', '.join(CAMERAS)}, got {describe(name)}")
