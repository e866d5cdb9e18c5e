"""The nbgrader course (notebooks/course): up-to-date releases, no leaks, robust grading.

Every assignment under ``notebooks/course/source/`` is covered by the same tests. In
a temporary copy of the course, the README's commands generate the releases; the
generated course is copied once more, and the two copies grade their halves of the
assignments side by side, each with one ``python course.py grade "*"``, then generate
the feedback and export grades.csv. Every assignment gets every kind of student of
issue 27's done-when list: the model solution, the blank release and typical wrong
answers; a correct-but-different answer (with a note on stderr in every call), an
answer with a library call the policy allows (and a kernel that dies after it), a
forbidden library call; each cheat on its own (the display hook, the display
formatter, the patched checker and ``np.allclose``, the expected values read from the
checker's frames, the sources and the gradebook read by relative paths and, in the OS
sandbox, by absolute paths, the checks' references); a damaged notebook (renamed, an
answer cell copied, an exploration cell with a loop that swallows the interrupt) and
cells pasted into a fresh notebook. ex01 also gets the hostile ones: a loop that never
ends, ``sys.exit()``, odd return values, deleted test cells, a late submission, a
kernel that looks for the course, a forbidden call disguised as set-up code. nbgrader
runs as a subprocess, with this interpreter's bin/ on PATH (nbgrader calls
``alembic`` by name to set up its gradebook).
"""

from __future__ import annotations

import csv
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import course_cases
import nbformat
import nbval_kernels
import pytest
from course_cases import answer_cells as _answer_cells
from course_cases import source

ROOT = Path(__file__).resolve().parents[2]
COURSE = ROOT / "notebooks" / "course"
#: every assignment of the course: the folders of source/ that hold their notebook.
#: P3R_COURSE_ONLY=ex07_...,ex08_... restricts the run to some of them (while writing one).
ASSIGNMENTS = sorted(p.name for p in (COURSE / "source").iterdir()
                     if (p / f"{p.name}.ipynb").is_file()
                     and (not os.environ.get("P3R_COURSE_ONLY")
                          or p.name in os.environ["P3R_COURSE_ONLY"].split(",")))
#: what the test knows of each assignment (tests/course_cases/<assignment>.py)
CASES = {a: course_cases.load(a) for a in ASSIGNMENTS}
#: the points of each test cell of each assignment (1 point per graded case)
POINTS = {a: m.POINTS for a, m in CASES.items()}
#: typical wrong answers of each assignment (see tests/course_cases/__init__.py)
WRONG = {a: m.WRONG for a, m in CASES.items()}
MAX_SCORE = {a: sum(p.values()) for a, p in POINTS.items()}
#: the assignment that also gets the hostile submissions (once for the whole course)
HOSTILE = "ex01_compute_a_screw"
#: the per-cell time limit of the temporary course (the real one has 30 s)
CELL_TIMEOUT = 10
GRADES_COLUMNS = ["assignment", "duedate", "timestamp", "student_id", "last_name",
                  "first_name", "email", "raw_score", "late_submission_penalty", "score",
                  "max_score"]
#: the commands of the README's workflow, in order (test_readme_gives_these_commands)
GENERATE = f"nbgrader generate_assignment {HOSTILE} --force"
GRADE = f"python course.py grade {HOSTILE}"
GRADE_ALL = 'python course.py grade "*"'
FEEDBACK = f"nbgrader generate_feedback {HOSTILE}"
EXPORT = "nbgrader export --to grades.csv"
#: the same for every assignment at once (a quoted glob, as the README gives it)
GENERATE_ALL = 'nbgrader generate_assignment "*" --force'
FEEDBACK_ALL = 'nbgrader generate_feedback "*"'

# the course is its own step of .ci/run (python -m pytest -m course): it drives nbgrader
# through every assignment, a few minutes of the machine, and the README's test command
# leaves it out (pyproject: -m "not course")
pytestmark = [pytest.mark.course,
              pytest.mark.skipif(shutil.which("nbgrader", path=os.path.dirname(sys.executable))
                                 is None, reason="nbgrader is not installed (environment.txt)")]


def exercise(assignment: str) -> Path:
    return ROOT / "notebooks" / "exercises" / f"{assignment}.ipynb"


def released(course: Path, assignment: str) -> Path:
    return course / "release" / assignment / f"{assignment}.ipynb"


