"""Classic teaching mechanisms solved with the Davies method: four-bar, slider-crank, arms.

Positions come from closed-form loop closure; screws from the joint positions;
rates from :class:`~p3rlib.kinematics.davies.DaviesModel`. These are the worked examples of
the notebooks on the circulation law and on graphs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .chains import OpenChain
from .davies import DaviesModel
from .graph import Joint, MechanismGraph, names_tuple
from .screws import check_scalar, describe_value, exp_twist, planar_prismatic, planar_revolute

__all__ = ["FourBar", "SliderCrank", "planar_arm", "planar_arm_jacobian"]


def _single_loop(kinds: str) -> MechanismGraph:
    """Graph of a four-link loop: ``a`` 0-1, ``b`` 1-2, ``c`` 2-3, ``d`` 0-3, of the given kinds."""
    links = (("0", "1"), ("1", "2"), ("2", "3"), ("0", "3"))
    return MechanismGraph([Joint(n, *ab, kind=k) for n, ab, k in zip("abcd", links, kinds,
                                                                     strict=True)])


def _length(value, name: str) -> float:
    """A link length: a finite number > 0 (m)."""
    return check_scalar(value, name, positive=True, expected="a positive finite length in m")


def _branch(value) -> float:
    """The assembly branch: +1 or -1."""
    b = check_scalar(value, "branch")
    if b not in (1.0, -1.0):
        raise ValueError(f"branch must be +1 or -1 (the two assemblies), "
                         f"got {describe_value(value)}")
    return b


def _circle_intersection(p, r1, q, r2, branch: float):
    d = math.dist(p, q)
    if d == 0 or d > r1 + r2 or d < abs(r1 - r2):
        raise ValueError("the loop cannot close in this position (links too short or long)")
    a = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
    h = math.sqrt(max(r1 * r1 - a * a, 0.0))
    ex, ey = (q[0] - p[0]) / d, (q[1] - p[1]) / d
    mx, my = p[0] + a * ex, p[1] + a * ey
    return np.array([mx - branch * h * ey, my + branch * h * ex])


@dataclass(frozen=True)
class FourBar:
    """Planar four-bar linkage: crank ``a`` at the origin, rocker pivot at ``(ground, 0)``.

    Links: ``0`` ground, ``1`` crank, ``2`` coupler, ``3`` rocker. Joints (all
    revolute): ``a`` ground-crank at O2, ``b`` crank-coupler at A, ``c``
    coupler-rocker at B, ``d`` ground-rocker at O4. Lengths in metres.

    Examples
    --------
    >>> fb = FourBar()
    >>> rates = fb.rates(np.pi / 3, 1.0)
    >>> sorted(rates)
    ['a', 'b', 'c', 'd']
    >>> rates["a"]
    1.0
    """

    ground: float = 2.0
    crank: float = 0.8
    coupler: float = 2.2
    rocker: float = 1.4
    branch: float = 1.0

    def __post_init__(self):
        for name in ("ground", "crank", "coupler", "rocker"):
            object.__setattr__(self, name, _length(getattr(self, name), name))
        object.__setattr__(self, "branch", _branch(self.branch))

    @cached_property
    def graph(self) -> MechanismGraph:
        """Mechanism graph: one circuit through the four joints."""
        return _single_loop("RRRR")

    def model(self, primaries=("a",)) -> DaviesModel:
        """Davies split with the given primary joint (default: the crank)."""
        return DaviesModel(self.graph, tuple(primaries))

    def points(self, theta: float) -> dict[str, np.ndarray]:
        """Joint positions for crank angle ``theta`` (rad): keys O2, A, B, O4."""
        theta = check_scalar(theta, "theta")
        o2, o4 = np.zeros(2), np.array([self.ground, 0.0])
        a = self.crank * np.array([math.cos(theta), math.sin(theta)])
        b = _circle_intersection(a, self.coupler, o4, self.rocker, self.branch)
        return {"O2": o2, "A": a, "B": b, "O4": o4}

    def screws(self, theta: float) -> dict[str, np.ndarray]:
        """Planar screws of the four joints at crank angle ``theta``."""
        p = self.points(theta)
        return {"a": planar_revolute(p["O2"]), "b": planar_revolute(p["A"]),
                "c": planar_revolute(p["B"]), "d": planar_revolute(p["O4"])}

    def rates(self, theta: float, omega: float, primary: str = "a") -> dict[str, float]:
        """All relative joint rates (rad/s) when joint ``primary`` turns at ``omega``."""
        qd = self.model((primary,)).rates(self.screws(theta), [omega])
        return {n: float(v) for n, v in zip(self.graph.joint_names, qd, strict=True)}

    def joint_angles(self, theta: float) -> dict[str, float]:
        """Relative joint displacements (rad) at crank angle ``theta``, from closed-form positions.

        Each joint's displacement is the angle of its child link minus that of its
        parent link (the ground has angle 0): ``a`` the crank angle, ``b`` coupler
        minus crank, ``c`` rocker minus coupler, ``d`` the rocker angle. Their time
        derivatives are the rates of :meth:`rates`; the angles are not wrapped.

        Examples
        --------
        >>> ang = FourBar().joint_angles(np.pi / 3)
        >>> round(ang["a"] + ang["b"] + ang["c"] - ang["d"], 12)   # the loop closes
        0.0
        """
        p = self.points(theta)
        coupler = math.atan2(p["B"][1] - p["A"][1], p["B"][0] - p["A"][0])
        rocker = math.atan2(p["B"][1] - p["O4"][1], p["B"][0] - p["O4"][0])
        return {"a": float(theta), "b": coupler - theta, "c": rocker - coupler, "d": rocker}


@dataclass(frozen=True)
class SliderCrank:
    """Slider-crank: crank ``a`` at the origin, rod ``b``-``c``, slider ``d`` along x.

    The slider's line is ``y = offset``. Joints: ``a`` ground-crank, ``b``
    crank-rod at A, ``c`` rod-slider at B (revolute), ``d`` ground-slider
    (prismatic along x). Lengths in metres.

    Examples
    --------
    >>> sc = SliderCrank()
    >>> abs(round(sc.rates(0.0, 1.0)["d"], 12))   # at the dead centre the slider stops
    0.0
    """

    crank: float = 0.5
    rod: float = 1.5
    offset: float = 0.0

    def __post_init__(self):
        for name in ("crank", "rod"):
            object.__setattr__(self, name, _length(getattr(self, name), name))
        object.__setattr__(self, "offset", check_scalar(self.offset, "offset"))

    @cached_property
    def graph(self) -> MechanismGraph:
        """Mechanism graph: one circuit; the slider ``d`` is prismatic."""
        return _single_loop("RRRP")

    def points(self, theta: float) -> dict[str, np.ndarray]:
        """Joint positions (O, A, B) for crank angle ``theta``."""
        theta = check_scalar(theta, "theta")
        a = self.crank * np.array([math.cos(theta), math.sin(theta)])
        dy = self.offset - a[1]
        if abs(dy) > self.rod:
            raise ValueError("the rod is too short to reach the slider line here")
        b = np.array([a[0] + math.sqrt(self.rod ** 2 - dy ** 2), self.offset])
        return {"O": np.zeros(2), "A": a, "B": b}

    def screws(self, theta: float) -> dict[str, np.ndarray]:
        """Planar screws of the four joints."""
        p = self.points(theta)
        return {"a": planar_revolute(p["O"]), "b": planar_revolute(p["A"]),
                "c": planar_revolute(p["B"]), "d": planar_prismatic([1.0, 0.0])}

    def rates(self, theta: float, omega: float) -> dict[str, float]:
        """Joint rates (rad/s; m/s for ``d``) when the crank turns at ``omega``."""
        qd = DaviesModel(self.graph, ("a",)).rates(self.screws(theta), [omega])
        return {n: float(v) for n, v in zip(self.graph.joint_names, qd, strict=True)}


def planar_arm(lengths, names=None) -> OpenChain:
    """Planar serial arm of revolute joints, stretched along x at home.

    Parameters
    ----------
    lengths : sequence of float
        Link lengths in metres; joint ``i`` sits at the sum of the first ``i``.
    names : sequence of str, optional
        Joint names (default ``j1, j2, ...``).

    Examples
    --------
    >>> arm = planar_arm([1.0, 1.0])
    >>> np.round(arm.pose([np.pi / 2, -np.pi / 2])[:2, 2], 12)
    array([1., 1.])
    """
    if isinstance(lengths, (str, bytes)) or not hasattr(lengths, "__len__") \
            or np.ndim(lengths) != 1:
        raise ValueError(f"lengths must be a sequence of positive lengths, "
                         f"got {describe_value(lengths)}")
    try:
        lengths = [check_scalar(x, "lengths", positive=True) for x in lengths]
    except ValueError:
        raise ValueError(f"lengths must be positive finite lengths in m, "
                         f"got {describe_value(lengths)}") from None
    if not lengths:
        raise ValueError(f"lengths must be positive, got {lengths}")
    if names is None or (isinstance(names, (list, tuple)) and not names):
        names = tuple(f"j{i + 1}" for i in range(len(lengths)))
    else:
        names = names_tuple(names, "names")
    if len(names) != len(lengths):
        raise ValueError("one name per link is needed")
    x = np.concatenate([[0.0], np.cumsum(lengths)])
    S = [planar_revolute([xi, 0.0]) for xi in x[:-1]]
    return OpenChain(names, S, exp_twist(planar_prismatic([1, 0]), x[-1]), ("R",) * len(names))


def planar_arm_jacobian(lengths, q) -> np.ndarray:
    """Closed-form geometric Jacobian ``d(x, y, phi) / dq`` of a planar revolute arm's tool.

    The arm is that of :func:`planar_arm`: joint angles are relative, so the tool
    angle is ``phi = q_1 + ... + q_k`` and column ``i`` is the velocity of the tool
    point when only joint ``i`` turns at 1 rad/s, with 1 in the last row.

    Parameters
    ----------
    lengths : sequence of float
        Link lengths in metres.
    q : array_like, shape (k,)
        Joint angles in rad.

    Returns
    -------
    numpy.ndarray, shape (3, k)
        Rows: tool x rate (m/s), y rate (m/s), angular rate (rad/s) per joint rate.

    Examples
    --------
    >>> planar_arm_jacobian([1.0, 1.0], [0.0, np.pi / 2]).round(12) + 0.0
    array([[-1., -1.],
           [ 1.,  0.],
           [ 1.,  1.]])
    """
    try:
        lengths = np.asarray(lengths, dtype=float)
        q = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("lengths and q must be sequences of numbers") from None
    if lengths.ndim != 1 or not np.all(np.isfinite(lengths)) or np.any(lengths <= 0):
        raise ValueError(f"lengths must be a sequence of positive finite lengths in m, "
                         f"got {lengths.tolist()}")
    if q.shape != lengths.shape:
        raise ValueError(f"q must have one angle per link ({lengths.size}), got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"q must be finite, got {q.tolist()}")
    a = np.cumsum(q)
    lx, ly = lengths * np.cos(a), lengths * np.sin(a)
    # joint i moves every link from i on: sum the link vectors outboard of it
    out_x, out_y = np.cumsum(lx[::-1])[::-1], np.cumsum(ly[::-1])[::-1]
    return np.vstack([-out_y, out_x, np.ones_like(q)])
