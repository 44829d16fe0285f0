"""Cylinder load check of any trajectory, the plan.json load blocks, `liftplan check` and `liftplan size`.

The physics is in `models.hydraulics` (kinematics, capacity, flow, buckling) and `models.dynamics`
(joint torques with the vessel moving the base); this module runs them along a trajectory, finds each
limit's worst instant and says whether it holds.

Dynamic factors (user options, offshore-lift practice): `daf`, a dynamic amplification factor on the
payload (DNV-ST-N001 / Noble Denton style: the payload is taken as daf x its mass, so its weight and
inertia grow by daf; choose the factor from the table the lift is designed to), and `load_factor`, a
factor on every actuator load (rod forces and the slew torque) before it is compared with its capacity.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from liftplan.models.basemotion import BaseMotion, BaseState
from liftplan.models.crane import Crane, is_prismatic, load_crane
from liftplan.models.dynamics import inverse_dynamics
from liftplan.models.errors import LiftplanError
from liftplan.models.files import json_text, number_array, read_json, read_toml
from liftplan.models.limits import SINGULAR_TRANSMISSION, Limits
from liftplan.models.hydraulics import (Buckling, CylinderLoads, CylinderSizes, SingularTransmission,
                                        SizeRequirement, allowed_push, buckling_options, loads_from_torques,
                                        select_size)

PLAN_FORMAT = "liftplan.plan/2"     # written; read: PLAN_FORMATS
PLAN_FORMATS = ("liftplan.plan/1", PLAN_FORMAT)
ACTIVE = 0.98          # a limit at or above this utilisation is "active" (binding) at a sample
TOLERANCE = 1e-9       # utilisation above 1 + TOLERANCE fails


# ----------------------------------------------------------------------------------------------
# Input checks
# ----------------------------------------------------------------------------------------------

def _validate_trajectory(crane: Crane, t, q, v, a, source: str | None = None):
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 1:
        raise LiftplanError(f"t has shape {t.shape}", file=source, key="t", valid="a list of N >= 1 times (s)")
    arrays = []
    for key, x in (("q", q), ("v", v), ("a", a)):
        x = np.asarray(x, dtype=float)
        if x.ndim == 1 and t.size == 1:
            x = x[None, :]
        if x.shape != (t.size, crane.nq):
            raise LiftplanError(f"{key} has shape {list(x.shape)}, expected [{t.size}, {crane.nq}] (one row per time, "
                                f"joints {', '.join(crane.joint_names)})", file=source, key=key)
        arrays.append(x)
    for key, x in (("t", t), ("q", arrays[0]), ("v", arrays[1]), ("a", arrays[2])):
        bad = ~np.isfinite(x)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise LiftplanError(f"contains NaN or infinite values (first in row {row})", file=source, key=key,
                                valid="finite numbers")
    dt = np.diff(t)
    if t.size > 1 and np.any(dt < 0):
        i = int(np.argmax(dt < 0))
        raise LiftplanError(f"times must not decrease; t[{i + 1}] = {t[i + 1]:g} s after t[{i}] = {t[i]:g} s",
                            file=source, key="t", valid="increasing times (one repeat where the acceleration jumps)")
    repeated = dt == 0
    if repeated.any():
        # a repeated time stores an acceleration jump: the position and speed are one there
        q, v = arrays[0], arrays[1]
        jumps = np.flatnonzero(repeated)
        moved = ~(np.isclose(q[jumps], q[jumps + 1], rtol=0, atol=1e-12).all(axis=1)
                  & np.isclose(v[jumps], v[jumps + 1], rtol=0, atol=1e-12).all(axis=1))
        if np.any(repeated[1:] & repeated[:-1]) or moved.any():
            i = int(jumps[np.argmax(moved)] if moved.any() else np.flatnonzero(repeated[1:] & repeated[:-1])[0])
            raise LiftplanError(f"t[{i + 1}] = t[{i}] = {t[i]:g} s with a different q or v (or a third time)",
                                file=source, key="t", valid="a time repeated once, at an acceleration jump, "
                                                            "with the same q and v")
    return t, arrays[0], arrays[1], arrays[2]


def _base_for(base, t: np.ndarray):
    """None / BaseState as they are; a BaseMotion sampled at the trajectory's times."""
    if base is None or isinstance(base, BaseState):
        return base
    if isinstance(base, BaseMotion):
        if len(base.t) == len(t) and np.array_equal(base.t, t):
            return base
        return base.sample(t)
    raise TypeError(f"base must be None, a BaseState or a BaseMotion, not {type(base).__name__}")


def _raise_singular(crane: Crane, loads: CylinderLoads, t: np.ndarray, Q: np.ndarray, source: str | None):
    i, k = (int(x) for x in np.argwhere(loads.singular)[0])
    cyl = crane.cylinders[k]
    raise SingularTransmission(cyl.name, cyl.joint, float(loads.transmission[i, k]), Q[i], i, float(t[i]),
                               crane.joint_names, file=source)


# ----------------------------------------------------------------------------------------------
# The check of a trajectory
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class LimitResult:
    """One limit over the trajectory: its largest utilisation, where (sample, time, configuration), what
    was asked of it there (`value`) against what it allows (`limit`), in `unit`."""

    name: str            # "<cylinder>.force", "<cylinder>.buckling", "<cylinder>.stroke", "<cylinder>.valve",
    #                      "pump.flow", "<joint>.torque", "<joint>.speed", "<joint>.position" (models.limits)
    utilisation_max: float
    index: int
    t: float
    q: tuple[float, ...]
    value: float
    limit: float
    unit: str

    @property
    def passed(self) -> bool:
        return self.utilisation_max <= 1.0 + TOLERANCE

    def to_dict(self) -> dict:
        return {"name": self.name, "utilisation_max": self.utilisation_max, "passed": self.passed,
                "t": self.t, "index": self.index, "q": list(self.q), "value": self.value, "limit": self.limit,
                "unit": self.unit}


