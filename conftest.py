"""Repository-wide pytest set-up.

``P3RLIB_TEST_MODE`` shortens animations in the notebooks (see
:func:`p3rlib.widgets.test_mode`); nbval kernels inherit it from this process.
It never changes a number that a notebook asserts.
"""

import os

os.environ.setdefault("P3RLIB_TEST_MODE", "1")
