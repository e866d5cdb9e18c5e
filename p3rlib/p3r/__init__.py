"""The paper's robot: the P3R with its two virtual chains, the switching, the time loop.

What a user calls is here (the façade below); the modules hold the rest:

* :mod:`~p3rlib.p3r.robot`: the P3R closed by the PPR and RPR chains, models 1
  and 2 (Sec. 6, Eq. 9-11);
* :mod:`~p3rlib.p3r.switching`: the four conditions, the quintic and quartic
  transitions (Sec. 4.3, 5);
* :mod:`~p3rlib.p3r.scenario`: the experiment's parameters (Sec. 7);
* :mod:`~p3rlib.p3r.policy` and :mod:`~p3rlib.p3r.simulation`: the switching
  policies, and ``simulate``: the library's one time loop
  (:func:`p3rlib.arms.loop.steps`) over a backend that forms and solves ``N(q)``:
  the float kernel (:mod:`~p3rlib.p3r.kernel`, closed-form solves, the default),
  the generic arm backend (:mod:`~p3rlib.p3r.stepper`: a run's result, start pose
  and step methods) or the chains' own kinematics; :mod:`~p3rlib.p3r.stepping`:
  that loop one step at a time, for teaching; :mod:`~p3rlib.p3r.batch`: many runs
  in lock-step;
* :mod:`~p3rlib.p3r.io`: a run as CSV; :mod:`~p3rlib.p3r.robot_symbols`: the
  P3R's points in sympy.
"""

# the modules stay attributes of the package (p3rlib.p3r.simulation is the module)
from . import (  # noqa: F401
    batch,
    io,
    kernel,
    policy,
    robot,
    robot_symbols,
    scenario,
    simulation,
    stepper,
    stepping,
    switching,
)
from .batch import simulate_batch
from .io import read_csv, write_csv
from .policy import AbruptPolicy, Condition, SmoothPolicy, SwitchingPolicy, policy_for
from .robot import JOINTS, MODEL1_PRIMARIES, MODEL2_PRIMARIES, P3R, closed_form_configuration
from .robot_symbols import p3r_point_symbols, p3r_values
from .scenario import PAPER_DEFAULTS, Scenario, Trajectory, load_scenario
from .simulation import (
    ENGINES,
    METHODS,
    Result,
    Stepper,
    default_engine,
    initial_configuration,
    robot_of,
    simulate,
)
from .stepping import LoopStep, SteppedRun, TimeLoop, closed_form_deviation, predict_step, run_steps
from .switching import (
    AVOID_COLLISION,
    CONDITIONS,
    INPUT_TRANSITION,
    MONITORING,
    OUTPUT_TRANSITION,
    Transition,
    input_transition,
    output_transition,
    quartic,
    quintic,
)

__all__ = [
    # the robot (Sec. 6)
    "P3R", "JOINTS", "MODEL1_PRIMARIES", "MODEL2_PRIMARIES", "closed_form_configuration",
    "p3r_point_symbols", "p3r_values",
    # the experiment (Sec. 7)
    "Scenario", "Trajectory", "load_scenario", "PAPER_DEFAULTS",
    # the switching (Sec. 4.3, 5)
    "CONDITIONS", "MONITORING", "INPUT_TRANSITION", "AVOID_COLLISION", "OUTPUT_TRANSITION",
    "Transition", "quintic", "quartic", "input_transition", "output_transition",
    "Condition", "SwitchingPolicy", "AbruptPolicy", "SmoothPolicy", "policy_for",
    # runs
    "simulate", "simulate_batch", "Result", "METHODS", "ENGINES", "default_engine",
    "initial_configuration", "robot_of", "read_csv", "write_csv",
    # the loop one step at a time (notebook 05b)
    "Stepper", "TimeLoop", "LoopStep", "SteppedRun", "run_steps", "predict_step",
    "closed_form_deviation",
]
