"""Every actuator limit of the crane, defined once, for every planner and the check.

Each limit is a utilisation (<= 1 holds) written once below as an expression over an array namespace
`xp`: numpy for the numeric path (vectorised over N states, columns of arrays), CasADi for the symbolic
path (the optimal control problem). Both paths run the very same Python expressions, so a planner and the
check cannot disagree. Names are the one vocabulary of docs/design.md:

    <cylinder>.force     rod force F = tau_j / J_l (virtual work, Poletaykin & Kolesnikov eq. 13) within
                         [-eta p A2, eta p A1]
    <cylinder>.buckling  push F within min(Euler, Tetmajer) / safety factor at the actual pin-to-pin length
    <cylinder>.stroke    the length inside [retracted, retracted + stroke]
    <cylinder>.valve     the cylinder's inflow within its valve section's rated flow
    pump.flow            the oil of every cylinder and of the slew drive within the pump's flow
    <joint>.torque       a drive's torque (the slew: eta p D, D its oil per radian) within its capacity
    <joint>.speed        |q'_j| within the joint speed limit
    <joint>.position     q_j within the joint's range
    <cylinder>.force_rate  |dF/dt| of the rod force within min(F_capacity f, eta A p'_max) (issue 22; the
                         executable OCP plans with it, `force_rate_row`; the check reports it)

Every formula these limits rest on is here too, once: the capacities eta p A1 and eta p A2 and the push or
pull choice by the force's sign (`capacity_in_direction`), the rod force F = tau_j / J_l (`rod_force`), the
chamber pressure, buckling, the oil of either direction and the pump sum (`total_flow`), valve flows, the
drive's torque eta p D and pressure, stroke and joint-range positions, the oil column (chamber volumes,
stiffness, the mass a cylinder moves, its natural frequency) and the force-rate bound, and what "no limit"
is (`NO_LIMIT`, infinity: a solver that needs a finite bound says so where it converts). The areas and the cylinders'
geometry are data below this module (`models.cylinder`).

Buckling, one rule for everyone: F_K = min(pi^2 E I / L_K^2, (a - b min(lambda, lambda_0)) A),
lambda = 4 L_K / d, L_K = end factor x length, lambda_0 the limit slenderness (Euler and Tetmajer,
Roloff/Matek): Euler above lambda_0, the lower of the two below it. Continuous where the textbook switch
at lambda_0 jumps (for E335 between lambda 86 and 89 it takes Euler, up to 7 % lower), never above it.

Linear rows. The force rows are `gain(q) * tau_j <= capacity(q)` (toppra's canonical form, the OCP's
constraints); flows are `A_out max(r, 0) + A_in max(-r, 0)` with the actuator rate r = J_l q'_j for a
cylinder (A1, A2) and r = q'_slew for the slew drive (D, D).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import erfc as _erfc

from .cylinder import (DEFAULT_BULK_MODULUS, DEFAULT_HOSE_VOLUME, CylinderSizes, annulus_area, buckling_options,
                       cylinder_geometry, cylinder_length_transmission, piston_area)
from .errors import LiftplanError

__all__ = ["NO_LIMIT", "BINDING", "SINGULAR_TRANSMISSION", "NUMERIC", "SYMBOLIC", "Limits", "ForceRow", "Actuator",
           "push_capacity", "pull_capacity", "capacity_in_direction", "rod_force", "chamber_pressure",
           "slenderness", "euler_force", "tetmajer_force", "critical_force", "allowed_push_force", "oil_flow",
           "total_flow", "drive_torque_capacity", "drive_pressure", "joint_speed_limit", "stroke_position",
           "range_utilisation", "chamber_volumes", "oil_stiffness", "moved_mass", "natural_frequency",
           "force_rate_limit", "force_rate_row", "force_rate_jump_row", "RING_SHARE",
           "cylinder_length_transmission"]

SINGULAR_TRANSMISSION = 1e-3   # |dl/dq| below this (m/rad or m/m): no leverage, the rod force is undefined
NO_LIMIT = math.inf           # a speed, flow or range that is not limited
BINDING = 0.98                 # a limit used to this share or more binds (plan.json's limits_active, reports)


class _Numpy:
    """The numeric namespace: numpy, vectorised over states."""
    sqrt, cos, sin, fmin, fmax, fabs = np.sqrt, np.cos, np.sin, np.minimum, np.maximum, np.abs
    where = staticmethod(np.where)     # an array function, bound as a method otherwise
    symbolic = False
    inf = math.inf

    @staticmethod
    def column(q, j):
        return q[..., j]

    @staticmethod
    def stack(items):
        return np.stack(np.broadcast_arrays(*items), axis=-1)


class _Casadi:
    """The symbolic namespace: CasADi expressions of one state."""
    symbolic = True

    def __init__(self):
        import casadi as ca
        self.ca = ca
        self.sqrt, self.cos, self.sin, self.fmin, self.fmax, self.fabs = ca.sqrt, ca.cos, ca.sin, ca.fmin, ca.fmax, ca.fabs
        self.where, self.inf = ca.if_else, ca.inf

    @staticmethod
    def column(q, j):
        return q[j]

    def stack(self, items):
        return self.ca.vertcat(*items)


NUMERIC = _Numpy()
SYMBOLIC = _Casadi()


# ----------------------------------------------------------------------------------------------
# the expressions (one definition each)
# ----------------------------------------------------------------------------------------------

def factored_load(load, load_factor):
    """An actuator load (joint torque, rod force, drive torque) as the limits compare it with its capacity: times
    the lift's load factor (`models.factors`; 1 without one)."""
    return load_factor * load


def push_capacity(bore, pressure, efficiency=1.0):
    """Largest extending rod force eta p A1 (N)."""
    return efficiency * pressure * piston_area(bore)


def pull_capacity(bore, rod, pressure, efficiency=1.0):
    """Largest retracting rod force eta p A2 (N), as a positive number."""
    return efficiency * pressure * annulus_area(bore, rod)


def capacity_in_direction(force, push, pull, xp=NUMERIC):
    """The capacity a rod force meets: the push capacity where it pushes (F >= 0), the pull one where it pulls."""
    return xp.where(force >= 0, push, pull)


def rod_force(tau_joint, transmission):
    """F = tau_j / J_l, J_l = dl/dq_j (virtual work: tau_actuated = J_l^T F, Poletaykin & Kolesnikov eq. 13)."""
    return tau_joint / transmission


