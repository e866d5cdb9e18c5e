"""The one checking skeleton behind every check of :mod:`p3rlib.teaching.exercises`.

A :class:`Check` is a declaration: a title, the name of the student's function,
a generator of :class:`Case` objects (a label, the arguments, a judge) and a
closing piece of advice. :meth:`Check.run` calls the student's function on
copies of each case's arguments and hands what comes back to the case's judge,
which returns ``None`` (right) or the text of what is wrong. Whatever the
student's function does (a ``NotImplementedError`` stub, another exception, a
wrong type or shape, NaN), the result is a :class:`Feedback`: a check never
raises because of the student's code.

The helpers :func:`fmt`, :func:`near`, :func:`float_array` and
:func:`array_judge` are the pieces the judges share. Only :class:`Feedback` is
public, through :mod:`p3rlib.teaching.exercises`.
"""

from __future__ import annotations

import copy
import re
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Feedback"]

#: At most this many failing cases are described in full; the rest are counted.
MAX_DETAILS = 4

_PASS, _FAIL = "\N{CHECK MARK}", "\N{BALLOT X}"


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


# -- what every check's docstring shares ---------------------------------------------------
#: A line ``{shared}`` in a check's docstring stands for this (:func:`with_shared_doc`).
_SHARED_DOC = """verbose : bool
    Print the feedback (default ``True``).

Returns
-------
Feedback
    ``passed`` is ``True`` only when every case matches the reference."""


def with_shared_doc(check_function):
    """Decorator: replace the line ``{shared}`` of a check's docstring by what all checks share.

    That is the ``verbose`` parameter and the ``Returns`` section, at the
    indentation of the ``{shared}`` line.

    Examples
    --------
    >>> @with_shared_doc
    ... def check_nothing(fn, *, verbose=True):
    ...     '''Check nothing.
    ...
    ...     {shared}
    ...     '''
    >>> check_nothing.__doc__.split()[2:5]
    ['verbose', ':', 'bool']
    """
    if check_function.__doc__:  # None under python -OO
        check_function.__doc__ = re.sub(
            r"^( *)\{shared\}$",
            lambda m: "\n".join((m[1] + line).rstrip() for line in _SHARED_DOC.splitlines()),
            check_function.__doc__, count=1, flags=re.MULTILINE)
    return check_function


# -- what a judge uses ----------------------------------------------------------------
class WrongReturn(ValueError):
    """What the student's function returned cannot be judged; the text starts with "returned"."""


def fmt(x) -> str:
    """Short text for a number, array or other value.

    Examples
    --------
    >>> fmt(np.array([1.0, 0.5])), fmt(1 / 3), fmt(("j1", 0.25))
    ('[1. , 0.5]', '0.333333', "('j1', 0.25)")
    """
    if isinstance(x, np.ndarray):
        return np.array2string(x, precision=5, suppress_small=True, separator=", ",
                               max_line_width=90)
    if isinstance(x, float):
        return f"{x:.6g}"
    if isinstance(x, (tuple, list)) and all(isinstance(v, (int, float, str)) for v in x):
        return "(" + ", ".join(fmt(v) if isinstance(v, float) else repr(v) for v in x) + ")"
    text = repr(x)
    return text if len(text) <= 120 else text[:117] + "..."


def near(got: np.ndarray, ref: np.ndarray, rtol: float = 1e-9) -> bool:
    """``got`` equals ``ref`` to ``rtol``, relative to ``max(1, |ref|)``.

    Examples
    --------
    >>> near(np.array([1.0, 2.0 + 1e-12]), np.array([1.0, 2.0])), near(np.ones(2), np.zeros(2))
    (True, False)
    """
    scale = max(1.0, float(np.abs(ref).max(initial=0.0)))
    return bool(np.allclose(got, ref, rtol=rtol, atol=rtol * scale))


