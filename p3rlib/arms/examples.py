"""Worked instances of the generic loop: the paper's P3R, and the Franka Emika Panda.

* :func:`p3r_scenario`: the P3R experiment of Sec. 6-7 (Eq. 9-12) as an
  :class:`~p3rlib.arms.loop.ArmScenario`: :func:`~p3rlib.arms.catalog.p3r_arm`
  closed by the PPR chain to the tool and the RPR chain from the obstacle to the
  elbow, model 1 imposing the carriage ``A`` at ``v_A`` (Eq. 10), model 2 the
  clearance ``pr`` (Eq. 11), the joint vector in the order of Eq. (9).
* :func:`panda_example`: the same method in space. The Panda's flange follows a
  circle (:class:`CirclePath`) in front of the robot with its orientation held, the
  3P3R chain imposing the pose (Sec. 3.3); model 1 also holds joint ``j3`` still,
  model 2 holds instead the clearance of the elbow from a sphere, measured by the
  distance chain of :class:`~p3rlib.arms.tasks.ClearanceTask`. The sphere is placed
  by computation (:func:`panda_layout`), not typed in. With ``watch="forearm"`` the
  whole forearm (the segment from the elbow to the wrist, DH origins 4 to 5) is kept
  clear instead, by :class:`~p3rlib.arms.tasks.LinkClearanceTask`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..kinematics.polynomials import check_transition
from ..kinematics.screws import check_scalar, check_vector, describe_value, wrap_angle
from .arm import rigid_pose
from .catalog import p3r_arm, panda_arm
from .loop import ArmScenario, simulate_arm
from .tasks import ClearanceTask, JointLimitMargin, LinkClearanceTask, TaskMechanism, ToolTask

__all__ = ["P3R_JOINTS", "p3r_mechanism", "p3r_start", "p3r_scenario", "CirclePath",
           "PANDA_READY", "PandaLayout", "panda_layout", "panda_example"]

#: The P3R's joint vector in the order of Eq. (9): robot, collision chain, trajectory chain.
P3R_JOINTS: tuple[str, ...] = ("A", "B", "C", "D", "rz1", "pr", "rz2", "rz", "px", "py")


def p3r_mechanism(links=(2.0, 2.0, 1.0), obstacle_center=(2.1, 3.5),
                  obstacle_radius: float = 0.8) -> TaskMechanism:
    """The P3R closed by its two virtual chains (Fig. 2) as a :class:`TaskMechanism`.

    Circuit ``tool``: the arm against the PPR chain ``px, py, rz``; circuit
    ``clearance``: joints ``A, B`` to the elbow against the RPR chain ``rz1, pr,
    rz2`` from the obstacle's centre, offset by its radius. Joint order
    :data:`P3R_JOINTS`, so ``N(q)`` is the 6 x 10 matrix of Eq. (9).

    Examples
    --------
    >>> mech = p3r_mechanism()
    >>> mech.joint_names == P3R_JOINTS, mech.network_matrix(np.zeros(10)).shape
    (True, (6, 10))
    """
    arm = p3r_arm(links)
    return TaskMechanism(ToolTask(arm), [ClearanceTask(arm, "elbow", obstacle_center,
                                                       obstacle_radius,
                                                       names=("rz1", "pr", "rz2"))],
                         joint_order=P3R_JOINTS)


def p3r_start(links, pose, q_A: float, elbow: str = "up") -> np.ndarray:
    """The P3R's joints ``q_A, q_B, q_C, q_D`` with the carriage at ``q_A`` and the tool on
    ``pose = (x, y, phi)``, in closed form (the 2R inverse kinematics of the wrist).

    ``elbow="up"`` takes the solution whose elbow is higher, as
    :func:`p3rlib.p3r.simulation.initial_configuration` does.

    Raises
    ------
    ValueError
        If the pose is out of reach with the carriage at ``q_A``.

    Examples
    --------
    >>> q = p3r_start((2.0, 2.0, 1.0), (4.5, 0.9, np.pi / 3), 2.44)
    >>> arm = p3r_arm()
    >>> T = arm.tool_pose(q)
    >>> np.round([T[0, 2], T[1, 2], q[1:].sum()], 12).tolist()
    [4.5, 0.9, 1.047197551197]
    """
    L1, L2, L3 = (float(x) for x in links)
    x, y, phi = (float(v) for v in pose)
    wx, wy = x - L3 * math.cos(phi) - q_A, y - L3 * math.sin(phi)
    cos_c = (wx * wx + wy * wy - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    if not -1.0 <= cos_c <= 1.0:
        raise ValueError(f"tool pose {[x, y, phi]} is out of reach with the carriage at "
                         f"q_A = {q_A} m")
    if elbow not in ("up", "down"):
        raise ValueError(f"elbow must be 'up' or 'down', got {elbow!r}")
    best = None
    for sign in (1.0, -1.0):
        qC = sign * math.acos(cos_c)
        qB = math.atan2(wy, wx) - math.atan2(L2 * math.sin(qC), L1 + L2 * math.cos(qC))
        h = L1 * math.sin(qB)
        if best is None or (h > best[0]) == (elbow == "up"):
            best = (h, qB, qC)
    _, qB, qC = best
    return np.array([q_A, wrap_angle(qB), wrap_angle(qC), wrap_angle(phi - qB - qC)])


@dataclass(frozen=True)
class _TrajectoryPath:
    """A P3R trajectory (``pose(t)``, ``velocity(t)``, vectorised) as a planar path."""

    trajectory: object

    def __call__(self, t):
        return self.trajectory.pose(t), self.trajectory.velocity(t)

    def samples(self, t):
        return self.trajectory.pose(t).T, self.trajectory.velocity(t).T


def p3r_scenario(scenario, q_start=None) -> ArmScenario:
    """The P3R experiment of a :class:`p3rlib.p3r.scenario.Scenario` as an :class:`ArmScenario`.

    Parameters
    ----------
    scenario : p3rlib.p3r.Scenario
        Read by attribute (``links``, ``obstacle_center``, ``obstacle_radius``,
        ``clearance_limit``, ``trajectory``, ``dt``, ``duration``, ``q_A0``, ``v_A``,
        ``elbow``, ``t_in``, ``t_out``, ``trigger``, ``output_end``,
        ``differentiation``): ``p3rlib.arms`` sits below ``p3rlib.p3r`` and does not
        import it.
    q_start : array_like, shape (4,), optional
        ``q_A, q_B, q_C, q_D`` at t = 0. Default: :func:`p3r_start` with the carriage
        at ``q_A0`` on the trajectory's start pose, the scenario's elbow solution
        (the start of :func:`p3rlib.p3r.simulation.initial_configuration`).

    Returns
    -------
    ArmScenario
        Model 1 ``tool + A`` with ``A`` at ``v_A`` (Eq. 10), model 2 ``tool + pr``
        (Eq. 11).

    Examples
    --------
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario())
    >>> sc.model1, sc.model2
    (('px', 'py', 'rz', 'A'), ('px', 'py', 'rz', 'pr'))
    >>> sc.coordinate.index, sc.clearance_limit
    (5, 0.8)
    """
    sc = scenario
    tr = sc.trajectory
    if q_start is None:
        q_start = p3r_start(sc.links, tr.pose(0.0), sc.q_A0, sc.elbow)

    path = _TrajectoryPath(tr)
    mech = p3r_mechanism(sc.links, sc.obstacle_center, sc.obstacle_radius)
    return ArmScenario(mech, path, q_start, sc.clearance_limit, dt=sc.dt, duration=sc.duration,
                       model1=("tool", "A"), model2=("tool", "pr"), joint_rates=sc.v_A,
                       t_in=sc.t_in, t_out=sc.t_out, trigger=sc.trigger,
                       output_end=sc.output_end, differentiation=sc.differentiation)


# -- a spatial path and the Panda example ---------------------------------------------

@dataclass(frozen=True, eq=False)
class CirclePath:
    """A tool path in space: a circle, the orientation held or turning about its normal.

    ``p(t) = centre + radius (cos th u + sin th v)`` with ``th = phase + rate t``, and
    ``R(t) = Rot(n, spin t) R0`` with ``n = u x v``. Calling it gives what
    :class:`~p3rlib.arms.loop.ArmScenario` asks of a path: the 4x4 pose and the
    velocity ``(omega, p_dot)``, ``omega = spin n``.

    Parameters
    ----------
    centre : array_like, shape (3,)
        m.
    radius : float
        m, > 0.
    u, v : array_like, shape (3,)
        Orthonormal directions of the circle's plane.
    rate : float
        rad/s (``2 pi`` is one loop per second).
    rotation : array_like, shape (3, 3)
        ``R0``, the tool orientation at ``t = 0``.
    phase, spin : float
        Start angle on the circle (rad) and the orientation's turning rate (rad/s).

    Examples
    --------
    >>> c = CirclePath([0.3, 0.0, 0.5], 0.1, [0, 1, 0], [0, 0, 1], np.pi, np.eye(3))
    >>> T, vel = c(0.5)                       # a quarter loop: at the top, moving along -y
    >>> np.round(T[:3, 3], 12) + 0.0
    array([0.3, 0. , 0.6])
    >>> np.round(vel[3:], 6) + 0.0
    array([ 0.      , -0.314159,  0.      ])
    """

    centre: np.ndarray
    radius: float
    u: np.ndarray
    v: np.ndarray
    rate: float
    rotation: np.ndarray
    phase: float = 0.0
    spin: float = 0.0

    def __post_init__(self):
        put = object.__setattr__
        put(self, "centre", check_vector(self.centre, "centre", 3))
        put(self, "radius", check_scalar(self.radius, "radius", positive=True,
                                         expected="a positive length in m"))
        u, v = check_vector(self.u, "u", 3), check_vector(self.v, "v", 3)
        if abs(np.linalg.norm(u) - 1) > 1e-9 or abs(np.linalg.norm(v) - 1) > 1e-9 \
                or abs(u @ v) > 1e-9:
            raise ValueError(f"u and v must be orthonormal, got {u.tolist()} and {v.tolist()}")
        put(self, "u", u)
        put(self, "v", v)
        R = np.eye(4)
        R[:3, :3] = check_vector(np.asarray(self.rotation, dtype=float).reshape(-1),
                                 "rotation", 9).reshape(3, 3)
        put(self, "rotation", rigid_pose(R, "rotation", 4)[:3, :3].copy())
        for name in ("rate", "phase", "spin"):
            put(self, name, check_scalar(getattr(self, name), name))

    @property
    def normal(self) -> np.ndarray:
        """The plane's normal ``u x v``."""
        return np.cross(self.u, self.v)

    def __call__(self, t: float):
        """``(T, (omega, p_dot))`` at the time ``t`` (s)."""
        th = self.phase + self.rate * t
        c, s = math.cos(th), math.sin(th)
        T = np.eye(4)
        T[:3, 3] = self.centre + self.radius * (c * self.u + s * self.v)
        n = self.normal
        a = self.spin * t
        K = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
        T[:3, :3] = (np.eye(3) + math.sin(a) * K + (1 - math.cos(a)) * (K @ K)) @ self.rotation
        pd = self.radius * self.rate * (-s * self.u + c * self.v)
        return T, np.concatenate([self.spin * n, pd])

    def samples(self, t):
        """Poses (n, 4, 4) and velocities (n, 6) at the times ``t``: ``self(t)`` for each.

        Examples
        --------
        >>> c = CirclePath([0.3, 0.0, 0.5], 0.1, [0, 1, 0], [0, 0, 1], np.pi, np.eye(3),
        ...                spin=0.5)
        >>> T, vel = c.samples([0.0, 0.5])
        >>> bool(np.allclose(T[1], c(0.5)[0]) and np.allclose(vel[1], c(0.5)[1]))
        True
        """
        t = np.asarray(t, dtype=float).reshape(-1)
        th = self.phase + self.rate * t
        c, s = np.cos(th)[:, None], np.sin(th)[:, None]
        n = self.normal
        a = self.spin * t
        K = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
        rot = (np.eye(3) + np.sin(a)[:, None, None] * K
               + (1 - np.cos(a))[:, None, None] * (K @ K)) @ self.rotation
        T = np.zeros((t.size, 4, 4))
        T[:, :3, :3] = rot
        T[:, :3, 3] = self.centre + self.radius * (c * self.u + s * self.v)
        T[:, 3, 3] = 1.0
        vel = np.empty((t.size, 6))
        vel[:, :3] = self.spin * n
        vel[:, 3:] = self.radius * self.rate * (-s * self.u + c * self.v)
        return T, vel


