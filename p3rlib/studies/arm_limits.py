"""Motions within the actuator limits, on any arm (Sec. 5's "long enough", made a number).

:mod:`p3rlib.studies.limits` sizes the transitions of the P3R or of any arm from
bounds on the joints' rates, accelerations and jerks (no inertias needed). This module
does it for any :class:`~p3rlib.arms.loop.ArmScenario` and every limit of an
:class:`~p3rlib.arms.actuators.ActuatorLimits`, the torques and torque rates included
(through :mod:`p3rlib.arms.dynamics`):

* :func:`path_demand`: what the path alone asks (model 1 throughout, nothing
  switches). If it already exceeds a limit, no transition time can help: only a
  slower path can.
* :func:`shortest_transition`: the shortest ``t_in`` (or ``t_out``) whose whole smooth
  run stays within the limits, by bisection with one simulation per trial; it says
  when the path's own demand makes every transition time fail.
* :func:`time_scaled` and :func:`fit_time_scale`: the whole experiment run slower by
  a factor ``s`` (path, transitions and imposed rates alike: ``t -> s t``), and the
  smallest ``s`` whose smooth run respects every limit. Joint rates scale as
  ``1/s``, accelerations ``1/s^2``, jerks ``1/s^3``; the torques do not scale simply
  (gravity does not slow down), so every trial is a full run with its inverse
  dynamics. When gravity alone exceeds a torque limit on the path, no scale can.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ..arms.actuators import LIMIT_KINDS, ActuatorLimits
from ..arms.dynamics import ArmDynamics, limit_ratios, run_dynamics
from ..arms.loop import ArmScenario, simulate_arm
from ..kinematics.davies import SingularNetworkError
from ..kinematics.screws import check_scalar

__all__ = ["TimeScaledPath", "time_scaled", "worst_ratio", "path_demand", "TransitionSearch",
           "shortest_transition", "TimeScaleFit", "fit_time_scale"]


@dataclass(frozen=True, eq=False)
class TimeScaledPath:
    """``path`` run ``factor`` times slower: the pose at ``t`` is ``path``'s at ``t / factor``
    and the velocity is divided by ``factor``.

    Examples
    --------
    >>> p = TimeScaledPath(lambda t: ((t, 0.0, 0.0), (1.0, 0.0, 0.0)), 2.0)
    >>> p(1.0)
    ((0.5, 0.0, 0.0), array([0.5, 0. , 0. ]))
    """

    path: Callable
    factor: float

    def __call__(self, t):
        pose, vel = self.path(t / self.factor)
        return pose, np.asarray(vel, dtype=float) / self.factor

    def samples(self, t):
        """Every sample at once (the wrapped path's own ``samples`` if it has one)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        if hasattr(self.path, "samples"):
            poses, vels = self.path.samples(t / self.factor)
            return poses, np.asarray(vels, dtype=float) / self.factor
        pairs = [self(x) for x in t.tolist()]
        return (np.array([np.asarray(p, dtype=float) for p, _ in pairs]),
                np.array([v for _, v in pairs]))


def _scaled_rate(spec, s: float):
    if callable(spec):
        return lambda t: spec(t / s) / s
    return spec / s


def time_scaled(scenario: ArmScenario, factor: float) -> ArmScenario:
    """The experiment ``factor`` times slower: path, duration, ``t_in``, ``t_out`` and
    model 1's imposed rates scaled, the time step kept.

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> slow = time_scaled(p3r_scenario(Scenario()), 2.0)
    >>> slow.duration, slow.t_in, float(slow.imposed_rate("A", 0.0) / Scenario().v_A)
    (2.0, 0.666, 0.5)
    """
    if not isinstance(scenario, ArmScenario):
        raise ValueError(f"scenario must be an ArmScenario, got {type(scenario).__name__}")
    s = check_scalar(factor, "factor", positive=True, expected="a positive time factor")
    rates = scenario.joint_rates
    if isinstance(rates, Mapping):
        rates = {j: _scaled_rate(v, s) for j, v in rates.items()}
    else:
        rates = _scaled_rate(rates, s)
    return scenario.replace(path=TimeScaledPath(scenario.path, s),
                            duration=scenario.duration * s, t_in=scenario.t_in * s,
                            t_out=scenario.t_out * s, joint_rates=rates)


def worst_ratio(rows: list[dict], kinds=LIMIT_KINDS) -> tuple[float, str, str]:
    """``(ratio, joint, kind)`` of the largest peak-to-limit ratio of
    :func:`~p3rlib.arms.dynamics.limit_ratios` rows (NaN ratios ignored; ``(0, "", "")``
    without any bound).

    Examples
    --------
    >>> worst_ratio([{"joint": "a", "ratio_velocity": 0.5, "ratio_torque": float("nan")},
    ...              {"joint": "b", "ratio_velocity": 1.5, "ratio_torque": 0.2}],
    ...             kinds=("velocity", "torque"))
    (1.5, 'b', 'velocity')
    """
    best = (0.0, "", "")
    for r in rows:
        for k in kinds:
            x = r[f"ratio_{k}"]
            if not math.isnan(x) and x > best[0]:
                best = (float(x), r["joint"], k)
    return best


def _exceeded(rows: list[dict], kinds) -> list[tuple[str, str, float]]:
    return [(r["joint"], k, float(r[f"ratio_{k}"])) for r in rows for k in kinds
            if not math.isnan(r[f"ratio_{k}"]) and r[f"ratio_{k}"] > 1.0]


def _ratios(scenario, method, dynamics, limits):
    return limit_ratios(run_dynamics(simulate_arm(scenario, method, limits=None), dynamics), limits)


def path_demand(scenario: ArmScenario, dynamics: ArmDynamics, limits: ActuatorLimits
                ) -> list[dict]:
    """The limit ratios of the path alone: model 1 for the whole run, nothing switching
    (the task's limit moved out of reach).

    Returns
    -------
    list of dict
        :func:`~p3rlib.arms.dynamics.limit_ratios` rows of that run.

    Examples
    --------
    >>> from p3rlib.arms.actuators import ActuatorLimits
    >>> from p3rlib.arms.dynamics import p3r_dynamics
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario(dt=0.01))
    >>> lim = ActuatorLimits(("A", "B", "C", "D"), velocity=[6, 2, 3, 2], source="made up")
    >>> worst_ratio(path_demand(sc, p3r_dynamics(), lim))[1:]
    ('D', 'velocity')
    """
    never = scenario.replace(clearance_limit=-1e9)
    return _ratios(never, "abrupt", dynamics, limits)


@dataclass(frozen=True)
class TransitionSearch:
    """Outcome of :func:`shortest_transition`.

    Attributes
    ----------
    parameter : str
        ``"t_in"`` or ``"t_out"``.
    value : float
        The shortest time found within the limits (s); NaN when none can be.
    infeasible_below : float
        The longest tried time beyond a limit (s); NaN if ``lo`` was already within.
    binding : tuple
        ``(joint, kind, ratio)`` the run at ``infeasible_below`` exceeded (or, when
        no time can, what the path alone exceeds).
    possible : bool
        False when the path's own demand exceeds a limit.
    reason : str
        Why not, in words (empty when possible).
    evaluations : int
        Simulations run.

    Examples
    --------
    >>> TransitionSearch("t_in", 0.2, 0.19, (), True, "", 7).value
    0.2
    """

    parameter: str
    value: float
    infeasible_below: float
    binding: tuple
    possible: bool
    reason: str
    evaluations: int


def shortest_transition(scenario: ArmScenario, dynamics: ArmDynamics, limits: ActuatorLimits,
                        parameter: str = "t_in", lo: float | None = None,
                        hi: float | None = None, tol: float = 1e-3,
                        kinds=LIMIT_KINDS) -> TransitionSearch:
    """The shortest ``t_in`` or ``t_out`` whose whole smooth run stays within ``limits``.

    First the path's own demand (:func:`path_demand`): if it exceeds a limit, no
    transition time can, and the result says so (``possible=False``). Otherwise a
    bisection between ``lo`` (default ``dt``) and ``hi`` (default a third of the
    run) with one smooth run per trial; a run that fails counts as beyond the
    limits. Like :func:`p3rlib.studies.limits.shortest_t_in`, it assumes that
    inside the bracket a longer transition only lowers the peaks.

    Raises
    ------
    ValueError
        A bad parameter, or a run at ``hi`` that still exceeds a limit (the message
        says which).

    Examples
    --------
    >>> from p3rlib.arms.actuators import ActuatorLimits
    >>> from p3rlib.arms.dynamics import p3r_dynamics
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario(dt=0.01))
    >>> lim = ActuatorLimits(("A", "B", "C", "D"), velocity=[6, 2, 3, 2], source="made up")
    >>> shortest_transition(sc, p3r_dynamics(), lim, lo=0.4, hi=0.2)
    Traceback (most recent call last):
    ...
    ValueError: need lo < hi, got lo = 0.4, hi = 0.2
    """
    if parameter not in ("t_in", "t_out"):
        raise ValueError(f"parameter must be 't_in' or 't_out', got {parameter!r}")
    kinds = tuple(kinds)
    lo = scenario.dt if lo is None else check_scalar(lo, "lo", positive=True)
    hi = scenario.duration / 3 if hi is None else check_scalar(hi, "hi", positive=True)
    if not lo < hi:
        raise ValueError(f"need lo < hi, got lo = {lo}, hi = {hi}")
    count = [1]
    demand = _exceeded(path_demand(scenario, dynamics, limits), kinds)
    if demand:
        words = ", ".join(f"{j} {k} {x:.3g}x" for j, k, x in demand)
        return TransitionSearch(parameter, math.nan, math.nan, tuple(demand), False,
                                f"the path alone exceeds the limits ({words}): no "
                                f"transition time can; slow the path (fit_time_scale)",
                                count[0])

    def beyond(x):
        count[0] += 1
        try:
            rows = _ratios(scenario.replace(**{parameter: float(x)}), "smooth", dynamics,
                           limits)
        except (ValueError, SingularNetworkError) as e:
            return (("run", "failed", math.nan),), str(e)
        return tuple(_exceeded(rows, kinds)), ""

    v_hi, why = beyond(hi)
    if v_hi:
        detail = why or ", ".join(f"{j} {k} {x:.3g}x" for j, k, x in v_hi)
        raise ValueError(f"no {parameter} up to {hi:g} s keeps the run within the limits "
                         f"({detail})")
    v_lo, _ = beyond(lo)
    if not v_lo:
        return TransitionSearch(parameter, float(lo), math.nan, (), True, "", count[0])
    good, bad, v_bad = hi, lo, v_lo
    while good - bad > tol:
        mid = 0.5 * (good + bad)
        v, _ = beyond(mid)
        if v:
            bad, v_bad = mid, v
        else:
            good = mid
    return TransitionSearch(parameter, float(good), float(bad), v_bad, True, "", count[0])


@dataclass(frozen=True)
class TimeScaleFit:
    """Outcome of :func:`fit_time_scale`.

    Attributes
    ----------
    factor : float
        The smallest time factor found within every limit (NaN if none can be).
    infeasible_below : float
        The largest tried factor beyond a limit.
    worst : tuple
        ``(ratio, joint, kind)`` of the run at ``factor`` (at most 1).
    unscaled : tuple
        ``(ratio, joint, kind)`` at factor 1.
    reason : str
        Why no factor can (empty otherwise).
    evaluations : int
        Simulations run.

    Examples
    --------
    >>> TimeScaleFit(1.8, 1.79, (0.99, "j1", "acceleration"), (3.3, "j1", "acceleration"),
    ...              "", 8).worst[1:]
    ('j1', 'acceleration')
    """

    factor: float
    infeasible_below: float
    worst: tuple
    unscaled: tuple
    reason: str
    evaluations: int


def fit_time_scale(scenario: ArmScenario, dynamics: ArmDynamics, limits: ActuatorLimits,
                   method: str = "smooth", tol: float = 0.01, max_factor: float = 20.0,
                   kinds=LIMIT_KINDS) -> TimeScaleFit:
    """The smallest time factor ``s >= 1`` whose :func:`time_scaled` run is within every limit.

    The first guess is the kinematic bound ``max(r_v, r_a^(1/2), r_j^(1/3))`` of the
    ratios at ``s = 1``; it grows until a run is within the limits, then a bisection
    narrows the factor to ``tol`` (relative). Gravity holds the torques up at any
    speed: if the static torques ``tau(q, 0, 0)`` along the unscaled run already
    exceed a limit, no factor can (``factor`` NaN, ``reason`` says so).

    Examples
    --------
    >>> from p3rlib.arms.actuators import ActuatorLimits
    >>> from p3rlib.arms.dynamics import p3r_dynamics
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario(dt=0.01))
    >>> fit_time_scale(sc, p3r_dynamics(), ActuatorLimits(sc.mechanism.arm.joints,
    ...                source="none"), tol=0)
    Traceback (most recent call last):
    ...
    ValueError: tol must be a positive relative tolerance, got 0
    """
    kinds = tuple(kinds)
    if not (isinstance(tol, (int, float)) and tol > 0):
        raise ValueError(f"tol must be a positive relative tolerance, got {tol!r}")
    max_factor = check_scalar(max_factor, "max_factor", positive=True)
    count = [0]

    def ratios_at(s):
        count[0] += 1
        sc = scenario if s == 1.0 else time_scaled(scenario, s)
        r = simulate_arm(sc, method, limits=None)
        return r, worst_ratio(limit_ratios(run_dynamics(r, dynamics), limits), kinds)

    r1, w1 = ratios_at(1.0)
    if w1[0] <= 1.0:
        return TimeScaleFit(1.0, math.nan, w1, w1, "", count[0])
    if "torque" in kinds:
        static = np.abs(dynamics.inverse_dynamics(r1.arm_q, np.zeros_like(r1.arm_q),
                                                  np.zeros_like(r1.arm_q))).max(axis=0)
        over = [(j, float(x / b)) for j, x, b in zip(limits.joints, static, limits.torque,
                                                     strict=True) if x > b]
        if over:
            words = ", ".join(f"{j} {x:.3g}x" for j, x in over)
            return TimeScaleFit(math.nan, math.inf, w1, w1, f"gravity alone exceeds the torque "
                                f"limits on this path ({words}): no time scale can", count[0])
    rows1 = limit_ratios(run_dynamics(r1, dynamics), limits)
    guess = 1.0
    for r in rows1:
        for k, p in (("velocity", 1), ("acceleration", 2), ("jerk", 3)):
            x = r[f"ratio_{k}"]
            if k in kinds and not math.isnan(x):
                guess = max(guess, x ** (1.0 / p))
    bad, good, w_good = 1.0, None, None
    s = guess
    while good is None:
        if s > max_factor:
            return TimeScaleFit(math.nan, bad, w1, w1, f"no factor up to {max_factor:g} keeps "
                                f"the run within the limits", count[0])
        _, w = ratios_at(s)
        if w[0] <= 1.0:
            good, w_good = s, w
        else:
            bad = s
            s *= max(w[0] ** 0.5, 1.0 + tol)
    while good / bad - 1.0 > tol:
        mid = 0.5 * (good + bad)
        _, w = ratios_at(mid)
        if w[0] <= 1.0:
            good, w_good = mid, w
        else:
            bad = mid
    return TimeScaleFit(float(good), float(bad), w_good, w1, "", count[0])
