"""Benchmark: one 1 s / 1 ms run of the generic arm loop (the Panda, the P3R) against the P3R's own.

Times, interleaved in this process, the Panda example of ``p3rlib.arms.panda_example``
through the generic time loop (``p3rlib.arms.simulate_arm``), the P3R through the same
loop, and the P3R through ``p3rlib.simulate`` (the float kernel and the numpy
Stepper loop), and reports medians and each one's ratio to the kernel.

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_arms.py [--repeat 7] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import machine  # benchmarks/machine.py: what this ran on

import p3rlib
from p3rlib.arms import p3r_scenario, panda_example, simulate_arm
from p3rlib.p3r import Scenario


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7, help="timed rounds")
    ap.add_argument("--json", help="also write the numbers to this file")
    args = ap.parse_args(argv)
    print(machine.line())
    if args.repeat < 1:
        print("error: --repeat must be >= 1", file=sys.stderr)
        return 2
    panda, p3r = panda_example(), p3r_scenario(Scenario())
    cases = {
        "panda smooth (generic loop)": lambda: simulate_arm(panda, "smooth"),
        "panda abrupt (generic loop)": lambda: simulate_arm(panda, "abrupt"),
        "p3r smooth (generic loop)": lambda: simulate_arm(p3r, "smooth"),
        "p3r smooth (simulate, kernel)": lambda: p3rlib.simulate(Scenario(), "smooth"),
        "p3r smooth (simulate, stepper)": lambda: p3rlib.simulate(Scenario(), "smooth",
                                                                  engine="stepper"),
    }
    for f in cases.values():  # warm-up: the sympy polynomials, LAPACK, caches
        f()
    times = {k: [] for k in cases}
    for _ in range(args.repeat):  # interleaved: a change of load hits every case alike
        for k, f in cases.items():
            t0 = time.perf_counter()
            f()
            times[k].append((time.perf_counter() - t0) * 1e3)
    base = statistics.median(times["p3r smooth (simulate, kernel)"])
    rows = {}
    for k, v in times.items():
        m = statistics.median(v)
        rows[k] = {"median_ms": m, "min_ms": min(v), "x_kernel": m / base}
        print(f"{k:34s} {m:8.1f} ms (min {min(v):7.1f})  {m / base:6.1f}x the kernel")
    print(f"(medians of {args.repeat} interleaved rounds, 1001 steps each)")
    print(machine.line())
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"machine": machine.describe(), "rows": rows}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
