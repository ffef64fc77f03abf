"""The one table from camera names to analytic line sensors (the image-measured variant is built on
top of it by :func:`paraservo_viz.imaging.image_sensor.make_sensor`)."""

from __future__ import annotations

from ..core.unified import CentralCamera, UnifiedCamera
from ..errors import ScenarioError
from .base import LineSensor
from .omni import OmniLineSensor
from .perspective import PerspectiveCamera, PerspectiveLineSensor
from .unified import UnifiedLineSensor

#: The servo cameras: the scenario's own central camera, or a pinhole camera at the same place.
CAMERAS: tuple[str, ...] = ("omni", "perspective")
#: Default horizontal field of view of the perspective camera [deg].
DEFAULT_FOV_DEG = 100.0


def camera_sensor(name: str, camera: CentralCamera, fov_deg: float = DEFAULT_FOV_DEG) -> LineSensor:
    """The analytic sensor of camera ``name``: ``omni`` = the scenario's own central ``camera``
    (whatever its model) with its features: the paper's eq. (17) for a
    :class:`ParaCatadioptricCamera`, ``s = (n_x, n_y)/n_z`` for a :class:`UnifiedCamera`;
    ``perspective`` = a pinhole camera of horizontal field of view ``fov_deg`` [deg] and the same
    image size, with (rho, theta) features."""
    if name == "omni":
        if isinstance(camera, UnifiedCamera):
            return UnifiedLineSensor(camera, name="omni")
        return OmniLineSensor(camera)
    if name == "perspective":
        return PerspectiveLineSensor(PerspectiveCamera(fov_deg=fov_deg, image_size=camera.image_size))
    raise ScenarioError("camera", f"must be one of {', '.join(CAMERAS)}, got {name!r}")
