"""Peak resident memory of a subprocess (``os.wait4``: that child's own ``ru_maxrss``, not the
largest of every child this process ever waited for). Memory, not time: tests may bound it."""

from __future__ import annotations

import os
import subprocess
import threading
from collections.abc import Sequence


def peak_rss_mb(cmd: Sequence[str], timeout: float = 600.0, **popen) -> tuple[int, float, str]:
    """Run ``cmd``: its exit status, peak RSS [MiB] and stderr. A child still running after
    ``timeout`` seconds is killed (a hang: its status is then -9)."""
    p = subprocess.Popen(list(cmd), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, **popen)
    killer = threading.Timer(timeout, p.kill)
    killer.start()
    try:
        err = p.stderr.read()  # a few lines: read to the end, i.e. until the child exits
        _, status, usage = os.wait4(p.pid, 0)
    finally:
        killer.cancel()
        p.stderr.close()
    p.returncode = os.waitstatus_to_exitcode(status)
    return p.returncode, usage.ru_maxrss / 1024.0, err  # ru_maxrss is in KiB on Linux
