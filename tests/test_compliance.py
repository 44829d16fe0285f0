"""The oil column (issue 22): chamber volumes and stiffness against a hand-worked cylinder, the column's response
to a step and to a ramp against the undamped closed forms, against scipy's integrator where k and m vary, its
natural frequency against an independent Pinocchio crba, the force-rate row, and the crane file's keys."""
from __future__ import annotations

import json
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from liftplan.models.compliance import column_response, joint_inertias
from liftplan.models.crane import crane_from_text, default_crane_path
from liftplan.models.dynamics import mass_matrix
from liftplan.models.cylinder import DEFAULT_BULK_MODULUS, DEFAULT_HOSE_VOLUME
from liftplan.models.errors import LiftplanError
from liftplan.models.limits import (SYMBOLIC, chamber_volumes, force_rate_limit, moved_mass, natural_frequency, oil_stiffness,
                                    push_capacity)
from liftplan.planner.check import check_trajectory
from liftplan.planner.path import pose_to_pose

DEFAULT_TOML = default_crane_path().read_text()


def test_hand_worked_stiffness():
    """A 100/60 mm cylinder, 1 m stroke, 0.5 l hose per chamber, beta 1 GPa, at mid stroke:
    A1 = pi 0.1^2 / 4 = 7.854e-3 m^2, A2 = pi (0.1^2 - 0.06^2) / 4 = 5.027e-3 m^2;
    V1 = 7.854e-3 * 0.5 + 0.5e-3 = 4.427e-3 m^3, V2 = 5.027e-3 * 0.5 + 0.5e-3 = 3.013e-3 m^3;
    k = 1e9 (7.854e-3^2 / 4.427e-3 + 5.027e-3^2 / 3.013e-3) = 1e9 (1.3934e-2 + 8.386e-3) = 2.232e7 N/m
    (issue 22: about 2.2e7 N/m)."""
    a1, a2 = 7.854e-3, 5.027e-3
    retracted, stroke = 1.2, 1.0
    v1, v2 = chamber_volumes(retracted + 0.5, retracted, stroke, math.pi * 0.1 ** 2 / 4,
                             math.pi * (0.1 ** 2 - 0.06 ** 2) / 4, 0.5e-3, 0.5e-3)
    assert v1 == pytest.approx(4.427e-3, rel=1e-3)
    assert v2 == pytest.approx(3.013e-3, rel=1e-3)
    k = oil_stiffness(1e9, math.pi * 0.1 ** 2 / 4, math.pi * (0.1 ** 2 - 0.06 ** 2) / 4, v1, v2)
    assert k == pytest.approx(1e9 * (a1 ** 2 / 4.427e-3 + a2 ** 2 / 3.013e-3), rel=1e-3)
    assert k == pytest.approx(2.232e7, rel=1e-3)
    # retracted: the piston chamber is its hose alone, the rod chamber its whole stroke plus its hose
    v1, v2 = chamber_volumes(retracted, retracted, stroke, a1, a2, 0.5e-3, 0.5e-3)
    assert (v1, v2) == pytest.approx((0.5e-3, a2 * 1.0 + 0.5e-3), rel=1e-12)
    # with a 100 kg mass: f = sqrt(2.232e7 / 100) / (2 pi) = 75.2 Hz
    assert natural_frequency(2.232e7, 100.0) == pytest.approx(75.19, rel=1e-3)


