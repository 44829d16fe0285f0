"""The exported plan.html in a real browser (headless Chromium, Debian's `chromium` package).

Two checks: the page loads without JavaScript errors and builds the scene (an instrumented copy
records `error` events, unhandled promise rejections and console.error calls, steps the animation
and renders twice, counts the meshes in the three.js scene and writes all of it into the DOM, which
`--dump-dom` returns); and the WebGL canvas shows the scene: its screenshot differs from the screenshot of an empty meshcat scene's static HTML in a
substantial share of pixels. Skipped only on request (LIFTPLAN_NO_BROWSER=1); a missing browser fails.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from liftplan.planner.html import empty_scene_html, export_html
from liftplan.planner.scene import DEFAULT_FPS


def _browser() -> str | None:
    for name in ("/usr/bin/chromium", "chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


BROWSER = _browser()
# Where no Chromium can be installed, LIFTPLAN_NO_BROWSER=1 skips these tests with that reason; without
# the switch a missing browser fails them, so CI cannot pass without the browser test having run.
NO_BROWSER = os.environ.get("LIFTPLAN_NO_BROWSER") == "1"
pytestmark = pytest.mark.skipif(NO_BROWSER, reason="LIFTPLAN_NO_BROWSER=1: no browser on this machine")


@pytest.fixture(autouse=True)
def _browser_installed():
    assert BROWSER is not None, ("no Chromium browser installed (Debian: apt-get install chromium); "
                                 "set LIFTPLAN_NO_BROWSER=1 to skip the browser tests deliberately")

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--enable-unsafe-swiftshader", "--window-size=1280,800"]

# Recorded before the page's own scripts run; the result lands in the DOM that --dump-dom prints.
PROBE = """<script>
window.__errors = [];
window.addEventListener("error", function (e) { window.__errors.push("error: " + e.message); });
window.addEventListener("unhandledrejection", function (e) { window.__errors.push("rejection: " + e.reason); });
(function () { var original = console.error; console.error = function () {
  window.__errors.push("console.error: " + Array.prototype.join.call(arguments, " "));
  original.apply(console, arguments); }; })();
window.addEventListener("load", function () {
  // two animation steps and renders right now (--dump-dom does not wait for animation frames): this binds
  // every track (transforms, barrel colours, sea morph targets) and draws the scene through WebGL
  try { for (var k = 0; k < 2; k++) { viewer.animator.update(); viewer.render(); } }
  catch (e) { window.__errors.push("render: " + e); }
  var meshes = 0;
  if (window.viewer) { viewer.scene.traverse(function (o) { if (o.isMesh) meshes++; }); }
  var out = document.createElement("pre");
  out.id = "probe";
  out.textContent = JSON.stringify({errors: window.__errors, meshes: meshes,
                                    canvas: document.getElementsByTagName("canvas").length});
  document.body.appendChild(out); });
</script>"""


# Seeks the animation to SEEK_S of clip time, lets the overlay read the animation's time and writes what it
# shows (its text, and the numbers behind it) into the DOM.
OVERLAY_PROBE = """<script>
window.addEventListener("load", function () {
  var out = document.createElement("pre");
  out.id = "overlay-probe";
  try {
    viewer.animator.seek(SEEK_S);
    var shown = liftplanOverlay.update();
    var rows = [];
    var table = document.getElementById("liftplan-utilisation");
    for (var i = 1; i < table.rows.length; i++) {
      var c = table.rows[i].cells;
      rows.push([c[0].textContent, c[1].textContent, c[2].textContent, c[1].style.background]);
    }
    out.textContent = JSON.stringify({time: document.getElementById("liftplan-time").textContent, rows: rows,
                                      shown: shown});
  } catch (e) { out.textContent = JSON.stringify({error: String(e)}); }
  document.body.appendChild(out); });
