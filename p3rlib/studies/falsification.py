"""Which reading of the paper's run gives its abrupt peak? A falsification table.

Sec. 7 reports one number for the abrupt run: ``|qdd_pr|`` peaks at 422.95 m/s^2
at t = 0.279 s. It does not say how the accelerations were computed, at which time
step, or when the abrupt switch fires. :func:`peak_hypotheses` changes one of those
unknowns at a time, on the same scenario, predicts the peak and its time, and says
whether each prediction matches the paper's. A hypothesis that matches neither
number is falsified; one that matches both would be evidence; one that matches the
time only fixes the time.

The hypotheses are

* the baseline of the collection: central differences of the Davies velocities,
  ``dt`` = 1 ms, the switch at the first sample inside the limit, the clearance
  ``q_pr`` measured from the obstacle's surface;
* the abrupt trigger delayed by ``k`` steps (emulated without touching the
  engine: the clearance limit is lowered to the midpoint of the model-1 clearances
  at the steps ``k - 1`` and ``k`` after detection, so the run is model 1 until
  then and switches ``k`` steps later; it then holds a clearance about
  ``k`` x 0.9 mm further inside 0.8 m, a second prediction);
* the differencing scheme: one-step backward differences of the velocities, and
  central differences of the positions taken twice (``numpy.gradient``);
* the time step;
* the clearance measured from the obstacle's centre instead of its surface, with
  the limit at 0.8 m from the centre, or at 1.6 m (radius plus limit, the same
  circle as the baseline).
"""

from __future__ import annotations

import math

import numpy as np

from ..p3r.scenario import load_scenario
from ..p3r.simulation import Result, simulate
from .events import peak
from .reference import reported

__all__ = ["position_difference_peak", "peak_sensitivity", "delayed_trigger_scenario",
           "peak_hypotheses"]

#: Relative tolerance within which a predicted peak "matches" the paper's 422.95 m/s^2.
PEAK_RTOL = 0.01


def position_difference_peak(result: Result, joint: str = "pr") -> tuple[float, float]:
    """Peak ``|qdd|`` of one joint from its positions differenced twice, and its time.

    Central differences (``numpy.gradient``) of the positions, then of those
    rates: the scheme a reader who only kept the positions would use.

    Parameters
    ----------
    result : Result
    joint : str

    Returns
    -------
    (float, float)
        The peak (m/s^2 or rad/s^2) and its time (s).

    Examples
    --------
    >>> value, t = position_difference_peak(simulate(method="abrupt"))
    >>> 200 < value < 600, 0.27 < t < 0.28
    (True, True)
    """
    dt = result.scenario.dt
    a = np.abs(np.gradient(np.gradient(result.column(joint), dt), dt))
    i = int(np.argmax(a))
    return float(a[i]), float(result.t[i])


def peak_sensitivity(scenario=None, h: float = 5e-4) -> float:
    """How the abrupt peak ``|qdd_pr|`` moves with the carriage's start, m/s^2 per mm.

    A central difference over ``q_A0 +- h``: the fit pins ``q_A0`` to the paper's
    event times, and this says how much a small error in it could move the peak.

    Parameters
    ----------
    scenario : Scenario, dict, path or None
    h : float
        Half-step of ``q_A0``, m.

    Returns
    -------
    float
        m/s^2 per mm of ``q_A0``.

    Examples
    --------
    >>> abs(peak_sensitivity()) < 1.0     # well under 1 m/s^2 per mm
    True
    """
    if not h > 0:
        raise ValueError(f"h must be > 0 m, got {h}")
    sc = load_scenario(scenario)
    up, down = (peak(simulate(sc.replace(q_A0=sc.q_A0 + s * h), "abrupt"), "pr")[0]
                for s in (1, -1))
    return float((up - down) / (2 * h) * 1e-3)


def delayed_trigger_scenario(scenario=None, delay: int = 1):
    """A scenario whose abrupt switch fires ``delay`` steps after the limit crossing.

    The engine switches at the first sample where ``q_pr`` is at or inside the
    limit. Until then the abrupt run is model 1, which does not depend on the limit;
    so lowering the limit to the midpoint of model 1's clearances at the samples
    ``delay - 1`` and ``delay`` after the original detection moves the switch by
    exactly ``delay`` steps and changes nothing before it.

    Parameters
    ----------
    scenario : Scenario, dict, path or None
    delay : int
        Steps (>= 0) after the original detection sample.

    Returns
    -------
    Scenario
        The same scenario with a lower ``clearance_limit``.

    Examples
    --------
    >>> sc = delayed_trigger_scenario(None, 3)
    >>> r, r0 = simulate(sc, "abrupt"), simulate(None, "abrupt")
    >>> round(r.events()[1][0] - r0.events()[1][0], 6)
    0.003
    """
    sc = load_scenario(scenario)
    if not isinstance(delay, (int, np.integer)) or isinstance(delay, bool) or delay < 0:
        raise ValueError(f"delay must be a whole number of steps >= 0, got {delay!r}")
    base = simulate(sc, "abrupt")
    inside = np.flatnonzero(base.condition != "monitoring")
    if inside.size == 0:
        raise ValueError("the abrupt run never reaches the clearance limit, so there is "
                         "no trigger to delay")
    if delay == 0:
        return sc
    k = int(inside[0])
    # model 1 alone: a limit the elbow never reaches (the closest approach is far above it)
    free = simulate(sc.replace(clearance_limit=1e-9), "abrupt").column("pr")
    if k + delay >= len(free):
        raise ValueError(f"a delay of {delay} steps goes past the end of the run")
    if not free[k + delay] < free[k + delay - 1]:
        raise ValueError(f"the elbow no longer approaches {delay} steps after detection, "
                         "so the delayed trigger would never fire")
    return sc.replace(clearance_limit=float(0.5 * (free[k + delay - 1] + free[k + delay])))


