"""The meshcat scene of a plan: crane, vessel and sea, animated.

Scene (`build_scene`), in the earth frame O of `models.seakeeping` (origin in the still water plane at
the mean position of G, x forward, y to port, z up), all of it played as one meshcat `Animation`:

* the sea: the wave elevation of the plan's seeded record (`sea_state`: the same JONSWAP
  components as `planner.lift.sea_motion`, hence as the plan's `base_motion`) on a grid around the
  hull, zeta(x, y, t) = sum a cos(omega_e t - k (x cos mu + y sin mu) + eps) (Journee & Massie
  eq. 6.9 in the frame moving with the ship). Meshcat cannot stream vertices, so the surface is one
  triangle mesh whose keyframes are three.js morph targets: every key is a morph target and the
  animation blends neighbouring keys (`morphTargetInfluences`), i.e. the surface is interpolated
  linearly between keys `sea_key_interval` seconds apart;
* the vessel: the default barge's hull box (length x beam, from its keel up to the deck at the
  crane pedestal) with its deck and a deckhouse aft, moving with the body frame G, whose pose is the
  crane base pose of `base_motion` composed with the pedestal offset: T_OG = T_OB Trans(-P),
  P = `sea_state.pedestal_m` (relative to G, body axes);
* the crane: for a crane from a parameter file, boxes per link sized from its dimensions (pedestal,
  slew housing, column O-K, three nested boom sections sliding with the telescope joints), the
  rotator, grapple and load hanging at C; for a bare URDF, "bones" between joint frames. A hanging
  load whose plan.json carries its `swing` samples (`planner.plan_series.swing_series`) swings: the
  suspension link, rotator, grapple and load ride on the passive pins of the crane's full tree
  (`models.crane.Suspension`), posed by its forward kinematics at the actuated joints and the pins'
  recorded angles, and the animation runs on after set-down through the residual swing (`swing.after`:
  the crane at rest at its last pose, the vessel, and so the sea drawn, held at their last pose, as the
  check simulated it); without the block they hang rigid at C as for a rigid load. Each
  hydraulic cylinder is a barrel from its `<name>_base` frame and a rod from its `<name>_rod` frame,
  the barrel coloured by its governing utilisation at that instant (green 0, yellow 0.5, orange 0.85,
  red 1 and beyond): the larger of force over capacity (`cylinders.<name>.force_N` and the push/pull
  capacities of plan.json) and push force over the buckling allowance at the rod's length
  (`planner.plan_series.buckling_allowance`, models.hydraulics).

`build_scene` draws into a live meshcat visualizer or into a `SceneRecording`, a stand-in for meshcat's
window that keeps the scene in memory; `planner.html` writes a recording as one self-contained HTML page
and shows it on a live server.
"""
from __future__ import annotations

import math
import uuid
from dataclasses import dataclass
from pathlib import Path

import meshcat
import meshcat.geometry as g
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from meshcat.geometry import pack_numpy_array

from liftplan.models.errors import LiftplanError
from liftplan.models.seakeeping.rao import wave_number
from liftplan.models.seakeeping.record import record_period, wave_field

from .plan_series import (as_plan, cylinder_buckling_utilisation, cylinder_utilisation, hull_of, pedestal_of,
                          sea_state_of, swing_series, vessel_poses)
from .progress import progress

DEFAULT_FPS = 30
SEA_KEY_INTERVAL = 0.25          # s between keyframes of the sea surface
MAX_SEA_KEYS = 160               # long plans get sparser sea keys, so the HTML stays a few MB
SEA_GRID = (49, 29)              # vertices along x and y
ANIMATION_PATH = "/liftplan-animation"  # stored last in meshcat's scene tree: replayed after the objects

COLOURS = {"hull": 0x3b4656, "deck": 0x8c7b5a, "deckhouse": 0xd9d9d9, "sea": 0x1d5fa0, "crane": 0xf2b705,
           "crane_dark": 0x9c7a0a, "rod": 0xc8ccd0, "gripper": 0x505050, "load": 0x8b5a2b, "bone": 0xf2b705}
UTILISATION_STOPS = ((0.0, (0.10, 0.65, 0.20)), (0.5, (0.95, 0.85, 0.10)), (0.85, (0.95, 0.50, 0.05)),
                     (1.0, (0.85, 0.08, 0.08)))


