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
from liftplan.models.cylinder import Buckling, CylinderSizes, RodMaterial, annulus_area, check_cylinder_data, piston_area
from liftplan.models.hydraulics import (cylinder_loads, joint_torque_bounds, lengths_and_transmissions, loads_from_torques,
                                        matching_rods, standard_sizes, transmission_matrix)
from liftplan.models.limits import (allowed_push_force, chamber_pressure, critical_force, oil_flow, pull_capacity,
                                    push_capacity, slenderness)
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
    assert rel(float(oil_flow(0.203718, piston_area(D), annulus_area(D, d))), Q, 1e-5)
    assert rel(float(oil_flow(-0.296793, piston_area(D), annulus_area(D, d))), Q, 1e-5)
    # chamber pressure: a push of 153.398 kN needs half of 250 bar on the piston side; a pull of 105.29 kN half
    # of it on the rod side
    assert rel(float(chamber_pressure(153398, D, d)), 125e5, 1e-5)
    assert rel(float(chamber_pressure(-105292.5, D, d)), 125e5, 1e-5)


def test_euler_buckling_by_hand():
    # d = 70 mm, pinned-pinned (end factor 1), 2.5 m: lambda = 4 * 2.5 / 0.07 = 142.86 > 89 (Euler)
    # I = pi 0.07^4 / 64 = 1.178588e-6 m^4, F_E = pi^2 * 2.1e11 * I / 2.5^2 = 390.84 kN, allowed / 3.5 = 111.67 kN
    assert rel(float(slenderness(0.07, 2.5)), 142.857, 1e-5)
    assert rel(float(critical_force(0.07, 2.5, RodMaterial())), 390840, 1e-4)
    assert rel(float(allowed_push_force(0.07, 2.5, Buckling())), 111669, 1e-4)
    # fixed-free (end factor 2): four times smaller
    assert rel(float(critical_force(0.07, 2 * 2.5, RodMaterial())), 390840 / 4, 1e-4)


def test_tetmajer_buckling_by_hand():
    # d = 70 mm, 1.2 m: lambda = 4 * 1.2 / 0.07 = 68.571 < 89 (Tetmajer, E335: 335 - 0.62 lambda MPa)
    # sigma_K = 335 - 42.514 = 292.486 MPa; A = pi 0.07^2 / 4 = 3.848451e-3 m^2; F_K = 1.125627 MN
    assert rel(float(slenderness(0.07, 1.2)), 68.5714, 1e-5)
    assert rel(float(critical_force(0.07, 1.2, RodMaterial())), 1.125627e6, 1e-5)
    assert rel(float(allowed_push_force(0.07, 1.2, Buckling(safety_factor=3.5))), 1.125627e6 / 3.5, 1e-5)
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


def planar_pivot_transmission(O, A, B, axis) -> float:
    """Closed form of a cylinder A (base) -> B (rod eye) whose rod end turns about the axis through O:
    dl/dq = ((B - O) x (B - A)) . z / l, z the unit axis (the moment arm of the rod line about O)."""
    O, A, B, z = (np.asarray(x, float) for x in (O, A, B, axis))
    z = z / np.linalg.norm(z)
    return float(np.cross(B - O, B - A) @ z / np.linalg.norm(B - A))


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

def height_of_C_and_length(crane, q, name):
    """Height of the load point C and the length of cylinder `name` (eye to eye), Pinocchio's forward
    kinematics."""
    model = crane.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    length = np.linalg.norm(data.oMf[model.getFrameId(f"{name}_rod")].translation
                            - data.oMf[model.getFrameId(f"{name}_base")].translation)
    return float(data.oMf[model.getFrameId("C")].translation[2]), float(length)


def test_static_hold_equals_lagrange_gravity(crane):
    """At 20 configurations (slew 0, telescopes locked), rod force x transmission of the paper's model equals
    its gravity torque (Lagrange eqs. 14-16), and the rod forces equal the paper's P, P_C. And by virtual
    work, the payload's share of each rod force (the rated 1000 kg at C, against the crane without it) is
    m g dz_C / dl: the payload's rise per metre of the cylinder's extension, both central differences of
    Pinocchio's forward kinematics."""
    rng = np.random.default_rng(3)
    names = crane.joint_names
    ia, ip = names.index("alpha"), names.index("phi")
    ic, ib = [next(k for k, c in enumerate(crane.cylinders) if c.joint == j) for j in ("alpha", "phi")]
    empty = crane.with_load(0.0)
    payload = crane.load_mass
    assert payload == 1000.0                   # [load] rated_kg of urdf/default_crane.toml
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
        share = F - cylinder_loads(empty, q, 0 * q, 0 * q).force[0, [ic, ib]]
        for k, j in ((ic, ia), (ib, ip)):
            step = np.zeros(crane.nq)
            step[j] = 1e-6
            (z1, l1), (z0, l0) = (height_of_C_and_length(crane, q + d, crane.cylinders[k].name) for d in (step, -step))
            assert share[[ic, ib].index(k)] == pytest.approx(payload * 9.80665 * (z1 - z0) / (l1 - l0), rel=1e-6)


