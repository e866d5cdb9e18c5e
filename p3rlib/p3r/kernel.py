"""The time loop of :func:`~p3rlib.p3r.simulation.simulate` in plain floats.

:class:`~p3rlib.p3r.simulation.Stepper` does each piece of a step with numpy: it
builds the 6 x 10 network matrix ``N`` of Eq. (9), factorizes ``N_s`` with LAPACK
and closes the circuits with :meth:`~p3rlib.p3r.robot.P3R.close`. At this size the
calls cost far more than the arithmetic, so :func:`simulate` runs the same steps
here (:class:`Kernel`), with every number a Python float and every solve written
out. What keeps that short is the block structure of ``N_s``.

The two circuits
----------------
Rows 0-2 of ``N`` are circuit 1 (robot ``A B C D`` against the trajectory chain
``rz px py``), rows 3-5 circuit 2 (``A B`` against the collision chain
``rz1 pr rz2``). A revolute at the point ``(x, y)`` has the screw ``[1, y, -x]``,
a prismatic joint along ``u`` the screw ``[0, u_x, u_y]``. Circuit 1 puts ``B``,
``C``, ``D`` at the carriage ``(q_A, 0)``, the elbow ``(c_x, c_y)`` and the wrist
``(d_x, d_y)``; circuit 2 puts ``rz1`` at the obstacle's centre ``o``, ``pr``
along ``u = (cos rz1, sin rz1)`` and ``rz2`` at the elbow ``e = o + rho u`` as
the collision chain sees it (``rho`` = radius + ``q_pr``). These points, the
*frame* of a configuration, are what :meth:`Kernel.closure` computes on the way
to the closure error, so each closed configuration hands its screws to the next
step for free.

*Model 1* (primaries ``A rz px py``) is block triangular: circuit 1 holds only
``B C D`` of its secondaries, so it is a 3 x 3 solve (the Jacobian of a planar
3R arm, determinant ``L1 L2 sin q_C``); circuit 2 then holds ``rz1 pr rz2`` with
``B`` known, another 3 x 3 whose determinant is ``-rho``.

*Model 2* (primaries ``rz px py pr``) couples the circuits through ``A`` and
``B``. Taking moments about the wrist removes ``D`` from circuit 1, and the
component along link 2 removes ``C``: one equation in ``(A, B)`` (the wrist's
velocity along link 2 depends only on the carriage and on ``B``). Moments about
the elbow and the component along ``u`` remove ``rz2`` and ``rz1`` from circuit
2: the elbow's radial velocity is the clearance rate. The 2 x 2 in ``(A, B)`` is
solved, and ``C, D`` and ``rz1, rz2`` follow back from their circuits. No step
divides by anything but a determinant of the model (or ``L2^2``, ``rho^2``), so
the eliminations hold wherever the model is regular.

Every solve of a step uses the same *factor* (the frame and its coefficients,
:func:`factor1`, :func:`factor2`): the Davies rates, model 2's self-motion for the
exit test (a second right-hand side, see
:meth:`~p3rlib.p3r.simulation.Stepper.monitor_rate`) and the chord Newton steps of
the error virtual chain.

The singularity test
--------------------
The library's test is the unit-free condition number ``||M||_1 ||M^-1||_1`` of
``M = rows N_s cols`` (linear rows divided by the robot's reach, prismatic columns
multiplied by it; :func:`~p3rlib.kinematics.davies.condition_number`) against
:data:`~p3rlib.kinematics.davies.COND_LIMIT`. The loop needs only to know that the
model is far from that limit, so the factor carries an upper bound of the number,
a few dozen operations instead of a hundred: ``||M||_1`` bounded by the workspace
(every point of the robot lies within ``|q_A| + sqrt(2) (L1 + L2)`` of the
origin in the 1-norm, every point of the collision chain within ``|o| + |e - o|``),
and ``||M^-1||_1`` column by column from the closed-form inverse, each entry bounded
by the triangle inequality. In model 1 the inverse of circuit 1 has the
denominator ``L1 L2 sin q_C`` and ``B`` drives circuit 2, whose inverse has the
denominator ``rho``; in model 2 every secondary moves through ``x_A`` and ``x_B``,
which the 2 x 2 gives. The bound is never below the measure and at most about 20
times it (``tests/p3r/test_kernel.py`` checks both over thousands of configurations);
while it stays below the limit, so does the library's number. When it reaches the
limit, the library's own test decides (:meth:`Stepper.solve
<p3rlib.p3r.simulation.Stepper.solve>`: it raises
:class:`~p3rlib.kinematics.davies.SingularNetworkError` with its message, or the
step goes on). In the paper's runs the bound stays below 2,100 (the measure
below 550), four orders of magnitude from the limit.

Anything else unusual (a Newton iteration that does not converge, a non-finite
state) hands the step to :meth:`Stepper.advance
<p3rlib.p3r.simulation.Stepper.advance>`, whose errors and messages are the
library's.

Around the steps the same thinking applies: the start pose is found by the same
damped Newton steps in floats (:meth:`Kernel.start`); a long transition is
evaluated at all its samples at once; the run's arrays fill from lists of floats;
and the matched output quartic (:meth:`Stepper.matched_quartic
<p3rlib.p3r.simulation.Stepper.matched_quartic>`) gets its end states from these
same pieces.

The loop is the library's one (:func:`~p3rlib.arms.loop.steps`), with this kernel as
its backend; the predictor's rule, the chord steps and tolerances are those of every
engine (:mod:`p3rlib.kinematics.integration`), so the kernel and the Stepper give the
same run to round-off: about
1e-14 in the paper's runs (``tests/p3r/test_kernel.py``). Where a predicted error
sits right at the tolerance, a round-off difference can add or drop a Newton step,
and the runs then differ by what the error chain leaves (about 1e-11).
"""

