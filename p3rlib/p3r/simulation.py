"""The time loop of the P3R experiment, with abrupt or smooth model switching.

Each step of length ``dt`` does what Sec. 4 describes, one method of
:class:`Stepper` each:

1. :meth:`Stepper.solve`: the Davies rates of the model in force (Eq. 7); model 1
   imposes the carriage velocity ``v_A``, model 2 the clearance rate;
2. the switching policy (:mod:`p3rlib.p3r.policy`) decides the condition from the
   state at ``t_k``; when it changes, the rates are solved again for the new one;
3. :meth:`Stepper.advance`: one step of Eq. (8), the primaries put on their targets
   at ``t_k+1``, and the remaining closure error of both circuits removed by the
   error virtual chain (:meth:`p3rlib.p3r.robot.P3R.close`).

:func:`simulate` runs that loop by default with the same steps written in plain
floats (:class:`p3rlib.p3r.kernel.Kernel`: closed-form solves of the block
structure of ``N_s``, several times faster); ``engine="stepper"`` runs it with the
methods of :class:`Stepper` as listed above. The two give the same run to
round-off.

Reported accelerations are finite differences of the Davies velocities
(``Scenario.differentiation``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..kinematics import lapack as _lapack
from ..kinematics.closure import ClosureError
from ..kinematics.davies import SingularNetworkError
from ..kinematics.screws import wrap_angle
from . import switching as sw
from .policy import MONITORING, Condition, SwitchingPolicy, policy_for
from .robot import JOINTS, P3R, GenericP3R
from .scenario import Scenario, load_scenario

__all__ = ["JointColumns", "Result", "Stepper", "simulate", "initial_configuration",
           "robot_of", "METHODS"]

METHODS = ("abrupt", "smooth")
_I = {n: i for i, n in enumerate(JOINTS)}
_PR, _A = _I["pr"], _I["A"]
_RZ, _PX, _PY = _I["rz"], _I["px"], _I["py"]
_CODES = {c: i for i, c in enumerate(sw.CONDITIONS)}


class JointColumns:
    """``column(joint, kind)`` for results whose ``q``, ``qd``, ``qdd`` have joint columns.

    A subclass names its columns in :attr:`joints` (default :data:`JOINTS`) and the
    arrays it has in :attr:`kinds`. Every run type of the library (a simulation, a
    baseline run, a redundancy run) shares this one accessor.

    Examples
    --------
    >>> simulate(method="abrupt").column("pr", "qd").shape
    (1001,)
    """

    #: The arrays of joint values this result has.
    kinds: tuple[str, ...] = ("q", "qd", "qdd")

    @property
    def joints(self) -> tuple[str, ...]:
        """Names of the columns of ``q``, ``qd`` and ``qdd``."""
        return JOINTS

    def column(self, joint: str, kind: str = "q") -> np.ndarray:
        """One joint's column of ``q``, ``qd`` or ``qdd``."""
        if kind not in self.kinds:
            names = [repr(k) for k in self.kinds]
            raise ValueError(f"kind must be {', '.join(names[:-1])} or {names[-1]}, "
                             f"got {kind!r}")
        joints = self.joints
        if joint not in joints:
            raise ValueError(f"unknown joint {joint!r}; joints are {list(joints)}")
        return getattr(self, kind)[:, joints.index(joint)]


