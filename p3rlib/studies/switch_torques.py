"""The paper's physical claim measured: what a drive feels at each switch (Sec. 1, 5).

The paper argues that an abrupt change of model at speed harms the robot's
mechanics and that a smooth transition avoids it. Kinematically, an abrupt switch
makes the joint velocities jump by ``dv`` (:mod:`p3rlib.studies.continuity`). Through
the inverse dynamics (:mod:`p3rlib.arms.dynamics`) a sampled velocity jump becomes:

* an acceleration spike ``~ dv / dt``, so a torque spike and a one-step **torque
  jump** ``~ M dv / dt``: growing like ``1/dt``;
* a **torque-rate** spike (the torque's own difference quotient) ``~ M dv / dt^2``:
  growing like ``1/dt^2``, one order faster than the torque.

A smooth switch keeps velocities and accelerations continuous: its one-step torque
change shrinks like ``dt`` and its torque rate stays bounded as ``dt`` shrinks.

:func:`switch_torque_study` runs both methods with both triggers on the P3R and the
Panda at several time steps and, at each change of condition, measures the largest
one-step torque change and the largest ``|tau_dot|`` within a few samples of the
switch (over all joints), their observed orders in ``dt``
(:func:`~p3rlib.studies.continuity.observed_order`), the growth factor from one time
step to the next, and the peak torque rate as a multiple of the arm's published
torque-rate limit (Franka's 1000 N m/s for the Panda; the P3R has none).
"""

from __future__ import annotations

import math

import numpy as np

from ..arms.dynamics import run_dynamics
from ..arms.loop import simulate_arm
from .continuity import observed_order
from .qp_baselines import arm_case

__all__ = ["SWITCH_WINDOW", "torques_at_switches", "switch_torque_study"]

#: Samples on either side of a switch searched for the torque jump and the rate peak:
#: a velocity jump at sample k spreads over k-1..k in the (central) accelerations and
#: over k-2..k+1 in the torque rates.
SWITCH_WINDOW = 3


def torques_at_switches(result, dynamics, limits=None, window: int = SWITCH_WINDOW) -> list[dict]:
    """Torque jump and peak torque rate at each change of condition of one run.

    Parameters
    ----------
    result : Result
    dynamics : ArmDynamics
    limits : ActuatorLimits, optional
        For ``rate_ratio``, the peak over the joints of ``|tau_dot_j| / limit_j``.
    window : int
        Samples on either side of the switch.

    Returns
    -------
    list of dict
        One per change of condition: ``time`` (s), ``condition`` (entered),
        ``torque_jump`` (largest ``|tau[j] - tau[j-1]|`` of any joint, N m or N),
        ``joint_jump`` (whose), ``torque_rate`` (largest ``|tau_dot|``), ``joint_rate``,
        ``rate_ratio`` (NaN without limits).

    Examples
    --------
    >>> from p3rlib.arms.dynamics import p3r_dynamics
    >>> from p3rlib.arms.examples import p3r_scenario
    >>> from p3rlib.p3r import Scenario
    >>> r = simulate_arm(p3r_scenario(Scenario(dt=0.01)), "abrupt")
    >>> [(s["condition"], s["joint_jump"]) for s in torques_at_switches(r, p3r_dynamics())]
    [('avoid_collision', 'A'), ('monitoring', 'A')]
    """
    rd = run_dynamics(result, dynamics)
    steps = np.abs(np.diff(rd.tau, axis=0))          # steps[j - 1] = |tau[j] - tau[j-1]|
    rate = np.abs(rd.tau_rate)
    bound = (np.full(len(rd.joints), math.inf) if limits is None
             else np.asarray(limits.torque_rate, dtype=float))
    c = result.condition
    out = []
    for k in (i for i in range(1, len(c)) if c[i] != c[i - 1]):
        lo, hi = max(k - window, 1), min(k + window, len(c) - 1)
        s = steps[lo - 1:hi]
        r = rate[lo - 1:hi + 1]
        js, jr = np.unravel_index(np.argmax(s), s.shape)[1], np.unravel_index(
            np.argmax(r), r.shape)[1]
        ratios = r.max(axis=0) / bound
        out.append({"time": float(result.t[k]), "condition": str(c[k]),
                    "torque_jump": float(s.max()), "joint_jump": rd.joints[js],
                    "torque_rate": float(r.max()), "joint_rate": rd.joints[jr],
                    "rate_ratio": (float(np.max(ratios)) if np.isfinite(bound).any()
                                   else math.nan)})
    return out


