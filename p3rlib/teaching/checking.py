"""The one checking skeleton behind every check of :mod:`p3rlib.teaching.exercises`.

A :class:`Check` is a declaration: a title, the name of the student's function,
a generator of :class:`Case` objects (a label, the arguments, a judge) and a
closing piece of advice. :meth:`Check.run` calls the student's function on
copies of each case's arguments and hands what comes back to the case's judge,
which returns ``None`` (right) or the text of what is wrong. Whatever the
student's function does, the result is a :class:`Feedback`: a check never
raises because of the student's code. That covers a ``NotImplementedError``
stub, any other exception (``SystemExit`` from ``sys.exit()`` and other
``BaseException`` subclasses included), a wrong type or shape, NaN or inf,
numbers too large or too small for the reference, values whose ``__array__``,
``__float__``, ``__len__``, ``__repr__`` or ``__eq__`` raise, arguments
mutated in place (the function gets copies) and code that never finishes.

Time limit
    Each case (the student's call and the judging of what it returned) gets
    ``timeout`` seconds, enforced with ``signal.setitimer(ITIMER_REAL)``: when
    the time is up, an exception is raised inside the student's code, the
    check says so and runs no further case. That needs the main thread (where
    a notebook kernel runs its cells) and a POSIX system; elsewhere the check
    runs without a limit and its feedback carries a note saying so. The timer
    keeps firing every 50 ms until the case ends, so a bare ``except:`` in a
    student's loop does not swallow it for good. Code stuck inside one long C
    call (a giant integer power, a huge allocation) is stopped only when that
    call returns.
Ctrl-C
    A real Ctrl-C (SIGINT, a notebook's "interrupt kernel") still interrupts
    the check: while it runs, a SIGINT handler notes the interrupt and raises
    ``KeyboardInterrupt``, which the check lets through, even if the
    student's code swallowed it. A ``KeyboardInterrupt`` that the student's
    code raises itself, without a signal, is feedback like any other
    exception. (Outside the main thread no signal can reach the student's
    code, so every ``KeyboardInterrupt`` there is feedback.)
Length
    At most :data:`MAX_DETAILS` failing cases are described, each message is
    cut to :data:`MAX_MESSAGE_CHARS` characters and all messages together to
    about :data:`MAX_FEEDBACK_CHARS`; student values are shown with bounded
    ``reprlib`` representations, and a ``__repr__`` or ``__str__`` that raises
    is shown as such.

The helpers :func:`fmt`, :func:`near`, :func:`float_array` and
:func:`array_judge` are the pieces the judges share. Only :class:`Feedback` is
public, through :mod:`p3rlib.teaching.exercises`.
"""

from __future__ import annotations

import copy
import math
import re
import reprlib
import signal
import threading
import traceback
import types
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Feedback"]

#: At most this many failing cases are described in full; the rest are counted.
MAX_DETAILS = 4

#: Each message of a check's :class:`Feedback` is cut to this many characters.
MAX_MESSAGE_CHARS = 1000

#: All messages of a check's :class:`Feedback` together stay about this short.
MAX_FEEDBACK_CHARS = 4000

#: Default time limit of one case (the student's call plus judging its result), s.
DEFAULT_TIMEOUT = 5.0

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
timeout : float or None
    Time limit of each case in seconds (default 5): the student's call and the
    judging of what it returned. A case that runs longer is stopped, the
    feedback says so and the check stops there. ``None`` means no limit. The
    limit needs the main thread of a POSIX system (as in a notebook kernel);
    elsewhere the check runs without one and its feedback notes that.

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


# -- what a check never catches, and bounded text --------------------------------------
class _TimeLimit(BaseException):
    """Raised by SIGALRM inside the student's code when a case runs over its time limit.

    A ``BaseException``, so that a student's ``except Exception:`` does not catch it.
    """


class _UserInterrupt(KeyboardInterrupt):
    """A real Ctrl-C (SIGINT) during a check: it goes through to the user."""


#: What the guards around student code let through instead of turning it into feedback.
_CONTROL = (_TimeLimit, _UserInterrupt)

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 100
_REPR.maxlong = 60
_REPR.maxlevel = 3
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 8


def _cut(text: str, limit: int) -> str:
    """``text`` cut to at most ``limit`` characters, saying how much was left out.

    Examples
    --------
    >>> _cut("abc", 10), _cut("x" * 100, 40)
    ('abc', 'xxxxxxx... [cut: 100 characters in all]')
    """
    if len(text) <= limit:
        return text
    mark = f"... [cut: {len(text)} characters in all]"
    return text[:max(limit - len(mark), 0)] + mark


