"""Helpers of the browser tests (not fixtures): Chromium settings, the page wrapper :class:`Ui`,
waiting, colour conversion and image reading. The fixtures are in ``conftest.py``; tests import
helpers from here (``from pages import ...``), never from a conftest module."""

from __future__ import annotations

import asyncio
import base64
import os
import re
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from playwright.sync_api import Browser, Locator, Page
from playwright.sync_api import Error as PlaywrightError
from viser._messages import GuiUpdateMessage

from paraservo_viz.app import AppConfig, ServoApp
from paraservo_viz.scenario.scenario import Scenario

CHROMIUM = os.environ.get("PARASERVO_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    # no multisampling of WebGL canvases (SwiftShader): while the servo runs, the GPU process's CPU
    # falls by ~20 % (5.0 -> 3.9-4.0 s per 8 s with one page; 1.0-1.3 -> 0.9-1.1 s paused); only
    # the edges of the 3D view differ
    "--webgl-msaa-sample-count=0",
]
VIEWPORT = {"width": 1280, "height": 800}
SCENE_HZ = 1.0
#: [images/s] the tests' image rate (the product's is AppConfig.image_fps = 40): what the tests
#: check is what the images show, not how many arrive (bench/app_stream.py, bench/many_browsers.py
#: measure the product's rate); at 15/s the browser tests cost 19 % less CPU (server encoding,
#: Chromium decoding) and take 15 % less time (measured on three test files, 2 cores); 10/s
#: (2026-12-25: each image costs a streaming page ~16 ms of Chromium CPU)
IMAGE_FPS = 10.0
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts" / "browser"
#: s a page may take to start (its viser client, then its first omni image): 1-2.5 s on 2 idle
#: cores, over 15 s when other work shares them (seen at a load average of 17)
PAGE_START_S = 60.0
#: ms a page's Playwright actions wait (locators, clicks, fills) before failing: Playwright's own
#: default (it was 15 s here, which a slow CI machine exceeded once); a passing test never waits that long
PAGE_TIMEOUT_MS = 30_000
#: ms a click on a page that streams at full rate may take to find its button (15 s were exceeded
#: once by the five-page test on a slow CI machine: the page's main thread busy)
BUSY_CLICK_TIMEOUT_MS = 60_000
#: every :func:`wait_for` / :func:`wait_all` timeout is this many times the one a test names: the
#: names are what 2 cores here need with margin, and CI machines ran the suite up to 1.8x slower
#: (a timeout only bounds a failure: a passing test never waits it)
TIMEOUT_FACTOR = 3.0


def wait_for(pred: Callable[[], Any], timeout: float = 10.0, what: str = "condition", interval: float = 0.02) -> Any:
    """Poll ``pred`` until it returns something truthy (returned) or fail after ``timeout`` s
    (times :data:`TIMEOUT_FACTOR`)."""
    timeout *= TIMEOUT_FACTOR
    t0 = time.monotonic()
    while True:
        value = pred()
        if value:
            return value
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out after {timeout:.1f} s waiting for {what} (last value: {value!r})")
        time.sleep(interval)


# ---- colours as the 3D view shows them ------------------------------------------------------
_ACES_IN = np.array([[0.59719, 0.35458, 0.04823], [0.07600, 0.90834, 0.01566], [0.02840, 0.13383, 0.83777]])
_ACES_OUT = np.array([[1.60475, -0.53108, -0.07367], [-0.10208, 1.10813, -0.00605], [-0.00327, -0.07276, 1.07602]])


def displayed_rgb(rgb: Any) -> np.ndarray:
    """The on-screen colour of an (unlit) sRGB colour in viser's 3D view.

    viser's canvas is react-three-fiber's default: colours are linearised, tone mapped with
    three.js' ACES filmic curve (exposure 1) and written as sRGB. This is three.js'
    ``ACESFilmicToneMapping`` in numpy; it reproduces the rendered pixels within 1 level.
    """
    c = np.asarray(rgb, dtype=float) / 255.0
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    v = (lin / 0.6) @ _ACES_IN.T
    v = (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081)
    v = np.clip(v @ _ACES_OUT.T, 0.0, 1.0)
    s = np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)
    return np.round(255.0 * s).astype(int)


