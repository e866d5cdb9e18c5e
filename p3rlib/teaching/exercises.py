"""Checks for the classroom exercises in ``notebooks/exercises/``.

Each ``check_*`` function takes the student's function, calls it on several
inputs (textbook cases, edge cases and seeded random ones), compares what comes
back with a reference computed here independently of the rest of
:mod:`p3rlib`, and returns a :class:`Feedback`. By default it also prints that
feedback: which input failed, what was expected, what came back and a hint.

A check never raises because of the student's code. A stub that still raises
``NotImplementedError``, an exception inside the student's function, a wrong
shape, a ``None`` or a string all become feedback with ``passed=False``.

==================================  ==========================================
check                               exercise
==================================  ==========================================
:func:`check_planar_screw`          ex01, planar screw of an R or P joint
:func:`check_spatial_screw`         ex01, spatial screw of Eq. (2)
:func:`check_fourbar_network`       ex02, network matrix of a four-bar (Eq. 5)
:func:`check_primaries_4r`          ex03, admissible primaries of a 4R + PPR
:func:`check_output_quartic`        ex04, output-transition quartic (Sec. 5)
:func:`check_t_in`                  ex05, shortest input transition (Sec. 5)
==================================  ==========================================
"""

from __future__ import annotations

import copy
import functools
import itertools
import math
import traceback
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..kinematics.polynomials import Polynomial

__all__ = [
    "Feedback",
    "check_planar_screw",
    "check_spatial_screw",
    "check_fourbar_network",
    "FOURR_JOINTS",
    "check_primaries_4r",
    "check_output_quartic",
    "check_t_in",
]

#: At most this many failing cases are described in full; the rest are counted.
MAX_DETAILS = 4

_PASS, _FAIL = "\N{CHECK MARK}", "\N{BALLOT X}"


# -- the result ---------------------------------------------------------------------
@dataclass(frozen=True, repr=False)
class Feedback:
    """Outcome of one check: whether it passed, and what to tell the student.

    Attributes
    ----------
    title : str
        Which exercise was checked.
    passed : bool
        ``True`` only if every case matched the reference.
    messages : tuple of str
        One line per failing case (input, expected, got, hint) and a summary.

    Examples
    --------
    >>> fb = Feedback("Exercise 0", False, ("case 1 failed", "1 of 2 cases passed"))
    >>> fb
    Feedback('Exercise 0', passed=False, 2 messages)
    >>> print(fb)
    ✗ Exercise 0: not passed yet
      - case 1 failed
      - 1 of 2 cases passed
    """

    title: str
    passed: bool
    messages: tuple[str, ...] = ()

    def __str__(self) -> str:
        head = (f"{_PASS} {self.title}: passed" if self.passed
                else f"{_FAIL} {self.title}: not passed yet")
        body = []
        for m in self.messages:
            lines = str(m).splitlines() or [""]
            body.append("  - " + lines[0])
            body.extend("    " + x for x in lines[1:])
        return "\n".join([head, *body])

    def __repr__(self) -> str:
        return f"Feedback({self.title!r}, passed={self.passed}, {len(self.messages)} messages)"


# -- helpers: calling student code safely ---------------------------------------------
class _NotImplemented(Exception):
    """The student's function is still the stub."""


class _StudentError(Exception):
    """The student's function raised; ``args[0]`` describes where."""


def _fmt(x) -> str:
    """Short text for a number, array or other value."""
    if isinstance(x, np.ndarray):
        return np.array2string(x, precision=5, suppress_small=True, separator=", ",
                               max_line_width=90)
    if isinstance(x, float):
        return f"{x:.6g}"
    if isinstance(x, (tuple, list)) and all(isinstance(v, (int, float, str)) for v in x):
        return "(" + ", ".join(_fmt(v) if isinstance(v, float) else repr(v) for v in x) + ")"
    text = repr(x)
    return text if len(text) <= 120 else text[:117] + "..."


def _call(fn, *args):
    """Call ``fn`` on copies of ``args``; turn any exception into ``_StudentError``."""
    try:
        return fn(*copy.deepcopy(args))
    except NotImplementedError:
        raise _NotImplemented from None
    except Exception as e:  # noqa: BLE001 - every student mistake becomes feedback
        frames = traceback.extract_tb(e.__traceback__)[1:]
        where = ""
        if frames:
            f = frames[-1]
            where = f" (line {f.lineno}" + (f": {f.line.strip()}" if f.line else "") + ")"
        raise _StudentError(f"raised {type(e).__name__}: {e}{where}") from None


