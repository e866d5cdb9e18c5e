"""An experiment for any spatial arm: its tool on a circle, one point kept clear of a sphere.

:func:`circle_scenario` is the Panda example of :mod:`p3rlib.arms.examples` for an arm
a user brings (a URDF read by :func:`~p3rlib.arms.urdf.arm_from_urdf`, a DH table, or
home screws): the tool follows a :class:`~p3rlib.arms.examples.CirclePath` with its
start orientation held, and the secondary task is the clearance of a named point of
the arm from a sphere (:class:`~p3rlib.arms.tasks.ClearanceTask`) or, without a
sphere, the margin of the joint nearest its limit
(:class:`~p3rlib.arms.tasks.JointLimitMargin`). The models are the best-conditioned at
the start (:class:`~p3rlib.arms.loop.ArmScenario`'s default), and the run is
:func:`~p3rlib.arms.loop.simulate_arm`'s. ``python -m p3rlib simulate --robot
PATH.urdf`` is this function.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..kinematics.polynomials import check_transition
from ..kinematics.screws import check_scalar, check_vector, describe_value
from .arm import Arm
from .examples import PANDA_READY, CirclePath
from .loop import ArmScenario
from .tasks import ClearanceTask, JointLimitMargin, TaskMechanism, ToolTask

__all__ = ["PLANES", "READY", "circle_scenario", "nearest_limit"]

#: The circle's plane: its directions ``u`` (where the tool starts) and ``v``.
PLANES: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "xy": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    "yz": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    "zx": ((0.0, 0.0, 1.0), (1.0, 0.0, 0.0)),
}


#: A start configuration and circle plane for the catalogue's arms (``panda`` the DH Panda
#: and the URDF one, :func:`~p3rlib.arms.urdf.urdf_arm`'s ``tiago`` and ``baxter_left``).
#: The Panda's is Franka's "ready" pose (:data:`~p3rlib.arms.examples.PANDA_READY`);
#: TIAGo's (torso lift 0.15 m, the arm folded beside the torso) and Baxter's (the arm
#: bent in front) were chosen here, by hand, as regular poses from which a 0.1 m circle
#: in that plane runs through with the tool's orientation held; they are not taken from
#: the makers' documents.
READY: dict[str, tuple[tuple[float, ...], str]] = {
    "panda": (PANDA_READY, "yz"),
    "tiago": ((0.15, 0.20, -1.34, -0.20, 1.94, -1.57, 1.37, 0.0), "zx"),
    "baxter_left": ((0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0), "yz"),
}


def nearest_limit(arm: Arm, q, limit: float = 0.0) -> tuple[str, str]:
    """``(joint, side)``: the joint limit that the arm's self-motion reaches first from ``q``.

    The self-motion (the tool still) moves joint ``j`` at the rate ``|n_j|`` per unit
    of its parameter, ``n`` the rows of an orthonormal basis of the null space of the
    space Jacobian (``|n_j|`` the norm of row ``j``); joint ``j`` reaches its limit after
    ``(margin_j - limit) / |n_j|`` (a margin already within ``limit`` is not a
    candidate). A joint that the self-motion does not move (``|n_j| < 1e-6``,
    the Panda's elbow ``j4``) is skipped: holding its margin cannot use the redundancy.

    Raises
    ------
    ValueError
        If the arm has no redundancy at ``q``, or no joint that the self-motion moves
        has a finite limit.

    Examples
    --------
    >>> from p3rlib.arms import PANDA_READY, panda_arm
    >>> nearest_limit(panda_arm(), PANDA_READY)
    ('j1', 'lower')
    """
    q = arm.check_q(q)
    J = arm.space_jacobian(q)
    _, s, vt = np.linalg.svd(J)
    rank = int(np.sum(s > 1e-9 * max(1.0, s[0])))
    if rank >= arm.n:
        raise ValueError(f"arm {arm.name!r} has no self-motion at this configuration: give an "
                         f"obstacle")
    move = np.linalg.norm(vt[rank:], axis=0)
    lim = np.full((arm.n, 2), math.inf) if arm.limits is None else arm.limits
    margins = np.stack([q - lim[:, 0], lim[:, 1] - q], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = np.where((move[:, None] >= 1e-6) & np.isfinite(margins) & (margins > limit),
                         (margins - limit) / move[:, None], math.inf)
    if not np.isfinite(reach).any():
        raise ValueError(f"no joint of arm {arm.name!r} that the self-motion moves has a "
                         f"finite limit farther than {limit:g} to keep a margin to: give an "
                         f"obstacle")
    k = int(np.argmin(reach))
    return arm.joints[k // 2], ("lower", "upper")[k % 2]


def circle_scenario(arm: Arm, q0=None, *, centre=None, radius: float = 0.1,
                    plane: str = "yz", period: float = 1.0, duration: float = 1.0,
                    dt: float = 0.001,
                    obstacles: Sequence = (), point: str | None = None, limit: float = 0.1,
                    t_in: float = 0.1, t_out: float = 0.05, trigger: str = "limit",
                    output_end: str = "matched", secondary=None) -> ArmScenario:
    """The tool of ``arm`` on a circle, one loop per ``period``, a point kept clear of a sphere.

    Parameters
    ----------
    arm : Arm
        A spatial arm with at least one joint more than its tool pose needs (7 for a
        6-dof pose).
    q0 : array_like, optional
        The start configuration (default: :meth:`~p3rlib.arms.arm.Arm.home_configuration`,
        the middle of every joint's limits).
    centre : array_like, shape (3,), optional
        The circle's centre in the arm's frame (m). Default: the circle passes through
        the tool's start position, ``centre = p0 - radius u``.
    radius : float
        m.
    plane : {"xy", "yz", "zx"}
        The plane of the circle (:data:`PLANES`); the tool starts at ``centre +
        radius u`` and turns towards ``v``.
    period : float
        The time of one loop (s): the tool's speed is ``2 pi radius / period``.
    duration, dt : float
        The run's time and time step (s).
    obstacles : sequence of (centre, radius)
        Spheres (m): at most one (one secondary task; several at once are
        :func:`~p3rlib.arms.multitask_scenarios.circle_multitask_scenario`'s).
    point : str, optional
        The named point kept clear (default ``"elbow"``); with no obstacle it is not
        used.
    limit : float
        The clearance limit (m); with no obstacle, the margin to the nearest joint
        limit that the self-motion reaches first (:func:`nearest_limit`), in rad
        or m.
    t_in, t_out, trigger, output_end
        As :class:`~p3rlib.arms.loop.ArmScenario`.
    secondary : callable, optional
        ``secondary(arm, q0)``: the secondary task, in place of the one ``obstacles``
        and ``point`` make (for a link or a capsule obstacle,
        :func:`p3rlib.arms.scenario_files.clearance_task`); ``obstacles`` must then
        be empty.

    Returns
    -------
    ArmScenario

    Raises
    ------
    ValueError
        A bad value, naming it; more than one obstacle; an unknown point; a start
        that cannot be closed on the circle or is already inside the limit; models
        that are singular at the start.

    Examples
    --------
    >>> from p3rlib.arms import PANDA_READY, panda_arm
    >>> sc = circle_scenario(panda_arm(), PANDA_READY, obstacles=[([0.4, 0.3, 0.5], 0.1)],
    ...                      duration=0.01)
    >>> sc.task, sc.model2[-1], sc.n_steps
    ('clearance', 'clearance_pr', 11)
    >>> circle_scenario(panda_arm(), PANDA_READY, plane="xz")
    Traceback (most recent call last):
    ...
    ValueError: plane must be one of xy, yz, zx, got 'xz'
    """
    if not isinstance(arm, Arm) or arm.planar:
        raise ValueError(f"arm must be a spatial Arm, got "
                         f"{'a planar arm' if isinstance(arm, Arm) else type(arm).__name__}")
    q0 = arm.home_configuration() if q0 is None else arm.check_q(q0)
    if plane not in PLANES:
        raise ValueError(f"plane must be one of {', '.join(PLANES)}, got {describe_value(plane)}")
    radius = check_scalar(radius, "radius", positive=True, expected="a positive length in m")
    period = check_scalar(period, "period", positive=True, expected="a positive time in s")
    duration = check_scalar(duration, "duration", positive=True,
                            expected="a positive time in s")
    dt = check_scalar(dt, "dt", positive=True, expected="a positive time step in s")
    limit = check_scalar(limit, "limit")
    t_in, t_out = check_transition(t_in, "t_in"), check_transition(t_out, "t_out")
    u, v = (np.array(d) for d in PLANES[plane])
    T0 = arm.tool_pose(q0)
    centre = T0[:3, 3] - radius * u if centre is None else check_vector(centre, "centre", 3)
    path = CirclePath(centre, radius, u, v, 2 * math.pi / period, T0[:3, :3])
    obstacles = list(obstacles)
    if len(obstacles) > 1:
        raise ValueError(f"{len(obstacles)} obstacles given, but the loop holds one secondary "
                         f"task at a time: give one")
    if secondary is not None:
        if obstacles:
            raise ValueError("give obstacles or secondary, not both")
        if not callable(secondary):
            raise ValueError(f"secondary must be a function secondary(arm, q0) that returns "
                             f"the task, got {describe_value(secondary)}")
        task = secondary(arm, q0)
    elif obstacles:
        ob = obstacles[0]
        if not (isinstance(ob, (tuple, list)) and len(ob) == 2):
            raise ValueError(f"an obstacle must be (centre, radius), got {describe_value(ob)}")
        point = "elbow" if point is None else point
        task = ClearanceTask(arm, point, ob[0], ob[1], q_ref=q0)
    else:
        joint, side = nearest_limit(arm, q0, limit)
        task = JointLimitMargin(arm, joint, side)
    # the 3P3R chain anchored at the start orientation: its chart's singularity a quarter
    # turn away, whichever way the tool points
    mech = TaskMechanism(ToolTask(arm, reference=T0[:3, :3]), [task])
    return ArmScenario(mech, path, q0, limit, dt=dt, duration=duration, joint_rates=0.0,
                       t_in=t_in, t_out=t_out, trigger=trigger, output_end=output_end)
