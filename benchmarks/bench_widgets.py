"""Benchmark: slider-to-updated-figure latency of the live widgets, kernel side.

For each widget of the notebooks, one control is moved ``--repeat`` times (plus a
warm-up move) on two paths, interleaved move by move in the same process:

* **kept**: a :class:`p3rlib.viz.LiveFigure`, moved as the browser moves it
  (``control.set_state({"value": v})``, which is what a comm message does, with
  ``debounce=0`` so every move draws at once). Its one figure is updated in place
  and drawn to the PNG that goes to the ``ipywidgets.Image``; the time is from
  the new value to that PNG set on the image.
* **fresh**: the path before figures were kept: a new figure per move (the
  figure function called again) drawn to a PNG, as the old ``LiveFigure`` did.

Each path gets its own parameter values, so neither profits from the other's
simulation cache (runs that only differ by the transition settings share their
abrupt run on both paths, as they do in a notebook). For the widgets that
re-simulate, the bare ``simulate`` calls of one move are timed too. The report
gives medians and the ratio fresh / kept, with the machine (this machine is noisy).

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_widgets.py [--repeat 9] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import ipywidgets as w
import machine  # benchmarks/machine.py: what this ran on

from p3rlib.p3r.scenario import Scenario
from p3rlib.p3r.simulation import simulate
from p3rlib.viz import arm_figures, nbfigures, widgets


def _float_slider(value, lo, hi):
    return w.FloatSlider(value=value, min=lo, max=hi, step=1e-4)


def cases(n: int) -> dict:
    """name -> (figure function, control name, control, values kept, values fresh, fixed, sims).

    ``sims(v)`` lists the ``(scenario, method)`` runs one move to ``v`` simulates.
    """
    base = Scenario()
    run = simulate(base, "abrupt")
    shift = 0.37  # half a step apart: the fresh path never meets a kept value
    step = {  # control values: i-th move of each path
        "t_in": lambda i, s=0.0: 0.2 + 0.01 * (i + s),
        "clearance_limit": lambda i, s=0.0: 0.80 - 0.002 * (i + s),
        "q_A0": lambda i, s=0.0: 2.40 + 0.003 * (i + s),
    }

    def pair(key):
        return ([step[key](i) for i in range(n)], [step[key](i, shift) for i in range(n)])

    out = {}
    t_in_k, t_in_f = pair("t_in")
    out["transition_figure (t_in)"] = (
        widgets.transition_figure, "t_in", _float_slider(0.333, 0.1, 0.5), t_in_k, t_in_f,
        {"t_out": 0.033, "clearance_limit": 0.8},
        lambda v: [(base.replace(t_in=v), "smooth")])
    lim_k, lim_f = pair("clearance_limit")
    out["transition_figure (q_lim)"] = (
        widgets.transition_figure, "clearance_limit", _float_slider(0.85, 0.6, 0.9), lim_k, lim_f,
        {"t_in": 0.333, "t_out": 0.033},
        lambda v: [(base.replace(clearance_limit=v), "smooth"),
                   (base.replace(clearance_limit=v), "abrupt")])
    qa_k, qa_f = pair("q_A0")
    out["scenario_figure (q_A0)"] = (
        widgets.scenario_figure, "q_A0", _float_slider(2.9, 2.0, 3.0), qa_k, qa_f,
        {"v_A": -0.1, "joint": "A", "kind": "qd"},
        lambda v: [(base.replace(q_A0=v, v_A=-0.1), "abrupt"),
                   (base.replace(q_A0=v, v_A=-0.1), "smooth")])
    joints = ["A", "B", "C", "D", "pr"]
    out["scenario_figure (joint)"] = (
        widgets.scenario_figure, "joint", w.Dropdown(options=joints, value="pr"),
        [joints[i % 5] for i in range(n)], [joints[(i + 2) % 5] for i in range(n)],
        {"kind": "qd"}, None)
    out["velocity_field_figure (x0)"] = (
        widgets.velocity_field_figure, "x0", _float_slider(0.5, -1.5, 1.5),
        [-1.0 + 0.1 * i for i in range(n)], [-1.05 + 0.1 * i for i in range(n)],
        {"y0": 0.0, "omega": 1.0, "pitch": 0.1}, None)
    out["fourbar_figure (theta)"] = (
        widgets.fourbar_figure, "theta", _float_slider(1.0, 0.0, 6.3),
        [0.5 + 0.05 * i for i in range(n)], [0.52 + 0.05 * i for i in range(n)],
        {"omega": 1.0}, None)
    out["fourbar_primary_figure (theta)"] = (
        widgets.fourbar_primary_figure, "theta", _float_slider(1.0, 0.0, 6.3),
        [0.5 + 0.01 * i for i in range(n)], [0.505 + 0.01 * i for i in range(n)],
        {"primary": "d"}, None)
    out["robot_frame_figure (k)"] = (
        widgets.robot_frame_figure, "k", w.IntSlider(value=0, min=0, max=len(run.t) - 1),
        [5 * i + 1 for i in range(n)], [5 * i + 3 for i in range(n)], {"result": run}, None)
    out["self_motion_figure_live (q_A)"] = (
        widgets.self_motion_figure_live, "q_A", _float_slider(3.0, 0.3, 3.9),
        [2.5 + 0.02 * i for i in range(n)], [2.51 + 0.02 * i for i in range(n)], {}, None)
    # notebook 10: the Panda's sphere moved. Kept: the slider's positions run beforehand by
    # the batched engine (prefetch_panda_obstacle, as the notebook does), so a move draws;
    # fresh: a position never run (half a step off the grid) is simulated serially, abrupt
    # and smooth, and drawn into a new figure
    off_k = [round(-0.1 + 0.01 * i, 9) for i in range(n)]
    off_f = [round(-0.1 + 0.01 * (i + shift), 9) for i in range(n)]
    arm_figures.prefetch_panda_obstacle(off_k, ["y"], dt=0.001)
    out["panda_obstacle_figure (offset)"] = (
        arm_figures.panda_obstacle_figure, "offset", _float_slider(0.0, -0.15, 0.1), off_k,
        off_f, {"axis": "y", "dt": 0.001}, None)
    # notebook 05b: the time step of the teaching loop. Kept: the steps run beforehand
    # (prefetch_closure_drift, as the notebook does), so a move draws; fresh: a step never
    # run, two runs of run_steps and a new figure (a slider here, for steps off the grid)
    dt_k = [round(2.0 + 0.01 * i, 9) for i in range(n)]
    dt_f = [round(2.0 + 0.01 * (i + shift), 9) for i in range(n)]
    nbfigures.prefetch_closure_drift(dt_k, [1])
    out["closure_drift_figure_live (dt_ms)"] = (
        nbfigures.closure_drift_figure_live, "dt_ms", _float_slider(1.0, 0.25, 4.0), dt_k,
        dt_f, {"newton_steps": 1}, None)
    trig = ["limit", "anticipate"]
    out["switches_figure (trigger)"] = (
        widgets.switches_figure, "trigger", w.ToggleButtons(options=trig, value="limit"),
        [trig[(i + 1) % 2] for i in range(n)], [trig[i % 2] for i in range(n)], {}, None)
    return out


def browser_move(control, value) -> None:
    """Set ``value`` as a message from the browser does (selections send their index)."""
    if hasattr(control, "options"):
        control.set_state({"index": list(control.options).index(value)})
    else:
        control.set_state({"value": value})


def measure(fn, name, control, kept_values, fresh_values, fixed, dpi=80):
    """Interleaved timings (ms) of the kept and the fresh path; the first move is a warm-up."""
    live = widgets.LiveFigure(fn, {name: control}, fixed=fixed, dpi=dpi, debounce=0)
    kept, fresh = [], []
    for i, (vk, vf) in enumerate(zip(kept_values, fresh_values, strict=True)):
        before = live.renders
        t0 = time.perf_counter()
        browser_move(control, vk)
        t1 = time.perf_counter()
        assert live.renders == before + 1 and live.image.value[:4] == b"\x89PNG"
        t2 = time.perf_counter()
        widgets.figure_png(fn(**{name: vf}, **fixed), dpi)  # a new figure per move
        t3 = time.perf_counter()
        if i:
            kept.append((t1 - t0) * 1e3)
            fresh.append((t3 - t2) * 1e3)
    return statistics.median(kept), statistics.median(fresh)


def bare_ms(sims, values) -> float:
    """Median time of the bare ``simulate`` calls of one move (values shifted again)."""
    times = []
    for i, v in enumerate(values):
        t0 = time.perf_counter()
        for sc, m in sims(v + 1e-5):
            simulate(sc, m)
        if i:
            times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9, help="timed moves per widget (>= 2)")
    ap.add_argument("--json", help="also write the numbers to this file")
    args = ap.parse_args(argv)
    print(machine.line())
    if args.repeat < 2:
        print("error: --repeat must be >= 2", file=sys.stderr)
        return 2
    simulate(Scenario(), "smooth")  # warm-up: the polynomials' derivation
    rows = {}
    for label, (fn, name, control, kv, fv, fixed, sims) in cases(args.repeat + 1).items():
        kept, fresh = measure(fn, name, control, kv, fv, fixed)
        rows[label] = {"kept_ms": kept, "fresh_ms": fresh, "ratio": fresh / kept,
                       "simulate_ms": bare_ms(sims, kv) if sims else None}
    print(f"{'widget (control moved)':32} {'kept (ms)':>10} {'fresh (ms)':>11} {'ratio':>6} "
          f"{'of which simulate':>18}")
    for label, r in rows.items():
        sim = "-" if r["simulate_ms"] is None else f"{r['simulate_ms']:.1f}"
        print(f"{label:32} {r['kept_ms']:10.1f} {r['fresh_ms']:11.1f} {r['ratio']:6.2f} "
              f"{sim:>18}")
    print(f"(medians of {args.repeat} moves per path, interleaved; kept = LiveFigure, one figure "
          "updated in place, value -> PNG on its Image; fresh = a new figure per move -> PNG)")
    print(machine.line())
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"machine": machine.describe(), "repeat": args.repeat, "rows": rows}, f,
                      indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
