"""Optimal control of the whole lift with the vessel moving, CasADi + IPOPT.

toppra fixes the path and sees the sea only as a time-invariant envelope; here
the path is free and the base motion is a known function of time (a seeded
seakeeping realisation, a forecast or a measured record, starting at a chosen
time in it).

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

The base motion enters as numbers, not as a function inside the NLP: sampled at each point's time
c T0 / N with its time derivative, B = B(c T0 / N) + (c / N) B' (T - T0) (exact at T = T0), and the
problem solved again from its solution with T0 = T until |T - T0| <= 1e-4 T. Rows of one variable
(end conditions, joint ranges and speeds, slacks >= 0) are IPOPT's bounds; the two directions of a rod
force or a drive torque are one two-sided row.

Limits, at both ends and the middle of every interval (q and the flows are not linear inside an
interval; the middle catches what a joint limit, a keep-out box or the pump would lose between nodes),
every one the symbolic path of `models.limits` (the same expressions as the check):

* cylinder rod force F_i = tau_j / J_l,i(q) within [-pull, min(push, buckling(l_i(q)))];
* drive torques (the slew) within their capacity;
* the pump: sum_a (A_out e_a + A_in x_a) <= Q_pump over every actuator a (cylinders: A1, A2 and
  r_a = l'_a = J_l v; the slew drive: its oil per radian D both ways and r_a = q'_slew), r_a = e_a - x_a,
  e, x >= 0: |r| and the choice of piston or annulus area, both non-smooth,
  become linear in two slack variables per cylinder and node (exact at the
  solution, see `_pump_flow`), better for IPOPT than a smoothed |x|, whose
  curvature near rest (1/eps) spoils the Hessian; each cylinder's valve flow in the same form;
* joint position and speed limits; optional keep-out boxes for C and the boom tip;
* start and end at rest relative to the deck (v = 0 at both ends).

Objectives: `time` (T); `energy`, the hydraulic energy delivered to the
cylinders, E = int sum_i max(0, F_i l'_i) dt: an ideal load-sensing supply gives
each cylinder its flow at the pressure it needs, and an overrunning load
(F l' < 0, held by its counterbalance valve) takes none (a real single
load-sensing pump, checked in `planner.loads`, works at the highest of those
pressures and spends more, but what lowers one lowers the other); `peak`, the largest rod-force
utilisation; weighted sums of the three; and a time-energy Pareto sweep
(`pareto`), minimum energy at fixed durations from the minimum time upwards.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from liftplan.models.basemotion import STANDARD_GRAVITY, BaseMotion
from liftplan.models.crane import Crane
from liftplan.models.dynamics import frame_position_expressions, symbolic_inverse_dynamics
from liftplan.models.errors import LiftplanError
from liftplan.models.limits import SYMBOLIC

from .path import KeepOutBox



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

    @property
    def feasible(self) -> bool:
        return self.success

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, v, a at any times: the exact piecewise-constant-acceleration motion of the transcription."""
        times = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), 0.0, self.duration)
        N = len(self.t) - 1
        h = self.duration / N
        k = np.minimum((times / h).astype(int), N - 1)
        tau = (times - k * h)[:, None]
        a = self.a[k]
        return self.q[k] + tau * self.v[k] + 0.5 * tau ** 2 * a, self.v[k] + tau * a, a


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


MAX_BASE_RESOLVES = 12         # solves of one OCP at sea, T0 moved to the last T each time
BASE_RESAMPLE_TOL = 1e-4       # |T - T0| <= tol T ends them


def _path_parameter(qa, qb, q, key: str) -> float:
    """s with q = qa + s (qb - qa), for an end of a restricted path; it must lie on the path."""
    d = qb - qa
    s = float(np.dot(q - qa, d) / np.dot(d, d))
    if not np.allclose(qa + s * d, q, rtol=0, atol=1e-9):
        raise LiftplanError(f"the {key} pose is not on the restricted path", key=key,
                            valid="a pose qa + s (qb - qa), 0 <= s <= 1")
    return s


