"""Figures of the generic loop's runs (p3rlib.viz.arm_figures), on the Panda example.

Oracles: the run's own arrays (every curve must be them), the Panda's DH frames by plain
matrix products (``dh_frames``, independent of the product of exponentials the arm
uses), the path the tool must follow, the sphere's definition, and the HTML of the
animation (frames counted in it).
"""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from numpy.testing import assert_allclose  # noqa: E402

from p3rlib.arms import Arm, p3r_arm, p3r_scenario, panda_arm, panda_example, simulate_arm
from p3rlib.arms.catalog import PANDA_DH, PANDA_FLANGE, dh_frames
from p3rlib.viz import arm_figures as af  # noqa: E402
from p3rlib.viz.animation import html_frame_count  # noqa: E402

RNG_SEED = 20261216
DT = 0.005


@pytest.fixture(scope="module")
def runs():
    return {m: simulate_arm(panda_example(dt=DT), m) for m in ("abrupt", "smooth")}


# -- the arm as a polyline ------------------------------------------------------------------

def test_the_panda_polyline_goes_through_its_dh_frame_origins():
    arm = panda_arm()
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(10):
        q = rng.uniform(-2.5, 2.5, 7)
        line = af.arm_polyline(arm, q)
        frames = dh_frames(PANDA_DH, q, PANDA_FLANGE)
        assert np.abs(line[0]).max() == 0.0
        assert np.abs(line[1:] - np.array([T[:3, 3] for T in frames])).max() <= 1e-12
        assert np.abs(line[-1] - arm.tool_pose(q)[:3, 3]).max() <= 1e-12
        assert np.abs(line[4] - arm.point(q, "elbow")).max() <= 1e-12
        assert np.abs(line[6] - arm.point(q, "wrist")).max() <= 1e-12


def test_another_arm_is_drawn_through_points_on_its_joint_axes():
    # a spatial RRR arm: z axis at the origin, y axis at height 0.4, y axis at x = 0.3
    screws = [[0, 0, 1, 0, 0, 0], [0, 1, 0, -0.4, 0, 0], [0, 1, 0, -0.4, 0, 0.3]]
    home = np.eye(4)
    home[:3, 3] = [0.5, 0.0, 0.4]
    arm = Arm(("a", "b", "c"), ("R",) * 3, screws, home, name="rrr")
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(5):
        q = rng.uniform(-2, 2, 3)
        line = af.arm_polyline(arm, q)
        assert line.shape == (5, 3)
        assert np.abs(line[-1] - arm.tool_pose(q)[:3, 3]).max() <= 1e-12
        S = arm.screws(q)
        for p, s in zip(line[1:4], S, strict=True):     # each point lies on its joint's axis
            w, v = s[:3], s[3:]
            assert np.abs(np.cross(w, v + np.cross(w, p))).max() <= 1e-12  # v = -w x p
    with pytest.raises(ValueError, match="need a spatial arm"):
        af.arm_home_points(p3r_arm())


# -- joint curves and the clearance --------------------------------------------------------

@pytest.mark.parametrize("kind", ["qd", "qdd"])
def test_joint_curves_are_the_runs_arrays(runs, kind):
    a, s = runs["abrupt"], runs["smooth"]
    fig = af.arm_joint_figure(a, s, kind)
    axes = fig.axes
    assert len(axes) == 2 * 7
    idx = s.scenario.mechanism.arm_index
    for i in range(7):
        for col, r in enumerate((a, s)):
            ax = axes[2 * i + col]
            (line,) = ax.get_lines()
            want = r.arm_qd[:, i] if kind == "qd" else r.qdd[:, idx[i]]
            assert np.array_equal(line.get_xdata(), r.t)
            assert np.array_equal(line.get_ydata(), want)
            # shading: one patch per stretch that is not monitoring
            stretches = sum(1 for _, name in r.events() if name != "monitoring")
            assert len(ax.patches) == stretches
        y = s.qdd[:, idx[i]] if kind == "qdd" else s.arm_qd[:, i]
        pad = 0.15 * (y.max() - y.min())
        assert axes[2 * i + 1].get_ylim() == pytest.approx((y.min() - pad, y.max() + pad))
    if kind == "qdd":      # the abrupt spike leaves the smooth scale in every moving joint
        ya = a.qdd[:, idx[0]]
        k = int(np.argmax(np.abs(ya)))
        text = axes[0].texts[0].get_text()
        assert text == f"peak {ya[k]:.4g} rad/s$^2$ at {a.t[k]:.3f} s (off scale)"
        assert abs(ya[k]) > np.abs(axes[0].get_ylim()).max()         # off the scale
        assert abs(ya[k]) > 2 * np.abs(s.qdd[:, idx[0]]).max()


