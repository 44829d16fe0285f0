"""The lift OCP (CasADi + IPOPT): against toppra on its own path, the free path replayed through the exact
dynamics (calm and with the vessel moving), the energy objective and its Pareto front, a failed solve."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from liftplan.models.crane import default_crane_path, load_crane
from liftplan.models.errors import LiftplanError
from liftplan.planner.lift import plan_lift_ocp, plan_lift_toppra, read_lift, sea_motion
from liftplan.planner.check import check_trajectory
from liftplan.planner.ocp import LiftOCP, pareto
from liftplan.models.constants import STANDARD_GRAVITY
from liftplan.planner.path import KeepOutBox, synchronous_lift
from liftplan.planner.planfile import read_plan, write_plan
from liftplan.planner.timing import PLANNING_SHARE, plan_time_optimal
from liftplan.planner.plan_series import vessel_poses


@pytest.fixture(scope="module")
def lift():
    return read_lift()


@pytest.fixture(scope="module")
def realised(lift):
    """The default lift planned in its sea's realised window (`[sea] method = "realisation"`)."""
    return dataclasses.replace(lift, sea=dataclasses.replace(lift.sea, method="realisation"))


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


def test_with_the_vessel_moving_one_sea_for_both_planners(lift, realised, tmp_path):
    """The design sea: toppra plans against the probabilistic rows; the OCP planned in the realised motion is
    faster, and its plan holds under that motion and states no probability. Both plans, and plan.html's
    vessel, carry the same record's window: bit-identical base motion wherever they are asked for the same
    time."""
    toppra = plan_lift_toppra(lift)
    assert toppra.ok
    ocp = plan_lift_ocp(realised, "time", N=100, warm=toppra)
    assert ocp.doc["sea_state"]["probability"] is None and ocp.doc["sea_state"]["method"] == "realisation"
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
def test_same_minimum_time_as_before_and_replays_within_limits(lift, realised, calm, case, N):
    """The optimal duration equals main's within 1e-5 relative (calm and at sea, several N), and the plan,
    replayed at 10 x its resolution with the exact dynamics (at sea in the realised base motion, not the
    OCP's linearisation of it in T), holds every limit within 0.1 %."""
    which = calm if case == "calm" else realised
    result = plan_lift_ocp(which, "time", N=N).result
    assert result.success, (result.status, result.violations)
    assert result.duration == pytest.approx(MAIN_DURATIONS[(case, N)], rel=1e-5)
    record = None if case == "calm" else (lambda t: sea_motion(lift, t))
    worst = replay_worst(which.crane, result, which.load, base_record=record)
    assert max(worst.values()) <= 1.001, worst


def test_without_compilation_the_same_plan(calm, monkeypatch):
    """LIFTPLAN_NO_COMPILE=1: the OCP's blocks run uncompiled (nothing is compiled) and find the same
    minimum time as the compiled ones, to IPOPT's arithmetic."""
    compiled = plan_lift_ocp(calm, "time", N=25).result
    monkeypatch.setenv("LIFTPLAN_NO_COMPILE", "1")
    ocp = LiftOCP(calm.crane, calm.pickup, calm.transport, N=25)
    assert not ocp.compile
    plain = plan_lift_ocp(calm, "time", N=25).result
    assert plain.success, plain.status
    assert plain.duration == pytest.approx(compiled.duration, rel=1e-9)
    assert plain.duration == pytest.approx(MAIN_DURATIONS[("calm", 25)], rel=1e-5)


def _block_sources(ocp: LiftOCP) -> dict:
    """The C text of each of the OCP's blocks (what the compiled library is hashed and built from)."""
    import casadi as ca
    out = {}
    for family in ocp._problem("time", None, 500, 0).families:
        source = ca.CodeGenerator(f"{family.name}.c", {"with_header": False})
        source.add(family.function)
        out[family.name] = source.dump()
    return out


def test_one_library_for_every_load_and_each_loads_plan_holds_its_check(calm):
    """The payload is a parameter of the OCP's blocks (issue 23): the blocks of two loads are the same C text
    (one compiled library for a sweep over loads), the payload in their parameters; and the plan at the
    other load holds every limit of that load replayed with Pinocchio's dynamics (a payload parameter wired
    wrong would plan the lighter load)."""
    light = dataclasses.replace(calm, crane=calm.crane.with_load(300.0), load=300.0)
    heavy = dataclasses.replace(calm, crane=calm.crane.with_load(1400.0), load=1400.0)
    ocps = [LiftOCP(x.planning_crane, x.pickup, x.transport, N=25, compile=False) for x in (light, heavy)]
    assert _block_sources(ocps[0]) == _block_sources(ocps[1])
    for ocp, mass in zip(ocps, (300.0, 1400.0)):
        params = ocp._problem("time", None, 500, 0).checkpoints["middle"].params
        assert np.all(params[-2] == mass)
    results = [plan_lift_ocp(x, "time", N=25).result for x in (light, heavy)]
    assert all(r.success for r in results)
    assert results[1].duration > results[0].duration
    worst = replay_worst(heavy.planning_crane, results[1], heavy.load)
    assert 0.99 <= max(worst.values()) <= 1.001, worst


# The minimum pump energy of the calm lift at N = 20 in 10 s from a cosine pose-to-pose warm start, measured
# with main at 821c66c (casadi.Opti, CasADi's derivatives of the whole, IPOPT's filter): the structured NLP
# must find the same optimum (with the KKT-error globalisation it found one 0.02 % higher)
MAIN_ENERGY_N20_10S_J = 100957.304320


