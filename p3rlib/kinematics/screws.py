"""Normalized screws, twists and rigid displacements (paper Sec. 3.1, Eq. 1 and 2).

Conventions, used everywhere in :mod:`p3rlib`:

* spatial screws and twists are ``[omega; v_O]`` (6 components): the angular
  velocity, then the velocity of the body point that coincides with the origin;
* planar screws and twists are ``[omega_z; v_x; v_y]`` (3 components);
* a planar revolute joint at ``(x, y)`` has the screw ``[1, y, -x]`` and a planar
  prismatic joint along the unit vector ``u`` has ``[0, u_x, u_y]``;
* a displacement (pose) is a homogeneous matrix, 3x3 in the plane and 4x4 in space.

Lengths are in metres, angles in radians.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = [
    "check_vector",
    "check_scalar",
    "check_count",
    "check_progress",
    "screw",
    "revolute",
    "prismatic",
    "helical",
    "planar_revolute",
    "planar_prismatic",
    "twist",
    "pitch",
    "to_planar",
    "to_spatial",
    "velocity_at",
    "exp_twist",
    "log_pose",
    "adjoint",
    "pose_inverse",
    "wrap_angle",
    "describe_value",
]

_EPS = 1e-12


def check_vector(value, name: str, size: int | tuple[int, ...]) -> np.ndarray:
    """Return ``value`` as a finite float array of the given size, or raise ``ValueError``.

    Parameters
    ----------
    value : array_like
        The candidate vector.
    name : str
        Argument name used in the error message.
    size : int or tuple of int
        Allowed length(s).

    Returns
    -------
    numpy.ndarray, shape (size,)

    Examples
    --------
    >>> check_vector([1, 2], "point", 2)
    array([1., 2.])
    >>> check_vector([1, float("nan")], "point", 2)
    Traceback (most recent call last):
    ...
    ValueError: point must be finite, got [1.0, nan]
    """
    sizes = (size,) if isinstance(size, int) else tuple(size)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a numeric vector, got {describe_value(value)}"
                         ) from None
    if arr.ndim != 1 or arr.shape[0] not in sizes:
        want = " or ".join(str(s) for s in sizes)
        raise ValueError(f"{name} must have shape ({want},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {describe_value(arr.tolist())}")
    return arr


def describe_value(value) -> str:
    """A one-line ``repr`` of a rejected value, for error messages (huge integers by their
    digit count, long texts cut at 80 characters).

    Examples
    --------
    >>> describe_value(10**400), describe_value(0.5)
    ('an integer of 401 digits', '0.5')
    """
    if isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)):
        bits = int(value).bit_length()
        if bits > 14000:  # str() refuses more than 4300 digits
            return f"an integer of about {int(bits * math.log10(2)) + 1} digits"
        if bits > 128:  # repr would run to dozens or thousands of digits
            return f"an integer of {len(str(abs(int(value))))} digits"
    text = repr(value)
    if len(text) > 80 or "\n" in text:
        text = " ".join(text.split())
        text = text[:77] + "..." if len(text) > 80 else text
    return text


def check_scalar(value, name: str, *, positive: bool = False, allow_zero: bool = False,
                 allow_inf: bool = False, expected: str | None = None) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` naming ``name``.

    Python and numpy real numbers are accepted (``np.float32(0.001)``, ``np.int64(2)``);
    ``bool`` and ``numpy.bool_``, strings, ``None``, arrays of more than one value
    and NaN are not. A numpy float narrower than float64 is read as the decimal it
    prints as (``np.float32(0.001)`` gives ``0.001``, not ``0.0010000000474974513``).

    Parameters
    ----------
    value : real number
        The candidate.
    name : str
        Argument name used in the error message.
    positive : bool
        Require ``value > 0`` (``>= 0`` with ``allow_zero``).
    allow_zero : bool
        With ``positive``, accept 0 too.
    allow_inf : bool
        Accept ``+inf`` and ``-inf`` (NaN is always rejected).
    expected : str, optional
        What a good value is, for every message (``"a positive time in s"`` gives
        ``"duration must be a positive time in s, got ..."``).

    Returns
    -------
    float

    Examples
    --------
    >>> check_scalar(np.float32(0.001), "dt")
    0.001
    >>> check_scalar(True, "theta")
    Traceback (most recent call last):
    ...
    ValueError: theta must be a finite number, got True
    >>> check_scalar(-1.0, "ground", positive=True)
    Traceback (most recent call last):
    ...
    ValueError: ground must be > 0, got -1.0
    """
    if type(value) is float and value - value == 0 and (not positive or value > 0):
        return value  # the common case (the engines' inner loops): finite, at once

    def bad(requirement: str) -> ValueError:
        return ValueError(f"{name} must be {expected or requirement}, "
                          f"got {describe_value(value)}")

    if type(value) is float:  # the common case (the engines' inner loops), at once
        out = value
    else:
        x = value
        if isinstance(x, np.ndarray) and x.ndim == 0:
            x = x[()]
        if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Real):
            raise bad("a finite number")
        try:
            if isinstance(x, np.floating) and x.dtype.itemsize < 8:
                out = float(str(x))  # the decimal the narrow float stands for
            else:
                out = float(x)
        except (OverflowError, ValueError, TypeError):
            raise bad("a finite number") from None
    if out != out or (not allow_inf and (out == math.inf or out == -math.inf)):
        raise bad("a finite number")
    if positive and (out < 0 or (out == 0 and not allow_zero)):
        raise bad(">= 0" if allow_zero else "> 0")
    return out


