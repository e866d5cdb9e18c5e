"""``simulate --robot panda | tiago | PATH.urdf``: an arm's tool on a circle, a point kept clear.

The options of an arm run (:func:`add_arm_options`) and the run itself
(:func:`simulate_arm_command`): :func:`p3rlib.arms.scenarios.circle_scenario` on the
arm the ``--robot`` option names, simulated by :func:`p3rlib.arms.simulate_arm` and
written by :func:`p3rlib.arms.write_csv`. Every value is checked when it is
parsed or when the scenario is built, before anything is written: a bad one is a
``ValueError`` (or argparse's error), which :func:`p3rlib.cli.main` reports on one line
with exit code 2.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..files import OutputFiles, quote

__all__ = ["ROBOTS", "ARM_OPTIONS", "robot_name", "add_arm_options", "arm_options_given",
           "simulate_arm_command"]

#: The presets of ``simulate --robot`` (else a URDF file).
ROBOTS = ("p3r", "panda", "tiago")
#: The options of an arm run (``dest`` names), beyond ``--robot``, ``--method``, ``--out``.
ARM_OPTIONS = ("base_link", "tool_link", "start", "centre", "radius", "plane", "period",
               "duration", "dt", "obstacles", "watch", "limit")


def robot_name(text: str) -> str:
    """``--robot``: a preset of :data:`ROBOTS`, or an existing file (a URDF).

    Examples
    --------
    >>> robot_name("tiago")
    'tiago'
    >>> robot_name("kuka")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: 'kuka' is neither a robot of p3r, panda, tiago nor a URDF file
    """
    if text in ROBOTS or Path(text).is_file():
        return text
    shown = text if len(text) <= 200 else text[:197] + "..."
    raise argparse.ArgumentTypeError(f"{shown!r} is neither a robot of {', '.join(ROBOTS)} nor "
                                     f"a URDF file")


def _numbers(count: int | None, what: str):
    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(x) for x in text.split(","))
        except ValueError:
            values = ()
        if not values or not all(math.isfinite(v) for v in values) or (
                count is not None and len(values) != count):
            shown = text if len(text) <= 60 else text[:57] + "..."
            raise argparse.ArgumentTypeError(f"must be {what}, got {shown!r}")
        return values
    return parse


def _positive(what: str):
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not (math.isfinite(v) and v > 0):
            shown = text if len(text) <= 30 else text[:27] + "..."
            raise argparse.ArgumentTypeError(f"must be a positive {what}, got {shown!r}")
        return v
    return parse


def add_arm_options(s: argparse.ArgumentParser) -> None:
    """The options of an arm run on the ``simulate`` parser ``s``.

    Examples
    --------
    >>> p = argparse.ArgumentParser()
    >>> add_arm_options(p)
    >>> p.parse_args(["--obstacle", "0.4,0.3,0.5,0.1", "--plane", "xy"]).obstacles
    [(0.4, 0.3, 0.5, 0.1)]
    """
    g = s.add_argument_group("arm runs (--robot panda, tiago or a URDF file)")
    g.add_argument("--base-link", help="URDF: the link the arm stands on (its frame is the "
                                       "arm's)")
    g.add_argument("--tool-link", help="URDF: the link that carries the tool")
    g.add_argument("--start", type=_numbers(None, "joint values separated by commas"),
                   metavar="Q1,Q2,...", help="start configuration, rad or m per joint "
                   "(default: a ready pose for a preset, the middle of the limits for a URDF)")
    g.add_argument("--centre", type=_numbers(3, "three numbers x,y,z in m"), metavar="X,Y,Z",
                   help="the circle's centre in m (default: the circle passes through the "
                        "tool's start position)")
    g.add_argument("--radius", type=_positive("radius in m"), help="the circle's radius "
                   "in m (default 0.1)")
    g.add_argument("--plane", choices=("xy", "yz", "zx"), help="the circle's plane (default "
                   "yz; zx for tiago)")
    g.add_argument("--period", type=_positive("time in s"), help="s, one loop of the circle "
                   "(default 1)")
    g.add_argument("--duration", type=_positive("time in s"), help="s, the run's time "
                   "(default 1)")
    g.add_argument("--dt", type=_positive("time step in s"), help="time step in s (default "
                   "0.001)")
    g.add_argument("--obstacle", dest="obstacles", action="append",
                   type=_numbers(4, "a sphere x,y,z,radius in m"), metavar="X,Y,Z,R",
                   help="a sphere the watched point keeps clear of (the loop holds one "
                        "secondary task: one sphere; without it, the margin to the joint "
                        "limit that the self-motion reaches first)")
    g.add_argument("--watch", help="the arm's point kept clear (default elbow; for a URDF, a "
                                   "link name of the chain)")
    g.add_argument("--limit", type=float, help="clearance limit in m (or the joint-limit "
                   "margin in rad or m; default 0.1)")


def arm_options_given(args) -> list[str]:
    """The arm options set on the command line (their ``--names``).

    Examples
    --------
    >>> arm_options_given(argparse.Namespace(**{**dict.fromkeys(ARM_OPTIONS), "dt": 0.01}))
    ['--dt']
    """
    return [f"--{'obstacle' if k == 'obstacles' else k.replace('_', '-')}" for k in ARM_OPTIONS
            if getattr(args, k, None) is not None]


def _arm(args):
    from ..arms import scenarios

    if args.robot in ("panda", "tiago"):
        given = [o for o in ("base_link", "tool_link") if getattr(args, o) is not None]
        if given:
            raise ValueError(f"--{given[0].replace('_', '-')} is for --robot PATH.urdf; "
                             f"--robot {args.robot} is a preset")
        if args.robot == "panda":
            from ..arms.catalog import panda_arm

            return panda_arm(), scenarios.READY["panda"]
        from ..arms.urdf import urdf_arm

        return urdf_arm("tiago"), scenarios.READY["tiago"]
    from ..arms.urdf import arm_from_urdf

    missing = [o for o in ("base_link", "tool_link") if getattr(args, o) is None]
    if missing:
        raise ValueError(f"--robot {quote(args.robot)} is a URDF file: give "
                         + " and ".join(f"--{m.replace('_', '-')}" for m in missing))
    return arm_from_urdf(args.robot, args.base_link, args.tool_link), (None, "yz")


def simulate_arm_command(args) -> str:
    """``simulate`` for an arm: build the scenario, run it, write the CSV; what to report.

    Examples
    --------
    >>> import tempfile, os
    >>> out = os.path.join(tempfile.mkdtemp(), "p.csv")
    >>> args = argparse.Namespace(robot="panda", method="smooth", out=out,
    ...                           **dict.fromkeys(ARM_OPTIONS), scenario=None, engine=None)
    >>> args.duration, args.dt = 0.01, 0.005
    >>> simulate_arm_command(args).endswith("p.csv (3 samples of panda, smooth switching)")
    True
    """
    from ..arms.io import write_csv
    from ..arms.loop import simulate_arm
    from ..arms.robots import RobotsMissing
    from ..arms.scenarios import circle_scenario

    if args.scenario is not None:
        raise ValueError(f"--scenario is a P3R scenario: it cannot be used with --robot "
                         f"{quote(args.robot)}")
    if args.engine == "kernel":
        raise ValueError("--engine kernel is the P3R's float kernel: an arm always runs on the "
                         "generic arm loop (--engine stepper)")
    out = args.out
    with OutputFiles([out]) as staged:  # checks --out before computing
        try:
            arm, (ready, plane) = _arm(args)
        except RobotsMissing as e:  # the extra is missing: one line, as every bad input
            raise ValueError(str(e)) from None
        options = {k: getattr(args, k) for k in ("centre", "radius", "period", "duration", "dt",
                                                 "limit") if getattr(args, k) is not None}
        obstacles = [(o[:3], o[3]) for o in (args.obstacles or [])]
        sc = circle_scenario(arm, ready if args.start is None else args.start,
                             plane=args.plane or plane, obstacles=obstacles, point=args.watch,
                             **options)
        result = simulate_arm(sc, args.method)
        with staged[out].open("w", newline="", encoding="utf-8") as f:  # already staged
            write_csv(result, f)
    return f"wrote {quote(out)} ({len(result.t)} samples of {arm.name}, {args.method} switching)"
