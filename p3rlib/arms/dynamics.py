"""Inverse dynamics of an arm and of its runs: joint torques, torque rates, limit ratios.

:class:`ArmDynamics` is an :class:`~p3rlib.arms.arm.Arm` with the rigid-body inertia
of each link. :meth:`ArmDynamics.inverse_dynamics` is the library's own recursive
Newton-Euler algorithm in screw form: Lynch and Park, *Modern Robotics* (2017),
Sec. 8.3.2, with link frames ``{i}`` fixed to the links, the joint screws ``A_i``
expressed in them, and the spatial inertias ``G_i`` (angular part first, as every
twist of the library). Forward, the twists and their rates, from the base's
acceleration ``(0, -g)`` (gravity as an upward acceleration of the base):

``V_i = Ad(T_i,i-1) V_i-1 + A_i qd_i``,
``Vd_i = Ad(T_i,i-1) Vd_i-1 + ad(V_i) A_i qd_i + A_i qdd_i``;

backward, the wrenches and the joint forces:

``F_i = Ad(T_i+1,i)^T F_i+1 + G_i Vd_i - ad(V_i)^T G_i V_i``, ``tau_i = F_i^T A_i``.

The transforms ``T_i`` come from the arm's product of exponentials, so the kinematics
are the arm's own. A planar arm (3-component screws) is embedded in space (its plane
is z = 0, ``to_spatial``), so gravity may point along any direction of its plane.
All samples of a run go through at once (stacked arrays).

Instances:

* :func:`p3r_dynamics`: the paper's P3R (it gives no masses) with illustrative
  uniform bars, :data:`P3R_BAR_DENSITY`, :data:`P3R_CARRIAGE_MASS`,
  :data:`P3R_GRAVITY`;
* :func:`urdf_dynamics` / :func:`panda_dynamics`: the inertias of a URDF read by
  Pinocchio (imported only inside the function: the ``[robots]`` extra), after
  checking that the URDF's joints at zero are the arm's home screws.
  :meth:`ArmDynamics.pinocchio_inverse_dynamics` runs Pinocchio's own RNEA on the
  same URDF, the independent computation the tests compare with.

:func:`run_dynamics` turns a :class:`~p3rlib.arms.loop.Result` into torques
``tau(t)``, torque rates, jerks; :func:`limit_ratios` gives per joint the peaks of
``|q_dot|, |q_ddot|, jerk, |tau|, |tau_dot|`` and their ratios to an
:class:`~p3rlib.arms.actuators.ActuatorLimits`; :func:`warn_limits` warns a
:class:`~p3rlib.arms.actuators.LimitWarning` per joint beyond them (what
:func:`~p3rlib.arms.loop.simulate_arm` does after a run of an arm with published limits,
from :func:`run_kinematics`: no inertias needed).
"""

from __future__ import annotations

import math
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..kinematics.chains import OpenChain
from ..kinematics.screws import check_scalar, check_vector, describe_value, to_spatial
from .actuators import LIMIT_KINDS, ActuatorLimits, LimitWarning, published_limits
from .arm import Arm, rigid_pose
from .catalog import p3r_arm, panda_arm

__all__ = ["P3R_BAR_DENSITY", "P3R_CARRIAGE_MASS", "P3R_GRAVITY", "STANDARD_GRAVITY",
           "LinkInertia", "ArmDynamics", "bar_inertia", "p3r_dynamics", "urdf_dynamics",
           "panda_dynamics", "RunDynamics", "run_dynamics", "limit_ratios", "limit_warnings",
           "run_kinematics", "warn_limits"]

#: Standard gravity (m/s^2).
STANDARD_GRAVITY = 9.80665
#: The P3R's links are uniform thin bars of this mass per length (kg/m): illustrative,
#: the paper gives no masses. With its 2, 2 and 1 m links: 20, 20 and 10 kg.
P3R_BAR_DENSITY = 10.0
#: The P3R's carriage (link 1, moved by ``A``): a point mass (kg) on the axis of ``B``,
#: illustrative.
P3R_CARRIAGE_MASS = 20.0
#: Gravity for the P3R (m/s^2, base frame): its plane xy is taken vertical, the
#: carriage's rail x horizontal and y up (the obstacle of Sec. 6 sits above the rail),
#: so gravity points along -y. Illustrative: the paper does not say.
P3R_GRAVITY = (0.0, -STANDARD_GRAVITY)


