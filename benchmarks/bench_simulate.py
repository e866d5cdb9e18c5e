"""Benchmark: one full paper run (1 s at dt = 1 ms) of each switching method.

Times ``simulate(Scenario(), method)`` of this tree against the same call of the
library at another git revision (``--base``, default a80aab9: the loop as it was
when issue 14 was filed), both in this process. The base revision's ``p3rlib``
is extracted with ``git archive`` into a temporary folder and imported under the
name ``p3rlib_base`` (the package imports itself only relatively). Base and
current runs alternate, so both see the same machine load; the report gives the
medians and their ratio, and checks that both give the same run.

``--generic`` also times this tree's loop with ``engine="generic"`` (every
screw and ``N`` rebuilt from the chains), the slow reference of the kinematics.

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_simulate.py [--base a80aab9]
      [--rounds 15] [--generic] [--json out.json]
"""

from __future__ import annotations

import argparse
import importlib
import io
import json
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import machine  # benchmarks/machine.py: what this ran on
import numpy as np

from p3rlib.p3r.scenario import Scenario
from p3rlib.p3r.simulation import simulate

ROOT = Path(__file__).resolve().parent.parent
METHODS = ("abrupt", "smooth")


def import_revision(rev: str, folder: Path):
    """``p3rlib`` at git revision ``rev``, imported as the package ``p3rlib_base``."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "p3rlib"],
                             capture_output=True, check=False)
    if archive.returncode:
        raise ValueError(f"cannot archive {rev}: "
                         f"{archive.stderr.decode(errors='replace').strip()}")
    with tarfile.open(fileobj=io.BytesIO(archive.stdout)) as tar:
        tar.extractall(folder, filter="data")
    (folder / "p3rlib").rename(folder / "p3rlib_base")
    sys.path.insert(0, str(folder))
    try:
        return importlib.import_module("p3rlib_base")
    finally:
        sys.path.remove(str(folder))


def timed(fn) -> float:
    """Wall time of one call in ms."""
    t0 = time.perf_counter()
    fn()
    return (time.perf_counter() - t0) * 1e3


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="a80aab9", help="git revision to compare against")
    ap.add_argument("--rounds", type=int, default=15,
                    help="alternating rounds (one base and one current run per method each)")
    ap.add_argument("--generic", action="store_true",
                    help="also time engine='generic' (3 runs per method)")
    ap.add_argument("--json", help="also write the numbers to this file")
    args = ap.parse_args(argv)
    print(machine.line())
    if args.rounds < 1:
        print("error: --rounds must be >= 1", file=sys.stderr)
        return 2
    folder = Path(tempfile.mkdtemp(prefix="p3rlib_base_"))
    try:
        try:
            base = import_revision(args.base, folder)
        except ValueError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        sc, sc_base = Scenario(), base.Scenario()
        runs = {"current": lambda m: simulate(sc, m), "base": lambda m: base.simulate(sc_base, m)}
        same = {}
        for m in METHODS:  # warm-up (sympy derivation of the polynomials, caches), check
            r, b = runs["current"](m), runs["base"](m)
            same[m] = (r.events() == b.events(), float(np.abs(r.q - b.q).max()))
        times = {(who, m): [] for who in runs for m in METHODS}
        for _ in range(args.rounds):
            for m in METHODS:
                for who in ("base", "current"):
                    times[who, m].append(timed(lambda w=who, m=m: runs[w](m)))
        rows = {}
        for m in METHODS:
            cur, bas = (statistics.median(times[who, m]) for who in ("current", "base"))
            rows[m] = {"current_ms": cur, "base_ms": bas, "speedup": bas / cur,
                       "same_events": same[m][0], "max_abs_dq": same[m][1]}
            if args.generic:
                rows[m]["generic_ms"] = statistics.median(
                    timed(lambda m=m: simulate(sc, m, engine="generic")) for _ in range(3))
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    head = f"{'method':8} {'current (ms)':>13} {args.base + ' (ms)':>16} {'speed-up':>9}"
    print(head + (f" {'generic (ms)':>13}" if args.generic else ""))
    for m, r in rows.items():
        line = f"{m:8} {r['current_ms']:13.1f} {r['base_ms']:16.1f} {r['speedup']:8.2f}x"
        print(line + (f" {r['generic_ms']:13.1f}" if args.generic else ""))
    print(f"(medians of {args.rounds} alternating rounds, {sc.n_steps} steps each; "
          f"same run as the base: "
          + ", ".join(f"{m} events {'equal' if r['same_events'] else 'DIFFER'}, "
                      f"max |dq| {r['max_abs_dq']:.1e}" for m, r in rows.items()) + ")")
    print(machine.line())  # the load average again, after the runs
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"machine": machine.describe(), "base": args.base, "rows": rows}, f,
                      indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
