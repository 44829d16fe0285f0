"""The swing of a hanging load along any plan (issue 21 item 2): the passive pins integrated under the plan's
actuated motion and the base's motion, the actuators' torques with the swing's inertial loads, the swing over
the lift and the residual swing after set-down.

The integrator: a fixed-step classical Runge-Kutta (RK4) over the plan's own samples, each interval cut into
equal steps no longer than the shortest small-angle period / `STEPS_PER_PERIOD` (a plan sampled finer than
that: one step per interval). Why not an adaptive `scipy.integrate.solve_ivp`: the check needs the passive
states at the plan's samples, where the forces are judged, and a fixed grid lands on every one of them
(no dense-output interpolation), steps over the acceleration jumps a toppra plan stores as two samples at one
time instead of fighting them with step rejections, is reproducible bit for bit, and costs a known number of
dynamics evaluations (4 per step). Undamped, RK4 loses (omega h)^6 / 144 of the amplitude per step: at 80
steps per period some 1.3e-7 of the swing's energy per period (tests/test_hanging.py: below 1e-4 over
100 periods).

The dynamics evaluated are `models.hanging.symbolic_hybrid_dynamics` (the CasADi form of the hybrid
equations; tests/test_hanging.py holds it against Pinocchio's at 1000 states and the check's forces against a
free-flyer Pinocchio RNEA of the URDF): one RK4 step is one CasADi function, 64 steps one compiled call
(`mapaccum`, `models.compiled`, cached per crane), the samples 64 per call likewise; without a C compiler
(LIFTPLAN_NO_COMPILE=1) the same functions run uncompiled.

Inside an interval the actuated motion is the quintic Hermite polynomial through both samples' (q, v, a):
exact for the constant-acceleration intervals of toppra and the OCP (a quadratic is its own quintic
interpolant), smooth for a plan from elsewhere. The base is the caller's `BaseMotion` sampled at the stage
times (a `BaseState` or None: held).

After the plan's end the crane is held at rest at its last pose and the base held still at its last pose
(no sea), for `SETTLE_PERIODS` of the longest small-angle period: the swing the plan leaves, on its own.
The residual swing is the largest pin angle from the hanging-still pose and the largest pin rate over that
time (set-down instant included).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from liftplan.models.basemotion import BaseMotion, BaseState
from liftplan.models.crane import Crane
from liftplan.models.errors import LiftplanError
from liftplan.models.compiled import compile_function
from liftplan.models.hanging import hanging_still, small_angle_periods, symbolic_hybrid_dynamics
from liftplan.models.limits import RESIDUAL_SWING_ANGLE, RESIDUAL_SWING_RATE, residual_swing_use

SETTLE_PERIODS = 5.0     # the residual swing is watched over this many of the longest small-angle periods
STEPS_PER_PERIOD = 80    # RK4 steps per shortest small-angle period, at least


@dataclass(frozen=True)
class Swing:
    """The hanging load along one trajectory: passive states (N, p) at its samples, the actuated joints'
    torques with the swing (N, n), the swing angle from the vertical (N,), and the residual swing."""

    passive_names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    angle: np.ndarray
    initial_q: np.ndarray
    initial_v: np.ndarray
    periods: np.ndarray          # s, small-angle periods at the end pose
    equilibrium_end: np.ndarray  # rad, the pins hanging still at the end pose
    t_after: np.ndarray          # the residual simulation after the end (from the set-down instant on)
    q_after: np.ndarray
    v_after: np.ndarray
    angle_after: np.ndarray
    steps: int                   # RK4 steps taken over the lift and after it

    @property
    def residual_angle(self) -> np.ndarray:
        """Per pin, the largest |q_p - hanging still| after set-down (rad)."""
        return np.max(np.abs(self.q_after - self.equilibrium_end), axis=0)

    @property
    def residual_rate(self) -> np.ndarray:
        """Per pin, the largest |v_p| after set-down (rad/s)."""
        return np.max(np.abs(self.v_after), axis=0)

    @property
    def residual_use(self) -> float:
        """The utilisation of `load.swing` (`models.limits.residual_swing_use`): the residual swing against the
        bounds of a load set down still."""
        return residual_swing_use(self.residual_angle, self.residual_rate)

    def summary(self) -> dict:
        """The check's `swing` block (docs/formats.md), SI."""
        i = int(np.argmax(self.angle))
        return {"model": "passive pins, hybrid dynamics (models.hanging), RK4 at the plan's samples (planner.swing)",
                "passive_joints": list(self.passive_names),
                "initial": {"q_rad": self.initial_q.tolist(), "v_rad_s": self.initial_v.tolist()},
                "small_angle_periods_s": self.periods.tolist(),
                "angle_max_rad": float(self.angle[i]), "t_angle_max": float(self.t[i]),
                "pin_angle_range_rad": [[float(x), float(y)] for x, y in zip(self.q.min(0), self.q.max(0))],
                "pin_rate_max_rad_s": np.max(np.abs(self.v), axis=0).tolist(),
                "residual": {"settle_s": float(self.t_after[-1] - self.t_after[0]),
                             "angle_max_rad": float(np.max(self.angle_after)),
                             "pin_angle_max_rad": self.residual_angle.tolist(),
                             "pin_rate_max_rad_s": self.residual_rate.tolist(),
                             "at_set_down": {"q_rad": (self.q[-1] - self.equilibrium_end).tolist(),
                                             "v_rad_s": self.v[-1].tolist()},
                             "limit": {"name": "load.swing", "angle_rad": RESIDUAL_SWING_ANGLE,
                                       "rate_rad_s": RESIDUAL_SWING_RATE, "utilisation": self.residual_use}},
                "steps": self.steps}


