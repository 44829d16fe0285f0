"""Optimal control of the whole lift with the vessel moving, CasADi + IPOPT.

toppra fixes the path; here the path is free. The sea enters one of two ways:

* against the probabilistic load rows (`sea_rows`, a `planner.timing.SeaRows`; `[sea] method = "rows"`,
  the default of `planner.lift`): on a level base, every force row keeps kappa_r sigma_r of its capacity for
  the sea, sigma_r the standard deviation of its sea part and kappa_r its reserve factor at its up-crossing
  rate, both at the OCP's own states (the Coriolis part at their joint velocities), the same rows toppra
  plans against; they enter the blocks as numbers per row and checkpoint, and the problem is solved again,
  warm, from each solution until no reserve moves by more than ROW_RESERVE_TOL of the largest;
* in one realised base motion, a known function of time (`base`: a seeded seakeeping realisation, a
  forecast or a measured record, starting at a chosen time in it; `method = "realisation"`): the plan then
  holds in that realisation and states no probability for other seas.

Transcription: direct multiple shooting on N intervals of equal length
h = T / N, T free. The states are the joint positions and velocities, the
controls the joint accelerations a_k, constant on each interval, so the
double integrator q' = v, v' = a is integrated exactly:

    q_{k+1} = q_k + h v_k + h^2 / 2 a_k,    v_{k+1} = v_k + h a_k.

The rigid-body dynamics enter through the inverse dynamics as constraints:
tau = ID(q, v, a, base(t)) from the symbolic Newton-Euler of
`models.dynamics` (exact first and second derivatives for IPOPT's exact
Hessian). Accelerations as controls with the inverse dynamics, rather than
forces with the forward dynamics, keep every constraint an explicit function
of (q, v, a): no mass-matrix solve inside the NLP and a sparser Hessian.
Multiple shooting with an exact integrator is chosen over collocation because
the state equations are exactly linear; all nonlinearity sits in the limits.

The NLP is built as families of small identical blocks (`planner.structured_nlp`): the integrator of one
interval, the limits at the start, end and middle of one interval, the keep-out rows of one point. Each
block's Jacobian and Hessian are derived once, compiled to C (cached per user, `models.compiled`; without
a compiler or with LIFTPLAN_NO_COMPILE=1 the same blocks run uncompiled) and assembled by fixed index
maps into IPOPT's `jac_g` and `hess_lag`. Rows of one variable (end conditions, joint ranges and speeds,
slacks >= 0, T) are IPOPT's bounds; the two directions of a rod force or a drive torque are one
two-sided row.

The base motion enters as numbers, not as a function inside the NLP: sampled at each point's time
c T0 / N with its time derivative, B = B(c T0 / N) + (c / N) B' (T - T0) (exact at T = T0), and the
problem solved again, warm (from the last solution and its multipliers), with T0 = T until
|T - T0| <= 1e-4 T.

Limits, at both ends and the middle of every interval (q and the flows are not linear inside an
interval; the middle catches what a joint limit, a keep-out box or the pump would lose between nodes),
every one the symbolic path of `models.limits` (the same expressions as the check):

* cylinder rod force F_i = tau_j / J_l,i(q) within [-pull, min(push, buckling(l_i(q)))];
* drive torques (the slew) within their capacity;
* the pump: sum_a (A_out e_a + A_in (e_a - r_a)) <= Q_pump over every actuator a (cylinders: A1, A2 and
  r_a = l'_a = J_l v; the slew drive: its oil per radian D both ways and r_a = q'_slew) with one slack
  e_a >= max(r_a, 0) per actuator and point: |r| and the choice of piston or annulus area, both
  non-smooth, become linear, never weaker than the limit and exact where it binds (`_checkpoint`),
  better for IPOPT than a smoothed |r|, whose curvature near rest (1/eps) spoils the Hessian; each
  valve's flow in the same form;
* joint position and speed limits; optional keep-out boxes for C and the boom tip;
* start and end at rest relative to the deck (v = 0 at both ends).

Objectives: `time` (T); `energy`, the hydraulic energy delivered to the
cylinders, E = int sum_i max(0, F_i l'_i) dt: an ideal load-sensing supply gives
each cylinder its flow at the pressure it needs, and an overrunning load
(F l' < 0, held by its counterbalance valve) takes none (a real single
load-sensing pump, checked in `planner.check`, works at the highest of those
pressures and spends more, but what lowers one lowers the other); `peak`, the largest rod-force
utilisation; weighted sums of the three; and a time-energy Pareto sweep
(`pareto`), minimum energy at fixed durations from the minimum time upwards.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np
import pinocchio as pin

from liftplan.models.basemotion import STANDARD_GRAVITY, BaseMotion
from liftplan.models.compiled import compilation_disabled
from liftplan.models.crane import Crane
from liftplan.models.dynamics import frame_position_expressions, symbolic_payload_inverse_dynamics
from liftplan.models.hanging import hanging_still, symbolic_hybrid_dynamics
from liftplan.models.errors import LiftplanError
from liftplan.models.cylinder import CylinderSizes
from liftplan.models.limits import RESIDUAL_SWING_ANGLE, RESIDUAL_SWING_RATE, SYMBOLIC, Limits, factored_load

from .path import KeepOutBox
from .progress import Progress, Step
from .structured_nlp import Family, StructuredNLP
from .timing import SeaRows, path_terms



@dataclass
class OCPResult:
    """The solved lift (or the failed attempt: `success` False, `status` and `violations` say why)."""

    success: bool
    status: str
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray                 # per node; the last node repeats the last interval's acceleration
    duration: float
    energy: float                 # J, the cylinders' work int sum_i max(0, F_i l'_i) dt (module docstring)
    peak_utilisation: float
    iterations: int
    solve_time: float
    violations: list = field(default_factory=list)    # (constraint group, largest violation) when failed
    message: str = ""
    infeasibility: object = None   # planner.infeasibility.Infeasibility when failed
    nlp_time: float = math.nan     # s in IPOPT and the function evaluations (CasADi's t_wall_total), no building
    jerk: np.ndarray | None = None   # the executable OCP's (`ExecutableOCP`): per interval, constant on it
    # the swing OCP's (`SwingOCP`): the hanging load's pins (q_p, v_p) at the nodes, (N + 1, p) each
    passive: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def feasible(self) -> bool:
        return self.success

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, v, a at any times: the exact motion of the transcription, piecewise-constant acceleration (or, of
        the executable OCP, piecewise-constant jerk)."""
        times = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), 0.0, self.duration)
        N = len(self.t) - 1
        h = self.duration / N
        k = np.minimum((times / h).astype(int), N - 1)
        tau = (times - k * h)[:, None]
        a = self.a[k]
        if self.jerk is None:
            return self.q[k] + tau * self.v[k] + 0.5 * tau ** 2 * a, self.v[k] + tau * a, a
        j = self.jerk[k]
        return (self.q[k] + tau * self.v[k] + tau ** 2 / 2 * a + tau ** 3 / 6 * j, self.v[k] + tau * a + tau ** 2 / 2 * j,
                a + tau * j)


def _base_functions(base: BaseMotion | None, start_time: float, horizon: float):
    """B-spline interpolants of the base inputs (velocity 6, acceleration 6, gravity in base axes 3) over
    [start_time, start_time + horizon], or None for a fixed level base."""
    if base is None:
        return None
    t_end = start_time + horizon
    if len(base.t) > 1 and (start_time < base.t[0] or t_end > base.t[-1]):
        raise LiftplanError(f"the base motion covers {base.t[0]:.1f}..{base.t[-1]:.1f} s, the lift needs up to "
                            f"{start_time:.1f}..{t_end:.1f} s", key="start_time")
    # every 0.05 s or a little less, from the start to the horizon's end exactly (inside the record)
    grid = np.linspace(start_time, t_end, int(math.ceil((t_end - start_time) / 0.05)) + 1)
    s = base.sample(grid)
    values = np.concatenate([s.velocity, s.acceleration, s.gravity_in_base()], axis=1)
    return ca.interpolant("base_motion", "bspline", [grid], values.ravel(order="C"))


CHECKPOINTS = ("start", "end", "middle")    # where in every interval the limits are held
MIN_INTERVALS, MAX_INTERVALS = 2, 5000     # N: the transcription's intervals
MAX_BASE_RESOLVES = 12         # solves of one OCP at sea, T0 moved to the last T each time
BASE_RESAMPLE_TOL = 1e-4       # |T - T0| <= tol T ends them
ROW_RESERVE_TOL = 0.01         # against the rows: solved again until no reserve moved by more than this share


def _path_parameter(qa, qb, q, key: str) -> float:
    """s with q = qa + s (qb - qa), for an end of a restricted path; it must lie on the path."""
    d = qb - qa
    s = float(np.dot(q - qa, d) / np.dot(d, d))
    if not np.allclose(qa + s * d, q, rtol=0, atol=1e-9):
        raise LiftplanError(f"the {key} pose is not on the restricted path", key=key,
                            valid="a pose qa + s (qb - qa), 0 <= s <= 1")
    return s


def _per_interval(N: int, rows: np.ndarray | None = None, payload: float | None = None) -> np.ndarray:
    """A family's parameters: `rows` (np, K), the payload (kg) where given, and then 1/N in every copy."""
    rows = np.zeros((0, N)) if rows is None else rows
    K = rows.shape[1]
    mass = np.zeros((0, K)) if payload is None else np.full((1, K), float(payload))
    return np.vstack([rows, mass, np.full((1, K), 1.0 / N)])


class _Layout:
    """The decision vector x as named blocks of indices (column-major), with their bounds."""

    def __init__(self):
        self.size, self.blocks, self._lower, self._upper = 0, {}, [], []

    def add(self, name: str, shape: tuple, lower=-np.inf, upper=np.inf) -> np.ndarray:
        count = int(np.prod(shape))
        index = np.arange(self.size, self.size + count).reshape(shape, order="F")
        self.size += count
        self.blocks[name] = index
        self._lower.append(np.broadcast_to(np.asarray(lower, float), shape).ravel(order="F"))
        self._upper.append(np.broadcast_to(np.asarray(upper, float), shape).ravel(order="F"))
        return index

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.concatenate(self._lower), np.concatenate(self._upper)


class _Problem:
    """One objective's NLP, built once: its layout, families, structured NLP, IPOPT solver (and at sea the
    solver of the warm re-solves), the iteration callback they call."""

    def __init__(self, layout, families, nlp, solver, checkpoints, callback, warm_solver=None):
        self.layout, self.families, self.nlp, self.solver = layout, families, nlp, solver
        self.checkpoints = checkpoints       # label -> its Family
        self.callback, self.warm_solver = callback, warm_solver     # the callback kept alive with the solvers


class _IterationCallback(ca.Callback):
    """IPOPT's iterations to a Python function (progress, Ctrl-C): nlpsol's `iteration_callback`."""

    def __init__(self, nx: int, ng: int, np_: int, each):
        ca.Callback.__init__(self)
        self.sizes, self.each = {"x": nx, "f": 1, "g": ng, "lam_x": nx, "lam_g": ng, "lam_p": np_}, each
        self.construct("lift_ocp_iteration", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.sizes[ca.nlpsol_out(i)], 1)

    def eval(self, arg):
        self.each()
        return [0]