def chamber_pressure(force, bore, rod, efficiency=1.0, xp=NUMERIC):
    """Pressure (Pa) of the loaded chamber for a rod force: F / (eta A1) pushing, -F / (eta A2) pulling."""
    return xp.fabs(force) / capacity_in_direction(force, efficiency * piston_area(bore),
                                                  efficiency * annulus_area(bore, rod), xp)


def slenderness(rod, L_K):
    """lambda = L_K / i with i = sqrt(I / A) = d / 4 for a solid rod of diameter d."""
    return 4 * L_K / rod


def euler_force(rod, L_K, youngs_modulus):
    """Euler's critical force pi^2 E I / L_K^2 of a solid rod, I = pi d^4 / 64."""
    return math.pi ** 2 * youngs_modulus * (math.pi * rod ** 4 / 64) / L_K ** 2


def tetmajer_force(rod, L_K, a, b, slenderness_limit, xp=NUMERIC):
    """Tetmajer's critical force (a - b lambda) pi d^2 / 4, held at its value at the limit slenderness
    beyond it (where Euler is the lower one anyway)."""
    lam = xp.fmin(slenderness(rod, L_K), slenderness_limit)
    return (a - b * lam) * math.pi * rod ** 2 / 4


def critical_force(rod, L_K, material, xp=NUMERIC):
    """The one buckling rule: F_K = min(Euler, Tetmajer) at buckling length L_K (module docstring): Euler
    above the limit slenderness, the lower of the two below it; continuous everywhere."""
    return xp.fmin(euler_force(rod, L_K, material.youngs_modulus),
                   tetmajer_force(rod, L_K, material.tetmajer_a, material.tetmajer_b, material.slenderness_limit, xp))


def allowed_push_force(rod, length, buckling, xp=NUMERIC):
    """Push the rod may carry at pin-to-pin `length`: F_K(end factor x length) / safety factor (N)."""
    L_K = xp.fmax(buckling.end_factor * length, 1e-12)
    return critical_force(rod, L_K, buckling.material, xp) / buckling.safety_factor


def oil_flow(rate, area_out, area_in, xp=NUMERIC, positive_part=None):
    """Oil an actuator takes at rate r: A_out r extending (piston side, or the slew's D), A_in |r| retracting,
    written A_out e + A_in (e - r) with e = max(r, 0). An optimiser may pass its own variable e >= max(r, 0)
    as `positive_part`: the same expression, exact where e = max(r, 0) and never below the oil elsewhere."""
    e = xp.fmax(rate, 0.0) if positive_part is None else positive_part
    return area_out * e + area_in * (e - rate)


def total_flow(flows):
    """The pump's flow: the sum of every oil consumer's flow (cylinders and drives at once)."""
    total = flows[0]
    for f in flows[1:]:
        total = total + f
    return total


def drive_torque_capacity(efficiency, pressure, displacement):
    """A hydraulic drive's largest torque eta p D (N m), D its oil per radian (m^3/rad)."""
    return efficiency * pressure * displacement


def drive_pressure(torque, efficiency, displacement, xp=NUMERIC):
    """The pressure a drive needs for a torque: |tau| / (eta D) (Pa)."""
    return xp.fabs(torque) / (efficiency * displacement)


def joint_speed_limit(velocity_limit):
    """Each joint's speed limit from the crane's velocity limits (rad/s or m/s); 0 (a URDF's "none"): NO_LIMIT."""
    velocity_limit = np.asarray(velocity_limit, float)
    return np.where(velocity_limit > 0, velocity_limit, NO_LIMIT)


def stroke_position(length, retracted, stroke):
    """Where a cylinder of pin-to-pin `length` stands in its stroke: 0 retracted, 1 extended."""
    return (length - retracted) / stroke


def range_utilisation(position, xp=NUMERIC):
    """|2 x - 1| of a position x in a range (0 and 1 its ends): the stroke's and a joint range's use."""
    return xp.fabs(2 * position - 1)


# --- the oil column (issue 22) -----------------------------------------------------------------

def chamber_volumes(length, retracted, stroke, a1, a2, hose_piston, hose_rod):
    """Oil volumes (m^3) of the piston and the rod chamber, each with its hose, at pin-to-pin `length`:
    V1 = A1 (l - l_r) + V_h1, V2 = A2 (l_r + s - l) + V_h2, l_r the retracted length, s the stroke.
    Assumption: the piston stands at the cylinder's bottom at l_r and at the rod-side stop at l_r + s, so a
    chamber's oil in the barrel is its area times the travel from its own end; the dead volume at each end
    (ports, cushions) is counted in that side's hose volume."""
    return a1 * (length - retracted) + hose_piston, a2 * (retracted + stroke - length) + hose_rod


def oil_stiffness(bulk_modulus, a1, a2, v1, v2):
    """The oil column's stiffness at the rod (N/m): k = beta (A1^2 / V1 + A2^2 / V2), the two chambers'
    hydraulic springs in parallel with the valve closed (Merritt, Hydraulic Control Systems, 1967; issue 22)."""
    return bulk_modulus * (a1 * a1 / v1 + a2 * a2 / v2)


def moved_mass(joint_inertia, transmission):
    """The mass a cylinder moves, seen at its rod (kg): m = M_jj / J_l^2, M_jj the mass matrix's entry of the
    joint j it drives (Pinocchio's crba), J_l = dl/dq_j: the kinetic energy M_jj q'_j^2 / 2 = m l'^2 / 2 with
    l' = J_l q'_j, the other joints held (their cylinders rigid)."""
    return joint_inertia / (transmission * transmission)


def natural_frequency(stiffness, mass, xp=NUMERIC):
    """The oil column's natural frequency f = sqrt(k / m) / (2 pi) (Hz)."""
    return xp.sqrt(stiffness / mass) / (2 * math.pi)


def force_rate_limit(force, push, pull, frequency, rate_push, rate_pull, xp=NUMERIC):
    """The fastest change of a rod force an executable plan may ask (N/s): the lower of the oil column's bound,
    the capacity in the force's direction within one period (F_capacity f: a force change shorter than one
    period excites the column, which overshoots by up to the change, issue 22), and a user's pressure-rate
    limit (its force rate eta A p'_max, `push_capacity` / `pull_capacity` at the pressure rate; inf: none)."""
    return xp.fmin(capacity_in_direction(force, push, pull, xp) * frequency,
                   capacity_in_direction(force, rate_push, rate_pull, xp))