class LiftOCP:
    """The lift as an optimal control problem (module docstring), built once, solved for an objective."""

    def __init__(self, crane: Crane, pickup, transport, *, N: int = 100, base: BaseMotion | None = None,
                 start_time: float = 0.0, horizon: float | None = None, keep_out: tuple[KeepOutBox, ...] = (),
                 path: tuple | None = None, capacity_factor: float = 1.0, check_interval_ends: bool = True):
        if crane.system is None or not crane.cylinders:
            raise LiftplanError(f"crane '{crane.name}' has no cylinder data: the OCP needs a parameter file",
                                file=crane.source)
        self.crane, self.N, self.capacity_factor = crane, N, capacity_factor
        self.limits = crane.default_data().limits
        self.flow_split: dict = {}
        self.q0, self.q1 = np.asarray(pickup, float), np.asarray(transport, float)
        n = crane.nq
        self.base, self.start_time = base, start_time
        self.horizon = horizon
        opti = ca.Opti()
        self.opti = opti
        self.T = opti.variable()
        if path is None:
            self.Q, self.V, self.A = opti.variable(n, N + 1), opti.variable(n, N + 1), opti.variable(n, N)
            Q, V, A = self.Q, self.V, self.A
        else:   # restricted to the straight joint-space path q = q_a + s (q_b - q_a)
            qa, qb = (np.asarray(x, float) for x in path)
            self.S, self.SD, self.SDD = opti.variable(1, N + 1), opti.variable(1, N + 1), opti.variable(1, N)
            d = ca.DM(qb - qa)
            Q = ca.repmat(ca.DM(qa), 1, N + 1) + d @ self.S
            V, A = d @ self.SD, d @ self.SDD
            self.Q, self.V, self.A = Q, V, A
            opti.subject_to(opti.bounded(0, self.S, 1))
        h = self.T / N
        self.groups = {}

        def constrain(name, expr_lo_hi):
            lo, expr, hi = expr_lo_hi
            opti.subject_to(opti.bounded(lo, expr, hi))
            self.groups[name] = (lo, expr, hi)

        # exact integration of q'' = a on every interval
        if path is None:
            opti.subject_to(Q[:, 1:] == Q[:, :-1] + h * V[:, :-1] + h ** 2 / 2 * A)
            opti.subject_to(V[:, 1:] == V[:, :-1] + h * A)
        else:
            opti.subject_to(self.S[:, 1:] == self.S[:, :-1] + h * self.SD[:, :-1] + h ** 2 / 2 * self.SDD)
            opti.subject_to(self.SD[:, 1:] == self.SD[:, :-1] + h * self.SDD)
        if path is None:
            opti.subject_to(Q[:, 0] == self.q0)
            opti.subject_to(Q[:, N] == self.q1)
            opti.subject_to(V[:, 0] == 0)
            opti.subject_to(V[:, N] == 0)
        else:
            # the end conditions on s itself: written on q, each joint would give s its own bound, equal only
            # to the last bit (IPOPT's simple-bound detection then finds lower > upper)
            s0, s1 = (_path_parameter(qa, qb, x, key) for x, key in ((self.q0, "pickup"), (self.q1, "transport")))
            opti.subject_to(self.S[0, 0] == s0)
            opti.subject_to(self.S[0, N] == s1)
            opti.subject_to(self.SD[0, 0] == 0)
            opti.subject_to(self.SD[0, N] == 0)
        # the free final time stays inside the sea record the base motion is read from
        self.T_max = float(horizon) if (base is not None and horizon is not None) else 600.0
        opti.subject_to(opti.bounded(1e-2, self.T, self.T_max))
        lo = np.where(np.isfinite(crane.lower), crane.lower, -1e3)
        hi = np.where(np.isfinite(crane.upper), crane.upper, 1e3)
        # q(t) is quadratic on an interval: its middle as well as its ends inside the range
        middle_q = Q[:, :-1] + h / 2 * V[:, :-1] + h ** 2 / 8 * A
        if path is None:
            constrain("joint limits", (ca.repmat(ca.DM(lo), 1, N + 1), Q, ca.repmat(ca.DM(hi), 1, N + 1)))
            constrain("joint limits (middle of intervals)", (ca.repmat(ca.DM(lo), 1, N), middle_q,
                                                              ca.repmat(ca.DM(hi), 1, N)))
        # the planners' share of the speed limits too: IPOPT holds a bound only to its tolerance (1e-8), and
        # the check allows none
        speed = ca.repmat(ca.DM(capacity_factor * np.where(crane.velocity_limit > 0, crane.velocity_limit, 1e3)),
                          1, N + 1)
        constrain("joint speeds", (-speed, V, speed))

        # node terms (use of every limit, cylinder speeds and powers) as one function mapped over the nodes,
        # at the start and the end of every interval with its acceleration and, when the base moves, also
        # at its middle: the sea's own variation within an interval is then checked too
        node = self._node_function(capacity_factor)
        self.node = node
        two_sided = self._two_sided_rows()
        base_fn = _base_functions(base, start_time, self.T_max if base is not None else 60.0)
        self.base_fn = base_fn
        # each point at t = c T / N, c its place in intervals
        points = {"start": (Q[:, :-1], V[:, :-1], np.arange(N, dtype=float)),
                  "end": (Q[:, 1:], V[:, 1:], np.arange(1, N + 1, dtype=float)),
                  "middle": (middle_q, V[:, :-1] + h / 2 * A, np.arange(N) + 0.5)}
        if not check_interval_ends:
            points = {"start": points["start"]}
        self.force_use, self.power = [], {}
        # the base motion outside the NLP: sampled at t0 = c T0 / N with its slope in T,
        # B(c T / N) ~ B(t0) + (c / N) B'(t0) (T - T0), exact at T = T0; `solve` re-solves with T0 = T until
        # they agree (a B-spline inside the expanded graph costs most of the Hessian, and its rows would
        # hide the simple bounds from IPOPT)
        self.T0 = opti.parameter() if base_fn is not None else None
        self._base_samples = []
        for label, (Qe, Ve, c) in points.items():
            if base_fn is None:
                BV = ca.DM.zeros(6, N)
                BA = ca.DM.zeros(6, N)
                BG = ca.repmat(ca.DM([0, 0, -STANDARD_GRAVITY]), 1, N)
            else:
                B0, slope = opti.parameter(15, N), opti.parameter(15, N)
                self._base_samples.append((c, B0, slope))
                B = B0 + slope * (self.T - self.T0)     # (15, N)
                BV, BA, BG = B[0:6, :], B[6:12, :], B[12:15, :]
            push_use, pull_use, buck_use, drive_use, rates, power = node.map(N)(Qe, Ve, A, BV, BA, BG)
            for name, pos, neg in (("cylinder force", push_use, pull_use), ("drive torque", drive_use, None)):
                if not pos.shape[0]:
                    continue
                if two_sided[name] is not None:     # one row -1/k <= u+ <= 1 for u+ <= 1 and u- = -k u+ <= 1
                    lower, positive = two_sided[name]
                    constrain(f"{name} ({label} of intervals)",
                              (ca.repmat(ca.DM(lower), 1, N), pos[positive, :], 1))
                elif neg is None:
                    constrain(f"{name} ({label} of intervals)", (-ca.inf, pos, 1))
                else:
                    constrain(f"cylinder push ({label} of intervals)", (-ca.inf, pos, 1))
                    constrain(f"cylinder pull ({label} of intervals)", (-ca.inf, neg, 1))
            constrain(f"rod buckling ({label} of intervals)", (-ca.inf, buck_use, 1))
            if label in ("start", "middle"):   # the last node is at rest: no flow
                self._pump_flow(rates, label)
            self.force_use += [push_use, pull_use, buck_use]
            self.power[label] = power
        self.h = h
        if base_fn is not None:
            t = ca.MX.sym("t")
            self._base_slope = ca.Function("base_slope", [t], [base_fn(t), ca.jacobian(base_fn(t), t)])
        for box in keep_out:
            self._keep_out(box, Q, "nodes")
            self._keep_out(box, middle_q, "middle of intervals")
        self._problems: dict = {}
        # overrides of the solver settings {"casadi": {...}, "ipopt": {...}} (the bench's baseline), set
        # before the first solve
        self.solver_options: dict = {}

    def _node_function(self, capacity_factor: float) -> ca.Function:
        """(q, v, a, base) -> push, pull and buckling use of every cylinder, drive-torque use (both signs),
        the rate of every oil consumer (`Limits.rates`) and the power F l' (W) of every cylinder: the
        symbolic path of the crane's `models.limits.Limits`."""
        crane, limits = self.crane, self.limits
        n = crane.nq
        sym, xp = ca.SX.sym, SYMBOLIC
        q, v, a, bv, ba, bg = sym("q", n), sym("v", n), sym("a", n), sym("bv", 6), sym("ba", 6), sym("bg", 3)
        tau = symbolic_inverse_dynamics(crane)(q, v, a, bv, ba, bg)
        L, J = limits.kinematics(q, xp)
        use = {"push": [], "pull": [], "buckling": [], "torque": []}
        for row, (gain, cap) in zip(limits.rows, limits.force_rows(q, xp, L, J)):
            use[row.kind].append(gain * tau[row.joint] / (capacity_factor * cap))
        rates = limits.rates(q, v, xp, J)
        power = [tau[int(j)] / J[i] * (J[i] * v[int(j)]) for i, j in enumerate(limits.joints)]
        stack = [ca.vertcat(*use[k]) if use[k] else ca.SX(0, 1) for k in ("push", "pull", "buckling", "torque")]
        return ca.Function("node_limits", [q, v, a, bv, ba, bg],
                           stack + [ca.vertcat(*rates) if rates else ca.SX(0, 1), ca.vertcat(*power)])

    def _set_base(self, opti, T0: float) -> None:
        """The base motion's samples and slopes at the points c T0 / N (see __init__)."""
        if self.T0 is None:
            return
        opti.set_value(self.T0, T0)
        for c, B0, slope in self._base_samples:
            t = np.clip(self.start_time + c * T0 / self.N, self.start_time, self.start_time + self.T_max)
            value, rate = self._base_slope.map(len(c))(t)
            opti.set_value(B0, np.asarray(value))
            opti.set_value(slope, np.asarray(rate) * (c / self.N))

    def _two_sided_rows(self) -> dict:
        """Where the two directions of a limit are one row: for the cylinder force (push and pull rows) and
        the drive torque (both signs), the lower bounds -1/k and the rows u+ of the positive direction such
        that the negative direction's use is u- = -k u+ with k constant (gains +-g, constant capacities, as
        `models.limits.Limits.force_rows` gives them); None where the rows do not allow it. Two one-sided
        rows, each with its own slack in IPOPT, become one two-sided row: fewer rows, the same feasible set."""
        limits = self.limits
        pairs = {"cylinder force": (("push", "pull"), []), "drive torque": (("torque", "torque"), [])}
        states = [self.q0, self.q1, 0.5 * (self.q0 + self.q1)]
        rows = [limits.force_rows(q) for q in states]
        out = {}
        for name, ((kpos, kneg), _) in pairs.items():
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

    def _energy(self, opti):
        """The work the cylinders take from the oil, int sum_i max(0, F_i l'_i) dt in kJ, trapezoid over
        both ends of every interval. max(0, .) by its epigraph: slack powers P >= 0, P >= F l' (in kW, so
        that these rows are scaled like the others), exact at the minimum the energy objective seeks, and
        smooth, unlike max. Returns the energy and the slacks with their powers (for the initial guess)."""
        total, slacks = 0, []
        for label in ("start", "end"):
            power = self.power.get(label)
            if power is None:
                continue
            P = opti.variable(*power.shape)
            opti.subject_to(ca.vec(P) >= 0)
            opti.subject_to(ca.vec(P - power / 1e3) >= 0)
            total = total + ca.sum1(ca.sum2(P))
            slacks.append((P, power / 1e3))
        return total * self.h / 2, slacks

    def _pump_flow(self, rates, label: str) -> None:
        """The pump's flow and each valve's at nodes 0..N-1 (the last node is at rest) or at the middle of
        every interval: each actuator's rate r = e - x split into its extending and retracting parts
        e, x >= 0 (slack variables), the flow A_out e + A_in x (`models.limits.oil_flow`). Exact where
        e x = 0, and a solution never gains from both being positive (it would only spend flow), so this
        linear form replaces |r| without smoothing."""
        opti, limits = self.opti, self.limits
        m = len(limits.actuators)
        ext, ret = opti.variable(m, self.N), opti.variable(m, self.N)
        opti.subject_to(ca.vec(ext) >= 0)
        opti.subject_to(ca.vec(ret) >= 0)
        opti.subject_to(rates == ext - ret)
        a_out = ca.DM([act.area_out for act in limits.actuators])
        a_in = ca.DM([act.area_in for act in limits.actuators])
        flows = ca.diag(a_out) @ ext + ca.diag(a_in) @ ret
        flow = ca.sum1(flows) / (self.capacity_factor * limits.pump_flow)
        opti.subject_to(flow <= 1)
        where = "nodes" if label == "start" else "middle of intervals"
        self.groups[f"pump flow ({where})"] = (-ca.inf, flow, 1)
        for k, act in enumerate(limits.actuators):
            if math.isfinite(act.valve_flow):
                valve = flows[k, :] / (self.capacity_factor * act.valve_flow)
                opti.subject_to(valve <= 1)
                self.groups[f"{act.name} valve ({where})"] = (-ca.inf, valve, 1)
        self.flow_split[label] = (ext, ret)

    def _keep_out(self, box: KeepOutBox, Q, where: str) -> None:
        """C and the boom tip outside the box at every node: the smooth maximum over the six faces,
        log-sum-exp minus its overshoot log(6)/kappa, is positive (which implies the true maximum is)."""
        crane = self.crane
        kappa = 20.0
        frames = [crane.frames[f] for f in ("C", "boom_inner") if f in crane.frames]
        q = ca.SX.sym("q", crane.nq)
        exprs = []
        for p in frame_position_expressions(crane.model, q, frames):
            d = ca.vertcat(ca.DM(box.lower) - p, p - ca.DM(box.upper))
            exprs.append(ca.log(ca.sum1(ca.exp(kappa * d))) / kappa - math.log(6) / kappa)
        f = ca.Function("keep_out", [q], [ca.vertcat(*exprs)]).map(Q.shape[1])
        self.opti.subject_to(ca.vec(f(Q)) >= 0)     # element-wise (a non-square matrix is no matrix inequality)
        self.groups[f"keep-out box {box.name} ({where})"] = (0, f(Q), ca.inf)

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
        # (variable, value, power of the time scale in it: a stretch by k divides it by k^power)
        if hasattr(self, "S"):
            d = self.q1 - self.q0
            k = int(np.argmax(np.abs(d)))
            guess = [(self.S, (qs[:, k] - self.q0[k]) / d[k], 0), (self.SD, vs[:, k] / d[k], 1),
                     (self.SDD, acc[:, k] / d[k], 2)]
        else:
            guess = [(self.Q, qs.T, 0), (self.V, vs.T, 1), (self.A, acc.T, 2)]
        h = duration / self.N
        at = {"start": (qs[:-1], vs[:-1]),
              "middle": (qs[:-1] + h / 2 * vs[:-1] + h ** 2 / 8 * acc, vs[:-1] + h / 2 * acc)}
        for label, (ext, ret) in self.flow_split.items():
            rates = np.stack(self.limits.rates(*at[label]), axis=0)
            guess += [(ext, np.maximum(rates, 0), 1), (ret, np.maximum(-rates, 0), 1)]
        self._guess, self._guess_duration = guess, duration

    def _problem(self, objective: str, duration: float | None, weights: dict | None, max_iter: int,
                 print_level: int):
        """The NLP for one objective, built (and its solver made) once and kept for later solves."""
        key = (objective, tuple(sorted((weights or {}).items())), max_iter, print_level)
        cached = self._problems.get(key)
        if cached is not None:
            return cached
        opti = self.opti.copy()
        T = self.T
        peak, fixed = None, None
        energy, slacks = None, []
        if objective in ("energy", "weighted"):
            energy, slacks = self._energy(opti)
        if objective in ("peak", "weighted"):   # epigraph of the largest rod-force use
            peak = opti.variable()
            for use in self.force_use:
                opti.subject_to(ca.vec(use) <= peak)
        if objective == "time":
            opti.minimize(T)
        elif objective in ("energy", "peak"):
            fixed = opti.parameter()     # the duration: a parameter, so one solver serves a whole sweep
            opti.subject_to(T == fixed)
            # energy and peak leave directions the objective does not see (which of two equally cheap
            # paths): a small penalty on the accelerations, int |a|^2 dt / 10 (kJ-sized units, below
            # 0.1 % of the objective), picks the smoother one and keeps IPOPT's steps well posed
            smooth = ca.sumsqr(self.A) * self.h / 10 / (1.0 if objective == "energy" else 1e3)
            opti.minimize((energy if objective == "energy" else peak) + smooth)
        elif objective == "weighted":
            w = {"time": 1.0, "energy": 0.0, "peak": 0.0, **(weights or {})}
            opti.minimize(w["time"] * T + w["energy"] * energy + w["peak"] * peak)
        else:
            raise LiftplanError(f"unknown objective '{objective}'", key="--objective",
                                valid="time, energy, peak, weighted")
        # tol 1e-6 (= acceptable_tol): at 1e-8 the dual residual stalls near 1e-7 and half the iterations
        # end "solved to acceptable level" anyway; single-variable rows (end conditions, joint ranges and
        # speeds, slacks >= 0, T) become IPOPT's bounds (no rows, no slacks); MUMPS with AMD ordering
        opti.solver("ipopt", {"expand": True, "print_time": False, "record_time": True,
                              "detect_simple_bounds": True, **self.solver_options.get("casadi", {})},
                    {"print_level": print_level, "max_iter": max_iter, "tol": 1e-6, "acceptable_tol": 1e-6,
                     "mumps_pivot_order": 0,
                     "mu_strategy": "adaptive", "hessian_approximation": "exact", "sb": "yes",
                     # the NLP is well scaled already (limits as fractions of capacity): MUMPS' own
                     # scaling only costs time (about 20 % of the solve here)
                     "linear_solver": "mumps", "mumps_permuting_scaling": 0, "mumps_scaling": 0,
                     **self.solver_options.get("ipopt", {})})
        self._problems[key] = (opti, peak, fixed, slacks)
        return opti, peak, fixed, slacks

    def solve(self, objective: str = "time", *, duration: float | None = None, weights: dict | None = None,
              max_iter: int = 500, print_level: int = 0) -> OCPResult:
        """Solve for `objective`: "time", "energy" or "peak" (the last two at a fixed `duration`, default
        1.5 x the warm start's), or "weighted" with weights {"time": w_t, "energy": w_e (per kJ), "peak": w_u},
        from the warm start. A failed solve returns success False with IPOPT's status and the violated
        constraint groups, not an exception."""
        if not hasattr(self, "_guess"):
            raise LiftplanError("the OCP needs a warm start (LiftOCP.warm_start) before solving")
        if objective in ("energy", "peak") and duration is None:
            duration = 1.5 * self._guess_duration
        opti, peak, fixed, slacks = self._problem(objective, duration, weights, max_iter, print_level)
        # at a fixed duration, the warm start stretched in time: speeds / k, accelerations / k^2
        k = duration / self._guess_duration if fixed is not None else 1.0
        for var, value, power in self._guess:
            opti.set_initial(var, value / k ** power)
        opti.set_initial(self.T, self._guess_duration * k)
        if fixed is not None:
            if not duration > 0:
                raise LiftplanError(f"lift duration {duration}", key="duration", valid="> 0 s")
            opti.set_value(fixed, duration)
        for P, power in slacks:      # the epigraph slacks start on max(0, power) of the guess
            opti.set_initial(P, np.maximum(opti.value(power, opti.initial()), 0))
        if peak is not None:
            opti.set_initial(peak, max(float(np.max(opti.value(u, opti.initial()))) for u in self.force_use))
        from .progress import Progress, Step

        # CasADi builds the NLP and its derivatives at the first solve of a problem: tens of seconds
        preparing = Step("OCP: building the problem and its derivatives")
        bar = Progress(0, "OCP: IPOPT iterations")
        interrupted = []

        def each_iteration(_):
            try:
                preparing.finish()
                bar.update()
            except KeyboardInterrupt:       # Ctrl-C or SIGTERM (the CLI's handler) while IPOPT runs
                interrupted.append(True)
                raise

        opti.callback(each_iteration)
        t0 = time.perf_counter()
        T0, iterations, nlp_time = (duration if fixed is not None else self._guess_duration), 0, 0.0
        try:
            for _ in range(MAX_BASE_RESOLVES):
                self._set_base(opti, T0)
                try:
                    sol = opti.solve()
                    value, success, stats = sol.value, True, sol.stats()
                except RuntimeError:
                    value, success, stats = opti.debug.value, False, opti.stats()
                iterations += int(stats.get("iter_count", 0))
                nlp_time += float(stats.get("t_wall_total", math.nan))
                Tv = float(value(self.T))
                # the base motion was sampled at T0: solved again from this solution until T0 is T
                if not success or self.T0 is None or abs(Tv - T0) <= BASE_RESAMPLE_TOL * Tv:
                    break
                opti.set_initial(sol.value_variables())
                T0 = Tv
            else:
                success, stats = False, {"return_status": f"the lift's duration did not settle within "
                                                          f"{MAX_BASE_RESOLVES} solves (base motion sampled at T0)"}
        finally:
            opti.callback()          # no callback left on the cached problem
            preparing.finish()
            bar.close()
        if interrupted:              # IPOPT reports it as NonIpopt_Exception_Thrown: not a failed solve
            raise KeyboardInterrupt
        elapsed = time.perf_counter() - t0
        status = stats.get("return_status", "solver failed")
        Q, V, A = (np.asarray(value(x)).reshape(self.crane.nq, -1) for x in (self.Q, self.V, self.A))
        A = np.concatenate([A, A[:, -1:]], axis=1)
        violations = [] if success else self._violations(value)
        peak_value = max(float(np.max(value(u))) for u in self.force_use)
        ends = [np.maximum(np.asarray(value(self.power[k])), 0).sum() for k in ("start", "end") if k in self.power]
        work = float(sum(ends) * Tv / self.N / len(ends))
        return OCPResult(success, status, np.linspace(0, Tv, self.N + 1), Q.T, V.T, A.T, Tv, work,
                         peak_value, iterations, elapsed, violations, nlp_time=nlp_time)

    def _violations(self, value) -> list:
        out = []
        for name, (lo, expr, hi) in self.groups.items():
            x = np.asarray(value(expr), dtype=float)
            lo_v = np.asarray(value(lo) if isinstance(lo, (ca.MX, ca.SX)) else lo, dtype=float)
            hi_v = np.asarray(value(hi) if isinstance(hi, (ca.MX, ca.SX)) else hi, dtype=float)
            excess = float(np.max(np.maximum(lo_v - x, x - hi_v)))
            if excess > 1e-6:
                out.append((name, excess))
        return sorted(out, key=lambda kv: -kv[1])


def pareto(ocp: LiftOCP, fastest: OCPResult, factors=(1.15, 1.3, 1.5, 1.75, 2.0)) -> list[OCPResult]:
    """Time-energy Pareto front: the minimum-time lift, then minimum energy at the fixed durations
    factor x its time (factors > 1: at exactly the minimum time the feasible set is a single motion)."""
    if any(f <= 1.0 for f in factors):
        raise LiftplanError(f"Pareto factors {factors}", key="factors", valid="all > 1 (x the minimum time)")
    return [fastest] + [ocp.solve("energy", duration=f * fastest.duration) for f in factors]
