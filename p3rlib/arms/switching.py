"""Switching conditions and the transition polynomials of any secondary task (Sec. 4.3, 5).

The smooth method moves through four conditions: ``monitoring`` (model 1),
``input_transition`` (model 2, the secondary task's coordinate follows a quintic to
its limit), ``avoid_collision`` (model 2, the coordinate is held) and
``output_transition`` (model 2, the coordinate follows a quartic whose end rate and
acceleration are those of model 1). The abrupt method knows only ``monitoring`` and
``avoid_collision``.

Nothing here depends on the robot: the polynomials act on one scalar coordinate, the
clearance ``q_pr`` of the P3R (:mod:`p3rlib.p3r.switching` re-exports this module) or
of a spatial arm, or a joint-limit margin (:mod:`p3rlib.arms.loop`). The
coefficients are derived symbolically with sympy from their boundary conditions
(:func:`quintic_coefficients_symbolic`, :func:`quartic_coefficients_symbolic`); the
numeric transitions use the same solutions written out (:func:`quintic_coefficients`,
:func:`quartic_coefficients`), so that no run waits a second for sympy (a test
checks the two equal).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, cached_property

import numpy as np

from ..kinematics.polynomials import Polynomial

__all__ = [
    "MONITORING",
    "INPUT_TRANSITION",
    "AVOID_COLLISION",
    "OUTPUT_TRANSITION",
    "CONDITIONS",
    "CODES",
    "END_TOL",
    "quintic_coefficients_symbolic",
    "quartic_coefficients_symbolic",
    "quintic_coefficients",
    "quartic_coefficients",
    "transition_rows",
    "Transition",
    "quintic",
    "quartic",
    "input_transition",
    "output_transition",
    "undershoot_margin",
    "undershoot_margins",
    "boundary_values",
    "matched_end_iterates",
    "matched_end_value",
]

MONITORING = "monitoring"
INPUT_TRANSITION = "input_transition"
AVOID_COLLISION = "avoid_collision"
OUTPUT_TRANSITION = "output_transition"
#: The four conditions of Sec. 5, in the order a cycle visits them.
CONDITIONS: tuple[str, ...] = (MONITORING, INPUT_TRANSITION, AVOID_COLLISION, OUTPUT_TRANSITION)
#: Each condition's code: its index in :data:`CONDITIONS` (what a run stores per sample).
CODES: dict[str, int] = {c: i for i, c in enumerate(CONDITIONS)}
#: A transition has ended at the first sample ``t_k >= t_end - END_TOL``: sample times
#: are multiples of ``dt`` computed in floating point (s).
END_TOL: float = 1e-9


@cache
def _derive(degree: int):
    import sympy as sp

    tau, T = sp.symbols("tau T", positive=True)
    q0, v0, a0, q1, v1, a1 = sp.symbols("q0 v0 a0 q1 v1 a1", real=True)
    c = sp.symbols(f"c0:{degree + 1}")
    q = sum(ci * tau**i for i, ci in enumerate(c))
    conds = [q.subs(tau, 0) - q0, sp.diff(q, tau).subs(tau, 0) - v0,
             sp.diff(q, tau, 2).subs(tau, 0) - a0]
    ends = ([q.subs(tau, T) - q1] if degree == 5 else []) + [
        sp.diff(q, tau).subs(tau, T) - v1, sp.diff(q, tau, 2).subs(tau, T) - a1]
    sol = sp.solve(conds + ends, c, dict=True)[0]
    coeffs = [sp.simplify(sol[ci]) for ci in c]
    args = (q0, v0, a0, q1, v1, a1, T) if degree == 5 else (q0, v0, a0, v1, a1, T)
    return tuple(coeffs), args


def quintic_coefficients_symbolic():
    """Sympy coefficients ``c0..c5`` of the input-transition quintic.

    ``q(tau) = sum c_i tau^i`` with ``q, q', q''`` equal to ``q0, v0, a0`` at
    ``tau = 0`` and to ``q1, v1, a1`` at ``tau = T``.

    Returns
    -------
    coefficients : tuple of sympy expressions
    symbols : tuple of sympy symbols ``(q0, v0, a0, q1, v1, a1, T)``

    Examples
    --------
    >>> c, s = quintic_coefficients_symbolic()
    >>> c[:3]
    (q0, v0, a0/2)
    """
    coeffs, args = _derive(5)
    return coeffs, args


def quartic_coefficients_symbolic():
    """Sympy coefficients ``c0..c4`` of the output-transition quartic.

    Five conditions: ``q0, v0, a0`` at ``tau = 0`` and only ``v1, a1`` at
    ``tau = T``; the end position is left free.

    Returns
    -------
    coefficients : tuple of sympy expressions
    symbols : tuple of sympy symbols ``(q0, v0, a0, v1, a1, T)``

    Examples
    --------
    >>> c, s = quartic_coefficients_symbolic()
    >>> len(c)
    5
    """
    coeffs, args = _derive(4)
    return coeffs, args


def quintic_coefficients(q0, v0, a0, q1, v1, a1, T) -> tuple[float, ...]:
    """``c0..c5`` of the quintic with ``q, q', q''`` = ``q0, v0, a0`` at 0, ``q1, v1, a1`` at ``T``.

    The solution of :func:`quintic_coefficients_symbolic`, in floats:
    ``c3 = (20 D - (8 v1 + 12 v0) T - (3 a0 - a1) T^2) / (2 T^3)``,
    ``c4 = (-30 D + (14 v1 + 16 v0) T + (3 a0 - 2 a1) T^2) / (2 T^4)``,
    ``c5 = (12 D - 6 (v1 + v0) T - (a0 - a1) T^2) / (2 T^5)`` with ``D = q1 - q0``.

    Examples
    --------
    >>> quintic_coefficients(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0)
    (0.0, 0.0, 0.0, 10.0, -15.0, 6.0)
    """
    D, T2 = q1 - q0, T * T
    return (q0, v0, a0 / 2,
            (20 * D - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T2) / (2 * T2 * T),
            (-30 * D + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T2) / (2 * T2 * T2),
            (12 * D - 6 * (v1 + v0) * T - (a0 - a1) * T2) / (2 * T2 * T2 * T))


def quartic_coefficients(q0, v0, a0, v1, a1, T) -> tuple[float, ...]:
    """``c0..c4`` of the quartic with ``q, q', q''`` = ``q0, v0, a0`` at 0 and ``q', q''`` =
    ``v1, a1`` at ``T`` (the end position free).

    The solution of :func:`quartic_coefficients_symbolic`, in floats:
    ``c3 = (v1 - v0) / T^2 - (a1 + 2 a0) / (3 T)``,
    ``c4 = ((a1 + a0) T - 2 (v1 - v0)) / (4 T^3)``.

    Examples
    --------
    >>> quartic_coefficients(0.0, 0.0, 0.0, 1.0, 0.0, 1.0)
    (0.0, 0.0, 0.0, 1.0, -0.5)
    """
    dv = v1 - v0
    return (q0, v0, a0 / 2, dv / (T * T) - (a1 + 2 * a0) / (3 * T),
            ((a1 + a0) * T - 2 * dv) / (4 * T * T * T))


def transition_rows(coefficients, tau, order: int = 0) -> np.ndarray:
    """Many transitions at once: value (``order=0``) or rate (``1``) of row ``i`` at ``tau[i]``.

    ``coefficients`` (shape (m, 6)) holds each polynomial's ``c5, c4, ..., c0``,
    highest degree first (a quartic has ``c5 = 0``); Horner's rule, as
    :class:`~p3rlib.kinematics.polynomials.Polynomial` evaluates one. What the
    batched engines (:mod:`p3rlib.p3r.batch`, :mod:`p3rlib.arms.batch`) evaluate at
    every step for the runs in a transition.

    Examples
    --------
    >>> p = quintic(0.0, 1.0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    >>> rows = np.array([p.coefficients[::-1]] * 2)
    >>> transition_rows(rows, np.array([0.5, 1.0])).tolist(), p.at(0.5)[0]
    ([0.5, 1.0], 0.5)
    >>> float(transition_rows(rows, np.array([0.5]), order=1)[0]) == p.at(0.5)[1]
    True
    """
    c = np.asarray(coefficients, dtype=float)
    y = np.zeros(len(c))
    if order == 0:
        for i in range(6):
            y = y * tau + c[:, i]
    elif order == 1:
        for i in range(5):
            y = y * tau + (5 - i) * c[:, i]
    else:
        raise ValueError(f"order must be 0 (value) or 1 (rate), got {order!r}")
    return y


@dataclass(frozen=True)
class Transition:
    """A transition polynomial of the watched coordinate over ``[t0, t0 + duration]``.

    Attributes
    ----------
    t0 : float
        Start time in s.
    duration : float
        Length in s.
    coefficients : tuple of float
        ``c_i`` of ``q(tau) = sum c_i tau^i`` with ``tau = t - t0`` (m / s^i, or
        rad / s^i for an angular coordinate).
    kind : str
        ``"quintic"`` (input) or ``"quartic"`` (output).

    Examples
    --------
    >>> p = quintic(0.5, 1.0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    >>> p.t_end, p.at(1.5)
    (1.5, (1.0, 0.0, 0.0))
    """

    t0: float
    duration: float
    coefficients: tuple[float, ...]
    kind: str

    @property
    def t_end(self) -> float:
        """End time in s."""
        return self.t0 + self.duration

    @cached_property
    def polynomial(self) -> Polynomial:
        """The same polynomial as a :class:`~p3rlib.kinematics.polynomials.Polynomial`."""
        return Polynomial(self.coefficients, self.t0, self.duration)

    def at(self, t: float) -> tuple[float, float, float]:
        """``(q, qd, qdd)`` at one time (s), clamped to the interval; plain floats."""
        return self.polynomial.state(t, clamp=True)

    def minimum(self) -> tuple[float, float]:
        """Lowest point ``(t, q)`` of the polynomial on its interval (s, m), ends included."""
        return self.polynomial.minimum(self.t0, self.t_end)

    def evaluate(self, t):
        """``(q, qd, qdd)`` arrays at times ``t`` (s), clamped to the interval."""
        return self.polynomial.evaluate(t, clamp=True)


def _check_duration(duration: float, name: str) -> float:
    d = float(duration)
    if not np.isfinite(d) or d <= 0:
        raise ValueError(f"{name} must be a positive time in s, got {duration}")
    if d ** 5 < 1e-300:  # the coefficients divide by T^5
        raise ValueError(f"{name} must be a positive time in s whose fifth power is a "
                         f"number, got {duration}")
    return d


def boundary_values(values, n: int, name: str) -> tuple[float, ...]:
    """``n`` finite boundary values (position, rate, acceleration) as floats.

    Raises
    ------
    ValueError
        Naming ``name`` when ``values`` are not ``n`` finite numbers.

    Examples
    --------
    >>> boundary_values([0.8, -0.9, 4.2], 3, "start")
    (0.8, -0.9, 4.2)
    """
    try:
        out = tuple(float(x) for x in values)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {n} numbers, got {values!r}") from None
    if len(out) != n or not all(np.isfinite(out)):
        raise ValueError(f"{name} must be {n} finite numbers, got {values!r}")
    return out


def quintic(t0: float, duration: float, start, end) -> Transition:
    """Input-transition quintic from ``start = (q, qd, qdd)`` to ``end = (q, qd, qdd)``.

    Examples
    --------
    >>> p = quintic(1.0, 2.0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    >>> p.at(2.0)
    (0.5, 0.9375, 0.0)
    """
    d = _check_duration(duration, "duration")
    c = quintic_coefficients(*boundary_values(start, 3, "start"),
                             *boundary_values(end, 3, "end"), d)
    return Transition(float(t0), d, tuple(float(x) for x in c), "quintic")


def quartic(t0: float, duration: float, start, end) -> Transition:
    """Output-transition quartic from ``start = (q, qd, qdd)`` to ``end = (qd, qdd)``.

    Examples
    --------
    >>> p = quartic(0.0, 1.0, (0.0, 0.0, 0.0), (1.0, 0.0))
    >>> tuple(round(x, 12) for x in p.at(1.0))
    (0.5, 1.0, 0.0)
    """
    d = _check_duration(duration, "duration")
    c = quartic_coefficients(*boundary_values(start, 3, "start"),
                             *boundary_values(end, 2, "end"), d)
    return Transition(float(t0), d, tuple(float(x) for x in c), "quartic")


def input_transition(t, t0: float, duration: float, start, end):
    """Quintic input transition of the watched coordinate (the clearance), Sec. 5.

    Parameters
    ----------
    t : array_like
        Times in seconds (any start; values outside ``[t0, t0 + duration]`` are
        clamped to the ends).
    t0 : float
        Detection instant ``t_i`` in s.
    duration : float
        ``t_trans`` in s, > 0.
    start : (q, qd, qdd)
        Position (m), rate (m/s) and acceleration (m/s^2) at ``t0``.
    end : (q, qd, qdd)
        The same at ``t0 + duration``; the paper uses ``(q_lim, 0, 0)``.

    Returns
    -------
    q, qd, qdd : numpy.ndarray
        Same shape as ``t``; units m, m/s, m/s^2.

    Examples
    --------
    >>> q, qd, qdd = input_transition([2.0, 2.5, 3.0], 2.0, 1.0, (1.0, 0.0, 0.0), (2.0, 0.0, 0.0))
    >>> q
    array([1. , 1.5, 2. ])
    >>> qd[[0, 2]], qdd[[0, 2]]
    (array([0., 0.]), array([0., 0.]))
    """
    return quintic(t0, duration, start, end).evaluate(t)


def output_transition(t, t0: float, duration: float, start, end):
    """Quartic output transition of the watched coordinate (the clearance), Sec. 5.

    Parameters
    ----------
    t : array_like
        Times in seconds.
    t0 : float
        Instant the exit from the obstacle is detected, in s.
    duration : float
        ``t_trans`` in s, > 0.
    start : (q, qd, qdd)
        Position, rate and acceleration at ``t0``.
    end : (qd, qdd)
        Rate and acceleration at ``t0 + duration``; the end position is free.

    Returns
    -------
    q, qd, qdd : numpy.ndarray

    Examples
    --------
    >>> q, qd, qdd = output_transition([0.0, 1.0], 0.0, 1.0, (0.0, 0.0, 0.0), (1.0, 0.0))
    >>> qd, qdd
    (array([0., 1.]), array([0., 0.]))
    """
    return quartic(t0, duration, start, end).evaluate(t)


def undershoot_margin(gap: float, rate: float, acceleration: float, duration: float) -> float:
    """How far the input quintic started now stays from dipping below the limit.

    The quintic from ``(q_lim + gap, rate, acceleration)`` to ``(q_lim, 0, 0)`` over
    ``duration`` factors as ``q(s) - q_lim = (1 - s)^3 G(s)`` with ``s = tau / T``
    and the quadratic

    ``G(s) = gap + (3 gap + rate T) s + (6 gap + 3 rate T + acceleration T^2 / 2) s^2``.

    Because ``(1 - s)^3 >= 0`` on the interval, the quintic never goes below
    ``q_lim`` exactly when ``G >= 0`` on ``[0, 1]``. This returns ``min G`` over
    ``[0, 1]`` (closed form, no root finding): ``>= 0`` means no intrusion, ``< 0``
    means the clearance would dip inside the limit.

    Parameters
    ----------
    gap : float
        Clearance above the limit at the start, ``q - q_lim`` in m.
    rate : float
        Clearance rate at the start in m/s (negative when approaching).
    acceleration : float
        Clearance acceleration at the start in m/s^2.
    duration : float
        ``t_in`` in s, > 0.

    Returns
    -------
    float
        ``min_{s in [0, 1]} G(s)`` in m.

    Examples
    --------
    >>> undershoot_margin(0.1, -0.1, 0.0, 0.333) > 0     # far away and slow: no dip
    True
    >>> undershoot_margin(0.0, -0.9, 4.2, 0.333) < 0     # at the limit, approaching
    True
    """
    T = duration
    c0 = gap
    c1 = 3.0 * gap + rate * T
    c2 = 6.0 * gap + 3.0 * rate * T + 0.5 * acceleration * T * T
    m = min(c0, c0 + c1 + c2)
    if c2 > 0.0:
        s = -c1 / (2.0 * c2)
        if 0.0 < s < 1.0:
            m = min(m, c0 - c1 * c1 / (4.0 * c2))
    return m


def undershoot_margins(gap, rate, acceleration, duration) -> np.ndarray:
    """:func:`undershoot_margin` of many starts at once (arrays broadcast together).

    The batched engines' form: the same ``min G`` over ``[0, 1]``, element by element.

    Examples
    --------
    >>> m = undershoot_margins(np.array([0.1, 0.0]), np.array([-0.1, -0.9]), np.array([0.0, 4.2]),
    ...                        0.333)
    >>> [bool(x == undershoot_margin(*a, 0.333)) for x, a in zip(m, [(0.1, -0.1, 0.0),
    ...                                                             (0.0, -0.9, 4.2)])]
    [True, True]
    """
    T = duration
    c0 = gap
    c1 = 3.0 * gap + rate * T
    c2 = 6.0 * gap + 3.0 * rate * T + 0.5 * acceleration * T * T
    m = np.minimum(c0, c0 + c1 + c2)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = -c1 / (2.0 * c2)
        inner = c0 - c1 * c1 / (4.0 * c2)
    return np.where((c2 > 0) & (s > 0) & (s < 1), np.minimum(m, inner), m)


def matched_end_iterates(guess, t0: float, dt: float, tol: float = 1e-10,
                         iterations: int = 25):
    """The fixed-point iteration of the matched output quartic, as a generator.

    The quartic's end values ``x = (v1, a1)`` must equal ``g(x)``: model 1's
    rate and acceleration of the watched coordinate at the end of the transition
    that ends on ``x``. Evaluating ``g`` means running the transition, which the
    caller does (one run at a time in :func:`p3rlib.arms.loop.matched_quartic`,
    many at once in :mod:`p3rlib.p3r.batch`); this generator holds the iteration.
    It yields each candidate ``x`` and receives ``g(x)`` through ``send``; it
    returns (``StopIteration.value``) the converged ``g(x)``.

    ``g`` is smooth and close to affine, so after plain iterations the last three
    iterates give a secant estimate of its Jacobian and a jump to the fixed point
    (multisecant acceleration); every candidate is checked by evaluating ``g``
    again. Convergence: ``|g(x) - x| < tol`` with accelerations compared as rate
    changes per step (times ``dt``).

    Raises
    ------
    ValueError
        After ``iterations`` evaluations without convergence (``t0``, the start
        of the transition, is named).

    Examples
    --------
    An affine contraction with fixed point (1, 2): two plain iterations, one
    secant jump, one check:

    >>> it = matched_end_iterates((0.0, 0.0), 0.5, 0.01)
    >>> x, calls = next(it), 0
    >>> try:
    ...     while True:
    ...         calls += 1
    ...         x = it.send([1 + 0.5 * (x[0] - 1) + 0.1 * (x[1] - 2), 2 + 0.3 * (x[1] - 2)])
    ... except StopIteration as stop:
    ...     print(calls, np.round(stop.value, 9))
    4 [1. 2.]
    """
    xs, gs = [np.array(guess, dtype=float)], []
    scale = np.array([1.0, dt])
    for _ in range(iterations):
        gx = np.asarray((yield xs[-1]), dtype=float)
        gs.append(gx)
        if np.all(np.abs(gx - xs[-1]) * scale < tol):
            return gx
        nxt = gx
        if len(xs) >= 3:
            dX = np.column_stack([xs[-2] - xs[-3], xs[-1] - xs[-2]])
            dG = np.column_stack([gs[-2] - gs[-3], gs[-1] - gs[-2]])
            try:
                J = dG @ np.linalg.inv(dX)
                nxt = xs[-1] + np.linalg.solve(np.eye(2) - J, gx - xs[-1])
            except np.linalg.LinAlgError:
                nxt = gx
            xs, gs = xs[-1:], gs[-1:]  # restart the secant from the new point
        xs.append(nxt)
    raise ValueError(f"the matched output transition did not converge at t = "
                     f"{t0:.4f} s; use output_end='exit'")


def matched_end_value(r0, r1, dt, t_sample, t_end):
    """``g(x)`` of the matched quartic's fixed point, from model 1's rates at its end.

    ``r0`` and ``r1`` are model 1's rate of the coordinate at the transition's end
    sample ``t_sample`` and one model-1 step of ``dt`` later: their difference over
    ``dt`` is the end acceleration, and the rate is taken back from ``t_sample`` to
    ``t_end`` with it (the end sample lies up to one step past ``t_end`` when ``t_out``
    is not a multiple of ``dt``). Every engine's driver of
    :func:`matched_end_iterates` sends this.

    Returns
    -------
    numpy.ndarray, shape (2,)
        ``(v1, a1)``.

    Examples
    --------
    >>> np.round(matched_end_value(0.2, 0.21, 0.01, 1.005, 1.0), 12).tolist()
    [0.195, 1.0]
    """
    a_end = (r1 - r0) / dt
    return np.array([r0 - a_end * (t_sample - t_end), a_end])