def peak_hypotheses(scenario=None, delays=(1, 2, 3, 4, 5), dts=(0.0005, 0.002),
                    rtol: float = PEAK_RTOL) -> list[dict]:
    """One row per hypothesis about the paper's abrupt peak: prediction and verdict.

    Every row changes one thing of ``scenario`` (the baseline, first row) and runs
    the abrupt method.

    Parameters
    ----------
    scenario : Scenario, dict, path or None
        The baseline; notebook 08 passes the fitted scenario.
    delays : sequence of int
        Trigger delays in steps.
    dts : sequence of float
        Other time steps, s.
    rtol : float
        Relative tolerance for the peak to match 422.95 m/s^2.

    Returns
    -------
    list of dict
        ``hypothesis``, ``change`` (what differs from the baseline), ``detection``
        (s, or NaN), ``peak`` (m/s^2, or NaN), ``peak_time`` (s, or NaN),
        ``peak_vs_paper`` (relative difference), ``held`` (the median held
        clearance, m), ``closest`` (the smallest ``q_pr`` of the run, m; without a
        detection, how far the elbow stays), ``peak_matches`` (within ``rtol``),
        ``time_matches`` (the peak time rounds to the paper's 0.279 s on a 1 ms reading, i.e. within
        half a millisecond) and ``matches`` (both).

    Examples
    --------
    >>> rows = peak_hypotheses(delays=(3,), dts=())
    >>> [r["hypothesis"] for r in rows][:2]
    ['baseline', 'trigger delayed 3 steps']
    >>> any(r["matches"] for r in rows)
    False
    """
    if not rtol > 0:
        raise ValueError(f"rtol must be > 0, got {rtol}")
    sc = load_scenario(scenario)
    rep = reported()["abrupt_peak_pr_acceleration"]
    rows = []

    def add(name, change, run, scheme="velocities"):
        closest = float(run.column("pr").min())
        if not (run.condition != "monitoring").any():
            rows.append(_verdict(name, change, math.nan, math.nan, math.nan, math.nan,
                                 closest, rep, rtol))
            return
        value, t = (peak(run, "pr") if scheme == "velocities"
                    else position_difference_peak(run, "pr"))
        held = run.column("pr")[run.condition == "avoid_collision"]
        rows.append(_verdict(name, change, float(run.events()[1][0]), value, t,
                             float(np.median(held)) if held.size else math.nan, closest, rep,
                             rtol))

    base = simulate(sc, "abrupt")
    add("baseline", f"{sc.differentiation} differences of the velocities, dt = "
        f"{sc.dt * 1e3:g} ms, switch at the limit, clearance from the surface", base)
    for k in delays:
        add(f"trigger delayed {k} step{'s' if k != 1 else ''}",
            f"the switch {k} x {sc.dt * 1e3:g} ms after the limit crossing",
            simulate(delayed_trigger_scenario(sc, k), "abrupt"))
    other = "backward" if sc.differentiation == "central" else "central"
    add(f"{other} differences", f"{other} differences of the velocities",
        simulate(sc.replace(differentiation=other), "abrupt"))
    add("positions differenced twice", "central differences of the positions, twice",
        base, scheme="positions")
    for dt in dts:
        add(f"dt = {dt * 1e3:g} ms", f"time step {dt * 1e3:g} ms",
            simulate(sc.replace(dt=float(dt)), "abrupt"))
    lim = sc.clearance_limit
    for limit, what in ((lim, f"{lim:g} m from the centre"),
                        (lim + sc.obstacle_radius,
                         f"{lim + sc.obstacle_radius:g} m from the centre (radius + limit)")):
        add(f"clearance from the centre, limit {limit:g} m", f"the limit {what}",
            simulate(sc.replace(obstacle_radius=0.0, clearance_limit=limit), "abrupt"))
    return rows


def _verdict(name, change, detection, value, t, held, closest, rep, rtol) -> dict:
    rel = value / rep["value_m_s2"] - 1 if math.isfinite(value) else math.nan
    peak_ok = bool(math.isfinite(rel) and abs(rel) <= rtol)
    time_ok = bool(math.isfinite(t) and abs(t - rep["time_s"]) < 5e-4)
    return {"hypothesis": name, "change": change, "detection": detection, "peak": value,
            "peak_time": t, "peak_vs_paper": rel, "held": held, "closest": closest,
            "peak_matches": peak_ok,
            "time_matches": time_ok, "matches": peak_ok and time_ok}
