"""The image-measured line sensor and the one factory that chooses a scenario's sensor.

:class:`ImageLineSensor` is the paper's omni sensor whose features are measured from the rendered
image itself (:mod:`.image_features`: the lines-only image, line pixels by colour, RANSAC and the
constrained fit), with the Section 4 pixel noise applied to the drawn curves;
:class:`ImageUnifiedLineSensor` the same for a unified (xi) camera, with its feature set.

:func:`make_sensor` maps a scenario and a camera name to its sensor: the camera table of
:func:`paraservo_viz.sensors.camera_sensor`, measured analytically or from the image as the
scenario's ``feature_source`` says. The CLI, the live session and the app build every sensor here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..core.kernels import FloatArray
from ..core.unified import CentralCamera
from ..errors import DegenerateGeometryError, ScenarioError
from ..sensors import (
    LineSensor,
    Measurement,
    OmniLineSensor,
    PerspectiveLineSensor,
    UnifiedLineSensor,
    camera_sensor,
)
from ..sensors.factory import DEFAULT_FOV_DEG
from .image_features import measure_features_from_image
from .tracker_sensor import tracked_sensor

if TYPE_CHECKING:
    from ..scenario import Scenario


class _MeasuredFromImage:
    """``measure`` of the image sensors: features extracted from the rendered image of the lines."""

    feature_source: ClassVar[str] = "image"
    camera: CentralCamera

    def _normal_features(self) -> Callable[[FloatArray], FloatArray] | None:
        """Features of fitted normals (None: the paper's eq. 17)."""
        return None

    def measure(
        self,
        n: FloatArray,
        u: FloatArray,
        noise_px: float,
        rng: np.random.Generator,
        points_per_line: int = 50,
        ends: FloatArray | None = None,
    ) -> Measurement:
        """Features of the lines (n, u) (camera frame) measured from their rendered image with
        ``noise_px`` [px] of vertex noise (``points_per_line`` does not apply: every line pixel counts).
        Raises DegenerateGeometryError for a line with too few pixels."""
        meas = measure_features_from_image(
            self.camera, n, u, rng, noise_px=noise_px, segments_c=ends, features=self._normal_features()
        )
        return _checked(meas)


@dataclass(frozen=True, eq=False)
class ImageLineSensor(_MeasuredFromImage, OmniLineSensor):
    """:class:`OmniLineSensor` whose ``measure`` extracts the features from the rendered image."""


@dataclass(frozen=True, eq=False)
class ImageUnifiedLineSensor(_MeasuredFromImage, UnifiedLineSensor):
    """:class:`UnifiedLineSensor` (any xi, distortion, either feature set) whose ``measure`` extracts
    the features from the rendered image, with this sensor's features of the fitted normals."""

    def _normal_features(self) -> Callable[[FloatArray], FloatArray] | None:
        return self.features_of_normals


def _checked(meas: Measurement) -> Measurement:
    """``meas``, or DegenerateGeometryError for the first line whose features are not finite."""
    for i in np.flatnonzero(~np.all(np.isfinite(meas.s), axis=-1)):
        raise DegenerateGeometryError("too few image pixels to measure its conic", int(i))
    return meas


def make_sensor(scenario: Scenario, camera: str = "omni", fov_deg: float = DEFAULT_FOV_DEG) -> LineSensor:
    """The sensor of ``scenario`` for servo camera ``camera`` (``omni`` or ``perspective``, field
    of view ``fov_deg`` [deg]), measuring the scenario's ``feature_source``; the omni camera with
    the scenario's ``feature_set``."""
    sensor = camera_sensor(camera, scenario.camera, fov_deg, scenario.feature_set)
    if scenario.feature_source == "analytic":
        return sensor
    if scenario.feature_source == "tracked":
        return tracked_sensor(sensor, scenario)
    if isinstance(sensor, UnifiedLineSensor):  # the scenario's own unified camera
        return ImageUnifiedLineSensor(sensor.camera, sensor.feature_set, sensor.name)
    if not isinstance(sensor, OmniLineSensor):
        raise ScenarioError("features", f"features from the image need the omni camera, not {camera}")
    return ImageLineSensor(scenario.camera)


def sensor_like(sensor: LineSensor, scenario: Scenario) -> LineSensor:
    """:func:`make_sensor` for ``scenario`` with the camera (and field of view) of ``sensor``."""
    fov = sensor.camera.fov_deg if isinstance(sensor, PerspectiveLineSensor) else DEFAULT_FOV_DEG
    return make_sensor(scenario, sensor.name, fov)
