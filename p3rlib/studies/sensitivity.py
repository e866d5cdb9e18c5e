"""Sensitivity sweep: peak accelerations and minimum clearance against t_in and speed.

The paper argues that abrupt switching only suits slow motions and that the
input transition must be long enough to respect the actuators. This module runs
the smooth method over a grid of input-transition times ``t_in`` and speed
factors, and collects for every run the approach rate of the clearance at
detection, the peak acceleration of each robot joint and the minimum clearance.

A speed factor ``f`` runs the same path ``f`` times faster: the trajectory rate
and the carriage velocity are multiplied by ``f`` and the experiment time divided
by it, so the geometry of the motion is unchanged and every velocity scales by
``f`` (the approach rate at detection too).

The runs go through the batched engine (:func:`p3rlib.p3r.batch.simulate_batch`):
a chunk of up to a few thousand runs (one per worker) advances in lock-step in one
process (a chunk under a few hundred runs goes one by one through the float kernel),
and the chunks are spread over processes with
:mod:`concurrent.futures`; a progress bar (tqdm) counts the runs as they end. A grid
too big for one machine is a :class:`SweepPlan`: its chunks go to any executor (a
Dask cluster, ``concurrent.futures``), :func:`run_chunk` runs one, and
:meth:`SweepPlan.assemble` puts the rows back into a :class:`SweepResult`.

The workers are capped by the number of runs and of usable CPUs, they ignore Ctrl-C
(the parent handles it), they are terminated when the sweep ends with an exception
(Ctrl-C, SIGTERM turned into an exception by the command line), and they end
themselves when their parent dies (``kill -9``): ``PR_SET_PDEATHSIG`` on Linux, and
a check of the parent before each chunk elsewhere.
"""

from __future__ import annotations

import ctypes
import dataclasses
import json
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..arms.loop import accelerations, sample_count
from ..files import write_file
from ..kinematics.screws import check_count, describe_value
from ..p3r.batch import BATCH_SIZE, simulate_batch
from ..p3r.scenario import Scenario, load_scenario
from ..p3r.simulation import simulate
from .work import check_work

__all__ = ["scaled", "RunMetrics", "run_metrics", "metrics_of", "SweepResult", "SweepPlan",
           "plan_sweep", "run_chunk", "sweep", "usable_cpus", "MAX_RUNS"]

#: Largest grid :func:`sweep` accepts: a run takes about 4 ms of one core in the
#: batched engine, so a million runs is an hour of computing; a larger grid is a typo.
MAX_RUNS = 1_000_000

#: Most runs :func:`sweep` puts in one chunk: the 2,500-run grid on two workers is
#: one chunk of 1,250 runs each (``benchmarks/bench_sweep.py --chunks``).
_SWEEP_CHUNK = 4 * BATCH_SIZE

_ROBOT = slice(0, 4)  # A B C D
_PR = 5


def scaled(scenario: Scenario, factor: float) -> Scenario:
    """The same path ``factor`` times faster (rate and v_A times f, duration over f).

    Examples
    --------
    >>> s = scaled(Scenario(), 2.0)
    >>> s.duration, round(s.trajectory.rate / Scenario().trajectory.rate, 12), s.v_A
    (0.5, 2.0, -0.2)
    """
    f = float(factor)
    if not math.isfinite(f) or f <= 0:
        raise ValueError(f"speed factor must be a positive number, got {factor!r}")
    return scenario.replace(duration=scenario.duration / f, v_A=scenario.v_A * f,
                          trajectory={"rate": scenario.trajectory.rate * f})


class RunMetrics(NamedTuple):
    """What :func:`run_metrics` measures of one smooth run.

    Attributes
    ----------
    approach : float
        |clearance rate| at detection in m/s (NaN when the limit is never reached).
    peaks : numpy.ndarray, shape (4,)
        Peak |qdd| of A (m/s^2), B, C, D (rad/s^2).
    min_clearance : float
        Smallest clearance of the run, m.
    status : str
        ``"ok"``, or the error message when the run failed.

    Examples
    --------
    >>> RunMetrics(0.9, np.zeros(4), 0.75, "ok").status
    'ok'
    """

    approach: float
    peaks: np.ndarray
    min_clearance: float
    status: str


