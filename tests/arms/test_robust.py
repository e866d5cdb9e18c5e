"""The damped solve and the re-choice of primaries near singular arms (p3rlib.arms.robust)."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import brentq

from p3rlib.arms.arm import Arm, LinkPoint
from p3rlib.arms.catalog import panda_arm
from p3rlib.arms.examples import PANDA_READY, p3r_scenario, panda_example
from p3rlib.arms.loop import ArmScenario, policy_for, simulate_arm, time_loop
from p3rlib.arms.robust import Robustness, RobustnessWarning
from p3rlib.arms.tasks import JointLimitMargin, TaskMechanism, ToolTask
from p3rlib.kinematics.closure import ClosureError
from p3rlib.kinematics.davies import COND_LIMIT, SingularNetworkError
from p3rlib.p3r import Scenario

ARM = panda_arm()
READY = np.array(PANDA_READY)
DT = 1e-3


class JointLine:
    """The Panda's tool along the forward kinematics of a straight joint path
    ``q(t) = q0 + rate t``: a path the arm can follow exactly."""

    def __init__(self, q0, rate, arm=ARM):
        self.q0, self.rate, self.arm = np.asarray(q0, float), np.asarray(rate, float), arm

    def __call__(self, t):
        q = self.q0 + self.rate * t
        T = self.arm.tool_pose(q)
        w, v = np.split(self.arm.space_jacobian(q) @ self.rate, 2)
        return T, np.concatenate([w, v + np.cross(w, T[:3, 3])])


def _scenario(q_cross, rate, t_cross, duration, arm=ARM):
    """The Panda along the joint line through ``q_cross`` at ``t_cross``, model 1 holding
    ``j3`` at the line's rate (0: the line keeps j3 still), nothing switching (a margin
    on j1 whose limit is never reached)."""
    q0 = q_cross - rate * t_cross
    mech = TaskMechanism(ToolTask(arm), [JointLimitMargin(arm, "j1", "upper")])
    return ArmScenario(mech, JointLine(q0, rate, arm), q0, -1e3, model1=("tool", "j3"),
                       dt=DT, duration=duration)


def _moved(d, scale: float = 1.0) -> Arm:
    """The Panda with the world origin moved by ``-d`` (its base at ``d``) and lengths in
    ``1 / scale`` m (1000: mm), its characteristic length the same."""
    S = ARM.home_screws.copy()
    S[:, 3:] = scale * (S[:, 3:] - np.cross(S[:, :3], d))
    M = ARM.home_pose.copy()
    M[:3, 3] = scale * (M[:3, 3] + d)
    pts = {n: LinkPoint(p.link, scale * (p.home + d)) for n, p in ARM.points.items()}
    return Arm(ARM.joints, ARM.kinds, S, M, limits=ARM.limits, points=pts, name="moved",
               length=scale * ARM.length)


def _stretched_elbow() -> float:
    """``q4`` where the elbow is straight in the ready pose's plane: the points of the
    axes of j2, j4 and j6 in a line, the distance from the shoulder to the wrist at its
    largest (its derivative in q4 vanishes), a real singularity (rank 5) of the arm."""
    shoulder = _shoulder()

    def g(q4):
        q = READY.copy()
        q[3] = q4
        s = ARM.space_jacobian(q)[:, 3]
        w = ARM.point(q, "wrist")
        return (w - shoulder) @ (s[3:] + np.cross(s[:3], w))

    return brentq(g, -1.0, -0.2, xtol=1e-15)


def _j3_loses_the_self_motion() -> float:
    """``s`` such that at ``READY`` with ``q2`` lowered by ``s`` the self-motion of the arm
    (the null vector of its Jacobian) leaves j3 still: model ``tool + j3`` is singular
    there, the arm is not (j1, j5 and j7 still fix the self-motion)."""
    def n3(s):
        q = READY.copy()
        q[1] -= s
        J = ARM.space_jacobian(q).copy()
        J[3:] /= ARM.length
        n = np.linalg.svd(J)[2][-1]
        return n[2] / n[0]

    return brentq(n3, 0.5, 0.9, xtol=1e-15)


@pytest.fixture(scope="module")
def through_singularity():
    q = READY.copy()
    q[3] = _stretched_elbow()
    rate = np.zeros(7)
    rate[3] = 2.0       # the elbow straightens and bends again through the singularity
    return _scenario(q, rate, 0.1, 0.2)


@pytest.fixture(scope="module")
def degrading_primaries():
    q = READY.copy()
    q[1] -= _j3_loses_the_self_motion()
    rate = np.zeros(7)
    rate[1] = -2.0      # q2 lowered: the arm stays in the plane of q1 = q3 = q5 = 0
    return _scenario(q, rate, 0.15, 0.3)


@pytest.mark.slow
@pytest.mark.parametrize("make", [panda_example, lambda: p3r_scenario(Scenario())],
                         ids=["panda", "p3r"])
def test_bit_identical_away_from_singularities(make):
    sc = make()
    plain = simulate_arm(sc, "smooth", limits=None)
    robust = simulate_arm(sc, "smooth", limits=None, robust=Robustness(rechoose_above=1e3))
    for name in ("q", "qd", "qdd", "monitor_rate", "closure", "tool_error", "condition"):
        assert np.array_equal(getattr(plain, name), getattr(robust, name)), name
    rec = robust.robust
    assert plain.robust is None
    assert rec.damped_samples == 0 and rec.events == () and rec.jumps == ()
    assert np.all(rec.measure < 1e3) and np.all(rec.measure >= 1.0)
    assert np.all(rec.tool_bound == 0.0) and np.all(rec.damping == 0.0)


@pytest.mark.slow
def test_damped_while_model_2_holds_the_clearance():
    """A threshold inside the Panda example's own range of kappa (up to about 100 in
    model 2): the damped solve runs in both models, through the switching."""
    sc = panda_example()
    plain = simulate_arm(sc, "smooth", limits=None)
    settings = Robustness(damp_above=60.0)
    with pytest.warns(RobustnessWarning):
        r = simulate_arm(sc, "smooth", limits=None, robust=settings)
    rec = r.robust
    assert [c for _, c in r.events()] == [c for _, c in plain.events()]
    assert np.all(rec.active[rec.measure >= settings.damp_above])
    model2 = np.isin(r.condition, ["input_transition", "avoid_collision",
                                   "output_transition"])
    assert np.any(rec.damping[model2] > 0) and np.any(rec.damping[~model2] > 0)
    assert r.closure.max() <= 1e-10
    assert np.all(r.tool_error <= rec.tool_bound + 1e-10)
    assert np.all(np.isfinite(r.monitor_rate))


@pytest.mark.parametrize("d, scale", [((3.0, -20.0, 5.0), 1.0), ((0.0, 0.0, 0.0), 1000.0)],
                         ids=["origin moved 21 m", "mm"])
def test_the_damped_run_is_frame_and_unit_free(through_singularity, d, scale):
    sc = through_singularity
    q = READY.copy()
    q[3] = _stretched_elbow()
    rate = np.zeros(7)
    rate[3] = 2.0
    moved = _scenario(q, rate, 0.1, 0.2, _moved(np.array(d), scale))
    with pytest.warns(RobustnessWarning):
        a = simulate_arm(sc, "abrupt", limits=None, robust=Robustness())
        b = simulate_arm(moved, "abrupt", limits=None, robust=Robustness())
    ra, rb = a.robust, b.robust
    assert np.array_equal(ra.active, rb.active)
    # the same run to round-off, which the passage through the singularity amplifies
    # (in mm: 7e-8 of the measure, 1.5e-7 rad/s of the rates, 1.6e-9 rad of the joints)
    regular = ra.measure < 1e12            # (on the singularity itself: round-off alone)
    np.testing.assert_allclose(rb.measure[regular], ra.measure[regular], rtol=1e-5)
    np.testing.assert_allclose(b.arm_qd, a.arm_qd, rtol=0, atol=1e-5)
    np.testing.assert_allclose(b.arm_q, a.arm_q, rtol=0, atol=1e-6)   # the same motion


def test_a_real_singularity_stops_today(through_singularity):
    with pytest.raises(SingularNetworkError, match="model 1 at t = 0.1000 s"):
        simulate_arm(through_singularity, "abrupt", limits=None)


def test_the_damped_solve_carries_the_arm_through_it(through_singularity):
    sc = through_singularity
    settings = Robustness()
    with pytest.warns(RobustnessWarning, match="damped solve of N_s was active"):
        r = simulate_arm(sc, "abrupt", limits=None, robust=settings)
    rec = r.robust
    k = round(0.1 / DT)                      # the sample on the singularity
    # the measure there is what stopped the plain run
    assert rec.measure[k] >= COND_LIMIT
    # damped only near it: where the measure crossed the threshold, and until it fell
    # below the threshold over the hysteresis
    on = np.flatnonzero(rec.active)
    assert on[0] == k
    assert np.all(rec.measure[rec.active] >= settings.damp_above / settings.hysteresis)
    assert np.all(rec.measure[:k] < settings.damp_above)
    assert np.all(rec.measure[on[-1] + 1:] < settings.damp_above)
    assert np.all(np.diff(on) == 1)          # one stretch
    assert [kind for _, kind, _ in rec.events] == ["damped", "exact"]
    assert rec.damping[k] > 0 and np.all(rec.damping[~rec.active] == 0)
    # the circuits stay closed, and the tool error is bounded by the deviation of the
    # main task's virtual chain from the path (0 before the damping sets in)
    assert r.closure.max() <= 1e-10
    assert np.all(rec.tool_bound[:k + 1] == 0.0)
    assert np.all(r.tool_error <= rec.tool_bound + 1e-10)
    # that deviation is less than the path moves in one step
    speed = np.array([np.abs(sc.path(t)[1]).max() for t in r.t])
    assert rec.tool_bound.max() < DT * speed.max()
    assert rec.tool_bound.max() > 0.0        # the damped solve did leave the path
    # the rates stay finite and the run ends on the exact solve, on the path
    assert np.all(np.isfinite(r.qd))
    assert r.tool_error[-1] <= 1e-10


class OutOfReach:
    """The flange from the ready pose straight away from the shoulder and back, the
    orientation held, ``p(t) = p0 + A sin(pi t / T) u``: at the far end 5 mm beyond
    ``r_max + c`` from the shoulder (``r_max`` the largest distance of the wrist from
    the shoulder, at the straight elbow; ``c`` the wrist's fixed distance from the
    flange), so out of reach for any configuration."""

    def __init__(self, duration):
        self.shoulder = _shoulder()
        q = READY.copy()
        q[3] = _stretched_elbow()
        self.r_max = np.linalg.norm(ARM.point(q, "wrist") - self.shoulder)
        self.T0 = ARM.tool_pose(READY)
        p0 = self.T0[:3, 3]
        self.c = np.linalg.norm(p0 - ARM.point(READY, "wrist"))
        self.u = (p0 - self.shoulder) / np.linalg.norm(p0 - self.shoulder)
        self.A = self.r_max + self.c + 0.005 - np.linalg.norm(p0 - self.shoulder)
        self.duration = duration

    def __call__(self, t):
        w = math.pi / self.duration
        T = self.T0.copy()
        T[:3, 3] += self.A * math.sin(w * t) * self.u
        return T, np.concatenate([np.zeros(3), self.A * w * math.cos(w * t) * self.u])

    def beyond(self, t) -> np.ndarray:
        """How far the path is beyond the reach bound at the times ``t`` (m, <= 0 inside):
        a lower bound on the flange's distance from it."""
        p = np.array([self(x)[0][:3, 3] for x in t])
        return np.linalg.norm(p - self.shoulder, axis=1) - self.r_max - self.c


