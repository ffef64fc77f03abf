"""Reading input files safely, and describing what was read without quoting it.

* :func:`read_input` ``(path, kind, label=None) -> bytes``: the one reader of every file the
  project opens (scenarios, calibrations, URDFs, exports given to ``plot``, side-cars, sweep
  manifests and chunks, uploads). Only regular files: a directory, device (``/dev/zero``), FIFO
  or socket is refused, a symbolic link is followed and its target checked (the message says it
  was a link); the open is non-blocking (a FIFO swapped in after the check cannot block) and the
  opened descriptor is checked again with ``fstat``; at most the kind's limit
  (:data:`LIMITS`) plus one byte is read, so memory stays bounded whatever the file.
* :func:`read_npz` ``(data, label, max_bytes)``: the arrays of an NPZ held in memory, read with
  :mod:`zipfile` (every member's size checked before and during decompression) and
  ``allow_pickle=False``: a zip bomb, a pickled array, a truncated or empty file are one-line errors.
* :func:`parse_json` / :func:`read_json`: the project's one JSON parser (every JSON file and
  string read: scenarios, exports, side-cars, sweep manifests, NPZ metadata): a key given twice in
  an object, an integer of over 4300 digits (Python's int limit), malformed or too deep JSON are
  one-line errors, never json's silent last-key-wins nor a bare ValueError.
* :func:`describe`: a value for an error message: numbers as they are, a string as "a string
  of N characters", containers by their size, so that no message quotes what a file or a user
  wrote (a server file named by a scenario must not leak through an error).
* :func:`printable`: control characters of a file name or key escaped (one terminal line).

Every refusal is :class:`~paraservo_viz.errors.ScenarioError` (``where`` = the label, e.g.
``camera.calibration: cam.yaml``), a :class:`~paraservo_viz.errors.ParaservoError`: one line,
exit 2 on the command line. Any layer may import this module (it imports only :mod:`.errors` and numpy).
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import stat
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ScenarioError, printable  # printable: re-exported (the readers' messages use it)

_MIB = 1 << 20
#: Size limit [bytes] and what the file should be, per kind of input file.
LIMITS: dict[str, tuple[int, str]] = {
    "scenario": (_MIB, "a scenario file"),
    "calibration": (_MIB, "a calibration file"),
    "urdf": (16 * _MIB, "a URDF file"),
    "mesh": (256 * _MIB, "a mesh file"),
    "export": (256 * _MIB, "a trajectory export"),
    "sidecar": (16 * _MIB, "a metadata side-car"),
    "manifest": (16 * _MIB, "a sweep manifest"),
    "chunk": (256 * _MIB, "a sweep chunk"),
    "texture": (64 * _MIB, "a texture image file"),
    "lines": (_MIB, "a lines file (JSON)"),
    "frame": (256 * _MIB, "an image file"),
}

#: What a non-regular file is, for messages: (test of st_mode, description).
FILE_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISSOCK, "a socket"),
)


def file_kind(mode: int) -> str | None:
    """What a file of ``st_mode`` ``mode`` is when it is not a regular file ("a character
    device", ...; None: a regular file), for messages (readers and writers alike)."""
    if stat.S_ISREG(mode):
        return None
    return next((what for test, what in FILE_KINDS if test(mode)), "not a regular file")


def describe(v: Any) -> str:
    """``v`` for a message without quoting text: a number as itself (an integer of over 40 digits
    by its digit count), true/false/null, a string as "a string of N characters", a short array of
    numbers as JSON, any other array or object by its size, anything else by its type."""
    if v is None or isinstance(v, bool):
        return json.dumps(v)
    if isinstance(v, (int, np.integer)):
        digits = len(str(abs(int(v))))
        return f"a {digits}-digit integer" if digits > 40 else str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v)) if math.isfinite(v) else str(float(v))
    if isinstance(v, str):
        return f"a string of {len(v)} character{'s' if len(v) != 1 else ''}"
    if isinstance(v, (list, tuple, np.ndarray)):
        items = np.asarray(v, dtype=object).tolist() if isinstance(v, np.ndarray) else list(v)
        numbers = [isinstance(x, (int, float)) and not isinstance(x, bool) for x in items]
        if all(numbers):
            s = "[" + ", ".join(describe(x) for x in items) + "]"
            if len(s) <= 60:
                return s
        size = f"an array of {len(items)} item{'s' if len(items) != 1 else ''}"
        if all(numbers):
            return size
        k = numbers.index(False)  # the first that is not a number, said (a pose with a true in it)
        x = items[k]
        what = "an array" if isinstance(x, (list, tuple)) else "an object" if isinstance(x, dict) else describe(x)
        return f"{size}, item {k} is {what}"
    if isinstance(v, dict):
        return f"an object of {len(v)} key{'s' if len(v) != 1 else ''}"
    kind = type(v).__name__
    return repr(v) if kind == "HugeInt" else f"a value of type {kind}"


