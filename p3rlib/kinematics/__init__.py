"""The kinematics core: screws, mechanism graphs, the Davies method, virtual chains.

It knows nothing of the paper's robot (an import-linter contract keeps it so):

* :mod:`~p3rlib.kinematics.screws`: normalized screws and twists, exponentials,
  adjoints (Sec. 3.1, Eq. 1-2);
* :mod:`~p3rlib.kinematics.graph`: directed mechanism graphs and their circuits
  (Sec. 3.4);
* :mod:`~p3rlib.kinematics.davies`: the network matrix, the primary/secondary
  split and a unit-free singularity test (Sec. 3.2, Eq. 3-8);
* :mod:`~p3rlib.kinematics.chains`: open chains, the PPR, RPR and 3P3R virtual
  chains and closed mechanisms (Sec. 3.3);
* :mod:`~p3rlib.kinematics.closure`: the error virtual chain, Newton steps that
  close every circuit (Sec. 4.1); :mod:`~p3rlib.kinematics.integration`: one step of
  Eq. (8) as every engine takes it (the predictor, the closure's settings, the branch
  guard);
* :mod:`~p3rlib.kinematics.polynomials`: polynomial trajectory segments;
* :mod:`~p3rlib.kinematics.mechanisms` (four-bar, slider-crank, planar arms) and
  :mod:`~p3rlib.kinematics.symbolic` (the same screws in sympy) for teaching.
"""

from . import chains, closure, davies, graph, integration, mechanisms, polynomials, screws, symbolic
from .chains import *  # noqa: F401,F403
from .closure import *  # noqa: F401,F403
from .davies import *  # noqa: F401,F403
from .graph import *  # noqa: F401,F403
from .integration import *  # noqa: F401,F403
from .mechanisms import *  # noqa: F401,F403
from .polynomials import *  # noqa: F401,F403
from .screws import *  # noqa: F401,F403

__all__ = ["symbolic", *chains.__all__, *closure.__all__, *davies.__all__, *graph.__all__,
           *integration.__all__, *mechanisms.__all__,
           *polynomials.__all__, *screws.__all__]
