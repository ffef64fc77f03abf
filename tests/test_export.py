import json

import numpy as np
import pytest

from paraservo_viz import simulate
from paraservo_viz.export import csv_columns, read_table, trajectory_table, write_trajectory
from paraservo_viz.sim.scenario_file import scenario_from_dict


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
