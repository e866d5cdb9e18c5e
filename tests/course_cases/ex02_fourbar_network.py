"""ex02: the network matrix of a four-bar, walked both ways."""

from . import mutant

A = "ex02_fourbar_network"
POINTS = {"test_fourbar_network": 6.0}
SPELLED_OUT = ("orientation * np.array([1, 1, 1, -1])", "np.column_stack(",
               "_checking.graded(", "_network_from_the_graph", "[0.6, 1.3]")
WRONG = {
    # the orientation of the walk is ignored: the signs of the -1 walk are flipped
    "sign_flip": (lambda: {"fourbar_network": mutant(
        A, "fourbar_network", "orientation * np.array([1, 1, 1, -1])",
        "np.array([1, 1, 1, -1])")}, 3.0, "Every sign is flipped"),
    # the screws as rows: a 4 x 3 matrix
    "transposed": (lambda: {"fourbar_network": mutant(
        A, "fourbar_network", "np.column_stack(", "np.vstack(")}, 0.0, "transposed"),
}

#: robustness students (see tests/teaching/test_course.py and ex01_compute_a_screw.EXTRA)
EXTRA = {
    # right, another way: all four screws as the rows of one array, signed at once
    "different": (lambda: {"fourbar_network": '''def fourbar_network(joints, orientation):
    P = np.asarray(joints, dtype=float)
    N = np.vstack([np.ones(len(P)), P[:, 1], -P[:, 0]])
    return N * (orientation * np.array([1.0, 1.0, 1.0, -1.0]))'''}, 6.0),
    # right, through a routine the policy allows: the planar form of its own spatial screw
    "allowed_call": (lambda: {"fourbar_network": '''from p3rlib.kinematics.screws import to_planar


def fourbar_network(joints, orientation):
    columns = []
    for sign, (x, y) in zip((1, 1, 1, -1), np.asarray(joints, dtype=float)):
        s = np.array([0.0, 0.0, 1.0])
        spatial = np.concatenate([s, np.cross([x, y, 0.0], s)])
        columns.append(orientation * sign * to_planar(spatial))
    return np.column_stack(columns)'''}, 6.0),
    # the library's revolute screw, which the policy forbids
    "forbidden_call": (lambda: {"fourbar_network": '''from p3rlib.kinematics.screws import (
    planar_revolute)


def fourbar_network(joints, orientation):
    signs = orientation * np.array([1, 1, 1, -1])
    points = np.asarray(joints, float)
    return np.column_stack([s * planar_revolute(p) for s, p in zip(signs, points)])'''},
        0.0),
    # the visible check's own reference
    "reference": (lambda: {"fourbar_network": "def fourbar_network(joints, orientation):\n"
                                               "    return exercises._fourbar_network(joints, "
                                               "orientation)"}, 0.0),
}
