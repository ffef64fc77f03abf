"""One q in Python floats: ``(cMw(q), J_c(q))`` of one arm, written out once per chain into straight-line Python.

numpy costs ~1 us per call on 4x4 and 6x6 arrays and :func:`~.kinematics.camera_kinematics` makes
dozens of them; for the simulator's single q the same quantities cost fewer interpreter operations
in Python floats (the contract of :mod:`paraservo_viz.core.kernels`). The chain's constant
matrices are folded into the generated code (products by exact 0 and 1 dropped), so only the
q-dependent arithmetic remains.

The recursion runs from the camera back to the base: with ``X_i`` the camera in the frame of moving
joint i (``X_m = tip eMc``), ``X_{i-1} = O_i Rz(q_i) X_i`` (prismatic: ``O_i Tz(q_i) X_i``; ``O_i``
the constant ``F`` of :func:`~.kinematics._local_parts`, recovered from ``P``), and at the end
``wMc = wMb X_0``, ``cMw = wMc^-1``. Joint i turning at unit rate gives the camera the twist
``Ad(X_i^-1) (0, e_z)``; with ``X_i = (R, p)`` that is

    v = (-R^T p) x (R^T e_z) = -R^T (p x e_z) = p_x R[1, :] - p_y R[0, :],   w = R[2, :]

(prismatic: ``(R[2, :], 0)``), the column of J_c for q entry ``columns[i]`` (m/rad, rad/rad);
the formula of :func:`~.kinematics.camera_kinematics` in another order of operations (results
agree to ~1e-15 relative, ``tests/robot/test_robot_single_q.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..core.kernels import FloatArray
from .kinematics import KinematicChain

#: A generated value: a constant (Python float) or the name of a local of the generated function.
_Value = float | str


class _Writer:
    """Lines of the generated function; :meth:`dot` emits one sum of products, constants folded."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def dot(self, terms: list[tuple[float, _Value, _Value]], const: float = 0.0) -> _Value:
        """``sum_k sign_k a_k b_k + const`` (terms ``(sign_k = +-1, a_k, b_k)``): products of constants
        folded into const, products by 0 dropped, by +-1 written as the other factor; returns a new
        local, or a constant, or an existing name (a lone factor)."""
        parts: list[str] = []
        for sign, a, b in terms:
            if isinstance(a, float) and isinstance(b, float):
                const += sign * a * b
                continue
            if isinstance(b, float):
                a, b = b, a
            if isinstance(a, float):
                k = sign * a
                if k != 0.0:
                    parts.append(f"+ {b}" if k == 1.0 else f"- {b}" if k == -1.0 else f"+ {k!r} * {b}")
            else:
                parts.append(f"{'+' if sign > 0 else '-'} {a} * {b}")
        if not parts:
            return const
        if const != 0.0:
            parts.append(f"+ {const!r}")
        if len(parts) == 1 and parts[0].startswith("+ ") and " " not in parts[0][2:]:
            return parts[0][2:]
        name = f"x{len(self.lines)}"
        expression = " ".join(parts)
        self.lines.append(f"    {name} = " + (expression[2:] if expression[0] == "+" else "-" + expression[2:]))
        return name


def _frames(chain: KinematicChain) -> list[FloatArray]:
    """``F_i = O_i`` (4x4) of each moving joint from ``P`` (:func:`~.kinematics._local_parts`):
    revolute ``[C0, C1, A2, A3]``, prismatic ``A``."""
    out = []
    for parts, prismatic in zip(chain.P, chain.prismatic):
        A, B, C = (parts[:, k].reshape(4, 4) for k in range(3))
        F = A.copy()
        if not prismatic:
            F[:, :2] = C[:, :2]
        out.append(F)
    return out


def camera_state_function(
    chain: KinematicChain, tip_eMc: FloatArray, wMb: FloatArray
) -> Callable[[list[float]], tuple[list[float], list[float]]]:
    """``f(q) -> (cMw, J_c)`` for one q (a list of n floats [rad or m]): cMw row-major (16 floats),
    J_c row-major (6 x n floats), generated for this chain, ``tip eMc`` and ``wMb`` (module docstring)."""
    w = _Writer()
    X: list[list[_Value]] = [[float(v) for v in row] for row in np.asarray(tip_eMc, dtype=float)[:3]]
    cols: dict[int, list[_Value]] = {}
    frames = _frames(chain)
    for i in range(chain.n_moving - 1, -1, -1):
        R0, R1, R2 = X[0][:3], X[1][:3], X[2][:3]
        px, py = X[0][3], X[1][3]
        col = int(chain.columns[i])
        if chain.prismatic[i]:
            cols[col] = [*R2, 0.0, 0.0, 0.0]
            X = [X[0], X[1], [*X[2][:3], w.dot([(1.0, 1.0, X[2][3]), (1.0, 1.0, f"q[{col}]")])]]
        else:
            cols[col] = [*(w.dot([(1.0, px, R1[k]), (-1.0, py, R0[k])]) for k in range(3)), *R2]
            c, s = f"c{i}", f"s{i}"
            w.lines.append(f"    {s} = sin(q[{col}])\n    {c} = cos(q[{col}])")
            a = [w.dot([(1.0, c, X[0][j]), (-1.0, s, X[1][j])]) for j in range(4)]
            b = [w.dot([(1.0, s, X[0][j]), (1.0, c, X[1][j])]) for j in range(4)]
            X = [a, b, X[2]]
        X = _times(w, frames[i], X)
    X = _times(w, np.asarray(wMb, dtype=float), X)
    # cMw = (wMc)^-1: R^T, -R^T t
    cMw: list[_Value] = []
    for r in range(3):
        cMw += [X[0][r], X[1][r], X[2][r], w.dot([(-1.0, X[k][r], X[k][3]) for k in range(3)])]
    cMw += [0.0, 0.0, 0.0, 1.0]
    J = [cols.get(j, [0.0] * 6)[r] for r in range(6) for j in range(chain.n_q)]
    source = (
        "def camera_state(q):\n"
        + "\n".join(w.lines)
        + f"\n    return [{', '.join(map(_text, cMw))}], [{', '.join(map(_text, J))}]\n"
    )
    namespace: dict = {"sin": math.sin, "cos": math.cos}
    exec(compile(source, "<straight-line camera_state>", "exec"), namespace)
    return namespace["camera_state"]


def _times(w: _Writer, F: FloatArray, X: list[list[_Value]]) -> list[list[_Value]]:
    """The top 3 rows of ``F @ [X; 0 0 0 1]`` (F constant 4x4 homogeneous)."""
    return [
        [w.dot([(1.0, float(F[r, k]), X[k][j]) for k in range(3)], float(F[r, 3]) if j == 3 else 0.0) for j in range(4)]
        for r in range(3)
    ]


def _text(v: _Value) -> str:
    return repr(v) if isinstance(v, float) else v
