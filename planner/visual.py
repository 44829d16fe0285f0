"""See a plan: the meshcat scene of crane, vessel and sea, its static HTML export, and the PNG plots.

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
  rotator, grapple and load hanging at C; for a bare URDF, "bones" between joint frames. Each
  hydraulic cylinder is a barrel from its `<name>_base` frame and a rod from its `<name>_rod` frame,
  the barrel coloured by its governing utilisation at that instant (green 0, yellow 0.5, orange 0.85,
  red 1 and beyond): the larger of force over capacity (`cylinders.<name>.force_N` and the push/pull
  capacities of plan.json) and push force over the buckling allowance at the rod's length
  (`buckling_allowance`, models.hydraulics).

`export_html(plan, path)` writes the scene as one self-contained HTML file (the meshcat viewer's
JavaScript and every drawing command embedded) that opens in a browser with no server running; an
overlay in its corner follows the animation's clock and shows the plan time, the segment and each
cylinder's force and buckling utilisation (`overlay_data`). `serve(plan_path)` shows the same scene
on a live meshcat server (meshcat's own page: no overlay there).

Plots (`write_plots`, matplotlib Figures rendered by Agg, PNG; each `*_figure` returns the Figure):
joint angles (deg) and telescope extensions (mm) in separate rows, positions and speeds, every line
its own colour, dash and marker; rod forces (+ push) against the push and pull capacity and the
buckling limit at the rod's length; flows against the pump capacity; the vessel's heave and the
crane base's vertical motion about their means, roll and pitch. Segment names sit on the segment
boundaries, every axis states its unit, and a legend goes in a corner no line crosses or else
outside the axes. `write_sea_plot` draws the wave spectrum, the RAOs (translations in m/m and
rotations in deg/m on separate axes) and the response spectra for `liftplan sea --plot`.
"""
from __future__ import annotations

import base64
import html as html_lib
import math
import os
import re
import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from liftplan.models.crane import is_prismatic
from liftplan.models.errors import LiftplanError

DEFAULT_FPS = 30
SEA_KEY_INTERVAL = 0.25          # s between keyframes of the sea surface
MAX_SEA_KEYS = 160               # long plans get sparser sea keys, so the HTML stays a few MB
SEA_GRID = (49, 29)              # vertices along x and y
DEFAULT_PEDESTAL = (20.0, 0.0, 5.0)   # m from G, when a plan names no sea state (the default lift's x, z)
ANIMATION_PATH = "/liftplan-animation"  # stored last in meshcat's scene tree: replayed after the objects

COLOURS = {"hull": 0x3b4656, "deck": 0x8c7b5a, "deckhouse": 0xd9d9d9, "sea": 0x1d5fa0, "crane": 0xf2b705,
           "crane_dark": 0x9c7a0a, "rod": 0xc8ccd0, "gripper": 0x505050, "load": 0x8b5a2b, "bone": 0xf2b705}
UTILISATION_STOPS = ((0.0, (0.10, 0.65, 0.20)), (0.5, (0.95, 0.85, 0.10)), (0.85, (0.95, 0.50, 0.05)),
                     (1.0, (0.85, 0.08, 0.08)))


# ----------------------------------------------------------------------------------------------
# Input
# ----------------------------------------------------------------------------------------------

def as_plan(plan):
    """A `planner.planfile.Plan` from a Plan or the path of a plan.json (validated by `read_plan`)."""
    from .planfile import Plan, read_plan
    if isinstance(plan, Plan):
        return plan
    if isinstance(plan, (str, os.PathLike)):
        return read_plan(plan)
    raise LiftplanError(f"cannot show a {type(plan).__name__}", valid="a plan.json path or a planner.planfile.Plan")


def _sea_state(plan) -> dict | None:
    sea = plan.raw.get("sea_state")
    return sea if isinstance(sea, dict) else None


def pedestal_of(plan) -> np.ndarray:
    """The crane pedestal P relative to G (m, body axes): `sea_state.pedestal_m`, else DEFAULT_PEDESTAL."""
    sea = _sea_state(plan)
    p = sea.get("pedestal_m") if sea else None
    try:
        p = np.asarray(p if p is not None else DEFAULT_PEDESTAL, dtype=float)
    except (TypeError, ValueError):
        raise LiftplanError(f"pedestal_m = {p!r}", file=plan.path, key="sea_state.pedestal_m",
                            valid="three numbers (m)") from None
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise LiftplanError(f"pedestal_m = {p.tolist()!r}", file=plan.path, key="sea_state.pedestal_m",
                            valid="three finite numbers (m)")
    return p


