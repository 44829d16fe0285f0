"""Jerk-limited online motion with ruckig, under the same cylinder, pump and drive limits as the planners.

Every control cycle (`OnlineGenerator.step`):

1. the limits at the current configuration: the torque box the actuators can give
   (`models.hydraulics.joint_torque_bounds`: push/pull capacity, rod buckling, drive torque) minus what
   the current motion and the base already take, b = ID(q, v, 0, base), leaves a margin per joint; the
   joint accelerations a with M(q) a inside that margin for every a in the box |a_j| <= A_j are exactly
   those with sum_j |M_ij| A_j <= margin_i. The box is A = lambda d, d the nominal acceleration
   of each axis, lambda the largest the margins allow;
2. velocity limits per axis from the joint speed limits and the oil: the pump's flow is shared among the
   cylinders in proportion to the oil each must still take to reach the target, Q_i = Q w_i, and a
   cylinder moving at l' = J_l q' takes A |l'| (A1 out, A2 in), so |q'_j| <= Q_i / (A |J_l|);
3. ruckig's time-optimal, jerk-limited state-to-state trajectory from the current (q, v, a), none of
   them zero in general, to the target, one cycle of it taken.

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

import numpy as np
import pinocchio as pin
from ruckig import InputParameter, OutputParameter, Result, Ruckig

from liftplan.models.basemotion import BaseMotion, BaseState
from liftplan.models.crane import Crane
from liftplan.models.errors import LiftplanError
from liftplan.models.hydraulics import joint_torque_bounds

from .timing import CALM, BaseEnvelope, envelope_torque_reserve


@dataclass
class CycleLimits:
    """Per-axis limits of one cycle (SI)."""

    max_velocity: np.ndarray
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
    max_acceleration: list = field(default_factory=list)
    finished: bool = False

    def arrays(self) -> dict:
        return {k: np.asarray(getattr(self, k)) for k in ("t", "q", "v", "a", "max_velocity", "max_acceleration")}


class OnlineGenerator:
    """ruckig state-to-state motion, one cycle at a time, with limits recomputed every cycle.

    cycle: the control period (s); jerk: the jerk limit per axis (rad/s^3 or m/s^3; default 4x the
    nominal acceleration per second); nominal_acceleration: the shape of the acceleration box (default
    the joint speed limit reached in 0.5 s); capacity_factor: the share of every actuator's capacity the
    generator may use; envelope: a base-motion reserve, as in the toppra planner."""

    def __init__(self, crane: Crane, cycle: float = 0.01, *, jerk=None, nominal_acceleration=None,
                 capacity_factor: float = 0.9, envelope: BaseEnvelope = CALM, axes=None):
        if not cycle > 0:
            raise LiftplanError(f"control cycle {cycle}", key="cycle", valid="> 0 s")
        self.crane, self.cycle, self.capacity_factor, self.envelope = crane, cycle, capacity_factor, envelope
        n = crane.nq
        speed = np.where(np.isfinite(crane.velocity_limit) & (crane.velocity_limit > 0), crane.velocity_limit, 1.0)
        self.speed_limit = speed
        self.nominal_acceleration = np.asarray(nominal_acceleration if nominal_acceleration is not None else 2 * speed,
                                               dtype=float)
        self.jerk = np.asarray(jerk if jerk is not None else 4 * self.nominal_acceleration, dtype=float)
        self.axes = list(range(n)) if axes is None else list(axes)   # the joints this generator moves
        self.otg = Ruckig(n, cycle)
        self.inp, self.out = InputParameter(n), OutputParameter(n)
        self.work = crane.make_data()            # this generator's own buffers (one per control thread)
        self.data = self.work.pin
        self.limits = self.work.limits
        self.pump_flow = self.limits.pump_flow if crane.system is not None and self.limits.actuators else None

    # --- limits ---------------------------------------------------------------------------------
    def _bias(self, q, v, base: BaseState | None) -> np.ndarray:
        """b = ID(q, v, 0, base): gravity, velocity products and the base's motion (Pinocchio RNEA)."""
        if base is None:
            return pin.rnea(self.crane.model, self.data, q, v, np.zeros_like(q))
        from liftplan.models.dynamics import inverse_dynamics

        return inverse_dynamics(self.crane, q, v, np.zeros_like(q), base, self.work)

    def cycle_limits(self, q, v, target, base: BaseState | None = None) -> CycleLimits:
        """The velocity and acceleration limits per axis at this configuration (module docstring)."""
        crane = self.crane
        lower, upper = joint_torque_bounds(crane, q, data=self.work)
        lower, upper = self.capacity_factor * lower, self.capacity_factor * upper
        bias = self._bias(q, v, base)
        reserve = 0.0
        if not self.envelope.is_calm:   # the sea's share: gravity tilt and base acceleration, worst direction
            reserve = envelope_torque_reserve(crane, q, self.envelope, self.work)
        margin = np.minimum(upper - bias, bias - lower) - reserve
        margin = np.where(np.isfinite(margin), margin, np.inf)
        # sum_j |M_ij| d_j from the upper triangle Pinocchio's CRBA fills
        U = np.abs(np.triu(pin.crba(crane.model, self.data, q)))
        d = self.nominal_acceleration
        demand = U @ d + U.T @ d - np.diag(U) * d
        scale = np.min(np.where(demand > 0, margin / demand, np.inf))
        if not scale > 0:
            worst = int(np.argmin(margin))
            raise LiftplanError(f"the actuators cannot hold this state: joint {crane.joint_names[worst]} has "
                                f"{margin[worst]:.0f} N(m) of margin left at q = {np.round(q, 4).tolist()}")
        acceleration = min(scale, 1.0) * self.nominal_acceleration
        velocity = self.speed_limit.copy()
        if self.pump_flow is not None:
            velocity = np.minimum(velocity, self._flow_limited_speed(q, target))
        return CycleLimits(velocity, acceleration, margin)

    def _flow_limited_speed(self, q, target) -> np.ndarray:
        """The pump's flow shared among the oil consumers (cylinders and the slew drive, `Limits.flows`) in
        proportion to the oil each must still take to reach the target; each axis's speed from its share."""
        lim = self.limits
        oil = np.array(lim.flows(q, target - q), float)
        share = oil / oil.sum() if oil.sum() > 0 else np.full(len(oil), 1.0 / len(oil))
        J = lim.kinematics(q)[1]
        speed = np.full(self.crane.nq, np.inf)
        for k, act in enumerate(lim.actuators):
            gain = abs(float(J[act.cylinder])) if act.cylinder is not None else 1.0
            # either direction may be needed within the cycle: the larger (piston) area is the safe one
            area = max(act.area_out, act.area_in) * max(gain, 1e-9)
            speed[act.joint] = self.pump_flow * (share[k] if share[k] > 0 else 1e-3) / area
        return speed

    # --- one cycle ------------------------------------------------------------------------------
    def step(self, q, v, a, target, target_velocity=None, base: BaseState | None = None):
        """One control cycle from the current state (q, v, a) towards the target position (and velocity).

        Returns (q, v, a) after one cycle, the limits used, and whether the target is reached."""
        q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
        target = np.clip(np.asarray(target, dtype=float), self.crane.lower, self.crane.upper)
        lim = self.cycle_limits(q, v, target, base)
        inp = self.inp
        inp.current_position, inp.current_velocity, inp.current_acceleration = q.tolist(), v.tolist(), a.tolist()
        inp.target_position = target.tolist()
        tv = np.zeros_like(q) if target_velocity is None else np.clip(target_velocity, -lim.max_velocity,
                                                                      lim.max_velocity)
        inp.target_velocity = tv.tolist()
        inp.target_acceleration = [0.0] * len(q)
        inp.max_velocity = lim.max_velocity.tolist()
        inp.max_acceleration = lim.max_acceleration.tolist()
        inp.max_jerk = self.jerk.tolist()
        inp.enabled = [i in self.axes for i in range(len(q))]
        result = self.otg.update(inp, self.out)
        if result not in (Result.Working, Result.Finished):
            raise LiftplanError(f"ruckig could not compute the next cycle ({result}) from q = "
                                f"{np.round(q, 4).tolist()}, v = {np.round(v, 4).tolist()}")
        out = self.out
        return (np.array(out.new_position), np.array(out.new_velocity), np.array(out.new_acceleration), lim,
                result == Result.Finished)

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
            rec.max_velocity.append(lim.max_velocity), rec.max_acceleration.append(lim.max_acceleration)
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
