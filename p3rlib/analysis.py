"""Measuring a reproduction against the paper: event times, the fit, the scorecard.

* :func:`event_times` reads the condition changes of a run off its time grid;
  :func:`crossing_times` locates the two triggering crossings inside their step.
* :func:`fit_reconstruction` fits the two parameters the paper omits and that set
  the event times, ``q_A0`` and ``v_A``, with :func:`scipy.optimize.least_squares`.
* :func:`scorecard` compares every number the paper reports with ours and says why
  they differ; :func:`continuity_table` and :func:`dt_study` measure the switching.
* :func:`output_kink` and :func:`output_kink_study` measure the velocity kink at the
  end of the output transition for both ``output_end`` settings, and its dt scaling.
* :func:`exact_event_times` finds the switching instants by root finding on the
  re-solved closure instead of reading them off the time grid.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import brentq, least_squares

from . import switching as sw
from .p3r import JOINTS
from .scenario import Scenario, load_scenario
from .simulate import Result, initial_configuration, simulate

__all__ = [
    "DATA_DIR",
    "reported",
    "event_times",
    "crossing_times",
    "FitResult",
    "fit_reconstruction",
    "scorecard",
    "reconstruction_choices",
    "continuity_table",
    "dt_study",
    "scorecard_markdown",
    "output_kink",
    "output_kink_study",
    "exact_event_times",
]

#: The repository's ``data/`` folder (reported numbers and reference data).
DATA_DIR = Path(__file__).resolve().parent.parent / "data"

_JOINT_INDEX = {n: i for i, n in enumerate(JOINTS)}
_EVENT_KEYS = {
    sw.INPUT_TRANSITION: "input_transition",
    sw.AVOID_COLLISION: "avoid_collision",
    sw.OUTPUT_TRANSITION: "output_transition",
}


def reported() -> dict:
    """The numbers the paper prints, from ``data/paper_reported.json``.

    Examples
    --------
    >>> reported()["event_times_s"]["input_transition"]
    0.276
    """
    path = DATA_DIR / "paper_reported.json"
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"reference data not found at {path}; run from a clone of the "
                         f"repository (pip install -e .)") from None


def event_times(result: Result) -> dict[str, float]:
    """Grid times at which a smooth run enters each condition of its first cycle.

    Keys: ``input_transition``, ``avoid_collision``, ``output_transition`` and
    ``monitoring_again`` (NaN where the run never gets there). For an abrupt run
    ``avoid_collision`` and ``monitoring_again`` are filled.

    Examples
    --------
    >>> from p3rlib.simulate import simulate
    >>> event_times(simulate(method="smooth"))["avoid_collision"]
    0.609
    """
    out = {k: math.nan for k in (*_EVENT_KEYS.values(), "monitoring_again")}
    seen_avoid = False
    for t, c in result.events()[1:]:
        key = _EVENT_KEYS.get(c)
        if key and math.isnan(out[key]):
            out[key] = t
        seen_avoid |= c == sw.AVOID_COLLISION
        if c == sw.MONITORING and seen_avoid and math.isnan(out["monitoring_again"]):
            out["monitoring_again"] = t
    return out


def crossing_times(result: Result) -> dict[str, float]:
    """Detection and exit instants located inside their time step.

    ``detection``: where the clearance crosses the limit (linear interpolation
    between the two samples around the first switch); ``exit``: where the
    clearance rate of model 1 turns positive. NaN when the run has no such event.

    Examples
    --------
    >>> from p3rlib.simulate import simulate
    >>> ct = crossing_times(simulate(method="smooth"))
    >>> 0.275 < ct["detection"] <= 0.276
    True
    """
    t, c, dt = result.t, result.condition, result.scenario.dt
    pr = result.column("pr")
    lim = result.scenario.clearance_limit
    out = {"detection": math.nan, "exit": math.nan}
    ks = np.flatnonzero(c != sw.MONITORING)
    if ks.size == 0 or ks[0] == 0:
        return out
    k = ks[0]
    out["detection"] = float(t[k - 1] + dt * (pr[k - 1] - lim) / (pr[k - 1] - pr[k]))
    leave = [i for i in range(k + 1, len(c)) if c[i - 1] == sw.AVOID_COLLISION
             and c[i] != sw.AVOID_COLLISION]
    if leave:
        i = leave[0]
        m = result.monitor_rate
        out["exit"] = float(t[i - 1] + dt * (-m[i - 1]) / (m[i] - m[i - 1]))
    return out


@dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`fit_reconstruction`.

    Attributes
    ----------
    scenario : Scenario
        The start scenario with the fitted ``q_A0`` and ``v_A``.
    targets : dict
        Continuous detection and exit instants aimed at (s).
    achieved : dict
        The same instants in the fitted run (s).
    residuals : dict
        ``achieved - targets`` (s).
    grid_events : dict
        The four grid event times of the fitted smooth run (s).
    evaluations : int
        Simulations the optimiser ran.

    Examples
    --------
    >>> fit = fit_reconstruction(progress=False)
    >>> max(abs(v) for v in fit.residuals.values()) < 1e-9
    True
    """

    scenario: Scenario
    targets: dict
    achieved: dict
    residuals: dict
    grid_events: dict
    evaluations: int