def test_step_of_demanded_force_peaks_at_twice_the_step():
    """Undamped: a step dF from rest overshoots to F0 + 2 dF, half a period after the step (and every period
    after it; closed form
    F(t) = F0 + dF (1 - cos w t)); the samples follow it between the extremes."""
    k, m = 2.0e7, 800.0
    f = math.sqrt(k / m) / (2 * math.pi)
    t = np.linspace(0.0, 1.0, 97)                       # samples not on the peaks
    F0, dF = 3.0e4, 2.2e5
    n = t.size
    response = column_response(t, np.full((n, 1), F0 + dF), np.full((n, 1), k), np.full((n, 1), m),
                               initial_force=[F0])
    assert response.force_max[0] == pytest.approx(F0 + 2 * dF, rel=1e-12)
    periods = response.t_max[0] * f - 0.5                 # half a period after the step, or whole periods later
    assert periods == pytest.approx(round(periods), abs=1e-6)
    assert response.force_min[0] == pytest.approx(F0, abs=1e-6 * dF)
    closed = F0 + dF * (1 - np.cos(2 * math.pi * f * t))
    assert np.allclose(response.force[:, 0], closed, rtol=0, atol=1e-7 * dF)
    assert response.residual[0] == pytest.approx(dF, rel=1e-12)


def test_pulse_of_one_period_peaks_between_samples_and_leaves_nothing():
    """A step dF up and, one period later, back down: the column is back at rest at the step down (closed form
    F0 + dF (1 - cos w t) returns to F0 with F' = 0 there), so it peaks at F0 + 2 dF half a period in, between
    the samples, and nothing rings after."""
    k, m = 2.0e7, 800.0
    f = math.sqrt(k / m) / (2 * math.pi)
    T = 1 / f
    t = np.r_[np.linspace(0.0, T, 14), np.linspace(T, 3 * T, 25)]          # T twice: the step down
    F0, dF = 3.0e4, 2.2e5
    rigid = np.r_[np.full(14, F0 + dF), np.full(25, F0)][:, None]
    n = t.size
    response = column_response(t, rigid, np.full((n, 1), k), np.full((n, 1), m), initial_force=[F0])
    assert np.max(response.force) < F0 + 1.99 * dF                          # no sample on the peak
    assert response.force_max[0] == pytest.approx(F0 + 2 * dF, rel=1e-12)
    assert response.t_max[0] == pytest.approx(T / 2, rel=1e-9)
    assert response.residual[0] == pytest.approx(0.0, abs=1e-9 * dF)
    assert np.allclose(response.force[14:, 0], F0, rtol=0, atol=1e-9 * dF)


@pytest.mark.parametrize("periods", [0.3, 0.75, 1.0, 1.5, 2.37])
def test_ramp_leaves_the_sinc_residual(periods):
    """A linear ramp of the demanded force over Tr leaves an oscillation of amplitude
    |sin(pi f Tr) / (pi f Tr)| times the change (undamped closed form; 0 when Tr is a whole number of periods)."""
    k, m = 3.0e7, 1200.0
    f = math.sqrt(k / m) / (2 * math.pi)
    Tr = periods / f
    dF = 1.0e5
    t = np.r_[np.linspace(0.0, Tr, 41), np.linspace(Tr, Tr + 3.0 / f, 2001)[1:]]
    rigid = (np.minimum(t / Tr, 1.0) * dF)[:, None]
    n = t.size
    response = column_response(t, rigid, np.full((n, 1), k), np.full((n, 1), m))
    x = math.pi * f * Tr
    expected = abs(math.sin(x) / x) * dF
    after = response.force[t > Tr + 1e-12, 0]
    assert (after.max() - after.min()) / 2 == pytest.approx(expected, abs=2e-4 * dF)   # from the samples
    assert response.residual[0] == pytest.approx(expected, abs=1e-9 * dF)
    assert response.force_max[0] - dF == pytest.approx(expected, abs=1e-9 * dF)       # the exact extreme


