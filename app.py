"""Start the paraservo-viz app: ``python app.py [--host 127.0.0.1] [--port 8080] [--scenario paper|FILE.json]``."""

import sys
from collections.abc import Callable

from paraservo_viz.console import interruptible_start


def _load() -> Callable[[], int]:
    from paraservo_viz.app.main import main

    return main


if __name__ == "__main__":
    sys.exit(interruptible_start(_load))  # a Ctrl-C while the app's modules load: "interrupted", 130