def force_rate_row(rate, bound):
    """The force-rate row of an executable plan: the rod force's rate dF/dt over its bound (`force_rate_limit`),
    held within [-1, 1] (a two-sided row: smooth where |dF/dt| is not); its magnitude is the utilisation of
    `<cylinder>.force_rate`."""
    return rate / bound


RING_SHARE = 0.01    # the oil column's ring an executable plan's force-rate jump may leave, of the capacity


def force_rate_jump_row(jump, capacity, frequency, ring_share=RING_SHARE):
    """The row of a jump of the rod force's rate (N/s, where a plan's jerk changes at one instant): an undamped
    oil column of natural frequency f, driven by a force whose rate jumps by dR, rings on with amplitude
    dR / (2 pi f) (the jump of F_r' in F'' + w^2 F = w^2 F_r, `models.compliance`); the row holds that ring
    within `ring_share` of the capacity: dR / (2 pi f ring_share capacity) within [-1, 1]."""
    return jump / (2 * math.pi * frequency * ring_share * capacity)


# the hanging load's residual swing (`load.swing`, issue 21): the free swing a plan leaves after set-down, every
# pin's angle from hanging still and its rate, within these (a grapple placed still: 0.5 deg, and the rate of
# that amplitude at a pendulum of about 2 s, 2 pi / 2.1 s x 0.5 deg ~ 1.5 deg/s)
RESIDUAL_SWING_ANGLE = math.radians(0.5)     # rad
RESIDUAL_SWING_RATE = math.radians(1.5)      # rad/s


def residual_swing_use(angle, rate, angle_bound=RESIDUAL_SWING_ANGLE, rate_bound=RESIDUAL_SWING_RATE) -> float:
    """The utilisation of `load.swing`: the residual swing's largest share of its bounds, max(|angle| /
    angle_bound, |rate| / rate_bound) over the pins (angle, rate per pin: rad, rad/s). The OCP that sets the
    load down still holds the same bounds through the swing's energy (`planner.ocp.SwingOCP`)."""
    return float(max(np.max(np.abs(angle)) / angle_bound, np.max(np.abs(rate)) / rate_bound))


# ----------------------------------------------------------------------------------------------
# the crane's limits
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ForceRow:
    """One force row gain(q) tau_joint <= capacity(q); `cylinder` indexes Limits.cylinders (None: a drive)."""

    name: str
    joint: int
    cylinder: int | None
    sign: float      # +1 push / positive torque, -1 pull / negative torque
    kind: str        # "push", "pull", "buckling", "torque"


@dataclass(frozen=True)
class Actuator:
    """An oil consumer: a cylinder (rate J_l q'_j, areas A1, A2) or a hydraulic drive (rate q'_j, D, D)."""

    name: str
    joint: int
    cylinder: int | None
    area_out: float
    area_in: float
    valve_flow: float          # inf: no valve rating of its own


