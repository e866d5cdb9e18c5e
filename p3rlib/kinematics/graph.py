"""Directed mechanism graphs, independent circuits and circuit signs (paper Sec. 3.4).

Links are the vertices of the graph and joints its directed arcs: the arc of
joint ``j`` from link ``a`` to link ``b`` says that ``j`` moves ``b`` relative to
``a``. A circuit is a closed walk with an orientation; a joint enters the
circuit equation (Eq. 3) with the sign ``+1`` when its arc points along the
circuit and ``-1`` when it points against it.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .screws import check_vector

__all__ = ["JOINT_KINDS", "Joint", "Circuit", "MechanismGraph", "names_tuple"]

#: Kinds of joint: revolute, prismatic, helical.
JOINT_KINDS: tuple[str, ...] = ("R", "P", "H")


def names_tuple(names, what: str, *, unique: bool = True, allow_empty: bool = False
                ) -> tuple[str, ...]:
    """``names`` as a tuple of non-empty strings, or a ``ValueError`` naming ``what``.

    A bare string is refused: ``"ab"`` could mean one joint ``"ab"`` or the two
    joints ``"a"`` and ``"b"``.

    Parameters
    ----------
    names : sequence of str
    what : str
        Argument name used in the error message.
    unique : bool
        Refuse a name given twice.
    allow_empty : bool
        Accept an empty sequence.

    Returns
    -------
    tuple of str

    Examples
    --------
    >>> names_tuple(["a", "b"], "primaries")
    ('a', 'b')
    >>> names_tuple("ab", "primaries")
    Traceback (most recent call last):
    ...
    ValueError: primaries must be a sequence of names, not the string 'ab': give \
