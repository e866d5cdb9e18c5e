"""The batched engine for generic arms (p3rlib.arms.batch) against the serial loop, run by run.

Oracle: :func:`p3rlib.arms.simulate_arm` on each scenario alone (its result, or the
error it raises). The Panda with its sphere moved, a run whose path leaves the reach,
and the P3R through :func:`p3rlib.arms.p3r_scenario`; abrupt and smooth, both
triggers and both output ends. Runs at dt = 2 ms and 0.7 s (every switch of these
runs is before 0.6 s).
"""

import numpy as np
import pytest

from p3rlib.arms import (
    PANDA_READY,
    ArmScenario,
    JointLimitMargin,
    TaskMechanism,
    ToolTask,
    p3r_scenario,
    panda_arm,
    panda_example,
    panda_layout,
    simulate_arm,
)
from p3rlib.arms.batch import simulate_arm_batch
from p3rlib.p3r import Scenario

RNG_SEED = 20261216
ATOL = 1e-9  # the tolerance, batched against serial


def _serial(sc, method):
    try:
        return simulate_arm(sc, method)
    except ValueError as e:
        return e


def _same_run(b, s) -> str:
    """Batched run ``b`` is serial run ``s``: the same error, or the same run to ATOL."""
    if isinstance(s, Exception):
        assert type(b) is type(s) and str(b) == str(s), (b, s)
        return "failed"
    assert not isinstance(b, Exception), b
    assert b.events() == s.events()
    assert [(t, n) for t, n, _ in b.transitions] == [(t, n) for t, n, _ in s.transitions]
    for (_, _, pb), (_, _, ps) in zip(b.transitions, s.transitions, strict=True):
        assert (pb is None) == (ps is None)
        if ps is not None:
            np.testing.assert_allclose(pb.coefficients, ps.coefficients, rtol=1e-9, atol=ATOL)
    assert b.joints == s.joints and b.method == s.method
    np.testing.assert_allclose(b.q, s.q, rtol=0, atol=ATOL)
    np.testing.assert_allclose(b.qd, s.qd, rtol=0, atol=ATOL)
    np.testing.assert_allclose(b.monitor_rate, s.monitor_rate, rtol=0, atol=ATOL)
    np.testing.assert_allclose(b.tool_error, s.tool_error, rtol=0, atol=1e-12)
    assert b.tool_error.max() < 1e-9 and b.closure.max() <= 1e-9
    return "ok"


@pytest.fixture(scope="module")
def panda_scenarios():
    """The layout's sphere, the sphere moved by a seeded random offset, and a run whose
    imposed j3 rate carries the arm out of the path's reach.

    That run leaves the reach by a wide margin, before its first switch (closure error
    2.1 after the last Newton step at t = 0.092 s): at -3 rad/s it left the reach only
    on some CPUs' BLAS kernels, and only because the predictor extrapolated the rates
    through the abrupt switch (it runs since the predictor restarts there).
    """
    rng = np.random.default_rng(RNG_SEED)
    c = panda_layout().centre
    out = {}
    for trigger, end in (("limit", "matched"), ("anticipate", "exit")):
        base = panda_example(dt=0.002, trigger=trigger, output_end=end).replace(duration=0.7)
        moved = panda_example(dt=0.002, trigger=trigger, output_end=end,
                              centre=c + rng.uniform(-0.03, 0.03, 3)).replace(duration=0.7)
        out[trigger, end] = [base, moved, base.replace(joint_rates=-10.0)]
    return out


@pytest.mark.parametrize("method, trigger, end", [
    ("abrupt", "limit", "matched"), ("smooth", "limit", "matched"),
    ("smooth", "anticipate", "exit")])
def test_panda_batch_is_the_serial_loop(panda_scenarios, method, trigger, end):
    scs = panda_scenarios[trigger, end]
    runs = simulate_arm_batch(scs, method)
    serial = [_serial(sc, method) for sc in scs]
    assert [_same_run(b, s) for b, s in zip(runs, serial, strict=True)] == ["ok", "ok",
                                                                            "failed"]
    # the check bites: both runs switch, and the moved sphere moves the switches
    want = 2 if method == "abrupt" else 4
    assert [len(r.switches()) for r in serial[:2]] == [want, want]
    assert serial[0].events() != serial[1].events()
    assert "left the arm's reach" in str(serial[2])


@pytest.mark.parametrize("method, trigger, end", [
    ("abrupt", "limit", "matched"), ("smooth", "limit", "matched"),
    ("smooth", "anticipate", "exit")])
def test_p3r_batch_is_the_serial_loop(method, trigger, end):
    scs = [p3r_scenario(Scenario(dt=0.002, obstacle_center=(2.1 + dx, 3.5), trigger=trigger,
                                 output_end=end)) for dx in (-0.1, 0.2)]
    runs = simulate_arm_batch(scs, method)
    serial = [simulate_arm(sc, method) for sc in scs]
    assert [_same_run(b, s) for b, s in zip(runs, serial, strict=True)] == ["ok", "ok"]
    assert serial[0].events()[1][0] != serial[1].events()[1][0]