def _as_float_array(value, shape: tuple[int, ...], what: str) -> np.ndarray:
    """``value`` as a finite float array of ``shape``, or ``ValueError`` saying why not."""
    if value is None:
        raise ValueError(f"returned None; did you forget `return`? ({what} expected)")
    try:
        if np.iscomplexobj(value):
            raise TypeError
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"returned {_fmt(value)}, which is not a real numeric array "
                         f"({what} expected)") from None
    if arr.shape != shape:
        extra = ""
        if arr.shape == shape[::-1] and len(shape) == 2:
            extra = " It looks transposed: rows should be twist components, columns joints."
        raise ValueError(f"returned shape {arr.shape}, expected {shape} ({what}).{extra}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"returned non-finite values {_fmt(arr)} (nan or inf)")
    return arr


class _Report:
    """Collects case results and builds the :class:`Feedback`."""

    def __init__(self, title: str, fn_name: str):
        self.title, self.fn_name = title, fn_name
        self.n_pass = self.n_fail = 0
        self.details: list[str] = []
        self.stub = False

    def ok(self):
        self.n_pass += 1

    def fail(self, text: str):
        self.n_fail += 1
        if len(self.details) < MAX_DETAILS:
            self.details.append(text)

    def run(self, label: str, fn, args, judge: Callable) -> bool:
        """Call ``fn(*args)``, pass the value to ``judge``; ``judge`` returns a failure
        text or ``None``. Returns ``False`` when the student's code is still a stub."""
        try:
            got = _call(fn, *args)
            problem = judge(got)
        except _NotImplemented:
            self.stub = True
            return False
        except _StudentError as e:
            problem = f"your function {e.args[0]}"
        except ValueError as e:
            problem = f"your function {e}"
        if problem is None:
            self.ok()
        else:
            self.fail(f"{label}: {problem}")
        return True

    def feedback(self, verbose: bool, advice: str = "") -> Feedback:
        if self.stub:
            msgs = (f"{self.fn_name} is not implemented yet (it raises NotImplementedError).",
                    "Replace `raise NotImplementedError` with your code, then run this cell again.")
            fb = Feedback(self.title, False, msgs)
        else:
            total = self.n_pass + self.n_fail
            msgs = list(self.details)
            if self.n_fail > len(self.details):
                msgs.append(f"... and {self.n_fail - len(self.details)} more failing cases.")
            msgs.append(f"{self.n_pass} of {total} cases passed.")
            if self.n_fail and advice:
                msgs.append(advice)
            fb = Feedback(self.title, self.n_fail == 0 and total > 0, tuple(msgs))
        if verbose:
            print(fb)
        return fb


def _not_callable(title: str, fn, verbose: bool) -> Feedback | None:
    if callable(fn):
        return None
    fb = Feedback(title, False, (f"expected a function, got {_fmt(fn)}. Pass the function "
                                 "itself, without calling it: check(my_function).",))
    if verbose:
        print(fb)
    return fb


def _close(got: np.ndarray, ref: np.ndarray, rtol: float = 1e-9) -> bool:
    scale = max(1.0, float(np.abs(ref).max(initial=0.0)))
    return bool(np.allclose(got, ref, rtol=rtol, atol=rtol * scale))


# -- exercise 1: screws (Eq. 2) ---------------------------------------------------------
def _ref_planar_screw(vector, kind: str) -> np.ndarray:
    v = np.asarray(vector, dtype=float)
    if kind == "R":  # velocity of the body point at the origin: z x (0 - p) = (y, -x)
        return np.array([1.0, v[1], -v[0]])
    u = v / math.hypot(v[0], v[1])
    return np.array([0.0, u[0], u[1]])


def check_planar_screw(fn, *, verbose: bool = True) -> Feedback:
    """Check ``fn(vector, kind)``: the planar normalized screw ``[omega_z, v_x, v_y]``.

    ``kind="R"``: a revolute joint at the point ``vector = (x, y)`` (m).
    ``kind="P"``: a prismatic joint sliding along ``vector`` (any length; the
    screw uses the unit direction). Cases: the origin, textbook points, seeded
    random points, non-unit and negative directions.

    Parameters
    ----------
    fn : callable
        ``fn(vector: numpy.ndarray, kind: str) -> numpy.ndarray`` of shape (3,).
    verbose : bool
        Print the feedback (default ``True``).

    Returns
    -------
    Feedback

    Examples
    --------
    >>> def planar_screw(vector, kind):
    ...     x, y = vector
    ...     if kind == "R":
    ...         return np.array([1.0, y, -x])
    ...     return np.array([0.0, x, y]) / np.hypot(x, y)
    >>> check_planar_screw(planar_screw, verbose=False).passed
    True
    >>> def stub(vector, kind):
    ...     raise NotImplementedError
    >>> fb = check_planar_screw(stub)
    ✗ Exercise 1a (planar screw): not passed yet
      - planar_screw is not implemented yet (it raises NotImplementedError).
      - Replace `raise NotImplementedError` with your code, then run this cell again.
    """
    title = "Exercise 1a (planar screw)"
    if (fb := _not_callable(title, fn, verbose)) is not None:
        return fb
    rng = np.random.default_rng(20240101)
    cases = [("R", [2.0, 0.5]), ("R", [0.0, 0.0]), ("R", [-1.5, 3.0]),
             *(("R", list(rng.uniform(-3, 3, 2))) for _ in range(2)),
             ("P", [3.0, 4.0]), ("P", [0.0, -2.0]), ("P", [1.0, 0.0]),
             *(("P", list(rng.uniform(-3, 3, 2))) for _ in range(2))]
    rep = _Report(title, "planar_screw")

    def judge_for(vector, kind):
        ref = _ref_planar_screw(vector, kind)

        def judge(got):
            g = _as_float_array(got, (3,), "shape (3,): [omega_z, v_x, v_y]")
            if _close(g, ref):
                return None
            msg = f"expected {_fmt(ref)}, got {_fmt(g)}."
            x, y = vector
            if kind == "R":
                if _close(g, np.array([1.0, -y, x])):
                    return msg + (" The linear part has the wrong sign: that is s x s0; "
                                  "Eq. (2) uses s0 x s.")
                if g[0] != 1.0:
                    return msg + " A revolute screw has omega_z = 1 (unit rate)."
                return msg + (" Hint: v is the velocity of the body point at the origin "
                              "when the body turns at 1 rad/s about (x, y).")
            if abs(g[0]) > 1e-12:
                return msg + " A prismatic joint does not rotate: omega_z must be 0."
            if _close(g[1:] / max(np.hypot(*g[1:]), 1e-300), ref[1:]):
                return msg + " Right direction, wrong length: normalise the direction."
            return msg + " Hint: the linear part is the unit vector along the slide."

        return judge

    for kind, vector in cases:
        label = f"planar_screw({_fmt(np.array(vector))}, {kind!r})"
        if not rep.run(label, fn, (np.array(vector), kind), judge_for(vector, kind)):
            break
    return rep.feedback(verbose, "Reminder: planar twists are [omega_z, v_x, v_y] "
                                 "(paper Eq. 2 written in the plane).")


def _ref_spatial_screw(axis, point, pitch) -> np.ndarray:
    s = np.asarray(axis, dtype=float)
    s = s / math.sqrt(float(s @ s))
    if math.isinf(pitch):
        return np.concatenate([np.zeros(3), s])
    s0 = np.asarray(point, dtype=float)
    moment = np.array([s0[1] * s[2] - s0[2] * s[1], s0[2] * s[0] - s0[0] * s[2],
                       s0[0] * s[1] - s0[1] * s[0]])
    return np.concatenate([s, moment + pitch * s])


def check_spatial_screw(fn, *, verbose: bool = True) -> Feedback:
    """Check ``fn(axis, point, pitch)``: the spatial normalized screw of Eq. (2).

    The result is ``[s; s0 x s + h s]`` with ``s`` the *unit* axis, ``s0`` any
    point on the axis and ``h`` the pitch (m/rad); ``pitch = inf`` means a
    prismatic joint, ``[0; s]``. Cases: revolute about x and z, a non-unit axis,
    two different points on the same axis (the screw must not change), helical,
    prismatic, and seeded random axes.

    Parameters
    ----------
    fn : callable
        ``fn(axis: ndarray (3,), point: ndarray (3,), pitch: float) -> ndarray (6,)``.
    verbose : bool
        Print the feedback (default ``True``).

    Returns
    -------
    Feedback

    Examples
    --------
    >>> def spatial_screw(axis, point, pitch):
    ...     s = np.asarray(axis, float) / np.linalg.norm(axis)
    ...     if np.isinf(pitch):
    ...         return np.concatenate([np.zeros(3), s])
    ...     return np.concatenate([s, np.cross(point, s) + pitch * s])
    >>> check_spatial_screw(spatial_screw, verbose=False).passed
    True
    >>> wrong = lambda axis, point, pitch: np.concatenate([axis, np.cross(axis, point)])
    >>> check_spatial_screw(wrong, verbose=False).passed
    False
    """
    title = "Exercise 1b (spatial screw)"
    if (fn_fb := _not_callable(title, fn, verbose)) is not None:
        return fn_fb
    rng = np.random.default_rng(20240102)
    axis_r = rng.normal(size=3)
    cases = [([0, 0, 1], [1, 2, 0], 0.0), ([1, 0, 0], [0, 0, 1], 0.0),
             ([0, 0, 2], [1, 0, 0], 0.0),                 # non-unit axis
             ([0, 0, 1], [1, 2, 5], 0.0),                 # same axis as case 1, other point
             ([0, 3, 0], [4, 5, 6], math.inf),            # prismatic: the point is irrelevant
             ([0, 0, 1], [1, 0, 0], 0.25),                # helical
             (list(axis_r), list(rng.uniform(-2, 2, 3)), 0.0),
             (list(axis_r), list(rng.uniform(-2, 2, 3)), -0.1),
             (list(rng.normal(size=3)), list(rng.uniform(-2, 2, 3)), math.inf)]
    rep = _Report(title, "spatial_screw")

    def judge_for(axis, point, pitch):
        ref = _ref_spatial_screw(axis, point, pitch)

        def judge(got):
            try:
                g = _as_float_array(got, (6,), "shape (6,): [omega; v_O]")
            except ValueError as e:
                if math.isinf(pitch) and "non-finite" in str(e):
                    return (f"your function {e}. pitch = inf is a prismatic joint: handle it "
                            "before using the pitch; the screw is [0, 0, 0, s].")
                raise
            if _close(g, ref):
                return None
            msg = f"expected {_fmt(ref)}, got {_fmt(g)}."
            if math.isinf(pitch):
                return msg + (" pitch = inf is a prismatic joint: the screw is [0, 0, 0, s] "
                              "with s the unit direction; handle it before using the pitch.")
            s = np.asarray(axis, float) / np.linalg.norm(axis)
            if not _close(g[:3], s):
                if _close(g[:3] / max(np.linalg.norm(g[:3]), 1e-300), s):
                    return msg + " Normalise the axis first: s must be a unit vector."
                return msg + " The angular part should be the unit axis s."
            flipped = np.concatenate([s, -(ref[3:] - pitch * s) + pitch * s])
            if _close(g, flipped):
                return msg + " The moment has the wrong sign: use s0 x s, not s x s0."
            if pitch != 0 and _close(g[3:], ref[3:] - pitch * s):
                return msg + " The pitch term h s is missing from the linear part."
            return msg + " Hint: linear part = s0 x s + h s (Eq. 2)."

        return judge

    for axis, point, pitch in cases:
        label = (f"spatial_screw({_fmt(np.array(axis, float))}, "
                 f"{_fmt(np.array(point, float))}, {pitch})")
        args = (np.array(axis, float), np.array(point, float), float(pitch))
        if not rep.run(label, fn, args, judge_for(axis, point, pitch)):
            break
    return rep.feedback(verbose, "Reminder: spatial screws are [s; s0 x s + h s] with s a "
                                 "unit vector (paper Eq. 2).")


# -- exercise 2: network matrix of a four-bar (Eq. 5) -----------------------------------
def _ref_fourbar_network(joints, orientation: int) -> np.ndarray:
    P = np.asarray(joints, dtype=float)
    S = np.stack([np.ones(4), P[:, 1], -P[:, 0]])             # columns a, b, c, d
    signs = orientation * np.array([1.0, 1.0, 1.0, -1.0])     # arc d runs 0 -> 3
    return S * signs


def _fourbar_points(theta: float, ground=2.0, crank=0.8, coupler=2.2, rocker=1.4):
    a = crank * np.array([math.cos(theta), math.sin(theta)])
    o4 = np.array([ground, 0.0])
    d = float(np.linalg.norm(o4 - a))
    m = (coupler**2 - rocker**2 + d * d) / (2 * d)
    h = math.sqrt(coupler**2 - m * m)
    e = (o4 - a) / d
    b = a + m * e + h * np.array([-e[1], e[0]])
    return np.array([[0.0, 0.0], a, b, o4])


def check_fourbar_network(fn, *, verbose: bool = True) -> Feedback:
    """Check ``fn(joints, orientation)``: the 3x4 network matrix ``N`` of a four-bar.

    The four-bar has links 0 (ground), 1, 2, 3 and revolute joints ``a`` (0 -> 1),
    ``b`` (1 -> 2), ``c`` (2 -> 3) and ``d`` (0 -> 3); an arc ``i -> j`` moves
    link ``j`` relative to link ``i``. ``joints`` has shape (4, 2): the positions
    of a, b, c, d in metres. ``orientation = +1`` walks the circuit 0 -> 1 -> 2 ->
    3 -> 0 (along arcs a, b, c and against d); ``-1`` walks it the other way. The
    columns of ``N`` are the signed planar screws of a, b, c, d (Eq. 3 to 5).

    Cases: closed four-bar positions at several crank angles, both orientations,
    a shifted ground pivot and seeded random quadrilaterals.

    Parameters
    ----------
    fn : callable
        ``fn(joints: ndarray (4, 2), orientation: int) -> ndarray (3, 4)``.
    verbose : bool
        Print the feedback (default ``True``).

    Returns
    -------
    Feedback

    Examples
    --------
    >>> def fourbar_network(joints, orientation):
    ...     S = np.array([[1.0, y, -x] for x, y in joints]).T
    ...     return orientation * S * np.array([1, 1, 1, -1])
    >>> check_fourbar_network(fourbar_network, verbose=False).passed
    True
    >>> transposed = lambda joints, orientation: fourbar_network(joints, orientation).T
    >>> fb = check_fourbar_network(transposed, verbose=False)
    >>> "looks transposed" in fb.messages[0]
    True
    """
    title = "Exercise 2 (four-bar network matrix)"
    if (fb := _not_callable(title, fn, verbose)) is not None:
        return fb
    rng = np.random.default_rng(20240103)
    cases = [(_fourbar_points(math.pi / 3), 1), (_fourbar_points(math.pi / 3), -1),
             (_fourbar_points(2.0), 1), (_fourbar_points(-0.7), -1),
             (_fourbar_points(1.0) + [0.5, -1.0], 1)]
    cases += [(rng.uniform(-3, 3, (4, 2)), int(o)) for o in (1, -1, 1)]
    rep = _Report(title, "fourbar_network")
    names = "abcd"

    def judge_for(P, orientation):
        ref = _ref_fourbar_network(P, orientation)

        def judge(got):
            g = _as_float_array(got, (3, 4), "3 twist rows x 4 joint columns a, b, c, d")
            if _close(g, ref):
                return None
            msg = f"expected\n{_fmt(ref)}\ngot\n{_fmt(g)}\n"
            if _close(g, -ref):
                return msg + ("Every sign is flipped: check which way the circuit is walked "
                              f"for orientation={orientation:+d}.")
            if _close(g[:, ::-1], ref) or _close(g[:, [3, 2, 1, 0]], -ref):
                return msg + "The columns are in the wrong order: use a, b, c, d."
            if _close(g * [[1], [-1], [-1]], ref):
                return msg + ("The linear rows have the wrong sign: a revolute at (x, y) "
                              "is [1, y, -x] (s0 x s, Eq. 2).")
            same = [_close(g[:, k], ref[:, k]) for k in range(4)]
            flip = [_close(g[:, k], -ref[:, k]) for k in range(4)]
            if all(s or f for s, f in zip(same, flip, strict=True)):
                bad = [names[k] for k in range(4) if flip[k]]
                return msg + (f"The screws are right but the sign of column(s) {bad} is "
                              "wrong: +1 when the arc points along the walk, -1 against it.")
            return msg + ("Hint: column k is (sign of joint k in the circuit) times its planar "
                          "screw [1, y, -x].")

        return judge

    for P, orientation in cases:
        label = f"fourbar_network(joints={_fmt(np.round(P, 4))}, orientation={orientation:+d})"
        if not rep.run(label, fn, (P.copy(), orientation), judge_for(P, orientation)):
            break
    return rep.feedback(verbose, "Reminder: the circulation law (Eq. 3) adds signed twists "
                                 "around the circuit; N collects them as columns (Eq. 5).")


# -- exercise 3: primaries of a 4R arm closed by a PPR chain (Eq. 6 and 7) ----------------
#: Joint names of the exercise-3 mechanism: the arm's j1..j4, then the PPR chain.
FOURR_JOINTS: tuple[str, ...] = ("j1", "j2", "j3", "j4", "px", "py", "rz")

#: ``N_s`` counts as singular when its condition number exceeds this.
SINGULAR_COND = 1e9


def _ref_4r_network(q, lengths) -> np.ndarray:
    """N (3 x 7) of a planar 4R arm (relative angles ``q``) closed by a PPR chain."""
    q = np.asarray(q, dtype=float)
    L = np.asarray(lengths, dtype=float)
    phi = np.cumsum(q)
    pts = np.vstack([[0.0, 0.0], np.cumsum(L[:, None] * np.c_[np.cos(phi), np.sin(phi)],
                                           axis=0)])
    arm = [np.array([1.0, y, -x]) for x, y in pts[:4]]
    tool = pts[4]
    ppr = [np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]),
           np.array([1.0, tool[1], -tool[0]])]
    # the circuit goes out along the arm (+) and home along the PPR chain (-)
    return np.column_stack(arm + [-s for s in ppr])


