"""Actuator limits of the catalogued arms, each with the page it comes from.

:class:`ActuatorLimits` holds, per joint, the largest allowed magnitude of the
joint rate ``|q_dot|``, acceleration ``|q_ddot|``, jerk ``|q_dddot|``, torque
``|tau|`` and torque rate ``|tau_dot|`` (``inf`` where nothing is published), with
the source of the numbers.

* :data:`PANDA_LIMITS_SOURCE` / :func:`panda_limits`: Franka Emika's published
  joint-space limits of the Panda (Franka Emika Robot, FER).
* The P3R is the paper's planar example (Sec. 6); no manufacturer builds it, so it
  has **no** published limits: :func:`p3r_limits` gives none (every bound ``inf``),
  and the paper states none either.
* :func:`published_limits`: the limits an arm comes with (the Panda's, or a URDF's
  ``<limit velocity effort>``), or ``None``; :class:`LimitWarning` is what a run beyond
  them warns with (:func:`p3rlib.arms.dynamics.warn_limits`, called by
  :func:`~p3rlib.arms.loop.simulate_arm`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinematics.graph import names_tuple
from ..kinematics.screws import describe_value

__all__ = ["LIMIT_KINDS", "ActuatorLimits", "PANDA_LIMITS_SOURCE", "PANDA_VELOCITY",
           "PANDA_ACCELERATION", "PANDA_JERK", "PANDA_TORQUE", "PANDA_TORQUE_RATE",
           "panda_limits", "p3r_limits", "LimitWarning", "published_limits"]

#: The quantities an :class:`ActuatorLimits` bounds, in the order of its fields.
LIMIT_KINDS: tuple[str, ...] = ("velocity", "acceleration", "jerk", "torque", "torque_rate")

#: Where the Panda's numbers below come from. Franka Emika, *Franka Control Interface
#: (FCI) documentation*, page "Robot and interface specifications", section "Limits for
#: Panda", joint-space table: https://frankaemika.github.io/docs/control_parameters.html
#: (documentation of libfranka 0.15.0). The table's source file is
#: ``source/control-parameters-joint-panda.csv`` of https://github.com/frankaemika/docs,
#: last changed by commit 73f863bb ("document FR3 limits", 2022-08-25) and unchanged at
#: the snapshot read here (commit 1da6bd33, 2025-08-14). Read through the session's
#: stored copy of that repository; nothing is downloaded at run time. The page calls the
#: rate, acceleration and jerk bounds *necessary* conditions (a command beyond them
#: aborts the motion) and the torque and torque-rate bounds *recommended* ones for
#: joint and Cartesian motion generators (the torque rate is *necessary* for torque
#: controllers).
PANDA_LIMITS_SOURCE = (
    "Franka Emika, FCI documentation, 'Robot and interface specifications', 'Limits for "
    "Panda' (https://frankaemika.github.io/docs/control_parameters.html, libfranka 0.15.0; "
    "github.com/frankaemika/docs source/control-parameters-joint-panda.csv, commit 73f863bb "
    "of 2022-08-25, unchanged at 1da6bd33 of 2025-08-14)")
#: Joint rate limits, joints 1 to 7 (rad/s), :data:`PANDA_LIMITS_SOURCE`.
PANDA_VELOCITY = (2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100)
#: Joint acceleration limits, joints 1 to 7 (rad/s^2), :data:`PANDA_LIMITS_SOURCE`.
PANDA_ACCELERATION = (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)
#: Joint jerk limits, joints 1 to 7 (rad/s^3), :data:`PANDA_LIMITS_SOURCE`.
PANDA_JERK = (7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0)
#: Joint torque limits, joints 1 to 7 (N m), :data:`PANDA_LIMITS_SOURCE`.
PANDA_TORQUE = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
#: Joint torque-rate limits, joints 1 to 7 (N m/s), :data:`PANDA_LIMITS_SOURCE`.
PANDA_TORQUE_RATE = (1000.0,) * 7


def _bounds(values, n: int, kind: str, joints) -> np.ndarray:
    if values is None:
        out = np.full(n, math.inf)
    else:
        try:
            out = np.array(values, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"{kind} must be {n} positive numbers (one per joint "
                             f"{list(joints)}), got {describe_value(values)}") from None
        if out.size != n:
            raise ValueError(f"{kind} must have one bound per joint {list(joints)}, "
                             f"got {out.size}")
        bad = [j for j, v in zip(joints, out, strict=True) if not v > 0]
        if bad:
            raise ValueError(f"{kind} of joint {bad[0]!r} must be a positive bound "
                             f"(inf for none), got {out[list(joints).index(bad[0])]}")
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class ActuatorLimits:
    """Per-joint bounds on ``|q_dot|, |q_ddot|, |q_dddot|, |tau|, |tau_dot|`` and their source.

    Parameters
    ----------
    joints : sequence of str
        The arm's joint names, base outwards.
    velocity, acceleration, jerk, torque, torque_rate : sequence of float, optional
        One positive bound per joint (rad/s, rad/s^2, rad/s^3, N m, N m/s for a
        revolute joint; m/s, m/s^2, m/s^3, N, N/s for a prismatic one); ``inf`` or
        ``None`` for no bound.
    source : str
        Where the numbers come from (a page and its version), or why there are none.

    Examples
    --------
    >>> lim = panda_limits()
    >>> lim.bound("j5", "torque"), lim.bound("j1", "velocity")
    (12.0, 2.175)
    >>> ActuatorLimits(("a",), velocity=[0.0], source="x")
    Traceback (most recent call last):
    ...
    ValueError: velocity of joint 'a' must be a positive bound (inf for none), got 0.0
    """

    joints: tuple[str, ...]
    velocity: np.ndarray | None = None
    acceleration: np.ndarray | None = None
    jerk: np.ndarray | None = None
    torque: np.ndarray | None = None
    torque_rate: np.ndarray | None = None
    source: str = ""

    def __post_init__(self):
        joints = names_tuple(self.joints, "joints")
        object.__setattr__(self, "joints", joints)
        for kind in LIMIT_KINDS:
            object.__setattr__(self, kind, _bounds(getattr(self, kind), len(joints), kind,
                                                   joints))
        if not isinstance(self.source, str) or not self.source:
            raise ValueError("source must say where the limits come from (a page and its "
                             "version), or why there are none")

    def bound(self, joint: str, kind: str) -> float:
        """The bound on ``kind`` (one of :data:`LIMIT_KINDS`) of ``joint``; inf if none."""
        if kind not in LIMIT_KINDS:
            raise ValueError(f"kind must be one of {list(LIMIT_KINDS)}, got {kind!r}")
        if joint not in self.joints:
            raise ValueError(f"unknown joint {joint!r}; joints are {list(self.joints)}")
        return float(getattr(self, kind)[self.joints.index(joint)])

    @property
    def any(self) -> bool:
        """Whether at least one bound is finite."""
        return any(np.isfinite(getattr(self, k)).any() for k in LIMIT_KINDS)


def panda_limits(joints=("j1", "j2", "j3", "j4", "j5", "j6", "j7")) -> ActuatorLimits:
    """The Panda's published joint-space limits (:data:`PANDA_LIMITS_SOURCE`).

    Examples
    --------
    >>> panda_limits().acceleration.tolist()
    [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]
    """
    return ActuatorLimits(joints, PANDA_VELOCITY, PANDA_ACCELERATION, PANDA_JERK,
                          PANDA_TORQUE, PANDA_TORQUE_RATE, PANDA_LIMITS_SOURCE)


def p3r_limits(joints=("A", "B", "C", "D")) -> ActuatorLimits:
    """No limits: the P3R is the paper's example (Sec. 6), built by no manufacturer.

    Examples
    --------
    >>> p3r_limits().any
    False
    """
    return ActuatorLimits(joints, source="none: the P3R is the paper's planar example "
                                         "(Sec. 6); no manufacturer publishes its limits")


class LimitWarning(UserWarning):
    """A run beyond its arm's actuator limits: one warning per joint, its message one line.

    The line names the joint and, for every quantity beyond its bound (velocity,
    acceleration, jerk; torque and torque rate where the torques were computed), the
    peak, its ratio to the bound, the bound and the time of the peak. Silence it with
    ``warnings.simplefilter("ignore", LimitWarning)`` or ``simulate_arm(..., limits=None)``.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     warnings.warn("j1 exceeds velocity ...", LimitWarning)
    >>> issubclass(caught[0].category, UserWarning), str(caught[0].message)
    (True, 'j1 exceeds velocity ...')
    """


def _is_panda(arm) -> bool:
    from .catalog import PANDA_LIMITS  # the catalogue's joint ranges, from the same page

    lim = getattr(arm, "limits", None)
    return (getattr(arm, "name", None) == "panda" and getattr(arm, "n", 0) == 7
            and tuple(getattr(arm, "kinds", ())) == ("R",) * 7 and lim is not None
            and np.shape(lim) == (7, 2)
            and bool(np.allclose(lim, PANDA_LIMITS, rtol=0.0, atol=1e-9)))


def published_limits(arm) -> ActuatorLimits | None:
    """The actuator limits ``arm`` comes with, or ``None`` if it has none.

    * The Panda (an arm named ``"panda"`` with 7 revolute joints and Franka's joint
      ranges :data:`~p3rlib.arms.catalog.PANDA_LIMITS`: :func:`~p3rlib.arms.catalog.panda_arm`,
      or ``urdf_arm("panda")``): :func:`panda_limits` on its joint names.
    * An arm read from a URDF with finite ``<limit velocity>`` or ``<limit effort>``
      (:class:`~p3rlib.arms.urdf.UrdfArm`): those, as velocity and torque bounds,
      the file named as their source.
    * Any other arm (the P3R among them): ``None``.

    Examples
    --------
    >>> from p3rlib.arms.catalog import p3r_arm, panda_arm
    >>> published_limits(panda_arm()).bound("j1", "acceleration")
    15.0
    >>> published_limits(p3r_arm()) is None
    True
    """
    if _is_panda(arm):
        return panda_limits(tuple(arm.joints))
    velocity = getattr(arm, "velocity_limits", None)
    effort = getattr(arm, "effort_limits", None)
    finite = [x for x in (velocity, effort) if x is not None and np.isfinite(x).any()]
    if not finite:
        return None
    return ActuatorLimits(tuple(arm.joints), velocity=velocity, torque=effort,
                          source=f"the <limit velocity effort> tags of the URDF "
                                 f"{getattr(arm, 'source', '') or arm.name}")
