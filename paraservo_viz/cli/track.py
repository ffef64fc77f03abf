"""``track``: follow lines in real footage (a video or a folder of images) with the moving-edge
tracker; per frame the features s, good sites, residuals and the open-loop camera velocity toward
a desired frame's features (:mod:`paraservo_viz.imaging.tracker_footage`)."""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..console import option_int
from ..errors import ParaservoError
from ..export import sidecar_path
from ..outputs import check_destination, json_text, shown, write_files
from ..version import __version__
from .common import finite_float

FORMATS = ("csv", "json", "npz")
TWIST = ("vx", "vy", "vz", "wx", "wy", "wz")


def register(sub: Any) -> None:
    """Add the ``track`` command to the subparsers ``sub``."""
    p = sub.add_parser("track", help="track lines in a video or a folder of images (open-loop servo velocities)")
    p.add_argument("source", metavar="SOURCE", help="a video file or a folder of images (name order)")
    p.add_argument("--calibration", required=True, metavar="CAM.yaml", help="OpenCV-omnidir or Kalibr calibration")
    p.add_argument(
        "--lines", required=True, metavar="LINES.json", help="each line's image in the first frame: >= 2 points [px]"
    )
    p.add_argument(
        "--desired",
        type=option_int,
        metavar="FRAME",
        help="frame whose features are s* (default: the last; a frame after a lost line: no twist)",
    )
    p.add_argument("--out", metavar="FILE", help="per-frame features, sites, residuals, twist (.csv, .json or .npz)")
    p.add_argument("--overlay", metavar="OUT.mp4", help="the frames with the tracked conics drawn")
    p.add_argument("--depth", type=finite_float, default=1.0, metavar="M", help="assumed line distance for L [m]")
    p.add_argument("--gain", type=finite_float, default=0.5, metavar="G", help="the law's gain lambda [1/s]")
    p.set_defaults(func=cmd_track)


def columns(n_lines: int) -> list[str]:
    """The output's columns: frame, s{i}_x, s{i}_y, sites{i}, residual{i}_px, then the twist."""
    lines = range(1, n_lines + 1)
    s = [f"s{i}_{c}" for i in lines for c in "xy"]
    return ["frame", *s, *(f"sites{i}" for i in lines), *(f"residual{i}_px" for i in lines), *TWIST]


def cmd_track(args: argparse.Namespace) -> int:
    from ..control import ControlLaw
    from ..imaging.tracker_footage import (
        FrameSource,
        OverlayWriter,
        calibrated_camera,
        draw_overlay,
        open_loop_twists,
        read_lines_file,
        track_footage,
    )

    if not 0.0 < args.depth <= 1e3:
        raise ParaservoError(f"--depth must be in (0, 1000] m, got {args.depth:g}")
    if not 0.0 < args.gain <= 1e3:
        raise ParaservoError(f"--gain must be in (0, 1000] 1/s, got {args.gain:g}")
    if args.desired is not None and args.desired < 0:
        raise ParaservoError(f"--desired must be a frame number >= 0, got {args.desired}")
    inputs = [("SOURCE", args.source), ("calibration file", args.calibration), ("lines file", args.lines)]
    if args.out is not None:
        check_destination(args.out, "--out", FORMATS, inputs)
        if Path(args.out).suffix.lower() == ".csv":  # the CSV's units and metadata go beside it, as simulate's
            check_destination(sidecar_path(args.out), "--out", None, inputs)
    if args.overlay is not None:
        check_destination(args.overlay, "--overlay", ("mp4",), inputs)
    source = FrameSource(args.source)
    h, w = source.first.shape
    camera = calibrated_camera(args.calibration, (w, h))
    points = read_lines_file(args.lines, camera)
    count = source.count
    if args.desired is not None and count is not None and args.desired >= count:
        raise ParaservoError(f"--desired {args.desired}: SOURCE has {count} frames (0..{count - 1})")
    overlay = OverlayWriter(args.overlay, (w, h)) if args.overlay is not None else None
    try:
        on_frame = None
        if overlay is not None:

            def on_frame(img: np.ndarray, tracker: Any, fr: Any) -> None:
                overlay.write(draw_overlay(img, tracker, fr.sites, fr.site_good))  # type: ignore[union-attr]

        track = track_footage(source, camera, points, on_frame=on_frame)
        frames = len(track.n)
        desired = args.desired if args.desired is not None else frames - 1 if track.lost is None else -1
        if track.lost is None and desired >= frames:
            raise ParaservoError(f"--desired {desired}: SOURCE has {frames} frames (0..{frames - 1})")
        s, twist = open_loop_twists(camera, track, desired, args.depth, ControlLaw(gain=args.gain))
        table = np.column_stack([np.arange(frames), s, track.good, track.rms_px, twist]) if frames else None
        meta = {
            "format": "paraservo-viz tracked features",
            "package_version": __version__,
            "frames": frames,
            "lost": track.lost,
            "desired_frame": desired if 0 <= desired < frames else None,
            "depth_m": args.depth,
            "gain": args.gain,
            "camera": camera.to_dict(),
            "columns": columns(len(points)),
            "units": _units(len(points)),
        }
        if args.out is not None and frames:
            fmt = Path(args.out).suffix.lower().lstrip(".")
            files = [(args.out, _encode(fmt, table, meta))]
            if fmt == "csv":  # both or neither
                files.insert(0, (sidecar_path(args.out), json_text(meta)))
            write_files(files, "--out")
        if overlay is not None and frames:
            overlay.finish()
            overlay = None
    finally:
        if overlay is not None:
            overlay.discard()
    written = " ".join(shown(p) for p in (args.out, args.overlay) if p is not None)
    if track.lost is not None:
        kept = f"frames 0-{frames - 1} tracked" if frames else "no frame tracked"
        kept += f", written to {written}" if written and frames else ""
        print(f"error: {source.label}: {track.lost}; {kept}", file=sys.stderr)  # the footage's, not the lines file's
        return 2
    done = f"tracked {len(points)} lines over {frames} frames (desired frame {desired})"
    print(done + (f"; wrote {written}" if written else ""))
    return 0


def _units(n_lines: int) -> dict[str, str]:
    """Each column's unit: s = (n_x, n_y)/n_z [1] (the unified camera's), sites integers, residuals px."""

    def unit(c: str) -> str:
        if c == "frame" or c.startswith("sites"):
            return "1 (integer)"
        if c.startswith("residual"):
            return "px"
        return {"v": "m/s", "w": "rad/s"}.get(c[0], "1")

    return {c: unit(c) for c in columns(n_lines)}


def _encode(fmt: str, table: np.ndarray, meta: dict[str, Any]) -> bytes | str:
    cols = meta["columns"]
    integers = {i for i, c in enumerate(cols) if c == "frame" or c.startswith("sites")}
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols)
        for row in table:
            w.writerow([str(int(v)) if i in integers else repr(float(v)) for i, v in enumerate(row)])
        return buf.getvalue()
    if fmt == "json":
        rows = [[None if not np.isfinite(v) else (int(v) if i in integers else float(v)) for i, v in enumerate(r)]
                for r in table]  # fmt: skip
        return json_text({**meta, "rows": rows})
    buf = io.BytesIO()
    np.savez_compressed(buf, table=table, metadata=np.array(json.dumps(meta)))
    return buf.getvalue()
