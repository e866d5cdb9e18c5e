"""Reading and writing P3R runs as CSV: the one writer of :mod:`p3rlib.arms.io`.

A P3R run is a :class:`~p3rlib.arms.loop.Result` like any arm's, so it is written
and read by the same functions, re-exported here: the header ``t, condition``,
then ``q_<j>``, ``qd_<j>``, ``qdd_<j>`` for each joint of
:data:`p3rlib.p3r.robot.JOINTS` (:func:`csv_header`), a units row (:func:`csv_units`),
and one row per sample, times to 12 significant digits and every other value as
its ``repr``.

Examples
--------
>>> csv_header()[:4], csv_units()["qd_A"]
(['t', 'condition', 'q_A', 'qd_A'], 'm/s')
"""

from __future__ import annotations

from ..arms.io import TIME_DIGITS, csv_header, csv_units, read_csv, write_csv

__all__ = ["csv_header", "csv_units", "write_csv", "read_csv", "TIME_DIGITS"]
