"""Command line: ``python -m p3rlib reproduce``, ``simulate``, ``sweep`` and ``export``.

``reproduce`` prints a plain-text summary on stdout (``--json``: the same summary
as one JSON document, and nothing else); progress bars go to stderr, so stdout
stays clean. Bad input ends with a one-line message on stderr and exit code 2; outputs are
checked before any computation, written to a staging folder on the target's file
system and moved into position only when complete, all or nothing (the rules are
in :mod:`p3rlib.files`). Ctrl-C ends with ``interrupted`` and exit code 130,
SIGTERM (and SIGHUP) with ``terminated`` and 128 + the signal number; neither
leaves a file behind.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import signal
import sys
import threading
from contextlib import contextmanager
from pathlib import Path

from .. import __version__
from ..files import OutputFiles, quote, shorten
from ..kinematics.davies import SingularNetworkError
from ..p3r.simulation import ENGINES
from .arms import ROBOTS, add_arm_options, arm_options_given, robot_name, simulate_arm_command
from .options import DEFAULT_DPI, FIGURE_FORMATS, MAX_DPI, MIN_DPI, check_dpi, figure_formats

__all__ = ["main", "USAGE_ERROR", "summary_text"]

#: Exit code of every user mistake (bad arguments, bad scenario, unwritable output).
USAGE_ERROR = 2
#: Exit code after Ctrl-C (128 + SIGINT, as a shell reports it).
INTERRUPTED = 130
#: Largest ``sweep --n`` (n*n runs).
MAX_N = 200
#: Largest ``export --timeout`` in seconds (a cell that runs for days is stuck).
MAX_TIMEOUT = 1e6
#: The commands that run on this process alone, with BLAS on one thread
#: (``sweep``'s workers run the batched engines, which limit it themselves; ``export``'s
#: kernels are processes of their own).
SERIAL = ("reproduce", "simulate")


class _UsageError(ValueError):
    """A command-line usage error (reported on one line, like every other bad input)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse would print the usage block and exit itself
        # argparse quotes the value given whole: a 5,000-digit --n is cut
        raise _UsageError(f"{shorten(message, 300)} (see {self.prog} --help)")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="python -m p3rlib",
        description="Reproduce the P3R smooth-switching experiment (Figures 3 to 6 and a "
                    "scorecard), simulate one scenario, sweep a grid of them, or export the "
                    "executed notebooks as HTML.")
    p.add_argument("--version", action="version", version=f"p3rlib {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    r = sub.add_parser("reproduce", help="fit the reconstruction, simulate both methods, "
                                         "write figures, CSVs and the scorecard")
    r.add_argument("--out", default="results", help="output folder (default: results/)")
    r.add_argument("--scenario", help="start scenario JSON (default: the reconstruction)")
    r.add_argument("--no-fit", action="store_true",
                   help="use the scenario as given instead of fitting q_A0 and v_A")
    r.add_argument("--format", dest="formats", type=_formats, default=("png",),
                   metavar="LIST", help="figure formats, comma separated, from "
                   f"{', '.join(FIGURE_FORMATS)} (default: png)")
    r.add_argument("--dpi", type=_dpi, default=DEFAULT_DPI,
                   help=f"dots per inch of the PNG figures, {MIN_DPI} to {MAX_DPI} "
                        f"(default: {DEFAULT_DPI})")
    r.add_argument("--engine", choices=ENGINES, default="kernel",
                   help="the backend of every simulation: kernel (the float kernel, "
                        "default), stepper (the generic arm backend: the same numbers, "
                        "slower) or generic (every screw rebuilt from the chains: slowest)")
    r.add_argument("--json", action="store_true",
                   help="print the summary as JSON (only JSON on stdout)")
    r.add_argument("--quiet", action="store_true", help="no progress bars")
    s = sub.add_parser("simulate", help="simulate one scenario and write a CSV")
    s.add_argument("--robot", type=robot_name, default="p3r", metavar="ROBOT",
                   help=f"{', '.join(ROBOTS)} or PATH.urdf. p3r: the paper's robot (default); "
                        "panda: the Franka Emika Panda's elbow kept clear of a sphere "
                        "(p3rlib.arms.panda_example; with an arm option other than --dt, the "
                        "DH Panda "
                        "on a circle_scenario); tiago: PAL's TIAGo, torso lift and arm; "
                        "PATH.urdf: the chain from --base-link to --tool-link "
                        "(p3rlib.arms.circle_scenario)")
    s.add_argument("--scenario", help="scenario JSON file (default: the reconstruction; "
                                      "--robot p3r only)")
    s.add_argument("--method", choices=("abrupt", "smooth"), required=True)
    s.add_argument("--engine", choices=ENGINES, default=None,
                   help="--robot p3r: kernel (the float kernel, default), stepper (the "
                        "generic arm backend; the same run) or generic (the chains' own "
                        "kinematics); --robot panda always runs on the generic arm backend")
    s.add_argument("--out", required=True, help="CSV file to write")
    add_arm_options(s)
    w = sub.add_parser("sweep", help="smooth runs over a grid of t_in and speed factors "
                                     "(heat-map data, .npz)")
    w.add_argument("--scenario", help="base scenario JSON (default: the reconstruction)")
    w.add_argument("--n", type=int, default=50, help="grid points per axis (default 50)")
    w.add_argument("--workers", type=int, default=None, help="processes (default: CPUs)")
    w.add_argument("--out", default="sweep.npz", help=".npz file to write")
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    e = sub.add_parser("export", help="execute every notebook (notebooks/ and "
                                      "notebooks/exercises/) and write each as HTML")
    e.add_argument("--out", required=True, help="folder of the HTML pages")
    e.add_argument("--notebooks", help="the notebooks folder (default: the clone's)")
    e.add_argument("--only", action="append", metavar="NAMES",
                   help="export only these notebooks (comma separated, e.g. "
                        "00_index,exercises/ex01_compute_a_screw; may repeat)")
    e.add_argument("--timeout", type=_seconds, default=600.0,
                   help="seconds a cell may run (default 600)")
    e.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _formats(text: str) -> tuple[str, ...]:
    try:
        return figure_formats(text)
    except ValueError as e:  # argparse reports it as one line, with the option's name
        raise argparse.ArgumentTypeError(str(e)) from None


