"""The batched simulator's fast step: the common case of :class:`~paraservo_viz.sim.fast_path.OmniFastPath`
(its conditions: ratio features s = (n_x, n_y)/(a_p n_z), analytic, noise-free, infinite lines,
constant gain, no saturation) evaluated on B poses at once, with the poses held as the 12 rows of
cMo's entries and the per-line quantities as contiguous (N, B) arrays instead of (B, N, 3) views.

The composed path (:func:`~paraservo_viz.sim.simulator.law_step`) reads strided columns at every
kernel call (the pose entries of (B, 16), n and u of (B, N, 6), L of (B, N, 12)); here each is one
contiguous row. The arithmetic is the same kernels on the same values in the same order
(:func:`~paraservo_viz.core.lines.frame_change_entries`, the sensor's usable-line tests,
:func:`~paraservo_viz.core.features.interaction_entries`, the matrix product ``[M | e]^T [M | e]``
on the same contiguous (B, 2N, 7) array, the Cholesky solve of
:func:`~paraservo_viz.control.normal_equations.solve_normal_equations`, the pose update of
:func:`~paraservo_viz.core.se3.integrate_entries`), so every run keeps the single simulator's bits
(``tests/studies/test_batch.py``). The few scenarios the first condition bound does not certify are
handed to :func:`~paraservo_viz.control.normal_equations.least_squares_from_cholesky` (the end of
``least_squares``: its second bound, or the SVD, on the normal equations and Cholesky solve made here).
bench/batch.py: 0.41-0.42 us per scenario-iteration at B = 1000 (0.51 before the row layout, the
in-place Cholesky and the written-out pose product).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..control.normal_equations import least_squares_from_cholesky, solve_normal_equations
from ..core.features import interaction_entries
from ..core.kernels import FloatArray
from ..core.lines import frame_change_entries
from ..core.se3 import integrate_entries
from ..sensors import LineSensor
from ..sensors.omni import near_axis_ok
from ..sim.fast_path import OmniFastPath

#: Entries of cMo (row-major 4x4) in the order of frame_change_entries: R row by row, then t.
_POSE = (0, 1, 2, 4, 5, 6, 8, 9, 10, 3, 7, 11)


class BatchStep:
    """One iteration for B poses held as the 12 rows (B,) of cMo's entries (R | t, row-major;
    :meth:`rows`, :meth:`matrices`): :meth:`lines` (n, u per line, and which poses see every
    line), :meth:`law` (the twist T and |s - s*|), then :meth:`integrate`."""

    def __init__(self, fast: OmniFastPath, sensor: LineSensor, n: FloatArray, u: FloatArray) -> None:
        self.fast = fast
        self.sensor = sensor
        self.n_w = n.T[..., None]  # (3, N, 1): lines on the outer axis, poses on the inner one
        self.u_w = u.T[..., None]
        N = len(n)
        self.s_star = np.array(fast.s_star).reshape(N, 2).T[..., None]  # (2, N, 1)
        self.L_star = np.array(fast.L_star).reshape(N, 2, 6)

    @classmethod
    def build(cls, scenario, sensor: LineSensor, fast: OmniFastPath | None) -> BatchStep | None:
        """None where the single simulator's fast path would not apply (then the composed path)."""
        if fast is None:
            return None
        return cls(fast, sensor, scenario.lines.n, scenario.lines.u)

    @staticmethod
    def rows(cMo: FloatArray) -> list[FloatArray]:
        """The 12 entries (R | t, row-major) of cMo (B, 4, 4) as contiguous (B,) rows."""
        return list(np.ascontiguousarray(cMo.reshape(-1, 16)[:, :12].T))

    @staticmethod
    def matrices(pose: list[FloatArray]) -> FloatArray:
        """cMo (B, 4, 4) from its 12 rows (:meth:`rows`)."""
        out = np.zeros((len(pose[0]), 4, 4))
        out.reshape(-1, 16)[:, :12] = np.array(pose).T
        out[:, 3, 3] = 1.0
        return out

    def lines(self, pose: list[FloatArray]) -> tuple[list[FloatArray], NDArray[np.bool_]]:
        """(n_x, n_y, n_z, u_x, u_y, u_z) in the camera frames of the poses (12 rows), each (N, B),
        and whether every line is usable at each pose (B,), as the sensor's ``usable``: where the
        field sees every infinite line (the fast path's ``band`` is None) the visibility test is
        always passed and is skipped, as the single simulator's fast path does."""
        entries = list(frame_change_entries(*(pose[k] for k in _POSE), *self.n_w, *self.u_w))
        if self.fast.band is None:
            ok, _ = near_axis_ok(*entries[:3])
        else:
            ok, _ = self.sensor.usable(np.stack(entries[:3], axis=-1), np.stack(entries[3:], axis=-1))
        return entries, ok.all(axis=0)

    @staticmethod
    def integrate(pose: list[FloatArray], T: FloatArray, dt: float) -> list[FloatArray]:
        """The poses after dt with the twists T (6, B): :func:`~paraservo_viz.core.se3.integrate_entries`."""
        return list(integrate_entries(pose, list(T), dt))

    def law(self, entries: list[FloatArray]) -> tuple[FloatArray, FloatArray]:
        """T (6, B) [m/s, rad/s] and |s - s*| (B,) from the lines of :meth:`lines` (the poses kept)."""
        fp = self.fast
        nx, ny, nz, ux, uy, uz = entries
        N, B = nx.shape
        den = fp.a_p * nz  # eq. (17), as line_features
        ex = nx / den - self.s_star[0]
        ey = ny / den - self.s_star[1]
        A = np.empty((N, 2, 7, B))  # [M | e] per line and row, poses inner
        with np.errstate(divide="ignore", invalid="ignore"):
            if fp.mode != "desired":
                L = interaction_entries(nx, ny, nz, ux, uy, uz, fp.a_p)
                for k, x in enumerate(L):
                    A[:, k // 6, k % 6] = x
            if fp.mode == "mean":  # as interaction_for_law: 0.5 * (L + L*)
                A[:, :, :6] = 0.5 * (A[:, :, :6] + self.L_star[..., None])
            elif fp.mode == "desired":
                A[:, :, :6] = self.L_star[..., None]
        A[:, 0, 6] = ex
        A[:, 1, 6] = ey
        aug = np.ascontiguousarray(A.reshape(2 * N, 7, B).transpose(2, 0, 1))  # (B, 2N, 7) as least_squares
        normal = np.matmul(np.swapaxes(aug[..., :6], -1, -2), aug)
        out = solve_normal_equations(normal)
        x = out[:6]  # (6, B)
        bad = np.flatnonzero(~(out[7] < fp.limit * out[8]))
        if len(bad):  # the second bound or the SVD, as the composed law
            M, e = aug[bad, :, :6], aug[bad, :, 6]
            x[:, bad] = least_squares_from_cholesky(M, e, normal[bad], out[:, bad], fp.sv_threshold)[0].T
        T = x * -fp.gain  # (6, B): each component contiguous
        acc = ex[0] * ex[0]  # as error_norm: the squares summed in the order of s
        acc += ey[0] * ey[0]
        for i in range(1, N):
            acc += ex[i] * ex[i]
            acc += ey[i] * ey[i]
        return T, np.sqrt(acc)
