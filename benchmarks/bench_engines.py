"""Benchmark: the engines of this tree against another git revision, in one process.

The speed targets of the one-engine issue (23), each as a ratio (base / this tree,
above 1 is faster) of medians measured interleaved, round by round, so that both
trees see the same machine load:

* ``p3r``: one default P3R run (1 s at 1 ms, the float kernel), abrupt and smooth;
* ``panda``: one serial Panda run (``simulate_arm(panda_example())``), smooth;
* ``panda-batch``: ``--panda-runs`` Panda runs (the sphere moved by seeded offsets of up
  to 3 cm) through the arm batch (``simulate_arm_batch``);
* ``sweep``: the 2,500-run sensitivity sweep on one worker (``sweep(workers=1)``, its
  default 50 x 50 grid).

The base revision is imported as ``p3rlib_base`` (``bench_simulate.import_revision``).
BLAS runs on one thread in both (``OPENBLAS_NUM_THREADS=1`` is set before numpy loads).

Run:  python benchmarks/bench_engines.py --base 348cdcc [--rounds 5]
      [--only p3r,panda,panda-batch,sweep] [--panda-runs 256] [--json out.json]
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import machine  # noqa: E402  (benchmarks/machine.py: what this ran on)
import numpy as np  # noqa: E402
from bench_simulate import import_revision, timed  # noqa: E402

import p3rlib  # noqa: E402

WHAT = ("p3r", "panda", "panda-batch", "sweep")


def _cases(lib, what: str, panda_runs: int):
    """``name -> function`` of one timed call each, for the library ``lib``."""
    arms = __import__(f"{lib.__name__}.arms", fromlist=["x"])
    if what == "p3r":
        sc = lib.Scenario()
        return {f"p3r {m}": (lambda m=m: lib.simulate(sc, m)) for m in ("abrupt", "smooth")}
    if what == "panda":
        sc = arms.panda_example()
        return {"panda smooth": lambda: arms.simulate_arm(sc, "smooth")}
    if what == "panda-batch":
        rng = np.random.default_rng(20261225)
        c = arms.panda_layout().centre
        scs = [arms.panda_example(centre=c + rng.uniform(-0.03, 0.03, 3))
               for _ in range(panda_runs)]
        return {f"panda batch x{panda_runs}": lambda: arms.simulate_arm_batch(scs, "smooth")}
    sens = __import__(f"{lib.__name__}.studies.sensitivity", fromlist=["x"])
    return {"sweep 50x50, 1 worker": lambda: sens.sweep(workers=1, progress=False)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="git revision to compare against")
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds")
    ap.add_argument("--only", default=",".join(WHAT), help=f"comma separated, of {WHAT}")
    ap.add_argument("--panda-runs", type=int, default=256)
    ap.add_argument("--json", help="also write the numbers to this file")
    args = ap.parse_args(argv)
    what = [w for w in args.only.split(",") if w]
    if args.rounds < 1 or any(w not in WHAT for w in what):
        print(f"error: --rounds must be >= 1 and --only a list of {WHAT}", file=sys.stderr)
        return 2
    print(machine.line())
    folder = Path(tempfile.mkdtemp(prefix="p3rlib_base_"))
    rows = []
    try:
        base = import_revision(args.base, folder)
        for w in what:
            new, old = _cases(p3rlib, w, args.panda_runs), _cases(base, w, args.panda_runs)
            for name in new:
                new[name](), old[name]()                       # warm-up: caches, sympy
                times = {"base": [], "tree": []}
                for _ in range(args.rounds):
                    times["base"].append(timed(old[name]))
                    times["tree"].append(timed(new[name]))
                b, t = (statistics.median(times[k]) for k in ("base", "tree"))
                rows.append({"case": name, "base_ms": b, "tree_ms": t, "ratio": b / t,
                             "rounds": args.rounds})
                print(f"{name:24s} base {b:9.1f} ms   this tree {t:9.1f} ms   "
                      f"ratio {b / t:.2f}", flush=True)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print(f"(medians of {args.rounds} alternating rounds; ratio = base / this tree, "
          f"above 1 is faster; base = {args.base})")
    print(machine.line())
    if args.json:
        Path(args.json).write_text(json.dumps({"machine": machine.describe(), "rows": rows},
                                              indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
