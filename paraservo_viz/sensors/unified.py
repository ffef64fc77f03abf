"""Line sensor of the unified central camera (:class:`~paraservo_viz.core.unified.UnifiedCamera`,
any xi), behind :class:`~paraservo_viz.sensors.base.LineSensor`.

Feature sets (:mod:`paraservo_viz.core.unified_features`): ``normal_ratio``, s = (n_x, n_y)/n_z
(2 per line, L of eq. 18-21 with a_p = 1, undefined where n_z = 0), or ``sphere``, the unit normal
h = n/|n| (3 per line, L_h with a depth-free rotation block, defined for every n != 0).
Visibility: the camera's field as a d_z band (:mod:`paraservo_viz.core.arcs`).
Noisy measurement: points sampled evenly on each visible arc are projected (with the camera's
distortion), uniform noise in [-noise_px, noise_px] is added to each pixel coordinate, the points
are lifted back to the sphere (iterative undistortion), and the plane through the origin is fitted
(:func:`~paraservo_viz.sensors.noise.fit_line_normals`); the features are those of the fitted normal.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from ..core.arcs import segment_phi_range
from ..core.kernels import FloatArray
from ..core.unified import UnifiedCamera
from ..core.unified_features import (
    sphere_features,
    sphere_interaction,
    unified_line_features,
    unified_line_interaction,
)
from ..errors import ScenarioError
from ..inputs import describe
from .base import NORMAL_RATIO_FEATURES, SPHERE_FEATURES, FeatureUnits, Measurement
from .noise import measure_features
from .omni import check_lines, usable_lines

#: The selectable feature sets, and what each is (k per line, units).
FEATURE_SETS: dict[str, FeatureUnits] = {"normal_ratio": NORMAL_RATIO_FEATURES, "sphere": SPHERE_FEATURES}


@dataclass(frozen=True, eq=False)
class UnifiedLineSensor:
    """:class:`UnifiedCamera` + the features ``feature_set`` ("normal_ratio" or "sphere")."""

    camera: UnifiedCamera
    feature_set: str = "normal_ratio"
    name: str = "unified"
    feature_source: ClassVar[str] = "analytic"

    def __post_init__(self) -> None:
        if not isinstance(self.camera, UnifiedCamera):
            raise ScenarioError("camera", f"the unified sensor needs a UnifiedCamera, got {type(self.camera).__name__}")
        if not isinstance(self.feature_set, str) or self.feature_set not in FEATURE_SETS:
            raise ScenarioError(
                "sensor.features", f"must be one of {', '.join(FEATURE_SETS)}, got {describe(self.feature_set)}"
            )

    @property
    def feature_units(self) -> FeatureUnits:
        """``(n_x, n_y)/n_z`` [1] or h [1] (:data:`FEATURE_SETS`)."""
        return FEATURE_SETS[self.feature_set]

    @property
    def features_per_line(self) -> int:
        return self.feature_units.per_line

    def features(self, n: FloatArray, u: FloatArray) -> FloatArray:
        """s (..., N, 2) = (n_x, n_y)/n_z, or h (..., N, 3) = n/|n|."""
        return unified_line_features(n) if self.feature_set == "normal_ratio" else sphere_features(n)

    def interaction(self, n: FloatArray, u: FloatArray) -> FloatArray:
        """L (..., N, 2, 6), or L_h (..., N, 3, 6)."""
        return unified_line_interaction(n, u) if self.feature_set == "normal_ratio" else sphere_interaction(n, u)

    def error(self, s: FloatArray, s_star: FloatArray) -> FloatArray:
        return s - s_star

    @staticmethod
    def _phi_range(n: FloatArray, u: FloatArray, ends: FloatArray | None) -> FloatArray | None:
        return None if ends is None else segment_phi_range(n, u, ends[..., 0, :], ends[..., 1, :])

    def usable(
        self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        return usable_lines(self.camera, n, u, self._phi_range(n, u, ends), self.feature_set == "normal_ratio")

    def check(self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None) -> list[str]:
        """Fatal: a line through the viewpoint (n = 0), for the ratio features an interpretation
        plane through the mirror axis (n_z = 0), a line with no visible image. Warning: n_z/|n| <
        NZ_WARNING (:func:`~paraservo_viz.sensors.omni.check_lines`)."""
        axis = self.feature_set == "normal_ratio"
        return check_lines(
            self.camera, n, u, self._phi_range(n, u, ends), axis, centre="viewpoint", field="camera's field"
        )

    def measure(
        self,
        n: FloatArray,
        u: FloatArray,
        noise_px: float,
        rng: np.random.Generator,
        points_per_line: int = 50,
        ends: FloatArray | None = None,
    ) -> Measurement:
        """Noisy image points of each visible arc -> lift -> plane fit -> features of the fitted normal.

        (:func:`~paraservo_viz.sensors.noise.measure_features`). Points whose noisy pixel has no lift
        (outside the lift's domain for xi > 1, or where the distortion cannot be inverted) are
        dropped from the fit (``mask`` False).
        """
        return measure_features(
            self.camera, n, u, noise_px, rng, points_per_line, self._phi_range(n, u, ends), self.features_of_normals
        )

    def features_of_normals(self, n_hat: FloatArray) -> FloatArray:
        """The features of fitted normals (N, 3) (u does not enter either feature set)."""
        return unified_line_features(n_hat) if self.feature_set == "normal_ratio" else sphere_features(n_hat)