@dataclass(frozen=True)
class Hull:
    """The hull drawn: the default barge's box (a RAO table carries no hull geometry), SI."""

    length: float
    beam: float
    draft: float
    zg: float            # G above the still waterline
    deck: float          # deck height above G (the pedestal's z)
    name: str


def hull_of(plan) -> Hull:
    from liftplan.models.seakeeping.vessel import default_barge

    b = default_barge()
    deck = float(pedestal_of(plan)[2])
    keel = -(b.draft + b.zg)
    if deck <= keel + 0.5:
        deck = keel + b.draft + 1.0   # a pedestal below the waterline: draw a 1 m freeboard
    return Hull(b.length, b.beam, b.draft, b.zg, deck, b.name)


# ----------------------------------------------------------------------------------------------
# Motion sampled at the animation frames
# ----------------------------------------------------------------------------------------------

def frame_times(plan, fps: int = DEFAULT_FPS) -> np.ndarray:
    """Animation frame times over the plan (s, from the plan's first time), the last one at its end."""
    t0, t1 = float(plan.t[0]), float(plan.t[-1])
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


def vessel_poses(plan, times) -> np.ndarray:
    """Poses (F, 4, 4) of the vessel body frame G in O: T_OG = T_OB Trans(-P); a calm plan keeps G at
    its still-water height zg with level axes."""
    hull, p = hull_of(plan), pedestal_of(plan)
    poses = np.tile(np.eye(4), (len(times), 1, 1))
    if plan.base is None:
        poses[:, 2, 3] = hull.zg
        return poses
    tb = plan.base.t
    s = plan.base.sample(np.clip(times, tb[0], tb[-1])) if len(tb) > 1 else plan.base.sample(times)
    poses[:, :3, :3] = s.rotation
    poses[:, :3, 3] = s.position - np.einsum("mij,j->mi", s.rotation, p)
    return poses


def _components(plan):
    """The wave components of the plan's seeded record (`models.seakeeping.record.wave_field`, the same
    field whose window is the plan's `base_motion`), or None for a calm plan."""
    from liftplan.models.seakeeping.record import record_period, wave_field

    sea = _sea_state(plan)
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
    found = _components(plan)
    if found is not None:
        comps, start = found
        from liftplan.models.seakeeping.rao import wave_number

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


@dataclass(frozen=True)
class CylinderSeries:
    """One `cylinders.<name>` block of plan.json, validated (SI): rod force (N,) (+ push), push and pull
    capacity, oil flow into the cylinder (N,) or None, the largest utilisations the plan states or None."""

    force: np.ndarray
    push: float
    pull: float
    flow: np.ndarray | None
    utilisation_max: float | None
    buckling_utilisation_max: float | None


def _series(plan, value, key: str) -> np.ndarray:
    try:
        x = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise LiftplanError("must be a list of numbers", file=plan.path, key=key) from None
    if x.shape != plan.t.shape or not np.all(np.isfinite(x)):
        raise LiftplanError(f"has shape {list(x.shape)} or non-finite values", file=plan.path, key=key,
                            valid=f"{plan.t.size} finite numbers, one per time")
    return x


def _number(plan, value, key: str, optional: bool = False, positive: bool = False) -> float | None:
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or \
            (positive and value <= 0):
        raise LiftplanError(f"= {value!r}", file=plan.path, key=key,
                            valid="a finite number" + (" > 0" if positive else "") + (" or null" if optional else ""))
    return float(value)


def cylinder_series(plan) -> dict[str, CylinderSeries]:
    """The `cylinders` blocks of plan.json as `CylinderSeries`; a malformed block is a LiftplanError naming
    its key."""
    blocks = plan.raw.get("cylinders") or {}
    if not isinstance(blocks, dict):
        raise LiftplanError("must be an object of cylinder blocks", file=plan.path, key="cylinders")
    out = {}
    for name, c in blocks.items():
        key = f"cylinders.{name}"
        if not isinstance(c, dict) or not {"force_N", "capacity_push_N", "capacity_pull_N"} <= set(c):
            raise LiftplanError("needs force_N, capacity_push_N and capacity_pull_N", file=plan.path, key=key)
        out[str(name)] = CylinderSeries(
            _series(plan, c["force_N"], f"{key}.force_N"),
            _number(plan, c["capacity_push_N"], f"{key}.capacity_push_N", positive=True),
            _number(plan, c["capacity_pull_N"], f"{key}.capacity_pull_N", positive=True),
            _series(plan, c["flow_m3s"], f"{key}.flow_m3s") if c.get("flow_m3s") is not None else None,
            _number(plan, c.get("utilisation_max"), f"{key}.utilisation_max", optional=True),
            _number(plan, c.get("buckling_utilisation_max"), f"{key}.buckling_utilisation_max", optional=True))
    return out


