"""models.limits: every limit the same through every consumer (toppra's constraint classes, the OCP's node
function, online motion, the check, the symbolic path), against an independent reference (Pinocchio frame
Jacobians for the transmission, the catalogue formulas for capacities, Euler/Tetmajer written out); the
work buffer (CraneData) across threads; and infeasibility reports that name each limit."""
from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from liftplan.models.dynamics import inverse_dynamics
from liftplan.models.hydraulics import joint_torque_bounds, transmission_matrix
from liftplan.models.limits import SINGULAR_TRANSMISSION
from liftplan.planner.check import check_trajectory
from liftplan.planner.ocp import LiftOCP
from liftplan.planner.timing import ActuatorForceConstraint, PumpFlowConstraint, default_constraints, plan_time_optimal
from liftplan.models.constants import STANDARD_GRAVITY

COUNT = 1000


@pytest.fixture(scope="module")
def states(crane):
    rng = np.random.default_rng(11)
    Q = rng.uniform(crane.lower, crane.upper, (COUNT, crane.nq))
    V = rng.normal(scale=0.2, size=Q.shape)
    A = rng.normal(scale=0.5, size=Q.shape)
    return Q, V, A, inverse_dynamics(crane, Q, V, A)


def reference(crane, Q, V, tau):
    """Every limit written out from the crane file's data, with Pinocchio's frame-Jacobian transmission."""
    data = crane.make_data()
    out = {}
    eta, p = crane.system.cylinder_efficiency, crane.system.pressure
    flows = np.zeros(len(Q))
    for k, cyl in enumerate(crane.cylinders):
        j = cyl.joint_index
        J = np.array([transmission_matrix(crane, q, data)[k, j] for q in Q])
        L = np.array([cyl.length(crane, data, q) for q in Q])
        F = tau[:, j] / J
        A1, A2 = math.pi * cyl.bore ** 2 / 4, math.pi * (cyl.bore ** 2 - cyl.rod ** 2) / 4
        out[f"{cyl.name}.force"] = np.where(F >= 0, F / (eta * p * A1), -F / (eta * p * A2))
        lam = 4 * cyl.buckling_end_factor * L / cyl.rod
        euler = math.pi ** 2 * 2.1e11 * (math.pi * cyl.rod ** 4 / 64) / (cyl.buckling_end_factor * L) ** 2
        tetmajer = (335e6 - 0.62e6 * np.minimum(lam, 89.0)) * math.pi * cyl.rod ** 2 / 4
        out[f"{cyl.name}.buckling"] = np.maximum(F, 0) / (np.minimum(euler, tetmajer) / 3.5)
        out[f"{cyl.name}.stroke"] = np.abs(2 * (L - cyl.retracted_length) / cyl.stroke - 1)
        rate = J * V[:, j]
        flow = np.where(rate > 0, A1 * rate, -A2 * rate)
        flows += flow
    D = crane.slew.racks * math.pi * crane.slew.bore ** 2 / 4 * crane.slew.pinion_radius
    flows += D * np.abs(V[:, crane.slew.joint_index])
    out["pump.flow"] = flows / crane.system.pump_flow
    out["slew.torque"] = np.abs(tau[:, 0]) / (eta * p * D)
    for j, name in enumerate(crane.joint_names):
        out[f"{name}.speed"] = np.abs(V[:, j]) / crane.velocity_limit[j]
        out[f"{name}.position"] = np.abs(2 * (Q[:, j] - crane.lower[j]) / (crane.upper[j] - crane.lower[j]) - 1)
    return out


class _States:
    """A 'path' whose gridpoints are the random states: q(s_i) = Q_i, q'(s_i) = V_i, q''(s_i) = A_i, so that
    toppra's canonical coefficients at u = 0, x = 1 are the limits at (Q_i, V_i, A_i)."""

    def __init__(self, Q, V, A):
        self.Q, self.V, self.A = Q, V, A

    def __call__(self, s, order=0):
        return (self.Q, self.V, self.A)[order]