def test_varying_column_against_scipy():
    """k and m changing along the motion (stroke and pose): the interval-wise exact solution converges to
    scipy's solution of F' = k(t) u, m(t) u' = F_r(t) - F."""
    def k(t):
        return 2.0e7 * (1 + 0.5 * np.sin(1.3 * t))

    def m(t):
        return 900.0 * (1 + 0.3 * t)

    def rigid(t):
        return 1.0e5 * (1 - np.cos(2.0 * t)) + 4.0e4 * (t > 0.8)

    def rhs(t, y):
        return [k(t) * y[1], (rigid(t) - y[0]) / m(t)]

    T = 2.0
    ref = solve_ivp(rhs, (0.0, 0.8), [0.0, 0.0], rtol=1e-11, atol=1e-9, dense_output=True)
    ref2 = solve_ivp(rhs, (0.8, T), ref.y[:, -1], rtol=1e-11, atol=1e-9, dense_output=True)
    t = np.r_[np.linspace(0.0, 0.8, 4001), np.linspace(0.8, T, 6001)]     # 0.8 twice: the step
    index = np.arange(t.size)
    demanded = 1.0e5 * (1 - np.cos(2.0 * t)) + 4.0e4 * (index >= 4001)    # the second sample at 0.8 s: after
    response = column_response(t, demanded[:, None], k(t)[:, None], m(t)[:, None])
    expected = np.r_[ref.sol(t[:4001])[0], ref2.sol(t[4001:])[0]]
    assert np.max(np.abs(response.force[:, 0] - expected)) < 2e-4 * 1.4e5


def test_natural_frequency_against_an_independent_crba(crane):
    """The check's natural frequency of each cylinder at some states of a lift against sqrt(k/m) / (2 pi) with
    m = M_jj / J_l^2 from Pinocchio's crba and frame Jacobians (`Cylinder.transmission`) called here, and k
    from the chamber volumes at the length Pinocchio's frames give."""
    q0 = np.array([0.1, 0.3, 0.9, 0.6, 0.4])
    q1 = np.array([0.5, 0.6, 1.3, 0.2, 1.1])
    t, q, v, a = pose_to_pose(q0, q1, 5.0, 21)
    report = check_trajectory(crane, t, q, v, a, load_kg=700.0, compliance=True)
    loaded = crane.with_load(700.0)
    data = pin.Data(loaded.model)
    own = crane.make_data()
    for i in (0, 7, 20):
        M = pin.crba(loaded.model, data, q[i])
        for c, cyl in enumerate(crane.cylinders):
            j = cyl.joint_index
            J = cyl.transmission(crane, own, q[i])[j]
            length = cyl.length(crane, own, q[i])
            a1, a2 = math.pi * cyl.bore ** 2 / 4, math.pi * (cyl.bore ** 2 - cyl.rod ** 2) / 4
            v1 = a1 * (length - cyl.retracted_length) + cyl.hose_volume_piston
            v2 = a2 * (cyl.retracted_length + cyl.stroke - length) + cyl.hose_volume_rod
            k = cyl.bulk_modulus * (a1 ** 2 / v1 + a2 ** 2 / v2)
            mass = M[j, j] / J ** 2
            assert report.oil_column.stiffness[i, c] == pytest.approx(k, rel=1e-9)
            assert report.oil_column.mass[i, c] == pytest.approx(mass, rel=1e-9)
            assert report.oil_column.frequency[i, c] == pytest.approx(math.sqrt(k / mass) / (2 * math.pi), rel=1e-9)


def test_joint_inertias_are_the_mass_matrix_diagonal(crane):
    rng = np.random.default_rng(4)
    Q = rng.uniform(crane.lower, crane.upper, (5, crane.nq))
    assert np.array_equal(joint_inertias(crane, Q), np.array([np.diagonal(mass_matrix(crane, q)) for q in Q]))


def test_moved_mass_of_a_telescope_is_what_it_pushes(crane):
    """A telescope cylinder drives its prismatic joint along its own axis (J_l = +-1): the mass it moves is the
    mass outboard of that joint (the sections, the rotator, gripper and load), by Pinocchio's subtree masses."""
    loaded = crane.with_load(500.0)
    data = pin.Data(loaded.model)
    q = crane.neutral()
    pin.computeSubtreeMasses(loaded.model, data)
    k = [c.name for c in crane.cylinders].index("telescope_inner")
    joint = loaded.model.getJointId("tele_inner")
    t, Q, V, A = pose_to_pose(q, q + 0.01, 1.0, 3)
    report = check_trajectory(crane, t, Q, V, A, load_kg=500.0, compliance=True)
    J = report.loads.transmission[0, k]
    assert abs(abs(J) - 1) < 1e-6
    assert report.oil_column.mass[0, k] == pytest.approx(data.mass[joint] / J ** 2, rel=1e-9)
    assert moved_mass(4.0, 2.0) == 1.0


