"""Unit tests for p3rlib.p3r.io: the result CSV layout and its exact round trip."""

import csv

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from p3rlib.p3r.io import csv_header, read_csv, write_csv
from p3rlib.p3r.scenario import Scenario
from p3rlib.p3r.simulation import simulate

# the joint order of Eq. (9), typed from the paper
EQ9 = ["A", "B", "C", "D", "rz1", "pr", "rz2", "rz", "px", "py"]


@pytest.fixture(scope="module")
def result():
    return simulate(Scenario(), "smooth")


def test_header_order():
    want = ["t", "condition"]
    for j in EQ9:
        want += [f"q_{j}", f"qd_{j}", f"qdd_{j}"]
    assert csv_header() == want
    assert len(csv_header()) == 2 + 3 * 10


def test_round_trip_is_exact(result, tmp_path):
    path = tmp_path / "r.csv"
    write_csv(result, path)
    cols = read_csv(path)
    assert list(cols) == csv_header()
    assert_array_equal(cols["t"], result.t)
    assert_array_equal(cols["condition"], result.condition)
    for i, j in enumerate(EQ9):
        assert_array_equal(cols[f"q_{j}"], result.q[:, i])
        assert_array_equal(cols[f"qd_{j}"], result.qd[:, i])
        assert_array_equal(cols[f"qdd_{j}"], result.qdd[:, i])


def test_file_is_plain_csv_with_one_row_per_sample(result, tmp_path):
    path = tmp_path / "r.csv"
    write_csv(result, path)
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0] == csv_header()
    assert len(rows) == len(result.t) + 1
    assert all(len(r) == len(rows[0]) for r in rows)
    k = len(result.t) // 3
    assert rows[k + 1][1] == result.condition[k]
    assert float(rows[k + 1][2 + 3 * EQ9.index("pr")]) == result.q[k, 5]
    assert set(np.unique([r[1] for r in rows[1:]])) == set(result.condition)


def test_wrong_header_is_rejected(tmp_path):
    path = tmp_path / "other.csv"
    path.write_text("a,b\n1,2\n", encoding="utf-8")
    with pytest.raises(ValueError, match=r"other\.csv is not a p3rlib result CSV"):
        read_csv(path)
    empty = tmp_path / "empty.csv"
    empty.write_text("", encoding="utf-8")
    with pytest.raises(ValueError, match="not a p3rlib result CSV"):
        read_csv(empty)


def test_header_only_file_reads_as_empty_columns(tmp_path):
    path = tmp_path / "h.csv"
    path.write_text(",".join(csv_header()) + "\n", encoding="utf-8")
    cols = read_csv(path)
    assert list(cols) == csv_header()
    assert all(v.size == 0 for v in cols.values())


# -- the library's writers go through p3rlib.files too (issue 10, 2) -------------------
def test_write_csv_refuses_a_fifo_and_keeps_a_symlink_a_link(tmp_path):
    import os

    from p3rlib.p3r import simulate as run

    result = run({"duration": 0.02}, "abrupt")
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="pipe"):
        write_csv(result, fifo)
    assert fifo.is_fifo()
    target = tmp_path / "real.csv"
    target.write_text("old")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    write_csv(result, link)
    assert link.is_symlink() and target.read_text().startswith("t,condition")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.csv", "pipe", "real.csv"]


def test_sweep_save_to_a_path_is_atomic_and_round_trips(tmp_path):
    from p3rlib.studies.sensitivity import SweepResult, sweep

    r = sweep({"duration": 0.4}, t_in=[0.2, 0.3], speed=[1.0], workers=1, progress=False)
    path = tmp_path / "grid.npz"
    r.save(path)
    back = SweepResult.load(path)
    assert back.runs == r.runs and back.failures == r.failures
    assert [p.name for p in tmp_path.iterdir()] == ["grid.npz"]
