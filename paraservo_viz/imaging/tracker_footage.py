"""Tracking lines in real footage (issue 21 item 5, the ``track`` command): frames from a video or a
folder of images, a calibrated central camera, each line's image given by points in the first
frame; per frame the tracked features s, the good sites, the fit's residuals and the open-loop
camera velocity the law would command toward a desired frame's features.

The open-loop law needs L, i.e. 3D quantities an image does not give: each line's distance |n| is
taken as ``depth`` [m] (the same for every line) and its direction u as ``n x e1``, e1 the middle
of its tracked arc (exact for a line seen symmetrically about its point nearest the camera). The
features are the unified camera's ``s = (n_x, n_y)/n_z`` (:class:`~paraservo_viz.sensors.UnifiedLineSensor`)
and the law the package's (:func:`~paraservo_viz.sim.simulator.law_step`).
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..control import ControlLaw
from ..core.kernels import FloatArray
from ..core.unified import UnifiedCamera
from ..errors import ParaservoError, ScenarioError
from ..inputs import LIMITS, DuplicateKeyError, check_input_path, describe, file_kind, printable, read_input
from ..outputs import AtomicFile, shown
from ..scenario.camera_config import read_calibration
from ..scenario.scenario_file import parse_json
from ..sensors import UnifiedLineSensor
from ..sensors.noise import fit_line_normals
from ..sim.simulator import law_step
from .draw import MAX_DECODED_SIDE, ImageTooLarge, decode_image, label_lines
from .tracker import LineTracker, TrackerConfig

#: Image files a SOURCE folder is read from, in name order.
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm")
#: A lines file larger than this is refused before parsing.
MAX_LINES_BYTES = LIMITS["lines"][0]
#: At most this many lines, and points per line.
MAX_TRACKED_LINES, MAX_POINTS = 100, 1000


class FrameSource:
    """Grey 8-bit frames of a video file or of a folder of images (name order), the first one read
    at construction: ParaservoError (one line naming SOURCE) for a missing path, a folder with no
    image, a file OpenCV cannot read as a video (FFmpeg only opens the file, as a video container:
    no concat list, playlist or image-name pattern), or one with no frame, a video's path that is
    not UTF-8, frames over :data:`~.draw.MAX_DECODED_SIDE` px a side (refused from the header)."""

    def __init__(self, path: str) -> None:
        self.label = f"SOURCE {printable(path)}"
        if not path:
            raise ParaservoError("SOURCE: empty name (a video file or a folder of images)")
        p = Path(path)
        self.files: list[Path] | None = None
        self.capture: Any = None
        try:
            mode = p.stat().st_mode
        except (FileNotFoundError, NotADirectoryError):
            raise ParaservoError(f"{self.label}: no such file or folder") from None
        except (OSError, ValueError) as exc:  # a name too long, a NUL, no permission
            why = exc.strerror if isinstance(exc, OSError) and exc.strerror else "not a usable path"
            raise ParaservoError(f"{self.label}: cannot read ({why})") from None
        if stat.S_ISDIR(mode):
            # every entry named as an image: one that is not a readable image file (a FIFO, a device or
            # a folder so named, a link to one) is refused at its frame, not skipped (the frames after
            # it would be renumbered, and the desired frame with them)
            self.files = sorted(f for f in p.iterdir() if f.suffix.lower() in IMAGE_EXTENSIONS)
            if not self.files:
                raise ParaservoError(f"{self.label}: a folder with no image ({', '.join(IMAGE_EXTENSIONS)})")
            for i, f in enumerate(self.files):  # all before the first frame is tracked
                check_input_path(f, "frame", f"{self.label}: frame {i}")
            self.first = self._image(0)
        elif stat.S_ISREG(mode):
            # FFmpeg only (OpenCV's image-sequence backend would read x%03d.jpg's files, FIFOs included),
            # as a video container (imaging.FFMPEG_CAPTURE: no concat list or playlist)
            self.capture = cv2.VideoCapture(opencv_name(p, self.label), cv2.CAP_FFMPEG)
            if self.capture.isOpened():
                w, h = (int(self.capture.get(k)) for k in (cv2.CAP_PROP_FRAME_WIDTH, cv2.CAP_PROP_FRAME_HEIGHT))
                if max(w, h) > MAX_DECODED_SIDE:  # from its header, before a frame is decoded
                    raise ParaservoError(
                        f"{self.label}: the frames are {w}x{h} px, over the {MAX_DECODED_SIDE} px a side of any camera"
                    )
            ok, frame = self.capture.read() if self.capture.isOpened() else (False, None)
            if not ok or frame is None:
                raise ParaservoError(
                    f"{self.label}: not a video OpenCV can read (a container such as MP4, MKV or AVI; "
                    "no playlist, concat list or image-name pattern), or a video with no frame"
                )
            self.first = _grey(frame)
        else:  # a device, a FIFO, a socket: never opened (a FIFO would block)
            raise ParaservoError(f"{self.label}: is {file_kind(mode)}, not a video file or a folder of images")

    @property
    def count(self) -> int | None:
        """The number of frames when known before reading them (a folder; a video's header, if any)."""
        if self.files is not None:
            return len(self.files)
        n = int(self.capture.get(cv2.CAP_PROP_FRAME_COUNT))
        return n if n > 0 else None

    def _image(self, i: int) -> np.ndarray:
        """Frame ``i`` of the folder, read by the bounded reader (a regular file, at most
        ``LIMITS["frame"]``, never blocking) and decoded by OpenCV."""
        data = read_input(self.files[i], "frame", f"{self.label}: frame {i}")  # type: ignore[index]
        try:
            img = decode_image(data, cv2.IMREAD_UNCHANGED)
        except ImageTooLarge:  # refused from its header, before decoding
            side = MAX_DECODED_SIDE
            raise ParaservoError(
                f"{self.label}: frame {i} is over {side}x{side} px (not decoded), larger than any camera's image"
            ) from None
        if img is None or img.dtype != np.uint8:
            raise ParaservoError(f"{self.label}: frame {i} is not an 8-bit image OpenCV can read")
        return _grey(img)

    def frames(self) -> Iterator[np.ndarray]:
        """Every frame, the first one included; ParaservoError for a frame of another size than the first."""
        yield self.first
        i = 1
        while True:
            if self.files is not None:
                if i >= len(self.files):
                    return
                img = self._image(i)
            else:
                ok, frame = self.capture.read()
                if not ok:
                    return
                img = _grey(frame)
            if img.shape != self.first.shape:
                raise ParaservoError(f"{self.label}: frame {i} is {img.shape[1]}x{img.shape[0]} px, the first frame's "
                                     f"{self.first.shape[1]}x{self.first.shape[0]}")  # fmt: skip
            yield img
            i += 1


def opencv_name(path: str | Path, label: str, what: str = "the path", verb: str = "open it") -> str:
    """``path`` made absolute, for OpenCV (FFmpeg reads a relative ``name:...`` as a protocol, and
    OpenCV crashes on a name that is not UTF-8): ParaservoError ``label`` for a path not UTF-8."""
    name = os.path.abspath(path)
    try:
        name.encode("utf-8")
    except UnicodeEncodeError:
        raise ParaservoError(f"{label}: {what} is not UTF-8 text, so OpenCV cannot {verb} (rename it)") from None
    return name


def _grey(img: np.ndarray) -> np.ndarray:
    if img.ndim == 3:
        return cv2.cvtColor(img, cv2.COLOR_BGRA2GRAY if img.shape[2] == 4 else cv2.COLOR_BGR2GRAY)
    return img


def calibrated_camera(path: str, frame_size: tuple[int, int]) -> UnifiedCamera:
    """The camera of an OpenCV-omnidir or Kalibr calibration file (as a scenario's
    ``camera.calibration``) for frames of ``frame_size`` (w, h) [px]: ParaservoError naming
    ``--calibration`` for a file that does not parse or whose image size differs from the frames'.
    A calibration without an image size takes the frames'."""
    try:
        data = read_calibration(path)
        camera = UnifiedCamera.from_calibration(data)
        sized = any(k in data or k in data.get("cam0", {}) for k in ("resolution", "image_size", "image_width"))
        if not sized:
            camera = UnifiedCamera.from_calibration(data, image_size=frame_size)
    except ScenarioError as exc:  # named as typed: --calibration FILE: key: why
        label = f"--calibration {printable(path)}"
        where = exc.where
        for prefix in (f"camera.calibration: {printable(path)}", "camera.calibration", "calibration", "camera."):
            where = where.removeprefix(prefix).lstrip(".: ")
        raise ParaservoError(f"{label}: {where + ': ' if where else ''}{exc.why}") from None
    if tuple(camera.image_size) != tuple(frame_size):
        w, h = camera.image_size
        raise ParaservoError(
            f"--calibration {printable(path)}: calibrated for {w}x{h} px images, "
            f"the frames are {frame_size[0]}x{frame_size[1]} px"
        )
    return camera


def read_lines_file(path: str, camera: UnifiedCamera) -> list[np.ndarray]:
    """Each line's image points (P_i, 2) [px] in the first frame from a JSON file: a list of point
    lists, or ``{"lines": [{"points": [[u, v], ...]}, ...]}`` (a ``name`` beside ``points`` is
    allowed). Read as strictly as a scenario (:func:`~paraservo_viz.scenario.scenario_file.parse_json`:
    a key given twice is refused, an integer of any length is a number). ParaservoError naming
    ``--lines`` and the line or the point's key path (``lines[1].points[0]``), never quoting the
    file: not JSON, a duplicate key, no line, fewer than 2 points, a coordinate that is not a finite
    number, a point outside the image or the camera's field, points that give no line."""
    label = f"--lines {printable(path)}"
    try:
        data = parse_json(read_input(path, "lines", label))
    except DuplicateKeyError as exc:  # the key is the file's text: named only if it is one of ours
        key = f'"{exc.key}"' if exc.key in ("lines", "points", "name") else describe(exc.key)
        raise ParaservoError(f"{label}: a key appears twice in one object ({key}): which one is meant?") from None
    except ScenarioError as exc:
        raise ParaservoError(f"{label}: {exc.why}") from None
    if isinstance(data, dict):
        _known_keys(data, ("lines",), "--lines")
    lines = data.get("lines") if isinstance(data, dict) else data
    if not isinstance(lines, list) or not lines:
        raise ParaservoError("--lines: must hold a non-empty list of lines (each a list of [u, v] image points)")
    if len(lines) > MAX_TRACKED_LINES:
        raise ParaservoError(f"--lines: at most {MAX_TRACKED_LINES} lines, got {len(lines)}")
    at = "lines" if isinstance(data, dict) else ""
    points = [_line_points(item, i, camera, f"{at}[{i}]") for i, item in enumerate(lines)]
    _distinct(points, camera)
    return points


#: Two lines whose interpretation planes' normals are closer than this [rad] are the same line.
SAME_LINE_RAD = 1e-3


def _known_keys(d: dict, keys: tuple[str, ...], where: str) -> None:
    """Refuse a key a lines file does not have (a typo would be ignored); ``_...`` keys are comments."""
    for k in d:
        if k not in keys and not str(k).startswith("_"):
            raise ParaservoError(f"{where}: an unknown key, {describe(str(k))} (expected: {', '.join(keys)})")


def _distinct(points: list[np.ndarray], camera: UnifiedCamera) -> None:
    """Refuse two lines given by points of the same image conic (the same interpretation plane,
    within :data:`SAME_LINE_RAD`): the tracker would follow one edge twice."""
    normals = [fit_line_normals(camera.lift(a)[None])[0] for a in points]  # each line's plane through the focus
    for i in range(len(normals)):
        for j in range(i):
            if abs(float(normals[i] @ normals[j])) > np.cos(SAME_LINE_RAD):
                raise ParaservoError(f"--lines: line {i + 1} is the same line as line {j + 1} (one image conic)")


def _line_points(item: Any, i: int, camera: UnifiedCamera, key: str) -> np.ndarray:
    """Line ``i``'s points (``key``: its key path in the file, ``lines[i]`` or ``[i]``)."""
    where = f"--lines: line {i + 1}"
    if isinstance(item, dict):
        _known_keys(item, ("points", "name"), where)
        key += ".points"
    pts = item.get("points") if isinstance(item, dict) else item
    if not isinstance(pts, list):
        raise ParaservoError(f"{where}: must be a list of [u, v] image points (finite numbers, px)")
    if not 2 <= len(pts) <= MAX_POINTS:
        raise ParaservoError(f"{where}: needs 2 to {MAX_POINTS} image points, got {len(pts)}")
    for j, p in enumerate(pts):
        if not isinstance(p, list) or len(p) != 2:
            raise ParaservoError(f"--lines: {key}[{j}]: must be [u, v], two numbers (px), got {describe(p)}")
        for c, x in zip("uv", p):
            number = isinstance(x, (int, float)) and not isinstance(x, bool)
            if not number or not abs(x) < 2**1023:  # NaN, infinities, an integer beyond a float (400 digits)
                raise ParaservoError(f"--lines: {key}[{j}]: {c} must be a finite number (px), got {describe(x)}")
    a = np.array(pts, dtype=float)
    w, h = camera.image_size
    for j, (u, v) in enumerate(a):
        if not (0 <= u <= w - 1 and 0 <= v <= h - 1):
            raise ParaservoError(f"{where}: point {j + 1} ({u:g}, {v:g}) px is outside the {w}x{h} image")
        ray = camera.lift(np.array([[u, v]]))[0]
        if not np.all(np.isfinite(ray)) or not camera.ray_visible(ray):
            raise ParaservoError(f"{where}: point {j + 1} ({u:g}, {v:g}) px is outside the camera's field")
    if np.ptp(a, axis=0).max() < 1.0:
        raise ParaservoError(f"{where}: its points are less than 1 px apart, which gives no line")
    return a


@dataclass
class FootageTrack:
    """What :func:`track_footage` measured, frame by frame (F frames, N lines): unit normals n
    (F, N, 3), arc middles e1 (F, N, 3), good sites (F, N), RMS residuals (F, N) [px]; ``lost``:
    the one-line report of the line lost at frame F (the frames before are kept), else None."""

    n: FloatArray
    e1: FloatArray
    good: np.ndarray
    rms_px: FloatArray
    lost: str | None


def track_footage(
    source: FrameSource,
    camera: UnifiedCamera,
    points: list[np.ndarray],
    config: TrackerConfig = TrackerConfig(),
    on_frame: Any = None,
) -> FootageTrack:
    """Track every line over every frame; ``on_frame(image, tracker, frame)`` after each (the overlay)."""
    tracker = LineTracker.from_points(camera, points, config)
    tracker.grow(source.first)
    n, e1, good, rms = [], [], [], []
    lost = None
    for image in source.frames():
        frame = tracker.track(image)
        if frame.lost.any():
            i = int(np.flatnonzero(frame.lost)[0])
            lost = f"line {i + 1} lost at frame {frame.frame} ({frame.good[i]} good sites < {frame.min_sites})"
            break
        n.append(frame.n)
        e1.append(tracker.e1.copy())
        good.append(frame.good)
        rms.append(frame.rms_px)
        if on_frame is not None:
            on_frame(image, tracker, frame)
    N = len(points)
    stack = lambda a, shape: np.array(a).reshape((len(a),) + shape)  # noqa: E731
    return FootageTrack(stack(n, (N, 3)), stack(e1, (N, 3)), stack(good, (N,)), stack(rms, (N,)), lost)


def open_loop_twists(
    camera: UnifiedCamera, track: FootageTrack, desired: int, depth_m: float, law: ControlLaw = ControlLaw()
) -> tuple[FloatArray, FloatArray]:
    """Features s (F, 2N) and the law's twist (F, 6) toward frame ``desired``'s features (module
    doc for the 3D the law needs); NaN twists when ``desired`` was not tracked (a line lost before it)."""
    sensor = UnifiedLineSensor(camera)
    F, N = track.n.shape[:2]
    if F == 0:
        return np.zeros((0, 2 * N)), np.zeros((0, 6))
    n = track.n * depth_m
    u = np.cross(track.n, track.e1)
    s = sensor.features(n, u).reshape(F, -1)
    if not 0 <= desired < F:
        return s, np.full((F, 6), np.nan)
    L_star = sensor.interaction(n[desired], u[desired]).reshape(2 * N, 6)
    _, _, out = law_step(sensor, law, n, u, s, s[desired], L_star)
    return s, np.asarray(out.T) + 0.0  # + 0.0: no "-0.0" in the files at the desired frame


def draw_overlay(image: np.ndarray, tracker: LineTracker, sites: np.ndarray, good: np.ndarray) -> np.ndarray:
    """The frame (BGR) with each tracked line's image (green), numbered as the lines file, and its
    good (yellow) and rejected (red) sites."""
    out = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    cam = tracker.camera
    arcs = []
    for i in range(len(tracker.n)):
        theta = np.linspace(tracker.lo[i], tracker.hi[i], 100)
        e2 = np.cross(tracker.n[i], tracker.e1[i])
        uv = cam.project(np.cos(theta)[:, None] * tracker.e1[i] + np.sin(theta)[:, None] * e2)
        uv = uv[np.all(np.isfinite(uv), axis=1)]
        cv2.polylines(out, [np.round(uv * 16).astype(np.int32)], False, (0, 220, 0), 1, cv2.LINE_AA, shift=4)
        arcs.append([uv] if len(uv) else [])
        for p, ok in zip(sites[i], good[i]):
            if np.all(np.isfinite(p)):
                cv2.circle(out, (int(round(p[0])), int(round(p[1]))), 1, (0, 220, 255) if ok else (0, 0, 255), -1)
    label_lines(out, cam, arcs, tracker.n, [(0, 220, 0)] * len(arcs), 0.5)  # as the lines file numbers them
    return out


class OverlayWriter:
    """An MP4 (mp4v) of the overlay frames, written by OpenCV to a temporary file of a short ASCII
    name in the destination's folder (a symbolic link's target's: the link is kept, as ``--out``'s;
    :class:`~paraservo_viz.outputs.AtomicFile`), moved onto it by :meth:`finish` once read back
    whole: complete or not at all. OpenCV's writer reports no failure (a full disk left a truncated,
    unplayable file): ParaservoError naming ``--overlay``; :meth:`discard` removes the file."""

    def __init__(self, path: str, size: tuple[int, int], fps: float = 25.0) -> None:
        self.label = f"--overlay {shown(path)}"
        self.file = AtomicFile(path, "--overlay", suffix=".mp4")
        self.writer: Any = None
        self.frames = 0
        try:
            self.name = opencv_name(self.file.temp, self.label, "its folder's path", "write there")
            self.writer = cv2.VideoWriter(self.name, cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*"mp4v"), fps, size)
        except BaseException:
            self.discard()
            raise
        if not self.writer.isOpened():
            self.discard()
            raise ParaservoError(f"{self.label}: cannot write an MP4 video there")

    def write(self, frame: np.ndarray) -> None:
        self.writer.write(frame)
        self.frames += 1

    def finish(self) -> None:
        """Close the video, check it (flushed to disk, every frame read back) and move it into place."""
        self.writer.release()
        try:
            self.file.finish()  # fsync: a write error the file system kept until now
            capture = cv2.VideoCapture(self.name, cv2.CAP_FFMPEG)
            count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) if capture.isOpened() else 0
            capture.release()
            if count != self.frames:
                full = _free_bytes(self.file.temp) == 0
                why = "the disk is full" if full else "a write error, a full disk or a file size limit"
                raise ParaservoError(
                    f"{self.label}: cannot write ({why}: {count} of {self.frames} frames read back); nothing written"
                )
            self.file.replace()
        except BaseException:
            self.discard()
            raise

    def discard(self) -> None:
        if self.writer is not None:
            self.writer.release()
        self.file.discard()


def _free_bytes(path: str) -> int | None:
    """Bytes free to a user on the file system of ``path`` (None: unknown)."""
    try:
        st = os.statvfs(path)
    except OSError:
        return None
    return st.f_bavail * st.f_frsize