def float_array(value, shape: tuple[int, ...], what: str, nonfinite: str = "") -> np.ndarray:
    """``value`` as a finite float array of ``shape``, or :class:`WrongReturn` saying why not.

    ``what`` describes the expected value; ``nonfinite`` is added to the
    message when the array holds nan or inf.

    Examples
    --------
    >>> float_array([1, 2], (2,), "two numbers")
    array([1., 2.])
    >>> try:
    ...     float_array(np.ones(3), (2,), "two numbers")
    ... except WrongReturn as e:
    ...     print(e)
    returned shape (3,), expected (2,) (two numbers).
    """
    if value is None:
        raise WrongReturn(f"returned None; did you forget `return`? ({what} expected)")
    try:
        if np.iscomplexobj(value):
            raise TypeError
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise WrongReturn(f"returned {fmt(value)}, which is not a real numeric array "
                          f"({what} expected)") from None
    if arr.shape != shape:
        extra = ""
        if arr.shape == shape[::-1] and len(shape) == 2:
            extra = " It looks transposed: rows should be twist components, columns joints."
        raise WrongReturn(f"returned shape {arr.shape}, expected {shape} ({what}).{extra}")
    if not np.all(np.isfinite(arr)):
        raise WrongReturn(f"returned non-finite values {fmt(arr)} (nan or inf)"
                          + (f". {nonfinite}" if nonfinite else ""))
    return arr


def array_judge(ref: np.ndarray, what: str, hint: Callable[[np.ndarray, np.ndarray], str], *,
                accept: Callable[[np.ndarray, np.ndarray], bool] = near,
                nonfinite: str = "") -> Callable[[Any], str | None]:
    """A judge for an array answer: finite, of the shape of ``ref``, and :func:`near` it.

    ``accept(got, ref)`` replaces the :func:`near` test; ``what`` and ``nonfinite``
    are passed to :func:`float_array`. A wrong answer gets both arrays and
    ``hint(got, ref)``.

    Examples
    --------
    >>> judge = array_judge(np.array([1.0, 2.0]), "two numbers", lambda g, r: "Swapped?")
    >>> judge([1.0, 2.0]) is None
    True
    >>> judge([2.0, 1.0])
    'expected [1., 2.], got [2., 1.]. Swapped?'
    """
    def judge(got) -> str | None:
        g = float_array(got, ref.shape, what, nonfinite)
        if accept(g, ref):
            return None
        if ref.ndim > 1:
            return f"expected\n{fmt(ref)}\ngot\n{fmt(g)}\n{hint(g, ref)}"
        return f"expected {fmt(ref)}, got {fmt(g)}. {hint(g, ref)}"

    return judge


# -- calling student code safely ----------------------------------------------------------
class _Stub(Exception):
    """The student's function is still the stub."""


class _StudentError(Exception):
    """The student's function raised; ``args[0]`` describes where."""


def _call(fn, args: tuple):
    """Call ``fn`` on copies of ``args``; turn any exception into ``_StudentError``."""
    try:
        return fn(*copy.deepcopy(args))
    except NotImplementedError:
        raise _Stub from None
    except Exception as e:  # noqa: BLE001 - every student mistake becomes feedback
        frames = traceback.extract_tb(e.__traceback__)[1:]
        where = ""
        if frames:
            f = frames[-1]
            where = f" (line {f.lineno}" + (f": {f.line.strip()}" if f.line else "") + ")"
        raise _StudentError(f"raised {type(e).__name__}: {e}{where}") from None


def _verdict(judge: Callable[[Any], str | None], got) -> str | None:
    """``judge(got)``, with whatever ``got`` makes the judge raise turned into a failure text."""
    try:
        return judge(got)
    except WrongReturn as e:
        return f"your function {e}"
    except Exception as e:  # noqa: BLE001 - e.g. float() of a huge int, a failing __float__
        return (f"your function returned {fmt(got)}, which this check cannot use "
                f"({type(e).__name__}: {e}).")


