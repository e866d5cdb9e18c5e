"""Unit tests for p3rlib.viz.nbfigures: the small tables and figures of notebooks 06 to 09."""

import numpy as np
import pytest
from matplotlib.figure import Figure
from numpy.testing import assert_allclose

from p3rlib.p3r.scenario import Scenario
from p3rlib.p3r.simulation import simulate
from p3rlib.studies import markdown_table
from p3rlib.viz.nbfigures import convergence_figure, dt_study_figure, output_end_figure


def test_markdown_table_formats_escapes_and_handles_nan():
    md = markdown_table([{"a": 1.0, "b": "x|y"}, {"a": float("nan"), "b": "z"}],
                        [("a", "A", ".3f"), ("b", "B", "")])
    lines = md.splitlines()
    assert lines[0] == "| A | B |" and lines[1] == "|---|---|"
    assert lines[2] == "| 1.000 | x\\|y |" and lines[3] == "| n/a | z |"


def test_markdown_table_without_columns_takes_the_first_rows_keys_in_short_numbers():
    md = markdown_table([{"order_qd": 0.99931, "tool_error": 1.5e-5}, {"order_qd": float("nan"),
                                                                      "tool_error": 2.0}])
    assert md.splitlines() == ["| order qd | tool error |", "|---|---|",
                               "| 0.9993 | 1.500e-05 |", "| n/a | 2 |"]
    with pytest.raises(ValueError, match="rows is empty"):
        markdown_table([])


def test_dt_study_figure_plots_the_rows_and_the_1_over_dt_line():
    rows = [{"dt": d, "abrupt_peak_pr": 0.45 / d, "smooth_peak_pr": 9.7} for d in (0.002, 0.001)]
    fig = dt_study_figure(rows)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert_allclose(ax.get_lines()[0].get_ydata(), [225.0, 450.0])
    assert "0.450 m/s / dt" in [t.get_text() for t in ax.get_legend().get_texts()][2]


def test_output_end_figure_windows_each_run():
    r = simulate(Scenario(), "smooth")
    fig = output_end_figure({"matched": r}, "A", (0.7, 0.8))
    x = fig.axes[0].get_lines()[0].get_xdata()
    assert x.min() >= 0.7 and x.max() <= 0.8 and isinstance(fig, Figure)
    assert fig.axes[0].get_ylabel() == "$\\dot q_{A}$ (m/s)"


def test_convergence_figure_leaves_out_the_reference_point():
    fig = convergence_figure([0.002, 0.001, 0.0005], {"exit": [0.7551, 0.75505, 0.755]})
    y = fig.axes[0].get_lines()[0].get_ydata()
    assert_allclose(y, [0.1, 0.05], rtol=1e-6)
    with pytest.raises(KeyError):
        convergence_figure([0.001], {"a": [1.0]}, reference={"b": 1.0})
    assert np.isfinite(y).all()


def test_prefetched_drift_runs_make_a_move_only_draw():
    import ipywidgets as w

    from p3rlib.p3r import Scenario
    from p3rlib.viz import nbfigures
    from p3rlib.viz.widgets import LiveFigure

    sc = Scenario(duration=0.03)
    made, kept = nbfigures.prefetch_closure_drift([1.0, 2.0, 3.0], [1, 2], sc)
    assert made + kept == 9
    assert nbfigures.prefetch_closure_drift([2.0], [2], sc) == (0, 2)
    dt, newton = w.FloatSlider(value=1.0, min=1.0, max=3.0), w.IntSlider(value=1, min=1, max=2)
    live = LiveFigure(nbfigures.closure_drift_figure_live, {"dt_ms": dt, "newton_steps": newton},
                      fixed={"scenario": sc})
    misses = nbfigures._stepped_run.cache_info().misses
    dt.value, newton.value = 3.0, 2
    assert live.renders == 3 and nbfigures._stepped_run.cache_info().misses == misses
    assert "2 Newton steps" in live.last_figure.axes[0].get_title()
    for kw, words in ((dict(newton_steps=[0]), "integers >= 1"),
                      (dict(newton_steps=[True]), "integers >= 1"),
                      (dict(progress="yes"), "progress must be True or False"),
                      (dict(dt_ms=[0.5 + 0.01 * i for i in range(20)]), "at most 32 are kept")):
        with pytest.raises(ValueError, match=words):
            nbfigures.prefetch_closure_drift(**{"dt_ms": [1.0], "newton_steps": [1],
                                                "scenario": sc, **kw})
