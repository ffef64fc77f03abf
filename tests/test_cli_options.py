"""The run options' ranges are the scenario's (one table): each refusal of simulate, render,
compare and plot gives the reason the scenario gives for that key, named by the option, before
any run and with nothing written."""

from __future__ import annotations

import pytest

from paraservo_viz import Scenario
from paraservo_viz.cli import main
from paraservo_viz.control import ControlLaw
from paraservo_viz.errors import ScenarioError
from paraservo_viz.scenario.scenario import MAX_NOISE_PX, MAX_STEPS

#: option, value typed, the scenario built with that value (which must refuse it)
CASES = [
    ("--noise", "99", lambda: Scenario.paper().replace(noise_px=99.0)),
    ("--noise", "-1", lambda: Scenario.paper().replace(noise_px=-1.0)),
    ("--noise", str(MAX_NOISE_PX * 1.01), lambda: Scenario.paper().replace(noise_px=MAX_NOISE_PX * 1.01)),
    ("--steps", "0", lambda: Scenario.paper().replace(max_steps=0)),
    ("--steps", str(MAX_STEPS + 1), lambda: Scenario.paper().replace(max_steps=MAX_STEPS + 1)),
    ("--gain", "-1", lambda: ControlLaw(gain=-1.0)),
    ("--gain", "1e9", lambda: ControlLaw(gain=1e9)),
    ("--dt", "0", lambda: Scenario.paper().replace(dt=0.0)),
    ("--dt", "100", lambda: Scenario.paper().replace(dt=100.0)),
    ("--seed", "-1", lambda: Scenario.paper().replace(seed=-1)),
]
COMMANDS = {
    "simulate": ["simulate", "--out", "run.csv"],
    "render": ["render", "--trajectory", "--out", "omni.png"],
    "compare": ["compare"],
    "plot": ["plot", "paper", "--out", "run.pdf"],
}


def scenario_reason(build) -> str:
    with pytest.raises(ScenarioError) as exc:
        build()
    return exc.value.why


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("option, value, build", CASES, ids=[f"{o}={v}" for o, v, _ in CASES])
def test_an_option_out_of_the_scenarios_range_is_refused_before_any_run(
    tmp_path, monkeypatch, capsys, command, option, value, build
):
    monkeypatch.chdir(tmp_path)
    code = main([*COMMANDS[command], option, value])
    out = capsys.readouterr()
    errors = [ln for ln in out.err.splitlines() if not ln.startswith("note: ")]
    assert code == 2 and errors == [f"error: {option}: {scenario_reason(build)}"], out.err
    assert out.out == "" and list(tmp_path.iterdir()) == []  # no run, nothing written


@pytest.mark.parametrize("args", [["simulate", "--no", "1"], ["simulate", "--nois", "1"], ["basin", "--sampl", "5"]])
def test_an_abbreviated_option_is_refused_not_guessed(tmp_path, monkeypatch, capsys, args):
    """argparse's prefix matching is off: "--no 1" is not silently "--noise 1"."""
    monkeypatch.chdir(tmp_path)
    code = main([*args, "--steps", "1"])
    err = capsys.readouterr().err
    assert code == 2 and err.endswith(f"unrecognized arguments: {' '.join(args[1:])} (see --help)\n"), err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "args, shown",
    [
        (["simulate", "--st\x1b]0;pwned\x07eps", "3"], "unrecognized arguments: --st\\x1b]0;pwned\\x07eps 3"),
        (["simulate", "--st\neps", "3"], "unrecognized arguments: --st\\neps 3"),
        (["plot", "paper", "--what", "err\nors", "--out", "w.png"], "--what err\\nors: each must be one of"),
    ],
    ids=["terminal-escape", "newline", "newline-in-a-value"],
)
def test_control_characters_typed_are_escaped_in_the_one_line(tmp_path, monkeypatch, capsys, args, shown):
    """An option or value typed with a terminal escape (an OSC sequence sets the terminal's title)
    or a newline was echoed raw by argparse's message (or split it over two lines)."""
    monkeypatch.chdir(tmp_path)
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and shown in err, err
    assert "\x1b" not in err and "\x07" not in err