# --- catalogue / hand-worked cases ---------------------------------------------------------------------
# Bosch Rexroth RE 17328 (mill-type cylinder CDH1), table of areas, forces and flows, bore/rod 125/70:
#   piston area A1 = 122.72 cm^2, annulus A3 = 84.23 cm^2; at 250 bar push 306.8 kN, pull 210.6 kN;
#   flow at 0.1 m/s: 73.6 l/min extending, 50.5 l/min retracting.
# The default crane (urdf/default_crane.toml): telescope_middle 80/56 at 230 bar, efficiency 0.95, base eye at
#   x = 300 mm on the outer section, rod eye at x = -200 mm on the middle section whose origin lies at
#   3400 + 250 mm + tele_middle: length 3150 mm + tele_middle, collinear (dl/dq = 1).
#   A1 = pi 0.08^2 / 4 = 5.02655e-3 m^2, A2 = pi (0.08^2 - 0.056^2) / 4 = 2.56354e-3 m^2;
#   push 0.95 * 230e5 * A1 = 109.830 kN, pull 0.95 * 230e5 * A2 = 56.013 kN.
#   At tele_middle = 0.5 m: l = 3.65 m, lambda = 4 * 3.65 / 0.056 = 260.7 (Euler), I = pi 0.056^4 / 64 =
#   4.82750e-7 m^4, F_E = pi^2 * 2.1e11 * I / 3.65^2 = 75.103 kN, allowed F_E / 3.5 = 21.458 kN.
# The slew drive: 2 racks of bore 100 mm on a 73 mm pinion: D = 2 * pi 0.1^2 / 4 * 0.073 = 1.146681e-3 m^3/rad,
#   torque 0.95 * 230e5 * D = 25.055 kN m; at 0.2 rad/s it takes 13.760 l/min.

A1_125, A3_125 = 122.72e-4, 84.23e-4


def telescope_state(crane, tele_middle=0.5, slew_rate=0.0, tele_rate=0.0):
    q, v = crane.neutral(), np.zeros(crane.nq)
    names = crane.joint_names
    q[names.index("tele_middle")] = tele_middle
    v[names.index("tele_middle")], v[names.index("slew")] = tele_rate, slew_rate
    return q, v


def test_catalogue_cylinder_in_the_loads(crane):
    """A 125/70 cylinder at 250 bar (efficiency 1) in place of the column cylinder: utilisation, pressure and
    flow as the catalogue gives them, through the crane's own transmission."""
    k = [c.name for c in crane.cylinders].index("column_cylinder")
    j = crane.cylinders[k].joint_index
    own = CylinderSizes.from_crane(crane)
    sizes = CylinderSizes(own.names, own.bore.copy(), own.rod.copy(), own.retracted, own.stroke, 250e5, 1.0,
                          own.valve_flow)
    sizes.bore[k], sizes.rod[k] = 0.125, 0.070
    q = crane.neutral()
    q[j] = 0.3
    J = lengths_and_transmissions(crane, q)[1][k]
    tau, v = np.zeros(crane.nq), np.zeros(crane.nq)
    tau[j], v[j] = 153.4e3 * J, 0.1 / J            # half the catalogue push, rod at 0.1 m/s out
    loads = loads_from_torques(crane, q, v, tau, sizes=sizes)
    assert loads.force[0, k] == pytest.approx(153.4e3, rel=1e-12)
    assert loads.utilisation[0, k] == pytest.approx(153.4 / 306.8, rel=2e-4)
    assert loads.pressure[0, k] == pytest.approx(125e5, rel=2e-4)
    assert loads.flow[0, k] * 6e4 == pytest.approx(73.6, rel=1e-3)
    tau[j], v[j] = -105.3e3 * J, -0.1 / J          # half the catalogue pull, retracting at 0.1 m/s
    loads = loads_from_torques(crane, q, v, tau, sizes=sizes)
    assert loads.utilisation[0, k] == pytest.approx(105.3 / 210.6, rel=2e-4)
    assert loads.flow[0, k] * 6e4 == pytest.approx(50.5, rel=1e-3)
    assert float(piston_area(0.125)) == pytest.approx(A1_125, rel=1e-4)
    assert float(annulus_area(0.125, 0.07)) == pytest.approx(A3_125, rel=1e-4)


