"""``plot`` of an export edited by hand: a key given twice, a number Python cannot read, a value
that is no finite number in a column the figure draws, complex numbers, no row at all. Each is one
line naming the file (and the column and row), exit 2, nothing written, no Python warning and
nothing of the file's text; the exports as written still plot."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest
from cli_run import run_cli


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A short run exported as CSV (with its side-car), JSON and NPZ."""
    folder = tmp_path_factory.mktemp("exports")
    for ext in ("csv", "json", "npz"):
        assert run_cli("simulate", "--steps", "20", "--out", folder / f"r.{ext}").returncode == 0
    return folder


def refused(folder: Path, name: str, *words: str) -> str:
    """``plot NAME``: exit 2, one line (no warning before it) naming the file (or its side-car) and
    holding ``words``, no figure."""
    r = run_cli("plot", name, "--out", "f.png", cwd=folder)
    lines = r.stderr.splitlines()
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith(f"error: {name}"), r.stderr
    for w in words:
        assert w in lines[0], r.stderr
    assert not (folder / "f.png").exists()
    return lines[0]


def _json_export(exported: Path, folder: Path, edit) -> None:
    d = json.loads((exported / "r.json").read_text())
    (folder / "x.json").write_text(edit(d) if callable(edit) else edit)


def _csv_export(exported: Path, folder: Path, rows=None, meta=None) -> None:
    text = (exported / "r.csv").read_text()
    (folder / "x.csv").write_text(text if rows is None else rows(text))
    side = (exported / "r.csv.meta.json").read_text()
    (folder / "x.csv.meta.json").write_text(side if meta is None else meta(side))


def test_a_key_given_twice_is_refused_in_every_export(exported, tmp_path):
    """json.loads keeps the last of two keys: a hand-edited export was plotted with either."""
    text = (exported / "r.json").read_text()
    _json_export(exported, tmp_path, text.replace('{"format": ', '{"rows": 3, "format": ', 1))
    refused(tmp_path, "x.json", "a key appears twice in one JSON object")
    _csv_export(exported, tmp_path, meta=lambda s: s.replace('{\n "format"', '{\n "rows": 3,\n "format"', 1))
    refused(tmp_path, "x.csv", "x.csv.meta.json: a key appears twice")
    z = dict(np.load(exported / "r.npz"))
    z["metadata"] = np.array(str(z["metadata"]).replace('{"format": ', '{"rows": 3, "format": ', 1))
    buf = io.BytesIO()
    np.savez(buf, **z)
    (tmp_path / "x.npz").write_bytes(buf.getvalue())
    refused(tmp_path, "x.npz", "x.npz: its metadata: a key appears twice")


def test_numbers_python_cannot_read_or_describe_are_said_by_their_digits(exported, tmp_path):
    text = (exported / "r.json").read_text()
    _json_export(exported, tmp_path, text.replace('"rows": 20', '"rows": ' + "9" * 5000, 1))
    line = refused(tmp_path, "x.json", "holds a 5000-digit integer: over the 4300 digits")
    _json_export(exported, tmp_path, text.replace('"rows": 20', '"rows": 1' + "0" * 400, 1))
    line += refused(tmp_path, "x.json", "holds 20 rows, its metadata says a 401-digit integer")
    i = text.rindex('"desired_pose": [') + len('"desired_pose": [')
    _json_export(exported, tmp_path, text[:i] + "1" + "0" * 400 + text[text.index(",", i) :])
    line += refused(tmp_path, "x.json", "not a readable paraservo-viz trajectory (a number beyond the float range)")
    assert "0000" not in line and "9999" not in line  # before: the 401 digits in full, an internal OverflowError


@pytest.mark.parametrize(
    "array, at, value, words",
    [
        ("pose", (3, 0), "inf", "column tx, row 4: inf is not a finite number"),
        ("twist", (0, 5), "nan", "column wz, row 1: nan is not a finite number"),
        ("error", (7, 1), "-inf", "column e1_y, row 8: -inf is not a finite number"),
        ("error_norm", (19,), "nan", "column error_norm, row 20: nan is not a finite number"),
        ("pose", (3, 4), 1e300, "columns tx..tuz, row 4: a pose too far out to plot"),  # finite, but overflows
    ],
)
def test_a_value_the_figure_draws_must_be_a_finite_number(exported, tmp_path, array, at, value, words):
    """Before: plotted (exit 0) with numpy's RuntimeWarnings (invalid value in sin) on stderr."""

    def edit(d):
        row = d["arrays"][array]
        if len(at) == 2:
            row[at[0]][at[1]] = value
        else:
            row[at[0]] = value
        return json.dumps(d)

    _json_export(exported, tmp_path, edit)
    refused(tmp_path, "x.json", words, "an edited file?)")


def test_csv_numbers_beyond_the_float_range_nan_and_no_row_are_one_line(exported, tmp_path):
    def cell(value):
        def rows(text):
            lines = text.splitlines()
            cells = lines[2].split(",")
            cells[3] = value  # tz of row 2
            lines[2] = ",".join(cells)
            return "\n".join(lines) + "\n"

        return rows

    _csv_export(exported, tmp_path, cell("1" + "0" * 400))  # read as inf
    refused(tmp_path, "x.csv", "column tz, row 2: inf is not a finite number")
    _csv_export(exported, tmp_path, cell("nan"))
    refused(tmp_path, "x.csv", "column tz, row 2: nan is not a finite number")
    _csv_export(exported, tmp_path, lambda text: text.replace("t,tx,", "t,tq,", 1))
    refused(tmp_path, "x.csv", "x.csv: the trajectory has no column 'tx'")  # before: the file not named
    _csv_export(exported, tmp_path, lambda text: text.splitlines()[0] + "\n")  # the header only
    refused(tmp_path, "x.csv", "holds 0 rows, its metadata says 20")  # before: numpy's UserWarning first


def test_complex_numbers_in_an_npz_are_refused_not_cast(exported, tmp_path):
    z = dict(np.load(exported / "r.npz"))
    z["pose"] = z["pose"] + 1j
    buf = io.BytesIO()
    np.savez(buf, **z)
    (tmp_path / "x.npz").write_bytes(buf.getvalue())
    refused(tmp_path, "x.npz", "not a readable paraservo-viz trajectory (its array pose holds complex numbers)")


def test_the_exports_as_written_still_plot(exported, tmp_path):
    """A NaN where a real export may hold one (a tracked run's residuals, cond(L) = inf) is not drawn."""
    text = (exported / "r.csv").read_text().splitlines()
    header = text[0].split(",")
    k = header.index("cond")
    body = [",".join("inf" if i == k else c for i, c in enumerate(row.split(","))) for row in text[1:]]
    _csv_export(exported, tmp_path, lambda _: "\n".join([text[0], *body]) + "\n")
    for name in ("x.csv", *(str(exported / f"r.{ext}") for ext in ("csv", "json", "npz"))):
        r = run_cli("plot", name, "--out", "f.png", cwd=tmp_path)
        assert r.returncode == 0 and r.stderr == "", r.stderr
        assert (tmp_path / "f.png").read_bytes().startswith(b"\x89PNG")
