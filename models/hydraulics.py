"""Hydraulic cylinders: length, speed, transmission (moment arm), rod force from joint torque,
capacity, chamber pressure, flow, rod buckling, standard sizes.

Conventions (docs/design.md): SI units; a rod force is positive when it pushes (extends the cylinder).

Kinematics. A cylinder `<name>` runs between the frames `<name>_base` and `<name>_rod`, on two
bodies joined by one joint j (the crane checks this). Its length l = |p_rod - p_base| depends on
q_j only, and its transmission is the row of the frame Jacobians

    J_l = dl/dq = u^T (J_rod - J_base),   u = (p_rod - p_base) / l,

whose only non-zero entry is the column of joint j: for a revolute joint with unit axis w through
the joint origin o_j the linear part of that column at a point p is w x (p - o_j), for a prismatic
joint it is w. `transmissions` evaluates exactly that column, batched over N states in the frame of
joint j's parent body (the inner product is frame-invariant), from the Pinocchio model's joint
placement, motion subspace and frame placements; `transmission_matrix` is the per-state reference
through `pinocchio.getFrameJacobian` (the tests check one against the other).

Forces. Each cylinder drives one joint, so tau_actuated = J_l^T F gives F_i = tau_j / J_l,ij
(virtual work, Poletaykin & Kolesnikov eq. 13). Capacity with the relief pressure p and the
cylinder efficiency eta: push eta p A1, pull eta p A2, A1 = pi D^2/4, A2 = pi (D^2 - d^2)/4.
The chamber pressure implied by a force: F / (eta A1) on the piston side pushing, -F / (eta A2)
on the rod side pulling. Flow into the cylinder: Q = A1 l' extending, A2 |l'| retracting.

Buckling of the rod (cylinder makers' practice, e.g. Bosch Rexroth RE 07100): buckling length
L_K = end factor x pin-to-pin length l, slenderness lambda = L_K / i = 4 L_K / d. Euler,
F_K = pi^2 E I / L_K^2 with I = pi d^4 / 64, and Tetmajer, F_K = (a - b lambda) pi d^2 / 4 (E335:
a = 335 MPa, b = 0.62 MPa; Roloff/Matek, Dubbel); the rule is the lower of the two (one rule for every
planner and the check, `models.limits.critical_force`). Allowed push force F_K / safety factor (3.5 by
default).

Every limit itself (force, buckling, flows, drive torque) is defined once in `models.limits`; the
functions here run it along states and collect what a report needs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .crane import Crane, joint_motion_axis
from .errors import LiftplanError
from .limits import SINGULAR_TRANSMISSION, Limits, allowed_push_force, critical_force, oil_flow

# ISO 3320 (fluid power cylinders: bore and rod diameters), mm
ISO_3320_BORES_MM = (8, 10, 12, 16, 20, 25, 32, 40, 50, 63, 80, 100, 125, 160, 200, 250, 320, 400, 500)
ISO_3320_RODS_MM = (4, 5, 6, 8, 10, 12, 14, 16, 18, 20, 22, 25, 28, 32, 36, 40, 45, 50, 56, 63, 70, 80, 90,
                    100, 110, 125, 140, 160, 180, 200, 220, 250, 280, 320, 360)
# nominal area ratios phi = A1 / A2 of ISO 7181 used for crane cylinders
AREA_RATIOS = (1.25, 1.4, 1.6, 2.0)



# ----------------------------------------------------------------------------------------------
# Areas, capacity, pressure, flow (vectorised: scalars or arrays broadcast)
# ----------------------------------------------------------------------------------------------

def check_cylinder_data(bore: float, rod: float, pressure: float | None = None, *, name: str = "cylinder",
                        file: str | None = None) -> None:
    """A bore and rod a cylinder can have (0 < rod < bore) and a positive pressure, else a LiftplanError."""
    if not (bore > 0 and math.isfinite(bore)):
        raise LiftplanError(f"{name}: bore {bore * 1e3:g} mm", file=file, key=f"{name}.bore_mm", valid="bore_mm > 0")
    if not (0 < rod < bore):
        raise LiftplanError(f"{name}: rod {rod * 1e3:g} mm is not smaller than the bore {bore * 1e3:g} mm", file=file,
                            key=f"{name}.rod_mm", valid="0 < rod_mm < bore_mm")
    if pressure is not None and not (pressure > 0 and math.isfinite(pressure)):
        raise LiftplanError(f"{name}: pressure {pressure / 1e5:g} bar", file=file, key="pressure_bar",
                            valid="a pressure above 0 bar")


def piston_area(bore):
    """A1 = pi D^2 / 4 (m^2)."""
    return np.pi * np.asarray(bore, float) ** 2 / 4


def annulus_area(bore, rod):
    """A2 = pi (D^2 - d^2) / 4 (m^2)."""
    return np.pi * (np.asarray(bore, float) ** 2 - np.asarray(rod, float) ** 2) / 4


def push_capacity(bore, pressure, efficiency=1.0):
    """Largest extending rod force eta p A1 (N)."""
    return efficiency * pressure * piston_area(bore)


def pull_capacity(bore, rod, pressure, efficiency=1.0):
    """Largest retracting rod force eta p A2 (N), as a positive number."""
    return efficiency * pressure * annulus_area(bore, rod)


def chamber_pressure(force, bore, rod, efficiency=1.0):
    """Pressure (Pa) the loaded chamber needs for a rod force: F / (eta A1) pushing, -F / (eta A2) pulling."""
    force = np.asarray(force, float)
    return np.where(force >= 0, force / (efficiency * piston_area(bore)),
                    -force / (efficiency * annulus_area(bore, rod)))


def cylinder_flow(speed, bore, rod):
    """Oil flow into the cylinder (m^3/s, >= 0) at extension speed l': A1 l' extending, A2 |l'| retracting."""
    return oil_flow(np.asarray(speed, float), piston_area(bore), annulus_area(bore, rod))


