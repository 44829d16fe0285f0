"""planner.visual: the meshcat scene of a real plan, its static HTML, the plots, `liftplan view`."""
from __future__ import annotations

import base64
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
import umsgpack
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from liftplan.models.errors import LiftplanError
from liftplan.planner import visual
from liftplan.planner.planfile import Plan, read_plan
@pytest.fixture(scope="module")
def plan_path(tmp_path_factory):
    """The default lift (moderate sea) planned with toppra and written as plan.json."""
    from liftplan.planner.lift import plan_lift_toppra, read_lift
    from liftplan.planner.planfile import write_plan

    planned = plan_lift_toppra(read_lift())
    assert planned.result.feasible
    path = tmp_path_factory.mktemp("plan") / "plan.json"
    write_plan(path, planned.doc)
    return path


@pytest.fixture(scope="module")
def plan(plan_path):
    return read_plan(plan_path)


def decoded_commands(html: str) -> list[dict]:
    """The meshcat drawing commands embedded in an exported HTML file."""
    block = re.search(r"var commands = \[(.*?)\];", html, re.S).group(1)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r'"([A-Za-z0-9+/=]+)"', block)]


@pytest.fixture(scope="module")
def exported(plan_path, tmp_path_factory):
    out = tmp_path_factory.mktemp("html") / "plan.html"
    visual.export_html(plan_path, out)
    text = out.read_text()
    return text, decoded_commands(text)


def test_html_is_self_contained_and_holds_the_scene(exported, plan):
    text, commands = exported
    assert "MeshCat.Viewer" in text and "<script src=" not in text and "http://" not in text.split("<script>")[0]
    meta = json.loads(re.search(r'id="liftplan-scene">(.*?)</script>', text, re.S).group(1))
    assert meta["frames"] > 100 and meta["duration_s"] == pytest.approx(plan.t[-1] - plan.t[0])
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    for path in ("sea", "vessel/hull", "vessel/deck", "vessel/crane/pedestal", "vessel/crane/joint_alpha/column",
                 "vessel/crane/joint_tele_inner/boom_inner", "vessel/crane/hook/load"):
        assert f"/meshcat/liftplan/{path}" in objects, path
    for cyl in plan.crane.cylinders:
        assert f"/meshcat/liftplan/vessel/crane/cylinders/{cyl.name}/barrel" in objects
        assert f"/meshcat/liftplan/vessel/crane/cylinders/{cyl.name}/rod" in objects
    assert commands[-1]["type"] == "set_animation"   # after every object it animates
    hull = next(c for c in commands if c["path"] == "/meshcat/liftplan/vessel/hull")["object"]["geometries"][0]
    assert (hull["width"], hull["height"]) == (80.0, 18.0)     # the default barge, length x beam


def test_animation_tracks(exported, plan):
    _, commands = exported
    clips = {a["path"]: a["clip"] for a in commands[-1]["animations"]}
    vessel = clips["/meshcat/liftplan/vessel"]
    names = {t["name"] for t in vessel["tracks"]}
    assert names == {".position", ".quaternion"}
    pos = next(t for t in vessel["tracks"] if t["name"] == ".position")["keys"]
    heave = np.array([k["value"][2] for k in pos])
    assert np.ptp(heave) > 0.05                                   # the vessel moves in the sea
    # the telescope sections slide: boom_middle's joint moves along the boom by the planned stroke
    tele = clips["/meshcat/liftplan/vessel/crane/joint_tele_middle"]
    p = np.array([k["value"] for k in next(t for t in tele["tracks"] if t["name"] == ".position")["keys"]])
    stroke = plan.q[0, 3] - plan.q[-1, 3]
    assert np.linalg.norm(p[0] - p[-1]) > 0.5 * stroke
    # barrels change colour with the utilisation; the sea blends its keyframes
    colour = clips["/meshcat/liftplan/vessel/crane/cylinders/boom_cylinder/barrel/<object>"]["tracks"]
    assert colour[0]["name"] == ".material.color" and colour[0]["type"] == "color"
    values = np.array([k["value"] for k in colour[0]["keys"]])
    assert np.ptp(values, axis=0).max() > 0.05
    sea = clips["/meshcat/liftplan/sea/<object>"]["tracks"]
    assert len(sea) > 10 and all(t["name"].startswith(".morphTargetInfluences[") for t in sea)


