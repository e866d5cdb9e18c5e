"""The generic switching loop (p3rlib.arms.loop) on the P3R and on the Franka Emika Panda.

Oracles: the P3R's own loop (``p3rlib.simulate``, the kernel engine, and its start
``initial_configuration``), the generic ``ClosedMechanism`` code of the kinematics
core (network matrix, closure error, the 3P3R chain's screws), central finite
differences, and the arm's own forward kinematics and task measures.
"""

import math

import numpy as np
import pytest

import p3rlib
from p3rlib.arms import (
    PANDA_READY,
    AbruptPolicy,
    ArmScenario,
    ArmStepper,
    ClearanceTask,
    JointLimitMargin,
    SmoothPolicy,
    TaskMechanism,
    ToolTask,
    p3r_scenario,
    panda_arm,
    panda_example,
    panda_layout,
    simulate_arm,
)
from p3rlib.arms import policy as generic_policy
from p3rlib.arms import switching as generic_switching
from p3rlib.arms.examples import p3r_mechanism, p3r_start
from p3rlib.arms.loop import _Kinematics, path_samples
from p3rlib.arms.policy import TaskCoordinate
from p3rlib.kinematics.chains import spatial_3p3r_chain
from p3rlib.kinematics.davies import PrimaryChoiceError
from p3rlib.p3r import Scenario, initial_configuration
from p3rlib.p3r import policy as p3r_policy
from p3rlib.p3r import switching as p3r_switching
from p3rlib.studies.paper_comparison import scorecard

RNG_SEED = 20261217
DTS = (0.002, 0.001, 0.0005)


# -- the moved modules -------------------------------------------------------------------

def test_p3r_switching_is_the_generic_module():
    for name in p3r_switching.__all__:
        assert getattr(p3r_switching, name) is getattr(generic_switching, name), name


def test_p3r_policies_are_the_generic_ones_watching_pr():
    assert p3r_policy.Condition is generic_policy.Condition
    assert p3r_policy.MONITORING is generic_policy.MONITORING
    pr = p3rlib.JOINTS.index("pr")
    a, s = p3r_policy.AbruptPolicy(0.8), p3r_policy.SmoothPolicy(0.8, 0.333, 0.033)
    assert isinstance(a, generic_policy.AbruptPolicy)
    assert isinstance(s, generic_policy.SmoothPolicy)
    assert a.coordinate == s.coordinate == TaskCoordinate(pr)
    assert (s.clearance_limit, s.t_in, s.t_out, s.trigger, s.output_end) == (
        0.8, 0.333, 0.033, "limit", "matched")


def test_a_margin_coordinate_turns_the_decisions_around():
    """An upper-limit margin: the joint rising is the coordinate falling."""
    c = TaskCoordinate(0, -1.0, 2.0)                   # margin = 2.0 - q0
    p = AbruptPolicy(0.1, coordinate=c)
    start = generic_policy.MONITORING
    assert p.next(start, 0, [1.85], -0.3, None) is start          # margin 0.15: outside
    held = p.next(start, 0, [1.95], -0.3, None)                   # margin 0.05: inside
    assert held.name == "avoid_collision" and held.hold == pytest.approx(0.05, abs=1e-15)
    assert c.joint_value(held.hold) == pytest.approx(1.95, abs=1e-15)
    assert p.next(start, 0, [1.95], 0.3, None) is start           # moving away: stays


@pytest.mark.parametrize("bad, message", [
    (dict(index=-1), "index must be a joint position"),
    (dict(index=1.5), "index must be a joint position"),
    (dict(index=0, sign=2.0), "sign must be"),
    (dict(index=0, offset=float("nan")), "offset must be"),
])
def test_task_coordinate_rejects_bad_fields(bad, message):
    with pytest.raises(ValueError, match=message):
        TaskCoordinate(**bad)