# ----------------------------------------------------------------------------------------------
# Buckling
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class RodMaterial:
    """Rod steel for the buckling check: Young's modulus and the Tetmajer line a - b lambda."""

    name: str = "E335 (St 60) class rod steel"
    youngs_modulus: float = 2.1e11      # Pa
    tetmajer_a: float = 335e6           # Pa
    tetmajer_b: float = 0.62e6          # Pa
    slenderness_limit: float = 89.0     # Euler from here up (proportional limit)


@dataclass(frozen=True)
class Buckling:
    """Buckling options: end factor (buckling length / pin-to-pin length; 1 for a cylinder pinned at both
    eyes, Euler case 2; 2 fixed-free; 0.7 fixed-pinned; 0.5 fixed-fixed), safety factor, rod material."""

    end_factor: float = 1.0
    safety_factor: float = 3.5
    material: RodMaterial = RodMaterial()

    def __post_init__(self):
        if not self.end_factor > 0:
            raise LiftplanError(f"buckling end factor {self.end_factor}", key="end_factor", valid="> 0 (0.5 .. 2)")
        if not self.safety_factor >= 1:
            raise LiftplanError(f"buckling safety factor {self.safety_factor}", key="safety_factor", valid=">= 1")


def slenderness(rod, length, end_factor: float = 1.0):
    """lambda = L_K / i with L_K = end_factor * length and i = sqrt(I / A) = d / 4 for a solid rod."""
    return 4 * end_factor * np.asarray(length, float) / np.asarray(rod, float)


def buckling_force(rod, length, buckling: Buckling = Buckling()):
    """Critical (not yet divided by the safety factor) buckling force F_K (N) of a solid rod of diameter
    `rod` at pin-to-pin length `length`: the lower of Euler and Tetmajer (`models.limits.critical_force`)."""
    rod, length = np.asarray(rod, float), np.asarray(length, float)
    return critical_force(rod, np.maximum(buckling.end_factor * length, 1e-12), buckling.material)


def allowed_push(rod, length, buckling: Buckling = Buckling()):
    """Largest push force the rod may carry against buckling: F_K / safety factor (N)."""
    return allowed_push_force(np.asarray(rod, float), np.asarray(length, float), buckling)


def buckling_options(crane: Crane, buckling=None) -> dict[str, Buckling]:
    """Buckling options per cylinder name: None = each cylinder's own end factor from the crane file
    (`buckling_end_factor`, 1 without one) and the default safety factor; one `Buckling` = for all; a dict
    name -> Buckling = those, the crane's own for the rest."""
    own = {c.name: Buckling(end_factor=getattr(c, "buckling_end_factor", 1.0) or 1.0) for c in crane.cylinders}
    if buckling is None:
        return dict(own)
    if isinstance(buckling, Buckling):
        return {name: buckling for name in own}
    unknown = set(buckling) - set(own)
    if unknown:
        raise LiftplanError(f"buckling options for unknown cylinders {', '.join(sorted(unknown))}", key="buckling",
                            valid=", ".join(own))
    return {**own, **buckling}


