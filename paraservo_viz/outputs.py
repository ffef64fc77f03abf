"""Writing output files safely: destinations checked before any long work, files written atomically.

* :func:`check_destination` / :func:`check_folder`: refuse, with one line naming the option and
  the reason, a destination that cannot be written (empty name, a folder, a missing folder, a
  folder that does not accept a new file: probed by creating and removing one, unknown extension).
* :class:`AtomicFile` and :func:`atomic_write`: the data goes to a temporary file in the same
  folder, which replaces the destination (``os.replace``) only once completely written and
  flushed to disk; on any failure (full disk, Ctrl-C) the temporary file is removed, so a reader
  sees either the old file or the complete new one, never part of it.
* :func:`json_safe`, :func:`json_text`: JSON has no Infinity/NaN: non-finite floats become ``null``.

Any layer may import this module (it imports only :mod:`.errors`).
"""

from __future__ import annotations

import io
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import IO, Any

from .errors import ParaservoError

_TEMP_PREFIX = ".paraservo-"


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _label(path: str | Path, option: str | None) -> str:
    return f"{option} {path}" if option else str(path)


def _why(exc: OSError) -> str:
    return exc.strerror or str(exc)


def check_destination(path: str | Path, option: str | None = "--out", extensions: Sequence[str] | None = None) -> Path:
    """``path`` as a Path if a file can be written there, else :class:`ParaservoError` (one line).

    Checked: a non-empty name, a known extension (``extensions``, lower case without the dot;
    None: any), not an existing folder, its folder exists and is a folder, and a new file can be
    created in it (a probe file is created and removed at once)."""
    if str(path) == "":
        raise ParaservoError(f"{option or 'output'}: empty file name")
    p = Path(path)
    where = _label(path, option)
    if extensions is not None:
        ext = p.suffix.lower().lstrip(".")
        if ext not in extensions:
            raise ParaservoError(f"{where}: unknown extension (use {', '.join('.' + e for e in extensions)})")
    if p.is_dir():
        raise ParaservoError(f"{where}: is a folder, not a file")
    folder = p.parent
    if not folder.exists():
        raise ParaservoError(f"{where}: the folder {folder} does not exist")
    if not folder.is_dir():
        raise ParaservoError(f"{where}: {folder} is not a folder")
    _probe(folder, where)
    return p


def check_folder(path: str | Path, option: str | None = "--out") -> Path:
    """``path`` as a Path if output files can be written in that folder (existing, or creatable:
    its nearest existing parent accepts a new entry); else :class:`ParaservoError`. Creates nothing."""
    if str(path) == "":
        raise ParaservoError(f"{option or 'output'}: empty folder name")
    p = Path(path)
    where = _label(path, option)
    existing = p
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        raise ParaservoError(f"{where}: {existing} is not a folder")
    _probe(existing, where)
    return p


def _probe(folder: Path, where: str) -> None:
    try:
        fd, name = tempfile.mkstemp(prefix=_TEMP_PREFIX, suffix=".probe", dir=folder)
    except OSError as exc:
        raise ParaservoError(f"{where}: cannot write in {folder} ({_why(exc)})") from None
    os.close(fd)
    os.unlink(name)


class AtomicFile:
    """A file written under a temporary name in the destination's folder and moved into place by
    :meth:`commit` (``os.replace``); :meth:`discard` removes it. As a context manager it yields
    the open binary file and commits on success, discards on any exception (Ctrl-C included).
    OS errors become :class:`ParaservoError` naming ``option`` (e.g. ``--out``) and the path."""

    def __init__(self, path: str | Path, option: str | None = None) -> None:
        self.path = Path(path)
        self.option = option
        try:
            fd, self.temp = tempfile.mkstemp(prefix=_TEMP_PREFIX, suffix=".tmp", dir=self.path.parent or ".")
        except OSError as exc:
            raise self.error(exc) from None
        try:
            self.file: IO[bytes] = os.fdopen(fd, "wb")
        except BaseException:
            os.close(fd)
            os.unlink(self.temp)
            raise

    def error(self, exc: OSError) -> ParaservoError:
        return ParaservoError(f"{_label(self.path, self.option)}: cannot write ({_why(exc)})")

    def write(self, data: bytes) -> None:
        try:
            self.file.write(data)
        except OSError as exc:
            raise self.error(exc) from None

    def finish(self) -> None:
        """Flush to disk and give the file the mode a new file would have (or the old file's)."""
        try:
            self.file.flush()
            os.fsync(self.file.fileno())
            self.file.close()
            try:
                mode = os.stat(self.path).st_mode & 0o7777
            except OSError:
                mode = 0o666 & ~_umask()
            os.chmod(self.temp, mode)
        except OSError as exc:
            raise self.error(exc) from None

    def commit(self) -> None:
        self.finish()
        self.replace()

    def replace(self) -> None:
        try:
            os.replace(self.temp, self.path)
        except OSError as exc:
            raise self.error(exc) from None

    def discard(self) -> None:
        try:
            self.file.close()
        except OSError:
            pass
        try:
            os.unlink(self.temp)
        except FileNotFoundError:
            pass

    def __enter__(self) -> IO[bytes]:
        return self.file

    def __exit__(self, kind: Any, exc: Any, tb: Any) -> None:
        if kind is None:
            try:
                self.commit()
            except BaseException:
                self.discard()
                raise
        else:
            self.discard()
            if isinstance(exc, OSError):
                raise self.error(exc) from None


Writer = Callable[[IO[bytes]], None]


def text_writer(write: Callable[[IO[str]], None]) -> Writer:
    """A :data:`Writer` from a function that writes text (UTF-8, newlines as written): e.g. a CSV
    written row by row, never held whole in memory."""

    def to_bytes(f: IO[bytes]) -> None:
        text = io.TextIOWrapper(f, encoding="utf-8", newline="")  # type: ignore[arg-type]
        write(text)
        text.flush()
        text.detach()

    return to_bytes


def write_files(items: Iterable[tuple[str | Path, bytes | str | Writer]], option: str | None = None) -> None:
    """Write several files all or nothing (as far as a file system allows): each to a temporary
    file first; only when every one is complete are they moved into place, in the given order.
    A value is the content (bytes, or text written as UTF-8) or a function writing to the open
    binary file. On any failure every temporary file is removed and nothing is replaced."""
    pending: list[AtomicFile] = []
    try:
        for path, content in items:
            f = AtomicFile(path, option)
            pending.append(f)
            try:
                if callable(content):
                    content(f.file)
                else:
                    f.write(content.encode() if isinstance(content, str) else content)
            except OSError as exc:
                raise f.error(exc) from None
            f.finish()
        for f in pending:
            f.replace()
    except BaseException:
        for f in pending:
            f.discard()
        raise


def atomic_write(path: str | Path, content: bytes | str | Writer, option: str | None = None) -> None:
    """Write one file atomically (see :func:`write_files`)."""
    write_files([(path, content)], option)


def json_text(obj: dict[str, Any]) -> str:
    """A JSON object as text, one top-level key a line (readable, yet compact for long arrays);
    non-finite floats as null (:func:`json_safe`)."""
    items = [f"{json.dumps(k)}: {json.dumps(json_safe(v), allow_nan=False)}" for k, v in obj.items()]
    return "{\n " + ",\n ".join(items) + "\n}\n"


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float (inf, -inf, nan) replaced by None (JSON ``null``),
    in nested dicts, lists and tuples: ``json.dumps(json_safe(v), allow_nan=False)`` is valid JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value