@dataclass(frozen=True)
class CheckReport:
    """The load check of one trajectory: every limit's worst instant, pass/fail, and the loads themselves."""

    crane: Crane
    t: np.ndarray
    q: np.ndarray
    loads: CylinderLoads
    sizes: CylinderSizes
    limits: tuple[LimitResult, ...]
    pump_capacity: float
    options: dict = field(default_factory=dict)
    source: str | None = None

    @property
    def ok(self) -> bool:
        return all(r.passed for r in self.limits)

    @property
    def failed(self) -> list[LimitResult]:
        return [r for r in self.limits if not r.passed]

    @property
    def worst(self) -> LimitResult:
        """The most utilised limit; stroke ends and joint positions (the joint limits) only when one is exceeded."""
        ranked = [r for r in self.limits if not r.name.endswith((".stroke", ".position")) or not r.passed]
        return max(ranked or self.limits, key=lambda r: r.utilisation_max)

    def limit(self, name: str) -> LimitResult:
        for r in self.limits:
            if r.name == name:
                return r
        raise KeyError(name)

    def active_limits(self, threshold: float = ACTIVE) -> list[str | None]:
        """Per sample, the name of the binding limit (the most utilised one at or above threshold) or None;
        stroke ends are the joint position limits, a planner's own, and are not named here."""
        names, table = self._utilisation_table()
        k = np.argmax(table, axis=1)
        top = table[np.arange(table.shape[0]), k]
        return [names[j] if u >= threshold else None for j, u in zip(k, top)]

    def _utilisation_table(self) -> tuple[list[str], np.ndarray]:
        """Every limit of `models.limits` but the stroke ends and joint positions, per sample."""
        ld = self.loads
        keep = [k for k, n in enumerate(ld.limit_names) if not n.endswith((".stroke", ".position"))]
        return [ld.limit_names[k] for k in keep], ld.limit_utilisation[:, keep]

    def cylinder_summary(self) -> list[dict]:
        """Per cylinder: max push and pull force, capacities, utilisations, where, flow."""
        ld, out = self.loads, []
        for k, name in enumerate(ld.names):
            F = ld.force[:, k]
            out.append({"name": name, "force_push_max_N": float(max(F.max(), 0.0)),
                        "force_pull_max_N": float(max(-F.min(), 0.0)),
                        "capacity_push_N": float(self.sizes.push_capacity[k]),
                        "capacity_pull_N": float(self.sizes.pull_capacity[k]),
                        "pressure_max_Pa": float(ld.pressure[:, k].max()),
                        "flow_max_m3s": float(ld.flow[:, k].max()),
                        "speed_range_m_s": [float(ld.speed[:, k].min()), float(ld.speed[:, k].max())],
                        "length_range_m": [float(ld.length[:, k].min()), float(ld.length[:, k].max())],
                        "force": self.limit(f"{name}.force").to_dict(),
                        "buckling": self.limit(f"{name}.buckling").to_dict(),
                        "stroke": self.limit(f"{name}.stroke").to_dict()})
        return out

    def to_dict(self) -> dict:
        pump = self.limit("pump.flow")
        return {"format": "liftplan.check/1", "crane": self.crane.source, "source": self.source, "ok": self.ok,
                "options": self.options, "samples": int(self.t.size), "duration_s": float(self.t[-1] - self.t[0]),
                "worst": self.worst.to_dict(), "failed": [r.name for r in self.failed],
                "cylinders": self.cylinder_summary(),
                "pump": {"flow_max_m3s": pump.value, "capacity_m3s": self.pump_capacity,
                         "utilisation_max": pump.utilisation_max, "t": pump.t,
                         "power_max_W": float(self.loads.pump_power.max()),
                         "pressure_max_Pa": float(self.loads.pump_pressure.max())},
                "limits": [r.to_dict() for r in self.limits]}

    def format_table(self) -> str:
        return format_report(self)


def _torque_joints(crane: Crane) -> list[int]:
    """The joints driven by a drive with a torque limit (the slew), as `models.limits` finds them."""
    return list(crane.default_data().limits.drive_capacity)


def _limit(name, util, value_limit, unit, t, Q) -> LimitResult:
    """The worst sample of one utilisation column; value_limit(i) gives (asked, allowed) there."""
    i = int(np.argmax(util))
    value, limit = value_limit(i)
    return LimitResult(name, float(util[i]), i, float(t[i]), tuple(float(x) for x in Q[i]), float(value), float(limit),
                       unit)


def check_trajectory(crane: Crane, t, q, v, a, base=None, *, load_kg: float | None = None, daf: float = 1.0,
                     load_factor: float = 1.0, buckling: Buckling | dict | None = None, sizes: CylinderSizes | None = None,
                     pressure: float | None = None, pump_flow: float | None = None,
                     source: str | None = None) -> CheckReport:
    """Check every cylinder, the pump and the torque-limited joints (the slew drive) along a trajectory.

    t (N,), q, v, a (N, n); base None (fixed level base), a `BaseState` or a `BaseMotion` (sampled at t);
    load_kg: payload at C (None: the crane's own); buckling: see `models.hydraulics.buckling_options`; daf, load_factor: see the module docstring; sizes /
    pressure / pump_flow: other cylinders or system figures than the crane's. A configuration where a
    cylinder has no leverage raises `SingularTransmission` naming it.
    """
    t, Q, V, A = _validate_trajectory(crane, t, q, v, a, source)
    own_limits = sizes is None and buckling is None and pressure is None and pump_flow is None and load_factor == 1.0
    buckling = buckling_options(crane, buckling)
    for key, x in (("daf", daf), ("load_factor", load_factor)):
        if not (math.isfinite(x) and x >= 1.0):
            raise LiftplanError(f"{key} = {x}", key=key, valid=">= 1 (1 = no amplification)")
    if pump_flow is not None and not pump_flow > 0:
        raise LiftplanError(f"pump flow {pump_flow}", key="pump_flow_lpm", valid="> 0")
    mass = crane.load_mass if load_kg is None else load_kg
    loaded = crane.with_load(mass * daf) if (mass * daf != crane.load_mass) else crane
    if own_limits and crane.system is not None:    # the crane's own limits, built once into its work buffer
        lim = crane.default_data().limits
        sizes = lim.sizes
    else:
        sizes = sizes or CylinderSizes.from_crane(crane, pressure=pressure)
        lim = Limits.of(crane, sizes=sizes, buckling=buckling, pressure=pressure, pump_flow=pump_flow,
                        load_factor=load_factor)
    tau = np.atleast_2d(inverse_dynamics(loaded, Q, V, A, _base_for(base, t)))
    ld = loads_from_torques(crane, Q, V, tau, limits=lim)
    if ld.singular.any():
        _raise_singular(crane, ld, t, Q, source)
    pump_cap = lim.pump_flow
    col = {n: k for k, n in enumerate(ld.limit_names)}
    U = ld.limit_utilisation
    limits = []
    for k, name in enumerate(ld.names):
        F, L, pos = ld.force[:, k], ld.length[:, k], ld.stroke_position[:, k]
        bk = buckling[name]
        limits.append(_limit(f"{name}.force", U[:, col[f"{name}.force"]],
                             lambda i: (F[i], ld.capacity[i, k] if F[i] >= 0 else -ld.capacity[i, k]), "N", t, Q))
        limits.append(_limit(f"{name}.buckling", U[:, col[f"{name}.buckling"]],
                             lambda i: (max(F[i], 0.0), allowed_push(sizes.rod[k], L[i], bk)), "N", t, Q))
        limits.append(_limit(f"{name}.stroke", U[:, col[f"{name}.stroke"]],
                             lambda i: (L[i], sizes.retracted[k] + (sizes.stroke[k] if pos[i] >= 0.5 else 0.0)), "m",
                             t, Q))
        if f"{name}.valve" in col:
            limits.append(_limit(f"{name}.valve", U[:, col[f"{name}.valve"]],
                                 lambda i: (ld.flow[i, k], sizes.valve_flow[k]), "m3/s", t, Q))
    limits.append(_limit("pump.flow", U[:, col["pump.flow"]], lambda i: (ld.pump_flow[i], pump_cap), "m3/s", t, Q))
    for j, capacity in lim.drive_capacity.items():
        joint = crane.joint_names[j]
        limits.append(_limit(f"{joint}.torque", U[:, col[f"{joint}.torque"]],
                             lambda i: (load_factor * ld.tau[i, j], capacity), "N m", t, Q))
    for j, joint in enumerate(crane.joint_names):
        vmax, lo, hi = lim.speed_limit[j], crane.lower[j], crane.upper[j]
        limits.append(_limit(f"{joint}.speed", U[:, col[f"{joint}.speed"]],
                             lambda i: (V[i, j], math.copysign(vmax, V[i, j])), "rad/s or m/s", t, Q))
        limits.append(_limit(f"{joint}.position", U[:, col[f"{joint}.position"]],
                             lambda i: (Q[i, j], hi if Q[i, j] >= (lo + hi) / 2 else lo), "rad or m", t, Q))
    options = {"load_kg": float(mass), "daf": daf, "load_factor": load_factor, "pressure_Pa": sizes.pressure,
               "buckling_end_factor": {n: b.end_factor for n, b in buckling.items()},
               "buckling_safety_factor": {n: b.safety_factor for n, b in buckling.items()},
               "base": "fixed" if base is None else "moving"}
    return CheckReport(crane, t, Q, ld, sizes, tuple(limits), float(pump_cap), options, source)