# ----------------------------------------------------------------------------------------------
# Kinematics: lengths and transmissions, batched
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _CylinderGeometry:
    """One cylinder reduced to its driven joint, in the frame of the joint's parent body.

    delta = rod - base = sign (p_moving - p_fixed). Revolute (unit axis w, moving point r in the joint
    frame, joint placement (R0, p0)): p_moving = R0 exp(w q) r + p0 = a cos q + b sin q + c0 with
    a = R0 (r - w (w.r)), b = R0 (w x r), c0 = R0 w (w.r) + p0; its Jacobian column is b cos q - a sin q
    (= R0 w x R0 exp(w q) r). With e = c0 - p_fixed, a.b = 0 and |a| = |b|:
        l^2 = |a|^2 + |e|^2 + 2 (a.e) cos q + 2 (b.e) sin q,   l dl/dq = (b.e) cos q - (a.e) sin q.
    Prismatic (axis d = R0 w): delta = sign (d q + e), l^2 = q^2 + 2 (d.e) q + |e|^2, l dl/dq = q + d.e.
    """

    joint_index: int
    revolute: bool
    k0: float      # revolute: |a|^2 + |e|^2; prismatic: |e|^2
    ka: float      # revolute: a.e;           prismatic: d.e
    kb: float      # revolute: b.e


def _geometry(crane: Crane) -> tuple[_CylinderGeometry, ...]:
    """Each cylinder reduced to its joint (made once per crane, into `CraneData.limits`)."""
    model = crane.model
    out = []
    for cyl in crane.cylinders:
        j = next(i for i in range(1, model.njoints) if model.joints[i].idx_q == cyl.joint_index)
        fb, fr = model.frames[cyl.base_frame], model.frames[cyl.rod_frame]
        if fr.parentJoint == j:
            moving, fixed = fr, fb
        elif fb.parentJoint == j:
            moving, fixed = fb, fr
        else:
            raise LiftplanError(f"cylinder '{cyl.name}': neither end is on the body of joint '{cyl.joint}'",
                                file=crane.source)
        if fixed.parentJoint != model.parents[j]:
            raise LiftplanError(f"cylinder '{cyl.name}' spans more than the joint '{cyl.joint}'", file=crane.source)
        revolute, w = joint_motion_axis(model, j)
        M0 = model.jointPlacements[j]
        R0, p0 = M0.rotation, M0.translation
        r, pf = moving.placement.translation, fixed.placement.translation
        if revolute:
            a = R0 @ (r - w * (w @ r))
            b = R0 @ np.cross(w, r)
            e = R0 @ (w * (w @ r)) + p0 - pf
            out.append(_CylinderGeometry(cyl.joint_index, True, float(a @ a + e @ e), float(a @ e), float(b @ e)))
        else:
            d = R0 @ w
            e = R0 @ r + p0 - pf
            out.append(_CylinderGeometry(cyl.joint_index, False, float(e @ e), float(d @ e), 0.0))
    return tuple(out)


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
class CylinderSizes:
    """Bore, rod, retracted length and stroke (m) per cylinder, aligned with crane.cylinders, plus the
    pressure (Pa) and efficiency they work at. `from_crane` takes them from the parameter file."""

    names: tuple[str, ...]
    bore: np.ndarray
    rod: np.ndarray
    retracted: np.ndarray
    stroke: np.ndarray
    pressure: float
    efficiency: float
    valve_flow: np.ndarray | None = None   # m^3/s each cylinder's valve section passes (inf: no own limit)

    @classmethod
    def from_crane(cls, crane: Crane, pressure: float | None = None,
                   overrides: dict[str, tuple[float, float]] | None = None) -> "CylinderSizes":
        """The crane's cylinders, optionally at another pressure or with (bore, rod) overrides by name."""
        overrides = overrides or {}
        cyls = crane.cylinders
        missing = [c.name for c in cyls if c.bore is None and c.name not in overrides]
        if missing:
            raise LiftplanError(f"cylinders {', '.join(missing)} have no hydraulic data (a bare URDF)",
                                file=crane.source, valid="a crane parameter file (.toml)")
        p = pressure if pressure is not None else (crane.system.pressure if crane.system else cyls[0].pressure)
        eff = crane.system.cylinder_efficiency if crane.system else cyls[0].efficiency
        bores, rods = [], []
        for c in cyls:
            b, r = overrides.get(c.name, (c.bore, c.rod))
            check_cylinder_data(b, r, p, name=f"cylinders.{c.name}", file=crane.source)
            bores.append(b)
            rods.append(r)
        return cls(tuple(c.name for c in cyls), np.array(bores), np.array(rods),
                   np.array([c.retracted_length for c in cyls], float), np.array([c.stroke for c in cyls], float),
                   float(p), float(eff),
                   np.array([getattr(c, "valve_flow", None) or np.inf for c in cyls], float))

    @property
    def push_capacity(self) -> np.ndarray:
        return push_capacity(self.bore, self.pressure, self.efficiency)

    @property
    def pull_capacity(self) -> np.ndarray:
        return pull_capacity(self.bore, self.rod, self.pressure, self.efficiency)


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
    with np.errstate(divide="ignore", invalid="ignore"):
        force = load_factor * T[:, idx] / np.where(singular, np.nan, J)
    F0 = np.where(singular, 0.0, force)
    pushing = F0 >= 0
    cap = np.where(pushing, limits.push, limits.pull)
    util = U[:, [col[f"{n}.force"] for n in sizes.names]]
    buck = U[:, [col[f"{n}.buckling"] for n in sizes.names]]
    # the loaded chamber's pressure: F / (eta A1) = (F / push capacity) p, likewise pulling
    pressure = util * sizes.pressure
    speed = J * V[:, idx]
    flows = parts["flows"]
    m = len(sizes.names)
    flow = np.stack(flows[:m], axis=1) if m else np.zeros((Q.shape[0], 0))
    stroke_pos = (L - sizes.retracted) / sizes.stroke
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
        p_drive = load_factor * np.abs(T[:, act.joint]) / (sizes.efficiency * act.area_out)
        driving = (T[:, act.joint] * V[:, act.joint] > 0) & (f > 0)
        pump_pressure = np.maximum(pump_pressure, np.where(driving, p_drive, 0.0))
    pump_flow_total = np.sum(flows, axis=0) if flows else np.zeros(Q.shape[0])
    valve = flow / (sizes.valve_flow if sizes.valve_flow is not None else np.inf)
    return CylinderLoads(sizes.names, T, L, J, speed, force, cap, util, pressure, flow, buck, stroke_pos, singular,
                         pump_flow_total, pump_pressure, pump_pressure * pump_flow_total, jt, valve,
                         tuple(col), U)


