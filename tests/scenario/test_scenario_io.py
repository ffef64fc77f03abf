import copy
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from bad_inputs import ASSET, BAD, base, set_key

from paraservo_viz import Scenario, ScenarioError, simulate
from paraservo_viz.scenario.scenario_file import load_scenario, save_scenario, scenario_from_dict, scenario_from_json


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
        (b'{"version": 2, "name": "tr', "malformed JSON at line 1 column 24: Unterminated string"),  # not "... at"
        (b'{"version": "1"}', "must be a format version this program reads (1, 2), got a string of 1 character"),
        (b"\x89PNG\r\n\x1a\n\x00\x00garbage\xff", "not UTF-8"),
        (b"[1, 2, 3]", "must be a JSON object"),
        (b'{"version": 1, "version": 1}', "appears twice"),
        (b" " * (2 << 20), "byte limit"),
    ],
)
def test_bad_files(text, words):
    with pytest.raises(ScenarioError, match=re.escape(words)):
        scenario_from_json(text, source="f.json")


def test_oversize_and_missing_file(tmp_path):
    big = tmp_path / "big.json"
    big.write_bytes(b" " * (2 << 20))
    with pytest.raises(ScenarioError, match="over the 1 MiB limit of a scenario file"):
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


# ---- issue 11: bounded reads, BOM, escaped names, number ranges, 1000 lines ---------------------
def _cli(*args, timeout=60):
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-m", "paraservo_viz", *args], capture_output=True, text=True, timeout=timeout
    )


def _load_in_thread(path, seconds=20.0):
    """load_scenario(path) in a daemon thread: (finished, exception) -- a blocked read never hangs the tests."""
    import threading

    box = {}

    def run():
        try:
            load_scenario(path)
        except Exception as exc:  # noqa: BLE001 - the test looks at it
            box["exc"] = exc

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(seconds)
    return not t.is_alive(), box.get("exc")


@pytest.mark.parametrize(
    "path, kind", [("/dev/zero", "a character device"), ("/dev/urandom", "a character device"), ("dir", "a directory")]
)
def test_devices_and_directories_are_refused_unread(path, kind, tmp_path):
    p = tmp_path if path == "dir" else Path(path)
    if not p.exists():
        pytest.skip(f"no {path} here")
    done, exc = _load_in_thread(p)
    assert done and isinstance(exc, ScenarioError), exc
    assert str(exc) == f"{p}: is {kind}, not a scenario file"


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    done, exc = _load_in_thread(fifo)
    assert done, "load_scenario blocked on a FIFO"
    assert isinstance(exc, ScenarioError) and str(exc) == f"{fifo}: is a FIFO (named pipe), not a scenario file"


@pytest.mark.parametrize("what", ["/dev/zero", "/dev/urandom", "fifo", "dir"])
def test_non_regular_files_through_the_cli(what, tmp_path):
    if what == "fifo":
        target = tmp_path / "pipe.json"
        os.mkfifo(target)
    elif what == "dir":
        target = tmp_path
    else:
        target = Path(what)
    r = _cli("simulate", "--scenario", str(target), "--steps", "1", timeout=60)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {target}: is a") and "not a scenario file" in lines[0]


def test_a_file_growing_past_the_limit_is_read_only_up_to_it(tmp_path, monkeypatch):
    """A file over the limit by its size is refused unread; one that grows after the size check
    is read to at most the limit + 1 byte (the size comes from what is read)."""
    import os as os_module

    import paraservo_viz.inputs as inputs

    f = tmp_path / "s.json"
    f.write_text(ASSET.read_text())
    monkeypatch.setitem(inputs.LIMITS, "scenario", (100, "a scenario file"))
    reads = []
    real_open = open

    def spy_open(*args, **kwargs):
        h = real_open(*args, **kwargs)
        real_read = h.read
        h.read = lambda size=-1: reads.append(size) or real_read(size)
        return h

    monkeypatch.setattr("builtins.open", spy_open)
    with pytest.raises(ScenarioError, match="over the 100 byte limit"):
        load_scenario(f)
    assert reads == []
    real_stat = os_module.stat

    class Small:  # the size seen before the file grew
        def __init__(self, st):
            self.st_mode, self.st_size = st.st_mode, 10

    monkeypatch.setattr(inputs.os, "stat", lambda p, *a, **k: Small(real_stat(p, *a, **k)))
    with pytest.raises(ScenarioError, match="over the 100 byte limit"):
        load_scenario(f)
    assert reads == [101]


