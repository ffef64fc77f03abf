"""The scenario's ``scene`` and ``imaging`` keys: parsing, saving, and every bad input of issue 21
(textures missing, corrupt, a directory, over 64 MB; quads not planar, not convex, NaN corners,
10^6 quads) as one line, exit 2, nothing written."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from bad_inputs import png_bomb
from peak_rss import peak_rss_mb

from paraservo_viz import Scenario
from paraservo_viz.cli import main
from paraservo_viz.core.camera import ParaCatadioptricCamera
from paraservo_viz.core.scene import Scene
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.errors import ScenarioError
from paraservo_viz.imaging.camera_image import CameraRenderer
from paraservo_viz.scenario import load_scenario, scenario_from_dict, scenario_from_json
from paraservo_viz.scenario.scene_config import (
    AUTO_STRIP_PX,
    AUTO_STRIP_RANGE_M,
    MAX_QUADS,
    MAX_TEXTURE_BYTES,
    scene_of,
)

SQUARE = [[-1.0, -1.0, 0.5], [1.0, -1.0, 0.5], [1.0, 1.0, 0.5], [-1.0, 1.0, 0.5]]
DART = [[0.0, 0.0, 0.5], [2.0, 0.0, 0.5], [0.5, 0.5, 0.5], [0.0, 2.0, 0.5]]  # concave at its third corner


def scenario_dict(scene=None, imaging=None) -> dict:
    d = {**Scenario.paper().to_dict(), "version": 2}
    if scene is not None:
        d["scene"] = scene
    if imaging is not None:
        d["imaging"] = imaging
    return d


def one_quad(**quad) -> dict:
    return {"quads": [{"corners": SQUARE, **quad}], "background": 0.3}


def write(tmp_path: Path, d: dict, name: str = "s.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(d))
    return p


def test_a_scene_and_imaging_key_load_and_save(tmp_path: Path) -> None:
    png = tmp_path / "tex.png"
    cv2.imwrite(str(png), (np.random.default_rng(0).uniform(0, 255, (32, 32, 3))).astype(np.uint8))
    scene = {
        "quads": [
            {"corners": SQUARE, "albedo": 0.4, "texture": "checker", "texture_scale": 0.2},
            {"corners": [[-1, -1, 0.6], [1, -1, 0.6], [1, 1, 0.7], [-1, 1, 0.7]], "texture": "tex.png"},
        ],
        "background": 0.25,
    }
    imaging = {"noise": 1.5, "blur_px": 0, "jpeg_quality": 80, "supersample": 3, "seed": 7}
    sc = load_scenario(write(tmp_path, scenario_dict(scene, imaging)))
    assert isinstance(sc.scene, Scene) and len(sc.scene.quads) == 2 and sc.scene.background == 0.25
    assert sc.scene.quads[1].texture_path == str(png.resolve())
    assert sc.imaging.noise == 1.5 and sc.imaging.jpeg_quality == 80 and sc.imaging.vignetting == 0.2
    again = scenario_from_json(sc.to_json(), base_dir=tmp_path)
    assert again.to_dict()["scene"] == sc.to_dict()["scene"] and again.imaging == sc.imaging
    assert CameraRenderer(sc).render(np.eye(4)).shape == (800, 800)


def test_auto_scene_is_saved_as_auto_and_a_scenario_without_one_writes_none() -> None:
    sc = scenario_from_dict(scenario_dict("auto"))
    assert sc.scene == "auto" and sc.to_dict()["scene"] == "auto"
    assert "scene" not in Scenario.paper().to_dict() and Scenario.paper().to_dict()["version"] == 1


BAD = [
    # (scene, imaging, version, key named, words)
    ("auto", None, 1, "scene", "format version 2"),
    ("room", None, 2, "scene", "a string of 4 characters"),
    ({"quads": []}, None, 2, "scene.quads", "non-empty"),
    ({"quads": [{"corners": SQUARE}], "floor": 1}, None, 2, "scene.floor", "unknown key"),
    (one_quad(albedo=1.5), None, 2, "scene.quads[0].albedo", "[0, 1]"),
    (one_quad(texture_scale=0), None, 2, "scene.quads[0].texture_scale", "[0.0001, 1000] m"),
    (one_quad(texture=3), None, 2, "scene.quads[0].texture", "or an image file"),
    (one_quad(shine=1), None, 2, "scene.quads[0].shine", "unknown key"),
    ({"quads": [{"corners": SQUARE[:3]}]}, None, 2, "scene.quads[0].corners", "4x3"),
    ({"quads": [{"corners": [*SQUARE[:3], [-1.0, 1.0, 0.9]]}]}, None, 2, "scene.quads[0].corners", "not planar"),
    ({"quads": [{"corners": DART}]}, None, 2, "corners", "not convex"),
    ({"quads": [{"corners": [[0, 0, 0.5], [1, 0, 0.5], [2, 0, 0.5], [3, 0, 0.5]]}]}, None, 2, "corners", "no area"),
    ({"quads": [{"corners": [[float("nan"), 0, 0], *SQUARE[1:]]}]}, None, 2, "corners", "NaN"),
    (None, {"noise": -1}, 2, "imaging.noise", "[0, 100]"),
    (None, {"supersample": 5}, 2, "imaging.supersample", "1..4"),
    (None, {"jpeg_quality": 0}, 2, "imaging.jpeg_quality", "1..100"),
    (None, {"seed": -1}, 2, "imaging.seed", "integer"),
    (None, {"exposure": 0}, 2, "imaging.exposure", "[0.01, 100]"),
    (None, {"gamma": 1}, 2, "imaging.gamma", "unknown key"),
    (None, {"noise": 1}, 1, "imaging", "format version 2"),
]


@pytest.mark.parametrize("scene, imaging, version, key, words", BAD)
def test_bad_scene_and_imaging_values(scene, imaging, version, key, words) -> None:
    d = {**scenario_dict(scene, imaging), "version": version}
    with pytest.raises(ScenarioError) as e:
        scenario_from_json(json.dumps(d), source="f.json")
    msg = str(e.value)
    assert msg.startswith("f.json: ") and key in msg and words in msg and "\n" not in msg, msg


def test_a_million_quads_is_refused_before_any_is_read() -> None:
    d = scenario_dict({"quads": [{}] * 10**6})
    with pytest.raises(ScenarioError, match=rf"scene.quads: at most {MAX_QUADS} quads, got 1000000"):
        scenario_from_dict(d)


def _texture_cases(tmp_path: Path) -> dict[str, tuple[str, str]]:
    """name -> (texture as typed, words of the message)."""
    (tmp_path / "adir").mkdir()
    (tmp_path / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n" + os.urandom(2000))
    (tmp_path / "empty.png").write_bytes(b"")
    with open(tmp_path / "huge.png", "wb") as f:  # sparse: 64 MB + 1 byte
        f.truncate(MAX_TEXTURE_BYTES + 1)
    return {
        "missing": ("nothere.png", "cannot read: No such file or directory"),
        "directory": ("adir", "is a directory, not a texture image file"),
        "corrupt": ("corrupt.png", "not an image OpenCV can decode"),
        "empty": ("empty.png", "is empty"),
        "over 64 MB": ("huge.png", f"over the {MAX_TEXTURE_BYTES >> 20} MiB limit"),
        "device": ("/dev/zero", "is a character device"),
    }


@pytest.mark.parametrize("case", ["missing", "directory", "corrupt", "empty", "over 64 MB", "device"])
def test_bad_texture_files_through_the_cli(tmp_path: Path, case: str, capfd) -> None:
    """One line, and only it: OpenCV's own log of a corrupt PNG ("[ERROR:0@0.6] global
    grfmt_png.cpp:296 readHeader ...") reached the process's stderr too (fd 2: capfd)."""
    texture, words = _texture_cases(tmp_path)[case]
    path = write(tmp_path, scenario_dict(one_quad(texture=texture)))
    out = tmp_path / "img.png"
    code = main(["render", "--style", "camera", "--scenario", str(path), "--out", str(out)])
    err = [ln for ln in capfd.readouterr().err.splitlines() if not ln.startswith("note:")]
    assert code == 2 and len(err) == 1 and err[0].startswith("error: ") and words in err[0], err
    assert "scene.quads[0].texture" in err[0] and texture not in err[0].split("texture")[-1]
    assert not out.exists()


