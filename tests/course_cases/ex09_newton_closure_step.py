"""ex09: the error virtual chain, its closure error and one Newton step on N_s."""

from . import model_answer, mutant

A = "ex09_newton_closure_step"
POINTS = {"test_closure_error": 2.0, "test_newton_step": 4.0}
SPELLED_OUT = ("q[secondaries] += np.linalg.solve(N_s, -e)",
               "c = np.linalg.solve(np.eye(2) - R, p)", "if np.linalg.cond(N_s) > 1e9:",
               "_checking.graded(", "def _twist_of(z_f, a_f, z_b, a_b):", "_square_step",
               "def _p3r_solved(q):")


def _with_step(old: str, new: str) -> dict[str, str]:
    return {"closure_error": model_answer(A, "closure_error"),
            "newton_step": mutant(A, "newton_step", old, new)}


def _with_error(old: str, new: str) -> dict[str, str]:
    return {"closure_error": mutant(A, "closure_error", old, new),
            "newton_step": model_answer(A, "newton_step")}


WRONG = {
    # +e instead of -e: every step doubles the error instead of squaring it
    "sign_flipped": (lambda: _with_step("np.linalg.solve(N_s, -e)", "np.linalg.solve(N_s, e)"),
                     3.0, "the error grows"),
    # a least-squares step over every joint: it closes the loop but moves the primaries
    "primaries_moved": (lambda: _with_step(
        "q[secondaries] += np.linalg.solve(N_s, -e)",
        "q += np.linalg.lstsq(network(q), -e, rcond=None)[0]"), 3.0, "The primaries moved"),
    # half a step: the error only halves (linear convergence)
    "half_step": (lambda: _with_step("+= np.linalg.solve", "+= 0.5 * np.linalg.solve"),
                  3.0, "half the Newton step"),
    # the step applied twice: the error does not fall
    "twice_the_step": (lambda: _with_step("+= np.linalg.solve", "+= 2 * np.linalg.solve"),
                       3.0, "twice the Newton step"),
    # no singularity test: np.linalg.solve returns a huge step at a rounded-off singularity
    "no_singular_check": (lambda: _with_step("if np.linalg.cond(N_s) > 1e9:", "if False:"),
                          5.0, "N_s is singular here"),
    # the pose difference (dphi, dx, dy) instead of the twist's v at O
    "pose_difference": (lambda: _with_error("return np.array([w, w * c[1], -w * c[0]])",
                                            "return np.array([w, x_f - px, y_f - py])"),
                        4.0, "That is the pose difference"),
    # the turn not wrapped into -pi ... pi
    "not_wrapped": (lambda: _with_error(
        "w = (phi[3] - rz + math.pi) % (2 * math.pi) - math.pi", "w = phi[3] - rz"),
        5.0, "omega is not wrapped"),
}

#: robustness students (see tests/teaching/test_course.py and ex01_compute_a_screw.EXTRA)
EXTRA = {
    # right, another way: complex numbers for the error twist, the singular values for
    # the test of N_s and a least-squares solve for the step
    "different": (lambda: {"closure_error": '''def closure_error(q, lengths):
    q = np.asarray(q, dtype=float)
    z_f = complex(np.sum(np.asarray(lengths) * np.exp(1j * np.cumsum(q[:4]))))
    w = (float(np.sum(q[:4])) - q[6] + math.pi) % (2 * math.pi) - math.pi
    turn = complex(math.cos(w), math.sin(w))
    p = z_f - turn * complex(q[4], q[5])
    if w == 0.0:
        return np.array([0.0, p.real, p.imag])
    v = -1j * w * p / (1 - turn)     # the velocity at O of the turn about p / (1 - e^iw)
    return np.array([w, v.real, v.imag])''',
                           "newton_step": '''def newton_step(q, secondaries, closure, network):
    q = np.array(q, dtype=float)
    N_s = np.asarray(network(q), dtype=float)[:, secondaries]
    s = np.linalg.svd(N_s, compute_uv=False)
    if not s[-1] * 1e9 >= s[0]:
        raise ValueError("N_s is singular here: no Newton step")
    q[secondaries] = q[secondaries] + np.linalg.lstsq(
        N_s, -np.asarray(closure(q), dtype=float), rcond=None)[0]
    return q'''}, 6.0),
    # right, through a routine the policy allows: the library's wrap of an angle
    "allowed_call": (lambda: {"closure_error": "from p3rlib.kinematics.screws import "
                                               "wrap_angle\n\n\n" + mutant(
        A, "closure_error", "(phi[3] - rz + math.pi) % (2 * math.pi) - math.pi",
        "wrap_angle(phi[3] - rz)"),
                              "newton_step": model_answer(A, "newton_step")}, 6.0),
    # the library's closure error and its Newton iteration, which the policy forbids
    "forbidden_call": (lambda: {"closure_error": '''def closure_error(q, lengths):
    arm4 = planar_arm(lengths, names=FOURR_JOINTS[:4])
    mech4 = ClosedMechanism([("1", arm4, ppr_chain())], joint_order=FOURR_JOINTS)
    return mech4.closure_error(q)''',
                                "newton_step": '''def newton_step(q, secondaries, closure, network):
    q = np.array(q, dtype=float)
    close_circuits(q, secondaries, closure, lambda x: np.asarray(network(x))[:, secondaries],
                   max_iter=1, accept=math.inf)
    return q'''}, 0.0),
}