def switch_torque_study(arms=("p3r", "panda"), dts=(0.002, 0.001, 0.0005),
                        methods=("abrupt", "smooth"), triggers=("limit", "anticipate"),
                        window: int = SWITCH_WINDOW) -> list[dict]:
    """The torque jump and torque-rate peak at every switch, under ``dt`` refinement.

    Returns
    -------
    list of dict
        One per arm, method, trigger and switch: ``arm``, ``method``, ``trigger``,
        ``switch`` (0 for the first), ``condition``, ``time`` (at the finest step),
        ``dts``, ``torque_jump``, ``torque_rate`` and ``rate_ratio`` (one per time
        step), ``order_jump`` and ``order_rate`` (observed orders: -1 grows like
        ``1/dt``, -2 like ``1/dt^2``, 0 bounded, 1 shrinking like ``dt``),
        ``growth_rate`` (the torque rate's peak at each step over the one at the
        previous, coarser step) and ``crosses_limit`` (the peak torque rate above the
        published limit at the finest step; None without limits).

    Raises
    ------
    ValueError
        Runs of one case that change condition in a different order at different
        steps (their switches cannot be paired), or a case that never switches.

    Examples
    --------
    >>> rows = switch_torque_study(arms=("p3r",), dts=(0.01, 0.005), methods=("abrupt",),
    ...                            triggers=("limit",))
    >>> [(r["condition"], round(r["order_jump"]), round(r["order_rate"])) for r in rows]
    [('avoid_collision', -1, -2), ('monitoring', 0, -1)]
    """
    dts = tuple(float(d) for d in dts)
    if len(dts) < 2 or len(set(dts)) != len(dts):
        raise ValueError(f"dts must be at least two distinct time steps, got {list(dts)}")
    order = np.argsort(dts)[::-1]
    dts = tuple(dts[i] for i in order)               # coarse to fine
    rows = []
    for arm_name in arms:
        make, dyn, lim = arm_case(arm_name)
        has_limits = bool(np.isfinite(lim.torque_rate).any())
        for method in methods:
            for trigger in triggers:
                per_dt = [torques_at_switches(simulate_arm(make(dt, trigger), method, None), dyn,
                                         lim if has_limits else None, window)
                          for dt in dts]
                names = [[s["condition"] for s in sw] for sw in per_dt]
                if not names[0]:
                    raise ValueError(f"{arm_name} {method}/{trigger} never switches")
                if any(n != names[0] for n in names):
                    raise ValueError(f"{arm_name} {method}/{trigger} changes condition in a "
                                     f"different order at different dt: {names}")
                for i, cond in enumerate(names[0]):
                    jumps = tuple(sw[i]["torque_jump"] for sw in per_dt)
                    peaks = tuple(sw[i]["torque_rate"] for sw in per_dt)
                    ratios = tuple(sw[i]["rate_ratio"] for sw in per_dt)
                    rows.append({
                        "arm": arm_name, "method": method, "trigger": trigger, "switch": i,
                        "condition": cond, "time": per_dt[-1][i]["time"], "dts": dts,
                        "torque_jump": jumps, "torque_rate": peaks, "rate_ratio": ratios,
                        "order_jump": (observed_order(dts, jumps) if min(jumps) > 0
                                       else math.nan),
                        "order_rate": (observed_order(dts, peaks) if min(peaks) > 0
                                       else math.nan),
                        "growth_rate": tuple(b / a for a, b in zip(peaks[:-1], peaks[1:],
                                                                    strict=True))
                        if min(peaks) > 0 else (),
                        "crosses_limit": (bool(ratios[-1] > 1.0) if has_limits else None),
                    })
    return rows
