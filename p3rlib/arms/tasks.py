"""Tasks as Assur virtual chains closing an arm to the world (paper Sec. 3.3, 4).

The paper imposes and watches every task through a virtual chain: an open chain
from the world to a link of the robot, which closes one circuit of the mechanism
and whose joint displacements *are* the task's coordinates.

* :class:`ToolTask`, the main task: the PPR chain ``px, py, rz`` in the plane, the
  3P3R chain ``px, py, pz, rx, ry, rz`` in space (Sec. 3.3), from the base to the
  tool frame. Its six (three) joints are the primaries of every model.
* :class:`ClearanceTask`: the distance from a named point of the arm to an obstacle,
  a circle in the plane (the RPR chain the P3R uses, Fig. 2) or a sphere in space (an
  RRPRRR chain: a universal joint at the centre that points the line to the point,
  the prismatic joint along it, a spherical wrist at the point). Offset by the
  radius, its prismatic displacement is the clearance from the obstacle's surface.
* :class:`LinkClearanceTask`: the clearance from a whole link (a segment between two
  named points, or a capsule around it) to a circle or a sphere. Its chain
  (:func:`segment_distance_chain`) reaches a *moving* witness point, the closest
  point of the link's line, through a virtual prismatic joint along the link.
  :class:`CapsuleClearanceTask` does the same against a capsule obstacle, along the
  common normal of the link and the obstacle's axis (:func:`line_distance_chain`).
* :class:`JointLimitMargin`: the distance of one joint from one of its limits. This
  is the degenerate virtual chain: see its docstring.

:class:`TaskMechanism` (a :class:`~p3rlib.kinematics.chains.ClosedMechanism`) is the
arm closed by its main task and the chosen secondary tasks: its network matrix
``N(q)`` (Eq. 5, 9), closure error (the error virtual chain, Sec. 4.1) and ``close``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..kinematics.chains import (
    ClosedMechanism,
    OpenChain,
    ppr_chain,
    rpr_chain,
    spatial_3p3r_chain,
)
from ..kinematics.davies import DaviesModel, PrimaryChoiceError
from ..kinematics.graph import names_tuple
from ..kinematics.screws import (
    check_scalar,
    check_vector,
    describe_value,
    planar_prismatic,
    planar_revolute,
    pose_inverse,
    prismatic,
    revolute,
    wrap_angle,
)
from .arm import Arm

__all__ = [
    "MOMENTS",
    "sphere_distance_chain",
    "ToolTask",
    "ClearanceTask",
    "segment_distance_chain",
    "LinkClearanceTask",
    "line_distance_chain",
    "segment_segment_closest",
    "CapsuleClearanceTask",
    "JointLimitMargin",
    "TaskMechanism",
]


#: Where the arms' singularity test and ranking take the screws' moments
#: (:class:`~p3rlib.kinematics.davies.DaviesModel`): about the centroid of the revolute
#: axes, a point of the mechanism, so that the world origin does not matter.
MOMENTS = "centroid"


def _unit3(v, name: str, dim: int = 3) -> np.ndarray:
    v = check_vector(v, name, dim)
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise ValueError(f"{name} must be a non-zero direction, got {v.tolist()}")
    return v / n


def _perpendicular(v: np.ndarray, e: np.ndarray, tol: float) -> np.ndarray | None:
    """The unit part of ``v`` perpendicular to the unit ``e``; None if below ``tol``."""
    p = v - float(v @ e) * e
    n = float(np.linalg.norm(p))
    return None if n < tol else p / n


def _sphere_frame(direction, pole) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The right-handed frame ``(e, f, k)``: ``e`` the line, ``k`` the pole, ``f = k x e``."""
    e = _unit3(direction, "direction")
    if pole is None:
        z = np.array([0.0, 0.0, 1.0])
        k = z if abs(float(e @ z)) < 0.9 else np.array([1.0, 0.0, 0.0])
    else:
        k = _unit3(pole, "pole")
    k_perp = _perpendicular(k, e, 1e-6)
    if k_perp is None:
        raise ValueError(f"pole {k.tolist()} must not be parallel to the direction "
                         f"{e.tolist()}")
    return e, np.cross(k_perp, e), k_perp


def sphere_distance_chain(centre, radius: float = 0.0, direction=(1.0, 0.0, 0.0), pole=None,
                          names: Sequence[str] = ("az", "el", "pr", "sx", "sy", "sz")
                          ) -> OpenChain:
    """Spatial RRPRRR virtual chain from a sphere's centre to a point of a moving link.

    The spatial counterpart of :func:`~p3rlib.kinematics.chains.rpr_chain`. With
    the right-handed frame ``(e, f, k)`` (``e`` = ``direction``, ``k`` = ``pole``
    made perpendicular to it, ``f = k x e``), its joints are

    * ``az``: a revolute about ``k`` through the centre (azimuth of the line),
    * ``el``: a revolute about ``e x k`` through the centre (elevation: positive
      turns the line towards ``k``),
    * ``pr``: a prismatic along the line; the point is at distance
      ``radius + q_pr`` from the centre, so ``q_pr`` is the clearance from the
      sphere's surface,
    * ``sx, sy, sz``: a spherical wrist at the point, revolutes about ``e``, ``f``,
      ``k``: the link's orientation relative to the line.

    Six joints, as many as a spatial circuit has equations, so the chain keeps the
    arm's mobility (property c of Sec. 3.3). A spherical joint at the centre (three
    revolutes, an S-P-S chain) would have seven: its spin about the line moves
    nothing, the seven screws are dependent (property b fails) and every ``N_s``
    holding them is singular; the universal joint (two revolutes) drops that spin.
    Its screws are independent (property b) except where the line points along
    ``k`` (``el = +-pi/2``) or the wrist is in gimbal lock (``sy = +-pi/2``): choose
    ``direction`` and ``pole`` so that the motion stays away from both
    (:class:`ClearanceTask` zeroes every angle at a reference configuration).

    Its home frame (all displacements zero) is the base frame's axes at
    ``centre + radius e``.

    Parameters
    ----------
    centre : array_like, shape (3,)
        The sphere's centre (m).
    radius : float
        The sphere's radius, the prismatic offset (m, >= 0).
    direction : array_like, shape (3,)
        The line's direction at home.
    pole : array_like, shape (3,), optional
        The azimuth axis; default z, or x when ``direction`` is within about 25
        degrees of z.
    names : 6 str

    Examples
    --------
    >>> c = sphere_distance_chain([0, 0, 1], 0.5)
    >>> c.joints, c.kinds
    (('az', 'el', 'pr', 'sx', 'sy', 'sz'), ('R', 'R', 'P', 'R', 'R', 'R'))
    >>> np.round(c.pose([np.pi / 2, 0, 0.25, 0, 0, 0])[:3, 3], 12) + 0.0   # 0.75 m along y
    array([0.  , 0.75, 1.  ])
    """
    c = check_vector(centre, "centre", 3)
    r = check_scalar(radius, "radius", positive=True, allow_zero=True,
                     expected="a finite length >= 0 in m")
    names = names_tuple(names, "names")
    if len(names) != 6:
        raise ValueError(f"names must be 6 joint names (az, el, pr, sx, sy, sz), got {names}")
    e, f, k = _sphere_frame(direction, pole)
    p0 = c + r * e
    S = [revolute(k, c), revolute(np.cross(e, k), c), prismatic(e),
         revolute(e, p0), revolute(f, p0), revolute(k, p0)]
    M = np.eye(4)
    M[:3, 3] = p0
    return OpenChain(names, S, M, ("R", "R", "P", "R", "R", "R"))


def _xyz_angles(R: np.ndarray) -> tuple[float, float, float]:
    """``(a, b, c)`` with ``R = Rx(a) Ry(b) Rz(c)``, ``b`` in [-pi/2, pi/2]."""
    b = math.atan2(R[0, 2], math.hypot(R[0, 0], R[0, 1]))
    a = math.atan2(-R[1, 2], R[2, 2])
    c = math.atan2(-R[0, 1], R[0, 0])
    return a, b, c


def _check_arm(arm) -> Arm:
    if not isinstance(arm, Arm):
        raise ValueError(f"arm must be an Arm, got {type(arm).__name__}")
    return arm


def _task_name(name) -> str:
    if not isinstance(name, str) or not name:
        raise ValueError(f"a task name must be a non-empty string, got {describe_value(name)}")
    return name


