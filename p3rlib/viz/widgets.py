"""Interactive figures for the notebooks: pure callbacks plus a thin ipywidgets wrapper.

Every callback here is a pure function of its parameters that returns a
:class:`matplotlib.figure.Figure`; the unit tests call them directly. A
:class:`LiveFigure` wires sliders to one of them with
``ipywidgets.interactive_output``, so the first render also happens when a
notebook runs headless under nbval, and it keeps the last figure for tests.

:func:`test_mode` is the one place that reads the ``P3RLIB_TEST_MODE``
environment variable; it only shortens animations, never a computed number.
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import time
from collections.abc import Callable
from functools import lru_cache

import numpy as np
from matplotlib.figure import Figure

from ..kinematics.mechanisms import FourBar
from ..kinematics.screws import screw, velocity_at
from ..p3r.scenario import Scenario
from ..p3r.simulation import Result, simulate
from .plots import METHOD_STYLE, draw_robot, set_workspace_limits, shade_conditions

__all__ = [
    "test_mode",
    "velocity_field_figure",
    "fourbar_figure",
    "transition_figure",
    "scenario_figure",
    "robot_frame_figure",
    "measure_latency",
    "figure_png",
    "LiveFigure",
]


def test_mode() -> bool:
    """True when ``P3RLIB_TEST_MODE`` is set to a non-empty value other than ``0``.

    Examples
    --------
    >>> isinstance(test_mode(), bool)
    True
    """
    return os.environ.get("P3RLIB_TEST_MODE", "") not in ("", "0")


def velocity_field_figure(x0: float = 0.0, y0: float = 0.0, omega: float = 1.0,
                          pitch: float = 0.0) -> Figure:
    """Velocity field in the xy plane of a body moving with a screw along z.

    The screw passes through ``(x0, y0)`` (m) with pitch ``pitch`` (m/rad) and the
    body turns at ``omega`` (rad/s): in-plane velocities are arrows, the
    out-of-plane part ``h * omega`` (the same everywhere) is printed.

    Examples
    --------
    >>> fig = velocity_field_figure(0.5, 0.0, 2.0, 0.1)
    >>> fig.axes[0].get_xlabel()
    'x (m)'
    """
    S = screw([0, 0, 1], [x0, y0, 0], pitch) * omega
    g = np.linspace(-2, 2, 15)
    X, Y = np.meshgrid(g, g)
    pts = np.stack([X, Y, np.zeros_like(X)], axis=-1)
    V = velocity_at(S, pts)
    fig = Figure(figsize=(5.2, 4.6), layout="constrained")
    ax = fig.subplots()
    speed = np.hypot(V[..., 0], V[..., 1])
    arrows = ax.quiver(X, Y, V[..., 0], V[..., 1], speed, cmap="viridis", angles="xy")
    fig.colorbar(arrows, ax=ax, label="in-plane speed (m/s)", shrink=0.85)
    ax.plot(x0, y0, "o", color="#c0392b", ms=8, label="screw axis (along z)")
    ax.set_aspect("equal")
    ax.set_xlim(-2.3, 2.3)
    ax.set_ylim(-2.3, 2.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    coords = ", ".join(f"{c:.2f}" for c in S)
    ax.set_title(f"$ = [{coords}]\nout-of-plane velocity h*omega = {pitch * omega:.2f} m/s",
                 fontsize=9)
    ax.legend(loc="lower left", fontsize=8)
    return fig


def fourbar_figure(theta: float = 1.0, omega: float = 1.0, fourbar: FourBar | None = None
                   ) -> Figure:
    """A four-bar at crank angle ``theta`` (rad) and the Davies rates for crank rate ``omega``.

    Examples
    --------
    >>> len(fourbar_figure(0.5, 2.0).axes)
    2
    """
    fb = fourbar or FourBar()
    p = fb.points(theta)
    rates = fb.rates(theta, omega)
    fig = Figure(figsize=(9, 3.8), layout="constrained")
    ax, bx = fig.subplots(1, 2, width_ratios=[1.4, 1])
    chain = np.array([p["O2"], p["A"], p["B"], p["O4"]])
    ax.plot(chain[:, 0], chain[:, 1], "-o", lw=3, color=METHOD_STYLE["smooth"]["color"])
    for name, key in (("a", "O2"), ("b", "A"), ("c", "B"), ("d", "O4")):
        ax.annotate(name, p[key], xytext=(5, 5), textcoords="offset points")
    ax.plot([p["O2"][0], p["O4"][0]], [0, 0], color="k", lw=4, alpha=0.4)
    ax.set_aspect("equal")
    ax.set_xlim(-1.2, 3.2)
    ax.set_ylim(-1.6, 2.4)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"crank at {np.degrees(theta):.0f} deg")
    names = list(rates)
    bx.bar(names, [rates[n] for n in names],
           color=["#e67e22"] + [METHOD_STYLE["smooth"]["color"]] * 3)
    bx.axhline(0, color="k", lw=0.8)
    bx.set_ylabel("joint rate (rad/s)")
    bx.set_title("primary a (orange) and secondaries")
    return fig


@lru_cache(maxsize=64)
def _cached(scenario: Scenario, method: str) -> Result:
    return simulate(scenario, method)


def _run(scenario: Scenario, method: str) -> Result:
    """Cached simulation of ``scenario`` itself.

    The abrupt run does not depend on the transition settings, so abrupt runs that
    differ only there share one cache entry; the result still carries the scenario
    it was asked for.
    """
    if method != "abrupt":
        return _cached(scenario, method)
    d = Scenario()
    key = scenario.replace(t_in=d.t_in, t_out=d.t_out, output_end=d.output_end,
                           trigger=d.trigger)
    r = _cached(key, method)
    return r if key == scenario else dataclasses.replace(r, scenario=scenario)


def _given(scenario: Scenario | None, **values) -> Scenario:
    """``scenario`` (default :class:`Scenario`) with the slider values that are given."""
    sc = scenario or Scenario()
    changes = {k: float(v) for k, v in values.items() if v is not None}
    return sc.replace(**changes) if changes else sc


def _live_figure(figsize, rows=1, cols=1, **kw):
    """Figure with a fixed layout: constrained layout costs ~50 ms per slider move."""
    fig = Figure(figsize=figsize)
    axes = fig.subplots(rows, cols, **kw)
    fig.subplots_adjust(left=0.09, right=0.98, top=0.91, bottom=0.11, hspace=0.12)
    return fig, axes


def transition_figure(t_in: float | None = None, t_out: float | None = None,
                      clearance_limit: float | None = None,
                      scenario: Scenario | None = None) -> Figure:
    """Re-simulate the smooth run with new transition times and limit; plot pr and qd_A.

    Each value left at ``None`` is the scenario's own (default :class:`Scenario`).

    Examples
    --------
    >>> fig = transition_figure(0.2, 0.05, 0.8)
    >>> [a.get_ylabel() for a in fig.axes[:2]]
    ['$q_{pr}$ (m)', '$\\\\dot q_A$ (m/s)']
    """
    sc = _given(scenario, t_in=t_in, t_out=t_out, clearance_limit=clearance_limit)
    r = _run(sc, "smooth")
    a = _run(sc, "abrupt")
    fig, (ax, bx) = _live_figure((9, 5), 2, 1, sharex=True)
    for x, col, label in ((ax, "pr", "$q_{pr}$ (m)"), (bx, "A", "$\\dot q_A$ (m/s)")):
        shade_conditions(x, r)
        kind = "q" if col == "pr" else "qd"
        x.plot(a.t, a.column(col, kind), **METHOD_STYLE["abrupt"])
        x.plot(r.t, r.column(col, kind), **METHOD_STYLE["smooth"])
        x.set_ylabel(label)
        x.grid(alpha=0.3)
    ax.axhline(sc.clearance_limit, color="k", ls=":", lw=0.8)
    y = r.column("A", "qd")
    pad = 0.15 * (y.max() - y.min() or 1)
    bx.set_ylim(y.min() - pad, y.max() + pad)
    bx.set_xlabel("t (s)")
    dip = sc.clearance_limit - r.column("pr").min()
    ax.set_title(f"t_in = {sc.t_in:.3f} s, t_out = {sc.t_out:.3f} s: clearance dips "
                 f"{dip * 1e3:.1f} mm below the limit; peak |qdd_A| = "
                 f"{np.abs(r.column('A', 'qdd')).max():.1f} m/s$^2$", fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    return fig


def scenario_figure(q_A0: float | None = None, v_A: float | None = None,
                    t_in: float | None = None, t_out: float | None = None, joint: str = "A",
                    kind: str = "qd", scenario: Scenario | None = None) -> Figure:
    """Re-simulate both methods for new scenario parameters; plot one joint and pr.

    Each value left at ``None`` is the scenario's own (default :class:`Scenario`).

    Examples
    --------
    >>> fig = scenario_figure(joint="B", kind="q")
    >>> fig.axes[0].get_ylabel()
    '$q_{B}$ (rad)'
    """
    from .plots import axis_label
    sc = _given(scenario, q_A0=q_A0, v_A=v_A, t_in=t_in, t_out=t_out)
    a, s = _run(sc, "abrupt"), _run(sc, "smooth")
    fig, (ax, bx) = _live_figure((9, 5), 2, 1, sharex=True)
    for x, j, k in ((ax, joint, kind), (bx, "pr", "q")):
        shade_conditions(x, s)
        for r in (a, s):
            x.plot(r.t, r.column(j, k), **METHOD_STYLE[r.method])
        ys = s.column(j, k)
        pad = 0.15 * (ys.max() - ys.min() or 1)
        x.set_ylim(ys.min() - pad, ys.max() + pad)
        x.set_ylabel(axis_label(j, k))
        x.grid(alpha=0.3)
    bx.axhline(sc.clearance_limit, color="k", ls=":", lw=0.8)
    bx.set_xlabel("t (s)")
    ev = [f"{c.replace('_', ' ')} {t:.3f}" for t, c in s.events()[1:]]
    ax.set_title("smooth events (s): " + (", ".join(ev) if ev else "none"), fontsize=9)
    ax.legend(fontsize=8, loc="best")
    return fig


def robot_frame_figure(result: Result, k: int) -> Figure:
    """The robot at sample ``k`` with obstacle, limit circle and a time bar.

    Examples
    --------
    >>> r = simulate(method="abrupt")
    >>> robot_frame_figure(r, 300).axes[0].get_xlabel()
    'x (m)'
    """
    fig = Figure(figsize=(6.5, 6), layout="constrained")
    ax, bx = fig.subplots(2, 1, height_ratios=[5, 1])
    draw_robot(ax, result, int(k))
    shade_conditions(bx, result)
    bx.plot(result.t, result.column("pr"), color=METHOD_STYLE[result.method]["color"])
    bx.axvline(result.t[int(k)], color="k")
    bx.set_xlabel("t (s)")
    bx.set_ylabel("$q_{pr}$ (m)")
    return fig


def measure_latency(fn: Callable[..., Figure], kwargs_list: list[dict], render: bool = True
                    ) -> float:
    """Median time in ms from new parameters to the PNG a :class:`LiveFigure` would show.

    The first call is a warm-up and not counted.

    Examples
    --------
    >>> ms = measure_latency(velocity_field_figure, [{"x0": 0.0}, {"x0": 0.5}], render=False)
    >>> ms > 0
    True
    """
    if len(kwargs_list) < 2:
        raise ValueError("measure_latency needs at least two parameter sets")
    times = []
    for i, kw in enumerate(kwargs_list):
        t0 = time.perf_counter()
        fig = fn(**kw)
        if render:
            figure_png(fig)
        if i:
            times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times)


def figure_png(fig: Figure, dpi: int = 80) -> bytes:
    """The figure as PNG bytes, drawn once.

    IPython's inline display draws a figure twice (once more to find a tight
    bounding box); a slider-driven figure has a fixed layout and is drawn once.

    Examples
    --------
    >>> figure_png(velocity_field_figure())[:4]
    b'\\x89PNG'
    """
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


class LiveFigure:
    """Sliders wired to a pure figure function with ``ipywidgets.interactive_output``.

    Parameters
    ----------
    fn : callable
        ``fn(**values) -> Figure``.
    controls : dict
        Name -> ipywidget (its ``value`` is passed as that keyword).
    fixed : dict, optional
        Extra keyword arguments passed unchanged.

    Attributes
    ----------
    last_figure : Figure or None
        The figure of the latest render.
    renders : int
        Number of renders so far.

    Examples
    --------
    >>> import ipywidgets as w
    >>> import contextlib, io
    >>> slider = w.FloatSlider(value=0.0, min=-1, max=1)
    >>> with contextlib.redirect_stdout(io.StringIO()):  # no kernel: silence clear_output
    ...     live = LiveFigure(velocity_field_figure, {"x0": slider})
    ...     slider.value = 0.5   # what dragging the slider does
    >>> live.renders, live.last_figure is not None
    (2, True)
    """

    def __init__(self, fn: Callable[..., Figure], controls: dict, fixed: dict | None = None):
        import ipywidgets as w
        from IPython import get_ipython
        from IPython.display import Image, display

        self.fn, self.controls, self.fixed = fn, dict(controls), dict(fixed or {})
        self.last_figure: Figure | None = None
        self.renders = 0

        def _draw(**values):
            self.last_figure = fn(**values, **self.fixed)
            self.renders += 1
            if get_ipython() is not None:  # outside a kernel there is nowhere to show it
                display(Image(data=figure_png(self.last_figure)))

        self.output = w.interactive_output(_draw, self.controls)
        self.widget = w.VBox([w.HBox(list(self.controls.values()),
                                     layout=w.Layout(flex_flow="row wrap")), self.output])

    def _ipython_display_(self):
        from IPython.display import display
        display(self.widget)



# -- notebook 05: the self-motion and the singularities of the two models ------------

@lru_cache(maxsize=16)
def _self_motion(scenario: Scenario, t: float):
    from ..p3r.simulation import robot_of
    from ..studies.conditioning import self_motion_scan

    robot = robot_of(scenario)
    pose = scenario.trajectory.pose(t)
    return robot, pose, self_motion_scan(robot, pose, np.linspace(0.3, 3.9, 181))


def self_motion_figure_live(q_A: float | None = None, t: float = 0.0,
                            scenario: Scenario | None = None) -> Figure:
    """The robot with its tool held on the pose of time ``t`` and the carriage at ``q_A``.

    ``q_A`` defaults to the scenario's start position ``q_A0``.

    Left: the robot, obstacle and clearance-limit circle. Right: ``det N_s1`` and
    ``det N_s2`` along the whole self-motion (carriage from 0.3 to 3.9 m, elbow
    up), with the current carriage position marked.

    Examples
    --------
    >>> fig = self_motion_figure_live(3.0)
    >>> fig.axes[1].get_xlabel()
    '$q_A$ (m)'
    """
    from matplotlib.patches import Circle

    from ..p3r.robot import closed_form_configuration
    from ..studies.conditioning import singularity_factors

    sc = scenario or Scenario()
    q_A = sc.q_A0 if q_A is None else float(q_A)
    robot, pose, scan = _self_motion(sc, float(t))
    fig, (ax, bx) = _live_figure((10, 4.2), 1, 2, width_ratios=[1.1, 1])
    fig.subplots_adjust(left=0.07, right=0.98, top=0.88, bottom=0.13, wspace=0.25)
    o = sc.obstacle_center
    ax.add_patch(Circle(o, sc.obstacle_radius, color="#7f8c8d", alpha=0.6, lw=0))
    ax.add_patch(Circle(o, sc.obstacle_radius + sc.clearance_limit, fill=False, ls="--",
                        color="#7f8c8d", lw=1))
    ax.axhline(0.0, color="k", lw=2, alpha=0.5)
    reach = [robot.points(x) for x in scan["q"] if np.isfinite(x).all()]
    set_workspace_limits(ax, sc, [p[j] for p in reach for j in ("B", "C", "D", "tool")])
    try:
        q = closed_form_configuration(robot, pose, float(q_A), "up")
    except ValueError:
        ax.set_title(f"q_A = {q_A:.3f} m: the tool pose is out of reach", fontsize=9)
        q = None
    if q is not None:
        p = robot.points(q)
        chain = np.array([p["B"], p["C"], p["D"], p["tool"]])
        ax.plot(chain[:, 0], chain[:, 1], "-o", color=METHOD_STYLE["smooth"]["color"], lw=3,
                ms=5)
        ax.plot(*p["B"], "s", color="k", ms=9)
        ax.plot([o[0], p["C"][0]], [o[1], p["C"][1]], ":", color="#e67e22", lw=1.2)
        for name in ("B", "C", "D"):
            ax.annotate(name, p[name], xytext=(6, -12), textcoords="offset points")
        f = singularity_factors(robot, q)
        ax.set_title(f"q_A = {q_A:.3f} m: det N_s1 = {f['det1']:.2f}, det N_s2 = "
                     f"{f['det2']:.2f} m$^3$, clearance {robot.clearance(q):.2f} m", fontsize=9)
    bx.plot(scan["q_A"], scan["det1"], color="#1f4e79", lw=1.8, label="det $N_{s1}$")
    bx.plot(scan["q_A"], scan["det2"], color="#c0392b", lw=1.8, label="det $N_{s2}$")
    bx.axhline(0, color="k", lw=0.8)
    bx.axvline(float(q_A), color="k", lw=1.2)
    bx.set_xlabel("$q_A$ (m)")
    bx.set_ylabel("determinant (m$^3$)")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8, loc="upper left")
    bx.set_title(f"self-motion with the tool on its pose at t = {t:.2f} s", fontsize=9)
    return fig
