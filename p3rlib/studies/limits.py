"""Transition times from joint limits (paper Sec. 5: "long enough" made a number).

Sec. 5 asks that the input and output transitions last long enough for the joint
velocities and accelerations to stay within the actuators' limits, but gives no
rule. This module turns the rule into a computation:

* the limits are an :class:`~p3rlib.arms.actuators.ActuatorLimits`, the one limits
  type of the collection (the Panda's published ones, :mod:`p3rlib.studies.arm_limits`
  for any arm): its joints are any of the P3R's :data:`~p3rlib.p3r.robot.JOINTS`
  (the clearance ``pr`` included), and :class:`JointLimits` builds one from dicts
  joint -> bound on ``|qd|``, ``|qdd|`` and (optionally) ``|qddd|``;
* :func:`peaks` and :func:`violations` measure a simulated run against them;
* :func:`shortest_t_in` and :func:`shortest_t_out` bisect over the transition time,
  with a full simulation per trial, for the shortest one whose whole smooth run
  respects the limits. They take the P3R's :class:`~p3rlib.p3r.scenario.Scenario` or
  the :class:`~p3rlib.arms.loop.ArmScenario` of **any arm** (its limits an
  :class:`~p3rlib.arms.actuators.ActuatorLimits` of the arm's joints: the Panda's
  published ones, a URDF's), and first check the path's own demand
  (:func:`path_violations`): when the path alone already exceeds a limit, no
  transition time can help, and they say so (``ValueError``);
* :func:`quintic_peaks` and :func:`shortest_quintic` do the same for the quintic of
  the clearance alone, and :func:`ruckig_profile` asks the jerk-limited,
  time-optimal generator of the ``ruckig`` package how fast the same move can be
  (:func:`ruckig_duration`: the time alone, for several joints at once).

Units: prismatic joints (``A``, ``pr``) in m, m/s, m/s^2, m/s^3; revolute joints
(``B``, ``C``, ``D``) in rad, rad/s, rad/s^2, rad/s^3; times in s. Jerks of a
simulated run are central differences of its accelerations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..arms.actuators import LIMIT_KINDS, ActuatorLimits
from ..arms.dynamics import run_kinematics
from ..arms.loop import ArmScenario, simulate_arm
from ..kinematics.davies import SingularNetworkError
from ..p3r import switching as sw
from ..p3r.robot import JOINTS
from ..p3r.scenario import load_scenario
from ..p3r.simulation import simulate

__all__ = [
    "LIMITED_JOINTS",
    "JointLimits",
    "peaks",
    "violations",
    "path_violations",
    "LimitSearch",
    "shortest_t_in",
    "shortest_t_out",
    "quintic_peaks",
    "shortest_quintic",
    "RuckigProfile",
    "ruckig_profile",
    "ruckig_duration",
]

#: The joints whose limits matter: the robot's four and the clearance joint pr.
LIMITED_JOINTS: tuple[str, ...] = ("A", "B", "C", "D", "pr")
_I = {n: i for i, n in enumerate(JOINTS)}
_KINDS = ("velocity", "acceleration", "jerk")


def _check_bounds(bounds, name: str) -> dict[str, float]:
    if bounds is None:
        return {}
    if not isinstance(bounds, dict):
        raise ValueError(f"{name} must be a dict joint -> bound, got {type(bounds).__name__}")
    out = {}
    for j, b in bounds.items():
        if j not in _I:
            raise ValueError(f"{name}: unknown joint {j!r}; joints are {list(JOINTS)}")
        if isinstance(b, bool) or not isinstance(b, (int, float)) or not math.isfinite(b) \
                or b <= 0:
            raise ValueError(f"{name}[{j!r}] must be a positive finite number, got {b!r}")
        out[j] = float(b)
    return out


class JointLimits(ActuatorLimits):
    """:class:`~p3rlib.arms.actuators.ActuatorLimits` of the P3R given as dicts joint -> bound.

    Its ``joints`` are those named (in the order of :data:`p3rlib.p3r.robot.JOINTS`),
    each bounded where a dict names it and unbounded (``inf``) elsewhere; it bounds
    no torque. Any other :class:`~p3rlib.arms.actuators.ActuatorLimits` over the
    P3R's joints serves the functions of this module as well.

    Parameters
    ----------
    velocity : dict
        Joint name -> ``max |qd|`` (m/s for A and pr, rad/s for B, C, D).
    acceleration : dict
        Joint name -> ``max |qdd|`` (m/s^2 or rad/s^2).
    jerk : dict, optional
        Joint name -> ``max |qddd|`` (m/s^3 or rad/s^3). Joints left out are
        unbounded in that quantity.

    Examples
    --------
    >>> lim = JointLimits({"pr": 1.0}, {"pr": 10.0}, {"pr": 200.0})
    >>> lim.bound("pr", "jerk"), lim.bound("A", "velocity"), lim.joints
    (200.0, inf, ('pr',))
    >>> isinstance(lim, ActuatorLimits), lim.velocity.tolist()
    (True, [1.0])
    >>> JointLimits({"E": 1.0}, {})
    Traceback (most recent call last):
    ...
    ValueError: velocity: unknown joint 'E'; joints are ['A', 'B', 'C', 'D', 'rz1', 'pr', \
'rz2', 'rz', 'px', 'py']
    """

    def __init__(self, velocity=None, acceleration=None, jerk=None):
        given = {k: _check_bounds(b, k) for k, b in
                 zip(_KINDS, (velocity, acceleration, jerk), strict=True)}
        named = set().union(*given.values())
        joints = tuple(j for j in JOINTS if j in named)
        if not joints:
            raise ValueError("JointLimits needs at least one bound (velocity, acceleration "
                             "or jerk of a joint)")
        super().__init__(joints, *([given[k].get(j, math.inf) for j in joints]
                                   for k in _KINDS),
                         source="bounds given as JointLimits (p3rlib.studies.limits)")

    def bound(self, joint: str, kind: str) -> float:
        """The bound on ``kind`` (velocity, acceleration, jerk) of ``joint``; inf if none
        (also for a joint of the P3R that no dict names)."""
        if kind not in _KINDS:
            raise ValueError(f"kind must be one of {list(_KINDS)}, got {kind!r}")
        return super().bound(joint, kind) if joint in self.joints else math.inf


def _is_arm_run(x) -> bool:
    return isinstance(getattr(x, "scenario", None), ArmScenario)


def _check_limits(limits, joints=JOINTS, robot: str = "the P3R's") -> ActuatorLimits:
    """``limits`` as limits of some of ``joints``, or a precise ``ValueError``."""
    if not isinstance(limits, ActuatorLimits):
        raise ValueError(f"limits must be a JointLimits or an ActuatorLimits of {robot} "
                         f"joints, got {type(limits).__name__}")
    unknown = [j for j in limits.joints if j not in joints]
    if unknown:
        raise ValueError(f"limits: unknown joint {unknown[0]!r}; {robot} joints are "
                         f"{list(joints)}")
    dynamic = [k for k in LIMIT_KINDS if k not in _KINDS
               and np.isfinite(getattr(limits, k)).any()]
    if dynamic:
        p3r = robot == "the P3R's"
        raise ValueError(f"the {dynamic[0].replace('_', ' ')} limits need the inverse "
                         f"dynamics: use p3rlib.studies.arm_limits.shortest_transition "
                         + ("with p3rlib.arms.examples.p3r_scenario and "
                            "p3rlib.arms.dynamics.p3r_dynamics" if p3r else
                            "with the arm's ArmDynamics (p3rlib.arms.dynamics)"))
    return limits


def _limits_of(result, limits) -> ActuatorLimits:
    if _is_arm_run(result):
        return _check_limits(limits, tuple(result.scenario.mechanism.arm.joints),
                             "the arm's")
    return _check_limits(limits)


def peaks(result, joints=None) -> dict[str, dict[str, float]]:
    """Largest ``|qd|``, ``|qdd|`` and ``|qddd|`` of each joint over a whole run.

    Parameters
    ----------
    result : Result
        A P3R run (:func:`~p3rlib.p3r.simulation.simulate`) or an arm's
        (:func:`~p3rlib.arms.loop.simulate_arm`).
    joints : sequence of str, optional
        Default: :data:`LIMITED_JOINTS` for the P3R, the arm's joints for an arm.

    Returns
    -------
    dict
        joint -> ``{"velocity", "acceleration", "jerk"}`` (SI units of the joint).

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> p = peaks(simulate(method="smooth"))
    >>> round(p["A"]["velocity"], 2), round(p["pr"]["acceleration"], 2)
    (5.43, 9.71)
    """
    if _is_arm_run(result):
        rk = run_kinematics(result)
        index = {n: i for i, n in enumerate(rk.joints)}
        joints = rk.joints if joints is None else joints
        qd, qdd, jerk = rk.qd, rk.qdd, rk.jerk
        robot = "the arm's"
    else:
        index = _I
        joints = LIMITED_JOINTS if joints is None else joints
        qd, qdd = result.qd, result.qdd
        jerk = np.gradient(result.qdd, result.scenario.dt, axis=0)
        robot = "the P3R's"
    unknown = [j for j in joints if j not in index]
    if unknown:
        raise ValueError(f"unknown joint {unknown[0]!r}; {robot} joints are {list(index)}")
    out = {}
    for j in joints:
        i = index[j]
        out[j] = {"velocity": float(np.abs(qd[:, i]).max()),
                  "acceleration": float(np.abs(qdd[:, i]).max()),
                  "jerk": float(np.abs(jerk[:, i]).max())}
    return out


def violations(result, limits: ActuatorLimits) -> list[tuple[str, str, float, float]]:
    """Every bound a run exceeds, as ``(joint, kind, peak, bound)``; empty if none.

    ``result``: a P3R run, ``limits`` a :class:`JointLimits` or any
    :class:`~p3rlib.arms.actuators.ActuatorLimits` of the P3R's joints; or an arm's
    run and an :class:`~p3rlib.arms.actuators.ActuatorLimits` of (some of) its joints.
    Joints in the limits' order, kinds velocity, acceleration, jerk.

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> [(j, k, round(p, 2), b) for j, k, p, b in
    ...  violations(simulate(method="smooth"), JointLimits({"A": 5.0}, {"pr": 20.0}))]
    [('A', 'velocity', 5.43, 5.0)]
    """
    limits = _limits_of(result, limits)
    p = peaks(result, limits.joints)
    out = []
    for j in limits.joints:
        for kind in _KINDS:
            b = limits.bound(j, kind)
            if p[j][kind] > b:
                out.append((j, kind, p[j][kind], b))
    return out


def _path_alone(scenario):
    """The run of the path alone: model 1 throughout, the task's limit out of reach."""
    if isinstance(scenario, ArmScenario):
        return simulate_arm(scenario.replace(clearance_limit=-1e9), "abrupt", limits=None)
    # the P3R's clearance limit must stay positive: one no elbow comes near
    return simulate(scenario.replace(clearance_limit=1e-9), "abrupt")


