"""Fixtures for the browser tests: the app in-process, real headless Chromium (Playwright, sync API).

* ``app`` (module scope): ``ServoApp(app_config(run_ends=False))`` (pages.app_config: port 0,
  ``SCENE_HZ``, ``IMAGE_FPS`` = 15 images/s, a CPU saving; the five-browser test keeps the
  product's 40) on 127.0.0.1: its runs go on until paused (the tests run the noisy paper scenario for longer than it
  takes to settle); ``test_run_states_page.py`` has an app whose runs end as in the CLI.
  ``SCENE_HZ`` is lowered from the product's 10 Hz to 1 Hz: Chromium here renders WebGL in
  software (SwiftShader, 2 cores shared with the server), one frame of the 3D view costs
  100-250 ms even for an empty scene, and every 3D update keeps viser's render loop busy for
  >= 250 ms, so at 10 Hz the page never idles and the omnidirectional image reaches it at only
  8-12 frames/s (measured, 1280x800). At 2 Hz: 20-25/s; at 1 Hz: 27-30/s of the 30 sent. The
  3D view still follows the servo (once a second).
* ``browser`` (session scope): one Chromium, launched as in shared/notes/browser-testing.md.
* ``ui`` (function scope): a fresh page (its own browser context = its own viser client)
  connected to ``app``; before it connects the session is put back to the paper scenario
  (paused, step 0, recording empty) so tests do not depend on each other. ``open_ui`` opens
  more pages (two-browser test).

Every test in this folder is marked ``browser`` (``pytest -m "not browser"`` leaves them out: the
inner loop), also those of files added later: the mark is given here, by folder.

Everything waits on effects (server state polled with a timeout, Playwright auto-waiting
locators), never on fixed sleeps, except where a test must show that something does *not*
happen for a while (Pause).  Screenshots go to test-artifacts/browser/ at the repo root.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from pages import CHROMIUM, CHROMIUM_ARGS, Ui, app_config, connect, restore, wait_for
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


@pytest.fixture(scope="module", autouse=True)
def _no_page_left(browser: Browser) -> Iterator[None]:
    """After each module, close any page a test left open: an open viser page keeps Chromium's
    GPU process rendering WebGL in software (up to ~40 % of a core) for the rest of the session."""
    yield
    for ctx in browser.contexts:
        for page in ctx.pages:
            page.close()


@pytest.fixture(scope="module")
def app() -> Iterator[ServoApp]:
    a = ServoApp(app_config(run_ends=False)).start()  # runs until paused (the tests')
    yield a
    a.stop()


@pytest.fixture
def open_ui(browser: Browser, app: ServoApp) -> Iterator[Callable[[str], Ui]]:
    """Factory: ``open_ui(name)`` -> a connected :class:`Ui`; all are closed after the test.

    The session is restored (see :func:`restore`) before the first page opens.
    """
    restore(app)
    opened: list[tuple[Ui, Any]] = []

    def _open(name: str) -> Ui:
        ui, ctx = connect(browser, app, name)
        opened.append((ui, ctx))
        return ui

    yield _open
    for _ui, ctx in opened:
        try:
            ctx.close()
        except Exception:
            pass
    ids = {ui.client_id for ui, _ in opened}
    wait_for(lambda: not (ids & set(app.server.get_clients())), timeout=10, what="closed pages to disconnect")
    app.session.pause()


@pytest.fixture
def ui(app: ServoApp, open_ui: Callable[[str], Ui], request: pytest.FixtureRequest) -> Ui:
    """A fresh page connected to the restored app."""
    return open_ui(request.node.name)
