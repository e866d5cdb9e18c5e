"""The time loop of the switching method for any arm and one secondary task (Sec. 4-5).

An :class:`ArmScenario` describes one experiment in the paper's terms: a
:class:`~p3rlib.arms.tasks.TaskMechanism` (an arm closed by its main task, the PPR
or 3P3R chain to the tool, and one secondary task: a clearance to a circle or a
sphere, or a joint-limit margin), the desired tool path, the two Davies models
(Eq. 10-11 generalised: model 1 imposes the tool and some arm joints, model 2 the
tool and the task's coordinate in place of one of those joints), the limit of the
task's coordinate and the transition times. :func:`simulate_arm` runs it with
abrupt or smooth switching and returns an :class:`Result`.

Each step of length ``dt`` does what Sec. 4 describes, one method of
:class:`ArmStepper` each, as :class:`p3rlib.p3r.simulation.Stepper` does for the P3R:

1. :meth:`ArmStepper.solve`: ``N(q)`` and the Davies rates of the model in force
   (Eq. 7, :meth:`~p3rlib.kinematics.davies.DaviesModel.solve_in_place`);
   :meth:`ArmStepper.monitor_rate`: model 1's rate of the task's coordinate (the
   exit test), whichever model is in force;
2. the switching policy (:mod:`p3rlib.arms.policy`) decides the condition from the
   state at ``t_k``; when it changes, the rates are solved again;
3. :meth:`ArmStepper.advance`: one step of Eq. (8) (Euler's, or the fourth-order
   Adams-Bashforth predictor), the primaries put on their targets at ``t_k+1``, and
   the closure error of every circuit removed by the error virtual chain (Sec. 4.1,
   :func:`~p3rlib.kinematics.closure.close_circuits`) to 1e-11.

The P3R is one instance (:func:`p3rlib.arms.examples.p3r_scenario`): the loop gives
:func:`p3rlib.p3r.simulation.simulate`'s runs to round-off (``tests/arms/test_generic_loop.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from contextlib import nullcontext
from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Protocol, runtime_checkable

import numpy as np

from ..kinematics.closure import ClosureError, close_circuits
from ..kinematics.davies import PrimaryChoiceError, SingularNetworkError
from ..kinematics.integration import STEP_CLOSURE, adams_ready, adams_weights, check_steps
from ..kinematics.lapack import one_blas_thread
from ..kinematics.screws import (
    _log_pose,
    _pose_inverse,
    check_scalar,
    check_vector,
    describe_value,
    wrap_angle,
)
from . import switching as sw
from .actuators import ActuatorLimits
from .models import propose_primaries
from .policy import (
    MONITORING,
    OUTPUT_ENDS,
    TRIGGERS,
    AbruptPolicy,
    Condition,
    PolicyRun,
    SmoothPolicy,
    SwitchingPolicy,
    TaskCoordinate,
    history_breaks,
)
from .tasks import JointLimitMargin, TaskMechanism, _xyz_angles

__all__ = ["ArmScenario", "ArmStepper", "Result", "JointColumns", "RunEvents", "check_arm_run",
           "Backend",
           "Recorded",
           "simulate_arm", "check_run_settings",
           "time_loop", "steps",
           "matched_quartic", "accelerations", "policy_for", "policy_of", "task_coordinate",
           "path_samples", "METHODS", "MAX_STEPS", "MIN_DT", "sample_count"]

#: The switching methods :func:`simulate_arm` knows by name.
METHODS: tuple[str, ...] = ("abrupt", "smooth")


def sample_count(duration: float, dt: float) -> int:
    """Samples of a run: ``t = k dt`` for every ``k`` with ``k dt <= duration``, t = 0
    included, so ``floor(duration / dt) + 1`` (a ratio within 1e-9 of an integer counts
    as that integer: 1 s / 1 ms gives 1001 samples, not 1000).

    The one rule for every run (the P3R's :attr:`~p3rlib.p3r.scenario.Scenario.n_steps`
    and :attr:`ArmScenario.n_steps`): a ``dt`` that does not divide ``duration`` ends
    the run at the last sample before it, never after.

    Examples
    --------
    >>> sample_count(1.0, 0.001), sample_count(1.0, 0.00201), sample_count(0.3, 0.1)
    (1001, 498, 4)
    >>> sample_count(1.0, 0.0)
    Traceback (most recent call last):
    ...
    ValueError: dt must be a positive time step in s, got 0.0
    """
    duration = check_scalar(duration, "duration", positive=True,
                            expected="a positive time in s")
    dt = check_scalar(dt, "dt", positive=True, expected="a positive time step in s")
    ratio = duration / dt
    if not math.isfinite(ratio):
        raise ValueError(f"duration / dt = {duration:g} s / {dt:g} s is not a finite number of "
                         f"steps")
    return int(math.floor(ratio + 1e-9)) + 1


#: Most samples a scenario (the P3R's or any arm's) may ask for. A run keeps several
#: arrays of joint columns per sample (``q``, ``qd``, ``qdd``, ...), each 80 MB at this
#: length for the P3R's 10 joints; the paper's run has 1001 samples.
MAX_STEPS: int = 10**6
#: Smallest time step in s. Below it the transition polynomials (coefficients in
#: ``1 / t^5``) leave the range of floats long before anything physical happens.
MIN_DT: float = 1e-9
_CODES = sw.CODES
# the error virtual chain of a step (kinematics.integration: one set for every engine)
_TOL, _MAX_ITER, _ACCEPT, _CHORD = STEP_CLOSURE


# -- the desired tool path ------------------------------------------------------------

def path_samples(path: Callable, t, planar: bool, names: Sequence[str] = (),
                 reference=None):
    """The main task's virtual joints and their rates along ``path`` at the times ``t``.

    ``path(t)`` gives the desired tool pose and velocity at one time ``t`` (s); a
    path may also have ``path.samples(t)``, giving both for all the times at once
    (arrays of shape (n, 3) and (n, 3) in the plane, (n, 4, 4) and (n, 6) in space):

    * planar: ``((x, y, phi), (x_dot, y_dot, phi_dot))``, which *are* the PPR chain's
      displacements and rates (m, rad);
    * spatial: ``(T, (omega, p_dot))``: the 4x4 tool pose and the tool's velocity as
      its angular velocity ``omega`` and its origin's velocity ``p_dot``, both in the
      base frame (6 numbers; this is not the spatial twist ``[omega; v_O]``, whose
      ``v_O = p_dot - omega x p``). The 3P3R chain's displacements are ``(p, rx, ry,
      rz)`` with ``R = Rx(rx) Ry(ry) Rz(rz)``, its angles unwrapped from one sample
      to the next; its rates are ``p_dot`` and the angle rates with ``omega = rx' x
      + ry' Rx(rx) y + rz' Rx(rx) Ry(ry) z`` (in closed form: the solution of ``J(q_v)
      q_v_dot = [omega; p_dot - omega x p]`` with the chain's own screws). With the
      chain's ``reference`` ``R_ref`` (:class:`~p3rlib.arms.tasks.ToolTask`), the
      angles are those of ``R_ref^T R`` and the rates those of ``R_ref^T omega``.

    Parameters
    ----------
    path : callable
    t : array_like, shape (n,)
    planar : bool
    names : sequence of str
        For messages only.
    reference : numpy.ndarray, shape (3, 3), optional
        The 3P3R chain's reference orientation (space only; default the base axes).

    Returns
    -------
    values, rates : numpy.ndarray, shape (n, 3) or (n, 6)

    Raises
    ------
    ValueError
        A sample of the wrong shape, not finite, or (in space) a pose that is not
        rigid or an orientation at the 3P3R chain's singularity ``ry = +-pi/2``.

    Examples
    --------
    >>> v, r = path_samples(lambda t: ((t, 0.0, 0.0), (1.0, 0.0, 0.0)), [0.0, 0.5], True)
    >>> v[1], r[1]
    (array([0.5, 0. , 0. ]), array([1., 0., 0.]))
    """
    from .arm import rigid_pose

    t = np.asarray(t, dtype=float)
    n = t.size
    dof = 3 if planar else 6
    what = f" ({', '.join(names)})" if names else ""
    if hasattr(path, "samples"):  # every sample at once
        return _vector_samples(path, t, planar, what, reference)
    values, rates = np.empty((n, dof)), np.empty((n, dof))
    for k, tk in enumerate(t.tolist()):
        try:
            pose, vel = path(tk)
        except (TypeError, ValueError) as e:
            if isinstance(e, ValueError) and "path" in str(e):
                raise
            raise ValueError(f"path(t) must return (pose, velocity); at t = {tk:.6g} s it "
                             f"raised {type(e).__name__}: {e}") from None
        if planar:
            values[k] = check_vector(pose, f"the path's pose (x, y, phi) at t = {tk:.6g} s", 3)
            rates[k] = check_vector(vel, f"the path's velocity at t = {tk:.6g} s{what}", 3)
            continue
        T = rigid_pose(pose, f"the path's pose at t = {tk:.6g} s", 4)
        vel = check_vector(vel, f"the path's velocity (omega, p_dot) at t = {tk:.6g} s{what}", 6)
        if reference is not None:  # the orientation and omega relative to R_ref
            T = T.copy()
            T[:3, :3] = reference.T @ T[:3, :3]
            vel = np.concatenate([reference.T @ vel[:3], vel[3:]])
        a, b, c = _xyz_angles(T[:3, :3])
        cb = math.cos(b)
        if abs(cb) < 1e-3:
            raise ValueError(f"the path's orientation at t = {tk:.6g} s is at the 3P3R "
                             f"chain's singularity (ry = {b:.6g}, +-pi/2): turn the tool "
                             f"frame, or the path{_ANCHOR}")
        if k:  # unwrap: the chain's angles move continuously
            pa, pb, pc = values[k - 1, 3:]
            a += 2 * math.pi * round((pa - a) / (2 * math.pi))
            b += 2 * math.pi * round((pb - b) / (2 * math.pi))
            c += 2 * math.pi * round((pc - c) / (2 * math.pi))
        values[k, :3] = T[:3, 3]
        values[k, 3:] = a, b, c
        # omega = a' x + b' Rx(a) y + c' Rx(a) Ry(b) z, solved in closed form; the
        # prismatic joints along x, y, z move at p_dot
        wx, wy, wz = vel[:3].tolist()
        ca, sa = math.cos(a), math.sin(a)
        cd = (ca * wz - sa * wy) / cb
        rates[k, :3] = vel[3:]
        rates[k, 3:] = wx - cd * math.sin(b), ca * wy + sa * wz, cd
    return values, rates


#: How to move the 3P3R chain's singularity away (the end of its error message).
_ANCHOR = (", or anchor the chain at the path's start orientation (ToolTask(arm, "
           "reference=R0); circle_scenario does)")


def _vector_samples(path, t: np.ndarray, planar: bool, what: str, reference=None):
    """:func:`path_samples` from ``path.samples(t)``: the same values, with numpy."""
    n = t.size
    try:
        pose, vel = (np.array(a, dtype=float) for a in path.samples(t))
    except (TypeError, ValueError) as e:
        raise ValueError(f"path.samples(t) must return (poses, velocities) arrays; it raised "
                         f"{type(e).__name__}: {e}") from None
    shapes = ((n, 3), (n, 3)) if planar else ((n, 4, 4), (n, 6))
    if (pose.shape, vel.shape) != shapes:
        raise ValueError(f"path.samples(t) must give arrays of shapes {shapes[0]} and "
                         f"{shapes[1]}, got {pose.shape} and {vel.shape}")
    bad = ~(np.isfinite(pose).reshape(n, -1).all(axis=1) & np.isfinite(vel).all(axis=1))
    if bad.any():
        raise ValueError(f"path.samples(t) gave values that are not finite at t = "
                         f"{t[np.argmax(bad)]:.6g} s{what}")
    if planar:
        return pose, vel
    R = pose[:, :3, :3]
    off = np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max(axis=(1, 2))
    bottom = np.abs(pose[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(axis=1)
    bad = (off > 1e-9) | (bottom > 1e-9) | (np.linalg.det(R) < 0)
    if bad.any():
        k = int(np.argmax(bad))
        raise ValueError(f"the path's pose at t = {t[k]:.6g} s must be a rigid homogeneous "
                         f"matrix: last row [0, 0, 0, 1] and an orthonormal rotation part "
                         f"with determinant +1 (|R^T R - I| = {off[k]:.3g})")
    if reference is not None:  # the orientation and omega relative to R_ref
        R = reference.T @ R
        vel = vel.copy()
        vel[:, :3] = vel[:, :3] @ reference
    b = np.arctan2(R[:, 0, 2], np.hypot(R[:, 0, 0], R[:, 0, 1]))   # _xyz_angles, per row
    a = np.arctan2(-R[:, 1, 2], R[:, 2, 2])
    c = np.arctan2(-R[:, 0, 1], R[:, 0, 0])
    cb = np.cos(b)
    sing = np.abs(cb) < 1e-3
    if sing.any():
        k = int(np.argmax(sing))
        raise ValueError(f"the path's orientation at t = {t[k]:.6g} s is at the 3P3R "
                         f"chain's singularity (ry = {b[k]:.6g}, +-pi/2): turn the tool "
                         f"frame, or the path{_ANCHOR}")
    values = np.empty((n, 6))
    values[:, :3] = pose[:, :3, 3]
    two_pi = 2 * math.pi
    for j, x in enumerate((a, b, c)):  # unwrapped as path_samples does, sample by sample
        turns = np.concatenate([[0.0], np.cumsum(np.round((x[:-1] - x[1:]) / two_pi))])
        values[:, 3 + j] = x + two_pi * turns
    a, b = values[:, 3], values[:, 4]
    ca, sa = np.cos(a), np.sin(a)
    wx, wy, wz = vel[:, 0], vel[:, 1], vel[:, 2]
    cd = (ca * wz - sa * wy) / np.cos(b)
    rates = np.empty((n, 6))
    rates[:, :3] = vel[:, 3:]
    rates[:, 3], rates[:, 4], rates[:, 5] = wx - cd * np.sin(b), ca * wy + sa * wz, cd
    return values, rates


# -- the scenario ---------------------------------------------------------------------

def _rate_spec(value, joint: str):
    if callable(value):
        return value
    return check_scalar(value, f"joint_rates[{joint!r}]",
                        expected="a finite rate (rad/s or m/s) or a function of t")


def check_run_settings(scenario) -> None:
    """Check and normalise, in place, what a run of an arm scenario is made of beyond its
    tasks: ``path``, ``q0``, ``dt``, ``duration``, ``t_in``, ``t_out``, ``trigger``,
    ``output_end``, ``differentiation``, ``predictor`` and ``length`` (one rule for
    :class:`ArmScenario` and :class:`~p3rlib.arms.multitask.MultiTaskScenario`).

    Examples
    --------
    >>> from p3rlib.arms.examples import panda_example
    >>> panda_example().replace(dt=0.0)
    Traceback (most recent call last):
    ...
    ValueError: dt must be a positive time step in s, got 0.0
    """
    self, mech, put = scenario, scenario.mechanism, object.__setattr__
    if not callable(self.path):
        raise ValueError(f"path must be a function of t giving (pose, velocity), "
                         f"got {type(self.path).__name__}")
    put(self, "q0", mech.arm.check_q(self.q0).copy())
    dt = check_scalar(self.dt, "dt", positive=True, expected="a positive time step in s")
    if dt < MIN_DT:
        raise ValueError(f"dt must be at least {MIN_DT} s, got {dt}")
    duration = check_scalar(self.duration, "duration", positive=True,
                            expected="a positive time in s")
    if duration / dt + 1 > MAX_STEPS:
        raise ValueError(f"duration / dt asks for {duration / dt:.3g} steps; at most "
                         f"{MAX_STEPS - 1} are allowed")
    put(self, "dt", dt)
    put(self, "duration", duration)
    for name in ("t_in", "t_out"):
        v = check_scalar(getattr(self, name), name, positive=True,
                         expected="a positive time in s")
        if v < dt:
            raise ValueError(f"{name} ({v} s) must be at least dt ({dt} s): a transition "
                             f"shorter than one time step has no sample inside it")
        put(self, name, v)
    for name, allowed in (("trigger", TRIGGERS), ("output_end", OUTPUT_ENDS),
                          ("differentiation", ("central", "backward")),
                          ("predictor", ("adams", "euler"))):
        if getattr(self, name) not in allowed:
            raise ValueError(f"{name} must be one of {list(allowed)}, "
                             f"got {describe_value(getattr(self, name))}")
    if self.length is not None:
        put(self, "length", check_scalar(self.length, "length", positive=True,
                                         expected="a positive finite length in m"))


@dataclass(frozen=True, eq=False)
class ArmScenario:
    """One experiment of the switching method on an arm: tasks, path, models, limits.

    Parameters
    ----------
    mechanism : TaskMechanism
        The arm closed by its main task and one secondary task (more are allowed;
        ``task`` picks the one that switches).
    path : callable
        ``path(t)``: the desired tool pose and velocity (see :func:`path_samples`).
    q0 : array_like
        The arm's start configuration (its joints only). The circuits are closed on
        the path's start pose by the error virtual chain with model 1's primaries
        held, so ``q0`` may be approximate.
    clearance_limit : float
        The limit ``q_lim`` of the task's coordinate: the clearance in m, or the
        margin in rad or m.
    task : str, optional
        The secondary task that switches (default: the mechanism's only one).
    dt, duration : float
        Time step and experiment time (s).
    model1, model2 : sequence of str, optional
        Primaries of the two models (joint or task names). Model 1 (Eq. 10): the
        main task and ``r`` arm joints (default: the best-conditioned arm joint at
        the start, :func:`~p3rlib.arms.models.propose_primaries`). Model 2 (Eq. 11):
        model 1 with one of those arm joints replaced by the task's coordinate
        (default: the first).
    joint_rates : float, callable or mapping, optional
        Rates imposed on model 1's arm joints (the P3R's carriage velocity ``v_A``):
        a number (rad/s or m/s), a function of ``t``, or a mapping joint -> either.
        A joint's position moves by the trapezoid rule of its rate (exactly
        ``rate dt`` for a constant).
    t_in, t_out : float
        Durations of the input and output transitions (s), at least ``dt``.
    trigger : {"limit", "anticipate"}
    output_end : {"matched", "exit"}
        As :class:`~p3rlib.arms.policy.SmoothPolicy`.
    differentiation : {"central", "backward"}
        How the reported accelerations come from the Davies velocities.
    predictor : {"adams", "euler"}
        The step of Eq. (8) before the closure: fourth-order Adams-Bashforth (as the
        P3R's loop) or Euler. The closed positions do not depend on it (to the
        closure tolerance); it only saves Newton steps.
    length : float, optional
        Characteristic length of the unit-free singularity test (default: the
        arm's :attr:`~p3rlib.arms.arm.Arm.length`).

    Raises
    ------
    ValueError
        Naming the field: a bad value, a path that does not give poses, a start
        that cannot be closed or is already inside the limit, or models that are
        not a pair (``PrimaryChoiceError``, ``SingularNetworkError``).

    Examples
    --------
    A planar 4R arm (one joint more than its tool pose needs) whose tool moves along
    x, its elbow watched against a circle:

    >>> from p3rlib.arms import Arm, ClearanceTask, ToolTask, TaskMechanism
    >>> arm = Arm(("a", "b", "c", "d"), ("R",) * 4,
    ...           [[1, 0, 0], [1, 0, -1], [1, 0, -2], [1, 0, -3]],
    ...           [[1, 0, 4], [0, 1, 0], [0, 0, 1]], points={"elbow": (1, [1.0, 0.0])})
    >>> mech = TaskMechanism(ToolTask(arm), [ClearanceTask(arm, "elbow", (1.0, 1.5), 0.2)])
    >>> sc = ArmScenario(mech, lambda t: ((2.5 + 0.1 * t, 1.0, 0.0), (0.1, 0.0, 0.0)),
    ...                  [0.5, -0.5, -0.5, 0.5], clearance_limit=0.1)
    >>> sc.model1[3:], sc.model2[3:]
    (('a',), ('clearance_pr',))
    >>> sc.n_steps, round(float(sc.start_state[mech.index(["px"])[0]]), 12)
    (1001, 2.5)
    """

    mechanism: TaskMechanism
    path: Callable
    q0: np.ndarray
    clearance_limit: float
    task: str | None = None
    dt: float = 0.001
    duration: float = 1.0
    model1: tuple[str, ...] | None = None
    model2: tuple[str, ...] | None = None
    joint_rates: object = 0.0
    t_in: float = 0.333
    t_out: float = 0.033
    trigger: str = "limit"
    output_end: str = "matched"
    differentiation: str = "central"
    predictor: str = "adams"
    length: float | None = None
    #: the start configuration, closed on the path (set in __post_init__)
    start_state: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        mech = self.mechanism
        if not isinstance(mech, TaskMechanism):
            raise ValueError(f"mechanism must be a TaskMechanism, got {type(mech).__name__}")
        tasks = [t.name for t in mech.secondaries]
        task = self.task
        if task is None:
            if len(tasks) != 1:
                raise ValueError(f"task must name the secondary task that switches, one of "
                                 f"{tasks}" if tasks else "the mechanism has no secondary "
                                 "task: give it a ClearanceTask or a JointLimitMargin")
            task = tasks[0]
        elif task not in tasks:
            raise ValueError(f"task must be a secondary task of the mechanism {tasks}, "
                             f"got {describe_value(task)}")
        object.__setattr__(self, "task", task)
        if mech.main.position_only:
            raise ValueError("the main task imposes the tool's position only: the one-task "
                             "loop imposes the whole pose; run it with "
                             "p3rlib.arms.multitask.MultiTaskScenario")
        put = object.__setattr__
        check_run_settings(self)
        put(self, "clearance_limit", check_scalar(self.clearance_limit, "clearance_limit"))
        t_obj = mech.tasks[task]
        arm_joints = mech.arm.joints
        outputs = t_obj.outputs
        redundancy = mech.primary_count - len(mech.main.joints)
        if redundancy < 1:
            raise PrimaryChoiceError(f"arm {mech.arm.name!r} has no redundancy over its main "
                                     f"task: {mech.primary_count} primaries, all taken by the "
                                     f"tool {list(mech.main.joints)}; a secondary task needs "
                                     f"one joint more (Sec. 2)")
        # the start: the path's pose at t = 0 on the main task, then model 1's closure
        values0, _ = path_samples(self.path, [0.0], mech.arm.planar, mech.main.joints,
                                  mech.main.reference)
        q = mech.configuration(self.q0)
        main = mech.index(mech.main.joints)
        q[main] = values0[0]
        if self.model1 is None:
            cands = [j for j in arm_joints if j not in outputs]
            best = propose_primaries(mech, q, fixed=mech.main.joints, candidates=cands,
                                     top=1, length=self.length)[0]
            m1 = best.primaries
        else:
            m1 = mech.resolve(self.model1)
        m1 = tuple(m1)
        imposed = [j for j in m1 if j in arm_joints]
        if any(j not in m1 for j in mech.main.joints):
            raise PrimaryChoiceError(f"model1 must hold the main task's joints "
                                     f"{list(mech.main.joints)}, got {list(m1)}")
        if not imposed or any(j in outputs for j in imposed):
            raise PrimaryChoiceError(f"model1 must impose at least one arm joint other than "
                                     f"the task's {list(outputs)} (Eq. 10), got {list(m1)}")
        if set(m1) - set(mech.main.joints) - set(imposed):
            extra = sorted(set(m1) - set(mech.main.joints) - set(imposed))
            raise PrimaryChoiceError(f"model1's primaries beyond the main task must be arm "
                                     f"joints (the task is only watched), got {extra}")
        if self.model2 is None:
            m2 = tuple(j for j in m1 if j != imposed[0]) + tuple(outputs)
        else:
            m2 = tuple(mech.resolve(self.model2))
        swapped = [j for j in m1 if j not in m2]
        added = [j for j in m2 if j not in m1]
        if len(swapped) != 1 or swapped[0] not in imposed or tuple(added) != tuple(outputs):
            raise PrimaryChoiceError(
                f"model2 must be model1 {list(m1)} with one of its arm joints {imposed} "
                f"replaced by the task's coordinate {list(outputs)}, got {list(m2)}")
        put(self, "model1", m1)
        put(self, "model2", m2)
        rates = self.joint_rates
        if isinstance(rates, Mapping):
            unknown = [j for j in rates if j not in imposed]
            if unknown:
                raise ValueError(f"joint_rates names {unknown}, but model 1 imposes "
                                 f"{imposed}")
            spec = {j: _rate_spec(rates.get(j, 0.0), j) for j in imposed}
        else:
            spec = {j: _rate_spec(rates, j) for j in imposed}
        put(self, "_rates", spec)
        # close the start on the path with model 1's primaries held
        model = mech.model(m1, self.length)
        q = q.astype(float)
        s = model.secondary_index
        try:
            q, _ = close_circuits(q, s, mech.closure_error, lambda x: mech.network_matrix(x)[:, s],
                                  tol=1e-13, max_iter=40, accept=1e-11, max_step=0.5,
                                  singular=model.singular_error,
                                  what="the start q0 could not be closed on the path's "
                                       "start pose")
        except ClosureError as e:
            raise ValueError(f"{e} (is the pose within reach from q0?)") from None
        N = mech.network_matrix(q)
        for name, m in (("model1", model), ("model2", mech.model(m2, self.length))):
            try:
                m.check(N[:, m.secondary_index])
            except SingularNetworkError as e:
                raise SingularNetworkError(e.condition_number, e.joints,
                                           f"{name} {list(m.primaries)} at the start") from None
        put(self, "start_state", q)
        x = self.coordinate.value(q)
        if x <= self.clearance_limit:
            raise ValueError(f"the start is already inside the limit of task {task!r}: "
                             f"{x:.6g} <= clearance_limit {self.clearance_limit}")

    @property
    def n_steps(self) -> int:
        """Number of samples, t = 0 included (:func:`sample_count`)."""
        return sample_count(self.duration, self.dt)

    @cached_property
    def coordinate(self) -> TaskCoordinate:
        """Where the task's coordinate is in the joint vector (see :class:`TaskCoordinate`).

        A clearance: its prismatic joint; a margin: its arm joint, offset by the limit.
        """
        return task_coordinate(self.mechanism, self.task)

    def imposed_rate(self, joint: str, t) -> np.ndarray:
        """Rate model 1 imposes on its arm joint ``joint`` at the time(s) ``t``.

        Examples
        --------
        >>> from p3rlib.arms import ClearanceTask, ToolTask, TaskMechanism, p3r_arm
        >>> arm = p3r_arm()
        >>> mech = TaskMechanism(ToolTask(arm), [ClearanceTask(arm, "elbow", (2.1, 3.5), 0.8)])
        >>> sc = ArmScenario(mech, lambda t: ((4.5, 0.9, 1.0), (0.0, 0.0, 0.0)),
        ...                  [2.44, 1.4, -1.9, 1.5], 0.8, model1=["tool", "A"], joint_rates=-0.1)
        >>> sc.imposed_rate("A", [0.0, 0.5])
        array([-0.1, -0.1])
        """
        spec = self._rates.get(joint)
        if spec is None:
            raise ValueError(f"model 1 imposes {list(self._rates)}, not {joint!r}")
        t = np.asarray(t, dtype=float)
        if callable(spec):
            out = np.array([float(spec(x)) for x in t.reshape(-1)]).reshape(t.shape)
            if not np.all(np.isfinite(out)):
                raise ValueError(f"joint_rates[{joint!r}](t) must be finite")
            return out
        return np.full(t.shape, spec)

    def replace(self, **changes) -> ArmScenario:
        """A copy with some fields replaced, validated again.

        Examples
        --------
        >>> from p3rlib.arms import ClearanceTask, ToolTask, TaskMechanism, p3r_arm
        >>> arm = p3r_arm()
        >>> mech = TaskMechanism(ToolTask(arm), [ClearanceTask(arm, "elbow", (2.1, 3.5), 0.8)])
        >>> sc = ArmScenario(mech, lambda t: ((4.5, 0.9, 1.0), (0.0, 0.0, 0.0)),
        ...                  [2.44, 1.4, -1.9, 1.5], 0.8)
        >>> sc.replace(dt=0.002).n_steps
        501
        """
        names = [f.name for f in fields(self) if f.init]
        unknown = sorted(set(changes) - set(names))
        if unknown:
            raise ValueError(f"unknown scenario field(s) {unknown}; fields are {names}")
        kw = {n: getattr(self, n) for n in names}
        kw.update(changes)
        return ArmScenario(**kw)


def task_coordinate(mechanism: TaskMechanism, task: str) -> TaskCoordinate:
    """Where the secondary task ``task``'s coordinate is in ``mechanism``'s joint vector.

    A clearance: its prismatic joint; a margin: its arm joint, offset by the limit
    (:class:`~p3rlib.arms.policy.TaskCoordinate`).

    Examples
    --------
    >>> from p3rlib.arms import JointLimitMargin, ToolTask, TaskMechanism, panda_arm
    >>> arm = panda_arm()
    >>> mech = TaskMechanism(ToolTask(arm), [JointLimitMargin(arm, "j4", "upper")])
    >>> task_coordinate(mech, "j4_upper")
    TaskCoordinate(index=3, sign=-1.0, offset=-0.0698)
    """
    t = mechanism.tasks[task]
    i = int(mechanism.index(t.outputs)[0])
    if isinstance(t, JointLimitMargin):
        return TaskCoordinate(i, t.sign, t.limit)
    return TaskCoordinate(i)


def policy_for(scenario: ArmScenario, method: str) -> SwitchingPolicy:
    """The policy of ``method`` (``"abrupt"`` or ``"smooth"``) for an arm scenario.

    Examples
    --------
    >>> from p3rlib.arms import ClearanceTask, ToolTask, TaskMechanism, p3r_arm
    >>> arm = p3r_arm()
    >>> mech = TaskMechanism(ToolTask(arm), [ClearanceTask(arm, "elbow", (2.1, 3.5), 0.8)])
    >>> sc = ArmScenario(mech, lambda t: ((4.5, 0.9, 1.0), (0.0, 0.0, 0.0)),
    ...                  [2.44, 1.4, -1.9, 1.5], 0.8)
    >>> p = policy_for(sc, "smooth")
    >>> type(p).__name__, p.coordinate.index == int(mech.index(["clearance_pr"])[0])
    ('SmoothPolicy', True)
    """
    if not isinstance(scenario, ArmScenario):
        raise ValueError(f"scenario must be an ArmScenario, got {type(scenario).__name__}")
    return policy_of(method, scenario.clearance_limit, scenario.coordinate, scenario)


def policy_of(method: str, limit: float, coordinate: TaskCoordinate, times
              ) -> SwitchingPolicy:
    """The policy of ``method`` watching ``coordinate`` against ``limit``.

    ``times`` gives ``t_in``, ``t_out``, ``trigger`` and ``output_end`` (a scenario).
    The one place the names ``"abrupt"`` and ``"smooth"`` become policies
    (:func:`policy_for`, and each task of
    :func:`p3rlib.arms.multitask.multitask_policy`).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> times = SimpleNamespace(t_in=0.1, t_out=0.05, trigger="limit", output_end="exit")
    >>> p = policy_of("smooth", 0.05, TaskCoordinate(3), times)
    >>> type(p).__name__, p.clearance_limit
    ('SmoothPolicy', 0.05)
    >>> policy_of("gentle", 0.05, TaskCoordinate(3), times)
    Traceback (most recent call last):
    ...
    ValueError: method must be 'abrupt' or 'smooth', got 'gentle'
    """
    if method == "abrupt":
        return AbruptPolicy(limit, coordinate=coordinate)
    if method == "smooth":
        return SmoothPolicy(limit, times.t_in, times.t_out, times.trigger, times.output_end,
                            coordinate=coordinate)
    raise ValueError(f"method must be 'abrupt' or 'smooth', got {method!r}")


# -- fast kinematics of a TaskMechanism -----------------------------------------------

class _Kinematics:
    """``N(q)`` and the closure error of a :class:`TaskMechanism`, sharing the arm's PoE.

    Every circuit of a TaskMechanism goes out along a prefix of the arm (all of it
    to the tool, the first ``link`` joints to a watched point) and back along a
    virtual chain, so the arm's running products are computed once per
    configuration and kept for the next call at the same ``q`` (the closure's last
    evaluation is at the state whose ``N`` the next step needs). Each joint's
    exponential is ``I + sin(q) [S] + (1 - cos q) [S]^2`` for a revolute (a
    normalized zero-pitch screw has ``[S]^3 = -[S]``) and ``I + q [S]`` for a
    prismatic joint, with ``[S]`` and ``[S]^2`` built once; the current screws of
    all joints are one stacked adjoint. The results equal
    :meth:`~p3rlib.kinematics.chains.ClosedMechanism.network_matrix` and
    ``closure_error`` to round-off (``tests/arms/test_generic_loop.py``).
    """

    def __init__(self, mech: TaskMechanism):
        arm = mech.arm
        self.lam = lam = mech.lam
        self.n = len(mech.joint_names)
        self.size = d = arm.home_pose.shape[0]
        self.circuits = []
        chains = [(arm.joints, arm.home_screws, arm.kinds, mech.arm_index)]
        for (_, f, b), (_, bi) in zip(mech.chains, mech._chain_idx, strict=True):
            L = len(f.joints)
            if f.joints != arm.joints[:L] or not np.array_equal(f.home_screws,
                                                                 arm.home_screws[:L]):
                raise ValueError("a circuit of the mechanism does not start along the arm")
            self.circuits.append((L, f.home_pose, b.home_pose, len(chains)))
            chains.append((b.joints, b.home_screws, b.kinds, np.asarray(bi)))
        self.chains = []
        order = []
        for _, S, kinds, idx in chains:
            mats = []
            for s, kind in zip(S, kinds, strict=True):
                A = np.zeros((d, d))
                if lam == 3:
                    A[:2, :2] = [[0.0, -s[0]], [s[0], 0.0]]
                    A[:2, 2] = s[1:]
                else:
                    w = s[:3]
                    A[:3, :3] = [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]]
                    A[:3, 3] = s[3:]
                mats.append((kind, A, A @ A, s))
            self.chains.append((np.asarray(idx), mats))
            order.extend(np.asarray(idx).tolist())
        self._order = np.array(order)
        self._home = np.vstack([S for _, S, _, _ in chains])
        B = mech.graph.circuit_matrix(mech.circuits)
        self.Bx = np.repeat(B, lam, axis=0)
        self.rows = np.tile(np.arange(lam), len(self.circuits))
        self._eye = np.eye(d)
        self._key = None
        self._cache = None
        # every chain's joints in one padded stack (chains x longest chain), for one
        # vectorised exponential and one prefix scan per configuration
        lengths = [len(mats) for _, mats in self.chains]
        C, L = len(lengths), max(lengths)
        self._len = L
        self._A = np.zeros((C, L, d, d))
        self._A2 = np.zeros((C, L, d, d))
        self._rev = np.zeros((C, L), dtype=bool)
        self._valid = np.zeros((C, L), dtype=bool)
        self._idx = np.zeros((C, L), dtype=int)
        for c, (idx, mats) in enumerate(self.chains):
            for j, (kind, A, A2, _) in enumerate(mats):
                if kind not in ("R", "P"):  # pragma: no cover - TaskMechanism: R and P only
                    raise ValueError("a TaskMechanism has revolute and prismatic joints only")
                self._A[c, j], self._A2[c, j] = A, A2
                self._rev[c, j], self._valid[c, j], self._idx[c, j] = kind == "R", True, idx[j]
        # where each joint's prefix (the product before it) and each chain's end sit in
        # the flattened (C * (L + 1), d, d) array of running products
        self._before = np.array([c * (L + 1) + j for c, m in enumerate(lengths)
                                 for j in range(m)])
        self._ends = [c * (L + 1) + m for c, m in enumerate(lengths)]

    def _exps(self, A, A2, revolute, x):
        """Each joint's exponential ``I + c1 [S] + c2 [S]^2``, shape (..., d, d).

        ``c1 = sin x, c2 = 1 - cos x`` for a revolute (a normalized zero-pitch screw
        has ``[S]^3 = -[S]``), ``c1 = x, c2 = 0`` for a prismatic joint.
        """
        c1 = np.where(revolute, np.sin(x), x)
        h = np.sin(0.5 * x)
        c2 = np.where(revolute, 2.0 * h * h, 0.0)
        return self._eye + c1[..., None, None] * A + c2[..., None, None] * A2

    def _transforms(self, q: np.ndarray) -> np.ndarray:
        """Running products of every chain (arm first), flattened to (C * (L + 1), d, d):
        chain ``c``'s product of its first ``j`` joints is row ``c (L + 1) + j``. Cached
        for the last ``q``."""
        key = q.tobytes()
        if key == self._key:
            return self._cache
        x = np.where(self._valid, q[self._idx], 0.0)   # padding: exp(0) = I
        P = self._exps(self._A, self._A2, self._rev, x)
        off = 1
        while off < self._len:  # inclusive prefix products, log2(L) batched matmuls
            P[:, off:] = P[:, :-off] @ P[:, off:]
            off *= 2
        C, L, d = P.shape[0], self._len, self.size
        out = np.empty((C, L + 1, d, d))
        out[:, 0] = self._eye
        out[:, 1:] = P
        out = out.reshape(C * (L + 1), d, d)
        self._key, self._cache = key, out
        return out

    def screws(self, q: np.ndarray) -> np.ndarray:
        """Current screws of every joint, shape (n, lambda), in the mechanism's order."""
        P = self._transforms(q)[self._before]  # (n, d, d) prefixes
        S = self._home
        out = np.empty((self.n, self.lam))
        if self.lam == 3:
            R, p = P[:, :2, :2], P[:, :2, 2]
            w = S[:, 0]
            v = np.einsum("nij,nj->ni", R, S[:, 1:])
            cur = np.column_stack([w, v[:, 0] + p[:, 1] * w, v[:, 1] - p[:, 0] * w])
        else:
            R, p = P[:, :3, :3], P[:, :3, 3]
            w = np.einsum("nij,nj->ni", R, S[:, :3])
            v = np.einsum("nij,nj->ni", R, S[:, 3:])
            v[:, 0] += p[:, 1] * w[:, 2] - p[:, 2] * w[:, 1]   # + p x w
            v[:, 1] += p[:, 2] * w[:, 0] - p[:, 0] * w[:, 2]
            v[:, 2] += p[:, 0] * w[:, 1] - p[:, 1] * w[:, 0]
            cur = np.hstack([w, v])
        out[self._order] = cur
        return out

    def network_matrix(self, q: np.ndarray) -> np.ndarray:
        """``N(q)``, shape (lambda * circuits, n)."""
        return self.Bx * self.screws(q).T[self.rows]

    def closure_error(self, q: np.ndarray) -> np.ndarray:
        """Error-chain twist of every circuit, stacked (as ``ClosedMechanism.closure_error``)."""
        Ts = self._transforms(q)
        out = [_log_pose(Ts[L] @ Mf @ _pose_inverse(Ts[self._ends[c]] @ Mb))
               for L, Mf, Mb, c in self.circuits]
        return np.concatenate(out)

    def arm_pose(self, qa) -> np.ndarray:
        """The arm's tool pose for its joints ``qa`` (forward kinematics, no cache)."""
        return self.arm_poses(np.asarray(qa, dtype=float)[None])[0]

    def arm_poses(self, qa: np.ndarray) -> np.ndarray:
        """The arm's tool pose at each row of ``qa`` (shape (k, arm joints)): (k, d, d)."""
        m = len(self.chains[0][1])
        E = self._exps(self._A[0, :m], self._A2[0, :m], self._rev[0, :m], qa)
        T = np.broadcast_to(self._eye, (len(qa), self.size, self.size))
        for i in range(m):
            T = T @ E[:, i]
        return T


# -- what the time loop asks of a backend ---------------------------------------------

@runtime_checkable
class Backend(PolicyRun, Protocol):
    """What the one time loop (:func:`steps`) asks of a backend: how ``N(q)`` is formed
    and solved, and where a run's values go.

    A backend is also what its policy reads (:class:`~p3rlib.arms.policy.PolicyRun`).
    The library has three: :class:`ArmStepper` (``N(q)`` from the joint screws, solved
    with LAPACK, any arm), the P3R's :class:`~p3rlib.p3r.simulation.Stepper` (the same
    with the P3R's closed-form ``N(q)``, or the chains' own) and the P3R's float kernel
    (:class:`~p3rlib.p3r.kernel.Kernel`). The matched output quartic
    (:func:`matched_quartic`) also asks for ``t_out``, :meth:`transition_end` and
    :meth:`exit_rates`.

    Attributes
    ----------
    times : list of float
        The sample times as floats.
    since : int
        The sample where the rates last jumped (the loop sets it).
    SYNC : int
        Samples between copies of the recorded lists into the arrays.
    uses_blas : bool, optional
        False for a backend that never calls BLAS (the float kernel): :func:`time_loop`
        then leaves BLAS's thread count alone; absent means True.

    Examples
    --------
    >>> from p3rlib.p3r.kernel import Kernel
    >>> from p3rlib.p3r import Scenario
    >>> isinstance(Kernel(Scenario(duration=0.01)), Backend)
    True
    """

    times: list
    since: int
    SYNC: int

    def begin(self, q0=None):
        """``(q, error, frame)``: the closed start, its closure error, what rates may reuse."""

    def rates(self, q, frame, k: int, cond: Condition):
        """``(qd, factor, monitor)`` at sample ``k`` for the model of ``cond`` (Eq. 7)."""

    def step(self, q, qd, k: int, factor, cond: Condition, past=None):
        """``(q, error, frame)`` at ``k + 1``: a step of Eq. (8) and the error virtual chain."""

    def recorders(self):
        """The three list methods a sample's state, monitored rate and rates go to."""

    def sync(self) -> None:
        """Bring the arrays up to date with the recorded lists."""

    def transition_end(self, q, k: int, cond: Condition, rates, end):
        """``(state, sample)`` where the model-2 transition of ``cond`` from ``k`` ends."""

    def exit_rates(self, q, k: int) -> tuple[float, float]:
        """Model 1's rate of the coordinate at sample ``k`` and one model-1 step later."""


# -- the run's arrays as the loop fills them ------------------------------------------

class _RecordedArray:
    """One of a :class:`Recorded` run's arrays: brought up to date whenever read, adopted
    (the lists emptied) when set."""

    def __init__(self, name: str, doc: str):
        self.name, self.__doc__ = name, doc + " Up to date whenever read."

    def __get__(self, run, owner=None):
        return self if run is None else run._synced(self.name)

    def __set__(self, run, array):
        run._adopt(self.name, array)


class _RowWriter:
    """Writes each row it is given into the next row of its array (a ROWS backend's
    recorder: nothing is kept but the array, so no list of arrays grows for the garbage
    collector to walk)."""

    __slots__ = ("arr", "n")

    def __init__(self, arr: np.ndarray):
        self.arr, self.n = arr, 0

    def put(self, row) -> None:
        self.arr[self.n] = row
        self.n += 1


class Recorded:
    """A run's arrays ``q``, ``qd`` and ``monitor``, filled as the loop goes.

    The time loop (:func:`steps`) hands each sample's state, rates and monitored rate
    to the three recorders :meth:`recorders` gives (one call each). A backend records
    rows (``ROWS = True``, as :class:`ArmStepper`): each goes straight into the next
    row of its array, so the arrays are always up to date and the Adams-Bashforth
    history is a view of them. Or it records flat floats (``ROWS = False``, as the
    P3R's float kernel, :class:`p3rlib.p3r.kernel.Kernel`): they go to lists, a list
    of floats goes into numpy at half the cost of row by row, and the arrays are
    brought up to date from the lists whenever they are read (by a policy that looks
    at the rates so far, by the result at the end) and every :attr:`SYNC` samples.

    Examples
    --------
    >>> class Two(Recorded):
    ...     def __init__(self):
    ...         self._records(2, 3)
    >>> run = Two()
    >>> put_q, put_monitor, put_qd = run.recorders()
    >>> put_q(np.array([1.0, 2.0, 3.0]))
    >>> run.q[0].tolist()
    [1.0, 2.0, 3.0]
    """

    #: Each recorded state and rate vector is one row (an array), not its floats.
    ROWS = True
    #: Samples kept in the lists (``ROWS = False``) before they are copied into the arrays.
    SYNC = 1024

    def _records(self, n: int, nj: int) -> None:
        self._flat = {"q": [], "qd": [], "monitor": []}
        self._done = {"q": 0, "qd": 0, "monitor": 0}  # items already in each array
        self._arrays, self._rows = {}, {}
        self.q, self.qd, self.monitor = np.empty((n, nj)), np.empty((n, nj)), np.empty(n)

    def recorders(self):
        """``(state, monitored rate, rates)``: the three calls a sample's values go to."""
        if self.ROWS:
            r = self._rows
            return r["q"].put, r["monitor"].put, r["qd"].put
        f = self._flat
        return f["q"].extend, f["monitor"].append, f["qd"].extend

    def _synced(self, name: str) -> np.ndarray:
        arr, flat = self._arrays[name], self._flat[name]
        if flat:
            done = self._done[name]
            arr.reshape(-1)[done:done + len(flat)] = flat
            self._done[name] = done + len(flat)
            flat.clear()
        return arr

    def _adopt(self, name: str, arr) -> None:
        if not arr.flags.c_contiguous:  # _synced writes through a flat view
            raise ValueError(f"{name} must be a C-contiguous array")
        self._arrays[name] = arr
        self._rows[name] = _RowWriter(arr)
        self._flat[name].clear()
        self._done[name] = 0

    def _restart(self) -> None:
        """Empty the recorders: the next loop fills the arrays from their first sample."""
        for name in self._flat:
            self._adopt(name, self._arrays[name])

    def sync(self) -> None:
        """Copy what the lists hold into the arrays (the loop does it every SYNC samples)."""
        for name in self._flat:
            self._synced(name)

    q = _RecordedArray("q", "States at the samples so far, shape (n, joints).")
    qd = _RecordedArray("qd", "Rates in force at the samples so far, shape (n, joints).")
    monitor = _RecordedArray("monitor", "Model 1's rate of the task's coordinate at the "
                             "samples so far, shape (n,).")


# -- the stepper ----------------------------------------------------------------------

class ArmStepper(Recorded):
    """The per-step work of one :class:`ArmScenario`: Davies rates, a step of Eq. (8), closure.

    It holds the run's arrays as they fill (what the policies read): ``t``, ``dt``,
    ``q`` and ``qd`` (state and rates in force at each sample, one row each, columns
    in the mechanism's joint order) and ``monitor`` (model 1's rate of the task's
    coordinate at each sample, the exit test).

    Examples
    --------
    One step by hand, in monitoring (model 1), on the P3R:

    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario())
    >>> run = ArmStepper(sc)
    >>> q = sc.start_state.copy()
    >>> qd, lu = run.solve(q, 0, MONITORING)
    >>> q1, err = run.advance(q, qd, 0, lu, MONITORING)
    >>> err < 1e-11, round(float(q1[0] - q[0]), 12)   # the carriage moved v_A dt
    (True, -0.0001)
    """

    #: Samples per leap of :meth:`transition_end`: long enough to skip most steps,
    #: short enough that each Newton start stays next to the run's branch.
    LEAP = 8

    def __init__(self, scenario: ArmScenario, t_out: float | None = None, kinematics=None):
        if not isinstance(scenario, ArmScenario):
            raise ValueError(f"scenario must be an ArmScenario, got {type(scenario).__name__}")
        self.scenario = self.sc = sc = scenario
        mech = self.mech = sc.mechanism
        # N(q) and the closure error: the mechanism's own (shared PoE), or any object
        # with the same two methods (the P3R's closed forms, p3rlib.p3r.simulation)
        self.kin = _Kinematics(mech) if kinematics is None else kinematics
        self.predictor = sc.predictor
        self.dt = dt = sc.dt
        n = sc.n_steps
        self.t = np.arange(n) * dt
        self.t_out = sc.t_out if t_out is None else float(t_out)
        self.main = mech.index(mech.main.joints)
        self.P, self.V = path_samples(sc.path, self.t, mech.arm.planar, mech.main.joints,
                                      mech.main.reference)
        self.coordinate = c = sc.coordinate
        self.models = {1: mech.model(sc.model1, sc.length), 2: mech.model(sc.model2, sc.length)}
        imposed = [j for j in sc.model1 if j in mech.arm.joints]
        self.imposed = {1: mech.index(imposed),
                        2: mech.index([j for j in imposed if j in sc.model2])}
        (swapped,) = [j for j in sc.model1 if j not in sc.model2]
        self._swap = int(mech.index([swapped])[0])
        R = np.column_stack([sc.imposed_rate(j, self.t) for j in imposed])
        self.rates_imposed = R  # (n, r): model 1's imposed arm rates per sample
        # position increments over each step: the trapezoid rule (exactly rate dt for a
        # constant rate)
        self.increments = 0.5 * dt * (R[:-1] + R[1:]) if n > 1 else np.zeros((0, R.shape[1]))
        self._cols = {1: np.arange(len(imposed)),
                      2: np.array([i for i, j in enumerate(imposed) if j in sc.model2],
                                  dtype=int)}
        self._swap_col = imposed.index(swapped)
        self.nj = nj = len(mech.joint_names)
        self._records(n, nj)
        self.times = self.t.tolist()
        self._ci = c.index
        self._adams = np.array(adams_weights(dt))
        #: the sample where the rates last jumped (time_loop moves it at every abrupt
        #: switch): the Adams-Bashforth history starts there
        self.since = 0
        self._revolute = np.array([i for i, kind in enumerate(mech.kinds) if kind != "P"],
                                  dtype=int)

    def solve(self, q, k: int, cond: Condition, N=None):
        """Rates at sample ``k`` of the model ``cond`` uses, and the LU of its ``N_s``.

        Model 1 imposes its arm joints' rates and the tool rates, model 2 the tool
        rates, its remaining arm joints and the coordinate's rate of ``cond``. ``N``
        is the network matrix at ``q`` when known.

        Returns
        -------
        qd : numpy.ndarray
            Every joint's rate (the mechanism's order).
        lu : (lu, piv)
            LU factors of ``N_s`` (for the chord steps of the closure).
        """
        N = self.kin.network_matrix(q) if N is None else N
        w = cond.model
        qd = np.zeros(self.nj)
        qd[self.main] = self.V[k]
        qd[self.imposed[w]] = self.rates_imposed[k, self._cols[w]]
        if w == 2:
            qd[self._ci] = self.coordinate.joint_rate(cond.clearance_rate(self.t[k]))
        try:
            lu = self.models[w].solve_in_place(N, qd)
        except SingularNetworkError as e:
            raise SingularNetworkError(e.condition_number, e.joints,
                                       f"model {w} at t = {self.t[k]:.4f} s") from None
        return qd, lu

    def monitor_rate(self, N, lu, qd, k: int, cond: Condition) -> float:
        """Model 1's rate of the task's coordinate at sample ``k``, whichever model is in force.

        In model 2 it costs no second factorization: with every other primary held,
        the rates keep one degree of freedom, ``qd + lam n`` with ``n`` the motion of
        model 2 with the coordinate's joint at unit rate and the rest still (one more
        back-substitution with the same LU); model 1 is the member whose swapped arm
        joint has model 1's rate.
        """
        if cond.model == 1:
            return self.coordinate.rate(qd)
        from ..kinematics import lapack as _lapack

        ci, a = self._ci, self._swap
        s = self.models[2].secondary_index
        n = np.zeros(self.nj)
        n[ci] = 1.0
        n[s] = -_lapack.dgetrs(lu[0], lu[1], N[:, ci])[0]
        if abs(n[a]) < 1e-12:  # the self-motion leaves that joint still: model 1 singular
            return self.coordinate.rate(self.solve(None, k, MONITORING, N)[0])
        r = self.rates_imposed[k, self._swap_col]
        return self.coordinate.sign * (qd[ci] + ((r - qd[a]) / n[a]) * n[ci])

    def predict(self, q, qd, k: int, cond: Condition, history=None) -> np.ndarray:
        """The explicit step of Eq. (8) from sample ``k``, primaries on target, no closure.

        Every joint moves by its rate (Euler's ``q + dt qd``, or with ``history``, the
        rates at samples k-3 to k of shape (4, n), the fourth-order Adams-Bashforth
        step); then the primaries go where they must be at ``t_k+1``: the tool joints
        on the path, the imposed arm joints moved by their increments, and in model 2
        the coordinate on the target of ``cond``. Returns a new array.
        """
        w = cond.model
        q_next = q + qd * self.dt if history is None else q + self._adams @ history
        q_next[self.main] = self.P[k + 1]
        idx = self.imposed[w]
        q_next[idx] = q[idx] + self.increments[k, self._cols[w]]
        if w == 2:
            q_next[self._ci] = self.coordinate.joint_value(cond.clearance_target(self.t[k + 1]))
        return q_next

    def advance(self, q, qd, k: int, lu, cond: Condition, history=None):
        """State at ``k + 1``: :meth:`predict`, then the closure of every circuit.

        The error virtual chain (:meth:`close`) corrects the secondaries of the model
        in force; the predictor only gives it a better start (the closed positions do
        not depend on it, to the closure tolerance).

        Returns
        -------
        q, error : numpy.ndarray, float
        """
        w = cond.model
        q_next = self.predict(q, qd, k, cond, history)
        try:
            return self.close(q_next, w, lu=lu)
        except SingularNetworkError as e:
            raise SingularNetworkError(e.condition_number, e.joints,
                                       f"closing the circuits at t = {self.t[k + 1]:.4f} s"
                                       ) from None
        except ClosureError as e:
            what = ("the path left the arm's reach" if w == 1 else
                    "the path left the arm's reach, or the coordinate model 2 imposes "
                    "cannot be held there")
            raise ClosureError(f"{e} at t = {self.t[k + 1]:.4f} s ({what})") from None

    def close(self, q, which: int, lu=None):
        """Close every circuit by moving the secondaries of model ``which`` (error chain).

        :func:`~p3rlib.kinematics.closure.close_circuits` with the tolerances of the
        P3R's loop (1e-11, 30 steps, the first 8 chord steps with ``lu``); ``q`` is
        corrected in place. Returns ``(q, error)``.
        """
        model = self.models[which]
        s = model.secondary_index
        kin = self.kin
        q, err = close_circuits(q, s, kin.closure_error, lambda x: kin.network_matrix(x)[:, s],
                                tol=_TOL, max_iter=_MAX_ITER, accept=_ACCEPT, lu=lu,
                                chord_steps=_CHORD, singular=model.singular_error,
                                what="the circuits could not be closed")
        return q, float(err)

    # -- what the time loop asks of a backend (steps) --------------------------------
    def begin(self, q0=None):
        """The start of the loop: the state (default the scenario's closed start), its
        closure error, and its frame (what :meth:`rates` may reuse; none here)."""
        q = np.array(self.scenario.start_state if q0 is None else q0, dtype=float)
        self._restart()
        return q, float(np.abs(self.kin.closure_error(q)).max()), None

    def rates(self, q, frame, k: int, cond: Condition):
        """Eq. (7) at sample ``k`` for the model of ``cond``: the rates, the LU of ``N_s``
        (for the closure's chord steps) and model 1's rate of the task's coordinate."""
        N = self.kin.network_matrix(q)
        qd, lu = self.solve(q, k, cond, N)
        return qd, lu, self.monitor_rate(N, lu, qd, k, cond)

    def step(self, q, qd, k: int, lu, cond: Condition, past=None):
        """:meth:`advance` from sample ``k``: ``past``, the rates at k-3 to k-1 when they lie
        after the rates' last jump, gives the Adams-Bashforth predictor (Euler's without
        it, and always with ``predictor="euler"``). The loop (:func:`steps`) records
        ``qd`` at ``k`` before the step, so the four rates are read as rows of the run's
        array. Returns ``(q, error, frame)``."""
        hist = None
        if past is not None and self.predictor != "euler":
            # the rates at k-3 .. k: the loop has recorded qd at k, so they are rows of
            # the run's array (a view, not a copy)
            hist = self._arrays["qd"][k - 3:k + 1]
        q, err = self.advance(q, qd, k, lu, cond, history=hist)
        return q, err, None

    def follow(self, q, k: int, cond: Condition, rates=None, conditions=None):
        """Run model 2 along the transition of ``cond`` from sample ``k`` to its end.

        ``rates`` (shape (3, n), optional): the rates at k-3 to k-1, for the
        Adams-Bashforth predictor. ``conditions`` (optional): ``conditions(k)`` is the
        condition in force at sample ``k`` (default ``cond`` throughout; a multi-task
        run's look-ahead lets the other tasks' transitions run out,
        :class:`p3rlib.arms.multitask.TaskView`). Returns ``(q, k)`` at the end.
        """
        t, end = self.t, cond.transition.t_end
        if self.predictor == "euler":
            rates = None
        hist = None if rates is None else np.vstack([np.zeros(self.nj), rates])
        c = cond
        while t[k] < end - sw.END_TOL and k < len(t) - 1:
            if conditions is not None:
                c = conditions(k)
            qd, lu = self.solve(q, k, c)
            if hist is not None:
                hist[:-1] = hist[1:]
                hist[-1] = qd
            q, _ = self.advance(q, qd, k, lu, c, history=hist)
            k += 1
        return q, k

    def matched_quartic(self, q, k: int, start, guess, iterations: int = 25,
                        tol: float = 1e-10, rates=None) -> sw.Transition:
        """Quartic whose end rate and acceleration equal model 1's at its own end
        (:func:`matched_quartic`)."""
        return matched_quartic(self, q, k, start, guess, iterations, tol, rates)

    def transition_end(self, q, k: int, cond: Condition, rates, end):
        """State and sample where the model-2 transition of ``cond`` from sample ``k`` ends.

        The end state is the closed configuration of model 2 at the end sample, whose
        primaries are the tool pose, model 2's imposed joints and the coordinate the
        polynomial reaches there: the path before it does not matter (up to the
        closure tolerance). With ``end``, the ``(state, sample)`` this returned for a
        transition from the same sample that differs only in its polynomial, it is
        that state with the coordinate moved and the circuits closed again (a Newton
        step or two). Without it, the transition is crossed in leaps of up to
        :attr:`LEAP` samples, each an Euler step of Eq. (8) closed by Newton steps, so
        that every Newton start lies next to the branch the run is on. When either
        does not converge, the transition is followed step by step (:meth:`follow`);
        ``rates`` are the rates at k-3 to k-1 for that.
        """
        t, last, ci, c = self.t, len(self.t) - 1, self._ci, self.coordinate
        try:
            if end is not None:
                qe, ke = end[0].copy(), end[1]
                qe[ci] = c.joint_value(cond.clearance_target(t[ke]))
                self.close(qe, 2)
                return qe, ke
            kf = k  # the sample follow() ends on
            while t[kf] < cond.transition.t_end - sw.END_TOL and kf < last:
                kf += 1
            qe, ki = np.array(q, dtype=float), k
            idx, cols = self.imposed[2], self._cols[2]
            while ki < kf:
                k1 = min(ki + self.LEAP, kf)
                qd, _ = self.solve(qe, ki, cond)
                qe = qe + qd * (t[k1] - t[ki])
                qe[self.main] = self.P[k1]
                qe[idx] = qe[idx] - qd[idx] * (t[k1] - t[ki]) \
                    + self.increments[ki:k1, cols].sum(axis=0)
                qe[ci] = c.joint_value(cond.clearance_target(t[k1]))
                self.close(qe, 2)
                ki = k1
            return qe, kf
        except ValueError:
            return self.follow(q, k, cond, rates)

    def exit_rates(self, q, k: int) -> tuple[float, float]:
        """Model 1's rate of the coordinate at sample ``k`` and one model-1 step later."""
        r0, lu = self.solve(q, k, MONITORING)
        q1, _ = self.advance(q, r0, k, lu, MONITORING)
        r1, _ = self.solve(q1, k + 1, MONITORING)
        c = self.coordinate
        return float(c.rate(r0)), float(c.rate(r1))


def matched_quartic(run, q, k: int, start, guess, iterations: int = 25, tol: float = 1e-10,
                    rates=None) -> sw.Transition:
    """Quartic whose end rate and acceleration equal model 1's at its own end (Sec. 5).

    A fixed point of ``g(v1, a1)``: run the quartic ending on ``(v1, a1)`` and read
    model 1's rate of the coordinate at its end state and one model-1 step later
    (the iteration: :func:`~p3rlib.arms.switching.matched_end_iterates`).

    No evaluation follows the transition step by step: ``g`` needs only the state at
    its end, which the first evaluation reaches in leaps and each later one by
    closing the previous end state again (``run.transition_end``). ``run`` is an
    :class:`ArmStepper`, or anything with its ``t``, ``dt``, ``t_out``,
    ``transition_end`` and ``exit_rates`` (the P3R's float kernel,
    :class:`p3rlib.p3r.kernel.Kernel`).

    Parameters
    ----------
    run : ArmStepper
    q : array_like
        State at sample ``k``, where the output transition starts.
    k : int
    start : tuple
        ``(value, rate, acceleration)`` of the coordinate at ``t_k``.
    guess : tuple
        ``(v1, a1)``: the first candidate end.
    iterations : int
    tol : float
    rates : array_like, optional
        The rates at k-3 to k-1 (for the step-by-step fallback), used only while they
        lie after the rates' last jump (``run.since``,
        :func:`~p3rlib.kinematics.integration.adams_ready`).

    Returns
    -------
    Transition

    Examples
    --------
    The output quartic of the P3R's smooth run, found again from the state where it
    starts:

    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario())
    >>> r = simulate_arm(sc, "smooth")
    >>> t0, name, quartic = r.transitions[2]
    >>> k = round(t0 / sc.dt)
    >>> policy = policy_for(sc, "smooth")
    >>> run = ArmStepper(sc)
    >>> run.qd[:k] = r.qd[:k]
    >>> start, guess = policy.output_boundary(k, r.q[k], run)
    >>> again = matched_quartic(run, r.q[k], k, start, guess, rates=r.qd[k - 3:k])
    >>> name, bool(abs(again.at(0.77)[0] - quartic.at(0.77)[0]) < 1e-12)
    ('output_transition', True)
    """
    t = run.t
    if not adams_ready(k, run.since):  # rates from before the rates' last jump: no history
        rates = None
    end = None  # (state, sample) at the end of the last transition evaluated
    it = sw.matched_end_iterates(guess, float(t[k]), run.dt, tol, iterations)
    x = next(it)
    while True:
        poly = sw.quartic(t[k], run.t_out, start, tuple(x))
        end = run.transition_end(q, k, Condition(sw.OUTPUT_TRANSITION, poly), rates, end)
        if end[1] >= len(t) - 1:  # the run ends inside the transition
            return poly
        r0, r1 = run.exit_rates(*end)
        gx = sw.matched_end_value(r0, r1, run.dt, t[end[1]], poly.t_end)
        try:
            x = it.send(gx)
        except StopIteration as stop:
            return sw.quartic(t[k], run.t_out, start, tuple(stop.value))


# -- the result -----------------------------------------------------------------------

class RunEvents:
    """:meth:`events` and :meth:`switches` of a run that has ``t`` and ``condition``.

    The one reader of a run's conditions, shared by every run type with them
    (:class:`Result`, :class:`p3rlib.p3r.simulation.Result`,
    :class:`p3rlib.p3r.stepping.SteppedRun`).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> run = SimpleNamespace(t=np.array([0.0, 0.1, 0.2]),
    ...                       condition=np.array(["monitoring", "avoid_collision", "monitoring"]))
    >>> RunEvents.events(run), RunEvents.switches(run)
    ([(0.0, 'monitoring'), (0.1, 'avoid_collision'), (0.2, 'monitoring')], [1, 2])
    """

    def switches(self) -> list[int]:
        """Sample indices where the condition changes (the first sample of the new one)."""
        c = self.condition
        return [i for i in range(1, len(c)) if c[i] != c[i - 1]]

    def events(self) -> list[tuple[float, str]]:
        """``(time, condition entered)`` at every change of condition, first sample included."""
        c = self.condition
        return [(float(self.t[i]), str(c[i])) for i in [0, *RunEvents.switches(self)]]


class JointColumns:
    """``column(joint, kind)`` for runs whose ``q``, ``qd``, ``qdd`` have joint columns.

    A subclass names its columns in ``joints`` (a field or a property) and the arrays
    it has in :attr:`kinds`. Every run type of the library (a simulation of any arm, a
    baseline run, a redundancy run) shares this one accessor.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> run = SimpleNamespace(joints=("a", "b"), kinds=("q",), q=np.eye(2))
    >>> JointColumns.column(run, "b").tolist()
    [0.0, 1.0]
    """

    #: The arrays of joint values this result has.
    kinds: tuple[str, ...] = ("q", "qd", "qdd")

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


@dataclass(frozen=True, eq=False)
class Result(JointColumns, RunEvents):
    """One simulated run, of the P3R or of any arm: what every engine returns.

    Attributes
    ----------
    scenario : ArmScenario or p3rlib.p3r.scenario.Scenario
        The run's scenario (the P3R's own, for :func:`p3rlib.p3r.simulate`).
    method : str
        ``"abrupt"`` or ``"smooth"`` (the policy's name).
    joints : tuple of str
        Column names of ``q``, ``qd``, ``qdd``: the mechanism's joints (the P3R's are
        :data:`p3rlib.p3r.robot.JOINTS`, in the order of Eq. 9).
    t : numpy.ndarray, shape (n,)
    q, qd, qdd : numpy.ndarray, shape (n, joints)
        Displacements, rates (the Davies velocities) and accelerations (their finite
        differences, ``scenario.differentiation``).
    condition : numpy.ndarray of str, shape (n,)
    monitor_rate : numpy.ndarray, shape (n,)
        Model 1's rate of the task's coordinate at each sample: the exit test.
    closure : numpy.ndarray, shape (n,)
        Largest closure error of the circuits at each sample.
    tool_error : numpy.ndarray, shape (n,)
        Largest deviation of the arm's tool (its own forward kinematics) from the
        path: position components (m) and the angle (rad) between the orientations.
    transitions : tuple
        ``(t, condition, Transition or None)`` at every change of condition.
    robust : RobustRecord or None
        With ``simulate_arm(..., robust=...)``: where the solve was damped and the
        primaries chosen again (:class:`p3rlib.arms.robust.RobustRecord`).

    The properties ``arm_*`` and ``task_*`` read an :class:`ArmScenario`'s mechanism.

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> r = simulate_arm(p3r_scenario(Scenario()), "abrupt")
    >>> r.events()[1], r.column("pr", "qd").shape
    ((0.276, 'avoid_collision'), (1001,))
    """

    scenario: ArmScenario
    method: str
    joints: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    condition: np.ndarray
    monitor_rate: np.ndarray
    closure: np.ndarray
    tool_error: np.ndarray
    transitions: tuple = ()
    robust: object = None

    @property
    def arm_joints(self) -> tuple[str, ...]:
        """The arm's joint names (the columns of :attr:`arm_q` and :attr:`arm_qd`)."""
        return self.scenario.mechanism.arm.joints

    @property
    def arm_q(self) -> np.ndarray:
        """The arm's displacements, shape (n, arm joints)."""
        return self.q[:, self.scenario.mechanism.arm_index]

    @property
    def arm_qd(self) -> np.ndarray:
        """The arm's joint rates, shape (n, arm joints)."""
        return self.qd[:, self.scenario.mechanism.arm_index]

    @property
    def task_value(self) -> np.ndarray:
        """The task's coordinate as the joint vector holds it (the clearance ``q_pr``)."""
        c = self.scenario.coordinate
        return c.sign * (self.q[:, c.index] - c.offset)

    @property
    def task_measure(self) -> np.ndarray:
        """The task's coordinate measured from the arm's joints alone (forward kinematics):
        the clearance ``|point - centre| - radius``, or the margin."""
        t = self.scenario.mechanism.tasks[self.scenario.task]
        return np.array([t.measure(qa) for qa in self.arm_q])


def check_arm_run(run, name: str = "run") -> Result:
    """``run`` itself if it is a run of an :class:`ArmScenario`; else a precise ValueError.

    Examples
    --------
    >>> check_arm_run("a file name", "result")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: result must be a Result of an ArmScenario (...), got str
    """
    if isinstance(run, Result) and isinstance(run.scenario, ArmScenario):
        return run
    what = (f"a run of a {type(run.scenario).__name__}" if isinstance(run, Result)
            else type(run).__name__ + (f": {run}" if isinstance(run, Exception) else ""))
    raise ValueError(f"{name} must be a Result of an ArmScenario (p3rlib.arms.simulate_arm or "
                     f"simulate_arm_batch), got {what}")


def simulate_arm(scenario: ArmScenario, method="smooth", limits="published",
                 robust=None) -> Result:
    """Run an :class:`ArmScenario` with ``"abrupt"`` or ``"smooth"`` switching (Sec. 4.3, 5).

    Parameters
    ----------
    scenario : ArmScenario
    method : {"abrupt", "smooth"} or SwitchingPolicy
        A name (:func:`policy_for` builds the policy from the scenario) or a policy
        of :mod:`p3rlib.arms.policy` watching the scenario's coordinate.
    limits : "published", ActuatorLimits or None
        After the run, one :class:`~p3rlib.arms.actuators.LimitWarning` per joint
        whose velocity, acceleration or jerk exceeds these bounds
        (:func:`~p3rlib.arms.dynamics.warn_limits`). ``"published"``: the arm's own
        (:func:`~p3rlib.arms.actuators.published_limits`: the Panda's, a URDF's;
        the P3R has none); ``None``: no check.
    robust : p3rlib.arms.robust.Robustness, optional
        Damp the solve near singularities and choose the primaries again when they
        degrade (:mod:`p3rlib.arms.robust`); the run's :attr:`Result.robust` says
        where. Without it, a singular ``N_s`` stops the run.

    Returns
    -------
    Result

    Raises
    ------
    ValueError
        A path that leaves the arm's reach, a matched quartic that does not converge.
    SingularNetworkError
        A Davies model becomes singular on the way (the message says which, and when).

    Examples
    --------
    The P3R experiment of the paper through the generic loop:

    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> r = simulate_arm(p3r_scenario(Scenario()), "smooth")
    >>> [round(t, 3) for t, _ in r.events()]
    [0.0, 0.276, 0.609, 0.755, 0.788]
    >>> bool(r.tool_error.max() < 1e-9), bool(r.closure.max() < 1e-11)
    (True, True)
    """
    if not isinstance(scenario, ArmScenario):
        raise ValueError(f"scenario must be an ArmScenario, got {type(scenario).__name__}")
    if isinstance(method, SwitchingPolicy):
        policy = method
        watched = getattr(policy, "coordinate", None)
        if watched is not None and watched != scenario.coordinate:
            raise ValueError(f"the policy watches {watched}, but the scenario's task "
                             f"{scenario.task!r} is {scenario.coordinate}")
    elif method in METHODS:
        policy = policy_for(scenario, method)
    else:
        raise ValueError(f"method must be 'abrupt', 'smooth' or a SwitchingPolicy, "
                         f"got {describe_value(method)}")
    if not (limits is None or isinstance(limits, ActuatorLimits)
            or (isinstance(limits, str) and limits == "published")):
        raise ValueError(f"limits must be 'published', an ActuatorLimits or None, got "
                         f"{describe_value(limits)}")
    t_out = getattr(policy, "t_out", None)
    run = ArmStepper(scenario, t_out) if robust is None else _robust(robust).stepper(scenario,
                                                                                     t_out)
    codes, closure, transitions = time_loop(run, policy, scenario.start_state)
    result = _result(run, policy.method, codes, closure, transitions)
    if robust is not None:
        result = robust.finish(run, result)
    if limits is not None:
        from .dynamics import warn_limits

        warn_limits(result, limits)
    return result


def _robust(robust):
    """``robust`` if it is a backend maker (:class:`p3rlib.arms.robust.Robustness`, or
    anything with its two hooks: ``stepper(scenario, t_out)`` gives the run's backend,
    ``finish(run, result)`` the result), else a ValueError. Duck-typed, so that this
    module, which :mod:`p3rlib.arms.robust` builds on, never imports it."""
    if not all(callable(getattr(robust, hook, None)) for hook in ("stepper", "finish")):
        raise ValueError(f"robust must be a p3rlib.arms.robust.Robustness or None, got "
                         f"{describe_value(robust)}")
    return robust


def time_loop(run, policy: SwitchingPolicy, q0=None):
    """The time loop of Sec. 4-5: from the closed start ``q0``, every sample of ``run``.

    ``run`` is a backend: an :class:`ArmStepper` (``N(q)`` formed from the joint screws
    and solved with LAPACK, for any arm; the P3R's :class:`~p3rlib.p3r.simulation.Stepper`
    with its closed-form ``N(q)``) or the P3R's float kernel
    (:class:`~p3rlib.p3r.kernel.Kernel`): the loop is :func:`steps`, the same for all.
    It fills ``run.q``, ``run.qd`` and ``run.monitor`` and returns what else a result
    needs. BLAS runs on one thread meanwhile
    (:func:`~p3rlib.kinematics.lapack.one_blas_thread`), unless the backend says it
    does not use it (``uses_blas = False``: the float kernel).

    Returns
    -------
    codes : numpy.ndarray of int
        Index in :data:`~p3rlib.arms.switching.CONDITIONS` of the condition in force at
        each sample.
    closure : numpy.ndarray
        Largest closure error at each sample.
    transitions : tuple
        ``(t, condition, Transition or None)`` at every change of condition.

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario(duration=0.3))
    >>> run = ArmStepper(sc)
    >>> codes, closure, transitions = time_loop(run, policy_for(sc, "abrupt"), sc.start_state)
    >>> transitions[0][:2], bool(closure.max() <= 1e-11), run.q.shape
    ((0.276, 'avoid_collision'), True, (301, 10))
    """
    loop = steps(run, policy, q0)
    with one_blas_thread() if getattr(run, "uses_blas", True) else nullcontext():
        try:
            next(loop)  # (no trace: the loop runs to its end in this one call)
        except StopIteration as stop:
            return stop.value
    raise AssertionError("steps without trace yields nothing")  # pragma: no cover


def steps(run, policy: SwitchingPolicy, q0=None, trace: bool = False):
    """The time loop of Sec. 4-5, the one every engine runs: a generator.

    Each sample ``k`` does what Sec. 4 describes, one call of the backend ``run`` each:

    1. ``run.rates``: the Davies rates of the model in force (Eq. 7) and model 1's rate
       of the watched coordinate (the exit test);
    2. the policy decides the condition from the state at ``t_k``; when it changes,
       the rates are solved again (and where the rates jump,
       :func:`~p3rlib.arms.policy.history_breaks`, the predictor's history starts
       again at ``k``);
    3. ``run.step``: one step of Eq. (8) from the Adams-Bashforth prediction (Euler's
       while fewer than four rates lie after the last jump,
       :func:`~p3rlib.kinematics.integration.adams_ready`), closed by the error virtual
       chain.

    The backend also gives ``begin`` (the closed start), ``recorders`` (where each
    sample's values go, :class:`Recorded`), ``t``, ``dt`` and what the policy reads
    (see :mod:`p3rlib.arms.policy`). With ``trace``, the generator yields after every
    sample ``(k, condition, switched, q, qd, monitor, q_next, error_next)`` (``q_next``
    None at the last sample), the view of the teaching loop
    (:class:`p3rlib.p3r.stepping.TimeLoop`); without it, it yields nothing. Either way
    it returns (``StopIteration.value``) what :func:`time_loop` returns.

    Examples
    --------
    The first two samples of the P3R's abrupt run, one record each:

    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario(duration=0.01))
    >>> loop = steps(ArmStepper(sc), policy_for(sc, "abrupt"), trace=True)
    >>> [(k, cond.name, bool(err < 1e-11)) for k, cond, *_, err in (next(loop), next(loop))]
    [(0, 'monitoring', True), (1, 'monitoring', True)]
    """
    n = len(run.t)
    q, err, frame = run.begin(q0)
    put_q, put_mon, put_qd = run.recorders()
    rates, step, times = run.rates, run.step, run.times
    sync = run.SYNC
    codes, closure, transitions = [], [], []
    past = []  # the rates at the last three samples, for the predictor
    cond = policy.start()
    code = _CODES[cond.name]
    run.since = since = 0  # the sample where the rates last jumped
    # the library's policies read a list as well as an array; any other gets an array
    plain = isinstance(q, np.ndarray) or type(policy).next in _READS_LISTS
    for k in range(n):
        qd, fac, mon = rates(q, frame, k, cond)                  # 1. Eq. (7)
        put_q(q)
        put_mon(mon)
        new = policy.next(cond, k, q if plain else run.q[k], mon, run)  # 2. the condition
        switched = new is not cond
        if switched:
            transitions.append((times[k], new.name, new.transition))
            if history_breaks(cond, new):  # the rates jump: they are no history
                run.since = since = k
            cond, code = new, _CODES[new.name]
            qd, fac, _ = rates(q, frame, k, cond)
        put_qd(qd)
        codes.append(code)
        closure.append(err)
        if k < n - 1:                                            # 3. Eq. (8)
            q_k = q
            q, err, frame = step(q, qd, k, fac, cond, past if adams_ready(k, since) else None)
            past.append(qd)
            if len(past) > 3:
                del past[0]
            if trace:
                yield k, cond, switched, q_k, qd, mon, q, err
        elif trace:
            yield k, cond, switched, q, qd, mon, None, math.nan
        if not (k + 1) % sync:  # keep the lists short on long runs
            run.sync()
    run.sync()
    return np.array(codes), np.array(closure), tuple(transitions)


#: The policies' ``next`` methods that read the state as a list too (the float kernel's).
_READS_LISTS = (AbruptPolicy.next, SmoothPolicy.next)


def _tool_error(run: ArmStepper) -> np.ndarray:
    """Largest deviation of the arm's tool from the path at every sample."""
    mech = run.mech
    arm = mech.arm
    qa = run.q[:, mech.arm_index]
    kin = run.kin if isinstance(run.kin, _Kinematics) else _Kinematics(mech)
    T = kin.arm_poses(qa) @ arm.home_pose
    if arm.planar:
        xd, yd, phid = run.P.T
        d = np.column_stack([T[:, 0, 2] - xd, T[:, 1, 2] - yd,
                             wrap_angle(np.arctan2(T[:, 1, 0], T[:, 0, 0]) - phid)])
        return np.abs(d).max(axis=1)
    Td = _poses_of(run.P)
    if mech.main.reference is not None:  # the chain's pose is Trans(p) R_ref Rx Ry Rz
        Td[:, :3, :3] = mech.main.reference @ Td[:, :3, :3]
    dp = np.abs(T[:, :3, 3] - Td[:, :3, 3]).max(axis=1)
    E = np.swapaxes(Td[:, :3, :3], 1, 2) @ T[:, :3, :3]
    s = 0.5 * np.stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0],
                        E[:, 1, 0] - E[:, 0, 1]], axis=1)
    ang = np.arctan2(np.linalg.norm(s, axis=1), (np.trace(E, axis1=1, axis2=2) - 1.0) / 2.0)
    return np.maximum(dp, ang)