def run_metrics(scenario: Scenario) -> RunMetrics:
    """Metrics of one smooth run: approach rate, peak |qdd| per robot joint, min clearance.

    Examples
    --------
    >>> m = run_metrics(Scenario())
    >>> m.status, round(m.approach, 2), m.peaks.shape, bool(m.min_clearance < 0.8)
    ('ok', 0.9, (4,), True)
    """
    try:
        r = simulate(scenario, "smooth")
    except ValueError as e:
        return metrics_of(e)
    return metrics_of(r)


def metrics_of(run) -> RunMetrics:
    """:class:`RunMetrics` of a finished run, or of the ``ValueError`` a run raised.

    Examples
    --------
    >>> metrics_of(ValueError("out of reach")).status
    'out of reach'
    """
    if isinstance(run, Exception):
        return RunMetrics(math.nan, np.full(4, math.nan), math.nan, str(run))
    return _metrics(run, run.qdd[:, _ROBOT])


def _metrics(run, qdd) -> RunMetrics:
    """:class:`RunMetrics` of a finished run whose robot joints' accelerations are ``qdd``."""
    ks = np.flatnonzero(run.condition != "monitoring")
    approach = abs(float(run.monitor_rate[ks[0]])) if ks.size else math.nan
    peaks = np.abs(qdd).max(axis=0)
    return RunMetrics(approach, peaks, float(run.q[:, _PR].min()), "ok")


