"""Figures of the studies: the baseline comparison, conditioning and the unit study.

The studies (:mod:`p3rlib.studies`) compute; these functions only draw what they
return.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ..p3r import switching as sw
from ..p3r.scenario import load_scenario
from ..p3r.simulation import Result
from ..studies.baselines import ANTICIPATE_KEY, MK_KEY, motion_series
from ..studies.conditioning import model_conditions
from ..studies.rate_reading import RATE_READINGS, closest_clearance, hold_window
from ..studies.redundancy import ROBOT_JOINTS, UnitStudy
from ..studies.reference import reported
from .plots import CONDITION_COLORS, METHOD_STYLE, shade_conditions

__all__ = ["ANTICIPATE_STYLE", "MK_STYLE", "UNIT_STYLE", "comparison_figure", "conditioning_figure",
           "rate_reading_figure", "self_motion_figure", "tradeoff_figure", "unit_figure"]

#: Line style of the Maciejewski-Klein run, next to :data:`p3rlib.viz.plots.METHOD_STYLE`.
MK_STYLE = {"color": "#2e7d32", "ls": "-.", "lw": 1.5, "label": "Maciejewski-Klein"}
#: The smooth run with the anticipating trigger, when the comparison has one.
ANTICIPATE_STYLE = {"color": "#17becf", "ls": "-", "lw": 1.3,
                    "label": 'smooth switching, trigger "anticipate"'}
_STYLES = {**METHOD_STYLE, MK_KEY: MK_STYLE, ANTICIPATE_KEY: ANTICIPATE_STYLE}
#: Line styles of the unit study: one colour per method, one dash per unit.
UNIT_STYLE = {
    ("pseudoinverse", 0): {"color": "#8e44ad", "ls": "-", "lw": 1.6},
    ("pseudoinverse", 1): {"color": "#d35400", "ls": "--", "lw": 1.6},
    ("davies", 0): {"color": "#1f4e79", "ls": "-", "lw": 2.6, "alpha": 0.5},
    ("davies", 1): {"color": "#1f4e79", "ls": ":", "lw": 1.4},
}



def comparison_figure(runs: dict) -> Figure:
    """Clearance against time for the three methods (top), joint velocities A-D (below).

    The background shades the conditions of the smooth run; the dotted lines are
    the clearance limit and the MK activation distance. Abrupt-run velocity jumps
    stay on scale (they are a few times the others).

    Parameters
    ----------
    runs : dict
        Output of :func:`comparison_runs`.

    Returns
    -------
    Figure
        Five axes: clearance, then q_dot of A, B, C, D.

    Examples
    --------
    >>> from p3rlib.studies.baselines import comparison_runs
    >>> fig = comparison_figure(comparison_runs())
    >>> fig.axes[0].get_ylabel(), fig.axes[1].get_ylabel()
    ('clearance (m)', '$\\\\dot q_{A}$ (m/s)')
    """
    fig = Figure(figsize=(9, 9), layout="constrained")
    grid = fig.add_gridspec(3, 2, height_ratios=[1.2, 1, 1])
    ax0 = fig.add_subplot(grid[0, :])
    axes = [fig.add_subplot(grid[1 + i // 2, i % 2]) for i in range(4)]
    smooth = next((r for r in runs.values() if isinstance(r, Result) and r.method == "smooth"),
                  None)
    sc = next(iter(runs.values())).scenario
    mk = runs.get(MK_KEY)
    for ax in [ax0, *axes]:
        if smooth is not None:
            shade_conditions(ax, smooth)
        ax.grid(alpha=0.3)
        ax.set_xlabel("t (s)")
    for name, r in runs.items():
        s = motion_series(r)
        ax0.plot(s["t"], s["clearance"], **_STYLES[name])
        for ax, j in zip(axes, ROBOT_JOINTS, strict=True):
            ax.plot(s["t"], s["qd"][:, ROBOT_JOINTS.index(j)], **_STYLES[name])
    ax0.axhline(sc.clearance_limit, color="k", lw=0.8, ls=":",
                label=f"clearance limit {sc.clearance_limit:g} m")
    if mk is not None:
        ax0.axhline(mk.params["activation"], color=MK_STYLE["color"], lw=0.8, ls=":",
                    label=f"MK activation {mk.params['activation']:g} m")
    ax0.set_ylabel("clearance (m)")
    ax0.set_title("Elbow clearance from the obstacle's surface", fontsize=10)
    handles, _ = ax0.get_legend_handles_labels()
    if smooth is not None:
        handles += [Patch(color=CONDITION_COLORS[c], label=f"smooth run: {c.replace('_', ' ')}")
                    for c in sw.CONDITIONS[1:]]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    for ax, j in zip(axes, ROBOT_JOINTS, strict=True):
        unit = "m/s" if j == "A" else "rad/s"
        ax.set_ylabel(f"$\\dot q_{{{j}}}$ ({unit})")
    t_end = float(next(iter(runs.values())).t[-1])
    for ax in [ax0, *axes]:
        ax.set_xlim(0.0, t_end)
    fig.suptitle("Maciejewski-Klein against abrupt and smooth switching (shading: smooth run)")
    return fig


def conditioning_figure(result: Result, models: dict | None = None) -> Figure:
    """Condition numbers of both models along a run, and the two model-2 factors.

    Parameters
    ----------
    result : Result
    models : dict, optional
        Output of :func:`model_conditions` (computed when omitted).

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> fig = conditioning_figure(simulate(method="smooth"))
    >>> fig.axes[0].get_xlabel() or fig.axes[-1].get_xlabel()
    't (s)'
    """
    m = models or model_conditions(result)
    fig = Figure(figsize=(9, 5.5), layout="constrained")
    ax, bx = fig.subplots(2, 1, sharex=True, height_ratios=[3, 2])
    shade_conditions(ax, result, legend=False)
    ax.semilogy(m["t"], m["cond1"], color="#1f4e79", lw=1.6, label="model 1: cond($N_{s1}$)")
    ax.semilogy(m["t"], m["cond2"], color="#c0392b", lw=1.6, label="model 2: cond($N_{s2}$)")
    i = int(np.argmax(m["cond2"]))
    ax.annotate(f"cond($N_{{s2}}$) = {m['cond2'][i]:.3g} at t = {m['t'][i]:.3f} s\n"
                f"(O, elbow, wrist collinear)", xy=(m["t"][i], m["cond2"][i]),
                xytext=(m["t"][i] + 0.12, m["cond2"][i] / 4), fontsize=8,
                arrowprops={"arrowstyle": "->", "lw": 0.8})
    ax.set_ylabel("condition number")
    ax.grid(alpha=0.3, which="both")
    handles = ax.get_legend_handles_labels()[0] + [
        Patch(color=CONDITION_COLORS[k], label=k.replace("_", " ") + " (model 2)")
        for k in sw.CONDITIONS[1:]]
    ax.legend(handles=handles, fontsize=8, loc="upper right")
    ax.set_title(f"{result.method} run: unshaded = monitoring (model 1 in use)", fontsize=9)
    shade_conditions(bx, result)
    bx.plot(m["t"], m["ocd_sin"], color="#8e44ad", lw=1.4,
            label="sin angle(C$\\to$D, C$\\to$O)")
    bx.plot(m["t"], m["bc_cos"], color="#16a085", lw=1.4, label="cos angle(B-C, x axis)")
    bx.axhline(0, color="k", lw=0.8)
    bx.set_ylabel("factor of det $N_{s2}$")
    bx.set_xlabel("t (s)")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8, loc="lower right")
    bx.set_xlim(m["t"][0], m["t"][-1])
    return fig


def self_motion_figure(scan: dict, mark: float | None = None) -> Figure:
    """``det N_s1`` and ``det N_s2`` along a self-motion scan (:func:`self_motion_scan`).

    The zeros of ``det N_s2`` are labelled with their geometric cause; ``mark``
    (a carriage position in m) draws a vertical line.

    Examples
    --------
    >>> from p3rlib.p3r import P3R
    >>> from p3rlib.studies.conditioning import self_motion_scan
    >>> fig = self_motion_figure(self_motion_scan(P3R(), [4.5, 0.9, np.pi / 3],
    ...                                           np.linspace(1.0, 3.0, 21)), mark=2.44)
    >>> len(fig.axes) >= 1
    True
    """
    a = scan["q_A"]
    fig = Figure(figsize=(7.5, 3.6), layout="constrained")
    ax = fig.subplots()
    ax.plot(a, scan["det1"], color="#1f4e79", lw=1.8, label="det $N_{s1}$ (model 1)")
    ax.plot(a, scan["det2"], color="#c0392b", lw=1.8, label="det $N_{s2}$ (model 2)")
    ax.plot(a, scan["det2_closed"], "o", ms=3, mfc="none", color="#c0392b", markevery=8,
            label="$(x_B - x_C)\\,(D-C)\\times(O-C)$")
    ax.axhline(0, color="k", lw=0.8)
    q = scan["q"]
    ok = np.isfinite(scan["det2"])
    d2 = scan["det2"]
    for i in np.flatnonzero(ok[:-1] & ok[1:] & (np.sign(d2[:-1]) != np.sign(d2[1:]))):
        z = a[i] - d2[i] * (a[i + 1] - a[i]) / (d2[i + 1] - d2[i])
        vertical = abs(math.cos(q[i, 1])) < 0.1
        ax.axvline(z, color="#7f8c8d", ls="--", lw=0.8)
        ax.annotate("B-C vertical" if vertical else "O, C, D collinear", xy=(z, 0),
                    xytext=(4, 10), textcoords="offset points", fontsize=8, rotation=90)
    if mark is not None:
        ax.axvline(mark, color="k", lw=1.2)
    ax.set_xlabel("carriage position $q_A$ (m), tool held on its pose")
    ax.set_ylabel("determinant (m$^3$)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return fig


def unit_figure(study: UnitStudy) -> Figure:
    """Joint positions A-D of both methods, computed in each unit and shown in SI.

    The two Davies curves lie on top of each other; the two pseudoinverse curves
    do not.

    Parameters
    ----------
    study : UnitStudy

    Returns
    -------
    Figure
        Four axes, one per joint, each with four curves (method x unit).

    Examples
    --------
    >>> from p3rlib.studies.redundancy import unit_study
    >>> fig = unit_figure(unit_study())
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['$q_A$ (m)', '$q_B$ (rad)', '$q_C$ (rad)', '$q_D$ (rad)']
    >>> len(fig.axes[0].lines)
    4
    """
    fig = Figure(figsize=(9, 6), layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    for i, (ax, j) in enumerate(zip(axes, ROBOT_JOINTS, strict=True)):
        for m, pair in study.runs.items():
            for u, run in enumerate(pair):
                ax.plot(run.t, run.q[:, i], **UNIT_STYLE[(m, u)],
                        label=f"{m}, computed in {study.units[u]}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"$q_{j}$ ({'m' if j == 'A' else 'rad'})")
        ax.set_xlim(run.t[0], run.t[-1])
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle("Same task, two length units (all curves converted to SI)")
    return fig


def rate_reading_figure(scenario=None, samples: int = 401) -> Figure:
    """The closest clearance any configuration can reach, against t, for both rates.

    For each reading of Eq. (12) (:data:`p3rlib.studies.rate_reading.RATE_READINGS`)
    the curve is :func:`~p3rlib.studies.rate_reading.closest_clearance` at each
    instant: no ``q_A0``, ``v_A`` or elbow branch can bring the elbow nearer. Where
    it lies above the clearance limit the limit cannot be held; the shaded band is
    the paper's avoid-collision interval, which a reading must be able to hold.

    Examples
    --------
    >>> fig = rate_reading_figure(samples=41)
    >>> [line.get_label() for line in fig.axes[0].lines][:2]
    ['rate pi/2', 'rate pi']
    """
    sc = load_scenario(scenario)
    rep = reported()["event_times_s"]
    t = np.linspace(0.0, sc.duration, samples)
    fig = Figure(figsize=(8, 3.4), layout="constrained")
    ax = fig.subplots()
    ax.axvspan(rep["avoid_collision"], rep["output_transition"],
               color=CONDITION_COLORS[sw.AVOID_COLLISION], lw=0, zorder=0,
               label="paper's avoid collision")
    styles = {"pi/2": METHOD_STYLE["smooth"], "pi": METHOD_STYLE["abrupt"]}
    for name, rate in RATE_READINGS.items():
        trial = sc.replace(trajectory={"rate": rate})
        style = {k: v for k, v in styles.get(name, {}).items() if k != "label"}
        ax.plot(t, closest_clearance(trial, t), label=f"rate {name}", **style)
        for a, b in hold_window(trial):
            ax.axvspan(a, b, ymin=0.0, ymax=0.04, color=style.get("color", "k"), alpha=0.6,
                       lw=0)
    ax.axhline(sc.clearance_limit, color="k", lw=0.8, ls=":",
               label=f"clearance limit {sc.clearance_limit:g} m")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("closest possible clearance (m)")
    ax.set_xlim(0.0, sc.duration)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title("Which rate can hold the limit when the paper does? (bars: hold windows)",
                 fontsize=9)
    return fig


def tradeoff_figure(grid, clearance_limit: float, mark: float | None = None,
                    speed_index: int = 0) -> Figure:
    """Intrusion and peak carriage acceleration against ``t_in``: the trade-off of Sec. 5.

    ``grid`` is a :class:`p3rlib.studies.sensitivity.SweepResult` (its ``t_in``
    axis, one speed factor); the intrusion is how far the clearance goes inside
    ``clearance_limit`` (mm), the acceleration the largest ``|qdd_A|`` of the run.
    ``mark`` draws a vertical line at one ``t_in`` (the paper's, say).

    Examples
    --------
    >>> from p3rlib.studies.sensitivity import sweep
    >>> g = sweep(t_in=[0.2, 0.4], speed=[1.0], workers=1, progress=False)
    >>> fig = tradeoff_figure(g, 0.8, mark=0.333)
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['intrusion below the limit (mm)', 'peak carriage acceleration (m/s$^2$)']
    """
    t_in = np.asarray(grid.t_in, dtype=float)
    dip = (clearance_limit - np.asarray(grid.min_clearance)[:, speed_index]) * 1e3
    acc = np.asarray(grid.peaks)[:, speed_index, 0]
    fig = Figure(figsize=(8, 3.2), layout="constrained")
    ax = fig.subplots()
    bx = ax.twinx()
    ax.plot(t_in, dip, "o-", color=METHOD_STYLE["abrupt"]["color"], label="intrusion")
    bx.plot(t_in, acc, "s-", color=METHOD_STYLE["smooth"]["color"], label="peak |qdd_A|")
    if mark is not None:
        ax.axvline(mark, color="k", lw=0.8, ls=":", label=f"t_in = {mark:g} s")
    ax.set_xlabel("input-transition time t_in (s)")
    ax.set_ylabel("intrusion below the limit (mm)", color=METHOD_STYLE["abrupt"]["color"])
    bx.set_ylabel("peak carriage acceleration (m/s$^2$)", color=METHOD_STYLE["smooth"]["color"])
    bx.set_yscale("log")
    ax.grid(alpha=0.3)
    handles = ax.get_legend_handles_labels()[0] + bx.get_legend_handles_labels()[0]
    ax.legend(handles=handles, fontsize=8, loc="upper center")
    ax.set_title("A longer input transition: gentler for the carriage, deeper into the limit",
                 fontsize=9)
    return fig