def path_violations(scenario, limits: ActuatorLimits) -> list[tuple[str, str, float, float]]:
    """What the path alone exceeds (model 1 throughout, nothing switching): :func:`violations`
    of that run. When it is not empty, no transition time can keep the run within
    ``limits``: only a slower path can (:func:`p3rlib.studies.arm_limits.time_scaled`,
    :func:`~p3rlib.studies.arm_limits.fit_time_scale`).

    Parameters
    ----------
    scenario : Scenario, dict, path, None or ArmScenario
    limits : ActuatorLimits
        Of the P3R's joints, or of the arm's.

    Examples
    --------
    >>> path_violations(None, JointLimits({"A": 5.0}, {"pr": 20.0}))  # the path is slow
    []
    >>> [(j, k) for j, k, _, _ in path_violations(None, JointLimits({"D": 1.0}, {}))]
    [('D', 'velocity')]
    """
    sc = scenario if isinstance(scenario, ArmScenario) else load_scenario(scenario)
    if isinstance(sc, ArmScenario):
        _check_limits(limits, tuple(sc.mechanism.arm.joints), "the arm's")
    else:
        _check_limits(limits)
    return violations(_path_alone(sc), limits)


@dataclass(frozen=True)
class LimitSearch:
    """Outcome of :func:`shortest_t_in` / :func:`shortest_t_out`.

    Attributes
    ----------
    parameter : str
        ``"t_in"`` or ``"t_out"``.
    value : float
        Shortest transition time found that respects the limits (s).
    infeasible_below : float
        The longest tried time that did not (s); ``value - infeasible_below <= tol``.
        NaN when even the lower end of the search respects the limits.
    binding : list of (joint, kind, peak, bound)
        What the run at ``infeasible_below`` violated: the limits that set the time.
    peaks : dict
        :func:`peaks` of the run at ``value``.
    evaluations : int
        Simulations run (the path alone's included).

    Examples
    --------
    >>> lim = JointLimits(acceleration={"A": 150.0, "B": 70.0, "C": 80.0})
    >>> s = shortest_t_in(None, lim, lo=0.2, hi=0.4, tol=1e-3)
    >>> 0.24 < s.value < 0.26, s.binding[0][:2]
    (True, ('A', 'acceleration'))
    """

    parameter: str
    value: float
    infeasible_below: float
    binding: list
    peaks: dict
    evaluations: int


