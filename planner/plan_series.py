"""What the scene, the HTML and the plots read from a plan: plan.json's blocks validated, and what follows from them.

`as_plan` takes a `planner.planfile.Plan` or a plan.json path. The accessors read the plan's own blocks
(`cylinders`, `pump`, `segments`, `sea_state`), each malformed entry a LiftplanError naming its key, and
derive what both the meshcat scene (`planner.scene`) and the plots (`planner.plots`) draw: the vessel
body frame's poses from the crane base's motion (T_OG = T_OB Trans(-P), P = `sea_state.pedestal_m`),
the hull drawn, each cylinder's force and buckling utilisation along the plan.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from liftplan.models.errors import LiftplanError
from liftplan.models.files import number_array
from liftplan.models.cylinder import CylinderSizes, buckling_options
from liftplan.models.hydraulics import lengths_and_transmissions
from liftplan.models.limits import allowed_push_force
from liftplan.models.seakeeping.vessel import default_barge

from .planfile import Plan, read_plan
DEFAULT_PEDESTAL = (20.0, 0.0, 5.0)   # m from G, when a plan names no sea state (the default lift's x, z)


def as_plan(plan):
    """A `planner.planfile.Plan` from a Plan or the path of a plan.json (validated by `read_plan`)."""
    if isinstance(plan, Plan):
        return plan
    if isinstance(plan, (str, os.PathLike)):
        return read_plan(plan)
    raise LiftplanError(f"cannot show a {type(plan).__name__}", valid="a plan.json path or a planner.planfile.Plan")


def sea_state_of(plan) -> dict | None:
    """plan.json's `sea_state` block, None for a calm plan."""
    sea = plan.raw.get("sea_state")
    return sea if isinstance(sea, dict) else None


def pedestal_of(plan) -> np.ndarray:
    """The crane pedestal P relative to G (m, body axes): `sea_state.pedestal_m`, else DEFAULT_PEDESTAL."""
    sea = sea_state_of(plan)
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


def sea_envelope(plan) -> dict[str, np.ndarray] | None:
    """The half-widths (3,) of the sea's envelope the plan was planned against (`sea_state.envelope`, base
    axes: `specific_force_m_s2` of the specific force about its still value, `angular_acceleration_rad_s2`),
    or None when the plan states none (calm, the OCP)."""
    sea = sea_state_of(plan)
    env = sea.get("envelope") if sea else None
    if env is None:
        return None
    if not isinstance(env, dict):
        raise LiftplanError("must be an object or null", file=plan.path, key="sea_state.envelope")
    out = {}
    for name in ("specific_force_m_s2", "angular_acceleration_rad_s2"):
        key = f"sea_state.envelope.{name}"
        h = number_array(env.get(name), plan.path, key)
        if h.shape != (3,) or np.any(h < 0):
            raise LiftplanError(f"= {h.tolist()!r}", file=plan.path, key=key, valid="three numbers >= 0 (x, y, z)")
        out[name] = h
    return out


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
    """The hull drawn: the default barge with its deck at the pedestal's height (at least 1 m of freeboard)."""
    b = default_barge()
    deck = float(pedestal_of(plan)[2])
    keel = -(b.draft + b.zg)
    if deck <= keel + 0.5:
        deck = keel + b.draft + 1.0   # a pedestal below the waterline: draw a 1 m freeboard
    return Hull(b.length, b.beam, b.draft, b.zg, deck, b.name)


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


@dataclass(frozen=True)
class SwingSeries:
    """plan.json's `swing` block (a hanging load, `planner.planfile.swing_block`), validated, SI: the passive
    joints, at the plan's samples the pins' angles q (N, p), rates v (N, p) and the swing angle from the
    vertical (N,); after set-down t_after (M,) from the plan's end on with q_after, v_after (M, p) and
    angle_after (M,); the pins hanging still at the end pose (p,)."""

    passive_joints: tuple[str, ...]
    q: np.ndarray
    v: np.ndarray
    angle: np.ndarray
    t_after: np.ndarray
    q_after: np.ndarray
    v_after: np.ndarray
    angle_after: np.ndarray
    equilibrium_end: np.ndarray

    def at(self, plan, times) -> np.ndarray:
        """The pins' angles (F, p) at `times` (s of the plan; after its end, the residual swing), linear
        between the stored samples (the plan's, then the residual's), held beyond the last."""
        later = self.t_after > plan.t[-1]
        t = np.r_[plan.t, self.t_after[later]]
        q = np.vstack([self.q, self.q_after[later]])
        return np.stack([np.interp(times, t, q[:, j]) for j in range(q.shape[1])], axis=1)

    @property
    def end_time(self) -> float:
        """The last time of the residual swing (s of the plan)."""
        return float(self.t_after[-1])


def _rows(plan, value, key: str, shape: tuple) -> np.ndarray:
    x = number_array(value, plan.path, key)
    if x.shape != shape:
        raise LiftplanError(f"has shape {list(x.shape)}", file=plan.path, key=key,
                            valid=f"shape {list(shape)} (finite numbers)")
    return x


def swing_series(plan) -> SwingSeries | None:
    """plan.json's `swing` samples (`SwingSeries`), None for a plan without them (a rigid load, or a plan
    written before they were); a malformed block, or one for a crane without those passive joints, is a
    LiftplanError naming its key."""
    block = plan.raw.get("swing")
    if block is None:
        return None
    names = tuple(plan.crane.passive_joint_names)
    if not isinstance(block, dict):
        raise LiftplanError("must be an object or absent", file=plan.path, key="swing",
                            valid="the swing block of a hanging load (docs/formats.md)")
    if not names:
        raise LiftplanError(f"crane '{plan.crane.name}' has no hanging load to swing", file=plan.path, key="swing",
                            valid="no swing block for a rigid load ([tip] hanging = false)")
    if block.get("passive_joints") != list(names):
        raise LiftplanError(f"passive_joints = {block.get('passive_joints')!r}", file=plan.path,
                            key="swing.passive_joints", valid=f"the crane's passive joints {list(names)}")
    n, p = plan.t.size, len(names)
    q = _rows(plan, block.get("q_rad"), "swing.q_rad", (n, p))
    v = _rows(plan, block.get("v_rad_s"), "swing.v_rad_s", (n, p))
    angle = _rows(plan, block.get("angle_rad"), "swing.angle_rad", (n,))
    eq = _rows(plan, block.get("equilibrium_end_rad"), "swing.equilibrium_end_rad", (p,))
    after = block.get("after")
    if not isinstance(after, dict):
        raise LiftplanError("must be an object", file=plan.path, key="swing.after",
                            valid='{"t": [...], "q_rad": [...], "v_rad_s": [...], "angle_rad": [...]}')
    t = number_array(after.get("t"), plan.path, "swing.after.t")
    if t.ndim != 1 or t.size < 1 or np.any(np.diff(t) <= 0) or abs(float(t[0]) - float(plan.t[-1])) > 1e-9:
        raise LiftplanError(f"{t.size} times from {t.ravel()[:1].tolist()}", file=plan.path, key="swing.after.t",
                            valid=f"increasing times (s) from the plan's end t = {float(plan.t[-1]):g} s on")
    m = t.size
    return SwingSeries(names, q, v, angle, t, _rows(plan, after.get("q_rad"), "swing.after.q_rad", (m, p)),
                       _rows(plan, after.get("v_rad_s"), "swing.after.v_rad_s", (m, p)),
                       _rows(plan, after.get("angle_rad"), "swing.after.angle_rad", (m,)), eq)
