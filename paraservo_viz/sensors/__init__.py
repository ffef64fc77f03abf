"""Layer 2, sensors: camera models with their line features, interaction matrices, visibility,
degeneracy checks and simulated (noisy) measurement, behind one interface
(:class:`~paraservo_viz.sensors.base.LineSensor`).

* :mod:`.omni`: the paper's paracatadioptric sensor (features of eq. 17, L of eq. 18-21);
* :mod:`.perspective`: a pinhole camera with ViSP's (rho, theta) line features;
* :mod:`.noise`: the noise model of Section 4 and the constrained line-image fit.
* :func:`camera_sensor`: the one table from camera names (``omni``, ``perspective``) to sensors.

May import: numpy, :mod:`paraservo_viz.core`, :mod:`paraservo_viz.errors`. Nothing above.
"""

from .base import LineSensor, Measurement
from .factory import CAMERAS, camera_sensor
from .omni import OmniLineSensor
from .perspective import PerspectiveCamera, PerspectiveLineSensor

__all__ = [
    "CAMERAS",
    "LineSensor",
    "Measurement",
    "OmniLineSensor",
    "PerspectiveCamera",
    "PerspectiveLineSensor",
    "camera_sensor",
]