#: The Panda's links :func:`panda_example` can watch: their two ends (named points).
_PANDA_LINKS = {"forearm": ("elbow", "wrist")}

#: The Panda's "ready" configuration of Franka's examples (rad): elbow up, flange down.
PANDA_READY: tuple[float, ...] = (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2,
                                  math.pi / 4)


@dataclass(frozen=True)
class PandaLayout:
    """Where :func:`panda_layout` put the sphere, and why.

    Attributes
    ----------
    centre : numpy.ndarray, shape (3,)
        The sphere's centre (m).
    radius, limit : float
        The sphere's radius and the clearance limit (m).
    t_closest : float
        The time of model 1's run the sphere was placed at (s).
    q_closest : numpy.ndarray, shape (7,)
        Model 1's configuration then: the distance chain's reference (its angles are
        zero there).
    alignment : float
        ``|m . d| / |m|``: how much of the elbow's self-motion ``m`` (tool still) is
        along the line ``d`` to the centre, the conditioning of model 2 (1 is best).
    below : (float, float)
        When model 1's clearance is below the limit (s).

    Examples
    --------
    >>> lay = panda_layout()
    >>> lay.radius, lay.limit, lay.t_closest
    (0.1, 0.1, 0.5)
    """

    centre: np.ndarray
    radius: float
    limit: float
    t_closest: float
    q_closest: np.ndarray
    alignment: float
    below: tuple[float, float]


