"""Arms with published kinematics: the Franka Emika Panda, and the paper's P3R.

The Panda's home screws are *computed* from its manufacturer's modified
Denavit-Hartenberg table (:func:`arm_from_modified_dh`), never typed in: at the home
configuration the axis of joint ``i`` is the z axis of DH frame ``i``, through that
frame's origin ``p_i``, so its screw is ``[z_i; p_i x z_i]`` (Eq. 2 with pitch 0).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from ..kinematics.screws import (
    check_scalar,
    check_vector,
    describe_value,
    exp_twist,
    planar_prismatic,
    planar_revolute,
)
from .arm import Arm, LinkPoint

__all__ = [
    "PANDA_DH",
    "PANDA_FLANGE",
    "PANDA_LIMITS",
    "modified_dh_transform",
    "dh_forward_kinematics",
    "dh_frames",
    "arm_from_modified_dh",
    "panda_arm",
    "p3r_arm",
]

#: The Panda's kinematic parameters ``(a, d, alpha)`` of joints 1 to 7 in m, m, rad:
#: Craig's modified Denavit-Hartenberg convention (joint ``i``'s frame is
#: ``RotX(alpha) TransX(a) RotZ(theta_i) TransZ(d)`` from frame ``i - 1``), as in
#: the table "Denavit-Hartenberg parameters" of Franka Emika's *Franka Control
#: Interface (FCI) documentation*, page "Robot and interface specifications". Typed
#: from our knowledge of that published table; nothing was downloaded.
PANDA_DH: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
)
#: The flange row of the same table: ``(a, d, alpha) = (0, 0.107, 0)``, theta fixed at 0.
PANDA_FLANGE: tuple[float, float, float] = (0.0, 0.107, 0.0)
#: Joint position limits ``(q_min, q_max)`` in rad of the same documentation (the
#: "Limits for Panda" table of the page above), joints 1 to 7.
PANDA_LIMITS: tuple[tuple[float, float], ...] = (
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
)


def modified_dh_transform(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    """One row of a modified (Craig) DH table: ``RotX(alpha) TransX(a) RotZ(theta) TransZ(d)``.

    Parameters
    ----------
    a, d : float
        Link length and offset (m).
    alpha, theta : float
        Link twist and joint angle (rad).

    Returns
    -------
    numpy.ndarray, shape (4, 4)

    Examples
    --------
    >>> np.round(modified_dh_transform(1.0, 2.0, np.pi / 2, 0.0), 12) + 0.0
    array([[ 1.,  0.,  0.,  1.],
           [ 0.,  0., -1., -2.],
           [ 0.,  1.,  0.,  0.],
           [ 0.,  0.,  0.,  1.]])
    """
    a, d = check_scalar(a, "a"), check_scalar(d, "d")
    alpha, theta = check_scalar(alpha, "alpha"), check_scalar(theta, "theta")
    ca, sa = math.cos(alpha), math.sin(alpha)
    ct, st = math.cos(theta), math.sin(theta)
    return np.array([
        [ct, -st, 0.0, a],
        [st * ca, ct * ca, -sa, -d * sa],
        [st * sa, ct * sa, ca, d * ca],
        [0.0, 0.0, 0.0, 1.0],
    ])


def _table(table) -> np.ndarray:
    try:
        t = np.asarray(table, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"table must be rows (a, d, alpha) of numbers, "
                         f"got {describe_value(table)}") from None
    if t.ndim != 2 or t.shape[1] != 3 or t.shape[0] == 0:
        raise ValueError(f"table must have shape (n, 3): one row (a, d, alpha) per joint, "
                         f"got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("table must be finite")
    return t


def dh_frames(table, q, flange=None) -> list[np.ndarray]:
    """Base-frame poses of DH frames ``1 .. n`` (and the flange), by plain matrix products.

    Parameters
    ----------
    table : array_like, shape (n, 3)
        Rows ``(a, d, alpha)`` of a modified DH table (m, m, rad), revolute joints.
    q : array_like, shape (n,)
        Joint angles (rad), added to ``theta``.
    flange : (a, d, alpha), optional
        A last fixed row (theta = 0).

    Returns
    -------
    list of numpy.ndarray, shape (4, 4)
        ``n`` frames, then the flange's when it is given.

    Examples
    --------
    >>> frames = dh_frames(PANDA_DH, np.zeros(7), PANDA_FLANGE)
    >>> np.round(frames[3][:3, 3], 4) + 0.0     # frame 4 at the elbow
    array([0.0825, 0.    , 0.649 ])
    """
    t = _table(table)
    q = check_vector(q, "q", t.shape[0])
    T = np.eye(4)
    out = []
    rows = [*zip(t, q, strict=True)]
    if flange is not None:
        rows.append((check_vector(flange, "flange", 3), 0.0))
    with np.errstate(over="ignore", invalid="ignore"):
        for k, ((a, d, alpha), th) in enumerate(rows):
            T = T @ modified_dh_transform(a, d, alpha, th)
            if not np.all(np.isfinite(T)):
                what = "the flange row" if k == t.shape[0] else f"row {k} of table"
                raise ValueError(f"{what} ({a:g}, {d:g}, {alpha:g}) takes the frame out of "
                                 f"the range of floats (its position overflows)")
            out.append(T)
    return out


def dh_forward_kinematics(table, q, flange=None) -> np.ndarray:
    """Tool pose from a modified DH table, the product of its rows (the test oracle).

    Examples
    --------
    >>> np.round(dh_forward_kinematics(PANDA_DH, np.zeros(7), PANDA_FLANGE), 4) + 0.0
    array([[ 1.   ,  0.   ,  0.   ,  0.088],
           [ 0.   , -1.   ,  0.   ,  0.   ],
           [ 0.   ,  0.   , -1.   ,  0.926],
           [ 0.   ,  0.   ,  0.   ,  1.   ]])
    """
    return dh_frames(table, q, flange)[-1]


def arm_from_modified_dh(table, flange=None, *, joints: Sequence[str] | None = None,
                         limits=None, points: Mapping[str, tuple] | None = None,
                         name: str = "arm", length: float | None = None) -> Arm:
    """An all-revolute :class:`Arm` from a modified DH table: home screws computed.

    At ``q = 0`` the axis of joint ``i`` is the z axis ``z_i`` of DH frame ``i``,
    through its origin ``p_i``, so its home screw is ``[z_i; p_i x z_i]``; the home
    tool pose is the flange frame (frame ``n`` without a flange).

    Parameters
    ----------
    table : array_like, shape (n, 3)
        Rows ``(a, d, alpha)`` (m, m, rad).
    flange : (a, d, alpha), optional
    joints : sequence of str, optional
        Default ``j1 .. jn``.
    limits : array_like, shape (n, 2), optional
    points : mapping name -> (frame, offset), optional
        Named points: ``frame`` ``k`` (1..n) is DH frame ``k``, the point is at
        ``offset`` (m, in that frame, default its origin) and rides on link ``k``.
    name : str
    length : float, optional
        See :class:`Arm`.

    Examples
    --------
    A planar-looking 2R arm in space (both axes along z):

    >>> arm = arm_from_modified_dh([[0, 0, 0], [1.0, 0, 0]], [0.5, 0, 0])
    >>> arm.home_screws
    array([[ 0.,  0.,  1.,  0.,  0.,  0.],
           [ 0.,  0.,  1.,  0., -1.,  0.]])
    >>> arm.tool_pose([0.0, 0.0])[:3, 3]
    array([1.5, 0. , 0. ])
    """
    t = _table(table)
    n = t.shape[0]
    frames = dh_frames(t, np.zeros(n), flange)
    S = []
    for T in frames[:n]:
        z, p = T[:3, 2], T[:3, 3]
        S.append(np.concatenate([z, np.cross(p, z)]))
    M = frames[-1]
    joints = tuple(f"j{i + 1}" for i in range(n)) if joints is None else joints
    pts = {}
    for pname, spec in (points or {}).items():
        if not (isinstance(spec, (tuple, list)) and len(spec) in (1, 2)):
            raise ValueError(f"point {pname!r} must be (frame,) or (frame, offset), "
                             f"got {describe_value(spec)}")
        k = spec[0]
        if isinstance(k, (bool, np.bool_)) or not isinstance(k, (int, np.integer)) \
                or not 1 <= k <= n:
            raise ValueError(f"point {pname!r}: frame must be an integer in 1..{n}, "
                             f"got {describe_value(k)}")
        off = check_vector(spec[1] if len(spec) == 2 else (0.0, 0.0, 0.0),
                           f"offset of point {pname!r}", 3)
        T = frames[k - 1]
        pts[pname] = LinkPoint(int(k), T[:3, :3] @ off + T[:3, 3])
    return Arm(joints, ("R",) * n, np.array(S), M, limits=limits, points=pts, name=name,
               length=length)


def panda_arm() -> Arm:
    """The Franka Emika Panda: 7 revolute joints ``j1 .. j7`` from Franka's DH table.

    Kinematic parameters: :data:`PANDA_DH` and :data:`PANDA_FLANGE`, the
    "Denavit-Hartenberg parameters" table of Franka Emika's *Franka Control
    Interface (FCI) documentation* ("Robot and interface specifications"), modified
    (Craig) convention; joint limits :data:`PANDA_LIMITS` from the same page. The
    tool frame is the flange (no hand). Written from our knowledge of the published
    table, without downloading it.

    Points: ``"elbow"``, the origin of DH frame 4 (on the axis of joint 4, home
    ``(0.0825, 0, 0.649)`` m), riding on link 3; ``"wrist"``, the origin of DH frame
    6 (where the axes of joints 5 and 6 meet, home ``(0, 0, 1.033)`` m), riding on
    link 5.

    Examples
    --------
    >>> arm = panda_arm()
    >>> arm.n, round(arm.length, 4)
    (7, 1.3211)
    >>> np.round(arm.tool_pose(np.zeros(7))[:3, 3], 4) + 0.0
    array([0.088, 0.   , 0.926])
    """
    arm = arm_from_modified_dh(PANDA_DH, PANDA_FLANGE, limits=PANDA_LIMITS,
                               points={"elbow": (4,), "wrist": (6,)}, name="panda")
    # both points are on an axis that does not move them (joint 4, joint 6): they ride
    # on the link before it, which keeps their circuits one joint shorter
    pts = {"elbow": LinkPoint(3, arm.points["elbow"].home),
           "wrist": LinkPoint(5, arm.points["wrist"].home)}
    return Arm(arm.joints, arm.kinds, arm.home_screws, arm.home_pose, limits=arm.limits,
               points=pts, name="panda")


def p3r_arm(links=(2.0, 2.0, 1.0)) -> Arm:
    """The paper's P3R (Sec. 6, Fig. 2) as a planar :class:`Arm`: joints ``A B C D``.

    ``A`` is a carriage along the base x axis (prismatic ``[0, 1, 0]``), ``B``,
    ``C``, ``D`` revolutes about z at ``(0, 0)``, ``(L1, 0)``, ``(L1 + L2, 0)`` at
    home; the tool is at ``(L1 + L2 + L3, 0)`` and the ``"elbow"`` (joint ``C``)
    rides on link 2. Planar screws, as :class:`p3rlib.p3r.robot.P3R` uses; the paper
    gives no joint limits.

    Parameters
    ----------
    links : 3 floats
        Lengths B-C, C-D and D-tool (m); the paper's are 2, 2, 1.

    Examples
    --------
    >>> arm = p3r_arm()
    >>> arm.home_screws + 0.0
    array([[ 0.,  1.,  0.],
           [ 1.,  0.,  0.],
           [ 1.,  0., -2.],
           [ 1.,  0., -4.]])
    >>> arm.length
    5.0
    """
    L = check_vector(links, "links", 3)
    if np.any(L <= 0):
        raise ValueError(f"links must be positive lengths in m, got {L.tolist()}")
    L1, L2, L3 = (float(x) for x in L)
    S = [planar_prismatic([1.0, 0.0]), planar_revolute([0.0, 0.0]),
         planar_revolute([L1, 0.0]), planar_revolute([L1 + L2, 0.0])]
    M = exp_twist(planar_prismatic([1.0, 0.0]), L1 + L2 + L3)
    return Arm(("A", "B", "C", "D"), ("P", "R", "R", "R"), S, M,
               points={"elbow": LinkPoint(2, [L1, 0.0])}, name="p3r")
