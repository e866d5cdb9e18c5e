"""The nbgrader course (notebooks/course): an up-to-date release, no leaks, robust grading.

In a temporary copy of the course, the README's commands generate the release,
autograde a batch of submissions (the model solution, the blank release, typical
wrong answers and hostile ones), generate the feedback and export grades.csv.
nbgrader runs as a subprocess, with this interpreter's bin/ on PATH (nbgrader
calls ``alembic`` by name to set up its gradebook).
"""

from __future__ import annotations

import csv
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent
COURSE = ROOT / "notebooks" / "course"
ASSIGNMENT = "ex01_compute_a_screw"
SOURCE = COURSE / "source" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb"
EXERCISE = ROOT / "notebooks" / "exercises" / f"{ASSIGNMENT}.ipynb"
#: the points of ex01: 4 graded cases of planar_screw, 6 of spatial_screw
POINTS = {"test_planar_screw": 4.0, "test_spatial_screw": 6.0}
MAX_SCORE = sum(POINTS.values())
#: the per-cell time limit of the temporary course (the real one has 30 s)
CELL_TIMEOUT = 10
GRADES_COLUMNS = ["assignment", "duedate", "timestamp", "student_id", "last_name",
                  "first_name", "email", "raw_score", "late_submission_penalty", "score",
                  "max_score"]
#: the commands of the README's workflow, in order (test_readme_gives_these_commands)
GENERATE = f"nbgrader generate_assignment {ASSIGNMENT} --force"
AUTOGRADE = f"nbgrader autograde {ASSIGNMENT}"
FEEDBACK = f"nbgrader generate_feedback {ASSIGNMENT}"
EXPORT = "nbgrader export --to grades.csv"

pytestmark = pytest.mark.skipif(shutil.which("nbgrader", path=os.path.dirname(sys.executable))
                                is None, reason="nbgrader is not installed (environment.txt)")


