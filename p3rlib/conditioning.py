"""Where the two Davies models of the P3R lose rank (Sec. 6, Eq. 10 and 11).

Factoring the determinants of the secondary network matrices (see
:mod:`p3rlib.symbolic`) gives, at a closed configuration,

* ``det N_s1 = rho * (C - B) x (D - B)``: model 1 fails when carriage ``B``,
  elbow ``C`` and wrist ``D`` are collinear (``rho`` = centre-elbow distance > 0);
* ``det N_s2 = (x_B - x_C) * (D - C) x (O - C)``: model 2 fails when link B-C is
  vertical (the carriage then moves the elbow only to second order) or when the
  obstacle centre ``O``, the elbow and the wrist are collinear (the self-motion
  then moves the elbow tangentially to the clearance circle).

The functions here evaluate those factors and the condition numbers along a run.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from .p3r import P3R, closed_form_configuration
from .simulate import Result, robot_of

__all__ = ["singularity_factors", "model_conditions", "self_motion_scan",
           "conditioning_figure", "self_motion_figure"]


def _cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def singularity_factors(robot: P3R, q) -> dict[str, float]:
    """The closed-form factors of ``det N_s1`` and ``det N_s2`` at configuration ``q``.

    Returns
    -------
    dict
        ``bcd`` = (C - B) x (D - B) (m^2), ``rho`` = |C - O| (m), ``det1`` = rho * bcd,
        ``bc_dx`` = x_B - x_C (m), ``ocd`` = (D - C) x (O - C) (m^2),
        ``det2`` = bc_dx * ocd (both determinants in m^3), and the dimensionless
        ``ocd_sin`` (sine of the angle between C->D and C->O) and ``bc_cos`` (cosine
        of link B-C's angle to x).

    Examples
    --------
    >>> robot = P3R()
    >>> q = robot.configuration([2.1, np.pi / 2, -np.pi / 2, 0.0])   # B-C vertical
    >>> singularity_factors(robot, q)["det2"]
    0.0
    """
    p = robot.points(q)
    b, c, d = p["B"], p["C"], p["D"]
    o = np.asarray(robot.obstacle_center, dtype=float)
    bcd = _cross(c - b, d - b)
    rho = float(np.hypot(*(c - o)))
    ocd = _cross(d - c, o - c)
    bc_dx = float(b[0] - c[0])
    return {"bcd": bcd, "rho": rho, "det1": rho * bcd, "bc_dx": bc_dx, "ocd": ocd,
            "det2": bc_dx * ocd,
            "ocd_sin": ocd / (float(np.hypot(*(d - c))) * rho),
            "bc_cos": -bc_dx / float(np.hypot(*(c - b)))}


def model_conditions(result: Result) -> dict[str, np.ndarray]:
    """2-norm condition numbers of ``N_s`` of both models at every sample of a run.

    Returns
    -------
    dict
        ``t`` (s), ``cond1``, ``cond2`` (numpy.linalg.cond of N_s1, N_s2), and the
        factors ``ocd_sin`` and ``bc_cos`` of :func:`singularity_factors`, shape (n,).

    Examples
    --------
    >>> from p3rlib.simulate import simulate
    >>> c = model_conditions(simulate(method="smooth"))
    >>> c["cond1"].shape, bool(np.all(c["cond2"] >= 1.0))
    ((1001,), True)
    """
    robot = robot_of(result.scenario)
    s1 = robot.model(1).secondary_index
    s2 = robot.model(2).secondary_index
    out = {k: np.empty(len(result.t)) for k in ("cond1", "cond2", "ocd_sin", "bc_cos")}
    for i, q in enumerate(result.q):
        N = robot.network_matrix(q)
        out["cond1"][i] = np.linalg.cond(N[:, s1])
        out["cond2"][i] = np.linalg.cond(N[:, s2])
        f = singularity_factors(robot, q)
        out["ocd_sin"][i], out["bc_cos"][i] = f["ocd_sin"], f["bc_cos"]
    out["t"] = result.t.copy()
    return out


def self_motion_scan(robot: P3R, pose, q_A, elbow: str = "up") -> dict[str, np.ndarray]:
    """Self-motion of the robot with the tool held at ``pose``: the carriage slides.

    For each carriage position in ``q_A`` (m) the closed-form inverse kinematics
    gives the configuration; out-of-reach positions give NaN rows.

    Returns
    -------
    dict
        ``q_A`` (m), ``q`` (shape (n, 10)), ``det1``, ``det2`` (numpy.linalg.det of
        N_s1, N_s2), ``cond1``, ``cond2``, and the factors ``det1_closed``,
        ``det2_closed`` of :func:`singularity_factors`.

    Examples
    --------
    >>> s = self_motion_scan(P3R(), [4.5, 0.9, np.pi / 3], [1.0, 2.0])
    >>> bool(np.allclose(s["det2"], s["det2_closed"]))
    True
    """
    q_A = np.asarray(q_A, dtype=float)
    s1 = robot.model(1).secondary_index
    s2 = robot.model(2).secondary_index
    keys = ("det1", "det2", "cond1", "cond2", "det1_closed", "det2_closed")
    out = {k: np.full(q_A.size, math.nan) for k in keys}
    out["q"] = np.full((q_A.size, 10), math.nan)
    for i, a in enumerate(q_A):
        try:
            q = closed_form_configuration(robot, pose, float(a), elbow)
        except ValueError:
            continue
        N = robot.network_matrix(q)
        out["q"][i] = q
        out["det1"][i] = np.linalg.det(N[:, s1])
        out["det2"][i] = np.linalg.det(N[:, s2])
        out["cond1"][i] = np.linalg.cond(N[:, s1])
        out["cond2"][i] = np.linalg.cond(N[:, s2])
        f = singularity_factors(robot, q)
        out["det1_closed"][i], out["det2_closed"][i] = f["det1"], f["det2"]
    out["q_A"] = q_A
    return out


def conditioning_figure(result: Result, models: dict | None = None) -> Figure:
    """Condition numbers of both models along a run, and the two model-2 factors.

    Parameters
    ----------
    result : Result
    models : dict, optional
        Output of :func:`model_conditions` (computed when omitted).

    Examples
    --------
    >>> from p3rlib.simulate import simulate
    >>> fig = conditioning_figure(simulate(method="smooth"))
    >>> fig.axes[0].get_xlabel() or fig.axes[-1].get_xlabel()
    't (s)'
    """
    from .plots import shade_conditions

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
    from matplotlib.patches import Patch

    from . import switching as sw
    from .plots import CONDITION_COLORS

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
