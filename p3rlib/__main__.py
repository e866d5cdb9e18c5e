"""Command line: ``python -m p3rlib reproduce`` and ``python -m p3rlib simulate``.

Bad input ends with a one-line message on stderr and exit code 2; outputs are
written to a temporary place first and moved into position only when complete.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

from .davies import SingularNetworkError

USAGE_ERROR = 2


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m p3rlib",
        description="Reproduce the P3R smooth-switching experiment (Figures 3 to 6 and a "
                    "scorecard), or simulate one scenario.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    r = sub.add_parser("reproduce", help="fit the reconstruction, simulate both methods, "
                                         "write figures, CSVs and the scorecard")
    r.add_argument("--out", default="results", help="output folder (default: results/)")
    r.add_argument("--scenario", help="start scenario JSON (default: the reconstruction)")
    r.add_argument("--no-fit", action="store_true",
                   help="use the scenario as given instead of fitting q_A0 and v_A")
    r.add_argument("--quiet", action="store_true", help="no progress bars")
    s = sub.add_parser("simulate", help="simulate one scenario and write a CSV")
    s.add_argument("--scenario", help="scenario JSON file (default: the reconstruction)")
    s.add_argument("--method", choices=("abrupt", "smooth"), required=True)
    s.add_argument("--out", required=True, help="CSV file to write")
    return p


def _atomic_file(path: Path, write) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _simulate(args) -> int:
    from .io import write_csv
    from .scenario import load_scenario
    from .simulate import simulate

    out = Path(args.out)
    if out.exists() and out.is_dir():
        raise ValueError(f"--out {out} is a folder; give a CSV file name")
    sc = load_scenario(args.scenario)
    result = simulate(sc, args.method)
    _atomic_file(out, lambda p: write_csv(result, p))
    print(f"wrote {out} ({len(result.t)} samples, {args.method} switching)")
    return 0


def _reproduce(args) -> int:
    from .reproduce import reproduce

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a folder")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        summary = reproduce(tmp, scenario=args.scenario, fit=not args.no_fit,
                            progress=not args.quiet)
        out.mkdir(exist_ok=True)
        for f in sorted(tmp.iterdir()):
            os.replace(f, out / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(json.dumps(summary, indent=2))
    print(f"wrote {out}/: " + ", ".join(sorted(summary["files"])))
    return 0


def main(argv=None) -> int:
    """Entry point; returns the exit code."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return _reproduce(args) if args.command == "reproduce" else _simulate(args)
    except SingularNetworkError as e:
        print(f"error: singular model: {e}", file=sys.stderr)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
    except OSError as e:
        print(f"error: {e.strerror or e}: {e.filename or ''}".rstrip(": "), file=sys.stderr)
    return USAGE_ERROR


if __name__ == "__main__":
    sys.exit(main())
