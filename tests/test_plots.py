"""planner.plots: the PNG plots of a plan and of a sea state, read through matplotlib's own objects."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from liftplan.models.errors import LiftplanError
from liftplan.planner import plan_series, plots

def test_plots(plan, tmp_path):
    from PIL import Image

    written = plots.write_plots(plan, tmp_path)
    # every plot of a rigid load's plan at sea (swing.png only for a hanging load: tests/test_swing_view.py)
    assert {p.name for p in written} == set(plots.PLOT_FILES.values()) - {plots.PLOT_FILES["swing"]}
    for path in written:
        with Image.open(path) as img:
            assert img.format == "PNG" and img.size[0] > 500
            assert len(np.unique(np.asarray(img.convert("L")))) > 20         # not a blank canvas
    sea = plots.write_sea_plot(tmp_path / "sea.png", 2.0, 8.0, heading_deg=150.0, pedestal=(20, 5, 5))
    with Image.open(sea) as img:
        assert img.format == "PNG"
    assert not list(tmp_path.glob(".*.tmp")) and not list(tmp_path.glob(".*png"))


@pytest.fixture(scope="module")
def report(plan_path):
    """The load check of the plan (`liftplan check`): the limits the plots must show."""
    from liftplan.planner.check import check_plan
    return check_plan(plan_path)


@pytest.fixture(scope="module")
def figures(plan):
    """Every figure of the plan and the sea plot of its sea state, laid out as saved."""
    return {"joints": _drawn(plots.joints_figure(plan)), "forces": _drawn(plots.cylinder_forces_figure(plan)),
            "flows": _drawn(plots.flows_figure(plan)), "base": _drawn(plots.base_motion_figure(plan)),
            "sea": _drawn(plots.sea_figure(2.0, 8.0, heading_deg=150.0, pedestal=(20, 5, 5)))}


def _drawn(fig):
    """Lay the figure out as it is saved (Agg), so extents are those of the PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    return fig


