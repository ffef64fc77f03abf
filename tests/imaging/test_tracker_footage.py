"""The ``track`` command on sequences written by the camera renderer (a round trip: the tracked
features against the model's at the poses the frames were rendered at), and its bad inputs: files
OpenCV and FFmpeg open (names, containers, decompression bombs, the overlay on a full disk or
through a link) and the lines file."""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from bad_inputs import png_bomb
from peak_rss import peak_rss_mb

from paraservo_viz import Scenario, simulate
from paraservo_viz.cli import main
from paraservo_viz.control import ControlLaw
from paraservo_viz.core.arcs import sample_visible_arc
from paraservo_viz.core.camera import ParaCatadioptricCamera
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.core.unified import UnifiedCamera
from paraservo_viz.export import read_table
from paraservo_viz.imaging.camera_image import CameraRenderer
from paraservo_viz.scenario import scene_config
from paraservo_viz.sensors import UnifiedLineSensor
from paraservo_viz.sim.simulator import law_step

ROOT = Path(__file__).resolve().parents[2]
CAM = ParaCatadioptricCamera(image_size=(320, 320), K=[[2400.0, 0.0, 159.5], [0.0, 2400.0, 159.5], [0.0, 0.0, 1.0]])
FRAMES = 12


@pytest.fixture(scope="module")
def seq(tmp_path_factory):
    """12 frames along a servo run of the paper's scenario (10 cm auto strips), the camera's
    OpenCV-omnidir calibration, the lines file (3 points of each line's image in frame 0), the poses."""
    d = tmp_path_factory.mktemp("seq")
    sc = Scenario.paper().replace(camera=CAM, noise_px=0.0, max_steps=3 * FRAMES, control=ControlLaw(gain=2.5))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(scene_config, "AUTO_STRIP_M", 0.1)
        sc = sc.replace(scene=scene_config.auto_scene(sc.lines, scene_config.camera_centres(sc).mean(axis=0)))
    poses = simulate(sc).pose[::3][:FRAMES]
    renderer = CameraRenderer(sc)
    (d / "frames").mkdir()
    video = cv2.VideoWriter(str(d / "run.mp4"), cv2.VideoWriter_fourcc(*"mp4v"), 10.0, (320, 320), False)
    for k, pose in enumerate(poses):
        img = renderer.render(pose_to_matrix(pose), frame=k)
        cv2.imwrite(str(d / "frames" / f"f{k:03d}.png"), img)
        video.write(img)
    video.release()
    unified = UnifiedCamera.from_paracatadioptric(CAM)
    calib = {"xi": 1.0, "camera_matrix": unified.K.tolist(), "distortion_coefficients": [0, 0, 0, 0]}
    (d / "cam.yaml").write_text(json.dumps({**calib, "image_size": [320, 320]}))
    n, u = sc.lines.in_camera(pose_to_matrix(poses[0])[None])
    arc, mask = sample_visible_arc(CAM, n[0], u[0], 20)
    lines = [{"name": f"edge {i}", "points": CAM.project(arc[i][mask[i]][8:13:2]).tolist()} for i in range(3)]
    (d / "lines.json").write_text(json.dumps({"lines": lines}))
    return d, sc, poses, unified


def _track(d, *extra, source="frames", lines="lines.json", calibration="cam.yaml"):
    args = ["track", str(d / source), "--calibration", str(d / calibration), "--lines", str(d / lines)]
    return main([*args, *map(str, extra)])


