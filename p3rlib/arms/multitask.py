"""Several secondary tasks at once in one arm run: each its own four conditions (Sec. 4-5).

The paper switches one secondary task: model 1 (Eq. 10) imposes the tool and ``r``
arm joints and only watches the task, model 2 (Eq. 11) imposes the task's
coordinate in place of one of those joints. With ``k`` tasks (clearances to several
obstacles, margins to several joint limits) each task ``i`` is given its own arm
joint ``j_i`` of model 1 to replace, and its own state: monitoring, input transition,
avoid collision, output transition (or the abrupt method's two), with its own limit,
its quintic and its quartic. At every step the model in force imposes

* the tool's virtual joints (the whole pose, or its position alone with
  ``ToolTask(arm, position_only=True)``, which leaves the arm more redundancy);
* every task that is not monitoring: its coordinate on its own polynomial or hold;
* model 1's arm joints, less ``j_i`` of each of those tasks.

So the active tasks replace as many redundant joint rates, and a model exists for
every set of active tasks when the arm has ``r >= k`` degrees of redundancy
(:class:`MultiTaskScenario` says so, precisely, when it has not: the Panda has
``r = 1`` over its 6-dof pose, ``r = 4`` over its tool position).

Why the velocities stay continuous: a task enters with its quintic starting at its
rate under the model in force, so the new model's rates at that instant are the old
ones (the only constraint exchanged, ``j_i``'s rate for the task's rate, holds in
both); it leaves through its quartic ending on the rate that the model without it
gives, where ``j_i`` has its model-1 rate again. The other tasks' impositions go on
unchanged meanwhile, so a task may enter or leave while another is in its own
transition. Task ``i``'s exit test (``monitor``) is its coordinate's rate under the
model in force with task ``i`` released and ``j_i`` imposed again.

Nothing decides here: each task's policy is
:class:`~p3rlib.arms.policy.SmoothPolicy` or
:class:`~p3rlib.arms.policy.AbruptPolicy`, reading a per-task view of the run
(:class:`TaskView`); the loop is :func:`~p3rlib.arms.loop.time_loop`; the matched
output quartic is :func:`~p3rlib.arms.loop.matched_quartic` (its look-ahead follows
the other tasks in the conditions they are in when the quartic starts). The
lock-step batch (:mod:`p3rlib.arms.batch`) runs one task: several run here, serially.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from functools import cached_property, lru_cache

import numpy as np

from ..kinematics.closure import ClosureError, close_circuits
from ..kinematics.davies import PrimaryChoiceError, SingularNetworkError
from ..kinematics.integration import adams_weights, check_steps
from ..kinematics.screws import check_scalar, describe_value
from . import switching as sw
from .catalog import panda_arm
from .examples import PANDA_READY, CirclePath
from .loop import (
    METHODS,
    ArmStepper,
    Result,
    _Kinematics,
    _rate_spec,
    _tool_error,
    accelerations,
    check_run_settings,
    matched_quartic,
    path_samples,
    policy_of,
    sample_count,
    task_coordinate,
    time_loop,
)
from .models import propose_primaries
from .policy import MONITORING, Condition, SwitchingPolicy
from .tasks import JointLimitMargin, LinkClearanceTask, TaskMechanism, ToolTask

__all__ = ["UnmatchedQuartic", "TaskConditions", "MultiTaskScenario", "MultiTaskPolicy",
           "multitask_policy", "replan_output", "MultiTaskStepper", "TaskView", "MultiTaskResult",
           "simulate_multitask",
           "Halving", "halving", "PandaMultiLayout", "panda_multitask_layout",
           "panda_multitask_example"]


class UnmatchedQuartic(UserWarning):
    """A task's matched output quartic fell back to the exit rate carried over ``t_out``
    (:meth:`TaskView.matched_quartic`): the rates may jump where it ends. The run
    records each in :attr:`MultiTaskResult.fallbacks`.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("error", UnmatchedQuartic)  # a fallback stops the run
    ...     r = simulate_multitask(panda_multitask_example(dt=0.004).replace(duration=0.3))
    >>> r.fallbacks
    ()
    """


@dataclass(frozen=True)
class TaskConditions:
    """The condition of every secondary task at once: one :class:`~p3rlib.arms.policy.Condition`
    per task, in the scenario's order.

    It stands where the one-task loop has a condition: :attr:`name` (a summary: the
    highest of :data:`~p3rlib.arms.switching.CODES` among the tasks, so
    ``"monitoring"`` exactly when every task is watched), :attr:`model` (which tasks
    are imposed) and :attr:`transition` (the one the latest change entered, what a
    run's ``transitions`` record). The rates jump when any task's do
    (:func:`~p3rlib.arms.policy.history_breaks`).

    Examples
    --------
    >>> c = TaskConditions((MONITORING, MONITORING))
    >>> c.name, c.model
    ('monitoring', 1)
    >>> d = c.with_part(1, Condition(sw.AVOID_COLLISION, hold=0.1))
    >>> d.name, d.model, d.active
    ('avoid_collision', (1,), (1,))
    """

    parts: tuple[Condition, ...]
    transition: sw.Transition | None = None

    @property
    def name(self) -> str:
        """The summary condition: the furthest along of the tasks' (``monitoring`` if all are)."""
        return sw.CONDITIONS[max(sw.CODES[p.name] for p in self.parts)]

    @property
    def active(self) -> tuple[int, ...]:
        """The positions of the tasks whose coordinate is imposed (not monitoring)."""
        return tuple(i for i, p in enumerate(self.parts) if p.name != sw.MONITORING)

    @property
    def model(self):
        """``1`` when every task is watched (model 1), else the tuple of :attr:`active` tasks."""
        a = self.active
        return a if a else 1

    def with_part(self, i: int, condition: Condition) -> TaskConditions:
        """These conditions with task ``i``'s replaced by ``condition``."""
        parts = list(self.parts)
        parts[i] = condition
        return TaskConditions(tuple(parts), condition.transition)


def _limits(value, tasks: tuple[str, ...]) -> dict[str, float]:
    if isinstance(value, Mapping):
        unknown = [n for n in value if n not in tasks]
        missing = [n for n in tasks if n not in value]
        if unknown or missing:
            raise ValueError(f"limits must give one limit per task {list(tasks)}"
                             + (f"; unknown {unknown}" if unknown else "")
                             + (f"; missing {missing}" if missing else ""))
        return {n: check_scalar(value[n], f"limits[{n!r}]") for n in tasks}
    v = check_scalar(value, "limits", expected="a finite number or a mapping task -> limit")
    return dict.fromkeys(tasks, v)


@dataclass(frozen=True, eq=False)
class MultiTaskScenario:
    """An arm run with several secondary tasks, each switching on its own (Sec. 4-5 per task).

    Parameters
    ----------
    mechanism : TaskMechanism
        The arm closed by its main task and the secondary tasks.
    path : callable
        ``path(t)``: the desired tool pose and velocity
        (:func:`~p3rlib.arms.loop.path_samples`); with a position-only tool task
        only the position is imposed.
    q0 : array_like
        The arm's start configuration (closed on the path with model 1's primaries
        held).
    limits : float or mapping
        Each task's limit (a clearance in m, a margin in rad or m): one number for
        all, or ``{task: limit}``.
    tasks : sequence of str, optional
        The tasks that switch (default: every secondary task of the mechanism).
    dt, duration : float
        Time step and experiment time (s).
    model1 : sequence of str, optional
        Model 1's primaries: the main task's imposed joints and ``r`` arm joints
        (default: the best-conditioned at the start,
        :func:`~p3rlib.arms.models.propose_primaries`).
    swaps : mapping, optional
        ``{task: arm joint of model 1}``: the joint each task replaces while imposed
        (default: model 1's arm joints in order, task by task, or if a model is then
        singular at the start, the first other assignment under which none is).
    joint_rates : float, callable or mapping
        Rates model 1 imposes on its arm joints, as
        :class:`~p3rlib.arms.loop.ArmScenario`'s.
    t_in, t_out, trigger, output_end, differentiation, predictor, length
        As :class:`~p3rlib.arms.loop.ArmScenario`, the same for every task.

    Raises
    ------
    ValueError
        Naming the field: a bad value; more tasks than the arm has degrees of
        redundancy (the message gives both counts and what to do); a start that
        cannot be closed or is inside a limit; a model that is singular at the start
        (``SingularNetworkError``, naming the tasks imposed).

    Examples
    --------
    The Panda's 7 joints against its 6-dof tool pose leave one degree of redundancy,
    too little for two tasks at once:

    >>> from p3rlib.arms import ClearanceTask, JointLimitMargin, ToolTask, TaskMechanism
    >>> from p3rlib.arms import PANDA_READY, panda_arm
    >>> from p3rlib.arms.examples import CirclePath
    >>> arm = panda_arm()
    >>> T0 = arm.tool_pose(PANDA_READY)
    >>> path = CirclePath(T0[:3, 3] - [0, 0.1, 0], 0.1, [0, 1, 0], [0, 0, 1], 6.283, T0[:3, :3])
    >>> tasks = [ClearanceTask(arm, "elbow", [0.3, 0.3, 0.6], 0.05),
    ...          JointLimitMargin(arm, "j1", "lower", limit=-0.7)]
    >>> MultiTaskScenario(TaskMechanism(ToolTask(arm), tasks), path, PANDA_READY, 0.05)
    Traceback (most recent call last):
    ...
    ValueError: arm 'panda' has too little redundancy for 2 secondary tasks held at once: \
its 7 joints over its 6-dof tool task ['px', 'py', 'pz', 'rx', 'ry', 'rz'] leave r = 1 < \
k = 2: give at most 1 task; or impose the tool's position only, ToolTask(arm, \
position_only=True), which leaves 4

    Its position alone leaves four:

    >>> tool = ToolTask(arm, reference=T0[:3, :3], position_only=True)
    >>> sc = MultiTaskScenario(TaskMechanism(tool, tasks), path, PANDA_READY, 0.05)
    >>> sc.redundancy, sc.model1[3:], sc.swaps
    (4, ('j3', 'j5', 'j6', 'j7'), {'clearance': 'j3', 'j1_lower': 'j5'})
    """

    mechanism: TaskMechanism
    path: Callable
    q0: np.ndarray
    limits: object
    tasks: tuple[str, ...] | None = None
    dt: float = 0.001
    duration: float = 1.0
    model1: tuple[str, ...] | None = None
    swaps: Mapping | None = None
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
        put = object.__setattr__
        mech = self.mechanism
        if not isinstance(mech, TaskMechanism):
            raise ValueError(f"mechanism must be a TaskMechanism, got {type(mech).__name__}")
        names = [t.name for t in mech.secondaries]
        tasks = tuple(names) if self.tasks is None else self.tasks
        if isinstance(tasks, str) or not isinstance(tasks, Sequence) or not tasks:
            raise ValueError(f"tasks must be a non-empty sequence of the mechanism's secondary "
                             f"tasks {names}, got {describe_value(self.tasks)}")
        tasks = tuple(tasks)
        bad = [t for t in tasks if t not in names]
        if bad or len(set(tasks)) != len(tasks):
            raise ValueError(f"tasks must name secondary tasks of the mechanism {names}, each "
                             f"once, got {list(tasks)}")
        put(self, "tasks", tasks)
        outputs = mech.main.outputs
        r = mech.primary_count - len(outputs)
        if r < len(tasks):
            pos = ("" if mech.main.position_only else
                   "; or impose the tool's position only, ToolTask(arm, position_only=True), "
                   f"which leaves {mech.primary_count - (2 if mech.arm.planar else 3)}")
            raise ValueError(
                f"arm {mech.arm.name!r} has too little redundancy for {len(tasks)} secondary "
                f"tasks held at once: its {mech.arm.n} joints over its {len(outputs)}-dof "
                f"tool task {list(outputs)} leave r = {r} < k = {len(tasks)}: give at most "
                f"{r} task{'s' if r != 1 else ''}{pos}")
        put(self, "limits", _limits(self.limits, tasks))
        check_run_settings(self)
        arm_joints = mech.arm.joints
        taken = {j for t in tasks for j in mech.tasks[t].outputs}
        values0, _ = path_samples(self.path, [0.0], mech.arm.planar, mech.main.joints,
                                  mech.main.reference)
        q = mech.configuration(self.q0)
        q[mech.index(outputs)] = values0[0][:len(outputs)]
        if self.model1 is None:
            cands = [j for j in arm_joints if j not in taken]
            m1 = propose_primaries(mech, q, fixed=outputs, candidates=cands, top=1,
                                   length=self.length)[0].primaries
        else:
            m1 = mech.resolve(self.model1)
        m1 = tuple(m1)
        imposed = [j for j in m1 if j in arm_joints]
        if any(j not in m1 for j in outputs) or len(m1) != len(outputs) + len(imposed):
            raise PrimaryChoiceError(f"model1 must be the main task's {list(outputs)} and arm "
                                     f"joints, got {list(m1)}")
        if any(j in taken for j in imposed):
            raise PrimaryChoiceError(f"model1 must not impose the joints the tasks watch "
                                     f"{sorted(taken)} (Eq. 10), got {list(m1)}")
        put(self, "model1", m1)
        if len(imposed) < len(tasks):
            raise PrimaryChoiceError(f"model1 imposes {len(imposed)} arm joints {imposed}, but "
                                     f"{len(tasks)} tasks each need one to replace")
        if self.swaps is None:  # in order first, then the others (checked below)
            choices = [dict(zip(tasks, p, strict=True))
                       for p in itertools.permutations(imposed, len(tasks))]
            swaps = choices[0]
        elif isinstance(self.swaps, Mapping):
            swaps = dict(self.swaps)
            if set(swaps) != set(tasks) or any(swaps[t] not in imposed for t in tasks) \
                    or len(set(swaps.values())) != len(tasks):
                raise PrimaryChoiceError(f"swaps must give each task {list(tasks)} its own arm "
                                         f"joint of model 1 {imposed}, got {swaps}")
            swaps = {t: swaps[t] for t in tasks}
            choices = [swaps]
        else:
            raise ValueError(f"swaps must be a mapping task -> arm joint, got "
                             f"{describe_value(self.swaps)}")
        put(self, "swaps", swaps)
        rates = self.joint_rates
        if isinstance(rates, Mapping):
            unknown = [j for j in rates if j not in imposed]
            if unknown:
                raise ValueError(f"joint_rates names {unknown}, but model 1 imposes {imposed}")
            spec = {j: _rate_spec(rates.get(j, 0.0), j) for j in imposed}
        else:
            spec = {j: _rate_spec(rates, j) for j in imposed}
        put(self, "_rates", spec)
        model = self.model_of(())
        s = model.secondary_index
        try:
            q, _ = close_circuits(q.astype(float), s, mech.closure_error,
                                  lambda x: mech.network_matrix(x)[:, s], tol=1e-13,
                                  max_iter=40, accept=1e-11, max_step=0.5,
                                  singular=model.singular_error,
                                  what="the start q0 could not be closed on the path's "
                                       "start pose")
        except ClosureError as e:
            raise ValueError(f"{e} (is the pose within reach from q0?)") from None
        N = mech.network_matrix(q)
        first = None
        for swaps in choices:
            put(self, "swaps", swaps)
            error = self._singular_model(N)
            if error is None:
                break
            first = first or error
        else:
            put(self, "swaps", choices[0])
            raise first
        put(self, "start_state", q)
        for name in tasks:
            x = task_coordinate(mech, name).value(q)
            if x <= self.limits[name]:
                raise ValueError(f"the start is already inside the limit of task {name!r}: "
                                 f"{x:.6g} <= {self.limits[name]}")

    @property
    def n_steps(self) -> int:
        """Number of samples, t = 0 included (:func:`~p3rlib.arms.loop.sample_count`)."""
        return sample_count(self.duration, self.dt)

    def _singular_model(self, N) -> SingularNetworkError | None:
        """The error of the first model (set of active tasks) singular at ``N``, or None."""
        tasks = self.tasks
        for size in range(len(tasks) + 1):
            for active in itertools.combinations(range(len(tasks)), size):
                m = self.model_of(active)
                try:
                    m.check(N[:, m.secondary_index])
                except SingularNetworkError as e:
                    return SingularNetworkError(
                        e.condition_number, e.joints,
                        f"the model imposing {[tasks[i] for i in active] or 'no task'} "
                        f"{list(m.primaries)} at the start")
        return None

    @property
    def redundancy(self) -> int:
        """Degrees of redundancy over the main task: primaries less the tool's imposed joints."""
        return self.mechanism.primary_count - len(self.mechanism.main.outputs)

    @cached_property
    def coordinates(self) -> tuple:
        """Each task's :class:`~p3rlib.arms.policy.TaskCoordinate`, in :attr:`tasks` order."""
        return tuple(task_coordinate(self.mechanism, t) for t in self.tasks)

    def primaries(self, active: Sequence[int]) -> tuple[str, ...]:
        """The primaries of the model that imposes the tasks at positions ``active``.

        Model 1's, with the arm joint :attr:`swaps` gives each of those tasks replaced
        by the task's coordinate.
        """
        freed = {self.swaps[self.tasks[i]] for i in active}
        outs = [j for i in sorted(active) for j in self.mechanism.tasks[self.tasks[i]].outputs]
        return (*(j for j in self.model1 if j not in freed), *outs)

    def model_of(self, active: Sequence[int]):
        """The :class:`~p3rlib.kinematics.davies.DaviesModel` of :meth:`primaries`."""
        return self.mechanism.model(self.primaries(active), self.length)

    def imposed_rate(self, joint: str, t) -> np.ndarray:
        """Rate model 1 imposes on its arm joint ``joint`` at the time(s) ``t``."""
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

    def replace(self, **changes) -> MultiTaskScenario:
        """A copy with some fields replaced, validated again."""
        names = [f.name for f in fields(self) if f.init]
        unknown = sorted(set(changes) - set(names))
        if unknown:
            raise ValueError(f"unknown scenario field(s) {unknown}; fields are {names}")
        kw = {n: getattr(self, n) for n in names}
        kw.update(changes)
        return MultiTaskScenario(**kw)


class MultiTaskPolicy(SwitchingPolicy):
    """One policy per task, each deciding its own condition (no decision of its own).

    :meth:`next` asks each task's policy in turn, with that task's monitored rate and
    a :class:`TaskView` of the run, and returns the :class:`TaskConditions` they give.

    Examples
    --------
    >>> from p3rlib.arms.policy import AbruptPolicy
    >>> p = MultiTaskPolicy([AbruptPolicy(0.1, coordinate=3), AbruptPolicy(0.2, coordinate=4)])
    >>> p.method, p.start().name
    ('abrupt', 'monitoring')
    """

    def __init__(self, policies: Sequence[SwitchingPolicy]):
        policies = tuple(policies)
        if not policies or not all(isinstance(p, SwitchingPolicy) for p in policies):
            raise ValueError("policies must be a non-empty sequence of SwitchingPolicy")
        methods = {p.method for p in policies}
        if len(methods) != 1:
            raise ValueError(f"the tasks' policies must share one method, got {sorted(methods)}")
        self.policies = policies
        self.method = policies[0].method

    def start(self) -> TaskConditions:
        """The start: every task in its monitoring condition."""
        return TaskConditions(tuple(p.start() for p in self.policies))

    def next(self, cond, k, q, monitor_rate, run):
        """Each task's ``next`` from its own condition and monitored rate; ``cond`` if none
        changes.

        When a task enters a transition (an input quintic or an output quartic: what
        a look-ahead cannot foresee, :meth:`TaskView.conditions_at`), every other task in
        a matched output transition has its quartic found again from ``t_k``
        (:func:`replan_output`): its look-ahead had that task in its old condition.
        """
        new, changed = cond, []
        for i, p in enumerate(self.policies):
            part = new.parts[i]
            c = p.next(part, k, q, monitor_rate[i], run.view(i, new))
            if c is not part:
                new = new.with_part(i, c)
                if c.name in _UNFORESEEN:
                    changed.append(i)
        if not changed:
            return new
        entered = new.transition
        for i, p in enumerate(self.policies):
            part = new.parts[i]
            if (i not in changed and part.name == sw.OUTPUT_TRANSITION
                    and getattr(p, "output_end", None) == "matched"):
                new = new.with_part(i, replan_output(part, k, q, run.view(i, new)))
        return TaskConditions(new.parts, entered)


#: The conditions a task enters on its state (not at a transition's end): the ones
#: a look-ahead does not foresee.
_UNFORESEEN = (sw.INPUT_TRANSITION, sw.OUTPUT_TRANSITION)


def replan_output(cond: Condition, k: int, q, view: TaskView) -> Condition:
    """Task's output transition ``cond`` found again at sample ``k``: a matched quartic
    (:func:`~p3rlib.arms.loop.matched_quartic`) from where ``cond``'s quartic is at
    ``t_k`` (value, rate and acceleration, so nothing jumps), over ``t_out`` again, its
    look-ahead under the conditions in force now (``view``).

    Examples
    --------
    >>> replan_output(MONITORING, 0, None, None)
    Traceback (most recent call last):
    ...
    ValueError: cond must be an output transition, got 'monitoring'
    """
    if cond.name != sw.OUTPUT_TRANSITION:
        raise ValueError(f"cond must be an output transition, got {cond.name!r}")
    old = cond.transition
    start = old.at(float(view.t[k]))
    guess = old.at(old.t_end)[1:]
    rates = view.qd[k - 3:k] if k >= 3 else None
    return Condition(sw.OUTPUT_TRANSITION, view.matched_quartic(q, k, start, guess, rates=rates))


def multitask_policy(scenario: MultiTaskScenario, method: str) -> MultiTaskPolicy:
    """The :class:`MultiTaskPolicy` of ``method`` for ``scenario``: each task's policy
    (:func:`~p3rlib.arms.loop.policy_of`) with its own coordinate and limit.

    Examples
    --------
    >>> from p3rlib.arms.policy import TaskCoordinate
    >>> from types import SimpleNamespace
    >>> sc = SimpleNamespace(tasks=("a", "b"), limits={"a": 0.1, "b": 0.2}, t_in=0.1,
    ...                      t_out=0.05, trigger="limit", output_end="exit",
    ...                      coordinates=(TaskCoordinate(3), TaskCoordinate(4)))
    >>> [p.clearance_limit for p in multitask_policy(sc, "smooth").policies]
    [0.1, 0.2]
    """
    return MultiTaskPolicy([policy_of(method, scenario.limits[t], c, scenario)
                            for t, c in zip(scenario.tasks, scenario.coordinates, strict=True)])


class _Models(dict):
    """The Davies models of a run, built the first time a set of active tasks needs one."""

    def __init__(self, scenario: MultiTaskScenario):
        super().__init__()
        self.sc = scenario

    def __missing__(self, key):
        model = self.sc.model_of(() if key == 1 else key)
        self[key] = model
        return model


class TaskView:
    """What task ``i``'s policy reads of a multi-task run (:class:`~p3rlib.arms.policy.PolicyRun`).

    ``t``, ``dt``, ``qd`` and ``since`` are the run's; ``monitor`` is task ``i``'s
    column; :meth:`matched_quartic` is :func:`~p3rlib.arms.loop.matched_quartic` with
    the look-ahead of :meth:`transition_end` and :meth:`exit_rates`: the run under
    ``base`` (the conditions in force) with task ``i``'s replaced.

    Examples
    --------
    >>> from p3rlib.arms.policy import PolicyRun
    >>> sc = panda_multitask_example(duration=0.01)
    >>> run = MultiTaskStepper(sc)
    >>> view = run.view(2, TaskConditions((MONITORING,) * 3))
    >>> isinstance(view, PolicyRun), view.coordinate.index
    (True, 0)
    """

    def __init__(self, run: MultiTaskStepper, i: int, base: TaskConditions):
        self.run, self.i, self.base = run, i, base
        self.t, self.dt, self.t_out = run.t, run.dt, run.t_out
        self.coordinate = run.coordinates[i]

    @property
    def qd(self) -> np.ndarray:
        """The run's rates so far, one row per sample."""
        return self.run.qd

    @property
    def monitor(self) -> np.ndarray:
        """Task ``i``'s exit-test rate at the samples so far."""
        return self.run.monitor[:, self.i]

    @property
    def since(self) -> int:
        """The sample where the run's rates last jumped."""
        return self.run.since

    def matched_quartic(self, q, k: int, start, guess, iterations: int = 25,
                        tol: float = 1e-10, rates=None) -> sw.Transition:
        """Task ``i``'s output quartic ending on the rate the model without it gives there.

        The look-ahead holds the other tasks as they are (:meth:`conditions_at`); where
        that cannot be followed (a task held that would have left, the circuits do not
        close), the quartic ends on ``guess``, the fixed point's first candidate (the
        exit instant's rate carried to the quartic's end,
        :meth:`~p3rlib.arms.policy.SmoothPolicy.output_boundary`, or the end of the
        quartic found again, :func:`replan_output`), and
        :attr:`MultiTaskStepper.fallbacks` records ``(t, task)``. The rates may jump
        where such a quartic ends (by how far ``guess`` is from the model's rate there):
        a run with fallbacks is not shown continuous by :func:`halving`, and each
        fallback is an :class:`UnmatchedQuartic` warning. (The Panda example with
        ``t_out=0.2`` has one, at 0.656 s: the model imposing ``sphere2`` alone, ``j6``
        freed, nears a singularity where that quartic would end, so its look-ahead
        cannot close.)
        """
        try:
            return matched_quartic(self, q, k, start, guess, iterations, tol, rates)
        except ValueError as e:
            task = self.run.sc.tasks[self.i]
            self.run.fallbacks.append((float(self.t[k]), task))
            warnings.warn(UnmatchedQuartic(
                f"task {task!r}: the output quartic from t = {self.t[k]:.4f} s could not be "
                f"matched to the rate at its end ({str(e).splitlines()[0]}); it ends on the "
                f"exit rate carried over t_out, and the rates may jump there"), stacklevel=2)
            return sw.quartic(self.t[k], self.t_out, start, guess)

    def conditions_at(self, k: int, cond: Condition | None = None) -> TaskConditions:
        """The conditions of the look-ahead at sample ``k``: ``base`` with task ``i``'s
        replaced by ``cond`` (kept when None), every other task's transition that has
        ended by ``t_k`` moved on by that task's own policy (an input quintic to its
        hold, an output quartic to monitoring). Nothing else changes: the look-ahead
        does not predict a task entering or leaving (with the run's policies unknown,
        :attr:`MultiTaskStepper.policies` None, ``base`` stays as it is)."""
        c = self.base if cond is None else self.base.with_part(self.i, cond)
        policies = self.run.policies
        if policies is None:
            return c
        parts = list(c.parts)
        for j, p in enumerate(policies):
            while j != self.i and parts[j].transition is not None:
                nxt = p.next(parts[j], k, None, math.nan, self)   # decided by time alone
                if nxt is parts[j]:
                    break
                parts[j] = nxt
        return TaskConditions(tuple(parts), c.transition)

    def transition_end(self, q, k: int, cond: Condition, rates, end):
        """``(state, sample)`` where task ``i``'s transition ``cond`` from ``k`` ends."""
        run, coord = self.run, self.coordinate

        def at(kk):
            return self.conditions_at(kk, cond)

        if end is not None:
            try:
                qe, ke = end[0].copy(), end[1]
                qe[coord.index] = coord.joint_value(cond.clearance_target(run.t[ke]))
                run.close(qe, at(ke).model)
                return qe, ke
            except ValueError:
                pass
        return run.follow(q, k, at(k), rates, conditions=at)

    def exit_rates(self, q, k: int) -> tuple[float, float]:
        """Task ``i``'s rate, task ``i`` released, at sample ``k`` and one step later."""
        run, m = self.run, self.conditions_at(k, MONITORING)
        r0, lu = run.solve(q, k, m)
        q1, _ = run.advance(q, r0, k, lu, m)
        r1, _ = run.solve(q1, k + 1, m)
        return float(self.coordinate.rate(r0)), float(self.coordinate.rate(r1))


class MultiTaskStepper(ArmStepper):
    """The per-step work of a :class:`MultiTaskScenario`: :class:`~p3rlib.arms.loop.ArmStepper`'s,
    the model chosen by the set of active tasks.

    ``monitor`` has one column per task (each task's exit test), and :attr:`conditions`
    the :class:`TaskConditions` in force at each sample.

    Examples
    --------
    >>> MultiTaskStepper.LEAP
    8
    """

    def __init__(self, scenario: MultiTaskScenario):  # noqa: D107 - ArmStepper's, per task
        if not isinstance(scenario, MultiTaskScenario):
            raise ValueError(f"scenario must be a MultiTaskScenario, got "
                             f"{type(scenario).__name__}")
        self.scenario = self.sc = sc = scenario
        mech = self.mech = sc.mechanism
        self.kin = _Kinematics(mech)
        self.predictor = sc.predictor
        self.dt = dt = sc.dt
        n = sc.n_steps
        self.t = np.arange(n) * dt
        self.t_out = sc.t_out
        outs = mech.main.outputs
        self.main = mech.index(outs)
        self.P, self.V = path_samples(sc.path, self.t, mech.arm.planar, mech.main.joints,
                                      mech.main.reference)
        self._Pm, self._Vm = self.P[:, :len(outs)], self.V[:, :len(outs)]
        self.coordinates = sc.coordinates
        self.models = _Models(sc)
        imposed = [j for j in sc.model1 if j in mech.arm.joints]
        self._imposed_names = imposed
        R = np.column_stack([sc.imposed_rate(j, self.t) for j in imposed])
        self.rates_imposed = R
        self.increments = 0.5 * dt * (R[:-1] + R[1:]) if n > 1 else np.zeros((0, R.shape[1]))
        self._kept = {}
        self.nj = nj = len(mech.joint_names)
        self._records(n, nj)
        self.monitor = np.empty((n, len(sc.tasks)))
        self.times = self.t.tolist()
        self._adams = np.array(adams_weights(dt))
        self.since = 0
        self._revolute = np.array([i for i, kind in enumerate(mech.kinds) if kind != "P"],
                                  dtype=int)
        #: the conditions in force at each sample (set by :meth:`rates`)
        self.conditions: list = [None] * n
        #: the tasks' policies (set by :func:`simulate_multitask`): the look-ahead lets
        #: the other tasks' transitions run out by them (:meth:`TaskView.conditions_at`)
        self.policies: tuple | None = None
        #: ``(t, task)`` of every output quartic whose look-ahead failed and that ends
        #: on the fixed point's first candidate instead (:meth:`TaskView.matched_quartic`)
        self.fallbacks: list = []

    def _held(self, key):
        """``(joint indices, columns of rates_imposed)`` of the arm joints model ``key`` imposes."""
        got = self._kept.get(key)
        if got is None:
            freed = set() if key == 1 else {self.sc.swaps[self.sc.tasks[i]] for i in key}
            cols = [c for c, j in enumerate(self._imposed_names) if j not in freed]
            got = (self.mech.index([self._imposed_names[c] for c in cols]),
                   np.array(cols, dtype=int))
            self._kept[key] = got
        return got

    def view(self, i: int, base: TaskConditions) -> TaskView:
        """Task ``i``'s :class:`TaskView` of the run, ``base`` the conditions in force."""
        return TaskView(self, i, base)

    def solve(self, q, k: int, cond: TaskConditions, N=None):
        """Rates at sample ``k`` of the model of ``cond``, and the LU of its ``N_s``."""
        N = self.kin.network_matrix(q) if N is None else N
        w = cond.model
        qd = np.zeros(self.nj)
        qd[self.main] = self._Vm[k]
        idx, cols = self._held(w)
        qd[idx] = self.rates_imposed[k, cols]
        if w != 1:
            tk = self.t[k]
            for i in w:
                c = self.coordinates[i]
                qd[c.index] = c.joint_rate(cond.parts[i].clearance_rate(tk))
        try:
            lu = self.models[w].solve_in_place(N, qd)
        except SingularNetworkError as e:
            tasks = [] if w == 1 else [self.sc.tasks[i] for i in w]
            raise SingularNetworkError(e.condition_number, e.joints,
                                       f"the model imposing {tasks or 'no task'} at t = "
                                       f"{self.t[k]:.4f} s") from None
        return qd, lu

    def monitor_rate(self, N, lu, qd, k: int, cond: TaskConditions) -> np.ndarray:
        """Each task's exit test: its rate under the model in force with it released."""
        out = np.empty(len(self.coordinates))
        for i, c in enumerate(self.coordinates):
            if cond.parts[i].name == sw.MONITORING:
                out[i] = c.rate(qd)
            else:
                out[i] = c.rate(self.solve(None, k, cond.with_part(i, MONITORING), N)[0])
        return out

    def rates(self, q, frame, k: int, cond: TaskConditions):
        """:meth:`~p3rlib.arms.loop.ArmStepper.rates`, recording ``cond`` at sample ``k``."""
        self.conditions[k] = cond
        return super().rates(q, frame, k, cond)

    def predict(self, q, qd, k: int, cond: TaskConditions, history=None) -> np.ndarray:
        """The explicit step of Eq. (8), the tool, the held arm joints and every imposed
        task's coordinate on target at ``t_k+1``."""
        w = cond.model
        q_next = q + qd * self.dt if history is None else q + self._adams @ history
        q_next[self.main] = self._Pm[k + 1]
        idx, cols = self._held(w)
        q_next[idx] = q[idx] + self.increments[k, cols]
        if w != 1:
            t1 = self.t[k + 1]
            for i in w:
                c = self.coordinates[i]
                q_next[c.index] = c.joint_value(cond.parts[i].clearance_target(t1))
        return q_next

    def transition_end(self, q, k: int, cond, rates, end):
        """Refused: a multi-task run looks ahead per task (:meth:`TaskView.transition_end`)."""
        raise ValueError("a multi-task run looks ahead per task: use view(i, base)")

    def exit_rates(self, q, k: int):
        """Refused: a multi-task run looks ahead per task (:meth:`TaskView.exit_rates`)."""
        raise ValueError("a multi-task run looks ahead per task: use view(i, base)")


@dataclass(frozen=True, eq=False)
class MultiTaskResult(Result):
    """One run of a :class:`MultiTaskScenario`: :class:`~p3rlib.arms.loop.Result`'s arrays
    and, per task, its conditions.

    ``condition`` is the summary (:attr:`TaskConditions.name`), ``monitor_rate`` has
    one column per task, ``transitions`` holds ``(t, task, condition, Transition or
    None)`` at every change of a task's condition, and :attr:`task_value` and
    :attr:`task_measure` are mappings task -> array. With a position-only tool task,
    ``tool_error`` is the position's (m).

    Examples
    --------
    >>> sorted(f.name for f in MultiTaskResult.__dataclass_fields__.values())[-2:]
    ['tool_error', 'transitions']
    """

    task_condition: dict = field(default_factory=dict)
    #: ``(t, task)`` of each output quartic whose look-ahead failed, ending on the fixed
    #: point's first candidate instead (:meth:`TaskView.matched_quartic`); empty when none did
    fallbacks: tuple = ()

    @property
    def task_value(self) -> dict:
        """Each task's coordinate as the joint vector holds it (a clearance, a margin)."""
        return {t: c.sign * (self.q[:, c.index] - c.offset)
                for t, c in zip(self.scenario.tasks, self.scenario.coordinates, strict=True)}

    @property
    def task_measure(self) -> dict:
        """Each task's coordinate measured from the arm's joints alone (forward kinematics)."""
        mech = self.scenario.mechanism
        return {t: np.array([mech.tasks[t].measure(qa) for qa in self.arm_q])
                for t in self.scenario.tasks}

    @property
    def task_minimum(self) -> dict:
        """Each task's smallest value over the run (:attr:`task_value`)."""
        return {t: float(v.min()) for t, v in self.task_value.items()}

    @property
    def active_count(self) -> np.ndarray:
        """How many tasks are imposed (not monitoring) at each sample."""
        return sum((c != sw.MONITORING).astype(int) for c in self.task_condition.values())

    @property
    def velocity_change(self) -> float:
        """The largest change of any arm joint's rate from one sample to the next (rad/s,
        m/s): it halves with ``dt`` when the rates are continuous, and does not where
        they jump (:func:`halving`)."""
        return float(np.abs(np.diff(self.arm_qd, axis=0)).max())

    def task_events(self, task: str) -> list[tuple[float, str]]:
        """``(time, condition entered)`` of one task, its first sample included."""
        if task not in self.task_condition:
            raise ValueError(f"unknown task {describe_value(task)}; tasks are "
                             f"{list(self.task_condition)}")
        c = self.task_condition[task]
        return [(float(self.t[i]), str(c[i])) for i in range(len(c))
                if i == 0 or c[i] != c[i - 1]]


def _position_error(run: MultiTaskStepper) -> np.ndarray:
    """Largest deviation of the tool's position from the path's at every sample (m)."""
    mech = run.mech
    arm = mech.arm
    T = run.kin.arm_poses(run.q[:, mech.arm_index]) @ arm.home_pose
    d = arm.home_pose.shape[0] - 1
    return np.abs(T[:, :d, d] - run._Pm).max(axis=1)


def simulate_multitask(scenario: MultiTaskScenario, method="smooth") -> MultiTaskResult:
    """Run a :class:`MultiTaskScenario` with ``"abrupt"`` or ``"smooth"`` switching of every task.

    The one time loop (:func:`~p3rlib.arms.loop.time_loop`) with a
    :class:`MultiTaskStepper` and the tasks' policies (:func:`multitask_policy`).

    Examples
    --------
    >>> simulate_multitask("scenario.json")
    Traceback (most recent call last):
    ...
    ValueError: scenario must be a MultiTaskScenario, got str
    """
    if not isinstance(scenario, MultiTaskScenario):
        raise ValueError(f"scenario must be a MultiTaskScenario, got {type(scenario).__name__}")
    if isinstance(method, MultiTaskPolicy):
        policy = method
        if len(policy.policies) != len(scenario.tasks):
            raise ValueError(f"the policy has {len(policy.policies)} tasks' policies, the "
                             f"scenario {len(scenario.tasks)} tasks")
    elif method in METHODS:
        policy = multitask_policy(scenario, method)
    else:
        raise ValueError(f"method must be 'abrupt', 'smooth' or a MultiTaskPolicy, "
                         f"got {describe_value(method)}")
    run = MultiTaskStepper(scenario)
    run.policies = policy.policies
    codes, closure, _ = time_loop(run, policy, scenario.start_state)
    check_steps(run.t, run.q, run.qd, run._revolute, run.mech.joint_names)
    qdd = accelerations(run.qd, run.dt, scenario.differentiation)
    names = np.array(sw.CONDITIONS)
    per_task = {t: np.array([c.parts[i].name for c in run.conditions])
                for i, t in enumerate(scenario.tasks)}
    transitions = []
    for k, c in enumerate(run.conditions):
        for i, t in enumerate(scenario.tasks):
            if k and c.parts[i] is not run.conditions[k - 1].parts[i]:
                transitions.append((float(run.t[k]), t, c.parts[i].name, c.parts[i].transition))
    err = _position_error(run) if scenario.mechanism.main.position_only else _tool_error(run)
    return MultiTaskResult(scenario, policy.method, run.mech.joint_names, run.t, run.q, run.qd,
                           qdd, names[codes], run.monitor, closure, err, tuple(transitions),
                           task_condition=per_task, fallbacks=tuple(run.fallbacks))


@dataclass(frozen=True)
class Halving:
    """:func:`halving`'s measure of one method: the largest step-to-step change of a
    joint rate at ``dt`` and at ``dt / 2``, and their ratio.

    Examples
    --------
    >>> Halving("smooth", 0.004, 0.2, 0.1).ratio
    0.5
    """

    method: str
    dt: float
    change: float
    change_half: float

    @property
    def ratio(self) -> float:
        """``change_half / change``: about 0.5 for continuous rates, about 1 for a jump."""
        return self.change_half / self.change


def halving(scenario: MultiTaskScenario, methods: Sequence[str] = METHODS
            ) -> dict[str, Halving]:
    """Run ``scenario`` at its ``dt`` and at ``dt / 2`` with each method and compare the
    largest change of a joint rate in one step (:attr:`MultiTaskResult.velocity_change`).

    Continuous rates change by about their acceleration times ``dt`` in a step, so the
    change halves with ``dt`` (ratio about 0.5); a jump stays (ratio about 1).

    Examples
    --------
    >>> halving("scenario")
    Traceback (most recent call last):
    ...
    ValueError: scenario must be a MultiTaskScenario, got str
    """
    if not isinstance(scenario, MultiTaskScenario):
        raise ValueError(f"scenario must be a MultiTaskScenario, got {type(scenario).__name__}")
    methods = (methods,) if isinstance(methods, str) else tuple(methods)
    bad = [m for m in methods if m not in METHODS]
    if not methods or bad:
        raise ValueError(f"methods must be some of {list(METHODS)}, got {list(methods)}")
    half = scenario.replace(dt=scenario.dt / 2)
    return {m: Halving(m, scenario.dt, simulate_multitask(scenario, m).velocity_change,
                       simulate_multitask(half, m).velocity_change) for m in methods}


# -- the Panda's forearm against two spheres and its first joint against a limit ------

#: Model 1 of :func:`panda_multitask_example`: the tool's position and four arm joints.
_PANDA_HELD = ("j3", "j5", "j6", "j7")


@dataclass(frozen=True)
class PandaMultiLayout:
    """Where :func:`panda_multitask_layout` put the two spheres and the joint limit, and why.

    Attributes
    ----------
    centres : tuple of numpy.ndarray
        The two spheres' centres (m).
    radius, limit : float
        The spheres' radius and the clearance limit (m); ``limit`` is also the margin
        kept from ``j1``'s lower limit (rad).
    j1_lower : float
        ``j1``'s lower limit (rad), above the Panda's own (-2.8973 rad).
    times : tuple of float
        When model 1 alone brings the forearm's middle nearest each sphere (s).
    q_refs : tuple of numpy.ndarray
        Model 1's configurations then (the distance chains' references).
    alignments : tuple of float
        How much of the forearm's motion that each task's freed joint gives is across
        the link and across its path (1 is best for holding the clearance).
    model1_minimum : dict
        Each task's smallest value over model 1's run (its limit less ``depth``).

    Examples
    --------
    >>> lay = panda_multitask_layout()
    >>> lay.times, lay.radius, lay.limit
    ((0.3, 0.7), 0.05, 0.05)
    """

    centres: tuple
    radius: float
    limit: float
    j1_lower: float
    times: tuple
    q_refs: tuple
    alignments: tuple
    model1_minimum: dict


def _panda_circle(arm, q0) -> CirclePath:
    """The flange's circle of :func:`~p3rlib.arms.examples.panda_example` (0.1 m, 1 s)."""
    T0 = arm.tool_pose(q0)
    u, v = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    return CirclePath(T0[:3, 3] - 0.1 * u, 0.1, u, v, 2 * math.pi, T0[:3, :3])


def _forearm_middle(arm, q) -> np.ndarray:
    return 0.5 * (arm.point(q, "elbow") + arm.point(q, "wrist"))


@lru_cache(maxsize=4)
def panda_multitask_layout(radius: float = 0.05, limit: float = 0.05,
                           depth: float = 0.015) -> PandaMultiLayout:
    """Place two spheres by the Panda's forearm and a limit on ``j1``, all computed.

    1. Model 1 alone (the flange's position on the circle of
       :func:`~p3rlib.arms.examples.panda_example`, ``j3, j5, j6, j7`` held, nothing
       switching) gives the forearm's motion.
    2. Sphere 1 goes by the forearm's middle at 0.3 s, sphere 2 at 0.7 s, each on the
       side its task's freed joint (``j3``, ``j6``) can move the forearm away: along
       that motion's part across the link and across its path, at the distance
       ``radius + limit - depth``, so that model 1's clearance dips ``depth`` below
       the limit.
    3. ``j1``'s lower limit goes ``limit - depth`` below its lowest value under model 1
       (at 0.5 s, the circle's far side).

    Examples
    --------
    >>> lay = panda_multitask_layout()
    >>> [round(v, 3) for v in lay.model1_minimum.values()]
    [0.035, 0.035, 0.035]
    """
    radius = check_scalar(radius, "radius", positive=True)
    limit = check_scalar(limit, "limit", positive=True)
    depth = check_scalar(depth, "depth", positive=True)
    if depth >= limit:
        raise ValueError(f"depth ({depth} m) must be below the limit ({limit} m)")
    arm = panda_arm()
    q0 = np.array(PANDA_READY)
    tool = ToolTask(arm, reference=arm.tool_pose(q0)[:3, :3], position_only=True)
    free = TaskMechanism(tool, [JointLimitMargin(arm, "j1", "upper", limit=10.0)])
    run = simulate_multitask(MultiTaskScenario(free, _panda_circle(arm, q0), q0, -1e3,
                                               model1=("tool", *_PANDA_HELD)), "abrupt")
    t, Q = run.t, run.arm_q
    W = np.array([_forearm_middle(arm, x) for x in Q])
    Wd = np.gradient(W, t, axis=0)
    eye, eps = np.eye(arm.n), 1e-6
    centres, refs, aligns, mins = [], [], [], {}
    for name, ts, swap, side in (("sphere1", 0.3, "j3", 1.0), ("sphere2", 0.7, "j6", -1.0)):
        k = int(round(ts / run.scenario.dt))
        q = Q[k]
        Jp = np.column_stack([(arm.tool_pose(q + eps * e)[:3, 3]
                               - arm.tool_pose(q - eps * e)[:3, 3]) / (2 * eps) for e in eye])
        held = [eye[[arm.joints.index(j)]] for j in _PANDA_HELD if j != swap]
        n = np.linalg.svd(np.vstack([Jp, *held]))[2][-1]   # the motion the freed joint gives
        m = (_forearm_middle(arm, q + eps * n) - _forearm_middle(arm, q - eps * n)) / (2 * eps)
        u = arm.point(q, "wrist") - arm.point(q, "elbow")
        B = np.linalg.qr(np.column_stack([u, Wd[k]]))[0]
        d = m - B @ (B.T @ m)
        aligns.append(float(np.linalg.norm(d) / np.linalg.norm(m)))
        c = W[k] + side * (radius + limit - depth) * d / np.linalg.norm(d)
        centres.append(c)
        refs.append(q.copy())
        task = LinkClearanceTask(arm, ("elbow", "wrist"), c, radius, q_ref=q)
        mins[name] = min(task.measure(x) for x in Q)
    low = float(Q[:, 0].min()) - limit + depth
    mins["j1_lower"] = float(Q[:, 0].min()) - low
    return PandaMultiLayout(tuple(centres), radius, limit, low, (0.3, 0.7), tuple(refs),
                            tuple(aligns), mins)


def panda_multitask_example(dt: float = 0.001, duration: float = 1.0, t_in: float = 0.1,
                            t_out: float = 0.05, trigger: str = "anticipate",
                            output_end: str = "matched") -> MultiTaskScenario:
    """Three secondary tasks at once on the Panda: its forearm clear of two spheres, ``j1``
    clear of its lower limit.

    The flange follows :func:`~p3rlib.arms.examples.panda_example`'s circle with its
    position imposed (``ToolTask(position_only=True)``, four degrees of redundancy);
    model 1 holds ``j3, j5, j6, j7``. The tasks ``sphere1`` and ``sphere2``
    (:class:`~p3rlib.arms.tasks.LinkClearanceTask` of the forearm, elbow to wrist)
    replace ``j3`` and ``j6`` while imposed, ``j1_lower`` (a
    :class:`~p3rlib.arms.tasks.JointLimitMargin`) replaces ``j5``; the layout is
    :func:`panda_multitask_layout`'s. The anticipating trigger (the default here)
    starts each input quintic early enough that it does not dip below its limit.

    Examples
    --------
    >>> sc = panda_multitask_example()
    >>> sc.tasks, sc.swaps["j1_lower"], sc.n_steps
    (('sphere1', 'sphere2', 'j1_lower'), 'j5', 1001)
    >>> r = simulate_multitask(sc, "smooth")
    >>> [name for _, name in r.task_events("j1_lower")][1:4]
    ['input_transition', 'avoid_collision', 'output_transition']
    """
    lay = panda_multitask_layout()
    arm = panda_arm()
    q0 = np.array(PANDA_READY)
    spheres = [LinkClearanceTask(arm, ("elbow", "wrist"), c, lay.radius, q_ref=q, name=name)
               for name, c, q in zip(("sphere1", "sphere2"), lay.centres, lay.q_refs,
                                     strict=True)]
    margin = JointLimitMargin(arm, "j1", "lower", limit=lay.j1_lower)
    tool = ToolTask(arm, reference=arm.tool_pose(q0)[:3, :3], position_only=True)
    mech = TaskMechanism(tool, [*spheres, margin])
    return MultiTaskScenario(mech, _panda_circle(arm, q0), q0, lay.limit, dt=dt,
                             duration=duration, model1=("tool", *_PANDA_HELD),
                             swaps={"sphere1": "j3", "sphere2": "j6", "j1_lower": "j5"},
                             t_in=t_in, t_out=t_out, trigger=trigger, output_end=output_end)
