"""A real catadioptric image (issue 21 item 5 smoke test): OpenCV contrib's ccalib sample.jpg
(640 x 480, Apache-2.0, tests/data/catadioptric/NOTICE.md) with a calibration estimated from the
image alone (cam.yaml, estimate_calibration.py) and three edges of the checkerboard's frame
(lines.json): ``track`` on a one-frame folder finds each edge (good sites along it, a residual
under a pixel, its fitted image through the picked points) and reports a line on a blank wall lost."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import cv2
import numpy as np

from paraservo_viz.cli import main
from paraservo_viz.export import read_table
from paraservo_viz.imaging.tracker_footage import calibrated_camera

DATA = Path(__file__).resolve().parents[1] / "data" / "catadioptric"


def _track(tmp_path: Path, lines: Path, *extra: str) -> int:
    frames = tmp_path / "frames"
    frames.mkdir(exist_ok=True)
    shutil.copy(DATA / "sample.jpg", frames / "sample.jpg")
    return main(["track", str(frames), "--calibration", str(DATA / "cam.yaml"), "--lines", str(lines), *extra])


def test_track_finds_the_checkerboard_frame_edges_in_the_real_image(tmp_path, capsys):
    out, overlay = tmp_path / "f.csv", tmp_path / "o.mp4"
    assert _track(tmp_path, DATA / "lines.json", "--out", str(out), "--overlay", str(overlay)) == 0
    assert capsys.readouterr().out.startswith("tracked 3 lines over 1 frames")
    table = read_table(out)
    sites = np.array([table[f"sites{i}"][0] for i in (1, 2, 3)])
    residual = np.array([table[f"residual{i}_px"][0] for i in (1, 2, 3)])
    assert np.all(sites >= 12), sites  # edges 110-170 px long, a site every 5 px
    assert np.all(residual < 1.0), residual
    # each fitted image passes within the search range (8 px) of the points picked by eye on its edge
    # (the frame's outer border; the tracker may settle on its inner one) and far from the others'
    cam = calibrated_camera(str(DATA / "cam.yaml"), (640, 480))
    picked = [np.array(item["points"], float) for item in json.loads((DATA / "lines.json").read_text())["lines"]]
    for i in range(3):
        n = np.array([table[f"s{i + 1}_x"][0], table[f"s{i + 1}_y"][0], 1.0])
        n /= np.linalg.norm(n)
        dist_px = [200.0 * np.abs(np.arcsin(cam.lift(p) @ n)) for p in picked]  # gamma x angle
        assert dist_px[i].max() < 8.0, (i, dist_px[i])
        assert min(d.max() for j, d in enumerate(dist_px) if j != i) > 20.0
    cap = cv2.VideoCapture(str(overlay))
    ok, frame = cap.read()
    assert ok and frame.shape == (480, 640, 3)
    green = lambda img: np.count_nonzero((img[..., 1] > 150) & (img[..., 0] < 90) & (img[..., 2] < 90))  # noqa: E731
    assert green(frame) > 100 and green(cv2.imread(str(DATA / "sample.jpg"))) < 10  # the three conics drawn


def test_a_line_on_a_blank_wall_is_reported_lost(tmp_path, capsys):
    wall = tmp_path / "wall.json"
    wall.write_text(json.dumps({"lines": [[[90, 260], [95, 300], [100, 340]]]}))
    assert _track(tmp_path, wall, "--out", str(tmp_path / "g.csv")) == 2
    err = capsys.readouterr().err
    assert "line 1 lost at frame 0" in err and err.count("\n") == 1, err
    assert not (tmp_path / "g.csv").exists()