@dataclass(frozen=True)
class Result(JointColumns):
    """One simulated run.

    Attributes
    ----------
    scenario : Scenario
    method : str
        ``"abrupt"`` or ``"smooth"``.
    t : numpy.ndarray, shape (n,)
        Time in s.
    q, qd, qdd : numpy.ndarray, shape (n, 10)
        Joint displacements, rates and accelerations in the order of
        :data:`p3rlib.p3r.robot.JOINTS` (m or rad, per s, per s^2).
    condition : numpy.ndarray of str, shape (n,)
        Condition in force at each sample.
    monitor_rate : numpy.ndarray, shape (n,)
        Clearance rate model 1 would give at each sample (m/s): the exit test.
    closure : numpy.ndarray, shape (n,)
        Largest closure error of the two circuits after each step.
    tool_error : numpy.ndarray, shape (n,)
        Largest deviation of the robot's tool pose from the desired one: the larger
        of the x and y errors (m) and the angle error (rad). It is a tolerance check
        (both parts are ~1e-11), not a physical quantity.

    Examples
    --------
    >>> r = simulate(method="abrupt")
    >>> r.events()[1]
    (0.276, 'avoid_collision')
    >>> r.column("pr", "qd").shape
    (1001,)
    """

    scenario: Scenario
    method: str
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    condition: np.ndarray
    monitor_rate: np.ndarray
    closure: np.ndarray
    tool_error: np.ndarray
    transitions: tuple = field(default=())

    def events(self) -> list[tuple[float, str]]:
        """``(time, condition entered)`` at every change of condition, first sample included."""
        c = self.condition
        idx = [0] + [i for i in range(1, len(c)) if c[i] != c[i - 1]]
        return [(float(self.t[i]), str(c[i])) for i in idx]


def robot_of(scenario: Scenario, kinematics: str = "fast") -> P3R:
    """The :class:`~p3rlib.p3r.robot.P3R` geometry of a scenario.

    ``kinematics="generic"`` gives a :class:`~p3rlib.p3r.robot.GenericP3R`, which
    evaluates everything through the generic chain code (slow reference).

    Examples
    --------
    >>> robot_of(Scenario()).links
    (2.0, 2.0, 1.0)
    """
    if kinematics not in ("fast", "generic"):
        raise ValueError(f"kinematics must be 'fast' or 'generic', got {kinematics!r}")
    return _robot(kinematics, scenario.links, scenario.obstacle_center,
                  scenario.obstacle_radius)


@lru_cache(maxsize=32)
def _robot(kinematics, links, center, radius) -> P3R:
    """Robots are immutable: build each geometry (graph, chains, circuits) once."""
    cls = P3R if kinematics == "fast" else GenericP3R
    return cls(links, center, radius)


def initial_configuration(scenario: Scenario) -> np.ndarray:
    """Start configuration: carriage at ``q_A0``, tool on the desired pose at t = 0.

    The robot joints are found by the error virtual chain (Newton on the closure of
    both circuits) from a ring of starting guesses; of the converged solutions the
    one whose elbow is highest (``"up"``) or lowest (``"down"``) is kept.

    Raises
    ------
    ValueError
        If the start pose is out of reach, or already inside the clearance limit.

    Examples
    --------
    >>> q = initial_configuration(Scenario())
    >>> round(float(q[0]), 6), bool(q[5] > 0.8)   # carriage at q_A0, clearance outside the limit
    (2.44, True)
    """
    robot = robot_of(scenario)
    pose = scenario.trajectory.pose(0.0)
    found = []
    seeds = [(qb, qc) for qb in np.linspace(-math.pi, math.pi, 12, endpoint=False)
             for qc in (-math.pi / 2, math.pi / 2)]
    for qb, qc in seeds:
        if len(found) == 2:  # both elbow solutions are known
            break
        q = robot.configuration([scenario.q_A0, qb, qc, pose[2] - qb - qc])
        q[[_I["px"], _I["py"], _I["rz"]]] = pose[0], pose[1], pose[2]
        try:  # damped far away; a seed that does not close is dropped
            robot.close(q, 1, tol=1e-13, max_iter=40, accept=1e-11, chord_steps=0,
                        max_step=0.5)
        except ValueError:
            continue
        e = robot.elbow(q)
        if all(np.abs(robot.elbow(f) - e).max() > 1e-6 for f in found):
            found.append(q.copy())
    if not found:
        raise ValueError(f"start pose {np.round(pose, 4).tolist()} is out of reach with "
                         f"the carriage at q_A0 = {scenario.q_A0} m")
    heights = [robot.elbow(q)[1] for q in found]
    q = found[int(np.argmax(heights) if scenario.elbow == "up" else np.argmin(heights))]
    for j in ("B", "C", "D", "rz1", "rz2"):
        q[_I[j]] = wrap_angle(q[_I[j]])
    q[_I["rz"]] = pose[2]
    if q[_PR] <= scenario.clearance_limit:
        raise ValueError(f"the start pose is already inside the clearance limit: clearance "
                         f"{q[_PR]:.4f} m <= {scenario.clearance_limit} m")
    return q


