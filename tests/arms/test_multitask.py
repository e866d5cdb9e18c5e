"""Several secondary tasks at once (issue 24, item 3): p3rlib.arms.multitask.

The Panda's flange position follows a circle (``ToolTask(position_only=True)``: four
degrees of redundancy) while its forearm is kept clear of two spheres and ``j1`` clear
of a lower limit, each task with its own four conditions (two for abrupt switching).
The runs are short (1 s at dt = 4 ms and 2 ms) so the file stays within seconds.
"""

import inspect

import numpy as np
import pytest

from p3rlib.arms import (
    PANDA_READY,
    ClearanceTask,
    JointLimitMargin,
    TaskMechanism,
    ToolTask,
    panda_arm,
)
from p3rlib.arms import switching as sw
from p3rlib.arms.examples import CirclePath
from p3rlib.arms.loop import ArmScenario
from p3rlib.arms.multitask import (
    MultiTaskPolicy,
    MultiTaskResult,
    MultiTaskScenario,
    MultiTaskStepper,
    TaskConditions,
    halving,
    multitask_policy,
    panda_multitask_example,
    panda_multitask_layout,
    simulate_multitask,
)
from p3rlib.arms.policy import MONITORING, AbruptPolicy, Condition
from p3rlib.kinematics.closure import ClosureError
from p3rlib.kinematics.davies import PrimaryChoiceError

DT = 0.004


@pytest.fixture(scope="module")
def runs():
    """Both methods on the Panda example at DT and DT / 2: ``{(method, dt): result}``."""
    out = {}
    for dt in (DT, DT / 2):
        sc = panda_multitask_example(dt=dt)
        for method in ("abrupt", "smooth"):
            out[method, dt] = simulate_multitask(sc, method)
    return out


def _tol(run: MultiTaskResult) -> float:
    """The closure's level: the run's largest closure error, with room for round-off."""
    return max(100 * float(run.closure.max()), 1e-10)


# -- (a) two tasks active together, both held ------------------------------------------

def test_two_tasks_are_active_together_and_both_are_held(runs):
    run = runs["smooth", DT]
    sc = run.scenario
    tol = _tol(run)
    both = np.flatnonzero(run.active_count >= 2)
    assert both.size >= 5                                   # a stretch, not one sample
    names = {t: run.task_condition[t] for t in sc.tasks}
    for t, value in run.task_value.items():
        limit = sc.limits[t]
        assert value.min() >= limit - tol, t
        # the joint vector's coordinate is the arm's own (forward kinematics)
        assert np.abs(run.task_measure[t] - value).max() <= 1e-9, t
        # while held, the task is at its limit
        held = names[t] == sw.AVOID_COLLISION
        assert held.any(), t
        assert np.abs(value[held] - limit).max() <= tol, t
    # a sample where one task is held at its limit and another is imposed too
    held_with_other = [k for k in both if any(names[t][k] == sw.AVOID_COLLISION
                                              for t in sc.tasks)]
    assert held_with_other
    # the margin: j1 stays its limit above the lower bound the scenario set, and every
    # joint within the Panda's own limits; the flange stays on its circle
    lay = panda_multitask_layout()
    j1 = run.column("j1")
    assert j1.min() >= lay.j1_lower + sc.limits["j1_lower"] - tol
    arm = sc.mechanism.arm
    assert np.all(run.arm_q >= arm.limits[:, 0]) and np.all(run.arm_q <= arm.limits[:, 1])
    assert run.tool_error.max() <= 1e-9
    assert run.fallbacks == ()


def test_every_task_goes_through_its_four_conditions(runs):
    four = ["monitoring", "input_transition", "avoid_collision", "output_transition",
            "monitoring"]
    two = ["monitoring", "avoid_collision", "monitoring"]
    for method, expected in (("smooth", four), ("abrupt", two)):
        run = runs[method, DT]
        for t in run.scenario.tasks:
            assert [c for _, c in run.task_events(t)] == expected, (method, t)


def test_model_1_alone_would_cross_every_limit():
    # the layout puts each limit where model 1 alone goes `depth` inside it
    lay = panda_multitask_layout()
    depth = inspect.signature(panda_multitask_layout).parameters["depth"].default
    for name, low in lay.model1_minimum.items():
        assert low == pytest.approx(lay.limit - depth, abs=1e-9), name


# -- (b) velocity continuity under dt halving -------------------------------------------

