"""Issue 15 in a real browser: the eye-in-hand arm (viser's ViserUrdf) is drawn, moves with the servo,
carries the camera (the mirror's node stays eMc from the flange), and a late page shows it at the
current q."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from pages import app_config, connect, wait_for

from paraservo_viz.app import ServoApp
from paraservo_viz.scenario.scenario_file import load_scenario

EXAMPLE = Path(__file__).resolve().parents[2] / "assets" / "robot_scenario.json"

#: position in the world frame (the /world node: the page turns the scene for its -Z up) of the first
#: scene node whose name ends with ``suffix`` (null if none yet)
_WORLD = """(suffix) => { const m = window.__viserMutable;
  const name = Object.keys(m.nodeRefFromName).find(n => n.endsWith(suffix) && m.nodeRefFromName[n]);
  if (!name) return null; const o = m.nodeRefFromName[name]; o.updateWorldMatrix(true, false);
  const v = new m.camera.position.constructor(); o.getWorldPosition(v);
  m.nodeRefFromName['/world'].worldToLocal(v); return [v.x, v.y, v.z]; }"""


@pytest.fixture(scope="module")
def robot_app() -> Iterator[ServoApp]:
    a = ServoApp(app_config(), scenario=load_scenario(EXAMPLE)).start()
    yield a
    a.stop()


def world(page, suffix: str):
    p = page.evaluate(_WORLD, suffix)
    return None if p is None else np.array(p)


def flange_to_camera_ok(page) -> bool:
    """The mirror's frame is 0.1 m from the flange (eMc = 10 cm along the flange's z)."""
    tool, cam = world(page, "/tool0"), world(page, "/camera")
    return tool is not None and cam is not None and abs(np.linalg.norm(cam - tool) - 0.1) < 1e-4


def test_the_arm_is_drawn_moves_with_the_servo_and_a_late_page_sees_the_present(browser, robot_app, page_pool):
    app = robot_app
    ui, _ = connect(browser, app, "robot", page=page_pool.take())
    try:
        page = ui.page
        wait_for(lambda: world(page, "/wrist_3_link") is not None, timeout=30, what="the arm's nodes")
        wait_for(lambda: flange_to_camera_ok(page), timeout=20, what="the camera on the flange")
        start = world(page, "/wrist_3_link")
        ui.shot("robot_q0")
        app.session.set_speed(10.0)
        app.session.run()
        wait_for(lambda: app.session.state().k > 400, timeout=60, what="400 servo steps")
        app.session.pause()
        q = app.session.state().q
        expected = app.session.scenario.robot.arm.world_camera(q)[:3, 3]
        wait_for(
            lambda: np.linalg.norm(world(page, "/camera") - expected) < 1e-4, timeout=20, what="the camera at FK(q)"
        )
        moved = world(page, "/wrist_3_link")
        assert np.linalg.norm(moved - start) > 5e-3  # the wrist moved with the servo
        # moved by the page's own joint frames (issue 20: each page's 3D view at its own rate)
        own = app.pages.of(ui.client_id).scene
        assert own is not None and any(n.endswith("/wrist_3_link") for n in own.link_frames)
        assert flange_to_camera_ok(page)
        ui.shot("robot_running")
        late, _ = connect(browser, app, "robot-late", page=page_pool.take())
        try:
            wait_for(
                lambda: (p := world(late.page, "/wrist_3_link")) is not None and np.linalg.norm(p - moved) < 1e-4,
                timeout=30,
                what="the late page's arm at the current q",
            )
            assert np.linalg.norm(world(late.page, "/camera") - expected) < 1e-4
        finally:
            page_pool.give_back(late.page)
    finally:
        page_pool.give_back(ui.page)


#: viser's e2e testpoint, the joint charts only (their first series after t is q1 or qdot1): the
#: first data series' label, the last x, the x range and the number of series
_JOINT_CHARTS = """() => Object.values((window.__viserTestpoints || {}).uplots || {}).map(({chart}) => chart)
  .filter(c => /^q(dot)?1 \\[/.test(c.series[1].label)).map(c =>
  [c.series[1].label, c.data[0][c.data[0].length - 1], c.scales.x.min, c.scales.x.max, c.series.length])"""

#: for each joint chart: scrolled into view, is the middle of its plot area the chart itself (not
#: clipped away, e.g. by a folder left 0 px high)?
_JOINT_CHARTS_SEEN = """() => Object.values((window.__viserTestpoints || {}).uplots || {}).map(({chart}) => chart)
  .filter(c => /^q(dot)?1 \\[/.test(c.series[1].label)).map(c => {
    c.over.scrollIntoView({block: 'center'}); const r = c.over.getBoundingClientRect();
    return r.width > 0 && r.height > 0 && c.root.contains(document.elementFromPoint(r.x + r.width / 2, r.y + r.height / 2)); })"""


def check_joint_charts(ui, app) -> None:
    """The page's two joint charts (Robot folder) hold q / qdot up to the status line's t and show it all."""
    st = app.session.state()
    ui.expand_folder("Robot", "upload URDF")
    wait_for(lambda: ui.status_step() == st.k, timeout=20, what="the page's status at the server's step")
    m = re.search(r"t = ([\d.]+) s", ui.status_text())
    assert m, ui.status_text()
    t = float(m[1])
    last_t = float(app.session.recent("t", 1)[0])  # the last recorded step (q at t, qdot from t)
    assert abs(t - st.t) < 0.005 and 0.0 <= t - last_t <= app.session.scenario.dt + 0.005
    n = app.session.scenario.robot.arm.n_joints
    charts = wait_for(
        lambda: (
            (c := ui.page.evaluate(_JOINT_CHARTS))
            and len(c) == 2
            and all(abs(e - last_t) < 1e-9 for _, e, *_ in c)
            and c
        ),
        timeout=20,
        what="two joint charts ending at the last step",
    )
    assert sorted(c[0] for c in charts) == ["q1 [rad]", "qdot1 [rad/s]"], charts
    for _label, end, lo, hi, n_series in charts:
        assert n_series == 1 + n  # t and each joint (its limits are drawn only when near: not here)
        assert lo <= 1e-9 and abs(hi - end) < 1e-9, charts  # the whole run in view (no frozen zoom)
    wait_for(
        lambda: ui.page.evaluate(_JOINT_CHARTS_SEEN) == [True, True], timeout=10, what="both joint charts on screen"
    )


def test_the_joint_charts_show_q_and_qdot_up_to_the_present_also_on_a_late_page(browser, robot_app, page_pool):
    app = robot_app
    app.session.reset()
    ui, _ = connect(browser, app, "robot-joints", page=page_pool.take())
    try:
        app.session.set_speed(10.0)
        app.session.run()
        wait_for(lambda: app.session.state().k > 300, timeout=60, what="300 servo steps")
        late, _ = connect(browser, app, "robot-joints-late", page=page_pool.take())  # opens while the servo runs
        try:
            wait_for(lambda: app.session.state().k > 500, timeout=60, what="the servo to run on")
            app.session.pause()
            check_joint_charts(ui, app)
            check_joint_charts(late, app)
            late.shot("robot_joint_charts")
        finally:
            page_pool.give_back(late.page)
    finally:
        page_pool.give_back(ui.page)


def test_a_q0_slider_follows_every_key_and_keeps_the_focus(browser, robot_app, page_pool):
    """The q0 sliders are updated in place: 5 ArrowRight presses on one move q0 by 5 steps and the
    slider keeps the keyboard focus (each change removed and made again every q0 slider: only the
    first step of a drag or of the keys applied, and the focus fell to <body>)."""
    app = robot_app
    app._load(load_scenario(EXAMPLE))  # nothing recorded: no question before the change
    ui, _ = connect(browser, app, "robot-q0-keys", page=page_pool.take())
    try:
        ui.expand_folder("Robot", "upload URDF")
        ui.page.get_by_text("q0 [rad]", exact=True).click()
        thumb = ui.slider_thumb("wrist_1_joint")
        thumb.wait_for(state="visible")
        q = float(app.session.scenario.robot.q0[3])
        thumb.focus()
        for _ in range(5):
            ui.page.keyboard.press("ArrowRight")  # to the focused element, as a user's keys
        wait_for(lambda: float(app.session.scenario.robot.q0[3]) - q > 0.0045, timeout=10, what="q0 moved by 5 steps")
        assert float(app.session.scenario.robot.q0[3]) - q < 0.0055
        assert thumb.evaluate("e => e === document.activeElement")  # the same slider, still focused
        assert app.session.state().recorded == 0
    finally:
        page_pool.give_back(ui.page)
        app._load(load_scenario(EXAMPLE))