def read_input(path: str | os.PathLike[str], kind: str, label: str | None = None) -> bytes:
    """The bytes of the regular file ``path`` of at most ``LIMITS[kind]`` bytes, else
    ScenarioError(``label``, reason); ``label`` names the file in the message (default: the path,
    escaped). ``kind``: a key of :data:`LIMITS` (``scenario``, ``calibration``, ``urdf``, ``mesh``,
    ``export``, ``sidecar``, ``manifest``, ``chunk``). Never blocks, never reads past the limit."""
    max_bytes, what = LIMITS[kind]
    name = printable(os.fsdecode(path)) if label is None else label
    if "\0" in os.fsdecode(path):
        raise ScenarioError(name, "cannot read: the file name holds a NUL character")

    def regular(mode: int, link: bool) -> None:
        if not stat.S_ISREG(mode):
            via = "a symbolic link to " if link else ""
            raise ScenarioError(name, f"is {via}{file_kind(mode)}, not {what}")

    try:
        link = stat.S_ISLNK(os.lstat(path).st_mode)
        st = os.stat(path)  # follows links: the target is what is checked
        regular(st.st_mode, link)
        if st.st_size > max_bytes:
            raise ScenarioError(name, f"{st.st_size} bytes, over the {_size(max_bytes)} limit of {what}")
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
        with open(fd, "rb") as f:
            regular(os.fstat(fd).st_mode, link)
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise ScenarioError(name, f"cannot read: {exc.strerror or type(exc).__name__}") from None
    if len(data) > max_bytes:
        raise ScenarioError(name, f"over the {_size(max_bytes)} limit of {what}")
    return data


def _size(n: int) -> str:
    return f"{n >> 20} MiB" if n >= _MIB and n % _MIB == 0 else f"{n} byte"


def read_text(path: str | os.PathLike[str], kind: str, label: str | None = None) -> str:
    """:func:`read_input` decoded as UTF-8 (a leading byte order mark dropped), else ScenarioError."""
    data = read_input(path, kind, label)
    try:
        return data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        name = printable(os.fsdecode(path)) if label is None else label
        raise ScenarioError(name, f"not UTF-8 text (byte {exc.start})") from None


def read_json(path: str | os.PathLike[str], kind: str, label: str | None = None) -> Any:
    """:func:`read_text` parsed by :func:`parse_json` (a key given twice, an integer Python cannot
    read, malformed JSON: one line naming the file, its text never quoted)."""
    text = read_text(path, kind, label)
    return parse_json(text, printable(os.fsdecode(path)) if label is None else label)


#: Digits of the longest integer Python's ``int()`` reads from text (its default
#: ``sys.get_int_max_str_digits()``; longer, json.loads raises a bare ValueError).
MAX_INT_TEXT_DIGITS = 4300


class DuplicateKeyError(ScenarioError):
    """A JSON object that gives a key twice (json.loads would keep the last one): ``key`` the key,
    escaped, for a reader whose keys are the program's own (a scenario: its key path); the message
    itself does not quote it (any other file's keys may be anything); ``why``: a reader's own words."""

    def __init__(self, where: str, key: str, why: str = "") -> None:
        super().__init__(where, why or "a key appears twice in one JSON object (a file edited by hand?)")
        self.key = key


class MalformedJsonError(ScenarioError):
    """Text that is not JSON (a syntax error: its line and column), or nested too deeply to parse."""


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise DuplicateKeyError("", printable(k))
        out[k] = v
    return out


def _int_of_text(text: str) -> int:
    digits = len(text.lstrip("-"))
    if digits > MAX_INT_TEXT_DIGITS:
        raise ScenarioError("", f"holds a {digits}-digit integer: over the {MAX_INT_TEXT_DIGITS} digits Python reads")
    return int(text)


