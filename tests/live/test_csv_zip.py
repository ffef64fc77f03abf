"""The app's "csv + meta.json (zip)" download: the CSV and its side-car as the CLI writes them."""

import io
import json
import zipfile

from paraservo_viz.export import csv_columns, csv_zip, metadata, to_csv
from paraservo_viz.live.session import ServoSession


def test_the_zip_holds_the_csv_and_its_units_side_car(paper):
    s = ServoSession(paper.replace(noise_px=0.0, max_steps=30))
    for _ in range(30):
        s.step()
    tr = s.trajectory()
    z = zipfile.ZipFile(io.BytesIO(csv_zip(tr, s.scenario)))
    assert sorted(z.namelist()) == ["trajectory.csv", "trajectory.csv.meta.json"]
    assert z.read("trajectory.csv").decode() == to_csv(tr)
    meta = json.loads(z.read("trajectory.csv.meta.json"))
    assert meta["csv"] == "trajectory.csv" and meta["stop_reason"] == "reached 30 steps"
    assert meta["columns"] == csv_columns(3) and meta["units"]["t"] == "s" and meta["units"]["tx"] == "m"
    assert meta["units"] == metadata(tr, s.scenario)["units"]
