"""Many runs of the time loop at once: a lock-step engine over stacked arrays.

:func:`p3rlib.p3r.simulation.simulate` runs one scenario; a sweep runs thousands
that differ only in their numbers (transition time, speed, start pose, obstacle).
:func:`simulate_batch` advances a batch of them together, one sample ``k`` per
pass, with every per-step quantity stacked over the runs:

* the screws of the network matrix ``N`` of Eq. (9) (the kernel's *frame*), one
  array per number, over the runs;
* each run's ``N_s`` (model 1 or model 2, whichever is in force for that run) in
  the closed form of :mod:`p3rlib.p3r.kernel`: its factor and a bound of its
  unit-free condition number;
* the rates of Eq. (7), model 1's clearance rate (the exit test), the step of
  Eq. (8) with the same Adams-Bashforth predictor, and the Newton iteration of
  the error virtual chain (chord steps with the factor of ``N_s``, then full
  steps), run until every run's closure error is below the same tolerance.

Every run's samples lie one after the other in flat arrays, and a pass gathers and
scatters one row of each active run.

The switching itself stays per run and is the library's own: a vectorized test
picks the runs whose condition *may* change at ``t_k`` (monitoring and
approaching at or near the limit, avoid collision with model 1 moving away, a
transition at its end) and only those call the policy's ``next``
(:mod:`p3rlib.p3r.policy`), with a :class:`~p3rlib.p3r.simulation.Stepper` of
their own whose arrays are views of the batch's. A run that fails, or any rare
case (a singular model, a Newton iteration that does not converge, the matched
output quartic's fixed point), is handed to that same serial code, so errors and
messages are exactly those of :func:`~p3rlib.p3r.simulation.simulate`.
A run whose matched-quartic candidate has ended stands still for up to
``_Batch.PROBE_WAIT`` passes, so that the fixed points of the runs ending a few
passes apart go through the driver together (fewer, larger calls; the same numbers).

Runs are independent, so a list of scenarios can be cut into chunks anywhere:
:func:`simulate_batch` works through ``chunk`` runs at a time, and a caller with
a cluster can hand chunks to any executor (``concurrent.futures``, Dask) and
concatenate the lists.
"""

from __future__ import annotations

import gc
import math
from collections.abc import Callable, Sequence
from types import SimpleNamespace

import numpy as np

from ..arms.batch import _ConditionRows, simulate_arm_batch
from ..arms.loop import ArmScenario
from ..arms.policy import next_deferring_matched
from ..kinematics.closure import close_many
from ..kinematics.integration import STEP_CLOSURE, adams_ready, adams_weights, check_steps
from ..kinematics.lapack import one_blas_thread
from ..kinematics.screws import check_count, check_progress
from . import kernel
from . import switching as sw
from .policy import AbruptPolicy, Condition, SmoothPolicy, SwitchingPolicy, policy_for
from .robot import JOINTS
from .scenario import load_scenario
from .simulation import METHODS, _result, initial_configuration, robot_of, simulate
from .stepper import REVOLUTE

__all__ = ["simulate_batch", "BATCH_SIZE", "MIN_BATCH"]

#: Runs advanced together by default: large enough that numpy's per-call cost is
#: spread thin, small enough that a chunk's arrays stay a few tens of MB.
BATCH_SIZE = 512
#: Below this many runs a chunk goes through the serial float kernel run by run: a
#: pass of the lock-step loop costs some 0.2 ms of numpy calls whatever the number of
#: runs, which pays off only from about 200 runs on (on the development machine:
#: 0.83x at 128 runs, 1.23x at 256, 1.63x at 512; ``benchmarks/bench_sweep.py
#: --crossover``).
MIN_BATCH = 256

_I = {n: i for i, n in enumerate(JOINTS)}
_A, _PR, _RZ, _PX, _PY = (_I[n] for n in ("A", "pr", "rz", "px", "py"))
_MON, _OUT = sw.CODES[sw.MONITORING], sw.CODES[sw.OUTPUT_TRANSITION]
# the step's closure settings (kinematics.integration: one set for every engine)
_TOL, _MAX_ITER, _ACCEPT, _CHORD = STEP_CLOSURE


