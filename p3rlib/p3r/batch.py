"""Many runs of the time loop at once: a lock-step engine over stacked arrays.

:func:`p3rlib.p3r.simulation.simulate` runs one scenario; a sweep runs thousands
that differ only in their numbers (transition time, speed, start pose, obstacle).
:func:`simulate_batch` advances a batch of them together, one sample ``k`` per
pass, with every per-step quantity stacked over the runs:

* the screws and the network matrices ``N`` of Eq. (9), shape ``(m, 6, 10)``;
* each run's ``N_s`` (model 1 or model 2, whichever is in force for that run),
  its inverse and its unit-free condition number, shape ``(m, 6, 6)``;
* the rates of Eq. (7), model 1's clearance rate (the exit test), the step of
  Eq. (8) with the same Adams-Bashforth predictor, and the Newton iteration of
  the error virtual chain (chord steps with the inverse of ``N_s``, then full
  steps), run until every run's closure error is below the same tolerance.

The switching itself stays per run and is the library's own: a vectorized test
picks the runs whose condition *may* change at ``t_k`` (monitoring and
approaching at or near the limit, avoid collision with model 1 moving away, a
transition at its end) and only those call the policy's ``next``
(:mod:`p3rlib.p3r.policy`), with a :class:`~p3rlib.p3r.simulation.Stepper` of
their own whose arrays are views of the batch's. A run that fails, or any rare
case (a singular model, a Newton iteration that does not converge, the matched
output quartic's fixed point), is handed to that same serial code, so errors and
messages are exactly those of :func:`~p3rlib.p3r.simulation.simulate`.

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

from ..kinematics.davies import COND_LIMIT
from . import switching as sw
from .policy import MONITORING, AbruptPolicy, Condition, SmoothPolicy, SwitchingPolicy, policy_for
from .robot import JOINTS
from .scenario import load_scenario
from .simulation import METHODS, Stepper, _result, initial_configuration, robot_of

__all__ = ["simulate_batch", "BATCH_SIZE"]

#: Runs advanced together by default: large enough that numpy's per-call cost is
#: spread thin, small enough that a chunk's arrays stay a few tens of MB.
BATCH_SIZE = 256

_I = {n: i for i, n in enumerate(JOINTS)}
_A, _PR, _RZ, _PX, _PY = (_I[n] for n in ("A", "pr", "rz", "px", "py"))
_CODES = {c: i for i, c in enumerate(sw.CONDITIONS)}
_MON, _IN, _AVOID, _OUT = (_CODES[c] for c in sw.CONDITIONS)
_COMPONENTS = np.tile(np.arange(3), 2)
# the Adams-Bashforth weights of Stepper.advance (divided by dt)
_ADAMS = np.array([-9.0, 37.0, -59.0, 55.0]) / 24.0
_TOL, _MAX_ITER, _ACCEPT, _CHORD = 1e-11, 30, 1e-9, 8  # P3R.close's defaults


class _Batch:
    """The stacked state of ``m`` runs and the per-step work on any subset of them.

    Each run has its own sample index ``K[i]``: all runs start together, but the
    matched output quartic sends a run back to the start of its transition for
    every candidate end (the fixed point of
    :func:`~p3rlib.p3r.switching.matched_end_iterates`), while the others go on.
    """

    def __init__(self, scenarios, policies, progress: Callable[[int], None] | None):
        self.m = m = len(scenarios)
        self.scs, self.policies = scenarios, policies
        self.robots = robots = [robot_of(sc) for sc in scenarios]
        self.n = np.array([sc.n_steps for sc in scenarios])
        nmax = int(self.n.max())
        self.dt = np.array([sc.dt for sc in scenarios])
        self.v_A = np.array([sc.v_A for sc in scenarios])
        self.limit = np.array([sc.clearance_limit for sc in scenarios])
        self.L = np.array([r.links for r in robots])
        self.O = np.array([r.obstacle_center for r in robots])
        self.R = np.array([r.obstacle_radius for r in robots])
        self.Bx = robots[0]._Bx  # the circuit matrix: the same graph for every P3R
        self.s = {w: robots[0].model(w).secondary_index for w in (1, 2)}
        self.scale = {w: tuple(np.array([r.model(w)._scale[i] for r in robots])
                               for i in range(3)) for w in (1, 2)}
        # N's entries that no configuration changes, per run (see network)
        self.fixed = np.array([r.network_matrix(np.zeros(10)) for r in robots])
        self.Q = np.zeros((m, nmax, 10))
        self.QD = np.zeros((m, nmax, 10))
        self.MON = np.zeros((m, nmax))
        self.codes = np.zeros((m, nmax), dtype=int)
        self.closure = np.zeros((m, nmax))
        self.P = np.zeros((m, nmax, 3))  # desired (phi, x, y) and their rates per sample
        self.V = np.zeros((m, nmax, 3))
        self.t, self.pose, self.views = [], [], []
        for i, sc in enumerate(scenarios):
            n = sc.n_steps
            t = np.arange(n) * sc.dt  # as Stepper.t
            pose = sc.trajectory.pose(t)
            self.P[i, :n] = pose[[2, 0, 1]].T
            self.V[i, :n] = sc.trajectory.velocity(t)[[2, 0, 1]].T
            self.t.append(t)
            self.pose.append(pose)
            # what the built-in policies read of a run: its times and its arrays so far
            self.views.append(SimpleNamespace(sc=sc, t=t, dt=sc.dt, qd=self.QD[i, :n],
                                              monitor=self.MON[i, :n]))
        self._steppers: dict[int, Stepper] = {}
        self.K = np.zeros(m, dtype=int)
        self.conds = [p.start() for p in policies]
        self.code = np.full(m, _MON)
        self.hold = np.zeros(m)
        self.t0 = np.zeros(m)
        self.dur = np.ones(m)
        self.t_end = np.full(m, math.inf)
        self.quintic = np.zeros(m, dtype=bool)
        self.coef = np.zeros((m, 6))  # high power first, zero-padded
        self.transitions = [[] for _ in range(m)]
        self.errors: dict[int, Exception] = {}
        self.active = np.ones(m, dtype=bool)
        self.progress = progress
        # the matched quartic's fixed point, per run: (iterate generator, start, k0)
        self.probes: dict[int, tuple] = {}
        self.euler = np.zeros(m, dtype=bool)  # Stepper.follow without a rate history
        self.anticipate = np.array([isinstance(p, SmoothPolicy) and p.trigger == "anticipate"
                                    for p in policies])
        self.t_in = np.array([getattr(p, "t_in", 1.0) for p in policies])
        self.known = all(type(p) in (AbruptPolicy, SmoothPolicy) for p in policies)

    def stepper(self, i: int) -> Stepper:
        """Run ``i``'s serial :class:`Stepper` (made on first use; its arrays are views)."""
        st = self._steppers.get(i)
        if st is None:
            st = self._steppers[i] = Stepper(self.scs[i])
            n = self.n[i]
            st.q, st.qd, st.monitor = self.Q[i, :n], self.QD[i, :n], self.MON[i, :n]
        return st

    # -- kinematics of many configurations at once ------------------------------------
    def network(self, idx, q):
        """``N`` of Eq. (9) for the runs ``idx`` at configurations ``q``: shape (k, 6, 10).

        The entries that do not move (the carriage, the tool's ``px`` and ``py``, the
        obstacle centre's ``rz1``, the angular parts) come from each run's
        :meth:`P3R.network_matrix` at its start; the others are written in, with the
        signs of the circuit matrix, from P3R.screws' formulas.
        """
        L, O, R = self.L[idx], self.O[idx], self.R[idx]
        qA, qB, qC = q[:, 0], q[:, 1], q[:, 2]
        cx, cy = qA + L[:, 0] * np.cos(qB), L[:, 0] * np.sin(qB)
        a2 = qB + qC
        dx, dy = cx + L[:, 1] * np.cos(a2), cy + L[:, 1] * np.sin(a2)
        u0, u1 = np.cos(q[:, 4]), np.sin(q[:, 4])
        rho = R + q[:, 5]
        N = self.fixed[idx]
        N[:, 2, 1] = N[:, 5, 1] = -qA           # B at the carriage, both circuits
        N[:, 1, 2], N[:, 2, 2] = cy, -cx       # C at the elbow, circuit 1
        N[:, 1, 3], N[:, 2, 3] = dy, -dx       # D at the wrist, circuit 1
        N[:, 4, 5], N[:, 5, 5] = -u0, -u1      # pr, circuit 2 (sign -1)
        N[:, 4, 6] = -(O[:, 1] + rho * u1)     # rz2 at the elbow, circuit 2 (sign -1)
        N[:, 5, 6] = O[:, 0] + rho * u0
        N[:, 1, 7], N[:, 2, 7] = -q[:, 9], q[:, 8]  # rz at the tool point, circuit 1 (-1)
        return N

    def closure_error(self, idx, q):
        """The error-chain twists of both circuits, shape (k, 6) (P3R.closure_tuple)."""
        L, O, R = self.L[idx], self.O[idx], self.R[idx]
        qA, qB, qC, qD, rz1, pr, rz2, rz, px, py = q.T
        a2 = qB + qC
        a3 = a2 + qD
        cx, cy = qA + L[:, 0] * np.cos(qB), L[:, 0] * np.sin(qB)
        tx = cx + L[:, 1] * np.cos(a2) + L[:, 2] * np.cos(a3)
        ty = cy + L[:, 1] * np.sin(a2) + L[:, 2] * np.sin(a3)
        rho = R + pr
        ex, ey = O[:, 0] + rho * np.cos(rz1), O[:, 1] + rho * np.sin(rz1)
        return np.column_stack([*_log_rel(tx, ty, a3, px, py, rz),
                                *_log_rel(cx, cy, qB, ex, ey, rz1 + rz2)])

    # -- the pieces of one step -----------------------------------------------------
    def inverse(self, idx, N, model):
        """Each run's ``N_s^-1`` for its model, and which runs' ``N_s`` are singular.

        The test is DaviesModel's: the unit-free 1-norm condition number with the
        model's own scaling, against COND_LIMIT.
        """
        inv = np.empty((len(idx), 6, 6))
        bad = np.zeros(len(idx), dtype=bool)
        for w in (1, 2):
            g = np.flatnonzero(model == w)
            if not g.size:
                continue
            N_s = N[g][:, :, self.s[w]]
            try:
                inv_g = np.linalg.inv(N_s)
            except np.linalg.LinAlgError:  # some run is exactly singular: find it
                inv_g = np.empty_like(N_s)
                for j in range(g.size):
                    try:
                        inv_g[j] = np.linalg.inv(N_s[j])
                    except np.linalg.LinAlgError:
                        inv_g[j], bad[g[j]] = np.eye(6), True
            r, c, ic = (a[idx[g]] for a in self.scale[w])
            cond = (np.einsum("ki,kij->kj", r, np.abs(N_s)) * c).max(axis=1) * (
                np.einsum("ki,kij->kj", ic, np.abs(inv_g)) / r).max(axis=1)
            bad[g] |= ~(cond < COND_LIMIT)
            inv[g] = inv_g
        return inv, bad

    def rates(self, idx, K, N, model, inv):
        """Eq. (7) for the runs ``idx`` at their samples ``K``: Stepper.solve."""
        qd = np.zeros((len(idx), 10))
        qd[:, [_RZ, _PX, _PY]] = self.V[idx, K]
        one = model == 1
        qd[:, _A] = np.where(one, self.v_A[idx], 0.0)
        qd[:, _PR] = np.where(one, 0.0, self._clearance_rate(idx, K * self.dt[idx]))
        x = np.einsum("kij,kj->ki", inv, np.einsum("kij,kj->ki", N, qd))
        qd[np.ix_(one, self.s[1])] = -x[one]
        qd[np.ix_(~one, self.s[2])] = -x[~one]
        return qd

    def _poly(self, idx, tau, order):
        """Value (0) or first derivative (1) of each run's transition polynomial at ``tau``."""
        c = self.coef[idx]
        y = np.zeros(len(idx))
        if order == 0:
            for i in range(6):
                y = y * tau + c[:, i]
        else:
            for i in range(5):
                y = y * tau + (5 - i) * c[:, i]
        return y

    def _clearance_rate(self, idx, t):
        """Condition.clearance_rate: 0 while holding, the transition's rate (clamped)."""
        out = self._poly(idx, np.clip(t - self.t0[idx], 0.0, self.dur[idx]), 1)
        return np.where(self.code[idx] == _AVOID, 0.0, out)

    def _clearance_target(self, idx, t):
        """Condition.clearance_target: the hold, the clamped quintic, the continued quartic."""
        tau = t - self.t0[idx]
        tau = np.where(self.quintic[idx], np.clip(tau, 0.0, self.dur[idx]), np.maximum(tau, 0.0))
        return np.where(self.code[idx] == _AVOID, self.hold[idx], self._poly(idx, tau, 0))

    def monitor(self, idx, N, model, inv, qd):
        """Stepper.monitor_rate for the runs ``idx``; NaN where its fallback is needed."""
        out = qd[:, _PR].copy()
        two = model == 2
        if two.any():
            a_pos = int(np.flatnonzero(self.s[2] == _A)[0])
            n_A = -np.einsum("kj,kj->k", inv[two, a_pos], N[two, :, _PR])
            qd2 = qd[two]
            with np.errstate(divide="ignore", invalid="ignore"):
                m2 = qd2[:, _PR] + (self.v_A[idx[two]] - qd2[:, _A]) / n_A
            out[two] = np.where(np.abs(n_A) < 1e-12, np.nan, m2)
        return out

    def may_switch(self, idx, K, q, mon):
        """The runs whose condition may change at their ``t_k`` (a superset; the policy decides).

        Monitoring and approaching at the limit (or, with ``trigger="anticipate"``,
        where the quintic would dip below it), avoid collision with model 1 moving
        away, a transition at its end: :meth:`SmoothPolicy.decide` and
        :meth:`AbruptPolicy.next` change nothing anywhere else.
        """
        if not self.known:
            return np.ones(len(idx), dtype=bool)
        code, dt = self.code[idx], self.dt[idx]
        gap = q[:, _PR] - self.limit[idx]
        near = gap <= 0.0
        ant = self.anticipate[idx]
        if ant.any():  # SmoothPolicy._dips_next, with no acceleration at k = 0
            acc = np.where(K > 0, (mon - self.QD[idx, np.maximum(K - 1, 0), _PR]) / dt, 0.0)
            dip = _undershoot(gap + dt * (mon + 0.5 * dt * acc), mon + dt * acc, acc,
                              self.t_in[idx])
            near |= ant & (dip < 1e-12)
        return (((code == _MON) & (mon < 0) & near) | ((code == _AVOID) & (mon > 0))
                | (((code == _IN) | (code == _OUT)) & (K * dt >= self.t_end[idx] - 1e-9)))

    def set_condition(self, i, cond: Condition) -> None:
        """Copy run ``i``'s new condition into the stacked arrays."""
        self.conds[i] = cond
        self.code[i] = _CODES[cond.name]
        if cond.name == sw.AVOID_COLLISION:
            self.hold[i] = cond.hold
        p = cond.transition
        if p is not None and cond.name in (sw.INPUT_TRANSITION, sw.OUTPUT_TRANSITION):
            c = p.coefficients[::-1]
            self.coef[i] = 0.0
            self.coef[i, 6 - len(c):] = c
            self.t0[i], self.dur[i], self.t_end[i] = p.t0, p.duration, p.t_end
            self.quintic[i] = p.kind == "quintic"
        else:
            self.t_end[i] = math.inf

    def fail(self, i, error: Exception) -> None:
        self.errors[i] = error
        self.active[i] = False
        if self.progress is not None:
            self.progress(1)

    def next_condition(self, i: int, k: int, monitor_rate: float) -> Condition:
        """The policy's condition for run ``i`` at sample ``k``.

        The matched output quartic is not solved here: the run starts its fixed
        point iteration instead (the first candidate quartic), and
        :meth:`probe_end` takes it on when the candidate's transition has run.
        """
        policy, cond, q = self.policies[i], self.conds[i], self.Q[i, k]
        if not self.known:
            return policy.next(cond, k, q, monitor_rate, self.stepper(i))
        view = self.views[i]
        if not (isinstance(policy, SmoothPolicy) and policy.output_end == "matched"):
            return policy.next(cond, k, q, monitor_rate, view)
        name = policy.decide(cond, k, q, monitor_rate, view)
        if name == cond.name:
            return cond
        if name != sw.OUTPUT_TRANSITION:
            return policy.enter(name, cond, k, q, monitor_rate, view)
        start, guess = policy.output_boundary(k, q, view)
        t_k = float(view.t[k])
        it = sw.matched_end_iterates(guess, t_k, view.dt)
        self.probes[i] = (it, start, k)
        self.euler[i] = k < 3  # Stepper.follow has no rate history before k = 3
        return Condition(sw.OUTPUT_TRANSITION, sw.quartic(t_k, policy.t_out, start, next(it)))

    def probe_end(self, i: int, k: int) -> bool:
        """Run ``i``'s candidate quartic has ended at sample ``k``: next candidate or final.

        ``g`` is evaluated as :meth:`Stepper.matched_quartic` does: model 1's
        clearance rate at ``k`` and one model-1 step later, the rate taken back
        to the transition's end. Returns True when the run goes back to the start
        of its transition (for a new candidate, or for the final quartic).
        """
        it, start, k0 = self.probes[i]
        poly = self.conds[i].transition
        if k >= self.n[i] - 1:  # the run ends inside the transition: this one stands
            del self.probes[i]
            self.euler[i] = False
            return False
        st = self.stepper(i)
        qe = self.Q[i, k].copy()
        try:
            r0, lu = st.solve(qe, k, MONITORING)
            q1, _ = st.advance(qe, r0, k, lu, MONITORING)
            r1, _ = st.solve(q1, k + 1, MONITORING)
            a_end = (r1[_PR] - r0[_PR]) / st.dt
            gx = np.array([r0[_PR] - a_end * (st.t[k] - poly.t_end), a_end])
            x, final = it.send(gx), False
        except StopIteration as stop:
            x, final = stop.value, True
        except ValueError as e:
            self.fail(i, e)
            return True
        t_k0 = float(self.t[i][k0])
        cond = Condition(sw.OUTPUT_TRANSITION,
                         sw.quartic(t_k0, self.policies[i].t_out, start, tuple(x)))
        if final:
            del self.probes[i]
            self.euler[i] = False
        self.set_condition(i, cond)
        self.transitions[i][-1] = (t_k0, cond.name, cond.transition)
        self.K[i] = k0
        return True

    # -- one pass of the loop over every active run ---------------------------------
    def step(self) -> None:
        """Every active run does one step from its own sample."""
        idx = np.flatnonzero(self.active)
        K = self.K[idx]
        q = self.Q[idx, K]
        N = self.network(idx, q)
        model = np.where(self.code[idx] == _MON, 1, 2)
        inv, bad = self.inverse(idx, N, model)
        for j in np.flatnonzero(bad):
            self._serial_error(idx[j], K[j], q[j], N[j])
        qd = self.rates(idx, K, N, model, inv)
        mon = self.monitor(idx, N, model, inv, qd)
        for j in np.flatnonzero(np.isnan(mon) & ~bad):  # monitor_rate's own fallback
            i = idx[j]
            try:
                mon[j] = self.stepper(i).solve(None, K[j], MONITORING, N[j])[0][_PR]
            except ValueError as e:
                self.fail(i, e)
        live = self.active[idx]
        self.MON[idx[live], K[live]] = mon[live]
        changed = []
        for j in np.flatnonzero(self.may_switch(idx, K, q, mon) & live):
            i, k = idx[j], int(K[j])
            if i in self.probes and self.code[i] == _OUT and self.probe_end(i, k):
                live[j] = False  # back to the start of its transition, or failed
                continue
            cond = self.conds[i]
            try:
                new = self.next_condition(i, k, mon[j])
            except ValueError as e:
                self.fail(i, e)
                live[j] = False
                continue
            if new is not cond:
                self.transitions[i].append((float(self.t[i][k]), new.name, new.transition))
                self.set_condition(i, new)
                changed.append(j)
        if changed:
            ch = np.array(changed)
            model[ch] = np.where(self.code[idx[ch]] == _MON, 1, 2)
            inv[ch], bad_c = self.inverse(idx[ch], N[ch], model[ch])
            for j in ch[bad_c]:
                self._serial_error(idx[j], K[j], q[j], N[j])
                live[j] = False
            qd[ch] = self.rates(idx[ch], K[ch], N[ch], model[ch], inv[ch])
        live &= self.active[idx]
        idx, K, q, qd, model, inv = (a[live] for a in (idx, K, q, qd, model, inv))
        self.QD[idx, K] = qd
        self.codes[idx, K] = self.code[idx]
        last = K == self.n[idx] - 1
        for i in idx[last]:
            self.active[i] = False
            if self.progress is not None:
                self.progress(1)
        go = ~last
        if go.any():
            self.advance(idx[go], K[go], q[go], qd[go], inv[go], model[go])

    def _serial_error(self, i, k, q, N) -> None:
        """Run ``i``'s ``N_s`` failed the batched test: let Stepper.solve raise its error."""
        try:
            self.stepper(i).solve(q.copy(), int(k), self.conds[i], N)
        except ValueError as e:
            self.fail(i, e)
            return
        self.fail(i, RuntimeError(f"the batched and serial singularity tests disagree at "
                                  f"t = {self.t[i][k]:.4f} s"))

    def advance(self, idx, K, q, qd, inv, model) -> None:
        """Stepper.advance for the runs ``idx``: predictor, primaries on target, closure."""
        dt = self.dt[idx]
        q1 = q + qd * dt[:, None]  # Euler's predictor before k = 3
        adams = (K >= 3) & ~self.euler[idx]
        if adams.any():
            rows = K[adams, None] + np.arange(-3, 1)
            hist = self.QD[idx[adams, None], rows]
            q1[adams] = q[adams] + dt[adams, None] * np.einsum("j,kjn->kn", _ADAMS, hist)
        q1[:, [_RZ, _PX, _PY]] = self.P[idx, K + 1]
        one = model == 1
        q1[:, _A] = np.where(one, q[:, _A] + self.v_A[idx] * dt, q1[:, _A])
        q1[:, _PR] = np.where(one, q1[:, _PR], self._clearance_target(idx, (K + 1) * dt))
        q1, err, ok = self.close(idx, q1, inv, model)
        for j in np.flatnonzero(~ok):  # the serial step: its answer, or its exact error
            i, k = idx[j], int(K[j])
            st = self.stepper(i)
            try:
                qd_j, lu = st.solve(q[j].copy(), k, self.conds[i])
                hist = None if self.euler[i] else st.history(k)
                q1[j], err[j] = st.advance(q[j].copy(), qd_j, k, lu, self.conds[i],
                                           history=hist)
            except ValueError as e:
                self.fail(i, e)
        keep = self.active[idx]
        self.Q[idx[keep], K[keep] + 1] = q1[keep]
        self.closure[idx[keep], K[keep] + 1] = err[keep]
        self.K[idx[keep]] += 1

    def close(self, idx, q, inv, model):
        """close_circuits for the runs ``idx``: chord steps with ``inv``, then full Newton.

        Returns the corrected configurations, their closure errors and which runs
        closed (the others are redone by the serial code).
        """
        err = np.full(len(idx), math.inf)
        ok = np.ones(len(idx), dtype=bool)
        live = np.arange(len(idx))
        s1, s2 = self.s[1], self.s[2]
        for it in range(_MAX_ITER):
            e = self.closure_error(idx[live], q[live])
            err[live] = np.abs(e).max(axis=1)
            going = ~(err[live] <= _TOL)
            live = live[going]
            if not live.size:
                return q, err, ok
            e = e[going]
            if it < _CHORD:
                J_inv = inv[live]
            else:
                J_inv, bad = self.inverse(idx[live], self.network(idx[live], q[live]),
                                          model[live])
                if bad.any():
                    ok[live[bad]] = False
                    live, e, J_inv = live[~bad], e[~bad], J_inv[~bad]
            dq = np.einsum("kij,kj->ki", J_inv, e)
            two = model[live] == 2
            q[np.ix_(live[~two], s1)] -= dq[~two]
            q[np.ix_(live[two], s2)] -= dq[two]
        if live.size:
            err[live] = np.abs(self.closure_error(idx[live], q[live])).max(axis=1)
            ok[live[~(err[live] <= _ACCEPT)]] = False
        ok &= np.isfinite(err)
        return q, err, ok


