"""Unit tests for p3rlib.studies.limits: transition times from joint limits, and ruckig.

Peaks are recomputed here from the run's arrays; the quintic's peaks from dense
samples and, rest to rest, from the closed forms 15/8 D/T, 10/sqrt(3) D/T^2 and
60 D/T^3; ruckig's rest-to-rest time from the textbook S-curve.
"""

import math

import numpy as np
import pytest

from p3rlib.p3r import switching as sw
from p3rlib.p3r.robot import JOINTS
from p3rlib.p3r.scenario import Scenario
from p3rlib.p3r.simulation import simulate
from p3rlib.studies import limits as lm

J = {n: i for i, n in enumerate(JOINTS)}
RNG_SEED = 20240614
#: Example limits used across the tests (and in notebook 09c).
ROBOT = lm.JointLimits(velocity={"A": 6.0, "B": 2.0, "C": 3.0, "D": 2.0},
                       acceleration={"A": 150.0, "B": 70.0, "C": 80.0, "D": 10.0})
PR = (2.0, 10.0, 200.0)  # m/s, m/s^2, m/s^3
PR_LIMITS = lm.JointLimits({"pr": PR[0]}, {"pr": PR[1]}, {"pr": PR[2]})


@pytest.fixture(scope="module")
def paper_run():
    return simulate(Scenario(), "smooth")


def _detection_state(run):
    poly = run.transitions[0][2]
    return poly.at(poly.t0), (run.scenario.clearance_limit, 0.0, 0.0)


def test_joint_limits_validation():
    lim = lm.JointLimits({"A": 1}, {"pr": 2.5}, {"pr": 3})
    assert lim.velocity.tolist() == [1.0, math.inf] and lim.joints == ("A", "pr")
    assert lim.bound("pr", "jerk") == 3.0 and lim.bound("B", "acceleration") == math.inf
    with pytest.raises(ValueError, match=r"^velocity: unknown joint 'E'"):
        lm.JointLimits({"E": 1.0})
    with pytest.raises(ValueError, match=r"acceleration\['A'\] must be a positive finite "
                                         r"number, got 0"):
        lm.JointLimits({}, {"A": 0})
    with pytest.raises(ValueError, match=r"jerk\['pr'\] must be a positive finite number"):
        lm.JointLimits(jerk={"pr": float("nan")})
    with pytest.raises(ValueError, match="velocity must be a dict"):
        lm.JointLimits([1.0])
    with pytest.raises(ValueError, match="kind must be one of"):
        lim.bound("A", "snap")


def test_peaks_and_violations_are_the_runs_maxima(paper_run):
    r = paper_run
    p = lm.peaks(r)
    jerk = np.gradient(r.qdd, r.scenario.dt, axis=0)
    for j in lm.LIMITED_JOINTS:
        assert p[j]["velocity"] == np.abs(r.qd[:, J[j]]).max()
        assert p[j]["acceleration"] == np.abs(r.qdd[:, J[j]]).max()
        assert p[j]["jerk"] == pytest.approx(np.abs(jerk[:, J[j]]).max(), rel=1e-12)
    assert lm.violations(r, ROBOT) == []  # the paper's t_in meets the example limits
    assert lm.violations(r, PR_LIMITS) == []
    tight = lm.JointLimits({"A": 5.0}, {"pr": 9.0})
    assert [(j, k) for j, k, _, _ in lm.violations(r, tight)] == [("A", "velocity"),
                                                                  ("pr", "acceleration")]


def test_shortest_t_in_brackets_the_limit_and_names_what_binds():
    s = lm.shortest_t_in(None, ROBOT, lo=0.15, hi=0.4, tol=1e-4)
    assert 0.0 < s.value - s.infeasible_below <= 1e-4
    assert 0.27 < s.value < 0.29  # shorter than the paper's 0.333 s
    assert [x[:2] for x in s.binding] == [("A", "velocity")]
    assert lm.violations(simulate(Scenario(t_in=s.value), "smooth"), ROBOT) == []
    assert lm.violations(simulate(Scenario(t_in=s.infeasible_below), "smooth"), ROBOT)
    assert s.peaks["A"]["velocity"] <= 6.0 and s.evaluations < 20


def test_pr_limited_t_in_is_the_quintics_own_shortest_duration(paper_run):
    s = lm.shortest_t_in(None, PR_LIMITS, lo=0.15, hi=0.45, tol=1e-4)
    start, end = _detection_state(paper_run)
    T = lm.shortest_quintic(start, end, *PR)
    # in the run pr *is* the quintic, so the two searches agree
    assert s.value == pytest.approx(T, abs=2e-4)
    assert 0.31 < T < 0.333  # the paper's t_in is just long enough for these limits
    assert s.binding[0][:2] == ("pr", "acceleration")


def test_t_out_is_bound_by_jerk_only():
    # velocity and acceleration bounds that the paper's run meets never bind t_out
    s = lm.shortest_t_out(None, ROBOT, lo=0.002, hi=0.1)
    assert s.value == 0.002 and s.binding == [] and math.isnan(s.infeasible_below)
    # a jerk bound on pr does: the quartic's jerk grows like 1 / t_out
    s = lm.shortest_t_out(None, PR_LIMITS, lo=0.002, hi=0.1, tol=1e-4)
    assert 0.015 < s.value < 0.033 and s.binding[0][:2] == ("pr", "jerk")
    assert lm.violations(simulate(Scenario(t_out=s.value), "smooth"), PR_LIMITS) == []


