"""Property-based fuzz of the loaders (Hypothesis, issue 19): the scenario, calibration and URDF
loaders given arbitrary JSON-like trees, mutated valid files or arbitrary bytes either load or
raise a ParaservoError with a one-line message, never another exception, and never echo a string
value of the input (a planted secret). Derandomized, with bounded example counts: the same
examples on every run (CI is deterministic), a few seconds each."""

from __future__ import annotations

import copy
import json
import tempfile
from pathlib import Path

from bad_inputs import base
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from paraservo_viz.core.unified import UnifiedCamera
from paraservo_viz.errors import ParaservoError
from paraservo_viz.robot import load_robot, robots_dir
from paraservo_viz.scenario.camera_config import read_calibration
from paraservo_viz.scenario.scenario_file import scenario_from_json

SECRET = "sk-live-123456789SECRET"
FUZZ = settings(max_examples=80, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])

numbers = st.one_of(
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, -1, 0.5, 1e308, -1e-320, 10**400, 2**1023]),
)
strings = st.one_of(st.just(SECRET), st.text(alphabet="ab/.\x00\x1b\n\u202e é", max_size=5).map(lambda s: SECRET + s))
leaves = st.one_of(st.none(), st.booleans(), numbers, strings)
KEYS = ["version", "camera", "lines", "initial_pose", "desired_pose", "control", "noise", "stop", "robot",
        "model", "xi", "K", "p", "d", "n", "u", "points", "gain", "calibration", "urdf", "q0", "features"]  # fmt: skip
keys = st.one_of(st.sampled_from(KEYS), st.text(alphabet="abcxyz_", min_size=1, max_size=6))
trees = st.recursive(
    leaves,
    lambda kids: st.one_of(st.lists(kids, max_size=6), st.dictionaries(keys, kids, max_size=6)),
    max_leaves=25,
)


def _refused_cleanly(fn, *args) -> None:
    """``fn(*args)`` loads, or raises ParaservoError with one line and no planted secret."""
    try:
        fn(*args)
    except ParaservoError as exc:
        msg = str(exc)
        assert "\n" not in msg and SECRET not in msg, msg
        assert msg.isprintable(), msg


def _json(tree) -> str:
    return json.dumps(tree, allow_nan=True, default=str)


@FUZZ
@given(trees)
def test_arbitrary_trees_as_scenarios(tree):
    _refused_cleanly(scenario_from_json, _json(tree), "f.json", None, True)


def _paths(d, prefix=()):
    """Every key path of a JSON tree (dict keys and list indices)."""
    out = [prefix]
    if isinstance(d, dict):
        for k, v in d.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out += _paths(v, (*prefix, i))
    return out


def _version_2():
    d = copy.deepcopy(base())
    d["version"] = 2
    d["camera"] = {"model": "unified", "xi": 0.8, "distortion": [-0.05, 0.01, 0.0, 0.0], "feature_set": "sphere"}
    return d


VALID = [base(), _version_2()]


@FUZZ
@given(st.data())
def test_mutated_valid_scenarios(data):
    d = copy.deepcopy(data.draw(st.sampled_from(VALID)))
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(_paths(d)[1:]))
        parent = d
        for k in path[:-1]:
            parent = parent[k]
        action = data.draw(st.sampled_from(["replace", "delete", "scale"]))
        if action == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        elif (
            action == "scale" and isinstance(parent[path[-1]], (int, float)) and not isinstance(parent[path[-1]], bool)
        ):
            parent[path[-1]] = parent[path[-1]] * data.draw(st.sampled_from([-1, 0, 1e-9, 1e9, 1.0001]))
        else:
            parent[path[-1]] = data.draw(trees)
    _refused_cleanly(scenario_from_json, _json(d), "f.json")


@FUZZ
@given(st.binary(max_size=300))
def test_arbitrary_bytes_as_scenarios(data):
    _refused_cleanly(scenario_from_json, data, "f.json")


CALIBRATION_KEYS = ["xi", "camera_matrix", "K", "D", "distortion_coefficients", "image_size", "camera_model",
                    "intrinsics", "distortion_model", "distortion_coeffs", "resolution", "cam0", "rows", "cols",
                    "data"]  # fmt: skip
