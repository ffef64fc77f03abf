import json
import subprocess
import sys
from pathlib import Path

import pytest

from paraservo_viz.export import read_table

ROOT = Path(__file__).resolve().parents[1]


def cli(*args, cwd=ROOT):
    return subprocess.run(
        [sys.executable, "-m", "paraservo_viz", *args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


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
    assert s["steps"] == 30 and s["time"] == pytest.approx(0.3)
    assert s["stop_reason"] == "reached 30 steps"


def test_human_summary():
    r = cli("simulate", "--steps", "5")
    assert r.returncode == 0
    assert "translation error" in r.stdout and "rotation error" in r.stdout


@pytest.mark.parametrize(
    "args, words",
    [
        (["simulate", "--gain", "-1"], "control.gain"),
        (["simulate", "--gain", "nan"], "control.gain"),
        (["simulate", "--mode", "foo"], "invalid choice"),
        (["simulate", "--dt", "0"], "control.dt"),
        (["simulate", "--noise", "-2"], "noise.pixels"),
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
        "40",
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
    assert set(d["success_rate"]) == {"omni/current", "perspective/current"}
    rows = list(csv.DictReader(open(out / "basin_samples.csv")))
    assert len(rows) == 80
    omni = [r for r in rows if r["camera"] == "omni"]
    assert abs(sum(int(r["success"]) for r in omni) / 40 - d["success_rate"]["omni/current"]) < 1e-12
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
        (["simulate", "--mode", "all"], "only for the basin"),
    ],
)
def test_bad_batch_options(args, words):
    r = cli(*args)
    assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr
