"""Command line: ``python -m paraservo_viz simulate|render|plot|compare|basin|sweep|track ...``, one
module per command (:mod:`.simulate`, :mod:`.render`, :mod:`.plot`, :mod:`.compare`, :mod:`.basin`,
:mod:`.track`; what they share in
:mod:`.common`). May import: every layer (the CLI is the top); heavy layers (imaging, OpenCV) are
imported inside the commands, so ``--help`` stays fast.

Bad input exits with status 2 and one line on stderr, before any long work (options, scenario and
every output destination are checked first); unexpected errors exit 1 with one line and the
traceback in the log file (see :func:`~paraservo_viz.console.log_where`). Nothing prints a traceback to the user;
the environment's failures (broken pipe, closed stderr, full disk, too many open files) are one line
or, for a broken pipe, quiet (:func:`~paraservo_viz.console.guarded_main`).
Outputs are written atomically (:mod:`.outputs`): complete or not at all.

Ctrl-C (exit 130, ``interrupted`` on a line of its own; ``sweep``: ``interrupted: kept k of n
chunks in DIR: run the same command to resume``, one line): ``simulate`` ends the run at the next
step and writes and prints what was done, marked ``interrupted at step k`` (a second Ctrl-C
stops at once, writing nothing); the other commands write nothing (``basin`` leaves no folder).
"""

from __future__ import annotations

import importlib
import logging
import sys
from collections.abc import Sequence

from ..console import EXIT_BAD_INPUT, Parser, guarded_main, log_where, open_std_streams, say, setup_logging
from ..errors import ParaservoError
from .common import EXIT_INTERRUPTED, STATUS, interrupt_said, stop_children

log = logging.getLogger("paraservo_viz")
#: The commands (a module of this package each), in the order ``--help`` lists them.
COMMANDS = ("simulate", "render", "plot", "compare", "basin", "sweep", "track")


def build_parser(only: str | None = None) -> Parser:
    """The parser of every command, or of command ``only``: a command's module (and what its
    options need, e.g. ``plot``'s panel names from matplotlib's layer) is imported only when that
    command runs or ``--help`` lists them all."""
    parser = Parser(prog="paraservo-viz", description="Paracatadioptric visual servoing from lines")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name in COMMANDS if only is None else (only,):
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def _command(argv: Sequence[str]) -> str | None:
    """The command named by ``argv``'s first word, if it is one (else None: every command is
    registered, for ``--help`` or argparse's message)."""
    return argv[0] if argv and argv[0] in COMMANDS else None


def main(argv: Sequence[str] | None = None) -> int:
    """The command line: exit status 0, 2 (bad input, an environment failure: one line), 130
    (Ctrl-C), 141 (broken pipe, quiet) or 1 (an internal error: one line, details in the log)."""
    open_std_streams()
    setup_logging()
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        return guarded_main(lambda: _run(argv))
    except Exception as exc:  # last resort: one line for the user, details in the log
        _end_status()
        log.exception("unexpected error")
        say(f"internal error: {type(exc).__name__}: {exc} ({log_where()})")
        return 1


def _run(argv: Sequence[str]) -> int:
    interrupt_said(reset=True)
    try:
        args = build_parser(_command(argv)).parse_args(argv)
        return int(args.func(args))
    except ParaservoError as exc:
        _end_status()
        say(f"error: {exc}")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        _end_status()
        stop_children()
        if not interrupt_said(reset=True):  # sweep said it with what it kept: one line
            say("interrupted")
        return EXIT_INTERRUPTED


def _end_status() -> None:
    try:
        STATUS.end()
    except OSError:
        pass


if __name__ == "__main__":
    sys.exit(main())
