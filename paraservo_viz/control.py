"""The servo task: control law T = -lambda L^+ (s - s*) (paper eq. 13-16), as ViSP's vpServo.

* ``interaction``: which L the law inverts: ``current`` (L at the current pose), ``desired``
  (L* at the desired pose, constant) or ``mean`` (``(L + L*)/2``), like vpServo's
  CURRENT / DESIRED / MEAN.
* gain: a constant lambda [1/s] or :class:`AdaptiveGain` (ViSP's vpAdaptiveGain law
  ``lambda(x) = a exp(-b x) + c``, x the infinity norm of the task ``e = L^+ (s - s*)``).
* ``L^+ (s - s*)``: where cond(L) is certified below :data:`NORMAL_EQUATIONS_MAX_COND` (and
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
from typing import Callable, Literal, NamedTuple, Sequence, Union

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


#: cond(L) up to which the law solves the normal equations: their relative error grows like
#: cond(L)^2 * 1.1e-16, so it stays below ~1e-8; above it (or above 0.5/sv_threshold, where the SVD
#: would start dropping singular values), the SVD pseudo-inverse.
NORMAL_EQUATIONS_MAX_COND = 1e4


_SIX = np.int64(6)


class PseudoInverse:
    """Report on ``L^+`` for one L (2N, 6) or a batch (..., 2N, 6): ``pinv`` (..., 6, 2N), the
    singular values of L (..., 6), its numerical rank (singular values above ``sv_threshold`` times
    the largest) and its condition number sigma_max / sigma_min (inf when sigma_min = 0).

    Everything not given is computed on first use, from one SVD of L, or, when the control law
    certified L full rank and kept ``normal = L^T L``, from the eigenvalues of L^T L
    (``sigma_i = sqrt(lambda_i)``, relative error below cond(L)^2 * 1e-16 <= 1e-8): the batched
    simulator never asks, the single one reads rank and cond. For one L, rank and cond are numpy scalars.
    """

    __slots__ = ("matrix", "sv_threshold", "_rank", "_normal", "_svd", "_sv", "_cond", "cond_bound")

    def __init__(
        self,
        matrix: FloatArray,
        sv_threshold: float = 1e-6,
        rank: NDArray[np.int64] | None = None,
        normal: FloatArray | None = None,
        svd: tuple[FloatArray, FloatArray, NDArray[np.int64]] | None = None,
        cond_bound: float = math.inf,
    ) -> None:
        """``normal`` (= L^T L, given only with every L certified full rank) implies rank 6;
        ``cond_bound``: a certified upper bound of cond(L) (inf: none known)."""
        self.matrix = matrix
        self.cond_bound = cond_bound
        self.sv_threshold = sv_threshold
        self._rank = rank if rank is not None or svd is None else svd[2]
        self._normal = normal
        self._svd = svd
        self._sv: FloatArray | None = None if svd is None else svd[1]
        self._cond: FloatArray | None = None

    def _decomposition(self) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
        if self._svd is None:
            self._svd = _svd_pseudo_inverse(self.matrix, self.sv_threshold)
        return self._svd

    @property
    def pinv(self) -> FloatArray:
        return self._decomposition()[0]

    @property
    def rank(self) -> NDArray[np.int64]:
        if self._rank is None:
            lead = self.matrix.shape[:-2]
            self._rank = (_SIX if not lead else np.full(lead, 6)) if self._normal is not None else self._decomposition()[2]
        return self._rank

    @property
    def singular_values(self) -> FloatArray:
        if self._sv is None:
            if self._normal is not None:
                self._sv = np.sqrt(np.maximum(np.linalg.eigvalsh(self._normal)[..., ::-1], 0.0))
            else:
                self._sv = self._decomposition()[1]
        return self._sv

    @property
    def cond(self) -> FloatArray:
        if self._cond is None:
            if self._sv is None and self._normal is not None and self._normal.ndim == 2:
                # one L: cond = sqrt(lambda_max / lambda_min) of L^T L, in Python floats
                lam = np.linalg.eigvalsh(self._normal)
                lo, hi = float(lam[0]), float(lam[-1])
                self._cond = np.float64(math.sqrt(hi / lo) if lo > 0.0 else math.inf)
            else:
                sv = self.singular_values
                smax, smin = sv[..., 0], sv[..., -1]
                self._cond = np.divide(smax, smin, out=np.full_like(smin, np.inf), where=smin > 0)[()]
        return self._cond

    def cond_exceeds(self, threshold: float) -> bool:
        """cond(L) > threshold (one L); free when the solve certified cond(L) below the threshold."""
        return self.cond_bound > threshold and bool(self.cond > threshold)

    def take(self, i: int) -> "PseudoInverse":
        """Element i of a batch."""
        out = PseudoInverse(
            self.matrix[i],
            self.sv_threshold,
            None if self._rank is None else self._rank[i],
            None if self._normal is None else self._normal[i],
            None if self._svd is None else (self._svd[0][i], self._svd[1][i], self._svd[2][i]),
            self.cond_bound,
        )
        if self._sv is not None:
            out._sv = self._sv[i]
        return out


def condition_numbers(reports: Sequence[PseudoInverse]) -> FloatArray:
    """cond(L) of many single-L reports (K,), e.g. every step of a run: the same values as each
    report's ``cond``, with the eigenvalues of all pending ``L^T L`` taken in one LAPACK call."""
    pending = [i for i, r in enumerate(reports) if r._cond is None and r._sv is None and r._normal is not None and r._normal.ndim == 2]
    out = np.empty(len(reports))
    if pending:
        lam = np.linalg.eigvalsh(np.array([reports[i]._normal for i in pending]))  # np.array: 4x faster than np.stack here
        lo, hi = lam[:, 0], lam[:, -1]
        with np.errstate(divide="ignore", invalid="ignore"):
            out[pending] = np.where(lo > 0.0, np.sqrt(hi / lo), np.inf)
    done = np.ones(len(reports), bool)
    done[pending] = False
    for i in np.flatnonzero(done):
        out[i] = reports[i].cond
    return out


