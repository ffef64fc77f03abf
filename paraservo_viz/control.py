"""The servo task: control law T = -lambda L^+ (s - s*) (paper eq. 13-16), as ViSP's vpServo.

* ``interaction``: which L the law inverts: ``current`` (L at the current pose), ``desired``
  (L* at the desired pose, constant) or ``mean`` (``(L + L*)/2``), like vpServo's
  CURRENT / DESIRED / MEAN.
* gain: a constant lambda [1/s] or :class:`AdaptiveGain` (ViSP's vpAdaptiveGain law
  ``lambda(x) = a exp(-b x) + c``, x the infinity norm of the task ``e = L^+ (s - s*)``).
* the pseudo-inverse drops singular values below ``sv_threshold`` times the largest (vpMatrix::pseudoInverse).
* optional saturation of |v| [m/s] and |w| [rad/s] by one common factor, which keeps the direction of T.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ScenarioError

FloatArray = NDArray[np.float64]
InteractionMode = Literal["current", "desired", "mean"]
INTERACTION_MODES: tuple[str, ...] = ("current", "desired", "mean")


@dataclass(frozen=True)
class AdaptiveGain:
    """ViSP's vpAdaptiveGain: lambda(x) = a exp(-b x) + c [1/s].

    ``a = gain_at_zero - gain_at_infinity``, ``b = slope_at_zero / a``, ``c = gain_at_infinity``:
    a high gain near convergence and a low one for large errors.
    """

    gain_at_zero: float = 4.0
    gain_at_infinity: float = 0.4
    slope_at_zero: float = 30.0

    def __post_init__(self) -> None:
        vals = (self.gain_at_zero, self.gain_at_infinity, self.slope_at_zero)
        if not all(np.isfinite(v) and v > 0 for v in vals):
            raise ScenarioError("control.adaptive_gain", "gain_at_zero, gain_at_infinity and slope_at_zero must be finite and > 0")
        if self.gain_at_zero < self.gain_at_infinity:
            raise ScenarioError("control.adaptive_gain", "gain_at_zero must be >= gain_at_infinity")

    def __call__(self, x: float | FloatArray) -> float | FloatArray:
        a = self.gain_at_zero - self.gain_at_infinity
        if a == 0:
            return self.gain_at_infinity + 0.0 * np.asarray(x)
        return a * np.exp(-(self.slope_at_zero / a) * np.asarray(x)) + self.gain_at_infinity


#: Gains above this [1/s] are refused: with dt = 0.01 s they would overshoot wildly.
MAX_GAIN = 1000.0


@dataclass(frozen=True)
class ControlLaw:
    """Configuration of the servo task (see module docstring). Speeds in m/s and rad/s."""

    gain: float | AdaptiveGain = 0.5
    interaction: InteractionMode = "current"
    sv_threshold: float = 1e-6
    max_linear_speed: float | None = None
    max_angular_speed: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.gain, AdaptiveGain):
            g = self.gain
            if isinstance(g, bool) or not isinstance(g, (int, float)) or not np.isfinite(g) or not 0 < g <= MAX_GAIN:
                raise ScenarioError("control.gain", f"must be a number in (0, {MAX_GAIN:g}] 1/s, got {g!r}")
            object.__setattr__(self, "gain", float(g))
        if self.interaction not in INTERACTION_MODES:
            raise ScenarioError("control.interaction", f"must be one of {', '.join(INTERACTION_MODES)}, got {self.interaction!r}")
        if not (np.isfinite(self.sv_threshold) and 0 < self.sv_threshold < 1):
            raise ScenarioError("control.sv_threshold", "must be in (0, 1)")
        for name in ("max_linear_speed", "max_angular_speed"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ScenarioError(f"control.{name}", f"must be a number > 0 or null, got {v!r}")

    def gain_value(self, task_inf_norm: float | FloatArray) -> float | FloatArray:
        """lambda [1/s] for a task of infinity norm ``task_inf_norm`` (scalar or array)."""
        g = self.gain
        return g(task_inf_norm) if isinstance(g, AdaptiveGain) else np.full(np.shape(task_inf_norm), g)[()]


@dataclass(frozen=True)
class PseudoInverse:
    """``L^+`` (..., 6, 2N), the singular values of L, its numerical rank and condition number.

    Every function below works on one L (2N, 6) or a batch (..., 2N, 6) alike; for one L the
    rank and cond are numpy scalars.
    """

    pinv: FloatArray
    singular_values: FloatArray
    rank: NDArray[np.int64]
    cond: FloatArray

    def take(self, i: int) -> "PseudoInverse":
        """Element i of a batch."""
        return PseudoInverse(self.pinv[i], self.singular_values[i], self.rank[i], self.cond[i])


def pseudo_inverse(L: ArrayLike, sv_threshold: float = 1e-6) -> PseudoInverse:
    """SVD pseudo-inverse of the stacked L (..., 2N, 6), dropping sigma_i < threshold * sigma_max.

    ``cond`` is sigma_max / sigma_min over all 6 singular values (inf when sigma_min = 0).
    """
    L = np.asarray(L, dtype=float)
    U, sv, Vt = np.linalg.svd(L, full_matrices=False)
    smax = sv[..., :1]
    keep = sv > sv_threshold * smax
    inv_sv = np.divide(1.0, sv, out=np.zeros_like(sv), where=keep)
    pinv = (np.swapaxes(Vt, -1, -2) * inv_sv[..., None, :]) @ np.swapaxes(U, -1, -2)
    smin = sv[..., -1]
    cond = np.divide(smax[..., 0], smin, out=np.full_like(smin, np.inf), where=smin > 0)
    return PseudoInverse(pinv=pinv, singular_values=sv, rank=np.count_nonzero(keep, axis=-1)[()], cond=cond[()])


def saturate(T: ArrayLike, max_linear_speed: float | None, max_angular_speed: float | None) -> tuple[FloatArray, FloatArray]:
    """Scale T (..., 6) by one factor <= 1 so that |v| <= max_linear and |w| <= max_angular.

    Returns the scaled twist and the factor (1.0 where nothing saturates).
    """
    T = np.asarray(T, dtype=float)
    factor = np.ones(T.shape[:-1])
    for limit, part in ((max_linear_speed, T[..., :3]), (max_angular_speed, T[..., 3:])):
        if limit is not None:
            norm = np.sqrt(np.sum(part * part, axis=-1))
            factor = np.minimum(factor, np.divide(limit, norm, out=np.ones_like(norm), where=norm > limit))
    return T * factor[..., None], factor[()]


@dataclass(frozen=True)
class ControlOutput:
    """One evaluation of the control law: twist T (..., 6), task e = L^+(s - s*), lambda, L^+ report."""

    T: FloatArray
    task: FloatArray
    gain: FloatArray
    pinv: PseudoInverse
    saturation: FloatArray

    def take(self, i: int) -> "ControlOutput":
        """Element i of a batch."""
        return ControlOutput(self.T[i], self.task[i], self.gain[i], self.pinv.take(i), self.saturation[i])


def interaction_for_law(mode: InteractionMode, L: FloatArray, L_star: FloatArray) -> FloatArray:
    """The L the law inverts: current L, desired L*, or their mean (stacked, (..., 2N, 6))."""
    if mode == "current":
        return L
    if mode == "desired":
        return L_star
    return 0.5 * (L + L_star)


def control_law(law: ControlLaw, error: ArrayLike, L: ArrayLike, L_star: ArrayLike) -> ControlOutput:
    """Eq. (16): ``T = -lambda L^+ (s - s*)``; error = s - s* (..., 2N), L and L* (..., 2N, 6)."""
    L = np.asarray(L, dtype=float)
    M = np.broadcast_to(interaction_for_law(law.interaction, L, np.asarray(L_star, dtype=float)), L.shape)
    P = pseudo_inverse(M, law.sv_threshold)
    task = (P.pinv @ np.asarray(error, dtype=float)[..., None])[..., 0]
    lam = np.asarray(law.gain_value(np.max(np.abs(task), axis=-1)))
    T, factor = saturate(-np.asarray(lam)[..., None] * task, law.max_linear_speed, law.max_angular_speed)
    return ControlOutput(T=T, task=task, gain=np.asarray(lam)[()], pinv=P, saturation=factor)
