"""Paracatadioptric camera: parabolic mirror + orthographic camera (paper Section 2.1).

Point projection, eq. (3)-(4) (conventions in ``docs/conventions.md``):
``x = a_p X / (Z + rho)``, ``y = a_p Y / (Z + rho)``, ``rho = |X|``, ``a_p = 2 p``, and pixels
``u = K (x, y, 1)`` (eq. 1-2). The camera looks along +Z at the mirror: the image centre is the
direction +Z (where the camera sees itself), the horizon Z = 0 is the circle of radius ``a_p`` and
the direction -Z has no image.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ScenarioError
from ..inputs import describe
from .kernels import norm3

FloatArray = NDArray[np.float64]

#: Default scale of K: the horizon circle (Z = 0) is drawn at this radius in pixels.
HORIZON_RADIUS_PX = 300.0


def default_K(a_p: float, image_size: tuple[int, int]) -> FloatArray:
    """Square pixels, principal point at the image centre, horizon circle at 300 px radius."""
    w, h = image_size
    f = HORIZON_RADIUS_PX / a_p
    return np.array([[f, 0.0, (w - 1) / 2.0], [0.0, f, (h - 1) / 2.0], [0.0, 0.0, 1.0]])


#: Mirror parameter p [m] accepted: 0.1 mm (micro optics) to 1 m (a mirror 2 m across at the horizon).
P_RANGE = (1e-4, 1.0)
#: Radius of the horizon circle in pixels, ``K[i][i] * a_p`` [px], for each focal term: a real
#: sensor images its mirror between a pixel and a hundred thousand pixels wide.
HORIZON_PX_RANGE = (1.0, 1e5)
#: The rim is at most this many horizon radii out (rim_ratio 10 already sees 79 degrees below the horizon).
MAX_RIM_RATIO = 10.0
#: Image width and height [px].
IMAGE_SIZE_RANGE = (16, 8192)


def check_K(K: FloatArray, a_p: float = 1.0, unit: str = "the horizon circle (K[i][i] a_p)") -> None:
    """Intrinsics K [px per image unit] of any camera here: finite, upper triangular,
    ``K[2] = (0, 0, 1)``; each focal term with ``K[i][i] a_p`` in :data:`HORIZON_PX_RANGE` px
    (``a_p``: the image unit of the model, the paraboloid's a_p [m] or 1 for the unified model's
    normalised points; ``unit`` names that radius in the message); ``|skew| <= K[0][0]``
    (image axes at least 45 degrees apart). Raises ScenarioError naming the entry."""
    if K.shape != (3, 3) or not np.all(np.isfinite(K)):
        raise ScenarioError("camera.K", "must be a finite 3x3 matrix")
    if np.any(K[1, 0] != 0) or np.any(K[2, :2] != 0) or K[2, 2] != 1.0:
        raise ScenarioError("camera.K", "must be upper triangular with K[2] = (0, 0, 1)")
    lo, hi = HORIZON_PX_RANGE
    for i in (0, 1):
        f = float(K[i, i])
        if f <= 0:
            raise ScenarioError(f"camera.K[{i}][{i}]", f"focal length must be > 0 (K singular otherwise), got {f:g}")
        if not lo <= f * a_p <= hi:
            raise ScenarioError(
                f"camera.K[{i}][{i}]",
                f"focal length {f:g} puts {unit.replace('[i]', f'[{i}]')} at {f * a_p:.3g} px: "
                f"it must be {lo:g}..{hi:g} px",
            )
    if abs(K[0, 1]) > K[0, 0]:
        raise ScenarioError("camera.K[0][1]", f"skew {K[0, 1]:g} exceeds the focal length K[0][0] = {K[0, 0]:g}")


def _float(v: object, where: str) -> float:
    """``float(v)``, or a ScenarioError naming ``where`` (not a number, or an int beyond the float range)."""
    try:
        return float(v)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise ScenarioError(where, f"must be a number in the float range, got {describe(v)}") from None


@dataclass(frozen=True, eq=False)
class ParaCatadioptricCamera:
    """Parabolic mirror of parameter ``p`` [m] seen by an orthographic camera of intrinsics ``K``.

    ``rim_ratio`` and ``blind_ratio`` bound the usable image disc in units of the horizon radius
    ``a_p``: the mirror rim (``rim_ratio > 1`` sees below the horizon) and the blind centre where
    the camera sees its own reflection. Only rays whose image lies between the two are visible.

    Accepted (else :class:`ScenarioError` naming the key): ``p`` in :data:`P_RANGE` [m]; ``K``
    [px per metric image unit] as :func:`check_K`; ``image_size`` (width, height) in
    :data:`IMAGE_SIZE_RANGE` [px]; ``0 <= blind_ratio < 1`` and ``blind_ratio < rim_ratio <= 10``
    [horizon radii].
    """

    p: float = 0.025
    K: FloatArray | None = None
    image_size: tuple[int, int] = (800, 800)
    rim_ratio: float = 1.25
    blind_ratio: float = 0.15
    K_inv: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        p = _float(self.p, "camera.p")
        if not np.isfinite(p) or p <= 0:
            raise ScenarioError("camera.p", f"must be a finite number > 0, got {describe(self.p)}")
        if not P_RANGE[0] <= p <= P_RANGE[1]:
            raise ScenarioError("camera.p", f"must be in [{P_RANGE[0]:g}, {P_RANGE[1]:g}] m (a real mirror), got {p:g}")
        size = tuple(self.image_size)
        lo, hi = IMAGE_SIZE_RANGE
        if len(size) != 2 or not all(lo <= v <= hi for v in size):
            raise ScenarioError("camera.image_size", f"must be [width, height] in {lo}..{hi}, got {describe(size)}")
        size = tuple(int(v) for v in size)
        blind, rim = _float(self.blind_ratio, "camera.blind_ratio"), _float(self.rim_ratio, "camera.rim_ratio")
        if not 0.0 <= blind < 1.0:
            raise ScenarioError("camera.blind_ratio", f"must be in [0, 1) horizon radii, got {blind:g}")
        if not blind < rim <= MAX_RIM_RATIO:
            raise ScenarioError(
                "camera.rim_ratio", f"must be in (blind_ratio, {MAX_RIM_RATIO:g}] horizon radii, got {rim:g}"
            )
        K = default_K(2.0 * p, size) if self.K is None else np.array(self.K, dtype=float)
        check_K(K, 2.0 * p)
        K.setflags(write=False)
        K_inv = np.linalg.inv(K)
        K_inv.setflags(write=False)
        object.__setattr__(self, "p", p)
        object.__setattr__(self, "image_size", size)
        object.__setattr__(self, "rim_ratio", rim)
        object.__setattr__(self, "blind_ratio", blind)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "K_inv", K_inv)

    @property
    def a_p(self) -> float:
        """Mirror constant a_p = 2 p [m] (eq. 8); also the horizon radius in metric image units."""
        return 2.0 * self.p

    @property
    def dz_band(self) -> tuple[float, float]:
        """(d_z at the rim, d_z at the blind centre) [dimensionless]: a unit direction is visible iff its
        d_z is in the band; the direction imaged at radius ``R a_p`` has ``d_z = (1 - R^2)/(1 + R^2)``."""
        r, b = self.rim_ratio, self.blind_ratio
        return (1.0 - r * r) / (1.0 + r * r), (1.0 - b * b) / (1.0 + b * b)

    @property
    def rim_radius(self) -> float:
        """Metric image radius of the mirror rim."""
        return self.rim_ratio * self.a_p

    @property
    def blind_radius(self) -> float:
        """Metric image radius of the blind centre."""
        return self.blind_ratio * self.a_p

    def project_metric(self, X: ArrayLike) -> FloatArray:
        """Eq. (3)-(4) with K = I: camera-frame points (N, 3) [m] -> metric image points (N, 2).

        Points with no image (``Z + rho <= 0``, the direction -Z, or X = 0) give NaN.
        """
        X = np.asarray(X, dtype=float)
        rho = norm3(X)
        den = X[..., 2] + rho
        ok = den > 1e-12 * np.maximum(rho, 1e-300)
        den = np.where(ok, den, np.nan)
        return self.a_p * X[..., :2] / den[..., None]

    def metric_to_pixel(self, xy: ArrayLike) -> FloatArray:
        """Metric image points (N, 2) -> pixels (N, 2): ``u = K (x, y, 1)``."""
        xy = np.asarray(xy, dtype=float)
        K = self.K
        return np.stack(
            [K[0, 0] * xy[..., 0] + K[0, 1] * xy[..., 1] + K[0, 2], K[1, 1] * xy[..., 1] + K[1, 2]], axis=-1
        )

    def pixel_to_metric(self, uv: ArrayLike) -> FloatArray:
        """Pixels (N, 2) -> metric image points (N, 2): ``(x, y, 1) = K^-1 u``."""
        uv = np.asarray(uv, dtype=float)
        Ki = self.K_inv
        return np.stack(
            [Ki[0, 0] * uv[..., 0] + Ki[0, 1] * uv[..., 1] + Ki[0, 2], Ki[1, 1] * uv[..., 1] + Ki[1, 2]], axis=-1
        )

    def project(self, X: ArrayLike) -> FloatArray:
        """Eq. (2): camera-frame points (N, 3) [m] -> pixels (N, 2); NaN where there is no image."""
        return self.metric_to_pixel(self.project_metric(X))

    def lift_metric(self, xy: ArrayLike) -> FloatArray:
        """Inverse of eq. (3): metric image points (N, 2) -> unit rays (N, 3).

        ``ray = (2 a_p x, 2 a_p y, a_p^2 - r^2) / (a_p^2 + r^2)``, ``r^2 = x^2 + y^2``.
        """
        xy = np.asarray(xy, dtype=float)
        a = self.a_p
        x, y = xy[..., 0], xy[..., 1]
        r2 = x * x + y * y  # as np.sum over the pair, written out
        den = a * a + r2
        return np.concatenate([2.0 * a * xy, (a * a - r2)[..., None]], axis=-1) / den[..., None]

    def lift(self, uv: ArrayLike) -> FloatArray:
        """Pixels (N, 2) -> unit rays (N, 3) in the camera frame; ``lift(project(X)) = X / |X|``."""
        return self.lift_metric(self.pixel_to_metric(uv))

    def ray_visible(self, d: ArrayLike) -> NDArray[np.bool_]:
        """Whether directions d (N, 3) image inside the usable disc (between blind centre and rim)."""
        r = np.linalg.norm(self.project_metric(d), axis=-1)
        with np.errstate(invalid="ignore"):
            return (r >= self.blind_radius) & (r <= self.rim_radius)

    def to_dict(self) -> dict:
        """JSON-ready description (the scenario file's ``camera`` object)."""
        return {
            "p": self.p,
            "K": self.K.tolist(),
            "image_size": list(self.image_size),
            "rim_ratio": self.rim_ratio,
            "blind_ratio": self.blind_ratio,
        }
