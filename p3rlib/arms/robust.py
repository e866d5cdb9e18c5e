"""Near singular arms: a damped solve of ``N_s``, and primaries chosen again on the way.

The time loop (:func:`~p3rlib.arms.loop.steps`) solves Eq. (7) exactly with the
primaries chosen at ``t = 0`` and stops with a
:class:`~p3rlib.kinematics.davies.SingularNetworkError` when ``N_s`` becomes singular.
:class:`Robustness` changes two things, and only when the model's own measure says so:
the unit-free, frame-free condition number ``kappa`` of ``N_s``
(:meth:`~p3rlib.kinematics.davies.DaviesModel.check`, moments about the centroid of
the secondaries' revolute axes).

* **Primaries chosen again** (``rechoose_above``). While model 1 is in force and
  ``kappa`` of its ``N_s`` is at or above ``rechoose_above``, the arm joint that
  model 2 gives up (model 1's swapped joint) is ranked again against the other arm
  joints (:func:`~p3rlib.arms.models.propose_primaries`); if the best choice is at
  least ``rechoose_ratio`` times better conditioned, it takes the place of the old
  one. The new primary is imposed at the rate it has at that sample (the same
  solution of the same constraints: only which column is primary changes, so the
  rates do not jump) and keeps that rate. The mechanism's other task models are
  unchanged.
* **A damped solve** (``damp_above``). At a sample where ``kappa`` of the model in
  force is at or above ``damp_above`` (near a real singularity of the arm, where
  every choice is poor), the secondaries' rates are the damped least-squares
  solution of ``N_s x = -N_p q_dot_p`` in the unit-free, frame-free coordinates of
  the measure (``M = R T N_s C``, ``T`` the move of the moments to the centroid, ``R``
  and ``C`` the length scales): ``y = -(M^T M + mu^2 I)^-1 M^T beta``, with
  ``mu^2 = (damping sigma_max(M))^2 (1 - (damp_above / kappa)^2)``, so that ``mu``
  starts from zero at the threshold. What the damped arm rates cannot give is not
  forced: the virtual chains follow the arm (their rates from the arm's by the model
  whose primaries are the arm's joints, and the step's closure moves them, not the
  arm), so the circuits stay closed and the deviation of the main task's chain from
  the path is the tool's error; :attr:`RobustRecord.tool_bound` bounds it. The virtual
  primaries (the tool, and in model 2 the task's coordinate) ask besides for that
  deviation back over ``recovery`` steps, with the full damping. While the tool lags
  its path by more than the path moves in a step, the path's rates are damped as
  ``(kappa hysteresis / damp_above)^2`` of the full damping (away from the path, the
  exact rates of a nearly singular ``N_s`` would be large).
* **Back to the exact solve** once ``kappa`` is below ``damp_above / hysteresis`` and
  the tool lags its path by less than the path moves in a step. An exact step that
  cannot be closed on the path (the path out of reach), or whose closure leaves the
  run's branch, is taken again from the fully damped solve (an ``"unclosed"`` event).

Away from both thresholds the run is the plain one, bit for bit
(``tests/arms/test_robust.py``). The record (:class:`RobustRecord`) is
:attr:`~p3rlib.arms.loop.Result.robust` of the run; a :class:`RobustnessWarning` says
when the damped solve was active.

Examples
--------
The P3R's first 50 ms, far from any singularity: nothing damped, nothing re-chosen,
and the measure at every sample.

>>> from p3rlib.arms.examples import p3r_scenario
>>> from p3rlib.arms.loop import simulate_arm
>>> from p3rlib.p3r import Scenario
>>> r = simulate_arm(p3r_scenario(Scenario(duration=0.05)), "smooth",
...                  robust=Robustness(rechoose_above=1e3))
>>> r.robust.damped_samples, r.robust.events, bool(r.robust.measure.max() < 1e3)
(0, (), True)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace

import numpy as np

from ..kinematics.closure import ClosureError, close_circuits
from ..kinematics.davies import COND_LIMIT, SingularNetworkError, unit_free_scaling
from ..kinematics.integration import STEP_CLOSURE
from ..kinematics.screws import check_scalar, describe_value
from .loop import ArmScenario, ArmStepper
from .models import propose_primaries
from .policy import MONITORING, Condition

__all__ = ["Robustness", "RobustRecord", "RobustStepper", "RobustnessWarning"]

# the error virtual chain of a step: the loop's tolerances (kinematics.integration)
_TOL, _MAX_ITER, _ACCEPT, _ = STEP_CLOSURE


class RobustnessWarning(UserWarning):
    """A run in which the damped solve was active: the tool left its path there.

    Examples
    --------
    >>> issubclass(RobustnessWarning, UserWarning)
    True
    """


@dataclass(frozen=True)
class Robustness:
    """When a run damps its solve of ``N_s`` and when it chooses its primaries again.

    Parameters
    ----------
    damp_above : float
        Unit-free condition number of ``N_s`` at and above which the damped solve is
        used (at least 1, below :data:`~p3rlib.kinematics.davies.COND_LIMIT`). Take it
        well above the arm's usual range (the Panda example's runs stay below about
        100, the P3R's below about 500): below ``damp_above / hysteresis`` the exact
        solve must be good enough to take over again.
    damping : float
        The largest damping ``mu``, relative to the largest singular value of the
        scaled ``N_s`` (in (0, 1]); reached as ``kappa`` goes to infinity.
    rechoose_above : float or None
        Condition number of model 1's ``N_s`` at and above which its swapped arm joint
        is ranked again (``None``: the primaries stay as chosen). Below
        ``damp_above``: a better choice is sought before any damping.
    rechoose_ratio : float
        How many times better conditioned the other choice must be (> 1).
    hysteresis : float
        Once damped, the exact solve takes over again when ``kappa`` is below
        ``damp_above / hysteresis`` (>= 1) and the tool lags its path by less than the
        path moves in a step: where ``N_s`` is regular enough for the exact closure to
        put the tool back on its path without leaving the run's branch.
    recovery : int
        In a damped step the virtual primaries ask for their targets plus the
        deviation left so far over this many steps (>= 1; 1 asks for all of it at
        once, which near a singularity means large rates).

    Raises
    ------
    ValueError
        Naming the bad field.

    Examples
    --------
    >>> Robustness(rechoose_above=1e3).damp_above
    10000.0
    >>> Robustness(damp_above=1e3, rechoose_above=1e4)
    Traceback (most recent call last):
    ...
    ValueError: rechoose_above (10000.0) must be below damp_above (1000.0): the primaries \
