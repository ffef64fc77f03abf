"""URDF loading: built-in names, validation and the one-line ScenarioError messages."""

from __future__ import annotations

import math

import numpy as np
import pytest

from paraservo_viz.errors import ScenarioError
from paraservo_viz.robot import Arm, builtin_robots, load_robot, resolve_urdf, robots_dir

TWO_LINKS = """<?xml version="1.0"?>
<robot name="two">
  <link name="base"/><link name="tip"/>
  <joint name="j" type="{type}"><parent link="base"/><child link="tip"/><axis xyz="{axis}"/>
    <limit lower="{lower}" upper="{upper}" velocity="{velocity}" effort="1"/></joint>
</robot>
"""


def write(tmp_path, text, name="robot.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def two_links(tmp_path, type="revolute", axis="0 0 1", lower="-1", upper="1", velocity="1"):
    return write(tmp_path, TWO_LINKS.format(type=type, axis=axis, lower=lower, upper=upper, velocity=velocity))


def test_builtin_robots_are_found_from_the_package_location():
    assert robots_dir() is not None and (robots_dir() / "ur5e.urdf").is_file()
    assert {"ur5e", "panda"} <= set(builtin_robots())
    assert resolve_urdf("ur5e") == robots_dir() / "ur5e.urdf"


def test_ur5e_joints_limits_and_default_end_effector():
    robot = load_robot("ur5e")
    assert robot.end_effector == "tool0" and robot.base_link == "base_link"
    assert robot.joint_names == (
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    )
    np.testing.assert_allclose(robot.upper, [2 * math.pi, 2 * math.pi, math.pi, 2 * math.pi, 2 * math.pi, 2 * math.pi])
    np.testing.assert_allclose(robot.lower, -robot.upper)
    np.testing.assert_allclose(robot.max_velocity, math.pi)
    assert load_robot("panda").n_joints == 7


def test_a_urdf_with_package_meshes_loads_for_kinematics_only(tmp_path):
    """Mesh files are not opened (package:// paths that do not resolve here are fine)."""
    text = TWO_LINKS.format(type="revolute", axis="0 0 1", lower="-1", upper="1", velocity="1").replace(
        '<link name="tip"/>',
        '<link name="tip"><visual><geometry><mesh filename="package://nowhere/meshes/tip.dae"/></geometry>'
        "</visual></link>",
    )
    assert load_robot(write(tmp_path, text), "tip").n_joints == 1


BAD = [
    # (what, text or None for the builtin name, end_effector, expected words)
    ("no such robot", "no_such_robot", None, "robot.urdf: a string of 13 characters: neither a built-in robot"),
    ("not xml", "<robot><link", None, "robot.urdf: robot.urdf: not valid XML (line 1)"),
    ("not a robot", "<html/>", None, "robot.urdf: robot.urdf: not a URDF (the root element is not <robot>)"),
    ("two roots", '<robot name="x"><link name="a"/><link name="b"/></robot>', None, "needs exactly one root link"),
    (
        "unknown link",
        '<robot name="x"><link name="a"/><joint name="j" type="fixed"><parent link="a"/><child link="zz"/>'
        "</joint></robot>",
        None,
        "<joint> 1: its child link is not defined",
    ),
    ("floating", "floating", "tip", "<joint> 1 is not of a supported type (only revolute, continuous"),
    ("unknown type", ("spherical", "0 0 1", "-1", "1", "1"), "tip", "<joint> 1 is not of a supported type"),
    ("nan limit", ("revolute", "0 0 1", "nan", "1", "1"), "tip", "<joint> 1: limit lower = nan must be finite"),
    ("inverted", ("revolute", "0 0 1", "1", "-1", "1"), "tip", "<joint> 1: lower limit 1.0 is above upper limit -1.0"),
    ("negative velocity", ("revolute", "0 0 1", "-1", "1", "-2"), "tip", "velocity limit -2.0 is negative"),
    ("zero axis", ("revolute", "0 0 0", "-1", "1", "1"), "tip", "<joint> 1: axis is zero"),
    ("nan axis", ("revolute", "0 nan 1", "-1", "1", "1"), "tip", "<joint> 1: axis is not finite"),
    ("short axis", ("revolute", "0 1", "-1", "1", "1"), "tip", "<joint> 1: axis xyz has 2 numbers, not 3"),
    ("word axis", ("revolute", "0 0 up", "-1", "1", "1"), "tip", "<joint> 1: axis xyz is not 3 numbers"),
    ("prismatic axis", ("prismatic", "0 0 2", "-1", "1", "1"), "tip", "a prismatic axis must be a unit vector"),
    ("missing link", ("revolute", "0 0 1", "-1", "1", "1"), "tool", "a string of 4 characters is not a link of"),
]


@pytest.mark.parametrize("what, text, ee, words", BAD, ids=[b[0] for b in BAD])
def test_bad_urdf_gives_one_line(tmp_path, what, text, ee, words):
    if what == "no such robot":
        arg = text
    elif what == "floating":
        arg = write(tmp_path, TWO_LINKS.format(type="floating", axis="0 0 1", lower="-1", upper="1", velocity="1"))
    elif isinstance(text, tuple):
        arg = two_links(tmp_path, *text)
    else:
        arg = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_robot(arg, ee)
    msg = str(info.value)
    assert words in msg
    assert "\n" not in msg


ORIGINS = [
    # (where the origin is, xyz, rpy, expected words)
    ("joint", "0 0 inf", "0 0 0", "<joint> 1: origin is not finite"),
    ("joint", "0 0 0", "0 nan 0", "<joint> 1: origin is not finite"),
    ("visual", "1e400 0 0", "0 0 0", "<link> 2: a visual origin is not finite"),
    ("collision", "0 0 0", "0 0 -inf", "<link> 2: a collision origin is not finite"),
    ("inertial", "nan 0 0", "0 0 0", "<link> 2: an inertial origin is not finite"),
    # not three numbers: said before yourdfpy reads it (it raised IndexError / ValueError)
    ("joint", "0 0 0", "nan", "<joint> 1: origin rpy has 1 number, not 3"),
    ("visual", "1 2", "0 0 0", "<link> 2: a visual: origin xyz has 2 numbers, not 3"),
    ("collision", "0 0 0", "0 0 0 0", "<link> 2: a collision: origin rpy has 4 numbers, not 3"),
    ("inertial", "0 0 zero", "0 0 0", "<link> 2: an inertial: origin xyz is not 3 numbers"),
]


@pytest.mark.parametrize("where, xyz, rpy, words", ORIGINS, ids=[f"{o[0]}-{o[1]}-{o[2]}" for o in ORIGINS])
def test_a_non_finite_origin_anywhere_is_refused_in_one_line_without_a_warning(tmp_path, where, xyz, rpy, words):
    """Off the chain too (the 3D view draws every link): a NaN or infinite xyz / rpy is refused,
    and numpy's warnings of the matrices yourdfpy composes from it (naming trimesh's file) are not
    shown."""
    import warnings

    origin = f'<origin xyz="{xyz}" rpy="{rpy}"/>'
    text = TWO_LINKS.format(type="revolute", axis="0 0 1", lower="-1", upper="1", velocity="1")
    if where == "joint":
        text = text.replace('<parent link="base"/>', origin + '<parent link="base"/>')
    else:
        part = {
            "visual": f"<visual>{origin}<geometry><box size='1 1 1'/></geometry></visual>",
            "collision": f"<collision>{origin}<geometry><box size='1 1 1'/></geometry></collision>",
            "inertial": f"<inertial>{origin}<mass value='1'/>"
            "<inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/></inertial>",
        }[where]
        text = text.replace('<link name="tip"/>', f'<link name="tip">{part}</link>')
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ScenarioError) as info:
            load_robot(write(tmp_path, text), "tip")
    assert words in str(info.value) and "\n" not in str(info.value), str(info.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ScenarioError, match=r"^robot.urdf: .*missing.urdf: no such URDF file \(built-in robots: panda"):
        load_robot(str(tmp_path / "missing.urdf"))


