"""Issue 5: five real browsers on one running servo (headless Chromium, software WebGL).

One test, in phases, with the servo at x10 (the speed slider's maximum: 500 steps/s, so the
server's servo loop does ten times the real-time work):

1. **rate baseline**: the session's steps/s over a fixed window with 0 pages, then with 1 page;
2. **five pages**: every page shows the same run (status "running (x10)"), gets new omni images
   and new status steps during the windows, and its status step counter follows the server's:
   never ahead of it, never staler than the period between two status pushes plus
   MAX_STATUS_DELAY_S; the servo's steps/s over three windows with 5 pages, divided by the 0-1
   page baseline (a ratio: the machine's other load mostly cancels), stays >= MIN_RATE_RATIO;
3. **the server keeps answering** with five pages streaming: the app's page is served over HTTP
   and a new websocket client gets its first message (bounded times); Pause clicked in page 3
   pauses the session and all five pages then show the server's step and the very same status
   text; Run clicked in page 5 restarts the run in all;
4. **closing four pages** leaves the fifth connected, the servo at its rate and the page's
   image and status updating;
5. **memory**: the RSS of this process (the server) grows by less than a bound over the test
   and does not creep while the five pages stream.

Each page logs, in the page, every new omni image src and every new status step with its time
(a MutationObserver; page clock = this machine's epoch clock), and the test samples the server's
step counter every 20 ms during each window; the logs are read once the pages are paused again:
a round trip to a page that streams costs 0.5-1.5 s here (a Playwright click with its
actionability checks 4-12 s, hence the forced click on the busy page), so polling the pages
during the windows would measure Playwright, not the app.

Two deliberate choices, both measured on the 2-core test machine (figures in the report of
issue 5): (a) each page is shrunk to 640x400 once connected: Chromium's GPU process renders the
WebGL of *all* pages in software, at nice -8 (above the server), and a 1280x800 viser page costs
it ~25 % of a core even when idle (~12 % at 640x400); with four full-size pages streaming, a
fifth did not connect within the fixture's 30 s. (b) pages 2-5 connect while the servo is
paused (the first while it runs): next to >= 3 small pages receiving the image stream, a loading
page took 18-30 s to connect or failed the fixture's waits. A new client under the five-page
load is shown with a raw websocket client instead.

Rates are measured over fixed-duration windows (the only sleeps); everything else polls.
Figures go to test-artifacts/browser/many_browsers.txt and are printed (``-s``).
"""

from __future__ import annotations

import statistics
import time
import urllib.request
from collections.abc import Callable
from typing import Any

import numpy as np
import viser
from websockets.sync.client import connect as ws_connect

from paraservo_viz.live.recording import rss_mb

SPEED = 10.0  # the slider's maximum: 500 steps/s with the paper's dt = 0.02 s
WINDOW = 2.0  # s, one rate-measurement window
SMALL = {"width": 640, "height": 400}  # see (a) in the module docstring
#: servo rate with 5 pages / rate with 0-1 pages, lower bound (see the report for the figures).
MIN_RATE_RATIO = 0.8
#: how stale (seconds of servo) a page's status step may be beyond the period between two status
#: pushes (see status_period): transport and the page's own work. Busy pages here stall for
#: seconds at times (seen: 3.7 s beyond the period); a page that stops following exceeds it.
MAX_STATUS_DELAY_S = 6.0
#: images/s each page must receive on average over the 5-page windows (seen: 3-15/s)
MIN_PAGE_FPS = 1.0
#: with five pages streaming: the app's HTML over HTTP, a websocket's first message [s]
MAX_HTTP_S = 5.0
MAX_WS_S = 5.0
#: with five pages streaming: from the page's click event on Pause to the session paused [s]
MAX_CLICK_S = 2.0
#: RSS growth bounds [MB]: over the whole test (5 page connections, ~20k recorded rows of
#: 368 B) and while the five pages stream (no per-client backlog may pile up).
MAX_RSS_GROWTH_MB = 100.0
MAX_RSS_CREEP_MB = 30.0

_START_LOG = r"""() => {
  const re = /(running|paused)\*{0,2} \(x([\d.]+)\) - step (\d+), t = /;
  const log = window.__many = {img: [], status: [], clicks: []};
  const now = () => performance.timeOrigin + performance.now();
  document.addEventListener('click', () => log.clicks.push(now()), true);
  let src = null, key = null;
  const check = () => {
    const img = document.querySelector("img[src^='blob:']");
    if (img && img.src !== src) { src = img.src; log.img.push(now()); }
    for (const p of document.querySelectorAll('p')) {
      const m = p.textContent.match(re);
      if (m) {
        if (m[0] !== key) { key = m[0]; log.status.push([now(), m[1], Number(m[2]), Number(m[3])]); }
        break;
      }
    }
  };
  if (window.__manyObserver) window.__manyObserver.disconnect();
  window.__manyObserver = new MutationObserver(check);
  window.__manyObserver.observe(document.body, {subtree: true, childList: true, characterData: true, attributes: true, attributeFilter: ['src']});
  check();
}"""
# [images logged, last status: state, speed, step]
_SUMMARY = "() => { const l = window.__many, s = l.status[l.status.length - 1] || [0, null, null, null]; return [l.img.length, s[1], s[2], s[3]]; }"
_EVENTS = "() => window.__many"


