"""models.hydraulics against hand calculations, finite differences, a planar closed form, Pinocchio's frame
Jacobians and the paper's Lagrange model."""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import brentq

from liftplan.models.dynamics import gravity_torque
from liftplan.models.errors import LiftplanError
from liftplan.models.hydraulics import (Buckling, CylinderSizes, allowed_push, annulus_area, buckling_force, chamber_pressure,
                               check_cylinder_data, cylinder_flow, cylinder_loads, joint_torque_bounds,
                               lengths_and_transmissions, loads_from_torques, matching_rods, piston_area,
                               planar_pivot_transmission, pull_capacity, push_capacity, slenderness,
                               standard_sizes, transmission_matrix, pump_flow_per_path_speed)
from liftplan.models.lagrange import LagrangeModel

# --- hand calculations: bore 125, rod 70, 250 bar, 150 l/min -----------------------------------------
# A1 = pi 0.125^2 / 4 = pi * 0.015625 / 4 = 0.01227185 m^2
# A2 = pi (0.015625 - 0.0049) / 4 = pi * 0.010725 / 4 = 0.00842339 m^2
# push = 250e5 * A1 = 306.796 kN, pull = 250e5 * A2 = 210.585 kN
# 150 l/min = 0.0025 m^3/s: out 0.0025 / A1 = 0.203718 m/s, in 0.0025 / A2 = 0.296793 m/s


def rel(a, b, tol=1e-5):
    return abs(a - b) <= tol * abs(b)


def test_areas_forces_speeds_by_hand():
    D, d, p, Q = 0.125, 0.070, 250e5, 150e-3 / 60
    assert rel(float(piston_area(D)), 0.01227185)
    assert rel(float(annulus_area(D, d)), 0.00842339)
    assert rel(float(push_capacity(D, p)), 306796, 1e-5)
    assert rel(float(pull_capacity(D, d, p)), 210585, 1e-5)
    # with efficiency 0.95
    assert rel(float(push_capacity(D, p, 0.95)), 0.95 * 306796, 1e-5)
    # speeds at full pump flow: l' = Q / A
    assert rel(Q / float(piston_area(D)), 0.203718, 1e-5)
    assert rel(Q / float(annulus_area(D, d)), 0.296793, 1e-5)
    # flow back from the speed: extending uses A1, retracting A2
    assert rel(float(cylinder_flow(0.203718, D, d)), Q, 1e-5)
    assert rel(float(cylinder_flow(-0.296793, D, d)), Q, 1e-5)
    # chamber pressure: a push of 153.398 kN needs half of 250 bar on the piston side; a pull of 105.29 kN half
    # of it on the rod side
    assert rel(float(chamber_pressure(153398, D, d)), 125e5, 1e-5)
    assert rel(float(chamber_pressure(-105292.5, D, d)), 125e5, 1e-5)


def test_euler_buckling_by_hand():
    # d = 70 mm, pinned-pinned (end factor 1), 2.5 m: lambda = 4 * 2.5 / 0.07 = 142.86 > 89 (Euler)
    # I = pi 0.07^4 / 64 = 1.178588e-6 m^4, F_E = pi^2 * 2.1e11 * I / 2.5^2 = 390.84 kN, allowed / 3.5 = 111.67 kN
    assert rel(float(slenderness(0.07, 2.5)), 142.857, 1e-5)
    assert rel(float(buckling_force(0.07, 2.5)), 390840, 1e-4)
    assert rel(float(allowed_push(0.07, 2.5)), 111669, 1e-4)
    # fixed-free (end factor 2): four times smaller
    assert rel(float(buckling_force(0.07, 2.5, Buckling(end_factor=2.0))), 390840 / 4, 1e-4)


def test_tetmajer_buckling_by_hand():
    # d = 70 mm, 1.2 m: lambda = 4 * 1.2 / 0.07 = 68.571 < 89 (Tetmajer, E335: 335 - 0.62 lambda MPa)
    # sigma_K = 335 - 42.514 = 292.486 MPa; A = pi 0.07^2 / 4 = 3.848451e-3 m^2; F_K = 1.125627 MN
    assert rel(float(slenderness(0.07, 1.2)), 68.5714, 1e-5)
    assert rel(float(buckling_force(0.07, 1.2)), 1.125627e6, 1e-5)
    assert rel(float(allowed_push(0.07, 1.2, Buckling(safety_factor=3.5))), 1.125627e6 / 3.5, 1e-5)
    # Euler there would be far above Tetmajer: the short-rod formula is the one that governs
    euler = math.pi ** 2 * 2.1e11 * math.pi * 0.07 ** 4 / 64 / 1.2 ** 2
    assert euler > 1.125627e6


