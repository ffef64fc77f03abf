"""Command line: ``python -m paraservo_viz simulate|render|plot|compare|basin|sweep|track ...``, one
module per command (:mod:`.simulate`, :mod:`.render`, :mod:`.plot`, :mod:`.compare`, :mod:`.basin`,
:mod:`.track`; what they share in
:mod:`.common`). May import: every layer (the CLI is the top); heavy layers (imaging, OpenCV) are
imported inside the commands, so ``--help`` stays fast.

Bad input exits with status 2 and one line on stderr, before any long work (options, scenario and
every output destination are checked first); unexpected errors exit 1 with one line and the
traceback in the log file (see :func:`log_path`). Nothing prints a traceback to the user.
Outputs are written atomically (:mod:`.outputs`): complete or not at all.

Ctrl-C (exit 130, ``interrupted`` on a line of its own): ``simulate`` ends the run at the next
step and writes and prints what was done, marked ``interrupted at step k`` (a second Ctrl-C
stops at once, writing nothing); the other commands write nothing (``basin`` leaves no folder).
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Sequence

from ..console import EXIT_BAD_INPUT, Parser, log_path, setup_logging
from ..errors import ParaservoError
from . import basin, compare, plot, render, simulate, sweep, track
from .common import EXIT_INTERRUPTED, STATUS

log = logging.getLogger("paraservo_viz")
#: The commands, in the order ``--help`` lists them.
COMMANDS = (simulate, render, plot, compare, basin, sweep, track)


def build_parser() -> Parser:
    parser = Parser(prog="paraservo-viz", description="Paracatadioptric visual servoing from lines")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    setup_logging()
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except ParaservoError as exc:
        STATUS.end()
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        STATUS.end()
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # last resort: one line for the user, details in the log
        STATUS.end()
        log.exception("unexpected error")
        print(f"internal error: {type(exc).__name__}: {exc} (details in {log_path()})", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