def _ref_admissible(primaries, q, lengths) -> tuple[bool, str]:
    prim = list(primaries)
    if len(prim) != 4:
        return False, f"{len(prim)} primaries given; the mechanism needs exactly 4"
    if len(set(prim)) != 4:
        return False, "a joint is named twice"
    unknown = [p for p in prim if p not in FOURR_JOINTS]
    if unknown:
        return False, f"unknown joint(s) {unknown}"
    N = _ref_4r_network(q, lengths)
    sec = [j for j in FOURR_JOINTS if j not in prim]
    Ns = N[:, [FOURR_JOINTS.index(j) for j in sec]]
    sv = np.linalg.svd(Ns, compute_uv=False)
    cond = math.inf if sv[-1] == 0 else sv[0] / sv[-1]
    if cond > SINGULAR_COND:
        return False, (f"N_s of the secondaries {sec} is singular here "
                       f"(condition number {cond:.2g})")
    return True, f"N_s of the secondaries {sec} is invertible (condition number {cond:.3g})"


def _4r_configurations():
    """(label, q, lengths) of the exercise-3 cases."""
    rng = np.random.default_rng(20240104)
    return [("a general pose", np.array([0.3, 0.5, -0.4, 0.7]), np.array([1.0, 0.8, 0.6, 0.4])),
            ("the stretched arm (all angles 0)", np.zeros(4), np.array([1.0, 0.8, 0.6, 0.4])),
            ("the arm folded into a square", np.array([0.0, math.pi / 2, math.pi / 2, math.pi / 4]),
             np.ones(4)),
            ("an arm pointing straight up", np.array([math.pi / 2, 0.0, 0.0, 0.0]),
             np.array([1.0, 1.0, 0.5, 0.5])),
            ("a random pose", rng.uniform(-np.pi, np.pi, 4), rng.uniform(0.3, 1.2, 4))]