def _shoulder() -> np.ndarray:
    """Where the axes of j1 and j2 meet: the point of j2's axis nearest the origin."""
    s = ARM.home_screws[1]
    return np.cross(s[:3], s[3:])


@pytest.fixture(scope="module")
def out_of_reach():
    path = OutOfReach(0.6)
    mech = TaskMechanism(ToolTask(ARM), [JointLimitMargin(ARM, "j1", "upper")])
    return path, ArmScenario(mech, path, READY, -1e3, model1=("tool", "j3"), dt=DT,
                             duration=path.duration)


def test_a_path_out_of_reach(out_of_reach):
    path, sc = out_of_reach
    with pytest.raises(ClosureError, match="the path left the arm's reach"):
        simulate_arm(sc, "abrupt", limits=None)
    with pytest.warns(RobustnessWarning):
        r = simulate_arm(sc, "abrupt", limits=None, robust=Robustness())
    rec = r.robust
    beyond = path.beyond(r.t)
    assert beyond.max() == pytest.approx(0.005)
    # damped wherever the path is out of the reach bound, in one stretch, and the run
    # back on the exact solve and on its path before the end
    assert np.all(rec.active[beyond > 0])
    on = np.flatnonzero(rec.active)
    assert np.all(np.diff(on) == 1) and on[-1] < len(r.t) - 1
    assert [k for _, k, _ in rec.events if k != "unclosed"] == ["damped", "exact"]
    assert r.tool_error[-1] <= 1e-10 and r.closure.max() <= 1e-10
    # the tool error between two computed bounds: at least how far the path is out of
    # reach (a position component is at least |dp| / sqrt 3), at most the virtual
    # chain's deviation
    pos = np.linalg.norm(ARM.tool_poses(r.arm_q)[:, :3, 3]
                         - np.array([path(t)[0][:3, 3] for t in r.t]), axis=1)
    assert np.all(pos >= beyond - 1e-9)
    assert np.all(r.tool_error >= beyond / math.sqrt(3) - 1e-9)
    assert np.all(r.tool_error <= rec.tool_bound + 1e-10)
    # where the path is out of reach the damped rates are small: a tenth of the exact
    # rates the path asked for before the damping
    assert np.abs(r.qd[beyond > 0]).max() < 0.1 * np.abs(r.qd[:on[0]]).max()