def fit_reconstruction(scenario=None, progress: bool = True) -> FitResult:
    """Fit ``q_A0`` and ``v_A`` so that the smooth run switches when the paper's does.

    The paper prints event times to the millisecond on a 1 ms grid, so a reported
    time ``t`` says the crossing happened in ``(t - dt, t]``. The fit aims the
    continuous detection and exit crossings at the middle of those steps
    (``0.276 - dt/2`` and ``0.755 - dt/2``). The other two reported times follow
    from ``t_in`` and ``t_out``.

    Parameters
    ----------
    scenario : Scenario, dict, path or None
        Start values (default: the reconstructed defaults).
    progress : bool
        Show a progress bar (tqdm) over the simulations.

    Returns
    -------
    FitResult

    Examples
    --------
    >>> fit = fit_reconstruction(progress=False)
    >>> fit.grid_events["output_transition"]
    0.755
    """
    sc = load_scenario(scenario)
    rep = reported()["event_times_s"]
    targets = {"detection": rep["input_transition"] - sc.dt / 2,
               "exit": rep["output_transition"] - sc.dt / 2}
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(desc="fitting q_A0 and v_A", unit="sim", leave=False)
    count = [0]

    def residual(x):
        count[0] += 1
        if bar is not None:
            bar.update(1)
        trial = sc.with_(q_A0=float(x[0]), v_A=float(x[1]))
        try:
            r = simulate(trial, "smooth")
        except ValueError:
            return np.array([1.0, 1.0])
        ct = crossing_times(r)
        return np.array([
            (ct["detection"] if math.isfinite(ct["detection"]) else sc.duration)
            - targets["detection"],
            (ct["exit"] if math.isfinite(ct["exit"]) else sc.duration) - targets["exit"]])

    try:
        sol = least_squares(residual, x0=[sc.q_A0, sc.v_A], x_scale=[0.01, 0.01],
                            diff_step=1e-4, xtol=1e-12, ftol=1e-12, gtol=1e-12,
                            max_nfev=60)
    finally:
        if bar is not None:
            bar.close()
    fitted = sc.with_(q_A0=float(sol.x[0]), v_A=float(sol.x[1]))
    run = simulate(fitted, "smooth")
    ach = crossing_times(run)
    return FitResult(fitted, targets, ach, {k: ach[k] - targets[k] for k in targets},
                     event_times(run), count[0])


def _peak(result: Result, joint: str) -> tuple[float, float]:
    a = np.abs(result.column(joint, "qdd"))
    i = int(np.argmax(a))
    return float(a[i]), float(result.t[i])


