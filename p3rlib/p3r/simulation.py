"""Time simulation of the P3R experiment with abrupt or smooth model switching.

Each step of length ``dt`` does what Sec. 4 describes:

1. decide the condition (monitoring, input transition, avoid collision, output
   transition) from the state at ``t_k``;
2. solve the active Davies model for the joint rates (Eq. 7): model 1 imposes the
   carriage velocity ``v_A``, model 2 imposes the clearance rate;
3. integrate Eq. (8) one Euler step, put the primaries on their targets at
   ``t_{k+1}``, and remove the remaining closure error of both circuits with the
   error virtual chain (Newton steps ``N_s dq_s = -e`` on the same network matrix).

Reported accelerations are finite differences of the Davies velocities
(``Scenario.differentiation``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy.linalg.lapack import dgetrf as _getrf
from scipy.linalg.lapack import dgetrs as _getrs

from ..kinematics.davies import COND_LIMIT
from ..kinematics.screws import wrap_angle
from . import switching as sw
from .robot import JOINTS, P3R, GenericP3R
from .scenario import Scenario, load_scenario

__all__ = ["Result", "simulate", "initial_configuration", "robot_of", "METHODS"]

METHODS = ("abrupt", "smooth")
_I = {n: i for i, n in enumerate(JOINTS)}
_PR, _A = _I["pr"], _I["A"]
_RZ, _PX, _PY = _I["rz"], _I["px"], _I["py"]
_CODES = {c: i for i, c in enumerate(sw.CONDITIONS)}


@dataclass(frozen=True)
class Result:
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

    def column(self, joint: str, kind: str = "q") -> np.ndarray:
        """One joint's column of ``q``, ``qd`` or ``qdd``."""
        if kind not in ("q", "qd", "qdd"):
            raise ValueError(f"kind must be 'q', 'qd' or 'qdd', got {kind!r}")
        if joint not in _I:
            raise ValueError(f"unknown joint {joint!r}; joints are {list(JOINTS)}")
        return getattr(self, kind)[:, _I[joint]]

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


def _solve_rates(N, s, qd):
    """Davies rates of Eq. (7) for one split, in place, and the LU of ``N_s``.

    ``qd`` (shape (10,)) holds the primary rates and zeros at the secondaries
    ``s``, so ``N @ qd = N_p qd_p``; the secondaries become ``-N_s^-1 N_p qd_p``.
    Returns ``(None, lu)`` when ``N_s`` is singular or ill-conditioned. LAPACK's
    ``getrf``/``getrs`` are called directly: at 6 x 6 the wrappers cost more
    than the arithmetic.
    """
    N_s = N[:, s]
    lu, piv, info = _getrf(N_s)
    d = [abs(x) for x in lu.diagonal().tolist()]
    if info != 0 or min(d) * COND_LIMIT <= max(d):
        sv = np.linalg.svd(N_s, compute_uv=False)
        if sv[-1] == 0 or sv[0] / sv[-1] >= COND_LIMIT:
            return None, (lu, piv)
    x, _ = _getrs(lu, piv, N @ qd)
    qd[s] = -x
    return qd, (lu, piv)