def test_a_texture_bomb_is_refused_before_decoding(tmp_path: Path) -> None:
    """A 261 KB PNG of 16384 x 16384 px was decoded whole (805 MB as a colour texture; QA's 30000 px
    one: 21 s, 5.4 GB) before its size was checked: refused from its header in its own process
    (OpenCV reads its limits when it loads, after paraservo_viz.imaging set them)."""
    png_bomb(tmp_path / "bomb.png", 16384)
    path = write(tmp_path, scenario_dict(one_quad(texture="bomb.png")))
    cmd = [sys.executable, "-m", "paraservo_viz", "render", "--style", "camera", "--scenario", str(path)]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    code, peak, err = peak_rss_mb([*cmd, "--out", str(tmp_path / "img.png")], timeout=120, cwd=tmp_path, env=env)
    err = [ln for ln in err.splitlines() if not ln.startswith("note:")]
    why = "the texture image is over 8192x8192 px (not decoded): each side must be 2..4096"
    assert code == 2 and err == [f"error: scene.quads[0].texture: {why}"], err
    assert peak < 500, peak  # a render of this scenario: ~200 MB
    assert not (tmp_path / "img.png").exists()


def test_an_uploaded_scenario_may_not_name_a_texture_file(tmp_path: Path) -> None:
    cv2.imwrite(str(tmp_path / "t.png"), np.zeros((8, 8), np.uint8))
    text = json.dumps(scenario_dict(one_quad(texture=str(tmp_path / "t.png"))))
    with pytest.raises(ScenarioError, match="an uploaded scenario may not name a file"):
        scenario_from_json(text, source="upload.json")