@pytest.mark.parametrize("kw, message", [
    (dict(trigger="soon"), "trigger must be"),
    (dict(output_end="late"), "output_end must be"),
    (dict(t_in=0.0), "t_in must be"),
])
def test_smooth_policy_rejects_bad_fields(kw, message):
    args = dict(clearance_limit=0.8, t_in=0.333, t_out=0.033)
    args.update(kw)
    with pytest.raises(ValueError, match=message):
        SmoothPolicy(**args, coordinate=5)


# -- the kinematics the loop evaluates ----------------------------------------------------

def _panda_mech():
    arm = panda_arm()
    return TaskMechanism(ToolTask(arm), [ClearanceTask(arm, "elbow", [0.3, 0.2, 0.6], 0.1)])


@pytest.mark.parametrize("which", ["p3r", "panda"])
def test_loop_kinematics_equal_the_closed_mechanism(which):
    mech = p3r_mechanism() if which == "p3r" else _panda_mech()
    kin = _Kinematics(mech)
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(10):
        q = rng.uniform(-2.0, 2.0, len(mech.joint_names))
        assert np.abs(kin.network_matrix(q) - mech.network_matrix(q)).max() <= 1e-12
        assert np.abs(kin.closure_error(q) - mech.closure_error(q)).max() <= 1e-12


def test_spatial_path_samples_are_the_3p3r_chains_rates():
    sc = panda_example()
    t = np.linspace(0.0, 1.0, 41)
    values, rates = path_samples(sc.path, t, planar=False)
    chain = spatial_3p3r_chain()
    for k, tk in enumerate(t):
        T, vel = sc.path(tk)
        assert np.abs(chain.pose(values[k]) - T).max() <= 1e-12
        w, pd = vel[:3], vel[3:]
        J = chain.screws(values[k]).T
        twist = np.concatenate([w, pd - np.cross(w, T[:3, 3])])
        assert np.abs(J @ rates[k] - twist).max() <= 1e-12
    # and the rates are the derivatives of the (unwrapped) values
    h = 1e-6
    for tk in (0.1, 0.5, 0.9):
        v = path_samples(sc.path, [tk - h, tk + h], planar=False)[0]
        r = path_samples(sc.path, [tk], planar=False)[1][0]
        assert np.abs((v[1] - v[0]) / (2 * h) - r).max() <= 1e-6


def test_the_p3r_start_is_the_p3r_loops_start():
    sc = Scenario()
    q = initial_configuration(sc)
    assert np.abs(p3r_start(sc.links, sc.trajectory.pose(0.0), sc.q_A0) - q[:4]).max() <= 1e-12
    assert np.abs(p3r_scenario(sc).start_state - q).max() <= 1e-12


# -- (a) the P3R through the generic loop ------------------------------------------------

P3R_CASES = [("abrupt", {}), ("smooth", {}), ("smooth", {"trigger": "anticipate"}),
             ("smooth", {"output_end": "exit"}),
             ("smooth", {"trigger": "anticipate", "output_end": "exit"})]


@pytest.mark.parametrize("method, change", P3R_CASES,
                         ids=[f"{m}-{'-'.join(c.values()) or 'default'}" for m, c in P3R_CASES])
def test_the_generic_loop_reproduces_the_p3r_runs(method, change):
    sc = Scenario(**change)
    ref = p3rlib.simulate(sc, method)
    run = simulate_arm(p3r_scenario(sc), method)
    assert run.joints == p3rlib.JOINTS
    assert run.events() == ref.events()
    assert len(run.events()) >= (3 if method == "abrupt" else 5)
    assert np.abs(run.q - ref.q).max() <= 1e-9
    assert np.abs(run.qd - ref.qd).max() <= 1e-9
    assert np.abs(run.monitor_rate - ref.monitor_rate).max() <= 1e-9
    assert run.tool_error.max() <= 1e-9 and run.closure.max() <= 1e-9


