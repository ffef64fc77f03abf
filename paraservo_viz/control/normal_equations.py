"""``x = M^+ e`` of the control law by the normal equations, certified, with the SVD as fallback.

Where cond(M) is certified below :data:`NORMAL_EQUATIONS_MAX_COND` (and 0.5/sv_threshold), so that
rank M = 6 and ``M^+ e`` is the least-squares solution, ``M^T M x = M^T e`` is solved by a
Cholesky factorisation written out entry by entry (a kernel, :mod:`paraservo_viz.core.kernels`:
a few us for one scenario, ~0.2 us per scenario vectorised over a batch, the same bits); elsewhere
the SVD pseudo-inverse of :mod:`.pinv`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ..core.kernels import Entry, FloatArray
from .pinv import pseudo_inverse
from .straight_line import straight_line, straight_line_arrays

#: cond(L) up to which the law solves the normal equations: their relative error grows like
#: cond(L)^2 * 1.1e-16, so it stays below ~1e-8; above it (or above 0.5/sv_threshold, where the SVD
#: would start dropping singular values), the SVD pseudo-inverse.
NORMAL_EQUATIONS_MAX_COND = 1e4


def sqrt_or_nan(x: float) -> float:
    """sqrt(x) for x > 0, else nan (one scenario: math.sqrt, which IEEE rounds like np.sqrt)."""
    return math.sqrt(x) if x > 0.0 else math.nan


def sqrt_or_nan_array(x: FloatArray) -> FloatArray:
    """sqrt(x) for a batch: nan where x < 0, but 0 where x = 0 (then the divisions give inf or nan
    where :func:`sqrt_or_nan` gives nan: both end as an uncertified scenario, solved by the SVD)."""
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


def normal_equations_kernel(entries: list[Entry], sqrt: Callable[[Entry], Entry]) -> tuple[Entry, ...]:
    """From the 42 entries of ``[L^T L | L^T e]`` (6 x 7, row-major; the upper triangle is not
    read): x (6), tr(L^T L), ``2 (tr/6)^3`` and ``det R`` (the first bound of :func:`least_squares`)."""
    M = [entries[7 * i : 7 * i + 7] for i in range(6)]
    R = _cholesky(M, sqrt)
    x = _cholesky_solve(R, [row[6] for row in M])
    trace = ((M[0][0] + M[1][1]) + (M[2][2] + M[3][3])) + (M[4][4] + M[5][5])
    t = trace / 6.0
    det = ((R[0][0] * R[1][1]) * (R[2][2] * R[3][3])) * (R[4][4] * R[5][5])
    return (*x, trace, 2.0 * (t * t * t), det)


#: :func:`normal_equations_kernel` compiled to straight-line code: ``NORMAL_EQUATIONS(sqrt, *entries)``.
NORMAL_EQUATIONS = straight_line(normal_equations_kernel, 42)
#: The same for a batch: ``NORMAL_EQUATIONS_ARRAYS(*entries)`` with each entry a (B,) array (any
#: strides) -> (9, B), the outputs as rows; the same bits as :data:`NORMAL_EQUATIONS` per scenario
#: where M^T M is positive definite (np.sqrt: see :func:`sqrt_or_nan_array`).
NORMAL_EQUATIONS_ARRAYS = straight_line_arrays(normal_equations_kernel, 42)
#: Batches smaller than this run :data:`NORMAL_EQUATIONS` on floats per scenario (the array form's
#: ~170 ufunc calls cost ~50 us whatever B; one scenario on floats ~4 us; the same bits).
FLOAT_LOOP_MAX = 8


def solve_normal_equations(normal: FloatArray) -> FloatArray:
    """:func:`normal_equations_kernel` on each [M^T M | M^T e] of ``normal`` (B, 6, 7) -> (9, B):
    x (6 rows), trace, bound, det (floats per scenario for a small batch, else arrays)."""
    B = len(normal)
    if B < FLOAT_LOOP_MAX:
        return np.array([NORMAL_EQUATIONS(sqrt_or_nan, *m) for m in normal.reshape(B, 42).tolist()]).reshape(B, 9).T
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return NORMAL_EQUATIONS_ARRAYS(*normal.reshape(B, 42).T)


def certified_cond_limit(sv_threshold: float) -> float:
    """The cond(L) below which the normal-equations path is taken (and certified)."""
    return min(NORMAL_EQUATIONS_MAX_COND, 0.5 / sv_threshold)


def least_squares(
    M: FloatArray, e: FloatArray, sv_threshold: float
) -> tuple[FloatArray, NDArray[np.int64] | None, FloatArray | None]:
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
    if B != 1:  # a batch (or none): the arrays
        return least_squares_from_cholesky(M, e, normal, solve_normal_equations(normal), sv_threshold)
    limit = certified_cond_limit(sv_threshold)
    out = NORMAL_EQUATIONS(sqrt_or_nan, *normal.reshape(42).tolist())
    x = np.array([out[:6]])
    if out[7] < limit * out[8]:
        return x, None, normal[..., :6]
    trace, bound, det = (np.array([v]) for v in out[6:])
    return _certify_or_svd(M, e, normal, x, trace, bound, det, limit, sv_threshold)


def least_squares_from_cholesky(
    M: FloatArray, e: FloatArray, normal: FloatArray, out: FloatArray, sv_threshold: float
) -> tuple[FloatArray, NDArray[np.int64] | None, FloatArray | None]:
    """:func:`least_squares` (the same results, bit for bit) for B scenarios whose normal equations
    ``normal`` = [M^T M | M^T e] (B, 6, 7) and Cholesky solve ``out`` = :func:`solve_normal_equations`
    (9, B) are already computed: only the second bound and the SVD are left to do. The batched step
    hands over the few scenarios its first bound does not certify (9-14 of a 5000-run piece in most
    steps): recomputing their products and the Python-float Cholesky of each took 5.7 ms per 60 steps
    of B = 10000, this 2.3 ms (~1 % of the step). :func:`least_squares` ends here for any B but 1.
    """
    x = out[:6].T.copy()
    trace, bound, det = out[6:]
    return _certify_or_svd(M, e, normal, x, trace, bound, det, certified_cond_limit(sv_threshold), sv_threshold)


def _certify_or_svd(
    M: FloatArray,
    e: FloatArray,
    normal: FloatArray,
    x: FloatArray,
    trace: FloatArray,
    bound: FloatArray,
    det: FloatArray,
    limit: float,
    sv_threshold: float,
) -> tuple[FloatArray, NDArray[np.int64] | None, FloatArray | None]:
    """The end of :func:`least_squares` once the Cholesky solve ``x`` and its first bound are known."""
    B = len(M)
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
