"""Generic redundant arms: the method of the paper beyond the P3R.

Any serial arm, planar or spatial, closed by virtual chains (Sec. 3.3, 4):

* :mod:`~p3rlib.arms.arm`: :class:`Arm`, joints by their home screws, product of
  exponentials, space Jacobian, named points on links;
* :mod:`~p3rlib.arms.catalog`: the Franka Emika Panda from its published DH table,
  and the paper's P3R as a planar :class:`Arm`;
* :mod:`~p3rlib.arms.tasks`: the main task (PPR / 3P3R chain to the tool) and the
  secondary tasks (clearance of a point or of a whole link to a circle / sphere, a
  joint-limit margin), closed into a :class:`TaskMechanism`;
* :mod:`~p3rlib.arms.models`: Davies models from chosen primaries, and proposals
  ranked by the unit-free condition number;
* :mod:`~p3rlib.arms.switching` and :mod:`~p3rlib.arms.policy`: the four conditions,
  the quintic and quartic transitions and the abrupt and smooth policies (Sec. 4.3,
  5), for any watched coordinate (the P3R's :mod:`p3rlib.p3r.switching` and
  :mod:`p3rlib.p3r.policy` are these);
* :mod:`~p3rlib.arms.loop`: the time loop (Eq. 7, 8 and the error virtual chain)
  over a pair of models, abrupt or smooth, for any :class:`TaskMechanism` with one
  secondary task (:func:`simulate_arm`);
* :mod:`~p3rlib.arms.examples`: the P3R experiment on that loop, and the Panda's
  elbow (or its whole forearm) kept clear of a sphere while its flange follows a
  circle;
* :mod:`~p3rlib.arms.robots`: where the URDFs of the ``[robots]`` extra
  (Pinocchio, example-robot-data) are installed;
* :mod:`~p3rlib.arms.urdf`: an :class:`Arm` from a URDF's chain between two links
  (:func:`arm_from_urdf`, :func:`urdf_arm`; Pinocchio is imported on first use);
* :mod:`~p3rlib.arms.scenarios`: any spatial arm's tool on a circle with a point kept
  clear of a sphere (:func:`circle_scenario`, ``simulate --robot PATH.urdf``);
* :mod:`~p3rlib.arms.io`: a run of the P3R or of any arm as CSV (:func:`write_csv`,
  :func:`read_csv`);
* :mod:`~p3rlib.arms.actuators` and :mod:`~p3rlib.arms.dynamics`: published actuator
  limits with their sources, and the torques of a run (recursive Newton-Euler).

It builds on :mod:`p3rlib.kinematics` only (an import-linter layer sits it between
the kinematics core and the P3R).

The package exports what a user calls (below); every other public name stays in
its module (``p3rlib.arms.<module>.<name>``).
"""

# the modules stay attributes of the package
from . import (  # noqa: F401
    actuators,
    arm,
    batch,
    catalog,
    dynamics,
    examples,
    io,
    loop,
    models,
    policy,
    robots,
    scenarios,
    switching,
    tasks,
    urdf,
)
from .arm import Arm, LinkPoint
from .batch import simulate_arm_batch
from .catalog import PANDA_LIMITS, arm_from_modified_dh, p3r_arm, panda_arm
from .examples import (
    PANDA_READY,
    CirclePath,
    p3r_scenario,
    panda_example,
    panda_layout,
)
from .io import read_csv, write_csv
from .loop import (
    METHODS,
    ArmScenario,
    ArmStepper,
    Result,
    policy_for,
    simulate_arm,
    steps,
    time_loop,
)
from .models import PrimaryChoice, model_pair, propose_primaries, select_model
from .policy import AbruptPolicy, Condition, SmoothPolicy, SwitchingPolicy
from .robots import RobotsMissing, urdf_path
from .scenarios import circle_scenario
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
from .tasks import (
    ClearanceTask,
    JointLimitMargin,
    LinkClearanceTask,
    TaskMechanism,
    ToolTask,
    sphere_distance_chain,
)
from .urdf import arm_from_urdf

__all__ = [
    # arms and their screws
    "Arm", "LinkPoint", "panda_arm", "p3r_arm", "arm_from_modified_dh", "PANDA_LIMITS",
    "urdf_path", "RobotsMissing", "arm_from_urdf",
    # tasks closed into a mechanism (Sec. 3.3)
    "ToolTask", "ClearanceTask", "JointLimitMargin", "TaskMechanism", "sphere_distance_chain",
    "LinkClearanceTask",
    # Davies models and their primaries
    "select_model", "propose_primaries", "model_pair", "PrimaryChoice",
    # the switching (Sec. 4.3, 5)
    "CONDITIONS", "MONITORING", "INPUT_TRANSITION", "AVOID_COLLISION", "OUTPUT_TRANSITION",
    "Transition", "quintic", "quartic", "input_transition", "output_transition", "Condition",
    "SwitchingPolicy", "AbruptPolicy", "SmoothPolicy", "policy_for",
    # runs
    "ArmScenario", "Result", "ArmStepper", "simulate_arm", "simulate_arm_batch", "time_loop",
    "steps", "METHODS", "write_csv", "read_csv",
    # the examples
    "p3r_scenario", "panda_layout", "panda_example", "PANDA_READY", "CirclePath",
    "circle_scenario",
]