def _task_joints(names, default: tuple[str, ...], task: str, planar: bool,
                 what: str) -> tuple[str, ...]:
    """A task's joint names: ``names``, or ``<task>_<default>``; checked for their count."""
    names = tuple(f"{task}_{j}" for j in default) if names is None else \
        names_tuple(names, "names")
    if len(names) != len(default):
        raise ValueError(f"names of a {'planar' if planar else 'spatial'} {what} must be "
                         f"{len(default)} joint names ({', '.join(default)}), got {list(names)}")
    return names


def _planar_angle(arm: Arm, q: np.ndarray, link: int) -> float:
    """Unwrapped angle of link ``link``'s frame (home angle 0): the sum of its revolutes."""
    w = arm.home_screws[:link, 0]
    return float(w @ q[:link])


class ToolTask:
    """The main task: the tool frame's pose as the joints of a PPR / 3P3R virtual chain.

    Circuit ``name``: out along the arm to the tool frame, back along the virtual
    chain. In space the chain is :func:`~p3rlib.kinematics.chains.spatial_3p3r_chain`
    (tool position ``px, py, pz`` in m, then the orientation
    ``R = R_ref Rx(rx) Ry(ry) Rz(rz)`` relative to a reference ``R_ref``, singular at
    ``ry = +-pi/2``, a quarter turn from ``R_ref``); in the plane
    :func:`~p3rlib.kinematics.chains.ppr_chain` (``px, py`` and the tool angle
    ``rz``).

    With ``reference`` the path's start orientation (what
    :func:`~p3rlib.arms.scenarios.circle_scenario` gives), every start pose is at the
    chart's centre, a tool pointing along the base x axis included; the default, the
    base axes, keeps the angles of the base frame (the Panda example's ``rx = pi``).

    Parameters
    ----------
    arm : Arm
    names : sequence of str, optional
        Joint names; default ``px, py, rz`` (plane) or ``px, py, pz, rx, ry, rz``.
    name : str
        Task and circuit name.
    reference : array_like, shape (3, 3), optional
        ``R_ref``, a rotation matrix (space only; default the identity).
    position_only : bool
        Impose the tool's position only (``px, py, pz``; ``px, py`` in the plane): the
        chain's angles stay in the mechanism as secondaries, free, so the task takes
        three (two) degrees of the arm instead of six (three) and leaves more
        redundancy for secondary tasks held at once
        (:class:`~p3rlib.arms.multitask.MultiTaskScenario`; the one-task loop
        :class:`~p3rlib.arms.loop.ArmScenario` imposes the whole pose).

    Examples
    --------
    >>> from p3rlib.arms.catalog import p3r_arm
    >>> ToolTask(p3r_arm(), position_only=True).outputs
    ('px', 'py')
    >>> task = ToolTask(p3r_arm())
    >>> task.joints, task.outputs == task.joints
    (('px', 'py', 'rz'), True)
    >>> np.round(task.values([0.5, np.pi / 2, -np.pi / 2, 0.0]), 12) + 0.0
    array([3.5, 2. , 0. ])
    """

    def __init__(self, arm: Arm, names: Sequence[str] | None = None, name: str = "tool",
                 reference=None, position_only: bool = False):
        self.arm = _check_arm(arm)
        self.name = _task_name(name)
        if names is None:
            names = ("px", "py", "rz") if arm.planar else ("px", "py", "pz", "rx", "ry", "rz")
        names = names_tuple(names, "names")
        want = 3 if arm.planar else 6
        if len(names) != want:
            raise ValueError(f"names of the tool task of a {'planar' if arm.planar else 'spatial'}"
                             f" arm must be {want} joint names, got {list(names)}")
        if arm.planar and reference is not None:
            raise ValueError("reference is for spatial arms only: the planar PPR chain's angle "
                             "has no singularity")
        self.chain: OpenChain = (ppr_chain(names) if arm.planar
                                 else spatial_3p3r_chain(names, reference))
        #: ``R_ref`` of the 3P3R chain (3x3), None for the base axes (and in the plane)
        self.reference: np.ndarray | None = (None if reference is None
                                             else self.chain.home_pose[:3, :3].copy())
        if not isinstance(position_only, (bool, np.bool_)):
            raise ValueError(f"position_only must be True or False, got "
                             f"{describe_value(position_only)}")
        #: whether only the tool's position is imposed (:attr:`outputs`)
        self.position_only: bool = bool(position_only)
        #: the virtual joints
        self.joints: tuple[str, ...] = self.chain.joints
        #: the joints imposed as primaries: all of them, or the position's alone
        self.outputs: tuple[str, ...] = (self.chain.joints[:2 if arm.planar else 3]
                                         if position_only else self.chain.joints)

    def __repr__(self) -> str:
        return f"ToolTask({self.arm.name!r}, joints={list(self.joints)}, name={self.name!r})"

    def circuit(self) -> tuple[str, OpenChain, OpenChain]:
        """``(name, arm chain, virtual chain)`` for :class:`TaskMechanism`.

        Examples
        --------
        >>> from p3rlib.arms.catalog import p3r_arm
        >>> name, arm_chain, chain = ToolTask(p3r_arm()).circuit()
        >>> name, arm_chain.joints, chain.joints
        ('tool', ('A', 'B', 'C', 'D'), ('px', 'py', 'rz'))
        """
        return (self.name, self.arm.chain, self.chain)

    def values(self, q_arm) -> np.ndarray:
        """The virtual joints' displacements read off the arm (the closed chain's).

        In the plane ``rz`` is the tool angle unwrapped (the sum of the revolute
        angles plus the home angle), so that it moves continuously.

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> task = ToolTask(panda_arm())
        >>> np.round(task.values(np.zeros(7)), 4) + 0.0    # flange down: rx = pi
        array([0.088 , 0.    , 0.926 , 3.1416, 0.    , 0.    ])
        """
        q = self.arm.check_q(q_arm)
        T = self.arm.tool_pose(q)
        if self.arm.planar:
            home = math.atan2(self.arm.home_pose[1, 0], self.arm.home_pose[0, 0])
            return np.array([T[0, 2], T[1, 2], home + _planar_angle(self.arm, q, self.arm.n)])
        R = T[:3, :3] if self.reference is None else self.reference.T @ T[:3, :3]
        return np.array([*T[:3, 3], *_xyz_angles(R)])

    def measure(self, q_arm) -> np.ndarray:
        """The task's coordinates computed from the arm alone (same as :meth:`values`).

        Examples
        --------
        >>> from p3rlib.arms.catalog import p3r_arm
        >>> ToolTask(p3r_arm()).measure([0.0, 0.0, 0.0, 0.0])
        array([5., 0., 0.])
        """
        return self.values(q_arm)