def plan_load_blocks(crane: Crane, t, q, v, a, base=None, **options) -> dict:
    """The `cylinders`, `pump` and `limits_active` blocks of plan.json (docs/formats.md) for a trajectory;
    options as `check_trajectory`. Per cylinder: force_N [N], capacity_push_N, capacity_pull_N, flow_m3s [N],
    utilisation_max (force, in its direction) and buckling_utilisation_max; pump: flow_m3s [N], capacity_m3s."""
    report = check_trajectory(crane, t, q, v, a, base, **options)
    return plan_blocks_from_report(report)


def plan_blocks_from_report(report: CheckReport) -> dict:
    ld, sizes = report.loads, report.sizes
    cylinders = {}
    for k, name in enumerate(ld.names):
        cylinders[name] = {"force_N": ld.force[:, k].tolist(), "capacity_push_N": float(sizes.push_capacity[k]),
                           "capacity_pull_N": float(sizes.pull_capacity[k]), "flow_m3s": ld.flow[:, k].tolist(),
                           "utilisation_max": float(ld.utilisation[:, k].max()),
                           "buckling_utilisation_max": float(ld.buckling_utilisation[:, k].max())}
    return {"cylinders": cylinders,
            "pump": {"flow_m3s": ld.pump_flow.tolist(), "capacity_m3s": report.pump_capacity},
            "limits_active": report.active_limits()}


# ----------------------------------------------------------------------------------------------
# plan.json
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Plan:
    """A validated plan.json: the crane it names, the trajectory, the payload, the base motion."""

    path: str
    crane: Crane
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    load_kg: float | None
    base: BaseMotion | None
    raw: dict
    notes: tuple[str, ...] = ()     # what the reader noticed (a crane file changed since planning, ...)

    @property
    def interpolation(self) -> str | None:
        """How the samples are to be interpolated (`planner.planfile.INTERPOLATION`); None: not stated."""
        value = self.raw.get("interpolation")
        return value if isinstance(value, str) else None


MAX_PLAN_SAMPLES = 1_000_000     # samples of a plan.json (a lift of hours at 100 Hz)


def read_plan(path, crane: Crane | None = None) -> Plan:
    """Read and validate a plan.json: format, joint names against the crane it names (or `crane`), shapes,
    NaN, strictly increasing times, payload, base motion. Every problem is a LiftplanError."""
    path = Path(path)
    src = str(path)
    raw = read_json(path, "plan")
    if not isinstance(raw, dict):
        raise LiftplanError("the plan must be a JSON object", file=src, valid=f'{{"format": "{PLAN_FORMAT}", ...}}')
    if raw.get("format") not in PLAN_FORMATS:
        raise LiftplanError(f"format {raw.get('format')!r}", file=src, key="format",
                            valid=" or ".join(f'"{f}"' for f in PLAN_FORMATS))
    for key in ("joint_names", "t", "q", "v", "a"):
        if key not in raw:
            raise LiftplanError("missing key", file=src, key=key, valid="joint_names, t, q, v, a (docs/formats.md)")
    notes: list[str] = []
    if crane is None:
        from .planfile import crane_of_plan

        crane, notes = crane_of_plan(raw, path)
    names = raw["joint_names"]
    if not isinstance(names, list) or list(names) != list(crane.joint_names):
        theirs = names if isinstance(names, list) else [names]
        missing = [n for n in crane.joint_names if n not in theirs]
        extra = [n for n in theirs if n not in crane.joint_names]
        detail = (f"; not in the crane: {', '.join(map(str, extra))}" if extra else "") + \
                 (f"; missing: {', '.join(missing)}" if missing else "") + ("" if extra or missing else "; order differs")
        raise LiftplanError(f"joint names {theirs} are not those of crane '{crane.name}'{detail} (a trajectory from "
                            f"another crane?)", file=src, key="joint_names", valid=", ".join(crane.joint_names))
    arrays = [number_array(raw[k], src, k) for k in ("t", "q", "v", "a")]
    if arrays[0].size > MAX_PLAN_SAMPLES:
        raise LiftplanError(f"{arrays[0].size} samples", file=src, key="t", valid=f"at most {MAX_PLAN_SAMPLES}")
    t, q, v, a = _validate_trajectory(crane, *arrays, source=src)
    load = raw.get("load_kg")
    if load is not None and (isinstance(load, bool) or not isinstance(load, (int, float)) or not math.isfinite(load)
                             or load < 0):
        raise LiftplanError(f"load_kg = {load!r}", file=src, key="load_kg", valid="a finite mass >= 0 (kg) or null")
    base = None
    if raw.get("base_motion") is not None:
        if not isinstance(raw["base_motion"], dict):
            raise LiftplanError("must be an object or null", file=src, key="base_motion")
        base = BaseMotion.from_dict(raw["base_motion"], source=f"{src}: base_motion")
    return Plan(src, crane, t, q, v, a, None if load is None else float(load), base, raw, tuple(notes))


