"""Watching a running servo: when it diverges (:class:`DivergenceWatch`), and its warnings as a
bounded list of events (:class:`WarningLog`). Used alike by :func:`~paraservo_viz.sim.simulator.simulate`
(the run stops) and by the app's live session (the run pauses).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable

#: |e| growing for this many consecutive steps, to over twice its minimum, is divergence; so is
#: |e| never falling below its starting value in this many steps while reaching
#: :data:`RUNAWAY_FACTOR` times it.
DIVERGENCE_STEPS = 100
#: See :data:`DIVERGENCE_STEPS`. A run at its noise floor stays within ~20x of its smallest |e|
#: (1 px noise, 30 000 steps of the paper's scenario: 16x at most); a run that overshoots
#: wildly (lambda dt >> 2) goes far beyond, without growing monotonically.
RUNAWAY_FACTOR = 100.0


class DivergenceWatch:
    """Divergence of |e| over a run, from its successive values (:meth:`update`).

    Two rules, each over :data:`DIVERGENCE_STEPS` steps (``steps``):

    * growth: |e| grew at every one of the last ``steps`` steps and is over twice its minimum;
    * runaway: in the first ``steps`` steps after the start, |e| never fell below its starting
      value and reached :data:`RUNAWAY_FACTOR` times it (an oscillating, exploding run such as
      ``lambda dt = 1000``, whose |e| jumps up and down by orders of magnitude).

    A converging run has neither: its |e| decreases from the first step (e_{k+1} ~ (1 - lambda dt) e_k).
    """

    def __init__(self, steps: int = DIVERGENCE_STEPS) -> None:
        self.steps = steps
        self.reset()

    def reset(self, error_norm: float | None = None) -> None:
        """A new start; ``error_norm``: |e| there if already measured (the growth rule compares the
        next step with it); the runaway rule's start value is the next step's |e|."""
        self._last = error_norm
        self._start: float | None = None
        self._grow = 0
        self._min = math.inf
        self._count = 0
        self._peak = 0.0
        self._fell = False

    def update(self, error_norm: float) -> str | None:
        """Take the |e| of the next step; the reason (``diverging (...)``) if the run diverges."""
        e = error_norm
        last = self._last
        self._grow = self._grow + 1 if last is not None and e > last else 0
        self._last = e
        self._min = min(self._min, e)
        if self._grow >= self.steps and e > 2.0 * self._min:
            return f"diverging (|e| grew for {self.steps} steps, now {e:.3g})"
        if self._start is None:
            self._start = e
            return None
        if self._count < self.steps:
            self._count += 1
            self._fell = self._fell or e < self._start
            self._peak = max(self._peak, e)
            if self._count == self.steps and not self._fell and self._peak > RUNAWAY_FACTOR * self._start:
                return (
                    f"diverging (|e| never fell below its start value {self._start:.3g} in {self.steps} steps "
                    f"and reached {self._peak:.3g}, now {e:.3g})"
                )
        return None


#: Occurrences of one kind of warning listed in full; later ones are counted.
LISTED_REPEATS = 1
_VALUE = re.compile(r"=\s*[-+]?(?:\d[\d.]*(?:e[-+]?\d+)?|inf|nan)", re.IGNORECASE)


def warning_kind(warning: str) -> str:
    """What a warning is about, without its figures: ``rank(L) = 3 < 6: ...`` and
    ``rank(L) = 4 < 6: ...`` are one kind; ``line 2: ...`` and ``line 3: ...`` are two."""
    return _VALUE.sub("= #", warning.split(" (")[0])


class WarningLog:
    """The warnings of a run as events ``step k: warning``, one per onset (a warning that holds for
    many steps is one event), at most :data:`LISTED_REPEATS` onsets of each kind in full; the
    others are counted and summarised by :meth:`finish` (``... repeated N more times``), so a long
    run gives a bounded number of lines."""

    def __init__(self) -> None:
        self.events: list[str] = []
        self._active: set[str] = set()
        self._onsets: dict[str, int] = {}
        self._last: dict[str, int] = {}
        self._first: dict[str, int] = {}

    @property
    def active(self) -> bool:
        return bool(self._active)

    def update(self, k: int, warnings: Iterable[str]) -> None:
        """The warnings of step ``k``."""
        now = set()
        for w in warnings:
            kind = warning_kind(w)
            now.add(kind)
            if kind in self._active:
                continue
            n = self._onsets.get(kind, 0) + 1
            self._onsets[kind] = n
            self._first.setdefault(kind, k)
            self._last[kind] = k
            if n <= LISTED_REPEATS:
                self.events.append(f"step {k}: {w}")
        self._active = now

    def finish(self) -> list[str]:
        """The events, with one closing line per kind of warning that came back more often."""
        out = list(self.events)
        for kind, n in self._onsets.items():
            if n > LISTED_REPEATS:
                out.append(
                    f"steps {self._first[kind]}-{self._last[kind]}: {kind}: repeated {n - LISTED_REPEATS} more times"
                )
        return out
