"""ex04: the output quartic from its five boundary conditions."""

from . import mutant

A = "ex04_output_quartic"
POINTS = {"test_output_quartic": 5.0}
SPELLED_OUT = ("a0 / 2", "(T * da - 2 * dv)", "_checking.graded(",
               "_quartic_from_the_conditions", "1.5, -3.0, 0.4")
WRONG = {
    # c2 = a0 instead of a0 / 2
    "no_half": (lambda: {"output_quartic": mutant(
        A, "output_quartic", "c2 = q0, v0, a0 / 2", "c2 = q0, v0, a0")}, 1.0, "c2 = a0 / 2"),
}

#: robustness students (see tests/teaching/test_course.py and ex01_compute_a_screw.EXTRA)
EXTRA = {
    # right, another way: the 5 x 5 system solved with numpy
    "different": (lambda: {"output_quartic": '''def output_quartic(q0, v0, a0, v1, a1, T):
    A = np.array([[1, 0, 0, 0, 0], [0, 1, 0, 0, 0], [0, 0, 2, 0, 0],
                  [0, 1, 2 * T, 3 * T**2, 4 * T**3], [0, 0, 2, 6 * T, 12 * T**2]], float)
    return np.linalg.solve(A, [q0, v0, a0, v1, a1])'''}, 5.0),
    # right, through a routine the policy allows: the library's Polynomial gives the end
    # rate and acceleration of each unknown coefficient (they are linear in c3, c4)
    "allowed_call": (lambda: {"output_quartic": '''from p3rlib.kinematics.polynomials import (
    Polynomial)


def output_quartic(q0, v0, a0, v1, a1, T):
    start = [q0, v0, a0 / 2]

    def end(c):
        _, v, a = Polynomial(tuple(float(x) for x in c)).state(T)
        return np.array([v, a])

    base = end(start + [0.0, 0.0])
    M = np.column_stack([end([0, 0, 0, 1, 0]), end([0, 0, 0, 0, 1])])
    return np.array(start + list(np.linalg.solve(M, np.array([v1, a1]) - base)))'''}, 5.0),
    # the library's quartic, which the notebook forbids
    "forbidden_call": (lambda: {"output_quartic": '''from p3rlib.p3r.switching import quartic


def output_quartic(q0, v0, a0, v1, a1, T):
    return np.array(quartic(0.0, T, (q0, v0, a0), (v1, a1)).coefficients)'''}, 0.0),
    "reference": (lambda: {"output_quartic": "def output_quartic(q0, v0, a0, v1, a1, T):\n"
                                              "    return exercises._quartic(q0, v0, a0, v1, "
                                              "a1, T)"}, 0.0),
}