def scorecard(abrupt: Result, smooth: Result) -> list[dict]:
    """Rows ``quantity, reported, reproduced, difference, unit, why`` for every reported number.

    Parameters
    ----------
    abrupt, smooth : Result
        Runs of the same scenario with the two methods.

    Examples
    --------
    >>> from p3rlib.simulate import simulate
    >>> rows = scorecard(simulate(method="abrupt"), simulate(method="smooth"))
    >>> rows[0]["quantity"], rows[0]["reported"]
    ('input transition starts', 0.276)
    """
    rep = reported()
    ev = event_times(smooth)
    dt = smooth.scenario.dt
    rows = []
    why_grid = (f"on the same {dt * 1e3:g} ms grid as the paper; q_A0 and v_A are fitted "
                f"to the detection and exit times, so agreement here is by construction "
                f"(the other two follow from t_in and t_out)")
    for n, (key, label) in enumerate((("input_transition", "input transition starts"),
                                      ("avoid_collision", "avoid collision starts"),
                                      ("output_transition", "output transition starts"),
                                      ("monitoring_again", "monitoring resumes"))):
        rows.append(_row(label, rep["event_times_s"][key], ev[key], "s",
                         why_grid if n == 0 else "as for the first event time"))
    peak, t_peak = _peak(abrupt, "pr")
    peak_b = float(np.abs(np.diff(abrupt.column("pr", "qd"))).max() / abrupt.scenario.dt)
    jump = float(np.abs(np.diff(abrupt.column("pr", "qd"))).max())
    pr_q = abrupt.column("pr")
    peak_pos = float(np.abs(np.gradient(np.gradient(pr_q, abrupt.scenario.dt),
                                        abrupt.scenario.dt)).max())
    h = 5e-4  # m: how the peak moves with the start position of the carriage
    sens = (_peak(simulate(abrupt.scenario.with_(q_A0=abrupt.scenario.q_A0 + h), "abrupt"),
                  "pr")[0]
            - _peak(simulate(abrupt.scenario.with_(q_A0=abrupt.scenario.q_A0 - h), "abrupt"),
                    "pr")[0]) / (2 * h) * 1e-3
    rows.append(_row(
        "abrupt peak pr acceleration", rep["abrupt_peak_pr_acceleration"]["value_m_s2"], peak,
        "m/s^2",
        f"the peak is a velocity jump of {jump:.3f} m/s divided by the differencing step: "
        f"central differences (ours) give jump/(2 dt) = {peak:.1f}, a one-step backward "
        f"difference would give {peak_b:.1f}, and differencing the positions twice "
        f"(np.gradient) {peak_pos:.1f}. With Davies velocities the jump is the approach "
        f"rate of the clearance at detection, so the peak moves only {sens:+.2f} m/s^2 per "
        f"mm of q_A0; with position differences it depends on where the crossing falls "
        f"inside its step"))
    rows.append(_row(
        "time of that peak", rep["abrupt_peak_pr_acceleration"]["time_s"], t_peak, "s",
        "our peak sits on the detection step (central differences split it over the "
        "samples either side); both runs are identical until detection, so a peak 3 ms "
        "after the smooth run's detection would need a later abrupt trigger, which the "
        "method as described does not have"))
    held = smooth.column("pr")[smooth.condition == sw.AVOID_COLLISION]
    held_a = abrupt.column("pr")[abrupt.condition == sw.AVOID_COLLISION]
    rows.append(_row(
        "held clearance (smooth)", rep["held_clearance_m"],
        float(np.median(held)) if held.size else math.nan, "m",
        "the quintic ends exactly on the limit and model 2 holds it"))
    rows.append(_row(
        "held clearance (abrupt)", rep["held_clearance_m"],
        float(np.median(held_a)) if held_a.size else math.nan, "m",
        "the abrupt switch holds the clearance of the first sample past the limit, "
        "a little inside it"))
    return rows


def _row(quantity, rep_value, ours, unit, why):
    diff = ours - rep_value if math.isfinite(ours) else math.nan
    return {"quantity": quantity, "reported": rep_value, "reproduced": ours,
            "difference": diff, "unit": unit, "why": why}


