"""``python -m p3rlib simulate --scenario ARM.json``: arm scenario files, ``--watch A,B``.

Oracles:

* the library run built here by hand from the same values
  (:func:`p3rlib.arms.scenarios.circle_scenario` with a
  :class:`~p3rlib.arms.tasks.LinkClearanceTask` or
  :class:`~p3rlib.arms.tasks.CapsuleClearanceTask` written out, not through
  :mod:`p3rlib.arms.scenario_files`): the CSV must hold its arrays bit for bit;
* Pinocchio's own geometry model of the Panda URDF (``buildGeomFromUrdf``,
  ``updateGeometryPlacements``): the largest distance of ``panda_link4``'s collision
  mesh from the forearm's segment is the radius ``"radius": "urdf"`` runs with;
* the CLI's rules for bad input: exit code 2, exactly one line on stderr that names
  the field, nothing written; the library's: a ``ValueError`` naming the same field.
"""

import json

import numpy as np
import pytest

from p3rlib.arms import PANDA_READY, panda_arm, read_csv, simulate_arm
from p3rlib.arms.scenario_files import ARM_SCENARIO_KEYS, load_arm_scenario
from p3rlib.arms.scenarios import READY, circle_scenario
from p3rlib.arms.tasks import CapsuleClearanceTask, ClearanceTask, LinkClearanceTask
from p3rlib.cli.commands import USAGE_ERROR, main

FOREARM = ("elbow", "wrist")
#: A sphere beside the middle of the Panda's forearm at the ready pose (m).
SPHERE = ([0.03, 0.3, 0.65], 0.05)
#: The short run of every test here: 6 samples.
SHORT = {"path": {"duration": 0.05}, "dt": 0.01}


def _write(folder, data, name="arm.json"):
    f = folder / name
    f.write_text(json.dumps(data), encoding="utf-8")
    return f


def _run(capfd, *args):
    code = main(["simulate", *args])
    return code, capfd.readouterr()


def _assert_same_run(csv, r):
    """Every column of the CSV is the library run's array, bit for bit."""
    cols = read_csv(csv)
    assert len(cols["t"]) == len(r.t)
    assert np.array_equal(cols["t"], r.t)
    assert list(cols["condition"]) == [str(c) for c in r.condition]
    for j in r.arm_joints:
        for kind in ("q", "qd", "qdd"):
            assert np.array_equal(cols[f"{kind}_{j}"], r.column(j, kind)), (kind, j)
    assert np.array_equal(cols[list(cols)[-1]], r.task_value)


def _panda_urdf():
    pytest.importorskip("pinocchio")
    from p3rlib.arms.urdf import urdf_path

    return urdf_path("panda")


# -- runs -------------------------------------------------------------------------------
def test_a_dh_panda_file_with_a_forearm_capsule_is_the_library_run(tmp_path, capfd):
    f = _write(tmp_path, {"robot": "panda", **SHORT, "method": "smooth",
                          "obstacles": [{"sphere": SPHERE[0], "radius": SPHERE[1]}],
                          "watch": [{"link": list(FOREARM), "radius": 0.06}],
                          "out": "run.csv"})
    code, said = _run(capfd, "--scenario", str(f))
    out = tmp_path / "run.csv"  # "out" is relative to the file's folder
    assert code == 0, said.err
    assert said.out.strip() == f"wrote {out} (6 samples of panda, smooth switching)"
    sc = circle_scenario(panda_arm(), PANDA_READY, duration=0.05, dt=0.01,
                         secondary=lambda arm, q: LinkClearanceTask(
                             arm, FOREARM, *SPHERE, link_radius=0.06, q_ref=q))
    _assert_same_run(out, simulate_arm(sc, "smooth"))


def test_options_replace_the_files_values(tmp_path, capfd):
    f = _write(tmp_path, {"robot": "panda", **SHORT, "method": "smooth", "out": "a.csv",
                          "path": {"duration": 0.05, "radius": 0.08}})
    out = tmp_path / "b.csv"
    code, said = _run(capfd, "--scenario", str(f), "--dt", "0.005", "--method", "abrupt",
                      "--plane", "xy", "--out", str(out))
    assert code == 0, said.err
    assert said.out.strip() == f"wrote {out} (11 samples of panda, abrupt switching)"
    assert not (tmp_path / "a.csv").exists()
    # the file's radius kept, its path merged key by key with --plane
    sc = circle_scenario(panda_arm(), PANDA_READY, radius=0.08, plane="xy", duration=0.05,
                         dt=0.005)
    _assert_same_run(out, simulate_arm(sc, "abrupt"))


