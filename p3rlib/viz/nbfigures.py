"""Small figures and tables used by notebooks 06 to 09 (not widgets, not paper figures).

Every function is pure: it takes measured rows or results and returns a
:class:`matplotlib.figure.Figure` or a string.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from ..p3r.simulation import Result
from .plots import METHOD_STYLE, shade_conditions

__all__ = ["dt_study_figure", "output_end_figure", "convergence_figure"]


def dt_study_figure(rows: Sequence[dict]) -> Figure:
    """Peak |qdd_pr| of both methods against the time step (rows of ``analysis.dt_study``).

    Log-log axes: the abrupt peak follows a line of slope -1 (it is a jump divided
    by the step), the smooth peak is flat (a true acceleration).

    Examples
    --------
    >>> from p3rlib.studies import dt_study
    >>> fig = dt_study_figure(dt_study(None, dts=(0.002, 0.001)))
    >>> fig.axes[0].get_xscale(), fig.axes[0].get_yscale()
    ('log', 'log')
    """
    dt = np.array([r["dt"] for r in rows])
    ab = np.array([r["abrupt_peak_pr"] for r in rows])
    sm = np.array([r["smooth_peak_pr"] for r in rows])
    fig = Figure(figsize=(6.5, 4), layout="constrained")
    ax = fig.subplots()
    ax.loglog(dt * 1e3, ab, "o", **{k: v for k, v in METHOD_STYLE["abrupt"].items()})
    ax.loglog(dt * 1e3, sm, "s", **{k: v for k, v in METHOD_STYLE["smooth"].items()})
    c = float(np.median(ab * dt))
    g = np.geomspace(dt.min(), dt.max(), 20)
    ax.loglog(g * 1e3, c / g, color="#7f8c8d", lw=0.8, ls=":",
              label=f"{c:.3f} m/s / dt (slope -1)")
    ax.set_xticks(dt * 1e3, labels=[f"{x:g}" for x in dt * 1e3])
    ax.minorticks_off()
    ax.set_xlabel("time step dt (ms)")
    ax.set_ylabel("peak $|\\ddot q_{pr}|$ (m/s$^2$)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return fig


def output_end_figure(runs: dict[str, Result], joint: str = "A",
                      window: tuple[float, float] = (0.72, 0.84)) -> Figure:
    """Velocity of one joint around the output transition for several smooth runs.

    Parameters
    ----------
    runs : dict
        Label -> smooth Result (e.g. ``{"exit": ..., "matched": ...}``).
    joint : str
    window : (float, float)
        Time window in s.

    Examples
    --------
    >>> from p3rlib.p3r.scenario import Scenario
    >>> from p3rlib.p3r.simulation import simulate
    >>> runs = {e: simulate(Scenario(output_end=e), "smooth") for e in ("exit", "matched")}
    >>> len(output_end_figure(runs).axes) >= 1
    True
    """
    from .plots import axis_label

    fig = Figure(figsize=(8, 3.6), layout="constrained")
    ax = fig.subplots()
    first = next(iter(runs.values()))
    shade_conditions(ax, first, legend=True)
    colors = ["#c0392b", "#1f4e79", "#27ae60", "#8e44ad"]
    styles = ["--", "-", "-.", ":"]
    for (label, r), col, ls in zip(runs.items(), colors, styles, strict=False):
        m = (r.t >= window[0]) & (r.t <= window[1])
        ax.plot(r.t[m], r.column(joint, "qd")[m], color=col, ls=ls, lw=1.6, marker=".", ms=3,
                label=f"output_end = '{label}'")
    ax.set_xlim(*window)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(axis_label(joint, "qd"))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    return fig


def convergence_figure(dts: Sequence[float], values: dict[str, Sequence[float]],
                       reference: dict[str, float] | None = None, unit: str = "ms") -> Figure:
    """Differences of measured instants from their finest-step value against dt (log-log).

    Parameters
    ----------
    dts : sequence of float
        Time steps in s.
    values : dict
        Name -> the instant (s) measured at each dt.
    reference : dict, optional
        Name -> reference instant (default: the value at the smallest dt, which is
        then left out of the plot).

    Examples
    --------
    >>> fig = convergence_figure([0.002, 0.001, 0.0005], {"exit": [0.756, 0.755, 0.7545]})
    >>> fig.axes[0].get_xscale()
    'log'
    """
    dts = np.asarray(dts, dtype=float)
    fig = Figure(figsize=(6.5, 4), layout="constrained")
    ax = fig.subplots()
    scale = 1e3 if unit == "ms" else 1.0
    for name, v in values.items():
        v = np.asarray(v, dtype=float)
        ref = reference[name] if reference else v[np.argmin(dts)]
        keep = dts > dts.min() if not reference else np.ones(dts.size, bool)
        err = np.abs(v - ref) * scale
        ax.loglog(dts[keep] * 1e3, np.maximum(err[keep], 1e-9), "o-", label=name)
    ax.set_xticks(dts * 1e3, labels=[f"{x:g}" for x in dts * 1e3])
    ax.minorticks_off()
    ax.set_xlabel("time step dt (ms)")
    ax.set_ylabel(f"|instant - finest| ({unit})")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return fig


# -- notebook 05b: the closure error of the time loop, with and without the error chain ----

from functools import lru_cache  # noqa: E402

from matplotlib.patches import Patch  # noqa: E402

from ..p3r.switching import CONDITIONS  # noqa: E402
from .plots import CONDITION_COLORS  # noqa: E402


def closure_drift_figure(runs: dict, tolerance: float = 1e-11, predicted: str | None = None,
                         title: str = "") -> Figure:
    """Closure error against time, log scale, for several runs of the time loop.

    Parameters
    ----------
    runs : dict
        Label -> :class:`~p3rlib.p3r.stepping.SteppedRun` (anything with ``t``,
        ``condition`` and ``closure``); the first one shades the conditions.
    tolerance : float
        Drawn as a dotted line: the error the library's closure leaves at most.
    predicted : str, optional
        Label of a run whose error *before* each correction (``predicted``) is
        drawn too, thin and grey: the error the chain removes at each step.
    title : str

    Exact zeros are drawn at 1e-17 (a log axis has no zero).

    Examples
    --------
    >>> from p3rlib.p3r import Scenario, run_steps
    >>> sc = Scenario(duration=0.02)
    >>> runs = {"no closure": run_steps(sc, newton_steps=0), "closed": run_steps(sc)}
    >>> fig = closure_drift_figure(runs, predicted="closed")
    >>> fig.axes[0].get_yscale(), len(fig.axes[0].get_lines())
    ('log', 4)
    """
    _check_drift_runs(runs, predicted)
    fig = Figure(figsize=(8, 4.6), layout="constrained")
    _draw_closure_drift(fig.subplots(), runs, tolerance, predicted, title)
    fig.legend(fontsize=8, loc="outside lower center", ncols=2)
    return fig


def _check_drift_runs(runs: dict, predicted) -> None:
    if not runs:
        raise ValueError("runs must hold at least one run (label -> SteppedRun)")
    if predicted is not None and predicted not in runs:
        raise ValueError(f"predicted must be one of the labels {list(runs)}, got {predicted!r}")


def _draw_closure_drift(ax, runs: dict, tolerance: float, predicted, title: str) -> None:
    """What :func:`closure_drift_figure` draws into its axes (the figure legend aside)."""
    floor = 1e-17
    shade_conditions(ax, next(iter(runs.values())), legend=False)
    colors = ["#c0392b", "#1f4e79", "#27ae60", "#8e44ad"]
    for (label, r), col in zip(runs.items(), colors, strict=False):
        ax.semilogy(r.t, np.maximum(r.closure, floor), color=col, lw=1.6, label=label)
    if predicted is not None:
        r = runs[predicted]
        ax.semilogy(r.t[1:], np.maximum(r.predicted[1:], floor), color="#7f8c8d", lw=0.8,
                    ls="-", label=f"{predicted}: before each correction")
    ax.axhline(tolerance, color="k", ls=":", lw=1.0, label=f"tolerance {tolerance:g}")
    ax.set_ylim(floor / 2, 10.0)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("largest closure error (m or rad)")
    ax.grid(alpha=0.3, which="major")
    ax.legend(handles=[Patch(color=CONDITION_COLORS[c], label=c.replace("_", " "))
                       for c in CONDITIONS[1:]], fontsize=7, loc="upper center", ncols=3,
              frameon=False)
    if title:
        ax.set_title(title, fontsize=9)


#: Runs of the teaching loop the drift widget keeps (:func:`prefetch_closure_drift`).
_DRIFT_RUNS_KEPT = 32


@lru_cache(maxsize=_DRIFT_RUNS_KEPT)
def _stepped_run(scenario, newton_steps):
    from ..p3r.stepping import run_steps

    return run_steps(scenario, "smooth", newton_steps)


def _drift_axes(fig: Figure) -> tuple:
    """The live figure's axes, laid out once (constrained layout costs ~50 ms a move)."""
    ax = fig.subplots()
    fig.subplots_adjust(left=0.1, right=0.98, top=0.92, bottom=0.23)
    return (ax,)