def _panda_path(arm, q0, radius: float, rate: float) -> CirclePath:
    """A circle in the y-z plane through the tool's position at ``q0``, orientation held."""
    T0 = arm.tool_pose(q0)
    u, v = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    return CirclePath(T0[:3, 3] - radius * u, radius, u, v, rate, T0[:3, :3])


def _elbow_self_motion(arm, q) -> np.ndarray:
    """The elbow's velocity when the arm moves along its self-motion (tool still)."""
    n = np.linalg.svd(arm.space_jacobian(q))[2][-1]
    eps = 1e-6
    return (arm.point(q + eps * n, "elbow") - arm.point(q - eps * n, "elbow")) / (2 * eps)


@lru_cache(maxsize=4)
def panda_layout(radius: float = 0.1, limit: float = 0.1, depth: float = 0.02,
                 t_in: float = 0.1, t_out: float = 0.05) -> PandaLayout:
    """Place a sphere so that the Panda's elbow reaches the clearance limit and leaves it.

    The search, all computed:

    1. model 1 alone (``j3`` held, the flange on its circle, nothing switching) gives
       the elbow's path ``e(t)``;
    2. at each candidate time ``t*`` (every 50 ms from 0.2 s to 0.8 s), and on either
       side, the centre goes on the line ``d`` perpendicular to the elbow's velocity,
       the part of the self-motion direction ``m`` perpendicular to it, at the
       distance ``radius + limit - depth`` from ``e(t*)``: model 1's clearance then
       has a minimum ``limit - depth`` near ``t*``;
    3. a candidate is kept when that clearance starts and ends more than 5 mm
       outside the limit and is below it in one interval; the kept ones are tried in
       the order of their alignment ``|m . d| / |m|`` (the better model 2 can hold
       the clearance), and the first whose smooth run visits the four conditions in
       order (monitoring, input transition, avoid collision, output transition,
       monitoring) is taken.

    Parameters
    ----------
    radius, limit : float
        The sphere's radius and the clearance limit (m).
    depth : float
        How far model 1 alone would go inside the limit (m).
    t_in, t_out : float
        The transitions of the check run (s).

    Returns
    -------
    PandaLayout

    Raises
    ------
    ValueError
        If no candidate passes.

    Examples
    --------
    >>> lay = panda_layout()
    >>> round(lay.alignment, 3), lay.below[0] < lay.t_closest < lay.below[1]
    (1.0, True)
    """
    radius = check_scalar(radius, "radius", positive=True)
    limit = check_scalar(limit, "limit", positive=True)
    depth = check_scalar(depth, "depth", positive=True)
    if depth >= limit:
        raise ValueError(f"depth ({depth} m) must be below the limit ({limit} m): the elbow "
                         f"would reach the sphere")
    arm = panda_arm()
    q0 = np.array(PANDA_READY)
    path = _panda_path(arm, q0, 0.1, 2 * math.pi)
    # 1. model 1 alone: a margin on j1 whose limit is never reached
    free = TaskMechanism(ToolTask(arm), [JointLimitMargin(arm, "j1", "upper")])
    run = simulate_arm(ArmScenario(free, path, q0, -1e3, model1=("tool", "j3")), "abrupt",
                       limits=None)
    t, Q = run.t, run.arm_q
    E = np.array([arm.point(x, "elbow") for x in Q])
    Ed = np.gradient(E, t, axis=0)
    dist = radius + limit - depth
    found = []
    for ts in np.round(np.arange(0.2, 0.8 + 1e-9, 0.05), 3):
        k = int(np.argmin(np.abs(t - ts)))
        m, ed = _elbow_self_motion(arm, Q[k]), Ed[k]
        d = m - (m @ ed) / (ed @ ed) * ed
        d /= np.linalg.norm(d)
        align = float(abs(m @ d) / np.linalg.norm(m))
        for side in (1.0, -1.0):
            c = E[k] + side * dist * d
            f = np.linalg.norm(E - c, axis=1) - radius
            below = np.flatnonzero(f <= limit)
            if (below.size and f[0] > limit + 0.005 and f[-1] > limit + 0.005
                    and below[-1] - below[0] + 1 == below.size):
                found.append((align, float(ts), k, c, (float(t[below[0]]), float(t[below[-1]]))))
    found.sort(key=lambda x: -x[0])
    want = ["monitoring", "input_transition", "avoid_collision", "output_transition",
            "monitoring"]
    for align, ts, k, c, below in found:
        lay = PandaLayout(c, radius, limit, ts, Q[k].copy(), align, below)
        try:
            r = simulate_arm(_panda_scenario(lay, 0.001, t_in, t_out, "limit", "matched"),
                             "smooth", limits=None)
        except ValueError:
            continue
        if [name for _, name in r.events()] == want:
            return lay
    raise ValueError(f"no sphere position passed the search ({len(found)} candidates)")