@pytest.mark.parametrize(
    "option, typed, says",
    [
        ("--noise", "1e400", "must be a finite number, got 1e400"),  # not the "inf" it reads as
        ("--gain", "nan", "must be a finite number, got nan"),
        ("--dt", "9" * 400, "must be a finite number, got a 400-character number"),
        ("--noise", "abc", "not a number (a text of 3 characters)"),
        ("--gain", "\uff10.\uff15", "not a number in ASCII digits (a text of 3 characters)"),  # fullwidth 0.5
        ("--seed", "\u0661\u0662", "not an integer in ASCII digits (a text of 2 characters)"),  # Arabic-Indic 12
    ],
)
def test_a_number_option_names_what_was_typed(tmp_path, monkeypatch, capsys, option, typed, says):
    monkeypatch.chdir(tmp_path)
    code = main(["simulate", option, typed])
    err = capsys.readouterr().err
    assert code == 2 and err == f"error: paraservo-viz simulate: argument {option}: {says} (see --help)\n", err
    assert list(tmp_path.iterdir()) == []


BIG = "9" * 400


@pytest.mark.parametrize(
    "args, says",
    [
        (["basin", "--samples", BIG], "argument --samples: must be an integer of at most 40 digits, got a 400-digit"),
        (["basin", "--bins", BIG], "argument --bins: must be an integer of at most 40 digits, got a 400-digit"),
        (["sweep", "--chunk", BIG], "argument --chunk: must be an integer of at most 40 digits"),
        (["sweep", "--workers", "x"], "argument --workers: not an integer (a text of 1 character)"),
        (["sweep", "--gain", "1e400"], "argument --gain: item 1 of 1: must be a finite number, got 1e400"),
        (["sweep", "--gain", BIG], "argument --gain: item 1 of 1: must be a finite number, got a 400-character"),
        (["sweep", "--gain", "1,x"], "argument --gain: item 2 of 2 is not a number [1/s] (a text of 1 character)"),
        (["render", "--pose", f"{BIG},0,1,0,0,0"], "--pose: item 1 of 6: must be a finite number, got a 400-char"),
        (["render", "--pose", "1e400,0,1,0,0,0"], "--pose: item 1 of 6: must be a finite number, got 1e400"),
        (["track", "x", "--calibration", "c", "--lines", "l", "--desired", BIG], "argument --desired: must be an"),
    ],
)
def test_a_huge_or_infinite_number_is_described_not_echoed(tmp_path, monkeypatch, capsys, args, says):
    """Every number option (integers and lists too): 400 digits by their count, 1e400 as typed (not
    the inf it reads as), text by its length; the option named once; nothing written."""
    monkeypatch.chdir(tmp_path)
    code = main([*args, "--out", str(tmp_path / "o.png")])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if not ln.startswith("note:")]
    assert code == 2 and len(lines) == 1 and says in lines[0] and len(lines[0]) < 200, err
    assert lines[0].count(args[1]) == 1 or args[0] == "track", err
    assert list(tmp_path.iterdir()) == []


def test_progress_to_a_file_comes_at_each_tenth_and_at_least_every_30_s(capsys, monkeypatch):
    """Not a terminal: a line at each 10 % of the run, and every LOG_PROGRESS_S within a tenth
    (a 10M-step run printed nothing for an hour between two tenths)."""
    from paraservo_viz.cli import common

    clock = [0.0]
    monkeypatch.setattr(common.time, "perf_counter", lambda: clock[0])
    show = common.progress_printer()
    for t, k in ((0.5, 1000), (2.0, 2000), (10.0, 3000), (2.0 + common.LOG_PROGRESS_S, 4000), (40.0, 10**6 + 1)):
        clock[0] = t
        show(k, 10**7, 0.5)
    common.STATUS.end()
    err = capsys.readouterr().err
    shown = [int(w.split("/")[0]) for w in err.replace("\r", "\n").split("step ")[1:]]
    assert shown == [2000, 4000, 10**6 + 1], err