def test_round_trip_features_and_velocities(seq, tmp_path, capsys):
    d, sc, poses, unified = seq
    out = tmp_path / "features.csv"
    assert _track(d, "--out", out, "--overlay", tmp_path / "overlay.mp4") == 0
    assert capsys.readouterr().out.startswith("tracked 3 lines over 12 frames (desired frame 11)")
    table = read_table(out)
    assert table["frame"].tolist() == list(range(FRAMES))
    sensor = UnifiedLineSensor(unified)
    n, u = sc.lines.in_camera(np.array([pose_to_matrix(p) for p in poses]))
    s_model = sensor.features(n, u).reshape(FRAMES, -1)
    s = np.column_stack([table[f"s{i}_{c}"] for i in (1, 2, 3) for c in "xy"])
    assert np.abs(s - s_model).max() < 0.03  # the model's s = (n_x, n_y)/n_z is 0.1-2 here
    assert np.all(np.column_stack([table[f"sites{i}"] for i in (1, 2, 3)]) >= 10)
    assert np.all(np.column_stack([table[f"residual{i}_px"] for i in (1, 2, 3)]) < 0.5)
    twist = np.column_stack([table[c] for c in ("vx", "vy", "vz", "wx", "wy", "wz")])
    np.testing.assert_allclose(twist[-1], 0.0, atol=1e-12)  # at the desired frame
    assert "-0.0," not in out.read_text() and not np.signbit(twist[-1][twist[-1] == 0]).any()
    # the first frame's open-loop twist points where the law with the true 3D lines would go
    L_star = sensor.interaction(n[-1], u[-1]).reshape(6, 6)
    _, _, true = law_step(sensor, ControlLaw(gain=0.5), n[:1], u[:1], s_model[:1], s_model[-1], L_star)
    cos = twist[0] @ true.T[0] / np.linalg.norm(twist[0]) / np.linalg.norm(true.T[0])
    assert cos > 0.7, cos
    cap = cv2.VideoCapture(str(tmp_path / "overlay.mp4"))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == FRAMES
    # the other formats carry the same numbers
    assert _track(d, "--out", tmp_path / "f.json", "--desired", 5) == 0
    rows = np.array(json.loads((tmp_path / "f.json").read_text())["rows"], dtype=float)
    np.testing.assert_allclose(rows[:, 1:7], s, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rows[5, -6:], 0.0, atol=1e-12)
    assert _track(d, "--out", tmp_path / "f.npz") == 0
    with np.load(tmp_path / "f.npz") as z:
        np.testing.assert_array_equal(z["table"][:, 1:7], s)


def test_the_overlay_numbers_every_tracked_line_in_every_frame(seq, tmp_path, capsys, monkeypatch):
    """Each frame of --overlay labels the 3 lines 1, 2, 3 (as the lines file and the messages number
    them) at their drawn arcs."""
    from paraservo_viz.imaging import draw, tracker_footage

    calls = []

    def recording(img, camera, arcs, n, colors, fs):
        calls.append([len(a) for a in arcs])
        before = img.copy()
        draw.label_lines(img, camera, arcs, n, colors, fs)
        calls[-1].append(int(np.any(img != before, axis=-1).sum()))

    monkeypatch.setattr(tracker_footage, "label_lines", recording)
    d, *_ = seq
    assert _track(d, "--out", tmp_path / "f.csv", "--overlay", tmp_path / "o.mp4") == 0
    assert len(calls) == FRAMES
    assert all(c[:3] == [1, 1, 1] and c[3] > 50 for c in calls), calls  # one arc per line, numbers drawn


def test_video_source(seq, tmp_path, capsys):
    d, *_ = seq
    assert _track(d, "--out", tmp_path / "v.csv", source="run.mp4") == 0
    assert len(read_table(tmp_path / "v.csv")["frame"]) == FRAMES


def _refused(capsys, rc: int, *pieces: str) -> None:
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1, err
    for p in pieces:
        assert p in err, err


