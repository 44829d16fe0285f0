"""A picture of the hanging load (issue 21 item 4): plan.json's swing samples, the swinging load in the scene and
plan.html, and swing.png, against Pinocchio's own forward kinematics of the URDF the crane writes."""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from liftplan.models.crane import default_crane_path
from liftplan.models.errors import LiftplanError
from liftplan.planner import html, plots, scene
from liftplan.planner.lift import plan_lift_toppra, read_lift
from liftplan.planner.plan_series import swing_series
from liftplan.planner.planfile import SWING_AFTER_PER_PERIOD, read_plan, write_plan

import base64

import umsgpack

HANGING = default_crane_path().with_name("hanging_crane.toml")
DEFAULT_LIFT = Path(__file__).resolve().parents[1] / "planner" / "data" / "default_lift.toml"
ROOT = "/meshcat/liftplan"


def decoded_commands(page: str) -> list[dict]:
    """The meshcat drawing commands embedded in an exported HTML page."""
    block = re.search(r"var commands = \[(.*?)\];", page, re.S).group(1)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r'"([A-Za-z0-9+/=]+)"', block)]


def _hanging_lift(folder: Path, sea: bool) -> Path:
    """The default lift with urdf/hanging_crane.toml, at sea (Hs 2 m) or in calm water."""
    text = DEFAULT_LIFT.read_text().replace('crane = "default"', f'crane = "{HANGING.as_posix()}"', 1)
    assert HANGING.as_posix() in text
    if not sea:
        text = re.sub(r"\n\[sea\]\n.*?\n(?=\[limits\])", "\n", text, flags=re.S)
        assert "[sea]" not in text
    path = folder / ("lift_sea.toml" if sea else "lift_calm.toml")
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """The hanging lift planned (toppra) at sea and in calm water: (planned lift, plan.json path) each."""
    folder = tmp_path_factory.mktemp("hanging")
    out = {}
    for sea in (True, False):
        p = plan_lift_toppra(read_lift(_hanging_lift(folder, sea)))
        assert p.result.feasible and p.check.swing is not None
        path = write_plan(folder / f"plan_{'sea' if sea else 'calm'}.json", p.doc)
        out["sea" if sea else "calm"] = (p, path)
    return out


@pytest.fixture(scope="module")
def exported(planned):
    _, path = planned["sea"]
    out = path.with_suffix(".html")
    html.export_html(path, out)
    text = out.read_text()
    return text, decoded_commands(text)


def _matrix(command) -> np.ndarray:
    return np.asarray(command["matrix"], float).reshape(4, 4).T      # meshcat sends three.js' column-major order


def _static(commands, path) -> np.ndarray:
    return _matrix(next(c for c in commands if c["type"] == "set_transform" and c["path"] == f"{ROOT}/{path}".rstrip("/")))


def _animated(commands, path, frame) -> np.ndarray:
    """The pose of the node at `path` in animation frame `frame`, from its recorded tracks."""
    clip = {a["path"]: a["clip"] for a in commands[-1]["animations"]}[f"{ROOT}/{path}".rstrip("/")]
    tracks = {t["name"]: {k["time"]: k["value"] for k in t["keys"]} for t in clip["tracks"]}
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(tracks[".quaternion"][frame]).as_matrix()      # three.js: x, y, z, w
    m[:3, 3] = tracks[".position"][frame]
    return m


def _scene_world(commands, frame, part) -> np.ndarray:
    """Where the scene draws `part` (the load or the grapple, on the last pin) at `frame`, in the world: the
    recorded transforms composed down the tree, root -> vessel -> crane -> joint_swing_2 -> part."""
    return (_static(commands, "") @ _animated(commands, "vessel", frame) @ _static(commands, "vessel/crane")
            @ _animated(commands, "vessel/crane/joint_swing_2", frame)
            @ _static(commands, f"vessel/crane/joint_swing_2/{part}"))


