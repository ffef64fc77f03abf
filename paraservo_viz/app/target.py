"""The desired pose's history for "undo target change" (no viser here): the targets before each
change, a gizmo drag counting as one change (from its grab to its release, as viser reports them;
gizmo messages without those, within :data:`DRAG_GAP_S` of each other)."""

from __future__ import annotations

import time

import numpy as np

#: a gizmo change within this many seconds of the previous one belongs to the same change, when no
#: grab and release say where the drag starts and ends (raw messages; a last message handled after
#: the release) [s]
DRAG_GAP_S = 0.6
#: targets remembered
DEPTH = 20


class TargetHistory:
    """``before_change(current)`` before every target change; ``undo()`` the target to go back to."""

    def __init__(self, clock=time.monotonic) -> None:
        self._stack: list[np.ndarray] = []
        self._clock = clock
        self._last = -np.inf
        self._drags: dict[object, bool] = {}  # a page's drag in progress -> its change remembered yet

    def drag_phase(self, phase: str, key: object) -> None:
        """A page (``key``) grabbed (``phase`` "start", viser's) the gizmo: its next change is a new
        one, the rest of the drag belongs to it whatever the time between the messages (a busy
        page's come > 1 s apart), until its release ("end")."""
        if phase == "start":
            self._drags[key] = False
        elif phase == "end":
            self._drags.pop(key, None)

    def before_change(self, current: np.ndarray, continuous: bool = False, key: object = None) -> None:
        """Remember ``current`` (the pose vector in force) unless this change continues a drag:
        ``continuous`` (a gizmo message) from page ``key`` between its grab and release, or,
        outside those, within :data:`DRAG_GAP_S` of the previous gizmo message."""
        now = self._clock()
        if continuous and key in self._drags:
            if not self._drags[key]:
                self._push(current)
                self._drags[key] = True
        elif not (continuous and now - self._last < DRAG_GAP_S):
            self._push(current)
        self._last = now if continuous else -np.inf  # only drag messages continue a change

    def _push(self, current: np.ndarray) -> None:
        self._stack = [*self._stack[-(DEPTH - 1) :], np.array(current, dtype=float)]

    def undo(self) -> np.ndarray | None:
        """The target before the last change (None: nothing to undo)."""
        self._last = -np.inf
        return self._stack.pop() if self._stack else None

    def clear(self) -> None:
        self._stack.clear()
        self._drags.clear()

    def __len__(self) -> int:
        return len(self._stack)