@pytest.mark.parametrize(
    "urdf",
    ["sk-live-SECRET", "a" * 5000, "x/" + "b" * 5000 + ".urdf", "nul\0name"],
    ids=["name", "long", "path", "nul"],
)
def test_a_robot_name_that_names_nothing_is_described_not_repeated(urdf):
    """A name (or a value too long to be a path, where a file system test would fail with "File name
    too long") is described: the message repeats nothing of the scenario file's text."""
    with pytest.raises(ScenarioError) as info:
        load_robot(urdf)
    msg = str(info.value)
    assert msg.startswith(f"robot.urdf: a string of {len(urdf)} characters: neither a built-in robot"), msg
    assert "SECRET" not in msg and "aaaa" not in msg and "bbbb" not in msg and "\n" not in msg


@pytest.mark.parametrize(
    "q0, words",
    [
        ([0.0] * 5, "robot.q0: has 5 values, ur5e.urdf has 6 actuated joints (shoulder_pan_joint, "),
        ([[0.0] * 6], "robot.q0: has shape (1, 6), ur5e.urdf has 6 actuated joints"),
        ([0, 0, 3.5, 0, 0, 0], "robot.q0[2]: 3.5 is beyond elbow_joint's upper limit 3.14159"),
        ([0, 0, -3.5, 0, 0, 0], "robot.q0[2]: -3.5 is beyond elbow_joint's lower limit -3.14159"),
        ([0, float("nan"), 0, 0, 0, 0], "robot.q0[1]: must be a finite number, got nan"),
        (["a", 0, 0, 0, 0, 0], "robot.q0: must be a list of 6 numbers, got an array of 6 items, item 0 is a string"),
    ],
)
def test_bad_q0_gives_one_line(q0, words):
    robot = load_robot("ur5e")
    with pytest.raises(ScenarioError) as info:
        robot.check_q(q0)
    assert words in str(info.value)


def test_q0_limits_can_be_switched_off_and_poses_are_checked():
    arm = Arm.load("ur5e", position_limits=False)
    assert arm.check_q([0, 0, 3.5, 0, 0, 0])[2] == 3.5
    with pytest.raises(ScenarioError, match=r"^robot.eMc: must be 6 finite numbers"):
        Arm.load("ur5e", eMc=[0, 0, 0.1, 0, 0])
    with pytest.raises(ScenarioError, match=r"^robot.base_pose: must be 6 finite numbers"):
        Arm.load("ur5e", base_pose=[0, 0, 0, 0, 0, float("inf")])
