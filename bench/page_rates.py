"""The 3D view's rate per browser (issue 20): what each page gets with 1 and with 3 pages.

The app runs in this process (``AppConfig(port=0, scene_hz=10, run_ends=False)``, the servo at
x1: 50 steps/s) and each page is a headless Chromium of its own (software WebGL: every browser
here is "a laptop without a GPU"; one process per page, so that no page shares another's GPU
process, as on separate machines; they share the 2 cores). Page 1 wants the 3D view at 1 Hz (the
no-GPU hint), the others at 10 Hz. Over ``--seconds`` of the run each page's images/s (logged in
the page: every new omni image src) and 3D updates/s (counted on the server) are printed, with
the server process's CPU (% of a core).

With per-page rates (this code) page 1 is set to 1 Hz and the others to 10 Hz in their own
controls. With an app whose rate is one server-wide value (``ServoApp.scene_rate``: the code
before issue 20, e.g. ``PYTHONPATH=<older checkout> python bench/page_rates.py``) the two
choices are run in turn: everyone at 10 Hz (the fast users' choice) and everyone at 1 Hz (the
no-GPU user's choice), since the last one to move the slider sets it for all. The server's CPU
is the whole process's (servo, images, 3D); the 3D updates' share is the viewer thread's CPU in
them (the page scenes' ticks; before, the shared scene's and the arm's updates).

Run: ``python bench/page_rates.py [--seconds 8] [--pages 1 3]``. Prints figures only.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "browser"))
from pages import CHROMIUM, CHROMIUM_ARGS, connect, restore, run_log, start_run_log  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402

from paraservo_viz.app import AppConfig, ServoApp  # noqa: E402

SLOW_HZ, FAST_HZ = 1.0, 10.0


def counters(app: ServoApp, pages: list) -> tuple[list[int], int, float]:
    """(3D updates so far, per page; the shared scene's updates; the 3D CPU so far [s])."""
    own = [getattr(app.pages.of(u.client_id), "scene", None) for u in pages]
    return [0 if s is None else s.updates for s in own], int(SPENT["shared"]), SPENT["cpu"]


#: CPU [s] the viewer thread spent in the 3D updates (the page scenes' ticks, or the shared scene's
#: and the arm's updates), and the shared scene's updates (an app without per-page rates)
SPENT = {"cpu": 0.0, "shared": 0}


def timed(fn, shared: bool = False):
    """``fn`` with its thread CPU time added to SPENT (and, ``shared``, its calls counted)."""

    def wrapper(*a, **k):
        t = time.thread_time()
        try:
            return fn(*a, **k)
        finally:
            SPENT["cpu"] += time.thread_time() - t
            SPENT["shared"] += shared

    return wrapper


def instrument(app: ServoApp) -> None:
    if hasattr(app, "page_scenes"):
        app.page_scenes.tick = timed(app.page_scenes.tick)  # type: ignore[method-assign]
    else:
        app.scene.update = timed(app.scene.update, shared=True)  # type: ignore[method-assign]
        app.robot.update = timed(app.robot.update)  # type: ignore[method-assign]


def measure(app: ServoApp, pages: list, seconds: float) -> list[tuple[float, float]]:
    """[(images/s, 3D updates/s)] per page over ``seconds`` of the run, and the server's CPU."""
    for u in pages:
        start_run_log(u)
    own0, shared0, cpu0 = counters(app, pages)
    c0, w0, t0 = time.process_time(), time.monotonic(), time.time() * 1000.0
    time.sleep(seconds)
    c1, w1, t1 = time.process_time(), time.monotonic(), time.time() * 1000.0
    own1, shared1, cpu1 = counters(app, pages)
    dt = w1 - w0
    rows = []
    for i, u in enumerate(pages):
        img = [t for t in run_log(u)["img"] if t0 <= t <= t1]
        ups = (own1[i] - own0[i]) / dt if hasattr(app, "page_scenes") else (shared1 - shared0) / dt
        rows.append((len(img) / dt, ups))
    rows.append((100.0 * (c1 - c0) / dt, 100.0 * (cpu1 - cpu0) / dt))
    return rows


def set_rates(app: ServoApp, pages: list, shared_hz: float | None) -> None:
    if hasattr(app, "page_scenes"):  # per page: page 1 at 1 Hz, the others at 10 Hz
        for i, u in enumerate(pages):
            app.pages.of(u.client_id).scene_rate.value = SLOW_HZ if i == 0 else FAST_HZ
    else:
        app.scene_rate.value = shared_hz


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=8.0, help="length of each measurement window")
    ap.add_argument("--pages", type=int, nargs="+", default=[1, 3], help="numbers of pages to run")
    args = ap.parse_args()
    if args.seconds <= 0 or any(n < 1 or n > 5 for n in args.pages):
        ap.error("--seconds must be > 0 and --pages in 1-5")
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    app = ServoApp(AppConfig(port=0, scene_hz=FAST_HZ, run_ends=False)).start()
    per_page = hasattr(app, "page_scenes")
    instrument(app)
    print(f"3D rate: {'per page (page 1 at 1 Hz, others 10 Hz)' if per_page else 'one server-wide value'}")
    choices = [None] if per_page else [FAST_HZ, SLOW_HZ]
    with sync_playwright() as p:
        try:
            for n in args.pages:
                restore(app)
                browsers = [
                    p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS) for _ in range(n)
                ]
                pages = [connect(b, app, f"page{i + 1}")[0] for i, b in enumerate(browsers)]
                app.session.run()
                for hz in choices:
                    set_rates(app, pages, hz)
                    time.sleep(3.0)  # the new pages' first 3D frames, the rate in force
                    rows = measure(app, pages, args.seconds)
                    what = "rates per page" if hz is None else f"all pages at {hz:g} Hz"
                    print(f"{n} page(s), {what}, {args.seconds:g} s, load {os.getloadavg()[0]:.2f}:")
                    for i, (fps, ups) in enumerate(rows[:-1]):
                        rate = (SLOW_HZ if i == 0 else FAST_HZ) if hz is None else hz
                        print(f"  page {i + 1} ({rate:g} Hz): {fps:5.1f} images/s, {ups:5.2f} 3D updates/s")
                    print(f"  server CPU {rows[-1][0]:.0f} % of a core, of which the 3D updates {rows[-1][1]:.2f} %")
                app.session.pause()
                for b in browsers:
                    b.close()
                time.sleep(1.0)
        finally:
            app.stop()


if __name__ == "__main__":
    main()
