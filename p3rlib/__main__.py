"""``python -m p3rlib``: the command line (:mod:`p3rlib.cli`)."""

import sys

try:  # Ctrl-C while the CLI's libraries are still importing: one line, like everywhere else
    from .cli import main
except KeyboardInterrupt:  # pragma: no cover - needs a Ctrl-C at the right moment
    print("interrupted", file=sys.stderr)
    sys.exit(130)

if __name__ == "__main__":
    sys.exit(main())
