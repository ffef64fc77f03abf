import contextlib
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from child_signals import IGNORING_SIGINT, signal_state
from cli_run import run_cli
from full_disk import FullDisk

from paraservo_viz.export import read_table

ROOT = Path(__file__).resolve().parents[1]


def cli(*args, cwd=ROOT):
    """The command in this process (cli_run: what it does); the Ctrl-C tests start a process (_start)."""
    return run_cli(*args, cwd=cwd)


def test_simulate_json_summary(tmp_path):
    out = tmp_path / "run.csv"
    r = cli("simulate", "--noise", "0", "--json", "--out", str(out))
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["translation_error_m"] < 1e-6 and summary["rotation_error_rad"] < 1e-6
    assert summary["stop_reason"].startswith("converged")
    table = read_table(out)
    assert len(table["t"]) == summary["steps"]
    assert "re-orthogonalised" in r.stderr  # the paper's rounded line 3 is reported


def test_simulate_options_are_applied(tmp_path):
    r = cli(
        "simulate",
        "--scenario",
        str(ROOT / "assets" / "paper_scenario.json"),
        "--mode",
        "desired",
        "--gain",
        "2",
        "--dt",
        "0.01",
        "--steps",
        "30",
        "--json",
        "--seed",
        "3",
    )
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["steps"] == 30 and s["time_s"] == pytest.approx(0.3)
    assert s["stop_reason"] == "reached 30 steps"


def test_human_summary():
    r = cli("simulate", "--steps", "5")
    assert r.returncode == 0
    assert "translation error" in r.stdout and "rotation error" in r.stdout


@pytest.mark.parametrize(
    "args, words",
    [
        (["simulate", "--gain", "-1"], "--gain"),
        (["simulate", "--gain", "nan"], "--gain"),
        (["simulate", "--mode", "foo"], "invalid choice"),
        (["simulate", "--dt", "0"], "--dt"),
        (["simulate", "--noise", "-2"], "--noise"),
        (["simulate", "--steps", "0"], "--steps"),
        (["simulate", "--scenario", "/nonexistent.json"], "cannot read"),
        (["simulate", "--out", "x.txt"], "unknown extension"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, words):
    r = cli(*args)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if not ln.startswith("note:")]
    assert len(lines) == 1 and words in lines[0], r.stderr
    assert "Traceback" not in r.stderr


def test_bad_scenario_file(tmp_path):
    f = tmp_path / "bad.json"
    f.write_text('{"version": 1, "camera": {"p": -1}}')
    r = cli("simulate", "--scenario", str(f))
    assert r.returncode == 2
    assert r.stderr.strip() == f"error: {f}: camera.p: must be a finite number > 0, got -1.0"


def test_compare_prints_both_cameras():
    r = cli("compare", "--noise", "0", "--json", "--fov", "100")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["omni"]["converged"] and d["perspective"]["converged"]
    r = cli("compare", "--noise", "0", "--json", "--fov", "60")
    d = json.loads(r.stdout)
    assert d["omni"]["converged"] and not d["perspective"]["converged"]
    assert "field of view" in d["perspective"]["stop_reason"]
    r = cli("compare", "--noise", "0", "--steps", "50")
    assert r.returncode == 0 and "perspective" in r.stdout and "omni" in r.stdout


def test_basin_writes_csv_and_png(tmp_path):
    import csv

    import cv2

    out = tmp_path / "b"
    args = (
        "basin",
        "--samples",
        "10",
        "--max-translation",
        "0.2",
        "--max-rotation",
        "0.5",
        "--camera",
        "both",
        "--bins",
        "3",
        "--steps",
        "2500",
        "--out",
        str(out),
        "--json",
        "--seed",
        "4",
    )
    r = cli(*args)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d["success_rate"]) == {"omni / current", "perspective / current"}
    rows = list(csv.DictReader(open(out / "basin_samples.csv")))
    assert len(rows) == 20
    omni = [r for r in rows if r["camera"] == "omni"]
    assert abs(sum(int(r["success"]) for r in omni) / 10 - d["success_rate"]["omni / current"]) < 1e-12
    for name in ("basin_heatmap.png", "basin_rates.png"):
        img = cv2.imread(str(out / name))
        assert img is not None and img.shape[0] > 100
    assert "runs" in r.stderr  # the progress bar
    # seeded: the same command gives the same table
    r2 = cli(*args)
    assert json.loads(r2.stdout) == d


