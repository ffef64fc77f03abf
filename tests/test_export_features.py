"""Exports of runs with other sensors: the columns (3 per line for the sphere features) and the
units of each sensor's features, in CSV, JSON and NPZ; 2-per-line exports keep their format."""

from __future__ import annotations

import json

import numpy as np
import pytest

from paraservo_viz import Scenario, UnifiedCamera, simulate
from paraservo_viz.export import (
    column_units,
    csv_columns,
    features_of,
    metadata,
    read_table,
    sidecar_path,
    trajectory_table,
    write_trajectory,
)
from paraservo_viz.sensors import (
    NORMAL_RATIO_FEATURES,
    PARACATADIOPTRIC_FEATURES,
    RHO_THETA_FEATURES,
    SPHERE_FEATURES,
    PerspectiveCamera,
    PerspectiveLineSensor,
    UnifiedLineSensor,
)


@pytest.fixture(scope="module")
def runs():
    paper = Scenario.paper().replace(noise_px=0.0, max_steps=80)
    uni = paper.replace(camera=UnifiedCamera(0.8))
    return {
        "sphere": (uni, simulate(uni, sensor=UnifiedLineSensor(uni.camera, "sphere", name="omni"))),
        "unified": (uni, simulate(uni)),
        "perspective": (paper, simulate(paper, sensor=PerspectiveLineSensor(PerspectiveCamera(fov_deg=100)))),
        "paper": (paper, simulate(paper)),
    }


UNITS = {
    "sphere": (SPHERE_FEATURES, {"s1_x": "1", "s1_y": "1", "s1_z": "1", "e3_z": "1", "error_norm": "1"}),
    "unified": (NORMAL_RATIO_FEATURES, {"s1_x": "1", "s2_y": "1", "e3_x": "1", "error_norm": "1"}),
    "perspective": (RHO_THETA_FEATURES, {"s1_x": "1", "s1_y": "rad", "e2_y": "rad", "error_norm": "1"}),
    "paper": (
        PARACATADIOPTRIC_FEATURES.with_a_p(Scenario.paper().camera.a_p),
        {"s1_x": "1/m", "s2_y": "1/m", "e3_y": "1/m", "error_norm": "1/m"},
    ),
}


def test_sphere_columns_are_three_per_line_in_every_format(runs, tmp_path):
    sc, tr = runs["sphere"]
    cols = csv_columns(3, per_line=3)
    s_cols = [f"s{i}_{c}" for i in (1, 2, 3) for c in "xyz"]
    assert cols[13:22] == s_cols and cols[22:31] == [f"e{c[1:]}" for c in s_cols]
    ref = trajectory_table(tr)
    assert ref.shape == (len(tr), len(cols))
    for ext in ("csv", "json", "npz"):
        path = tmp_path / f"run.{ext}"
        write_trajectory(tr, path, sc)
        table = read_table(path)
        assert list(table) == cols, ext
        assert np.array_equal(np.column_stack([table[c] for c in cols]), ref), ext  # bit for bit
        assert np.array_equal(np.column_stack([table[c] for c in s_cols]), tr.s)
    header = (tmp_path / "run.csv").read_text().splitlines()[0].split(",")
    assert header == cols
    with np.load(tmp_path / "run.npz") as z:
        assert z["s"].shape == (len(tr), 9) and z["s_star"].shape == (9,)


@pytest.mark.parametrize("name", list(UNITS))
def test_units_are_the_sensors_in_the_metadata_json_and_npz(runs, tmp_path, name):
    sc, tr = runs[name]
    features, expected = UNITS[name]
    assert tr.feature_units == features
    write_trajectory(tr, tmp_path / "r.csv", sc)
    write_trajectory(tr, tmp_path / "r.json", sc)
    write_trajectory(tr, tmp_path / "r.npz", sc)
    side = json.loads(sidecar_path(tmp_path / "r.csv").read_text())
    full = json.loads((tmp_path / "r.json").read_text())
    with np.load(tmp_path / "r.npz") as z:
        packed = json.loads(str(z["metadata"]))
    for meta in (side, full, packed):
        assert list(meta["units"]) == meta["columns"] == csv_columns(3, per_line=features.per_line)
        assert {k: meta["units"][k] for k in expected} == expected
        assert meta["units"]["tz"] == "m" and meta["units"]["gain"] == "1/s"
        assert meta["features"] == features.to_dict() and features_of(meta) == features
        assert meta["units_note"] == features.note and features.definition in meta["units_note"]


def test_two_per_line_exports_keep_their_format(runs):
    sc, tr = runs["paper"]
    meta = metadata(tr, sc)
    assert meta["columns"] == csv_columns(3) == csv_columns(3, 0, 2)
    assert column_units(3) == meta["units"]  # the paper's camera is the default
    assert "s1_z" not in meta["columns"] and meta["columns"][13:19] == [f"s{i}_{c}" for i in (1, 2, 3) for c in "xy"]
    persp = metadata(*reversed(runs["perspective"]))
    assert persp["columns"] == meta["columns"]  # (rho, theta) stay s{i}_x, s{i}_y
    old = {k: v for k, v in meta.items() if k != "features"}  # written before the "features" key
    assert features_of(old) == PARACATADIOPTRIC_FEATURES and features_of(None) == PARACATADIOPTRIC_FEATURES
    assert features_of({"features": {"name": "x"}}) == PARACATADIOPTRIC_FEATURES  # malformed: the default