def test_smooth_velocity_changes_halve_with_dt_abrupt_do_not(runs):
    smooth = runs["smooth", DT / 2].velocity_change / runs["smooth", DT].velocity_change
    abrupt = runs["abrupt", DT / 2].velocity_change / runs["abrupt", DT].velocity_change
    assert 0.3 < smooth < 0.7
    assert abrupt > 0.85
    # the abrupt jump is far above anything the smooth run does in a step
    assert runs["abrupt", DT].velocity_change > 5 * runs["smooth", DT].velocity_change


def test_halving_is_the_ratio_of_the_two_runs():
    sc = panda_multitask_example(dt=DT, duration=0.2)
    got = halving(sc, "smooth")["smooth"]
    direct = [simulate_multitask(sc.replace(dt=dt), "smooth").velocity_change
              for dt in (DT, DT / 2)]
    assert (got.change, got.change_half) == pytest.approx(direct, rel=1e-12)
    assert got.ratio == pytest.approx(direct[1] / direct[0], rel=1e-12)


# -- (c) a task entering while another is in its transition ------------------------------

def test_a_task_entering_during_anothers_transition_stays_smooth():
    # a long input transition: j1_lower's margin enters while sphere1 is still in its own
    res = {dt: simulate_multitask(panda_multitask_example(dt=dt, t_in=0.3), "smooth")
           for dt in (DT, DT / 2)}
    for run in res.values():
        c = run.task_condition
        k = int(np.flatnonzero(c["j1_lower"] == sw.INPUT_TRANSITION)[0])
        assert c["sphere1"][k] == sw.INPUT_TRANSITION
        assert c["sphere1"][k - 1] == sw.INPUT_TRANSITION   # it was already under way
    ratio = res[DT / 2].velocity_change / res[DT].velocity_change
    assert 0.3 < ratio < 0.7


def test_a_task_entering_during_anothers_output_transition_stays_smooth():
    # short input transitions, long output ones: sphere2 enters while j1_lower's quartic
    # runs, whose look-ahead had sphere2 watched; the quartic is found again there
    res = {dt: simulate_multitask(panda_multitask_example(dt=dt, t_in=0.05, t_out=0.15),
                                  "smooth") for dt in (DT, DT / 2)}
    for run in res.values():
        c = run.task_condition
        k = int(np.flatnonzero(c["sphere2"] == sw.INPUT_TRANSITION)[0])
        assert c["j1_lower"][k] == sw.OUTPUT_TRANSITION
        replanned = [x for x in run.transitions
                     if x[1] == "j1_lower" and x[2] == sw.OUTPUT_TRANSITION]
        assert len(replanned) >= 2 and any(x[0] == run.t[k] for x in replanned)
        assert run.fallbacks == ()
        tol = _tol(run)
        assert all(v >= run.scenario.limits[t] - tol for t, v in run.task_minimum.items())
    ratio = res[DT / 2].velocity_change / res[DT].velocity_change
    assert 0.3 < ratio < 0.7


def test_the_look_ahead_lets_the_other_tasks_transitions_run_out():
    sc = panda_multitask_example(dt=DT, duration=0.2)
    run = MultiTaskStepper(sc)
    quintic = sw.quintic(0.0, 0.1, (0.08, -0.3, 0.0), (sc.limits["sphere1"], 0.0, 0.0))
    base = TaskConditions((Condition(sw.INPUT_TRANSITION, quintic), MONITORING, MONITORING))
    view = run.view(2, base)
    assert view.conditions_at(40) is base                    # the policies unknown
    run.policies = multitask_policy(sc, "smooth").policies
    assert view.conditions_at(10).parts[0] is base.parts[0]  # still in the quintic
    later = view.conditions_at(40)                           # t = 0.16 s: it has ended
    assert later.parts[0].name == sw.AVOID_COLLISION
    assert later.parts[0].hold == pytest.approx(sc.limits["sphere1"], abs=1e-15)
    assert later.parts[1:] == base.parts[1:]


