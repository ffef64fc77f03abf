"""The one bounded reader (paraservo_viz/inputs.py) behind every file the project opens: devices,
FIFOs, directories, symbolic links to them and oversize files are refused in one line, never
block and are never read past the limit; NPZ files are read without pickle and with bounded sizes.

A hang must fail the test rather than block the suite: each read runs in a worker thread (or a
subprocess) joined with a generous timeout (the timeout is a guard, not a timed assertion)."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest
from bad_inputs import ASSET

from paraservo_viz.cli import main
from paraservo_viz.errors import ParaservoError
from paraservo_viz.inputs import LIMITS, read_input, read_npz
from paraservo_viz.robot import load_robot
from paraservo_viz.scenario.scenario_file import load_scenario

GUARD_S = 30.0


def _within_guard(fn, *args):
    """``fn(*args)`` in a thread; its exception or result; a hang fails the test."""
    out: dict = {}

    def run():
        try:
            out["value"] = fn(*args)
        except BaseException as exc:  # noqa: BLE001 - handed back to the test
            out["error"] = exc

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(GUARD_S)
    assert not t.is_alive(), f"{fn.__name__} blocked"
    return out


def _refused(fn, *args) -> str:
    out = _within_guard(fn, *args)
    assert isinstance(out.get("error"), ParaservoError), out
    msg = str(out["error"])
    assert "\n" not in msg
    return msg


@pytest.fixture
def hostile(tmp_path):
    """name -> a path that is not a readable regular file: a symlink to /dev/zero, a FIFO, a folder."""
    zero = tmp_path / "zero"
    zero.symlink_to("/dev/zero")
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    folder = tmp_path / "folder"
    folder.mkdir()
    return {"zero": (zero, "a symbolic link to a character device"), "fifo": (fifo, "a FIFO"),
            "folder": (folder, "a directory")}  # fmt: skip


def _load_calibration(path: Path):
    from paraservo_viz.scenario.camera_config import read_calibration

    return read_calibration(str(path))


LOADERS = {"scenario": load_scenario, "calibration": _load_calibration, "urdf": load_robot}


@pytest.mark.parametrize("kind", sorted(LOADERS))
@pytest.mark.parametrize("case", ["zero", "fifo", "folder"])
def test_non_regular_files_are_refused_for_every_kind(hostile, kind, case):
    path, words = hostile[case]
    msg = _refused(LOADERS[kind], path)
    assert words in msg, msg


@pytest.mark.parametrize("kind", sorted(LIMITS))
@pytest.mark.parametrize("case", ["zero", "fifo", "folder"])
def test_read_input_refuses_them_for_every_kind(hostile, kind, case):
    path, words = hostile[case]
    msg = _refused(read_input, path, kind)
    assert words in msg and LIMITS[kind][1] in msg, msg


@pytest.mark.parametrize("kind", sorted(LIMITS))
def test_an_over_limit_file_is_refused_unread(tmp_path, kind):
    big = tmp_path / "big"
    with open(big, "wb") as f:
        f.truncate(LIMITS[kind][0] + 1)  # sparse: nothing written, the size is what counts
    msg = _refused(read_input, big, kind)
    assert "over the" in msg and "limit" in msg, msg
    at_limit = tmp_path / "ok"
    at_limit.write_bytes(b"x" * 1000)
    assert read_input(at_limit, kind) == b"x" * 1000


def test_over_limit_through_the_loaders(tmp_path):
    for kind, name in (("scenario", "s.json"), ("calibration", "c.yaml"), ("urdf", "r.urdf")):
        big = tmp_path / name
        with open(big, "wb") as f:
            f.truncate(LIMITS[kind][0] + 1)
        assert "over the" in _refused(LOADERS[kind], big)


def _npz(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def test_read_npz_bounds_and_no_pickle():
    data = _npz(t=np.arange(3.0))
    assert read_npz(data, "x.npz")["t"].tolist() == [0.0, 1.0, 2.0]
    for bad, words in [
        (b"", "not a readable NPZ"),
        (data[: len(data) // 2], "not a readable NPZ"),
        (b"PK\x05\x06" + b"\0" * 18, "empty"),
        (_npz(o=np.array([{"a": 1}], dtype=object)), "not a readable NPZ"),
    ]:
        msg = _refused(read_npz, bad, "x.npz")
        assert msg.startswith("x.npz: ") and words in msg, msg
    assert "limit" in _refused(read_npz, _npz(t=np.zeros(1000)), "x.npz", 100)
    bomb = io.BytesIO()  # a member that lies about its size cannot make the read unbounded
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("t.npy", b"\0" * 10_000_000)
    assert "limit" in _refused(read_npz, bomb.getvalue(), "x.npz", 1_000_000)
    header = io.BytesIO()  # a header claiming 10^12 items over 16 bytes: refused before any allocation
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": (10**12,)})
    liar = io.BytesIO()
    with zipfile.ZipFile(liar, "w") as zf:
        zf.writestr("t.npy", header.getvalue() + b"\0" * 16)
    assert "does not match its header" in _refused(read_npz, liar.getvalue(), "x.npz")
    fortran = read_npz(_npz(f=np.asfortranarray(np.arange(6.0).reshape(2, 3))), "x.npz")["f"]
    assert fortran.tolist() == [[0, 1, 2], [3, 4, 5]]


def _plot(capsys, tmp_path, run: Path) -> str:
    """``plot RUN``: exit 2, one line, nothing written, within the guard; the line."""
    out = tmp_path / "fig.png"
    res = _within_guard(main, ["plot", str(run), "--out", str(out)])
    assert res.get("value") == 2, res
    err = [ln for ln in capsys.readouterr().err.splitlines() if not ln.startswith("note:")]
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".paraservo-")]
    return err[0]


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A short run exported as CSV (with its side-car), JSON and NPZ."""
    folder = tmp_path_factory.mktemp("exports")
    for ext in ("csv", "json", "npz"):
        assert main(["simulate", "--steps", "20", "--out", str(folder / f"r.{ext}")]) == 0
    return folder


