"""A perspective (pinhole) camera with the classical line features, for comparison (issue 6).

The camera sits at the mirror focus and looks along +Z (the same frame as the omni sensor), so the
same scenario can be servoed by both. A line's image is ``x cos(theta) + y sin(theta) = rho`` in
normalised coordinates; from the interpretation-plane normal n (``n . (x, y, 1) = 0``):
``theta = atan2(n_y, n_x)``, ``rho = -n_z / sqrt(n_x^2 + n_y^2)``. The interaction matrix is the one
of ViSP's vpFeatureLine, with the plane ``A X + B Y + C Z + D = 0`` through the line that is
normal to ``P0 = u x n`` (the line's closest point): ``(A, B, C) = P0``, ``D = -|P0|^2``:

    lambda_rho   = (A rho cos(theta) + B rho sin(theta) + C) / D
    lambda_theta = (A sin(theta) - B cos(theta)) / D
    L_rho   = [lambda_rho cos, lambda_rho sin, -lambda_rho rho, (1 + rho^2) sin, -(1 + rho^2) cos, 0]
    L_theta = [lambda_theta cos, lambda_theta sin, -lambda_theta rho, -rho cos, -rho sin, -1]

(checked against finite differences in tests/sensors/test_perspective.py). A line is lost when no part
of it in front of the camera (Z >= 1 mm) images inside the frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.kernels import FloatArray
from ..core.lines import closest_point
from ..errors import DegenerateGeometryError, ScenarioError
from ..inputs import describe
from .base import RHO_THETA_FEATURES, FeatureUnits, Measurement
from .noise import fit_line_normals

#: Length [m] of the segment standing for an infinite line.
INFINITE_HALF_LENGTH = 1e3
NEAR_PLANE = 1e-3


@dataclass(frozen=True, eq=False)
class PerspectiveCamera:
    """Pinhole camera of horizontal field of view ``fov_deg`` and square pixels, principal point at the centre."""

    fov_deg: float = 90.0
    image_size: tuple[int, int] = (800, 800)
    K: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.fov_deg, (int, float)) and 1.0 <= self.fov_deg <= 170.0):
            raise ScenarioError("perspective.fov_deg", f"must be in [1, 170] degrees, got {describe(self.fov_deg)}")
        w, h = (int(v) for v in self.image_size)
        if not (16 <= w <= 8192 and 16 <= h <= 8192):
            raise ScenarioError(
                "perspective.image_size", f"must be [width, height] in 16..8192, got {describe(self.image_size)}"
            )
        f = (w / 2.0) / math.tan(math.radians(self.fov_deg) / 2.0)
        K = np.array([[f, 0.0, (w - 1) / 2.0], [0.0, f, (h - 1) / 2.0], [0.0, 0.0, 1.0]])
        K.setflags(write=False)
        object.__setattr__(self, "image_size", (w, h))
        object.__setattr__(self, "K", K)

    @property
    def frame(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the image in normalised coordinates."""
        w, h = self.image_size
        f, cx, cy = self.K[0, 0], self.K[0, 2], self.K[1, 2]
        return (-0.5 - cx) / f, (w - 0.5 - cx) / f, (-0.5 - cy) / f, (h - 0.5 - cy) / f

    def project(self, X: ArrayLike) -> FloatArray:
        """Camera-frame points (..., 3) -> pixels (..., 2); NaN behind the near plane."""
        X = np.asarray(X, dtype=float)
        z = np.where(X[..., 2] >= NEAR_PLANE, X[..., 2], np.nan)
        xy = X[..., :2] / z[..., None]
        return xy * self.K[0, 0] + self.K[:2, 2]

    def lift(self, uv: ArrayLike) -> FloatArray:
        """Pixels (..., 2) -> unit rays (..., 3)."""
        xy = (np.asarray(uv, dtype=float) - self.K[:2, 2]) / self.K[0, 0]
        d = np.concatenate([xy, np.ones(xy.shape[:-1] + (1,))], axis=-1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)


def rho_theta(n: ArrayLike) -> FloatArray:
    """Line features (rho, theta) (..., N, 2) of interpretation-plane normals n (..., N, 3)."""
    n = np.asarray(n, dtype=float)
    r = np.hypot(n[..., 0], n[..., 1])
    return np.stack([-n[..., 2] / r, np.arctan2(n[..., 1], n[..., 0])], axis=-1)


def rho_theta_interaction(n: ArrayLike, u: ArrayLike) -> FloatArray:
    """vpFeatureLine's interaction matrix (..., N, 2, 6) of the lines (n, u) (camera frame)."""
    n = np.asarray(n, dtype=float)
    rho, theta = np.moveaxis(rho_theta(n), -1, 0)
    P0 = closest_point(n, u)
    A, B, C = P0[..., 0], P0[..., 1], P0[..., 2]
    D = -np.sum(P0 * P0, axis=-1)
    c, s = np.cos(theta), np.sin(theta)
    l_rho = (A * rho * c + B * rho * s + C) / D
    l_theta = (A * s - B * c) / D
    r2 = 1.0 + rho * rho
    zero = np.zeros_like(rho)
    L_rho = np.stack([l_rho * c, l_rho * s, -l_rho * rho, r2 * s, -r2 * c, zero], axis=-1)
    L_theta = np.stack([l_theta * c, l_theta * s, -l_theta * rho, -rho * c, -rho * s, zero - 1.0], axis=-1)
    return np.stack([L_rho, L_theta], axis=-2)


def image_segment(
    camera: PerspectiveCamera, n: ArrayLike, u: ArrayLike, ends: FloatArray | None = None
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Normalised end points (..., N, 2, 2) of the part of each line seen inside the frame.

    The 3D segment (``ends`` (..., N, 2, 3), or +-1 km about P0 for an infinite line: ``ends``
    None, or a NaN row of ``ends`` for the infinite lines among segments) is clipped
    to Z >= 1 mm, projected, and clipped to the frame (Liang-Barsky). Returns the end points and
    a mask of lines with a visible part.
    """
    n = np.asarray(n, dtype=float)
    u = np.asarray(u, dtype=float)
    infinite = None if ends is None else np.isnan(ends[..., 0, 0]) | np.isnan(ends[..., 1, 0])
    if ends is None or infinite.all():
        P0 = closest_point(n, u)
        P1, P2 = P0 - INFINITE_HALF_LENGTH * u, P0 + INFINITE_HALF_LENGTH * u
    else:
        P1, P2 = ends[..., 0, :], ends[..., 1, :]
        if infinite.any():  # the infinite lines of a mix (NaN rows): +-1 km about P0
            P0 = closest_point(n, u)
            far = infinite[..., None]
            P1 = np.where(far, P0 - INFINITE_HALF_LENGTH * u, P1)
            P2 = np.where(far, P0 + INFINITE_HALF_LENGTH * u, P2)
    z1, z2 = P1[..., 2], P2[..., 2]
    dz = z2 - z1
    safe = np.where(dz == 0, 1.0, dz)
    t_near = (NEAR_PLANE - z1) / safe  # where Z crosses the near plane
    t0 = np.where((dz > 0) & (z1 < NEAR_PLANE), t_near, 0.0)
    t1 = np.where((dz < 0) & (z2 < NEAR_PLANE), t_near, 1.0)
    front = (np.maximum(z1, z2) >= NEAR_PLANE) & (t0 < t1)
    A = P1 + t0[..., None] * (P2 - P1)
    B = P1 + t1[..., None] * (P2 - P1)
    a = A[..., :2] / np.maximum(A[..., 2:3], NEAR_PLANE)
    b = B[..., :2] / np.maximum(B[..., 2:3], NEAR_PLANE)
    d = b - a
    lo, hi = 0.0 * d[..., 0], 1.0 + 0.0 * d[..., 0]
    x0, x1, y0, y1 = camera.frame
    for p, q in (
        (-d[..., 0], a[..., 0] - x0),
        (d[..., 0], x1 - a[..., 0]),
        (-d[..., 1], a[..., 1] - y0),
        (d[..., 1], y1 - a[..., 1]),
    ):
        with np.errstate(divide="ignore", invalid="ignore"):
            r = q / p
        lo = np.where(p < 0, np.maximum(lo, r), lo)
        hi = np.where(p > 0, np.minimum(hi, r), hi)
        front &= ~((p == 0) & (q < 0))
    seen = front & (lo < hi)
    seg = np.stack([a + lo[..., None] * d, a + hi[..., None] * d], axis=-2)
    return seg, seen


@dataclass(frozen=True, eq=False)
class PerspectiveLineSensor:
    """Pinhole camera + (rho, theta) line features; a line that leaves the frame is lost."""

    camera: PerspectiveCamera = field(default_factory=PerspectiveCamera)
    name: str = "perspective"
    feature_source: ClassVar[str] = "analytic"
    #: (rho [1], theta [rad]), 2 per line
    feature_units: ClassVar[FeatureUnits] = RHO_THETA_FEATURES
    features_per_line: ClassVar[int] = 2

    def features(self, n: FloatArray, u: FloatArray) -> FloatArray:
        return rho_theta(n)

    def interaction(self, n: FloatArray, u: FloatArray) -> FloatArray:
        return rho_theta_interaction(n, u)

    def error(self, s: FloatArray, s_star: FloatArray) -> FloatArray:
        e = np.asarray(s, dtype=float) - s_star
        e[..., 1::2] = (e[..., 1::2] + np.pi) % (2.0 * np.pi) - np.pi  # theta differences in [-pi, pi)
        return e

    def usable(
        self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        _, seen = image_segment(self.camera, n, u, ends)
        r = np.hypot(n[..., 0], n[..., 1]) / np.maximum(np.linalg.norm(n, axis=-1), 1e-300)
        return seen & (r > 1e-9), r < 1e-3

    def check(self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None) -> list[str]:
        ok, _ = self.usable(n, u, ends)
        for i in np.flatnonzero(~ok):
            raise DegenerateGeometryError("lost: its image left the perspective camera's field of view", int(i))
        return []

    def measure(
        self,
        n: FloatArray,
        u: FloatArray,
        noise_px: float,
        rng: np.random.Generator,
        points_per_line: int = 50,
        ends: FloatArray | None = None,
    ) -> Measurement:
        seg, seen = image_segment(self.camera, n, u, ends)
        w = np.linspace(0.0, 1.0, points_per_line)[None, :, None]
        xy = seg[:, :1] + w * (seg[:, 1:] - seg[:, :1])
        uv = xy * self.camera.K[0, 0] + self.camera.K[:2, 2]
        if noise_px > 0:
            uv = uv + rng.uniform(-noise_px, noise_px, size=uv.shape)
        mask = np.broadcast_to(seen[:, None], uv.shape[:2]).copy()
        n_hat = fit_line_normals(self.camera.lift(uv), mask)
        sign = np.sign(np.sum(n_hat * n, axis=-1))
        n_hat = n_hat * np.where(sign == 0, 1.0, sign)[:, None]
        return Measurement(s=rho_theta(n_hat), n_hat=n_hat, pixels=np.where(mask[..., None], uv, np.nan), mask=mask)