def test_search_errors():
    with pytest.raises(ValueError, match=r"no t_in up to 0\.2 s respects the limits "
                                         r"\(A acceleration [0-9.]+ > 50\)"):
        lm.shortest_t_in(None, lm.JointLimits(acceleration={"A": 50.0}), lo=0.1, hi=0.2)
    with pytest.raises(ValueError, match="need 0 < lo < hi"):
        lm.shortest_t_in(None, ROBOT, lo=0.3, hi=0.2)
    with pytest.raises(ValueError, match="limits must be a JointLimits"):
        lm.shortest_t_out(None, {"A": 1.0})
    with pytest.raises(ValueError, match="tol must be > 0"):
        lm.shortest_t_out(None, ROBOT, tol=0.0)


def test_quintic_peaks_match_dense_samples_and_closed_forms():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(40):
        start = tuple(rng.uniform([-1, -2, -10], [1, 2, 10]))
        end = (rng.uniform(-1, 1), 0.0, 0.0)
        T = rng.uniform(0.05, 1.0)
        p = lm.quintic_peaks(start, end, T)
        poly = sw.quintic(0.0, T, start, end)
        tt = np.linspace(0.0, T, 20001)
        _, v, a = poly.evaluate(tt)
        c = np.asarray(poly.coefficients)
        jerk = 6 * c[3] + 24 * c[4] * tt + 60 * c[5] * tt ** 2
        assert p["velocity"] == pytest.approx(np.abs(v).max(), rel=1e-6, abs=1e-9)
        assert p["acceleration"] == pytest.approx(np.abs(a).max(), rel=1e-6, abs=1e-9)
        assert p["jerk"] == pytest.approx(np.abs(jerk).max(), rel=1e-6, abs=1e-9)
    D, T = 0.7, 0.4
    p = lm.quintic_peaks((0.0, 0.0, 0.0), (D, 0.0, 0.0), T)
    assert p["velocity"] == pytest.approx(15 / 8 * D / T)
    assert p["acceleration"] == pytest.approx(10 / math.sqrt(3) * D / T ** 2)
    assert p["jerk"] == pytest.approx(60 * D / T ** 3)


def test_shortest_quintic_rest_to_rest_is_the_largest_of_three_closed_forms():
    rng = np.random.default_rng(RNG_SEED + 1)
    for _ in range(20):
        D = rng.uniform(0.1, 2.0)
        v, a, j = rng.uniform(0.5, 3.0), rng.uniform(2.0, 20.0), rng.uniform(10.0, 400.0)
        want = max(15 / 8 * D / v, math.sqrt(10 / math.sqrt(3) * D / a), (60 * D / j) ** (1 / 3))
        T = lm.shortest_quintic((0.0, 0.0, 0.0), (D, 0.0, 0.0), v, a, j)
        assert T == pytest.approx(want, abs=2e-6)
    with pytest.raises(ValueError, match="no quintic duration up to"):
        lm.shortest_quintic((0.0, 3.0, 0.0), (0.0, 0.0, 0.0), 1.0, 10.0)  # starts too fast


def test_ruckig_rest_to_rest_is_the_textbook_s_curve():
    D, a, j = 1.0, 4.0, 16.0  # v_max = 2 is not reached
    tj = a / j
    # D = a (tj + ta) (2 tj + ta): jerk up, constant acceleration, jerk down, and back
    ta = (-3 * tj + math.sqrt(9 * tj ** 2 - 4 * (2 * tj ** 2 - D / a))) / 2
    p = lm.ruckig_profile((0.0, 0.0, 0.0), (D, 0.0, 0.0), 2.0, a, j)
    assert p.duration == pytest.approx(2 * (2 * tj + ta), rel=1e-9)
    assert p.q[-1] == pytest.approx(D, abs=1e-9) and abs(p.qd[-1]) < 1e-9


def test_ruckig_beats_the_quintic_from_the_detection_state(paper_run):
    start, end = _detection_state(paper_run)
    p = lm.ruckig_profile(start, end, *PR, samples=2001)
    assert p.q[0] == pytest.approx(start[0]) and p.qd[0] == pytest.approx(start[1])
    assert p.q[-1] == pytest.approx(end[0], abs=1e-9) and abs(p.qd[-1]) < 1e-9
    assert np.abs(p.qd).max() <= PR[0] + 1e-9 and np.abs(p.qdd).max() <= PR[1] + 1e-9
    assert np.abs(np.diff(p.qdd) / np.diff(p.t)).max() <= PR[2] * (1 + 1e-6)
    T = lm.shortest_quintic(start, end, *PR)
    assert 0.26 < p.duration < 0.28 and p.duration < 0.9 * T  # 16 % shorter
    # both start at the limit while approaching: both dip inside it
    assert p.q.min() < end[0] - 0.04
    with pytest.raises(ValueError, match="ruckig could not compute"):
        lm.ruckig_profile(start, end, -1.0, 10.0, 200.0)