from __future__ import annotations

import math
from functools import cached_property, lru_cache
from math import cos, pi, sin

import numpy as np

from ..arms.loop import Recorded, matched_quartic, time_loop
from ..kinematics.davies import COND_LIMIT, SingularNetworkError
from ..kinematics.integration import STEP_CLOSURE, adams_weights
from . import switching as sw
from .policy import MONITORING, Condition, SwitchingPolicy
from .stepper import Result, Stepper, _result, initial_configuration, robot_of

__all__ = ["Kernel", "geometry", "frame_of", "factor1", "solve1", "factor2", "solve2", "SIGNS"]

#: Signs of every joint in circuits 1 and 2 (the rows of the circuit matrix, order
#: ``A B C D rz1 pr rz2 rz px py``) that the closed forms below are written for.
SIGNS = ((1, 1, 1, 1, 0, 0, 0, -1, -1, -1), (1, 1, 0, 0, -1, -1, -1, 0, 0, 0))

#: Secondaries of each model (indices into ``q``), in the order :func:`solve1` and
#: :func:`solve2` return them.
SECONDARIES = {1: (1, 2, 3, 4, 5, 6), 2: (0, 1, 2, 3, 4, 6)}
#: Below this the bound of the condition number decides alone; at or above it the
#: library's own test (:meth:`~p3rlib.kinematics.davies.DaviesModel.solve_in_place`)
#: decides. The margin covers the round-off of both computations.
SURE = COND_LIMIT * (1.0 - 1e-6)
# the error virtual chain of Stepper.advance (kinematics.integration: one set for every engine)
_TOL, _MAX_ITER, _ACCEPT, _CHORD = STEP_CLOSURE
_TWO_PI = 2 * math.pi
#: Transitions at least this many samples long are evaluated in one go (_clearance).
_BULK = 64
_SQRT2 = math.sqrt(2.0)
#: The ring of start guesses (q_B, q_C) of initial_configuration.
_SEEDS = [(qb, qc) for qb in np.linspace(-math.pi, math.pi, 12, endpoint=False).tolist()
          for qc in (-math.pi / 2, math.pi / 2)]


@lru_cache(maxsize=64)
def _timeline(trajectory, dt: float, n: int):
    """``(t, pose, P, V, times)`` of :class:`Kernel` for a trajectory sampled every ``dt``.

    Many kernels share a path (a sweep, a widget moving anything but the path): the
    lists are built once. Nobody writes to them.
    """
    t = np.arange(n) * dt
    t.flags.writeable = False
    pose = trajectory.pose(t)
    pose.flags.writeable = False
    P = pose[[2, 0, 1]].T.tolist()
    V = trajectory.velocity(t)[[2, 0, 1]].T.tolist()
    return t, pose, P, V, t.tolist()


class _HandOver(Exception):
    """Something unusual happened in a step: the Stepper redoes it and decides."""


def geometry(robot) -> tuple[float, float, float, float, float]:
    """The constants of ``robot`` the closed forms use: ``(L1, L2, o_x, o_y, reach)``.

    ``o`` is the obstacle's centre (the position of ``rz1``), ``reach = L1 + L2 + L3``
    the length of the unit-free singularity test (as in the P3R's models), all in m.

    Examples
    --------
    >>> from p3rlib.p3r.robot import P3R
    >>> geometry(P3R())
    (2.0, 2.0, 2.1, 3.5, 5.0)
    """
    L1, L2, _ = robot.links
    return (L1, L2, *robot.obstacle_center, sum(robot.links))


def frame_of(robot, q) -> tuple:
    """The frame of the configuration ``q`` of ``robot`` (see :func:`factor1`).

    :meth:`Kernel.closure` computes the same numbers on the way to the closure error.

    Examples
    --------
    >>> from p3rlib.p3r.robot import P3R
    >>> q = P3R().configuration([0.5, np.pi / 2, -np.pi / 2, 0.0])
    >>> [round(v, 9) for v in frame_of(P3R(), q)[1:3]]   # the elbow
    [0.5, 2.0]
    """
    qA, qB, qC = float(q[0]), float(q[1]), float(q[2])
    L1, L2, _ = robot.links
    (ox, oy), rho = robot.obstacle_center, robot.obstacle_radius + float(q[5])
    cx, cy = qA + L1 * cos(qB), L1 * sin(qB)
    u0, u1 = cos(float(q[4])), sin(float(q[4]))
    return (qA, cx, cy, cx + L2 * cos(qB + qC), cy + L2 * sin(qB + qC), u0, u1,
            ox + rho * u0, oy + rho * u1, float(q[8]), float(q[9]))


