"""Many runs of the generic arm loop at once: a lock-step engine over stacked arrays.

:func:`p3rlib.arms.loop.simulate_arm` runs one :class:`~p3rlib.arms.loop.ArmScenario`;
a sweep over obstacle positions runs hundreds that share the mechanism's structure
and differ in their numbers. :func:`simulate_arm_batch` advances them together, one
sample ``k`` per pass, with every per-step quantity stacked over the runs, as
:mod:`p3rlib.p3r.batch` does for the P3R's closed forms:

* the product of exponentials of every chain (the arm, the main task's PPR / 3P3R
  chain, the distance chain of each run's own obstacle), shape ``(m, joints + 1, d,
  d)``, the current screws and the network matrices ``N``, shape ``(m, rows, n)``;
* each run's ``N_s`` (model 1 or model 2, whichever is in force for that run), its
  inverse (``numpy.linalg.inv`` on the ``(m, r, r)`` stack) and the model's unit-free
  condition number, the rates of Eq. (7) and model 1's rate of the task's coordinate
  (the exit test, by the self-motion as :meth:`~p3rlib.arms.loop.ArmStepper.monitor_rate`);
* the step of Eq. (8) with the same Adams-Bashforth predictor, the primaries put on
  their targets, and the Newton iteration of the error virtual chain with the
  tolerances of :meth:`~p3rlib.arms.loop.ArmStepper.close` (1e-11; chord steps with
  the inverse of the step's ``N_s``, then full steps; 30 at most).

The switching stays per run and is the library's own: a vectorized test picks the
runs whose condition *may* change at ``t_k`` (monitoring and approaching at or near
the limit, avoid collision with model 1 moving away, a transition at its end), and
only those ask their policy (:class:`~p3rlib.arms.policy.AbruptPolicy`,
:class:`~p3rlib.arms.policy.SmoothPolicy`) with a view of their own rows of the
stacked arrays. The matched output quartic is the serial fixed point
(:func:`~p3rlib.arms.switching.matched_end_iterates`): its first candidate runs in
the lock-step to the end of its transition, each later candidate re-closes that end
state with the coordinate moved (as :func:`p3rlib.arms.loop.matched_quartic`; the
runs whose candidates end in the same pass together), and the run then goes back to
the start of the transition with the converged quartic. The end state is the closed
configuration of model 2 at the end sample whichever way it is reached, so the
quartic agrees with the serial one to the closure and fixed-point tolerances.

On the 2-core development machine a batch of 256 Panda runs costs about 20 us per
run and sample against about 137 us for :func:`~p3rlib.arms.loop.simulate_arm` run
by run, 6.7x; 64 runs about 27 us, 5.0x (``benchmarks/bench_arms.py --batch 256``
and ``--batch 64``, 2026-12-16, load average about 1.1).

Anything rare (a model at or near its singularity, a closure that does not converge,
a path leaving the reach, a fixed point that does not converge) hands the run to
:func:`~p3rlib.arms.loop.simulate_arm`, which runs it from the start: its result, or
the ``ValueError`` it raises with the serial message, takes the run's place.
"""

from __future__ import annotations

import dataclasses
import gc
import math
from collections.abc import Callable, Sequence
from types import SimpleNamespace

import numpy as np

from ..kinematics.closure import close_many
from ..kinematics.davies import COND_LIMIT
from ..kinematics.integration import STEP_CLOSURE, adams_ready, adams_weights, check_steps
from ..kinematics.lapack import one_blas_thread
from ..kinematics.screws import _log_pose, check_count, check_progress, describe_value, wrap_angle
from . import switching as sw
from .loop import (
    METHODS,
    ArmScenario,
    Result,
    _Kinematics,
    accelerations,
    path_samples,
    policy_for,
    simulate_arm,
)
from .policy import (
    Condition,
    SmoothPolicy,
    dip_margin_next,
    history_breaks,
    may_change,
    next_deferring_matched,
)

__all__ = ["simulate_arm_batch", "BATCH_SIZE"]

#: Runs advanced together by default (a chunk's arrays are a few tens of MB at 1001
#: samples of a 19-joint mechanism).
BATCH_SIZE = 256

_MON, _AVOID = sw.CODES[sw.MONITORING], sw.CODES[sw.AVOID_COLLISION]
# ArmStepper.close's tolerances: stop, steps, accept after the last step, chord steps
# (kinematics.integration: one set for every engine)
_TOL, _MAX_ITER, _ACCEPT, _CHORD = STEP_CLOSURE
# a condition number this close to the limit goes to the serial test (its inverse
# comes from another factorization)
_NEAR = COND_LIMIT * (1.0 - 1e-6)
# largest correction of the closure to a prediction the batch accepts (rad or m): a
# floor, and a multiple of the step's largest motion dt |qd| (the Adams predictor
# misses by a few of those across an abrupt switch)
_LEAP, _LEAP_RATE = 0.01, 10.0


class _Serial(Exception):
    """A run leaves the batch for :func:`simulate_arm` (a rare case)."""


# -- the structure runs must share ----------------------------------------------------

def _signature(sc: ArmScenario, kin: _Kinematics) -> dict:
    """What every run of a batch must have in common, by name."""
    arm = sc.mechanism.arm
    return {
        "arm's joints": arm.joints, "arm's joint kinds": arm.kinds,
        "arm's home screws": arm.home_screws.tobytes(),
        "arm's home pose": arm.home_pose.tobytes(),
        "tool chain's reference": (None if sc.mechanism.main.reference is None
                                   else sc.mechanism.main.reference.tobytes()),
        "mechanism's joints": sc.mechanism.joint_names,
        "task": sc.task, "task coordinate's joint": sc.coordinate.index,
        "model1": sc.model1, "model2": sc.model2,
        "dt": sc.dt, "duration": sc.duration, "t_in": sc.t_in, "t_out": sc.t_out,
        "trigger": sc.trigger, "output_end": sc.output_end,
        "differentiation": sc.differentiation, "predictor": sc.predictor,
        "length": sc.length,
        "circuits": tuple((int(L), int(c)) for L, _, _, c in kin.circuits),
        "chains": tuple((tuple(np.asarray(idx).tolist()), tuple(m[0] for m in mats))
                        for idx, mats in kin.chains),
    }


def _check_same(scs, kins) -> None:
    first = _signature(scs[0], kins[0])
    for i in range(1, len(scs)):
        sig = _signature(scs[i], kins[i])
        for key, value in first.items():
            if sig[key] != value:
                shown = "" if isinstance(value, bytes) else f" ({sig[key]!r}, not {value!r})"
                raise ValueError(
                    f"scenarios[{i}] differs from scenarios[0] in its {key}{shown}: the runs "
                    f"of a batch share the arm, the joints, the models and the method's "
                    f"settings, and may differ in the obstacle, q0, clearance_limit, "
                    f"joint_rates and path")


def _frozen_value(v):
    try:
        a = np.asarray(v, dtype=float)
        return (a.shape, a.tobytes())
    except (TypeError, ValueError):
        hash(v)  # TypeError when it cannot be a key: the path is then keyed by identity
        return v