def parse_json(text: str, where: str = "", parse_int: Callable[[str], Any] | None = None) -> Any:
    """JSON text -> objects, the project's one JSON parser; ScenarioError(``where``, reason), one
    line that never quotes the text, for what ``json.loads`` accepts silently or fails on without a
    position: a key given twice in one object (:class:`DuplicateKeyError`; json keeps the last),
    an integer of over :data:`MAX_INT_TEXT_DIGITS` digits (Python's bare ValueError), malformed
    JSON (its line, column and json's reason) or nesting too deep (:class:`MalformedJsonError`).
    ``parse_int``: json.loads's (default: ``int``, within :data:`MAX_INT_TEXT_DIGITS`); a
    ScenarioError it raises gets ``where``."""
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates, parse_int=parse_int or _int_of_text)
    except DuplicateKeyError as exc:
        raise DuplicateKeyError(where, exc.key) from None
    except ScenarioError as exc:
        raise ScenarioError(where, exc.why) from None
    except json.JSONDecodeError as exc:
        why = re.sub(r"( starting)? at$", "", exc.msg)  # "Unterminated string starting at" (the position follows)
        raise MalformedJsonError(where, f"malformed JSON at line {exc.lineno} column {exc.colno}: {why}") from None
    except RecursionError:
        raise MalformedJsonError(where, "JSON nested too deeply") from None


def read_npz(data: bytes, label: str, max_bytes: int = LIMITS["export"][0]) -> dict[str, np.ndarray]:
    """The arrays of an NPZ file's bytes, at most ``max_bytes`` once decompressed in all, no
    pickled object (``allow_pickle=False``); else ScenarioError(``label``, reason)."""
    arrays: dict[str, np.ndarray] = {}
    total = 0
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            for info in zf.infolist():
                total += info.file_size
                if total > max_bytes:
                    raise ScenarioError(label, f"its arrays are over the {_size(max_bytes)} limit")
                with zf.open(info) as member:
                    raw = member.read(max_bytes - total + info.file_size + 1)
                if len(raw) != info.file_size:
                    raise ScenarioError(label, "a member's size does not match the zip directory")
                arrays[info.filename.removesuffix(".npy")] = _npy(raw, label)
    except ScenarioError:
        raise
    except Exception as exc:  # BadZipFile, EOFError, zlib.error, ValueError (a pickled array), ...: one line
        raise ScenarioError(label, f"not a readable NPZ file ({type(exc).__name__})") from None
    if not arrays:
        raise ScenarioError(label, "not a readable NPZ file (empty)")
    return arrays


def _npy(raw: bytes, label: str) -> np.ndarray:
    """One ``.npy`` member: its header read first, so that a shape that does not match the bytes
    (a truncated file, or a header claiming 10^12 items) is refused before anything is allocated;
    object arrays (pickles) are refused."""
    f = io.BytesIO(raw)
    version = np.lib.format.read_magic(f)
    read_header = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
    shape, fortran, dtype = read_header(f)
    if dtype.hasobject:
        raise ScenarioError(label, "not a readable NPZ file (an array of Python objects: pickles are not read)")
    count = math.prod(shape)
    if count * dtype.itemsize != len(raw) - f.tell():
        raise ScenarioError(label, "not a readable NPZ file (an array's size does not match its header)")
    a = np.frombuffer(raw, dtype=dtype, count=count, offset=f.tell())
    return a.reshape(shape, order="F" if fortran else "C").copy()


def check_input_path(path: str | os.PathLike[str], kind: str, label: str | None = None) -> Path:
    """``path`` as a Path if it is a regular file within ``LIMITS[kind]`` (the checks of
    :func:`read_input`, nothing read): for a file handed to a library that opens it itself."""
    max_bytes, what = LIMITS[kind]
    name = printable(os.fsdecode(path)) if label is None else label
    if "\0" in os.fsdecode(path):
        raise ScenarioError(name, "cannot read: the file name holds a NUL character")
    try:
        link = stat.S_ISLNK(os.lstat(path).st_mode)
        st = os.stat(path)
    except OSError as exc:
        raise ScenarioError(name, f"cannot read: {exc.strerror or type(exc).__name__}") from None
    if not stat.S_ISREG(st.st_mode):
        raise ScenarioError(name, f"is {'a symbolic link to ' if link else ''}{file_kind(st.st_mode)}, not {what}")
    if st.st_size > max_bytes:
        raise ScenarioError(name, f"{st.st_size} bytes, over the {_size(max_bytes)} limit of {what}")
    return Path(path)
