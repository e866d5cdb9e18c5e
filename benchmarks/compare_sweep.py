"""Check: a sweep's runs on this tree are those of another git revision, run by run.

Speed work on the lock-step batch must not move a number. This runs the same grid
(``t_in`` by speed, the sweep's own scenarios and chunks) through
:func:`p3rlib.p3r.batch.simulate_batch` on this tree and on the revision ``--base``
(imported as ``p3rlib_base``, ``bench_simulate.import_revision``), keeps every run's
arrays (``q``, ``qd``, ``condition``, ``monitor_rate``, ``closure``, the transitions'
times and names) and the sweep's own result arrays, and prints the largest
difference of each; it exits 1 when one is above ``--tol`` (0: bit-identical).

Run:  python benchmarks/compare_sweep.py --base main [--n 25] [--tol 1e-12]
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import importlib  # noqa: E402
import shutil  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from bench_simulate import import_revision  # noqa: E402

import p3rlib  # noqa: E402


def _keep(run):
    """A run's arrays, copied (the batch passes views of its own)."""
    return {"q": run.q.copy(), "qd": run.qd.copy(), "monitor": run.monitor_rate.copy(),
            "closure": run.closure.copy(), "condition": np.array(run.condition).copy(),
            "transitions": [(t, name) for t, name, _ in run.transitions]}


def runs_of(lib, n: int) -> tuple[list, object]:
    """Every run of an ``n`` x ``n`` sweep grid, and the sweep's result, on ``lib``."""
    sens = importlib.import_module(f"{lib.__name__}.studies.sensitivity")
    batch = importlib.import_module(f"{lib.__name__}.p3r.batch")
    t_in, speed = np.linspace(0.05, 0.4, n), np.linspace(0.5, 2, n)
    plan = sens.plan_sweep(None, t_in, speed, n * n, deal=True)
    runs = []
    for sc_dict, jobs in plan.chunks:
        scs = sens._scenarios(sens.load_scenario(sc_dict), jobs)
        runs += batch.simulate_batch(scs, "smooth", chunk=len(scs), summary=_keep)
    return runs, sens.sweep(t_in=t_in, speed=speed, workers=1, progress=False)


def largest(a, b) -> float:
    """The largest difference of two runs' arrays (inf where their shapes or words differ)."""
    if isinstance(a, Exception) or isinstance(b, Exception):
        same = type(a).__name__ == type(b).__name__ and str(a) == str(b)  # (two packages)
        return 0.0 if same else np.inf
    worst = 0.0
    for key in ("q", "qd", "monitor", "closure"):
        x, y = a[key], b[key]
        if x.shape != y.shape:
            return np.inf
        same = (x == y) | (np.isnan(x) & np.isnan(y))
        if not same.all():
            worst = max(worst, float(np.nanmax(np.abs(x - y)[~same])))
    if not np.array_equal(a["condition"], b["condition"]):
        return np.inf
    ta, tb = a["transitions"], b["transitions"]
    if [x[1] for x in ta] != [x[1] for x in tb]:
        return np.inf
    return max([worst] + [abs(x[0] - y[0]) for x, y in zip(ta, tb, strict=True)])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="main", help="git revision to compare against")
    ap.add_argument("--n", type=int, default=25, help="the grid is n x n")
    ap.add_argument("--tol", type=float, default=1e-12)
    args = ap.parse_args(argv)
    folder = Path(tempfile.mkdtemp(prefix="p3rlib_base_"))
    try:
        base = import_revision(args.base, folder)
        new, new_sweep = runs_of(p3rlib, args.n)
        old, old_sweep = runs_of(base, args.n)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    diffs = np.array([largest(a, b) for a, b in zip(new, old, strict=True)])
    worst = float(diffs.max())
    print(f"{len(new)} runs ({sum(isinstance(r, Exception) for r in new)} failed): "
          f"{int((diffs == 0).sum())} bit-identical, largest difference {worst:.3g}")
    for key in ("approach", "peaks", "min_clearance"):
        x, y = getattr(new_sweep, key), getattr(old_sweep, key)
        d = np.abs(x - y)
        d[np.isnan(x) & np.isnan(y)] = 0.0
        print(f"sweep {key}: largest difference {float(np.nanmax(d)):.3g}")
        worst = max(worst, float(np.nanmax(d)) if not np.isnan(d).any() else np.inf)
    same_failures = new_sweep.failures == old_sweep.failures
    print(f"sweep failures the same: {same_failures}")
    return 0 if worst <= args.tol and same_failures else 1


if __name__ == "__main__":
    sys.exit(main())
