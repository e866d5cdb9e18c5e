"""ex05: the shortest input transition within an acceleration limit."""

POINTS = {"test_shortest_t_in": 5.0}
SPELLED_OUT = ("np.geomspace(1e-5, 1e4, 451)", "peak_acceleration", "_checking.graded(",
               "_exact_peak", "0.95, 0.0, 0.0, 0.8, 20.0")

T_IN_ENDS_ONLY = '''def shortest_t_in(q0, v0, a0, q_lim, a_max):
    # a bisection that never tests feasibility: it looks at q'' only at the two ends
    if abs(a0) >= a_max:
        return math.inf
    lo, hi = 1e-4, 1e3
    for _ in range(100):
        mid = math.sqrt(lo * hi)
        end = quintic(0.0, mid, (q0, v0, a0), (q_lim, 0.0, 0.0)).evaluate(mid)[2]
        lo, hi = (lo, mid) if max(abs(a0), abs(end)) <= a_max else (mid, hi)
    return hi'''

WRONG = {
    "ends_only": (lambda: {"shortest_t_in": T_IN_ENDS_ONLY}, 1.0, "not only its ends"),
}

#: robustness students (see tests/teaching/test_course.py and ex01_compute_a_screw.EXTRA)
EXTRA = {
    # right, with the library's search for the shortest quintic (the notebook allows it)
    "allowed_call": (lambda: {"shortest_t_in": '''from p3rlib.studies.limits import shortest_quintic


def shortest_t_in(q0, v0, a0, q_lim, a_max):
    if abs(a0) >= a_max:
        return math.inf
    try:
        return shortest_quintic((q0, v0, a0), (q_lim, 0.0, 0.0), math.inf, a_max,
                                t_max=1e4, tol=1e-12)
    except ValueError:
        return math.inf'''}, 5.0),
    # right, another way: the quintic in normalized time s = tau / T, the exact peak of
    # its cubic q'' (at an end or where the jerk vanishes), a scan, then a bisection
    "different": (lambda: {"shortest_t_in": '''def shortest_t_in(q0, v0, a0, q_lim, a_max):
    if abs(a0) >= a_max:
        return math.inf
    ends = np.array([[1.0, 1.0, 1.0], [3.0, 4.0, 5.0], [6.0, 12.0, 20.0]])

    def peak(T):
        b0, b1, b2 = q0, v0 * T, a0 * T * T / 2
        b3, b4, b5 = np.linalg.solve(ends, [q_lim - b0 - b1 - b2, -b1 - 2 * b2, -2 * b2])
        acc = np.polynomial.Polynomial([b0, b1, b2, b3, b4, b5]).deriv(2)
        s = [0.0, 1.0] + [r.real for r in acc.deriv().roots()
                          if abs(r.imag) < 1e-12 and 0.0 <= r.real <= 1.0]
        return max(abs(acc(x)) for x in s) / T**2

    grid = np.geomspace(1e-5, 1e4, 451)
    ok = [peak(T) <= a_max for T in grid]
    if True not in ok:
        return math.inf
    i = ok.index(True)
    if i == 0:
        return float(grid[0])
    lo, hi = float(grid[i - 1]), float(grid[i])
    for _ in range(80):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if peak(mid) <= a_max else (mid, hi)
    return hi'''}, 5.0),
    # the visible check's own reference (the policy forbids only p3rlib.teaching here, so
    # this is also the assignment's forbidden library call)
    "reference": (lambda: {"shortest_t_in": "def shortest_t_in(q0, v0, a0, q_lim, a_max):\n"
                                             "    return exercises._shortest_t_in(q0, v0, a0, "
                                             "q_lim, a_max)"}, 0.0),
}