class Limits:
    """Every limit of one crane with given sizes (immutable). Built by `Limits.of(crane, ...)`; the crane's own
    is `crane.make_data().limits`. Numeric methods take q, v, tau of shape (N, n) or (n,)."""

    def __init__(self, crane, sizes, buckling: dict, pump_flow: float, slew=None, load_factor: float = 1.0):
        self.crane = crane
        self.sizes = sizes
        self.load_factor = float(load_factor)
        names = [c.name for c in crane.cylinders] if sizes is None else list(sizes.names)
        self.cylinder_names = tuple(names)
        own = getattr(crane._local, "data", None)      # reuse the geometry of this thread's own limits, if built
        own = own._limits if own is not None else None
        self.geometry = own.geometry if own is not None else (cylinder_geometry(crane) if crane.cylinders else ())
        self.joints = np.array([c.joint_index for c in crane.cylinders], int)
        self.pump_flow = float(pump_flow)
        self.buckling = tuple(buckling[n] for n in names) if sizes is not None else ()
        if sizes is not None:
            a1, a2 = piston_area(sizes.bore), annulus_area(sizes.bore, sizes.rod)
            self.push = push_capacity(sizes.bore, sizes.pressure, sizes.efficiency)
            self.pull = pull_capacity(sizes.bore, sizes.rod, sizes.pressure, sizes.efficiency)
            self.area_out, self.area_in = a1, a2
            m = len(sizes.names)
            given = lambda x, default: np.asarray(x, float) if x is not None else np.full(m, default)
            self.bulk_modulus = given(sizes.bulk_modulus, DEFAULT_BULK_MODULUS)
            self.hose_volume_piston = given(sizes.hose_volume_piston, DEFAULT_HOSE_VOLUME)
            self.hose_volume_rod = given(sizes.hose_volume_rod, DEFAULT_HOSE_VOLUME)
            pressure_rate = given(sizes.pressure_rate, NO_LIMIT)
            self.push_rate = push_capacity(sizes.bore, pressure_rate, sizes.efficiency)
            self.pull_rate = pull_capacity(sizes.bore, sizes.rod, pressure_rate, sizes.efficiency)
        rows, actuators = [], []
        for i, name in enumerate(self.cylinder_names):
            j = int(self.joints[i])
            if sizes is None:
                continue
            rows += [ForceRow(f"{name}.force", j, i, 1.0, "push"), ForceRow(f"{name}.force", j, i, -1.0, "pull"),
                     ForceRow(f"{name}.buckling", j, i, 1.0, "buckling")]
            actuators.append(Actuator(name, j, i, float(a1[i]), float(a2[i]),
                                      float(sizes.valve_flow[i]) if sizes.valve_flow is not None else NO_LIMIT))
        # drives on the joints no cylinder moves: the hydraulic slew (torque eta p D, oil D per radian), or a
        # joint effort limit (a URDF without hydraulics)
        driven = set(int(j) for j in self.joints) if sizes is not None else set()   # bare URDF: its efforts
        self.drive_capacity = {}
        self.slew = slew if slew is not None else getattr(crane, "slew", None)
        for j, joint in enumerate(crane.joint_names):
            if j in driven:
                continue
            if self.slew is not None and self.slew.joint_index == j:
                capacity = self.slew.torque_capacity
                actuators.append(Actuator(joint, j, None, self.slew.displacement, self.slew.displacement, NO_LIMIT))
            elif crane.effort_limit[j] > 0:   # a URDF's effort limit
                capacity = float(crane.effort_limit[j])
            else:
                continue
            self.drive_capacity[j] = capacity
            rows += [ForceRow(f"{joint}.torque", j, None, 1.0, "torque"),
                     ForceRow(f"{joint}.torque", j, None, -1.0, "torque")]
        self.rows = tuple(rows)
        self.actuators = tuple(actuators)
        self.speed_limit = joint_speed_limit(crane.velocity_limit)

    # --- construction ------------------------------------------------------------------------
    @classmethod
    def of(cls, crane, *, sizes=None, buckling=None, pressure: float | None = None, pump_flow: float | None = None,
           slew=None, load_factor: float | None = None) -> "Limits":
        """The limits of `crane` with its own sizes, or other cylinder sizes / pressure / pump flow / slew drive;
        load_factor None: the crane's own (`Crane.load_factor`)."""
        if load_factor is None:
            load_factor = getattr(crane, "load_factor", 1.0)
        hydraulic = bool(crane.cylinders) and all(c.bore is not None for c in crane.cylinders)
        if sizes is None and (hydraulic or pressure is not None):
            sizes = CylinderSizes.from_crane(crane, pressure=pressure) if crane.cylinders else None
        if pump_flow is None:
            pump_flow = crane.system.pump_flow if crane.system is not None else NO_LIMIT
        if slew is None and getattr(crane, "slew", None) is not None and pressure is not None:
            slew = crane.slew.at_pressure(pressure)
        return cls(crane, sizes, buckling_options(crane, buckling) if crane.cylinders else {}, pump_flow, slew,
                   load_factor)

    # --- kinematics --------------------------------------------------------------------------
    def kinematics(self, q, xp=NUMERIC):
        """Cylinder lengths and transmissions dl/dq_joint: (N, m) arrays, or CasADi vectors."""
        pairs = [cylinder_length_transmission(g, xp.column(q, g.joint_index), xp) for g in self.geometry]
        if not pairs:
            empty = np.zeros(np.shape(q)[:-1] + (0,))
            return (empty, empty) if not xp.symbolic else (xp.ca.SX(0, 1), xp.ca.SX(0, 1))
        return xp.stack([p[0] for p in pairs]), xp.stack([p[1] for p in pairs])

    # --- force rows ------------------------------------------------------------------------
    def force_rows(self, q, xp=NUMERIC, lengths=None, transmissions=None):
        """(gain, capacity) per row of `rows`, gain * tau_joint <= capacity; each (N,) or a CasADi scalar.
        The gain of a cylinder row is +-1/J_l (undefined where |J_l| < SINGULAR_TRANSMISSION; the numeric
        path gives inf there), of a drive row +-1, each `factored_load` (times the load factor)."""
        L, J = (lengths, transmissions) if lengths is not None else self.kinematics(q, xp)
        out = []
        for row in self.rows:
            if row.cylinder is None:
                gain, cap = row.sign, self.drive_capacity[row.joint]
            else:
                i = row.cylinder
                Ji = xp.column(J, i)
                if xp.symbolic:
                    gain = row.sign * rod_force(1.0, Ji)
                else:
                    with np.errstate(divide="ignore"):
                        gain = row.sign * rod_force(1.0, np.where(np.abs(Ji) < SINGULAR_TRANSMISSION, 0.0, Ji))
                if row.kind == "push":
                    cap = float(self.push[i])
                elif row.kind == "pull":
                    cap = float(self.pull[i])
                else:
                    cap = allowed_push_force(float(self.sizes.rod[i]), xp.column(L, i), self.buckling[i], xp)
            out.append((factored_load(gain, self.load_factor), cap))
        return out

    # --- flows ----------------------------------------------------------------------------
    def rates(self, q, v, xp=NUMERIC, transmissions=None):
        """Per actuator: the rate r (cylinder l' = J_l q'_j, m/s; drive q'_j, rad/s)."""
        J = transmissions if transmissions is not None else self.kinematics(q, xp)[1]
        out = []
        for act in self.actuators:
            vj = xp.column(v, act.joint)
            out.append(vj if act.cylinder is None else xp.column(J, act.cylinder) * vj)
        return out

    def flows(self, q, v, xp=NUMERIC, transmissions=None):
        """Per actuator: the oil it takes (m^3/s) at velocity v (`oil_flow`)."""
        return self.actuator_flows(self.rates(q, v, xp, transmissions), xp)

    def actuator_flows(self, rates, xp=NUMERIC, positive_parts=None):
        """Per actuator: the oil it takes at its rate (`oil_flow`); positive_parts: an optimiser's own
        e_k >= max(r_k, 0) per actuator (`oil_flow`)."""
        parts = positive_parts if positive_parts is not None else [None] * len(self.actuators)
        return [oil_flow(r, a.area_out, a.area_in, xp, e) for r, a, e in zip(rates, self.actuators, parts)]

    def flow_rows(self, flows) -> list[tuple[str, object, float]]:
        """(name, flow, capacity) of every flow limit, in the order of `names()`: each actuator's valve
        (where it has a rating), then the pump (the sum of every actuator's oil, `total_flow`). `flows`:
        per actuator, as `actuator_flows` gives them (numeric or symbolic)."""
        rows = [(f"{a.name}.valve", f, a.valve_flow) for a, f in zip(self.actuators, flows) if math.isfinite(a.valve_flow)]
        if self.actuators:
            rows.append(("pump.flow", total_flow(flows), self.pump_flow))
        return rows

    def rod_forces(self, q, tau, xp=NUMERIC, transmissions=None):
        """Per cylinder the rod force F = tau_j / J_l (`rod_force`; + push): an (N, m) array, NaN where the
        cylinder has no leverage, or a CasADi vector."""
        J = transmissions if transmissions is not None else self.kinematics(q, xp)[1]
        forces = []
        for i, j in enumerate(self.joints):
            Ji = xp.column(J, i)
            if not xp.symbolic:
                Ji = np.where(np.abs(Ji) < SINGULAR_TRANSMISSION, np.nan, Ji)
            forces.append(rod_force(xp.column(tau, int(j)), Ji))
        if xp.symbolic:
            return xp.stack(forces) if forces else xp.ca.SX(0, 1)
        return np.stack(forces, axis=-1) if forces else np.zeros(np.shape(tau)[:-1] + (0,))

    # --- the oil column (issue 22) ------------------------------------------------------------
    def oil_column(self, lengths, transmissions, joint_inertia, xp=NUMERIC):
        """Per cylinder (stiffness N/m, moved mass kg, natural frequency Hz) at lengths and transmissions (N, m)
        (`kinematics`) and the joint inertias M_jj (N, n) (the mass matrix's diagonal, the caller's: crba,
        or a symbolic expression): (N, m) arrays, or lists of CasADi expressions."""
        ks, ms, fs = [], [], []
        for i, j in enumerate(self.joints):
            s = self.sizes
            v1, v2 = chamber_volumes(xp.column(lengths, i), float(s.retracted[i]), float(s.stroke[i]),
                                     float(self.area_out[i]), float(self.area_in[i]),
                                     float(self.hose_volume_piston[i]), float(self.hose_volume_rod[i]))
            k = oil_stiffness(float(self.bulk_modulus[i]), float(self.area_out[i]), float(self.area_in[i]), v1, v2)
            m = moved_mass(xp.column(joint_inertia, int(j)), xp.column(transmissions, i))
            ks.append(k)
            ms.append(m)
            fs.append(natural_frequency(k, m, xp))
        if xp.symbolic:
            return ks, ms, fs
        shape = np.shape(lengths)
        return tuple(np.stack(x, axis=-1) if x else np.zeros(shape) for x in (ks, ms, fs))

    def force_rate_bounds(self, force, frequency, xp=NUMERIC):
        """Per cylinder the force-rate bound (N/s, `force_rate_limit`) at rod forces and natural frequencies
        (N, m): an (N, m) array, or a list of CasADi expressions."""
        out = [force_rate_limit(xp.column(force, i), float(self.push[i]), float(self.pull[i]),
                                xp.column(frequency, i), float(self.push_rate[i]), float(self.pull_rate[i]), xp)
               for i in range(len(self.joints))]
        if xp.symbolic:
            return out
        return np.stack(out, axis=-1) if out else np.zeros(np.shape(force))

    def force_rate_rows(self, force, rate, frequency, xp=NUMERIC, either_direction: bool = False):
        """Per cylinder the force-rate row (`force_rate_row`, within [-1, 1] holds) at rod forces, their rates
        (N/s) and the oil column's natural frequencies (N, m) (`oil_column`): an (N, m) array, or a list of
        CasADi expressions. either_direction: the bound of the weaker direction (the lower of the two
        `force_rate_limit`s, pushing and pulling) whatever the force's sign: never above the bound, and continuous
        where the force changes sign (an optimiser's row; `force` is then not read)."""
        if either_direction:
            ones = xp.ca.DM.ones(len(self.joints)) if xp.symbolic else np.ones(np.shape(rate))
            bounds = self.force_rate_bounds(ones, frequency, xp)
            pulls = self.force_rate_bounds(-ones, frequency, xp)
            bounds = ([xp.fmin(b, c) for b, c in zip(bounds, pulls)] if xp.symbolic else np.minimum(bounds, pulls))
        else:
            bounds = self.force_rate_bounds(force, frequency, xp)
        out = [force_rate_row(xp.column(rate, i), bounds[i] if xp.symbolic else bounds[..., i])
               for i in range(len(self.joints))]
        if xp.symbolic:
            return out
        return np.stack(out, axis=-1) if out else np.zeros(np.shape(rate))

    def force_rate_jump_rows(self, jump, frequency, xp=NUMERIC, ring_share: float = RING_SHARE):
        """Per cylinder the row of a jump of its force's rate (`force_rate_jump_row`, within [-1, 1] holds) at
        jumps (N/s) and natural frequencies (N, m), against the weaker direction's capacity (the ring swings both
        ways): an (N, m) array, or a list of CasADi expressions."""
        out = [force_rate_jump_row(xp.column(jump, i), float(min(self.push[i], self.pull[i])), xp.column(frequency, i),
                                   ring_share) for i in range(len(self.joints))]
        if xp.symbolic:
            return out
        return np.stack(out, axis=-1) if out else np.zeros(np.shape(jump))

    # --- every limit ----------------------------------------------------------------------
    def names(self) -> list[str]:
        """The limit names in the order of `utilisation`'s columns."""
        out = []
        for name in self.cylinder_names if self.sizes is not None else ():
            out += [f"{name}.force", f"{name}.buckling", f"{name}.stroke"]
        out += [f"{a.name}.valve" for a in self.actuators if math.isfinite(a.valve_flow)]
        if self.actuators:
            out.append("pump.flow")
        out += [f"{self.crane.joint_names[j]}.torque" for j in self.drive_capacity]
        out += [f"{name}.speed" for name in self.crane.joint_names]
        out += [f"{name}.position" for name in self.crane.joint_names]
        return out

    def utilisation(self, q, v, tau, xp=NUMERIC, parts: dict | None = None):
        """Every limit's utilisation (<= 1 holds) in the order of `names()`: (N, k) numeric, or a CasADi
        vector. Force and torque: the larger of the two directions; stroke and position: |2 x - 1| over the
        range, x the position in it (0..1)."""
        L, J = self.kinematics(q, xp)
        rows = self.force_rows(q, xp, L, J)
        use = [gain * xp.column(tau, row.joint) / cap for row, (gain, cap) in zip(self.rows, rows)]
        by_name: dict[str, list] = {}
        for row, u in zip(self.rows, use):
            by_name.setdefault(row.name, []).append(u)
        cols = []
        flows = self.flows(q, v, xp, J)
        for i, name in enumerate(self.cylinder_names if self.sizes is not None else ()):
            cols.append(xp.fmax(*by_name[f"{name}.force"]))
            cols.append(xp.fmax(by_name[f"{name}.buckling"][0], 0.0))
            pos = stroke_position(xp.column(L, i), float(self.sizes.retracted[i]), float(self.sizes.stroke[i]))
            cols.append(range_utilisation(pos, xp))
        for _, flow, capacity in self.flow_rows(flows):
            cols.append(flow / capacity)
        for j in self.drive_capacity:
            cols.append(xp.fmax(*by_name[f"{self.crane.joint_names[j]}.torque"]))
        for j in range(self.crane.nq):
            cols.append(xp.fabs(xp.column(v, j)) / float(self.speed_limit[j]))
        lo, hi = self.crane.lower, self.crane.upper
        for j in range(self.crane.nq):
            if math.isfinite(lo[j]) and math.isfinite(hi[j]):
                cols.append(range_utilisation((xp.column(q, j) - float(lo[j])) / float(hi[j] - lo[j]), xp))
            else:
                cols.append(0 * xp.column(q, j))
        if xp.symbolic:
            return xp.stack(cols)
        out = np.empty(np.shape(q)[:-1] + (len(cols),))
        for k, c in enumerate(cols):      # one array filled in place: no stack of 24 columns
            out[..., k] = c
        if parts is not None:
            parts.update(lengths=L, transmissions=J, flows=flows)
        return out

    def evaluate(self, q, v, tau, parts: dict | None = None) -> np.ndarray:
        """Numeric utilisation of every limit (N, k) (or (k,)), inf where a cylinder has no leverage. parts: a
        dict to receive the lengths, transmissions and actuator flows computed on the way."""
        Q, V, T = (np.asarray(x, float) for x in (q, v, tau))
        parts = {} if parts is None else parts
        with np.errstate(invalid="ignore"):
            U = self.utilisation(Q, V, T, parts=parts)
        if self.sizes is not None and self.geometry:
            singular = np.abs(parts["transmissions"]) < SINGULAR_TRANSMISSION
            if singular.any():
                names = self.names()
                for i, name in enumerate(self.cylinder_names):
                    for col in (names.index(f"{name}.force"), names.index(f"{name}.buckling")):
                        U[..., col] = np.where(singular[..., i], np.inf, U[..., col])
        return U

    def symbolic(self):
        """casadi.Function u = limits(q, v, tau), u in the order of `names()` (the same expressions)."""
        import casadi as ca

        n = self.crane.nq
        q, v, tau = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("tau", n)
        return ca.Function("limits", [q, v, tau], [self.utilisation(q, v, tau, SYMBOLIC)], ["q", "v", "tau"],
                           ["utilisation"])

    def torque_bounds(self, q, xp=NUMERIC):
        """Per-state bounds lower <= tau <= upper (N, n) of the joint torques the actuators allow (every force
        row tau_j <= cap / gain or >= cap / gain, by the gain's sign); unbounded joints +-inf. Symbolic:
        two CasADi vectors of one state."""
        Q = q if xp.symbolic else np.atleast_2d(np.asarray(q, float))
        n = self.crane.nq
        lower, upper = [-xp.inf] * n, [xp.inf] * n
        with np.errstate(divide="ignore", invalid="ignore"):
            for row, (gain, cap) in zip(self.rows, self.force_rows(Q, xp)):
                bound = cap / gain        # gain 0 (no leverage, numeric path): neither side bounded
                j = row.joint
                upper[j] = xp.fmin(upper[j], xp.where(gain > 0, bound, xp.inf))
                lower[j] = xp.fmax(lower[j], xp.where(gain < 0, bound, -xp.inf))
        if xp.symbolic:
            return xp.stack(lower), xp.stack(upper)
        lower, upper = (np.broadcast_to(xp.stack(x), Q.shape).copy() for x in (lower, upper))
        return (lower[0], upper[0]) if np.ndim(q) == 1 else (lower, upper)

    def check_leverage(self, q, where: str = "", transmissions=None) -> None:
        """A LiftplanError naming the first cylinder without leverage at states q (N, n) (transmissions: their
        `kinematics`, when the caller has them)."""
        if not self.geometry:
            return
        J = np.atleast_2d(transmissions if transmissions is not None else self.kinematics(np.atleast_2d(q))[1])
        bad = np.abs(J) < SINGULAR_TRANSMISSION
        if bad.any():
            i, k = (int(x) for x in np.argwhere(bad)[0])
            raise LiftplanError(f"cylinder '{self.cylinder_names[k]}' has no leverage (dl/dq = {J[i, k]:.2e}) at "
                                f"q = {np.round(np.atleast_2d(q)[i], 4).tolist()}{where}: the path passes a singular pose",
                                valid=f"poses where |dl/dq| >= {SINGULAR_TRANSMISSION:g}")