def test_force_rate_row():
    """The lower of the capacity within one period (F_cap f) and a pressure-rate limit's eta A1 p' (push) or
    eta A2 p' (pull): a 100/60 cylinder at 200 bar, efficiency 0.9, f = 4 Hz, p' = 100 bar/s."""
    bore, eta = 0.1, 0.9
    a1, a2 = math.pi * 0.1 ** 2 / 4, math.pi * (0.1 ** 2 - 0.06 ** 2) / 4
    push, pull = eta * 200e5 * a1, eta * 200e5 * a2          # 141.4 kN, 90.5 kN
    column = force_rate_limit(np.array([5e4, -5e4]), push, pull, 4.0, np.inf, np.inf)
    assert column == pytest.approx([4 * push, 4 * pull], rel=1e-12)
    rate_push, rate_pull = eta * 100e5 * a1, eta * 100e5 * a2          # 70.7 kN/s, 45.2 kN/s
    assert push_capacity(bore, 100e5, eta) == pytest.approx(rate_push, rel=1e-12)
    both = force_rate_limit(np.array([5e4, -5e4]), push, pull, 4.0, rate_push, rate_pull)
    assert both == pytest.approx([rate_push, rate_pull], rel=1e-12)
    slow = force_rate_limit(np.array([5e4]), push, pull, 0.2, rate_push, rate_pull)     # 0.2 Hz: the column binds
    assert slow == pytest.approx([0.2 * push], rel=1e-12)


def _crane_with(text_edit) -> object:
    return crane_from_text(text_edit(DEFAULT_TOML), "toml", "crane.toml")


def test_crane_file_keys_and_defaults(crane):
    for cyl in crane.cylinders:
        assert (cyl.bulk_modulus, cyl.hose_volume_piston, cyl.hose_volume_rod, cyl.pressure_rate) == \
            (DEFAULT_BULK_MODULUS, DEFAULT_HOSE_VOLUME, DEFAULT_HOSE_VOLUME, None)
    assert crane.system.compliance is False
    head = "[cylinders.boom_cylinder]"
    own = _crane_with(lambda s: s.replace(head, f"{head}\nbulk_modulus_MPa = 800.0\nhose_volume_piston_l = 1.5\n"
                                                f"hose_volume_rod_l = 0.25\npressure_rate_bar_s = 500.0", 1)
                      .replace("[system]", "[system]\ncompliance = true", 1))
    boom = own.cylinder("boom_cylinder")
    assert (boom.bulk_modulus, boom.hose_volume_piston, boom.hose_volume_rod, boom.pressure_rate) == \
        pytest.approx((800e6, 1.5e-3, 0.25e-3, 500e5))
    assert own.system.compliance is True
    lim = own.default_data().limits
    k = own.cylinders.index(boom)
    assert lim.push_rate[k] == pytest.approx(0.95 * 500e5 * math.pi * 0.125 ** 2 / 4)
    # the check follows the file: compliance reported; the default crane's check has no such block
    t, q, v, a = pose_to_pose(own.neutral() + 0.2, own.neutral() + 0.5, 4.0, 21)
    report = check_trajectory(own, t, q, v, a)
    block = json.loads(json.dumps(report.to_dict()))["compliance"]
    assert [c["name"] for c in block["cylinders"]] == [c.name for c in own.cylinders]
    assert block["cylinders"][k]["force_rate"]["pressure_rate_limit_Pa_s"] == pytest.approx(500e5)
    assert "oil column" in report.format_table()
    plain = check_trajectory(crane, t, q, v, a)
    assert "compliance" not in plain.to_dict() and "oil column" not in plain.format_table()
    assert plain.to_dict()["options"]["compliance"] is False