class LiftOCP:
    """The lift as an optimal control problem (module docstring), built once per objective, solved from a
    warm start. `compile`: the blocks' derivatives as C (`models.compiled`; None: unless disabled by the
    environment or without a compiler); `derivatives`: "structured" (the blocks' own, assembled,
    `planner.structured_nlp`) or "casadi" (CasADi's of the expanded whole: the bench's baseline)."""

    order = 2               # states per joint: q, q' (the accelerations are the controls)
    _block_prefix = ""      # of the blocks' function names (a variant's compiled blocks are its own)

    def __init__(self, crane: Crane, pickup, transport, *, N: int = 100, base: BaseMotion | None = None,
                 start_time: float = 0.0, horizon: float | None = None, keep_out: tuple[KeepOutBox, ...] = (),
                 path: tuple | None = None, capacity_factor: float = 1.0, sea_rows: SeaRows | None = None,
                 compile: bool | None = None, derivatives: str = "structured"):
        if crane.system is None or not crane.cylinders:
            raise LiftplanError(f"crane '{crane.name}' has no cylinder data: the OCP needs a parameter file",
                                file=crane.source)
        if sea_rows is not None and base is not None:
            raise LiftplanError("the OCP plans against a realised base motion or against the sea's probabilistic "
                                "rows, not both", key="sea_rows", valid="base or sea_rows")
        if derivatives not in ("structured", "casadi"):
            raise LiftplanError(f"derivatives '{derivatives}'", key="derivatives", valid="structured, casadi")
        if not (isinstance(N, (int, np.integer)) and MIN_INTERVALS <= N <= MAX_INTERVALS):
            raise LiftplanError(f"N = {N!r}", key="N", valid=f"an integer {MIN_INTERVALS} to {MAX_INTERVALS} (intervals)")
        self.crane, self.N, self.capacity_factor = crane, int(N), capacity_factor
        self.limits = crane.default_data().limits
        self.q0, self.q1 = np.asarray(pickup, float), np.asarray(transport, float)
        self.base, self.start_time, self.horizon = base, start_time, horizon
        self.keep_out = tuple(keep_out)
        self.compile = (not compilation_disabled()) if compile is None else bool(compile)
        self.derivatives = derivatives
        for pose, key in ((self.q0, "pickup"), (self.q1, "transport")):
            if not (pose.shape == (crane.nq,) and np.all(np.isfinite(pose))
                    and np.all(pose >= crane.lower - 1e-9) and np.all(pose <= crane.upper + 1e-9)):
                raise LiftplanError(f"the {key} pose {np.round(pose, 4).tolist()} is outside the joint ranges",
                                    key=key, valid=f"{crane.nq} joint values within the URDF's limits")
        if path is not None:
            qa, qb = (np.asarray(x, float) for x in path)
            if not np.any(np.abs(qb - qa) > 1e-12):
                raise LiftplanError("the restricted path has no length (both ends the same pose)", key="path")
            # the end conditions on s itself: written on q, each joint would give s its own bound, equal only
            # to the last bit (lower > upper)
            self.path = (qa, qb)
            self.s_ends = tuple(_path_parameter(qa, qb, x, key) for x, key in ((self.q0, "pickup"),
                                                                               (self.q1, "transport")))
        else:
            self.path = None
        # the free final time stays inside the sea record the base motion is read from
        self.T_max = float(horizon) if (base is not None and horizon is not None) else 600.0
        self.node = self._node_function(capacity_factor)
        self.sea_rows = sea_rows
        self.row_share = self._row_share_function(capacity_factor) if sea_rows is not None else None
        # a row's reserve holds both of its directions back at once: the two-sided form needs u- = -k u+
        self.two_sided = self._two_sided_rows() if sea_rows is None else dict.fromkeys(self._two_sided_rows())
        self.base_fn = _base_functions(base, start_time, self.T_max if base is not None else 60.0)
        if self.base_fn is not None:
            t = ca.MX.sym("t")
            self._base_slope = ca.Function("base_slope", [t], [self.base_fn(t), ca.jacobian(self.base_fn(t), t)])
        self._problems: dict = {}
        self._progress: list = []       # what each IPOPT iteration calls (the progress bar of the running solve)
        # overrides of the solver settings {"casadi": {...}, "ipopt": {...}} (the bench's baseline), set
        # before the first solve
        self.solver_options: dict = {}

    # --- the blocks ---------------------------------------------------------------------------
    def _node_function(self, capacity_factor: float) -> ca.Function:
        """(q, v, a, base, payload) -> push, pull and buckling use of every cylinder, drive-torque use (both
        signs), the rate of every oil consumer (`Limits.rates`) and the power F l' (W) of every cylinder: the
        symbolic path of the crane's `models.limits.Limits`. The payload (kg) is an input, a parameter of the
        blocks (`symbolic_payload_inverse_dynamics`): one compiled library for every load of a crane."""
        crane, limits = self.crane, self.limits
        n = crane.nq
        sym, xp = ca.SX.sym, SYMBOLIC
        q, v, a, bv, ba, bg = sym("q", n), sym("v", n), sym("a", n), sym("bv", 6), sym("ba", 6), sym("bg", 3)
        payload = sym("payload")
        tau, extra = self._torques(q, v, a, bv, ba, bg, payload)
        L, J = limits.kinematics(q, xp)
        use = {"push": [], "pull": [], "buckling": [], "torque": []}
        for row, (gain, cap) in zip(limits.rows, limits.force_rows(q, xp, L, J)):
            use[row.kind].append(gain * tau[row.joint] / (capacity_factor * cap))
        rates = limits.rates(q, v, xp, J)
        forces = limits.rod_forces(q, tau, xp, J)
        power = [forces[i] * rates[i] for i in range(len(limits.joints))]    # F l', the cylinders' rates first
        stack = [ca.vertcat(*use[k]) if use[k] else ca.SX(0, 1) for k in ("push", "pull", "buckling", "torque")]
        return ca.Function("node_limits", [q, v, a, bv, ba, bg, payload, *extra],
                           stack + [ca.vertcat(*rates) if rates else ca.SX(0, 1), ca.vertcat(*power)])

    def _torques(self, q, v, a, bv, ba, bg, payload) -> tuple:
        """The joint torques the limits hold at (q, v, a, base, payload) and the node function's further inputs:
        the rigid-body inverse dynamics and none here (`SwingOCP`: the hybrid dynamics, the pins' states as
        inputs)."""
        return symbolic_payload_inverse_dynamics(self.crane)(q, v, a, bv, ba, bg, payload), []

    def _node_extra(self, label: str, local: dict, h) -> tuple:
        """The node function's further inputs at a checkpoint from its block's local variables (`_torques`):
        none here."""
        return ()

    def _checkpoint_parts(self, label: str, layout) -> list:
        """Further local variables of a checkpoint's block, (name, index (k, N)): none here."""
        return []

    def _row_share_function(self, capacity_factor: float) -> ca.Function:
        """q -> per row of `Limits.rows` (in their order) |gain_r| / (capacity_factor cap_r): the share of its
        capacity a joint torque of 1 N m takes. Times the load a row keeps for the sea, kappa_r sigma_r (a
        parameter per row and checkpoint, `_set_row_reserves`), it is the row's reserve: the rows toppra plans
        against (`planner.timing.SeaRows`)."""
        limits = self.limits
        q = ca.SX.sym("q", self.crane.nq)
        L, J = limits.kinematics(q, SYMBOLIC)
        share = [ca.fabs(gain) / (capacity_factor * cap) for gain, cap in limits.force_rows(q, SYMBOLIC, L, J)]
        return ca.Function("row_share", [q], [ca.vertcat(*share)])

    def _two_sided_rows(self) -> dict:
        """Where the two directions of a limit are one row: for the cylinder force (push and pull rows) and
        the drive torque (both signs), the lower bounds -1/k and the rows u+ of the positive direction such
        that the negative direction's use is u- = -k u+ with k constant (gains +-g, constant capacities, as
        `models.limits.Limits.force_rows` gives them); None where the rows do not allow it. Two one-sided
        rows, each with its own slack in IPOPT, become one two-sided row: fewer rows, the same feasible set."""
        limits = self.limits
        pairs = {"cylinder force": ("push", "pull"), "drive torque": ("torque", "torque")}
        states = [self.q0, self.q1, 0.5 * (self.q0 + self.q1)]
        rows = [limits.force_rows(q) for q in states]
        out = {}
        for name, (kpos, kneg) in pairs.items():
            pos = [i for i, r in enumerate(limits.rows) if r.kind == kpos and r.sign > 0]
            neg = [i for i, r in enumerate(limits.rows) if r.kind == kneg and r.sign < 0]
            ok = len(pos) == len(neg) and bool(pos)
            lower = []
            for ip, ineg in zip(pos, neg) if ok else ():
                rp, rn = limits.rows[ip], limits.rows[ineg]
                caps = [(float(r[ip][1]), float(r[ineg][1])) for r in rows]
                gains = [(float(r[ip][0]), float(r[ineg][0])) for r in rows]
                ok = (rp.name == rn.name and rp.joint == rn.joint and len(set(caps)) == 1
                      and all(gp == -gn and math.isfinite(gp) for gp, gn in gains))
                if not ok:
                    break
                lower.append(-caps[0][1] / caps[0][0])
            # the positive rows' places in the node function's output (push rows; torque rows of sign +1)
            of_kind = [i for i, r in enumerate(limits.rows) if r.kind == kpos]
            out[name] = (np.array(lower), [of_kind.index(i) for i in pos]) if ok else None
        return out

    def _at_point(self, label: str, node, control, h):
        """q, v, a (and the jerk: None here, `ExecutableOCP`'s control) at a checkpoint of an interval from its
        start node's local variables and its control: the exact double integrator at tau = h / 2 for the
        middle."""
        q, v, a = self._kinematics(node, control)
        if label == "middle":
            q, v = q + h / 2 * v + h ** 2 / 8 * a, v + h / 2 * a
        return q, v, a, None

    def _extra_rows(self, add, label, state, base, p, base_params, h) -> None:
        """Rows a variant adds to every checkpoint (`ExecutableOCP`: the force-rate rows); none here."""

    def _flow_rates(self, label, state, h, rates):
        """The actuator rates the flow rows hold at a checkpoint: the state's own here (the speeds are linear
        in an interval, so its ends and middle hold it)."""
        return rates

    def _base_param_count(self) -> int:
        """The base motion's parameters of a checkpoint at sea: B0 (15), its slope in T (15), T0."""
        return 31

    def _extra_families(self, layout) -> list:
        """Families a variant adds (`ExecutableOCP`: the force-rate jumps at the nodes); none here."""
        return []

    def _kinematics(self, node, acc):
        """q, v, a of a node's local variables (q, v) and its interval's a, or on the restricted path
        (s, s') and s'': q = q_a + s (q_b - q_a)."""
        n = self.crane.nq
        if self.path is None:
            return node[:n], node[n:], acc
        qa, qb = self.path
        d = ca.DM(qb - qa)
        return ca.DM(qa) + d * node[0], d * node[1], d * acc[0]

    def _checkpoint(self, label: str, objective: str, layout, base_params: int, row_params: int = 0):
        """The limits at one point of every interval (`label` start, end or middle) as a family's block:
        w = (node, a, T, pump slacks, energy slacks, peak), p = the base sample (B0, slope, T0) in a realised
        sea, or each row's reserve factor against the sea's probabilistic rows (`row_params` of them)."""
        crane, limits, N = self.crane, self.limits, self.N
        width = layout.blocks["node"].shape[0]
        acc_width = layout.blocks["acc"].shape[0]
        flows = label in ("start", "middle")
        energy = objective in ("energy", "weighted") and label in ("start", "end")
        peak = objective in ("peak", "weighted")
        m = len(limits.actuators)
        ncyl = len(limits.joints)
        parts = [("node", width), ("acc", acc_width), ("T", 1)]
        parts += [("ext", m)] if flows else []
        parts += [("power", ncyl)] if energy else []
        parts += [("peak", 1)] if peak else []
        extra_parts = self._checkpoint_parts(label, layout)
        parts += [(name, index.shape[0]) for name, index in extra_parts]
        w = ca.SX.sym("w", sum(k for _, k in parts))
        local, at = {}, 0
        for name, k in parts:
            local[name], at = w[at:at + k], at + k
        # p: the base sample (B0, slope, T0) at sea (or the rows' reserves), the payload, then 1/N (parameters,
        # not constants of the compiled code: one library serves every load and every N)
        p = ca.SX.sym("p", base_params + row_params + 2)
        T = local["T"]
        h = T * p[-1]
        q, v, a, jerk = self._at_point(label, local["node"], local["acc"], h)
        if base_params:
            B = p[0:15] + p[15:30] * (T - p[30])
            bv, ba, bg = B[0:6], B[6:12], B[12:15]
        else:
            bv, ba, bg = ca.DM.zeros(6), ca.DM.zeros(6), ca.DM([0, 0, -STANDARD_GRAVITY])
        push, pull, buck, drive, rates, power = self.node(q, v, a, bv, ba, bg, p[-2],
                                                          *self._node_extra(label, local, h))
        if row_params:      # each row keeps kappa_r |gain_r| sigma_r of its capacity for the sea
            held = self.row_share(q) * p[base_params:base_params + row_params]
            kinds = [row.kind for row in self.limits.rows]
            of = lambda kind: held[[i for i, k in enumerate(kinds) if k == kind]]    # noqa: E731
            push, pull, buck = push + of("push"), pull + of("pull"), buck + of("buckling")
            drive = drive + of("torque") if drive.shape[0] else drive
        where = {"start": "nodes", "end": "nodes", "middle": "middle of intervals"}[label]
        rows, lower, upper, groups = [], [], [], []

        def add(expr, lo, hi, group):
            k = expr.shape[0]
            rows.append(expr)
            lower.append(np.broadcast_to(lo, (k,)))
            upper.append(np.broadcast_to(hi, (k,)))
            groups.extend([group] * k)

        if label == "middle" and self.path is None:
            add(q, crane.lower, crane.upper, "joint limits (middle of intervals)")
        for name, pos, neg in (("cylinder force", push, pull), ("drive torque", drive, None)):
            if not pos.shape[0]:
                continue
            if self.two_sided[name] is not None:     # one row -1/k <= u+ <= 1 for u+ <= 1 and u- = -k u+ <= 1
                bound, positive = self.two_sided[name]
                add(pos[positive], bound, 1.0, f"{name} ({label} of intervals)")
            elif neg is None:
                add(pos, -np.inf, 1.0, f"{name} ({label} of intervals)")
            else:
                add(pos, -np.inf, 1.0, f"cylinder push ({label} of intervals)")
                add(neg, -np.inf, 1.0, f"cylinder pull ({label} of intervals)")
        add(buck, -np.inf, 1.0, f"rod buckling ({label} of intervals)")
        self._extra_rows(add, label, (q, v, a, jerk), (bv, ba, bg), p, base_params, h)
        if flows:
            rates = self._flow_rates(label, (q, v, a, jerk), h, rates)
            # |r| and the choice of piston or annulus area by a slack e >= max(r, 0) per actuator (rows
            # e - r >= 0 and the bound e >= 0): the oil A_out e + A_in (e - r) equals `models.limits.oil_flow`
            # at e = max(r, 0) and exceeds it above, so these rows are never weaker than the limit, exact
            # wherever a flow limit binds, and linear (a smoothed |r| has curvature 1/eps near rest, which
            # spoils the Hessian)
            ext = local["ext"]
            add(ext - rates, 0.0, np.inf, f"oil flow ({where})")
            oil = limits.actuator_flows([rates[k] for k in range(m)], SYMBOLIC, [ext[k] for k in range(m)])
            for name, flow, capacity in limits.flow_rows(oil):
                group = "pump flow" if name == "pump.flow" else f"{name[:-len('.valve')]} valve"
                add(flow / (self.capacity_factor * capacity), -np.inf, 1.0, f"{group} ({where})")
        if energy:      # the epigraph of max(0, F l'), in kW so that these rows are scaled like the others
            add(local["power"] - power / 1e3, 0.0, np.inf, "energy bound (objective)")
        if peak:        # the epigraph of the largest rod-force use
            add(ca.vertcat(push, pull, buck) - local["peak"], -np.inf, 0.0, "peak bound (objective)")
        function = ca.Function(f"{self._block_prefix}limits_{label}", [w, p], [ca.vertcat(*rows)])
        K = N
        node_of = {"start": np.arange(N), "end": np.arange(1, N + 1), "middle": np.arange(N)}[label]
        blocks = {"node": layout.blocks["node"][:, node_of], "acc": layout.blocks["acc"],
                  "T": np.full((1, K), layout.blocks["T"][0])}
        if flows:
            blocks["ext"] = layout.blocks[f"ext_{label}"]
        if energy:
            blocks["power"] = layout.blocks[f"power_{label}"]
        if peak:
            blocks["peak"] = np.full((1, K), layout.blocks["peak"][0])
        blocks.update(extra_parts)
        index = np.vstack([blocks[name] for name, _ in parts])
        lo, hi = np.concatenate(lower), np.concatenate(upper)
        return Family(f"limits_{label}", function, index, np.tile(lo[:, None], (1, K)),
                      np.tile(hi[:, None], (1, K)), groups,
                      _per_interval(N, np.zeros((base_params + row_params, K)), self.crane.load_mass))

    def _dynamics(self, layout) -> Family:
        """q'' = a (or, of `order` 3, the jerk j the control) integrated exactly on every interval: w = (node k,
        control k, node k + 1, T); the i-th derivative x_i at the interval's end is
        sum_{k >= i} h^(k - i) / (k - i)! x_k + h^(m - i) / (m - i)! u, m the order."""
        width, acc_width, N = layout.blocks["node"].shape[0], layout.blocks["acc"].shape[0], self.N
        w, inv_N = ca.SX.sym("w", 2 * width + acc_width + 1), ca.SX.sym("inv_N")
        x0, acc, x1, T = w[:width], w[width:width + acc_width], w[width + acc_width:-1], w[-1]
        h = T * inv_N
        rows = self._exact_rows(x0, acc, x1, h)
        node = layout.blocks["node"]
        index = np.vstack([node[:, :-1], layout.blocks["acc"], node[:, 1:], np.full((1, N), layout.blocks["T"][0])])
        zero = np.zeros((width, N))
        return Family("dynamics", ca.Function(f"{self._block_prefix}dynamics", [w, inv_N], [rows]), index, zero, zero,
                      ["dynamics"] * width, _per_interval(N))

    def _exact_rows(self, x0, control, x1, h):
        """The exact integrator's rows of one interval (`_dynamics`): x1 minus the states the control takes x0
        to in h."""
        m = self.order
        part = x0.shape[0] // m
        d = [x0[i * part:(i + 1) * part] for i in range(m)] + [control]
        return ca.vertcat(*[x1[i * part:(i + 1) * part] - sum(h ** (k - i) / math.factorial(k - i) * d[k]
                                                             for k in range(i, m + 1)) for i in range(m)])

    def _keep_out_family(self, layout, middle: bool) -> Family | None:
        """C and the boom tip outside every box at every node (or the middle of every interval): the smooth
        maximum over the six faces, log-sum-exp minus its overshoot log(6)/kappa, is positive (which implies
        the true maximum is)."""
        if not self.keep_out:
            return None
        crane, N, kappa = self.crane, self.N, 20.0
        frames = [crane.frames[f] for f in ("C", "boom_inner") if f in crane.frames]
        width, acc_width = layout.blocks["node"].shape[0], layout.blocks["acc"].shape[0]
        w, inv_N = ca.SX.sym("w", width + (acc_width + 1 if middle else 0)), ca.SX.sym("inv_N")
        if middle:
            q = self._at_point("middle", w[:width], w[width:width + acc_width], w[-1] * inv_N)[0]
        else:
            q = self._kinematics(w[:width], ca.SX.zeros(acc_width))[0]
        exprs, groups = [], []
        where = "middle of intervals" if middle else "nodes"
        for box in self.keep_out:
            for pos in frame_position_expressions(crane.model, q, frames):
                d = ca.vertcat(ca.DM(box.lower) - pos, pos - ca.DM(box.upper))
                exprs.append(ca.log(ca.sum1(ca.exp(kappa * d))) / kappa - math.log(6) / kappa)
                groups.append(f"keep-out box {box.name} ({where})")
        node = layout.blocks["node"]
        if middle:
            index = np.vstack([node[:, :-1], layout.blocks["acc"], np.full((1, N), layout.blocks["T"][0])])
        else:
            index = node
        K, m = index.shape[1], len(exprs)
        return Family("keep_out_middle" if middle else "keep_out_nodes",
                      ca.Function(f"{self._block_prefix}keep_out", [w, inv_N], [ca.vertcat(*exprs)]), index,
                      np.zeros((m, K)), np.full((m, K), np.inf), groups, _per_interval(N, np.zeros((0, K))))

    def _layout(self, objective: str) -> _Layout:
        """x for one objective: T, the states and accelerations (or s, s', s''), the pump slacks, the energy
        slacks, the peak; with their bounds (end conditions, joint ranges and speeds, slacks >= 0)."""
        N = self.N
        layout = _Layout()
        layout.add("T", (1,), 1e-2, self.T_max)
        self._state_layout(layout)
        m, ncyl = len(self.limits.actuators), len(self.limits.joints)
        for label in CHECKPOINTS:
            if label != "end":
                layout.add(f"ext_{label}", (m, N), 0.0)
            if objective in ("energy", "weighted") and label != "middle":
                layout.add(f"power_{label}", (ncyl, N), 0.0)
        if objective in ("peak", "weighted"):
            layout.add("peak", (1,))
        return layout

    def _state_layout(self, layout: _Layout) -> None:
        """The states and controls of x: q, v at the nodes and a per interval (or s, s', s''), with the end
        conditions, joint ranges and speeds; `node` and `acc` name a node's and an interval's variables."""
        crane, N, n = self.crane, self.N, self.crane.nq
        # the planners' share of the speed limits too: IPOPT holds a bound only to its tolerance, the check
        # allows none
        speed = self.capacity_factor * self.limits.speed_limit      # NO_LIMIT (inf): IPOPT's free bound
        if self.path is None:
            q_lo, q_hi = np.tile(crane.lower[:, None], (1, N + 1)), np.tile(crane.upper[:, None], (1, N + 1))
            q_lo[:, 0] = q_hi[:, 0] = self.q0
            q_lo[:, N] = q_hi[:, N] = self.q1
            v_lo, v_hi = np.tile(-speed[:, None], (1, N + 1)), np.tile(speed[:, None], (1, N + 1))
            v_lo[:, [0, N]] = v_hi[:, [0, N]] = 0.0
            nodes = [layout.add("q", (n, N + 1), q_lo, q_hi), layout.add("v", (n, N + 1), v_lo, v_hi)]
            if self.order == 3:         # the accelerations are states too, zero at both ends (`ExecutableOCP`)
                a_lo, a_hi = np.full((n, N + 1), -np.inf), np.full((n, N + 1), np.inf)
                a_lo[:, [0, N]] = a_hi[:, [0, N]] = 0.0
                nodes.append(layout.add("a", (n, N + 1), a_lo, a_hi))
            layout.blocks["node"] = np.vstack(nodes)
            layout.blocks["acc"] = layout.add("a" if self.order == 2 else "j", (n, N))
        else:
            qa, qb = self.path
            d = np.abs(qb - qa)
            sd_max = float(np.min(np.where(d > 0, speed / np.where(d > 0, d, 1.0), np.inf)))   # |d_j s'| <= speed_j
            s_lo, s_hi = np.zeros(N + 1), np.ones(N + 1)
            s_lo[0] = s_hi[0] = self.s_ends[0]
            s_lo[N] = s_hi[N] = self.s_ends[1]
            sd_lo, sd_hi = np.full(N + 1, -sd_max), np.full(N + 1, sd_max)
            sd_lo[[0, N]] = sd_hi[[0, N]] = 0.0
            nodes = [layout.add("s", (1, N + 1), s_lo[None], s_hi[None]),
                     layout.add("sd", (1, N + 1), sd_lo[None], sd_hi[None])]
            if self.order == 3:
                sdd_lo, sdd_hi = np.full(N + 1, -np.inf), np.full(N + 1, np.inf)
                sdd_lo[[0, N]] = sdd_hi[[0, N]] = 0.0
                nodes.append(layout.add("sdd", (1, N + 1), sdd_lo[None], sdd_hi[None]))
            layout.blocks["node"] = np.vstack(nodes)
            layout.blocks["acc"] = layout.add("sdd" if self.order == 2 else "sddd", (1, N))

    def _objective(self, objective: str, layout, weights: dict | None):
        """The objective as a function of x (SX): T, the energy (kJ, trapezoid over both ends of every
        interval), the peak use, or a weighted sum."""
        N = self.N
        if objective not in ("time", "energy", "peak", "weighted"):
            raise LiftplanError(f"unknown objective '{objective}'", key="--objective",
                                valid="time, energy, peak, weighted")

        def f(x):
            T = x[int(layout.blocks["T"][0])]
            h = T / N
            energy = 0
            for label in ("start", "end"):
                block = layout.blocks.get(f"power_{label}")
                if block is not None:
                    energy = energy + ca.sum1(x[block.ravel(order="F").tolist()])
            energy = energy * h / 2
            if objective == "time":
                return T
            peak = x[int(layout.blocks["peak"][0])] if "peak" in layout.blocks else 0
            if objective == "weighted":
                w = {"time": 1.0, "energy": 0.0, "peak": 0.0, **(weights or {})}
                return w["time"] * T + w["energy"] * energy + w["peak"] * peak
            # energy and peak leave directions the objective does not see (which of two equally cheap paths):
            # a small penalty on the accelerations, int |a|^2 dt / 10 (kJ-sized units, below 0.1 % of the
            # objective), picks the smoother one and keeps IPOPT's steps well posed
            acc = x[layout.blocks["acc"].ravel(order="F").tolist()]
            if self.path is not None:
                acc = acc * float(np.linalg.norm(self.path[1] - self.path[0]))
            smooth = ca.sumsqr(acc) * h / 10 / (1.0 if objective == "energy" else 1e3)
            return (energy if objective == "energy" else peak) + smooth

        return f

    def _penalised_objective(self, objective: str, layout, weights: dict | None, weight: float):
        """`LiftOCP`'s objective plus weight int |u / v_max|^2 dt (s), u each interval's control (the
        acceleration; `ExecutableOCP`'s jerk) over its joint's speed limit (the path's own scale on a
        restricted path): where no row binds, minimum time leaves the control free and IPOPT's iterates
        wander; the variants' small penalty (`JERK_WEIGHT`, `SWING_ACCELERATION_WEIGHT`) makes it unique."""
        base, N = LiftOCP._objective(self, objective, layout, weights), self.N
        speed = self.limits.speed_limit
        scale = np.where(np.isfinite(speed) & (speed > 0), speed, 1.0)
        if self.path is not None:
            qa, qb = self.path
            scale = np.array([1.0 / float(np.max(np.abs(qb - qa) / scale))])
        inverse = np.tile(1.0 / scale, N)

        def f(x):
            T = x[int(layout.blocks["T"][0])]
            u = x[layout.blocks["acc"].ravel(order="F").tolist()] * ca.DM(inverse)
            return base(x) + weight * ca.sumsqr(u) * T / N

        return f

    def _problem(self, objective: str, weights: dict | None, max_iter: int, print_level: int) -> _Problem:
        """The NLP for one objective, built (and its solver made) once and kept for later solves."""
        key = (objective, tuple(sorted((weights or {}).items())), max_iter, print_level)
        cached = self._problems.get(key)
        if cached is not None:
            return cached
        layout = self._layout(objective)
        objective_fn = self._objective(objective, layout, weights)
        base_params = self._base_param_count() if self.base_fn is not None else 0
        row_params = len(self.limits.rows) if self.sea_rows is not None else 0
        checkpoints = {label: self._checkpoint(label, objective, layout, base_params, row_params)
                       for label in CHECKPOINTS}
        families = [self._dynamics(layout), *checkpoints.values()]
        families += [f for f in (self._keep_out_family(layout, False), self._keep_out_family(layout, True)) if f]
        families += self._extra_families(layout)
        structured = self.derivatives == "structured"
        nlp = StructuredNLP(layout.size, families, objective_fn, compile=self.compile and structured,
                            name=f"ocp_{self.crane.name}", assemble=structured)
        # tol 1e-6 (= acceptable_tol): at 1e-8 the dual residual stalls near 1e-7 and half the iterations
        # end "solved to acceptable level" anyway; for minimum time the barrier's globalisation by the KKT
        # error (22 iterations where the filter takes 35, the same T to 1e-9); not for energy and peak at a
        # fixed duration, where it ends in a worse local optimum (+0.02 % energy) than the filter; MUMPS with
        # AMD ordering and no scaling of its own (the rows are fractions of capacities already)
        globalisation = "kkt-error" if objective in ("time", "weighted") else "obj-constr-filter"
        ipopt = {"print_level": print_level, "max_iter": max_iter, "tol": 1e-6, "acceptable_tol": 1e-6,
                 "mu_strategy": "adaptive", "adaptive_mu_globalization": globalisation,
                 "hessian_approximation": "exact", "sb": "yes", "linear_solver": "mumps",
                 "mumps_pivot_order": 0, "mumps_permuting_scaling": 0, "mumps_scaling": 0,
                 # MUMPS' workspace at 20 % above its estimate, not IPOPT's default 1000 %: the larger one is
                 # allocated and faulted in at every factorisation (a fifth of the solve here)
                 "mumps_mem_percent": 20,
                 # the step from MUMPS as it comes: no residual check and no iterative refinement (the same
                 # iterates here, 10 to 15 % faster; convergence is judged on the NLP itself)
                 "fast_step_computation": "yes", "min_refinement_steps": 0,
                 **self.solver_options.get("ipopt", {})}
        casadi = {"expand": not structured, **self.solver_options.get("casadi", {})}
        callback = _IterationCallback(layout.size, nlp.ng, nlp.np, lambda: [f() for f in self._progress])
        options = {**casadi, "iteration_callback": callback}
        problem = _Problem(layout, families, nlp, nlp.solver(ipopt, options), checkpoints, callback)
        if self.base_fn is not None or self.sea_rows is not None:
            # the re-solves at sea start from the last solution and its multipliers, near the barrier's end
            # (the base samples move with T - T0, a fraction of a percent of T)
            warm = {"warm_start_init_point": "yes", "mu_init": 1e-6, "warm_start_bound_push": 1e-9,
                    "warm_start_bound_frac": 1e-9, "warm_start_slack_bound_push": 1e-9,
                    "warm_start_slack_bound_frac": 1e-9, "warm_start_mult_bound_push": 1e-9}
            problem.warm_solver = nlp.solver({**ipopt, **warm}, options)
        self._problems[key] = problem
        return problem

    # --- solving ----------------------------------------------------------------------------
    def warm_start(self, t, q, v, a) -> None:
        """Initial guess from another plan (toppra's), resampled at the OCP's nodes; the accelerations are
        taken from the resampled velocities so that the guess satisfies the integrator closely."""
        t, q, v = (np.asarray(x, float) for x in (t, q, v))
        duration = float(t[-1] - t[0])
        nodes = np.linspace(t[0], t[-1], self.N + 1)
        qs = np.stack([np.interp(nodes, t, q[:, j]) for j in range(q.shape[1])], axis=1)
        vs = np.stack([np.interp(nodes, t, v[:, j]) for j in range(v.shape[1])], axis=1)
        acc = np.diff(vs, axis=0) / (duration / self.N)
        # (block, value, power of the time scale in it: a stretch by k divides it by k^power)
        if self.path is not None:       # s from the joint that moves most along the path
            qa, qb = self.path
            k = int(np.argmax(np.abs(qb - qa)))
            d = (qb - qa)[k]
            guess = [("s", (qs[:, k] - qa[k]) / d, 0), ("sd", vs[:, k] / d, 1), ("sdd", acc[:, k] / d, 2)]
        else:
            guess = [("q", qs.T, 0), ("v", vs.T, 1), ("a", acc.T, 2)]
        h = duration / self.N
        at = {"start": (qs[:-1], vs[:-1]),
              "middle": (qs[:-1] + h / 2 * vs[:-1] + h ** 2 / 8 * acc, vs[:-1] + h / 2 * acc)}
        for label, (qk, vk) in at.items():
            rates = np.stack(self.limits.rates(qk, vk), axis=0)
            guess.append((f"ext_{label}", np.maximum(rates, 0), 1))
        self._guess, self._guess_duration = guess, duration

    def _initial_point(self, problem: _Problem, objective: str, duration: float | None):
        """x0 from the warm start (at a fixed duration stretched in time: speeds / k, accelerations / k^2), the
        slacks on the guess (energy on max(0, power), the peak on the largest use); the variables' bounds
        (T fixed at a fixed duration) and T's index."""
        layout = problem.layout
        fixed = objective in ("energy", "peak")
        k = duration / self._guess_duration if fixed else 1.0
        x0 = np.zeros(layout.size)
        for name, value, power in self._guess:
            if name in layout.blocks:
                x0[layout.blocks[name]] = value / k ** power
        T_index = int(layout.blocks["T"][0])
        x0[T_index] = self._guess_duration * k
        lbx, ubx = layout.bounds()
        if fixed:
            lbx[T_index] = ubx[T_index] = duration
        if objective != "time":
            points = self._points(x0, layout, float(x0[T_index]))
            for label in ("start", "end"):
                if f"power_{label}" in layout.blocks:
                    power = np.asarray(self.node.map(self.N)(*points[label])[5])
                    x0[layout.blocks[f"power_{label}"]] = np.maximum(power / 1e3, 0)
            if "peak" in layout.blocks:
                x0[layout.blocks["peak"][0]] = self._peak(points)
        return x0, lbx, ubx, T_index

    def warm_start_rows(self, objective: str = "time") -> dict[str, np.ndarray]:
        """Every row of the NLP at the warm start, by constraint group (the names a failed solve reports),
        followed by the rows' lower and upper bounds, and the variables' bounds (lower, then upper) by what
        they hold, as "<group> (bounds)": the limits as the OCP holds them, before IPOPT moves anything."""
        if not hasattr(self, "_guess"):
            raise LiftplanError("the OCP needs a warm start (LiftOCP.warm_start) first")
        problem = self._problem(objective, None, 500, 0)
        x0, lbx, ubx, T_index = self._initial_point(problem, objective, None)
        self._set_row_reserves(problem, x0)
        g = np.asarray(problem.nlp.g_function(x0, self._set_base(problem, float(x0[T_index]))), float).ravel()
        lbg, ubg = problem.nlp.bounds()
        out: dict[str, list] = {}
        for family, offset in zip(problem.families, problem.nlp.row_offset):
            for values in (g, lbg, ubg):
                block = values[offset:offset + family.rows * family.copies].reshape(family.copies, family.rows)
                for i, group in enumerate(family.groups):
                    out.setdefault(group, []).append(block[:, i])
        for name, index in problem.layout.blocks.items():
            if name not in ("node", "acc"):    # aliases of q, v (or s, s') and a (or s'')
                i = index.ravel()
                out.setdefault(f"{self._BOUND_GROUPS.get(name, name)} (bounds)", []).extend([lbx[i], ubx[i]])
        return {group: np.concatenate(rows) for group, rows in out.items()}

    def _points(self, x: np.ndarray, layout, T0: float | None = None) -> dict:
        """q, v, a, the base inputs and the payload at every checkpoint of a solution x: label -> (q, v, a, bv,
        ba, bg, payload), each (dim, N): the node function's inputs."""
        N = self.N
        T = float(x[layout.blocks["T"][0]])
        points = self._point_states(x, layout, T / N)
        out = {}
        for label, (q, v, a) in points.items():
            if self.base_fn is None:
                base = (np.zeros((6, N)), np.zeros((6, N)), np.tile([[0.0], [0.0], [-STANDARD_GRAVITY]], (1, N)))
            else:
                B0, slope = self._base_sample(label, T0 if T0 is not None else T)
                B = B0 + slope * (T - (T0 if T0 is not None else T))
                base = (B[0:6], B[6:12], B[12:15])
            out[label] = (q, v, a) + base + (np.full((1, N), float(self.crane.load_mass)),)
        return out

    def _point_states(self, x: np.ndarray, layout, h: float) -> dict:
        """q, v, a at every checkpoint of a solution x: label -> (q, v, a), each (n, N)."""
        if self.path is None:
            Q, V, A = (x[layout.blocks[k]] for k in ("q", "v", "a"))
        else:
            qa, qb = self.path
            d = (qb - qa)[:, None]
            Q, V, A = qa[:, None] + d * x[layout.blocks["s"]], d * x[layout.blocks["sd"]], d * x[layout.blocks["sdd"]]
        return {"start": (Q[:, :-1], V[:, :-1], A), "end": (Q[:, 1:], V[:, 1:], A),
                "middle": (Q[:, :-1] + h / 2 * V[:, :-1] + h ** 2 / 8 * A, V[:, :-1] + h / 2 * A, A)}

    _CENTRES = {"start": 0.0, "end": 1.0, "middle": 0.5}

    def _base_sample(self, label: str, T0: float) -> tuple[np.ndarray, np.ndarray]:
        """The base motion at the points c T0 / N of a checkpoint label and its slope in T, (c / N) B'(t):
        B(c T / N) ~ B0 + slope (T - T0), exact at T = T0."""
        c = np.arange(self.N) + self._CENTRES[label]
        t = np.clip(self.start_time + c * T0 / self.N, self.start_time, self.start_time + self.T_max)
        value, rate = self._base_slope.map(len(c))(t)
        return np.asarray(value), np.asarray(rate) * (c / self.N)

    def _set_row_reserves(self, problem: _Problem, x: np.ndarray) -> float:
        """Against the probabilistic rows: the joint torque each row keeps for the sea at every checkpoint,
        kappa_r sigma_r of its sea part at the state of x there (`SeaRows.statistics`, the Coriolis part at
        that state's joint velocities; kappa_r `SeaRows.factor` at its up-crossing rate): numbers, not
        expressions, so that the blocks stay small (with sigma as an expression of (q, v) the compiler did not
        finish the blocks' Hessians within its 300 s); `solve` solves again from the solution until they hold
        at its own states (ROW_RESERVE_TOL). Returns the largest change of a reserve, as a share of the
        largest reserve."""
        if self.sea_rows is None:
            return 0.0
        rows, terms = self.limits.rows, path_terms(self.crane)
        change, top = 0.0, 0.0
        for label, (q, v, *_) in self._points(x, problem.layout).items():
            q, v = q.T, v.T
            sigma, rate = self.sea_rows.statistics(self.crane, rows, q, terms.sensitivities(q), v)
            new = (self.sea_rows.factor(rate) * sigma).T
            params = problem.checkpoints[label].params
            change = max(change, float(np.max(np.abs(new - params[:len(rows)]))))
            top = max(top, float(np.max(new)))
            params[:len(rows)] = new
        return change / top if top > 0 else 0.0

    def _set_base(self, problem: _Problem, T0: float) -> np.ndarray:
        """p: the base motion's samples and slopes at the points c T0 / N (module docstring)."""
        if self.base_fn is not None:
            for label, family in problem.checkpoints.items():
                B0, slope = self._base_sample(label, T0)
                family.params[:31] = np.vstack([B0, slope, np.full((1, self.N), T0)])
        return problem.nlp.parameters()

    def solve(self, objective: str = "time", *, duration: float | None = None, weights: dict | None = None,
              max_iter: int = 500, print_level: int = 0) -> OCPResult:
        """Solve for `objective`: "time", "energy" or "peak" (the last two at a fixed `duration`, default
        1.5 x the warm start's), or "weighted" with weights {"time": w_t, "energy": w_e (per kJ), "peak": w_u},
        from the warm start. A failed solve returns success False with IPOPT's status and the violated
        constraint groups, not an exception."""
        if not hasattr(self, "_guess"):
            raise LiftplanError("the OCP needs a warm start (LiftOCP.warm_start) before solving")
        fixed = objective in ("energy", "peak")
        if fixed and duration is None:
            duration = 1.5 * self._guess_duration
        if fixed and not (duration is not None and duration > 0):
            raise LiftplanError(f"lift duration {duration}", key="duration", valid="> 0 s")
        # the first solve of a problem builds it and its derivatives (and compiles them, once per crane)
        preparing = Step("OCP: building the problem and its derivatives")
        problem = self._problem(objective, weights, max_iter, print_level)
        layout = problem.layout
        x0, lbx, ubx, T_index = self._initial_point(problem, objective, duration)
        lbg, ubg = problem.nlp.bounds()
        T0 = float(x0[T_index])
        self._set_row_reserves(problem, x0)
        bar = Progress(0, "OCP: IPOPT iterations")
        interrupted = []

        def each_iteration():
            try:
                preparing.finish()
                bar.update()
            except KeyboardInterrupt:       # Ctrl-C or SIGTERM (the CLI's handler) while IPOPT runs
                interrupted.append(True)
                raise

        self._progress[:] = [each_iteration]
        t0 = time.perf_counter()
        iterations, nlp_time = 0, 0.0
        lam = {}
        try:
            for attempt in range(MAX_BASE_RESOLVES):
                p = self._set_base(problem, T0)
                solver = problem.warm_solver if attempt else problem.solver
                sol = solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, **lam)
                stats = solver.stats()
                success = bool(stats.get("success", False))
                iterations += int(stats.get("iter_count", 0))
                nlp_time += float(stats.get("t_wall_total", math.nan))
                x = np.asarray(sol["x"], float).ravel()
                Tv = float(x[T_index])
                # the base motion was sampled at T0, the rows' reserves at the last states: solved again from
                # this solution until T0 is T and the reserves are those of its own states
                if (not success or (self.base_fn is None and self.sea_rows is None)
                        or (self.base_fn is not None and abs(Tv - T0) <= BASE_RESAMPLE_TOL * Tv)
                        or (self.sea_rows is not None and self._set_row_reserves(problem, x) <= ROW_RESERVE_TOL)):
                    break
                x0, T0 = x, Tv
                lam = {"lam_x0": sol["lam_x"], "lam_g0": sol["lam_g"]}
            else:
                success, stats = False, {"return_status": f"the lift's duration did not settle within "
                                                          f"{MAX_BASE_RESOLVES} solves (the base motion sampled at T0, or the rows' "
                                                          "reserves at the last states)"}
        finally:
            self._progress[:] = []
            preparing.finish()
            bar.close()
        if interrupted:              # IPOPT reports it as a failed solve: it is not one
            raise KeyboardInterrupt
        elapsed = time.perf_counter() - t0
        status = stats.get("return_status", "solver failed")
        points = self._points(x, layout, T0)
        q, v = points["start"][0], points["start"][1]
        Q = np.concatenate([q, points["end"][0][:, -1:]], axis=1)
        V = np.concatenate([v, points["end"][1][:, -1:]], axis=1)
        A = self._node_accelerations(points)
        violations = [] if success else self._violations(
            problem, x, np.asarray(problem.nlp.g_function(x, p), float).ravel(), lbx, ubx, lbg, ubg)
        ends = [np.maximum(np.asarray(self.node.map(self.N)(*points[k])[5]), 0).sum() for k in ("start", "end")]
        work = float(sum(ends) * Tv / self.N / len(ends))
        return self._finish(OCPResult(success, status, np.linspace(0, Tv, self.N + 1), Q.T, V.T, A.T, Tv, work,
                                      self._peak(points), iterations, elapsed, violations, nlp_time=nlp_time,
                                      jerk=self._jerk(x, layout)), x, layout)

    def _finish(self, result: OCPResult, x: np.ndarray, layout) -> OCPResult:
        """What a variant adds to the result from the solution x (`SwingOCP`: the pins' states); nothing here."""
        return result

    def _node_accelerations(self, points: dict) -> np.ndarray:
        """The acceleration at every node (n, N + 1): each interval's own, the last repeated at the end."""
        return np.concatenate([points["start"][2], points["start"][2][:, -1:]], axis=1)

    def _jerk(self, x, layout) -> np.ndarray | None:
        """The jerk per interval (N, n) of a variant that has it as its control (`ExecutableOCP`); None here."""
        return None

    def _peak(self, points: dict) -> float:
        """The largest rod-force use (push, pull, buckling) at the checkpoints the OCP holds."""
        out = self.node.map(self.N)
        return max(float(np.max(np.asarray(u))) for label in CHECKPOINTS for u in out(*points[label])[:3]
                   if u.shape[0])

    # the variables' bounds by what they hold, for a failed solve's report
    _BOUND_GROUPS = {"q": "joint limits and end poses", "v": "joint speeds and rest at the ends",
                     "s": "path parameter and end poses", "sd": "joint speeds and rest at the ends", "T": "duration",
                     "ext_start": "oil flow (nodes)", "ext_middle": "oil flow (middle of intervals)",
                     "power_start": "energy bound (objective)", "power_end": "energy bound (objective)"}

    def _violations(self, problem: _Problem, x, g, lbx, ubx, lbg, ubg) -> list:
        """(constraint group, largest violation) of a failed solve, largest first; a row or variable that is
        not a number counts as violated without bound (inf)."""
        excess: dict[str, float] = {}

        def worst(value, lower, upper) -> np.ndarray:
            with np.errstate(invalid="ignore"):
                below = np.where(np.isfinite(lower), lower - value, -np.inf)
                above = np.where(np.isfinite(upper), value - upper, -np.inf)
            return np.where(np.isnan(value), np.inf, np.maximum(np.maximum(below, above), 0.0))

        for name, index in problem.layout.blocks.items():
            if name in ("node", "acc"):        # aliases of q, v (or s, s') and a (or s'')
                continue
            i = index.ravel()
            group = self._BOUND_GROUPS.get(name, name)
            excess[group] = max(excess.get(group, 0.0), float(np.max(worst(x[i], lbx[i], ubx[i]), initial=0.0)))
        rows = worst(g, lbg, ubg)
        for family, offset in zip(problem.families, problem.nlp.row_offset):
            block = rows[offset:offset + family.rows * family.copies].reshape(family.copies, family.rows)
            for i, group in enumerate(family.groups):
                excess[group] = max(excess.get(group, 0.0), float(np.max(block[:, i])))
        return sorted(((k, v) for k, v in excess.items() if v > 1e-6), key=lambda kv: -kv[1])


