"""How the switching behaves as the time step shrinks.

:func:`dt_study` measures peak accelerations against ``dt``; :func:`output_kink`
and :func:`output_kink_study` measure the velocity kink at the end of the output
transition for both ``output_end`` settings, and its order in ``dt``.
"""

from __future__ import annotations

import numpy as np

from ..p3r import switching as sw
from ..p3r.robot import JOINTS
from ..p3r.scenario import load_scenario
from ..p3r.simulation import Result, robot_of, simulate
from .events import peak
from .work import DT_STUDY_DTS, dt_study_steps

__all__ = ["STEP_UNITS", "dt_study", "output_kink", "output_kink_study"]

_JOINT_INDEX = {n: i for i, n in enumerate(JOINTS)}

#: The joints whose largest one-step velocity change :func:`dt_study` reports, with the
#: unit of each (a change in m/s and one in rad/s are never compared or maximised together).
STEP_UNITS = {"A": "m/s", "B": "rad/s", "C": "rad/s", "D": "rad/s", "pr": "m/s"}


def dt_study(scenario, dts=DT_STUDY_DTS, progress: bool = False
             ) -> list[dict]:
    """Peak accelerations against the time step, abrupt and smooth.

    Returns one row per ``dt`` with the abrupt peak |qdd_pr|, the largest |qdd| of
    the prismatic joints (``*_peak_prismatic``, m/s^2) and of the revolute joints
    (``*_peak_revolute``, rad/s^2) for both methods, kept apart because their units
    differ, and the smooth run's largest one-step velocity change of each joint of
    :data:`STEP_UNITS` (``smooth_max_step_<J>``, m/s for ``A`` and ``pr``, rad/s for
    ``B``, ``C``, ``D``). The abrupt peaks grow like 1/dt (a jump over a shrinking
    step); the smooth ones converge to the true accelerations.

    Examples
    --------
    >>> rows = dt_study(None, dts=(0.002, 0.001))
    >>> rows[1]["abrupt_peak_pr"] > 1.8 * rows[0]["abrupt_peak_pr"]   # grows like 1/dt
    True
    >>> 1.8 < rows[0]["smooth_max_step_A"] / rows[1]["smooth_max_step_A"] < 2.2  # no jump
    True
    """
    sc = load_scenario(scenario)
    too_coarse = [float(dt) for dt in dts if not float(dt) < sc.duration]
    if too_coarse:
        raise ValueError(f"duration {sc.duration:g} s is too short for the dt study, whose "
                         f"steps go up to {max(too_coarse):g} s: give a duration longer "
                         f"than {max(float(d) for d in dts):g} s")
    dt_study_steps(sc, dts)  # each of its runs in bounds, before the first one
    it = dts
    if progress:
        from tqdm.auto import tqdm
        it = tqdm(dts, desc="dt study", unit="dt", leave=False)
    mech = robot_of(sc).mechanism
    kinds = dict(zip(mech.joint_names, mech.kinds, strict=True))
    cols = {kind: [_JOINT_INDEX[j] for j in JOINTS if kinds[j] == kind] for kind in "PR"}
    rows = []
    for dt in it:
        s = sc.replace(dt=float(dt))
        a, m = simulate(s, "abrupt"), simulate(s, "smooth")
        rows.append({
            "dt": float(dt),
            "abrupt_peak_pr": peak(a, "pr")[0],
            "abrupt_peak_prismatic": float(np.abs(a.qdd[:, cols["P"]]).max()),
            "abrupt_peak_revolute": float(np.abs(a.qdd[:, cols["R"]]).max()),
            "smooth_peak_pr": peak(m, "pr")[0],
            "smooth_peak_prismatic": float(np.abs(m.qdd[:, cols["P"]]).max()),
            "smooth_peak_revolute": float(np.abs(m.qdd[:, cols["R"]]).max()),
            **{f"smooth_max_step_{j}": float(np.abs(np.diff(m.column(j, "qd"))).max())
               for j in STEP_UNITS},
        })
    return rows


