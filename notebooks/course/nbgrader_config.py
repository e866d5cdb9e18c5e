"""nbgrader configuration of the P3R course (read by every `nbgrader` command run here).

The course root is this folder, wherever it is copied to: source/ holds the
instructor's notebooks (with solutions and hidden tests); release/, submitted/,
autograded/, feedback/ and gradebook.db are made by nbgrader and stay out of git.
See README.md for the workflow.
"""

import os

c = get_config()  # noqa: F821 - provided by nbgrader when it loads this file

c.CourseDirectory.course_id = "p3r_course"
c.CourseDirectory.root = os.path.dirname(os.path.abspath(__file__))
c.CourseDirectory.db_url = "sqlite:///" + os.path.join(c.CourseDirectory.root, "gradebook.db")

# Every cell of a submission gets this many seconds, then the kernel is interrupted,
# the cell gets a CellTimeoutError and autograding goes on with the next cell and
# the next student. The model solutions run each cell in a few seconds at most.
c.ExecutePreprocessor.timeout = 30

# A submission that deleted a test (or read-only) cell gets it back from the
# gradebook before it is run, so its points are still graded, not silently lost.
c.OverwriteCells.add_missing_cells = True

# The kernels that run the submissions inherit this process's environment. Every
# matrix of the course is 6 x 6 or smaller, so BLAS threads only compete for the
# cores: single-threaded, the simulating assignments (ex05, ex07) run several times
# faster on a small, busy machine. An explicit setting of the instructor wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

# Grading that no submission can fake (grading/, instructor-only, see README.md):
# the hidden blocks leave the test cells before the kernel runs them, a stuck cell
# or a dead kernel does not lose the notebook, and each test cell's points come from
# grading.judge (the student's cells re-run in a fresh process, the expected values
# computed in another), not from what the kernel displayed or wrote to stderr.
import sys  # noqa: E402

if c.CourseDirectory.root not in sys.path:
    sys.path.insert(0, c.CourseDirectory.root)

from grading.nbgrader_hooks import (  # noqa: E402
    HideTests,
    RestoreTests,
    RobustExecute,
    VerifyGrades,
)
from nbconvert.preprocessors import ClearMetadataPreprocessor  # noqa: E402
from nbgrader.preprocessors import (  # noqa: E402
    AssignLatePenalties,
    CheckCellMetadata,
    ClearOutput,
    DeduplicateIds,
    IgnorePattern,
    LimitOutput,
    OverwriteCells,
    OverwriteKernelspec,
    SaveAutoGrades,
)

c.Autograde.sanitize_preprocessors = [ClearOutput, DeduplicateIds, OverwriteKernelspec,
                                      RestoreTests, OverwriteCells, HideTests,
                                      CheckCellMetadata]
c.Autograde.autograde_preprocessors = [RobustExecute, IgnorePattern, ClearMetadataPreprocessor,
                                       LimitOutput, VerifyGrades, SaveAutoGrades,
                                       AssignLatePenalties, CheckCellMetadata]

# Late submissions (timestamp.txt after the due date of `python course.py duedate`):
# 10 % of the score per started day late (grading/late.py).
from grading.late import LatePenalty  # noqa: E402

c.AssignLatePenalties.plugin_class = LatePenalty