def _line(ax, label):
    found = [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert len(found) == 1, (label, [ln.get_label() for ln in ax.get_lines()])
    return found[0]


def test_joints_figure_separates_angles_and_extensions(plan, figures):
    fig = figures["joints"]
    axes = fig.axes
    angle = [ax for ax in axes if ax.get_ylabel() == "joint angle (deg)"]
    ext = [ax for ax in axes if ax.get_ylabel() == "extension (mm)"]
    speed = [ax for ax in axes if ax.get_ylabel() == "angular speed (deg/s)"]
    ext_speed = [ax for ax in axes if ax.get_ylabel() == "extension speed (mm/s)"]
    assert len(angle) == len(ext) == len(speed) == len(ext_speed) == 1
    names = plan.crane.joint_names
    revolute = ["slew", "alpha", "phi"]                    # the default crane (models.crane's layout)
    assert [ln.get_label() for ln in angle[0].get_lines() if not ln.get_label().startswith("_")] == revolute
    assert [ln.get_label() for ln in ext[0].get_lines() if not ln.get_label().startswith("_")] == \
        ["tele_middle", "tele_inner"]
    # plotted in the unit the label says: the telescopes retract by their 1800 mm stroke, alpha turns 0 -> 40 deg
    tele = _line(ext[0], "tele_inner").get_ydata()
    assert tele[0] == pytest.approx(1800.0) and tele[-1] == pytest.approx(0.0, abs=1e-6)
    alpha = _line(angle[0], "alpha").get_ydata()
    assert alpha[-1] - alpha[0] == pytest.approx(40.0, abs=1e-6)
    np.testing.assert_allclose(_line(speed[0], "phi").get_ydata(), plan.v[:, names.index("phi")] * 180 / math.pi)
    # lines that coincide (both telescopes retract together) differ in dash pattern and marker, and their
    # markers sit at different samples
    for ax in axes:
        lines = [ln for ln in ax.get_lines() if not ln.get_label().startswith("_") and ln.get_gid() != "speed-limit"]
        styles = [(str(ln.get_linestyle()), ln.get_marker()) for ln in lines]
        assert len(set(styles)) == len(styles), styles
        starts = [ln.get_markevery()[0] for ln in lines]
        assert len(set(starts)) == len(starts), starts
    np.testing.assert_allclose(_line(ext[0], "tele_middle").get_ydata(), tele)     # they do coincide


def test_joints_figure_draws_each_speed_limit(figures):
    """Each joint's speed limit, from the crane file's own numbers (urdf/default_crane.toml: slew 25, alpha 15,
    phi 20 deg/s, both telescopes 0.5 m/s), at + and - on its speed axes, inside the axes; the telescopes retract
    at their limit, so their lines meet it."""
    import tomllib

    from liftplan.models.crane import default_crane_path

    toml = tomllib.loads(default_crane_path().read_text())
    deg_s = {"slew": toml["rotary_support"]["slew_speed_deg_s"], "alpha": toml["column"]["alpha_speed_deg_s"],
             "phi": toml["boom"]["phi_speed_deg_s"]}
    mm_s = 1e3 * toml["boom"]["middle"]["speed_m_s"]
    assert deg_s == {"slew": 25.0, "alpha": 15.0, "phi": 20.0} and mm_s == 500.0 == 1e3 * toml["boom"]["inner"]["speed_m_s"]
    by_label = {ax.get_ylabel(): ax for ax in figures["joints"].axes}
    for label, want in (("angular speed (deg/s)", deg_s), ("extension speed (mm/s)", {"tele_middle, tele_inner": mm_s})):
        ax = by_label[label]
        limits = [ln for ln in ax.get_lines() if ln.get_gid() == "speed-limit"]
        assert sorted(ln.get_ydata()[0] for ln in limits) == pytest.approx(sorted(s * v for v in want.values()
                                                                                   for s in (-1, 1)))
        for name, v in want.items():        # the legend entry names the joint(s) and the value
            (entry,) = [ln for ln in limits if ln.get_label().startswith(f"{name} speed limit")]
            assert entry.get_ydata()[0] == pytest.approx(v) and f"+-{v:g} " in entry.get_label()
        lo, hi = ax.get_ylim()
        assert lo < -max(want.values()) and hi > max(want.values())
    ext = by_label["extension speed (mm/s)"]
    assert _line(ext, "tele_inner").get_ydata().min() == pytest.approx(-mm_s, rel=1e-6)


def _segment_names(ax):
    tops = [child for child in ax.child_axes if child.get_gid() == "segment-names"]
    if not tops:
        return None
    (top,) = tops
    return list(top.get_xticks()), [label.get_text() for label in top.get_xticklabels()]


def test_segment_names_sit_on_the_segment_boundaries(plan, figures):
    segments = plan.raw["segments"]
    assert len(segments) == 2
    starts = [s["t_start_s"] for s in segments]
    for key in ("joints", "forces", "flows", "base"):
        fig = figures[key]
        top = fig.axes[0]
        ticks, labels = _segment_names(top)
        np.testing.assert_allclose(ticks, starts)
        assert labels == [s["name"] for s in segments]
        for ax in fig.axes:
            if ax.get_gid() == "segment-names" or not ax.get_lines():
                continue
            boundaries = sorted(ln.get_xdata()[0] for ln in ax.get_lines() if ln.get_gid() == "segment-boundary")
            np.testing.assert_allclose(boundaries, starts + [segments[-1]["t_end_s"]])


def test_cylinder_forces_show_push_pull_and_buckling_limits(figures, report):
    """Every panel draws the rod force, the push and pull capacity and the buckling limit at the rod's
    actual length, all as the load check (`planner.check.check_plan`) has them; + is push."""
    fig = figures["forces"]
    ld = report.loads
    assert len(fig.axes) - sum(ax.get_gid() == "segment-names" for ax in fig.axes) == len(ld.names) == 4
    assert "+ push" in fig.get_suptitle() and "- pull" in fig.get_suptitle()
    for k, name in enumerate(ld.names):
        ax = next(ax for ax in fig.axes if ax.get_ylabel().startswith(name))
        assert "(kN)" in ax.get_ylabel() and "+ push" in ax.get_ylabel()
        lines = {ln.get_gid(): ln for ln in ax.get_lines() if ln.get_gid()}
        np.testing.assert_allclose(lines["force"].get_ydata(), ld.force[:, k] / 1e3, rtol=1e-9, atol=1e-9)
        assert lines["push"].get_ydata()[0] == pytest.approx(report.push_capacity[k] / 1e3)
        assert lines["pull"].get_ydata()[0] == pytest.approx(-report.pull_capacity[k] / 1e3)
        # the buckling line is the allowance of the check: at its worst sample, and wherever the rod pushes
        # (allowance = push force / buckling utilisation)
        worst = report.limit(f"{name}.buckling")
        buckling = lines["buckling"].get_ydata()
        assert buckling[worst.index] == pytest.approx(worst.limit / 1e3, rel=1e-9)
        pushing = ld.force[:, k] > 1e3
        assert pushing.sum() > 10
        np.testing.assert_allclose(buckling[pushing], ld.force[pushing, k] / ld.buckling_utilisation[pushing, k] / 1e3,
                                   rtol=1e-9)
    # where it binds: the inner telescope's buckling allowance lies far below its push capacity
    k = ld.names.index("telescope_inner")
    ax = next(ax for ax in fig.axes if ax.get_ylabel().startswith("telescope_inner"))
    assert max(ln.get_ydata().max() for ln in ax.get_lines() if ln.get_gid() == "buckling") < \
        0.5 * report.push_capacity[k] / 1e3


def test_force_axes_hold_every_limit_line(figures, report):
    """Each panel's y range holds the force and every limit line drawn: push and pull capacity and the buckling
    allowance (the column cylinder's, 204 to 314 kN against a 268 kN push capacity, ran off the top before).
    The allowance's extremes come from the load check: force / buckling utilisation where the rod pushes."""
    fig = figures["forces"]
    ld = report.loads
    for k, name in enumerate(ld.names):
        ax = next(ax for ax in fig.axes if ax.get_ylabel().startswith(name))
        lo, hi = ax.get_ylim()
        for line in ax.get_lines():
            if line.get_gid() in ("force", "push", "pull", "buckling"):
                y = np.asarray(line.get_ydata(), dtype=float)
                assert lo <= y.min() and y.max() <= hi, (name, line.get_gid(), y.min(), y.max(), lo, hi)
        pushing = ld.force[:, k] > 1e3
        allowance = ld.force[pushing, k] / ld.buckling_utilisation[pushing, k] / 1e3
        assert hi >= allowance.max()
        assert not [t for t in ax.texts if t.get_gid() == "buckling-off-scale"]
    # the case that ran off the top: the column cylinder's allowance rises above its push capacity (its worst
    # sample, where the push force is largest, lies at the allowance's top)
    column = next(ax for ax in fig.axes if ax.get_ylabel().startswith("column_cylinder"))
    k = ld.names.index("column_cylinder")
    assert report.push_capacity[k] < report.limit("column_cylinder.buckling").limit <= 1e3 * column.get_ylim()[1]


def test_a_buckling_line_far_above_the_scale_is_labelled(plan, monkeypatch):
    """A short rod's allowance many times its push capacity would flatten the force: the axes keep the force's
    scale and a label in the panel states the allowance's highest value."""
    real = plan_series.buckling_allowance(plan)
    monkeypatch.setattr(plots, "buckling_allowance", lambda p: {n: 20.0 * a for n, a in real.items()})
    fig = _drawn(plots.cylinder_forces_figure(plan))
    series = plan_series.cylinder_series(plan)
    for name, c in series.items():
        ax = next(ax for ax in fig.axes if ax.get_ylabel().startswith(name))
        (label,) = [t for t in ax.texts if t.get_gid() == "buckling-off-scale"]
        highest = 20.0 * real[name].max() / 1e3
        assert f"up to {highest:.4g} kN" in label.get_text()
        assert ax.get_ylim()[1] == pytest.approx(1.15 * max(c.push, c.force.max()) / 1e3)
        assert ax.bbox.contains(*label.get_window_extent().get_points().mean(axis=0))


def _legend_free(ax) -> bool:
    """No line of the axes (as drawn, segments between samples included) enters the legend's box."""
    legend = ax.get_legend()
    box = legend.get_window_extent()
    return not any(ln.get_transform().transform_path(ln.get_path()).intersects_bbox(box, filled=False)
                   for ln in ax.get_lines())


def test_no_legend_covers_the_data(figures, report):
    legends = 0
    for fig in figures.values():
        for ax in fig.axes:
            if ax.get_legend() is not None:
                legends += 1
                assert _legend_free(ax), (fig.get_suptitle(), ax.get_ylabel())
    assert legends >= 12
    # flows: the pump flow plateau at the pump capacity (where the pump limit binds) is in the data
    ax = figures["flows"].axes[0]
    cap = next(ln for ln in ax.get_lines() if ln.get_gid() == "pump-capacity").get_ydata()[0]
    assert cap == pytest.approx(report.pump_capacity * 6e4)
    pump = next(ln for ln in ax.get_lines() if ln.get_gid() == "pump-flow").get_ydata()
    assert np.mean(pump > 0.99 * cap) > 0.2
    # a free corner is used where there is one (the RAO panels), else the legend goes outside the axes
    sea = figures["sea"]
    inside = [ax for ax in sea.axes if ax.get_legend() is not None and ax.get_legend().get_gid() != "outside"]
    assert inside
    for ax in inside:
        assert ax.bbox.contains(*ax.get_legend().get_window_extent().get_points().mean(axis=0))


def test_flows_show_each_valve_rating_the_crane_gives(plan, figures, tmp_path):
    """A crane file rating the middle telescope's valve section at 40 l/min (`valve_flow_lpm`): the flows plot
    draws that rating, inside the axes, and no other (the other sections have none of their own)."""
    import dataclasses

    from liftplan.models.crane import default_crane_path, load_crane

    text = default_crane_path().read_text()
    header = "[cylinders.telescope_middle]"
    assert text.count(header) == 1
    path = tmp_path / "valve_crane.toml"
    path.write_text(text.replace(header, header + "\nvalve_flow_lpm = 40.0", 1))
    fig = _drawn(plots.flows_figure(dataclasses.replace(plan, crane=load_crane(path))))
    ax = fig.axes[0]
    (valve,) = [ln for ln in ax.get_lines() if ln.get_gid() == "valve-rating"]
    assert valve.get_ydata()[0] == pytest.approx(40.0) and valve.get_label().startswith("telescope_middle valve")
    lo, hi = ax.get_ylim()
    assert lo < 40.0 < hi
    assert not [ln for ln in figures["flows"].axes[0].get_lines() if ln.get_gid() == "valve-rating"]   # the default


def _base_axes(fig) -> dict:
    return {ax.get_ylabel().replace("\n", " "): ax for ax in fig.axes if ax.get_gid() != "segment-names"}


def test_base_motion_is_heave_about_the_mean(plan, figures):
    axes = _base_axes(figures["base"])
    top, bottom = axes["vertical motion about the mean (m)"], axes["angle (deg)"]
    # heave of G: the base origin less R P (eq. 6.14), about its mean
    P = np.asarray(plan.raw["sea_state"]["pedestal_m"])
    zg = plan.base.position[:, 2] - np.einsum("mij,j->mi", plan.base.rotation, P)[:, 2]
    heave = _line(top, "heave of G").get_ydata()
    np.testing.assert_allclose(heave, zg - zg.mean(), atol=1e-9)
    base = _line(top, "crane base (pedestal)").get_ydata()
    np.testing.assert_allclose(base, plan.base.position[:, 2] - plan.base.position[:, 2].mean(), atol=1e-9)
    # roll and pitch in degrees: the rotation of the body y axis about x, of the x axis about y (small angles)
    R = plan.base.rotation
    np.testing.assert_allclose(_line(bottom, "roll").get_ydata(), np.degrees(np.arctan2(R[:, 2, 1], R[:, 2, 2])),
                               atol=1e-9)
    np.testing.assert_allclose(_line(bottom, "pitch").get_ydata(), np.degrees(-np.arcsin(R[:, 2, 0])), atol=1e-9)


def test_base_accelerations_beside_the_displacements(plan, figures):
    """The right column: the crane base's specific force less (0, 0, g) and its angular acceleration, in base
    axes. Both from the base's poses alone, by finite differences of the plan's base_motion samples: the
    specific force f = R^T (d2p/dt2 + g e_z) (what an accelerometer on the pedestal reads, g = 9.80665 m/s^2),
    the angular velocity from [w]x = R^T dR/dt and its derivative. The sea's envelope the plan was planned
    against is drawn at +- its half-widths (plan.json's sea_state.envelope)."""
    axes = _base_axes(figures["base"])
    force = axes["specific force less g e_z, base axes (m/s^2)"]
    angular = axes["angular acceleration, base axes (rad/s^2)"]
    h, g = 0.2, 9.80665                      # central differences 0.2 s apart (a wave period is 8 s)
    t = np.arange(plan.t[0] + 2 * h, plan.t[-1] - 2 * h, h / 4)
    pose = {k: plan.base.sample(t + k * h) for k in (-2, -1, 0, 1, 2)}
    a = (pose[1].position - 2 * pose[0].position + pose[-1].position) / h ** 2
    R = pose[0].rotation
    f = np.einsum("mji,mj->mi", R, a + [0.0, 0.0, g]) - [0.0, 0.0, g]

    def body_rate(k):                        # [w]x = R^T dR/dt at t + k h
        W = np.einsum("mji,mjk->mik", pose[k].rotation, (pose[k + 1].rotation - pose[k - 1].rotation) / (2 * h))
        return np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1)

    dw = (body_rate(1) - body_rate(-1)) / (2 * h)
    for i, (fl, wl) in enumerate(zip(("f_x", "f_y", "f_z - g"), ("about x", "about y", "about z"))):
        drawn = np.interp(t, plan.t, _line(force, fl).get_ydata())
        assert np.abs(drawn - f[:, i]).max() < 0.01 * np.abs(f[:, i]).max() + 1.5e-3, fl   # w x v: up to 6e-3
        drawn = np.interp(t, plan.t, _line(angular, wl).get_ydata())
        assert np.abs(drawn - dw[:, i]).max() < 0.03 * np.abs(dw[:, i]).max() + 5e-5, wl
    assert np.ptp(f[:, 2]) > 0.2 and np.abs(dw[:, 1]).max() > 5e-3     # the sea moves the base
    env = plan.raw["sea_state"]["envelope"]
    for ax, key in ((force, "specific_force_m_s2"), (angular, "angular_acceleration_rad_s2")):
        lo, hi = ax.get_ylim()
        for i, axis in enumerate("xyz"):
            lines = [ln for ln in ax.get_lines() if ln.get_gid() == f"envelope.{key}.{axis}"]
            assert sorted(ln.get_ydata()[0] for ln in lines) == pytest.approx([-env[key][i], env[key][i]])
            assert lo < -env[key][i] and env[key][i] < hi
    # beside the displacements: the same rows, the accelerations to the right
    disp = axes["vertical motion about the mean (m)"]
    assert disp.get_position().y0 == pytest.approx(force.get_position().y0)
    assert disp.get_position().x1 < force.get_position().x0


