"""What both command lines (``python -m paraservo_viz`` and ``python app.py``) share: an argument
parser whose errors are one line (exit 2), and the log file that keeps the details of errors."""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
from pathlib import Path

from .errors import ParaservoError

log = logging.getLogger("paraservo_viz")
EXIT_BAD_INPUT = 2


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) instead of usage dumps."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise ParaservoError(f"{self.prog}: {message} (see --help)")


def log_path() -> Path:
    """Where details of errors go: $PARASERVO_LOG, else <tmp>/paraservo-viz.log."""
    return Path(os.environ.get("PARASERVO_LOG", Path(tempfile.gettempdir()) / "paraservo-viz.log"))


def setup_logging() -> None:
    if any(isinstance(h, logging.FileHandler) for h in log.handlers):
        return
    try:
        h: logging.Handler = logging.FileHandler(log_path())
    except OSError:
        h = logging.NullHandler()
    h.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    log.addHandler(h)
    log.setLevel(logging.INFO)
