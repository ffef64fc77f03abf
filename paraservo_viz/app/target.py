"""The desired pose's history for "undo target change" (no viser here): the targets before each
change, a continuous gizmo drag counting as one change."""

from __future__ import annotations

import time

import numpy as np

#: a change within this many seconds of the previous one belongs to the same change (a drag) [s]
DRAG_GAP_S = 0.6
#: targets remembered
DEPTH = 20


class TargetHistory:
    """``before_change(current)`` before every target change; ``undo()`` the target to go back to."""

    def __init__(self, clock=time.monotonic) -> None:
        self._stack: list[np.ndarray] = []
        self._clock = clock
        self._last = -np.inf

    def before_change(self, current: np.ndarray, continuous: bool = False) -> None:
        """Remember ``current`` (the pose vector in force) unless this change continues a drag
        (``continuous``, within :data:`DRAG_GAP_S` of the previous one)."""
        now = self._clock()
        if not (continuous and now - self._last < DRAG_GAP_S):
            self._stack = [*self._stack[-(DEPTH - 1) :], np.array(current, dtype=float)]
        self._last = now if continuous else -np.inf  # only drag messages continue a change

    def undo(self) -> np.ndarray | None:
        """The target before the last change (None: nothing to undo)."""
        self._last = -np.inf
        return self._stack.pop() if self._stack else None

    def clear(self) -> None:
        self._stack.clear()

    def __len__(self) -> int:
        return len(self._stack)