def pareto(ocp: LiftOCP, fastest: OCPResult, factors=(1.15, 1.3, 1.5, 1.75, 2.0)) -> list[OCPResult]:
    """Time-energy Pareto front: the minimum-time lift, then minimum energy at the fixed durations
    factor x its time (factors > 1: at exactly the minimum time the feasible set is a single motion)."""
    if any(f <= 1.0 for f in factors):
        raise LiftplanError(f"Pareto factors {factors}", key="factors", valid="all > 1 (x the minimum time)")
    return [fastest] + [ocp.solve("energy", duration=f * fastest.duration) for f in factors]


JERK_WEIGHT = 1e-4     # s^3: the executable OCP jerk penalty (`ExecutableOCP._objective`)
# The force-rate rows hold at three points of an interval; the rate, the force's derivative, moves between them
# more than the force does (at 30 intervals of the default lift, 0.13 % above its bound at 100 Hz): the rows
# keep 1 % of the bound back, so that the check finds the rate within it everywhere
FORCE_RATE_SHARE = 0.99


class ExecutableOCP(LiftOCP):
    """The lift as an optimal control problem a valve-controlled crane can execute (issue 22): the jerk is the
    control, constant on each interval, and q, q', q'' the states (integrated exactly: q''' = j), the
    accelerations zero at both ends (no force step into the lift or out of it), and at the start, end and
    middle of every interval a row bounding each cylinder's force rate (`models.limits.force_rate_row`):

        -1 <= (dF/dt) / (c force_rate_limit(F, f)) <= 1,

    F = tau_j / J_l the rod force, dF/dt its time derivative along the motion and the base's (the directional
    derivative of F(q, q', q'', base) along (q', q'', j, base')), f the oil column's natural frequency
    (`Limits.oil_column`; the mass it moves from M_jj = d tau_j / d q''_j, the mass matrix's diagonal, exact for
    the rigid-body dynamics) and c the planners' capacity share. The bound is the lower of the cylinder's
    capacity within one oil-column period and a pressure-rate limit (the crane file's, or `pressure_rate`,
    Pa/s, the lift file's; the lower of the two). Every other limit as `LiftOCP`; the acceleration is now
    continuous, piecewise linear, so the force has no step anywhere.

    In one realised sea the base's rate B'(t) at each point enters the force rate as parameters, sampled at T0
    like the base itself; against the probabilistic rows the force rate is that of the level base's mean load
    (each row's sea reserve is held as in `LiftOCP`, its rate is not)."""

    order = 3
    _block_prefix = "executable_"
    _BOUND_GROUPS = {**LiftOCP._BOUND_GROUPS, "a": "accelerations (zero at both ends)",
                     "sdd": "path accelerations (zero at both ends)"}

    def __init__(self, crane: Crane, pickup, transport, *, pressure_rate: float | None = None, **options):
        super().__init__(crane, pickup, transport, **options)
        if pressure_rate is not None:
            if not (math.isfinite(pressure_rate) and pressure_rate > 0):
                raise LiftplanError(f"pressure rate {pressure_rate!r} Pa/s", key="pressure_rate",
                                    valid="a number > 0 (Pa/s)")
            sizes = CylinderSizes.from_crane(crane)
            own = sizes.pressure_rate if sizes.pressure_rate is not None else np.full(len(sizes.names), np.inf)
            self.limits = Limits.of(crane, sizes=replace(sizes, pressure_rate=np.minimum(own, pressure_rate)))
        self.rate = self._rate_function()

    def _rate_function(self) -> ca.Function:
        """(q, v, a, j, base, base') -> each cylinder's force-rate row over the capacity share (class docstring):
        the symbolic path of `models.limits`."""
        crane, limits = self.crane, self.limits
        n, sym = crane.nq, ca.SX.sym
        q, v, a, j, payload = sym("q", n), sym("v", n), sym("a", n), sym("j", n), sym("payload")
        base = [sym("bv", 6), sym("ba", 6), sym("bg", 3)]
        rate = [sym("dbv", 6), sym("dba", 6), sym("dbg", 3)]
        tau = symbolic_payload_inverse_dynamics(crane)(q, v, a, *base, payload)
        L, J = limits.kinematics(q, SYMBOLIC)
        # the rod force as the check has it: times the lift's load factor (`Limits.load_factor`)
        force = factored_load(limits.rod_forces(q, tau, SYMBOLIC, J), limits.load_factor)
        force_rate = ca.jtimes(force, ca.vertcat(q, v, a, *base), ca.vertcat(v, a, j, *rate))
        inertia = ca.diag(ca.jacobian(tau, a))    # M_jj: the torque is affine in q'' with the mass matrix as slope
        frequency = ca.vertcat(*limits.oil_column(L, J, inertia, SYMBOLIC)[2])
        rows = limits.force_rate_rows(force, force_rate, frequency, SYMBOLIC, either_direction=True)
        out = ca.vertcat(*rows) / (self.capacity_factor * FORCE_RATE_SHARE) if rows else ca.SX(0, 1)
        # where the jerk jumps by dj at a node, the force's rate jumps by (M dj)_j / J_l: M dj the torque
        # `rod_forces` turns into a rod force, as for tau itself
        dj = sym("dj", n)
        jump = factored_load(limits.rod_forces(q, ca.mtimes(ca.jacobian(tau, a), dj), SYMBOLIC, J), limits.load_factor)
        jumps = limits.force_rate_jump_rows(jump, frequency, SYMBOLIC)
        self.rate_jump = ca.Function("force_rate_jump", [q, dj, payload],
                                     [ca.vertcat(*jumps) if jumps else ca.SX(0, 1)])
        return ca.Function("force_rate", [q, v, a, j, *base, *rate, payload], [out])

    def _state_layout(self, layout: _Layout) -> None:
        """`LiftOCP`'s, and the jerk before the start and after the end (zero: at rest, `j_rest`)."""
        super()._state_layout(layout)
        layout.add("j_rest", (layout.blocks["acc"].shape[0], 1), 0.0, 0.0)

    def _extra_families(self, layout) -> list:
        """The force rate's jump at every node, from the jerk before it to the jerk after it (at rest before the
        start and after the end): the oil column's ring it leaves within `models.limits.RING_SHARE` of the
        weaker direction's capacity (`models.limits.force_rate_jump_row`)."""
        if not len(self.limits.joints):
            return []
        width, cw, N = layout.blocks["node"].shape[0], layout.blocks["acc"].shape[0], self.N
        w = ca.SX.sym("w", width + 2 * cw)
        q = self._kinematics(w[:width], w[width:width + cw])[0]
        dj = w[width + cw:] - w[width:width + cw]
        if self.path is not None:
            dj = ca.DM(self.path[1] - self.path[0]) * dj[0]
        p = ca.SX.sym("p", 1)           # the payload (kg), a parameter as in the checkpoints
        rows = self.rate_jump(q, dj, p[0])
        acc, rest = layout.blocks["acc"], layout.blocks["j_rest"]
        index = np.vstack([layout.blocks["node"], np.hstack([rest, acc]), np.hstack([acc, rest])])
        K, m = N + 1, rows.shape[0]
        return [Family("force_rate_jumps", ca.Function(f"{self._block_prefix}force_rate_jumps", [w, p], [rows]),
                       index, np.full((m, K), -1.0), np.full((m, K), 1.0), ["cylinder force rate jumps (nodes)"] * m,
                       np.full((1, K), float(self.crane.load_mass)))]

    # --- the transcription's switch: states q, v, a; control j -------------------------------------
    def _kinematics(self, node, control):
        n = self.crane.nq
        if self.path is None:
            return node[:n], node[n:2 * n], node[2 * n:]
        qa, qb = self.path
        d = ca.DM(qb - qa)
        return ca.DM(qa) + d * node[0], d * node[1], d * node[2]

    def _at_point(self, label: str, node, control, h):
        """q, v, a and the jerk at a checkpoint: the exact triple integrator at tau = h / 2 for the middle."""
        q, v, a = self._kinematics(node, control)
        j = control if self.path is None else ca.DM(self.path[1] - self.path[0]) * control[0]
        if label == "middle":
            q, v, a = (q + h / 2 * v + h ** 2 / 8 * a + h ** 3 / 48 * j, v + h / 2 * a + h ** 2 / 8 * j,
                       a + h / 2 * j)
        return q, v, a, j

    @staticmethod
    def _control_speed(state, h):
        """The middle Bezier control point of the speeds on an interval, v0 + h / 2 a0 = v(h / 2) - h^2 / 8 j: the
        speed, quadratic in time, lies in the convex hull of v0, this point and v1 (Bernstein's form), so a limit
        held at the two nodes and here holds all along the interval, and so does a convex function of the speed
        (the oil flow of a rate, A_out max(r, 0) + A_in max(-r, 0), and its sum, the pump's)."""
        _, v, _, j = state
        return v - h ** 2 / 8 * j

    def _flow_rates(self, label, state, h, rates):
        """The flow rows in the middle of an interval at the speeds' control point (`_control_speed`; the
        cylinders' transmissions at the middle pose): with those at the nodes they hold the whole interval."""
        if label != "middle":
            return rates
        return ca.vertcat(*self.limits.rates(state[0], self._control_speed(state, h), SYMBOLIC))

    def _extra_rows(self, add, label, state, base, p, base_params, h) -> None:
        """Each cylinder's force-rate row at this checkpoint (class docstring), and in the middle of an interval
        the joint speeds at their control point (`_control_speed`; quadratic in time inside an interval now,
        the nodes' bounds alone no longer hold them)."""
        q, v, a, j = state
        if label == "middle":
            speed = self.capacity_factor * self.limits.speed_limit
            finite = np.flatnonzero(np.isfinite(speed))
            control = self._control_speed(state, h)
            if self.path is not None:
                finite = finite[np.abs(self.path[1] - self.path[0])[finite] > 0]
            if finite.size:
                add(ca.vertcat(*[control[int(i)] / float(speed[i]) for i in finite]), -1.0, 1.0,
                    "joint speeds (middle of intervals)")
        if not len(self.limits.joints):
            return
        rate = p[31:46] if base_params else ca.DM.zeros(15)
        add(self.rate(q, v, a, j, *base, rate[0:6], rate[6:12], rate[12:15], p[-2]), -1.0, 1.0,
            f"cylinder force rate ({label} of intervals)")

    def _base_param_count(self) -> int:
        """B0, its slope in T, T0 (`LiftOCP`) and the base's rate B'(t) (15) at each point."""
        return 46

    def _set_base(self, problem: _Problem, T0: float) -> np.ndarray:
        if self.base_fn is not None:
            for label, family in problem.checkpoints.items():
                c = np.arange(self.N) + self._CENTRES[label]
                t = np.clip(self.start_time + c * T0 / self.N, self.start_time, self.start_time + self.T_max)
                family.params[31:46] = np.asarray(self._base_slope.map(len(c))(t)[1])
        return super()._set_base(problem, T0)

    def _point_states(self, x: np.ndarray, layout, h: float) -> dict:
        Q, V, A, Jk = self._states(x, layout)
        return {"start": (Q[:, :-1], V[:, :-1], A[:, :-1]), "end": (Q[:, 1:], V[:, 1:], A[:, 1:]),
                "middle": (Q[:, :-1] + h / 2 * V[:, :-1] + h ** 2 / 8 * A[:, :-1] + h ** 3 / 48 * Jk,
                           V[:, :-1] + h / 2 * A[:, :-1] + h ** 2 / 8 * Jk, A[:, :-1] + h / 2 * Jk)}

    def _states(self, x: np.ndarray, layout):
        """q, v, a at the nodes (n, N + 1) and the jerk per interval (n, N) of a solution x."""
        if self.path is None:
            return tuple(x[layout.blocks[k]] for k in ("q", "v", "a", "j"))
        qa, qb = self.path
        d = (qb - qa)[:, None]
        return (qa[:, None] + d * x[layout.blocks["s"]], d * x[layout.blocks["sd"]], d * x[layout.blocks["sdd"]],
                d * x[layout.blocks["sddd"]])

    def _node_accelerations(self, points: dict) -> np.ndarray:
        return np.concatenate([points["start"][2], points["end"][2][:, -1:]], axis=1)

    def _objective(self, objective: str, layout, weights: dict | None):
        """`LiftOCP`'s objective plus JERK_WEIGHT int |j / v_max|^2 dt (s, each joint's jerk over its speed
        limit): minimum time leaves the jerk free wherever no row binds (singular arcs, on which IPOPT's
        iterates chatter between nodes); the small penalty makes the jerk unique there and smooths the force's
        rate where it changes (what the oil column sees)."""
        return self._penalised_objective(objective, layout, weights, JERK_WEIGHT)

    def _jerk(self, x, layout) -> np.ndarray:
        return self._states(x, layout)[3].T

    def warm_start(self, t, q, v, a) -> None:
        """Initial guess from another plan (toppra's, or the OCP's of piecewise-constant accelerations), resampled
        at the nodes: q, v and a there (a zero at both ends), the jerk from the accelerations' differences."""
        t, q, v, a = (np.asarray(x, float) for x in (t, q, v, a))
        duration = float(t[-1] - t[0])
        nodes = np.linspace(t[0], t[-1], self.N + 1)
        qs, vs, acc = (np.stack([np.interp(nodes, t, x[:, j]) for j in range(x.shape[1])], axis=1) for x in (q, v, a))
        acc[[0, -1]] = 0.0
        h = duration / self.N
        jerk = np.diff(acc, axis=0) / h
        if self.path is not None:
            qa, qb = self.path
            k = int(np.argmax(np.abs(qb - qa)))
            d = (qb - qa)[k]
            guess = [("s", (qs[:, k] - qa[k]) / d, 0), ("sd", vs[:, k] / d, 1), ("sdd", acc[:, k] / d, 2),
                     ("sddd", jerk[:, k] / d, 3)]
        else:
            guess = [("q", qs.T, 0), ("v", vs.T, 1), ("a", acc.T, 2), ("j", jerk.T, 3)]
        at = {"start": (qs[:-1], vs[:-1]),
              "middle": (qs[:-1] + h / 2 * vs[:-1] + h ** 2 / 8 * acc[:-1], vs[:-1] + h / 2 * acc[:-1])}
        for label, (qk, vk) in at.items():
            rates = np.stack(self.limits.rates(qk, vk), axis=0)
            guess.append((f"ext_{label}", np.maximum(rates, 0), 1))
        self._guess, self._guess_duration = guess, duration


