"""planner.scene and planner.html: the meshcat scene of a real plan, its static HTML and overlay, `liftplan view`."""
from __future__ import annotations

import base64
import json
import re
import subprocess
import sys

import numpy as np
import pytest
import umsgpack

from liftplan.models.errors import LiftplanError
from liftplan.planner import html, scene
from liftplan.planner.planfile import Plan
from liftplan.planner.plan_series import vessel_poses


def decoded_commands(html: str) -> list[dict]:
    """The meshcat drawing commands embedded in an exported HTML file."""
    block = re.search(r"var commands = \[(.*?)\];", html, re.S).group(1)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r'"([A-Za-z0-9+/=]+)"', block)]


@pytest.fixture(scope="module")
def exported(plan_path, tmp_path_factory):
    out = tmp_path_factory.mktemp("html") / "plan.html"
    html.export_html(plan_path, out)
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
    comps, start = scene.sea_components(plan)
    times = plan.t[::8]
    verts, normals, faces = scene.sea_surface(plan, times, grid=(5, 5), extent=(40.0, 40.0))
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
    poses = vessel_poses(plan, plan.t)
    p = np.asarray(plan.raw["sea_state"]["pedestal_m"])
    base = poses[:, :3, 3] + np.einsum("mij,j->mi", poses[:, :3, :3], p)
    np.testing.assert_allclose(base, plan.base.position, atol=1e-9)
    np.testing.assert_allclose(poses[:, :3, :3], plan.base.rotation, atol=1e-9)


def test_cylinders_span_their_attachment_frames(plan):
    motion = scene.crane_motion(plan.crane, plan.q[::40])
    lengths = {c.name: np.linalg.norm(motion.cylinder_ends[:, i, 1] - motion.cylinder_ends[:, i, 0], axis=1)
               for i, c in enumerate(plan.crane.cylinders)}
    for shape, cyl in zip(scene._cylinder_shapes(plan.crane, lengths), plan.crane.cylinders):
        length = lengths[cyl.name]
        assert np.all(shape.barrel_length + shape.rod_length > length)      # barrel and rod always overlap
        assert np.all(shape.rod_length < length)                             # the rod never passes the base eye
        assert shape.barrel_radius > shape.rod_radius


def test_utilisation_colours():
    assert scene.utilisation_colour(0.0) == pytest.approx((0.10, 0.65, 0.20))
    assert scene.utilisation_colour(1.0) == pytest.approx((0.85, 0.08, 0.08))
    assert scene.utilisation_colour(3.0) == pytest.approx((0.85, 0.08, 0.08))
    reds = [scene.utilisation_colour(u)[0] for u in np.linspace(0, 0.5, 6)]
    assert reds == sorted(reds)


def test_bare_urdf_crane_gets_bones(ur5):
    t = np.linspace(0, 2, 21)
    q = np.outer(np.sin(t), np.ones(ur5.nq)) * 0.5
    p = Plan("ur5-plan.json", ur5, t, q, np.gradient(q, t, axis=0), np.zeros_like(q), 0.0, None, {})
    vis = scene.build_scene(p, show_progress=False)
    commands = decoded_commands(html.scene_html(vis.window))
    paths = [c["path"] for c in commands if c["type"] == "set_object"]
    assert sum("/bone" in x for x in paths) >= 5
    assert "/meshcat/liftplan/sea" in paths                                   # calm: a flat sea


@pytest.fixture(scope="module")
def report(plan_path):
    """The load check of the plan (`liftplan check`): the limits the plots must show."""
    from liftplan.planner.check import check_plan
    return check_plan(plan_path)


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


def test_bad_input(plan_path, tmp_path):
    with pytest.raises(LiftplanError, match="not writable"):
        html.export_html(plan_path, tmp_path / "missing" / "plan.html")
    foreign = tmp_path / "foreign.json"
    doc = json.loads(plan_path.read_text())
    doc["joint_names"] = ["shoulder", "elbow"]
    foreign.write_text(json.dumps(doc))
    with pytest.raises(LiftplanError, match="joint_names"):
        html.export_html(foreign, tmp_path / "plan.html")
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