class _Batch(_ConditionRows):
    """The stacked state of ``m`` runs and the per-step work on any subset of them.

    Each run has its own sample index ``K[i]``: all runs start together, but the
    matched output quartic sends a run back to the start of its transition for
    every candidate end (the fixed point of
    :func:`~p3rlib.p3r.switching.matched_end_iterates`), while the others go on.
    """

    PROBE_WAIT = 30  # (the runs of a sweep end their candidates a few passes apart)

    def __init__(self, scenarios, policies, progress: Callable[[int], None] | None):
        self.m = m = len(scenarios)
        self.scs, self.policies = scenarios, policies
        self.robots = robots = [robot_of(sc) for sc in scenarios]
        self.n = np.array([sc.n_steps for sc in scenarios])
        self.dt = np.array([sc.dt for sc in scenarios])
        self.v_A = np.array([sc.v_A for sc in scenarios])
        self.limit = np.array([sc.clearance_limit for sc in scenarios])
        self.L = np.array([r.links for r in robots])
        self.O = np.array([r.obstacle_center for r in robots])
        self.R = np.array([r.obstacle_radius for r in robots])
        # the same, one array per number: a gather of a 1-D array is the cheapest
        self.L1, self.L2, self.L3 = self.L.T.copy()
        self.Ox, self.Oy = self.O.T.copy()
        # the constants of the kernel's closed forms, one array each (kernel.geometry)
        self.geo = tuple(np.array(g) for g in zip(*(kernel.geometry(r) for r in robots),
                                                  strict=True))
        # Every run's samples, one after the other in flat arrays (a run takes its own
        # length, not the longest: a sweep's runs span four times in duration, and
        # half the memory is half the page faults): run i's rows start at row0[i].
        # Each pass reads and writes one sample of every active run, at rows
        # ``row0[idx] + K``: one index array on the first axis, numpy's cheapest
        # gather and scatter (two index arrays cost three to four times as much).
        ends = np.cumsum(self.n)
        self.row0 = ends - self.n
        total = int(ends[-1])
        self._Q, self._QD = _zeros((total, 10)), _zeros((total, 10))
        self._MON, self._closure = _zeros(total), _zeros(total)
        self._codes = _zeros(total, dtype=np.int8)
        # ... and each run's own views of them, (n_i, 10) or (n_i,)
        cut = self.row0[1:].tolist()
        self.Q, self.QD = np.split(self._Q, cut), np.split(self._QD, cut)
        self.MON, self.codes = np.split(self._MON, cut), np.split(self._codes, cut)
        self.closure = np.split(self._closure, cut)
        # The desired (phi, x, y) and their rates per sample, once per path: a sweep's
        # runs share a few (each speed one), sampled once; run i's at prow0[i]
        self.t, self.pose, self.views = [], [], []
        paths: dict = {}
        P, V, self.prow0 = [], [], np.empty(m, dtype=int)
        for i, sc in enumerate(scenarios):
            n = sc.n_steps
            key = (sc.trajectory, sc.dt, n)
            if key not in paths:
                t = np.arange(n) * sc.dt  # as Stepper.t
                pose = sc.trajectory.pose(t)
                for a in (t, pose):
                    a.flags.writeable = False  # shared by the runs of the path
                P.append(pose[[2, 0, 1]].T)
                V.append(sc.trajectory.velocity(t)[[2, 0, 1]].T)
                paths[key] = t, pose, sum(len(x) for x in P) - n
            t, pose, self.prow0[i] = paths[key]
            self.t.append(t)
            self.pose.append(pose)
            # what the built-in policies read of a run: its times and its arrays so far
            self.views.append(SimpleNamespace(sc=sc, t=t, dt=sc.dt, qd=self.QD[i],
                                              monitor=self.MON[i]))
        # (C order: the rows are gathered; a gather from a Fortran-ordered array of
        # transposed samples costs forty times as much)
        self._P, self._V = (np.ascontiguousarray(np.concatenate(x)) for x in (P, V))
        self._steppers: dict[int, kernel.Kernel] = {}
        self.init_rows(policies)
        self.errors: dict[int, Exception] = {}
        self.progress = progress
        self.euler = np.zeros(m, dtype=bool)  # Stepper.follow without a rate history
        self.known = all(type(p) in (AbruptPolicy, SmoothPolicy) for p in policies)

    def stepper(self, i: int) -> kernel.Kernel:
        """Run ``i``'s serial loop (a :class:`~p3rlib.p3r.kernel.Kernel`, a Stepper made
        on first use; its arrays are views of the batch's)."""
        st = self._steppers.get(i)
        if st is None:
            st = self._steppers[i] = kernel.Kernel(self.scs[i])
            st.q, st.qd, st.monitor = self.Q[i], self.QD[i], self.MON[i]
        return st

    def reference(self, i: int):
        """The serial code that decides run ``i``'s rare cases: the Stepper methods
        ``solve``, ``monitor_rate`` and ``advance`` (the kernel's reference Stepper, or
        the kernel itself where it is one)."""
        st = self.stepper(i)
        return getattr(st, "reference", st)

    # -- kinematics of many configurations at once ------------------------------------
    # A pass holds its configurations and rates component-major, ``q[c]`` the array of
    # joint ``c`` over the runs (shape (10, k)): every formula below works on whole
    # rows, and a row is written or read without stacking columns (``column_stack``
    # and a reduction along the short axis cost ten to fifty times an addition).
    def frame(self, idx, q):
        """The kernel's frame of each configuration (:func:`p3rlib.p3r.kernel.frame_of`).

        ``q``: the configurations, component-major (10, k). The carriage, elbow,
        wrist, the collision chain's direction and elbow, and the trajectory chain's
        tool point: the screws of ``N(q)``, 11 arrays.
        """
        L1, L2, ox, oy, _ = (g[idx] for g in self.geo)
        qA, qB, qC = q[0], q[1], q[2]
        cx, cy = qA + L1 * np.cos(qB), L1 * np.sin(qB)
        a2 = qB + qC
        u0, u1 = np.cos(q[4]), np.sin(q[4])
        rho = self.R[idx] + q[5]
        return (qA, cx, cy, cx + L2 * np.cos(a2), cy + L2 * np.sin(a2), u0, u1,
                ox + rho * u0, oy + rho * u1, q[8], q[9])

    def closure_error(self, idx, q):
        """The error-chain twists of both circuits (P3R.closure_tuple) and their size.

        ``q``: component-major (10, k). Returns ``(err, e)``: the largest component
        of each run's error, and the six components (a tuple of arrays).
        """
        qA, qB, qC, qD, rz1, pr, rz2, rz, px, py = q
        L1, L2, L3 = self.L1[idx], self.L2[idx], self.L3[idx]
        # (the robot's sums and products in its order, into buffers: ``out=``)
        a2 = np.add(qB, qC)
        a3 = np.add(a2, qD)
        cx = np.cos(qB)
        cx *= L1
        cx += qA  # qA + L1 cos(qB)
        cy = np.sin(qB)
        cy *= L1
        t = np.cos(a2)
        t *= L2
        tx = np.add(cx, t)
        np.cos(a3, out=t)
        t *= L3
        tx += t  # cx + L2 cos(a2) + L3 cos(a3)
        np.sin(a2, out=t)
        t *= L2
        ty = np.add(cy, t)
        np.sin(a3, out=t)
        t *= L3
        ty += t
        rho = np.add(self.R[idx], pr)
        ex = np.cos(rz1)
        ex *= rho
        ex += self.Ox[idx]  # Ox + rho cos(rz1)
        ey = np.sin(rz1)
        ey *= rho
        ey += self.Oy[idx]
        e = (*_log_rel(tx, ty, a3, px, py, rz), *_log_rel(cx, cy, qB, ex, ey, rz1 + rz2))
        err = np.abs(e[0])
        for x in e[1:]:  # max(|e|) over the six, NaN-propagating as ndarray.max
            np.maximum(err, np.abs(x, out=t), out=err)
        return err, e

    # -- the pieces of one step -----------------------------------------------------
    def rates(self, idx, K, prow, fr, model):
        """Eq. (7) for the runs ``idx`` at their samples ``K``, with the kernel's closed forms.

        :meth:`p3rlib.p3r.kernel.Kernel.rates` on arrays: each run's ``N_s`` is
        factored in closed form (:func:`~p3rlib.p3r.kernel.factor1`,
        :func:`~p3rlib.p3r.kernel.factor2`), the rates and model 1's clearance rate
        (the exit test) follow from it. ``prow``: the runs' rows of their paths
        (``prow0[idx] + K``).

        Returns
        -------
        qd : numpy.ndarray, shape (10, k)
            Component-major.
        monitor : numpy.ndarray, shape (k,)
            NaN where model 1 is singular (the serial fallback decides).
        factors : dict
            ``{model: array of shape (F, k)}``: each run's factor (the F values of
            :func:`~p3rlib.p3r.kernel.factor1` or :func:`~p3rlib.p3r.kernel.factor2`)
            sits in the column of its position, in the array of its model (for the
            closure's chord steps).
        near : numpy.ndarray of bool
            Runs whose bound of the condition number reached the limit: the library's
            own test decides for them.
        """
        m = len(idx)
        qd, mon = np.empty((10, m)), np.empty(m)
        near = np.empty(m, dtype=bool)
        factors = {}
        V = self._V.take(prow, axis=0).T  # (phi, x, y) rates, component-major
        for w in (1, 2):
            pos = np.flatnonzero(model == w)
            if not pos.size:
                continue
            every = pos.size == m  # one model for all: no gathers, no scatters
            sel = slice(None) if every else pos
            f = fr if every else [a[pos] for a in fr]
            ids = idx[sel]
            geo = [g[ids] for g in self.geo]
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                fac, bound = (kernel.factor1 if w == 1 else kernel.factor2)(f, geo)
                near[sel] = ~(bound < kernel.SURE)
                phid, xd, yd = V[0, sel], V[1, sel], V[2, sel]
                px, py = f[9], f[10]
                v_A = self.v_A[ids]
                # the imposed rates on the right-hand side: -N_p qd_p
                if w == 1:
                    xB, xC, xD, x1, xp, x2 = kernel.solve1(fac, phid, xd + py * phid - v_A,
                                                           yd - px * phid, 0.0, -v_A, 0.0)
                    qd[:, sel] = (v_A, xB, xC, xD, x1, xp, x2, phid, xd, yd)
                    mon[sel] = xp
                else:
                    u0, u1 = f[5], f[6]
                    v = self.clearance_rate(ids, K[sel] * self.dt[ids])
                    xA, xB, xC, xD, x1, x2 = kernel.solve2(fac, phid, xd + py * phid,
                                                           yd - px * phid, 0.0, u0 * v, u1 * v)
                    qd[:, sel] = (xA, xB, xC, xD, x1, v, x2, phid, xd, yd)
                    # the self-motion's carriage rate (Kernel.rates)
                    n_A = fac[10] * -(fac[8] * u0 + fac[7] * u1)
                    mon[sel] = np.where(np.abs(n_A) < 1e-12, np.nan, v + (v_A - xA) / n_A)
            if every:
                factors[w] = np.array(fac)
            else:
                full = np.empty((len(fac), m))
                full[:, pos] = fac
                factors[w] = full
        return qd, mon, factors, near

    def may_switch(self, idx, K, q, mon):
        """:meth:`may_switch_rows` for the runs ``idx`` at their configurations ``q``,
        component-major (10, k); every run where a policy is not the library's."""
        if not self.known:
            return np.ones(len(idx), dtype=bool)
        dt = self.dt[idx]
        before = (self._QD[self.row0[idx] + np.maximum(K - 1, 0), _PR]
                  if self.anticipate[idx].any() else None)
        return self.may_switch_rows(idx, K, mon, q[_PR], before, K * dt, dt)

    def fail(self, i, error: Exception) -> None:
        self.errors[i] = error
        self.active[i] = False
        if self.progress is not None:
            self.progress(1)

    def next_condition(self, i: int, k: int, monitor_rate: float) -> Condition:
        """The policy's condition for run ``i`` at sample ``k``.

        The matched output quartic is not solved here: the run starts its fixed
        point iteration instead (the first candidate quartic), and
        :meth:`probe_ends` takes it on when the candidate's transition has run.
        """
        policy, cond, q = self.policies[i], self.conds[i], self.Q[i][k]
        if not self.known:
            st = self.stepper(i)
            st.since = int(self.since[i])  # (its matched quartic reads the model's start)
            return policy.next(cond, k, q, monitor_rate, st)
        cond, probe = next_deferring_matched(policy, cond, k, q, monitor_rate, self.views[i])
        if probe is not None:
            self.start_probe(i, k, probe)
            # Stepper.follow has no rate history before four samples after the last jump
            self.euler[i] = not adams_ready(k, self.since[i])
        return cond

    # the hooks of the matched quartic's driver (_ConditionRows.probe_ends)
    def end_probe(self, i: int) -> None:
        super().end_probe(i)
        self.euler[i] = False

    def run_t(self, i: int) -> np.ndarray:
        return self.t[i]

    def run_dt(self, i: int) -> float:
        return float(self.dt[i])

    def restarted(self, i: int) -> None:
        pass

    def move_coordinate(self, i: int, q, value: float) -> None:
        q[_PR] = value

    def probe_lost(self, i: int, k: int, q):
        """The kernel's own exit rates where the batch's are not to be trusted."""
        try:
            return self.stepper(i).exit_rates(q.tolist(), k)
        except ValueError as e:
            self.fail(i, e)
            return None

    def probe_failed(self, i: int, error: Exception) -> None:
        self.fail(i, error)

    def decide_failed(self, i: int, error: Exception) -> None:
        self.fail(i, error)

    def reclose_many(self, idx, Q) -> np.ndarray:
        """Model 2's closure of the states ``Q`` (rows), in place; which converged."""
        q = Q.T.copy()
        with np.errstate(invalid="ignore", over="ignore"):
            err, e = self.closure_error(idx, q)
        ok = np.isfinite(err)
        pos = np.flatnonzero(~(err <= _TOL))
        if pos.size:
            self.close(idx, q, err, ok, pos, np.full(len(idx), 2), None,
                       tuple(x[pos] for x in e))
        Q[:] = q.T
        return ok

    def exit_rates_many(self, idx, K, q):
        """The kernel's ``exit_rates`` of many runs at once (:class:`~p3rlib.p3r.kernel.Kernel`).

        Model 1's clearance rate at ``K`` and one model-1 step later (Euler's, as the
        kernel's, then the closure): the end states of the matched quartic's probes
        (:meth:`probe_ends`). The probes come in bunches (the runs of one speed end
        their candidate transitions together: tens at a time in a sweep's chunk), and
        each costs tens of microseconds in floats. ``q``: the runs' configurations
        (k, 10).

        Returns
        -------
        r0, r1 : numpy.ndarray
        bad : numpy.ndarray of bool
            The runs near the condition limit or whose closure did not converge: the
            kernel hands those over to its Stepper, whose errors and messages are the
            library's (:meth:`probe_lost` asks it).
        """
        prow, fr = self.prow0[idx] + K, self.frame(idx, q.T)
        one = np.ones(len(idx), dtype=int)
        qd, r0, factors, near = self.rates(idx, K, prow, fr, one)
        dt = self.dt[idx]
        q1 = (q + qd.T * dt[:, None]).T.copy()  # (Kernel.step without a past)
        q1[[_RZ, _PX, _PY]] = self._P.take(prow + 1, axis=0).T
        q1[_A] = q[:, _A] + self.v_A[idx] * dt
        with np.errstate(invalid="ignore", over="ignore"):
            err, e = self.closure_error(idx, q1)
        ok = np.ones(len(idx), dtype=bool)
        pos = np.flatnonzero(~(err <= _TOL))
        if pos.size:
            self.close(idx, q1, err, ok, pos, one, factors, tuple(x[pos] for x in e))
        _, r1, _, near1 = self.rates(idx, K + 1, prow + 1, self.frame(idx, q1), one)
        good = ok & ~near & ~near1 & np.isfinite(r0) & np.isfinite(r1)
        return r0, r1, ~good

    # -- one pass of the loop over every active run ---------------------------------
    def step(self) -> None:
        """Every active run does one step from its own sample (but those waiting for
        :meth:`probe_ends`: :meth:`stepping`)."""
        idx = self.stepping()
        if not idx.size:  # (every run left ended or failed in probe_ends)
            return
        K = self.K[idx]
        rows, prow = self.row0[idx] + K, self.prow0[idx] + K  # (the runs' and paths')
        q = self._Q.take(rows, axis=0)  # (k, 10): a row per run
        qc = q.T  # the same, component-major
        model = np.where(self.code[idx] == _MON, 1, 2)
        fr = self.frame(idx, qc)
        qd, mon, factors, near = self.rates(idx, K, prow, fr, model)
        for j in np.flatnonzero(near | np.isnan(mon)).tolist():
            self._serial_check(int(idx[j]), int(K[j]), mon, j)
        live = self.active[idx]
        self._MON[rows[live]] = mon[live]
        changed = self.switch_runs(idx, K, self.may_switch(idx, K, qc, mon), mon, live)
        if changed:
            ch = np.array(changed)
            model[ch] = np.where(self.code[idx[ch]] == _MON, 1, 2)
            qd_c, mon_c, fac_c, near_c = self.rates(idx[ch], K[ch], prow[ch],
                                                    [a[ch] for a in fr], model[ch])
            qd[:, ch] = qd_c
            for w, arrays in fac_c.items():
                if w not in factors:
                    factors[w] = np.empty((len(arrays), len(idx)))
                factors[w][:, ch] = arrays
            for j, c in zip(ch.tolist(), near_c.tolist(), strict=True):
                if c:
                    self._serial_check(int(idx[j]), int(K[j]), None, None)
        live &= self.active[idx]
        if not live.all():
            self._QD[rows[live]] = qd.T[live]
            self._codes[rows[live]] = self.code[idx[live]]
        else:  # (the common case: no gathers of the pass's arrays)
            self._QD[rows] = qd.T
            self._codes[rows] = self.code[idx]
        last = live & (K == self.n[idx] - 1)
        for i in idx[last].tolist():
            self.active[i] = False
            if self.progress is not None:
                self.progress(1)
        go = live & ~last
        if go.all():
            self.advance(idx, K, rows, prow, q, qd, factors, model)
        elif go.any():
            go = np.flatnonzero(go)
            self.advance(idx[go], K[go], rows[go], prow[go], q[go], qd[:, go],
                         {w: f[:, go] for w, f in factors.items()}, model[go])

    def _serial_check(self, i, k, mon, j) -> None:
        """The serial code decides for run ``i`` at sample ``k``.

        Near the condition limit (by the kernel's bound) the library's own test runs:
        Stepper.solve raises its SingularNetworkError, or the step goes on. Where
        model 1 is singular in model 2, Stepper.monitor_rate gives the exit test
        (written into ``mon[j]``).
        """
        st, cond = self.reference(i), self.conds[i]
        qa = self.Q[i][k].copy()
        try:
            N = self.robots[i].network_matrix(qa)
            qd_s, lu = st.solve(qa, k, cond, N)
            if mon is not None and np.isnan(mon[j]):
                mon[j] = st.monitor_rate(N, lu, qd_s, k, cond)
        except ValueError as e:
            self.fail(i, e)

    def advance(self, idx, K, rows, prow, q, qd, factors, model) -> None:
        """Stepper.advance for the runs ``idx``: predictor, primaries on target, closure.

        ``q``: the runs' configurations at ``K`` (k, 10); ``qd``: their rates,
        component-major (10, k); ``rows``, ``prow``: their rows of the flat arrays and
        of their paths.
        """
        dt = self.dt[idx]
        qdr = qd.T  # (k, 10), as q
        adams = adams_ready(K, self.since[idx]) & ~self.euler[idx]
        if adams.all():  # every run past its third sample (the common case)
            q1 = q + self._adams_step(rows, dt, qdr)
        else:
            q1 = q + qdr * dt[:, None]  # Euler's predictor before k = 3
            if adams.any():
                a = np.flatnonzero(adams)
                q1[a] = q[a] + self._adams_step(rows[a], dt[a], qdr[a])
        q1 = q1.T.copy()  # component-major from here on
        q1[[_RZ, _PX, _PY]] = self._P.take(prow + 1, axis=0).T  # the primaries on target
        one = model == 1
        q1[_A] = np.where(one, q[:, _A] + self.v_A[idx] * dt, q1[_A])
        if not one.all():
            q1[_PR] = np.where(one, q1[_PR], self.clearance_target(idx, (K + 1) * dt))
        with np.errstate(invalid="ignore", over="ignore"):
            err, e = self.closure_error(idx, q1)  # most predictions are closed already
        ok = np.ones(len(idx), dtype=bool)
        pos = np.flatnonzero(~(err <= _TOL))
        if pos.size:
            self.close(idx, q1, err, ok, pos, model, factors, tuple(x[pos] for x in e))
        for j in np.flatnonzero(~ok).tolist():  # the serial step: its answer, or its error
            i, k = int(idx[j]), int(K[j])
            st = self.reference(i)
            try:
                qd_j, lu = st.solve(q[j].copy(), k, self.conds[i])
                hist = (None if self.euler[i] or not adams_ready(k, self.since[i])
                        else self.QD[i][k - 3:k + 1].copy())
                q1[:, j], err[j] = st.advance(q[j].copy(), qd_j, k, lu, self.conds[i],
                                              history=hist)
            except ValueError as e:
                self.fail(i, e)
        keep = self.active[idx]
        if keep.all():
            self._Q[rows + 1] = q1.T
            self._closure[rows + 1] = err
            self.K[idx] += 1
        else:
            self._Q[rows[keep] + 1] = q1.T[keep]
            self._closure[rows[keep] + 1] = err[keep]
            self.K[idx[keep]] += 1

    def _adams_step(self, rows, dt, qd):
        """The fourth-order Adams-Bashforth step of runs at their samples ``rows`` (k, 10).

        ``qd``: the rates at those samples (k, 10); the three before are read from
        the run's rates. The rounding of :meth:`p3rlib.p3r.kernel.Kernel.step`:
        ``(dt w) / 24`` for each weight, then the sum from the oldest rate.
        """
        w = adams_weights(dt)
        step = w[:, :1] * self._QD.take(rows - 3, axis=0)
        step += w[:, 1:2] * self._QD.take(rows - 2, axis=0)
        step += w[:, 2:3] * self._QD.take(rows - 1, axis=0)
        step += w[:, 3:] * qd
        return step

    def close(self, idx, q, err, ok, pos, model, factors, e) -> None:
        """The error virtual chain for the runs ``idx[pos]``, in place on ``q``:
        :func:`~p3rlib.kinematics.closure.close_many` with the kernel's closed-form solves.

        ``q``: component-major (10, k); ``model``: each run's model (k,), ``factors``
        as :meth:`rates` gives them (a column per run). ``e``: the six error
        components of the runs ``pos`` now, all above the tolerance. Chord steps with
        the factor of the rates, then full Newton steps with the factor at the current
        configuration; ``err`` gets the closure errors, ``ok`` is cleared where the
        iteration did not converge or a full step did not reduce the error (the serial
        code redoes those steps). The runs of both models iterate together: one
        closure error per iteration, the solves model by model.
        """
        E = np.empty((6, len(idx)))  # each run's error twist, as evaluated last
        E[:, pos] = e

        def evaluate(live):
            err_l, e_l = self.closure_error(idx[live], q[:, live])
            E[:, live] = e_l
            return err_l

        def correct(live, it):
            for w in (1, 2):
                cols = live[model[live] == w]
                if not cols.size:
                    continue
                if factors is None or it >= _CHORD:  # a full step, N_s at the current q
                    ids = idx[cols]
                    factor = kernel.factor1 if w == 1 else kernel.factor2
                    fac = np.array(factor(self.frame(ids, q[:, cols]),
                                          [g[ids] for g in self.geo])[0])
                else:
                    fac = factors[w][:, cols]
                solve = kernel.solve1 if w == 1 else kernel.solve2
                for c, x in zip(kernel.SECONDARIES[w], solve(fac, *E[:, cols]), strict=True):
                    q[c, cols] -= x
            return None

        close_many(pos, err, ok, evaluate, correct, tol=_TOL, max_iter=_MAX_ITER,
                   accept=_ACCEPT, chord=_CHORD if factors is not None else 0)