class ClearanceTask:
    """A secondary task: the clearance from a named arm point to a circle or a sphere.

    Circuit ``name``: out along the arm to the link that carries ``point``, back
    along a distance virtual chain from the obstacle's centre, offset by the radius:

    * in the plane, :func:`~p3rlib.kinematics.chains.rpr_chain` (``rz1, pr, rz2``),
      the P3R's collision chain;
    * in space, :func:`sphere_distance_chain` (``az, el, pr, sx, sy, sz``). Its line
      direction and the link's frame at the point are taken from a reference
      configuration ``q_ref``, where every angle of the chain is then zero: as far as
      it can be from its two singularities (the line along the pole, the wrist's
      gimbal lock).

    The task's output is the prismatic joint: ``q_pr`` is the distance from the
    obstacle's surface to the point (negative inside).

    Parameters
    ----------
    arm : Arm
    point : str
        A named point of ``arm`` (on a link > 0).
    centre : array_like, shape (2,) or (3,)
        Obstacle centre (m).
    radius : float
        Obstacle radius (m, >= 0).
    names : sequence of str, optional
        Joint names; default ``<name>_rz1, <name>_pr, <name>_rz2`` in the plane and
        ``<name>_az, <name>_el, <name>_pr, <name>_sx, <name>_sy, <name>_sz`` in space.
    name : str
        Task and circuit name.
    q_ref : array_like, optional
        Reference configuration (space only; default
        :meth:`~p3rlib.arms.arm.Arm.home_configuration`).
    pole : array_like, shape (3,), optional
        Azimuth axis of the spatial chain (see :func:`sphere_distance_chain`).

    Examples
    --------
    >>> from p3rlib.arms.catalog import p3r_arm
    >>> task = ClearanceTask(p3r_arm(), "elbow", (2.1, 3.5), 0.8, names=("rz1", "pr", "rz2"))
    >>> task.outputs
    ('pr',)
    >>> round(task.measure([0.5, np.pi / 2, -np.pi / 2, 0.0]), 6)  # |(0.5, 2) - (2.1, 3.5)| - 0.8
    1.393171
    """

    def __init__(self, arm: Arm, point: str, centre, radius: float,
                 names: Sequence[str] | None = None, name: str = "clearance", q_ref=None,
                 pole=None):
        self.arm = _check_arm(arm)
        self.name = _task_name(name)
        self.point = point
        lp = arm.link_point(point)
        if lp.link == 0:
            raise ValueError(f"point {point!r} rides on the base (link 0): its clearance "
                             f"cannot change, so it is no task")
        self.link = lp.link
        dim = 2 if arm.planar else 3
        self.centre = check_vector(centre, "centre", dim)
        self.radius = check_scalar(radius, "radius", positive=True, allow_zero=True,
                                   expected="a finite length >= 0 in m")
        if arm.planar:
            default = ("rz1", "pr", "rz2")
        else:
            default = ("az", "el", "pr", "sx", "sy", "sz")
        names = _task_joints(names, default, name, arm.planar, "clearance task")
        d = dim + 1
        if arm.planar:
            if q_ref is not None or pole is not None:
                raise ValueError("q_ref and pole are for spatial arms only: the planar RPR "
                                 "chain has no singular direction to steer clear of")
            self.chain: OpenChain = rpr_chain(self.centre, self.radius, names)
            M = np.eye(d)
            M[:dim, dim] = lp.home
        else:
            q_ref = arm.home_configuration() if q_ref is None else arm.check_q(q_ref)
            p_ref = arm.point(q_ref, point)
            line = p_ref - self.centre
            if float(np.linalg.norm(line)) < 1e-9:
                raise ValueError(f"point {point!r} is at the obstacle's centre in q_ref: the "
                                 f"direction of the distance chain is undefined")
            self.chain = sphere_distance_chain(self.centre, self.radius, line, pole, names)
            # the link's frame at the point: the base axes at p_ref when q = q_ref, so that
            # every angle of the chain is zero there
            T = np.eye(d)
            T[:dim, dim] = p_ref
            M = pose_inverse(arm.link_pose(q_ref, self.link)) @ T
            M[:dim, dim] = lp.home  # the same, without the round-off
        self.q_ref = None if arm.planar else q_ref
        #: home pose of the link frame at the point that the virtual chain closes on
        self.point_frame: np.ndarray = M
        self.arm_chain = OpenChain(arm.joints[:self.link], arm.home_screws[:self.link], M,
                                   arm.kinds[:self.link])
        self.joints: tuple[str, ...] = self.chain.joints
        #: the joint imposed when this task is a primary: the clearance
        self.outputs: tuple[str, ...] = (self.chain.joints[1 if arm.planar else 2],)

    def __repr__(self) -> str:
        return (f"ClearanceTask({self.arm.name!r}, {self.point!r}, centre="
                f"{self.centre.tolist()}, radius={self.radius}, name={self.name!r})")

    def circuit(self) -> tuple[str, OpenChain, OpenChain]:
        """``(name, arm chain to the point's link, virtual chain)`` for :class:`TaskMechanism`.

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> _, arm_chain, chain = ClearanceTask(panda_arm(), "elbow", [0.5, 0, 0.6], 0.1).circuit()
        >>> arm_chain.joints, chain.kinds
        (('j1', 'j2', 'j3'), ('R', 'R', 'P', 'R', 'R', 'R'))
        """
        return (self.name, self.arm_chain, self.chain)

    def values(self, q_arm) -> np.ndarray:
        """The virtual joints' displacements read off the arm (the closed chain's).

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> arm = panda_arm()
        >>> task = ClearanceTask(arm, "elbow", [0.5, 0.0, 0.6], 0.1)
        >>> v = task.values(arm.home_configuration())     # the reference: angles all zero
        >>> bool(np.allclose(np.delete(v, 2), 0)), round(float(v[2]), 6) == round(
        ...     task.measure(arm.home_configuration()), 6)
        (True, True)
        """
        q = self.arm.check_q(q_arm)
        x = self.arm.point(q, self.point)
        line = x - self.centre
        dist = float(np.linalg.norm(line))
        if self.arm.planar:
            rz1 = math.atan2(line[1], line[0])
            return np.array([rz1, dist - self.radius,
                             wrap_angle(_planar_angle(self.arm, q, self.link) - rz1)])
        S = self.chain.home_screws
        e, k = S[3, :3], S[0, :3]
        f = np.cross(k, e)
        u = line / dist
        az = math.atan2(float(u @ f), float(u @ e))
        el = math.atan2(float(u @ k), math.hypot(float(u @ e), float(u @ f)))
        # R1 = Rot(k, az) Rot(-f, el), in the basis (e, f, k): Rz(az) Ry(-el)
        B = np.column_stack([e, f, k])
        ca, sa, ce, se = math.cos(az), math.sin(az), math.cos(el), math.sin(el)
        Rz = np.array([[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]])
        Ry = np.array([[ce, 0.0, -se], [0.0, 1.0, 0.0], [se, 0.0, ce]])
        R_link = self.arm.link_pose(q, self.link, self.point_frame)[:3, :3]
        W = (Rz @ Ry).T @ (B.T @ R_link @ B)
        return np.array([az, el, dist - self.radius, *_xyz_angles(W)])

    def measure(self, q_arm) -> float:
        """The clearance ``|point - centre| - radius`` from the arm alone (m).

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> arm = panda_arm()
        >>> task = ClearanceTask(arm, "elbow", [0.0825, 0.0, 0.349], 0.1)
        >>> round(task.measure(np.zeros(7)), 12)      # 0.3 m below the elbow, minus 0.1
        0.2
        """
        x = self.arm.point(self.arm.check_q(q_arm), self.point)
        return float(np.linalg.norm(x - self.centre) - self.radius)


def segment_distance_chain(centre, radius: float = 0.0, direction=(1.0, 0.0, 0.0),
                           axis=(0.0, 0.0, 1.0), names: Sequence[str] | None = None
                           ) -> OpenChain:
    """Virtual chain from an obstacle's centre to a link, through the link's closest point.

    The clearance of a whole link, not of one of its points. The point of the link's
    line closest to the centre (the *witness*) slides along the link as the arm
    moves, so the chain cannot end on a point fixed on the link as
    :func:`sphere_distance_chain` does. Instead it reaches the witness and then
    slides along the link, by a virtual prismatic joint, to a point fixed on it (the
    segment's first end). Its last three joints are

    * ``pr``: a prismatic along the line from the centre; the witness is at the
      distance ``radius + q_pr`` from the centre, so ``q_pr`` is the clearance;
    * ``spin`` (space only): a revolute about the link's axis through the witness;
    * ``sl``: a prismatic along the link's axis; ``q_sl`` is the witness's distance
      from the segment's first end (m), so ``q_sl / length`` is the closest point's
      parameter along the segment,

    after the line's direction: one revolute ``rz`` at the centre in the plane (an
    RPP chain), a spherical joint at the centre in space (revolutes ``cx, cy, cz``
    about ``e``, ``n``, ``u`` through the centre: an SPRP chain).

    **The geometry holds the witness on the closest point.** The line's prismatic
    joint is perpendicular to the link's axis by construction (``e`` is made
    perpendicular to ``axis``, and both ride on the same virtual link). A closed
    circuit can therefore only reach the link along a perpendicular dropped from the
    centre onto the link's line, which is the closest point of that line: no
    condition outside the circulation equations is needed, and ``q_sl`` is a
    secondary joint like any other, found at each step by the Davies solve (Eq. 7)
    and the error chain's closure. The chain is an Assur group of Sec. 3.3: open
    (property a); as many joints (6 in space, 3 in the plane) as the circuit has
    equations, so it keeps the arm's mobility (property c); and its screws are
    independent (property b): the spherical joint's three rotations about the
    centre, the translations along ``e`` and ``u``, and the spin about ``u``
    through the witness, which differs from the rotation about ``u`` through the
    centre by a translation along ``u x e`` times the distance. It is singular only
    where the distance is zero (the link's line through the centre) or where the
    spherical joint is in gimbal lock (``cy = +-pi/2``, 90 degrees from the
    reference of :class:`LinkClearanceTask`, where every angle is zero). The planar
    RPP chain has no singularity away from the centre.

    Its home frame (all displacements zero) is the base frame's axes at
    ``centre + radius e``.

    Parameters
    ----------
    centre : array_like, shape (2,) or (3,)
        The obstacle's centre (m); its length says plane or space.
    radius : float
        The prismatic offset (m, >= 0): the obstacle's radius plus the link's.
    direction : array_like
        The line's direction at home; its part perpendicular to ``axis`` is used.
    axis : array_like
        The link's axis at home (from the first end to the second).
    names : sequence of str, optional
        Default ``rz, pr, sl`` (plane) or ``cx, cy, cz, pr, spin, sl`` (space).

    Examples
    --------
    >>> c = segment_distance_chain([0, 0, 0], 0.5, direction=[1, 0, 0], axis=[0, 0, 1])
    >>> c.joints, c.kinds
    (('cx', 'cy', 'cz', 'pr', 'spin', 'sl'), ('R', 'R', 'R', 'P', 'R', 'P'))
    >>> np.round(c.pose([0, 0, np.pi / 2, 0.25, 0, 0.1])[:3, 3], 12) + 0.0
    array([ 0.  ,  0.75, -0.1 ])
    >>> segment_distance_chain([1.0, 0.0], 0.2, [0, 1], [1, 0]).joints
    ('rz', 'pr', 'sl')
    """
    c = check_vector(centre, "centre", (2, 3))
    dim = c.size
    r = check_scalar(radius, "radius", positive=True, allow_zero=True,
                     expected="a finite length >= 0 in m")
    u = _unit3(axis, "axis", dim)
    e = _perpendicular(check_vector(direction, "direction", dim), u, 1e-9)
    if e is None:
        raise ValueError(f"direction {list(direction)} must not be parallel to the link's "
                         f"axis {u.tolist()}: the line from the centre is perpendicular to it")
    default = ("rz", "pr", "sl") if dim == 2 else ("cx", "cy", "cz", "pr", "spin", "sl")
    names = default if names is None else names_tuple(names, "names")
    if len(names) != len(default):
        raise ValueError(f"names must be {len(default)} joint names ({', '.join(default)}), "
                         f"got {list(names)}")
    p0 = c + r * e
    M = np.eye(dim + 1)
    M[:dim, dim] = p0
    if dim == 2:
        return OpenChain(names, [planar_revolute(c), planar_prismatic(e), planar_prismatic(-u)],
                         M, ("R", "P", "P"))
    n = np.cross(u, e)
    S = [revolute(e, c), revolute(n, c), revolute(u, c), prismatic(e), revolute(u, p0),
         prismatic(-u)]
    return OpenChain(names, S, M, ("R", "R", "R", "P", "R", "P"))