def test_the_scorecard_is_the_same_on_the_generic_chain_code_and_loop():
    # the reproduction's numbers from the kernel, and from the generic loop over the generic
    # chain code (nothing P3R-specific left but the geometry): every row to 1e-9
    sc = Scenario()
    kernel = scorecard(p3rlib.simulate(sc, "abrupt"), p3rlib.simulate(sc, "smooth"))
    generic = scorecard(*(p3rlib.simulate(sc, m, engine="generic")
                          for m in ("abrupt", "smooth")))
    assert [r["quantity"] for r in generic] == [r["quantity"] for r in kernel]
    for a, b in zip(kernel, generic, strict=True):
        assert math.isfinite(a["reproduced"]), a["quantity"]
        assert abs(a["reproduced"] - b["reproduced"]) <= 1e-9 * max(1.0, abs(a["reproduced"])), \
            a["quantity"]


def test_a_p3r_policy_runs_the_generic_loop_too():
    sc = Scenario()
    run = simulate_arm(p3r_scenario(sc), p3r_policy.policy_for(sc, "smooth"))
    assert run.events() == p3rlib.simulate(sc, "smooth").events()
    with pytest.raises(ValueError, match="the policy watches"):
        simulate_arm(p3r_scenario(sc), AbruptPolicy(0.8, coordinate=4))


# -- (b) the Panda: its elbow kept clear of a sphere --------------------------------------

@pytest.fixture(scope="module")
def panda_runs():
    return {(m, dt): simulate_arm(panda_example(dt=dt), m) for dt in DTS
            for m in ("abrupt", "smooth")}


def test_the_panda_sphere_is_placed_where_the_elbow_meets_it():
    lay = panda_layout()
    sc = panda_example()
    task = sc.mechanism.tasks["clearance"]
    assert np.array_equal(task.centre, lay.centre) and task.radius == lay.radius
    assert sc.clearance_limit == lay.limit
    assert lay.alignment > 0.9          # the self-motion moves the elbow along the line
    assert 0.0 < lay.below[0] < lay.t_closest < lay.below[1] < 1.0


@pytest.mark.parametrize("method", ["abrupt", "smooth"])
def test_the_panda_tool_follows_its_path(panda_runs, method):
    for dt in DTS:
        r = panda_runs[method, dt]
        assert r.tool_error.max() <= 1e-9, (dt, r.tool_error.max())
        assert r.closure.max() <= 1e-9


def test_the_panda_reaches_the_limit_holds_it_and_leaves(panda_runs):
    lim = panda_example().clearance_limit
    for (method, dt), r in panda_runs.items():
        names = [n for _, n in r.events()]
        assert names == (["monitoring", "avoid_collision", "monitoring"] if method == "abrupt"
                         else ["monitoring", "input_transition", "avoid_collision",
                               "output_transition", "monitoring"]), (method, dt, names)
        clearance = r.task_measure                      # from the arm's own kinematics
        assert np.abs(clearance - r.task_value).max() <= 1e-9
        avoid = r.condition == "avoid_collision"
        start = int(np.flatnonzero(avoid)[0])
        if method == "smooth":
            assert np.abs(clearance[avoid] - lim).max() <= 1e-9
        else:   # abrupt holds the clearance it reached, one step inside the limit
            assert clearance[start] <= lim
            assert np.abs(clearance[avoid] - clearance[start]).max() <= 1e-9
        assert clearance[: int(np.flatnonzero(r.condition != "monitoring")[0])].min() > lim - 1e-12
        assert clearance[-1] > lim and clearance.min() > 0.0   # left it, never touched it


def _jumps(r):
    """Every arm joint's velocity change across each switch, shape (switches, joints)."""
    return np.array([np.abs(r.arm_qd[i] - r.arm_qd[i - 1]) for i in r.switches()])