# the swing OCP (`SwingOCP`); its end conditions are `load.swing`'s bounds (models.limits.RESIDUAL_SWING_*)
SWING_RK4_STEPS = 1                  # RK4 steps per interval for the pins (omega h ~ 0.2 at N = 100)
SWING_ACCELERATION_WEIGHT = 1e-4     # s^3: the swing OCP's acceleration penalty (`SwingOCP._objective`)


def scaled_pendulum(crane: Crane, factor: float) -> Crane:
    """The crane with its hanging load's pendulum `factor` times as long: every offset below pin 1 (pin 2's from
    pin 1, the hanging bodies' centres of mass from their pins) scaled, masses and the inertias about the
    centres of mass kept; the actuated model (q, the limits) as it is. What a planner robust to the pendulum's
    length plans against besides the nominal (`SwingOCP(pendulum_factors=...)`)."""
    if crane.hanging is None:
        raise LiftplanError(f"crane '{crane.name}' has no hanging load", file=crane.source, key="tip.hanging")
    if not (math.isfinite(factor) and factor > 0):
        raise LiftplanError(f"pendulum factor {factor!r}", key="pendulum_factors", valid="numbers > 0")
    s = crane.hanging
    model = pin.Model(s.model)
    pins = set(int(i) for i in s.passive)
    for j in range(1, model.njoints):
        if model.idx_qs[j] not in pins:
            continue
        if j != s.pivot_full_joint:
            placement = model.jointPlacements[j]
            model.jointPlacements[j] = pin.SE3(placement.rotation, factor * placement.translation)
        inertia = model.inertias[j]
        model.inertias[j] = pin.Inertia(inertia.mass, factor * inertia.lever, inertia.inertia)
    return replace(crane, hanging=replace(s, model=model))


