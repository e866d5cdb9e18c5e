"""Reading and writing a simulated run (:class:`~p3rlib.arms.loop.Result`) as CSV.

One layout for every run, the P3R's and any arm's (UTF-8, comma separated):

* **line 1, the header**: ``t, condition``, then ``q_<j>``, ``qd_<j>`` and
  ``qdd_<j>`` for each joint ``j`` of the run's mechanism, in its order (for the
  P3R, :data:`p3rlib.p3r.robot.JOINTS`, Eq. 9; for an arm, its joints base outwards,
  then the joints of its virtual chains). A run of an
  :class:`~p3rlib.arms.loop.ArmScenario` ends with one more column: the watched
  task's coordinate under the task's name (``clearance`` for the Panda example,
  :attr:`~p3rlib.arms.loop.Result.task_value`) (:func:`csv_header`); a run of a
  :class:`~p3rlib.arms.multitask.MultiTaskScenario` ends with one such column per
  task, in the scenario's order (``condition`` is then the summary of the tasks'
  conditions, :attr:`~p3rlib.arms.multitask.TaskConditions.name`);
* **line 2, the units**: a comment row that starts with ``#`` and gives the SI
  unit of each column in the same position (:func:`csv_units`): ``s`` for the
  time, ``-`` for the condition, ``m``, ``m/s`` and ``m/s^2`` for a prismatic
  joint, ``rad``, ``rad/s`` and ``rad/s^2`` for a revolute one, and the unit of
  the task's coordinate (``m`` for a clearance, the joint's unit for a joint-limit
  margin). Read the file with :func:`read_csv`, ``pandas.read_csv(path,
  comment="#")`` or ``numpy.genfromtxt(path, delimiter=",", names=True,
  comments="#", dtype=None)``, which skip it;
* **one row per sample** after that. Times are written to :data:`TIME_DIGITS`
  significant digits (``0.009``, not the ``0.009000000000000001`` that
  ``9 * 0.001`` gives in binary floating point); every other value is the
  ``repr`` of the float, which reads back to the same number bit for bit.

:func:`read_csv` reads this layout back, and also files without the units row.
"""

from __future__ import annotations

import csv

import numpy as np

from ..files import csv_columns, quote, read_csv_rows, write_text
from .examples import p3r_mechanism
from .loop import ArmScenario, Result
from .multitask import MultiTaskScenario
from .tasks import JointLimitMargin

__all__ = ["csv_header", "csv_units", "write_csv", "read_csv", "TIME_DIGITS"]

#: Significant digits of the times in a result CSV.
TIME_DIGITS = 12
#: How the units row starts (a comment for pandas, numpy and the eye).
_UNITS_PREFIX = "# units: "
#: The P3R's columns: its mechanism's joints and kinds (the geometry does not change them).
_P3R = p3r_mechanism()


def _layout(result) -> tuple[tuple[str, ...], tuple[str, ...], dict[str, str]]:
    """``(joints, kinds, {task: unit})`` of ``result``'s columns; the P3R's for ``None``.

    A run of a P3R scenario (:class:`p3rlib.p3r.Scenario`, which this layer reads by
    attribute only) has the P3R's mechanism and no task column; an arm run one, a
    multi-task run one per task.
    """
    if result is None:
        return _P3R.joint_names, _P3R.kinds, {}
    if not isinstance(result, Result):
        raise ValueError(f"result must be a Result (a simulated run), got "
                         f"{type(result).__name__}")
    sc = result.scenario
    if isinstance(sc, ArmScenario):
        names = (sc.task,)
    elif isinstance(sc, MultiTaskScenario):
        names = sc.tasks
    else:
        return _P3R.joint_names, _P3R.kinds, {}
    mech = sc.mechanism
    units = {}
    for name in names:
        task = mech.tasks[name]
        prismatic = isinstance(task, JointLimitMargin) and mech.arm.kinds[task.index] == "P"
        units[name] = "rad" if isinstance(task, JointLimitMargin) and not prismatic else "m"
    return mech.joint_names, mech.kinds, units


def _task_columns(result) -> list[np.ndarray]:
    """The task columns' values of ``result``, in :func:`_layout`'s order."""
    sc = result.scenario
    if isinstance(sc, ArmScenario):
        return [result.task_value]
    if isinstance(sc, MultiTaskScenario):
        values = result.task_value
        return [values[t] for t in sc.tasks]
    return []


def csv_header(result: Result | None = None) -> list[str]:
    """Column names of the CSV of ``result`` (default: of any P3R run).

    Examples
    --------
    >>> csv_header()[:4]
    ['t', 'condition', 'q_A', 'qd_A']
    >>> from p3rlib.arms import panda_example, simulate_arm
    >>> cols = csv_header(simulate_arm(panda_example(dt=0.01), "abrupt"))
    >>> cols[:3], cols[-2:], len(cols)
    (['t', 'condition', 'q_j1'], ['qdd_rz', 'clearance'], 60)
    """
    joints, _, tasks = _layout(result)
    cols = ["t", "condition"]
    for j in joints:
        cols += [f"q_{j}", f"qd_{j}", f"qdd_{j}"]
    return [*cols, *tasks]