def check_primaries_4r(fn, *, verbose: bool = True) -> Feedback:
    """Check ``fn(primaries, q, lengths)``: is this choice of primaries admissible?

    The mechanism is a planar 4R arm (joints ``j1..j4``, relative angles ``q`` in
    rad, link lengths ``lengths`` in m, base joint at the origin) whose tool point
    is tied to the base by a PPR virtual chain (``px``, ``py`` and ``rz`` at the
    tool). It has one circuit, so ``N`` is 3 x 7 and four joints must be primary.
    A choice is admissible when it names four different joints of
    :data:`FOURR_JOINTS` and the 3 x 3 ``N_s`` of the other three is invertible
    (condition number below ``1e9``).

    Cases: all 35 four-joint choices at five poses (general, stretched, folded,
    vertical, random; in the last one the names come in a shuffled order), plus
    choices with too few, repeated or unknown joints.

    Parameters
    ----------
    fn : callable
        ``fn(primaries: tuple of str, q: ndarray (4,), lengths: ndarray (4,)) -> bool``.
    verbose : bool
        Print the feedback (default ``True``).

    Returns
    -------
    Feedback

    Examples
    --------
    >>> always = lambda primaries, q, lengths: True
    >>> fb = check_primaries_4r(always, verbose=False)
    >>> fb.passed, fb.messages[-2]
    (False, '131 of 179 cases passed.')
    """
    title = "Exercise 3 (admissible primaries)"
    if (fb := _not_callable(title, fn, verbose)) is not None:
        return fb
    rng = np.random.default_rng(20240105)
    cases = []
    for k, (label, q, L) in enumerate(_4r_configurations()):
        for prim in itertools.combinations(FOURR_JOINTS, 4):
            if k == 4:
                prim = tuple(rng.permutation(prim))
            cases.append((label, prim, q, L))
    q, L = np.array([0.3, 0.5, -0.4, 0.7]), np.array([1.0, 0.8, 0.6, 0.4])
    for prim in [("px", "py", "rz"), ("j1", "j1", "px", "py"), ("j1", "px", "py", "rz", "j2"),
                 ("j1", "j2", "px", "x9")]:
        cases.append(("a general pose", prim, q, L))
    rep = _Report(title, "is_admissible")

    def judge_for(prim, q, L):
        want, why = _ref_admissible(prim, q, L)

        def judge(got):
            if not isinstance(got, (bool, np.bool_)):
                return (f"returned {_fmt(got)} ({type(got).__name__}); return True or False "
                        "(e.g. bool(...)).")
            if bool(got) == want:
                return None
            hint = ("Decide with a tolerance (numpy.linalg.matrix_rank or the condition "
                    "number), not det == 0: rounding hides exact singularities."
                    if not want and "singular" in why else
                    "Check the count, repeats and names before building N_s." if not want
                    else "Use the columns of the secondaries (the joints NOT in primaries).")
            return f"expected {want}, got {bool(got)}: {why}. {hint}"

        return judge

    for label, prim, q, L in cases:
        case = f"is_admissible({prim}, q={_fmt(np.round(q, 4))}) at {label}"
        if not rep.run(case, fn, (tuple(prim), q.copy(), L.copy()), judge_for(prim, q, L)):
            break
    return rep.feedback(verbose, "Reminder: Eq. (7) needs N_s to be square and invertible "
                                 "to solve the secondary rates.")