def _type_name(x) -> str:
    """The name of ``x``'s type, or ``"object"`` if even that misbehaves.

    Examples
    --------
    >>> _type_name(1.5), _type_name(None)
    ('float', 'NoneType')
    """
    try:
        name = type(x).__name__
    except Exception:  # noqa: BLE001 - a metaclass can make anything raise
        return "object"
    return name if type(name) is str else "object"


def _safe_str(x, limit: int = 300) -> str:
    """``str(x)`` of a student's object (usually an exception), bounded and never raising.

    Examples
    --------
    >>> _safe_str(ValueError("oops")), len(_safe_str("x" * 10**6)) <= 300
    ('oops', True)
    >>> class Rude(Exception):
    ...     def __str__(self):
    ...         raise RuntimeError
    >>> _safe_str(Rude())
    '<str() of the Rude raised RuntimeError>'
    """
    try:
        text = str(x)
        text = text if type(text) is str else "?"
    except _CONTROL:
        raise
    except BaseException as e:  # noqa: BLE001 - a student's __str__ may raise anything
        text = f"<str() of the {_type_name(x)} raised {_type_name(e)}>"
    return _cut(text, limit)


# -- what a judge uses ----------------------------------------------------------------
class WrongReturn(ValueError):
    """What the student's function returned cannot be judged; the text starts with "returned"."""


def _fmt(x) -> str:
    if isinstance(x, np.ndarray):
        return np.array2string(x, precision=5, suppress_small=True, separator=", ",
                               max_line_width=90, threshold=60, edgeitems=3)
    if isinstance(x, float):
        return f"{x:.6g}"
    if (isinstance(x, (tuple, list)) and len(x) <= 8
            and all(isinstance(v, (int, float, str)) for v in x)):
        return "(" + ", ".join(fmt(v) if isinstance(v, float) else _REPR.repr(v)
                               for v in x) + ")"
    text = _REPR.repr(x)
    return text if len(text) <= 120 else text[:117] + "..."


def fmt(x) -> str:
    """Short text for a number, array or other value; bounded, and it never raises.

    Long strings, big containers and huge arrays are abbreviated; a value whose
    ``__repr__`` raises is described by its type.

    Examples
    --------
    >>> fmt(np.array([1.0, 0.5])), fmt(1 / 3), fmt(("j1", 0.25))
    ('[1. , 0.5]', '0.333333', "('j1', 0.25)")
    >>> len(fmt("x" * 10**7)) < 130, len(fmt(np.ones(10**6))) < 130
    (True, True)
    >>> class Rude:
    ...     def __repr__(self):
    ...         raise SystemExit
    >>> fmt(Rude())
    '<Rude object whose repr() raised SystemExit>'
    """
    try:
        text = _fmt(x)
        text = text if type(text) is str else "?"
    except _CONTROL:
        raise
    except BaseException as e:  # noqa: BLE001 - a student's __repr__ may raise anything
        text = f"<{_type_name(x)} object whose repr() raised {_type_name(e)}>"
    return _cut(text, 600)


def near(got: np.ndarray, ref: np.ndarray, rtol: float = 1e-9) -> bool:
    """``got`` is finite and equals ``ref`` to ``rtol``, relative to ``max(1, |ref|)``.

    NaN or inf anywhere in ``got`` is never near anything.

    Examples
    --------
    >>> near(np.array([1.0, 2.0 + 1e-12]), np.array([1.0, 2.0])), near(np.ones(2), np.zeros(2))
    (True, False)
    >>> near(np.array([np.nan, 2.0]), np.array([1.0, 2.0]))
    False
    """
    got = np.asarray(got, dtype=float)
    if got.shape != np.shape(ref) or not np.all(np.isfinite(got)):
        return False
    scale = max(1.0, float(np.abs(ref).max(initial=0.0)))
    with np.errstate(all="ignore"):
        return bool(np.allclose(got, ref, rtol=rtol, atol=rtol * scale))