def test_joint_figures_refuse_bad_input(runs):
    a, s = runs["abrupt"], runs["smooth"]
    with pytest.raises(ValueError, match="kind must be"):
        af.arm_joint_figure(a, s, "jerk")
    with pytest.raises(ValueError, match="one time grid"):
        af.arm_joint_figure(a, simulate_arm(panda_example(dt=0.01), "smooth"))
    with pytest.raises(ValueError, match="abrupt must be a Result of an ArmScenario"):
        af.arm_velocity_figure(object(), s)


def test_the_clearance_figure_shows_both_runs_and_the_limit(runs):
    a, s = runs["abrupt"], runs["smooth"]
    fig = af.clearance_figure([a, s])
    ax = fig.axes[0]
    lines = ax.get_lines()
    assert np.array_equal(lines[0].get_ydata(), a.task_value)
    assert np.array_equal(lines[1].get_ydata(), s.task_value)
    assert lines[2].get_gid() == "limit"
    assert set(lines[2].get_ydata()) == {s.scenario.clearance_limit}
    assert f"smooth {s.task_value.min():.4f} m" in fig.get_suptitle()
    # the run held the limit: the smooth curve equals it over avoid collision
    avoid = s.condition == "avoid_collision"
    assert np.abs(lines[1].get_ydata()[avoid] - s.scenario.clearance_limit).max() <= 1e-9
    with pytest.raises(ValueError, match="at least one"):
        af.clearance_figure([])


# -- 3-D -------------------------------------------------------------------------------------

def _sphere_radii(collection, centre):
    verts = np.concatenate(list(collection._faces))   # matplotlib 3.11 (pinned) keeps them
    return np.linalg.norm(verts - centre, axis=1)


def test_the_3d_figure_draws_the_spheres_the_path_and_the_arm(runs):
    s = runs["smooth"]
    task = s.scenario.mechanism.tasks["clearance"]
    fig = af.arm_figure_3d(s)
    ax = fig.axes[0]
    surfaces = {c.get_gid(): c for c in ax.collections}
    r_obstacle = _sphere_radii(surfaces["obstacle"], task.centre)
    r_limit = _sphere_radii(surfaces["limit sphere"], task.centre)
    assert np.abs(r_obstacle - task.radius).max() <= 1e-12
    assert np.abs(r_limit - task.radius - s.scenario.clearance_limit).max() <= 1e-12
    assert surfaces["limit sphere"].get_alpha() < surfaces["obstacle"].get_alpha() < 1
    lines = {line.get_gid(): line for line in ax.get_lines()}
    samples = [0, *s.switches(), len(s.t) - 1]
    assert sorted(lines) == sorted(["tool path", "elbow path", *[f"arm {k}" for k in samples]])
    tool = np.array(lines["tool path"].get_data_3d()).T
    path = np.array([s.scenario.path(t)[0][:3, 3] for t in s.t])
    assert np.abs(tool - path).max() <= 1e-9                  # the tool followed the path
    arm = s.scenario.mechanism.arm
    elbow = np.array(lines["elbow path"].get_data_3d()).T
    assert np.abs(np.linalg.norm(elbow - task.centre, axis=1) - task.radius
                  - s.task_value).max() <= 1e-9               # the clearance, from the figure
    for k in samples:
        drawn = np.array(lines[f"arm {k}"].get_data_3d()).T
        assert np.array_equal(drawn, af.arm_polyline(arm, s.arm_q[k]))
    one = af.arm_figure_3d(s, samples=7).axes[0]
    assert [x.get_gid() for x in one.get_lines()][-1] == "arm 7"


@pytest.mark.parametrize("samples", [[], [-1], [10**6], [1.5]])
def test_the_3d_figure_refuses_bad_samples(runs, samples):
    with pytest.raises(ValueError, match="sample"):
        af.arm_figure_3d(runs["smooth"], samples=samples)


def test_a_planar_run_has_no_3d_figure():
    from p3rlib.p3r import Scenario

    r = simulate_arm(p3r_scenario(Scenario()), "abrupt")
    with pytest.raises(ValueError, match="spatial arm"):
        af.arm_figure_3d(r)


