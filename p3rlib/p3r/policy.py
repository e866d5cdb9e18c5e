"""Switching policies: which condition is in force, and what it imposes (Sec. 4.3 and 5).

A :class:`Condition` says which Davies model runs and which primary it drives:
model 1 imposes the carriage velocity ``v_A`` (monitoring), model 2 imposes the
clearance ``q_pr`` (held in avoid collision, along a quintic or quartic in the
transitions). A policy looks at the state at ``t_k`` and returns the condition
for the step from ``t_k`` to ``t_k+1``:

* :class:`AbruptPolicy` (Sec. 4.3): monitoring until the clearance reaches the
  limit while approaching, then avoid collision until model 1 would move the
  elbow away again;
* :class:`SmoothPolicy` (Sec. 5): the four conditions, with the input quintic
  and the output quartic, either trigger and either output end.

The time loop (:func:`p3rlib.p3r.simulation.simulate`) asks the policy once a
step; everything that decides lives here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from . import switching as sw
from .robot import JOINTS

if TYPE_CHECKING:  # pragma: no cover - types only
    from .simulation import Stepper

__all__ = ["Condition", "SwitchingPolicy", "AbruptPolicy", "SmoothPolicy", "policy_for"]

_PR = JOINTS.index("pr")


@dataclass(frozen=True)
class Condition:
    """One of the four conditions of Sec. 5 and the motion it imposes.

    Attributes
    ----------
    name : str
        One of :data:`p3rlib.p3r.switching.CONDITIONS`.
    transition : Transition or None
        The quintic or quartic of an input or output transition.
    hold : float or None
        The clearance held in avoid collision (m).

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
        """Clearance rate model 2 imposes at ``t`` (m/s): 0 while holding."""
        if self.name == sw.AVOID_COLLISION:
            return 0.0
        return self.transition.at(t)[1]

    def clearance_target(self, t: float) -> float:
        """Clearance model 2 puts ``q_pr`` on at ``t`` (m).

        The input quintic is clamped after its end (it ends at rest on the limit,
        which avoid collision then holds). The output quartic is continued past its
        end: when ``t_out`` is not a multiple of ``dt`` the last step overshoots the
        end, and clamping there would freeze the clearance for a fraction of a step
        (a spurious kink); the continued quartic agrees with model 1 to third order.
        """
        if self.name == sw.AVOID_COLLISION:
            return self.hold
        p = self.transition
        return p.polynomial.value(t, clamp=p.kind == "quintic" or t <= p.t_end)


MONITORING = Condition(sw.MONITORING)


class SwitchingPolicy:
    """Decides the condition of each step from the state at ``t_k``.

    Subclasses implement :meth:`next`; :attr:`method` names them in results.

    Examples
    --------
    >>> policy_for(None, "abrupt").start().name
    'monitoring'
    """

    method = ""

    def start(self) -> Condition:
        """The condition at ``t = 0``: monitoring."""
        return MONITORING

    def next(self, cond: Condition, k: int, q, monitor_rate: float, run: Stepper
             ) -> Condition:
        """The condition for the step from sample ``k``; ``cond`` itself when unchanged.

        Parameters
        ----------
        cond : Condition
            The condition of the previous step.
        k : int
            Sample index.
        q : numpy.ndarray, shape (10,)
            State at ``t_k``.
        monitor_rate : float
            Clearance rate model 1 gives at ``t_k`` (m/s): the exit test.
        run : Stepper
            The time loop, for the rate history and to look ahead.
        """
        raise NotImplementedError


class AbruptPolicy(SwitchingPolicy):
    """Sec. 4.3: switch models at the limit and back when model 1 moves away.

    Examples
    --------
    >>> AbruptPolicy(0.8).method
    'abrupt'
    """

    method = "abrupt"

    def __init__(self, clearance_limit: float):
        self.clearance_limit = float(clearance_limit)

    def next(self, cond, k, q, monitor_rate, run):
        """Monitoring -> avoid collision (hold the clearance reached) -> monitoring."""
        if cond.name == sw.MONITORING:
            if monitor_rate < 0 and q[_PR] <= self.clearance_limit:
                return Condition(sw.AVOID_COLLISION, hold=q[_PR])
        elif cond.name == sw.AVOID_COLLISION and monitor_rate > 0:
            return MONITORING
        return cond


