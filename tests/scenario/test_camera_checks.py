"""The camera checks the README promises, on every path (inline keys, hyperbolic mirror, OpenCV and
Kalibr calibration files; issue 19): a distortion that folds the image inside the field, a mirror
parameter outside the paracatadioptric camera's range, a number given as a YAML string."""

from __future__ import annotations

import copy
import json

import pytest
from bad_inputs import base

from paraservo_viz.core.unified import UnifiedCamera
from paraservo_viz.errors import ScenarioError
from paraservo_viz.scenario.scenario_file import load_scenario

KALIBR = """cam0:
  camera_model: omni
  intrinsics: [{xi}, {fu}, 300, 400, 400]
  distortion_model: radtan
  distortion_coeffs: [{k1}, 0.01, 0.0002, -0.0001]
  resolution: [800, 800]
"""
OPENCV = (
    "xi: 0.8\ncamera_matrix: [[300, 0, 400], [0, 300, 400], [0, 0, 1]]\ndistortion_coefficients: [{k1}, {k2}, 1, 1]\n"
)


def _load(tmp_path, camera: dict, calibration: str | None = None):
    if calibration is not None:
        (tmp_path / "cam.yaml").write_text(calibration)
    d = copy.deepcopy(base())
    d["version"] = 2
    d["camera"] = camera
    (tmp_path / "s.json").write_text(json.dumps(d))
    return load_scenario(tmp_path / "s.json")


def _refused(tmp_path, camera: dict, calibration: str | None = None) -> str:
    with pytest.raises(ScenarioError) as info:
        _load(tmp_path, camera, calibration)
    msg = str(info.value)
    assert "\n" not in msg
    return msg.split(": ", 1)[1]  # without the file name


@pytest.mark.parametrize(
    "camera, calibration, where",
    [
        ({"model": "unified", "xi": 0.8, "distortion": [1e6, 1e6, 1, 1]}, None, "camera.distortion"),
        ({"model": "hyperbolic", "d": 0.1, "p": 0.025, "distortion": [1e6, 1e6, 1, 1]}, None, "camera.distortion"),
        ({"calibration": "cam.yaml"}, KALIBR.format(xi=0.8, fu=300, k1="1.0e+300"), "camera.calibration.distortion"),
        ({"calibration": "cam.yaml"}, KALIBR.format(xi=0.8, fu=300, k1=-30), "camera.calibration.distortion"),
        ({"calibration": "cam.yaml"}, OPENCV.format(k1="1.0e+6", k2="1.0e+6"), "camera.calibration.distortion"),
    ],
)
def test_a_distortion_that_folds_the_field_is_refused(tmp_path, camera, calibration, where):
    msg = _refused(tmp_path, camera, calibration)
    assert msg.startswith(f"{where}: ") and "at normalised radius" in msg and "inside the field" in msg, msg


def test_a_real_distortion_still_loads_and_a_folding_one_is_refused_at_its_radius():
    UnifiedCamera(0.8, field_deg=100, distortion=(-0.08, 0.01, 1e-3, -5e-4))
    with pytest.raises(ScenarioError, match=r"folds the image at normalised radius 0\.8"):
        UnifiedCamera(1.0, distortion=(-0.5, 0.0, 0.0, 0.0))  # r (1 - 0.5 r^2): d/dr = 0 at r = 0.816
    UnifiedCamera(1.0, field_deg=70, distortion=(-0.5, 0.0, 0.0, 0.0))  # the fold beyond the field


@pytest.mark.parametrize(
    "camera, where, words",
    [
        ({"model": "hyperbolic", "d": 1e9, "p": 1e-9}, "camera.d", "must be in [0.0001, 10] m, got 1e+09"),
        ({"model": "hyperbolic", "d": 0.1, "p": 1e-9}, "camera.p", "must be in [0.0001, 1] m"),
        ({"model": "hyperbolic", "d": 0.1, "p": 5.0}, "camera.p", "must be in [0.0001, 1] m"),
        ({"p": 1e-9}, "camera.p", "must be in [0.0001, 1] m"),
    ],
)
def test_mirror_parameters_have_one_range(tmp_path, camera, where, words):
    msg = _refused(tmp_path, camera)
    assert msg.startswith(f"{where}: ") and words in msg, msg


