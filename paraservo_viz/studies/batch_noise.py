"""The noise model of Section 4 batched over scenarios: for B poses at once, points on each visible arc,
uniform pixel noise in [-noise_px, noise_px] and the constrained fit (the sensor's own ``measure``),
each scenario drawing from its own random stream.

The sensor's :meth:`~paraservo_viz.sensors.base.LineSensor.measure` works line by line, so the B x N
lines of a batch are measured in one call on the flattened (B N, 3) arrays; the only thing that ties
lines to a scenario is the noise, which :class:`StackedUniform` draws as the single simulator does:
run b's generator gives ``uniform(-noise_px, noise_px, size=(N, M, 2))`` at each of its steps, the
draws of the B runs laid one after the other. Each line's arithmetic (sampling, projection, lift,
scatter matrix, 3x3 eigh per line, features) does not depend on the other lines, so every run gets
the bits of :class:`~paraservo_viz.sim.simulator.Simulator` with ``np.random.default_rng(seed)``
(``tests/studies/test_batch.py``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..core.kernels import FloatArray
from ..sensors import LineSensor


class StackedUniform:
    """A stand-in for one ``np.random.Generator`` that draws ``uniform`` from B generators in turn.

    ``uniform(low, high, size=(B N, M, 2))``: generator b gives rows ``b N .. (b+1) N`` (its
    ``uniform(low, high, size=(N, M, 2))``, as the single simulator would draw).
    """

    def __init__(self, generators: Sequence[np.random.Generator], lines: int) -> None:
        self.generators = generators
        self.lines = lines

    def uniform(self, low: float, high: float, size: tuple[int, ...]) -> FloatArray:
        B, N = len(self.generators), self.lines
        if size[0] != B * N:
            raise ValueError(f"expected {B * N} lines, got {size[0]}")
        out = np.empty(size)
        one = (N, *size[1:])
        for b, g in enumerate(self.generators):
            out[b * N : (b + 1) * N] = g.uniform(low, high, size=one)
        return out


def measure_batch(
    sensor: LineSensor,
    n_c: FloatArray,
    u_c: FloatArray,
    noise_px: float,
    generators: Sequence[np.random.Generator],
    points_per_line: int,
    ends: FloatArray | None,
) -> FloatArray:
    """Features s (B, 2N) measured from noisy arc points at B poses: n_c, u_c (B, N, 3) [m, unit],
    ``ends`` (B, N, 2, 3) segment end points or None; one generator per pose."""
    B, N = n_c.shape[:2]
    flat_ends = None if ends is None else ends.reshape(B * N, 2, 3)
    meas = sensor.measure(
        n_c.reshape(B * N, 3),
        u_c.reshape(B * N, 3),
        noise_px,
        StackedUniform(generators, N),  # type: ignore[arg-type]
        points_per_line,
        flat_ends,
    )
    return meas.s.reshape(B, -1)