def _search(scenario, limits: ActuatorLimits, parameter: str, lo: float, hi: float,
            tol: float) -> LimitSearch:
    if isinstance(scenario, ArmScenario):
        sc = scenario
        limits = _check_limits(limits, tuple(sc.mechanism.arm.joints), "the arm's")

        def run(x):
            return simulate_arm(sc.replace(**{parameter: float(x)}), "smooth", limits=None)
    else:
        sc = load_scenario(scenario)
        limits = _check_limits(limits)

        def run(x):
            return simulate(sc.replace(**{parameter: float(x)}), "smooth")
    if not (0 < lo < hi) or not math.isfinite(hi):
        raise ValueError(f"need 0 < lo < hi for the {parameter} search, got lo={lo}, hi={hi}")
    if not tol > 0:
        raise ValueError(f"tol must be > 0 s, got {tol}")
    count = [1]
    alone = violations(_path_alone(sc), limits)
    if alone:
        detail = ", ".join(f"{j} {k} {p:.4g} > {b:.4g}" for j, k, p, b in alone)
        raise ValueError(f"the path alone (model 1 throughout, nothing switching) exceeds "
                         f"the limits ({detail}): no {parameter} can keep the run within "
                         f"them; slow the path (p3rlib.studies.arm_limits.time_scaled, "
                         f"fit_time_scale)")

    def trial(x):
        count[0] += 1
        try:
            r = run(x)
        except (ValueError, SingularNetworkError) as e:
            return None, [("run", "failed", math.nan, math.nan)], str(e)
        return r, violations(r, limits), ""

    r_hi, v_hi, why = trial(hi)
    if v_hi:
        detail = why or ", ".join(f"{j} {k} {p:.4g} > {b:.4g}" for j, k, p, b in v_hi)
        raise ValueError(f"no {parameter} up to {hi} s respects the limits ({detail})")
    r_lo, v_lo, _ = trial(lo)
    if not v_lo:
        return LimitSearch(parameter, float(lo), math.nan, [], peaks(r_lo), count[0])
    good, bad, r_good, v_bad = hi, lo, r_hi, v_lo
    while good - bad > tol:
        mid = 0.5 * (good + bad)
        r, v, _ = trial(mid)
        if v:
            bad, v_bad = mid, v
        else:
            good, r_good = mid, r
    return LimitSearch(parameter, float(good), float(bad), v_bad, peaks(r_good), count[0])