class Stepper:
    """The per-step work of one scenario: Davies rates, a step of Eq. (8), closure.

    It also holds the run's arrays as they fill: ``q`` and ``qd`` (the state and
    the rates in force at each sample) and ``monitor`` (model 1's clearance rate at
    each sample, the exit test).

    Examples
    --------
    One step by hand, from the start pose, in monitoring (model 1):

    >>> sc = Scenario()
    >>> run = Stepper(sc)
    >>> q = initial_configuration(sc)
    >>> cond = policy_for(sc, "smooth").start()
    >>> qd, lu = run.solve(q, 0, cond)
    >>> q1, err = run.advance(q, qd, 0, lu, cond)
    >>> err < 1e-11, round(float(q1[0] - q[0]), 12)   # the carriage moved v_A dt
    (True, -0.0001)
    """

    #: Samples per leap of :meth:`_transition_end`: long enough to skip most steps,
    #: short enough that each Newton start stays next to the run's branch.
    LEAP = 8

    def __init__(self, sc: Scenario, kinematics: str = "fast"):
        self.sc = sc
        self.robot = robot_of(sc, kinematics)
        self.dt = sc.dt
        n = sc.n_steps
        self.t = np.arange(n) * sc.dt
        self.pose = sc.trajectory.pose(self.t)
        # per-sample (phi, x, y) and their rates as plain floats: cheap to index
        self.P = self.pose[[2, 0, 1]].T.tolist()
        self.V = sc.trajectory.velocity(self.t)[[2, 0, 1]].T.tolist()
        self.q = np.empty((n, 10))
        self.qd = np.empty((n, 10))
        self.monitor = np.empty(n)
        self._s2 = self.robot.model(2).secondary_index
        # predictor: fourth-order Adams-Bashforth extrapolation of the Davies rates
        # q_{k+1} ~ q_k + dt/24 (55 qd_k - 59 qd_{k-1} + 37 qd_{k-2} - 9 qd_{k-3})
        self._adams = sc.dt * np.array([-9.0, 37.0, -59.0, 55.0]) / 24.0

    def solve(self, q, k: int, cond: Condition, N=None):
        """Rates at sample ``k`` of the model ``cond`` uses, and the LU of its ``N_s``.

        Model 1 imposes ``v_A`` and the tool rates, model 2 the tool rates and the
        clearance rate of ``cond``. ``N`` is the network matrix at ``q`` when known.

        Returns
        -------
        qd, lu
            See :meth:`p3rlib.p3r.robot.P3R.rates`.
        """
        N = self.robot.network_matrix(q) if N is None else N
        try:
            if cond.model == 1:
                return self.robot.rates(1, N, (self.sc.v_A, *self.V[k]))
            return self.robot.rates(2, N, (*self.V[k], cond.clearance_rate(self.t[k])))
        except SingularNetworkError as e:  # say where (formatted only when it happens)
            raise SingularNetworkError(e.condition_number, e.joints,
                                       f"model {cond.model} at t = {self.t[k]:.4f} s") from None

    def monitor_rate(self, N, lu, qd, k: int, cond: Condition) -> float:
        """Clearance rate model 1 gives at sample ``k`` (m/s), whichever model is in force.

        In model 2 it costs no second factorization. With the tool rates fixed the
        robot keeps one degree of freedom (its redundancy): every solution of
        ``N qd = 0`` is ``qd2 + lam * n`` with ``n`` the self-motion of model 2 (tool
        still, clearance at unit rate: one more back-substitution with the same LU).
        Model 1 is the member with ``qd_A = v_A``.
        """
        if cond.model == 1:
            return qd[_PR]
        n = np.zeros(10)
        n[_PR] = 1.0
        n[self._s2] = -_lapack.dgetrs(lu[0], lu[1], N[:, _PR])[0]
        if abs(n[_A]) < 1e-12:  # the self-motion leaves the carriage still: model 1 singular
            return self.solve(None, k, MONITORING, N)[0][_PR]
        return qd[_PR] + ((self.sc.v_A - qd[_A]) / n[_A]) * n[_PR]

    def advance(self, q, qd, k: int, lu, cond: Condition, history=None):
        """State at ``k + 1``: a step of Eq. (8), primaries on target, closure.

        Model 1 moves the carriage by ``v_A dt``; model 2 puts the clearance on the
        target of ``cond`` at ``t_k+1``; the tool joints go on the desired pose.
        Without ``history`` the predictor is Euler's, ``q + dt qd``. With
        ``history``, the rates at samples k-3 to k (shape (4, 10)), it is the
        fourth-order Adams-Bashforth step: only a better start for the error chain
        (about one closure evaluation per step instead of two); the closed positions
        do not depend on it.

        Returns
        -------
        q, error : numpy.ndarray, float
            The closed configuration at ``t_k+1`` and its closure error.
        """
        q_next = q + qd * self.dt if history is None else q + self._adams @ history
        q_next[_RZ], q_next[_PX], q_next[_PY] = self.P[k + 1]
        t1 = self.t[k + 1]
        if cond.model == 1:
            q_next[_A] = q[_A] + self.sc.v_A * self.dt
        else:
            q_next[_PR] = cond.clearance_target(t1)
        try:
            return self.robot.close(q_next, cond.model, lu=lu)
        except SingularNetworkError as e:
            raise SingularNetworkError(e.condition_number, e.joints,
                                       f"closing the circuits at t = {t1:.4f} s") from None
        except ClosureError as e:
            what = ("the pose left the robot's reach" if cond.model == 1 else
                    "the pose left the robot's reach, or the clearance model 2 imposes "
                    "cannot be held there")
            raise ClosureError(f"{e} at t = {t1:.4f} s ({what})") from None

    def history(self, k: int):
        """Rates at samples k-3 to k for the Adams-Bashforth predictor (None before k = 3)."""
        return self.qd[k - 3:k + 1] if k >= 3 else None

    def follow(self, q, k: int, cond: Condition, rates=None):
        """Run model 2 along the transition of ``cond`` from sample ``k`` to its end.

        ``rates`` (shape (3, 10), optional): the rates at k-3 to k-1, for the
        Adams-Bashforth predictor of :meth:`advance`. Returns ``(q, k)`` at the end.
        """
        t, end = self.t, cond.transition.t_end
        hist = None if rates is None else np.vstack([np.zeros(10), rates])
        while t[k] < end - 1e-9 and k < len(t) - 1:
            qd, lu = self.solve(q, k, cond)
            if hist is not None:
                hist[:-1] = hist[1:]
                hist[-1] = qd
            q, _ = self.advance(q, qd, k, lu, cond, history=hist)
            k += 1
        return q, k

    def matched_quartic(self, q, k: int, start, guess, iterations: int = 25,
                        tol: float = 1e-10, rates=None) -> sw.Transition:
        """Quartic whose end rate and acceleration equal model 1's at its own end.

        A fixed point of ``g(v1, a1)``: run the quartic ending on ``(v1, a1)``,
        read model 1's clearance rate at the end state and one model-1 step later
        (the iteration: :func:`p3rlib.p3r.switching.matched_end_iterates`).

        No evaluation follows the transition step by step: ``g`` needs only the
        state at its end, which the first evaluation reaches in leaps and each later
        one by closing the previous end state again (:meth:`_transition_end`).
        """
        sc, t = self.sc, self.t
        end = None  # (state, sample) at the end of the last transition evaluated

        def g(x):
            nonlocal end
            poly = sw.quartic(t[k], sc.t_out, start, tuple(x))
            end = self._transition_end(q, k, Condition(sw.OUTPUT_TRANSITION, poly), rates, end)
            if end[1] >= len(t) - 1:
                return None, poly
            r0, r1 = self._exit_rates(*end)
            a_end = (r1 - r0) / self.dt
            # the end sample may lie up to one step past t_end (t_out off the grid):
            # take the rate back to t_end
            return np.array([r0 - a_end * (t[end[1]] - poly.t_end), a_end]), poly

        iterates = sw.matched_end_iterates(guess, float(t[k]), self.dt, tol, iterations)
        x = next(iterates)
        try:
            while True:
                gx, poly = g(x)
                if gx is None:  # the run ends inside the transition
                    return poly
                x = iterates.send(gx)
        except StopIteration as converged:
            return sw.quartic(t[k], sc.t_out, start, tuple(converged.value))

    def _transition_end(self, q, k: int, cond: Condition, rates, end):
        """State and sample where the model-2 transition of ``cond`` from sample ``k`` ends.

        The end state is the closed configuration of model 2 at the end sample, whose
        primaries are the tool pose and the clearance the polynomial reaches there: the
        path before it does not matter (up to the closure tolerance). With ``end``, the
        ``(state, sample)`` this returned for a transition from the same sample that
        differs only in its polynomial, it is that state with the clearance moved and
        the circuits closed again (a Newton step or two). Without it, the transition
        is crossed in leaps of up to :attr:`LEAP` samples, each an Euler step of Eq. (8)
        closed by Newton steps, so that every Newton start lies next to the branch the
        run is on. When either does not converge, the transition is followed step by
        step (:meth:`follow`); ``rates`` are the rates at k-3 to k-1 for that.
        """
        t, last = self.t, len(self.t) - 1
        try:
            if end is not None:
                qe, ke = end[0].copy(), end[1]
                qe[_PR] = cond.clearance_target(t[ke])
                self.robot.close(qe, 2)
                return qe, ke
            kf = k  # the sample follow() ends on
            while t[kf] < cond.transition.t_end - 1e-9 and kf < last:
                kf += 1
            qe, ki = np.array(q, dtype=float), k
            while ki < kf:
                k1 = min(ki + self.LEAP, kf)
                qd, _ = self.solve(qe, ki, cond)
                qe = qe + qd * (t[k1] - t[ki])
                qe[_RZ], qe[_PX], qe[_PY] = self.P[k1]
                qe[_PR] = cond.clearance_target(t[k1])
                self.robot.close(qe, 2)
                ki = k1
            return qe, kf
        except ValueError:
            return self.follow(q, k, cond, rates)

    def _exit_rates(self, q, k: int) -> tuple[float, float]:
        """Model 1's clearance rate at sample ``k`` (state ``q``) and one model-1 step later."""
        r0, lu = self.solve(q, k, MONITORING)
        q1, _ = self.advance(q, r0, k, lu, MONITORING)
        r1, _ = self.solve(q1, k + 1, MONITORING)
        return float(r0[_PR]), float(r1[_PR])


