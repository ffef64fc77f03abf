"""``run_async(coro)``: asyncio.run in a thread of its own.

The browser tests' session-scoped Playwright (sync API) keeps an event loop running in the main
thread of the process that ran them; under pytest-xdist a worker that ran browser tests may run
other test files afterwards, where a plain ``asyncio.run`` would fail with "asyncio.run() cannot
be called from a running event loop". Every test that runs a coroutine goes through this.
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Coroutine
from typing import Any


def run_async(coro: Coroutine[Any, Any, Any]) -> Any:
    """The coroutine's result (its exception re-raised here), run to its end in a new thread."""
    out: dict[str, Any] = {}

    def target() -> None:
        try:
            out["value"] = asyncio.run(coro)
        except BaseException as exc:  # re-raised in the caller
            out["error"] = exc

    t = threading.Thread(target=target)
    t.start()
    t.join()
    if "error" in out:
        raise out["error"]
    return out.get("value")