def test_bad_inputs(seq, tmp_path, capfd):
    """capfd: what reaches the process's stderr file descriptor is checked too (FFmpeg writes there)."""
    d, *_ = seq
    out = tmp_path / "out.csv"

    def refused(why: str, *extra, **files) -> None:
        _refused(capfd, _track(d, "--out", out, *extra, **files), why)

    (tmp_path / "text.mp4").write_text("not a video\n")
    refused("not a video OpenCV can read", source=tmp_path / "text.mp4")
    (tmp_path / "empty.mp4").write_bytes(b"")
    refused("not a video OpenCV can read", source=tmp_path / "empty.mp4")
    (tmp_path / "nothing").mkdir()
    refused("a folder with no image", source=tmp_path / "nothing")
    refused("SOURCE /dev/null: is a character device, not a video file or a folder of images", source="/dev/null")
    os.mkfifo(tmp_path / "pipe.mp4")  # never opened: a FIFO would block the reader
    refused("is a FIFO (named pipe), not a video file or a folder of images", source=tmp_path / "pipe.mp4")
    os.mkfifo(tmp_path / "pipe.yaml")
    refused(
        f"--calibration {tmp_path / 'pipe.yaml'}: is a FIFO (named pipe), not a calibration file",
        calibration=tmp_path / "pipe.yaml",
    )
    refused("missing.mp4: no such file or folder", source=tmp_path / "missing.mp4")
    # a frames folder with an entry named as an image that is none: refused before any frame is
    # tracked (it was skipped, renumbering the frames after it and the desired frame)
    for name, make, what in [
        ("fifo", lambda f: os.mkfifo(f), "is a FIFO (named pipe), not an image file"),
        ("zero", lambda f: os.symlink("/dev/zero", f), "is a symbolic link to a character device, not an image file"),
        ("dir", lambda f: f.mkdir(), "is a directory, not an image file"),
    ]:
        frames = tmp_path / f"frames_{name}"
        frames.mkdir()
        for k, src in enumerate(sorted((d / "frames").iterdir())[:3]):
            (frames / f"f{2 * k:03d}.png").write_bytes(src.read_bytes())
        make(frames / "f003.png")  # between the 2nd and 3rd frames
        refused(f"SOURCE {frames}: frame 2: {what}", source=frames)
    rc = main(["track", "", "--calibration", str(d / "cam.yaml"), "--lines", str(d / "lines.json")])
    _refused(capfd, rc, "SOURCE: empty name")
    refused("cannot read (File name too long)", source=tmp_path / ("a" * 300) / "x.mp4")
    big = {"xi": 1.0, "camera_matrix": np.eye(3).tolist(), "image_size": [400, 300]}
    (tmp_path / "big.yaml").write_text(json.dumps(big))
    refused(
        f"--calibration {tmp_path / 'big.yaml'}: calibrated for 400x300 px images", calibration=tmp_path / "big.yaml"
    )
    (tmp_path / "nan.yaml").write_text("xi: .nan\ncamera_matrix: [[280, 0, 159.5], [0, 281, 159.5], [0, 0, 1]]\n")
    refused(f"--calibration {tmp_path / 'nan.yaml'}: xi: must be a finite number", calibration=tmp_path / "nan.yaml")
    (tmp_path / "bad.yaml").write_text("xi: [1, 2\n")
    refused("not valid YAML", calibration=tmp_path / "bad.yaml")
    (tmp_path / "far.json").write_text(json.dumps([[[10, 10], [20, 20]], [[500, 10], [20, 20]]]))
    refused("line 1: point 1 (10, 10) px is outside the camera's field", lines=tmp_path / "far.json")
    (tmp_path / "one.json").write_text(json.dumps([[[100, 150], [100.2, 150.1]]]))
    refused("line 1: its points are less than 1 px apart", lines=tmp_path / "one.json")
    (tmp_path / "x.json").write_text(json.dumps([[[100, 150], [900, 150]]]))
    refused("point 2 (900, 150) px is outside the 320x320 image", lines=tmp_path / "x.json")
    lines = json.loads((d / "lines.json").read_text())["lines"]
    (tmp_path / "twice.json").write_text(json.dumps([lines[0]["points"], lines[1]["points"], lines[0]["points"][::-1]]))
    refused("--lines: line 3 is the same line as line 1", lines=tmp_path / "twice.json")
    (tmp_path / "typo.json").write_text(json.dumps({"lines": lines, "line": []}))
    refused("--lines: an unknown key, a string of 4 characters (expected: lines)", lines=tmp_path / "typo.json")
    (tmp_path / "typo2.json").write_text(json.dumps({"lines": [{**lines[0], "pionts": []}, *lines[1:]]}))
    refused(
        "--lines: line 1: an unknown key, a string of 6 characters (expected: points, name)",
        lines=tmp_path / "typo2.json",
    )
    (tmp_path / "junk.json").write_text("{")
    refused("junk.json: malformed JSON at line 1 column 2", lines=tmp_path / "junk.json")
    refused("--desired 12: SOURCE has 12 frames", "--desired", 12)
    assert not out.exists() and not list(tmp_path.glob(".*tmp*"))


