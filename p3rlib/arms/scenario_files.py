"""Arm scenario files: a JSON file that describes one arm run, checked field by field.

What ``python -m p3rlib simulate --robot ... --base-link ... --dt ...`` says with
options, a file says with keys (:data:`ARM_SCENARIO_KEYS`); ``simulate --scenario
FILE.json`` runs it, and an option given on the command line replaces the file's
value (:func:`load_arm_scenario`'s ``overrides``). For example::

    {"robot": "panda",
     "path": {"radius": 0.1, "plane": "yz", "period": 1.0, "duration": 1.0},
     "dt": 0.001,
     "obstacles": [{"sphere": [0.03, 0.3, 0.65], "radius": 0.05}],
     "watch": [{"link": ["elbow", "wrist"], "radius": 0.06}],
     "limit": 0.1, "method": "smooth", "out": "panda_forearm.csv"}

(``docs/library.md`` shows the same file; a test runs it).

Keys (every one but ``robot`` optional; SI units):

* ``robot``: ``"panda"`` (the DH Panda, :func:`~p3rlib.arms.catalog.panda_arm`),
  ``"tiago"`` (:func:`~p3rlib.arms.urdf.urdf_arm`), or the path of a URDF file,
  which needs ``base_link`` and ``tool_link`` (:func:`~p3rlib.arms.urdf.arm_from_urdf`);
* ``start``: the start configuration, one value per joint (default: the preset's
  ready pose, :data:`~p3rlib.arms.scenarios.READY`; the middle of the limits for a URDF);
* ``path``: the tool's circle, ``centre`` (3 numbers), ``radius``, ``plane`` (``xy``,
  ``yz`` or ``zx``), ``period`` and ``duration``
  (:func:`~p3rlib.arms.scenarios.circle_scenario`); ``dt``;
* ``obstacles``: a list of ``{"sphere": [x, y, z], "radius": r}`` and
  ``{"capsule": [[x, y, z], [x, y, z]], "radius": r}``;
* ``watch``: a list of what is kept clear: a named point of the arm (``"elbow"``, a
  link of a URDF), or a link ``{"link": [a, b], "radius": r}``, the segment (or the
  capsule of radius ``r``) between two named points on one link
  (:class:`~p3rlib.arms.tasks.LinkClearanceTask`); ``"radius": "urdf"`` takes it
  from the URDF's collision geometry (:func:`~p3rlib.arms.urdf.collision_radius`).
  Default: the point ``"elbow"``. A capsule obstacle needs a watched link;
* ``limit`` (the clearance limit, or the joint-limit margin without obstacles),
  ``method`` (``abrupt`` or ``smooth``), ``trigger`` (``limit`` or ``anticipate``),
  ``t_in`` and ``t_out``;
* ``out``: the CSV file the command line writes.

A relative path in a file (``robot``, ``out``) is relative to the file's folder.

* ``margins``: a list of joint-limit margins held as tasks of their own,
  ``{"joint": name, "side": "lower" or "upper", "limit": margin}`` (``side``
  default ``lower``, ``limit`` default the file's ``limit``; the joint's limit is the
  arm's, :class:`~p3rlib.arms.tasks.JointLimitMargin`).

Each obstacle and each watched point or link make one clearance task. One task is
the one-task loop's (:class:`~p3rlib.arms.loop.ArmScenario`). Several (two
obstacles, or a clearance and a margin) each switch on their own
(:func:`~p3rlib.arms.multitask_scenarios.circle_multitask_scenario`, a
:class:`~p3rlib.arms.multitask.MultiTaskScenario`): the clearances are named
``clearance1``, ``clearance2``, ... (obstacle by obstacle, each watched item in
turn), the margins ``<joint>_<side>``. The tool holds its whole pose while the arm
has a degree of redundancy per task over it, else its position alone; more tasks
than that are refused, saying how many the arm can hold. Without obstacles and
margins the task is the margin to the joint limit that the self-motion reaches
first (:func:`~p3rlib.arms.scenarios.nearest_limit`).

Every message names the file and the field (``path.radius``, ``obstacles[1].radius``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from dataclasses import replace as _replace
from pathlib import Path

from ..files import quote, read_json, shorten
from ..kinematics.polynomials import check_transition
from ..kinematics.screws import check_scalar, describe_value
from .loop import MAX_STEPS, MIN_DT
from .policy import TRIGGERS
from .scenarios import PLANES

__all__ = ["ArmScenarioFile", "load_arm_scenario", "is_arm_scenario", "clearance_task",
           "ARM_PRESETS", "ARM_SCENARIO_KEYS", "PATH_KEYS", "METHODS", "MAX_ARM_SCENARIO_BYTES"]

#: The robots a file may name besides a URDF path.
ARM_PRESETS = ("panda", "tiago")
#: The keys of an arm scenario file.
ARM_SCENARIO_KEYS = ("robot", "base_link", "tool_link", "start", "path", "dt", "obstacles",
                     "watch", "margins", "limit", "method", "trigger", "t_in", "t_out", "out")
#: The keys of its ``path``.
PATH_KEYS = ("centre", "radius", "plane", "period", "duration")
#: The switching methods.
METHODS = ("abrupt", "smooth")
#: Largest file read (bytes): a scenario is a few hundred.
MAX_ARM_SCENARIO_BYTES = 1 << 20


def _unknown(data: Mapping, allowed, what: str) -> None:
    unknown = sorted(set(data) - set(allowed), key=str)
    if unknown:
        shown = [shorten(repr(k), 40) for k in unknown[:5]]
        more = f" and {len(unknown) - 5} more" if len(unknown) > 5 else ""
        raise ValueError(f"unknown {what} key(s) [{', '.join(shown)}]{more}; allowed: "
                         f"{', '.join(allowed)}")


def _name(v, field: str) -> str:
    if not isinstance(v, str) or not v.strip():
        raise ValueError(f"{field} must be a non-empty string, got {describe_value(v)}")
    return v


def _choice(v, field: str, allowed) -> str:
    if not isinstance(v, str) or v not in allowed:
        raise ValueError(f"{field} must be one of {', '.join(allowed)}, got "
                         f"{describe_value(v)}")
    return v


def _numbers(v, field: str, n: int | None = None) -> tuple[float, ...]:
    if not isinstance(v, (list, tuple)) or (n is not None and len(v) != n) or not v:
        want = f"a list of {n} numbers" if n is not None else "a list of numbers"
        raise ValueError(f"{field} must be {want}, got {describe_value(v)}")
    return tuple(check_scalar(x, f"{field}[{i}]") for i, x in enumerate(v))


def _length(v, field: str, zero: bool = True) -> float:
    return check_scalar(v, field, positive=True, allow_zero=zero,
                        expected="a length in m, >= 0" if zero else "a positive length in m")


def _time(v, field: str) -> float:
    return check_scalar(v, field, positive=True, expected="a positive time in s")


def _path(v) -> dict:
    if not isinstance(v, Mapping):
        raise ValueError(f"path must be an object with keys {', '.join(PATH_KEYS)}, got "
                         f"{describe_value(v)}")
    _unknown(v, PATH_KEYS, "path")
    out = {}
    for k, x in v.items():
        if k == "centre":
            out[k] = _numbers(x, "path.centre", 3)
        elif k == "radius":
            out[k] = _length(x, "path.radius", zero=False)
        elif k == "plane":
            out[k] = _choice(x, "path.plane", tuple(PLANES))
        else:
            out[k] = _time(x, f"path.{k}")
    return out


def _obstacle(v, field: str) -> dict:
    if not isinstance(v, Mapping) or len({"sphere", "capsule"} & set(v)) != 1:
        raise ValueError(f"{field} must be {{\"sphere\": [x, y, z], \"radius\": r}} or "
                         f"{{\"capsule\": [[x, y, z], [x, y, z]], \"radius\": r}}, got "
                         f"{describe_value(v)}")
    kind = "sphere" if "sphere" in v else "capsule"
    _unknown(v, (kind, "radius"), field)
    if "radius" not in v:
        raise ValueError(f"{field} has no radius: give \"radius\" in m")
    r = _length(v["radius"], f"{field}.radius")
    if kind == "sphere":
        return {"sphere": _numbers(v["sphere"], f"{field}.sphere", 3), "radius": r}
    ends = v["capsule"]
    if not isinstance(ends, (list, tuple)) or len(ends) != 2:
        raise ValueError(f"{field}.capsule must be two points [[x, y, z], [x, y, z]], got "
                         f"{describe_value(ends)}")
    a, b = (_numbers(e, f"{field}.capsule[{i}]", 3) for i, e in enumerate(ends))
    if math.dist(a, b) < 1e-9:
        raise ValueError(f"{field}.capsule's two ends are the same point: give a segment "
                         f"(or a sphere)")
    return {"capsule": (a, b), "radius": r}


def _watched(v, field: str):
    if isinstance(v, str):
        return _name(v, field)
    if not isinstance(v, Mapping) or "link" not in v:
        raise ValueError(f"{field} must be a point name or {{\"link\": [a, b], \"radius\": "
                         f"r or \"urdf\"}}, got {describe_value(v)}")
    _unknown(v, ("link", "radius"), field)
    ends = v["link"]
    if not isinstance(ends, (list, tuple)) or len(ends) != 2:
        raise ValueError(f"{field}.link must be two point names [a, b], got "
                         f"{describe_value(ends)}")
    ends = tuple(_name(e, f"{field}.link[{i}]") for i, e in enumerate(ends))
    if ends[0] == ends[1]:
        raise ValueError(f"{field}.link's two ends are the same point {ends[0]!r}")
    r = v.get("radius", 0.0)
    if r != "urdf":
        r = check_scalar(r, f"{field}.radius", positive=True, allow_zero=True,
                         expected="a length in m, >= 0, or \"urdf\"")
    return {"link": ends, "radius": r}


def _margin(v, field: str) -> dict:
    if not isinstance(v, Mapping) or "joint" not in v:
        raise ValueError(f"{field} must be {{\"joint\": name, \"side\": \"lower\" or "
                         f"\"upper\", \"limit\": margin}}, got {describe_value(v)}")
    _unknown(v, ("joint", "side", "limit"), field)
    out = {"joint": _name(v["joint"], f"{field}.joint"),
           "side": _choice(v.get("side", "lower"), f"{field}.side", ("lower", "upper"))}
    if "limit" in v:
        out["limit"] = check_scalar(v["limit"], f"{field}.limit")
    return out


def _list(v, field: str, item) -> tuple:
    if not isinstance(v, (list, tuple)):
        raise ValueError(f"{field} must be a list, got {describe_value(v)}")
    return tuple(item(x, f"{field}[{i}]") for i, x in enumerate(v))


_CHECKS = {
    "robot": _name, "base_link": _name, "tool_link": _name,
    "start": lambda v, f: _numbers(v, f),
    "path": lambda v, f: _path(v),
    "dt": lambda v, f: check_scalar(v, f, positive=True, expected="a positive time step in s"),
    "obstacles": lambda v, f: _list(v, f, _obstacle),
    "watch": lambda v, f: _list(v, f, _watched),
    "margins": lambda v, f: _list(v, f, _margin),
    "limit": lambda v, f: check_scalar(v, f),
    "method": lambda v, f: _choice(v, f, METHODS),
    "trigger": lambda v, f: _choice(v, f, TRIGGERS),
    "t_in": _time, "t_out": _time, "out": _name,
}


@dataclass(frozen=True)
class ArmScenarioFile:
    """One arm run as a scenario file says it (:func:`load_arm_scenario`), every field checked.

    Attributes are the file's keys (:data:`ARM_SCENARIO_KEYS`); ``None`` (or an
    empty ``path``) takes the default of :func:`~p3rlib.arms.scenarios.circle_scenario`.
    ``source`` is the file read (``""`` for a dict); a URDF ``robot`` is kept as
    resolved against the file's folder.

    Examples
    --------
    >>> sc = ArmScenarioFile(robot="panda", dt=0.01, path={"duration": 0.05})
    >>> sc.replace(dt=0.005).dt, sc.path
    (0.005, {'duration': 0.05})
    >>> sc.replace(path={"plane": "xz"})
    Traceback (most recent call last):
    ...
    ValueError: path.plane must be one of xy, yz, zx, got 'xz'
    """

    robot: str
    base_link: str | None = None
    tool_link: str | None = None
    start: tuple[float, ...] | None = None
    path: dict | None = None
    dt: float | None = None
    obstacles: tuple = ()
    watch: tuple = ()
    margins: tuple = ()
    limit: float | None = None
    method: str | None = None
    trigger: str | None = None
    t_in: float | None = None
    t_out: float | None = None
    out: str | None = None
    source: str = ""

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "source" or v is None:
                continue
            object.__setattr__(self, f.name, _CHECKS[f.name](v, f.name))
        object.__setattr__(self, "path", dict(self.path or {}))
        preset = self.robot in ARM_PRESETS
        if preset:
            given = [k for k in ("base_link", "tool_link") if getattr(self, k) is not None]
            if given:
                raise ValueError(f"{given[0]} is for a URDF robot; robot {self.robot!r} is a "
                                 f"preset")
        else:
            if not Path(self.robot).is_file():
                raise ValueError(f"robot must be one of {', '.join(ARM_PRESETS)} or an existing "
                                 f"URDF file, got {describe_value(self.robot)}")
            missing = [k for k in ("base_link", "tool_link") if getattr(self, k) is None]
            if missing:
                raise ValueError(f"robot {quote(self.robot)} is a URDF file: give "
                                 + " and ".join(missing))
        dt = 0.001 if self.dt is None else self.dt
        if dt < MIN_DT:
            raise ValueError(f"dt must be at least {MIN_DT:g} s, got {dt!r}")
        duration = self.path.get("duration", 1.0)
        if not duration / dt + 1 <= MAX_STEPS:
            raise ValueError(f"path.duration / dt = {duration:g} s / {dt:g} s asks for more "
                             f"than {MAX_STEPS - 1:,} steps: raise dt or shorten the duration")
        for name in ("t_in", "t_out"):
            v = getattr(self, name)
            if v is not None:
                check_transition(v, name)
                if v < dt:
                    raise ValueError(f"{name} ({v} s) must be at least dt ({dt} s)")

    def replace(self, **changes) -> ArmScenarioFile:
        """A copy with some fields replaced (``path`` merged key by key), checked again."""
        _unknown(changes, ARM_SCENARIO_KEYS, "arm scenario")
        if changes.get("path") is not None:
            changes["path"] = {**self.path, **_path(changes["path"])}
        return _replace(self, **changes)

    def _where(self) -> str:
        return f"arm scenario file {self.source}: " if self.source else ""

    def arm(self):
        """``(arm, ready, plane)``: the robot, its default start (``None``: the middle of
        its limits) and circle plane.

        Raises
        ------
        ValueError
            A URDF that cannot be read, a link it does not have (naming the file).
        RobotsMissing
            A URDF robot without the ``[robots]`` extra.
        """
        from . import scenarios

        if self.robot == "panda":
            from .catalog import panda_arm

            return (panda_arm(), *scenarios.READY["panda"])
        if self.robot == "tiago":
            from .urdf import urdf_arm

            return (urdf_arm("tiago"), *scenarios.READY["tiago"])
        from .urdf import arm_from_urdf

        try:
            return arm_from_urdf(self.robot, self.base_link, self.tool_link), None, "yz"
        except ValueError as e:
            raise ValueError(f"{self._where()}{e}") from None

    def scenario(self, built=None):
        """The :class:`~p3rlib.arms.loop.ArmScenario` of the file (``built``: what
        :meth:`arm` returned, if it was called already).

        Raises
        ------
        ValueError
            Naming the file and the field: what
            :func:`~p3rlib.arms.scenarios.circle_scenario` and the tasks refuse (a
            start of the wrong length, a point the arm does not have, a start inside
            the limit), a capsule obstacle without a watched link, ``"radius":
            "urdf"`` on an arm that is not read from a URDF, or more tasks than the
            arm can hold at once.

        Returns
        -------
        ArmScenario or MultiTaskScenario
            The latter for more than one task (the module's notes).

        Examples
        --------
        >>> sc = ArmScenarioFile(robot="panda", dt=0.01, path={"duration": 0.05},
        ...                      obstacles=[{"sphere": [0.4, 0.3, 0.5], "radius": 0.1}],
        ...                      watch=[{"link": ["elbow", "wrist"], "radius": 0.05}])
        >>> run = sc.scenario()
        >>> run.n_steps, type(run.mechanism.tasks[run.task]).__name__
        (6, 'LinkClearanceTask')
        >>> sc.replace(watch=["knee"]).scenario()
        Traceback (most recent call last):
        ...
        ValueError: watch[0]: 'knee' is not a named point of arm 'panda'; its points are \
elbow, wrist
        """
        arm, ready, plane = self.arm() if built is None else built
        try:
            return self._scenario(arm, ready, plane)
        except ValueError as e:
            raise ValueError(f"{self._where()}{e}") from None

    def _scenario(self, arm, ready, plane):
        from .scenarios import circle_scenario

        for i, w in enumerate(self.watch):
            for j, point in enumerate((w,) if isinstance(w, str) else w["link"]):
                if point not in arm.points:
                    at = f"watch[{i}]" if isinstance(w, str) else f"watch[{i}].link[{j}]"
                    raise ValueError(f"{at}: {point!r} is not a named point of arm "
                                     f"{arm.name!r}; its points are "
                                     f"{_listed(arm.points)}")
        q0 = ready if self.start is None else self.start
        if q0 is not None:
            try:
                q0 = arm.check_q(q0)
            except ValueError as e:
                raise ValueError(f"start: {e}") from None
        options = {k: v for k, v in self.path.items() if k != "plane"}
        options.update({k: getattr(self, k) for k in ("dt", "limit", "t_in", "t_out",
                                                      "trigger")
                        if getattr(self, k) is not None})
        plane = self.path.get("plane", plane)
        if not self.obstacles and not self.watch and not self.margins:
            return circle_scenario(arm, q0, plane=plane, **options)
        if self.watch and not self.obstacles:
            raise ValueError("watch names what is kept clear of the obstacles, but there are "
                             "no obstacles: give obstacles (or no watch, for the joint-limit "
                             "margin)")
        watch = self.watch or ("elbow",)
        pairs = [(i, w, j, o) for j, o in enumerate(self.obstacles)
                 for i, w in enumerate(watch)]
        if len(pairs) + len(self.margins) > 1 or self.margins:
            return self._multitask(arm, q0, plane, pairs, options)
        (i, w, j, o), = pairs

        def secondary(arm, q):
            try:
                return clearance_task(arm, w, o, q)
            except ValueError as e:
                raise ValueError(f"watch[{i}] and obstacles[{j}]: {e}") from None

        return circle_scenario(arm, q0, plane=plane, secondary=secondary, **options)

    def _multitask(self, arm, q0, plane, pairs, options):
        """Several tasks: each (watched, obstacle) pair's clearance (``clearance1``, ...),
        then each margin (``<joint>_<side>``), on
        :func:`~p3rlib.arms.multitask_scenarios.circle_multitask_scenario`'s circle."""
        from .multitask_scenarios import circle_multitask_scenario
        from .tasks import JointLimitMargin

        q = arm.home_configuration() if q0 is None else q0
        limit = options.pop("limit", 0.1)
        tasks, limits = [], {}
        for n, (i, w, j, o) in enumerate(pairs, 1):
            try:
                tasks.append(clearance_task(arm, w, o, q, name=f"clearance{n}"))
            except ValueError as e:
                raise ValueError(f"watch[{i}] and obstacles[{j}]: {e}") from None
            limits[tasks[-1].name] = limit
        for m, g in enumerate(self.margins):
            try:
                task = JointLimitMargin(arm, g["joint"], g["side"])
            except ValueError as e:
                raise ValueError(f"margins[{m}]: {e}") from None
            if task.name in limits:
                raise ValueError(f"margins[{m}]: the margin {task.name!r} is given twice")
            tasks.append(task)
            limits[task.name] = g.get("limit", limit)
        return circle_multitask_scenario(arm, q, tasks, limits, plane=plane, **options)


def _listed(names, most: int = 12) -> str:
    names = list(names)
    more = f" and {len(names) - most} more" if len(names) > most else ""
    return ", ".join(names[:most]) + more


def clearance_task(arm, watched, obstacle: Mapping, q_ref=None, name: str = "clearance"):
    """The clearance task of one watched point or link and one obstacle, as a file gives them.

    Parameters
    ----------
    arm : Arm
    watched : str or mapping
        A named point of ``arm`` or ``{"link": (a, b), "radius": r or "urdf"}``.
    obstacle : mapping
        ``{"sphere": centre, "radius": r}`` or ``{"capsule": (a, b), "radius": r}``.
    q_ref : array_like, optional
        The tasks' reference configuration (the start).
    name : str
        The task's name (its circuit's, its CSV column's).

    Returns
    -------
    ClearanceTask, LinkClearanceTask or CapsuleClearanceTask

    Examples
    --------
    >>> from p3rlib.arms.catalog import panda_arm
    >>> t = clearance_task(panda_arm(), {"link": ("elbow", "wrist"), "radius": 0.05},
    ...                    {"capsule": ((0.4, -0.3, 0.5), (0.4, 0.3, 0.5)), "radius": 0.1})
    >>> type(t).__name__, t.link_radius
    ('CapsuleClearanceTask', 0.05)
    >>> clearance_task(panda_arm(), "elbow", {"capsule": ((0, 0, 0), (0, 0, 1)), "radius": 0.1})
    Traceback (most recent call last):
    ...
    ValueError: a capsule obstacle is kept clear of a link: watch {"link": [a, b]}, not the \
point 'elbow'
    """
    from .tasks import CapsuleClearanceTask, ClearanceTask, LinkClearanceTask

    if isinstance(watched, str):
        if "capsule" in obstacle:
            raise ValueError(f"a capsule obstacle is kept clear of a link: watch "
                             f"{{\"link\": [a, b]}}, not the point {watched!r}")
        return ClearanceTask(arm, watched, obstacle["sphere"], obstacle["radius"], q_ref=q_ref,
                             name=name)
    ends, r = tuple(watched["link"]), watched.get("radius", 0.0)
    if r == "urdf":
        from .urdf import UrdfArm, collision_radius

        if not isinstance(arm, UrdfArm):
            raise ValueError(f"\"radius\": \"urdf\" takes the link's radius from a URDF, but "
                             f"arm {arm.name!r} is not read from one (the panda preset is "
                             f"the DH Panda: give its URDF's path, or a radius in m)")
        r = collision_radius(arm, ends)
    if "capsule" in obstacle:
        a, b = obstacle["capsule"]
        return CapsuleClearanceTask(arm, ends, a, obstacle["radius"], axis_end=b,
                                    link_radius=r, q_ref=q_ref, name=name)
    return LinkClearanceTask(arm, ends, obstacle["sphere"], obstacle["radius"], link_radius=r,
                             q_ref=q_ref, name=name)


def _from(data: Mapping, folder: Path | None, overrides: Mapping, shown: str
          ) -> ArmScenarioFile:
    _unknown(data, ARM_SCENARIO_KEYS, "arm scenario")
    nulls = [k for k, v in data.items() if v is None]
    if nulls:
        raise ValueError(f"{nulls[0]} is null: give a value, or leave the key out for the "
                         f"default")
    data = dict(data)
    for key in ("robot", "out"):  # a file's paths are relative to its folder
        v = data.get(key)
        if (folder is not None and isinstance(v, str) and v.strip()
                and not (key == "robot" and v in ARM_PRESETS) and not Path(v).is_absolute()):
            data[key] = str(folder / v)
    overrides = dict(overrides or {})
    _unknown(overrides, ARM_SCENARIO_KEYS, "override")
    if overrides.get("path") is not None and isinstance(data.get("path"), Mapping):
        overrides["path"] = {**data["path"], **overrides["path"]}
    data.update({k: v for k, v in overrides.items() if v is not None})
    if "robot" not in data:
        raise ValueError("robot is missing: give \"panda\", \"tiago\" or a URDF file's path")
    return ArmScenarioFile(**data, source=shown)


def load_arm_scenario(source, overrides: Mapping | None = None) -> ArmScenarioFile:
    """Read an arm scenario from a JSON file (a path) or a dict, every field checked.

    Parameters
    ----------
    source : str, pathlib.Path or mapping
        The file (its relative ``robot`` and ``out`` paths are taken from its
        folder) or the keys themselves (:data:`ARM_SCENARIO_KEYS`).
    overrides : mapping, optional
        Fields that replace the file's (``None`` values are skipped; ``path`` is merged
        key by key): the command line's options. ``robot`` may be given here alone.

    Raises
    ------
    ValueError
        One line that names the file and the field: a missing or malformed file, an
        unknown key, a value of the wrong type or out of range (see the module's
        docstring for the keys).

    Examples
    --------
    >>> load_arm_scenario({"robot": "panda"}, {"dt": 0.01, "path": {"radius": 0.05}}).dt
    0.01
    >>> load_arm_scenario({"robot": "panda", "path": {"radius": -0.1}})
    Traceback (most recent call last):
    ...
    ValueError: arm scenario: path.radius must be a positive length in m, got -0.1
    >>> load_arm_scenario({"robot": "panda", "obstacles": [{"sphere": [0, 0], "radius": 1}]})
    Traceback (most recent call last):
    ...
    ValueError: arm scenario: obstacles[0].sphere must be a list of 3 numbers, got [0, 0]
    >>> load_arm_scenario({"robot": "panda", "speed": 2})
    Traceback (most recent call last):
    ...
    ValueError: arm scenario: unknown arm scenario key(s) ['speed']; allowed: robot, \
base_link, tool_link, start, path, dt, obstacles, watch, margins, limit, method, trigger, t_in, \
t_out, out
    """
    if isinstance(source, (str, Path)):
        shown = quote(source)
        data = read_json(source, MAX_ARM_SCENARIO_BYTES, "arm scenario file",
                         " (an arm scenario is one object of numbers, strings and lists)")
        if not isinstance(data, dict):
            raise ValueError(f"arm scenario file {shown} must hold a JSON object, got "
                             f"{type(data).__name__}")
        folder = Path(source).parent
        where = f"arm scenario file {shown}"
    elif isinstance(source, Mapping):
        data, folder, shown, where = dict(source), None, "", "arm scenario"
    else:
        raise ValueError(f"an arm scenario is a JSON file's path or a dict, got "
                         f"{type(source).__name__}")
    try:
        return _from(data, folder, overrides or {}, shown)
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from None


def is_arm_scenario(path) -> bool:
    """Whether the scenario file ``path`` holds an arm scenario (a JSON object with a
    ``robot`` key) rather than a P3R scenario (:func:`p3rlib.p3r.load_scenario`).

    Raises
    ------
    ValueError
        The file cannot be read as JSON (:func:`p3rlib.files.read_json`'s message).

    Examples
    --------
    >>> import os, tempfile
    >>> f = os.path.join(tempfile.mkdtemp(), "s.json")
    >>> with open(f, "w") as fh:
    ...     _ = fh.write('{"robot": "panda"}')
    >>> is_arm_scenario(f)
    True
    """
    data = read_json(path, MAX_ARM_SCENARIO_BYTES, "scenario file",
                     " (a scenario is one object of numbers, strings and lists)")
    return isinstance(data, dict) and "robot" in data
