"""Exceptions of paraservo-viz. Every message is one line that says what is wrong and where
(:func:`printable`: what a message may show of a text)."""

from __future__ import annotations


def printable(text: str) -> str:
    """``text`` with every non-printable character (newline, ESC and other control characters,
    bidirectional overrides, undecodable bytes) written as a Python escape (``\\n``, ``\\x1b``,
    ``\\u202e``): safe to print on one terminal line."""
    if text.isprintable():
        return text
    return "".join(
        c if c.isprintable() else c.encode("unicode_escape", "backslashreplace").decode("ascii") for c in text
    )


class ParaservoError(ValueError):
    """Base class: bad input or a configuration the method cannot handle."""


class ScenarioError(ParaservoError):
    """An invalid scenario (file, dict or constructor argument). ``where`` is the key path."""

    def __init__(self, where: str, why: str) -> None:
        self.where = where
        self.why = why
        super().__init__(f"{where}: {why}" if where else why)


class DegenerateGeometryError(ParaservoError):
    """The geometry makes the features or the interaction matrix undefined (line ``index``, from 0).

    The message numbers lines from 1, as the image, the legend and the plots do ("line 1" is
    ``lines[0]`` of the scenario file)."""

    def __init__(self, why: str, index: int | None = None) -> None:
        self.index = index
        self.why = why
        super().__init__(f"line {index + 1}: {why}" if index is not None else why)