# ----------------------------------------------------------------------------------------------
# Motion sampled at the animation frames
# ----------------------------------------------------------------------------------------------

def frame_times(plan, fps: int = DEFAULT_FPS) -> np.ndarray:
    """Animation frame times over the plan (s, from the plan's first time), the last one at its end; with a
    hanging load's `swing` samples, on to the end of the residual swing after set-down."""
    swing = swing_series(plan)
    t0, t1 = float(plan.t[0]), float(plan.t[-1]) if swing is None else swing.end_time
    n = max(2, int(math.floor((t1 - t0) * fps)) + 1)
    times = t0 + np.arange(n) / fps
    if times[-1] < t1 - 1e-9:
        times = np.append(times, t1)
    return times


def _interp_rows(t_new, t, y) -> np.ndarray:
    y = np.asarray(y, dtype=float)
    if y.ndim == 1:
        return np.interp(t_new, t, y)
    return np.stack([np.interp(t_new, t, y[:, j]) for j in range(y.shape[1])], axis=1)


def sea_components(plan):
    """The wave components of the plan's seeded record (`models.seakeeping.record.wave_field`, the same
    field whose window is the plan's `base_motion`), or None for a calm plan."""
    sea = sea_state_of(plan)
    if not sea:
        return None
    try:
        hs, tp = float(sea["hs_m"]), float(sea["tp_s"])
        gamma, heading = float(sea.get("gamma", 3.3)), float(sea.get("heading_deg", 180.0))
        speed, seed = float(sea.get("speed_m_s", 0.0)), int(sea.get("seed", 0))
        start = float(sea.get("start_time_s", 0.0))
        period = float(sea["record_period_s"]) if sea.get("record_period_s") is not None else record_period()
    except (KeyError, TypeError, ValueError) as err:
        raise LiftplanError(f"cannot read the sea state ({err})", file=plan.path, key="sea_state",
                            valid="hs_m, tp_s, gamma, heading_deg, speed_m_s, seed, start_time_s, record_period_s") \
            from None
    if not (math.isfinite(period) and 0 < period <= 6 * 3600.0 + 1.0):
        raise LiftplanError(f"record_period_s = {period}", file=plan.path, key="sea_state.record_period_s",
                            valid="0 < record_period_s <= 21600")
    return wave_field(hs, tp, gamma, heading, speed, seed, record_period(period)).components, start


def sea_surface(plan, key_times, grid=SEA_GRID, extent=None):
    """The sea surface at `key_times` (s of the plan): vertices (K, V, 3) and unit normals (K, V, 3) in O,
    triangles (T, 3) of a regular grid around the hull. Calm plans give a flat surface."""
    hull = hull_of(plan)
    ex, ey = extent if extent is not None else (1.25 * hull.length, 3.3 * hull.beam)
    nx, ny = grid
    xs, ys = np.linspace(-ex, ex, nx), np.linspace(-ey, ey, ny)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    x, y = X.ravel(), Y.ravel()
    key_times = np.asarray(key_times, dtype=float)
    K, V = len(key_times), x.size
    z = np.zeros((K, V))
    dzdx = np.zeros((K, V))
    dzdy = np.zeros((K, V))
    found = sea_components(plan)
    if found is not None:
        comps, start = found
        k = wave_number(comps.omega)
        mu = math.radians(comps.heading_deg)
        kx, ky = k * math.cos(mu), k * math.sin(mu)
        # zeta = Re sum_c A_vc exp(i omega_e t), A_vc = a exp(i (eps - kx x - ky y))
        A = comps.amplitude * np.exp(1j * (comps.phase[None, :] - np.outer(x, kx) - np.outer(y, ky)))
        E = np.exp(1j * np.outer(comps.omega_e, key_times + start))          # (C, K)
        z = (A @ E).real.T
        dzdx = ((A * (-1j * kx)) @ E).real.T
        dzdy = ((A * (-1j * ky)) @ E).real.T
    vertices = np.stack([np.broadcast_to(x, (K, V)), np.broadcast_to(y, (K, V)), z], axis=2)
    normals = np.stack([-dzdx, -dzdy, np.ones_like(z)], axis=2)
    normals /= np.linalg.norm(normals, axis=2, keepdims=True)
    idx = np.arange(V).reshape(nx, ny)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return vertices, normals, faces


