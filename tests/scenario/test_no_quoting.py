"""Nothing read is ever quoted back (issue 19): a file named by a scenario (calibration, URDF) or a
string value is described ("a string of N characters"), never shown, through the library and the CLI."""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from bad_inputs import base

from paraservo_viz.errors import ParaservoError
from paraservo_viz.inputs import describe
from paraservo_viz.scenario.scenario_file import load_scenario

SECRET = "sk-live-123456789SECRET"


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "paraservo_viz", *args], capture_output=True, text=True, timeout=60)


def _v2(camera=None, **top):
    d = copy.deepcopy(base())
    d["version"] = 2
    if camera is not None:
        d["camera"] = camera
    d.update(top)
    return d


def _refused(
    tmp_path: Path, scenario: dict, secret: str = SECRET, folder: Path | None = None, cli: bool = False
) -> str:
    """The scenario written to a file is refused by the library (and the CLI if ``cli``: exit 2,
    one line) without ``secret`` in the message; the library's message."""
    folder = folder or tmp_path
    folder.mkdir(parents=True, exist_ok=True)
    f = folder / "s.json"
    f.write_text(json.dumps(scenario))
    with pytest.raises(ParaservoError) as info:
        load_scenario(f)
    msg = str(info.value)
    assert secret not in msg and "\n" not in msg, msg
    if not cli:
        return msg
    r = _cli("simulate", "--scenario", str(f), "--steps", "1")
    assert r.returncode == 2 and secret not in r.stderr and secret not in r.stdout, r.stderr
    assert len(r.stderr.splitlines()) == 1, r.stderr
    return msg


def test_a_server_file_as_calibration_is_not_quoted(tmp_path):
    msg = _refused(tmp_path, _v2({"calibration": "/etc/passwd"}), secret="root:", cli=True)
    assert "camera.calibration: /etc/passwd: must hold a mapping (YAML or JSON keys), got a string of " in msg, msg


def test_a_relative_path_out_of_the_folder_is_not_quoted(tmp_path):
    folder = tmp_path / "a" / "b" / "c"
    rel = os.path.relpath("/etc/passwd", folder)
    assert rel.startswith("../../..")
    _refused(tmp_path, _v2({"calibration": rel}), secret="root:", folder=folder, cli=True)


@pytest.mark.parametrize(
    "content",
    [f"API_KEY={SECRET}", f"xi: {SECRET}", f"xi: 0.8\ncamera_matrix: {SECRET}", f"camera_model: {SECRET}\n",
     f"{SECRET}: [", f'{{"xi": "{SECRET}"}}', f"camera_model: omni\nintrinsics: [{SECRET}]",
     f"camera_model: omni\nintrinsics: [0.8, 300, 300, 400, 400]\ndistortion_model: {SECRET}"],
)  # fmt: skip
def test_calibration_contents_are_not_quoted(tmp_path, content):
    (tmp_path / "cam.yaml").write_text(content)
    _refused(tmp_path, _v2({"calibration": "cam.yaml"}), cli=content.startswith("API_KEY"))


def test_a_string_xi_is_described(tmp_path):
    (tmp_path / "cam.yaml").write_text("xi: hunter2-SECRET\ncamera_matrix: [[300, 0, 400], [0, 300, 400], [0, 0, 1]]\n")
    msg = _refused(tmp_path, _v2({"calibration": "cam.yaml"}), secret="hunter2", cli=True)
    assert "camera.calibration.xi" in msg and "a string of 14 characters" in msg, msg


@pytest.mark.parametrize(
    "change",
    [
        {"version": SECRET},
        {"camera": {"model": SECRET}},
        {"camera": {"model": "unified", "xi": SECRET}},
        {"camera": {"model": "unified", "xi": 0.8, "distortion": [SECRET, 0, 0, 0]}},
        {"camera": {"model": "unified", "xi": 0.8, "feature_set": SECRET}},
        {"camera": {"model": "unified", "xi": 0.8, "image_size": SECRET}},
        {"camera": {"calibration": 12}},
        {"camera": SECRET},
        {"lines": SECRET},
        {"lines": [SECRET, SECRET, SECRET]},
        {"features": SECRET},
        {"control": {"interaction": SECRET}},
        {"control": {"gain": SECRET}},
        {"noise": {"seed": SECRET}},
        {"stop": {"settle": SECRET}},
        {"desired_pose": SECRET},
        {"robot": {"urdf": "ur5e", "q0": [0] * 6, "end_effector": SECRET}},
        {"robot": {"urdf": "ur5e", "q0": SECRET}},
        {"robot": {"urdf": "ur5e", "q0": [SECRET] * 6}},
        {"robot": {"urdf": "ur5e", "q0": [0] * 6, "eMc": SECRET}},
        {"robot": {"urdf": "ur5e", "q0": [0] * 6, "limits": SECRET}},
        {"robot": {"urdf": f"example-robot-data:{SECRET}", "q0": [0] * 6}},
    ],
    ids=lambda c: ".".join(c),
)
def test_string_values_are_described_not_quoted(tmp_path, change):
    d = _v2(**change)
    if "robot" in change:
        d.pop("initial_pose")
    _refused(tmp_path, d)


@pytest.mark.parametrize(
    "text",
    [
        f"API_KEY={SECRET}",
        f"<html><p>{SECRET}</p></html>",
        f'<robot name="{SECRET}"><link name="{SECRET}"/><link name="b"/></robot>',
        f'<robot name="r"><link name="a"/><joint name="{SECRET}" type="fixed"><parent link="a"/>'
        f'<child link="{SECRET}x"/></joint></robot>',
        f'<robot name="r"><link name="a"/><link name="{SECRET}"/><joint name="{SECRET}j" type="ball">'
        f'<parent link="a"/><child link="{SECRET}"/></joint></robot>',
        f'<?xml version="1.0"?><!DOCTYPE r [<!ENTITY s "{SECRET}">]><robot name="&s;"><link name="&s;"/></robot>',
    ],
)
def test_urdf_contents_are_not_quoted(tmp_path, text):
    (tmp_path / "arm.urdf").write_text(text)
    d = _v2(robot={"urdf": "arm.urdf", "q0": [0.0]})
    d.pop("initial_pose")
    _refused(tmp_path, d)


@pytest.mark.parametrize(
    "value, text",
    [
        ("abc", "a string of 3 characters"),
        (1.5, "1.5"),
        (10**50, "a 51-digit integer"),
        ([1, 2.5], "[1, 2.5]"),
        ([SECRET], f"an array of 1 item, item 0 is a string of {len(SECRET)} characters"),
        ([0.1, 0.1, True, 0, 0, 0], "an array of 6 items, item 2 is true"),  # a pose with a boolean: named
        ([[1.0], 2.0], "an array of 2 items, item 0 is an array"),
        ({"k": SECRET}, "an object of 1 key"),
        (None, "null"),
        (True, "true"),
    ],
)
def test_describe_prints_numbers_never_strings(value, text):
    assert describe(value) == text