def _independent_crane(plan_path, time, frame_name) -> np.ndarray:
    """The frame by hand, in the crane base frame: Pinocchio's forward kinematics of the URDF the crane wrote
    (its own model, joints set by name) at the plan's actuated q and the pins' recorded angles of plan.json,
    each linear between its samples at `time` (after the plan's end: the crane held, the pins from
    `swing.after`)."""
    raw = json.loads(Path(plan_path).read_text())
    t = np.asarray(raw["t"])
    model = pin.buildModelFromXML(read_plan(plan_path).crane.urdf)
    data = model.createData()
    x = np.zeros(model.nq)
    q = np.asarray(raw["q"])
    for i, name in enumerate(raw["joint_names"]):
        x[model.joints[model.getJointId(name)].idx_q] = np.interp(time, t, q[:, i])
    sw = raw["swing"]
    ts = np.r_[t, np.asarray(sw["after"]["t"])[1:]]
    qs = np.vstack([np.asarray(sw["q_rad"]), np.asarray(sw["after"]["q_rad"])[1:]])
    for i, name in enumerate(sw["passive_joints"]):
        x[model.joints[model.getJointId(name)].idx_q] = np.interp(time, ts, qs[:, i])
    pin.forwardKinematics(model, data, x)
    pin.updateFramePlacements(model, data)
    return data.oMf[model.getFrameId(frame_name)].homogeneous


def _base_pose(plan_path, k) -> np.ndarray:
    """The crane base pose T_OB at sample k of plan.json's base motion."""
    base = json.loads(Path(plan_path).read_text())["base_motion"]
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(base["quaternion_xyzw"][k]).as_matrix()
    T[:3, 3] = base["position"][k]
    return T