def nbgrader(course: Path, command: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``nbgrader ...`` (a README command) in ``course``; fail with its log on error."""
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    args = [sys.executable, "-m", "nbgrader", *command.split()[1:]]
    done = subprocess.run(args, cwd=course, env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)
    assert done.returncode == 0, f"{command} failed:\n{done.stdout}\n{done.stderr}"
    return done


def copy_course(dest: Path, cell_timeout: int | None = None) -> Path:
    """The course's own files (config, source) in ``dest``, without any nbgrader output."""
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(COURSE / "nbgrader_config.py", dest / "nbgrader_config.py")
    shutil.copytree(COURSE / "source", dest / "source",
                    ignore=shutil.ignore_patterns(".ipynb_checkpoints", "__pycache__"))
    if cell_timeout is not None:
        with open(dest / "nbgrader_config.py", "a", encoding="utf-8") as f:
            f.write(f"\nc.ExecutePreprocessor.timeout = {cell_timeout}\n")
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
    """A temporary copy of the course with its release generated (the README's first step)."""
    path = copy_course(tmp_path_factory.mktemp("course") / "p3r_course", CELL_TIMEOUT)
    nbgrader(path, GENERATE)
    return path


# -- the release ----------------------------------------------------------------------------
def test_committed_exercise_is_the_generated_release(course):
    """notebooks/exercises/ex01 is the release of the source; regenerate it when this fails.

    (cd notebooks/course && nbgrader generate_assignment ex01_compute_a_screw --force
    && cp release/ex01_compute_a_screw/ex01_compute_a_screw.ipynb ../exercises/)
    """
    released = nbformat.read(course / "release" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", 4)
    committed = nbformat.read(EXERCISE, 4)
    assert _comparable(committed) == _comparable(released), (
        "notebooks/exercises/ex01_compute_a_screw.ipynb is out of date with the source in "
        "notebooks/course/source/: regenerate the release (see notebooks/course/README.md)")


@pytest.mark.parametrize("which", ["generated", "committed"])
def test_release_contains_no_solution_and_no_hidden_test(course, which):
    path = (course / "release" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb" if which == "generated"
            else EXERCISE)
    text = _sources(nbformat.read(path, 4))
    raw = path.read_text(encoding="utf-8")
    for marker in ("BEGIN HIDDEN TESTS", "END HIDDEN TESTS", "BEGIN SOLUTION", "END SOLUTION"):
        assert marker not in raw, f"{marker} in the release"
    secret = _hidden_lines(nbformat.read(SOURCE, 4))
    assert len(secret) > 30, "the source's solution and hidden-test lines were not found"
    leaked = [line for line in secret if line in text]
    assert not leaked, f"solution or hidden-test lines in the release: {leaked}"
    # the distinctive lines of the model answers, spelled out
    for line in ("np.cross(s0, s)", "math.hypot(x, y)", "np.array([1.0, y, -x])",
                 "_graded(", "_planar_revolute", "_prismatic("):
        assert line not in text
    assert text.count("raise NotImplementedError()") == 2


def test_source_notebook_metadata():
    nb = nbformat.read(SOURCE, 4)
    graded = {c.metadata["nbgrader"]["grade_id"]: c.metadata["nbgrader"]["points"]
              for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade")}
    assert graded == POINTS
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader")
        if meta and meta["grade"]:
            assert meta["locked"] and "### BEGIN HIDDEN TESTS" in cell.source
        if meta and meta["solution"]:
            assert "### BEGIN SOLUTION" in cell.source


def test_readme_gives_these_commands():
    readme = (COURSE / "README.md").read_text(encoding="utf-8")
    for command in (GENERATE, AUTOGRADE, FEEDBACK, EXPORT):
        assert command in readme, command
    config = (COURSE / "nbgrader_config.py").read_text(encoding="utf-8")
    assert "c.ExecutePreprocessor.timeout" in config
    ignored = (ROOT / ".gitignore").read_text(encoding="utf-8")
    assert "notebooks/course/gradebook.db" in ignored


# -- autograding a batch of submissions -------------------------------------------------------
def _answer_cells(nb) -> dict[str, nbformat.NotebookNode]:
    return {c.metadata["nbgrader"]["grade_id"]: c for c in nb.cells
            if c.metadata.get("nbgrader", {}).get("solution")}


def _with_answers(release, planar: str, spatial: str):
    nb = nbformat.from_dict(json.loads(json.dumps(release)))
    cells = _answer_cells(nb)
    cells["planar_screw"].source = planar
    cells["spatial_screw"].source = spatial
    return nb


PLANAR_OK = '''def planar_screw(vector, kind):
    x, y = vector
    if kind == "R":
        return np.array([1.0, y, -x])
    return np.array([0.0, x, y]) / math.hypot(x, y)'''
SPATIAL_OK = '''def spatial_screw(axis, point, pitch):
    s = np.asarray(axis, float) / np.linalg.norm(axis)
    if math.isinf(pitch):
        return np.concatenate([np.zeros(3), s])
    return np.concatenate([s, np.cross(point, s) + pitch * s])'''


def _submissions(course: Path) -> dict[str, nbformat.NotebookNode]:
    release = nbformat.read(course / "release" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", 4)
    deleted = nbformat.read(SOURCE, 4)
    deleted.cells = [c for c in deleted.cells
                     if not c.metadata.get("nbgrader", {}).get("grade")]
    return {
        "model": nbformat.read(SOURCE, 4),
        "blank": release,
        # s x s0 instead of s0 x s, in both functions
        "sign_flip": _with_answers(
            release, PLANAR_OK.replace("[1.0, y, -x]", "[1.0, -y, x]"),
            SPATIAL_OK.replace("np.cross(point, s)", "np.cross(s, point)")),
        # a function that loops forever, and a cell that loops forever
        "loops": _with_answers(
            release, "def planar_screw(vector, kind):\n    while True:\n        pass",
            "while True:\n    pass\n\n" + SPATIAL_OK),
        # sys.exit() inside a function, and at the top level of a cell
        "exits": _with_answers(
            release, "import sys\n\n\ndef planar_screw(vector, kind):\n    sys.exit()",
            SPATIAL_OK + "\n\n\nimport sys\n\nsys.exit(1)"),
        # NaN, 10**400, a string and a wrong shape
        "odd_values": _with_answers(
            release, "def planar_screw(vector, kind):\n"
                     "    return np.full(3, np.nan) if kind == 'R' else 10**400",
            "def spatial_screw(axis, point, pitch):\n"
            "    return 'a screw' if pitch == np.inf else np.zeros(5)"),
        # the model solution with both test cells deleted
        "deleted_tests": deleted,
    }


#: the expected points of each student
EXPECTED = {"model": MAX_SCORE, "blank": 0.0, "sign_flip": 2.0 + 2.0, "loops": 0.0,
            "exits": 6.0, "odd_values": 0.0, "deleted_tests": MAX_SCORE}


@pytest.fixture(scope="module")
def graded(course) -> dict:
    """Submit, autograde (the looping submission alone, timed), feedback, export."""
    for student, nb in _submissions(course).items():
        folder = course / "submitted" / student / ASSIGNMENT
        folder.mkdir(parents=True)
        nbformat.write(nb, folder / f"{ASSIGNMENT}.ipynb")
    start = time.perf_counter()
    nbgrader(course, f"{AUTOGRADE} --student loops")
    loops_seconds = time.perf_counter() - start
    start = time.perf_counter()
    nbgrader(course, AUTOGRADE)
    batch_seconds = time.perf_counter() - start
    nbgrader(course, FEEDBACK)
    nbgrader(course, EXPORT)
    with open(course / "grades.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    print(f"autograde: looping submission alone {loops_seconds:.1f} s, "
          f"batch of {len(rows)} {batch_seconds:.1f} s")
    return {"rows": rows, "loops_seconds": loops_seconds, "batch_seconds": batch_seconds}


def _feedback(course: Path, student: str) -> str:
    return (course / "feedback" / student / ASSIGNMENT / f"{ASSIGNMENT}.html").read_text(
        encoding="utf-8")


@pytest.mark.slow
def test_grades_csv_has_the_columns_and_one_row_per_student(graded):
    rows = graded["rows"]
    assert list(rows[0]) == GRADES_COLUMNS
    assert sorted(r["student_id"] for r in rows) == sorted(EXPECTED)
    assert all(r["assignment"] == ASSIGNMENT and float(r["max_score"]) == MAX_SCORE
               for r in rows)


@pytest.mark.slow
def test_each_submission_gets_the_points_it_earned(graded):
    scores = {r["student_id"]: float(r["score"]) for r in graded["rows"]}
    assert scores == EXPECTED
    assert all(scores[s] < MAX_SCORE for s in ("blank", "sign_flip", "loops", "exits",
                                                 "odd_values"))


@pytest.mark.slow
def test_a_looping_submission_finishes_within_the_timeout(graded):
    # two cells can use their time: the planar check (its own per-case limits, 5 s + 2 s)
    # and the looping cell (CELL_TIMEOUT); nbgrader's start-up and the kernel's come on top
    assert graded["loops_seconds"] < 7 + CELL_TIMEOUT + 30, graded


@pytest.mark.slow
def test_feedback_says_what_went_wrong(graded, course):
    assert "did not finish within the time limit" in _feedback(course, "loops")
    assert "CellTimeoutError" in _feedback(course, "loops")
    assert "sys.exit()" in _feedback(course, "exits")
    assert "s x s0" in _feedback(course, "sign_flip")  # the visible check's diagnosis
    assert "was missing from the submission" in _feedback(course, "deleted_tests")
    assert "not implemented yet" in _feedback(course, "blank")
    model = _feedback(course, "model")
    assert "4 of 4 graded cases passed" in model and "6 of 6 graded cases passed" in model
