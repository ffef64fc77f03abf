"""Layer 2, sensors: camera models with their line features, interaction matrices, visibility,
degeneracy checks and simulated (noisy) measurement, behind one interface
(:class:`~paraservo_viz.sensors.base.LineSensor`).

* :mod:`.omni`: the paper's paracatadioptric sensor (features of eq. 17, L of eq. 18-21);
* :mod:`.unified`: any central camera of the unified (xi) model, features ``(n_x, n_y)/n_z`` or
  the sphere normal h;
* :mod:`.perspective`: a pinhole camera with ViSP's (rho, theta) line features;
* :mod:`.noise`: the noise model of Section 4 and the constrained line-image fit.
* :func:`camera_sensor`: the one table from camera names (``omni``: the scenario's own central
  camera, whatever its model, with its ``feature_set``; ``perspective``) to sensors;
* :class:`~.base.FeatureUnits`: what a sensor's features are (k per line, units), one per sensor
  (``sensor.feature_units``), used by the recording, the exports, the figures and the plots.

May import: numpy, :mod:`paraservo_viz.core`, :mod:`paraservo_viz.errors`. Nothing above.
"""

from .base import (
    NORMAL_RATIO_FEATURES,
    PARACATADIOPTRIC_FEATURES,
    RHO_THETA_FEATURES,
    SPHERE_FEATURES,
    FeatureUnits,
    LineSensor,
    Measurement,
    feature_normals,
)
from .factory import CAMERAS, CentralCamera, camera_sensor, check_feature_set
from .omni import OmniLineSensor
from .perspective import PerspectiveCamera, PerspectiveLineSensor
from .unified import UnifiedLineSensor

__all__ = [
    "CAMERAS",
    "NORMAL_RATIO_FEATURES",
    "PARACATADIOPTRIC_FEATURES",
    "RHO_THETA_FEATURES",
    "SPHERE_FEATURES",
    "CentralCamera",
    "FeatureUnits",
    "LineSensor",
    "Measurement",
    "OmniLineSensor",
    "PerspectiveCamera",
    "PerspectiveLineSensor",
    "UnifiedLineSensor",
    "camera_sensor",
    "check_feature_set",
    "feature_normals",
]