def _drift_scenario(dt_ms, scenario):
    """The scenario of :func:`closure_drift_figure_live` at ``dt_ms`` (ms)."""
    from ..kinematics.screws import check_scalar
    from ..p3r.scenario import Scenario

    dt = check_scalar(dt_ms, "dt_ms", positive=True, expected="a positive time step in ms")
    return (scenario or Scenario()).replace(dt=dt / 1e3)


def _newton_count(n) -> int:
    """``n`` as the Newton steps of the drift widget's closed run (an integer >= 1)."""
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"newton_steps must be at least 1 and whole (integers >= 1), got {n!r}")
    return int(n)


def prefetch_closure_drift(dt_ms, newton_steps, scenario=None,
                           progress: bool = False) -> tuple[int, int]:
    """Run every pair of time step and Newton count a widget can reach, for
    :func:`closure_drift_figure_live` to draw without running.

    The run without closure at each ``dt_ms`` and the run with each count of
    ``newton_steps`` are made (teaching loop, :func:`~p3rlib.p3r.stepping.run_steps`)
    and kept; a move of the widget then only draws. At 0.25 ms a run is 4,001 steps of
    the teaching loop, about a third of a second here: without this, that move would
    take about 0.6 s.

    Parameters
    ----------
    dt_ms : sequence of float
        Time steps (ms), e.g. :func:`~p3rlib.viz.widgets.control_values` of a slider.
    newton_steps : sequence of int
        Newton counts (each at least 1).
    scenario : Scenario, optional
    progress : bool
        Show a tqdm bar over the runs.

    Returns
    -------
    (int, int)
        Runs made, runs that were kept from before. At most 32 are kept (the
        oldest go first), so at most 32 pairs are asked for.

    Examples
    --------
    >>> from p3rlib.p3r import Scenario
    >>> sc = Scenario(duration=0.04)
    >>> prefetch_closure_drift([2.0, 4.0], [1, 2], sc)     # 2 x (no closure, 1, 2)
    (6, 0)
    >>> prefetch_closure_drift([2.0], [1], sc)
    (0, 2)
    """
    if not isinstance(progress, (bool, np.bool_)):
        raise ValueError(f"progress must be True or False, got {progress!r}")
    counts = [_newton_count(n) for n in list(newton_steps)]
    pairs = list(dict.fromkeys((_drift_scenario(d, scenario), n) for d in list(dt_ms)
                               for n in [0, *counts]))
    if len(pairs) > _DRIFT_RUNS_KEPT:
        raise ValueError(f"{len(pairs)} runs asked for: at most {_DRIFT_RUNS_KEPT} are kept")
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(pairs), desc="time steps x Newton counts", unit="run", leave=False)
    made = 0
    try:
        for sc, n in pairs:
            misses = _stepped_run.cache_info().misses
            _stepped_run(sc, n)
            made += _stepped_run.cache_info().misses - misses
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return made, len(pairs) - made


