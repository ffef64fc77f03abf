"""A basin job that waits for the test's go before it runs (imported by the job's spawned process).

The basin panel's job is a few hundred milliseconds on a fast machine: a test that checks what the
app does *while* a job runs ("Busy" on a second click, the servo stepping on) holds the job in its
worker process until it has checked, then lets it run.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from paraservo_viz.app.basin_panel import basin_job

#: The longest a held job waits for its go [s] (a test that died must not leave a worker behind).
HOLD_LIMIT_S = 120.0


def held_basin_job(go: str, scenario_json: str, config: dict[str, Any], workers: int | None = None):
    """Wait until the file ``go`` exists (or HOLD_LIMIT_S), then run the real ``basin_job``."""
    end = time.monotonic() + HOLD_LIMIT_S
    while not Path(go).exists() and time.monotonic() < end:
        time.sleep(0.02)
    return basin_job(scenario_json, config, workers)