def _fixed_on(arm: Arm, name: str, link: int) -> bool:
    """Whether the named point is fixed on link ``link`` too: no joint between the link
    it rides on and ``link`` moves it (it lies on the axes of those revolutes)."""
    lp = arm.link_point(name)
    lo, hi = sorted((lp.link, link))
    for i in range(lo, hi):
        s = arm.home_screws[i]
        if arm.planar:
            v = s[1:] + s[0] * np.array([-lp.home[1], lp.home[0]])
        else:
            v = s[3:] + np.cross(s[:3], lp.home)
        if float(np.linalg.norm(v)) > 1e-9:
            return False
    return True


class LinkClearanceTask(ClearanceTask):
    """A secondary task: the clearance from a whole link to a circle or a sphere.

    The link is the segment between two named points of the arm, ``ends = (a, b)``,
    both fixed on one link (for the Panda's forearm, ``("elbow", "wrist")``, the DH
    origins 4 and 5, both on link 4), or the capsule of radius ``link_radius``
    around it. Its clearance from an obstacle of radius ``radius`` is

        ``|w - centre| - radius - link_radius``, ``w = a + clip(t*, 0, 1) (b - a)``,

    ``t*`` the parameter of the point of the link's line closest to the centre
    (:meth:`measure`, :meth:`witness`).

    **One virtual chain to a moving witness (Sec. 3.3).** The circuit ``name`` goes
    out along the arm to the link, and back along :func:`segment_distance_chain`
    from the centre: the line's direction, the prismatic ``pr`` along it (the
    clearance, offset by both radii), then a prismatic ``sl`` along the link from
    the witness to the end ``a`` (a spin about the link in space). The chain's
    geometry keeps the line perpendicular to the link, so the circuit closes only
    with the witness on the closest point of the link's line: ``q_sl = t* length``
    is a secondary joint the Davies solve (Eq. 7, 8) and the error chain carry from
    step to step, and the witness moves continuously along the link with no
    re-anchoring and no change to the loop. Outputs, conditions and transitions are
    those of :class:`ClearanceTask`: the output is ``pr``.

    **At the segment's ends.** While ``0 <= t* <= 1`` the chain's ``q_pr`` *is* the
    link's clearance. Beyond an end the closest point of the segment is that end,
    while the chain keeps measuring the distance to the link's *line*, which is
    smaller: ``q_pr <= measure``, so holding ``q_pr`` at the limit keeps the link
    clear (conservative) and nothing jumps. At the handover (``t*`` reaching 0 or
    1) the two agree in value and in rate (the clamped distance is C1 there: its
    rate is the end point's radial velocity, which equals the line distance's
    rate when the foot is at the end), and differ only in the second derivative.
    In the plane the chain's distance is signed (the side of the link's line the
    centre was on at ``q_ref``): if the line sweeps over the centre beyond an end,
    ``q_pr`` drops to minus both radii while the segment stays clear. In space the
    distance is never negative (the line through the centre is the chain's
    singularity instead). An exact handover beyond the ends needs the chain's
    ``sl`` to become a primary
    held at the end, a change of the virtual chain's own model, which the loop
    (one mechanism, one pair of models) does not do; :meth:`witness` tells whether
    a run stayed inside (``tests/arms/test_link_clearance.py``).

    Parameters
    ----------
    arm : Arm
    ends : (str, str)
        Two named points of ``arm``, fixed on one link > 0.
    centre : array_like, shape (2,) or (3,)
        Obstacle centre (m).
    radius : float
        Obstacle radius (m, >= 0).
    link_radius : float
        The capsule's radius around the segment (m, >= 0; 0: the segment itself).
    link : int, optional
        The link both ends are fixed on (default: the lowest such link).
    names : sequence of str, optional
        Joint names; default ``<name>_`` + the names of :func:`segment_distance_chain`.
    name : str
        Task and circuit name.
    q_ref : array_like, optional
        Reference configuration (default :meth:`~p3rlib.arms.arm.Arm.home_configuration`):
        there the chain's angles are zero, as far as they can be from the spherical
        joint's gimbal lock.

    Examples
    --------
    >>> from p3rlib.arms.catalog import panda_arm
    >>> arm = panda_arm()
    >>> task = LinkClearanceTask(arm, ("elbow", "wrist"), [0.4, 0.0, 0.9], 0.1)
    >>> task.link, task.outputs, task.joints[-1]
    (4, ('clearance_pr',), 'clearance_sl')
    >>> q = arm.home_configuration()
    >>> round(task.witness(q), 6)         # the closest point, 92 % along the forearm
    0.924576
    >>> round(task.measure(q), 6), round(float(task.values(q)[3]), 6)   # inside: equal
    (0.078711, 0.078711)

    A sphere beyond the elbow end: the segment's closest point is the elbow, and the
    chain's distance to the forearm's line is smaller than the link's clearance:

    >>> far = LinkClearanceTask(arm, ("elbow", "wrist"), [-0.1, 0.0, 1.3], 0.1)
    >>> round(far.witness(q, clamp=False), 6), far.witness(q)
    (-0.106141, 0.0)
    >>> round(far.measure(q), 6), round(float(far.values(q)[3]), 6)
    (0.576097, 0.574811)
    """

    def __init__(self, arm: Arm, ends: Sequence[str], centre, radius: float,
                 link_radius: float = 0.0, link: int | None = None,
                 names: Sequence[str] | None = None, name: str = "clearance", q_ref=None):
        self.arm = _check_arm(arm)
        self.name = _task_name(name)
        ends = names_tuple(ends, "ends")
        if len(ends) != 2:
            raise ValueError(f"ends must be two named points of the arm, got {list(ends)}")
        a, b = (arm.link_point(p) for p in ends)
        if link is None:
            lo, hi = sorted((a.link, b.link))
            links = [k for k in range(lo, hi + 1)
                     if _fixed_on(arm, ends[0], k) and _fixed_on(arm, ends[1], k)]
            if not links:
                raise ValueError(f"points {ends[0]!r} (link {a.link}) and {ends[1]!r} (link "
                                 f"{b.link}) are not fixed on one link: a joint between them "
                                 f"moves one relative to the other")
            link = links[0]
        else:
            link = arm._link(link)
            for p in ends:
                if not _fixed_on(arm, p, link):
                    raise ValueError(f"point {p!r} is not fixed on link {link}")
        if link == 0:
            raise ValueError(f"the link {list(ends)} is the base (link 0): its clearance "
                             f"cannot change, so it is no task")
        self.ends: tuple[str, str] = ends
        #: the segment's first end, the point a 3-D figure traces
        self.point = ends[0]
        self.link = link
        dim = 2 if arm.planar else 3
        self.centre = check_vector(centre, "centre", dim)
        self.radius = check_scalar(radius, "radius", positive=True, allow_zero=True,
                                   expected="a finite length >= 0 in m")
        self.link_radius = check_scalar(link_radius, "link_radius", positive=True,
                                        allow_zero=True, expected="a finite length >= 0 in m")
        self._home = np.array([a.home, b.home])
        self.length = float(np.linalg.norm(self._home[1] - self._home[0]))
        if self.length < 1e-9:
            raise ValueError(f"ends {list(ends)} are the same point: a link needs a length")
        q_ref = arm.home_configuration() if q_ref is None else arm.check_q(q_ref)
        self.chain = self._make_chain(q_ref, names)
        A = self.ends_at(q_ref)[0]
        d = dim + 1
        T = np.eye(d)
        T[:dim, dim] = A
        M = pose_inverse(arm.link_pose(q_ref, link)) @ T
        M[:dim, dim] = self._home[0]  # the same, without the round-off
        self.q_ref = q_ref
        self._ref_angle = _planar_angle(arm, q_ref, link) if arm.planar else 0.0
        self.point_frame: np.ndarray = M
        self.arm_chain = OpenChain(arm.joints[:link], arm.home_screws[:link], M,
                                   arm.kinds[:link])
        self.joints: tuple[str, ...] = self.chain.joints
        self.outputs: tuple[str, ...] = (self.chain.joints[self.chain.kinds.index("P")
                                                           if arm.planar else 3],)

    def _make_chain(self, q_ref: np.ndarray, names) -> OpenChain:
        """The virtual chain, its angles zero at ``q_ref``."""
        planar = self.arm.planar
        default = ("rz", "pr", "sl") if planar else ("cx", "cy", "cz", "pr", "spin", "sl")
        names = _task_joints(names, default, self.name, planar, "link clearance task")
        _, u, foot, rho = self._geometry(q_ref)
        if rho < 1e-9:
            raise ValueError(f"the line of link {list(self.ends)} passes through the "
                             f"obstacle's centre in q_ref: the direction of the distance "
                             f"chain is undefined")
        return segment_distance_chain(self.centre, self.radius + self.link_radius,
                                      foot - self.centre, u, names)

    def __repr__(self) -> str:
        return (f"LinkClearanceTask({self.arm.name!r}, {list(self.ends)}, centre="
                f"{self.centre.tolist()}, radius={self.radius}, link_radius="
                f"{self.link_radius}, name={self.name!r})")

    def _geometry(self, q: np.ndarray):
        """``(a, u, foot, distance)``: the first end, the unit axis, the foot of the
        perpendicular from the centre on the link's line, and its distance (m)."""
        T = self.arm.link_pose(q, self.link)
        dim = T.shape[0] - 1
        P = self._home @ T[:dim, :dim].T + T[:dim, dim]
        A, u = P[0], (P[1] - P[0]) / self.length
        foot = A + float((self.centre - A) @ u) * u
        return A, u, foot, float(np.linalg.norm(foot - self.centre))

    def ends_at(self, q_arm) -> np.ndarray:
        """The segment's two ends at ``q_arm``, shape (2, 2 or 3) (m).

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> arm = panda_arm()
        >>> task = LinkClearanceTask(arm, ("elbow", "wrist"), [0.4, 0.0, 0.9], 0.1)
        >>> np.round(task.ends_at(np.zeros(7)), 4) + 0.0
        array([[0.0825, 0.    , 0.649 ],
               [0.    , 0.    , 1.033 ]])
        """
        q = self.arm.check_q(q_arm)
        T = self.arm.link_pose(q, self.link)
        dim = T.shape[0] - 1
        return self._home @ T[:dim, :dim].T + T[:dim, dim]

    def witness(self, q_arm, clamp: bool = True) -> float:
        """The parameter ``t`` of the link's point closest to the centre (0 at the first
        end, 1 at the second): clamped to [0, 1] (the segment's), or not (the line's,
        which the chain's ``q_sl / length`` follows).

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> arm = panda_arm()
        >>> task = LinkClearanceTask(arm, ("elbow", "wrist"), [-0.1, 0.0, 1.3], 0.1)
        >>> q = arm.home_configuration()
        >>> round(task.witness(q, clamp=False), 6), task.witness(q)   # beyond the elbow
        (-0.106141, 0.0)
        """
        A, u, _, _ = self._geometry(self.arm.check_q(q_arm))
        t = float((self.centre - A) @ u) / self.length
        return min(max(t, 0.0), 1.0) if clamp else t

    def values(self, q_arm) -> np.ndarray:
        """The virtual joints' displacements read off the arm (the closed chain's).

        ``pr``: the distance from the centre to the link's line, minus both radii;
        ``sl``: the foot of that perpendicular, from the first end along the link (m).

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> arm = panda_arm()
        >>> task = LinkClearanceTask(arm, ("elbow", "wrist"), [0.4, 0.0, 0.9], 0.1)
        >>> q = arm.home_configuration()
        >>> v = task.values(q)                 # the reference: every angle zero
        >>> bool(np.allclose(v[[0, 1, 2, 4]], 0)), round(float(v[5]) / task.length, 6)
        (True, 0.924576)
        """
        q = self.arm.check_q(q_arm)
        A, u, foot, rho = self._geometry(q)
        if rho < 1e-12:
            raise ValueError(f"the line of link {list(self.ends)} passes through the "
                             f"obstacle's centre: the distance chain is singular")
        off = self.radius + self.link_radius
        sl = float((foot - A) @ u)
        if self.arm.planar:
            th = _planar_angle(self.arm, q, self.link) - self._ref_angle
            e0 = self.chain.home_screws[1, 1:]
            d = np.array([math.cos(th) * e0[0] - math.sin(th) * e0[1],
                          math.sin(th) * e0[0] + math.cos(th) * e0[1]])
            return np.array([th, float((foot - self.centre) @ d) - off, sl])
        S = self.chain.home_screws
        e0, u0 = S[0, :3], S[2, :3]
        B = np.column_stack([e0, np.cross(u0, e0), u0])
        dline = (foot - self.centre) / rho
        W = B.T @ np.column_stack([dline, np.cross(u, dline), u])
        cx, cy, cz = _xyz_angles(W)
        R_end = self.arm.link_pose(q, self.link, self.point_frame)[:3, :3]
        spin = (B @ W).T @ R_end @ B     # Rz(spin): the link's turn about its own axis
        return np.array([cx, cy, cz, rho - off, math.atan2(spin[1, 0], spin[0, 0]), sl])

    def measure(self, q_arm) -> float:
        """The clearance of the segment (or capsule) from the arm alone (m):
        ``|w - centre| - radius - link_radius``, ``w`` the segment's closest point.

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> arm = panda_arm()
        >>> task = LinkClearanceTask(arm, ("elbow", "wrist"), [0.0, 0.0, 1.233], 0.1,
        ...                          link_radius=0.05)
        >>> round(task.measure(np.zeros(7)), 12)    # 0.2 m above the wrist, minus both radii
        0.05
        """
        P = self.ends_at(q_arm)
        ab = P[1] - P[0]
        t = min(max(float((self.centre - P[0]) @ ab) / (self.length ** 2), 0.0), 1.0)
        return float(np.linalg.norm(P[0] + t * ab - self.centre) - self.radius
                     - self.link_radius)