UNIT = re.compile(r"\((m|mm|deg|kN|s|l/min|m/m|deg/m|deg/s|mm/s|rad/s|m/s\^2|rad/s\^2|m\^2 s/rad|deg\^2 s/rad)\)")


def test_every_axis_has_units(figures):
    for fig in figures.values():
        for ax in fig.axes:
            if ax.get_gid() == "segment-names":
                continue
            assert UNIT.search(ax.get_ylabel()), (fig.get_suptitle(), ax.get_ylabel())
            shows_ticks = any(t.get_visible() and t.get_text() for t in ax.get_xticklabels())
            if shows_ticks:
                assert UNIT.search(ax.get_xlabel()), (fig.get_suptitle(), ax.get_ylabel(), ax.get_xlabel())


def test_sea_plot_spectrum_reads_its_peak_at_2_pi_over_tp(figures):
    """The spectrum spans both columns: read against its own frequency ticks (as a reader does: the tick
    labels' numbers at their positions), its peak sits at omega_p = 2 pi / Tp = 0.785 rad/s for Tp 8 s, not at
    the 1.65 rad/s the half-width panels' ticks below gave. The drawn spectrum's largest value and the marked
    peak both lie there (within the spectrum's frequency step)."""
    fig = figures["sea"]
    wave = next(ax for ax in fig.axes if ax.get_ylabel() == "S_zeta (m^2 s/rad)")
    omega_p = 2 * math.pi / 8.0
    omega, density = _line(wave, "S_zeta").get_xydata().T
    step = np.diff(omega).max()
    assert abs(omega[np.argmax(density)] - omega_p) <= step
    (peak,) = [ln for ln in wave.get_lines() if ln.get_gid() == "peak"]
    assert peak.get_xdata()[0] == pytest.approx(omega_p) and "0.785 rad/s" in peak.get_label()
    assert UNIT.search(wave.get_xlabel()) and "omega" in wave.get_xlabel()
    ticks = [(t.get_loc(), t.label1.get_text()) for t in wave.xaxis.get_major_ticks()
             if t.label1.get_visible() and t.label1.get_text()]
    assert len(ticks) >= 4, "the spectrum panel shows no frequency tick labels"
    lo, hi = wave.get_xlim()
    ticks = [(loc, float(text.replace("\u2212", "-"))) for loc, text in ticks if lo <= loc <= hi]
    at = [wave.transData.transform((loc, 0.0))[0] for loc, _ in ticks]
    read = np.interp(wave.transData.transform((omega[np.argmax(density)], 0.0))[0], at, [v for _, v in ticks])
    assert read == pytest.approx(omega_p, abs=step)