def utilisation_colour(u: float) -> tuple[float, float, float]:
    """RGB (0..1) of a utilisation: green 0, yellow 0.5, orange 0.85, red 1 and beyond."""
    u = max(0.0, float(u)) if math.isfinite(u) else 1.0
    for (u0, c0), (u1, c1) in zip(UTILISATION_STOPS[:-1], UTILISATION_STOPS[1:]):
        if u <= u1:
            s = (u - u0) / (u1 - u0)
            return tuple(float(a + s * (b - a)) for a, b in zip(c0, c1))
    return UTILISATION_STOPS[-1][1]


# ----------------------------------------------------------------------------------------------
# Crane shapes
# ----------------------------------------------------------------------------------------------

def _translation(p) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = p
    return m


def _y_to(u) -> np.ndarray:
    """A rotation whose y axis is the unit vector u (meshcat cylinders run along y)."""
    u = np.asarray(u, dtype=float) / np.linalg.norm(u)
    helper = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(u, helper)
    x /= np.linalg.norm(x)
    return np.column_stack([x, u, np.cross(x, u)])


def _segment_pose(p0, p1) -> np.ndarray:
    """Pose of a meshcat cylinder (along y, centred) spanning p0 -> p1."""
    m = np.eye(4)
    m[:3, :3] = _y_to(np.asarray(p1) - np.asarray(p0))
    m[:3, 3] = (np.asarray(p0) + np.asarray(p1)) / 2
    return m


@dataclass
class _Part:
    joint: int                 # pinocchio joint the part rides on (0: the crane base)
    name: str
    geometry: object
    colour: int
    pose: np.ndarray           # in the joint's frame


def _box(joint, name, lo, hi, colour):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return _Part(joint, name, g.Box((hi - lo).tolist()), colour, _translation((lo + hi) / 2))


def _parameter_parts(crane) -> list[_Part]:
    """Boxes per link, sized from the parameter file (the default crane's layout, models.crane)."""
    p = crane.parameters
    jid = {name: crane.model.getJointId(name) for name in crane.model.names[1:]}
    rs, col, boom = p["rotary_support"], p["column"], p["boom"]
    s = col["length_OK"] / 2.4                       # cross-sections scale with the crane
    ph = rs["pedestal_height"]
    parts = [_Part(0, "pedestal", g.Cylinder(ph, 0.35 * s), COLOURS["crane_dark"],
                   _segment_pose((0, 0, 0), (0, 0, ph)))]
    pivot = np.asarray(col["pivot"])
    front = max(0.5 * s, max((c["base"]["at"][0] for c in p["cylinders"].values()
                              if c["base"]["body"] == "slew_housing"), default=0.0) + 0.12 * s)
    parts.append(_box(jid["slew"], "slew_housing", (-0.5 * s, -0.35 * s, 0.0), (front, 0.35 * s, pivot[2] + 0.15 * s),
                      COLOURS["crane"]))
    w = 0.15 * s
    parts.append(_box(jid["alpha"], "column", (-w, -0.8 * w, -0.1 * s), (w, 0.8 * w, col["length_OK"] + 0.1 * s),
                      COLOURS["crane"]))
    outer, middle, inner = boom["outer"], boom["middle"], boom["inner"]
    h = 0.14 * s
    parts.append(_box(jid["phi"], "boom_outer", (-0.25 * s, -0.9 * h, -h), (outer["length"], 0.9 * h, h),
                      COLOURS["crane"]))
    # the middle and inner sections reach back inside the one before: twice their centre of mass
    lm = max(2 * abs(middle["com"][0]), middle["stroke"] + 0.3)
    li = max(2 * abs(inner["com"][0]), inner["stroke"] + 0.3)
    parts.append(_box(jid["tele_middle"], "boom_middle", (-lm, -0.72 * h, -0.8 * h), (0.0, 0.72 * h, 0.8 * h),
                      COLOURS["crane"]))
    tip = np.asarray(p["tip"]["C"])
    parts.append(_box(jid["tele_inner"], "boom_inner", (-li, -0.56 * h, -0.62 * h),
                      (max(tip[0], 0.05), 0.56 * h, 0.62 * h), COLOURS["crane"]))
    return parts


