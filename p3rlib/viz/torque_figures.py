"""Figures of the torques of arm runs and of their growth at the switches (notebook 12).

* :func:`torque_figure`: one joint's torque and torque rate against time, the abrupt
  and the smooth run on the same axes, each run's published limits drawn;
* :func:`switch_growth_figure`: the peak torque rate at a switch against ``dt``, on
  log-log axes, one line per method (rows of
  :func:`~p3rlib.studies.switch_torques.switch_torque_study`), with the limit.

Functions return a :class:`matplotlib.figure.Figure` and never call ``plt.show``.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from ..arms.dynamics import RunDynamics
from .plots import METHOD_STYLE

__all__ = ["torque_figure", "switch_growth_figure"]


def torque_figure(runs: dict, joint: str, limits=None) -> Figure:
    """Torque and torque rate of ``joint`` in each run (``method -> RunDynamics``).

    The torque rate of an abrupt run can be orders of magnitude above the smooth
    one's, so the rate panel has a logarithmic axis (its magnitude).

    Examples
    --------
    >>> from p3rlib.arms.dynamics import p3r_dynamics, run_dynamics
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.arms.loop import simulate_arm
    >>> from p3rlib.p3r import Scenario
    >>> sc = p3r_scenario(Scenario(dt=0.01))
    >>> runs = {m: run_dynamics(simulate_arm(sc, m), p3r_dynamics()) for m in ("abrupt", "smooth")}
    >>> fig = torque_figure(runs, "B")
    >>> len(fig.axes), fig.get_suptitle()
    (2, 'B: torque (top) and the magnitude of its rate (bottom, log scale), dt = 10 ms')
    """
    if not runs:
        raise ValueError("runs is empty: give method -> RunDynamics")
    for m, rd in runs.items():
        if not isinstance(rd, RunDynamics):
            raise ValueError(f"runs[{m!r}] must be a RunDynamics, got {type(rd).__name__}")
        if joint not in rd.joints:
            raise ValueError(f"unknown joint {joint!r}; joints are {list(rd.joints)}")
    fig = Figure(figsize=(9, 5.5), layout="constrained")
    ax_tau, ax_rate = fig.subplots(2, 1, sharex=True)
    for m, rd in runs.items():
        i = rd.joints.index(joint)
        style = METHOD_STYLE.get(m, {"label": m})
        ax_tau.plot(rd.t, rd.tau[:, i], **style)
        ax_rate.semilogy(rd.t, np.maximum(np.abs(rd.tau_rate[:, i]), 1e-6), **style)
    if limits is not None:
        i = limits.joints.index(joint)
        for ax, b, name in ((ax_tau, limits.torque[i], "torque"),
                            (ax_rate, limits.torque_rate[i], "torque-rate")):
            if math.isfinite(b):
                ax.axhline(b, color="0.3", lw=0.9, ls=":", label=f"published {name} limit")
                if ax is ax_tau:
                    ax.axhline(-b, color="0.3", lw=0.9, ls=":")
    unit = "N m" if next(iter(runs.values())).kinds[:1] != ("P",) else "N"
    ax_tau.set_ylabel(f"torque of {joint} ({unit})")
    ax_rate.set_ylabel(f"|torque rate| of {joint} ({unit}/s)")
    ax_rate.set_xlabel("t (s)")
    rd = next(iter(runs.values()))
    step = f", dt = {1e3 * (rd.t[1] - rd.t[0]):.3g} ms" if len(rd.t) > 1 else ""
    fig.suptitle(f"{joint}: torque (top) and the magnitude of its rate (bottom, log scale){step}",
                 fontsize=10)
    ax_tau.legend(loc="best", fontsize=8)
    ax_rate.legend(loc="best", fontsize=8)
    return fig


def switch_growth_figure(rows: list[dict], arm: str, switch: int = 0, limit=None) -> Figure:
    """Peak torque rate at one switch against ``dt`` (log-log), one line per method.

    Parameters
    ----------
    rows : list of dict
        :func:`~p3rlib.studies.switch_torques.switch_torque_study` rows.
    arm : str
    switch : int
        Which change of condition of each run (0: the first).
    limit : float, optional
        A torque-rate limit to draw (N m/s).

    Examples
    --------
    >>> rows = [{"arm": "p3r", "method": "abrupt", "trigger": "limit", "switch": 0,
    ...          "dts": (0.002, 0.001), "torque_rate": (1.0, 4.0)}]
    >>> ax = switch_growth_figure(rows, "p3r").axes[0]
    >>> len(ax.lines), ax.get_title()
    (1, 'p3r: switch 0 of each run (0 is the first)')
    """
    mine = [r for r in rows if r["arm"] == arm and r["switch"] == switch]
    if not mine:
        raise ValueError(f"no rows for arm {arm!r} and switch {switch}")
    fig = Figure(figsize=(6, 4.2), layout="constrained")
    ax = fig.subplots()
    for r in mine:
        style = dict(METHOD_STYLE.get(r["method"], {"label": r["method"]}))
        style["label"] = f"{style.get('label', r['method'])}, trigger {r['trigger']}"
        style["marker"] = "s" if r["trigger"] == "limit" else "o"  # the time steps run
        ax.loglog(r["dts"], r["torque_rate"], **style)
    if limit is not None:
        ax.axhline(limit, color="0.3", lw=0.9, ls=":", label="published torque-rate limit")
    ax.set_xlabel("dt (s)")
    unit = "N m/s" if arm != "p3r" else "N m/s or N/s"
    ax.set_ylabel(f"largest |torque rate| of any joint\nat the switch ({unit})")
    entered = dict.fromkeys(f"{r['method']} into {r['condition'].replace('_', ' ')}"
                            for r in mine if "condition" in r)
    into = "\n" + ", ".join(entered) if entered else ""
    ax.set_title(f"{arm}: switch {switch} of each run (0 is the first){into}", fontsize=10)
    ax.legend(fontsize=8)
    return fig