# -- exercise 4: the output-transition quartic (Sec. 5) --------------------------------
def _ref_quartic(q0, v0, a0, v1, a1, T) -> np.ndarray:
    """Coefficients c0..c4 from the five boundary conditions, by a linear solve."""
    A = np.array([[1.0, 0, 0, 0, 0],
                  [0, 1.0, 0, 0, 0],
                  [0, 0, 2.0, 0, 0],
                  [0, 1.0, 2 * T, 3 * T**2, 4 * T**3],
                  [0, 0, 2.0, 6 * T, 12 * T**2]])
    return np.linalg.solve(A, np.array([q0, v0, a0, v1, a1], dtype=float))


def check_output_quartic(fn, *, verbose: bool = True) -> Feedback:
    """Check ``fn(q0, v0, a0, v1, a1, T)``: coefficients of the output quartic.

    ``q(tau) = c0 + c1 tau + c2 tau^2 + c3 tau^3 + c4 tau^4`` on ``0 <= tau <= T``
    must start at position ``q0``, rate ``v0`` and acceleration ``a0`` and end
    with rate ``v1`` and acceleration ``a1``; its end position is free. The
    student's coefficients are tested against those five conditions and against
    an independent linear solve. Cases: a textbook case, all zeros, the paper's
    short ``T = 0.033 s``, a very short ``T = 1 ms``, a long ``T``, negative values
    and seeded random ones.

    Parameters
    ----------
    fn : callable
        ``fn(q0, v0, a0, v1, a1, T) -> ndarray (5,)``, ascending powers
        (``c0`` first); floats in m, m/s, m/s^2, s.
    verbose : bool
        Print the feedback (default ``True``).

    Returns
    -------
    Feedback

    Examples
    --------
    >>> def output_quartic(q0, v0, a0, v1, a1, T):
    ...     dv, da = v1 - v0 - a0 * T, a1 - a0
    ...     return np.array([q0, v0, a0 / 2, (3 * dv - T * da) / (3 * T**2),
    ...                      (T * da - 2 * dv) / (4 * T**3)])
    >>> check_output_quartic(output_quartic, verbose=False).passed
    True
    >>> descending = lambda *args: output_quartic(*args)[::-1]
    >>> fb = check_output_quartic(descending, verbose=False)
    >>> fb.passed, "ascending" in fb.messages[0]
    (False, True)
    """
    title = "Exercise 4 (output-transition quartic)"
    if (fb := _not_callable(title, fn, verbose)) is not None:
        return fb
    rng = np.random.default_rng(20240106)
    cases = [(0.0, 0.0, 0.0, 1.0, 0.0, 1.0), (0.0, 0.0, 0.0, 0.0, 0.0, 0.5),
             (0.8, 0.0, 0.0, 0.9, -2.0, 0.033), (0.8, 0.1, 3.0, 1.2, -5.0, 0.2),
             (1.0, -0.5, 2.0, 0.4, 0.0, 2.5), (0.8, 0.3, -1.0, 0.35, 0.5, 1e-3),
             (0.5, 1.0, 0.0, 1.0, 0.0, 10.0)]
    cases += [tuple(float(x) for x in rng.uniform(-2, 2, 5)) + (float(rng.uniform(0.05, 2)),)
              for _ in range(2)]
    rep = _Report(title, "output_quartic")

    def judge_for(args):
        q0, v0, a0, v1, a1, T = args
        ref = _ref_quartic(*args)

        def judge(got):
            g = _as_float_array(got, (5,), "shape (5,): c0, c1, c2, c3, c4")
            want = {"q(0)": q0, "q'(0)": v0, "q''(0)": a0, "q'(T)": v1, "q''(T)": a1}
            s0, sT = Polynomial(g).state(0.0), Polynomial(g).state(T)
            have = {"q(0)": s0[0], "q'(0)": s0[1], "q''(0)": s0[2], "q'(T)": sT[1],
                    "q''(T)": sT[2]}
            scale = max(1.0, *(abs(v) for v in want.values()))
            bad = [k for k in want if abs(have[k] - want[k]) > 1e-7 * scale]
            if not bad and _close(g, ref, 1e-7):
                return None
            msg = f"expected {_fmt(ref)}, got {_fmt(g)}."
            if _close(g[::-1], ref, 1e-7):
                return msg + (" These are in descending order (numpy.polyval's order); "
                              "return ascending powers, c0 first.")
            if bad:
                msg += " Not met: " + ", ".join(
                    f"{k} = {have[k]:.6g} (should be {want[k]:.6g})" for k in bad) + "."
            if "q''(0)" in bad and abs(g[2] - a0) < 1e-9 * scale and a0 != 0:
                return msg + " q''(0) = 2 c2, so c2 = a0 / 2."
            if bad and all(k.endswith("(T)") for k in bad):
                return msg + (" The start is right; solve the two end conditions for c3 "
                              "and c4 (a 2x2 linear system) with this T.")
            return msg + " Hint: write q'(tau) and q''(tau), then impose the five conditions."

        return judge

    for args in cases:
        label = "output_quartic(" + ", ".join(f"{x:.6g}" for x in args) + ")"
        if not rep.run(label, fn, args, judge_for(args)):
            break
    return rep.feedback(verbose, "Reminder: the output transition fixes q, q', q'' at the "
                                 "start and only q', q'' at the end (Sec. 5).")


