"""``--out`` against the command's inputs, symbolic links, devices, permissions and long names:
refused with one line (exit 2) before any run, nothing written, the original untouched; a link
to a regular file is written through with the target's permissions; a new file gets the umask."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import pytest
from cli_run import run_cli

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "assets" / "paper_scenario.json"


@pytest.fixture
def cli():
    """The command line in this process (cli_run), in folder ``cwd``, with ``umask``."""

    def run(*args, cwd, umask=None):
        old = os.umask(umask) if umask is not None else None
        try:
            return run_cli(*args, cwd=cwd)
        finally:
            if old is not None:
                os.umask(old)

    return run


def refused(r, *words):
    """Exit 2, one error line on stderr (notes may precede it) holding ``words``, no run."""
    assert r.returncode == 2, r.stderr
    errors = [line for line in r.stderr.splitlines() if not line.startswith("note: ")]
    assert len(errors) == 1 and errors[0].startswith("error: "), r.stderr
    for w in words:
        assert w in errors[0], r.stderr
    assert "steps" not in r.stdout


def snapshot(folder: Path) -> dict:
    """Every entry of ``folder``: (content or link target, mode)."""
    out = {}
    for p in sorted(folder.iterdir()):
        st = os.lstat(p)
        if p.is_symlink():
            content = os.readlink(p)
        elif p.is_dir():
            content = snapshot(p)
        else:
            content = p.read_bytes() if stat.S_ISREG(st.st_mode) else None  # a FIFO: never read
        out[p.name] = (content, st.st_mode)
    return out


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "s.json").write_bytes(SCENARIO.read_bytes())
    return tmp_path


@pytest.mark.parametrize(
    "command, out, link",
    [
        (["simulate", "--scenario", "s.json"], "s.json", None),
        (["simulate", "--scenario", "s.json"], "./sub/../s.json", None),  # another spelling
        (["simulate", "--scenario", "s.json"], "alias.json", "symlink"),
        (["simulate", "--scenario", "s.json"], "alias.json", "hardlink"),
        (["simulate", "--scenario", "run.csv.meta.json"], "run.csv", None),  # the CSV's side-car
        (["render", "--scenario", "s.json"], "alias.png", "symlink"),
        (["plot", "s.json"], "alias.pdf", "symlink"),
    ],
)
def test_out_equal_to_the_scenario_is_refused(cli, folder, command, out, link):
    (folder / "sub").mkdir()
    (folder / "run.csv.meta.json").write_bytes(SCENARIO.read_bytes())
    if link == "symlink":
        (folder / out).symlink_to("s.json")
    elif link == "hardlink":
        os.link(folder / "s.json", folder / out)
    before = snapshot(folder)
    r = cli(*command, *([] if command[0] == "render" else ["--steps", "3"]), "--out", out, cwd=folder)
    refused(r, f"--out {out}", "scenario file", "overwritten")
    assert snapshot(folder) == before


def test_out_equal_to_the_calibration_is_refused(cli, folder):
    K = [[280, 0, 399.5], [0, 281, 398], [0, 0, 1]]
    (folder / "calib.json").write_text(json.dumps({"xi": 0.9, "K": K, "D": [0, 0, 0, 0]}))
    d = json.loads(SCENARIO.read_text())
    d["version"], d["camera"] = 2, {"calibration": "calib.json", "field_deg": 100}
    (folder / "sub").mkdir()
    (folder / "sub" / "u.json").write_text(json.dumps({**d, "camera": {"calibration": "../calib.json"}}))
    before = snapshot(folder)
    r = cli("simulate", "--scenario", "sub/u.json", "--steps", "3", "--out", "calib.json", cwd=folder)
    refused(r, "--out calib.json", "calibration file ", "overwritten")
    assert snapshot(folder) == before


def test_out_equal_to_the_plotted_export_is_refused(cli, folder):
    assert cli("simulate", "--steps", "3", "--out", "run.csv", cwd=folder).returncode == 0
    (folder / "fig.pdf").symlink_to("run.csv")
    (folder / "meta.svg").symlink_to("run.csv.meta.json")
    before = snapshot(folder)
    refused(cli("plot", "run.csv", "--out", "fig.pdf", cwd=folder), "--out fig.pdf", "trajectory file run.csv")
    refused(cli("plot", "run.csv", "--out", "meta.svg", cwd=folder), "--out meta.svg", "side-car")
    assert snapshot(folder) == before


def test_a_device_or_fifo_is_refused_and_kept(cli, folder):
    (folder / "full.csv").symlink_to("/dev/full")
    (folder / "null.png").symlink_to("/dev/null")
    os.mkfifo(folder / "fifo.json")  # would block an open for writing: never opened
    before = snapshot(folder)
    refused(cli("simulate", "--steps", "3", "--out", "full.csv", cwd=folder), "--out full.csv", "character device")
    refused(cli("render", "--out", "null.png", cwd=folder), "--out null.png", "character device")
    refused(cli("simulate", "--steps", "3", "--out", "fifo.json", cwd=folder), "--out fifo.json", "a FIFO")
    assert snapshot(folder) == before
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode) and stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_a_link_to_a_file_is_written_through_with_its_mode_and_new_files_get_the_umask(cli, folder):
    target = folder / "data" / "run.json"
    target.parent.mkdir()
    target.write_text("old")
    target.chmod(0o640)
    (folder / "run.json").symlink_to(target)
    r = cli("simulate", "--steps", "3", "--out", "run.json", cwd=folder, umask=0o077)
    assert r.returncode == 0, r.stderr
    assert (folder / "run.json").is_symlink() and os.readlink(folder / "run.json") == str(target)
    assert json.loads(target.read_text())["format"] == "paraservo-viz trajectory"
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o640
    # a new file: 0o666 & ~umask, for the CSV and its side-car alike
    for umask, mode in ((0o077, 0o600), (0o022, 0o644)):
        name = f"new{umask:o}.csv"
        assert cli("simulate", "--steps", "3", "--out", name, cwd=folder, umask=umask).returncode == 0
        for p in (folder / name, folder / f"{name}.meta.json"):
            assert stat.S_IMODE(os.stat(p).st_mode) == mode, p


@pytest.mark.parametrize(
    "command, name",
    [
        (["simulate"], "a" * 300 + ".csv"),
        (["simulate"], "a" * 248 + ".csv"),  # fits, but its side-car FILE.csv.meta.json would not
        (["render"], "a" * 300 + ".png"),
        (["plot", "paper"], "a" * 300 + ".pdf"),
    ],
    ids=["simulate-300", "simulate-side-car", "render-300", "plot-300"],
)
def test_a_file_name_too_long_is_refused_before_the_run(cli, folder, command, name):
    before = snapshot(folder)
    r = cli(*command, "--out", name, cwd=folder)
    refused(r, "file name is", "over the limit of 255")
    assert snapshot(folder) == before


LONG = "a" * 300


@pytest.mark.parametrize(
    "command, out",
    [
        (["simulate", "--steps", "3"], f"{LONG}/x.csv"),
        (["simulate", "--steps", "3"], f"sub/{LONG}/x.csv"),
        (["render"], f"{LONG}/x.png"),
        (["basin", "--samples", "2", "--steps", "1"], LONG),
        (["basin", "--samples", "2", "--steps", "1"], f"{LONG}/b"),
        (["sweep", "--steps", "1"], LONG),
    ],
    ids=["simulate", "simulate-deeper", "render", "basin", "basin-parent", "sweep"],
)
def test_a_folder_name_too_long_is_refused_before_the_run(cli, folder, command, out):
    """A folder name over 255 bytes on the way to --out (every test of such a path fails with "File
    name too long"): one line, exit 2, not an internal error."""
    before = snapshot(folder)
    r = cli(*command, "--out", out, cwd=folder)
    refused(r, "a folder name in the path is 300 bytes long, over the limit 255")
    assert snapshot(folder) == before


def test_an_atomic_write_never_replaces_a_device_through_a_link(tmp_path):
    """Any writer (a sweep's chunk store, an export), not only the CLI's checked --out: a link to a
    device is refused and the device stays a device (a sweep once replaced /dev/zero this way)."""
    import stat

    from paraservo_viz.errors import ParaservoError
    from paraservo_viz.outputs import write_files

    link = tmp_path / "out.npz"
    link.symlink_to("/dev/null")
    with pytest.raises(ParaservoError, match="is a character device, not a regular file"):
        write_files([(link, b"data")])
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode) and link.is_symlink()