def test_smooth_switching_removes_the_panda_velocity_jump(panda_runs):
    smooth = [_jumps(panda_runs["smooth", dt]) for dt in DTS]
    abrupt = [_jumps(panda_runs["abrupt", dt]) for dt in DTS]
    # the abrupt switch into avoid collision: a jump that does not shrink with dt
    entry = [a[0].max() for a in abrupt]
    assert min(entry) > 0.5
    assert max(entry) / min(entry) < 1.05
    # smooth: what changes across a switch is one step of a continuous acceleration,
    # qdd dt. Every joint's change at every switch shrinks over the refinement 2 ms ->
    # 0.5 ms (linear: to 1/4), and the largest change at each switch halves with every
    # halving of dt. (One joint taken alone need not shrink between neighbouring dt:
    # the end of the input quintic leaves the acceleration continuous but not the jerk,
    # so the one-step change is (qdd - jerk dt / 2) dt, whose two terms can cancel.)
    assert all(s.shape == smooth[0].shape for s in smooth)
    assert np.all(smooth[-1] <= 0.4 * smooth[0] + 1e-6), (smooth[-1] / smooth[0]).max()
    for coarse, fine in zip(smooth, smooth[1:], strict=False):
        assert np.all(fine.max(axis=1) <= 0.6 * coarse.max(axis=1))
    assert smooth[-1].max() < 0.01 * min(entry)


def test_the_exit_output_end_leaves_a_jump_in_space_too():
    """As for the P3R: model 1's rate at the exit instant is not its rate at the end."""
    jumps = []
    for dt in (0.001, 0.0005):
        r = simulate_arm(panda_example(dt=dt, output_end="exit"), "smooth")
        jumps.append(_jumps(r)[-1].max())       # the end of the output quartic
    assert min(jumps) > 0.1 and abs(jumps[1] / jumps[0] - 1) < 0.1


def test_the_anticipating_trigger_keeps_the_panda_outside_the_limit():
    sc = panda_example(trigger="anticipate")
    r = simulate_arm(sc, "smooth")
    limit_run = simulate_arm(panda_example(), "smooth")
    assert r.events()[1][0] < limit_run.events()[1][0]
    assert r.task_measure.min() >= sc.clearance_limit - 1e-9
    assert limit_run.task_measure.min() < sc.clearance_limit - 1e-3


# -- a joint-limit margin, the other secondary task ---------------------------------------

def test_a_joint_limit_margin_switches_through_the_same_loop():
    arm = panda_arm()
    q0 = np.array(PANDA_READY)
    path = panda_example().path
    free = TaskMechanism(ToolTask(arm), [JointLimitMargin(arm, "j1", "upper")])
    alone = simulate_arm(ArmScenario(free, path, q0, -1e3, model1=("tool", "j3")), "abrupt")
    j1 = alone.arm_q[:, 0]
    assert j1[0] - j1.min() > 0.2                  # model 1 turns j1 down and back
    lower, margin = float(j1.min()) - 0.02, 0.05   # model 1 alone goes 0.03 rad inside
    mech = TaskMechanism(ToolTask(arm), [JointLimitMargin(arm, "j1", "lower", limit=lower)])
    sc = ArmScenario(mech, path, q0, margin, model1=("tool", "j3"), t_in=0.1, t_out=0.05)
    assert sc.model2[-1] == "j1" and sc.coordinate.sign == 1.0
    r = simulate_arm(sc, "smooth")
    assert [n for _, n in r.events()] == ["monitoring", "input_transition", "avoid_collision",
                                          "output_transition", "monitoring"]
    avoid = r.condition == "avoid_collision"
    assert np.abs(r.task_measure[avoid] - margin).max() <= 1e-9
    assert np.abs(r.arm_q[avoid, 0] - lower - margin).max() <= 1e-9
    assert r.tool_error.max() <= 1e-9
    assert r.arm_q[:, 0].min() > lower


# -- the scenario's checks ---------------------------------------------------------------

def _p3r(**kw):
    return p3r_scenario(Scenario()).replace(**kw)