def test_a_utf8_bom_is_accepted(tmp_path):
    f = tmp_path / "bom.json"
    f.write_bytes(b"\xef\xbb\xbf" + ASSET.read_bytes())
    assert load_scenario(f).name == "paper"
    assert scenario_from_json("\ufeff" + ASSET.read_text()).name == "paper"
    r = _cli("simulate", "--scenario", str(f), "--steps", "2", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["steps"] == 2, r.stderr


@pytest.mark.parametrize("name", ["bad\nname.json", "esc\x1b[31mred.json", "tab\tand\rcr.json"])
def test_file_names_with_control_characters_give_one_escaped_line(name, tmp_path):
    f = tmp_path / name
    f.write_text("{not json")
    escaped = str(f).encode("unicode_escape").decode("ascii")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(f)
    assert str(exc.value).startswith(f"{escaped}: malformed JSON") and str(exc.value).isprintable()
    r = _cli("simulate", "--scenario", str(f))
    assert r.returncode == 2
    assert r.stderr.endswith("\n") and r.stderr.count("\n") == 1 and "\x1b" not in r.stderr and "\r" not in r.stderr
    assert r.stderr.startswith(f"error: {escaped}: malformed JSON at line 1"), r.stderr
    # and a missing file of such a name too
    r = _cli("simulate", "--scenario", str(tmp_path / ("gone" + name)))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "cannot read" in r.stderr


def test_a_name_with_escapes_never_reaches_the_terminal():
    d = base()
    d["name"] = "x\x1b]0;pwned\x07"
    with pytest.raises(ScenarioError, match=r"^f.json: name: contains the control character \\x1b \(at 1\)$"):
        scenario_from_json(json.dumps(d), source="f.json")
    d["name"] = "Szenario für Linien, 線"  # printable Unicode is fine
    assert scenario_from_dict(d).name == d["name"]


def test_an_integer_too_long_for_python_is_refused_with_its_key():
    """Python's int parser refuses over 4300 digits (a ValueError that is not a JSONDecodeError)."""
    text = ASSET.read_text().replace('"p": 0.025', '"p": ' + "9" * 5000)
    with pytest.raises(ScenarioError, match=r"^f.json: camera.p: a 5000-digit integer is too large"):
        scenario_from_json(text, source="f.json")


def _numeric_paths(d, path=()):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _numeric_paths(v, path + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from _numeric_paths(v, path + (i,))
    elif isinstance(d, (int, float)) and not isinstance(d, bool):
        yield path


def _hostile_cases():
    d = base()
    d["control"]["max_linear_speed"] = 0.5
    d["control"]["max_angular_speed"] = 0.5
    return d, list(_numeric_paths(d))


@pytest.mark.parametrize("value", [10**399, 10**300, 1e308, -1e308, 1e-320, -1e-320, 1e-300, 0])
def test_every_numeric_key_with_a_hostile_value(value):
    """Every number of the file set to a hostile value: refused with that key (one short line), or a
    scenario whose run neither fails nor warns from numpy nor "converges" before moving."""
    import warnings

    d0, paths = _hostile_cases()
    assert len(paths) > 40
    for path in paths:
        d = copy.deepcopy(d0)
        set_key(d, path, value)
        key = ".".join(str(k) for k in path)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # an overflow or invalid warning from numpy is a failure
            try:
                sc = scenario_from_json(json.dumps(d), source="f.json")
            except ScenarioError as exc:
                msg = str(exc)
                assert msg.isprintable() and len(msg) < 300, (key, msg)
                continue
            tr = simulate(sc.replace(noise_px=0.0), steps=20)
            assert np.isfinite(tr.error_norm).all(), key
            assert not (tr.stop_reason.startswith("converged") and len(tr) <= 2), (key, tr.stop_reason)


def _distinct_lines(count, rng):
    u = rng.normal(size=(count, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    P = rng.uniform([-1.0, -1.0, -0.5], [1.0, 1.0, 0.5], size=(count, 3))
    return [{"n": n.tolist(), "u": v.tolist()} for n, v in zip(np.cross(P, u), u)]


def test_1000_distinct_lines_load():
    from paraservo_viz.scenario.scenario import MAX_LINES

    d = base()
    d["lines"] = _distinct_lines(MAX_LINES, np.random.default_rng(8))
    sc = scenario_from_dict(d)
    assert len(sc.lines) == MAX_LINES == 1000
    d["lines"].append(d["lines"][0])
    with pytest.raises(ScenarioError, match=r"^lines: at most 1000 lines, got 1001$"):
        scenario_from_dict(d)


@pytest.mark.parametrize(
    "dup_of, target, flip",
    [(250, 700, False), (250, 700, True), (0, 999, True), (998, 999, False), (10, 11, False)],
)
def test_duplicates_among_1000_lines_name_the_first_pair(dup_of, target, flip):
    d = base()
    d["lines"] = _distinct_lines(1000, np.random.default_rng(9))
    sign = -1.0 if flip else 1.0
    src = d["lines"][dup_of]
    d["lines"][target] = {k: [sign * x * (1 + 1e-7) for x in v] for k, v in src.items()}  # within allclose
    d["lines"][950] = d["lines"][900]  # a later pair is not the one reported
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict(d)
    first = min((target, dup_of), (950, 900))
    assert str(exc.value) == f"lines[{first[0]}]: is the same line as lines[{first[1]}]"


def test_vectorised_duplicate_check_finds_the_pairs_of_the_pairwise_loop():
    from paraservo_viz.core.lines import Lines
    from paraservo_viz.scenario.scenario import _DUPLICATE_ROWS

    rng = np.random.default_rng(10)
    base_lines = _distinct_lines(40, rng)
    n = np.array([ln["n"] for ln in base_lines])
    u = np.array([ln["u"] for ln in base_lines])
    for trial in range(30):
        N = int(rng.integers(3, 3 * _DUPLICATE_ROWS))
        idx = rng.integers(0, 40, size=N)
        sign = rng.choice([-1.0, 1.0], size=(N, 1))
        jitter = 1.0 + rng.choice([0.0, 1e-7, 1e-3], size=(N, 1))
        nn, uu = n[idx] * sign * jitter, u[idx] * sign
        want = None
        for i in range(N):
            for j in range(i):
                for s in (1.0, -1.0):
                    if np.allclose(uu[i], s * uu[j], atol=1e-9) and np.allclose(nn[i], s * nn[j], atol=1e-9):
                        want = want or f"lines[{i}]: is the same line as lines[{j}]"
            if want:
                break
        try:
            Scenario(lines=Lines(n=nn, u=uu))
            got = None
        except ScenarioError as exc:
            got = str(exc)
        assert got == want, trial