def _svd_pseudo_inverse(L: FloatArray, sv_threshold: float) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """(L^+, singular values, rank) by SVD, dropping sigma_i <= sv_threshold * sigma_max."""
    U, sv, Vt = np.linalg.svd(L, full_matrices=False)
    keep = sv > sv_threshold * sv[..., :1]
    inv_sv = np.divide(1.0, sv, out=np.zeros_like(sv), where=keep)
    pinv = (np.swapaxes(Vt, -1, -2) * inv_sv[..., None, :]) @ np.swapaxes(U, -1, -2)
    return pinv, sv, np.count_nonzero(keep, axis=-1)[()]


def pseudo_inverse(L: ArrayLike, sv_threshold: float = 1e-6) -> PseudoInverse:
    """SVD pseudo-inverse of the stacked L (..., 2N, 6), dropping sigma_i < threshold * sigma_max.

    ``cond`` is sigma_max / sigma_min over all 6 singular values (inf when sigma_min = 0).
    """
    L = np.asarray(L, dtype=float)
    return PseudoInverse(L, sv_threshold, svd=_svd_pseudo_inverse(L, sv_threshold))


#: An entry of the 6x6 elimination: a Python float for one scenario, a (B,) array for a batch.
Entry = Union[float, FloatArray]


def _sqrt_or_nan(x: float) -> float:
    """sqrt(x) for x > 0, else nan (one scenario: math.sqrt, which IEEE rounds like np.sqrt)."""
    return math.sqrt(x) if x > 0.0 else math.nan


def _sqrt_or_nan_array(x: FloatArray) -> FloatArray:
    """sqrt(x) for a batch: nan where x < 0, but 0 where x = 0 (then the divisions give inf or nan
    where :func:`_sqrt_or_nan` gives nan: both end as an uncertified scenario, solved by the SVD)."""
    return np.sqrt(x)


def _cholesky(M: list[list[Entry]], sqrt: Callable[[Entry], Entry]) -> list[list[Entry]]:
    """Lower factor R of ``M = R R^T`` (6x6 symmetric positive definite, lower triangle used),
    written out entry by entry; where M is not numerically positive definite, ``sqrt`` gives nan
    (or 0, then inf) and so does the rest."""
    R: list[list[Entry]] = [[0.0] * 6 for _ in range(6)]
    for j in range(6):
        Rj = R[j]
        s = M[j][j]
        for k in range(j):
            s = s - Rj[k] * Rj[k]
        Rj[j] = d = sqrt(s)
        for i in range(j + 1, 6):
            Ri = R[i]
            s = M[i][j]
            for k in range(j):
                s = s - Ri[k] * Rj[k]
            Ri[j] = s / d
    return R