def test_a_failed_look_ahead_ends_the_quartic_on_the_carried_exit_rate(monkeypatch):
    import p3rlib.arms.multitask as mt

    def fails(*args, **kwargs):
        raise ClosureError("the circuits could not be closed")

    monkeypatch.setattr(mt, "matched_quartic", fails)
    with pytest.warns(mt.UnmatchedQuartic) as said:
        run = simulate_multitask(panda_multitask_example(dt=DT), "smooth")
    outs = [(t, task) for t, task, name, _ in run.transitions if name == sw.OUTPUT_TRANSITION]
    assert run.fallbacks == tuple(outs) and len(outs) == 3
    assert [str(w.message).split(":")[0] for w in said] == [f"task {t!r}" for _, t in outs]
    assert all("could not be closed" in str(w.message) for w in said)
    for t, task, name, quartic in run.transitions:
        if name == sw.OUTPUT_TRANSITION:   # it ends on the task's exit-test rate at t,
            k, i = round(t / DT), run.scenario.tasks.index(task)   # carried over t_out
            rate = run.monitor_rate[k, i]
            acc = (rate - run.monitor_rate[k - 1, i]) / DT
            end = quartic.at(quartic.t_end)
            assert end[1] == pytest.approx(rate + acc * run.scenario.t_out, abs=1e-12)
            assert end[2] == pytest.approx(acc, rel=1e-9)


def test_long_output_transitions_stay_outside_every_limit_and_smooth():
    # t_out = 0.2 s: the exit instant's rate and acceleration as the first candidate of
    # the matched fixed point took each quartic inside its limit (by about a t_out^2 / 12)
    # and the look-ahead failed; the run then stopped on a ClosureError at t = 0.496 s
    res = {dt: simulate_multitask(panda_multitask_example(dt=dt, duration=0.6, t_in=0.05,
                                                          t_out=0.2), "smooth")
           for dt in (DT, DT / 2)}
    for run in res.values():
        tol = _tol(run)
        assert all(v >= run.scenario.limits[t] - tol for t, v in run.task_minimum.items())
        assert run.fallbacks == ()
        outs = {task for t, task, name, _ in run.transitions if name == sw.OUTPUT_TRANSITION}
        assert outs == {"sphere1", "j1_lower"}   # both quartics, and beyond t = 0.496 s
        assert run.t[-1] > 0.496
    ratio = res[DT / 2].velocity_change / res[DT].velocity_change
    assert 0.3 < ratio < 0.7


# -- (d) too little redundancy -------------------------------------------------------------

def _panda_tasks(arm):
    return [ClearanceTask(arm, "elbow", [0.3, 0.3, 0.6], 0.05),
            JointLimitMargin(arm, "j1", "lower", limit=-0.7)]


def _panda_path(arm):
    T0 = arm.tool_pose(PANDA_READY)
    return CirclePath(T0[:3, 3] - [0, 0.1, 0], 0.1, [0, 1, 0], [0, 0, 1], 2 * np.pi, T0[:3, :3])


def test_two_tasks_over_the_whole_pose_are_too_many():
    arm = panda_arm()
    mech = TaskMechanism(ToolTask(arm), _panda_tasks(arm))
    with pytest.raises(ValueError, match=r"too little redundancy .* r = 1 < k = 2") as e:
        MultiTaskScenario(mech, _panda_path(arm), PANDA_READY, 0.05)
    assert "position_only=True" in str(e.value)
    # one of them is fine
    sc = MultiTaskScenario(mech, _panda_path(arm), PANDA_READY, 0.05, tasks=["j1_lower"])
    assert sc.redundancy == 1


def test_five_tasks_over_the_position_are_too_many():
    arm = panda_arm()
    tool = ToolTask(arm, position_only=True)
    margins = [JointLimitMargin(arm, j, "upper", limit=2.8) for j in ("j1", "j3", "j5", "j7")]
    mech = TaskMechanism(tool, [*margins, ClearanceTask(arm, "elbow", [0.3, 0.3, 0.6], 0.05)])
    with pytest.raises(ValueError, match=r"r = 4 < k = 5: give at most 4 tasks$"):
        MultiTaskScenario(mech, _panda_path(arm), PANDA_READY, 0.05)


def test_the_one_task_loop_refuses_a_position_only_tool():
    arm = panda_arm()
    mech = TaskMechanism(ToolTask(arm, position_only=True), _panda_tasks(arm)[1:])
    with pytest.raises(ValueError, match="position only"):
        ArmScenario(mech, _panda_path(arm), PANDA_READY, clearance_limit=0.05)


# -- (e) bad input ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def short():
    return panda_multitask_example(dt=DT, duration=0.02)