def test_watch_a_link_on_the_command_line_with_a_capsule_obstacle(tmp_path, capfd):
    out = tmp_path / "c.csv"
    ends = ([0.3, 0.35, 0.2], [0.3, 0.35, 0.9])  # a pillar beside the forearm
    code, said = _run(capfd, "--robot", "panda", "--duration", "0.05", "--dt", "0.01",
                      "--capsule", ",".join(map(str, [*ends[0], *ends[1], 0.05])),
                      "--watch", "elbow,wrist", "--link-radius", "0.04",
                      "--method", "smooth", "--out", str(out))
    assert code == 0, said.err
    sc = circle_scenario(panda_arm(), PANDA_READY, duration=0.05, dt=0.01,
                         secondary=lambda arm, q: CapsuleClearanceTask(
                             arm, FOREARM, ends[0], 0.05, axis_end=ends[1],
                             link_radius=0.04, q_ref=q))
    _assert_same_run(out, simulate_arm(sc, "smooth"))


def test_link_radius_resizes_the_files_watched_link(tmp_path, capfd):
    f = _write(tmp_path, {"robot": "panda", **SHORT,
                          "obstacles": [{"sphere": SPHERE[0], "radius": SPHERE[1]}],
                          "watch": [{"link": list(FOREARM), "radius": 0.01}]})
    out = tmp_path / "d.csv"
    code, said = _run(capfd, "--scenario", str(f), "--link-radius", "0.07",
                      "--method", "smooth", "--out", str(out))
    assert code == 0, said.err
    sc = circle_scenario(panda_arm(), PANDA_READY, duration=0.05, dt=0.01,
                         secondary=lambda arm, q: LinkClearanceTask(
                             arm, FOREARM, *SPHERE, link_radius=0.07, q_ref=q))
    _assert_same_run(out, simulate_arm(sc, "smooth"))


def test_a_point_watched_from_a_file_is_the_point_clearance(tmp_path, capfd):
    f = _write(tmp_path, {"robot": "panda", **SHORT, "watch": ["elbow"],
                          "obstacles": [{"sphere": [0.4, 0.3, 0.5], "radius": 0.1}]})
    out = tmp_path / "e.csv"
    code, said = _run(capfd, "--scenario", str(f), "--method", "smooth", "--out", str(out))
    assert code == 0, said.err
    sc = circle_scenario(panda_arm(), PANDA_READY, duration=0.05, dt=0.01,
                         obstacles=[((0.4, 0.3, 0.5), 0.1)], point="elbow")
    assert isinstance(sc.mechanism.tasks[sc.task], ClearanceTask)
    _assert_same_run(out, simulate_arm(sc, "smooth"))


#: The Panda's forearm in its URDF: the origins of ``panda_link4`` (the elbow) and
#: ``panda_link6`` (the wrist), both on the body after ``panda_joint4``.
URDF_FOREARM = ("panda_link4", "panda_link6")


