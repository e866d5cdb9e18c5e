"""Benchmark: compute time per step of the baselines and of the paper's method, P3R and Panda.

The "compute time per step" column of the baselines comparison (issue 25), measured
on its own and quietly: for each arm (the P3R of ``p3r_scenario``, the Panda of
``panda_example``, both at ``--dt``), every method runs once per round, the methods
interleaved so that all see the same machine load:

* the paper's method, ``smooth`` and ``abrupt`` (``simulate_arm``, trigger ``limit``;
  its actuator-limit check off, ``limits=None``, as the baselines have none);
* the baselines of ``p3rlib.studies.qp_baselines``: ``cbf_qp`` (qpsolvers with
  Clarabel at every step), ``null_space`` (Maciejewski-Klein), ``task_priority``
  (Siciliano-Slotine).

Each time is the wall time of one whole call (set-up included) divided by the run's
samples; the report gives the median over the rounds, the spread (min-max) and the
ratio of each median to the smooth method's on the same arm. One warm-up call per
method and arm is not timed. The machine and its load are printed first
(``benchmarks/machine.py``); BLAS runs on one thread.

Run:  python benchmarks/bench_baselines.py [--rounds 5] [--dt 0.002]
      [--only p3r,panda] [--json out.json]
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import machine  # noqa: E402  (benchmarks/machine.py: what this ran on)

from p3rlib.arms.examples import p3r_scenario, panda_example  # noqa: E402
from p3rlib.arms.loop import simulate_arm  # noqa: E402
from p3rlib.p3r import Scenario  # noqa: E402
from p3rlib.studies.qp_baselines import QP_METHODS, baseline_run  # noqa: E402

ARMS = ("p3r", "panda")
METHODS = ("smooth", "abrupt", *QP_METHODS)


def _scenario(arm: str, dt: float):
    return p3r_scenario(Scenario(dt=dt)) if arm == "p3r" else panda_example(dt=dt)


def _call(sc, method: str):
    if method in ("smooth", "abrupt"):
        return lambda: simulate_arm(sc, method, limits=None)
    return lambda: baseline_run(sc, method)


def per_step_us(fn, n_steps: int) -> float:
    """Wall time of one call of ``fn`` per sample, in microseconds."""
    t0 = time.perf_counter()
    fn()
    return (time.perf_counter() - t0) / n_steps * 1e6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds")
    ap.add_argument("--dt", type=float, default=0.002, help="time step of every run (s)")
    ap.add_argument("--only", default=",".join(ARMS), help=f"comma separated, of {ARMS}")
    ap.add_argument("--json", help="also write the numbers to this file")
    args = ap.parse_args(argv)
    arms = [a for a in args.only.split(",") if a]
    if args.rounds < 1 or not arms or any(a not in ARMS for a in arms) \
            or not 0 < args.dt <= 0.01:
        print(f"error: --rounds must be >= 1, --dt in (0, 0.01] s and --only a list of {ARMS}",
              file=sys.stderr)
        return 2
    print(machine.line())
    rows = []
    for arm in arms:
        sc = _scenario(arm, args.dt)
        calls = {m: _call(sc, m) for m in METHODS}
        for fn in calls.values():  # warm-up: imports, caches, the QP solver's first call
            fn()
        times = {m: [] for m in METHODS}
        for _ in range(args.rounds):
            for m, fn in calls.items():
                times[m].append(per_step_us(fn, sc.n_steps))
        ref = statistics.median(times["smooth"])
        for m in METHODS:
            med = statistics.median(times[m])
            rows.append({"arm": arm, "method": m, "steps": sc.n_steps, "median_us": med,
                         "min_us": min(times[m]), "max_us": max(times[m]),
                         "ratio_to_smooth": med / ref})
    print(f"dt = {args.dt:g} s, {args.rounds} rounds, wall time per step (us), "
          f"median [min - max], ratio to the smooth method on the same arm")
    for r in rows:
        print(f"  {r['arm']:5s} {r['method']:13s} {r['median_us']:9.1f} "
              f"[{r['min_us']:.1f} - {r['max_us']:.1f}]  x{r['ratio_to_smooth']:.2f}")
    print(machine.line())  # the load again: it moves while the benchmark runs
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"machine": machine.describe(), "dt": args.dt, "rounds": args.rounds,
                       "rows": rows}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