def test_degrading_primaries_stop_today(degrading_primaries):
    with pytest.raises(SingularNetworkError, match="model 1 at t = 0.1500 s"):
        simulate_arm(degrading_primaries, "abrupt", limits=None)


def test_primaries_chosen_again_with_continuous_rates(degrading_primaries):
    sc = degrading_primaries
    settings = Robustness(rechoose_above=100.0)
    r = simulate_arm(sc, "abrupt", limits=None, robust=settings)
    rec = r.robust
    assert [kind for _, kind, _ in rec.events] == ["rechoice"]
    (t_switch, _, detail), = rec.events
    assert detail.startswith("j3 -> ")
    assert t_switch < 0.15                   # before the old choice became singular
    assert rec.primaries[0][1][-1] == "j3" and rec.primaries[1][1][-1] != "j3"
    # the same solution of the same constraints: the rates do not jump
    qd_scale = np.abs(r.qd).max()
    assert rec.jumps[0] <= 1e-12 * qd_scale
    k = round(t_switch / DT)
    d = np.abs(np.diff(r.qd, axis=0)).max(axis=1)   # d[i]: change from sample i to i+1
    assert d[k - 1] <= 2 * max(d[k - 2], d[k])
    # nothing damped, the tool on its path, the new choice well conditioned
    assert rec.damped_samples == 0
    assert r.tool_error.max() <= 1e-10
    assert np.all(rec.measure[k:] < settings.rechoose_above)