# -- exercise 5: shortest input transition for an acceleration limit (Sec. 5) ----------
def _ref_quintic(q0, v0, a0, q1, T) -> np.ndarray:
    """Coefficients c0..c5 from (q0, v0, a0) to (q1, 0, 0) over T, by a linear solve."""
    A = np.array([[T**3, T**4, T**5], [3 * T**2, 4 * T**3, 5 * T**4],
                  [6 * T, 12 * T**2, 20 * T**3]])
    b = np.array([q1 - q0 - v0 * T - a0 * T**2 / 2, -v0 - a0 * T, -a0])
    return np.concatenate([[q0, v0, a0 / 2], np.linalg.solve(A, b)])


def _ref_peak_acceleration(q0, v0, a0, q1, T) -> float:
    """Exact max |q''| on [0, T]: q'' is a cubic, so check the ends and its extrema."""
    c = _ref_quintic(q0, v0, a0, q1, T)
    acc = np.polynomial.Polynomial([2 * c[2], 6 * c[3], 12 * c[4], 20 * c[5]])
    taus = [0.0, T] + [r.real for r in acc.deriv().roots()
                       if abs(r.imag) < 1e-9 * max(1.0, abs(r)) and 0 < r.real < T]
    return float(max(abs(acc(t)) for t in taus))