def _cholesky_solve(R: list[list[Entry]], b: list[Entry]) -> list[Entry]:
    """x with ``R R^T x = b``: forward then back substitution."""
    y: list[Entry] = []
    for i in range(6):
        s = b[i]
        for k in range(i):
            s = s - R[i][k] * y[k]
        y.append(s / R[i][i])
    x: list[Entry] = [0.0] * 6
    for i in range(5, -1, -1):
        s = y[i]
        for k in range(i + 1, 6):
            s = s - R[k][i] * x[k]
        x[i] = s / R[i][i]
    return x


def _normal_equations_kernel(entries: list[Entry], sqrt: Callable[[Entry], Entry]) -> tuple[Entry, ...]:
    """From the 42 entries of ``[L^T L | L^T e]`` (6 x 7, row-major; the upper triangle is not
    read): x (6), tr(L^T L), ``2 (tr/6)^3`` and ``det R`` (the first bound of :func:`_least_squares`)."""
    M = [entries[7 * i : 7 * i + 7] for i in range(6)]
    R = _cholesky(M, sqrt)
    x = _cholesky_solve(R, [row[6] for row in M])
    trace = ((M[0][0] + M[1][1]) + (M[2][2] + M[3][3])) + (M[4][4] + M[5][5])
    t = trace / 6.0
    det = ((R[0][0] * R[1][1]) * (R[2][2] * R[3][3])) * (R[4][4] * R[5][5])
    return (*x, trace, 2.0 * (t * t * t), det)


class _Symbol:
    """A symbolic entry: arithmetic on it appends one operation to ``ops`` (see :func:`_straight_line`)."""

    __slots__ = ("name", "ops")

    def __init__(self, name: str, ops: list[tuple[str, str, tuple[str, ...]]]) -> None:
        self.name, self.ops = name, ops

    def _emit(self, template: str, *operands: "_Symbol | float") -> "_Symbol":
        name = f"v{len(self.ops)}"
        terms = [o.name if isinstance(o, _Symbol) else repr(float(o)) for o in operands]
        self.ops.append((name, template.format(*terms), tuple(o.name for o in operands if isinstance(o, _Symbol))))
        return _Symbol(name, self.ops)

    def __add__(self, o): return self._emit("{} + {}", self, o)  # noqa: E704
    def __radd__(self, o): return self._emit("{} + {}", o, self)  # noqa: E704
    def __sub__(self, o): return self._emit("{} - {}", self, o)  # noqa: E704
    def __rsub__(self, o): return self._emit("{} - {}", o, self)  # noqa: E704
    def __mul__(self, o): return self._emit("{} * {}", self, o)  # noqa: E704
    def __rmul__(self, o): return self._emit("{} * {}", o, self)  # noqa: E704
    def __truediv__(self, o): return self._emit("{} / {}", self, o)  # noqa: E704
    def __rtruediv__(self, o): return self._emit("{} / {}", o, self)  # noqa: E704
    def __neg__(self): return self._emit("-{}", self)  # noqa: E704


def _straight_line(kernel: Callable[[list[Entry], Callable[[Entry], Entry]], tuple[Entry, ...]], n_inputs: int) -> Callable[..., tuple[Entry, ...]]:
    """``kernel`` compiled, once, into one straight-line Python function ``f(sqrt, *entries)``.

    The kernel (loops over the 6x6 indices, arithmetic on entries, no branch on their values) is
    run on symbolic entries; the recorded operations, in the same order, become the body, each
    intermediate deleted after its last use (a batch's temporaries then stay few and in cache).
    The result computes exactly what the kernel computes, on Python floats (~3x fewer interpreter
    instructions than the loops: one scenario) or on arrays (a batch).
    """
    ops: list[tuple[str, str, tuple[str, ...]]] = []
    args = [_Symbol(f"a{i}", ops) for i in range(n_inputs)]
    outputs = [o.name for o in kernel(args, lambda x: x._emit("sqrt({})", x))]
    last_use = {name: i for i, (_, _, operands) in enumerate(ops) for name in operands}
    body = []
    for i, (name, expression, operands) in enumerate(ops):
        body.append(f"    {name} = {expression}")
        dead = sorted({o for o in operands if last_use[o] == i and o not in outputs})
        if dead:
            body.append(f"    del {', '.join(dead)}")
    source = (
        f"def {kernel.__name__}(sqrt, {', '.join(a.name for a in args)}):\n" + "\n".join(body)
        + f"\n    return ({', '.join(outputs)},)\n"
    )
    namespace: dict = {}
    exec(compile(source, f"<straight-line {kernel.__name__}>", "exec"), namespace)
    return namespace[kernel.__name__]