def _with_midpoints(t, q, v, a, base):
    """A trajectory whose interpolation is not stated, with a sample added halfway between each pair:
    q and v by cubic Hermite interpolation, a linear (what a check can do without knowing the motion)."""
    h = np.diff(t)[:, None]
    q_mid = 0.5 * (q[:-1] + q[1:]) + h / 8 * (v[:-1] - v[1:])
    v_mid = 1.5 * (q[1:] - q[:-1]) / np.where(h > 0, h, 1.0) - 0.25 * (v[:-1] + v[1:])
    v_mid = np.where(h > 0, v_mid, v[:-1])
    mid = 0.5 * (t[:-1] + t[1:])
    order = np.argsort(np.r_[t, mid], kind="stable")
    stack = lambda x, xm: np.r_[x, xm][order]
    tt = np.r_[t, mid][order]
    base = base.sample(tt) if isinstance(base, BaseMotion) else base
    return tt, stack(q, q_mid), stack(v, v_mid), stack(a, 0.5 * (a[:-1] + a[1:])), base


def check_plan(path, *, crane: Crane | None = None, **options) -> CheckReport:
    """`liftplan check PLAN.json`: read and validate the plan, check it (options as `check_trajectory`).

    A plan that states its interpolation (format 2: both sides of every acceleration jump stored) is
    checked at its samples; one that does not (format 1, other tools) also halfway between them."""
    plan = read_plan(path, crane) if not isinstance(path, Plan) else path
    options.setdefault("load_kg", plan.load_kg)
    t, q, v, a, base = plan.t, plan.q, plan.v, plan.a, plan.base
    if plan.interpolation is None and t.size > 1:
        t, q, v, a, base = _with_midpoints(t, q, v, a, base)
    return check_trajectory(plan.crane, t, q, v, a, base, source=plan.path, **options)


# ----------------------------------------------------------------------------------------------
# Report text
# ----------------------------------------------------------------------------------------------

def _config_text(crane: Crane, q) -> str:
    parts = []
    for j, x in enumerate(q):
        prismatic = is_prismatic(crane, j)
        parts.append(f"{crane.joint_names[j]} {x * 1e3:.0f} mm" if prismatic else
                     f"{crane.joint_names[j]} {math.degrees(x):.1f} deg")
    return ", ".join(parts)


def format_report(r: CheckReport) -> str:
    o = r.options
    lines = [f"load check of {r.source or 'a trajectory'}: crane {r.crane.name}, {r.t.size} samples over "
             f"{r.t[-1] - r.t[0]:.2f} s, load {o['load_kg']:.0f} kg, DAF {o['daf']:g}, load factor {o['load_factor']:g}, "
             f"{r.sizes.pressure / 1e5:.0f} bar" + (", moving base" if o.get("base") == "moving" else ", fixed base"),
             f"  {'cylinder':<18} {'push max':>9} {'of':>9} {'pull max':>9} {'of':>9} {'util':>6} {'at t':>8} "
             f"{'buckling':>9} {'flow max':>10}  where (max utilisation)"]
    for c in r.cylinder_summary():
        f = c["force"]
        lines.append(f"  {c['name']:<18} {c['force_push_max_N'] / 1e3:7.1f}kN {c['capacity_push_N'] / 1e3:7.1f}kN "
                     f"{c['force_pull_max_N'] / 1e3:7.1f}kN {c['capacity_pull_N'] / 1e3:7.1f}kN "
                     f"{100 * f['utilisation_max']:5.0f}% {f['t']:7.2f}s {100 * c['buckling']['utilisation_max']:8.0f}% "
                     f"{c['flow_max_m3s'] * 6e4:6.1f} l/min  {_config_text(r.crane, f['q'])}")
    pump = r.limit("pump.flow")
    lines.append(f"  pump: max {pump.value * 6e4:.1f} of {r.pump_capacity * 6e4:.1f} l/min ({100 * pump.utilisation_max:.0f} %) "
                 f"at t = {pump.t:.2f} s; max power {r.loads.pump_power.max() / 1e3:.1f} kW")
    for j in _torque_joints(r.crane):
        lim = r.limit(f"{r.crane.joint_names[j]}.torque")
        lines.append(f"  {r.crane.joint_names[j]} drive: max {abs(lim.value) / 1e3:.1f} of {lim.limit / 1e3:.1f} kN m "
                     f"({100 * lim.utilisation_max:.0f} %) at t = {lim.t:.2f} s")
    if r.ok:
        w = r.worst
        lines.append(f"PASS: every limit holds; the most utilised is {w.name} at {100 * w.utilisation_max:.0f} % "
                     f"(t = {w.t:.2f} s)")
    else:
        for f in r.failed:
            lines.append(f"FAIL: {f.name} at {100 * f.utilisation_max:.0f} % (exceeded by "
                         f"{100 * (f.utilisation_max - 1):.0f} %) at t = {f.t:.2f} s, {_config_text(r.crane, f.q)}")
    return "\n".join(lines)


# ----------------------------------------------------------------------------------------------
# Lift motions for checks and sizing
# ----------------------------------------------------------------------------------------------