@functools.cache
def _ref_shortest_t_in(q0, v0, a0, q_lim, a_max) -> float:
    """Brute force: scan t_in on a log grid, then bisect the first feasible bracket."""
    if abs(a0) >= a_max:  # q''(0) = a0 whatever t_in is
        return math.inf

    def ok(T):
        return _ref_peak_acceleration(q0, v0, a0, q_lim, T) <= a_max

    grid = np.geomspace(1e-5, 1e4, 1801)
    first = next((i for i, T in enumerate(grid) if ok(T)), None)
    if first is None:
        return math.inf
    if first == 0:
        return float(grid[0])
    lo, hi = float(grid[first - 1]), float(grid[first])
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


_T_IN_CASES = (  # (q0, v0, a0, q_lim, a_max) and what each case tests
    ((1.0, 0.0, 0.0, 0.8, 10.0), "rest to rest (closed form exists)"),
    ((0.85, -1.2, 0.0, 0.8, 60.0), "approaching the limit"),
    ((0.82, -0.9, 3.0, 0.8, 40.0), "non-zero start acceleration"),
    ((0.7, -0.5, 0.0, 0.8, 25.0), "inside the limit, moving the wrong way"),
    ((0.81, -0.9, 0.0, 0.8, 5000.0), "a very high limit: a short transition"),
    ((0.9, -0.4, -4.0, 0.8, 4.5), "|a0| close to a_max"),
    ((0.9, -0.4, -12.0, 0.8, 10.0), "|a0| above a_max: no t_in works"),
)