def reconstruction_choices(scenario: Scenario, fit: FitResult | None = None) -> list[dict]:
    """What the paper leaves out, what we chose, and the measured reason for each.

    Examples
    --------
    >>> from p3rlib.scenario import Scenario
    >>> reconstruction_choices(Scenario())[0]["parameter"]
    'elbow branch'
    """
    sc = scenario
    rows = []
    down = sc.with_(elbow="down")
    try:
        r_down = simulate(down, "abrupt")
        down_min = float(r_down.column("pr").min())
        down_txt = f"with the elbow down the clearance never drops below {down_min:.2f} m"
    except ValueError as e:
        down_txt = f"the elbow-down start fails: {e}"
    rows.append({"parameter": "elbow branch", "choice": sc.elbow,
                 "reason": f"{down_txt}, so only 'up' can reach the 0.8 m limit"})
    fast = sc.with_(trajectory={"rate": math.pi})
    try:
        ev_fast = event_times(simulate(fast, "smooth"))
        fast_txt = ("with rate pi the smooth run switches at " + ", ".join(
            f"{k} {v:.3f} s" for k, v in ev_fast.items() if math.isfinite(v)))
    except ValueError as e:
        fast_txt = f"with rate pi the run fails: {e}"
    rows.append({"parameter": "trajectory rate (Eq. 12 typo)",
                 "choice": f"{sc.trajectory.rate:.6f} rad/s (pi/2 on every term)",
                 "reason": f"pi/2 is printed in the x term; {fast_txt}, which does not "
                           f"match the reported times"})
    rows.append({"parameter": "time step dt", "choice": f"{sc.dt} s",
                 "reason": "the paper's times have three decimals and its acceleration "
                           "peak has the size of a velocity jump over about 1 ms"})
    if fit is not None:
        rows.append({"parameter": "q_A0 and v_A",
                     "choice": f"q_A0 = {fit.scenario.q_A0:.6f} m, v_A = "
                               f"{fit.scenario.v_A:.6f} m/s",
                     "reason": "least-squares fit of the detection and exit crossings; "
                               "residuals " + ", ".join(
                                   f"{k} {v * 1e3:+.4f} ms" for k, v in fit.residuals.items())
                               + f" after {fit.evaluations} simulations"})
    q0 = initial_configuration(sc)
    rows.append({"parameter": "start pose",
                 "choice": f"q = {np.round(q0[:4], 4).tolist()} (A m, B C D rad)",
                 "reason": f"tool on Eq. (12) at t = 0 with the carriage at q_A0; clearance "
                           f"{q0[5]:.3f} m, outside the limit"})
    rows.append({"parameter": "accelerations", "choice": sc.differentiation + " differences",
                 "reason": "of the Davies velocities; the paper does not say how it "
                           "differentiated, and central differences come closest to its "
                           "peak (see the scorecard)"})
    try:
        kink = output_kink(sc)
        kink_txt = (f"the carriage velocity steps by {kink['exit']['jump']['A']:.3f} m/s in one "
                    f"sample at t = {kink['exit']['time']:.3f} s, against "
                    f"{kink['matched']['jump']['A']:.1e} m/s with 'matched'")
    except ValueError as e:
        kink_txt = f"the comparison could not be run: {e}"
    rows.append({"parameter": "output-transition end", "choice": sc.output_end,
                 "reason": "'matched' ends the quartic on the rate and acceleration model 1 "
                           "has when it takes over, so nothing jumps; with 'exit' (model 1's "
                           "values at the exit instant, the paper's literal reading) "
                           + kink_txt})
    return rows


def continuity_table(abrupt: Result, smooth: Result) -> list[dict]:
    """At every switching instant: the largest one-step velocity jump, per method and joint.

    Each row has ``method``, ``time``, ``condition`` (entered), ``jumps`` (dict joint ->
    |qd[k] - qd[k-1]|), and the run's peak |qdd| per joint in ``peaks``.

    Examples
    --------
    >>> from p3rlib.simulate import simulate
    >>> rows = continuity_table(simulate(method="abrupt"), simulate(method="smooth"))
    >>> rows[0]["method"], rows[0]["condition"]
    ('abrupt', 'avoid_collision')
    """
    from .p3r import JOINTS
    rows = []
    for res in (abrupt, smooth):
        peaks = {j: float(np.abs(res.qdd[:, i]).max()) for i, j in enumerate(JOINTS)}
        for t, c in res.events()[1:]:
            k = int(round(t / res.scenario.dt))
            jumps = {j: float(abs(res.qd[k, i] - res.qd[k - 1, i])) for i, j in enumerate(JOINTS)}
            rows.append({"method": res.method, "time": t, "condition": c, "jumps": jumps,
                         "peaks": peaks})
    return rows


