"""The scorecard: every number the paper reports against ours, and why they differ.

:func:`scorecard`, :func:`reconstruction_choices` and :func:`continuity_table`
build the rows; :func:`scorecard_markdown` writes them as one document.
"""

from __future__ import annotations

import math

import numpy as np

from ..p3r import switching as sw
from ..p3r.robot import JOINTS
from ..p3r.scenario import Scenario
from ..p3r.simulation import Result, initial_configuration, simulate
from .convergence import STEP_UNITS, output_kink
from .events import event_times, peak
from .falsification import (
    PEAK_RTOL,
    peak_hypotheses,
    peak_sensitivity,
    position_difference_peak,
)
from .fit import FitResult
from .rate_reading import closest_clearance, compatible_rates, hold_window, stored_comparison
from .reference import reported
from .tables import markdown_table, short_number

__all__ = ["scorecard", "reconstruction_choices", "continuity_table", "scorecard_markdown"]


def scorecard(abrupt: Result, smooth: Result, fitted: bool = True) -> list[dict]:
    """Rows ``quantity, reported, reproduced, difference, unit, why`` for every reported number.

    Parameters
    ----------
    abrupt, smooth : Result
        Runs of the same scenario with the two methods.
    fitted : bool
        Whether ``q_A0`` and ``v_A`` were fitted to the paper's event times (then
        their agreement is by construction, and the rows say so). An event the run
        never reaches is reported as not reached, never as agreeing.

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> rows = scorecard(simulate(method="abrupt"), simulate(method="smooth"))
    >>> rows[0]["quantity"], rows[0]["reported"]
    ('input transition starts', 0.276)
    """
    rep = reported()
    ev = event_times(smooth)
    dt = smooth.scenario.dt
    rows = []
    if fitted:
        why_grid = (f"on the same {dt * 1e3:g} ms grid as the paper; q_A0 and v_A are "
                    f"fitted to the detection and exit times, so agreement here is by "
                    f"construction (the other two follow from t_in and t_out)")
    else:
        why_grid = (f"on the same {dt * 1e3:g} ms grid as the paper, with q_A0 and v_A as "
                    f"given (not fitted)")
    first = True
    for key, label in (("input_transition", "input transition starts"),
                       ("avoid_collision", "avoid collision starts"),
                       ("output_transition", "output transition starts"),
                       ("monitoring_again", "monitoring resumes")):
        if not math.isfinite(ev[key]):
            why = ("not reached: the smooth run never enters this condition within the "
                   "experiment time, so the paper's time cannot be compared")
        else:
            why, first = (why_grid if first else "as for the first event time"), False
        rows.append(_row(label, rep["event_times_s"][key], ev[key], "s", why))
    peak_c, t_peak = peak(abrupt, "pr")
    peak_b = float(np.abs(np.diff(abrupt.column("pr", "qd"))).max() / abrupt.scenario.dt)
    jump = float(np.abs(np.diff(abrupt.column("pr", "qd"))).max())
    peak_pos = position_difference_peak(abrupt, "pr")[0]
    sens = peak_sensitivity(abrupt.scenario)  # how the peak moves with q_A0, per mm
    verdict, on_time = _falsification_clauses(abrupt.scenario)
    rows.append(_row(
        "abrupt peak pr acceleration", rep["abrupt_peak_pr_acceleration"]["value_m_s2"], peak_c,
        "m/s^2",
        f"{peak_c / rep['abrupt_peak_pr_acceleration']['value_m_s2'] - 1:+.1%} against the "
        f"paper, an unexplained gap: a consistency check, not evidence. The peak is a velocity "
        f"jump of {jump:.3f} m/s divided by the differencing step: central differences "
        f"(ours) give jump/(2 dt) = {peak_c:.1f}, a one-step backward difference would "
        f"give {peak_b:.1f}, and differencing the positions twice (np.gradient) "
        f"{peak_pos:.1f}; the scheme and dt = {abrupt.scenario.dt * 1e3:g} ms were chosen "
        f"knowing the paper's peak, so its agreement is not independent. With Davies "
        f"velocities the jump is the approach rate of the clearance at detection, so the "
        f"peak moves only {sens:+.2f} m/s^2 per mm of q_A0 (the fit does not explain the "
        f"gap); {verdict}"))
    rows.append(_row(
        "time of that peak", rep["abrupt_peak_pr_acceleration"]["time_s"], t_peak, "s",
        "our peak sits on the detection step (central differences split it over the "
        "samples either side); both runs are identical until detection, and the method "
        f"as described has no later abrupt trigger; {on_time}"))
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


