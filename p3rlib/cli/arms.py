"""``simulate --robot panda | tiago | PATH.urdf`` or ``--scenario ARM.json``: an arm's tool
on a circle, a point or a link kept clear.

The options of an arm run (:func:`add_arm_options`) and the run itself
(:func:`simulate_arm_command`): the options, and the arm scenario file if one is given
(:func:`p3rlib.arms.scenario_files.load_arm_scenario`, an option replacing the file's
value), make one :class:`~p3rlib.arms.scenario_files.ArmScenarioFile`; its
:func:`p3rlib.arms.scenarios.circle_scenario` is simulated by
:func:`p3rlib.arms.simulate_arm` (with several secondary tasks, its
:func:`~p3rlib.arms.multitask_scenarios.circle_multitask_scenario` by
:func:`~p3rlib.arms.multitask.simulate_multitask`) and written by
:func:`p3rlib.arms.io.write_csv`. Every
value is checked when it is parsed or when the scenario is built, before anything is
written: a bad one is a ``ValueError`` (or argparse's error), which
:func:`p3rlib.cli.main` reports on one line with exit code 2.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..files import OutputFiles, quote

__all__ = ["ROBOTS", "ARM_OPTIONS", "robot_name", "add_arm_options", "arm_options_given",
           "arm_scenario_of", "simulate_arm_command"]

#: The presets of ``simulate --robot`` (else a URDF file).
ROBOTS = ("p3r", "panda", "tiago")
#: The options of an arm run (``dest`` names), beyond ``--robot``, ``--method``, ``--out``.
ARM_OPTIONS = ("base_link", "tool_link", "start", "centre", "radius", "plane", "period",
               "duration", "dt", "obstacles", "capsules", "watch", "link_radius", "limit")
#: The ``--names`` of the options whose ``dest`` differs.
_OPTION_NAMES = {"obstacles": "--obstacle", "capsules": "--capsule"}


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
    >>> p.parse_args(["--watch", "elbow,wrist", "--link-radius", "urdf"]).watch
    [('elbow', 'wrist')]
    """
    g = s.add_argument_group("arm runs (--robot panda, tiago, a URDF file, or --scenario "
                             "with an arm scenario file; an option replaces the file's value)")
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
                   help="a sphere kept clear of (may repeat, with --capsule: each obstacle "
                        "and each --watch make one secondary task, several switching at once "
                        "within the arm's redundancy; without any, the margin to the joint "
                        "limit that the self-motion reaches first)")
    g.add_argument("--capsule", dest="capsules", action="append",
                   type=_numbers(7, "a capsule x1,y1,z1,x2,y2,z2,radius in m"),
                   metavar="X1,Y1,Z1,X2,Y2,Z2,R",
                   help="a capsule obstacle: its axis from (x1,y1,z1) to (x2,y2,z2) and its "
                        "radius in m, kept clear of a watched link (--watch A,B)")
    g.add_argument("--watch", action="append", type=_watched, metavar="POINT | A,B",
                   help="what is kept clear (may repeat): a named point of the arm (default "
                        "elbow; for a URDF, a link name of the chain), or A,B: the whole "
                        "link between "
                        "the named points A and B, a segment or, with --link-radius, a "
                        "capsule (p3rlib.arms.tasks.LinkClearanceTask)")
    g.add_argument("--link-radius", type=_link_radius, metavar="R | urdf",
                   help="the watched link's capsule radius in m (default 0: the segment), "
                        "or urdf: the radius that holds the link's collision geometry in "
                        "the URDF (p3rlib.arms.urdf.collision_radius)")
    g.add_argument("--limit", type=float, help="clearance limit in m (or the joint-limit "
                   "margin in rad or m; default 0.1)")


def _watched(text: str):
    """``--watch``: a point name, or ``A,B`` (two point names) for a link."""
    parts = [p.strip() for p in text.split(",")]
    if not all(parts) or len(parts) > 2:
        shown = text if len(text) <= 60 else text[:57] + "..."
        raise argparse.ArgumentTypeError(f"must be a point name or two point names A,B, "
                                         f"got {shown!r}")
    return parts[0] if len(parts) == 1 else tuple(parts)


def _link_radius(text: str):
    """``--link-radius``: a length in m (>= 0) or ``urdf``."""
    if text == "urdf":
        return text
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v >= 0):
        shown = text if len(text) <= 30 else text[:27] + "..."
        raise argparse.ArgumentTypeError(f"must be a radius in m (>= 0) or urdf, got "
                                         f"{shown!r}")
    return v


def arm_options_given(args) -> list[str]:
    """The arm options set on the command line (their ``--names``).

    Examples
    --------
    >>> arm_options_given(argparse.Namespace(**{**dict.fromkeys(ARM_OPTIONS), "dt": 0.01}))
    ['--dt']
    """
    return [_OPTION_NAMES.get(k, f"--{k.replace('_', '-')}") for k in ARM_OPTIONS
            if getattr(args, k, None) is not None]


def _with_radius(watch, radius):
    """``watch`` with every watched link's capsule radius set to ``radius``; ``None`` if
    none of them is a link."""
    if all(isinstance(w, str) for w in watch):
        return None
    return [w if isinstance(w, str) else
            {"link": list(w["link"] if isinstance(w, dict) else w), "radius": radius}
            for w in watch]