def _hermite(q0, v0, a0, q1, v1, a1, h):
    """The quintic Hermite coefficients (K, 6, n) in s = tau / h of K intervals' two samples ((K, n) each,
    h (K, 1))."""
    d, V0, V1, A0, A1 = q1 - q0, v0 * h, v1 * h, a0 * h * h, a1 * h * h
    return np.stack([q0, V0, A0 / 2, 10 * d - 6 * V0 - 4 * V1 - 1.5 * A0 + 0.5 * A1,
                     -15 * d + 8 * V0 + 7 * V1 + 1.5 * A0 - A1, 6 * d - 3 * V0 - 3 * V1 - 0.5 * A0 + 0.5 * A1], axis=1)


_POWERS = np.arange(6)
_D1 = np.arange(6.0)                  # d/ds s^k = k s^(k-1)
_D2 = np.arange(6.0) * np.arange(-1.0, 5.0)


def _hermite_at(c, h, s):
    """(q, v, a) (K, n) of K quintics (coefficients c (K, 6, n), interval lengths h (K,)) at fractions s (K,)."""
    s = np.asarray(s, float)[:, None]
    p = s ** _POWERS
    zero = np.zeros_like(s)
    dp = _D1 * np.hstack([zero, p[:, :5]])
    ddp = _D2 * np.hstack([zero, zero, p[:, :4]])
    h = np.asarray(h, float)[:, None]
    return (np.einsum("kj,kjn->kn", p, c), np.einsum("kj,kjn->kn", dp, c) / h,
            np.einsum("kj,kjn->kn", ddp, c) / (h * h))


class _Base:
    """The base's free-flyer (configuration, velocity, acceleration) at given times."""

    def __init__(self, base, times):
        if isinstance(base, BaseMotion):
            s = base.sample(times)
            quat = Rotation.from_matrix(s.rotation).as_quat()     # x y z w, Pinocchio's order
            self.q = np.hstack([s.position, quat])
            self.v, self.a, self.rotation = s.velocity, s.acceleration, s.rotation
            self.gravity = s.gravity_in_base()
        else:
            state = BaseState() if base is None else base
            quat = pin.Quaternion(np.asarray(state.rotation, float)).normalized().coeffs()
            n = len(times)
            self.q = np.tile(np.r_[state.position, quat], (n, 1))
            self.v = np.tile(np.asarray(state.velocity, float), (n, 1))
            self.a = np.tile(np.asarray(state.acceleration, float), (n, 1))
            self.rotation = np.tile(np.asarray(state.rotation, float), (n, 1, 1))
            self.gravity = np.tile(state.gravity_in_base(), (n, 1))

    def state(self, i) -> BaseState:
        return BaseState(self.rotation[i], self.v[i], self.a[i], self.q[i, :3])


CHUNK = 64      # RK4 steps (or samples) per call of the compiled functions


def _functions(crane: Crane, data):
    """The compiled RK4 chunk and sample functions of this crane, built once per work buffer."""
    data = data if data is not None else crane.default_data()
    return data.built("swing.functions", lambda: _build_functions(crane))


