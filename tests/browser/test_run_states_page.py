"""Run states in a real page (issue 20): a run that converges stops there and says so, a noisy run
settles, a target that cannot be reached pauses before the camera moves, a recording is never
discarded unasked, a page that connects late (or a second tab of the same browser) shows the
stopped state. One app for the module (conftest's ``app``); each test restores it."""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest
from pages import app_config, connect, page_url, restore, wait_for

from paraservo_viz import simulate
from paraservo_viz.app import ServoApp
from paraservo_viz.scenario.scenario import Scenario

#: :func:`pages.connect`'s timeouts times this: pages on 2 cores shared with other jobs
SLOW = 4.0


@pytest.fixture(scope="module")
def app():
    """The product's run ends (conftest's app runs until paused)."""
    a = ServoApp(app_config()).start()
    yield a
    a.stop()


@pytest.fixture
def ui(app, browser, page_pool, request):
    """conftest's ``ui`` (the app restored, then a fresh page) with a loaded machine's timeouts."""
    restore(app)
    page, _ = connect(browser, app, request.node.name, slow=SLOW, page=page_pool.take())
    yield page
    page_pool.give_back(page.page)
    wait_for(lambda: page.client_id not in app.server.get_clients(), timeout=20, what="the page to disconnect")
    app.session.pause()


def _run_until(app, ui, kind: str, timeout: float) -> None:
    app.session.set_speed(10.0)
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().stop_kind == kind, timeout=timeout, what=f"the run to stop as {kind}")
    ui.notification(f"Servo {kind}").first.wait_for()  # first: it closes itself after 8 s


def test_a_noise_free_run_converges_stops_and_a_late_page_and_a_second_tab_show_it(app, ui, browser, page_pool):
    paper = Scenario.paper()  # noise-free, at gain 2 1/s: converged in 594 steps (2407 at the paper's 0.5)
    sc = paper.replace(noise_px=0.0, control=dataclasses.replace(paper.control, gain=2.0))
    app._load(sc)
    _run_until(app, ui, "converged", timeout=90)
    st = app.session.state()
    tr = simulate(sc)
    assert not st.running and st.k == len(tr) and st.stop_reason == tr.stop_reason == "converged: |e| < 1e-09"
    ui.wait(lambda: f"converged: |e| < 1e-09 at step {st.k - 1} - the" in ui.status_text(), what="the stop line")
    ui.shot("run_states_01_converged")
    time.sleep(0.5)
    assert app.session.state().k == st.k  # paused there
    assert app.session.trajectory().stop_reason == tr.stop_reason  # the exports carry it

    late, ctx = connect(browser, app, "late", slow=SLOW, page=page_pool.take())  # a page that connects after the stop
    try:
        late.wait(lambda: "converged: |e| < 1e-09 at step" in late.status_text(), timeout=30, what="its stop line")
        assert late.status_step() == st.k
        late.shot("run_states_02_late_page_converged")
        # a second tab of the same browser (one software-GPU process for both): its first image arrives
        t0 = time.monotonic()
        tab = ctx.new_page()
        tab.goto(page_url(app))
        tab.wait_for_selector("img[src^='blob:']", state="attached", timeout=30_000 * SLOW)  # it arrives
        print(f"second tab of the same browser: first image after {time.monotonic() - t0:.2f} s")
        tab.close()
    finally:
        page_pool.give_back(late.page)

    ui.button("Run").click()  # continues, with a note
    ui.wait(lambda: app.session.state().k > st.k + 5, what="the run to go on")
    app.session.pause()
    assert f"step {st.k}: Run: continued after converged: |e| < 1e-09" in app.session.trajectory().events


def test_a_noisy_run_settles(app, ui):
    assert app.session.scenario.noise_px == 1.0  # the paper preset
    _run_until(app, ui, "settled", timeout=120)
    st = app.session.state()
    assert st.stop_reason.startswith("settled (mean |e|") and st.stop_reason.endswith(f"at step {st.k - 1}")
    assert st.stop_reason == simulate(Scenario.paper().replace(settle=True)).stop_reason
    ui.wait(lambda: "settled (mean |e|" in ui.status_text(), what="the page's stop line")
    (line,) = [x for x in ui.status_text().splitlines() if "the servo paused there" in x]
    assert f"at step {st.k - 1} - the servo paused there" in line and line.count("settled") == 1, line
    ui.shot("run_states_03_settled")


def test_a_runaway_target_is_paused_before_the_camera_moves_and_paper_r_d_recovers(app, ui):
    app._load(Scenario.paper().replace(noise_px=0.0))
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().k > 3, what="the run to start")
    ui.row_inputs("t* [m]").nth(2).fill("999")
    ui.wait(lambda: app.session.state().stop_kind == "unreachable", what="the target to pause the run")
    ui.notification("Servo paused", "target unreachable").first.wait_for()  # first: it closes after 8 s
    st = app.session.state()
    assert not st.running and st.message.startswith("paused: target unreachable: rank(L*) = 3 < 6")
    time.sleep(0.3)
    np.testing.assert_array_equal(app.session.state().cMo, st.cMo)  # the camera stays
    assert np.linalg.norm(st.cMo[:3, 3]) < 3.0
    ui.wait(lambda: "target unreachable" in ui.status_text(), what="the status to say why")
    ui.shot("run_states_04_runaway_target_paused")

    ui.button("desired = paper r_d").click()
    ui.wait(lambda: app.session.state().running, what="the run to go on towards r_d")  # it was running
    assert app.session.state().message is None
    app.session.pause()


def test_restart_load_preset_and_the_arm_switch_ask_before_discarding_the_recording(app, ui):
    for _ in range(12):
        app.session.step()
    dialog = ui.page.get_by_role("dialog")
    for open_it, confirm in (
        (lambda: ui.button("Restart from current pose").click(), "Restart and clear the recording"),
        (lambda: (ui.expand_folder("Scenario and export", "Load preset"), ui.button("Load preset").click()),
         "Load and clear the recording"),
    ):  # fmt: skip
        open_it()
        dialog.get_by_text("The recording holds 12 steps").wait_for()
        dialog.get_by_role("button", name=confirm, exact=True).wait_for()
        dialog.get_by_role("button", name="Cancel", exact=True).click()
        dialog.wait_for(state="hidden")
        assert app.session.state().recorded == 12  # cancelled: nothing lost
    ui.shot("run_states_05_nothing_lost")
    ui.button("Restart from current pose").click()
    ui.page.get_by_role("button", name="Restart and clear the recording", exact=True).click()
    wait_for(lambda: app.session.state().recorded == 0, what="the recording to be cleared")
    assert app.session.state().k == 0
