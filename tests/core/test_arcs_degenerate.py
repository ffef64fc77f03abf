"""A line through the camera centre (n = 0 in the camera frame) gets its clear error without a
numpy RuntimeWarning first (issue 19: core/arcs.py divided by |n| = 0)."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
import warnings

import numpy as np
import pytest
from bad_inputs import base

from paraservo_viz.core.arcs import band_visible
from paraservo_viz.errors import ScenarioError
from paraservo_viz.scenario.scenario_file import scenario_from_dict

#: Through the focus at the initial pose [0.2, 0, 1, 0, 0, 0] (the camera centre is (-0.2, 0, -1)).
THROUGH_CENTRE = {"points": [[-0.2, 0, -1], [-0.2, 1, -1]]}


def test_band_visible_of_a_zero_n_is_false_and_silent():
    n = np.array([[0.0, 0.0, 0.0], [0.0, -1.0, 1.0]])
    u = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for lo, hi, seg in ((0.1, 0.9, None), (-0.9, 0.9, None), (-0.5, 0.9, np.array([[-0.5, 0.5], [-0.5, 0.5]]))):
            got = band_visible(n, u, lo, hi, seg)
            alone = band_visible(n[1:], u[1:], lo, hi, None if seg is None else seg[1:])
            assert got[0] == (lo <= 0 <= hi and seg is None) and got[1] == alone[0]


def test_a_line_through_the_centre_is_refused_without_a_warning():
    d = copy.deepcopy(base())
    d["initial_pose"] = [0.2, 0, 1, 0, 0, 0]
    d["lines"][0] = THROUGH_CENTRE
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ScenarioError, match=r"line 1: passes through the mirror focus \(n = 0\)"):
            scenario_from_dict(d)


def test_through_the_cli_stderr_is_the_one_error_line(tmp_path):
    d = copy.deepcopy(base())
    d["initial_pose"] = [0.2, 0, 1, 0, 0, 0]
    d["lines"][0] = THROUGH_CENTRE
    (tmp_path / "s.json").write_text(json.dumps(d))
    r = subprocess.run(
        [sys.executable, "-m", "paraservo_viz", "simulate", "--scenario", str(tmp_path / "s.json")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1 and "Warning" not in r.stderr, r.stderr
