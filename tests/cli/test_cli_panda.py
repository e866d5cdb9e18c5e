"""``python -m p3rlib simulate --robot panda``: the generic loop's Panda example from the CLI.

Oracles: :func:`p3rlib.arms.simulate_arm` on :func:`p3rlib.arms.panda_example` in this
process (the CSV must hold its arrays bit for bit), the P3R's own writer for the default
``--robot p3r`` (the file must be byte for byte what ``simulate`` wrote before the option
existed), and the CLI's rules for bad input (one line on stderr, exit code 2, nothing
written).
"""

import subprocess
import sys

import numpy as np
import pytest

import p3rlib
from p3rlib.arms import panda_example, read_csv, simulate_arm, write_csv
from p3rlib.cli.commands import USAGE_ERROR, main


@pytest.fixture(scope="module")
def panda_smooth():
    return simulate_arm(panda_example(), "smooth")


def test_the_panda_csv_holds_the_run(tmp_path, capsys, panda_smooth):
    out = tmp_path / "panda.csv"
    assert main(["simulate", "--robot", "panda", "--method", "smooth", "--out", str(out)]) == 0
    said = capsys.readouterr().out.strip()
    assert said == f"wrote {out} (1001 samples of the Panda, smooth switching)"
    cols = read_csv(out)
    r = panda_smooth
    assert list(cols) == ["t", "condition",
                          *[f"{k}_{j}" for j in r.joints for k in ("q", "qd", "qdd")],
                          "clearance"]
    assert np.abs(cols["t"] - r.t).max() <= 1e-12
    for i, j in enumerate(r.arm_joints):
        assert np.array_equal(cols[f"q_{j}"], r.arm_q[:, i]), j
        assert np.array_equal(cols[f"qd_{j}"], r.arm_qd[:, i]), j
    for j in r.joints:  # the virtual chains' joints and the accelerations too
        assert np.array_equal(cols[f"qdd_{j}"], r.column(j, "qdd")), j
    assert np.array_equal(cols["condition"], r.condition)
    assert np.array_equal(cols["clearance"], r.task_value)
    # what the file says is what the run did: it switches, and holds the clearance at the limit
    avoid = cols["condition"] == "avoid_collision"
    assert avoid.any()
    assert np.abs(cols["clearance"][avoid] - r.scenario.clearance_limit).max() <= 1e-9
    units_row = out.read_text(encoding="utf-8").splitlines()[1]
    assert units_row.startswith("# units: s,-,rad,rad/s,rad/s^2")


def test_the_abrupt_panda_run_differs_from_the_smooth_one(tmp_path, panda_smooth):
    out = tmp_path / "abrupt.csv"
    assert main(["simulate", "--robot", "panda", "--method", "abrupt", "--out", str(out)]) == 0
    cols = read_csv(out)
    names = [str(c) for i, c in enumerate(cols["condition"])
             if i == 0 or c != cols["condition"][i - 1]]
    assert names == ["monitoring", "avoid_collision", "monitoring"]
    assert np.abs(cols["qd_j1"] - panda_smooth.arm_qd[:, 0]).max() > 1e-3


def test_the_default_robot_writes_what_simulate_always_wrote(tmp_path):
    default, p3r, ref = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "ref.csv"
    assert main(["simulate", "--method", "abrupt", "--out", str(default)]) == 0
    assert main(["simulate", "--robot", "p3r", "--method", "abrupt", "--out", str(p3r)]) == 0
    write_csv(p3rlib.simulate(method="abrupt"), ref)
    assert default.read_bytes() == p3r.read_bytes() == ref.read_bytes()


def test_one_writer_serves_an_arm_run_and_a_p3r_run(tmp_path, panda_smooth):
    path = tmp_path / "x.csv"
    with path.open("w", newline="", encoding="utf-8") as f:
        write_csv(panda_smooth, f)
    assert np.array_equal(read_csv(path)["qd_j4"], panda_smooth.arm_qd[:, 3])
    run = p3rlib.simulate(method="abrupt")
    p3r = tmp_path / "p3r.csv"
    write_csv(run, p3r)
    cols = read_csv(p3r)
    assert "clearance" not in cols and np.array_equal(cols["qd_pr"], run.column("pr", "qd"))
    with pytest.raises(ValueError, match="result must be a Result"):
        write_csv(panda_smooth.scenario, tmp_path / "y.csv")
    assert not (tmp_path / "y.csv").exists()


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "p3rlib", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=120)


def test_a_bad_robot_is_one_line_and_exit_2(tmp_path):
    p = _cli("simulate", "--robot", "kuka", "--method", "smooth", "--out", "x.csv",
             cwd=tmp_path)
    assert p.returncode == USAGE_ERROR
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "--robot" in lines[0] and "'kuka'" in lines[0], p.stderr
    assert "panda" in lines[0] and "Traceback" not in p.stderr
    assert p.stdout == "" and not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("extra, message", [
    (["--scenario", "s.json"], "--scenario is a P3R scenario"),
    (["--engine", "kernel"], "--robot panda always runs on the generic arm loop"),
    (["--method", "smooth"], "the following arguments are required: --out"),
])
def test_panda_usage_errors_are_one_line(tmp_path, capsys, extra, message):
    args = ["simulate", "--robot", "panda", *extra]
    if "--out" not in message:
        args += ["--method", "smooth", "--out", str(tmp_path / "x.csv")]
    assert main(args) == USAGE_ERROR
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_an_unwritable_out_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    import p3rlib.arms.loop as loop

    ran = []
    monkeypatch.setattr(loop, "simulate_arm", lambda *a, **k: ran.append(1))
    folder = tmp_path / "folder"
    folder.mkdir()
    assert main(["simulate", "--robot", "panda", "--method", "smooth",
                 "--out", str(folder)]) == USAGE_ERROR
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:"), err
    assert ran == [] and list(folder.iterdir()) == []


def test_help_lists_the_robots(capsys):
    with pytest.raises(SystemExit) as e:
        main(["simulate", "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert "--robot ROBOT" in out and "p3r, panda, tiago or PATH.urdf" in " ".join(out.split())
