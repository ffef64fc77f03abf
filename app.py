"""Start the paraservo-viz app: ``python app.py [--host 127.0.0.1] [--port 8080] [--scenario paper|FILE.json]``."""

import sys

from paraservo_viz.app.main import main

if __name__ == "__main__":
    sys.exit(main())
