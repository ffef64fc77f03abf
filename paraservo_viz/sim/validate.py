"""Validation of user-given values: one-line :class:`~paraservo_viz.errors.ScenarioError` messages
naming the key path (or option) and the reason. Shared by the scenario model and its file reader.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from ..core.kernels import FloatArray
from ..errors import ScenarioError


def numbers(v: Any, where: str, shape: tuple[int, ...]) -> FloatArray:
    def bad() -> ScenarioError:
        dims = "x".join(str(s) for s in shape)
        return ScenarioError(
            where, f"must be {'a number' if not shape else 'an array of ' + dims + ' numbers'}, got {short(v)}"
        )

    def is_num(x: Any) -> bool:
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    def walk(x: Any, dims: tuple[int, ...]) -> bool:
        if not dims:
            return is_num(x)
        return isinstance(x, list) and len(x) == dims[0] and all(walk(e, dims[1:]) for e in x)

    if isinstance(v, (np.ndarray, tuple)):
        v = np.asarray(v).tolist()
    if not walk(v, shape):
        raise bad()
    a = np.array(v, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ScenarioError(where, "contains NaN or infinity")
    return a


def short(v: Any) -> str:
    try:
        s = json.dumps(v, allow_nan=False)
    except (TypeError, ValueError):
        s = repr(v)
    return s if len(s) <= 40 else s[:37] + "..."


def check_range(v: Any, where: str, lo: float, hi: float, open_low: bool = False) -> None:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not math.isfinite(v):
        raise ScenarioError(where, f"must be a finite number, got {short(v) if not isinstance(v, np.floating) else v}")
    if (v <= lo if open_low else v < lo) or v > hi:
        raise ScenarioError(where, f"must be in {'(' if open_low else '['}{lo:g}, {hi:g}], got {v:g}")
