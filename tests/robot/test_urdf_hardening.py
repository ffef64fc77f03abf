"""URDFs checked before any kinematics (issue 19): the joint graph (one root, no cycle, every link
reached, an actuated joint between base and end effector), a hardened XML parse (no DTD, no
entity expansion, no network) and no parser chatter on stderr."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from paraservo_viz.errors import ScenarioError
from paraservo_viz.robot import load_robot, robots_dir

UR5E = (robots_dir() / "ur5e.urdf").read_text()
FIRST_JOINT = '<joint name="shoulder_pan_joint" type="revolute">\n    <parent link="base_link"/>'


def _write(tmp_path: Path, text: str, name: str = "arm.urdf") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _refused(path: Path, end_effector: str | None = None) -> str:
    with pytest.raises(ScenarioError) as info:
        load_robot(path, end_effector)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


def test_the_cyclic_ur5e_is_refused_at_once(tmp_path):
    """base_link's child joint re-parented to tool0: base_link is the only root (so the old
    one-root check passed) and the other 7 links form a cycle, which the walk from the end effector
    to the base followed forever (appending joints: the 25 MB/s of the issue)."""
    assert FIRST_JOINT in UR5E
    path = _write(tmp_path, UR5E.replace(FIRST_JOINT, FIRST_JOINT.replace("base_link", "tool0")))
    msg = _refused(path)
    assert msg == "robot.urdf: arm.urdf: 7 link(s) not reached from the root, <link> 2 first: the joints form a cycle"


LINKS = '<link name="a"/><link name="b"/><link name="c"/>'
J = '<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/><axis xyz="0 0 1"/>' \
    '<limit lower="-1" upper="1" velocity="1" effort="1"/></joint>'  # fmt: skip


@pytest.mark.parametrize(
    "body, ee, words",
    [
        (LINKS + J.format(n="j1", t="revolute", p="a", c="b") + J.format(n="j2", t="revolute", p="b", c="a"), None,
         "2 link(s) not reached from the root, <link> 1 first: the joints form a cycle"),
        (LINKS + J.format(n="j1", t="revolute", p="b", c="c") + J.format(n="j2", t="revolute", p="c", c="b"), None,
         "2 link(s) not reached from the root, <link> 2 first: the joints form a cycle"),
        (LINKS + J.format(n="j1", t="revolute", p="a", c="b") + J.format(n="j2", t="revolute", p="c", c="b"), None,
         "<link> 2 has two parent joints: not a tree"),
        (LINKS + J.format(n="j1", t="fixed", p="a", c="b") + J.format(n="j2", t="fixed", p="b", c="c"), None,
         "every joint is fixed: nothing can move the camera"),
        (LINKS + J.format(n="j1", t="revolute", p="a", c="b") + J.format(n="j2", t="fixed", p="a", c="c"), "c",
         "every joint between the base and the end effector is fixed"),
        (LINKS + J.format(n="j1", t="revolute", p="a", c="b") + J.format(n="j2", t="revolute", p="b", c="c"), "a",
         "the end effector is the base link"),
        (LINKS + J.format(n="j1", t="revolute", p="a", c="b") + J.format(n="j1", t="revolute", p="b", c="c"), None,
         "<joint> 2 has the name of <joint> 1 (joint names must be unique)"),
        (LINKS + '<link name="b"/>' + J.format(n="j1", t="revolute", p="a", c="b"), None,
         "<link> 4 has the name of <link> 2 (link names must be unique)"),
    ],
    ids=["two-link cycle", "cycle off the root", "two parents", "all fixed", "fixed path", "ee is base", "same joint",
         "same link"],
)  # fmt: skip
def test_bad_joint_graphs_give_one_line(tmp_path, body, ee, words):
    msg = _refused(_write(tmp_path, f'<robot name="r">{body}</robot>'), ee)
    assert words in msg, msg


def test_the_built_in_end_effector_equal_to_the_base_is_refused():
    with pytest.raises(ScenarioError, match="^robot.end_effector: ur5e.urdf: the end effector is the base link"):
        load_robot("ur5e", "base_link")


BILLION_LAUGHS = (
    '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">'
    + "".join(f'<!ENTITY {chr(98 + k)} "{("&" + chr(97 + k) + ";") * 10}">' for k in range(8))
    + ']><robot name="&i;"><link name="&i;"/></robot>'
)


@pytest.mark.parametrize(
    "text",
    [
        BILLION_LAUGHS,
        '<?xml version="1.0"?><!DOCTYPE r SYSTEM "http://example.invalid/x.dtd"><robot name="r"><link name="a"/>'
        "</robot>",
        '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot name="&x;"><link name="a"/>'
        "</robot>",
        '<!DOCTYPE robot><robot name="r"><link name="a"/></robot>',
    ],
    ids=["billion laughs", "external DTD", "external entity", "plain doctype"],
)
def test_doctypes_and_entities_are_refused_unexpanded(tmp_path, text):
    msg = _refused(_write(tmp_path, text))
    assert msg == "robot.urdf: arm.urdf: has a DOCTYPE (DTD or entities): not allowed in a URDF"


def test_no_parser_chatter_reaches_stderr(tmp_path):
    """The refusals above, a malformed URDF and a good load, in a fresh process: stderr holds only
    what the program prints (nothing here: the errors are caught), no lxml / yourdfpy log line."""
    files = {
        "laughs.urdf": BILLION_LAUGHS,
        "ext.urdf": '<!DOCTYPE r SYSTEM "file:///nonexistent.dtd"><robot name="r"><link name="a"/></robot>',
        "bad.urdf": '<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent/>'
        '<child link="b"/></joint></robot>',
        "broken.urdf": "<robot><link",
    }
    for name, text in files.items():
        _write(tmp_path, text, name)
    code = (
        "import sys\nfrom paraservo_viz.robot import load_robot, load_with_meshes\nfrom paraservo_viz.errors import "
        "ScenarioError\n"
        f"for name in {sorted(files)!r}:\n"
        "    try:\n"
        f"        load_robot({str(tmp_path)!r} + '/' + name)\n"
        "    except ScenarioError as exc:\n"
        "        print(exc)\n"
        "load_robot('ur5e'); load_with_meshes(load_robot('ur5e').path)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert len(r.stdout.splitlines()) == len(files), r.stdout
