"""The hanging load's hybrid dynamics (issue 21): the actuated joints prescribed (q, v, a), the passive pins free
(no torque but their viscous damping), the base moving.

With the full tree's joints split into actuated (a) and passive (p), the equations of motion

    M(q) [a_a; a_p] + h(q, v, base) = [tau_a; -D v_p]

give, in their passive rows, the pins' accelerations from the partitioned mass matrix

    M_pp a_p = -(h_p + M_pa a_a) - D v_p,

where h_p + M_pa a_a is the passive rows of the Newton-Euler torques at a_p = 0 (the base's velocity,
acceleration and gravity included, `models.dynamics`), and in their actuated rows the torques the actuators
give, tau_a = (RNEA(q, v, [a_a; a_p]))_a. Two implementations of the same equations: numeric with Pinocchio
(`pinocchio.crba` for M, `pinocchio.rnea` on the full tree with a free flyer for the rest) and symbolic with
CasADi (`symbolic_passive_accelerations`, from `models.dynamics.rnea_expression` over the full tree: M_pp its
Jacobian in a_p).

The crane's q, its limits and plans stay over the actuated joints (`models.crane.Suspension`); the passive
states (q_p, v_p) are held separately, by whoever simulates them (`planner.swing`).
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pinocchio as pin

from .basemotion import FIXED_BASE, BaseState
from .crane import Crane, CraneData, with_free_flyer
from .dynamics import _base_configuration, frame_position_expressions, rnea_expression
from .errors import LiftplanError

__all__ = ["passive_accelerations", "hybrid_step", "hybrid_step_free_flyer", "work_buffers", "hanging_still", "small_angle_periods",
           "symbolic_passive_accelerations", "symbolic_hybrid_dynamics", "swing_angle"]


class _Work:
    """The full tree's buffers for one `CraneData`: fixed-base data and the free-flyer model and data."""

    def __init__(self, crane: Crane):
        s = _suspension(crane)
        self.fixed = s.model.createData()
        self.floating = with_free_flyer(s.model)
        self.floating_data = self.floating.createData()
        self.lower = np.tril_indices(s.model.nv, -1)
        self.lower_passive = np.tril_indices(len(s.passive), -1)
        self.pins = tuple(int(i) for i in s.passive)
        self.damping = tuple(float(d) for d in s.damping)


def _suspension(crane: Crane):
    if crane.hanging is None:
        raise LiftplanError(f"crane '{crane.name}' has no hanging load", file=crane.source, key="tip.hanging",
                            valid="a crane file with [tip] hanging = true and a [hanging] table")
    return crane.hanging


def work_buffers(crane: Crane, data: CraneData | None) -> _Work:
    data = data if data is not None else crane.default_data()
    return data.built("hanging.work", lambda: _Work(crane))


