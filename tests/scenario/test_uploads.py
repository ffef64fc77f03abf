"""A scenario that does not come from a file of this machine (a browser upload, a side-car's
content: ``upload=True``) names no server file: a calibration or URDF path is refused in one line
naming the key; built-in robots and inline cameras load; the CLI keeps paths relative to the
scenario's folder."""

from __future__ import annotations

import copy
import json
import os

import pytest
from bad_inputs import base

from paraservo_viz.errors import ScenarioError
from paraservo_viz.robot import mesh_path
from paraservo_viz.scenario.scenario_file import load_scenario, scenario_from_json

CALIBRATION = "xi: 0.8\ncamera_matrix: [[300, 0, 400], [0, 300, 400], [0, 0, 1]]\n"


def _v2(**top) -> dict:
    d = copy.deepcopy(base())
    d["version"] = 2
    d.update(top)
    if "robot" in top:
        d.pop("initial_pose")
    return d


@pytest.mark.parametrize(
    "change, where",
    [
        ({"camera": {"calibration": "/etc/passwd"}}, "camera.calibration"),
        ({"camera": {"calibration": "../../../etc/passwd"}}, "camera.calibration"),
        ({"camera": {"calibration": "cam.yaml"}}, "camera.calibration"),
        ({"robot": {"urdf": "/etc/passwd", "q0": [0]}}, "robot.urdf"),
        ({"robot": {"urdf": "arm.urdf", "q0": [0]}}, "robot.urdf"),
        ({"robot": {"urdf": 12, "q0": [0]}}, "robot.urdf"),
    ],
)
def test_an_upload_may_name_no_server_file(tmp_path, monkeypatch, change, where):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "cam.yaml").write_text(CALIBRATION)  # even a readable, valid file beside it
    with pytest.raises(ScenarioError) as info:
        scenario_from_json(json.dumps(_v2(**change)), source="up.json", upload=True)
    msg = str(info.value)
    assert msg.startswith(f"up.json: {where}: an uploaded scenario may name no file on the server"), msg
    assert "\n" not in msg and "root:" not in msg


def test_an_upload_may_use_built_in_robots_and_inline_cameras():
    robot = {"urdf": "ur5e", "q0": [0.0, -1.5, 1.5, -1.5, -1.5, 0.0]}
    sc = scenario_from_json(json.dumps(_v2(robot=robot)), upload=True)
    assert sc.robot is not None and sc.robot.urdf == "ur5e"
    cam = {"model": "unified", "xi": 0.8, "K": [[300, 0, 400], [0, 300, 400], [0, 0, 1]]}
    assert scenario_from_json(json.dumps(_v2(camera=cam)), upload=True).camera.xi == 0.8


def test_the_cli_keeps_paths_relative_to_the_scenario_folder(tmp_path, monkeypatch):
    (tmp_path / "cam.yaml").write_text(CALIBRATION)
    (tmp_path / "s.json").write_text(json.dumps(_v2(camera={"calibration": "cam.yaml"})))
    monkeypatch.chdir(os.path.dirname(tmp_path))  # not the scenario's folder
    assert load_scenario(tmp_path / "s.json").camera.xi == 0.8


def test_an_uploaded_urdf_resolves_no_server_mesh(tmp_path):
    mesh = tmp_path / "pkgs" / "arm_description" / "meshes" / "link.stl"
    mesh.parent.mkdir(parents=True)
    mesh.write_text("solid x\nendsolid x\n")
    urdf = tmp_path / "pkgs" / "arm_description" / "arm.urdf"
    urdf.write_text("<robot/>")
    for name in (f"file://{mesh}", str(mesh), "meshes/link.stl", "package://arm_description/meshes/link.stl"):
        assert mesh_path(name, urdf) == mesh.resolve()  # a file of this machine: found
        assert mesh_path(name, urdf, server_files=False) is None  # an upload: never beside it
