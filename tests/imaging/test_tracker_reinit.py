"""The tracked sensor in a live session (the app's tracked overlay and its click-two-points init):
the same step measured again at the same pose continues the tracker, a reset starts it from the
model, a line re-initialised from two image points takes that line, the images the tracker saw are
kept and drawn with its sites, and the pick board's pixel <-> click ray mapping."""

from __future__ import annotations

import numpy as np
import pytest

from paraservo_viz import Scenario
from paraservo_viz.control import ControlLaw
from paraservo_viz.core.camera import ParaCatadioptricCamera
from paraservo_viz.errors import ParaservoError
from paraservo_viz.imaging.tracker_overlay import GOOD, REJECTED, draw_tracked
from paraservo_viz.live.session import ServoSession

SMALL = ParaCatadioptricCamera(image_size=(320, 320), K=[[2400.0, 0.0, 159.5], [0.0, 2400.0, 159.5], [0.0, 0.0, 1.0]])


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(min(1.0, abs(a @ b) / np.linalg.norm(a) / np.linalg.norm(b)))))


@pytest.fixture
def session() -> ServoSession:
    return ServoSession(Scenario.paper().replace(feature_source="tracked", camera=SMALL))


def test_a_repeated_step_continues_the_tracker_and_a_reset_starts_it_again(session):
    run = session.sensor.run
    first = run.tracker
    session.update(control=ControlLaw(gain=0.7))  # measured again at step 0, same pose
    assert run.tracker is first and run.last_k == 0
    for _ in range(3):
        session.step()
    assert run.tracker is first and run.last_k == 2
    assert run.image_at(2) is not None and run.image_at(2).shape == (320, 320) and run.image_at(-5) is None
    session.reset()
    assert run.tracker is not first and run.last_k == 0


def test_a_line_reinitialised_from_two_points_is_tracked_again(session):
    st = session.state()
    run = session.sensor.run
    m = st.last.measurement
    good = m.pixels[1][m.mask[1]]
    points = good[[len(good) // 4, 3 * len(good) // 4]]
    t = run.tracker
    c, s = np.cos(0.06), np.sin(0.06)
    R = np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])
    t.n[1], t.e1[1] = R @ t.n[1], R @ t.e1[1]  # line 2 off by a few degrees
    n_true = session.scenario.lines.in_camera(st.cMo)[0][1]
    assert _angle_deg(t.n[1], n_true) > 2.0
    other = t.n[0].copy()
    count = session.adjust_sensor(lambda sensor: sensor.run.reinit_line(1, points, run.image_at(st.k)))
    assert count >= 20
    assert _angle_deg(run.tracker.n[1], n_true) < 0.3
    assert np.allclose(run.tracker.n[0], other, atol=1e-3)  # line 1 tracked on, from its own state
    assert session.state().last.measurement.good_sites[1] >= 20
    with pytest.raises(ParaservoError, match="line 5 does not exist"):
        run.reinit_line(4, points, run.image_at(st.k))
    with pytest.raises(ParaservoError, match="one image point"):
        run.reinit_line(0, [points[0], points[0]], run.image_at(st.k))
    # two points on no edge (a uniform corner of the image): refused, the line keeps its state
    before = run.tracker.n[1].copy()
    with pytest.raises(ParaservoError, match=r"line 2: those points found \d+ good sites on an edge, fewer than"):
        run.reinit_line(1, [(3.0, 3.0), (12.0, 5.0)], run.image_at(st.k))
    assert np.array_equal(run.tracker.n[1], before)


def test_a_line_taken_again_after_a_loss_ends_the_lost_stop(session):
    """A lost line pauses the servo with its reason; taking the lines again from the model ends that
    stop (noted in the events, gone from the state: the status no longer says "lost"), and Run goes on."""
    import dataclasses

    session.step()
    t = session.sensor.run.tracker
    t.config = dataclasses.replace(t.config, min_sites=10**6)  # every line lost at the next step
    assert session.step() is None
    st = session.state()
    assert st.stop_kind == "lost" and "lost by the tracker at step 1" in st.stop_reason and not st.running

    def again(sensor):
        sensor.run.tracker = None  # the app's "All lines from the model prediction"

    session.adjust_sensor(again)
    st = session.state()
    assert st.stop_kind is None and st.stop_reason is None and st.message is None, (st.stop_reason, st.message)
    assert st.last is not None and st.last.measurement.good_sites.min() >= 10
    assert any("adjusted after: stopped at step 1" in e for e in session.trajectory().events)
    assert session.step() is not None and session.state().k == 2


def test_the_overlay_draws_good_and_rejected_sites_where_the_tracker_put_them(session):
    st = session.state()
    m = st.last.measurement
    img = draw_tracked(session.sensor.run.image_at(st.k), SMALL, m, "step 0")
    assert img.shape == (320, 320, 3)
    for mask, colour in ((m.mask, GOOD), (~m.mask & np.isfinite(m.pixels).all(-1), REJECTED)):
        uv = np.round(m.pixels[mask]).astype(int)
        assert len(uv) > 5
        assert np.mean(np.all(np.abs(img[uv[:, 1], uv[:, 0]].astype(int) - colour) < 30, axis=-1)) > 0.5


