"""A redundant arm described by its joint screws at the home pose (product of exponentials).

An :class:`Arm` is a serial chain of revolute (``"R"``) and prismatic (``"P"``)
joints given, as in the paper (Sec. 3.1, Eq. 2), by the normalized screw of each
joint when every displacement is zero, plus the home pose ``M`` of its tool frame.
Forward kinematics is the product of exponentials
``T(q) = exp([S_1] q_1) ... exp([S_n] q_n) M``, and the space Jacobian's columns are
the joints' current screws: both come from
:class:`~p3rlib.kinematics.chains.OpenChain`, the kinematics core, not a second
implementation.

Screws follow the library's convention (:mod:`p3rlib.kinematics.screws`): ``[omega;
v_O]``, the angular part first. **A planar arm uses planar screws**, 3-vectors
``[omega_z; v_x; v_y]`` with a 3x3 home pose, and not spatial screws about z: its
mechanisms then have 3 rows per circuit, like the P3R's network matrix of Eq. (9)
(6 x 10), so the P3R is an instance (:func:`~p3rlib.arms.catalog.p3r_arm`). With
spatial screws about z, each circuit would add three rows that are identically zero
and every ``N_s`` would be singular.

Named points (an elbow, a wrist) ride on a link: link ``k`` is the one moved by the
first ``k`` joints (link 0 is the base). They are what the secondary tasks of
:mod:`p3rlib.arms.tasks` watch.
"""

from __future__ import annotations

import math
import types
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..kinematics.chains import OpenChain
from ..kinematics.graph import names_tuple
from ..kinematics.screws import check_scalar, check_vector, describe_value

__all__ = ["LinkPoint", "Arm", "rigid_pose"]

_UNIT_TOL = 1e-9  # how far a normalized screw may be from unit length / zero pitch