# ==============================================================================================
# Probabilistic load rows (issue 20), one definition each, numeric and symbolic through `xp`
# ----------------------------------------------------------------------------------------------
# A force row gain(q) tau_j <= capacity(q) at a crane state carries a sea part: the joint torque is
# affine in the base's effective gravity, angular acceleration and (through the Coriolis terms at the
# crane's own joint velocities) angular velocity, so the row's sea part is Y(t) = w(t) . X(t), X the
# base's first-order channels at the pedestal (a zero-mean stationary Gaussian vector process, its
# spectral moment matrices from `models.seakeeping.row_statistics`) and w the row's weights,
# gain(q) dtau_j / dX_k. Below: Y's variance, its zero up-crossing rate, the Rice intensity of its
# up-crossings through the row's margin b(t) = capacity - mean load (a barrier moving with the planned
# state), the probability of exceeding it at least once over an exposure, and the spending of a stated
# probability over the rows. These rows live in this section alone (merge aid: nothing above changed).
# ==============================================================================================

def sea_row_weights(rows, gains, sensitivities, coriolis=None, xp=NUMERIC):
    """Each force row's weights on the nine load channels (`models.seakeeping.row_statistics.LOAD_CHANNELS`):
    w_r = gain_r (S_0, ..., S_5, C_0, C_1, C_2)[joint_r], S_k = dtau / d(g_eff, alpha)_k the planners' torque
    sensitivities (`planner.timing.path_terms`; six arrays (N, n), or CasADi vectors) and C_i the Coriolis torque
    per unit base angular velocity at the state's joint velocities (`planner.timing.rotation_terms`' last three;
    None: a state at rest). ``rows`` `Limits.rows`, ``gains`` their gains (`Limits.force_rows`). One (N, 9)
    array (a CasADi 9-vector) per row."""
    channels = list(sensitivities) + (list(coriolis) if coriolis is not None else [0.0 * sensitivities[0]] * 3)
    if len(channels) != 9:
        raise LiftplanError(f"{len(sensitivities)} sensitivities and {len(channels) - len(sensitivities)} Coriolis "
                            "terms", key="sensitivities", valid="six sensitivities and three (or no) Coriolis terms")
    return [xp.stack([gain * xp.column(c, row.joint) for c in channels]) for row, gain in zip(rows, gains)]


