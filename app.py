"""paraservo-viz interactive app (viser). Not implemented yet: see issue 4."""

import sys

if __name__ == "__main__":
    print("not yet: the viser app is issue 4; use `python -m paraservo_viz simulate` meanwhile")
    sys.exit(0)