@dataclass(frozen=True, eq=False)
class LinkPoint:
    """A point fixed on one link of an arm.

    Parameters
    ----------
    link : int
        The link it rides on: ``k`` is the link moved by the first ``k`` joints
        (``0`` the base, ``n`` the tool link).
    home : array_like, shape (2,) or (3,)
        Its position in the base frame when every joint displacement is zero (m).

    Examples
    --------
    >>> LinkPoint(2, [2.0, 0.0])
    LinkPoint(link=2, home=[2.0, 0.0])
    """

    link: int
    home: np.ndarray

    def __post_init__(self):
        if isinstance(self.link, (bool, np.bool_)) or not isinstance(self.link,
                                                                      (int, np.integer)):
            raise ValueError(f"link must be an integer link number (0 = base), "
                             f"got {describe_value(self.link)}")
        if self.link < 0:
            raise ValueError(f"link must be >= 0 (0 = base), got {self.link}")
        home = check_vector(self.home, "home", (2, 3)).copy()
        home.setflags(write=False)
        object.__setattr__(self, "link", int(self.link))
        object.__setattr__(self, "home", home)

    def __repr__(self) -> str:
        return f"LinkPoint(link={self.link}, home={self.home.tolist()})"


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Arm:
    """A serial arm of revolute and prismatic joints, by its home screws (PoE).

    Parameters
    ----------
    joints : sequence of str
        Joint names, base outwards.
    kinds : sequence of str
        ``"R"`` or ``"P"`` for each joint.
    home_screws : array_like, shape (n, 6) or (n, 3)
        Normalized screw of each joint at the home pose, in the base frame:
        ``[omega; v_O]`` in space, ``[omega_z; v_x; v_y]`` in the plane. A revolute
        screw has ``|omega| = 1`` and zero pitch, a prismatic one ``omega = 0`` and
        ``|v| = 1``.
    home_pose : array_like, shape (4, 4) or (3, 3)
        Tool frame at the home pose (a rigid homogeneous matrix).
    limits : array_like, shape (n, 2), optional
        ``(lower, upper)`` of each joint, rad or m; ``-inf``/``inf`` for none.
    points : mapping str -> LinkPoint or (link, home), optional
        Named points on the links; ``link`` may also be the name of the joint that
        moves the link (``"j3"`` for link 3).
    name : str
        The arm's name, for messages.
    length : float, optional
        Characteristic length (m) of the unit-free singularity test
        (:class:`~p3rlib.kinematics.davies.DaviesModel`). Default: the length of
        the arm along its links at home, the polyline from the base origin through
        each revolute axis (its point nearest the previous one) to the tool origin;
        for the P3R it is the sum of the link lengths, ``2 + 2 + 1 = 5`` m.

    Raises
    ------
    ValueError
        Naming the joint or field: wrong shapes, non-finite values, a screw that is
        not normalized for its kind, a pose that is not rigid, limits with
        ``lower >= upper``, a point of the wrong dimension or on a missing link.

    Examples
    --------
    A planar 2R arm with links of 1 m and 0.5 m:

    >>> arm = Arm(("j1", "j2"), ("R", "R"), [[1, 0, 0], [1, 0, -1]],
    ...           [[1, 0, 1.5], [0, 1, 0], [0, 0, 1]], points={"elbow": (1, [1.0, 0.0])})
    >>> np.round(arm.tool_pose([np.pi / 2, 0.0]), 12) + 0.0
    array([[ 0. , -1. ,  0. ],
           [ 1. ,  0. ,  1.5],
           [ 0. ,  0. ,  1. ]])
    >>> np.round(arm.point([np.pi / 2, 0.0], "elbow"), 12) + 0.0
    array([0., 1.])
    >>> arm.length
    1.5
    """

    joints: tuple[str, ...]
    kinds: tuple[str, ...]
    home_screws: np.ndarray
    home_pose: np.ndarray
    limits: np.ndarray | None = None
    points: Mapping[str, LinkPoint] = field(default_factory=dict)
    name: str = "arm"
    length: float | None = None

    def __post_init__(self):
        joints = names_tuple(self.joints, "joints")
        kinds = names_tuple(self.kinds, "kinds", unique=False)
        if len(kinds) != len(joints):
            raise ValueError(f"kinds needs one entry per joint ({len(joints)}), got {len(kinds)}")
        bad = [(j, k) for j, k in zip(joints, kinds, strict=True) if k not in ("R", "P")]
        if bad:
            raise ValueError(f"joint {bad[0][0]!r}: kind must be 'R' or 'P', got {bad[0][1]!r}")
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {describe_value(self.name)}")
        # OpenChain checks shapes, finiteness and the rigid home pose
        chain = OpenChain(joints, self.home_screws, self.home_pose, kinds)
        S = chain.home_screws
        for j, k, s in zip(joints, kinds, S, strict=True):
            _check_normalized(s, j, k)
        n = len(joints)
        limits = None
        if self.limits is not None:
            try:
                limits = np.asarray(self.limits, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"limits must be numbers of shape ({n}, 2), "
                                 f"got {describe_value(self.limits)}") from None
            if limits.shape != (n, 2):
                raise ValueError(f"limits must have shape ({n}, 2) (lower, upper per joint), "
                                 f"got {limits.shape}")
            if np.isnan(limits).any():
                raise ValueError("limits must not be NaN")
            wrong = [joints[i] for i in np.flatnonzero(limits[:, 0] >= limits[:, 1])]
            if wrong:
                i = joints.index(wrong[0])
                raise ValueError(f"limits of joint {wrong[0]!r} must have lower < upper, "
                                 f"got {limits[i].tolist()}")
            limits = _frozen(limits)
        if not isinstance(self.points, Mapping):
            raise ValueError(f"points must be a mapping name -> (link, home), "
                             f"got {type(self.points).__name__}")
        dim = 2 if S.shape[1] == 3 else 3
        points = {}
        for pname, p in self.points.items():
            if not isinstance(pname, str) or not pname:
                raise ValueError(f"point names must be non-empty strings, got {pname!r}")
            if not isinstance(p, LinkPoint):
                if not (isinstance(p, (tuple, list)) and len(p) == 2):
                    raise ValueError(f"point {pname!r} must be a LinkPoint or (link, home), "
                                     f"got {describe_value(p)}")
                link, home = p
                if isinstance(link, str):
                    if link not in joints:
                        raise ValueError(f"point {pname!r} rides on the link of joint "
                                         f"{link!r}, which is not a joint of the arm "
                                         f"{list(joints)}")
                    link = joints.index(link) + 1
                try:
                    p = LinkPoint(link, home)
                except ValueError as e:
                    raise ValueError(f"point {pname!r}: {e}") from None
            if p.link > n:
                raise ValueError(f"point {pname!r} rides on link {p.link}, but the arm has "
                                 f"links 0..{n}")
            if p.home.size != dim:
                raise ValueError(f"point {pname!r} must have {dim} coordinates for a "
                                 f"{'planar' if dim == 2 else 'spatial'} arm, got {p.home.size}")
            points[pname] = p
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "kinds", kinds)
        object.__setattr__(self, "home_screws", _frozen(S))
        object.__setattr__(self, "home_pose", _frozen(chain.home_pose))
        object.__setattr__(self, "limits", limits)
        object.__setattr__(self, "points", types.MappingProxyType(points))
        if self.length is None:
            L = _polyline_length(S, kinds, chain.home_pose)
            if not L > 0:
                raise ValueError("the arm has no length along its links (no revolute axis away "
                                 "from the tool): give length=")
        else:
            L = check_scalar(self.length, "length", positive=True,
                             expected="a positive finite length in m")
        object.__setattr__(self, "length", float(L))
        self.__dict__["chain"] = chain

    def __repr__(self) -> str:
        return (f"Arm(name={self.name!r}, joints={list(self.joints)}, "
                f"kinds={''.join(self.kinds)!r}, {'planar' if self.planar else 'spatial'})")

    # -- sizes --------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of joints of the arm.

        Examples
        --------
        >>> Arm(("a",), ("P",), [[0, 1, 0]], np.eye(3), length=1.0).n
        1
        """
        return len(self.joints)

    @property
    def lam(self) -> int:
        """Screw dimension: 3 for a planar arm, 6 for a spatial one."""
        return self.home_screws.shape[1]

    @property
    def planar(self) -> bool:
        """Whether the arm moves in the plane (planar 3-component screws)."""
        return self.lam == 3

    @cached_property
    def chain(self) -> OpenChain:
        """The arm as one :class:`~p3rlib.kinematics.chains.OpenChain`, base to tool frame."""
        return OpenChain(self.joints, self.home_screws, self.home_pose, self.kinds)

    # -- kinematics ---------------------------------------------------------------------
    def check_q(self, q) -> np.ndarray:
        """``q`` as a float vector of one displacement per joint, else ``ValueError``.

        Examples
        --------
        >>> arm = Arm(("a", "b"), ("R", "R"), [[1, 0, 0], [1, 0, -1]], np.eye(3))
        >>> arm.check_q([0.1])
        Traceback (most recent call last):
        ...
        ValueError: q of arm 'arm' must have shape (2,) (one entry per joint ['a', 'b']), \
