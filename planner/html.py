"""A plan's scene as one self-contained HTML page, and on a live meshcat server.

`export_html(plan, path)` writes the scene of `planner.scene.build_scene` as one self-contained HTML file
(the meshcat viewer's JavaScript and every drawing command embedded) that opens in a browser with no
server running; an overlay in its corner follows the animation's clock and shows the plan time, the
segment and each cylinder's force and buckling utilisation (`overlay_data`). The same plan gives the
same bytes: meshcat's time-based uuids are replaced by ids from the content (`content_ids`).
`serve(plan_path)` shows the same scene on a live meshcat server (meshcat's own page: no overlay there).
"""
from __future__ import annotations

import base64
import hashlib
import html as html_lib
import math
import os
import re
import time
import uuid
from pathlib import Path

import meshcat
import numpy as np
import umsgpack

from liftplan.models.crane import write_atomic
from liftplan.models.errors import LiftplanError
from liftplan.models.files import json_text

from . import meshcat_server
from .plan_series import as_plan, cylinder_buckling_utilisation, cylinder_utilisation, plan_segments
from .scene import DEFAULT_FPS, UTILISATION_STOPS, SceneRecording, build_scene, frame_times, recording_visualizer


_UUID = re.compile(r"[0-9a-fA-F]{8}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{12}")


def content_ids(commands: list[dict]) -> list[dict]:
    """The commands with every uuid (meshcat makes time-based uuid1s for its objects, geometries and
    materials) replaced by a uuid5 of the command's content with its uuids blanked and the id's rank in it:
    the same scene gives the same bytes, and references between commands stay consistent."""
    mapping: dict[str, str] = {}

    def walk(x, seen, replace):
        if isinstance(x, str):
            if _UUID.fullmatch(x):
                if replace:
                    return mapping[x]
                if x not in seen:
                    seen.append(x)
                return "uuid"
            return x
        if isinstance(x, dict):
            return {walk(k, seen, replace): walk(v, seen, replace) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [walk(v, seen, replace) for v in x]
        return x

    out = []
    for data in commands:
        seen: list[str] = []
        digest = hashlib.sha256(umsgpack.packb(walk(data, seen, False))).hexdigest()
        for rank, old in enumerate(seen):
            mapping.setdefault(old, str(uuid.uuid5(uuid.NAMESPACE_URL, f"liftplan:{digest}:{rank}")))
        out.append(walk(data, [], True))
    return out


_HTML = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title></head>
<body>
<div id="meshcat-pane"></div>
<script>
{mainminjs}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  // the drawing commands, msgpack as base64, decoded and applied in order (objects before the animation)
  var commands = [
{commands}
  ];
  for (var i = 0; i < commands.length; i++) {{
    var text = atob(commands[i]);
    var bytes = new Uint8Array(text.length);
    for (var j = 0; j < text.length; j++) bytes[j] = text.charCodeAt(j);
    viewer.handle_command_bytearray(bytes);
  }}
}})();
</script>
<script type="application/json" id="liftplan-scene">{metadata}</script>
<div id="liftplan-overlay"><div id="liftplan-time"></div><table id="liftplan-utilisation"></table></div>
<script>
// the plan time and each cylinder's utilisation at the animation's current time (planner.html.overlay_data)
(function () {{
  var o = JSON.parse(document.getElementById("liftplan-scene").textContent).overlay;
  var box = document.getElementById("liftplan-overlay");
  if (!o || !o.t_s.length) {{ box.style.display = "none"; return; }}
  var names = Object.keys(o.cylinders), table = document.getElementById("liftplan-utilisation"), cells = {{}};
  table.innerHTML = "<tr><th></th><th>force</th><th>buckling</th></tr>";
  names.forEach(function (name) {{
    var row = table.insertRow(), c = [row.insertCell(), row.insertCell(), row.insertCell()];
    c[0].textContent = name;
    cells[name] = c;
  }});
  function at(a, x) {{   // linear between frames, as the animation blends them
    if (!a) return null;
    var k = Math.min(Math.floor(x), a.length - 1), k1 = Math.min(k + 1, a.length - 1), s = x - k;
    return a[k] === null || a[k1] === null ? null : a[k] + s * (a[k1] - a[k]);
  }}
  function colour(u) {{
    var st = o.stops, v = Math.max(0, u), i = 1;
    while (i < st.length - 1 && v > st[i][0]) i++;
    var s = Math.min(1, (v - st[i - 1][0]) / (st[i][0] - st[i - 1][0]));
    var rgb = st[i - 1][1].map(function (c0, j) {{ return Math.round(255 * (c0 + s * (st[i][1][j] - c0))); }});
    return "rgb(" + rgb.join(",") + ")";
  }}
  function show(cell, u) {{
    cell.textContent = u === null ? "-" : Math.round(100 * u) + " %";
    cell.style.background = u === null ? "" : colour(u);
  }}
  function clipTime() {{
    var actions = window.viewer && viewer.animator ? viewer.animator.actions : [], t = 0;
    for (var i = 0; i < actions.length; i++) t = Math.max(t, actions[i].time);
    return t;
  }}
  function update(clip) {{
    var x = Math.max(0, Math.min(o.t_s.length - 1, (clip === undefined ? clipTime() : clip) * o.fps));
    var t = at(o.t_s, x), segment = "", out = {{t_s: t, cylinders: {{}}}};
    o.segments.forEach(function (s) {{ if (t >= s[1] - 1e-9 && t <= s[2] + 1e-9 && !segment) segment = s[0]; }});
    document.getElementById("liftplan-time").textContent =
      "t = " + t.toFixed(2) + " s of " + o.duration_s.toFixed(2) + " s" + (segment ? "  \\u00b7  " + segment : "");
    names.forEach(function (name) {{
      var f = at(o.cylinders[name].force, x), b = at(o.cylinders[name].buckling, x);
      show(cells[name][1], f);
      show(cells[name][2], b);
      out.cylinders[name] = {{force: f, buckling: b}};
    }});
    out.segment = segment;
    return out;
  }}
  window.liftplanOverlay = {{update: update}};
  (function loop() {{ update(); requestAnimationFrame(loop); }})();
}})();
</script>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#liftplan-overlay {{ position: absolute; top: 10px; left: 10px; padding: 6px 9px; background: rgba(255,255,255,0.85);
  font: 13px/1.35 monospace; color: #111; border-radius: 4px; pointer-events: none; }}
