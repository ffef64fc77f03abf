"""Writing output files safely: destinations checked before any long work, files written atomically.

* :func:`check_destination` / :func:`check_folder`: refuse, with one line naming the option and
  the reason, a destination that cannot be written (empty name, a name too long for the file
  system, a folder, a missing folder, a folder that does not accept a new file: probed by creating
  and removing one, unknown extension, an existing device, FIFO or socket, one of the command's
  input files: :func:`check_not_input`); for a folder (:func:`check_folder`, :func:`folder_problem`)
  also a dangling symbolic link, a link loop or a file on the way, said at the entry at fault.
* A symbolic link as destination is written through: its target is replaced (the link is kept),
  with the target's permissions; a new file gets the user's umask (``0o666 & ~umask``).
* :class:`AtomicFile` and :func:`atomic_write`: the data goes to a temporary file in the same
  folder, which replaces the destination (``os.replace``) only once completely written and
  flushed to disk; on any failure (full disk, Ctrl-C) the temporary file is removed, so a reader
  sees either the old file or the complete new one, never part of it.
* :func:`json_safe`, :func:`json_text`: JSON has no Infinity/NaN: non-finite floats become ``null``.

Any layer may import this module (it imports only :mod:`.errors`).
"""

from __future__ import annotations

import errno
import io
import json
import math
import os
import stat
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import IO, Any

from .errors import ParaservoError
from .inputs import file_kind