def test_bad_cylinder_data():
    with pytest.raises(LiftplanError, match="not smaller than the bore"):
        check_cylinder_data(0.063, 0.063, 230e5)
    with pytest.raises(LiftplanError, match="not smaller than the bore"):
        check_cylinder_data(0.063, 0.080)
    with pytest.raises(LiftplanError, match="pressure"):
        check_cylinder_data(0.125, 0.070, 0.0)


def test_pressure_zero_and_rod_override_rejected(crane):
    with pytest.raises(LiftplanError, match="pressure"):
        CylinderSizes.from_crane(crane, pressure=0.0)
    with pytest.raises(LiftplanError, match="boom_cylinder.*not smaller"):
        CylinderSizes.from_crane(crane, overrides={"boom_cylinder": (0.1, 0.11)})


def test_iso_3320_matching_rods():
    # ISO 7181 ratios 1.25, 1.4, 1.6, 2 for bore 125: ideal d = 125 sqrt(1 - 1/phi) = 55.9, 66.8, 76.5, 88.4
    assert matching_rods(125) == (56, 70, 80, 90)
    assert matching_rods(80) == (36, 45, 50, 56)
    sizes = standard_sizes()
    assert all(r < b for b, r in sizes)
    assert sizes == sorted(sizes)


# --- kinematics --------------------------------------------------------------------------------------

