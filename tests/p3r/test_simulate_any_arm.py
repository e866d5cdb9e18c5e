"""One ``simulate`` for any run: the P3R's scenario, an arm's, several tasks at once."""

import warnings

import numpy as np
import pytest

import p3rlib
from p3rlib.arms import panda_example, simulate_arm
from p3rlib.arms.actuators import LimitWarning
from p3rlib.arms.multitask import panda_multitask_example, simulate_multitask
from p3rlib.arms.robust import Robustness


def test_several_tasks_run_through_the_one_simulate():
    sc = panda_multitask_example(dt=0.004).replace(duration=0.3)
    a, b = p3rlib.simulate(sc, "smooth"), simulate_multitask(sc, "smooth")
    assert type(a) is type(b)
    for name in ("q", "qd", "qdd", "monitor_rate", "closure"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.transitions == b.transitions


def test_an_arm_run_takes_its_options_through_the_one_simulate():
    sc = panda_example(dt=0.004)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        r = p3rlib.simulate(sc, "abrupt", limits=None)
    assert not [w for w in seen if issubclass(w.category, LimitWarning)]
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        s = simulate_arm(sc, "abrupt")
    assert [w for w in seen if issubclass(w.category, LimitWarning)]  # the default checks
    assert np.array_equal(r.q, s.q)
    rr = p3rlib.simulate(sc, "smooth", robust=Robustness(), limits=None)
    assert rr.robust is not None


@pytest.mark.parametrize("kwargs, message", [
    ({"robust": Robustness()}, "limits and robust are options of an arm's run"),
    ({"limits": "tight"}, "limits and robust are options of an arm's run"),
])
def test_the_p3r_scenario_refuses_the_options_of_an_arm(kwargs, message):
    with pytest.raises(ValueError, match=message):
        p3rlib.simulate(p3rlib.Scenario(duration=0.05), "smooth", **kwargs)


def test_a_multitask_run_refuses_another_engine_and_the_arm_options():
    sc = panda_multitask_example(dt=0.004).replace(duration=0.05)
    with pytest.raises(ValueError, match="MultiTaskScenario runs on the generic arm backend"):
        p3rlib.simulate(sc, "smooth", engine="kernel")
    with pytest.raises(ValueError, match="not of a MultiTaskScenario"):
        p3rlib.simulate(sc, "smooth", limits=None)
