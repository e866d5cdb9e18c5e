"""``python -m p3rlib simulate --robot PATH.urdf | tiago | panda`` with the arm options.

Oracles: :func:`p3rlib.arms.simulate_arm` on :func:`p3rlib.arms.circle_scenario` built in
this process from the same arm (the CSV must hold its arrays bit for bit), and the
CLI's rules for bad input (one line on stderr, exit code 2, nothing written).
"""

import sys

import numpy as np
import pytest

from p3rlib.arms import PANDA_READY, arm_from_urdf, panda_arm, read_csv, simulate_arm
from p3rlib.arms.scenarios import READY, circle_scenario
from p3rlib.arms.urdf import urdf_arm, urdf_path
from p3rlib.cli.commands import USAGE_ERROR, main

PANDA = str(urdf_path("panda"))
START = ",".join(repr(x) for x in PANDA_READY)


def _run(tmp_path, capfd, *args):
    out = tmp_path / "run.csv"
    code = main(["simulate", *args, "--out", str(out)])
    return code, out, capfd.readouterr()


def test_a_urdf_panda_run_writes_its_csv(tmp_path, capfd):
    code, out, said = _run(tmp_path, capfd, "--robot", PANDA, "--base-link", "panda_link0",
                           "--tool-link", "panda_link8", "--start", START, "--duration", "0.2",
                           "--dt", "0.01", "--obstacle", "0.45,0.25,0.45,0.1",
                           "--watch", "panda_link4", "--method", "smooth")
    assert code == 0, said.err
    assert said.out.strip() == f"wrote {out} (21 samples of panda, smooth switching)"
    arm = arm_from_urdf(PANDA, "panda_link0", "panda_link8")
    r = simulate_arm(circle_scenario(arm, PANDA_READY, duration=0.2, dt=0.01,
                                     obstacles=[((0.45, 0.25, 0.45), 0.1)],
                                     point="panda_link4"), "smooth")
    cols = read_csv(out)
    assert list(cols)[:5] == ["t", "condition", "q_panda_joint1", "qd_panda_joint1",
                              "qdd_panda_joint1"]
    assert list(cols)[-1] == "clearance"
    for i, j in enumerate(r.arm_joints):
        assert np.array_equal(cols[f"q_{j}"], r.arm_q[:, i]), j
        assert np.array_equal(cols[f"qd_{j}"], r.arm_qd[:, i]), j
    assert np.array_equal(cols["clearance"], r.task_value)
    assert r.tool_error.max() < 1e-9


def test_the_tiago_preset_runs_its_prismatic_torso(tmp_path, capfd):
    code, out, said = _run(tmp_path, capfd, "--robot", "tiago", "--duration", "0.1",
                           "--dt", "0.01", "--method", "abrupt")
    assert code == 0, said.err
    assert said.out.strip() == f"wrote {out} (11 samples of tiago, abrupt switching)"
    units = out.read_text(encoding="utf-8").splitlines()[1].split(",")
    assert units[1:5] == ["-", "m", "m/s", "m/s^2"]  # condition, q_/qd_/qdd_torso_lift_joint
    q0, plane = READY["tiago"]
    r = simulate_arm(circle_scenario(urdf_arm("tiago"), q0, plane=plane, duration=0.1, dt=0.01),
                     "abrupt")
    assert np.array_equal(read_csv(out)["q_torso_lift_joint"], r.arm_q[:, 0])


def test_panda_with_an_arm_option_is_the_dh_panda_on_a_circle(tmp_path, capfd):
    code, out, said = _run(tmp_path, capfd, "--robot", "panda", "--radius", "0.05",
                           "--duration", "0.1", "--dt", "0.01", "--method", "smooth")
    assert code == 0, said.err
    r = simulate_arm(circle_scenario(panda_arm(), PANDA_READY, radius=0.05, duration=0.1,
                                     dt=0.01), "smooth")
    assert np.array_equal(read_csv(out)["q_j1"], r.arm_q[:, 0])