def test_sea_surface_is_the_plans_realisation(plan):
    """The drawn sea is the wave that moved the vessel in the plan. Each regular component of the surface,
    carried through the barge's heave RAO (Journee & Massie eq. 6.9-6.11: heave = Re H_3 zeta_a e^{i(omega_e t
    + eps)}, summed), gives the heave of G in the plan's own base_motion record (G = B - R P, eq. 6.14); and
    the surface at G is the sum of the components themselves (eq. 6.9 at x = y = 0). Nothing here restates
    how long a record the planner realises: a surface drawn from another record than the plan's fails."""
    from liftplan.models.seakeeping.vessel import default_barge

    sea = plan.raw["sea_state"]
    assert sea["vessel"] is None and sea["speed_m_s"] == 0.0          # the built-in barge, no forward speed
    comps, start = visual._components(plan)
    times = plan.t[::8]
    verts, normals, faces = visual.sea_surface(plan, times, grid=(5, 5), extent=(40.0, 40.0))
    centre = 12                                                   # the middle vertex of a 5 x 5 grid: (0, 0)
    assert np.allclose(verts[0, centre, :2], 0.0)
    zeta = comps.amplitude * np.exp(1j * comps.phase)             # complex amplitude of each component at G
    E = np.exp(1j * np.outer(times + start, comps.omega_e))
    np.testing.assert_allclose(verts[:, centre, 2], (E @ zeta).real, atol=1e-9)
    barge = default_barge()
    omega, which = np.unique(comps.omega, return_inverse=True)   # snapped to FFT bins: some coincide
    H3 = barge.rao_table(omega, [sea["heading_deg"]]).interpolate(omega, [sea["heading_deg"]])[which, 0, 2]
    heave = (E @ (zeta * H3)).real
    base = plan.base.sample(times)
    g_heave = base.position[:, 2] - np.einsum("mij,j->mi", base.rotation, sea["pedestal_m"])[:, 2] - barge.zg
    assert np.ptp(g_heave) > 0.1
    np.testing.assert_allclose(heave, g_heave, atol=2e-3)
    assert np.ptp(verts[:, :, 2]) > 0.3                          # Hs 2 m
    assert np.allclose(np.linalg.norm(normals, axis=2), 1.0) and faces.shape == (2 * 4 * 4, 3)


def test_vessel_pose_composes_the_base_pose_with_the_pedestal(plan):
    poses = visual.vessel_poses(plan, plan.t)
    p = np.asarray(plan.raw["sea_state"]["pedestal_m"])
    base = poses[:, :3, 3] + np.einsum("mij,j->mi", poses[:, :3, :3], p)
    np.testing.assert_allclose(base, plan.base.position, atol=1e-9)
    np.testing.assert_allclose(poses[:, :3, :3], plan.base.rotation, atol=1e-9)


def test_cylinders_span_their_attachment_frames(plan):
    motion = visual.crane_motion(plan.crane, plan.q[::40])
    lengths = {c.name: np.linalg.norm(motion.cylinder_ends[:, i, 1] - motion.cylinder_ends[:, i, 0], axis=1)
               for i, c in enumerate(plan.crane.cylinders)}
    for shape, cyl in zip(visual._cylinder_shapes(plan.crane, lengths), plan.crane.cylinders):
        length = lengths[cyl.name]
        assert np.all(shape.barrel_length + shape.rod_length > length)      # barrel and rod always overlap
        assert np.all(shape.rod_length < length)                             # the rod never passes the base eye
        assert shape.barrel_radius > shape.rod_radius


def test_utilisation_colours():
    assert visual.utilisation_colour(0.0) == pytest.approx((0.10, 0.65, 0.20))
    assert visual.utilisation_colour(1.0) == pytest.approx((0.85, 0.08, 0.08))
    assert visual.utilisation_colour(3.0) == pytest.approx((0.85, 0.08, 0.08))
    reds = [visual.utilisation_colour(u)[0] for u in np.linspace(0, 0.5, 6)]
    assert reds == sorted(reds)


def test_bare_urdf_crane_gets_bones(ur5):
    t = np.linspace(0, 2, 21)
    q = np.outer(np.sin(t), np.ones(ur5.nq)) * 0.5
    p = Plan("ur5-plan.json", ur5, t, q, np.gradient(q, t, axis=0), np.zeros_like(q), 0.0, None, {})
    vis = visual.build_scene(p, show_progress=False)
    commands = decoded_commands(vis.static_html())
    paths = [c["path"] for c in commands if c["type"] == "set_object"]
    assert sum("/bone" in x for x in paths) >= 5
    assert "/meshcat/liftplan/sea" in paths                                   # calm: a flat sea


