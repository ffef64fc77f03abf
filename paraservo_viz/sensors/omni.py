"""The paper's line sensor: the paracatadioptric camera with the features s = (A3/A5, A4/A5) of
eq. (17), their interaction matrix (eq. 18-21), visibility, degeneracy checks and the noisy
measurement of Section 4, behind :class:`~paraservo_viz.sensors.base.LineSensor`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from ..core.arcs import BandCamera, segment_phi_range, visible
from ..core.camera import ParaCatadioptricCamera
from ..core.features import line_features, line_interaction
from ..core.kernels import SCALAR_LINES, FloatArray, hypot3
from ..core.lines import MIN_DISTANCE
from ..errors import DegenerateGeometryError
from .base import PARACATADIOPTRIC_FEATURES, FeatureUnits, Measurement
from .noise import measure_features

#: n_z/|n| below this: the interpretation plane nearly contains the mirror axis (features blow up).
NZ_WARNING = 0.05
#: ... and below this the features are undefined: the step is refused.
NZ_FATAL = 1e-6


def distance_ratio(
    nx: FloatArray, ny: FloatArray, nz: FloatArray, axis_component: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """|n| [m] and |axis_component| / |n| from the components of n (arrays of any one shape).

    The squares are summed written out (not np.sum), so that one pose and a batch of poses,
    whose arrays are laid out differently, get the same bits (and :func:`_distance_ratio_scalar`
    the same for one line in Python floats).
    """
    dist = hypot3(nx, ny, nz)
    return dist, np.abs(axis_component) / np.maximum(dist, 1e-300)


def near_axis_ok(
    nx: FloatArray, ny: FloatArray, nz: FloatArray, axis: bool = True
) -> tuple[NDArray[np.bool_], FloatArray]:
    """The tests of :func:`usable_lines` other than visibility, on the components of n: ``|n| >=
    MIN_DISTANCE`` and (``axis``) ``n_z/|n| >= NZ_FATAL``; returns (ok, n_z/|n|, 1 without axis)."""
    dist, ratio = distance_ratio(nx, ny, nz, nz)
    if not axis:  # the sphere features have no n_z = 0 singularity
        ratio = np.ones_like(dist)
    return (dist >= MIN_DISTANCE) & (ratio >= NZ_FATAL), ratio


def _distance_ratio_scalar(nx: float, ny: float, nz: float, axis_component: float) -> tuple[float, float]:
    """:func:`distance_ratio` of one line in Python floats."""
    dist = math.sqrt((nx * nx + ny * ny) + nz * nz)
    return dist, abs(axis_component) / max(dist, 1e-300)


@dataclass(frozen=True, eq=False)
class OmniLineSensor:
    """The paper's sensor: :class:`ParaCatadioptricCamera` + features of eq. (17), L of eq. (18-21)."""

    camera: ParaCatadioptricCamera
    name: str = "omni"
    feature_source: ClassVar[str] = "analytic"
    features_per_line: ClassVar[int] = 2

    @property
    def feature_units(self) -> FeatureUnits:
        """s = (n_x, n_y)/(a_p n_z) [1/m], 2 per line, with this camera's a_p."""
        return PARACATADIOPTRIC_FEATURES.with_a_p(self.camera.a_p)

    def features(self, n: FloatArray, u: FloatArray) -> FloatArray:
        return line_features(n, self.camera.a_p)

    def interaction(self, n: FloatArray, u: FloatArray) -> FloatArray:
        return line_interaction(n, u, self.camera.a_p)

    def error(self, s: FloatArray, s_star: FloatArray) -> FloatArray:
        return s - s_star

    @staticmethod
    def _phi_range(n: FloatArray, u: FloatArray, ends: FloatArray | None) -> FloatArray | None:
        """The arc window of each line: its segment's, the whole arc (-pi/2, pi/2) for a NaN row of
        ``ends`` (an infinite line among segments), or None when every line is infinite."""
        return None if ends is None else segment_phi_range(n, u, ends[..., 0, :], ends[..., 1, :])

    def usable(
        self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        return usable_lines(self.camera, n, u, self._phi_range(n, u, ends))

    def check(self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None) -> list[str]:
        """Fatal: a line through the focus (n = 0), an interpretation plane through the mirror axis
        (n_z = 0), a line with no visible image. Warning: n_z/|n| < NZ_WARNING (:func:`check_lines`)."""
        return check_lines(self.camera, n, u, self._phi_range(n, u, ends))

    def measure(
        self,
        n: FloatArray,
        u: FloatArray,
        noise_px: float,
        rng: np.random.Generator,
        points_per_line: int = 50,
        ends: FloatArray | None = None,
    ) -> Measurement:
        return measure_features(self.camera, n, u, noise_px, rng, points_per_line, self._phi_range(n, u, ends))


def usable_lines(
    camera: BandCamera, n: FloatArray, u: FloatArray, phi_range: FloatArray | None, axis: bool = True
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """(ok, near_singular) per line of any central camera (any leading axes): ``|n| >= MIN_DISTANCE``,
    the arc (or segment, ``phi_range``) in the camera's field and, for features with the
    ``n_z = 0`` singularity (``axis``), ``n_z/|n| >= NZ_FATAL``; near_singular: ``n_z/|n| < NZ_WARNING``."""
    ok, ratio = near_axis_ok(n[..., 0], n[..., 1], n[..., 2], axis)
    return ok & visible(camera, n, u, phi_range), ratio < NZ_WARNING


def check_lines(
    camera: BandCamera,
    n: FloatArray,
    u: FloatArray,
    phi_range: FloatArray | None,
    axis: bool = True,
    centre: str = "mirror focus",
    field: str = "mirror field",
) -> list[str]:
    """The warnings of one pose (N, 3) of any central camera, or DegenerateGeometryError for the
    first unusable line (the tests of :func:`usable_lines`; ``centre`` and ``field`` name the
    projection centre and the field in the messages). A few lines: line by line in Python
    floats, the same bits."""
    n = np.asarray(n, dtype=float)
    if len(n) <= SCALAR_LINES:
        rows = n.tolist()
        dist, ratio = (list(c) for c in zip(*(_distance_ratio_scalar(x, y, z, z) for x, y, z in rows)))
        if not axis:
            ratio = [1.0] * len(rows)
        seen = visible(camera, n, u, phi_range).tolist()
        fatal = any(d < MIN_DISTANCE for d in dist) or any(r < NZ_FATAL for r in ratio) or not all(seen)
    else:
        ok, _ = usable_lines(camera, n, u, phi_range, axis)
        fatal = not ok.all()
        dist_a, ratio_a = distance_ratio(n[..., 0], n[..., 1], n[..., 2], n[..., 2])
        ratio_a = ratio_a if axis else np.ones_like(dist_a)
        dist, ratio, seen = dist_a.tolist(), ratio_a.tolist(), visible(camera, n, u, phi_range).tolist()
    if fatal:
        for i, d in enumerate(dist):
            if d < MIN_DISTANCE:
                raise DegenerateGeometryError(f"passes through the {centre} (n = 0): its image is degenerate", i)
        for i, r in enumerate(ratio):
            if r < NZ_FATAL:
                raise DegenerateGeometryError(
                    "interpretation plane contains the mirror axis (n_z = 0): s is undefined", i
                )
        raise DegenerateGeometryError(
            f"has no visible image (outside the {field} or in the blind centre)", seen.index(False)
        )
    return [
        f"line {i + 1}: interpretation plane near the mirror axis (n_z/|n| = {r:.3g}), features ill-conditioned"
        for i, r in enumerate(ratio)
        if r < NZ_WARNING
    ]
