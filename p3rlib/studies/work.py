"""How much a command computes, counted before it starts, and the bound it must stay under.

Every command that runs many simulations (``reproduce``: the fit, the two runs and
the dt study; ``sweep``: the grid) adds up its simulation steps (runs x steps of
each) before the first run, and refuses past :data:`MAX_WORK_STEPS` with a
one-line message that names what to change. A step of the float kernel costs about
15 microseconds of one core (15 to 27 measured on the two-core development machine,
``simulate(Scenario(), "smooth")``), so the bound is about 12 minutes of computing;
the paper's reproduction is about 200,000 steps (3 s) and the largest default sweep
(``--n 200``) 37 million. A step of the generic arm loop (``--engine stepper``) counts
:data:`STEPPER_COST` kernel steps (about 2 ms measured, 75 times the kernel's).
"""

from __future__ import annotations

from ..arms.loop import sample_count
from ..p3r.scenario import MAX_STEPS, Scenario

__all__ = ["MAX_WORK_STEPS", "STEPPER_COST", "FIT_RUNS", "DT_STUDY_DTS", "check_work",
           "dt_study_steps", "reproduce_work", "simulate_work"]

#: Most simulation steps (runs x steps per run) one command may ask for.
MAX_WORK_STEPS: int = 5 * 10**7
#: Kernel steps one step of the generic arm loop (``engine="stepper"`` or ``"generic"``)
#: counts for.
STEPPER_COST: int = 100
#: Most simulations of :func:`~p3rlib.studies.fit.fit_reconstruction`: 60 evaluations
#: of the residual, two more each for its finite-difference Jacobian, one final run.
FIT_RUNS: int = 3 * 60 + 1
#: The time steps of :func:`~p3rlib.studies.convergence.dt_study`, in s.
DT_STUDY_DTS: tuple[float, ...] = (0.002, 0.001, 0.0005, 0.00025)


def check_work(parts: dict[str, int], change: str) -> int:
    """The total of ``parts`` (name -> steps), or a ValueError past :data:`MAX_WORK_STEPS`
    that lists the parts and says what to ``change``.

    Examples
    --------
    >>> check_work({"2 runs": 2002}, "raise dt")
    2002
    >>> check_work({"the grid": 10**9}, "raise dt")
    Traceback (most recent call last):
        ...
    ValueError: this asks for 1,000,000,000 simulation steps (the grid: 1,000,000,000); at \
most 50,000,000 are allowed (about 12 minutes of one core): raise dt
    """
    total = sum(int(v) for v in parts.values())
    if total > MAX_WORK_STEPS:
        detail = "; ".join(f"{k}: {int(v):,}" for k, v in parts.items())
        raise ValueError(f"this asks for {total:,} simulation steps ({detail}); at most "
                         f"{MAX_WORK_STEPS:,} are allowed (about 12 minutes of one core): "
                         f"{change}")
    return total


def dt_study_steps(sc: Scenario, dts=DT_STUDY_DTS) -> int:
    """Steps of the dt study of ``sc`` (two runs per ``dt``), or a ValueError naming the dt
    study's step when one of its runs alone is too long (not the scenario's own ``dt``).

    Examples
    --------
    >>> dt_study_steps(Scenario())
    15008
    >>> dt_study_steps(Scenario(duration=251.0, dt=0.01))
    Traceback (most recent call last):
        ...
    ValueError: the dt study runs the scenario at dt = 0.00025 s: duration 251 s asks for \
1,004,001 steps there, more than the 1,000,000 of one run; shorten duration to under 250 s
    """
    total = 0
    for dt in dts:
        n = sample_count(sc.duration, float(dt))
        if n > MAX_STEPS:
            raise ValueError(f"the dt study runs the scenario at dt = {float(dt):g} s: "
                             f"duration {sc.duration:g} s asks for {n:,} steps there, more "
                             f"than the {MAX_STEPS:,} of one run; shorten duration to under "
                             f"{(MAX_STEPS - 1) * min(dts):g} s")
        total += 2 * n
    return total


def reproduce_work(sc: Scenario, fit: bool, engine: str = "kernel") -> int:
    """The steps of ``reproduce`` for ``sc`` (checked by :func:`check_work`), in kernel
    steps (a step of ``engine="stepper"`` counts :data:`STEPPER_COST`).

    Examples
    --------
    >>> reproduce_work(Scenario(), fit=True)
    198191
    >>> reproduce_work(Scenario(), fit=True, engine="stepper")
    19819100
    """
    n = sc.n_steps
    cost = 1 if engine == "kernel" else STEPPER_COST
    parts = {}
    if fit:
        parts[f"the fit, up to {FIT_RUNS} runs"] = FIT_RUNS * n * cost
    parts["2 runs"] = 2 * n * cost
    parts["the dt study"] = dt_study_steps(sc) * cost
    change = "raise dt or shorten duration" + (", or skip the fit (--no-fit)" if fit else "")
    if cost > 1:
        change += f", or use the kernel (a {engine} step counts {cost} kernel steps)"
    return check_work(parts, change)


def simulate_work(sc: Scenario, engine: str = "kernel") -> int:
    """The steps of one ``simulate`` run of ``sc`` in kernel steps (checked by
    :func:`check_work`): on the kernel always within the bound (a run has at most
    1,000,000 steps); on the stepper a long run is refused before it starts.

    Examples
    --------
    >>> simulate_work(Scenario(), engine="stepper")
    100100
    """
    cost = 1 if engine == "kernel" else STEPPER_COST
    change = "raise dt or shorten duration"
    if cost > 1:
        change += f", or use the kernel (a {engine} step counts {cost} kernel steps)"
    return check_work({"1 run": sc.n_steps * cost}, change)
