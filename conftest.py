"""Repository-wide pytest set-up.

``P3RLIB_TEST_MODE`` shortens animations in the notebooks (see
:func:`p3rlib.viz.widgets.test_mode`); nbval kernels inherit it from this process.
It never changes a number that a notebook asserts.

The BLAS libraries run single-threaded: every matrix here is 6 x 6 or smaller,
and on a 2-core machine with two pytest workers OpenBLAS threads only contend
(a single simulation measured 0.26 s with threads and 0.09 s without, under
load). Workers, CLI subprocesses and notebook kernels inherit the setting.
"""

import os

os.environ.setdefault("P3RLIB_TEST_MODE", "1")
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