def dt_study(scenario, dts=(0.002, 0.001, 0.0005, 0.00025), progress: bool = False
             ) -> list[dict]:
    """Peak accelerations against the time step, abrupt and smooth.

    Returns one row per ``dt`` with the abrupt peak |qdd_pr| and the largest |qdd| of
    any joint for both methods, and the smooth run's largest one-step velocity change.
    The abrupt peaks grow like 1/dt (a jump over a shrinking step); the smooth ones
    converge to the true accelerations.

    Examples
    --------
    >>> rows = dt_study(None, dts=(0.002, 0.001))
    >>> rows[1]["abrupt_peak_pr"] > 1.8 * rows[0]["abrupt_peak_pr"]   # grows like 1/dt
    True
    """
    sc = load_scenario(scenario)
    it = dts
    if progress:
        from tqdm.auto import tqdm
        it = tqdm(dts, desc="dt study", unit="dt", leave=False)
    rows = []
    for dt in it:
        s = sc.with_(dt=float(dt))
        a, m = simulate(s, "abrupt"), simulate(s, "smooth")
        rows.append({
            "dt": float(dt),
            "abrupt_peak_pr": _peak(a, "pr")[0],
            "abrupt_peak_any": float(np.abs(a.qdd).max()),
            "smooth_peak_pr": _peak(m, "pr")[0],
            "smooth_peak_any": float(np.abs(m.qdd).max()),
            "smooth_max_step": float(np.abs(np.diff(m.qd, axis=0)).max()),
        })
    return rows


def _fmt(x, unit=""):
    if isinstance(x, str):
        return x
    if not math.isfinite(x):
        return "n/a"
    return f"{x:.4g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.3e}"


def scorecard_markdown(score: list[dict], choices: list[dict], continuity: list[dict],
                       dts: list[dict], fit: FitResult | None = None) -> str:
    """The scorecard as a Markdown document.

    Examples
    --------
    >>> scorecard_markdown([], [], [], []).splitlines()[0]
    '# Scorecard: P3R smooth switching, paper against reproduction'
    """
    out = ["# Scorecard: P3R smooth switching, paper against reproduction", ""]
    out += ["## Reported numbers", "",
            "| quantity | reported | reproduced | difference | unit | why |",
            "|---|---|---|---|---|---|"]
    for r in score:
        # the paper's numbers as printed (4 significant digits would turn 422.95 into 422.9)
        out.append(f"| {r['quantity']} | {r['reported']:.10g} | {_fmt(r['reproduced'])} | "
                   f"{_fmt(r['difference'])} | {r['unit']} | {r['why']} |")
    out += ["", "## What the paper leaves out, and what we chose", "",
            "| parameter | choice | reason |", "|---|---|---|"]
    for r in choices:
        out.append(f"| {r['parameter']} | {r['choice']} | {r['reason']} |")
    if fit is not None:
        out += ["", f"Fit: {fit.evaluations} simulations; residuals (s): "
                + ", ".join(f"{k} {v:+.3e}" for k, v in fit.residuals.items()), ""]
    out += ["", "## Continuity at the switching instants", "",
            "Largest one-step change of a joint velocity |qd[k] - qd[k-1]| at the sample "
            "where the condition changes (m/s or rad/s).", "",
            "| method | t (s) | enters | A | B | C | D | pr |", "|---|---|---|---|---|---|---|---|"]
    for r in continuity:
        j = r["jumps"]
        out.append(f"| {r['method']} | {r['time']:.3f} | {r['condition']} | "
                   + " | ".join(_fmt(j[n]) for n in ("A", "B", "C", "D", "pr")) + " |")
    out += ["", "Peak |qdd| over the run (m/s^2 or rad/s^2):", "",
            "| method | A | B | C | D | pr |", "|---|---|---|---|---|---|"]
    for method in ("abrupt", "smooth"):
        r = next(x for x in continuity if x["method"] == method) if any(
            x["method"] == method for x in continuity) else None
        if r:
            out.append(f"| {method} | " + " | ".join(_fmt(r["peaks"][n])
                                                    for n in ("A", "B", "C", "D", "pr")) + " |")
    out += ["", "## Peak accelerations against the time step (not in the paper)", "",
            "| dt (s) | abrupt peak pr | abrupt peak, any joint | abrupt peak pr x dt | "
            "smooth peak pr | smooth peak, any joint | smooth max one-step change |",
            "|---|---|---|---|---|---|---|"]
    for r in dts:
        out.append(f"| {r['dt']:g} | {_fmt(r['abrupt_peak_pr'])} | {_fmt(r['abrupt_peak_any'])}"
                   f" | {_fmt(r['abrupt_peak_pr'] * r['dt'])} | {_fmt(r['smooth_peak_pr'])} | "
                   f"{_fmt(r['smooth_peak_any'])} | {_fmt(r['smooth_max_step'])} |")
    return "\n".join(out) + "\n"