class _Pendulum:
    """One model of the hanging load the swing OCP integrates: its hybrid dynamics (`symbolic_hybrid_dynamics`),
    the pins hanging still at both ends, M_pp and K_pp at the end and the residual energy bound E_max
    (`SwingOCP`'s class docstring)."""

    def __init__(self, crane: Crane, q0, q1, residual_angle: float, residual_rate: float, hybrid=None):
        self.crane, self.hybrid = crane, (symbolic_hybrid_dynamics(crane) if hybrid is None else hybrid)
        self.npas = len(crane.hanging.passive)
        self.start, self.end = hanging_still(crane, q0), hanging_still(crane, q1)
        self.M, self.K = self._linearised(q1, self.end)
        Ki, Mi = np.linalg.inv(self.K), np.linalg.inv(self.M)
        self.E_max = float(min(np.min(residual_angle ** 2 / (2 * np.diag(Ki))),
                               np.min(residual_rate ** 2 / (2 * np.diag(Mi)))))

    def _linearised(self, q, q_p) -> tuple[np.ndarray, np.ndarray]:
        """M_pp and K_pp of the pins at rest at (q, q_p), the crane at rest, the base level: M_pp from
        Pinocchio's CRBA of the full tree, K_pp = M_pp (-d a_p / d q_p) from the hybrid dynamics."""
        s = self.crane.hanging
        M = pin.crba(s.model, s.model.createData(), s.full(q, q_p))
        M_pp = M[np.ix_(s.passive, s.passive)]
        M_pp = np.triu(M_pp) + np.triu(M_pp, 1).T       # crba fills the upper triangle
        qp = ca.SX.sym("qp", self.npas)
        zero = ca.DM.zeros(self.crane.nq)
        a_p = self.hybrid(ca.DM(q), zero, zero, qp, ca.DM.zeros(self.npas), *_calm_base())[0]
        A = -np.asarray(ca.Function("dap", [qp], [ca.jacobian(a_p, qp)])(q_p), float)
        K = M_pp @ A
        return M_pp, 0.5 * (K + K.T)

    def energy(self, y):
        """E / E_max at the end (class docstring of `SwingOCP`) of the pins' y = (q_p, v_p) (CasADi)."""
        p = self.npas
        d, v = y[:p] - self.end, y[p:]
        return (0.5 * ca.mtimes([v.T, ca.DM(self.M), v]) + 0.5 * ca.mtimes([d.T, ca.DM(self.K), d])) / self.E_max

    def rk4(self, y, q0, v0, a, h, steps: int):
        """The pins' state (q_p, v_p) after h under the actuated motion q0 + tau v0 + tau^2 / 2 a (`SwingOCP`'s
        class docstring): `steps` classical Runge-Kutta steps, the base level and still."""
        p, base = self.npas, _calm_base()
        dt = h / steps

        def rate(state, tau):
            a_p = self.hybrid(q0 + tau * v0 + tau ** 2 / 2 * a, v0 + tau * a, a, state[:p], state[p:], *base)[0]
            return ca.vertcat(state[p:], a_p)

        for i in range(steps):
            tau = i * dt
            k1 = rate(y, tau)
            k2 = rate(y + dt / 2 * k1, tau + dt / 2)
            k3 = rate(y + dt / 2 * k2, tau + dt / 2)
            k4 = rate(y + dt * k3, tau + dt)
            y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return y


