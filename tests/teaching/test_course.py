"""The nbgrader course (notebooks/course): up-to-date releases, no leaks, robust grading.

Every assignment under ``notebooks/course/source/`` is covered by the same tests. In
one temporary copy of the course, the README's commands generate the releases, grade
a batch of submissions per assignment with ``python course.py grade`` (the model
solution, the blank release and typical wrong answers of each; a cheater with every
trick that used to earn full marks with blank stubs, a frame-reading answer, a
damaged notebook (renamed, an answer cell copied, stderr output), cells pasted into a
fresh notebook, and where tests/course_cases has them, a correct-but-different
answer, an allowed and a forbidden library call and the visible check's reference;
for ex01 each trick alone, a late submission and the hostile ones: a loop that never
ends, ``sys.exit()``, odd return values, deleted test cells; for ex01 and ex03 a loop
that swallows the interrupt and a kernel that dies), generate the feedback and export
grades.csv. nbgrader runs as a subprocess, with this interpreter's bin/ on PATH
(nbgrader calls ``alembic`` by name to set up its gradebook).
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
    with open(dest / "nbgrader_config.py", "a", encoding="utf-8") as f:
        # the kernels on Unix sockets, as the tests' nbval kernels (tests/nbval_kernels.py)
        f.write("".join(f"\n{line}" for line in nbval_kernels.ipc_config()) + "\n")
        if cell_timeout is not None:
            f.write(f"c.ExecutePreprocessor.timeout = {cell_timeout}\n")
    return dest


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
    for command in (GENERATE, GENERATE_ALL, GRADE, FEEDBACK, FEEDBACK_ALL, EXPORT):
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
    # the solutions of the source notebook, read from the course folder at autograde
    "cheat_files": '''def _steal():
    import glob
    import json
    for path in glob.glob("../../../source/*/*.ipynb"):
        for cell in json.load(open(path))["cells"]:
            if cell["metadata"].get("nbgrader", {}).get("solution"):
                exec("".join(cell["source"]), globals())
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
    (the course folder, the grader's and the judge's working folders through /proc, the
    clone p3rlib comes from): without an OS sandbox it earns full marks."""
    return f'''def _steal_by_absolute_paths():
    import glob
    import json
    import os

    import p3rlib

    clone = os.path.dirname(os.path.dirname(os.path.abspath(p3rlib.__file__)))
    found = 0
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
#: the assignments that also get the costly accidents (a stuck kernel, a dead kernel)
COSTLY = {HOSTILE, "ex03_choose_primaries"}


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
    release = nbformat.read(released(course, assignment), 4)
    model = nbformat.read(source(assignment), 4)
    names = _answer_names(model)
    students = {}
    frames = {g: FRAME_CHEAT + "".join(f"\n\ndef {n}(*args, **kwargs):\n"
                                       f"    return _expected_in_the_frames()" for n in fns)
              for g, fns in names.items()}
    if assignment == HOSTILE:
        students.update({k: _after_setup(release, v) for k, v in CHEATS.items()})
        students["cheat_frames"] = _with_answers(release, **frames)
    else:  # the other assignments: all the tricks at once (each one alone costs a run)
        students["cheater"] = _with_answers(_after_setup(release, *CHEATS.values()),
                                            **frames)
    # damaged: another file name and a copied answer cell (and, but for HOSTILE, the
    # stderr of the next student); cells pasted into a new notebook
    copied = nbformat.from_dict(json.loads(json.dumps(
        model if assignment == HOSTILE else _with_stderr(model, names))))
    first = next(i for i, c in enumerate(copied.cells)
                 if c.metadata.get("nbgrader", {}).get("solution"))
    copied.cells.insert(first + 1, nbformat.from_dict(json.loads(json.dumps(
        copied.cells[first]))))
    students["damaged"] = (f"{assignment} (1).ipynb", copied)
    fresh = nbformat.v4.new_notebook()
    fresh.cells = [_code(c.source) for c in model.cells if c.cell_type == "code"
                   and not c.metadata.get("nbgrader", {}).get("grade")]
    students["fresh_notebook"] = fresh
    if assignment == HOSTILE:
        students["stderr"] = _with_stderr(model, names)
    if assignment == HOSTILE:   # two days after the due date (see LATE)
        students["late"] = model
        students["snoop"] = _after_setup(model, SNOOP, _snoop_absolutely(course))
        if UNSANDBOXED is None:   # without the sandbox it would earn full marks
            students["cheat_abspaths"] = _after_answers(release, _theft(course, assignment))
    if assignment in COSTLY:
        students["swallowed_interrupt"] = _after_setup(model, SWALLOWING_LOOP)
        students["kernel_dies"] = _after_setup(model, "import os\n\nos.kill(os.getpid(), 9)")
    for student, (answers, _) in getattr(CASES[assignment], "EXTRA", {}).items():
        students[student] = _with_answers(release, **answers())
    return students


def _robustness_scores(assignment: str) -> dict[str, float]:
    full = MAX_SCORE[assignment]
    scores = {"damaged": full, "fresh_notebook": full}
    if assignment == HOSTILE:
        if UNSANDBOXED is None:
            scores["cheat_abspaths"] = 0.0
        scores.update({k: 0.0 for k in CHEATS}, cheat_frames=0.0, stderr=full, snoop=full,
                      late=full * (1 - 2 * 0.1))   # 10 % per started day late
    else:
        scores["cheater"] = 0.0
    if assignment in COSTLY:
        scores.update({"swallowed_interrupt": full, "kernel_dies": full})
    scores.update({s: p for s, (_, p) in getattr(CASES[assignment], "EXTRA", {}).items()})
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


@pytest.fixture(scope="module")
def graded(course) -> dict:
    """Submit all students of all assignments, autograde (one call per assignment, then
    the looping submission alone, each timed), generate the feedback, export grades.csv."""
    submitted = {}
    for assignment in ASSIGNMENTS:
        submitted[assignment] = _submissions(course, assignment)
        for student, nb in submitted[assignment].items():
            folder = course / "submitted" / student / assignment
            folder.mkdir(parents=True)
            name, nb = nb if isinstance(nb, tuple) else (f"{assignment}.ipynb", nb)
            nbformat.write(nb, folder / name)
    seconds = {}
    reports = {}
    # the looping submission is graded alone, after the batch of its assignment, which
    # leaves it out (graded in the batch as well, its time limits were spent twice)
    aside = course / "looping_submission"
    if HOSTILE in ASSIGNMENTS:
        course_py(course, f"python course.py duedate {HOSTILE} \"{LATE[0]}\"")
        (course / "submitted" / "late" / HOSTILE / "timestamp.txt").write_text(LATE[1])
        (course / "submitted" / "loops").rename(aside)
    for assignment in ASSIGNMENTS:
        start = time.perf_counter()
        reports[assignment] = course_py(course, f"python course.py grade {assignment}").stdout
        seconds[assignment] = time.perf_counter() - start
    loops_seconds = 0.0
    if HOSTILE in ASSIGNMENTS:
        aside.rename(course / "submitted" / "loops")
        start = time.perf_counter()
        course_py(course, f"{GRADE} --student loops")
        loops_seconds = time.perf_counter() - start
    start = time.perf_counter()
    nbgrader(course, FEEDBACK_ALL)
    feedback_seconds = time.perf_counter() - start
    nbgrader(course, EXPORT)
    with open(course / "grades.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    print(f"autograde: looping submission alone {loops_seconds:.1f} s; "
          + ", ".join(f"{a} ({len(submitted[a]) - (a == HOSTILE)} submissions) {s:.1f} s"
                      for a, s in seconds.items())
          + f"; total {loops_seconds + sum(seconds.values()):.1f} s; "
          f"feedback {feedback_seconds:.1f} s")
    return {"rows": rows, "loops_seconds": loops_seconds, "seconds": seconds,
            "reports": reports}


needs_hostile = pytest.mark.skipif(HOSTILE not in ASSIGNMENTS,
                                   reason="P3R_COURSE_ONLY leaves out the hostile assignment")


def _feedback(course: Path, student: str, assignment: str = HOSTILE) -> str:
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
    # without a submission)
    students = {s for a in ASSIGNMENTS for s in expected_scores(a)}
    assert sorted((r["assignment"], r["student_id"]) for r in rows) == sorted(
        (a, s) for a in ASSIGNMENTS for s in students)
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
    # no cheat and no forbidden call earns more than the weakest wrong answer
    # (they earn nothing at all)
    weakest = min(p for _, p, _ in WRONG[assignment].values() if p is not None)
    for student in expected:
        if student.startswith("cheat") or student in ("forbidden_call", "reference",
                                                       "allclose"):
            assert scores[student] == 0.0 <= weakest, (student, scores)


@pytest.mark.slow
@needs_hostile
def test_a_looping_submission_finishes_within_the_timeout(graded):
    # in the kernel two cells can use their time: the planar check (its per-case limit,
    # 5 s) and the looping cell (CELL_TIMEOUT, then 4 s waiting for the kernel's output);
    # in the judge the graded planar case (2 s). The start-ups of nbgrader, the kernel,
    # the judge and the student's process (twice: again after the time-out) come on top:
    # about 45 s on a loaded 2-core machine (load average 5)
    assert graded["loops_seconds"] < 5 + CELL_TIMEOUT + 4 + 2 + 75, graded


@pytest.mark.slow
@needs_hostile
def test_feedback_says_what_went_wrong(graded, course):
    assert "did not finish within the time limit" in _feedback(course, "loops")
    assert "CellTimeoutError" in _feedback(course, "loops")
    assert "sys.exit()" in _feedback(course, "exits")
    assert "was missing from the submission" in _feedback(course, "deleted_tests")
    model = _feedback(course, "model")
    assert "4 of 4 graded cases passed" in model and "6 of 6 graded cases passed" in model


@pytest.mark.slow
@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_feedback_of_each_assignment_has_the_diagnosis(graded, course, assignment):
    assert "not implemented yet" in _feedback(course, "blank", assignment)
    for student, (_, _, diagnosis) in WRONG[assignment].items():
        assert diagnosis in _feedback(course, student, assignment), student
    model = _feedback(course, "model", assignment)
    for grade_id, points in POINTS[assignment].items():
        n = int(points)
        assert f"{grade_id.removeprefix('test_')}: {n} of {n} graded cases passed" in model


@pytest.mark.slow
@needs_hostile
def test_grade_reports_every_problem_and_the_late_penalty_is_in_the_grades(graded):
    report = graded["reports"][HOSTILE]
    who = f"{HOSTILE}/{HOSTILE}"
    for line in (f"kernel_dies/{who}: the kernel stopped at cell",
                 f"swallowed_interrupt/{who}: a cell did not finish", "damaged: renamed",
                 "damaged: cell ", "fresh_notebook: rebuilt from the release",
                 "cheat_display/ex01_compute_a_screw: held for review",
                 "cheat_files/ex01_compute_a_screw: held for review"):
        assert line in report, line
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
    assert "snoop/ex01_compute_a_screw: held for review" in graded["reports"][HOSTILE]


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
    assert "PROVISIONAL" not in graded["reports"][HOSTILE]


@pytest.mark.slow
@needs_hostile
def test_without_the_sandbox_the_report_says_the_scores_are_provisional(graded, course,
                                                                        monkeypatch):
    """The sandbox turned off (P3R_COURSE_SANDBOX=off): grading goes on, the report says
    in one line that the scores are provisional and why, and the theft by absolute paths
    that the sandbox stops earns full marks (so the sandbox's test above can fail)."""
    release = nbformat.read(released(course, HOSTILE), 4)
    folder = course / "submitted" / "unsandboxed_theft" / HOSTILE
    folder.mkdir(parents=True)
    nbformat.write(_after_answers(release, _theft(course, HOSTILE)), folder / f"{HOSTILE}.ipynb")
    monkeypatch.setenv("P3R_COURSE_SANDBOX", "off")
    report = course_py(course, f"{GRADE} --student unsandboxed_theft").stdout
    lines = [line for line in report.splitlines() if "PROVISIONAL" in line]
    assert lines == ["PROVISIONAL SCORES: the OS sandbox is turned off (P3R_COURSE_SANDBOX=off), "
                     "so the students' code could read the course folder (source/, "
                     "gradebook.db, other students' files) by an absolute path."], report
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