def _build_functions(crane: Crane):
    """(steps, samples), `models.compiled` functions of `models.hanging.symbolic_hybrid_dynamics`:
    steps(y0, nodes (3 w, CHUNK), dt (1, CHUNK)) -> y (2 p, CHUNK) after each of CHUNK RK4 steps, a node
    w = (q_a, v_a, a_a, base velocity, base acceleration, base gravity); samples(rows (w + 2 p, CHUNK)) ->
    (a_p, tau_a, line) per row."""
    f = symbolic_hybrid_dynamics(crane)
    na, npas = len(crane.hanging.actuated), len(crane.hanging.passive)
    width = 3 * na + 15
    y = ca.SX.sym("y", 2 * npas)
    nodes = ca.SX.sym("nodes", 3 * width)
    dt = ca.SX.sym("dt")

    def rate(state, k):
        n = nodes[k * width:(k + 1) * width]
        a_p = f(n[:na], n[na:2 * na], n[2 * na:3 * na], state[:npas], state[npas:], n[3 * na:3 * na + 6],
                n[3 * na + 6:3 * na + 12], n[3 * na + 12:])[0]
        return ca.vertcat(state[npas:], a_p)

    k1 = rate(y, 0)
    k2 = rate(y + 0.5 * dt * k1, 1)
    k3 = rate(y + 0.5 * dt * k2, 1)
    k4 = rate(y + dt * k3, 2)
    step = ca.Function("swing_step", [y, nodes, dt], [y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    row = ca.SX.sym("row", width + 2 * npas)
    n = row[:width]
    a_p, tau_a, line = f(n[:na], n[na:2 * na], n[2 * na:3 * na], row[width:width + npas], row[width + npas:],
                         n[3 * na:3 * na + 6], n[3 * na + 6:3 * na + 12], n[3 * na + 12:])
    sample = ca.Function("swing_sample", [row], [ca.vertcat(a_p, tau_a, line)])
    return (compile_function(step.mapaccum("swing_steps", CHUNK)),
            compile_function(sample.map(CHUNK, "serial")))


def _padded(columns: np.ndarray) -> list[np.ndarray]:
    """(w, K) columns in chunks of CHUNK, the last one padded with copies of the last column."""
    K = columns.shape[1]
    pad = (-K) % CHUNK
    if pad:
        columns = np.hstack([columns, np.repeat(columns[:, -1:], pad, axis=1)])
    return [columns[:, i:i + CHUNK] for i in range(0, columns.shape[1], CHUNK)]


def _integrate(steps_fn, y, nodes: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """y after each RK4 step (K, 2 p), the steps' nodes (K, 3 w) and lengths (K,) given; padding steps have
    dt = 0 and change nothing."""
    K = len(dt)
    chunks = _padded(nodes.T)
    times = _padded(np.r_[dt, np.zeros((-K) % CHUNK)][None, :])
    out = []
    for nd, h in zip(chunks, times):
        h = h.copy()
        ys = steps_fn(y, nd, h)[0].reshape(CHUNK, -1)
        out.append(ys.copy())
        y = ys[-1]
    return np.vstack(out)[:K]


def _node_rows(base: _Base, Qa, Va, Aa) -> np.ndarray:
    """The nodes (K, w) of the compiled functions: (q_a, v_a, a_a, base velocity, acceleration, gravity)."""
    return np.hstack([Qa, Va, Aa, base.v, base.a, base.gravity])


def _angle(line: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """The angle (rad) of each pendulum line (K, 3) from the gravity direction(s) (K, 3) or (1, 3)."""
    c = np.sum(line * gravity, axis=1) / (np.linalg.norm(line, axis=1) * np.linalg.norm(gravity, axis=1))
    return np.arccos(np.clip(c, -1.0, 1.0))


def simulate_swing(crane: Crane, t, Q, V, A, base=None, *, initial=None, settle_periods: float = SETTLE_PERIODS,
                   data=None) -> Swing:
    """The swing of `crane`'s hanging load along the trajectory (t (N,), Q, V, A (N, n) over the actuated
    joints), the base None, a `BaseState` or a `BaseMotion` covering t; initial: (q_p, v_p) at t[0]
    (None: hanging still, `models.hanging.hanging_still`, at rest). The module docstring says how."""
    s = crane.hanging
    if s is None:
        raise LiftplanError(f"crane '{crane.name}' has no hanging load", file=crane.source, key="tip.hanging")
    t = np.asarray(t, float)
    Q, V, A = (np.atleast_2d(np.asarray(x, float)) for x in (Q, V, A))
    at_samples = _Base(base, t)
    first = at_samples.state(0)
    if initial is None:
        q0, v0 = hanging_still(crane, Q[0], first, data), np.zeros(len(s.passive))
    else:
        q0, v0 = (np.asarray(x, float).reshape(len(s.passive)) for x in initial)
        if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(v0))):
            raise LiftplanError("the initial swing is not finite", key="initial_swing", valid="finite rad, rad/s")
    h_max = float(np.min(small_angle_periods(crane, Q[0], first, data))) / STEPS_PER_PERIOD

    steps_fn, samples_fn = _functions(crane, data)
    # per interval with dt > 0, m equal RK4 steps; the actuated motion and the base at s = j / (2 m), j = 0 .. 2 m
    h = np.diff(t)
    live = np.flatnonzero(h > 0)
    m = np.maximum(1, np.ceil(h[live] / h_max - 1e-9)).astype(int)
    y = np.r_[q0, v0]
    npas = len(s.passive)
    done_after = np.zeros(len(t) - 1, dtype=int)      # RK4 steps taken up to the end of each interval
    if live.size:
        nodes = 2 * m + 1
        offsets = np.r_[0, np.cumsum(nodes)[:-1]]
        which = np.repeat(np.arange(live.size), nodes)                       # the node's interval
        fraction = (np.arange(which.size) - offsets[which]) / (2 * m[which])
        hh = h[live]
        c = _hermite(Q[live], V[live], A[live], Q[live + 1], V[live + 1], A[live + 1], hh[:, None])
        Qn, Vn, An = _hermite_at(c[which], hh[which], fraction)
        rows = _node_rows(_Base(base, t[live][which] + hh[which] * fraction), Qn, Vn, An)
        interval = np.repeat(np.arange(live.size), m)                         # each step's interval
        first = offsets[interval] + 2 * (np.arange(interval.size) - np.r_[0, np.cumsum(m)[:-1]][interval])
        ys = _integrate(steps_fn, y, np.hstack([rows[first], rows[first + 1], rows[first + 2]]),
                        (hh / m)[interval])
        done_after[live] = m
        done_after = np.cumsum(done_after)
        states = np.vstack([y, ys[np.maximum(done_after - 1, 0)]])
        states[1:][done_after == 0] = y
        y = states[-1]
    else:
        states = np.tile(y, (len(t), 1))
    done = int(done_after[-1]) if len(done_after) else 0

    # at each sample: the pins' accelerations, the actuated torques with the swing, the pendulum line
    n = len(t)
    table = np.vstack([samples_fn(chunk)[0].reshape(CHUNK, -1).copy()
                       for chunk in _padded(np.hstack([_node_rows(at_samples, Q, V, A), states]).T)])[:n]
    a_p, tau, line = table[:, :npas], table[:, npas:npas + len(s.actuated)], table[:, npas + len(s.actuated):]
    angle = _angle(line, at_samples.gravity)

    # after set-down: crane at rest at its last pose, the base still at its last pose
    last = at_samples.state(n - 1)
    still = BaseState(last.rotation, np.zeros(6), np.zeros(6), last.position)
    periods = small_angle_periods(crane, Q[-1], still, data)
    q_eq = hanging_still(crane, Q[-1], still, data)
    dt = min(h_max, float(np.min(periods)) / STEPS_PER_PERIOD)
    count = max(1, math.ceil(settle_periods * float(np.max(periods)) / dt))
    rest_base = _Base(still, [0.0])
    rest = _node_rows(rest_base, Q[-1:], np.zeros_like(Q[-1:]), np.zeros_like(Q[-1:]))
    after = np.vstack([y, _integrate(steps_fn, y, np.tile(np.hstack([rest, rest, rest]), (count, 1)),
                                     np.full(count, dt))])
    lines = np.vstack([samples_fn(chunk)[0].reshape(CHUNK, -1).copy()
                       for chunk in _padded(np.hstack([np.tile(rest, (count + 1, 1)), after]).T)])[:count + 1]
    angle_after = _angle(lines[:, npas + len(s.actuated):], rest_base.gravity)
    states = states.reshape(n, 2, npas)
    after = after.reshape(count + 1, 2, npas)
    return Swing(s.passive_names, t, states[:, 0].copy(), states[:, 1].copy(), a_p, tau, angle, q0, v0, periods, q_eq,
                 t[-1] + dt * np.arange(count + 1), after[:, 0].copy(), after[:, 1].copy(), angle_after, done + count)
