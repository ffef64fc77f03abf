"""The app's bounded recording ("every step is recorded"): the simulator's columnar
:class:`~paraservo_viz.sim.recording.Recorder` (one implementation for the CLI and the app: at most
``capacity`` rows, the older half thinned when full, :attr:`Recorder.notice` says so), and the
process's resident memory that its bound is checked against.
"""

from __future__ import annotations

import os

from ..sim.recording import DEFAULT_CAPACITY, Recorder

__all__ = ["DEFAULT_CAPACITY", "Recorder", "rss_mb"]


def rss_mb() -> float:
    """Resident memory of this process [MB] (Linux /proc): what the recording's bound is checked against."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