_KINK_JOINTS = ("A", "B", "C", "D", "pr")


def _end_of_output(result: Result) -> int:
    c = result.condition
    for i in range(1, len(c)):
        if c[i] == sw.MONITORING and c[i - 1] == sw.OUTPUT_TRANSITION:
            return i
    raise ValueError("the run never ends an output transition (no exit from the obstacle "
                     "within the experiment time)")


def output_kink(scenario=None, joints=_KINK_JOINTS) -> dict:
    """Velocity kink where model 1 takes over at the end of the output transition.

    Runs the smooth method twice, with ``output_end="exit"`` (the quartic ends on
    model 1's rate and acceleration at the exit instant, the paper's reading) and
    ``"matched"`` (they are solved for at the end of the transition), and measures
    at the first model-1 sample ``k`` after the transition:

    * ``jump``: ``|qd[k] - qd[k-1]|``, the one-step velocity change;
    * ``second_difference``: ``|qd[k] - 2 qd[k-1] + qd[k-2]|``. It is O(1) for a
      velocity jump, O(dt) for an acceleration jump and O(dt^2) when velocity and
      acceleration are both continuous.

    Parameters
    ----------
    scenario : Scenario, dict, path or None
        Its ``output_end`` is overridden by both settings.
    joints : sequence of str

    Returns
    -------
    dict
        ``{"dt": s, "exit": {...}, "matched": {...}}``; each setting holds ``time``
        (s, the sample k), ``jump`` and ``second_difference`` (dicts joint ->
        m/s or rad/s).

    Examples
    --------
    >>> k = output_kink()
    >>> round(k["exit"]["jump"]["A"], 2), k["matched"]["jump"]["A"] < 1e-3
    (0.18, True)
    """
    sc = load_scenario(scenario)
    out = {"dt": sc.dt}
    for setting in ("exit", "matched"):
        r = simulate(sc.with_(output_end=setting), "smooth")
        k = _end_of_output(r)
        if k < 2:
            raise ValueError("the output transition ends before the third sample")
        qd = r.qd
        idx = {j: _JOINT_INDEX[j] for j in joints}
        out[setting] = {
            "time": float(r.t[k]),
            "jump": {j: float(abs(qd[k, i] - qd[k - 1, i])) for j, i in idx.items()},
            "second_difference": {j: float(abs(qd[k, i] - 2 * qd[k - 1, i] + qd[k - 2, i]))
                                  for j, i in idx.items()},
        }
    return out


