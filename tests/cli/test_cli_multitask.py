"""``python -m p3rlib simulate`` with several secondary tasks at once (issue 24, item 3).

Oracles:

* the library run built here by hand from the same values
  (:func:`p3rlib.arms.multitask_scenarios.circle_multitask_scenario` with the
  :class:`~p3rlib.arms.tasks.LinkClearanceTask` and
  :class:`~p3rlib.arms.tasks.JointLimitMargin` written out, run by
  :func:`p3rlib.arms.multitask.simulate_multitask`): the CSV must hold its arrays bit
  for bit, one column per task (the times as the layout writes them, to
  :data:`~p3rlib.arms.io.TIME_DIGITS` significant digits);
* the CLI's rules for bad input: exit code 2, one line on stderr, nothing written.

The spheres are :func:`~p3rlib.arms.multitask.panda_multitask_layout`'s (placed where
the forearm passes); the runs are short (dt = 4 ms, 0.4 s).
"""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from p3rlib.arms import PANDA_READY, panda_arm, read_csv
from p3rlib.arms.io import TIME_DIGITS
from p3rlib.arms.multitask import panda_multitask_layout, simulate_multitask
from p3rlib.arms.multitask_scenarios import circle_multitask_scenario, task_capacity
from p3rlib.arms.tasks import JointLimitMargin, LinkClearanceTask
from p3rlib.cli.commands import USAGE_ERROR, main

FOREARM = ("elbow", "wrist")
DT, DURATION = 0.004, 0.4


def _spheres():
    lay = panda_multitask_layout()
    return [{"sphere": c.tolist(), "radius": lay.radius} for c in lay.centres], lay.limit


def _write(folder, data, name="arm.json"):
    f = folder / name
    f.write_text(json.dumps(data), encoding="utf-8")
    return f


def _run(capfd, *args):
    code = main(["simulate", *args])
    return code, capfd.readouterr()


def _library_run(data, duration=DURATION, dt=DT):
    """The run of an arm scenario file ``data`` (Panda, forearm links, margins), by hand."""
    arm = panda_arm()
    tasks, limits = [], {}
    for n, o in enumerate(data["obstacles"], 1):
        tasks.append(LinkClearanceTask(arm, FOREARM, o["sphere"], o["radius"], q_ref=PANDA_READY,
                                       name=f"clearance{n}"))
        limits[f"clearance{n}"] = data["limit"]
    for m in data.get("margins", ()):
        tasks.append(JointLimitMargin(arm, m["joint"], m["side"]))
        limits[tasks[-1].name] = m["limit"]
    path = data.get("path", {})
    sc = circle_multitask_scenario(arm, PANDA_READY, tasks, limits, duration=duration, dt=dt,
                                   radius=path.get("radius", 0.1),
                                   period=path.get("period", 1.0),
                                   plane=path.get("plane", "yz"), trigger=data["trigger"])
    return simulate_multitask(sc, data["method"])


def _assert_same_run(csv, r):
    """Every column of the CSV is the library run's array, bit for bit, one per task."""
    cols = read_csv(csv)
    assert list(cols)[-len(r.scenario.tasks):] == list(r.scenario.tasks)
    assert np.array_equal(cols["t"], [float(f"{t:.{TIME_DIGITS}g}") for t in r.t])
    assert list(cols["condition"]) == [str(c) for c in r.condition]
    for i, j in enumerate(r.joints):
        for kind, a in (("q", r.q), ("qd", r.qd), ("qdd", r.qdd)):
            assert np.array_equal(cols[f"{kind}_{j}"], a[:, i]), (kind, j)
    for t, v in r.task_value.items():
        assert np.array_equal(cols[t], v), t


def _tol(run) -> float:
    """The closure's level: the run's largest closure error, with room for round-off."""
    return max(100 * float(run.closure.max()), 1e-10)


def test_a_two_obstacle_file_is_the_library_multitask_run(tmp_path, capfd):
    spheres, limit = _spheres()
    data = {"robot": "panda", "path": {"duration": DURATION}, "dt": DT, "obstacles": spheres,
            "watch": [{"link": list(FOREARM)}], "limit": limit, "trigger": "anticipate",
            "method": "smooth", "out": "two.csv"}
    code, said = _run(capfd, "--scenario", str(_write(tmp_path, data)))
    out = tmp_path / "two.csv"
    assert code == 0, said.err
    n = round(DURATION / DT) + 1
    assert said.out.strip() == (f"wrote {out} ({n} samples of panda, smooth switching, "
                                f"2 secondary tasks)")
    r = _library_run(data)
    _assert_same_run(out, r)
    # two tasks over the Panda's pose are one too many: its position alone is held
    assert task_capacity(r.scenario.mechanism.arm)[0] < 2
    assert r.scenario.mechanism.main.position_only
    held = r.task_condition["clearance1"] != "monitoring"
    assert held.any()   # the first sphere's task is imposed, and kept
    assert r.task_minimum["clearance1"] >= limit - _tol(r)