def bilinear_form(matrix, x, y, xp=NUMERIC):
    """x^T A y for a (k, k) matrix A: x, y (..., k) numpy arrays (vectorised over the leading axes) or CasADi
    column vectors of one state (A a constant, or a CasADi symbol: a matrix given at run time)."""
    if xp.symbolic:
        A = matrix if isinstance(matrix, (xp.ca.SX, xp.ca.MX)) else xp.ca.DM(np.asarray(matrix, float))
        return xp.ca.bilin(A, x, y)
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.ndim == 1 and y.ndim == 1:
        return x @ matrix @ y           # one state: a third of einsum's time
    return np.sum((x @ np.asarray(matrix, float)) * y, axis=-1)     # a fifth of einsum's time over states


def sea_row_moments(weights, weight_rates, m0, m2, cross, xp=NUMERIC):
    """(variance, covariance, rate_variance) of a row's sea part Y = w . X and its rate dY/dt = w' . X + w . X'
    for a stationary zero-mean X with spectral moment matrices m0 = E[X X^T], m2 = E[X' X'^T] and
    cross = E[X X'^T] (antisymmetric): Var Y = w^T m0 w (Journee & Massie eq. 6.81 for the combined
    transfer function sum_k w_k H_k), Cov(Y, Y') = w^T m0 w' (w^T cross w = 0), Var Y' = w'^T m0 w'
    + 2 w'^T cross w + w^T m2 w. `weight_rates` w' = dw/dt along the planned motion (None: a state held)."""
    variance = bilinear_form(m0, weights, weights, xp)
    if weight_rates is None:
        return variance, 0.0 * variance, bilinear_form(m2, weights, weights, xp)
    covariance = bilinear_form(m0, weights, weight_rates, xp)
    rate_variance = (bilinear_form(m0, weight_rates, weight_rates, xp)
                     + 2.0 * bilinear_form(cross, weight_rates, weights, xp) + bilinear_form(m2, weights, weights, xp))
    return variance, covariance, rate_variance