got shape (1,)
        """
        try:
            return check_vector(q, f"q of arm {self.name!r}", self.n)
        except ValueError as e:
            if "shape" in str(e):
                raise ValueError(f"{e}".replace(f"({self.n},)", f"({self.n},) (one entry per "
                                                f"joint {list(self.joints)})", 1)) from None
            raise

    def check_limits(self, q) -> np.ndarray:
        """``q`` checked against the joint limits; ``ValueError`` naming each joint outside.

        Examples
        --------
        >>> arm = Arm(("a", "b"), ("R", "R"), [[1, 0, 0], [1, 0, -1]], np.eye(3),
        ...           limits=[[-1, 1], [-1, 1]])
        >>> arm.check_limits([0.5, 1.5])
        Traceback (most recent call last):
        ...
        ValueError: q of arm 'arm' is outside the joint limits: b = 1.5 not in [-1, 1]
        """
        q = self.check_q(q)
        if self.limits is None:
            return q
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        out = np.flatnonzero((q < lo) | (q > hi))
        if out.size:
            parts = [f"{self.joints[i]} = {q[i]:.6g} not in [{lo[i]:.6g}, {hi[i]:.6g}]"
                     for i in out]
            raise ValueError(f"q of arm {self.name!r} is outside the joint limits: "
                             + "; ".join(parts))
        return q

    def tool_pose(self, q) -> np.ndarray:
        """Tool frame ``exp([S_1] q_1) ... exp([S_n] q_n) M`` (4x4, or 3x3 planar).

        Examples
        --------
        >>> arm = Arm(("a",), ("P",), [[0, 1, 0]], np.eye(3), length=1.0)
        >>> arm.tool_pose([0.25])[:2, 2]
        array([0.25, 0.  ])
        """
        return self.chain.pose(self.check_q(q))

    def link_pose(self, q, link: int, home_pose=None) -> np.ndarray:
        """Pose of a frame on ``link`` (the link moved by the first ``link`` joints).

        ``home_pose`` is that frame at the home configuration (default: the base
        frame's axes at the origin, i.e. the identity).

        Examples
        --------
        >>> arm = Arm(("a", "b"), ("R", "R"), [[1, 0, 0], [1, 0, -1]], np.eye(3))
        >>> np.round(arm.link_pose([np.pi, 0.0], 1), 12)[:2, :2] + 0.0
        array([[-1.,  0.],
               [ 0., -1.]])
        """
        q = self.check_q(q)
        k = self._link(link)
        d = self.home_pose.shape[0]
        M = np.eye(d) if home_pose is None else rigid_pose(home_pose, "home_pose", d)
        with np.errstate(over="ignore", invalid="ignore"):
            T = self.chain.transforms(q)[k] @ M
        return self.chain._finite(T, q, f"frame on link {k}")

    def point(self, q, name: str) -> np.ndarray:
        """Current position of the named point ``name`` (m).

        Examples
        --------
        >>> arm = Arm(("a", "b"), ("R", "R"), [[1, 0, 0], [1, 0, -1]], np.eye(3),
        ...           points={"elbow": ("a", [1.0, 0.0])})
        >>> np.round(arm.point([np.pi / 2, 0.3], "elbow"), 12) + 0.0
        array([0., 1.])
        """
        p = self.link_point(name)
        q = self.check_q(q)
        T = self.chain.transforms(q)[p.link]
        d = T.shape[0] - 1
        with np.errstate(over="ignore", invalid="ignore"):
            out = T[:d, :d] @ p.home + T[:d, d]
        return self.chain._finite(out, q, f"point {name!r}")

    def tool_poses(self, Q) -> np.ndarray:
        """:meth:`tool_pose` at each row of ``Q`` (shape (k, n), e.g. a run's ``arm_q``):
        (k, d, d), every joint's exponentials evaluated at once
        (:meth:`~p3rlib.kinematics.chains.OpenChain.stacked_transforms`).

        Examples
        --------
        >>> arm = Arm(("a",), ("P",), [[0, 1, 0]], np.eye(3), length=1.0)
        >>> arm.tool_poses([[0.25], [0.5]])[:, :2, 2].tolist()
        [[0.25, 0.0], [0.5, 0.0]]
        """
        return self.chain.stacked_transforms(Q)[:, -1] @ self.home_pose

    def point_path(self, Q, name: str) -> np.ndarray:
        """:meth:`point` ``name`` at each row of ``Q`` (shape (k, n)): (k, 2 or 3) (m).

        Examples
        --------
        >>> arm = Arm(("a", "b"), ("R", "R"), [[1, 0, 0], [1, 0, -1]], np.eye(3),
        ...           points={"elbow": ("a", [1.0, 0.0])})
        >>> np.round(arm.point_path([[0.0, 0.0], [np.pi / 2, 0.3]], "elbow"), 12) + 0.0
        array([[1., 0.],
               [0., 1.]])
        """
        p = self.link_point(name)
        T = self.chain.stacked_transforms(Q)[:, p.link]
        d = T.shape[-1] - 1
        return T[:, :d, :d] @ p.home + T[:, :d, d]

    def link_point(self, name: str) -> LinkPoint:
        """The :class:`LinkPoint` called ``name``, or a ``ValueError`` listing the points.

        Examples
        --------
        >>> Arm(("a",), ("P",), [[0, 1, 0]], np.eye(3), length=1.0).link_point("elbow")
        Traceback (most recent call last):
        ...
        ValueError: arm 'arm' has no point 'elbow'; its points are []
        """
        try:
            return self.points[name]
        except (KeyError, TypeError):
            raise ValueError(f"arm {self.name!r} has no point {name!r}; its points are "
                             f"{sorted(self.points)}") from None

    def screws(self, q) -> np.ndarray:
        """Current normalized screws of the joints in the base frame, shape (n, lambda).

        Examples
        --------
        >>> arm = Arm(("a", "b"), ("R", "R"), [[1, 0, 0], [1, 0, -1]], np.eye(3))
        >>> np.round(arm.screws([np.pi / 2, 0.0]), 12) + 0.0    # b's axis moved to (0, 1)
        array([[1., 0., 0.],
               [1., 1., 0.]])
        """
        return self.chain.screws(self.check_q(q))

    def space_jacobian(self, q) -> np.ndarray:
        """Space Jacobian ``J_s(q)``, shape (lambda, n): column ``i`` is joint ``i``'s screw
        ``Ad(exp([S_1] q_1) ... exp([S_i-1] q_i-1)) S_i``, so ``J_s q_dot`` is the tool twist
        ``[omega; v_O]`` in the base frame.

        Examples
        --------
        >>> arm = Arm(("a", "b"), ("R", "R"), [[1, 0, 0], [1, 0, -1]], np.eye(3))
        >>> arm.space_jacobian([0.0, 0.0])
        array([[ 1.,  1.],
               [ 0.,  0.],
               [ 0., -1.]])
        """
        return self.screws(q).T

    def home_configuration(self) -> np.ndarray:
        """A reference configuration: the middle of each joint's limits, 0 where a joint has
        no finite limits (the home pose for an arm without limits).

        Examples
        --------
        >>> Arm(("a", "b"), ("R", "R"), [[1, 0, 0], [1, 0, -1]], np.eye(3),
        ...     limits=[[-1, 3], [-np.inf, np.inf]]).home_configuration()
        array([1., 0.])
        """
        if self.limits is None:
            return np.zeros(self.n)
        finite = np.isfinite(self.limits).all(axis=1)
        return np.where(finite, np.where(finite[:, None], self.limits, 0.0).mean(axis=1), 0.0)

    def _link(self, link) -> int:
        if isinstance(link, (bool, np.bool_)) or not isinstance(link, (int, np.integer)) \
                or not 0 <= link <= self.n:
            raise ValueError(f"link must be an integer in 0..{self.n} (0 = base), "
                             f"got {describe_value(link)}")
        return int(link)


def rigid_pose(T, name: str, size: int) -> np.ndarray:
    """``T`` as a rigid homogeneous matrix of shape (size, size), else ``ValueError``.

    Examples
    --------
    >>> rigid_pose(np.diag([1.0, 1.0, 2.0]), "M", 3)
    Traceback (most recent call last):
    ...
    ValueError: M must be a rigid homogeneous matrix: its last row must be [0.0, 0.0, 1.0], \
got [0.0, 0.0, 2.0]
    """
    try:
        T = np.array(T, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a {size}x{size} homogeneous matrix of numbers, "
                         f"got {describe_value(T)}") from None
    if T.shape != (size, size):
        raise ValueError(f"{name} must be a {size}x{size} homogeneous matrix, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ValueError(f"{name} must be finite")
    d = size - 1
    bottom = np.eye(size)[d]
    if np.abs(T[d] - bottom).max() > 1e-9:
        raise ValueError(f"{name} must be a rigid homogeneous matrix: its last row must be "
                         f"{bottom.tolist()}, got {T[d].tolist()}")
    R = T[:d, :d]
    off = float(np.abs(R.T @ R - np.eye(d)).max())
    if off > 1e-9 or np.linalg.det(R) < 0:
        raise ValueError(f"{name} must be a rigid homogeneous matrix: its rotation part must be "
                         f"orthonormal with determinant +1 (|R^T R - I| = {off:.3g})")
    return T


def _check_normalized(s: np.ndarray, joint: str, kind: str) -> None:
    """A normalized screw for its kind (Eq. 2), else ``ValueError`` naming the joint."""
    w, v = (s[:1], s[1:]) if s.size == 3 else (s[:3], s[3:])
    nw, nv = float(np.linalg.norm(w)), float(np.linalg.norm(v))
    what = f"home screw of {'revolute' if kind == 'R' else 'prismatic'} joint {joint!r}"
    if kind == "R":
        if abs(nw - 1.0) > _UNIT_TOL:
            raise ValueError(f"{what} must have a unit angular part (|omega| = 1), "
                             f"got |omega| = {nw:.6g}: {s.tolist()}")
        if s.size == 6 and abs(float(w @ v)) > _UNIT_TOL * max(1.0, nv):
            raise ValueError(f"{what} must have zero pitch (omega . v = 0), "
                             f"got omega . v = {float(w @ v):.6g}: {s.tolist()}")
    else:
        if nw > _UNIT_TOL:
            raise ValueError(f"{what} must have no angular part (omega = 0), "
                             f"got |omega| = {nw:.6g}: {s.tolist()}")
        if abs(nv - 1.0) > _UNIT_TOL:
            raise ValueError(f"{what} must have a unit direction (|v| = 1), "
                             f"got |v| = {nv:.6g}: {s.tolist()}")


def _axis_point(s: np.ndarray, near: np.ndarray) -> np.ndarray:
    """The point of revolute screw ``s``'s axis nearest ``near`` (in the plane: the pivot)."""
    if s.size == 3:
        w = s[0]
        return np.array([-s[2] / w, s[1] / w])
    w, v = s[:3], s[3:]
    p0 = np.cross(w, v)  # the axis point nearest the origin, for |w| = 1
    return p0 + float((near - p0) @ w) * w


def _polyline_length(S: np.ndarray, kinds, M: np.ndarray) -> float:
    """The default :attr:`Arm.length`: base origin -> revolute axes -> tool origin."""
    d = M.shape[0] - 1
    here = np.zeros(d)
    total = 0.0
    for s, k in zip(S, kinds, strict=True):
        if k == "R":
            p = _axis_point(s, here)
            total += float(np.linalg.norm(p - here))
            here = p
    total += float(np.linalg.norm(M[:d, d] - here))
    return total if math.isfinite(total) else math.nan
