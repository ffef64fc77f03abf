"""The servo task: control law T = -lambda L^+ (s - s*) (paper eq. 13-16), as ViSP's vpServo.

* ``interaction``: which L the law inverts: ``current`` (L at the current pose), ``desired``
  (L* at the desired pose, constant) or ``mean`` (``(L + L*)/2``), like vpServo's
  CURRENT / DESIRED / MEAN.
* gain: a constant lambda [1/s] or :class:`AdaptiveGain` (ViSP's vpAdaptiveGain law
  ``lambda(x) = a exp(-b x) + c``, x the infinity norm of the task ``e = L^+ (s - s*)``).
* ``L^+ (s - s*)``: where cond(L) is certified below ``NORMAL_EQUATIONS_MAX_COND`` (and
  1/sv_threshold), so that rank L = 6 and ``L^+ e`` is the least-squares solution, the law solves
  the normal equations ``L^T L x = L^T e`` by a Cholesky factorisation written out entry by entry
  (a few us for one scenario, ~0.2 us per scenario vectorised over a batch); elsewhere it takes
  the SVD pseudo-inverse, which drops singular values below ``sv_threshold`` times the largest
  (vpMatrix::pseudoInverse). The rule and the arithmetic do not depend on the batch: a scenario
  gets the same bits alone or among others (the batched simulator relies on it). Rank and
  condition number are reported (:class:`PseudoInverse`, computed on first use).
* optional saturation of |v| [m/s] and |w| [rad/s] by one common factor, which keeps the direction of T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ..core.kernels import FloatArray
from ..errors import ScenarioError
from ..inputs import describe
from .normal_equations import certified_cond_limit, least_squares
from .pinv import PseudoInverse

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
            raise ScenarioError(
                "control.adaptive_gain", "gain_at_zero, gain_at_infinity and slope_at_zero must be finite and > 0"
            )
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
                raise ScenarioError("control.gain", f"must be a number in (0, {MAX_GAIN:g}] 1/s, got {describe(g)}")
            object.__setattr__(self, "gain", float(g))
        if self.interaction not in INTERACTION_MODES:
            raise ScenarioError(
                "control.interaction",
                f"must be one of {', '.join(INTERACTION_MODES)}, got {describe(self.interaction)}",
            )
        if not (np.isfinite(self.sv_threshold) and 0 < self.sv_threshold < 1):
            raise ScenarioError("control.sv_threshold", "must be in (0, 1)")
        for name in ("max_linear_speed", "max_angular_speed"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ScenarioError(f"control.{name}", f"must be a number > 0 or null, got {describe(v)}")

    def gain_value(self, task_inf_norm: float | FloatArray) -> float | FloatArray:
        """lambda [1/s] for a task of infinity norm ``task_inf_norm`` (scalar or array)."""
        g = self.gain
        return g(task_inf_norm) if isinstance(g, AdaptiveGain) else np.full(np.shape(task_inf_norm), g)[()]


def saturate(
    T: ArrayLike, max_linear_speed: float | None, max_angular_speed: float | None
) -> tuple[FloatArray, FloatArray]:
    """Scale T (..., 6) by one factor <= 1 so that |v| <= max_linear and |w| <= max_angular.

    Returns the scaled twist and the factor (1.0 where nothing saturates).
    """
    T = np.asarray(T, dtype=float)
    factor = np.ones(T.shape[:-1])
    if max_linear_speed is None and max_angular_speed is None:
        return T, factor[()]
    for limit, i in ((max_linear_speed, 0), (max_angular_speed, 3)):
        if limit is not None:
            a, b, c = T[..., i], T[..., i + 1], T[..., i + 2]
            norm = np.sqrt(a * a + b * b + c * c)  # written out: the same sum for any memory layout
            factor = np.minimum(factor, np.divide(limit, norm, out=np.ones_like(norm), where=norm > limit))
    return T * factor[..., None], factor[()]


class ControlOutput(NamedTuple):
    """One evaluation of the control law: twist T (..., 6), task e = L^+(s - s*), lambda, L^+ report.

    (An immutable named tuple: built once per servo iteration, it must be cheap to make.)
    """

    T: FloatArray
    task: FloatArray
    gain: FloatArray
    pinv: PseudoInverse
    saturation: FloatArray

    def take(self, i: int) -> ControlOutput:
        """Element i of a batch."""
        return ControlOutput(self.T[i], self.task[i], self.gain[i], self.pinv.take(i), self.saturation[i])


def interaction_for_law(mode: InteractionMode, L: FloatArray, L_star: FloatArray) -> FloatArray:
    """The L the law inverts: current L, desired L*, or their mean (stacked, (..., 2N, 6))."""
    if mode == "current":
        return L
    if mode == "desired":
        return L_star
    return 0.5 * (L + L_star)


def _filled(n: int, value: float) -> FloatArray:
    """``np.full(n, value)`` at a third of its cost (a few us per servo iteration)."""
    a = np.empty(n)
    a.fill(value)
    return a


def control_law(law: ControlLaw, error: ArrayLike, L: ArrayLike, L_star: ArrayLike) -> ControlOutput:
    """Eq. (16): ``T = -lambda L^+ (s - s*)``; error = s - s* (..., 2N), L and L* (..., 2N, 6).

    Vectorised over the leading axes; each scenario's result is independent of the others (bit for bit).
    """
    L = np.asarray(L, dtype=float)
    lead = L.shape[:-2]
    M = interaction_for_law(law.interaction, L, np.asarray(L_star, dtype=float))
    if M.shape != L.shape:
        M = np.broadcast_to(M, L.shape)
    if M.ndim != 3:
        M = M.reshape((-1,) + L.shape[-2:])
    B = len(M)
    task, rank, normal = least_squares(M, np.asarray(error, dtype=float).reshape(B, -1), law.sv_threshold)
    g = law.gain
    if isinstance(g, AdaptiveGain):
        lam = np.asarray(g(np.max(np.abs(task), axis=-1)), dtype=float)
        T = -lam[:, None] * task
    else:
        lam = _filled(B, g)
        T = task * -g
    if law.max_linear_speed is None and law.max_angular_speed is None:
        factor = _filled(B, 1.0)
    else:
        T, factor = saturate(T, law.max_linear_speed, law.max_angular_speed)
    if len(lead) != 1:  # one L (2N, 6) or a batch of several axes: back to the leading shape
        M, normal = M.reshape(L.shape), None if normal is None else normal.reshape(lead + (6, 6))
        T, task, lam, factor = (a.reshape(lead + a.shape[1:])[()] for a in (T, task, lam, factor))
        rank = None if rank is None else rank.reshape(lead)[()]
    bound = certified_cond_limit(law.sv_threshold) if normal is not None else math.inf
    return ControlOutput(T, task, lam, PseudoInverse(M, law.sv_threshold, rank, normal, cond_bound=bound), factor)