def _fill_drift(axes, dt_ms: float = 1.0, newton_steps: int = 1, scenario=None) -> None:
    """Run and draw :func:`closure_drift_figure_live` into kept axes."""
    n = _newton_count(newton_steps)
    sc = _drift_scenario(dt_ms, scenario)
    drift, closed = _stepped_run(sc, 0), _stepped_run(sc, n)
    word, verb = ("step", "keeps") if n == 1 else ("steps", "keep")
    title = (f"dt = {dt_ms:g} ms: without closure the error ends at {drift.closure[-1]:.2e}; "
             f"{n} Newton {word} per time step {verb} it below {np.nanmax(closed.closure):.1e}")
    closed_label = f"{n} Newton {word} of the error chain"
    (ax,) = axes
    fig = ax.figure
    for legend in list(fig.legends):
        legend.remove()
    _draw_closure_drift(ax, {"no closure (explicit Eq. 8 only)": drift, closed_label: closed},
                        1e-11, closed_label, title)
    fig.legend(fontsize=8, loc="lower center", ncols=2, bbox_to_anchor=(0.5, 0.0))


def _drift_drawing():
    from .widgets import _Refilled

    return _Refilled((8, 4.6), _drift_axes, _fill_drift)


def closure_drift_figure_live(dt_ms: float = 1.0, newton_steps: int = 1,
                              scenario=None) -> Figure:
    """Re-run the smooth loop at ``dt_ms`` (ms): no closure against ``newton_steps`` Newton steps.

    Both runs are :func:`~p3rlib.p3r.stepping.run_steps` of the scenario (default
    :class:`~p3rlib.p3r.scenario.Scenario`) with ``dt = dt_ms / 1000``; the title
    gives the error the plain explicit integration reaches at the end and the
    largest error left with the Newton steps. Drawn as :func:`closure_drift_figure`
    draws, into axes laid out once, so a :class:`~p3rlib.viz.widgets.LiveFigure`
    keeps the figure and redraws it in place.

    Examples
    --------
    >>> from p3rlib.p3r import Scenario
    >>> fig = closure_drift_figure_live(2.0, 2, Scenario(duration=0.05))
    >>> fig.axes[0].get_title().startswith("dt = 2 ms")
    True
    """
    return _drift_drawing().update(dt_ms=dt_ms, newton_steps=newton_steps, scenario=scenario)


closure_drift_figure_live.drawing = _drift_drawing


__all__ += ["closure_drift_figure", "closure_drift_figure_live", "prefetch_closure_drift"]
