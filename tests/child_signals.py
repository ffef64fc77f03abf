"""How a test's child process stands towards SIGINT, read from /proc (Linux), and a test
process that ignores SIGINT made to pass it on: a suite started as an asynchronous command of a
non-interactive shell (``( bash scripts/test.sh & )``) runs with SIGINT ignored (POSIX), which
every child inherits; a ``basin`` or ``sweep`` child then ran on after its Ctrl-C."""

from __future__ import annotations

import os
import signal
import threading
from pathlib import Path

_FIELDS = ("SigPnd", "ShdPnd", "SigBlk", "SigIgn", "SigCgt")


def signal_state(pid: int) -> str:
    """One line: whether SIGINT is pending, blocked, ignored or caught in process ``pid`` (its main
    thread's mask), and how many of its threads block it."""
    bit = 1 << (signal.SIGINT - 1)
    try:
        lines = Path(f"/proc/{pid}/status").read_text().splitlines()
        fields = dict(line.split(":\t", 1) for line in lines if ":\t" in line)
    except OSError as exc:
        return f"pid {pid}: no /proc status ({exc.strerror})"
    said = [f"{k} {'yes' if int(fields[k], 16) & bit else 'no'}" for k in _FIELDS if k in fields]
    blocking, threads = 0, 0
    for task in Path(f"/proc/{pid}/task").glob("*/status"):
        try:
            blk = next(line for line in task.read_text().splitlines() if line.startswith("SigBlk:"))
        except (OSError, StopIteration):
            continue
        threads += 1
        blocking += bool(int(blk.split(":\t", 1)[1], 16) & bit)
    return f"pid {pid}, SIGINT: {', '.join(said)}; blocked in {blocking} of {threads} threads{RESTORED[0]}"


#: what :func:`let_children_take_sigint` found in this (the test) process, said by signal_state
RESTORED = [""]


def let_children_take_sigint() -> None:
    """Before a Ctrl-C test starts its child: a child inherits an ignored SIGINT, and Python then
    leaves it ignored (``simulate`` installs its own handler, ``basin`` and ``sweep`` do not: they
    ran on after their Ctrl-C with SigIgn set, in suites started in the background). If this process
    ignores SIGINT, its default handler is put back (and signal_state says so)."""
    if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        RESTORED[0] = f" (the test process {os.getpid()} had SIGINT ignored: restored before the child)"