def _log_rel(fx, fy, fa, bx, by, ba):
    """Planar ``log(T_f T_b^-1)`` of many pose pairs (the robot's ``_log_rel``)."""
    w = (fa - ba + math.pi) % (2 * math.pi) - math.pi
    c, s = np.cos(w), np.sin(w)
    px = fx - (c * bx - s * by)
    py = fy - (s * bx + c * by)
    small = np.abs(w) < 1e-12
    a, b = 1 - c, s
    det = np.where(small, 1.0, a * a + b * b)
    cx = (a * px - b * py) / det
    cy = (b * px + a * py) / det
    return w, np.where(small, px, w * cy), np.where(small, py, -w * cx)


def _undershoot(gap, rate, acc, T):
    """:func:`p3rlib.p3r.switching.undershoot_margin` of many runs at once."""
    c0 = gap
    c1 = 3.0 * gap + rate * T
    c2 = 6.0 * gap + 3.0 * rate * T + 0.5 * acc * T * T
    m = np.minimum(c0, c0 + c1 + c2)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = -c1 / (2.0 * c2)
        inner = c0 - c1 * c1 / (4.0 * c2)
    return np.where((c2 > 0) & (s > 0) & (s < 1), np.minimum(m, inner), m)


def simulate_batch(scenarios: Sequence, method="smooth", *, chunk: int = BATCH_SIZE,
                   progress: Callable[[int], None] | None = None) -> list:
    """Simulate many scenarios, ``chunk`` of them in lock-step at a time.

    Parameters
    ----------
    scenarios : sequence
        Anything :func:`~p3rlib.p3r.scenario.load_scenario` accepts, one per run.
        They may differ in every field (duration, dt, geometry, start pose,
        transitions, trigger, output end).
    method : {"abrupt", "smooth"}, SwitchingPolicy, or a sequence of them
        One for all runs, or one per run.
    chunk : int
        Runs advanced together (memory grows with ``chunk`` times the longest run).
    progress : callable, optional
        Called with ``1`` each time a run finishes (e.g. a tqdm bar's ``update``).

    Returns
    -------
    list
        One entry per scenario, in order: its :class:`~p3rlib.p3r.simulation.Result`
        (the same numbers as :func:`~p3rlib.p3r.simulation.simulate` to round-off),
        or the ``ValueError`` the serial run raises (an unreachable start, a path
        leaving the reach, a singular model), with the same message.

    Examples
    --------
    >>> from p3rlib.p3r.scenario import Scenario
    >>> from p3rlib.p3r.simulation import simulate
    >>> runs = simulate_batch([Scenario(), Scenario(t_in=0.2)], "smooth")
    >>> [r.events()[1][0] for r in runs]
    [0.276, 0.276]
    >>> bool(np.abs(runs[0].qd - simulate(Scenario(), "smooth").qd).max() < 1e-9)
    True
    """
    if isinstance(chunk, (bool, np.bool_)) or not isinstance(chunk, (int, np.integer)) \
            or chunk < 1:
        raise ValueError(f"chunk must be an integer >= 1, got {chunk!r}")
    if isinstance(scenarios, (str, bytes, dict)) or not isinstance(scenarios, Sequence):
        raise ValueError("scenarios must be a sequence of scenarios (one per run)")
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
        out.extend(_run_chunk(scs[lo:lo + chunk], methods[lo:lo + chunk], progress))
    return out


def _run_chunk(scs, methods, progress) -> list:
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
        b.Q[j, 0] = q0
        b.closure[j, 0] = float(np.abs(b.robots[j].closure_error(q0)).max())
    from threadpoolctl import threadpool_limits

    enabled = gc.isenabled()
    gc.disable()  # the loop allocates many short-lived arrays and no cycles
    # a threaded BLAS only waits on itself for thousands of 6 x 6 inverses: one thread
    # (without this, two sweep workers on two cores ran 7x slower here)
    try:
        with threadpool_limits(limits=1, user_api="blas"):
            while b.active.any():
                b.step()
    finally:
        if enabled:
            gc.enable()
    for j, (i, _) in enumerate(where):
        if j in b.errors:
            out[i] = b.errors[j]
            continue
        n = b.n[j]
        run = SimpleNamespace(sc=b.scs[j], robot=b.robots[j], t=b.t[j], pose=b.pose[j],
                              q=b.Q[j, :n], qd=b.QD[j, :n], monitor=b.MON[j, :n])
        out[i] = _result(run, b.policies[j].method, b.codes[j, :n], b.closure[j, :n],
                         tuple(b.transitions[j]))
    return out