def shortest_t_in(scenario, limits: ActuatorLimits, lo: float = 0.02, hi: float = 0.45,
                  tol: float = 1e-4) -> LimitSearch:
    """Shortest input-transition time whose whole smooth run respects ``limits``.

    Bisection on ``t_in`` (s) between ``lo`` and ``hi``, one full simulation per
    trial (a run that fails, e.g. leaves the robot's reach, counts as violating).
    It assumes that, inside the bracket, longer transitions only lower the peaks;
    the result is checked at both ends of its final bracket.

    Before the search, the path alone (:func:`path_violations`): if it already
    exceeds a limit, no transition time can help, and a ``ValueError`` says so.

    Parameters
    ----------
    scenario : Scenario, dict, path, None or ArmScenario
        The P3R's scenario, or any arm's (:class:`~p3rlib.arms.loop.ArmScenario`,
        run by :func:`~p3rlib.arms.loop.simulate_arm`). The other parameters
        (``t_out``, ``trigger``, ...) are kept.
    limits : JointLimits or ActuatorLimits
        Bounds on joints of the P3R, or of the arm (:func:`violations`): velocity,
        acceleration and jerk (torque bounds need the inverse dynamics:
        :func:`p3rlib.studies.arm_limits.shortest_transition`).
    lo, hi : float
        Search bracket in s; ``hi`` must respect the limits.
    tol : float
        Width of the final bracket in s.

    Returns
    -------
    LimitSearch

    Raises
    ------
    ValueError
        If the path alone exceeds a limit (no transition time can help), if even
        ``hi`` violates the limits (the message says which), or bad arguments.

    Examples
    --------
    >>> lim = JointLimits(acceleration={"A": 150.0, "B": 70.0, "C": 80.0})
    >>> round(shortest_t_in(None, lim, lo=0.2, hi=0.4, tol=1e-3).value, 3)
    0.248
    """
    return _search(scenario, limits, "t_in", lo, hi, tol)


