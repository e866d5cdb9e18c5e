"""Unit tests for p3rlib.viz.widgets: the pure figure callbacks and the LiveFigure wrapper.

Callbacks are called directly and checked on the figure they return (axes,
labels, plotted data against an independent simulate call). LiveFigure is driven
by setting a slider's ``value``, which fires ``observe`` as a drag would.
"""

import math

import ipywidgets as w
import pytest
from matplotlib.figure import Figure
from numpy.testing import assert_allclose

from p3rlib.p3r.scenario import Scenario
from p3rlib.p3r.simulation import simulate
from p3rlib.viz import widgets


def _lines(ax):
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]


def test_test_mode_reads_the_environment(monkeypatch):
    monkeypatch.setenv("P3RLIB_TEST_MODE", "1")
    assert widgets.test_mode() is True
    monkeypatch.setenv("P3RLIB_TEST_MODE", "0")
    assert widgets.test_mode() is False
    monkeypatch.delenv("P3RLIB_TEST_MODE")
    assert widgets.test_mode() is False


def test_velocity_field_and_fourbar_figures():
    fig = widgets.velocity_field_figure(0.5, 0.0, 2.0, 0.1)
    assert isinstance(fig, Figure) and "0.20 m/s" in fig.axes[0].get_title()
    assert len(widgets.fourbar_figure(0.5, 2.0).axes) == 2


def test_transition_figure_plots_the_smooth_run_of_its_parameters():
    fig = widgets.transition_figure(0.2, 0.05, 0.8)
    ax, bx = fig.axes[:2]
    assert ax.get_ylabel() == "$q_{pr}$ (m)" and bx.get_ylabel() == "$\\dot q_A$ (m/s)"
    r = simulate(Scenario(t_in=0.2, t_out=0.05), "smooth")
    smooth = _lines(ax)[1]
    assert_allclose(smooth.get_ydata(), r.column("pr"))
    dip = 0.8 - r.column("pr").min()
    assert f"{dip * 1e3:.1f} mm" in ax.get_title()


def test_transition_figure_limit_moves_the_dotted_line():
    fig = widgets.transition_figure(0.333, 0.033, 0.7)
    ys = [ln.get_ydata()[0] for ln in fig.axes[0].get_lines() if ln.get_linestyle() == ":"]
    assert ys == [0.7]


def test_scenario_figure_plots_both_methods_for_the_chosen_joint():
    fig = widgets.scenario_figure(q_A0=2.44, v_A=-0.1, joint="B", kind="qd")
    assert fig.axes[0].get_ylabel() == "$\\dot q_{B}$ (rad/s)"
    a = simulate(Scenario(), "abrupt")
    ab = _lines(fig.axes[0])[0]
    assert_allclose(ab.get_ydata(), a.column("B", "qd"))
    assert "input transition" in fig.axes[0].get_title()


def test_robot_frame_figure_marks_the_time():
    r = simulate(method="abrupt")
    fig = widgets.robot_frame_figure(r, 300)
    assert fig.axes[0].get_xlabel() == "x (m)"
    marks = [ln.get_xdata()[0] for ln in fig.axes[1].get_lines() if len(ln.get_xdata()) == 2]
    assert marks == [pytest.approx(0.3)]
    assert "avoid collision" in fig.axes[0].get_title()


def test_self_motion_figure_live_reports_the_determinants():
    fig = widgets.self_motion_figure_live(3.0)
    assert fig.axes[1].get_xlabel() == "$q_A$ (m)"
    assert "det N_s2 =" in fig.axes[0].get_title()
    assert "out of reach" in widgets.self_motion_figure_live(9.5).axes[0].get_title()


def test_measure_latency_returns_a_median_and_needs_two_sets():
    ms = widgets.measure_latency(lambda x: widgets.velocity_field_figure(x),
                                 [{"x": 0.0}, {"x": 0.5}, {"x": 1.0}])
    assert ms > 0 and math.isfinite(ms)
    with pytest.raises(ValueError, match="at least two"):
        widgets.measure_latency(widgets.velocity_field_figure, [{}])


def test_live_figure_renders_on_start_and_on_every_slider_change():
    slider = w.FloatSlider(value=0.333, min=0.1, max=0.5, step=0.01)
    live = widgets.LiveFigure(widgets.transition_figure, {"t_in": slider},
                              fixed={"t_out": 0.033, "clearance_limit": 0.8})
    assert live.renders == 1 and isinstance(live.last_figure, Figure)
    first = live.last_figure
    slider.value = 0.25
    assert live.renders == 2 and live.last_figure is not first
    assert "t_in = 0.250 s" in live.last_figure.axes[0].get_title()
    slider.value = 7.0  # clamped to the maximum, as a drag would be
    assert "t_in = 0.500 s" in live.last_figure.axes[0].get_title()


def test_live_figure_with_a_dropdown_and_a_fixed_result():
    r = simulate(method="smooth")
    k = w.IntSlider(value=0, min=0, max=len(r.t) - 1)
    live = widgets.LiveFigure(widgets.robot_frame_figure, {"k": k}, fixed={"result": r})
    k.value = 500
    assert live.renders == 2 and "t = 0.500 s" in live.last_figure.axes[0].get_title()
    d = w.Dropdown(options=["A", "B"], value="A")
    live2 = widgets.LiveFigure(widgets.scenario_figure, {"joint": d}, fixed={"kind": "q"})
    d.value = "B"
    assert live2.last_figure.axes[0].get_ylabel() == "$q_{B}$ (rad)"
    assert isinstance(live2.widget, w.VBox)


def test_play_widget_linked_to_the_slider_drives_the_figure():
    r = simulate(method="abrupt")
    k = w.IntSlider(value=0, min=0, max=len(r.t) - 1)
    play = w.Play(value=0, min=0, max=len(r.t) - 1, step=100)
    w.link((play, "value"), (k, "value"))  # kernel-side link, as in notebook 06
    live = widgets.LiveFigure(widgets.robot_frame_figure, {"k": k}, fixed={"result": r})
    play.value = 100
    assert k.value == 100 and live.renders == 2
    assert f"t = {r.t[100]:.3f} s" in live.last_figure.axes[0].get_title()