@pytest.mark.parametrize("ext", ["csv", "json", "npz"])
@pytest.mark.parametrize("case", ["zero", "fifo", "folder"])
def test_plot_refuses_devices_fifos_and_folders(capsys, tmp_path, hostile, ext, case):
    target, words = hostile[case]
    run = tmp_path / f"{case}.{ext}"
    run.symlink_to(target) if case == "zero" else os.rename(target, run)
    line = _plot(capsys, tmp_path, run)
    assert words.split(" to ")[-1] in line and "a trajectory export" in line, line


@pytest.mark.parametrize("case", ["zero", "fifo", "folder"])
def test_plot_refuses_a_hostile_side_car(capsys, tmp_path, hostile, exported, case):
    run = tmp_path / "r.csv"
    run.write_bytes((exported / "r.csv").read_bytes())
    target, words = hostile[case]
    side = tmp_path / "r.csv.meta.json"
    side.symlink_to(target) if case == "zero" else os.rename(target, side)
    line = _plot(capsys, tmp_path, run)
    assert "r.csv.meta.json" in line and "a metadata side-car" in line, line


@pytest.mark.parametrize(
    "content, words",
    [
        (b"", "not a readable"),
        ("truncated", "not a readable"),
        (b"PK\x05\x06" + b"\0" * 18, "empty"),
        ("pickled", "not a readable"),
        (b"\x93NUMPY garbage", "not a readable"),
    ],
)
def test_plot_of_a_bad_npz_is_one_line(capsys, tmp_path, exported, content, words):
    good = (exported / "r.npz").read_bytes()
    if content == "truncated":
        content = good[: len(good) // 2]
    elif content == "pickled":
        content = _npz(t=np.array([object()], dtype=object), metadata=np.array("{}"))
    run = tmp_path / "bad.npz"
    run.write_bytes(content)
    line = _plot(capsys, tmp_path, run)
    assert "bad.npz" in line and words in line, line


@pytest.mark.parametrize("ext", ["csv", "json"])
def test_plot_of_a_truncated_or_garbage_text_export_is_one_line(capsys, tmp_path, exported, ext):
    good = (exported / f"r.{ext}").read_bytes()
    run = tmp_path / f"bad.{ext}"
    if ext == "csv":
        (tmp_path / "bad.csv.meta.json").write_bytes((exported / "r.csv.meta.json").read_bytes())
        run.write_bytes(good[: len(good) // 2 + 3])
    else:
        run.write_bytes(good[: len(good) // 2])
    assert "bad." in _plot(capsys, tmp_path, run)
    (tmp_path / "bad.csv.meta.json").write_text(json.dumps([1, 2])) if ext == "csv" else run.write_text("[1]")
    if ext == "csv":
        run.write_bytes(good)
    line = _plot(capsys, tmp_path, run)
    assert "bad." in line and "must be" in line or "must hold" in line, line


def test_plot_of_a_fifo_in_a_fresh_process_does_not_block(tmp_path):
    """The whole command, as a user runs it: ``plot fifo.npz`` (nobody writing) exits 2 at once."""
    fifo = tmp_path / "fifo.npz"
    os.mkfifo(fifo)
    r = subprocess.run(
        [sys.executable, "-m", "paraservo_viz", "plot", str(fifo), "--out", str(tmp_path / "f.png")],
        capture_output=True, text=True, timeout=GUARD_S * 2,
    )  # fmt: skip
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1 and "a FIFO" in r.stderr, r.stderr
    assert not (tmp_path / "f.png").exists()


def test_the_good_exports_still_plot(capsys, tmp_path, exported):
    for ext in ("csv", "json", "npz"):
        out = tmp_path / f"{ext}.png"
        assert main(["plot", str(exported / f"r.{ext}"), "--out", str(out)]) == 0
        assert out.read_bytes().startswith(b"\x89PNG")


def test_the_scenario_asset_reads_through_the_reader():
    assert read_input(ASSET, "scenario") == ASSET.read_bytes()


@pytest.mark.parametrize(
    "text, words",
    [
        ('{"a": 1, "b": {"c": 2, "c": 3}}', "a key appears twice in one JSON object"),  # json: the last one won
        ('{"a": ' + "9" * 5000 + "}", "holds a 5000-digit integer: over the 4300 digits"),  # json: a bare ValueError
        ('{"a": [1, 2}', "malformed JSON at line 1 column 12: Expecting ',' delimiter"),
        ("[" * 100_000, "JSON nested too deeply"),
    ],
    ids=["key twice", "5000 digits", "malformed", "too deep"],
)
def test_every_json_reader_refuses_duplicate_keys_and_numbers_python_cannot_read(tmp_path, text, words):
    """read_json (side-cars, the lines file), and so every JSON a command reads: one line naming the
    file, never the key nor the text (a duplicate in a file of any kind may be anything)."""
    from paraservo_viz.errors import ScenarioError
    from paraservo_viz.inputs import parse_json, read_json

    f = tmp_path / "f.json"
    f.write_text(text)
    with pytest.raises(ScenarioError) as exc:
        read_json(f, "sidecar")
    assert str(exc.value) == f"{f}: {words}" or str(exc.value).startswith(f"{f}: {words}"), exc.value
    assert '"c"' not in str(exc.value) and "999" not in str(exc.value)
    with pytest.raises(ScenarioError, match="^lines file: "):
        read_json(f, "lines", "lines file")  # the signature the lines-file reader uses
    with pytest.raises(ScenarioError, match="^where: "):
        parse_json(text, "where")
    assert parse_json('{"a": ' + "9" * 4300 + ', "b": [1.5, "x"]}')["b"] == [1.5, "x"]