def float_array(value, shape: tuple[int, ...], what: str, nonfinite: str = "") -> np.ndarray:
    """``value`` as a finite float array of ``shape``, or :class:`WrongReturn` saying why not.

    ``what`` describes the expected value; ``nonfinite`` is added to the
    message when the array holds nan or inf. Strings, complex numbers and
    ragged lists are not numeric arrays, even when numpy could convert them.

    Examples
    --------
    >>> float_array([1, 2], (2,), "two numbers")
    array([1., 2.])
    >>> try:
    ...     float_array(np.ones(3), (2,), "two numbers")
    ... except WrongReturn as e:
    ...     print(e)
    returned shape (3,), expected (2,) (two numbers).
    >>> try:
    ...     float_array(["1", "2"], (2,), "two numbers")
    ... except WrongReturn as e:
    ...     print(e)
    returned ('1', '2'), which is not a real numeric array (two numbers expected)
    """
    if value is None:
        raise WrongReturn(f"returned None; did you forget `return`? ({what} expected)")
    try:
        raw = np.asarray(value)
        if raw.dtype.kind not in "biufO" or (
                raw.dtype.kind == "O" and any(isinstance(v, (str, bytes, complex))
                                              for v in raw.flat)):
            raise TypeError
        arr = raw.astype(float)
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
    ``hint(got, ref)`` (left out if the hint itself fails on a strange answer).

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
        if accept(g, ref) is True:
            return None
        try:
            with np.errstate(all="ignore"):
                advice = str(hint(g, ref))
        except Exception:  # noqa: BLE001 - e.g. overflow of a huge answer inside a hint
            advice = "Compare it with the expected value."
        if ref.ndim > 1:
            return f"expected\n{fmt(ref)}\ngot\n{fmt(g)}\n{advice}"
        return f"expected {fmt(ref)}, got {fmt(g)}. {advice}"

    return judge


# -- calling student code safely ----------------------------------------------------------
#: What :func:`_attempt` returns for a function that is still the stub.
_STUB = object()


def _describe_exception(e: BaseException) -> str:
    """"raised Name: message (line n: code)", bounded, for an exception of the student's code."""
    where = ""
    try:
        # the innermost frame, if it is not the checker's own call (the first); only it
        # is looked up, so that endless recursion (1,000 frames) costs no more than one.
        # Only real traceback objects are followed (their chain cannot loop), so an
        # exception class that doctors __traceback__ gets no line, never a hang.
        tb, last, depth = e.__traceback__, None, 0
        while isinstance(tb, types.TracebackType):
            tb, last, depth = tb.tb_next, tb, depth + 1
        if depth > 1:
            f = traceback.extract_tb(last, limit=1)[0]
            code = f": {_cut(f.line.strip(), 160)}" if f.line else ""
            where = f" (line {f.lineno}{code})"
    except Exception:  # noqa: BLE001 - a doctored traceback must not matter
        where = ""
    message = _safe_str(e)
    text = f"raised {_type_name(e)}" + (f": {message}" if message else "") + where
    if isinstance(e, SystemExit):
        text += (". sys.exit() and exit() stop the whole program; return the answer "
                 "instead.")
    elif isinstance(e, KeyboardInterrupt):
        text += ". Raise an ordinary exception (or return the answer) instead."
    return text


def _attempt(fn, case: Case, phase: list[str]):
    """Call ``fn`` on copies of the case's arguments and judge the result.

    Returns ``None`` (right), the text of what is wrong, or :data:`_STUB`;
    ``phase[0]`` says whether the call or the judging was under way (for a
    time-out). Every exception of the student's code becomes text; only
    :data:`_CONTROL` goes through. numpy's error state is restored afterwards.
    """
    phase[0] = "call"
    saved = np.geterr()  # the student's np.seterr(...) must not change how the check computes
    try:
        try:
            got = fn(*copy.deepcopy(case.args))
        except NotImplementedError:
            return _STUB
        except _CONTROL:
            raise
        except BaseException as e:  # noqa: BLE001 - every student mistake becomes feedback
            return "your function " + _describe_exception(e)
        phase[0] = "judge"
        return _verdict(case.judge, got)
    finally:
        np.seterr(**saved)


def _verdict(judge: Callable[[Any], str | None], got) -> str | None:
    """``judge(got)``, with whatever ``got`` makes the judge raise turned into a failure text."""
    try:
        with np.errstate(all="ignore"):
            verdict = judge(got)
        return None if verdict is None else str(verdict)
    except WrongReturn as e:
        return f"your function {e}"
    except _CONTROL:
        raise
    except BaseException as e:  # noqa: BLE001 - e.g. float() of a huge int, a failing __float__
        return (f"your function returned {fmt(got)}, which this check cannot use "
                f"({_type_name(e)}: {_safe_str(e)}).")


