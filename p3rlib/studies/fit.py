"""The two parameters the paper leaves out, fitted to its event times.

:func:`fit_reconstruction` fits ``q_A0`` and ``v_A`` with
:func:`scipy.optimize.least_squares` to the event times the paper prints
(:func:`p3rlib.studies.reference.reported`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..p3r.scenario import Scenario, load_scenario
from ..p3r.simulation import simulate
from .events import crossing_times, event_times
from .reference import reported

__all__ = ["FitResult", "fit_reconstruction"]


@dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`fit_reconstruction`.

    Attributes
    ----------
    scenario : Scenario
        The start scenario with the fitted ``q_A0`` and ``v_A``.
    targets : dict
        Continuous detection and exit instants aimed at (s).
    achieved : dict
        The same instants in the fitted run (s).
    residuals : dict
        ``achieved - targets`` (s).
    grid_events : dict
        The four grid event times of the fitted smooth run (s).
    evaluations : int
        Simulations the optimiser ran.

    Examples
    --------
    >>> fit = fit_reconstruction(progress=False)
    >>> max(abs(v) for v in fit.residuals.values()) < 1e-9
    True
    """

    scenario: Scenario
    targets: dict
    achieved: dict
    residuals: dict
    grid_events: dict
    evaluations: int


def fit_reconstruction(scenario=None, progress: bool = True) -> FitResult:
    """Fit ``q_A0`` and ``v_A`` so that the smooth run switches when the paper's does.

    The paper prints event times to the millisecond on a 1 ms grid, so a reported
    time ``t`` says the crossing happened in ``(t - dt, t]``. The fit aims the
    continuous detection and exit crossings at the middle of those steps
    (``0.276 - dt/2`` and ``0.755 - dt/2``). The other two reported times follow
    from ``t_in`` and ``t_out``.

    Parameters
    ----------
    scenario : Scenario, dict, path or None
        Start values (default: the reconstructed defaults).
    progress : bool
        Show a progress bar (tqdm) over the simulations.

    Returns
    -------
    FitResult

    Examples
    --------
    >>> fit = fit_reconstruction(progress=False)
    >>> fit.grid_events["output_transition"]
    0.755
    """
    sc = load_scenario(scenario)
    rep = reported()["event_times_s"]
    targets = {"detection": rep["input_transition"] - sc.dt / 2,
               "exit": rep["output_transition"] - sc.dt / 2}
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(desc="fitting q_A0 and v_A", unit="sim", leave=False)
    count = [0]

    def residual(x):
        count[0] += 1
        if bar is not None:
            bar.update(1)
        trial = sc.replace(q_A0=float(x[0]), v_A=float(x[1]))
        try:
            r = simulate(trial, "smooth")
        except ValueError:
            return np.array([1.0, 1.0])
        ct = crossing_times(r)
        return np.array([
            (ct["detection"] if math.isfinite(ct["detection"]) else sc.duration)
            - targets["detection"],
            (ct["exit"] if math.isfinite(ct["exit"]) else sc.duration) - targets["exit"]])

    try:
        sol = least_squares(residual, x0=[sc.q_A0, sc.v_A], x_scale=[0.01, 0.01],
                            diff_step=1e-4, xtol=1e-12, ftol=1e-12, gtol=1e-12,
                            max_nfev=60)
    finally:
        if bar is not None:
            bar.close()
    fitted = sc.replace(q_A0=float(sol.x[0]), v_A=float(sol.x[1]))
    run = simulate(fitted, "smooth")
    ach = crossing_times(run)
    return FitResult(fitted, targets, ach, {k: ach[k] - targets[k] for k in targets},
                     event_times(run), count[0])