def simulate(scenario=None, method: str = "smooth", kinematics: str = "fast",
             engine: str | None = None) -> Result:
    """Simulate the P3R experiment with ``"abrupt"`` or ``"smooth"`` switching.

    Parameters
    ----------
    scenario : Scenario, dict, path or None
        Anything :func:`p3rlib.p3r.scenario.load_scenario` accepts; ``None`` gives the
        reconstructed paper scenario.
    method : {"abrupt", "smooth"} or SwitchingPolicy
        The switching policy (:mod:`p3rlib.p3r.policy`).
    kinematics : {"fast", "generic"}
        ``"generic"`` rebuilds every screw and ``N`` from the chains at each step:
        the same numbers, many times slower (the benchmark's baseline).
    engine : {"stepper", "kernel"}, optional
        What runs the loop below. ``"stepper"`` runs it as written here, one
        :class:`Stepper` method per piece: the reference, and the only engine for
        ``kinematics="generic"``. ``"kernel"`` (the default for ``"fast"``) runs the
        same steps with plain floats and closed-form solves of ``N_s``
        (:class:`p3rlib.p3r.kernel.Kernel`), several times faster; the two give the
        same run to round-off.

    Returns
    -------
    Result

    Raises
    ------
    ValueError
        Bad scenario, unreachable start, or a path leaving the robot's reach.
    SingularNetworkError
        A Davies model becomes singular on the way.

    Examples
    --------
    >>> r = simulate(method="smooth")
    >>> r.q.shape, str(r.condition[0])
    ((1001, 10), 'monitoring')
    >>> s = simulate(method="smooth", engine="stepper")
    >>> bool(abs(s.q - r.q).max() < 1e-12)
    True
    """
    sc = load_scenario(scenario)
    policy = method if isinstance(method, SwitchingPolicy) else policy_for(sc, method)
    if _engine(engine, kinematics) == "kernel":  # the loop below, in plain floats
        from .kernel import Kernel

        return Kernel(sc).run(policy)
    run = Stepper(sc, kinematics)
    n, robot = sc.n_steps, run.robot
    codes = np.zeros(n, dtype=int)
    closure = np.empty(n)
    transitions = []
    q = initial_configuration(sc)
    err = float(np.abs(robot.closure_error(q)).max())
    cond = policy.start()
    for k in range(n):
        N = robot.network_matrix(q)
        qd, lu = run.solve(q, k, cond, N)                        # 1. rates of the model in force
        run.monitor[k] = run.monitor_rate(N, lu, qd, k, cond)
        new = policy.next(cond, k, q, run.monitor[k], run)       # 2. the condition at t_k
        if new is not cond:
            transitions.append((float(run.t[k]), new.name, new.transition))
            cond = new
            qd, lu = run.solve(q, k, cond, N)
        codes[k] = _CODES[cond.name]
        run.q[k], run.qd[k], closure[k] = q, qd, err
        if k < n - 1:                                            # 3. one step of Eq. (8)
            q, err = run.advance(q, qd, k, lu, cond, history=run.history(k))
    return _result(run, policy.method, codes, closure, tuple(transitions))


