"""Hostile cases, third round: concurrent writers, odd paths, unbounded reads and work,
sweep rows of another plan, non-finite numbers, broken CSVs, signals during export.

Every CLI case asserts exit code 2 and one line on stderr with nothing written or
left behind; every library case a ``ValueError`` that names the field.
"""

import fcntl
import io
import json
import math
import os
import sys
import threading
import time

import numpy as np
import pytest

from p3rlib import files
from p3rlib.cli import main
from p3rlib.files import OutputError, OutputFiles

SIM = ["simulate", "--method", "smooth", "--out"]
REP = ["reproduce", "--no-fit", "--quiet", "--out"]


def listing(root):
    """Every path below ``root`` (hidden ones too), with the content of each file."""
    out = []
    for d, dirs, names in os.walk(root):
        for n in dirs + names:
            p = os.path.join(d, n)
            body = None
            if os.path.isfile(p) and not os.path.islink(p):
                with open(p, "rb") as f:
                    body = f.read()
            out.append((os.path.relpath(p, root), body))
    return sorted(out)


def one_line(code, err, *words):
    """Exit code 2 and exactly one line on stderr, holding ``words``, no traceback and never
    the staging folder."""
    assert code == 2, err
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1 and err.endswith("\n"), err
    assert lines[0].startswith("error: "), lines[0]
    assert ".p3rlib-tmp-" not in lines[0]
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


# -- 1. concurrent writers ----------------------------------------------------------------

class _Paused:
    """Patch :func:`p3rlib.files._rename` so the writer running in thread ``name`` stops
    after its first rename, until released: the window between two renames, stretched."""

    def __init__(self, monkeypatch, name="first"):
        self.name, self.paused, self.release = name, threading.Event(), threading.Event()
        self.renames = []
        real = files._rename

        def rename(src, dst):
            real(src, dst)
            me = threading.current_thread().name
            self.renames.append((me, os.path.basename(dst)))
            if me == self.name and not self.paused.is_set():
                self.paused.set()
                assert self.release.wait(20), "the test never released the first writer"

        monkeypatch.setattr(files, "_rename", rename)


def _writer(folder, text, errors):
    def run():
        try:
            with OutputFiles([folder / "a.csv", folder / "b.csv"]) as staged:
                for name in ("a.csv", "b.csv"):
                    staged[folder / name].write_text(text, encoding="utf-8")
        except BaseException as e:  # noqa: BLE001 - reported to the test
            errors.append(e)
    return run


def _contents(folder):
    """The files of ``folder``, not the staging folders (hidden) of the writers running."""
    return {n: (folder / n).read_text(encoding="utf-8") for n in sorted(os.listdir(folder))
            if not n.startswith(".")}


def test_a_second_writer_waits_for_the_first_and_the_folder_holds_one_complete_set(
        tmp_path, monkeypatch):
    out = tmp_path / "res"
    out.mkdir()
    (out / "a.csv").write_text("old", encoding="utf-8")
    (out / "b.csv").write_text("old", encoding="utf-8")
    pause = _Paused(monkeypatch)
    errors = []
    first = threading.Thread(target=_writer(out, "first", errors), name="first")
    second = threading.Thread(target=_writer(out, "second", errors), name="second")
    first.start()
    assert pause.paused.wait(20)
    assert _contents(out) == {"a.csv": "first", "b.csv": "old"}  # between its two renames
    second.start()
    time.sleep(0.5)  # the second writer has staged its files and now waits for the lock
    assert [w for w, _ in pause.renames] == ["first"]
    assert _contents(out) == {"a.csv": "first", "b.csv": "old"}
    pause.release.set()
    first.join(20)
    second.join(20)
    assert not errors, errors
    assert [w for w, _ in pause.renames] == ["first", "first", "second", "second"]
    assert _contents(out) == {"a.csv": "second", "b.csv": "second"}  # one complete set
    assert sorted(os.listdir(out)) == ["a.csv", "b.csv"]  # no staging folder left