class _Limiter:
    """The time limit and the Ctrl-C handling of one run of a check (a context manager).

    In the main thread it installs a SIGINT handler that marks a real Ctrl-C
    and raises :class:`_UserInterrupt`, and, when ``timeout`` is a number and
    ``signal.setitimer`` is free, a SIGALRM handler that raises
    :class:`_TimeLimit` in whatever runs while a case is armed; both handlers
    are restored on exit. Otherwise ``note`` says why there is no time limit.
    Neither handler raises inside the limiter's own bookkeeping (the frames of
    :meth:`run`, :meth:`_disarm` and :meth:`__exit__`), so a late signal cannot
    escape the check; it is only recorded.
    """

    def __init__(self, timeout: float | None):
        self.timeout = timeout
        self.note = ""
        self.interrupted = False
        self._main = threading.current_thread() is threading.main_thread()
        self._saved: dict[int, Any] = {}
        self._limited = False
        self._armed = False
        self._fired = False

    def __enter__(self) -> _Limiter:
        if self._main:
            self._saved[signal.SIGINT] = signal.signal(signal.SIGINT, self._on_sigint)
        if self.timeout is None:
            pass
        elif not self._main:
            self.note = "the check is not running in the main thread"
        elif not hasattr(signal, "setitimer"):
            self.note = "this system has no signal.setitimer"
        elif signal.getitimer(signal.ITIMER_REAL) != (0.0, 0.0):
            self.note = "the interval timer (ITIMER_REAL) is already in use"
        else:
            self._saved[signal.SIGALRM] = signal.signal(signal.SIGALRM, self._on_alarm)
            self._limited = True
        return self

    def __exit__(self, *exc) -> None:
        if self._limited:
            self._disarm()
        for signum in sorted(self._saved, key=lambda s: s == signal.SIGINT):  # SIGINT last
            handler = self._saved[signum]
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)

    def _ours(self, frame) -> bool:
        """``frame`` runs the limiter's own bookkeeping, where no handler may raise."""
        return frame is not None and frame.f_code in _LIMITER_CODE

    def _on_sigint(self, signum, frame):
        if self._saved.get(signal.SIGINT) is signal.SIG_IGN:
            return
        self.interrupted = True
        if not self._ours(frame):
            raise _UserInterrupt

    def _on_alarm(self, signum, frame):
        if self._armed:
            self._fired = True
            if not self._ours(frame):
                raise _TimeLimit

    def _disarm(self) -> None:
        self._armed = False
        signal.setitimer(signal.ITIMER_REAL, 0.0)

    def run(self, thunk: Callable[[], Any]) -> tuple[bool, Any]:
        """``(True, thunk())``, or ``(False, None)`` when the time limit stopped it.

        Also ``(False, None)`` when the student's code swallowed every
        :class:`_TimeLimit` and returned after the limit.
        """
        if not self._limited:
            return True, thunk()
        self._fired = False
        self._armed = True
        # fire again every 50 ms, in case a bare `except:` swallowed the first one
        signal.setitimer(signal.ITIMER_REAL, self.timeout, 0.05)
        try:
            result = thunk()
        except _TimeLimit:
            result = None
        finally:
            self._disarm()
        return (False, None) if self._fired else (True, result)


