"""What a GUI control accepts: the checks every value from a page (or a raw websocket) passes
before it reaches the servo session (:mod:`.controls` applies them).

Each kind checks the *type* first (a number is an ``int`` or ``float`` that is not a ``bool``, or
a short numeric string such as ``"1e-1"``), then that it is finite, then its range or choices.
A refusal is one line that names the control, the value and what it accepts; a number is shown
(``got 19``, ``got nan``), a string only by its length (``got a string of 3 characters``), a
list by its numbers when it is short, otherwise by its length: nothing a page sent is echoed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

#: Longest numeric string accepted for a number ("1e-1", "-0.25"): longer is not a number typed.
MAX_NUMBER_TEXT = 32
#: Longest text accepted by a text box when the control declares no limit [characters].
MAX_TEXT = 1000


class Refusal(ValueError):
    """A value a control does not accept (``why`` completes "NAME: ...")."""

    def __init__(self, why: str) -> None:
        self.why = why
        super().__init__(why)


def shown(value: Any) -> str:
    """A value as a refusal may quote it: numbers as numbers, everything else by type and size."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        try:
            return f"{float(value):g}"
        except OverflowError:  # an int beyond a float
            return f"an integer of {value.bit_length()} bits"
    if value is None:
        return "nothing (null)"
    if isinstance(value, (str, bytes)):
        return f"a {'string' if isinstance(value, str) else 'byte string'} of {len(value)} characters"
    if isinstance(value, (list, tuple)):
        if 0 < len(value) <= 6 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return "[" + ", ".join(f"{float(v):g}" for v in value) + "]"
        return f"a list of {len(value)} item{'s' if len(value) != 1 else ''}"
    if isinstance(value, dict):
        return f"a mapping of {len(value)} key{'s' if len(value) != 1 else ''}"
    return f"a value of type {type(value).__name__}"


def as_number(value: Any) -> float:
    """``value`` as a float: an int or float (not a bool), or a short numeric string
    (exponent notation included); Refusal otherwise. NaN and inf pass (the range refuses them)."""
    if isinstance(value, bool):
        raise Refusal(f"must be a number, got {shown(value)}")
    if isinstance(value, str) and len(value) <= MAX_NUMBER_TEXT:
        try:
            return float(value.strip())
        except ValueError:
            raise Refusal(f"must be a number, got {shown(value)}") from None
    if isinstance(value, (int, float)):
        try:
            return float(value)
        except OverflowError:  # an int beyond a float
            return math.inf if value > 0 else -math.inf
    raise Refusal(f"must be a number, got {shown(value)}")


Bound = float | Callable[[], float] | None


def _bound(b: Bound, default: float) -> float:
    v = b() if callable(b) else b
    return default if v is None else float(v)


def _range_text(lo: float, hi: float, unit: str) -> str:
    return f"[{lo:g}, {hi:g}]" + (f" {unit}" if unit else "")


@dataclass(frozen=True)
class Number:
    """A finite number in [lo, hi] (bounds may be callables read at each check, e.g. a slider
    widened to a scenario's gain), ``unit`` as the label says it; ``integer``: a whole number."""

    lo: Bound = None
    hi: Bound = None
    unit: str = ""
    integer: bool = False

    def bounds(self) -> tuple[float, float]:
        return _bound(self.lo, -math.inf), _bound(self.hi, math.inf)

    def check(self, value: Any) -> float | int:
        lo, hi = self.bounds()
        where = _range_text(lo, hi, self.unit)
        try:
            x = as_number(value)
        except Refusal:
            raise Refusal(f"must be a number in {where}, got {shown(value)}") from None
        if not (math.isfinite(x) and lo <= x <= hi):  # the number (of a text: as parsed)
            raise Refusal(f"must be in {where}, got {f'{x:g}' if isinstance(value, str) else shown(value)}")
        if self.integer:
            if x != round(x):
                raise Refusal(f"must be a whole number in {where}, got {x:g}")
            return int(round(x))
        return x

    def describe(self) -> str:
        return _range_text(*self.bounds(), self.unit)