def test_sphere_mesh_is_on_the_sphere_and_checks_its_input():
    X, Y, Z = af.sphere_mesh([0.1, -0.2, 0.3], 0.25, n=12)
    d = np.sqrt((X - 0.1) ** 2 + (Y + 0.2) ** 2 + (Z - 0.3) ** 2)
    assert X.shape == (7, 13) and np.abs(d - 0.25).max() <= 1e-15
    assert Z.max() == pytest.approx(0.55) and Z.min() == pytest.approx(0.05)
    for bad in (dict(radius=-1.0), dict(radius=float("nan")), dict(n=3)):
        kw = {"centre": [0, 0, 0], "radius": 0.1, **bad}
        with pytest.raises(ValueError):
            af.sphere_mesh(**kw)


# -- the animation ---------------------------------------------------------------------------

def test_the_pair_redraws_both_arms_at_a_sample(runs):
    a, s = runs["abrupt"], runs["smooth"]
    pair = af.ArmPair3D(a, s)
    k = s.switches()[1]
    changed = pair.update(k)
    assert len(changed) == 5
    for chain, r in zip(pair.arms, (a, s), strict=True):
        drawn = np.array(chain.get_data_3d()).T
        assert np.abs(drawn - af.arm_polyline(r.scenario.mechanism.arm, r.arm_q[k])).max() \
            <= 1e-15
    assert pair.cursor.get_xdata()[0] == s.t[k]
    assert pair.axes[1].get_title().endswith(f"clearance {s.task_value[k]:.4f} m")
    assert str(s.condition[k]).replace("_", " ") in pair.axes[1].get_title()


def test_the_animation_embeds_one_png_per_frame(runs, monkeypatch):
    a, s = runs["abrupt"], runs["smooth"]
    frames = [0, a.switches()[0], 150]
    html = af.arm_animation(a, s, frames=frames)
    assert html_frame_count(html) == 3
    assert "font-awesome" not in html and 'alt="animation frame"' in html
    monkeypatch.setenv("P3RLIB_TEST_MODE", "1")
    assert html_frame_count(af.arm_animation(a, s)) == 4
    with pytest.raises(ValueError, match="sample index"):
        af.arm_animation(a, s, frames=[0, len(s.t)])
    with pytest.raises(ValueError, match="fit in"):
        af.arm_animation(a, s, frames=[0, 1], embed_limit_mb=1e-3)


def test_the_default_animation_frames_include_every_switch(runs, monkeypatch):
    from p3rlib.viz.animation import animation_frames

    monkeypatch.delenv("P3RLIB_TEST_MODE", raising=False)
    a, s = runs["abrupt"], runs["smooth"]
    frames = animation_frames(a, s, count=af.ARM_FRAMES)
    assert set(a.switches()) | set(s.switches()) <= set(frames)
    assert len(frames) <= af.ARM_FRAMES + len(a.switches()) + len(s.switches())


# -- the obstacle widget ---------------------------------------------------------------------

def test_the_moved_obstacle_figure_reports_the_smooth_run(monkeypatch):
    from p3rlib.arms import panda_layout

    a, s = af.panda_obstacle_runs(0.0, "y", 0.005)
    assert af.panda_obstacle_runs(0.0, "y", 0.005)[1] is s          # cached
    task = s.scenario.mechanism.tasks["clearance"]
    assert np.array_equal(task.centre, panda_layout().centre)
    moved = af.panda_obstacle_runs(-0.02, "x", 0.005)[1].scenario.mechanism.tasks["clearance"]
    assert np.abs(moved.centre - panda_layout().centre - [-0.02, 0, 0]).max() <= 1e-15
    fig = af.panda_obstacle_figure(0.0, "y", 0.005)
    title = fig.get_suptitle()
    first = ", ".join(f"{n.replace('_', ' ')} {t:.3f} s" for t, n in s.events()[1:])
    assert title.splitlines()[0] == (f"smooth: {first}; closest approach "
                                     f"{s.task_value.min():.4f} m")
    ax3d, tx = fig.axes
    (arm_line,) = [x for x in ax3d.get_lines() if x.get_gid() == "arm"]
    k = int(np.argmin(s.task_value))
    assert np.array_equal(np.array(arm_line.get_data_3d()).T,
                          af.arm_polyline(task.arm, s.arm_q[k]))
    assert np.array_equal(tx.get_lines()[0].get_ydata(), a.task_value)
    assert np.array_equal(tx.get_lines()[1].get_ydata(), s.task_value)


