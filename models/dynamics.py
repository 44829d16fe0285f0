"""Inverse and forward dynamics of the crane with the vessel moving its base.

Two implementations of the same physics:

* numeric, with Pinocchio's algorithms (`rnea`, `crba`, `computeRNEADerivatives`)
  on the crane's model with a free-flyer root prepended, whose configuration,
  velocity and acceleration are the base's pose, LOCAL spatial velocity and
  its time derivative (`models.basemotion`);
* symbolic, `symbolic_inverse_dynamics(crane)`: the recursive Newton-Euler
  algorithm written in CasADi by walking the `pinocchio.Model` (tree, joint
  placements, motion subspaces, inertias), never by hand per crane, so that
  optimal control gets exact first and second derivatives.

Newton-Euler (Featherstone, "Rigid Body Dynamics Algorithms", 2008, table 5.1),
in Pinocchio's conventions (spatial vectors [linear; angular] in body frames):

    v_i = X_i(q_i) v_parent + S_i qd_i                     (v_0 = base velocity)
    a_i = X_i(q_i) a_parent + S_i qdd_i + v_i x S_i qd_i    (a_0 = base acceleration - [g_base; 0])
    f_i = I_i a_i + v_i x* I_i v_i
    tau_i = S_i^T f_i,   f_parent += X_i^T f_i

Moving the base is exactly imposing v_0 and a_0: the gravity enters as the
fictitious upward acceleration of the base, expressed in base axes.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from .basemotion import FIXED_BASE, BaseMotion, BaseState
from .crane import Crane
from .cylinder import joint_motion_axis
from .errors import LiftplanError

__all__ = ["BaseMotion", "BaseState", "inverse_dynamics", "forward_dynamics", "mass_matrix",
           "inverse_dynamics_derivatives", "symbolic_inverse_dynamics", "symbolic_payload_inverse_dynamics",
           "symbolic_forward_dynamics",
           "gravity_torque", "base_inputs"]


def _base_configuration(state: BaseState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    quat = pin.Quaternion(np.asarray(state.rotation)).normalized()
    q_base = np.concatenate([state.position, quat.coeffs()])   # x y z, qx qy qz qw
    return q_base, np.asarray(state.velocity, float), np.asarray(state.acceleration, float)


def _states(base, n_rows: int) -> list[BaseState] | None:
    """Per-row base states for batched calls; None means the fixed base."""
    if base is None:
        return None
    if isinstance(base, BaseState):
        return [base] * n_rows
    if isinstance(base, BaseMotion):
        if len(base.t) == 1:
            return [base.at(base.t[0])] * n_rows
        if len(base.t) != n_rows:
            raise LiftplanError(f"base motion has {len(base.t)} samples for {n_rows} states; sample it at the "
                                f"trajectory's times first (BaseMotion.sample)", file=base.source, key="t")
        return [BaseState(base.rotation[i], base.velocity[i], base.acceleration[i], base.position[i])
                for i in range(n_rows)]
    raise TypeError(f"base must be None, a BaseState or a BaseMotion, not {type(base).__name__}")


def _as_rows(crane: Crane, *arrays):
    out = []
    for name, arr in zip(("q", "v", "a"), arrays):
        arr = np.asarray(arr, dtype=float)
        if arr.shape[-1] != crane.nq or arr.ndim > 2:
            raise LiftplanError(f"{name} has shape {arr.shape}; crane '{crane.name}' has {crane.nq} joints "
                                f"({', '.join(crane.joint_names)})", key=name)
        out.append(np.atleast_2d(arr))
    rows = {a.shape[0] for a in out}
    if len(rows) != 1:
        raise LiftplanError(f"q, v, a have different numbers of rows: {[a.shape[0] for a in out]}")
    return out, np.asarray(arrays[0]).ndim == 1


def inverse_dynamics(crane: Crane, q, v, a, base=None, data=None) -> np.ndarray:
    """Joint torques/forces tau = M(q) a + b(q, v, base) with the base moving (Pinocchio RNEA).

    q, v, a: (n,) or (N, n). base: None (fixed base, gravity -z), a `BaseState`,
    or a `BaseMotion` with one sample or N samples matching the rows. data: the work buffer
    (`crane.make_data()`; default the calling thread's own).
    """
    (Q, V, A), single = _as_rows(crane, q, v, a)
    states = _states(base, Q.shape[0])
    work = data if data is not None else crane.default_data()
    tau = np.empty_like(Q)
    if states is None:
        for i in range(Q.shape[0]):
            tau[i] = pin.rnea(crane.model, work.pin, Q[i], V[i], A[i])
    else:
        fm, fd = work.floating, work.floating_data
        for i, state in enumerate(states):
            qb, vb, ab = _base_configuration(state)
            tau[i] = pin.rnea(fm, fd, np.concatenate([qb, Q[i]]), np.concatenate([vb, V[i]]),
                              np.concatenate([ab, A[i]]))[6:]
    return tau[0] if single else tau


def gravity_torque(crane: Crane, q, base=None, data=None) -> np.ndarray:
    """Static holding torques: inverse dynamics at rest (v = a = 0)."""
    z = np.zeros_like(np.asarray(q, dtype=float))
    return inverse_dynamics(crane, q, z, z, base, data)


def mass_matrix(crane: Crane, q, data=None) -> np.ndarray:
    """Joint-space mass matrix M(q) (Pinocchio CRBA); it does not depend on the base's motion."""
    work = data if data is not None else crane.default_data()
    M = pin.crba(crane.model, work.pin, np.asarray(q, dtype=float))
    return np.triu(M) + np.triu(M, 1).T


def forward_dynamics(crane: Crane, q, v, tau, base=None, data=None) -> np.ndarray:
    """Joint accelerations a = M(q)^-1 (tau - b(q, v, base)), the base's motion imposed."""
    q = np.asarray(q, dtype=float)
    b = inverse_dynamics(crane, q, v, np.zeros_like(q), base, data)
    return np.linalg.solve(mass_matrix(crane, q, data), np.asarray(tau, dtype=float) - b)


def inverse_dynamics_derivatives(crane: Crane, q, v, a, base=None, data=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(dtau/dq, dtau/dv, dtau/da = M) at one state, from Pinocchio's analytic RNEA derivatives."""
    state = base if isinstance(base, BaseState) else (FIXED_BASE if base is None else _states(base, 1)[0])
    work = data if data is not None else crane.default_data()
    qb, vb, ab = _base_configuration(state)
    fm, fd = work.floating, work.floating_data
    dq, dv, da = pin.computeRNEADerivatives(fm, fd, np.concatenate([qb, q]), np.concatenate([vb, v]),
                                            np.concatenate([ab, a]))
    M = np.triu(da) + np.triu(da, 1).T
    return dq[6:, 6:].copy(), dv[6:, 6:].copy(), M[6:, 6:].copy()


# ----------------------------------------------------------------------------------------------
# Symbolic (CasADi) Newton-Euler from the Pinocchio model
# ----------------------------------------------------------------------------------------------

def _joint_axis(model: pin.Model, j: int) -> tuple[str, np.ndarray]:
    """Kind ('R' or 'P') and unit axis of joint j in its own frame (`models.crane.joint_motion_axis`)."""
    revolute, axis = joint_motion_axis(model, j)
    return ("R" if revolute else "P"), axis


def _joint_transforms(model: pin.Model, q) -> list:
    """For each joint j >= 1: (R, p, kind, axis): the placement of joint j's frame in its parent's frame
    at q (jointPlacement times exp(S q), Rodrigues for revolute), and its motion subspace."""
    out = [None]
    for j in range(1, model.njoints):
        kind, axis = _joint_axis(model, j)
        k = model.joints[j].idx_q
        placement = model.jointPlacements[j]
        R0, p0 = ca.DM(placement.rotation), ca.DM(placement.translation)
        if kind == "R":
            K = ca.DM(np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]))
            out.append((R0 @ (ca.DM.eye(3) + ca.sin(q[k]) * K + (1 - ca.cos(q[k])) * (K @ K)), p0, kind, axis))
        else:
            out.append((R0, p0 + R0 @ ca.DM(axis) * q[k], kind, axis))
    return out