def test_the_scene_draws_the_load_where_pinocchio_puts_it(planned, exported):
    """At frames during the lift and after set-down, the grapple and the load of plan.html sit where
    Pinocchio's forward kinematics of the full tree (pins at their recorded angles) puts the frames `gripper`
    and `load`: in the crane base frame at every frame tested, and in the world, on the crane base pose of the
    plan's base motion (frame 0 and the frames after set-down, where the deck is held at its last sample)."""
    _, path = planned["sea"]
    _, commands = exported
    plan = read_plan(path)
    times = scene.frame_times(plan)
    after = np.flatnonzero(times > plan.t[-1] + 1e-9)
    frames = list(np.linspace(0, after[0] - 1, 9).astype(int)) + list(after[:: max(1, after.size // 5)])
    checked_world = 0
    for k in frames:
        for part in ("gripper", "load"):
            drawn = _scene_world(commands, k, part)
            in_crane = np.linalg.inv(_static(commands, "") @ _animated(commands, "vessel", k)
                                     @ _static(commands, "vessel/crane")) @ drawn
            expected = _independent_crane(path, times[k], part)
            np.testing.assert_allclose(in_crane[:3, 3], expected[:3, 3], atol=2e-5, err_msg=f"{part} at frame {k}")
            np.testing.assert_allclose(in_crane[:3, :3], expected[:3, :3], atol=2e-5)
            if k == 0 or k in after:
                sample = 0 if k == 0 else plan.t.size - 1
                world = _static(commands, "") @ _base_pose(path, sample) @ expected
                np.testing.assert_allclose(drawn[:3, 3], world[:3, 3], atol=2e-5, err_msg=f"{part} at frame {k}")
                checked_world += 1
    assert checked_world >= 10


def test_the_load_swings_on_after_set_down(planned, exported):
    """After set-down the crane and the deck are held still, yet the drawn load moves (the residual swing)
    through the settle time: ignoring the pins' angles, it would stand still."""
    p, path = planned["sea"]
    text, commands = exported
    plan = read_plan(path)
    times = scene.frame_times(plan)
    sw = swing_series(plan)
    assert times[-1] == pytest.approx(sw.end_time) and sw.end_time > plan.t[-1] + 5.0
    after = [k for k, tk in enumerate(times) if tk > plan.t[-1] + 1e-9]
    load = np.array([_scene_world(commands, k, "load")[:3, 3] for k in after])
    tip = np.array([(_static(commands, "") @ _animated(commands, "vessel", k) @ _static(commands, "vessel/crane")
                     @ _animated(commands, "vessel/crane/joint_swing_1", k))[:3, 3] for k in after])
    assert np.ptp(tip, axis=0).max() < 1e-9              # the crane and the vessel held still
    swing = np.ptp(load, axis=0).max()
    # the load's centre is some 1.15 m below pin 1: its arc over the residual swing
    amplitude = float(np.max(sw.angle_after))
    assert amplitude > 0.1 and swing > 0.5 * 1.15 * math.sin(amplitude)
    meta = json.loads(re.search(r'id="liftplan-scene">(.*?)</script>', text, re.S).group(1))
    assert meta["swing"]["passive_joints"] == ["swing_1", "swing_2"]
    assert meta["frames"] == len(times)
    o = meta["overlay"]
    assert len(o["t_s"]) == len(times) and o["segments"][-1][0] == "residual swing (crane at rest)"
    assert all(u is None for c in o["cylinders"].values() for u in np.asarray(c["force"], object)[after])
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    assert f"{ROOT}/vessel/crane/joint_swing_2/load" in objects and f"{ROOT}/vessel/crane/hook/load" not in objects
    assert html.export_html(path, path.with_name("again.html"), show_progress=False).read_text() == text   # byte for byte


def test_plan_json_round_trip_of_the_swing_samples(planned, tmp_path):
    """plan.json carries the check's swing: the pins' angles and rates at the plan's samples as simulated, the
    residual swing thinned to at least SWING_AFTER_PER_PERIOD samples per shortest period, read back the same;
    the stored swing angle is the angle of the line pin 1 -> hanging parts' centre of mass from the vertical
    (Pinocchio's subtree centre of mass, calm water: gravity along -z); the same inputs give the same bytes."""
    p, path = planned["calm"]
    sw = p.check.swing
    got = swing_series(read_plan(path))
    np.testing.assert_array_equal(got.q, sw.q)
    np.testing.assert_array_equal(got.v, sw.v)
    np.testing.assert_array_equal(got.angle, sw.angle)
    np.testing.assert_array_equal(got.equilibrium_end, sw.equilibrium_end)
    assert got.t_after[0] == sw.t_after[0] == p.check.t[-1] and got.t_after[-1] == sw.t_after[-1]
    assert 1 < got.t_after.size < sw.t_after.size
    assert np.max(np.diff(got.t_after)) <= np.min(sw.periods) / SWING_AFTER_PER_PERIOD + 1e-12
    kept = np.searchsorted(sw.t_after, got.t_after)
    np.testing.assert_array_equal(sw.t_after[kept], got.t_after)
    np.testing.assert_array_equal(got.q_after, sw.q_after[kept])
    np.testing.assert_array_equal(got.v_after, sw.v_after[kept])
    np.testing.assert_array_equal(got.angle_after, sw.angle_after[kept])
    assert json.loads(path.read_text())["swing"]["residual"] == json.loads(json.dumps(sw.summary()))["residual"]
    # the angle from the vertical, by hand
    plan = read_plan(path)
    model = pin.buildModelFromXML(plan.crane.urdf)
    data = model.createData()
    j1 = model.getJointId("swing_1")
    for i in np.linspace(0, plan.t.size - 1, 7).astype(int):
        x = np.zeros(model.nq)
        for name, value in zip(plan.crane.joint_names + ("swing_1", "swing_2"), np.r_[plan.q[i], got.q[i]]):
            x[model.joints[model.getJointId(name)].idx_q] = value
        pin.centerOfMass(model, data, x, True)          # subtrees' centres of mass too, in their joint's frame
        line = data.oMi[j1].rotation @ data.com[j1]      # pin 1 -> the centre of mass below it, base axes
        assert got.angle[i] == pytest.approx(math.acos(-line[2] / np.linalg.norm(line)), abs=1e-9)
    # byte for byte
    again = plan_lift_toppra(read_lift(_hanging_lift(path.parent, False)))     # the same lift file, planned again
    assert write_plan(path.parent / "again.json", again.doc).read_bytes() == path.read_bytes()


def test_a_rigid_or_older_plan_views_as_before(plan_path, planned, tmp_path):
    """A rigid crane's plan.json has no swing block and its scene no pins, ending at set-down; a hanging crane's
    plan without the block (written before it existed) views as a rigid one; a block for a crane with no
    pins, or a malformed one, is refused by key."""
    raw = json.loads(Path(plan_path).read_text())
    assert "swing" not in raw
    rigid = read_plan(plan_path)
    assert swing_series(rigid) is None and scene.frame_times(rigid)[-1] == pytest.approx(rigid.t[-1])
    _, path = planned["calm"]
    doc = json.loads(path.read_text())
    older = tmp_path / "older.json"
    older.write_text(json.dumps({k: v for k, v in doc.items() if k != "swing"}))
    plan = read_plan(older)
    assert swing_series(plan) is None
    vis = scene.build_scene(plan, show_progress=False)
    commands = decoded_commands(html.scene_html(vis.window))
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    assert f"{ROOT}/vessel/crane/hook/load" in objects and not any("joint_swing" in o for o in objects)
    assert vis.window.metadata["frames"] == len(scene.frame_times(plan)) and "swing" not in vis.window.metadata
    assert scene.frame_times(plan)[-1] == pytest.approx(plan.t[-1])
    assert plots.swing_figure(plan) is None
    for edit, key in (({"q_rad": doc["swing"]["q_rad"][:-1]}, "swing.q_rad"),
                      ({"passive_joints": ["swing_2", "swing_1"]}, "swing.passive_joints"),
                      ({"after": {**doc["swing"]["after"], "t": doc["swing"]["after"]["t"][::-1]}}, "swing.after.t")):
        bad = tmp_path / "bad.json"
        bad.write_text(json.dumps({**doc, "swing": {**doc["swing"], **edit}}))
        with pytest.raises(LiftplanError, match=re.escape(key)):
            swing_series(read_plan(bad))
    foreign = tmp_path / "foreign.json"
    foreign.write_text(json.dumps({**raw, "swing": doc["swing"]}))
    with pytest.raises(LiftplanError, match="no hanging load"):
        scene.frame_times(read_plan(foreign))


def _drawn(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    return fig


def test_swing_plot_for_a_hanging_load_only(planned, plan_path, tmp_path):
    """swing.png: the swing angle (during the lift, and the residual after set-down), each pin's angle with its
    hanging-still line and each pin's rate, in degrees, set-down marked in every panel; written for a hanging
    load by write_plots, absent for a rigid one."""
    _, path = planned["sea"]
    plan = read_plan(path)
    sw = swing_series(plan)
    raw = json.loads(path.read_text())["swing"]
    fig = _drawn(plots.swing_figure(plan))
    assert len(fig.axes) == 3
    ang, pins, rates = fig.axes
    lines = lambda ax: {ln.get_gid(): ln for ln in ax.get_lines() if ln.get_gid() != "segment-boundary"}   # noqa: E731
    assert set(lines(ang)) == {"angle-lift", "angle-after", "set-down"}
    np.testing.assert_allclose(lines(ang)["angle-lift"].get_ydata(), np.degrees(raw["angle_rad"]))
    np.testing.assert_allclose(lines(ang)["angle-after"].get_xdata(), raw["after"]["t"])
    np.testing.assert_allclose(lines(ang)["angle-after"].get_ydata(), np.degrees(raw["after"]["angle_rad"]))
    assert set(lines(pins)) == {"pin.swing_1", "pin.swing_2", "still.swing_1", "still.swing_2", "set-down"}
    assert set(lines(rates)) == {"rate.swing_1", "rate.swing_2", "set-down"}
    for i, name in enumerate(sw.passive_joints):
        np.testing.assert_allclose(lines(pins)[f"pin.{name}"].get_ydata(),
                                   np.degrees(np.r_[np.asarray(raw["q_rad"])[:, i], np.asarray(raw["after"]["q_rad"])[:, i]]))
        np.testing.assert_allclose(lines(rates)[f"rate.{name}"].get_ydata(),
                                   np.degrees(np.r_[np.asarray(raw["v_rad_s"])[:, i],
                                                    np.asarray(raw["after"]["v_rad_s"])[:, i]]))
        assert lines(pins)[f"still.{name}"].get_ydata()[0] == pytest.approx(math.degrees(raw["equilibrium_end_rad"][i]))
    for ax in fig.axes:
        assert lines(ax)["set-down"].get_xdata()[0] == pytest.approx(plan.t[-1])
        assert "(deg" in ax.get_ylabel()
    written = {p.name for p in plots.write_plots(plan, tmp_path)}
    assert "swing.png" in written
    rigid = tmp_path / "rigid"
    rigid.mkdir()
    assert "swing.png" not in {p.name for p in plots.write_plots(plan_path, rigid)}
    assert not (rigid / "swing.png").exists()
    with pytest.raises(LiftplanError, match="no swing samples"):
        plots.plot_swing(read_plan(plan_path), rigid / "swing.png")