def test_sea_plot_rao_translations_and_rotations_on_separate_axes(figures):
    """The RAO panel: heave and the pedestal's vertical motion in m/m on one axes, roll and pitch in deg/m
    on another. Long waves lift the barge with them (heave RAO -> 1 as omega -> 0, Journee & Massie 6.3)."""
    from liftplan.models.seakeeping.vessel import default_barge

    fig = figures["sea"]
    by_label = {ax.get_ylabel(): ax for ax in fig.axes}
    m = by_label["|RAO| of translations (m/m)"]
    deg = by_label["|RAO| of rotations (deg/m)"]
    assert {ln.get_label() for ln in m.get_lines()} == {"heave", "pedestal z at [20.0, 5.0, 5.0] m"}
    assert {ln.get_label() for ln in deg.get_lines()} == {"roll", "pitch"}
    omega, heave = _line(m, "heave").get_xydata().T
    assert omega[0] < 0.2 and heave[0] == pytest.approx(1.0, abs=0.02)
    # in degrees per metre: the barge's own roll and pitch RAOs (rad/m) at the plotted frequencies, times
    # 180/pi (within the plot's interpolation of a 600-frequency table across the roll resonance)
    exact = default_barge().rao_table(omega, [150.0]).interpolate(omega, [150.0])[:, 0, :]
    for dof, name in ((3, "roll"), (4, "pitch")):
        want = np.degrees(np.abs(exact[:, dof]))
        assert np.abs(_line(deg, name).get_ydata() - want).max() < 0.05 * want.max()
    assert {"S_r of translations (m^2 s/rad)", "S_r of rotations (deg^2 s/rad)"} <= set(by_label)


