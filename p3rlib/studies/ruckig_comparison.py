"""The shortest transitions within the limits, against ruckig's time-optimal bound.

:func:`p3rlib.studies.arm_limits.shortest_transition` finds the shortest ``t_in``
(or ``t_out``) whose smooth run keeps every joint within its velocity, acceleration
and jerk limits. The transition's shape is fixed by the method (Sec. 5: a quintic of
the watched coordinate in, a quartic out, the other joints following through the
closure), so it cannot be faster than the fastest motion the limits allow. Ruckig
(Berscheid and Kroeger, 2021) computes that fastest motion: the time-optimal,
jerk-limited trajectory between two states ``(q, qd, qdd)``.

For every transition of a run, this module takes each arm joint's state at the
transition's first and last sample and asks ruckig for the shortest time between
them under that joint's limits, and for all joints arriving together (ruckig's time
synchronisation). Any motion within the limits needs at least that long, so the
ratio ``ours / ruckig`` is at least 1 (up to sampling: the run is checked at its
samples); how far above 1 it is, is what the method's fixed shapes and the tool path
cost. A closed-form necessary time (:func:`necessary_time`) bounds ruckig's from
below, independently of ruckig.

* :func:`transition_windows`: the samples of each transition of a run;
* :func:`ruckig_bounds`: the per-joint and synchronised ruckig times of a run's
  transitions (:class:`RuckigBound`);
* :func:`compare_with_ruckig`: the shortest ``t_in`` and ``t_out`` of a scenario, each
  with its ruckig bounds;
* :func:`p3r_example_limits`: illustrative limits for the P3R, which has none published.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..arms.actuators import ActuatorLimits
from ..arms.dynamics import ArmDynamics
from ..arms.loop import ArmScenario, simulate_arm
from .arm_limits import TransitionSearch, shortest_transition
from .limits import ruckig_duration

__all__ = ["KINEMATIC_KINDS", "TRANSITIONS", "p3r_example_limits", "transition_windows",
           "necessary_time", "RuckigBound", "ruckig_bounds", "compare_with_ruckig",
           "ruckig_rows"]

#: The limits a jerk-limited profile respects (ruckig's), of :data:`LIMIT_KINDS`.
KINEMATIC_KINDS: tuple[str, ...] = ("velocity", "acceleration", "jerk")
#: Transition condition -> the scenario's parameter that sets its duration.
TRANSITIONS: dict[str, str] = {"input_transition": "t_in", "output_transition": "t_out"}


def p3r_example_limits() -> ActuatorLimits:
    """Illustrative limits of the P3R's joints ``A, B, C, D`` (no manufacturer publishes any).

    Velocity and acceleration: the example bounds of notebook 09c and
    ``tests/studies/test_limits.py`` (6 m/s, 2, 3, 2 rad/s; 150 m/s^2, 70, 80,
    10 rad/s^2). Jerk: 4000 m/s^3 for the carriage, 2000, 2000 and 300 rad/s^3 for
    the revolute joints, chosen here so that a jerk bound can decide ``t_out``
    (illustrative, like the others).

    Examples
    --------
    >>> p3r_example_limits().bound("D", "jerk")
    300.0
    """
    return ActuatorLimits(("A", "B", "C", "D"), velocity=(6.0, 2.0, 3.0, 2.0),
                          acceleration=(150.0, 70.0, 80.0, 10.0),
                          jerk=(4000.0, 2000.0, 2000.0, 300.0),
                          source="illustrative, not published: notebook 09c's example "
                                 "velocity and acceleration bounds, jerk bounds of "
                                 "p3rlib.studies.ruckig_comparison")


def transition_windows(result) -> list[tuple[str, int, int]]:
    """``(condition, first sample, last sample)`` of every transition of an arm run.

    A transition runs from the sample where its condition starts to the sample where
    the next condition starts (the run's last sample if none does).

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> r = simulate_arm(p3r_scenario(Scenario(dt=0.01)), "smooth")
    >>> [(c, round(float(r.t[i]), 2), round(float(r.t[k]), 2))
    ...  for c, i, k in transition_windows(r)]
    [('input_transition', 0.28, 0.62), ('output_transition', 0.76, 0.8)]
    """
    t = np.asarray(result.t, dtype=float)
    starts = [(int(np.argmin(np.abs(t - x))), c) for x, c, _ in result.transitions]
    out = []
    for k, (i, c) in enumerate(starts):
        if c in TRANSITIONS:
            out.append((c, i, starts[k + 1][0] if k + 1 < len(starts) else len(t) - 1))
    return out


def necessary_time(start, end, v_max, a_max, j_max) -> np.ndarray:
    """Closed-form lower bound on the time of any move from ``start`` to ``end`` within
    the bounds: ``max(|dq| / v_max, |dqd| / a_max, |dqdd| / j_max)`` per joint.

    Each term holds because the change of a quantity is at most its rate's bound times
    the time. Ruckig's time optimum is at least this long.

    Parameters
    ----------
    start, end : array_like, shape (n, 3)
        ``(q, qd, qdd)`` of each joint.
    v_max, a_max, j_max : array_like, shape (n,)

    Examples
    --------
    >>> necessary_time([(0, 0, 0)], [(1, 0.5, 0)], [2.0], [4.0], [16.0]).tolist()
    [0.5]
    """
    d = np.abs(np.asarray(end, dtype=float) - np.asarray(start, dtype=float)).reshape(-1, 3)
    bounds = np.column_stack([np.asarray(b, dtype=float).reshape(-1)
                              for b in (v_max, a_max, j_max)])
    return (d / bounds).max(axis=1)


@dataclass(frozen=True, eq=False)
class RuckigBound:
    """One transition of a run against ruckig's time-optimal bound (:func:`ruckig_bounds`).

    Attributes
    ----------
    condition : str
        ``"input_transition"`` or ``"output_transition"``.
    joints : tuple of str
        The arm's joints.
    ours : float
        The transition's duration in the run (s): from its first to its last sample.
    start, end : numpy.ndarray, shape (n, 3)
        Each joint's ``(q, qd, qdd)`` at those samples.
    ruckig : numpy.ndarray, shape (n,)
        Each joint's shortest time between them within its limits (s).
    synchronized : float
        The shortest time for all joints arriving together (s), at least the largest
        of :attr:`ruckig`.
    necessary : numpy.ndarray, shape (n,)
        :func:`necessary_time` per joint (s), at most :attr:`ruckig`.
    searched : float
        The value :func:`~p3rlib.studies.arm_limits.shortest_transition` found for
        the transition's parameter (NaN when the run was given, not searched).

    Examples
    --------
    >>> b = RuckigBound("input_transition", ("a",), 0.5, np.zeros((1, 3)), np.ones((1, 3)),
    ...                 np.array([0.25]), 0.25, np.array([0.1]))
    >>> b.ratio.tolist(), b.synchronized_ratio
    ([2.0], 2.0)
    """

    condition: str
    joints: tuple
    ours: float
    start: np.ndarray
    end: np.ndarray
    ruckig: np.ndarray
    synchronized: float
    necessary: np.ndarray
    searched: float = math.nan

    @property
    def parameter(self) -> str:
        """``"t_in"`` or ``"t_out"``: the scenario's parameter of this transition."""
        return TRANSITIONS[self.condition]

    @property
    def ratio(self) -> np.ndarray:
        """``ours / ruckig`` per joint (inf for a joint ruckig moves in no time)."""
        with np.errstate(divide="ignore"):
            return self.ours / self.ruckig

    @property
    def synchronized_ratio(self) -> float:
        """``ours / synchronized``: against all joints arriving together."""
        return self.ours / self.synchronized if self.synchronized > 0 else math.inf


def _check_limits(result, limits) -> ActuatorLimits:
    if not isinstance(limits, ActuatorLimits):
        raise ValueError(f"limits must be an ActuatorLimits, got {type(limits).__name__}")
    joints = tuple(result.scenario.mechanism.arm.joints)
    if tuple(limits.joints) != joints:
        raise ValueError(f"the limits are for joints {list(limits.joints)}, the run has "
                         f"{list(joints)}")
    return limits


def ruckig_bounds(result, limits: ActuatorLimits) -> list[RuckigBound]:
    """Every transition of an arm run against ruckig's time optimum under ``limits``.

    Parameters
    ----------
    result : Result
        A run of :func:`~p3rlib.arms.loop.simulate_arm` (smooth: an abrupt run has no
        transitions).
    limits : ActuatorLimits
        Of the run's arm joints; only velocity, acceleration and jerk count (``inf``
        where none is given).

    Returns
    -------
    list of RuckigBound

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> r = simulate_arm(p3r_scenario(Scenario(dt=0.01)), "smooth")
    >>> [b.condition for b in ruckig_bounds(r, p3r_example_limits())]
    ['input_transition', 'output_transition']
    """
    lim = _check_limits(result, limits)
    idx = result.scenario.mechanism.arm_index
    states = np.stack([result.arm_q, result.arm_qd, np.asarray(result.qdd)[:, idx]], axis=2)
    out = []
    for cond, i, k in transition_windows(result):
        s, e = states[i], states[k]
        v, a, j = lim.velocity, lim.acceleration, lim.jerk
        each = np.array([ruckig_duration(s[m], e[m], v[m], a[m], j[m]) for m in range(len(s))])
        out.append(RuckigBound(cond, tuple(lim.joints), float(result.t[k] - result.t[i]),
                               s, e, each, ruckig_duration(s, e, v, a, j),
                               necessary_time(s, e, v, a, j)))
    return out


def compare_with_ruckig(scenario: ArmScenario, dynamics: ArmDynamics, limits: ActuatorLimits,
                        parameters=("t_in", "t_out"), lo: float | None = None,
                        hi: float | None = None, tol: float = 1e-3
                        ) -> tuple[list[RuckigBound], list[TransitionSearch]]:
    """The shortest ``t_in`` and ``t_out`` within the velocity, acceleration and jerk limits,
    each against ruckig's time optimum for the same boundary states.

    For each parameter, :func:`~p3rlib.studies.arm_limits.shortest_transition`
    (kinds :data:`KINEMATIC_KINDS`; the other transition time as the scenario has
    it), then the smooth run at the time found, and :func:`ruckig_bounds` of its
    transition of that parameter.

    Returns
    -------
    bounds : list of RuckigBound
        One per parameter, with :attr:`RuckigBound.searched` set.
    searches : list of TransitionSearch
        The searches themselves.

    Raises
    ------
    ValueError
        When the path alone exceeds a limit (no transition time can: slow it first,
        :func:`~p3rlib.studies.arm_limits.fit_time_scale`), and as
        :func:`~p3rlib.studies.arm_limits.shortest_transition`.

    Examples
    --------
    >>> from p3rlib.arms.dynamics import p3r_dynamics
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> compare_with_ruckig(p3r_scenario(Scenario(dt=0.01)), p3r_dynamics(),
    ...                     p3r_example_limits(), parameters=("t_mid",))
    Traceback (most recent call last):
    ...
    ValueError: parameters must be among ['t_in', 't_out'], got ('t_mid',)
    """
    parameters = tuple(parameters)
    if not parameters or any(p not in TRANSITIONS.values() for p in parameters):
        raise ValueError(f"parameters must be among {list(TRANSITIONS.values())}, got "
                         f"{parameters!r}")
    bounds, searches = [], []
    for p in parameters:
        s = shortest_transition(scenario, dynamics, limits, p, lo=lo, hi=hi, tol=tol,
                                kinds=KINEMATIC_KINDS)
        if not s.possible:
            raise ValueError(s.reason)
        run = simulate_arm(scenario.replace(**{p: s.value}), "smooth", limits=None)
        mine = [b for b in ruckig_bounds(run, limits) if b.parameter == p]
        if not mine:
            raise ValueError(f"the smooth run at {p} = {s.value:g} s has no "
                             f"{p} transition")
        b = mine[0]
        bounds.append(RuckigBound(b.condition, b.joints, b.ours, b.start, b.end, b.ruckig,
                                  b.synchronized, b.necessary, float(s.value)))
        searches.append(s)
    return bounds, searches


def ruckig_rows(bounds: list[RuckigBound], arm: str = "") -> list[dict]:
    """Table rows: per transition and joint, our time, ruckig's, their ratio, the
    necessary time; and a row ``"all"`` for the synchronised bound.

    Examples
    --------
    >>> b = RuckigBound("output_transition", ("a",), 0.5, np.zeros((1, 3)),
    ...                 np.ones((1, 3)), np.array([0.25]), 0.25, np.array([0.1]))
    >>> [(r["joint"], r["ratio"]) for r in ruckig_rows([b], "x")]
    [('a', 2.0), ('all', 2.0)]
    """
    rows = []
    for b in bounds:
        base = {"arm": arm, "transition": b.parameter, "ours": b.ours}
        for m, j in enumerate(b.joints):
            rows.append({**base, "joint": j, "ruckig": float(b.ruckig[m]),
                         "ratio": float(b.ratio[m]), "necessary": float(b.necessary[m])})
        rows.append({**base, "joint": "all", "ruckig": b.synchronized,
                     "ratio": b.synchronized_ratio, "necessary": float(b.necessary.max())})
    return rows
