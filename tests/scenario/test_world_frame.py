"""The world frame is a free choice: any rigid change of it (lines and both poses moved together)
leaves every run the same (issue 19: a segment through the world origin was refused as a line
through the mirror focus, from its world-frame moment n = 0)."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from bad_inputs import base

from paraservo_viz import simulate
from paraservo_viz.core.lines import transform_lines
from paraservo_viz.core.se3 import inverse, matrix_to_pose, pose_to_matrix
from paraservo_viz.errors import ScenarioError
from paraservo_viz.scenario.scenario_file import scenario_from_dict

#: A segment through the world origin, seen ~1 m from the camera (the issue's case).
THROUGH_ORIGIN = {"points": [[0, -1, 0], [0, 1, 0]]}


def _scenario(lines: list[dict], initial: list[float], steps: int = 4000) -> dict:
    d = copy.deepcopy(base())
    d["noise"]["pixels"] = 0.0
    d["lines"] = lines
    d["initial_pose"] = initial
    d["stop"] = {"tolerance": 1e-9, "max_steps": steps}
    return d


def _moved(d: dict, wMw2: np.ndarray) -> dict:
    """The same scene in the world frame w2 (``P_w = wMw2 P_w2``): lines and both poses moved."""
    w2Mw = inverse(wMw2)
    out = copy.deepcopy(d)
    lines = []
    for line in d["lines"]:
        if "points" in line:
            P = np.asarray(line["points"], float)
            lines.append({"points": (P @ w2Mw[:3, :3].T + w2Mw[:3, 3]).tolist()})
        else:
            n, u = transform_lines(w2Mw, [line["n"]], [line["u"]])
            lines.append({"n": n[0].tolist(), "u": u[0].tolist()})
    out["lines"] = lines
    for key in ("initial_pose", "desired_pose"):
        out[key] = matrix_to_pose(pose_to_matrix(d[key]) @ wMw2).tolist()  # cMw2 = cMw wMw2
    return out


def test_a_segment_through_the_world_origin_is_a_valid_line():
    d = _scenario([THROUGH_ORIGIN, *base()["lines"][1:]], [0.2, 0, 1, 0, 0, 0])
    tr = simulate(scenario_from_dict(d))
    assert tr.stop_reason.startswith("converged"), tr.stop_reason


def test_a_line_through_the_focus_at_a_pose_is_still_refused():
    d = _scenario([{"points": [[-0.2, 0, -1], [-0.2, 1, -1]]}, *base()["lines"][1:]], [0.2, 0, 1, 0, 0, 0])
    with pytest.raises(ScenarioError, match=r"initial_pose or lines\[0\]: line 1: passes through the mirror focus"):
        scenario_from_dict(d)


def _transforms() -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    out = [pose_to_matrix([0.0, 1.0, 0.0, 0, 0, 0]), pose_to_matrix([0.3, -0.2, 0.5, 0.2, -0.4, 1.0])]
    for _ in range(2):
        tu = rng.normal(size=3)
        tu *= rng.uniform(0.1, 3.0) / np.linalg.norm(tu)
        out.append(pose_to_matrix([*rng.uniform(-2.0, 2.0, 3), *tu]))
    return out


@pytest.mark.parametrize("lines", ["paper", "through origin"])
@pytest.mark.parametrize("k", range(4))
def test_a_rigid_change_of_world_frame_leaves_the_run_identical(lines, k):
    paper = base()["lines"]
    d = _scenario(paper if lines == "paper" else [THROUGH_ORIGIN, *paper[1:]], [0.2, 0, 1, 0, 0, 0], steps=300)
    wMw2 = _transforms()[k]
    a = simulate(scenario_from_dict(d))
    b = simulate(scenario_from_dict(_moved(d, wMw2)))
    assert b.stop_reason == a.stop_reason
    assert len(a.t) == len(b.t)
    np.testing.assert_allclose(b.s, a.s, atol=1e-9, rtol=0)
    np.testing.assert_allclose(b.error_norm, a.error_norm, atol=1e-9, rtol=0)
    np.testing.assert_allclose(b.twist, a.twist, atol=1e-9, rtol=0)
    assert abs(_pose_error(a, d) - _pose_error(b, _moved(d, wMw2))) < 1e-9


def _pose_error(tr, d: dict) -> float:
    """|(t, theta u)| of the final pose against the desired one, in the camera frame (cMo cdMo^-1)."""
    return float(
        np.linalg.norm(matrix_to_pose(pose_to_matrix(tr.final_pose) @ inverse(pose_to_matrix(d["desired_pose"]))))
    )