def test_plots(plan, tmp_path):
    from PIL import Image

    written = visual.write_plots(plan, tmp_path)
    assert {p.name for p in written} == set(visual.PLOT_FILES.values())
    for path in written:
        with Image.open(path) as img:
            assert img.format == "PNG" and img.size[0] > 500
            assert len(np.unique(np.asarray(img.convert("L")))) > 20         # not a blank canvas
    sea = visual.write_sea_plot(tmp_path / "sea.png", 2.0, 8.0, heading_deg=150.0, pedestal=(20, 5, 5))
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
    return {"joints": _drawn(visual.joints_figure(plan)), "forces": _drawn(visual.cylinder_forces_figure(plan)),
            "flows": _drawn(visual.flows_figure(plan)), "base": _drawn(visual.base_motion_figure(plan)),
            "sea": _drawn(visual.sea_figure(2.0, 8.0, heading_deg=150.0, pedestal=(20, 5, 5)))}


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
        lines = [ln for ln in ax.get_lines() if not ln.get_label().startswith("_")]
        styles = [(str(ln.get_linestyle()), ln.get_marker()) for ln in lines]
        assert len(set(styles)) == len(styles), styles
        starts = [ln.get_markevery()[0] for ln in lines]
        assert len(set(starts)) == len(starts), starts
    np.testing.assert_allclose(_line(ext[0], "tele_middle").get_ydata(), tele)     # they do coincide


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


def test_base_motion_is_heave_about_the_mean(plan, figures):
    fig = figures["base"]
    top, bottom = [ax for ax in fig.axes if ax.get_gid() != "segment-names"]
    assert top.get_ylabel().replace("\n", " ") == "vertical motion about the mean (m)"
    assert bottom.get_ylabel() == "angle (deg)"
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


UNIT = re.compile(r"\((m|mm|deg|kN|s|l/min|m/m|deg/m|deg/s|mm/s|rad/s|m\^2 s/rad|deg\^2 s/rad)\)")


def test_every_axis_has_units(figures):
    for fig in figures.values():
        for ax in fig.axes:
            if ax.get_gid() == "segment-names":
                continue
            assert UNIT.search(ax.get_ylabel()), (fig.get_suptitle(), ax.get_ylabel())
            shows_ticks = any(t.get_visible() and t.get_text() for t in ax.get_xticklabels())
            if shows_ticks:
                assert UNIT.search(ax.get_xlabel()), (fig.get_suptitle(), ax.get_ylabel(), ax.get_xlabel())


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


def test_html_overlay_shows_time_and_utilisation(exported, report):
    """plan.html carries, per animation frame, the plan time and each cylinder's force and buckling
    utilisation (what its overlay shows as the animation runs), equal to the load check's at that time."""
    text, _ = exported
    assert '<div id="liftplan-overlay">' in text and "window.liftplanOverlay" in text
    meta = json.loads(re.search(r'id="liftplan-scene">(.*?)</script>', text, re.S).group(1))
    o = meta["overlay"]
    t = np.asarray(o["t_s"])
    assert o["fps"] == meta["fps"] and len(t) == meta["frames"]
    np.testing.assert_allclose(t[:-1], report.t[0] + np.arange(len(t) - 1) / o["fps"], atol=1e-4)
    assert t[-1] == pytest.approx(report.t[-1], abs=1e-4)
    t = np.append(report.t[0] + np.arange(len(t) - 1) / o["fps"], report.t[-1])   # unrounded, for steep parts
    assert [s[0] for s in o["segments"]] == ["retract sections", "synchronous boom and column"]
    ld = report.loads
    for k, name in enumerate(ld.names):
        c = o["cylinders"][name]
        # force over the capacity in its direction, the force taken linearly between samples (so a force
        # changing sign between two samples passes zero, as the barrel colour does)
        f = np.interp(t, report.t, ld.force[:, k])
        cap = np.where(f >= 0, report.push_capacity[k], report.pull_capacity[k])
        np.testing.assert_allclose(c["force"], np.abs(f) / cap, atol=2e-4)
        np.testing.assert_allclose(c["buckling"], np.interp(t, report.t, ld.buckling_utilisation[:, k]), atol=2e-4)
    worst = report.limit("telescope_inner.buckling")
    assert max(o["cylinders"]["telescope_inner"]["buckling"]) == pytest.approx(worst.utilisation_max, abs=0.05)


