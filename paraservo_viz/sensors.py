"""Line sensors: a camera model with its line features, interaction matrix, visibility and
measurement, behind one interface (ViSP keeps camera and visual feature apart the same way).

* :class:`OmniLineSensor`: the paper's paracatadioptric camera and features s = (A3/A5, A4/A5).
* :class:`~paraservo_viz.perspective.PerspectiveLineSensor`: a pinhole camera with ViSP's
  (rho, theta) line features, for the comparison of issue 6.

All methods are vectorised over leading axes: n_c, u_c (..., N, 3) -> (..., N, ...).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from .camera import ParaCatadioptricCamera
from .errors import DegenerateGeometryError
from .features import line_features, line_interaction
from .lines import MIN_DISTANCE
from .measurement import Measurement, measure_features, segment_phi_range, visible

FloatArray = NDArray[np.float64]

#: n_z/|n| below this: the interpretation plane nearly contains the mirror axis (features blow up).
NZ_WARNING = 0.05
#: ... and below this the features are undefined: the step is refused.
NZ_FATAL = 1e-6


class LineSensor(Protocol):
    """What the simulator needs from a camera + line-feature model."""

    name: str

    def features(self, n: FloatArray, u: FloatArray) -> FloatArray:
        """s (..., N, 2) of lines (n, u) in the camera frame."""

    def interaction(self, n: FloatArray, u: FloatArray) -> FloatArray:
        """L (..., N, 2, 6), ``s' = L T``."""

    def error(self, s: FloatArray, s_star: FloatArray) -> FloatArray:
        """s - s* (wrapping angles where features have them)."""

    def usable(self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """(ok, near_singular) per line: ok False = lost or degenerate, the step cannot be taken.

        ``ends`` (..., N, 2, 3): camera-frame end points of finite segments, None for infinite lines.
        """

    def check(self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None) -> list[str]:
        """Warnings for one pose (N lines); raises DegenerateGeometryError when a line is unusable."""

    def measure(self, n: FloatArray, u: FloatArray, noise_px: float, rng: np.random.Generator, points_per_line: int = 50, ends: FloatArray | None = None) -> Measurement:
        """Features measured from noisy image points of one pose."""


def _line_distance_ratio(n: FloatArray, axis_component: FloatArray) -> tuple[FloatArray, FloatArray]:
    dist = np.sqrt(np.sum(n * n, axis=-1))
    return dist, np.abs(axis_component) / np.maximum(dist, 1e-300)


@dataclass(frozen=True, eq=False)
class OmniLineSensor:
    """The paper's sensor: :class:`ParaCatadioptricCamera` + features of eq. (17), L of eq. (18-21)."""

    camera: ParaCatadioptricCamera
    name: str = "omni"

    def features(self, n: FloatArray, u: FloatArray) -> FloatArray:
        return line_features(n, self.camera.a_p)

    def interaction(self, n: FloatArray, u: FloatArray) -> FloatArray:
        return line_interaction(n, u, self.camera.a_p)

    def error(self, s: FloatArray, s_star: FloatArray) -> FloatArray:
        return s - s_star

    @staticmethod
    def _phi_range(n: FloatArray, u: FloatArray, ends: FloatArray | None) -> FloatArray | None:
        return None if ends is None else segment_phi_range(n, u, ends[..., 0, :], ends[..., 1, :])

    def usable(self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        dist, ratio = _line_distance_ratio(n, n[..., 2])
        ok = (dist >= MIN_DISTANCE) & (ratio >= NZ_FATAL) & visible(self.camera, n, u, self._phi_range(n, u, ends))
        return ok, ratio < NZ_WARNING

    def check(self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None) -> list[str]:
        """Fatal: a line through the focus (n = 0), an interpretation plane through the mirror axis
        (n_z = 0), a line with no visible image. Warning: n_z/|n| < NZ_WARNING."""
        dist, ratio = _line_distance_ratio(n, n[:, 2])
        seen = visible(self.camera, n, u, self._phi_range(n, u, ends))
        if (dist < MIN_DISTANCE).any() or (ratio < NZ_FATAL).any() or not seen.all():
            for i in np.flatnonzero(dist < MIN_DISTANCE):
                raise DegenerateGeometryError("passes through the mirror focus (n = 0): its image is degenerate", int(i))
            for i in np.flatnonzero(ratio < NZ_FATAL):
                raise DegenerateGeometryError("interpretation plane contains the mirror axis (n_z = 0): s is undefined", int(i))
            for i in np.flatnonzero(~seen):
                raise DegenerateGeometryError("has no visible image (outside the mirror field or in the blind centre)", int(i))
        if not (ratio < NZ_WARNING).any():
            return []
        return [
            f"line {i}: interpretation plane near the mirror axis (n_z/|n| = {ratio[i]:.3g}), features ill-conditioned"
            for i in np.flatnonzero(ratio < NZ_WARNING)
        ]

    def measure(self, n: FloatArray, u: FloatArray, noise_px: float, rng: np.random.Generator, points_per_line: int = 50, ends: FloatArray | None = None) -> Measurement:
        return measure_features(self.camera, n, u, noise_px, rng, points_per_line, self._phi_range(n, u, ends))