# ---- page helpers -----------------------------------------------------------------------------
_START_SRC_LOG = """() => {
  const seen = new Set();
  const record = () => { for (const img of document.querySelectorAll("img[src^='blob:']")) seen.add(img.src); };
  if (window.__srcObserver) window.__srcObserver.disconnect();
  window.__srcObserver = new MutationObserver(record);
  window.__srcObserver.observe(document.body, {subtree: true, childList: true, attributes: true, attributeFilter: ["src"]});
  record();
  window.__srcSeen = seen;
  window.__srcT0 = performance.now();
}"""
_READ_SRC_LOG = "() => { window.__srcObserver.disconnect(); return [window.__srcSeen.size - 1, (performance.now() - window.__srcT0) / 1000]; }"

_PROJECT = """([name, local]) => {
  const m = window.__viserMutable, cam = m.camera, node = m.nodeRefFromName[name];
  const v = new cam.position.constructor(local[0], local[1], local[2]);
  node.localToWorld(v); v.project(cam);
  const r = m.canvas.getBoundingClientRect();
  return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
}"""

# The "Software WebGL rendering detected" toast (SwiftShader) covers the top-left of the canvas;
# it appears ~1.5 s after connecting. Close it (its own close button) as soon as it shows.
_CLOSE_SOFTWARE_GL_TOAST = """
new MutationObserver(() => {
  for (const n of document.querySelectorAll('.mantine-Notification-root')) {
    const b = n.querySelector('button');
    if (b && !b.dataset.autoClosed && n.textContent.includes('Software WebGL')) { b.dataset.autoClosed = '1'; b.click(); }
  }
}).observe(document, {subtree: true, childList: true});
"""

#: The tests' pages draw their 3D view at half resolution (viser's ``fixedDpr`` URL parameter): in
#: software WebGL a 3D update costs the GPU process its frames of viser's 250 ms settle window
#: (~55 ms of CPU each at 1280x800, ~30 at half resolution). Four browser files (17 tests, 2 turns
#: each): 137-152 s of busy CPU as the product draws, 122-124 at half resolution (docs/test-times.md).
#: A cap on requestAnimationFrame (100 ms) saved more (111-112 s with both) but made the tracker's
#: "click two points" test fail 1 time in 4 (the page's camera, moved to face the board, did not
#: end there): not kept. What the tests check is what a page shows and does, not its frame rate
#: (bench/app_stream.py and bench/page_rates.py load the product's page as it is); the 3D part of a
#: screenshot is coarser.
FIXED_DPR = 0.5


def page_url(app: ServoApp) -> str:
    """The app's page as the tests load it (:data:`FIXED_DPR`)."""
    return f"{app.url}/?fixedDpr={FIXED_DPR}"


_TWO_FRAMES = "() => new Promise(r => { window.__viserMutable.requestRender(); requestAnimationFrame(() => requestAnimationFrame(() => requestAnimationFrame(r))); })"