def line_distance_chain(point, axis, radius: float = 0.0, normal=(1.0, 0.0, 0.0),
                        link_axis=(0.0, 1.0, 0.0), names: Sequence[str] = (
                            "so", "ro", "pr", "al", "spin", "sl")) -> OpenChain:
    """Virtual chain from an obstacle's axis to a link, along the lines' common normal.

    For a capsule obstacle (a segment with a radius) the closest points move along
    both the obstacle's axis and the link. The chain is the pair of Denavit-Hartenberg
    links between two lines: from the obstacle's axis (through ``point`` along
    ``axis``),

    * ``so``: a prismatic along the obstacle's axis (the foot of the common normal on
      it, from ``point``, m),
    * ``ro``: a revolute about the obstacle's axis (turns the common normal),
    * ``pr``: a prismatic along the common normal; the link's foot is at the
      distance ``radius + q_pr`` from the obstacle's, so ``q_pr`` is the clearance,
    * ``al``: a revolute about the common normal (the angle between the two lines),
    * ``spin``: a revolute about the link's axis through its foot,
    * ``sl``: a prismatic along the link, from its foot to its first end (m).

    The common normal's prismatic is perpendicular to both axes by construction, so
    the circuit closes only with both feet on the closest points of the two lines,
    as in :func:`segment_distance_chain` (one Assur group of six joints, Sec. 3.3).
    Its screws are independent unless the two lines are parallel (their angular
    parts ``axis``, ``normal``, ``link_axis`` then span a plane only), where the
    common normal is not unique.

    Parameters
    ----------
    point : array_like, shape (3,)
        A point of the obstacle's axis (its first end, m).
    axis : array_like, shape (3,)
        The obstacle's axis direction.
    radius : float
        The prismatic offset (m, >= 0): the obstacle's radius plus the link's.
    normal : array_like, shape (3,)
        The common normal at home (made perpendicular to ``axis``).
    link_axis : array_like, shape (3,)
        The link's axis at home (made perpendicular to ``normal``).
    names : 6 str

    Examples
    --------
    >>> c = line_distance_chain([0, 0, 0], [0, 0, 1], 0.1, [1, 0, 0], [0, 1, 0])
    >>> c.kinds
    ('P', 'R', 'P', 'R', 'R', 'P')
    >>> np.round(c.pose([0.5, 0, 0.2, 0, 0, 0.3])[:3, 3], 12) + 0.0  # 0.3 m, foot at z=0.5
    array([ 0.3, -0.3,  0.5])
    """
    c = check_vector(point, "point", 3)
    r = check_scalar(radius, "radius", positive=True, allow_zero=True,
                     expected="a finite length >= 0 in m")
    a = _unit3(axis, "axis")
    e = _perpendicular(check_vector(normal, "normal", 3), a, 1e-9)
    if e is None:
        raise ValueError(f"normal {list(normal)} must not be parallel to the axis {a.tolist()}")
    u = _perpendicular(check_vector(link_axis, "link_axis", 3), e, 1e-9)
    if u is None or abs(float(u @ a)) > 1 - 1e-9:
        raise ValueError(f"link_axis {list(link_axis)} must cross the normal and not be "
                         f"parallel to the axis {a.tolist()}: the common normal is undefined")
    names = _task_joints(names, ("so", "ro", "pr", "al", "spin", "sl"), "", False,
                         "line distance chain")
    p0 = c + r * e
    M = np.eye(4)
    M[:3, 3] = p0
    S = [prismatic(a), revolute(a, c), prismatic(e), revolute(e, p0), revolute(u, p0),
         prismatic(-u)]
    return OpenChain(names, S, M, ("P", "R", "P", "R", "R", "P"))