def pump_series(plan) -> tuple[np.ndarray | None, float | None]:
    """plan.json's `pump` block: total flow (N,) m^3/s and capacity m^3/s, each None when absent."""
    pump = plan.raw.get("pump") or {}
    if not isinstance(pump, dict):
        raise LiftplanError("must be an object", file=plan.path, key="pump", valid='{"flow_m3s": [...], '
                                                                                   '"capacity_m3s": ...}')
    flow = _series(plan, pump["flow_m3s"], "pump.flow_m3s") if pump.get("flow_m3s") is not None else None
    cap = pump.get("capacity_m3s")
    # an unlimited pump is written as null or left out; a number must be a finite positive flow
    return flow, _number(plan, cap, "pump.capacity_m3s", optional=True, positive=True)


def cylinder_utilisation(plan, times) -> dict[str, np.ndarray]:
    """Utilisation (F,) of each cylinder at `times`: force / push capacity when pushing, -force / pull
    capacity when pulling, the force taken linearly between samples, from plan.json's `cylinders` blocks
    (cylinders without one are absent)."""
    out = {}
    for name, c in cylinder_series(plan).items():
        f = np.interp(times, plan.t, c.force)
        out[name] = np.where(f >= 0, f / c.push, -f / c.pull)
    return out


def buckling_allowance(plan) -> dict[str, np.ndarray]:
    """Per cylinder, the push force (N) its rod may carry against buckling at its actual length along the
    plan: `models.limits.allowed_push_force` (F_K / safety factor) with the crane's own buckling options,
    the allowance behind the `<cylinder>.buckling` limit of the plan's load check."""
    from liftplan.models.cylinder import CylinderSizes, buckling_options
    from liftplan.models.hydraulics import lengths_and_transmissions
    from liftplan.models.limits import allowed_push_force

    crane = plan.crane
    lengths, _ = lengths_and_transmissions(crane, plan.q)
    sizes, options = CylinderSizes.from_crane(crane), buckling_options(crane)
    return {name: np.asarray(allowed_push_force(sizes.rod[k], lengths[:, k], options[name]), dtype=float)
            for k, name in enumerate(sizes.names)}


def cylinder_buckling_utilisation(plan, times) -> dict[str, np.ndarray]:
    """Buckling utilisation (F,) of each cylinder at `times`: push force (plan.json `force_N`, pulling
    counts 0) over `buckling_allowance`, the `<cylinder>.buckling` limit of `planner.check`."""
    series = cylinder_series(plan)
    allowance = buckling_allowance(plan) if series else {}
    return {name: np.interp(times, plan.t, np.maximum(c.force, 0.0) / allowance[name])
            for name, c in series.items() if name in allowance}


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
    import meshcat.geometry as g

    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return _Part(joint, name, g.Box((hi - lo).tolist()), colour, _translation((lo + hi) / 2))


def _parameter_parts(crane) -> list[_Part]:
    """Boxes per link, sized from the parameter file (the default crane's layout, models.crane)."""
    import meshcat.geometry as g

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
    import meshcat.geometry as g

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
    (F, ncyl, 2, 3) (base eye, rod eye), the pose of the hanging rotator/load at C (F, 4, 4)."""

    joints: np.ndarray
    cylinder_ends: np.ndarray
    hook: np.ndarray | None


def crane_motion(crane, q) -> CraneMotion:
    import pinocchio as pin

    model, data = crane.model, crane.make_data().pin
    F = len(q)
    joints = np.zeros((F, model.njoints, 4, 4))
    ends = np.zeros((F, len(crane.cylinders), 2, 3))
    hook = np.zeros((F, 4, 4)) if "C" in crane.frames else None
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
    return CraneMotion(joints, ends, hook)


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
    every path, the animation last), so `vis.static_html()` works with no server running; `replay`
    sends the scene to a live meshcat window."""

    web_url = "(no server: a recorded scene; see planner.visual.serve)"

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
        raise LiftplanError("a recorded scene has no server to open; use planner.visual.serve")

    def get_scene(self) -> str:
        """The static HTML of the scene (what `meshcat.Visualizer.static_html` returns)."""
        import meshcat
        import umsgpack

        js = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
        blobs = ",\n".join(f'"{base64.b64encode(umsgpack.packb(d)).decode("ascii")}"'
                            for d in content_ids(self.commands()))
        from liftplan.models.files import json_text

        meta = json_text(self.metadata, indent=None).replace("</", "<\\/")   # JSON.parse takes no NaN
        title = html_lib.escape(str(self.metadata.get("title", "liftplan scene")))
        return _HTML.format(title=title, mainminjs=js, commands=blobs, metadata=meta)


