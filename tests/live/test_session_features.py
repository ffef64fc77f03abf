"""The live session's recording follows its sensor's features: the sphere features (3 per line),
a change of units (kept, "mixed"), a change of k (a new recording)."""

from __future__ import annotations

import numpy as np
import pytest

from paraservo_viz import UnifiedCamera
from paraservo_viz.export import export_bytes, metadata
from paraservo_viz.imaging import make_sensor
from paraservo_viz.live.session import ServoSession
from paraservo_viz.sensors import (
    NORMAL_RATIO_FEATURES,
    PARACATADIOPTRIC_FEATURES,
    RHO_THETA_FEATURES,
    SPHERE_FEATURES,
    PerspectiveCamera,
    PerspectiveLineSensor,
)


@pytest.fixture
def sphere(paper):
    s = ServoSession(paper.replace(camera=UnifiedCamera(0.8), noise_px=0.0, feature_set="sphere"))
    yield s
    s.stop_loop()


def test_a_sphere_session_records_and_exports_three_features_per_line(sphere):
    assert sphere.sensor.feature_units == SPHERE_FEATURES == sphere.feature_units
    for _ in range(20):
        sphere.step()
    tr = sphere.trajectory()
    assert tr.s.shape == (20, 9) and tr.feature_units == SPHERE_FEATURES
    assert sphere.recent("s", 5).shape == (5, 9) and sphere.state().s_star.shape == (9,)
    assert b"s3_z" in export_bytes(tr, "csv").splitlines()[0]
    sphere.reset()
    assert sphere.feature_units == SPHERE_FEATURES and sphere.state().recorded == 0


def test_switching_to_a_camera_with_another_k_starts_a_new_recording(sphere):
    for _ in range(10):
        sphere.step()
    sphere.set_sensor(PerspectiveLineSensor(PerspectiveCamera(fov_deg=120)))
    st = sphere.state()
    assert st.recorded == 0 and sphere.feature_units == RHO_THETA_FEATURES
    assert sphere.trajectory().events[0] == (
        "step 10: a new recording: the perspective sensor gives 2 features per line, not 3"
    )
    for _ in range(5):
        sphere.step()
    tr = sphere.trajectory()
    assert tr.s.shape == (5, 6) and tr.t[0] == pytest.approx(10 * sphere.scenario.dt)
    sphere.set_sensor(make_sensor(sphere.scenario))  # back to the sphere features: new again
    assert sphere.state().recorded == 0 and sphere.feature_units == SPHERE_FEATURES


def test_a_change_of_units_keeps_the_rows_and_says_so(paper):
    s = ServoSession(paper.replace(noise_px=0.0))
    try:
        for _ in range(4):
            s.step()
        s.update(camera=UnifiedCamera(1.0))  # the app's camera model: 1/m -> dimensionless, same k
        for _ in range(3):
            s.step()
        tr = s.trajectory()
        paper_units = PARACATADIOPTRIC_FEATURES.with_a_p(paper.camera.a_p)
        assert len(tr) == 7 and tr.feature_units.parts == (paper_units, NORMAL_RATIO_FEATURES)
        assert tr.feature_kind.tolist() == [0] * 4 + [1] * 3
        assert any(e.startswith("step 4: the features from here are s = (n_x, n_y)/n_z") for e in tr.events)
        meta = metadata(tr, s.scenario)
        assert meta["units"]["s1_x"] == "1/m or 1" and meta["features"]["name"] == "mixed"
        assert s.feature_units.name == "mixed"
        s.update(feature_set="sphere")  # another k: the sensor follows the scenario, a new recording
        assert s.sensor.feature_units == SPHERE_FEATURES and s.state().recorded == 0
        s.step()
        assert s.trajectory().s.shape == (1, 9)
        assert np.isfinite(s.trajectory().s).all()
    finally:
        s.stop_loop()


def test_each_rows_normals_come_from_its_own_a_p_after_the_camera_changed(paper):
    """The paper's features depend on a_p (eq. 17): after a change of mirror (another p) or of model
    (unified), the rows before keep theirs: the trails are drawn from each row's true normal
    (they used the camera at the end's a_p for every row)."""
    import dataclasses

    from paraservo_viz.imaging.curves import trajectory_normals

    s = ServoSession(paper.replace(noise_px=0.0))
    try:
        for _ in range(4):
            s.step()
        s.update(camera=dataclasses.replace(paper.camera, p=0.04))  # a_p 0.05 -> 0.08 m
        for _ in range(3):
            s.step()
        s.update(camera=UnifiedCamera(1.0))
        for _ in range(2):
            s.step()
        tr = s.trajectory()
        parts = tr.feature_units.parts
        assert [p.a_p for p in parts] == [0.05, 0.08, None] and tr.feature_kind.tolist() == [0] * 4 + [1] * 3 + [2] * 2
        assert "a_p = 0.08 m" in parts[1].definition and "a_p = 0.08 m" in metadata(tr, s.scenario)["units_note"]
        from paraservo_viz.core.se3 import pose_to_matrix

        n_true = s.scenario.lines.in_camera(pose_to_matrix(tr.pose))[0]
        n_true = n_true / np.linalg.norm(n_true, axis=-1, keepdims=True)
        n_true *= np.sign(n_true[..., 2:])
        got = trajectory_normals(s.scenario.camera, tr)
        assert np.allclose(got, n_true, atol=1e-9), np.abs(got - n_true).max(axis=(1, 2))
    finally:
        s.stop_loop()


def test_a_new_recording_ends_the_stop_of_the_recording_before(paper):
    """A change of k per line (the app's features dropdown) starts a new recording and a new run of
    the stop rules: the settled stop of the recording before is no longer shown, and a step does not
    "continue after" it without the settle rule (it went on to max steps, 5000 steps later)."""
    s = ServoSession(paper.replace(camera=UnifiedCamera(0.8)))  # noisy: it settles
    try:
        for _ in range(5000):
            s.step()
            if s.state().stop_reason is not None:
                break
        assert s.state().stop_kind == "settled"
        s.update(feature_set="sphere")
        st = s.state()
        assert st.recorded == 0 and st.stop_reason is None and st.message is None
        for _ in range(5000):
            s.step()
            if s.state().stop_reason is not None:
                break
        assert s.state().stop_kind == "settled"  # by the settle rule again, not max steps
        assert not any("continued after" in e for e in s.trajectory().events), s.trajectory().events
    finally:
        s.stop_loop()