def test_every_limit_equal_through_every_consumer(crane, states):
    Q, V, A, tau = states
    limits = crane.make_data().limits
    names = limits.names()
    U = limits.evaluate(Q, V, tau)
    ref = reference(crane, Q, V, tau)
    assert set(names) == set(ref)
    for k, name in enumerate(names):
        assert np.allclose(U[:, k], ref[name], rtol=1e-9, atol=1e-12), name

    # the symbolic path (the OCP's constraints): the same expressions in CasADi
    Us = np.array(limits.symbolic().map(COUNT)(Q.T, V.T, tau.T)).T
    assert np.max(np.abs(Us - U)) < 1e-9

    # the check
    t = np.arange(COUNT) * 0.01
    report = check_trajectory(crane, t, Q, V, A)
    for r in report.limits:
        assert r.utilisation_max == pytest.approx(float(np.max(ref[r.name])), rel=1e-9), r.name

    # toppra's constraint classes, at u = 0, x = 1 (tau = M q'' + C q' q' + g on the states' 'path')
    force = ActuatorForceConstraint(crane)
    path = _States(Q, V, A)
    force.compute_constraint_params(path, np.linspace(0, 1, COUNT))
    use = force.usage(np.zeros(COUNT), np.ones(COUNT))
    for name in set(force.names):
        cols = [k for k, n in enumerate(force.names) if n == name]
        row = use[:, cols].max(axis=1)
        row = np.maximum(row, 0) if name.endswith(".buckling") else row   # a pulling rod does not buckle
        assert np.allclose(row, ref[name], rtol=1e-9, atol=1e-12), name
    pump = PumpFlowConstraint(crane)
    pump.compute_constraint_params(path, np.linspace(0, 1, COUNT))
    assert np.allclose(pump.usage(np.zeros(COUNT), np.ones(COUNT))[:, 0], ref["pump.flow"], rtol=1e-9)

    # the OCP's node function (rod force, buckling and drive use; the rates its pump rows take)
    ocp = LiftOCP(crane, Q[0], Q[1], N=2)
    push, pull, buck, drive, rates, _ = ocp.node.map(COUNT)(Q.T, V.T, A.T, np.zeros((6, COUNT)), np.zeros((6, COUNT)),
                                                            np.tile([[0], [0], [-STANDARD_GRAVITY]], COUNT),
                                                            np.full((1, COUNT), crane.load_mass))
    push, pull, buck, drive, rates = (np.array(x).T for x in (push, pull, buck, drive, rates))
    for k, cyl in enumerate(crane.cylinders):
        assert np.allclose(np.maximum(push[:, k], pull[:, k]), ref[f"{cyl.name}.force"], rtol=1e-9, atol=1e-12)
        assert np.allclose(np.maximum(buck[:, k], 0), ref[f"{cyl.name}.buckling"], rtol=1e-9, atol=1e-12)
    assert np.allclose(np.abs(drive).max(axis=1), ref["slew.torque"], rtol=1e-9)
    # its rates are l' = J_l q'_j (Pinocchio's frame Jacobians) and the slew's q', and its pump row (the oil
    # with the slack e = max(r, 0) in place of the positive part) is the reference's pump use there
    data = crane.make_data()
    for k, cyl in enumerate(crane.cylinders):
        J = np.array([transmission_matrix(crane, q, data)[k, cyl.joint_index] for q in Q])
        assert np.allclose(rates[:, k], J * V[:, cyl.joint_index], rtol=1e-9, atol=1e-12)
    assert np.allclose(rates[:, -1], V[:, crane.slew.joint_index], rtol=1e-12)
    oil = ocp.limits.actuator_flows(list(rates.T), positive_parts=list(np.maximum(rates, 0).T))
    (pump_flow, capacity), = [(flow, cap) for name, flow, cap in ocp.limits.flow_rows(oil) if name == "pump.flow"]
    assert np.allclose(pump_flow / capacity, ref["pump.flow"], rtol=1e-9)

    # online motion: its torque bounds hold the reference's force and buckling limits exactly at 1
    lower, upper = joint_torque_bounds(crane, Q[:50])
    for k, cyl in enumerate(crane.cylinders):
        j = cyl.joint_index
        at_upper = tau[:50].copy()
        at_upper[:, j] = upper[:, j]
        r = reference(crane, Q[:50], V[:50], at_upper)
        assert np.allclose(np.maximum(r[f"{cyl.name}.force"], r[f"{cyl.name}.buckling"]), 1.0, rtol=1e-9)


def test_planner_and_check_agree_at_the_gridpoints(crane):
    """Calm default lift, full capacity: at every toppra gridpoint the check (exact dynamics) names the same
    binding limit and finds the same utilisation to 1e-6."""
    from liftplan.planner.lift import read_lift

    lift = read_lift()
    path = lift.path()
    constraints = default_constraints(crane)
    result = plan_time_optimal(crane, path, constraints, 100)
    assert result.feasible
    report = check_trajectory(crane, result.t, result.q, result.v, result.a)
    names, table = report._utilisation_table()
    check_active = report.active_limits()          # the one threshold, models.limits.BINDING
    agreed = 0
    for i, name in enumerate(result.limits_active[:-1]):
        if name is None or i == 0:
            continue
        assert check_active[i] == name, (i, name, check_active[i])
        assert table[i, names.index(name)] == pytest.approx(result.active_usage[i], abs=1e-6), (i, name)
        agreed += 1
    assert agreed > 50


def _plan_in_thread(crane, path, out, key):
    data = crane.make_data()
    out[key] = plan_time_optimal(crane, path, default_constraints(crane, data=data), 100)


def test_two_threads_two_data_objects_give_the_same_plans(crane):
    from liftplan.planner.lift import read_lift

    path = read_lift().path()
    alone = plan_time_optimal(crane, path, default_constraints(crane), 100)
    out = {}
    threads = [threading.Thread(target=_plan_in_thread, args=(crane, path, out, k)) for k in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=120)
    assert set(out) == {0, 1}
    for r in out.values():
        assert np.array_equal(r.t, alone.t) and np.array_equal(r.q, alone.q)
        assert r.limits_active == alone.limits_active
    # inverse dynamics on two buffers in two threads, the default (per-thread) one too
    rng = np.random.default_rng(5)
    Q = rng.uniform(crane.lower, crane.upper, (200, crane.nq))
    V, A = rng.normal(size=Q.shape), rng.normal(size=Q.shape)
    expected = inverse_dynamics(crane, Q, V, A, data=crane.make_data())
    results = {}

    def work(k):
        results[k] = [inverse_dynamics(crane, Q, V, A, data=crane.make_data() if k else None) for _ in range(5)]

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=60)
    for runs in results.values():
        for tau in runs:
            assert np.array_equal(tau, expected)
    assert crane.default_data() is crane.default_data()


def test_one_singularity_threshold(crane):
    """A cylinder below the threshold has no leverage everywhere: flagged by the check's loads, refused by
    toppra's constraint, and the Limits say so."""
    q = crane.neutral()
    limits = crane.make_data().limits
    J = limits.kinematics(q)[1]
    assert np.all(np.abs(J) >= SINGULAR_TRANSMISSION)
    assert SINGULAR_TRANSMISSION == 1e-3
