"""The figure commands: ``plot`` (a scenario or an exported trajectory) and ``render --style figure``."""

from __future__ import annotations

import pytest

from paraservo_viz.cli import main

MAGIC = {".png": b"\x89PNG", ".pdf": b"%PDF", ".svg": b"<?xml"}


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _error_lines(err: str) -> list[str]:
    return [ln for ln in err.splitlines() if not ln.startswith("note:")]


@pytest.mark.parametrize("ext", [".pdf", ".svg", ".png"])
def test_plot_a_scenario_writes_the_figure(capsys, tmp_path, ext):
    out = tmp_path / f"run{ext}"
    code, stdout, _ = _run(capsys, "plot", "paper", "--noise", "0", "--steps", "200", "--out", str(out))
    assert code == 0 and f"wrote {out}" in stdout and "200 steps" in stdout
    assert out.read_bytes().startswith(MAGIC[ext]) and out.stat().st_size > 5000


@pytest.mark.parametrize("fmt", ["csv", "json", "npz"])
def test_plot_an_exported_trajectory(capsys, tmp_path, fmt):
    run = tmp_path / f"r.{fmt}"
    assert _run(capsys, "simulate", "--steps", "150", "--out", str(run))[0] == 0
    out = tmp_path / "r.png"
    code, stdout, err = _run(capsys, "plot", str(run), "--what", "errors,norm", "--out", str(out))
    assert code == 0, err
    assert "errors, norm; 150 steps" in stdout and out.read_bytes().startswith(MAGIC[".png"])


def test_plot_refuses_bad_input_in_one_line_before_any_run(capsys, tmp_path):
    run = tmp_path / "r.csv"
    assert _run(capsys, "simulate", "--steps", "50", "--out", str(run))[0] == 0
    garbage = tmp_path / "g.npz"
    garbage.write_bytes(b"not a zip file at all")
    lonely = tmp_path / "lonely.csv"
    lonely.write_text(run.read_text())  # no side-car: no desired pose, no title
    meta = (tmp_path / "r.csv.meta.json").read_text()
    cut, edited = tmp_path / "cut.csv", tmp_path / "edited.csv"
    rows = run.read_text().splitlines()
    cut.write_text("\n".join(rows[:5]) + "\n")  # the header and 4 of 50 rows
    rows[3] = "nan" + rows[3][rows[3].index(",") :]  # a time edited to NaN
    edited.write_text("\n".join(rows) + "\n")
    half = tmp_path / "half.csv"
    half.write_text(run.read_text()[:-40])  # cut in the middle of its last row
    for f in (cut, edited, half):
        (tmp_path / f"{f.name}.meta.json").write_text(meta)
    cases = [
        (["plot", "paper", "--what", "errors,speed", "--out", str(tmp_path / "a.png")], "--what"),
        (["plot", "paper", "--out", str(tmp_path / "a.jpg")], "unknown extension"),
        (["plot", "paper", "--out", str(tmp_path / "no" / "a.png")], "--out"),
        (["plot", str(run), "--gain", "2", "--out", str(tmp_path / "a.png")], "--gain: only for a scenario RUN"),
        (["plot", str(garbage), "--out", str(tmp_path / "a.png")], "not a readable paraservo-viz trajectory"),
        (["plot", str(lonely), "--out", str(tmp_path / "a.png")], "side-car"),
        (["plot", str(cut), "--out", str(tmp_path / "a.png")], "cut.csv: holds 4 rows, its metadata says 50"),
        (["plot", str(edited), "--out", str(tmp_path / "a.png")], "its t column is not finite and increasing"),
        (["plot", str(half), "--out", str(tmp_path / "a.png")], "trajectory (a value or row that does not parse"),
        (["plot", str(tmp_path / "none.json"), "--out", str(tmp_path / "a.png")], "none.json"),
    ]
    for argv, words in cases:
        code, _, err = _run(capsys, *argv)
        lines = _error_lines(err)
        assert code == 2 and len(lines) == 1 and words in lines[0], (argv, err)
    assert not (tmp_path / "a.png").exists() and not (tmp_path / "a.jpg").exists()


def test_render_style_figure_writes_vector_files_and_checks_the_extension(capsys, tmp_path):
    for ext in (".pdf", ".svg"):
        out = tmp_path / f"omni{ext}"
        code, stdout, _ = _run(capsys, "render", "--style", "figure", "--pose", "desired", "--out", str(out))
        assert code == 0 and out.read_bytes().startswith(MAGIC[ext])
    svg = (tmp_path / "omni.svg").read_text()
    assert "<!-- desired conic -->" in svg and "<!-- 90° -->" in svg  # text drawn as paths, named in comments
    code, _, err = _run(capsys, "render", "--style", "figure", "--out", str(tmp_path / "omni.jpg"))
    assert code == 2 and "unknown extension" in err
    code, _, err = _run(capsys, "render", "--out", str(tmp_path / "omni.pdf"))  # the live image is raster
    assert code == 2 and "unknown extension" in err


def test_dpi_sets_the_png_resolution_and_is_checked(capsys, tmp_path):
    import cv2

    sizes = {}
    for dpi in (60, 120):
        out = tmp_path / f"omni{dpi}.png"
        assert _run(capsys, "render", "--style", "figure", "--dpi", str(dpi), "--out", str(out))[0] == 0
        sizes[dpi] = cv2.imread(str(out)).shape[:2]
    assert sizes[120][0] == pytest.approx(2 * sizes[60][0], abs=2) and sizes[120][1] == pytest.approx(
        2 * sizes[60][1], abs=2
    )
    for argv, words in (
        (["plot", "paper", "--dpi", "5000", "--out", str(tmp_path / "a.png")], "--dpi: must be in 50..600"),
        (["render", "--dpi", "100", "--out", str(tmp_path / "a.png")], "--dpi: only with --style figure"),
    ):
        code, _, err = _run(capsys, *argv)
        assert code == 2 and words in _error_lines(err)[0]
