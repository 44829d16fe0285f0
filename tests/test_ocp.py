"""The lift OCP (CasADi + IPOPT): against toppra on its own path, the free path replayed through the exact
dynamics (calm and with the vessel moving), the energy objective and its Pareto front, a failed solve."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from liftplan.planner.lift import read_lift, sea_motion
from liftplan.planner.loads import check_trajectory
from liftplan.planner.ocp import LiftOCP, pareto
from liftplan.planner.path import synchronous_lift
from liftplan.planner.timing import plan_time_optimal


@pytest.fixture(scope="module")
def lift():
    return read_lift()


@pytest.fixture(scope="module")
def calm(lift):
    return dataclasses.replace(lift, sea=None)


@pytest.fixture(scope="module")
def calm_toppra(calm):
    return plan_time_optimal(calm.crane, calm.path(), gridpoints=200)


@pytest.fixture(scope="module")
def calm_ocp(calm, calm_toppra):
    ocp = LiftOCP(calm.crane, calm.pickup, calm.transport, N=100)
    r = calm_toppra
    ocp.warm_start(r.t, r.q, r.v, r.a)
    return ocp, ocp.solve("time")


def replay_worst(crane, result, load, base_record=None, factor=10):
    """Largest utilisation of every limit with the exact dynamics at `factor` x the OCP's resolution."""
    t = np.linspace(0, result.duration, factor * (len(result.t) - 1) + 1)
    q, v, a = result.sample(t)
    base = None if base_record is None else base_record(t)
    report = check_trajectory(crane, t, q, v, a, base=base, load_kg=load)
    return {x.name: x.utilisation_max for x in report.limits if not x.name.endswith(".stroke")}


def test_restricted_to_the_toppra_path_equals_toppra(calm):
    """Calm sea, the synchronous boom/column segment: the OCP on toppra's straight path finds toppra's
    minimum time within 1 %."""
    crane = calm.crane
    start = calm.pickup.copy()
    start[3:] = calm.transport[3:]            # sections already in
    path = synchronous_lift(crane, start, calm.transport)
    toppra = plan_time_optimal(crane, path, gridpoints=400)
    ocp = LiftOCP(crane, start, calm.transport, N=100, path=(start, calm.transport))
    ocp.warm_start(toppra.t, toppra.q, toppra.v, toppra.a)
    result = ocp.solve("time")
    assert result.success, result.status
    assert abs(result.duration / toppra.duration - 1) < 0.01, (result.duration, toppra.duration)


def test_free_path_is_faster_and_holds_every_limit(calm, calm_toppra, calm_ocp):
    _, result = calm_ocp
    assert result.success, (result.status, result.violations)
    assert result.duration <= calm_toppra.duration
    worst = replay_worst(calm.crane, result, calm.load)
    assert max(worst.values()) <= 1.001, worst
    assert np.allclose(result.q[0], calm.pickup) and np.allclose(result.q[-1], calm.transport)
    assert np.allclose(result.v[[0, -1]], 0)


def test_with_the_vessel_moving_one_sea_for_both_planners(lift, tmp_path):
    """The design sea: toppra plans against the envelope; the OCP knows the realised motion, is faster, and
    its plan holds under that motion. Both plans, and plan.html's vessel, carry the same record's window:
    bit-identical base motion wherever they are asked for the same time."""
    from liftplan.planner.lift import plan_lift_ocp, plan_lift_toppra
    from liftplan.planner.loads import read_plan
    from liftplan.planner.planfile import write_plan
    from liftplan.planner.plan_series import vessel_poses

    toppra = plan_lift_toppra(lift)
    assert toppra.ok
    ocp = plan_lift_ocp(lift, "time", N=100, warm=toppra)
    result = ocp.result
    assert result.success, (result.status, result.violations)
    assert toppra.result.duration - result.duration > 0, (toppra.result.duration, result.duration)
    plans = {}
    for name, planned in (("toppra", toppra), ("ocp", ocp)):
        path = write_plan(tmp_path / f"{name}.json", planned.doc)
        plans[name] = read_plan(path)
        t = plans[name].t
        window = sea_motion(lift, t)
        for key in ("position", "velocity", "acceleration"):
            assert np.array_equal(getattr(plans[name].base, key), getattr(window, key)), (name, key)
    both = toppra.result.duration + np.array([1.0, 2.25, 4.0, 7.3])     # times after both plans end
    a = sea_motion(lift, np.concatenate([plans["toppra"].t[:3], both]))
    b = sea_motion(lift, np.concatenate([plans["ocp"].t[:7], both]))
    assert np.array_equal(a.position[-4:], b.position[-4:]) and np.array_equal(a.rotation[-4:], b.rotation[-4:])
    # plan.html places the hull from the plan's own base motion: the same window again
    poses = vessel_poses(plans["ocp"], plans["ocp"].t)
    p = np.asarray(plans["ocp"].raw["sea_state"]["pedestal_m"])
    ocp_window = sea_motion(lift, plans["ocp"].t)
    np.testing.assert_allclose(poses[:, :3, 3] + np.einsum("mij,j->mi", poses[:, :3, :3], p), ocp_window.position,
                               atol=1e-12)
    worst = replay_worst(lift.crane, result, lift.load, base_record=lambda t: sea_motion(lift, t))
    assert max(worst.values()) <= 1.001, worst
    assert result.duration == pytest.approx(MAIN_DURATIONS[("sea", 100)], rel=1e-5)