def _falsification_clauses(scenario: Scenario) -> tuple[str, str]:
    """What the falsification table says about the peak's size and its time, as clauses."""
    try:
        rows = peak_hypotheses(scenario)
    except ValueError as e:
        return (f"the falsification table could not be built ({e})",) * 2
    size = [r for r in rows if r["peak_matches"]]
    timed = [r for r in rows if r["time_matches"]]
    verdict = (f"of the {len(rows)} hypotheses of the falsification table "
               f"(studies.falsification: trigger delays, differencing schemes, time steps, "
               f"clearance from the centre) " + (
                   "none gives the paper's peak within "
                   f"{PEAK_RTOL:.0%}" if not size else
                   "those within " f"{PEAK_RTOL:.0%} of the paper's peak are: "
                   + ", ".join(r["hypothesis"] for r in size)))
    on_time = ("no hypothesis of the falsification table puts the peak at the paper's time"
               if not timed else
               "; ".join(f"{r['hypothesis']} puts it at {r['peak_time']:.3f} s but makes it "
                         f"{r['peak']:.1f} m/s^2: that fixes the time, not the size"
                         for r in timed))
    return verdict, on_time


def _row(quantity, rep_value, ours, unit, why):
    diff = ours - rep_value if math.isfinite(ours) else math.nan
    return {"quantity": quantity, "reported": rep_value, "reproduced": ours,
            "difference": diff, "unit": unit, "why": why}


def reconstruction_choices(scenario: Scenario, fit: FitResult | None = None) -> list[dict]:
    """What the paper leaves out, what we chose, and the measured reason for each.

    Examples
    --------
    >>> from p3rlib.p3r.scenario import Scenario
    >>> reconstruction_choices(Scenario())[0]["parameter"]
    'elbow branch'
    """
    sc = scenario
    rows = []
    down = sc.replace(elbow="down")
    try:
        r_down = simulate(down, "abrupt")
        down_min = float(r_down.column("pr").min())
        down_txt = f"with the elbow down the clearance never drops below {down_min:.2f} m"
    except ValueError as e:
        down_txt = f"the elbow-down start fails: {e}"
    rows.append({"parameter": "elbow branch", "choice": sc.elbow,
                 "reason": f"{down_txt}, so only 'up' can reach the 0.8 m limit"})
    rows.append({"parameter": "trajectory rate (Eq. 12 typo)",
                 "choice": f"{sc.trajectory.rate:.6f} rad/s (pi/2 on every term)",
                 "reason": _rate_reason(sc)})
    rows.append({"parameter": "time step dt", "choice": f"{sc.dt} s",
                 "reason": "the paper's times have three decimals, and its acceleration "
                           "peak has the size of a velocity jump over about 1 ms: the peak "
                           "was used to choose dt, so it cannot also confirm it"})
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
                           "differentiated. Central differences were chosen because they "
                           "come closest to its peak (a backward difference doubles it), so "
                           "the peak's agreement is a consistency check, not evidence (see "
                           "the scorecard and studies.falsification)"})
    try:
        kink = output_kink(sc)
        kink_txt = (f"the carriage velocity steps by {kink['exit']['jump']['A']:.3f} m/s in one "
                    f"sample at t = {kink['exit']['time']:.3f} s, against "
                    f"{kink['matched']['jump']['A']:.1e} m/s with 'matched'")
    except ValueError as e:
        kink_txt = f"the comparison could not be run: {e}"
    rows.append({"parameter": "output-transition end", "choice": sc.output_end,
                 "reason": "'matched' ends the quartic on the rate and acceleration model 1 "
                           "has when it takes over (Sec. 5 read literally: its values at "
                           "the end of the output transition), so nothing jumps; with "
                           "'exit' (model 1's values at the exit instant, the other "
                           "reading) "
                           + kink_txt})
    return rows