def _bone_parts(crane) -> list[_Part]:
    """A bare URDF: a bar from each joint to each child joint and to each frame offset from it."""
    model = crane.model
    segments = []
    for j in range(1, model.njoints):
        segments.append((model.parents[j], np.asarray(model.jointPlacements[j].translation)))
    for f in model.frames:
        if f.parentJoint > 0 and np.linalg.norm(f.placement.translation) > 1e-3:
            segments.append((f.parentJoint, np.asarray(f.placement.translation)))
    lengths = [np.linalg.norm(v) for _, v in segments if np.linalg.norm(v) > 1e-3]
    r = max(0.01, 0.06 * float(np.mean(lengths))) if lengths else 0.05
    parts, seen = [], set()
    for j, v in segments:
        key = (j, tuple(np.round(v, 6)))
        if np.linalg.norm(v) <= 1e-3 or key in seen:
            continue
        seen.add(key)
        parts.append(_Part(j, f"bone{len(parts)}", g.Cylinder(float(np.linalg.norm(v)), r), COLOURS["bone"],
                           _segment_pose(np.zeros(3), v)))
    for j in range(1, model.njoints):
        parts.append(_Part(j, f"joint{j}", g.Sphere(1.4 * r), COLOURS["crane_dark"], np.eye(4)))
    return parts


def _swing_parts(crane, load_kg: float) -> list[_Part]:
    """A swinging load's parts on its passive joints (`_Part.joint`: the index in `Suspension.passive_names`),
    from the full tree's frames: each pin's link a bar to the next pin; below the last pin the rotator, a bar
    down to the grapple, the grapple a box at its frame ("gripper") and the load a crate at its frame ("load",
    its centre of mass), sized as the rigid hook's."""
    s = crane.hanging
    full = s.model
    ids = [full.getJointId(name) for name in s.passive_names]
    scale = crane.parameters["column"]["length_OK"] / 2.4 if crane.parameters is not None else 0.4
    parts = []
    for i, j in enumerate(ids):
        for child in range(1, full.njoints):
            if full.parents[child] == j:
                v = np.asarray(full.jointPlacements[child].translation, float)
                if np.linalg.norm(v) > 1e-6:
                    parts.append(_Part(i, f"link_{full.names[child]}", g.Cylinder(float(np.linalg.norm(v)),
                                                                                 0.06 * scale),
                                       COLOURS["crane_dark"], _segment_pose(np.zeros(3), v)))
        parts.append(_Part(i, f"pin_{full.names[j]}", g.Sphere(0.07 * scale), COLOURS["crane_dark"], np.eye(4)))
    last = len(ids) - 1
    frames = {f.name: f for f in full.frames if f.parentJoint == ids[-1]}
    gripper_size = np.array([0.7, 0.5, 0.45]) * scale
    if "gripper" in frames:
        at = np.asarray(frames["gripper"].placement.translation, float)
        top = at + np.array([0.0, 0.0, gripper_size[2] / 2])
        if np.linalg.norm(top) > 1e-6:
            parts.append(_Part(last, "rotator", g.Cylinder(float(np.linalg.norm(top)), 0.08 * scale),
                               COLOURS["gripper"], _segment_pose(np.zeros(3), top)))
        parts.append(_Part(last, "gripper", g.Box(gripper_size.tolist()), COLOURS["gripper"], _translation(at)))
    if "load" in frames and load_kg and load_kg > 0:
        side = (load_kg / 700.0) ** (1 / 3)    # a crate of 700 kg/m^3
        parts.append(_Part(last, "load", g.Box([1.4 * side, side, 0.7 * side]), COLOURS["load"],
                           _translation(frames["load"].placement.translation)))
    return parts


@dataclass(frozen=True)
class _CylinderShape:
    name: str
    barrel_length: float
    rod_length: float
    barrel_radius: float
    rod_radius: float