_UUID = re.compile(r"[0-9a-fA-F]{8}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{12}")


def content_ids(commands: list[dict]) -> list[dict]:
    """The commands with every uuid (meshcat makes time-based uuid1s for its objects, geometries and
    materials) replaced by a uuid5 of the command's content with its uuids blanked and the id's rank in it:
    the same scene gives the same bytes, and references between commands stay consistent."""
    import hashlib

    import umsgpack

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
// the plan time and each cylinder's utilisation at the animation's current time (planner.visual.overlay_data)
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


class _MorphingSurface:
    """A three.js BufferGeometry whose keyframes are morph targets (position and normal)."""

    def __init__(self, vertices, normals, faces):
        import uuid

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
        from meshcat.geometry import pack_numpy_array as pack

        return {"uuid": self.uuid, "type": "BufferGeometry", "data": {
            "attributes": {"position": pack(self.vertices[0].T), "normal": pack(self.normals[0].T)},
            "index": pack(self.faces.T),
            "morphAttributes": {"position": [pack(v.T) for v in self.vertices],
                                "normal": [pack(n.T) for n in self.normals]}}}


# ----------------------------------------------------------------------------------------------
# The scene
# ----------------------------------------------------------------------------------------------

def _recording_visualizer():
    import meshcat

    return meshcat.Visualizer(window=SceneRecording())


def build_scene(plan, vis=None, *, fps: int = DEFAULT_FPS, sea_grid=SEA_GRID,
                sea_key_interval: float = SEA_KEY_INTERVAL, show_progress: bool = True):
    """The meshcat scene of a plan (a `Plan` or a plan.json path), animated: returns the visualizer.

    `vis`: a meshcat.Visualizer to draw into (a live server); None draws into a `SceneRecording`, from
    which `vis.static_html()` gives the self-contained HTML. Objects live under /meshcat/liftplan:
    sea, vessel/{hull, deck, deckhouse}, vessel/crane/<link or joint>, vessel/crane/cylinders/<name>/
    {barrel, rod}, vessel/crane/hook/{rotator, gripper, load}."""
    import meshcat.geometry as g
    from meshcat.animation import Animation

    from .progress import progress

    plan = as_plan(plan)
    crane = plan.crane
    vis = vis if vis is not None else _recording_visualizer()
    times = frame_times(plan, fps)
    F = len(times)
    q = _interp_rows(times, plan.t, plan.q)
    hull, pedestal = hull_of(plan), pedestal_of(plan)
    vessel = vessel_poses(plan, times)
    motion = crane_motion(crane, q)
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
    key_frames = list(range(0, F, step))
    if key_frames[-1] != F - 1:
        key_frames.append(F - 1)
    calm = _components(plan) is None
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
            "sea": None if calm else {k: _sea_state(plan).get(k) for k in ("hs_m", "tp_s", "heading_deg", "seed")},
            "hull": {"length_m": hull.length, "beam_m": hull.beam, "draft_m": hull.draft},
            "pedestal_m": pedestal.tolist(), "links": [p.name for p in parts],
            "cylinders": {s.name: float(np.nanmax(util[s.name])) if s.name in util else None for s in shapes},
            "overlay": overlay_data(plan, times, fps, util, buckling)}
    return vis


def _rounded(x, digits: int = 4) -> list:
    return [None if not math.isfinite(v) else round(float(v), digits) for v in np.asarray(x, dtype=float)]


def overlay_data(plan, times, fps: int, util: dict, buckling: dict) -> dict:
    """What plan.html's overlay shows as the animation runs (the page's script reads it, frame k at clip
    time k / fps): the plan time of each frame (s), the segments, and per cylinder the force utilisation
    (force over capacity in its direction) and the buckling utilisation at each frame, with the colour
    stops of the barrels."""
    return {"fps": fps, "t_s": _rounded(times), "duration_s": float(plan.t[-1] - plan.t[0]),
            "segments": [[name, t0, t1] for name, t0, t1 in plan_segments(plan)],
            "stops": [[u, list(c)] for u, c in UTILISATION_STOPS],
            "cylinders": {name: {"force": _rounded(u), "buckling": _rounded(buckling[name]) if name in buckling
                                 else None} for name, u in util.items()}}


