"""No browser, no drawing: the viewer encodes no image and sends no 3D update while no page is
connected; the servo keeps its real-time pace."""

import time

from paraservo_viz.app import AppConfig, ServoApp


def test_without_a_browser_nothing_is_drawn_and_the_servo_runs():
    app = ServoApp(AppConfig(port=0)).start()
    try:
        calls = []
        real, tick = app.scene.update, app.page_scenes.tick
        app.scene.update = lambda state, positions: (calls.append(1), real(state, positions))
        app.page_scenes.tick = lambda *a, **k: (calls.append(2), tick(*a, **k))[1]  # each page's 3D view
        app.session.run()
        time.sleep(1.0)  # 50 steps/s in real time: the viewer would have drawn meanwhile
        deadline = time.monotonic() + 60.0  # a loaded machine may slow the servo, not stop it
        while app.session.state().k < 10 and time.monotonic() < deadline:
            time.sleep(0.01)
        st = app.session.state()
        assert st.running and st.k >= 10
        assert app.frames_sent == 0 and calls == []
    finally:
        app.stop()