class Ui:
    """One connected page and the selectors that work with viser 1.1.1."""

    def __init__(self, page: Page, app: ServoApp, client_id: int, name: str) -> None:
        self.page = page
        self.app = app
        self.client_id = client_id
        self.name = name

    # -- locators
    def button(self, label: str) -> Locator:
        return self.page.get_by_role("button", name=label, exact=True)

    def row_inputs(self, label: str) -> Locator:
        """The <input>s of a GUI row (a vector3 has 3; a slider has its number box)."""
        return self.page.locator(f"xpath=//label[normalize-space()='{label}']/ancestor::div[2]//input")

    def slider_thumb(self, label: str) -> Locator:
        return self.page.locator(f"xpath=//label[normalize-space()='{label}']/ancestor::div[2]//*[@role='slider']")

    def notification(self, title: str, text: str | None = None) -> Locator:
        loc = self.page.locator(".mantine-Notification-root").filter(has_text=title)
        return loc.filter(has_text=text) if text else loc

    def expand_folder(self, label: str, then_visible: str) -> None:
        if not self.button(then_visible).is_visible():
            self.page.get_by_text(label, exact=True).click()
        self.button(then_visible).wait_for(state="visible")

    def select(self, dropdown: str, option: str) -> None:
        self.page.get_by_role("combobox", name=dropdown, exact=True).click()
        self.page.get_by_role("option", name=option, exact=True).click()

    # -- reading the page
    def status_step(self) -> int | None:
        """The step counter of the status markdown as the page shows it."""
        m = self.page.evaluate(
            r"() => document.body.innerText.match(/(running|paused)\*{0,2} \(x[\d.]+\) - step (\d+), t = /)"
        )
        return int(m[2]) if m else None

    def status_text(self) -> str:
        """The whole status markdown (all its lines) as the page shows it."""
        return self.page.evaluate(r"""() => { const re = /(running|paused)\*{0,2} \(x[\d.]+\) - step \d+, t = /;
            const p = [...document.querySelectorAll('p')].find(e => re.test(e.innerText));
            return p ? p.innerText.trim() : ''; }""")

    def image_src(self) -> str | None:
        return self.page.evaluate(
            "() => { const i = document.querySelector(\"img[src^='blob:']\"); return i ? i.src : null; }"
        )

    def start_counting_images(self) -> None:
        """Start logging the distinct blob: srcs of the omni image (every change, via a MutationObserver)."""
        self.page.evaluate(_START_SRC_LOG)

    def images_so_far(self) -> int:
        """Distinct new image srcs since :meth:`start_counting_images`; the log goes on."""
        return int(self.page.evaluate("() => window.__srcSeen.size - 1"))

    def counted_images(self) -> tuple[int, float]:
        """(distinct new image srcs, seconds) since :meth:`start_counting_images` (page clock)."""
        n, dt = self.page.evaluate(_READ_SRC_LOG)
        return int(n), float(dt)

    def project(self, node: str, local: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> tuple[float, float]:
        """Page coordinates of a point given in a scene node's local frame."""
        x, y = self.page.evaluate(_PROJECT, [node, list(local)])
        return float(x), float(y)

    def rendered(self) -> None:
        """Ask the 3D view for a render and wait until frames have been drawn."""
        self.page.evaluate(_TWO_FRAMES)

    def canvas_rgb(self) -> np.ndarray:
        """Screenshot of the page (RGB uint8); the 3D canvas fills the whole viewport."""
        self.dismiss_toasts()
        img = cv2.imdecode(np.frombuffer(self.page.screenshot(), np.uint8), cv2.IMREAD_COLOR)
        return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)

    def panel_left(self) -> float:
        """x of the control panel's left edge (the canvas is visible left of it)."""
        box = self.page.get_by_text("Connected", exact=True).bounding_box()
        assert box is not None
        return box["x"] - 40.0

    # -- actions
    def dismiss_toasts(self) -> None:
        """Wait until the Software-WebGL toast (closed automatically, see connect()) is gone."""
        self.page.locator('.mantine-Notification-root:has-text("Software WebGL")').first.wait_for(state="detached")

    def shot(self, name: str) -> Path:
        """Save a screenshot for the reviewer (test-artifacts/browser/NAME.png)."""
        self.dismiss_toasts()
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        path = ARTIFACTS / f"{name}.png"
        self.page.screenshot(path=str(path))
        return path

    def artifact(self, name: str) -> Path:
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        return ARTIFACTS / name

    @staticmethod
    def wait(pred: Callable[[], Any], timeout: float = 10.0, what: str = "condition") -> Any:
        return wait_for(pred, timeout=timeout, what=what)

    displayed_rgb = staticmethod(displayed_rgb)


def app_config(**kw: Any) -> AppConfig:
    """The browser tests' app settings: port 0 (a free one), :data:`SCENE_HZ`, :data:`IMAGE_FPS`,
    and ``kw`` (any other AppConfig field, or these overridden)."""
    return AppConfig(**{"port": 0, "scene_hz": SCENE_HZ, "image_fps": IMAGE_FPS, **kw})


def restore(app: ServoApp) -> None:
    """Back to the app's start state: paper scenario, paused at step 0, empty recording, x1."""
    app.session.pause()
    app._load(Scenario.paper())  # the same path as "Load preset": session, 3D scene and controls
    app.session.set_speed(1.0)
    app.speed.value = 1.0  # server-side .value runs callbacks with client=None: ignored by the app
    app.export_format.value = "csv"
    app.last_error = None
    assert app.session.state().k == 0 and app.session.state().recorded == 0


def wait_started(page: Page, app: ServoApp, before: set[int]) -> int:
    """Wait until a page that is loading (or reloading) has its viser client (one not in ``before``,
    the clients before it loaded) and its omni image; return its client id. Allows
    :data:`PAGE_START_S` for each."""
    new = wait_for(lambda: set(app.server.get_clients()) - before, timeout=PAGE_START_S, what="the page's viser client")
    page.wait_for_selector("img[src^='blob:']", state="attached", timeout=PAGE_START_S * 1000)
    client_id = next(iter(new))
    # its own image and display settings (made in its connect callback; until then the page shows
    # the shared preview image)
    wait_for(lambda: app.pages.of(client_id), timeout=PAGE_START_S, what="the page's own display")
    return client_id