def test_help_names_the_presets_and_the_arm_options(capsys):
    with pytest.raises(SystemExit) as e:
        main(["simulate", "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    for option in ("--base-link", "--tool-link", "--start", "--centre", "--radius", "--plane",
                   "--period", "--duration", "--dt", "--obstacle", "--watch", "--limit"):
        assert option in out, option
    assert "tiago" in out and "PATH.urdf" in out


BAD = [
    (["--robot", PANDA], "is a URDF file: give --base-link and --tool-link"),
    (["--robot", PANDA, "--base-link", "panda_link0"], "give --tool-link"),
    (["--robot", PANDA, "--base-link", "panda_link0", "--tool-link", "nope"],
     "unknown tool_link 'nope'"),
    (["--robot", PANDA, "--base-link", "panda_hand", "--tool-link", "panda_link0"],
     "does not connect base_link 'panda_hand' to tool_link 'panda_link0'"),
    (["--robot", "tiago", "--base-link", "base_link"], "--base-link is for --robot PATH.urdf"),
    (["--robot", "kuka"], "'kuka' is neither a robot of p3r, panda, tiago nor a URDF file"),
    (["--robot", "tiago", "--obstacle", "1,2"], "--obstacle: must be a sphere x,y,z,radius"),
    (["--robot", "tiago", *[x for i in range(6) for x in ("--obstacle", f"{i},2,3,0.1")]],
     "arm 'tiago' can hold at most 5 secondary tasks at once"),   # its 8 joints less 3
    (["--robot", "tiago", "--radius", "-1"], "--radius: must be a positive radius in m"),
    (["--robot", "tiago", "--dt", "nan"], "--dt: must be a positive time step in s"),
    (["--robot", "tiago", "--plane", "xz"], "--plane: invalid choice: 'xz'"),
    (["--robot", "tiago", "--centre", "1,2"], "--centre: must be three numbers"),
    (["--robot", "tiago", "--start", "0.1,0.2"], "must have shape (8,)"),
    (["--robot", "panda", "--obstacle", "0.4,0.3,0.5,0.1", "--watch", "knee"],
     "'knee' is not a named point of arm 'panda'"),
    (["--robot", "panda", "--scenario", "s.json", "--dt", "0.01", "--radius", "0.1"],
     "scenario file not found: s.json"),
    (["--dt", "0.01"], "--dt is for an arm (--robot panda, tiago or PATH.urdf)"),
    (["--robot", "tiago", "--engine", "kernel"], "--engine kernel is the P3R's float kernel"),
]


@pytest.mark.parametrize("extra, message", BAD, ids=[m[:40] for _, m in BAD])
def test_bad_arm_options_are_one_line_and_exit_2(tmp_path, capfd, extra, message):
    code, out, said = _run(tmp_path, capfd, *extra, "--method", "smooth")
    assert code == USAGE_ERROR
    lines = said.err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], said.err
    assert said.out == "" and list(tmp_path.iterdir()) == []


def test_a_malformed_urdf_is_one_line(tmp_path, capfd):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link")
    out = tmp_path / "x.csv"
    assert main(["simulate", "--robot", str(bad), "--base-link", "a", "--tool-link", "b",
                 "--method", "smooth", "--out", str(out)]) == USAGE_ERROR
    lines = capfd.readouterr().err.strip().splitlines()  # the C++ parser's lines caught too
    assert len(lines) == 1 and lines[0].startswith("error: cannot read URDF file"), lines
    assert not out.exists()


def test_without_pinocchio_a_urdf_run_is_one_line(tmp_path, capfd, monkeypatch):
    monkeypatch.setitem(sys.modules, "pinocchio", None)
    code, out, said = _run(tmp_path, capfd, "--robot", "tiago", "--method", "smooth")
    assert code == USAGE_ERROR
    lines = said.err.strip().splitlines()
    assert len(lines) == 1 and 'pip install "p3rlib[robots]"' in lines[0], said.err
    assert not out.exists()