def check_t_in(fn, *, verbose: bool = True) -> Feedback:
    """Check ``fn(q0, v0, a0, q_lim, a_max)``: the shortest feasible input transition.

    The input transition is the quintic of :func:`p3rlib.p3r.switching.quintic` from
    ``(q0, v0, a0)`` to ``(q_lim, 0, 0)`` over ``t_in`` seconds. The answer must be
    the shortest ``t_in`` for which ``|q''| <= a_max`` on the whole transition, or
    ``math.inf`` when none exists. Feasibility is checked by sampling that quintic
    densely (0.1 % slack); shortness against a brute-force search that uses an
    independent quintic and the exact peak of its cubic acceleration (0.1 %
    tolerance on ``t_in``).

    Parameters
    ----------
    fn : callable
        ``fn(q0, v0, a0, q_lim, a_max) -> float`` in s; inputs in m, m/s, m/s^2.
    verbose : bool
        Print the feedback (default ``True``).

    Returns
    -------
    Feedback

    Examples
    --------
    >>> rest_to_rest = lambda q0, v0, a0, q_lim, a_max: (
    ...     (10 / 3**0.5 * abs(q_lim - q0) / a_max) ** 0.5)
    >>> fb = check_t_in(rest_to_rest, verbose=False)
    >>> fb.passed
    False
    >>> fb.messages[-2]
    '1 of 7 cases passed.'
    """
    from ..p3r.switching import quintic  # the library's own polynomial, for sampling

    title = "Exercise 5 (shortest t_in for an acceleration limit)"
    if (fb := _not_callable(title, fn, verbose)) is not None:
        return fb
    rep = _Report(title, "shortest_t_in")

    def sampled_peak(args, T):
        q0, v0, a0, q_lim, _ = args
        p = quintic(0.0, T, (q0, v0, a0), (q_lim, 0.0, 0.0))
        return float(np.abs(p.evaluate(np.linspace(0.0, T, 4001))[2]).max())

    def judge_for(args):
        q0, v0, a0, q_lim, a_max = args
        ref = _ref_shortest_t_in(*args)

        def judge(got):
            try:
                T = float(got)
            except (TypeError, ValueError):
                return f"returned {_fmt(got)}; return a number of seconds (a float)."
            if math.isinf(ref):
                if math.isinf(T) and T > 0:
                    return None
                return (f"expected math.inf, got {T:.6g}: q''(0) = a0 = {a0:g} already "
                        f"exceeds a_max = {a_max:g}, and no t_in changes the start.")
            if math.isnan(T) or T <= 0 or math.isinf(T):
                return (f"expected {ref:.6g} s, got {T}. A transition that satisfies the "
                        "limit exists here.")
            peak = sampled_peak(args, T)
            if peak > a_max * (1 + 1e-3):
                return (f"expected {ref:.6g} s, got {T:.6g} s, where the peak |q''| is "
                        f"{peak:.6g} > a_max = {a_max:g}: too short. Check the whole "
                        "interval, not only its ends: q'' is a cubic in tau.")
            if T > ref * (1 + 1e-3):
                return (f"expected {ref:.6g} s, got {T:.6g} s: feasible (peak {peak:.6g}) "
                        "but not the shortest. Refine your search (bisection) closer to "
                        "the limit" + ("; and does your answer use v0 and a0?" if v0 or a0
                                       else "."))
            return None

        return judge

    for args, what in _T_IN_CASES:
        label = "shortest_t_in(" + ", ".join(f"{x:g}" for x in args) + f") [{what}]"
        if not rep.run(label, fn, args, judge_for(args)):
            break
    return rep.feedback(verbose, "Reminder: sample q'' of the quintic over [0, t_in] for each "
                                 "candidate t_in, and search t_in (scan, then bisect).")
