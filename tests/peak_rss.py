"""Peak resident memory of a subprocess, measured by a small wrapper process that starts it and
reads its ``os.wait4`` usage. Not measured from this process directly: Linux keeps the high-water
mark of the memory a child had before its exec (with fork, a copy of this test process: over 1 GB
late in a long pytest run), so a child of a large process reports at least that process's size.
Memory, not time: tests may bound it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Sequence

#: Runs argv[1:], waits for it and prints "exit-status peak-KiB" (its own ru_maxrss).
_WRAPPER = (
    "import os, subprocess, sys\n"
    "p = subprocess.Popen(sys.argv[1:], stdout=subprocess.DEVNULL)\n"
    "_, status, usage = os.wait4(p.pid, 0)\n"
    "print(os.waitstatus_to_exitcode(status), usage.ru_maxrss, flush=True)\n"
)


def peak_rss_mb(cmd: Sequence[str], timeout: float = 600.0, **popen) -> tuple[int, float, str]:
    """Run ``cmd``: its exit status, peak RSS [MiB] and stderr. A command still running after
    ``timeout`` seconds is killed with its wrapper (a hang: its status is then -9)."""
    p = subprocess.Popen(
        [sys.executable, "-c", _WRAPPER, *cmd],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        **popen,
    )
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, err = p.communicate()
        return -9, float("nan"), err
    code, kib = out.split()[-2:]
    return int(code), int(kib) / 1024.0, err  # ru_maxrss is in KiB on Linux