# Minimum times of the default lift (`plan_lift_ocp`, the planners' capacity share) measured on main at
# 767aa15, before the solver settings and the structured NLP of issue 15 (tol 1e-8, no simple bounds, the
# base motion a B-spline inside the NLP, CasADi's derivatives of the whole): the faster OCP must find the
# same optimum. N = 200 took 237 (calm) and 36 (sea) iterations there.
MAIN_DURATIONS = {("calm", 25): 7.296707575535509, ("calm", 50): 7.147749773113747,
                  ("calm", 100): 7.085131007672328, ("calm", 200): 7.068580467334576,
                  ("sea", 25): 7.296707584557606, ("sea", 50): 7.147751633744421,
                  ("sea", 100): 7.084743429343135, ("sea", 200): 7.068529786667463}


@pytest.mark.parametrize("case, N", [("calm", 25), ("calm", 100), ("calm", 200), ("sea", 25), ("sea", 50),
                                     ("sea", 200)])
def test_same_minimum_time_as_before_and_replays_within_limits(lift, calm, case, N):
    """The optimal duration equals main's within 1e-5 relative (calm and at sea, several N), and the plan,
    replayed at 10 x its resolution with the exact dynamics (at sea in the realised base motion, not the
    OCP's linearisation of it in T), holds every limit within 0.1 %."""
    from liftplan.planner.lift import plan_lift_ocp

    which = calm if case == "calm" else lift
    result = plan_lift_ocp(which, "time", N=N).result
    assert result.success, (result.status, result.violations)
    assert result.duration == pytest.approx(MAIN_DURATIONS[(case, N)], rel=1e-5)
    record = None if case == "calm" else (lambda t: sea_motion(lift, t))
    worst = replay_worst(which.crane, result, which.load, base_record=record)
    assert max(worst.values()) <= 1.001, worst


def test_without_compilation_the_same_plan(calm, monkeypatch):
    """LIFTPLAN_NO_COMPILE=1: the OCP's blocks run uncompiled (nothing is compiled) and find the same
    minimum time as the compiled ones, to IPOPT's arithmetic."""
    from liftplan.planner.lift import plan_lift_ocp

    compiled = plan_lift_ocp(calm, "time", N=25).result
    monkeypatch.setenv("LIFTPLAN_NO_COMPILE", "1")
    ocp = LiftOCP(calm.crane, calm.pickup, calm.transport, N=25)
    assert not ocp.compile
    plain = plan_lift_ocp(calm, "time", N=25).result
    assert plain.success, plain.status
    assert plain.duration == pytest.approx(compiled.duration, rel=1e-9)
    assert plain.duration == pytest.approx(MAIN_DURATIONS[("calm", 25)], rel=1e-5)


# The minimum pump energy of the calm lift at N = 20 in 10 s from a cosine pose-to-pose warm start, measured
# with main at 821c66c (casadi.Opti, CasADi's derivatives of the whole, IPOPT's filter): the structured NLP
# must find the same optimum (with the KKT-error globalisation it found one 0.02 % higher)
MAIN_ENERGY_N20_10S_J = 100957.304320


def test_minimum_energy_as_before(calm):
    from liftplan.planner.timing import PLANNING_SHARE

    ocp = LiftOCP(calm.crane, calm.pickup, calm.transport, N=20, capacity_factor=PLANNING_SHARE)
    t = np.linspace(0, 8.0, 80)
    s = (1 - np.cos(np.pi * t / 8.0)) / 2
    q = calm.pickup + s[:, None] * (calm.transport - calm.pickup)
    v = np.gradient(q, t, axis=0)
    ocp.warm_start(t, q, v, np.gradient(v, t, axis=0))
    result = ocp.solve("energy", duration=10.0)
    assert result.success, result.status
    assert result.energy == pytest.approx(MAIN_ENERGY_N20_10S_J, rel=1e-5)


