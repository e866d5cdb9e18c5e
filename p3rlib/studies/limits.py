"""Transition times from joint limits (paper Sec. 5: "long enough" made a number).

Sec. 5 asks that the input and output transitions last long enough for the joint
velocities and accelerations to stay within the actuators' limits, but gives no
rule. This module turns the rule into a computation:

* :class:`JointLimits` holds per-joint bounds on ``|qd|``, ``|qdd|`` and (optionally)
  ``|qddd|``;
* :func:`peaks` and :func:`violations` measure a simulated run against them;
* :func:`shortest_t_in` and :func:`shortest_t_out` bisect over the transition time,
  with a full simulation per trial, for the shortest one whose whole smooth run
  respects the limits;
* :func:`quintic_peaks` and :func:`shortest_quintic` do the same for the quintic of
  the clearance alone, and :func:`ruckig_profile` asks the jerk-limited,
  time-optimal generator of the ``ruckig`` package how fast the same move can be.

Units: prismatic joints (``A``, ``pr``) in m, m/s, m/s^2, m/s^3; revolute joints
(``B``, ``C``, ``D``) in rad, rad/s, rad/s^2, rad/s^3; times in s. Jerks of a
simulated run are central differences of its accelerations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..kinematics.davies import SingularNetworkError
from ..p3r import switching as sw
from ..p3r.robot import JOINTS
from ..p3r.scenario import load_scenario
from ..p3r.simulation import Result, simulate

__all__ = [
    "LIMITED_JOINTS",
    "JointLimits",
    "peaks",
    "violations",
    "LimitSearch",
    "shortest_t_in",
    "shortest_t_out",
    "quintic_peaks",
    "shortest_quintic",
    "RuckigProfile",
    "ruckig_profile",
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


@dataclass(frozen=True)
class JointLimits:
    """Per-joint bounds on the magnitudes of velocity, acceleration and jerk.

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
    >>> lim.bound("pr", "jerk"), lim.bound("A", "velocity")
    (200.0, inf)
    >>> JointLimits({"E": 1.0}, {})
    Traceback (most recent call last):
    ...
    ValueError: velocity: unknown joint 'E'; joints are ['A', 'B', 'C', 'D', 'rz1', 'pr', \
'rz2', 'rz', 'px', 'py']
    """

    velocity: dict = field(default_factory=dict)
    acceleration: dict = field(default_factory=dict)
    jerk: dict = field(default_factory=dict)

    def __post_init__(self):
        for kind in _KINDS:
            object.__setattr__(self, kind, _check_bounds(getattr(self, kind), kind))

    def bound(self, joint: str, kind: str) -> float:
        """The bound on ``kind`` (velocity, acceleration, jerk) of ``joint``; inf if none."""
        if kind not in _KINDS:
            raise ValueError(f"kind must be one of {list(_KINDS)}, got {kind!r}")
        return getattr(self, kind).get(joint, math.inf)

    @property
    def joints(self) -> tuple[str, ...]:
        """Joints with at least one bound, in the order of :data:`p3rlib.p3r.robot.JOINTS`."""
        named = set(self.velocity) | set(self.acceleration) | set(self.jerk)
        return tuple(j for j in JOINTS if j in named)


def peaks(result: Result, joints=LIMITED_JOINTS) -> dict[str, dict[str, float]]:
    """Largest ``|qd|``, ``|qdd|`` and ``|qddd|`` of each joint over a whole run.

    Parameters
    ----------
    result : Result
    joints : sequence of str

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
    jerk = np.gradient(result.qdd, result.scenario.dt, axis=0)
    out = {}
    for j in joints:
        i = _I[j]
        out[j] = {"velocity": float(np.abs(result.qd[:, i]).max()),
                  "acceleration": float(np.abs(result.qdd[:, i]).max()),
                  "jerk": float(np.abs(jerk[:, i]).max())}
    return out


