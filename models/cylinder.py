"""Hydraulic cylinders as data, at the bottom of `models`: bore and rod areas, rod materials and buckling
options, the closed-form geometry of a cylinder on the joint it drives, and the sizes of a crane's
cylinders. Pure formulas and data; every limit built on them (capacities, buckling, flows, strokes) is in
`models.limits`.

Geometry. A cylinder `<name>` runs between the frames `<name>_base` and `<name>_rod`, on two bodies joined
by one joint j. Its length l = |p_rod - p_base| depends on q_j only, and its transmission is the row of the
frame Jacobians J_l = dl/dq = u^T (J_rod - J_base), u = (p_rod - p_base) / l, whose only non-zero entry is
the column of joint j (Poletaykin & Kolesnikov 2016: the rod force F = tau_j / J_l by virtual work, eq. 13).
`cylinder_geometry` reduces each cylinder to three numbers in the frame of joint j's parent body
(`CylinderGeometry`), and `cylinder_length_transmission` evaluates l and dl/dq from them in closed form,
numerically (numpy, batched) or symbolically (CasADi), the same expression.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .errors import LiftplanError

# The oil column's data (issue 22), the defaults a crane file's cylinder takes without its own keys:
# - the effective bulk modulus of the oil in the chambers and hoses: 1400 MPa, the lower end of issue 22's
#   1.4 .. 1.7 GPa for mineral oil with little entrained air (0.7 .. 1.0 GPa with 1 .. 2 % air; rubber hoses'
#   walls soften it further: give such a circuit its own, lower `bulk_modulus_MPa`);
# - the oil between the valve and each chamber (hose, tube, the chamber's dead volume at its stroke end): 0.5 l,
#   about 4 m of 1/2 in (12.7 mm bore) hose, pi / 4 0.0127^2 4 = 0.51 l.
DEFAULT_BULK_MODULUS = 1.4e9       # Pa
DEFAULT_HOSE_VOLUME = 0.5e-3       # m^3 per chamber


# ----------------------------------------------------------------------------------------------
# Areas and materials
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


def buckling_options(crane, buckling=None) -> dict[str, Buckling]:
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
# Geometry
# ----------------------------------------------------------------------------------------------

def joint_motion_axis(model: pin.Model, j: int) -> tuple[bool, np.ndarray]:
    """(revolute?, unit axis in the joint's frame) of 1-DOF joint j, from its motion subspace S."""
    joint = model.joints[j]
    if joint.nq != 1 or joint.nv != 1:
        raise LiftplanError(f"joint '{model.names[j]}' ({joint.shortname()}) is not a 1-DOF joint")
    jdata = joint.createData()
    joint.calc(jdata, np.zeros(1))
    S = np.asarray(jdata.S).reshape(6)
    lin, ang = S[:3], S[3:]
    if np.linalg.norm(ang) > 0.5 and np.linalg.norm(lin) < 1e-12:
        return True, ang / np.linalg.norm(ang)
    if np.linalg.norm(lin) > 0.5 and np.linalg.norm(ang) < 1e-12:
        return False, lin / np.linalg.norm(lin)
    raise LiftplanError(f"joint '{model.names[j]}' ({joint.shortname()}) is neither revolute nor prismatic")


@dataclass(frozen=True)
class CylinderGeometry:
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


def cylinder_geometry(crane) -> tuple[CylinderGeometry, ...]:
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
            out.append(CylinderGeometry(cyl.joint_index, True, float(a @ a + e @ e), float(a @ e), float(b @ e)))
        else:
            d = R0 @ w
            e = R0 @ r + p0 - pf
            out.append(CylinderGeometry(cyl.joint_index, False, float(e @ e), float(d @ e), 0.0))
    return tuple(out)


def cylinder_length_transmission(geometry, x, xp=np):
    """Length l and dl/dq of a cylinder at its joint's coordinate x (closed form, `CylinderGeometry`)."""
    g = geometry
    if g.revolute:
        c, s = xp.cos(x), xp.sin(x)
        length = xp.sqrt(g.k0 + 2 * (g.ka * c + g.kb * s))
        return length, (g.kb * c - g.ka * s) / length
    length = xp.sqrt(x * x + 2 * g.ka * x + g.k0)
    return length, (x + g.ka) / length


# ----------------------------------------------------------------------------------------------
# Sizes
# ----------------------------------------------------------------------------------------------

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
    # the oil column (issue 22; None: the defaults above): effective bulk modulus (Pa), the oil outside each
    # chamber's stroke (m^3: hoses and dead volume, piston and rod side), the pressure-rate limit (Pa/s, inf: none)
    bulk_modulus: np.ndarray | None = None
    hose_volume_piston: np.ndarray | None = None
    hose_volume_rod: np.ndarray | None = None
    pressure_rate: np.ndarray | None = None

    @classmethod
    def from_crane(cls, crane, pressure: float | None = None,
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
                   np.array([getattr(c, "valve_flow", None) or np.inf for c in cyls], float),
                   np.array([c.bulk_modulus for c in cyls], float),
                   np.array([c.hose_volume_piston for c in cyls], float),
                   np.array([c.hose_volume_rod for c in cyls], float),
                   np.array([c.pressure_rate or np.inf for c in cyls], float))
