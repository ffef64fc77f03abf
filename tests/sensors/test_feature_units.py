"""What each sensor's features are (k per line, units) and the normals they give back."""

from __future__ import annotations

import numpy as np
import pytest

from paraservo_viz import ParaCatadioptricCamera, ScenarioError
from paraservo_viz.core.unified import UnifiedCamera
from paraservo_viz.imaging.image_sensor import ImageLineSensor, ImageUnifiedLineSensor
from paraservo_viz.sensors import (
    NORMAL_RATIO_FEATURES,
    PARACATADIOPTRIC_FEATURES,
    RHO_THETA_FEATURES,
    SPHERE_FEATURES,
    FeatureUnits,
    OmniLineSensor,
    PerspectiveLineSensor,
    UnifiedLineSensor,
    camera_sensor,
    check_feature_set,
    feature_normals,
)
from paraservo_viz.sensors.unified import FEATURE_SETS


def _lines(rng, N=7):
    """Random lines (n, u) in front of the camera, n_z away from 0 (camera frame)."""
    P = rng.uniform(-1, 1, (N, 3)) + [0.0, 0.0, 1.5]
    u = rng.normal(size=(N, 3))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    return np.cross(P, u), u


OMNI = PARACATADIOPTRIC_FEATURES.with_a_p(ParaCatadioptricCamera().a_p)  # s depends on the camera's a_p
SENSORS = {
    "omni": (OmniLineSensor(ParaCatadioptricCamera()), OMNI, ("1/m", "1/m"), "1/m"),
    "image omni": (ImageLineSensor(ParaCatadioptricCamera()), OMNI, ("1/m", "1/m"), "1/m"),
    "unified": (UnifiedLineSensor(UnifiedCamera(0.8)), NORMAL_RATIO_FEATURES, ("1", "1"), "1"),
    "sphere": (UnifiedLineSensor(UnifiedCamera(0.8), "sphere"), SPHERE_FEATURES, ("1", "1", "1"), "1"),
    "image sphere": (ImageUnifiedLineSensor(UnifiedCamera(0.8), "sphere"), SPHERE_FEATURES, ("1",) * 3, "1"),
    "perspective": (PerspectiveLineSensor(), RHO_THETA_FEATURES, ("1", "rad"), "1"),
}


@pytest.mark.parametrize("name", list(SENSORS))
def test_each_sensor_says_its_features_per_line_and_units(name, rng):
    sensor, features, units, norm = SENSORS[name]
    assert sensor.feature_units == features and sensor.feature_units.units == units
    assert sensor.feature_units.norm_unit == norm
    n, u = _lines(rng)
    s = sensor.features(n, u)
    assert s.shape == (len(n), sensor.features_per_line) == (len(n), features.per_line)
    assert sensor.interaction(n, u).shape == (len(n), features.per_line, 6)
    assert features.columns == ("x", "y", "z")[: features.per_line]


def test_unit_labels_and_notes():
    assert PARACATADIOPTRIC_FEATURES.unit_label == "1/m"
    assert NORMAL_RATIO_FEATURES.unit_label == SPHERE_FEATURES.unit_label == "1"
    assert RHO_THETA_FEATURES.unit_label == "rho: 1, theta: rad"
    assert "(n_x, n_y)/(a_p n_z) [1/m]" in PARACATADIOPTRIC_FEATURES.note
    assert "n/|n| [1]" in SPHERE_FEATURES.note and "|e| [1]" in SPHERE_FEATURES.note
    assert set(FEATURE_SETS) == {"normal_ratio", "sphere"}
    assert {k: v.per_line for k, v in FEATURE_SETS.items()} == {"normal_ratio": 2, "sphere": 3}