['a', 'b'] or ['ab']
    """
    if isinstance(names, (str, bytes)):
        raise ValueError(f"{what} must be a sequence of names, not the string {names!r}: "
                         f"give {list(names) if isinstance(names, str) else names!r} "
                         f"or [{names!r}]")
    if isinstance(names, np.ndarray):
        names = names.tolist()
    try:
        out = tuple(names)
    except TypeError:
        raise ValueError(f"{what} must be a sequence of names, got "
                         f"{type(names).__name__}") from None
    for n in out:
        if not isinstance(n, str) or not n:
            raise ValueError(f"{what} must hold non-empty strings, got {n!r}")
    if not out and not allow_empty:
        raise ValueError(f"{what} must name at least one joint, got an empty sequence")
    if unique and len(set(out)) != len(out):
        twice = sorted({n for n in out if out.count(n) > 1})
        raise ValueError(f"{what}: {twice} given more than once")
    return out


@dataclass(frozen=True)
class Joint:
    """One kinematic pair: a directed arc that moves ``child`` relative to ``parent``.

    Parameters
    ----------
    name : str
        Unique joint name, e.g. ``"A"`` or ``"pr"``.
    parent, child : str
        Link names; the joint moves ``child`` relative to ``parent``.
    screw : array_like of shape (3,) or (6,), optional
        Its normalized screw in the current configuration, planar or spatial.
    kind : str
        ``"R"`` (revolute), ``"P"`` (prismatic), ``"H"`` (helical); informative.

    Examples
    --------
    >>> Joint("B", "1", "2", screw=[1.0, 0.0, -0.5]).screw
    array([ 1. ,  0. , -0.5])
    """

    name: str
    parent: str
    child: str
    screw: np.ndarray | None = field(default=None, compare=False)
    kind: str = "R"

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"joint name must be a non-empty string, got {self.name!r}")
        for role in ("parent", "child"):
            link = getattr(self, role)
            if not isinstance(link, str) or not link:
                raise ValueError(f"joint {self.name!r}: {role} must be a non-empty link name "
                                 f"(str), got {link!r}")
        if self.parent == self.child:
            raise ValueError(f"joint {self.name!r} connects link {self.parent!r} to itself")
        if not isinstance(self.kind, str) or self.kind not in JOINT_KINDS:
            raise ValueError(f"joint {self.name!r}: kind must be 'R', 'P' or 'H', "
                             f"got {self.kind!r}")
        if self.screw is not None:
            object.__setattr__(
                self, "screw", check_vector(self.screw, f"screw of joint {self.name!r}", (3, 6))
            )


@dataclass(frozen=True)
class Circuit:
    """An oriented independent circuit: the joints it passes and their signs.

    Parameters
    ----------
    name : str
    joints : tuple of str
        Joint names in the order of traversal.
    signs : tuple of int
        ``+1`` where the arc follows the circuit orientation, ``-1`` where it opposes it.

    Examples
    --------
    >>> c = Circuit("1", ("A", "B"), (1, -1))
    >>> c.sign("B")
    -1
    >>> c.reversed().sign("B")
    1
    """

    name: str
    joints: tuple[str, ...]
    signs: tuple[int, ...]

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise ValueError(f"circuit name must be a string, got {self.name!r}")
        object.__setattr__(self, "joints", names_tuple(self.joints, f"circuit {self.name!r} "
                                                                    "joints", unique=False,
                                                                    allow_empty=True))
        if isinstance(self.signs, (str, bytes)):
            raise ValueError(f"circuit signs must be a sequence of +1 or -1, got {self.signs!r}")
        try:
            signs = tuple(self.signs)
        except TypeError:
            raise ValueError(f"circuit signs must be a sequence of +1 or -1, "
                             f"got {self.signs!r}") from None
        if any(isinstance(s, (bool, np.bool_)) for s in signs):
            raise ValueError(f"circuit signs must be +1 or -1, got {signs}")
        object.__setattr__(self, "signs", signs)
        if len(self.joints) != len(self.signs):
            raise ValueError("a circuit needs one sign per joint")
        if len(set(self.joints)) != len(self.joints):
            raise ValueError(f"circuit {self.name!r} passes a joint twice: {self.joints}")
        if any(s not in (1, -1) for s in self.signs):
            raise ValueError(f"circuit signs must be +1 or -1, got {self.signs}")
        object.__setattr__(self, "signs", tuple(int(s) for s in self.signs))

    def sign(self, joint: str) -> int:
        """Sign of ``joint`` in this circuit, ``0`` if the circuit does not pass it."""
        try:
            return self.signs[self.joints.index(joint)]
        except ValueError:
            return 0

    def reversed(self) -> Circuit:
        """The same circuit walked the other way (every sign flips)."""
        return Circuit(self.name, self.joints[::-1], tuple(-s for s in self.signs[::-1]))


class MechanismGraph:
    """Directed graph of a mechanism: links as vertices, joints as arcs.

    Parameters
    ----------
    joints : iterable of Joint
        The arcs. Their link names define the vertex set unless ``links`` is given.
    links : sequence of str, optional
        All link names; a joint naming another link is an error.
    base : str, optional
        The fixed link (default: the parent of the first joint).

    Raises
    ------
    ValueError
        On a duplicate joint name, an unknown link or a disconnected graph.

    Examples
    --------
    A four-bar linkage: base ``0``, crank ``1``, coupler ``2``, rocker ``3``.

    >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "2"),
    ...                     Joint("c", "2", "3"), Joint("d", "0", "3")])
    >>> g.joint_names, g.n_circuits
    (('a', 'b', 'c', 'd'), 1)
    >>> g.circuits()[0]
    Circuit(name='c', joints=('c', 'd', 'a', 'b'), signs=(1, -1, 1, 1))
    """

    def __init__(self, joints: Iterable[Joint], links: Sequence[str] | None = None,
                 base: str | None = None):
        if isinstance(joints, (str, bytes, Joint)):
            raise ValueError(f"joints must be a sequence of Joint, got {type(joints).__name__}")
        try:
            self.joints: tuple[Joint, ...] = tuple(joints)
        except TypeError:
            raise ValueError(f"joints must be a sequence of Joint, got "
                             f"{type(joints).__name__}") from None
        if not self.joints:
            raise ValueError("a mechanism graph needs at least one joint")
        for i, j in enumerate(self.joints):
            if not isinstance(j, Joint):
                raise ValueError(f"joints[{i}] must be a Joint, got {type(j).__name__}")
        names = [j.name for j in self.joints]
        seen = set()
        for n in names:
            if n in seen:
                raise ValueError(f"duplicate joint name {n!r}")
            seen.add(n)
        if links is None:
            ordered: list[str] = []
            for j in self.joints:
                for link in (j.parent, j.child):
                    if link not in ordered:
                        ordered.append(link)
            links = ordered
        self.links: tuple[str, ...] = names_tuple(links, "links", unique=False)
        if len(set(self.links)) != len(self.links):
            raise ValueError(f"duplicate link name in {self.links}")
        known = set(self.links)
        for j in self.joints:
            for link in (j.parent, j.child):
                if link not in known:
                    raise ValueError(f"joint {j.name!r} names unknown link {link!r}")
        self.base = self.joints[0].parent if base is None else base
        if self.base not in known:
            raise ValueError(f"unknown base link {self.base!r}")
        self._index = {n: i for i, n in enumerate(names)}
        self._adjacent: dict[str, list[tuple[Joint, str]]] = {link: [] for link in self.links}
        for j in self.joints:
            self._adjacent[j.parent].append((j, j.child))
            self._adjacent[j.child].append((j, j.parent))
        reached = self._bfs_tree(self.base)[1]
        missing = [link for link in self.links if link not in reached]
        if missing:
            raise ValueError(f"the mechanism graph is disconnected: links {missing} "
                             f"are not reachable from base {self.base!r}")

    # -- basic facts ---------------------------------------------------------------
    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names in column order of every matrix built from this graph."""
        return tuple(j.name for j in self.joints)

    @property
    def n_circuits(self) -> int:
        """Number of independent circuits ``l = joints - links + 1`` (Euler)."""
        return len(self.joints) - len(self.links) + 1

    def joint(self, name: str) -> Joint:
        """The joint called ``name`` (``ValueError`` if there is none)."""
        try:
            return self.joints[self._index[name]]
        except KeyError:
            raise ValueError(f"unknown joint {name!r}; joints are {self.joint_names}") from None

    def index(self, names: Iterable[str]) -> np.ndarray:
        """Column indices of the named joints, in the given order."""
        names = names_tuple(names, "names", unique=False, allow_empty=True)
        return np.array([self._index[self.joint(n).name] for n in names], dtype=int)

    # -- circuits ------------------------------------------------------------------
    def _bfs_tree(self, root: str, tree_joints: set[str] | None = None):
        parent_arc: dict[str, tuple[Joint, str] | None] = {root: None}
        queue = deque([root])
        while queue:
            link = queue.popleft()
            for j, other in self._adjacent[link]:
                if tree_joints is not None and j.name not in tree_joints:
                    continue
                if other not in parent_arc:
                    parent_arc[other] = (j, link)
                    queue.append(other)
        return parent_arc, set(parent_arc)

    def spanning_tree(self, root: str | None = None) -> tuple[str, ...]:
        """Joint names of a breadth-first spanning tree grown from ``root`` (default base)."""
        root = self.base if root is None else root
        if root not in self._adjacent:
            raise ValueError(f"unknown root link {root!r}")
        parent_arc, _ = self._bfs_tree(root)
        return tuple(arc[0].name for arc in parent_arc.values() if arc is not None)

    def circuits(self, tree: Sequence[str] | None = None, root: str | None = None
                 ) -> list[Circuit]:
        """Independent circuits as the fundamental cycles of a spanning tree.

        Each joint outside the tree (a chord) closes one circuit, oriented along
        the chord and named after it.

        Parameters
        ----------
        tree : sequence of str, optional
            Joint names forming a spanning tree; default a breadth-first tree.
        root : str, optional
            Root of the default tree (default: the base link).

        Raises
        ------
        ValueError
            If the graph has no circuit, or ``tree`` is not a spanning tree.
        """
        if self.n_circuits < 1:
            raise ValueError("the mechanism graph has no circuit: it is an open (tree) chain")
        root = self.base if root is None else root
        tree_set = set(self.spanning_tree(root) if tree is None
                       else names_tuple(tree, "tree", unique=False, allow_empty=True))
        for n in tree_set:
            self.joint(n)
        parent_arc, reached = self._bfs_tree(root, tree_set)
        if len(tree_set) != len(self.links) - 1 or len(reached) != len(self.links):
            raise ValueError(f"joints {sorted(tree_set)} do not form a spanning tree")

        def path_to_root(link):
            out = []
            while parent_arc[link] is not None:
                j, up = parent_arc[link]
                out.append((j, link, up))  # walking from link up to its tree parent
                link = up
            return out

        result = []
        for chord in self.joints:
            if chord.name in tree_set:
                continue
            # walk: chord parent -> chord child, then child up to the common
            # ancestor, then down to the chord parent
            up_child = path_to_root(chord.child)
            up_parent = path_to_root(chord.parent)
            child_links = [chord.child] + [u for _, _, u in up_child]
            parent_links = [chord.parent] + [u for _, _, u in up_parent]
            common = next(link for link in child_links if link in set(parent_links))
            walk = [(chord, chord.parent, chord.child)]
            for j, frm, to in up_child:
                if frm == common:
                    break
                walk.append((j, frm, to))
            down = []
            for j, frm, to in up_parent:
                if frm == common:
                    break
                down.append((j, to, frm))  # reversed: walking down towards chord.parent
            walk.extend(reversed(down))
            names = tuple(j.name for j, _, _ in walk)
            signs = tuple(1 if (frm == j.parent and to == j.child) else -1 for j, frm, to in walk)
            result.append(Circuit(chord.name, names, signs))
        return result

    def circuit_from_walk(self, name: str, joints: Sequence[str], start: str | None = None
                          ) -> Circuit:
        """A circuit given by hand: the joints in the order they are walked.

        The signs follow from the walk: ``+1`` where it goes from a joint's parent
        to its child.

        Parameters
        ----------
        name : str
        joints : sequence of str
            Joint names around the closed walk.
        start : str, optional
            Link where the walk starts (default: the parent of the first joint).

        Examples
        --------
        >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "2"),
        ...                     Joint("c", "0", "2")])
        >>> g.circuit_from_walk("k", ["a", "b", "c"]).signs
        (1, 1, -1)
        """
        joints = names_tuple(joints, "joints", unique=False, allow_empty=True)
        if len(joints) < 2:
            raise ValueError("a circuit needs at least two joints")
        arcs = [self.joint(n) for n in joints]
        here = arcs[0].parent if start is None else start
        origin = here
        signs = []
        for j in arcs:
            if here == j.parent:
                signs.append(1)
                here = j.child
            elif here == j.child:
                signs.append(-1)
                here = j.parent
            else:
                raise ValueError(f"circuit {name!r}: joint {j.name!r} does not touch link "
                                 f"{here!r}, where the walk has arrived")
        if here != origin:
            raise ValueError(f"circuit {name!r} is not closed: it starts at link {origin!r} "
                             f"and ends at {here!r}")
        return Circuit(name, tuple(joints), tuple(signs))

    def circuit_matrix(self, circuits: Sequence[Circuit] | None = None) -> np.ndarray:
        """Signed incidence of circuits on joints, shape ``(l, n)`` with entries in {-1, 0, 1}.

        Raises ``ValueError`` if the circuits are not independent.

        Examples
        --------
        >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "0")])
        >>> g.circuit_matrix()
        array([[1., 1.]])
        """
        circuits = self.circuits() if circuits is None else list(circuits)
        B = np.zeros((len(circuits), len(self.joints)))
        for k, c in enumerate(circuits):
            for n, s in zip(c.joints, c.signs, strict=True):
                B[k, self._index[self.joint(n).name]] = s
        if np.linalg.matrix_rank(B) < len(circuits):
            raise ValueError("the given circuits are not independent")
        return B