def _rate_reason(sc: Scenario) -> str:
    """Why rate pi/2: where the clearance can be held at all under rate pi (no fit needed)."""
    rep = reported()["event_times_s"]
    hold = (rep["avoid_collision"], rep["output_transition"])
    fast = sc.replace(trajectory={"rate": math.pi})
    try:
        windows = hold_window(fast)
        t = np.linspace(*hold, 147)
        closest = float(np.min(closest_clearance(fast, t)))
        band = compatible_rates(sc)
    except ValueError as e:
        return f"pi/2 is printed in the x term and the tool angle; the test of rate pi failed: {e}"
    inside = any(a <= hold[0] and hold[1] <= b for a, b in windows)
    shown = ", ".join(f"[{a:.3f}, {b:.3f}] s" for a, b in windows) or "never"
    rates = ", ".join(f"[{a / math.pi:.3f} pi, {b / math.pi:.3f} pi]" for a, b in band)
    return ("pi/2 is printed in the x term and the tool angle; the text's 'semi-circle' "
            f"would be rate pi, but with pi the elbow can be held at the limit only in "
            f"{shown}, for any q_A0, v_A or elbow branch (closest clearance "
            f"{closest:.3f} m during the paper's hold {hold[0]:.3f}-{hold[1]:.3f} s"
            + (")" if not inside else "; the hold fits)")
            + f"; the reported times are possible only for rates in {rates} rad/s"
            + _refit_text() + " (studies.rate_reading)")


def _refit_text() -> str:
    """The stored full refit of both readings, as a clause of the scorecard."""
    try:
        stored = stored_comparison()["readings"]
        pi, half = stored["pi"], stored["pi/2"]
    except (ValueError, KeyError) as e:
        return f"; the stored refit could not be read ({e})"
    worst = max(abs(v) for v in half["residuals_s"].values())
    return ("; refitted the same way over the full grid, pi's best run (q_A0 = "
            f"{pi['q_A0_m']:.4f} m, v_A = {pi['v_A_m_s']:.4f} m/s) misses the detection "
            f"and exit crossings by {pi['residuals_s']['detection'] * 1e3:+.1f} ms and "
            f"{pi['residuals_s']['exit'] * 1e3:+.1f} ms, while pi/2's residuals are below "
            f"{max(worst, 1e-15):.0e} s")


def continuity_table(abrupt: Result, smooth: Result) -> list[dict]:
    """At every switching instant: the largest one-step velocity jump, per method and joint.

    Each row has ``method``, ``time``, ``condition`` (entered), ``jumps`` (dict joint ->
    |qd[k] - qd[k-1]|), and the run's peak |qdd| per joint in ``peaks``.

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> rows = continuity_table(simulate(method="abrupt"), simulate(method="smooth"))
    >>> rows[0]["method"], rows[0]["condition"]
    ('abrupt', 'avoid_collision')
    """
    rows = []
    for res in (abrupt, smooth):
        peaks = {j: float(np.abs(res.qdd[:, i]).max()) for i, j in enumerate(JOINTS)}
        for t, c in res.events()[1:]:
            k = int(round(t / res.scenario.dt))
            jumps = {j: float(abs(res.qd[k, i] - res.qd[k - 1, i])) for i, j in enumerate(JOINTS)}
            rows.append({"method": res.method, "time": t, "condition": c, "jumps": jumps,
                         "peaks": peaks})
    return rows