@pytest.mark.parametrize("kw, error, message", [
    (dict(model2=("tool", "B")), PrimaryChoiceError, "model2 must be model1"),
    (dict(model1=("tool", "pr")), PrimaryChoiceError, "model1 must impose"),
    (dict(clearance_limit=5.0), ValueError, "already inside the limit"),
    (dict(t_in=0.0001), ValueError, "t_in .* must be at least dt"),
    (dict(trigger="soon"), ValueError, "trigger must be one of"),
    (dict(joint_rates={"B": 0.1}), ValueError, "joint_rates names"),
    (dict(path=lambda t: (1.0, 2.0)), ValueError, "the path's pose"),
    (dict(path=42), ValueError, "path must be a function"),
])
def test_bad_scenarios_are_refused_with_the_field_named(kw, error, message):
    with pytest.raises(error, match=message):
        _p3r(**kw)


def test_an_arm_without_redundancy_is_refused():
    from p3rlib.arms import Arm
    arm = Arm(("a", "b", "c"), ("R",) * 3, [[1, 0, 0], [1, 0, -1], [1, 0, -2]],
              [[1, 0, 3], [0, 1, 0], [0, 0, 1]], points={"elbow": (1, [1.0, 0.0])})
    mech = TaskMechanism(ToolTask(arm), [ClearanceTask(arm, "elbow", (1.0, 1.5), 0.2)])
    with pytest.raises(PrimaryChoiceError, match="no redundancy"):
        ArmScenario(mech, lambda t: ((2.2, 0.5, 0.0), (0.0, 0.0, 0.0)), [0.5, -1.0, 0.5], 0.1)


def test_a_profile_of_the_imposed_joint_is_integrated_by_the_trapezoid_rule():
    sc = _p3r(joint_rates=lambda t: -0.1 - 0.2 * t, duration=0.1)
    run = ArmStepper(sc)
    q = sc.start_state.copy()
    cond = generic_policy.MONITORING
    for k in range(100):
        qd, lu = run.solve(q, k, cond)
        q, _ = run.advance(q, qd, k, lu, cond)
    # q_A(t) = q_A0 - 0.1 t - 0.1 t^2, exact for the trapezoid rule of a linear rate
    assert q[0] == pytest.approx(sc.start_state[0] - 0.1 * 0.1 - 0.1 * 0.01, abs=1e-14)
    assert math.isclose(qd[0], -0.1 - 0.2 * 0.099, abs_tol=1e-15)


def _numbers(x, path=()):
    """Every number in a JSON document, with where it sits."""
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _numbers(v, (*path, k))
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from _numbers(v, (*path, i))
    elif isinstance(x, (int, float)) and not isinstance(x, bool):
        yield path, float(x)


def test_default_engine_refuses_a_bad_engine_at_the_call():
    from p3rlib.p3r.simulation import default_engine

    with pytest.raises(ValueError,
                       match="engine must be 'kernel', 'stepper' or 'generic', got 'bogus'"):
        default_engine("bogus")


def test_the_reproduction_on_the_generic_loop_gives_the_same_files(tmp_path):
    # `reproduce --engine stepper`: every simulation of the reproduction (the runs, the
    # scorecard, the dt study, the continuity table) on the generic arm loop
    import json

    from p3rlib.cli.reproduction import reproduce
    from p3rlib.p3r.io import read_csv

    out = {e: tmp_path / e for e in ("kernel", "stepper")}
    summary = {e: reproduce(out[e], fit=False, progress=False, engine=e) for e in out}
    assert summary["stepper"]["engine"] == "stepper" and summary["kernel"]["engine"] == "kernel"
    docs = {e: json.loads((out[e] / "scorecard.json").read_text(encoding="utf-8")) for e in out}
    a, b = (list(_numbers(docs[e])) for e in ("kernel", "stepper"))
    assert [p for p, _ in a] == [p for p, _ in b] and len(a) > 50
    for (where, x), (_, y) in zip(a, b, strict=True):  # 182 numbers, none of them a wall time
        assert abs(x - y) <= 1e-9 * max(1.0, abs(x)), where
    for name in ("abrupt.csv", "smooth.csv"):
        ka, kb = read_csv(out["kernel"] / name), read_csv(out["stepper"] / name)
        assert ka.keys() == kb.keys()
        for col in ka:
            if np.asarray(ka[col]).dtype.kind == "f":
                assert np.abs(np.asarray(ka[col]) - np.asarray(kb[col])).max() <= 1e-9, col
            else:
                assert list(ka[col]) == list(kb[col]), col


