import json

import numpy as np
import pytest

from paraservo_viz import simulate
from paraservo_viz.export import csv_columns, read_table, trajectory_table, write_trajectory
from paraservo_viz.scenario.scenario_file import scenario_from_dict


@pytest.fixture(scope="module")
def run():
    from paraservo_viz import Scenario

    sc = Scenario.paper()
    return sc, simulate(sc, steps=120)


def test_three_formats_hold_the_same_numbers(run, tmp_path):
    sc, tr = run
    tables = {}
    for ext in ("csv", "json", "npz"):
        path = tmp_path / f"traj.{ext}"
        write_trajectory(tr, path, sc)
        tables[ext] = read_table(path)
    cols = csv_columns(3)
    assert list(tables["csv"]) == cols
    ref = trajectory_table(tr)
    for ext, table in tables.items():
        assert list(table) == cols, ext
        got = np.column_stack([table[c] for c in cols])
        assert np.array_equal(got, ref), ext  # bit for bit
    assert np.allclose(tables["csv"]["tz"], tr.pose[:, 2])
    assert np.allclose(tables["csv"]["error_norm"], np.linalg.norm(tr.error, axis=1))


def test_json_metadata(run, tmp_path):
    sc, tr = run
    path = tmp_path / "t.json"
    write_trajectory(tr, path, sc)
    d = json.loads(path.read_text())
    from paraservo_viz import __version__

    assert d["package_version"] == __version__
    assert d["scenario"]["name"] == "paper"
    assert scenario_from_dict(d["scenario"]).to_dict() == sc.to_dict()
    assert d["summary"]["steps"] == 120
    assert np.allclose(d["s_star"], tr.s_star)


def test_unknown_extension(run, tmp_path):
    from paraservo_viz import ParaservoError

    with pytest.raises(ParaservoError, match="unknown extension"):
        write_trajectory(run[1], tmp_path / "t.xlsx")


def test_csv_numbers_lines_from_1_and_writes_rank_as_an_integer(run, tmp_path):
    sc, tr = run
    path = tmp_path / "run.csv"
    write_trajectory(tr, path, sc)
    header, first = path.read_text().splitlines()[:2]
    cols = header.split(",")
    assert cols[13:19] == ["s1_x", "s1_y", "s2_x", "s2_y", "s3_x", "s3_y"] and "s0_x" not in cols
    assert first.split(",")[cols.index("rank")] == "6"


def test_csv_side_car_holds_the_metadata_and_units(run, tmp_path):
    from paraservo_viz import __version__
    from paraservo_viz.export import sidecar_path

    sc, tr = run
    path = tmp_path / "run.csv"
    write_trajectory(tr, path, sc)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.csv.meta.json"]
    meta = json.loads(sidecar_path(path).read_text())
    assert meta["package_version"] == __version__ and meta["csv"] == "run.csv"
    assert meta["noise"] == {"pixels": 1.0, "seed": 0}
    assert scenario_from_dict(meta["scenario"]).to_dict() == sc.to_dict()
    assert meta["columns"] == csv_columns(3) and list(meta["units"]) == csv_columns(3)
    assert meta["units"]["tz"] == "m" and meta["units"]["wx"] == "rad/s" and meta["units"]["s2_y"] == "1/m"
    assert meta["summary"]["steps"] == 120 and meta["interrupted"] is False


def test_exports_are_json_even_with_inf_and_nan(run, tmp_path):
    """JSON has no Infinity/NaN: a run stopped at step 0 (summary |e| and cond undefined) and an
    infinite cond(L) are still valid JSON, and the arrays read back as floats."""
    import dataclasses

    sc, tr = run
    empty = simulate(sc.replace(initial_pose=[1.0, 0, 1, 0, 0, 0], noise_px=0.0))
    assert len(empty) == 0
    odd = dataclasses.replace(tr, cond=np.where(np.arange(len(tr)) == 3, np.inf, tr.cond))

    def refuse(token):
        raise AssertionError(f"{token} is not JSON")

    for t, name in ((empty, "empty.json"), (odd, "odd.json")):
        write_trajectory(t, tmp_path / name, sc)
        d = json.loads((tmp_path / name).read_text(), parse_constant=refuse)
        assert d["summary"]["final_error_norm"] is None or np.isfinite(d["summary"]["final_error_norm"])
    assert json.loads((tmp_path / "empty.json").read_text())["summary"]["max_cond"] is None
    assert np.array_equal(read_table(tmp_path / "odd.json")["cond"], odd.cond)  # inf read back


def test_a_failed_write_leaves_nothing(run, tmp_path, monkeypatch):
    """A full disk in the middle of the file: ParaservoError naming the file, no file, no temp file;
    an existing file of that name is left as it was."""
    from full_disk import FullDisk

    from paraservo_viz import ParaservoError

    sc, tr = run
    (tmp_path / "old.csv").write_text("old\n")
    FullDisk(monkeypatch, tmp_path, room=5000)
    for name in ("new.csv", "new.json", "new.npz", "old.csv"):
        with pytest.raises(ParaservoError, match=f"{name}: cannot write .No space left on device."):
            write_trajectory(tr, tmp_path / name, sc)
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.csv"]
    assert (tmp_path / "old.csv").read_text() == "old\n"
