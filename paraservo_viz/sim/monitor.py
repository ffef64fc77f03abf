"""Watching a running servo: when it diverges (:class:`DivergenceWatch`), its warnings as a
bounded list of events (:class:`WarningLog`), and what its settings say before it starts
(:func:`control_warnings`). Used alike by :func:`~paraservo_viz.sim.simulator.simulate`
(the run stops) and by the app's live session (the run pauses).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from ..control import AdaptiveGain, ControlLaw
from ..core.kernels import FloatArray, hypot3

#: |e| growing for this many consecutive steps, to over twice its minimum, is divergence; so is
#: |e| never falling below its starting value in this many steps while reaching
#: :data:`RUNAWAY_FACTOR` times it.
DIVERGENCE_STEPS = 100
#: See :data:`DIVERGENCE_STEPS`. A run at its noise floor stays within ~20x of its smallest |e|
#: (1 px noise, 30 000 steps of the paper's scenario: 16x at most); a run that overshoots
#: wildly (lambda dt >> 2) goes far beyond, without growing monotonically.
RUNAWAY_FACTOR = 100.0
#: The camera farther from the world origin than this many times its start or desired distance
#: (and :data:`MIN_RUNAWAY_DISTANCE` at least) has run away: with lambda dt >= 2 a run can fly
#: off to 1e6 m while |e| stays bounded (the ratio features of far lines are bounded).
RUNAWAY_DISTANCE_FACTOR = 1000.0
#: [m] See :data:`RUNAWAY_DISTANCE_FACTOR`.
MIN_RUNAWAY_DISTANCE = 10.0


class DivergenceArrays:
    """The two |e| rules of :class:`DivergenceWatch` for B runs that step together (a batch): row
    b is run b's watch, the same comparisons on the same values, so a run stops at the step where
    its single watch would say ``diverging``. Rows follow the running runs (:meth:`keep`)."""

    def __init__(self, runs: int, steps: int = DIVERGENCE_STEPS) -> None:
        self.steps = steps
        self._last = np.full(runs, np.nan)  # nan: no step yet (no growth)
        self._grow = np.zeros(runs, dtype=np.int64)
        self._min = np.full(runs, np.inf)
        self._start: FloatArray | None = None
        self._count = 0  # steps seen after the start (the same for every run)
        self._fell = np.zeros(runs, dtype=bool)
        self._peak = np.zeros(runs)

    def keep(self, rows: NDArray[np.bool_]) -> None:
        """Keep the runs ``rows`` (a mask over the current ones)."""
        self._last, self._grow, self._min = self._last[rows], self._grow[rows], self._min[rows]
        self._fell, self._peak = self._fell[rows], self._peak[rows]
        if self._start is not None:
            self._start = self._start[rows]

    def update(self, error_norm: FloatArray) -> NDArray[np.bool_]:
        """Take each run's |e| of the next step; which runs diverge (as :meth:`DivergenceWatch.update`)."""
        e = error_norm
        self._grow = np.where(e > self._last, self._grow + 1, 0)
        self._last = e.copy()
        self._min = np.minimum(self._min, e)
        out = (self._grow >= self.steps) & (e > 2.0 * self._min)
        if self._start is None:
            self._start = e.copy()
            return out
        if self._count < self.steps:
            self._count += 1
            self._fell |= e < self._start
            self._peak = np.maximum(self._peak, e)
            if self._count == self.steps:
                out |= ~self._fell & (self._peak > RUNAWAY_FACTOR * self._start)
        return out


def origin_distance(cMo: FloatArray) -> float:
    """|t| of cMo (4, 4): the camera centre's distance to the world origin [m] (|R^T t| = |t|)."""
    x, y, z = cMo[:3, 3].tolist()
    return math.sqrt(x * x + y * y + z * z)


#: A run has settled when the mean |e| over a window is at least this fraction of the mean over
#: the window before (no progress; see :class:`SettleWatch`).
SETTLE_RATIO = 0.9
#: Windows of :class:`SettleWatch`: this many time constants 1/(lambda dt) of the law, and at least
#: :data:`MIN_SETTLE_STEPS` steps.
SETTLE_TIME_CONSTANTS = 3.0
MIN_SETTLE_STEPS = 50
#: the longest window: past any run's max_steps (a gain of 1e-320 1/s gives an infinite one)
MAX_SETTLE_STEPS = 10**12


