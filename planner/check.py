"""The load check of any trajectory: every cylinder's force, buckling, stroke and valve, the pump, the slew
drive, joint speeds and positions, at each limit's worst instant (`check_trajectory`, `check_plan`), the
plan.json load blocks, and the report text.

The physics is in `models.dynamics` (joint torques with the vessel moving the base) and `models.limits`
(every limit, defined once); `models.hydraulics.loads_from_torques` runs them along the states; this
module finds each limit's worst instant and says whether it holds.

Dynamic factors (`models.factors`): `daf` on the payload (taken as daf x its mass) and `load_factor` on
every actuator load (rod forces and the slew torque) before it is compared with its capacity; a plan is
checked with the factors it was designed with (plan.json `dynamic_factors`) unless the caller gives others.
With the vessel moving, the report also gives each cylinder's time-domain dynamic factor beside the
standard's table value for the static hook load (`CheckReport.dynamic_factors`).

The oil column (issue 22), when the crane file asks for it (`[system] compliance = true`) or the caller does
(`compliance=True`): each cylinder's undamped oil column along the trajectory (`models.compliance`), its
compliant peak rod force and chamber pressure beside the rigid ones, its natural frequency over the lift and
the rigid force's rate against the force-rate row (`models.limits.force_rate_limit`). Reported, not judged:
the verdict (`ok`) is on the rigid loads. The executable plans (`plan --executable`, issue 22) hold the
force-rate row and the oil column's ring row themselves, so their compliant peaks stay within 5 % of the
rigid ones; a plan from elsewhere shows here by how much its rigid loads understate the cylinder's.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from liftplan.models.basemotion import BaseMotion, BaseState
from liftplan.models.compliance import ColumnResponse, column_response, joint_inertias
from liftplan.models.crane import Crane, is_prismatic
from liftplan.models.dynamics import inverse_dynamics
from liftplan.models.errors import LiftplanError
from liftplan.models.factors import FACTOR_RANGES, checked_factor, static_hook_load, table_daf, time_domain_daf
from liftplan.models.cylinder import Buckling, CylinderSizes, buckling_options
from liftplan.models.hydraulics import CylinderLoads, SingularTransmission, loads_from_torques
from liftplan.models.limits import BINDING, Limits, allowed_push_force, chamber_pressure, factored_load

from .planfile import Plan, read_plan, validate_trajectory
from .swing import Swing, simulate_swing

TOLERANCE = 1e-9       # utilisation above 1 + TOLERANCE fails
LOAD_KINDS = (".force", ".buckling", ".valve", ".torque")   # with pump.flow: the limits that load an actuator
STEP_TOLERANCE = 1e-9  # a rigid force change at one instant counts as a step above this share of the capacity
# stated ranges of the check's options: beyond them a value is a typo (a factor of 1e300 overflows the physics)
CHECK_OPTION_RANGES = {**FACTOR_RANGES, "end_factor": (0.1, 10.0), "safety_factor": (1.0, 100.0)}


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
class OilColumn:
    """Each cylinder's oil column along a trajectory (arrays (N, m) over the samples, m cylinders): stiffness
    (N/m), moved mass (kg), natural frequency (Hz), the compliant response (`models.compliance.ColumnResponse`),
    the rigid force's rate (N - 1, m) (N/s, NaN on a step: two samples at one time) and its bound (`bound`,
    N/s, the lower of the interval's two ends), the steps (`step`, (N + 1, m): the change at each step of the
    rigid force, the one into the trajectory from rest and the one out of it included; 0 elsewhere)."""

    stiffness: np.ndarray
    mass: np.ndarray
    frequency: np.ndarray
    response: ColumnResponse
    rate: np.ndarray
    bound: np.ndarray
    step: np.ndarray
    pressure_rate: np.ndarray       # (m,) Pa/s of the crane file (inf: none given)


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
    limit_model: Limits | None = None      # the `models.limits.Limits` the trajectory was checked against
    oil_column: OilColumn | None = None     # the oil column's compliance, when asked for (module docstring)
    dynamic_factors: dict | None = None     # the factors checked with, the table's and the time-domain's (`_dynamic_factors`)
    swing: Swing | None = None              # a hanging load's swing (`planner.swing`); None for a rigid load

    @property
    def push_capacity(self) -> np.ndarray:
        """Per cylinder its push capacity eta p A1 (N, `models.limits`)."""
        return self.limit_model.push

    @property
    def pull_capacity(self) -> np.ndarray:
        """Per cylinder its pull capacity eta p A2 (N, `models.limits`)."""
        return self.limit_model.pull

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

    @property
    def governing_load(self) -> LimitResult | None:
        """The most utilised load limit (a cylinder's force, buckling or valve, the pump, a drive's torque): the
        margin the plan leaves its actuators; None for a crane without any."""
        loads = [r for r in self.limits if r.name.endswith(LOAD_KINDS) or r.name == "pump.flow"]
        return max(loads, key=lambda r: r.utilisation_max) if loads else None

    @property
    def governing_motion(self) -> LimitResult:
        """The most utilised joint speed: the kinematic limit that sets a time-optimal plan's pace."""
        return max((r for r in self.limits if r.name.endswith(".speed")), key=lambda r: r.utilisation_max)

    def limit(self, name: str) -> LimitResult:
        for r in self.limits:
            if r.name == name:
                return r
        raise KeyError(name)

    def active_limits(self, threshold: float = BINDING) -> list[str | None]:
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
                        "capacity_push_N": float(self.push_capacity[k]),
                        "capacity_pull_N": float(self.pull_capacity[k]),
                        "pressure_max_Pa": float(ld.pressure[:, k].max()),
                        "flow_max_m3s": float(ld.flow[:, k].max()),
                        "speed_range_m_s": [float(ld.speed[:, k].min()), float(ld.speed[:, k].max())],
                        "length_range_m": [float(ld.length[:, k].min()), float(ld.length[:, k].max())],
                        "force": self.limit(f"{name}.force").to_dict(),
                        "buckling": self.limit(f"{name}.buckling").to_dict(),
                        "stroke": self.limit(f"{name}.stroke").to_dict()})
        return out

    def compliance_summary(self) -> list[dict]:
        """Per cylinder its oil column over the trajectory (docs/formats.md, the check's `compliance` block):
        natural frequency, stiffness and moved mass ranges, compliant peak forces and pressure beside the rigid
        ones, the ring left at the end, the force rate against its row."""
        oc, ld, sizes = self.oil_column, self.loads, self.sizes
        if oc is None:
            return []
        r, out = oc.response, []
        span = lambda x: [float(np.min(x)), float(np.max(x))]
        for k, name in enumerate(ld.names):
            F = ld.force[:, k]
            push, pull = float(max(r.force_max[k], 0.0)), float(max(-r.force_min[k], 0.0))
            rigid_push, rigid_pull = float(max(F.max(), 0.0)), float(max(-F.min(), 0.0))
            pressure = chamber_pressure(np.array([push, -pull]), sizes.bore[k], sizes.rod[k], sizes.efficiency)
            rate, bound = oc.rate[:, k], oc.bound[:, k]
            with np.errstate(divide="ignore", invalid="ignore"):
                use = np.where(np.isfinite(rate), np.abs(rate) / bound, 0.0)
            i = int(np.argmax(use)) if use.size else 0
            steps = np.abs(oc.step[:, k])
            steps = np.where(steps > STEP_TOLERANCE * float(self.push_capacity[k]), steps, 0.0)
            times = np.r_[self.t[0], self.t[:-1], self.t[-1]]   # of each row of `step`
            rigid_peak = max(rigid_push, rigid_pull)
            out.append({"name": name,
                        "natural_frequency_range_Hz": span(oc.frequency[:, k]),
                        "stiffness_range_N_m": span(oc.stiffness[:, k]), "moved_mass_range_kg": span(oc.mass[:, k]),
                        "force_push_max_N": push, "rigid_force_push_max_N": rigid_push,
                        "t_push_max": float(r.t_max[k]) if push > 0 else None,
                        "force_pull_max_N": pull, "rigid_force_pull_max_N": rigid_pull,
                        "t_pull_max": float(r.t_min[k]) if pull > 0 else None,
                        "pressure_max_Pa": float(pressure.max()), "rigid_pressure_max_Pa": float(ld.pressure[:, k].max()),
                        "utilisation_max": max(push / float(self.push_capacity[k]), pull / float(self.pull_capacity[k])),
                        "rigid_utilisation_max": float(ld.utilisation[:, k].max()),
                        "peak_ratio": max(push, pull) / rigid_peak if rigid_peak > 0 else None,
                        "residual_amplitude_N": float(r.residual[k]),
                        "force_rate": {"max_N_s": float(np.max(np.abs(rate[np.isfinite(rate)]), initial=0.0)),
                                       "utilisation_max": float(use[i]) if use.size else 0.0,
                                       "t": float(self.t[i]) if use.size else float(self.t[0]),
                                       "bound_N_s": float(bound[i]) if use.size else None,
                                       "steps": int(np.count_nonzero(steps)),
                                       "step_max_N": float(steps.max()),
                                       "t_step_max": float(times[int(np.argmax(steps))]),
                                       "pressure_rate_limit_Pa_s": (float(oc.pressure_rate[k])
                                                                    if math.isfinite(oc.pressure_rate[k]) else None)}})
        return out

    def to_dict(self) -> dict:
        pump = self.limit("pump.flow")
        return {"format": "liftplan.check/1", "crane": self.crane.source, "source": self.source, "ok": self.ok,
                "options": self.options, "samples": int(self.t.size), "duration_s": float(self.t[-1] - self.t[0]),
                "worst": self.worst.to_dict(), "failed": [r.name for r in self.failed],
                "governing_load": None if self.governing_load is None else self.governing_load.to_dict(),
                "governing_motion": self.governing_motion.to_dict(),
                "cylinders": self.cylinder_summary(),
                "pump": {"flow_max_m3s": pump.value, "capacity_m3s": self.pump_capacity,
                         "utilisation_max": pump.utilisation_max, "t": pump.t,
                         "power_max_W": float(self.loads.pump_power.max()),
                         "pressure_max_Pa": float(self.loads.pump_pressure.max())},
                "limits": [r.to_dict() for r in self.limits], "dynamic_factors": self.dynamic_factors,
                **({"swing": self.swing.summary()} if self.swing is not None else {}),
                **({"compliance": {"model": "undamped oil column per cylinder (models.compliance)",
                                   "cylinders": self.compliance_summary()}} if self.oil_column is not None else {})}

    def format_table(self) -> str:
        return format_report(self)

    def plan_blocks(self) -> dict:
        """plan.json's `cylinders`, `pump` and `limits_active` blocks (docs/formats.md): per cylinder force_N
        [N], capacity_push_N, capacity_pull_N, flow_m3s [N], utilisation_max (force, in its direction) and
        buckling_utilisation_max; pump: flow_m3s [N], capacity_m3s; the binding limit per sample."""
        ld = self.loads
        cylinders = {}
        for k, name in enumerate(ld.names):
            cylinders[name] = {"force_N": ld.force[:, k].tolist(), "capacity_push_N": float(self.push_capacity[k]),
                               "capacity_pull_N": float(self.pull_capacity[k]), "flow_m3s": ld.flow[:, k].tolist(),
                               "utilisation_max": float(ld.utilisation[:, k].max()),
                               "buckling_utilisation_max": float(ld.buckling_utilisation[:, k].max())}
        return {"cylinders": cylinders,
                "pump": {"flow_m3s": ld.pump_flow.tolist(), "capacity_m3s": self.pump_capacity},
                "limits_active": self.active_limits()}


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
                     load_factor: float | None = None, buckling: Buckling | dict | None = None, sizes: CylinderSizes | None = None,
                     pressure: float | None = None, pump_flow: float | None = None,
                     compliance: bool | None = None, initial_swing=None, source: str | None = None) -> CheckReport:
    """Check every cylinder, the pump and the torque-limited joints (the slew drive) along a trajectory.

    t (N,), q, v, a (N, n); base None (fixed level base), a `BaseState` or a `BaseMotion` (sampled at t);
    load_kg: payload at C (None: the crane's own); buckling: see `models.cylinder.buckling_options`; daf, load_factor:
    see the module docstring (load_factor None: the crane's own, `Crane.load_factor`); sizes /
    pressure / pump_flow: other cylinders or system figures than the crane's; compliance: simulate each
    cylinder's oil column (None: as the crane file's `[system] compliance` says; the module docstring). A
    hanging load (`Crane.hanging`) swings: its pins are simulated along the plan (`planner.swing`, from
    initial_swing = (q_p, v_p), None: hanging still) and the torques carry the swing. A configuration where a
    cylinder has no leverage raises `SingularTransmission` naming it.
    """
    t, Q, V, A = validate_trajectory(crane, t, q, v, a, source)
    load_factor = crane.load_factor if load_factor is None else load_factor
    own_limits = (sizes is None and buckling is None and pressure is None and pump_flow is None
                  and load_factor == crane.load_factor)
    buckling = buckling_options(crane, buckling)
    daf, load_factor = checked_factor("daf", daf), checked_factor("load_factor", load_factor)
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
    swing = simulate_swing(loaded, t, Q, V, A, base, initial=initial_swing) if loaded.hanging is not None else None
    tau = swing.tau if swing is not None else np.atleast_2d(inverse_dynamics(loaded, Q, V, A, _base_for(base, t)))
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
                             lambda i: (max(F[i], 0.0), allowed_push_force(sizes.rod[k], L[i], bk)), "N", t, Q))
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
                             lambda i: (factored_load(ld.tau[i, j], load_factor), capacity), "N m", t, Q))
    for j, joint in enumerate(crane.joint_names):
        vmax, lo, hi = lim.speed_limit[j], crane.lower[j], crane.upper[j]
        limits.append(_limit(f"{joint}.speed", U[:, col[f"{joint}.speed"]],
                             lambda i: (V[i, j], math.copysign(vmax, V[i, j])), "rad/s or m/s", t, Q))
        limits.append(_limit(f"{joint}.position", U[:, col[f"{joint}.position"]],
                             lambda i: (Q[i, j], hi if Q[i, j] >= (lo + hi) / 2 else lo), "rad or m", t, Q))
    if compliance is None:
        compliance = bool(crane.system is not None and crane.system.compliance)
    oil = _oil_column(loaded, lim, t, Q, V, ld, _base_for(base, t)) if compliance else None
    factors = _dynamic_factors(crane, mass, daf, load_factor, lim, Q, V, A, ld, _base_for(base, t))
    options = {"load_kg": float(mass), "daf": daf, "load_factor": load_factor, "pressure_Pa": sizes.pressure,
               "buckling_end_factor": {n: b.end_factor for n, b in buckling.items()},
               "buckling_safety_factor": {n: b.safety_factor for n, b in buckling.items()},
               "base": "fixed" if base is None else "moving", "compliance": bool(compliance)}
    return CheckReport(crane, t, Q, ld, sizes, tuple(limits), float(pump_cap), options, source, lim, oil, factors,
                       swing)