def _path_key(path):
    """Runs whose paths have the same key share one sampling: the same object, or
    equal frozen dataclasses (:class:`~p3rlib.arms.examples.CirclePath`)."""
    if (dataclasses.is_dataclass(path) and not isinstance(path, type)
            and path.__dataclass_params__.frozen):
        try:
            return (type(path), tuple((f.name, _frozen_value(getattr(path, f.name)))
                                      for f in dataclasses.fields(path)))
        except TypeError:
            pass
    return ("object", id(path))


# -- stacked kinematics ---------------------------------------------------------------

def _hat(S: np.ndarray, lam: int) -> np.ndarray:
    """The matrices ``[S]`` of screws ``S`` (shape (..., lam)), shape (..., d, d)."""
    d = 3 if lam == 3 else 4
    A = np.zeros((*S.shape[:-1], d, d))
    if lam == 3:
        A[..., 0, 1], A[..., 1, 0] = -S[..., 0], S[..., 0]
        A[..., :2, 2] = S[..., 1:]
    else:
        w = S[..., :3]
        A[..., 0, 1], A[..., 0, 2] = -w[..., 2], w[..., 1]
        A[..., 1, 0], A[..., 1, 2] = w[..., 2], -w[..., 0]
        A[..., 2, 0], A[..., 2, 1] = -w[..., 1], w[..., 0]
        A[..., :3, 3] = S[..., 3:]
    return A


def _shared(a: np.ndarray) -> np.ndarray:
    """``a`` (one entry per run on axis 0) as one entry when every run has the same."""
    return a[:1] if np.all(a == a[:1]) else a


def _everyone(idx, m: int) -> bool:
    """Distinct increasing run indices ``idx`` are all ``m`` runs in order."""
    return len(idx) == m and idx[0] == 0 and idx[-1] == m - 1


class _Stack:
    """``N(q)`` and the closure error of many runs of one mechanism structure at once.

    The same products of exponentials as :class:`~p3rlib.arms.loop._Kinematics`
    (``I + sin(q) [S] + (1 - cos q) [S]^2`` for a revolute, ``I + q [S]`` for a
    prismatic joint), each run with its own home screws and circuit poses (a chain
    whose every run has the same is stored once).
    """

    def __init__(self, kins: Sequence[_Kinematics]):
        k0 = kins[0]
        self.lam, self.d, self.n = k0.lam, k0.size, k0.n
        self.chains = []
        homes = []
        for c, (idx, mats) in enumerate(k0.chains):
            kinds = [m[0] for m in mats]
            if any(kd not in ("R", "P") for kd in kinds):
                raise ValueError(f"the batched engine knows revolute and prismatic joints, "
                                 f"not {sorted(set(kinds) - {'R', 'P'})}")
            S = _shared(np.array([[m[3] for m in kin.chains[c][1]] for kin in kins]))
            A = _hat(S, self.lam)
            self.chains.append((np.asarray(idx), np.array([kd == "R" for kd in kinds]), A,
                                A @ A))
            homes.append(np.broadcast_to(S, (len(kins), *S.shape[1:])))
        self.H = _shared(np.concatenate(homes, axis=1))  # (m or 1, n, lam), chain order
        self.circuits = [
            (int(L), _shared(np.array([kin.circuits[j][1] for kin in kins])),
             _shared(np.array([kin.circuits[j][2] for kin in kins])), int(c))
            for j, (L, _, _, c) in enumerate(k0.circuits)]
        self.order = np.asarray(k0._order)
        self.Bx, self.rows = np.asarray(k0.Bx), np.asarray(k0.rows)
        self.eye = np.eye(self.d)
        # every chain's joints in one row (one exponential build per evaluation)
        self.m = len(kins)
        # the chains side by side, padded with still joints to the longest: one matrix
        # product per joint of the longest chain multiplies them all. Layout: joint
        # position first, then the run, then the chain (contiguous products).
        C = len(self.chains)
        self.lengths = [len(ch[0]) for ch in self.chains]
        self.Lmax = Lmax = max(self.lengths)
        self.shape = (Lmax + 1, C, self.d, self.d)  # per run
        pad_idx = np.zeros((Lmax, C), dtype=int)
        pad_rev = np.zeros((Lmax, C), dtype=bool)
        self.pad = np.zeros((Lmax, C), dtype=bool)
        A_pad = np.zeros((Lmax, self.m, C, self.d, self.d))
        A2_pad = np.zeros_like(A_pad)
        for c, (idx, rev, A, A2) in enumerate(self.chains):
            L = len(idx)
            pad_idx[:L, c], pad_rev[:L, c], self.pad[:L, c] = idx, rev, True
            A_pad[:L, :, c] = np.swapaxes(np.broadcast_to(A, (self.m, *A.shape[1:])), 0, 1)
            A2_pad[:L, :, c] = np.swapaxes(np.broadcast_to(A2, (self.m, *A2.shape[1:])), 0, 1)
        self.pad_idx, self.pad_rev = pad_idx, pad_rev
        same = np.all(A_pad == A_pad[:, :1]) and np.all(A2_pad == A2_pad[:, :1])
        self.A_pad = A_pad[:, :1] if same else A_pad
        self.A2_pad = A2_pad[:, :1] if same else A2_pad
        # every circuit at once: its prefix of the arm, its chain's end, its home poses
        self.c_L = np.array([L for L, _, _, _ in self.circuits])
        self.c_chain = np.array([c for _, _, _, c in self.circuits])
        self.c_end = np.array([self.lengths[c] for c in self.c_chain])
        size = (self.m, self.d, self.d)
        Mf = np.array([np.broadcast_to(f, size) for _, f, _, _ in self.circuits])
        Mb = np.array([np.broadcast_to(b, size) for _, _, b, _ in self.circuits])
        self.Mf = Mf[:, :1] if np.all(Mf == Mf[:, :1]) else Mf
        self.Mb = Mb[:, :1] if np.all(Mb == Mb[:, :1]) else Mb
        # home screws as (joint, run, 3, 2): the angular and the linear part side by side
        Ht = np.swapaxes(self.H, 0, 1)
        if self.lam == 3:
            self.Ht = Ht
        else:
            self.Ht = np.stack([Ht[..., :3], Ht[..., 3:]], axis=-1)
        # the prefixes of every joint, in chain order: (chain, position) in the products
        self.pre_c = np.concatenate([np.full(L, c) for c, L in enumerate(self.lengths)])
        self.pre_j = np.concatenate([np.arange(L) for L in self.lengths])

    def fk(self, idx, q: np.ndarray) -> np.ndarray:
        """Running products of every chain (arm first) of the runs ``idx`` at ``q``.

        Chain ``c``'s products are
        ``[:L_c + 1, :, c]`` (shape (longest + 1, m, chains, d, d)), the identity first.
        ``idx``: distinct run indices in increasing order (all runs: no gather).
        """
        x = q[:, self.pad_idx].transpose(1, 0, 2)  # (Lmax, m, C)
        rev, pad = self.pad_rev[:, None], self.pad[:, None]
        a = np.where(rev, np.sin(x), np.where(pad, x, 0.0))
        b = np.where(rev, 2.0 * np.sin(0.5 * x) ** 2, 0.0)
        A, A2 = self.A_pad, self.A2_pad
        if A.shape[1] != 1 and not _everyone(idx, self.m):
            A, A2 = A[:, idx], A2[:, idx]
        L1, C, d, _ = self.shape
        E = np.multiply(a[..., None, None], A)
        E += b[..., None, None] * A2
        E += self.eye
        T = np.empty((L1, x.shape[1], C, d, d))
        T[0] = self.eye
        for j in range(L1 - 1):
            np.matmul(T[j], E[j], out=T[j + 1])
        return T

    def network(self, idx, fk: np.ndarray) -> np.ndarray:
        """``N(q)`` of each run, shape (m, lam * circuits, n)."""
        P = fk[self.pre_j, :, self.pre_c]  # (n, m, d, d): each joint's prefix
        H = self.Ht if self.Ht.shape[1] == 1 or _everyone(idx, self.m) else self.Ht[:, idx]
        m = P.shape[1]
        out = np.empty((self.n, m, self.lam))
        if self.lam == 3:
            w = np.broadcast_to(H[..., 0], (self.n, m))
            v = (P[..., :2, :2] @ H[..., 1:, None])[..., 0]
            out[self.order] = np.stack([w, v[..., 0] + P[..., 1, 2] * w,
                                        v[..., 1] - P[..., 0, 2] * w], axis=-1)
        else:
            RS = P[..., :3, :3] @ H  # (n, m, 3, 2): R w_home, R v_home
            w, v = RS[..., 0], RS[..., 1]
            p0, p1, p2 = P[..., 0, 3], P[..., 1, 3], P[..., 2, 3]
            w0, w1, w2 = w[..., 0], w[..., 1], w[..., 2]
            cur = np.empty((self.n, m, 6))
            cur[..., :3] = w
            cur[..., 3] = v[..., 0] + (p1 * w2 - p2 * w1)
            cur[..., 4] = v[..., 1] + (p2 * w0 - p0 * w2)
            cur[..., 5] = v[..., 2] + (p0 * w1 - p1 * w0)
            out[self.order] = cur
        return self.Bx * out.transpose(1, 2, 0)[:, self.rows, :]

    def closure(self, idx, fk: np.ndarray) -> np.ndarray:
        """Error-chain twist of every circuit of each run, stacked, shape (m, rows)."""
        d = self.d - 1
        every = _everyone(idx, self.m)
        Mf = self.Mf if self.Mf.shape[1] == 1 or every else self.Mf[:, idx]
        Mb = self.Mb if self.Mb.shape[1] == 1 or every else self.Mb[:, idx]
        F = fk[self.c_L, :, 0] @ Mf  # (circuits, m, d, d)
        B = fk[self.c_end, :, self.c_chain] @ Mb
        R = F[..., :d, :d] @ np.swapaxes(B[..., :d, :d], -1, -2)  # F B^-1
        p = F[..., :d, d] - (R @ B[..., :d, d, None])[..., 0]
        nc, m = F.shape[:2]
        e = _log_many(R.reshape(nc * m, d, d), p.reshape(nc * m, d))
        return e.reshape(nc, m, self.lam).transpose(1, 0, 2).reshape(m, nc * self.lam)