def _skew(w: np.ndarray) -> np.ndarray:
    """``[w]`` of each row of ``w`` (shape (..., 3)): (..., 3, 3)."""
    out = np.zeros(w.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = w[..., 2], -w[..., 1], w[..., 0]
    return out


def _adjoints(T: np.ndarray) -> np.ndarray:
    """``Ad(T)`` of stacked poses (..., 4, 4): (..., 6, 6), ``[[R, 0], [[p] R, R]]``."""
    R, p = T[..., :3, :3], T[..., :3, 3]
    Ad = np.zeros(T.shape[:-2] + (6, 6))
    Ad[..., :3, :3] = R
    Ad[..., 3:, 3:] = R
    Ad[..., 3:, :3] = _skew(p) @ R
    return Ad


def _ad(V: np.ndarray) -> np.ndarray:
    """``ad(V)`` of stacked twists (..., 6): (..., 6, 6), ``[[[w], 0], [[v], [w]]]``."""
    W, U = _skew(V[..., :3]), _skew(V[..., 3:])
    out = np.zeros(V.shape[:-1] + (6, 6))
    out[..., :3, :3] = W
    out[..., 3:, 3:] = W
    out[..., 3:, :3] = U
    return out


def _inverses(T: np.ndarray) -> np.ndarray:
    R, p = T[..., :3, :3], T[..., :3, 3]
    out = np.zeros_like(T)
    Rt = np.swapaxes(R, -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -(Rt @ p[..., None])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def _mv(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    return (A @ x[..., None])[..., 0]


@dataclass(frozen=True, eq=False)
class LinkInertia:
    """The rigid-body inertia of one link, in a frame fixed to it.

    Parameters
    ----------
    mass : float
        kg, >= 0.
    com : array_like, shape (3,)
        Centre of mass in the link frame (m).
    inertia : array_like, shape (3, 3)
        Rotational inertia about the centre of mass, in the link frame's axes
        (kg m^2), symmetric positive semi-definite.
    frame : array_like, shape (4, 4)
        The link frame in the base frame when every joint is at zero (for a planar
        arm: the plane is z = 0).

    Examples
    --------
    >>> li = LinkInertia(2.0, [0.5, 0, 0], np.zeros((3, 3)), np.eye(4))
    >>> li.spatial_inertia()[3:, :3] + 0.0      # m [c]^T: the first moment
    array([[ 0.,  0.,  0.],
           [ 0.,  0.,  1.],
           [ 0., -1.,  0.]])
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray
    frame: np.ndarray

    def __post_init__(self):
        put = object.__setattr__
        put(self, "mass", check_scalar(self.mass, "mass", allow_zero=True,
                                       expected="a mass in kg >= 0"))
        if self.mass < 0:
            raise ValueError(f"mass must be >= 0 kg, got {self.mass}")
        put(self, "com", check_vector(self.com, "com", 3))
        inertia = check_vector(np.asarray(self.inertia, dtype=float).reshape(-1),
                               "inertia", 9).reshape(3, 3)
        if np.abs(inertia - inertia.T).max() > 1e-12 * max(1.0, np.abs(inertia).max()):
            raise ValueError(f"inertia must be symmetric, got {inertia.tolist()}")
        if np.linalg.eigvalsh(inertia).min() < -1e-12 * max(1.0, np.abs(inertia).max()):
            raise ValueError(f"inertia must be positive semi-definite, got {inertia.tolist()}")
        put(self, "inertia", inertia)
        put(self, "frame", rigid_pose(self.frame, "frame", 4))

    def spatial_inertia(self) -> np.ndarray:
        """``G`` in the link frame (6x6, angular part first):
        ``[[I_c + m [c]^T [c], m [c]], [m [c]^T, m I]]`` (Lynch and Park Eq. 8.32's
        inertia moved from the centre of mass by ``Ad^T G Ad``)."""
        m, c = self.mass, self.com
        C = _skew(c)
        G = np.zeros((6, 6))
        G[:3, :3] = self.inertia + m * C.T @ C
        G[:3, 3:] = m * C
        G[3:, :3] = m * C.T
        G[3:, 3:] = m * np.eye(3)
        return G


def bar_inertia(mass: float, length: float, frame, axis=(1.0, 0.0, 0.0)) -> LinkInertia:
    """A uniform thin bar from the frame's origin along ``axis`` (unit, link frame).

    Centre of mass at ``length / 2`` along the axis, rotational inertia
    ``m L^2 / 12`` about every line through it perpendicular to the bar, 0 about the
    bar itself.

    Examples
    --------
    >>> b = bar_inertia(12.0, 1.0, np.eye(4))
    >>> b.com.tolist(), np.diag(b.inertia).tolist()
    ([0.5, 0.0, 0.0], [0.0, 1.0, 1.0])
    """
    mass = check_scalar(mass, "mass", positive=True, expected="a mass in kg > 0")
    length = check_scalar(length, "length", positive=True, expected="a length in m > 0")
    u = check_vector(axis, "axis", 3)
    if abs(np.linalg.norm(u) - 1.0) > 1e-9:
        raise ValueError(f"axis must be a unit vector, got {u.tolist()}")
    Ic = mass * length ** 2 / 12.0 * (np.eye(3) - np.outer(u, u))
    return LinkInertia(mass, 0.5 * length * u, Ic, frame)


@dataclass(frozen=True, eq=False)
class ArmDynamics:
    """An arm with link inertias and gravity: its inverse dynamics (RNEA, screw form).

    Parameters
    ----------
    arm : Arm
    links : sequence of LinkInertia
        One per link moved by a joint (links ``1 .. n``; the base carries no load).
    gravity : array_like, shape (3,) or (2,)
        Gravity's acceleration in the base frame (m/s^2); 2 components for a planar
        arm (in its plane).
    name : str
        Where the inertias come from, for messages and tables.
    urdf : pathlib.Path, optional
        The URDF whose inertias these are (:func:`urdf_dynamics`), for
        :meth:`pinocchio_inverse_dynamics`.
    urdf_joints : tuple of str
        The URDF's joints for the arm's joints, in order.

    Examples
    --------
    >>> dyn = p3r_dynamics()
    >>> tau = dyn.inverse_dynamics(np.zeros(4), np.zeros(4), np.zeros(4))
    >>> round(float(tau[0]), 9), round(float(tau[1]), 6)   # no force on the rail; B holds
    (0.0, 1225.83125)
    """

    arm: Arm
    links: tuple
    gravity: np.ndarray
    name: str = "dynamics"
    urdf: Path | None = None
    urdf_joints: tuple = ()
    _frames: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        arm = self.arm
        if not isinstance(arm, Arm):
            raise ValueError(f"arm must be an Arm, got {type(arm).__name__}")
        links = tuple(self.links)
        if len(links) != arm.n:
            raise ValueError(f"links needs one LinkInertia per joint of arm {arm.name!r} "
                             f"({arm.n}), got {len(links)}")
        for i, li in enumerate(links):
            if not isinstance(li, LinkInertia):
                raise ValueError(f"links[{i}] must be a LinkInertia, got "
                                 f"{describe_value(li)}")
        g = check_vector(self.gravity, "gravity", 2 if arm.planar else 3)
        if arm.planar:
            g = np.array([g[0], g[1], 0.0])
        put = object.__setattr__
        put(self, "links", links)
        put(self, "gravity", g)
        S = arm.home_screws
        M = arm.home_pose
        if arm.planar:
            S = np.array([to_spatial(s) for s in S])
            M4 = np.eye(4)
            M4[:2, :2], M4[:2, 3] = M[:2, :2], M[:2, 2]
            M = M4
        chain = OpenChain(arm.joints, S, M, arm.kinds)
        frames = np.array([li.frame for li in links])
        # joint i's screw in link frame {i}: A_i = Ad(M_i^-1) S_i
        A = _mv(_adjoints(_inverses(frames)), S)
        G = np.array([li.spatial_inertia() for li in links])
        put(self, "_frames", frames)
        self.__dict__.update(_chain=chain, _A=A, _G=G)

    @property
    def screws_in_links(self) -> np.ndarray:
        """``A_i``: each joint's screw in its link's frame, shape (n, 6)."""
        return self._A.copy()

    def _states(self, q, qd, qdd):
        n = self.arm.n
        arrays = []
        for name, x in (("q", q), ("qd", qd), ("qdd", qdd)):
            try:
                a = np.asarray(x, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"{name} must be numbers, got {describe_value(x)}") from None
            if a.ndim not in (1, 2) or a.shape[-1] != n:
                raise ValueError(f"{name} must have shape ({n},) or (samples, {n}) (one "
                                 f"column per joint {list(self.arm.joints)}), got {a.shape}")
            if not np.isfinite(a).all():
                raise ValueError(f"{name} must be finite")
            arrays.append(np.atleast_2d(a))
        shapes = {a.shape for a in arrays}
        if len(shapes) != 1:
            raise ValueError(f"q, qd and qdd must have the same shape, got "
                             f"{[a.shape for a in arrays]}")
        return np.ndim(np.asarray(q)) == 1, arrays

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """Joint forces ``tau = M(q) qdd + c(q, qd) + g(q)`` by the RNEA (Lynch & Park 8.3.2).

        Parameters
        ----------
        q, qd, qdd : array_like, shape (n,) or (samples, n)

        Returns
        -------
        numpy.ndarray, shape (n,) or (samples, n)
            N m for revolute joints, N for prismatic ones.
        """
        single, (Q, Qd, Qdd) = self._states(q, qd, qdd)
        k, n = Q.shape
        P = self._chain.stacked_transforms(Q)           # (k, n + 1, 4, 4)
        T = P[:, 1:] @ self._frames                      # link frames {i} in the base
        A, G = self._A, self._G
        Vd0 = np.concatenate([np.zeros(3), -self.gravity])
        V = np.zeros((k, 6))
        Vd = np.tile(Vd0, (k, 1))
        Tprev = np.tile(np.eye(4), (k, 1, 1))
        Ads, Vs, Vds = [], [], []
        for i in range(n):
            Ad = _adjoints(_inverses(T[:, i]) @ Tprev)   # Ad(T_i,i-1)
            Ai = A[i]
            V = _mv(Ad, V) + Ai * Qd[:, i:i + 1]
            Vd = (_mv(Ad, Vd) + _mv(_ad(V), Ai) * Qd[:, i:i + 1] + Ai * Qdd[:, i:i + 1])
            Ads.append(Ad)
            Vs.append(V)
            Vds.append(Vd)
            Tprev = T[:, i]
        tau = np.zeros((k, n))
        F = np.zeros((k, 6))
        for i in range(n - 1, -1, -1):
            Gi = G[i]
            F_here = (Vds[i] @ Gi.T) - _mv(np.swapaxes(_ad(Vs[i]), -1, -2), Vs[i] @ Gi.T)
            if i + 1 < n:
                F_here = F_here + _mv(np.swapaxes(Ads[i + 1], -1, -2), F)
            F = F_here
            tau[:, i] = F @ A[i]
        return tau[0] if single else tau

    def pinocchio_inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """The same joint forces by Pinocchio's RNEA on the URDF (:func:`urdf_dynamics`).

        Raises
        ------
        ValueError
            If these dynamics were not read from a URDF.
        """
        if self.urdf is None:
            raise ValueError(f"{self.name!r} was not read from a URDF: Pinocchio has no "
                             f"model of it")
        single, (Q, Qd, Qdd) = self._states(q, qd, qdd)
        pin, model = _reduced_model(self.urdf, self.urdf_joints)
        model.gravity.linear = self.gravity
        data = model.createData()
        tau = np.array([pin.rnea(model, data, a, b, c).copy()
                        for a, b, c in zip(Q, Qd, Qdd, strict=True)])
        return tau[0] if single else tau


def p3r_dynamics(links=(2.0, 2.0, 1.0), density: float = P3R_BAR_DENSITY,
                 carriage_mass: float = P3R_CARRIAGE_MASS,
                 gravity=P3R_GRAVITY) -> ArmDynamics:
    """The P3R (:func:`~p3rlib.arms.catalog.p3r_arm`) with illustrative inertias.

    Link 1 (the carriage, moved by ``A``) is a point mass ``carriage_mass`` on the
    axis of ``B``; links 2, 3, 4 are uniform thin bars B-C, C-D and D-tool of mass
    ``density * length`` (:func:`bar_inertia`), each link frame at its joint's axis
    with the base's axes. The plane is vertical, gravity along -y
    (:data:`P3R_GRAVITY`). None of these numbers is the paper's: it gives no masses.

    Examples
    --------
    >>> [li.mass for li in p3r_dynamics().links]
    [20.0, 20.0, 20.0, 10.0]
    """
    arm = p3r_arm(links)
    L1, L2, L3 = (float(x) for x in check_vector(links, "links", 3))
    density = check_scalar(density, "density", positive=True, expected="kg/m > 0")
    carriage_mass = check_scalar(carriage_mass, "carriage_mass", positive=True,
                                 expected="kg > 0")

    def at(x: float) -> np.ndarray:
        T = np.eye(4)
        T[0, 3] = x
        return T

    lis = [LinkInertia(carriage_mass, np.zeros(3), np.zeros((3, 3)), at(0.0)),
           bar_inertia(density * L1, L1, at(0.0)),
           bar_inertia(density * L2, L2, at(L1)),
           bar_inertia(density * L3, L3, at(L1 + L2))]
    return ArmDynamics(arm, lis, gravity, name="p3r (illustrative uniform bars)")


def _pinocchio():
    try:
        import pinocchio as pin
    except ModuleNotFoundError as e:
        from .robots import RobotsMissing
        raise RobotsMissing('Pinocchio is not installed; install the robots extra: '
                            'python -m pip install "p3rlib[robots]"') from e
    return pin


def _reduced_model(urdf: Path, joints):
    """Pinocchio's model of ``urdf`` with every joint but ``joints`` locked at zero."""
    pin = _pinocchio()
    model = pin.buildModelFromUrdf(str(urdf))
    names = list(model.names)
    missing = [j for j in joints if j not in names]
    if missing:
        raise ValueError(f"URDF {urdf} has no joint(s) {missing}; its joints are {names[1:]}")
    lock = [model.getJointId(nm) for nm in names[1:] if nm not in joints]
    if lock:
        model = pin.buildReducedModel(model, lock, pin.neutral(model))
    if list(model.names)[1:] != list(joints):
        raise ValueError(f"the URDF's joints {list(model.names)[1:]} are not in the order "
                         f"{list(joints)}")
    if model.nq != len(joints) or model.nv != len(joints):
        raise ValueError(f"the URDF's joints {list(joints)} are not all one-degree-of-freedom "
                         f"(nq = {model.nq})")
    return pin, model


def urdf_dynamics(arm: Arm, urdf, joints, tol: float = 1e-9) -> ArmDynamics:
    """``arm`` with the link inertias of a URDF, read by Pinocchio (``[robots]`` extra).

    Every joint of the URDF but ``joints`` is locked at zero
    (``pinocchio.buildReducedModel``; the locked links' and fixed links' inertias
    join their parent's, as Pinocchio merges them). Link frame ``{i}`` is the URDF's
    frame of joint ``i`` at zero, and its inertia Pinocchio's ``model.inertias[i]``.

    Before anything is used, the URDF's zero configuration is checked to be the
    arm's home: joint ``i``'s screw ``A_i = Ad(M_i^-1) S_i`` in that frame must be
    the URDF joint's own axis (its motion subspace) to ``tol``.

    Raises
    ------
    ValueError
        A joint missing from the URDF, or a screw that differs (saying which joint
        and by how much).
    RobotsMissing
        Without Pinocchio.

    Examples
    --------
    >>> from p3rlib.arms.robots import urdf_path
    >>> dyn = urdf_dynamics(panda_arm(), urdf_path("panda"),
    ...                     [f"panda_joint{i}" for i in range(1, 8)])
    >>> round(dyn.links[6].mass, 4)                  # link 7 with the hand and fingers
    1.4955
    """
    if not isinstance(arm, Arm) or arm.planar:
        raise ValueError("urdf_dynamics needs a spatial Arm")
    joints = tuple(joints)
    if len(joints) != arm.n:
        raise ValueError(f"joints must name one URDF joint per joint of arm {arm.name!r} "
                         f"({arm.n}), got {len(joints)}")
    urdf = Path(urdf)
    pin, model = _reduced_model(urdf, joints)
    data = model.createData()
    pin.forwardKinematics(model, data, np.zeros(model.nq))
    lis = []
    for i in range(1, model.njoints):
        I = model.inertias[i]
        lis.append(LinkInertia(float(I.mass), np.array(I.lever), np.array(I.inertia),
                               np.array(data.oMi[i].homogeneous)))
    dyn = ArmDynamics(arm, lis, np.array(model.gravity.linear), name=f"{arm.name} ({urdf.name})",
                      urdf=urdf, urdf_joints=joints)
    pin.computeJointJacobians(model, data, np.zeros(model.nq))
    for i, (j, a) in enumerate(zip(joints, dyn.screws_in_links, strict=True)):
        # column i of joint i's LOCAL Jacobian: the joint's own axis in its frame
        S = np.array(pin.getJointJacobian(model, data, i + 1, pin.LOCAL))[:, i]
        own = np.concatenate([S[3:], S[:3]])  # Pinocchio's [v; w] -> the library's [w; v]
        err = float(np.abs(own - a).max())
        if not err <= tol:
            raise ValueError(f"the URDF's joint {j!r} at zero is not joint "
                             f"{arm.joints[i]!r} of arm {arm.name!r} at home: its screw "
                             f"differs by {err:.3g}")
    return dyn


def panda_dynamics() -> ArmDynamics:
    """The Panda (:func:`~p3rlib.arms.catalog.panda_arm`) with example-robot-data's
    URDF inertias, the hand and fingers (locked) included in link 7.

    Examples
    --------
    >>> dyn = panda_dynamics()
    >>> round(sum(li.mass for li in dyn.links), 4)
    16.8221
    """
    from .robots import urdf_path
    return urdf_dynamics(panda_arm(), urdf_path("panda"),
                         [f"panda_joint{i}" for i in range(1, 8)])


@dataclass(frozen=True, eq=False)
class RunDynamics:
    """Torques and their rates along a run (:func:`run_dynamics`).

    Attributes
    ----------
    joints : tuple of str
        The arm's joints (columns).
    t : numpy.ndarray, shape (k,)
    q, qd, qdd, jerk : numpy.ndarray, shape (k, n)
        The arm's displacements, rates, accelerations (the run's) and jerks
        (central differences of the accelerations).
    tau, tau_rate : numpy.ndarray, shape (k, n)
        Joint torques (N m, or N) and their rates (central differences, N m/s).
    kinds : tuple of str
        ``"R"`` or ``"P"`` per joint (for the units of messages).

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.arms.loop import simulate_arm
    >>> from p3rlib.p3r import Scenario
    >>> rd = run_dynamics(simulate_arm(p3r_scenario(Scenario(dt=0.01)), "abrupt"),
    ...                   p3r_dynamics())
    >>> sorted(rd.peaks()), rd.tau_rate.shape
    (['acceleration', 'jerk', 'torque', 'torque_rate', 'velocity'], (101, 4))
    """

    joints: tuple
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray
    tau: np.ndarray
    tau_rate: np.ndarray
    kinds: tuple = ()

    def series(self, kind: str) -> np.ndarray:
        """The series a limit of ``kind`` (:data:`LIMIT_KINDS`) bounds."""
        names = dict(zip(LIMIT_KINDS, ("qd", "qdd", "jerk", "tau", "tau_rate"), strict=True))
        if kind not in names:
            raise ValueError(f"kind must be one of {list(LIMIT_KINDS)}, got {kind!r}")
        return getattr(self, names[kind])

    def peaks(self) -> dict:
        """kind -> per-joint peak magnitude over the run, shape (n,)."""
        return {k: np.abs(self.series(k)).max(axis=0) for k in LIMIT_KINDS}


def run_dynamics(result, dynamics: ArmDynamics, backend: str = "library") -> RunDynamics:
    """Torques ``tau(t)`` of a run, their rates, and the jerks.

    Parameters
    ----------
    result : Result
        A run of :func:`~p3rlib.arms.loop.simulate_arm` on ``dynamics.arm``, or
        anything with ``t``, ``arm_q``, ``arm_qd``, ``scenario.dt`` and either
        ``arm_qdd`` or ``qdd`` with ``scenario.mechanism.arm_index``.
    dynamics : ArmDynamics
    backend : {"library", "pinocchio"}
        The library's RNEA, or Pinocchio's (dynamics read from a URDF only).

    Returns
    -------
    RunDynamics

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.arms.loop import simulate_arm
    >>> from p3rlib.p3r import Scenario
    >>> rd = run_dynamics(simulate_arm(p3r_scenario(Scenario(dt=0.002)), "smooth"),
    ...                   p3r_dynamics())
    >>> rd.tau.shape
    (501, 4)
    """
    if not isinstance(dynamics, ArmDynamics):
        raise ValueError(f"dynamics must be an ArmDynamics, got {type(dynamics).__name__}")
    arm = result.scenario.mechanism.arm
    if tuple(arm.joints) != dynamics.arm.joints or arm.n != dynamics.arm.n:
        raise ValueError(f"the run's arm {arm.name!r} {list(arm.joints)} is not the arm of "
                         f"{dynamics.name!r} {list(dynamics.arm.joints)}")
    if backend not in ("library", "pinocchio"):
        raise ValueError(f"backend must be 'library' or 'pinocchio', got {backend!r}")
    dt = float(result.scenario.dt)
    q, qd, qdd = _run_states(result)
    solve = (dynamics.inverse_dynamics if backend == "library"
             else dynamics.pinocchio_inverse_dynamics)
    tau = solve(q, qd, qdd)
    return RunDynamics(tuple(arm.joints), np.asarray(result.t), q, qd, qdd,
                       _rate(qdd, dt), tau, _rate(tau, dt), tuple(arm.kinds))


def _run_states(result):
    qdd = getattr(result, "arm_qdd", None)
    if qdd is None:
        qdd = result.qdd[:, result.scenario.mechanism.arm_index]
    return result.arm_q, result.arm_qd, qdd


def run_kinematics(result) -> RunDynamics:
    """A run's rates, accelerations and jerks, without inertias: no torques.

    The :class:`RunDynamics` of :func:`run_dynamics` with ``tau`` and ``tau_rate``
    NaN (not computed): :func:`limit_ratios` gives NaN ratios for them and
    :func:`limit_warnings` checks only velocity, acceleration and jerk.

    Examples
    --------
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.arms.loop import simulate_arm
    >>> from p3rlib.p3r import Scenario
    >>> rk = run_kinematics(simulate_arm(p3r_scenario(Scenario(dt=0.01)), "abrupt"))
    >>> rk.jerk.shape, bool(np.isnan(rk.tau).all())
    ((101, 4), True)
    """
    arm = result.scenario.mechanism.arm
    q, qd, qdd = _run_states(result)
    nan = np.full(np.shape(q), math.nan)
    return RunDynamics(tuple(arm.joints), np.asarray(result.t), q, qd, qdd,
                       _rate(qdd, float(result.scenario.dt)), nan, nan, tuple(arm.kinds))


def _rate(x: np.ndarray, dt: float) -> np.ndarray:
    return np.gradient(x, dt, axis=0) if len(x) > 1 else np.zeros_like(x)


def limit_ratios(run: RunDynamics, limits: ActuatorLimits) -> list[dict]:
    """Per joint: the peak of each quantity over the run and its ratio to the limit.

    Returns
    -------
    list of dict
        One per joint: ``joint``, and for each kind of :data:`LIMIT_KINDS` the
        ``peak_<kind>`` and ``ratio_<kind>`` (peak / bound; NaN where there is no
        bound).

    Examples
    --------
    >>> from p3rlib.arms.actuators import p3r_limits
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.arms.loop import simulate_arm
    >>> from p3rlib.p3r import Scenario
    >>> r = simulate_arm(p3r_scenario(Scenario(dt=0.002)), "smooth")
    >>> rows = limit_ratios(run_dynamics(r, p3r_dynamics()), p3r_limits())
    >>> rows[0]["joint"], math.isnan(rows[0]["ratio_torque"])
    ('A', True)
    """
    if not isinstance(limits, ActuatorLimits):
        raise ValueError(f"limits must be an ActuatorLimits, got {type(limits).__name__}")
    if tuple(limits.joints) != tuple(run.joints):
        raise ValueError(f"the limits are for joints {list(limits.joints)}, the run has "
                         f"{list(run.joints)}")
    peaks = run.peaks()
    rows = []
    for i, j in enumerate(run.joints):
        row = {"joint": j}
        for k in LIMIT_KINDS:
            b = float(getattr(limits, k)[i])
            p = float(peaks[k][i])
            row[f"peak_{k}"] = p
            row[f"ratio_{k}"] = p / b if math.isfinite(b) else math.nan
        rows.append(row)
    return rows


_UNITS = {"velocity": ("rad/s", "m/s"), "acceleration": ("rad/s^2", "m/s^2"),
          "jerk": ("rad/s^3", "m/s^3"), "torque": ("N m", "N"),
          "torque_rate": ("N m/s", "N/s")}


def limit_warnings(run: RunDynamics, limits: ActuatorLimits) -> list[str]:
    """One line per joint that exceeds a limit somewhere in the run; empty if none does.

    Each line names the joint and, for every limit it exceeds, the peak, its ratio to
    the bound, the bound and the time of the peak.

    Examples
    --------
    >>> from p3rlib.arms.actuators import ActuatorLimits
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.arms.loop import simulate_arm
    >>> from p3rlib.p3r import Scenario
    >>> rd = run_dynamics(simulate_arm(p3r_scenario(Scenario(dt=0.002)), "smooth"),
    ...                   p3r_dynamics())
    >>> lim = ActuatorLimits(rd.joints, velocity=[6.0, 1.0, 3.0, 2.0], source="a test")
    >>> print("\\n".join(limit_warnings(rd, lim)))
    B exceeds velocity 1.47 rad/s = 1.47x its limit 1 rad/s (t = 0.380 s)
    """
    if not isinstance(limits, ActuatorLimits):
        raise ValueError(f"limits must be an ActuatorLimits, got {type(limits).__name__}")
    if tuple(limits.joints) != tuple(run.joints):
        raise ValueError(f"the limits are for joints {list(limits.joints)}, the run has "
                         f"{list(run.joints)}")
    kinds = run.kinds or ("R",) * len(run.joints)
    lines = []
    for i, j in enumerate(run.joints):
        parts = []
        for kind in LIMIT_KINDS:
            b = float(getattr(limits, kind)[i])
            x = np.abs(run.series(kind)[:, i])
            if not math.isfinite(b) or np.isnan(x).all():  # no bound, or not computed
                continue
            k = int(np.nanargmax(x))
            if x[k] > b:
                unit = _UNITS[kind][0 if kinds[i] == "R" else 1]
                parts.append(f"{kind.replace('_', ' ')} {x[k]:.3g} {unit} = {x[k] / b:.3g}x "
                             f"its limit {b:.4g} {unit} (t = {run.t[k]:.3f} s)")
        if parts:
            lines.append(f"{j} exceeds " + "; ".join(parts))
    return lines


def _outside_p3rlib() -> int:
    """The ``stacklevel`` of the first caller outside the library (for ``warnings.warn``)."""
    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_globals.get("__name__", "").startswith("p3rlib."):
        frame, level = frame.f_back, level + 1
    return level


def warn_limits(result, limits="published", dynamics: ArmDynamics | None = None) -> list[str]:
    """Warn a :class:`~p3rlib.arms.actuators.LimitWarning` per joint of a run beyond a limit.

    Parameters
    ----------
    result : Result
        A run of :func:`~p3rlib.arms.loop.simulate_arm`.
    limits : ActuatorLimits, "published" or None
        The bounds; ``"published"`` for the arm's own
        (:func:`~p3rlib.arms.actuators.published_limits`: the Panda's, a URDF's);
        ``None``, or an arm with no published limits, checks nothing.
    dynamics : ArmDynamics, optional
        The arm's inertias: with them the torques and torque rates are checked too
        (:func:`run_dynamics`); without, velocity, acceleration and jerk
        (:func:`run_kinematics`).

    Returns
    -------
    list of str
        The lines warned (:func:`limit_warnings`), one per joint beyond a limit.

    Examples
    --------
    >>> import warnings
    >>> from p3rlib.arms.actuators import ActuatorLimits
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.arms.loop import simulate_arm
    >>> from p3rlib.p3r import Scenario
    >>> r = simulate_arm(p3r_scenario(Scenario(dt=0.002)), "smooth")
    >>> lim = ActuatorLimits(("A", "B", "C", "D"), velocity=[6.0, 1.0, 3.0, 2.0], source="a test")
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     lines = warn_limits(r, lim)
    >>> [str(w.message) for w in caught] == lines, lines[0].split()[:3]
    (True, ['B', 'exceeds', 'velocity'])
    """
    if getattr(getattr(result, "scenario", None), "mechanism", None) is None:
        raise ValueError(f"result must be a run of simulate_arm, got "
                         f"{type(result).__name__}")
    if isinstance(limits, str):
        if limits != "published":
            raise ValueError(f"limits must be an ActuatorLimits, 'published' or None, got "
                             f"{limits!r}")
        limits = published_limits(result.scenario.mechanism.arm)
    if limits is None:
        return []
    run = run_kinematics(result) if dynamics is None else run_dynamics(result, dynamics)
    lines = limit_warnings(run, limits)
    level = _outside_p3rlib()
    for line in lines:
        warnings.warn(line, LimitWarning, stacklevel=level)
    return lines