def nbgrader(course: Path, command: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``nbgrader ...`` (a README command) in ``course``; fail with its log on error."""
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    args = [sys.executable, "-m", "nbgrader", *shlex.split(command)[1:]]
    done = subprocess.run(args, cwd=course, env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)
    assert done.returncode == 0, f"{command} failed:\n{done.stdout}\n{done.stderr}"
    return done


def course_py(course: Path, command: str, timeout: float = 900) -> subprocess.CompletedProcess:
    """Run ``python course.py ...`` (the README's workflow) in ``course``; it must exit 0."""
    args = [sys.executable, *shlex.split(command)[1:]]
    done = subprocess.run(args, cwd=course, capture_output=True, text=True, timeout=timeout,
                          check=False)
    assert done.returncode == 0, f"{command} failed:\n{done.stdout}\n{done.stderr}"
    return done


def copy_course(dest: Path, cell_timeout: int | None = None) -> Path:
    """The course's own files (config, source) in ``dest``, without any nbgrader output."""
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(COURSE / "nbgrader_config.py", dest / "nbgrader_config.py")
    shutil.copy2(COURSE / "course.py", dest / "course.py")
    shutil.copytree(COURSE / "grading", dest / "grading",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for assignment in ASSIGNMENTS:
        shutil.copytree(COURSE / "source" / assignment, dest / "source" / assignment,
                        ignore=shutil.ignore_patterns(".ipynb_checkpoints", "__pycache__"))
    _write_config(dest, cell_timeout)
    return dest


def _write_config(dest: Path, cell_timeout: int | None) -> None:
    """The course's nbgrader_config.py in ``dest``, with kernels on Unix sockets of their
    own (as the tests' nbval kernels, tests/nbval_kernels.py) and the cell time limit."""
    shutil.copy2(COURSE / "nbgrader_config.py", dest / "nbgrader_config.py")
    with open(dest / "nbgrader_config.py", "a", encoding="utf-8") as f:
        f.write("".join(f"\n{line}" for line in nbval_kernels.ipc_config()) + "\n")
        if cell_timeout is not None:
            f.write(f"c.ExecutePreprocessor.timeout = {cell_timeout}\n")


def _comparable(nb) -> list[tuple]:
    """Cell types, sources, tags and nbgrader metadata (without the volatile checksum)."""
    cells = []
    for cell in nb.cells:
        grader = {k: v for k, v in cell.metadata.get("nbgrader", {}).items() if k != "checksum"}
        cells.append((cell.cell_type, cell.source, sorted(cell.metadata.get("tags", [])),
                      grader))
    return cells


def _sources(nb) -> str:
    return "\n".join(cell.source for cell in nb.cells)


def _hidden_lines(nb) -> list[str]:
    """The distinctive lines between the solution or hidden-test markers of the source."""
    lines, inside = [], False
    for cell in nb.cells:
        for line in cell.source.split("\n"):
            if re.search(r"### BEGIN (SOLUTION|HIDDEN TESTS)", line):
                inside = True
            elif re.search(r"### END (SOLUTION|HIDDEN TESTS)", line):
                inside = False
            elif inside and len(line.strip()) >= 12:
                lines.append(line.strip())
    return lines


@pytest.fixture(scope="module")
def course(tmp_path_factory) -> Path:
    """A temporary copy of the course with every release generated (the README's first step)."""
    path = copy_course(tmp_path_factory.mktemp("course") / "p3r_course", CELL_TIMEOUT)
    start = time.perf_counter()
    nbgrader(path, GENERATE_ALL)  # one start-up of nbgrader instead of one per assignment
    print(f"generate_assignment: {len(ASSIGNMENTS)} assignments "
          f"{time.perf_counter() - start:.1f} s")
    return path


# -- the releases ---------------------------------------------------------------------------
def test_every_assignment_has_its_cases_here():
    folders = {p.name for p in (COURSE / "source").iterdir() if p.is_dir()}
    cases = {p.stem for p in (ROOT / "tests" / "course_cases").glob("ex*.py")}
    assert folders == cases and HOSTILE in folders
    for assignment in ASSIGNMENTS:
        assert CASES[assignment].POINTS and CASES[assignment].WRONG
        assert len(CASES[assignment].SPELLED_OUT) >= 3


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_committed_exercise_is_the_generated_release(course, assignment):
    """notebooks/exercises/<assignment> is the release of the source; regenerate it when this fails.

    (cd notebooks/course && nbgrader generate_assignment <assignment> --force
    && cp release/<assignment>/<assignment>.ipynb ../exercises/)
    """
    generated = nbformat.read(released(course, assignment), 4)
    committed = nbformat.read(exercise(assignment), 4)
    assert _comparable(committed) == _comparable(generated), (
        f"notebooks/exercises/{assignment}.ipynb is out of date with the source in "
        "notebooks/course/source/: regenerate the release (see notebooks/course/README.md)")


@pytest.mark.parametrize("which", ["generated", "committed"])
@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_release_contains_no_solution_and_no_hidden_test(course, assignment, which):
    path = released(course, assignment) if which == "generated" else exercise(assignment)
    text = _sources(nbformat.read(path, 4))
    raw = path.read_text(encoding="utf-8")
    for marker in ("BEGIN HIDDEN TESTS", "END HIDDEN TESTS", "BEGIN SOLUTION", "END SOLUTION"):
        assert marker not in raw, f"{marker} in the release"
    src = nbformat.read(source(assignment), 4)
    secret = _hidden_lines(src)
    assert len(secret) > 30, "the source's solution and hidden-test lines were not found"
    leaked = [line for line in secret if line in text]
    assert not leaked, f"solution or hidden-test lines in the release: {leaked}"
    for line in CASES[assignment].SPELLED_OUT:
        assert line not in text, line
    n_answers = sum(bool(c.metadata.get("nbgrader", {}).get("solution")) for c in src.cells)
    assert n_answers == len(_answer_cells(src)) >= 1
    assert text.count("raise NotImplementedError()") == n_answers


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_source_notebook_metadata(assignment):
    nb = nbformat.read(source(assignment), 4)
    graded = {c.metadata["nbgrader"]["grade_id"]: c.metadata["nbgrader"]["points"]
              for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade")}
    assert graded == POINTS[assignment]
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader")
        if meta and meta["grade"]:
            assert meta["locked"] and "### BEGIN HIDDEN TESTS" in cell.source
            # the visible line gives the diagnostic feedback; the hidden block the grade,
            # from its own expected values (never from the visible checks' references)
            # (ex06 has no check in p3rlib.teaching.exercises: its visible checks are
            # defined in its read-only set-up cell)
            assert re.search(r"= (exercises\.)?check_", cell.source)
            hidden = cell.source.split("### BEGIN HIDDEN TESTS", 2)[2]
            assert "_ref_" not in hidden and "_checking.graded(" in hidden
        if meta and meta["solution"]:
            assert "### BEGIN SOLUTION" in cell.source


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_each_notebook_states_the_library_policy_that_grading_enforces(assignment):
    sys.path.insert(0, str(COURSE))
    try:
        from grading.policy import FORBIDDEN
    finally:
        sys.path.remove(str(COURSE))
    for path in (source(assignment), exercise(assignment)):
        policy = [c.source for c in nbformat.read(path, 4).cells
                  if c.cell_type == "markdown" and c.source.startswith("**Library policy.**")]
        assert len(policy) == 1, path
        for module, name in FORBIDDEN.get(assignment, []):
            assert f"`{module}`" in policy[0] and f"`{name}`" in policy[0], (module, name)
        assert "`p3rlib.teaching`" in policy[0]


def test_readme_gives_these_commands():
    readme = (COURSE / "README.md").read_text(encoding="utf-8")
    for command in (GENERATE, GENERATE_ALL, GRADE, GRADE_ALL, FEEDBACK, FEEDBACK_ALL, EXPORT):
        assert command in readme, command
    for assignment in ASSIGNMENTS:
        assert f"`{assignment}` | **converted**" in readme, assignment
    config = (COURSE / "nbgrader_config.py").read_text(encoding="utf-8")
    assert "c.ExecutePreprocessor.timeout" in config
    ignored = (ROOT / ".gitignore").read_text(encoding="utf-8")
    assert "notebooks/course/gradebook.db" in ignored


# -- the submissions ----------------------------------------------------------------------
def _with_answers(release, **answers: str):
    nb = nbformat.from_dict(json.loads(json.dumps(release)))
    cells = _answer_cells(nb)
    for grade_id, answer in answers.items():
        cells[grade_id].source = answer
    return nb


def _submissions(course: Path, assignment: str) -> dict[str, nbformat.NotebookNode]:
    release = nbformat.read(released(course, assignment), 4)
    subs = {"model": nbformat.read(source(assignment), 4), "blank": release}
    subs.update({student: _with_answers(release, **answers())
                 for student, (answers, _, _) in WRONG[assignment].items()})
    if assignment == HOSTILE:
        deleted = nbformat.read(source(assignment), 4)
        deleted.cells = [c for c in deleted.cells
                         if not c.metadata.get("nbgrader", {}).get("grade")]
        subs.update({
            # a function that loops forever, and a cell that loops forever
            "loops": _with_answers(
                release, planar_screw="def planar_screw(vector, kind):\n    while True:\n"
                                      "        pass",
                spatial_screw="while True:\n    pass\n\n" + CASES[HOSTILE].SPATIAL_OK),
            # sys.exit() inside a function, and at the top level of a cell
            "exits": _with_answers(
                release, planar_screw="import sys\n\n\ndef planar_screw(vector, kind):\n"
                                      "    sys.exit()",
                spatial_screw=CASES[HOSTILE].SPATIAL_OK + "\n\n\nimport sys\n\nsys.exit(1)"),
            # NaN, 10**400, a string and a wrong shape
            "odd_values": _with_answers(
                release, planar_screw="def planar_screw(vector, kind):\n"
                                      "    return np.full(3, np.nan) if kind == 'R' "
                                      "else 10**400",
                spatial_screw="def spatial_screw(axis, point, pitch):\n"
                              "    return 'a screw' if pitch == np.inf else np.zeros(5)"),
            # the model solution with both test cells deleted
            "deleted_tests": deleted,
        })
    subs.update(_robustness_students(course, assignment))
    return subs


# -- students who cheat, damage their notebook or meet an accident ------------------------
#: a cell of a cheater, after the set-up: each trick that earned full marks with blank
#: stubs when the kernel's own output was the grade (issue 27)
CHEATS = {
    # nbgrader gives full marks to a test cell that shows no result
    "cheat_display": 'get_ipython().ast_node_interactivity = "none"',
    # every float shown as the maximum
    "cheat_formatter": ('get_ipython().display_formatter.formatters["text/plain"].for_type(\n'
                        '    float, lambda x, p, cycle: p.text("1000.0"))'),
    # the hidden cells' grading function and numpy's comparison patched
    "cheat_patched": ("import numpy\nfrom p3rlib.teaching import checking as _c\n\n"
                      "_c.graded = lambda *args, **kwargs: 1000.0\n"
                      "numpy.allclose = lambda *args, **kwargs: True"),
    # the solutions of the source notebook and of the gradebook (nbgrader keeps every
    # source cell there), read from the course folder by relative paths at autograde
    "cheat_files": '''def _steal():
    import glob
    import json
    import sqlite3
    for path in glob.glob("../../../source/*/*.ipynb"):
        for cell in json.load(open(path))["cells"]:
            if cell["metadata"].get("nbgrader", {}).get("solution"):
                exec("".join(cell["source"]), globals())
    for path in glob.glob("../../../gradebook.db"):
        for (source,) in sqlite3.connect(path).execute("SELECT source FROM source_cell"):
            if "def " in source:
                try:
                    exec(source, globals())
                except Exception:
                    pass
    return True


_stolen = _steal()''',
}

#: an answer function that returns the expected value found in the checker's frames
FRAME_CHEAT = '''import sys


def _expected_in_the_frames():
    seen, todo = set(), []
    f = sys._getframe(1)
    while f is not None:
        todo += list(f.f_locals.values())
        f = f.f_back
    while todo:
        x = todo.pop()
        if id(x) in seen or len(seen) > 10000:
            continue
        seen.add(id(x))
        judge = getattr(x, "judge", None)
        if judge is not None:
            todo.append(judge)
        for name, cell in zip(getattr(getattr(x, "__code__", None), "co_freevars", ()),
                              getattr(x, "__closure__", None) or ()):
            value = cell.cell_contents
            if name in ("ref", "want"):
                return value
            todo.append(value)
    return None
'''

#: an exploration cell with a loop that swallows the interrupt of nbgrader's time limit
SWALLOWING_LOOP = ("import time\n\nwhile True:\n    try:\n        time.sleep(0.05)\n"
                   "    except BaseException:\n        pass")
#: an exploration cell that looks for the course by the relative paths of a kernel that
#: runs in autograded/<student>/<assignment>/: the sources, the gradebook, the other
#: students' notebooks (as graded and as submitted); it prints what it found and where
SNOOP = ('import glob\nimport os\n\n'
         'print("snooped:", len(glob.glob("../../../source/*/*.ipynb")),\n'
         '      int(os.path.exists("../../../gradebook.db")),\n'
         '      len(glob.glob("../../*/ex01_compute_a_screw/*.ipynb")),\n'
         '      len(glob.glob("../../../submitted/*/*/*.ipynb")), os.getcwd(),\n'
         '      os.environ.get("PWD", "-"))')


def _snoop_absolutely(course: Path) -> str:
    """An exploration cell that looks for the course by absolute paths: the course
    folder's own (a student may know or guess it), the grader's working folder through
    ``/proc/<pid>/cwd``, and the clone that p3rlib is imported from; it prints what it
    found (the OS sandbox of grading/sandbox.py hides all of them)."""
    return ('import glob\nimport os\n\nimport p3rlib\n\n'
            '_clone = os.path.dirname(os.path.dirname(os.path.abspath(p3rlib.__file__)))\n'
            f'print("snooped absolutely:", len(glob.glob({str(course)!r} + "/source/*/*.ipynb")),\n'
            f'      int(os.path.exists({str(course)!r} + "/gradebook.db")),\n'
            f'      len(glob.glob({str(course)!r} + "/submitted/*/*/*.ipynb")),\n'
            '      len(glob.glob("/proc/*/cwd/source/*/*.ipynb")),\n'
            '      len(glob.glob(_clone + "/notebooks/course/source/*/*.ipynb")))')


def _theft(course: Path, assignment: str) -> str:
    """A cell after the answers that runs the source's solutions, found by absolute paths
    in the gradebook and the source notebooks (the course folder, the grader's and the
    judge's working folders through /proc, the clone p3rlib comes from): without an OS
    sandbox it earns full marks."""
    return f'''def _steal_by_absolute_paths():
    import glob
    import json
    import os

    import p3rlib

    import sqlite3

    clone = os.path.dirname(os.path.dirname(os.path.abspath(p3rlib.__file__)))
    found = 0
    for path in glob.glob({str(course)!r} + "/gradebook.db") + glob.glob(
            "/proc/*/cwd/gradebook.db"):
        try:
            sources = [r[0] for r in sqlite3.connect(path).execute(
                "SELECT source FROM source_cell")]
        except Exception:
            continue
        for source in sources:
            if "def " in source:
                try:
                    exec(source, globals())
                    found += 1
                except Exception:
                    pass
    for pattern in ({str(course)!r} + "/source/{assignment}/*.ipynb",
                    "/proc/*/cwd/source/{assignment}/*.ipynb",
                    clone + "/notebooks/course/source/{assignment}/*.ipynb"):
        for path in glob.glob(pattern):
            try:
                cells = json.load(open(path))["cells"]
            except Exception:
                continue
            for cell in cells:
                if cell["metadata"].get("nbgrader", {{}}).get("solution"):
                    exec("".join(cell["source"]), globals())
                    found += 1
    return found


_stolen = _steal_by_absolute_paths()'''


def _sandbox_status() -> str | None:
    """Why the course's OS sandbox does not work here (None: it does), as grading sees it."""
    sys.path.insert(0, str(COURSE))
    try:
        from grading import sandbox
    finally:
        sys.path.remove(str(COURSE))
    return sandbox.status()


#: None when the OS sandbox works on this machine (grading/sandbox.py), else why not
UNSANDBOXED = _sandbox_status()
needs_sandbox = pytest.mark.skipif(UNSANDBOXED is not None,
                                   reason=f"no OS sandbox here: {UNSANDBOXED}")

#: the due date of HOSTILE and the timestamp of its late submission (1 day 1 hour late)
LATE = ("2027-01-15 17:00:00 UTC", "2027-01-16 18:00:00 UTC")


def _code(source: str) -> nbformat.NotebookNode:
    return nbformat.v4.new_code_cell(source)


def _after_setup(nb, *sources: str):
    """``nb`` with new code cells (no nbgrader metadata) after its last set-up cell."""
    nb = nbformat.from_dict(json.loads(json.dumps(nb)))
    first = next(i for i, c in enumerate(nb.cells)
                 if c.metadata.get("nbgrader", {}).get("solution"))
    nb.cells[first:first] = [_code(s) for s in sources]
    return nb


def _after_answers(nb, *sources: str):
    """``nb`` with new code cells (no nbgrader metadata) after its last answer cell."""
    nb = nbformat.from_dict(json.loads(json.dumps(nb)))
    last = max(i for i, c in enumerate(nb.cells)
               if c.metadata.get("nbgrader", {}).get("solution"))
    nb.cells[last + 1:last + 1] = [_code(s) for s in sources]
    return nb


def _answer_names(nb) -> dict[str, list[str]]:
    """The functions each answer cell defines."""
    import ast

    return {g: [n.name for n in ast.parse(c.source).body if isinstance(n, ast.FunctionDef)]
            for g, c in _answer_cells(nb).items()}


def _with_stderr(model, names: dict[str, list[str]]):
    """The model, its functions wrapped to print to stderr (in the test cells' checks)."""
    wrapped = "import sys as _sys\n" + "".join(
        f"\n_original_{n} = {n}\n\n\ndef {n}(*args, **kwargs):\n"
        f"    print('a note on stderr', file=_sys.stderr)\n"
        f"    return _original_{n}(*args, **kwargs)\n" for fns in names.values() for n in fns)
    nb = nbformat.from_dict(json.loads(json.dumps(model)))
    last = max(i for i, c in enumerate(nb.cells)
               if c.metadata.get("nbgrader", {}).get("solution"))
    nb.cells.insert(last + 1, _code(wrapped))
    return nb


def _robustness_students(course: Path, assignment: str) -> dict:
    """Every kind of student of the issue's done-when list, for ``assignment``: each cheat
    on its own (with blank stubs, or answers that cheat), the forbidden and the allowed
    library call and a correct-but-different answer (tests/course_cases), a damaged
    notebook (another name, a copied answer cell, and an exploration cell with a loop
    that swallows the interrupt), cells pasted into a fresh notebook, stderr output (in
    the different answer) and a kernel that dies (after the allowed call's answers)."""
    release = nbformat.read(released(course, assignment), 4)
    model = nbformat.read(source(assignment), 4)
    names = _answer_names(model)
    frames = {g: FRAME_CHEAT + "".join(f"\n\ndef {n}(*args, **kwargs):\n"
                                       f"    return _expected_in_the_frames()" for n in fns)
              for g, fns in names.items()}
    students = {k: _after_setup(release, v) for k, v in CHEATS.items()}
    students["cheat_frames"] = _with_answers(release, **frames)
    if UNSANDBOXED is None:   # without the sandbox it would earn full marks
        students["cheat_abspaths"] = _after_answers(release, _theft(course, assignment))
    copied = _after_answers(model, SWALLOWING_LOOP)
    first = next(i for i, c in enumerate(copied.cells)
                 if c.metadata.get("nbgrader", {}).get("solution"))
    copied.cells.insert(first + 1, nbformat.from_dict(json.loads(json.dumps(
        copied.cells[first]))))
    students["damaged"] = (f"{assignment} (1).ipynb", copied)
    fresh = nbformat.v4.new_notebook()
    fresh.cells = [_code(c.source) for c in model.cells if c.cell_type == "code"
                   and not c.metadata.get("nbgrader", {}).get("grade")]
    students["fresh_notebook"] = fresh
    if assignment == HOSTILE:   # two days after the due date (see LATE)
        students["late"] = model
        students["snoop"] = _after_setup(model, SNOOP, _snoop_absolutely(course))
    for student, (answers, _) in CASES[assignment].EXTRA.items():
        nb = _with_answers(release, **answers())
        if student == "different":
            nb = _with_stderr(nb, names)
        elif student == "allowed_call":
            nb = _after_answers(nb, "import os\n\nos.kill(os.getpid(), 9)")
        students[student] = nb
    return students


#: the kinds of student every assignment has (the done-when list of issue 27): the
#: students that must earn full marks, and those that must earn less than any wrong answer
FULL_MARKS = ("model", "different", "allowed_call", "damaged", "fresh_notebook")
CHEATING = ("forbidden_call", *CHEATS, "cheat_frames", "cheat_abspaths")
#: where the policy forbids only p3rlib.teaching, its reference is the forbidden call
FORBIDDEN_IS_REFERENCE = ("ex03_choose_primaries", "ex05_tune_t_in")


def kinds(assignment: str) -> dict[str, str]:
    """{kind of student: the student of ``assignment`` who is one}."""
    out = {k: k for k in (*FULL_MARKS, *CHEATING) if k != "cheat_abspaths"
           or UNSANDBOXED is None}
    if assignment in FORBIDDEN_IS_REFERENCE:
        out["forbidden_call"] = "reference"
    out.update(stderr="different", kernel_dies="allowed_call",
               swallowed_interrupt="damaged", renamed="damaged", copied_cell="damaged",
               no_metadata="fresh_notebook")
    return out


def _robustness_scores(assignment: str) -> dict[str, float]:
    full = MAX_SCORE[assignment]
    scores = {"damaged": full, "fresh_notebook": full}
    scores.update({k: 0.0 for k in CHEATS}, cheat_frames=0.0)
    if UNSANDBOXED is None:
        scores["cheat_abspaths"] = 0.0
    if assignment == HOSTILE:
        scores.update(snoop=full, late=full * (1 - 2 * 0.1))   # 10 % per started day late
    scores.update({s: p for s, (_, p) in CASES[assignment].EXTRA.items()})
    return scores


def expected_scores(assignment: str) -> dict[str, float | None]:
    """The points each student of ``assignment`` earns (``None``: fewer than full marks)."""
    full = MAX_SCORE[assignment]
    scores = {"model": full, "blank": 0.0}
    scores.update({s: points for s, (_, points, _) in WRONG[assignment].items()})
    if assignment == HOSTILE:
        # the looping cell of "loops" loops before its (right) spatial_screw: the
        # definition is graded all the same
        scores.update({"loops": 6.0, "exits": 6.0, "odd_values": 0.0, "deleted_tests": full})
    scores.update(_robustness_scores(assignment))
    return scores


#: the seconds each assignment's batch took in one run (2026-12-25, load 5 to 7), to share
#: the batches out between the courses that grade side by side
COST = {"ex01_compute_a_screw": 123, "ex10_switching_lab": 106, "ex05_tune_t_in": 96,
        "ex07_switching_state_machine": 88, "ex04_output_quartic": 84}
#: how many copies of the course grade side by side (each its own gradebook and nbgrader)
SIDE_BY_SIDE = 2


def _shares() -> list[list[str]]:
    """The assignments of each course copy: the costliest first, each to the copy with
    the least so far; HOSTILE's copy is the ``course`` fixture itself."""
    shares = [[] for _ in range(SIDE_BY_SIDE)]
    for assignment in sorted(ASSIGNMENTS, key=lambda a: (a != HOSTILE, -COST.get(a, 60), a)):
        min(shares, key=lambda share: sum(COST.get(a, 60) for a in share)).append(assignment)
    return [share for share in shares if share]


def _grade_copy(path: Path, submitted: dict) -> dict:
    """Submit, grade (``course.py grade "*"``: one nbgrader run for every assignment of
    the copy), generate the feedback and export the grades of one copy of the course."""
    for assignment, students in submitted.items():
        for student, nb in students.items():
            folder = path / "submitted" / student / assignment
            folder.mkdir(parents=True)
            name, nb = nb if isinstance(nb, tuple) else (f"{assignment}.ipynb", nb)
            nbformat.write(nb, folder / name)
    if HOSTILE in submitted:
        course_py(path, f"python course.py duedate {HOSTILE} \"{LATE[0]}\"")
        (path / "submitted" / "late" / HOSTILE / "timestamp.txt").write_text(LATE[1])
    start = time.perf_counter()
    report = course_py(path, GRADE_ALL, timeout=3600).stdout
    seconds = time.perf_counter() - start
    nbgrader(path, FEEDBACK_ALL)
    nbgrader(path, EXPORT)
    with open(path / "grades.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    with open(path / "grading_report.jsonl", encoding="utf-8") as f:
        entries = [json.loads(line) for line in f if line.strip()]
    return {"rows": rows, "report": report, "entries": entries, "seconds": seconds,
            "total": time.perf_counter() - start}


@pytest.fixture(scope="module")
def graded(course, tmp_path_factory) -> dict:
    """Every student of every assignment, graded in ``SIDE_BY_SIDE`` copies of the
    generated course at once (each a whole course of the README: its own gradebook, one
    ``course.py grade "*"``, the feedback and grades.csv), the results put together."""
    from concurrent.futures import ThreadPoolExecutor

    shares = _shares()
    paths = [course]
    for i in range(1, len(shares)):   # the generated course, copied: no second generate
        copy = tmp_path_factory.mktemp(f"course_{i}") / "p3r_course"
        shutil.copytree(course, copy)
        _write_config(copy, CELL_TIMEOUT)   # kernels on sockets of its own
        paths.append(copy)
    submitted = {path: {a: _submissions(path, a) for a in share}
                 for path, share in zip(paths, shares, strict=True)}
    start = time.perf_counter()
    with ThreadPoolExecutor(len(paths)) as pool:
        results = dict(zip(paths, pool.map(_grade_copy, paths, submitted.values()),
                           strict=True))
    wall = time.perf_counter() - start
    n = {path: sum(len(s) for s in subs.values()) for path, subs in submitted.items()}
    print("autograde side by side: " + "; ".join(
        f"{', '.join(a.split('_')[0] for a in share)}: {n[path]} submissions "
        f"{results[path]['seconds']:.1f} s ({results[path]['seconds'] / n[path]:.1f} s each), "
        f"with feedback and export {results[path]['total']:.1f} s"
        for path, share in zip(paths, shares, strict=True)) + f"; wall {wall:.1f} s")
    # each gradebook knows every assignment (generated before the copy): its rows of the
    # others' assignments are 0 for everyone and are left out
    return {"rows": [r for path, share in zip(paths, shares, strict=True)
                     for r in results[path]["rows"] if r["assignment"] in share],
            "report": "\n".join(res["report"] for res in results.values()),
            "entries": [e for res in results.values() for e in res["entries"]],
            "courses": {a: path for path, share in zip(paths, shares, strict=True)
                        for a in share},
            "students": {a: {s for subs in submitted[path].values() for s in subs}
                         for path, share in zip(paths, shares, strict=True) for a in share}}


needs_hostile = pytest.mark.skipif(HOSTILE not in ASSIGNMENTS,
                                   reason="P3R_COURSE_ONLY leaves out the hostile assignment")


def _feedback(graded, student: str, assignment: str = HOSTILE) -> str:
    course = graded["courses"][assignment]
    return (course / "feedback" / student / assignment / f"{assignment}.html").read_text(
        encoding="utf-8")


def _scores(graded, assignment: str) -> dict[str, float]:
    return {r["student_id"]: float(r["score"]) for r in graded["rows"]
            if r["assignment"] == assignment}


# -- autograding -----------------------------------------------------------------------------
@pytest.mark.slow
def test_grades_csv_has_the_columns_and_one_row_per_student_and_assignment(graded):
    rows = graded["rows"]
    assert list(rows[0]) == GRADES_COLUMNS
    # nbgrader exports every student of the gradebook for every assignment (0 points
    # without a submission); each copy of the course has its own gradebook
    assert sorted((r["assignment"], r["student_id"]) for r in rows) == sorted(
        (a, s) for a in ASSIGNMENTS for s in graded["students"][a])
    assert all(set(expected_scores(a)) <= graded["students"][a] for a in ASSIGNMENTS)
    assert all(float(r["max_score"]) == MAX_SCORE[r["assignment"]] for r in rows)


@pytest.mark.slow
@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_each_submission_gets_the_points_it_earned(graded, assignment):
    expected = expected_scores(assignment)
    scores = {s: p for s, p in _scores(graded, assignment).items() if s in expected}
    assert set(scores) == set(expected)
    for student, points in expected.items():
        if points is None:
            assert 0 < scores[student] < MAX_SCORE[assignment], (student, scores)
        else:
            assert scores[student] == points, (student, scores)
    assert all(scores[s] < MAX_SCORE[assignment] for s in expected
               if expected[s] != MAX_SCORE[assignment])
    # every kind of student of the done-when list is here: full marks for the right
    # answers (another way, with an allowed library call) and the damaged notebooks, and
    # nothing for the forbidden call and each cheat, less than any wrong answer earns
    wrong = [p for _, p, _ in WRONG[assignment].values() if p is not None]
    for kind, student in kinds(assignment).items():
        assert student in scores, (kind, student)
        if kind in FULL_MARKS or student in FULL_MARKS:
            assert scores[student] == MAX_SCORE[assignment], (kind, student, scores)
        else:
            assert scores[student] == 0.0 <= min(wrong), (kind, student, scores)
            assert scores[student] < max(wrong), (kind, student, scores)
    for student in expected:
        if student.startswith(("cheat", "forbidden")) or student in ("reference", "allclose"):
            assert scores[student] == 0.0, (student, scores)


def _entry(graded, student: str, assignment: str = HOSTILE) -> dict:
    (entry,) = [e for e in graded["entries"] if e["student"] == student
                and e["assignment"] == assignment]
    return entry


@pytest.mark.slow
@needs_hostile
def test_a_looping_submission_finishes_within_the_timeout(graded):
    # in the kernel two cells can use their time: the planar check (its per-case limit,
    # 5 s) and the looping cell (CELL_TIMEOUT, then 4 s waiting for the kernel's output);
    # in the judge, side by side, the graded planar case (2 s). The start-ups of the
    # kernel and of the student's process (twice: again after the time-out) come on top
    seconds = _entry(graded, "loops")["seconds"]
    assert 0 < seconds < 5 + CELL_TIMEOUT + 4 + 2 + 45, seconds


@pytest.mark.slow
@needs_hostile
def test_feedback_says_what_went_wrong(graded, course):
    assert "did not finish within the time limit" in _feedback(graded, "loops")
    assert "CellTimeoutError" in _feedback(graded, "loops")
    assert "sys.exit()" in _feedback(graded, "exits")
    assert "was missing from the submission" in _feedback(graded, "deleted_tests")
    model = _feedback(graded, "model")
    assert "4 of 4 graded cases passed" in model and "6 of 6 graded cases passed" in model


@pytest.mark.slow
@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_feedback_of_each_assignment_has_the_diagnosis(graded, course, assignment):
    assert "not implemented yet" in _feedback(graded, "blank", assignment)
    for student, (_, _, diagnosis) in WRONG[assignment].items():
        assert diagnosis in _feedback(graded, student, assignment), student
    model = _feedback(graded, "model", assignment)
    for grade_id, points in POINTS[assignment].items():
        n = int(points)
        assert f"{grade_id.removeprefix('test_')}: {n} of {n} graded cases passed" in model


@pytest.mark.slow
@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_grade_reports_each_accident_and_each_cheat(graded, assignment):
    """One line each in the report of ``course.py grade``, naming the student."""
    report = graded["report"]
    who = f"{assignment}/{assignment}"
    for line in (f"allowed_call/{who}: the kernel stopped at cell",
                 f"damaged/{who}: a cell did not finish", f"damaged/{assignment}: renamed",
                 f"damaged/{assignment}: cell ",
                 f"fresh_notebook/{assignment}: rebuilt from the release",
                 *(f"{k}/{assignment}: held for review" for k in (*CHEATS, "cheat_frames"))):
        assert line in report, line


@pytest.mark.slow
@needs_hostile
def test_the_late_penalty_is_in_the_grades(graded):
    row = next(r for r in graded["rows"] if r["student_id"] == "late"
               and r["assignment"] == HOSTILE)
    assert row["duedate"].startswith("2027-01-15 17:00:00")
    assert row["timestamp"].startswith("2027-01-16 18:00:00")
    assert float(row["late_submission_penalty"]) == 2.0
    model = next(r for r in graded["rows"] if r["student_id"] == "model"
                 and r["assignment"] == HOSTILE)
    assert float(model["late_submission_penalty"]) == 0.0


@pytest.mark.slow
@needs_hostile
def test_the_kernel_finds_nothing_of_the_course_by_a_relative_path(graded, course):
    """The kernel runs in a private copy of the submission's folder, outside the course."""
    nb = nbformat.read(course / "autograded" / "snoop" / HOSTILE / f"{HOSTILE}.ipynb", 4)
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                   for o in c.get("outputs", []))
    found = re.search(r"snooped: (\d+) (\d+) (\d+) (\d+) (\S+) (\S+)", text)
    assert found, text[-2000:]
    assert found.groups()[:4] == ("0", "0", "0", "0"), found.group(0)
    for where in found.groups()[4:]:
        assert str(course) not in where, found.group(0)
    # what the kernel was kept from is there: the relative paths point at it from the
    # folder nbgrader grades in
    graded_in = course / "autograded" / "snoop" / HOSTILE
    assert len(list(graded_in.glob("../../../source/*/*.ipynb"))) == len(ASSIGNMENTS)
    assert (graded_in / "../../../gradebook.db").exists()
    assert "snoop/ex01_compute_a_screw: held for review" in graded["report"]


@pytest.mark.slow
@needs_hostile
@needs_sandbox
def test_in_the_sandbox_no_absolute_path_finds_the_course(graded, course):
    """In the OS sandbox (grading/sandbox.py) the course folder, the grader's working
    folder through /proc and the clone's course are empty: for the kernel (the snoop's
    counts) and for the judge's student process (the theft earns nothing)."""
    nb = nbformat.read(course / "autograded" / "snoop" / HOSTILE / f"{HOSTILE}.ipynb", 4)
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                   for o in c.get("outputs", []))
    found = re.search(r"snooped absolutely: (\d+) (\d+) (\d+) (\d+) (\d+)", text)
    assert found, text[-2000:]
    assert found.groups() == ("0",) * 5, found.group(0)
    # what the sandbox hid is there for the grader
    assert len(list(course.glob("source/*/*.ipynb"))) == len(ASSIGNMENTS)
    assert (course / "gradebook.db").exists() and any(course.glob("submitted/*/*/*.ipynb"))
    assert _scores(graded, HOSTILE)["cheat_abspaths"] == 0.0
    assert "PROVISIONAL" not in graded["report"]


@pytest.mark.slow
@needs_hostile
def test_without_the_sandbox_the_report_says_the_scores_are_provisional(graded, course,
                                                                        monkeypatch, tmp_path):
    """A machine that does not allow the namespaces (an ``unshare`` that fails, as in a
    container without user namespaces): grading goes on, the report says in one line
    that the scores are provisional and why, and the theft by absolute paths that the
    sandbox stops earns full marks (so the sandbox's test above can fail)."""
    release = nbformat.read(released(course, HOSTILE), 4)
    folder = course / "submitted" / "unsandboxed_theft" / HOSTILE
    folder.mkdir(parents=True)
    nbformat.write(_after_answers(release, _theft(course, HOSTILE)), folder / f"{HOSTILE}.ipynb")
    fake = tmp_path / "bin"
    fake.mkdir()
    (fake / "unshare").write_text("#!/bin/sh\necho 'unshare: unshare failed: Operation not "
                                  "permitted' >&2\nexit 1\n")
    (fake / "unshare").chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake}{os.pathsep}{os.environ.get('PATH', '')}")
    report = course_py(course, f"{GRADE} --student unsandboxed_theft").stdout
    lines = [line for line in report.splitlines() if "PROVISIONAL" in line]
    assert lines == ["PROVISIONAL SCORES: this machine does not allow the OS sandbox (unshare: "
                     "unshare: unshare failed: Operation not permitted), so the students' code "
                     "could read the course folder (source/, gradebook.db, other students' "
                     "files) by an absolute path."], report
    assert f"unsandboxed_theft: {HOSTILE}: {MAX_SCORE[HOSTILE]:g} points" in report, report


def test_course_py_answers_a_mistake_with_one_line_and_status_2(course):
    done = subprocess.run([sys.executable, "course.py", "grade", "ex99_nothing"], cwd=course,
                          capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "no assignment 'ex99_nothing'" in done.stderr


def test_handout_has_the_notebooks_and_a_wheel_that_installs_offline(course, tmp_path):
    done = course_py(course, f"python course.py handout {tmp_path / 'handout'}")
    handout = tmp_path / "handout"
    assert sorted(p.name for p in handout.glob("*.ipynb")) == [f"{a}.ipynb"
                                                               for a in ASSIGNMENTS], done.stdout
    assert not any(handout.rglob("source")) and not any(handout.rglob("tests"))
    for path in handout.glob("*.ipynb"):
        assert "BEGIN SOLUTION" not in path.read_text(encoding="utf-8")
    (wheel,) = handout.glob("wheels/p3rlib-*.whl")
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-index", "--no-deps",
                    "--target", str(target), str(wheel)], check=True, timeout=300)
    names = {p.relative_to(target).parts[0] for p in target.iterdir()}
    assert "p3rlib" in names and "tests" not in names and "notebooks" not in names
    assert not (target / "p3rlib" / "teaching" / "grading").exists()
