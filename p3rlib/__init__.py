"""p3rlib: screw theory, the Kirchhoff-Davies method and smooth model switching.

A reproduction and teaching library for *Smooth transitions in trajectory profiles
for redundant robots performing secondary tasks* (the P3R experiment).

Modules, lowest first (each imports only those before it)::

    screws -> graph -> davies -> chains -> p3r -> switching -> simulate -> plots/widgets/CLI
"""

from . import chains, davies, graph, screws
from .chains import ClosedMechanism, OpenChain, check_virtual_chain, ppr_chain, rpr_chain
from .davies import DaviesModel, PrimaryChoiceError, SingularNetworkError, network_matrix
from .graph import Circuit, Joint, MechanismGraph
from .p3r import JOINTS, P3R
from .scenario import Scenario, Trajectory, load_scenario
from .simulate import Result
from .simulate import simulate as simulate  # the function; the module stays importable

__version__ = "0.1.0"

__all__ = [
    "screws", "graph", "davies", "chains",
    "Joint", "Circuit", "MechanismGraph",
    "DaviesModel", "SingularNetworkError", "PrimaryChoiceError", "network_matrix",
    "OpenChain", "ClosedMechanism", "ppr_chain", "rpr_chain", "check_virtual_chain",
    "JOINTS", "P3R", "Scenario", "Trajectory", "load_scenario", "Result", "simulate",
]