def _dpi(text: str) -> float:
    try:
        return check_dpi(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _seconds(text: str) -> float:
    import math

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0 < value <= MAX_TIMEOUT):
        shown = text if len(text) <= 20 else text[:17] + "..."
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, at most "
                                         f"{MAX_TIMEOUT:g}, got {shown}")
    return value


def _say(text: str) -> None:
    """Print the report of finished work on stdout. The work is done, so nothing here may
    turn the exit code into a failure: a stdout that cannot encode a character (a strict
    ASCII or UTF-8 one) gets it escaped, and a reader that has gone (``| head -c0``)
    gets nothing more."""
    try:
        try:
            print(text)
        except UnicodeEncodeError:
            encoding = getattr(sys.stdout, "encoding", None) or "ascii"
            print(text.encode(encoding, "backslashreplace").decode(encoding, "replace"))
        sys.stdout.flush()
    except BrokenPipeError:
        try:  # what Python's documentation advises: the exit's flush must not fail again
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):
            pass


def _line(message) -> str:
    """``message`` as one line of at most 2,000 characters: a control character (a newline
    in a path) is escaped, a longer message (a path of a megabyte) is cut."""
    text = str(message)
    if not text.isprintable():
        text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    return text if len(text) <= 2000 else text[:1997] + "..."


def _load(modules, progress: bool) -> None:
    """Import the heavy part of the library (scipy, sympy, matplotlib) with a progress bar."""
    from tqdm.auto import tqdm

    todo = [m for m in modules if m not in sys.modules]
    with tqdm(total=len(todo), desc="loading", unit="module", leave=False,
              disable=not (progress and todo)) as bar:
        for name in todo:
            bar.set_postfix_str(name)
            importlib.import_module(name)
            bar.update()


#: What a BLAS reads when it loads: its number of threads.
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