def export_html(plan, html_path, **options) -> Path:
    """Write the animated scene of a plan (a `Plan` or a plan.json path) as one self-contained HTML file
    (atomically). Options as `build_scene`."""
    from liftplan.models.crane import write_atomic

    html_path = Path(html_path)
    folder = html_path.resolve().parent
    if not folder.is_dir() or not os.access(folder, os.W_OK):
        raise LiftplanError("cannot write here: the folder does not exist or is not writable", file=str(html_path))
    vis = build_scene(plan, **options)
    write_atomic(html_path, vis.static_html())
    return html_path


def serve(plan_path, open_browser: bool = False, *, block: bool = True, **options):
    """Show a plan on a live meshcat server (started here); `open_browser` opens it in the default browser.
    Blocks until Ctrl-C when `block`; returns the live visualizer (whose server ends with this process)."""
    import time

    import meshcat

    from . import meshcat_server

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
    return _recording_visualizer().static_html()


# ----------------------------------------------------------------------------------------------
# Plots
# ----------------------------------------------------------------------------------------------

def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    """Save a figure as PNG, atomically (`models.files.atomic_path`)."""
    from liftplan.models.files import atomic_path

    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
    finally:
        _pyplot().close(fig)
    return path


KN = 1e-3      # N -> kN
LPM = 6e4      # m^3/s -> l/min
# one style per line of a panel: colour, dash pattern and marker all differ, and the markers of
# neighbouring lines sit at different samples, so lines that coincide (the two telescopes retracting
# together) stay distinguishable
LINE_STYLES = (("-", "o"), ("--", "s"), ("-.", "^"), (":", "D"), ((0, (6, 2, 1, 2, 1, 2)), "v"), ((0, (2, 1)), "P"))
LEGEND_OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0, "fontsize": 8}
LEGEND_CORNERS = ("upper right", "upper left", "lower right", "lower left")


def _figure(rows: int, cols: int, height: float, width: float = 10.0, **subplots):
    """A matplotlib Figure (not registered with pyplot, so none is left open) and its axes (rows, cols)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    return fig, fig.subplots(rows, cols, squeeze=False, **subplots)


def legend_overlaps_data(ax, legend=None) -> bool:
    """Whether the legend's box, as laid out, meets any line drawn in the axes (display coordinates; a
    segment between two samples counts, not only the samples)."""
    legend = legend if legend is not None else ax.get_legend()
    box = legend.get_window_extent()
    return any(line.get_transform().transform_path(line.get_path()).intersects_bbox(box, filled=False)
               for line in ax.get_lines())


def _place_legends(fig, axes) -> None:
    """Each axes' legend in the first corner that no line crosses, else outside the axes on the right. One
    layout for all: a legend inside the axes does not change it, and its box is known without redrawing."""
    fig.draw_without_rendering()
    for ax in axes:
        for loc in LEGEND_CORNERS:
            if not legend_overlaps_data(ax, ax.legend(loc=loc, fontsize=8)):
                break
        else:
            _legend_outside(ax)


def _legend_outside(ax):
    legend = ax.legend(**LEGEND_OUTSIDE)
    legend.set_gid("outside")
    return legend


def _settle_legends(fig):
    """After the layout has settled (legends moved outside shrink the axes), move any legend inside the
    axes that now meets a line outside; returns the figure."""
    for _ in range(3):
        fig.draw_without_rendering()
        moved = False
        for ax in fig.axes:
            legend = ax.get_legend()
            if legend is not None and legend.get_gid() != "outside" and legend_overlaps_data(ax, legend):
                _legend_outside(ax)
                moved = True
        if not moved:
            break
    return fig


def _line_style(i: int, n_samples: int, n_lines: int) -> dict:
    ls, marker = LINE_STYLES[i % len(LINE_STYLES)]
    step = max(2, n_samples // 10)
    return {"color": f"C{i % 10}", "ls": ls, "lw": 1.5, "marker": marker, "ms": 5,
            "markevery": (int(i * step / max(n_lines, 1)) % step, step)}


def plan_segments(plan) -> list[tuple[str, float, float]]:
    """(name, start, end) (s) of the plan's `segments`, in time order (a segment without an end runs to the
    plan's end); a malformed list is a LiftplanError naming the entry."""
    segments = plan.raw.get("segments")
    if segments is None:
        return []
    if not isinstance(segments, list):
        raise LiftplanError("must be a list of segments", file=plan.path, key="segments",
                            valid='[{"name": ..., "t_start_s": ..., "t_end_s": ...}, ...]')
    out = []
    for i, seg in enumerate(segments):
        key = f"segments[{i}]"
        if not isinstance(seg, dict) or not isinstance(seg.get("name"), str) or "t_start_s" not in seg:
            raise LiftplanError("needs a name (text) and t_start_s", file=plan.path, key=key)
        t0 = _number(plan, seg["t_start_s"], f"{key}.t_start_s")
        t1 = _number(plan, seg.get("t_end_s", float(plan.t[-1])), f"{key}.t_end_s")
        out.append((seg["name"], t0, t1))
    return sorted(out, key=lambda s: s[1])