def shortest_t_out(scenario, limits: ActuatorLimits, lo: float = 0.002, hi: float = 0.15,
                   tol: float = 1e-4) -> LimitSearch:
    """Shortest output-transition time whose whole smooth run respects ``limits``.

    Same bisection as :func:`shortest_t_in`, over ``t_out`` (s). With the matched
    output end the quartic starts from rest and ends on model 1's small rate, so
    velocity and acceleration bounds rarely bind; a jerk bound does.

    Examples
    --------
    >>> lim = JointLimits(jerk={"pr": 200.0})
    >>> s = shortest_t_out(None, lim, lo=0.005, hi=0.1, tol=1e-3)
    >>> 0.02 < s.value < 0.03, s.binding[0][:2]
    (True, ('pr', 'jerk'))
    """
    return _search(scenario, limits, "t_out", lo, hi, tol)


def quintic_peaks(start, end, duration: float) -> dict[str, float]:
    """Largest ``|qd|``, ``|qdd|`` and ``|qddd|`` of the input quintic (exact extrema).

    Parameters
    ----------
    start, end : (q, qd, qdd)
        Boundary values (m, m/s, m/s^2), as for :func:`p3rlib.p3r.switching.quintic`.
    duration : float
        s.

    Returns
    -------
    dict
        ``{"velocity", "acceleration", "jerk"}`` in m/s, m/s^2, m/s^3.

    Examples
    --------
    >>> p = quintic_peaks((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 1.0)
    >>> p["velocity"], round(p["acceleration"], 4), p["jerk"]
    (1.875, 5.7735, 60.0)
    """
    v = sw.quintic(0.0, duration, start, end).polynomial.derivative()
    a = v.derivative()
    return {"velocity": v.abs_max(0.0, duration), "acceleration": a.abs_max(0.0, duration),
            "jerk": a.derivative().abs_max(0.0, duration)}


