"""How fast a live run goes: servo seconds per wall-clock second over its last few seconds.

The live loop steps at ``dt / speed`` wall seconds per iteration when it can; a step that costs
more (camera images rendered and tracked at every step, a slow machine) makes the run go slower
than the speed asked for, and the status says so (app/images.status_markdown) instead of showing
"x1" for a run at x0.3.
"""

from __future__ import annotations

from collections import deque

#: [s] of wall time the achieved speed is measured over (the oldest samples beyond it are dropped)
PACE_WINDOW_S = 3.0
#: [s] of wall time a run must have gone on before its achieved speed is given
PACE_MIN_S = 1.0
#: a run is "behind" below this fraction of the speed asked for
BEHIND_FRACTION = 0.9


class PaceMeter:
    """Samples (wall clock [s], servo time t [s]) of a run that goes on; :meth:`achieved` is
    ``(t_last - t_first) / (wall_last - wall_first)`` over the last :data:`PACE_WINDOW_S` (x real
    time: 1 is real time), None before :data:`PACE_MIN_S`. Servo time that goes back (a reset, a
    load) starts over; about one sample per wall-clock millisecond is kept (bounded memory)."""

    def __init__(self, window_s: float = PACE_WINDOW_S, min_s: float = PACE_MIN_S) -> None:
        self._window, self._min = window_s, min_s
        self._samples: deque[tuple[float, float]] = deque()

    def __len__(self) -> int:
        """The samples held."""
        return len(self._samples)

    def clear(self) -> None:
        self._samples.clear()

    def add(self, wall: float, t: float) -> None:
        s = self._samples
        if s and (t < s[-1][1] or wall < s[-1][0]):
            s.clear()
        if len(s) >= 2 and wall - s[-2][0] < 1e-3:
            s[-1] = (wall, t)  # within a millisecond of the one before: replaces the last
        else:
            s.append((wall, t))
        while len(s) > 2 and wall - s[1][0] >= self._window:
            s.popleft()

    def achieved(self) -> float | None:
        if len(self._samples) < 2:
            return None
        (w0, t0), (w1, t1) = self._samples[0], self._samples[-1]
        return None if w1 - w0 < self._min else (t1 - t0) / (w1 - w0)
