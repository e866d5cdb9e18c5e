"""Switching policies for any secondary task: which condition is in force (Sec. 4.3, 5).

A :class:`Condition` says which Davies model runs and what it imposes: model 1
imposes the arm joints of its primaries (the P3R's carriage at ``v_A``) and only
watches the secondary task; model 2 imposes the task's coordinate (held in avoid
collision, along a quintic or a quartic in the transitions). A policy looks at the
state at ``t_k`` and returns the condition for the step from ``t_k`` to ``t_k+1``:

* :class:`AbruptPolicy` (Sec. 4.3): monitoring until the coordinate reaches its
  limit while approaching, then avoid collision until model 1 would move away again;
* :class:`SmoothPolicy` (Sec. 5): the four conditions, with the input quintic and
  the output quartic, either trigger and either output end.

The only thing a policy needs to know of the robot is where the watched coordinate
is in the joint vector: a :class:`TaskCoordinate`, ``s = sign * (q[index] -
offset)``. For a clearance it is the prismatic joint of the distance chain (the
P3R's ``pr``, index 5 of Eq. 9); for a joint-limit margin it is the arm joint itself,
with the limit as offset and ``sign = -1`` for an upper limit. The P3R's policies
(:mod:`p3rlib.p3r.policy`) are these with the coordinate fixed to ``pr``.

A time loop (:func:`p3rlib.arms.loop.simulate_arm`,
:func:`p3rlib.p3r.simulation.simulate`) asks the policy once a step; everything that
decides lives here. What a policy reads of the run (its argument ``run``) is the
protocol :class:`PolicyRun`: ``t`` (sample times), ``dt``, ``qd`` (the rates so far,
one row per sample), ``monitor`` (model 1's rate of the coordinate at each sample)
and, for the matched output quartic, ``matched_quartic(q, k, start, guess,
rates=...)``.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..kinematics.screws import check_scalar, describe_value
from . import switching as sw

__all__ = ["PolicyRun", "TaskCoordinate", "Condition", "SwitchingPolicy", "AbruptPolicy",
           "SmoothPolicy",
           "TRIGGERS", "OUTPUT_ENDS", "history_breaks", "dip_margin_next", "may_change",
           "next_deferring_matched"]

#: When the smooth method starts the input transition: at the limit (Sec. 5), or
#: early enough that the quintic does not dip below it.
TRIGGERS: tuple[str, ...] = ("limit", "anticipate")
#: Where the output quartic takes model 1's rate and acceleration: at its own end
#: (Sec. 5 read literally, solved by iteration) or at the exit instant.
OUTPUT_ENDS: tuple[str, ...] = ("matched", "exit")


@runtime_checkable
class PolicyRun(Protocol):
    """What a policy reads of the run it decides for (the ``run`` of :meth:`SwitchingPolicy.next`).

    Every backend of the time loop is one (:class:`p3rlib.arms.loop.Backend`); a
    namespace with the same attributes serves for the policies that need no matched
    quartic (the batches' views, the doctests below).

    Attributes
    ----------
    t : sequence of float
        The sample times in s.
    dt : float
        The time step in s.
    qd : numpy.ndarray, shape (n, joints)
        The rates in force at the samples so far (rows up to ``k - 1`` are read).
    monitor : numpy.ndarray, shape (n,)
        Model 1's rate of the watched coordinate at the samples so far (up to ``k``).

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.arms.loop import ArmStepper
    >>> from p3rlib.p3r import Scenario
    >>> isinstance(ArmStepper(p3r_scenario(Scenario(duration=0.01))), PolicyRun)
    True
    """

    t: object
    dt: float
    qd: object
    monitor: object

    def matched_quartic(self, q, k: int, start, guess, iterations: int = 25,
                        tol: float = 1e-10, rates=None) -> sw.Transition:
        """The output quartic whose end rate and acceleration equal model 1's there."""


@dataclass(frozen=True)
class TaskCoordinate:
    """Where a secondary task's coordinate is in the joint vector: ``sign * (q[index] - offset)``.

    Attributes
    ----------
    index : int
        Position of the joint that carries the coordinate: the prismatic joint of a
        distance chain (the clearance), or the arm joint of a joint-limit margin.
    sign : float
        ``+1`` or ``-1`` (an upper limit: the margin grows as the joint decreases).
    offset : float
        Subtracted before the sign: ``0`` for a clearance, the limit for a margin.

    Examples
    --------
    The margin of a joint from its upper limit 2.9 rad, the joint at index 3:

    >>> c = TaskCoordinate(3, -1.0, 2.9)
    >>> c.value([0.0, 0.0, 0.0, 2.5]), c.rate([0.0, 0.0, 0.0, 0.2])
    (0.3999999999999999, -0.2)
    >>> c.joint_value(0.4), c.joint_rate(-0.2)
    (2.5, 0.2)
    """

    index: int
    sign: float = 1.0
    offset: float = 0.0

    def __post_init__(self):
        try:
            i = -1 if isinstance(self.index, bool) else operator.index(self.index)
        except TypeError:
            i = -1
        if i < 0:
            raise ValueError(f"index must be a joint position (an integer >= 0), "
                             f"got {describe_value(self.index)}")
        if isinstance(self.sign, bool) or self.sign not in (1, -1):
            raise ValueError(f"sign must be +1 or -1, got {describe_value(self.sign)}")
        object.__setattr__(self, "index", i)
        object.__setattr__(self, "sign", float(self.sign))
        object.__setattr__(self, "offset", check_scalar(self.offset, "offset"))

    @classmethod
    def of(cls, coordinate) -> TaskCoordinate:
        """``coordinate`` as a :class:`TaskCoordinate` (an int is an index, sign +1).

        Examples
        --------
        >>> TaskCoordinate.of(5)
        TaskCoordinate(index=5, sign=1.0, offset=0.0)
        """
        if isinstance(coordinate, TaskCoordinate):
            return coordinate
        return cls(coordinate)

    def value(self, q) -> float:
        """The coordinate in the joint vector ``q`` (a list or an array)."""
        return self.sign * (q[self.index] - self.offset)

    def rate(self, qd) -> float:
        """The coordinate's rate in the joint rates ``qd``."""
        return self.sign * qd[self.index]

    def joint_value(self, value: float) -> float:
        """The joint displacement that puts the coordinate on ``value``."""
        return self.offset + self.sign * value

    def joint_rate(self, rate: float) -> float:
        """The joint rate that gives the coordinate the rate ``rate``."""
        return self.sign * rate


@dataclass(frozen=True)
class Condition:
    """One of the four conditions of Sec. 5 and the motion it imposes.

    Attributes
    ----------
    name : str
        One of :data:`p3rlib.arms.switching.CONDITIONS`.
    transition : Transition or None
        The quintic or quartic of an input or output transition.
    hold : float or None
        The coordinate held in avoid collision (the clearance, m).

    Examples
    --------
    >>> Condition(sw.MONITORING).model, Condition(sw.AVOID_COLLISION, hold=0.8).model
    (1, 2)
    >>> Condition(sw.AVOID_COLLISION, hold=0.8).clearance_target(0.5)
    0.8
    """

    name: str
    transition: sw.Transition | None = None
    hold: float | None = None

    @property
    def model(self) -> int:
        """The Davies model in use: 1 in monitoring, 2 otherwise."""
        return 1 if self.name == sw.MONITORING else 2

    def clearance_rate(self, t: float) -> float:
        """Rate of the coordinate model 2 imposes at ``t`` (m/s): 0 while holding."""
        if self.name == sw.AVOID_COLLISION:
            return 0.0
        return self.transition.at(t)[1]

    def clearance_target(self, t: float) -> float:
        """Value model 2 puts the coordinate (the clearance ``q_pr``) on at ``t`` (m).

        The input quintic is clamped after its end (it ends at rest on the limit,
        which avoid collision then holds). The output quartic is continued past its
        end: when ``t_out`` is not a multiple of ``dt`` the last step overshoots the
        end, and clamping there would freeze the coordinate for a fraction of a step
        (a spurious kink); the continued quartic agrees with model 1 to third order.
        """
        if self.name == sw.AVOID_COLLISION:
            return self.hold
        p = self.transition
        return p.polynomial.value(t, clamp=p.kind == "quintic" or t <= p.t_end)


MONITORING = Condition(sw.MONITORING)


def history_breaks(old: Condition, new: Condition) -> bool:
    """Whether the joint rates jump where the condition changes from ``old`` to ``new``.

    They jump at a change of model that no transition polynomial bridges: the abrupt
    method's switches (Sec. 4.3). There the rates before the switch are no history
    of the model after it, and the predictor of Eq. (8) starts again
    (:func:`~p3rlib.kinematics.integration.adams_ready`, with ``since`` moved to the
    sample of the switch). The smooth method's changes of model start or end a
    transition whose rate and acceleration continue model 1's (Sec. 5), so its rates
    stay a history across them. Every engine asks this one function.

    Examples
    --------
    >>> history_breaks(MONITORING, Condition(sw.AVOID_COLLISION, hold=0.8))
    True
    >>> p = sw.quintic(0.3, 0.3, (0.9, -0.2, 0.0), (0.8, 0.0, 0.0))
    >>> history_breaks(MONITORING, Condition(sw.INPUT_TRANSITION, p))
    False

    Several tasks at once (:class:`p3rlib.arms.multitask.TaskConditions`, whose
    ``parts`` are one condition per task): the rates jump when any task's do.
    """
    parts = getattr(new, "parts", None)
    if parts is not None:
        return any(history_breaks(o, n) for o, n in zip(old.parts, parts, strict=True))
    return (old.model != new.model and old.transition is None
            and new.transition is None)


def dip_margin_next(gap, rate, acceleration, dt: float, t_in):
    """How far the input quintic started one step from now stays above the limit (m).

    The coordinate one step ahead is predicted by its Taylor terms (``gap``, ``rate``
    and ``acceleration`` now), and :func:`~p3rlib.arms.switching.undershoot_margin`
    measures the quintic from there: negative means it would dip below the limit. The
    anticipating trigger fires on a negative margin (:meth:`SmoothPolicy.decide`).
    Floats, or arrays of one entry per run (the batches' form).

    Examples
    --------
    >>> dip_margin_next(0.05, -0.9, 4.2, 0.001, 0.333) < 0
    True
    >>> dip_margin_next(np.array([0.05, 0.5]), -0.9, 4.2, 0.001, 0.333).round(3).tolist()
    [-0.469, 0.499]
    """
    gap1 = gap + dt * (rate + 0.5 * dt * acceleration)
    rate1 = rate + dt * acceleration
    if isinstance(gap1, np.ndarray):
        return sw.undershoot_margins(gap1, rate1, acceleration, t_in)
    return sw.undershoot_margin(gap1, rate1, acceleration, t_in)


def may_change(code, monitor, x, limit, t, t_end, dips=None):
    """The runs whose condition may change at their ``t_k``: a superset of the policies' changes.

    :meth:`AbruptPolicy.next` and :meth:`SmoothPolicy.decide` change nothing anywhere
    else, so a batch of runs asks the policy only for these (arrays, one entry per run):

    * monitoring, model 1 bringing the coordinate down (``monitor < 0``) and the
      coordinate ``x`` at or below ``limit``, or the run in ``dips`` (the anticipating
      trigger's margin at or near zero);
    * avoid collision with model 1 moving away (``monitor > 0``);
    * a transition at its end (``t >= t_end - END_TOL``).

    Parameters
    ----------
    code : numpy.ndarray of int
        Each run's condition (:data:`~p3rlib.arms.switching.CODES`).
    monitor, x, limit, t, t_end : numpy.ndarray
        Model 1's rate of the coordinate, the coordinate, its limit, the sample time and
        the end of the run's transition (``inf`` without one).
    dips : numpy.ndarray of bool, optional

    Examples
    --------
    >>> codes = np.array([sw.CODES[sw.MONITORING], sw.CODES[sw.AVOID_COLLISION]])
    >>> may_change(codes, np.array([-0.1, -0.1]), np.array([0.79, 0.8]), 0.8, 0.3,
    ...            np.array([np.inf, np.inf])).tolist()
    [True, False]
    """
    c = sw.CODES
    near = x <= limit
    if dips is not None:
        near = near | dips
    return (((code == c[sw.MONITORING]) & (monitor < 0) & near)
            | ((code == c[sw.AVOID_COLLISION]) & (monitor > 0))
            | (((code == c[sw.INPUT_TRANSITION]) | (code == c[sw.OUTPUT_TRANSITION]))
               & (t >= t_end - sw.END_TOL)))


class SwitchingPolicy:
    """Decides the condition of each step from the state at ``t_k``.

    Subclasses implement :meth:`next`; :attr:`method` names them in results.

    Examples
    --------
    >>> AbruptPolicy(0.8, coordinate=5).start().name
    'monitoring'
    """

    method = ""

    def start(self) -> Condition:
        """The condition at ``t = 0``: monitoring."""
        return MONITORING

    def next(self, cond: Condition, k: int, q, monitor_rate: float, run) -> Condition:
        """The condition for the step from sample ``k``; ``cond`` itself when unchanged.

        Parameters
        ----------
        cond : Condition
            The condition of the previous step.
        k : int
            Sample index.
        q : numpy.ndarray or list
            Joint vector at ``t_k``.
        monitor_rate : float
            Rate of the coordinate model 1 gives at ``t_k``: the exit test.
        run
            The time loop, for the rate history and to look ahead (see the module
            docstring for what it must have).
        """
        raise NotImplementedError


def _limit(value) -> float:
    return check_scalar(value, "clearance_limit")


class AbruptPolicy(SwitchingPolicy):
    """Sec. 4.3: switch models at the limit and back when model 1 moves away.

    Parameters
    ----------
    clearance_limit : float
        The limit ``q_lim`` of the coordinate (a clearance in m, or a margin).
    coordinate : int or TaskCoordinate
        Where the coordinate is in the joint vector (keyword only).

    Examples
    --------
    >>> p = AbruptPolicy(0.8, coordinate=1)
    >>> p.method, p.next(MONITORING, 0, [0.0, 0.79], -0.1, None).name
    ('abrupt', 'avoid_collision')
    """

    method = "abrupt"

    def __init__(self, clearance_limit: float, *, coordinate):
        self.clearance_limit = _limit(clearance_limit)
        self.coordinate = TaskCoordinate.of(coordinate)
        c = self.coordinate
        self._watch = (c.index, c.sign, c.offset)

    def next(self, cond, k, q, monitor_rate, run):
        """Monitoring -> avoid collision (hold the coordinate reached) -> monitoring."""
        if cond.name == sw.MONITORING:
            i, s, o = self._watch
            x = s * (q[i] - o)
            if monitor_rate < 0 and x <= self.clearance_limit:
                return Condition(sw.AVOID_COLLISION, hold=x)
        elif cond.name == sw.AVOID_COLLISION and monitor_rate > 0:
            return MONITORING
        return cond


class SmoothPolicy(SwitchingPolicy):
    """Sec. 5: monitoring, input quintic, avoid collision, output quartic.

    Parameters
    ----------
    clearance_limit, t_in, t_out : float
        ``q_lim`` (m, or the margin's unit) and the two transition times (s).
    trigger : {"limit", "anticipate"}
        Start the input transition at the limit (the paper), or one step before
        the quintic started from the current state would dip below it.
    output_end : {"matched", "exit"}
        End rate and acceleration of the quartic: solved so that they equal model
        1's at the end of the transition, or model 1's at the exit instant.
    coordinate : int or TaskCoordinate
        Where the coordinate is in the joint vector (keyword only).

    Raises
    ------
    ValueError
        A limit that is not finite, a transition time that is not positive, or an
        unknown trigger or output end.

    Examples
    --------
    >>> p = SmoothPolicy(0.8, 0.333, 0.033, coordinate=5)
    >>> p.method, p.trigger, p.output_end
    ('smooth', 'limit', 'matched')
    >>> SmoothPolicy(0.8, 0.333, 0.033, trigger="early", coordinate=5)
    Traceback (most recent call last):
    ...
    ValueError: trigger must be 'limit' or 'anticipate', got 'early'
    """

    method = "smooth"

    def __init__(self, clearance_limit: float, t_in: float, t_out: float,
                 trigger: str = "limit", output_end: str = "matched", *, coordinate):
        self.clearance_limit = _limit(clearance_limit)
        self.t_in = check_scalar(t_in, "t_in", positive=True, expected="a positive time in s")
        self.t_out = check_scalar(t_out, "t_out", positive=True,
                                  expected="a positive time in s")
        if trigger not in TRIGGERS:
            raise ValueError(f"trigger must be 'limit' or 'anticipate', got {trigger!r}")
        if output_end not in OUTPUT_ENDS:
            raise ValueError(f"output_end must be 'matched' or 'exit', got {output_end!r}")
        self.trigger, self.output_end = trigger, output_end
        self.coordinate = TaskCoordinate.of(coordinate)
        c = self.coordinate
        self._watch = (c.index, c.sign, c.offset)

    def next(self, cond, k, q, monitor_rate, run):
        """The four-condition cycle of Sec. 5: :meth:`decide`, then :meth:`enter`."""
        name = self.decide(cond, k, q, monitor_rate, run)
        return cond if name == cond.name else self.enter(name, cond, k, q, monitor_rate, run)

    def decide(self, cond, k, q, monitor_rate, run) -> str:
        """The name of the condition for the step from sample ``k`` (the state machine).

        * monitoring -> input transition: model 1 brings the coordinate down
          (``monitor_rate < 0``) and it is at or below the limit (or, with
          ``trigger="anticipate"``, the quintic started one step later would dip
          below it);
        * input transition -> avoid collision: the quintic has ended;
        * avoid collision -> output transition: model 1 would move away
          (``monitor_rate > 0``);
        * output transition -> monitoring: the quartic has ended.

        A transition has ended at ``t_k >= t_end - END_TOL`` (1e-9 s): the sample times are
        multiples of ``dt`` computed in floating point.

        Examples
        --------
        >>> from types import SimpleNamespace
        >>> run = SimpleNamespace(t=[0.0], dt=0.01, qd=None)
        >>> SmoothPolicy(0.8, 0.333, 0.033, coordinate=1).decide(MONITORING, 0, [0.0, 0.75],
        ...                                                      -0.1, run)
        'input_transition'
        """
        name, t = cond.name, run.t[k]
        if name == sw.MONITORING:
            v0 = monitor_rate
            if v0 < 0:
                i, s, o = self._watch
                x = s * (q[i] - o)
                if x <= self.clearance_limit or (self.trigger == "anticipate" and self._dips_next(
                        x, v0, (v0 - s * run.qd[k - 1, i]) / run.dt if k else 0.0, run.dt)):
                    return sw.INPUT_TRANSITION
        elif name == sw.AVOID_COLLISION:
            if monitor_rate > 0:
                return sw.OUTPUT_TRANSITION
        elif t >= cond.transition.t_end - sw.END_TOL:
            return sw.AVOID_COLLISION if name == sw.INPUT_TRANSITION else sw.MONITORING
        return name

    def enter(self, name: str, cond: Condition, k: int, q, monitor_rate: float, run
              ) -> Condition:
        """The :class:`Condition` ``name`` that follows ``cond`` from sample ``k``.

        * input transition: the quintic from the coordinate, model 1's rate and its
          backward-difference acceleration at ``t_k`` to rest on the limit after
          ``t_in``;
        * avoid collision: hold the coordinate where the quintic of ``cond`` is at
          ``t_k`` (its end, on the limit), or the value reached when ``cond`` has no
          transition;
        * output transition: the quartic from the held coordinate and the last
          rates of model 2, ending on model 1's rate and acceleration (``matched``:
          at the end of the transition, ``run.matched_quartic``; ``exit``: at the
          exit instant);
        * monitoring: model 1 again.

        Examples
        --------
        >>> import numpy as np
        >>> from types import SimpleNamespace
        >>> run = SimpleNamespace(t=np.arange(3) * 0.1, dt=0.1, qd=np.array([[0.0, -0.2]] * 3))
        >>> c = SmoothPolicy(0.8, 0.3, 0.03, coordinate=1).enter(
        ...     "input_transition", MONITORING, 2, [0.0, 0.8], -0.2, run)
        >>> c.transition.kind, c.transition.at(0.2), round(c.transition.at(0.5)[0], 12)
        ('quintic', (0.8, -0.2, 0.0), 0.8)
        """
        t, dt, qd = run.t, run.dt, run.qd
        i, s, o = self._watch
        if name == sw.INPUT_TRANSITION:
            v0 = monitor_rate
            a0 = (v0 - s * qd[k - 1, i]) / dt if k else 0.0
            return Condition(sw.INPUT_TRANSITION, sw.quintic(
                t[k], self.t_in, (s * (q[i] - o), v0, a0), (self.clearance_limit, 0.0, 0.0)))
        if name == sw.AVOID_COLLISION:
            hold = cond.transition.at(t[k])[0] if cond.transition is not None \
                else s * (q[i] - o)
            return Condition(sw.AVOID_COLLISION, hold=hold)
        if name == sw.OUTPUT_TRANSITION:
            start, guess = self.output_boundary(k, q, run)
            if self.output_end == "matched":
                poly = run.matched_quartic(q, k, start, guess,
                                           rates=qd[k - 3:k] if k >= 3 else None)
            else:
                poly = sw.quartic(t[k], self.t_out, start, guess)
            return Condition(sw.OUTPUT_TRANSITION, poly)
        return MONITORING

    def output_boundary(self, k: int, q, run) -> tuple[tuple, tuple]:
        """Start ``(q, qd, qdd)`` of the output quartic at sample ``k``, and its end guess.

        The start is the held coordinate with the last rate of model 2 and its
        backward-difference acceleration. With ``output_end="exit"`` the end
        ``(qd, qdd)`` is model 1's rate at ``t_k`` and its backward difference ``a``
        (the exit instant's). With ``"matched"`` that is only the fixed point's first
        candidate, and it is carried to the quartic's end: ``(qd + a t_out, a)``, the
        rate model 1 has there to first order. The exit instant's own rate would not
        do: the exit test has just crossed zero (``qd`` about 0, ``a > 0``), and a
        quartic from rest on the hold to ``(qd, a)`` moves the coordinate by
        ``qd t_out / 2 - a t_out**2 / 12``, inside the limit once ``a t_out > 6 qd``
        (a long ``t_out`` takes it far in, where the look-ahead's circuits may not
        close); the carried end moves it by ``qd t_out / 2 + 5 a t_out**2 / 12 > 0``.

        Examples
        --------
        >>> import numpy as np
        >>> from types import SimpleNamespace
        >>> run = SimpleNamespace(dt=0.5, qd=np.zeros((3, 2)), monitor=np.array([0.0, 0.1, 0.2]))
        >>> SmoothPolicy(0.8, 0.333, 0.25, output_end="exit",
        ...              coordinate=1).output_boundary(2, [0.0, 0.8], run)
        ((0.8, 0.0, 0.0), (0.2, 0.2))
        >>> SmoothPolicy(0.8, 0.333, 0.25, coordinate=1).output_boundary(2, [0.0, 0.8], run)
        ((0.8, 0.0, 0.0), (0.25, 0.2))
        """
        dt, qd, mon = run.dt, run.qd, run.monitor
        i, s, o = self._watch
        v0 = float(s * qd[k - 1, i])
        a0 = float((v0 - s * qd[k - 2, i]) / dt) if k > 1 else 0.0
        v1, a1 = float(mon[k]), float((mon[k] - mon[k - 1]) / dt)
        if self.output_end == "matched":
            v1 += a1 * self.t_out
        return (float(s * (q[i] - o)), v0, a0), (v1, a1)

    def _dips_next(self, clearance, rate, acc, dt):
        """Would the input quintic started one step from now dip below the limit?
        (:func:`dip_margin_next`)"""
        return dip_margin_next(clearance - self.clearance_limit, rate, acc, dt,
                               self.t_in) < 0.0


def next_deferring_matched(policy: SwitchingPolicy, cond: Condition, k: int, q, monitor_rate,
                           run):
    """``policy.next``, but with the matched output quartic's fixed point left to the caller.

    A lock-step batch cannot run one run's transition again and again inside a step
    (:func:`~p3rlib.arms.loop.matched_quartic` does that serially): it starts the
    fixed point iteration instead and evaluates each candidate as the run goes on.
    This is the one place where the decision and the entering of a condition are
    taken apart for that.

    Returns
    -------
    condition : Condition
        What ``policy.next`` gives; for a matched output transition, the quartic of
        the iteration's first candidate.
    probe : tuple or None
        ``(iterates, start)`` for a matched output transition: the
        :func:`~p3rlib.arms.switching.matched_end_iterates` generator (its first
        candidate taken) and the quartic's start ``(q, qd, qdd)``; None otherwise.

    Examples
    --------
    >>> cond, probe = next_deferring_matched(AbruptPolicy(0.8, coordinate=1), MONITORING, 0,
    ...                                      [0.0, 0.79], -0.1, None)
    >>> cond.name, probe
    ('avoid_collision', None)
    """
    if not (isinstance(policy, SmoothPolicy) and policy.output_end == "matched"):
        return policy.next(cond, k, q, monitor_rate, run), None
    name = policy.decide(cond, k, q, monitor_rate, run)
    if name == cond.name:
        return cond, None
    if name != sw.OUTPUT_TRANSITION:
        return policy.enter(name, cond, k, q, monitor_rate, run), None
    start, guess = policy.output_boundary(k, q, run)
    t_k = float(run.t[k])
    it = sw.matched_end_iterates(guess, t_k, run.dt)
    first = sw.quartic(t_k, policy.t_out, start, next(it))
    return Condition(sw.OUTPUT_TRANSITION, first), (it, start)