def shortest_quintic(start, end, v_max: float, a_max: float, j_max: float = math.inf,
                     t_max: float = 5.0, tol: float = 1e-6) -> float:
    """Shortest duration of the quintic from ``start`` to ``end`` within the bounds.

    A scan over durations (200 log-spaced values up to ``t_max``) finds the first
    that respects ``|qd| <= v_max``, ``|qdd| <= a_max`` and ``|qddd| <= j_max``;
    bisection then narrows the step before it to ``tol``. (Longer is not always
    safer: a nonzero start acceleration makes the quintic's velocity grow with its
    duration, which is why the scan comes first.)

    Parameters
    ----------
    start, end : (q, qd, qdd)
        m, m/s, m/s^2.
    v_max, a_max, j_max : float
        m/s, m/s^2, m/s^3.
    t_max : float
        Longest duration considered, s.
    tol : float
        s.

    Returns
    -------
    float
        Duration in s.

    Raises
    ------
    ValueError
        If no duration up to ``t_max`` respects the bounds (for instance when the
        start already exceeds them).

    Examples
    --------
    >>> round(shortest_quintic((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 1.875, 100.0), 6)
    1.0
    """
    def ok(T):
        p = quintic_peaks(start, end, T)
        return (p["velocity"] <= v_max and p["acceleration"] <= a_max
                and p["jerk"] <= j_max)

    grid = np.geomspace(1e-3, t_max, 200)
    first = next((i for i, T in enumerate(grid) if ok(T)), None)
    if first is None:
        raise ValueError(f"no quintic duration up to {t_max} s keeps |qd| <= {v_max}, "
                         f"|qdd| <= {a_max}, |qddd| <= {j_max} from {tuple(start)}")
    if first == 0:
        return float(grid[0])
    bad, good = float(grid[first - 1]), float(grid[first])
    while good - bad > tol:
        mid = 0.5 * (bad + good)
        bad, good = (bad, mid) if ok(mid) else (mid, good)
    return good


@dataclass(frozen=True)
class RuckigProfile:
    """A time-optimal, jerk-limited profile of one joint from the ``ruckig`` package.

    Attributes
    ----------
    duration : float
        Shortest time for the move under the bounds, s.
    t : numpy.ndarray, shape (n,)
        Sample times from 0 to ``duration``, s.
    q, qd, qdd : numpy.ndarray, shape (n,)
        Position, velocity, acceleration at ``t`` (m, m/s, m/s^2 for pr).

    Examples
    --------
    >>> p = ruckig_profile((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 2.0, 4.0, 16.0)
    >>> round(p.duration, 4), round(float(p.q[-1]), 9)
    (1.2808, 1.0)
    """

    duration: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


def ruckig_profile(start, end, v_max: float, a_max: float, j_max: float,
                   samples: int = 401) -> RuckigProfile:
    """Shortest jerk-limited move of one joint from ``start`` to ``end`` (ruckig).

    Ruckig (Berscheid and Kroeger, 2021) computes the time-optimal trajectory with
    bounded velocity, acceleration and jerk between arbitrary start and end states.

    Parameters
    ----------
    start, end : (q, qd, qdd)
        m, m/s, m/s^2.
    v_max, a_max, j_max : float
        m/s, m/s^2, m/s^3 (symmetric bounds).
    samples : int
        Number of samples of the returned profile.

    Returns
    -------
    RuckigProfile

    Raises
    ------
    ValueError
        If ruckig is not installed or cannot compute the move.

    Examples
    --------
    >>> p = ruckig_profile((0.8, -0.9, 4.2), (0.8, 0.0, 0.0), 1.0, 10.0, 200.0)
    >>> 0.25 < p.duration < 0.3, bool(abs(p.qd).max() <= 1.0 + 1e-9)
    (True, True)
    """
    s = sw.boundary_values(start, 3, "start")
    e = sw.boundary_values(end, 3, "end")
    traj = _ruckig([s], [e], [v_max], [a_max], [j_max])
    t = np.linspace(0.0, traj.duration, samples)
    q, qd, qdd = (np.array(x) for x in zip(*[(p[0], v[0], a[0]) for p, v, a in
                                              (traj.at_time(float(x)) for x in t)],
                                            strict=True))
    return RuckigProfile(float(traj.duration), t, q, qd, qdd)


