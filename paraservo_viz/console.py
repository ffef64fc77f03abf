"""What both command lines (``python -m paraservo_viz`` and ``python app.py``) share: an argument
parser whose errors are one line (exit 2), the log file that keeps the details of errors, and
the process's environment made safe: closed standard streams (``2>&-``), a broken pipe, a full
disk, too many open files, an unwritable log (:func:`guarded_main`)."""

from __future__ import annotations

import argparse
import errno
import fcntl
import io
import logging
import math
import os
import resource
import signal
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .errors import ParaservoError, printable

log = logging.getLogger("paraservo_viz")
EXIT_BAD_INPUT = 2
#: Exit status after a Ctrl-C (128 + SIGINT, as a shell reports it).
EXIT_INTERRUPTED = 130
#: Exit status after a broken pipe (``... | head``): 128 + SIGPIPE, the shell's convention.
EXIT_BROKEN_PIPE = 141
#: Errors of the environment, not of the program (exit 2, one line): errno -> what to do.
ENVIRONMENT_ERRORS = {
    errno.EMFILE: "raise the limit of open files (ulimit -n)",
    errno.ENFILE: "the system's table of open files is full",
    errno.ENOSPC: "free some disk space",
    errno.EDQUOT: "the disk quota is reached",
    errno.EROFS: "the file system is read-only",
}


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) instead of usage dumps, and options spelled out:
    no prefix matching (``--no 1`` would silently be ``--noise 1``, and a new option could change
    what an old abbreviation means)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # type: ignore[override]
        raise ParaservoError(f"{self.prog}: {message} (see --help)")


#: An integer option's most digits: a longer one is described by its count, never echoed.
MAX_INT_DIGITS = 40


def finite_float(text: str) -> float:
    """An option's number: a finite float, else an argparse error naming what was typed (``1e400``,
    ``nan``: the value typed, not the ``inf`` it reads as; 400 digits by their count; text only by
    its length). Digits are ASCII ones: Python's float reads "０.５" or Arabic-Indic digits too,
    which a log or a shell history shows as another number than a reader sees."""
    t = text.strip()
    if not t.isascii():
        raise argparse.ArgumentTypeError(f"not a number in ASCII digits ({a_text_of(t)})")
    try:
        value = float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number ({a_text_of(t)})") from None
    if not math.isfinite(value):
        shown = t if len(t) <= 24 else f"a {len(t)}-character number"
        raise argparse.ArgumentTypeError(f"must be a finite number, got {shown}")
    return value