def _newton(robot, q, s, lu, t, tol=1e-11):
    """Error-virtual-chain correction of the secondaries ``s``.

    Chord Newton with the LU of ``N_s`` from the start of the step (it differs from
    the exact one by O(dt)), then full Newton if that stalls. Returns the corrected
    ``q`` and its closure error.
    """
    for it in range(30):
        e = robot.closure_tuple(q)
        err = max(map(abs, e))
        if err <= tol:
            return q, err
        if it < 8:
            dq, _ = _getrs(lu[0], lu[1], e)
        else:
            dq = np.linalg.solve(robot.network_matrix(q)[:, s], e)
        q[s] -= dq
    err = np.abs(robot.closure_error(q)).max()
    if err <= 1e-9:
        return q, err
    raise ValueError(f"the circuits could not be closed at t = {t:.4f} s "
                     f"(the pose left the robot's reach)")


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
    s = robot.model(1).secondary_index
    found = []
    seeds = [(qb, qc) for qb in np.linspace(-math.pi, math.pi, 12, endpoint=False)
             for qc in (-math.pi / 2, math.pi / 2)]
    for qb, qc in seeds:
        if len(found) == 2:  # both elbow solutions are known
            break
        q = robot.configuration([scenario.q_A0, qb, qc, pose[2] - qb - qc])
        q[[_I["px"], _I["py"], _I["rz"]]] = pose[0], pose[1], pose[2]
        for _ in range(40):
            e = robot.closure_error(q)
            if np.abs(e).max() < 1e-13:
                break
            N_s = robot.network_matrix(q)[:, s]
            try:
                step = np.linalg.solve(N_s, e)
            except np.linalg.LinAlgError:
                break
            q[s] -= step / max(1.0, np.abs(step).max() / 0.5)  # damped far away
        if np.abs(robot.closure_error(q)).max() < 1e-11:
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