def _ruckig(starts, ends, v_max, a_max, j_max):
    """ruckig's time-optimal trajectory of ``len(starts)`` joints, synchronised in time."""
    try:
        from ruckig import InputParameter, Ruckig, RuckigError, Trajectory
        from ruckig import Result as RResult
    except ImportError:  # pragma: no cover - pinned in environment.txt
        raise ValueError("ruckig is not installed: python -m pip install ruckig==0.19.4"
                         ) from None
    n = len(starts)
    inp = InputParameter(n)
    inp.current_position = [float(x[0]) for x in starts]
    inp.current_velocity = [float(x[1]) for x in starts]
    inp.current_acceleration = [float(x[2]) for x in starts]
    inp.target_position = [float(x[0]) for x in ends]
    inp.target_velocity = [float(x[1]) for x in ends]
    inp.target_acceleration = [float(x[2]) for x in ends]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = (
        [float(x) for x in b] for b in (v_max, a_max, j_max))
    traj = Trajectory(n)
    where = f"from {_states(starts)} to {_states(ends)}"
    try:
        res = Ruckig(n).calculate(inp, traj)
    except RuckigError as err:  # invalid input
        raise ValueError(f"ruckig could not compute the move {where}: "
                         f"{str(err).strip()}") from None
    if res not in (RResult.Working, RResult.Finished):
        raise ValueError(f"ruckig could not compute the move {where}: {res}")
    return traj


def _states(rows) -> str:
    rows = [tuple(float(x) for x in r) for r in rows]
    return str(rows[0]) if len(rows) == 1 else str(rows)


def ruckig_duration(start, end, v_max, a_max, j_max) -> float:
    """Shortest time of a jerk-limited move from ``start`` to ``end`` (ruckig), in s.

    For one joint, ``start`` and ``end`` are ``(q, qd, qdd)``; for ``n`` joints,
    arrays of shape ``(n, 3)`` and the bounds sequences of ``n``: all joints then
    arrive together (ruckig's time synchronisation), which takes at least as long as
    the slowest joint alone. A bound may be ``inf`` (ruckig then drops that limit).

    Parameters
    ----------
    start, end : array_like, shape (3,) or (n, 3)
        Boundary states (m, m/s, m/s^2 or rad, rad/s, rad/s^2).
    v_max, a_max, j_max : float or sequence of float
        Symmetric bounds, one per joint.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        Bad shapes or bounds, ruckig missing, or a move ruckig cannot compute.

    Examples
    --------
    >>> one = ruckig_duration((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 2.0, 4.0, 16.0)
    >>> two = ruckig_duration([(0.0, 0.0, 0.0), (0.0, 0.0, 0.0)],
    ...                       [(1.0, 0.0, 0.0), (3.0, 0.0, 0.0)], [2, 2], [4, 4], [16, 16])
    >>> round(one, 4), bool(two > one)
    (1.2808, True)
    """
    s = np.asarray(start, dtype=float)
    e = np.asarray(end, dtype=float)
    if s.shape != e.shape or s.shape[-1:] != (3,) or s.ndim > 2 or s.size == 0:
        raise ValueError(f"start and end must both be (q, qd, qdd) or arrays of shape (n, 3), "
                         f"got shapes {s.shape} and {e.shape}")
    s, e = s.reshape(-1, 3), e.reshape(-1, 3)
    if not (np.isfinite(s).all() and np.isfinite(e).all()):
        raise ValueError("start and end must be finite")
    bounds = []
    for name, b in (("v_max", v_max), ("a_max", a_max), ("j_max", j_max)):
        b = np.broadcast_to(np.asarray(b, dtype=float), (len(s),)) if np.ndim(b) == 0 \
            else np.asarray(b, dtype=float).reshape(-1)
        if b.size != len(s) or not (b > 0).all():
            raise ValueError(f"{name} must be {len(s)} positive bounds (inf for none), got "
                             f"{b.tolist()}")
        bounds.append(b)
    return float(_ruckig(s, e, *bounds).duration)