def upcrossing_rate(m0, m2, xp=NUMERIC):
    """Zero up-crossing rate nu0 = sqrt(m2 / m0) / (2 pi) of a stationary Gaussian response (Rice; 1 / T2 of
    Journee & Massie eq. 6.84), per second; 0 where m0 = 0."""
    return xp.sqrt(m2 / xp.fmax(m0, 1e-300)) / (2.0 * math.pi)


def normal_tail(u, xp=NUMERIC):
    """Phi_c(u) = P(Z > u) of a standard normal Z: erfc(u / sqrt 2) / 2 (symbolic: (1 - erf) / 2)."""
    if xp.symbolic:
        return 0.5 * (1.0 - xp.ca.erf(u / math.sqrt(2.0)))
    return 0.5 * _erfc(np.asarray(u, float) / math.sqrt(2.0))


def normal_density(u, xp=NUMERIC):
    """phi(u) = exp(-u^2 / 2) / sqrt(2 pi)."""
    if xp.symbolic:
        return xp.ca.exp(-0.5 * u * u) / math.sqrt(2.0 * math.pi)
    return np.exp(-0.5 * np.square(u)) / math.sqrt(2.0 * math.pi)


def crossing_intensity(margin, margin_rate, variance, covariance, rate_variance, xp=NUMERIC):
    """Rice's expected rate of up-crossings of a zero-mean Gaussian Y(t) through a moving level b(t):
    lambda = p_Y(b) E[(Y' - b')^+ | Y = b] = phi(b / s) / s [c phi(d / c) - d Phi_c(d / c)], s^2 = Var Y,
    given Y = b the rate Y' is normal with mean mu = Cov(Y, Y') b / s^2 and variance
    c^2 = Var Y' - Cov^2 / s^2, d = b' - mu (Rice's formula for the crossings of a curve b(t): S. O. Rice,
    Mathematical Analysis of Random Noise, 1944-45; H. Cramer and M. R. Leadbetter, Stationary and Related
    Stochastic Processes, 1967). A level held (b' = 0) in a stationary sea
    gives nu0 exp(-b^2 / 2 s^2)."""
    s2 = xp.fmax(variance, 1e-300)
    s = xp.sqrt(s2)
    c = xp.sqrt(xp.fmax(rate_variance - covariance * covariance / s2, 1e-300))
    d = margin_rate - covariance * margin / s2
    return normal_density(margin / s, xp) / s * (c * normal_density(d / c, xp) - d * normal_tail(d / c, xp))


def exceedance_probability(times, margin, margin_rate, variance, covariance, rate_variance, xp=NUMERIC):
    """P(the row's load exceeds its capacity at least once over the states' times) <= P(Y(t0) > b(t0))
    + E[up-crossings of b during the exposure] (the start above the level, then Rice's intensity
    `crossing_intensity` integrated by the trapezoid rule over the N states along axis 0; exact to first
    order in the probability, an upper bound always). For a lift shorter than a wave period the start term
    dominates: an up-crossing rate alone would miss most of it. ``margin`` b = capacity(q) - gain(q) tau_j(q, q',
    q'') the row's capacity less its mean load from the planned motion (level base), ``margin_rate`` db/dt;
    ``variance``, ``covariance``, ``rate_variance`` of the sea part (`sea_row_moments`, the weights' rates
    e.g. np.gradient(w, times, axis=0) along a trajectory). The states must resolve the wave period (the
    trapezoid rule over them). Arrays (N, ...) numeric, or CasADi column vectors (N, 1) of the N states;
    clipped at 1."""
    start = normal_tail(margin[0] / xp.sqrt(xp.fmax(variance[0], 1e-300)), xp)
    lam = crossing_intensity(margin, margin_rate, variance, covariance, rate_variance, xp)
    dt = times[1:] - times[:-1]
    if xp.symbolic:
        crossings = xp.ca.dot(dt, 0.5 * (lam[1:] + lam[:-1]))
    else:
        dt = np.asarray(dt, float).reshape((-1,) + (1,) * (np.ndim(lam) - 1))
        crossings = np.sum(dt * 0.5 * (lam[1:] + lam[:-1]), axis=0)
    return xp.fmin(start + crossings, 1.0)


