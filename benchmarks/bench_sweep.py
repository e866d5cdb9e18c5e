"""Benchmark: the 50 x 50 sensitivity sweep (2,500 smooth runs), batched against serial.

Times ``sweep()`` of this tree (the batched engine, ``p3rlib.p3r.batch``) against
the same sweep of the library at another git revision (``--base``, default
a80aab9: the serial sweep as it was when issue 14 was filed), both from this
process on the same number of workers, and checks that the two grids agree to
1e-9 (relative) with the same runs leaving the reach. The base revision is
imported as ``p3rlib_base`` (``bench_simulate.import_revision``).

``--serial N`` also times N runs of this tree's serial ``simulate`` one after the
other on one core, the per-run cost the batch is spread against. ``--crossover``
times batches of 32 to 512 grid runs against the same runs one by one, the figures
behind ``p3rlib.p3r.batch.MIN_BATCH``. ``--chunks`` times one sweep chunk
(``run_chunk``) of 312, 625 and 1,250 grid runs in this process (CPU time per run;
the runs dealt out as ``sweep`` deals them), the figures behind the sweep's chunk
size (``sensitivity._SWEEP_CHUNK``).

Run:  python benchmarks/bench_sweep.py [--n 50] [--workers 2] [--base a80aab9]
      [--serial 100] [--crossover] [--chunks] [--json out.json]
"""

from __future__ import annotations

import argparse
import importlib
import json
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import machine  # benchmarks/machine.py: what this ran on
import numpy as np
from bench_simulate import import_revision

from p3rlib.p3r.batch import simulate_batch
from p3rlib.p3r.scenario import Scenario
from p3rlib.p3r.simulation import simulate
from p3rlib.studies.sensitivity import plan_sweep, run_chunk, scaled, sweep


