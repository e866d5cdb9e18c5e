"""LAPACK's LU routines for the Davies solves, loaded from scipy on first use, and the
one-thread BLAS every run of the library uses (:func:`one_blas_thread`).

``scipy.linalg`` takes about two thirds of ``import p3rlib`` when it is imported
up front, for two routines: ``dgetrf`` (LU factorization) and ``dgetrs`` (solve
with that factorization). This module hands them out as its attributes and
imports scipy only when one is first asked for, so ``import p3rlib`` and
``python -m p3rlib --help`` stay fast.

Examples
--------
>>> import numpy as np
>>> from p3rlib.kinematics import lapack
>>> lu, piv, info = lapack.dgetrf(np.array([[2.0, 0.0], [0.0, 4.0]]))
>>> lapack.dgetrs(lu, piv, np.array([2.0, 4.0]))[0]
array([1., 1.])
"""

from __future__ import annotations

import os
from contextlib import contextmanager

__all__: list[str] = []  # the library's own plumbing, not re-exported by kinematics

#: The environment variables a BLAS library reads its thread count from when it loads.
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

_ROUTINES = ("dgetrf", "dgetrs")


def __getattr__(name: str):
    if name in _ROUTINES:
        from scipy.linalg import lapack

        for routine in _ROUTINES:
            globals()[routine] = getattr(lapack, routine)
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@contextmanager
def one_blas_thread():
    """BLAS limited to one thread while a run goes on (the library's every run of an arm,
    its batches, and the command line's ``simulate`` and ``reproduce``).

    Every matrix of a run is 6 x 6 or smaller: BLAS threads only wait on each other. On
    a busy 2-core machine one Panda run took 4.4 to 11 s with two OpenBLAS threads
    against 0.35 to 2.3 s with one, with the same result. ``threadpool_limits`` reaches
    only the libraries already loaded (numpy's OpenBLAS); scipy brings its own, loaded
    on first use (a Panda run loads it, a P3R run on the float kernel does not), which
    reads its thread count from the environment when it loads: the variables
    (:data:`BLAS_THREAD_VARIABLES`) are set to 1 for the run, and put back after it.
    Entering costs about a millisecond, so the P3R's float kernel (about 20 ms a run,
    no BLAS) goes without it.

    Examples
    --------
    >>> from threadpoolctl import threadpool_info
    >>> with one_blas_thread():
    ...     {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}
    {1}
    """
    from threadpoolctl import threadpool_limits

    saved = {name: os.environ.get(name) for name in BLAS_THREAD_VARIABLES}
    os.environ.update(dict.fromkeys(BLAS_THREAD_VARIABLES, "1"))
    try:
        with threadpool_limits(limits=1, user_api="blas"):
            yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
