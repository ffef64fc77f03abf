"""Validation of user-given values: one-line :class:`~paraservo_viz.errors.ScenarioError` messages
naming the key path (or option) and the reason. Shared by the scenario model and its file reader.

Ranges checked here (units in brackets), beyond the camera's own checks
(:class:`~paraservo_viz.core.camera.ParaCatadioptricCamera`, :class:`~paraservo_viz.core.unified.UnifiedCamera`):

* the principal point ``(K[0][2], K[1][2])`` [px] within one image size of the image:
  ``[-w, 2w] x [-h, 2h]`` (a real lens centres it near the middle of the sensor);
* integers given in JSON with more digits than a float can hold (over 308) are refused wherever
  they appear (:class:`HugeInt`), as are numbers beyond the float range.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..core.kernels import FloatArray
from ..core.unified import CentralCamera
from ..errors import ScenarioError
from ..inputs import describe

#: Integers with more digits than this do not fit in a float (max ~1.8e308).
MAX_INT_DIGITS = 308


class HugeInt:
    """Stands for a JSON integer too large for a float (or for Python's int parser): refused by
    :func:`numbers` and every type check with the key path where it appears."""

    def __init__(self, digits: str) -> None:
        self.digits = len(digits.lstrip("-"))

    def __repr__(self) -> str:
        return f"a {self.digits}-digit integer"


def parse_int(text: str) -> int | HugeInt:
    """``json.loads``'s ``parse_int``: Python ints, or :class:`HugeInt` beyond :data:`MAX_INT_DIGITS`."""
    return HugeInt(text) if len(text.lstrip("-")) > MAX_INT_DIGITS else int(text)


def numbers(v: Any, where: str, shape: tuple[int, ...]) -> FloatArray:
    """``v`` as a float array of ``shape`` (() for one number), refusing anything else, NaN,
    infinities and integers too large for a float, with the key path ``where``."""

    def bad() -> ScenarioError:
        dims = "x".join(str(s) for s in shape)
        return ScenarioError(
            where, f"must be {'a number' if not shape else 'an array of ' + dims + ' numbers'}, got {describe(v)}"
        )

    def is_num(x: Any) -> bool:
        if isinstance(x, HugeInt) or (isinstance(x, int) and not isinstance(x, bool) and abs(x) >= 2**1023):
            raise ScenarioError(where, f"{describe(x)} is too large: numbers must be within the float range")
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


def check_range(v: Any, where: str, lo: float, hi: float, open_low: bool = False, unit: str = "") -> None:
    """``v`` a finite number in ``[lo, hi]`` (``(lo, hi]`` if ``open_low``), else a ScenarioError."""
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not math.isfinite(v):
        raise ScenarioError(
            where, f"must be a finite number, got {describe(v) if not isinstance(v, np.floating) else v}"
        )
    if (v <= lo if open_low else v < lo) or v > hi:
        u = f" {unit}" if unit else ""
        raise ScenarioError(where, f"must be in {'(' if open_low else '['}{lo:g}, {hi:g}]{u}, got {v:g}")


def check_integer(v: Any, where: str, lo: int, hi: int) -> int:
    """``v`` an integer (not a bool) in ``lo..hi``, else a ScenarioError."""
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
        raise ScenarioError(where, f"must be an integer in {lo}..{hi}, got {describe(v)}")
    return int(v)


def check_camera(camera: CentralCamera) -> None:
    """The scenario-level ranges of the camera (module docstring): the principal point."""
    w, h = camera.image_size
    for where, c, size in (("camera.K[0][2]", camera.K[0, 2], w), ("camera.K[1][2]", camera.K[1, 2], h)):
        if not -size <= c <= 2 * size:
            raise ScenarioError(where, f"principal point {c:g} px is over one image size ({size} px) outside the image")
