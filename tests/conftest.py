"""Shared test set-up: a fixed, non-interactive matplotlib backend for unit tests.

The nbval run of the notebooks does not use this file's backend choice: its
kernels are separate processes (see notes/testing-notebooks.md).
"""

import matplotlib

matplotlib.use("Agg")
