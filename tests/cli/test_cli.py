"""Tests of the command line, ``python -m p3rlib reproduce|simulate|export``.

The full reproduction runs once, in a subprocess, into a module-scoped folder,
and once more in-process without the fit, with every figure format and
``--json``; the error cases call :func:`p3rlib.__main__.main` in-process
(faster), plus a few in a subprocess to see what a user sees. ``export`` runs
one small notebook of the collection and two tiny ones made here.
"""

import json
import os
import struct
import subprocess
import sys

import pytest

from p3rlib.__main__ import main
from p3rlib.p3r.io import csv_header, read_csv
from p3rlib.p3r.scenario import load_scenario

PAPER = json.loads((__import__("pathlib").Path(__file__).resolve().parents[2]
                    / "data" / "paper_reported.json").read_text(encoding="utf-8"))
FILES = {"scenario.json", "abrupt.csv", "smooth.csv", "scorecard.json", "scorecard.md",
         "fig3_positions.png", "fig4_velocities.png", "fig5_accelerations.png", "fig6_pr.png"}


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "p3rlib", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=120)


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    base = tmp_path_factory.mktemp("reproduce")
    out = base / "res"
    proc = run_cli("reproduce", "--out", out, "--quiet")
    return base, out, proc


def test_help_exits_zero():
    proc = run_cli("--help")
    assert proc.returncode == 0
    assert "reproduce" in proc.stdout and "simulate" in proc.stdout
    assert main([]) == 0  # no command: the help, and success


def test_reproduce_writes_every_file(reproduced):
    base, out, proc = reproduced
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert {p.name for p in out.iterdir()} == FILES
    assert [p.name for p in base.iterdir()] == ["res"]  # no stray temp folder
    assert f"wrote {out}/" in proc.stdout


def test_reproduce_figures_are_valid_pngs(reproduced):
    _, out, _ = reproduced
    for name in FILES:
        if not name.endswith(".png"):
            continue
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", name
        assert data[12:16] == b"IHDR"
        w, h = struct.unpack(">II", data[16:24])
        assert w > 300 and h > 300
        assert data.rstrip(b"\x00")[-8:-4] == b"IEND"


def test_reproduce_scorecard_matches_the_paper(reproduced):
    _, out, _ = reproduced
    card = json.loads((out / "scorecard.json").read_text(encoding="utf-8"))
    assert set(card) >= {"scorecard", "reconstruction", "continuity", "dt_study", "fit"}
    rows = {r["quantity"]: r for r in card["scorecard"]}
    ev = PAPER["event_times_s"]
    for label, key in (("input transition starts", "input_transition"),
                       ("avoid collision starts", "avoid_collision"),
                       ("output transition starts", "output_transition"),
                       ("monitoring resumes", "monitoring_again")):
        assert rows[label]["reported"] == ev[key]
        assert abs(rows[label]["reproduced"] - ev[key]) <= 3e-3
    peak = PAPER["abrupt_peak_pr_acceleration"]["value_m_s2"]
    assert abs(rows["abrupt peak pr acceleration"]["reproduced"] - peak) <= 0.1 * peak
    assert all(abs(v) < 1e-6 for v in card["fit"]["residuals"].values())
    md = (out / "scorecard.md").read_text(encoding="utf-8")
    assert md.startswith("# Scorecard") and "| abrupt peak pr acceleration |" in md
    # the falsification table of the abrupt peak, in both files, with the same verdicts
    hyps = {r["hypothesis"]: r for r in card["falsification"]}
    assert not any(r["matches"] for r in hyps.values())
    assert hyps["baseline"]["peak"] == rows["abrupt peak pr acceleration"]["reproduced"]
    assert "## The abrupt peak, one hypothesis at a time" in md
    assert "| trigger delayed 4 steps |" in md