def rnea_expression(model: pin.Model, q, v, a, base_velocity, base_acceleration, base_gravity, point_mass=None):
    """Newton-Euler (module docstring) over the model's tree, as CasADi expressions; `point_mass` (joint, r,
    m): a point mass m (a CasADi symbol: the payload as a parameter, `payload_expression_model`) at r in that
    joint's frame, carried with its body."""
    n = model.njoints
    vel, acc, force = [None] * n, [None] * n, [None] * n
    vel[0] = (base_velocity[:3], base_velocity[3:])
    acc[0] = (base_acceleration[:3] - base_gravity, base_acceleration[3:])
    transforms = _joint_transforms(model, q)
    for j in range(1, n):
        R, p, kind, axis = transforms[j]
        k = model.joints[j].idx_q
        s_lin, s_ang = (ca.DM.zeros(3), ca.DM(axis)) if kind == "R" else (ca.DM(axis), ca.DM.zeros(3))
        parent = model.parents[j]
        pv, pw = vel[parent]
        pa, pal = acc[parent]
        # motion from parent to child frame: w_c = R^T w, v_c = R^T (v + w x p)
        w = R.T @ pw
        vv = R.T @ (pv + ca.cross(pw, p))
        al = R.T @ pal
        aa = R.T @ (pa + ca.cross(pal, p))
        sw, sv = s_ang * v[k], s_lin * v[k]
        w_i, v_i = w + sw, vv + sv
        # a_i += S qdd + v_i x (S qd), with (v, w) x (u, z) = (w x u + v x z, w x z)
        acc[j] = (aa + s_lin * a[k] + ca.cross(w_i, sv) + ca.cross(v_i, sw), al + s_ang * a[k] + ca.cross(w_i, sw))
        vel[j] = (v_i, w_i)
        inertia = model.inertias[j]
        bodies = [(inertia.mass, ca.DM(inertia.lever), ca.DM(inertia.inertia))]
        if point_mass is not None and point_mass[0] == j:
            bodies.append((point_mass[2], ca.DM(np.asarray(point_mass[1], float)), ca.DM.zeros(3, 3)))
        f_lin, f_ang = 0, 0
        for m, c, Ic in bodies:     # the force is linear in the inertia: each body's, summed
            # f = I a + v x* I v with I v = (m (v - c x w), Ic w + m c x (v - c x w))
            def spatial_inertia_times(lin, ang):
                h = m * (lin - ca.cross(c, ang))
                return h, Ic @ ang + ca.cross(c, h)

            hv, hw = spatial_inertia_times(v_i, w_i)
            fa, fw = spatial_inertia_times(*acc[j])
            # (v, w) x* (f, n) = (w x f, w x n + v x f)
            f_lin, f_ang = f_lin + fa + ca.cross(w_i, hv), f_ang + fw + ca.cross(w_i, hw) + ca.cross(v_i, hv)
        force[j] = (f_lin, f_ang)
    tau = [None] * model.nv
    for j in range(n - 1, 0, -1):
        R, p, kind, axis = transforms[j]
        f_lin, f_ang = force[j]
        tau[model.joints[j].idx_q] = ca.dot(ca.DM(axis), f_ang if kind == "R" else f_lin)
        parent = model.parents[j]
        if parent > 0:
            fl, fn = R @ f_lin, R @ f_ang
            pl, pn = force[parent]
            force[parent] = (pl + fl, pn + fn + ca.cross(p, fl))
    return ca.vertcat(*tau)


