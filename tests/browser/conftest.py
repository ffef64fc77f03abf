"""Fixtures for the browser tests: the app in-process, real headless Chromium (Playwright, sync API).

* ``app`` (module scope): ``ServoApp(app_config(run_ends=False))`` (pages.app_config: port 0,
  ``SCENE_HZ``, ``IMAGE_FPS`` = 10 images/s, a CPU saving; the five-browser test keeps the
  product's 40) on 127.0.0.1: its runs go on until paused (the tests run the noisy paper scenario for longer than it
  takes to settle); ``test_run_states_page.py`` has an app whose runs end as in the CLI.
  ``SCENE_HZ`` is lowered from the product's 10 Hz to 1 Hz: Chromium here renders WebGL in
  software (SwiftShader, 2 cores shared with the server), one frame of the 3D view costs
  100-250 ms even for an empty scene, and every 3D update keeps viser's render loop busy for
  >= 250 ms, so at 10 Hz the page never idles and the omnidirectional image reaches it at only
  8-12 frames/s (measured, 1280x800). At 2 Hz: 20-25/s; at 1 Hz: 27-30/s of the 30 sent. The
  3D view still follows the servo (once a second).
* ``browser`` (session scope): one Chromium per test process (Debian's, headless, software WebGL:
  ``pages.CHROMIUM_ARGS``); under ``-n 2`` the worker that runs the browser tail
  (tests/suite_split.py) starts its own. Its pages draw the 3D view at half resolution
  (``pages.FIXED_DPR``: CPU).
* ``ui`` (function scope): a fresh page load (its own viser client; its own browser context, a
  tab ``page_pool`` kept from an earlier test when there is one) connected to ``app``; before it
  connects the session is put back to the paper scenario (paused, step 0, recording empty) so
  tests do not depend on each other. ``open_ui`` opens more pages (two-browser test). In a module
  that sets ``SHARED_PAGE = True`` the tests share one page (restored app, page tidied:
  ``pages.tidy``) instead of a page load each.

Every test in this folder is marked ``browser`` (``pytest -m "not browser"`` leaves them out: the
inner loop), also those of files added later: the mark is given here, by folder.

Everything waits on effects (server state polled with a timeout, Playwright auto-waiting
locators), never on fixed sleeps, except where a test must show that something does *not*
happen for a while (Pause).  Screenshots go to test-artifacts/browser/ at the repo root.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from pages import CHROMIUM, CHROMIUM_ARGS, PagePool, Ui, app_config, connect, restore, tidy, wait_for
from playwright.sync_api import Browser, sync_playwright

from paraservo_viz.app import ServoApp

HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark every test of this folder ``browser``."""
    for item in items:
        if HERE in item.path.resolve().parents:
            item.add_marker(pytest.mark.browser)


@pytest.fixture(scope="session")
def browser() -> Iterator[Browser]:
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture(scope="session")
def page_pool() -> PagePool:
    """The pages ``open_ui`` opens are kept (at about:blank) for the next tests: see PagePool."""
    return PagePool()


@pytest.fixture(scope="module", autouse=True)
def _no_page_left(browser: Browser, page_pool: PagePool) -> Iterator[None]:
    """After each module, close any page a test left open (but the pool's, at about:blank): an open
    viser page keeps Chromium's GPU process rendering WebGL in software (up to ~40 % of a core) for
    the rest of the session."""
    yield
    for ctx in browser.contexts:
        for page in ctx.pages:
            if page not in page_pool.free:
                page.close()


@pytest.fixture(scope="module")
def app() -> Iterator[ServoApp]:
    a = ServoApp(app_config(run_ends=False)).start()  # runs until paused (the tests')
    yield a
    a.stop()


@pytest.fixture
def open_ui(browser: Browser, app: ServoApp, page_pool: PagePool) -> Iterator[Callable[[str], Ui]]:
    """Factory: ``open_ui(name)`` -> a connected :class:`Ui` (a new page load, in a tab the pool
    kept when it has one); after the test every one leaves the app (back to the pool or closed).

    The session is restored (see :func:`restore`) before the first page opens.
    """
    restore(app)
    opened: list[Ui] = []

    def _open(name: str) -> Ui:
        ui, _ctx = connect(browser, app, name, page=page_pool.take())
        opened.append(ui)
        return ui

    yield _open
    for ui in opened:
        page_pool.give_back(ui.page)
    ids = {ui.client_id for ui in opened}
    wait_for(lambda: not (ids & set(app.server.get_clients())), timeout=10, what="closed pages to disconnect")
    app.session.pause()


@pytest.fixture(scope="module")
def _shared_page(app: ServoApp, page_pool: PagePool) -> Iterator[dict[str, Ui]]:
    """The page a ``SHARED_PAGE`` module's tests share (made by the first test that asks for
    ``ui``); at the module's end it leaves the app and goes back to the pool."""
    held: dict[str, Ui] = {}
    yield held
    if "ui" in held:
        page_pool.give_back(held["ui"].page)
        cid = held["ui"].client_id
        wait_for(lambda: cid not in app.server.get_clients(), timeout=10, what="the shared page to disconnect")


@pytest.fixture
def ui(
    app: ServoApp,
    browser: Browser,
    open_ui: Callable[[str], Ui],
    page_pool: PagePool,
    _shared_page: dict[str, Ui],
    request: pytest.FixtureRequest,
) -> Ui:
    """A fresh page connected to the restored app; in a module that sets ``SHARED_PAGE = True``
    (tests that need no new page load: what they check is the server's answer to the page's
    controls) one page stays connected from test to test, tidied (:func:`pages.tidy`) after the
    app is restored. A page load costs Chromium ~3.5 s of CPU."""
    if not getattr(request.module, "SHARED_PAGE", False):
        return open_ui(request.node.name)
    held = _shared_page.get("ui")
    if held is None or held.page.is_closed() or held.client_id not in app.server.get_clients():
        held, _ctx = connect(browser, app, request.node.name, page=page_pool.take())
        _shared_page["ui"] = held
    else:
        tidy(held)
    held.name = request.node.name
    return held
