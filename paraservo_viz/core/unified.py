"""The unified central camera (Geyer-Daniilidis, Barreto, Mei-Rives): one parameter xi for every
central catadioptric camera, the model of OpenCV's omnidir module and of Kalibr's "omni" camera.

A point X of the camera frame (origin at the single viewpoint, Z the mirror axis), rho = |X|:

    m = (X, Y) / (Z + xi rho)        normalised (undistorted) image point [dimensionless]
    m_d = m + radial-tangential distortion (k1, k2, p1, p2) of m (OpenCV omnidir, Kalibr radtan)
    u = K (m_d, 1)                   pixels (K may have a skew K[0, 1])

xi = 0 is a pinhole camera, 0 < xi < 1 a hyperbolic (or elliptic) mirror + pinhole, xi = 1 the
paper's parabolic mirror + orthographic camera (:meth:`UnifiedCamera.from_paracatadioptric`),
xi > 1 Mei's extension used to calibrate fisheye lenses. The horizon Z = 0 images at r = |m| = 1/xi.

Validity region (where a point has an image): ``Z > -c rho`` with ``c = min(xi, 1/xi)``, i.e. the
directions less than ``acos(-c)`` from the axis (:attr:`UnifiedCamera.limit_deg`):

* 0 <= xi <= 1: ``Z + xi rho > 0``. Nothing else: on the unit sphere the projection from
  (0, 0, -xi) is a bijection from the cap ``z > -xi`` onto the whole plane (the lift is its
  inverse). A point with ``Z + xi rho < 0`` (behind the projection centre) would give the
  formula a finite value, the image of *another* point (the second intersection of its ray):
  it is NaN, not that ghost. The line-image conic of :func:`~.unified_features.unified_line_conic`
  holds those ghosts too: only the part of the conic whose lift lies on the line's great circle
  is the image.
* xi > 1: the projection centre lies outside the sphere and each image ray meets it twice; the
  image is the far point, ``1 + xi Z / rho > 0`` (``Z > -rho/xi``), which implies Z + xi rho > 0;
  the lift needs ``1 + (1 - xi^2) r^2 >= 0`` (r <= 1/sqrt(xi^2 - 1)), NaN beyond.

Inside that region the usable field is the band of directions whose angle from the +Z axis is in
[blind_deg, field_deg] (mirror rim, blind centre): ``d_z`` in :attr:`UnifiedCamera.dz_band`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParaservoError, ScenarioError
from ..inputs import describe
from .camera import P_RANGE, ParaCatadioptricCamera, check_K, default_K
from .features import conic_to_pixel
from .kernels import FloatArray, norm3
from .unified_features import unified_line_conic

#: Largest xi accepted (fisheye calibrations give 1..3).
XI_MAX = 10.0
#: Default rim: the direction imaged at r = |m| = 1.25, with f = 300 px a circle of 375 px, the
#: rim of the default ParaCatadioptricCamera (rim_ratio 1.25 of its 300 px horizon) for every xi.
RIM_RADIUS = 1.25
#: Default blind centre of a mirror (0 < xi <= 1): the direction imaged at r = 0.15, as the
#: default ParaCatadioptricCamera's blind_ratio. A pinhole (xi = 0) or a fisheye (xi > 1) has none.
BLIND_RADIUS = 0.15
#: Margin [deg] of the default field below the model's limit when r = RIM_RADIUS is out of reach (xi > 1.28).
LIMIT_MARGIN_DEG = 1.0
#: Newton iterations of the undistortion, and the residual below which a point counts as undistorted.
UNDISTORT_ITERATIONS = 30
UNDISTORT_TOLERANCE = 1e-13


def _real(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
        raise ScenarioError(where, f"must be a finite number, got {describe(v)}")
    return float(v)


def _cos_from_radius(xi: float, r: float) -> float:
    """d_z = cos(angle from the axis) of the direction imaged at normalised radius r (the lift's z)."""
    s = math.sqrt(1.0 + (1.0 - xi * xi) * r * r)
    return (1.0 - xi * xi * r * r) / (s + xi * r * r)


def _degrees_at_radius(xi: float, r: float) -> float:
    return math.degrees(math.acos(max(-1.0, min(1.0, _cos_from_radius(xi, r)))))


def distort(m: ArrayLike, k: tuple[float, float, float, float]) -> FloatArray:
    """OpenCV omnidir / Kalibr radtan distortion of normalised points m (..., 2):
    ``x_d = x (1 + k1 r^2 + k2 r^4) + 2 p1 x y + p2 (r^2 + 2 x^2)``,
    ``y_d = y (1 + k1 r^2 + k2 r^4) + p1 (r^2 + 2 y^2) + 2 p2 x y``."""
    m = np.asarray(m, dtype=float)
    k1, k2, p1, p2 = k
    x, y = m[..., 0], m[..., 1]
    r2 = x * x + y * y
    radial = 1.0 + k1 * r2 + k2 * r2 * r2
    return np.stack(
        [
            x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
        ],
        axis=-1,
    )


def distortion_jacobian(m: ArrayLike, k: tuple[float, float, float, float]) -> FloatArray:
    """d m_d / d m (..., 2, 2) of :func:`distort`."""
    m = np.asarray(m, dtype=float)
    k1, k2, p1, p2 = k
    x, y = m[..., 0], m[..., 1]
    r2 = x * x + y * y
    radial = 1.0 + k1 * r2 + k2 * r2 * r2
    dr = 2.0 * k1 + 4.0 * k2 * r2  # d radial / d(x, y) = dr (x, y)
    j00 = radial + dr * x * x + 2.0 * p1 * y + 6.0 * p2 * x
    j01 = dr * x * y + 2.0 * p1 * x + 2.0 * p2 * y
    j11 = radial + dr * y * y + 6.0 * p1 * y + 2.0 * p2 * x
    return np.stack([np.stack([j00, j01], -1), np.stack([j01, j11], -1)], -2)


#: Foci distance d [m] of a hyperbolic mirror (:meth:`UnifiedCamera.hyperbolic`); its p is in
#: :data:`~.camera.P_RANGE`, as the paracatadioptric camera's.
D_RANGE = (1e-4, 10.0)
#: Radii and directions at which :func:`check_distortion` samples the field.
FOLD_SAMPLES = (256, 32)


def check_distortion(k: tuple[float, float, float, float], xi: float, field_deg: float) -> None:
    """Refuse (ScenarioError on ``camera.distortion``) coefficients that are no lens's within the
    field, on the disc of normalised radius ``r_f = sin t / (cos t + xi)`` (t = field_deg), sampled
    on :data:`FOLD_SAMPLES` radii x directions: the image must not fold (``det(d m_d / d m) > 0``,
    finite: beyond a fold there is no image and no lift, :func:`undistort`) and no point may move by
    more than its own radius (``|m_d - m| <= |m|``). Such coefficients (``[1e6, 1e6, 1, 1]``,
    ``1e300``) would load a camera whose field falls outside its image: no line would be seen."""
    if not any(v != 0.0 for v in k):
        return
    t = math.radians(field_deg)
    r_f = math.sin(t) / (math.cos(t) + xi) if math.cos(t) + xi > 0 else math.inf
    r_f = min(r_f, 1e6)  # a field near the model's limit: the polynomial must hold far out
    nr, na = FOLD_SAMPLES
    r = np.linspace(0.0, r_f, nr)[:, None]
    a = np.linspace(0.0, 2.0 * math.pi, na, endpoint=False)[None, :]
    m = np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)
    with np.errstate(all="ignore"):
        J = distortion_jacobian(m, k)
        det = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
        folds = ~(np.isfinite(det) & (det > 0))
        moved = ~(np.linalg.norm(distort(m, k) - m, axis=-1) <= r)
    for bad, why in ((folds, "folds the image"), (moved, "moves image points by more than their radius")):
        if np.any(bad):
            at = float(r[np.flatnonzero(np.any(bad, axis=1))[0], 0])
            raise ScenarioError(
                "camera.distortion",
                f"{why} at normalised radius {at:.3g}, inside the field ({field_deg:.6g} deg, radius "
                f"{r_f:.3g}): the lines would have no image there (not a real lens's coefficients)",
            )