@pytest.mark.parametrize(
    "scene",
    [
        {"quads": [{"corners": [*SQUARE[:3], [-1.0, 1.0, 0.9]]}]},
        {"quads": [{"corners": DART}]},
    ],
    ids=["not planar", "not convex"],
)
def test_bad_quads_through_the_cli(tmp_path: Path, scene, capsys) -> None:
    path = write(tmp_path, scenario_dict(scene))
    out = tmp_path / "img.png"
    assert main(["render", "--style", "camera", "--scenario", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "scene.quads[0].corners" in err[0] and not out.exists()


def test_nan_corners_in_a_file(tmp_path: Path, capsys) -> None:
    p = tmp_path / "nan.json"
    p.write_text(json.dumps(scenario_dict(one_quad())).replace("-1.0, -1.0, 0.5]", "NaN, -1.0, 0.5]", 1))
    assert main(["render", "--style", "camera", "--scenario", str(p), "--out", str(tmp_path / "o.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "scene.quads[0].corners" in err[0] and "NaN" in err[0]


@pytest.mark.parametrize("name", ["paper_corridor", "robot_table"])
def test_example_scenes_put_every_line_on_an_edge(name: str) -> None:
    """assets/scenes/: the paper's corridor and the robot's table; every line lies on a scene edge."""
    sc = load_scenario(Path(__file__).resolve().parents[2] / "assets" / "scenes" / f"{name}.json")
    r = CameraRenderer(sc)
    assert isinstance(sc.scene, Scene) and r.warnings == []
    ids = r.first_hit_ids(r_pose(sc))
    assert len(np.unique(ids)) >= 4  # several quads, the background and the unseen rim


def r_pose(sc: Scenario) -> np.ndarray:
    from paraservo_viz.core.se3 import pose_to_matrix

    return pose_to_matrix(sc.initial_pose)


def _strip_px(sc: Scenario) -> list[float]:
    """Each auto strip's width in the image [px] at the initial pose: the distance between the
    images of its two long edges' points nearest the camera (a strip is the 2nd of 3 quads a line)."""
    cMo = pose_to_matrix(sc.initial_pose)
    centre = -cMo[:3, :3].T @ cMo[:3, 3]
    out = []
    for q in scene_of(sc).quads[1::3]:
        A, B, C, D = q.corners  # A-B on the line, D-C the far edge
        s = np.clip((centre - A) @ (B - A) / ((B - A) @ (B - A)), 0.0, 1.0)
        P, Q = A + s * (B - A), D + s * (C - D)
        uv = sc.camera.project(np.array([cMo[:3, :3] @ X + cMo[:3, 3] for X in (P, Q)]))
        out.append(float(np.linalg.norm(uv[1] - uv[0])))
    return out


def test_auto_strips_are_a_few_pixels_wide_whatever_the_image_size() -> None:
    paper = Scenario.paper()
    K = [[2400.0, 0.0, 159.5], [0.0, 2400.0, 159.5], [0.0, 0.0, 1.0]]  # the paper's camera at 320 px
    small = paper.replace(camera=ParaCatadioptricCamera(image_size=(320, 320), K=K))
    for sc in (paper, small):
        widths = _strip_px(sc)
        assert np.allclose(widths, AUTO_STRIP_PX, rtol=0.1), widths
    # the same pixels: the 320 px image's strips are 800/320 times wider in metres (4 cm -> ~12 cm)
    metres = [[np.linalg.norm(q.corners[3] - q.corners[0]) for q in scene_of(sc).quads[1::3]] for sc in (paper, small)]
    assert np.allclose(np.divide(metres[1], metres[0]), 2.5, rtol=0.05), metres
    assert all(AUTO_STRIP_RANGE_M[0] < m < AUTO_STRIP_RANGE_M[1] for m in metres[0] + metres[1])
