"""Benchmark: one 1 s / 1 ms run of the generic arm loop (the Panda, the P3R) against the P3R's own.

Times, interleaved in this process, the Panda example of ``p3rlib.arms.panda_example``
through the generic time loop (``p3rlib.arms.simulate_arm``), the P3R through the same
loop, and the P3R through ``p3rlib.simulate`` (the float kernel and the numpy
Stepper loop), and reports medians and each one's ratio to the kernel.

With ``--arms``: one 1 s / 1 ms smooth run of each arm of the catalogue, the tool on
:func:`p3rlib.arms.scenarios.circle_scenario`'s circle from the arm's ready pose
(:data:`p3rlib.arms.scenarios.READY`) with the margin to the nearest joint limit as the
secondary task (``simulate --robot ...``'s default scenario): the DH Panda
(``panda_arm``), the Panda of its URDF, TIAGo (torso lift and arm) and Baxter's left arm
(``urdf_arm``), and the Panda example (``panda_example``: its elbow kept clear of a
sphere, the run that switches), against one P3R run through ``p3rlib.simulate`` (the
float kernel) in the same process, each a median of ``--repeat`` interleaved rounds
(default 5) and its ratio to the P3R run. The URDF arms need the ``[robots]`` extra.

With ``--batch N``: N Panda runs (the sphere moved by seeded random offsets of up to
3 cm) through the batched engine (``p3rlib.arms.simulate_arm_batch``) against the same
runs one by one through ``simulate_arm`` in this process, as the cost per run and
sample (us), their ratio, and next to them the P3R's batched engine
(``p3rlib.p3r.batch.simulate_batch`` on N P3R runs, the obstacle moved by up to 5 cm)
and its float kernel. The batched rows are medians of ``--repeat`` rounds (default 3);
the serial runs are timed once each (their median and their sum).

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_arms.py [--repeat 7] [--json out.json]
      OPENBLAS_NUM_THREADS=1 python benchmarks/bench_arms.py --arms [--repeat 5]
      OPENBLAS_NUM_THREADS=1 python benchmarks/bench_arms.py --batch 64 [--repeat 3]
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
    ap.add_argument("--repeat", type=int, default=None,
                    help="timed rounds (default 7; 3 with --batch)")
    ap.add_argument("--batch", type=int, default=None, metavar="N",
                    help="N Panda runs batched against the same runs serial")
    ap.add_argument("--arms", action="store_true",
                    help="one smooth run of each arm (P3R, Panda DH and URDF, TIAGo, Baxter)")
    ap.add_argument("--json", help="also write the numbers to this file")
    args = ap.parse_args(argv)
    print(machine.line())
    if args.repeat is None:
        args.repeat = 3 if args.batch is not None else 5 if args.arms else 7
    if args.repeat < 1:
        print("error: --repeat must be >= 1", file=sys.stderr)
        return 2
    if args.batch is not None:
        if args.batch < 1:
            print("error: --batch must be >= 1", file=sys.stderr)
            return 2
        return batch_main(args)
    if args.arms:
        return arms_main(args)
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


def arms_main(args) -> int:
    """``--arms``: one 1 s / 1 ms smooth run per arm, the P3R's in the same process."""
    from p3rlib.arms import panda_arm
    from p3rlib.arms.scenarios import READY, circle_scenario
    from p3rlib.arms.urdf import urdf_arm

    def arm_run(arm, preset):
        q0, plane = READY[preset]
        return circle_scenario(arm, q0, plane=plane)  # 1 s, dt = 1 ms

    arms = {"panda DH": arm_run(panda_arm(), "panda"),
            "panda DH, elbow + sphere": panda_example(),
            "panda URDF": arm_run(urdf_arm("panda"), "panda"),
            "tiago (torso + arm)": arm_run(urdf_arm("tiago"), "tiago"),
            "baxter left arm": arm_run(urdf_arm("baxter_left"), "baxter_left")}
    base_name = "p3r (simulate, kernel)"
    cases = {base_name: lambda: p3rlib.simulate(Scenario(), "smooth"),
             **{k: (lambda sc=sc: simulate_arm(sc, "smooth")) for k, sc in arms.items()}}
    runs = {k: f() for k, f in cases.items()}  # warm-up: the sympy polynomials, LAPACK, caches
    times = {k: [] for k in cases}
    for _ in range(args.repeat):  # interleaved: a change of load hits every case alike
        for k, f in cases.items():
            t0 = time.perf_counter()
            f()
            times[k].append((time.perf_counter() - t0) * 1e3)
    base = statistics.median(times[base_name])
    rows = {}
    for k, v in times.items():
        m, r = statistics.median(v), runs[k]
        joints = len(r.arm_joints) if hasattr(r, "arm_joints") else 4
        rows[k] = {"median_ms": m, "min_ms": min(v), "x_p3r": m / base, "samples": len(r.t),
                   "arm_joints": joints, "transitions": len(r.transitions)}
        print(f"{k:25s} {joints:2d} joints {len(r.t):5d} samples {m:8.1f} ms "
              f"(min {min(v):7.1f})  {m / base:6.1f}x the P3R   "
              f"{len(r.transitions)} transition(s)")
    print(f"(smooth runs, 1 s at dt = 1 ms; medians of {args.repeat} interleaved rounds in "
          f"one process; the arms on circle_scenario from their READY pose)")
    print(machine.line())
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"machine": machine.describe(), "rows": rows}, f, indent=2)
    return 0