def _log_many(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """:func:`~p3rlib.kinematics.screws.log_pose` of many displacements ``(R, p)`` (no
    checks)."""
    if R.shape[-1] == 2:
        w = np.arctan2(R[:, 1, 0], R[:, 0, 0])
        p0, p1 = p[:, 0], p[:, 1]
        zero = w == 0.0
        ws = np.where(zero, 1.0, w)
        a = np.where(zero, 1.0, np.sin(w) / ws)
        b = np.where(zero, 0.0, 2.0 * np.sin(w / 2) ** 2 / ws)
        d = a * a + b * b
        return np.column_stack([w, (a * p0 + b * p1) / d, (a * p1 - b * p0) / d])
    s0 = (R[:, 2, 1] - R[:, 1, 2]) / 2
    s1 = (R[:, 0, 2] - R[:, 2, 0]) / 2
    s2 = (R[:, 1, 0] - R[:, 0, 1]) / 2
    sin_a = np.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    cos_a = (R[:, 0, 0] + R[:, 1, 1] + R[:, 2, 2] - 1) / 2
    ang = np.arctan2(sin_a, cos_a)
    small = ang < 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        # omega = k ang; v = G^-1 p ang = p - omega x p / 2 + c / ang omega x (omega x p)
        # with c = 1 / ang - cot(ang / 2) / 2 (first order below 1e-12 rad)
        f = np.where(small, 1.0, ang / sin_a)
        c = np.where(small, 0.0, (1 / ang - 0.5 / np.tan(ang / 2)) / ang)
    w0, w1, w2 = s0 * f, s1 * f, s2 * f
    p0, p1, p2 = p[:, 0], p[:, 1], p[:, 2]
    x0, x1, x2 = w1 * p2 - w2 * p1, w2 * p0 - w0 * p2, w0 * p1 - w1 * p0
    out = np.empty((R.shape[0], 6))
    out[:, 0], out[:, 1], out[:, 2] = w0, w1, w2
    out[:, 3] = p0 - x0 / 2 + c * (w1 * x2 - w2 * x1)
    out[:, 4] = p1 - x1 / 2 + c * (w2 * x0 - w0 * x2)
    out[:, 5] = p2 - x2 / 2 + c * (w0 * x1 - w1 * x0)
    for j in np.flatnonzero(~small & ~(cos_a >= 0)):  # beyond a quarter turn (rare)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R[j], p[j]
        out[j] = _log_pose(T) if np.all(np.isfinite(T)) else np.nan
    return out


# -- the batch ------------------------------------------------------------------------

class _ConditionRows:
    """Each run's condition as rows of stacked arrays, and the matched quartic's driver:
    the part of a lock-step batch that the P3R's (:mod:`p3rlib.p3r.batch`) and the
    arms' engine share.

    The batch holds ``conds`` (a list), ``code``, ``hold``, ``coef`` (the active
    transition's coefficients, highest power first, padded to six), ``t0``, ``dur``,
    ``t_end`` and ``quintic``, one row per run.
    """

    #: Passes a run whose candidate quartic has ended may wait for others to go through
    #: :meth:`probe_ends` with it (0: at once). The fixed point of each run is its own
    #: (a waiting run does not step), so waiting changes no number; it turns many small
    #: calls (one or two runs each) into a few larger ones.
    PROBE_WAIT = 0

    def init_rows(self, policies) -> None:
        """Every run of ``policies`` at its start: monitoring, no transition, no probe."""
        m = len(policies)
        self.K = np.zeros(m, dtype=int)
        self.conds = [p.start() for p in policies]
        self.code = np.full(m, _MON)
        self.since = np.zeros(m, dtype=int)  # where each run's rates last jumped
        self.hold = np.zeros(m)
        self.t0 = np.zeros(m)
        self.dur = np.ones(m)
        self.t_end = np.full(m, math.inf)
        self.quintic = np.zeros(m, dtype=bool)
        self.coef = np.zeros((m, 6))  # high power first, zero-padded
        self.transitions = [[] for _ in range(m)]
        self.active = np.ones(m, dtype=bool)
        # the matched quartic's fixed point, per run (probe_ends)
        self.probes: dict[int, dict] = {}
        self.probing = np.zeros(m, dtype=bool)
        # runs whose candidate has ended, waiting to go through probe_ends together
        # (queue_probes; a batch that sets PROBE_WAIT steps only the others: stepping)
        self.waiting = np.zeros(m, dtype=bool)
        self._pending: list[tuple[int, int]] = []
        self._waited = 0
        # the policies' settings the batch reads over arrays (may_change's superset)
        self.anticipate = np.array([isinstance(p, SmoothPolicy) and p.trigger == "anticipate"
                                    for p in policies])
        self.t_in = np.array([getattr(p, "t_in", 1.0) for p in policies])

    def set_condition(self, i: int, cond: Condition, k: int | None = None) -> None:
        """Copy run ``i``'s condition, entered at sample ``k``, into the stacked arrays.

        Where the rates jump (:func:`~p3rlib.arms.policy.history_breaks`), ``since[i]``
        moves to ``k``: the Adams-Bashforth history starts again there
        (:func:`~p3rlib.kinematics.integration.adams_ready`); ``k=None`` keeps it (the
        matched quartic's candidates, which replace a condition of the same model).
        """
        if k is not None and history_breaks(self.conds[i], cond):
            self.since[i] = k
        self.conds[i] = cond
        self.code[i] = sw.CODES[cond.name]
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

    def may_switch_rows(self, idx, K, mon, x, before, t, dt):
        """The runs whose condition may change at their ``t_k`` (a superset; the policy
        decides): :meth:`SmoothPolicy.decide` and :meth:`AbruptPolicy.next` change
        nothing anywhere else (:func:`~p3rlib.arms.policy.may_change`).

        ``x``: the runs' watched coordinates, ``mon``: their monitored rates, ``before``:
        the rates at the sample before (for the anticipating trigger's acceleration; none
        at ``k = 0``; None where no run anticipates), ``t`` and ``dt``: their times and
        steps.
        """
        limit = self.limit[idx]
        ant, dips = self.anticipate[idx], None
        if ant.any():  # SmoothPolicy._dips_next, no acceleration at k = 0
            acc = np.where(K > 0, (mon - before) / dt, 0.0)
            margin = dip_margin_next(x - limit, mon, acc, dt, self.t_in[idx])
            dips = ant & (margin < 1e-12)  # (a superset: round-off of the margin)
        return may_change(self.code[idx], mon, x, limit, t, self.t_end[idx], dips)

    # -- the policies' decisions in one pass --------------------------------------
    def switch_runs(self, idx, K, flag, mon, live) -> list[int]:
        """The policies decide for the runs of a pass whose condition may change.

        ``flag``: :func:`~p3rlib.arms.policy.may_change`'s superset for the runs ``idx``
        at their samples ``K``; ``mon``: their monitored rates; ``live``: the runs still
        stepping (cleared, in place, for those that go back to the start of a
        transition or leave the batch). A run following a candidate of the matched
        quartic whose transition has ended hands it to :meth:`probe_ends`; every other
        flagged run asks its policy (``next_condition``: a batch's method), and a
        changed condition is recorded and copied into the rows. A policy's error goes to
        the batch's ``decide_failed``. Returns the positions (in ``idx``) whose
        condition changed: their rates must be solved again with the new model.
        """
        n = self.n[idx] if isinstance(self.n, np.ndarray) else np.full(len(idx), self.n)
        changed, ends = [], []
        for j in np.flatnonzero((flag | (self.probing[idx] & (K == n - 1))) & live).tolist():
            i, k = int(idx[j]), int(K[j])
            if self.probing[i]:
                if k < n[j] - 1:  # the candidate has run: the fixed point goes on
                    ends.append((i, k))
                    live[j] = False  # it goes back to the start of its transition
                    continue
                self.end_probe(i)  # the run ends inside the candidate: it stands
                if not flag[j]:
                    continue
            cond = self.conds[i]
            try:
                new = self.next_condition(i, k, mon[j])
            except (_Serial, ValueError) as e:
                self.decide_failed(i, e)
                live[j] = False
                continue
            if new is not cond:
                self.transitions[i].append((float(self.run_t(i)[k]), new.name, new.transition))
                self.set_condition(i, new, k)
                changed.append(j)
        if ends:
            self.queue_probes(ends)
        return changed

    def queue_probes(self, ends) -> None:
        """Runs whose candidate has ended (``(run, end sample)`` pairs): to
        :meth:`probe_ends` now, or to wait there for others (:attr:`PROBE_WAIT`)."""
        if not self.PROBE_WAIT:
            self.probe_ends(ends)
            return
        for i, _ in ends:
            self.waiting[i] = True
        self._pending.extend(ends)

    def stepping(self) -> np.ndarray:
        """The runs that step in this pass: the active ones not waiting, once the waiting
        ones have gone through :meth:`probe_ends` when the first of them has waited
        :attr:`PROBE_WAIT` passes, or when no other run would step."""
        if self._pending:
            self._waited += 1
            if (self._waited > self.PROBE_WAIT
                    or not (self.active & ~self.waiting).any()):
                ends, self._pending, self._waited = self._pending, [], 0
                self.waiting[:] = False
                self.probe_ends(ends)
        return np.flatnonzero(self.active & ~self.waiting)

    # -- the matched output quartic, for many runs (Sec. 5) -------------------------
    # A batch names, for these: ``run_t(i)`` (run i's times), ``run_dt(i)``, the hooks
    # ``exit_rates_many``, ``reclose_many``, ``move_coordinate``, ``probe_lost`` and
    # ``probe_failed``, and ``restarted(i)`` (what it forgets when a run goes back).
    def start_probe(self, i: int, k: int, probe) -> None:
        """Run ``i`` starts the matched quartic's fixed point at sample ``k``: it follows
        the first candidate (``probe``: the iterate generator and the start values of
        :func:`~p3rlib.arms.policy.next_deferring_matched`)."""
        self.probes[i] = {"it": probe[0], "start": probe[1], "k0": k}
        self.probing[i] = True

    def end_probe(self, i: int) -> None:
        self.probes.pop(i, None)
        self.probing[i] = False

    def restart(self, i: int, k0: int, cond: Condition) -> None:
        """Run ``i`` goes back to sample ``k0`` with the output transition ``cond``."""
        self.set_condition(i, cond)
        self.transitions[i][-1] = (float(self.run_t(i)[k0]), cond.name, cond.transition)
        self.K[i] = k0
        self.restarted(i)

    def probe_ends(self, ends) -> None:
        """Runs whose candidate quartic has run to its end sample: the fixed point goes on.

        ``ends``: ``(run, end sample)`` pairs. As :func:`p3rlib.arms.loop.matched_quartic`,
        for all of them at once: model 1's rate of the coordinate at the end state and
        one model-1 step later give ``g``; each later candidate re-closes that end
        state with the coordinate moved (when that fails, the run follows the new
        candidate from the start of the transition). Every run goes back to the start
        of its transition: with the converged quartic, or with a candidate to follow.
        """
        items = [(i, ke, self.Q[i][ke].copy(), self.conds[i].transition) for i, ke in ends]
        while items:
            idx = np.array([i for i, *_ in items])
            K = np.array([ke for _, ke, *_ in items])
            r0, r1, bad = self.exit_rates_many(idx, K, np.array([qe for *_, qe, _ in items]))
            again = []
            for j, (i, ke, qe, poly) in enumerate(items):
                rates = (r0[j], r1[j]) if not bad[j] else self.probe_lost(i, ke, qe)
                if rates is None:  # handed to the serial code, or failed there
                    continue
                pr, t = self.probes[i], self.run_t(i)
                gx = sw.matched_end_value(rates[0], rates[1], self.run_dt(i), t[ke], poly.t_end)
                try:
                    x, final = pr["it"].send(gx), False
                except StopIteration as stop:
                    x, final = stop.value, True
                except ValueError as e:  # the fixed point did not converge
                    self.probe_failed(i, e)
                    continue
                k0 = pr["k0"]
                cond = Condition(sw.OUTPUT_TRANSITION, sw.quartic(
                    t[k0], self.policies[i].t_out, pr["start"], tuple(x)))
                if final:
                    self.end_probe(i)
                    self.restart(i, k0, cond)
                    continue
                qn = qe.copy()
                self.move_coordinate(i, qn, cond.clearance_target(t[ke]))
                again.append((i, ke, qn, cond))
            items = []
            if again:  # model 2's closure of the moved end states, full Newton steps
                idx = np.array([i for i, *_ in again])
                Qn = np.array([qn for _, _, qn, _ in again])
                ok = self.reclose_many(idx, Qn)
                for j, (i, ke, _, cond) in enumerate(again):
                    if ok[j]:
                        items.append((i, ke, Qn[j], cond.transition))
                    else:  # follow this candidate from the start of the transition
                        self.restart(i, self.probes[i]["k0"], cond)

    # What model 2 imposes on the runs ``idx`` at their times ``t``: the rules of
    # Condition.clearance_target and clearance_rate, over arrays.
    def _poly(self, idx, tau, order):
        """Value (0) or rate (1) of each run's transition polynomial at ``tau``."""
        return sw.transition_rows(self.coef[idx], tau, order)

    def clearance_rate(self, idx, t):
        """Condition.clearance_rate: 0 while holding, the transition's rate (clamped)."""
        out = self._poly(idx, np.clip(t - self.t0[idx], 0.0, self.dur[idx]), 1)
        return np.where(self.code[idx] == _AVOID, 0.0, out)

    def clearance_target(self, idx, t):
        """Condition.clearance_target: the hold, the clamped quintic, the quartic clamped
        to its interval and continued past its end."""
        tau = t - self.t0[idx]
        clamp = self.quintic[idx] | (t <= self.t_end[idx])
        tau = np.where(clamp, np.clip(tau, 0.0, self.dur[idx]), tau)
        return np.where(self.code[idx] == _AVOID, self.hold[idx], self._poly(idx, tau, 0))


class _ArmBatch(_ConditionRows):
    """The stacked state of ``m`` runs and the per-step work on any subset of them.

    Each run has its own sample index ``K[i]``: all runs start together, but the
    matched output quartic sends a run back to the start of its transition once its
    fixed point has converged, while the others go on.
    """

    def __init__(self, scs, kins, method: str, progress):
        self.scs, self.method, self.progress = scs, method, progress
        self.m = M = len(scs)
        sc0 = scs[0]
        mech = sc0.mechanism
        self.policies = [policy_for(sc, method) for sc in scs]
        self.kin = _Stack(kins)
        self.nj = nj = len(mech.joint_names)
        self._revolute = [i for i, kind in enumerate(mech.kinds) if kind != "P"]
        self.n = n = sc0.n_steps
        self.dt = dt = sc0.dt
        self._adams = np.array(adams_weights(dt))  # (dt w) / 24, as ArmStepper's
        self.t = np.arange(n) * dt  # as ArmStepper.t
        self.adams = sc0.predictor == "adams"
        self.main = mech.index(mech.main.joints)
        imposed = [j for j in sc0.model1 if j in mech.arm.joints]
        self.imp = {1: mech.index(imposed),
                    2: mech.index([j for j in imposed if j in sc0.model2])}
        self.cols = {1: np.arange(len(imposed)),
                     2: np.array([i for i, j in enumerate(imposed) if j in sc0.model2],
                                 dtype=int)}
        (swapped,) = [j for j in sc0.model1 if j not in sc0.model2]
        self.a = int(mech.index([swapped])[0])
        self.swap_col = imposed.index(swapped)
        self.models = {1: mech.model(sc0.model1, sc0.length),
                       2: mech.model(sc0.model2, sc0.length)}
        self.sec = {w: md.secondary_index for w, md in self.models.items()}
        self.a_pos = int(np.flatnonzero(self.sec[2] == self.a)[0])
        self.ci = sc0.coordinate.index
        self.coords = [sc.coordinate for sc in scs]
        self.csign = np.array([c.sign for c in self.coords])
        self.coff = np.array([c.offset for c in self.coords])
        self.limit = np.array([sc.clearance_limit for sc in scs])
        # the path of each run, sampled once per distinct path
        keys: dict = {}
        P, V = [], []
        self.pid = np.empty(M, dtype=int)
        for i, sc in enumerate(scs):
            key = _path_key(sc.path)
            if key not in keys:
                keys[key] = len(P)
                p, v = path_samples(sc.path, self.t, mech.arm.planar, mech.main.joints,
                                    mech.main.reference)
                P.append(p)
                V.append(v)
            self.pid[i] = keys[key]
        self.PT, self.VT = np.array(P), np.array(V)
        self.RI = np.array([np.column_stack([sc.imposed_rate(j, self.t) for j in imposed])
                            for sc in scs])  # (m, n, r): model 1's imposed rates
        self.INC = 0.5 * dt * (self.RI[:, :-1] + self.RI[:, 1:])  # the trapezoid rule
        self.arm_index = mech.arm_index
        self.home_pose = mech.arm.home_pose
        self.reference = mech.main.reference  # the 3P3R chain's R_ref (None: base axes)
        self.planar = mech.arm.planar
        self.Q = np.zeros((M, n, nj))
        self.QD = np.zeros((M, n, nj))
        self.MON = np.zeros((M, n))
        self.codes = np.zeros((M, n), dtype=int)
        self.closure = np.zeros((M, n))
        for i, sc in enumerate(scs):
            self.Q[i, 0] = sc.start_state
        e = self.kin.closure(np.arange(M), self.kin.fk(np.arange(M), self.Q[:, 0]))
        self.closure[:, 0] = np.abs(e).max(axis=1)
        self.TE = np.zeros((M, n))  # the tool's deviation from the path at each sample
        self.TE[:, 0] = self.tool_deviation(np.arange(M), np.zeros(M, dtype=int),
                                            self.kin.fk(np.arange(M), self.Q[:, 0]))
        # what the policies read of a run: its times and its rows so far
        self.views = [SimpleNamespace(t=self.t, dt=dt, qd=self.QD[i], monitor=self.MON[i])
                      for i in range(M)]
        self.init_rows(self.policies)
        self.serial: set[int] = set()
        # the chains' products at each run's state K (the closure's last evaluation)
        L1, C, d, _ = self.kin.shape
        self.cache = np.empty((L1, M, C, d, d))
        self.cache_k = np.full(M, -1)

    # -- the pieces of one step -----------------------------------------------------
    def fk_at(self, idx, K, q) -> list:
        """The chains' products at the runs' states: the cache where it holds them."""
        hit = self.cache_k[idx] == K
        if hit.all():
            return self.cache[:, idx]
        miss = np.flatnonzero(~hit)
        fk = np.empty((self.cache.shape[0], len(idx), *self.cache.shape[2:]))
        fk[:, miss] = self.kin.fk(idx[miss], q[miss])
        h = np.flatnonzero(hit)
        fk[:, h] = self.cache[:, idx[h]]
        return fk

    def measure(self, w: int, Ns, inv) -> np.ndarray:
        """The model's unit-free condition number of each ``N_s`` (DaviesModel's test)."""
        model = self.models[w]
        Ns, inv = model.centred(Ns, inv)  # DaviesModel._measure's moments (frame-free)
        scale = getattr(model, "_scale", None)
        if scale is None:
            return np.array([model._measure(a, b) for a, b in zip(Ns, inv, strict=True)])
        r, c, ic = scale
        return ((r @ np.abs(Ns)) * c).max(axis=1) * ((ic @ np.abs(inv)) / r).max(axis=1)

    def rates(self, idx, K, N, model):
        """Eq. (7) for the runs ``idx`` at their samples ``K`` (ArmStepper.solve and
        ArmStepper.monitor_rate on stacks).

        Returns
        -------
        qd : numpy.ndarray, shape (m, n)
        monitor : numpy.ndarray, shape (m,)
        inv : numpy.ndarray, shape (m, r, r)
            Each run's ``N_s^-1`` (for the chord steps of the closure).
        bad : numpy.ndarray of bool
            Runs the serial loop must decide: a model at or near its singularity, or
            model 1 singular where model 2 is in force.
        """
        m = len(idx)
        qd = np.zeros((m, self.nj))
        qd[:, self.main] = self.VT[self.pid[idx], K]
        r = len(self.sec[1])
        inv = np.empty((m, r, r))
        mon = np.empty(m)
        bad = np.zeros(m, dtype=bool)
        RI = self.RI[idx, K]
        for w in (1, 2):
            pos = np.flatnonzero(model == w)
            if not pos.size:
                continue
            s = self.sec[w]
            Np = N[pos]
            Ns = Np[:, :, s]
            if self.imp[w].size:
                qd[pos[:, None], self.imp[w]] = RI[pos][:, self.cols[w]]
            if w == 2:
                ii = idx[pos]
                qd[pos, self.ci] = self.csign[ii] * self.clearance_rate(ii, self.t[K[pos]])
            with np.errstate(all="ignore"):
                Ni, sing = _inverses(Ns)
                cond = self.measure(w, Ns, Ni)
                bad[pos] = sing | ~(cond < _NEAR)
                x = np.einsum("pij,pj->pi", Ni, np.einsum("prn,pn->pr", Np, qd[pos]))
                qd[pos[:, None], s] = -x
                inv[pos] = Ni
                if w == 1:
                    mon[pos] = self.csign[idx[pos]] * qd[pos, self.ci]
                else:
                    n_a = -np.einsum("pj,pj->p", Ni[:, self.a_pos], Np[:, :, self.ci])
                    tiny = ~(np.abs(n_a) >= 1e-12)
                    bad[pos] |= tiny
                    rr = RI[pos, self.swap_col]
                    mon[pos] = self.csign[idx[pos]] * (
                        qd[pos, self.ci] + ((rr - qd[pos, self.a]) / np.where(tiny, 1.0, n_a))
                        * 1.0)
        return qd, mon, inv, bad

    def may_switch(self, idx, K, q, mon):
        """:meth:`may_switch_rows` for the runs ``idx`` at their states ``q`` (rows)."""
        before = (self.csign[idx] * self.QD[idx, np.maximum(K - 1, 0), self.ci]
                  if self.anticipate[idx].any() else None)
        x = self.csign[idx] * (q[:, self.ci] - self.coff[idx])
        return self.may_switch_rows(idx, K, mon, x, before, self.t[K], self.dt)

    def next_condition(self, i: int, k: int, monitor_rate: float) -> Condition:
        """The policy's condition for run ``i`` at sample ``k``.

        The matched output quartic is not solved here: the run starts its fixed point
        iteration instead (the first candidate), which :meth:`probe_end` takes on
        when the candidate's transition has run.
        """
        cond, probe = next_deferring_matched(self.policies[i], self.conds[i], k, self.Q[i, k],
                                             monitor_rate, self.views[i])
        if probe is not None:
            self.start_probe(i, k, probe)
        return cond

    # the hooks of the matched quartic's driver (_ConditionRows.probe_ends)
    def run_t(self, i: int) -> np.ndarray:
        return self.t

    def run_dt(self, i: int) -> float:
        return self.dt

    def restarted(self, i: int) -> None:
        self.cache_k[i] = -1

    def move_coordinate(self, i: int, q, value: float) -> None:
        q[self.ci] = self.coords[i].joint_value(value)

    def probe_lost(self, i: int, k: int, q):
        self.to_serial(i)  # the serial loop decides this run

    def probe_failed(self, i: int, error: Exception) -> None:
        self.to_serial(i)  # the serial run raises it, with its message

    def decide_failed(self, i: int, error: Exception) -> None:
        self.to_serial(i)  # the serial run decides it, or raises the error

    def reclose_many(self, idx, Q) -> np.ndarray:
        return self.close(idx, Q, np.full(len(idx), 2), None)[1]

    def exit_rates_many(self, idx, K, q):
        """Model 1's rate of the coordinate at samples ``K`` and one model-1 step later,
        for the runs ``idx`` at the states ``q``; and the runs the serial loop decides."""
        one = np.ones(len(idx), dtype=int)
        q = q.copy()
        qd, mon, inv, bad = self.rates(idx, K, self.kin.network(idx, self.kin.fk(idx, q)), one)
        q1 = self.predict(idx, K, q, qd, one, np.zeros(len(idx), dtype=bool))
        _, ok, fk = self.close(idx, q1, one, inv)
        _, mon1, _, bad1 = self.rates(idx, K + 1, self.kin.network(idx, fk), one)
        return mon, mon1, bad | ~ok | bad1

    def predict(self, idx, K, q, qd, model, adams) -> np.ndarray:
        """ArmStepper.predict on stacks: Euler's or the Adams-Bashforth step (``adams``),
        the primaries on their targets at ``t_k+1``."""
        dt = self.dt
        q1 = q + qd * dt
        if adams.any():
            rows = K[adams, None] + np.arange(-3, 1)
            hist = self.QD[idx[adams, None], rows]
            q1[adams] = q[adams] + np.einsum("j,ajn->an", self._adams, hist)
        q1[:, self.main] = self.PT[self.pid[idx], K + 1]
        for w in (1, 2):
            pos = np.flatnonzero(model == w)
            if pos.size and self.imp[w].size:
                q1[pos[:, None], self.imp[w]] = (q[pos][:, self.imp[w]]
                                                  + self.INC[idx[pos], K[pos]][:, self.cols[w]])
        pos = np.flatnonzero(model == 2)
        if pos.size:
            ii = idx[pos]
            q1[pos, self.ci] = self.coff[ii] + self.csign[ii] * self.clearance_target(
                ii, self.t[K[pos] + 1])
        return q1

    def close(self, idx, q, model, inv):
        """The error virtual chain of ArmStepper.close on stacks, in place on ``q``.

        Runs already within the tolerance do not iterate; the others take chord steps
        with ``inv`` (their ``N_s^-1`` at the step's start; none when ``inv`` is None),
        then full Newton steps.

        Returns
        -------
        err : numpy.ndarray
            Each run's closure error.
        ok : numpy.ndarray of bool
            False where the iteration failed (the serial loop decides).
        fk : numpy.ndarray
            The chains' products at the closed states.
        """
        kin = self.kin
        fk = kin.fk(idx, q)
        e = kin.closure(idx, fk)
        err = np.abs(e).max(axis=1)
        ok = np.isfinite(err)
        live = np.flatnonzero(ok & ~(err <= _TOL))
        if live.size:
            self._newton(idx, q, err, ok, fk, live, model[live],
                         None if inv is None else inv[live], e[live])
        return err, ok, fk

    def _newton(self, idx, q, err, ok, fk, live, model, inv, e) -> None:
        """Newton steps of the runs ``idx[live]`` (their models ``model``), all together:
        :func:`~p3rlib.kinematics.closure.close_many` with the stacks' solves."""
        kin = self.kin
        E = np.empty((len(idx), e.shape[1]))  # each run's error twist, as evaluated last
        E[live] = e
        M = np.zeros(len(idx), dtype=int)
        M[live] = model
        I = None
        if inv is not None:
            I = np.empty((len(idx), *inv.shape[1:]))
            I[live] = inv

        def evaluate(live):
            fk_l = kin.fk(idx[live], q[live])
            e_l = kin.closure(idx[live], fk_l)
            fk[:, live] = fk_l
            E[live] = e_l
            return np.abs(e_l).max(axis=1)

        def correct(live, it):
            e_l = E[live]
            sing = np.zeros(len(live), dtype=bool)
            if I is not None and it < _CHORD:
                dq = np.einsum("pij,pj->pi", I[live], e_l)
            else:  # a full step with N_s at the current q
                N = kin.network(idx[live], fk[:, live])
                dq = np.empty_like(e_l)
                for w in (1, 2):
                    g = np.flatnonzero(M[live] == w)
                    if g.size:
                        dq[g], sing[g] = _solves(N[g][:, :, self.sec[w]], e_l[g])
            for w in (1, 2):
                g = np.flatnonzero((M[live] == w) & ~sing)
                if g.size:
                    q[live[g][:, None], self.sec[w]] -= dq[g]
            return sing

        close_many(live, err, ok, evaluate, correct, tol=_TOL, max_iter=_MAX_ITER,
                   accept=_ACCEPT, chord=_CHORD if inv is not None else 0)

    # -- one pass of the loop over every active run ---------------------------------
    def to_serial(self, i: int) -> None:
        if self.active[i]:
            self.active[i] = False
            self.serial.add(int(i))
            self.end_probe(i)

    def finish(self, i: int) -> None:
        self.active[i] = False
        self.end_probe(i)
        if self.progress is not None:
            self.progress(1)

    def step(self) -> None:
        """Every active run does one step from its own sample."""
        idx = np.flatnonzero(self.active)
        K = self.K[idx]
        q = self.Q[idx, K]
        model = np.where(self.code[idx] == _MON, 1, 2)
        fk = self.fk_at(idx, K, q)
        N = self.kin.network(idx, fk)
        qd, mon, inv, bad = self.rates(idx, K, N, model)
        for j in np.flatnonzero(bad):
            self.to_serial(idx[j])
        live = self.active[idx].copy()
        self.MON[idx[live], K[live]] = mon[live]
        changed = self.switch_runs(idx, K, self.may_switch(idx, K, q, mon), mon, live)
        if changed:
            ch = np.array(changed)
            model[ch] = np.where(self.code[idx[ch]] == _MON, 1, 2)
            qd_c, _, inv_c, bad_c = self.rates(idx[ch], K[ch], N[ch], model[ch])
            qd[ch], inv[ch] = qd_c, inv_c
            for j in ch[bad_c]:
                self.to_serial(idx[j])
        live &= self.active[idx]
        il, kl = idx[live], K[live]
        self.QD[il, kl] = qd[live]
        self.codes[il, kl] = self.code[il]
        last = live & (K == self.n - 1)
        for i in idx[last]:
            self.finish(i)
        go = np.flatnonzero(live & ~last)
        if go.size:
            self.advance(idx[go], K[go], q[go], qd[go], inv[go], model[go])

    def advance(self, idx, K, q, qd, inv, model) -> None:
        """ArmStepper.advance for the runs ``idx``: predictor, primaries on target, closure."""
        adams = adams_ready(K, self.since[idx]) if self.adams else np.zeros(len(idx), dtype=bool)
        q1 = self.predict(idx, K, q, qd, model, adams)
        guess = q1.copy()
        err, ok, fk = self.close(idx, q1, model, inv)
        # a correction far beyond what the predictor can miss by means the iteration
        # left the run's branch (a virtual chain at its singularity, say): whichever
        # branch the serial loop takes there is its own, so the serial loop decides
        leap = np.abs(q1 - guess).max(axis=1)
        ok &= leap <= _LEAP + _LEAP_RATE * self.dt * np.abs(qd).max(axis=1)
        for j in np.flatnonzero(~ok):
            self.to_serial(idx[j])
        keep = ok & self.active[idx]
        ik, k1 = idx[keep], K[keep] + 1
        self.Q[ik, k1] = q1[keep]
        self.closure[ik, k1] = err[keep]
        self.K[ik] = k1
        self.cache[:, ik] = fk[:, keep]
        self.TE[ik, k1] = self.tool_deviation(ik, k1, fk[:, keep])
        self.cache_k[ik] = k1

    # -- the results ----------------------------------------------------------------
    def tool_deviation(self, idx, K, fk) -> np.ndarray:
        """Largest deviation of the runs' tools from their paths at samples ``K`` (as the
        serial loop's tool error: the arm's own forward kinematics, from ``fk``)."""
        T = fk[self.kin.lengths[0], :, 0] @ self.home_pose
        P = self.PT[self.pid[idx], K]
        if self.planar:
            d = np.column_stack([T[:, 0, 2] - P[:, 0], T[:, 1, 2] - P[:, 1],
                                 wrap_angle(np.arctan2(T[:, 1, 0], T[:, 0, 0]) - P[:, 2])])
            return np.abs(d).max(axis=1)
        dp = np.abs(T[:, :3, 3] - P[:, :3]).max(axis=1)
        Rd = _xyz_rotations(P[:, 3], P[:, 4], P[:, 5])
        if self.reference is not None:
            Rd = self.reference @ Rd
        E = np.swapaxes(Rd, 1, 2) @ T[:, :3, :3]
        s = 0.5 * np.column_stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0],
                                   E[:, 1, 0] - E[:, 0, 1]])
        ang = np.arctan2(np.linalg.norm(s, axis=1), (np.trace(E, axis1=1, axis2=2) - 1.0) / 2.0)
        return np.maximum(dp, ang)

    def result(self, j: int) -> Result:
        """Run ``j`` as the serial loop gives it (its step check included)."""
        sc, dt = self.scs[j], self.dt
        q, qd = self.Q[j].copy(), self.QD[j].copy()
        check_steps(self.t, q, qd, self._revolute, sc.mechanism.joint_names)
        qdd = accelerations(qd, dt, sc.differentiation)
        names = np.array(sw.CONDITIONS)
        return Result(sc, self.policies[j].method, sc.mechanism.joint_names, self.t.copy(),
                         q, qd, qdd, names[self.codes[j]], self.MON[j].copy(),
                         self.closure[j].copy(), self.TE[j].copy(),
                         tuple(self.transitions[j]))


