"""Figures of a run with several secondary tasks at once
(:class:`~p3rlib.arms.multitask.MultiTaskResult`).

* :func:`multitask_figure`: each task's coordinate against time with its limit, one
  panel per task shaded by that task's own conditions in the smooth run (the abrupt
  run's avoid-collision intervals hatched along the top), and below them the largest
  change of a joint velocity in each step of both runs.

Functions return a :class:`matplotlib.figure.Figure` and never call ``plt.show``.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ..arms import switching as sw
from ..arms.multitask import MultiTaskResult
from ..arms.tasks import JointLimitMargin
from .plots import (
    CONDITION_COLORS,
    METHOD_STYLE,
    abrupt_band_handle,
    mark_abrupt_avoidance,
    shade_conditions,
)

__all__ = ["multitask_figure"]


def _task_run(run: MultiTaskResult, task: str) -> SimpleNamespace:
    """One task's conditions as the shading helpers read a run (``t``, ``condition``)."""
    return SimpleNamespace(t=run.t, condition=run.task_condition[task])


def multitask_figure(abrupt: MultiTaskResult, smooth: MultiTaskResult) -> Figure:
    """Every task of both runs against time, and the step-to-step velocity changes.

    Parameters
    ----------
    abrupt, smooth : MultiTaskResult
        The same scenario's abrupt and smooth runs.

    Returns
    -------
    Figure
        One axes per task (its lines: abrupt, smooth, then the limit, ``gid="limit"``),
        and a last axes with ``max_j |qd_j[k+1] - qd_j[k]|`` of both runs.

    Examples
    --------
    >>> from p3rlib.arms.multitask import panda_multitask_example, simulate_multitask
    >>> sc = panda_multitask_example(dt=0.004)
    >>> a, s = (simulate_multitask(sc, m) for m in ("abrupt", "smooth"))
    >>> fig = multitask_figure(a, s)
    >>> len(fig.axes), fig.axes[0].get_ylabel()
    (4, 'sphere1\\nclearance (m)')
    >>> multitask_figure(s, a)
    Traceback (most recent call last):
    ...
    ValueError: abrupt and smooth must be a MultiTaskResult each, of the methods 'abrupt' \
and 'smooth'
    """
    if not (isinstance(abrupt, MultiTaskResult) and isinstance(smooth, MultiTaskResult)
            and abrupt.method == "abrupt" and smooth.method == "smooth"):
        raise ValueError("abrupt and smooth must be a MultiTaskResult each, of the methods "
                         "'abrupt' and 'smooth'")
    sc = smooth.scenario
    if abrupt.scenario.tasks != sc.tasks:
        raise ValueError(f"the runs' tasks differ: {list(abrupt.scenario.tasks)} and "
                         f"{list(sc.tasks)}")
    tasks = sc.tasks
    fig = Figure(figsize=(8, 1.9 * (len(tasks) + 1)), layout="constrained")
    axes = fig.subplots(len(tasks) + 1, 1, sharex=True)
    for ax, task in zip(axes, tasks, strict=False):
        shade_conditions(ax, _task_run(smooth, task))
        mark_abrupt_avoidance(ax, _task_run(abrupt, task))
        for r in (abrupt, smooth):
            ax.plot(r.t, r.task_value[task], **METHOD_STYLE[r.method])
        lim = sc.limits[task]
        margin = isinstance(sc.mechanism.tasks[task], JointLimitMargin)
        unit, what = ("rad", "margin") if margin else ("m", "clearance")
        ax.axhline(lim, color="k", lw=0.9, ls=":", gid="limit")
        ax.set_ylabel(f"{task}\n{what} ({unit})")
        ax.grid(alpha=0.3)
    ax = axes[-1]
    for r in (abrupt, smooth):
        ax.semilogy(r.t[1:], np.abs(np.diff(r.arm_qd, axis=0)).max(axis=1),
                    **METHOD_STYLE[r.method])
    ax.set_ylabel("largest step change\nof a joint rate (rad/s)", fontsize=8)
    ax.set_xlabel("t (s)")
    ax.set_xlim(smooth.t[0], smooth.t[-1])
    ax.grid(alpha=0.3)
    handles, _ = axes[-1].get_legend_handles_labels()
    handles += [Patch(color=CONDITION_COLORS[c], label=c.replace("_", " "))
                for c in sw.CONDITIONS[1:]]
    handles.append(abrupt_band_handle())
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8,
               frameon=False)
    fig.suptitle(f"{sc.mechanism.arm.name}: {len(tasks)} secondary tasks, each switching on "
                 f"its own (dotted: its limit; shading: the smooth run's conditions)",
                 fontsize=10)
    return fig