def _dynamic_factors(crane: Crane, mass: float, daf: float, load_factor: float, lim: Limits, Q, V, A,
                     ld: CylinderLoads, base) -> dict:
    """The check's `dynamic_factors` (docs/formats.md): the DAF and load factor checked with, the static hook
    load and the standard's table DAF for it (`models.factors.table_daf`), and with the vessel moving each
    cylinder's time-domain factor (`models.factors.time_domain_daf`: the payload's own mass, no factors)."""
    shl = static_hook_load(crane, mass)
    block = {"daf": float(daf), "load_factor": float(load_factor), "static_hook_load_kg": shl,
             "table_daf": table_daf(shl) if shl > 0 else None, "time_domain_daf": None}
    if base is None:
        return block
    own = crane.with_load(mass) if mass != crane.load_mass else crane
    J = ld.transmission
    if daf == 1.0:          # the check's own torques are the payload's own
        moving = lim.rod_forces(Q, ld.tau, transmissions=J)
    else:
        moving = lim.rod_forces(Q, np.atleast_2d(inverse_dynamics(own, Q, V, A, base)), transmissions=J)
    zero = np.zeros_like(Q)
    still = lim.rod_forces(Q, np.atleast_2d(inverse_dynamics(own, Q, zero, zero)), transmissions=J)
    ratio = time_domain_daf(moving, still)
    block["time_domain_daf"] = {name: (float(x) if math.isfinite(x) else None) for name, x in zip(ld.names, ratio)}
    return block