#: The code of the limiter's bookkeeping (see :meth:`_Limiter._ours`).
_LIMITER_CODE = frozenset(f.__code__ for f in (_Limiter.run, _Limiter._disarm,
                                                _Limiter.__exit__))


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

    def run(self, fn, verbose: bool = True, timeout: float | None = DEFAULT_TIMEOUT) -> Feedback:
        """Run every case on ``fn``, print the :class:`Feedback` if ``verbose``, return it.

        ``timeout`` is the time limit of each case in seconds (``None``: no
        limit); the module docstring says how it is enforced, and how a real
        Ctrl-C still interrupts the check.

        Examples
        --------
        >>> check = Check("Exercise 0", "f", lambda: [Case("f()", (), lambda got: None)])
        >>> fb = check.run(42, verbose=False)
        >>> fb.passed, fb.messages[0].split(". ")[0]
        (False, 'expected a function, got 42')
        >>> import time
        >>> fb = check.run(lambda: time.sleep(2), verbose=False, timeout=0.2)
        >>> fb.passed, "time limit" in fb.messages[0]
        (False, True)
        """
        if timeout is not None:
            timeout = float(timeout)
            if not timeout > 0:
                raise ValueError(f"timeout must be a positive number of seconds or None, "
                                 f"not {timeout!r}")
            if math.isinf(timeout):
                timeout = None
        try:
            with _Limiter(timeout) as limiter:
                fb = self._feedback(fn, limiter)
            if limiter.interrupted:  # a Ctrl-C noted while the limiter was closing
                raise _UserInterrupt
        except _UserInterrupt as e:  # a real Ctrl-C: let it through, as a plain one
            raise KeyboardInterrupt("interrupted during the check").with_traceback(
                e.__traceback__) from None
        if verbose:
            print(fb)
        return fb

    def _feedback(self, fn, limiter: _Limiter) -> Feedback:
        if not callable(fn):
            done, shown = limiter.run(lambda: fmt(fn))
            return Feedback(self.title, False, (
                f"expected a function, got {shown if done else 'a value'}. Pass the function "
                "itself, without calling it: check(my_function).",))
        n_pass, failures, stopped = 0, [], []
        for case in self.cases():
            phase = ["call"]
            done, problem = limiter.run(lambda case=case, phase=phase:
                                        _attempt(fn, case, phase))
            if limiter.interrupted:  # a Ctrl-C that the student's code swallowed
                raise _UserInterrupt
            if not done:
                who = ("your function" if phase[0] == "call"
                       else "reading what your function returned")
                failures.append(f"{case.label}: {who} did not finish within the time limit.")
                stopped.append(
                    f"Stopped: {who} ran longer than the time limit of {limiter.timeout:g} s "
                    "for one case (an endless loop? a search that never stops?), so the "
                    "remaining cases were not run. If it is only slow, pass a longer "
                    "timeout=... to the check.")
                break
            if problem is _STUB:
                return Feedback(self.title, False, (
                    f"{self.fn_name} is not implemented yet (it raises NotImplementedError).",
                    "Replace `raise NotImplementedError` with your code, then run this cell "
                    "again."))
            if problem is None:
                n_pass += 1
            else:
                failures.append(f"{case.label}: {problem}")
        tail = [*stopped]
        if limiter.note:
            tail.append(f"Note: no time limit on your function, because {limiter.note}; "
                        "a function that never returns will hang this check.")
        tail.append(f"{n_pass} of {n_pass + len(failures)} cases passed.")
        if failures and self.advice:
            tail.append(self.advice)
        tail = [_cut(m, MAX_MESSAGE_CHARS) for m in tail]
        budget = MAX_FEEDBACK_CHARS - sum(map(len, tail))
        details = []
        for text in failures[:MAX_DETAILS]:
            if budget < 200:
                break
            details.append(_cut(text, min(MAX_MESSAGE_CHARS, budget)))
            budget -= len(details[-1])
        if len(failures) > len(details):
            details.append(f"... and {len(failures) - len(details)} more failing cases.")
        return Feedback(self.title, not failures and n_pass > 0, (*details, *tail))


# -- grading -----------------------------------------------------------------------------------
def graded(fn, name: str, cases: Iterable[tuple[str, tuple, Any]],
           judge_of: Callable[[Any], Callable[[Any], str | None]],
           timeout: float | None = 2.0) -> float:
    """Run graded cases on ``fn``, print one feedback line each, return the points earned.

    This is what the hidden test cells of the nbgrader course call: each case is
    ``(label, args, want)``, ``judge_of(want)`` gives its judge, and a case earns
    1 point when its judge accepts what ``fn`` returned. The expected values come
    from the hidden cell itself; this function holds no answer. It runs under
    :meth:`Check.run`, so an exception, ``sys.exit()``, a strange value or a
    function that never returns is a failed case with a line of feedback, never
    a crash (after a time-out the remaining cases are not run and earn nothing).
    nbgrader takes the value a test cell ends with as its points.

    Examples
    --------
    >>> def judge_of(want):
    ...     return lambda got: None if got == want else f"expected {want}, got {got}"
    >>> graded(lambda x: 2 * x, "double", [("double(1)", (1,), 2), ("double(2)", (2,), 5)],
    ...        judge_of)
      - double(2): expected 5, got 4
      - 1 of 2 cases passed.
    double: 1 of 2 graded cases passed.
    1.0
    """
    cases = list(cases)
    passed = []

    def declared():
        for label, args, want in cases:
            judge = judge_of(want)

            def record(got, judge=judge, label=label):
                verdict = judge(got)
                if verdict is None:
                    passed.append(label)
                return verdict

            yield Case(label, args, record)

    fb = Check(f"Graded cases of {name}", name, declared).run(fn, verbose=False,
                                                              timeout=timeout)
    for message in fb.messages:
        print("  -", message)
    print(f"{name}: {len(passed)} of {len(cases)} graded cases passed.")
    return float(len(passed))
