"""Jerk-limited online motion with ruckig, under the same cylinder, pump and drive limits as the planners.

Every control cycle (`OnlineGenerator.step`):

1. the limits at the current configuration: the torque box the actuators can give
   (`models.hydraulics.joint_torque_bounds`: push/pull capacity, rod buckling, drive torque) minus what
   the current motion and the base already take, b = ID(q, v, 0, base), leaves a margin per joint; the
   joint accelerations a with M(q) a inside that margin for every a in the box |a_j| <= A_j are exactly
   those with sum_j |M_ij| A_j <= margin_i. The box is A = lambda d, d the nominal acceleration
   of each axis, lambda the largest the margins allow;
2. velocity limits per axis and direction from the joint speed limits and the oil: the pump's flow is
   shared among the cylinders in proportion to the oil each must still take to reach the target,
   Q_i = Q w_i, and a cylinder moving at l' = J_l q' takes `models.limits.oil_flow` (A1 l' extending,
   A2 |l'| retracting), so q'_j <= Q_i / oil(J_l) and -q'_j <= Q_i / oil(-J_l), each also within the
   cylinder's valve rating (ruckig's max_velocity and min_velocity);
3. ruckig's time-optimal, jerk-limited state-to-state trajectory from the current (q, v, a), none of
   them zero in general, to the target, one cycle of it taken.

The sea (a moving base whose future the generator does not know): each axis keeps a torque reserve for it in
step 1, either the probabilistic rows of the planners (`sea_rows`, `planner.timing.SeaRows`: joint j keeps
max_r kappa_r sigma_j at every cycle, sigma_j the standard deviation of its torque's sea part at the current
state, sqrt(w_j^T m0 w_j) with w_j its weights on the sea's load channels, and kappa_r each of its rows' factor for
its budget over the exposure at the up-crossing rate sqrt(w^T m2 w / w^T m0 w) / 2 pi; Journee & Massie
6.78-6.85 and Rice, as `SeaRows.statistics`; the two quadratic forms one compiled function of (q, v) with the
sea's moment matrices as inputs, `row_moment_function`) or the envelope's box (`envelope`, its worst corner
at every instant: a conservative bound).

Deck-motion compensation (`compensate_deck_motion`): the target is the load point C held at a
clearance above a moving landing spot (a supply vessel's deck in the same wave field as the crane's
vessel: `models.seakeeping.record.sea_record` with the same sea and seed at its own position, eq. 6.8);
each cycle the joint target is the current configuration plus the least-squares joint step that puts
C at the spot's height plus the clearance in the earth frame, with the spot's vertical velocity fed
forward. The crane first brings the load to that height, then holds it there.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pinocchio as pin
from ruckig import InputParameter, OutputParameter, Result, Ruckig, RuckigError, Synchronization

from liftplan.models.basemotion import BaseMotion, BaseState
from liftplan.models.compiled import compile_function
from liftplan.models.dynamics import base_inputs, inverse_dynamics, symbolic_inverse_dynamics
from liftplan.models.limits import NUMERIC, SYMBOLIC, sea_row_moments, sea_row_weights, total_flow, upcrossing_rate
from liftplan.models.crane import Crane
from liftplan.models.errors import LiftplanError
from liftplan.models.hydraulics import joint_torque_bounds

from .timing import CALM, BaseEnvelope, SeaRows, envelope_torque_reserve, path_terms, rotation_terms


@dataclass
class CycleLimits:
    """Per-axis limits of one cycle (SI)."""

    max_velocity: np.ndarray       # the largest speed in the positive direction (>= 0)
    min_velocity: np.ndarray       # the largest speed in the negative direction, as ruckig takes it (<= 0)
    max_acceleration: np.ndarray
    torque_margin: np.ndarray      # what the actuators have left after the bias, per joint (N or N m)


@dataclass
class OnlineRecord:
    """What `run` recorded, one row per cycle: time, state, the limits in force, the result code."""

    t: list = field(default_factory=list)
    q: list = field(default_factory=list)
    v: list = field(default_factory=list)
    a: list = field(default_factory=list)
    max_velocity: list = field(default_factory=list)
    min_velocity: list = field(default_factory=list)
    max_acceleration: list = field(default_factory=list)
    finished: bool = False

    def arrays(self) -> dict:
        return {k: np.asarray(getattr(self, k)) for k in ("t", "q", "v", "a", "max_velocity", "min_velocity",
                                                        "max_acceleration")}


class OnlineGenerator:
    """ruckig state-to-state motion, one cycle at a time, with limits recomputed every cycle.

    cycle: the control period (s); jerk: the jerk limit per axis (rad/s^3 or m/s^3; default 4x the
    nominal acceleration per second); nominal_acceleration: the shape of the acceleration box (default
    the joint speed limit reached in 0.5 s); capacity_factor: the share of every actuator's capacity the
    generator may use; sea_rows: the sea's probabilistic rows the planners plan against (`SeaRows`, its
    exposure that of the motion), or envelope: the sea's box (module docstring); neither: calm."""

    def __init__(self, crane: Crane, cycle: float = 0.01, *, jerk=None, nominal_acceleration=None,
                 capacity_factor: float = 0.9, envelope: BaseEnvelope = CALM, sea_rows: SeaRows | None = None,
                 axes=None):
        if not cycle > 0:
            raise LiftplanError(f"control cycle {cycle}", key="cycle", valid="> 0 s")
        if sea_rows is not None and not envelope.is_calm:
            raise LiftplanError("online motion keeps a reserve for the sea's probabilistic rows or for its box, "
                                "not both", key="sea_rows", valid="sea_rows or envelope")
        self.crane, self.cycle, self.capacity_factor, self.envelope = crane, cycle, capacity_factor, envelope
        self.sea_rows = sea_rows
        n = crane.nq
        self.work = crane.make_data()            # this generator's own buffers (one per control thread)
        self.limits = self.work.limits
        speed = self.speed_limit = self.limits.speed_limit       # NO_LIMIT (inf) where a joint has none
        if nominal_acceleration is None and not np.all(np.isfinite(speed)):
            free = [crane.joint_names[j] for j in np.flatnonzero(~np.isfinite(speed))]
            raise LiftplanError(f"joints {', '.join(free)} have no speed limit to shape the acceleration box by",
                                file=crane.source, key="nominal_acceleration",
                                valid="a nominal acceleration per joint (rad/s^2 or m/s^2), or speed limits")
        self.nominal_acceleration = np.asarray(nominal_acceleration if nominal_acceleration is not None else 2 * speed,
                                               dtype=float)
        self.jerk = np.asarray(jerk if jerk is not None else 4 * self.nominal_acceleration, dtype=float)
        self.axes = list(range(n)) if axes is None else list(axes)   # the joints this generator moves
        self.otg = Ruckig(n, cycle)
        self.inp, self.out = InputParameter(n), OutputParameter(n)
        self.data = self.work.pin
        self.pump_flow = self.limits.pump_flow if crane.system is not None and self.limits.actuators else None
        self._limit_fn, self._base_written = None, False
        self._level = base_inputs(None)
        # what stays the same every cycle, set once
        self.inp.max_jerk = self.jerk.tolist()
        self.inp.enabled = [i in self.axes for i in range(n)]
        self.inp.target_acceleration = [0.0] * n
        self._at_rest = [0.0] * n
        self._moments_fn, self._n = None, n
        if sea_rows is not None:
            rows = self.limits.rows
            self._row_joints = np.array(sorted({row.joint for row in rows}))
            at = np.array([int(np.searchsorted(self._row_joints, row.joint)) for row in rows])   # each row's joint
            # the rows grouped by joint (for one maximum of the rows' factors per joint) and each row's joint
            self._row_order = np.argsort(at, kind="stable")
            self._row_starts = np.flatnonzero(np.r_[True, np.diff(at[self._row_order]) > 0])
            self._row_at = at

    def row_moment_function(self) -> ca.Function:
        """(q, v, m0, m2) -> the variance w_j^T m0 w_j and rate variance w_j^T m2 w_j of the sea part of each
        joint with load rows (in `Limits.rows`' joint order), w_j its weights on the nine load channels
        (`models.limits.sea_row_weights` of a unit gain: the planners' sensitivities, `path_terms`, and the
        Coriolis terms at v, `rotation_terms`); m0, m2 the sea's moment matrices (9 x 9) as inputs, so one
        library serves every sea."""
        crane, n, sym = self.crane, self.crane.nq, ca.SX.sym
        q, v, m0, m2 = sym("q", n), sym("v", n), sym("m0", 9, 9), sym("m2", 9, 9)
        rows = self.limits.rows
        first = [next(row for row in rows if row.joint == j) for j in self._row_joints]
        sensitivities = path_terms(crane, self.work).symbolic_sensitivities(q)
        coriolis = rotation_terms(crane, self.work).symbolic(q, v)[6:9]
        weights = sea_row_weights(first, [1.0] * len(first), sensitivities, coriolis, SYMBOLIC)
        moments = [sea_row_moments(w, None, m0, m2, None, SYMBOLIC) for w in weights]
        return ca.Function("online_row_moments", [q, v, m0, m2],
                           [ca.vertcat(*[m[0] for m in moments]), ca.vertcat(*[m[2] for m in moments])],
                           ["q", "v", "m0", "m2"], ["variance", "rate_variance"])

    def row_reserve(self, q, v) -> np.ndarray:
        """The torque each joint keeps for the sea's probabilistic rows at (q, v) (module docstring): max over
        its rows of kappa_r sigma_j (N m or N); zero without rows."""
        reserve = np.zeros(self._n)
        if self.sea_rows is None:
            return reserve
        if self._moments_fn is None:
            self._moments_fn = compile_function(self.row_moment_function())
            spectrum = self.sea_rows.spectrum
            self._moments_fn.inputs[2][:] = np.ravel(spectrum.m0, order="F")
            self._moments_fn.inputs[3][:] = np.ravel(spectrum.m2, order="F")
        f = self._moments_fn
        f.inputs[0][:], f.inputs[1][:] = q, v
        variance, rate_variance = f.evaluate()
        kappa = self.sea_rows.factor(upcrossing_rate(variance, rate_variance)[self._row_at])
        # sigma is the joint's: kappa_r sigma_j is largest at the joint's largest kappa_r
        reserve[self._row_joints] = np.sqrt(variance) * np.maximum.reduceat(kappa[self._row_order], self._row_starts)
        return reserve

    # --- limits ---------------------------------------------------------------------------------
    def _bias(self, q, v, base: BaseState | None) -> np.ndarray:
        """b = ID(q, v, 0, base): gravity, velocity products and the base's motion (Pinocchio RNEA)."""
        if base is None:
            return pin.rnea(self.crane.model, self.data, q, v, np.zeros_like(q))
        return inverse_dynamics(self.crane, q, v, np.zeros_like(q), base, self.work)

    def cycle_limits(self, q, v, target, base: BaseState | None = None, row_reserve=None) -> CycleLimits:
        """The velocity and acceleration limits per axis at this configuration (module docstring), on the
        numeric path (Pinocchio's RNEA and CRBA); `step` takes the same from `limit_function`. row_reserve:
        the rows' reserve to hold (None: `row_reserve` at this state)."""
        crane = self.crane
        lower, upper = joint_torque_bounds(crane, q, data=self.work)
        reserve = self.row_reserve(q, v) if row_reserve is None else np.asarray(row_reserve, float)
        if not self.envelope.is_calm:   # the sea's share: gravity tilt and base acceleration, worst direction
            reserve = reserve + envelope_torque_reserve(crane, q, self.envelope, self.work)
        M = pin.crba(crane.model, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T          # Pinocchio fills the upper triangle
        up, down, acceleration, margin, scale = self._limits_from(q, target, lower, upper, self._bias(q, v, base),
                                                                  reserve, M, NUMERIC)
        return self._checked(q, CycleLimits(up, -down, acceleration, margin), float(scale))

    def _limits_from(self, q, target, lower, upper, bias, reserve, M, xp):
        """Steps 1 and 2 of the module docstring from the dynamics terms, on either path of `models.limits`
        (numpy or CasADi): the speed limits up and down (both >= 0), the acceleration limits, torque margins,
        and the acceleration scale."""
        cf = self.capacity_factor
        margin = xp.fmin(cf * upper - bias, bias - cf * lower) - reserve
        d, velocity = self.nominal_acceleration, self.speed_limit.copy()
        if xp.symbolic:
            d, velocity = ca.DM(d), ca.DM(velocity)
            demand = ca.mtimes(ca.fabs(M), d)        # sum_j |M_ij| d_j
            scale = ca.mmin(ca.if_else(demand > 0, margin / demand, ca.inf))
        else:
            margin = np.where(np.isfinite(margin), margin, np.inf)
            demand = np.abs(M) @ d
            with np.errstate(divide="ignore", invalid="ignore"):
                scale = np.min(np.where(demand > 0, margin / demand, np.inf))
        acceleration = xp.fmin(scale, 1.0) * d
        up, down = velocity, velocity
        if self.pump_flow is not None:
            flow_up, flow_down = self._flow_limited_speed(q, target, xp)
            up, down = xp.fmin(velocity, flow_up), xp.fmin(velocity, flow_down)
        return up, down, acceleration, margin, scale

    def _checked(self, q, lim: CycleLimits, scale: float) -> CycleLimits:
        if not scale > 0:
            worst = int(np.argmin(lim.torque_margin))
            raise LiftplanError(f"the actuators cannot hold this state: joint {self.crane.joint_names[worst]} has "
                                f"{lim.torque_margin[worst]:.0f} N(m) of margin left at q = {np.round(q, 4).tolist()}")
        return lim

    def _flow_limited_speed(self, q, target, xp=NUMERIC):
        """The pump's flow shared among the oil consumers (cylinders and the slew drive, `Limits.flows`) in
        proportion to the oil each must still take to reach the target; each axis's speed up and down (both
        >= 0) from its share, and from its valve rating, at the oil that direction takes (`oil_flow`)."""
        lim = self.limits
        J = lim.kinematics(q, xp)[1]
        oil = lim.flows(q, target - q, xp, J)
        total = total_flow(oil)
        ones = ca.DM.ones(self.crane.nq) if xp.symbolic else np.ones(self.crane.nq)
        unit = lim.rates(q, ones, xp, J)                       # each actuator's rate per unit joint speed
        per_speed = (lim.actuator_flows(unit, xp), lim.actuator_flows([-r for r in unit], xp))
        up, down = [xp.inf] * self.crane.nq, [xp.inf] * self.crane.nq
        with np.errstate(divide="ignore", invalid="ignore"):
            for k, act in enumerate(lim.actuators):
                share = xp.where(total > 0, oil[k] / total, 1.0 / len(oil))
                flow = self.pump_flow * xp.where(share > 0, share, 1e-3)
                if math.isfinite(act.valve_flow):
                    flow = xp.fmin(flow, act.valve_flow)
                for speeds, oil_per_speed in zip((up, down), per_speed):
                    speeds[act.joint] = flow / xp.fmax(oil_per_speed[k], 1e-12)
        if xp.symbolic:
            return xp.stack(up), xp.stack(down)
        return np.array(up, float), np.array(down, float)

    def limit_function(self) -> ca.Function:
        """(q, v, target, base velocity, acceleration, gravity, row reserve) -> velocity and acceleration
        limits, torque margins, acceleration scale: `cycle_limits` on the symbolic path (`models.limits`, the
        symbolic Newton-Euler of `models.dynamics`, its mass matrix d tau / d a), one CasADi function; the rows'
        reserve is an input (numbers from `row_reserve`, each cycle)."""
        crane, n, sym = self.crane, self.crane.nq, ca.SX.sym
        q, v, target, bv, ba, bg = sym("q", n), sym("v", n), sym("target", n), sym("bv", 6), sym("ba", 6), sym("bg", 3)
        a, held = sym("a", n), sym("row_reserve", n)
        tau = symbolic_inverse_dynamics(crane)(q, v, a, bv, ba, bg)
        M = ca.substitute(ca.jacobian(tau, a), a, ca.DM.zeros(n))
        bias = ca.substitute(tau, a, ca.DM.zeros(n))
        lower, upper = self.limits.torque_bounds(q, SYMBOLIC)
        reserve = held
        if not self.envelope.is_calm:
            reserve = reserve + envelope_torque_reserve(crane, q, self.envelope, symbolic=True)
        out = self._limits_from(q, target, lower, upper, bias, reserve, M, SYMBOLIC)
        return ca.Function("online_limits", [q, v, target, bv, ba, bg, held], [ca.vertcat(x) for x in out],
                           ["q", "v", "target", "base_velocity", "base_acceleration", "base_gravity", "row_reserve"],
                           ["speed_up", "speed_down", "max_acceleration", "torque_margin", "scale"])

    def _compiled_limits(self):
        """`limit_function` compiled (or, without a compiler, itself: `models.compiled`), made at first use."""
        if self._limit_fn is None:
            self._limit_fn = compile_function(self.limit_function())
        return self._limit_fn

    def step_limits(self, q, v, target, base: BaseState | None = None) -> CycleLimits:
        """`cycle_limits` through the compiled function: what `step` uses every cycle."""
        f = self._compiled_limits()
        buffers = f.inputs
        buffers[0][:], buffers[1][:], buffers[2][:] = q, v, target
        if base is not None or not self._base_written:     # a level base is written once
            for buf, x in zip(buffers[3:6], self._level if base is None else base_inputs(base)):
                buf[:] = x
            self._base_written = base is None
        if self.sea_rows is not None:
            buffers[6][:] = self.row_reserve(q, v)
        up, down, acceleration, margin, scale = f.evaluate()
        return self._checked(q, CycleLimits(up.copy(), -down, acceleration.copy(), margin.copy()), float(scale[0]))

    # --- one cycle ------------------------------------------------------------------------------
    def step(self, q, v, a, target, target_velocity=None, base: BaseState | None = None):
        """One control cycle from the current state (q, v, a) towards the target position (and velocity).

        Returns (q, v, a) after one cycle, the limits used, and whether the target is reached."""
        q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
        target = np.minimum(np.maximum(np.asarray(target, dtype=float), self.crane.lower), self.crane.upper)
        lim = self.step_limits(q, v, target, base)
        inp = self.inp
        inp.current_position, inp.current_velocity, inp.current_acceleration = q.tolist(), v.tolist(), a.tolist()
        inp.target_position = target.tolist()
        inp.target_velocity = self._at_rest if target_velocity is None else np.clip(
            target_velocity, lim.min_velocity, lim.max_velocity).tolist()
        inp.max_velocity = lim.max_velocity.tolist()
        inp.min_velocity = lim.min_velocity.tolist()
        inp.max_acceleration = lim.max_acceleration.tolist()
        result = self._update(inp)
        if result in (None, Result.ErrorSynchronizationCalculation, Result.ErrorExecutionTimeCalculation):
            # near the target, limits that change by 1e-15 from the last cycle can leave ruckig's time
            # synchronisation without a profile ("error in step 2"): this cycle without synchronisation
            inp.synchronization = Synchronization.No
            try:
                result = self._update(inp)
            finally:
                inp.synchronization = Synchronization.Time
        if result not in (Result.Working, Result.Finished):
            why = self._ruckig_message if result is None else result
            raise LiftplanError(f"ruckig could not compute the next cycle ({why}) from q = "
                                f"{np.round(q, 4).tolist()}, v = {np.round(v, 4).tolist()}")
        out = self.out
        return (np.array(out.new_position), np.array(out.new_velocity), np.array(out.new_acceleration), lim,
                result == Result.Finished)

    def _update(self, inp):
        """ruckig's update: its Result, or None for a calculation error its Python binding raises as
        RuckigError rather than returning (the message is kept in `_ruckig_message`)."""
        try:
            return self.otg.update(inp, self.out)
        except RuckigError as error:
            self._ruckig_message = str(error).strip().splitlines()[0]
            return None

    def run(self, q0, target, v0=None, a0=None, base: BaseMotion | None = None, t_max: float = 60.0,
            t0: float = 0.0) -> OnlineRecord:
        """Drive from (q0, v0, a0) to the target, cycle by cycle, the base moving as `base` says."""
        q = np.asarray(q0, float)
        v = np.zeros_like(q) if v0 is None else np.asarray(v0, float)
        a = np.zeros_like(q) if a0 is None else np.asarray(a0, float)
        rec = OnlineRecord()
        t = t0
        for _ in range(int(math.ceil(t_max / self.cycle))):
            state = None if base is None else base.at(t)
            q, v, a, lim, done = self.step(q, v, a, target, base=state)
            t += self.cycle
            rec.t.append(t), rec.q.append(q), rec.v.append(v), rec.a.append(a)
            rec.max_velocity.append(lim.max_velocity), rec.min_velocity.append(lim.min_velocity)
            rec.max_acceleration.append(lim.max_acceleration)
            if done:
                rec.finished = True
                break
        return rec


# ------------------------------------------------------------------------------------------------
# deck-motion compensation
# ------------------------------------------------------------------------------------------------

@dataclass
class CompensationResult:
    t: np.ndarray
    relative_compensated: np.ndarray       # z_C - z_spot - clearance, m, with compensation
    relative_uncompensated: np.ndarray     # the same with the crane held still
    q: np.ndarray
    settle_time: float = 0.0               # s from the start before the statistics count (reaching station)

    @property
    def held(self) -> np.ndarray:
        """The samples after the load reached its station (t >= t[0] + settle_time)."""
        return self.t >= self.t[0] + self.settle_time - 1e-9

    @property
    def significant_compensated(self) -> float:
        """Significant double amplitude 4 sigma of the residual relative vertical motion (m), once on station."""
        return 4.0 * float(np.std(self.relative_compensated[self.held]))

    @property
    def significant_uncompensated(self) -> float:
        return 4.0 * float(np.std(self.relative_uncompensated[self.held]))

    @property
    def mean_clearance_error(self) -> float:
        """Mean of z_C - z_spot - clearance once on station (m): zero when the clearance is kept."""
        return float(np.mean(self.relative_compensated[self.held]))


def _load_height(crane: Crane, data, q, state: BaseState) -> float:
    c = crane.frame_position(data, q, "C")
    return float((state.rotation @ c + state.position)[2])


def compensate_deck_motion(crane: Crane, q0, crane_base: BaseMotion, spot: BaseMotion, clearance: float = 2.0,
                           duration: float = 60.0, cycle: float = 0.02, joints=("alpha", "phi"),
                           settle_time: float = 10.0, **generator_options) -> CompensationResult:
    """Hold the load at `clearance` above a moving landing spot (the origin of `spot`, e.g. a point on a
    supply vessel's deck) while the crane's own base moves as `crane_base`; both in the same earth frame
    (two windows of one wave field, `models.seakeeping.record.sea_record`).

    Each cycle: the height error e = z_spot + clearance - z_C (earth frame) and the spot's vertical
    velocity give a joint target q + J_z^+ e and target velocity J_z^+ (w_spot - w_C|q' = 0) over the
    compensating joints (least squares on the vertical row of C's Jacobian in earth axes). The statistics
    of the result count from `settle_time` on, when the load has reached the clearance."""
    for key, value in (("clearance", clearance), ("duration", duration), ("settle_time", settle_time)):
        if not (math.isfinite(value) and value >= 0):
            raise LiftplanError(f"{key} = {value}", key=key, valid=">= 0 m (clearance) or s")
    if settle_time >= duration:
        raise LiftplanError(f"settle_time {settle_time} s leaves nothing of {duration} s", key="settle_time",
                            valid="< duration")
    idx = [crane.joint_names.index(j) for j in joints]
    gen = OnlineGenerator(crane, cycle, axes=idx, **generator_options)
    data = crane.make_data()
    steps = int(round(duration / cycle))
    t = np.arange(1, steps + 1) * cycle + crane_base.t[0]
    q, v, a = np.asarray(q0, float), np.zeros(crane.nq), np.zeros(crane.nq)
    fid = crane.frames["C"]
    rel, rel_still, qs = [], [], []
    for k, tk in enumerate(t):
        base, target = crane_base.at(tk), spot.at(tk)
        z_goal = target.position[2] + clearance
        # vertical row of C's Jacobian in earth axes, over the compensating joints
        pin.computeJointJacobians(crane.model, data.pin, q)
        pin.updateFramePlacements(crane.model, data.pin)
        J = pin.getFrameJacobian(crane.model, data.pin, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
        Jz = (base.rotation @ J)[2, idx]
        c_base = data.pin.oMf[fid].translation
        z_c = float((base.rotation @ c_base + base.position)[2])
        # vertical velocity of C from the base motion alone (crane still): v_base + w x r, in earth axes
        w_base = base.rotation @ base.velocity[3:]
        v_base = base.rotation @ base.velocity[:3]
        vz_still = float((v_base + np.cross(w_base, base.rotation @ c_base))[2])
        vz_spot = float((target.rotation @ target.velocity[:3])[2])
        pinv = Jz / max(float(Jz @ Jz), 1e-9)
        goal = q.copy()
        goal[idx] += pinv * (z_goal - z_c)
        goal_velocity = np.zeros(crane.nq)
        goal_velocity[idx] = pinv * (vz_spot - vz_still)
        q, v, a, _, _ = gen.step(q, v, a, goal, goal_velocity, base=base)
        rel.append(_load_height(crane, data, q, base) - z_goal)
        rel_still.append(_load_height(crane, data, np.asarray(q0, float), base) - z_goal)
        qs.append(q)
    return CompensationResult(t, np.array(rel), np.array(rel_still), np.array(qs), float(settle_time))