def _engine(engine, kinematics) -> str:
    """The engine :func:`simulate` uses: ``"kernel"`` or ``"stepper"``."""
    if kinematics not in ("fast", "generic"):
        raise ValueError(f"kinematics must be 'fast' or 'generic', got {kinematics!r}")
    if engine is None:
        return "kernel" if kinematics == "fast" else "stepper"
    if engine not in ("kernel", "stepper"):
        raise ValueError(f"engine must be 'kernel' or 'stepper', got {engine!r}")
    if engine == "kernel" and kinematics == "generic":
        raise ValueError("engine='kernel' has the fast kinematics built in; "
                         "kinematics='generic' runs on engine='stepper'")
    return engine


def _result(run: Stepper, method: str, codes, closure, transitions) -> Result:
    """Accelerations, tool error and condition names of a finished run."""
    sc, dt, qd = run.sc, run.sc.dt, run.qd
    if sc.differentiation == "central":
        qdd = np.gradient(qd, dt, axis=0)
    else:
        qdd = np.vstack([np.zeros((1, 10)), np.diff(qd, axis=0) / dt])
        qdd[0] = qdd[1] if len(qd) > 1 else 0.0
    dev = run.robot.tool_poses(run.q) - run.pose.T
    dev[:, 2] = wrap_angle(dev[:, 2])
    names = np.array(sw.CONDITIONS)
    return Result(sc, method, run.t, run.q, qd, qdd, names[codes], run.monitor, closure,
                  np.abs(dev).max(axis=1), transitions)