def test_reproduce_prints_plain_text_by_default(reproduced):
    _, out, proc = reproduced
    text = proc.stdout
    with pytest.raises(json.JSONDecodeError):  # plain text, not JSON and text mixed
        json.loads(text)
    assert "{" not in text and "}" not in text
    lines = text.splitlines()
    sc = load_scenario(out / "scenario.json")
    assert lines[0] == (f"fitted to the paper's event times: q_A0 = {sc.q_A0:.6g} m, "
                        f"v_A = {sc.v_A:.6g} m/s")
    ev = PAPER["event_times_s"]
    assert lines[2].split() == ["input", "transition", "starts",
                                f"{ev['input_transition']:g}", "s",
                                f"{ev['input_transition']:g}", "s"]
    assert lines[-2] == "figures: png at 200 dpi"
    assert lines[-1] == f"wrote {out}/: " + ", ".join(sorted(FILES))
    assert proc.stderr == ""  # --quiet: no progress bars


@pytest.fixture(scope="module")
def every_format(tmp_path_factory):
    """``reproduce --no-fit --json --format png,pdf,svg --dpi 100``, in-process, with its
    progress bars (the figures' bar among them) on stderr."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp("formats") / "res"
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["reproduce", "--no-fit", "--json", "--format", "PNG, pdf,svg,png",
                     "--dpi", "100", "--out", str(out)])
    return out, code, stdout.getvalue(), stderr.getvalue()


def test_reproduce_json_is_the_only_thing_on_stdout(every_format):
    out, code, stdout, _ = every_format
    assert code == 0

    def no_nan(constant):
        raise AssertionError(f"stdout is not strict JSON: {constant}")

    summary = json.loads(stdout, parse_constant=no_nan)  # the whole of stdout
    assert summary["fitted"] is False and summary["dpi"] == 100.0
    assert summary["formats"] == ["png", "pdf", "svg"]  # case and repeats folded
    sc = load_scenario(out / "scenario.json")
    assert summary["q_A0"] == sc.q_A0 and summary["v_A"] == sc.v_A
    ev = PAPER["event_times_s"]
    assert summary["paper_events"]["avoid collision starts"] == ev["avoid_collision"]
    assert summary["paper_abrupt_peak_pr_acceleration"] == (
        PAPER["abrupt_peak_pr_acceleration"]["value_m_s2"])


def test_reproduce_writes_every_figure_format(every_format, reproduced):
    from p3rlib.cli.reproduction import output_files

    out, _, stdout, _ = every_format
    names = set(output_files(("png", "pdf", "svg")))
    assert {p.name for p in out.iterdir()} == names == set(json.loads(stdout)["files"])
    assert len(names) == 5 + 4 * 3
    for stem in ("fig3_positions", "fig4_velocities", "fig5_accelerations", "fig6_pr"):
        assert (out / f"{stem}.pdf").read_bytes()[:5] == b"%PDF-"
        svg = (out / f"{stem}.svg").read_text(encoding="utf-8")
        assert "<svg" in svg and svg.rstrip().endswith("</svg>")
        # --dpi 100 here, the default 200 in the first run: half the pixels per side
        small = (out / f"{stem}.png").read_bytes()
        large = (reproduced[1] / f"{stem}.png").read_bytes()
        w1, h1 = struct.unpack(">II", small[16:24])
        w2, h2 = struct.unpack(">II", large[16:24])
        assert (w2, h2) == (2 * w1, 2 * h1), stem


def test_reproduce_shows_progress_on_stderr_only(every_format):
    _, _, stdout, stderr = every_format
    assert "figures" in stderr and "12/12" in stderr  # the bar over the files written
    assert "dt study" in stderr
    assert "figures" not in stdout


def test_loading_the_library_shows_a_progress_bar(monkeypatch, capsys):
    from p3rlib.cli import commands

    monkeypatch.delitem(sys.modules, "colorsys", raising=False)  # a module not loaded yet
    commands._load(["colorsys"], progress=True)
    assert "loading" in capsys.readouterr().err
    commands._load(["colorsys"], progress=True)  # loaded: nothing to show
    assert capsys.readouterr().err == ""


def test_help_and_bad_arguments_do_not_load_matplotlib():
    code = ("import sys; from p3rlib.__main__ import main; main([]); "
            "main(['reproduce', '--dpi', '0']); print('matplotlib' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip().endswith("False"), proc.stderr
    assert proc.stderr.startswith("error: argument --dpi:")


@pytest.mark.parametrize("args,match", [
    (["--format", "jpg"], "unknown figure format 'jpg'"),
    (["--format", "png,tiff"], "unknown figure format 'tiff'"),
    (["--format", ""], "unknown figure format ''"),
    (["--format", ","], "unknown figure format ''"),
    (["--dpi", "0"], "dpi must be between 10 and 600"),
    (["--dpi", "-72"], "dpi must be between 10 and 600"),
    (["--dpi", "nan"], "dpi must be between 10 and 600"),
    (["--dpi", "inf"], "dpi must be between 10 and 600"),
    (["--dpi", "1e400"], "dpi must be between 10 and 600"),
    (["--dpi", "601"], "dpi must be between 10 and 600"),
    (["--dpi", "high"], "dpi must be a number"),
])
def test_reproduce_bad_format_or_dpi(args, match, tmp_path, capsys):
    out = tmp_path / "res"
    code = main(["reproduce", "--no-fit", "--quiet", "--out", str(out), *args])
    _assert_clean_failure(code, capsys.readouterr().err, match, tmp_path, [])
    assert not out.exists()


def test_reproduce_library_call_checks_formats_and_dpi(tmp_path):
    from p3rlib.cli.reproduction import reproduce

    with pytest.raises(ValueError, match="unknown figure format 'gif'"):
        reproduce(tmp_path / "res", fit=False, progress=False, formats="gif")
    with pytest.raises(ValueError, match="dpi must be between"):
        reproduce(tmp_path / "res", fit=False, progress=False, dpi=-1)
    with pytest.raises(ValueError, match="no figure format"):
        reproduce(tmp_path / "res", fit=False, progress=False, formats=[])
    assert list(tmp_path.iterdir()) == []


def test_the_default_files_are_the_png_set():
    from p3rlib.cli import FIGURES
    from p3rlib.cli import FILES as DEFAULT_FILES
    from p3rlib.cli.options import DEFAULT_DPI, FIGURE_FORMATS
    from p3rlib.cli.reproduction import output_files

    assert output_files() == DEFAULT_FILES and set(DEFAULT_FILES) == FILES
    assert all(name.endswith(".png") for name in FIGURES)
    assert FIGURE_FORMATS == ("png", "pdf", "svg") and DEFAULT_DPI == 200


def test_reproduce_csvs_and_scenario_are_consistent(reproduced, tmp_path, capsys):
    _, out, _ = reproduced
    sc = load_scenario(out / "scenario.json")  # the fitted scenario reads back
    smooth = read_csv(out / "smooth.csv")
    assert len(smooth["t"]) == sc.n_steps
    assert set(smooth["condition"]) == {"monitoring", "input_transition", "avoid_collision",
                                        "output_transition"}
    assert set(read_csv(out / "abrupt.csv")["condition"]) == {"monitoring", "avoid_collision"}
    # simulate accepts the written scenario back and reproduces the smooth CSV
    target = tmp_path / "again.csv"
    assert main(["simulate", "--scenario", str(out / "scenario.json"), "--method", "smooth",
                 "--out", str(target)]) == 0
    assert "wrote" in capsys.readouterr().out
    again = read_csv(target)
    for k in csv_header():
        assert (again[k] == smooth[k]).all(), k


def test_simulate_subprocess_writes_the_csv(tmp_path):
    target = tmp_path / "deep" / "abrupt.csv"
    proc = run_cli("simulate", "--method", "abrupt", "--out", target)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"wrote {target} (1001 samples, abrupt switching)"
    cols = read_csv(target)
    assert list(cols) == csv_header() and len(cols["t"]) == 1001
    assert [p.name for p in target.parent.iterdir()] == ["abrupt.csv"]  # no temp file left


# ------------------------------------------------------------------ bad input
BAD_SCENARIOS = {
    "malformed": ('{"dt": 0.001,', "is not valid JSON"),
    "unknown_key": ('{"dtt": 0.001}', "unknown scenario key"),
    "wrong_type": ('{"dt": "fast"}', "dt must be a finite number"),
    "dt_zero": ('{"dt": 0}', "dt must be > 0"),
    "dt_negative": ('{"dt": -0.001}', "dt must be > 0"),
    "dt_too_long": ('{"dt": 2.0}', "must not exceed duration"),
    "unreachable": ('{"q_A0": 20}', "out of reach"),
    "inside_limit": ('{"clearance_limit": 5.0}', "already inside the clearance limit"),
}


def _assert_clean_failure(code, err, match, folder, keep):
    assert code == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ") and match in lines[0]
    assert sorted(p.name for p in folder.iterdir()) == sorted(keep)  # nothing left behind


@pytest.mark.parametrize("case", sorted(BAD_SCENARIOS))
def test_simulate_bad_scenario(case, tmp_path, capsys):
    text, match = BAD_SCENARIOS[case]
    f = tmp_path / "s.json"
    f.write_text(text, encoding="utf-8")
    out = tmp_path / "out" / "x.csv"
    code = main(["simulate", "--scenario", str(f), "--method", "smooth", "--out", str(out)])
    _assert_clean_failure(code, capsys.readouterr().err, match, tmp_path, ["s.json"])
    assert not out.exists() and not out.parent.exists()


@pytest.mark.parametrize("case", sorted(BAD_SCENARIOS))
def test_reproduce_bad_scenario(case, tmp_path, capsys):
    text, match = BAD_SCENARIOS[case]
    f = tmp_path / "s.json"
    f.write_text(text, encoding="utf-8")
    out = tmp_path / "nested" / "res"
    code = main(["reproduce", "--no-fit", "--quiet", "--scenario", str(f), "--out", str(out)])
    _assert_clean_failure(code, capsys.readouterr().err, match, tmp_path, ["s.json"])
    assert not out.exists()


def test_missing_scenario_file(tmp_path, capsys):
    out = tmp_path / "x.csv"
    code = main(["simulate", "--scenario", str(tmp_path / "nope.json"), "--method", "abrupt",
                 "--out", str(out)])
    _assert_clean_failure(code, capsys.readouterr().err, "scenario file not found", tmp_path, [])
    code = main(["reproduce", "--no-fit", "--quiet", "--scenario", str(tmp_path / "nope.json"),
                 "--out", str(tmp_path / "res")])
    _assert_clean_failure(code, capsys.readouterr().err, "scenario file not found", tmp_path, [])


def test_missing_method(tmp_path, capsys):
    out = tmp_path / "x.csv"
    code = main(["simulate", "--out", str(out)])
    _assert_clean_failure(code, capsys.readouterr().err, "--method", tmp_path, [])


def test_bad_method_and_command(tmp_path, capsys):
    code = main(["simulate", "--method", "fast", "--out", str(tmp_path / "x.csv")])
    _assert_clean_failure(code, capsys.readouterr().err, "invalid choice", tmp_path, [])
    code = main(["bogus"])
    _assert_clean_failure(code, capsys.readouterr().err, "invalid choice", tmp_path, [])


def test_out_of_the_wrong_kind(tmp_path, capsys):
    folder = tmp_path / "folder"
    folder.mkdir()
    code = main(["simulate", "--method", "smooth", "--out", str(folder)])
    _assert_clean_failure(code, capsys.readouterr().err, "is a folder", tmp_path, ["folder"])
    afile = tmp_path / "file.txt"
    afile.write_text("keep me", encoding="utf-8")
    code = main(["reproduce", "--no-fit", "--quiet", "--out", str(afile)])
    _assert_clean_failure(code, capsys.readouterr().err, "is not a folder", tmp_path,
                          ["file.txt", "folder"])
    assert afile.read_text(encoding="utf-8") == "keep me"


@pytest.mark.parametrize("case", ["malformed", "unreachable"])
def test_bad_input_in_a_real_process(case, tmp_path):
    text, match = BAD_SCENARIOS[case]
    f = tmp_path / "s.json"
    f.write_text(text, encoding="utf-8")
    proc = run_cli("simulate", "--scenario", f, "--method", "smooth", "--out",
                   tmp_path / "x.csv")
    _assert_clean_failure(proc.returncode, proc.stderr, match, tmp_path, ["s.json"])
    assert proc.stdout == ""


def test_missing_method_in_a_real_process(tmp_path):
    proc = run_cli("simulate", "--out", tmp_path / "x.csv")
    _assert_clean_failure(proc.returncode, proc.stderr, "--method", tmp_path, [])


def test_a_singular_model_is_a_one_line_error_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    # a model that turns singular during a run: the simulation raises the library's
    # SingularNetworkError, which the CLI reports like every other bad input
    import sys

    import p3rlib.p3r.simulation as _  # noqa: F401  (the module, for monkeypatching below)
    from p3rlib.__main__ import main
    from p3rlib.kinematics.davies import SingularNetworkError

    sim = sys.modules["p3rlib.p3r.simulation"]

    def singular(*args, **kwargs):
        raise SingularNetworkError(3.2e12, ("A", "B"), "model 2 at t = 0.5000 s")

    monkeypatch.setattr(sim, "simulate", singular)
    out = tmp_path / "run.csv"
    assert main(["simulate", "--method", "smooth", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: singular model:") and err.count("\n") == 1
    assert "3.2e+12" in err and "['A', 'B']" in err
    assert list(tmp_path.iterdir()) == []


def test_version_prints_the_package_version(capsys):
    import p3rlib

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip() == f"p3rlib {p3rlib.__version__}"


def test_serial_commands_run_with_one_blas_thread(tmp_path, monkeypatch):
    """simulate (and reproduce) run with every BLAS, scipy's own too, on one thread.

    The test suite runs with OPENBLAS_NUM_THREADS=1 (conftest.py), so the run starts
    from two threads here: without the command's limit it would see 2.
    """
    import scipy.linalg  # noqa: F401 - scipy's OpenBLAS loaded, so the 2 reaches it
    from threadpoolctl import threadpool_info, threadpool_limits

    import p3rlib.p3r.simulation as simulation

    seen = []
    real = simulation.simulate

    def spy(*args, **kwargs):
        seen.append({i["filepath"]: i["num_threads"] for i in threadpool_info()
                     if i["user_api"] == "blas"})
        return real(*args, **kwargs)

    monkeypatch.setattr(simulation, "simulate", spy)
    with threadpool_limits(limits=2, user_api="blas"):
        assert main(["simulate", "--method", "smooth", "--out", str(tmp_path / "s.csv")]) == 0
    assert len(seen) == 1 and len(seen[0]) >= 2, seen   # numpy's and scipy's OpenBLAS
    assert set(seen[0].values()) == {1}, seen


BLAS_AT_LOAD = """
import json, os
from p3rlib.kinematics.lapack import one_blas_thread
from threadpoolctl import threadpool_info
before = {i["filepath"] for i in threadpool_info()}
with one_blas_thread():
    import scipy.linalg  # scipy's own OpenBLAS loads inside the run
    inside = {i["filepath"]: i["num_threads"] for i in threadpool_info()
              if i["user_api"] == "blas"}
print(json.dumps({"before": sorted(before), "inside": inside,
                  "after": os.environ.get("OPENBLAS_NUM_THREADS")}))
"""


def test_a_blas_loaded_during_a_serial_run_gets_one_thread_too(tmp_path):
    """scipy's OpenBLAS, loaded by the run itself (a Panda run does), starts with one
    thread; the environment is put back after the run."""
    env = {k: v for k, v in os.environ.items() if k not in
           ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    proc = subprocess.run([sys.executable, "-c", BLAS_AT_LOAD], capture_output=True,
                          text=True, env=env, cwd=tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stderr
    seen = json.loads(proc.stdout)
    loaded_inside = set(seen["inside"]) - set(seen["before"])
    assert loaded_inside, "scipy's OpenBLAS was loaded before the run: nothing to check"
    assert set(seen["inside"].values()) == {1}, seen
    assert seen["after"] is None
