"""Baselines on any arm, next to the paper's switching: a CBF-QP, null-space, task-priority.

Three classical velocity-level controllers run on any
:class:`~p3rlib.arms.loop.ArmScenario` (the P3R of :func:`~p3rlib.arms.examples.p3r_scenario`,
the Panda of :func:`~p3rlib.arms.examples.panda_example`), with the same tool path,
the same watched clearances and the same *nominal* motion: the rates of the
scenario's model 1 (Eq. 10), i.e. the solution of ``J q_dot = x_cmd`` with model 1's
imposed arm joints at their imposed rates (the P3R's carriage at ``v_A``, the Panda's
``j3`` still). Without an obstacle every baseline *is* model 1, as the paper's method
is while monitoring. ``x_cmd = [omega_d; p_dot_d] + K e`` is the path's tool velocity
with a closed-loop correction of the tool error ``e`` (gain ``K``); ``J`` maps joint
rates to the tool's angular velocity and the velocity of its origin. Each run is
integrated by explicit Euler at the scenario's ``dt``.

* ``"cbf_qp"``, a control-barrier-function QP (Ames et al., "Control barrier function
  based quadratic programs for safety critical systems", IEEE TAC 2017, velocity
  level): ``min |q_dot - q_dot_nom|^2`` subject to ``J q_dot = x_cmd`` and, for every
  watched clearance ``h``, ``grad h . q_dot >= -gamma (h - h_lim)``. Solved by
  qpsolvers with the Clarabel solver at every step.
* ``"null_space"``, Maciejewski and Klein (1985): ``q_dot = q_dot_nom + alpha_h
  [J_o P]^+ (v_o - J_o q_dot_nom)``, with ``P = I - J^+ J``, ``J_o = grad h``, an
  escape speed ``v_o`` and the smooth activation ``alpha_h`` of
  :func:`~p3rlib.studies.baselines.smooth_activation` (0 above ``activation``, 1 at
  the limit): the P3R baseline of :mod:`p3rlib.studies.baselines`, on any arm.
* ``"task_priority"``, Siciliano and Slotine (1991) two-level priority: the same
  projection, the second task a clearance *regulated* to the activation distance,
  ``h_dot_d = k_o (activation - h)``, weighted by the same activation.

``[.]^+`` of the secondary term is damped least squares (``damping``).

:func:`comparison_table` measures these and the paper's method (abrupt and smooth,
triggers ``"limit"`` and ``"anticipate"``) with the same metrics on the P3R and the
Panda: minimum clearance and intrusion, observed continuity orders of velocity,
acceleration and torque under ``dt`` refinement, peak ratios to every actuator limit,
tool error, compute time per step, and the parameters one has to tune.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..arms.actuators import LIMIT_KINDS, ActuatorLimits, p3r_limits, panda_limits
from ..arms.dynamics import ArmDynamics, limit_ratios, p3r_dynamics, panda_dynamics, run_dynamics
from ..arms.examples import p3r_scenario, panda_example
from ..arms.loop import ArmScenario, accelerations, simulate_arm
from ..kinematics.screws import check_scalar, log_pose, wrap_angle
from .baselines import smooth_activation
from .continuity import observed_order
from .fit import fitted_scenario

__all__ = ["QP_METHODS", "PAPER_METHODS", "QPRun", "arm_tool_jacobian", "clearance_gradient",
           "nominal_rates", "baseline_run", "paper_run", "baseline_metrics", "comparison_table",
           "PARAMETERS", "ARM_CASES", "arm_case"]

#: The baselines of this module.
QP_METHODS: tuple[str, ...] = ("cbf_qp", "null_space", "task_priority")
#: The paper's method: (switching, trigger).
PAPER_METHODS: tuple[tuple[str, str], ...] = (("abrupt", "limit"), ("abrupt", "anticipate"),
                                              ("smooth", "limit"), ("smooth", "anticipate"))
#: What each method asks its user to choose (the "parameters to tune" column).
PARAMETERS = {
    "cbf_qp": "gamma (barrier gain), K (tool feedback), QP weights",
    "null_space": "activation distance, escape speed v_o, damping, K",
    "task_priority": "activation distance, k_o, damping, K",
    "abrupt": "trigger, model choice (primaries)",
    "smooth": "t_in, t_out, trigger, model choice (primaries)",
}


@dataclass(frozen=True, eq=False)
class QPRun:
    """One run of a baseline (:func:`baseline_run`), shaped like a ``Result`` for
    :func:`~p3rlib.arms.dynamics.run_dynamics`.

    Attributes
    ----------
    scenario : ArmScenario
    method : str
    t : numpy.ndarray, shape (k,)
    arm_q, arm_qd, arm_qdd : numpy.ndarray, shape (k, n)
        The arm's joints, their rates and accelerations (central differences).
    clearance : numpy.ndarray, shape (k, tasks)
        Each watched clearance (the mechanism's secondaries, in order), m or rad.
    tool_error : numpy.ndarray, shape (k,)
        Largest tool deviation from the path: position components (m) and the angle
        between the orientations (rad).
    step_time : float
        Wall time per step of the controller and integrator (s).
    active : numpy.ndarray of bool, shape (k,)
        Whether the barrier constraint (or the activation) was engaged.

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario(dt=0.01))
    >>> r = baseline_run(sc, "null_space")
    >>> r.arm_qd.shape, bool(r.active.any())
    ((101, 4), True)
    """

    scenario: ArmScenario
    method: str
    t: np.ndarray
    arm_q: np.ndarray
    arm_qd: np.ndarray
    arm_qdd: np.ndarray
    clearance: np.ndarray
    tool_error: np.ndarray
    step_time: float
    active: np.ndarray


def arm_tool_jacobian(arm, q) -> np.ndarray:
    """``J`` with ``J q_dot = [omega; p_dot]``: the tool's angular velocity and its origin's
    velocity (3 x n in the plane, ``[phi_dot; x_dot; y_dot]``; 6 x n in space).

    Examples
    --------
    >>> from p3rlib.arms.catalog import p3r_arm
    >>> arm_tool_jacobian(p3r_arm(), [0.0, 0.0, 0.0, 0.0]).tolist()
    [[0.0, 1.0, 1.0, 1.0], [1.0, 0.0, 0.0, 0.0], [0.0, 5.0, 3.0, 1.0]]
    """
    Js = arm.space_jacobian(q)
    T = arm.tool_pose(q)
    if arm.planar:
        px, py = T[0, 2], T[1, 2]
        J = Js.copy()
        J[1] = Js[1] - py * Js[0]
        J[2] = Js[2] + px * Js[0]
        return J
    p = T[:3, 3]
    P = np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])
    return np.vstack([Js[:3], Js[3:] - P @ Js[:3]])


def _tool_error_vector(arm, q, pose) -> np.ndarray:
    """``[rotation error; position error]`` (desired minus actual, base frame)."""
    T = arm.tool_pose(q)
    if arm.planar:
        x, y, phi = (float(v) for v in pose)
        return np.array([wrap_angle(phi - math.atan2(T[1, 0], T[0, 0])),
                         x - T[0, 2], y - T[1, 2]])
    Td = np.asarray(pose, dtype=float)
    E = np.eye(4)
    E[:3, :3] = Td[:3, :3] @ T[:3, :3].T
    w = log_pose(E)[:3]
    return np.concatenate([w, Td[:3, 3] - T[:3, 3]])


def _tool_deviation(arm, q, pose) -> float:
    e = _tool_error_vector(arm, q, pose)
    if arm.planar:
        return float(np.abs(e).max())
    return float(max(np.abs(e[3:]).max(), np.linalg.norm(e[:3])))


def _command(arm, q, t, path, K):
    pose, vel = path(t)
    vel = np.asarray(vel, dtype=float)
    if arm.planar:
        v = np.array([vel[2], vel[0], vel[1]])   # (x_dot, y_dot, phi_dot) -> rows of J
    else:
        v = vel.copy()                           # (omega, p_dot)
    return v + K * _tool_error_vector(arm, q, pose)


def clearance_gradient(task, q, eps: float = 1e-7) -> np.ndarray:
    """``grad h``: the watched task's measure differentiated by central differences.

    Examples
    --------
    >>> from p3rlib.arms.catalog import panda_arm
    >>> from p3rlib.arms.tasks import JointLimitMargin
    >>> task = JointLimitMargin(panda_arm(), "j2", "upper")   # the margin shrinks as j2 grows
    >>> np.round(clearance_gradient(task, np.zeros(7)), 9) + 0.0
    array([ 0., -1.,  0.,  0.,  0.,  0.,  0.])
    """
    q = np.asarray(q, dtype=float)
    g = np.empty(q.size)
    for i in range(q.size):
        dq = np.zeros(q.size)
        dq[i] = eps
        g[i] = (task.measure(q + dq) - task.measure(q - dq)) / (2 * eps)
    return g


def nominal_rates(scenario: ArmScenario, q, t: float, x_cmd) -> tuple[np.ndarray, np.ndarray]:
    """Model 1's rates: ``J q_dot = x_cmd`` with its imposed arm joints at their rates.

    Returns ``(q_dot_nom, J)``.

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario(dt=0.01))
    >>> q = sc.start_state[sc.mechanism.arm_index]
    >>> qd, J = nominal_rates(sc, q, 0.0, np.zeros(3))   # the tool still: only A moves
    >>> bool(np.allclose(J @ qd, 0.0)), bool(np.isclose(qd[0], sc.imposed_rate("A", 0.0)))
    (True, True)
    """
    arm = scenario.mechanism.arm
    J = arm_tool_jacobian(arm, q)
    imposed = [j for j in scenario.model1 if j in arm.joints]
    rows = [J]
    rhs = [x_cmd]
    for j in imposed:
        e = np.zeros(arm.n)
        e[arm.joints.index(j)] = 1.0
        rows.append(e[None])
        rhs.append(np.atleast_1d(scenario.imposed_rate(j, t)))
    A, b = np.vstack(rows), np.concatenate(rhs)
    return np.linalg.lstsq(A, b, rcond=None)[0], J


def _watched(scenario: ArmScenario, limits):
    tasks = list(scenario.mechanism.secondaries)
    if limits is None:
        lims = [scenario.clearance_limit] * len(tasks)
    elif isinstance(limits, Mapping):
        lims = [float(limits.get(t.name, scenario.clearance_limit)) for t in tasks]
    else:
        raise ValueError("limits must be a mapping task name -> limit")
    return tasks, lims


def _dls_row(a: np.ndarray, damping: float) -> np.ndarray:
    """``a^T (a a^T + damping^2)^-1`` of a row ``a``."""
    return a / (a @ a + damping ** 2)


def baseline_run(scenario: ArmScenario, method: str = "cbf_qp", *, gamma: float = 20.0,
                 clik_gain: float = 20.0, activation: float | None = None,
                 escape_speed: float = 0.5, k_o: float = 10.0, damping: float = 0.05,
                 limits=None) -> QPRun:
    """Run one baseline on ``scenario``: its path, clearances, start and time step.

    Parameters
    ----------
    scenario : ArmScenario
    method : {"cbf_qp", "null_space", "task_priority"}
    gamma : float
        Barrier gain of the CBF-QP (1/s).
    clik_gain : float
        ``K``, the tool error feedback (1/s).
    activation : float, optional
        Clearance at which null-space and task-priority start acting (default: the
        limit plus a third of the start clearance's margin over it).
    escape_speed, k_o : float
        Null-space's escape speed (m/s, or the unit of the clearance per s) and
        task-priority's clearance gain (1/s).
    damping : float
        Damping of the secondary term's inverse (units of ``grad h``).
    limits : mapping, optional
        Task name -> clearance limit (default: the scenario's ``clearance_limit``
        for every watched task).

    Returns
    -------
    QPRun

    Raises
    ------
    ValueError
        An unknown method, or a CBF-QP that has no solution at some step (the
        self-motion lost its grip on the clearance), naming the time.

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario(dt=0.01))
    >>> r = baseline_run(sc, "cbf_qp")
    >>> bool(r.clearance.min() >= sc.clearance_limit - 1e-6), bool(r.tool_error.max() < 1e-2)
    (True, True)
    """
    if method not in QP_METHODS:
        raise ValueError(f"method must be one of {list(QP_METHODS)}, got {method!r}")
    if not isinstance(scenario, ArmScenario):
        raise ValueError(f"scenario must be an ArmScenario, got {type(scenario).__name__}")
    gamma = check_scalar(gamma, "gamma", positive=True)
    clik_gain = check_scalar(clik_gain, "clik_gain", allow_zero=True)
    arm = scenario.mechanism.arm
    tasks, lims = _watched(scenario, limits)
    dt, n_steps = scenario.dt, scenario.n_steps
    t = np.arange(n_steps) * dt
    q = scenario.start_state[scenario.mechanism.arm_index].copy()
    h0 = [task.measure(q) for task in tasks]
    if activation is None:
        activation = [lim + (h - lim) / 3.0 for h, lim in zip(h0, lims, strict=True)]
    else:
        activation = [check_scalar(activation, "activation")] * len(tasks)
    if method == "cbf_qp":
        from qpsolvers import solve_qp
        from scipy.sparse import csc_matrix
        P_qp = csc_matrix(np.eye(arm.n))
    Q = np.empty((n_steps, arm.n))
    Qd = np.empty((n_steps, arm.n))
    H = np.empty((n_steps, len(tasks)))
    err = np.empty(n_steps)
    active = np.zeros(n_steps, dtype=bool)
    eye = np.eye(arm.n)
    start = time.perf_counter()
    for k in range(n_steps):
        tk = float(t[k])
        x_cmd = _command(arm, q, tk, scenario.path, clik_gain)
        qd_nom, J = nominal_rates(scenario, q, tk, x_cmd)
        h = np.array([task.measure(q) for task in tasks])
        grads = np.array([clearance_gradient(task, q) for task in tasks])
        if method == "cbf_qp":
            G = -grads
            hb = gamma * (h - np.asarray(lims))
            qd = solve_qp(P_qp, -qd_nom, csc_matrix(G), hb, csc_matrix(J), x_cmd,
                          solver="clarabel")
            if qd is None:
                raise ValueError(f"the CBF-QP has no solution at t = {tk:.6g} s: the "
                                 f"self-motion cannot hold the clearance")
            active[k] = bool(np.any(G @ qd >= hb - 1e-9 * max(1.0, np.abs(hb).max())))
        else:
            Jp = np.linalg.pinv(J)
            P = eye - Jp @ J
            qd = qd_nom.copy()
            for i, lim in enumerate(lims):
                alpha = float(smooth_activation(h[i], activation[i], lim))
                if alpha <= 0.0:
                    continue
                active[k] = True
                Jo = grads[i] @ P
                target = (escape_speed if method == "null_space"
                          else k_o * (activation[i] - h[i]))
                qd = qd + alpha * _dls_row(Jo, damping) * (target - grads[i] @ qd)
        Q[k], Qd[k], H[k] = q, qd, h
        err[k] = _tool_deviation(arm, q, scenario.path(tk)[0])
        q = q + dt * qd
    step_time = (time.perf_counter() - start) / n_steps
    return QPRun(scenario, method, t, Q, Qd, accelerations(Qd, dt, "central"), H, err,
                 step_time, active)


def paper_run(scenario: ArmScenario, method: str):
    """:func:`~p3rlib.arms.loop.simulate_arm` timed: ``(Result, wall time per step)``.

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario(dt=0.01))
    >>> r, step = paper_run(sc, "smooth")
    >>> r.method, step > 0
    ('smooth', True)
    """
    start = time.perf_counter()
    r = simulate_arm(scenario, method, limits=None)
    return r, (time.perf_counter() - start) / scenario.n_steps


def _largest_step(x: np.ndarray) -> float:
    """Largest one-step change of any column of ``x`` over the run."""
    return float(np.abs(np.diff(x, axis=0)).max())


def baseline_metrics(run, dynamics: ArmDynamics, limits: ActuatorLimits, step_time: float
                ) -> dict:
    """The table's measures of one run (a ``Result`` or a :class:`QPRun`).

    Returns
    -------
    dict
        ``min_clearance``, ``intrusion`` (how far below the limit, >= 0), ``tool_error``
        (max), ``step_time`` (s), the largest one-step changes ``step_qd``,
        ``step_qdd``, ``step_tau`` and ``ratio_<kind>`` (largest over the joints, NaN
        without a bound) for each kind of :data:`~p3rlib.arms.actuators.LIMIT_KINDS`.

    Examples
    --------
    >>> from p3rlib.arms.actuators import p3r_limits
    >>> from p3rlib.arms.dynamics import p3r_dynamics
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario(dt=0.01))
    >>> r, step = paper_run(sc, "smooth")
    >>> m = baseline_metrics(r, p3r_dynamics(), p3r_limits(), step)
    >>> m["intrusion"] > 0, math.isnan(m["ratio_torque"])   # limit trigger: it dips; no limits
    (True, True)
    """
    sc = run.scenario
    if isinstance(run, QPRun):
        h = run.clearance.min(axis=1)
        tool = float(run.tool_error.max())
    else:
        h = run.task_measure
        tool = float(run.tool_error.max())
    rd = run_dynamics(run, dynamics)
    rows = limit_ratios(rd, limits)
    out = {"min_clearance": float(h.min()),
           "intrusion": float(max(sc.clearance_limit - h.min(), 0.0)),
           "tool_error": tool, "step_time": float(step_time),
           "step_qd": _largest_step(rd.qd), "step_qdd": _largest_step(rd.qdd),
           "step_tau": _largest_step(rd.tau)}
    for kind in LIMIT_KINDS:
        vals = [r[f"ratio_{kind}"] for r in rows]
        out[f"ratio_{kind}"] = (math.nan if all(math.isnan(v) for v in vals)
                                else float(np.nanmax(vals)))
    return out


#: The arms the comparisons run on: name -> (scenario of (dt, trigger), dynamics, limits);
#: the P3R's is the one scenario of the notebooks (:func:`~p3rlib.studies.fit.fitted_scenario`).
ARM_CASES = {
    "p3r": (lambda dt, trigger: p3r_scenario(fitted_scenario().replace(dt=dt, trigger=trigger)),
            p3r_dynamics, p3r_limits),
    "panda": (lambda dt, trigger: panda_example(dt=dt, trigger=trigger),
              panda_dynamics, panda_limits),
}


def arm_case(name: str):
    """``(scenario(dt, trigger), dynamics, limits)`` of a compared arm (:data:`ARM_CASES`).

    Examples
    --------
    >>> arm_case("ur5")
    Traceback (most recent call last):
    ...
    ValueError: unknown arm 'ur5'; choose among ['p3r', 'panda']
    """
    if name not in ARM_CASES:
        raise ValueError(f"unknown arm {name!r}; choose among {sorted(ARM_CASES)}")
    make, dyn_of, lim_of = ARM_CASES[name]
    return make, dyn_of(), lim_of()


def comparison_table(arms=("p3r", "panda"), dts=(0.002, 0.001), methods=None,
                     **baseline_kwargs) -> list[dict]:
    """The paper's method and the baselines on each arm, measured alike (computed).

    Parameters
    ----------
    arms : sequence of {"p3r", "panda"}
    dts : sequence of float
        At least two time steps (s); the orders are fitted over them, every other
        measure is taken at the finest.
    methods : sequence, optional
        Among ``"abrupt/limit"``, ``"abrupt/anticipate"``, ``"smooth/limit"``,
        ``"smooth/anticipate"`` and :data:`QP_METHODS` (default all).
    **baseline_kwargs
        Passed to :func:`baseline_run`.

    Returns
    -------
    list of dict
        One row per arm and method: ``arm``, ``method``, the measures of
        :func:`baseline_metrics` at the finest step (``step_time``: the wall time of
        the whole run, set-up included, per sample, of every method alike; one run,
        so as loaded as the machine was: ``benchmarks/bench_baselines.py`` measures it
        over rounds), ``order_qd``, ``order_qdd`` and
        ``order_tau`` (:func:`~p3rlib.studies.continuity.observed_order` of the
        largest one-step change: about 1 continuous, 0 a jump, -1 the derivative of
        a jump), and ``parameters`` (what must be tuned).

    Examples
    --------
    >>> comparison_table(dts=(0.001,))
    Traceback (most recent call last):
    ...
    ValueError: dts must be at least two distinct time steps, got [0.001]
    """
    dts = tuple(float(d) for d in dts)
    if len(dts) < 2 or len(set(dts)) != len(dts):
        raise ValueError(f"dts must be at least two distinct time steps, got {list(dts)}")
    all_methods = [f"{m}/{tr}" for m, tr in PAPER_METHODS] + list(QP_METHODS)
    methods = all_methods if methods is None else list(methods)
    bad = [m for m in methods if m not in all_methods]
    if bad:
        raise ValueError(f"unknown method(s) {bad}; choose among {all_methods}")
    finest = int(np.argmin(dts))
    rows = []
    for arm_name in arms:
        make, dyn, lim = arm_case(arm_name)
        for m in methods:
            per_dt = []
            for dt in dts:
                if "/" in m:
                    switching, trigger = m.split("/")
                    run, step = paper_run(make(dt, trigger), switching)
                else:  # timed as paper_run times simulate_arm: the whole call per sample
                    sc = make(dt, "limit")
                    start = time.perf_counter()
                    run = baseline_run(sc, m, **baseline_kwargs)
                    step = (time.perf_counter() - start) / sc.n_steps
                per_dt.append(baseline_metrics(run, dyn, lim, step))
            row = {"arm": arm_name, "method": m, **per_dt[finest]}
            for kind in ("qd", "qdd", "tau"):
                vals = [p[f"step_{kind}"] for p in per_dt]
                row[f"order_{kind}"] = (observed_order(dts, vals) if min(vals) > 0
                                        else math.nan)
            row["parameters"] = PARAMETERS[m.split("/")[0]]
            rows.append(row)
    return rows