def _cylinder_shapes(crane, lengths: dict[str, np.ndarray]) -> list[_CylinderShape]:
    """Barrel and rod of fixed lengths that always overlap between the shortest and longest length."""
    out = []
    for cyl in crane.cylinders:
        if cyl.retracted_length is not None:
            lmin, lmax = cyl.retracted_length, cyl.retracted_length + cyl.stroke
        else:
            lmin, lmax = float(np.min(lengths[cyl.name])), float(np.max(lengths[cyl.name]))
        barrel = 0.88 * lmin
        rod = min(0.95 * lmin, max(lmax - barrel + 0.06 * lmin, 0.3 * lmin))
        if cyl.bore is not None:
            rb, rr = 0.62 * cyl.bore, 0.5 * cyl.rod
        else:
            rb, rr = 0.035 * lmin, 0.02 * lmin
        out.append(_CylinderShape(cyl.name, barrel, rod, rb, rr))
    return out


@dataclass
class CraneMotion:
    """The crane at the frames, in its base frame: joint poses (F, njoints, 4, 4), cylinder end points
    (F, ncyl, 2, 3) (base eye, rod eye), the pose of the rigid rotator/load at C (F, 4, 4) or None, and
    with a swinging load the poses (F, p, 4, 4) of its passive joints (the full tree's, `models.crane.
    Suspension.passive`) or None."""

    joints: np.ndarray
    cylinder_ends: np.ndarray
    hook: np.ndarray | None
    pins: np.ndarray | None = None