def test_the_moved_obstacle_figure_says_why_nothing_runs():
    far = af.panda_obstacle_figure(0.05, "y", 0.005).get_suptitle()
    s = af.panda_obstacle_runs(0.05, "y", 0.005)[1]
    assert s.events() == [(0.0, "monitoring")]
    assert far.startswith(f"no collision episode: closest approach {s.task_value.min():.4f} m")
    inside = af.panda_obstacle_figure(-0.15, "y", 0.005).get_suptitle()
    assert inside.startswith("cannot simulate: the start is already inside the limit")
    assert "\n" not in inside
    with pytest.raises(ValueError, match="axis must be"):
        af.panda_obstacle_figure(0.0, "w")
    with pytest.raises(ValueError, match="offset must be"):
        af.panda_obstacle_runs(float("nan"))


def test_a_live_figure_moves_the_obstacle():
    import ipywidgets as w

    from p3rlib.viz.widgets import LiveFigure

    slider = w.FloatSlider(value=0.0, min=-0.15, max=0.1, step=0.01)
    live = LiveFigure(af.panda_obstacle_figure, {"offset": slider},
                      fixed={"axis": "y", "dt": 0.005})
    before = live.last_figure.get_suptitle()
    slider.value = 0.05
    assert live.renders == 2
    assert live.last_figure.get_suptitle().startswith("no collision episode")
    slider.value = 0.0
    assert live.renders == 3 and live.last_figure.get_suptitle() == before


@pytest.fixture(scope="module")
def sweeps():
    from p3rlib.studies.arm_sweep import obstacle_sweep, offset_grid, panda_obstacle

    # one position that switches, one out of the elbow's way, one inside the limit at t = 0
    grid = offset_grid([0.0], [-0.15, 0.0, 0.05], [0.0, 0.01])
    make = panda_obstacle(dt=0.002)
    return {m: obstacle_sweep(make, grid, m) for m in ("abrupt", "smooth")}


def test_the_sweep_maps_colour_each_run_by_its_jump(sweeps):
    a, s = sweeps["abrupt"], sweeps["smooth"]
    assert len(a.failures) == 2 and np.isnan(a.jump[0, 2]).all() and (a.jump[0, 1] > 0).all()
    fig = af.obstacle_sweep_figure(a, s)
    for ax, sw in zip(fig.axes[:2], (a, s), strict=True):
        failed, jump = ax.collections  # the grey failures, then the jumps
        # cells in the order of the (y, z) grid, transposed as drawn: z rows, y columns
        got = np.ma.filled(jump.get_array(), np.nan).reshape(2, 3)
        assert np.allclose(got, sw.jump[0].T, equal_nan=True)
        grey = ~np.ma.getmaskarray(failed.get_array()).reshape(2, 3)
        assert grey.sum() == len(sw.failures) and grey[:, 0].all()
    norms = [ax.collections[1].norm for ax in fig.axes[:2]]
    assert norms[0] is norms[1]  # one colour scale for both methods
    assert norms[0].vmin == pytest.approx(np.nanmin(s.jump))
    assert norms[0].vmax == pytest.approx(np.nanmax(a.jump))
    assert fig.axes[0].get_xlabel() == "sphere offset along y (cm)"
    assert fig.axes[0].get_ylabel() == "sphere offset along z (cm)"
    legend = [t.get_text() for t in fig.axes[1].get_legend().get_texts()]
    assert legend == ["no switch", "no run (see failures)"]  # grey: the runs that raised


def test_the_sweep_maps_refuse_what_they_cannot_draw(sweeps):
    from p3rlib.studies.arm_sweep import obstacle_sweep, offset_grid, panda_obstacle

    a = sweeps["abrupt"]
    with pytest.raises(ValueError, match="must be an ObstacleSweep"):
        af.obstacle_sweep_figure(a, "smooth")
    with pytest.raises(ValueError, match="smooth must be a sweep of the smooth method"):
        af.obstacle_sweep_figure(a, a)
    with pytest.raises(ValueError, match="abrupt must be a sweep of the abrupt method"):
        af.obstacle_sweep_figure(sweeps["smooth"], a)
    line = obstacle_sweep(panda_obstacle(dt=0.002), offset_grid([0.0], [0.0, 0.01], [0.0]))
    with pytest.raises(ValueError, match="the same grid"):
        af.obstacle_sweep_figure(a, line)
    line_a = obstacle_sweep(panda_obstacle(dt=0.002), offset_grid([0.0], [0.0, 0.01], [0.0]),
                            "abrupt")
    with pytest.raises(ValueError, match="exactly two axes"):
        af.obstacle_sweep_figure(line_a, line)


