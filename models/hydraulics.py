"""Hydraulic cylinders along the crane's states: lengths and transmissions (moment arms), rod forces from
joint torques, capacities in the force's direction, chamber pressures, flows, rod buckling and the
load-sensing pump's pressure (`loads_from_torques`, `cylinder_loads`); and the sizing rules of a cylinder
against what the lift cases ask of it, over the ISO 3320 series (`check_size`, `select_size`).

Conventions (docs/design.md): SI units; a rod force is positive when it pushes (extends the cylinder).
The geometry (J_l = dl/dq = u^T (J_rod - J_base), reduced to closed form per cylinder) is
`models.cylinder`; `transmission_matrix` is the per-state reference through `pinocchio.getFrameJacobian`
(the tests check one against the other). Every limit itself (force F_i = tau_j / J_l,ij, Poletaykin &
Kolesnikov eq. 13, push eta p A1, pull eta p A2, buckling min(Euler, Tetmajer) / safety factor (Bosch
Rexroth RE 07100; Roloff/Matek), flows A1 l' extending and A2 |l'| retracting, the pump sum, drive
torque) is defined once in `models.limits`; the functions here run it along states and collect what a
report needs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .crane import Crane
from .cylinder import Buckling, CylinderSizes, check_cylinder_data
from .dynamics import inverse_dynamics
from .errors import LiftplanError
from .limits import (SINGULAR_TRANSMISSION, Limits, allowed_push_force, capacity_in_direction, chamber_pressure,
                     drive_pressure, factored_load, pull_capacity, push_capacity, range_utilisation, stroke_position,
                     total_flow)

# ISO 3320 (fluid power cylinders: bore and rod diameters), mm
ISO_3320_BORES_MM = (8, 10, 12, 16, 20, 25, 32, 40, 50, 63, 80, 100, 125, 160, 200, 250, 320, 400, 500)
ISO_3320_RODS_MM = (4, 5, 6, 8, 10, 12, 14, 16, 18, 20, 22, 25, 28, 32, 36, 40, 45, 50, 56, 63, 70, 80, 90,
                    100, 110, 125, 140, 160, 180, 200, 220, 250, 280, 320, 360)
# nominal area ratios phi = A1 / A2 of ISO 7181 used for crane cylinders
AREA_RATIOS = (1.25, 1.4, 1.6, 2.0)



# ----------------------------------------------------------------------------------------------
# Kinematics: lengths and transmissions, batched
# ----------------------------------------------------------------------------------------------

def lengths_and_transmissions(crane: Crane, q, data=None) -> tuple[np.ndarray, np.ndarray]:
    """Cylinder lengths l (N, m) and transmissions dl/dq_joint (N, m) at configurations q (N, n) or (n,).

    The transmission is the driven joint's column of u^T (J_rod - J_base) (module docstring), reduced to
    closed form per cylinder (`_CylinderGeometry`, `models.limits.cylinder_length_transmission`) and
    evaluated for all states at once; other joints do not change a cylinder's length.
    """
    limits = (data if data is not None else crane.default_data()).limits
    return limits.kinematics(np.asarray(q, float))


def transmission_matrix(crane: Crane, q, data=None) -> np.ndarray:
    """J_l (m, n) at one configuration from Pinocchio frame Jacobians: row i is `Cylinder.transmission`,
    u_i^T (J_rod_i - J_base_i)[:3]. The per-state reference of `lengths_and_transmissions`."""
    data = data if data is not None else crane.make_data()
    q = np.asarray(q, float)
    rows = [cyl.transmission(crane, data, q) for cyl in crane.cylinders]
    return np.array(rows).reshape(len(crane.cylinders), crane.nq)


# ----------------------------------------------------------------------------------------------
# Per-state loads
# ----------------------------------------------------------------------------------------------

class SingularTransmission(LiftplanError):
    """A cylinder without leverage at a configuration: the rod force is undefined there."""

    def __init__(self, cylinder: str, joint: str, transmission: float, q, index: int, t: float | None = None,
                 joint_names=(), file: str | None = None):
        self.cylinder, self.transmission, self.q, self.index, self.t = cylinder, transmission, np.asarray(q), index, t
        where = f"t = {t:.4g} s" if t is not None else f"state {index}"
        config = ", ".join(f"{n} = {x:.4g}" for n, x in zip(joint_names, self.q)) or str(self.q)
        super().__init__(f"cylinder '{cylinder}' has no leverage on joint '{joint}' (dl/dq = {transmission:.2e}) "
                         f"at {where}, configuration {config}: its force is undefined there", file=file,
                         key="q", valid=f"configurations where |dl/dq| >= {SINGULAR_TRANSMISSION:g}")


@dataclass(frozen=True)
class CylinderLoads:
    """Loads at N states of m cylinders (arrays (N, m) unless said otherwise), SI units.

    force: rod force (+ push); capacity: capacity in the force's direction; utilisation: force over
    capacity in its direction (= chamber pressure / system pressure); pressure: loaded chamber's
    pressure; speed: l'; flow: oil into the cylinder; buckling_utilisation: push force over
    F_K / safety factor at the actual length; stroke_position: (l - retracted) / stroke (0..1 inside);
    singular: no leverage (force NaN, utilisations inf there); valve_utilisation: flow over the
    cylinder's valve rating (0 without one). pump_flow (N,): all cylinders
    together; pump_pressure (N,): the highest inflow-chamber pressure (load-sensing pump);
    pump_power (N,): pump_pressure * pump_flow. joint_torque_utilisation (N, n): |tau| over the
    capacity of actuated joints without a cylinder (the slew drive), 0 elsewhere.
    """

    names: tuple[str, ...]
    tau: np.ndarray
    length: np.ndarray
    transmission: np.ndarray
    speed: np.ndarray
    force: np.ndarray
    capacity: np.ndarray
    utilisation: np.ndarray
    pressure: np.ndarray
    flow: np.ndarray
    buckling_utilisation: np.ndarray
    stroke_position: np.ndarray
    singular: np.ndarray
    pump_flow: np.ndarray
    pump_pressure: np.ndarray
    pump_power: np.ndarray
    joint_torque_utilisation: np.ndarray
    valve_utilisation: np.ndarray
    limit_names: tuple = ()             # every limit of `models.limits` ...
    limit_utilisation: np.ndarray | None = None   # ... and its utilisation (N, k)


def loads_from_torques(crane: Crane, q, v, tau, *, sizes: CylinderSizes | None = None,
                       buckling: Buckling | dict | None = None, load_factor: float = 1.0,
                       pump_flow: float | None = None, limits: Limits | None = None) -> CylinderLoads:
    """Cylinder loads from joint torques tau (N, n) (any source: Pinocchio, CasADi, a planner's model).

    Every utilisation is `models.limits.Limits.evaluate` (F_i = load_factor * tau_j / (dl_i/dq_j),
    tau_actuated = J_l^T F); singular states are flagged, never divided by. buckling: see
    `buckling_options` (None: the crane's own end factors). limits: a ready `Limits` (then sizes, buckling,
    load_factor and pump_flow are its own).
    """
    Q, V, T = (np.atleast_2d(np.asarray(x, float)) for x in (q, v, tau))
    if limits is None:
        if sizes is None and buckling is None and load_factor == 1.0 and pump_flow is None:
            limits = crane.default_data().limits
        else:
            limits = Limits.of(crane, sizes=sizes or CylinderSizes.from_crane(crane), buckling=buckling,
                               pump_flow=pump_flow, load_factor=load_factor)
    if limits.sizes is None:
        raise LiftplanError(f"cylinders {', '.join(c.name for c in crane.cylinders)} have no hydraulic data "
                            f"(a bare URDF)", file=crane.source, valid="a crane parameter file (.toml)")
    sizes, load_factor = limits.sizes, limits.load_factor
    parts: dict = {}
    U = limits.evaluate(Q, V, T, parts)
    col = {name: k for k, name in enumerate(limits.names())}
    L, J = parts["lengths"], parts["transmissions"]
    idx = limits.joints
    singular = np.abs(J) < SINGULAR_TRANSMISSION
    force = factored_load(limits.rod_forces(Q, T, transmissions=J), load_factor)
    F0 = np.where(singular, 0.0, force)
    pushing = F0 >= 0
    cap = capacity_in_direction(F0, limits.push, limits.pull)
    util = U[:, [col[f"{n}.force"] for n in sizes.names]]
    buck = U[:, [col[f"{n}.buckling"] for n in sizes.names]]
    pressure = np.where(singular, np.inf, chamber_pressure(F0, sizes.bore, sizes.rod, sizes.efficiency))
    speed = J * V[:, idx]
    flows = parts["flows"]
    m = len(sizes.names)
    flow = np.stack(flows[:m], axis=1) if m else np.zeros((Q.shape[0], 0))
    stroke_pos = stroke_position(L, sizes.retracted, sizes.stroke)
    # load-sensing pump: the highest pressure of an inflow chamber that carries the load (piston side
    # extending while pushing, rod side retracting while pulling; the slew drive while it drives, not
    # brakes, at |tau| / (eta D)); overrunning loads need none
    extending = speed >= 0
    inflow_p = np.where((extending == pushing) & (flow > 0) & ~singular, pressure, 0.0)
    pump_pressure = inflow_p.max(axis=1, initial=0.0)
    jt = np.zeros_like(T)
    for j in limits.drive_capacity:
        jt[:, j] = U[:, col[f"{crane.joint_names[j]}.torque"]]
    for act, f in zip(limits.actuators[m:], flows[m:]):
        p_drive = drive_pressure(factored_load(T[:, act.joint], load_factor), sizes.efficiency, act.area_out)
        driving = (T[:, act.joint] * V[:, act.joint] > 0) & (f > 0)
        pump_pressure = np.maximum(pump_pressure, np.where(driving, p_drive, 0.0))
    pump_flow_total = total_flow(flows) if flows else np.zeros(Q.shape[0])
    valve = np.zeros_like(flow)
    for name, f, capacity in limits.flow_rows(flows):
        if name.endswith(".valve") and name[:-len(".valve")] in sizes.names:
            valve[:, sizes.names.index(name[:-len(".valve")])] = f / capacity
    return CylinderLoads(sizes.names, T, L, J, speed, force, cap, util, pressure, flow, buck, stroke_pos, singular,
                         pump_flow_total, pump_pressure, pump_pressure * pump_flow_total, jt, valve,
                         tuple(col), U)


def cylinder_loads(crane: Crane, q, v, a, base=None, **options) -> CylinderLoads:
    """Cylinder loads along states (q, v, a) (N, n) with the base moving (None, BaseState or a BaseMotion of
    N samples): inverse dynamics (`models.dynamics.inverse_dynamics`), then `loads_from_torques`."""
    tau = np.atleast_2d(inverse_dynamics(crane, q, v, a, base))
    return loads_from_torques(crane, q, v, tau, **options)


def joint_torque_bounds(crane: Crane, q, *, sizes: CylinderSizes | None = None, buckling: Buckling | dict | None = None,
                        load_factor: float = 1.0, data=None) -> tuple[np.ndarray, np.ndarray]:
    """Per-state bounds lower <= tau <= upper (N, n) of the actuated joint torques the actuators can give
    (`models.limits.Limits.torque_bounds`): for cylinder i on joint j, tau_j = J F with
    -pull <= F <= min(push, buckling allowance), divided by the load factor; drives (the slew) +-their
    torque capacity; others unbounded. The form a time-optimal planner needs."""
    if sizes is None and buckling is None and load_factor == 1.0:
        limits = (data if data is not None else crane.default_data()).limits
    else:
        limits = Limits.of(crane, sizes=sizes, buckling=buckling, load_factor=load_factor)
    return limits.torque_bounds(q)


# ----------------------------------------------------------------------------------------------
# Standard sizes
# ----------------------------------------------------------------------------------------------

def matching_rods(bore_mm: float, ratios=AREA_RATIOS) -> tuple[int, ...]:
    """ISO 3320 rods for an ISO 3320 bore: for each nominal area ratio phi = A1/A2 (ISO 7181), the
    ISO 3320 rod whose ratio is nearest; d = D sqrt(1 - 1/phi) ideally."""
    rods = []
    for phi in ratios:
        candidates = [d for d in ISO_3320_RODS_MM if d < bore_mm]
        if not candidates:
            continue
        best = min(candidates, key=lambda d: abs(bore_mm ** 2 / (bore_mm ** 2 - d ** 2) - phi))
        if best not in rods:
            rods.append(best)
    return tuple(sorted(rods))


def standard_sizes(ratios=AREA_RATIOS) -> list[tuple[int, int]]:
    """All ISO 3320 (bore, rod) pairs in mm, smallest bore first, thinnest rod first."""
    return [(b, r) for b in ISO_3320_BORES_MM for r in matching_rods(b, ratios)]


@dataclass(frozen=True)
class SizeRequirement:
    """What one cylinder must do, from all lift cases: rod forces (+ push) with the pin-to-pin lengths at the
    same instants, and the length range the crane's geometry needs over its joint range (m)."""

    name: str
    force: np.ndarray
    length: np.ndarray
    length_range: tuple[float, float]
    retracted: float
    stroke: float
    pressure: float
    efficiency: float
    buckling: Buckling = Buckling()
    dead_length: float = 0.15            # closed length - stroke of a cylinder of zero bore (m) ...
    dead_length_per_bore: float = 1.5    # ... growing with the bore: retracted >= stroke + a + b D


@dataclass(frozen=True)
class SizeCheck:
    """One standard size against a requirement: utilisations (<= 1 passes) and the reasons it fails."""

    bore: float
    rod: float
    push: float
    pull: float
    buckling: float
    stroke: float
    reasons: tuple[str, ...]

    @property
    def passed(self) -> bool:
        return not self.reasons

    @property
    def utilisation(self) -> float:
        """The governing load utilisation (force both ways, buckling); the stroke is geometry, pass/fail."""
        return max(self.push, self.pull, self.buckling)

    @property
    def margin(self) -> float:
        """1 - the governing load utilisation: the fraction of the governing capacity left."""
        return 1.0 - self.utilisation


def check_size(bore: float, rod: float, req: SizeRequirement) -> SizeCheck:
    """Force both ways at the pressure, buckling at the actual lengths, stroke and fit of one size."""
    check_cylinder_data(bore, rod, req.pressure, name=req.name)
    F = np.asarray(req.force, float)
    push_cap = float(push_capacity(bore, req.pressure, req.efficiency))
    pull_cap = float(pull_capacity(bore, rod, req.pressure, req.efficiency))
    push_max = max(0.0, float(F.max(initial=0.0)))
    pull_max = max(0.0, -float(F.min(initial=0.0)))
    allowed = allowed_push_force(rod, np.asarray(req.length, float), req.buckling)
    buck = np.maximum(F, 0.0) / allowed
    kb = int(np.argmax(buck)) if buck.size else 0
    buck_max = float(buck[kb]) if buck.size else 0.0
    lo, hi = req.length_range
    need_stroke = hi - lo
    dead = req.dead_length + req.dead_length_per_bore * bore
    # stroke utilisation: the stroke limit of `models.limits` at the shortest and longest length the geometry
    # needs, and the closed length the cylinder must fit in
    reach = max(float(range_utilisation(stroke_position(x, req.retracted, req.stroke))) for x in (lo, hi))
    stroke_u = max(reach, (req.stroke + dead) / req.retracted if req.retracted > 0 else np.inf)
    reasons = []
    if push_max > push_cap:
        reasons.append(f"push {push_max / 1e3:.1f} kN > capacity {push_cap / 1e3:.1f} kN ({100 * push_max / push_cap:.0f} %)")
    if pull_max > pull_cap:
        reasons.append(f"pull {pull_max / 1e3:.1f} kN > capacity {pull_cap / 1e3:.1f} kN ({100 * pull_max / pull_cap:.0f} %)")
    if buck_max > 1.0:
        reasons.append(f"buckling: push {F[kb] / 1e3:.1f} kN at length {req.length[kb] * 1e3:.0f} mm > "
                       f"{float(allowed[kb]) / 1e3:.1f} kN allowed (F_K / {req.buckling.safety_factor:g}, "
                       f"{100 * buck_max:.0f} %)")
    if reach > 1 + 1e-9:
        reasons.append(f"stroke {req.retracted * 1e3:.0f} .. {(req.retracted + req.stroke) * 1e3:.0f} mm does not "
                       f"cover the {lo * 1e3:.0f} .. {hi * 1e3:.0f} mm the joint range needs ({need_stroke * 1e3:.0f} mm)")
    if req.stroke + dead > req.retracted * (1 + 1e-9):
        reasons.append(f"does not fit: stroke + dead length {(req.stroke + dead) * 1e3:.0f} mm > retracted length "
                       f"{req.retracted * 1e3:.0f} mm")
    utilisations = {"push": push_max / push_cap, "pull": pull_max / pull_cap, "buckling": buck_max, "stroke": stroke_u}
    for what, u in utilisations.items():   # NaN fails every comparison above: it must fail the size, by name
        if math.isnan(u):
            reasons.append(f"{what} utilisation is not a number (non-finite forces or lengths)")
    return SizeCheck(bore, rod, *utilisations.values(), tuple(reasons))


@dataclass(frozen=True)
class SizeChoice:
    """The smallest standard size that passes, and the next smaller one with why it fails (None: none
    smaller in the series, or nothing passes: `chosen` None and `next_smaller` the largest tried)."""

    name: str
    chosen: SizeCheck | None
    next_smaller: SizeCheck | None


def select_size(req: SizeRequirement, candidates=None) -> SizeChoice:
    """The first (smallest bore, then thinnest rod) standard (bore, rod) in mm that passes `check_size`."""
    candidates = standard_sizes() if candidates is None else candidates
    previous = None
    for bore_mm, rod_mm in candidates:
        c = check_size(bore_mm * 1e-3, rod_mm * 1e-3, req)
        if c.passed:
            return SizeChoice(req.name, c, previous)
        previous = c
    return SizeChoice(req.name, None, previous)
