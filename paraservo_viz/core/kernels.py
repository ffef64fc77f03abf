"""The scalar/array kernel contract, stated once for the whole package.

A *kernel* is a function written out entry by entry (``r00 * ux + r01 * uy + ...``) whose
arguments are :data:`Entry` values: either Python floats (one pose, a few lines) or numpy arrays
that broadcast poses against lines (a batch). It has no branch on the values, so both evaluations
run the same IEEE operations in the same order and give the same bits. The frame change of lines
(:func:`~paraservo_viz.core.lines.frame_change_entries`), the interaction matrix
(:func:`~paraservo_viz.core.features.interaction_entries`), the SE(3) exponential
(:mod:`~paraservo_viz.core.se3`) and the normal-equations solve of the control law
(:mod:`paraservo_viz.control.normal_equations`) are kernels.

Why both: numpy costs ~1 us per call on tiny arrays, more than the arithmetic of one servo
iteration of a few lines, so one scenario is evaluated in Python floats; a batch of B scenarios
(the basin maps) is evaluated on (B,) arrays. Because the bits agree, the batched simulator
reproduces the single one exactly (``tests/studies/test_batch.py``) and the fast path reproduces the
composed layers (``tests/sim/test_simulator.py``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
#: A quantity of one line / one pose (Python float), or an array of them (lines, poses, batch).
Entry = float | FloatArray

#: Up to this many lines of one pose, the per-line kernels run in Python floats; beyond it, on arrays.
SCALAR_LINES = 16


def hypot3(x: FloatArray, y: FloatArray, z: FloatArray) -> FloatArray:
    """|(x, y, z)| of arrays written out, ``sqrt((x^2 + y^2) + z^2)``: the one order of these sums
    used wherever one pose and a batch must agree (Python floats: the same with ``math.sqrt``)."""
    return np.sqrt((x * x + y * y) + z * z)


def norm3(X: FloatArray) -> FloatArray:
    """|X| over the last axis (3 entries), :func:`hypot3` of its components: the same bits for any
    leading shape (a batch of lines or one), as np.linalg.norm gives here but without its reduction
    over a length-3 axis (~3x slower on (B N M, 3) arrays, and its order is numpy's to choose)."""
    return hypot3(X[..., 0], X[..., 1], X[..., 2])
