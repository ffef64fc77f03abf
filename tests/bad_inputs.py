"""The table of bad scenario inputs shared by the scenario-file, CLI, app and browser tests."""

from __future__ import annotations

import json
from pathlib import Path

ASSET = Path(__file__).resolve().parents[1] / "assets" / "paper_scenario.json"


def base() -> dict:
    """The paper's scenario file as a JSON object (a fresh copy)."""
    return json.loads(ASSET.read_text())


def set_key(d, path, value):
    *head, last = path
    for k in head:
        d = d[k]
    if value is DELETE:
        del d[last]
    else:
        d[last] = value


DELETE = object()
NAN = float("nan")

# (change, expected key path in the message, expected words)
BAD = [
    ((("version",), 2), "version", "unsupported format version"),
    ((("version",), DELETE), "version", "missing"),
    ((("camera", "p"), 0), "camera.p", "> 0"),
    ((("camera", "p"), -0.1), "camera.p", "> 0"),
    ((("camera", "p"), "big"), "camera.p", "must be a number"),
    ((("camera", "p"), DELETE), "camera.p", "missing"),
    ((("camera", "K"), [[1, 0], [0, 1]]), "camera.K", "3x3"),
    ((("camera", "K"), [[300, 0, 400], [0, 0, 400], [0, 0, 1]]), "camera.K", "singular"),
    ((("camera", "K"), [[300, 0, 400], [3, 300, 400], [0, 0, 1]]), "camera.K", "upper triangular"),
    ((("camera", "image_size"), [0, 800]), "camera.image_size", "16..8192"),
    ((("camera", "image_size"), [100000, 800]), "camera.image_size", "16..8192"),
    ((("camera", "image_size"), "800x800"), "camera.image_size", "integers"),
    ((("camera", "zoom"), 2), "camera.zoom", "unknown key"),
    ((("lines",), []), "lines", "at least 3"),
    ((("lines",), "three"), "lines", "array of lines"),
    ((("lines", 0, "u"), [0, 0, 0]), "lines[0].u", "zero vector"),
    ((("lines", 0, "u"), [0, 2, 0]), "lines[0].u", "unit vector"),
    ((("lines", 0, "u"), [0, NAN, 0]), "lines[0].u", "NaN"),
    ((("lines", 0, "n"), [0, 0, 0]), "lines[0].n", "focus"),
    ((("lines", 0, "n"), [0, 0.5, -1]), "lines[0]", "u.n"),
    ((("lines", 0, "n"), [0, 0]), "lines[0].n", "3 numbers"),
    ((("lines", 0), {"points": [[1, 2, 3], [1, 2, 3]]}), "lines[0].points", "equal"),
    ((("lines", 1), {"n": [0, 0, -1], "u": [0, 1, 0]}), "lines[1]", "same line as lines[0]"),
    ((("lines", 2), {"n": [0, 0, 1], "u": [0, -1, 0]}), "lines[2]", "same line as lines[0]"),
    ((("initial_pose",), [0, 0, 1, 0, 0]), "initial_pose", "6 numbers"),
    ((("initial_pose",), [0, 0, 1, 4.0, 0, 0]), "initial_pose", "exceeds pi"),
    ((("desired_pose",), [0, 0, NAN, 0, 0, 0]), "desired_pose", "NaN"),
    ((("desired_pose",), DELETE), "desired_pose", "missing"),
    ((("control", "gain"), -1), "control.gain", "(0, 1000]"),
    ((("control", "gain"), 1e9), "control.gain", "(0, 1000]"),
    ((("control", "gain"), True), "control.gain", "must be a number"),
    ((("control", "dt"), 0), "control.dt", "(0, 1]"),
    ((("control", "dt"), 100), "control.dt", "(0, 1]"),
    ((("control", "interaction"), "median"), "control.interaction", "current, desired, mean"),
    ((("noise", "pixels"), -1), "noise.pixels", "[0, 50]"),
    ((("noise", "pixels"), 1e6), "noise.pixels", "[0, 50]"),
    ((("noise", "seed"), 1.5), "noise.seed", "integer"),
    ((("stop", "max_steps"), 0), "stop.max_steps", "1.."),
]
