"""Arms read from a URDF file: the chain from a base link to a tool link as an :class:`Arm`.

Pinocchio (the ``[robots]`` extra, ``pin``) parses the file: :func:`pinocchio_chain`
builds its model, locks every joint that is not between the base and the tool link
(fingers, the other arm, the head, wheels) with ``pinocchio.buildReducedModel``, and
:func:`arm_from_urdf` reads the joints' screws off that model at its neutral
configuration. Fixed joints, the offsets (``<origin xyz rpy>``) of every joint and the
direction of each ``<axis>`` are in that model, so the home screw of joint ``i`` is
the ``i``-th column of Pinocchio's WORLD-frame joint Jacobian at ``q = 0``, its rows
``[v_O; omega]`` swapped to the library's ``[omega; v_O]`` and carried into the base
link's frame (and through ``base_transform``, the base link's pose in the arm's
frame). The home pose is the tool link's frame (times ``tool_transform``) in the
same frame. Forward kinematics and the space Jacobian are then the product of
exponentials of :class:`Arm`, not Pinocchio: ``tests/arms/test_urdf.py`` checks that both
agree with Pinocchio to 1e-12 for the Panda, TIAGo and Baxter.

Joints: ``revolute``, ``continuous`` (an angle without limits; Pinocchio stores it as
``(cos, sin)``) and ``prismatic``. A ``floating``, ``planar`` or mimic joint between the
base and the tool is refused with a ``ValueError`` naming it.

Limits, from the URDF's ``<limit>`` of each joint: the position limits are the
:attr:`Arm.limits` (``-inf, inf`` for a continuous joint);
:attr:`UrdfArm.velocity_limits` (rad/s or m/s) and :attr:`UrdfArm.effort_limits`
(N m or N) keep the rest, ``inf`` where the file gives none.

Pinocchio is imported only inside these functions: ``import p3rlib`` and the
reproduce-only install never need it, and a missing extra raises
:class:`~p3rlib.arms.robots.RobotsMissing` saying how to install it.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..kinematics.screws import _adjoint, _pose_inverse, check_vector, describe_value
from .arm import Arm, LinkPoint, rigid_pose
from .robots import _INSTALL, RobotsMissing, urdf_path

__all__ = ["UrdfArm", "PinocchioChain", "pinocchio_chain", "arm_from_urdf", "URDF_PRESETS",
           "urdf_arm", "collision_shapes", "collision_radius"]

#: Pinocchio's joint types a chain may hold: kind and whether it is a (cos, sin) angle.
_JOINT_KINDS = {
    "JointModelRX": ("R", False), "JointModelRY": ("R", False),
    "JointModelRZ": ("R", False), "JointModelRevoluteUnaligned": ("R", False),
    "JointModelRUBX": ("R", True), "JointModelRUBY": ("R", True),
    "JointModelRUBZ": ("R", True), "JointModelRevoluteUnboundedUnaligned": ("R", True),
    "JointModelPX": ("P", False), "JointModelPY": ("P", False),
    "JointModelPZ": ("P", False), "JointModelPrismaticUnaligned": ("P", False),
}
#: A limit this large is Pinocchio's "none given".
_NO_LIMIT = 1e300
_ON_AXIS = 1e-12  # m: a point this close to a revolute axis is not moved by it


def _pinocchio():
    """The ``pinocchio`` module, imported now; :class:`RobotsMissing` when it is absent."""
    try:
        import pinocchio
    except ImportError:
        raise RobotsMissing(f"reading a URDF needs Pinocchio, which is not installed; "
                            f"{_INSTALL}") from None
    return pinocchio


@contextmanager
def _quiet_stderr():
    """The C++ parser's messages (urdfdom writes them on file descriptor 2) caught in a
    temporary file, so that a bad file ends as one ``ValueError`` line; yields a callable
    that returns what was written."""
    caught = {"text": ""}
    try:
        fd = os.dup(2)
    except OSError:  # no file descriptor 2 (an embedded interpreter): nothing to catch
        yield lambda: caught["text"]
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lambda: caught["text"]
        finally:
            os.dup2(fd, 2)
            os.close(fd)
            tmp.seek(0)
            caught["text"] = tmp.read().decode("utf-8", "replace")


def _parser_message(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip().startswith("Error:")]
    return lines[0][len("Error:"):].strip() if lines else ""


def _read_model(path):
    pin = _pinocchio()
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"path must be the name of a URDF file, got {describe_value(path)}")
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"URDF file {str(p)!r} does not exist" if not p.exists()
                         else f"URDF path {str(p)!r} is not a file")
    with _quiet_stderr() as said:
        try:
            model = pin.buildModelFromUrdf(str(p))
        except (ValueError, RuntimeError) as e:
            err = e
        else:
            err = None
    if err is not None:
        why = _parser_message(said()) or str(err).splitlines()[0]
        raise ValueError(f"cannot read URDF file {str(p)!r}: {why}")
    return model


def _names(names, most: int = 12) -> str:
    names = sorted(names)
    shown = ", ".join(names[:most])
    return shown + (f", ... ({len(names)} in all)" if len(names) > most else "")


def _body_frame(model, link, what: str) -> int:
    pin = _pinocchio()
    if not isinstance(link, str) or not link:
        raise ValueError(f"{what} must be the name of a link, got {describe_value(link)}")
    bodies = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    if link not in bodies:
        raise ValueError(f"unknown {what} {link!r}: the URDF's links are {_names(bodies)}")
    return model.getFrameId(link, pin.FrameType.BODY)


def _support(model, joint: int) -> list[int]:
    """Joints from the root to ``joint`` (ids > 0), root first."""
    out = []
    while joint > 0:
        out.append(joint)
        joint = model.parents[joint]
    return out[::-1]


@dataclass(frozen=True, eq=False)
class PinocchioChain:
    """A URDF's chain from a base link to a tool link as a Pinocchio model.

    Attributes
    ----------
    model : pinocchio.Model
        The URDF's model with every joint outside the chain locked at its neutral
        value (``pinocchio.buildReducedModel``): its joints are the chain's, base
        outwards.
    base_frame, tool_frame : int
        The two links' frame ids in ``model``.
    joints : tuple of str
        The chain's joint names, base outwards.
    kinds : tuple of str
        ``"R"`` or ``"P"`` per joint.
    continuous : tuple of bool
        Whether each joint is a continuous one (``(cos, sin)`` in Pinocchio's ``q``).
    locked : tuple of str
        The joints of the URDF that were locked.

    Examples
    --------
    >>> ch = pinocchio_chain(urdf_path("panda"), "panda_link0", "panda_hand")
    >>> ch.joints[-1], ch.locked, ch.model.nq
    ('panda_joint7', ('panda_finger_joint1', 'panda_finger_joint2'), 7)
    """

    model: object
    base_frame: int
    tool_frame: int
    joints: tuple[str, ...]
    kinds: tuple[str, ...]
    continuous: tuple[bool, ...]
    locked: tuple[str, ...]

    def configuration(self, q) -> np.ndarray:
        """Pinocchio's ``q`` (size ``model.nq``) for the arm's displacements ``q``
        (one per joint, rad or m): a continuous joint's angle ``a`` as ``(cos a, sin a)``.

        Examples
        --------
        >>> ch = pinocchio_chain(urdf_path("panda"), "panda_link0", "panda_link8")
        >>> ch.configuration(np.zeros(7)).shape
        (7,)
        """
        q = check_vector(q, "q", len(self.joints))
        out = []
        for a, c in zip(q, self.continuous, strict=True):
            out.extend((math.cos(a), math.sin(a)) if c else (a,))
        return np.array(out)


def pinocchio_chain(path, base_link: str, tool_link: str) -> PinocchioChain:
    """The chain from ``base_link`` to ``tool_link`` of a URDF as a reduced Pinocchio model.

    Parameters
    ----------
    path : str or os.PathLike
        The URDF file.
    base_link, tool_link : str
        Link names; ``base_link`` must be on the way from the URDF's root to
        ``tool_link``.

    Returns
    -------
    PinocchioChain

    Raises
    ------
    RobotsMissing
        Pinocchio is not installed.
    ValueError
        The file is missing or unreadable, a link is unknown, the base is not on the
        way to the tool, no joint moves the tool relative to the base, or a joint of
        the chain is neither revolute, continuous nor prismatic.

    Examples
    --------
    >>> ch = pinocchio_chain(urdf_path("tiago"), "base_link", "arm_tool_link")
    >>> ch.joints[:2], ch.kinds.count("P"), ch.model.nq
    (('torso_lift_joint', 'arm_1_joint'), 1, 8)
    >>> pinocchio_chain(urdf_path("baxter"), "left_hand_link", "left_gripper")
    Traceback (most recent call last):
    ...
    ValueError: no joint moves tool_link 'left_gripper' relative to base_link \
'left_hand_link': they are fixed to each other
    """
    pin = _pinocchio()
    full = _read_model(path)
    fb = _body_frame(full, base_link, "base_link")
    ft = _body_frame(full, tool_link, "tool_link")
    jb, jt = full.frames[fb].parentJoint, full.frames[ft].parentJoint
    below, above = _support(full, jt), _support(full, jb)
    if above != below[:len(above)]:
        raise ValueError(f"the chain does not connect base_link {base_link!r} to tool_link "
                         f"{tool_link!r}: {base_link!r} is not on the way from the URDF's "
                         f"root to {tool_link!r} (it hangs on another branch)")
    chain = below[len(above):]
    if not chain:
        raise ValueError(f"no joint moves tool_link {tool_link!r} relative to base_link "
                         f"{base_link!r}: they are fixed to each other")
    for j in chain:
        kind = full.joints[j].shortname()
        if kind not in _JOINT_KINDS:
            raise ValueError(f"joint {full.names[j]!r} between {base_link!r} and "
                             f"{tool_link!r} is a {kind[len('JointModel'):]} joint; an arm "
                             f"has only revolute, continuous and prismatic joints")
    lock = [j for j in range(1, full.njoints) if j not in chain]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    kinds = tuple(_JOINT_KINDS[model.joints[j].shortname()] for j in range(1, model.njoints))
    return PinocchioChain(model, model.getFrameId(base_link, pin.FrameType.BODY),
                          model.getFrameId(tool_link, pin.FrameType.BODY),
                          tuple(model.names[1:]), tuple(k for k, _ in kinds),
                          tuple(c for _, c in kinds), tuple(full.names[j] for j in lock))


def _limits_vector(values, name: str, n: int) -> np.ndarray | None:
    if values is None:
        return None
    try:
        a = np.array(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {n} numbers, got {describe_value(values)}") from None
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},) (one per joint), got {a.shape}")
    if np.isnan(a).any() or (a <= 0).any():
        raise ValueError(f"{name} must be positive (inf for none), got {a.tolist()}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class UrdfArm(Arm):
    """An :class:`Arm` read from a URDF, with the file's velocity and effort limits.

    Everything of :class:`Arm` (its ``limits`` are the URDF's position limits), and:

    Attributes
    ----------
    velocity_limits : numpy.ndarray, shape (n,)
        The ``<limit velocity>`` of each joint (rad/s or m/s), ``inf`` where none.
    effort_limits : numpy.ndarray, shape (n,)
        The ``<limit effort>`` of each joint (N m or N), ``inf`` where none.
    source : str
        The URDF file.
    base_link, tool_link : str
        The links the chain runs between.
    root_pose : numpy.ndarray, shape (4, 4), optional
        The pose of the URDF's root frame in the arm's frame at the home
        configuration (what :func:`collision_radius` needs to place the file's
        collision geometry).

    Examples
    --------
    >>> arm = urdf_arm("baxter_left")
    >>> isinstance(arm, Arm), arm.joints[0], arm.velocity_limits[:2].tolist()
    (True, 'left_s0', [1.5, 1.5])
    """

    velocity_limits: np.ndarray | None = None
    effort_limits: np.ndarray | None = None
    source: str = ""
    base_link: str = ""
    tool_link: str = ""
    root_pose: np.ndarray | None = None

    def __post_init__(self):
        super().__post_init__()
        if self.root_pose is not None:
            object.__setattr__(self, "root_pose", rigid_pose(self.root_pose, "root_pose", 4))
        object.__setattr__(self, "velocity_limits",
                           _limits_vector(self.velocity_limits, "velocity_limits", self.n))
        object.__setattr__(self, "effort_limits",
                           _limits_vector(self.effort_limits, "effort_limits", self.n))

    def __repr__(self) -> str:
        return (f"UrdfArm(name={self.name!r}, joints={list(self.joints)}, "
                f"kinds={''.join(self.kinds)!r}, {self.base_link!r} -> {self.tool_link!r})")


def _limit(x: float) -> float:
    return math.inf if abs(x) >= _NO_LIMIT else float(x)


def _point_link(S: np.ndarray, kinds, link: int, p: np.ndarray) -> int:
    """The lowest link that carries ``p``: a joint whose axis holds ``p`` does not move it."""
    while link > 0 and kinds[link - 1] == "R":
        w, v = S[link - 1, :3], S[link - 1, 3:]
        if np.linalg.norm(v + np.cross(w, p)) > _ON_AXIS:  # p's velocity about this axis
            break
        link -= 1
    return link


def arm_from_urdf(path, base_link: str, tool_link: str, *, base_transform=None,
                  tool_transform=None, points: Mapping | None = None, name: str | None = None,
                  length: float | None = None) -> UrdfArm:
    """The arm from ``base_link`` to ``tool_link`` of a URDF file, by its home screws.

    Parameters
    ----------
    path : str or os.PathLike
        The URDF file.
    base_link, tool_link : str
        Link names: the arm's frame is ``base_link``'s (moved by ``base_transform``),
        its tool frame ``tool_link``'s (moved by ``tool_transform``). Every joint of the
        URDF that is not between them is locked (it does not move the tool relative
        to the base).
    base_transform : array_like, shape (4, 4), optional
        The pose of ``base_link`` in the arm's frame (default: the identity, the arm's
        frame *is* the base link's).
    tool_transform : array_like, shape (4, 4), optional
        The tool frame in ``tool_link``'s frame (default: the identity).
    points : mapping name -> link or (link, offset), optional
        Named points (:attr:`Arm.points`) besides the defaults: the origin of a link of
        the chain, or a point ``offset`` (m, in that link's frame) on it. By default
        every link that a joint of the chain moves has its origin as a point named by
        the link (``"panda_link4"``). A point rides on the lowest link that carries it:
        one on the axis of the joint before it rides on the link before that joint,
        which keeps its clearance circuit one joint shorter.
    name : str, optional
        Default: the URDF's robot name.
    length : float, optional
        As :class:`Arm`; by default computed in ``base_link``'s frame, so that
        ``base_transform`` (where the world origin is) does not change it.

    Returns
    -------
    UrdfArm

    Raises
    ------
    RobotsMissing
        Pinocchio is not installed.
    ValueError
        As :func:`pinocchio_chain`, or a bad transform or point.

    Examples
    --------
    >>> arm = arm_from_urdf(urdf_path("panda"), "panda_link0", "panda_link8")
    >>> arm.joints[0], arm.n, arm.kinds == ("R",) * 7
    ('panda_joint1', 7, True)
    >>> np.round(arm.tool_pose(np.zeros(7))[:3, 3], 4) + 0.0
    array([0.088, 0.   , 0.926])
    >>> arm.velocity_limits[:2].tolist(), arm.effort_limits[-2:].tolist()
    ([2.175, 2.175], [12.0, 12.0])
    """
    pin = _pinocchio()
    ch = pinocchio_chain(path, base_link, tool_link)
    model = ch.model
    data = model.createData()
    q0 = pin.neutral(model)
    pin.forwardKinematics(model, data, q0)
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data, q0)
    tool_joint = model.frames[ch.tool_frame].parentJoint
    J = pin.getJointJacobian(model, data, tool_joint, pin.ReferenceFrame.WORLD)
    B = np.eye(4) if base_transform is None else rigid_pose(base_transform, "base_transform", 4)
    X = np.eye(4) if tool_transform is None else rigid_pose(tool_transform, "tool_transform", 4)
    W0 = _pose_inverse(data.oMf[ch.base_frame].homogeneous)  # the root in the base link's frame
    S0 = (_adjoint(W0) @ np.vstack([J[3:], J[:3]])).T  # [v; w] -> [w; v], in the base frame
    M0 = W0 @ data.oMf[ch.tool_frame].homogeneous @ X
    if length is None:  # the arm's own length, from the base link: base_transform moves nothing
        length = Arm(ch.joints, ch.kinds, S0, M0).length
    W = B @ W0  # the URDF root's frame in the arm's frame
    S = (_adjoint(B) @ S0.T).T
    M = B @ M0
    lo, hi = [], []
    vel, eff = [], []
    for j in range(1, model.njoints):
        iq, iv = model.idx_qs[j], model.idx_vs[j]
        if ch.continuous[j - 1]:
            lo.append(-math.inf)
            hi.append(math.inf)
        else:
            lo.append(_limit(model.lowerPositionLimit[iq]))
            hi.append(_limit(model.upperPositionLimit[iq]))
        vel.append(_limit(model.velocityLimit[iv]))
        eff.append(_limit(model.effortLimit[iv]))
    # a URDF may give zero velocity or effort for "no limit" (a revolute without <limit>)
    vel = [v if v > 0 else math.inf for v in vel]
    eff = [e if e > 0 else math.inf for e in eff]
    # points: link origins (and offsets) of the chain, each on the lowest link carrying it
    on_chain = {}
    chain_joint = {model.names[j]: j for j in range(1, model.njoints)}
    for f in model.frames:
        if f.type == pin.FrameType.BODY and f.parentJoint > 0:
            on_chain[f.name] = f
    wanted = {}
    for f in model.frames:
        prev = model.frames[f.parentFrame] if f.parentFrame < len(model.frames) else None
        if (f.type == pin.FrameType.BODY and f.parentJoint > 0 and prev is not None
                and prev.type == pin.FrameType.JOINT and prev.name in chain_joint):
            wanted[f.name] = (f.name, np.zeros(3))
    if points is not None:
        if not isinstance(points, Mapping):
            raise ValueError(f"points must be a mapping name -> link or (link, offset), got "
                             f"{type(points).__name__}")
        for pname, spec in points.items():
            if isinstance(spec, str):
                spec = (spec, np.zeros(3))
            if not (isinstance(spec, (tuple, list)) and len(spec) == 2
                    and isinstance(spec[0], str)):
                raise ValueError(f"point {pname!r} must be a link name or (link, offset), got "
                                 f"{describe_value(spec)}")
            if spec[0] not in on_chain:
                raise ValueError(f"point {pname!r}: {spec[0]!r} is not a link that the chain "
                                 f"from {base_link!r} to {tool_link!r} moves; those are "
                                 f"{_names(on_chain)}")
            wanted[pname] = (spec[0], check_vector(spec[1], f"offset of point {pname!r}", 3))
    pts = {}
    for pname, (link, off) in wanted.items():
        f = on_chain[link]
        T = W @ data.oMf[model.getFrameId(link, pin.FrameType.BODY)].homogeneous
        p = T[:3, :3] @ off + T[:3, 3]
        pts[pname] = LinkPoint(_point_link(S, ch.kinds, f.parentJoint, p), p)
    return UrdfArm(ch.joints, ch.kinds, S, M, limits=np.array([lo, hi]).T, points=pts,
                   name=model.name if name is None else name, length=length,
                   velocity_limits=vel, effort_limits=eff, source=str(path),
                   base_link=base_link, tool_link=tool_link, root_pose=W)


#: The catalogue's URDF arms: robot of :func:`~p3rlib.arms.robots.urdf_path`, base and
#: tool link, and named points (link names of that URDF).
URDF_PRESETS: dict[str, tuple[str, str, str, dict]] = {
    "panda": ("panda", "panda_link0", "panda_link8",
              {"elbow": "panda_link4", "wrist": "panda_link6"}),
    "tiago": ("tiago", "base_link", "arm_tool_link",
              {"elbow": "arm_4_link", "wrist": "arm_6_link"}),
    "baxter_left": ("baxter", "base", "left_gripper",
                    {"elbow": "left_lower_elbow", "wrist": "left_lower_forearm"}),
}


def urdf_arm(name: str) -> UrdfArm:
    """One of the catalogue's URDF arms of example-robot-data: :data:`URDF_PRESETS`.

    * ``"panda"``: the Franka Emika Panda, ``panda_link0`` to the flange
      ``panda_link8`` (the fingers locked): 7 revolutes;
    * ``"tiago"``: PAL Robotics' TIAGo, ``base_link`` to ``arm_tool_link``: the
      prismatic ``torso_lift_joint`` and the 7 revolutes of the arm (the head and the
      wheels locked), the P3R's carriage in space;
    * ``"baxter_left"``: Rethink Robotics' Baxter, ``base`` to ``left_gripper``:
      ``left_s0 ... left_w2`` (the right arm, head and grippers locked).

    Each has the points ``"elbow"`` and ``"wrist"`` (link origins, see the presets)
    besides the link origins of :func:`arm_from_urdf`.

    Raises
    ------
    ValueError
        An unknown name.
    RobotsMissing
        The ``[robots]`` extra is not installed.

    Examples
    --------
    >>> arm = urdf_arm("tiago")
    >>> arm.n, arm.kinds[:2], arm.limits[0].tolist()
    (8, ('P', 'R'), [0.0, 0.35])
    >>> urdf_arm("pr2")
    Traceback (most recent call last):
    ...
    ValueError: unknown URDF arm 'pr2': choose one of baxter_left, panda, tiago
    """
    if name not in URDF_PRESETS:
        raise ValueError(f"unknown URDF arm {describe_value(name)}: choose one of "
                         f"{', '.join(sorted(URDF_PRESETS))}")
    robot, base, tool, pts = URDF_PRESETS[name]
    return arm_from_urdf(urdf_path(robot), base, tool, points=pts, name=name)


# -- a link's radius from the URDF's collision geometry --------------------------------
#: Points sampled on each rim of a cylinder whose axis is not along the segment: the
#: distance to the segment is 1-Lipschitz, so the sampled maximum plus the largest gap
#: ``2 r sin(pi / (2 N))`` bounds the rim's from above.
_RIM_SAMPLES = 4096
_PRIMITIVES = ("Sphere", "Capsule", "Cylinder", "Box")


def _package_dirs(source: str) -> list[str]:
    """Where ``package://`` mesh names are looked up: the URDF's folders upwards and the
    example-robot-data prefix (``share/``), if installed."""
    dirs = [str(p) for p in Path(source).resolve().parents][:6]
    try:
        from .robots import descriptions_folder

        robots = descriptions_folder()
    except (RobotsMissing, ValueError, OSError):
        return dirs
    return [str(robots.parent.parent), str(robots.parent), *dirs]


def collision_shapes(arm: UrdfArm, link: int) -> list[tuple[str, str, np.ndarray, object]]:
    """The URDF's collision geometry fixed on link ``link`` of ``arm``, at home, in its frame.

    Pinocchio reads the ``<collision>`` elements of ``arm.source``
    (``pinocchio.buildGeomFromUrdf``, meshes through coal's loader, ``package://``
    names looked up from the URDF's folders and example-robot-data's), and the
    geometry model is reduced with the same locked joints as the arm
    (:func:`pinocchio_chain`). Link ``k`` (``1 <= k <= n``) is the body moved by the
    arm's first ``k`` joints; every URDF link fixed to it counts (a locked joint
    makes its child fixed).

    Returns
    -------
    list of (name, kind, pose, geometry)
        For each geometry object on the link: its name, its kind (``"Sphere"``,
        ``"Capsule"``, ``"Cylinder"``, ``"Box"`` or ``"mesh"``), its pose in the arm's
        frame at the home configuration (4x4; a mesh's scale is folded into it) and
        coal's shape.

    Raises
    ------
    ValueError
        ``arm`` is not a URDF arm, ``link`` is not one of its moving links, or the
        file's collision geometry cannot be read.

    Examples
    --------
    >>> arm = urdf_arm("panda")
    >>> [(name, kind) for name, kind, _, _ in collision_shapes(arm, 4)]
    [('panda_link4_0', 'mesh')]
    """
    pin = _pinocchio()
    if not isinstance(arm, UrdfArm) or arm.root_pose is None:
        raise ValueError(f"arm must be a URDF arm read by arm_from_urdf, got "
                         f"{type(arm).__name__}")
    if isinstance(link, (bool, np.bool_)) or not isinstance(link, (int, np.integer)) or not (
            1 <= link <= arm.n):
        raise ValueError(f"link must be a moving link of arm {arm.name!r}, an integer from 1 "
                         f"to {arm.n}, got {describe_value(link)}")
    full = _read_model(arm.source)
    with _quiet_stderr() as said:
        try:
            geom = pin.buildGeomFromUrdf(full, str(arm.source), pin.GeometryType.COLLISION,
                                         package_dirs=_package_dirs(arm.source))
        except (ValueError, RuntimeError, OSError) as e:
            err = e
        else:
            err = None
    if err is not None:
        why = _parser_message(said()) or str(err).splitlines()[0]
        raise ValueError(f"cannot read the collision geometry of URDF file "
                         f"{str(arm.source)!r}: {why}")
    lock = [j for j in range(1, full.njoints) if full.names[j] not in arm.joints]
    model, geom = (pin.buildReducedModel(full, geom, lock, pin.neutral(full)) if lock
                   else (full, geom))
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    joint = model.getJointId(arm.joints[link - 1])
    out = []
    for o in geom.geometryObjects:
        if o.parentJoint != joint:
            continue
        T = arm.root_pose @ data.oMi[joint].homogeneous @ o.placement.homogeneous
        kind = type(o.geometry).__name__
        if kind not in _PRIMITIVES:
            if not hasattr(o.geometry, "vertices"):
                raise ValueError(f"collision geometry {o.name!r} of {str(arm.source)!r} is a "
                                 f"{kind}; spheres, capsules, cylinders, boxes and meshes "
                                 f"are supported")
            kind = "mesh"
            T = T @ np.diag([*np.asarray(o.meshScale, dtype=float), 1.0])
        out.append((o.name, kind, T, o.geometry))
    return out


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The distance of each of ``points`` (shape (m, 3)) from the segment ``a b``."""
    ab = b - a
    L2 = float(ab @ ab)
    t = np.zeros(len(points)) if L2 == 0 else np.clip((points - a) @ ab / L2, 0.0, 1.0)
    return np.linalg.norm(points - (a + np.outer(t, ab)), axis=1)


def _shape_reach(kind: str, T: np.ndarray, geometry, a: np.ndarray, b: np.ndarray) -> float:
    """The largest distance of one shape from the segment ``a b`` (see
    :func:`collision_radius` for where it is exact)."""
    R, c = T[:3, :3], T[:3, 3]
    if kind == "Sphere":
        return float(_segment_distance(c[None], a, b)[0]) + float(geometry.radius)
    if kind == "Capsule":
        h = float(geometry.halfLength) * R[:, 2]
        return float(_segment_distance(np.array([c - h, c + h]), a, b).max()) + float(
            geometry.radius)
    if kind == "Box":
        signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)])
        corners = c + (signs * np.asarray(geometry.halfSide, dtype=float)) @ R.T
        return float(_segment_distance(corners, a, b).max())
    if kind == "mesh":
        v = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
        return float(_segment_distance(v @ R.T + c, a, b).max())
    # a cylinder: the farthest point is on a rim
    r, z = float(geometry.radius), R[:, 2]
    h = float(geometry.halfLength) * z
    ab = b - a
    e = ab / np.linalg.norm(ab) if np.linalg.norm(ab) > 0 else z
    if np.linalg.norm(np.cross(z, e)) < 1e-12:  # along the segment: the rims' far points
        off = (c - a) - ((c - a) @ e) * e  # from the segment's line to the cylinder's axis
        u = off / np.linalg.norm(off) if np.linalg.norm(off) > 1e-15 else R[:, 0]
        return float(_segment_distance(np.array([c - h + r * u, c + h + r * u]), a, b).max())
    ang = np.linspace(0.0, 2 * math.pi, _RIM_SAMPLES, endpoint=False)
    ring = r * (np.outer(np.cos(ang), R[:, 0]) + np.outer(np.sin(ang), R[:, 1]))
    rims = np.vstack([c - h + ring, c + h + ring])
    return float(_segment_distance(rims, a, b).max()) + 2 * r * math.sin(
        math.pi / (2 * _RIM_SAMPLES))