@pytest.mark.parametrize("changes, message", [
    ({"limits": {"sphere1": 0.05}}, "one limit per task"),
    ({"limits": "near"}, "limits"),
    ({"limits": 1.0}, "already inside the limit"),
    ({"tasks": ["nope"]}, "tasks must name"),
    ({"tasks": ["sphere1", "sphere1"]}, "each once"),
    ({"tasks": "sphere1"}, "non-empty sequence"),
    ({"tasks": []}, "non-empty sequence"),
    ({"dt": -0.001}, "dt"),
    ({"dt": 1e-10}, "dt must be at least"),
    ({"dt": 1e-8, "t_in": 0.1}, "at most 999999 are allowed"),
    ({"t_in": 0.001}, r"t_in \(0.001 s\) must be at least dt"),
    ({"trigger": "soon"}, "trigger must be one of"),
    ({"output_end": "never"}, "output_end must be one of"),
    ({"swaps": "j3"}, "swaps must be a mapping"),
    ({"joint_rates": {"j2": 0.1}}, r"joint_rates names \['j2'\]"),
    ({"q0": [0.0] * 6}, "q"),
    ({"path": 3.0}, "path must be a function"),
    ({"mechanism": "panda"}, "mechanism must be a TaskMechanism"),
    ({"length": -1.0}, "length"),
    ({"colour": "red"}, "unknown scenario field"),
])
def test_bad_scenario_fields(short, changes, message):
    with pytest.raises(ValueError, match=message):
        short.replace(**changes)


@pytest.mark.parametrize("changes, message", [
    ({"swaps": {"sphere1": "j3"}}, "swaps must give each task"),
    ({"swaps": {"sphere1": "j3", "sphere2": "j3", "j1_lower": "j5"}}, "its own arm joint"),
    ({"model1": ("tool", "j1", "j3", "j5", "j6")}, "must not impose the joints"),
])
def test_bad_primaries(short, changes, message):
    with pytest.raises(PrimaryChoiceError, match=message):
        short.replace(**changes)


def test_bad_run_arguments(short):
    with pytest.raises(ValueError, match="method must be 'abrupt', 'smooth'"):
        simulate_multitask(short, "gentle")
    with pytest.raises(ValueError, match="scenario must be a MultiTaskScenario"):
        simulate_multitask("scenario.json")
    with pytest.raises(ValueError, match="methods must be some of"):
        halving(short, ["gentle"])
    with pytest.raises(ValueError, match="the policy has 1 tasks' policies"):
        simulate_multitask(short, MultiTaskPolicy([AbruptPolicy(0.05, coordinate=0)]))
    with pytest.raises(ValueError, match="non-empty sequence of SwitchingPolicy"):
        MultiTaskPolicy([])
    with pytest.raises(ValueError, match="position_only must be True or False"):
        ToolTask(panda_arm(), position_only="yes")
    run = simulate_multitask(short, "abrupt")
    with pytest.raises(ValueError, match="unknown task 'nope'"):
        run.task_events("nope")


def test_the_default_swaps_skip_an_assignment_singular_at_the_start():
    # three tasks on the Panda's position (the forearm against two spheres, j1's margin):
    # model 1's arm joints in order give j1_lower a swap whose model is singular at the
    # start; the default takes the first assignment under which no model is
    from p3rlib.arms.multitask_scenarios import circle_multitask_scenario
    from p3rlib.arms.tasks import LinkClearanceTask
    from p3rlib.kinematics.davies import SingularNetworkError

    arm, lay = panda_arm(), panda_multitask_layout()
    tasks = [LinkClearanceTask(arm, ("elbow", "wrist"), c, lay.radius, q_ref=PANDA_READY,
                               name=f"clearance{n}") for n, c in enumerate(lay.centres, 1)]
    tasks.append(JointLimitMargin(arm, "j1", "lower"))
    limits = {"clearance1": 0.05, "clearance2": 0.05, "j1_lower": 2.33}
    sc = circle_multitask_scenario(arm, PANDA_READY, tasks, limits, duration=0.02, dt=DT)
    imposed = [j for j in sc.model1 if j in arm.joints]
    in_order = dict(zip(sc.tasks, imposed, strict=False))
    assert sc.swaps != in_order
    with pytest.raises(SingularNetworkError, match="at the start"):
        sc.replace(swaps=in_order)
    # every model of the chosen assignment is regular at the start (it was built)
    assert sc.replace(swaps=sc.swaps).swaps == sc.swaps