# -- the declarations ------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """One input of a check: how to show it, what to pass, how to judge the answer.

    Attributes
    ----------
    label : str
        The call as the student reads it in the feedback, e.g. ``"f(2)"``.
    args : tuple
        Positional arguments; the student's function gets deep copies.
    judge : callable
        ``judge(returned) -> None`` when right, else the text of what is wrong;
        it may raise :class:`WrongReturn` (or anything else) for an unusable value.

    Examples
    --------
    >>> case = Case("double(2)", (2,), lambda got: None if got == 4 else f"expected 4, got {got}.")
    >>> case.judge(5)
    'expected 4, got 5.'
    """

    label: str
    args: tuple
    judge: Callable[[Any], str | None]


@dataclass(frozen=True)
class Check:
    """One exercise check, declared: title, student function, cases, closing advice.

    Attributes
    ----------
    title : str
        Which exercise, e.g. ``"Exercise 1a (planar screw)"``.
    fn_name : str
        The student's function as the notebook names it (for the stub message).
    cases : callable
        ``cases()`` yields the :class:`Case` objects, lazily: after a stub the
        remaining references are never computed.
    advice : str
        Added after the summary when a case fails.

    Examples
    --------
    >>> import functools
    >>> def judge_square(got, *, x):
    ...     return None if got == x * x else f"expected {x * x}, got {got}."
    >>> def cases():
    ...     for x in (2, 3):
    ...         yield Case(f"square({x})", (x,), functools.partial(judge_square, x=x))
    >>> square = Check("Exercise 0 (square)", "square", cases, "Reminder: square(x) = x * x.")
    >>> square.run(lambda x: x * x, verbose=False).passed
    True
    >>> fb = square.run(lambda x: x + x)
    ✗ Exercise 0 (square): not passed yet
      - square(3): expected 9, got 6.
      - 1 of 2 cases passed.
      - Reminder: square(x) = x * x.
    >>> def stub(x):
    ...     raise NotImplementedError
    >>> square.run(stub, verbose=False).messages[0]
    'square is not implemented yet (it raises NotImplementedError).'
    """

    title: str
    fn_name: str
    cases: Callable[[], Iterable[Case]]
    advice: str = ""

    def run(self, fn, verbose: bool = True) -> Feedback:
        """Run every case on ``fn``, print the :class:`Feedback` if ``verbose``, return it.

        Examples
        --------
        >>> check = Check("Exercise 0", "f", lambda: [Case("f()", (), lambda got: None)])
        >>> fb = check.run(42, verbose=False)
        >>> fb.passed, fb.messages[0].split(". ")[0]
        (False, 'expected a function, got 42')
        """
        fb = self._feedback(fn)
        if verbose:
            print(fb)
        return fb

    def _feedback(self, fn) -> Feedback:
        if not callable(fn):
            return Feedback(self.title, False, (
                f"expected a function, got {fmt(fn)}. Pass the function itself, without "
                "calling it: check(my_function).",))
        n_pass, failures = 0, []
        for case in self.cases():
            try:
                got = _call(fn, case.args)
            except _Stub:
                return Feedback(self.title, False, (
                    f"{self.fn_name} is not implemented yet (it raises NotImplementedError).",
                    "Replace `raise NotImplementedError` with your code, then run this cell "
                    "again."))
            except _StudentError as e:
                problem = f"your function {e.args[0]}"
            else:
                problem = _verdict(case.judge, got)
            if problem is None:
                n_pass += 1
            else:
                failures.append(f"{case.label}: {problem}")
        msgs = failures[:MAX_DETAILS]
        if len(failures) > MAX_DETAILS:
            msgs.append(f"... and {len(failures) - MAX_DETAILS} more failing cases.")
        msgs.append(f"{n_pass} of {n_pass + len(failures)} cases passed.")
        if failures and self.advice:
            msgs.append(self.advice)
        return Feedback(self.title, not failures and n_pass > 0, tuple(msgs))