@contextmanager
def _one_blas_thread():
    """BLAS limited to one thread for a serial run (``simulate``, ``reproduce``).

    Every matrix of a run is 6 x 6 or smaller: BLAS threads only wait on each other,
    and on a busy 2-core machine one Panda run took 5 to 11 s with them against 1.0 to
    2.3 s with one thread, with the same CSV. The batched engines limit themselves the
    same way (``threadpool_limits`` in ``p3rlib.p3r.batch`` and ``p3rlib.arms.batch``).
    ``threadpool_limits`` reaches only the libraries already loaded (numpy's OpenBLAS);
    scipy brings its own, loaded on first use (a Panda run loads it, a P3R run does
    not), which reads its thread count from the environment when it loads: the
    variables are set to 1 for the run, and put back after it.
    """
    from threadpoolctl import threadpool_limits

    saved = {name: os.environ.get(name) for name in BLAS_THREAD_VARIABLES}
    os.environ.update(dict.fromkeys(BLAS_THREAD_VARIABLES, "1"))
    try:
        with threadpool_limits(limits=1, user_api="blas"):
            yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _simulate_panda(args) -> int:
    from ..arms.examples import panda_example
    from ..arms.io import write_csv
    from ..arms.loop import simulate_arm

    if args.scenario is not None:
        raise ValueError("--scenario is a P3R scenario: it cannot be used with --robot panda")
    if args.engine == "kernel":
        raise ValueError("--engine kernel is the P3R's float kernel: --robot panda always runs "
                         "on the generic arm loop (--engine stepper)")
    out = args.out
    with OutputFiles([out]) as staged:  # checks --out before computing
        result = simulate_arm(panda_example(**({} if args.dt is None else {"dt": args.dt})),
                              args.method)
        with staged[out].open("w", newline="", encoding="utf-8") as f:  # already staged
            write_csv(result, f)
    _say(f"wrote {quote(out)} ({len(result.t)} samples of the Panda, {args.method} switching)")
    _warn_limits(result)
    return 0


def _warn_limits(result) -> None:
    """One line on stderr per joint of a Panda run beyond Franka's published limits."""
    from ..arms.actuators import panda_limits
    from ..arms.dynamics import limit_warnings, panda_dynamics, run_dynamics
    from ..arms.robots import RobotsMissing

    try:
        lines = limit_warnings(run_dynamics(result, panda_dynamics()), panda_limits())
    except RobotsMissing:
        lines = ["the joint limits were not checked: the robots extra (Pinocchio) is missing"]
    for line in lines:
        print(f"warning: {line}", file=sys.stderr)


def _simulate(args) -> int:
    given = arm_options_given(args)
    if args.robot == "p3r" and given:
        raise ValueError(f"{given[0]} is for an arm (--robot panda, tiago or PATH.urdf); a P3R "
                         f"run is set by --scenario")
    if args.robot == "panda" and given in ([], ["--dt"]):
        return _simulate_panda(args)
    if args.robot != "p3r":
        _say(simulate_arm_command(args))
        return 0
    from ..p3r.io import write_csv
    from ..p3r.scenario import load_scenario
    from ..p3r.simulation import simulate

    out = args.out
    with OutputFiles([out]) as staged:  # checks --out before computing
        sc = load_scenario(args.scenario)
        if args.engine not in (None, "kernel"):  # a long run on the arm loop refused first
            from ..studies.work import simulate_work  # (a kernel run is within bounds)

            simulate_work(sc, args.engine)
        result = simulate(sc, args.method, engine=args.engine or "kernel")
        with staged[out].open("w", newline="", encoding="utf-8") as f:  # already staged
            write_csv(result, f)
    _say(f"wrote {quote(out)} ({len(result.t)} samples, {args.method} switching)")
    return 0


def _sweep(args) -> int:
    import numpy as np

    _load(["p3rlib.studies"], not args.quiet)
    from ..studies.sensitivity import sweep, usable_cpus

    if not 2 <= args.n <= MAX_N:
        raise ValueError(f"--n must be between 2 and {MAX_N}, got {args.n} (n*n runs of "
                         f"about 0.01 s each: n = {MAX_N} is already hours on one core)")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be at least 1, got {args.workers}")
    out = args.out
    if Path(out).suffix != ".npz":
        raise ValueError(f"--out must end in .npz, got {quote(out)}")
    with OutputFiles([out]) as staged:  # checks --out before computing
        r = sweep(args.scenario, t_in=np.linspace(0.05, 0.6, args.n),
                  speed=np.linspace(0.5, 2.0, args.n), workers=args.workers,
                  progress=not args.quiet)
        with staged[out].open("wb") as f:  # a file object: numpy would append .npz to a name
            r.save(f)
    asked = usable_cpus() if args.workers is None else args.workers
    cap = (f" (capped from {asked}: {r.runs} runs, {usable_cpus()} CPUs)"
           if r.workers < asked else "")
    _say(f"wrote {quote(out)}: {r.runs} runs in {r.seconds:.1f} s on {r.workers} workers{cap} "
          f"({len(r.failures)} left the robot's reach)")
    return 0


