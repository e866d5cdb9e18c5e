"""ex06: the P3R network matrix of Eq. (9), split into models 1 and 2."""

from . import model_answer, mutant

A = "ex06_p3r_network_matrix"
POINTS = {"test_p3r_network": 4.0, "test_split_models": 4.0}
SPELLED_OUT = ("sign * screws[joint]", "np.array([1.0, y, -x])", "_checking.graded(",
               "_expected_network", "_p3r_pose(0.9, 0.7, 0.5, -1.2)",
               '2: ["rz", "px", "py", "pr"]')
WRONG = {
    # the virtual chains' screws not flipped: every sign of the circuits ignored
    "no_signs": (lambda: {
        "p3r_network": mutant(A, "p3r_network", "sign * screws[joint]", "screws[joint]"),
        "split_models": model_answer(A, "split_models")}, 4.0, "some signs are not"),
    # s x s0 instead of s0 x s
    "s_cross_s0": (lambda: {
        "p3r_network": mutant(A, "p3r_network", "np.array([1.0, y, -x])",
                              "np.array([1.0, -y, x])"),
        "split_models": model_answer(A, "split_models")}, 4.0, "That is s x s0"),
    # the primaries of model 2 in the wrong order (pr first)
    "wrong_order": (lambda: {
        "p3r_network": model_answer(A, "p3r_network"),
        "split_models": mutant(A, "split_models", '2: ["rz", "px", "py", "pr"]',
                               '2: ["pr", "rz", "px", "py"]')}, 6.0,
        "Right columns, wrong order"),
}

#: robustness students (see tests/teaching/test_course.py and ex01_compute_a_screw.EXTRA)
_SPLIT = '''def split_models(N, model):
    primaries = {1: ["A", "rz", "px", "py"], 2: ["rz", "px", "py", "pr"]}[model]
    p_cols = [JOINTS.index(j) for j in primaries]
    N = np.array(N, dtype=float)
    return N[:, p_cols], np.delete(N, p_cols, axis=1)'''
EXTRA = {
    # right, another way: one block of three rows per circuit, stacked; N_s by deletion
    "different": (lambda: {"p3r_network": '''def p3r_network(positions, directions, circuits):
    column = {n: np.array([1.0, p[1], -p[0]]) for n, p in positions.items()}
    column.update({n: np.array([0.0, *d]) for n, d in directions.items()})
    blocks = []
    for joints, signs in circuits:
        block = np.zeros((3, len(JOINTS)))
        for joint, sign in zip(joints, signs):
            block[:, JOINTS.index(joint)] = sign * column[joint]
        blocks.append(block)
    return np.vstack(blocks)''', "split_models": _SPLIT}, 8.0),
    # right, through a routine the policy allows: the planar form of its own spatial screws
    "allowed_call": (lambda: {"p3r_network": '''from p3rlib.kinematics.screws import to_planar


def p3r_network(positions, directions, circuits):
    z = np.array([0.0, 0.0, 1.0])
    screws = {n: to_planar(np.concatenate([z, np.cross([x, y, 0.0], z)]))
              for n, (x, y) in positions.items()}
    screws.update({n: to_planar(np.array([0.0, 0.0, 0.0, ux, uy, 0.0]))
                   for n, (ux, uy) in directions.items()})
    N = np.zeros((3 * len(circuits), len(JOINTS)))
    for k, (joints, signs) in enumerate(circuits):
        for joint, sign in zip(joints, signs):
            N[3 * k:3 * k + 3, JOINTS.index(joint)] = sign * screws[joint]
    return N''', "split_models": _SPLIT}, 8.0),
    # the library's screws and its split of N, which the policy forbids
    "forbidden_call": (lambda: {"p3r_network": '''from p3rlib.kinematics.screws import (
    planar_prismatic, planar_revolute)


def p3r_network(positions, directions, circuits):
    screws = {n: planar_revolute(p) for n, p in positions.items()}
    screws.update({n: planar_prismatic(d) for n, d in directions.items()})
    N = np.zeros((3 * len(circuits), len(JOINTS)))
    for k, (joints, signs) in enumerate(circuits):
        for joint, sign in zip(joints, signs):
            N[3 * k:3 * k + 3, JOINTS.index(joint)] = sign * screws[joint]
    return N''', "split_models": '''def split_models(N, model):
    return robot.model(model).split(N)'''}, 0.0),
}