def _log_rel(fx, fy, fa, bx, by, ba):
    """Planar ``log(T_f T_b^-1)`` of many pose pairs (the robot's ``_log_rel``).

    The same operations in the same order as the robot's, written into a few buffers
    (``out=``) instead of a new array for each.
    """
    w = np.subtract(fa, ba)
    w += math.pi
    w %= 2 * math.pi
    w -= math.pi
    c, s = np.cos(w), np.sin(w)
    t = np.multiply(s, by)
    px = np.multiply(c, bx)
    px -= t
    np.subtract(fx, px, out=px)  # fx - (c bx - s by)
    py = np.multiply(s, bx)
    py += np.multiply(c, by, out=t)
    np.subtract(fy, py, out=py)  # fy - (s bx + c by)
    small = np.abs(w) < 1e-12
    a, b = np.subtract(1.0, c, out=c), s  # (c is not needed again)
    if not small.any():  # (the common case: three selections less)
        det = np.multiply(a, a)
        det += np.multiply(b, b, out=t)
        x = np.multiply(b, px)
        x += np.multiply(a, py, out=t)
        x /= det
        x *= w  # w ((b px + a py) / det)
        y = np.multiply(a, px)
        y -= np.multiply(b, py, out=t)
        y /= det
        y *= w
        return w, x, np.negative(y, out=y)  # -w ((a px - b py) / det)
    det = np.where(small, 1.0, a * a + b * b)
    cx = (a * px - b * py) / det
    cy = (b * px + a * py) / det
    return w, np.where(small, px, w * cy), np.where(small, py, -w * cx)


