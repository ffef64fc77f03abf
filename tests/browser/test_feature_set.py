"""The Sensor folder's "features" dropdown in a real browser: the unified camera's sphere features
h = n/|n| (3 per line) picked live, the feature-error chart rebuilt with 3 series per line in the
sensor's unit [1], the servo converging on them (the status line's |e|) and the image updating;
back to the normal ratio (2 per line); hidden for the paracatadioptric camera, which goes back to
the normal ratio with a notification; a page opened after the switch sees the sphere charts. A
change of the features per line with a recording asks first (its modal answered on the page)."""

from __future__ import annotations

from pages import chart_legends, connect, status_error_norm, wait_for

from paraservo_viz.app.sensor_panel import FEATURE_LABELS, model_of

ERRORS = "feature errors s - s*"
SPHERE = FEATURE_LABELS["sphere"]
RATIO = FEATURE_LABELS["normal_ratio"]


def error_chart(ui, per_line: int, unit: str):
    """Wait until the page shows one feature-error chart with ``per_line`` series per line (after
    t) and ``unit`` in its title; its legend labels."""
    n = len(ui.app.session.scenario.lines)

    def shown():
        charts = chart_legends(ui, ERRORS)
        return len(charts) == 1 and len(charts[0][1]) == 1 + per_line * n and f"[{unit}]" in charts[0][0] and charts

    return wait_for(shown, timeout=15, what=f"a feature-error chart with {per_line} series per line [{unit}]")[0][1]


def features_box(ui):
    return ui.page.get_by_role("combobox", name="features", exact=True)


def pick_unified_sphere(ui, app) -> None:
    ui.select("camera model", "unified")
    wait_for(lambda: model_of(app.session.scenario.camera) == "unified", what="the unified camera")
    features_box(ui).wait_for(state="visible")
    assert features_box(ui).input_value() == RATIO
    ui.select("features", SPHERE)
    wait_for(lambda: app.session.scenario.feature_set == "sphere", what="the sphere features")


def test_sphere_features_live_then_normal_ratio_then_the_paracatadioptric_camera_hides_them(app, ui):
    features_box(ui).wait_for(state="hidden")  # the paper's camera: eq. 17's features, nothing to pick
    assert error_chart(ui, 2, "1/m")[1:3] == ["e1x", "e1y"]

    pick_unified_sphere(ui, app)
    labels = error_chart(ui, 3, "1")
    assert labels[:4] == ["t [s]", "e1x", "e1y", "e1z"]
    assert app.last_error is None
    features_box(ui).scroll_into_view_if_needed()
    ui.shot("features_00_sphere_picked")

    ui.button("Run").click()
    wait_for(lambda: status_error_norm(ui) is not None and ui.status_text().startswith("running"), what="running")
    e0 = status_error_norm(ui)
    src = ui.image_src()
    wait_for(lambda: status_error_norm(ui) < 0.7 * e0, timeout=10, what=f"|e| below 0.7 x {e0:.3e} on the page")
    wait_for(lambda: ui.image_src() != src, what="a new image")
    assert len(chart_legends(ui, ERRORS)[0][1]) == 1 + 3 * len(app.session.scenario.lines)  # still 3 per line
    assert app.session.state().message is None  # no self-pause on the sphere features
    ui.page.get_by_text(ERRORS, exact=False).first.scroll_into_view_if_needed()
    ui.shot("features_01_sphere_running")

    ui.select("features", RATIO)
    assert app.session.scenario.feature_set == "sphere"  # 3 features per line -> 2: a new recording, asked first
    ui.page.get_by_role("button", name="Switch and clear the recording", exact=True).click()
    wait_for(lambda: app.session.scenario.feature_set == "normal_ratio", what="the normal ratio again")
    assert error_chart(ui, 2, "1")[1:3] == ["e1x", "e1y"]
    e1 = wait_for(lambda: status_error_norm(ui), what="the status |e|")
    wait_for(lambda: status_error_norm(ui) < 0.9 * e1, timeout=10, what="|e| to keep falling")
    ui.shot("features_02_normal_ratio_running")

    ui.button("Pause").click()
    ui.page.get_by_role("combobox", name="camera model", exact=True).scroll_into_view_if_needed()
    ui.select("camera model", "paracatadioptric")
    wait_for(lambda: model_of(app.session.scenario.camera) == "paracatadioptric", what="the paper's camera")
    features_box(ui).wait_for(state="hidden")
    error_chart(ui, 2, "1 or 1/m")  # one recording (2 per line each), in two units
    assert app.last_error is None
    ui.shot("features_03_paracatadioptric_hidden")


def test_a_late_page_sees_the_sphere_charts_and_the_paracatadioptric_camera_goes_back_to_normal_ratio(
    app, ui, browser, page_pool
):
    pick_unified_sphere(ui, app)
    for _ in range(30):
        app.session.step()
    error_chart(ui, 3, "1")

    late, _ = connect(browser, app, "features-late", page=page_pool.take())
    try:
        wait_for(lambda: features_box(late).input_value() == SPHERE, timeout=15, what="the late page's features")
        assert error_chart(late, 3, "1")[:4] == ["t [s]", "e1x", "e1y", "e1z"]
        wait_for(lambda: status_error_norm(late) is not None, what="the late page's status |e|")
        late.page.get_by_text(ERRORS, exact=False).first.scroll_into_view_if_needed()
        late.shot("features_04_late_page_sphere")

        # a sphere scenario switched to the paracatadioptric camera: back to normal ratio, said so
        late.select("camera model", "paracatadioptric")
        late.page.get_by_role("button", name="Switch and clear the recording", exact=True).click()  # 3 per line -> 2
        wait_for(lambda: app.session.scenario.feature_set == "normal_ratio", what="normal ratio")
        late.notification("Features: normal ratio").first.wait_for(state="visible")
        assert ui.notification("Features: normal ratio").count() == 0  # only the page that switched
        for page in (late, ui):
            features_box(page).wait_for(state="hidden")
            error_chart(page, 2, "1/m")
        late.shot("features_05_back_to_normal_ratio")
    finally:
        page_pool.give_back(late.page)