def test_telescope_buckling_pump_and_slew_by_hand(crane):
    q, v = telescope_state(crane, 0.5, slew_rate=0.2, tele_rate=0.1)
    k = [c.name for c in crane.cylinders].index("telescope_middle")
    j = crane.joint_names.index("tele_middle")
    tau = np.zeros(crane.nq)
    tau[j] = 10e3                                           # 10 kN push on the telescope
    tau[0] = 12.5e3                                         # half the slew drive's 25.055 kN m
    loads = loads_from_torques(crane, q, v, tau)
    assert loads.length[0, k] == pytest.approx(3.65, abs=1e-12)
    assert loads.buckling_utilisation[0, k] == pytest.approx(10e3 / 21.458e3, rel=1e-4)
    assert loads.utilisation[0, k] == pytest.approx(10e3 / 109.830e3, rel=1e-5)
    assert loads.joint_torque_utilisation[0, 0] == pytest.approx(12.5 / 25.055, rel=1e-4)
    # the pump: the telescope's A1 * 0.1 m/s = 30.159 l/min and the slew's 13.760 l/min
    assert loads.pump_flow[0] * 6e4 == pytest.approx(30.159 + 13.760, rel=1e-4)


def test_torque_bounds_by_hand(crane):
    q, _ = telescope_state(crane, 0.5)
    lower, upper = joint_torque_bounds(crane, q)
    j = crane.joint_names.index("tele_middle")
    assert upper[j] == pytest.approx(21.458e3, rel=1e-4)     # buckling governs: 21.5 kN < 109.8 kN push
    assert lower[j] == pytest.approx(-56.013e3, rel=1e-5)    # pull capacity
    assert upper[0] == pytest.approx(25.055e3, rel=1e-4) and lower[0] == pytest.approx(-25.055e3, rel=1e-4)
    # short: tele_middle = 0 (3.15 m): Euler F_E = pi^2 * 2.1e11 * 4.82750e-7 / 3.15^2 = 100.838 kN, / 3.5 = 28.811 kN
    q0, _ = telescope_state(crane, 0.0)
    assert joint_torque_bounds(crane, q0)[1][j] == pytest.approx(28.811e3, rel=1e-4)


def test_pump_row_by_hand(crane):
    """The pump row of `Limits.flow_rows`, tele_middle moving 1 m/s out and the slew 1 rad/s: A1(80) + D =
    5.02655e-3 + 1.146681e-3 m^3/s (D = 2 racks x pi 0.1^2 / 4 x 0.073 m); retracting, the annulus."""
    q, _ = telescope_state(crane, 0.5)
    lim = crane.default_data().limits
    d = np.zeros(crane.nq)
    d[crane.joint_names.index("tele_middle")], d[0] = 1.0, 1.0

    def pump(v):
        (name, flow, capacity), = [row for row in lim.flow_rows(lim.flows(q, v)) if row[0] == "pump.flow"]
        return float(flow), capacity

    flow, capacity = pump(d)
    assert flow == pytest.approx(5.02655e-3 + 1.146681e-3, rel=1e-5)
    assert capacity == pytest.approx(crane.system.pump_flow, rel=1e-15)
    d[crane.joint_names.index("tele_middle")] = -1.0           # retracting: the annulus 2.56354e-3
    assert pump(d)[0] == pytest.approx(2.56354e-3 + 1.146681e-3, rel=1e-5)


def test_one_buckling_rule_in_the_euler_tetmajer_band():
    """lambda = 87.5 (d = 70 mm, l = 1.53125 m), between where Euler and Tetmajer cross (86) and the limit
    slenderness 89: Euler pi^2 2.1e11 / 87.5^2 * A = 1.04181 MN, Tetmajer (335 - 0.62 * 87.5) MPa * A =
    1.08045 MN (A = 3.848451e-3 m^2); the rule takes the lower, Euler."""
    assert float(critical_force(0.07, 1.53125, RodMaterial())) == pytest.approx(1.04181e6, rel=1e-5)
    # and continuous across the limit slenderness: no jump at lambda = 89
    l89 = 89 * 0.07 / 4
    below, above = (float(critical_force(0.07, l89 * (1 + e), RodMaterial())) for e in (-1e-9, 1e-9))
    assert below == pytest.approx(above, rel=1e-6)


def test_load_factor_scales_forces(crane):
    Q = random_states(crane, 20, seed=4)
    tau = np.random.default_rng(4).normal(scale=1e4, size=Q.shape)
    one = loads_from_torques(crane, Q, 0 * Q, tau)
    lf = loads_from_torques(crane, Q, 0 * Q, tau, load_factor=1.3)
    assert np.allclose(lf.force, 1.3 * one.force) and np.allclose(lf.utilisation, 1.3 * one.utilisation)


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