def test_a_second_writer_gives_up_after_the_bound_with_one_line_and_writes_nothing(
        tmp_path, monkeypatch):
    out = tmp_path / "res"
    out.mkdir()
    pause = _Paused(monkeypatch)
    monkeypatch.setattr(files, "LOCK_WAIT", 0.3)
    errors, late = [], []
    first = threading.Thread(target=_writer(out, "first", errors), name="first")
    first.start()
    assert pause.paused.wait(20)
    second = threading.Thread(target=_writer(out, "second", late), name="second")
    second.start()
    second.join(20)
    pause.release.set()
    first.join(20)
    assert not errors
    assert len(late) == 1 and isinstance(late[0], OutputError)
    message = str(late[0])
    assert "\n" not in message and "another run is moving its files into" in message
    assert str(out) in message and "0.3 s" in message
    assert _contents(out) == {"a.csv": "first", "b.csv": "first"}
    assert sorted(os.listdir(out)) == ["a.csv", "b.csv"]


def test_the_cli_reports_a_locked_folder_in_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(files, "LOCK_WAIT", 0.2)
    fd = os.open(tmp_path, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)  # another writer holds the folder
        code = main(SIM + [str(tmp_path / "x.csv")])
    finally:
        os.close(fd)
    one_line(code, capsys.readouterr().err, "another run is moving its files into")
    assert os.listdir(tmp_path) == []


def test_the_lock_leaves_no_file_and_is_free_after_a_run(tmp_path):
    for text in ("one", "two"):
        files.write_file(tmp_path / "x.csv", lambda p, t=text: p.write_text(t))
    assert os.listdir(tmp_path) == ["x.csv"] and (tmp_path / "x.csv").read_text() == "two"


# -- 2. paths checked before the work -------------------------------------------------------

