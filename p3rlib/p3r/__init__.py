"""The paper's robot: the P3R with its two virtual chains, the switching, the time loop.

* :mod:`~p3rlib.p3r.robot`: the P3R closed by the PPR and RPR chains, models 1
  and 2 (Sec. 6, Eq. 9-11);
* :mod:`~p3rlib.p3r.switching`: the four conditions, the quintic and quartic
  transitions (Sec. 4.3, 5);
* :mod:`~p3rlib.p3r.scenario`: the experiment's parameters (Sec. 7);
* :mod:`~p3rlib.p3r.policy` and :mod:`~p3rlib.p3r.simulation`: the switching
  policies and the time loop that runs them (:mod:`~p3rlib.p3r.stepper`: a run's
  result, start pose and step methods, below both the loop and the float kernel,
  so neither imports the other); :mod:`~p3rlib.p3r.stepping`: that
  loop one step at a time; :mod:`~p3rlib.p3r.kernel`: the same loop in floats with
  closed-form solves (what ``simulate`` runs); :mod:`~p3rlib.p3r.batch`: many runs
  in lock-step;
* :mod:`~p3rlib.p3r.io`: a run as CSV; :mod:`~p3rlib.p3r.robot_symbols`: the
  P3R's points in sympy.
"""

from . import io, policy, robot, robot_symbols, scenario, simulation, switching
from .io import *  # noqa: F401,F403
from .policy import *  # noqa: F401,F403
from .robot import *  # noqa: F401,F403
from .robot_symbols import *  # noqa: F401,F403
from .scenario import *  # noqa: F401,F403
from .simulation import *  # noqa: F401,F403
from .switching import *  # noqa: F401,F403

__all__ = [*io.__all__, *policy.__all__, *robot.__all__, *robot_symbols.__all__, *scenario.__all__,
           *simulation.__all__, *switching.__all__]

from . import batch, kernel, stepping  # noqa: E402
from .batch import *  # noqa: E402,F401,F403
from .kernel import *  # noqa: E402,F401,F403
from .stepping import *  # noqa: E402,F401,F403

__all__ += [*batch.__all__, *kernel.__all__, *stepping.__all__]