def batch_main(args) -> int:
    """``--batch N``: the Panda's batched engine against its serial loop, and the P3R's."""
    import numpy as np

    from p3rlib.arms import panda_layout, simulate_arm_batch
    from p3rlib.p3r.batch import simulate_batch

    n = args.batch
    rng = np.random.default_rng(20261216)
    centre = panda_layout().centre
    panda = [panda_example(centre=centre + rng.uniform(-0.03, 0.03, 3)) for _ in range(n)]
    p3r = [Scenario(obstacle_center=(2.1 + dx, 3.5 + dy))
           for dx, dy in rng.uniform(-0.05, 0.05, (n, 2))]
    steps = panda[0].n_steps
    simulate_arm_batch(panda[:2])  # warm-up: the sympy polynomials, LAPACK, caches
    simulate_batch(p3r[:2], min_batch=1)
    times = {"panda batched": [], "p3r batched": []}
    serial_runs, serial = [], []
    for r in range(args.repeat):  # interleaved: a change of load hits every case alike
        t0 = time.perf_counter()
        batched = simulate_arm_batch(panda, "smooth")
        times["panda batched"].append(time.perf_counter() - t0)
        if r == 0:  # the serial runs once, each timed
            for sc in panda:
                t0 = time.perf_counter()
                try:
                    serial_runs.append(simulate_arm(sc, "smooth"))
                except ValueError as e:
                    serial_runs.append(e)
                serial.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        simulate_batch(p3r, "smooth", min_batch=1)
        times["p3r batched"].append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    for sc in p3r:
        p3rlib.simulate(sc, "smooth")
    kernel = time.perf_counter() - t0
    us = 1e6 / steps
    rows = {
        "panda smooth, batched (simulate_arm_batch)":
            statistics.median(times["panda batched"]) / n * us,
        "panda smooth, serial (simulate_arm)": statistics.median(serial) * us,
        "p3r smooth, batched (p3r.batch.simulate_batch)":
            statistics.median(times["p3r batched"]) / n * us,
        "p3r smooth, serial (simulate, kernel)": kernel / n * us,
    }
    base = rows["panda smooth, batched (simulate_arm_batch)"]
    print(f"{n} runs x {steps} samples each (dt = 1 ms, 1 s)")
    for k, v in rows.items():
        print(f"{k:48s} {v:8.1f} us per run-step  {v / base:6.2f}x the Panda batched")
    ratio = rows["panda smooth, serial (simulate_arm)"] / base
    print(f"panda: batched is {ratio:.1f}x faster per run than serial "
          f"(serial total {sum(serial):.1f} s, batched {min(times['panda batched']):.2f} s "
          f"at best); the Panda batched costs "
          f"{base / rows['p3r smooth, batched (p3r.batch.simulate_batch)']:.1f}x the P3R "
          f"batched per run-step")
    ok = [(b, s) for b, s in zip(batched, serial_runs, strict=True)
          if not isinstance(s, Exception)]
    same_errors = all(isinstance(b, Exception) and str(b) == str(s)
                      for b, s in zip(batched, serial_runs, strict=True)
                      if isinstance(s, Exception))
    dq = max((float(np.abs(b.qd - s.qd).max()) for b, s in ok), default=float("nan"))
    print(f"batched = serial: max |qd difference| {dq:.2g} over {len(ok)} runs, "
          f"{n - len(ok)} failed runs with the same messages: {same_errors}")
    print(f"(batched: medians of {args.repeat} rounds; serial: median of {n} runs)")
    print(machine.line())
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"machine": machine.describe(), "runs": n, "steps": steps,
                       "us_per_run_step": rows, "serial_over_batched": ratio,
                       "max_qd_difference": dq}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