_TEMP_PREFIX = ".paraservo-"


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def shown(path: str | Path) -> str:
    """A path as one printable line: control characters escaped (``\\n``, ``\\x1b``)."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(path))


def _label(path: str | Path, option: str | None) -> str:
    return f"{option} {shown(path)}" if option else shown(path)


#: Longest file name (bytes) where the file system does not say; longest path + 1 (Linux).
NAME_MAX = 255
PATH_MAX = 4096


def write_target(path: str | Path) -> Path:
    """The file a write to ``path`` replaces: ``path`` itself, or the file a symbolic link
    points to (followed to the end; the link itself is kept)."""
    p = Path(path)
    return Path(os.path.realpath(p)) if p.is_symlink() else p


def _check_name_length(p: Path, where: str) -> None:
    """Refuse a file name longer than the folder's file system allows (``NAME_MAX`` bytes), a
    folder name on the way longer than ``NAME_MAX`` (any test of such a path fails with "File name
    too long"), or a path longer than the system's limit (``PATH_MAX``, 4096 bytes on Linux)."""
    length = len(os.fsencode(str(p)))
    if length >= PATH_MAX:
        raise ParaservoError(f"{where}: the path is {length} bytes long, over the limit of {PATH_MAX - 1}")
    for part in p.parent.parts:
        if (size := len(os.fsencode(part))) > NAME_MAX:
            raise ParaservoError(f"{where}: a folder name in the path is {size} bytes long, over the limit {NAME_MAX}")
    size = len(os.fsencode(p.name))
    try:
        limit = os.pathconf(p.parent, "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = NAME_MAX
    if size > limit:
        raise ParaservoError(f"{where}: the file name is {size} bytes long, over the limit of {limit}")


def _check_kind(target: Path, where: str) -> None:
    """Refuse an existing destination that is not a regular file (a device, a FIFO, a socket,
    a folder): replacing it would break it, and writing to it would never end or block."""
    try:
        mode = os.stat(target).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return  # a new file (a folder that is missing or not one: said by check_destination)
    except OSError as exc:
        raise ParaservoError(f"{where}: cannot write ({_why(exc)})") from None
    if stat.S_ISDIR(mode):
        raise ParaservoError(f"{where}: is a folder, not a file")
    kind = file_kind(mode)
    if kind is not None:
        raise ParaservoError(f"{where}: is {kind}, not a regular file")


def check_not_input(path: str | Path, inputs: Iterable[tuple[str, str | Path]], option: str | None = "--out") -> None:
    """Refuse (one line) a destination that is one of the command's inputs ``(what, path)``
    (e.g. ``("scenario file", "s.json")``): compared by resolved path and by
    :func:`os.path.samefile` (hard links, bind mounts), so a write never replaces what was read."""
    target = Path(os.path.realpath(path))
    for what, source in inputs:
        same = Path(os.path.realpath(source)) == target
        if not same:
            try:
                same = os.path.samefile(source, path)
            except (OSError, ValueError):
                same = False
        if same:
            raise ParaservoError(f"{_label(path, option)}: is the {what} {shown(source)} (it would be overwritten)")


def _why(exc: OSError) -> str:
    return exc.strerror or str(exc)


def check_destination(
    path: str | Path,
    option: str | None = "--out",
    extensions: Sequence[str] | None = None,
    inputs: Iterable[tuple[str, str | Path]] = (),
) -> Path:
    """``path`` as a Path if a file can be written there, else :class:`ParaservoError` (one line).

    Checked: a non-empty name, a known extension (``extensions``, lower case without the dot;
    None: any), a name the file system accepts (length), not an existing folder, device, FIFO or
    socket (a symbolic link: its target, see :func:`write_target`), its folder exists and is a
    folder, a new file can be created in it (a probe file is created and removed at once), and
    it is none of ``inputs`` (:func:`check_not_input`)."""
    if str(path) == "":
        raise ParaservoError(f"{option or 'output'}: empty file name")
    p = Path(path)
    where = _label(path, option)
    if extensions is not None:
        ext = p.suffix.lower().lstrip(".")
        if ext not in extensions:
            raise ParaservoError(f"{where}: unknown extension (use {', '.join('.' + e for e in extensions)})")
    _check_name_length(p, where)
    p = write_target(p)
    _check_name_length(p, where)
    _check_kind(p, where)
    check_not_input(path, inputs, option)
    folder = p.parent
    if not folder.exists():
        raise ParaservoError(f"{where}: the folder {shown(folder)} does not exist")
    if not folder.is_dir():
        raise ParaservoError(f"{where}: {shown(folder)} is not a folder")
    _probe(folder, where)
    return Path(path)


def check_folder(path: str | Path, option: str | None = "--out") -> Path:
    """``path`` as a Path if output files can be written in that folder (existing, or creatable:
    its nearest existing parent accepts a new entry); else :class:`ParaservoError`. Creates nothing.
    Refused (:func:`folder_problem`): a symbolic link whose target is missing (dangling) or that
    loops, a path through a file, an existing entry that is not a folder."""
    if str(path) == "":
        raise ParaservoError(f"{option or 'output'}: empty folder name")
    p = Path(path)
    where = _label(path, option)
    _check_name_length(p / "x", where)
    existing, why = _nearest_folder(p)
    if why is not None:
        raise ParaservoError(f"{where}: {why}")
    _probe(existing, where)
    return p


def folder_problem(path: str | Path) -> str | None:
    """Why no folder can be (or be created) at ``path``, in a few words naming the entry at fault
    (``"d is a symbolic link to a missing file (dangling)"``, ``"f is a file, not a folder"``); None if
    it is a folder, or can be created in its nearest existing parent (not probed: see
    :func:`check_folder`)."""
    return _nearest_folder(Path(path))[1]


def _nearest_folder(p: Path) -> tuple[Path, str | None]:
    """The nearest existing folder on the way to ``p`` (``p`` itself, or the parent its missing
    part would be created in), and why it cannot serve (None: it can). Each entry is looked at with
    ``lstat`` first, so that a link is judged by its target: a missing one, or a loop, is said."""
    entry = p
    while True:
        try:
            mode = os.lstat(entry).st_mode
        except (FileNotFoundError, NotADirectoryError) as exc:
            if entry.parent == entry:
                return entry, f"cannot write ({_why(exc)})"
            entry = entry.parent  # missing (to be created), or a file on the way: said at that entry
            continue
        except OSError as exc:
            if exc.errno == errno.ELOOP and entry.parent != entry:
                entry = entry.parent  # a link loop on the way: said at the link
                continue
            return entry, f"{shown(entry)}: cannot be read ({_why(exc)})"
        if stat.S_ISLNK(mode):
            try:
                mode = os.stat(entry).st_mode
            except FileNotFoundError:
                return entry, f"{shown(entry)} is a dangling symbolic link (its target does not exist), not a folder"
            except OSError as exc:
                if exc.errno == errno.ELOOP:
                    return entry, f"{shown(entry)} is a symbolic link that loops, not a folder"
                return entry, f"{shown(entry)}: cannot be read ({_why(exc)})"
        if not stat.S_ISDIR(mode):
            kind = file_kind(mode)
            return entry, f"{shown(entry)} is {'a file' if kind is None else kind}, not a folder"
        return entry, None


def _probe(folder: Path, where: str) -> None:
    try:
        fd, name = tempfile.mkstemp(prefix=_TEMP_PREFIX, suffix=".probe", dir=folder)
    except OSError as exc:
        raise ParaservoError(f"{where}: cannot write in {shown(folder)} ({_why(exc)})") from None
    os.close(fd)
    os.unlink(name)


class AtomicFile:
    """A file written under a temporary name in the destination's folder and moved into place by
    :meth:`commit` (``os.replace``); :meth:`discard` removes it. As a context manager it yields
    the open binary file and commits on success, discards on any exception (Ctrl-C included).
    OS errors become :class:`ParaservoError` naming ``option`` (e.g. ``--out``) and the path.
    A symbolic link is written through (:func:`write_target`): its target is replaced. A target
    that exists and is not a regular file (a device, a FIFO, a socket, a folder: also through a
    link) is refused, whoever writes: replacing ``/dev/zero`` through a link must never happen.
    ``suffix`` ends the temporary name (``.mp4``: for a library that writes :attr:`temp` itself and
    picks the format by the name; the name stays short whatever the destination's)."""

    def __init__(self, path: str | Path, option: str | None = None, suffix: str = ".tmp") -> None:
        self.path = Path(path)
        self.target = write_target(self.path)
        self.option = option
        _check_kind(self.target, _label(self.path, option))
        try:
            fd, self.temp = tempfile.mkstemp(prefix=_TEMP_PREFIX, suffix=suffix, dir=self.target.parent or ".")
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
        """Flush to disk and give the file the old file's permissions (a regular file's only),
        else those a new file would have (``0o666 & ~umask``)."""
        try:
            self.file.flush()
            os.fsync(self.file.fileno())
            self.file.close()
            try:
                st = os.stat(self.target)
                mode = st.st_mode & 0o777 if stat.S_ISREG(st.st_mode) else 0o666 & ~_umask()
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
            os.replace(self.temp, self.target)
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


def check_entries(folder: Path, names: Iterable[str], option: str | None = "--out") -> None:
    """The files a command will write in ``folder`` (an output folder, checked by
    :func:`check_folder`) that exist already, each checked as a destination (:func:`check_destination`:
    a folder, a device, a FIFO of that name is refused before the runs, not when the outputs are
    written after them)."""
    for name in names:
        path = folder / name
        if os.path.lexists(path):
            check_destination(path, option)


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
