"""The paper's two-degree-of-freedom model of the synchronous lift, in (alpha, phi).

V F Poletaykin, P G Kolesnikov, "Model of Synchronous Motion of Links of the Combined Manipulator
during Load Lifting", IOP Conf. Ser.: Mater. Sci. Eng. (2016).
The text extraction lost the formulas; they are derived here from the
definitions that survive, in liftplan's conventions (both angles turn about
the same horizontal axis direction, alpha from the column's foremost position,
phi from the boom's lower limit, as the paper's reference positions).

Geometry (slew and telescope locked, motion in the vertical plane x-z):

    psi   = alpha_0 - alpha            column angle from the vertical (forward positive)
    beta  = phi_0 + phi                angle O-K-C between the column (K->O) and the boom (K->C)
    theta = beta - psi                 angle of K->C from the downward vertical, theta' = alpha' + phi'
    K = O + L_K (sin psi, cos psi),    C = K + L (sin theta, -cos theta)

Masses (eqs. 3-8): the boom's structural elements, rotator, gripper and load
are brought to point C by equal kinetic energy in the boom's rotation about K,
m_C L^2 = sum m_i r_i^2 (eqs. 3-5); the column and what is mounted on it are
brought to K, m_K L_K^2 = sum m_j r_j^2 about O (eqs. 6-8), cylinders half to
each body (eq. 6). J_O and J_B are the column's and the boom assembly's own
(central) moments of inertia.

Kinetic energy (eqs. 2, 9): T = T_1 + T_2,
    T_1 = 1/2 (J_O + m_K L_K^2) alpha'^2,
    T_2 = 1/2 m_C V_C^2 + 1/2 J_B (alpha' + phi')^2.
Velocity of C by composition (eq. 10): V_C = V_e + V_r, the transportation
velocity |OC| alpha' (rotation about O) and the relative velocity L phi'
(rotation about K); the angle between them equals the angle O-C-K (sides
mutually perpendicular), and from triangle OKC, |OC|^2 = L_K^2 + L^2 - 2 L_K L cos beta:
    V_C^2 = |OC|^2 alpha'^2 + L^2 phi'^2 + 2 (L^2 - L_K L cos beta) alpha' phi'.
So (eq. 11) T = 1/2 [M11 alpha'^2 + 2 M12 alpha' phi' + M22 phi'^2] with
    M11 = J_O + m_K L_K^2 + m_C (L_K^2 + L^2 - 2 L_K L cos beta) + J_B
    M12 = m_C (L^2 - L_K L cos beta) + J_B
    M22 = m_C L^2 + J_B.
Lagrange's equations of the 2nd kind (eqs. 1, 12, 18), with h = m_C L_K L sin beta:
    M11 alpha'' + M12 phi'' + 2 h alpha' phi' + h phi'^2 + g_alpha = Q_alpha
    M12 alpha'' + M22 phi'' - h alpha'^2              + g_phi   = Q_phi
2 h alpha' phi' is the moment of the Coriolis force of C about O (eq. 17): the
distance OC grows while the column turns.

Generalized forces (eqs. 13-16) by virtual work: the rod forces P (column
rotation cylinder) and P_C (boom lift cylinder) give P dl/dalpha and
P_C dl_C/dphi; gravity gives -dV/dq. The paper brings the gravity forces to
K and C by Varignon's theorem (eqs. 14-16); here each assembly's weight acts
at its centre of gravity G (mass M, polar position (r_G, delta) from the
line O->K or K->C), which is that reduction without its small-angle
simplification; for point masses at K and C it is the paper's case:
    g_alpha = g [M_col r_c sin(psi + delta_c) + M_boom (L_K sin psi + r_b sin(theta + delta_b))]
    g_phi   = g M_boom r_b sin(theta + delta_b).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .basemotion import STANDARD_GRAVITY
from .crane import Crane
from .errors import LiftplanError


def _perp(r: np.ndarray) -> np.ndarray:
    """d/dq of a point turning with q about the model's rotation axis, for r relative to the pivot."""
    return np.array([-r[1], r[0]])


@dataclass(frozen=True)
class PlanarPoint:
    """A cylinder attachment point: on 'support' (x, z fixed), 'column' (u along O->K, w forward
    normal) or 'boom' (u along K->C, w normal, up when the boom is level)."""

    body: str
    u: float
    w: float