def _segments(ax, plan, names: bool = False) -> None:
    """Segment boundaries as dotted lines; with `names`, each segment's name on its starting boundary
    (a tick of a secondary x axis along the top, so no name covers the data)."""
    segs = plan_segments(plan)
    for b in sorted({s[1] for s in segs} | {s[2] for s in segs}):
        ax.axvline(b, color="0.45", lw=0.8, ls=":", gid="segment-boundary")
    if names and segs:
        top = ax.secondary_xaxis("top")
        top.set_xticks([s[1] for s in segs], labels=[s[0] for s in segs])
        top.tick_params(axis="x", labelsize=8, direction="in", length=6)
        for label in top.get_xticklabels():
            label.set_horizontalalignment("left")
        top.set_gid("segment-names")


def _x_label(ax, label: str) -> None:
    """The x label on the bottom row only (the axes above share its x axis and hide their tick labels)."""
    spec = ax.get_subplotspec()
    if spec is None or spec.is_last_row():
        ax.set_xlabel(label)
    ax.grid(alpha=0.3)


def _time_axis(ax) -> None:
    _x_label(ax, "time (s)")


def joints_figure(plan):
    """Joint angles (deg) and telescope extensions (mm) in separate rows, positions left, speeds right."""
    crane = plan.crane
    groups = [([i for i in range(crane.nq) if not is_prismatic(crane, i)], 180.0 / math.pi,
               "joint angle (deg)", "angular speed (deg/s)"),
              ([i for i in range(crane.nq) if is_prismatic(crane, i)], 1e3,
               "extension (mm)", "extension speed (mm/s)")]
    groups = [g for g in groups if g[0]]
    fig, axes = _figure(len(groups), 2, 2.9 * len(groups) + 1.0, width=12.0, sharex=True)
    for row, (idx, scale, q_label, v_label) in zip(axes, groups):
        aq, av = row
        for n, i in enumerate(idx):
            style = _line_style(n, plan.t.size, len(idx))
            aq.plot(plan.t, plan.q[:, i] * scale, label=crane.joint_names[i], **style)
            av.plot(plan.t, plan.v[:, i] * scale, label=crane.joint_names[i], **style)
        aq.set_ylabel(q_label)
        av.set_ylabel(v_label)
        _legend_outside(av)
    for k, ax in enumerate(axes.ravel()):
        _time_axis(ax)
        _segments(ax, plan, names=k < 2)
    fig.suptitle(f"joint motions: {plan.raw.get('method', 'plan')}, {plan.t[-1] - plan.t[0]:.2f} s")
    return fig


def cylinder_forces_figure(plan):
    """Each cylinder's rod force (kN, + push, - pull) against its push and pull capacity and against the
    buckling allowance at the rod's actual length (`buckling_allowance`)."""
    series = cylinder_series(plan)
    allowance = buckling_allowance(plan) if series else {}
    n = max(1, len(series))
    fig, axes = _figure(n, 1, 2.3 * n + 1.0, sharex=True)
    for k, (ax, (name, c)) in enumerate(zip(axes[:, 0], series.items())):
        force, push, pull = c.force * KN, c.push * KN, c.pull * KN
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.plot(plan.t, force, color="C0", lw=1.8, label="rod force", gid="force")
        ax.axhline(push, color="C3", ls="--", lw=1.2, label="push capacity (+)", gid="push")
        ax.axhline(-pull, color="C1", ls="--", lw=1.2, label="pull capacity (-)", gid="pull")
        if name in allowance:
            ax.plot(plan.t, allowance[name] * KN, color="C4", ls="-.", lw=1.4,
                    label="buckling limit at the rod's length (+)", gid="buckling")
        # a short rod's buckling allowance far exceeds the push capacity: the capacities and the force set
        # the scale, an allowance above them (not the binding limit) runs off the top
        ax.set_ylim(-1.15 * max(pull, float(np.max(-force))), 1.15 * max(push, float(np.max(force))))
        ax.set_ylabel(f"{name}\nforce (kN), + push")
        title = f"{name}: max {100 * c.utilisation_max:.0f} % of capacity" if c.utilisation_max is not None else name
        if c.buckling_utilisation_max is not None:
            title += f", {100 * c.buckling_utilisation_max:.0f} % of buckling limit"
        ax.set_title(title, loc="left", fontsize=9)
        _time_axis(ax)
        _segments(ax, plan, names=k == 0)
        _legend_outside(ax)
    fig.suptitle("rod forces: + push (extends the rod), - pull")
    return fig


