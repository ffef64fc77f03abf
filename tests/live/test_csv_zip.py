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


def test_the_zips_files_unzip_readable_by_all_and_are_named_after_the_scenario(paper, tmp_path):
    """The members are rw-r--r-- (writestr's default 0600 made them the owner's only) and the app
    names them after the scenario, as the zip itself."""
    import types

    from paraservo_viz.app.downloads import CSV_ZIP, download_trajectory

    s = ServoSession(paper.replace(noise_px=0.0, max_steps=5))
    for _ in range(5):
        s.step()
    sent = []
    client = types.SimpleNamespace(send_file_download=lambda name, data, save_immediately: sent.append((name, data)))
    download_trajectory(types.SimpleNamespace(client=client), s, CSV_ZIP)
    name, data = sent[0]
    z = zipfile.ZipFile(io.BytesIO(data))
    assert name == "paper_trajectory.zip"
    assert sorted(z.namelist()) == ["paper_trajectory.csv", "paper_trajectory.csv.meta.json"]
    assert all((i.external_attr >> 16) & 0o777 == 0o644 for i in z.infolist())
    z.extractall(tmp_path)
    assert (tmp_path / "paper_trajectory.csv").read_text() == to_csv(s.trajectory())
