"""Layer 2, sensors: camera models with their line features, interaction matrices, visibility,
degeneracy checks and simulated (noisy) measurement, behind one interface
(:class:`~paraservo_viz.sensors.base.LineSensor`).

* :mod:`.omni`: the paper's paracatadioptric sensor (features of eq. 17, L of eq. 18-21);
* :mod:`.unified`: any central camera of the unified (xi) model, features ``(n_x, n_y)/n_z`` or
  the sphere normal h;
* :mod:`.perspective`: a pinhole camera with ViSP's (rho, theta) line features;
* :mod:`.noise`: the noise model of Section 4 and the constrained line-image fit.
* :func:`camera_sensor`: the one table from camera names (``omni``: the scenario's own central
  camera, whatever its model; ``perspective``) to sensors.

May import: numpy, :mod:`paraservo_viz.core`, :mod:`paraservo_viz.errors`. Nothing above.
"""

from .base import LineSensor, Measurement
from .factory import CAMERAS, CentralCamera, camera_sensor
from .omni import OmniLineSensor
from .perspective import PerspectiveCamera, PerspectiveLineSensor
from .unified import UnifiedLineSensor

__all__ = [
    "CAMERAS",
    "CentralCamera",
    "LineSensor",
    "Measurement",
    "OmniLineSensor",
    "PerspectiveCamera",
    "PerspectiveLineSensor",
    "UnifiedLineSensor",
    "camera_sensor",
]
