import copy
import json

import numpy as np
import pytest
from bad_inputs import ASSET, BAD, base, set_key

from paraservo_viz import ScenarioError, simulate
from paraservo_viz.sim.scenario_file import load_scenario, save_scenario, scenario_from_dict, scenario_from_json


def test_asset_is_the_paper_scenario(paper):
    sc = load_scenario(ASSET)
    assert np.allclose(sc.lines.n, paper.lines.n) and np.allclose(sc.lines.u, paper.lines.u)
    assert np.allclose(sc.initial_pose, paper.initial_pose) and np.allclose(sc.desired_pose, paper.desired_pose)
    assert np.allclose(sc.camera.K, paper.camera.K) and sc.noise_px == paper.noise_px
    assert len(sc.lines.corrections) == 2


def test_round_trip(paper, tmp_path):
    path = tmp_path / "s.json"
    save_scenario(paper, path)
    back = load_scenario(path)
    assert back.to_dict() == paper.to_dict()
    a = simulate(paper.replace(noise_px=0.0), steps=50)
    b = simulate(back.replace(noise_px=0.0), steps=50)
    assert np.array_equal(a.pose, b.pose)


def test_two_point_lines_and_adaptive_gain():
    d = base()
    d["lines"] = [
        {"points": [[-1, -1, 0], [-1, 1, 0]]},
        {"points": [[0.5, 0, 0.3], [0.5, 1, 0.5]]},
        {"points": [[0, 1, -0.2], [1, 1.2, 0]]},
    ]
    d["control"]["gain"] = {"gain_at_zero": 2.0, "gain_at_infinity": 0.3, "slope_at_zero": 10.0}
    sc = scenario_from_dict(d)
    assert sc.lines.segments.shape == (3, 2, 3)
    assert sc.control.gain_value(0.0) == pytest.approx(2.0)
    assert scenario_from_dict(sc.to_dict()).to_dict() == sc.to_dict()


@pytest.mark.parametrize(
    "change, where, words", BAD, ids=[f"{'.'.join(map(str, c[0][0]))}={c[0][1]!r}"[:60] for c in BAD]
)
def test_bad_scenarios(change, where, words):
    d = copy.deepcopy(base())
    set_key(d, *change)
    with pytest.raises(ScenarioError) as exc:
        scenario_from_json(json.dumps(d), source="f.json")
    msg = str(exc.value)
    assert msg.startswith(f"f.json: {where}:"), msg
    assert words in msg, msg
    assert "\n" not in msg


@pytest.mark.parametrize(
    "text, words",
    [
        (b"{not json", "malformed JSON at line 1"),
        (b"\x89PNG\r\n\x1a\n\x00\x00garbage\xff", "not UTF-8"),
        (b"[1, 2, 3]", "must be a JSON object"),
        (b'{"version": 1, "version": 1}', "appears twice"),
        (b" " * (2 << 20), "byte limit"),
    ],
)
def test_bad_files(text, words):
    with pytest.raises(ScenarioError, match=words):
        scenario_from_json(text, source="f.json")


def test_oversize_and_missing_file(tmp_path):
    big = tmp_path / "big.json"
    big.write_bytes(b" " * (2 << 20))
    with pytest.raises(ScenarioError, match="byte limit"):
        load_scenario(big)
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "nope.json")


@pytest.mark.parametrize(
    "change, where, words", BAD, ids=[f"cli-{'.'.join(map(str, c[0][0]))}={c[0][1]!r}"[:60] for c in BAD]
)
def test_bad_scenarios_through_the_cli(change, where, words, tmp_path, capsys):
    """The same table through ``python -m paraservo_viz simulate``: exit 2, one line, no traceback."""
    from paraservo_viz.cli import main

    d = copy.deepcopy(base())
    set_key(d, *change)
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(d))
    assert main(["simulate", "--scenario", str(f), "--steps", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    err = [ln for ln in err if not ln.startswith("note:")]
    assert len(err) == 1 and err[0].startswith(f"error: {f}: {where}:") and words in err[0], err
