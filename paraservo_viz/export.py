"""Export of recorded trajectories: CSV, JSON and NPZ holding the same numbers.

* CSV: one header row, one row per step: ``t``, pose ``tx..tuz`` (cMo), twist ``vx..wz``,
  features ``s{i}_x, s{i}_y`` (and ``s{i}_z`` for a sensor of 3 features per line: the unified
  camera's sphere features), errors ``e{i}_x, e{i}_y`` (``e{i}_z``) (lines numbered from 1, as in
  the images and messages), ``error_norm``, ``rank`` (an integer), ``cond``, ``gain``. The feature
  columns' units are the sensor's (:class:`~paraservo_viz.sensors.FeatureUnits`: 1/m for the
  paper's camera, 1 for the unified camera's, rho [1] and theta [rad] for the perspective one),
  given with the definition in the metadata's ``units``, ``features`` and ``units_note``. Floats are written
  with 17 significant digits, so they read back bit for bit. With an arm, ``q1..qn`` [rad or m] and
  ``qdot1..qdotn`` [rad/s or m/s] (the joints at t, their velocities from t) follow the twist. With
  tracked features, ``sites1..sitesN`` (the tracker's good sites, integers) and
  ``residual1_px..residualN_px`` (its fit's RMS residual [px]) come last. A file written by
  :func:`write_trajectory` gets a side-car ``FILE.csv.meta.json`` (:func:`sidecar_path`): the
  metadata below, with the unit of every column.
* JSON: ``{"format", "version", "package_version", "scenario", "noise", "summary", "units", ...,
  "arrays"}``; JSON has no Infinity/NaN: in ``arrays`` such values are the strings ``"inf"``,
  ``"-inf"``, ``"nan"`` (read back as floats), in the summary ``null``.
* NPZ: the same arrays plus ``metadata`` (the JSON header as a string).

Files are written atomically (:mod:`paraservo_viz.outputs`): complete, or not at all.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import warnings
from pathlib import Path
from typing import IO, Any

import numpy as np

from .errors import ParaservoError, ScenarioError
from .inputs import describe, parse_json, printable, read_input, read_json, read_npz
from .outputs import check_destination, json_safe, json_text, text_writer, write_files
from .scenario import Scenario
from .sensors import PARACATADIOPTRIC_FEATURES, FeatureUnits
from .sensors.base import COLUMN_AXES
from .sim import Trajectory
from .version import __version__

FORMAT = "paraservo-viz trajectory"
VERSION = 1
POSE_COLUMNS = ("tx", "ty", "tz", "tux", "tuy", "tuz")
TWIST_COLUMNS = ("vx", "vy", "vz", "wx", "wy", "wz")
EXPORT_FORMATS = ("csv", "json", "npz")


#: Units of the columns other than the features' (``s``, ``e``, ``error_norm``: here the paper's
#: camera's; :func:`column_units` takes them from the sensor's :class:`FeatureUnits`).
UNITS = {
    "t": "s",
    **dict.fromkeys(POSE_COLUMNS[:3], "m"),
    **dict.fromkeys(POSE_COLUMNS[3:], "rad"),
    **dict.fromkeys(TWIST_COLUMNS[:3], "m/s"),
    **dict.fromkeys(TWIST_COLUMNS[3:], "rad/s"),
    "s": "1/m",
    "e": "1/m",
    "error_norm": "1/m",
    "rank": "1 (integer)",
    "cond": "1",
    "gain": "1/s",
}


def csv_columns(n_lines: int, n_joints: int = 0, per_line: int = 2, tracked: bool = False) -> list[str]:
    """Header of the CSV export for ``n_lines`` lines of ``per_line`` features (lines numbered
    from 1: ``s1_x``, ``s1_y`` (``s1_z``), ``e1_x``...) and an arm of ``n_joints`` joints
    (``q1..qn``, ``qdot1..qdotn``, joints numbered from 1); ``tracked`` (tracked features) adds
    ``sites1..sitesN`` (good tracker sites) and ``residual1_px..residualN_px`` (the fit's RMS residual)."""
    axes = COLUMN_AXES[:per_line]
    s = [f"s{i}_{c}" for i in range(1, n_lines + 1) for c in axes]
    e = [f"e{i}_{c}" for i in range(1, n_lines + 1) for c in axes]
    q = [f"q{i}" for i in range(1, n_joints + 1)] + [f"qdot{i}" for i in range(1, n_joints + 1)]
    lines = range(1, n_lines + 1) if tracked else range(0)
    track = [f"sites{i}" for i in lines] + [f"residual{i}_px" for i in lines]
    return ["t", *POSE_COLUMNS, *TWIST_COLUMNS, *q, *s, *e, "error_norm", "rank", "cond", "gain", *track]


def column_units(
    n_lines: int,
    joint_units: tuple[str, ...] = (),
    features: FeatureUnits = PARACATADIOPTRIC_FEATURES,
    tracked: bool = False,
) -> dict[str, str]:
    """``{column: unit}`` in :func:`csv_columns` order; ``joint_units``: "rad" or "m" per joint;
    ``features``: the sensor's (the unit of each feature component, and of |e|)."""
    joints = {f"q{i}": u for i, u in enumerate(joint_units, 1)} | {
        f"qdot{i}": f"{u}/s" for i, u in enumerate(joint_units, 1)
    }
    per_axis = dict(zip(features.columns, features.units))
    named = UNITS | {"error_norm": features.norm_unit}
    named |= {f"sites{i}": "1 (integer)" for i in range(1, n_lines + 1)} if tracked else {}
    named |= {f"residual{i}_px": "px" for i in range(1, n_lines + 1)} if tracked else {}
    return {
        c: joints[c] if c in joints else named[c] if c in named else per_axis[c[-1]]
        for c in csv_columns(n_lines, len(joint_units), features.per_line, tracked)
    }


def _columns_of(tr: Trajectory) -> list[str]:
    joints = len(tr.joint_names) if tr.q is not None else 0
    return csv_columns(tr.n_lines, joints, tr.feature_units.per_line, tr.good_sites is not None)


def features_of(meta: Any) -> FeatureUnits:
    """The features of an export from its metadata (``features``; an export written before that
    key existed: the paper's camera, as its ``units`` said)."""
    if isinstance(meta, dict) and isinstance(meta.get("features"), dict):
        try:
            return FeatureUnits.from_dict(meta["features"])
        except (KeyError, TypeError, ValueError):
            pass
    return PARACATADIOPTRIC_FEATURES


def trajectory_table(tr: Trajectory) -> np.ndarray:
    """All per-step values as one (K, columns) float array, in :func:`csv_columns` order."""
    K = len(tr)
    joints = [tr.q, tr.qdot] if tr.q is not None and tr.qdot is not None else []
    track = [tr.good_sites, tr.residual_px] if tr.good_sites is not None and tr.residual_px is not None else []
    return (
        np.column_stack(
            [
                tr.t,
                tr.pose.reshape(K, 6),
                tr.twist.reshape(K, 6),
                *joints,
                tr.s,
                tr.error,
                tr.error_norm,
                tr.rank,
                tr.cond,
                tr.gain,
                *track,
            ]
        )
        if K
        else np.zeros((0, len(_columns_of(tr))))
    )


def _json_array(a: np.ndarray) -> list:
    """An array as nested lists; non-finite values as the strings "inf", "-inf", "nan"."""
    a = np.asarray(a)
    if a.dtype.kind != "f" or np.isfinite(a).all():
        return a.tolist()
    flat = [x if math.isfinite(x) else str(x) for x in a.ravel().tolist()]
    return np.array(flat, dtype=object).reshape(a.shape).tolist()


def metadata(tr: Trajectory, scenario: Scenario | None) -> dict[str, Any]:
    """The header of every export (JSON-safe: non-finite summary values are None)."""
    totals = tr.totals
    return json_safe(
        {
            "format": FORMAT,
            "version": VERSION,
            "package_version": __version__,
            "scenario": scenario.to_dict() if scenario is not None else None,
            "noise": None if scenario is None else {"pixels": scenario.noise_px, "seed": scenario.seed},
            "summary": tr.summary(),
            "stop_reason": tr.stop_reason,
            "interrupted": tr.stop_reason.startswith("interrupted"),
            "rows": len(tr),
            "rows_dropped": totals.decimated if totals is not None else 0,
            "events": list(tr.events),
            "changed": list(tr.changed),
            "s_star": tr.s_star.tolist(),
            "final_pose": tr.final_pose.tolist(),
            "desired_pose": tr.desired_pose.tolist(),
            "columns": _columns_of(tr),
            "units": column_units(
                tr.n_lines, tr.joint_units if tr.q is not None else (), tr.feature_units, tr.good_sites is not None
            ),
            "units_note": tr.feature_units.note,
            "features": tr.feature_units.to_dict(),
            **({"joints": list(tr.joint_names)} if tr.q is not None else {}),
        }
    )


def _write_csv(tr: Trajectory, f: IO[str]) -> None:
    """The CSV rows, written one by one (the table is never held as text)."""
    columns = _columns_of(tr)
    integers = [i for i, c in enumerate(columns) if c == "rank" or c.startswith("sites")]
    w = csv.writer(f, lineterminator="\n")
    w.writerow(columns)
    for row in trajectory_table(tr):
        cells = [repr(float(v)) for v in row]
        for i in integers:
            cells[i] = str(int(row[i]))
        w.writerow(cells)


def to_csv(tr: Trajectory) -> str:
    buf = io.StringIO()
    _write_csv(tr, buf)
    return buf.getvalue()


def to_json(tr: Trajectory, scenario: Scenario | None = None) -> str:
    d = metadata(tr, scenario)
    d["arrays"] = {name: _json_array(getattr(tr, name)) for name in tr.array_names}
    return json.dumps(d, allow_nan=False)


def to_npz(tr: Trajectory, scenario: Scenario | None = None) -> bytes:
    buf = io.BytesIO()
    arrays = {name: np.asarray(getattr(tr, name)) for name in tr.array_names}
    np.savez_compressed(
        buf,
        **arrays,
        s_star=tr.s_star,
        final_pose=tr.final_pose,
        desired_pose=tr.desired_pose,
        metadata=np.array(json.dumps(metadata(tr, scenario), allow_nan=False)),
    )
    return buf.getvalue()


def export_bytes(tr: Trajectory, fmt: str, scenario: Scenario | None = None) -> bytes:
    """The trajectory in ``fmt`` (csv, json or npz) as bytes."""
    if fmt == "csv":
        return to_csv(tr).encode()
    if fmt == "json":
        return to_json(tr, scenario).encode()
    if fmt == "npz":
        return to_npz(tr, scenario)
    raise ParaservoError(f"unknown export format {fmt!r} (use one of: {', '.join(EXPORT_FORMATS)})")


def csv_zip(tr: Trajectory, scenario: Scenario | None = None, name: str = "trajectory.csv") -> bytes:
    """A zip of the CSV ``name`` and its side-car ``name.meta.json`` (what :func:`write_trajectory`
    writes for a CSV: the metadata with every column's unit), for one download."""
    import time
    import zipfile

    buf = io.BytesIO()
    now = time.localtime()[:6]
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for member, text in (
            (name, to_csv(tr)),
            (sidecar_path(name).name, json_text({**metadata(tr, scenario), "csv": name})),
        ):
            info = zipfile.ZipInfo(member, date_time=now)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16  # rw-r--r-- (writestr's default 0600: owner only, once unzipped)
            z.writestr(info, text)
    return buf.getvalue()


def format_from_path(path: str | Path) -> str:
    ext = Path(path).suffix.lower().lstrip(".")
    if ext not in EXPORT_FORMATS:
        raise ParaservoError(f"--out {path}: unknown extension (use .csv, .json or .npz)")
    return ext


def sidecar_path(path: str | Path) -> Path:
    """The metadata file written beside a CSV export: ``run.csv`` -> ``run.csv.meta.json``."""
    p = Path(path)
    return p.with_name(p.name + ".meta.json")


def check_trajectory_destination(path: str | Path, option: str | None = "--out") -> str:
    """Refuse (one line) a trajectory destination that cannot be written, before any run; its format.
    A CSV's side-car must be writable too."""
    if str(path) == "":
        raise ParaservoError(f"{option or 'output'}: empty file name")
    fmt = format_from_path(path)
    check_destination(path, option)
    if fmt == "csv":
        check_destination(sidecar_path(path), option)
    return fmt


def write_trajectory(
    tr: Trajectory, path: str | Path, scenario: Scenario | None = None, option: str | None = None
) -> None:
    """Write the trajectory atomically; the format comes from the file extension. A CSV gets its
    side-car (:func:`sidecar_path`, the metadata with the columns' units); both or neither are
    written. ``option``: how errors name the destination (e.g. ``--out``)."""
    fmt = check_trajectory_destination(path, option)
    if fmt != "csv":
        write_files([(path, export_bytes(tr, fmt, scenario))], option)
        return

    meta = json_text({**metadata(tr, scenario), "csv": Path(path).name})
    write_files([(sidecar_path(path), meta), (path, text_writer(lambda f: _write_csv(tr, f)))], option)


def read_table(path: str | Path) -> dict[str, np.ndarray]:
    """Read any of the three exports back as ``{column: (K,) array}`` in :func:`csv_columns` names."""
    return read_export(path)[1]


def read_export(path: str | Path, data: bytes | None = None) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """``(metadata, table)`` of an export (a CSV's metadata from its side-car): every file read by
    :func:`~paraservo_viz.inputs.read_input` (regular files only, bounded; an NPZ through
    :func:`~paraservo_viz.inputs.read_npz`, no pickle); ``data`` the file's bytes if already read.
    Anything else than an export of this program is a one-line ScenarioError naming the file."""
    fmt = format_from_path(path)
    label = printable(str(path))
    data = read_input(path, "export") if data is None else data
    try:
        if fmt == "csv":
            side = sidecar_path(path)
            if not os.path.lexists(side):
                raise ScenarioError(printable(str(side)), "no such file (a CSV needs its .csv.meta.json side-car)")
            meta = _object(read_json(side, "sidecar"), printable(str(side)))
            header, _, body = _text(data, label).partition("\n")
            columns = next(csv.reader([header]))
            with warnings.catch_warnings():  # numpy's "input contained no data" (no row): said below
                warnings.simplefilter("ignore")
                rows = np.loadtxt(io.StringIO(body), delimiter=",", dtype=float, ndmin=2)
            if rows.size == 0:
                rows = rows.reshape(0, len(columns))
            if rows.shape[1] != len(columns):
                raise ValueError("row length")
            return meta, {h: rows[:, i] for i, h in enumerate(columns)}
        if fmt == "json":
            d = _object(parse_json(_text(data, label), label), label)
            arrays = {k: np.array(v, dtype=float) for k, v in _object(d["arrays"], label).items()}
            meta = d
        else:
            try:
                z = read_npz(data, label)
            except ScenarioError as exc:
                raise ScenarioError(label, f"not a readable paraservo-viz trajectory ({exc.why})") from None
            arrays = {k: _real(z[k], k, label) for k in Trajectory.ALL_ARRAYS if k in z}
            meta = _object(parse_json(str(z["metadata"]), f"{label}: its metadata"), label)
        columns = meta["columns"]
        K = len(arrays["t"])
        table = np.column_stack([arrays[k].reshape(K, -1) for k in Trajectory.ALL_ARRAYS if k in arrays])
        if not isinstance(columns, list) or len(columns) != table.shape[1]:
            raise ValueError("columns")
        return meta, {str(h): table[:, i] for i, h in enumerate(columns)}
    except ScenarioError:
        raise
    except (ValueError, KeyError, IndexError, TypeError, RecursionError, OverflowError) as exc:
        raise ScenarioError(label, f"not a readable paraservo-viz trajectory ({unreadable_why(exc)})") from None


#: What an NPZ array of each dtype kind holds, when it is no real number.
_NOT_REAL = {"c": "complex numbers", "U": "text", "S": "bytes", "M": "dates", "m": "time spans", "V": "records"}


def _real(a: np.ndarray, name: str, label: str) -> np.ndarray:
    """An NPZ export's array as floats; complex numbers (whose imaginary part a cast would drop,
    with numpy's ComplexWarning), text, dates or records are refused, naming the array."""
    if a.dtype.kind not in "biuf":
        what = _NOT_REAL.get(a.dtype.kind, "no numbers")
        raise ScenarioError(label, f"not a readable paraservo-viz trajectory (its array {name} holds {what})")
    return a.astype(float)


def unreadable_why(exc: BaseException) -> str:
    """Why a trajectory file could not be read, in a few words (never the exception's text, which
    can quote the file: numpy's "could not convert string 'secret' to float")."""
    if isinstance(exc, KeyError):
        return "no such array or key"
    if isinstance(exc, IndexError):
        return "a row or array shorter than its columns"
    if isinstance(exc, TypeError):
        return "a value of the wrong type"
    if isinstance(exc, RecursionError):
        return "nested too deeply"
    if isinstance(exc, OverflowError):
        return "a number beyond the float range"
    return "a value or row that does not parse as numbers, or rows of unequal length"


def _text(data: bytes, label: str) -> str:
    try:
        return data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        raise ScenarioError(label, f"not UTF-8 text (byte {exc.start})") from None


def _object(v: Any, label: str) -> dict[str, Any]:
    if not isinstance(v, dict):
        raise ScenarioError(label, f"must hold a JSON object, got {describe(v)}")
    return v