@pytest.mark.parametrize(
    "args, words",
    [
        (["basin", "--samples", "0"], "samples"),
        (["basin", "--max-rotation", "5"], "max-rotation"),
        (["compare", "--fov", "500"], "fov"),
        (["simulate", "--mode", "all"], "argument --mode: invalid choice: 'all'"),
    ],
)
def test_bad_batch_options(args, words):
    r = cli(*args)
    assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr


# ---- issue 11: outputs checked first and written atomically, bounded runs, honest messages -------


def _no_files(folder):
    return sorted(p.name for p in Path(folder).iterdir())


def _one_error_line(r):
    lines = [ln for ln in r.stderr.splitlines() if not ln.startswith("note:")]
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    assert "Traceback" not in r.stderr
    return lines[0]


@pytest.mark.parametrize(
    "target, words",
    [
        ("missing/run.csv", "does not exist"),
        ("adir.csv", "is a folder"),
        ("afile/run.csv", "is not a folder"),
        ("/proc/x.csv", "cannot write"),
        ("", "empty"),
        ("run.txt", "unknown extension"),
    ],
)
def test_simulate_out_is_checked_before_the_run(tmp_path, target, words):
    (tmp_path / "adir.csv").mkdir()
    (tmp_path / "afile").write_text("x")
    before = _no_files(tmp_path)
    r = cli("simulate", "--steps", "3000", "--out", target, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    line = _one_error_line(r)
    assert "--out" in line and words in line, line
    assert r.stdout == "" and "step " not in r.stderr  # refused before running
    assert _no_files(tmp_path) == before  # nothing half-written, no temp file


@pytest.mark.parametrize("ext", ["csv", "json", "npz"])
def test_full_disk_exits_2_and_leaves_nothing(tmp_path, monkeypatch, capsys, ext):
    from paraservo_viz.cli import main

    FullDisk(monkeypatch, tmp_path)
    code = main(["simulate", "--noise", "0", "--steps", "200", "--out", str(tmp_path / f"run.{ext}")])
    err = [ln for ln in capsys.readouterr().err.splitlines() if not ln.startswith("note:")]
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("error: --out") and "No space left on device" in err[0]
    assert _no_files(tmp_path) == []


def test_a_sweep_whose_first_manifest_cannot_be_written_leaves_no_folder(tmp_path, monkeypatch, capsys):
    """A full disk at the sweep's manifest: one line naming --out, and the folders it made (here
    two levels) are gone again."""
    from paraservo_viz.cli import main

    FullDisk(monkeypatch, tmp_path, room=100)
    code = main(["sweep", "--samples", "4", "--steps", "1", "--out", str(tmp_path / "a" / "s")])
    err = [ln for ln in capsys.readouterr().err.splitlines() if not ln.startswith("note:")]
    assert code == 2 and len(err) == 1 and err[0].startswith("error: --out ") and "No space left" in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_basin_out_checked_first_and_no_folder_on_bad_options(tmp_path):
    r = cli("basin", "--samples", "0", "--out", str(tmp_path / "b"))
    assert r.returncode == 2 and not (tmp_path / "b").exists()
    (tmp_path / "f").write_text("x")
    r = cli("basin", "--samples", "5", "--out", str(tmp_path / "f" / "b"))
    assert r.returncode == 2 and "--out" in _one_error_line(r) and "runs" not in r.stderr
    r = cli("basin", "--samples", "5", "--out", "/proc/basin")
    assert r.returncode == 2 and "--out" in _one_error_line(r) and "runs" not in r.stderr


def test_json_summary_is_json_without_inf_or_nan(monkeypatch, capsys):
    """A run of 0 steps (here stopped before its first step) has no final |e| nor cond(L): the
    summary says null, and is JSON (no Infinity/NaN tokens)."""
    import paraservo_viz.sim as sim
    from paraservo_viz.cli import main

    real = sim.simulate
    monkeypatch.setattr(sim, "simulate", lambda sc, **kw: real(sc, **{**kw, "should_stop": lambda: True}))
    assert main(["simulate", "--json"]) == 0

    def refuse(token):
        raise AssertionError(f"{token} is not JSON")

    s = json.loads(capsys.readouterr().out, parse_constant=refuse)
    assert s["steps"] == 0 and s["stop_reason"] == "interrupted at step 0"
    assert s["final_error_norm"] is None and s["max_cond"] is None


def test_diverging_run_stops_with_few_warning_lines():
    r = cli("simulate", "--dt", "1", "--gain", "1000", "--noise", "0", "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["stop_reason"].startswith("diverging"), s["stop_reason"]
    assert s["steps"] < 500
    warnings = [ln for ln in r.stderr.splitlines() if ln.startswith("warning:")]
    assert len(warnings) <= 12, r.stderr


@pytest.mark.parametrize(
    "args, words",
    [
        (["basin", "--noise", "1"], "--noise"),
        (["basin", "--features", "image"], "--features image"),
        (["render", "--gain", "2"], "--gain"),
        (["render", "--mode", "mean"], "--mode"),
        (["render", "--dt", "0.01"], "--dt"),
        (["render", "--steps", "10"], "--steps"),
        (["render", "--noise", "2"], "--noise"),
        (["render", "--out", "x.gif"], "unknown extension"),
        (["simulate", "--out", ""], "empty"),
    ],
)
def test_ignored_options_are_refused(tmp_path, args, words):
    r = cli(*args, "--samples", "5", cwd=tmp_path) if args[0] == "basin" else cli(*args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    line = _one_error_line(r)
    assert words in line, line
    assert _no_files(tmp_path) == []


def test_render_writes_jpeg_for_jpg(tmp_path):
    r = cli("render", "--out", str(tmp_path / "x.jpg"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "x.jpg").read_bytes()[:3] == b"\xff\xd8\xff"
    r = cli("render", "--trajectory", "--steps", "20", "--gain", "1", "--out", str(tmp_path / "x.png"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "x.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    "args, option",
    [
        (["simulate", "--noise", "99"], "--noise"),
        (["simulate", "--gain", "-1"], "--gain"),
        (["simulate", "--gain", "nan"], "--gain"),
        (["simulate", "--dt", "0"], "--dt"),
        (["simulate", "--seed", "-1"], "--seed"),
        (["simulate", "--steps", "99999999999"], "--steps"),
        (["compare", "--fov", "500"], "--fov"),
        (["basin", "--fov", "500", "--samples", "5"], "--fov"),
        (["basin", "--samples", "0"], "--samples"),
        (["basin", "--max-rotation", "5"], "--max-rotation"),
    ],
)
def test_errors_name_the_option_typed(tmp_path, args, option):
    r = cli(*args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    line = _one_error_line(r)
    assert line.startswith(f"error: {option}") or f": argument {option}: " in line, line  # a NaN: argparse's
    assert r.stdout == "" and "runs" not in r.stderr  # before any run


def _start(args, cwd, stderr=subprocess.PIPE):
    # PYTHONFAULTHANDLER: a process that does not end after its Ctrl-C is sent SIGABRT by
    # _interrupt and prints every thread's stack, so that the failure says where it hung
    # (a session of its own: a child that hangs is ended with its workers, which hold its pipes)
    env = {**os.environ, "PYTHONFAULTHANDLER": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "paraservo_viz", *args],
        stdout=subprocess.PIPE,
        stderr=stderr,
        cwd=cwd,
        env=env,
        start_new_session=True,
    )


def _read_until(fd, marker: bytes, timeout=60.0) -> bytes:
    """What the process wrote on ``fd`` up to ``marker`` (the run is then under way)."""
    import select

    got, deadline = b"", time.monotonic() + timeout
    while marker not in got and time.monotonic() < deadline:
        if select.select([fd], [], [], 0.5)[0]:
            data = os.read(fd, 65536)
            if not data:
                break
            got += data
    assert marker in got, got
    return got


def _interrupt(p, seen=b""):
    """Ctrl-C ``p``; its (stdout, stderr). A child that does not end with exit 130 fails the test
    with its stance towards SIGINT just before (child_signals.signal_state)."""
    state = signal_state(p.pid)
    p.send_signal(signal.SIGINT)
    try:
        stdout, stderr = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGABRT)  # the faulthandler's stacks of every thread
        try:
            p.wait(timeout=30)
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, signal.SIGKILL)  # its workers too, which hold its pipes
        stdout, stderr = p.communicate(timeout=30)
        pytest.fail(f"not ended 60 s after its Ctrl-C ({state}); its threads:\n" + (stderr or b"").decode()[-6000:])
    text = (seen + (stderr or b"")).decode()
    assert p.returncode == 130, f"exit {p.returncode} after its Ctrl-C ({state}):\n{text[-3000:]}"
    return stdout.decode(), text


def test_ctrl_c_writes_the_steps_done_marked_interrupted(tmp_path):
    out = tmp_path / "f.csv"
    p = _start(["simulate", "--steps", "5000000", "--out", str(out)], tmp_path)
    seen = _read_until(p.stderr.fileno(), b"note:")  # the scenario is loaded: the run starts
    time.sleep(2.0)
    stdout, stderr = _interrupt(p, seen)
    assert p.returncode == 130, stderr
    assert stderr.splitlines()[-1] == "interrupted", stderr
    assert "Traceback" not in stderr
    assert sorted(os.listdir(tmp_path)) == ["f.csv", "f.csv.meta.json"]  # complete and marked, no temp file
    meta = json.loads((tmp_path / "f.csv.meta.json").read_text())
    assert meta["stop_reason"].startswith("interrupted at step")
    table = read_table(out)
    assert len(table["t"]) == meta["summary"]["steps"] > 100
    assert "interrupted at step" in stdout


def test_a_command_started_with_sigint_ignored_keeps_it(tmp_path):
    """One rule for every command (POSIX, and Python's own): a process started with SIGINT ignored
    (a background job of a non-interactive shell) keeps ignoring it; SIGTERM still ends it."""
    run = ["-m", "paraservo_viz", "simulate", "--steps", "5000000", "--out", str(tmp_path / "f.csv")]
    p = subprocess.Popen(
        [sys.executable, "-c", IGNORING_SIGINT, *run], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=tmp_path
    )
    try:
        _read_until(p.stderr.fileno(), b"note:")  # the scenario is loaded: the run (and its handler) starts
        time.sleep(0.5)
        assert "SigIgn yes" in signal_state(p.pid)
        p.send_signal(signal.SIGINT)
        with pytest.raises(subprocess.TimeoutExpired):
            p.wait(timeout=1.5)
        assert "SigIgn yes" in signal_state(p.pid)
    finally:
        p.terminate()
        p.wait(timeout=60)
    assert p.returncode == -signal.SIGTERM
    assert not (tmp_path / "f.csv").exists()


def test_ctrl_c_on_a_terminal_ends_the_progress_line_first(tmp_path):
    import pty

    master, slave = pty.openpty()
    p = _start(["simulate", "--steps", "5000000"], tmp_path, stderr=slave)
    os.close(slave)
    seen = _read_until(master, b"\rstep ")  # the progress line is on screen
    state = signal_state(p.pid)
    p.send_signal(signal.SIGINT)
    p.communicate(timeout=60)
    text = seen
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:
            break
        if not data:
            break
        text += data
    os.close(master)
    assert p.returncode == 130, (state, text)
    lines = [ln.strip("\r") for ln in text.decode().split("\n")]
    assert "interrupted" in lines, repr(text[-300:])


def test_ctrl_c_in_basin_leaves_no_folder(tmp_path):
    p = _start(["basin", "--samples", "200000", "--out", str(tmp_path / "b")], tmp_path)
    seen = _read_until(p.stderr.fileno(), b"note:")
    time.sleep(1.5)
    _, stderr = _interrupt(p, seen)
    assert p.returncode == 130, stderr
    assert stderr.splitlines()[-1] == "interrupted", stderr
    assert os.listdir(tmp_path) == []


def test_ctrl_c_in_plot_writes_no_figure(tmp_path):
    """Only simulate keeps the steps done: plot of a run cut short wrote its figure, exit 0, silent."""
    p = _start(["plot", "paper", "--steps", "5000000", "--out", str(tmp_path / "p.png")], tmp_path)
    seen = _read_until(p.stderr.fileno(), b"note:")
    time.sleep(1.5)
    stdout, stderr = _interrupt(p, seen)
    assert p.returncode == 130, stderr
    assert stderr.splitlines()[-1] == "interrupted" and "wrote" not in stdout, (stdout, stderr)
    assert os.listdir(tmp_path) == []


def test_compare_judges_success_by_the_final_pose():
    r = cli("compare", "--json", "--steps", "3000")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["omni"]["success"] is True  # 1 px noise: |e| never reaches 1e-9, the pose is within 1 mm, 0.1 deg
    assert d["omni"]["translation_error_m"] < 1e-3
    assert d["tolerance"] == {"translation_m": 1e-3, "rotation_rad": pytest.approx(math.radians(0.1))}
    r = cli("compare", "--steps", "3000", "--noise", "0")  # the text report (noise-free: 10x cheaper steps)
    assert "translation error [m]" in r.stdout and "rotation error [deg]" in r.stdout
    assert "reached r_d (1 mm, 0.1 deg)" in r.stdout


def test_basin_files_carry_units_and_settings(tmp_path):
    import csv

    out = tmp_path / "b"
    r = cli("basin", "--samples", "6", "--bins", "2", "--steps", "300", "--seed", "2", "--fov", "90", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert sorted(os.listdir(out)) == sorted(
        ["basin.meta.json", "basin_samples.csv", "basin_rates.csv"]
        + [f"basin_{name}.{ext}" for name in ("heatmap", "rates") for ext in ("png", "pdf")]
    )
    meta = json.loads((out / "basin.meta.json").read_text())
    cfg = meta["config"]
    assert cfg["seed"] == 2 and cfg["fov_deg"] == 90 and cfg["steps"] == 300
    assert cfg["max_translation_m"] == 0.3 and cfg["max_rotation_rad"] == 0.6 and cfg["samples"] == 6
    assert meta["scenario"]["name"] == "paper" and "package_version" in meta
    assert meta["units"]["basin_samples.csv"]["translation_m"] == "m"
    rates = list(csv.DictReader(open(out / "basin_rates.csv")))
    assert {"bin_centre_m", "bin_centre_rad"} <= set(rates[0])
    for row in rates:
        assert (row["bin_centre_m"] == "") != (row["bin_centre_rad"] == ""), row


def test_unstable_gain_is_named_before_the_run(tmp_path):
    """lambda dt >= 2: one warning line at load, before the run (not repeated after it); the run
    itself stops when the camera flies off; sweep names each such gain of its grid."""
    r = cli("simulate", "--noise", "0", "--gain", "120")
    assert r.returncode == 0, r.stderr
    lines = [x for x in r.stderr.splitlines() if "lambda dt" in x]
    assert lines == [
        "warning: lambda dt = 2.4 (gain 120 1/s, dt 0.02 s) >= 2: the sampled loop cannot converge "
        "(near the target e_(k+1) = (1 - lambda dt) e_k and |1 - lambda dt| >= 1): lower the gain or dt"
    ]
    assert "Traceback" not in r.stderr and "diverging (the camera flew" in r.stdout
    r = cli(
        "sweep",
        "--gain",
        "0.5,120,0.7",
        "--samples",
        "4",
        "--steps",
        "20",
        "--workers",
        "1",
        "--out",
        str(tmp_path / "s"),
    )
    assert r.returncode == 0, r.stderr
    assert [x for x in r.stderr.splitlines() if "lambda dt" in x] == lines
    quiet = cli("simulate", "--noise", "0", "--steps", "5")
    assert quiet.returncode == 0 and "lambda dt" not in quiet.stderr


def test_settle_option_ends_noisy_runs_at_their_floor(tmp_path):
    r = cli("simulate", "--settle", "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["stop_reason"].startswith("settled (mean |e|") and summary["steps"] < 2000
    assert summary["translation_error_m"] < 1e-3
    r = cli(
        "sweep",
        "--settle",
        "--noise",
        "1",
        "--samples",
        "8",
        "--steps",
        "3000",
        "--workers",
        "1",
        "--out",
        str(tmp_path / "s"),
    )
    assert r.returncode == 0, r.stderr
    import csv

    with open(tmp_path / "s" / "sweep_runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 8 and {r["status"] for r in rows} == {"settled"}
    assert max(int(r["steps"]) for r in rows) < 3000


@pytest.mark.parametrize("command", ["basin", "sweep"])
def test_batched_commands_refuse_an_arm_before_any_work(tmp_path, command):
    robot = ROOT / "assets" / "robot_scenario.json"
    out = tmp_path / "out"
    r = cli(command, "--scenario", str(robot), "--samples", "4", "--out", str(out))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.splitlines()[-1] == (
        f"error: --scenario {robot}: robot: batched runs (basin, sweep) move a free camera: an arm's joints, "
        "limits and reach are not batched; run it with simulate, or remove the scenario's robot key"
    )
    assert not out.exists()


def test_an_interrupted_command_ends_the_processes_it_left():
    """A pool interrupted while it started a worker has not registered it: the Ctrl-C path ends
    every child process itself (Python's exit would join it forever)."""
    import multiprocessing

    from paraservo_viz.cli.common import stop_children

    child = multiprocessing.get_context("spawn").Process(target=time.sleep, args=(120,))
    child.start()
    t0 = time.monotonic()
    stop_children(timeout_s=5.0)
    assert not child.is_alive() and time.monotonic() - t0 < 5.0
    assert child.exitcode is not None and child.exitcode < 0  # ended by a signal, not by its end


def _interrupt_while_importing(argv, cwd, module):
    """Start ``python -X importtime ARGV`` and Ctrl-C it as soon as ``module`` has been imported
    (its import-time line on stderr), i.e. while the rest of the start-up imports go on; (exit
    status, stderr without the import-time lines)."""
    p = subprocess.Popen(
        [sys.executable, "-X", "importtime", *argv],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        cwd=cwd,
        start_new_session=True,
    )
    seen = _read_until(p.stderr.fileno(), f" {module}\n".encode())  # "|   numpy", indented as nested
    p.send_signal(signal.SIGINT)
    _, rest = p.communicate(timeout=60)
    text = (seen + rest).decode()
    return p.returncode, [ln for ln in text.splitlines() if not ln.startswith("import time:")]


@pytest.mark.parametrize("module", ["numpy", "paraservo_viz.control"])
def test_ctrl_c_while_the_command_line_loads_is_one_line_not_a_traceback(tmp_path, module):
    """A Ctrl-C while the package's modules were being imported (the first tenths of a second)
    printed a Python traceback ending in KeyboardInterrupt: now exit 130, "interrupted", nothing
    written."""
    code, lines = _interrupt_while_importing(
        ["-m", "paraservo_viz", "simulate", "--steps", "5000000", "--out", "f.csv"], tmp_path, module
    )
    assert code == 130 and lines == ["interrupted"], (code, lines)
    assert os.listdir(tmp_path) == []


def test_ctrl_c_while_the_app_loads_is_one_line_not_a_traceback(tmp_path):
    app = Path(__file__).resolve().parents[1] / "app.py"
    code, lines = _interrupt_while_importing([str(app), "--port", "0"], tmp_path, "numpy")
    assert code == 130 and lines == ["interrupted"], (code, lines)