_KINK_JOINTS = ("A", "B", "C", "D", "pr")


def _end_of_output(result: Result) -> int:
    c = result.condition
    for i in range(1, len(c)):
        if c[i] == sw.MONITORING and c[i - 1] == sw.OUTPUT_TRANSITION:
            return i
    raise ValueError("the run never ends an output transition (no exit from the obstacle "
                     "within the experiment time)")


def output_kink(scenario=None, joints=_KINK_JOINTS) -> dict:
    """Velocity kink where model 1 takes over at the end of the output transition.

    Runs the smooth method twice, with ``output_end="exit"`` (the quartic ends on
    model 1's rate and acceleration at the exit instant, the paper's reading) and
    ``"matched"`` (they are solved for at the end of the transition), and measures
    at the first model-1 sample ``k`` after the transition:

    * ``jump``: ``|qd[k] - qd[k-1]|``, the one-step velocity change;
    * ``second_difference``: ``|qd[k] - 2 qd[k-1] + qd[k-2]|``. It is O(1) for a
      velocity jump, O(dt) for an acceleration jump and O(dt^2) when velocity and
      acceleration are both continuous.

    Parameters
    ----------
    scenario : Scenario, dict, path or None
        Its ``output_end`` is overridden by both settings.
    joints : sequence of str

    Returns
    -------
    dict
        ``{"dt": s, "exit": {...}, "matched": {...}}``; each setting holds ``time``
        (s, the sample k), ``jump`` and ``second_difference`` (dicts joint ->
        m/s or rad/s).

    Examples
    --------
    >>> k = output_kink()
    >>> round(k["exit"]["jump"]["A"], 2), k["matched"]["jump"]["A"] < 1e-3
    (0.18, True)
    """
    sc = load_scenario(scenario)
    out = {"dt": sc.dt}
    for setting in ("exit", "matched"):
        r = simulate(sc.replace(output_end=setting), "smooth")
        k = _end_of_output(r)
        if k < 2:
            raise ValueError("the output transition ends before the third sample")
        qd = r.qd
        idx = {j: _JOINT_INDEX[j] for j in joints}
        out[setting] = {
            "time": float(r.t[k]),
            "jump": {j: float(abs(qd[k, i] - qd[k - 1, i])) for j, i in idx.items()},
            "second_difference": {j: float(abs(qd[k, i] - 2 * qd[k - 1, i] + qd[k - 2, i]))
                                  for j, i in idx.items()},
        }
    return out


def output_kink_study(scenario=None, dts=(0.002, 0.001, 0.0005, 0.00025),
                      joints=_KINK_JOINTS) -> dict:
    """:func:`output_kink` over several time steps, with the observed orders in dt.

    Returns
    -------
    dict
        ``rows``: the :func:`output_kink` result of each ``dt``; ``order``:
        ``{setting: {measure: {joint: p}}}``, the slope ``p`` of a least-squares
        line through ``log(value)`` against ``log(dt)`` over the two finest steps
        (``value ~ dt^p``: 0 is a jump that does not shrink, 1 a slope, 2 smooth).

    Examples
    --------
    >>> st = output_kink_study(dts=(0.001, 0.0005))
    >>> round(st["order"]["exit"]["jump"]["A"]), round(st["order"]["matched"]["jump"]["A"])
    (0, 2)
    """
    dts = tuple(float(x) for x in dts)
    if len(dts) < 2:
        raise ValueError(f"need at least two time steps, got {list(dts)}")
    sc = load_scenario(scenario)
    rows = [output_kink(sc.replace(dt=dt), joints) for dt in dts]
    order = {}
    for setting in ("exit", "matched"):
        order[setting] = {}
        for measure in ("jump", "second_difference"):
            order[setting][measure] = {}
            for j in joints:
                x = np.log(dts[-2:])
                y = np.log([max(r[setting][measure][j], 1e-300) for r in rows[-2:]])
                order[setting][measure][j] = float((y[1] - y[0]) / (x[1] - x[0]))
    return {"rows": rows, "order": order}