def _drawn(fig):
    """Title, and the data of every line of both axes (3-D lines as (x, y, z) columns)."""
    ax3d, tx = fig.axes
    lines = [np.array(x.get_data_3d()).T for x in ax3d.get_lines()]
    lines += [np.array(x.get_xydata()) for x in tx.get_lines()]
    return fig.get_suptitle(), [ax.get_visible() for ax in fig.axes], lines


def test_prefetched_positions_draw_what_the_serial_runs_draw():
    from p3rlib.arms import panda_example, panda_layout

    dt, offsets, axes = 0.004, [-0.15, -0.02, 0.05], ["y", "z"]
    refused = 0
    for a in axes:
        for o in offsets:
            centre = panda_layout().centre.copy()
            centre["xyz".index(a)] += o
            try:
                panda_example(dt=dt, centre=centre)
            except ValueError:
                refused += 1
    assert refused >= 1                                      # -0.15 along y starts inside
    done = af.prefetch_panda_obstacle(offsets, axes, dt=dt)
    assert done == af.Prefetched(ran=6 - refused, kept=0, refused=refused)
    assert af.prefetch_panda_obstacle(offsets, axes, dt=dt) == af.Prefetched(0, 6, 0)
    for a in axes:
        for o in offsets:
            title, visible, lines = _drawn(af.panda_obstacle_figure(o, a, dt))   # the batch's
            af._VIEWS.pop((o, a, dt))
            title_s, visible_s, lines_s = _drawn(af.panda_obstacle_figure(o, a, dt))  # serial
            assert title == title_s and visible == visible_s and len(lines) == len(lines_s)
            for x, y in zip(lines, lines_s, strict=True):
                assert_allclose(x, y, rtol=0, atol=1e-9)


def test_the_kept_obstacle_drawing_draws_what_a_fresh_figure_draws():
    drawing = af.panda_obstacle_figure.drawing()
    for offset in (-0.15, 0.0, 0.05, -0.15, 0.01):       # through a refused position and back
        kept = _drawn(drawing.update(offset=offset, axis="y", dt=0.005))
        fresh = _drawn(af.panda_obstacle_figure(offset, "y", 0.005))
        assert kept[:2] == fresh[:2] and len(kept[2]) == len(fresh[2])
        for x, y in zip(kept[2], fresh[2], strict=True):
            assert np.array_equal(x, y)
    assert kept[1] == [True, True] and not _drawn(drawing.update(offset=-0.15))[1][0]


def test_prefetch_refuses_bad_positions():
    for bad, words in ((dict(axes="xy"), "axes must be a sequence"),
                       (dict(axes=["w"]), "axis must be one of"),
                       (dict(offsets=None), "offsets must be a sequence"),
                       (dict(offsets=[float("inf")]), "offset must be a finite length"),
                       (dict(offsets=["a"]), "offset must be a finite length"),
                       (dict(offsets=[True]), "offset must be a finite length"),
                       (dict(offsets=0.05), "offsets must be a sequence"),
                       (dict(axes=[["y"]]), "axis must be one of"),
                       (dict(dt=0.0), "dt must be a positive time step"),
                       (dict(dt=True), "dt must be a positive time step"),
                       (dict(progress="yes"), "progress must be True or False"),
                       (dict(offsets=np.linspace(-1, 1, 600)), "at most 512 are kept")):
        kw = {"offsets": [0.0], "axes": ["y"], "dt": 0.005, **bad}
        with pytest.raises(ValueError, match=words):
            af.prefetch_panda_obstacle(**kw)


def test_a_bad_call_leaves_the_kept_obstacle_drawing_as_it_was():
    drawing = af.panda_obstacle_figure.drawing()
    before = _drawn(drawing.update(offset=0.05, axis="y", dt=0.005))
    with pytest.raises(ValueError, match="axis must be one of"):
        drawing.update(offset=0.0, axis="w", dt=0.005)
    after = _drawn(drawing.fig)
    assert after[:2] == before[:2] and len(after[2]) == len(before[2])
    # -0.0 is the position 0.0 (one entry of the kept views, one title)
    assert af.panda_obstacle_figure(-0.0, "y", 0.005).get_suptitle().endswith(
        "sphere moved +0.000 m along y")