_CLOSE_NOTIFICATIONS = """() => { const ns = document.querySelectorAll('.mantine-Notification-root');
  for (const n of ns) { const b = n.querySelector('button'); if (b) b.click(); } return ns.length; }"""


def tidy(ui: Ui) -> None:
    """Make a page that stays connected between tests (a module's ``SHARED_PAGE``, see conftest)
    look as a fresh load would, after :func:`restore` put the app back: no dialog or open
    dropdown (Escape), no focused box (a click on the canvas corner), no notification (each one's
    close button, until none is left: Mantine shows at most 5 at once and queues the rest), the
    test viewport, the panel scrolled to its top, and the restored state shown (paused, step 0)."""
    page = ui.page
    page.keyboard.press("Escape")
    page.mouse.click(5, 5)
    page.set_viewport_size(VIEWPORT)
    wait_for(lambda: page.evaluate(_CLOSE_NOTIFICATIONS) == 0, what="the notifications to close")
    page.evaluate("() => { for (const e of document.querySelectorAll('*')) if (e.scrollTop) e.scrollTop = 0; }")
    wait_for(lambda: ui.status_step() == 0 and ui.status_text().startswith("paused"), what="the page to show step 0")


def connect(browser: Browser, app: ServoApp, name: str, slow: float = 1.0, page: Page | None = None) -> tuple[Ui, Any]:
    """Open the app in ``page`` (one a :class:`PagePool` kept, at about:blank) or in a new page of a
    new context, and wait until it has started (:func:`wait_started`); ``slow``: a factor on the
    page's default timeout, for a machine loaded by other jobs. Each page has a context of its own:
    two pages in one context (tabs, ~2.3 s to start against ~4.1 s) made the late-page test fail 2
    times in 6 (a reloaded page's charts left under their axes), 0 in 6 so."""
    before = set(app.server.get_clients())
    if page is None:
        ctx = browser.new_context(viewport=VIEWPORT, accept_downloads=True)
        ctx.add_init_script(_CLOSE_SOFTWARE_GL_TOAST)
        page = ctx.new_page()
    else:
        page.set_viewport_size(VIEWPORT)  # a test may have changed it
    page.set_default_timeout(PAGE_TIMEOUT_MS * slow)
    page.goto(page_url(app))
    return Ui(page, app, wait_started(page, app, before), name), page.context


class PagePool:
    """Pages kept between tests, each in a context of its own, at about:blank (no viser client,
    nothing drawn) until :func:`connect` opens the next test's app in one: a page load in a tab
    whose renderer process has already compiled viser's client (its 818 kB inline script) costs
    Chromium ~3.5 CPU-s and ~2.5 s against ~6.5 CPU-s and ~4 s in a new context (measured here:
    new context, reload, and about:blank then the same or another app server, 3 turns each; the
    renderer's share falls most). Every load is still a whole new page: its JS state, its websocket
    and its viser client are new; what a context keeps (cookies, localStorage, cache) is per
    origin, and every app of the tests has a port of its own."""

    def __init__(self, keep: int = 2) -> None:
        self.keep = keep
        self.free: list[Page] = []

    def take(self) -> Page | None:
        """A kept page (at about:blank), or None: :func:`connect` then makes one."""
        while self.free:
            page = self.free.pop()
            if not page.is_closed():
                return page
        return None

    def give_back(self, page: Page) -> None:
        """``page`` leaves its app (about:blank: the server sees it disconnect) and is kept, the other
        tabs of its context closed; a page the test closed, or one more than ``keep``, is dropped."""
        if page.is_closed():
            return
        try:
            for other in page.context.pages:
                if other is not page:
                    other.close()
            page.goto("about:blank")
        except Exception:  # a page that no longer answers: its context goes
            _close_quietly(page.context)
            return
        if len(self.free) < self.keep and page not in self.free:
            self.free.append(page)
        else:
            _close_quietly(page.context)


def _close_quietly(ctx: Any) -> None:
    try:
        ctx.close()
    except Exception:
        pass


def gui_image(ui, label: str):
    """The <img> of the GUI image labelled ``label`` (its container's text is the label)."""
    return ui.page.locator(f"xpath=//img[starts-with(@src, 'blob:')][normalize-space(../..)='{label}']")


