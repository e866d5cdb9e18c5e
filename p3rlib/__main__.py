"""``python -m p3rlib``: the command line (:mod:`p3rlib.cli`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
