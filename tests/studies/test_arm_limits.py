"""Runs against actuator limits: the warnings of simulate, time scaling, transition sizing."""

import pytest

pytest.importorskip("pinocchio")

import warnings  # noqa: E402

from p3rlib.arms.actuators import LIMIT_KINDS, LimitWarning, panda_limits  # noqa: E402
from p3rlib.arms.dynamics import (  # noqa: E402
    limit_ratios,
    limit_warnings,
    panda_dynamics,
    run_dynamics,
    run_kinematics,
)
from p3rlib.arms.examples import panda_example  # noqa: E402
from p3rlib.arms.loop import simulate_arm  # noqa: E402
from p3rlib.cli import main  # noqa: E402


def test_warnings_name_each_joint_beyond_a_limit():
    r = simulate_arm(panda_example(dt=0.004), "smooth")
    lines = limit_warnings(run_dynamics(r, panda_dynamics()), panda_limits())
    joints = [line.split()[0] for line in lines]
    assert len(joints) == len(set(joints))           # one line per joint
    # j1's acceleration peaks about 3.3x its 15 rad/s^2 limit (issue 25)
    j1 = lines[joints.index("j1")]
    assert "acceleration" in j1 and "its limit 15 rad/s^2" in j1
    assert "j2" not in joints and "j6" not in joints  # well within every limit


def _beyond(rows):
    """The joints whose ratio to some limit exceeds 1, from limit_ratios, in order."""
    return [row["joint"] for row in rows
            if any(row[f"ratio_{k}"] > 1.0 for k in LIMIT_KINDS)]


def test_simulate_warns_on_stderr_one_line_per_joint(tmp_path, capsys):
    out = tmp_path / "panda.csv"
    assert main(["simulate", "--robot", "panda", "--method", "abrupt", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err and "LimitWarning" not in captured.err
    warned = [x for x in captured.err.splitlines() if x.startswith("warning: ")]
    assert len(warned) == len(captured.err.splitlines())  # nothing else on stderr
    # the same run, its torques included: the joints its ratios put beyond a limit
    r = simulate_arm(panda_example(), "abrupt", limits=None)
    rows = limit_ratios(run_dynamics(r, panda_dynamics()), panda_limits())
    assert [x.split()[1] for x in warned] == _beyond(rows) != []
    assert any(x.startswith("warning: j1 exceeds") and "torque rate" in x for x in warned)
    assert out.exists() and captured.out.startswith("wrote ")


# -- time scaling and transition sizing (p3rlib.studies.arm_limits) -------------------

from p3rlib.studies.arm_limits import (  # noqa: E402
    fit_time_scale,
    path_demand,
    shortest_transition,
    time_scaled,
    worst_ratio,
)


@pytest.fixture(scope="module")
def panda_case():
    return panda_example(dt=0.004), panda_dynamics(), panda_limits()


@pytest.fixture(scope="module")
def panda_fit(panda_case):
    return fit_time_scale(*panda_case, tol=0.02)


def test_the_path_alone_exceeds_j4_so_no_transition_time_can(panda_case):
    ratio, joint, kind = worst_ratio(path_demand(*panda_case))
    assert (joint, kind) == ("j4", "acceleration") and ratio > 1.0   # 1.014 at 4 ms
    s = shortest_transition(*panda_case, "t_in")
    assert not s.possible and "no transition time can" in s.reason and "j4" in s.reason


def test_time_scaled_panda_example_respects_every_published_limit(panda_case, panda_fit):
    sc, dyn, lim = panda_case
    assert panda_fit.unscaled[0] > 3.0 and panda_fit.unscaled[1:] == ("j1", "acceleration")
    assert 1.5 < panda_fit.factor < 2.5 and panda_fit.worst[0] <= 1.0
    # checked independently, 5 % slower still: every ratio of every joint below 1
    slow = time_scaled(sc, 1.05 * panda_fit.factor)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = simulate_arm(slow, "smooth")  # its published limits checked after the run
    rows = limit_ratios(run_dynamics(r, dyn), lim)
    warned = [str(w.message).split()[0] for w in caught if issubclass(w.category, LimitWarning)]
    assert warned == _beyond(rows) == _beyond(limit_ratios(run_kinematics(r), lim)) == []
    assert max(row[f"ratio_{k}"] for row in rows for k in
               ("velocity", "acceleration", "jerk", "torque", "torque_rate")) < 0.95
    # the same experiment, slower: the same conditions in the same order
    fast = simulate_arm(sc, "smooth")
    assert [c for _, c in r.events()] == [c for _, c in fast.events()]
    assert limit_warnings(run_dynamics(r, dyn), lim) == []


def test_shortest_t_in_once_the_path_is_slow_enough(panda_case, panda_fit):
    sc, dyn, lim = panda_case
    slow = time_scaled(sc, 1.05 * panda_fit.factor)
    s = shortest_transition(slow, dyn, lim, "t_in", lo=0.05, hi=0.4, tol=0.02)
    assert s.possible and 0.05 < s.value < 0.4
    assert s.binding and s.binding[0][1] == "acceleration"
    with pytest.raises(ValueError, match="parameter must be"):
        shortest_transition(slow, dyn, lim, "t_mid")