@pytest.mark.parametrize(
    "command, name",
    [
        (["simulate", "--steps", "3"], "x\x1b[2Jy.csv"),
        (["render"], "x\x1b[2Jy.png"),
        (["plot", "paper", "--steps", "3", "--what", "norm"], "x\ny.png"),
    ],
    ids=["simulate", "render", "plot"],
)
def test_the_wrote_line_escapes_control_characters_of_the_name(cli, folder, command, name):
    """A name with an escape sequence or a newline is written as named, and the "wrote" line shows it
    escaped (the error lines did; this one printed it raw and cleared the terminal)."""
    r = cli(*command, "--out", name, cwd=folder)
    assert r.returncode == 0 and (folder / name).is_file(), r.stderr
    (line,) = [x for x in r.stdout.splitlines() if x.startswith("wrote ")]
    assert "\x1b" not in r.stdout and ("\\x1b" in line or "\\n" in line), line


FOLDER_RUNS = {
    "sweep": ["sweep", "--samples", "2", "--steps", "3"],
    "basin": ["basin", "--samples", "2", "--steps", "3", "--camera", "omni"],
}


@pytest.mark.parametrize("command", sorted(FOLDER_RUNS))
@pytest.mark.parametrize(
    "out, why",
    [
        ("dangling", "dangling is a dangling symbolic link"),
        ("dangling/x", "dangling is a dangling symbolic link"),
        ("loop1/x", "loop1 is a symbolic link that loops"),
        ("loop2", "loop2 is a symbolic link that loops"),
        ("afile/x", "afile is a file, not a folder"),
        ("afile", "afile is a file, not a folder"),
    ],
)
def test_a_folder_destination_that_cannot_be_one_is_refused_before_any_run(cli, tmp_path, command, out, why):
    """A dangling link, a link loop, a path through a file, a file: one line before any run (before:
    sweep's internal FileExistsError / ELOOP, basin's wrong reason after every run)."""
    (tmp_path / "dangling").symlink_to("missing")
    (tmp_path / "loop1").symlink_to("loop2")
    (tmp_path / "loop2").symlink_to("loop1")
    (tmp_path / "afile").write_text("x")
    before = snapshot(tmp_path)
    refused(cli(*FOLDER_RUNS[command], "--out", out, cwd=tmp_path), f"--out {out}: {why}")  # no progress line
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("entry", ["file", "dangling", "loop"])
def test_a_sweep_whose_chunks_folder_cannot_be_one_is_refused_before_any_chunk_runs(cli, tmp_path, entry):
    args = [*FOLDER_RUNS["sweep"], "--gain", "0.5,1", "--chunk", "1", "--out", "sw"]
    assert cli(*args, cwd=tmp_path).returncode == 0
    chunks = tmp_path / "sw" / "chunks"
    for f in chunks.iterdir():
        f.unlink()
    chunks.rmdir()
    if entry == "file":
        chunks.write_text("x")
    else:
        chunks.symlink_to("missing" if entry == "dangling" else "chunks")
    before = snapshot(tmp_path)
    r = cli(*args, cwd=tmp_path)
    refused(r, "--out sw: sw/chunks is", "not a folder (a sweep keeps its chunk files in chunks/)")  # before any chunk
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize(
    "command, name",
    [
        ("basin", "basin_rates.csv"),
        ("basin", "basin_heatmap.pdf"),
        ("sweep", "sweep_runs.csv"),
        ("sweep", "basin.meta.json"),
    ],
)
def test_an_output_file_of_the_folder_that_cannot_be_written_is_refused_before_any_run(cli, tmp_path, command, name):
    """One of the files a basin or sweep writes in its folder exists as a folder: refused when the
    outputs were written, after every run; now before the first."""
    (tmp_path / "out" / name).mkdir(parents=True)
    before = snapshot(tmp_path)
    refused(cli(*FOLDER_RUNS[command], "--out", "out", cwd=tmp_path), f"--out out/{name}: is a folder, not a file")
    assert snapshot(tmp_path) == before