def _fields(args) -> dict:
    """The arm scenario's fields that the options set (``None``: not given)."""
    path = {k: getattr(args, k) for k in ("centre", "radius", "plane", "period", "duration")
            if getattr(args, k) is not None}
    out = {k: getattr(args, k) for k in ("base_link", "tool_link", "start", "dt", "limit")}
    out.update(robot=args.robot, method=args.method, out=args.out, path=path or None)
    if args.obstacles is not None or args.capsules is not None:
        out["obstacles"] = ([{"sphere": list(o[:3]), "radius": o[3]}
                             for o in args.obstacles or ()]
                            + [{"capsule": [list(c[:3]), list(c[3:6])], "radius": c[6]}
                               for c in args.capsules or ()])
    if args.watch is not None:
        links = _with_radius(args.watch, 0.0 if args.link_radius is None else args.link_radius)
        if links is None and args.link_radius is not None:
            raise ValueError("--link-radius is the radius of a watched link: give --watch "
                             "A,B (two named points of one link)")
        out["watch"] = list(args.watch) if links is None else links
    return out


def arm_scenario_of(args):
    """The :class:`~p3rlib.arms.scenario_files.ArmScenarioFile` of the options (and of
    the arm scenario file ``args.scenario``, if given: an option replaces its value).

    Raises
    ------
    ValueError
        A bad option or field, on one line.

    Examples
    --------
    >>> ns = argparse.Namespace(robot="panda", method="smooth", out="p.csv", scenario=None,
    ...                         **dict.fromkeys(ARM_OPTIONS))
    >>> ns.watch, ns.link_radius = [("elbow", "wrist")], 0.05
    >>> arm_scenario_of(ns).watch
    ({'link': ('elbow', 'wrist'), 'radius': 0.05},)
    """
    from ..arms.scenario_files import ARM_PRESETS, ArmScenarioFile, load_arm_scenario

    fields = _fields(args)
    if args.scenario is None:
        if args.robot in ARM_PRESETS:
            given = [o for o in ("base_link", "tool_link") if fields[o] is not None]
            if given:
                raise ValueError(f"--{given[0].replace('_', '-')} is for --robot PATH.urdf; "
                                 f"--robot {args.robot} is a preset")
        else:
            missing = [o for o in ("base_link", "tool_link") if fields[o] is None]
            if missing:
                raise ValueError(f"--robot {quote(args.robot)} is a URDF file: give "
                                 + " and ".join(f"--{m.replace('_', '-')}" for m in missing))
        return ArmScenarioFile(**{k: v for k, v in fields.items() if v is not None})
    sc = load_arm_scenario(args.scenario, fields)
    if args.link_radius is not None and args.watch is None:  # the file's links, resized
        links = _with_radius(sc.watch, args.link_radius)
        if links is None:
            raise ValueError(f"--link-radius is the radius of a watched link, but arm scenario "
                             f"file {quote(args.scenario)} watches none: give --watch A,B "
                             f"(two named points of one link)")
        sc = sc.replace(watch=links)
    return sc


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
    from ..arms.multitask import MultiTaskScenario, simulate_multitask
    from ..arms.robots import RobotsMissing

    if args.engine == "kernel":
        raise ValueError("--engine kernel is the P3R's float kernel: an arm always runs on the "
                         "generic arm loop (--engine stepper)")
    sc = arm_scenario_of(args)
    if sc.method is None:
        raise ValueError("--method is required: give --method abrupt or smooth (or "
                         "\"method\" in the arm scenario file)")
    if sc.out is None:
        raise ValueError("--out is required: give --out FILE.csv (or \"out\" in the arm "
                         "scenario file)")
    with OutputFiles([sc.out]) as staged:  # checks --out before computing
        try:
            built = sc.arm()
        except RobotsMissing as e:  # the extra is missing: one line, as every bad input
            raise ValueError(str(e)) from None
        scenario = sc.scenario(built)
        several = isinstance(scenario, MultiTaskScenario)
        panda = sc.robot == "panda" and not several  # its torques are checked too, below
        if several:  # several secondary tasks, each switching on its own
            result = simulate_multitask(scenario, sc.method)
        else:
            result = simulate_arm(scenario, sc.method, limits=None if panda else "published")
        with staged[sc.out].open("w", newline="", encoding="utf-8") as f:  # already staged
            write_csv(result, f)
    if panda:
        _warn_panda_limits(result)
    tasks = f", {len(scenario.tasks)} secondary tasks" if several else ""
    return (f"wrote {quote(sc.out)} ({len(result.t)} samples of {built[0].name}, "
            f"{sc.method} switching{tasks})")


def _warn_panda_limits(result) -> list[str]:
    """A Panda run against Franka's published limits, torques and torque rates included.

    :func:`p3rlib.arms.dynamics.warn_limits` with the inertias of the Panda's URDF
    (:func:`~p3rlib.arms.dynamics.panda_dynamics`); without the ``[robots]`` extra,
    velocity, acceleration and jerk only, and a line saying so. Returns the lines.
    """
    from ..arms.dynamics import panda_dynamics, warn_limits
    from ..arms.robots import RobotsMissing

    try:
        dynamics = panda_dynamics()
    except RobotsMissing:
        dynamics = None
        print("warning: the torques were not checked against the Panda's limits: the robots "
              "extra (Pinocchio) is missing", file=sys.stderr)
    return warn_limits(result, "published", dynamics)