def random_states(crane, count, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(crane.lower, crane.upper, (count, crane.nq))


def test_transmission_equals_pinocchio_frame_jacobians_and_finite_differences(crane):
    Q = random_states(crane, 30)
    L, J = lengths_and_transmissions(crane, Q)
    data = crane.make_data()
    h = 1e-6
    for i, q in enumerate(Q):
        Jl = transmission_matrix(crane, q, data)
        for k, cyl in enumerate(crane.cylinders):
            assert abs(L[i, k] - cyl.length(crane, data, q)) < 1e-12
            # only the driven joint changes the length
            others = np.delete(Jl[k], cyl.joint_index)
            assert np.max(np.abs(others)) < 1e-12
            assert abs(Jl[k, cyl.joint_index] - J[i, k]) < 1e-12
            dq = np.zeros(crane.nq)
            dq[cyl.joint_index] = h
            fd = (cyl.length(crane, data, q + dq) - cyl.length(crane, data, q - dq)) / (2 * h)
            assert abs(fd - J[i, k]) < 1e-7


def test_transmission_equals_planar_pivot_closed_form(crane):
    """dl/dq = ((B - O) x (B - A)) . z / l with O on the joint axis z, A the base and B the rod eye."""
    model, d = crane.model, crane.model.createData()
    for q in random_states(crane, 20, seed=1):
        pin.framesForwardKinematics(model, d, q)
        _, J = lengths_and_transmissions(crane, q)
        for k, cyl in enumerate(crane.cylinders):
            if cyl.joint not in ("alpha", "phi"):
                continue
            j = model.getJointId(cyl.joint)
            O = d.oMi[j].translation
            z = d.oMi[j].rotation @ np.array([0.0, -1.0, 0.0])   # both tilt joints turn about -y (crane.py)
            A, B = d.oMf[cyl.base_frame].translation, d.oMf[cyl.rod_frame].translation
            assert abs(planar_pivot_transmission(O, A, B, z) - J[k]) < 1e-12


def test_telescopes_are_collinear(crane):
    _, J = lengths_and_transmissions(crane, random_states(crane, 10))
    for k, cyl in enumerate(crane.cylinders):
        if cyl.joint.startswith("tele"):
            assert np.allclose(J[:, k], 1.0)


# --- forces ------------------------------------------------------------------------------------------

def test_static_hold_equals_lagrange_gravity(crane):
    """At 20 configurations (slew 0, telescopes locked), rod force x transmission of the paper's model equals
    its gravity torque (Lagrange eqs. 14-16), and the rod forces equal the paper's P, P_C."""
    rng = np.random.default_rng(3)
    names = crane.joint_names
    ia, ip = names.index("alpha"), names.index("phi")
    ic, ib = [next(k for k, c in enumerate(crane.cylinders) if c.joint == j) for j in ("alpha", "phi")]
    checked = 0
    for _ in range(20):
        s1, s2 = rng.uniform(0, crane.upper[3]), rng.uniform(0, crane.upper[4])
        lm = LagrangeModel.from_crane(crane, telescopes=(s1, s2))
        q2 = np.array([rng.uniform(crane.lower[ia], crane.upper[ia]), rng.uniform(crane.lower[ip], crane.upper[ip])])
        q = np.zeros(crane.nq)
        q[ia], q[ip], q[3], q[4] = q2[0], q2[1], s1, s2
        loads = cylinder_loads(crane, q, 0 * q, 0 * q)
        F = loads.force[0, [ic, ib]]
        g = lm.gravity(q2)
        assert np.allclose(F * lm.transmissions(q2), g, rtol=1e-8, atol=1e-6)
        assert np.allclose(F, lm.rod_forces(q2, np.zeros(2), np.zeros(2)), rtol=1e-8)
        checked += 1
    assert checked == 20


def test_loads_capacity_flow_pump(crane):
    rng = np.random.default_rng(4)
    Q = random_states(crane, 50, seed=4)
    V = rng.normal(scale=0.2, size=Q.shape)
    A = rng.normal(scale=0.2, size=Q.shape)
    loads = cylinder_loads(crane, Q, V, A, buckling=Buckling())
    sizes = CylinderSizes.from_crane(crane)
    for k, cyl in enumerate(crane.cylinders):
        F = loads.force[:, k]
        cap = np.where(F >= 0, cyl.push_capacity, cyl.pull_capacity)   # the crane's own figures
        assert np.allclose(loads.utilisation[:, k], np.abs(F) / cap)
        assert np.allclose(loads.pressure[:, k] / crane.system.pressure, loads.utilisation[:, k])
        speed = loads.transmission[:, k] * V[:, cyl.joint_index]
        flow = np.where(speed > 0, cyl.piston_area * speed, -cyl.annulus_area * speed)
        assert np.allclose(loads.flow[:, k], flow)
        tl = L = loads.length[:, k]
        assert np.allclose(loads.stroke_position[:, k], (tl - cyl.retracted_length) / cyl.stroke)
        push = np.maximum(F, 0)
        assert np.allclose(loads.buckling_utilisation[:, k], push * 3.5 / buckling_force(cyl.rod, L))
    assert np.allclose(loads.pump_flow, loads.flow.sum(axis=1))
    assert np.all(loads.pump_power >= 0)
    # tau = J^T F: forces times transmissions give back the actuated torques
    idx = [c.joint_index for c in crane.cylinders]
    assert np.allclose(loads.force * loads.transmission, loads.tau[:, idx])
    # the slew drive against its torque limit
    islew = crane.joint_names.index("slew")
    assert np.allclose(loads.joint_torque_utilisation[:, islew], np.abs(loads.tau[:, islew]) / crane.system.slew_torque)
    # a load factor scales forces linearly
    lf = loads_from_torques(crane, Q, V, loads.tau, sizes=sizes, load_factor=1.3)
    assert np.allclose(lf.force, 1.3 * loads.force)


def test_torque_bounds_are_the_capacities(crane):
    Q = random_states(crane, 40, seed=5)
    lower, upper = joint_torque_bounds(crane, Q, buckling=Buckling())
    L, J = lengths_and_transmissions(crane, Q)
    for k, cyl in enumerate(crane.cylinders):
        j = cyl.joint_index
        push = np.minimum(cyl.push_capacity, buckling_force(cyl.rod, L[:, k]) / 3.5)
        # transmissions are positive on this crane: pushing raises the joint torque
        assert np.all(J[:, k] > 0)
        assert np.allclose(upper[:, j], push * J[:, k])
        assert np.allclose(lower[:, j], -cyl.pull_capacity * J[:, k])
    # a torque at the upper bound is utilisation 1 (force or buckling)
    tau = upper.copy()
    tau[:, 0] = 0
    loads = loads_from_torques(crane, Q, 0 * Q, tau, buckling=Buckling())
    assert np.allclose(np.maximum(loads.utilisation, loads.buckling_utilisation).max(axis=1), 1.0)


def test_pump_flow_per_path_speed(crane):
    Q = random_states(crane, 10, seed=6)
    D = np.random.default_rng(6).normal(size=Q.shape)
    c = pump_flow_per_path_speed(crane, Q, D)
    loads = loads_from_torques(crane, Q, 0.5 * D, np.zeros_like(Q))
    assert np.allclose(0.5 * c, loads.pump_flow)


def test_singular_transmission_flagged_never_divided(crane):
    """Beyond its range the column cylinder's line passes through axis O: no leverage."""
    f = lambda x: lengths_and_transmissions(crane, np.array([0, x, 0, 0, 0.0]))[1][0]  # noqa: E731
    xs = np.linspace(crane.upper[1], 3.0, 200)
    vals = np.array([f(x) for x in xs])
    k = int(np.nonzero(np.diff(np.sign(vals)))[0][0])
    alpha0 = brentq(f, xs[k], xs[k + 1], xtol=1e-14)
    q = np.array([0, alpha0, 0.3, 0, 0])
    with np.errstate(all="raise"):
        loads = loads_from_torques(crane, q, 0 * q, gravity_torque(crane, q))
    assert loads.singular[0, 0] and not loads.singular[0, 1:].any()
    assert np.isnan(loads.force[0, 0]) and np.isinf(loads.utilisation[0, 0])
