"""p3rlib: screw theory, the Kirchhoff-Davies method and smooth model switching.

A reproduction and teaching library for *Smooth transitions in trajectory profiles
for redundant robots performing secondary tasks* (the P3R experiment).

Subpackages, lowest layer first; each imports only those before it (import-linter
contracts in ``pyproject.toml`` check it in CI)::

    files -> kinematics -> arms -> p3r -> studies -> viz -> teaching, cli

The most used names are re-exported here::

    import p3rlib
    sc = p3rlib.load_scenario({"t_in": 0.25})
    run = p3rlib.simulate(sc, "smooth")
"""

from . import kinematics, p3r
from .kinematics import (
    Circuit,
    ClosedMechanism,
    DaviesModel,
    Joint,
    MechanismGraph,
    OpenChain,
    PrimaryChoiceError,
    SingularNetworkError,
    check_virtual_chain,
    network_matrix,
    ppr_chain,
    rpr_chain,
)
from .p3r import (
    JOINTS,
    P3R,
    Result,
    Scenario,
    Trajectory,
    load_scenario,
    simulate,
    simulate_batch,
)

__version__ = "0.1.0"

__all__ = [
    "kinematics", "p3r",
    "Joint", "Circuit", "MechanismGraph",
    "DaviesModel", "SingularNetworkError", "PrimaryChoiceError", "network_matrix",
    "OpenChain", "ClosedMechanism", "ppr_chain", "rpr_chain", "check_virtual_chain",
    "JOINTS", "P3R", "Scenario", "Trajectory", "load_scenario", "Result", "simulate",
    "simulate_batch",
]