def _panda_scenario(lay: PandaLayout, dt, t_in, t_out, trigger, output_end,
                    watch: str = "elbow", link_radius: float = 0.0) -> ArmScenario:
    arm = panda_arm()
    q0 = np.array(PANDA_READY)
    if watch == "elbow":
        task = ClearanceTask(arm, "elbow", lay.centre, lay.radius, q_ref=lay.q_closest)
    else:
        task = LinkClearanceTask(arm, _PANDA_LINKS[watch], lay.centre, lay.radius,
                                 link_radius, q_ref=lay.q_closest)
    mech = TaskMechanism(ToolTask(arm), [task])
    return ArmScenario(mech, _panda_path(arm, q0, 0.1, 2 * math.pi), q0, lay.limit, dt=dt,
                       duration=1.0, model1=("tool", "j3"), joint_rates=0.0, t_in=t_in,
                       t_out=t_out, trigger=trigger, output_end=output_end)


def panda_example(dt: float = 0.001, t_in: float = 0.1, t_out: float = 0.05,
                  trigger: str = "limit", output_end: str = "matched", *, centre=None,
                  radius: float | None = None, limit: float | None = None,
                  watch: str = "elbow", link_radius: float = 0.0) -> ArmScenario:
    """The switching method on the Franka Emika Panda: its elbow kept clear of a sphere.

    The arm starts in :data:`PANDA_READY`; its flange follows a circle of radius
    0.1 m in the vertical plane ``x = 0.307 m`` in front of the robot, one loop in
    the 1 s run, orientation held (the 3P3R chain imposes the pose). Model 1 holds
    ``j3`` still (``tool + j3``, the best-conditioned choice at the start,
    :func:`~p3rlib.arms.models.propose_primaries`); model 2 imposes the elbow's
    clearance from the sphere of :func:`panda_layout` (radius 0.1 m, limit 0.1 m)
    instead. Its ``mechanism.tasks["clearance"]`` has the sphere.

    Parameters
    ----------
    dt : float
        Time step (s).
    t_in, t_out : float
        Transition times (s).
    trigger, output_end : str
        As :class:`~p3rlib.arms.policy.SmoothPolicy`.
    centre, radius, limit : optional
        Another sphere (m) or clearance limit (m) than :func:`panda_layout`'s, to move
        the obstacle; the distance chain keeps the layout's reference configuration.
    watch : {"elbow", "forearm"}
        What model 2 keeps clear: the elbow point (the
        default, :class:`~p3rlib.arms.tasks.ClearanceTask`), or the whole forearm,
        the segment from the elbow to the wrist (DH origins 4 and 5, both on link
        4), by :class:`~p3rlib.arms.tasks.LinkClearanceTask`. The loop runs one
        secondary task, so the forearm's clearance *replaces* the elbow's; the
        elbow is the forearm's first end, so the forearm's clearance is never the
        larger. The task keeps the name ``"clearance"`` (its coordinate
        ``clearance_pr``).
    link_radius : float
        With ``watch="forearm"``: the capsule's radius around the segment (m).

    Returns
    -------
    ArmScenario

    Examples
    --------
    >>> sc = panda_example()
    >>> sc.model1[-1], sc.model2[-1], sc.n_steps
    ('j3', 'clearance_pr', 1001)
    >>> r = simulate_arm(sc, "smooth")
    >>> [name for _, name in r.events()][1:4]
    ['input_transition', 'avoid_collision', 'output_transition']
    >>> bool(r.tool_error.max() < 1e-9)
    True

    The sphere moved 5 cm away from the elbow's path: the clearance never reaches the
    limit, and nothing switches.

    >>> lay = panda_layout()
    >>> line = lay.centre - panda_arm().point(lay.q_closest, "elbow")
    >>> far = panda_example(centre=lay.centre + 0.05 * line / np.linalg.norm(line))
    >>> [name for _, name in simulate_arm(far, "smooth").events()]
    ['monitoring']

    The whole forearm watched instead of the elbow (see ``tests/arms/test_link_clearance.py``
    for its runs):

    >>> fore = panda_example(watch="forearm")
    >>> type(fore.mechanism.tasks["clearance"]).__name__, fore.model2[-1]
    ('LinkClearanceTask', 'clearance_pr')
    """
    # every number at the boundary, each named (a huge t_in would end as NaN coefficients)
    dt = check_scalar(dt, "dt", positive=True, expected="a positive time step in s")
    t_in, t_out = check_transition(t_in, "t_in"), check_transition(t_out, "t_out")
    lay = panda_layout()
    if centre is not None or radius is not None or limit is not None:
        lay = PandaLayout(lay.centre if centre is None else check_vector(centre, "centre", 3),
                          lay.radius if radius is None else check_scalar(
                              radius, "radius", positive=True),
                          lay.limit if limit is None else check_scalar(
                              limit, "limit", positive=True),
                          lay.t_closest, lay.q_closest, lay.alignment, lay.below)
    if not isinstance(watch, str) or watch not in ("elbow", *_PANDA_LINKS):
        raise ValueError(f"watch must be one of {['elbow', *_PANDA_LINKS]}, got "
                         f"{describe_value(watch)}")
    link_radius = check_scalar(link_radius, "link_radius", positive=True, allow_zero=True,
                               expected="a finite length >= 0 in m")
    if link_radius and watch == "elbow":
        raise ValueError("link_radius is the radius of a watched link: give watch='forearm'")
    return _panda_scenario(lay, dt, t_in, t_out, trigger, output_end, watch, link_radius)