def test_an_output_that_is_an_input_is_refused(seq, tmp_path, capsys):
    """--out or --overlay naming SOURCE, the calibration or the lines file: refused before any frame is
    read, the input untouched (it was once replaced by the features, or the video by its overlay)."""
    d, *_ = seq
    for name in ("run.mp4", "lines.json"):
        (tmp_path / name).write_bytes((d / name).read_bytes())
    (tmp_path / "cam.json").write_bytes((d / "cam.yaml").read_bytes())
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    cases = [
        (["--out", tmp_path / "lines.json"], "--out", "is the lines file"),
        (["--out", tmp_path / "cam.json"], "--out", "is the calibration file"),
        (["--overlay", tmp_path / "run.mp4"], "--overlay", "is the SOURCE"),
    ]
    for extra, option, words in cases:
        rc = _track(tmp_path, *extra, source="run.mp4", calibration="cam.json")
        _refused(capsys, rc, f"{option} {extra[1]}: {words}", "(it would be overwritten)")
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_a_lost_line_reports_its_frame_and_keeps_the_frames_before(seq, tmp_path, capsys):
    d, *_ = seq
    frames = tmp_path / "frames"
    frames.mkdir()
    for k, f in enumerate(sorted((d / "frames").glob("*.png"))):
        img = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE)
        cv2.imwrite(str(frames / f.name), img if k < 4 else np.full_like(img, 128))
    out = tmp_path / "lost.csv"
    rc = _track(d, "--out", out, source=frames)
    # the footage is named, not --lines (the lines file is not at fault)
    _refused(
        capsys,
        rc,
        f"error: SOURCE {frames}: line 1 lost at frame 4 (0 good sites < 10); frames 0-3 tracked, written to",
    )
    table = read_table(out)
    assert table["frame"].tolist() == [0, 1, 2, 3]
    assert np.all(np.isnan(table["vx"]))  # the desired frame (the last) was never tracked


