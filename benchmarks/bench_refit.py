"""Benchmark: the full refit of both readings of Eq. (12)'s rate (notebook 08, section 2).

Times ``compare_rate_readings()`` over its full grid (``DEFAULT_GRID``: 18 values of
``q_A0`` by 9 of ``v_A`` per reading, then a least-squares fit from the best points),
the run notebook 08 does when it is not under the tests. Prints the median of
``--repeat`` runs with the machine it ran on.

Run:  python benchmarks/bench_refit.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import time

import machine  # benchmarks/machine.py: what this ran on

from p3rlib.studies.rate_reading import compare_rate_readings


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    if args.repeat < 1:
        ap.error("--repeat must be at least 1")
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        result = compare_rate_readings(progress=False)
        times.append(time.perf_counter() - t0)
    print(f"full refit of both readings: median {statistics.median(times):.1f} s over "
          f"{args.repeat} runs (min {min(times):.1f} s); supported: {result.supported()}")
    print(machine.line())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