def undistort(m_d: ArrayLike, k: tuple[float, float, float, float]) -> FloatArray:
    """Inverse of :func:`distort` by Newton's method from m = m_d (vectorised); NaN where it does
    not converge to ``|distort(m) - m_d| < UNDISTORT_TOLERANCE (1 + |m_d|)`` or the distortion folds
    there (det J <= 0: beyond the radius where the calibrated polynomial is invertible)."""
    m_d = np.asarray(m_d, dtype=float)
    m = m_d.copy()
    tol = UNDISTORT_TOLERANCE * (1.0 + np.linalg.norm(m_d, axis=-1))
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        for _ in range(UNDISTORT_ITERATIONS):
            f = distort(m, k) - m_d
            if not np.any(np.linalg.norm(f, axis=-1) >= tol):  # converged (NaN entries stay NaN)
                break
            J = distortion_jacobian(m, k)
            det = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
            step_x = (J[..., 1, 1] * f[..., 0] - J[..., 0, 1] * f[..., 1]) / det
            step_y = (J[..., 0, 0] * f[..., 1] - J[..., 1, 0] * f[..., 0]) / det
            m = m - np.stack([step_x, step_y], axis=-1)
        J = distortion_jacobian(m, k)
        det = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
        ok = (np.linalg.norm(distort(m, k) - m_d, axis=-1) < tol) & (det > 0)
    return np.where(ok[..., None], m, np.nan)


