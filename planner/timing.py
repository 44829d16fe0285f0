"""Time-optimal parameterisation of a lift path with toppra, under the crane's hydraulic limits.

toppra (Pham & Pham, "A new approach to time-optimal path parameterization
based on reachability analysis", IEEE T-RO 2018) works on s(t) along a fixed
path q(s), with u = s'' and x = s'^2. Every constraint is brought to its
canonical form, a(s) u + b(s) x + c(s) = w, F(s) w <= g(s), or to bounds on x;
each class below only computes those coefficients:

* `ActuatorForceConstraint`: every cylinder's rod force F_i = tau_j / J_l,ij(q)
  within [-pull, push] (tau_actuated = J_l^T F, one cylinder per joint; push no
  more than rod buckling allows at the cylinder's length l(q)) and every
  direct drive's torque within its limit (the slew drive; all joints of a URDF
  without cylinders). tau = M q' u + (M q'' + C(q, q') q') x + G(q, base) comes
  from the symbolic Newton-Euler of `models.dynamics`: toppra's generalized
  second-order constraint.
* `PumpFlowConstraint`: the oil all moving cylinders take at once,
  sum_i A_i |J_l,i q'(s)| s' <= Q_pump (A_i the piston area extending, the
  annulus retracting), and each cylinder's valve flow: a first-order
  constraint, a bound on x.
* joint velocity limits: toppra's own `JointVelocityConstraint`.

toppra's constraints cannot depend on time, so the vessel's motion enters as a
`BaseEnvelope`: the effective gravity g_eff = R^T g - a (tilt and linear
acceleration of the base) in a box about the level value, and the angular
acceleration in a box. The torque is affine in both, so the worst case over the
box is exact per constraint row: F (c_level + sum_k S_k d_k) <= g for all |d_k| <= h_k
is F c_level + sum_k |F S_k| h_k <= g, S_k the torque per unit of d_k. The base's
angular velocity w in its box |w_i| <= h_i enters too (`angular_velocity_reserve`):
its centrifugal and gyroscopic torques, quadratic in w, bounded term by term into
c(s), and its Coriolis torques, linear in w and in s', bounded with the largest
s' the joint speed and pump flow limits allow at each gridpoint.

The alternative to the box, `SeaRows` (issue 20, `[sea] method = "rows"`): each force row keeps
kappa_r sigma_r of its capacity, sigma_r the standard deviation of the row's sea part from the sea's
joint statistics (the channels with their true phases, `models.seakeeping.row_statistics`) and kappa_r
from the row's share of the stated probability, its zero up-crossing rate and the exposure
(`models.limits.reserve_factor`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import toppra as ta
from toppra.constraint import DiscretizationType, JointVelocityConstraint, LinearConstraint

from liftplan.models.basemotion import STANDARD_GRAVITY, BaseState
from liftplan.models.compiled import compile_function
from liftplan.models.crane import Crane
from liftplan.models.dynamics import (base_inputs, inverse_dynamics, payload_expression_model, rnea_expression,
                                     symbolic_inverse_dynamics)
from liftplan.models.errors import LiftplanError
from liftplan.models.limits import (BINDING, Limits, piecewise_exceedance_probability, reserve_factor, sea_row_groups,
                                    sea_row_moments, sea_row_weights, spend_probability)
from liftplan.models.seakeeping.report import design_envelope
from liftplan.models.seakeeping.row_statistics import LoadChannelSpectrum
from liftplan.models.seakeeping.row_statistics import of_sea as load_channels_of_sea

from .infeasibility import Infeasibility, from_toppra
from .path import LiftPath
from .planfile import motion_rows

# The planners keep this share of every capacity (force, buckling, pump and valve flow) for themselves and
# leave the rest in reserve: they see the motion only at their check points (toppra's gridpoints, the OCP's
# interval ends), and between those it may use a little more. The tests replay plans at 10 x finer
# resolution with the exact dynamics and find that little below 0.1 %, so a plan keeps every limit
# whole where `liftplan check` looks.
PLANNING_SHARE = 0.999
MAX_PATH_SPEED = 1e4       # toppra needs finite bounds on s': a path speed no limit of the crane reaches


@dataclass(frozen=True)
class BaseEnvelope:
    """The base motion as toppra sees it: half-widths of the effective-gravity box about (0, 0, -g) and of
    the angular-acceleration box, in base axes (m/s^2, rad/s^2)."""

    gravity_halfwidth: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angular_halfwidth: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angular_velocity_halfwidth: tuple[float, float, float] = (0.0, 0.0, 0.0)   # rad/s, base axes

    @classmethod
    def from_extremes(cls, roll: float, pitch: float, linear_acceleration, angular_acceleration,
                      g: float = STANDARD_GRAVITY) -> "BaseEnvelope":
        """From the largest roll and pitch (rad) and the largest base accelerations (per axis, base axes).

        R^T (0, 0, -g) = g (sin theta, -sin phi cos theta, -cos phi cos theta) for roll phi and pitch theta,
        so tilt moves g_eff by up to g sin theta, g sin phi and g (1 - cos phi cos theta)."""
        ax, ay, az = (abs(float(x)) for x in linear_acceleration)
        tilt = (g * math.sin(abs(pitch)) + ax, g * math.sin(abs(roll)) + ay,
                g * (1 - math.cos(roll) * math.cos(pitch)) + az)
        return cls(tilt, tuple(abs(float(x)) for x in angular_acceleration))

    @classmethod
    def from_design(cls, envelope, g: float = STANDARD_GRAVITY) -> "BaseEnvelope":
        """From the seakeeping design envelope (`models.seakeeping.report.design_envelope`): the most
        probable maxima of the specific force (acceleration minus the tilt's gravity component, per base
        axis, to first order) and of the angular acceleration; the second-order drop of the vertical
        gravity component, g (1 - cos tilt), is added to z."""
        f = np.abs(np.asarray(envelope.specific_force, dtype=float))
        f[2] += g * (1 - math.cos(envelope.tilt))
        return cls(tuple(float(x) for x in f),
                   tuple(float(x) for x in np.abs(np.asarray(envelope.angular_acceleration, dtype=float))),
                   tuple(float(x) for x in np.abs(np.asarray(envelope.angular_velocity, dtype=float))))

    @classmethod
    def of_sea(cls, sea, exposure: float | None = None) -> "BaseEnvelope":
        """The envelope of a `planner.sea.SeaState` (calm for None): the design envelope over ``exposure``
        (s; default the sea's own exposure, else 3 hours) at the sea's non-exceedance probability."""
        if sea is None:
            return cls()
        exposure = exposure if exposure is not None else sea.exposure
        return cls.from_design(design_envelope(sea.hs, sea.tp, sea.gamma, sea.heading_deg, sea.speed, sea.pedestal,
                                               **({} if exposure is None else {"duration": exposure}),
                                               vessel=sea.vessel, probability=sea.probability))

    @property
    def is_calm(self) -> bool:
        return not any(self.gravity_halfwidth) and not any(self.angular_halfwidth) and \
            not any(self.angular_velocity_halfwidth)

    def excess(self, motion, g: float = STANDARD_GRAVITY) -> np.ndarray:
        """(9,) the largest |d_k| / h_k of a `BaseMotion` over its samples, d the effective gravity's deviation
        from level (its level value (0, 0, g) less the base's specific force, `BaseMotion.specific_force`), the
        angular acceleration and the angular velocity: all <= 1 where the motion stays in this box."""
        d_gravity = np.array([0.0, 0.0, g]) - motion.specific_force(g)
        d = np.hstack([d_gravity, motion.acceleration[:, 3:], motion.velocity[:, 3:]])
        h = np.concatenate([self.gravity_halfwidth, self.angular_halfwidth, self.angular_velocity_halfwidth])
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(h > 0, np.max(np.abs(d), axis=0) / np.where(h > 0, h, 1.0), np.inf)

    def to_dict(self) -> dict:
        """Half-widths as plan.json states them (SI, base axes)."""
        return {"specific_force_m_s2": list(self.gravity_halfwidth),
                "angular_acceleration_rad_s2": list(self.angular_halfwidth),
                "angular_velocity_rad_s": list(self.angular_velocity_halfwidth)}


CALM = BaseEnvelope()


def sea_reserve(envelope: BaseEnvelope, sensitivities: dict, rotation=None, fabs=np.abs):
    """The joint torque the sea's envelope may add in its worst direction, the one sum behind every planner's
    reserve: sum_k |S_k| h_k over the effective gravity's and angular acceleration's channels (tau is affine
    in them: S_k = dtau/d(g_eff, alpha)_k, `sensitivities` k -> S_k for the channels with h_k > 0) plus, with
    the rotation terms [Q_00, Q_11, Q_22, P_01, P_02, P_12, C_0, C_1, C_2] of `_RotationTerms` at the joint
    velocities, sum_i |Q_ii| h_i^2 + sum_i<j |P_ij| h_i h_j + sum_i |C_i| h_i for the base's angular velocity
    in its box. A force row gain * tau_j takes |gain| times this of its capacity."""
    halfwidths = np.concatenate([envelope.gravity_halfwidth, envelope.angular_halfwidth])
    reserve = 0.0
    for k, S in sensitivities.items():
        reserve = reserve + fabs(S) * halfwidths[k]
    if rotation is not None:
        w = np.asarray(envelope.angular_velocity_halfwidth, dtype=float)
        weights = [w[0] ** 2, w[1] ** 2, w[2] ** 2, w[0] * w[1], w[0] * w[2], w[1] * w[2], w[0], w[1], w[2]]
        reserve = reserve + sum(fabs(T) * h for T, h in zip(rotation, weights))
    return reserve


def envelope_torque_reserve(crane: Crane, q, envelope: BaseEnvelope, data=None, v=None, symbolic: bool = False):
    """`sea_reserve` at q (n,) or (N, n), the sensitivities from the dynamics at rest (Pinocchio RNEA; tau is
    affine in the base's acceleration); with joint velocities v (N, n), also the base's angular velocity's
    share (`_RotationTerms` at (q, v), as `angular_velocity_reserve` takes it along a path).
    symbolic: q (and v) CasADi vectors, the same sums over `models.dynamics.symbolic_inverse_dynamics`."""
    if symbolic:
        f = symbolic_inverse_dynamics(crane)
        z = ca.DM.zeros(crane.nq)

        def at_rest(state):
            return f(q, z, z, *base_inputs(state))
        fabs = ca.fabs
    else:
        q = np.asarray(q, float)
        z = np.zeros_like(q)

        def at_rest(state):
            return inverse_dynamics(crane, q, z, z, state, data)
        fabs = np.abs
    halfwidths = np.concatenate([envelope.gravity_halfwidth, envelope.angular_halfwidth])
    sensitivities, level = {}, None
    for k in np.flatnonzero(halfwidths > 0):
        level = at_rest(None) if level is None else level
        unit = np.zeros(6)
        unit[k] = -1.0 if k < 3 else 1.0   # base_acceleration: g_eff = g - a, so a = -e_k
        sensitivities[int(k)] = at_rest(BaseState(rotation=np.eye(3), acceleration=unit)) - level
    rotation = None
    if v is not None and np.any(np.asarray(envelope.angular_velocity_halfwidth) > 0):
        if symbolic:
            rotation = rotation_terms(crane, data).symbolic(q, v)
        else:
            rotation = rotation_terms(crane, data)(np.atleast_2d(q), np.atleast_2d(np.asarray(v, float)))
            rotation = [T[0] for T in rotation] if np.ndim(q) == 1 else rotation
    reserve = sea_reserve(envelope, sensitivities, rotation, fabs)
    if symbolic:
        return reserve if sensitivities or rotation is not None else ca.DM.zeros(crane.nq)
    return reserve + np.zeros_like(q)


# ------------------------------------------------------------------------------------------------
# symbolic terms, built once per crane and mapped over the gridpoints
# ------------------------------------------------------------------------------------------------

class _Batched:
    """A casadi.Function of one point (dense column-vector inputs) evaluated at N points, the rows of its
    input arrays: its map over WIDTH points compiled to C (`models.compiled`; the casadi.Function itself
    with LIFTPLAN_NO_COMPILE), WIDTH points a call, the last call padded with the previous call's points.
    The fixed width makes one library per function whatever N (a planner's gridpoints, a check's states);
    calling a casadi.Function from Python costs more than the RNEA of 200 points in C. Its buffers are its
    own: one instance per thread (a `CraneData`'s)."""

    WIDTH = 64

    def __init__(self, f: ca.Function):
        for i in range(f.n_in()):
            if not (f.sparsity_in(i).is_dense() and f.size2_in(i) == 1):
                raise ValueError(f"{f.name()}: input {f.name_in(i)} is not a dense column vector")
        self.function = f
        self.mapped = compile_function(f.map(self.WIDTH))
        self._inputs = [np.zeros((self.WIDTH, f.nnz_in(i))) for i in range(f.n_in())]   # one point per row
        self._sizes = [f.nnz_out(i) for i in range(f.n_out())]

    def __call__(self, *inputs: np.ndarray) -> list[np.ndarray]:
        """One (N, nnz) array per output for inputs of shape (N, size) each."""
        N = inputs[0].shape[0]
        out = [np.empty((N, size)) for size in self._sizes]
        for start in range(0, N, self.WIDTH):
            stop = min(start + self.WIDTH, N)
            for buf, x in zip(self._inputs, inputs):
                buf[:stop - start] = x[start:stop]
            # the map's inputs are (n, WIDTH), its outputs (nnz, WIDTH) column-major: one point per row here
            for o, r in zip(out, self.mapped(*(x.T for x in self._inputs))):
                o[start:stop] = r.reshape(self.WIDTH, -1)[:stop - start]
        return out


class _PathTerms:
    """casadi Functions of (q, q', q'') giving the torque coefficients a, b, c_level and the envelope
    sensitivities the sea needs, evaluated at N gridpoints at once (`_Batched`, compiled)."""

    def __init__(self, crane: Crane):
        n, sym = crane.nq, ca.SX.sym
        self.q, self.qs, self.qss, self.m = sym("q", n), sym("qs", n), sym("qss", n), sym("payload")
        # the payload is a parameter of the functions: one compiled library for every load (`_payload`)
        self.model, self.point_mass = payload_expression_model(crane, self.m)
        self.payload = float(crane.load_mass)
        self.n = n
        self._functions: dict[tuple, _Batched] = {}

    def _torque_function(self, sensitivities: tuple[int, ...]) -> _Batched:
        """Outputs a, b, c and, for each k in `sensitivities`, d tau / d(g_eff, alpha)_k (k = 0..5)."""
        f = self._functions.get(sensitivities)
        if f is None:
            q, qs, qss, n = self.q, self.qs, self.qss, self.n
            zero3, zero6, zero = ca.SX.zeros(3), ca.SX.zeros(6), ca.SX.zeros(n)

            def rnea(v, a, base_acc, gravity):
                return rnea_expression(self.model, q, v, a, zero6, base_acc, gravity, self.point_mass)

            unit = np.eye(6)
            outputs = [rnea(zero, qs, zero6, zero3),                                       # a(s) = M q'
                       rnea(qs, qss, zero6, zero3),                                        # b(s) = M q'' + C q'
                       rnea(zero, zero, zero6, ca.DM([0, 0, -STANDARD_GRAVITY]))]           # c(s), level base
            # torque per unit effective gravity (k < 3) or base angular acceleration (k >= 3)
            outputs += [rnea(zero, zero, zero6, ca.DM(unit[k, :3])) if k < 3 else
                        rnea(zero, zero, ca.DM(unit[k]), zero3) for k in sensitivities]
            f = self._functions[sensitivities] = _Batched(ca.Function("path_terms", [q, qs, qss, self.m], outputs))
        return f

    def __call__(self, q: np.ndarray, qs: np.ndarray, qss: np.ndarray, sensitivities=()) -> list[np.ndarray]:
        """[a, b, c, then one (N, n) array per requested sensitivity], each (N, n)."""
        return self._torque_function(tuple(sensitivities))(q, qs, qss, _payload(self.payload, q))

    def sensitivities(self, q: np.ndarray) -> list[np.ndarray]:
        """The six d tau / d(g_eff, alpha)_k at states q (N, n), each (N, n) (they depend on q alone)."""
        zero = np.zeros_like(q)
        return self(q, zero, zero, range(6))[3:9]

    def symbolic_sensitivities(self, q) -> list:
        """The same six at a symbolic state q (a CasADi n-vector), at this crane's payload."""
        zero = ca.DM.zeros(self.n)
        return self._torque_function(tuple(range(6))).function(q, zero, zero, self.payload)[3:9]


def path_terms(crane: Crane, data=None) -> _PathTerms:
    """The crane's path terms, built once into its work buffer (`CraneData.symbolic`)."""
    data = data if data is not None else crane.default_data()
    return data.built("timing.path_terms", lambda: _PathTerms(crane))


class _RotationTerms:
    """A casadi Function of (q, q') for a base turning at w (base axes), evaluated at N gridpoints at once
    (`_Batched`, compiled): the torque
    tau_ww(w) = sum_ij w_i w_j Q_ij(q) (centrifugal and gyroscopic; Q_ii and P_ij = Q_ij + Q_ji, i < j) and
    the Coriolis torque tau_wq = s' sum_i w_i C_i(q, q'), from the symbolic Newton-Euler with base velocity
    (0, w), no base acceleration and no gravity."""

    def __init__(self, crane: Crane):
        n, sym = crane.nq, ca.SX.sym
        q, qs, m = sym("q", n), sym("qs", n), sym("payload")
        zero, zero3, zero6 = ca.SX.zeros(n), ca.DM.zeros(3), ca.DM.zeros(6)
        model, point_mass = payload_expression_model(crane, m)     # the payload a parameter, as `_PathTerms`
        self.payload = float(crane.load_mass)

        def rnea(v, w):
            return rnea_expression(model, q, v, zero, ca.vertcat(zero3, ca.DM(w)), zero6, zero3, point_mass)

        e = np.eye(3)
        diag = [rnea(zero, e[i]) for i in range(3)]
        pairs = [rnea(zero, e[i] + e[j]) - diag[i] - diag[j] for i, j in ((0, 1), (0, 2), (1, 2))]
        moving = rnea(qs, np.zeros(3))
        coriolis = [rnea(qs, e[i]) - moving - diag[i] for i in range(3)]
        self.function = ca.Function("rotation_terms", [q, qs, m], diag + pairs + coriolis)
        self._batched = None

    def __call__(self, q: np.ndarray, qs: np.ndarray) -> list[np.ndarray]:
        """[Q_00, Q_11, Q_22, P_01, P_02, P_12, C_0, C_1, C_2], each (N, n)."""
        if self._batched is None:       # compiled on first numeric use (the online generator's is symbolic)
            self._batched = _Batched(self.function)
        return self._batched(q, qs, _payload(self.payload, q))

    def symbolic(self, q, qs) -> list:
        """The nine terms at a symbolic state (CasADi n-vectors), at this crane's payload."""
        return self.function(q, qs, self.payload)


def _payload(mass: float, q: np.ndarray) -> np.ndarray:
    """The payload as the batched functions' per-point input: (N, 1)."""
    return np.full((np.atleast_2d(q).shape[0], 1), mass)


def rotation_terms(crane: Crane, data=None) -> _RotationTerms:
    """The crane's rotation terms, built once into its work buffer (`CraneData.symbolic`)."""
    data = data if data is not None else crane.default_data()
    return data.built("timing.rotation_terms", lambda: _RotationTerms(crane))


def path_speed_bound(crane: Crane, q: np.ndarray, qs: np.ndarray) -> np.ndarray:
    """(N,) the largest s' any plan may have at each gridpoint: each joint's speed limit and, with
    cylinders and a pump, every flow limit at its whole capacity (the first-order limits every plan keeps)."""
    vlim = crane.default_data().limits.speed_limit
    bound = np.min(vlim / np.maximum(np.abs(qs), 1e-12), axis=1)
    if crane.system is not None and any(c.bore is not None for c in crane.cylinders):
        bound = np.minimum(bound, PumpFlowConstraint(crane).path_speed_limits(q, qs).min(axis=1))
    return np.minimum(bound, MAX_PATH_SPEED)


def angular_velocity_reserve(crane: Crane, envelope: BaseEnvelope, q: np.ndarray, qs: np.ndarray,
                             data=None) -> np.ndarray:
    """(N, n) the most the base's angular velocity |w_i| <= h_i may add to each joint's torque along a path
    (`sea_reserve` of the rotation terms at the joint velocities s'_max q'(s), s'_max the largest path speed
    any plan may have there, `path_speed_bound`: the Coriolis terms are linear in the joint velocity); zero in
    calm water."""
    if not np.any(np.asarray(envelope.angular_velocity_halfwidth) > 0):
        return np.zeros_like(q)
    sdot = path_speed_bound(crane, q, qs)
    return sea_reserve(envelope, {}, rotation_terms(crane, data)(q, sdot[:, None] * qs))


# ------------------------------------------------------------------------------------------------
# the probabilistic load rows (issue 20)
# ------------------------------------------------------------------------------------------------

RATE_NODES = 400           # zero up-crossing rates at which a `SeaRows` solves its reserve factors once
LOWEST_RATE = 1e-3         # Hz, the lowest node: a slower row takes the factor of this rate (a larger one)


@dataclass(frozen=True, eq=False)
class SeaRows:
    """The sea as toppra's probabilistic load rows see it: the sea's load-channel spectrum (its moment
    matrices), the exposure T (s), the stated non-exceedance probability p and the budget of exceedance
    probability of each group of rows with one load (`models.limits.sea_row_groups` of `rows`;
    `models.limits.spend_probability`, summing to 1 - p). A row r keeps kappa_r sigma_r of its capacity at
    every gridpoint: sigma_r and the up-crossing rate nu_r of its sea part from its weights
    (`models.limits.sea_row_weights`: gain x the path terms' sensitivities and the rotation terms' Coriolis part;
    the variance is convex in the path speed s', so the larger of s' = 0 and the largest s' any plan may have,
    `path_speed_bound`), kappa_r = `reserve_factor`(budget_r, nu_r, T). The factors are solved once per object
    on `RATE_NODES` rates from `LOWEST_RATE` to the sea's highest encounter frequency over 2 pi (no row's rate
    exceeds it: m2 <= omega_e,max^2 m0), and each row takes the factor of the node at or above its rate
    (kappa grows with the rate: never less than its own)."""

    spectrum: LoadChannelSpectrum
    exposure: float
    probability: float
    groups: tuple                      # tuple of tuples of row indices (`sea_row_groups`)
    group_budgets: tuple               # (G,) probabilities, summing to 1 - p

    @classmethod
    def of(cls, spectrum: LoadChannelSpectrum, rows, exposure: float, probability: float,
           group_budgets=None) -> "SeaRows":
        """For `Limits.rows` ``rows``; ``group_budgets`` None: 1 - p spent evenly over the groups (no plan
        yet: `spend_probability` of zero probabilities)."""
        groups = tuple(sea_row_groups(rows))
        if group_budgets is None:
            group_budgets = spend_probability(probability, np.zeros(len(groups)))
        budgets = np.asarray(group_budgets, float)
        if budgets.shape != (len(groups),) or np.any(budgets <= 0):
            raise LiftplanError(f"{budgets.size} budgets for {len(groups)} groups of rows", key="group_budgets",
                                valid="one positive probability per group")
        return cls(spectrum, float(exposure), float(probability), groups, tuple(float(b) for b in budgets))

    @classmethod
    def of_sea(cls, sea, rows, exposure: float, group_budgets=None) -> "SeaRows":
        """For a `planner.sea.SeaState` (its spectrum and probability)."""
        return cls.of(load_channels_of_sea(sea), rows, exposure, sea.probability, group_budgets)

    @property
    def row_budgets(self) -> np.ndarray:
        """(R,) each row's budget: its group's."""
        out = np.empty(sum(len(g) for g in self.groups))
        for g, budget in zip(self.groups, self.group_budgets):
            out[list(g)] = budget
        return out

    def _table(self):
        """(nodes (K,), factors (U, K), the rows' index (R,) into the U distinct budgets), solved once."""
        table = self.__dict__.get("_factor_table")
        if table is None:
            top = max(float(np.max(np.abs(self.spectrum.omega_e))) / (2.0 * math.pi), 2.0 * LOWEST_RATE)
            nodes = np.geomspace(LOWEST_RATE, top, RATE_NODES)
            distinct, index = np.unique(self.row_budgets, return_inverse=True)
            factors = reserve_factor(distinct[:, None], nodes[None, :], self.exposure)
            table = (nodes, factors, index)
            object.__setattr__(self, "_factor_table", table)
        return table

    def factor(self, rates: np.ndarray) -> np.ndarray:
        """(..., R) kappa of the rows at zero up-crossing rates (..., R): the factor of the rate node at or above."""
        nodes, factors, index = self._table()
        at = np.minimum(np.searchsorted(nodes, rates, side="left"), nodes.size - 1)
        return factors[index, at]

    def reserve(self, crane: Crane, rows, gains: np.ndarray, q: np.ndarray, qs: np.ndarray, sensitivities,
                data=None) -> np.ndarray:
        """(N, R) the load each row keeps for the sea at gridpoints q (N, n) of a path with tangents qs: kappa_r
        sigma_r (class doc); ``gains`` (N, R) the rows' gains, ``sensitivities`` the six (N, n) dtau /
        d(g_eff, alpha)_k (`path_terms`). A row's weights are its gain times its joint's (`sea_row_weights` of
        a unit gain), so sigma_r = |gain_r| sigma_j and nu_r = nu_j: the statistics are taken once per joint."""
        sdot = path_speed_bound(crane, q, qs)
        out = [self.factor(rate) * sigma * np.abs(gains)
               for sigma, rate in (self.statistics(crane, rows, q, sensitivities, v, data)
                                   for v in (None, sdot[:, None] * qs))]
        return np.maximum(*out)

    def statistics(self, crane: Crane, rows, q: np.ndarray, sensitivities, v: np.ndarray | None = None,
                   data=None) -> tuple[np.ndarray, np.ndarray]:
        """(sigma, rate), each (N, R): every row's sea part per unit gain, its standard deviation and zero
        up-crossing rate, at states q (N, n) with joint velocities v (N, n; None: at rest). The weights of a
        unit gain (`sea_row_weights`) are its joint's, so the statistics are taken once per joint."""
        coriolis = None if v is None else rotation_terms(crane, data)(q, v)[6:9]
        joints = sorted({row.joint for row in rows})
        first = [next(row for row in rows if row.joint == j) for j in joints]
        unit = [np.ones(q.shape[0])] * len(first)
        weights = np.stack(sea_row_weights(first, unit, list(sensitivities), coriolis), axis=1)   # (N, J, 9)
        st = self.spectrum.row_statistics(weights)
        at = np.array([joints.index(row.joint) for row in rows])
        return st["sigma"][..., at], st["rate"][..., at]

    def to_dict(self, rows=None) -> dict:
        """plan.json's `sea_state.rows`: the exposure, the probability and each group's budget (its rows' names
        and kinds when ``rows`` are given)."""
        groups = []
        for g, budget in zip(self.groups, self.group_budgets):
            entry = {"budget": budget, "rows": list(g)}
            if rows is not None:
                entry["names"] = [f"{rows[i].name} ({rows[i].kind}{'' if rows[i].kind != 'torque' else ' +' if rows[i].sign > 0 else ' -'})"
                                  for i in g]
            groups.append(entry)
        return {"exposure_s": self.exposure, "probability": self.probability, "groups": groups,
                "spectrum": self.spectrum.source}


ROW_SAMPLES = 2            # `row_exceedance`: the rows per gridpoint interval (its ends and midpoint)


def row_exceedance(crane: Crane, sea_rows: SeaRows, plan: "TimedLift", capacity_factor: float = 1.0, data=None,
                   limits: Limits | None = None) -> np.ndarray:
    """(G,) each group of rows' probability of exceeding its capacity (times ``capacity_factor``) at least once
    along a toppra plan in the sea of ``sea_rows``: `models.limits.piecewise_exceedance_probability` of the
    group's margin (the least of its rows' capacity less their mean load gain tau_j on a level base, the one
    load of the group) and of its sea part's moments, the weights (`sea_row_weights`, the Coriolis part at the
    planned joint velocities) and their rates along the motion, at both ends and the middle of every gridpoint
    interval (`planfile.motion_rows`: the acceleration jumps at the gridpoints, the margin with it)."""
    limits = limits if limits is not None else (data if data is not None else crane.default_data()).limits
    t, q, v, a, _ = motion_rows(plan.sample, plan.t, ROW_SAMPLES)
    shape = (-1, ROW_SAMPLES + 1)
    T = t.reshape(shape)
    h = (T[:, 1] - T[:, 0])[:, None]

    def rate(x):        # d/dt within each interval (equally spaced samples)
        x = x.reshape(shape + x.shape[1:])
        return np.gradient(x, axis=1) / h.reshape(h.shape + (1,) * (x.ndim - 2))

    tau = inverse_dynamics(crane, q, v, a, None, data)
    rows = limits.rows
    pairs = limits.force_rows(q)
    gains = [np.broadcast_to(np.asarray(g, float), t.shape) for g, _ in pairs]
    S = path_terms(crane, data)(q, np.zeros_like(q), np.zeros_like(q), tuple(range(6)))[3:]
    C = rotation_terms(crane, data)(q, v)[6:9]
    weights = sea_row_weights(rows, gains, S, C)
    sp = sea_rows.spectrum
    out = np.empty(len(sea_rows.groups))
    for k, group in enumerate(sea_rows.groups):
        r0 = group[0]
        load = gains[r0] * tau[:, rows[r0].joint]
        capacity = np.min(np.stack([np.broadcast_to(capacity_factor * np.asarray(pairs[r][1], float), t.shape)
                                    for r in group]), axis=0)
        margin = (capacity - load).reshape(shape)
        w = weights[r0]
        variance, covariance, rate_variance = sea_row_moments(w.reshape(shape + (9,)), rate(w), sp.m0, sp.m2,
                                                              sp.cross)
        # a row the sea does not reach (sigma 0: the slew in a long-crested head sea) has u = b / s -> inf,
        # exp(-u^2 / 2) -> 0: the overflow of u^2 on the way is the right limit
        with np.errstate(over="ignore", under="ignore"):
            out[k] = piecewise_exceedance_probability(T, margin, rate(capacity - load), variance, covariance,
                                                      rate_variance)
    return out


def respend(sea_rows: SeaRows, group_probabilities) -> SeaRows:
    """The same rows with 1 - p spent again from each group's exceedance probability P_g along the plan made
    with them (`row_exceedance`): the targets of `spend_probability`(p, P_g), each binding group's scaled by
    its budget over P_g where the plan spent more than its budget (P_g roughly proportional to the budget, so
    the next plan's P_g meets its target: a row reached by a jump of the mean load, a bang-bang switch of the
    plan, exceeds more often than the held level its budget was solved for). A group never gets more than its
    target, so the budgets sum to at most 1 - p."""
    P = np.asarray(group_probabilities, float)
    target = spend_probability(sea_rows.probability, P)
    old = np.asarray(sea_rows.group_budgets, float)
    scale = np.where(P > old, old / np.maximum(P, 1e-300), 1.0)
    budgets = np.maximum(target * scale, 1e-300)
    return SeaRows(sea_rows.spectrum, sea_rows.exposure, sea_rows.probability, sea_rows.groups,
                   tuple(float(b) for b in budgets))


# ------------------------------------------------------------------------------------------------
# constraints in toppra's canonical form
# ------------------------------------------------------------------------------------------------

class ActuatorForceConstraint(LinearConstraint):
    """Rod forces, rod buckling and drive torques within their capacity (`models.limits.Limits.force_rows`:
    gain(q) tau_j <= capacity(q)), with the base inside an envelope (module doc), or, with ``sea_rows``, each
    row keeping the reserve of its probabilistic row (`SeaRows`; the envelope is then not used)."""

    def __init__(self, crane: Crane, envelope: BaseEnvelope = CALM, capacity_factor: float = 1.0, data=None,
                 limits: Limits | None = None, sea_rows: SeaRows | None = None):
        super().__init__()
        self.crane, self.envelope, self.capacity_factor = crane, envelope, capacity_factor
        self.sea_rows = sea_rows
        self.data = data     # None: the calling thread's own (the path terms' compiled buffers are per thread)
        self.limits = limits if limits is not None else (data if data is not None else crane.default_data()).limits
        if not self.limits.rows:
            raise LiftplanError(f"crane '{crane.name}' has neither cylinders nor joint effort limits to plan with",
                                file=crane.source)
        self.joints = np.array([row.joint for row in self.limits.rows], int)
        # Interpolation: each interval's (u, x) must hold at both its ends, where the motion really
        # passes with that u; collocation checks the start only and overshoots between gridpoints
        self.set_discretization_type(DiscretizationType.Interpolation)
        # toppra's F is one identity for every gridpoint: the rows' coefficients are computed here, so seidel
        # takes them with one matrix product instead of three per gridpoint in a Python loop
        self.identical = True
        self.names = [row.name for row in self.limits.rows]
        self.last = None

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        grid = np.asarray(gridpoints)
        q, qs, qss = path(grid), path(grid, 1), path(grid, 2)
        if self.sea_rows is not None:
            active = tuple(range(6))
        else:
            halfwidths = np.concatenate([self.envelope.gravity_halfwidth, self.envelope.angular_halfwidth])
            active = tuple(int(k) for k in np.flatnonzero(halfwidths > 0))
        out = path_terms(self.crane, self.data)(q, qs, qss, active)
        a, b, c = out[0], out[1], out[2]
        sensitivities = out[3:]
        lengths, transmissions = self.limits.kinematics(q)
        self.limits.check_leverage(q, transmissions=transmissions)
        gain, g = np.zeros((len(grid), len(self.names))), np.zeros((len(grid), len(self.names)))
        for k, (gain_k, cap) in enumerate(self.limits.force_rows(q, lengths=lengths, transmissions=transmissions)):
            gain[:, k] = gain_k
            g[:, k] = self.capacity_factor * cap
        self.capacity = g.copy()
        if self.sea_rows is not None:
            # each row's probabilistic reserve kappa_r sigma_r (`SeaRows`)
            g -= self.sea_rows.reserve(self.crane, self.limits.rows, gain, q, qs, sensitivities, self.data)
        else:
            # worst case of the base over the envelope box, row by row: |gain| times the joint's sea reserve
            reserve = sea_reserve(self.envelope, dict(zip(active, sensitivities)))
            reserve = reserve + angular_velocity_reserve(self.crane, self.envelope, q, qs, self.data)
            g -= np.abs(gain) * np.broadcast_to(reserve, q.shape)[:, self.joints]
        self.last = (grid, a, b, c, gain, g)
        # The rows gain tau_j <= g at each interval's start and end, w = (a + 2 delta b) u + b x + c at its
        # end (toppra's canlinear_colloc_to_interpolate, the last gridpoint's end its start), F the identity
        def ahead(x):
            return np.concatenate([x[1:], x[-1:]])
        delta = np.append(np.diff(grid), 0.0)[:, None]
        gain_end, g_end = ahead(gain), ahead(g)
        rows = np.hstack([gain * a[:, self.joints], gain_end * (ahead(a) + 2 * delta * ahead(b))[:, self.joints]])
        b_rows = np.hstack([gain * b[:, self.joints], gain_end * ahead(b)[:, self.joints]])
        c_rows = np.hstack([gain * c[:, self.joints] - g, gain_end * ahead(c)[:, self.joints] - g_end])
        k = 2 * len(self.names)
        return rows, b_rows, c_rows, np.eye(k), np.zeros(k), None, None

    def load(self, u=0.0, x=0.0) -> np.ndarray:
        """(N, k) each row's load gain * tau_j at the gridpoints of the last solve, at (u, x): holding
        still (u = x = 0) by default."""
        _, a, b, c, gain, _ = self.last
        return gain * (a * np.reshape(u, (-1, 1)) + b * np.reshape(x, (-1, 1)) + c)[:, self.joints]

    def usage(self, u: np.ndarray, x: np.ndarray) -> np.ndarray:
        """(N, k) fraction of each row's capacity used at the solved (u, x), after the last solve."""
        # share of the capacity in use, the envelope's reserve for the sea counted as used
        return (self.load(u, x) + self.capacity - self.last[-1]) / self.capacity


class PumpFlowConstraint(LinearConstraint):
    """Every flow limit of `models.limits.Limits.flow_rows` (each valve, the pump's sum over every actuator,
    cylinders and the slew drive) along the path: flow(q'(s)) s' <= capacity, the flows positively
    homogeneous in the speed, so per unit s' along the path: bounds on x = s'^2."""

    def __init__(self, crane: Crane, capacity_factor: float = 1.0, data=None, limits: Limits | None = None):
        super().__init__()
        self.crane, self.capacity_factor = crane, capacity_factor
        self.limits = limits if limits is not None else (data if data is not None else crane.default_data()).limits
        if crane.system is None or not self.limits.actuators:
            raise LiftplanError(f"crane '{crane.name}' has no pump and cylinder data", file=crane.source)
        none = [np.zeros(1)] * len(self.limits.actuators)
        self.names = [name for name, _, _ in self.limits.flow_rows(none)]
        self.last = None

    def path_speed_limits(self, q: np.ndarray, qs: np.ndarray) -> np.ndarray:
        """(N, k) the largest s' each flow row allows at its whole capacity: capacity over its flow per unit s'."""
        rows = self.limits.flow_rows(self.limits.flows(q, qs))
        return np.stack([capacity / np.maximum(flow, 1e-12) for _, flow, capacity in rows], axis=1)

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        q, qs = path(gridpoints), path(gridpoints, 1)
        sdot_max = self.capacity_factor * self.path_speed_limits(q, qs)
        self.last = (np.asarray(gridpoints), sdot_max)
        xbound = np.zeros((len(gridpoints), 2))
        xbound[:, 1] = np.minimum(np.min(sdot_max, axis=1), MAX_PATH_SPEED) ** 2
        return None, None, None, None, None, None, xbound

    def usage(self, u: np.ndarray, x: np.ndarray) -> np.ndarray:
        _, sdot_max = self.last
        return np.sqrt(np.maximum(x, 0))[:, None] / sdot_max


class JointSpeedConstraint(JointVelocityConstraint):
    """toppra's joint velocity limits, remembering the bound for the active-limit report."""

    def __init__(self, crane: Crane, data=None):
        vlim = (data if data is not None else crane.default_data()).limits.speed_limit
        super().__init__(np.stack([-vlim, vlim], axis=1))
        self.speed_limit = vlim
        self.names = [f"{name}.speed" for name in crane.joint_names]
        self.last = None

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        qs = path(gridpoints, 1)
        self.last = (np.asarray(gridpoints), np.abs(qs))
        return super().compute_constraint_params(path, gridpoints)

    def usage(self, u: np.ndarray, x: np.ndarray) -> np.ndarray:
        _, rate = self.last
        return np.sqrt(np.maximum(x, 0))[:, None] * rate / self.speed_limit


# ------------------------------------------------------------------------------------------------
# the planner
# ------------------------------------------------------------------------------------------------

@dataclass
class TimedLift:
    """The time-optimal lift: samples at the gridpoints' times, and the exact parameterisation behind them."""

    crane: Crane
    path: LiftPath
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    limits_active: list
    segment_times: list               # (t_start, t_end, name) of each segment
    feasible: bool = True
    message: str = ""
    trajectories: list = field(default_factory=list, repr=False)   # toppra trajectory per segment
    infeasibility: object = None      # planner.infeasibility.Infeasibility when not feasible
    active_usage: list = field(default_factory=list)   # per sample, the most used limit's share of capacity

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else math.inf

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, v, a at any times within the lift (exact toppra parameterisation, constant u per interval)."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        n = self.crane.nq
        q, v, a = (np.zeros((len(times), n)) for _ in range(3))
        for (t0, t1, _), traj in zip(self.segment_times, self.trajectories):
            inside = (times >= t0 - 1e-12) & (times <= t1 + 1e-12)
            local = np.clip(times[inside] - t0, 0, traj.duration)
            q[inside], v[inside], a[inside] = traj(local), traj(local, 1), traj(local, 2)
        return q, v, a


def default_constraints(crane: Crane, envelope: BaseEnvelope = CALM, capacity_factor: float = 1.0, data=None,
                        sea_rows: SeaRows | None = None) -> list:
    """Every limit the crane has: actuator forces (the sea as the envelope's box, or as ``sea_rows``), pump and
    valve flows (when it has cylinders), joint speeds."""
    constraints = [JointSpeedConstraint(crane, data),
                   ActuatorForceConstraint(crane, envelope, capacity_factor, data, sea_rows=sea_rows)]
    if crane.system is not None and any(c.bore is not None for c in crane.cylinders):
        constraints.append(PumpFlowConstraint(crane, capacity_factor, data))
    return constraints


def _active_limits(constraints, gridpoints, sd, sdd, usage_out=None) -> list:
    """Per gridpoint the binding limit's name (or None); its usage appended to `usage_out` (NaN: none)."""
    x, u = sd ** 2, sdd
    names, usage = [], []
    for c in constraints:
        if getattr(c, "last", None) is None:
            continue
        names += c.names
        usage.append(c.usage(u, x))
    if not usage:       # only foreign constraints (toppra's own classes): nothing to report
        if usage_out is not None:
            usage_out.extend([math.nan] * len(gridpoints))
        return [None] * len(gridpoints)
    usage = np.concatenate(usage, axis=1)
    best = np.argmax(usage, axis=1)
    top = usage[np.arange(len(best)), best].tolist()
    if usage_out is not None:
        usage_out.extend(top)
    return [names[j] if u >= BINDING else None for j, u in zip(best.tolist(), top)]


def _diagnose(constraints, gridpoints) -> str:
    """Where and why a path cannot be followed: the first gridpoint where holding still breaks a limit."""
    for c in constraints:
        if isinstance(c, ActuatorForceConstraint) and c.last is not None:
            load, g = c.load(), c.last[-1]
            excess = load - g
            i, k = np.unravel_index(np.argmax(excess / np.abs(g).clip(1e-9)), excess.shape)
            if excess[i, k] > 0:
                return (f"{c.names[k]} exceeded at s = {gridpoints[i]:.3f}: holding still needs "
                        f"{abs(load[i, k]) / 1e3:.1f} kN (kN m for a drive) against {g[i, k] / 1e3:.1f} available "
                        f"({100 * (load[i, k] / g[i, k] - 1):.1f} % over; capacity {c.capacity[i, k] / 1e3:.1f}, "
                        f"the rest held back for the sea)")
    return "toppra found no feasible parameterisation (the limits leave no controllable speed)"


def _static_infeasibility(crane, constraints, grid, where, seg_path):
    """The force rows holding still breaks, as a report (`planner.infeasibility.from_toppra`), or None."""

    for c in constraints:
        if isinstance(c, ActuatorForceConstraint) and c.last is not None:
            return from_toppra(crane, c, grid, where, seg_path)
    return None


def plan_time_optimal(crane: Crane, path: LiftPath, constraints: list | None = None, gridpoints: int = 200,
                      envelope: BaseEnvelope = CALM) -> TimedLift:
    """Time-optimal motion along each segment of the path, at rest where segments meet.

    An infeasible lift is a result (feasible = False, the message naming the limit, the path position
    and by how much it is exceeded), not an exception."""
    constraints = constraints if constraints is not None else default_constraints(crane, envelope)
    ts, qs, vs, as_, active, seg_times, trajs, usages = [], [], [], [], [], [], [], []
    t_offset = 0.0
    for k, seg in enumerate(path.segments):
        grid = np.linspace(0.0, 1.0, gridpoints)
        instance = ta.algorithm.TOPPRA(constraints, seg.path, gridpoints=grid, solver_wrapper="seidel",
                                       parametrizer="ParametrizeConstAccel")
        where = f"segment {k + 1} '{seg.name}'"
        # A row that holding still breaks where the path gives it no (u, x) dependence (a = b = 0: a joint
        # that does not move on this segment, e.g. the slew under the sea's reserve) is 0 u + 0 x + c <= 0
        # with c > 0; seidel's 2-D LP projects onto such a row and divides by a^2 + b^2 = 0. Every row
        # holding still breaks makes the segment infeasible anyway, so it is reported before toppra runs.
        report = _static_infeasibility(crane, constraints, grid, where, seg.path)
        traj = None
        if report is None:
            try:
                traj = instance.compute_trajectory(0.0, 0.0)
            except (ZeroDivisionError, ValueError, FloatingPointError) as err:   # the solver's own failures
                report = _static_infeasibility(crane, constraints, grid, where, seg.path)
                if report is None:
                    report = Infeasibility("toppra", f"{where}: toppra's solver failed ({type(err).__name__}: {err})")
        data = instance.problem_data
        if traj is None:
            if report is None:
                report = Infeasibility("toppra", f"{where}: {_diagnose(constraints, grid)}")
            return TimedLift(crane, path, np.array([]), np.zeros((0, crane.nq)), np.zeros((0, crane.nq)),
                             np.zeros((0, crane.nq)), [], seg_times, feasible=False,
                             message=report.text(), infeasibility=report)
        sd, sdd = np.asarray(data.sd_vec), np.asarray(data.sdd_vec)
        sdd = np.append(sdd, sdd[-1]) if len(sdd) == len(grid) - 1 else sdd
        t_grid = np.asarray(traj._ts) if hasattr(traj, "_ts") else None
        seg_usage = []
        seg_active = _active_limits(constraints, grid, sd, sdd, seg_usage)
        local = t_grid
        first = 0 if k == 0 else 1   # the junction sample is shared with the previous segment
        ts.append(local[first:] + t_offset)
        qs.append(traj(local)[first:])
        vs.append(traj(local, 1)[first:])
        as_.append(traj(local, 2)[first:])
        active += seg_active[first:]
        usages += seg_usage[first:]
        seg_times.append((t_offset, t_offset + traj.duration, seg.name))
        trajs.append(traj)
        t_offset += traj.duration
    return TimedLift(crane, path, np.concatenate(ts), np.concatenate(qs), np.concatenate(vs), np.concatenate(as_),
                     active, seg_times, trajectories=trajs, active_usage=usages)
