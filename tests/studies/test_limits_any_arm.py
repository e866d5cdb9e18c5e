"""p3rlib.studies.limits on any arm: transition sizing from velocity, acceleration, jerk."""

import pytest

from p3rlib.arms.actuators import ActuatorLimits, panda_limits
from p3rlib.arms.examples import p3r_scenario, panda_example
from p3rlib.arms.loop import simulate_arm
from p3rlib.p3r.scenario import Scenario
from p3rlib.studies import limits as lm
from p3rlib.studies.arm_limits import time_scaled

FRANKA = panda_limits()
#: Franka's published rate, acceleration and jerk bounds (the torques need inertias)
KINEMATIC = ActuatorLimits(FRANKA.joints, FRANKA.velocity, FRANKA.acceleration, FRANKA.jerk,
                           source=FRANKA.source)


@pytest.fixture(scope="module")
def panda():
    return panda_example(dt=0.004)


def test_the_panda_path_alone_exceeds_a_limit_so_no_transition_time_can(panda):
    alone = lm.path_violations(panda, KINEMATIC)
    assert alone  # the j4: the path itself asks too much
    words = ", ".join(f"{j} {k} {p:.4g} > {b:.4g}" for j, k, p, b in alone)
    for search in (lm.shortest_t_in, lm.shortest_t_out):
        with pytest.raises(ValueError, match="the path alone") as e:
            search(panda, KINEMATIC, lo=0.01, hi=0.3)
        assert words in str(e.value) and "no t_" in str(e.value)


def test_the_slowed_panda_gets_its_shortest_t_in_from_franka_limits(panda):
    slow = time_scaled(panda, 2.0)
    assert lm.path_violations(slow, KINEMATIC) == []
    s = lm.shortest_t_in(slow, KINEMATIC, lo=0.1, hi=0.4, tol=0.02)
    assert 0.1 < s.value < 0.4 and s.value - s.infeasible_below <= 0.02
    # checked independently: within every bound at the value found, beyond one just below
    within = simulate_arm(slow.replace(t_in=s.value), "smooth", limits=None)
    beyond = simulate_arm(slow.replace(t_in=s.infeasible_below), "smooth", limits=None)
    assert lm.violations(within, KINEMATIC) == []
    assert lm.violations(beyond, KINEMATIC) == s.binding != []
    assert set(s.peaks) == set(FRANKA.joints)
    assert s.peaks == lm.peaks(within)


def test_the_p3r_path_alone_is_checked_too():
    lim = lm.JointLimits({"D": 1.0}, {})
    alone = lm.path_violations(None, lim)
    assert [a[:2] for a in alone] == [("D", "velocity")]
    with pytest.raises(ValueError, match=r"the path alone .* no t_in can"):
        lm.shortest_t_in(None, lim, lo=0.1, hi=0.4)
    # the same path through the generic loop, the same verdict
    arm_lim = ActuatorLimits(("A", "B", "C", "D"), velocity=[float("inf")] * 3 + [1.0],
                             source="a test")
    sc = p3r_scenario(Scenario())
    assert [a[:2] for a in lm.path_violations(sc, arm_lim)] == [("D", "velocity")]


def test_limits_an_arm_search_cannot_check_are_refused(panda):
    with pytest.raises(ValueError, match="torque limits need the inverse dynamics.*ArmDynamics"):
        lm.shortest_t_in(panda, FRANKA)
    with pytest.raises(ValueError, match="unknown joint 'A'; the arm's joints are"):
        lm.shortest_t_out(panda, lm.JointLimits({"A": 1.0}, {}))
    with pytest.raises(ValueError, match="unknown joint 'q9'"):
        lm.peaks(simulate_arm(panda.replace(duration=0.02), "smooth", limits=None), ["q9"])