@dataclass(frozen=True)
class LagrangeModel:
    """Parameters of the paper's model (SI units); see the module docstring for the equations."""

    O: tuple[float, float]       # axis O in the vertical plane (x, z)
    L_K: float                   # |OK|
    alpha_0: float               # column angle from the vertical at alpha = 0
    L: float                     # |KC|, sections locked
    phi_0: float                 # angle O-K-C at phi = 0
    m_K: float                   # column mass brought to K (eqs. 6-8)
    J_O: float                   # column's own moment of inertia
    m_C: float                   # boom, rotator, gripper and load mass brought to C (eqs. 3-5)
    J_B: float                   # boom assembly's own (central) moment of inertia
    M_col: float                 # column weight and its centre of gravity (r_c, delta_c) from O->K
    r_c: float
    delta_c: float
    M_boom: float                # boom-assembly weight and its centre of gravity (r_b, delta_b) from K->C
    r_b: float
    delta_b: float
    g: float = STANDARD_GRAVITY
    column_cylinder: tuple[PlanarPoint, PlanarPoint] | None = None   # (base, rod end)
    boom_cylinder: tuple[PlanarPoint, PlanarPoint] | None = None

    @classmethod
    def point_masses(cls, O, L_K, alpha_0, L, phi_0, m_K, J_O, m_C, J_B, **kw) -> "LagrangeModel":
        """The paper's case: weights act at K and C where the masses were brought."""
        return cls(O=tuple(O), L_K=L_K, alpha_0=alpha_0, L=L, phi_0=phi_0, m_K=m_K, J_O=J_O, m_C=m_C, J_B=J_B,
                   M_col=m_K, r_c=L_K, delta_c=0.0, M_boom=m_C, r_b=L, delta_b=0.0, **kw)

    # --- kinematics -------------------------------------------------------------------------
    def angles(self, q) -> tuple[float, float, float]:
        """(psi, beta, theta) at q = (alpha, phi)."""
        psi, beta = self.alpha_0 - q[0], self.phi_0 + q[1]
        return psi, beta, beta - psi

    def points(self, q) -> dict[str, np.ndarray]:
        psi, _, theta = self.angles(q)
        O = np.asarray(self.O, float)
        K = O + self.L_K * np.array([math.sin(psi), math.cos(psi)])
        C = K + self.L * np.array([math.sin(theta), -math.cos(theta)])
        return {"O": O, "K": K, "C": C}

    def point(self, p: PlanarPoint, q) -> np.ndarray:
        psi, _, theta = self.angles(q)
        pts = self.points(q)
        if p.body == "support":
            return np.array([p.u, p.w])
        if p.body == "column":
            return pts["O"] + p.u * np.array([math.sin(psi), math.cos(psi)]) + p.w * np.array([math.cos(psi), -math.sin(psi)])
        if p.body == "boom":
            return pts["K"] + p.u * np.array([math.sin(theta), -math.cos(theta)]) + p.w * np.array([math.cos(theta), math.sin(theta)])
        raise LiftplanError(f"unknown body '{p.body}'", valid="support, column, boom")

    def _point_rate(self, p: PlanarPoint, q, coordinate: int) -> np.ndarray:
        """d(point)/d(alpha) (coordinate 0) or d(point)/d(phi) (coordinate 1)."""
        if p.body == "support" or (p.body == "column" and coordinate == 1):
            return np.zeros(2)
        pivot = self.points(q)["O" if coordinate == 0 else "K"]
        return _perp(self.point(p, q) - pivot)

    # --- dynamics ---------------------------------------------------------------------------
    def mass_matrix(self, q) -> np.ndarray:
        """M(q) of eq. 11."""
        _, beta, _ = self.angles(q)
        LK, L, mC = self.L_K, self.L, self.m_C
        m11 = self.J_O + self.m_K * LK ** 2 + mC * (LK ** 2 + L ** 2 - 2 * LK * L * math.cos(beta)) + self.J_B
        m12 = mC * (L ** 2 - LK * L * math.cos(beta)) + self.J_B
        m22 = mC * L ** 2 + self.J_B
        return np.array([[m11, m12], [m12, m22]])

    def coriolis(self, q, qd) -> np.ndarray:
        """Coriolis and centrifugal terms of eqs. 12/18: (2 h a' p' + h p'^2, -h a'^2), the first the
        Coriolis moment of eq. 17."""
        _, beta, _ = self.angles(q)
        h = self.m_C * self.L_K * self.L * math.sin(beta)
        return np.array([2 * h * qd[0] * qd[1] + h * qd[1] ** 2, -h * qd[0] ** 2])

    def gravity(self, q) -> np.ndarray:
        """dV/dq, the gravity part of eqs. 14-16 (torque the actuators must give to hold still)."""
        psi, _, theta = self.angles(q)
        gb = self.M_boom * self.r_b * math.sin(theta + self.delta_b)
        return self.g * np.array([self.M_col * self.r_c * math.sin(psi + self.delta_c)
                                  + self.M_boom * self.L_K * math.sin(psi) + gb, gb])

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """Generalized forces (Q_alpha, Q_phi) the cylinders must give: M qdd + c + g (eq. 18)."""
        return self.mass_matrix(q) @ np.asarray(qdd, float) + self.coriolis(q, qd) + self.gravity(q)

    def transmissions(self, q) -> np.ndarray:
        """(dl/dalpha of the column cylinder, dl_C/dphi of the boom cylinder), by virtual work (eq. 13)."""
        out = []
        for coordinate, cyl in ((0, self.column_cylinder), (1, self.boom_cylinder)):
            if cyl is None:
                raise LiftplanError("the model has no attachment points for this cylinder")
            A, B = (self.point(p, q) for p in cyl)
            u = (B - A) / np.linalg.norm(B - A)
            out.append(u @ (self._point_rate(cyl[1], q, coordinate) - self._point_rate(cyl[0], q, coordinate)))
        return np.array(out)

    def rod_forces(self, q, qd, qdd) -> np.ndarray:
        """Rod forces (P, P_C) of the column and boom cylinders, positive pushing: Q_i = P_i dl_i/dq_i."""
        return self.inverse_dynamics(q, qd, qdd) / self.transmissions(q)

    # --- from a crane -----------------------------------------------------------------------
    @classmethod
    def from_crane(cls, crane: Crane, telescopes: tuple[float, ...] | None = None) -> "LagrangeModel":
        """The paper's reduction (eqs. 3-8, Varignon for the weights) of a crane of the default layout
        (joints slew, alpha, phi and telescopes; frame C), slew at 0 and telescopes locked."""
        names = crane.joint_names
        if not {"alpha", "phi"} <= set(names) or "C" not in crane.frames:
            raise LiftplanError("the paper's model needs joints 'alpha' and 'phi' and a frame 'C'",
                                file=crane.source, valid="a crane of liftplan's parameter-file layout")
        model = crane.model
        q = crane.neutral()
        ia, ip = names.index("alpha"), names.index("phi")
        q[ia] = q[ip] = 0.0
        others = [i for i in range(crane.nq) if i not in (ia, ip)]
        if telescopes is not None:
            tele = [i for i in others if names[i] != "slew"]
            q[tele] = telescopes
        data = model.createData()
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        ja, jp = ia + 1, ip + 1
        xz = lambda v: np.array([v[0], v[2]])    # noqa: E731  (plane of the lift at slew = 0)
        O, K = xz(data.oMi[ja].translation), xz(data.oMi[jp].translation)
        C = xz(data.oMf[crane.frames["C"]].translation)
        L_K, L = float(np.linalg.norm(K - O)), float(np.linalg.norm(C - K))
        column_axis = (K - O) / L_K
        alpha_0 = math.atan2(column_axis[0], column_axis[1])
        down = (O - K) / L_K
        boom_axis = (C - K) / L
        phi_0 = math.acos(np.clip(down @ boom_axis, -1, 1))
        # bodies: column = joint alpha; boom assembly = phi and every joint below it (sections locked)
        column_joints = [ja]
        boom_joints = [j for j in range(1, model.njoints) if _descends_from(model, j, jp)]

        def world_inertias(joints):
            return [data.oMi[j].act(model.inertias[j]) for j in joints]

        col_parts, boom_parts = world_inertias(column_joints), world_inertias(boom_joints)
        # kinetic reduction (eqs. 3-8): second moments of the centres about the pivot, own inertias apart
        second = lambda parts, pivot: sum(p.mass * np.sum((xz(p.lever) - pivot) ** 2) for p in parts)  # noqa: E731
        own = lambda parts: sum(p.inertia[1, 1] for p in parts)  # noqa: E731
        m_K, J_O = second(col_parts, O) / L_K ** 2, own(col_parts)
        m_C, J_B = second(boom_parts, K) / L ** 2, own(boom_parts)

        def centre(parts, pivot, axis):
            mass = sum(p.mass for p in parts)
            G = sum(p.mass * xz(p.lever) for p in parts) / mass
            r = G - pivot
            # delta: angle from the axis to r, positive turning like alpha and phi do (perp direction)
            return mass, float(np.linalg.norm(r)), math.atan2(r @ _perp(axis), r @ axis)

        M_col, r_c, delta_c = centre(col_parts, O, column_axis)
        M_boom, r_b, delta_b = centre(boom_parts, K, boom_axis)
        # weight sense: sin(psi + delta_c) must grow with the forward lean; perp of the column axis
        # points backwards (it is d/dalpha), so the forward angle is -delta
        delta_c = -delta_c

        def planar(frame_id):
            joint = model.frames[frame_id].parentJoint
            P = xz(data.oMf[frame_id].translation)
            if joint in column_joints:
                r = P - O
                return PlanarPoint("column", float(r @ column_axis), float(r @ -_perp(column_axis)))
            if joint in boom_joints:
                r = P - K
                return PlanarPoint("boom", float(r @ boom_axis), float(r @ _perp(boom_axis)))
            return PlanarPoint("support", float(P[0]), float(P[1]))

        cylinders = {}
        for cyl in crane.cylinders:
            if cyl.joint in ("alpha", "phi"):
                cylinders[cyl.joint] = (planar(cyl.base_frame), planar(cyl.rod_frame))
        g = float(-model.gravity.linear[2])
        return cls(O=tuple(O), L_K=L_K, alpha_0=alpha_0, L=L, phi_0=phi_0, m_K=m_K, J_O=J_O, m_C=m_C, J_B=J_B,
                   M_col=M_col, r_c=r_c, delta_c=delta_c, M_boom=M_boom, r_b=r_b, delta_b=delta_b, g=g,
                   column_cylinder=cylinders.get("alpha"), boom_cylinder=cylinders.get("phi"))


def _descends_from(model: pin.Model, j: int, ancestor: int) -> bool:
    while j > 0:
        if j == ancestor:
            return True
        j = model.parents[j]
    return False