def payload_expression_model(crane: Crane, mass) -> tuple[pin.Model, tuple | None]:
    """The crane's model without its payload, and the payload as `rnea_expression`'s point mass of mass
    `mass` (a CasADi symbol) where `Crane.with_load` puts it: expressions of the payload as a parameter, the
    same for every payload (one compiled library for a sweep over loads). A crane without a link "load":
    its own model, no point mass."""
    if "load" not in crane.frames:
        return crane.model, None
    joint, r = crane.payload_site()
    return crane.unloaded_model, (joint, r, mass)


def frame_position_expressions(model: pin.Model, q, frame_ids) -> list:
    """Positions of frames in the base frame, as CasADi expressions (forward kinematics over the tree)."""
    transforms = _joint_transforms(model, q)
    world = [(ca.DM.eye(3), ca.DM.zeros(3))]
    for j in range(1, model.njoints):
        R, p, _, _ = transforms[j]
        Rp, pp = world[model.parents[j]]
        world.append((Rp @ R, pp + Rp @ p))
    out = []
    for f in frame_ids:
        frame = model.frames[f]
        Rj, pj = world[frame.parentJoint]
        out.append(pj + Rj @ ca.DM(frame.placement.translation))
    return out


def _symbols(crane: Crane):
    n = crane.nq
    sym = ca.SX.sym
    return (sym("q", n), sym("v", n), sym("a", n), sym("base_velocity", 6), sym("base_acceleration", 6),
            sym("base_gravity", 3))


