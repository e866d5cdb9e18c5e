"""ex08: the fundamental circuits of a six-bar, its network matrix and its joint rates."""

from . import model_answer, mutant

A = "ex08_sixbar_circuits"
POINTS = {"test_fundamental_circuits": 4.0, "test_sixbar_network": 2.0,
          "test_joint_rates": 2.0}
SPELLED_OUT = ("for name, sign in tree_path(to, frm):", "[1.0, y, -x]",
               "-np.linalg.solve(N[:, others], N[:, driver])", "_checking.graded(",
               "_incidence_circuits", "_rates_by_differences", '"Stephenson, tree O2 A B E F"')


def _others(**answers):
    """The model answers of the other answer cells, with the given cells replaced."""
    cells = {gid: model_answer(A, gid)
             for gid in ("fundamental_circuits", "sixbar_network", "joint_rates")}
    cells.update(answers)
    return cells


WRONG = {
    # the arc directions ignored: every entry 0 or +1
    "signs_ignored": (lambda: _others(fundamental_circuits=mutant(
        A, "fundamental_circuits", "return B", "return np.abs(B)")), 4.0,
        "the arc directions are ignored"),
    # one column per circuit instead of one row: the 7 x 2 transpose
    "transposed": (lambda: _others(fundamental_circuits=mutant(
        A, "fundamental_circuits", "return B", "return B.T")), 4.0, "the transpose of B"),
    # every circuit walked the other way: its chord has -1
    "against_the_chord": (lambda: _others(fundamental_circuits=mutant(
        A, "fundamental_circuits", "return B", "return -B")), 4.0,
        "walked against its chord"),
    # s x s0 instead of s0 x s
    "s_cross_s0": (lambda: _others(sixbar_network=mutant(
        A, "sixbar_network", "[1.0, y, -x]", "[1.0, -y, x]")), 6.0, "That is s x s0"),
    # q_dot_s = +N_s^-1 N_p q_dot_p: the minus sign of Eq. (7) lost
    "plus_sign": (lambda: _others(joint_rates=mutant(
        A, "joint_rates", "= -np.linalg.solve(", "= np.linalg.solve(")), 6.0,
        "the wrong sign"),
}

#: robustness students (see tests/teaching/test_course.py and ex01_compute_a_screw.EXTRA)
_CIRCUITS_BFS = '''def fundamental_circuits(joints, tree):
    names = list(joints)
    steps = {}
    for name in tree:
        frm, to = joints[name]
        steps.setdefault(frm, []).append((to, name, 1.0))    # along the arc
        steps.setdefault(to, []).append((frm, name, -1.0))   # against it
    rows = []
    for chord in (n for n in names if n not in tree):
        frm, to = joints[chord]
        came, queue = {to: None}, [to]                        # breadth-first from `to`
        while queue:
            link = queue.pop(0)
            for other, name, sign in steps.get(link, []):
                if other not in came:
                    came[other] = (link, name, sign)
                    queue.append(other)
        row = np.zeros(len(names))
        row[names.index(chord)] = 1.0
        link = frm
        while came[link] is not None:                         # back from `frm` to `to`
            link, name, sign = came[link]
            row[names.index(name)] = sign
        rows.append(row)
    return np.array(rows).reshape(len(rows), len(names))'''
EXTRA = {
    # right, another way: a breadth-first search with the way each link was reached, the
    # network matrix block by block, the rates from the whole system with the driver pinned
    "different": (lambda: {"fundamental_circuits": _CIRCUITS_BFS,
                           "sixbar_network": '''def sixbar_network(points, B):
    B = np.asarray(B, dtype=float)
    S = [np.array([1.0, y, -x]) for x, y in points.values()]
    N = np.zeros((3 * B.shape[0], B.shape[1]))
    for k in range(B.shape[0]):
        for j in range(B.shape[1]):
            N[3 * k:3 * k + 3, j] = B[k, j] * S[j]
    return N''', "joint_rates": '''def joint_rates(N, driver):
    N = np.asarray(N, dtype=float)
    A = np.vstack([N, np.eye(N.shape[1])[driver]])
    b = np.zeros(A.shape[0])
    b[-1] = 1.0
    return np.linalg.lstsq(A, b, rcond=None)[0]'''}, 8.0),
    # right, through a routine the policy allows: the planar form of its own spatial screws
    "allowed_call": (lambda: _others(sixbar_network='''from p3rlib.kinematics.screws import (
    to_planar)


def sixbar_network(points, B):
    z = np.array([0.0, 0.0, 1.0])
    screws = np.array([to_planar(np.concatenate([z, np.cross([x, y, 0.0], z)]))
                       for x, y in points.values()]).T
    return np.vstack([screws * row for row in np.asarray(B, dtype=float)])'''), 8.0),
    # the library's circuits and screws, which the policy forbids (joint_rates left blank)
    "forbidden_call": (lambda: {"fundamental_circuits": '''def fundamental_circuits(joints, tree):
    graph = MechanismGraph([Joint(name, *arc) for name, arc in joints.items()])
    return graph.circuit_matrix(graph.circuits(tree=list(tree)))''',
                                "sixbar_network": '''def sixbar_network(points, B):
    B = np.asarray(B, dtype=float)
    screws = np.array([planar_revolute(p) for p in points.values()]).T
    return np.vstack([screws * row for row in B])''',
                                "joint_rates": '''def joint_rates(N, driver):
    raise NotImplementedError()'''}, 0.0),
}