def _rotation(k: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` about the unit axis ``k`` (Rodrigues)."""
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def _angle_about(k: np.ndarray, v: np.ndarray, w: np.ndarray) -> float:
    """The angle about the unit ``k`` that turns ``v`` onto ``w`` (both perpendicular to k)."""
    return math.atan2(float(k @ np.cross(v, w)), float(v @ w))


def segment_segment_closest(p1, q1, p2, q2) -> tuple[float, float, float]:
    """``(distance, s, t)``: the closest points ``p1 + s (q1 - p1)``, ``p2 + t (q2 - p2)``
    of two segments, ``s, t`` in [0, 1] (Ericson, *Real-Time Collision Detection*,
    Sec. 5.1.9). Parallel segments: one pair of the closest points.

    Examples
    --------
    >>> d, s, t = segment_segment_closest([0, 0, 0], [0, 0, 1], [1, -1, 2], [1, 1, 2])
    >>> round(d, 12), s, t            # from the top of the first to the middle of the second
    (1.414213562373, 1.0, 0.5)
    """
    p1, q1, p2, q2 = (check_vector(x, n, 3) for x, n in ((p1, "p1"), (q1, "q1"),
                                                             (p2, "p2"), (q2, "q2")))
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = float(d1 @ d1), float(d2 @ d2), float(d2 @ r)
    if a < 1e-24 or e < 1e-24:
        raise ValueError("segment_segment_closest needs two segments of non-zero length")
    c, b = float(d1 @ r), float(d1 @ d2)
    den = a * e - b * b
    s = min(max((b * f - c * e) / den, 0.0), 1.0) if den > 1e-15 * a * e else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        t, s = 0.0, min(max(-c / a, 0.0), 1.0)
    elif t > 1.0:
        t, s = 1.0, min(max((b - c) / a, 0.0), 1.0)
    return float(np.linalg.norm(p1 + s * d1 - p2 - t * d2)), s, t


class CapsuleClearanceTask(LinkClearanceTask):
    """A secondary task: the clearance from a whole link to a capsule obstacle.

    The obstacle is the capsule of radius ``radius`` around the segment from
    ``centre`` to ``axis_end``; the link the segment (or capsule) of
    :class:`LinkClearanceTask`. The clearance (:meth:`measure`) is the distance of
    the two segments' closest points (:func:`segment_segment_closest`) minus both
    radii; its virtual chain is :func:`line_distance_chain` from the obstacle's axis,
    along the common normal of the two lines, to the link: its prismatic ``pr`` is
    the clearance while both closest points are inside their segments, and the
    (smaller, so conservative) distance of the two lines beyond, with the same
    handover as :class:`LinkClearanceTask`'s at the ends. The chain's distance is
    *signed*, positive on the side of the obstacle's axis the link was on at
    ``q_ref``: it changes sign where the two lines cross, which beyond a segment's
    end can happen with the segments apart (then ``q_pr`` drops to minus both radii
    while :meth:`measure` stays positive: conservative again). Singular where the
    link is parallel to the obstacle's axis. Space only.

    Parameters
    ----------
    arm : Arm
    ends : (str, str)
        Two named points of ``arm`` fixed on one link.
    centre, axis_end : array_like, shape (3,)
        The ends of the obstacle's axis (m).
    radius : float
        The obstacle's radius (m, >= 0).
    link_radius, link, names, name, q_ref
        As :class:`LinkClearanceTask`; the default names are ``<name>_`` + ``so, ro,
        pr, al, spin, sl``.

    Examples
    --------
    >>> from p3rlib.arms.catalog import panda_arm
    >>> arm = panda_arm()
    >>> pillar = CapsuleClearanceTask(arm, ("elbow", "wrist"), [0.4, -0.3, 0.5],
    ...                               0.1, axis_end=[0.4, 0.3, 0.5])
    >>> pillar.outputs, pillar.chain.kinds
    (('clearance_pr',), ('P', 'R', 'P', 'R', 'R', 'P'))
    >>> q = arm.home_configuration()
    >>> round(pillar.measure(q), 6) == round(float(pillar.values(q)[2]), 6)
    True
    """

    def __init__(self, arm: Arm, ends: Sequence[str], centre, radius: float, axis_end,
                 link_radius: float = 0.0, link: int | None = None,
                 names: Sequence[str] | None = None, name: str = "clearance", q_ref=None):
        if arm.planar if isinstance(arm, Arm) else False:
            raise ValueError("a capsule obstacle is for spatial arms; in the plane use "
                             "LinkClearanceTask with a circle")
        self.axis_end = check_vector(axis_end, "axis_end", 3)
        super().__init__(arm, ends, centre, radius, link_radius, link, names, name, q_ref)
        self.outputs = (self.chain.joints[2],)

    def _axis(self) -> tuple[np.ndarray, float]:
        ab = self.axis_end - self.centre
        n = float(np.linalg.norm(ab))
        if n < 1e-9:
            raise ValueError("the capsule's axis_end is its centre: give a segment (or use "
                             "LinkClearanceTask for a sphere)")
        return ab / n, n

    def _lines(self, q: np.ndarray):
        """The feet of the common normal: ``(A, u, s_obstacle, t_link, n, distance)``."""
        a, _ = self._axis()
        A, u = (lambda P: (P[0], (P[1] - P[0]) / self.length))(self.ends_at(q))
        w0 = self.centre - A
        b, d1, e1 = float(a @ u), float(a @ w0), float(u @ w0)
        den = 1.0 - b * b
        if den < 1e-12:
            raise ValueError(f"link {list(self.ends)} is parallel to the capsule's axis: the "
                             f"common normal of the distance chain is undefined")
        s, t = (b * e1 - d1) / den, (e1 - b * d1) / den
        n = np.cross(a, u) / math.sqrt(den)
        return A, u, s, t, n, float((A + t * u - self.centre - s * a) @ n)

    def _make_chain(self, q_ref: np.ndarray, names) -> OpenChain:
        a, _ = self._axis()
        names = _task_joints(names, ("so", "ro", "pr", "al", "spin", "sl"), self.name,
                             False, "capsule clearance task")
        _, u, _, _, n, dist = self._lines(q_ref)
        #: the side of the obstacle's axis the link is on: the common normal's sign
        self._side = 1.0 if dist >= 0 else -1.0
        return line_distance_chain(self.centre, a, self.radius + self.link_radius,
                                   self._side * n, u, names)

    def __repr__(self) -> str:
        return (f"CapsuleClearanceTask({self.arm.name!r}, {list(self.ends)}, centre="
                f"{self.centre.tolist()}, axis_end={self.axis_end.tolist()}, radius="
                f"{self.radius}, link_radius={self.link_radius}, name={self.name!r})")

    def witness(self, q_arm, clamp: bool = True) -> float:
        """The parameter ``t`` of the link's closest point to the obstacle's axis: the
        segments' (clamped, :func:`segment_segment_closest`) or the lines' (not).

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> bar = CapsuleClearanceTask(panda_arm(), ("elbow", "wrist"), [0.4, -0.3, 0.5], 0.1,
        ...                            [0.4, 0.3, 0.5])
        >>> round(bar.witness(bar.arm.home_configuration()), 6)    # 71 % along the forearm
        0.710659
        """
        q = self.arm.check_q(q_arm)
        if not clamp:
            return self._lines(q)[3] / self.length
        P = self.ends_at(q)
        return segment_segment_closest(self.centre, self.axis_end, P[0], P[1])[2]

    def values(self, q_arm) -> np.ndarray:
        """The virtual joints' displacements read off the arm (the closed chain's).

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> rod = CapsuleClearanceTask(panda_arm(), ("elbow", "wrist"), [0.5, 0.0, 0.2], 0.05,
        ...                            [0.5, 0.0, 0.9])
        >>> v = rod.values(rod.arm.home_configuration())   # the reference: angles zero
        >>> bool(np.allclose(v[[1, 3, 4]], 0))
        True
        """
        q = self.arm.check_q(q_arm)
        A, u, s, t, n, dist = self._lines(q)
        S = self.chain.home_screws
        a, e0, u0 = S[0, 3:], S[2, 3:], -S[5, 3:]
        n = self._side * n
        ro = _angle_about(a, e0, n)
        R1 = _rotation(a, ro)
        al = _angle_about(n, R1 @ u0, u)
        R2 = R1 @ _rotation(e0, al)
        R_end = self.arm.link_pose(q, self.link, self.point_frame)[:3, :3]
        spin = _angle_about(u0, e0, R2.T @ R_end @ e0)
        return np.array([s, ro, self._side * dist - self.radius - self.link_radius, al,
                         spin, t])

    def measure(self, q_arm) -> float:
        """The clearance of the link from the capsule (m): the segments' distance minus
        both radii.

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> top = CapsuleClearanceTask(panda_arm(), ("elbow", "wrist"), [0.0, -0.3, 1.233],
        ...                            0.1, [0.0, 0.3, 1.233])
        >>> round(top.measure(np.zeros(7)), 12)    # 0.2 m above the wrist, minus 0.1
        0.1
        """
        P = self.ends_at(q_arm)
        d = segment_segment_closest(self.centre, self.axis_end, P[0], P[1])[0]
        return d - self.radius - self.link_radius


class JointLimitMargin:
    """A secondary task: the margin of one joint from its lower or upper limit.

    ``margin = q_j - lower`` (``side="lower"``) or ``upper - q_j`` (``"upper"``), in
    rad or m; its rate is ``sign * q_dot_j`` with :attr:`sign` ``+1`` or ``-1``.

    **The degenerate virtual chain.** A virtual chain that watched this margin
    would join the two links of joint ``j`` with one virtual joint on the same axis;
    that two-joint circuit gives ``lambda`` circulation equations of rank 1 (the
    virtual joint's rate equals ``q_dot_j``), so it is no Assur chain (properties b
    and c of Sec. 3.3 fail: it adds ``lambda - 1`` dependent rows to ``N``). The
    margin needs no chain: it *is* the joint's displacement, offset by the limit.
    The paper's method then treats it as Sec. 4.1 treats the redundancy of model 1,
    "choose a secondary joint of the robot and impose on it a movement": while the
    margin is watched (the model without it), ``j`` is a secondary and the margin
    is read off ``q_j``; when it must be held (the model with it), ``j`` becomes a
    primary whose rate ``q_dot_j = sign * margin_dot`` is imposed, for instance by
    the quintic of Sec. 5 written for the margin. So this task adds no circuit
    and no joint to :class:`TaskMechanism`; naming it among the primaries names
    joint ``j`` (:attr:`outputs`).

    Parameters
    ----------
    arm : Arm
        It must have :attr:`~p3rlib.arms.arm.Arm.limits`, unless ``limit`` is given.
    joint : str
        A joint of ``arm``.
    side : {"lower", "upper"}
    limit : float, optional
        The limit (default: the arm's).
    name : str, optional
        Default ``"<joint>_<side>"``.

    Examples
    --------
    >>> from p3rlib.arms.catalog import panda_arm
    >>> m = JointLimitMargin(panda_arm(), "j4", "upper")
    >>> m.name, m.outputs, m.sign, m.limit
    ('j4_upper', ('j4',), -1.0, -0.0698)
    >>> round(m.measure([0, 0, 0, -1.0, 0, 1.5, 0]), 12)     # -0.0698 - (-1.0)
    0.9302
    """

    def __init__(self, arm: Arm, joint: str, side: str = "lower", limit: float | None = None,
                 name: str | None = None):
        self.arm = _check_arm(arm)
        if joint not in arm.joints:
            raise ValueError(f"joint {describe_value(joint)} is not a joint of arm "
                             f"{arm.name!r}: {list(arm.joints)}")
        if side not in ("lower", "upper"):
            raise ValueError(f"side must be 'lower' or 'upper', got {describe_value(side)}")
        self.joint = joint
        self.side = side
        self.index = arm.joints.index(joint)
        if limit is None:
            col = 1 if side == "upper" else 0
            if arm.limits is None or not math.isfinite(arm.limits[self.index, col]):
                raise ValueError(f"joint {joint!r} of arm {arm.name!r} has no finite {side} "
                                 f"limit: give limit=")
            limit = float(arm.limits[self.index, col])
        self.limit = check_scalar(limit, "limit")
        self.name = _task_name(f"{joint}_{side}" if name is None else name)
        #: ``+1`` for a lower limit, ``-1`` for an upper one: margin rate = sign * q_dot_j
        self.sign = 1.0 if side == "lower" else -1.0
        self.joints: tuple[str, ...] = ()
        self.outputs: tuple[str, ...] = (joint,)

    def __repr__(self) -> str:
        return f"JointLimitMargin({self.arm.name!r}, {self.joint!r}, {self.side!r})"

    def circuit(self) -> None:
        """No circuit: the margin is read off its joint (see the class docstring).

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> JointLimitMargin(panda_arm(), "j1").circuit() is None
        True
        """
        return None

    def values(self, q_arm) -> np.ndarray:
        """No virtual joints: an empty array.

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> JointLimitMargin(panda_arm(), "j1").values(np.zeros(7))
        array([], dtype=float64)
        """
        self.arm.check_q(q_arm)
        return np.zeros(0)

    def measure(self, q_arm) -> float:
        """The margin ``sign * (q_j - limit)`` (rad or m; negative beyond the limit).

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> round(JointLimitMargin(panda_arm(), "j1").measure(np.zeros(7)), 12)
        2.8973
        """
        q = self.arm.check_q(q_arm)
        return float(self.sign * (q[self.index] - self.limit))

    def joint_rate(self, margin_rate: float) -> float:
        """The rate of the joint that imposes ``margin_rate``: ``sign * margin_rate``.

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> JointLimitMargin(panda_arm(), "j4", "upper").joint_rate(0.5)
        -0.5
        """
        return self.sign * check_scalar(margin_rate, "margin_rate")


_TASK_TYPES = (ToolTask, ClearanceTask, JointLimitMargin)


class TaskMechanism(ClosedMechanism):
    """An arm closed by its main task and secondary tasks: the paper's mechanism.

    One circuit per virtual chain: the main task's first (arm out to the tool, back
    along the PPR / 3P3R chain), then each secondary task that has a chain. The joint
    vector is, by default, the arm's joints, then each secondary task's virtual
    joints, then the main task's: the order of Eq. (9). Everything of
    :class:`~p3rlib.kinematics.chains.ClosedMechanism` works (``network_matrix``,
    ``closure_error``, ``close``, ``model``); primaries may be given by task name,
    which stands for the task's :attr:`outputs` (the whole pose for the main task,
    the clearance for a clearance task, the joint for a margin).

    Parameters
    ----------
    main : ToolTask
    secondaries : sequence of ClearanceTask or JointLimitMargin
    joint_order : sequence of str, optional
        Another order of the joint vector (a permutation).

    Examples
    --------
    The P3R of the paper with its two virtual chains (Fig. 2):

    >>> from p3rlib.arms.catalog import p3r_arm
    >>> arm = p3r_arm()
    >>> mech = TaskMechanism(ToolTask(arm), [ClearanceTask(arm, "elbow", (2.1, 3.5), 0.8,
    ...                                                    names=("rz1", "pr", "rz2"))])
    >>> mech.joint_names
    ('A', 'B', 'C', 'D', 'rz1', 'pr', 'rz2', 'px', 'py', 'rz')
    >>> mech.network_matrix(mech.configuration([0.5, 1.2, -0.8, 0.3])).shape
    (6, 10)
    >>> mech.resolve(["tool", "A"])
    ('px', 'py', 'rz', 'A')
    """

    def __init__(self, main: ToolTask, secondaries: Sequence = (),
                 joint_order: Sequence[str] | None = None):
        if not isinstance(main, ToolTask):
            raise ValueError(f"main must be a ToolTask, got {type(main).__name__}")
        if isinstance(secondaries, _TASK_TYPES) or not isinstance(secondaries, Sequence):
            raise ValueError("secondaries must be a sequence of tasks, got "
                             f"{type(secondaries).__name__}")
        for i, t in enumerate(secondaries):
            if not isinstance(t, (ClearanceTask, JointLimitMargin)):
                raise ValueError(f"secondaries[{i}] must be a ClearanceTask or a "
                                 f"JointLimitMargin, got {type(t).__name__}")
            if t.arm is not main.arm:
                raise ValueError(f"secondary task {t.name!r} was built for arm "
                                 f"{t.arm.name!r}, not for the main task's arm "
                                 f"{main.arm.name!r} (the same Arm object)")
        arm = main.arm
        tasks = (main, *secondaries)
        seen: dict[str, str] = {}
        for t in tasks:
            if t.name in {u.name for u in tasks if u is not t}:
                raise ValueError(f"two tasks are named {t.name!r}; give each a name=")
            if t.name in arm.joints:
                raise ValueError(f"task {t.name!r} has the name of a joint of the arm")
            for j in t.joints:
                if j in arm.joints:
                    raise ValueError(f"joint {j!r} of task {t.name!r} has the name of a joint "
                                     f"of the arm {list(arm.joints)}")
                if j in seen:
                    raise ValueError(f"joint {j!r} of task {t.name!r} is also a joint of "
                                     f"task {seen[j]!r}; give the tasks different names=")
                seen[j] = t.name
        circuits = [t.circuit() for t in tasks if t.circuit() is not None]
        if joint_order is None:
            joint_order = (*arm.joints, *(j for t in secondaries for j in t.joints),
                           *main.joints)
        super().__init__(circuits, joint_order=joint_order)
        self.arm: Arm = arm
        self.main: ToolTask = main
        self.secondaries: tuple = tuple(secondaries)
        self.tasks: dict = {t.name: t for t in tasks}
        #: positions of the arm's joints in the joint vector
        self.arm_index: np.ndarray = self.index(arm.joints)

    def __repr__(self) -> str:
        return (f"TaskMechanism({self.arm.name!r}, tasks={list(self.tasks)}, "
                f"{len(self.joint_names)} joints, {len(self.circuits)} circuits)")

    @property
    def primary_count(self) -> int:
        """How many primaries a model needs: joints minus circulation equations.

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> arm = panda_arm()
        >>> TaskMechanism(ToolTask(arm)).primary_count      # 13 joints - 6 equations
        7
        """
        return len(self.joint_names) - self.lam * len(self.circuits)

    def resolve(self, names: Sequence[str]) -> tuple[str, ...]:
        """Joint names for ``names``: a task's name stands for its outputs.

        Raises ``ValueError`` naming an unknown name, and listing the joints and
        tasks there are.

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> arm = panda_arm()
        >>> mech = TaskMechanism(ToolTask(arm), [JointLimitMargin(arm, "j4", "upper")])
        >>> mech.resolve(["tool", "j4_upper"])
        ('px', 'py', 'pz', 'rx', 'ry', 'rz', 'j4')
        """
        names = names_tuple(names, "primaries", unique=False, allow_empty=True)
        out = []
        for n in names:
            if n in self.tasks:
                out.extend(self.tasks[n].outputs)
            elif n in self._index:
                out.append(n)
            else:
                raise PrimaryChoiceError(f"unknown joint or task {n!r}; joints are "
                                         f"{list(self.joint_names)}, tasks {list(self.tasks)}")
        return tuple(out)

    def model(self, primaries: Sequence[str], length: float | None = None) -> DaviesModel:
        """The Davies split for ``primaries`` (joint or task names).

        ``length`` (default: the arm's :attr:`~p3rlib.arms.arm.Arm.length`) makes its
        singularity test unit-free, and its moments are taken about the centroid of
        the secondaries' revolute axes (:data:`MOMENTS`), so that it is frame-free too:
        moving the world origin does not change it. Raises
        :class:`~p3rlib.kinematics.davies.PrimaryChoiceError` when the count is wrong,
        saying how many are needed.

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> arm = panda_arm()
        >>> mech = TaskMechanism(ToolTask(arm))
        >>> mech.model(["tool", "j3"]).secondaries
        ('j1', 'j2', 'j4', 'j5', 'j6', 'j7')
        >>> mech.model(["tool"])
        Traceback (most recent call last):
        ...
        p3rlib.kinematics.davies.PrimaryChoiceError: 6 primaries given (px, py, pz, rx, \
ry, rz), but this mechanism needs 7: 13 joints - 6 circulation equations (1 circuits x 6)
        """
        joints = self.resolve(primaries)
        if len(set(joints)) != len(joints):
            twice = sorted({j for j in joints if joints.count(j) > 1})
            raise PrimaryChoiceError(f"primaries name joints {twice} more than once "
                                     f"(a task name stands for {self._outputs_text()})")
        need = self.primary_count
        if len(joints) != need:
            raise PrimaryChoiceError(
                f"{len(joints)} primaries given ({', '.join(joints)}), but this mechanism "
                f"needs {need}: {len(self.joint_names)} joints - {self.lam * len(self.circuits)}"
                f" circulation equations ({len(self.circuits)} circuits x {self.lam})")
        return super().model(joints, self.arm.length if length is None else length,
                             moments=MOMENTS)

    def _outputs_text(self) -> str:
        return ", ".join(f"{n}: {list(t.outputs)}" for n, t in self.tasks.items())

    def configuration(self, q_arm) -> np.ndarray:
        """The full joint vector of arm displacements ``q_arm``: every virtual joint read
        off the arm, so that every circuit closes.

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> arm = panda_arm()
        >>> mech = TaskMechanism(ToolTask(arm), [ClearanceTask(arm, "elbow", [0.5, 0, 0.6],
        ...                                                    0.1)])
        >>> q = mech.configuration([0.1, 0.2, 0.3, -1.4, 0.5, 1.6, 0.7])
        >>> float(np.abs(mech.closure_error(q)).max()) < 1e-12
        True
        """
        qa = self.arm.check_q(q_arm)
        q = np.zeros(len(self.joint_names))
        q[self.arm_index] = qa
        for t in self.tasks.values():
            if t.joints:
                q[self.index(t.joints)] = t.values(qa)
        return q

    def arm_q(self, q) -> np.ndarray:
        """The arm's displacements in the joint vector ``q``.

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> mech = TaskMechanism(ToolTask(panda_arm()))
        >>> mech.arm_q(mech.configuration(np.full(7, 0.1)))
        array([0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1])
        """
        return self._q(q)[self.arm_index]

    def task_values(self, q) -> dict[str, np.ndarray]:
        """Each task's outputs as the joint vector ``q`` holds them (its virtual joints,
        or the joint of a margin expressed as the margin).

        Examples
        --------
        >>> from p3rlib.arms.catalog import panda_arm
        >>> arm = panda_arm()
        >>> mech = TaskMechanism(ToolTask(arm), [JointLimitMargin(arm, "j1")])
        >>> np.round(mech.task_values(mech.configuration(np.zeros(7)))["j1_lower"], 4)
        array([2.8973])
        """
        q = self._q(q)
        out = {}
        for n, t in self.tasks.items():
            v = q[self.index(t.outputs)]
            if isinstance(t, JointLimitMargin):
                v = t.sign * (v - t.limit)
            out[n] = v
        return out