def test_minimum_energy_as_before(calm):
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
    with pytest.raises(LiftplanError, match="intervals"):
        LiftOCP(calm.crane, calm.pickup, calm.transport, N=N)


def test_restricted_path_ends_are_on_the_path(calm):
    """Path mode writes its end conditions on s: an end pose off the path is an error naming it."""
    off = calm.transport + 0.01
    with pytest.raises(LiftplanError, match="transport"):
        LiftOCP(calm.crane, calm.pickup, off, N=10, path=(calm.pickup, calm.transport))


def test_energy_objective_and_pareto_front(calm, calm_ocp):
    ocp, fastest = calm_ocp
    slow = ocp.solve("energy", duration=1.5 * fastest.duration)
    assert slow.success and slow.energy < fastest.energy
    # the floor: lifting the payload, boom and column is work no motion avoids (the rise of their
    # centres of gravity, computed here from Pinocchio's centre of mass at both poses)
    data = calm.crane.model.createData()
    rise = [pin.centerOfMass(calm.crane.model, data, q)[2] for q in (calm.pickup, calm.transport)]
    potential = calm.crane.total_mass() * STANDARD_GRAVITY * (rise[1] - rise[0])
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


# the OCP's keep-out row (planner.ocp, `_keep_out_family`): the smooth maximum of the six face distances d,
# log(sum exp(kappa d)) / kappa with kappa = 20 / m, minus its largest overshoot log(6) / kappa (8.96 cm), is
# >= 0 at every node and interval middle; it implies max(d) >= 0 (outside), and on a face, away from its
# edges, it keeps the point log(6) / kappa off it
KEEP_OUT_KAPPA = 20.0
KEEP_OUT_MARGIN = math.log(6.0) / KEEP_OUT_KAPPA
# a stack of deck cargo across both planners' paths (base axes, m): toppra's synchronous lift and the
# minimum-energy free path of the default lift in 10 s (which runs through (4.45, 0, 4.25)) cross it
STACK = KeepOutBox("stack", (3.0, -1.0, 3.6), (6.0, 1.0, 6.0))


def face_distances(box, p):
    """Signed distances of point p beyond each of the box's six faces (> 0: outside that face)."""
    return np.concatenate([np.asarray(box.lower) - p, p - np.asarray(box.upper)])


def guarded_points(crane, q):
    """The load point C and the boom tip at configurations q, Pinocchio's forward kinematics."""
    model = crane.model
    data = model.createData()
    ids = {name: model.getFrameId(name) for name in ("C", "boom_inner")}
    out = {name: [] for name in ids}
    for qi in q:
        pin.framesForwardKinematics(model, data, qi)
        for name, i in ids.items():
            out[name].append(data.oMf[i].translation.copy())
    return {name: np.array(p) for name, p in out.items()}


def test_ocp_runs_where_toppra_cannot_and_holds_valves_keep_out_and_joint_range(calm, tmp_path):
    """A stack of cargo on toppra's path makes its plan infeasible; `--method ocp` plans anyway (minimum
    energy in 10 s, from an interpolation of the poses), and the box binds: over the plan's nodes and interval
    middles (its own samples, forward kinematics here), the smallest smooth distance of C and the boom tip
    to the box is the stated margin log(6) / kappa within 1 um (0 here with a margin 9 cm weaker). Replayed at
    10 x its resolution with the exact dynamics, the plan holds every limit within 0.1 %: the valve sections
    (40 l/min on the telescopes), the joint ranges, and the box is entered nowhere."""
    text = default_crane_path().read_text()
    for name in ("telescope_middle", "telescope_inner"):
        text = text.replace(f"[cylinders.{name}]", f"[cylinders.{name}]\nvalve_flow_lpm = 40.0", 1)
    crane_file = tmp_path / "valved.toml"
    crane_file.write_text(text)
    crane = load_crane(crane_file)
    lift = dataclasses.replace(calm, crane=crane, keep_out=(STACK,))
    assert not plan_lift_toppra(lift).feasible
    planned = plan_lift_ocp(lift, "energy", duration=10.0, N=60)
    assert planned.feasible, planned.message
    result = planned.result
    # the guarded samples: the nodes and the middle of every interval
    nodes = np.asarray(result.t)
    q, _, _ = result.sample(np.sort(np.r_[nodes, 0.5 * (nodes[:-1] + nodes[1:])]))
    d = {name: np.array([face_distances(STACK, x) for x in p]) for name, p in guarded_points(crane, q).items()}
    smooth = {name: np.log(np.exp(KEEP_OUT_KAPPA * x).sum(axis=1)) / KEEP_OUT_KAPPA for name, x in d.items()}
    closest = min(float(s.min()) for s in smooth.values())
    assert closest == pytest.approx(KEEP_OUT_MARGIN, abs=1e-6), {n: float(s.min()) for n, s in smooth.items()}
    assert all(np.all(x.max(axis=1) > 0) for x in d.values())      # outside at every guarded sample
    worst = replay_worst(crane, result, lift.load)
    assert "telescope_middle.valve" in worst and "alpha.position" in worst
    assert max(worst.values()) <= 1.001, worst
    t = np.linspace(0, result.duration, 10 * (len(result.t) - 1) + 1)
    q, _, _ = result.sample(t)
    for name, p in guarded_points(crane, q).items():
        depth = -np.array([face_distances(STACK, x) for x in p]).max(axis=1)
        assert depth.max() <= 1e-3, (name, depth.max())     # outside, or at most 1 mm into the box