def simulate_batch(scenarios: Sequence, method="smooth", *, chunk: int = BATCH_SIZE,
                   progress: Callable[[int], None] | None = None,
                   min_batch: int = MIN_BATCH, summary: Callable | None = None) -> list:
    """Simulate many scenarios, ``chunk`` of them in lock-step at a time.

    Parameters
    ----------
    scenarios : sequence
        Anything :func:`~p3rlib.p3r.scenario.load_scenario` accepts, one per run.
        They may differ in every field (duration, dt, geometry, start pose,
        transitions, trigger, output end).
        Or :class:`~p3rlib.arms.loop.ArmScenario` runs of one arm, which the arms'
        batch runs (:func:`~p3rlib.arms.batch.simulate_arm_batch`: one method name,
        ``chunk`` and ``progress``; no ``summary``).
    method : {"abrupt", "smooth"}, SwitchingPolicy, or a sequence of them
        One for all runs, or one per run.
    chunk : int
        Runs advanced together (memory grows with ``chunk`` times the longest run).
    progress : callable, optional
        Called with ``1`` each time a run finishes (e.g. a tqdm bar's ``update``).
    min_batch : int
        A chunk of fewer runs goes through :func:`~p3rlib.p3r.simulation.simulate`
        run by run (the float kernel), which is faster there; 1 always batches.
    summary : callable, optional
        Called with each finished run instead of keeping it; the list holds what it
        returns. A batched run is passed as a namespace of the arrays a
        :class:`~p3rlib.p3r.simulation.Result` has, without the ones derived for every
        joint and sample (``qdd``, ``tool_error``: a sweep needs four columns of
        accelerations): ``scenario``, ``method``, ``t``, ``q``, ``qd``, ``condition``,
        ``monitor_rate``, ``closure`` and ``transitions``. They are views of the
        batch's arrays (copy what you keep). A run of a chunk under ``min_batch`` is
        passed as its Result, which has the same attributes.

    Returns
    -------
    list
        One entry per scenario, in order: its :class:`~p3rlib.p3r.simulation.Result`
        (the same numbers as :func:`~p3rlib.p3r.simulation.simulate` to round-off)
        or what ``summary`` made of it, or the ``ValueError`` the serial run raises
        (an unreachable start, a path leaving the reach, a singular model), with the
        same message.

    Examples
    --------
    >>> from p3rlib.p3r.scenario import Scenario
    >>> from p3rlib.p3r.simulation import simulate
    >>> runs = simulate_batch([Scenario(), Scenario(t_in=0.2)], "smooth", min_batch=1)
    >>> [r.events()[1][0] for r in runs]
    [0.276, 0.276]
    >>> bool(np.abs(runs[0].qd - simulate(Scenario(), "smooth").qd).max() < 1e-9)
    True

    Runs of any arm (ArmScenarios) go to :func:`~p3rlib.arms.batch.simulate_arm_batch`:

    >>> from p3rlib.arms import panda_example
    >>> [r.method for r in simulate_batch([panda_example(dt=0.005)] * 2, "abrupt")]
    ['abrupt', 'abrupt']
    """
    check_count(chunk, "chunk")
    check_count(min_batch, "min_batch")
    check_progress(progress)
    if summary is not None and not callable(summary):
        raise ValueError(f"summary must be a function of a finished run, got "
                         f"{type(summary).__name__}")
    if isinstance(scenarios, (str, bytes, dict)) or not isinstance(scenarios, Sequence):
        raise ValueError("scenarios must be a sequence of scenarios (one per run)")
    arms = [isinstance(s, ArmScenario) for s in scenarios]
    if any(arms):  # any arm: the arms' lock-step batch
        if not all(arms):
            raise ValueError("scenarios must be all P3R scenarios or all ArmScenarios, "
                             "not a mix")
        if summary is not None or not isinstance(method, str):
            raise ValueError("ArmScenarios run with one method name for all runs and "
                             "no summary (p3rlib.arms.simulate_arm_batch)")
        return simulate_arm_batch(scenarios, method, chunk=chunk, progress=progress)
    methods = (list(method) if isinstance(method, (list, tuple)) else [method] * len(scenarios))
    if len(methods) != len(scenarios):
        raise ValueError(f"method must be one method or one per scenario: got {len(methods)} "
                         f"for {len(scenarios)} scenarios")
    for m in methods:
        if not isinstance(m, SwitchingPolicy) and m not in METHODS:
            raise ValueError(f"method must be 'abrupt', 'smooth' or a SwitchingPolicy, "
                             f"got {m!r}")
    scs = [load_scenario(s) for s in scenarios]
    out: list = []
    for lo in range(0, len(scs), chunk):
        part, how = scs[lo:lo + chunk], methods[lo:lo + chunk]
        out.extend(_run_chunk(part, how, progress, summary) if len(part) >= min_batch
                   else _run_serially(part, how, progress, summary))
    return out