@pytest.mark.parametrize("N", [0, 1, 5001, 2.5])
def test_interval_count_is_bounded(calm, N):
    from liftplan.models.errors import LiftplanError

    with pytest.raises(LiftplanError, match="intervals"):
        LiftOCP(calm.crane, calm.pickup, calm.transport, N=N)


def test_restricted_path_ends_are_on_the_path(calm):
    """Path mode writes its end conditions on s: an end pose off the path is an error naming it."""
    from liftplan.models.errors import LiftplanError

    off = calm.transport + 0.01
    with pytest.raises(LiftplanError, match="transport"):
        LiftOCP(calm.crane, calm.pickup, off, N=10, path=(calm.pickup, calm.transport))


def test_energy_objective_and_pareto_front(calm, calm_ocp):
    ocp, fastest = calm_ocp
    slow = ocp.solve("energy", duration=1.5 * fastest.duration)
    assert slow.success and slow.energy < fastest.energy
    # the floor: lifting the payload, boom and column is work no motion avoids (the rise of their
    # centres of gravity, computed here from Pinocchio's centre of mass at both poses)
    import pinocchio as pin

    data = calm.crane.model.createData()
    rise = [pin.centerOfMass(calm.crane.model, data, q)[2] for q in (calm.pickup, calm.transport)]
    potential = calm.crane.total_mass() * 9.80665 * (rise[1] - rise[0])
    assert slow.energy >= potential
    front = pareto(ocp, fastest, factors=(1.1, 1.4, 2.0))
    assert all(r.success for r in front)
    energies = [r.energy for r in front]
    # monotone: never more energy for more time (to the solver's tolerance, 1e-4 of the energy)
    assert all(e2 <= e1 + 1e-4 * e1 for e1, e2 in zip(energies, energies[1:])), energies
    assert energies[0] > 1.01 * energies[-1]


def test_failed_solve_reports_status_and_violations(calm):
    heavy = calm.crane.with_load(4000.0)
    ocp = LiftOCP(heavy, calm.pickup, calm.transport, N=20)
    toppra_like = plan_time_optimal(calm.crane, calm.path(), gridpoints=60)
    ocp.warm_start(toppra_like.t, toppra_like.q, toppra_like.v, toppra_like.a)
    result = ocp.solve("time", max_iter=60)
    assert not result.success
    assert result.status and result.violations
    assert any("cylinder" in name or "buckling" in name for name, _ in result.violations)


def test_ocp_runs_where_toppra_cannot_and_holds_valves_keep_out_and_joint_range(calm, tmp_path):
    """A keep-out box on toppra's path makes its plan infeasible; `--method ocp` plans anyway from an
    interpolation of the poses, and its plan, replayed at 10 x its resolution with the exact dynamics, holds
    every limit within 0.1 %: the valve sections (40 l/min on the telescopes), the joint ranges and the box
    (guarded at the middle of every interval too)."""
    from liftplan.models.crane import default_crane_path, load_crane
    from liftplan.planner.infeasibility import load_position
    from liftplan.planner.lift import plan_lift_ocp, plan_lift_toppra
    from liftplan.planner.path import KeepOutBox

    text = default_crane_path().read_text()
    for name in ("telescope_middle", "telescope_inner"):
        text = text.replace(f"[cylinders.{name}]", f"[cylinders.{name}]\nvalve_flow_lpm = 40.0", 1)
    crane_file = tmp_path / "valved.toml"
    crane_file.write_text(text)
    crane = load_crane(crane_file)
    path = calm.path()
    centre = np.array(load_position(crane, path.segments[1](0.5)))
    box = KeepOutBox("container", tuple(centre - 0.25), tuple(centre + 0.25))
    lift = dataclasses.replace(calm, crane=crane, keep_out=(box,))
    assert not plan_lift_toppra(lift).feasible
    planned = plan_lift_ocp(lift, N=60)
    assert planned.feasible, planned.message
    result = planned.result
    worst = replay_worst(crane, result, lift.load)
    assert "telescope_middle.valve" in worst and "alpha.position" in worst
    assert max(worst.values()) <= 1.001, worst
    t = np.linspace(0, result.duration, 10 * (len(result.t) - 1) + 1)
    q, _, _ = result.sample(t)
    data = crane.make_data()
    for qi in q:
        for frame in ("C", "boom_inner"):
            p = crane.frame_position(data, qi, frame)
            depth = np.min(np.concatenate([p - np.array(box.lower), np.array(box.upper) - p]))
            assert depth <= 1e-3, (frame, p, depth)     # outside, or at most 1 mm into the box