@pytest.mark.parametrize("edit, key", [
    (lambda s: s.replace("[cylinders.boom_cylinder]", "[cylinders.boom_cylinder]\nbulk_modulus_MPa = -5.0", 1),
     "cylinders.boom_cylinder.bulk_modulus_MPa"),
    (lambda s: s.replace("[cylinders.boom_cylinder]", "[cylinders.boom_cylinder]\nhose_volume_rod_l = 0.0", 1),
     "cylinders.boom_cylinder.hose_volume_rod_l"),
    (lambda s: s.replace("[cylinders.boom_cylinder]", "[cylinders.boom_cylinder]\nbulk_modulus_GPa = 1.4", 1),
     "cylinders.boom_cylinder.bulk_modulus_GPa"),
    (lambda s: s.replace("[system]", '[system]\ncompliance = "yes"', 1), "system.compliance"),
])
def test_bad_oil_column_keys(edit, key):
    with pytest.raises(LiftplanError) as err:
        _crane_with(edit)
    assert err.value.key == key


def test_a_plan_with_acceleration_steps_is_understated(crane):
    """Piecewise-constant accelerations (a toppra-like plan: both sides of each jump at one time) step the rigid
    force; the compliant peak is above the rigid one, and the steps are counted, into the plan from rest too."""
    q0, q1 = np.array([0.0, 0.2, 0.8, 0.5, 0.5]), np.array([0.0, 0.45, 1.2, 0.5, 0.5])
    T = 3.0
    acc = 4 * (q1 - q0) / T ** 2          # bang-bang: +acc for T/2, -acc for T/2
    t1 = np.linspace(0, T / 2, 31)
    t = np.r_[t1, t1 + T / 2]
    a = np.r_[np.tile(acc, (31, 1)), np.tile(-acc, (31, 1))]
    v = np.r_[np.outer(t1, acc), np.outer(T / 2 - t1, acc)]
    q = np.r_[q0 + 0.5 * np.outer(t1 ** 2, acc), q1 - 0.5 * np.outer((T / 2 - t1) ** 2, acc)]
    report = check_trajectory(crane, t, q, v, a, compliance=True)
    summary = {c["name"]: c for c in report.compliance_summary()}
    boom = summary["boom_cylinder"]
    assert boom["force_rate"]["steps"] == 3        # from rest into +acc, +acc to -acc, -acc to rest
    assert boom["force_push_max_N"] > boom["rigid_force_push_max_N"]
    assert boom["force_rate"]["step_max_N"] > 0 and boom["peak_ratio"] > 1


def test_symbolic_oil_column_and_force_rate_row_match_the_numeric(crane):
    """The oil column and the force-rate row through CasADi (`xp` = SYMBOLIC, as an OCP would take them) give the
    numeric path's numbers: one expression each."""
    lim = crane.default_data().limits
    n = crane.nq
    q, inertia, force = ca.SX.sym("q", n), ca.SX.sym("M", n), ca.SX.sym("F", len(lim.joints))
    L, J = lim.kinematics(q, SYMBOLIC)
    k, m, f = lim.oil_column(L, J, inertia, SYMBOLIC)
    bound = lim.force_rate_bounds(force, ca.vertcat(*f), SYMBOLIC)
    fn = ca.Function("column", [q, inertia, force], [ca.vertcat(*k), ca.vertcat(*m), ca.vertcat(*f), ca.vertcat(*bound)])
    rng = np.random.default_rng(9)
    Q = rng.uniform(crane.lower, crane.upper, (4, n))
    Minv = joint_inertias(crane, Q)
    F = rng.normal(scale=5e4, size=(4, len(lim.joints)))
    Ln, Jn = lim.kinematics(Q)
    kn, mn, fn_ = lim.oil_column(Ln, Jn, Minv)
    bn = lim.force_rate_bounds(F, fn_)
    for i in range(4):
        out = [np.ravel(np.array(x)) for x in fn(Q[i], Minv[i], F[i])]
        for got, want in zip(out, (kn[i], mn[i], fn_[i], bn[i])):
            assert got == pytest.approx(want, rel=1e-12)