def _reproduce(args) -> int:
    _load(["p3rlib.studies", "p3rlib.viz", "p3rlib.cli.reproduction"], not args.quiet)
    from .reproduction import reproduce

    summary = reproduce(args.out, scenario=args.scenario, fit=not args.no_fit,
                        progress=not args.quiet, formats=args.formats, dpi=args.dpi,
                        engine=args.engine)
    if args.json:
        _say(json.dumps(summary, indent=2, allow_nan=False))
    else:
        _say(summary_text(summary, args.out))
    return 0


def _value(x, unit: str) -> str:
    return "not reached" if x is None else f"{x:.6g} {unit}"


def summary_text(summary: dict, out) -> str:
    """The plain-text report of ``reproduce``: parameters, event times, peak, files.

    Examples
    --------
    >>> s = {"q_A0": 2.4, "v_A": -0.1, "fitted": False,
    ...      "events": {"input transition starts": None},
    ...      "paper_events": {"input transition starts": 0.276},
    ...      "abrupt_peak_pr_acceleration": 454.1,
    ...      "paper_abrupt_peak_pr_acceleration": 422.95,
    ...      "formats": ["png"], "dpi": 200.0, "files": ["b.csv", "a.png"]}
    >>> print(summary_text(s, "res"))
    scenario as given (--no-fit): q_A0 = 2.4 m, v_A = -0.1 m/s
    quantity                       paper            here
    input transition starts        0.276 s          not reached
    abrupt peak pr acceleration    422.95 m/s^2     454.1 m/s^2
    figures: png at 200 dpi
    wrote res/: a.png, b.csv
    """
    how = ("fitted to the paper's event times" if summary["fitted"]
           else "scenario as given (--no-fit)")
    lines = [f"{how}: q_A0 = {summary['q_A0']:.6g} m, v_A = {summary['v_A']:.6g} m/s",
             f"{'quantity':<30} {'paper':<16} here"]
    for name, here in summary["events"].items():
        paper = summary["paper_events"].get(name)
        lines.append(f"{name:<30} {_value(paper, 's'):<16} {_value(here, 's')}")
    lines.append(f"{'abrupt peak pr acceleration':<30} "
                 f"{_value(summary['paper_abrupt_peak_pr_acceleration'], 'm/s^2'):<16} "
                 f"{_value(summary['abrupt_peak_pr_acceleration'], 'm/s^2')}")
    lines.append(f"figures: {', '.join(summary['formats'])} at {summary['dpi']:g} dpi")
    lines.append(f"wrote {quote(Path(out))}/: " + ", ".join(sorted(summary["files"])))
    return "\n".join(lines)


def _export(args) -> int:
    from .export import export_html

    only = None
    if args.only is not None:
        only = [n for item in args.only for n in item.split(",") if n.strip()]
    pages = export_html(args.out, root=args.notebooks, only=only, progress=not args.quiet,
                        timeout=args.timeout)
    _say(f"wrote {len(pages)} HTML page{'s' if len(pages) != 1 else ''} into "
         f"{quote(Path(args.out))}/: " + ", ".join(pages))
    return 0


class _Terminated(BaseException):
    """Raised in the main thread by SIGTERM or SIGHUP, so every clean-up runs."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


def _on_signal(signum, frame):
    raise _Terminated(signum)


_SIGNALS = [s for s in ("SIGTERM", "SIGHUP") if hasattr(signal, s)]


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
        print(f"error: {_line(e)}", file=sys.stderr)
        return USAGE_ERROR
    if args.command is None:
        parser.print_help()
        return 0
    handlers = {}
    if threading.current_thread() is threading.main_thread():
        for name in _SIGNALS:
            sig = getattr(signal, name)
            handlers[sig] = signal.signal(sig, _on_signal)
    try:
        command = {"reproduce": _reproduce, "simulate": _simulate, "sweep": _sweep,
                   "export": _export}[args.command]
        if args.command in SERIAL:
            with _one_blas_thread():
                return command(args)
        return command(args)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return INTERRUPTED
    except _Terminated as e:
        print(f"terminated ({signal.Signals(e.signum).name})", file=sys.stderr)
        return 128 + e.signum
    except SingularNetworkError as e:
        print(f"error: singular model: {_line(e)}", file=sys.stderr)
    except ValueError as e:
        print(f"error: {_line(e)}", file=sys.stderr)
    except OSError as e:
        where = quote(e.filename) if e.filename else ""
        print(_line(f"error: {e.strerror or e}: {where}".rstrip(": ")), file=sys.stderr)
    finally:
        for sig, old in handlers.items():
            signal.signal(sig, old)
    return USAGE_ERROR


if __name__ == "__main__":
    sys.exit(main())