def flows_figure(plan):
    """Each cylinder's flow and their sum (the pump's) against the pump capacity (l/min); the legend
    outside the axes, so it never covers a plateau where the pump limit binds."""
    fig, axes = _figure(1, 1, 4.8)
    ax = axes[0, 0]
    series = cylinder_series(plan)
    for i, (name, c) in enumerate(series.items()):
        if c.flow is not None:
            style = _line_style(i, plan.t.size, len(series))
            style["lw"] = 1.0
            ax.plot(plan.t, c.flow * LPM, label=name, **style)
    pump_flow, pump_capacity = pump_series(plan)
    if pump_flow is not None:
        ax.plot(plan.t, pump_flow * LPM, color="k", lw=2.2, label="pump flow (sum)", gid="pump-flow")
    if pump_capacity is not None:
        ax.axhline(pump_capacity * LPM, color="C3", ls="--", lw=1.2, label="pump capacity", gid="pump-capacity")
    ax.set_ylabel("oil flow into the cylinders (l/min)")
    ax.set_title("hydraulic flows", loc="left", fontsize=10)
    _time_axis(ax)
    _segments(ax, plan, names=True)
    _place_legends(fig, [ax])
    return _settle_legends(fig)


def base_heave_roll_pitch(base, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Height (m, the base origin's z in the earth frame O), roll and pitch (rad, Z-Y-X Euler angles of
    the base axes)."""
    from scipy.spatial.transform import Rotation

    s = base.sample(np.clip(times, base.t[0], base.t[-1])) if len(base.t) > 1 else base.sample(times)
    zyx = Rotation.from_matrix(s.rotation).as_euler("ZYX")
    return s.position[:, 2], zyx[:, 2], zyx[:, 1]


def base_motion_figure(plan):
    """The vessel's heave (G's vertical motion) and the crane base's vertical motion, each about its mean
    over the plan (m), and roll and pitch (deg)."""
    height, roll, pitch = base_heave_roll_pitch(plan.base, plan.t)
    heave_g = vessel_poses(plan, plan.t)[:, 2, 3]
    fig, axes = _figure(2, 1, 5.8, sharex=True)
    a1, a2 = axes[:, 0]
    a1.plot(plan.t, heave_g - heave_g.mean(), color="C0", lw=1.6, label="heave of G")
    a1.plot(plan.t, height - height.mean(), color="C2", ls="--", lw=1.4, label="crane base (pedestal)")
    a1.set_ylabel("vertical motion about\nthe mean (m)")
    a2.plot(plan.t, np.degrees(roll), color="C1", lw=1.4, label="roll")
    a2.plot(plan.t, np.degrees(pitch), color="C4", ls="--", lw=1.4, label="pitch")
    a2.set_ylabel("angle (deg)")
    sea = _sea_state(plan)
    title = "vessel and crane base motion" + (
        f": Hs {sea['hs_m']:g} m, Tp {sea['tp_s']:g} s, wave direction {sea['heading_deg']:g} deg, "
        f"seed {sea['seed']}" if sea else "")
    fig.suptitle(title)
    for k, ax in enumerate((a1, a2)):
        _time_axis(ax)
        _segments(ax, plan, names=k == 0)
    _place_legends(fig, [a1, a2])
    return _settle_legends(fig)


def plot_joints(plan, path) -> Path:
    """joints.png: `joints_figure`."""
    return _save(joints_figure(plan), Path(path))


def plot_cylinder_forces(plan, path) -> Path:
    """cylinder_forces.png: `cylinder_forces_figure`."""
    return _save(cylinder_forces_figure(plan), Path(path))


def plot_flows(plan, path) -> Path:
    """flows.png: `flows_figure`."""
    return _save(flows_figure(plan), Path(path))


def plot_base_motion(plan, path) -> Path:
    """base_motion.png: `base_motion_figure`."""
    return _save(base_motion_figure(plan), Path(path))


PLOT_FILES = {"joints": "joints.png", "forces": "cylinder_forces.png", "flows": "flows.png",
              "base": "base_motion.png"}


def write_plots(plan, out_dir) -> list[Path]:
    """The PNG plots of a plan in `out_dir`: joints.png, cylinder_forces.png, flows.png and (with base
    motion) base_motion.png. Returns the paths written."""
    plan = as_plan(plan)
    out = Path(out_dir)
    if not out.is_dir() or not os.access(out, os.W_OK):
        raise LiftplanError("the output folder does not exist or is not writable", file=str(out))
    written = [plot_joints(plan, out / PLOT_FILES["joints"])]
    if plan.raw.get("cylinders"):
        written.append(plot_cylinder_forces(plan, out / PLOT_FILES["forces"]))
        written.append(plot_flows(plan, out / PLOT_FILES["flows"]))
    if plan.base is not None:
        written.append(plot_base_motion(plan, out / PLOT_FILES["base"]))
    return written


def sea_figure(hs: float, tp: float, gamma: float = 3.3, heading_deg: float = 180.0, speed: float = 0.0,
               pedestal=(0.0, 0.0, 0.0), vessel=None):
    """The wave spectrum, the RAO amplitudes (translations in m/m and rotations in deg/m on separate axes)
    and the response spectra S_r = |H|^2 S_zeta (Journee & Massie eq. 6.80) of heave, roll, pitch and the
    pedestal's vertical motion, over the wave frequency."""
    from liftplan.models.seakeeping.report import resolve_vessel
    from liftplan.models.seakeeping.response import point_translation_rao
    from liftplan.models.seakeeping.spectra import jonswap

    spectrum = jonswap(hs, tp, gamma)
    v = resolve_vessel(vessel, speed, heading_deg, spectrum.omega[-1])
    omega = spectrum.omega
    H = v.rao.interpolate(omega, [heading_deg])[:, 0, :]
    zp = point_translation_rao(H, np.asarray(pedestal, dtype=float))[:, 2]
    S = spectrum.density
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 9), layout="constrained")
    ax = fig.subplot_mosaic([["wave", "wave"], ["rao_m", "rao_deg"], ["sr_m", "sr_deg"]], sharex=True)
    where = f"pedestal z at {list(map(float, pedestal))} m"
    ax["wave"].plot(omega, S, color="k")
    ax["wave"].set_ylabel("S_zeta (m^2 s/rad)")
    ax["wave"].set_title(f"wave spectrum: JONSWAP Hs {hs:g} m, Tp {tp:g} s, gamma {gamma:g}", fontsize=10)
    ax["rao_m"].plot(omega, np.abs(H[:, 2]), color="C0", label="heave")
    ax["rao_m"].plot(omega, np.abs(zp), color="C2", ls="--", label=where)
    ax["rao_m"].set_ylabel("|RAO| of translations (m/m)")
    ax["rao_deg"].plot(omega, np.degrees(np.abs(H[:, 3])), color="C1", label="roll")
    ax["rao_deg"].plot(omega, np.degrees(np.abs(H[:, 4])), color="C4", ls="--", label="pitch")
    ax["rao_deg"].set_ylabel("|RAO| of rotations (deg/m)")
    for key in ("rao_m", "rao_deg"):
        ax[key].set_title(f"RAOs: {v.name}, wave direction {heading_deg:g} deg", fontsize=10)
    ax["sr_m"].plot(omega, np.abs(H[:, 2]) ** 2 * S, color="C0", label="heave")
    ax["sr_m"].plot(omega, np.abs(zp) ** 2 * S, color="C2", ls="--", label=where)
    ax["sr_m"].set_ylabel("S_r of translations (m^2 s/rad)")
    ax["sr_deg"].plot(omega, np.degrees(np.abs(H[:, 3])) ** 2 * S, color="C1", label="roll")
    ax["sr_deg"].plot(omega, np.degrees(np.abs(H[:, 4])) ** 2 * S, color="C4", ls="--", label="pitch")
    ax["sr_deg"].set_ylabel("S_r of rotations (deg^2 s/rad)")
    ax["wave"].set_xlim(0.0, min(float(omega[-1]), 4.0 * 2.0 * math.pi / tp))   # the band that holds the energy
    fig.suptitle("response spectra S_r = |H|^2 S_zeta (Journee & Massie eq. 6.80)")
    for a in ax.values():
        _x_label(a, "wave frequency omega (rad/s)")
    _place_legends(fig, [a for key, a in ax.items() if key != "wave"])
    return _settle_legends(fig)


def write_sea_plot(path, hs: float, tp: float, gamma: float = 3.3, heading_deg: float = 180.0,
                   speed: float = 0.0, pedestal=(0.0, 0.0, 0.0), vessel=None) -> Path:
    """`liftplan sea --plot FILE`: `sea_figure` as a PNG."""
    path = Path(path)
    folder = path.resolve().parent
    if not folder.is_dir() or not os.access(folder, os.W_OK):
        raise LiftplanError("cannot write here: the folder does not exist or is not writable", file=str(path))
    return _save(sea_figure(hs, tp, gamma, heading_deg, speed, pedestal, vessel), path)