_json = st.recursive(st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats() | st.text(max_size=5),
                     lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner, max_size=4),
                     max_leaves=12)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from(["force_N", "capacity_push_N", "capacity_pull_N", "flow_m3s", "utilisation_max",
                            "buckling_utilisation_max"]), value=_json | st.lists(st.floats(), min_size=1, max_size=3),
       pump=_json, segments=_json, edit=st.sampled_from(["replace", "resize", "poke"]),
       x=st.sampled_from([math.nan, math.inf, -math.inf]) | st.floats())
def test_plot_inputs_from_any_plan_json_are_read_or_refused(plan, key, value, pump, segments, edit, x):
    """What the plots read from a user's plan.json (cylinder and pump blocks, segments): valid data as written,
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
    edited = dataclasses.replace(plan, raw=raw)
    try:
        series = visual.cylinder_series(edited)
    except LiftplanError as err:
        assert "cylinders" in str(err)
    else:
        c = series["boom_cylinder"]
        assert np.all(np.isfinite(c.force)) and c.force.shape == plan.t.shape and c.push > 0 and c.pull > 0
        assert c.flow is None or (np.all(np.isfinite(c.flow)) and c.flow.shape == plan.t.shape)
    try:
        flow, cap = visual.pump_series(edited)
    except LiftplanError as err:
        assert "pump" in str(err)
    else:
        assert flow is None or (np.all(np.isfinite(flow)) and flow.shape == plan.t.shape)
        assert cap is None or (math.isfinite(cap) and cap > 0)
    try:
        found = visual.plan_segments(edited)
    except LiftplanError as err:
        assert "segments" in str(err)
    else:
        assert all(isinstance(name, str) and math.isfinite(t0) and math.isfinite(t1) for name, t0, t1 in found)


def test_bad_input(plan_path, tmp_path):
    with pytest.raises(LiftplanError, match="not writable"):
        visual.export_html(plan_path, tmp_path / "missing" / "plan.html")
    foreign = tmp_path / "foreign.json"
    doc = json.loads(plan_path.read_text())
    doc["joint_names"] = ["shoulder", "elbow"]
    foreign.write_text(json.dumps(doc))
    with pytest.raises(LiftplanError, match="joint_names"):
        visual.export_html(foreign, tmp_path / "plan.html")
    assert not (tmp_path / "plan.html").exists()


def _liftplan(*args):
    return subprocess.run([sys.executable, "-m", "liftplan", *args], capture_output=True, text=True, timeout=120)


def test_cli_view(plan_path, tmp_path):
    out = tmp_path / "view.html"
    r = _liftplan("view", str(plan_path), "--html", str(out))
    assert r.returncode == 0, r.stderr
    assert "MeshCat.Viewer" in out.read_text()
    bad = tmp_path / "bad.json"
    bad.write_text("{ not json")
    for args in (["view", str(bad), "--html", str(tmp_path / "x.html")],
                 ["view", str(plan_path), "--html", str(tmp_path / "no" / "x.html")]):
        r = _liftplan(*args)
        assert r.returncode == 2 and "Traceback" not in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("liftplan: error:")
    r = _liftplan("view", "--help")
    assert r.returncode == 0 and "example:" in r.stdout and "--html" in r.stdout


def test_every_subcommand_help_shows_an_example():
    from liftplan.planner.cli import COMMANDS, build_parser

    parser = build_parser()
    for name in COMMANDS:
        sub = parser._subparsers._group_actions[0].choices[name]
        assert "example:\n  liftplan " in sub.format_help(), name


def test_progress_is_quiet_for_fast_work_and_reports_slow_work():
    import io

    from liftplan.planner.progress import Progress, progress

    stream = io.StringIO()
    assert list(progress(range(5), "fast", stream=stream)) == list(range(5))
    assert stream.getvalue() == ""
    stream = io.StringIO()
    with Progress(4, "slow", stream=stream, delay=0.0) as bar:
        for _ in range(4):
            bar.update()
    text = stream.getvalue()
    assert "slow" in text and "4/4" in text
    # into a log (not a terminal): the first and the final state of a fast task, not a line per step, and the
    # final line is kept
    stream = io.StringIO()
    with Progress(100, "many", stream=stream, delay=0.0) as bar:
        for _ in range(100):
            bar.update()
    draws = [d for d in stream.getvalue().replace("\r", "\n").splitlines() if d.strip()]
    assert 1 <= len(draws) <= 3, draws
    assert draws[-1].startswith("many: 100%") and "100/100" in draws[-1] and stream.getvalue().endswith("\n")