def _run_serially(scs, methods, progress, summary) -> list:
    out = []
    for sc, m in zip(scs, methods, strict=True):
        try:
            run = simulate(sc, m)
        except ValueError as e:
            run = e
        else:  # (outside the try: an error of the summary is not the run's)
            if summary is not None:
                run = summary(run)
        out.append(run)
        if progress is not None:
            progress(1)
    return out


def _run_chunk(scs, methods, progress, summary) -> list:
    out: list = [None] * len(scs)
    starts = {}
    ready, pols, where = [], [], []
    for i, (sc, m) in enumerate(zip(scs, methods, strict=True)):
        # the start pose depends on these only (sweeps share it across their runs)
        key = (sc.links, sc.obstacle_center, sc.obstacle_radius, sc.q_A0, sc.elbow,
               sc.clearance_limit, tuple(sc.trajectory.pose(0.0).tolist()))
        if key not in starts:
            try:
                starts[key] = initial_configuration(sc)
            except ValueError as e:
                starts[key] = e
        q0 = starts[key]
        if isinstance(q0, Exception):
            out[i] = q0
            if progress is not None:
                progress(1)
            continue
        ready.append(sc)
        pols.append(m if isinstance(m, SwitchingPolicy) else policy_for(sc, m))
        where.append((i, q0))
    if not ready:
        return out
    b = _Batch(ready, pols, progress)
    for j, (_, q0) in enumerate(where):
        b.Q[j][0] = q0
        b.closure[j][0] = float(np.abs(b.robots[j].closure_error(q0)).max())
    enabled = gc.isenabled()
    gc.disable()  # the loop allocates many short-lived arrays and no cycles
    # a threaded BLAS only waits on itself for the few small products left (the solves
    # are closed forms): one thread (without this, two sweep workers on two cores ran
    # 7x slower here when the batch still inverted its 6 x 6 matrices with LAPACK)
    try:
        with one_blas_thread():
            while b.active.any():
                b.step()
    finally:
        if enabled:
            gc.enable()
    names = np.array(sw.CONDITIONS)
    for j, (i, _) in enumerate(where):
        if j in b.errors:
            out[i] = b.errors[j]
            continue
        if summary is not None:  # the run's own arrays, as the Result would hold them
            try:  # (the step check of _result)
                check_steps(b.t[j], b.Q[j], b.QD[j], REVOLUTE, JOINTS)
            except ValueError as e:
                out[i] = e
                continue
            out[i] = summary(SimpleNamespace(
                scenario=b.scs[j], method=b.policies[j].method, t=b.t[j], q=b.Q[j],
                qd=b.QD[j], condition=names[b.codes[j]], monitor_rate=b.MON[j],
                closure=b.closure[j], transitions=tuple(b.transitions[j])))
            continue
        run = SimpleNamespace(sc=b.scs[j], robot=b.robots[j], t=b.t[j], pose=b.pose[j],
                              q=b.Q[j], qd=b.QD[j], monitor=b.MON[j])
        try:
            out[i] = _result(run, b.policies[j].method, b.codes[j], b.closure[j],
                             tuple(b.transitions[j]))
        except ValueError as e:  # the step check
            out[i] = e
    return out


def _zeros(shape, dtype=float) -> np.ndarray:
    """``np.zeros`` for the large per-sample arrays, allocated by ``np.empty`` and filled.

    ``np.zeros`` asks for pages the kernel zeroes on first touch, one small page at a
    time; ``np.empty`` of a large array gets huge pages (numpy advises them), and the
    fill touches them in one sweep. On the development machine, 200 MB (a sweep
    chunk's arrays) took 0.47 s of page faults from ``np.zeros``, 0.04 s this way.
    """
    out = np.empty(shape, dtype)
    out.fill(0)
    return out
