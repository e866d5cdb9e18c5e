"""The time loop of the P3R experiment, with abrupt or smooth model switching.

The P3R is one instance of the generic arm loop (:mod:`p3rlib.arms.loop`): a
:class:`Stepper` is an :class:`~p3rlib.arms.loop.ArmStepper` of the experiment
(:func:`~p3rlib.arms.examples.p3r_scenario`) with the P3R's closed-form ``N(q)``,
and ``simulate(..., engine="stepper")`` runs :func:`~p3rlib.arms.loop.time_loop`
on it. Each step of length ``dt`` does what Sec. 4 describes, one method of
:class:`Stepper` each:

1. :meth:`Stepper.solve`: the Davies rates of the model in force (Eq. 7); model 1
   imposes the carriage velocity ``v_A``, model 2 the clearance rate;
2. the switching policy (:mod:`p3rlib.p3r.policy`) decides the condition from the
   state at ``t_k``; when it changes, the rates are solved again for the new one;
3. :meth:`Stepper.advance`: one step of Eq. (8), the primaries put on their targets
   at ``t_k+1``, and the remaining closure error of both circuits removed by the
   error virtual chain (:func:`p3rlib.kinematics.closure.close_circuits`).

:func:`simulate` runs that one loop by default over a faster backend, the same steps
written in plain floats (:class:`p3rlib.p3r.kernel.Kernel`: closed-form solves of
the block structure of ``N_s``, several times faster); ``engine="stepper"`` runs it
with the methods of :class:`Stepper` as listed above. The loop is the same code for
both (:func:`~p3rlib.arms.loop.steps`), and the two give the same run to round-off
(``tests/p3r/test_kernel.py``, ``tests/p3r/test_engines.py``).

Reported accelerations are finite differences of the Davies velocities
(``Scenario.differentiation``).
"""

from __future__ import annotations

import contextvars
from contextlib import contextmanager

from ..arms.loop import METHODS, ArmScenario, simulate_arm, time_loop
from ..arms.multitask import MultiTaskScenario, simulate_multitask
from .kernel import Kernel
from .policy import SwitchingPolicy, policy_for
from .scenario import Scenario, load_scenario  # noqa: F401 (Scenario: the examples)
from .stepper import Result, Stepper, _result, initial_configuration, robot_of

__all__ = ["Result", "Stepper", "simulate", "initial_configuration",
           "robot_of", "default_engine", "METHODS", "ENGINES"]

#: The backends :func:`simulate`'s one loop may run over (its one knob, ``engine``).
ENGINES = ("kernel", "stepper", "generic")
# the engine of a simulate() call that names none (default_engine sets it for a block)
_ENGINE = contextvars.ContextVar("p3rlib_default_engine", default="kernel")


