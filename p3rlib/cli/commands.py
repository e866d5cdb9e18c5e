"""Command line: ``python -m p3rlib reproduce``, ``simulate`` and ``sweep``.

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

from ..kinematics.davies import SingularNetworkError

__all__ = ["main", "USAGE_ERROR"]

#: Exit code of every user mistake (bad arguments, bad scenario, unwritable output).
USAGE_ERROR = 2


class _UsageError(ValueError):
    """A command-line usage error (reported on one line, like every other bad input)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse would print the usage block and exit itself
        raise _UsageError(f"{message} (see {self.prog} --help)")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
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
    w = sub.add_parser("sweep", help="smooth runs over a grid of t_in and speed factors "
                                     "(heat-map data, .npz)")
    w.add_argument("--scenario", help="base scenario JSON (default: the reconstruction)")
    w.add_argument("--n", type=int, default=50, help="grid points per axis (default 50)")
    w.add_argument("--workers", type=int, default=None, help="processes (default: CPUs)")
    w.add_argument("--out", default="sweep.npz", help=".npz file to write")
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _make_parents(path: Path) -> list[Path]:
    """Create the missing folders above ``path``; return them, deepest first."""
    missing = [p for p in path.absolute().parents if not p.exists()]
    path.parent.mkdir(parents=True, exist_ok=True)
    return missing


def _remove_empty(folders: list[Path]) -> None:
    for p in folders:  # deepest first
        try:
            p.rmdir()
        except OSError:
            break


def _atomic_file(path: Path, write) -> None:
    created = _make_parents(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
        os.close(fd)
        try:
            write(Path(tmp))
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except BaseException:
        _remove_empty(created)
        raise


def _simulate(args) -> int:
    from ..p3r.io import write_csv
    from ..p3r.scenario import load_scenario
    from ..p3r.simulation import simulate

    out = Path(args.out)
    if out.exists() and out.is_dir():
        raise ValueError(f"--out {out} is a folder; give a CSV file name")
    sc = load_scenario(args.scenario)
    result = simulate(sc, args.method)
    _atomic_file(out, lambda p: write_csv(result, p))
    print(f"wrote {out} ({len(result.t)} samples, {args.method} switching)")
    return 0


def _sweep(args) -> int:
    import numpy as np

    from ..studies.sensitivity import sweep

    if args.n < 2:
        raise ValueError(f"--n must be at least 2, got {args.n}")
    out = Path(args.out)
    if out.suffix != ".npz":
        raise ValueError(f"--out must end in .npz, got {out}")
    r = sweep(args.scenario, t_in=np.linspace(0.05, 0.6, args.n),
              speed=np.linspace(0.5, 2.0, args.n), workers=args.workers,
              progress=not args.quiet)
    def write(path):
        with path.open("wb") as f:  # a file object: numpy would append .npz to a name
            r.save(f)

    _atomic_file(out, write)
    print(f"wrote {out}: {r.runs} runs in {r.seconds:.1f} s on {r.workers} workers "
          f"({len(r.failures)} left the robot's reach)")
    return 0


def _reproduce(args) -> int:
    from .reproduction import reproduce

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a folder")
    created = _make_parents(out)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        summary = reproduce(tmp, scenario=args.scenario, fit=not args.no_fit,
                            progress=not args.quiet)
        out.mkdir(exist_ok=True)
        for f in sorted(tmp.iterdir()):
            os.replace(f, out / f.name)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        _remove_empty(created)  # leave nothing behind, not even the parent folders
        raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(json.dumps(summary, indent=2))
    print(f"wrote {out}/: " + ", ".join(sorted(summary["files"])))
    return 0


def main(argv=None) -> int:
    """Entry point of ``python -m p3rlib``; returns the exit code.

    Examples
    --------
    >>> main(["simulate", "--method", "sideways", "--out", "x.csv"])
    2
    """
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as e:
        print(f"error: {e}", file=sys.stderr)
        return USAGE_ERROR
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return {"reproduce": _reproduce, "simulate": _simulate, "sweep": _sweep}[
            args.command](args)
    except SingularNetworkError as e:
        print(f"error: singular model: {e}", file=sys.stderr)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
    except OSError as e:
        print(f"error: {e.strerror or e}: {e.filename or ''}".rstrip(": "), file=sys.stderr)
    return USAGE_ERROR


if __name__ == "__main__":
    sys.exit(main())
