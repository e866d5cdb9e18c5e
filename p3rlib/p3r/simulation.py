"""The time loop of the P3R experiment, with abrupt or smooth model switching.

The P3R is one instance of the generic arm loop (:mod:`p3rlib.arms.loop`): a
:class:`Stepper` is an :class:`~p3rlib.arms.loop.ArmStepper` of the experiment
(:func:`~p3rlib.arms.examples.p3r_scenario`) with the P3R's closed-form ``N(q)``,
and ``simulate(..., engine="stepper")`` runs :func:`~p3rlib.arms.loop.time_loop`
on it. Each step of length ``dt`` does what Sec. 4 describes, one method of
:class:`Stepper` each:

1. :meth:`Stepper.solve`: the Davies rates of the model in force (Eq. 7); model 1
   imposes the carriage velocity ``v_A``, model 2 the clearance rate;
2. the switching policy (:mod:`p3rlib.p3r.policy`) decides the condition from the
   state at ``t_k``; when it changes, the rates are solved again for the new one;
3. :meth:`Stepper.advance`: one step of Eq. (8), the primaries put on their targets
   at ``t_k+1``, and the remaining closure error of both circuits removed by the
   error virtual chain (:func:`p3rlib.kinematics.closure.close_circuits`).

:func:`simulate` runs that loop by default with the same steps written in plain
floats (:class:`p3rlib.p3r.kernel.Kernel`: closed-form solves of the block
structure of ``N_s``, several times faster); ``engine="stepper"`` runs it with the
methods of :class:`Stepper` as listed above. The two give the same run to
round-off (``tests/test_kernel.py``).

Reported accelerations are finite differences of the Davies velocities
(``Scenario.differentiation``).
"""

from __future__ import annotations

import contextvars
import math
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..arms.examples import p3r_scenario
from ..arms.loop import ArmStepper, RunEvents, accelerations, time_loop
from ..kinematics.screws import wrap_angle
from . import switching as sw
from .policy import SwitchingPolicy, policy_for
from .robot import JOINTS, P3R, GenericP3R
from .scenario import Scenario, load_scenario

__all__ = ["JointColumns", "Result", "Stepper", "simulate", "initial_configuration",
           "robot_of", "default_engine", "METHODS", "ENGINES"]

METHODS = ("abrupt", "smooth")
#: What may run :func:`simulate`'s loop (see its ``engine``).
ENGINES = ("kernel", "stepper")
# the engine of a simulate() call that names none (default_engine sets it for a block)
_ENGINE = contextvars.ContextVar("p3rlib_default_engine", default="kernel")
_I = {n: i for i, n in enumerate(JOINTS)}
_PR = _I["pr"]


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
class Result(JointColumns, RunEvents):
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


class Stepper(ArmStepper):
    """The per-step work of the P3R experiment: the generic arm loop's, on the P3R.

    An :class:`~p3rlib.arms.loop.ArmStepper` of the scenario's
    :func:`~p3rlib.arms.examples.p3r_scenario` (the arm, the PPR and RPR chains,
    model 1 imposing ``v_A``, model 2 the clearance), with the P3R's closed-form
    ``N(q)`` and closure error (:class:`~p3rlib.p3r.robot.P3R`, or the generic chain
    code for ``kinematics="generic"``). Every piece of a step is the generic one:
    :meth:`solve` (Eq. 7), :meth:`monitor_rate` (the exit test), :meth:`predict` and
    :meth:`advance` (Eq. 8 and the error virtual chain), :meth:`matched_quartic`.

    It also holds the run's arrays as they fill: ``q`` and ``qd`` (the state and
    the rates in force at each sample, columns in the order of
    :data:`~p3rlib.p3r.robot.JOINTS`) and ``monitor`` (model 1's clearance rate at
    each sample, the exit test). ``sc`` is the P3R :class:`Scenario`; ``scenario`` the
    :class:`~p3rlib.arms.loop.ArmScenario` it becomes.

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

    def __init__(self, sc: Scenario, kinematics: str = "fast"):
        robot = robot_of(sc, kinematics)
        super().__init__(p3r_scenario(sc), sc.t_out, kinematics=robot)
        self.sc = sc
        self.robot = robot
        self.pose = sc.trajectory.pose(self.t)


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
        What runs the loop. ``"stepper"`` runs the generic arm loop
        (:func:`~p3rlib.arms.loop.time_loop`) on a :class:`Stepper`, one method per
        piece: the reference, and the only engine for ``kinematics="generic"``.
        ``"kernel"`` (the default for ``"fast"``, unless :func:`default_engine` says
        otherwise) runs the same steps with plain floats and closed-form solves of
        ``N_s`` (:class:`p3rlib.p3r.kernel.Kernel`), several times faster; the two
        give the same run to round-off.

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
    run = Stepper(sc, kinematics)  # the generic arm loop, on the P3R
    codes, closure, transitions = time_loop(run, policy, initial_configuration(sc))
    return _result(run, policy.method, codes, closure, transitions)


def default_engine(engine: str):
    """Inside the block, every :func:`simulate` call that names no ``engine`` uses ``engine``.

    A context manager (``with default_engine("stepper"): ...``); a bad ``engine`` is
    refused at the call.

    ``default_engine("stepper")`` runs everything built on ``simulate`` (the fit, the
    scorecard, the studies, ``reproduce``) on the generic arm loop instead of the
    float kernel: the same numbers (``tests/test_generic_loop.py``), about four times
    slower. Per thread and per task (a :mod:`contextvars` variable); worker
    processes do not inherit it.

    Examples
    --------
    >>> with default_engine("stepper"):
    ...     r = simulate(Scenario(duration=0.3), "smooth")
    >>> type(r).__name__, r.events()[1]
    ('Result', (0.276, 'input_transition'))
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be 'kernel' or 'stepper', got {engine!r}")
    return _engine_block(engine)


@contextmanager
def _engine_block(engine: str):
    token = _ENGINE.set(engine)
    try:
        yield
    finally:
        _ENGINE.reset(token)


def _engine(engine, kinematics) -> str:
    """The engine :func:`simulate` uses: ``"kernel"`` or ``"stepper"``."""
    if kinematics not in ("fast", "generic"):
        raise ValueError(f"kinematics must be 'fast' or 'generic', got {kinematics!r}")
    if engine is None:
        return _ENGINE.get() if kinematics == "fast" else "stepper"
    if engine not in ("kernel", "stepper"):
        raise ValueError(f"engine must be 'kernel' or 'stepper', got {engine!r}")
    if engine == "kernel" and kinematics == "generic":
        raise ValueError("engine='kernel' has the fast kinematics built in; "
                         "kinematics='generic' runs on engine='stepper'")
    return engine


def _result(run: Stepper, method: str, codes, closure, transitions) -> Result:
    """Accelerations, tool error and condition names of a finished run."""
    sc, dt, qd = run.sc, run.sc.dt, run.qd
    qdd = accelerations(qd, dt, sc.differentiation)
    dev = run.robot.tool_poses(run.q) - run.pose.T
    dev[:, 2] = wrap_angle(dev[:, 2])
    names = np.array(sw.CONDITIONS)
    return Result(sc, method, run.t.copy(), run.q, qd, qdd, names[codes], run.monitor, closure,
                  np.abs(dev).max(axis=1), transitions)
