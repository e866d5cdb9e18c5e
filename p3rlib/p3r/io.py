"""Reading and writing simulation results as CSV.

Columns: ``t, condition``, then ``q_<j>``, ``qd_<j>`` and ``qdd_<j>`` for each joint
``j`` in :data:`p3rlib.p3r.robot.JOINTS` (SI units).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..files import write_file
from .robot import JOINTS
from .simulation import Result

__all__ = ["csv_header", "write_csv", "read_csv"]


def csv_header() -> list[str]:
    """Column names of a result CSV.

    Examples
    --------
    >>> csv_header()[:4]
    ['t', 'condition', 'q_A', 'qd_A']
    """
    cols = ["t", "condition"]
    for j in JOINTS:
        cols += [f"q_{j}", f"qd_{j}", f"qdd_{j}"]
    return cols


def write_csv(result: Result, path) -> None:
    """Write ``result`` to ``path`` (full float precision, ``repr`` of each value).

    A path is written by the rules of :mod:`p3rlib.files` (staged next to the
    target, replaced atomically, regular files only); an open text file is
    written to directly.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from p3rlib.p3r.simulation import simulate
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.csv"
    >>> write_csv(simulate(method="smooth"), path)
    >>> path.read_text().splitlines()[0][:20]
    't,condition,q_A,qd_A'
    """
    if hasattr(path, "write"):
        _write_rows(result, path)
        return

    def write(staged: Path) -> None:
        with staged.open("w", newline="", encoding="utf-8") as f:
            _write_rows(result, f)

    write_file(path, write)


def _write_rows(result: Result, f) -> None:
    w = csv.writer(f)
    w.writerow(csv_header())
    for k in range(len(result.t)):
        row = [repr(float(result.t[k])), result.condition[k]]
        for i in range(len(JOINTS)):
            row += [repr(float(result.q[k, i])), repr(float(result.qd[k, i])),
                    repr(float(result.qdd[k, i]))]
        w.writerow(row)


def read_csv(path) -> dict[str, np.ndarray]:
    """Read a result CSV back: a dict of columns (``condition`` as str, others float).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from p3rlib.p3r.simulation import simulate
    >>> run = simulate(method="abrupt")
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.csv"
    >>> write_csv(run, path)
    >>> bool((read_csv(path)["qd_pr"] == run.column("pr", "qd")).all())
    True
    """
    with Path(path).open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows or rows[0] != csv_header():
        raise ValueError(f"{path} is not a p3rlib result CSV (unexpected header)")
    cols = list(zip(*rows[1:], strict=True)) if len(rows) > 1 else [()] * len(rows[0])
    out = {}
    for name, values in zip(rows[0], cols, strict=True):
        out[name] = np.array(values) if name == "condition" else np.array(values, dtype=float)
    return out