BASE_INPUTS_DOC = ("base_velocity: [v, w] of the base in base axes (m/s, rad/s); base_acceleration: its time "
                   "derivative; base_gravity: gravity in base axes (m/s^2), (0, 0, -9.80665) for a level base")


def symbolic_inverse_dynamics(crane: Crane) -> ca.Function:
    """casadi.Function tau = ID(q, v, a, base_velocity, base_acceleration, base_gravity).

    Base-motion conventions as in `models.basemotion` (Pinocchio LOCAL); a fixed
    level base is base_velocity = base_acceleration = 0, base_gravity = (0, 0, -g).
    """
    q, v, a, bv, ba, bg = _symbols(crane)
    tau = rnea_expression(crane.model, q, v, a, bv, ba, bg)
    return ca.Function("inverse_dynamics", [q, v, a, bv, ba, bg], [tau],
                       ["q", "v", "a", "base_velocity", "base_acceleration", "base_gravity"], ["tau"])


def symbolic_payload_inverse_dynamics(crane: Crane) -> ca.Function:
    """casadi.Function tau = ID(q, v, a, base_velocity, base_acceleration, base_gravity, payload):
    `symbolic_inverse_dynamics` with the payload's mass (kg) an input, a point mass where `Crane.with_load` puts
    it (`payload_expression_model`): one function, and one compiled library, for every load of a crane."""
    q, v, a, bv, ba, bg = _symbols(crane)
    m = ca.SX.sym("payload")
    model, point_mass = payload_expression_model(crane, m)
    tau = rnea_expression(model, q, v, a, bv, ba, bg, point_mass)
    return ca.Function("inverse_dynamics_payload", [q, v, a, bv, ba, bg, m], [tau],
                       ["q", "v", "a", "base_velocity", "base_acceleration", "base_gravity", "payload"], ["tau"])


def symbolic_forward_dynamics(crane: Crane) -> ca.Function:
    """casadi.Function a = FD(q, v, tau, base_velocity, base_acceleration, base_gravity).

    M(q) = d tau / d a of the symbolic Newton-Euler (exact, tau is linear in a);
    b = tau at a = 0; a = M^-1 (tau - b) solved symbolically.
    """
    q, v, a, bv, ba, bg = _symbols(crane)
    tau_sym = ca.SX.sym("tau", crane.nq)
    id_expr = rnea_expression(crane.model, q, v, a, bv, ba, bg)
    M = ca.jacobian(id_expr, a)
    b = ca.substitute(id_expr, a, ca.SX.zeros(crane.nq))
    acc = ca.solve(M, tau_sym - b)
    return ca.Function("forward_dynamics", [q, v, tau_sym, bv, ba, bg], [acc],
                       ["q", "v", "tau", "base_velocity", "base_acceleration", "base_gravity"], ["a"])


def base_inputs(state: BaseState | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three base inputs of the symbolic functions for one base state (None: fixed level base)."""
    state = FIXED_BASE if state is None else state
    return np.asarray(state.velocity, float), np.asarray(state.acceleration, float), state.gravity_in_base()
