"""The pseudo-inverse report of the control law: L^+, singular values, rank and cond(L)
(vpMatrix::pseudoInverse), computed lazily from one SVD or from the eigenvalues of L^T L.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.kernels import FloatArray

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
            self._rank = (
                (_SIX if not lead else np.full(lead, 6)) if self._normal is not None else self._decomposition()[2]
            )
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

    def take(self, i: int) -> PseudoInverse:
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
    pending = [
        i
        for i, r in enumerate(reports)
        if r._cond is None and r._sv is None and r._normal is not None and r._normal.ndim == 2
    ]
    out = np.empty(len(reports))
    if pending:
        lam = np.linalg.eigvalsh(
            np.array([reports[i]._normal for i in pending])
        )  # np.array: 4x faster than np.stack here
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