def shown_image(ui, label: str) -> tuple[str, np.ndarray]:
    """(src, RGB pixels) of the image the page shows under ``label``: the bytes of its blob: URL,
    fetched inside the page and decoded here."""
    src, b64 = gui_image(ui, label).evaluate(_FETCH_B64)
    bgr = cv2.imdecode(np.frombuffer(base64.b64decode(b64), np.uint8), cv2.IMREAD_COLOR)
    return src, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def own_image(ui, label: str = "omnidirectional image", timeout: float = 30.0, within: float = 1.0) -> np.ndarray:
    """The RGB pixels the page shows under ``label`` once they are the image the server last sent
    this page (its own display's JPEG, to a mean difference under ``within`` levels; a new page
    first shows the shared preview, of another size). A timeout says the last differences."""
    display = ui.app.pages.of(ui.client_id)
    diffs: list[float] = []

    def same() -> list[np.ndarray] | None:
        sent = cv2.imdecode(np.frombuffer(display.image.jpeg(), np.uint8), cv2.IMREAD_COLOR)
        try:
            shown = shown_image(ui, label)[1]
        except PlaywrightError:  # the image changed while it was read (its blob: URL revoked)
            return None
        diffs.append(mean_diff(shown, cv2.cvtColor(sent, cv2.COLOR_BGR2RGB)))
        return [shown] if diffs[-1] < within else None

    try:
        return wait_for(same, timeout=timeout, what=f"the page's own {label}")[0]
    except AssertionError as exc:
        raise AssertionError(f"{exc}; mean differences {diffs[-3:]}") from None


def mean_diff(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a.astype(int) - b.astype(int)).mean()) if a.shape == b.shape else float("inf")


_FETCH_B64 = """async (img) => {
  const u = new Uint8Array(await (await fetch(img.src)).arrayBuffer());
  let s = ''; for (let i = 0; i < u.length; i += 0x8000) s += String.fromCharCode.apply(null, u.subarray(i, i + 0x8000));
  return [img.src, btoa(s)];
}"""


# ---- charts and the status line as the page shows them ----------------------------------------
_CHART_LEGEND = """(prefix) => [...document.querySelectorAll('.uplot')].filter(
  u => (u.querySelector('.u-title') || {}).textContent?.startsWith(prefix)).map(u => [
  u.querySelector('.u-title').textContent,
  [...u.querySelectorAll('.u-legend .u-series .u-label')].map(l => l.textContent.trim())])"""


def chart_legends(ui: Ui, title_prefix: str) -> list[tuple[str, list[str]]]:
    """(title, legend labels: x first) of every uPlot chart in the page whose title starts with
    ``title_prefix`` (what the page shows: the DOM, not the server's handles)."""
    return [(t, list(labels)) for t, labels in ui.page.evaluate(_CHART_LEGEND, title_prefix)]


def status_error_norm(ui: Ui) -> float | None:
    """|e| of the status line as the page shows it (None before the first step)."""
    m = re.search(r"\|e\| = ([-+\d.e]+)", ui.status_text())
    return float(m[1]) if m else None


# ---- what a user does with a file and a number box --------------------------------------------
def upload_scenario(ui: Ui, name: str, data: bytes) -> None:
    """Upload a scenario file as a user does: "Scenario and export" > "Upload scenario (JSON)"."""
    ui.expand_folder("Scenario and export", "Download trajectory")
    ui.page.locator("input[type=file][accept='application/json']").set_input_files(
        files=[{"name": name, "mimeType": "application/json", "buffer": data}]
    )


def type_number(ui: Ui, label: str, value: str) -> None:
    """Type ``value`` in the number box of the row ``label`` (a slider's box) and press Enter."""
    box = ui.row_inputs(label).last
    box.fill(value)
    box.press("Enter")


def notification_text(note: Locator) -> str:
    """The body text of a notification (its description), as the page shows it."""
    return note.locator(".mantine-Notification-description").inner_text().strip()


def status_warnings(ui: Ui) -> list[str]:
    """The ``warning: ...`` lines of the status markdown as the page shows them, in order."""
    return [line for line in ui.status_text().splitlines() if line.startswith("warning: ")]


_START_NOTE_LOG = """() => {
  const seen = new Set(), texts = [];
  const record = () => { for (const n of document.querySelectorAll('.mantine-Notification-root')) {
    if (!seen.has(n)) { seen.add(n); texts.push(n.innerText); } } };
  if (window.__noteObserver) window.__noteObserver.disconnect();
  window.__noteObserver = new MutationObserver(record);
  window.__noteObserver.observe(document.body, {subtree: true, childList: true});
  record();
  window.__noteTexts = texts;
}"""