def factor1(frame, geo):
    """Model 1's ``N_s`` in closed form: the coefficients of :func:`solve1`, and a bound.

    Parameters
    ----------
    frame : tuple of 11 floats
        ``(q_A, c_x, c_y, d_x, d_y, u_x, u_y, e_x, e_y, p_x, p_y)``: the carriage,
        elbow, wrist, the collision chain's direction and elbow, and the tool point
        of the trajectory chain (:func:`frame_of`, :meth:`Kernel.closure`).
    geo : tuple
        :func:`geometry` of the robot.

    Returns
    -------
    fac : tuple or None
        For :func:`solve1`; None when a block is exactly singular.
    bound : float
        An upper bound of the unit-free condition number of ``N_s``
        (:func:`~p3rlib.kinematics.davies.condition_number` with the robot's
        length), ``inf`` when a block is exactly singular.

    Examples
    --------
    >>> from p3rlib.p3r.robot import P3R
    >>> robot = P3R()
    >>> q = robot.configuration([0.5, 1.2, -2.0, 1.5])
    >>> _, bound = factor1(frame_of(robot, q), geometry(robot))
    >>> cond = robot.model(1).check(robot.model(1).split(robot.network_matrix(q))[1])
    >>> bool(cond <= bound < 20 * cond)
    True
    """
    qA, cx, cy, dx, dy, u0, u1, ex, ey, _, _ = frame
    L1, L2, ox, oy, L = geo
    # circuit 1, moments about the wrist D: the rows (vx - d_y w) and (vy + d_x w)
    # hold B with (-d_y, d_x - q_A) and C with (c_y - d_y, d_x - c_x), D not at all
    Cy, Cx = cy - dy, dx - cx
    det1 = dy * (cx - dx) + Cy * (qA - dx)           # = L1 L2 sin(q_C)
    a, b = ey - oy, ex - ox                          # e - o = rho u
    rho = u0 * b + u1 * a                            # circuit 2's determinant is -rho
    try:
        i1, i2 = 1.0 / det1, -1.0 / rho
    except ZeroDivisionError:  # (arrays give inf, and an infinite bound)
        return None, math.inf
    big = max if type(qA) is float else _maximum
    m11, m12, m21, m22 = Cx * i1, -Cy * i1, (qA - dx) * i1, -dy * i1
    n11, n12, n21, n22 = b * i2, a * i2, u1 * i2, -u0 * i2
    fac = (qA, dx, dy, ox, oy, m11, m12, m21, m22, n11, n12, n21, n22)
    # the bound (module docstring): column sums of |N_s^-1|, B driving circuit 2 by W
    iL, P, O, m, L12 = 1.0 / L, abs(qA), abs(ox) + abs(oy), abs(a) + abs(b), L1 + L2
    G = (2.0 + m * iL) * abs(i2)
    W = 2.0 + (P + O) * G
    inv = big(1.0 + (L2 * (P + L12) * (W + 1.0) + 2.0 * L12 * P) * abs(i1),
              L * (L2 * W + L12 + L1) * abs(i1), 1.0 + O * G, L * G)
    return fac, _norm(P, m, O, L12, iL, big) * inv


def _norm(P, m, O, L12, iL, big=max) -> float:
    """A bound of ``||M||_1``, the largest scaled column sum of ``|N_s|``: every point of
    the robot is within ``|q_A| + sqrt(2) (L1 + L2)`` (1-norm) of the origin, every point
    of the collision chain within ``|o| + |e - o|``; ``B`` sits in both circuits."""
    return big(2.0 + 2.0 * P * iL, 1.0 + (P + _SQRT2 * L12) * iL, 1.0 + (O + m) * iL)


def _maximum(*values):
    """``max`` elementwise, for factors of many configurations at once (numpy arrays)."""
    out = values[0]
    for v in values[1:]:
        out = np.maximum(out, v)
    return out