def check_count(value, name: str) -> int:
    """Return ``value`` as an int if it is an integer >= 1, or raise ``ValueError``
    naming ``name`` (batch sizes, worker counts; ``bool`` is not an integer here).

    Examples
    --------
    >>> check_count(np.int64(3), "chunk")
    3
    >>> check_count(0, "workers")
    Traceback (most recent call last):
    ...
    ValueError: workers must be an integer >= 1, got 0
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) \
            or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def check_progress(progress) -> None:
    """``ValueError`` unless ``progress`` is None or callable (a batch's hook, called with
    the number of runs just finished, e.g. a tqdm bar's ``update``).

    Examples
    --------
    >>> check_progress(print)
    >>> check_progress(3)
    Traceback (most recent call last):
    ...
    ValueError: progress must be a function of the number of finished runs, got int
    """
    if progress is not None and not callable(progress):
        raise ValueError(f"progress must be a function of the number of finished runs, got "
                         f"{type(progress).__name__}")


def _check_pose(T, name: str = "T", tol: float = 1e-9) -> np.ndarray:
    """``T`` as a finite rigid homogeneous matrix (3x3 or 4x4), else ``ValueError``."""
    try:
        T = np.asarray(T, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 3x3 or 4x4 homogeneous matrix of numbers, "
                         f"got {describe_value(T)}") from None
    if T.shape not in ((3, 3), (4, 4)):
        raise ValueError(f"{name} must be a 3x3 or 4x4 homogeneous matrix, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ValueError(f"{name} must be finite, got {T.tolist()}")
    d = T.shape[0] - 1
    bottom = np.zeros(d + 1)
    bottom[d] = 1.0
    if np.abs(T[d] - bottom).max() > tol:
        raise ValueError(f"{name} must be homogeneous: its last row must be {bottom.tolist()}, "
                         f"got {T[d].tolist()}")
    R = T[:d, :d]
    off = float(np.abs(R.T @ R - np.eye(d)).max())
    if off > tol or np.linalg.det(R) < 0:
        raise ValueError(f"{name} must be a rigid displacement: its rotation part must be "
                         f"orthonormal with determinant +1 (|R^T R - I| = {off:.3g}, "
                         f"det R = {np.linalg.det(R):.6g})")
    return T


def _unit(axis, name: str, size: int | tuple[int, ...]) -> np.ndarray:
    s = check_vector(axis, name, size)
    with np.errstate(over="ignore"):
        norm = np.linalg.norm(s)
    if not np.isfinite(norm):  # |s| of [1e300, 1e300, 0] overflows: divide the size out
        s = s / np.abs(s).max()
        norm = np.linalg.norm(s)
    if norm < _EPS:
        raise ValueError(f"{name} must be a non-zero direction, "
                         f"got {describe_value(s.tolist())}")
    return s / norm


def screw(axis, point=(0.0, 0.0, 0.0), pitch: float = 0.0) -> np.ndarray:
    """Normalized spatial screw of an axis, Eq. (2): ``[s; s0 x s + h s]``.

    Parameters
    ----------
    axis : array_like, shape (3,)
        Direction of the screw axis; it is normalised.
    point : array_like, shape (3,)
        Any point ``s0`` on the axis, in metres.
    pitch : float
        Pitch ``h`` in metres per radian. ``0`` gives a revolute screw and
        ``numpy.inf`` a prismatic one, ``[0; s]``.

    Returns
    -------
    numpy.ndarray, shape (6,)
        ``[omega; v_O]`` for a unit rate (1 rad/s, or 1 m/s when prismatic).

    Examples
    --------
    >>> screw([0, 0, 1], [1, 2, 0])
    array([ 0.,  0.,  1.,  2., -1.,  0.])
    >>> screw([0, 0, 2], pitch=np.inf)
    array([0., 0., 0., 0., 0., 1.])
    """
    s = _unit(axis, "axis", 3)
    s0 = check_vector(point, "point", 3)
    h = check_scalar(pitch, "pitch", allow_inf=True, expected="a number or inf")
    if np.isinf(h):
        return np.concatenate([np.zeros(3), s])
    with np.errstate(over="ignore", invalid="ignore"):
        out = np.concatenate([s, np.cross(s0, s) + h * s])
    if not np.all(np.isfinite(out)):
        raise ValueError(f"point {s0.tolist()} and pitch {h!r} are too large: the screw's "
                         f"moment s0 x s + h s overflows")
    return out


def revolute(axis, point) -> np.ndarray:
    """Spatial revolute screw (pitch 0) through ``point`` along ``axis``.

    Examples
    --------
    >>> revolute([1, 0, 0], [0, 0, 1])
    array([1., 0., 0., 0., 1., 0.])
    """
    return screw(axis, point, 0.0)


def prismatic(axis) -> np.ndarray:
    """Spatial prismatic screw ``[0; s]`` along ``axis``.

    Examples
    --------
    >>> prismatic([0, 3, 0])
    array([0., 0., 0., 0., 1., 0.])
    """
    return screw(axis, (0.0, 0.0, 0.0), np.inf)


def helical(axis, point, pitch: float) -> np.ndarray:
    """Spatial helical screw with a finite, non-zero ``pitch`` in m/rad.

    Examples
    --------
    >>> helical([0, 0, 1], [0, 0, 0], 0.01)
    array([0.  , 0.  , 1.  , 0.  , 0.  , 0.01])
    """
    try:
        h = check_scalar(pitch, "pitch")
    except ValueError:
        h = 0.0
    if h == 0:
        raise ValueError(f"pitch of a helical screw must be finite and non-zero, "
                         f"got {describe_value(pitch)}")
    return screw(axis, point, h)


def planar_revolute(point) -> np.ndarray:
    """Planar revolute screw ``[1, y, -x]`` of a joint at ``point = (x, y)`` in metres.

    Examples
    --------
    >>> planar_revolute([2.0, 0.5])
    array([ 1. ,  0.5, -2. ])
    """
    x, y = check_vector(point, "point", 2)
    return np.array([1.0, y, -x])


def planar_prismatic(direction) -> np.ndarray:
    """Planar prismatic screw ``[0, u_x, u_y]`` along the normalised ``direction``.

    Examples
    --------
    >>> planar_prismatic([3.0, 4.0])
    array([0. , 0.6, 0.8])
    """
    u = _unit(direction, "direction", 2)
    return np.array([0.0, u[0], u[1]])


def twist(normalized_screw, magnitude: float) -> np.ndarray:
    """Twist of Eq. (1): the normalized screw times its magnitude ``q_dot``.

    Parameters
    ----------
    normalized_screw : array_like, shape (3,) or (6,)
    magnitude : float
        Joint rate in rad/s (revolute, helical) or m/s (prismatic).

    Examples
    --------
    >>> twist(planar_revolute([1.0, 0.0]), 2.0)
    array([ 2.,  0., -2.])
    """
    s = check_vector(normalized_screw, "normalized_screw", (3, 6))
    m = check_scalar(magnitude, "magnitude")
    with np.errstate(over="ignore"):
        out = s * m
    if not np.all(np.isfinite(out)):
        raise ValueError(f"magnitude {m!r} times normalized_screw {s.tolist()} overflows")
    return out


def pitch(twist_or_screw) -> float:
    """Pitch ``h = omega . v / |omega|^2`` in m/rad; ``inf`` for a pure translation.

    A planar twist always has pitch 0 (or ``inf``).

    Examples
    --------
    >>> pitch(helical([0, 0, 1], [1, 0, 0], 0.25))
    0.25
    >>> pitch(prismatic([1, 0, 0]))
    inf
    """
    t = check_vector(twist_or_screw, "twist", (3, 6))
    w, v = (t[:1], t[1:]) if t.size == 3 else (t[:3], t[3:])
    ww = float(w @ w)
    if ww < _EPS:
        if np.linalg.norm(v) < _EPS:
            raise ValueError("pitch of a zero twist is undefined")
        return float("inf")
    if t.size == 3:
        return 0.0
    return float(w @ v) / ww


def to_planar(spatial) -> np.ndarray:
    """Planar form ``[omega_z, v_x, v_y]`` of a spatial twist that moves in the xy plane.

    Raises ``ValueError`` when the twist has out-of-plane components.

    Examples
    --------
    >>> to_planar(revolute([0, 0, 1], [1, 2, 0]))
    array([ 1.,  2., -1.])
    """
    t = check_vector(spatial, "spatial", 6)
    off = np.abs(t[[0, 1, 5]])
    if np.any(off > 1e-12 * max(1.0, np.abs(t).max())):
        raise ValueError(f"spatial twist {t} is not planar (needs omega_x = omega_y = v_z = 0)")
    return np.array([t[2], t[3], t[4]])


def to_spatial(planar) -> np.ndarray:
    """Spatial form ``[0, 0, omega_z, v_x, v_y, 0]`` of a planar twist.

    Examples
    --------
    >>> to_spatial([1.0, 2.0, -1.0])
    array([ 0.,  0.,  1.,  2., -1.,  0.])
    """
    t = check_vector(planar, "planar", 3)
    return np.array([0.0, 0.0, t[0], t[1], t[2], 0.0])


def velocity_at(twist_, points) -> np.ndarray:
    """Velocity ``v_O + omega x p`` of body points ``p`` moving with a twist.

    Parameters
    ----------
    twist_ : array_like, shape (3,) or (6,)
    points : array_like, shape (..., 2) for planar or (..., 3) for spatial, in metres.

    Returns
    -------
    numpy.ndarray, same shape as ``points``, in m/s.

    Examples
    --------
    >>> velocity_at(planar_revolute([1.0, 0.0]), [[2.0, 0.0], [1.0, 0.0]])
    array([[0., 1.],
           [0., 0.]])
    """
    t = check_vector(twist_, "twist", (3, 6))
    try:
        p = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"points must be an array of numbers, got {describe_value(points)}"
                         ) from None
    dim = 2 if t.size == 3 else 3
    if p.ndim == 0 or p.shape[-1] != dim:
        raise ValueError(f"points must have last dimension {dim}, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points must be finite")
    if t.size == 3:
        w, v = t[0], t[1:]
        return v + w * np.stack([-p[..., 1], p[..., 0]], axis=-1)
    return t[3:] + np.cross(t[:3], p)


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _planar_v_coefficients(w: float) -> tuple[float, float]:
    """``(sin w / w, (1 - cos w) / w)``, the translation factors of a planar twist."""
    if w == 0.0:
        return 1.0, 0.0
    return float(np.sin(w) / w), float(2 * np.sin(w / 2) ** 2 / w)


def exp_twist(twist_, theta: float = 1.0) -> np.ndarray:
    """Rigid displacement produced by moving along a twist for ``theta``.

    The product of exponentials ``exp([S] theta)``: 3x3 in the plane, 4x4 in space.

    Parameters
    ----------
    twist_ : array_like, shape (3,) or (6,)
    theta : float
        Joint displacement in rad (or m for a prismatic screw).

    Examples
    --------
    >>> np.round(exp_twist(planar_revolute([1.0, 0.0]), np.pi), 12) + 0.0
    array([[-1.,  0.,  2.],
           [ 0., -1.,  0.],
           [ 0.,  0.,  1.]])
    """
    t = check_vector(twist_, "twist", (3, 6))
    th = check_scalar(theta, "theta")
    with np.errstate(over="ignore"):
        t = t * th
    if not np.all(np.isfinite(t)):
        raise ValueError(f"theta {theta!r} times twist overflows: twist * theta = {t.tolist()}")
    with np.errstate(over="ignore", invalid="ignore"):
        T = _exp_twist(t)
    if not np.all(np.isfinite(T)):  # an angle whose square overflows (|w theta| > 1e154)
        raise ValueError(f"theta {theta!r} is too large to take the exponential of the twist "
                         f"(|twist * theta| = {np.abs(t).max():g})")
    return T


def _exp_twist(t: np.ndarray) -> np.ndarray:
    """:func:`exp_twist` of the finite twist ``t`` (times theta already), without checks."""
    if t.size == 3:
        w, v = t[0], t[1:]
        c, s = np.cos(w), np.sin(w)
        T = np.eye(3)
        T[:2, :2] = [[c, -s], [s, c]]
        # p = (I - R) centre with centre (-v_y, v_x)/w, written without the
        # cancellation of 1 - cos w at small angles: p = [[a, -b], [b, a]] v
        a, b = _planar_v_coefficients(w)
        T[:2, 2] = [a * v[0] - b * v[1], b * v[0] + a * v[1]]
        return T
    w, v = t[:3], t[3:]
    ang = np.linalg.norm(w)
    T = np.eye(4)
    if ang < _EPS:
        T[:3, 3] = v
        return T
    k = _skew(w / ang)
    one_minus_cos = 2 * np.sin(ang / 2) ** 2  # 1 - cos(ang), accurate at small angles
    R = np.eye(3) + np.sin(ang) * k + one_minus_cos * (k @ k)
    G = np.eye(3) * ang + one_minus_cos * k + (ang - np.sin(ang)) * (k @ k)
    T[:3, :3] = R
    T[:3, 3] = G @ (v / ang)
    return T


def _exp_twists(t: np.ndarray) -> np.ndarray:
    """:func:`_exp_twist` of each row of ``t`` (shape (k, 3) or (k, 6)): (k, d, d).

    The same formulas on stacked arrays, with the pure translation of a twist
    without rotation (``|w| < 1e-12`` in space, ``w == 0`` in the plane) picked per row.
    """
    k = t.shape[0]
    if t.shape[1] == 3:
        w, v = t[:, 0], t[:, 1:]
        c, s = np.cos(w), np.sin(w)
        still = w == 0.0
        safe = np.where(still, 1.0, w)
        a = np.where(still, 1.0, s / safe)
        b = np.where(still, 0.0, 2 * np.sin(w / 2) ** 2 / safe)
        T = np.zeros((k, 3, 3))
        T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -s, s, c
        T[:, 0, 2] = a * v[:, 0] - b * v[:, 1]
        T[:, 1, 2] = b * v[:, 0] + a * v[:, 1]
        T[:, 2, 2] = 1.0
        return T
    w, v = t[:, :3], t[:, 3:]
    ang = np.sqrt(np.einsum("ij,ij->i", w, w))
    still = ang < _EPS
    safe = np.where(still, 1.0, ang)
    u = w / safe[:, None]
    K = np.zeros((k, 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -u[:, 2], u[:, 1], -u[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = u[:, 2], -u[:, 1], u[:, 0]
    KK = K @ K
    one_minus_cos = (2 * np.sin(ang / 2) ** 2)[:, None, None]
    sin = np.sin(ang)[:, None, None]
    eye = np.eye(3)
    R = eye + sin * K + one_minus_cos * KK
    G = eye * ang[:, None, None] + one_minus_cos * K + (ang[:, None, None] - sin) * KK
    T = np.zeros((k, 4, 4))
    T[:, :3, :3] = np.where(still[:, None, None], eye, R)
    T[:, :3, 3] = np.where(still[:, None], v, (G @ (v / safe[:, None])[..., None])[..., 0])
    T[:, 3, 3] = 1.0
    return T


def log_pose(T) -> np.ndarray:
    """Twist ``S`` with ``exp_twist(S) == T``: the inverse of :func:`exp_twist`.

    Parameters
    ----------
    T : array_like, shape (3, 3) or (4, 4)
        A planar or spatial homogeneous displacement.

    Returns
    -------
    numpy.ndarray, shape (3,) or (6,)

    Examples
    --------
    >>> S = np.array([0.3, 1.0, -2.0])
    >>> np.allclose(log_pose(exp_twist(S)), S)
    True

    ``T`` must be a rigid displacement (orthonormal rotation part of determinant +1
    and last row ``[0, ..., 0, 1]``, to 1e-9):

    >>> log_pose(np.diag([2.0, 1.0, 1.0]))
    Traceback (most recent call last):
    ...
    ValueError: T must be a rigid displacement: its rotation part must be orthonormal \
with determinant +1 (|R^T R - I| = 3, det R = 2)
    """
    return _log_pose(_check_pose(T))


def _log_pose(T: np.ndarray) -> np.ndarray:
    """:func:`log_pose` without the checks (``T`` a float 3x3 or 4x4 array)."""
    if T.shape == (3, 3):
        w = np.arctan2(T[1, 0], T[0, 0])
        p = T[:2, 2]
        # invert p = [[a, -b], [b, a]] v (see exp_twist)
        a, b = _planar_v_coefficients(w)
        d = a * a + b * b
        return np.array([w, (a * p[0] + b * p[1]) / d, (a * p[1] - b * p[0]) / d])
    if T.shape == (4, 4):
        R, p = T[:3, :3], T[:3, 3]
        # sin(ang) k from the antisymmetric part, cos(ang) from the trace: atan2 keeps
        # the angle accurate near 0 and near a half turn, where arccos is not (in
        # plain floats: a closure error is a pose next to the identity, evaluated
        # thousands of times a run)
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
        kx, ky, kz = (r21 - r12) / 2, (r02 - r20) / 2, (r10 - r01) / 2
        sin_ang = math.sqrt(kx * kx + ky * ky + kz * kz)
        cos_ang = (r00 + r11 + r22 - 1) / 2
        ang = math.atan2(sin_ang, cos_ang)
        if ang < 1e-12:
            # first order: omega = sin(ang) k, v = p - omega x p / 2
            x, y, z = p.tolist()
            return np.array([kx, ky, kz, x - (ky * z - kz * y) / 2, y - (kz * x - kx * z) / 2,
                             z - (kx * y - ky * x) / 2])
        sk = np.array([kx, ky, kz])
        if cos_ang < 0:
            # beyond a quarter turn the axis is better read from the symmetric part,
            # k k^T = (sym(R) - cos I) / (1 - cos), with its sign from sin(ang) k
            kk = ((R + R.T) / 2 - cos_ang * np.eye(3)) / (1 - cos_ang)
            i = int(np.argmax(np.diag(kk)))
            k = kk[i] / np.sqrt(kk[i, i])
            if k @ sk < 0:
                k = -k
            k /= np.linalg.norm(k)
        else:
            k = sk / sin_ang
        K = _skew(k)
        Ginv = np.eye(3) / ang - K / 2 + (1 / ang - 0.5 / np.tan(ang / 2)) * (K @ K)
        return np.concatenate([k * ang, (Ginv @ p) * ang])
    raise ValueError(f"T must be a 3x3 or 4x4 homogeneous matrix, got shape {T.shape}")


def adjoint(T) -> np.ndarray:
    """Adjoint map that carries twists through the displacement ``T``.

    ``adjoint(T) @ S`` is the screw ``S`` after the body carrying it moved by ``T``.

    Parameters
    ----------
    T : array_like, shape (3, 3) or (4, 4)

    Returns
    -------
    numpy.ndarray, shape (3, 3) or (6, 6)

    Examples
    --------
    >>> T = exp_twist(planar_prismatic([1.0, 0.0]), 2.0)
    >>> adjoint(T) @ planar_revolute([0.0, 0.0])
    array([ 1.,  0., -2.])
    """
    return _adjoint(_check_pose(T))


def _adjoint(T: np.ndarray) -> np.ndarray:
    """:func:`adjoint` without the checks (``T`` a float 3x3 or 4x4 array)."""
    if T.shape == (3, 3):
        Ad = np.eye(3)
        Ad[1:, 1:] = T[:2, :2]
        Ad[1:, 0] = [T[1, 2], -T[0, 2]]
        return Ad
    if T.shape == (4, 4):
        R, p = T[:3, :3], T[:3, 3]
        Ad = np.zeros((6, 6))
        Ad[:3, :3] = R
        Ad[3:, 3:] = R
        Ad[3:, :3] = _skew(p) @ R
        return Ad
    raise ValueError(f"T must be a 3x3 or 4x4 homogeneous matrix, got shape {T.shape}")


def pose_inverse(T) -> np.ndarray:
    """Inverse of a homogeneous displacement, without a general matrix inverse.

    Examples
    --------
    >>> T = exp_twist([0.5, 1.0, 2.0])
    >>> np.allclose(pose_inverse(T) @ T, np.eye(3))
    True
    """
    return _pose_inverse(_check_pose(T))


def _pose_inverse(T: np.ndarray) -> np.ndarray:
    """:func:`pose_inverse` without the checks (``T`` a float 3x3 or 4x4 array)."""
    d = T.shape[0] - 1
    out = np.eye(d + 1)
    R = T[:d, :d]
    out[:d, :d] = R.T
    out[:d, d] = -R.T @ T[:d, d]
    return out


def wrap_angle(a):
    """Angle(s) wrapped into ``[-pi, pi)`` (rad); floats stay floats, arrays stay arrays.

    Examples
    --------
    >>> round(wrap_angle(3 * math.pi / 2), 12)
    -1.570796326795
    >>> wrap_angle(np.array([0.0, 2 * np.pi]))
    array([0., 0.])
    """
    return (a + math.pi) % (2 * math.pi) - math.pi