are chosen again before the solve is damped
    """

    damp_above: float = 1e4
    damping: float = 0.05
    rechoose_above: float | None = None
    rechoose_ratio: float = 10.0
    hysteresis: float = 10.0
    recovery: int = 10

    def __post_init__(self):
        d = check_scalar(self.damp_above, "damp_above", positive=True,
                         expected=f"a condition number in [1, {COND_LIMIT:.0e})")
        if not 1.0 <= d < COND_LIMIT:
            raise ValueError(f"damp_above must be in [1, {COND_LIMIT:.0e}) (the exact solve "
                             f"stops at COND_LIMIT), got {d}")
        object.__setattr__(self, "damp_above", d)
        mu = check_scalar(self.damping, "damping", positive=True,
                          expected="a relative damping in (0, 1]")
        if mu > 1.0:
            raise ValueError(f"damping must be in (0, 1] (relative to the largest singular "
                             f"value of N_s), got {mu}")
        object.__setattr__(self, "damping", mu)
        if self.rechoose_above is not None:
            c = check_scalar(self.rechoose_above, "rechoose_above", positive=True,
                             expected="a condition number >= 1 or None")
            if c < 1.0:
                raise ValueError(f"rechoose_above must be at least 1 (a condition number), "
                                 f"got {c}")
            if c >= d:
                raise ValueError(f"rechoose_above ({c}) must be below damp_above ({d}): the "
                                 f"primaries are chosen again before the solve is damped")
            object.__setattr__(self, "rechoose_above", c)
        ratio = check_scalar(self.rechoose_ratio, "rechoose_ratio", positive=True,
                             expected="a ratio > 1")
        if ratio <= 1.0:
            raise ValueError(f"rechoose_ratio must be above 1, got {ratio}")
        object.__setattr__(self, "rechoose_ratio", ratio)
        h = check_scalar(self.hysteresis, "hysteresis", positive=True,
                         expected="a ratio >= 1")
        if h < 1.0:
            raise ValueError(f"hysteresis must be at least 1, got {h}")
        object.__setattr__(self, "hysteresis", h)
        r = self.recovery
        if isinstance(r, (bool, np.bool_)) or not isinstance(r, (int, np.integer)) or r < 1:
            raise ValueError(f"recovery must be a positive number of steps, got "
                             f"{describe_value(r)}")
        object.__setattr__(self, "recovery", int(r))

    def stepper(self, scenario: ArmScenario, t_out: float | None = None) -> RobustStepper:
        """The backend of a run with these settings (:func:`~p3rlib.arms.loop.simulate_arm`
        calls it with ``robust=``)."""
        return RobustStepper(scenario, self, t_out)

    def finish(self, run: RobustStepper, result):
        """``result`` with its :class:`RobustRecord`; a :class:`RobustnessWarning` when the
        damped solve was active."""
        rec = run.record(result)
        if rec.damped_samples:
            warnings.warn(RobustnessWarning(rec.summary()), stacklevel=3)
        return replace(result, robust=rec)


@dataclass(frozen=True, eq=False)
class RobustRecord:
    """What :class:`Robustness` did in one run.

    Attributes
    ----------
    settings : Robustness
    t : numpy.ndarray, shape (n,)
    measure : numpy.ndarray, shape (n,)
        Unit-free, frame-free condition number of ``N_s`` of the model in force at each
        sample (``inf`` where exactly singular).
    damping : numpy.ndarray, shape (n,)
        The damping ``mu`` of the solve in force (0 where it is exact).
    active : numpy.ndarray of bool, shape (n,)
        Where the damped solve was in force: from a sample with ``measure >=
        damp_above`` (or an exact step that could not be taken) until the exact solve
        takes over again (see :class:`Robustness`'s ``hysteresis``).
    tool_bound : numpy.ndarray, shape (n,)
        A bound on :attr:`~p3rlib.arms.loop.Result.tool_error` from the main task's
        virtual chain, whose joints leave the path only where the solve was damped: the
        largest deviation of a position joint, and the sum of the angle joints'
        deviations (the rotation between two poses of the chain is at most the sum of
        its three turns; in the plane, the angle's own). 0 where the chain is on the
        path.
    events : tuple
        ``(t, kind, detail)``, in time order: ``"damped"`` and ``"exact"`` where the
        damped solve sets in and ends, ``"rechoice"`` where a primary is chosen again
        (``detail`` says which and the condition numbers), ``"unclosed"`` where an exact
        step could not be closed on the path or left the run's branch and was taken
        again damped (``detail``: why).
    primaries : tuple
        ``(t, model 1's primaries)`` from the start and at every re-choice.
    jumps : tuple of float
        At every re-choice, the largest change of any joint rate between the old and
        the new model's solution at that sample (round-off).

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.arms.loop import simulate_arm
    >>> from p3rlib.p3r import Scenario
    >>> rec = simulate_arm(p3r_scenario(Scenario(duration=0.02)), "abrupt",
    ...                    robust=Robustness()).robust
    >>> rec.measure.shape, rec.intervals(), rec.summary()
    ((21,), [], 'the damped solve was never active')
    """

    settings: Robustness
    t: np.ndarray
    measure: np.ndarray
    damping: np.ndarray
    active: np.ndarray
    tool_bound: np.ndarray
    events: tuple
    primaries: tuple
    jumps: tuple

    @property
    def damped_samples(self) -> int:
        """How many samples were solved with damping."""
        return int(self.active.sum())

    def intervals(self) -> list[tuple[float, float]]:
        """``(first, last)`` sample time of every stretch where the damped solve was active."""
        a = np.concatenate([[False], self.active, [False]]).astype(int)
        d = np.diff(a)
        starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1
        return [(float(self.t[i]), float(self.t[j])) for i, j in zip(starts, ends, strict=True)]

    def summary(self) -> str:
        """One sentence: where the solve was damped and how far the tool may be off."""
        if not self.damped_samples:
            return "the damped solve was never active"
        spans = ", ".join(f"{a:.4g} s to {b:.4g} s" for a, b in self.intervals())
        kmax = self.measure[self.active].max()
        return (f"the damped solve of N_s was active at {self.damped_samples} samples "
                f"({spans}): condition number up to {kmax:.3g} (threshold "
                f"{self.settings.damp_above:.3g}); the tool left its path by at most "
                f"{self.tool_bound.max():.3g} (m or rad)")


class _Damped(tuple):
    """The factor a damped solve hands to the step: marks it (no LU of ``N_s``)."""


class RobustStepper(ArmStepper):
    """:class:`~p3rlib.arms.loop.ArmStepper` with :class:`Robustness`: the same backend of
    the one time loop, its solve damped and its primaries chosen again where the
    measure says so (see the module's text).

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario(duration=0.02))
    >>> run = Robustness().stepper(sc)
    >>> N = run.kin.network_matrix(sc.start_state)
    >>> bool(1.0 <= run.measure(run.models[1], N) < run.settings.damp_above)
    True
    """

    def __init__(self, scenario: ArmScenario, settings: Robustness, t_out: float | None = None):
        if not isinstance(settings, Robustness):
            raise ValueError(f"settings must be a Robustness, got {describe_value(settings)}")
        super().__init__(scenario, t_out)
        self.settings = settings
        mech = self.mech
        arm = mech.arm
        # the virtual chains follow the arm: the model whose primaries are its joints
        self._forward = mech.model(arm.joints, scenario.length)
        self._arm_idx = np.asarray(mech.arm_index)
        n = len(self.t)
        self._kappa = np.full(n, math.nan)
        self._mu = np.zeros(n)
        self._events = []
        self._primaries = [(0.0, tuple(scenario.model1))]
        self._jumps = []
        self._last = (math.nan, 0.0)
        self._q = None  # the state at the loop's sample
        self._on = False  # the solve in force at the last sample was damped
        self._active = np.zeros(n, dtype=bool)
        outputs = mech.tasks[scenario.task].outputs
        self._pool = [j for j in arm.joints if j not in outputs]
        # what a re-choice changes, as it was at the start (begin() puts it back)
        self._start = (self.models[1], self.imposed[1].copy(), self._swap,
                       self.rates_imposed.copy(), self.increments.copy())

    def begin(self, q0=None):
        """:meth:`ArmStepper.begin`, with the primaries and the record as at the start."""
        m1, imposed, swap, rates, inc = self._start
        self.models[1], self.imposed[1], self._swap = m1, imposed.copy(), swap
        self.rates_imposed, self.increments = rates.copy(), inc.copy()
        self._kappa[:], self._mu[:], self._active[:] = math.nan, 0.0, False
        self._events, self._jumps = [], []
        self._primaries = [(0.0, tuple(self.scenario.model1))]
        self._on = False
        return super().begin(q0)

    # -- the measure and the damped solve ------------------------------------------
    @staticmethod
    def measure(model, N) -> float:
        """Unit-free, frame-free condition number of ``model``'s ``N_s`` in ``N``."""
        try:
            return model.check(N[:, model.secondary_index])
        except SingularNetworkError as e:
            return e.condition_number

    def _targets(self, q, k: int, cond: Condition) -> tuple[np.ndarray, np.ndarray]:
        """The imposed rates of ``cond``'s model at ``k`` (secondaries zero), and what the
        virtual primaries ask for besides: the deviation left so far, over ``recovery``
        steps."""
        w = cond.model
        qd = np.zeros(self.nj)
        back = np.zeros(self.nj)
        tau = self.dt * self.settings.recovery
        qd[self.main] = self.V[k]
        back[self.main] = (self.P[k] - q[self.main]) / tau
        qd[self.imposed[w]] = self.rates_imposed[k, self._cols[w]]
        if w == 2:
            c = self.coordinate
            ti = self.t[k]
            qd[self._ci] = c.joint_rate(cond.clearance_rate(ti))
            back[self._ci] = (c.joint_value(cond.clearance_target(ti)) - q[self._ci]) / tau
        return qd, back

    def _damped(self, q, k: int, cond: Condition, N, kappa: float):
        """Damped least squares for the model of ``cond`` at ``k``: the path's rates with
        the damping of ``kappa`` (zero at ``damp_above`` and below, ``damping`` at
        ``inf``), the way back to the path with the full damping (so that a deviation
        asked back where ``N_s`` is nearly singular does not become large rates). The
        virtual chains then take the rates of the arm's motion: ``N qd = 0`` exactly."""
        model = self.models[cond.model]
        s = model.secondary_index
        qd, back = self._targets(q, k, cond)
        A = np.column_stack([N[:, s], N @ qd, N @ back])
        A = model.centred(A, np.eye(len(A)))[0]  # moments about the axes' centroid
        Ns = A[:, :-2]
        if model.length is None:
            rows, cols = unit_free_scaling(Ns, model.lam)
        else:
            rows, cols = model._scale[:2]
        M = rows[:, None] * Ns * cols[None, :]
        U, sig, Vt = np.linalg.svd(M)
        full = (self.settings.damping * sig[0]) ** 2
        st = self.settings
        # the path's rates damped from damp_above on; while the tool lags its path by
        # more than the path moves in a step, as (kappa / (damp_above / hysteresis))^2 up
        # to the full damping (rates asked of a nearly singular N_s away from the path
        # would be large; far from the singularity they are the exact ones)
        if self._far(qd, back):
            mu2 = full * min(1.0, (kappa * st.hysteresis / st.damp_above) ** 2)
        else:
            mu2 = full * max(0.0, 1.0 - (st.damp_above / kappa) ** 2)
        ub = U.T @ (rows[:, None] * A[:, -2:])
        y = -(Vt.T @ (sig / (sig * sig + mu2) * ub[:, 0] + sig / (sig * sig + full) * ub[:, 1]))
        qd[s] = cols * y
        out = np.zeros(self.nj)
        out[self._arm_idx] = qd[self._arm_idx]
        try:
            self._forward.solve_in_place(N, out)
        except SingularNetworkError as e:
            raise SingularNetworkError(e.condition_number, e.joints,
                                       f"the virtual chains at t = {self.t[k]:.4f} s") from None
        return out, math.sqrt(mu2)

    def _far(self, qd, back) -> bool:
        """Does the tool lag its path by more than the path moves in a step?"""
        return bool(np.abs(back).max() * self.settings.recovery > np.abs(qd[self.main]).max())

    def solve(self, q, k: int, cond: Condition, N=None):
        """:meth:`ArmStepper.solve`, damped where ``kappa >= damp_above`` (and after that
        while ``kappa >= damp_above / hysteresis``)."""
        if q is None:  # (monitor_rate's call: the state of the loop's sample)
            q = self._q
        N = self.kin.network_matrix(q) if N is None else N
        kappa = self.measure(self.models[cond.model], N)
        st = self.settings
        if self._on:  # back to the exact solve once regular enough and near the path
            exact = kappa < st.damp_above / st.hysteresis and not self._far(
                *self._targets(q, k, cond))
        else:
            exact = kappa < st.damp_above
        if exact:
            self._last = (kappa, 0.0)
            return super().solve(q, k, cond, N)
        qd, mu = self._damped(q, k, cond, N, kappa)
        self._last = (kappa, mu)
        return qd, _Damped((mu,))

    def monitor_rate(self, N, lu, qd, k: int, cond: Condition) -> float:
        """:meth:`ArmStepper.monitor_rate`; after a damped solve, from model 1's own solve."""
        if not isinstance(lu, _Damped):
            return super().monitor_rate(N, lu, qd, k, cond)
        if cond.model == 1:
            return self.coordinate.rate(qd)
        return self.coordinate.rate(self.solve(None, k, MONITORING, N)[0])

    def advance(self, q, qd, k: int, lu, cond: Condition, history=None):
        """:meth:`ArmStepper.advance`; after a damped solve, the arm's joints move by
        their rates (Euler's step) and the virtual chains are closed onto the arm."""
        if not isinstance(lu, _Damped):
            return super().advance(q, qd, k, lu, cond, history)
        w = cond.model
        q_next = q + qd * self.dt
        idx = self.imposed[w]
        q_next[idx] = q[idx] + self.increments[k, self._cols[w]]
        model = self._forward
        s = model.secondary_index
        kin = self.kin
        when = f"at t = {self.t[k + 1]:.4f} s"
        try:
            q_next, err = close_circuits(
                q_next, s, kin.closure_error, lambda x: kin.network_matrix(x)[:, s],
                tol=_TOL, max_iter=_MAX_ITER, accept=_ACCEPT, singular=model.singular_error,
                what="the virtual chains could not be closed onto the arm")
        except SingularNetworkError as e:
            raise SingularNetworkError(e.condition_number, e.joints,
                                       f"closing the virtual chains {when}") from None
        except ClosureError as e:
            raise ClosureError(f"{e} {when}") from None
        return q_next, float(err)

    def step(self, q, qd, k: int, lu, cond: Condition, past=None):
        """:meth:`ArmStepper.step`. An exact step that cannot be closed on the path, or
        whose closure leaves the run's branch (the test of
        :func:`~p3rlib.kinematics.integration.check_steps`), is taken again from the
        damped solve with the full damping (the rates recorded at ``k`` replaced, an
        ``"unclosed"`` event): the path is out of reach, or the exact solve cannot yet
        put the tool back on it."""
        if isinstance(lu, _Damped):
            return super().step(q, qd, k, lu, cond, past)
        try:
            out = super().step(q, qd, k, lu, cond, past)
        except ClosureError as e:
            why = str(e)
        else:
            step = self.dt * qd
            miss = out[0] - q - step
            rev = self._revolute  # a whole turn is the same configuration
            miss[rev] -= 2 * math.pi * np.round(miss[rev] / (2 * math.pi))
            if np.abs(miss).max() <= np.abs(step).max() + 1e-9:
                return out
            why = f"the exact step at t = {self.t[k + 1]:.4f} s left the run's branch"
        N = self.kin.network_matrix(q)
        qd, mu = self._damped(q, k, cond, N, math.inf)
        self._arrays["qd"][k] = qd
        self._mu[k], self._active[k], self._on = mu, True, True
        self._events.append((float(self.t[k]), "unclosed", why))
        q1, err = self.advance(q, qd, k, _Damped((mu,)), cond)
        return q1, err, None

    # -- the loop's call: the measure recorded, the primaries chosen again -----------
    def rates(self, q, frame, k: int, cond: Condition):
        """:meth:`ArmStepper.rates`, recording the measure, with the re-choice first."""
        self._q = q
        N = self.kin.network_matrix(q)
        if self.settings.rechoose_above is not None and cond.model == 1:
            self._rechoose(q, N, k)
        qd, lu = self.solve(q, k, cond, N)
        self._kappa[k], self._mu[k] = self._last
        self._active[k] = self._on = isinstance(lu, _Damped)
        return qd, lu, self.monitor_rate(N, lu, qd, k, cond)

    def _rechoose(self, q, N, k: int) -> None:
        kappa = self.measure(self.models[1], N)
        if kappa < self.settings.rechoose_above:
            return
        mech, sc = self.mech, self.scenario
        names = mech.joint_names
        old = names[self._swap]
        imposed = [names[i] for i in self.imposed[1]]
        kept = [j for j in imposed if j != old]
        cands = [j for j in self._pool if j not in imposed]
        if not cands:
            return
        try:
            best = propose_primaries(mech, q, fixed=(*mech.main.joints, *kept),
                                     candidates=cands, top=1, length=sc.length)[0]
        except ValueError:  # no admissible other choice
            return
        if best.condition_number * self.settings.rechoose_ratio > kappa:
            return
        (new,) = [j for j in best.primaries if j not in mech.main.joints and j not in kept]
        before, _ = self.solve(q, k, MONITORING, N)
        col = self._swap_col
        rate = float(before[names.index(new)])
        imposed[col] = new
        self.models[1] = mech.model((*mech.main.joints, *imposed), sc.length)
        self.imposed[1] = mech.index(imposed)
        self._swap = int(mech.index([new])[0])
        self.rates_imposed[k:, col] = rate
        self.increments[k:, col] = rate * self.dt
        after, _ = self.solve(q, k, MONITORING, N)
        self._jumps.append(float(np.abs(after - before).max()))
        self._primaries.append((float(self.t[k]), tuple(self.models[1].primaries)))
        self._events.append((float(self.t[k]), "rechoice",
                             f"{old} -> {new} (condition number {kappa:.3g} -> "
                             f"{best.condition_number:.3g})"))

    def record(self, result) -> RobustRecord:
        """The :class:`RobustRecord` of the finished run ``result``."""
        kappa = self._kappa
        active = self._active.copy()
        events = list(self._events)
        t = self.t
        for i in np.flatnonzero(np.diff(np.concatenate([[False], active]).astype(int))):
            events.append((float(t[i]), "damped" if active[i] else "exact",
                           f"condition number {kappa[i]:.3g}"))
        events.sort(key=lambda e: e[0])
        return RobustRecord(self.settings, t, kappa.copy(), self._mu.copy(), active,
                            self._bound(result.q), tuple(events), tuple(self._primaries),
                            tuple(self._jumps))

    def _bound(self, q: np.ndarray) -> np.ndarray:
        d = np.abs(q[:, self.main] - self.P)
        if self.mech.arm.planar:
            return d.max(axis=1)
        return np.maximum(d[:, :3].max(axis=1), d[:, 3:].sum(axis=1))