def _cli(*args, cwd, timeout: float = 120, **kw) -> subprocess.CompletedProcess:
    """``python -m paraservo_viz ARGS`` in its own process: a crash (OpenCV's, on a name), a hang
    (FFmpeg on a FIFO) or OpenCV's limits (read when it loads) are that process's, not the tests'."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONDONTWRITEBYTECODE": "1"}
    cmd = [sys.executable, "-m", "paraservo_viz", *map(str, args)]
    try:
        return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, **kw)
    except subprocess.TimeoutExpired:
        pytest.fail(f"hung: {args}")


def _frame_count(path: Path) -> int:
    """The frames of the MP4 ``path``, read through an ASCII name (OpenCV crashes on others)."""
    check = path.with_name("check.mp4")
    os.replace(path, check)
    cap = cv2.VideoCapture(str(check))
    n = 0
    while cap.read()[0]:
        n += 1
    check.unlink()
    return n


def test_names_opencv_cannot_take(seq, tmp_path):
    """A SOURCE, or an --overlay folder, whose path is not UTF-8 crashed OpenCV (exit 139, nothing
    said): one line, exit 2. An --overlay file name that is not UTF-8, or of 244 bytes (its
    temporary name was longer, "File name too long"), is written: OpenCV writes a short ASCII
    temporary name, renamed to it."""
    d, *_ = seq
    given = ["--calibration", d / "cam.yaml", "--lines", d / "lines.json"]
    shutil.copy(d / "run.mp4", tmp_path / os.fsdecode(b"vid\xff.mp4"))
    r = _cli("track", os.fsdecode(b"vid\xff.mp4"), *given, cwd=tmp_path)
    assert (r.returncode, r.stderr) == (2, "error: SOURCE vid\\udcff.mp4: the path is not UTF-8 text, so OpenCV "
                                           "cannot open it (rename it)\n"), r  # fmt: skip
    folder = tmp_path / os.fsdecode(b"dir\xff")
    folder.mkdir()
    r = _cli("track", d / "frames", *given, "--overlay", folder / "o.mp4", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r
    assert "--overlay " in r.stderr and "its folder's path is not UTF-8 text, so OpenCV cannot write there" in r.stderr
    assert not any(folder.iterdir())
    for name in (os.fsdecode(b"ov\xff.mp4"), "o" * 240 + ".mp4"):
        r = _cli("track", d / "frames", *given, "--overlay", name, cwd=tmp_path)
        assert r.returncode == 0 and r.stderr == "", r
        assert _frame_count(tmp_path / name) == FRAMES
    assert not list(tmp_path.glob(".paraservo-*"))


def test_ffmpeg_opens_only_the_file_given(seq, tmp_path):
    """A regular SOURCE file that made FFmpeg open other files (a concat list, a playlist, an image
    name pattern: OpenCV's image-sequence backend read those too) hung on the FIFO they named:
    refused at once, one line. A real MP4 is read whatever its name (``pipe:0`` was read as stdin)."""
    d, *_ = seq
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "list.ffconcat").write_text("ffconcat version 1.0\nfile fifo\n")
    (tmp_path / "list.m3u8").write_text("#EXTM3U\n#EXT-X-TARGETDURATION:10\n#EXTINF:10,\nfifo\n#EXT-X-ENDLIST\n")
    (tmp_path / "pat").mkdir()
    for name in ("x%03d.png", "x000.png"):
        shutil.copy(d / "frames" / "f000.png", tmp_path / "pat" / name)
    os.mkfifo(tmp_path / "pat" / "x001.png")
    given = ["--calibration", d / "cam.yaml", "--lines", d / "lines.json"]
    for source in ("list.ffconcat", "list.m3u8", "pat/x%03d.png"):
        r = _cli("track", source, *given, cwd=tmp_path, timeout=60)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r
        assert r.stderr.startswith(f"error: SOURCE {source}: not a video OpenCV can read (a container such as MP4"), r
    for name in ("pipe:0", "v%03d.mp4"):
        shutil.copy(d / "run.mp4", tmp_path / name)
        r = _cli("track", name, *given, cwd=tmp_path, stdin=subprocess.DEVNULL)
        assert r.returncode == 0 and r.stdout.startswith(f"tracked 3 lines over {FRAMES} frames"), r
    assert "protocol_whitelist;file" in os.environ["OPENCV_FFMPEG_CAPTURE_OPTIONS"]  # set by paraservo_viz.imaging


def test_a_video_larger_than_any_camera_is_refused_from_its_header(seq, tmp_path, capsys, monkeypatch):
    from paraservo_viz.imaging import tracker_footage

    monkeypatch.setattr(tracker_footage, "MAX_DECODED_SIDE", 300)
    d, *_ = seq
    _refused(capsys, _track(d, source="run.mp4"), "run.mp4: the frames are 320x320 px, over the 300 px a side")


def test_a_decompression_bomb_frame_is_refused_before_decoding(seq, tmp_path):
    """A 261 KB PNG of 16384 x 16384 px in the frames folder was decoded whole (268 MB; QA's 30000 px
    one: 11 s, 1.8 GB) before its size was checked: refused from its header (OpenCV's limits, set
    by paraservo_viz.imaging before OpenCV loads)."""
    d, *_ = seq
    (tmp_path / "bomb").mkdir()
    png_bomb(tmp_path / "bomb" / "f000.png", 16384)
    cmd = [sys.executable, "-m", "paraservo_viz", "track", "bomb", "--calibration", str(d / "cam.yaml")]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    code, peak, err = peak_rss_mb([*cmd, "--lines", str(d / "lines.json")], timeout=120, cwd=tmp_path, env=env)
    assert code == 2 and err == "error: SOURCE bomb: frame 0 is over 8192x8192 px (not decoded), larger than " \
                                "any camera's image\n", err  # fmt: skip
    assert peak < 200, peak


def test_an_overlay_that_cannot_be_written_whole_is_an_error_and_leaves_nothing(seq, tmp_path):
    """OpenCV's writer reports no failed write: a full disk gave exit 0 and a truncated, unplayable
    MP4. Here a file size limit (RLIMIT_FSIZE, in the command's process only: its writes past 8 KB
    fail, as on a full disk; Python ignores SIGXFSZ): exit 2, one line naming --overlay, no file."""
    d, *_ = seq

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (8192, 8192))

    out = tmp_path / "o.mp4"
    r = _cli("track", d / "frames", "--calibration", d / "cam.yaml", "--lines", d / "lines.json", "--overlay", out,
             cwd=tmp_path, preexec_fn=limit)  # fmt: skip
    assert r.returncode == 2 and r.stdout == "", r
    assert r.stderr == f"error: --overlay {out}: cannot write (a write error, a full disk or a file size limit: 0 of " \
                       f"{FRAMES} frames read back); nothing written\n", r  # fmt: skip
    assert list(tmp_path.iterdir()) == []


def test_an_overlay_through_a_symbolic_link_replaces_its_target(seq, tmp_path, capsys):
    """As --out: the link is kept, its target replaced (with the target's permissions)."""
    d, *_ = seq
    target, link = tmp_path / "target.mp4", tmp_path / "link.mp4"
    target.write_bytes(b"old")
    target.chmod(0o640)
    link.symlink_to("target.mp4")
    assert _track(d, "--overlay", link) == 0
    assert link.is_symlink() and os.readlink(link) == "target.mp4"
    assert target.stat().st_mode & 0o777 == 0o640 and _frame_count(target) == FRAMES


def test_a_lines_file_is_read_strictly(seq, tmp_path, capsys):
    """Numbers a float cannot hold (a 400-digit integer: "internal error: OverflowError"; 5000 digits:
    Python's int parser limit, ValueError), NaN, infinities, non-numbers: one line naming the
    point's key path, the value described, never quoted; a key given twice (the last one was used)."""
    d, *_ = seq
    lines = json.loads((d / "lines.json").read_text())["lines"]

    def with_value(text: str, nested: bool = True) -> str:
        data = [{**ln, "points": [list(p) for p in ln["points"]]} for ln in lines]
        data[1]["points"][0][1] = "VALUE"
        doc = {"lines": data} if nested else [ln["points"] for ln in data]
        return json.dumps(doc).replace('"VALUE"', text)

    big = "3" * 400
    cases = [
        (with_value(big), "lines[1].points[0]: v must be a finite number (px), got a 400-digit integer"),
        (with_value("7" * 5000), "lines[1].points[0]: v must be a finite number (px), got a 5000-digit integer"),
        (with_value("NaN"), "lines[1].points[0]: v must be a finite number (px), got nan"),
        (with_value("-Infinity"), "lines[1].points[0]: v must be a finite number (px), got -inf"),
        (with_value("1e400"), "lines[1].points[0]: v must be a finite number (px), got inf"),
        (with_value('"sk-secret"'), "lines[1].points[0]: v must be a finite number (px), got a string of 9 characters"),
        (with_value("true"), "lines[1].points[0]: v must be a finite number (px), got true"),
        (with_value("NaN", nested=False), "--lines: [1][0]: v must be a finite number (px), got nan"),
        (with_value("[1, 2]"), "lines[1].points[0]: v must be a finite number (px), got [1, 2]"),
        (json.dumps({"lines": lines})[:-1] + ', "lines": []}', 'a key appears twice in one object ("lines")'),
        ('{"lines": [{"_note": 1, "_note": 2, ' + json.dumps(lines[0])[1:] + "]}",
         "a key appears twice in one object (a string of 5 characters)"),
    ]  # fmt: skip
    for k, (text, words) in enumerate(cases):
        (tmp_path / f"l{k}.json").write_text(text)
        rc = _track(d, lines=tmp_path / f"l{k}.json")
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and err.startswith("error: --lines") and words in err, err
        assert big[:50] not in err and "sk-secret" not in err and "_note" not in err
    (tmp_path / "p3.json").write_text(json.dumps({"lines": [{"points": [[125, 100, 1], [177, 133]]}, *lines[1:]]}))
    _refused(capsys, _track(d, lines=tmp_path / "p3.json"), "--lines: lines[0].points[0]: must be [u, v], two numbers")