calibration_trees = st.recursive(
    leaves,
    lambda kids: st.one_of(
        st.lists(kids, max_size=9), st.dictionaries(st.sampled_from(CALIBRATION_KEYS), kids, max_size=6)
    ),
    max_leaves=25,
)


@FUZZ
@given(calibration_trees)
def test_arbitrary_trees_as_calibrations(tree):
    if isinstance(tree, dict):
        _refused_cleanly(UnifiedCamera.from_calibration, tree)


KALIBR = {"camera_model": "omni", "intrinsics": [0.8, 300, 300, 400, 400], "distortion_model": "radtan",
          "distortion_coeffs": [-0.05, 0.01, 0.0002, -0.0001], "resolution": [800, 800]}  # fmt: skip


@FUZZ
@given(st.data())
def test_mutated_calibration_files(data):
    d = copy.deepcopy(KALIBR)
    path = data.draw(st.sampled_from(_paths(d)[1:]))
    parent = d
    for k in path[:-1]:
        parent = parent[k]
    parent[path[-1]] = data.draw(calibration_trees)
    text = data.draw(st.sampled_from(["json", "yaml-ish"]))
    content = _json(d) if text == "json" else _json(d).replace('"', "")
    with tempfile.TemporaryDirectory() as folder:
        f = Path(folder) / "cam.yaml"
        f.write_text(content)
        _refused_cleanly(lambda: UnifiedCamera.from_calibration(read_calibration(str(f))))


@FUZZ
@given(st.binary(max_size=300))
def test_arbitrary_bytes_as_calibration_files(data):
    with tempfile.TemporaryDirectory() as folder:
        f = Path(folder) / "cam.yaml"
        f.write_bytes(data + SECRET.encode())
        _refused_cleanly(lambda: UnifiedCamera.from_calibration(read_calibration(str(f))))


UR5E = (robots_dir() / "ur5e.urdf").read_text()
LINKS = ["base_link", "shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link",
         "wrist_3_link", "tool0", SECRET]  # fmt: skip


@settings(max_examples=50, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_mutated_urdfs(data):
    """The UR5e with links re-parented, attributes replaced by junk (the secret too), elements cut."""
    text = UR5E
    for _ in range(data.draw(st.integers(1, 3))):
        kind = data.draw(st.sampled_from(["parent", "child", "type", "value", "cut"]))
        if kind in ("parent", "child"):
            old = data.draw(st.sampled_from(LINKS[:-1]))
            new = data.draw(st.sampled_from(LINKS))
            text = text.replace(f'<{kind} link="{old}"/>', f'<{kind} link="{new}"/>', 1)
        elif kind == "type":
            text = text.replace('type="revolute"', f'type="{data.draw(st.sampled_from(["fixed", "ball", SECRET]))}"', 1)
        elif kind == "value":
            junk = data.draw(st.sampled_from([SECRET, "nan", "inf", "1e400", "", "0 0 0", "1 2"]))
            attr = data.draw(st.sampled_from(["xyz", "rpy", "lower", "upper", "velocity", "name"]))
            at = text.find(f'{attr}="', data.draw(st.integers(0, len(text) - 1)))
            if at >= 0:
                end = text.index('"', at + len(attr) + 2)
                text = text[: at + len(attr) + 2] + junk + text[end:]
        else:
            start = data.draw(st.integers(0, len(text) - 1))
            text = text[:start] + text[start + data.draw(st.integers(1, 200)) :]
    with tempfile.TemporaryDirectory() as folder:
        f = Path(folder) / "arm.urdf"
        f.write_text(text)
        _refused_cleanly(load_robot, f)


@settings(max_examples=50, deadline=None, derandomize=True)
@given(st.binary(max_size=200))
def test_arbitrary_bytes_as_urdfs(data):
    with tempfile.TemporaryDirectory() as folder:
        f = Path(folder) / "arm.urdf"
        f.write_bytes(b"<robot>" + data + SECRET.encode())
        _refused_cleanly(load_robot, f)