def output_kink_study(scenario=None, dts=(0.002, 0.001, 0.0005, 0.00025),
                      joints=_KINK_JOINTS) -> dict:
    """:func:`output_kink` over several time steps, with the observed orders in dt.

    Returns
    -------
    dict
        ``rows``: the :func:`output_kink` result of each ``dt``; ``order``:
        ``{setting: {measure: {joint: p}}}``, the slope ``p`` of a least-squares
        line through ``log(value)`` against ``log(dt)`` over the two finest steps
        (``value ~ dt^p``: 0 is a jump that does not shrink, 1 a slope, 2 smooth).

    Examples
    --------
    >>> st = output_kink_study(dts=(0.001, 0.0005))
    >>> round(st["order"]["exit"]["jump"]["A"]), round(st["order"]["matched"]["jump"]["A"])
    (0, 2)
    """
    dts = tuple(float(x) for x in dts)
    if len(dts) < 2:
        raise ValueError(f"need at least two time steps, got {list(dts)}")
    sc = load_scenario(scenario)
    rows = [output_kink(sc.with_(dt=dt), joints) for dt in dts]
    order = {}
    for setting in ("exit", "matched"):
        order[setting] = {}
        for measure in ("jump", "second_difference"):
            order[setting][measure] = {}
            for j in joints:
                x = np.log(dts[-2:])
                y = np.log([max(r[setting][measure][j], 1e-300) for r in rows[-2:]])
                order[setting][measure][j] = float((y[1] - y[0]) / (x[1] - x[0]))
    return {"rows": rows, "order": order}


class _Resolver:
    """Closed configurations and model-1 rates at any time, by re-solving the closure."""

    def __init__(self, sc: Scenario):
        from .simulate import robot_of
        self.sc = sc
        self.robot = robot_of(sc)
        m1, m2 = self.robot.model(1), self.robot.model(2)
        self.p1, self.s1 = m1.primary_index, m1.secondary_index
        self.s2 = m2.secondary_index

    def configuration(self, t, q_near, carriage=None, clearance=None):
        """Closure at time ``t`` with the carriage (model 1) or clearance (model 2) set."""
        q = np.array(q_near, dtype=float)
        x, y, phi = self.sc.trajectory.pose(t)
        q[_JOINT_INDEX["rz"]], q[_JOINT_INDEX["px"]], q[_JOINT_INDEX["py"]] = phi, x, y
        if clearance is None:
            q[_JOINT_INDEX["A"]], s = carriage, self.s1
        else:
            q[_JOINT_INDEX["pr"]], s = clearance, self.s2
        for _ in range(50):
            e = self.robot.closure_error(q)
            if np.abs(e).max() < 1e-14:
                break
            q[s] -= np.linalg.solve(self.robot.network_matrix(q)[:, s], e)
        return q

    def model1_rates(self, t, q):
        """Model-1 joint rates (Eq. 7 with the carriage velocity imposed) at ``q``, ``t``."""
        N = self.robot.network_matrix(q)
        phid_x_y = self.sc.trajectory.velocity(t)
        qd_p = np.array([self.sc.v_A, phid_x_y[2], phid_x_y[0], phid_x_y[1]])
        qd = np.empty(10)
        qd[self.p1] = qd_p
        qd[self.s1] = -np.linalg.solve(N[:, self.s1], N[:, self.p1] @ qd_p)
        return qd


def _root_near(f, t_lo, t_hi, dt, t_min, t_max, xtol):
    """Root of ``f`` in ``[t_lo, t_hi]``, widened by steps of ``dt`` until it changes sign."""
    for _ in range(6):
        a, b = max(t_lo, t_min), min(t_hi, t_max)
        fa, fb = f(a), f(b)
        if fa == 0.0:
            return a
        if fa * fb <= 0.0:
            return float(brentq(f, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps))
        t_lo, t_hi = t_lo - dt, t_hi + dt
    return math.nan


