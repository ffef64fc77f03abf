"""``package://`` mesh names and the optional example-robot-data arms (issue 15), with a fake package
in tmp_path: no network, no example-robot-data install."""

from __future__ import annotations

import importlib.machinery
import importlib.metadata
import importlib.util
import logging
from pathlib import Path

import pytest
import trimesh

from paraservo_viz.errors import ScenarioError
from paraservo_viz.robot import load_robot, mesh_path, resolve_urdf
from paraservo_viz.robot import urdf as urdf_module

REAL_FINDER = urdf_module.example_robot_data_dir

FAKE_URDF = """<?xml version="1.0"?>
<robot name="fake">
  <link name="base">
    <visual><geometry><mesh filename="package://{pkg}/meshes/link.stl"/></geometry></visual>
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="tip"/><axis xyz="0 0 1"/>
    <origin xyz="0 0 0.3"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
</robot>
"""


def fake_package(root: Path, pkg: str = "fake_description", mesh_pkg: str | None = None) -> Path:
    """root/pkgs/PKG/meshes/link.stl (a 0.1 m box) and a URDF elsewhere naming it by package://."""
    meshes = root / "pkgs" / pkg / "meshes"
    meshes.mkdir(parents=True)
    trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(meshes / "link.stl")
    urdf = root / "elsewhere" / "fake.urdf"
    urdf.parent.mkdir()
    urdf.write_text(FAKE_URDF.format(pkg=mesh_pkg or pkg))
    return urdf


@pytest.fixture(autouse=True)
def no_example_robot_data(monkeypatch):
    """Tests see no installed example-robot-data unless they install a fake one."""
    monkeypatch.setattr(urdf_module, "example_robot_data_dir", lambda: None)
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)


def test_package_uri_resolves_through_ros_package_path(tmp_path, monkeypatch):
    urdf = fake_package(tmp_path)
    name = "package://fake_description/meshes/link.stl"
    assert mesh_path(name, urdf) is None  # no root holds fake_description yet
    monkeypatch.setenv("ROS_PACKAGE_PATH", f"{tmp_path / 'nowhere'}:{tmp_path / 'pkgs'}")
    assert mesh_path(name, urdf) == (tmp_path / "pkgs/fake_description/meshes/link.stl").resolve()
    # a root that is itself the package's folder
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "pkgs" / "fake_description"))
    assert mesh_path(name, urdf) == (tmp_path / "pkgs/fake_description/meshes/link.stl").resolve()


def test_unresolvable_package_or_escape_gives_none(tmp_path, monkeypatch):
    urdf = fake_package(tmp_path)
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "pkgs"))
    assert mesh_path("package://no_such_description/meshes/link.stl", urdf) is None
    assert mesh_path("package://fake_description/meshes/none.stl", urdf) is None
    assert mesh_path("package://fake_description/../../elsewhere/fake.urdf", urdf) is None  # leaves the package
    assert mesh_path("package://", urdf) is None


def test_package_found_in_a_parent_of_the_urdf_and_relative_names(tmp_path):
    urdf = fake_package(tmp_path)
    inside = tmp_path / "pkgs" / "fake_description" / "urdf" / "fake.urdf"
    inside.parent.mkdir()
    inside.write_text(urdf.read_text())
    stl = (tmp_path / "pkgs/fake_description/meshes/link.stl").resolve()
    assert mesh_path("package://fake_description/meshes/link.stl", inside) == stl
    assert mesh_path("../meshes/link.stl", inside) == stl
    assert mesh_path(f"file://{stl}", urdf) == stl


def test_load_robot_reads_the_kinematics_whatever_the_meshes(tmp_path):
    urdf = fake_package(tmp_path)  # package not on any root: meshes are not needed
    robot = load_robot(str(urdf))
    assert robot.joint_names == ("j1",) and robot.end_effector == "tip"


def test_app_loader_loads_the_package_mesh(tmp_path, monkeypatch):
    from paraservo_viz.app.robot_panel import visual_urdf

    urdf = fake_package(tmp_path)
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "pkgs"))
    model = visual_urdf(urdf)
    assert model is not None and model.scene is not None
    meshes = list(model.scene.geometry.values())
    assert len(meshes) == 1
    assert meshes[0].extents == pytest.approx([0.1, 0.1, 0.1])