class _Stepper:
    """The per-step work of one scenario: Davies rates, Euler step, error-chain closure."""

    def __init__(self, sc: Scenario, kinematics: str = "fast"):
        self.sc = sc
        self.robot = robot_of(sc, kinematics)
        self.dt = sc.dt
        self.t = np.arange(sc.n_steps) * sc.dt
        self.pose = sc.trajectory.pose(self.t)
        # per-sample (phi, x, y) and their rates as plain floats: cheap to index
        self.P = self.pose[[2, 0, 1]].T.tolist()
        self.V = sc.trajectory.velocity(self.t)[[2, 0, 1]].T.tolist()
        m1, m2 = self.robot.model(1), self.robot.model(2)
        # primaries in the order of MODEL1_PRIMARIES (A, rz, px, py) and
        # MODEL2_PRIMARIES (rz, px, py, pr)
        self.m1, self.m2 = m1, m2
        self.s1, self.s2 = m1.secondary_index, m2.secondary_index
        # predictor: fourth-order Adams-Bashforth extrapolation of the Davies rates
        # q_{k+1} ~ q_k + dt/24 (55 qd_k - 59 qd_{k-1} + 37 qd_{k-2} - 9 qd_{k-3})
        self._taylor = sc.dt * np.array([-9.0, 37.0, -59.0, 55.0]) / 24.0

    def model1(self, q, k, N=None):
        """Model-1 rates at sample ``k`` (carriage velocity imposed), and the LU of N_s."""
        N = self.robot.network_matrix(q) if N is None else N
        qd = np.zeros(10)
        qd[_A] = self.sc.v_A
        qd[_RZ], qd[_PX], qd[_PY] = self.V[k]
        qd, lu = _solve_rates(N, self.s1, qd)
        if qd is None:
            raise self.m1.singular_error(N[:, self.s1], f"model 1 at t = {self.t[k]:.4f} s")
        return qd, lu

    def model2(self, q, k, pr_rate, N=None):
        """Model-2 rates at sample ``k`` (clearance rate imposed)."""
        N = self.robot.network_matrix(q) if N is None else N
        qd = np.zeros(10)
        qd[_RZ], qd[_PX], qd[_PY] = self.V[k]
        qd[_PR] = pr_rate
        qd, lu = _solve_rates(N, self.s2, qd)
        if qd is None:
            raise self.m2.singular_error(N[:, self.s2], f"model 2 at t = {self.t[k]:.4f} s")
        return qd, lu

    def monitor_from_model2(self, N, lu, qd2, k):
        """Model-1 rates at sample ``k`` from a model-2 solution, without a second LU.

        With the tool rates fixed the robot keeps one degree of freedom (its
        redundancy): every solution of ``N qd = 0`` is ``qd2 + lam * n`` with ``n``
        the self-motion of model 2 (tool still, clearance at unit rate, one more
        back-substitution with the same LU). Model 1 is the member with
        ``qd_A = v_A``.
        """
        lu_, piv = lu
        n_s, _ = _getrs(lu_, piv, N[:, _PR])
        n = np.zeros(10)
        n[_PR] = 1.0
        n[self.s2] = -n_s
        n_a = n[_A]
        if abs(n_a) < 1e-12:  # the self-motion leaves the carriage still: model 1 singular
            return self.model1(None, k, N)[0]
        return qd2 + ((self.sc.v_A - qd2[_A]) / n_a) * n

    def advance(self, q, qd, k, lu, carriage=None, clearance=None, history=None):
        """State at ``k + 1``: a step of Eq. (8), primaries on target, closure.

        Exactly one of ``carriage`` (model 1: q_A at k+1) or ``clearance``
        (model 2: q_pr at k+1) is given. Without ``history`` the step is Euler's,
        ``q + dt qd``. With ``history``, the rates at samples k-3 to k (shape (4, 10)),
        it is the fourth-order Adams-Bashforth step: only a better predictor, so
        fewer correction steps (about one closure evaluation per step instead of
        two); the corrected positions do not depend on it. Returns
        ``(q, closure error)``.
        """
        P = self.P
        q = q + qd * self.dt if history is None else q + self._taylor @ history
        q[_RZ], q[_PX], q[_PY] = P[k + 1]
        if clearance is None:
            q[_A] = carriage
            s = self.s1
        else:
            q[_PR] = clearance
            s = self.s2
        return _newton(self.robot, q, s, lu, self.t[k + 1])

    def follow(self, q, k, poly: sw.Transition, rates=None):
        """Run model 2 along ``poly`` from sample ``k`` to its end; return (q, k) there.

        ``rates`` (shape (3, 10), optional): the rates at k-3 to k-1, for the
        Adams-Bashforth predictor of :meth:`advance`.
        """
        t = self.t
        # rows k-3..k once shifted: the slot for the current rate starts at the top
        hist = None if rates is None else np.vstack([np.zeros(10), rates])
        while t[k] < poly.t_end - 1e-9 and k < len(t) - 1:
            qd, lu = self.model2(q, k, poly.at(t[k])[1])
            if hist is not None:
                hist[:-1] = hist[1:]
                hist[-1] = qd
            q, _ = self.advance(q, qd, k, lu, clearance=_target(poly, t[k + 1]), history=hist)
            k += 1
        return q, k

    def matched_quartic(self, q, k, start, guess, iterations=25, tol=1e-10, rates=None):
        """Quartic whose end rate and acceleration equal model 1's at its own end.

        A fixed point of ``g(v1, a1)``: follow the quartic ending on ``(v1, a1)``,
        read model 1's clearance rate at the end state and one model-1 step later.
        ``g`` is smooth and close to affine, so after plain iterations the last
        three iterates give a secant estimate of its Jacobian and a jump to the
        fixed point (multisecant acceleration); every candidate is checked by
        evaluating ``g`` again.
        """
        sc = self.sc

        def g(x):
            poly = sw.quartic(self.t[k], sc.t_out, start, tuple(x))
            qe, ke = self.follow(q, k, poly, rates)
            if ke >= len(self.t) - 1:
                return None, poly
            r0, lu = self.model1(qe, ke)
            q1, _ = self.advance(qe, r0, ke, lu, carriage=qe[_A] + sc.v_A * self.dt)
            r1, _ = self.model1(q1, ke + 1)
            a_end = (r1[_PR] - r0[_PR]) / self.dt
            # the end sample may lie up to one step past t_end (t_out off the grid):
            # take the rate back to t_end
            return np.array([r0[_PR] - a_end * (self.t[ke] - poly.t_end), a_end]), poly

        xs, gs = [np.array(guess, dtype=float)], []
        scale = np.array([1.0, self.dt])  # compare accelerations as rate changes per step
        for _ in range(iterations):
            gx, poly = g(xs[-1])
            if gx is None:  # the run ends inside the transition
                return poly
            gs.append(gx)
            if np.all(np.abs(gx - xs[-1]) * scale < tol):
                return sw.quartic(self.t[k], sc.t_out, start, tuple(gx))
            nxt = gx
            if len(xs) >= 3:
                dX = np.column_stack([xs[-2] - xs[-3], xs[-1] - xs[-2]])
                dG = np.column_stack([gs[-2] - gs[-3], gs[-1] - gs[-2]])
                try:
                    J = dG @ np.linalg.inv(dX)
                    nxt = xs[-1] + np.linalg.solve(np.eye(2) - J, gx - xs[-1])
                except np.linalg.LinAlgError:
                    nxt = gx
                xs, gs = xs[-1:], gs[-1:]  # restart the secant from the new point
            xs.append(nxt)
        raise ValueError(f"the matched output transition did not converge at t = "
                         f"{self.t[k]:.4f} s; use output_end='exit'")


