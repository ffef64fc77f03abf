"""The app's "Convergence basin" panel: a small basin map computed off the server process, so the
live servo (and the GIL) are never stalled, then shown as a chart. The job process runs the sweep
engine (:mod:`paraservo_viz.studies.sweep`) on local processes, one per core."""

from __future__ import annotations

import functools
import logging
import multiprocessing
import threading
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any

import numpy as np
import viser

from ..live.session import ServoSession
from ..scenario import scenario_from_json
from ..sensors import CAMERAS
from ..studies.basin import BasinConfig, run_basin
from ..studies.batch import check_batchable
from ..studies.executors import make_executor, stop_pool
from .controls import add_number_box

log = logging.getLogger("paraservo_viz.app")
#: What the panel's boxes accept: the largest start displacement sampled [m] and [rad].
MAX_TRANSLATION_RANGE = (0.01, 2.0)
MAX_ROTATION_RANGE = (0.01, 3.14)
#: The panel's line before a map is drawn (and after a load: the map was of another scenario).
INTRO = (
    "Random initial poses around the desired one; success = converged within 1 mm and 0.1 deg, every line kept in view."
)


def basin_job(
    scenario_json: str, config: dict[str, Any], workers: int | None = None
) -> tuple[np.ndarray, dict[str, float]]:
    """Run in the job process: (rate-curves chart RGB, success rate per camera/mode), on the sweep
    engine with ``workers`` local processes (default: every core; the results do not depend on it).
    matplotlib is imported here, in the job process, not when the app starts."""
    from ..imaging.basin_figures import rate_curves
    from ..imaging.figures import figure_rgb

    executor = make_executor(workers)
    chunk = max(32, -(-int(config["samples"]) // executor.workers))  # one chunk per worker and camera
    try:
        res = run_basin(scenario_from_json(scenario_json), BasinConfig(**config), executor=executor, chunk=chunk)
    finally:
        executor.close()
    return figure_rgb(rate_curves(res), dpi=105), res.summary()


class BasinPanel:
    """Controls, a background job and its result image."""

    def __init__(
        self,
        gui: viser.GuiApi,
        session: ServoSession,
        notify: Callable[..., None],
        guard: Callable[[Callable[..., Any]], Callable[..., Any]],
        fov_deg: Callable[[], float],
    ) -> None:
        self.session = session
        self._notify = notify
        self._fov_deg = fov_deg  # the app's perspective field of view, read at each run
        self._lock = threading.Lock()  # viser runs click handlers concurrently: one job at a time
        self._pool: ProcessPoolExecutor | None = None
        self._stopped = False
        self._future: Future | None = None
        self._generation = 0  # counts the loads (forget): a job's result is shown only for its own
        self.samples = gui.add_slider("samples", min=20, max=1000, step=10, initial_value=100)
        self.max_t = add_number_box(gui, "max translation", "m", 0.3, *MAX_TRANSLATION_RANGE)
        self.max_r = add_number_box(gui, "max rotation", "rad", 0.6, *MAX_ROTATION_RANGE)
        self.cameras = gui.add_dropdown("cameras", ("both", "omni", "perspective"), initial_value="both")
        self.run = gui.add_button("Run basin map")
        self.status = gui.add_markdown(INTRO)
        self.image = gui.add_image(
            np.full((330, 760, 3), 255, np.uint8),
            label="success rate vs initial displacement",
            format="png",
            visible=False,
        )
        self.run.on_click(guard(self._start))

    def _start(self, event: Any) -> None:
        with self._lock:
            self._start_locked(event)

    def _start_locked(self, event: Any) -> None:
        if self._future is not None and not self._future.done():
            self._notify(event.client, "Busy", "a basin map is already running", color="yellow")
            return
        fov = float(self._fov_deg())
        config = {
            "samples": int(self.samples.value),
            "max_translation": float(self.max_t.value),
            "max_rotation": float(self.max_r.value),
            "cameras": CAMERAS if self.cameras.value == "both" else (self.cameras.value,),
            "modes": (self.session.scenario.control.interaction,),
            "fov_deg": fov,
            "steps": 2000,
        }
        BasinConfig(**config)  # bad values are refused here (ScenarioError -> the app's message)
        check_batchable(self.session.scenario)  # an arm: the batch moves a free camera
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
        self.status.content = (
            f"running {config['samples']} samples x {len(config['cameras'])} camera(s) in the background..."
        )
        self._future = self._pool.submit(basin_job, self.session.scenario.to_json(), config)
        self._future.add_done_callback(functools.partial(self._done, generation=self._generation))

    def forget(self) -> None:
        """A new scenario is loaded: the map shown (or being drawn) is of the previous one: hidden,
        and a job still running is reported as such when it ends."""
        self._generation += 1
        self.image.visible = False
        self.status.content = INTRO

    def _done(self, future: Future, generation: int) -> None:
        if self._stopped:  # the app is ending: its worker was stopped, nothing to show
            return
        if generation != self._generation:
            if not future.cancelled():
                self.status.content = (
                    "a basin map of the previous scenario ended (not shown): run it again for this one"
                )
            return
        try:
            img, summary = future.result()
        except Exception as exc:
            log.exception("basin job failed")
            self.status.content = f"**basin map failed:** {exc}"
            return
        self.image.image = img
        self.image.visible = True
        self.status.content = "success rate: " + ", ".join(f"{k} {v * 100:.0f}%" for k, v in summary.items())

    @property
    def busy(self) -> bool:
        return self._future is not None and not self._future.done()

    def shutdown(self) -> None:
        """The app stops: a map still being drawn is ended at once; an idle job process is given
        a second to end on its own (then the temporary folder of the forkserver its sweep started
        goes with it)."""
        self._stopped = True
        if self._pool is not None:
            stop_pool(self._pool, grace_s=0.0 if self.busy else 1.0)
