"""Polynomial segments of a trajectory: evaluation, derivatives and extrema in one type.

A :class:`Polynomial` is ``p(t) = sum_i c_i (t - t0)^i`` with ascending
coefficients ``c_i``. Everything that evaluates a transition polynomial (the
switching of Sec. 5, the time loop, the limit studies, the exercise checks) goes
through it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .screws import check_scalar, describe_value

__all__ = ["Polynomial", "MAX_TRANSITION", "check_transition"]

#: Longest transition (``t_in``, ``t_out``) in s: the polynomials' ``t^5`` must stay
#: a float (it overflows near 1e61 s); 1e6 s is eleven days.
MAX_TRANSITION: float = 1e6


def check_transition(value, name: str) -> float:
    """A transition time in s: positive, finite and at most :data:`MAX_TRANSITION`, else a
    ValueError naming ``name``.

    Examples
    --------
    >>> check_transition(0.1, "t_in")
    0.1
    >>> check_transition(1e300, "t_in")
    Traceback (most recent call last):
        ...
    ValueError: t_in must be at most 1e+06 s (its polynomial has terms in t_in^5), got 1e+300
    """
    v = check_scalar(value, name, positive=True, expected="a positive time in s")
    if v > MAX_TRANSITION:
        raise ValueError(f"{name} must be at most {MAX_TRANSITION:g} s (its polynomial "
                         f"has terms in {name}^5), got {v!r}")
    return v


@dataclass(frozen=True)
class Polynomial:
    """``p(t) = sum_i c_i (t - t0)^i``: one polynomial segment of a trajectory.

    Attributes
    ----------
    coefficients : tuple of float
        ``c_0, c_1, ...`` in ascending powers of ``tau = t - t0``.
    t0 : float
        Origin of ``tau`` (s).
    duration : float or None
        Length of the segment (s) for the ``clamp=True`` evaluations, which hold
        the end values outside ``[t0, t0 + duration]``; ``None``: unbounded.

    Examples
    --------
    >>> p = Polynomial((1.0, 0.0, 3.0), t0=2.0)     # 1 + 3 (t - 2)^2
    >>> p.state(3.0)
    (4.0, 6.0, 6.0)
    >>> p.derivative().coefficients
    (0.0, 6.0)
    """

    coefficients: tuple[float, ...]
    t0: float = 0.0
    duration: float | None = None

    def __post_init__(self):
        if isinstance(self.coefficients, (str, bytes)) or np.ndim(self.coefficients) != 1:
            raise ValueError(f"coefficients must be a sequence of numbers, "
                             f"got {describe_value(self.coefficients)}")
        c = tuple(check_scalar(x, "coefficients") for x in self.coefficients)
        if not c:
            raise ValueError("a polynomial needs at least one coefficient")
        object.__setattr__(self, "coefficients", c)
        object.__setattr__(self, "t0", check_scalar(self.t0, "t0"))
        if self.duration is not None:
            d = check_scalar(self.duration, "duration", positive=True,
                             expected="a positive time in s")
            object.__setattr__(self, "duration", d)

    def _tau(self, t, clamp: bool):
        if not clamp:
            return t - self.t0
        if self.duration is None:
            raise ValueError("clamp=True needs a polynomial with a duration")
        if isinstance(t, float):
            return min(max(t - self.t0, 0.0), self.duration)
        return np.clip(np.asarray(t, dtype=float) - self.t0, 0.0, self.duration)

    @cached_property
    def _horner(self) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
        """Coefficients of p, p' and p'' from the highest power down."""
        c = self.coefficients
        n = len(c)
        return (c[::-1], tuple(i * c[i] for i in range(n - 1, 0, -1)),
                tuple(i * (i - 1) * c[i] for i in range(n - 1, 1, -1)))

    def state(self, t: float, clamp: bool = False) -> tuple[float, float, float]:
        """``(p, p', p'')`` at one time ``t`` (s) as plain floats (Horner).

        ``clamp=True`` holds the end values outside the segment.
        """
        tau = self._tau(float(t), clamp)
        c, dc, ddc = self._horner
        q = qd = qdd = 0.0
        for x in c:
            q = q * tau + x
        for x in dc:
            qd = qd * tau + x
        for x in ddc:
            qdd = qdd * tau + x
        return q, qd, qdd

    def value(self, t: float, clamp: bool = False) -> float:
        """``p(t)`` at one time (s), as a float (``clamp`` as in :meth:`state`).

        Examples
        --------
        >>> Polynomial((0.0, 1.0), t0=1.0).value(3.0)
        2.0
        """
        q = 0.0
        tau = self._tau(float(t), clamp)
        for x in self._horner[0]:
            q = q * tau + x
        return q

    def evaluate(self, t, clamp: bool = False):
        """``(p, p', p'')`` as arrays at the times ``t`` (s) (``clamp`` as in :meth:`state`).

        Examples
        --------
        >>> q, qd, qdd = Polynomial((0.0, 0.0, 1.0)).evaluate([0.0, 1.0, 2.0])
        >>> q, qd, qdd
        (array([0., 1., 4.]), array([0., 2., 4.]), array([2., 2., 2.]))
        """
        tau = self._tau(np.asarray(t, dtype=float), clamp)
        out = []
        for coeffs in self._horner:
            y = np.zeros_like(tau)
            for x in coeffs:
                y = y * tau + x
            out.append(y)
        return tuple(out)

    def derivative(self) -> Polynomial:
        """The derivative ``p'`` as a :class:`Polynomial` with the same ``t0``.

        Examples
        --------
        >>> Polynomial((5.0,)).derivative().coefficients
        (0.0,)
        """
        c = self.coefficients
        d = tuple(i * c[i] for i in range(1, len(c))) or (0.0,)
        return Polynomial(d, self.t0, self.duration)

    def critical_times(self, t_lo: float, t_hi: float) -> list[float]:
        """The ends ``t_lo, t_hi`` and the real zeros of ``p'`` strictly between them (s).

        Examples
        --------
        >>> Polynomial((0.0, -2.0, 1.0)).critical_times(0.0, 3.0)   # p' = 0 at t = 1
        [0.0, 3.0, 1.0]
        """
        taus = [t_lo, t_hi]
        d = np.trim_zeros(np.asarray(self.derivative().coefficients)[::-1], "f")
        if len(d) > 1:
            lo, hi = t_lo - self.t0, t_hi - self.t0
            taus += [self.t0 + float(r.real) for r in np.roots(d)
                     if abs(r.imag) < 1e-9 and lo < r.real < hi]
        return taus

    def minimum(self, t_lo: float, t_hi: float) -> tuple[float, float]:
        """Lowest point ``(t, p(t))`` on ``[t_lo, t_hi]``, ends included.

        Examples
        --------
        >>> Polynomial((0.0, -2.0, 1.0)).minimum(0.0, 3.0)
        (1.0, -1.0)
        """
        ts = self.critical_times(t_lo, t_hi)
        ps = [self.value(t) for t in ts]
        i = int(np.argmin(ps))
        return ts[i], ps[i]

    def abs_max(self, t_lo: float, t_hi: float) -> float:
        """Largest ``|p(t)|`` on ``[t_lo, t_hi]`` (exact: ends and interior extrema).

        Examples
        --------
        >>> Polynomial((0.0, -2.0, 1.0)).abs_max(0.0, 1.5)
        1.0
        """
        return float(max(abs(self.value(t)) for t in self.critical_times(t_lo, t_hi)))
