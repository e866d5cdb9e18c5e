"""simulate_arm warns a LimitWarning per joint beyond the arm's published limits."""

import math
import warnings

import numpy as np
import pytest

from p3rlib.arms.actuators import ActuatorLimits, LimitWarning, panda_limits, published_limits
from p3rlib.arms.catalog import p3r_arm, panda_arm
from p3rlib.arms.dynamics import limit_ratios, run_kinematics, warn_limits
from p3rlib.arms.examples import p3r_scenario, panda_example
from p3rlib.arms.loop import simulate_arm
from p3rlib.p3r import Scenario
from p3rlib.p3r.simulation import simulate

KINEMATIC = ("velocity", "acceleration", "jerk")


def _warned(run):
    """Run ``run()`` recording every warning: (its result, the LimitWarnings)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = run()
    return out, [w for w in caught if issubclass(w.category, LimitWarning)]


def _beyond(rows, kinds=KINEMATIC):
    """joint -> the kinds whose ratio exceeds 1, from limit_ratios (joints with any)."""
    out = {}
    for row in rows:
        over = [k for k in kinds if row[f"ratio_{k}"] > 1.0]
        if over:
            out[row["joint"]] = over
    return out


@pytest.fixture(scope="module")
def panda_abrupt():
    return _warned(lambda: simulate_arm(panda_example(dt=0.004), "abrupt"))


def test_the_abrupt_panda_example_warns_each_joint_the_ratios_say_exceeds(panda_abrupt):
    r, caught = panda_abrupt
    lim = published_limits(r.scenario.mechanism.arm)
    rows = limit_ratios(run_kinematics(r), lim)
    beyond = _beyond(rows)
    assert beyond  # the abrupt run is beyond some limit
    joints = [str(w.message).split()[0] for w in caught]
    assert joints == [j for j in lim.joints if j in beyond]  # one warning per joint, in order
    by = {row["joint"]: row for row in rows}
    for w in caught:
        text = str(w.message)
        assert "\n" not in text and w.filename == __file__  # one line, the caller's
        j = text.split()[0]
        for k in KINEMATIC:
            b = lim.bound(j, k)
            part = (f"{k} {by[j][f'peak_{k}']:.3g} ")
            assert (part in text) == (k in beyond[j])
            if k in beyond[j]:
                assert f"= {by[j][f'ratio_{k}']:.3g}x its limit {b:.4g} " in text


def test_the_lines_are_limit_warnings_text(panda_abrupt):
    r, caught = panda_abrupt
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LimitWarning)  # the user's opt-out
        lines = warn_limits(r)
    assert lines == [str(w.message) for w in caught]


def test_no_check_with_limits_none_and_none_for_an_arm_without_published_limits():
    _, caught = _warned(lambda: simulate_arm(panda_example(dt=0.004), "abrupt", limits=None))
    assert caught == []
    r, caught = _warned(lambda: simulate_arm(p3r_scenario(Scenario(dt=0.002)), "abrupt"))
    assert caught == [] and published_limits(r.scenario.mechanism.arm) is None
    assert warn_limits(r) == []


def test_given_limits_are_checked_on_any_arm_and_through_simulate():
    lim = ActuatorLimits(("A", "B", "C", "D"), velocity=[6.0, 1.0, 3.0, 2.0],
                         acceleration=[150.0, 70.0, 80.0, 10.0], source="a test")
    r, caught = _warned(lambda: simulate_arm(p3r_scenario(Scenario(dt=0.002)), "smooth",
                                             limits=lim))
    beyond = _beyond(limit_ratios(run_kinematics(r), lim))
    assert beyond and [str(w.message).split()[0] for w in caught] == list(beyond)
    # p3rlib.simulate on an ArmScenario runs simulate_arm, published limits and all
    _, via = _warned(lambda: simulate(panda_example(dt=0.004), "abrupt"))
    assert [str(w.message) for w in via] == [str(w.message) for w in _warned(
        lambda: simulate_arm(panda_example(dt=0.004), "abrupt"))[1]]


def test_bad_limits_are_refused_before_the_run():
    sc = p3r_scenario(Scenario(dt=0.01))
    with pytest.raises(ValueError, match="limits must be 'published', an ActuatorLimits"):
        simulate_arm(sc, "smooth", limits="franka")
    with pytest.raises(ValueError, match="limits must be 'published', an ActuatorLimits"):
        simulate_arm(sc, "smooth", limits=np.ones(4))
    r = simulate_arm(sc, "smooth")
    with pytest.raises(ValueError, match="the limits are for joints"):
        warn_limits(r, panda_limits())
    with pytest.raises(ValueError, match="result must be a run of simulate_arm"):
        warn_limits(sc)


def test_published_limits_of_the_catalogue():
    lim = published_limits(panda_arm())
    assert lim.joints == panda_arm().joints
    assert lim.acceleration.tolist() == panda_limits().acceleration.tolist()
    assert published_limits(p3r_arm()) is None


def test_published_limits_of_urdf_arms():
    pytest.importorskip("pinocchio")
    from p3rlib.arms.urdf import urdf_arm

    panda = urdf_arm("panda")
    lim = published_limits(panda)
    assert lim.joints == panda.joints and lim.jerk.tolist() == panda_limits().jerk.tolist()
    tiago = urdf_arm("tiago")
    lim = published_limits(tiago)
    assert lim.velocity.tolist() == tiago.velocity_limits.tolist()
    assert lim.torque.tolist() == tiago.effort_limits.tolist()
    assert all(math.isinf(x) for x in lim.jerk) and tiago.source in lim.source
