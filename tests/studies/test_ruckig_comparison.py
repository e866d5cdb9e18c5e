"""The shortest transitions within the limits against ruckig's time optimum.

ruckig gives the shortest time between two joint states under velocity, acceleration
and jerk bounds; our transitions (fixed polynomial shapes, the tool path held) stay
within the same bounds, so they can only be as long or longer. The band asserted:
``1 - MARGIN <= ours / ruckig <= ours / necessary``, the upper end from the closed-form
necessary time, computed without ruckig.
"""

import math

import numpy as np
import pytest

pytest.importorskip("ruckig", reason="ruckig (environment.txt) is not installed: the "
                                     "time-optimal bound cannot be computed")

from p3rlib.arms.dynamics import p3r_dynamics  # noqa: E402
from p3rlib.arms.examples import p3r_scenario  # noqa: E402
from p3rlib.arms.loop import simulate_arm  # noqa: E402
from p3rlib.p3r import Scenario  # noqa: E402
from p3rlib.studies import ruckig_comparison as rc  # noqa: E402
from p3rlib.studies.limits import ruckig_duration, ruckig_profile  # noqa: E402

#: Against rounding and sampling: the run is within its limits at its samples only, and
#: its boundary accelerations are finite differences.
MARGIN = 0.01


def _assert_within_band(b):
    assert np.all(b.ratio >= 1 - MARGIN), (b.joints, b.ratio)
    assert b.synchronized_ratio >= 1 - MARGIN
    # ruckig's optimum is never below the closed-form necessary time...
    assert np.all(b.ruckig >= b.necessary * (1 - 1e-9))
    assert np.all(b.ratio <= b.ours / b.necessary * (1 + 1e-9))
    # ...and all joints together take as long as the slowest alone, or longer
    assert b.synchronized >= b.ruckig.max() * (1 - 1e-9)


def test_ruckig_duration_is_the_profiles_and_synchronises_joints():
    one = ruckig_duration((0.1, 0.5, -2.0), (0.8, 0.0, 0.0), 2.0, 10.0, 200.0)
    assert one == ruckig_profile((0.1, 0.5, -2.0), (0.8, 0.0, 0.0), 2.0, 10.0, 200.0,
                                 samples=2).duration
    starts, ends = [(0.0, 0.0, 0.0), (0.0, 1.0, 0.0)], [(1.0, 0.0, 0.0), (0.2, 0.0, 0.0)]
    alone = [ruckig_duration(s, e, 2.0, 10.0, 200.0) for s, e in zip(starts, ends, strict=True)]
    both = ruckig_duration(starts, ends, [2.0, 2.0], [10.0, 10.0], [200.0, 200.0])
    assert both >= max(alone) * (1 - 1e-12)
    # an infinite jerk bound: the acceleration-limited optimum, bang-bang rest to rest
    assert ruckig_duration((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 10.0, 4.0, math.inf) == \
        pytest.approx(2 * math.sqrt(1.0 / 4.0), rel=1e-9)
    with pytest.raises(ValueError, match="must both be"):
        ruckig_duration((0.0, 0.0), (1.0, 0.0), 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="a_max must be 2 positive bounds"):
        ruckig_duration(starts, ends, 1.0, [1.0, 0.0], 1.0)


def test_necessary_time_is_a_lower_bound_of_ruckigs():
    rng = np.random.default_rng(20250125)
    s, e = rng.uniform(-1, 1, (30, 3)), rng.uniform(-1, 1, (30, 3))
    v, a, j = rng.uniform(1, 3, 30), rng.uniform(2, 20, 30), rng.uniform(10, 400, 30)
    s[:, 1] = np.clip(s[:, 1], -v, v)
    e[:, 1] = np.clip(e[:, 1], -v, v)
    nec = rc.necessary_time(s, e, v, a, j)
    opt = [ruckig_duration(s[i], e[i], v[i], a[i], j[i]) for i in range(30)]
    assert np.all(np.array(opt) >= nec * (1 - 1e-9))


@pytest.fixture(scope="module")
def p3r_t_in():
    sc = p3r_scenario(Scenario(dt=0.002))
    return rc.compare_with_ruckig(sc, p3r_dynamics(), rc.p3r_example_limits(), ("t_in",),
                                  lo=0.05, hi=0.45, tol=0.005)


@pytest.mark.slow
def test_p3r_shortest_t_in_is_no_faster_than_ruckig(p3r_t_in):
    (b,), (s,) = p3r_t_in
    assert s.possible and b.parameter == "t_in" and b.searched == s.value
    assert b.ours == pytest.approx(s.value, abs=2 * 0.002)   # the window, on the grid
    _assert_within_band(b)
    # the quintic's shape costs time: no joint's ruckig time reaches ours
    assert np.all(b.ratio > 1 + MARGIN)


def test_a_transition_of_two_samples_is_not_resolved():
    # t_out = 2 dt: the sampled jerks miss what the quartic asks, and the joints' sampled
    # end states cannot be reached that fast within the limits: some ratio falls below 1
    sc = p3r_scenario(Scenario(dt=0.002)).replace(t_out=0.004)
    (b,) = [x for x in rc.ruckig_bounds(simulate_arm(sc, "smooth"), rc.p3r_example_limits())
            if x.parameter == "t_out"]
    assert b.ratio.min() < 1 - MARGIN


def test_bad_inputs():
    r = simulate_arm(p3r_scenario(Scenario(dt=0.01)), "smooth")
    with pytest.raises(ValueError, match="limits must be an ActuatorLimits"):
        rc.ruckig_bounds(r, {"A": 1.0})
    from p3rlib.arms.actuators import panda_limits
    with pytest.raises(ValueError, match="the limits are for joints"):
        rc.ruckig_bounds(r, panda_limits())


@pytest.mark.slow
def test_panda_shortest_t_in_is_no_faster_than_ruckig():
    pytest.importorskip("pinocchio", reason="the Panda's inertias need the robots extra")
    from p3rlib.arms.actuators import panda_limits
    from p3rlib.arms.dynamics import panda_dynamics
    from p3rlib.arms.examples import panda_example
    from p3rlib.studies.arm_limits import fit_time_scale, time_scaled

    sc, dyn, lim = panda_example(dt=0.004), panda_dynamics(), panda_limits()
    # the example's path alone exceeds j4's limit: slowed first (kinematic limits only)
    fit = fit_time_scale(sc, dyn, lim, tol=0.05, kinds=rc.KINEMATIC_KINDS)
    slow = time_scaled(sc, 1.02 * fit.factor)
    (b,), (s,) = rc.compare_with_ruckig(slow, dyn, lim, ("t_in",), lo=0.02, hi=0.5,
                                        tol=0.005)
    assert s.possible and s.binding
    _assert_within_band(b)
    assert np.all(b.ratio > 1 + MARGIN)