def settle_window(law: ControlLaw, dt: float) -> int:
    """The steps of one :class:`SettleWatch` window: ``max(MIN_SETTLE_STEPS, ceil(3 / (lambda dt)))``
    with lambda the law's smallest gain (an adaptive gain's ``gain_at_infinity``) [1/s], dt [s]: a
    noise-free run shrinks |e| by ~e^-3 = 0.05 per window, far below :data:`SETTLE_RATIO`."""
    g = law.gain
    lam = g.gain_at_infinity if isinstance(g, AdaptiveGain) else float(g)
    window = SETTLE_TIME_CONSTANTS / (lam * dt)  # inf for a denormal gain: no window ever ends
    return max(MIN_SETTLE_STEPS, math.ceil(min(window, MAX_SETTLE_STEPS)))


class SettleWatch:
    """Whether |e| has stopped decreasing (a noisy run at its noise floor, which never reaches the
    stop tolerance; a run cycling without converging): over consecutive windows of ``window``
    steps (:func:`settle_window`), the mean |e| of the last one is at least :data:`SETTLE_RATIO`
    times that of the one before. The sums run in step order (the batch sums the same way: the
    same bits, :mod:`~paraservo_viz.studies.batch`)."""

    def __init__(self, window: int) -> None:
        self.window = window
        self._sum = 0.0
        self._count = 0
        self._previous: float | None = None

    def update(self, error_norm: float) -> str | None:
        """Take the |e| of the next step; the reason (``settled (...)``) at the end of a window
        without progress."""
        self._sum += error_norm
        self._count += 1
        if self._count < self.window:
            return None
        mean, previous = self._sum / self.window, self._previous
        self._sum, self._count, self._previous = 0.0, 0, mean
        if previous is not None and mean >= SETTLE_RATIO * previous:
            return (
                f"settled (mean |e| {mean:.3g} over the last {self.window} steps, {previous:.3g} over the "
                f"{self.window} before: no progress)"
            )
        return None


class SettleArrays:
    """:class:`SettleWatch` for B runs that step together (a batch): row b is run b's watch, the
    same sums in the same order and the same comparison, so a run settles at the step where its
    single watch would. Rows follow the running runs (:meth:`keep`)."""

    def __init__(self, runs: int, window: int) -> None:
        self.window = window
        self._sum = np.zeros(runs)
        self._count = 0  # steps in the current window (the same for every run)
        self._previous = np.full(runs, np.nan)  # nan: no window yet (not settled)

    def keep(self, rows: NDArray[np.bool_]) -> None:
        """Keep the runs ``rows`` (a mask over the current ones)."""
        self._sum, self._previous = self._sum[rows], self._previous[rows]

    def update(self, error_norm: FloatArray) -> NDArray[np.bool_]:
        """Take each run's |e| of the next step; which runs have settled (as :meth:`SettleWatch.update`)."""
        self._sum += error_norm
        self._count += 1
        if self._count < self.window:
            return np.zeros(len(self._sum), dtype=bool)
        mean = self._sum / self.window
        settled = mean >= SETTLE_RATIO * self._previous  # False for the first window (nan)
        self._sum, self._count, self._previous = np.zeros(len(mean)), 0, mean
        return settled


def distance_scale(cMo: FloatArray, cdMo: FloatArray) -> float:
    """The flown-off rule's scale [m] of a run from cMo to cdMo (4, 4): the larger of the start and
    desired distances to the world origin."""
    return max(origin_distance(cMo), origin_distance(cdMo))


def runaway_distance(scale: FloatArray | float) -> FloatArray:
    """The flown-off distance [m] for a ``distance_scale`` [m] (or an array of them):
    ``max(MIN_RUNAWAY_DISTANCE, RUNAWAY_DISTANCE_FACTOR * scale)``."""
    return np.maximum(MIN_RUNAWAY_DISTANCE, RUNAWAY_DISTANCE_FACTOR * scale)


def flown_off_limit(cMo: FloatArray, cdMo: FloatArray) -> FloatArray:
    """The flown-off distances [m] of :class:`DivergenceWatch` for the starts cMo (B, 4, 4) and the
    desired pose cdMo (4, 4), as the watch computes them for one run: (B,)."""
    start = hypot3(cMo[:, 0, 3], cMo[:, 1, 3], cMo[:, 2, 3])  # as origin_distance
    return runaway_distance(np.maximum(start, origin_distance(cdMo)))


