"""The table of bad scenario inputs shared by the scenario-file, CLI, app and browser tests; a PNG
decompression bomb (a texture, a frame)."""

from __future__ import annotations

import json
import struct
import zlib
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


class _Delete:
    """A key to delete (its repr names it: the same test ids in every process, as pytest-xdist needs)."""

    def __repr__(self) -> str:
        return "DELETE"


DELETE = _Delete()
NAN = float("nan")
#: A 400-digit integer: json parses it to a Python int that no float can hold.
HUGE = 10**399
K_PAPER = [[6000, 0, 399.5], [0, 6000, 399.5], [0, 0, 1]]


def _k(i, j, v):
    K = [row[:] for row in K_PAPER]
    K[i][j] = v
    return K


# (change, expected key path in the message, expected words)
BAD = [
    ((("version",), 3), "version", "must be a format version this program reads (1, 2), got 3"),
    ((("version",), DELETE), "version", "missing"),
    ((("camera", "p"), 0), "camera.p", "> 0"),
    ((("camera", "p"), -0.1), "camera.p", "> 0"),
    ((("camera", "p"), "big"), "camera.p", "must be a number"),
    ((("camera", "p"), DELETE), "camera.p", "missing"),
    ((("camera", "K"), [[1, 0], [0, 1]]), "camera.K", "3x3"),
    ((("camera", "K"), [[300, 0, 400], [0, 0, 400], [0, 0, 1]]), "camera.K[1][1]", "singular"),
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
    # n = 0: a line through the world origin (valid in itself); seen from the initial pose its
    # interpretation plane holds the mirror axis (the camera-frame check; issue 19)
    (
        (("lines", 0, "n"), [0, 0, 0]),
        "initial_pose or lines[0]",
        "line 1: interpretation plane contains the mirror axis",
    ),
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
    ((("control", "dt"), 0), "control.dt", "[1e-06, 1] s"),
    ((("control", "dt"), 100), "control.dt", "[1e-06, 1] s"),
    ((("control", "interaction"), "median"), "control.interaction", "current, desired, mean"),
    ((("noise", "pixels"), -1), "noise.pixels", "[0, 50]"),
    ((("noise", "pixels"), 1e6), "noise.pixels", "[0, 50]"),
    ((("noise", "seed"), 1.5), "noise.seed", "integer"),
    ((("stop", "max_steps"), 0), "stop.max_steps", "1.."),
    # issue 11: numbers out of any real sensor's range, huge integers (key path and reason)
    ((("camera", "p"), 1e300), "camera.p", "[0.0001, 1] m"),
    ((("camera", "p"), 1e-300), "camera.p", "[0.0001, 1] m"),
    ((("camera", "p"), HUGE), "camera.p", "400-digit integer is too large"),
    ((("camera", "K"), _k(0, 0, 1e-320)), "camera.K[0][0]", "horizon circle"),
    ((("camera", "K"), _k(1, 1, 1e9)), "camera.K[1][1]", "horizon circle"),
    ((("camera", "K"), _k(0, 1, 1e308)), "camera.K[0][1]", "skew"),
    ((("camera", "K"), _k(0, 2, 1e6)), "camera.K[0][2]", "principal point"),
    ((("camera", "K"), _k(1, 2, -5000)), "camera.K[1][2]", "principal point"),
    ((("camera", "K"), _k(0, 0, HUGE)), "camera.K", "400-digit integer is too large"),
    ((("camera", "image_size"), [HUGE, 800]), "camera.image_size", "integers"),
    ((("camera", "image_size"), [10**300, 800]), "camera.image_size", "16..8192"),
    ((("camera", "rim_ratio"), 1e300), "camera.rim_ratio", "(blind_ratio, 10]"),
    ((("camera", "rim_ratio"), 0.1), "camera.rim_ratio", "(blind_ratio, 10]"),
    ((("camera", "blind_ratio"), 2.0), "camera.blind_ratio", "[0, 1)"),
    ((("camera", "blind_ratio"), -0.5), "camera.blind_ratio", "[0, 1)"),
    ((("initial_pose",), [1e308, 0, 1, 0, 0, 0]), "initial_pose", "over 1 km"),
    ((("desired_pose",), [0, 0, HUGE, 0, 0, 0]), "desired_pose", "400-digit integer is too large"),
    ((("control", "dt"), 1e-300), "control.dt", "[1e-06, 1] s"),
    ((("control", "dt"), HUGE), "control.dt", "too large"),
    ((("control", "gain"), HUGE), "control.gain", "too large"),
    (
        (("control", "gain"), {"gain_at_zero": 1e308, "gain_at_infinity": 0.4, "slope_at_zero": 30}),
        "control.gain.gain_at_zero",
        "(0, 1000] 1/s",
    ),
    (
        (("control", "gain"), {"gain_at_zero": 4, "gain_at_infinity": 0.4, "slope_at_zero": 1e300}),
        "control.gain.slope_at_zero",
        "(0, 1e+06] 1/s",
    ),
    ((("stop", "tolerance"), 1e3), "stop.tolerance", "[0, 1]"),
    ((("stop", "tolerance"), HUGE), "stop.tolerance", "too large"),
    ((("stop", "max_steps"), HUGE), "stop.max_steps", "integer"),
    ((("stop", "max_steps"), 10**300), "stop.max_steps", "1..10000000, got a 301-digit integer"),
    ((("stop", "settle"), "yes"), "stop.settle", "must be true or false, got a string of 3 characters"),
    ((("stop", "settle"), 1), "stop.settle", "must be true or false, got 1"),
    ((("noise", "seed"), HUGE), "noise.seed", "integer"),
    ((("noise", "seed"), 10**300), "noise.seed", "0..9223372036854775807, got a 301-digit integer"),
    ((("noise", "points_per_line"), 10**300), "noise.points_per_line", "3..10000"),
    ((("noise", "pixels"), HUGE), "noise.pixels", "too large"),
    ((("version",), HUGE), "version", "must be a format version this program reads (1, 2), got a 400-digit integer"),
    ((("lines", 0, "n"), [0, 0, HUGE]), "lines[0].n", "too large"),
    ((("lines", 0, "n"), [0, 0, -1e5]), "lines[0].n", "over 1000 m"),
    ((("lines", 1), {"points": [[1e308, 0, 0], [0, 1, 0]]}), "lines[1].points", "over 1000 m"),
    ((("lines", 2), {"points": [[0, 0, 1], [0, 0, 1]]}), "lines[2].points", "equal"),
    # issue 11: control characters in the name; a key with a newline stays on one line
    ((("name",), "evil\x1b[2J\x1b[31mred"), "name", "control character \\x1b"),
    ((("name",), "two\nlines"), "name", "control character \\n"),
    ((("name",), "rtl\u202eoverride"), "name", "control character \\u202e"),
    ((("camera", "bad\nkey"), 1), "camera.bad\\nkey", "unknown key"),
    # issue 11: the scenario's own geometry leaves a line without an image: the keys that decide it
    ((("camera", "rim_ratio"), 0.2), "camera.rim_ratio/blind_ratio, desired_pose or lines[0]", "no visible image"),
    ((("initial_pose",), [1, 0, 0, 0, 0, 0]), "initial_pose or lines[0]", "line 1: passes through the mirror focus"),
    ((("initial_pose",), [1, 0, 1, 0, 0, 0]), "initial_pose or lines[0]", "mirror axis (n_z = 0)"),
    # a short segment straight ahead of the desired camera, 10 m away: in its blind centre
    (
        (("lines", 1), {"points": [[-2.8489, 3.936, 7.4629], [-2.5082, 3.8204, 7.6378]]}),
        "camera.rim_ratio/blind_ratio, desired_pose or lines[1]",
        "line 2: has no visible image",
    ),
]


def png_bomb(path: Path, side: int) -> Path:
    """A valid grey PNG of ``side`` x ``side`` px, all black, at ``path``: a decompression bomb (16384 px:
    261 KB on disk, 268 MB of pixels decoded, 805 MB as a colour texture)."""
    z = zlib.compressobj(9)
    block = bytes(side + 1) * 64  # 64 rows, each a filter byte (0) and its pixels
    body = b"".join(z.compress(block) for _ in range(side // 64)) + z.compress(bytes(side + 1) * (side % 64))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", side, side, 8, 0, 0, 0, 0)  # 8-bit grey, no interlace
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", body + z.flush()) + chunk(b"IEND", b"")
    )
    return path