def scorecard_markdown(score: list[dict], choices: list[dict], continuity: list[dict],
                       dts: list[dict], fit: FitResult | None = None,
                       hypotheses: list[dict] | None = None) -> str:
    """The scorecard as a Markdown document.

    ``hypotheses`` (rows of :func:`p3rlib.studies.falsification.peak_hypotheses`), if
    given, adds the falsification table of the abrupt peak.

    Examples
    --------
    >>> scorecard_markdown([], [], [], []).splitlines()[0]
    '# Scorecard: P3R smooth switching, paper against reproduction'
    """
    fmt = short_number
    joints = ("A", "B", "C", "D", "pr")
    out = ["# Scorecard: P3R smooth switching, paper against reproduction", "",
           "## Reported numbers", "",
           # the paper's numbers as printed (4 significant digits would turn 422.95 into 422.9)
           markdown_table(score, [("quantity", "quantity", ""), ("reported", "reported", ".10g"),
                                  ("reproduced", "reproduced", fmt),
                                  ("difference", "difference", fmt), ("unit", "unit", ""),
                                  ("why", "why", "")]),
           "", "## What the paper leaves out, and what we chose", "",
           markdown_table(choices, [("parameter", "parameter", ""), ("choice", "choice", ""),
                                    ("reason", "reason", "")])]
    if fit is not None:
        out += ["", f"Fit: {fit.evaluations} simulations; residuals (s): "
                + ", ".join(f"{k} {v:+.3e}" for k, v in fit.residuals.items()), ""]
    if hypotheses:
        rep = reported()["abrupt_peak_pr_acceleration"]
        out += ["", "## The abrupt peak, one hypothesis at a time", "",
                f"Each row changes one unknown of the run (studies.falsification) and "
                f"predicts the peak |qdd_pr| and its time; the paper reports "
                f"{rep['value_m_s2']:.10g} m/s^2 at {rep['time_s']:g} s. A size matches "
                f"within {PEAK_RTOL:.0%}, a time within half a millisecond.", "",
                markdown_table(hypotheses, [
                    ("hypothesis", "hypothesis", ""), ("detection", "switch (s)", ".4f"),
                    ("peak", "peak (m/s^2)", ".1f"), ("peak_time", "at (s)", ".4f"),
                    ("peak_vs_paper", "against the paper", "+.1%"),
                    ("held", "held q_pr (m)", ".4f"), ("closest", "closest q_pr (m)", ".3f"),
                    ("peak_matches", "size matches", ""), ("time_matches", "time matches", ""),
                    ("matches", "both", "")])]
    out += ["", "## Continuity at the switching instants", "",
            "Largest one-step change of a joint velocity |qd[k] - qd[k-1]| at the sample "
            "where the condition changes (m/s or rad/s).", "",
            markdown_table([{"method": r["method"], "time": r["time"], "condition": r["condition"],
                             **r["jumps"]} for r in continuity],
                           [("method", "method", ""), ("time", "t (s)", ".3f"),
                            ("condition", "enters", ""), *[(j, j, fmt) for j in joints]])]
    peaks = [{"method": m, **next(x for x in continuity if x["method"] == m)["peaks"]}
             for m in ("abrupt", "smooth") if any(x["method"] == m for x in continuity)]
    out += ["", "Peak |qdd| over the run (m/s^2 or rad/s^2):", "",
            markdown_table(peaks, [("method", "method", ""), *[(j, j, fmt) for j in joints]])]
    out += ["", "## Peak accelerations against the time step (not in the paper)", "",
            markdown_table([{**r, "abrupt_x_dt": r["abrupt_peak_pr"] * r["dt"]} for r in dts],
                           [("dt", "dt (s)", "g"), ("abrupt_peak_pr", "abrupt peak pr", fmt),
                            ("abrupt_peak_prismatic", "abrupt peak, prismatic (m/s^2)", fmt),
                            ("abrupt_peak_revolute", "abrupt peak, revolute (rad/s^2)", fmt),
                            ("abrupt_x_dt", "abrupt peak pr x dt", fmt),
                            ("smooth_peak_pr", "smooth peak pr", fmt),
                            ("smooth_peak_prismatic", "smooth peak, prismatic (m/s^2)", fmt),
                            ("smooth_peak_revolute", "smooth peak, revolute (rad/s^2)", fmt),
                            *[(f"smooth_max_step_{j}",
                               f"smooth max one-step change of qd_{j} ({STEP_UNITS[j]})", fmt)
                              for j in STEP_UNITS]])]
    return "\n".join(out) + "\n"