def _poses_of(values) -> np.ndarray:
    """The 3P3R chain's poses ``Trans(p) Rx Ry Rz`` of its displacements, one per row."""
    v = np.asarray(values, dtype=float)
    ca, sa = np.cos(v[:, 3]), np.sin(v[:, 3])
    cb, sb = np.cos(v[:, 4]), np.sin(v[:, 4])
    cc, sc = np.cos(v[:, 5]), np.sin(v[:, 5])
    T = np.zeros((len(v), 4, 4))
    T[:, 0, 0], T[:, 0, 1], T[:, 0, 2] = cb * cc, -cb * sc, sb
    T[:, 1, 0] = ca * sc + sa * sb * cc
    T[:, 1, 1] = ca * cc - sa * sb * sc
    T[:, 1, 2] = -sa * cb
    T[:, 2, 0] = sa * sc - ca * sb * cc
    T[:, 2, 1] = sa * cc + ca * sb * sc
    T[:, 2, 2] = ca * cb
    T[:, :3, 3] = v[:, :3]
    T[:, 3, 3] = 1.0
    return T


def accelerations(qd: np.ndarray, dt: float, differentiation: str = "central") -> np.ndarray:
    """The reported accelerations of a run: finite differences of its Davies rates ``qd``.

    ``"central"``: :func:`numpy.gradient` (central inside, one-sided at the ends);
    ``"backward"``: ``(qd[k] - qd[k-1]) / dt``, the first row repeating the second. A
    single sample has zero acceleration.

    Examples
    --------
    >>> accelerations(np.array([[0.0], [1.0], [4.0]]), 0.5, "backward").ravel().tolist()
    [2.0, 2.0, 6.0]
    >>> accelerations(np.array([[0.0], [1.0], [4.0]]), 0.5).ravel().tolist()
    [2.0, 4.0, 6.0]
    """
    if differentiation not in ("central", "backward"):
        raise ValueError(f"differentiation must be 'central' or 'backward', got "
                         f"{differentiation!r}")
    qd = np.asarray(qd, dtype=float)
    if len(qd) < 2:
        return np.zeros_like(qd)
    if differentiation == "central":
        return np.gradient(qd, dt, axis=0)
    qdd = np.vstack([np.zeros((1, qd.shape[1])), np.diff(qd, axis=0) / dt])
    qdd[0] = qdd[1]
    return qdd


def _result(run: ArmStepper, method: str, codes, closure, transitions) -> Result:
    """The step check, accelerations, tool error and condition names of a finished run."""
    sc, dt, qd = run.scenario, run.dt, run.qd
    check_steps(run.t, run.q, qd, run._revolute, run.mech.joint_names)
    qdd = accelerations(qd, dt, sc.differentiation)
    names = np.array(sw.CONDITIONS)
    return Result(sc, method, run.mech.joint_names, run.t, run.q, qd, qdd, names[codes],
                     run.monitor, closure, _tool_error(run), transitions)