</script>"""


def _run(args: list[str], tmp: Path) -> subprocess.CompletedProcess:
    profile = tmp / f"profile-{len(list(tmp.glob('profile-*')))}"
    return subprocess.run([BROWSER, *FLAGS, f"--user-data-dir={profile}", *args], capture_output=True, text=True,
                          timeout=120)


def _screenshot(html: Path, png: Path, tmp: Path) -> np.ndarray:
    from PIL import Image

    r = _run([f"--screenshot={png}", html.as_uri()], tmp)
    assert png.is_file(), f"no screenshot from chromium: {r.stderr[-2000:]}"
    with Image.open(png) as img:
        return np.asarray(img.convert("RGB"), dtype=int)


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    from liftplan.planner.lift import plan_lift_toppra, read_lift
    from liftplan.planner.planfile import write_plan

    tmp = tmp_path_factory.mktemp("browser")
    planned = plan_lift_toppra(read_lift())
    write_plan(tmp / "plan.json", planned.doc)
    export_html(tmp / "plan.json", tmp / "plan.html")
    (tmp / "empty.html").write_text(empty_scene_html())
    return tmp


def test_page_loads_without_javascript_errors(pages):
    import json

    text = (pages / "plan.html").read_text()
    probed = pages / "probed.html"
    probed.write_text(text.replace("<head>", "<head>" + PROBE, 1))
    r = _run(["--dump-dom", probed.as_uri()], pages)
    found = re.search(r'<pre id="probe">(.*?)</pre>', r.stdout, re.S)
    assert found, f"the page did not finish loading: {r.stderr[-2000:]}"
    import html

    result = json.loads(html.unescape(found.group(1)))
    assert result["errors"] == []
    assert result["canvas"] >= 1
    assert result["meshes"] >= 15            # sea, hull, deck, deckhouse, links, 4 x (barrel, rod), load


def test_screenshot_shows_the_scene(pages):
    scene = _screenshot(pages / "plan.html", pages / "plan.png", pages)
    empty = _screenshot(pages / "empty.html", pages / "empty.png", pages)
    assert scene.shape == empty.shape
    changed = np.abs(scene - empty).max(axis=2) > 24
    assert changed.mean() > 0.05, f"only {100 * changed.mean():.1f} % of the pixels differ from an empty scene"
    # the crane's yellow and the sea's blue are both in the picture
    r, g, b = scene[..., 0], scene[..., 1], scene[..., 2]
    assert ((r > 180) & (g > 140) & (b < 80)).sum() > 200, "no crane-yellow pixels"
    assert ((b > r + 40) & (b > 80) & (changed)).sum() > 2000, "no sea-blue pixels"


def test_overlay_shows_the_time_and_utilisation_as_the_animation_runs(pages):
    """The overlay reads the animation's own clock: seeked to frame 150 (5 s at 30 fps), it shows t = 5.00 s,
    the segment then running and each cylinder's force and buckling utilisation of the load check at 5 s."""
    import html
    import json

    from liftplan.planner.check import check_plan

    fps, frame = DEFAULT_FPS, 150
    text = (pages / "plan.html").read_text()
    probed = pages / "overlay.html"
    probed.write_text(text.replace("<head>", "<head>" + OVERLAY_PROBE.replace("SEEK_S", repr(frame / fps)), 1))
    r = _run(["--dump-dom", probed.as_uri()], pages)
    found = re.search(r'<pre id="overlay-probe">(.*?)</pre>', r.stdout, re.S)
    assert found, f"the page did not finish loading: {r.stderr[-2000:]}"
    shown = json.loads(html.unescape(found.group(1)))
    assert "error" not in shown, shown
    report = check_plan(pages / "plan.json")
    t = report.t[0] + frame / fps
    assert shown["shown"]["t_s"] == pytest.approx(t, abs=1e-3)
    assert shown["time"].startswith(f"t = {t:.2f} s of {report.t[-1] - report.t[0]:.2f} s")
    assert shown["time"].endswith("synchronous boom and column")
    ld = report.loads
    assert [row[0] for row in shown["rows"]] == list(ld.names)
    for k, (name, force_text, buckling_text, background) in enumerate(shown["rows"]):
        f = np.interp(t, report.t, ld.force[:, k])
        force = abs(f) / (report.push_capacity[k] if f >= 0 else report.pull_capacity[k])
        buckling = np.interp(t, report.t, ld.buckling_utilisation[:, k])
        assert abs(float(force_text.rstrip(" %")) - 100 * force) <= 0.6, (name, force_text, force)
        assert abs(float(buckling_text.rstrip(" %")) - 100 * buckling) <= 0.6, (name, buckling_text, buckling)
        assert background.startswith("rgb(")
    assert max(float(row[1].rstrip(" %")) for row in shown["rows"]) > 20     # the lift loads the cylinders