def solve1(fac, e0: float, e1: float, e2: float, e3: float, e4: float, e5: float):
    """``N_s^-1 e`` for model 1: the secondaries ``B C D rz1 pr rz2``.

    ``fac`` from :func:`factor1`; ``e`` is a residual of the six rows of ``N``.

    Examples
    --------
    >>> from p3rlib.p3r.robot import P3R
    >>> robot = P3R()
    >>> q = robot.configuration([0.5, 1.2, -2.0, 1.5])
    >>> fac, _ = factor1(frame_of(robot, q), geometry(robot))
    >>> e = (0.1, -0.2, 0.3, 0.05, 0.4, -0.6)
    >>> N_s = robot.model(1).split(robot.network_matrix(q))[1]
    >>> bool(np.allclose(solve1(fac, *e), np.linalg.solve(N_s, e), rtol=0, atol=1e-13))
    True
    """
    qA, dx, dy, ox, oy, m11, m12, m21, m22, n11, n12, n21, n22 = fac
    g1, g2 = e1 - dy * e0, e2 + dx * e0              # moments about the wrist
    xB = m11 * g1 + m12 * g2
    xC = m21 * g1 + m22 * g2
    f0, f2 = e3 - xB, e5 + qA * xB                   # circuit 2, B known
    h1, h2 = e4 - oy * f0, f2 + ox * f0              # rz1 = -f0 - rz2 put in
    x2 = n21 * h1 + n22 * h2
    return xB, xC, e0 - xB - xC, -f0 - x2, n11 * h1 + n12 * h2, x2


def factor2(frame, geo):
    """Model 2's ``N_s`` in closed form: the coefficients of :func:`solve2`, and a bound.

    Arguments and results as :func:`factor1`.

    Examples
    --------
    >>> from p3rlib.p3r.robot import P3R
    >>> robot = P3R()
    >>> q = robot.configuration([0.5, 1.2, -2.0, 1.5])
    >>> _, bound = factor2(frame_of(robot, q), geometry(robot))
    >>> cond = robot.model(2).check(robot.model(2).split(robot.network_matrix(q))[1])
    >>> bool(cond <= bound < 20 * cond)
    True
    """
    qA, cx, cy, dx, dy, u0, u1, ex, ey, _, _ = frame
    L1, L2, ox, oy, L = geo
    Cy, Cx = cy - dy, dx - cx
    det1 = dy * (cx - dx) + Cy * (qA - dx)
    a, b = ey - oy, ex - ox
    # circuit 1 along link 2 and circuit 2 along u leave two equations in (A, B):
    # [[Cx, det1], [-b, det2]] (x_A, x_B) = (beta1, beta2)
    det2 = b * ey - a * (ex - qA)
    K = Cx * det2 + b * det1
    try:  # 1/K, 1/L2^2, 1/rho^2
        iK, iq1, iq2 = 1.0 / K, 1.0 / (Cy * Cy + Cx * Cx), 1.0 / (a * a + b * b)
    except ZeroDivisionError:  # (arrays give inf, and an infinite bound)
        return None, math.inf
    big = max if type(qA) is float else _maximum
    kA1, kA2, kB1, kB2 = det2 * iK, -det1 * iK, b * iK, Cx * iK
    # then C from circuit 1 and rz1 from circuit 2 (least squares of two exact rows):
    # x_C = cA x_A + cB x_B + (Cy g1 + Cx g2) iq1, x_1 = dA x_A + dB x_B + (a k1 - b k2) iq2
    cA, cB = -Cy * iq1, (Cy * dy - Cx * (dx - qA)) * iq1
    dA, dB = -a * iq2, (a * ey + b * (ex - qA)) * iq2
    fac = (qA, dx, dy, ex, ey, Cx, Cy, a, b, kA1, kA2, kB1, kB2, cA, cB, dA, dB, iq1, iq2)
    # the bound (module docstring): every secondary rate is bounded through x_A, x_B
    iL, m = 1.0 / L, abs(a) + abs(b)
    al = iL + 2.0 * (abs(cA) + abs(dA))
    be = 3.0 + 2.0 * (abs(cB) + abs(dB))
    inv = 1.0 + big(
        (abs(Cx) + abs(Cy)) * (al * abs(kA1) + be * abs(kB1) + 2.0 * iq1)
        * big(L, abs(dx) + abs(dy)),
        m * (al * abs(kA2) + be * abs(kB2) + 2.0 * iq2) * big(L, abs(ex) + abs(ey)))
    return fac, _norm(abs(qA), m, abs(ox) + abs(oy), L1 + L2, iL, big) * inv


def solve2(fac, e0: float, e1: float, e2: float, e3: float, e4: float, e5: float):
    """``N_s^-1 e`` for model 2: the secondaries ``A B C D rz1 rz2``.

    ``fac`` from :func:`factor2`; ``e`` is a residual of the six rows of ``N``.

    Examples
    --------
    >>> from p3rlib.p3r.robot import P3R
    >>> robot = P3R()
    >>> q = robot.configuration([0.5, 1.2, -2.0, 1.5])
    >>> fac, _ = factor2(frame_of(robot, q), geometry(robot))
    >>> e = (0.1, -0.2, 0.3, 0.05, 0.4, -0.6)
    >>> N_s = robot.model(2).split(robot.network_matrix(q))[1]
    >>> bool(np.allclose(solve2(fac, *e), np.linalg.solve(N_s, e), rtol=0, atol=1e-13))
    True
    """
    qA, dx, dy, ex, ey, Cx, Cy, a, b, kA1, kA2, kB1, kB2, cA, cB, dA, dB, iq1, iq2 = fac
    g1, g2 = e1 - dy * e0, e2 + dx * e0              # moments about the wrist
    k1, k2 = e4 - ey * e3, e5 + ex * e3              # moments about the elbow
    be1 = Cx * g1 - Cy * g2                          # along link 2: C drops out
    be2 = -b * k1 - a * k2                           # along u: rz1 drops out
    xA = kA1 * be1 + kA2 * be2
    xB = kB1 * be1 + kB2 * be2
    xC = cA * xA + cB * xB + (Cy * g1 + Cx * g2) * iq1
    x1 = dA * xA + dB * xB + (a * k1 - b * k2) * iq2
    return xA, xB, xC, e0 - xB - xC, x1, xB - x1 - e3