def _calm_base():
    """The base inputs of calm water: level and still."""
    return ca.DM.zeros(6), ca.DM.zeros(6), ca.DM([0.0, 0.0, -STANDARD_GRAVITY])


class SwingOCP(LiftOCP):
    """The lift of a hanging load as an optimal control problem (issue 21 item 3): `LiftOCP` with the load's
    passive pins (q_p, v_p) as further states at every node, so that the plan sets the load down still.

    Why on `LiftOCP` (piecewise-constant accelerations) and not `ExecutableOCP` (jerk): the swing is steered by
    the timing of the acceleration's steps (the switching-time view of anti-sway), which the accelerations as
    controls have already; the jerk's force-rate rows are another question and would double the block sizes.

    The pins' equations are `models.hanging`'s hybrid dynamics (`symbolic_hybrid_dynamics`): the actuated
    joints prescribed, the pins free, no torque at them but their viscous damping,

        M_pp(q) q_p'' = -(h_p(q, q', base) + M_pa(q) q_a'') - D q_p',

    integrated on every interval by `rk4_steps` classical Runge-Kutta steps under the interval's exact actuated
    motion q_a(tau) = q_k + tau v_k + tau^2 / 2 a_k, v_a(tau) = v_k + tau a_k (the same polynomial the
    actuated rows integrate exactly): the dynamics rows of the pins are y_{k+1} - RK4^m(y_k; q_a, v_a, a_k, h),
    y = (q_p, v_p). The limit checkpoints hold the cylinder and drive rows with the actuated torques of the
    same hybrid dynamics, tau_a = (RNEA(q, q', [a_a; a_p]))_a, the swing's inertial loads included; at the
    middle of an interval the pins' state is the cubic Hermite interpolant of both nodes' (`_node_extra`).

    Boundary conditions: the load hangs still at the start (q_p = `models.hanging.hanging_still` of the pick-up
    pose, v_p = 0); at set-down the free swing left is bounded, one row on its energy about the hanging-still
    pose q_e of the end pose, linearised (the crane at rest after the end, M_pp and K_pp = M_pp (-d a_p / d q_p)
    there, both constant):

        E = 1/2 v_p^T M_pp v_p + 1/2 (q_p - q_e)^T K_pp (q_p - q_e) <= E_max,
        E_max = min_i min(theta_max^2 / (2 (K_pp^-1)_ii), omega_max^2 / (2 (M_pp^-1)_ii)),

    since on the ellipsoid E the largest |q_p,i - q_e,i| is sqrt(2 E (K^-1)_ii) and the largest |v_p,i|
    sqrt(2 E (M^-1)_ii), and E is conserved by the undamped swing and only lost to the damping: every pin's
    angle from hanging still stays within theta_max (`residual_angle`, rad) and its rate within omega_max
    (`residual_rate`, rad/s) all the time after set-down, what `planner.check` reports as the residual swing
    (to the linearisation: these are fractions of a degree); by default `load.swing`'s bounds
    (`models.limits.RESIDUAL_SWING_ANGLE`, 0.5 deg, and `RESIDUAL_SWING_RATE`, 1.5 deg/s), so that the check
    finds `load.swing` within 100 %. Optionally (`swing_bound`, rad) the pendulum line's
    angle from the vertical at every node within a bound (clearance during the lift).

    Robust to the pendulum's length (`pendulum_factors`, e.g. (0.8, 1.25)): the load's pins integrated also for
    the pendulum that many times as long (`scaled_pendulum`), each with its own pin states (hanging still at
    its start) and its own residual-energy row at the end (the same bounds), their torques not held (the
    nominal's are): the plan sets down still whichever of those pendulums hangs there, and the ones between
    (the residual is smooth in the length) - a multi-model form of the robust (ZVD-like) shaper.

    The sea: against the probabilistic rows (`sea_rows`) as `LiftOCP` (every row keeps kappa_r sigma_r of its
    capacity, the reserves at the rigid equivalent's sea parts), with the pins' dynamics in calm water, a level
    base: the sea's own random swing is not planned, it is the check's and the Monte Carlo's (the plan is
    judged there with the realised base moving the pins). A realised base motion (`base`) is refused."""

    _block_prefix = "swing_"
    _BOUND_GROUPS = {**LiftOCP._BOUND_GROUPS, "qp": "swing pins (hanging still at the start)",
                     "vp": "swing pin rates (at rest at the start)"}

    def __init__(self, crane: Crane, pickup, transport, *, residual_angle: float = RESIDUAL_SWING_ANGLE,
                 residual_rate: float = RESIDUAL_SWING_RATE, swing_bound: float | None = None,
                 rk4_steps: int = SWING_RK4_STEPS, pendulum_factors: tuple = (), **options):
        if crane.hanging is None:
            raise LiftplanError(f"crane '{crane.name}' has no hanging load: the swing OCP needs one",
                                file=crane.source, key="tip.hanging", valid="a crane file with [tip] hanging = true")
        if options.get("base") is not None:
            raise LiftplanError("the swing OCP plans against the sea's probabilistic rows, not in one realised base "
                                "motion (its pins would have to see the base's motion)", key="sea.method",
                                valid='"rows" (the default) for a hanging load')
        for value, key in ((residual_angle, "residual_angle"), (residual_rate, "residual_rate")):
            if not (math.isfinite(value) and value > 0):
                raise LiftplanError(f"{key} {value!r}", key=key, valid="a number > 0 (rad, rad/s)")
        if swing_bound is not None and not (math.isfinite(swing_bound) and 0 < swing_bound < math.pi / 2):
            raise LiftplanError(f"swing bound {swing_bound!r}", key="swing_bound", valid="0 < bound < pi/2 (rad)")
        if not (isinstance(rk4_steps, (int, np.integer)) and 1 <= rk4_steps <= 20):
            raise LiftplanError(f"rk4_steps {rk4_steps!r}", key="rk4_steps", valid="an integer 1 to 20")
        self.npas = len(crane.hanging.passive)
        self.residual_angle, self.residual_rate, self.swing_bound = residual_angle, residual_rate, swing_bound
        self.rk4_steps = int(rk4_steps)
        self.pendulum_factors = tuple(float(f) for f in pendulum_factors)
        models = [crane] + [scaled_pendulum(crane, f) for f in self.pendulum_factors]
        self.hybrid = symbolic_hybrid_dynamics(crane)        # before LiftOCP builds its node function
        super().__init__(crane, pickup, transport, **options)
        self.pendulums = [_Pendulum(c, self.q0, self.q1, residual_angle, residual_rate,
                                    self.hybrid if k == 0 else None) for k, c in enumerate(models)]
        n, p, sym = crane.nq, self.npas, ca.SX.sym
        y, q0, v0, a, h = sym("y", 2 * p), sym("q0", n), sym("v0", n), sym("a", n), sym("h")
        self._steps = [ca.Function("swing_interval", [y, q0, v0, a, h], [m.rk4(y, q0, v0, a, h, self.rk4_steps)])
                       for m in self.pendulums]

    # --- the transcription: node = (q, v, then q_p, v_p of each pendulum) (or s, s', ...) -------------
    @property
    def _passive_width(self) -> int:
        return 2 * self.npas * (1 + len(self.pendulum_factors))

    def _state_layout(self, layout: _Layout) -> None:
        super()._state_layout(layout)
        N, p = self.N, self.npas
        passive = []
        for k, m in enumerate(self.pendulums):
            q_lo, q_hi = np.full((p, N + 1), -math.pi), np.full((p, N + 1), math.pi)
            q_lo[:, 0] = q_hi[:, 0] = m.start
            v_lo, v_hi = np.full((p, N + 1), -np.inf), np.full((p, N + 1), np.inf)
            v_lo[:, 0] = v_hi[:, 0] = 0.0
            suffix = "" if k == 0 else f"_{k}"
            passive += [layout.add(f"qp{suffix}", (p, N + 1), q_lo, q_hi),
                        layout.add(f"vp{suffix}", (p, N + 1), v_lo, v_hi)]
        layout.blocks["node"] = np.vstack([layout.blocks["node"], *passive])

    def _kinematics(self, node, acc):
        return super()._kinematics(node[:node.shape[0] - self._passive_width], acc)

    def _exact_rows(self, x0, control, x1, h):
        """The actuated joints' exact rows (`LiftOCP`) and each pendulum's RK4 rows (class docstring)."""
        k = x0.shape[0] - self._passive_width
        rows = [super()._exact_rows(x0[:k], control, x1[:k], h)]
        q0, v0, a = self._kinematics(x0, control)
        for m in self.pendulums:
            width = 2 * m.npas
            rows.append(x1[k:k + width] - m.rk4(x0[k:k + width], q0, v0, a, h, self.rk4_steps))
            k += width
        return ca.vertcat(*rows)

    def _torques(self, q, v, a, bv, ba, bg, payload) -> tuple:
        """The actuated torques of the hybrid dynamics (class docstring), the pins' (q_p, v_p) as inputs; the
        payload is the crane's own in its full tree (`Crane.with_load`), the input unused: one library per
        payload here."""
        qp, vp = ca.SX.sym("qp", self.npas), ca.SX.sym("vp", self.npas)
        return self.hybrid(q, v, a, qp, vp, bv, ba, bg)[1], [qp, vp]

    def _node_extra(self, label: str, local: dict, h) -> tuple:
        """The nominal pins' (q_p, v_p) at a checkpoint: the node's own at the start and end of an interval; in
        the middle the cubic Hermite interpolant of both nodes' (q_p, v_p) at h / 2,
        q_m = (q_k + q_k+1) / 2 + h / 8 (v_k - v_k+1), v_m = 3 / (2 h) (q_k+1 - q_k) - (v_k + v_k+1) / 4
        (error O(h^4), (omega h)^4 / 384 of the swing at most: 5e-6 at N = 100; a half RK4 step from the start
        costs four more hybrid dynamics in the block, 7 times its Hessian's time)."""
        node, p = local["node"], self.npas
        k = node.shape[0] - self._passive_width
        y = node[k:k + 2 * p]
        if label != "middle":
            return y[:p], y[p:]
        y1 = local["next_pins"]
        return _hermite_middle(y[:p], y[p:], y1[:p], y1[p:], h)

    def _checkpoint_parts(self, label: str, layout) -> list:
        """The middle of an interval: its end node's nominal pins too (`_node_extra`)."""
        if label != "middle":
            return []
        return [("next_pins", np.vstack([layout.blocks["qp"], layout.blocks["vp"]])[:, 1:])]

    def _extra_families(self, layout) -> list:
        """Each pendulum's residual-energy row at the last node (class docstring) and, with a swing bound, the
        nominal pendulum line's angle from the vertical at every node after the first."""
        p, N = self.npas, self.N
        node = layout.blocks["node"]
        width = node.shape[0]
        y = ca.SX.sym("y", self._passive_width)
        energy = ca.vertcat(*[m.energy(y[2 * p * i:2 * p * (i + 1)]) for i, m in enumerate(self.pendulums)])
        count = len(self.pendulums)
        none = ca.SX.sym("p", 0)
        groups = ["residual swing at set-down (energy)"] + [f"residual swing at set-down, pendulum x {f:g} (energy)"
                                                             for f in self.pendulum_factors]
        out = [Family("swing_residual", ca.Function(f"{self._block_prefix}residual", [y, none], [energy]),
                      node[width - self._passive_width:, N:N + 1], np.full((count, 1), -np.inf), np.ones((count, 1)),
                      groups, np.zeros((0, 1)))]
        if self.swing_bound is not None:
            w = ca.SX.sym("w", width)
            q = self._kinematics(w, ca.SX.zeros(self.crane.nq if self.path is None else 1))[0]
            zero = ca.DM.zeros(self.crane.nq)
            k = width - self._passive_width
            line = self.hybrid(q, zero, zero, w[k:k + p], ca.DM.zeros(p), *_calm_base())[2]
            cosine = -line[2] / ca.norm_2(line)        # the line against gravity, -z of the level base
            out.append(Family("swing_bound", ca.Function(f"{self._block_prefix}bound", [w, none], [cosine]),
                              node[:, 1:], np.full((1, N), math.cos(self.swing_bound)), np.full((1, N), np.inf),
                              ["swing angle during the lift"], np.zeros((0, N))))
        return out

    # --- numbers at a solution ----------------------------------------------------------------
    def _points(self, x: np.ndarray, layout, T0: float | None = None) -> dict:
        """`LiftOCP`'s points, each followed by the nominal pins' (q_p, v_p) there (the middle: `_node_extra`'s)."""
        out = super()._points(x, layout, T0)
        QP, VP = x[layout.blocks["qp"]], x[layout.blocks["vp"]]
        h = float(x[layout.blocks["T"][0]]) / self.N
        passive = {"start": (QP[:, :-1], VP[:, :-1]), "end": (QP[:, 1:], VP[:, 1:]),
                   "middle": _hermite_middle(QP[:, :-1], VP[:, :-1], QP[:, 1:], VP[:, 1:], h)}
        return {label: value + passive[label] for label, value in out.items()}

    def _finish(self, result: OCPResult, x: np.ndarray, layout) -> OCPResult:
        result.passive = (x[layout.blocks["qp"]].T.copy(), x[layout.blocks["vp"]].T.copy())
        return result

    def warm_start(self, t, q, v, a) -> None:
        """`LiftOCP`'s warm start, and every pendulum's pin states at the nodes by the OCP's own integrator along
        the guess's piecewise-constant accelerations (hanging still at the start): a guess without defects in
        the pins' rows."""
        super().warm_start(t, q, v, a)
        t, q, v = (np.asarray(x, float) for x in (t, q, v))
        nodes = np.linspace(t[0], t[-1], self.N + 1)
        qs = np.stack([np.interp(nodes, t, q[:, j]) for j in range(q.shape[1])], axis=0)
        vs = np.stack([np.interp(nodes, t, v[:, j]) for j in range(v.shape[1])], axis=0)
        h = (t[-1] - t[0]) / self.N
        acc = np.diff(vs, axis=1) / h
        for i, (m, step) in enumerate(zip(self.pendulums, self._steps)):
            y = np.r_[m.start, np.zeros(self.npas)]
            states = [y]
            for k in range(self.N):
                y = np.asarray(step(y, qs[:, k], vs[:, k], acc[:, k], h), float).ravel()
                states.append(y)
            Y = np.array(states).T
            suffix = "" if i == 0 else f"_{i}"
            self._guess += [(f"qp{suffix}", Y[:self.npas], 0), (f"vp{suffix}", Y[self.npas:], 1)]

    def _objective(self, objective: str, layout, weights: dict | None):
        """`LiftOCP`'s objective plus SWING_ACCELERATION_WEIGHT int |a / v_max|^2 dt (s, each joint's
        acceleration over its speed limit): with the swing's end condition minimum time is no longer unique
        where no row binds (many switching patterns leave the same swing), and IPOPT's iterates wander along
        those directions (51 iterations where 22 do with it, at +0.02 % lift time); the small penalty picks one."""
        return self._penalised_objective(objective, layout, weights, SWING_ACCELERATION_WEIGHT)


def _hermite_middle(q0, v0, q1, v1, h):
    """(q, v) at h / 2 of the cubic Hermite interpolant through (q0, v0) at 0 and (q1, v1) at h."""
    return (q0 + q1) / 2 + h / 8 * (v0 - v1), 3 / (2 * h) * (q1 - q0) - (v0 + v1) / 4
