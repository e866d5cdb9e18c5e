"""ex10 (capstone): the switching lab, the smooth policy of Sec. 5 written by the student,
graded on simulated runs of the P3R through the library's own time loop."""

from . import model_answer, mutant

A = "ex10_switching_lab"
#: the five answer cells (one function each)
FUNCTIONS = ("trigger", "input_quintic", "output_quartic", "transition_over", "exit_detected")


def _model_but(grade_id: str, old: str, new: str) -> dict[str, str]:
    """All five model answers, one of them with one deliberate mistake."""
    answers = {g: model_answer(A, g) for g in FUNCTIONS}
    answers[grade_id] = mutant(A, grade_id, old, new)
    return answers

POINTS = {"test_pieces": 4.0, "test_runs": 5.0}
SPELLED_OUT = ("return np.linalg.solve(A, [q0, v0, a0, q1, 0.0, 0.0])",
               "return bool(t >= t_end - 1e-9)", "_hermite_quintic", "_quartic_by_acceleration",
               "_hidden_scenario = paper.replace(obstacle_center=(2.0, 3.45)",
               "_checking.graded(")

_SOLVE = "return np.linalg.solve(A, [q0, v0, a0, q1, 0.0, 0.0])"
WRONG = {
    # the abrupt switching of Sec. 4.3 in the lab's terms: the "transition" jumps to the
    # limit and stays there (the instants are right; the intrusion, both continuity
    # orders and the hidden scenario are not, nor the quintic's set)
    "abrupt": (lambda: _model_but("input_quintic", _SOLVE,
                                   "return np.array([q1, 0.0, 0.0, 0.0, 0.0, 0.0])"),
               4.0, "the quintic of Sec. 5 goes"),
    # a cubic input transition: position and rate at both ends only, so the acceleration
    # jumps where it starts and where it ends (the velocity stays continuous)
    "cubic": (lambda: _model_but(
        "input_quintic", _SOLVE,
        "D = q1 - q0\n    return np.array([q0, v0, (3 * D - 2 * v0 * T) / T**2,\n"
        "                     (-2 * D + v0 * T) / T**3, 0.0, 0.0])"),
        None, "of the acceleration of joint"),
    # the quintic that forgets the start acceleration: it kinks the acceleration there
    "quintic_without_a0": (lambda: _model_but(
        "input_quintic", "[q0, v0, a0, q1, 0.0, 0.0]", "[q0, v0, 0.0, q1, 0.0, 0.0]"),
        None, "should be 4"),
    # t == t_end: the transitions never end when t_end is off the grid or rounded
    "exact_end": (lambda: _model_but("transition_over", "t >= t_end - 1e-9", "t == t_end"),
                  None, "compare with a tolerance"),
    # the collision prediction with the sign of the rate flipped
    "rate_flipped": (lambda: _model_but("trigger", "monitor_rate < 0", "monitor_rate > 0"),
                     None, "on a collision course"),
    # the quartic's c2 = a0 instead of a0 / 2 (the runs hardly see it: the held clearance
    # starts the quartic almost at rest; the set of calls does)
    "quartic_c2": (lambda: _model_but("output_quartic", "c0, c1, c2 = q0, v0, a0 / 2",
                                      "c0, c1, c2 = q0, v0, a0"),
                   8.0, "should be 0.2"),
}

#: robustness students (see tests/teaching/test_course.py and ex01_compute_a_screw.EXTRA)
EXTRA = {
    # right, another way: the closed-form coefficients, a least-squares solve, the guards
    # negated, the end as a difference
    "different": (lambda: {
        "trigger": '''def trigger(clearance, monitor_rate, limit):
    return not (clearance > limit or monitor_rate >= 0)''',
        "input_quintic": '''def input_quintic(q0, v0, a0, q1, T):
    D = q1 - q0
    return [q0, v0, a0 / 2, (20 * D - 12 * v0 * T - 3 * a0 * T**2) / (2 * T**3),
            (-30 * D + 16 * v0 * T + 3 * a0 * T**2) / (2 * T**4),
            (12 * D - 6 * v0 * T - a0 * T**2) / (2 * T**5)]''',
        "output_quartic": '''def output_quartic(q0, v0, a0, v1, a1, T):
    rows = [[1, 0, 0, 0, 0], [0, 1, 0, 0, 0], [0, 0, 2, 0, 0],
            [0, 1, 2 * T, 3 * T**2, 4 * T**3], [0, 0, 2, 6 * T, 12 * T**2]]
    return np.linalg.lstsq(np.array(rows, float), [q0, v0, a0, v1, a1], rcond=None)[0]''',
        "transition_over": '''def transition_over(t, t_end):
    return t_end - t <= 1e-9''',
        "exit_detected": '''def exit_detected(monitor_rate):
    return 0.0 < monitor_rate'''}, 9.0),
    # right, with routines the policy allows: the library's Polynomial for the quartic's
    # end rows, its end tolerance for the transitions (the other pieces the model's)
    "allowed_call": (lambda: {**{g: model_answer(A, g) for g in FUNCTIONS},
                              "output_quartic": '''from p3rlib.kinematics.polynomials import (
    Polynomial)


def output_quartic(q0, v0, a0, v1, a1, T):
    start = [q0, v0, a0 / 2]

    def end(c):
        _, v, a = Polynomial(tuple(float(x) for x in c)).state(T)
        return np.array([v, a])

    base = end(start + [0.0, 0.0])
    M = np.column_stack([end([0, 0, 0, 1, 0]), end([0, 0, 0, 0, 1])])
    return np.array(start + list(np.linalg.solve(M, np.array([v1, a1]) - base)))''',
                              "transition_over": '''def transition_over(t, t_end):
    return bool(t >= t_end - sw.END_TOL)'''}, 9.0),
    # the library's own smooth method asked for every answer, which the notebook forbids
    "forbidden_call": (lambda: {
        "trigger": '''def trigger(clearance, monitor_rate, limit):
    q = np.zeros(len(JOINTS))
    q[_PR] = clearance
    run = SimpleNamespace(t=[0.0], dt=0.001, qd=None)
    return SmoothPolicy(limit, 0.333, 0.033).decide(
        Condition("monitoring"), 0, q, monitor_rate, run) == "input_transition"''',
        "input_quintic": '''def input_quintic(q0, v0, a0, q1, T):
    return np.array(sw.quintic(0.0, T, (q0, v0, a0), (q1, 0.0, 0.0)).coefficients)''',
        "output_quartic": '''def output_quartic(q0, v0, a0, v1, a1, T):
    return np.array(sw.quartic_coefficients(q0, v0, a0, v1, a1, T))''',
        "transition_over": '''def transition_over(t, t_end):
    p = sw.quartic(t_end - 1.0, 1.0, (0.8, 0.0, 0.0), (0.0, 0.0))
    run = SimpleNamespace(t=[t], dt=0.001, qd=None)
    return SmoothPolicy(0.8, 0.333, 1.0).decide(
        Condition("output_transition", p), 0, np.zeros(len(JOINTS)), 0.0, run) == "monitoring"''',
        "exit_detected": '''def exit_detected(monitor_rate):
    run = SimpleNamespace(t=[0.0], dt=0.001, qd=None)
    return SmoothPolicy(0.8, 0.333, 0.033).decide(
        Condition("avoid_collision", hold=0.8), 0, np.zeros(len(JOINTS)), monitor_rate,
        run) == "output_transition"'''}, 0.0),
}