def _base_rows(base, rows):
    """The base at some rows of the trajectory (None and a BaseState as they are)."""
    if not isinstance(base, BaseMotion):
        return base
    return BaseMotion(base.t[rows], base.position[rows], base.rotation[rows], base.velocity[rows],
                      base.acceleration[rows], source=base.source)


def _oil_column(loaded: Crane, lim: Limits, t, Q, V, ld: CylinderLoads, base) -> OilColumn:
    """Each cylinder's oil column along the trajectory (module docstring): stiffness, moved mass and natural
    frequency at every sample (`Limits.oil_column`, the payload's crane's mass matrix), the compliant response
    to the rigid rod force (`models.compliance.column_response`) from rest at the first state (its velocity,
    no acceleration) to rest at the last, and the rigid force's rate against its row."""
    stiffness, mass, frequency = lim.oil_column(ld.length, ld.transmission, joint_inertias(loaded, Q))
    ends = [0, Q.shape[0] - 1]
    tau_rest = np.atleast_2d(inverse_dynamics(loaded, Q[ends], V[ends], np.zeros_like(Q[ends]),
                                              _base_rows(base, ends)))
    rest = factored_load(lim.rod_forces(Q[ends], tau_rest, transmissions=ld.transmission[ends]), lim.load_factor)
    F = ld.force
    response = column_response(t, F, stiffness, mass, rest[0], rest[1])
    dt = np.diff(t)[:, None]
    dF = np.diff(F, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.where(dt > 0, dF / dt, np.nan)
    bound = lim.force_rate_bounds(F, frequency)
    bound = np.minimum(bound[:-1], bound[1:])
    step = np.vstack([F[:1] - rest[:1], np.where(dt > 0, 0.0, dF), rest[1:] - F[-1:]])
    pressure_rate = np.asarray(lim.sizes.pressure_rate if lim.sizes.pressure_rate is not None
                               else np.full(len(lim.cylinder_names), np.inf), float)
    return OilColumn(stiffness, mass, frequency, response, rate, bound, step, pressure_rate)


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
    for key in ("daf", "load_factor"):       # the factors the plan was designed with, unless others are asked
        if options.get(key) is None:
            options[key] = plan.design_factors[key]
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
    if r.oil_column is not None:
        lines.append(f"  oil column (undamped)  {'f Hz':>11} {'push max':>9} {'rigid':>9} {'pull max':>9} {'rigid':>9} "
                     f"{'util':>6} {'of rigid':>8} {'dF/dt max':>10} {'of row':>7} {'steps':>5} {'largest':>8}")
        for c in r.compliance_summary():
            fr, f = c["force_rate"], c["natural_frequency_range_Hz"]
            ratio = f"{100 * c['peak_ratio']:7.0f}%" if c["peak_ratio"] is not None else f"{'-':>8}"
            lines.append(f"  {c['name']:<18} {f[0]:5.1f}-{f[1]:<5.1f} {c['force_push_max_N'] / 1e3:7.1f}kN "
                         f"{c['rigid_force_push_max_N'] / 1e3:7.1f}kN {c['force_pull_max_N'] / 1e3:7.1f}kN "
                         f"{c['rigid_force_pull_max_N'] / 1e3:7.1f}kN {100 * c['utilisation_max']:5.0f}% {ratio} "
                         f"{fr['max_N_s'] / 1e3:6.0f}kN/s {100 * fr['utilisation_max']:6.0f}% {fr['steps']:5d} "
                         f"{fr['step_max_N'] / 1e3:6.1f}kN")
        lines.append("  (compliant peaks are reported, not judged: the verdict is on the rigid loads)")
    if r.swing is not None:
        w = r.swing.summary()
        res = w["residual"]
        lines.append(f"  hanging load ({', '.join(w['passive_joints'])}; periods "
                     f"{', '.join(f'{x:.2f}' for x in w['small_angle_periods_s'])} s): swing max "
                     f"{math.degrees(w['angle_max_rad']):.1f} deg from plumb at t = {w['t_angle_max']:.2f} s, pin rates "
                     f"max {', '.join(f'{math.degrees(x):.1f}' for x in w['pin_rate_max_rad_s'])} deg/s; residual over "
                     f"{res['settle_s']:.1f} s at rest: {math.degrees(res['angle_max_rad']):.2f} deg, pins "
                     f"{', '.join(f'{math.degrees(x):.2f}' for x in res['pin_angle_max_rad'])} deg, "
                     f"{', '.join(f'{math.degrees(x):.2f}' for x in res['pin_rate_max_rad_s'])} deg/s")
        lim = res["limit"]
        lines.append(f"  {lim['name']}: the residual swing at {100 * lim['utilisation']:.0f} % of a load set down still "
                     f"({math.degrees(lim['angle_rad']):.1f} deg, {math.degrees(lim['rate_rad_s']):.1f} deg/s per pin; "
                     "reported, not judged: the verdict is on the loads)")
    if r.ok:
        w = r.worst
        lines.append(f"PASS: every limit holds; the most utilised is {w.name} at {100 * w.utilisation_max:.0f} % "
                     f"(t = {w.t:.2f} s)")
        g, m = r.governing_load, r.governing_motion
        if g is not None:
            lines.append(f"  governing load limit: {g.name} at {100 * g.utilisation_max:.1f} % (margin "
                         f"{100 * (1 - g.utilisation_max):.1f} %, t = {g.t:.2f} s); the pace: {m.name} at "
                         f"{100 * m.utilisation_max:.0f} %")
    else:
        for f in r.failed:
            lines.append(f"FAIL: {f.name} at {100 * f.utilisation_max:.0f} % (exceeded by "
                         f"{100 * (f.utilisation_max - 1):.0f} %) at t = {f.t:.2f} s, {_config_text(r.crane, f.q)}")
    return "\n".join(lines)