def test_the_overlay_numbers_each_fitted_conic_once(session, monkeypatch):
    """Each line's number (as the schematic image and the tracker panel number them) beside its
    fitted conic: the pixels the numbers change are one blob per line, near that line's sites."""
    import cv2

    from paraservo_viz.imaging import tracker_overlay

    st = session.state()
    m = st.last.measurement
    grey = session.sensor.run.image_at(st.k)
    img = draw_tracked(grey, SMALL, m)
    monkeypatch.setattr(tracker_overlay, "label_lines", lambda *args: None)
    bare = draw_tracked(grey, SMALL, m)
    changed = np.any(img != bare, axis=-1).astype(np.uint8)
    count, blobs = cv2.connectedComponents(changed, connectivity=8)
    assert count - 1 == len(m.n_hat) == 3
    for b in range(1, count):
        centre = np.argwhere(blobs == b).mean(axis=0)[::-1]  # (u, v) [px]
        near = [np.min(np.linalg.norm(m.pixels[i][m.mask[i]] - centre, axis=-1)) for i in range(3)]
        assert min(near) < 25.0, near


def test_the_pick_board_maps_click_rays_to_the_pixels_drawn_there():
    pytest.importorskip("viser")
    from paraservo_viz.app.tracker_panel import BOARD_CENTRE, BOARD_R, board_local, board_pixel

    size = (800, 600)
    uv = np.array([[0.0, 0.0], [799.0, 599.0], [123.4, 456.7]])
    world = BOARD_CENTRE + board_local(uv, size) @ BOARD_R.T
    eye = BOARD_CENTRE + 2.0 * BOARD_R[:, 2] + [0.1, -0.2, 0.05]
    for p, want in zip(world, uv):
        assert np.allclose(board_pixel(eye, p - eye, size), want, atol=1e-9)
    assert board_pixel(eye, eye - world[2], size) is None  # pointing away
    assert board_pixel(eye, BOARD_CENTRE + 5.0 * BOARD_R[:, 0] - eye, size) is None  # beside the image


def test_a_recording_switched_to_tracked_features_keeps_the_tracker_columns():
    """The app's recording made for analytic features, switched live to tracked ones: its rows hold
    the tracker's good sites and residuals from the switch (0 and NaN before), in every export;
    a Reset starts a recording with them, and a Reset back on analytic features one without."""
    from paraservo_viz.export import export_bytes

    session = ServoSession(Scenario.paper().replace(camera=SMALL, noise_px=0.0))
    session.step()
    session.update(feature_source="tracked")
    for _ in range(2):
        session.step()
    tr = session.trajectory()
    assert tr.good_sites.shape == (3, 3) and tr.residual_px.shape == (3, 3)
    assert np.all(tr.good_sites[0] == 0) and np.isnan(tr.residual_px[0]).all()
    assert np.all(tr.good_sites[1:] >= 10) and np.all(tr.residual_px[1:] < 1.0)
    header = export_bytes(tr, "csv", session.scenario).decode().splitlines()[0].split(",")
    assert header[-6:] == ["sites1", "sites2", "sites3", "residual1_px", "residual2_px", "residual3_px"]
    session.reset()
    session.step()
    assert session.trajectory().good_sites.shape == (1, 3)
    session.update(feature_source="analytic")
    session.reset()
    session.step()
    assert session.trajectory().good_sites is None


@pytest.mark.parametrize("source", ["image", "tracked"])
def test_the_camera_model_changes_live_with_features_measured_in_the_image(source):
    """paracatadioptric -> unified (xi 0.8) -> paracatadioptric while the features come from the
    image: each change applies (it was refused: the simulator rebuilt an analytic sensor for the
    new model), the sensor measures in the new camera's image, the servo steps on, and the
    recording's events say which camera its rows are from."""
    import dataclasses

    from paraservo_viz.core.unified import UnifiedCamera

    session = ServoSession(Scenario.paper().replace(camera=SMALL, noise_px=0.0, feature_source=source))
    session.step()
    unified = dataclasses.replace(UnifiedCamera.from_paracatadioptric(SMALL), xi=0.8)
    for cam in (unified, SMALL):
        session.update(camera=cam)
        assert session.scenario.camera is cam and session.sensor.camera is cam
        assert session.sensor.feature_source == source
        assert session.step() is not None and np.isfinite(session.state().last.error_norm)
    events = [e for e in session.trajectory().events if "the camera is now" in e]
    assert events == [
        "step 1: the camera is now a unified model, xi = 0.8",
        f"step 2: the camera is now a parabolic mirror, a_p = {SMALL.a_p:g} m (xi = 1)",
    ]
    session.update(camera=dataclasses.replace(SMALL))  # the same model again: no event
    assert sum("the camera is now" in e for e in session.trajectory().events) == 2