_NORMAL_EQUATIONS = _straight_line(_normal_equations_kernel, 42)


def certified_cond_limit(sv_threshold: float) -> float:
    """The cond(L) below which the normal-equations path is taken (and certified)."""
    return min(NORMAL_EQUATIONS_MAX_COND, 0.5 / sv_threshold)


def _least_squares(M: FloatArray, e: FloatArray, sv_threshold: float) -> tuple[FloatArray, NDArray[np.int64] | None, FloatArray | None]:
    """``x = M^+ e`` for M (B, 2N, 6), e (B, 2N): (x (B, 6), rank (B,) or None, M^T M or None);
    M^T M is returned only when cond(M) < :func:`certified_cond_limit` was certified for every M.

    Where cond(M) is certified below ``limit`` = min(:data:`NORMAL_EQUATIONS_MAX_COND`,
    0.5/sv_threshold) (then rank M = 6 and M^+ e is the least-squares solution), x solves the
    normal equations ``M^T M x = M^T e`` by Cholesky, ``M^T M = R R^T``; the other scenarios take
    the SVD pseudo-inverse. The certificate (cond(R) = cond(M), |R|_F^2 = tr(M^T M)):
    Guggenheimer-Edelman-Johnson ``cond(R) < 2 (|R|_F / sqrt 6)^6 / det R`` (a few products,
    usually enough), else ``cond(M)^2 <= tr(M^T M) |(M^T M)^-1|_F`` (within a factor 15 of
    cond^2; the 6x6 inverse by LAPACK, for the few the first bound does not clear). nan (M^T M not
    numerically positive definite) fails both.

    One scenario runs the elimination in Python floats, a batch on (B,) arrays: the same IEEE
    operations in the same order, and the same per-matrix LAPACK and BLAS calls, so the results
    agree bit for bit. When no scenario needed the SVD the rank is 6 everywhere (None is returned)
    and ``M^T M`` is returned for the report.
    """
    B = len(M)
    aug = np.concatenate([M, e[..., None]], axis=-1)  # contiguous: the same matrix product for any B
    normal = np.matmul(np.swapaxes(aug[..., :6], -1, -2), aug)  # [M^T M | M^T e] (B, 6, 7)
    limit = certified_cond_limit(sv_threshold)
    if B == 1:
        out = _NORMAL_EQUATIONS(_sqrt_or_nan, *normal.reshape(42).tolist())
        x = np.array([out[:6]])
        if out[7] < limit * out[8]:
            return x, None, normal[..., :6]
        trace, bound, det = (np.array([v]) for v in out[6:])
    else:
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            out = _NORMAL_EQUATIONS(_sqrt_or_nan_array, *normal.reshape(B, 42).T)
        x = np.stack(out[:6], axis=-1)
        trace, bound, det = out[6:]
    ok = bound < limit * det
    rest = np.flatnonzero(~ok & (det > 0.0))  # the second bound, where the first one is not enough
    if len(rest):
        try:
            inverse = np.linalg.inv(normal[rest, :, :6]).reshape(len(rest), 36)
            ok[rest] = trace[rest] * np.sqrt(np.sum(inverse * inverse, axis=-1)) < limit * limit
        except np.linalg.LinAlgError:  # numerically singular after all: the SVD decides
            pass
    bad = np.flatnonzero(~ok)
    if not len(bad):
        return x, None, normal[..., :6]
    P = pseudo_inverse(M[bad], sv_threshold)
    x[bad] = (P.pinv @ e[bad][..., None])[..., 0]
    rank = np.full(B, 6)
    rank[bad] = P.rank
    return x, rank, None


def saturate(T: ArrayLike, max_linear_speed: float | None, max_angular_speed: float | None) -> tuple[FloatArray, FloatArray]:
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
    task, rank, normal = _least_squares(M, np.asarray(error, dtype=float).reshape(B, -1), law.sv_threshold)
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