def compare(a, b) -> float:
    """Largest relative difference of the peaks of two grids (same failures required)."""
    if not np.array_equal(np.isnan(a.peaks), np.isnan(b.peaks)):
        raise SystemExit("error: the two sweeps disagree on which runs failed")
    ok = np.isfinite(b.peaks)
    rel = np.abs(a.peaks - b.peaks)[ok] / np.maximum(np.abs(b.peaks)[ok], 1e-300)
    return float(rel.max()) if rel.size else 0.0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=50, help="grid points per axis")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--base", default="a80aab9", help="git revision of the baseline "
                    "('none' skips it)")
    ap.add_argument("--serial", type=int, default=0, help="serial runs to time one by one")
    ap.add_argument("--crossover", action="store_true",
                    help="time batches of 32-512 runs against the same runs one by one")
    ap.add_argument("--chunks", action="store_true",
                    help="time one sweep chunk of 312, 625 and 1,250 runs (CPU per run)")
    ap.add_argument("--rounds", type=int, default=1, help="sweeps of each, alternating; "
                    "the medians are compared")
    ap.add_argument("--json", help="also write the numbers to this file")
    args = ap.parse_args(argv)
    print(machine.line())
    if args.n < 2 or args.workers < 1 or args.serial < 0 or args.rounds < 1:
        print("error: --n must be >= 2, --workers >= 1, --serial >= 0 and --rounds >= 1",
              file=sys.stderr)
        return 2
    grid = {"t_in": np.linspace(0.05, 0.6, args.n), "speed": np.linspace(0.5, 2.0, args.n)}
    simulate(Scenario(), "smooth")  # warm-up
    old_sweep, folder = None, None
    if args.base != "none":
        folder = Path(tempfile.mkdtemp(prefix="p3rlib_base_"))
        base = import_revision(args.base, folder)
        base.simulate(base.Scenario(), "smooth")  # its warm-up too
        old_sweep = importlib.import_module("p3rlib_base.studies.sensitivity").sweep
    new_times, old_times = [], []
    try:
        for _ in range(args.rounds):  # alternating: a change of load hits both alike
            t0 = time.perf_counter()
            new = sweep(**grid, workers=args.workers, progress=False)
            new_times.append(time.perf_counter() - t0)
            if old_sweep is not None:
                t0 = time.perf_counter()
                old = old_sweep(**grid, workers=args.workers, progress=False)
                old_times.append(time.perf_counter() - t0)
    finally:
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)
    new_s = statistics.median(new_times)
    rows = {"runs": new.runs, "workers": new.workers, "batched_s": new_s,
            "batched_all_s": new_times, "left_reach": len(new.failures)}
    each = "" if args.rounds == 1 else f" (median of {args.rounds}: " + ", ".join(
        f"{x:.1f}" for x in new_times) + " s)"
    print(f"batched sweep: {new.runs} runs on {new.workers} workers in {new_s:.1f} s{each} "
          f"({new_s / new.runs * new.workers * 1e3:.1f} ms of one core per run; "
          f"{len(new.failures)} runs left the reach)")
    if old_sweep is not None:
        old_s = statistics.median(old_times)
        diff = compare(new, old)
        rows.update(base=args.base, base_s=old_s, base_all_s=old_times, speedup=old_s / new_s,
                    max_rel_diff=diff)
        each = "" if args.rounds == 1 else f" (median of {args.rounds}: " + ", ".join(
            f"{x:.1f}" for x in old_times) + " s)"
        print(f"serial sweep at {args.base}: {old_s:.1f} s on {args.workers} workers{each}; "
              f"batched is {old_s / new_s:.1f}x faster; peaks agree to {diff:.1e} (relative)")
    if args.serial:
        rng = np.random.default_rng(0)
        picks = rng.choice(new.runs, args.serial, replace=False)
        times = []
        for p in picks:
            i, j = divmod(int(p), args.n)
            sc = scaled(Scenario(t_in=float(grid["t_in"][i])), float(grid["speed"][j]))
            t0 = time.perf_counter()
            try:
                simulate(sc, "smooth")
            except ValueError:
                pass
            times.append(time.perf_counter() - t0)
        serial_ms = statistics.mean(times) * 1e3
        batch_ms = new_s / new.runs * new.workers * 1e3
        rows.update(serial_ms_per_run=serial_ms, batched_ms_per_run=batch_ms)
        print(f"this tree's serial simulate: {serial_ms:.1f} ms per run (mean of "
              f"{args.serial} grid runs on one core) against {batch_ms:.1f} ms batched: "
              f"{serial_ms / batch_ms:.1f}x")
    if args.crossover:
        rng = np.random.default_rng(1)
        for m in (32, 64, 128, 256, 512):
            scs = [scaled(Scenario(t_in=float(a)), float(f))
                   for a, f in zip(rng.uniform(0.05, 0.6, m), rng.uniform(0.5, 2.0, m),
                                   strict=True)]
            t0 = time.perf_counter()
            simulate_batch(scs, "smooth", chunk=m, min_batch=1)
            batched = (time.perf_counter() - t0) / m
            t0 = time.perf_counter()
            simulate_batch(scs, "smooth", chunk=m, min_batch=m + 1)  # one by one
            serial = (time.perf_counter() - t0) / m
            rows[f"crossover_{m}"] = {"batched_ms": batched * 1e3, "serial_ms": serial * 1e3}
            print(f"{m:4d} runs: batched {batched * 1e3:5.1f} ms per run, one by one "
                  f"{serial * 1e3:5.1f} ms ({serial / batched:.2f}x)")
    if args.chunks:
        for size in (312, 625, 1250):
            chunk = plan_sweep(**grid, chunk=size, deal=True).chunks[0]  # as sweep() does
            t0 = time.process_time()
            run_chunk(chunk)
            cpu = (time.process_time() - t0) / len(chunk[1])
            rows[f"chunk_{size}"] = {"cpu_ms_per_run": cpu * 1e3}
            print(f"one chunk of {len(chunk[1]):4d} runs: {cpu * 1e3:.2f} ms of CPU per run")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"machine": machine.describe(), "rows": rows}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