class Kernel(Recorded):
    """The backend of :func:`~p3rlib.p3r.simulation.simulate`'s loop: floats, closed-form solves.

    The steps of a :class:`~p3rlib.p3r.simulation.Stepper` written out for the P3R:
    :meth:`begin`, :meth:`rates` and :meth:`step` are what the library's one time
    loop (:func:`~p3rlib.arms.loop.steps`) asks of a backend, :meth:`run` runs that
    loop on it, and :meth:`follow`, :meth:`transition_end` and :meth:`exit_rates` are the pieces
    the matched output quartic (:func:`~p3rlib.arms.loop.matched_quartic`, shared
    with the Stepper) needs. The policy gets it as its ``run``, with ``t``, ``dt``,
    ``q``, ``qd`` and ``monitor`` filled up to the current sample. Anything unusual
    (a model near singular, a closure that does not converge) is handed to a
    Stepper of the same scenario (:attr:`reference`), whose errors and messages are
    the library's.

    Examples
    --------
    >>> from p3rlib.p3r.policy import policy_for
    >>> from p3rlib.p3r.scenario import Scenario
    >>> sc = Scenario(duration=0.3)
    >>> r = Kernel(sc).run(policy_for(sc, "smooth"))
    >>> r.events()[1], bool(r.closure.max() <= 1e-11)
    ((0.276, 'input_transition'), True)
    """

    #: Samples per leap of :meth:`transition_end` (as the Stepper's).
    LEAP = Stepper.LEAP

    #: q, qd and monitor fill from flat lists of floats (Recorded)
    ROWS = False

    #: floats and closed forms, no BLAS: the loop leaves its thread count alone
    #: (:func:`~p3rlib.kinematics.lapack.one_blas_thread` costs about 1 ms, 5 % of a run)
    uses_blas = False

    def __init__(self, sc):
        self.sc = sc
        self.robot = robot = robot_of(sc)
        self.dt = dt = sc.dt
        self.t_out = sc.t_out
        n = sc.n_steps
        # the sample times, the desired poses and their rates: per-sample (phi, x, y)
        # as plain floats, cheap to index; shared by the runs of one path (read only)
        self.t, self.pose, self.P, self.V, self.times = _timeline(sc.trajectory, dt, n)
        self._records(n, 10)
        self._dims = (*robot.links, *robot.obstacle_center, robot.obstacle_radius)
        self._geometry = geometry(robot)  # what factor1 and factor2 need
        self._v_A, self._carriage_step = sc.v_A, sc.v_A * dt  # model 1's imposed motion
        self._adams = adams_weights(dt)
        self.since = 0  # the sample where the rates last jumped (as ArmStepper.since)
        self._profile = (None, 0, [], [])  # see _clearance

    @cached_property
    def reference(self) -> Stepper:
        """The Stepper of the same scenario, built when a step is handed to it."""
        return Stepper(self.sc)

    def matched_quartic(self, q, k: int, start, guess, iterations: int = 25,
                        tol: float = 1e-10, rates=None) -> sw.Transition:
        """:func:`~p3rlib.arms.loop.matched_quartic` with this kernel's float pieces."""
        return matched_quartic(self, q, k, start, guess, iterations, tol, rates)

    # -- the pieces of a step --------------------------------------------------------
    def closure(self, q):
        """Closure error of both circuits at ``q`` and the frame of ``q``.

        The arithmetic of :meth:`~p3rlib.p3r.robot.P3R.closure_tuple`, keeping the
        joint positions it passes through: they are the screws of ``N(q)``.

        Returns
        -------
        err : float
            Largest of the six error components.
        e : tuple of 6 floats
        frame : tuple of 11 floats
            See :func:`factor1` (:func:`frame_of` computes it from scratch).

        Examples
        --------
        >>> from p3rlib.p3r.scenario import Scenario
        >>> kernel = Kernel(Scenario(duration=0.01))
        >>> q = kernel.robot.configuration([0.5, 1.2, -2.0, 1.5])
        >>> err, e, frame = kernel.closure(q.tolist())
        >>> e == kernel.robot.closure_tuple(q), err < 1e-12
        (True, True)
        """
        qA, qB, qC, qD, rz1, pr, rz2, rz, px, py = q
        L1, L2, L3, ox, oy, R = self._dims
        a2 = qB + qC
        a3 = a2 + qD
        cx, cy = qA + L1 * cos(qB), L1 * sin(qB)          # elbow C
        dx, dy = cx + L2 * cos(a2), cy + L2 * sin(a2)     # wrist D
        rho = R + pr
        u0, u1 = cos(rz1), sin(rz1)
        ex, ey = ox + rho * u0, oy + rho * u1             # the elbow, as circuit 2 sees it
        # each circuit's error twist log(T_f T_b^-1) (robot._log_rel, written out):
        # circuit 1, the tool frame against the trajectory chain's end
        w = (a3 - rz + pi) % _TWO_PI - pi
        c, s = cos(w), sin(w)
        vx = dx + L3 * cos(a3) - (c * px - s * py)
        vy = dy + L3 * sin(a3) - (s * px + c * py)
        if abs(w) >= 1e-12:
            c, det = 1 - c, (1 - c) * (1 - c) + s * s
            vx, vy = w * ((s * vx + c * vy) / det), -w * ((c * vx - s * vy) / det)
        # circuit 2, the elbow frame of link 2 against the collision chain's end
        w2 = (qB - (rz1 + rz2) + pi) % _TWO_PI - pi
        c, s = cos(w2), sin(w2)
        vx2 = cx - (c * ex - s * ey)
        vy2 = cy - (s * ex + c * ey)
        if abs(w2) >= 1e-12:
            c, det = 1 - c, (1 - c) * (1 - c) + s * s
            vx2, vy2 = w2 * ((s * vx2 + c * vy2) / det), -w2 * ((c * vx2 - s * vy2) / det)
        e = (w, vx, vy, w2, vx2, vy2)
        # the largest |component|, as max(map(abs, e)) in one call
        return (max(w, -w, vx, -vx, vy, -vy, w2, -w2, vx2, -vx2, vy2, -vy2), e,
                (qA, cx, cy, dx, dy, u0, u1, ex, ey, px, py))

    def rates(self, q, frame, k: int, cond: Condition):
        """Eq. (7) at sample ``k`` for the model of ``cond``, and model 1's clearance rate.

        Returns
        -------
        qd : list of 10 floats
        fac : tuple
            The factor of ``N_s`` (:func:`factor1`, :func:`factor2`), for the chord
            steps of the closure.
        monitor : float
            What :meth:`~p3rlib.p3r.simulation.Stepper.monitor_rate` gives.
        """
        phid, xd, yd = self.V[k]
        px, py = frame[9], frame[10]
        v_A = self._v_A
        # the imposed rates go to the right-hand side: -N_p qd_p
        if cond.name == sw.MONITORING:
            fac, c = factor1(frame, self._geometry)
            if not c < SURE:
                fac = self._decide(q, k, cond, fac)
            xB, xC, xD, x1, xp, x2 = solve1(fac, phid, xd + py * phid - v_A, yd - px * phid,
                                            0.0, -v_A, 0.0)
            return [v_A, xB, xC, xD, x1, xp, x2, phid, xd, yd], fac, xp
        fac, c = factor2(frame, self._geometry)
        if not c < SURE:
            fac = self._decide(q, k, cond, fac)
        u0, u1 = frame[5], frame[6]
        v = self._clearance(cond, k)[1]
        xA, xB, xC, xD, x1, x2 = solve2(fac, phid, xd + py * phid, yd - px * phid,
                                        0.0, u0 * v, u1 * v)
        qd = [xA, xB, xC, xD, x1, v, x2, phid, xd, yd]
        # the self-motion n: tool still, clearance at unit rate, i.e. the right-hand side
        # (0, 0, 0, 0, u_x, u_y); only its x_A = kA2 beta2 is needed. Model 1 is the
        # member of qd + lam n with the carriage at v_A
        n_A = fac[10] * -(fac[8] * u0 + fac[7] * u1)
        if abs(n_A) < 1e-12:  # model 1 is singular here: the Stepper decides
            qa = np.array(q)
            N = self.robot.network_matrix(qa)
            _, lu = self.reference.solve(qa, k, cond, N)
            return qd, fac, self.reference.monitor_rate(N, lu, np.array(qd), k, cond)
        return qd, fac, v + (v_A - xA) / n_A

    def _clearance(self, cond: Condition, k: int) -> tuple[float, float]:
        """``(cond.clearance_target(t_k), cond.clearance_rate(t_k))``.

        A transition of :data:`_BULK` samples or more is evaluated at all its samples
        at once the first time it is asked for
        (:meth:`~p3rlib.kinematics.polynomials.Polynomial.evaluate`, the same Horner
        arithmetic as the Condition's scalar methods, which cost about a microsecond
        per call); anything else asks the Condition.
        """
        held, k0, targets, rates = self._profile
        if held is not cond:
            tr = cond.transition
            if (tr is None or cond.name == sw.AVOID_COLLISION
                    or tr.duration < _BULK * self.dt):
                return cond.clearance_target(self.times[k]), cond.clearance_rate(self.times[k])
            k0 = max(0, round(tr.t0 / self.dt))
            t = self.t[k0:k0 + round(tr.duration / self.dt) + 3]
            q, rate, _ = tr.polynomial.evaluate(t, clamp=True)
            if tr.kind != "quintic":  # Condition continues the quartic past its end
                q = np.where(t <= tr.t_end, q, tr.polynomial.evaluate(t)[0])
            targets, rates = q.tolist(), rate.tolist()
            self._profile = (cond, k0, targets, rates)
        i = k - k0
        if 0 <= i < len(targets):
            return targets[i], rates[i]
        return cond.clearance_target(self.times[k]), cond.clearance_rate(self.times[k])

    def _decide(self, q, k, cond, fac):
        """Near the limit the library's own test decides: it raises with its message,
        or the step goes on with ``fac``."""
        self.reference.solve(np.array(q), k, cond)
        if fac is None:  # pragma: no cover - a block exactly singular, but not N_s
            raise SingularNetworkError(math.inf, (), f"model {cond.model} at t = "
                                       f"{self.times[k]:.4f} s")
        return fac

    def step(self, q, qd, k: int, fac, cond: Condition, past=None):
        """The state at ``k + 1``: a step of Eq. (8), primaries on target, closure.

        ``past``: the rates at samples k-3 to k-1, for the fourth-order
        Adams-Bashforth predictor of :meth:`~p3rlib.p3r.simulation.Stepper.advance`;
        ``None`` gives Euler's.

        Returns
        -------
        q, err, frame
            The closed configuration (a new list), its closure error and its frame.
        """
        model = cond.model
        qn = q[:]
        if past is None:
            dt = self.dt
            for i in SECONDARIES[model]:
                qn[i] = q[i] + qd[i] * dt
        else:
            w0, w1, w2, w3 = self._adams
            r0, r1, r2 = past
            for i in SECONDARIES[model]:
                qn[i] = q[i] + (w0 * r0[i] + w1 * r1[i] + w2 * r2[i] + w3 * qd[i])
        qn[7], qn[8], qn[9] = self.P[k + 1]   # the primaries on their targets
        if model == 1:
            qn[0] = q[0] + self._carriage_step
        else:
            qn[5] = self._clearance(cond, k + 1)[0]
        try:
            err, frame = self._close(qn, model, fac)
        except (_HandOver, ValueError, ZeroDivisionError, OverflowError):
            # the Stepper's advance decides: its error chain, errors and messages
            qa = np.array(q)
            lu = self.reference.solve(qa, k, cond)[1]
            hist = None if past is None else np.array([*past, qd])
            out, _ = self.reference.advance(qa, np.array(qd), k, lu, cond, history=hist)
            qn = out.tolist()
            err, _, frame = self.closure(qn)
        return qn, err, frame

    def _close(self, q, model: int, fac, chord: int = _CHORD):
        """The error virtual chain in place on ``q``: ``chord`` steps with ``fac``, then Newton.

        :func:`~p3rlib.kinematics.closure.close_circuits` with the defaults of
        :meth:`~p3rlib.p3r.robot.P3R.close`.
        """
        s = SECONDARIES[model]
        solve = solve1 if model == 1 else solve2
        for it in range(_MAX_ITER):
            err, e, frame = self.closure(q)
            if err <= _TOL:
                return err, frame
            if it >= chord:  # a full Newton step with N_s at the current q
                fac = (factor1 if model == 1 else factor2)(frame, self._geometry)[0]
                if fac is None:
                    raise _HandOver
            for i, x in zip(s, solve(fac, *e), strict=True):
                q[i] -= x
        err, _, frame = self.closure(q)
        if not err <= _ACCEPT:
            raise _HandOver
        return err, frame

    # -- whole runs ------------------------------------------------------------------
    def start(self) -> list:
        """:func:`~p3rlib.p3r.simulation.initial_configuration` with the kernel's Newton steps.

        The same ring of seeds, damped Newton steps of the error virtual chain,
        tolerances and choice of the elbow, as floats. When no seed closes, or the
        start is inside the clearance limit, the library's function runs and raises
        its error.

        Examples
        --------
        >>> from p3rlib.p3r.scenario import Scenario
        >>> sc = Scenario()
        >>> q = Kernel(sc).start()
        >>> bool(np.abs(np.array(q) - initial_configuration(sc)).max() < 1e-12)
        True
        """
        sc = self.sc
        x, y, phi = (float(v) for v in sc.trajectory.pose(0.0))
        L1, _, _, ox, oy, R = self._dims
        qA = float(sc.q_A0)
        found = []  # (elbow x, elbow y, q) of each elbow solution
        for qb, qc in _SEEDS:
            if len(found) == 2:  # both elbow solutions are known
                break
            cx, cy = qA + L1 * cos(qb), L1 * sin(qb)   # P3R.configuration's virtual joints
            rz1 = math.atan2(cy - oy, cx - ox)
            q = [qA, qb, qc, phi - qb - qc, rz1, math.hypot(cx - ox, cy - oy) - R,
                 (qb - rz1 + pi) % _TWO_PI - pi, phi, x, y]
            try:  # damped far away; a seed that does not close is dropped
                if not self._damped_newton(q):
                    continue
            except (ValueError, ZeroDivisionError, OverflowError):
                continue
            cx, cy = qA + L1 * cos(q[1]), L1 * sin(q[1])
            if all(max(abs(fx - cx), abs(fy - cy)) > 1e-6 for fx, fy, _ in found):
                found.append((cx, cy, q))
        if not found:
            return initial_configuration(sc).tolist()  # raises: out of reach
        heights = [f[1] for f in found]
        q = found[heights.index(max(heights) if sc.elbow == "up" else min(heights))][2]
        for i in (1, 2, 3, 4, 6):
            q[i] = (q[i] + pi) % _TWO_PI - pi
        q[7] = phi
        if q[5] <= sc.clearance_limit:
            return initial_configuration(sc).tolist()  # raises: inside the limit
        return q

    def _damped_newton(self, q) -> bool:
        """``P3R.close(q, 1, tol=1e-13, max_iter=40, accept=1e-11, chord_steps=0,
        max_step=0.5)`` of :func:`~p3rlib.p3r.simulation.initial_configuration`."""
        for _ in range(40):
            err, e, frame = self.closure(q)
            if err <= 1e-13:
                return True
            fac = factor1(frame, self._geometry)[0]
            if fac is None:
                return False
            dq = solve1(fac, *e)
            scale = max(1.0, max(map(abs, dq)) / 0.5)
            for i, d in zip(SECONDARIES[1], dq, strict=True):
                q[i] -= d / scale
        return self.closure(q)[0] <= 1e-11

    def begin(self, q0=None):
        """The start of the loop (:func:`~p3rlib.arms.loop.steps`): the state as a list
        (default :meth:`start`), its closure error and its frame."""
        q = self.start() if q0 is None else [float(x) for x in q0]
        self._restart()
        err, _, frame = self.closure(q)
        return q, err, frame

    def run(self, policy: SwitchingPolicy, q0=None) -> Result:
        """The loop of :func:`~p3rlib.p3r.simulation.simulate` for ``policy``: the one time
        loop (:func:`~p3rlib.arms.loop.time_loop`) with this kernel as its backend.

        ``q0``: the start configuration (default :meth:`start`).
        """
        return _result(self, policy.method, *time_loop(self, policy, q0))

    def follow(self, q, k: int, cond: Condition, rates=None):
        """:meth:`Stepper.follow <p3rlib.p3r.simulation.Stepper.follow>` in floats.

        Returns ``(q, k)`` at the end, ``q`` as a numpy array.
        """
        q, k = self._follow([float(x) for x in q], k, cond, rates)
        return np.array(q), k

    def _follow(self, q, k, cond, rates):
        t, end = self.times, cond.transition.t_end
        past = None if rates is None else [[float(x) for x in r] for r in rates]
        _, _, frame = self.closure(q)
        while t[k] < end - sw.END_TOL and k < len(t) - 1:
            qd, fac, _ = self.rates(q, frame, k, cond)
            q, _, frame = self.step(q, qd, k, fac, cond, past)
            if past is not None:
                past = [past[1], past[2], qd]
            k += 1
        return q, k

    # -- the matched output quartic's pieces (Stepper.matched_quartic), in floats ------
    def transition_end(self, q, k, cond, rates, end):
        """:meth:`ArmStepper.transition_end <p3rlib.arms.loop.ArmStepper.transition_end>`
        in floats (the matched quartic's end states)."""
        t, last = self.times, len(self.times) - 1
        try:
            if end is not None:
                qe, ke = list(end[0]), end[1]
                qe[5] = cond.clearance_target(t[ke])
                self._close(qe, 2, None, chord=0)  # as P3R.close(q, 2): Newton steps
                return qe, ke
            kf = k
            while t[kf] < cond.transition.t_end - sw.END_TOL and kf < last:
                kf += 1
            qe, ki = [float(x) for x in q], k
            _, _, frame = self.closure(qe)
            while ki < kf:
                k1 = min(ki + self.LEAP, kf)
                qd, _, _ = self.rates(qe, frame, ki, cond)
                h = t[k1] - t[ki]
                qe = [x + v * h for x, v in zip(qe, qd, strict=True)]
                qe[7], qe[8], qe[9] = self.P[k1]
                qe[5] = cond.clearance_target(t[k1])
                _, frame = self._close(qe, 2, None, chord=0)
                ki = k1
            return qe, kf
        except (_HandOver, ValueError, ZeroDivisionError, OverflowError):
            return self._follow([float(x) for x in q], k, cond, rates)

    def exit_rates(self, q, k):
        """:meth:`ArmStepper.exit_rates <p3rlib.arms.loop.ArmStepper.exit_rates>` in
        floats: model 1's clearance rate at sample ``k`` and one model-1 step later."""
        _, _, frame = self.closure(q)
        r0, fac, _ = self.rates(q, frame, k, MONITORING)
        q1, _, frame = self.step(q, r0, k, fac, MONITORING)
        return r0[5], self.rates(q1, frame, k + 1, MONITORING)[0][5]

