"""Several secondary tasks on any spatial arm's circle: the multi-task :func:`circle_scenario`.

:func:`circle_multitask_scenario` is :func:`~p3rlib.arms.scenarios.circle_scenario`
with several secondary tasks at once (clearances to several obstacles, margins to
joint limits), each switching on its own (:class:`~p3rlib.arms.multitask.MultiTaskScenario`,
run by :func:`~p3rlib.arms.multitask.simulate_multitask`). The tool holds its whole
pose while the arm has a degree of redundancy per task over it; else its position
alone (``ToolTask(position_only=True)``), which leaves three more; with too little
redundancy even for that, a ``ValueError`` says how many tasks the arm can hold.
``python -m p3rlib simulate`` runs this when an arm scenario file or the options give
more than one task (:mod:`p3rlib.arms.scenario_files`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from ..kinematics.polynomials import check_transition
from ..kinematics.screws import check_scalar, check_vector, describe_value
from .arm import Arm
from .examples import CirclePath
from .multitask import MultiTaskScenario
from .scenarios import PLANES
from .tasks import TaskMechanism, ToolTask

__all__ = ["circle_multitask_scenario", "task_capacity"]


def task_capacity(arm: Arm) -> tuple[int, int]:
    """``(over the pose, over the position)``: how many secondary tasks ``arm`` can hold at
    once with its tool's whole pose imposed, and with its position alone (its joints less
    6 or 3; planar arms 3 or 2).

    Examples
    --------
    >>> from p3rlib.arms import panda_arm
    >>> task_capacity(panda_arm())
    (1, 4)
    """
    pose, position = (3, 2) if arm.planar else (6, 3)
    return max(arm.n - pose, 0), max(arm.n - position, 0)


def circle_multitask_scenario(arm: Arm, q0, tasks: Sequence, limits: Mapping, *,
                              centre=None, radius: float = 0.1, plane: str = "yz",
                              period: float = 1.0, duration: float = 1.0, dt: float = 0.001,
                              t_in: float = 0.1, t_out: float = 0.05, trigger: str = "limit",
                              output_end: str = "matched") -> MultiTaskScenario:
    """The tool of ``arm`` on :func:`~p3rlib.arms.scenarios.circle_scenario`'s circle, several
    secondary tasks held at once.

    Parameters
    ----------
    arm : Arm
        A spatial arm.
    q0 : array_like or None
        The start (default: the middle of every joint's limits).
    tasks : sequence
        The secondary tasks (:class:`~p3rlib.arms.tasks.ClearanceTask` and its link and
        capsule forms, :class:`~p3rlib.arms.tasks.JointLimitMargin`), each its own
        ``name``.
    limits : mapping
        ``{task name: limit}`` (m for a clearance, the joint's unit for a margin).
    centre, radius, plane, period, duration, dt, t_in, t_out, trigger, output_end
        As :func:`~p3rlib.arms.scenarios.circle_scenario`.

    Returns
    -------
    MultiTaskScenario
        Its tool task holds the whole pose if the arm has ``len(tasks)`` degrees of
        redundancy over it, else the position alone (the orientation then drifts).

    Raises
    ------
    ValueError
        A bad value, naming it; more tasks than the arm can hold even over its tool's
        position (:func:`task_capacity`: the message gives both counts); whatever
        :class:`~p3rlib.arms.multitask.MultiTaskScenario` refuses.

    Examples
    --------
    >>> from p3rlib.arms import PANDA_READY, panda_arm
    >>> from p3rlib.arms.tasks import ClearanceTask, JointLimitMargin
    >>> arm = panda_arm()
    >>> tasks = [ClearanceTask(arm, "elbow", [0.3, 0.3, 0.6], 0.05, name="clearance1"),
    ...          JointLimitMargin(arm, "j1", "lower")]
    >>> sc = circle_multitask_scenario(arm, PANDA_READY, tasks,
    ...                                {"clearance1": 0.05, "j1_lower": 0.1}, duration=0.01)
    >>> sc.tasks, sc.mechanism.main.position_only, sc.redundancy
    (('clearance1', 'j1_lower'), True, 4)
    >>> circle_multitask_scenario(arm, PANDA_READY, tasks * 3, {}, duration=0.01)
    Traceback (most recent call last):
    ...
    ValueError: arm 'panda' can hold at most 4 secondary tasks at once (its 7 joints less \
the 3 of its tool's position), but 6 are given
    """
    if not isinstance(arm, Arm) or arm.planar:
        raise ValueError(f"arm must be a spatial Arm, got "
                         f"{'a planar arm' if isinstance(arm, Arm) else type(arm).__name__}")
    tasks = list(tasks)
    if not tasks:
        raise ValueError("tasks must hold at least one secondary task")
    pose, position = task_capacity(arm)
    if len(tasks) > position:
        raise ValueError(f"arm {arm.name!r} can hold at most {position} secondary task"
                         f"{'s' if position != 1 else ''} at once (its {arm.n} joints less "
                         f"the 3 of its tool's position), but {len(tasks)} are given")
    q0 = arm.home_configuration() if q0 is None else arm.check_q(q0)
    if plane not in PLANES:
        raise ValueError(f"plane must be one of {', '.join(PLANES)}, got {describe_value(plane)}")
    radius = check_scalar(radius, "radius", positive=True, expected="a positive length in m")
    period = check_scalar(period, "period", positive=True, expected="a positive time in s")
    t_in, t_out = check_transition(t_in, "t_in"), check_transition(t_out, "t_out")
    u, v = (np.array(d) for d in PLANES[plane])
    T0 = arm.tool_pose(q0)
    centre = T0[:3, 3] - radius * u if centre is None else check_vector(centre, "centre", 3)
    path = CirclePath(centre, radius, u, v, 2 * math.pi / period, T0[:3, :3])
    tool = ToolTask(arm, reference=T0[:3, :3], position_only=len(tasks) > pose)
    return MultiTaskScenario(TaskMechanism(tool, tasks), path, q0, dict(limits), dt=dt,
                             duration=duration, t_in=t_in, t_out=t_out, trigger=trigger,
                             output_end=output_end)
