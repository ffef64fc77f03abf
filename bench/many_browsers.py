"""Five browsers on one running servo (issue 5): how fast, measured (issue 24 moved these figures
out of tests/browser/test_many_browsers.py, which keeps the correctness checks).

The app runs in this process (``AppConfig(port=0, scene_hz=1, run_ends=False)``, the browser
tests' app) and five headless Chromium pages (each a browser context of its own, the helpers of
``tests/browser/pages.py``) follow one servo at x10 (500 steps/s), in the test's phases:

1. **rate baseline**: the session's steps/s over a fixed window with 0 pages, then with 1 page;
2. **five pages** (2-5 connect while paused, see (b)): every page's images/s and status
   staleness over three windows (its status step against the server's, beyond the period between
   two status pushes), and the servo's steps/s with 5 pages over the 0-1 page baseline (a ratio:
   the machine's other load mostly cancels) [>= MIN_RATE_RATIO];
3. **the server keeps answering**: the app's page over HTTP and a new websocket client's first
   message [<= 5 s each]; Pause clicked in page 3: from the page's click event to the session
   paused [<= 2 s], and until all five pages show it;
4. **closing four pages**: the fifth's images/s and the servo's rate over one longer window;
5. **memory**: the server's RSS at each phase.

Each page logs, in the page, every new omni image src and every new status step with its time
(a MutationObserver; page clock = this machine's epoch clock), and the bench samples the server's
step counter every 20 ms during each window; the logs are read once the pages are paused again.

Two deliberate choices, both measured on the 2-core test machine (figures in the report of
issue 5): (a) each page is shrunk to 640x400 once connected: Chromium's GPU process renders the
WebGL of *all* pages in software, at nice -8 (above the server), and a 1280x800 viser page costs
it ~25 % of a core even when idle (~12 % at 640x400); with four full-size pages streaming, a
fifth did not connect within the fixture's 30 s. (b) pages 2-5 connect while the servo is
paused (the first while it runs): next to >= 3 small pages receiving the image stream, a loading
page took 18-30 s to connect or failed the fixture's waits.

Run: ``python bench/many_browsers.py [--window 2]``. Prints figures, each target in brackets.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import viser
from websockets.sync.client import connect as ws_connect

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "browser"))
from pages import (  # noqa: E402  (the browser tests' helpers)
    BUSY_CLICK_TIMEOUT_MS,
    CHROMIUM,
    CHROMIUM_ARGS,
    SCENE_HZ,
    close_all_but_last,
    connect,
    follow_the_run,
    restore,
    run_log,
    run_summary,
    shot_image,
    start_run_log,
    wait_all,
    wait_for,
)

from paraservo_viz.app import AppConfig, ServoApp  # noqa: E402
from paraservo_viz.live.recording import rss_mb  # noqa: E402

SPEED = 10.0  # the slider's maximum: 500 steps/s with the paper's dt = 0.02 s
WINDOW = 2.0  # s, one rate-measurement window (--window)
SMALL = {"width": 640, "height": 400}  # see (a) in the module docstring
#: targets: servo rate with 5 pages / rate with 0-1 pages; images/s each page receives on average
#: over the 5-page windows; how stale (s of servo) a page's status step may be beyond the period
#: between two status pushes (busy pages stall for seconds at times: 3.7 s seen)
MIN_RATE_RATIO = 0.8
MIN_PAGE_FPS = 1.0
MAX_STATUS_DELAY_S = 6.0
#: with five pages streaming: the app's HTML over HTTP, a websocket's first message, from the
#: page's click event on Pause to the session paused [s]
MAX_HTTP_S = 5.0
MAX_WS_S = 5.0
MAX_CLICK_S = 2.0


def open_logged(browser, app, opened: list, name: str):
    """A connected page in a context of its own, shrunk to SMALL, logging its images and status."""
    u, ctx = connect(browser, app, name)
    opened.append(ctx)
    u.page.set_viewport_size(SMALL)
    start_run_log(u)
    return u


class Window:
    """One fixed-duration window: the server's step counter sampled every 20 ms (epoch time)."""

    def __init__(self, app, seconds: float | None = None) -> None:
        seconds = WINDOW if seconds is None else seconds
        f0 = app.frames_sent
        samples = []
        end = time.monotonic() + seconds
        while True:  # the measurement window
            samples.append((time.time(), app.session.state().k))
            if time.monotonic() >= end:
                break
            time.sleep(0.02)
        st = app.session.state()
        assert st.running, st.message
        self.t = np.array([t for t, _ in samples])
        self.k = np.array([k for _, k in samples], dtype=float)
        self.a, self.b = self.t[0], self.t[-1]
        self.rate = (self.k[-1] - self.k[0]) / (self.b - self.a)  # servo steps/s
        self.sent = (app.frames_sent - f0) / (self.b - self.a)  # images/s the viewer sent

    def page_figures(self, events: dict, nominal: float, until: Window | None = None) -> tuple[float, float, int, int]:
        """One page's logs over this window (or from it to the end of ``until``): (images/s,
        max staleness of its status step [s of servo], most steps it showed ahead of the
        server, status updates shown)."""
        b = (until or self).b
        img = np.array(events["img"]) / 1000.0
        fps = np.count_nonzero((img >= self.a) & (img <= b)) / (b - self.a)
        t_k = np.concatenate([self.t] + ([until.t] if until else []))
        k_k = np.concatenate([self.k] + ([until.k] if until else []))
        st = [(t / 1000.0, k) for t, state, _, k in events["status"] if state == "running"]
        before = [k for t, k in st if t <= self.a]
        inside = [(t, k) for t, k in st if self.a < t <= b]
        assert before, "no status shown at the window's start"
        stale, ahead, shown = 0.0, 0, before[-1]
        for t, k in inside + [(b, None)]:  # the staleness peaks just before each update
            stale = max(stale, (np.interp(t, t_k, k_k) - shown) / nominal)
            if k is not None:
                # the server had reached k before the page showed it: the first sample taken
                # after the display (50 ms margin for the two clocks) holds at least k
                i = min(int(np.searchsorted(t_k, t + 0.05)), len(t_k) - 1)
                ahead = max(ahead, int(k - k_k[i]))
                shown = k
        return fps, stale, ahead, len(inside)