def violations(result: Result, limits: JointLimits) -> list[tuple[str, str, float, float]]:
    """Every bound a run exceeds, as ``(joint, kind, peak, bound)``; empty if none.

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> [(j, k, round(p, 2), b) for j, k, p, b in
    ...  violations(simulate(method="smooth"), JointLimits({"A": 5.0}, {"pr": 20.0}))]
    [('A', 'velocity', 5.43, 5.0)]
    """
    p = peaks(result, limits.joints)
    out = []
    for j in limits.joints:
        for kind in _KINDS:
            b = limits.bound(j, kind)
            if p[j][kind] > b:
                out.append((j, kind, p[j][kind], b))
    return out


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
        Simulations run.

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


def _search(scenario, limits: JointLimits, parameter: str, lo: float, hi: float,
            tol: float) -> LimitSearch:
    sc = load_scenario(scenario)
    if not isinstance(limits, JointLimits):
        raise ValueError(f"limits must be a JointLimits, got {type(limits).__name__}")
    if not (0 < lo < hi) or not math.isfinite(hi):
        raise ValueError(f"need 0 < lo < hi for the {parameter} search, got lo={lo}, hi={hi}")
    if not tol > 0:
        raise ValueError(f"tol must be > 0 s, got {tol}")
    count = [0]

    def trial(x):
        count[0] += 1
        try:
            r = simulate(sc.replace(**{parameter: float(x)}), "smooth")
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


def shortest_t_in(scenario, limits: JointLimits, lo: float = 0.02, hi: float = 0.45,
                  tol: float = 1e-4) -> LimitSearch:
    """Shortest input-transition time whose whole smooth run respects ``limits``.

    Bisection on ``t_in`` (s) between ``lo`` and ``hi``, one full simulation per
    trial (a run that fails, e.g. leaves the robot's reach, counts as violating).
    It assumes that, inside the bracket, longer transitions only lower the peaks;
    the result is checked at both ends of its final bracket.

    Parameters
    ----------
    scenario : Scenario, dict, path or None
        The other parameters (``t_out``, ``trigger``, ...) are kept.
    limits : JointLimits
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
        If even ``hi`` violates the limits (the message says which), or bad arguments.

    Examples
    --------
    >>> lim = JointLimits(acceleration={"A": 150.0, "B": 70.0, "C": 80.0})
    >>> round(shortest_t_in(None, lim, lo=0.2, hi=0.4, tol=1e-3).value, 3)
    0.248
    """
    return _search(scenario, limits, "t_in", lo, hi, tol)


def shortest_t_out(scenario, limits: JointLimits, lo: float = 0.002, hi: float = 0.15,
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
    try:
        from ruckig import InputParameter, Ruckig, RuckigError, Trajectory
        from ruckig import Result as RResult
    except ImportError:  # pragma: no cover - pinned in environment.txt
        raise ValueError("ruckig is not installed: python -m pip install ruckig==0.19.4"
                         ) from None
    s = sw.boundary_values(start, 3, "start")
    e = sw.boundary_values(end, 3, "end")
    inp = InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = (
        [s[0]], [s[1]], [s[2]])
    inp.target_position, inp.target_velocity, inp.target_acceleration = [e[0]], [e[1]], [e[2]]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v_max], [a_max], [j_max]
    traj = Trajectory(1)
    try:
        res = Ruckig(1).calculate(inp, traj)
    except RuckigError as err:  # invalid input
        raise ValueError(f"ruckig could not compute the move from {s} to {e}: "
                         f"{str(err).strip()}") from None
    if res not in (RResult.Working, RResult.Finished):
        raise ValueError(f"ruckig could not compute the move from {s} to {e}: {res}")
    t = np.linspace(0.0, traj.duration, samples)
    q, qd, qdd = (np.array(x) for x in zip(*[(p[0], v[0], a[0]) for p, v, a in
                                              (traj.at_time(float(x)) for x in t)],
                                            strict=True))
    return RuckigProfile(float(traj.duration), t, q, qd, qdd)