def wait_for(pred: Callable[[], Any], timeout: float = 20.0, what: str = "condition") -> Any:
    """Poll ``pred`` until truthy (as conftest.wait_for; conftest is not importable by name)."""
    t0 = time.monotonic()
    while not (value := pred()):
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out after {timeout:.1f} s waiting for {what} (last value: {value!r})")
        time.sleep(0.02)
    return value


def wait_all(pages, pred: Callable[[Any], Any], what: str, timeout: float = 20.0) -> None:
    """Poll ``pred(page)`` until it holds for every page (each page is dropped once it holds)."""
    pending, t0 = list(pages), time.monotonic()
    while pending:
        pending = [u for u in pending if not pred(u)]
        if pending and time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out after {timeout:.1f} s waiting for {what} in {[u.name for u in pending]}")
        time.sleep(0.02)


def open_logged(open_ui, name: str):
    """A connected page (the fixture's), shrunk to SMALL, logging its images and status steps."""
    u = open_ui(name)
    u.page.set_viewport_size(SMALL)
    u.page.evaluate(_START_LOG)
    return u


def shot_image(u, name: str) -> None:
    """A screenshot for the reviewer with the panel scrolled to the omni image."""
    u.page.evaluate("() => document.querySelector(\"img[src^='blob:']\").scrollIntoView({block: 'start'})")
    u.shot(name)


def summary(u) -> tuple[int, str | None, float | None, int | None]:
    n, state, speed, step = u.page.evaluate(_SUMMARY)
    return int(n), state, speed, step


def follow_the_run(pages) -> None:
    """Every page shows the run at x10 with a step that advanced, and gets new omni images."""
    start = {u.name: summary(u) for u in pages}

    def following(u) -> bool:
        n, state, speed, step = summary(u)
        n0, _, _, step0 = start[u.name]
        return (
            state == "running"
            and speed == SPEED
            and n > n0
            and step is not None
            and step > (step0 if step0 is not None else -1)
        )

    wait_all(pages, following, f"the page to follow the run at x{SPEED:g}")


class Window:
    """One fixed-duration window: the server's step counter sampled every 20 ms (epoch time)."""

    def __init__(self, app, seconds: float = WINDOW) -> None:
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


def test_five_browsers_share_the_servo_and_keep_its_rate(app, open_ui):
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
    pages = [open_logged(open_ui, "many_1")]  # connects while the servo runs
    connect_s = [time.monotonic() - t0]
    follow_the_run(pages)
    w1 = Window(app)
    fig1 = w1.page_figures(pages[0].page.evaluate(_EVENTS), nominal)
    rss["1 page"] = rss_mb()
    lap("baseline")

    # 2. five pages (2-5 connect while paused, see (b)); Run from page 2 starts them all
    pages[0].button("Pause").click()
    wait_for(lambda: not s.state().running, what="Pause from page 1")
    for i in range(2, 6):
        t0 = time.monotonic()
        pages.append(open_logged(open_ui, f"many_{i}"))
        connect_s.append(time.monotonic() - t0)
    lap("5 pages connected")
    assert {u.client_id for u in pages} <= set(app.server.get_clients())
    pages[1].button("Run").click()
    wait_for(lambda: s.state().running, what="Run from page 2")
    follow_the_run(pages)  # every page follows the same run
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
    pages[2].button("Pause").click(force=True)
    wait_for(lambda: not s.state().running, what="Pause from page 3 to pause the session")
    pause_s, paused_at = time.monotonic() - t0, time.time()
    k = s.state().k
    wait_all(pages, lambda u: summary(u)[1:] == ("paused", SPEED, k), f"the pages to show paused at step {k}")
    paused_all_s = time.monotonic() - t0
    # the logs of the windows, read now that the pages are idle (a round trip is quick again)
    events = [u.page.evaluate(_EVENTS) for u in pages]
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
    follow_the_run(pages)
    lap("pause/run from pages 3/5 seen in all")

    # 4. close four pages: the fifth goes on
    for u in pages[:4]:
        u.page.context.close()
    wait_for(
        lambda: not ({u.client_id for u in pages[:4]} & set(app.server.get_clients())), what="four pages to disconnect"
    )
    last = pages[4]
    assert last.client_id in app.server.get_clients()
    wa = Window(app, 2 * WINDOW)  # one longer window: a single figure, so less burst noise
    fig_after = wa.page_figures(last.page.evaluate(_EVENTS), nominal)
    follow_the_run([last])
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
    last.artifact("many_browsers.txt").write_text(text + "\n")
    print("\n" + text)

    assert ratio5 >= MIN_RATE_RATIO, text
    assert wa.rate / base >= MIN_RATE_RATIO, text
    # every page: new images and new status steps while the five stream, and alone at the end
    assert (
        all(f[0] >= MIN_PAGE_FPS and f[3] >= 1 for f in all5) and fig_after[0] >= MIN_PAGE_FPS and fig_after[3] >= 1
    ), text
    assert max(f[2] for f in all5 + [fig1, fig_after]) <= 0, text  # never ahead of the server
    assert fig1[1] <= bound and max(f[1] for f in all5) <= bound and fig_after[1] <= bound, text
    assert http_s <= MAX_HTTP_S and ws_s <= MAX_WS_S and click_to_pause_s <= MAX_CLICK_S, text
    assert rss["end"] - rss["start"] <= MAX_RSS_GROWTH_MB, text
    assert rss["5 pages, after 3 windows"] - rss["5 pages"] <= MAX_RSS_CREEP_MB, text