def base_arrays(state: BaseState | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(free-flyer configuration, velocity, acceleration) of one base state (None: fixed level base)."""
    return _base_configuration(FIXED_BASE if state is None else state)


def _symmetric(M: np.ndarray, lower) -> np.ndarray:
    """Pinocchio's crba fills the upper triangle (some versions the whole matrix): the lower from the upper."""
    M[lower] = M.T[lower]
    return M


def hybrid_step(crane: Crane, q, v, a_actuated, qb, vb, ab, work: _Work) -> tuple[np.ndarray, np.ndarray]:
    """At one full state (q, v of the full tree) with the actuated accelerations given: (a_p, tau), the pins'
    accelerations (module docstring) and the full tree's joint torques with them (tau_p = -D v_p)."""
    s = crane.hanging
    a0 = np.zeros(s.model.nv)
    a0[s.actuated] = a_actuated
    return hybrid_step_free_flyer(crane, np.concatenate([qb, q]), np.concatenate([vb, v]), np.concatenate([ab, a0]),
                                  work, torques=True)


def hybrid_step_free_flyer(crane: Crane, x, dx, ddx, work: _Work, torques: bool = False):
    """`hybrid_step` on the free-flyer tree's vectors (base first; ddx with 0 at the pins): a_p, and with
    `torques` (a_p, tau of the full tree). The equations of the module docstring, in the fewest calls."""
    s = crane.hanging
    p = s.passive
    M = pin.crba(s.model, work.fixed, x[7:])
    tau0 = pin.rnea(work.floating, work.floating_data, x, dx, ddx)[6:]
    if len(p) == 2:       # the two pins, on scalars (crba fills at least the upper triangle; p ascending)
        i, j = work.pins
        m11, m12, m22 = M[i, i], M[i, j], M[j, j]
        b1 = -tau0[i] - work.damping[0] * dx[6 + i]
        b2 = -tau0[j] - work.damping[1] * dx[6 + j]
        det = m11 * m22 - m12 * m12
        a_p = np.array([(m22 * b1 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det])
    else:
        M_pp = _symmetric(M[np.ix_(p, p)], work.lower_passive)
        a_p = np.linalg.solve(M_pp, -tau0[p] - s.damping * dx[6 + p])
    if not torques:
        return a_p
    M = _symmetric(M, work.lower)
    return a_p, tau0 + M[:, p] @ a_p


def passive_accelerations(crane: Crane, q_a, v_a, a_a, q_p, v_p, base: BaseState | None = None,
                          data: CraneData | None = None) -> np.ndarray:
    """The pins' accelerations a_p (numeric, Pinocchio) at one state: actuated (q_a, v_a, a_a) prescribed,
    passive (q_p, v_p) given, the base in `base` (None: fixed and level)."""
    s = _suspension(crane)
    qb, vb, ab = base_arrays(base)
    return hybrid_step(crane, s.full(q_a, q_p), s.full(v_a, v_p), a_a, qb, vb, ab, work_buffers(crane, data))[0]


def _passive_gravity(crane: Crane, q_a, q_p, rotation, work: _Work) -> tuple[np.ndarray, np.ndarray]:
    """The pins' gravity torques G_p at (q_a, q_p), the base still at `rotation`, and K_pp = dG_p/dq_p
    (Pinocchio's RNEA and its derivatives on the tree with a free flyer, at rest)."""
    s = crane.hanging
    qb, zero, _ = base_arrays(BaseState(rotation=rotation))
    x = np.concatenate([qb, s.full(q_a, q_p)])
    v = np.zeros(work.floating.nv)
    dq, _, _ = pin.computeRNEADerivatives(work.floating, work.floating_data, x, v, v)
    G = pin.rnea(work.floating, work.floating_data, x, v, v)[6:]
    p = s.passive
    return G[p].copy(), dq[np.ix_(6 + p, 6 + p)].copy()


def hanging_still(crane: Crane, q_a, base: BaseState | None = None, data: CraneData | None = None) -> np.ndarray:
    """The pins' angles with the load hanging still at q_a under gravity in the base's axes (the base's
    rotation; its velocity and acceleration not counted): G_p(q_p) = 0 with K_pp positive definite (the
    stable equilibrium), by Newton's method from a few starts."""
    s = _suspension(crane)
    rotation = (FIXED_BASE if base is None else base).rotation
    work = work_buffers(crane, data)
    n = len(s.passive)
    starts = [np.zeros(n)] + [2.0 * (np.array(k, float) - 1.0) for k in np.ndindex(*(3,) * n)]
    for q_p in starts:
        for _ in range(50):
            G, K = _passive_gravity(crane, q_a, q_p, rotation, work)
            try:
                step = np.linalg.solve(K, G)
            except np.linalg.LinAlgError:
                break
            q_p = q_p - np.clip(step, -0.5, 0.5)
            if np.max(np.abs(step)) < 1e-13:
                break
        G, K = _passive_gravity(crane, q_a, q_p, rotation, work)
        if np.max(np.abs(G)) < 1e-8 * max(1.0, s.hanging_mass) and np.all(np.linalg.eigvalsh(0.5 * (K + K.T)) > 0):
            return (q_p + math.pi) % (2 * math.pi) - math.pi
    raise LiftplanError("the hanging load has no stable equilibrium at this pose", file=crane.source,
                        key="hanging", valid="a suspension whose centre of mass lies below its pins")


def _linearised(crane: Crane, q_a, base, data) -> tuple[np.ndarray, np.ndarray]:
    """M_pp and K_pp of the pins' linearised equations M_pp dq'' + D dq' + K_pp dq = 0 about the hanging-still
    pose at q_a, crane at rest (D their viscous damping)."""
    s = _suspension(crane)
    work = work_buffers(crane, data)
    q_p = hanging_still(crane, q_a, base, data)
    _, K = _passive_gravity(crane, q_a, q_p, (FIXED_BASE if base is None else base).rotation, work)
    M = _symmetric(pin.crba(s.model, work.fixed, s.full(q_a, q_p)), work.lower)
    return M[np.ix_(s.passive, s.passive)], K


def small_angle_periods(crane: Crane, q_a, base: BaseState | None = None, data: CraneData | None = None) -> np.ndarray:
    """The undamped small-angle periods (s) of the pins about the hanging-still pose at q_a: 2 pi / omega, omega^2
    the eigenvalues of M_pp^-1 K_pp (the linearised equations M_pp dq'' + K_pp dq = 0, crane at rest)."""
    M, K = _linearised(crane, q_a, base, data)
    omega2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    return 2 * math.pi / np.sqrt(omega2)


def small_angle_modes(crane: Crane, q_a, base: BaseState | None = None,
                      data: CraneData | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(omega (p,), zeta (p,)): the pins' small-angle modes about hanging still at q_a with their dampers, the
    eigenvalues lambda = -zeta omega +- i omega sqrt(1 - zeta^2) of [[0, I], [-M_pp^-1 K_pp, -M_pp^-1 D]] (the
    linearised equations of `small_angle_periods` with the damping D), omega = |lambda|, zeta = -Re lambda /
    |lambda|, in ascending omega. A mode damped beyond critical has no pendulum frequency: a LiftplanError."""
    s = _suspension(crane)
    M, K = _linearised(crane, q_a, base, data)
    p = K.shape[0]
    system = np.block([[np.zeros((p, p)), np.eye(p)],
                       [-np.linalg.solve(M, K), -np.linalg.solve(M, np.diag(np.asarray(s.damping, float)))]])
    lam = np.linalg.eigvals(system)
    lam = lam[lam.imag > 0]
    if lam.size != p:
        raise LiftplanError("the hanging load's linearised swing has an overdamped mode: no pendulum frequency",
                            file=crane.source, key="hanging", valid="pin damping below critical")
    lam = lam[np.argsort(np.abs(lam))]
    return np.abs(lam), -lam.real / np.abs(lam)


def swing_angle(crane: Crane, q_full, g_base, work: _Work) -> float:
    """The angle (rad) between the pendulum line (pin 1 to the hanging parts' centre of mass) and the
    gravity direction in base axes: 0 hanging plumb."""
    s = crane.hanging
    pin.centerOfMass(s.model, work.fixed, q_full, True)
    j = s.pivot_full_joint
    line = work.fixed.oMi[j].rotation @ work.fixed.com[j]     # Pinocchio keeps a subtree's com in its joint's frame
    c = float(line @ g_base) / (np.linalg.norm(line) * np.linalg.norm(g_base))
    return math.acos(min(1.0, max(-1.0, c)))


def _hybrid_expressions(crane: Crane):
    """The module docstring's equations as CasADi expressions over the full tree: the inputs (q_a, v_a, a_a,
    q_p, v_p, base_velocity, base_acceleration, base_gravity), a_p, the actuated torques with it, and the
    pendulum line (pin 1 to the hanging parts' centre of mass) in base axes."""
    s = _suspension(crane)
    na, npas = len(s.actuated), len(s.passive)
    sym = ca.SX.sym
    q_a, v_a, a_a, q_p, v_p = sym("q_a", na), sym("v_a", na), sym("a_a", na), sym("q_p", npas), sym("v_p", npas)
    a_p = sym("a_p", npas)
    bv, ba, bg = sym("base_velocity", 6), sym("base_acceleration", 6), sym("base_gravity", 3)

    def full(x_a, x_p):
        parts = [None] * s.model.nv
        for k, i in enumerate(s.actuated):
            parts[i] = x_a[k]
        for k, i in enumerate(s.passive):
            parts[i] = x_p[k]
        return ca.vertcat(*parts)

    q = full(q_a, q_p)
    tau = rnea_expression(s.model, q, full(v_a, v_p), full(a_a, a_p), bv, ba, bg)
    tau_p = ca.vertcat(*[tau[int(i)] for i in s.passive])
    M_pp = ca.jacobian(tau_p, a_p)
    rest = ca.substitute(tau_p, a_p, ca.SX.zeros(npas))
    acc = ca.solve(M_pp, -rest - ca.DM(s.damping) * v_p)
    tau_a = ca.substitute(ca.vertcat(*[tau[int(i)] for i in s.actuated]), a_p, acc)
    # the centres of mass of the bodies below pin 1 and pin 1 itself, as frames of a copy of the tree
    model = pin.Model(s.model)
    below = [j for j in range(1, model.njoints) if model.idx_qs[j] in set(int(i) for i in s.passive)]
    ids = [model.addFrame(pin.Frame(f"com_{j}", j, pin.SE3(np.eye(3), model.inertias[j].lever),
                                    pin.FrameType.OP_FRAME)) for j in below]
    pivot = model.addFrame(pin.Frame("pivot", s.pivot_full_joint, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    points = frame_position_expressions(model, q, ids + [pivot])
    mass = sum(model.inertias[j].mass for j in below)
    line = sum(model.inertias[j].mass * p for j, p in zip(below, points[:-1])) / mass - points[-1]
    return (q_a, v_a, a_a, q_p, v_p, bv, ba, bg), acc, tau_a, line


INPUT_NAMES = ["q_a", "v_a", "a_a", "q_p", "v_p", "base_velocity", "base_acceleration", "base_gravity"]


def symbolic_passive_accelerations(crane: Crane) -> ca.Function:
    """casadi.Function a_p = F(q_a, v_a, a_a, q_p, v_p, base_velocity, base_acceleration, base_gravity): the
    same equations as `passive_accelerations` (module docstring) from the CasADi Newton-Euler of the full
    tree; base inputs as `models.dynamics.symbolic_inverse_dynamics`."""
    inputs, acc, _, _ = _hybrid_expressions(crane)
    return ca.Function("passive_accelerations", list(inputs), [acc], INPUT_NAMES, ["a_p"])


def symbolic_hybrid_dynamics(crane: Crane) -> ca.Function:
    """casadi.Function (a_p, tau_a, line) = F(q_a, v_a, a_a, q_p, v_p, base_velocity, base_acceleration,
    base_gravity): the pins' accelerations, the actuated joints' torques with them (the full tree's RNEA) and
    the pendulum line in base axes (`swing_angle`)."""
    inputs, acc, tau_a, line = _hybrid_expressions(crane)
    return ca.Function("hybrid_dynamics", list(inputs), [acc, tau_a, line], INPUT_NAMES, ["a_p", "tau_a", "line"])
