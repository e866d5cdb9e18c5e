"""p3rlib.studies.limits on the collection's one limits type (arms.actuators.ActuatorLimits).

A JointLimits is an ActuatorLimits; any ActuatorLimits over the P3R's joints gives the
same searches and violations as the JointLimits with the same bounds.
"""

import math

import pytest

from p3rlib.arms.actuators import ActuatorLimits, p3r_limits
from p3rlib.p3r.scenario import Scenario
from p3rlib.p3r.simulation import simulate
from p3rlib.studies import limits as lm

VEL = {"A": 6.0, "B": 2.0, "C": 3.0, "D": 2.0}
ACC = {"A": 150.0, "B": 70.0, "C": 80.0, "D": 10.0}


def test_joint_limits_are_actuator_limits():
    lim = lm.JointLimits(VEL, ACC)
    assert isinstance(lim, ActuatorLimits) and lim.joints == ("A", "B", "C", "D")
    assert lim.acceleration.tolist() == list(ACC.values())
    assert lim.jerk.tolist() == [math.inf] * 4 and lim.torque.tolist() == [math.inf] * 4
    assert lim.bound("pr", "velocity") == math.inf      # a P3R joint no dict names
    with pytest.raises(ValueError, match="at least one bound"):
        lm.JointLimits()


def test_an_actuator_limits_gives_the_joint_limits_results():
    same = ActuatorLimits(("A", "B", "C", "D"), velocity=list(VEL.values()),
                          acceleration=list(ACC.values()), source="the tests' example")
    a = lm.shortest_t_in(None, lm.JointLimits(VEL, ACC), lo=0.15, hi=0.4, tol=1e-3)
    b = lm.shortest_t_in(None, same, lo=0.15, hi=0.4, tol=1e-3)
    assert (a.value, a.infeasible_below, a.binding) == (b.value, b.infeasible_below, b.binding)
    r = simulate(Scenario(t_in=a.infeasible_below), "smooth")
    assert lm.violations(r, same) == lm.violations(r, lm.JointLimits(VEL, ACC)) != []
    assert lm.violations(r, p3r_limits()) == []          # no published limits, none exceeded


def test_limits_the_p3r_studies_cannot_check_are_refused():
    r = simulate(Scenario(dt=0.01), "smooth")
    torque = ActuatorLimits(("A", "B"), torque=[100.0, 50.0], source="made up")
    with pytest.raises(ValueError, match="torque limits need the inverse dynamics"):
        lm.violations(r, torque)
    with pytest.raises(ValueError, match="unknown joint 'j1'"):
        lm.violations(r, ActuatorLimits(("j1",), velocity=[1.0], source="made up"))
    with pytest.raises(ValueError, match="limits must be a JointLimits or an ActuatorLimits"):
        lm.violations(r, {"A": 1.0})
