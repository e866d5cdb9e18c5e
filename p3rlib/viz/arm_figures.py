"""Figures of a run of the generic loop (:class:`~p3rlib.arms.loop.Result`), in the style
of Figures 3 to 6.

* :func:`arm_joint_figure` (:func:`arm_velocity_figure`, :func:`arm_acceleration_figure`):
  every arm joint's velocity or acceleration against time, the abrupt run on the left
  and the smooth run on the right, each shaded by its own conditions
  (:data:`~p3rlib.viz.plots.CONDITION_COLORS`), abrupt values that leave the smooth
  run's scale clipped and their peak written in the panel, as in Figures 4 and 5;
* :func:`clearance_figure`: the watched coordinate (the clearance) of each run
  against time with its limit, as the top panel of Figure 6;
* :func:`arm_figure_3d`: a spatial arm in 3-D (matplotlib ``mplot3d``) at one or
  several instants, drawn as a polyline through its joint origins
  (:func:`arm_polyline`; for the Panda the origins of its DH frames), with the
  tool's path, the elbow's path, the obstacle sphere and the transparent limit
  sphere (radius + limit);
* :class:`ArmPair3D` and :func:`arm_animation`: the abrupt and the smooth run side by
  side in 3-D over time, as one self-contained HTML animation (the PNG frames are
  inside the page, so a saved notebook and the book show it without a kernel, the
  way :func:`~p3rlib.viz.animation.side_by_side_animation` does for the P3R);
* :func:`panda_obstacle_figure`: the Panda example with its sphere moved along one
  axis, re-simulated (abrupt and smooth, cached) and drawn, for notebook 10's widget;
* :func:`obstacle_sweep_figure`: maps of the velocity jump at the switches over a grid
  of the obstacle's positions (:func:`~p3rlib.studies.arm_sweep.obstacle_sweep`),
  abrupt against smooth.

Functions return a :class:`matplotlib.figure.Figure` and never call ``plt.show``.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from ..arms import switching as sw
from ..arms.batch import simulate_arm_batch
from ..arms.catalog import PANDA_DH, PANDA_FLANGE, dh_frames
from ..arms.loop import MIN_DT, Result, check_arm_run, simulate_arm
from ..arms.tasks import ClearanceTask
from ..kinematics.screws import check_scalar
from ..studies.arm_sweep import panda_obstacle
from .animation import animation_frames, clearance_panel, pair_animation
from .plots import (
    CONDITION_COLORS,
    METHOD_STYLE,
    abrupt_band_handle,
    mark_abrupt_avoidance,
    sample_index,
    shade_conditions,
)
from .widgets import Drawing, _drawn_by, _Refilled

__all__ = [
    "arm_home_points",
    "arm_polyline",
    "arm_polylines",
    "arm_joint_figure",
    "arm_velocity_figure",
    "arm_acceleration_figure",
    "clearance_figure",
    "sphere_mesh",
    "arm_figure_3d",
    "ArmPair3D",
    "arm_animation",
    "ARM_FRAMES",
    "panda_obstacle_runs",
    "obstacle_sweep_figure",
    "panda_obstacle_figure",
    "prefetch_panda_obstacle",
    "Prefetched",
]

#: Evenly spaced frames of :func:`arm_animation` (the condition changes are added).
ARM_FRAMES = 24
_KINDS = {"q": ("q", "", "positions"), "qd": (r"\dot q", "/s", "velocities"),
          "qdd": (r"\ddot q", "/s$^2$", "accelerations")}
_OBSTACLE, _LIMIT = "#7f8c8d", "#95a5a6"


def _check_run(r, name: str = "result") -> Result:
    return check_arm_run(r, name)


def _check_pair(abrupt, smooth) -> None:
    _check_run(abrupt, "abrupt")
    _check_run(smooth, "smooth")
    if abrupt.arm_joints != smooth.arm_joints:
        raise ValueError(f"the two runs must be of one arm, got joints {list(abrupt.arm_joints)} "
                         f"and {list(smooth.arm_joints)}")
    if len(abrupt.t) != len(smooth.t) or not np.allclose(abrupt.t, smooth.t):
        raise ValueError("the two runs must share one time grid (same dt and duration), got "
                         f"{len(abrupt.t)} and {len(smooth.t)} samples")


# -- the arm as a polyline -------------------------------------------------------------

def arm_home_points(arm) -> list[tuple[int, np.ndarray]]:
    """The joint origins of a spatial arm at home, each with the link it rides on.

    For the Franka Emika Panda (:func:`~p3rlib.arms.catalog.panda_arm`) these are the
    origins of its DH frames 1 to 7 and of the flange (:func:`~p3rlib.arms.catalog.
    dh_frames` at zero): frame ``k``'s origin lies on joint ``k``'s axis, so it rides
    on link ``k - 1``. For any other arm: the point of each revolute joint's axis
    nearest the previous point (from the base origin), on the link before the joint,
    then the tool origin.

    Parameters
    ----------
    arm : p3rlib.arms.Arm
        A spatial arm.

    Returns
    -------
    list of (int, numpy.ndarray)
        ``(link, home position)`` pairs, base outwards; link ``k`` is moved by the
        first ``k`` joints.

    Raises
    ------
    ValueError
        For a planar arm.

    Examples
    --------
    >>> from p3rlib.arms import panda_arm
    >>> pts = arm_home_points(panda_arm())
    >>> [link for link, _ in pts]
    [0, 1, 2, 3, 4, 5, 6, 7]
    >>> np.round(pts[3][1], 4) + 0.0          # the elbow: DH frame 4
    array([0.0825, 0.    , 0.649 ])
    """
    if getattr(arm, "planar", True):
        raise ValueError("3-D figures need a spatial arm (home screws of 6 components)")
    if arm.name == "panda" and arm.n == 7:
        frames = dh_frames(PANDA_DH, np.zeros(7), PANDA_FLANGE)
        return [(k, frames[k][:3, 3].copy()) for k in range(8)]
    out, here = [], np.zeros(3)
    for i, (s, kind) in enumerate(zip(arm.home_screws, arm.kinds, strict=True)):
        if kind == "R":
            w, v = s[:3], s[3:]
            p0 = np.cross(w, v)
            here = p0 + float((here - p0) @ w) * w
            out.append((i, here.copy()))
    out.append((arm.n, arm.home_pose[:3, 3].copy()))
    return out


def arm_polyline(arm, q, home_points=None) -> np.ndarray:
    """The arm at ``q`` as a polyline: the base origin, then each point of ``home_points``.

    Parameters
    ----------
    arm : p3rlib.arms.Arm
    q : array_like, shape (n,)
        Joint displacements.
    home_points : list of (int, array_like), optional
        ``(link, home position)``; default :func:`arm_home_points`.

    Returns
    -------
    numpy.ndarray, shape (points + 1, 3)

    Examples
    --------
    >>> from p3rlib.arms import PANDA_READY, panda_arm
    >>> arm = panda_arm()
    >>> line = arm_polyline(arm, PANDA_READY)
    >>> line.shape, bool(np.allclose(line[-1], arm.tool_pose(PANDA_READY)[:3, 3]))
    ((9, 3), True)
    """
    return arm_polylines(arm, arm.check_q(q)[None], home_points)[0]


def arm_polylines(arm, Q, home_points=None) -> np.ndarray:
    """:func:`arm_polyline` at each row of ``Q`` (shape (k, n), e.g. a run's ``arm_q``).

    Returns
    -------
    numpy.ndarray, shape (k, points + 1, 3)

    Examples
    --------
    >>> from p3rlib.arms import PANDA_READY, panda_arm
    >>> arm = panda_arm()
    >>> half = np.multiply(0.5, PANDA_READY)
    >>> lines = arm_polylines(arm, [PANDA_READY, half])
    >>> lines.shape, bool(np.allclose(lines[1], arm_polyline(arm, half)))
    ((2, 9, 3), True)
    """
    pts = arm_home_points(arm) if home_points is None else _check_home_points(arm, home_points)
    Ts = arm.chain.stacked_transforms(Q)
    out = np.zeros((Ts.shape[0], len(pts) + 1, 3))
    for j, (link, home) in enumerate(pts, start=1):
        T = Ts[:, link]
        out[:, j] = T[:, :3, :3] @ home + T[:, :3, 3]
    return out


def _check_home_points(arm, home_points) -> list:
    """``home_points`` as a list of ``(link, home position)``, or a ValueError naming the entry."""
    if isinstance(home_points, (str, bytes, dict)) or not hasattr(home_points, "__iter__"):
        raise ValueError(f"home_points must be a sequence of (link, home position) pairs, got "
                         f"{type(home_points).__name__}")
    out = []
    for i, entry in enumerate(home_points):
        bad = ValueError(f"home_points[{i}] must be (link in 0..{arm.n}, 3 finite numbers), "
                         f"got {entry!r}")
        try:
            link, home = entry
        except (TypeError, ValueError):
            raise bad from None
        if isinstance(link, (bool, np.bool_)) or not isinstance(link, (int, np.integer)) \
                or not 0 <= link <= arm.n:
            raise bad
        try:
            p = np.asarray(home, dtype=float)
        except (TypeError, ValueError):
            raise bad from None
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise bad
        out.append((int(link), p))
    return out


# -- joint curves against time -----------------------------------------------------------

def _kind_data(r: Result, kind: str) -> np.ndarray:
    if kind == "q":
        return r.arm_q
    if kind == "qd":
        return r.arm_qd
    return r.qdd[:, r.scenario.mechanism.arm_index]


def _label(r: Result, i: int, kind: str) -> str:
    sym, per, _ = _KINDS[kind]
    unit = ("m" if r.scenario.mechanism.arm.kinds[i] == "P" else "rad") + per
    return f"${sym}_{{{r.arm_joints[i]}}}$ ({unit})"


def arm_joint_figure(abrupt: Result, smooth: Result, kind: str = "qd",
                     title: str = "") -> Figure:
    """Every arm joint's ``q``, ``qd`` or ``qdd`` against time: abrupt left, smooth right.

    One row per joint. Each panel is shaded by its own run's conditions; both panels
    of a row share the smooth run's scale (padded by 15 %), and an abrupt curve that
    leaves it is clipped and its peak written in the panel, as in Figures 4 and 5.

    Parameters
    ----------
    abrupt, smooth : Result
        Two runs of one arm on one time grid.
    kind : {"q", "qd", "qdd"}
    title : str

    Returns
    -------
    Figure
        ``axes[2 i]`` is joint ``i`` of the abrupt run, ``axes[2 i + 1]`` of the smooth.

    Raises
    ------
    ValueError
        For a bad ``kind`` or runs that are not a pair.

    Examples
    --------
    >>> from p3rlib.arms import panda_example, simulate_arm
    >>> a, s = (simulate_arm(panda_example(dt=0.005), m) for m in ("abrupt", "smooth"))
    >>> fig = arm_joint_figure(a, s, "qd")
    >>> len(fig.axes), fig.axes[1].get_title(), fig.axes[2].get_ylabel()
    (14, 'smooth switching', '$\\\\dot q_{j2}$ (rad/s)')
    """
    if kind not in _KINDS:
        raise ValueError(f"kind must be 'q', 'qd' or 'qdd', got {kind!r}")
    _check_pair(abrupt, smooth)
    n = len(smooth.arm_joints)
    fig = Figure(figsize=(10, 1.45 * n + 1.1), layout="constrained")
    axes = fig.subplots(n, 2, sharex=True, squeeze=False)
    ya, ys = _kind_data(abrupt, kind), _kind_data(smooth, kind)
    for i in range(n):
        lo, hi = float(ys[:, i].min()), float(ys[:, i].max())
        pad = 0.15 * (hi - lo or 1.0)
        lim = (lo - pad, hi + pad)
        for col, (r, y) in enumerate(((abrupt, ya), (smooth, ys))):
            ax = axes[i, col]
            shade_conditions(ax, r)
            ax.plot(r.t, y[:, i], **METHOD_STYLE[r.method])
            ax.set_ylim(*lim)
            if y[:, i].max() > lim[1] or y[:, i].min() < lim[0]:
                k = int(np.argmax(np.abs(y[:, i])))
                unit = _label(r, i, kind).split("(")[-1].rstrip(")")
                ax.annotate(f"peak {y[k, i]:.4g} {unit} at {r.t[k]:.3f} s (off scale)",
                            xy=(0.02, 0.9), xycoords="axes fraction", fontsize=7, va="top",
                            color=METHOD_STYLE[r.method]["color"],
                            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none",
                                  "alpha": 0.85}, zorder=5)
            ax.set_ylabel(_label(r, i, kind), fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            ax.set_xlim(r.t[0], r.t[-1])
    for col, r in enumerate((abrupt, smooth)):
        axes[0, col].set_title(f"{r.method} switching")
        axes[-1, col].set_xlabel("t (s)")
    handles = [axes[0, 0].get_lines()[0], axes[0, 1].get_lines()[0]]
    handles += [Patch(color=CONDITION_COLORS[c], label=c.replace("_", " "))
                for c in sw.CONDITIONS[1:]]
    fig.legend(handles=handles, loc="outside lower center", ncol=5, fontsize=8, frameon=False)
    fig.suptitle(title or f"{smooth.scenario.mechanism.arm.name}: joint {_KINDS[kind][2]}")
    return fig


def arm_velocity_figure(abrupt: Result, smooth: Result) -> Figure:
    """The joint velocities of both runs (the arm's analogue of Figure 4).

    Examples
    --------
    >>> from p3rlib.arms import panda_example, simulate_arm
    >>> a, s = (simulate_arm(panda_example(dt=0.005), m) for m in ("abrupt", "smooth"))
    >>> arm_velocity_figure(a, s).get_suptitle()
    'panda: joint velocities'
    """
    return arm_joint_figure(abrupt, smooth, "qd")


def arm_acceleration_figure(abrupt: Result, smooth: Result) -> Figure:
    """The joint accelerations of both runs (the arm's analogue of Figure 5).

    Examples
    --------
    >>> from p3rlib.arms import panda_example, simulate_arm
    >>> a, s = (simulate_arm(panda_example(dt=0.005), m) for m in ("abrupt", "smooth"))
    >>> fig = arm_acceleration_figure(a, s)
    >>> "off scale" in fig.axes[0].texts[0].get_text()     # the abrupt spike
    True
    """
    return arm_joint_figure(abrupt, smooth, "qdd")


def clearance_figure(results, title: str = "") -> Figure:
    """The watched coordinate (the clearance) of each run against time, with its limit.

    The smooth run's conditions shade the background and the abrupt run's
    avoid-collision interval is hatched along the top, as in Figure 6.

    Parameters
    ----------
    results : Result or sequence of Result
    title : str

    Returns
    -------
    Figure
        One axes; its lines are the runs in order, then the limit (``gid="limit"``).

    Examples
    --------
    >>> from p3rlib.arms import panda_example, simulate_arm
    >>> a, s = (simulate_arm(panda_example(dt=0.005), m) for m in ("abrupt", "smooth"))
    >>> ax = clearance_figure([a, s]).axes[0]
    >>> ax.get_ylabel(), float(ax.get_lines()[-1].get_ydata()[0])
    ('clearance (m)', 0.1)
    """
    runs = [results] if isinstance(results, Result) else list(results)
    if not runs:
        raise ValueError("results must hold at least one Result")
    for i, r in enumerate(runs):
        _check_run(r, f"results[{i}]")
    fig = Figure(figsize=(8, 3.4), layout="constrained")
    ax = fig.subplots()
    shade = next((r for r in reversed(runs) if r.method == "smooth"), runs[-1])
    shade_conditions(ax, shade)
    abrupt = [r for r in runs if r.method == "abrupt" and r is not shade]
    for r in abrupt:
        mark_abrupt_avoidance(ax, r)
    for r in runs:
        style = dict(METHOD_STYLE.get(r.method, {"color": "k"}))
        style.setdefault("label", r.method)
        ax.plot(r.t, r.task_value, **style)
    lim = shade.scenario.clearance_limit
    ax.axhline(lim, color="k", lw=0.9, ls=":", label=f"limit {lim:g} m", gid="limit")
    name = shade.scenario.task
    ax.set_ylabel(f"{name} (m)" if isinstance(shade.scenario.mechanism.tasks[name],
                                              ClearanceTask) else name)
    ax.set_xlabel("t (s)")
    ax.set_xlim(shade.t[0], shade.t[-1])
    ax.grid(alpha=0.3)
    handles, _ = ax.get_legend_handles_labels()
    handles += [Patch(color=CONDITION_COLORS[c], label=c.replace("_", " "))
                for c in sw.CONDITIONS[1:]]
    if abrupt:
        handles.append(abrupt_band_handle())
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    lows = ", ".join(f"{r.method} {r.task_value.min():.4f} m" for r in runs)
    fig.suptitle(title or f"the {name} against time (closest: {lows})", fontsize=10)
    return fig


# -- the arm in 3-D ------------------------------------------------------------------------

def sphere_mesh(centre, radius: float, n: int = 24):
    """``X, Y, Z`` arrays of shape ``(n // 2 + 1, n + 1)`` on a sphere, for ``plot_surface``.

    Examples
    --------
    >>> X, Y, Z = sphere_mesh([1.0, 0.0, 0.0], 0.5, n=8)
    >>> X.shape, bool(np.allclose(np.sqrt((X - 1) ** 2 + Y ** 2 + Z ** 2), 0.5))
    ((5, 9), True)
    """
    c = np.asarray(centre, dtype=float).reshape(3)
    if not (np.isfinite(c).all() and np.isfinite(radius) and radius >= 0):
        raise ValueError(f"a sphere needs a finite centre and radius >= 0, got {c.tolist()} "
                         f"and {radius!r}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 4:
        raise ValueError(f"n must be an integer >= 4, got {n!r}")
    u, v = np.meshgrid(np.linspace(0.0, 2 * np.pi, n + 1), np.linspace(0.0, np.pi, n // 2 + 1))
    return (c[0] + radius * np.cos(u) * np.sin(v), c[1] + radius * np.sin(u) * np.sin(v),
            c[2] + radius * np.cos(v))


def _clearance_task(r: Result) -> ClearanceTask:
    task = r.scenario.mechanism.tasks[r.scenario.task]
    if not isinstance(task, ClearanceTask):
        raise ValueError(f"the run watches {r.scenario.task!r}, not a clearance to a sphere: "
                         "nothing to draw in 3-D")
    return task


def _draw_scene(ax, limit: float, task: ClearanceTask, tool, point) -> None:
    """Spheres (the obstacle, and its radius plus ``limit``), tool path and the watched
    point's path."""
    ax.plot_surface(*sphere_mesh(task.centre, task.radius, 20), color=_OBSTACLE, alpha=0.55,
                    lw=0, gid="obstacle")
    ax.plot_surface(*sphere_mesh(task.centre, task.radius + limit, 24),
                    color=_LIMIT, alpha=0.12, lw=0, gid="limit sphere")
    ax.plot(tool[:, 0], tool[:, 1], tool[:, 2], color="#2c3e50", lw=1.0, gid="tool path",
            label="tool path")
    ax.plot(point[:, 0], point[:, 1], point[:, 2], color="#e67e22", lw=1.0, ls="--",
            gid=f"{task.point} path", label=f"{task.point} path")


def _cube_limits(ax, pts: np.ndarray) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = (lo + hi) / 2, float((hi - lo).max()) / 2 * 1.05
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):  # five ticks: a 3-D figure draws fast
        axis.set_major_locator(MaxNLocator(5))
    ax.set_xlabel("x (m)", fontsize=8)
    ax.set_ylabel("y (m)", fontsize=8)
    ax.set_zlabel("z (m)", fontsize=8)
    ax.tick_params(labelsize=6)


def _paths(r: Result, task: ClearanceTask):
    arm = r.scenario.mechanism.arm
    return arm.tool_poses(r.arm_q)[:, :3, 3], arm.point_path(r.arm_q, task.point)


def arm_figure_3d(result: Result, samples=None, elev: float = 18.0,
                  azim: float = -50.0) -> Figure:
    """The arm in 3-D at one or several instants, with its tool path and the spheres.

    Drawn: the obstacle (grey sphere), the limit sphere (radius + clearance limit,
    transparent), the tool's path over the run, the watched point's path (dashed),
    and the arm at each sample of ``samples`` as a polyline through its joint origins
    (:func:`arm_polyline`), later instants darker, each labelled with its time and
    condition (``gid="arm k"`` for sample ``k``).

    Parameters
    ----------
    result : Result
        A run of a spatial arm whose task is a :class:`~p3rlib.arms.tasks.ClearanceTask`.
    samples : int or sequence of int, optional
        Sample indices; default the first, each change of condition and the last.
    elev, azim : float
        The view (degrees).

    Returns
    -------
    Figure

    Raises
    ------
    ValueError
        A planar arm, another task, or a sample index outside the run.

    Examples
    --------
    >>> from p3rlib.arms import panda_example, simulate_arm
    >>> r = simulate_arm(panda_example(dt=0.005), "smooth")
    >>> ax = arm_figure_3d(r, samples=[0, 100]).axes[0]
    >>> [line.get_gid() for line in ax.get_lines()]
    ['tool path', 'elbow path', 'arm 0', 'arm 100']
    """
    _check_run(result)
    task = _clearance_task(result)
    arm = result.scenario.mechanism.arm
    home = arm_home_points(arm)
    n = len(result.t)
    if samples is None:
        samples = [0, *result.switches(), n - 1]
    elif isinstance(samples, (int, np.integer)) and not isinstance(samples, bool):
        samples = [samples]
    samples = list(samples)
    if not samples:
        raise ValueError("samples must hold at least one sample index")
    samples = [sample_index(k, n) for k in samples]
    fig = Figure(figsize=(7, 6.4), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    tool, point = _paths(result, task)
    _draw_scene(ax, result.scenario.clearance_limit, task, tool, point)
    color = METHOD_STYLE.get(result.method, {"color": "k"})["color"]
    lines = arm_polylines(arm, result.arm_q[samples], home)
    for j, (k, line) in enumerate(zip(samples, lines, strict=True)):
        alpha = 0.35 + 0.65 * (j + 1) / len(samples)
        ax.plot(line[:, 0], line[:, 1], line[:, 2], "-o", color=color, alpha=alpha, lw=2.4,
                ms=3, gid=f"arm {int(k)}",
                label=f"t = {result.t[k]:.3f} s, {str(result.condition[k]).replace('_', ' ')}")
    _cube_limits(ax, np.vstack([tool, point, *lines,
                                task.centre - task.radius - result.scenario.clearance_limit,
                                task.centre + task.radius + result.scenario.clearance_limit]))
    ax.view_init(elev=elev, azim=azim)
    ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    ax.set_title(f"{arm.name}, {result.method} switching: obstacle (grey), limit sphere "
                 f"(radius {task.radius:g} + {result.scenario.clearance_limit:g} m)",
                 fontsize=9)
    return fig


class ArmPair3D:
    """Two runs of one spatial arm side by side in 3-D, redrawn for any sample by :meth:`update`.

    Top: one 3-D axes per run with the spheres, the tool's path, the watched point's
    path so far and the arm; the title gives the time, the condition and the
    clearance. Bottom: the clearance of both runs against time with the limit, the
    smooth run's conditions shaded, and a cursor at the current time.

    Parameters
    ----------
    left, right : Result
        Two runs on one time grid (for instance abrupt and smooth).
    dpi : float
        Resolution of the frames.

    Attributes
    ----------
    figure : Figure
    axes : list of Axes
        The two 3-D axes, then the time axes.
    arms : list of Line3D
        The arm of each run.

    Examples
    --------
    >>> from p3rlib.arms import panda_example, simulate_arm
    >>> a, s = (simulate_arm(panda_example(dt=0.005), m) for m in ("abrupt", "smooth"))
    >>> pair = ArmPair3D(a, s)
    >>> _ = pair.update(60)
    >>> [ax.get_title()[:17] for ax in pair.axes[:2]]
    ['abrupt, t = 0.300', 'smooth, t = 0.300']
    """

    def __init__(self, left: Result, right: Result, dpi: float = 60):
        _check_pair(left, right)
        self.runs = (left, right)
        fig = Figure(figsize=(10, 6.4), dpi=dpi)
        gs = fig.add_gridspec(2, 2, height_ratios=[3.4, 1], left=0.06, right=0.98, top=0.95,
                              bottom=0.09, hspace=0.2, wspace=0.05)
        self.figure = fig
        self.axes = [fig.add_subplot(gs[0, 0], projection="3d"),
                     fig.add_subplot(gs[0, 1], projection="3d"), fig.add_subplot(gs[1, :])]
        self.arms, self._points, self._lines, self._trails = [], [], [], []
        for ax, r in zip(self.axes[:2], self.runs, strict=True):
            task = _clearance_task(r)
            arm = r.scenario.mechanism.arm
            home = arm_home_points(arm)
            tool, point = _paths(r, task)
            lines = arm_polylines(arm, r.arm_q, home)
            self._lines.append(lines)
            self._points.append(point)
            _draw_scene(ax, r.scenario.clearance_limit, task, tool, point[:0])
            (trail,) = ax.plot([], [], [], color="#e67e22", lw=1.5)
            style = METHOD_STYLE.get(r.method, {"color": "k"})
            (chain,) = ax.plot([], [], [], "-o", color=style["color"], lw=3, ms=4, gid="arm")
            self.arms.append(chain)
            self._trails.append(trail)
            lim = r.scenario.clearance_limit
            _cube_limits(ax, np.vstack([tool, point, lines.reshape(-1, 3)[::7],
                                        task.centre - task.radius - lim,
                                        task.centre + task.radius + lim]))
            ax.view_init(elev=18.0, azim=-50.0)
        self.cursor = clearance_panel(self.axes[2], self.runs,
                                      [r.task_value for r in self.runs],
                                      left.scenario.clearance_limit,
                                      f"{left.scenario.task} (m)")

    def update(self, k: int) -> list:
        """Draw both runs at sample ``k``; returns the artists that changed.

        Examples
        --------
        >>> from p3rlib.arms import panda_example, simulate_arm
        >>> r = simulate_arm(panda_example(dt=0.01), "abrupt")
        >>> ArmPair3D(r, r).update(101)
        Traceback (most recent call last):
        ...
        ValueError: sample index must be in [0, 100], got 101
        """
        k = sample_index(k, len(self.runs[0].t))
        for i, r in enumerate(self.runs):
            line, trail = self._lines[i][k], self._points[i][: k + 1]
            self.arms[i].set_data_3d(line[:, 0], line[:, 1], line[:, 2])
            self._trails[i].set_data_3d(trail[:, 0], trail[:, 1], trail[:, 2])
            cond = str(r.condition[k])
            self.axes[i].set_title(f"{r.method}, t = {r.t[k]:.3f} s, {cond.replace('_', ' ')}, "
                                   f"clearance {r.task_value[k]:.4f} m", fontsize=9)
        self.cursor.set_xdata([self.runs[0].t[k]] * 2)
        return [*self.arms, *self._trails, self.cursor]


def arm_animation(abrupt: Result, smooth: Result, frames=None, fps: float = 6,
                  dpi: float = 60, embed_limit_mb: float = 20.0) -> str:
    """Both runs side by side in 3-D (:class:`ArmPair3D`) as a self-contained HTML animation.

    The frames are PNGs inside the page (``FuncAnimation.to_jshtml``), the player's
    icons are plain characters (no network), and the page's ``<img>`` already shows
    the frame of the abrupt run's first switch, so a viewer that runs no scripts
    still shows the arm (as :func:`~p3rlib.viz.animation.side_by_side_animation`).

    Parameters
    ----------
    abrupt, smooth : Result
        Drawn left and right; one time grid.
    frames : sequence of int, optional
        Sample indices; default :data:`ARM_FRAMES` evenly spaced samples plus every
        change of condition (:func:`~p3rlib.viz.animation.animation_frames`; 4 frames
        under ``P3RLIB_TEST_MODE``).
    fps, dpi, embed_limit_mb : float
        Player speed, frame resolution, and the largest HTML allowed (MB).

    Returns
    -------
    str
        HTML; show it with ``IPython.display.HTML``.

    Raises
    ------
    ValueError
        A bad frame index or parameter, or frames that do not fit in ``embed_limit_mb``.

    Examples
    --------
    >>> from p3rlib.arms import panda_example, simulate_arm
    >>> a, s = (simulate_arm(panda_example(dt=0.01), m) for m in ("abrupt", "smooth"))
    >>> from p3rlib.viz.animation import html_frame_count
    >>> html = arm_animation(a, s, frames=[0, 50, 100])
    >>> html_frame_count(html), "font-awesome" in html, 'alt="animation frame"' in html
    (3, False, True)
    """
    _check_pair(abrupt, smooth)
    if frames is None:
        from .widgets import test_mode

        frames = animation_frames(abrupt, smooth, count=None if test_mode() else ARM_FRAMES)
    return pair_animation(lambda d: ArmPair3D(abrupt, smooth, dpi=d), frames,
                          abrupt.condition, fps, dpi, embed_limit_mb)


# -- the obstacle moved: notebook 10's widget -------------------------------------------------

_AXES = {"x": 0, "y": 1, "z": 2}


def _obstacle_scenario(offset: float, axis: str, dt: float):
    """The Panda example with its sphere moved by ``offset`` along ``axis``
    (:func:`~p3rlib.studies.arm_sweep.panda_obstacle`'s scenario)."""
    return panda_obstacle(dt)(np.eye(3)[_AXES[axis]] * offset)


@lru_cache(maxsize=32)
def _obstacle_runs(offset: float, axis: str, dt: float):
    sc = _obstacle_scenario(offset, axis, dt)
    return tuple(simulate_arm(sc, m) for m in ("abrupt", "smooth"))


def panda_obstacle_runs(offset: float = 0.0, axis: str = "y", dt: float = 0.001):
    """The abrupt and the smooth run of the Panda example with its sphere moved (cached).

    Parameters
    ----------
    offset : float
        How far the sphere's centre moves from :func:`~p3rlib.arms.examples.panda_layout`'s
        along ``axis`` (m).
    axis : {"x", "y", "z"}
    dt : float
        Time step (s).

    Returns
    -------
    (Result, Result)
        Abrupt, smooth; the same objects for the same arguments (an ``lru_cache`` of 32).

    Raises
    ------
    ValueError
        A bad argument, or a scenario that cannot run (the message says why).

    Examples
    --------
    >>> a, s = panda_obstacle_runs(0.05, "y")       # 5 cm further along y: no switch
    >>> [name for _, name in s.events()], panda_obstacle_runs(0.05, "y")[1] is s
    (['monitoring'], True)
    """
    return _obstacle_runs(*_obstacle_args(offset, axis, dt))


def _obstacle_args(offset=0.0, axis="y", dt=0.001) -> tuple[float, str, float]:
    if not isinstance(axis, str) or axis not in _AXES:
        raise ValueError(f"axis must be one of {list(_AXES)}, got {axis!r}")
    off = check_scalar(offset, "offset", expected="a finite length in m")
    step = check_scalar(dt, "dt", positive=True, expected="a positive time step in s")
    if step < MIN_DT:
        raise ValueError(f"dt must be at least {MIN_DT} s, got {dt!r}")
    return round(off, 9) + 0.0, axis, step   # + 0.0: -0.0 is the same position as 0.0


@dataclass(frozen=True)
class _Trace:
    """What the clearance panel draws of one run: its method, times, conditions, clearance.

    The conditions are kept as codes (:data:`~p3rlib.arms.switching.CONDITIONS`), so a
    table of many positions stays small; ``condition`` gives them back as names.
    """

    method: str
    t: np.ndarray
    codes: np.ndarray
    task_value: np.ndarray

    @classmethod
    def of(cls, r: Result) -> _Trace:
        codes = (r.condition[:, None] == np.asarray(sw.CONDITIONS)).argmax(axis=1)
        return cls(r.method, r.t, codes.astype(np.uint8), r.task_value)

    @property
    def condition(self) -> np.ndarray:
        return np.asarray(sw.CONDITIONS)[self.codes]


@dataclass(frozen=True)
class _ObstacleView:
    """Everything :func:`panda_obstacle_figure` draws for one position of the sphere.

    Made from the two runs (:func:`_view_of`), or from the one-line reason a position
    cannot run (``failure``, and every other field ``None``).
    """

    title: str
    failure: str | None = None
    abrupt: _Trace | None = None
    smooth: _Trace | None = None
    task: ClearanceTask | None = None
    limit: float | None = None
    tool: np.ndarray | None = None
    point: np.ndarray | None = None
    line: np.ndarray | None = None
    line_label: str = ""


def _view_of(args, abrupt: Result, smooth: Result) -> _ObstacleView:
    offset, axis, _ = args
    task = _clearance_task(smooth)
    k = int(np.argmin(smooth.task_value))
    tool, point = _paths(smooth, task)
    lim = smooth.scenario.clearance_limit
    closest = f"closest approach {smooth.task_value.min():.4f} m"
    events = smooth.events()[1:]
    if not events:
        title = (f"no collision episode: {closest} (limit {lim:g} m), "
                 f"sphere moved {offset:+.3f} m along {axis}")
    else:
        times = ", ".join(f"{n.replace('_', ' ')} {t:.3f} s" for t, n in events)
        title = f"smooth: {times}; {closest}\nsphere moved {offset:+.3f} m along {axis}"
    return _ObstacleView(title, None, _Trace.of(abrupt), _Trace.of(smooth), task, lim, tool,
                         point, arm_polyline(task.arm, smooth.arm_q[k]),
                         f"smooth, t = {smooth.t[k]:.3f} s")


def _failed_view(error: Exception) -> _ObstacleView:
    text = str(error).splitlines()[0] if str(error) else type(error).__name__
    return _ObstacleView(f"cannot simulate: {text}", failure=text)


#: Drawn positions kept (:func:`_obstacle_view`), oldest dropped first; a view is about
#: 80 kB (the paths and the clearances, not the runs).
_VIEW_CACHE_SIZE = 512
_VIEWS: OrderedDict = OrderedDict()


def _keep_view(args, view: _ObstacleView) -> _ObstacleView:
    _VIEWS[args] = view
    _VIEWS.move_to_end(args)
    while len(_VIEWS) > _VIEW_CACHE_SIZE:
        _VIEWS.popitem(last=False)
    return view


def _obstacle_view(args) -> _ObstacleView:
    """The view of one position: from the table, else from the two serial runs (kept)."""
    view = _VIEWS.get(args)
    if view is not None:
        _VIEWS.move_to_end(args)
        return view
    try:
        abrupt, smooth = _obstacle_runs(*args)
    except ValueError as e:                       # a scenario that cannot run: one line
        return _keep_view(args, _failed_view(e))
    return _keep_view(args, _view_of(args, abrupt, smooth))


class Prefetched(NamedTuple):
    """What :func:`prefetch_panda_obstacle` did with each position: ``ran`` (both methods,
    batched), ``kept`` (drawn or run before: nothing to do), ``refused`` (no scenario can
    be made there, the start already inside the limit, say: nothing can run, and the
    figure names the reason).

    Examples
    --------
    >>> done = Prefetched(ran=73, kept=1, refused=4)
    >>> sum(done), done.refused
    (78, 4)
    """

    ran: int
    kept: int
    refused: int


def prefetch_panda_obstacle(offsets, axes=("x", "y", "z"), dt: float = 0.001,
                            progress: bool = False) -> Prefetched:
    """Run every position of the sphere a widget can reach at once, for
    :func:`panda_obstacle_figure` to draw without simulating.

    Each offset along each axis is a position; those not drawn before are run, abrupt
    and smooth, by the batched engine (:func:`~p3rlib.arms.batch.simulate_arm_batch`,
    the serial loop's numbers to round-off), and what the figure shows of them (the
    paths, the clearances, the conditions: not the runs) is kept. A slider move then
    costs only the drawing. The offsets of a slider are
    :func:`~p3rlib.viz.widgets.control_values` of it.

    Parameters
    ----------
    offsets : sequence of float
        Offsets of the sphere's centre (m).
    axes : sequence of {"x", "y", "z"}
        The axes the offsets are taken along (each offset along each axis).
    dt : float
        Time step (s).
    progress : bool
        Show a tqdm bar over the runs.

    Returns
    -------
    Prefetched
        How many positions ran, were kept from before, were refused.

    Raises
    ------
    ValueError
        A bad offset, axis, ``dt`` or ``progress`` (as :func:`panda_obstacle_figure`), or
        more positions than are kept (512), checked before anything runs.

    Examples
    --------
    >>> prefetch_panda_obstacle([0.04, 0.05, -0.15], ["y"], dt=0.008)
    Prefetched(ran=2, kept=0, refused=1)
    >>> prefetch_panda_obstacle([0.05], ["y"], dt=0.008)   # kept: nothing runs
    Prefetched(ran=0, kept=1, refused=0)
    >>> panda_obstacle_figure(0.05, "y", 0.008).get_suptitle()[:20]
    'no collision episode'
    """
    if isinstance(axes, str) or not hasattr(axes, "__iter__"):
        raise ValueError(f"axes must be a sequence of 'x', 'y', 'z', got {axes!r}")
    if isinstance(offsets, (str, bytes)) or not hasattr(offsets, "__iter__") \
            or np.ndim(offsets) == 0:
        raise ValueError(f"offsets must be a sequence of offsets in m, got {offsets!r}")
    if not isinstance(progress, (bool, np.bool_)):
        raise ValueError(f"progress must be True or False, got {progress!r}")
    wanted = list(dict.fromkeys(_obstacle_args(o, a, dt) for a in list(axes)
                                for o in list(offsets)))
    if len(wanted) > _VIEW_CACHE_SIZE:
        raise ValueError(f"{len(wanted)} positions asked for: at most {_VIEW_CACHE_SIZE} are "
                         f"kept, so prefetch at most that many at once")
    todo, scenarios = [], []
    kept = refused = 0
    for args in wanted:
        if args in _VIEWS:
            kept += 1
            continue
        try:
            sc = _obstacle_scenario(*args)
        except ValueError as e:                   # e.g. the start already inside the limit
            _keep_view(args, _failed_view(e))
            refused += 1
            continue
        todo.append(args)
        scenarios.append(sc)
    done = Prefetched(len(todo), kept, refused)
    if not todo:
        return done
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=2 * len(scenarios), desc="sphere positions", unit="run", leave=False)
    try:
        update = None if bar is None else bar.update
        runs = {m: simulate_arm_batch(scenarios, m, progress=update)
                for m in ("abrupt", "smooth")}
    finally:
        if bar is not None:
            bar.close()
    for args, abrupt, smooth in zip(todo, runs["abrupt"], runs["smooth"], strict=True):
        failed = next((r for r in (abrupt, smooth) if isinstance(r, Exception)), None)
        _keep_view(args, _failed_view(failed) if failed is not None
                   else _view_of(args, abrupt, smooth))
    return done


def _obstacle_axes(fig: Figure) -> tuple:
    gs = fig.add_gridspec(1, 2, width_ratios=[1.0, 1.3], left=0.0, right=0.985, top=0.86,
                          bottom=0.11, wspace=0.2)
    return fig.add_subplot(gs[0, 0], projection="3d"), fig.add_subplot(gs[0, 1])


def _fill_obstacle(axes, offset: float = 0.0, axis: str = "y", dt: float = 0.001) -> None:
    ax, tx = axes
    view = _obstacle_view(_obstacle_args(offset, axis, dt))   # bad arguments raise
    ax.figure.suptitle(view.title, fontsize=10)
    for a in axes:                                # nothing to draw: the title says why
        a.set_visible(view.failure is None)
    if view.failure is not None:
        return
    smooth, abrupt, task, lim = view.smooth, view.abrupt, view.task, view.limit
    _draw_scene(ax, lim, task, view.tool, view.point)
    line = view.line
    ax.plot(line[:, 0], line[:, 1], line[:, 2], "-o", color=METHOD_STYLE["smooth"]["color"],
            lw=2.4, ms=3, gid="arm", label=view.line_label)
    _cube_limits(ax, np.vstack([view.tool, view.point, line, task.centre - task.radius - lim,
                                task.centre + task.radius + lim]))
    ax.view_init(elev=18.0, azim=-50.0)
    ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    shade_conditions(tx, smooth)
    mark_abrupt_avoidance(tx, abrupt)
    for r in (abrupt, smooth):
        tx.plot(r.t, r.task_value, **METHOD_STYLE[r.method])
    tx.axhline(lim, color="k", lw=0.9, ls=":", label=f"limit {lim:g} m", gid="limit")
    tx.set_xlabel("t (s)")
    tx.set_ylabel("clearance (m)")
    tx.set_xlim(smooth.t[0], smooth.t[-1])
    tx.grid(alpha=0.3)
    tx.legend(loc="upper right", fontsize=7)


def _obstacle_drawing() -> Drawing:
    return _Refilled((11, 4.6), _obstacle_axes, _fill_obstacle, check=_obstacle_args)


@_drawn_by(_obstacle_drawing)
def panda_obstacle_figure(offset: float = 0.0, axis: str = "y", dt: float = 0.001) -> Figure:
    """The Panda example with its sphere moved along ``axis`` by ``offset``, re-simulated.

    Left: the smooth run in 3-D at its closest approach (:func:`arm_figure_3d`'s
    drawing). Right: the clearance of both runs against time with the limit
    (:func:`clearance_figure`'s drawing). The title gives the smooth run's switching
    times and closest approach; when nothing switches it starts with ``no collision
    episode``, and a scenario that cannot run gives a one-line ``cannot simulate: ...``
    instead of an error.

    A position is simulated the first time it is drawn (:func:`panda_obstacle_runs`),
    unless :func:`prefetch_panda_obstacle` has run it already; what the figure shows
    of it is kept for the next time. The figure is drawn by a kept drawing
    (``panda_obstacle_figure.drawing()``: fixed axes, refilled), so a
    :class:`~p3rlib.viz.widgets.LiveFigure` redraws one figure in place.

    Parameters
    ----------
    offset, axis, dt
        As :func:`panda_obstacle_runs`.

    Returns
    -------
    Figure

    Examples
    --------
    >>> fig = panda_obstacle_figure(0.05, "y")
    >>> fig.get_suptitle()[:41]
    'no collision episode: closest approach 0.'
    >>> panda_obstacle_figure(-0.15, "y").get_suptitle()[:47]
    'cannot simulate: the start is already inside th'
    """
    return _obstacle_drawing().update(offset=offset, axis=axis, dt=dt)


# -- a sweep over obstacle positions (p3rlib.studies.arm_sweep) -------------------------------

def _sweep_plane(sweep) -> tuple[tuple[int, int], tuple[np.ndarray, np.ndarray], tuple]:
    """The two grid axes a sweep varies, their offsets (cm) and the index of the plane."""
    shape = sweep.shape
    varied = [i for i, n in enumerate(shape) if n > 1]
    if len(shape) == 2 and len(varied) < 2:
        varied = [0, 1]
    if len(varied) != 2:
        raise ValueError(f"the sweep's grid must vary along exactly two axes to be drawn as a "
                         f"map, got shape {shape}")
    i, j = varied
    cut = tuple(slice(None) if a in varied else 0 for a in range(len(shape)))
    off = sweep.offsets[cut]
    return (i, j), (off[:, 0, i] * 100, off[0, :, j] * 100), cut


def obstacle_sweep_figure(abrupt, smooth) -> Figure:
    """Maps of :func:`~p3rlib.studies.arm_sweep.obstacle_sweep`: the velocity jump, abrupt
    against smooth, over the obstacle's offsets.

    Each panel colours a grid cell by :func:`~p3rlib.studies.arm_sweep.switch_jump`
    of its run (the largest change of an arm joint's rate over the step into a
    switch), on one logarithmic scale for both panels, so the orders of magnitude
    between the two methods show as colour. White cells did not switch (the sphere
    is out of the elbow's way); grey cells are runs that raised, a start inside the
    limit for instance (their messages are in ``failures``).

    Parameters
    ----------
    abrupt, smooth : ObstacleSweep
        The same grid run with each method; it must vary along two axes.

    Returns
    -------
    Figure

    Examples
    --------
    >>> from p3rlib.studies.arm_sweep import obstacle_sweep, offset_grid, panda_obstacle
    >>> g = offset_grid([0.0], [-0.01, 0.01], [-0.01, 0.01])
    >>> a, s = (obstacle_sweep(panda_obstacle(dt=0.002), g, m) for m in ("abrupt", "smooth"))
    >>> fig = obstacle_sweep_figure(a, s)
    >>> fig.axes[0].get_xlabel(), fig.axes[0].get_title()
    ('sphere offset along y (cm)', 'abrupt')
    """
    from matplotlib.colors import LogNorm

    for name, s in (("abrupt", abrupt), ("smooth", smooth)):
        if not hasattr(s, "jump") or not hasattr(s, "offsets"):
            raise ValueError(f"{name} must be an ObstacleSweep, got {type(s).__name__}")
    for name, s in (("abrupt", abrupt), ("smooth", smooth)):
        if s.method != name:
            raise ValueError(f"{name} must be a sweep of the {name} method, got one of "
                             f"{s.method!r}")
    if abrupt.shape != smooth.shape or not np.array_equal(abrupt.offsets, smooth.offsets):
        raise ValueError("abrupt and smooth must be sweeps of the same grid of offsets")
    (i, j), (x, y), cut = _sweep_plane(abrupt)
    names = "xyz" if abrupt.offsets.shape[-1] == 3 else "xy"
    values = np.concatenate([abrupt.jump[cut].ravel(), smooth.jump[cut].ravel()])
    finite = values[np.isfinite(values) & (values > 0)]
    norm = LogNorm(vmin=finite.min(), vmax=finite.max()) if finite.size else None
    fig = Figure(figsize=(11, 4.4), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    mesh = None
    for ax, s in zip(axes, (abrupt, smooth), strict=True):
        jump = s.jump[cut]
        failed = np.zeros(jump.shape, dtype=bool)
        for idx in s.failures:
            if all(c == slice(None) or idx[a] == 0 for a, c in enumerate(cut)):
                failed[idx[i], idx[j]] = True
        ax.set_facecolor("white")
        ax.pcolormesh(x, y, np.ma.masked_where(~failed, failed.astype(float)).T,
                      cmap="Greys", vmin=0.0, vmax=2.0, shading="nearest")
        mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(np.where(jump > 0, jump, np.nan)).T,
                             norm=norm, cmap="magma", shading="nearest")
        ax.set_title(s.method)
        ax.set_xlabel(f"sphere offset along {names[i]} (cm)")
    axes[0].set_ylabel(f"sphere offset along {names[j]} (cm)")
    if mesh is not None and finite.size:
        fig.colorbar(mesh, ax=list(axes), label="largest joint-rate change at a switch (rad/s)")
    axes[1].legend(handles=[Patch(facecolor="white", edgecolor="0.5", label="no switch"),
                            Patch(facecolor="#808080", label="no run (see failures)")],
                   loc="upper right", fontsize="small", framealpha=0.9)
    fig.suptitle(f"{abrupt.runs} positions of the sphere: the velocity jump at the switches")
    return fig
