"""ex03: which choices of primaries are admissible."""

from . import mutant

A = "ex03_choose_primaries"
POINTS = {"test_is_admissible": 6.0}
SPELLED_OUT = ("-np.array([1.0, y_t, -x_t])", "if n not in primaries", "_checking.graded(",
               "_admissible_by_hadamard", "[0.4, -0.6, 0.9, 0.2]")
WRONG = {
    # N_s built from the primaries' columns instead of the secondaries'
    "wrong_choice": (lambda: {"is_admissible": mutant(
        A, "is_admissible", "if n not in primaries", "if n in primaries")},
        2.0, "secondaries"),
    # the angles read as degrees: right wherever the singular choices survive scaling the
    # angles (the bent, stretched and level poses, the invalid choices), wrong at the two
    # folded poses
    "degrees": (lambda: {"is_admissible": mutant(
        A, "is_admissible", "phi = np.cumsum(q)", "phi = np.cumsum(np.radians(q))")},
        4.0, "is singular here"),
}

#: robustness students (see tests/teaching/test_course.py and ex01_compute_a_screw.EXTRA)
EXTRA = {
    # right, with the library's mechanism (the notebook allows it): the 4R closed by a
    # PPR chain, the primaries checked by the library, N_s by the library's split
    "allowed_call": (lambda: {"is_admissible": '''from p3rlib.kinematics import (ClosedMechanism,
                               planar_arm, ppr_chain)
from p3rlib.kinematics.davies import PrimaryChoiceError


def is_admissible(primaries, q, lengths):
    arm = planar_arm(lengths, names=exercises.FOURR_JOINTS[:4])
    T = arm.pose(q)
    q_full = np.concatenate([q, [T[0, 2], T[1, 2], math.atan2(T[1, 0], T[0, 0])]])
    mech = ClosedMechanism([("1", arm, ppr_chain())], joint_order=exercises.FOURR_JOINTS)
    try:
        model = mech.model(tuple(primaries))
    except (PrimaryChoiceError, ValueError, KeyError, TypeError):
        return False
    _, N_s = model.split(mech.network_matrix(q_full))
    return bool(np.linalg.cond(N_s) < 1e9)'''}, 6.0),
    # right, another way: the joint centres as complex numbers, N_s singular when its
    # smallest singular value vanishes next to its largest
    "different": (lambda: {"is_admissible": '''def is_admissible(primaries, q, lengths):
    names = exercises.FOURR_JOINTS
    if len(primaries) != 4 or len(set(primaries)) != 4 or any(p not in names for p in primaries):
        return False
    z = np.concatenate([[0.0], np.cumsum(np.asarray(lengths) * np.exp(1j * np.cumsum(q)))])
    column = {f"j{k + 1}": [1.0, z[k].imag, -z[k].real] for k in range(4)}
    column.update(px=[0.0, -1.0, 0.0], py=[0.0, 0.0, -1.0], rz=[-1.0, -z[4].imag, z[4].real])
    N_s = np.array([column[n] for n in names if n not in primaries]).T
    s = np.linalg.svd(N_s, compute_uv=False)
    return bool(s[-1] > 1e-9 * s[0])'''}, 6.0),
    # the visible check's own reference (the policy forbids only p3rlib.teaching here, so
    # this is also the assignment's forbidden library call)
    "reference": (lambda: {"is_admissible": "def is_admissible(primaries, q, lengths):\n"
                                             "    return exercises._admissible(primaries, q, "
                                             "lengths)[0]"}, 0.0),
}