def cylinder_loads(crane: Crane, q, v, a, base=None, **options) -> CylinderLoads:
    """Cylinder loads along states (q, v, a) (N, n) with the base moving (None, BaseState or a BaseMotion of
    N samples): inverse dynamics (`models.dynamics.inverse_dynamics`), then `loads_from_torques`."""
    from .dynamics import inverse_dynamics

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


def pump_flow_per_path_speed(crane: Crane, q, dq_ds, *, sizes: CylinderSizes | None = None) -> np.ndarray:
    """Total pump flow (every cylinder and the slew drive) per unit path speed s' > 0 along a path q(s) (N,),
    so that the pump limit reads s' * c(s) <= pump flow."""
    Q, D = np.atleast_2d(np.asarray(q, float)), np.atleast_2d(np.asarray(dq_ds, float))
    limits = crane.default_data().limits if sizes is None else Limits.of(crane, sizes=sizes)
    return np.sum(limits.flows(Q, D), axis=0)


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
    allowed = allowed_push(rod, req.length, req.buckling)
    buck = np.maximum(F, 0.0) / allowed
    kb = int(np.argmax(buck)) if buck.size else 0
    buck_max = float(buck[kb]) if buck.size else 0.0
    lo, hi = req.length_range
    need_stroke = hi - lo
    dead = req.dead_length + req.dead_length_per_bore * bore
    # stroke utilisation: the travel the geometry needs over the stroke, and the closed length it must fit in
    stroke_u = max(need_stroke / req.stroke, (req.stroke + dead) / req.retracted if req.retracted > 0 else np.inf)
    reasons = []
    if push_max > push_cap:
        reasons.append(f"push {push_max / 1e3:.1f} kN > capacity {push_cap / 1e3:.1f} kN ({100 * push_max / push_cap:.0f} %)")
    if pull_max > pull_cap:
        reasons.append(f"pull {pull_max / 1e3:.1f} kN > capacity {pull_cap / 1e3:.1f} kN ({100 * pull_max / pull_cap:.0f} %)")
    if buck_max > 1.0:
        reasons.append(f"buckling: push {F[kb] / 1e3:.1f} kN at length {req.length[kb] * 1e3:.0f} mm > "
                       f"{float(allowed[kb]) / 1e3:.1f} kN allowed (F_K / {req.buckling.safety_factor:g}, "
                       f"{100 * buck_max:.0f} %)")
    if need_stroke > req.stroke * (1 + 1e-9):
        reasons.append(f"stroke {req.stroke * 1e3:.0f} mm < {need_stroke * 1e3:.0f} mm needed")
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
