"""Export of recorded trajectories: CSV, JSON and NPZ holding the same numbers.

* CSV: one header row, one row per step: ``t``, pose ``tx..tuz`` (cMo), twist ``vx..wz``,
  features ``s{i}_x, s{i}_y``, errors ``e{i}_x, e{i}_y``, ``error_norm``, ``rank``, ``cond``,
  ``gain``. Floats are written with 17 significant digits, so they read back bit for bit.
* JSON: ``{"format", "version", "package_version", "scenario", "summary", "s_star", ..., "arrays"}``.
* NPZ: the same arrays plus ``metadata`` (the JSON header as a string).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ParaservoError
from .sim import Scenario, Trajectory
from .version import __version__

FORMAT = "paraservo-viz trajectory"
VERSION = 1
POSE_COLUMNS = ("tx", "ty", "tz", "tux", "tuy", "tuz")
TWIST_COLUMNS = ("vx", "vy", "vz", "wx", "wy", "wz")
EXPORT_FORMATS = ("csv", "json", "npz")


def csv_columns(n_lines: int) -> list[str]:
    """Header of the CSV export for ``n_lines`` lines."""
    s = [f"s{i}_{c}" for i in range(n_lines) for c in ("x", "y")]
    e = [f"e{i}_{c}" for i in range(n_lines) for c in ("x", "y")]
    return ["t", *POSE_COLUMNS, *TWIST_COLUMNS, *s, *e, "error_norm", "rank", "cond", "gain"]


def trajectory_table(tr: Trajectory) -> np.ndarray:
    """All per-step values as one (K, columns) float array, in :func:`csv_columns` order."""
    K = len(tr)
    return (
        np.column_stack(
            [
                tr.t,
                tr.pose.reshape(K, 6),
                tr.twist.reshape(K, 6),
                tr.s,
                tr.error,
                tr.error_norm,
                tr.rank,
                tr.cond,
                tr.gain,
            ]
        )
        if K
        else np.zeros((0, len(csv_columns(len(tr.s_star) // 2))))
    )


def _json_float(x: float) -> float | str:
    return x if math.isfinite(x) else str(x)  # "inf" / "nan": JSON has no such numbers


def metadata(tr: Trajectory, scenario: Scenario | None) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "version": VERSION,
        "package_version": __version__,
        "scenario": scenario.to_dict() if scenario is not None else None,
        "summary": {k: _json_float(v) if isinstance(v, float) else v for k, v in tr.summary().items()},
        "stop_reason": tr.stop_reason,
        "events": list(tr.events),
        "s_star": tr.s_star.tolist(),
        "final_pose": tr.final_pose.tolist(),
        "desired_pose": tr.desired_pose.tolist(),
        "columns": csv_columns(len(tr.s_star) // 2),
    }


def to_csv(tr: Trajectory) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(csv_columns(len(tr.s_star) // 2))
    for row in trajectory_table(tr):
        w.writerow([repr(float(v)) for v in row])
    return buf.getvalue()


def to_json(tr: Trajectory, scenario: Scenario | None = None) -> str:
    d = metadata(tr, scenario)
    d["arrays"] = {name: np.asarray(getattr(tr, name)).tolist() for name in Trajectory.ARRAYS}
    d["arrays"]["cond"] = [_json_float(float(c)) for c in tr.cond]
    return json.dumps(d)


def to_npz(tr: Trajectory, scenario: Scenario | None = None) -> bytes:
    buf = io.BytesIO()
    arrays = {name: np.asarray(getattr(tr, name)) for name in Trajectory.ARRAYS}
    np.savez_compressed(
        buf,
        **arrays,
        s_star=tr.s_star,
        final_pose=tr.final_pose,
        desired_pose=tr.desired_pose,
        metadata=np.array(json.dumps(metadata(tr, scenario))),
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


def format_from_path(path: str | Path) -> str:
    ext = Path(path).suffix.lower().lstrip(".")
    if ext not in EXPORT_FORMATS:
        raise ParaservoError(f"--out {path}: unknown extension (use .csv, .json or .npz)")
    return ext


def write_trajectory(tr: Trajectory, path: str | Path, scenario: Scenario | None = None) -> None:
    """Write the trajectory; the format comes from the file extension."""
    Path(path).write_bytes(export_bytes(tr, format_from_path(path), scenario))


def read_table(path: str | Path) -> dict[str, np.ndarray]:
    """Read any of the three exports back as ``{column: (K,) array}`` in :func:`csv_columns` names."""
    fmt = format_from_path(path)
    if fmt == "csv":
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        header, body = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
        return {h: body[:, i] for i, h in enumerate(header)}
    if fmt == "json":
        d = json.loads(Path(path).read_text())
        arrays = {k: np.array(v, dtype=float) for k, v in d["arrays"].items()}
        columns = d["columns"]
    else:
        with np.load(path) as z:
            arrays = {k: z[k].astype(float) for k in Trajectory.ARRAYS}
            columns = json.loads(str(z["metadata"]))["columns"]
    K = len(arrays["t"])
    table = np.column_stack([arrays[k].reshape(K, -1) for k in Trajectory.ARRAYS])
    return {h: table[:, i] for i, h in enumerate(columns)}
