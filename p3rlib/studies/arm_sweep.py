"""A sweep over obstacle positions for a generic arm: the batched engine at work.

Where the obstacle sits decides when the arm's secondary task switches, how far
model 2 must push the arm, and whether the path stays within reach. This module
moves the obstacle over a grid of offsets and collects for every run the peak
joint-rate change across the switches (the velocity jump the smooth method
removes), the smallest clearance and the failures with their messages.

The runs go through :func:`p3rlib.arms.batch.simulate_arm_batch`, ``chunk`` of them
in lock-step at a time (a chunk's scenarios are made just before it runs, so memory
stays bounded by the chunk); ``progress`` counts the runs as they end, as
:func:`p3rlib.studies.sensitivity.run_chunk` does. The scenarios come from a
function of the offset: :func:`panda_obstacle` moves the sphere of the Panda example
(:func:`p3rlib.arms.examples.panda_layout`); any ``make(offset) -> ArmScenario``
whose runs share one structure works (a planar arm's circle too).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..arms.batch import BATCH_SIZE, simulate_arm_batch
from ..arms.examples import panda_example, panda_layout
from ..arms.loop import METHODS, ArmScenario, check_arm_run
from ..kinematics.screws import check_count, check_progress, describe_value

__all__ = ["offset_grid", "panda_obstacle", "switch_jump", "ObstacleSweep",
           "obstacle_sweep", "MAX_SWEEP_RUNS"]

#: Largest grid :func:`obstacle_sweep` accepts (a Panda run is about 0.05 s of CPU in
#: the batched engine: a million runs is half a day; a larger grid is a typo).
MAX_SWEEP_RUNS = 1_000_000


def offset_grid(*axes) -> np.ndarray:
    """The offsets of a grid: every combination of the values on each axis (m).

    Parameters
    ----------
    *axes : sequence of float
        One sequence per coordinate (two in the plane, three in space).

    Returns
    -------
    numpy.ndarray, shape (len(axes[0]), ..., len(axes))

    Examples
    --------
    >>> g = offset_grid([-0.01, 0.01], [0.0], [0.0, 0.02, 0.04])
    >>> g.shape, g[1, 0, 2].tolist()
    ((2, 1, 3, 3), [0.01, 0.0, 0.04])
    """
    if len(axes) not in (2, 3):
        raise ValueError(f"give two axes (a planar obstacle) or three (a sphere), got "
                         f"{len(axes)}")
    arrays = []
    for i, a in enumerate(axes):
        a = _axis(i, a)
        arrays.append(a)
    runs = math.prod(len(a) for a in arrays)
    if runs > MAX_SWEEP_RUNS:
        raise ValueError(f"the grid has {runs} offsets, more than the {MAX_SWEEP_RUNS} a sweep "
                         f"accepts")
    return np.stack(np.meshgrid(*arrays, indexing="ij"), axis=-1)


def _axis(i: int, a) -> np.ndarray:
    """Axis ``i`` of :func:`offset_grid` as a 1-D float array, or a ValueError naming it."""
    bad = ValueError(f"axis {i} must be a non-empty 1-D sequence of finite offsets in m, got "
                     f"{describe_value(a)}")
    if isinstance(a, (str, bytes, dict, set, frozenset)) or not hasattr(a, "__len__"):
        raise bad  # a generator, a scalar, None, a mapping or an unordered set
    try:
        raw = np.asarray(a)
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise bad from None
    if raw.dtype.kind not in "iuf" or arr.ndim != 1 or not arr.size \
            or not np.all(np.isfinite(arr)):
        raise bad  # booleans and complex numbers are no offsets either
    return arr


def _moved_panda(dt, t_in, t_out, trigger, output_end, duration, offset) -> ArmScenario:
    try:
        off = np.asarray(offset, dtype=float)
    except (TypeError, ValueError):
        off = None
    if off is None or off.shape != (3,) or not np.all(np.isfinite(off)):
        raise ValueError(f"offset must be three finite numbers (the sphere's move along x, y "
                         f"and z, m), got {describe_value(offset)}")
    sc = panda_example(dt, t_in, t_out, trigger, output_end,
                       centre=panda_layout().centre + off)
    return sc if duration is None else sc.replace(duration=duration)


def panda_obstacle(dt: float = 0.001, t_in: float = 0.1, t_out: float = 0.05,
                   trigger: str = "limit", output_end: str = "matched",
                   duration: float | None = None) -> Callable[[np.ndarray], ArmScenario]:
    """``make(offset)``: the Panda example with its sphere moved by ``offset`` (m).

    The arguments are :func:`~p3rlib.arms.examples.panda_example`'s (and the run's
    ``duration``, default 1 s); the sphere is :func:`~p3rlib.arms.examples.panda_layout`'s,
    moved. The function is picklable (a :func:`functools.partial`); its ``offset_dim``
    (3) lets :func:`obstacle_sweep` refuse a grid of planar offsets before it runs, and
    an offset that is not three finite numbers is a ``ValueError``.

    Examples
    --------
    >>> make = panda_obstacle(dt=0.002)
    >>> sc = make([0.0, 0.0, 0.01])
    >>> (sc.mechanism.tasks["clearance"].centre - panda_layout().centre).round(12).tolist()
    [0.0, 0.0, 0.01]
    """
    make = functools.partial(_moved_panda, dt, t_in, t_out, trigger, output_end, duration)
    make.offset_dim = 3  # obstacle_sweep checks the grid's offsets against it
    return make


def switch_jump(run) -> float:
    """Peak change of any arm joint's rate over the step into a switch (rad/s or m/s).

    At each change of condition on sample ``k``, ``max |qd[k] - qd[k-1]|`` over the
    arm's joints (the jump of :func:`p3rlib.studies.continuity.switch_changes` with
    ``window=0``); the largest over the run's switches, NaN when nothing switches.

    Raises
    ------
    ValueError
        ``run`` is not an :class:`~p3rlib.arms.loop.Result` (a failed entry of
        :func:`~p3rlib.arms.batch.simulate_arm_batch`'s list is its ``ValueError``).

    Examples
    --------
    >>> from p3rlib.arms import simulate_arm
    >>> sc = panda_obstacle(dt=0.002)(np.zeros(3))
    >>> abrupt, smooth = (switch_jump(simulate_arm(sc, m)) for m in ("abrupt", "smooth"))
    >>> bool(abrupt > 10 * smooth)
    True
    """
    check_arm_run(run)
    ks = run.switches()
    if not ks:
        return math.nan
    qd = run.arm_qd
    ks = np.array(ks)
    return float(np.abs(qd[ks] - qd[ks - 1]).max())


@dataclass(frozen=True)
class ObstacleSweep:
    """Runs of one method over a grid of obstacle offsets.

    Attributes
    ----------
    offsets : numpy.ndarray, shape grid + (dim,)
        The obstacle's offsets (m).
    method : str
    jump : numpy.ndarray, shape grid
        :func:`switch_jump` of each run (rad/s or m/s; NaN when nothing switched or
        the run failed).
    min_clearance : numpy.ndarray, shape grid
        Smallest value of the task's coordinate (the clearance, m; NaN when failed).
    switches : numpy.ndarray of int, shape grid
        Changes of condition of each run (-1 when it failed).
    failures : dict
        Grid index (a tuple) -> the message of the ``ValueError`` the run raised (or
        its scenario could not be made: a start already inside the limit).
    seconds : float
        Wall time of the sweep.

    Examples
    --------
    The sphere 3 cm further along y, away from the elbow's path: nothing switches.

    >>> s = obstacle_sweep(panda_obstacle(dt=0.002), offset_grid([0.0], [0.0, 0.03], [0.0]))
    >>> s.shape, s.switches.tolist(), bool(np.isnan(s.jump[0, 1, 0])), s.failures
    ((1, 2, 1), [[[4], [0]]], True, {})
    """

    offsets: np.ndarray
    method: str
    jump: np.ndarray
    min_clearance: np.ndarray
    switches: np.ndarray
    failures: dict
    seconds: float

    @property
    def shape(self) -> tuple[int, ...]:
        """The shape of the grid of offsets (the metrics' shape)."""
        return self.jump.shape

    @property
    def runs(self) -> int:
        """Number of runs in the grid."""
        return self.jump.size


def _check_offsets(offsets) -> np.ndarray:
    try:
        g = np.asarray(offsets, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"offsets must be an array of offsets (m), shape grid + (2 or 3,), "
                         f"got {describe_value(offsets)}") from None
    if g.ndim >= 1 and g.size and np.asarray(offsets).dtype.kind not in "iuf":
        raise ValueError(f"offsets must be numbers (m), got an array of "
                         f"{np.asarray(offsets).dtype}")
    if g.ndim < 1 or g.shape[-1] not in (2, 3) or g.size == 0:
        raise ValueError(f"offsets must have shape grid + (2,) or grid + (3,) (one offset "
                         f"per run, as offset_grid gives), got shape {g.shape}")
    if not np.all(np.isfinite(g)):
        raise ValueError("offsets must be finite")
    if g.size // g.shape[-1] > MAX_SWEEP_RUNS:
        raise ValueError(f"{g.size // g.shape[-1]} runs is more than the {MAX_SWEEP_RUNS} a "
                         f"sweep accepts")
    return g


def obstacle_sweep(make: Callable[[np.ndarray], ArmScenario], offsets, method: str = "smooth",
                   *, chunk: int = BATCH_SIZE,
                   progress: Callable[[int], None] | None = None) -> ObstacleSweep:
    """Run ``method`` with the obstacle moved by each offset of a grid.

    Parameters
    ----------
    make : callable
        ``make(offset) -> ArmScenario``, e.g. :func:`panda_obstacle`. Every scenario
        must share one structure (:func:`~p3rlib.arms.batch.simulate_arm_batch`); a
        ``ValueError`` it raises (a start already inside the limit) is recorded as
        that run's failure; any other exception is make's own bug and propagates,
        with a note naming the offset. If ``make`` has an ``offset_dim`` attribute
        (:func:`panda_obstacle`'s is 3), the offsets' last axis must have that length.
    offsets : array_like, shape grid + (dim,)
        One offset per run (:func:`offset_grid`).
    method : {"abrupt", "smooth"}
    chunk : int
        Runs made and advanced together.
    progress : callable, optional
        Called with ``1`` as each run ends (a tqdm bar's ``update``); an exception it
        raises stops the sweep and propagates.

    Returns
    -------
    ObstacleSweep

    Raises
    ------
    ValueError
        Bad offsets (not numbers, booleans, the wrong last axis, not finite, more than
        :data:`MAX_SWEEP_RUNS`), method, chunk or progress; ``make`` returning something
        that is not an ArmScenario; runs of different structures.

    Examples
    --------
    The sphere moved along z by 2 cm steps, abrupt: the jump is there at every
    position that switches.

    >>> s = obstacle_sweep(panda_obstacle(dt=0.002), offset_grid([0.0], [0.0], [-0.02, 0.02]),
    ...                    "abrupt")
    >>> bool(np.all(s.jump > 0.1)), bool(np.all(s.min_clearance > 0.099))
    (True, True)
    """
    if not callable(make):
        raise ValueError(f"make must be a function of the offset giving an ArmScenario, got "
                         f"{type(make).__name__}")
    g = _check_offsets(offsets)
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"method must be 'abrupt' or 'smooth', got {describe_value(method)}")
    check_count(chunk, "chunk")
    check_progress(progress)
    dim = getattr(make, "offset_dim", None)
    if dim is not None and g.shape[-1] != dim:
        raise ValueError(f"offsets must have shape grid + ({dim},) for this make (it moves its "
                         f"obstacle along {dim} axes), got shape {g.shape}")
    shape = g.shape[:-1]
    flat = g.reshape(-1, g.shape[-1])
    jump = np.full(len(flat), math.nan)
    low = np.full(len(flat), math.nan)
    switches = np.full(len(flat), -1)
    failures = {}
    t0 = time.perf_counter()
    for lo in range(0, len(flat), chunk):
        scs, where = [], []
        for i in range(lo, min(lo + chunk, len(flat))):
            try:
                sc = make(flat[i].copy())
            except ValueError as e:
                failures[np.unravel_index(i, shape)] = str(e)
                if progress is not None:
                    progress(1)
                continue
            except Exception as e:  # make's own bug: it goes on, saying where
                e.add_note(f"raised by make(offset) for offset {flat[i].tolist()} (grid index "
                           f"{tuple(int(x) for x in np.unravel_index(i, shape))})")
                raise
            if not isinstance(sc, ArmScenario):
                raise ValueError(f"make(offset) must give an ArmScenario, got "
                                 f"{type(sc).__name__} for offset {flat[i].tolist()}")
            scs.append(sc)
            where.append(i)
        if not scs:
            continue
        for i, run in zip(where, simulate_arm_batch(scs, method, progress=progress),
                          strict=True):
            if isinstance(run, Exception):
                failures[np.unravel_index(i, shape)] = str(run)
                continue
            jump[i] = switch_jump(run)
            low[i] = float(run.task_value.min())
            switches[i] = len(run.switches())
    failures = {tuple(int(x) for x in k): v for k, v in failures.items()}
    return ObstacleSweep(g, method, jump.reshape(shape), low.reshape(shape),
                         switches.reshape(shape), failures, time.perf_counter() - t0)