class SmoothPolicy(SwitchingPolicy):
    """Sec. 5: monitoring, input quintic, avoid collision, output quartic.

    Parameters
    ----------
    clearance_limit, t_in, t_out : float
        ``q_lim`` (m) and the two transition times (s).
    trigger : {"limit", "anticipate"}
        Start the input transition at the limit (the paper), or one step before
        the quintic started from the current state would dip below it.
    output_end : {"matched", "exit"}
        End rate and acceleration of the quartic: solved so that they equal model
        1's at the end of the transition, or model 1's at the exit instant.

    Examples
    --------
    >>> SmoothPolicy(0.8, 0.333, 0.033).method
    'smooth'
    """

    method = "smooth"

    def __init__(self, clearance_limit: float, t_in: float, t_out: float,
                 trigger: str = "limit", output_end: str = "matched"):
        self.clearance_limit = float(clearance_limit)
        self.t_in, self.t_out = float(t_in), float(t_out)
        self.trigger, self.output_end = trigger, output_end

    def next(self, cond, k, q, monitor_rate, run):
        """The four-condition cycle of Sec. 5: :meth:`decide`, then :meth:`enter`."""
        name = self.decide(cond, k, q, monitor_rate, run)
        return cond if name == cond.name else self.enter(name, cond, k, q, monitor_rate, run)

    def decide(self, cond, k, q, monitor_rate, run) -> str:
        """The name of the condition for the step from sample ``k`` (the state machine).

        * monitoring -> input transition: model 1 brings the elbow closer
          (``monitor_rate < 0``) and the clearance is at or below the limit (or,
          with ``trigger="anticipate"``, the quintic started one step later would
          dip below it);
        * input transition -> avoid collision: the quintic has ended;
        * avoid collision -> output transition: model 1 would move the elbow
          away (``monitor_rate > 0``);
        * output transition -> monitoring: the quartic has ended.

        A transition has ended at ``t_k >= t_end - 1e-9``: the sample times are
        multiples of ``dt`` computed in floating point.

        Examples
        --------
        >>> from types import SimpleNamespace
        >>> run = SimpleNamespace(t=[0.0], dt=0.01, qd=None)
        >>> q = [0.0] * 10
        >>> q[5] = 0.75
        >>> SmoothPolicy(0.8, 0.333, 0.033).decide(MONITORING, 0, q, -0.1, run)
        'input_transition'
        """
        name, t = cond.name, run.t[k]
        if name == sw.MONITORING:
            v0 = monitor_rate
            if v0 < 0 and (q[_PR] <= self.clearance_limit or (
                    self.trigger == "anticipate" and self._dips_next(
                        q[_PR], v0, (v0 - run.qd[k - 1, _PR]) / run.dt if k else 0.0,
                        run.dt))):
                return sw.INPUT_TRANSITION
        elif name == sw.AVOID_COLLISION:
            if monitor_rate > 0:
                return sw.OUTPUT_TRANSITION
        elif t >= cond.transition.t_end - 1e-9:
            return sw.AVOID_COLLISION if name == sw.INPUT_TRANSITION else sw.MONITORING
        return name

    def enter(self, name: str, cond: Condition, k: int, q, monitor_rate: float, run
              ) -> Condition:
        """The :class:`Condition` ``name`` that follows ``cond`` from sample ``k``.

        * input transition: the quintic from the clearance, model 1's rate and
          its backward-difference acceleration at ``t_k`` to rest on the limit
          after ``t_in``;
        * avoid collision: hold the clearance where the quintic of ``cond`` is at
          ``t_k`` (its end, on the limit), or the clearance reached when ``cond``
          has no transition;
        * output transition: the quartic from the held clearance and the last
          rates of model 2, ending on model 1's rate and acceleration (``matched``:
          at the end of the transition; ``exit``: at the exit instant);
        * monitoring: model 1 again.
        """
        t, dt, qd = run.t, run.dt, run.qd
        if name == sw.INPUT_TRANSITION:
            v0 = monitor_rate
            a0 = (v0 - qd[k - 1, _PR]) / dt if k else 0.0
            return Condition(sw.INPUT_TRANSITION, sw.quintic(
                t[k], self.t_in, (q[_PR], v0, a0), (self.clearance_limit, 0.0, 0.0)))
        if name == sw.AVOID_COLLISION:
            hold = cond.transition.at(t[k])[0] if cond.transition is not None else q[_PR]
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

        The start is the held clearance with the last rate of model 2 and its
        backward-difference acceleration; the guess for the end ``(qd, qdd)`` is
        model 1's clearance rate at ``t_k`` and its backward difference (with
        ``output_end="exit"`` it is the end itself).

        Examples
        --------
        >>> import numpy as np
        >>> from types import SimpleNamespace
        >>> run = SimpleNamespace(dt=0.5, qd=np.zeros((3, 10)), monitor=np.array([0.0, 0.1, 0.2]))
        >>> q = np.zeros(10)
        >>> q[5] = 0.8
        >>> SmoothPolicy(0.8, 0.333, 0.033).output_boundary(2, q, run)
        ((0.8, 0.0, 0.0), (0.2, 0.2))
        """
        dt, qd, mon = run.dt, run.qd, run.monitor
        v0 = float(qd[k - 1, _PR])
        a0 = float((v0 - qd[k - 2, _PR]) / dt) if k > 1 else 0.0
        guess = (float(mon[k]), float((mon[k] - mon[k - 1]) / dt))
        return (float(q[_PR]), v0, a0), guess

    def _dips_next(self, clearance, rate, acc, dt):
        """Would the input quintic started one step from now dip below the limit?

        The clearance one step ahead is predicted by its Taylor terms; the test is
        the closed form :func:`p3rlib.p3r.switching.undershoot_margin`.
        """
        gap = clearance - self.clearance_limit
        return sw.undershoot_margin(gap + dt * (rate + 0.5 * dt * acc), rate + dt * acc, acc,
                                    self.t_in) < 0.0


def policy_for(scenario, method: str) -> SwitchingPolicy:
    """The policy of ``method`` (``"abrupt"`` or ``"smooth"``) for a scenario.

    Examples
    --------
    >>> type(policy_for(None, "smooth")).__name__
    'SmoothPolicy'
    """
    from .scenario import load_scenario

    sc = load_scenario(scenario)
    if method == "abrupt":
        return AbruptPolicy(sc.clearance_limit)
    if method == "smooth":
        return SmoothPolicy(sc.clearance_limit, sc.t_in, sc.t_out, sc.trigger, sc.output_end)
    raise ValueError(f"method must be 'abrupt' or 'smooth', got {method!r}")