@pytest.mark.parametrize("name", ["omni", "unified", "sphere", "perspective"])
def test_feature_normals_invert_each_sensors_features(name, rng):
    """n/|n| back from s, numerically, for every feature set (the trails are drawn from them)."""
    sensor, features, _, _ = SENSORS[name]
    n, u = _lines(rng)
    K = 4
    s = np.stack([sensor.features(n * (1 + 0.1 * k), u) for k in range(K)]).reshape(K, -1)  # (K, k N)
    a_p = sensor.camera.a_p if name == "omni" else 1.0
    got = feature_normals(features, s, a_p)
    if name == "omni":  # the features carry their a_p: the argument is not needed
        assert np.array_equal(feature_normals(features, s, 123.0), got)
    h = n / np.linalg.norm(n, axis=-1, keepdims=True)
    if name in ("omni", "unified"):  # n ~ (a_p s, 1): the normal with n_z > 0 (the same plane)
        h = h * np.sign(h[:, 2:3])
    assert got.shape == (K, len(n), 3)
    assert np.allclose(got, h[None], atol=1e-12)


def test_mixed_features_keep_each_rows_sensor():
    mixed = FeatureUnits.mixed([PARACATADIOPTRIC_FEATURES, RHO_THETA_FEATURES, PARACATADIOPTRIC_FEATURES])
    assert mixed.name == "mixed" and mixed.parts == (PARACATADIOPTRIC_FEATURES, RHO_THETA_FEATURES)
    assert mixed.units == ("1/m or 1", "1/m or rad") and mixed.components == ("x/rho", "y/theta")
    assert FeatureUnits.mixed([mixed, RHO_THETA_FEATURES]) == mixed  # parts are not repeated
    assert FeatureUnits.mixed([SPHERE_FEATURES]) is SPHERE_FEATURES
    with pytest.raises(ValueError, match="one number of features per line"):
        FeatureUnits.mixed([SPHERE_FEATURES, RHO_THETA_FEATURES])
    n = np.array([[0.1, -0.2, 0.7], [0.3, 0.1, -0.5]])
    h = n / np.linalg.norm(n, axis=-1, keepdims=True)
    omni = PARACATADIOPTRIC_FEATURES
    s0 = n[:, :2] / (0.05 * n[:, 2:])  # eq. 17 with a_p = 0.05
    s1 = np.stack([-n[:, 2] / np.hypot(n[:, 0], n[:, 1]), np.arctan2(n[:, 1], n[:, 0])], -1)
    got = feature_normals(mixed, np.stack([s0.ravel(), s1.ravel()]), 0.05, kind=[0, 1])
    assert np.allclose(got[0], h * np.sign(h[:, 2:])) and np.allclose(got[1], h)
    assert np.isnan(feature_normals(mixed, np.stack([s0.ravel()]), 0.05)).all()  # no kinds: no normals
    assert feature_normals(omni, s0.ravel()[None], 0.05).shape == (1, 2, 3)


@pytest.mark.parametrize("features", [PARACATADIOPTRIC_FEATURES, SPHERE_FEATURES, RHO_THETA_FEATURES])
def test_features_round_trip_through_json(features):
    assert FeatureUnits.from_dict(features.to_dict()) == features
    mixed = FeatureUnits.mixed([PARACATADIOPTRIC_FEATURES, NORMAL_RATIO_FEATURES])
    assert FeatureUnits.from_dict(mixed.to_dict()) == mixed
    with pytest.raises(ValueError):
        FeatureUnits.from_dict({**features.to_dict(), "units": ["1"] * 4})


def test_camera_sensor_builds_the_feature_set_and_refuses_bad_ones():
    uni, para = UnifiedCamera(0.8), ParaCatadioptricCamera()
    assert camera_sensor("omni", uni, feature_set="sphere").feature_units == SPHERE_FEATURES
    assert camera_sensor("omni", uni).feature_units == NORMAL_RATIO_FEATURES
    assert camera_sensor("omni", para).feature_units == PARACATADIOPTRIC_FEATURES.with_a_p(para.a_p)
    assert camera_sensor("perspective", uni, feature_set="sphere").feature_units == RHO_THETA_FEATURES
    assert check_feature_set("sphere", uni) == "sphere" and check_feature_set("normal_ratio", para) == "normal_ratio"
    for bad in ("spheres", "", 3, None, ["sphere"]):
        with pytest.raises(ScenarioError, match=r"^camera\.feature_set: must be one of normal_ratio, sphere, got "):
            check_feature_set(bad, uni)
    with pytest.raises(ScenarioError, match="camera.feature_set: 'sphere' needs a unified or hyperbolic camera"):
        camera_sensor("omni", para, feature_set="sphere")