def test_a_stepper_run_twice_starts_from_its_own_primaries(degrading_primaries):
    sc = degrading_primaries
    run = Robustness(rechoose_above=100.0).stepper(sc)
    policy = policy_for(sc, "abrupt")
    time_loop(run, policy, sc.start_state)
    first = run.q.copy(), run.record(SimpleNamespace(q=run.q)).events
    assert run.models[1].primaries[-1] != "j3"          # chosen again on the way
    time_loop(run, policy, sc.start_state)
    assert np.array_equal(run.q, first[0])
    assert run.record(SimpleNamespace(q=run.q)).events == first[1]


@pytest.mark.parametrize("kw, match", [
    ({"damp_above": 0.5}, "damp_above must be in"),
    ({"damp_above": COND_LIMIT}, "damp_above must be in"),
    ({"damp_above": math.nan}, "damp_above"),
    ({"damping": 0.0}, "damping"),
    ({"damping": 2.0}, "damping must be in"),
    ({"rechoose_above": 0.5}, "rechoose_above must be at least 1"),
    ({"rechoose_above": 1e5}, "rechoose_above .* must be below damp_above"),
    ({"rechoose_ratio": 1.0}, "rechoose_ratio must be above 1"),
    ({"hysteresis": 0.5}, "hysteresis must be at least 1"),
    ({"recovery": 0}, "recovery must be a positive number of steps"),
    ({"recovery": 1.5}, "recovery must be a positive number of steps"),
])
def test_bad_settings(kw, match):
    with pytest.raises(ValueError, match=match):
        Robustness(**kw)


def test_robust_must_be_settings():
    with pytest.raises(ValueError, match="robust must be a p3rlib.arms.robust.Robustness"):
        simulate_arm(p3r_scenario(Scenario(duration=0.01)), "abrupt", robust=1e4)