def collision_radius(arm: UrdfArm, ends) -> float:
    """The radius of the capsule about a link's segment that holds its collision geometry.

    ``ends = (a, b)`` are two named points of ``arm`` (:attr:`Arm.points`) on one
    link (:class:`~p3rlib.arms.tasks.LinkClearanceTask`'s ``ends``); the geometry is
    that of :func:`collision_shapes` on that link (the higher of the two points'
    links: a point on the next joint's axis rides on the link before). The radius is
    the largest distance of that geometry from the segment, so the capsule of this
    radius about ``a b`` contains it:

    * a sphere: its centre's distance plus its radius (exact);
    * a capsule: the larger of its two end centres' distances plus its radius (exact:
      the distance to a segment is convex, so its maximum over the capsule's axis is
      at an end);
    * a box or a mesh: the largest distance of its corners or vertices (exact for the
      box and for the mesh's convex hull, for the same reason);
    * a cylinder: the far points of its two rims when its axis is along the segment
      (exact; parallel to 1e-12); otherwise its rims sampled at 4096 points each
      plus the sampling gap ``2 r sin(pi / 8192)``: an upper bound within ``8e-4 r``.

    Geometry of the links beyond (the next joints move it) is not counted: for the
    Panda's forearm, ``("elbow", "wrist")`` on link 4, that is ``panda_link4``'s
    mesh, not ``panda_link5``'s, which joint 5 turns about an axis that is not the
    segment's.

    Raises
    ------
    ValueError
        ``arm`` is not a URDF arm, ``ends`` are not two named points of it, the
        file's collision geometry cannot be read, or the link has none.

    Examples
    --------
    >>> arm = urdf_arm("panda")
    >>> round(collision_radius(arm, ("elbow", "wrist")), 4)
    0.1169
    """
    if not isinstance(arm, UrdfArm):
        raise ValueError(f"arm must be a URDF arm read by arm_from_urdf, got "
                         f"{type(arm).__name__}")
    if (not isinstance(ends, (tuple, list)) or len(ends) != 2
            or not all(isinstance(e, str) for e in ends)):
        raise ValueError(f"ends must be two names of points of arm {arm.name!r}, got "
                         f"{describe_value(ends)}")
    unknown = [e for e in ends if e not in arm.points]
    if unknown:
        raise ValueError(f"{unknown[0]!r} is not a named point of arm {arm.name!r}; its "
                         f"points are {_names(arm.points)}")
    pa, pb = (arm.points[e] for e in ends)
    link = max(pa.link, pb.link)
    if link == 0:
        raise ValueError(f"the segment {ends[0]!r}-{ends[1]!r} is on the base (link 0), "
                         f"which the arm's joints do not move")
    shapes = collision_shapes(arm, link)
    if not shapes:
        raise ValueError(f"link {link} of arm {arm.name!r} (after joint "
                         f"{arm.joints[link - 1]!r}) has no collision geometry in "
                         f"{str(arm.source)!r}: give the radius")
    a, b = np.asarray(pa.home, dtype=float), np.asarray(pb.home, dtype=float)
    return max(_shape_reach(kind, T, g, a, b) for _, kind, T, g in shapes)