def simulate(scenario=None, method: str = "smooth", engine: str | None = None, *,
             limits="published", robust=None) -> Result:
    """Simulate the P3R experiment, or any arm's, with ``"abrupt"`` or ``"smooth"`` switching.

    Parameters
    ----------
    scenario : Scenario, dict, path, ArmScenario, MultiTaskScenario or None
        Anything :func:`p3rlib.p3r.scenario.load_scenario` accepts; ``None`` gives the
        reconstructed paper scenario. An :class:`~p3rlib.arms.loop.ArmScenario` (any
        arm: :func:`~p3rlib.arms.examples.panda_example`, say) runs on the generic arm
        backend (:func:`~p3rlib.arms.loop.simulate_arm`, the same loop), and a
        :class:`~p3rlib.arms.multitask.MultiTaskScenario` (several secondary tasks at
        once) through :func:`~p3rlib.arms.multitask.simulate_multitask`.
    method : {"abrupt", "smooth"} or SwitchingPolicy
        The switching policy (:mod:`p3rlib.p3r.policy`).
    engine : {"kernel", "stepper", "generic"}, optional
        The backend of the library's one time loop (:func:`~p3rlib.arms.loop.time_loop`),
        the only knob: how ``N(q)`` is formed and solved. ``"kernel"`` (the default,
        unless :func:`default_engine` says otherwise): plain floats and closed-form
        solves of ``N_s`` (:class:`p3rlib.p3r.kernel.Kernel`), several times faster.
        ``"stepper"``: the generic arm backend on a :class:`Stepper`, one method per
        piece, with the P3R's closed-form ``N(q)``: the reference. ``"generic"``: the
        same with every screw and ``N`` rebuilt from the chains at each step (the
        benchmark's slow baseline). All three give the same run to round-off.
    limits, robust
        Options of an arm's run (an ``ArmScenario``), as
        :func:`~p3rlib.arms.loop.simulate_arm` takes them: the actuator limits its
        :class:`~p3rlib.arms.actuators.LimitWarning` lines check (``None``: no check),
        and the damped solve near singularities (:class:`p3rlib.arms.robust.Robustness`).
        The P3R's scenario has no published limits and runs without ``robust``.

    Returns
    -------
    Result

    Raises
    ------
    ValueError
        Bad scenario, unreachable start, or a path leaving the robot's reach.
    SingularNetworkError
        A Davies model becomes singular on the way.

    Examples
    --------
    >>> r = simulate(method="smooth")
    >>> r.q.shape, str(r.condition[0])
    ((1001, 10), 'monitoring')
    >>> s = simulate(method="smooth", engine="stepper")
    >>> bool(abs(s.q - r.q).max() < 1e-12)
    True

    Any arm, through the same call:

    >>> from p3rlib.arms import panda_example
    >>> simulate(panda_example(dt=0.005), "smooth").joints[:2]
    ('j1', 'j2')
    """
    if isinstance(scenario, (ArmScenario, MultiTaskScenario)):
        if engine not in (None, "generic"):
            raise ValueError(f"an {type(scenario).__name__} runs on the generic arm backend "
                             f"only (engine=None or 'generic'), got engine={engine!r}")
        if isinstance(scenario, ArmScenario):
            return simulate_arm(scenario, method, limits=limits, robust=robust)
        if limits != "published" or robust is not None:
            raise ValueError("limits and robust are options of an ArmScenario's run, not of "
                             "a MultiTaskScenario")
        return simulate_multitask(scenario, method)
    if robust is not None or limits not in ("published", None):
        raise ValueError("limits and robust are options of an arm's run (an ArmScenario): "
                         "the P3R's scenario has no published actuator limits, and its "
                         "engines no damped solve (p3rlib.arms.examples.p3r_scenario gives "
                         "it as an ArmScenario)")
    sc = load_scenario(scenario)
    policy = method if isinstance(method, SwitchingPolicy) else policy_for(sc, method)
    engine = _engine(engine)
    if engine == "kernel":
        return Kernel(sc).run(policy)
    run = Stepper(sc, "fast" if engine == "stepper" else "generic")
    codes, closure, transitions = time_loop(run, policy, initial_configuration(sc))
    return _result(run, policy.method, codes, closure, transitions)


def default_engine(engine: str):
    """Inside the block, every :func:`simulate` call that names no ``engine`` uses ``engine``.

    A context manager (``with default_engine("stepper"): ...``), the default of
    :func:`simulate`'s one knob; a bad ``engine`` is refused at the call.

    ``default_engine("stepper")`` runs everything built on ``simulate`` (the fit, the
    scorecard, the studies, ``reproduce``) on the generic arm backend instead of the
    float kernel: the same numbers (``tests/arms/test_generic_loop.py``), about four times
    slower. Per thread and per task (a :mod:`contextvars` variable); worker
    processes do not inherit it.

    Examples
    --------
    >>> with default_engine("stepper"):
    ...     r = simulate(Scenario(duration=0.3), "smooth")
    >>> type(r).__name__, r.events()[1]
    ('Result', (0.276, 'input_transition'))
    """
    return _engine_block(_engine(engine))


@contextmanager
def _engine_block(engine: str):
    token = _ENGINE.set(engine)
    try:
        yield
    finally:
        _ENGINE.reset(token)


def _engine(engine) -> str:
    """The backend :func:`simulate` uses: ``engine``, or the block's default."""
    if engine is None:
        return _ENGINE.get()
    if engine not in ENGINES:
        raise ValueError(f"engine must be 'kernel', 'stepper' or 'generic', got {engine!r}")
    return engine
