"""The Kirchhoff-Davies circulation law: network matrix and its primary/secondary split.

Paper Sec. 3.2, Eq. (3) to (8). For each independent circuit the signed sum of the
joint twists vanishes; stacking the circuits gives the network matrix ``N`` of
shape ``(lambda * l, n)`` and the constraint ``N q_dot = 0`` (Eq. 5). Splitting
the joints into primaries (imposed) and secondaries (solved) gives
``N_p q_dot_p + N_s q_dot_s = 0`` (Eq. 7), hence ``q_dot_s = -N_s^-1 N_p q_dot_p``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import lapack as _lapack
from .graph import Circuit, MechanismGraph, names_tuple
from .screws import check_scalar, check_vector, describe_value

__all__ = [
    "SingularNetworkError",
    "PrimaryChoiceError",
    "COND_LIMIT",
    "network_matrix",
    "mobility",
    "unit_free_scaling",
    "condition_number",
    "MOMENT_POINTS",
    "axes_centroid",
    "recentre",
    "DaviesModel",
]

#: Unit-free condition number of ``N_s`` (:func:`condition_number`) at and above which a
#: model counts as singular: secondary rates more than this many times the primary
#: rates, in the mechanism's own length.
COND_LIMIT = 1e7



@lru_cache(maxsize=64)
def _row_kinds(n_rows: int, lam: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the angular and of the linear rows of an ``N`` with ``n_rows`` rows."""
    n_ang = 1 if lam == 3 else 3
    r = np.arange(n_rows) % lam
    return np.flatnonzero(r < n_ang), np.flatnonzero(r >= n_ang)


