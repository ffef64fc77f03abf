"""The one table from camera names to analytic line sensors (the image-measured variant is built on
top of it by :func:`paraservo_viz.imaging.image_sensor.make_sensor`)."""

from __future__ import annotations

from ..core.camera import ParaCatadioptricCamera
from ..errors import ScenarioError
from .base import LineSensor
from .omni import OmniLineSensor
from .perspective import PerspectiveCamera, PerspectiveLineSensor

#: The servo cameras: the scenario's paracatadioptric one, or a pinhole camera at the same place.
CAMERAS: tuple[str, ...] = ("omni", "perspective")
#: Default horizontal field of view of the perspective camera [deg].
DEFAULT_FOV_DEG = 100.0


def camera_sensor(name: str, camera: ParaCatadioptricCamera, fov_deg: float = DEFAULT_FOV_DEG) -> LineSensor:
    """The analytic sensor of camera ``name``: ``omni`` = ``camera`` with the paper's features;
    ``perspective`` = a pinhole camera of horizontal field of view ``fov_deg`` [deg] and the same
    image size, with (rho, theta) features."""
    if name == "omni":
        return OmniLineSensor(camera)
    if name == "perspective":
        return PerspectiveLineSensor(PerspectiveCamera(fov_deg=fov_deg, image_size=camera.image_size))
    raise ScenarioError("camera", f"must be one of {', '.join(CAMERAS)}, got {name!r}")
