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

It covers: the omnidirectional sensor, analytic features (no noise), infinite lines, at most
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
from ..sensors import LineSensor, OmniLineSensor
from ..sensors.omni import NZ_WARNING
from .scenario import Scenario


class FastPathResult(NamedTuple):
    """What the fast path gives: s, s - s* (2N,), |s - s*| and the law's output."""

    s: FloatArray
    error: FloatArray
    error_norm: float
    control: ControlOutput


class OmniFastPath:
    """The fast path for one scenario and its desired features (built by the simulator whenever
    they change); ``OmniFastPath.build`` gives None where it does not apply."""

    __slots__ = ("a_p", "mode", "gain", "limit", "sv_threshold", "rows", "s_star", "L_star")

    def __init__(self, scenario: Scenario, s_star: FloatArray, L_star: FloatArray) -> None:
        law = scenario.control
        self.a_p = scenario.camera.a_p
        self.mode = law.interaction
        self.gain = float(law.gain)  # type: ignore[arg-type]
        self.sv_threshold = law.sv_threshold
        self.limit = certified_cond_limit(law.sv_threshold)
        self.rows = tuple(zip(*scenario.lines.rows))
        self.s_star = s_star.tolist()
        self.L_star = L_star.tolist()

    @classmethod
    def build(
        cls, scenario: Scenario, sensor: LineSensor, s_star: FloatArray, L_star: FloatArray
    ) -> OmniFastPath | None:
        law, cam = scenario.control, scenario.camera
        applies = (
            isinstance(sensor, OmniLineSensor)
            and sensor.camera is cam
            and scenario.feature_source == "analytic"
            and scenario.noise_px == 0
            and scenario.lines.segments is None
            and len(scenario.lines) <= SCALAR_LINES
            and cam.rim_ratio >= 1.0
            and cam.blind_ratio <= 1.0  # every infinite line is then visible
            and not isinstance(law.gain, AdaptiveGain)
            and law.max_linear_speed is None
            and law.max_angular_speed is None
        )
        return cls(scenario, s_star, L_star) if applies else None

    def evaluate(self, cMo: FloatArray) -> FastPathResult | None:
        """s, the error and the law at pose cMo (4, 4); None where the general path must decide."""
        c = cMo.reshape(16).tolist()
        pose = c[0:3] + c[4:7] + c[8:11] + [c[3], c[7], c[11]]
        a_p, s_star, L_star, mode = self.a_p, self.s_star, self.L_star, self.mode
        s: list[float] = []
        e: list[float] = []
        aug: list[list[float]] = []
        for i, (nl, ul) in enumerate(self.rows):
            nx, ny, nz, ux, uy, uz = frame_change_entries(*pose, *nl, *ul)
            dist = math.sqrt((nx * nx + ny * ny) + nz * nz)  # as OmniLineSensor.check
            if dist < MIN_DISTANCE or abs(nz) / max(dist, 1e-300) < NZ_WARNING:
                return None
            sx, sy = nx / (a_p * nz), ny / (a_p * nz)  # eq. (17), as line_features
            ex, ey = sx - s_star[2 * i], sy - s_star[2 * i + 1]
            s += (sx, sy)
            e += (ex, ey)
            if mode == "desired":
                r1, r2 = L_star[2 * i], L_star[2 * i + 1]
            else:
                L = interaction_entries(nx, ny, nz, ux, uy, uz, a_p)
                r1, r2 = list(L[:6]), list(L[6:])
                if mode == "mean":  # as interaction_for_law: 0.5 * (L + L*)
                    r1 = [0.5 * (x + y) for x, y in zip(r1, L_star[2 * i])]
                    r2 = [0.5 * (x + y) for x, y in zip(r2, L_star[2 * i + 1])]
            aug.append([*r1, ex])
            aug.append([*r2, ey])
        A = np.array(aug)[None]  # [M | e] (1, 2N, 7), laid out as the control law's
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
        control = ControlOutput(np.array(T), np.array(out[:6]), np.float64(g), pinv, np.float64(1.0))
        return FastPathResult(np.array(s), np.array(e), math.sqrt(acc), control)