def piecewise_exceedance_probability(times, margin, margin_rate, variance, covariance, rate_variance):
    """`exceedance_probability` of a barrier that is smooth within pieces and may jump where they meet (a
    time-optimal plan's acceleration jumps at its gridpoints, and with it the mean load): arrays (K, m) of K
    pieces of m >= 2 states each, piece k + 1 starting at the instant piece k ends (numeric). The start
    above the level, Rice's up-crossings (`crossing_intensity`, the trapezoid rule) within each piece, and at
    each junction where the level falls from b- to b+ the chance that the load lies between,
    Phi_c(b+ / s) - Phi_c(b- / s) (the barrier sweeping over it: Rice's intensity integrated over a jump, which
    a trapezoid over the jump would overstate by orders of magnitude). An upper bound to first order, as
    `exceedance_probability`; clipped at 1."""
    t, b, bd, s2, c, r2 = (np.asarray(x, float) for x in (times, margin, margin_rate, variance, covariance,
                                                          rate_variance))
    s = np.sqrt(np.maximum(s2, 1e-300))
    start = normal_tail(b[0, 0] / s[0, 0])
    lam = crossing_intensity(b, bd, s2, c, r2)
    crossings = np.sum(np.diff(t, axis=1) * 0.5 * (lam[:, 1:] + lam[:, :-1]))
    jumps = np.sum(np.maximum(normal_tail(b[1:, 0] / s[1:, 0]) - normal_tail(b[:-1, -1] / s[:-1, -1]), 0.0))
    return min(float(start + crossings + jumps), 1.0)


def held_exceedance_probability(kappa, rate, exposure, xp=NUMERIC):
    """`exceedance_probability` of a level held kappa standard deviations above the mean in a stationary
    sea for an exposure T: Phi_c(kappa) + T nu0 exp(-kappa^2 / 2), nu0 the zero up-crossing rate."""
    held = crossing_intensity(kappa, 0.0 * kappa, 1.0, 0.0, (2.0 * math.pi * rate) ** 2, xp)
    return xp.fmin(normal_tail(kappa, xp) + exposure * held, 1.0)


def reserve_factor(budget, rate, exposure):
    """kappa >= 0 with `held_exceedance_probability`(kappa, nu0, T) = budget (numeric, vectorised; bisection,
    the probability falls with kappa): a row keeping kappa sigma of its capacity for the sea exceeds it with at
    most its budget over the exposure. 0 where the budget is at least the probability at kappa = 0."""
    budget, rate = np.broadcast_arrays(np.asarray(budget, float), np.asarray(rate, float))
    lo, hi = np.zeros(budget.shape), np.full(budget.shape, 40.0)
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        above = held_exceedance_probability(mid, rate, exposure) > budget
        lo, hi = np.where(above, mid, lo), np.where(above, hi, mid)
    return hi


def union_bound(probabilities, xp=NUMERIC):
    """P(any row exceeds) <= sum_r P_r (Boole's inequality), clipped at 1: over the rows, axis -1 numeric
    (a CasADi vector symbolic)."""
    if xp.symbolic:
        return xp.fmin(xp.ca.sum1(probabilities), 1.0)
    return np.minimum(np.sum(probabilities, axis=-1), 1.0)


__all__ += ["sea_row_weights", "bilinear_form", "sea_row_moments", "upcrossing_rate", "normal_tail", "normal_density",
            "crossing_intensity", "exceedance_probability", "piecewise_exceedance_probability",
            "held_exceedance_probability", "reserve_factor",
            "union_bound", "sea_row_groups", "spend_probability", "NEGLIGIBLE_SHARE"]

def sea_row_groups(rows) -> list[tuple[int, ...]]:
    """Indices of `Limits.rows` grouped by joint and sign: the rows of a group carry the same load gain(q) tau_j
    (a cylinder's push and buckling rows) and differ in capacity only, so at every instant their union is one
    row at the lowest capacity of the group; spend the probability over groups (`spend_probability`), not rows."""
    groups: dict[tuple[int, float], list[int]] = {}
    for i, row in enumerate(rows):
        groups.setdefault((row.joint, row.sign), []).append(i)
    return [tuple(g) for g in groups.values()]


NEGLIGIBLE_SHARE = 0.01    # a row below this share of an even split of 1 - p cannot bind (`spend_probability`)


def spend_probability(probability, row_probabilities, negligible_share: float = NEGLIGIBLE_SHARE) -> np.ndarray:
    """Budgets eps_r (R,) of exceedance probability per row, summing to 1 - p, for a plan that must hold with
    probability p over its exposure; ``row_probabilities`` (R,) each row's exceedance probability at the
    current plan (`exceedance_probability`).

    The plan fails if any row exceeds: a series system, whose failure probability lies between max_r P_r and
    sum_r P_r (Boole's inequality; the simple bounds of series systems, Ditlevsen & Madsen, Structural
    Reliability Methods, 1996, ch. 14). Keeping sum_r P_r <= 1 - p therefore keeps the stated probability,
    whatever the rows' correlation. The budget is spent over the rows that can bind, not over the base's
    channels (which add with their true phases inside each row's spectrum): a row whose P_r lies below
    ``negligible_share`` of an even split, delta = share (1 - p) / R, cannot bind and keeps delta; the rows
    that can bind share the rest evenly (Bonferroni). With one binding row it gets nearly all of 1 - p.
    Rows with the same load (a cylinder's push and buckling rows, `sea_row_groups`) are passed as one, at the
    lower capacity, so their common event is not counted twice. A planner iterates: budgets -> plan -> P_r."""
    q = 1.0 - float(probability)
    P = np.asarray(row_probabilities, float)
    if P.ndim != 1 or P.size == 0 or not (0.0 < q < 1.0):
        raise LiftplanError(f"probability {probability!r} over {P.size} rows", key="probability",
                            valid="0 < p < 1 and at least one row")
    delta = negligible_share * q / P.size
    binding = ~(P < delta)
    if not binding.any():
        return np.full(P.size, q / P.size)
    return np.where(binding, (q - delta * np.count_nonzero(~binding)) / np.count_nonzero(binding), delta)
