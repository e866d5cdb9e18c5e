"""Every notebook that runs the paper's robot runs the one scenario, ``fitted_scenario()``.

Issue 26: notebooks 05 to 09 ran the fitted start (2.4485 m, -0.0985 m/s) while 05b
and 09a to 09d ran ``Scenario()`` (2.44 m, -0.1 m/s), so the same quantity had two
values in two notebooks. Three checks keep them together:

* the cells that set a notebook up (up to the one that binds ``sc``) are executed
  here, and ``sc`` must be the fitted preset: a notebook that goes back to
  ``Scenario()`` fails, whatever it is called;
* no code cell builds a P3R scenario another way (``Scenario(...)``,
  ``load_scenario``, a refit), or moves the start or the speed of ``sc`` outside the
  few cells listed in ``MOVED_ON_PURPOSE``;
* notebook 08b, which fits, asserts that its fit is the preset.
"""

import ast
import json
import re
from pathlib import Path

import pytest

from p3rlib.p3r import Scenario
from p3rlib.studies import fit_reconstruction, fitted_scenario

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"

# the notebooks that run the P3R of the paper, and so bind ``sc`` to its scenario
P3R_RUNS = ["05_p3r_models.ipynb", "05b_time_loop.ipynb", "06_abrupt_switching.ipynb",
            "07_smooth_transitions.ipynb", "08_reproduce_figures_3_to_6.ipynb",
            "08b_reconstruction_forensics.ipynb", "09_beyond_the_paper.ipynb",
            "09a_dimensional_consistency.ipynb", "09b_classical_baseline.ipynb",
            "09c_fixing_the_method.ipynb", "09d_sensitivity_sweep.ipynb"]
# the notebooks that run the P3R only through ``fitted_scenario()`` itself, on the arm
# backend (``p3r_scenario(fitted_scenario().replace(dt=...))``), with no ``sc`` of theirs
P3R_PRESET_CALLS = ["12_physics_and_baselines.ipynb"]
# cells that change the start or the speed of ``sc`` on purpose, and why
MOVED_ON_PURPOSE = {
    ("08_reproduce_figures_3_to_6.ipynb", "987cdfff"): "the slider demonstration: q_A0 = 2.5 m",
}
BUILDERS = {"Scenario", "load_scenario", "fit_reconstruction"}


def _code_cells(name: str) -> list[tuple[str, str]]:
    cells = json.loads((NOTEBOOKS / name).read_text(encoding="utf-8"))["cells"]
    return [(c["id"], "".join(c["source"])) for c in cells if c["cell_type"] == "code"]


def _python(src: str) -> str:
    """The cell without its IPython magics and shell lines."""
    return "\n".join("" if re.match(r"\s*[%!]", line) else line for line in src.splitlines())


def _called(node: ast.Call) -> str:
    f = node.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""


def test_the_preset_is_the_fit_and_not_the_rounded_default():
    sc = fitted_scenario()
    assert sc is fitted_scenario() and sc == fit_reconstruction(progress=False).scenario
    assert (round(sc.q_A0, 4), round(sc.v_A, 4)) == (2.4485, -0.0985)
    default = Scenario()
    assert (default.q_A0, default.v_A) == (2.44, -0.1)          # the CLI's and the tests' default
    assert sc.replace(q_A0=default.q_A0, v_A=default.v_A) == default   # only these two differ


def test_every_p3r_notebook_is_listed():
    """A notebook that runs the P3R's scenario and is not in P3R_RUNS would escape the checks."""
    runs = set()
    for path in NOTEBOOKS.glob("[0-9][0-9]*.ipynb"):
        code = "\n".join(_python(s) for _, s in _code_cells(path.name))
        if re.search(r"fitted_scenario|\bScenario\b|fit_reconstruction|load_scenario", code):
            runs.add(path.name)
    assert runs == set(P3R_RUNS) | set(P3R_PRESET_CALLS)


@pytest.mark.parametrize("name", P3R_RUNS)
def test_the_notebook_runs_the_preset(name):
    """Execute the set-up cells up to the one that binds ``sc``; it must be the preset."""
    namespace: dict = {"__name__": "__notebook__"}
    for _, src in _code_cells(name):
        tree = ast.parse(_python(src))
        exec(compile(tree, name, "exec"), namespace)   # noqa: S102 - the repository's own notebooks
        if any(isinstance(t, ast.Name) and t.id == "sc"
               for node in ast.walk(tree) if isinstance(node, ast.Assign) for t in node.targets):
            break
    else:
        pytest.fail(f"{name} never binds sc")
    sc = namespace["sc"]
    assert sc == fitted_scenario(), f"{name} runs {sc.q_A0} m, {sc.v_A} m/s"


@pytest.mark.parametrize("name", P3R_RUNS + P3R_PRESET_CALLS)
def test_no_cell_builds_another_scenario(name):
    found = []
    for cid, src in _code_cells(name):
        for node in ast.walk(ast.parse(_python(src))):
            if not isinstance(node, ast.Call):
                continue
            called = _called(node)
            fits = name.startswith("08b") and called == "fit_reconstruction"
            if called in BUILDERS and not fits:
                found.append((cid, called))
            moved = {k.arg for k in node.keywords} & {"q_A0", "v_A"}
            if called == "replace" and moved and (name, cid) not in MOVED_ON_PURPOSE:
                found.append((cid, f"replace({', '.join(sorted(moved))}=...)"))
    assert not found, f"{name} builds or moves a scenario: {found}"


def test_the_fitting_notebook_asserts_its_fit_is_the_preset():
    code = "\n".join(s for _, s in _code_cells("08b_reconstruction_forensics.ipynb"))
    assert "sc = fit.scenario" in code and "assert sc == fitted_scenario()" in code


def test_the_checks_can_fail():
    """A cell that goes back to Scenario() is found, and its sc is not the preset."""
    src = "from p3rlib.p3r import Scenario\nsc = Scenario()   # the rounded default\n"
    calls = [_called(n) for n in ast.walk(ast.parse(src)) if isinstance(n, ast.Call)]
    assert "Scenario" in calls
    namespace: dict = {}
    exec(src, namespace)   # noqa: S102
    assert namespace["sc"] != fitted_scenario()
    moved = ast.parse("sc.replace(v_A=-0.1)").body[0].value
    assert _called(moved) == "replace" and moved.keywords[0].arg == "v_A"