def test_app_loader_falls_back_with_one_log_line(tmp_path, caplog):
    from paraservo_viz.app.robot_panel import visual_urdf

    urdf = fake_package(tmp_path, mesh_pkg="missing_description")
    with caplog.at_level(logging.WARNING, logger="paraservo_viz.app"):
        assert visual_urdf(urdf) is None
        assert visual_urdf(urdf) is None
    lines = [r.getMessage() for r in caplog.records if r.name == "paraservo_viz.app"]
    assert len(lines) == 1 and "missing_description" in lines[0] and "drawn as before" in lines[0]


def fake_cmeel(tmp_path: Path) -> Path:
    """site-packages/cmeel.prefix/share/example-robot-data/robots with a panda URDF whose mesh is
    named as example-robot-data names them (package://example-robot-data/robots/...)."""
    robots = tmp_path / "site-packages" / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
    desc = robots / "panda_description"
    (desc / "meshes").mkdir(parents=True)
    (desc / "urdf").mkdir()
    trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(desc / "meshes" / "link.stl")
    text = FAKE_URDF.format(pkg="example-robot-data/robots/panda_description")
    (desc / "urdf" / "panda.urdf").write_text(text)
    return robots


def test_example_robot_data_names_resolve_in_the_installed_package(tmp_path, monkeypatch):
    robots = fake_cmeel(tmp_path)
    monkeypatch.setattr(urdf_module, "example_robot_data_dir", lambda: robots)
    path = resolve_urdf("example-robot-data:panda")
    assert path == robots / "panda_description" / "urdf" / "panda.urdf"
    assert load_robot("example-robot-data:panda").joint_names == ("j1",)
    stl = (robots / "panda_description/meshes/link.stl").resolve()
    assert mesh_path("package://example-robot-data/robots/panda_description/meshes/link.stl", path) == stl
    other = tmp_path / "other.urdf"  # not inside the package: found through the share folder
    assert mesh_path("package://example-robot-data/robots/panda_description/meshes/link.stl", other) == stl
    assert mesh_path("package://panda_description/meshes/link.stl", other) == stl
    with pytest.raises(ScenarioError, match="ur_description/urdf/ur5_robot.urdf is missing"):
        resolve_urdf("example-robot-data:ur5")
    with pytest.raises(ScenarioError, match="unknown example-robot-data robot"):
        resolve_urdf("example-robot-data:talos")


def test_example_robot_data_not_installed_is_one_line(tmp_path):
    with pytest.raises(ScenarioError) as err:
        load_robot("example-robot-data:panda")
    text = str(err.value)
    assert "\n" not in text and "robot.urdf" in text
    assert "pip install 'paraservo-viz[robots]'" in text and "example-robot-data:panda" in text


def test_example_robot_data_dir_finds_a_cmeel_install(tmp_path, monkeypatch):
    """The real finder (the fixture patches the module attribute): from the module's ancestors to
    cmeel.prefix/share/example-robot-data/robots, and from the distribution's files."""
    robots = fake_cmeel(tmp_path)
    module = tmp_path / "site-packages/cmeel.prefix/lib/python3.11/site-packages/example_robot_data/__init__.py"
    module.parent.mkdir(parents=True)
    module.write_text("")

    def no_dist(name):
        raise importlib.metadata.PackageNotFoundError(name)

    spec = importlib.machinery.ModuleSpec("example_robot_data", None, origin=str(module))
    monkeypatch.setattr(importlib.metadata, "distribution", no_dist)
    monkeypatch.setattr(importlib.util, "find_spec", lambda name: spec if name == "example_robot_data" else None)
    assert REAL_FINDER() == robots

    class Dist:
        def locate_file(self, rel):
            return tmp_path / "site-packages" / rel

    monkeypatch.setattr(importlib.metadata, "distribution", lambda name: Dist())
    monkeypatch.setattr(importlib.util, "find_spec", lambda name: None)
    assert REAL_FINDER() == robots
    monkeypatch.setattr(importlib.metadata, "distribution", no_dist)
    assert REAL_FINDER() is None or REAL_FINDER().is_dir()  # only sys.prefix/share is left


def test_a_scenario_file_keeps_the_example_robot_data_name(tmp_path, monkeypatch):
    from paraservo_viz.scenario.robot_config import robot_from_json

    robots = fake_cmeel(tmp_path)
    monkeypatch.setattr(urdf_module, "example_robot_data_dir", lambda: robots)
    robot = robot_from_json({"urdf": "example-robot-data:panda", "q0": [0.5]}, base_dir=tmp_path / "scenarios")
    assert robot.arm.robot.path == robots / "panda_description" / "urdf" / "panda.urdf"
    assert robot.to_dict()["urdf"] == "example-robot-data:panda"  # a name, not base_dir/name
