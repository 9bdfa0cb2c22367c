"""``python -m fusion_slam``: the ``fusion-slam`` command line."""

import sys

from fusion_slam.cli import main

if __name__ == "__main__":
    sys.exit(main())