@pytest.mark.parametrize("dt", [0.00201, 0.0015, 0.0007])
def test_a_time_step_that_does_not_divide_the_duration_ends_before_it_on_every_loop(dt):
    """One sample rule (arms.loop.sample_count): the kernel, the generic loop, an arm
    scenario and the teaching loop stop at the last sample before the duration."""
    from p3rlib.arms.examples import p3r_scenario
    from p3rlib.p3r.simulation import simulate
    from p3rlib.p3r.stepping import run_steps

    sc = Scenario(dt=dt)
    n = math.floor(sc.duration / dt) + 1
    assert sc.n_steps == p3r_scenario(sc).n_steps == n
    for method in ("abrupt", "smooth"):
        kernel, generic = simulate(sc, method), simulate(sc, method, engine="stepper")
        assert len(kernel.t) == len(generic.t) == n and kernel.t[-1] <= sc.duration
        assert kernel.events() == generic.events()
        assert np.abs(kernel.q - generic.q).max() < 1e-9
    assert len(run_steps(sc, newton_steps=1).t) == n   # the teaching loop's arrays fit


@pytest.mark.parametrize("args, words", [((1.0, 0.0), "dt must be a positive"),
                                         ((1.0, -1e-3), "dt must be a positive"),
                                         ((-1.0, 1e-3), "duration must be a positive"),
                                         ((True, 1e-3), "duration must be a positive"),
                                         ((1.0, "0.001"), "dt must be a positive"),
                                         ((1e300, 1e-300), "not a finite number of steps")])
def test_sample_count_refuses_what_is_no_duration_or_time_step(args, words):
    from p3rlib.arms.loop import sample_count

    with pytest.raises(ValueError, match=words):
        sample_count(*args)


def _blas_threads_seen_by_the_loop(monkeypatch, run):
    """The BLAS thread counts the one loop (``steps``) starts with, inside ``run()``
    called with two threads; and the counts after it."""
    import scipy.linalg  # noqa: F401 - scipy's OpenBLAS loaded before the run
    from threadpoolctl import threadpool_info, threadpool_limits

    import p3rlib.arms.loop as loop

    seen, real = [], loop.steps

    def spy(*args, **kwargs):
        seen.append({i["filepath"]: i["num_threads"] for i in threadpool_info()
                     if i["user_api"] == "blas"})
        return (yield from real(*args, **kwargs))

    monkeypatch.setattr(loop, "steps", spy)
    with threadpool_limits(limits=2, user_api="blas"):
        out = run()
        after = {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}
    monkeypatch.undo()
    assert len(seen) == 1 and len(seen[0]) >= 2, seen  # numpy's and scipy's OpenBLAS
    return set(seen[0].values()), after, out


def test_an_arm_run_uses_one_blas_thread_and_gives_the_threads_back(monkeypatch):
    """A serial arm run limits every loaded BLAS to one thread (6 x 6 solves: threads
    only wait on each other) and restores the caller's count after it; the P3R's float
    kernel, which calls no BLAS, leaves the count alone (the limit costs about 1 ms)."""
    from p3rlib.arms.loop import simulate_arm

    sc = panda_example(dt=0.01).replace(duration=0.05)
    inside, after, r = _blas_threads_seen_by_the_loop(monkeypatch,
                                                      lambda: simulate_arm(sc, "smooth"))
    assert inside == {1} and after == {2}
    assert np.array_equal(r.q, simulate_arm(sc, "smooth").q)
    inside, after, _ = _blas_threads_seen_by_the_loop(
        monkeypatch, lambda: p3rlib.simulate(p3rlib.Scenario(duration=0.05), "smooth"))
    assert inside == {2} and after == {2}