#liftplan-overlay td, #liftplan-overlay th {{ padding: 1px 6px; text-align: right; }}
#liftplan-overlay td:first-child {{ text-align: left; }}
</style>
</body>
</html>
"""


def scene_html(recording: SceneRecording, overlay: dict | None = None) -> str:
    """The static HTML page of a recorded scene: the meshcat viewer's JavaScript, the recorded commands
    (ids from their content) and the recording's metadata, with `overlay` (`overlay_data`) under the key
    the page's overlay script reads."""
    js = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
    blobs = ",\n".join(f'"{base64.b64encode(umsgpack.packb(d)).decode("ascii")}"'
                        for d in content_ids(recording.commands()))
    metadata = dict(recording.metadata, overlay=overlay) if overlay is not None else recording.metadata
    meta = json_text(metadata, indent=None).replace("</", "<\\/")   # JSON.parse takes no NaN
    title = html_lib.escape(str(metadata.get("title", "liftplan scene")))
    return _HTML.format(title=title, mainminjs=js, commands=blobs, metadata=meta)


def _rounded(x, digits: int = 4) -> list:
    return [None if not math.isfinite(v) else round(float(v), digits) for v in np.asarray(x, dtype=float)]


def overlay_data(plan, fps: int = DEFAULT_FPS) -> dict:
    """What plan.html's overlay shows as the animation runs (the page's script reads it, frame k at clip
    time k / fps, the frames of `planner.scene.frame_times`): the plan time of each frame (s), the segments,
    and per cylinder the force utilisation (force over capacity in its direction) and the buckling
    utilisation at each frame, with the colour stops of the barrels; frames of a hanging load's residual
    swing after set-down are a segment of their own, with no utilisation (null)."""
    times = frame_times(plan, fps)
    util, buckling = cylinder_utilisation(plan, times), cylinder_buckling_utilisation(plan, times)
    after = times > plan.t[-1] + 1e-9     # a hanging load's residual swing: no loads computed there ("-")
    util, buckling = ({k: np.where(after, math.nan, u) for k, u in d.items()} for d in (util, buckling))
    residual = [["residual swing (crane at rest)", float(plan.t[-1]), float(times[-1])]] if after.any() else []
    return {"fps": fps, "t_s": _rounded(times), "duration_s": float(plan.t[-1] - plan.t[0]),
            "segments": [[name, t0, t1] for name, t0, t1 in plan_segments(plan)] + residual,
            "stops": [[u, list(c)] for u, c in UTILISATION_STOPS],
            "cylinders": {name: {"force": _rounded(u), "buckling": _rounded(buckling[name]) if name in buckling
                                 else None} for name, u in util.items()}}


def export_html(plan, html_path, **options) -> Path:
    """Write the animated scene of a plan (a `Plan` or a plan.json path) as one self-contained HTML file
    (atomically), with its overlay. Options as `planner.scene.build_scene`."""
    html_path = Path(html_path)
    folder = html_path.resolve().parent
    if not folder.is_dir() or not os.access(folder, os.W_OK):
        raise LiftplanError("cannot write here: the folder does not exist or is not writable", file=str(html_path))
    plan = as_plan(plan)
    vis = build_scene(plan, **options)
    write_atomic(html_path, scene_html(vis.window, overlay_data(plan, options.get("fps", DEFAULT_FPS))))
    return html_path


def serve(plan_path, open_browser: bool = False, *, block: bool = True, **options):
    """Show a plan on a live meshcat server (started here); `open_browser` opens it in the default browser.
    Blocks until Ctrl-C when `block`; returns the live visualizer (whose server ends with this process)."""
    recorded = build_scene(plan_path, **options)
    server, zmq_url, web_url = meshcat_server.start()       # on 127.0.0.1 only
    live = meshcat.Visualizer(zmq_url=zmq_url)
    recorded.window.replay(live.window)
    if open_browser:
        live.open()
    if block:
        print(f"meshcat: {web_url}  (Ctrl-C to stop)", flush=True)
        try:
            while True:
                time.sleep(1.0)
        finally:                # Ctrl-C or SIGTERM: the server goes with us
            meshcat_server.stop(server)
    return live


def empty_scene_html() -> str:
    """The static HTML of an empty meshcat scene (the baseline of the browser test)."""
    return scene_html(recording_visualizer().window)
