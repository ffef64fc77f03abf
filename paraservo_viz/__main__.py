"""``python -m paraservo_viz`` and the ``paraservo-viz`` command (:func:`main`): the command line,
a Ctrl-C while its modules load ending it with ``interrupted`` (:func:`~.console.interruptible_start`;
the package's ``__init__`` loads nothing, so that holds from the interpreter's start)."""

import sys
from collections.abc import Callable

from .console import interruptible_start


def _load() -> Callable[[], int]:
    from .cli import main as cli_main

    return cli_main


def main() -> int:
    """The command line (:func:`paraservo_viz.cli.main`)."""
    return interruptible_start(_load)


if __name__ == "__main__":
    sys.exit(main())
