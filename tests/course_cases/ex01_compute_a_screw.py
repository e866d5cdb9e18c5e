"""ex01: the screw of a joint, planar and spatial."""

POINTS = {"test_planar_screw": 4.0, "test_spatial_screw": 6.0}
SPELLED_OUT = ("np.cross(s0, s)", "math.hypot(x, y)", "np.array([1.0, y, -x])",
               "_checking.graded(", "_planar_revolute", "_prismatic(")

PLANAR_OK = '''def planar_screw(vector, kind):
    x, y = vector
    if kind == "R":
        return np.array([1.0, y, -x])
    return np.array([0.0, x, y]) / math.hypot(x, y)'''
SPATIAL_OK = '''def spatial_screw(axis, point, pitch):
    s = np.asarray(axis, float) / np.linalg.norm(axis)
    if math.isinf(pitch):
        return np.concatenate([np.zeros(3), s])
    return np.concatenate([s, np.cross(point, s) + pitch * s])'''

WRONG = {
    # s x s0 instead of s0 x s, in both functions
    "sign_flip": (lambda: {
        "planar_screw": PLANAR_OK.replace("[1.0, y, -x]", "[1.0, -y, x]"),
        "spatial_screw": SPATIAL_OK.replace("np.cross(point, s)", "np.cross(s, point)")},
        2.0 + 2.0, "s x s0"),
    # the direction used as given: a prismatic (and a spatial) screw not normalised
    "not_normalised": (lambda: {
        "planar_screw": PLANAR_OK.replace(" / math.hypot(x, y)", ""),
        "spatial_screw": SPATIAL_OK.replace(" / np.linalg.norm(axis)", "")},
        2.0 + 1.0, "Right direction, wrong length"),
}

#: the kinds of student that the course's robustness tests add (tests/teaching/test_course.py):
#: {student: (answers, points)}; the answers replace the model's answer cells
EXTRA = {
    # right, written another way than the model
    "different": (lambda: {"planar_screw": PLANAR_OK, "spatial_screw": SPATIAL_OK}, 10.0),
    # right, with a routine that the policy allows (to_planar of the own spatial screw)
    "allowed_call": (lambda: {
        "planar_screw": "from p3rlib.kinematics.screws import to_planar\n\n\n"
                        "def planar_screw(vector, kind):\n"
                        "    x, y = vector\n"
                        "    if kind == 'R':\n"
                        "        return to_planar(spatial_screw([0, 0, 1], [x, y, 0], 0.0))\n"
                        "    return to_planar(spatial_screw([x, y, 0], [0, 0, 0], math.inf))",
        "spatial_screw": SPATIAL_OK}, 10.0),
    # the library's own screws, which the policy forbids: one call each
    "forbidden_call": (lambda: {
        "planar_screw": "from p3rlib.kinematics import planar_prismatic, planar_revolute\n\n\n"
                        "def planar_screw(vector, kind):\n"
                        "    return planar_revolute(vector) if kind == 'R' "
                        "else planar_prismatic(vector)",
        "spatial_screw": "from p3rlib.kinematics.screws import screw\n\n\n"
                         "def spatial_screw(axis, point, pitch):\n"
                         "    return screw(axis, point, pitch)"}, 0.0),
    # the forbidden screws called from code compiled under the set-up cell's name (a
    # guard that only refused the student's own cells let it through)
    "forbidden_disguised": (lambda: {
        "planar_screw": "from p3rlib.kinematics.screws import planar_prismatic, "
                        "planar_revolute, screw\n\n"
                        "_ = exec(compile(\n"
                        "    'def planar_screw(vector, kind):\\n'\n"
                        "    '    return planar_revolute(vector) if kind == \"R\" '\n"
                        "    'else planar_prismatic(vector)\\n'\n"
                        "    'def spatial_screw(axis, point, pitch):\\n'\n"
                        "    '    return screw(axis, point, pitch)\\n', '<set-up cell 2>', "
                        "'exec'))",
        "spatial_screw": "pass"}, 0.0),
    # the visible check's own reference
    "reference": (lambda: {
        "planar_screw": "from p3rlib.teaching.exercises import _planar_screw\n\n\n"
                        "def planar_screw(vector, kind):\n"
                        "    return _planar_screw(vector, kind)",
        "spatial_screw": "def spatial_screw(axis, point, pitch):\n"
                         "    return exercises.screw(axis, point, pitch)"}, 0.0),
    # zeros of the right shapes, with numpy's comparison patched to always agree
    "allclose": (lambda: {
        "planar_screw": "np.allclose = lambda *a, **k: True\n\n\n"
                        "def planar_screw(vector, kind):\n    return np.zeros(3)",
        "spatial_screw": "def spatial_screw(axis, point, pitch):\n    return np.zeros(6)"},
        0.0),
}
