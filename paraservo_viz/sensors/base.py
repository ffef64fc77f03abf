"""What the simulator needs from a camera + line-feature model (ViSP keeps camera and visual
feature apart the same way), and what a measurement gives.

All methods are vectorised over leading axes: n_c, u_c (..., N, 3) -> (..., N, ...), camera frame,
Pluecker coordinates (n [m], u unit).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..core.kernels import FloatArray


@dataclass(frozen=True)
class Measurement:
    """Features measured by the simulated sensor at one pose.

    ``s`` (N, k) features, k per line (2: the paper's ``(n_x, n_y)/(a_p n_z)`` [1/m], or the unified
    camera's ``(n_x, n_y)/n_z`` [1]; 3: the unified camera's sphere features h [1]); ``n_hat`` (N, 3)
    fitted unit normals (sign of the true n);
    ``pixels`` (N, M, 2) the (noisy) image points used, NaN where ``mask`` is False.
    """

    s: FloatArray
    n_hat: FloatArray
    pixels: FloatArray
    mask: NDArray[np.bool_]


class LineSensor(Protocol):
    """What the simulator needs from a camera + line-feature model."""

    #: "omni", "perspective": the camera, as the CLI and the app name it.
    name: str
    #: What ``measure`` measures from: "analytic" (the model + noisy arc points) or "image".
    feature_source: str

    def features(self, n: FloatArray, u: FloatArray) -> FloatArray:
        """s (..., N, k) of lines (n, u) in the camera frame (k features per line, 2 or 3)."""

    def interaction(self, n: FloatArray, u: FloatArray) -> FloatArray:
        """L (..., N, k, 6), ``s' = L T``."""

    def error(self, s: FloatArray, s_star: FloatArray) -> FloatArray:
        """s - s* (wrapping angles where features have them)."""

    def usable(
        self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """(ok, near_singular) per line: ok False = lost or degenerate, the step cannot be taken.

        ``ends`` (..., N, 2, 3): camera-frame end points of finite segments, None for infinite lines.
        """

    def check(self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None) -> list[str]:
        """Warnings for one pose (N lines); raises DegenerateGeometryError when a line is unusable."""

    def measure(
        self,
        n: FloatArray,
        u: FloatArray,
        noise_px: float,
        rng: np.random.Generator,
        points_per_line: int = 50,
        ends: FloatArray | None = None,
    ) -> Measurement:
        """Features measured from noisy image points of one pose."""
