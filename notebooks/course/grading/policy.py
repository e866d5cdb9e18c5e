"""The library policy of each assignment: routines that its answers may not call.

Each notebook states its policy in a markdown cell that starts with "**Library
policy.**" and names every routine listed here (tests/teaching/test_course.py checks
that). While grading, :mod:`grading.runner` replaces each of them, wherever
p3rlib binds it, by a guard that fails the case when the student's code calls
it. ``p3rlib.teaching`` (the checks and their references) is never available to
the graded code.
"""

_SCREWS = [("p3rlib.kinematics.screws", name)
           for name in ("screw", "revolute", "prismatic", "helical", "planar_revolute",
                        "planar_prismatic", "twist", "velocity_at")]
_NETWORK = [("p3rlib.kinematics.davies", "network_matrix"),
            ("p3rlib.kinematics.davies", "DaviesModel.network_matrix"),
            ("p3rlib.kinematics.chains", "ClosedMechanism.network_matrix")]

#: {assignment: [(module, qualified name), ...]}
FORBIDDEN = {
    "ex01_compute_a_screw": _SCREWS,
    "ex02_fourbar_network": _SCREWS + _NETWORK,
    "ex04_output_quartic": [("p3rlib.p3r.switching", name)
                            for name in ("quartic", "quartic_coefficients",
                                         "quartic_coefficients_symbolic",
                                         "output_transition", "transition_rows")],
    "ex06_p3r_network_matrix": _SCREWS + _NETWORK + [
        ("p3rlib.p3r.robot", "P3R.network_matrix"),
        ("p3rlib.kinematics.davies", "DaviesModel.split")],
    # (p3rlib.p3r.policy's classes inherit decide from p3rlib.arms.policy's, which is
    # guarded too; may_change says where the cycle moves on, which with the cycle's
    # order is the whole decision)
    "ex07_switching_state_machine": [("p3rlib.p3r.policy", "SmoothPolicy.decide"),
                                     ("p3rlib.p3r.policy", "SwitchingPolicy.decide"),
                                     ("p3rlib.arms.policy", "SmoothPolicy.decide"),
                                     ("p3rlib.arms.policy", "may_change")],
    # the capstone: the library's smooth method is what the student writes, so its
    # polynomials, its decisions and the policies' entry points are all forbidden
    "ex10_switching_lab": [("p3rlib.arms.switching", name)
                           for name in ("quintic", "quartic", "quintic_coefficients",
                                        "quartic_coefficients", "quintic_coefficients_symbolic",
                                        "quartic_coefficients_symbolic", "input_transition",
                                        "output_transition", "transition_rows", "_derive")]
    + [("p3rlib.arms.policy", name)
       for name in ("SmoothPolicy.decide", "SmoothPolicy.enter", "SmoothPolicy.next",
                    "SmoothPolicy.output_boundary", "AbruptPolicy.next",
                    "next_deferring_matched", "may_change", "dip_margin_next")]
    + [("p3rlib.studies.limits", "shortest_quintic")],
    "ex08_sixbar_circuits": _SCREWS + _NETWORK + [
        ("p3rlib.kinematics.graph", "MechanismGraph.circuits"),
        ("p3rlib.kinematics.graph", "MechanismGraph.circuit_matrix"),
        ("p3rlib.kinematics.graph", "MechanismGraph.circuit_from_walk")],
    "ex09_newton_closure_step": [
        ("p3rlib.kinematics.chains", "ClosedMechanism.closure_error"),
        ("p3rlib.kinematics.chains", "ClosedMechanism.close"),
        ("p3rlib.kinematics.closure", "close_circuits"),
        ("p3rlib.kinematics.screws", "log_pose")],
}
