"""The simulator's fast path: one servo iteration of the paper's common case in Python floats.

:meth:`Simulator.evaluate <paraservo_viz.sim.simulator.Simulator.evaluate>` composes the layers
(sensor check, features, interaction matrix, control law), each of which turns its input into
numpy arrays and back: for one pose of a few lines that glue costs more than the arithmetic.
:class:`OmniFastPath` runs the same arithmetic for that case with no glue: the frame change
(:func:`~paraservo_viz.core.lines.frame_change_entries`), s = (n_x, n_y)/(a_p n_z) (eq. 17), L
(:func:`~paraservo_viz.core.features.interaction_entries`, eq. 18-21), one matrix product
``[M | e]^T [M | e]`` and the written-out Cholesky solve of the control law (eq. 16,
:data:`~paraservo_viz.control.normal_equations.NORMAL_EQUATIONS`). The same IEEE operations in the same order
on the same values: it gives the general path's bits (tests/sim/test_simulator.py compares them
step by step), so the batched simulator still agrees with the single one bit for bit.

It covers: the scenario's central camera with the ratio features (the paper's
:class:`~paraservo_viz.sensors.OmniLineSensor`, ``s = (n_x, n_y)/(a_p n_z)``, or a
:class:`~paraservo_viz.sensors.UnifiedLineSensor` of any xi with ``normal_ratio`` features,
``s = (n_x, n_y)/n_z``: the same arithmetic with a_p = 1), a field that sees every infinite line
(its d_z band contains 0, the horizon; otherwise each line's visibility is tested in closed form,
as :func:`~paraservo_viz.core.arcs.band_visible`, and a line within 1e-12 of the band's edge or
outside it goes to the layers), analytic features (no noise), infinite lines, at most
:data:`~paraservo_viz.core.kernels.SCALAR_LINES` of them, a constant gain, no saturation, any of the
three interaction modes. At a pose where anything would need a word (a line near or at a
degeneracy, cond(L) not certified below the warning level), :meth:`evaluate` returns None and
the simulator takes the general path, which reports it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..control import AdaptiveGain, ControlOutput, PseudoInverse, certified_cond_limit
from ..control.normal_equations import NORMAL_EQUATIONS, sqrt_or_nan
from ..core.features import interaction_entries
from ..core.kernels import SCALAR_LINES, FloatArray
from ..core.lines import MIN_DISTANCE, frame_change_entries
from ..scenario.scenario import Scenario
from ..sensors import LineSensor, OmniLineSensor, UnifiedLineSensor
from ..sensors.omni import NZ_WARNING

#: Visibility margin [d_z] of the fast path's closed-form test (the layers decide closer to the edge).
BAND_MARGIN = 1e-12


class FastPathResult(NamedTuple):
    """What the fast path gives: s, s - s* (2N,), |s - s*| and the law's output; ``pose`` and
    ``twist``: the first 12 entries of cMo (row-major) and T (certified finite) as Python floats,
    for the simulator's pose update (:func:`~paraservo_viz.core.se3.integrate_entries`, the
    arithmetic of ``integrate_twist`` on the same floats)."""

    s: FloatArray
    error: FloatArray
    error_norm: float
    control: ControlOutput
    pose: list[float]
    twist: list[float]


class OmniFastPath:
    """The fast path for one scenario and its desired features (built by the simulator whenever
    they change); ``OmniFastPath.build`` gives None where it does not apply."""

    __slots__ = ("a_p", "band", "mode", "gain", "limit", "sv_threshold", "rows", "s_star", "L_star", "_scalars")

    def __init__(self, scenario: Scenario, s_star: FloatArray, L_star: FloatArray, a_p: float) -> None:
        law = scenario.control
        self.a_p = a_p
        dz_lo, dz_hi = scenario.camera.dz_band
        #: None when every infinite line is seen (the band contains the horizon d_z = 0)
        self.band = None if dz_lo <= 0.0 <= dz_hi else (dz_lo + BAND_MARGIN, dz_hi - BAND_MARGIN)
        self.mode = law.interaction
        self.gain = float(law.gain)  # type: ignore[arg-type]
        self.sv_threshold = law.sv_threshold
        self.limit = certified_cond_limit(law.sv_threshold)
        self.rows = tuple(zip(*scenario.lines.rows))
        self.s_star = s_star.tolist()
        self.L_star = L_star.tolist()
        self._scalars = np.float64(self.gain), np.float64(1.0)  # the output's gain and saturation (immutable)

    @classmethod
    def build(
        cls, scenario: Scenario, sensor: LineSensor, s_star: FloatArray, L_star: FloatArray
    ) -> OmniFastPath | None:
        law, cam = scenario.control, scenario.camera
        if isinstance(sensor, OmniLineSensor):
            a_p = sensor.camera.a_p
        elif isinstance(sensor, UnifiedLineSensor) and sensor.feature_set == "normal_ratio":
            a_p = 1.0  # s = (n_x, n_y)/n_z: line_features(n, 1.0), bit for bit
        else:
            return None
        applies = (
            sensor.camera is cam
            and scenario.feature_source == "analytic"
            and scenario.noise_px == 0
            and scenario.lines.segments is None
            and len(scenario.lines) <= SCALAR_LINES
            and not isinstance(law.gain, AdaptiveGain)
            and law.max_linear_speed is None
            and law.max_angular_speed is None
        )
        return cls(scenario, s_star, L_star, a_p) if applies else None

    def evaluate(self, cMo: FloatArray) -> FastPathResult | None:
        """s, the error and the law at pose cMo (4, 4); None where the general path must decide."""
        c = cMo.reshape(16).tolist()
        pose = c[0:3] + c[4:7] + c[8:11] + [c[3], c[7], c[11]]
        a_p, s_star, L_star, mode, band = self.a_p, self.s_star, self.L_star, self.mode, self.band
        s: list[float] = []
        e: list[float] = []
        aug: list[float] = []  # [M | e] row by row, flat
        for i, (nl, ul) in enumerate(self.rows):
            nx, ny, nz, ux, uy, uz = frame_change_entries(*pose, *nl, *ul)
            dist = math.sqrt((nx * nx + ny * ny) + nz * nz)  # as OmniLineSensor.check
            if dist < MIN_DISTANCE or abs(nz) / max(dist, 1e-300) < NZ_WARNING:
                return None
            if band is not None:  # d_z on the open arc: as band_visible, with a margin
                ez = (ux * ny - uy * nx) / dist
                amp = math.hypot(ez, uz)
                if not ((amp if ez > 0 else abs(uz)) >= band[0] and (-amp if ez < 0 else -abs(uz)) <= band[1]):
                    return None
            sx, sy = nx / (a_p * nz), ny / (a_p * nz)  # eq. (17), as line_features (a_p = 1: unified)
            ex, ey = sx - s_star[2 * i], sy - s_star[2 * i + 1]
            s += (sx, sy)
            e += (ex, ey)
            if mode == "desired":
                r1, r2 = L_star[2 * i], L_star[2 * i + 1]
            else:
                L = interaction_entries(nx, ny, nz, ux, uy, uz, a_p)
                r1, r2 = L[:6], L[6:]
                if mode == "mean":  # as interaction_for_law: 0.5 * (L + L*)
                    r1 = [0.5 * (x + y) for x, y in zip(r1, L_star[2 * i])]
                    r2 = [0.5 * (x + y) for x, y in zip(r2, L_star[2 * i + 1])]
            aug += r1
            aug.append(ex)
            aug += r2
            aug.append(ey)
        A = np.array(aug).reshape(1, len(e), 7)  # [M | e] (1, 2N, 7), laid out as the control law's
        normal = np.matmul(np.swapaxes(A[..., :6], -1, -2), A)
        out = NORMAL_EQUATIONS(sqrt_or_nan, *normal.reshape(42).tolist())
        if not out[7] < self.limit * out[8]:  # cond(M) not certified by the first bound
            return None
        g = self.gain
        T = [x * -g for x in out[:6]]
        if not all(map(math.isfinite, T)):
            return None
        acc = e[0] * e[0]  # as error_norm_scalar
        for x in e[1:]:
            acc = acc + x * x
        pinv = PseudoInverse(A[0, :, :6], self.sv_threshold, None, normal[0, :, :6], cond_bound=self.limit)
        gain, saturation = self._scalars
        control = ControlOutput(np.array(T), np.array(out[:6]), gain, pinv, saturation)
        return FastPathResult(np.array(s), np.array(e), math.sqrt(acc), control, c[:12], T)
