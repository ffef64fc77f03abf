"""Scenario files: JSON, format version 1 (README "Scenario files"), read and validated.

Every invalid input raises :class:`~paraservo_viz.errors.ScenarioError` whose one-line message
names the file, the key path and the reason.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..control import INTERACTION_MODES, AdaptiveGain, ControlLaw
from ..core.camera import ParaCatadioptricCamera
from ..core.lines import Lines, lines_from_points, normalize_pluecker
from ..errors import ScenarioError
from .scenario import FORMAT_VERSION, MAX_FILE_BYTES, MAX_LINES, Scenario, check_pose
from .validate import numbers, short


def scenario_from_dict(d: Any) -> Scenario:
    """Validate and build a scenario from a version-1 JSON object (see README)."""
    return _from_dict(d)


def scenario_from_json(text: str | bytes, source: str = "scenario") -> Scenario:
    """Parse scenario JSON text; ``source`` prefixes error messages (e.g. the file name)."""
    try:
        return _from_dict(parse_json(text))
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc.where}" if exc.where else source, exc.why) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario file (at most 1 MiB)."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ScenarioError(str(p), f"file is {size} bytes, over the {MAX_FILE_BYTES} byte limit")
        data = p.read_bytes()
    except OSError as exc:
        raise ScenarioError(str(p), f"cannot read: {exc.strerror or exc}") from None
    return scenario_from_json(data, source=str(p))


def save_scenario(scenario: Scenario, path: str | Path) -> None:
    """Write ``scenario.to_json()`` to a file."""
    Path(path).write_text(scenario.to_json() + "\n")


def resolve_scenario(spec: str) -> Scenario:
    """``paper`` or a path to a JSON scenario file."""
    return Scenario.paper() if spec == "paper" else load_scenario(spec)


def parse_json(text: str | bytes) -> Any:
    """JSON text -> objects, refusing oversize input, non-UTF-8 bytes and duplicate keys."""
    if len(text) > MAX_FILE_BYTES:
        raise ScenarioError("", f"input is {len(text)} bytes, over the {MAX_FILE_BYTES} byte limit")
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ScenarioError("", f"not UTF-8 text (byte {exc.start}): is this a JSON file?") from None

    def no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in pairs:
            if k in out:
                raise ScenarioError(k, "key appears twice")
            out[k] = v
        return out

    try:
        return json.loads(text, object_pairs_hook=no_duplicates)
    except json.JSONDecodeError as exc:
        raise ScenarioError("", f"malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    except RecursionError:
        raise ScenarioError("", "JSON nested too deeply") from None


class _Obj:
    """A JSON object being read: typed getters with key paths, and a check for unknown keys."""

    def __init__(self, d: Any, where: str, keys: tuple[str, ...]) -> None:
        if not isinstance(d, dict):
            raise ScenarioError(where or "scenario", f"must be a JSON object, got {short(d)}")
        self.d, self.where = d, where
        for k in d:
            if k not in keys and not str(k).startswith("_") and k != "description":
                raise ScenarioError(self.at(k), f"unknown key (expected one of: {', '.join(keys)})")

    def at(self, k: str) -> str:
        return f"{self.where}.{k}" if self.where else k

    def get(self, k: str, default: Any = ..., required: bool = False) -> Any:
        if k not in self.d:
            if required or default is ...:
                raise ScenarioError(self.at(k), "missing required key")
            return default
        return self.d[k]

    def number(self, k: str, default: Any = ...) -> Any:
        if k not in self.d and default is not ...:
            return default
        v = self.get(k)
        return None if v is None and default is None else float(numbers(v, self.at(k), ()))

    def integer(self, k: str, default: Any = ...) -> int:
        v = self.get(k, default)
        if isinstance(v, float) and v.is_integer():
            v = int(v)
        if isinstance(v, bool) or not isinstance(v, int):
            raise ScenarioError(self.at(k), f"must be an integer, got {short(v)}")
        return v

    def sub(self, k: str, keys: tuple[str, ...]) -> _Obj:
        return _Obj(self.get(k, {}), self.at(k), keys)


def _from_dict(d: Any) -> Scenario:
    top = _Obj(
        d,
        "",
        ("version", "name", "camera", "lines", "initial_pose", "desired_pose", "control", "noise", "features", "stop"),
    )
    version = top.get("version", required=True)
    if version != FORMAT_VERSION or isinstance(version, bool):
        raise ScenarioError(
            "version", f"unsupported format version {short(version)} (this program reads version {FORMAT_VERSION})"
        )
    name = top.get("name", "custom")
    if not isinstance(name, str) or len(name) > 200:
        raise ScenarioError("name", "must be a string of at most 200 characters")

    cam = top.sub("camera", ("p", "K", "image_size", "rim_ratio", "blind_ratio"))
    K = cam.get("K", None)
    size = cam.get("image_size", [800, 800])
    if not (
        isinstance(size, list) and len(size) == 2 and all(isinstance(v, int) and not isinstance(v, bool) for v in size)
    ):
        raise ScenarioError("camera.image_size", f"must be [width, height] integers, got {short(size)}")
    camera = ParaCatadioptricCamera(
        p=cam.number("p"),
        K=None if K is None else numbers(K, "camera.K", (3, 3)),
        image_size=tuple(size),
        rim_ratio=cam.number("rim_ratio", 1.25),
        blind_ratio=cam.number("blind_ratio", 0.15),
    )

    raw_lines = top.get("lines", required=True)
    if not isinstance(raw_lines, list):
        raise ScenarioError("lines", f"must be an array of lines, got {short(raw_lines)}")
    if len(raw_lines) > MAX_LINES:
        raise ScenarioError("lines", f"at most {MAX_LINES} lines, got {len(raw_lines)}")
    lines = _lines_from_json(raw_lines)

    ctl = top.sub("control", ("gain", "dt", "interaction", "sv_threshold", "max_linear_speed", "max_angular_speed"))
    gain_raw = ctl.get("gain", 0.5)
    if isinstance(gain_raw, dict):
        g = _Obj(gain_raw, "control.gain", ("gain_at_zero", "gain_at_infinity", "slope_at_zero"))
        gain: float | AdaptiveGain = AdaptiveGain(
            gain_at_zero=g.number("gain_at_zero"),
            gain_at_infinity=g.number("gain_at_infinity"),
            slope_at_zero=g.number("slope_at_zero"),
        )
    else:
        gain = float(numbers(gain_raw, "control.gain", ()))
    mode = ctl.get("interaction", "current")
    if mode not in INTERACTION_MODES:
        raise ScenarioError("control.interaction", f"must be one of {', '.join(INTERACTION_MODES)}, got {short(mode)}")
    law = ControlLaw(
        gain=gain,
        interaction=mode,
        sv_threshold=ctl.number("sv_threshold", 1e-6),
        max_linear_speed=ctl.number("max_linear_speed", None),
        max_angular_speed=ctl.number("max_angular_speed", None),
    )
    noise = top.sub("noise", ("pixels", "seed", "points_per_line"))
    stop = top.sub("stop", ("tolerance", "max_steps"))
    return Scenario(
        lines=lines,
        camera=camera,
        initial_pose=check_pose(top.get("initial_pose", required=True), "initial_pose"),
        desired_pose=check_pose(top.get("desired_pose", required=True), "desired_pose"),
        control=law,
        dt=ctl.number("dt", 0.02),
        noise_px=noise.number("pixels", 0.0),
        seed=noise.integer("seed", 0),
        points_per_line=noise.integer("points_per_line", 50),
        feature_source=top.get("features", "analytic"),
        stop_tolerance=stop.number("tolerance", 1e-9),
        max_steps=stop.integer("max_steps", 5000),
        name=name,
    )


def _lines_from_json(raw: list[Any]) -> Lines:
    n_list, u_list, seg_list = [], [], []
    kinds = set()
    for i, item in enumerate(raw):
        at = f"lines[{i}]"
        if not isinstance(item, dict):
            raise ScenarioError(at, f"must be an object with n and u, or points, got {short(item)}")
        if "points" in item:
            _Obj(item, at, ("points",))
            pts = numbers(item["points"], f"{at}.points", (2, 3))
            n, u = lines_from_points(pts[:1], pts[1:], where="lines")
            n_list.append(n[0])
            u_list.append(u[0])
            seg_list.append(pts)
            kinds.add("points")
        else:
            o = _Obj(item, at, ("n", "u"))
            n_list.append(numbers(o.get("n", required=True), f"{at}.n", (3,)))
            u_list.append(numbers(o.get("u", required=True), f"{at}.u", (3,)))
            kinds.add("pluecker")
    if len(kinds) > 1:
        raise ScenarioError("lines", "mix of Pluecker lines and two-point segments: use one kind for all lines")
    if not n_list:
        raise ScenarioError("lines", "at least 3 lines are needed to control 6 DOF, got 0")
    n, u, notes = normalize_pluecker(np.array(n_list), np.array(u_list))
    segments = np.array(seg_list) if seg_list else None
    return Lines(n=n, u=u, segments=segments, corrections=tuple(notes))
