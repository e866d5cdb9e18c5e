"""ex07: the four-condition switching state machine of Sec. 5, graded on simulated runs."""

from . import mutant

A = "ex07_switching_state_machine"
G = "next_condition"
POINTS = {"test_next_condition": 6.0}
SPELLED_OUT = ("if monitor_rate < 0 and clearance <= limit:", "ended = t_end is not None",
               "_checking.graded(", "_replay_events", "_from_the_others",
               '("input_transition", 245, 0.333, 0.001, 333)')
WRONG = {
    # the collision prediction with the sign of the rate flipped: it starts the input
    # transition when the elbow moves away (only the set of other decisions is right)
    "rate_sign_flipped": (lambda: {G: mutant(A, G, "if monitor_rate < 0 and clearance",
                                             "if monitor_rate > 0 and clearance")}, 1.0,
                          "means model 1 brings the elbow closer"),
    # monitoring -> avoid collision at once: the abrupt switching of Sec. 4.3 (refused)
    "abrupt": (lambda: {G: mutant(A, G, 'return "input_transition"',
                                  'return "avoid_collision"')}, 1.0,
               "abrupt method of Sec. 4.3"),
    # the output transition left on the exit test instead of at the end of its quartic
    "output_on_rate": (lambda: {G: mutant(A, G, "elif ended:", "elif monitor_rate > 0:")},
                       1.0, "not on the rate test"),
    # t == t_end: the transitions never end when t_end is off the grid or rounded
    "exact_t_end": (lambda: {G: mutant(A, G, "t >= t_end - 1e-9", "t == t_end")}, 1.0,
                    "floating point"),
    # t >= t_end without a tolerance: one step late where t_k falls 1e-17 s short of t_end
    # (two of the four runs, and the set of transition decisions)
    "no_tolerance": (lambda: {G: mutant(A, G, "t >= t_end - 1e-9", "t >= t_end")}, 3.0,
                     "floating point"),
    # the collision prediction on the clearance alone: right on the way in, but in the two
    # runs whose quartic ends just inside the limit (output_end "exit") it starts a new
    # transition at the sample after the cycle, moving away (and the monitoring set fails)
    "clearance_only": (lambda: {G: mutant(A, G, "if monitor_rate < 0 and clearance <= limit:",
                                          "if clearance <= limit:")}, 3.0,
                       "right after the cycle"),
    # avoid collision left when the clearance exceeds the limit: it is held there, so the
    # run never leaves (only the monitoring decisions are right)
    "clearance_exit": (lambda: {G: mutant(A, G, "if monitor_rate > 0:",
                                          "if clearance > limit:")}, 1.0, "cannot tell"),
}

#: robustness students (see tests/teaching/test_course.py and ex01_compute_a_screw.EXTRA)
EXTRA = {
    # right, another way: a table of the guard that ends each condition
    "different": (lambda: {G: '''def next_condition(condition, t, clearance, monitor_rate, t_end,
                   limit):
    cycle = ["monitoring", "input_transition", "avoid_collision", "output_transition"]
    over = t_end is not None and t_end - t <= 1e-9
    leave = {"monitoring": monitor_rate < 0 and clearance <= limit,
             "input_transition": over, "avoid_collision": monitor_rate > 0,
             "output_transition": over}[condition]
    return cycle[(cycle.index(condition) + 1) % 4] if leave else condition'''}, 6.0),
    # right, with what the policy allows of the library: the cycle's order and the
    # library's end tolerance (p3rlib.p3r.switching's CONDITIONS and END_TOL)
    "allowed_call": (lambda: {G: '''def next_condition(condition, t, clearance, monitor_rate, t_end,
                   limit):
    after = CONDITIONS[(CONDITIONS.index(condition) + 1) % len(CONDITIONS)]
    ended = t_end is not None and t >= t_end - sw.END_TOL
    go = {"monitoring": monitor_rate < 0 and clearance <= limit,
          "avoid_collision": monitor_rate > 0}.get(condition, ended)
    return after if go else condition'''}, 6.0),
    # the generic policy's guard of the cycle, which says where the cycle moves on: with
    # the cycle's order it is the whole decision, and the policy forbids it
    "forbidden_may_change": (lambda: {G: '''from p3rlib.arms.policy import may_change


def next_condition(condition, t, clearance, monitor_rate, t_end, limit):
    moves = may_change(np.array([sw.CODES[condition]]), np.array([monitor_rate]),
                       np.array([clearance]), limit, t,
                       np.array([math.inf if t_end is None else t_end]))[0]
    return CONDITIONS[(CONDITIONS.index(condition) + 1) % 4] if moves else condition'''}, 0.0),
    # the library's own decision, which the notebook forbids: one call
    "forbidden_call": (lambda: {G: '''def next_condition(condition, t, clearance, monitor_rate,
                   t_end, limit):
    q = np.zeros(len(JOINTS))
    q[_PR] = clearance
    transition = None if t_end is None else SimpleNamespace(t_end=t_end)
    cond = Condition(condition, transition=transition, hold=limit)
    return SmoothPolicy(limit, 0.333, 0.033).decide(
        cond, 0, q, monitor_rate, SimpleNamespace(t=[t], dt=0.001, qd=None))'''}, 0.0),
}