def csv_units(result: Result | None = None) -> dict[str, str]:
    """The SI unit of each column of :func:`csv_header`, in the same order.

    ``-`` marks the condition, which has no unit.

    Examples
    --------
    >>> units = csv_units()
    >>> units["t"], units["qd_A"], units["qdd_B"], units["q_pr"]
    ('s', 'm/s', 'rad/s^2', 'm')
    """
    joints, kinds, tasks = _layout(result)
    units = {"t": "s", "condition": "-"}
    for j, kind in zip(joints, kinds, strict=True):
        base = "m" if kind == "P" else "rad"
        units |= {f"q_{j}": base, f"qd_{j}": f"{base}/s", f"qdd_{j}": f"{base}/s^2"}
    return units | tasks


def _time(t: float) -> str:
    """A time to :data:`TIME_DIGITS` significant digits, written as Python writes floats."""
    return repr(float(f"{t:.{TIME_DIGITS}g}"))


def _write_rows(result: Result, f) -> None:
    w = csv.writer(f)
    w.writerow(csv_header(result))
    units = list(csv_units(result).values())
    w.writerow([_UNITS_PREFIX + units[0], *units[1:]])
    tasks = _task_columns(result)
    q, qd, qdd = result.q, result.qd, result.qdd
    for k in range(len(result.t)):
        row = [_time(float(result.t[k])), str(result.condition[k])]
        for i in range(q.shape[1]):
            row += [repr(float(q[k, i])), repr(float(qd[k, i])), repr(float(qdd[k, i]))]
        row += [repr(float(v[k])) for v in tasks]
        w.writerow(row)


def write_csv(result: Result, path) -> None:
    """Write ``result`` to ``path`` in the layout of this module (header, units row, samples).

    Times get 12 significant digits; every other value is written in full
    (``repr``), so it reads back exactly. A path is written by the rules of
    :mod:`p3rlib.files` (staged next to the target, replaced atomically,
    regular files only); an open text file is written to directly.

    Parameters
    ----------
    result : Result
        A run of the P3R or of any arm.
    path : str, os.PathLike or text file

    Raises
    ------
    ValueError
        If ``result`` is not a :class:`~p3rlib.arms.loop.Result`.

    Examples
    --------
    >>> import io
    >>> from p3rlib.arms import panda_example, simulate_arm
    >>> f = io.StringIO()
    >>> write_csv(simulate_arm(panda_example(dt=0.01), "smooth"), f)
    >>> lines = f.getvalue().splitlines()
    >>> len(lines), lines[1][:34], lines[2].split(",")[1]
    (103, '# units: s,-,rad,rad/s,rad/s^2,rad', 'monitoring')
    """
    _layout(result)
    write_text(path, lambda f: _write_rows(result, f))


def read_csv(path) -> dict[str, np.ndarray]:
    """Read a result CSV back: a dict of columns (``condition`` as str, others float).

    Comment rows (the units row, any line that starts with ``#`` after the
    header) are skipped, so files written before the units row existed read too.

    Raises
    ------
    ValueError
        The file's first line is not the header of this layout (``t,condition``, then
        three columns per joint, and the task columns), it is not UTF-8 text (a binary
        file), or a row is cut short (a truncated file) or holds a field that is no
        number: one line naming the line and the column.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from p3rlib.arms import panda_example, simulate_arm
    >>> run = simulate_arm(panda_example(dt=0.01), "abrupt")
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "panda.csv"
    >>> write_csv(run, p)
    >>> cols = read_csv(p)
    >>> bool((cols["qd_j2"] == run.column("j2", "qd")).all()), float(cols["t"][3])
    (True, 0.03)
    """
    rows = read_csv_rows(path, "a p3rlib result CSV")
    header = rows[0][1] if rows else []
    if not _is_header(header):
        raise ValueError(f"{quote(path)} is not a p3rlib result CSV (unexpected header: "
                         f"it must start t,condition,q_<joint>,qd_<joint>,qdd_<joint>)")
    data = [(n, r) for n, r in rows[1:] if not r[0].lstrip().startswith("#")]
    return csv_columns(path, header, data)


def _is_header(header: list[str]) -> bool:
    """Whether ``header`` is one of this layout: ``t, condition``, joint triplets, and
    then task columns (none for the P3R, one for an arm run, one per task of a
    multi-task run); every name once."""
    if header[:2] != ["t", "condition"] or len(set(header)) != len(header):
        return False
    body, n = header[2:], 0
    while len(body) >= 3 * n + 3:
        q, qd, qdd = body[3 * n: 3 * n + 3]
        if not (q.startswith("q_") and len(q) > 2 and qd == "qd_" + q[2:]
                and qdd == "qdd_" + q[2:]):
            break
        n += 1
    return n > 0 and not any(c.startswith(("q_", "qd_", "qdd_")) for c in body[3 * n:])