def simulate(scenario=None, method: str = "smooth", kinematics: str = "fast") -> Result:
    """Simulate the P3R experiment with ``"abrupt"`` or ``"smooth"`` switching.

    Parameters
    ----------
    scenario : Scenario, dict, path or None
        Anything :func:`p3rlib.p3r.scenario.load_scenario` accepts; ``None`` gives the
        reconstructed paper scenario.
    method : {"abrupt", "smooth"}
    kinematics : {"fast", "generic"}
        ``"generic"`` rebuilds every screw and ``N`` from the chains at each step:
        the same numbers, many times slower (the benchmark's baseline).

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
    """
    sc = load_scenario(scenario)
    if method not in METHODS:
        raise ValueError(f"method must be 'abrupt' or 'smooth', got {method!r}")
    run = _Stepper(sc, kinematics)
    robot, t, dt, n = run.robot, run.t, sc.dt, sc.n_steps
    smooth = method == "smooth"
    qlim = sc.clearance_limit
    anticipate = smooth and sc.trigger == "anticipate"

    q_all = np.empty((n, 10))
    qd_all = np.empty((n, 10))
    cond = np.zeros(n, dtype=int)
    mon = np.empty(n)
    closure = np.empty(n)
    q = initial_configuration(sc)
    err = float(np.abs(robot.closure_error(q)).max())
    state = sw.MONITORING
    hold = 0.0
    poly: sw.Transition | None = None
    transitions = []

    for k in range(n):
        tk = t[k]
        N = robot.network_matrix(q)
        code_before = _CODES[state]
        if state == sw.MONITORING:
            qd_m1, lu1 = run.model1(q, k, N)
            sol2 = None
        else:  # solve the active model 2; model 1 is only monitored
            pr_rate = 0.0 if state == sw.AVOID_COLLISION else poly.at(tk)[1]
            sol2 = run.model2(q, k, pr_rate, N)
            qd_m1 = run.monitor_from_model2(N, sol2[1], sol2[0], k)
            lu1 = None
        mon[k] = qd_m1[_PR]

        # -- condition logic (Sec. 4.3 and 5) --------------------------------------
        if state == sw.MONITORING:
            v0 = qd_m1[_PR]
            if v0 < 0 and (q[_PR] <= qlim or (anticipate and _dips_next(
                    q[_PR] - qlim, v0, (v0 - qd_all[k - 1, _PR]) / dt if k else 0.0, dt,
                    sc.t_in))):
                if smooth:
                    a0 = (qd_m1[_PR] - qd_all[k - 1, _PR]) / dt if k else 0.0
                    poly = sw.quintic(tk, sc.t_in, (q[_PR], qd_m1[_PR], a0), (qlim, 0.0, 0.0))
                    state = sw.INPUT_TRANSITION
                else:
                    state, hold = sw.AVOID_COLLISION, q[_PR]
                transitions.append((float(tk), state, poly))
        elif state == sw.AVOID_COLLISION:
            if qd_m1[_PR] > 0:
                if smooth:
                    v0 = qd_all[k - 1, _PR]
                    a0 = (v0 - qd_all[k - 2, _PR]) / dt if k > 1 else 0.0
                    start = (q[_PR], v0, a0)
                    guess = (mon[k], (mon[k] - mon[k - 1]) / dt)
                    if sc.output_end == "matched":
                        poly = run.matched_quartic(q, k, start, guess,
                                                   rates=qd_all[k - 3:k] if k >= 3 else None)
                    else:
                        poly = sw.quartic(tk, sc.t_out, start, guess)
                    state = sw.OUTPUT_TRANSITION
                else:
                    state = sw.MONITORING
                transitions.append((float(tk), state, poly))
        elif state == sw.INPUT_TRANSITION and tk >= poly.t_end - 1e-9:
            state, hold = sw.AVOID_COLLISION, poly.at(tk)[0]
            transitions.append((float(tk), state, None))
        elif state == sw.OUTPUT_TRANSITION and tk >= poly.t_end - 1e-9:
            state = sw.MONITORING
            transitions.append((float(tk), state, None))
        cond[k] = _CODES[state]

        # -- rates at t_k from the active model, then one step -------------------------
        if state == sw.MONITORING:
            qd, lu = (qd_m1, lu1) if lu1 is not None else run.model1(q, k, N)
        elif sol2 is not None and cond[k] == code_before:  # same model-2 condition: solved
            qd, lu = sol2
        else:
            pr_rate = 0.0 if state == sw.AVOID_COLLISION else poly.at(tk)[1]
            qd, lu = run.model2(q, k, pr_rate, N)
        q_all[k], qd_all[k], closure[k] = q, qd, err
        if k == n - 1:
            break
        # predictor: Adams-Bashforth over the last four Davies rates
        hist = qd_all[k - 3:k + 1] if k >= 3 else None
        if state == sw.MONITORING:
            q, err = run.advance(q, qd, k, lu, carriage=q[_A] + sc.v_A * dt, history=hist)
        elif state == sw.AVOID_COLLISION:
            q, err = run.advance(q, qd, k, lu, clearance=hold, history=hist)
        else:
            q, err = run.advance(q, qd, k, lu, clearance=_target(poly, t[k + 1]), history=hist)

    if sc.differentiation == "central":
        qdd = np.gradient(qd_all, dt, axis=0)
    else:
        qdd = np.vstack([np.zeros((1, 10)), np.diff(qd_all, axis=0) / dt])
        qdd[0] = qdd[1] if n > 1 else 0.0
    dev = robot.tool_poses(q_all) - run.pose.T
    dev[:, 2] = wrap_angle(dev[:, 2])
    names = np.array(sw.CONDITIONS)
    return Result(sc, method, t, q_all, qd_all, qdd, names[cond], mon, closure,
                  np.abs(dev).max(axis=1), tuple(transitions))


def _target(poly: sw.Transition, t: float) -> float:
    """Clearance the transition imposes at ``t`` (m).

    The input quintic is clamped after its end (it ends at rest on the limit, which
    avoid-collision then holds). The output quartic is continued past its end: when
    ``t_out`` is not a multiple of ``dt`` the last step overshoots ``t_end``, and
    clamping there would freeze the clearance for a fraction of a step (a spurious
    kink); the continued quartic agrees with model 1 to third order.
    """
    return poly.polynomial.value(t, clamp=poly.kind == "quintic" or t <= poly.t_end)


def _dips_next(gap, rate, acc, dt, t_in):
    """Would the input quintic started one step from now dip below the limit?

    The clearance one step ahead is predicted by its Taylor terms; the test is the
    closed-form :func:`p3rlib.p3r.switching.undershoot_margin` (no root finding).
    """
    return sw.undershoot_margin(gap + dt * (rate + 0.5 * dt * acc), rate + dt * acc, acc,
                                t_in) < 0.0