def _summary(run) -> RunMetrics:
    """:func:`metrics_of` as :func:`~p3rlib.p3r.batch.simulate_batch`'s ``summary``.

    ``run`` has no ``qdd`` (a namespace of the run's arrays, or a Result): the
    accelerations of the robot joints alone, by the Result's own rule
    (:func:`~p3rlib.arms.loop.accelerations`, column by column, so the same numbers
    as ``qdd[:, :4]``).
    """
    sc = run.scenario
    return _metrics(run, accelerations(run.qd[:, _ROBOT], sc.dt, sc.differentiation))


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask where known, else ``os.cpu_count``).

    Examples
    --------
    >>> usable_cpus() >= 1
    True
    """
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


_PARENT = None  # in a worker: the pid of the process that started it


_TICKS = None  # in a worker: the queue its finished runs are counted on (the progress bar)


def _worker_init(parent: int, ticks=None) -> None:
    """Pool initializer: die with the parent; leave Ctrl-C and SIGTERM to it.

    ``ticks``: a queue the worker puts the number of each batch of finished runs on,
    so that the parent's progress bar moves within a chunk.
    """
    global _PARENT, _TICKS
    _TICKS = ticks
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler (forked)
    if sys.platform.startswith("linux"):
        try:  # SIGKILL this worker when its parent dies, even by kill -9
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    _PARENT = parent
    if os.getppid() != parent:  # the parent died before prctl
        os._exit(1)


def _orphaned() -> bool:
    return _PARENT is not None and os.getppid() != _PARENT


def run_chunk(chunk, progress=None) -> list[tuple]:
    """Run one chunk of a :class:`SweepPlan`: its rows
    ``(i, j, approach, peaks, low, status, plan)``, ``plan`` the plan's fingerprint
    (:attr:`SweepPlan.fingerprint`, carried by each job), so that
    :meth:`SweepPlan.assemble` knows the rows of its own plan from any other.

    A module-level function of picklable arguments, so any executor can call it
    (``concurrent.futures``, Dask's ``client.map``). The chunk's runs advance
    together in the batched engine. ``progress`` (optional) is called with 1 as
    each run finishes.

    Examples
    --------
    >>> plan = plan_sweep(t_in=[0.2], speed=[1.0])
    >>> [(i, j, status) for i, j, *_, status, _ in run_chunk(plan.chunks[0])]
    [(0, 0, 'ok')]
    """
    if not (isinstance(chunk, (tuple, list)) and len(chunk) == 2
            and isinstance(chunk[1], (tuple, list))):
        raise ValueError(f"chunk must be one of SweepPlan.chunks, (scenario dict, jobs), got "
                         f"{describe_value(chunk)}")
    sc_dict, jobs = chunk
    if _orphaned():  # the parent is gone (no PDEATHSIG on this system)
        os._exit(1)
    base = load_scenario(sc_dict)
    scs = _scenarios(base, jobs)
    # each finished run straight to its metrics (no Result: its accelerations of all
    # ten joints and its tool error cost more than the metrics themselves)
    rows = simulate_batch(scs, "smooth", chunk=max(1, len(scs)), progress=progress,
                          summary=_summary)
    return [(i, j, *(r if isinstance(r, RunMetrics) else metrics_of(r)),
             job[4] if len(job) > 4 else None)
            for job, r in zip(jobs, rows, strict=True) for i, j in [job[:2]]]


def _scenarios(base: Scenario, jobs) -> list[Scenario]:
    """``scaled(base.replace(t_in=t_in), f)`` of every job, one validation each.

    A chunk holds a few speeds and a few ``t_in``: each speed is scaled once, and each
    run is that with its ``t_in``, the same fields (a Scenario checks each field alone
    or against ``dt``, so the same ones pass). Should any fail, the runs are made as
    the formula says, which raises its error.
    """
    speeds: dict = {}
    try:
        for _, _, _, f, *_ in jobs:
            if f not in speeds:
                speeds[f] = scaled(base, f)
        return [speeds[f].replace(t_in=t_in) for _, _, t_in, f, *_ in jobs]
    except ValueError:
        return [scaled(base.replace(t_in=t_in), f) for _, _, t_in, f, *_ in jobs]


def _counted_chunk(chunk) -> list[tuple]:
    """:func:`run_chunk` in a pool worker, counting finished runs on its queue."""
    if _TICKS is None:
        return run_chunk(chunk)
    done = [0]

    def tick(n: int) -> None:  # a message every few runs: the bar, not the pipe, is the point
        done[0] += n
        if done[0] >= 8:
            _TICKS.put(done[0])
            done[0] = 0

    rows = run_chunk(chunk, tick)
    if done[0]:
        _TICKS.put(done[0])
    return rows


def _follow(ticks, bar) -> None:
    """Move ``bar`` by what the workers count on ``ticks`` until a ``None`` arrives."""
    while (n := ticks.get()) is not None:
        bar.update(n)


def _stop(pool: ProcessPoolExecutor) -> None:
    """Shut the pool down now: cancel what is queued, terminate the running workers."""
    terminate = getattr(pool, "terminate_workers", None)  # Python 3.14
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    if terminate is not None:
        try:
            terminate()
        except Exception:  # noqa: BLE001 - already shut down
            pass
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(5)


@dataclass(frozen=True)
class SweepResult:
    """Grid of smooth runs over ``t_in`` (rows) and speed factor (columns).

    Attributes
    ----------
    t_in : numpy.ndarray, shape (m,)
        Input-transition times, s.
    speed : numpy.ndarray, shape (k,)
        Speed factors (1 = the paper's motion).
    approach : numpy.ndarray, shape (m, k)
        Clearance approach rate at detection, m/s.
    peaks : numpy.ndarray, shape (m, k, 4)
        Peak |qdd| of A (m/s^2), B, C, D (rad/s^2).
    min_clearance : numpy.ndarray, shape (m, k)
        Smallest clearance, m.
    failures : dict
        ``(i, j) -> message`` for runs that raised (saved and loaded with the grid).
    seconds : float
        Wall time of the sweep.
    workers : int
        Processes used (after the cap by runs and CPUs).
    clearance_limit : float
        ``q_lim`` of the base scenario, m (the contour of the clearance map).

    Examples
    --------
    >>> r = sweep(t_in=[0.2, 0.3], speed=[1.0], workers=1, progress=False)
    >>> r.peaks.shape, r.runs
    ((2, 1, 4), 2)
    """

    t_in: np.ndarray
    speed: np.ndarray
    approach: np.ndarray
    peaks: np.ndarray
    min_clearance: np.ndarray
    failures: dict
    seconds: float
    workers: int
    clearance_limit: float = Scenario.clearance_limit

    @property
    def runs(self) -> int:
        """Number of simulations in the grid."""
        return self.t_in.size * self.speed.size

    def save(self, path) -> None:
        """Write the grid to a ``.npz`` file (the failures as a JSON string).

        A path is written by the rules of :mod:`p3rlib.files`; an open binary file
        is written to directly.
        """
        if not hasattr(path, "write"):
            def write(staged):
                with open(staged, "wb") as f:  # a file object: numpy would append .npz
                    self.save(f)
            write_file(path, write)
            return
        failures = json.dumps([[int(i), int(j), str(m)]
                               for (i, j), m in sorted(self.failures.items())])
        np.savez_compressed(path, t_in=self.t_in, speed=self.speed, approach=self.approach,
                            peaks=self.peaks, min_clearance=self.min_clearance,
                            seconds=self.seconds, workers=self.workers,
                            clearance_limit=self.clearance_limit,
                            failures=np.array(failures))

    @classmethod
    def load(cls, path) -> SweepResult:
        """Read a grid written by :meth:`save` (older files without failures too)."""
        with np.load(path) as d:
            limit = float(d["clearance_limit"]) if "clearance_limit" in d.files else (
                Scenario.clearance_limit)  # grids saved before the limit was stored
            failures = ({(i, j): m for i, j, m in json.loads(str(d["failures"]))}
                        if "failures" in d.files else {})  # saved before failures were
            return cls(d["t_in"], d["speed"], d["approach"], d["peaks"], d["min_clearance"],
                       failures, float(d["seconds"]), int(d["workers"]), limit)


@dataclass(frozen=True)
class SweepPlan:
    """A sweep's grid cut into chunks of runs, for :func:`run_chunk` on any executor.

    Attributes
    ----------
    scenario : Scenario
        The base scenario.
    t_in, speed : numpy.ndarray
        The grid's axes.
    chunks : list of (dict, list)
        Each chunk: the base scenario as a dict and its jobs ``(i, j, t_in, speed, plan)``,
        ``plan`` the :attr:`fingerprint` that :func:`run_chunk` copies into each row.

    Examples
    --------
    Spread the chunks over any executor and put the rows back together:

    >>> from concurrent.futures import ThreadPoolExecutor
    >>> plan = plan_sweep(t_in=[0.2, 0.3], speed=[1.0], chunk=1)
    >>> with ThreadPoolExecutor(2) as pool:
    ...     result = plan.assemble(pool.map(run_chunk, plan.chunks))
    >>> len(plan.chunks), result.peaks.shape, result.failures
    (2, (2, 1, 4), {})
    """

    scenario: Scenario
    t_in: np.ndarray
    speed: np.ndarray
    chunks: list

    @property
    def runs(self) -> int:
        """Number of simulations in the grid."""
        return self.t_in.size * self.speed.size

    @property
    def fingerprint(self) -> str:
        """A digest of what the plan computes (the scenario, both axes, so the grid): every
        job and every row of :func:`run_chunk` carries it.

        Examples
        --------
        >>> a = plan_sweep(t_in=[0.2], speed=[1.0])
        >>> a.fingerprint == plan_sweep(t_in=[0.2], speed=[1.0]).fingerprint
        True
        >>> a.fingerprint == plan_sweep(t_in=[0.2], speed=[1.5]).fingerprint
        False
        """
        return _fingerprint(self.scenario.to_dict(), self.t_in, self.speed)

    def assemble(self, rows, seconds: float = math.nan, workers: int = 1,
                 progress=None) -> SweepResult:
        """The :class:`SweepResult` of the rows of every chunk (lists of rows, any order).

        ``progress`` (optional) is called with the number of runs of each chunk.

        Raises
        ------
        ValueError
            Saying which: a row that is not one of :func:`run_chunk`, a row of another
            plan (another scenario, other axes or grid: its fingerprint differs), a run
            outside the grid, a run that appears twice, or runs missing.
        """
        m, k = shape = (self.t_in.size, self.speed.size)
        mine = self.fingerprint
        approach, low = np.full(shape, math.nan), np.full(shape, math.nan)
        peaks = np.full((*shape, 4), math.nan)
        seen = np.zeros(shape, dtype=int)
        failures = {}
        try:
            rows = iter(rows)
        except TypeError:
            raise ValueError(f"rows must be the lists of rows run_chunk returns, one per "
                             f"chunk, got {describe_value(rows)}") from None
        for n, chunk in enumerate(rows):
            if not isinstance(chunk, (list, tuple)):
                try:
                    chunk = list(chunk)
                except TypeError:
                    raise ValueError(f"chunk {n} of the rows is not a list of rows of "
                                     f"run_chunk: {describe_value(chunk)}") from None
            for row in chunk:
                if not isinstance(row, (tuple, list)) or len(row) != 7:
                    raise ValueError(f"chunk {n} holds a row that is not one of run_chunk's "
                                     f"(i, j, approach, peaks, low, status, plan): "
                                     f"{describe_value(row)}")
                i, j, a, p, low_ij, status, plan = row
                if plan != mine:
                    raise ValueError(
                        f"chunk {n} holds rows of another plan (fingerprint "
                        f"{describe_value(plan)}, this plan's is {mine!r}): its scenario, "
                        f"axes or grid differ; assemble each plan's rows with that plan")
                if not (isinstance(i, (int, np.integer)) and isinstance(j, (int, np.integer))
                        and 0 <= i < m and 0 <= j < k):
                    raise ValueError(f"chunk {n} holds run ({describe_value(i)}, "
                                     f"{describe_value(j)}), outside this plan's {m} x {k} "
                                     f"grid")
                approach[i, j], peaks[i, j], low[i, j] = a, p, low_ij
                seen[i, j] += 1
                if seen[i, j] > 1:
                    raise ValueError(f"run ({i}, {j}) of the grid appears {seen[i, j]} times "
                                     f"in the rows (again in chunk {n}); every run must "
                                     f"appear once")
                if status != "ok":
                    failures[(int(i), int(j))] = status
            if progress is not None:
                progress(len(chunk))
        if np.any(seen != 1):
            gaps = np.argwhere(seen == 0)
            i, j = gaps[0]
            raise ValueError(f"run ({i}, {j}) of the grid appears 0 times in the rows "
                             f"({len(gaps)} of the {m * k} runs are missing); every run "
                             f"must appear once")
        return SweepResult(self.t_in, self.speed, approach, peaks, low, failures, seconds,
                           workers, self.scenario.clearance_limit)


def _fingerprint(scenario: dict, t_in: np.ndarray, speed: np.ndarray) -> str:
    """16 hex digits of SHA-256 over the scenario and the exact axis values."""
    import hashlib

    text = json.dumps({"scenario": scenario, "t_in": [float(x).hex() for x in t_in],
                       "speed": [float(x).hex() for x in speed]}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _values(values, name: str) -> np.ndarray:
    """``values`` as a float array, or a ValueError naming ``name`` (no generators, sets,
    strings, booleans or complex numbers)."""
    bad = ValueError(f"{name} must be a sequence of positive numbers, got "
                     f"{type(values).__name__}")
    if isinstance(values, (str, bytes, dict, set, frozenset)) or not hasattr(values, "__len__"):
        raise bad
    try:
        raw = np.asarray(values)
        out = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise bad from None
    if raw.size and raw.dtype.kind not in "iuf":
        raise bad
    return out


def plan_sweep(scenario=None, t_in=None, speed=None, chunk: int | None = None,
               deal: bool = False) -> SweepPlan:
    """The grid of :func:`sweep` cut into chunks of at most ``chunk`` runs.

    Parameters
    ----------
    scenario, t_in, speed
        As for :func:`sweep`.
    chunk : int, optional
        Runs per chunk (default :data:`p3rlib.p3r.batch.BATCH_SIZE`). A chunk runs
        in lock-step in one process; more chunks spread over more workers.
    deal : bool
        Deal the runs out to the chunks in turn, as cards, instead of cutting the grid
        into consecutive runs: each chunk is then a sample of the whole grid (for two
        chunks and an even number of speeds, every ``t_in`` at every other speed).
        The runs cost unequally: the long transitions at high speeds leave the reach,
        each such run handed to the serial code to fail with its message (cut in two,
        the 50 x 50 grid's half with the 417 runs leaving it took 40 % longer than the
        other); dealt chunks take equal times.

    Examples
    --------
    >>> plan = plan_sweep(t_in=[0.1, 0.2, 0.3], speed=[1.0, 2.0], chunk=4)
    >>> plan.runs, [len(jobs) for _, jobs in plan.chunks]
    (6, [4, 2])
    >>> dealt = plan_sweep(t_in=[0.1, 0.2, 0.3], speed=[1.0, 2.0], chunk=4, deal=True)
    >>> [[(i, j) for i, j, *_ in jobs] for _, jobs in dealt.chunks]
    [[(0, 0), (1, 0), (2, 0)], [(0, 1), (1, 1), (2, 1)]]
    """
    base = load_scenario(scenario)
    if not isinstance(deal, (bool, np.bool_)):
        raise ValueError(f"deal must be True or False, got {deal!r}")
    t_in = np.linspace(0.05, 0.6, 50) if t_in is None else _values(t_in, "t_in")
    speed = np.linspace(0.5, 2.0, 50) if speed is None else _values(speed, "speed")
    if t_in.ndim != 1 or speed.ndim != 1 or not t_in.size or not speed.size:
        raise ValueError("t_in and speed must be non-empty 1-D sequences")
    if not (np.all(np.isfinite(t_in)) and np.all(np.isfinite(speed))):
        raise ValueError("t_in and speed values must be finite")
    if np.any(t_in <= 0) or np.any(speed <= 0):
        raise ValueError("t_in and speed values must be positive")
    runs = t_in.size * speed.size
    if runs > MAX_RUNS:
        raise ValueError(f"{runs} runs is more than the {MAX_RUNS} a sweep accepts "
                         "(about 4 ms of CPU each)")
    # every run's steps (a speed f runs duration / f), before the first run
    steps = sum(sample_count(base.duration / float(f), base.dt) for f in speed) * t_in.size
    check_work({f"{runs:,} runs": steps}, "use fewer grid points (sweep --n), raise the "
               "scenario's dt or shorten its duration")
    chunk = BATCH_SIZE if chunk is None else chunk
    check_count(chunk, "chunk")
    d = base.to_dict()
    plan = _fingerprint(d, t_in, speed)
    jobs = [(i, j, float(a), float(f), plan) for i, a in enumerate(t_in)
            for j, f in enumerate(speed)]
    if deal:
        n = -(-len(jobs) // chunk)
        return SweepPlan(base, t_in, speed, [(d, jobs[c::n]) for c in range(n)])
    return SweepPlan(base, t_in, speed, [(d, jobs[k:k + chunk])
                                         for k in range(0, len(jobs), chunk)])


def sweep(scenario=None, t_in=None, speed=None, workers: int | None = None,
          progress: bool = True) -> SweepResult:
    """Run the smooth method over a grid of ``t_in`` and speed factors.

    Parameters
    ----------
    scenario : Scenario, dict, path or None
        Base scenario (default: ``Scenario()``, the rounded reconstruction).
    t_in : sequence of float, optional
        Input-transition times in s (default: 50 values from 0.05 to 0.6 s).
    speed : sequence of float, optional
        Speed factors (default: 50 values from 0.5 to 2).
    workers : int, optional
        Processes (default: the number of CPUs); 1 runs in this process. Capped
        at the number of runs and of usable CPUs (:func:`usable_cpus`); the
        result's ``workers`` says how many ran.
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    SweepResult

    Examples
    --------
    >>> r = sweep(t_in=[0.1, 0.3], speed=[1.0, 1.5], workers=1, progress=False)
    >>> bool(r.peaks[0, 0, 0] > r.peaks[1, 0, 0])   # a longer transition, a gentler carriage
    True
    """
    workers = usable_cpus() if workers is None else workers
    check_count(workers, "workers")
    grid = plan_sweep(scenario, t_in, speed, 1)  # validates the grid
    runs = grid.runs
    workers = min(int(workers), runs, usable_cpus())
    # as few chunks as fill every worker evenly, of at most _SWEEP_CHUNK runs: a pass of
    # the lock-step engine has a fixed cost, shared by more runs in a larger chunk; the
    # runs are dealt out to the chunks (each a sample of the whole grid: about the same
    # speeds, so the same pass count, and its share of the runs leaving the reach), so
    # equal chunks take equal times; the bar counts runs as they end
    per = -(-runs // (workers * _SWEEP_CHUNK))
    plan = plan_sweep(grid.scenario, grid.t_in, grid.speed, -(-runs // (workers * per)),
                      deal=True)
    bar = ticks = follower = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=runs, desc="sweep", unit="run")
    t0 = time.perf_counter()
    pool = None
    try:
        if workers == 1:
            tick = None if bar is None else bar.update
            result = plan.assemble(run_chunk(c, tick) for c in plan.chunks)
        else:
            if bar is not None:
                ticks = multiprocessing.get_context().SimpleQueue()
                follower = threading.Thread(target=_follow, args=(ticks, bar), daemon=True)
                follower.start()
            pool = ProcessPoolExecutor(max_workers=workers, initializer=_worker_init,
                                       initargs=(os.getpid(), ticks))
            result = plan.assemble(pool.map(_counted_chunk, plan.chunks))
    except BaseException:
        if pool is not None:  # Ctrl-C, SIGTERM, a failed run: no worker outlives this
            _stop(pool)
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
        if follower is not None:  # every count is in the queue once the pool is down
            ticks.put(None)
            follower.join(5)
        if bar is not None:
            bar.close()
    return dataclasses.replace(result, seconds=time.perf_counter() - t0, workers=workers)