def _scales(A: np.ndarray, lam: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column scales of :func:`unit_free_scaling` from ``A = |N_s|``."""
    ang, lin = _row_kinds(A.shape[0], lam)
    rotating = A[ang].max(axis=0) > 0
    L = float((A[lin].max(axis=0) * rotating).max()) if A.size else 0.0
    if not 0.0 < L < math.inf:
        L = 1.0
    rows = np.ones(A.shape[0])
    rows[lin] = 1.0 / L
    return rows, np.where(rotating, 1.0, L)


def unit_free_scaling(N_s, lam: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column scales that make ``N_s`` independent of the length unit.

    In each circuit's block of ``lam`` rows the angular rows are dimensionless and
    the linear rows carry a length for revolute columns (``[1, y, -x]``) but not
    for prismatic ones (``[0, u_x, u_y]``), so the plain condition number of
    ``N_s`` changes when lengths are written in mm instead of m. With the
    characteristic length ``L`` of the matrix itself (the largest linear entry of
    a column that rotates), dividing the linear rows by ``L`` and multiplying the
    purely translational columns by ``L`` gives the same matrix in any unit.

    Parameters
    ----------
    N_s : array_like, shape (lam * l, m)
    lam : {3, 6}
        Screw dimension (planar or spatial).

    Returns
    -------
    rows, cols : numpy.ndarray
        ``rows[:, None] * N_s * cols[None, :]`` is unit-free. ``L = 1`` when no
        rotating column has a linear part (nothing to compare lengths with).

    Examples
    --------
    >>> from p3rlib.kinematics.screws import planar_prismatic as P, planar_revolute as R
    >>> N_m = np.column_stack([R([2.0, 0.0]), R([0.0, 1.0]), P([1.0, 0.0])])
    >>> N_mm = np.column_stack([R([2000.0, 0.0]), R([0.0, 1000.0]), P([1.0, 0.0])])
    >>> (r_m, c_m), (r_mm, c_mm) = unit_free_scaling(N_m, 3), unit_free_scaling(N_mm, 3)
    >>> bool(np.allclose(r_m[:, None] * N_m * c_m, r_mm[:, None] * N_mm * c_mm))
    True
    """
    N_s = _matrix(N_s, "N_s")
    _check_lam(lam)
    if N_s.ndim != 2 or N_s.shape[0] % lam:
        raise ValueError(f"N_s must have a multiple of {lam} rows, got shape {N_s.shape}")
    return _scales(np.abs(N_s), lam)


def _check_lam(lam) -> None:
    if isinstance(lam, (bool, np.bool_)) or lam not in (3, 6):
        raise ValueError(f"lam must be 3 (planar) or 6 (spatial), got {lam!r}")


def _matrix(M, name: str) -> np.ndarray:
    """``M`` as a finite float array, else a ``ValueError`` naming ``name``."""
    try:
        M = np.asarray(M, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a matrix of numbers, got {describe_value(M)}") from None
    if not np.all(np.isfinite(M)):
        raise ValueError(f"{name} must be finite")
    return M


def condition_number(N_s, lam: int, inverse=None, moments: str = "origin") -> float:
    """Unit-free condition number of ``N_s``: the test of a singular model.

    The 1-norm condition number ``||M||_1 ||M^-1||_1`` of ``M = rows N_s cols``
    (:func:`unit_free_scaling`): the same in m and in mm, ``inf`` when ``N_s`` is
    exactly singular. It bounds how much larger the secondary rates can be than
    the primary rates' contribution, both measured in the mechanism's own length.

    Parameters
    ----------
    N_s : array_like, shape (n, n)
    lam : {3, 6}
    inverse : array_like, optional
        ``N_s^-1`` when it is already known (saves a factorization).
    moments : {"origin", "centroid"}
        ``"centroid"``: the moments taken about the centroid of the revolute axes
        first (:func:`recentre`), so that moving the world origin changes nothing.

    Examples
    --------
    >>> from p3rlib.kinematics.screws import planar_prismatic as P, planar_revolute as R
    >>> N = np.column_stack([R([1.0, 0.0]), R([0.0, 1.0]), P([1.0, 0.0])])
    >>> far = np.column_stack([R([1.0, 20.0]), R([0.0, 21.0]), P([1.0, 0.0])])  # 20 m up
    >>> bool(np.isclose(condition_number(N, 3, moments="centroid"),
    ...                 condition_number(far, 3, moments="centroid"), rtol=1e-12))
    True
    >>> N_mm = np.column_stack([R([1000.0, 0.0]), R([0.0, 1000.0]), P([1.0, 0.0])])
    >>> bool(np.isclose(condition_number(N, 3), condition_number(N_mm, 3)))
    True
    >>> condition_number(np.zeros((3, 3)), 3)
    inf
    """
    N_s = _matrix(N_s, "N_s")
    _check_lam(lam)
    if N_s.ndim != 2 or N_s.shape[0] != N_s.shape[1] or N_s.shape[0] % lam:
        raise ValueError(f"N_s must be square with a multiple of {lam} rows, "
                         f"got shape {N_s.shape}")
    if inverse is None:
        try:
            inverse = np.linalg.inv(N_s)
        except np.linalg.LinAlgError:
            return math.inf
    inverse = _matrix(inverse, "inverse")
    if inverse.shape != N_s.shape:
        raise ValueError(f"inverse must have the shape of N_s {N_s.shape}, got {inverse.shape}")
    if moments not in MOMENT_POINTS:
        raise ValueError(f"moments must be one of {list(MOMENT_POINTS)}, "
                         f"got {describe_value(moments)}")
    if moments == "centroid":
        N_s, inverse = recentre(N_s, inverse, lam)
    return _conditioning(N_s, lam, inverse)


def _conditioning(N_s: np.ndarray, lam: int, inverse: np.ndarray) -> float:
    """:func:`condition_number` without the checks, for the time loop.

    ``||M||_1 = max_j c_j (r @ |N_s|)_j`` and ``||M^-1||_1 = max_j ((1/c) @ |N_s^-1|)_j / r_j``.
    """
    A = np.abs(N_s)
    rows, cols = _scales(A, lam)
    c = float(((rows @ A) * cols).max() * (((1.0 / cols) @ np.abs(inverse)) / rows).max())
    return c if c < math.inf else math.inf


#: Where the singularity test takes the screws' moments: ``"origin"``, the world origin
#: (the paper's frame), or ``"centroid"``, the point nearest the axes of the revolute
#: columns of ``N_s`` (:func:`axes_centroid`), which moves with the mechanism.
MOMENT_POINTS = ("origin", "centroid")
#: Relative size below which a direction counts as along every revolute axis (their
#: centroid is then free along it, and the moments do not depend on it).
_PARALLEL = 1e-9


def _solve3(A, b, k: int) -> tuple[float, float, float]:
    """``A x = b`` for the symmetric 3 x 3 ``A`` of :meth:`_Axes.centroid` (lists of
    floats), by cofactors; ``b / k`` when ``A`` is singular (every axis parallel)."""
    (a00, a01, a02), (_, a11, a12), (_, _, a22) = A
    b0, b1, b2 = b
    c00, c01, c02 = a11 * a22 - a12 * a12, a02 * a12 - a01 * a22, a01 * a12 - a02 * a11
    c11, c12, c22 = a00 * a22 - a02 * a02, a01 * a02 - a00 * a12, a00 * a11 - a01 * a01
    det = a00 * c00 + a01 * c01 + a02 * c02
    if not abs(det) > _PARALLEL * k ** 3:
        return (b0 / k, b1 / k, b2 / k)
    return ((c00 * b0 + c01 * b1 + c02 * b2) / det, (c01 * b0 + c11 * b1 + c12 * b2) / det,
            (c02 * b0 + c12 * b1 + c22 * b2) / det)


class _Axes:
    """Where the rotating columns' screws sit in an ``N_s`` of a given structure, and
    where the translation to the moment point goes: the pieces :func:`_centred` needs,
    built once (a model's are fixed by its circuits and joint kinds)."""

    def __init__(self, first: np.ndarray, rotating: np.ndarray, lam: int, circuits: int):
        cols = np.flatnonzero(rotating)
        self.lam, self.k, self.rows = lam, len(cols), circuits * lam
        # the screw of rotating column j: rows first[j] * lam + (0 .. lam - 1)
        self.sr = (first[cols] * lam)[:, None] + np.arange(lam)[None, :]
        self.sc = np.repeat(cols[:, None], lam, axis=1)
        base = np.arange(circuits) * lam
        if lam == 3:  # v_x - w c_y, v_y + w c_x: entries (1, 0), (2, 0) of each block
            self.tr = np.concatenate([base + 1, base + 2])
            self.tc = np.concatenate([base, base])
            self.tp, self.ts = np.repeat([1, 0], circuits), np.repeat([-1.0, 1.0], circuits)
        else:  # v + w x c = v - [c]x w: -[c]x = [[0, cz, -cy], [-cz, 0, cx], [cy, -cx, 0]]
            ent = [(3, 1, 2, 1.0), (3, 2, 1, -1.0), (4, 0, 2, -1.0), (4, 2, 0, 1.0),
                   (5, 0, 1, 1.0), (5, 1, 0, -1.0)]
            self.tr = np.concatenate([base + r for r, _, _, _ in ent])
            self.tc = np.concatenate([base + c for _, c, _, _ in ent])
            self.tp = np.repeat([p for _, _, p, _ in ent], circuits)
            self.ts = np.repeat([sg for _, _, _, sg in ent], circuits)
        self.eye = np.eye(self.rows)

    @classmethod
    def of(cls, N_s: np.ndarray, lam: int) -> _Axes:
        """The structure read off one matrix: a column's screw is its first non-zero
        circuit block (every non-zero block of a column is the same screw, up to a sign
        that does not change its line); it rotates when its angular part is not zero."""
        R, n = N_s.shape
        blocks = np.abs(N_s.reshape(R // lam, lam, n))
        first = (blocks.sum(axis=1) > 0).argmax(axis=0)
        ang = blocks[first, :1 if lam == 3 else 3, np.arange(n)].sum(axis=1)
        return cls(first, ang > 0, lam, R // lam)

    def centroid(self, N_s: np.ndarray) -> np.ndarray:
        """:func:`axes_centroid` of ``N_s`` (shape (..., rows, n)), shape (..., 2 or 3)."""
        lead = N_s.shape[:-2]
        if not self.k:
            return np.zeros((*lead, 2 if self.lam == 3 else 3))
        S = N_s[..., self.sr, self.sc]  # (..., k, lam)
        if self.lam == 3:
            w = S[..., 0]
            return np.stack([(-S[..., 2] / w).mean(axis=-1), (S[..., 1] / w).mean(axis=-1)],
                            axis=-1)
        if not lead:  # one matrix (the serial step): the same sums in floats
            return np.array(_centroid3(S.tolist(), self.k))
        w = S[..., :3]
        w0, w1, w2, v0, v1, v2 = (S[..., i] for i in range(6))
        n2 = w0 * w0 + w1 * w1 + w2 * w2
        # each axis's point nearest the origin, a = w x v / |w|^2, is perpendicular to the
        # axis, so sum_i (I - u_i u_i^T) a_i = sum_i a_i; A = k I - U^T U
        b = np.stack([((w1 * v2 - w2 * v1) / n2).sum(axis=-1),
                      ((w2 * v0 - w0 * v2) / n2).sum(axis=-1),
                      ((w0 * v1 - w1 * v0) / n2).sum(axis=-1)], axis=-1)
        U = w / np.sqrt(n2)[..., None]
        A = self.k * np.eye(3) - np.swapaxes(U, -1, -2) @ U
        ok = np.abs(np.linalg.det(A)) > _PARALLEL * self.k ** 3
        # every axis along one direction u: A = k (I - u u^T), whose pseudo-inverse
        # gives the mean of the feet (b is perpendicular to u); the moments do not
        # depend on the point's position along u
        safe = np.where(ok[..., None, None], A, np.eye(3))
        return np.where(ok[..., None], np.linalg.solve(safe, b[..., None])[..., 0],
                        b / self.k)

    def centred(self, N_s: np.ndarray, inverse: np.ndarray, point=None):
        """``(T N_s, N_s^-1 T^-1)``, ``T`` the translation of every circuit block's
        moments to ``point`` (default: the centroid)."""
        c = self.centroid(N_s) if point is None else np.asarray(point, dtype=float)
        lead = N_s.shape[:-2]
        vals = c[..., self.tp] * self.ts
        if lead:
            T = np.broadcast_to(self.eye, (*lead, self.rows, self.rows)).copy()
            Ti = T.copy()
        else:
            T, Ti = self.eye.copy(), self.eye.copy()
        T[..., self.tr, self.tc] = vals
        Ti[..., self.tr, self.tc] = -vals
        return T @ N_s, inverse @ Ti


def _centroid3(S, k: int) -> tuple[float, float, float]:
    """The spatial :meth:`_Axes.centroid` of one matrix, from its ``k`` screws ``S``
    (lists ``[w0, w1, w2, v0, v1, v2]``), in floats."""
    a00 = a11 = a22 = float(k)
    a01 = a02 = a12 = b0 = b1 = b2 = 0.0
    for w0, w1, w2, v0, v1, v2 in S:
        n2 = w0 * w0 + w1 * w1 + w2 * w2
        b0 += (w1 * v2 - w2 * v1) / n2
        b1 += (w2 * v0 - w0 * v2) / n2
        b2 += (w0 * v1 - w1 * v0) / n2
        a00 -= w0 * w0 / n2
        a11 -= w1 * w1 / n2
        a22 -= w2 * w2 / n2
        a01 -= w0 * w1 / n2
        a02 -= w0 * w2 / n2
        a12 -= w1 * w2 / n2
    return _solve3(((a00, a01, a02), (a01, a11, a12), (a02, a12, a22)), (b0, b1, b2), k)


def axes_centroid(N_s, lam: int) -> np.ndarray:
    """The point of the mechanism the frame-free test takes moments about.

    In the plane, the mean of the pivots of the revolute columns of ``N_s``; in space,
    the point nearest all their axes in the least-squares sense (``sum_i (I - w_i
    w_i^T) (x - a_i) = 0``, ``w_i`` an axis direction and ``a_i`` a point on it). When
    every axis has the same direction the point is free along it (and the moments do
    not depend on it): the mean of the axes' points nearest the origin is taken. The
    origin when no column rotates. It is a point of the axes' configuration: moving
    the world origin by ``d`` moves it by ``-d``.

    Parameters
    ----------
    N_s : array_like, shape (..., lam * l, n)
        One matrix or a stack.
    lam : {3, 6}

    Returns
    -------
    numpy.ndarray, shape (..., 2) or (..., 3)

    Examples
    --------
    >>> from p3rlib.kinematics.screws import planar_prismatic as P, planar_revolute as R
    >>> axes_centroid(np.column_stack([R([2.0, 0.0]), R([0.0, 1.0]), P([1.0, 0.0])]), 3)
    array([1. , 0.5])
    """
    N_s = np.asarray(N_s, dtype=float)
    _check_lam(lam)
    if N_s.ndim == 2:
        return _Axes.of(N_s, lam).centroid(N_s)
    flat = N_s.reshape(-1, *N_s.shape[-2:])
    return np.array([_Axes.of(m, lam).centroid(m) for m in flat]).reshape(*N_s.shape[:-2], -1)


def recentre(N_s, inverse, lam: int, point=None) -> tuple[np.ndarray, np.ndarray]:
    """``N_s`` and its inverse with every moment taken about ``point`` (default
    :func:`axes_centroid`): the same rates, numbers that do not depend on the origin.

    Each circuit's block of ``lam`` rows is multiplied by the adjoint of the translation
    to ``point`` (a screw ``[w; v_O]`` becomes ``[w; v_O + w x point]``), so the
    inverse is multiplied by its inverse on the right.

    Parameters
    ----------
    N_s, inverse : array_like, shape (..., n, n)
        One matrix (or a stack) and its inverse.
    lam : {3, 6}
    point : array_like, shape (..., 2) or (..., 3), optional

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)

    Examples
    --------
    >>> from p3rlib.kinematics.screws import planar_prismatic as P, planar_revolute as R
    >>> N = np.column_stack([R([2.0, 0.0]), R([0.0, 1.0]), P([1.0, 0.0])])
    >>> M, Minv = recentre(N, np.linalg.inv(N), 3)
    >>> M[:, 0], bool(np.allclose(M @ Minv, np.eye(3)))
    (array([ 1. , -0.5, -1. ]), True)
    """
    N_s = np.asarray(N_s, dtype=float)
    inverse = np.asarray(inverse, dtype=float)
    _check_lam(lam)
    if N_s.ndim == 2:
        return _Axes.of(N_s, lam).centred(N_s, inverse, point)
    flat, iflat = N_s.reshape(-1, *N_s.shape[-2:]), inverse.reshape(-1, *inverse.shape[-2:])
    dim = 2 if lam == 3 else 3
    pts = (None if point is None
           else np.broadcast_to(np.asarray(point, float), (*N_s.shape[:-2], dim)).reshape(-1, dim))
    out = [_Axes.of(m, lam).centred(m, x, None if pts is None else pts[i])
           for i, (m, x) in enumerate(zip(flat, iflat, strict=True))]
    return (np.array([o[0] for o in out]).reshape(N_s.shape),
            np.array([o[1] for o in out]).reshape(inverse.shape))


class SingularNetworkError(ValueError):
    """``N_s`` is singular or ill-conditioned for the chosen primaries.

    Attributes
    ----------
    condition_number : float
        Unit-free condition number of ``N_s`` (:func:`condition_number`; ``inf`` when
        exactly singular).
    joints : tuple of str
        Secondary joints that take part in the lost direction (the largest
        entries of the null vector of ``N_s``).

    Examples
    --------
    >>> from p3rlib.kinematics.graph import Joint, MechanismGraph
    >>> from p3rlib.kinematics.screws import planar_revolute as R
    >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "2"),
    ...                     Joint("c", "2", "3"), Joint("d", "0", "3")])
    >>> toggle = {"a": R([0, 0]), "b": R([1, 0]), "c": R([2, 0]), "d": R([3, 0])}
    >>> try:
    ...     DaviesModel(g, ["a"]).rates(toggle, [1.0])
    ... except SingularNetworkError as e:
    ...     print(e.joints)
    ('b', 'c', 'd')
    """

    def __init__(self, condition_number: float, joints: Sequence[str], detail: str = ""):
        self.condition_number = float(condition_number)
        self.joints = tuple(joints)
        msg = (f"secondary network matrix N_s is singular (condition number "
               f"{self.condition_number:.3g}); the secondaries {list(self.joints)} "
               f"cannot be solved from the primaries")
        super().__init__(msg + (f": {detail}" if detail else ""))


class PrimaryChoiceError(ValueError):
    """The primaries do not leave a square ``N_s``, or name unknown joints.

    Examples
    --------
    >>> from p3rlib.kinematics.graph import Joint, MechanismGraph
    >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "0")])
    >>> try:
    ...     DaviesModel(g, ["a"])
    ... except PrimaryChoiceError as e:
    ...     print(str(e)[:40])
    1 primaries leave 1 secondaries, but N h
    """


def network_matrix(graph: MechanismGraph, screws: Mapping[str, np.ndarray] | np.ndarray | None
                   = None, circuits: Sequence[Circuit] | None = None) -> np.ndarray:
    """Network matrix ``N`` of Eq. (5) and (9).

    Row block ``k`` (of height lambda = 3 planar, 6 spatial) holds circuit ``k``;
    column ``j`` holds the signed normalized screw of joint ``j``.

    Parameters
    ----------
    graph : MechanismGraph
    screws : mapping name -> screw, or array of shape (n, lambda), optional
        Current screws; joints missing from a mapping use their own ``Joint.screw``.
    circuits : sequence of Circuit, optional
        Default: the fundamental circuits of ``graph``.

    Returns
    -------
    numpy.ndarray, shape (lambda * l, n)

    Examples
    --------
    >>> from p3rlib.kinematics.graph import Joint
    >>> g = MechanismGraph([Joint("a", "0", "1", screw=[1, 0, 0]),
    ...                     Joint("b", "1", "0", screw=[0, 1, 0])])
    >>> network_matrix(g)
    array([[1., 0.],
           [0., 1.],
           [0., 0.]])
    """
    S = _screw_array(graph, screws)
    B = graph.circuit_matrix(circuits)
    lam = S.shape[1]
    return (B[:, None, :] * S.T[None, :, :]).reshape(B.shape[0] * lam, S.shape[0])


def _screw_array(graph: MechanismGraph, screws) -> np.ndarray:
    if not isinstance(graph, MechanismGraph):
        raise ValueError(f"graph must be a MechanismGraph, got {type(graph).__name__}")
    if screws is not None and not isinstance(screws, Mapping):
        try:
            S = np.asarray(screws, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"screws must be a mapping name -> screw or an array of shape "
                             f"({len(graph.joints)}, 3 or 6), got {describe_value(screws)}"
                             ) from None
        if S.ndim != 2 or S.shape[0] != len(graph.joints) or S.shape[1] not in (3, 6):
            raise ValueError(f"screws must have shape ({len(graph.joints)}, 3 or 6), "
                             f"got {S.shape}")
        if not np.all(np.isfinite(S)):
            raise ValueError("screws must be finite")
        return S
    screws = {} if screws is None else dict(screws)
    unknown = set(screws) - set(graph.joint_names)
    if unknown:
        raise ValueError(f"screws given for unknown joints {sorted(unknown)}")
    rows = []
    for j in graph.joints:
        if j.name in screws:  # Joint.screw is checked by Joint itself
            s = check_vector(screws[j.name], f"screws[{j.name!r}] (3 planar or 6 spatial "
                                             f"components)", (3, 6))
        elif j.screw is None:
            raise ValueError(f"joint {j.name!r} has no screw")
        else:
            s = j.screw
        rows.append(s)
    sizes = {r.size for r in rows}
    if len(sizes) != 1:
        raise ValueError("all screws must be planar (3) or all spatial (6)")
    return np.array(rows)


def mobility(N: np.ndarray, tol: float | None = None) -> tuple[int, int]:
    """Rank of ``N`` and the mobility ``n - rank(N)`` it leaves.

    Examples
    --------
    >>> mobility(np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    (2, 1)
    >>> mobility([1.0, 2.0])
    Traceback (most recent call last):
    ...
    ValueError: N must be a 2-D matrix (rows: circuit equations, columns: joints), got shape (2,)
    """
    try:
        N = np.asarray(N, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"N must be a 2-D matrix of numbers, got {describe_value(N)}") from None
    if N.ndim != 2:
        raise ValueError(f"N must be a 2-D matrix (rows: circuit equations, columns: joints), "
                         f"got shape {N.shape}")
    if not np.all(np.isfinite(N)):
        raise ValueError("N must be finite")
    if tol is not None:
        tol = check_scalar(tol, "tol", positive=True, allow_zero=True)
    r = int(np.linalg.matrix_rank(N, tol=tol))
    return r, N.shape[1] - r


@dataclass(frozen=True)
class DaviesModel:
    """A primary/secondary split of a mechanism's joints (Eq. 6 and 7).

    Parameters
    ----------
    graph : MechanismGraph
    primaries : sequence of str
        Joints whose rates are imposed. The rest are secondaries.
    circuits : sequence of Circuit, optional
        Circuits to use (default: the graph's fundamental circuits).
    lam : int
        Screw dimension, 3 (planar) or 6 (spatial).
    length : float, optional
        Characteristic length of the mechanism (m, or whatever unit its screws
        use), for the unit-free singularity test: linear rows of ``N_s`` are
        divided by it and prismatic columns multiplied by it. ``None`` takes the
        length from each ``N_s`` (:func:`unit_free_scaling`).
    moments : {"origin", "centroid"}
        Where the singularity test takes the screws' moments before it scales
        (:data:`MOMENT_POINTS`): about the world origin (the default, the paper's
        frame: the number changes when the origin moves), or about the centroid of
        ``N_s``'s revolute axes (:func:`recentre`), which makes it frame-free as well
        as unit-free. The rates do not depend on it.

    Examples
    --------
    A four-bar linkage driven at its crank ``a``:

    >>> from p3rlib.kinematics.graph import Joint
    >>> from p3rlib.kinematics.screws import planar_revolute as R
    >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "2"),
    ...                     Joint("c", "2", "3"), Joint("d", "0", "3")])
    >>> model = DaviesModel(g, ["a"])
    >>> screws = {"a": R([0, 0]), "b": R([0, 1]), "c": R([2, 1]), "d": R([2, 0])}
    >>> np.round(model.rates(screws, [1.0]), 6)
    array([ 1., -1.,  1.,  1.])
    """

    graph: MechanismGraph
    primaries: tuple[str, ...]
    circuits: tuple[Circuit, ...] | None = None
    lam: int = 3
    length: float | None = None
    moments: str = "origin"

    def __post_init__(self):
        if self.moments not in MOMENT_POINTS:
            raise ValueError(f"moments must be one of {list(MOMENT_POINTS)}, "
                             f"got {describe_value(self.moments)}")
        if not isinstance(self.graph, MechanismGraph):
            raise ValueError(f"graph must be a MechanismGraph, got {type(self.graph).__name__}")
        try:
            primaries = names_tuple(self.primaries, "primaries", unique=False, allow_empty=True)
        except ValueError as e:
            raise PrimaryChoiceError(str(e)) from None
        object.__setattr__(self, "primaries", primaries)
        if isinstance(self.lam, (bool, np.bool_)) or self.lam not in (3, 6):
            raise ValueError(f"lam must be 3 (planar) or 6 (spatial), got {self.lam!r}")
        object.__setattr__(self, "lam", int(self.lam))
        if self.circuits is not None:
            if isinstance(self.circuits, (str, bytes, Circuit)):
                raise ValueError(f"circuits must be a sequence of Circuit, got "
                                 f"{type(self.circuits).__name__}")
            for i, c in enumerate(self.circuits):
                if not isinstance(c, Circuit):
                    raise ValueError(f"circuits[{i}] must be a Circuit, got {type(c).__name__}")
        circuits = tuple(self.graph.circuits() if self.circuits is None else self.circuits)
        object.__setattr__(self, "circuits", circuits)
        names = self.graph.joint_names
        unknown = [p for p in self.primaries if p not in names]
        if unknown:
            raise PrimaryChoiceError(f"unknown primary joints {unknown}; joints are {list(names)}")
        if len(set(self.primaries)) != len(self.primaries):
            raise PrimaryChoiceError(f"a primary joint is named twice: {list(self.primaries)}")
        rows = self.lam * len(circuits)
        n_sec = len(names) - len(self.primaries)
        if n_sec != rows:
            raise PrimaryChoiceError(
                f"{len(self.primaries)} primaries leave {n_sec} secondaries, but N has "
                f"{rows} rows ({len(circuits)} circuits x {self.lam} screw components "
                f"each); choose {len(names) - rows} primaries")
        object.__setattr__(self, "_B", self.graph.circuit_matrix(circuits))
        p_idx = self.graph.index(self.primaries)
        s_idx = np.array([i for i in range(len(names)) if i not in set(p_idx)], dtype=int)
        object.__setattr__(self, "_p", p_idx)
        object.__setattr__(self, "_s", s_idx)
        object.__setattr__(self, "_eye", np.eye(len(s_idx)))
        scale = None
        if self.length is not None:
            L = check_scalar(self.length, "length", positive=True,
                             expected="a positive finite length")
            _, lin = _row_kinds(rows, self.lam)
            r = np.ones(rows)
            r[lin] = 1.0 / L
            c = np.array([L if self.graph.joint(names[i]).kind == "P" else 1.0 for i in s_idx])
            scale = (r, c, 1.0 / c)
        object.__setattr__(self, "_scale", scale)
        axes = None
        if self.moments == "centroid":  # where the secondaries' screws sit: fixed
            Bs = self._B[:, s_idx] != 0
            rotating = np.array([self.graph.joint(names[i]).kind != "P" for i in s_idx],
                                dtype=bool)
            axes = _Axes(Bs.argmax(axis=0), rotating, self.lam, len(circuits))
        object.__setattr__(self, "_axes", axes)

    @property
    def secondaries(self) -> tuple[str, ...]:
        """Secondary joint names, in graph order."""
        names = self.graph.joint_names
        return tuple(names[i] for i in self._s)

    @property
    def primary_index(self) -> np.ndarray:
        """Column indices of the primaries in the graph's joint order."""
        return self._p.copy()

    @property
    def secondary_index(self) -> np.ndarray:
        """Column indices of the secondaries in the graph's joint order."""
        return self._s.copy()

    def network_matrix(self, screws) -> np.ndarray:
        """``N`` for the current screws, shape ``(lam * l, n)``."""
        S = _screw_array(self.graph, screws)
        if S.shape[1] != self.lam:
            raise ValueError(f"screws have {S.shape[1]} components, model expects {self.lam}")
        B = self._B
        return (B[:, None, :] * S.T[None, :, :]).reshape(B.shape[0] * self.lam, S.shape[0])

    def _check_N(self, N) -> np.ndarray:
        """``N`` as a finite float matrix of this model's shape, else ``ValueError``."""
        shape = (self.lam * len(self.circuits), len(self.graph.joints))
        try:
            N = np.asarray(N, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"N must be a matrix of numbers of shape {shape}") from None
        if N.shape != shape:
            raise ValueError(f"N must have shape {shape} (lam * circuits, joints), "
                             f"got {N.shape}")
        if not np.all(np.isfinite(N)):
            raise ValueError("N must be finite")
        return N

    def split(self, N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(N_p, N_s)`` of Eq. (6): the primary and secondary columns of ``N``."""
        N = self._check_N(N)
        return N[:, self._p], N[:, self._s]

    def check(self, N_s: np.ndarray) -> float:
        """Unit-free condition number of ``N_s`` (:func:`condition_number`).

        Raises :class:`SingularNetworkError` at or above :data:`COND_LIMIT`.

        Examples
        --------
        >>> from p3rlib.kinematics.graph import Joint
        >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "2"),
        ...                     Joint("c", "2", "3"), Joint("d", "0", "3")])
        >>> DaviesModel(g, ["a"]).check(np.eye(3)) == 1.0
        True
        """
        n = len(self._s)
        try:
            N_s = np.asarray(N_s, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"N_s must be a {n}x{n} matrix of numbers") from None
        if N_s.shape != (n, n):
            raise ValueError(f"N_s must have shape ({n}, {n}), got {N_s.shape}")
        if not np.all(np.isfinite(N_s)):
            raise ValueError("N_s must be finite")
        try:
            inverse = np.linalg.inv(N_s)
        except np.linalg.LinAlgError:
            raise self.singular_error(N_s) from None
        cond = self._measure(N_s, inverse)
        if not cond < COND_LIMIT:
            raise self.singular_error(N_s)
        return cond

    def centred(self, N_s: np.ndarray, inverse: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``N_s`` and its inverse as this model's singularity test sees them: with
        ``moments="centroid"`` every moment about the centroid of the secondaries'
        revolute axes (:func:`recentre`), else unchanged. Works on stacks too.

        Examples
        --------
        >>> from p3rlib.kinematics.graph import Joint
        >>> from p3rlib.kinematics.screws import planar_revolute as R
        >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "2"),
        ...                     Joint("c", "2", "3"), Joint("d", "0", "3")])
        >>> m = DaviesModel(g, ["a"], moments="centroid")
        >>> N_s = np.column_stack([R([0, 1]), R([2, 1]), R([2, 0])])
        >>> m.centred(N_s, np.linalg.inv(N_s))[0][:, 0]      # pivots' centroid (4/3, 2/3)
        array([1.        , 0.33333333, 1.33333333])
        """
        if self._axes is None:
            return N_s, inverse
        return self._axes.centred(np.asarray(N_s, dtype=float), np.asarray(inverse, dtype=float))

    def _measure(self, N_s: np.ndarray, inverse: np.ndarray) -> float:
        """The unit-free 1-norm condition number, with this model's scaling (and moments)."""
        if self._axes is not None:
            N_s, inverse = self._axes.centred(N_s, inverse)
        if self._scale is None:
            return _conditioning(N_s, self.lam, inverse)
        r, c, ic = self._scale
        v = float(((r @ np.abs(N_s)) * c).max() * ((ic @ np.abs(inverse)) / r).max())
        return v if v < math.inf else math.inf

    def singular_error(self, N_s: np.ndarray, detail: str = "") -> SingularNetworkError:
        """The :class:`SingularNetworkError` for ``N_s``: its unit-free condition number
        and the secondaries of its (near) null vector. ``detail`` is appended to the
        message.

        Examples
        --------
        >>> from p3rlib.kinematics.graph import Joint
        >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "2"),
        ...                     Joint("c", "2", "3"), Joint("d", "0", "3")])
        >>> e = DaviesModel(g, ["a"]).singular_error(np.zeros((3, 3)), "at rest")
        >>> e.condition_number, str(e).endswith("at rest")
        (inf, True)
        """
        N_s = np.asarray(N_s, dtype=float)
        M = N_s
        if self._axes is not None:  # the same null space; the measure's own matrix
            M = self._axes.centred(N_s, np.eye(len(N_s)))[0]
        rows, cols = (unit_free_scaling(M, self.lam) if self._scale is None
                      else self._scale[:2])
        vt = np.linalg.svd(rows[:, None] * M * cols[None, :])[2]
        try:
            cond = self._measure(N_s, np.linalg.inv(N_s))
        except np.linalg.LinAlgError:
            cond = math.inf
        null = np.abs(vt[-1])  # the lost direction, in unit-free rates
        sec = self.secondaries
        involved = [sec[i] for i in np.flatnonzero(null > 0.1 * null.max())]
        return SingularNetworkError(cond, involved, detail)

    def solve(self, N: np.ndarray, qd_p, rhs: np.ndarray | None = None) -> np.ndarray:
        """Secondary rates ``-N_s^-1 (N_p q_dot_p + rhs)`` of Eq. (7), shape (n_s,).

        ``rhs`` (optional, shape ``(lam * l,)``) adds a known term, e.g. a closure error.

        Examples
        --------
        The four-bar of :class:`~p3rlib.kinematics.mechanisms.FourBar`, driven at ``a``:

        >>> from p3rlib.kinematics.mechanisms import FourBar
        >>> fb = FourBar()
        >>> model = fb.model()
        >>> qd_s = model.solve(model.network_matrix(fb.screws(1.0)), [1.0])
        >>> bool(np.allclose(qd_s, [fb.rates(1.0, 1.0)[j] for j in "bcd"]))
        True
        """
        N = self._check_N(N)
        try:
            qd_p = np.asarray(qd_p, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"qd_p must be {len(self.primaries)} numbers "
                             f"({list(self.primaries)}), got {describe_value(qd_p)}") from None
        if qd_p.size != len(self.primaries):
            raise ValueError(f"qd_p must have {len(self.primaries)} entries "
                             f"({list(self.primaries)}), got {qd_p.size}")
        if not np.all(np.isfinite(qd_p)):
            raise ValueError(f"qd_p must be finite, got {qd_p.tolist()}")
        if rhs is not None:
            rhs = check_vector(rhs, "rhs", N.shape[0])
        qd = np.zeros(N.shape[1])
        qd[self._p] = qd_p
        self.solve_in_place(N, qd, rhs=rhs)
        return qd[self._s]

    def solve_in_place(self, N: np.ndarray, qd: np.ndarray, rhs=None, detail: str = ""):
        """Eq. (7) in place: ``qd[s] = -N_s^-1 (N qd + rhs)`` for a full joint vector.

        ``qd`` (shape (n,)) holds the primary rates and zeros at the secondaries, so
        ``N @ qd = N_p qd_p``. The singularity test is :meth:`check`'s
        (:func:`condition_number` against :data:`COND_LIMIT`). LAPACK's ``getrf`` and
        ``getrs`` are called directly: at 6 x 6 the wrappers cost more than the
        arithmetic.

        Returns
        -------
        (lu, piv)
            The LU factors of ``N_s``, for further solves with the same matrix
            (:func:`p3rlib.kinematics.closure.close_circuits` reuses them).

        Raises
        ------
        SingularNetworkError
            With ``detail`` appended to its message.

        Examples
        --------
        >>> from p3rlib.kinematics.mechanisms import FourBar
        >>> fb = FourBar()
        >>> N = fb.model().network_matrix(fb.screws(1.0))
        >>> qd = np.array([1.0, 0.0, 0.0, 0.0])        # crank a at 1 rad/s, b c d unknown
        >>> lu = fb.model().solve_in_place(N, qd)
        >>> float(np.abs(N @ qd).max()) < 1e-12
        True
        """
        N_s = N[:, self._s]
        lu, piv, info = _lapack.dgetrf(N_s)
        cond = math.inf
        if info == 0:
            cond = self._measure(N_s, _lapack.dgetrs(lu, piv, self._eye)[0])
        if not cond < COND_LIMIT:
            raise self.singular_error(N_s, detail)
        b = N @ qd if rhs is None else N @ qd + rhs
        x, _ = _lapack.dgetrs(lu, piv, b)
        qd[self._s] = -x
        return lu, piv

    def rates(self, screws, qd_p) -> np.ndarray:
        """All joint rates (graph order) from the primary rates ``qd_p``.

        Returns
        -------
        numpy.ndarray, shape (n,)
            Rates in rad/s or m/s; ``N @ rates == 0``.
        """
        N = self.network_matrix(screws)
        qd_s = self.solve(N, qd_p)  # validates qd_p before it is placed
        qd = np.empty(N.shape[1])
        qd[self._p] = np.asarray(qd_p, dtype=float).reshape(-1)
        qd[self._s] = qd_s
        return qd