@pytest.mark.parametrize("command", ["reproduce", "export"])
def test_an_empty_out_folder_is_refused_and_the_working_folder_untouched(
        command, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scenario.json").write_text("mine", encoding="utf-8")
    before = listing(tmp_path)
    args = REP + [""] if command == "reproduce" else ["export", "--only", "00_index",
                                                       "--out", ""]
    one_line(main(args), capsys.readouterr().err, "--out is empty")
    assert listing(tmp_path) == before


@pytest.mark.parametrize("args", [REP + ["{t}/new/../res"], SIM + ["{t}/new/../x.csv"],
                                  SIM + ["{t}/a/b/../../x.csv"]])
def test_dot_dot_through_a_missing_folder_is_refused_before_the_work(args, tmp_path, capsys,
                                                                      monkeypatch):
    import p3rlib.cli.reproduction as rep

    monkeypatch.setattr(rep, "_reproduce", lambda *a, **k: pytest.fail("computed"))
    code = main([a.format(t=tmp_path) for a in args])
    one_line(code, capsys.readouterr().err, "goes up (..) out of", "which does not exist")
    assert os.listdir(tmp_path) == []


def test_a_parent_that_is_a_file_deep_down_is_refused(tmp_path, capsys):
    (tmp_path / "file").write_text("keep", encoding="utf-8")
    before = listing(tmp_path)
    code = main(REP + [str(tmp_path / "file" / "a" / "res")])
    one_line(code, capsys.readouterr().err, "is a file, not a folder")
    assert listing(tmp_path) == before


def _name_max(folder):
    return os.pathconf(folder, "PC_NAME_MAX")


@pytest.mark.parametrize("stem", ["x", "日"])  # one byte and three bytes a character
def test_a_name_of_the_longest_size_is_written(stem, tmp_path, capsys):
    limit = _name_max(tmp_path)
    per = len(stem.encode())
    name = stem * ((limit - 4) // per) + ".csv"
    name = "x" * (limit - len(name.encode())) + name  # exactly the limit in bytes
    assert len(name.encode()) == limit
    assert main(SIM + [str(tmp_path / name)]) == 0, capsys.readouterr().err
    assert os.listdir(tmp_path) == [name]


@pytest.mark.parametrize("stem", ["x", "日"])
def test_a_name_one_byte_too_long_is_refused_in_bytes(stem, tmp_path, capsys):
    limit = _name_max(tmp_path)
    name = stem * (limit // len(stem.encode()) + 1) + ".csv"
    line = one_line(main(SIM + [str(tmp_path / name)]), capsys.readouterr().err,
                    "File name too long", f"at most {limit}")
    assert f"({len(name.encode())} bytes" in line
    assert os.listdir(tmp_path) == []


def test_a_long_folder_name_to_create_is_refused_before_the_work(tmp_path, capsys):
    code = main(REP + [str(tmp_path / ("d" * 300))])
    one_line(code, capsys.readouterr().err, "File name too long")
    assert os.listdir(tmp_path) == []


def test_a_long_name_with_control_characters_gets_a_staging_folder_that_fits(tmp_path):
    name = "\n" + "日" * 80 + ".csv"  # 245 bytes, a newline and CJK
    files.write_file(tmp_path / name, lambda p: p.write_text("ok"))
    assert os.listdir(tmp_path) == [name]


@pytest.mark.parametrize("where", ["file", "missing_under_file"])
def test_a_newline_in_a_path_is_quoted_on_one_line(where, tmp_path, capsys):
    bad = tmp_path / "fi\nle"
    bad.write_text("keep", encoding="utf-8")
    target = bad if where == "file" else bad / "x.csv"
    args = REP + [str(target)] if where == "file" else SIM + [str(target)]
    line = one_line(main(args), capsys.readouterr().err)
    assert "/fi'$'\\n''le" in line
    assert sorted(os.listdir(tmp_path)) == ["fi\nle"]


def test_control_characters_in_a_name_are_quoted_like_coreutils():
    assert files.quote("a\tb\x1b") == "'a'$'\\t''b'$'\\e'"
    assert files.quote("it's\n") == "'it'\\''s'$'\\n'"
    assert files.quote("plain name.csv") == "plain name.csv"


@pytest.mark.parametrize("stream", ["/dev/stdout", "/dev/stderr", "/dev/fd/1",
                                    "/proc/self/fd/2"])
def test_out_as_a_stream_is_refused_for_what_it_is(stream, capsys):
    line = one_line(main(SIM + [stream]), capsys.readouterr().err,
                    "is a stream of this process, not a file")
    assert "dangling" not in line


def test_a_name_that_is_not_utf8_on_a_strict_stdout_is_success(tmp_path, monkeypatch, capsys):
    name = os.fsdecode(b"run\xff.csv")
    raw = io.BytesIO()
    strict = io.TextIOWrapper(raw, encoding="utf-8", errors="strict")
    monkeypatch.setattr(sys, "stdout", strict)
    code = main(SIM + [str(tmp_path / name)])
    strict.flush()
    assert code == 0, capsys.readouterr().err
    assert os.listdir(tmp_path) == [name]
    printed = raw.getvalue().decode("utf-8")
    assert "run'$'\\xff''.csv" in printed and printed.count("\n") == 1


# -- 3. bounded reads and bounded work --------------------------------------------------------

def _scenario_file(tmp_path, text, name="sc.json"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize("source", ["/dev/zero", "big"])
def test_a_scenario_file_past_the_size_cap_is_refused_unread(source, tmp_path, capsys):
    from p3rlib.p3r.scenario import MAX_SCENARIO_BYTES

    if source == "big":
        source = _scenario_file(tmp_path, "{" + " " * MAX_SCENARIO_BYTES + "}")
    out = tmp_path / "x.csv"
    code = main(["simulate", "--scenario", str(source), "--method", "smooth",
                 "--out", str(out)])
    one_line(code, capsys.readouterr().err, "is larger than 1,048,576 bytes")
    assert not out.exists() and not any(n.startswith(".") for n in os.listdir(tmp_path))


@pytest.mark.parametrize("text, key", [('{"dt": 0.001, "dt": 0.002}', "'dt'"),
                                       ('{"trajectory": {"rate": 1, "rate": 2}}', "'rate'")])
def test_a_key_given_twice_is_refused(text, key, tmp_path, capsys):
    sc = _scenario_file(tmp_path, text)
    code = main(["simulate", "--scenario", str(sc), "--method", "smooth", "--out",
                 str(tmp_path / "x.csv")])
    one_line(code, capsys.readouterr().err, f"gives the key {key} twice")
    assert os.listdir(tmp_path) == ["sc.json"]


@pytest.mark.parametrize("data, field", [({"elbow": "x" * 10**6}, "elbow"),
                                         ({"dt": "1" * 10**6}, "dt"),
                                         ({"k" * 10**6: 1}, "unknown scenario key"),
                                         ({"trajectory": {"k" * 10**6: 1}},
                                          "unknown trajectory key")])
def test_a_megabyte_string_gives_a_short_message(data, field, tmp_path, capsys):
    from p3rlib.p3r.scenario import load_scenario

    with pytest.raises(ValueError, match=field) as e:
        load_scenario(data)
    assert len(str(e.value)) < 400 and "\n" not in str(e.value)
    sc = _scenario_file(tmp_path, json.dumps(data))
    code = main(["simulate", "--scenario", str(sc), "--method", "smooth", "--out",
                 str(tmp_path / "x.csv")])
    assert len(one_line(code, capsys.readouterr().err, field)) < 400
    assert os.listdir(tmp_path) == ["sc.json"]


def test_the_dt_study_step_is_named_not_the_users_dt(tmp_path, capsys, monkeypatch):
    import p3rlib.cli.reproduction as rep

    monkeypatch.setattr(rep, "simulate", lambda *a, **k: pytest.fail("a run started"))
    sc = _scenario_file(tmp_path, '{"duration": 251.0, "dt": 0.01}')
    line = one_line(main(REP + [str(tmp_path / "res"), "--scenario", str(sc)]),
                    capsys.readouterr().err, "the dt study runs the scenario at dt = 0.00025 s",
                    "shorten duration to under 250 s")
    assert "0.01" not in line and "1e+06" not in line
    assert os.listdir(tmp_path) == ["sc.json"]


def test_reproduce_counts_the_fit_in_its_work_and_names_what_to_change(tmp_path, capsys,
                                                                       monkeypatch):
    import p3rlib.cli.reproduction as rep

    monkeypatch.setattr(rep, "fit_reconstruction", lambda *a, **k: pytest.fail("fitted"))
    sc = _scenario_file(tmp_path, '{"dt": 3e-6}')
    code = main(["reproduce", "--quiet", "--out", str(tmp_path / "res"), "--scenario", str(sc)])
    one_line(code, capsys.readouterr().err, "simulation steps", "the fit, up to 181 runs",
             "at most 50,000,000", "--no-fit")
    assert os.listdir(tmp_path) == ["sc.json"]


def test_a_sweep_past_the_work_bound_is_refused_before_a_run(tmp_path, capsys):
    sc = _scenario_file(tmp_path, '{"dt": 4e-6}')
    code = main(["sweep", "--scenario", str(sc), "--n", "20", "--workers", "1", "--quiet",
                 "--out", str(tmp_path / "x.npz")])
    one_line(code, capsys.readouterr().err, "400 runs", "simulation steps", "sweep --n",
             "raise the scenario's dt")
    assert os.listdir(tmp_path) == ["sc.json"]


def test_plan_sweep_checks_the_work_of_the_grid():
    from p3rlib.p3r.scenario import Scenario
    from p3rlib.studies.sensitivity import plan_sweep

    with pytest.raises(ValueError, match="simulation steps"):
        plan_sweep(Scenario(dt=1e-5), t_in=np.linspace(0.1, 0.5, 60), speed=[0.5] * 60)


# -- 4. results that know their plan ---------------------------------------------------------

@pytest.fixture(scope="module")
def two_plans():
    """A 2 x 2 plan, its rows, and the rows of plans that differ in one thing each."""
    from p3rlib.studies.sensitivity import plan_sweep, run_chunk

    def rows(plan):
        return [run_chunk(c) for c in plan.chunks]

    plan = plan_sweep(t_in=[0.2, 0.3], speed=[1.0, 1.5], chunk=2)
    others = {"scenario": plan_sweep({"v_A": -0.11}, t_in=[0.2, 0.3], speed=[1.0, 1.5],
                                     chunk=2),
              "axes": plan_sweep(t_in=[0.2, 0.35], speed=[1.0, 1.5], chunk=2),
              "grid": plan_sweep(t_in=[0.2, 0.3, 0.4], speed=[1.0, 1.5], chunk=2)}
    return plan, rows(plan), {k: rows(p) for k, p in others.items()}


@pytest.mark.parametrize("other", ["scenario", "axes", "grid"])
def test_assemble_refuses_every_row_of_another_plan(other, two_plans):
    plan, _, others = two_plans
    with pytest.raises(ValueError, match="rows of another plan .* scenario, axes or grid"):
        plan.assemble(others[other])


def test_assemble_refuses_a_mix_of_two_plans_and_names_the_chunk(two_plans):
    plan, rows, others = two_plans
    with pytest.raises(ValueError, match="chunk 1 holds rows of another plan"):
        plan.assemble([rows[0], others["axes"][1]])


def test_assemble_names_a_run_outside_the_grid_not_an_index_error(two_plans):
    plan, rows, _ = two_plans
    forged = [[(5, 0, *rows[0][0][2:])], *rows]
    with pytest.raises(ValueError, match=r"run \(5, 0\), outside this plan's 2 x 2 grid"):
        plan.assemble(forged)
    negative = [[(0, -1, *rows[0][0][2:])], *rows]
    with pytest.raises(ValueError, match=r"run \(0, -1\), outside"):
        plan.assemble(negative)


def test_assemble_names_the_duplicate_and_counts_the_gaps(two_plans):
    plan, rows, _ = two_plans
    with pytest.raises(ValueError, match=r"run \(0, 0\) of the grid appears 2 times .*chunk 2"):
        plan.assemble(rows + rows[:1])
    with pytest.raises(ValueError, match=r"appears 0 times .*2 of the 4 runs are missing"):
        plan.assemble(rows[:1])


def test_assemble_refuses_rows_without_a_plan(two_plans):
    plan, rows, _ = two_plans
    old_style = [[r[:6] for r in chunk] for chunk in rows]  # rows of before the fingerprint
    with pytest.raises(ValueError, match="not one of run_chunk's"):
        plan.assemble(old_style)
    assert plan.assemble(rows).peaks.shape == (2, 2, 4)


# -- 5. finite in, finite out, or a ValueError naming the field -------------------------------

def _panda():
    from p3rlib.arms import panda_arm

    return panda_arm()


@pytest.mark.parametrize("call, field", [
    (lambda: _panda().tool_pose([1e300] * 7), "q"),
    (lambda: _panda().point([1e300] * 7, "elbow"), "q"),
    (lambda: _panda().screws([1e300] * 7), "q"),
    (lambda: _panda().link_pose([1e300] * 7, 4), "q"),
    (lambda: __import__("p3rlib.kinematics", fromlist=["x"]).exp_twist([0, 0, 1, 0, 0, 0],
                                                                        1e300), "theta"),
    (lambda: __import__("p3rlib.kinematics", fromlist=["x"]).screw([1, 1, 0],
                                                                    [1.7e308, -1.7e308, 0]),
     "point"),
    (lambda: __import__("p3rlib.arms.catalog", fromlist=["x"]).dh_forward_kinematics(
        [[1e308, 0, 0], [1e308, 0, 0]], [0, 0]), "row 1 of table"),
    (lambda: __import__("p3rlib.arms", fromlist=["x"]).panda_example(t_in=1e300), "t_in"),
    (lambda: __import__("p3rlib.arms", fromlist=["x"]).panda_example(t_out=float("nan")),
     "t_out"),
    (lambda: __import__("p3rlib.arms", fromlist=["x"]).panda_example(dt=-1.0), "dt"),
])
def test_huge_input_is_a_value_error_naming_the_field(call, field):
    with pytest.raises(ValueError, match=field):
        with np.errstate(all="raise"):  # no silent overflow on the way either
            call()


def test_the_dh_table_that_arm_from_modified_dh_refuses_is_refused_by_the_oracle_too():
    from p3rlib.arms import arm_from_modified_dh
    from p3rlib.arms.catalog import dh_forward_kinematics

    table = [[1e308, 0, 0], [1e308, 0, 0]]
    with pytest.raises(ValueError) as built:
        arm_from_modified_dh(table)
    with pytest.raises(ValueError) as oracle:
        dh_forward_kinematics(table, [0.0, 0.0])
    assert str(built.value) == str(oracle.value)


_HOSTILE = [0.0, -0.0, 5e-324, -1e-300, 1e-12, 0.7, -3.0, 1e15, 1e154, -1e200, 1e300,
            1.7976931348623157e308, float("inf"), -float("inf"), float("nan")]


def _public_calls(x, y):
    """Calls of the public kinematics and arms API with the numbers ``x`` and ``y`` put in
    angles, positions, lengths, pitches, DH tables."""
    from p3rlib import arms
    from p3rlib import kinematics as k

    panda, p3r = _panda(), arms.p3r_arm()
    return {
        "screw": lambda: k.screw([0, 0, 1], [x, y, 0], 0.0),
        "screw_pitch": lambda: k.screw([1, 0, 0], [0, x, 0], y),
        "revolute": lambda: k.revolute([x, 1, 0], [y, 0, 0]),
        "prismatic": lambda: k.prismatic([x, y, 1]),
        "helical": lambda: k.helical([0, 1, 0], [x, 0, 0], y),
        "planar_revolute": lambda: k.planar_revolute([x, y]),
        "planar_prismatic": lambda: k.planar_prismatic([x, 1.0]),
        "twist": lambda: k.twist([0, 0, 1, x, 0, 0], y),
        "exp_twist": lambda: k.exp_twist([0, 0, 1, 0, x, 0], y),
        "exp_twist_planar": lambda: k.exp_twist([1, x, 0], y),
        "velocity_at": lambda: k.velocity_at([0, 0, 1, 0, 0, 0], [[x, y, 0]]),
        "adjoint": lambda: k.adjoint(k.exp_twist([0, 0, 1, x, 0, 0], y)),
        "pose_inverse": lambda: k.pose_inverse(k.exp_twist([0, 0, 1, x, y, 0], 1.0)),
        "log_pose": lambda: k.log_pose(k.exp_twist([0, 0, 1, x, y, 0], 1.0)),
        "wrap_angle": lambda: k.wrap_angle(x),
        "tool_pose": lambda: panda.tool_pose([x, y, 0, -1, 0, 1, 0]),
        "point": lambda: panda.point([0, x, 0, y, 0, 1, 0], "elbow"),
        "space_jacobian": lambda: panda.space_jacobian([y, 0, x, -1, 0, 1, 0]),
        "p3r_tool_pose": lambda: p3r.tool_pose([x, y, 0.0, 0.0]),
        "p3r_arm": lambda: arms.p3r_arm((x, 2.0, y)).tool_pose([0.0] * 4),
        "dh_fk": lambda: arms.catalog.dh_forward_kinematics([[x, 0, 0], [0, y, 1.0]], [0.3, 0.1]),
        "dh_transform": lambda: arms.catalog.modified_dh_transform(x, y, 0.5, 0.5),
        "dh_arm": lambda: arms.arm_from_modified_dh([[0, 0, 0], [x, y, 0]],
                                                    length=1.0).tool_pose([0.1, 0.2]),
        "planar_arm": lambda: k.planar_arm([x, 1.0, y]).pose([0.1, 0.2, 0.3]),
        "planar_arm_jacobian": lambda: k.planar_arm_jacobian([1.0, x], [y, 0.5]),
        "ppr_chain": lambda: k.ppr_chain().pose([x, y, 0.3]),
        "rpr_chain": lambda: k.rpr_chain([x, y], 0.5).pose([0.1, 1.0, 0.2]),
        "spatial_3p3r": lambda: k.spatial_3p3r_chain().pose([x, 0, y, 0.1, 0.2, 0.3]),
        "chain_screws": lambda: k.ppr_chain().screws([x, 0.0, y]),
        "sphere_chain": lambda: arms.sphere_distance_chain([x, 0, 0], abs(y)).pose(
            [0.1, 0.2, 0.3, 0, 0, 0]),
        "p3r_start": lambda: arms.examples.p3r_start((2.0, 2.0, 1.0), (4.5, 0.9, x), y),
        "undershoot_margin": lambda: arms.switching.undershoot_margin(0.1, x, y, 0.2),
        "rigid_pose": lambda: arms.arm.rigid_pose([[1, 0, x], [0, 1, y], [0, 0, 1]], "T", 3),
    }


def test_a_huge_direction_is_still_a_unit_direction():
    from p3rlib.kinematics import prismatic, screw

    np.testing.assert_allclose(prismatic([1e300, 1e300, 0])[3:], [0.5**0.5, 0.5**0.5, 0])
    np.testing.assert_allclose(screw([0, 1.7e308, 1.7e308])[:3], [0, 0.5**0.5, 0.5**0.5])


def _finite(out):
    if isinstance(out, (list, tuple)):
        return all(_finite(o) for o in out)
    return bool(np.all(np.isfinite(np.asarray(out, dtype=float))))


_FAILURES = {}


@pytest.mark.parametrize("name", sorted(_public_calls(0.0, 0.0)))
def test_property_finite_in_finite_out_or_a_value_error(name):
    from hypothesis import given, settings
    from hypothesis import strategies as st

    values = st.sampled_from(_HOSTILE) | st.floats(allow_nan=True, allow_infinity=True)

    @settings(max_examples=60, deadline=None, derandomize=True)
    @given(values, values)
    def check(x, y):
        try:
            with np.errstate(all="ignore"):
                out = _public_calls(x, y)[name]()
        except ValueError as e:
            assert "\n" not in str(e) and len(str(e)) < 400, str(e)
            return
        if math.isfinite(x) and math.isfinite(y):
            assert _finite(out), (name, x, y, out)

    check()


# -- 6. read_csv: truncated and binary files in one line -----------------------------------

@pytest.fixture(scope="module")
def result_csv(tmp_path_factory):
    from p3rlib.p3r.io import write_csv
    from p3rlib.p3r.simulation import simulate

    p = tmp_path_factory.mktemp("csv") / "run.csv"
    write_csv(simulate(method="abrupt"), p)
    return p.read_bytes()


def _damaged(tmp_path, data):
    p = tmp_path / "bad.csv"
    p.write_bytes(data)
    return p


@pytest.mark.parametrize("damage, words", [
    (lambda b: b[: len(b) // 2], "(a truncated file?)"),
    (lambda b: b[: b.rindex(b",", 0, len(b) - 10)], "(a truncated file?)"),
    (lambda b: b[:400] + b"\xff\xd8\xff\xe0" + b[400:], "is not UTF-8 text (a binary file?)"),
    (lambda b: b[:400] + b"\0" + b[400:], "is not a number"),
    (lambda b: b.replace(b"\n0.005,", b"\n0.0x5,", 1), "is not a number"),
])
def test_read_csv_reports_a_damaged_file_in_one_line(damage, words, result_csv, tmp_path):
    from p3rlib.p3r.io import read_csv

    path = _damaged(tmp_path, damage(result_csv))
    with pytest.raises(ValueError) as e:
        read_csv(path)
    message = str(e.value)
    assert words in message and str(path) in message, message
    assert "\n" not in message and len(message) < 300
    assert "zip()" not in message


def test_read_csv_reports_a_truncated_file_in_one_line(tmp_path):
    from p3rlib.arms import panda_example, simulate_arm
    from p3rlib.arms.io import read_csv, write_csv

    p = tmp_path / "panda.csv"
    write_csv(simulate_arm(panda_example(dt=0.01), "abrupt"), p)
    data = p.read_bytes()
    bad = _damaged(tmp_path, data[: len(data) - 25])
    with pytest.raises(ValueError, match=r"line \d+ has \d+ fields?, the header \d+ "
                                         r"\(a truncated file\?\)"):
        read_csv(bad)
    with pytest.raises(ValueError, match="is not a p3rlib result CSV: byte 0 is not UTF-8"):
        read_csv(_damaged(tmp_path, b"\x89PNG\r\n\x1a\n" + data))


def test_the_stepper_counts_its_cost_in_the_work_bound(tmp_path, capsys):
    sc = _scenario_file(tmp_path, '{"duration": 10.0}')  # fine on the kernel, not here
    code = main(["reproduce", "--quiet", "--engine", "stepper", "--out", str(tmp_path / "r"),
                 "--scenario", str(sc)])
    one_line(code, capsys.readouterr().err, "simulation steps",
             "use the kernel (a stepper step counts 100 kernel steps)")
    assert os.listdir(tmp_path) == ["sc.json"]


@pytest.mark.parametrize("args", [["export", "--only", "n" * 10**6, "--out", "{t}/html"],
                                  SIM + ["{t}/" + "d" * 10**6 + "/x.csv"]])
def test_a_megabyte_argument_gives_a_short_line(args, tmp_path, capsys):
    code = main([a.format(t=tmp_path) for a in args])
    assert len(one_line(code, capsys.readouterr().err)) <= 2007
    assert os.listdir(tmp_path) == []


def test_a_nul_byte_and_a_trailing_dot_are_refused_before_the_work(tmp_path, capsys):
    with pytest.raises(OutputError, match="holds a NUL byte"):
        files.write_file(str(tmp_path / "a\0b.csv"), lambda p: pytest.fail("written"))
    (tmp_path / "x.csv").write_text("keep", encoding="utf-8")
    one_line(main(SIM + [str(tmp_path / "x.csv") + "/."]), capsys.readouterr().err,
             "names a folder")
    assert os.listdir(tmp_path) == ["x.csv"] and (tmp_path / "x.csv").read_text() == "keep"


def test_a_five_thousand_digit_argument_gives_a_short_line(capsys):
    line = one_line(main(["sweep", "--n", "1" * 5000]), capsys.readouterr().err, "--n")
    assert len(line) < 400


def test_two_reproduce_runs_into_one_folder_leave_the_set_of_one(tmp_path, monkeypatch, capsys):
    from p3rlib.cli import reproduction

    def fake(out, paths, scenario, fit, progress, dpi):  # the computation, stubbed
        me = threading.current_thread().name
        for name, p in paths.items():
            p.write_text(f"{me} {name}", encoding="utf-8")
        return {"q_A0": 2.44, "v_A": -0.1, "fitted": False, "events": {}, "paper_events": {},
                "abrupt_peak_pr_acceleration": None,
                "paper_abrupt_peak_pr_acceleration": 422.95, "formats": ["png"],
                "dpi": 200.0, "files": list(paths)}

    monkeypatch.setattr(reproduction, "_reproduce", fake)
    pause = _Paused(monkeypatch)
    codes = {}
    out = tmp_path / "res"

    def run():
        codes[threading.current_thread().name] = main(REP + [str(out)])

    first = threading.Thread(target=run, name="first")
    second = threading.Thread(target=run, name="second")
    first.start()
    assert pause.paused.wait(20)
    second.start()
    time.sleep(0.5)
    pause.release.set()
    first.join(30)
    second.join(30)
    assert codes == {"first": 0, "second": 0}
    written = _contents(out)
    assert sorted(written) == sorted(reproduction.FILES)
    owners = {text.split()[0] for text in written.values()}
    assert owners == {"second"}, written  # one run's complete set, never a mix
    assert sorted(os.listdir(out)) == sorted(reproduction.FILES)


def test_a_reader_that_has_gone_does_not_turn_success_into_failure(tmp_path):
    import subprocess

    read, write = os.pipe()
    os.close(read)  # the reader of stdout is gone before the report is printed
    try:
        p = subprocess.run([sys.executable, "-m", "p3rlib", *SIM, str(tmp_path / "x.csv")],
                           stdout=write, stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write)
    assert (p.returncode, p.stderr) == (0, "")
    assert os.listdir(tmp_path) == ["x.csv"]


def test_a_notebook_that_never_ends_is_refused_unread(tmp_path, capsys):
    pytest.importorskip("nbconvert")
    root = tmp_path / "nbs"
    root.mkdir()
    os.symlink("/dev/zero", root / "00_index.ipynb")
    code = main(["export", "--quiet", "--notebooks", str(root), "--out", str(tmp_path / "h")])
    one_line(code, capsys.readouterr().err, "00_index.ipynb is larger than 104,857,600 bytes")
    assert os.listdir(tmp_path) == ["nbs"]


def test_a_run_just_past_the_step_bound_says_how_many_steps_exactly():
    from p3rlib.p3r.scenario import Scenario

    with pytest.raises(ValueError, match=r"asks for 1,000,001 steps; at most 1,000,000") as e:
        Scenario(duration=100.0, dt=1e-4)
    assert "1e+06" not in str(e.value)


@pytest.mark.parametrize("engine", ["stepper", "generic"])
def test_a_long_arm_loop_run_is_refused_before_it_starts(engine, tmp_path, capsys,
                                                         monkeypatch):
    import p3rlib.p3r.simulation as simulation

    monkeypatch.setattr(simulation, "simulate", lambda *a, **k: pytest.fail("a run started"))
    sc = _scenario_file(tmp_path, '{"duration": 60.0, "dt": 0.0001}')
    code = main(["simulate", "--engine", engine, "--scenario", str(sc), "--method",
                 "smooth", "--out", str(tmp_path / "x.csv")])
    one_line(code, capsys.readouterr().err, "1 run: 60,000,100",
             f"use the kernel (a {engine} step counts 100")
    assert os.listdir(tmp_path) == ["sc.json"]


@pytest.mark.parametrize("rows, words", [(None, "rows must be the lists of rows"),
                                         ([None], "chunk 0 of the rows is not a list"),
                                         ([[None]], "not one of run_chunk's")])
def test_assemble_refuses_what_is_not_rows(rows, words, two_plans):
    plan, _, _ = two_plans
    with pytest.raises(ValueError, match=words):
        plan.assemble(rows)


@pytest.mark.parametrize("chunk", [None, ({},), {"a": 1}, ({}, 3)])
def test_run_chunk_refuses_what_is_not_a_chunk(chunk):
    from p3rlib.studies.sensitivity import run_chunk

    with pytest.raises(ValueError, match="chunk must be one of SweepPlan.chunks"):
        run_chunk(chunk)
