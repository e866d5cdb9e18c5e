"""Repository-wide pytest set-up.

``P3RLIB_TEST_MODE`` shortens animations in the notebooks (see
:func:`p3rlib.viz.widgets.test_mode`); nbval kernels inherit it from this process.
It never changes a number that a notebook asserts.

The course's notebooks (``notebooks/course/`` and the student releases in
``notebooks/exercises/``) carry the ``course`` marker under nbval, so they run in the
course step of ``.ci/run`` (``python -m pytest -m "course or installed_copy"``) next
to ``tests/test_course.py``, which autogrades every source notebook, and the run of
every exercise on the installed wheel; the README's test command leaves them out.

The BLAS libraries run single-threaded: every matrix here is 6 x 6 or smaller,
and on a 2-core machine with two pytest workers OpenBLAS threads only contend
(a single simulation measured 0.26 s with threads and 0.09 s without, under
load). Workers, CLI subprocesses and notebook kernels inherit the setting.
"""

import os
from pathlib import Path

import pytest

_ROOT = Path(__file__).resolve().parent
_COURSE = (_ROOT / "notebooks" / "course", _ROOT / "notebooks" / "exercises")

os.environ.setdefault("P3RLIB_TEST_MODE", "1")
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


@pytest.hookimpl(tryfirst=True)  # before -m deselects by marker
def pytest_collection_modifyitems(config, items):
    for item in items:
        path = Path(str(item.fspath)).resolve()
        if path.suffix == ".ipynb" and any(c in path.parents for c in _COURSE):
            item.add_marker(pytest.mark.course)
