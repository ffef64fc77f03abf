import copy
import json
from pathlib import Path

import numpy as np
import pytest

from paraservo_viz import Scenario, ScenarioError, simulate

ASSET = Path(__file__).resolve().parents[1] / "assets" / "paper_scenario.json"


def base() -> dict:
    return json.loads(ASSET.read_text())


def test_asset_is_the_paper_scenario(paper):
    sc = Scenario.load(ASSET)
    assert np.allclose(sc.lines.n, paper.lines.n) and np.allclose(sc.lines.u, paper.lines.u)
    assert np.allclose(sc.initial_pose, paper.initial_pose) and np.allclose(sc.desired_pose, paper.desired_pose)
    assert np.allclose(sc.camera.K, paper.camera.K) and sc.noise_px == paper.noise_px
    assert len(sc.lines.corrections) == 2


def test_round_trip(paper, tmp_path):
    path = tmp_path / "s.json"
    paper.save(path)
    back = Scenario.load(path)
    assert back.to_dict() == paper.to_dict()
    a = simulate(paper.replace(noise_px=0.0), steps=50)
    b = simulate(back.replace(noise_px=0.0), steps=50)
    assert np.array_equal(a.pose, b.pose)


def test_two_point_lines_and_adaptive_gain():
    d = base()
    d["lines"] = [{"points": [[-1, -1, 0], [-1, 1, 0]]}, {"points": [[0.5, 0, 0.3], [0.5, 1, 0.5]]}, {"points": [[0, 1, -0.2], [1, 1.2, 0]]}]
    d["control"]["gain"] = {"gain_at_zero": 2.0, "gain_at_infinity": 0.3, "slope_at_zero": 10.0}
    sc = Scenario.from_dict(d)
    assert sc.lines.segments.shape == (3, 2, 3)
    assert sc.control.gain_value(0.0) == pytest.approx(2.0)
    assert Scenario.from_dict(sc.to_dict()).to_dict() == sc.to_dict()


def _set(d, path, value):
    *head, last = path
    for k in head:
        d = d[k]
    if value is DELETE:
        del d[last]
    else:
        d[last] = value


DELETE = object()
NAN = float("nan")

# (change, expected key path in the message, expected words)
BAD = [
    ((("version",), 2), "version", "unsupported format version"),
    ((("version",), DELETE), "version", "missing"),
    ((("camera", "p"), 0), "camera.p", "> 0"),
    ((("camera", "p"), -0.1), "camera.p", "> 0"),
    ((("camera", "p"), "big"), "camera.p", "must be a number"),
    ((("camera", "p"), DELETE), "camera.p", "missing"),
    ((("camera", "K"), [[1, 0], [0, 1]]), "camera.K", "3x3"),
    ((("camera", "K"), [[300, 0, 400], [0, 0, 400], [0, 0, 1]]), "camera.K", "singular"),
    ((("camera", "K"), [[300, 0, 400], [3, 300, 400], [0, 0, 1]]), "camera.K", "upper triangular"),
    ((("camera", "image_size"), [0, 800]), "camera.image_size", "16..8192"),
    ((("camera", "image_size"), [100000, 800]), "camera.image_size", "16..8192"),
    ((("camera", "image_size"), "800x800"), "camera.image_size", "integers"),
    ((("camera", "zoom"), 2), "camera.zoom", "unknown key"),
    ((("lines",), []), "lines", "at least 3"),
    ((("lines",), "three"), "lines", "array of lines"),
    ((("lines", 0, "u"), [0, 0, 0]), "lines[0].u", "zero vector"),
    ((("lines", 0, "u"), [0, 2, 0]), "lines[0].u", "unit vector"),
    ((("lines", 0, "u"), [0, NAN, 0]), "lines[0].u", "NaN"),
    ((("lines", 0, "n"), [0, 0, 0]), "lines[0].n", "focus"),
    ((("lines", 0, "n"), [0, 0.5, -1]), "lines[0]", "u.n"),
    ((("lines", 0, "n"), [0, 0]), "lines[0].n", "3 numbers"),
    ((("lines", 0), {"points": [[1, 2, 3], [1, 2, 3]]}), "lines[0].points", "equal"),
    ((("lines", 1), {"n": [0, 0, -1], "u": [0, 1, 0]}), "lines[1]", "same line as lines[0]"),
    ((("lines", 2), {"n": [0, 0, 1], "u": [0, -1, 0]}), "lines[2]", "same line as lines[0]"),
    ((("initial_pose",), [0, 0, 1, 0, 0]), "initial_pose", "6 numbers"),
    ((("initial_pose",), [0, 0, 1, 4.0, 0, 0]), "initial_pose", "exceeds pi"),
    ((("desired_pose",), [0, 0, NAN, 0, 0, 0]), "desired_pose", "NaN"),
    ((("desired_pose",), DELETE), "desired_pose", "missing"),
    ((("control", "gain"), -1), "control.gain", "(0, 1000]"),
    ((("control", "gain"), 1e9), "control.gain", "(0, 1000]"),
    ((("control", "gain"), True), "control.gain", "must be a number"),
    ((("control", "dt"), 0), "control.dt", "(0, 1]"),
    ((("control", "dt"), 100), "control.dt", "(0, 1]"),
    ((("control", "interaction"), "median"), "control.interaction", "current, desired, mean"),
    ((("noise", "pixels"), -1), "noise.pixels", "[0, 50]"),
    ((("noise", "pixels"), 1e6), "noise.pixels", "[0, 50]"),
    ((("noise", "seed"), 1.5), "noise.seed", "integer"),
    ((("stop", "max_steps"), 0), "stop.max_steps", "1.."),
]


@pytest.mark.parametrize("change, where, words", BAD, ids=[f"{'.'.join(map(str, c[0][0]))}={c[0][1]!r}"[:60] for c in BAD])
def test_bad_scenarios(change, where, words):
    d = copy.deepcopy(base())
    _set(d, *change)
    with pytest.raises(ScenarioError) as exc:
        Scenario.from_json(json.dumps(d), source="f.json")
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
        Scenario.from_json(text, source="f.json")


def test_oversize_and_missing_file(tmp_path):
    big = tmp_path / "big.json"
    big.write_bytes(b" " * (2 << 20))
    with pytest.raises(ScenarioError, match="byte limit"):
        Scenario.load(big)
    with pytest.raises(ScenarioError, match="cannot read"):
        Scenario.load(tmp_path / "nope.json")


@pytest.mark.parametrize("change, where, words", BAD, ids=[f"cli-{'.'.join(map(str, c[0][0]))}={c[0][1]!r}"[:60] for c in BAD])
def test_bad_scenarios_through_the_cli(change, where, words, tmp_path, capsys):
    """The same table through ``python -m paraservo_viz simulate``: exit 2, one line, no traceback."""
    from paraservo_viz.cli import main

    d = copy.deepcopy(base())
    _set(d, *change)
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(d))
    assert main(["simulate", "--scenario", str(f), "--steps", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    err = [l for l in err if not l.startswith("note:")]
    assert len(err) == 1 and err[0].startswith(f"error: {f}: {where}:") and words in err[0], err
