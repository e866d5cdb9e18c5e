"""One step of Eq. (8) as every engine takes it: the predictor, the closure, the branch guard.

Each time step of the switching method integrates Eq. (8) and then removes the
closure error with the error virtual chain (Sec. 4.1). The engines (the generic arm
loop, the P3R's float kernel, the two lock-step batches) differ in how they form and
solve ``N(q)``, not in these rules, which live here once:

* **the predictor.** The explicit step starts from the fourth-order Adams-Bashforth
  formula over the rates at samples ``k-3 .. k`` (:data:`ADAMS_WEIGHTS`), and from
  Euler's step while fewer than four of them lie after the last jump of the rates
  (:func:`adams_ready`; the policy layer says where the rates jump:
  :func:`p3rlib.arms.policy.history_breaks`, at an abrupt switch). An extrapolation
  through a jump throws the prediction far off the run's branch: at ``dt = 20 ms``
  the P3R's abrupt run closed onto a configuration with its joints wound by tens of
  turns. The closed positions do not depend on the predictor, to the closure
  tolerance; it only saves Newton steps.
* **the closure.** Newton steps of the error virtual chain until the largest error
  component is at most :data:`STEP_CLOSURE`\\ ``.tol``: the first ``chord`` steps with
  the factorization of ``N_s`` the rates were solved with, then full steps, at most
  ``max_iter`` of them, and an error up to ``accept`` still taken after the last.
* **the step check.** Every step must be one that the first-order model of Eq. (7)
  describes: the joints' motion over the step, ``q_k+1 - q_k``, may differ from
  ``dt qd_k`` by less than the largest component of ``dt qd_k`` itself
  (:func:`check_steps`, on the finished run). A larger difference means the closure
  did not follow the run but jumped to another branch of the mechanism, or the step
  is too coarse to tell: :class:`StepTooCoarse`. The closure error compares angles
  modulo a turn, so a revolute joint may first come out off by whole turns: that is
  the same configuration, and the check takes it back to the turn nearest its last
  value. The paper's runs at 1 ms differ by 4 % of a step's motion at the most, at
  20 ms by 43 %; at 50 ms their steps across a switch differ by more than the motion.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .closure import ClosureError

__all__ = ["ADAMS_WEIGHTS", "adams_weights", "adams_ready", "StepClosure", "STEP_CLOSURE",
           "StepTooCoarse", "check_steps"]

#: The fourth-order Adams-Bashforth weights, oldest rate first, to be multiplied by
#: ``dt / 24``: ``q_k+1 = q_k + dt (55 r_k - 59 r_k-1 + 37 r_k-2 - 9 r_k-3) / 24``.
ADAMS_WEIGHTS: tuple[float, ...] = (-9.0, 37.0, -59.0, 55.0)
#: Rates before sample ``k`` the Adams-Bashforth step needs.
HISTORY = len(ADAMS_WEIGHTS) - 1


def adams_weights(dt):
    """The weights times ``dt / 24``, rounded as every engine rounds them: ``(dt w) / 24``.

    ``dt`` a float gives a tuple of four floats; an array of time steps (one per run)
    gives an array of shape ``dt.shape + (4,)``.

    Examples
    --------
    >>> adams_weights(0.024)
    (-0.009, 0.037, -0.059, 0.055)
    >>> adams_weights(np.array([0.024, 0.048])).shape
    (2, 4)
    """
    if isinstance(dt, np.ndarray):
        return (dt[..., None] * np.array(ADAMS_WEIGHTS)) / 24.0
    return tuple((dt * w) / 24.0 for w in ADAMS_WEIGHTS)


def adams_ready(k, since):
    """Whether the step from sample ``k`` may use the Adams-Bashforth predictor.

    ``since``: the sample where the rates last jumped (0 at the start, then the sample
    of each abrupt switch). The rates at ``k-3 .. k`` must all lie at or after it.
    Works elementwise on arrays (one entry per run).

    Examples
    --------
    >>> adams_ready(3, 0), adams_ready(5, 3), adams_ready(6, 3)
    (True, False, True)
    >>> adams_ready(np.array([2, 9]), np.array([0, 5])).tolist()
    [False, True]
    """
    return k - since >= HISTORY


class StepClosure(NamedTuple):
    """The error virtual chain's settings for one time step (see the module docstring).

    Examples
    --------
    >>> STEP_CLOSURE.tol, STEP_CLOSURE.chord
    (1e-11, 8)
    """

    #: closure error at which the Newton iteration stops (m or rad)
    tol: float = 1e-11
    #: Newton steps at the most
    max_iter: int = 30
    #: closure error still taken after the last step
    accept: float = 1e-9
    #: chord steps (with the rates' factorization) before full Newton steps
    chord: int = 8


#: The settings every engine closes its steps with.
STEP_CLOSURE = StepClosure()


class StepTooCoarse(ClosureError):
    """A step that the first-order model of Eq. (7) does not describe: ``dt`` is too coarse.

    Examples
    --------
    >>> issubclass(StepTooCoarse, ValueError)
    True
    """


def _row_max(x: np.ndarray) -> np.ndarray:
    """``x.max(axis=1)`` of a tall, narrow array, four times as fast: the reduction runs
    along the long axis of the transposed copy (NaN propagates as in ``max``)."""
    return np.ascontiguousarray(x.T).max(axis=0)


def check_steps(t, q, qd, revolute, names) -> None:
    """Check every step of a finished run against the rates it was taken with (in place).

    Revolute joints off by whole turns from one sample to the next are put back on the
    turn nearest their last value (the same configurations; ``q`` is corrected in
    place). Then each step's motion ``q[k+1] - q[k]`` must differ from ``dt qd[k]`` by
    less than the largest component of ``dt qd[k]`` (and 1e-9).

    Parameters
    ----------
    t : numpy.ndarray, shape (n,)
        Sample times in s.
    q, qd : numpy.ndarray, shape (n, joints)
        Joint displacements and the rates the steps were taken with.
    revolute : array of int
        Columns of the revolute joints.
    names : sequence of str
        Every joint's name (for the message).

    Raises
    ------
    StepTooCoarse
        Naming the first step that fails, its joint and the time step.

    Examples
    --------
    >>> t = np.array([0.0, 0.1, 0.2])
    >>> qd = np.ones((3, 2))
    >>> q = np.array([[0.0, 0.0], [0.1, 0.1 + 2 * np.pi], [0.2, 0.2]])   # a turn: an alias
    >>> check_steps(t, q, qd, [1], ["a", "b"])
    >>> np.round(q[:, 1], 12).tolist()
    [0.0, 0.1, 0.2]
    >>> q[2, 0] = -0.1                    # moved back against its rate
    >>> try:
    ...     check_steps(t, q, qd, [1], ["a", "b"])
    ... except StepTooCoarse as e:
    ...     print(str(e)[:57])
    the step from t = 0.1000 s to 0.2000 s moved joint 'a' by
    """
    if len(t) < 2:
        return
    rev = np.asarray(revolute, dtype=int)
    step = q[1:] - q[:-1]
    if rev.size and np.abs(step[:, rev]).max() > math.pi:  # (rare: an alias somewhere)
        turns = np.round(step[:, rev] / (2 * math.pi))
        q[1:, rev] -= 2 * math.pi * np.cumsum(turns, axis=0)
        step = q[1:] - q[:-1]
    motion = qd[:-1] * (t[1:] - t[:-1])[:, None]
    miss = np.abs(step - motion)
    with np.errstate(invalid="ignore"):
        bad = ~(_row_max(miss) <= _row_max(np.abs(motion)) + 1e-9)
    if not bad.any():
        return
    k = int(np.argmax(bad))
    j = int(np.argmax(miss[k]))
    raise StepTooCoarse(
        f"the step from t = {t[k]:.4f} s to {t[k + 1]:.4f} s moved joint {names[j]!r} by "
        f"{q[k + 1, j] - q[k, j]:.3g} where its rate gives {motion[k, j]:.3g}: the closure "
        f"left the run's branch, and the time step dt = {t[k + 1] - t[k]:g} s is too coarse "
        f"there; use a smaller dt")