def test_chunks_and_progress_change_nothing():
    scs = [p3r_scenario(Scenario(dt=0.002, duration=0.5, obstacle_center=(2.1 + dx, 3.5)))
           for dx in (-0.1, 0.0, 0.1)]
    done = []
    one = simulate_arm_batch(scs, "smooth", chunk=2, progress=done.append)
    many = simulate_arm_batch(scs, "smooth")
    assert done == [1, 1, 1]
    for a, b in zip(one, many, strict=True):
        assert a.events() == b.events()
        np.testing.assert_allclose(a.qd, b.qd, rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def p3r_sc():
    return p3r_scenario(Scenario(dt=0.002, duration=0.1))


@pytest.mark.parametrize("make, kw, message", [
    (lambda sc: [], {}, "scenarios is empty"),
    (lambda sc: sc, {}, "scenarios must be a sequence of ArmScenario"),
    (lambda sc: "runs", {}, "scenarios must be a sequence of ArmScenario"),
    (lambda sc: [sc, Scenario()], {}, r"scenarios\[1\] must be an ArmScenario"),
    (lambda sc: [sc], {"method": "fast"}, "method must be 'abrupt' or 'smooth', got 'fast'"),
    (lambda sc: [sc], {"chunk": 0}, "chunk must be an integer >= 1, got 0"),
    (lambda sc: [sc], {"chunk": True}, "chunk must be an integer >= 1, got True"),
    (lambda sc: [sc], {"progress": 3}, "progress must be a function"),
    (lambda sc: [sc, sc.replace(dt=0.001)], {},
     r"scenarios\[1\] differs from scenarios\[0\] in its dt \(0.001, not 0.002\)"),
    (lambda sc: [sc, sc.replace(t_in=0.2)], {}, "differs from scenarios.0. in its t_in"),
    (lambda sc: [sc, sc.replace(model1=("tool", "B"), model2=("tool", "pr"))], {},
     "in its model1"),
])
def test_bad_input_is_refused(p3r_sc, make, kw, message):
    with pytest.raises(ValueError, match=message):
        simulate_arm_batch(make(p3r_sc), **kw)


def test_mixed_arms_are_refused(p3r_sc):
    panda = panda_example(dt=0.002).replace(duration=0.1)
    with pytest.raises(ValueError, match=r"scenarios\[1\] differs from scenarios\[0\] in its "
                                         r"arm's joints"):
        simulate_arm_batch([p3r_sc, panda])


def test_joint_limit_margins_of_their_own_limits():
    """The other secondary task: each run's margin of j1 from its own lower limit (the
    coordinate's offset) and its own clearance_limit, j1 where model 1 alone goes 2
    and 4 cm inside."""
    arm, q0 = panda_arm(), np.array(PANDA_READY)
    path = panda_example(dt=0.002).path
    free = TaskMechanism(ToolTask(arm), [JointLimitMargin(arm, "j1", "upper")])
    alone = simulate_arm(ArmScenario(free, path, q0, -1e3, model1=("tool", "j3"), dt=0.002),
                         "abrupt")
    low = float(alone.arm_q[:, 0].min())
    scs = [ArmScenario(TaskMechanism(ToolTask(arm), [JointLimitMargin(arm, "j1", "lower",
                                                                      limit=low - d)]),
                       path, q0, lim, model1=("tool", "j3"), t_in=0.1, t_out=0.05, dt=0.002)
           for d, lim in ((0.03, 0.05), (0.01, 0.05))]
    assert scs[0].coordinate.offset != scs[1].coordinate.offset
    runs = simulate_arm_batch(scs, "smooth")
    serial = [simulate_arm(s, "smooth") for s in scs]
    assert [_same_run(b, s) for b, s in zip(runs, serial, strict=True)] == ["ok", "ok"]
    assert [len(s.switches()) for s in serial] == [4, 4]
    assert serial[0].events()[1][0] != serial[1].events()[1][0]


def test_runs_the_batch_cannot_decide_go_to_the_serial_loop(monkeypatch):
    """Every model counted as near its singularity: each run is handed to simulate_arm,
    which decides (here: runs them through), and the results are its own."""
    from p3rlib.arms import batch

    scs = [p3r_scenario(Scenario(dt=0.002, duration=0.4, obstacle_center=(2.1 + dx, 3.5)))
           for dx in (0.0, 0.1)]
    calls = []
    serial = batch.simulate_arm

    def counted(sc, method, **options):
        calls.append(sc)
        return serial(sc, method, **options)

    monkeypatch.setattr(batch, "_NEAR", 0.0)
    monkeypatch.setattr(batch, "simulate_arm", counted)
    runs = simulate_arm_batch(scs, "smooth")
    assert calls == scs
    for b, s in zip(runs, scs, strict=True):
        assert _same_run(b, serial(s, "smooth")) == "ok"


def test_runs_off_their_branch_are_the_serial_ones():
    """j3 driven at -2 rad/s with the sphere 6 to 8 cm aside: paths leave the reach, and
    some closures jump to another branch (a joint moving by about 3 rad in a 2 ms step
    whose rates give a few hundredths). The step check refuses those
    (:func:`~p3rlib.kinematics.integration.check_steps`; before it, such runs went on
    with the clearance changed by more than 0.1 m in one step). Every such run is the
    serial loop's own: the same error, or the same run."""
    c = panda_layout().centre
    scs = [panda_example(dt=0.002, centre=c + [-0.025, y, z]).replace(joint_rates=-2.0,
                                                                       duration=0.4)
           for y in (0.06, 0.07, 0.08) for z in (0.0, 0.01, 0.02)]
    runs = simulate_arm_batch(scs, "abrupt")
    serial = [_serial(sc, "abrupt") for sc in scs]
    outcome = [_same_run(b, s) for b, s in zip(runs, serial, strict=True)]
    assert "failed" in outcome