def pose_to_pose(q0, q1, duration: float, samples: int = 201):
    """A rest-to-rest motion of all joints together (quintic, minimum jerk): q = q0 + (q1 - q0) p(s),
    p = 10 s^3 - 15 s^4 + 6 s^5, s = t / duration. Returns t, q, v, a."""
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    if not (math.isfinite(duration) and duration > 0):
        raise LiftplanError(f"lift time {duration}", key="lift_time_s", valid="> 0 s")
    t = np.linspace(0.0, duration, samples)
    s = (t / duration)[:, None]
    p = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
    dp = (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / duration
    ddp = (60 * s - 180 * s ** 2 + 120 * s ** 3) / duration ** 2
    d = q1 - q0
    return t, q0 + d * p, d * dp, d * ddp


# ----------------------------------------------------------------------------------------------
# CLI
# ----------------------------------------------------------------------------------------------

# stated ranges of the check's options: beyond them a value is a typo (a factor of 1e300 overflows the physics)
CHECK_OPTION_RANGES = {"daf": (1.0, 10.0), "load_factor": (1.0, 10.0), "end_factor": (0.1, 10.0),
                       "safety_factor": (1.0, 100.0)}


def run_check(args) -> int:
    """`liftplan check PLAN.json [--crane FILE] [--json] [--daf X] [--load-factor X] [--end-factor X]
    [--safety-factor X] [--monte-carlo N [--seed S]]`: 0 when every limit holds (with --monte-carlo: when the
    exceeded fraction is within the plan's stated probability, `planner.montecarlo`), 1 when not
    (LiftplanError -> 2 in the CLI)."""
    for option, value, (lo, hi) in (("--daf", args.daf, CHECK_OPTION_RANGES["daf"]),
                                    ("--load-factor", args.load_factor, CHECK_OPTION_RANGES["load_factor"]),
                                    ("--end-factor", args.end_factor, CHECK_OPTION_RANGES["end_factor"]),
                                    ("--safety-factor", args.safety_factor, CHECK_OPTION_RANGES["safety_factor"])):
        if value is not None and not (math.isfinite(value) and lo <= value <= hi):
            raise LiftplanError(f"{option} {value:g}", key=option, valid=f"{lo:g} .. {hi:g}")
    import sys

    plan = read_plan(args.plan, load_crane(args.crane) if getattr(args, "crane", None) else None)
    for note in plan.notes:
        print(f"liftplan: note: {note}", file=sys.stderr)
    buckling = None
    if args.end_factor is not None or args.safety_factor is not None:
        own = buckling_options(plan.crane)
        buckling = {n: Buckling(end_factor=args.end_factor if args.end_factor is not None else b.end_factor,
                                safety_factor=args.safety_factor if args.safety_factor is not None else b.safety_factor)
                    for n, b in own.items()}
    if getattr(args, "monte_carlo", None) is not None:
        from .montecarlo import run_monte_carlo

        return run_monte_carlo(args, plan, daf=args.daf, load_factor=args.load_factor, buckling=buckling)
    report = check_plan(plan, daf=args.daf, load_factor=args.load_factor, buckling=buckling)
    if args.json:
        print(json_text(report.to_dict()))
    else:
        print(report.format_table())
    return 0 if report.ok else 1


# ----------------------------------------------------------------------------------------------
# Sizing (`liftplan size`)
# ----------------------------------------------------------------------------------------------

_CASE_KEYS = {"name", "load_kg", "lift_time_s", "pickup", "transport", "plan"}
MAX_SIZING_SAMPLES = 10_000          # samples per lift case
MAX_SIZING_TABLES = 1000             # [[cases]] and [[sea_states]] each
LIFT_TIME_RANGE_S = (0.1, 3600.0)    # a lift case's duration
MAX_SIZING_EVALUATIONS = 2_000_000   # cases x sea states x samples: about a minute of inverse dynamics
_SEA_KEYS = {"name", "hs_m", "tp_s", "gamma", "heading_deg", "speed_m_s", "seed", "pedestal_m"}
_TOP_KEYS = {"pressure_bar", "daf", "load_factor", "samples", "dead_length_mm", "dead_length_per_bore",
             "buckling_safety_factor", "buckling_end_factor", "cases", "sea_states"}


def _pose(crane: Crane, table, file: str, key: str) -> np.ndarray:
    from liftplan.models.params import UNITS, split_unit

    if not isinstance(table, dict):
        raise LiftplanError("must be a table of joint values", file=file, key=key,
                            valid="{ slew_deg = 0, alpha_deg = 10, ..., tele_inner_mm = 0 }")
    q = np.full(crane.nq, np.nan)
    for k, value in table.items():
        stem, unit = split_unit(k)
        if stem not in crane.joint_names or unit not in ("deg", "mm", "m", None) or unit is None:
            raise LiftplanError(f"unknown joint key '{k}'", file=file, key=f"{key}.{k}",
                                valid=", ".join(f"{n}_deg or {n}_mm" for n in crane.joint_names))
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or abs(value) > 1e6:
            raise LiftplanError(f"must be a finite number, got {value!r}", file=file, key=f"{key}.{k}",
                                valid="|value| <= 1e6 in the key's unit")
        q[crane.joint_names.index(stem)] = value * UNITS[unit]
    missing = [n for n, x in zip(crane.joint_names, q) if np.isnan(x)]
    if missing:
        raise LiftplanError(f"missing joints {', '.join(missing)}", file=file, key=key,
                            valid="every joint: " + ", ".join(crane.joint_names))
    return q


@dataclass(frozen=True)
class SizingCase:
    name: str
    load_kg: float
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


@dataclass(frozen=True)
class SeaState:
    name: str
    hs: float | None = None
    tp: float | None = None
    gamma: float = 3.3
    heading_deg: float = 180.0
    speed: float = 0.0
    seed: int = 0
    pedestal: tuple = (0.0, 0.0, 0.0)

    def base_motion(self, t: np.ndarray):
        """None for calm water, else the window at t of this sea's one seeded record (the same record, and the
        same window for the same times, as a lift planned in this sea from its start)."""
        if self.hs is None:
            return None
        from liftplan.models.seakeeping.record import sea_record

        return sea_record(self.hs, self.tp, self.gamma, self.heading_deg, self.speed, self.pedestal,
                          self.seed).window(0.0, t)


@dataclass(frozen=True)
class SizingInput:
    path: str
    pressure: float
    daf: float
    load_factor: float
    dead_length: float
    dead_length_per_bore: float
    safety_factor: float
    end_factor: float | None
    cases: tuple[SizingCase, ...]
    sea_states: tuple[SeaState, ...]


def read_cases(path, crane: Crane) -> SizingInput:
    """Read a sizing cases file (see examples/size_cases.toml): lift cases (pick-up and transport poses with a
    load and a lift time, or a plan.json), sea states, pressure and factors."""
    path = Path(path)
    src = str(path)
    raw = read_toml(path, "cases file")
    for k in raw:
        if k not in _TOP_KEYS:
            raise LiftplanError("unknown key", file=src, key=k, valid=", ".join(sorted(_TOP_KEYS)))

    def number(table, key, default, where, check=lambda x: x > 0, valid="> 0", hi=1e9):
        x = table.get(key, default)
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or not check(x) \
                or not abs(x) <= hi:
            raise LiftplanError(f"{key} = {x!r}", file=src, key=f"{where}{key}",
                                valid=valid + (f", <= {hi:g}" if hi < 1e9 else ""))
        return float(x)

    def tables(key):
        value = raw.get(key)
        if value is None:
            return None
        if not isinstance(value, list) or not all(isinstance(x, dict) for x in value):
            raise LiftplanError("must be a list of tables", file=src, key=key, valid=f"[[{key}]] tables")
        if len(value) > MAX_SIZING_TABLES:
            raise LiftplanError(f"{len(value)} tables", file=src, key=key, valid=f"at most {MAX_SIZING_TABLES}")
        return value

    def name_of(table, default, where):
        name = table.get("name", default)
        if not isinstance(name, str) or not name:
            raise LiftplanError(f"must be a non-empty string, got {name!r}", file=src, key=where + "name")
        return name

    pressure = number(raw, "pressure_bar", crane.system.pressure / 1e5 if crane.system else 0.0, "", hi=2000) * 1e5
    daf = number(raw, "daf", 1.0, "", lambda x: x >= 1, ">= 1", hi=10)
    lf = number(raw, "load_factor", 1.0, "", lambda x: x >= 1, ">= 1", hi=10)
    samples = int(number(raw, "samples", 101, "", lambda x: x >= 3 and x == int(x), "an integer >= 3",
                         hi=MAX_SIZING_SAMPLES))
    dead = number(raw, "dead_length_mm", 150.0, "", lambda x: x >= 0, ">= 0", hi=1e5) * 1e-3
    dead_b = number(raw, "dead_length_per_bore", 1.5, "", lambda x: x >= 0, ">= 0", hi=100)
    sf = number(raw, "buckling_safety_factor", 3.5, "", lambda x: x >= 1, ">= 1", hi=100)
    ef = number(raw, "buckling_end_factor", 1.0, "", hi=10) if "buckling_end_factor" in raw else None
    cases = []
    case_tables = tables("cases")
    if not case_tables:
        raise LiftplanError("no lift cases", file=src, key="cases", valid="one or more [[cases]] tables")
    for i, c in enumerate(case_tables):
        where = f"cases[{i}]."
        for k in c:
            if k not in _CASE_KEYS:
                raise LiftplanError("unknown key", file=src, key=where + k, valid=", ".join(sorted(_CASE_KEYS)))
        name = name_of(c, f"case {i + 1}", where)
        if "plan" in c:
            if not isinstance(c["plan"], str) or not c["plan"] or "\x00" in c["plan"]:
                raise LiftplanError(f"must be a file name, got {c['plan']!r}", file=src, key=where + "plan",
                                    valid="a plan.json relative to the cases file")
            plan = read_plan(path.parent / c["plan"], crane)
            load = number(c, "load_kg", plan.load_kg if plan.load_kg is not None else crane.load_mass, where,
                          lambda x: x >= 0, ">= 0", hi=1e6)
            cases.append(SizingCase(name, load, plan.t, plan.q, plan.v, plan.a))
            continue
        for k in ("pickup", "transport", "lift_time_s", "load_kg"):
            if k not in c:
                raise LiftplanError("missing key", file=src, key=where + k,
                                    valid="pickup, transport, lift_time_s, load_kg (or plan)")
        q0, q1 = _pose(crane, c["pickup"], src, where + "pickup"), _pose(crane, c["transport"], src, where + "transport")
        load = number(c, "load_kg", None, where, lambda x: x >= 0, ">= 0", hi=1e6)
        lo, hi = LIFT_TIME_RANGE_S
        lift_time = number(c, "lift_time_s", None, where, lambda x: x >= lo, f">= {lo:g} s", hi=hi)
        t, q, v, a = pose_to_pose(q0, q1, lift_time, samples)
        cases.append(SizingCase(name, load, t, q, v, a))
    seas = []
    for i, s in enumerate(tables("sea_states") or [{"name": "calm"}]):
        where = f"sea_states[{i}]."
        for k in s:
            if k not in _SEA_KEYS:
                raise LiftplanError("unknown key", file=src, key=where + k, valid=", ".join(sorted(_SEA_KEYS)))
        if "hs_m" in s:
            from .lift import SEA_RANGES

            def sea_number(key, default, unit=""):
                lo, hi = SEA_RANGES[key]
                return number(s, key, default, where, lambda x: x >= lo, f">= {lo:g}{unit}", hi=hi)

            pedestal = s.get("pedestal_m", [0.0, 0.0, 0.0])
            if not isinstance(pedestal, list) or len(pedestal) != 3:
                raise LiftplanError("must be a list of three numbers", file=src, key=where + "pedestal_m",
                                    valid="[x, y, z] (m from G)")
            pedestal = tuple(number({"pedestal_m": x}, "pedestal_m", None, where, lambda x: True, "a number",
                                    hi=1000.0) for x in pedestal)
            hs = number(s, "hs_m", None, where, hi=SEA_RANGES["hs_m"][1])
            seas.append(SeaState(name_of(s, f"Hs {hs:g} m", where), hs, sea_number("tp_s", None, " s"),
                                 number(s, "gamma", 3.3, where, lambda x: x >= 1, ">= 1", hi=SEA_RANGES["gamma"][1]),
                                 number(s, "heading_deg", 180.0, where, lambda x: True, "a number", hi=360),
                                 number(s, "speed_m_s", 0.0, where, lambda x: x >= 0, ">= 0", hi=30),
                                 int(number(s, "seed", 0, where, lambda x: x >= 0 and x == int(x), "an integer >= 0",
                                            hi=2 ** 53)),
                                 pedestal))
        else:
            seas.append(SeaState(name_of(s, "calm", where)))
    evaluations = sum(c.t.size for c in cases) * len(seas)
    if evaluations > MAX_SIZING_EVALUATIONS:
        raise LiftplanError(f"{len(cases)} lift cases x {len(seas)} sea states x their samples = {evaluations} "
                            f"dynamics evaluations", file=src, key="samples",
                            valid=f"at most {MAX_SIZING_EVALUATIONS} (fewer samples, cases or sea states)")
    return SizingInput(src, pressure, daf, lf, dead, dead_b, sf, ef, tuple(cases), tuple(seas))


@dataclass(frozen=True)
class SizingReport:
    crane: Crane
    inputs: SizingInput
    choices: tuple                     # models.hydraulics.SizeChoice per cylinder
    requirements: tuple                # models.hydraulics.SizeRequirement per cylinder
    pump_flow_needed: float            # m^3/s, the largest over cases and sea states with the chosen sizes
    pump_flow_by_case: dict            # "case / sea state" -> m^3/s
    slew: SlewChoice | None = None     # the slew drive (None: the crane has none)

    @property
    def ok(self) -> bool:
        return all(c.chosen is not None for c in self.choices) and (self.slew is None or self.slew.passed)

    def toml_snippet(self) -> str:
        lines = ["# chosen by `liftplan size` (ISO 3320 bores and rods)"]
        for c in self.choices:
            if c.chosen is None:
                lines.append(f"# [cylinders.{c.name}]: no standard size passes")
                continue
            lines += [f"[cylinders.{c.name}]", f"bore_mm = {c.chosen.bore * 1e3:.1f}", f"rod_mm = {c.chosen.rod * 1e3:.1f}"]
        if self.slew is not None:
            if self.slew.chosen is None:
                lines.append(f"# [rotary_support]: {self.slew.text()}")
            elif self.slew.chosen.bore is not None:
                lines += ["[rotary_support]", f"slew_bore_mm = {self.slew.chosen.bore * 1e3:.1f}   "
                          f"# {self.slew.chosen.torque_capacity / 1e3:.1f} kN m"]
        lines += ["[system]", f"pressure_bar = {self.inputs.pressure / 1e5:.1f}",
                  f"pump_flow_lpm = {math.ceil(self.pump_flow_needed * 6e4):.1f}   # the lift times need this"]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        def size(s):
            return None if s is None else {"bore_m": s.bore, "rod_m": s.rod, "push": s.push, "pull": s.pull,
                                           "buckling": s.buckling, "stroke": s.stroke, "margin": s.margin,
                                           "passed": s.passed, "reasons": list(s.reasons)}
        slew = None if self.slew is None else {
            "needed_Nm": self.slew.needed, "passed": self.slew.passed, "reasons": list(self.slew.reasons),
            "chosen_bore_m": None if self.slew.chosen is None else self.slew.chosen.bore,
            "chosen_torque_Nm": None if self.slew.chosen is None else self.slew.chosen.torque_capacity,
            "current_torque_Nm": self.slew.current.torque_capacity}
        return {"ok": self.ok, "pressure_Pa": self.inputs.pressure, "pump_flow_needed_m3s": self.pump_flow_needed,
                "slew": slew,
                "pump_flow_by_case_m3s": self.pump_flow_by_case,
                "cylinders": {c.name: {"chosen": size(c.chosen), "next_smaller": size(c.next_smaller)}
                              for c in self.choices}}

    def format_table(self) -> str:
        lines = [f"sizing for {len(self.inputs.cases)} lift case(s) x {len(self.inputs.sea_states)} sea state(s) at "
                 f"{self.inputs.pressure / 1e5:.0f} bar, DAF {self.inputs.daf:g}, load factor {self.inputs.load_factor:g}",
                 f"  {'cylinder':<18} {'now':>8} {'chosen':>8} {'push':>6} {'pull':>6} {'buckl.':>6} {'stroke':>6} "
                 f"{'margin':>7}  next smaller fails because"]
        for c, cyl in zip(self.choices, self.crane.cylinders):
            now = f"{cyl.bore * 1e3:.0f}/{cyl.rod * 1e3:.0f}"
            nxt = ("none smaller in the series" if c.next_smaller is None else
                   f"{c.next_smaller.bore * 1e3:.0f}/{c.next_smaller.rod * 1e3:.0f}: " + "; ".join(c.next_smaller.reasons))
            if c.chosen is None:
                lines.append(f"  {c.name:<18} {now:>8} {'none':>8}  no standard size passes; largest tried {nxt}")
                continue
            s = c.chosen
            lines.append(f"  {c.name:<18} {now:>8} {s.bore * 1e3:.0f}/{s.rod * 1e3:.0f}".ljust(39) +
                         f"{100 * s.push:5.0f}% {100 * s.pull:5.0f}% {100 * s.buckling:5.0f}% {100 * s.stroke:5.0f}% "
                         f"{100 * s.margin:6.0f}%  {nxt}")
        if self.slew is not None:
            lines.append(f"  {self.slew.text()}")
        have = self.crane.system.pump_flow if self.crane.system else float("nan")
        lines.append(f"  pump flow needed for the lift times: {self.pump_flow_needed * 6e4:.1f} l/min "
                     f"(the crane has {have * 6e4:.1f} l/min)")
        for k, x in self.pump_flow_by_case.items():
            lines.append(f"    {k}: {x * 6e4:.1f} l/min")
        return "\n".join(lines)


@dataclass(frozen=True)
class SlewChoice:
    """The slew drive against the largest torque the cases ask of it (N m, the sea's envelope included):
    for rack-and-pinion cylinders the smallest ISO 3320 bore that gives it (`chosen`), else whether the
    drive described (a motor, a torque rating) suffices."""

    needed: float
    current: object            # models.crane.SlewDrive
    chosen: object | None      # SlewDrive that passes (None: none)
    reasons: tuple = ()

    @property
    def passed(self) -> bool:
        return self.chosen is not None

    def text(self) -> str:
        need = f"needs {self.needed / 1e3:.1f} kN m"
        if self.chosen is None:
            return f"slew drive: {need}; " + "; ".join(self.reasons)
        return (f"slew drive: {need}; {self.chosen.describe()} gives {self.chosen.torque_capacity / 1e3:.1f} kN m "
                f"(now {self.current.describe()}, {self.current.torque_capacity / 1e3:.1f} kN m)")


def select_slew(slew, needed: float, pressure: float) -> SlewChoice:
    """The slew drive for a torque `needed` at `pressure` (`SlewChoice`)."""
    from liftplan.models.hydraulics import ISO_3320_BORES_MM

    current = slew.at_pressure(pressure)
    if current.bore is not None:
        for bore_mm in ISO_3320_BORES_MM:
            drive = current.with_bore(bore_mm * 1e-3)
            if drive.torque_capacity >= needed:
                return SlewChoice(needed, current, drive)
        return SlewChoice(needed, current, None, (f"no ISO 3320 bore up to {ISO_3320_BORES_MM[-1]} mm on a pinion of "
                                                  f"{current.pinion_radius * 1e3:.0f} mm gives it",))
    if current.torque_capacity >= needed:
        return SlewChoice(needed, current, current)
    D = needed / (current.efficiency * pressure)
    if current.motor_displacement is not None:
        why = (f"{current.describe()} gives {current.torque_capacity / 1e3:.1f} kN m: it needs "
               f"{D * 2 * math.pi / current.gear_ratio * 1e6:.0f} cm3/rev (slew_motor_cm3)")
    else:
        why = f"it is rated {current.torque_capacity / 1e3:.1f} kN m (slew_torque_Nm)"
    return SlewChoice(needed, current, None, (why,))


def _sea_envelope(sea: "SeaState"):
    """The toppra envelope of a sizing sea state (most probable maxima over 3 hours), CALM in calm water."""
    from .timing import CALM, BaseEnvelope

    if sea.hs is None:
        return CALM
    from liftplan.models.seakeeping.report import design_envelope

    return BaseEnvelope.from_design(design_envelope(sea.hs, sea.tp, sea.gamma, sea.heading_deg, sea.speed,
                                                    sea.pedestal))


def size_cylinders(crane: Crane, inputs: SizingInput, candidates=None) -> SizingReport:
    """For every cylinder, the smallest ISO 3320 bore with a matching rod that carries the rod forces of every
    lift case in every sea state both ways, does not buckle at the lengths where it pushes, and has the stroke
    the joint range needs (models.hydraulics.select_size); the slew drive for its torque (`select_slew`);
    then the pump flow the lift times need with them (every cylinder's and the slew's oil, `models.limits`).

    The forces are those of the realised sea and, as the planners see it, the level-base forces with the
    sea's envelope reserve on either side (`timing.envelope_torque_reserve`), over the planners' share of
    each capacity: a crane this passes can be planned by toppra in the same sea state."""
    from .timing import PLANNING_SHARE, envelope_torque_reserve

    names = [c.name for c in crane.cylinders]
    idx = [c.joint_index for c in crane.cylinders]
    lim = crane.default_data().limits
    slew = crane.slew
    forces, lengths, speeds, velocities, labels, slew_torque = [], [], [], [], [], []
    from .progress import progress

    for case in progress(inputs.cases, "sizing: lift cases"):
        loaded = crane.with_load(case.load_kg * inputs.daf)
        L, J = lim.kinematics(case.q)
        singular = np.abs(J) < SINGULAR_TRANSMISSION
        if singular.any():
            i, k = (int(x) for x in np.argwhere(singular)[0])
            raise SingularTransmission(names[k], crane.cylinders[k].joint, float(J[i, k]), case.q[i], i,
                                       float(case.t[i]), crane.joint_names, file=inputs.path)
        level = np.atleast_2d(inverse_dynamics(loaded, case.q, case.v, case.a)) * inputs.load_factor
        for sea in inputs.sea_states:
            tau = np.atleast_2d(inverse_dynamics(loaded, case.q, case.v, case.a, sea.base_motion(case.t)))
            tau = tau * inputs.load_factor
            reserve = envelope_torque_reserve(loaded, case.q, _sea_envelope(sea), v=case.v) * inputs.load_factor
            # rod force F = tau_j / J_l (models.limits force rows); the envelope both ways, as toppra takes it
            F = tau[:, idx] / J
            R = reserve[:, idx] / np.abs(J)
            forces += [F, (level[:, idx] / J + R) / PLANNING_SHARE, (level[:, idx] / J - R) / PLANNING_SHARE]
            lengths += [L, L, L]
            speeds.append(J * case.v[:, idx])
            velocities.append(case.v)
            labels.append(f"{case.name} / {sea.name}")
            if slew is not None:
                j = slew.joint_index
                slew_torque += [np.abs(tau[:, j]), (np.abs(level[:, j]) + reserve[:, j]) / PLANNING_SHARE]
    F, L = np.concatenate(forces), np.concatenate(lengths)
    own = buckling_options(crane)
    reqs, choices = [], []
    for k, cyl in enumerate(crane.cylinders):
        lo_hi = cyl.sweep(crane)[0]
        end = inputs.end_factor if inputs.end_factor is not None else own[cyl.name].end_factor
        req = SizeRequirement(cyl.name, F[:, k], L[:, k], (float(lo_hi.min()), float(lo_hi.max())),
                              cyl.retracted_length, cyl.stroke, inputs.pressure,
                              crane.system.cylinder_efficiency if crane.system else cyl.efficiency,
                              Buckling(end_factor=end, safety_factor=inputs.safety_factor),
                              inputs.dead_length, inputs.dead_length_per_bore)
        reqs.append(req)
        choices.append(select_size(req, candidates))
    slew_choice = None
    if slew is not None:
        slew_choice = select_slew(slew, float(np.max(np.concatenate(slew_torque), initial=0.0)), inputs.pressure)
    # the pump flow with the chosen sizes: every cylinder's and the slew drive's oil (models.limits)
    sized = {c.name: ((c.chosen or c.next_smaller).bore, (c.chosen or c.next_smaller).rod) for c in choices}
    chosen_limits = Limits.of(crane, sizes=CylinderSizes.from_crane(crane, inputs.pressure, sized),
                              slew=(slew_choice.chosen or slew_choice.current) if slew_choice else None)
    by_case = {}
    for label, case_v, case in zip(labels, velocities, [c for c in inputs.cases for _ in inputs.sea_states]):
        by_case[label] = float(np.max(np.sum(chosen_limits.flows(case.q, case_v), axis=0)))
    return SizingReport(crane, inputs, tuple(choices), tuple(reqs), max(by_case.values()), by_case, slew_choice)


def run_size(args) -> int:
    """`liftplan size --crane CRANE.toml --cases CASES.toml [--json]`: 0 when every cylinder has a size, else 1."""
    crane = load_crane(args.crane)
    if crane.system is None:
        raise LiftplanError("sizing needs a crane parameter file with hydraulic data", file=crane.source,
                            valid="a .toml crane parameter file")
    report = size_cylinders(crane, read_cases(args.cases, crane))
    if args.json:
        print(json_text({**report.to_dict(), "toml": report.toml_snippet()}))
    else:
        print(report.format_table())
        print()
        print(report.toml_snippet())
    return 0 if report.ok else 1