def _pin_forearm_radius(path, arm):
    """The largest distance of ``panda_link4``'s collision mesh from the forearm's segment,
    everything placed by Pinocchio's own geometry model at the neutral configuration."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(path))
    share = path.parents[4]  # package://example-robot-data/... under share/
    geom = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.COLLISION,
                                 package_dirs=[str(share)])
    data, gdata = model.createData(), geom.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    pin.updateGeometryPlacements(model, data, geom, gdata)
    joint = model.getJointId("panda_joint4")
    a, b = (np.asarray(arm.points[p].home) for p in URDF_FOREARM)
    reach = []
    for k, o in enumerate(geom.geometryObjects):
        if o.parentJoint != joint:
            continue
        M = gdata.oMg[k]
        v = np.asarray(o.geometry.vertices(), dtype=float).reshape(-1, 3) * np.asarray(
            o.meshScale, dtype=float)
        p = v @ M.rotation.T + M.translation
        t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        reach.append(np.linalg.norm(p - (a + t[:, None] * (b - a)), axis=1).max())
    assert reach, "panda_link4 has collision geometry"
    return float(max(reach))


def test_a_urdf_file_with_the_urdf_collision_radius(tmp_path, capfd):
    from p3rlib.arms.urdf import arm_from_urdf, collision_radius

    path = _panda_urdf()
    (tmp_path / "panda.urdf").symlink_to(path)  # "robot" relative to the file's folder
    f = _write(tmp_path, {"robot": "panda.urdf", "base_link": "panda_link0",
                          "tool_link": "panda_link8", "start": list(PANDA_READY), **SHORT,
                          "obstacles": [{"sphere": SPHERE[0], "radius": SPHERE[1]}],
                          "watch": [{"link": list(URDF_FOREARM), "radius": "urdf"}],
                          "method": "smooth"})
    out = tmp_path / "u.csv"
    code, said = _run(capfd, "--scenario", str(f), "--out", str(out))
    assert code == 0, said.err
    arm = arm_from_urdf(path, "panda_link0", "panda_link8")
    radius = collision_radius(arm, URDF_FOREARM)
    assert abs(radius - _pin_forearm_radius(path, arm)) < 1e-12
    sc = circle_scenario(arm, PANDA_READY, duration=0.05, dt=0.01,
                         secondary=lambda arm, q: LinkClearanceTask(
                             arm, URDF_FOREARM, *SPHERE, link_radius=radius, q_ref=q))
    _assert_same_run(out, simulate_arm(sc, "smooth"))


def test_a_tiago_file_runs_its_preset(tmp_path, capfd):
    pytest.importorskip("pinocchio")
    from p3rlib.arms.urdf import urdf_arm

    f = _write(tmp_path, {"robot": "tiago", **SHORT, "method": "abrupt"})
    out = tmp_path / "t.csv"
    code, said = _run(capfd, "--scenario", str(f), "--out", str(out))
    assert code == 0, said.err
    q0, plane = READY["tiago"]
    sc = circle_scenario(urdf_arm("tiago"), q0, plane=plane, duration=0.05, dt=0.01)
    _assert_same_run(out, simulate_arm(sc, "abrupt"))


# -- bad fields: one line, exit 2; the library's ValueError names the same field ------------
GOOD = {"robot": "panda", **SHORT, "method": "smooth",
        "obstacles": [{"sphere": SPHERE[0], "radius": SPHERE[1]}]}

BAD = [  # (changes to GOOD, what the one line must say)
    ({"dt": "fast"}, "dt must be a positive time step in s, got 'fast'"),
    ({"dt": -0.01}, "dt must be a positive time step in s, got -0.01"),
    ({"dt": True}, "dt must be a positive time step in s, got True"),
    ({"speed": 2.0}, "unknown arm scenario key(s) ['speed']"),
    ({"path": {"duration": 0.05, "speed": 1}}, "unknown path key(s) ['speed']"),
    ({"path": {"radius": 0}}, "path.radius must be a positive length in m, got 0"),
    ({"path": {"plane": "xz"}}, "path.plane must be one of xy, yz, zx, got 'xz'"),
    ({"path": {"centre": [0, 0]}}, "path.centre must be a list of 3 numbers, got [0, 0]"),
    ({"robot": "missing.urdf"}, "robot must be one of panda, tiago or an existing URDF file"),
    ({"robot": 7}, "robot must be a non-empty string, got 7"),
    ({"base_link": "panda_link0"}, "base_link is for a URDF robot; robot 'panda' is a preset"),
    ({"start": [0.1, 0.2]}, "start: q of arm 'panda' must have shape (7,)"),
    ({"method": "gentle"}, "method must be one of abrupt, smooth, got 'gentle'"),
    ({"limit": "near"}, "limit must be a finite number, got 'near'"),
    ({"t_in": 0.001}, "t_in (0.001 s) must be at least dt (0.01 s)"),
    ({"obstacles": {"sphere": [0, 0, 1]}}, "obstacles must be a list"),
    ({"obstacles": [{"sphere": [0, 0], "radius": 0.1}]},
     "obstacles[0].sphere must be a list of 3 numbers, got [0, 0]"),
    ({"obstacles": [{"sphere": [0, 0, 1]}]}, "obstacles[0] has no radius"),
    ({"obstacles": [{"sphere": [0, 0, 1], "radius": -1}]},
     "obstacles[0].radius must be a length in m, >= 0, got -1"),
    ({"obstacles": [{"cube": [0, 0, 1], "radius": 0.1}]}, "obstacles[0] must be"),
    ({"obstacles": [{"capsule": [[0, 0, 1], [0, 0, 1]], "radius": 0.1}]},
     "obstacles[0].capsule's two ends are the same point"),
    ({"obstacles": [{"sphere": [0, 0, 1], "radius": 0.1, "colour": "red"}]},
     "unknown obstacles[0] key(s) ['colour']"),
    ({"watch": [{"link": ["elbow"], "radius": 0.1}]},
     "watch[0].link must be two point names [a, b]"),
    ({"watch": [{"link": list(FOREARM), "radius": "URDF"}]},
     "watch[0].radius must be a length in m, >= 0, or \"urdf\", got 'URDF'"),
    ({"dt": None}, "dt is null: give a value, or leave the key out for the default"),
    ({"watch": ["knee"]}, "watch[0]: 'knee' is not a named point of arm 'panda'"),
    ({"watch": [{"link": ["elbow", "knee"]}]},
     "watch[0].link[1]: 'knee' is not a named point of arm 'panda'"),
    ({"watch": [{"link": list(FOREARM), "radius": "urdf"}]},
     "watch[0] and obstacles[0]: \"radius\": \"urdf\" takes the link's radius from a URDF"),
    ({"obstacles": [{"sphere": [0, 0.5, 1], "radius": 0.1},
                    {"sphere": [0, -0.5, 1], "radius": 0.1}],
      "watch": ["elbow", "wrist"], "margins": [{"joint": "j1"}]},   # five tasks
     "arm 'panda' can hold at most 4 secondary tasks at once"),
    ({"margins": [{"joint": "j1"}, {"joint": "j1", "side": "lower"}]},
     "margins[1]: the margin 'j1_lower' is given twice"),
]


@pytest.mark.parametrize("change, message", BAD, ids=[m[:40] for _, m in BAD])
def test_a_bad_field_is_one_line_naming_it_and_exit_2(tmp_path, capfd, change, message):
    f = _write(tmp_path, {**GOOD, **change})
    out = tmp_path / "x.csv"
    code, said = _run(capfd, "--scenario", str(f), "--out", str(out))
    assert code == USAGE_ERROR
    lines = said.err.strip().splitlines()
    assert len(lines) == 1, said.err
    assert lines[0].startswith(f"error: arm scenario file {f}: "), lines[0]
    assert message in lines[0], lines[0]
    assert said.out == "" and not out.exists()


@pytest.mark.parametrize("change, message", BAD, ids=[m[:40] for _, m in BAD])
def test_the_library_raises_a_value_error_naming_the_field(tmp_path, change, message):
    f = _write(tmp_path, {**GOOD, **change})
    with pytest.raises(ValueError) as e:
        load_arm_scenario(f).scenario()
    assert str(e.value).startswith(f"arm scenario file {f}: ")
    assert message in str(e.value) and "\n" not in str(e.value)


def test_a_urdf_files_unknown_link_and_missing_links(tmp_path, capfd):
    path = _panda_urdf()
    for change, message in [
        ({"tool_link": "nope"}, "unknown tool_link 'nope'"),
        ({"tool_link": None}, "robot " + str(path) + " is a URDF file: give tool_link"),
    ]:
        data = {"robot": str(path), "base_link": "panda_link0", "tool_link": "panda_link8",
                **SHORT, "method": "smooth", **change}
        f = _write(tmp_path, {k: v for k, v in data.items() if v is not None})
        code, said = _run(capfd, "--scenario", str(f), "--out", str(tmp_path / "x.csv"))
        lines = said.err.strip().splitlines()
        assert code == USAGE_ERROR and len(lines) == 1, said.err
        assert lines[0].startswith(f"error: arm scenario file {f}: ") and message in lines[0]
        assert not (tmp_path / "x.csv").exists()


MALFORMED = [
    ('{"robot": "panda",', "is not valid JSON"),
    ('{"robot": "panda", "dt": 0.01, "dt": 0.02}', "gives the key 'dt' twice"),
    ('{"robot": "panda", "dt": 1' + "0" * 5000 + "}", "dt must be a positive time step in s, "
                                                      "got an integer of 5001 digits"),
]


@pytest.mark.parametrize("text, message", MALFORMED, ids=[m for _, m in MALFORMED])
def test_a_malformed_file_is_one_line(tmp_path, capfd, text, message):
    f = tmp_path / "arm.json"
    f.write_text(text, encoding="utf-8")
    code, said = _run(capfd, "--scenario", str(f), "--method", "smooth",
                      "--out", str(tmp_path / "x.csv"))
    lines = said.err.strip().splitlines()
    assert code == USAGE_ERROR and len(lines) == 1 and message in lines[0], said.err


USAGE = [  # (file or None, options, message)
    ({"robot": "panda", **SHORT}, ["--out", "x.csv"], "--method is required"),
    ({"robot": "panda", **SHORT, "method": "smooth"}, [], "--out is required"),
    ({"dt": 0.01}, ["--robot", "panda", "--method", "smooth", "--out", "x.csv"],
     "is a P3R scenario (it names no robot): it cannot be used with --robot panda"),
    ({"robot": "panda"}, ["--robot", "p3r", "--method", "smooth", "--out", "x.csv"],
     "is an arm scenario (it names a robot): leave out --robot p3r"),
    ({"robot": "panda", **SHORT}, ["--link-radius", "0.1", "--method", "smooth", "--out",
                                   "x.csv"], "--link-radius is the radius of a watched link"),
    (None, ["--robot", "panda", "--watch", "elbow", "--link-radius", "urdf", "--method",
            "smooth", "--out", "x.csv"], "--link-radius is the radius of a watched link"),
    (None, ["--robot", "panda", "--watch", "a,b,c", "--method", "smooth", "--out", "x.csv"],
     "--watch: must be a point name or two point names A,B"),
    (None, ["--robot", "panda", "--link-radius", "-1", "--watch", "elbow,wrist", "--method",
            "smooth", "--out", "x.csv"], "--link-radius: must be a radius in m (>= 0) or urdf"),
    (None, ["--robot", "panda", "--capsule", "1,2,3", "--method", "smooth", "--out", "x.csv"],
     "--capsule: must be a capsule x1,y1,z1,x2,y2,z2,radius in m"),
    (None, ["--robot", "panda", "--capsule", "0.4,-0.3,0.5,0.4,0.3,0.5,0.1", "--method",
            "smooth", "--out", "x.csv"], "a capsule obstacle is kept clear of a link"),
]


@pytest.mark.parametrize("data, options, message", USAGE, ids=[m[:40] for _, _, m in USAGE])
def test_usage_errors_are_one_line(tmp_path, capfd, monkeypatch, data, options, message):
    monkeypatch.chdir(tmp_path)
    files = [] if data is None else ["--scenario", str(_write(tmp_path, data))]
    code, said = _run(capfd, *files, *options)
    lines = said.err.strip().splitlines()
    assert code == USAGE_ERROR and len(lines) == 1 and message in lines[0], said.err
    assert not (tmp_path / "x.csv").exists()


def _documented():
    """The section of docs/library.md on arm runs, and the example file it shows."""
    import re
    from pathlib import Path

    page = (Path(__file__).parents[2] / "docs" / "library.md").read_text(encoding="utf-8")
    section = page[page.index("### Arm runs from the command line"):]
    section = section[:section.index("\n## ")]
    return section, json.loads(re.search(r"```json\n(.*?)```", section, re.S).group(1))


def test_every_key_is_documented_where_the_cli_is():
    section, _ = _documented()
    for key in ARM_SCENARIO_KEYS:
        assert f"`{key}`" in section, key
    for option in ("--capsule", "--watch A,B", "--link-radius urdf", "--scenario FILE.json"):
        assert option in section, option


def test_the_documented_example_runs(tmp_path, capfd):
    _, example = _documented()
    f = _write(tmp_path, example)
    code, said = _run(capfd, "--scenario", str(f), "--duration", "0.05", "--dt", "0.01")
    out = tmp_path / example["out"]
    assert code == 0, said.err
    assert said.out.strip() == f"wrote {out} (6 samples of panda, smooth switching)"
    (w,), (o,) = example["watch"], example["obstacles"]
    sc = circle_scenario(panda_arm(), PANDA_READY, radius=example["path"]["radius"],
                         plane=example["path"]["plane"], period=example["path"]["period"],
                         duration=0.05, dt=0.01, limit=example["limit"],
                         secondary=lambda arm, q: LinkClearanceTask(
                             arm, tuple(w["link"]), o["sphere"], o["radius"],
                             link_radius=w["radius"], q_ref=q))
    _assert_same_run(out, simulate_arm(sc, example["method"]))


@pytest.mark.parametrize("options, message", [
    ({"secondary": 3}, "secondary must be a function secondary(arm, q0)"),
    ({"secondary": lambda arm, q: None, "obstacles": [((0.0, 0.0, 1.0), 0.1)]},
     "give obstacles or secondary, not both"),
])
def test_circle_scenarios_secondary_is_checked(options, message):
    with pytest.raises(ValueError) as e:
        circle_scenario(panda_arm(), PANDA_READY, duration=0.01, **options)
    assert message in str(e.value)