def option_int(text: str) -> int:
    """An option's integer, else an argparse error: text only by its length, an integer of over
    :data:`MAX_INT_DIGITS` digits by its count (the range checks after it then print a short one)."""
    t = text.strip()
    if not t.isascii():  # as finite_float: int() reads other scripts' digits too
        raise argparse.ArgumentTypeError(f"not an integer in ASCII digits ({a_text_of(t)})")
    digits = len(t.lstrip("+-"))
    if t.lstrip("+-").isdigit() and digits > MAX_INT_DIGITS:
        raise argparse.ArgumentTypeError(
            f"must be an integer of at most {MAX_INT_DIGITS} digits, got a {digits}-digit integer"
        )
    try:
        return int(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer ({a_text_of(t)})") from None


def a_text_of(text: str) -> str:
    """What was typed, by its length only: ``a text of 1 character``, ``a text of 12 characters``."""
    return f"a text of {len(text)} character{'s' if len(text) != 1 else ''}"


def log_path() -> Path:
    """Where details of errors go: $PARASERVO_LOG, else <tmp>/paraservo-viz.log."""
    return Path(os.environ.get("PARASERVO_LOG", default_log_path()))


def default_log_path() -> Path:
    return Path(tempfile.gettempdir()) / "paraservo-viz.log"


class _LogFile(logging.FileHandler):
    """The log file; a failed write (a full disk, ``PARASERVO_LOG=/dev/full``) is remembered in
    :attr:`failure` instead of logging's own traceback on stderr."""

    failure: str | None = None

    def handleError(self, record: logging.LogRecord) -> None:  # noqa: N802 (logging's name)
        exc = sys.exc_info()[1]
        self.failure = (exc.strerror if isinstance(exc, OSError) else None) or type(exc).__name__


#: Why the log named by $PARASERVO_LOG could not be opened (None: it was, or it is not set).
_log_problem: list[str] = []


def setup_logging() -> None:
    """Log to :func:`log_path`; if $PARASERVO_LOG cannot be opened, to the default log (the
    error messages say so: :func:`log_where`); if neither can, nowhere."""
    if any(isinstance(h, logging.FileHandler) for h in log.handlers):
        return
    h: logging.Handler = logging.NullHandler()
    for path in dict.fromkeys((log_path(), default_log_path())):
        try:
            h = _LogFile(path)
            break
        except OSError as exc:
            if not _log_problem:
                _log_problem.append(f"{_log_name(path)} cannot be opened: {exc.strerror or exc}")
    h.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    log.addHandler(h)
    log.setLevel(logging.INFO)


def _log_name(path: str | Path) -> str:
    """The log as the user knows it: ``PARASERVO_LOG=PATH`` when they set it, else ``the log PATH``."""
    given = os.environ.get("PARASERVO_LOG")
    if given is not None and os.path.abspath(given) == os.path.abspath(path):
        return f"PARASERVO_LOG={given}"
    return f"the log {path}"


def log_where() -> str:
    """Where the details of the error just logged are, for the user's line: ``details in PATH``,
    or why there are none (the log the user set, and why it cannot be written)."""
    handler = next((h for h in log.handlers if isinstance(h, logging.FileHandler)), None)
    problem = "; ".join(_log_problem)
    if handler is None:
        return f"no details kept: {problem}" if problem else "no details kept"
    if isinstance(handler, _LogFile) and handler.failure is not None:
        return f"no details kept: {_log_name(handler.baseFilename)} cannot be written: {handler.failure}"
    return f"details in {handler.baseFilename}" + (f"; {problem}" if problem else "")


def open_std_streams() -> None:
    """Give a closed standard stream (``2>&-``, ``>&-``, ``<&-``), or an output stream open for
    reading only, /dev/null: Python then has ``sys.stderr`` None or unwritable (every print to
    it would fail), and the next file opened would take its descriptor (a traceback written
    into an output file)."""
    for fd in (0, 1, 2):
        if not _usable(fd, output=fd > 0):
            null = os.open(os.devnull, os.O_RDWR)
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
    for name, fd in (("stdout", 1), ("stderr", 2)):
        if getattr(sys, name) is None:
            stream = io.TextIOWrapper(io.FileIO(fd, "w", closefd=False), line_buffering=True, errors="backslashreplace")
            setattr(sys, name, stream)


def _usable(fd: int, output: bool) -> bool:
    """``fd`` is open (and, for an output, open for writing)."""
    try:
        flags = fcntl.fcntl(fd, fcntl.F_GETFL)
    except OSError:
        return False
    return not output or flags & os.O_ACCMODE != os.O_RDONLY


def _interrupted_early(signum: int, frame: object) -> None:
    try:
        os.write(2, b"interrupted\n")
    finally:
        os._exit(EXIT_INTERRUPTED)


def interruptible_start(load: Callable[[], Callable[[], int]]) -> int:
    """Run the entry point that ``load()`` imports and returns (the command line's, the app's),
    a Ctrl-C while it is imported ending the process with ``interrupted``, exit 130 (it printed a
    Python traceback: the imports take the first few tenths of a second); the entry point handles
    the later ones itself."""
    previous = signal.getsignal(signal.SIGINT)
    if previous is signal.SIG_IGN:  # started with SIGINT ignored (a background job): it stays so
        return load()()
    signal.signal(signal.SIGINT, _interrupted_early)
    entry = load()
    signal.signal(signal.SIGINT, previous)
    return entry()


def say(line: str) -> None:
    """Print one line on stderr, control characters escaped (:func:`~paraservo_viz.errors.printable`:
    an option typed with a newline or a terminal escape, ``--st\x1b]0;title\x07eps``, is echoed
    by argparse's message); a stderr that cannot be written (full, closed pipe) is ignored."""
    try:
        print(printable(line), file=sys.stderr, flush=True)
    except (OSError, ValueError, AttributeError):
        pass


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that Python's flush at exit finds no unwritable data
    (which would print ``Exception ignored ... BrokenPipeError``)."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
        os.close(null)
    except (OSError, ValueError, AttributeError):
        pass


class _StdoutError(Exception):
    """Writing to stdout failed with :attr:`error` (a broken pipe, a full disk)."""

    def __init__(self, error: OSError) -> None:
        super().__init__(str(error))
        self.error = error


class _Stdout:
    """``sys.stdout`` whose write and flush failures are :class:`_StdoutError`: told apart from
    the command's other OS errors, whatever the stream's buffering (a device is unbuffered)."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream

    def write(self, text: str) -> int:
        try:
            return self.stream.write(text)
        except OSError as exc:
            raise _StdoutError(exc) from None

    def flush(self) -> None:
        try:
            self.stream.flush()
        except OSError as exc:
            raise _StdoutError(exc) from None

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)


def environment_advice(code: int) -> str:
    """What to do about an error of the environment (:data:`ENVIRONMENT_ERRORS`), with the
    present limit of open files for EMFILE."""
    advice = ENVIRONMENT_ERRORS[code]
    if code == errno.EMFILE:
        soft = resource.getrlimit(resource.RLIMIT_NOFILE)[0]
        advice += f", now {soft}" if soft != resource.RLIM_INFINITY else ""
    return advice


def guarded_main(run: Callable[[], int]) -> int:
    """``run()`` with the environment's failures as one line each, never a traceback:
    a broken pipe on stdout ends quietly (:data:`EXIT_BROKEN_PIPE`); stdout that cannot be
    written (``> /dev/full``), too many open files, a full disk: ``error: ...``, exit 2.
    Anything else propagates (the caller's last resort)."""
    stdout = sys.stdout
    sys.stdout = _Stdout(stdout)  # type: ignore[assignment]
    try:
        code = run()
        sys.stdout.flush()
        return code
    except _StdoutError as exc:
        _silence_stdout()
        if isinstance(exc.error, BrokenPipeError):
            return EXIT_BROKEN_PIPE
        say(f"error: standard output: cannot write ({exc.error.strerror or exc.error})")
        return EXIT_BAD_INPUT
    except OSError as exc:
        if exc.errno in ENVIRONMENT_ERRORS:
            say(f"error: {exc.strerror or exc}: {environment_advice(exc.errno)}")
            return EXIT_BAD_INPUT
        raise
    except ImportError as exc:  # a module that cannot be loaded for want of file descriptors
        if os.strerror(errno.EMFILE) not in str(exc):
            raise
        say(f"error: {os.strerror(errno.EMFILE)}: {environment_advice(errno.EMFILE)}")
        return EXIT_BAD_INPUT
    finally:
        sys.stdout = stdout