@pytest.mark.parametrize(
    "calibration, where",
    [
        (KALIBR.format(xi=0.8, fu="'300'", k1=-0.05), "camera.calibration.intrinsics"),
        (KALIBR.format(xi="'0.8'", fu=300, k1=-0.05), "camera.calibration.intrinsics"),
        (KALIBR.format(xi=0.8, fu=300, k1="'-0.05'"), "camera.calibration.distortion_coeffs"),
        (KALIBR.format(xi=0.8, fu="true", k1=-0.05), "camera.calibration.intrinsics"),
        ("xi: '0.8'\ncamera_matrix: [[300, 0, 400], [0, 300, 400], [0, 0, 1]]\n", "camera.calibration.xi"),
        ("xi: 0.8\ncamera_matrix: [[300, 0, 400], [0, '300', 400], [0, 0, 1]]\n", "camera.calibration.camera_matrix"),
        ("xi: 0.8\ncamera_matrix: {rows: 3, cols: 3, dt: d, data: [300, 0, 400, 0, 300, 400, 0, 0, '1']}\n",
         "camera.calibration.camera_matrix"),
    ],
)  # fmt: skip
def test_a_number_given_as_a_string_is_refused(tmp_path, calibration, where):
    msg = _refused(tmp_path, {"calibration": "cam.yaml"}, calibration)
    assert msg.startswith(f"{where}: must be a number or a matrix of numbers, got "), msg


def test_a_yaml_number_without_a_dot_gets_a_hint(tmp_path):
    """YAML 1.1 reads 1e-3 (exponent, no dot) as text: the refusal says how to write it."""
    msg = _refused(
        tmp_path, {"calibration": "cam.yaml"}, "xi: 1e400\ncamera_matrix: [[300, 0, 400], [0, 300, 400], [0, 0, 1]]\n"
    )
    assert msg.startswith("camera.calibration.xi: must be a number or a matrix of numbers (YAML reads"), msg
    assert "write 1.0e-3), got a string of 5 characters" in msg and "1e400" not in msg, msg


def test_a_good_kalibr_file_loads(tmp_path):
    sc = _load(tmp_path, {"calibration": "cam.yaml"}, KALIBR.format(xi=0.8, fu=300, k1=-0.05))
    assert sc.camera.xi == 0.8 and sc.camera.K[0, 0] == 300


def test_an_image_size_given_as_strings_is_refused(tmp_path):
    calibration = KALIBR.format(xi=0.8, fu=300, k1=-0.05).replace(
        "resolution: [800, 800]", "resolution: ['800', '800']"
    )
    msg = _refused(tmp_path, {"calibration": "cam.yaml"}, calibration)
    assert msg.startswith("camera.calibration.image_size: must be [width, height]"), msg


def test_a_nul_in_a_calibration_path_is_one_line(tmp_path):
    msg = _refused(tmp_path, {"calibration": "cam\u0000.yaml"})
    assert "the file name holds a NUL character" in msg, msg


@pytest.mark.parametrize(
    "text, line",
    [
        ("%YAML:1.0\n---\nxi: 1.0\ncamera_matrix: [[300, 0, 400], [0, 300, 400], [0, 0, 1]]\nxi: 0.5\n", 5),
        ('{"xi": 1.0, "camera_matrix": [[300, 0, 400], [0, 300, 400], [0, 0, 1]],\n "xi": 0.5}', 2),
        ("cam0:\n  camera_model: omni\n  camera_model: pinhole\n", 3),
    ],
)
def test_a_key_given_twice_in_a_calibration_is_refused_with_its_line(tmp_path, text, line):
    """PyYAML keeps the last of two equal keys silently: refused as a scenario's duplicate keys are,
    naming the file's line (OpenCV's %YAML first line counted), never the key's text."""
    msg = _refused(tmp_path, {"calibration": "cam.yaml"}, text)
    assert msg.endswith(f"cam.yaml: a key at line {line} appears twice in its mapping"), msg
    assert "xi" not in msg.split("cam.yaml")[-1] and "camera_model" not in msg, msg


def test_an_integer_of_thousands_of_digits_in_a_calibration_is_one_line(tmp_path):
    """PyYAML's int() of a 5000-digit integer raised Python's ValueError (over 4300 digits): an
    internal error, in a scenario's calibration and in track's --calibration alike."""
    text = "%YAML:1.0\n---\nxi: " + "7" * 5000 + "\ncamera_matrix: [[300, 0, 400], [0, 300, 400], [0, 0, 1]]\n"
    msg = _refused(tmp_path, {"calibration": "cam.yaml"}, text)
    assert msg.endswith("cam.yaml: the integer at line 3 has over 4300 digits"), msg