def crane_motion(crane, q, q_passive=None) -> CraneMotion:
    """The crane's poses at the actuated joint positions q (F, n); with `q_passive` (F, p), a hanging load's
    pins at those angles: its passive joints posed by the full tree's forward kinematics (and no rigid hook)."""
    model, data = crane.model, crane.make_data().pin
    F = len(q)
    joints = np.zeros((F, model.njoints, 4, 4))
    ends = np.zeros((F, len(crane.cylinders), 2, 3))
    swinging = q_passive is not None
    hook = np.zeros((F, 4, 4)) if "C" in crane.frames and not swinging else None
    pins = None
    if swinging:
        s = crane.hanging
        full, full_data = s.model, s.model.createData()
        joint_ids = [full.getJointId(name) for name in s.passive_names]
        pins = np.zeros((F, len(joint_ids), 4, 4))
        for k in range(F):
            pin.forwardKinematics(full, full_data, s.full(np.asarray(q[k], float), np.asarray(q_passive[k], float)))
            for i, j in enumerate(joint_ids):
                pins[k, i] = full_data.oMi[j].homogeneous
    for k in range(F):
        pin.framesForwardKinematics(model, data, np.asarray(q[k], dtype=float))
        for j in range(model.njoints):
            joints[k, j] = data.oMi[j].homogeneous
        for i, cyl in enumerate(crane.cylinders):
            ends[k, i, 0] = data.oMf[cyl.base_frame].translation
            ends[k, i, 1] = data.oMf[cyl.rod_frame].translation
        if hook is not None:
            m = data.oMf[crane.frames["C"]]
            x = m.rotation[:, 0]
            yaw = math.atan2(x[1], x[0]) if math.hypot(x[0], x[1]) > 1e-6 else 0.0
            c, s = math.cos(yaw), math.sin(yaw)
            hook[k] = np.eye(4)
            hook[k, :3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
            hook[k, :3, 3] = m.translation
    return CraneMotion(joints, ends, hook, pins)


# ----------------------------------------------------------------------------------------------
# A meshcat window that records instead of talking to a server
# ----------------------------------------------------------------------------------------------

class _Lowered:
    """A meshcat command already lowered to its message dict (what `ViewerWindow.send` takes)."""

    def __init__(self, data: dict):
        self.data = data

    def lower(self) -> dict:
        return self.data


class SceneRecording:
    """Stand-in for meshcat's `ViewerWindow`: `meshcat.Visualizer(window=SceneRecording())` records the
    scene in memory, keeping what meshcat's server keeps (the last object, transform and properties of
    every path, the animation last) with no server running: `commands` gives them in replay order (what
    `planner.html.scene_html` embeds), `replay` sends them to a live meshcat window."""

    web_url = "(no server: a recorded scene; see planner.html.serve)"

    def __init__(self):
        self._entries: dict[tuple, dict] = {}
        self._order = 0
        self.metadata: dict = {}

    def send(self, command) -> None:
        data = command.lower()
        kind, path = data["type"], data.get("path", "")
        if kind == "delete":
            for key in [k for k in self._entries if k[1] == path or k[1].startswith(path.rstrip("/") + "/")]:
                del self._entries[key]
            return
        if kind == "set_object":   # a new object drops the properties set on the old one, as the server does
            for key in [k for k in self._entries if k[0] == "set_property" and k[1] == path]:
                del self._entries[key]
        key = (kind, path, data.get("property")) if kind == "set_property" else (kind, path)
        self._order += 1
        order = self._entries[key]["order"] if key in self._entries and kind != "set_property" else self._order
        self._entries[key] = {"order": order, "data": data}

    def commands(self) -> list[dict]:
        """The recorded commands in replay order: everything in the order it was first sent, animations last."""
        items = sorted(self._entries.items(), key=lambda kv: (kv[0][0] == "set_animation", kv[1]["order"]))
        return [v["data"] for _, v in items]

    def replay(self, window) -> None:
        """Send the recorded scene to a meshcat `ViewerWindow` (a live server)."""
        for data in self.commands():
            window.send(_Lowered(data))

    def open(self):
        raise LiftplanError("a recorded scene has no server to open; use planner.html.serve")

    def get_scene(self):
        raise LiftplanError("a recorded scene's HTML is written by planner.html (scene_html, export_html)")


class _MorphingSurface:
    """A three.js BufferGeometry whose keyframes are morph targets (position and normal)."""

    def __init__(self, vertices, normals, faces):
        self.uuid = str(uuid.uuid1())
        self.vertices = np.asarray(vertices, dtype=np.float32)
        self.normals = np.asarray(normals, dtype=np.float32)
        self.faces = np.asarray(faces, dtype=np.uint32)

    def intrinsic_transform(self):
        return np.eye(4)

    def lower_in_object(self, object_data):
        object_data.setdefault("geometries", []).append(self.lower(object_data))
        return self.uuid

    def lower(self, object_data):
        pack = pack_numpy_array
        return {"uuid": self.uuid, "type": "BufferGeometry", "data": {
            "attributes": {"position": pack(self.vertices[0].T), "normal": pack(self.normals[0].T)},
            "index": pack(self.faces.T),
            "morphAttributes": {"position": [pack(v.T) for v in self.vertices],
                                "normal": [pack(n.T) for n in self.normals]}}}


# ----------------------------------------------------------------------------------------------
# The scene
# ----------------------------------------------------------------------------------------------

def recording_visualizer():
    """A meshcat Visualizer drawing into a new `SceneRecording`."""
    return meshcat.Visualizer(window=SceneRecording())


def build_scene(plan, vis=None, *, fps: int = DEFAULT_FPS, sea_grid=SEA_GRID,
                sea_key_interval: float = SEA_KEY_INTERVAL, show_progress: bool = True):
    """The meshcat scene of a plan (a `Plan` or a plan.json path), animated: returns the visualizer.

    `vis`: a meshcat.Visualizer to draw into (a live server); None draws into a `SceneRecording` (whose
    `metadata` this fills), from which `planner.html.scene_html` makes the self-contained HTML. Objects live under /meshcat/liftplan:
    sea, vessel/{hull, deck, deckhouse}, vessel/crane/<link or joint>, vessel/crane/cylinders/<name>/
    {barrel, rod}, vessel/crane/hook/{rotator, gripper, load}; a swinging load (plan.json's `swing`):
    vessel/crane/joint_<pin>/{pin_<pin>, link_<next pin>} and, on the last pin, {rotator, gripper, load}
    instead of the hook."""
    plan = as_plan(plan)
    crane = plan.crane
    vis = vis if vis is not None else recording_visualizer()
    swing = swing_series(plan)
    times = frame_times(plan, fps)
    F = len(times)
    q = _interp_rows(times, plan.t, plan.q)           # after the plan's end: held at its last pose
    hull, pedestal = hull_of(plan), pedestal_of(plan)
    vessel = vessel_poses(plan, times)
    motion = crane_motion(crane, q, None if swing is None else swing.at(plan, times))
    lengths = {c.name: np.linalg.norm(motion.cylinder_ends[:, i, 1] - motion.cylinder_ends[:, i, 0], axis=1)
               for i, c in enumerate(crane.cylinders)}
    util = cylinder_utilisation(plan, times)
    buckling = cylinder_buckling_utilisation(plan, times)
    # a barrel shows its cylinder's governing utilisation: force against capacity or push against buckling
    governing = {name: np.fmax(u, buckling[name]) if name in buckling else u for name, u in util.items()}

    root = vis["liftplan"]
    # the orbit camera turns about the world origin: put the crane's mean position there
    base_mean = np.mean(vessel[:, :3, 3], axis=0) + pedestal
    centre = base_mean + np.array([2.0, 0.0, 3.0])
    root.set_transform(_translation(-centre))

    # sea: one morphing mesh (static flat plane for a calm plan)
    step = max(1, int(round(max(sea_key_interval, (times[-1] - times[0]) / MAX_SEA_KEYS) * fps)))
    last = int(np.searchsorted(times, plan.t[-1] - 1e-9))     # the frame at set-down: the sea held after it
    key_frames = list(range(0, last + 1, step))
    if key_frames[-1] != last:
        key_frames.append(last)
    calm = sea_components(plan) is None
    if calm:
        key_frames = [0]
    verts, normals, faces = sea_surface(plan, times[key_frames], sea_grid)
    sea_material = g.MeshPhongMaterial(color=COLOURS["sea"], opacity=0.82, shininess=60, morphTargets=True,
                                       morphNormals=True)
    root["sea"].set_object(g.Mesh(_MorphingSurface(verts, normals, faces), sea_material))

    # vessel in its body frame G
    v = root["vessel"]
    keel = -(hull.draft + hull.zg)
    half_l = hull.length / 2
    v["hull"].set_object(g.Box([hull.length, hull.beam, hull.deck - keel]),
                         g.MeshPhongMaterial(color=COLOURS["hull"]))
    v["hull"].set_transform(_translation((0, 0, (hull.deck + keel) / 2)))
    v["deck"].set_object(g.Box([hull.length - 0.6, hull.beam - 0.6, 0.1]), g.MeshPhongMaterial(color=COLOURS["deck"]))
    v["deck"].set_transform(_translation((0, 0, hull.deck + 0.05)))
    house = (min(12.0, 0.15 * hull.length), 0.7 * hull.beam, 6.0)
    v["deckhouse"].set_object(g.Box(list(house)), g.MeshPhongMaterial(color=COLOURS["deckhouse"]))
    v["deckhouse"].set_transform(_translation((-half_l + house[0] / 2 + 1.0, 0, hull.deck + house[2] / 2)))

    # crane on the pedestal
    c = v["crane"]
    c.set_transform(_translation(pedestal))
    parts = _parameter_parts(crane) if crane.parameters is not None else _bone_parts(crane)
    moving = sorted({p.joint for p in parts if p.joint > 0})
    for part in parts:
        node = c[part.name] if part.joint == 0 else c[f"joint_{crane.model.names[part.joint]}"][part.name]
        node.set_object(part.geometry, g.MeshPhongMaterial(color=part.colour))
        node.set_transform(part.pose)
    shapes = _cylinder_shapes(crane, lengths)
    for shape in shapes:
        cn = c["cylinders"][shape.name]
        cn["barrel"].set_object(g.Cylinder(shape.barrel_length, shape.barrel_radius),
                                g.MeshPhongMaterial(color=0x1aa633))
        cn["rod"].set_object(g.Cylinder(shape.rod_length, shape.rod_radius), g.MeshPhongMaterial(color=COLOURS["rod"]))
    load_kg = plan.load_kg if plan.load_kg is not None else crane.load_mass
    if motion.hook is not None:
        s = crane.parameters["column"]["length_OK"] / 2.4 if crane.parameters is not None else 0.4
        h = c["hook"]
        h["rotator"].set_object(g.Cylinder(0.35 * s, 0.08 * s), g.MeshPhongMaterial(color=COLOURS["gripper"]))
        h["rotator"].set_transform(_segment_pose((0, 0, 0), (0, 0, -0.35 * s)))
        h["gripper"].set_object(g.Box([0.7 * s, 0.5 * s, 0.45 * s]), g.MeshPhongMaterial(color=COLOURS["gripper"]))
        h["gripper"].set_transform(_translation((0, 0, -0.35 * s - 0.225 * s)))
        if load_kg and load_kg > 0:
            side = (load_kg / 700.0) ** (1 / 3)    # a crate of 700 kg/m^3
            h["load"].set_object(g.Box([1.4 * side, side, 0.7 * side]), g.MeshPhongMaterial(color=COLOURS["load"]))
            h["load"].set_transform(_translation((0, 0, -0.8 * s - 0.35 * side)))
    swing_parts = _swing_parts(crane, load_kg) if swing is not None else []
    for part in swing_parts:
        node = c[f"joint_{swing.passive_joints[part.joint]}"][part.name]
        node.set_object(part.geometry, g.MeshPhongMaterial(color=part.colour))
        node.set_transform(part.pose)

    # the animation
    anim = Animation(default_framerate=fps)
    for k in progress(range(F), "scene: animation", total=F) if show_progress else range(F):
        with anim.at_frame(vis, k) as frame:
            fv = frame["liftplan"]["vessel"]
            fv.set_transform(vessel[k])
            fc = fv["crane"]
            for j in moving:
                fc[f"joint_{crane.model.names[j]}"].set_transform(motion.joints[k, j])
            for i, shape in enumerate(shapes):
                p0, p1 = motion.cylinder_ends[k, i]
                u = (p1 - p0) / max(np.linalg.norm(p1 - p0), 1e-9)
                fc["cylinders"][shape.name]["barrel"].set_transform(_segment_pose(p0, p0 + shape.barrel_length * u))
                fc["cylinders"][shape.name]["rod"].set_transform(_segment_pose(p1 - shape.rod_length * u, p1))
                if shape.name in util:
                    fc["cylinders"][shape.name]["barrel"]["<object>"].set_property(
                        "material.color", "color", list(utilisation_colour(governing[shape.name][k])))
            if motion.hook is not None:
                fc["hook"].set_transform(motion.hook[k])
            if motion.pins is not None:
                for i, name in enumerate(swing.passive_joints):
                    fc[f"joint_{name}"].set_transform(motion.pins[k, i])
    if not calm:
        sea_node = ["liftplan", "sea", "<object>"]
        for i, kf in enumerate(key_frames):
            for neighbour, value in ((i - 1, 0.0), (i, 1.0), (i + 1, 0.0)):
                if 0 <= neighbour < len(key_frames):
                    with anim.at_frame(vis, key_frames[neighbour]) as frame:
                        node = frame
                        for name in sea_node:
                            node = node[name]
                        node.set_property(f"morphTargetInfluences[{i}]", "number", value)
    lowered = {"type": "set_animation", "animations": anim.lower(), "path": ANIMATION_PATH,
               "options": {"play": True, "repetitions": 1000}}
    vis.window.send(_Lowered(lowered))

    # view: no grid (it would cut through the hull), a camera that sees crane, deck and sea
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    vis["/Cameras/default/rotated"].set_object(g.PerspectiveCamera(fov=50, near=0.1, far=3000))
    eye = np.array([-11.0, -17.0, 7.5])                    # world offset from the orbit target
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(eye[0]), float(eye[2]), float(-eye[1])])
    if isinstance(vis.window, SceneRecording):
        vis.window.metadata = {
            "title": f"liftplan: {Path(plan.path).name}", "plan": plan.path, "crane": crane.name,
            "duration_s": float(plan.t[-1] - plan.t[0]), "frames": F, "fps": fps, "sea_keys": len(key_frames),
            "sea": None if calm else {k: sea_state_of(plan).get(k) for k in ("hs_m", "tp_s", "heading_deg", "seed")},
            "hull": {"length_m": hull.length, "beam_m": hull.beam, "draft_m": hull.draft},
            "pedestal_m": pedestal.tolist(), "links": [p.name for p in parts + swing_parts],
            **({"swing": {"passive_joints": list(swing.passive_joints), "set_down_s": float(plan.t[-1] - plan.t[0]),
                          "settle_s": float(swing.end_time - plan.t[-1])}} if swing is not None else {}),
            "cylinders": {s.name: float(np.nanmax(util[s.name])) if s.name in util else None for s in shapes}}
    return vis