def _inverses(Ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverses of a stack of matrices, and which are exactly singular (NaN there)."""
    try:
        return np.linalg.inv(Ns), np.zeros(len(Ns), dtype=bool)
    except np.linalg.LinAlgError:
        out = np.full(Ns.shape, np.nan)
        sing = np.zeros(len(Ns), dtype=bool)
        for j, A in enumerate(Ns):
            try:
                out[j] = np.linalg.inv(A)
            except np.linalg.LinAlgError:
                sing[j] = True
        return out, sing


def _solves(J: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``J^-1 e`` of a stack, and which ``J`` are exactly singular."""
    try:
        return np.linalg.solve(J, e[..., None])[..., 0], np.zeros(len(J), dtype=bool)
    except np.linalg.LinAlgError:
        out = np.full(e.shape, np.nan)
        sing = np.zeros(len(J), dtype=bool)
        for j, (A, b) in enumerate(zip(J, e, strict=True)):
            try:
                out[j] = np.linalg.solve(A, b)
            except np.linalg.LinAlgError:
                sing[j] = True
        return out, sing


def _xyz_rotations(a, b, c) -> np.ndarray:
    """``Rx(a) Ry(b) Rz(c)`` of many angle triples (the 3P3R chain's orientation)."""
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    one, zero = np.ones_like(a), np.zeros_like(a)
    Rx = np.stack([one, zero, zero, zero, ca, -sa, zero, sa, ca], -1).reshape(-1, 3, 3)
    Ry = np.stack([cb, zero, sb, zero, one, zero, -sb, zero, cb], -1).reshape(-1, 3, 3)
    Rz = np.stack([cc, -sc, zero, sc, cc, zero, zero, zero, one], -1).reshape(-1, 3, 3)
    return Rx @ Ry @ Rz


# -- the entry point ------------------------------------------------------------------

def simulate_arm_batch(scenarios: Sequence[ArmScenario], method: str = "smooth", *,
                       chunk: int = BATCH_SIZE,
                       progress: Callable[[int], None] | None = None) -> list:
    """Simulate many :class:`~p3rlib.arms.loop.ArmScenario` runs, ``chunk`` at a time in
    lock-step.

    Parameters
    ----------
    scenarios : sequence of ArmScenario
        One per run. They share the mechanism's structure (the same arm, joint names,
        task and models) and the method's settings (``dt``, ``duration``, ``t_in``,
        ``t_out``, ``trigger``, ``output_end``, ``differentiation``, ``predictor``,
        ``length``); each may have its own obstacle (its own
        :class:`~p3rlib.arms.tasks.TaskMechanism`), ``q0``, ``clearance_limit``,
        ``joint_rates`` and ``path``. A path is sampled once for the runs that share
        it (the same object, or equal frozen dataclasses such as
        :class:`~p3rlib.arms.examples.CirclePath`).
    method : {"abrupt", "smooth"}
        The switching method of every run (its policy: :func:`~p3rlib.arms.loop.policy_for`).
    chunk : int
        Runs advanced together (memory grows with ``chunk`` times the samples).
    progress : callable, optional
        Called with ``1`` each time a run finishes (e.g. a tqdm bar's ``update``). It is
        the caller's code: an exception it raises stops the batch and propagates as it is.

    Returns
    -------
    list
        One entry per scenario, in order: its :class:`~p3rlib.arms.loop.Result`
        (the numbers of :func:`~p3rlib.arms.loop.simulate_arm` to round-off), or the
        ``ValueError`` the serial run raises (a singular model, a path leaving the
        reach), with its message.

    Raises
    ------
    ValueError
        An empty list, something that is not an ArmScenario, runs of different
        structures or settings (naming the first difference), an unknown method, a
        bad ``chunk``.

    Examples
    --------
    The Panda's sphere 2 cm lower and 2 cm higher, batched against the serial loop:

    >>> from p3rlib.arms import panda_example, panda_layout, simulate_arm
    >>> c = panda_layout().centre
    >>> scs = [panda_example(dt=0.002, centre=c + [0, 0, dz]) for dz in (-0.02, 0.02)]
    >>> runs = simulate_arm_batch(scs, "smooth")
    >>> [len(r.switches()) for r in runs]
    [4, 4]
    >>> bool(np.abs(runs[1].qd - simulate_arm(scs[1], "smooth").qd).max() < 1e-9)
    True
    """
    if isinstance(scenarios, (str, bytes, dict, ArmScenario)) or not isinstance(
            scenarios, Sequence):
        raise ValueError("scenarios must be a sequence of ArmScenario (one per run), got "
                         f"{type(scenarios).__name__}")
    if not len(scenarios):
        raise ValueError("scenarios is empty: give at least one ArmScenario")
    for i, sc in enumerate(scenarios):
        if not isinstance(sc, ArmScenario):
            raise ValueError(f"scenarios[{i}] must be an ArmScenario, got {type(sc).__name__}")
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"method must be 'abrupt' or 'smooth', got {describe_value(method)}")
    check_count(chunk, "chunk")
    check_progress(progress)
    scs = list(scenarios)
    kins = [_Kinematics(sc.mechanism) for sc in scs]
    _check_same(scs, kins)
    out: list = []
    for lo in range(0, len(scs), chunk):
        out.extend(_run_chunk(scs[lo:lo + chunk], kins[lo:lo + chunk], method, progress))
    return out


def _run_chunk(scs, kins, method, progress) -> list:
    b = _ArmBatch(scs, kins, method, progress)
    enabled = gc.isenabled()
    gc.disable()  # the loop allocates many short-lived arrays and no cycles
    try:  # a threaded BLAS only waits on itself for thousands of small solves
        with one_blas_thread():
            while b.active.any():
                b.step()
    finally:
        if enabled:
            gc.enable()
    out: list = []
    for j, sc in enumerate(scs):
        if j in b.serial:
            try:
                out.append(simulate_arm(sc, method, limits=None))  # as the batch
            except ValueError as e:
                out.append(e)
            if progress is not None:
                progress(1)
        else:
            try:
                out.append(b.result(j))
            except ValueError as e:  # the step check
                out.append(e)
    return out