def control_warnings(law: ControlLaw, dt: float) -> list[str]:
    """What the gain and the control period say before a run: near the target the sampled loop is
    ``e_(k+1) = (1 - lambda dt) e_k`` (eq. 16 integrated over dt), which converges only for
    ``lambda dt < 2`` and overshoots (e changes sign every step) above 1. For an adaptive gain
    lambda is its largest value, ``max(gain_at_zero, gain_at_infinity)``. lambda [1/s], dt [s]."""
    g = law.gain
    lam = max(g.gain_at_zero, g.gain_at_infinity) if isinstance(g, AdaptiveGain) else float(g)
    v = lam * dt
    if v <= 1.0:  # the common case (the live session asks at every state): nothing to format
        return []
    what = f"lambda dt = {v:.3g} (gain {lam:g} 1/s, dt {dt:g} s)"
    if v >= 2.0:
        return [
            f"{what} >= 2: the sampled loop cannot converge (near the target e_(k+1) = (1 - lambda dt) e_k "
            "and |1 - lambda dt| >= 1): lower the gain or dt"
        ]
    return [f"{what} > 1: every step overshoots the target (e changes sign each step); lambda dt <= 1 does not"]


class DivergenceWatch:
    """Divergence of |e| over a run, from its successive values (:meth:`update`).

    Two rules, each over :data:`DIVERGENCE_STEPS` steps (``steps``):

    * growth: |e| grew at every one of the last ``steps`` steps and is over twice its minimum;
    * runaway: in the first ``steps`` steps after the start, |e| never fell below its starting
      value and reached :data:`RUNAWAY_FACTOR` times it (an oscillating, exploding run such as
      ``lambda dt = 1000``, whose |e| jumps up and down by orders of magnitude);

    and, where :meth:`update` is given the camera's distance to the world origin [m] and the watch
    a ``distance_scale`` [m] (the larger of the start and desired distances), a third one:

    * flown off: the camera is over ``max(MIN_RUNAWAY_DISTANCE, RUNAWAY_DISTANCE_FACTOR *
      distance_scale)`` from the origin.

    A converging run has neither: its |e| decreases from the first step (e_{k+1} ~ (1 - lambda dt) e_k).
    """

    def __init__(self, steps: int = DIVERGENCE_STEPS, distance_scale: float | None = None) -> None:
        self.steps = steps
        self.set_distance_scale(distance_scale)
        self.reset()

    def set_distance_scale(self, distance_scale: float | None) -> None:
        """The flown-off rule's scale [m] (None: no such rule)."""
        self._far = None if distance_scale is None else float(runaway_distance(float(distance_scale)))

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

    def update(self, error_norm: float, distance: float | None = None) -> str | None:
        """Take the |e| of the next step (and the camera's distance to the world origin [m]); the
        reason (``diverging (...)``) if the run diverges."""
        e = error_norm
        if distance is not None and self._far is not None and not distance <= self._far:
            return f"diverging (the camera flew {distance:.3g} m from the world origin, over {self._far:.3g} m)"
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
_VALUE = re.compile(r"(=|\bby)\s*[-+]?(?:\d[\d.]*(?:e[-+]?\d+)?|inf|nan)", re.IGNORECASE)
_LINE = re.compile(r"\bline \d+")


def warning_kind(warning: str, per_line: bool = True) -> str:
    """What a warning is about, without its figures (a number after "=" or "by", and what follows
    a parenthesis): ``rank(L) = 3 < 6: ...`` and ``rank(L) = 4 < 6: ...`` are one kind, as are
    ``joint velocities scaled by 0.0241 (...)`` and ``... by 0.5 (...)``; ``line 2: ...`` and
    ``line 3: ...`` are two unless ``per_line`` is False (what the app notifies once: a 1000-line
    scenario is not 1000 kinds)."""
    kind = _VALUE.sub(r"\1 #", warning.split(" (")[0])
    return kind if per_line else _LINE.sub("line #", kind)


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

    @property
    def counts(self) -> dict[str, int]:
        """How many times each kind of warning (:func:`warning_kind`) began so far."""
        return dict(self._onsets)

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
