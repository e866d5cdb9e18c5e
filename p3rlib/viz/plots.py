"""Figures in one shared style: Figures 3 to 6 of the paper, the robot, and helpers.

Every axis is labelled with its unit, and the conditions of the smooth run are
shaded with the same colours everywhere (:data:`CONDITION_COLORS`). Functions
return a :class:`matplotlib.figure.Figure` and never call ``plt.show``.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Patch

from ..p3r import switching as sw
from ..p3r.robot import JOINTS
from ..p3r.simulation import Result, robot_of

__all__ = [
    "sample_index",
    "CONDITION_COLORS",
    "METHOD_STYLE",
    "UNITS",
    "shade_conditions",
    "mark_abrupt_avoidance",
    "abrupt_band_handle",
    "ABRUPT_BAND",
    "joint_figure",
    "figure3_positions",
    "figure4_velocities",
    "figure5_accelerations",
    "figure6_pr",
    "draw_robot",
    "set_workspace_limits",
    "robot_figure",
    "graph_figure",
    "circuit_links",
    "circuit_sense",
    "sweep_figure",
]

#: Background colour of each condition, shared by every figure.
CONDITION_COLORS = {
    sw.MONITORING: "#ffffff",
    sw.INPUT_TRANSITION: "#fde7c4",
    sw.AVOID_COLLISION: "#f8c9c4",
    sw.OUTPUT_TRANSITION: "#d5e8f7",
}
#: Line style of each method.
METHOD_STYLE = {
    "abrupt": {"color": "#c0392b", "ls": "--", "lw": 1.3, "label": "abrupt switching"},
    "smooth": {"color": "#1f4e79", "ls": "-", "lw": 1.6, "label": "smooth switching"},
}
_PRISMATIC = {"A", "pr", "px", "py"}
#: Units of q, qd and qdd per joint kind.
UNITS = {True: ("m", "m/s", "m/s$^2$"), False: ("rad", "rad/s", "rad/s$^2$")}
_KIND = {"q": (0, "position"), "qd": (1, "velocity"), "qdd": (2, "acceleration")}


def _condition_spans(result: Result) -> list[tuple[str, float, float]]:
    """``(condition, t_start, t_end)`` of each stretch of one condition in a run."""
    t, c = result.t, result.condition
    edges = [0] + [i for i in range(1, len(c)) if c[i] != c[i - 1]] + [len(c) - 1]
    return [(str(c[a]), float(t[a]), float(t[b]))
            for a, b in zip(edges[:-1], edges[1:], strict=True)]


def sample_index(k, n: int) -> int:
    """``k`` as a sample index of a run of ``n`` samples, or a ``ValueError`` saying the range.

    Examples
    --------
    >>> sample_index(3, 10)
    3
    >>> sample_index(10, 10)
    Traceback (most recent call last):
    ...
    ValueError: sample index must be in [0, 9], got 10
    """
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < n:
        raise ValueError(f"sample index must be in [0, {n - 1}], got {k!r}")
    return int(k)


def shade_conditions(ax, result: Result, legend: bool = False) -> None:
    """Shade the time axis of ``ax`` by the condition of ``result`` at each sample.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from p3rlib.p3r.simulation import simulate
    >>> ax = Figure().subplots()
    >>> shade_conditions(ax, simulate(method="smooth"))
    >>> len(ax.patches)   # input transition, avoid collision, output transition
    3
    """
    for name, t0, t1 in _condition_spans(result):
        if name != sw.MONITORING:
            ax.axvspan(t0, t1, color=CONDITION_COLORS[name], lw=0, zorder=0)
    if legend:
        handles = [Patch(color=CONDITION_COLORS[k], label=k.replace("_", " "))
                   for k in sw.CONDITIONS[1:]]
        ax.legend(handles=handles, loc="upper right", fontsize=7, frameon=False)


#: Height of the strip (a fraction of the axes, at the top) that marks the abrupt run's
#: avoid-collision interval, and its hatch.
ABRUPT_BAND = {"ymin": 0.93, "ymax": 1.0, "hatch": "////"}


def mark_abrupt_avoidance(ax, result: Result) -> int:
    """Mark the avoid-collision intervals of an abrupt ``result`` as a hatched strip.

    The background shading shows one run's conditions (the smooth run's); the
    abrupt run switches at other instants, so its avoid-collision interval is drawn
    as a hatched strip along the top of the axes, in the abrupt run's colour.
    Returns the number of intervals marked.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from p3rlib.p3r.simulation import simulate
    >>> ax = Figure().subplots()
    >>> mark_abrupt_avoidance(ax, simulate(method="abrupt"))
    1
    """
    n = 0
    for name, t0, t1 in _condition_spans(result):
        if name == sw.AVOID_COLLISION:
            ax.axvspan(t0, t1, ymin=ABRUPT_BAND["ymin"], ymax=ABRUPT_BAND["ymax"],
                       facecolor="none", edgecolor=METHOD_STYLE["abrupt"]["color"],
                       hatch=ABRUPT_BAND["hatch"], lw=0.8, zorder=1)
            n += 1
    return n


def abrupt_band_handle() -> Patch:
    """The legend entry of :func:`mark_abrupt_avoidance`'s hatched band.

    Examples
    --------
    >>> abrupt_band_handle().get_label()
    'avoid collision (abrupt)'
    """
    return Patch(facecolor="none", edgecolor=METHOD_STYLE["abrupt"]["color"],
                 hatch=ABRUPT_BAND["hatch"], label="avoid collision (abrupt)")


def axis_label(joint: str, kind: str) -> str:
    i, word = _KIND[kind]
    sym = {"q": "q", "qd": r"\dot q", "qdd": r"\ddot q"}[kind]
    return f"${sym}_{{{joint}}}$ ({UNITS[joint in _PRISMATIC][i]})"


def joint_figure(results: list[Result], joints, kind: str = "q", shade: Result | None = None,
                 clip_to: str | None = None, title: str = "") -> Figure:
    """Curves of one quantity for several joints, one panel each, all runs overlaid.

    Parameters
    ----------
    results : list of Result
        Runs to overlay (styled by their ``method``).
    joints : sequence of str
        Joint names from :data:`p3rlib.p3r.robot.JOINTS`.
    kind : {"q", "qd", "qdd"}
    shade : Result, optional
        Run whose conditions shade the background (default: the last smooth run).
    clip_to : str, optional
        Method whose range sets the y limits; curves of the others that leave the
        range are clipped and their peak is written in the panel.
    title : str

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> fig = joint_figure([simulate(method="smooth")], ["A", "pr"], "qd")
    >>> print(*[a.get_ylabel() for a in fig.axes[:2]], sep=", ")
    $\\dot q_{A}$ (m/s), $\\dot q_{pr}$ (m/s)
    """
    if kind not in _KIND:
        raise ValueError(f"kind must be 'q', 'qd' or 'qdd', got {kind!r}")
    joints = list(joints)
    for j in joints:
        if j not in JOINTS:
            raise ValueError(f"unknown joint {j!r}; joints are {list(JOINTS)}")
    shade = shade or next((r for r in reversed(results) if r.method == "smooth"), results[-1])
    ncols = 2 if len(joints) > 1 else 1
    nrows = int(np.ceil(len(joints) / ncols))
    fig = Figure(figsize=(9, 2.6 * nrows + 0.6), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    abrupt = [r for r in results if r.method == "abrupt" and r is not shade]
    for ax, j in zip(axes, joints, strict=False):
        shade_conditions(ax, shade)
        for r in abrupt:
            mark_abrupt_avoidance(ax, r)
        lim = None
        for r in results:
            y = r.column(j, kind)
            ax.plot(r.t, y, **METHOD_STYLE[r.method])
            if r.method == clip_to:
                lo, hi = float(y.min()), float(y.max())
                pad = 0.15 * (hi - lo or 1.0)
                lim = (lo - pad, hi + pad)
        if lim is not None:
            ax.set_ylim(*lim)
            for r in results:
                y = r.column(j, kind)
                if r.method != clip_to and (y.max() > lim[1] or y.min() < lim[0]):
                    i = int(np.argmax(np.abs(y)))
                    unit = UNITS[j in _PRISMATIC][_KIND[kind][0]]
                    ax.annotate(f"{r.method} peak {y[i]:.4g} {unit} at {r.t[i]:.3f} s "
                                f"(off scale)", xy=(0.02, 0.91), xycoords="axes fraction",
                                fontsize=7, color=METHOD_STYLE[r.method]["color"], va="top",
                                bbox={"boxstyle": "round,pad=0.2", "fc": "white",
                                      "ec": "none", "alpha": 0.85}, zorder=5)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(axis_label(j, kind))
        ax.set_xlim(shade.t[0], shade.t[-1])
        ax.grid(alpha=0.3)
    for ax in axes[len(joints):]:
        ax.set_visible(False)
    handles, labels = axes[0].get_legend_handles_labels()
    handles += [Patch(color=CONDITION_COLORS[k], label=k.replace("_", " "))
                for k in sw.CONDITIONS[1:]]
    if abrupt:
        handles.append(abrupt_band_handle())
    fig.legend(handles=handles, loc="outside lower center", ncol=4 if abrupt else 5,
               fontsize=8, frameon=False)
    if title:
        fig.suptitle(title)
    return fig


def figure3_positions(abrupt: Result, smooth: Result) -> Figure:
    """Figure 3: positions of joints A, B, C, D, abrupt against smooth.

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> fig = figure3_positions(simulate(method="abrupt"), simulate(method="smooth"))
    >>> fig.axes[0].get_ylabel()
    '$q_{A}$ (m)'
    """
    return joint_figure([abrupt, smooth], "ABCD", "q", shade=smooth,
                        title="Figure 3: joint positions")


def figure4_velocities(abrupt: Result, smooth: Result) -> Figure:
    """Figure 4: velocities of joints A, B, C, D (abrupt jumps are clipped and labelled).

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> fig = figure4_velocities(simulate(method="abrupt"), simulate(method="smooth"))
    >>> print(fig.axes[1].get_ylabel())
    $\\dot q_{B}$ (rad/s)
    """
    return joint_figure([abrupt, smooth], "ABCD", "qd", shade=smooth, clip_to="smooth",
                        title="Figure 4: joint velocities")


def figure5_accelerations(abrupt: Result, smooth: Result) -> Figure:
    """Figure 5: accelerations of joints A, B, C, D (abrupt peaks clipped and labelled).

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> fig = figure5_accelerations(simulate(method="abrupt"), simulate(method="smooth"))
    >>> "off scale" in fig.axes[0].texts[0].get_text()
    True
    """
    return joint_figure([abrupt, smooth], "ABCD", "qdd", shade=smooth, clip_to="smooth",
                        title="Figure 5: joint accelerations")


def figure6_pr(abrupt: Result, smooth: Result) -> Figure:
    """Figure 6: position, velocity and acceleration of the virtual joint pr.

    The transition segments of the smooth run (quintic in, quartic out) are drawn
    thicker; the abrupt acceleration peak is off scale and written in the panel.

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> fig = figure6_pr(simulate(method="abrupt"), simulate(method="smooth"))
    >>> print(*[a.get_ylabel() for a in fig.axes], sep=", ")
    $q_{pr}$ (m), $\\dot q_{pr}$ (m/s), $\\ddot q_{pr}$ (m/s$^2$)
    """
    fig = Figure(figsize=(8, 8.6), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for ax, kind in zip(axes, ("q", "qd", "qdd"), strict=True):
        shade_conditions(ax, smooth)
        mark_abrupt_avoidance(ax, abrupt)
        for r in (abrupt, smooth):
            ax.plot(r.t, r.column("pr", kind), **METHOD_STYLE[r.method])
        y = smooth.column("pr", kind)
        for cond, name, color, ls in ((sw.INPUT_TRANSITION, "quintic (input)", "#e67e22", "-"),
                                      (sw.OUTPUT_TRANSITION, "quartic (output)", "#8e44ad",
                                       "-")):
            m = smooth.condition == cond
            if m.any():
                ax.plot(np.where(m, smooth.t, np.nan), np.where(m, y, np.nan), color=color,
                        ls=ls, lw=3.2, alpha=0.8, label=f"{name} segment", zorder=3)
        ax.set_ylabel(axis_label("pr", kind))
        ax.grid(alpha=0.3)
    lim = smooth.scenario.clearance_limit
    axes[0].axhline(lim, color="k", lw=0.8, ls=":", label=f"clearance limit {lim:g} m")
    ys = smooth.column("pr", "qdd")
    pad = 0.15 * (ys.max() - ys.min() or 1.0)
    axes[2].set_ylim(ys.min() - pad, ys.max() + pad)
    ya = abrupt.column("pr", "qdd")
    i = int(np.argmax(np.abs(ya)))
    axes[2].annotate(f"abrupt peak {ya[i]:.4g} m/s$^2$ at {abrupt.t[i]:.3f} s (off scale)",
                     xy=(0.02, 0.91), xycoords="axes fraction", fontsize=8,
                     color=METHOD_STYLE["abrupt"]["color"], va="top",
                     bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none",
                           "alpha": 0.85}, zorder=5)
    axes[2].set_xlabel("t (s)")
    axes[0].set_xlim(smooth.t[0], smooth.t[-1])
    # one legend for the curves and one for the shading, both below the panels
    handles, labels = axes[0].get_legend_handles_labels()
    handles += [Patch(color=CONDITION_COLORS[k], label=k.replace("_", " "))
                for k in sw.CONDITIONS[1:]]
    handles.append(abrupt_band_handle())
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle("Figure 6: the virtual joint pr (clearance)")
    return fig


def draw_robot(ax, result: Result, k: int, trail: bool = True) -> None:
    """Draw the P3R at sample ``k`` of ``result`` with the obstacle and its limit circle.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from p3rlib.p3r.simulation import simulate
    >>> ax = Figure().subplots()
    >>> draw_robot(ax, simulate(method="smooth"), 400)
    >>> ax.get_title()[:20]
    'smooth, t = 0.400 s,'
    """
    k = sample_index(k, len(result.t))
    sc = result.scenario
    robot = robot_of(sc)
    q = result.q[k]
    pts = robot.points(q)
    o = sc.obstacle_center
    ax.add_patch(Circle(o, sc.obstacle_radius, color="#7f8c8d", alpha=0.6, lw=0))
    ax.add_patch(Circle(o, sc.obstacle_radius + sc.clearance_limit, fill=False, ls="--",
                        color="#7f8c8d", lw=1))
    ax.axhline(0.0, color="k", lw=2, alpha=0.5)
    if trail:
        tool = np.array([robot.points(x)["tool"] for x in result.q[: k + 1: 5]])
        ax.plot(tool[:, 0], tool[:, 1], color="#95a5a6", lw=1)
        elb = np.array([robot.points(x)["C"] for x in result.q[: k + 1: 5]])
        ax.plot(elb[:, 0], elb[:, 1], color="#e67e22", lw=1.5, label="elbow path")
    chain = np.array([pts["B"], pts["C"], pts["D"], pts["tool"]])
    ax.plot(chain[:, 0], chain[:, 1], "-o", color=METHOD_STYLE[result.method]["color"], lw=3,
            ms=5)
    ax.plot(*pts["B"], "s", color="k", ms=9)
    ax.plot([o[0], pts["C"][0]], [o[1], pts["C"][1]], ":", color="#e67e22", lw=1.2)
    sampled = [robot.points(x) for x in result.q[::10]]
    set_workspace_limits(ax, sc, [p[j] for p in sampled for j in ("B", "C", "D", "tool")])
    c = result.condition[k].replace("_", " ")
    ax.set_title(f"{result.method}, t = {result.t[k]:.3f} s, {c}, clearance "
                 f"{result.q[k, JOINTS.index('pr')]:.3f} m", fontsize=9)
    ax.set_facecolor(CONDITION_COLORS[result.condition[k]])


def set_workspace_limits(ax, scenario, points=()) -> None:
    """Equal-aspect axes (m) around the rail, the obstacle with its limit circle, and ``points``.

    The limits come from the scenario's geometry and the robot points given (for
    instance every joint of a run), with a margin of 5 % of the larger span, so
    they follow the scenario instead of the paper's numbers.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from p3rlib.p3r import Scenario
    >>> ax = Figure().subplots()
    >>> set_workspace_limits(ax, Scenario(), [(0.0, 0.0), (4.5, 0.9)])
    >>> lo, hi = ax.get_xlim()
    >>> bool(lo < 0.0 and hi > 4.5)
    True
    """
    o, r = scenario.obstacle_center, scenario.obstacle_radius + scenario.clearance_limit
    pts = np.array([*points, (o[0] - r, o[1] - r), (o[0] + r, o[1] + r)], dtype=float)
    pts = pts.reshape(-1, 2)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    lo[1], hi[1] = min(lo[1], 0.0), max(hi[1], 0.0)  # the rail y = 0 stays in view
    pad = 0.05 * float((hi - lo).max())
    ax.set_aspect("equal")
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def robot_figure(result: Result, k: int) -> Figure:
    """A figure of the robot at sample ``k`` (see :func:`draw_robot`).

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> robot_figure(simulate(method="abrupt"), 0).axes[0].get_xlabel()
    'x (m)'
    """
    fig = Figure(figsize=(6, 5), layout="constrained")
    draw_robot(fig.subplots(), result, k)
    return fig


def graph_figure(graph, positions=None, title: str = "", circuits=None,
                 link_labels=None) -> Figure:
    """Draw a mechanism graph: links as labelled nodes, joints as labelled arrows.

    An arrow goes from a joint's parent link to its child link (the joint moves
    the child relative to the parent, Sec. 3.4); prismatic joints are dashed.
    Arcs between the same two links are bent apart so that each stays visible.

    Parameters
    ----------
    graph : p3rlib.kinematics.graph.MechanismGraph
    positions : dict of str to (float, float), optional
        Where to draw each link; default: the links evenly on a circle, the base first.
    title : str
    circuits : sequence of p3rlib.kinematics.graph.Circuit, optional
        Circuits to mark: each gets a round arrow inside its loop showing the sense
        in which it is walked (see :func:`circuit_sense`), labelled with its name.
    link_labels : dict of str to str, optional
        Text to write on each link's node instead of its name (for instance the
        paper's link numbers); links left out keep their names.

    Returns
    -------
    Figure
        One axis; its texts are the link labels, then the joint names.

    Examples
    --------
    >>> from p3rlib.kinematics.graph import Joint, MechanismGraph
    >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "2"),
    ...                     Joint("c", "2", "0", kind="P")])
    >>> fig = graph_figure(g)
    >>> [t.get_text() for t in fig.axes[0].texts]
    ['0', '1', '2', 'a', 'b', 'c']
    """
    from matplotlib.patches import FancyArrowPatch

    links = list(graph.links)
    if positions is None:
        ang = np.pi / 2 + 2 * np.pi * np.arange(len(links)) / len(links)
        positions = {n: (np.cos(a), np.sin(a)) for n, a in zip(links, ang, strict=True)}
    missing = [n for n in links if n not in positions]
    if missing:
        raise ValueError(f"positions gives no place for links {missing}")
    labels = dict(link_labels or {})
    unknown = sorted(set(labels) - set(links))
    if unknown:
        raise ValueError(f"link_labels names links the graph does not have: {unknown}")
    P = {n: np.asarray(positions[n], dtype=float) for n in links}
    fig = Figure(figsize=(6, 5), layout="constrained")
    ax = fig.subplots()
    xy = np.array([P[n] for n in links])
    span = float(np.ptp(xy, axis=0).max()) or 1.0
    r = 0.06 * span  # node radius in data units
    for n in links:
        face = "#f8c9c4" if n == graph.base else "#d5e8f7"
        ax.add_patch(Circle(P[n], r, facecolor=face, edgecolor="k", zorder=3))
        text = str(labels.get(n, n))
        ax.text(*P[n], text, ha="center", va="center", fontsize=7 if len(text) > 3 else 9,
                zorder=4)
    seen: dict[frozenset, int] = {}
    for j in graph.joints:
        key = frozenset((j.parent, j.child))
        k = seen.get(key, 0)
        seen[key] = k + 1
        # same-direction arcs bend to alternate sides; the first pair is straight-ish
        rad = 0.0 if k == 0 else 0.25 * ((k + 1) // 2) * (1 if k % 2 else -1)
        if (j.parent, j.child) != tuple(sorted(key)):
            rad = -rad  # arcs are bent relative to a fixed orientation of the pair
        p1, p2 = P[j.parent], P[j.child]
        u = (p2 - p1) / (np.linalg.norm(p2 - p1) or 1.0)
        ax.add_patch(FancyArrowPatch(p1 + 1.1 * r * u, p2 - 1.15 * r * u,
                                     connectionstyle=f"arc3,rad={rad}", arrowstyle="-|>",
                                     mutation_scale=14, lw=1.4,
                                     ls="--" if j.kind == "P" else "-", color="#1f4e79",
                                     shrinkA=0, shrinkB=0, patchA=None, patchB=None,
                                     zorder=2))
        d = p2 - p1
        mid = (p1 + p2) / 2 + 0.5 * rad * np.array([d[1], -d[0]])
        ax.text(*mid, j.name, ha="center", va="center", fontsize=9, color="#c0392b",
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none"}, zorder=5)
    centre, half = (xy.max(axis=0) + xy.min(axis=0)) / 2, 0.5 * span + 0.15 * span
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_xlabel("links: nodes (base shaded red); joints: arrows parent -> child "
                  "(dashed: prismatic)", fontsize=8)
    for c in circuits or ():
        loop = np.array([P[n] for n in circuit_links(graph, c)])
        x, y = loop[:, 0], loop[:, 1]
        cross = x * np.roll(y, -1) - np.roll(x, -1) * y
        area = cross.sum() / 2
        # the area centroid sits inside a loop better than the mean of its corners
        centre = (np.array([((x + np.roll(x, -1)) * cross).sum(),
                            ((y + np.roll(y, -1)) * cross).sum()]) / (6 * area)
                  if abs(area) > 1e-12 else loop.mean(axis=0))
        radius = 0.07 * span
        sense = circuit_sense(graph, c, P)
        a0, a1 = (30.0, 330.0) if sense > 0 else (330.0, 30.0)
        ang = np.radians(np.linspace(a0, a1, 60))
        arc = centre + radius * np.column_stack([np.cos(ang), np.sin(ang)])
        ax.plot(arc[:-3, 0], arc[:-3, 1], color="#27ae60", lw=1.6, zorder=1)
        ax.annotate("", xy=arc[-1], xytext=arc[-4], zorder=1,
                    arrowprops={"arrowstyle": "-|>", "color": "#27ae60", "lw": 1.6})
        ax.text(*centre, c.name, ha="center", va="center", color="#27ae60", fontsize=10,
                fontweight="bold")
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def circuit_links(graph, circuit) -> list[str]:
    """Links a circuit visits, in the order it walks them (the start link once).

    Examples
    --------
    >>> from p3rlib.kinematics.graph import Joint, MechanismGraph
    >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "2"),
    ...                     Joint("c", "2", "0")])
    >>> circuit_links(g, g.circuit_from_walk("k", ["a", "b", "c"]))
    ['0', '1', '2']
    """
    out = []
    for name, sign in zip(circuit.joints, circuit.signs, strict=True):
        j = graph.joint(name)
        out.append(j.parent if sign > 0 else j.child)
    return out


def circuit_sense(graph, circuit, positions) -> int:
    """+1 if a circuit is walked counter-clockwise in a drawing, -1 if clockwise.

    The sign of the area of the polygon through the visited links' positions.

    Examples
    --------
    >>> from p3rlib.kinematics.graph import Joint, MechanismGraph
    >>> g = MechanismGraph([Joint("a", "0", "1"), Joint("b", "1", "2"),
    ...                     Joint("c", "2", "0")])
    >>> where = {"0": (0, 0), "1": (1, 0), "2": (0, 1)}
    >>> c = g.circuit_from_walk("k", ["a", "b", "c"])
    >>> circuit_sense(g, c, where), circuit_sense(g, c.reversed(), where)
    (1, -1)
    """
    xy = np.array([positions[n] for n in circuit_links(graph, circuit)], dtype=float)
    x, y = xy[:, 0], xy[:, 1]
    area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    if area == 0:
        raise ValueError(f"circuit {circuit.name!r} encloses no area in this drawing")
    return 1 if area > 0 else -1


def sweep_figure(result, joint: int = 0) -> Figure:
    """Heat maps of a :class:`~p3rlib.studies.SweepResult`: peak acceleration, clearance.

    Left: peak |qdd| of robot joint ``joint`` (0 = A, m/s^2; 1-3 = B, C, D, rad/s^2)
    on a log colour scale. Right: the minimum clearance, with the clearance limit
    drawn as a contour. The x axis is the measured approach rate of the clearance
    at detection; grey cells are runs that left the robot's reach.

    Examples
    --------
    >>> from p3rlib.studies.sensitivity import sweep
    >>> fig = sweep_figure(sweep(t_in=[0.2, 0.3], speed=[0.8, 1.0], workers=1,
    ...                          progress=False))
    >>> fig.axes[0].get_ylabel()
    'input transition t_in (s)'
    """
    from matplotlib.colors import LogNorm

    if not 0 <= joint < 4:
        raise ValueError(f"joint must be 0 (A), 1 (B), 2 (C) or 3 (D), got {joint}")
    name = "ABCD"[joint]
    unit = "m/s$^2$" if joint == 0 else "rad/s$^2$"
    x = np.nanmean(result.approach, axis=0)
    if np.isnan(x).any():  # a column with no detection: fall back to the speed factor
        x = result.speed * np.nanmean(result.approach / result.speed)
    fig = Figure(figsize=(11, 4.4), layout="constrained")
    ax, bx = fig.subplots(1, 2, sharey=True)
    peaks = result.peaks[:, :, joint]
    for a in (ax, bx):
        a.set_facecolor("#bdc3c7")
    finite = peaks[np.isfinite(peaks)]
    norm = LogNorm(vmin=finite.min(), vmax=finite.max()) if finite.size else None
    m = ax.pcolormesh(x, result.t_in, np.ma.masked_invalid(peaks), norm=norm,
                      cmap="magma", shading="nearest")
    fig.colorbar(m, ax=ax, label=f"peak $|\\ddot q_{name}|$ ({unit})")
    low = result.min_clearance
    m2 = bx.pcolormesh(x, result.t_in, np.ma.masked_invalid(low), cmap="viridis",
                       shading="nearest")
    fig.colorbar(m2, ax=bx, label="minimum clearance (m)")
    if np.isfinite(low).sum() > 3:
        cs = bx.contour(x, result.t_in, np.ma.masked_invalid(low),
                        levels=[result.clearance_limit], colors="w", linewidths=1.2)
        bx.clabel(cs, fmt="limit %.1f m", fontsize=7)
    for a in (ax, bx):
        a.set_xlabel("approach rate of the clearance at detection (m/s)")
    ax.set_ylabel("input transition t_in (s)")
    ax.set_title(f"smooth switching: peak acceleration of joint {name}", fontsize=10)
    bx.set_title("smooth switching: deepest clearance (grey: left the reach)", fontsize=10)
    return fig
