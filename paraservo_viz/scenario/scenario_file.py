"""Scenario files: JSON, format versions 1 and 2 (README "Scenario files"), read and validated.

Every invalid input raises :class:`~paraservo_viz.errors.ScenarioError` whose one-line message
names the file, the key path and the reason (control characters of file names and keys escaped).
Reads are bounded: only regular files, at most :data:`MAX_FILE_BYTES` bytes (a device such as
``/dev/zero``, a FIFO or a directory is refused before it is opened). A UTF-8 byte order mark is
accepted. Each line is either Pluecker ``{"n", "u"}`` (infinite) or ``{"points": [P1, P2]}`` (a
finite segment), mixed freely. The scenario's own geometry must give every line a usable image
at the initial and desired poses (else the message names the keys that decide it).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..control import INTERACTION_MODES, AdaptiveGain, ControlLaw
from ..control.law import MAX_GAIN
from ..core.camera import ParaCatadioptricCamera
from ..core.lines import Lines, lines_from_points, normalize_pluecker
from ..core.se3 import pose_to_matrix
from ..core.unified import CentralCamera
from ..errors import DegenerateGeometryError, ScenarioError
from ..inputs import DuplicateKeyError, describe, printable, read_input
from ..inputs import parse_json as inputs_parse_json
from ..sensors import camera_sensor
from .camera_config import camera_from_json
from .robot_config import RobotConfig, robot_from_json
from .scenario import (
    FORMAT_VERSIONS,
    MAX_FILE_BYTES,
    MAX_LINES,
    ROBOT_FORMAT_VERSION,
    Scenario,
    check_name,
    check_pose,
)
from .scene_config import image_keys_from_json
from .validate import check_range, numbers, parse_int


def scenario_from_dict(d: Any, upload: bool = False) -> Scenario:
    """Validate and build a scenario from a JSON object (see README); ``upload``: as
    :func:`scenario_from_json`."""
    return _from_dict(d, upload=upload)


def scenario_from_json(
    text: str | bytes,
    source: str = "scenario",
    base_dir: str | Path | None = None,
    upload: bool = False,
    urdfs: Mapping[str, str] | None = None,
) -> Scenario:
    """Parse scenario JSON text; ``source`` prefixes error messages (e.g. the file name, escaped);
    ``base_dir``: the folder relative paths (``robot.urdf``, ``camera.calibration``) are taken from
    (default: the working one). ``upload``: the text did not come from a file of this machine (a
    browser upload, a file's content): it may name no file (:data:`UPLOAD_NO_FILES`), only built-in
    robots and inline camera values, and a URDF the same user uploaded, by its file name in
    ``urdfs`` (file name -> path: the app's "upload URDF")."""
    try:
        return _from_dict(parse_json(text), None if base_dir is None else Path(base_dir), upload, urdfs)
    except ScenarioError as exc:
        src = printable(str(source))
        raise ScenarioError(f"{src}: {printable(exc.where)}" if exc.where else src, printable(exc.why)) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario file: a regular file of at most :data:`MAX_FILE_BYTES` bytes.

    A directory, device, FIFO or socket is refused (:func:`~paraservo_viz.inputs.read_input`), and
    so is an empty name (``Path("")`` would be the working folder).
    """
    if not str(path):
        raise ScenarioError("", "empty scenario file name (give 'paper' or a scenario JSON file)")
    p = Path(path)
    data = read_input(p, "scenario")
    return scenario_from_json(data, source=str(p), base_dir=p.parent)


def save_scenario(scenario: Scenario, path: str | Path) -> None:
    """Write ``scenario.to_json()`` to a file, atomically (complete or not at all)."""
    from ..outputs import atomic_write

    atomic_write(path, scenario.to_json() + "\n")


def resolve_scenario(spec: str) -> Scenario:
    """``paper`` or a path to a JSON scenario file."""
    return Scenario.paper() if spec == "paper" else load_scenario(spec)


def parse_json(text: str | bytes) -> Any:
    """JSON text -> objects, refusing oversize input, non-UTF-8 bytes and duplicate keys.

    A leading UTF-8 byte order mark is skipped. Integers too large for a float are parsed as
    :class:`~paraservo_viz.scenario.validate.HugeInt` (refused with their key path where they are used).
    The parse is :func:`paraservo_viz.inputs.parse_json`'s (every JSON reader's); a key given twice is
    named by its key (a scenario's keys are the program's own).
    """
    if len(text) > MAX_FILE_BYTES:
        raise ScenarioError("", f"input is {len(text)} bytes, over the {MAX_FILE_BYTES} byte limit")
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ScenarioError("", f"not UTF-8 text (byte {exc.start}): is this a JSON file?") from None
    try:
        return inputs_parse_json(text.removeprefix("\ufeff"), parse_int=parse_int)
    except DuplicateKeyError as exc:  # named by its key path: a scenario's keys are the program's own
        raise DuplicateKeyError(exc.key, exc.key, "key appears twice") from None


class _Obj:
    """A JSON object being read: typed getters with key paths, and a check for unknown keys."""

    def __init__(self, d: Any, where: str, keys: tuple[str, ...]) -> None:
        if not isinstance(d, dict):
            raise ScenarioError(where or "scenario", f"must be a JSON object, got {describe(d)}")
        self.d, self.where = d, where
        for k in d:
            if k not in keys and not str(k).startswith("_") and k != "description":
                raise ScenarioError(self.at(k), f"unknown key (expected one of: {', '.join(keys)})")

    def at(self, k: str) -> str:
        k = printable(str(k))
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
            raise ScenarioError(self.at(k), f"must be an integer, got {describe(v)}")
        return v

    def sub(self, k: str, keys: tuple[str, ...]) -> _Obj:
        return _Obj(self.get(k, {}), self.at(k), keys)


def _from_dict(
    d: Any, base_dir: Path | None = None, upload: bool = False, urdfs: Mapping[str, str] | None = None
) -> Scenario:
    top = _Obj(
        d,
        "",
        (
            "version", "name", "camera", "lines", "initial_pose", "desired_pose", "control", "noise", "features",
            "stop", "robot", "scene", "imaging",
        ),
    )  # fmt: skip
    version = top.get("version", required=True)
    if version not in FORMAT_VERSIONS or isinstance(version, bool):
        raise ScenarioError(
            "version",
            f"must be a format version this program reads ({', '.join(map(str, FORMAT_VERSIONS))}), "
            f"got {describe(version)}",
        )
    name = check_name(top.get("name", "custom"))
    robot = _robot_key(top, version, base_dir, upload, urdfs)

    camera, feature_set = _camera_key(top.get("camera", {}), version, base_dir, upload)

    raw_lines = top.get("lines", required=True)
    if not isinstance(raw_lines, list):
        raise ScenarioError("lines", f"must be an array of lines, got {describe(raw_lines)}")
    if len(raw_lines) > MAX_LINES:
        raise ScenarioError("lines", f"at most {MAX_LINES} lines, got {len(raw_lines)}")
    lines = _lines_from_json(raw_lines)

    ctl = top.sub("control", ("gain", "dt", "interaction", "sv_threshold", "max_linear_speed", "max_angular_speed"))
    gain_raw = ctl.get("gain", 0.5)
    if isinstance(gain_raw, dict):
        g = _Obj(gain_raw, "control.gain", ("gain_at_zero", "gain_at_infinity", "slope_at_zero"))
        params = {k: g.number(k) for k in ("gain_at_zero", "gain_at_infinity", "slope_at_zero")}
        for k, hi in (("gain_at_zero", MAX_GAIN), ("gain_at_infinity", MAX_GAIN), ("slope_at_zero", MAX_SLOPE)):
            check_range(params[k], g.at(k), 0.0, hi, open_low=True, unit="1/s")
        gain: float | AdaptiveGain = AdaptiveGain(**params)
    else:
        gain = float(numbers(gain_raw, "control.gain", ()))
    mode = ctl.get("interaction", "current")
    if mode not in INTERACTION_MODES:
        raise ScenarioError(
            "control.interaction", f"must be one of {', '.join(INTERACTION_MODES)}, got {describe(mode)}"
        )
    law = ControlLaw(
        gain=gain,
        interaction=mode,
        sv_threshold=ctl.number("sv_threshold", 1e-6),
        max_linear_speed=ctl.number("max_linear_speed", None),
        max_angular_speed=ctl.number("max_angular_speed", None),
    )
    noise = top.sub("noise", ("pixels", "seed", "points_per_line"))
    stop = top.sub("stop", ("tolerance", "max_steps", "settle"))
    sc = Scenario(
        lines=lines,
        camera=camera,
        initial_pose=(
            robot.initial_pose if robot else check_pose(top.get("initial_pose", required=True), "initial_pose")
        ),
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
        robot=robot,
        feature_set=feature_set,
        settle=stop.get("settle", False),
        **image_keys_from_json(top.d, version, base_dir),
    )
    check_images(sc)
    return sc


def _camera_key(raw: Any, version: Any, base_dir: Path | None, upload: bool) -> tuple[CentralCamera, str]:
    """The ``camera`` key: the camera (:func:`~.camera_config.camera_from_json`) and its
    ``feature_set`` (format version 2; default ``normal_ratio``; checked by the Scenario:
    :func:`~paraservo_viz.sensors.check_feature_set`)."""
    if not isinstance(raw, dict) or "feature_set" not in raw:
        return camera_from_json(raw, version, base_dir, upload), "normal_ratio"
    if version == 1:
        raise ScenarioError("camera.feature_set", 'needs format version 2 ("version": 2)')
    camera = camera_from_json({k: v for k, v in raw.items() if k != "feature_set"}, version, base_dir, upload)
    return camera, raw["feature_set"]


def _robot_key(
    top: _Obj, version: Any, base_dir: Path | None, upload: bool, urdfs: Mapping[str, str] | None
) -> RobotConfig | None:
    """The ``robot`` key (format version 2), or None; ``initial_pose`` is refused beside it."""
    if "robot" not in top.d:
        return None
    if version != ROBOT_FORMAT_VERSION:
        raise ScenarioError("version", f'a scenario with a "robot" key is format version {ROBOT_FORMAT_VERSION}')
    if "initial_pose" in top.d:
        raise ScenarioError("initial_pose", 'not allowed with "robot": the initial camera pose follows from robot.q0')
    return robot_from_json(top.d["robot"], base_dir, upload, urdfs)


def _lines_from_json(raw: list[Any]) -> Lines:
    """Lines given as Pluecker ``{"n", "u"}`` or two points ``{"points"}``, in any mix: the segments
    (N, 2, 3) hold NaN rows for the Pluecker lines (see :class:`~paraservo_viz.core.lines.Lines`)."""
    N = len(raw)
    n, u = np.zeros((N, 3)), np.zeros((N, 3))
    seg = np.full((N, 2, 3), np.nan)
    for i, item in enumerate(raw):
        at = f"lines[{i}]"
        if not isinstance(item, dict):
            raise ScenarioError(at, f"must be an object with n and u, or points, got {describe(item)}")
        if "points" in item:
            _Obj(item, at, ("points",))
            seg[i] = numbers(item["points"], f"{at}.points", (2, 3))
        else:
            o = _Obj(item, at, ("n", "u"))
            n[i] = numbers(o.get("n", required=True), f"{at}.n", (3,))
            u[i] = numbers(o.get("u", required=True), f"{at}.u", (3,))
    if not N:
        raise ScenarioError("lines", "at least 3 lines are needed to control 6 DOF, got 0")
    pts = np.flatnonzero(~np.isnan(seg[:, 0, 0]))
    if len(pts):
        n[pts], u[pts] = lines_from_points(seg[pts, 0], seg[pts, 1], where="lines", index=pts.tolist())
    n, u, notes = normalize_pluecker(n, u)
    return Lines(n=n, u=u, segments=seg if len(pts) else None, corrections=tuple(notes))


#: Adaptive gain slope at zero [1/s per unit of |L^+ e|]: at most this.
MAX_SLOPE = 1e6


def check_images(scenario: Scenario) -> None:
    """Refuse a scenario whose own geometry leaves a line without a usable image (omni camera) at
    the initial or the desired pose, naming the keys that decide it: the pose, the line and, for a
    line outside the mirror field or in the blind centre, ``camera.rim_ratio/blind_ratio`` (a
    unified camera: ``camera.field_deg/blind_deg``)."""
    sensor = camera_sensor("omni", scenario.camera, feature_set=scenario.feature_set)
    field_keys = (
        "rim_ratio/blind_ratio" if isinstance(scenario.camera, ParaCatadioptricCamera) else "field_deg/blind_deg"
    )
    for key, pose in (("desired_pose", scenario.desired_pose), ("initial_pose", scenario.initial_pose)):
        key = "robot.q0" if key == "initial_pose" and scenario.robot is not None else key
        cMo = pose_to_matrix(pose)
        n_c, u_c = scenario.lines.in_camera(cMo)
        try:
            sensor.check(n_c, u_c, scenario.lines.segments_in(cMo))
        except DegenerateGeometryError as exc:
            i = 0 if exc.index is None else exc.index
            keys = f"{key} or lines[{i}]"
            if "visible" in exc.why:
                keys = f"camera.{field_keys}, {keys}"
            raise ScenarioError(keys, f"line {i + 1}: {exc.why} at the {key.split('_')[0]} pose") from None