# Seeks the animation to each of SEEKS (s of clip time) and writes the world position of the drawn load (the
# three.js scene: y up) into the DOM.
SWING_PROBE = """<script>
window.addEventListener("load", function () {
  var out = document.createElement("pre");
  out.id = "swing-probe";
  try {
    var load = viewer.scene_tree.find(["meshcat", "liftplan", "vessel", "crane", "joint_swing_2", "load"]).object;
    var got = [];
    SEEKS.forEach(function (t) {
      viewer.animator.seek(t); viewer.animator.update(); viewer.render(); viewer.animator.seek(t);
      viewer.scene.updateMatrixWorld(true);
      var p = load.getWorldPosition(load.position.clone());
      got.push([p.x, p.y, p.z]);
    });
    out.textContent = JSON.stringify({errors: window.__errors || [], positions: got});
  } catch (e) { out.textContent = JSON.stringify({error: String(e)}); }
  document.body.appendChild(out); });
</script>"""


def test_a_hanging_load_swings_in_the_browser(tmp_path):
    """plan.html of a hanging load, played by the browser: after set-down (the crane and the deck held still)
    the load is where Pinocchio's forward kinematics of the crane's URDF puts it with the pins' recorded angles
    (tests/test_swing_view.py), at several clip times of the residual swing, and it moves between them."""
    import html
    import json

    from test_swing_view import _base_pose, _hanging_lift, _independent_crane, _static, decoded_commands

    from liftplan.planner.lift import plan_lift_toppra, read_lift
    from liftplan.planner.planfile import read_plan, write_plan
    from liftplan.planner.scene import frame_times

    planned = plan_lift_toppra(read_lift(_hanging_lift(tmp_path, True)))
    path = write_plan(tmp_path / "plan.json", planned.doc)
    export_html(path, tmp_path / "plan.html")
    text = (tmp_path / "plan.html").read_text()
    plan = read_plan(path)
    times = frame_times(plan)
    frames = np.flatnonzero(times > plan.t[-1] + 0.5)[::20][:6]
    probed = tmp_path / "swing.html"
    probed.write_text(text.replace("<head>", "<head>" + PROBE + SWING_PROBE.replace(
        "SEEKS", json.dumps([float(k) / DEFAULT_FPS for k in frames])), 1))
    r = _run(["--dump-dom", probed.as_uri()], tmp_path)
    found = re.search(r'<pre id="swing-probe">(.*?)</pre>', r.stdout, re.S)
    assert found, f"the page did not finish loading: {r.stderr[-2000:]}"
    shown = json.loads(html.unescape(found.group(1)))
    assert "error" not in shown and shown["errors"] == [], shown
    commands = decoded_commands(text)
    drawn = np.asarray(shown["positions"])                              # three.js: x, z, -y of meshcat's world
    drawn = np.column_stack([drawn[:, 0], -drawn[:, 2], drawn[:, 1]])
    expected = np.array([(_static(commands, "") @ _base_pose(path, plan.t.size - 1)
                          @ _independent_crane(path, times[k], "load"))[:3, 3] for k in frames])
    np.testing.assert_allclose(drawn, expected, atol=1e-4)
    assert np.ptp(drawn, axis=0).max() > 0.2                           # it swings