def test_obstacle_options_make_the_same_run_as_the_file(tmp_path, capfd):
    spheres, limit = _spheres()
    data = {"robot": "panda", "path": {"duration": DURATION}, "dt": DT, "obstacles": spheres,
            "watch": [{"link": list(FOREARM)}], "limit": limit, "trigger": "anticipate",
            "method": "smooth"}
    opts = ["--obstacle=" + ",".join(map(repr, [*o["sphere"], o["radius"]])) for o in spheres]
    out = tmp_path / "opts.csv"
    code, said = _run(capfd, "--robot", "panda", "--duration", str(DURATION), "--dt", str(DT),
                      "--watch", ",".join(FOREARM), "--limit", repr(limit), *opts,
                      "--method", "smooth", "--out", str(out),
                      "--scenario", str(_write(tmp_path, {"robot": "panda",
                                                          "trigger": "anticipate"})))
    assert code == 0, said.err
    _assert_same_run(out, _library_run(data))


def test_more_tasks_than_the_arm_can_hold_is_one_line_and_exit_2(tmp_path, capfd):
    arm = panda_arm()
    most = task_capacity(arm)[1]
    far = [{"sphere": [2.0 + i, 0.0, 0.0], "radius": 0.1} for i in range(most + 1)]
    f = _write(tmp_path, {"robot": "panda", "path": {"duration": 0.02}, "dt": 0.01,
                          "obstacles": far, "method": "smooth", "out": "many.csv"})
    code, said = _run(capfd, "--scenario", str(f))
    assert code == USAGE_ERROR
    lines = said.err.strip().splitlines()
    assert len(lines) == 1 and said.out == ""
    assert f"can hold at most {most} secondary tasks" in lines[0]
    assert f"but {most + 1} are given" in lines[0] and str(f) in lines[0]
    assert not (tmp_path / "many.csv").exists()


@pytest.mark.parametrize(("margin", "field"), [
    ({"joint": "j1", "side": "left"}, "margins[0].side"),
    ({"joint": "j9"}, "margins[0]: joint 'j9'"),
    ({"side": "lower"}, "margins[0] must be"),
    ({"joint": "j1", "limit": "far"}, "margins[0].limit"),
    ({"joint": "j1", "reach": 1}, "margins[0]"),
])
def test_a_bad_margin_is_one_line_naming_it(tmp_path, capfd, margin, field):
    f = _write(tmp_path, {"robot": "panda", "path": {"duration": 0.02}, "dt": 0.01,
                          "margins": [margin], "method": "smooth", "out": "m.csv"})
    code, said = _run(capfd, "--scenario", str(f))
    assert code == USAGE_ERROR
    assert len(said.err.strip().splitlines()) == 1 and field in said.err
    assert not (tmp_path / "m.csv").exists()


def _documented() -> dict:
    """The several-task example file of docs/library.md's section on arm runs."""
    page = (Path(__file__).parents[2] / "docs" / "library.md").read_text(encoding="utf-8")
    section = page[page.index("### Arm runs from the command line"):]
    section = section[:section.index("\n## ")]
    assert "`margins`" in section
    files = [json.loads(b) for b in re.findall(r"```json\n(.*?)```", section, re.S)]
    several = [d for d in files if "margins" in d]
    assert len(several) == 1
    return several[0]


def test_the_documented_several_task_example_runs(tmp_path, capfd):
    example = _documented()
    f = _write(tmp_path, example)
    code, said = _run(capfd, "--scenario", str(f), "--duration", str(DURATION))
    out = tmp_path / example["out"]
    assert code == 0, said.err
    assert said.out.strip().endswith("3 secondary tasks)")
    r = _library_run(example, dt=example["dt"])
    _assert_same_run(out, r)
    tol = _tol(r)
    assert all(v >= r.scenario.limits[t] - tol for t, v in r.task_minimum.items())
    assert list(r.task_condition) == ["clearance1", "clearance2", "j1_lower"]