def start_counting_notifications(ui: Ui) -> None:
    """Log every notification the page shows from now on (even one that closes itself later)."""
    ui.page.evaluate(_START_NOTE_LOG)


def counted_notifications(ui: Ui, title: str, text: str = "") -> int:
    """How many notifications titled ``title`` (and containing ``text``) the page has shown since
    :func:`start_counting_notifications` (those already on the page then included)."""
    texts = ui.page.evaluate("() => window.__noteTexts")
    return sum(1 for t in texts if t.startswith(title) and text in t)


# ---- several pages on one running servo (test_many_browsers.py, bench/many_browsers.py) -------
_START_RUN_LOG = r"""() => {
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
_RUN_SUMMARY = "() => { const l = window.__many, s = l.status[l.status.length - 1] || [0, null, null, null]; return [l.img.length, s[1], s[2], s[3]]; }"


def start_run_log(ui: Ui) -> None:
    """Log, in the page, every new omni image src and every new status (state, speed, step), each
    with its time (epoch ms), and every click: ``window.__many`` (read with :func:`run_log`).
    Reading a page that streams costs a round trip of 0.5-1.5 s here, so the log is read once."""
    ui.page.evaluate(_START_RUN_LOG)


def run_log(ui: Ui) -> dict:
    """The page's log since :func:`start_run_log`: ``{"img": [t], "status": [[t, state, speed, step]], "clicks": [t]}``."""
    return ui.page.evaluate("() => window.__many")


def run_summary(ui: Ui) -> tuple[int, str | None, float | None, int | None]:
    """(images logged, and the last status shown: state, speed, step) of the page's log."""
    n, state, speed, step = ui.page.evaluate(_RUN_SUMMARY)
    return int(n), state, speed, step


def wait_all(pages: list[Ui], pred: Callable[[Ui], Any], what: str, timeout: float = 20.0) -> None:
    """Poll ``pred(page)`` until it holds for every page (each page is dropped once it holds), for
    ``timeout`` s times :data:`TIMEOUT_FACTOR`."""
    timeout *= TIMEOUT_FACTOR
    pending, t0 = list(pages), time.monotonic()
    while pending:
        pending = [u for u in pending if not pred(u)]
        if pending and time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out after {timeout:.1f} s waiting for {what} in {[u.name for u in pending]}")
        time.sleep(0.02)


def follow_the_run(pages: list[Ui], speed: float, timeout: float = 20.0) -> None:
    """Every page (logging, :func:`start_run_log`) shows the run at x``speed`` with a step that
    advanced, and got new omni images."""
    start = {u.name: run_summary(u) for u in pages}

    def following(u: Ui) -> bool:
        n, state, shown_speed, step = run_summary(u)
        n0, _, _, step0 = start[u.name]
        return (
            state == "running"
            and shown_speed == speed
            and n > n0
            and step is not None
            and step > (-1 if step0 is None else step0)
        )

    wait_all(pages, following, f"the page to follow the run at x{speed:g}", timeout)


def shot_image(u, name: str) -> None:
    """A screenshot with the panel scrolled to the omni image (test-artifacts/browser/)."""
    u.page.evaluate("() => document.querySelector(\"img[src^='blob:']\").scrollIntoView({block: 'start'})")
    u.shot(name)


def close_all_but_last(app, pages: list):
    """Close every page but the last (their contexts) and wait for the server to see them gone;
    the last one is still connected. Returns it."""
    *gone, last = pages
    for u in gone:
        u.page.context.close()
    wait_for(lambda: not ({u.client_id for u in gone} & set(app.server.get_clients())), what="the pages to disconnect")
    assert last.client_id in app.server.get_clients()
    return last


def send_raw(app: ServoApp, client_id: int, handle: Any, value: Any, page_gui: bool = True) -> None:
    """What any websocket client can send: viser's GuiUpdateMessage setting ``handle``'s value to
    ``value``, as from ``client_id``, awaited on the server's event loop; ``page_gui``: the handle is
    one of that page's own controls (its client GUI), else of the shared server GUI."""
    gui = app.server.get_clients()[client_id].gui if page_gui else app.server.gui
    msg = GuiUpdateMessage(handle._impl.uuid, {"value": value})
    asyncio.run_coroutine_threadsafe(gui._handle_gui_updates(client_id, msg), gui._event_loop).result(10)
