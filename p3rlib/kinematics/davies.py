"""The Kirchhoff-Davies circulation law: network matrix and its primary/secondary split.

Paper Sec. 3.2, Eq. (3) to (8). For each independent circuit the signed sum of the
joint twists vanishes; stacking the circuits gives the network matrix ``N`` of
shape ``(lambda * l, n)`` and the constraint ``N q_dot = 0`` (Eq. 5). Splitting
the joints into primaries (imposed) and secondaries (solved) gives
``N_p q_dot_p + N_s q_dot_s = 0`` (Eq. 7), hence ``q_dot_s = -N_s^-1 N_p q_dot_p``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .graph import Circuit, MechanismGraph

__all__ = [
    "SingularNetworkError",
    "PrimaryChoiceError",
    "network_matrix",
    "mobility",
    "DaviesModel",
]

#: Condition number of ``N_s`` above which a model counts as singular.
COND_LIMIT = 1e10


class SingularNetworkError(ValueError):
    """``N_s`` is singular or ill-conditioned for the chosen primaries.

    Attributes
    ----------
    condition_number : float
        2-norm condition number of ``N_s`` (``inf`` when exactly singular).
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
    if screws is not None and not isinstance(screws, Mapping):
        S = np.asarray(screws, dtype=float)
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
        s = screws.get(j.name, j.screw)
        if s is None:
            raise ValueError(f"joint {j.name!r} has no screw")
        rows.append(np.asarray(s, dtype=float))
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
    """
    N = np.asarray(N, dtype=float)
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

    def __post_init__(self):
        object.__setattr__(self, "primaries", tuple(self.primaries))
        if self.lam not in (3, 6):
            raise ValueError(f"lam must be 3 (planar) or 6 (spatial), got {self.lam}")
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

    def split(self, N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(N_p, N_s)`` of Eq. (6): the primary and secondary columns of ``N``."""
        N = np.asarray(N, dtype=float)
        return N[:, self._p], N[:, self._s]

    def check(self, N_s: np.ndarray) -> float:
        """Condition number of ``N_s``; raise :class:`SingularNetworkError` above the limit."""
        sv = np.linalg.svd(N_s, compute_uv=False)
        cond = np.inf if sv[-1] == 0 else sv[0] / sv[-1]
        if not cond < COND_LIMIT:
            raise self.singular_error(N_s)
        return float(cond)

    def singular_error(self, N_s: np.ndarray, detail: str = "") -> SingularNetworkError:
        """The :class:`SingularNetworkError` for ``N_s``: its condition number and the
        secondaries of its (near) null vector. ``detail`` is appended to the message.

        Examples
        --------
        >>> from p3rlib.kinematics.graph import Joint
        >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "2"),
        ...                     Joint("c", "2", "3"), Joint("d", "0", "3")])
        >>> e = DaviesModel(g, ["a"]).singular_error(np.zeros((3, 3)), "at rest")
        >>> e.condition_number, str(e).endswith("at rest")
        (inf, True)
        """
        sv, vt = np.linalg.svd(N_s)[1:]
        cond = np.inf if sv[-1] == 0 else sv[0] / sv[-1]
        null = np.abs(vt[-1])
        sec = self.secondaries
        involved = [sec[i] for i in np.flatnonzero(null > 0.1 * null.max())]
        return SingularNetworkError(cond, involved, detail)

    def solve(self, N: np.ndarray, qd_p, rhs: np.ndarray | None = None) -> np.ndarray:
        """Secondary rates ``-N_s^-1 (N_p q_dot_p + rhs)`` of Eq. (7), shape (n_s,).

        ``rhs`` (optional, shape ``(lam * l,)``) adds a known term, e.g. a closure error.
        """
        N_p, N_s = self.split(N)
        qd_p = np.asarray(qd_p, dtype=float).reshape(-1)
        if qd_p.size != len(self.primaries):
            raise ValueError(f"qd_p must have {len(self.primaries)} entries "
                             f"({list(self.primaries)}), got {qd_p.size}")
        b = N_p @ qd_p if rhs is None else N_p @ qd_p + rhs
        self.check(N_s)
        return np.linalg.solve(N_s, -b)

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