def status_period(app) -> float:
    """Seconds between two status pushes: the viewer pushes the status with the 3D scene by the
    clock, at the "3D view updates" rate (``AppConfig.scene_hz`` here)."""
    return 1.0 / app.config.scene_hz


def http_seconds(app) -> float:
    t0 = time.monotonic()
    with urllib.request.urlopen(app.url + "/", timeout=30) as r:
        assert r.status == 200 and b"Viser" in r.read()
    return time.monotonic() - t0


def ws_first_message_seconds(app) -> float:
    t0 = time.monotonic()
    with ws_connect(
        f"ws://127.0.0.1:{app.port}", subprotocols=[f"viser-v{viser.__version__}"], max_size=None, open_timeout=30
    ) as ws:
        assert len(ws.recv(timeout=30)) > 0
    return time.monotonic() - t0


def measure(browser, app, opened: list) -> str:
    t_start = time.monotonic()
    s = app.session
    nominal = SPEED / s.scenario.dt
    rss = {"start": rss_mb()}
    phase: dict[str, float] = {}
    lap = lambda name: phase.__setitem__(name, time.monotonic() - t_start)  # noqa: E731

    # 1. baseline: 0 pages (the run started from the server), then 1 page
    s.set_speed(SPEED)
    app.speed.value = SPEED  # what the pages' slider shows (a server-side value: no callback effect)
    s.run()
    wait_for(lambda: s.state().k > 100, what="the servo to run")
    w0 = Window(app)
    t0 = time.monotonic()
    pages = [open_logged(browser, app, opened, "many_1")]  # connects while the servo runs
    connect_s = [time.monotonic() - t0]
    follow_the_run(pages, SPEED)
    w1 = Window(app)
    fig1 = w1.page_figures(run_log(pages[0]), nominal)
    rss["1 page"] = rss_mb()
    lap("baseline")

    # 2. five pages (2-5 connect while paused, see (b)); Run from page 2 starts them all
    pages[0].button("Pause").click()
    wait_for(lambda: not s.state().running, what="Pause from page 1")
    for i in range(2, 6):
        t0 = time.monotonic()
        pages.append(open_logged(browser, app, opened, f"many_{i}"))
        connect_s.append(time.monotonic() - t0)
    lap("5 pages connected")
    assert {u.client_id for u in pages} <= set(app.server.get_clients())
    pages[1].button("Run").click()
    wait_for(lambda: s.state().running, what="Run from page 2")
    follow_the_run(pages, SPEED)  # every page follows the same run
    lap("5 pages follow")
    rss["5 pages"] = rss_mb()
    w5 = [Window(app) for _ in range(3)]
    rss["5 pages, after 3 windows"] = rss_mb()
    lap("5-page windows")

    # 3. the server keeps answering: HTTP, a new websocket client, a click in one page acts in all
    http_s = http_seconds(app)
    ws_s = ws_first_message_seconds(app)
    t0 = time.monotonic()
    # a real click (mouse events at the button's centre) without Playwright's actionability
    # waits: they take 4-12 s on a page this busy (each needs several animation frames)
    pages[2].button("Pause").click(force=True, timeout=BUSY_CLICK_TIMEOUT_MS)
    wait_for(lambda: not s.state().running, what="Pause from page 3 to pause the session")
    pause_s, paused_at = time.monotonic() - t0, time.time()
    k = s.state().k
    wait_all(pages, lambda u: run_summary(u)[1:] == ("paused", SPEED, k), f"the pages to show paused at step {k}")
    paused_all_s = time.monotonic() - t0
    # the logs of the windows, read now that the pages are idle (a round trip is quick again)
    events = [run_log(u) for u in pages]
    fig5 = [[w.page_figures(ev, nominal) for ev in events] for w in w5]  # [window][page]
    all5 = [w5[0].page_figures(ev, nominal, until=w5[-1]) for ev in events]  # [page], over the 3 windows
    click_to_pause_s = paused_at - events[2]["clicks"][-1] / 1000.0  # the page's click event -> session paused
    texts = [u.status_text() for u in pages]
    assert len(set(texts)) == 1, texts  # the very same status (step, t, |e|, cond, pose error) everywhere
    assert s.state().k == k  # still paused
    lap("5 pages paused")
    for i, u in enumerate(pages, 1):
        u.shot(f"many_{i:02d}_paused_page{i}")  # the status (same in all) and the buttons
    pages[4].button("Run").click()
    wait_for(lambda: s.state().running, what="Run from page 5 to restart the session")
    follow_the_run(pages, SPEED)
    lap("pause/run from pages 3/5 seen in all")

    # 4. close four pages: the fifth goes on
    last = close_all_but_last(app, pages)
    wa = Window(app, 2 * WINDOW)  # one longer window: a single figure, so less burst noise
    fig_after = wa.page_figures(run_log(last), nominal)
    follow_the_run([last], SPEED)
    shot_image(last, "many_06_last_page_running")
    rss["end"] = rss_mb()
    s.pause()
    lap("last page alone")

    # figures
    base = statistics.mean([w0.rate, w1.rate])
    # the 3 windows back to back as one 6 s window: the loop catches up in bursts, so a step
    # late at one window's end is counted in the next; only steps really lost lower this
    rate5 = (w5[-1].k[-1] - w5[0].k[0]) / (w5[-1].b - w5[0].a)
    ratio5 = rate5 / base
    bound = status_period(app) + MAX_STATUS_DELAY_S  # the same for 1, 5 and the last page
    fl = lambda xs, d=1: "[" + ", ".join(f"{x:.{d}f}" for x in xs) + "]"  # noqa: E731
    lines = [
        f"servo steps/s (nominal {nominal:.0f}): 0 pages {w0.rate:.0f}, 1 page {w1.rate:.0f}, 5 pages {rate5:.0f} "
        f"(per window {fl([w.rate for w in w5], 0)}), 1 page after closing 4: {wa.rate:.0f}",
        f"ratio 5 pages / baseline (0-1 page): {ratio5:.3f} (per window {fl([w.rate / base for w in w5], 3)}); "
        f"after closing 4: {wa.rate / base:.3f}",
        f"images/s sent by the server: 0 pages {w0.sent:.1f}, 1 page {w1.sent:.1f}, 5 pages {fl([w.sent for w in w5])}, after closing 4: {wa.sent:.1f}",
        f"images/s reaching each page: 1 page {fig1[0]:.1f}; 5 pages, per window "
        + "; ".join(fl([f[0] for f in w]) for w in fig5)
        + f", over the 3 {fl([f[0] for f in all5])}; last page alone {fig_after[0]:.1f}",
        f"status updates shown during the 5-page windows: {[f[3] for f in all5]}; last page alone: {fig_after[3]}",
        "status staleness [s of servo]: 1 page "
        + f"{fig1[1]:.2f} (bound {bound:.2f}); 5 pages "
        + "; ".join(fl([f[1] for f in w], 2) for w in fig5)
        + f" (bound {bound:.2f}); last page alone {fig_after[1]:.2f} (bound {bound:.2f}); "
        f"most steps a page showed ahead of the server (<= 0: never): {max(f[2] for f in all5 + [fig1, fig_after])}",
        f"page connect [s]: {fl(connect_s)} (page 1 while running, 2-5 paused); with 5 pages streaming: "
        f"HTTP {http_s:.2f} s, websocket first message {ws_s:.2f} s; Pause clicked in page 3: session paused after {pause_s:.2f} s "
        f"({click_to_pause_s:.2f} s after the page's click event), all 5 pages show it after {paused_all_s:.2f} s",
        "RSS MB: " + ", ".join(f"{name} {v:.0f}" for name, v in rss.items()),
        "phases ended at [s]: " + ", ".join(f"{name} {v:.1f}" for name, v in phase.items()),
    ]
    text = "\n".join(lines)
    print("\n" + text)

    targets = [
        ("servo rate, 5 pages / baseline", f"{ratio5:.3f}", f">= {MIN_RATE_RATIO}", ratio5 >= MIN_RATE_RATIO),
        (
            "servo rate, 1 page after closing 4 / baseline",
            f"{wa.rate / base:.3f}",
            f">= {MIN_RATE_RATIO}",
            wa.rate / base >= MIN_RATE_RATIO,
        ),
        (
            "images/s of the slowest page (5 pages; alone)",
            f"{min(f[0] for f in all5):.1f}; {fig_after[0]:.1f}",
            f">= {MIN_PAGE_FPS}",
            min(f[0] for f in all5) >= MIN_PAGE_FPS and fig_after[0] >= MIN_PAGE_FPS,
        ),
        (
            "status staleness, worst page [s of servo]",
            f"{max([fig1[1], fig_after[1]] + [f[1] for f in all5]):.2f}",
            f"<= {bound:.2f}",
            max([fig1[1], fig_after[1]] + [f[1] for f in all5]) <= bound,
        ),
        (
            "HTTP, websocket first message [s]",
            f"{http_s:.2f}, {ws_s:.2f}",
            f"<= {MAX_HTTP_S}, {MAX_WS_S}",
            http_s <= MAX_HTTP_S and ws_s <= MAX_WS_S,
        ),
        (
            "page click -> session paused [s]",
            f"{click_to_pause_s:.2f}",
            f"<= {MAX_CLICK_S}",
            click_to_pause_s <= MAX_CLICK_S,
        ),
    ]
    print("\n".join(f"{name}: {got} [{want}] {'ok' if ok else 'MISSED'}" for name, got, want, ok in targets))
    return text


def main() -> None:
    global WINDOW
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--window", type=float, default=WINDOW, help="seconds of one rate window")
    args = ap.parse_args()
    if args.window <= 0:
        ap.error("--window must be > 0")
    WINDOW = args.window
    from playwright.sync_api import sync_playwright

    print(f"load average: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    app = ServoApp(AppConfig(port=0, scene_hz=SCENE_HZ, run_ends=False)).start()
    opened: list = []
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
            restore(app)
            try:
                measure(browser, app, opened)
            finally:
                for ctx in opened:
                    ctx.close()
                browser.close()
    finally:
        app.stop()


if __name__ == "__main__":
    main()