@dataclass(frozen=True, eq=False)
class UnifiedCamera:
    """Unified central camera of mirror parameter ``xi`` (module docstring for the model).

    ``K`` (default: f = 300 px, principal point at the image centre); ``image_size`` [w, h] px;
    ``field_deg``: the mirror rim, the largest angle from the +Z axis that is seen [deg] (default:
    the direction imaged at r = 1.25, :data:`RIM_RADIUS`); ``blind_deg``: the blind centre
    around +Z [deg] (default: r = 0.15 for a mirror, 0 for xi = 0 or xi > 1);
    ``distortion`` (k1, k2, p1, p2): radial-tangential distortion of the normalised points.
    Need ``0 <= blind_deg < field_deg < limit_deg``.
    """

    xi: float
    K: FloatArray | None = None
    image_size: tuple[int, int] = (800, 800)
    field_deg: float | None = None
    blind_deg: float | None = None
    distortion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    #: (d, p) [m] of the hyperbolic mirror xi was computed from (:meth:`hyperbolic`), else None:
    #: kept so that a scenario writes what it was given and the 3D view can draw that mirror.
    mirror: tuple[float, float] | None = None
    K_inv: FloatArray = field(init=False, repr=False)
    _distorted: bool = field(init=False, repr=False)

    def __post_init__(self) -> None:
        xi = _real(self.xi, "camera.xi")
        if not 0.0 <= xi <= XI_MAX:
            raise ScenarioError(
                "camera.xi", f"must be in [0, {XI_MAX:g}] (0 pinhole, <1 hyperbolic, 1 parabolic), got {xi:g}"
            )
        object.__setattr__(self, "xi", xi)
        raw = self.image_size if isinstance(self.image_size, (list, tuple, np.ndarray)) else ()
        integral = all(
            isinstance(v, (int, np.integer))
            and not isinstance(v, bool)
            or isinstance(v, (float, np.floating))
            and math.isfinite(v)
            and float(v).is_integer()
            for v in raw
        )  # numbers only: a calibration's "800" (a string) or 800.5 is refused, not converted
        size = tuple(int(v) for v in raw) if integral else ()
        if len(size) != 2 or not all(16 <= v <= 8192 for v in size):
            raise ScenarioError(
                "camera.image_size", f"must be [width, height] in 16..8192, got {describe(self.image_size)}"
            )
        dist = self.distortion
        if not isinstance(dist, (list, tuple, np.ndarray)) or len(dist) != 4:
            raise ScenarioError("camera.distortion", f"must be 4 numbers (k1, k2, p1, p2), got {describe(dist)}")
        dist = tuple(_real(v, "camera.distortion") for v in dist)
        limit = self.limit_deg
        fov = self._default_field() if self.field_deg is None else _real(self.field_deg, "camera.field_deg")
        blind = self._default_blind() if self.blind_deg is None else _real(self.blind_deg, "camera.blind_deg")
        if not 0.0 < fov < limit:
            raise ScenarioError(
                "camera.field_deg", f"must be in (0, {limit:.6g}) deg (the model's limit for xi = {xi:g}), got {fov:g}"
            )
        if not 0.0 <= blind < fov:
            raise ScenarioError("camera.blind_deg", f"must be in [0, field_deg = {fov:.6g}) deg, got {blind:g}")
        check_distortion(dist, xi, fov)
        K = default_K(1.0, size) if self.K is None else np.array(self.K, dtype=float)
        check_K(K, 1.0, "the unit circle |m| = 1 (K[i][i])")
        K.setflags(write=False)
        K_inv = np.linalg.inv(K)
        K_inv.setflags(write=False)
        for name, value in (
            ("image_size", size),
            ("distortion", dist),
            ("field_deg", fov),
            ("blind_deg", blind),
            ("K", K),
            ("K_inv", K_inv),
            ("_distorted", any(v != 0.0 for v in dist)),
        ):
            object.__setattr__(self, name, value)

    def _default_field(self) -> float:
        xi = self.xi
        if 1.0 + (1.0 - xi * xi) * RIM_RADIUS * RIM_RADIUS <= 0.0:  # xi > 1.28: r = 1.25 is never reached
            return self.limit_deg - LIMIT_MARGIN_DEG
        return _degrees_at_radius(xi, RIM_RADIUS)

    def _default_blind(self) -> float:
        return _degrees_at_radius(self.xi, BLIND_RADIUS) if 0.0 < self.xi <= 1.0 else 0.0

    # ---- construction ---------------------------------------------------------------------------
    @classmethod
    def hyperbolic(cls, d: float, p: float, **kw: Any) -> UnifiedCamera:
        """Hyperbolic mirror of foci distance ``d`` [m] and latus rectum ``4 p`` [m]:
        ``xi = d / sqrt(d^2 + 4 p^2)`` (also ``xi = 2 e / (1 + e^2)``, e the eccentricity)."""
        d = _real(d, "camera.d")
        p = _real(p, "camera.p")
        if not D_RANGE[0] <= d <= D_RANGE[1]:
            raise ScenarioError(
                "camera.d", f"the foci distance must be in [{D_RANGE[0]:g}, {D_RANGE[1]:g}] m, got {d:g}"
            )
        if not P_RANGE[0] <= p <= P_RANGE[1]:
            raise ScenarioError(
                "camera.p",
                f"the mirror parameter (latus rectum / 4) must be in [{P_RANGE[0]:g}, {P_RANGE[1]:g}] m "
                f"(as the paracatadioptric camera's p), got {p:g}",
            )
        camera = cls(d / math.hypot(d, 2.0 * p), mirror=(d, p), **kw)
        if camera.field_deg >= camera.mirror_limit_deg:  # type: ignore[operator]
            raise ScenarioError(
                "camera.field_deg",
                f"must be below the mirror's asymptote {camera.mirror_limit_deg:.6g} deg, got {camera.field_deg:g}",
            )
        return camera

    @classmethod
    def from_paracatadioptric(cls, camera: ParaCatadioptricCamera) -> UnifiedCamera:
        """The paper's camera as xi = 1 with ``K_unified = K diag(a_p, a_p, 1)`` (the same pixels
        for every point); rim and blind centre from its ratios: ``angle = 2 atan(ratio)``."""
        K = np.asarray(camera.K, dtype=float) @ np.diag([camera.a_p, camera.a_p, 1.0])
        return cls(
            1.0,
            K=K,
            image_size=camera.image_size,
            field_deg=math.degrees(2.0 * math.atan(camera.rim_ratio)),
            blind_deg=math.degrees(2.0 * math.atan(camera.blind_ratio)),
        )

    @classmethod
    def from_calibration(cls, data: Mapping[str, Any], **kw: Any) -> UnifiedCamera:
        """A camera from an OpenCV-omnidir or Kalibr calibration already parsed into a mapping.

        Kalibr (camchain.yaml, one camera or ``cam0`` of several): ``camera_model: omni``,
        ``intrinsics: [xi, fu, fv, pu, pv]`` (``pinhole``: ``[fu, fv, pu, pv]``, xi = 0),
        ``distortion_model: radtan`` (or ``none``), ``distortion_coeffs: [k1, k2, r1, r2]``,
        ``resolution: [w, h]``. OpenCV omnidir (``cv::omnidir::calibrate`` output): ``xi``,
        ``camera_matrix`` (or ``K``; a 3x3 list or an opencv-matrix ``{rows, cols, data}``),
        ``distortion_coefficients`` (or ``D``: k1, k2, p1, p2), optional ``image_size`` [w, h]
        (or ``image_width``/``image_height``). ``kw`` (field_deg, blind_deg, image_size) override.
        """
        if not isinstance(data, Mapping):
            raise ScenarioError("calibration", f"must be a mapping (parsed YAML/JSON), got {type(data).__name__}")
        if "camera_model" not in data and isinstance(data.get("cam0"), Mapping):
            return cls.from_calibration(data["cam0"], **kw)
        if "camera_model" in data:
            return cls(**{**_kalibr(data), **kw})
        if "xi" in data:
            return cls(**{**_opencv(data), **kw})
        raise ScenarioError(
            "calibration",
            "neither an OpenCV omnidir (xi, camera_matrix) nor a Kalibr (camera_model, intrinsics) calibration",
        )

    # ---- properties -----------------------------------------------------------------------------
    @property
    def kind(self) -> str:
        """ "perspective" (xi = 0), "hyperbolic" (0 < xi < 1), "parabolic" (xi = 1), "fisheye" (xi > 1)."""
        xi = self.xi
        return "perspective" if xi == 0 else "hyperbolic" if xi < 1 else "parabolic" if xi == 1 else "fisheye"

    @property
    def limit_deg(self) -> float:
        """The model's limit [deg]: directions at ``acos(-min(xi, 1/xi))`` or more from +Z have no image."""
        xi = float(self.xi)
        return math.degrees(math.acos(-min(xi, 1.0 / xi))) if xi > 0 else 90.0

    @property
    def mirror_limit_deg(self) -> float:
        """The asymptote [deg] of the hyperbolic mirror that xi describes (0 <= xi <= 1): ``acos(-1/e)``,
        ``1/e = xi / (1 + sqrt(1 - xi^2))`` (e the eccentricity, ``xi = 2 e/(1 + e^2)``). A mirror shows
        nothing beyond it although the model's formula extends to :attr:`limit_deg` = ``acos(-xi)``:
        the physical field of a hyperbolic mirror is tighter (90 deg for a plane, 180 for a paraboloid).
        xi > 1 (no mirror): :attr:`limit_deg`."""
        xi = self.xi
        if xi > 1.0:
            return self.limit_deg
        return math.degrees(math.acos(-xi / (1.0 + math.sqrt(1.0 - xi * xi))))

    @property
    def dz_band(self) -> tuple[float, float]:
        """(d_z at the rim, d_z at the blind centre): a unit direction is seen iff its d_z is in the band."""
        return math.cos(math.radians(self.field_deg)), math.cos(math.radians(self.blind_deg))  # type: ignore[arg-type]

    @property
    def distorted(self) -> bool:
        """Whether a distortion coefficient is non-zero (the image is then no conic in pixels)."""
        return self._distorted

    # ---- projection -----------------------------------------------------------------------------
    def project_metric(self, X: ArrayLike) -> FloatArray:
        """Camera-frame points (..., 3) [m] -> normalised image points m (..., 2), undistorted:
        ``m = (X, Y)/(Z + xi rho)``; NaN outside the validity region (``Z <= -min(xi, 1/xi) rho``) or at X = 0."""
        X = np.asarray(X, dtype=float)
        xi = self.xi
        rho = norm3(X)
        c = min(xi, 1.0 / xi) if xi > 0 else 0.0
        ok = X[..., 2] + c * rho > 1e-12 * np.maximum(rho, 1e-300)
        den = np.where(ok, X[..., 2] + xi * rho, np.nan)
        return X[..., :2] / den[..., None]

    def metric_to_pixel(self, m: ArrayLike) -> FloatArray:
        """Normalised points m (..., 2) -> pixels: distortion, then ``u = K (m_d, 1)``; NaN where the
        distortion folds (det of its Jacobian <= 0: outside the calibrated polynomial's range)."""
        m = np.asarray(m, dtype=float)
        if self.distorted:
            J = distortion_jacobian(m, self.distortion)
            with np.errstate(invalid="ignore"):
                fold = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0] <= 0
            m = np.where(fold[..., None], np.nan, distort(m, self.distortion))
        K = self.K
        return np.stack([K[0, 0] * m[..., 0] + K[0, 1] * m[..., 1] + K[0, 2], K[1, 1] * m[..., 1] + K[1, 2]], axis=-1)

    def pixel_to_metric(self, uv: ArrayLike) -> FloatArray:
        """Pixels (..., 2) -> normalised undistorted points m: ``K^-1 u``, then :func:`undistort`."""
        uv = np.asarray(uv, dtype=float)
        Ki = self.K_inv
        m = np.stack(
            [Ki[0, 0] * uv[..., 0] + Ki[0, 1] * uv[..., 1] + Ki[0, 2], Ki[1, 1] * uv[..., 1] + Ki[1, 2]], axis=-1
        )
        return undistort(m, self.distortion) if self.distorted else m

    def project(self, X: ArrayLike) -> FloatArray:
        """Camera-frame points (..., 3) [m] -> pixels (..., 2); NaN where there is no image."""
        return self.metric_to_pixel(self.project_metric(X))

    def lift_metric(self, m: ArrayLike) -> FloatArray:
        """Normalised points m (..., 2) -> unit rays (..., 3): ``eta = (xi + s)/(1 + r^2)``,
        ``s = sqrt(1 + (1 - xi^2) r^2)``, ray ``(eta m_x, eta m_y, eta - xi)``; ``eta - xi`` is
        evaluated as ``(1 - xi^2 r^2)/(s + xi r^2)`` (no cancellation). NaN where ``s^2 < 0`` (xi > 1)."""
        m = np.asarray(m, dtype=float)
        xi = self.xi
        x, y = m[..., 0], m[..., 1]
        r2 = x * x + y * y
        s2 = 1.0 + (1.0 - xi * xi) * r2
        if xi <= 1.0:  # s2 >= 1: every point lifts
            s = np.sqrt(s2)
        else:
            with np.errstate(invalid="ignore"):
                s = np.sqrt(np.where(s2 >= 0.0, s2, np.nan))
        t = xi * r2
        out = np.empty(m.shape[:-1] + (3,))
        out[..., :2] = m * ((xi + s) / (1.0 + r2))[..., None]  # eta m
        out[..., 2] = (1.0 - xi * t) / (s + t)  # eta - xi
        return out

    def lift(self, uv: ArrayLike) -> FloatArray:
        """Pixels (..., 2) -> unit rays (..., 3); ``lift(project(X)) = X/|X|`` in the validity region."""
        return self.lift_metric(self.pixel_to_metric(uv))

    def ray_visible(self, d: ArrayLike) -> NDArray[np.bool_]:
        """Whether directions d (..., 3) (any length) are in the field: angle from +Z in [blind_deg, field_deg]."""
        d = np.asarray(d, dtype=float)
        lo, hi = self.dz_band
        with np.errstate(invalid="ignore", divide="ignore"):
            c = d[..., 2] / np.linalg.norm(d, axis=-1)
            return (c >= lo) & (c <= hi)

    def line_conic(self, n: ArrayLike) -> FloatArray:
        """Omega (..., 3, 3) of the lines of normal n, normalised undistorted coordinates (module
        :mod:`.unified_features`): ``(m, 1)^T Omega (m, 1) = 0`` on the line's image."""
        return unified_line_conic(n, self.xi)

    def pixel_conic(self, n: ArrayLike) -> FloatArray:
        """Omega in pixels, ``K^-T Omega K^-1``; refused with distortion (the image is then no conic)."""
        if self.distorted:
            raise ParaservoError("camera.distortion: a distorted camera's line images are not conics in pixels")
        return conic_to_pixel(self.line_conic(n), self.K)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (a scenario file's version-2 ``camera`` object): ``model``
        ``hyperbolic`` with ``d``, ``p`` when the camera was built from a mirror, else ``unified`` with ``xi``."""
        given = {"xi": self.xi} if self.mirror is None else {"d": self.mirror[0], "p": self.mirror[1]}
        return {
            "model": "unified" if self.mirror is None else "hyperbolic",
            **given,
            "K": np.asarray(self.K).tolist(),
            "image_size": list(self.image_size),
            "field_deg": self.field_deg,
            "blind_deg": self.blind_deg,
            "distortion": list(self.distortion),
        }


#: A scenario's own central camera: the paper's paracatadioptric one or any unified (xi) camera
#: (both have ``project``, ``lift``, ``dz_band``, ``K``, ``image_size``, ``to_dict``).
CentralCamera = ParaCatadioptricCamera | UnifiedCamera


def model_summary(camera: CentralCamera) -> str:
    """The camera's model in a few words: ``parabolic mirror, a_p = 0.025 m (xi = 1)``,
    ``hyperbolic mirror, d = 0.1 m, p = 0.025 m (xi = 0.8944)`` or ``unified model, xi = 0.8``
    (the app's sensor line, a recording's events)."""
    if isinstance(camera, ParaCatadioptricCamera):
        return f"parabolic mirror, a_p = {camera.a_p:g} m (xi = 1)"
    if camera.mirror is not None:  # a hyperbolic mirror of foci distance d and parameter p
        return f"hyperbolic mirror, d = {camera.mirror[0]:g} m, p = {camera.mirror[1]:g} m (xi = {camera.xi:.4g})"
    return f"unified model, xi = {camera.xi:.4g}"  # any xi: no mirror named


def normalised_K(camera: CentralCamera) -> FloatArray:
    """K in pixels per normalised image unit: a unified camera's own K, the paper's camera's
    ``K diag(a_p, a_p, 1)`` (:meth:`UnifiedCamera.from_paracatadioptric`)."""
    K = np.asarray(camera.K, dtype=float)
    if isinstance(camera, ParaCatadioptricCamera):
        return K @ np.diag([camera.a_p, camera.a_p, 1.0])
    return K.copy()


def unified_like(camera: CentralCamera, xi: float) -> UnifiedCamera:
    """The unified camera of parameter ``xi`` with ``camera``'s image scale and size
    (:func:`normalised_K`) and the default field for xi: at xi = 1 from the paper's default camera,
    the same pixels. For comparing mirrors on one scenario (``basin --xi``, the app)."""
    return UnifiedCamera(xi, K=normalised_K(camera), image_size=camera.image_size)


def _matrix(v: Any, where: str) -> FloatArray:
    """A number, list or nested list of numbers (or an opencv-matrix ``{rows, cols, dt, data}``) as
    a float array; a string (YAML ``'300'``), a bool or anything else is refused: numbers only."""
    if isinstance(v, Mapping) and "data" in v:  # an opencv-matrix: {rows, cols, dt, data}
        data = _matrix(v["data"], where)
        rows, cols = v.get("rows"), v.get("cols")
        if not all(isinstance(x, int) and not isinstance(x, bool) for x in (rows, cols)) or rows * cols != data.size:
            raise ScenarioError(where, "is an opencv-matrix whose rows x cols do not match its data")
        return data.reshape(rows, cols)

    def numeric(x: Any, depth: int) -> bool:
        if isinstance(x, list):
            return depth < 3 and all(numeric(e, depth + 1) for e in x)
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    if not numeric(v, 0):
        hint = ""
        if isinstance(v, str) and _reads_as_number(v):  # YAML 1.1 reads 1e-3 (no dot) as text
            hint = " (YAML reads a number without a dot, as 1e-3, as text: write 1.0e-3)"
        raise ScenarioError(where, f"must be a number or a matrix of numbers{hint}, got {describe(v)}")
    try:
        with np.errstate(over="ignore"):
            return np.array(v, dtype=float)
    except (TypeError, ValueError, OverflowError):  # ragged rows, an integer beyond the float range
        raise ScenarioError(where, f"must be a matrix of numbers, got {describe(v)}") from None


def _reads_as_number(text: str) -> bool:
    """A number in exponent notation without a dot (``1e-3``, ``1e400``): YAML 1.1 reads it as text."""
    try:
        float(text)
    except ValueError:
        return False
    return "." not in text and "e" in text.lower()


def _coefficients(v: Any, where: str) -> tuple[float, float, float, float]:
    a = _matrix(v, where).reshape(-1)
    if len(a) > 4 and np.any(a[4:] != 0):
        raise ScenarioError(where, f"only k1, k2, p1, p2 are supported, got {len(a)} non-zero coefficients")
    if len(a) < 4:
        raise ScenarioError(where, f"must be 4 numbers (k1, k2, p1, p2), got {len(a)}")
    return tuple(_real(float(x), where) for x in a[:4])  # type: ignore[return-value]


def _kalibr(data: Mapping[str, Any]) -> dict[str, Any]:
    model = data["camera_model"]
    intr = _matrix(data.get("intrinsics"), "calibration.intrinsics").reshape(-1)
    if model == "omni" and len(intr) == 5:
        xi, fu, fv, pu, pv = intr
    elif model == "pinhole" and len(intr) == 4:
        xi, (fu, fv, pu, pv) = 0.0, intr
    else:
        raise ScenarioError(
            "calibration.camera_model",
            "only Kalibr 'omni' ([xi, fu, fv, pu, pv]) or 'pinhole' ([fu, fv, pu, pv]) are supported, "
            f"got {describe(model)} with {len(intr)} intrinsics",
        )
    out: dict[str, Any] = {"xi": float(xi), "K": [[fu, 0.0, pu], [0.0, fv, pv], [0.0, 0.0, 1.0]]}
    dmodel = data.get("distortion_model", "none")
    if dmodel == "radtan":
        out["distortion"] = _coefficients(data.get("distortion_coeffs"), "calibration.distortion_coeffs")
    elif dmodel != "none":
        raise ScenarioError(
            "calibration.distortion_model", f"only 'radtan' or 'none' are supported, got {describe(dmodel)}"
        )
    if "resolution" in data:
        out["image_size"] = data["resolution"]
    return out


def _opencv(data: Mapping[str, Any]) -> dict[str, Any]:
    xi = _matrix(data["xi"], "calibration.xi").reshape(-1)
    if len(xi) != 1:
        raise ScenarioError("calibration.xi", f"must be one number, got {len(xi)} numbers")
    K = data.get("camera_matrix", data.get("K"))
    if K is None:
        raise ScenarioError("calibration.camera_matrix", "is missing (the 3x3 intrinsic matrix)")
    out: dict[str, Any] = {"xi": float(xi[0]), "K": _matrix(K, "calibration.camera_matrix")}
    D = data.get("distortion_coefficients", data.get("D"))
    if D is not None:
        out["distortion"] = _coefficients(D, "calibration.distortion_coefficients")
    if "image_size" in data:
        out["image_size"] = data["image_size"]
    elif "image_width" in data and "image_height" in data:
        out["image_size"] = (data["image_width"], data["image_height"])
    return out