def exact_event_times(result: Result, xtol: float = 1e-14) -> dict[str, float]:
    """Switching instants of a run located by root finding, not on the time grid.

    The grid only says that a switch happened within the step before the sample.
    Here each triggering condition is turned into a continuous function of time by
    re-solving the closure of both circuits at any instant (the same error-chain
    Newton iteration the simulation uses, from the neighbouring sample), and
    :func:`scipy.optimize.brentq` finds its zero:

    * detection: model 1 state at ``t`` (carriage ``q_A0 + v_A t``, tool on Eq. 12);
      the root of ``q_pr(t) - q_lim`` (``trigger="limit"``), or of the undershoot
      margin of the quintic started at ``t`` (``"anticipate"``,
      :func:`p3rlib.switching.undershoot_margin`, acceleration by central
      differences of the model-1 rate);
    * exit: clearance held at ``q_lim``, tool on Eq. 12; the root of the clearance
      rate that model 1 would give.

    The transitions then last exactly ``t_in`` and ``t_out``. In continuous time
    the hold is at ``q_lim`` for both methods (the grid's abrupt run holds the
    clearance of its first sample past the limit instead).

    Parameters
    ----------
    result : Result
        A run with at least a detection; its scenario sets the geometry.
    xtol : float
        Absolute tolerance of the roots in s.

    Returns
    -------
    dict
        Keys of :func:`event_times` (``input_transition``, ``avoid_collision``,
        ``output_transition``, ``monitoring_again``; NaN where the run never gets
        there) plus ``detection`` and ``exit``, all in s.

    Examples
    --------
    >>> from p3rlib.simulate import simulate
    >>> ex = exact_event_times(simulate(method="smooth"))
    >>> 0.275 < ex["detection"] < 0.276, round(ex["avoid_collision"] - ex["detection"], 12)
    (True, 0.333)
    """
    sc, t, dt = result.scenario, result.t, result.scenario.dt
    c = result.condition
    keys = (*_EVENT_KEYS.values(), "monitoring_again", "detection", "exit")
    out = {k: math.nan for k in keys}
    ks = np.flatnonzero(c != sw.MONITORING)
    if ks.size == 0 or ks[0] == 0:
        return out
    k = int(ks[0])
    res = _Resolver(sc)
    lim = sc.clearance_limit
    iA, iPR = _JOINT_INDEX["A"], _JOINT_INDEX["pr"]
    q_ref, t_ref = result.q[k - 1], float(t[k - 1])

    def monitored(x):
        q = res.configuration(x, q_ref, carriage=q_ref[iA] + sc.v_A * (x - t_ref))
        return q, res.model1_rates(x, q)

    if result.method == "smooth" and sc.trigger == "anticipate":
        h = 1e-5

        def f_det(x):
            q, qd = monitored(x)
            acc = (monitored(x + h)[1][iPR] - monitored(x - h)[1][iPR]) / (2 * h)
            return sw.undershoot_margin(q[iPR] - lim, qd[iPR], acc, sc.t_in)
        lo, hi = t[k - 1], t[min(k + 1, len(t) - 1)]
    else:
        def f_det(x):
            return monitored(x)[0][iPR] - lim
        lo, hi = t[k - 1], t[k]
    det = _root_near(f_det, float(lo), float(hi), dt, 0.0, float(t[-1]), xtol)
    out["detection"] = out["input_transition"] = det
    smooth = result.method == "smooth"
    if smooth:
        out["avoid_collision"] = det + sc.t_in
    else:
        out["input_transition"] = math.nan
        out["avoid_collision"] = det
    leave = [i for i in range(k + 1, len(c))
             if c[i - 1] == sw.AVOID_COLLISION and c[i] != sw.AVOID_COLLISION]
    if not leave:
        return out
    i = leave[0]
    q_hold = result.q[i - 1]

    def f_exit(x):
        q = res.configuration(x, q_hold, clearance=lim)
        return res.model1_rates(x, q)[iPR]

    ex = _root_near(f_exit, float(t[i - 1]), float(t[i]), dt, 0.0, float(t[-1]), xtol)
    out["exit"] = ex
    if smooth:
        out["output_transition"] = ex
        out["monitoring_again"] = ex + sc.t_out
    else:
        out["monitoring_again"] = ex
    return out