_json = st.recursive(st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats() | st.text(max_size=5),
                     lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner, max_size=4),
                     max_leaves=12)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from(["force_N", "capacity_push_N", "capacity_pull_N", "flow_m3s", "utilisation_max",
                            "buckling_utilisation_max"]), value=_json | st.lists(st.floats(), min_size=1, max_size=3),
       pump=_json, segments=_json, edit=st.sampled_from(["replace", "resize", "poke"]),
       x=st.sampled_from([math.nan, math.inf, -math.inf]) | st.floats(),
       envelope=_json | st.fixed_dictionaries({"specific_force_m_s2": st.lists(st.floats(), max_size=4),
                                                "angular_acceleration_rad_s2": st.lists(st.floats(), max_size=4)}))
def test_plot_inputs_from_any_plan_json_are_read_or_refused(plan, key, value, pump, segments, edit, x, envelope):
    """What the plots read from a user's plan.json (cylinder and pump blocks, segments, the sea's envelope): valid
    data as written,
    anything else a LiftplanError naming the key, never another exception or a NaN let through."""
    import copy
    import dataclasses

    raw = copy.deepcopy(plan.raw)
    block = raw["cylinders"]["boom_cylinder"]
    if edit != "replace" and key in ("force_N", "flow_m3s"):   # one time series of the right length, one value
        block[key] = list(block[key]) * 2 if edit == "resize" else [x] + list(block[key])[1:]   # changed
    else:
        block[key] = value
    raw["pump"], raw["segments"] = pump, segments
    raw["sea_state"] = dict(raw["sea_state"], envelope=envelope)
    edited = dataclasses.replace(plan, raw=raw)
    try:
        series = plan_series.cylinder_series(edited)
    except LiftplanError as err:
        assert "cylinders" in str(err)
    else:
        c = series["boom_cylinder"]
        assert np.all(np.isfinite(c.force)) and c.force.shape == plan.t.shape and c.push > 0 and c.pull > 0
        assert c.flow is None or (np.all(np.isfinite(c.flow)) and c.flow.shape == plan.t.shape)
    try:
        flow, cap = plan_series.pump_series(edited)
    except LiftplanError as err:
        assert "pump" in str(err)
    else:
        assert flow is None or (np.all(np.isfinite(flow)) and flow.shape == plan.t.shape)
        assert cap is None or (math.isfinite(cap) and cap > 0)
    try:
        found = plan_series.plan_segments(edited)
    except LiftplanError as err:
        assert "segments" in str(err)
    else:
        assert all(isinstance(name, str) and math.isfinite(t0) and math.isfinite(t1) for name, t0, t1 in found)
    try:
        env = plan_series.sea_envelope(edited)
    except LiftplanError as err:
        assert "sea_state.envelope" in str(err)
    else:
        assert env is None or all(h.shape == (3,) and np.all(np.isfinite(h)) and np.all(h >= 0) for h in env.values())