@dataclass(frozen=True)
class Vector:
    """``n`` finite numbers, each in [lo, hi] ``unit``; optionally a Euclidean norm <= max_norm
    (a rotation vector theta u: |theta u| <= pi)."""

    n: int
    lo: float = -math.inf
    hi: float = math.inf
    unit: str = ""
    max_norm: float | None = None

    def describe(self) -> str:
        norm = f" with a norm <= {self.max_norm:g}" if self.max_norm is not None else ""
        return f"{self.n} numbers in {_range_text(self.lo, self.hi, self.unit)}{norm}"

    def check(self, value: Any) -> tuple[float, ...]:
        bad = Refusal(f"must be {self.describe()}, got {shown(value)}")
        if not isinstance(value, (list, tuple)) or len(value) != self.n:
            raise bad
        try:
            xs = tuple(as_number(v) for v in value)
        except Refusal:
            raise bad from None
        if not all(math.isfinite(x) and self.lo <= x <= self.hi for x in xs):
            raise bad
        if self.max_norm is not None and math.hypot(*xs) > self.max_norm:
            raise Refusal(f"must have a norm <= {self.max_norm:g}, got {shown(value)} (norm {math.hypot(*xs):g})")
        return xs


@dataclass(frozen=True)
class Choice:
    """One of ``options`` (a sequence, or a callable read at each check: a dropdown's options)."""

    options: Sequence[str] | Callable[[], Sequence[str]]

    def choices(self) -> tuple[str, ...]:
        return tuple(self.options() if callable(self.options) else self.options)

    def describe(self) -> str:
        return "one of " + ", ".join(self.choices())

    def check(self, value: Any) -> str:
        if isinstance(value, str) and value in self.choices():
            return value
        raise Refusal(f"must be {self.describe()}, got {shown(value)}")


@dataclass(frozen=True)
class Flag:
    """A checkbox: true or false."""

    def describe(self) -> str:
        return "true or false"

    def check(self, value: Any) -> bool:
        if isinstance(value, bool):
            return value
        raise Refusal(f"must be true or false, got {shown(value)}")


@dataclass(frozen=True)
class Text:
    """A string of at most ``max_len`` characters."""

    max_len: int = MAX_TEXT

    def describe(self) -> str:
        return f"a text of at most {self.max_len} characters"

    def check(self, value: Any) -> str:
        if isinstance(value, str) and len(value) <= self.max_len:
            return value
        raise Refusal(f"must be {self.describe()}, got {shown(value)}")


@dataclass(frozen=True)
class Press:
    """A button: a page sends ``true`` for a click."""

    def describe(self) -> str:
        return "a click (true)"

    def check(self, value: Any) -> bool:
        if value is True:
            return True
        raise Refusal(f"a click must be true, got {shown(value)}")


@dataclass(frozen=True)
class Fixed:
    """A control whose value no page sets with an update (an upload button: files come by
    file transfer; a kind of input the app does not use)."""

    why: str = "is not set by a value"

    def describe(self) -> str:
        return self.why

    def check(self, value: Any) -> Any:
        raise Refusal(f"{self.why}, got {shown(value)}")


@dataclass(frozen=True)
class Upload:
    """An upload button: a file of at most ``max_bytes`` comes by file transfer (an update with a
    value is refused)."""

    max_bytes: int = 16 << 20

    def describe(self) -> str:
        return f"a file of at most {self.max_bytes} bytes, by upload"

    def check(self, value: Any) -> Any:
        raise Refusal(f"changes only by a file upload, got {shown(value)}")

    def check_size(self, size: Any, parts: Any) -> None:
        """A transfer's declared size [bytes] and part count, before any byte is kept."""
        ok = isinstance(size, int) and isinstance(parts, int) and 0 <= size <= self.max_bytes and 0 <= parts <= size
        if not ok:
            if isinstance(size, int) and not isinstance(size, bool) and 0 <= size < 1 << 50:
                got = f"a file of {size} bytes ({size / (1 << 20):.1f} MiB)"  # not "3.00091e+06 bytes"
            else:
                got = f"{shown(size)} bytes" if isinstance(size, int) else "no size"
            limit = f"{self.max_bytes} bytes ({self.max_bytes / (1 << 20):.1f} MiB)"
            raise Refusal(f"accepts a file of at most {limit}, got {got}")


Accepts = Number | Vector | Choice | Flag | Text | Press | Fixed | Upload
