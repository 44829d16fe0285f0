"""ruckig online motion: limits at every cycle checked with the exact dynamics, the target reached from a
moving state, deck-motion compensation against seakeeping time series."""
from __future__ import annotations

import math

import numpy as np
import pytest

from liftplan.models.errors import LiftplanError
from liftplan.planner.check import check_trajectory
from liftplan.planner.online import OnlineGenerator, compensate_deck_motion

D = math.radians


def test_reaches_target_from_a_moving_state_within_every_limit(crane):
    gen = OnlineGenerator(crane, cycle=0.01)
    q0 = np.array([0.0, 0.0, D(45), 1.8, 1.8])
    target = np.array([0.3, D(40), D(80), 0.0, 0.0])
    rec = gen.run(q0, target, v0=np.array([0.05, 0.02, -0.05, -0.1, 0.0]), a0=np.array([0.0, 0.05, 0.0, 0.0, 0.0]))
    assert rec.finished
    r = rec.arrays()
    assert np.allclose(r["q"][-1], target, atol=1e-8) and np.allclose(r["v"][-1], 0, atol=1e-8)
    # ruckig keeps each cycle's own limits (after the first cycles, which start from the given state)
    assert np.all(np.abs(r["a"][5:]) <= r["max_acceleration"][5:] * (1 + 1e-6) + 1e-9)
    assert np.all(np.abs(r["v"]) <= crane.velocity_limit * (1 + 1e-6))
    # the exact dynamics at every cycle: every cylinder force, buckling and the pump within 0.1 %
    report = check_trajectory(crane, r["t"], r["q"], r["v"], r["a"])
    worst = {x.name: x.utilisation_max for x in report.limits if not x.name.endswith(".stroke")}
    assert max(worst.values()) <= 1.001, worst


def test_default_lift_reaches_its_transport_pose():
    """The built-in lift, pickup to transport, calm, 10 ms cycles: near the target ruckig's time
    synchronisation finds no profile in one cycle ("error in step 2", raised by its Python binding as
    RuckigError); that cycle runs unsynchronised and the motion ends on the target."""
    from liftplan.planner.lift import read_lift

    lift = read_lift()
    rec = OnlineGenerator(lift.crane, cycle=0.01).run(lift.pickup, lift.transport)
    assert rec.finished
    r = rec.arrays()
    assert np.allclose(r["q"][-1], lift.transport, atol=1e-8) and np.allclose(r["v"][-1], 0, atol=1e-8)


def test_compensation_keeps_the_clearance_in_one_wave_field(crane):
    """The supply vessel's deck and the crane's vessel in one wave field (the same seed's components, the
    deck vessel 40 m down-wave of it): the compensated load keeps the clearance asked for (a clearance 1 m
    larger puts it 1 m higher) and its relative heave is a fraction of the crane held still."""
    from liftplan.models.seakeeping.record import sea_record

    sea = dict(hs=1.5, tp=8.0, gamma=3.3, heading_deg=150.0, speed=0.0, seed=1)
    mu = math.radians(sea["heading_deg"])
    t = np.arange(0.0, 70.0, 0.05)
    own = sea_record(**sea, pedestal=(20.0, 5.0, 5.0)).window(30.0, t)
    deck = sea_record(**sea, pedestal=(0.0, 0.0, 3.0), position=(40 * math.cos(mu), 40 * math.sin(mu))).window(30.0, t)
    q0 = np.array([0.0, D(20), D(40), 1.0, 1.0])   # boom just below level, sections half out
    results = {c: compensate_deck_motion(crane, q0, own, deck, clearance=c, duration=40.0, cycle=0.02, settle_time=10.0)
               for c in (2.0, 3.0)}
    result = results[2.0]
    assert result.significant_uncompensated > 0.5           # a real sea: metres of relative heave
    assert result.significant_compensated < 0.3 * result.significant_uncompensated
    for c, r in results.items():
        assert abs(r.mean_clearance_error) < 0.05, (c, r.mean_clearance_error)
    # the load's height above the spot, computed here from the joint record: clearance + residual
    data = crane.make_data()
    held = result.held
    for c, r in results.items():
        own_s, deck_s = own.sample(r.t), deck.sample(r.t)
        z_c = np.array([(R @ crane.frame_position(data, q, "C") + p)[2] for R, p, q in
                        zip(own_s.rotation, own_s.position, r.q)])
        gap = z_c - deck_s.position[:, 2]
        assert np.mean(gap[held]) == pytest.approx(c, abs=0.05)
        np.testing.assert_allclose(gap - c, r.relative_compensated, atol=1e-9)
    with pytest.raises(LiftplanError, match="settle_time"):
        compensate_deck_motion(crane, q0, own, deck, duration=5.0, settle_time=10.0)


def test_bad_cycle():
    from liftplan.models.crane import load_crane

    with pytest.raises(LiftplanError, match="cycle"):
        OnlineGenerator(load_crane(), cycle=0.0)


def _random_states(crane, rng, count):
    q = rng.uniform(crane.lower, crane.upper, (count, crane.nq))
    v = rng.normal(scale=0.1, size=(count, crane.nq))
    target = rng.uniform(crane.lower, crane.upper, (count, crane.nq))
    return q, v, target


def _sea_generator(crane):
    from liftplan.planner.lift import read_lift, sea_envelope

    lift = read_lift()
    return OnlineGenerator(crane, cycle=0.01, envelope=sea_envelope(lift, exposure=60.0)), lift


@pytest.mark.parametrize("sea", [False, True])
def test_compiled_limits_equal_uncompiled_and_pinocchio(crane, sea):
    """The per-cycle limits as one compiled C function: at 1000 random states (and random base states at sea,
    with the sea's envelope reserve) the same as the same CasADi function uncompiled to 1e-12, and the same as
    the numeric path (Pinocchio's RNEA and CRBA, an independent implementation of the dynamics) to 1e-9."""
    import pinocchio as pin

    from liftplan.models.basemotion import BaseState
    from liftplan.models.compiled import UncompiledFunction, compile_function
    from liftplan.models.dynamics import base_inputs

    gen = _sea_generator(crane)[0] if sea else OnlineGenerator(crane, cycle=0.01)
    f = gen.limit_function()
    fast, slow = compile_function(f, force=True), UncompiledFunction(f)
    assert fast.compiled and not slow.compiled
    rng = np.random.default_rng(7)
    Q, V, T = _random_states(crane, rng, 1000)
    compared = 0
    for q, v, target in zip(Q, V, T):
        base = (BaseState(pin.exp3(rng.normal(scale=0.05, size=3)), rng.normal(scale=0.3, size=6),
                          rng.normal(scale=0.3, size=6)) if sea else None)
        held = rng.uniform(0.0, 2e3, crane.nq)          # a reserve for the sea's rows, an input
        inputs = (q, v, target, *base_inputs(base), held)
        a = [x.copy() for x in fast(*inputs)]
        b = slow(*inputs)
        for x, y in zip(a, b):
            finite = np.isfinite(y)
            assert np.array_equal(finite, np.isfinite(x))
            np.testing.assert_allclose(x[finite], y[finite], rtol=1e-12, atol=1e-12 * (1 + np.max(np.abs(y[finite]))))
        if a[4][0] > 0:          # a state the actuators can hold: the numeric path gives the same limits
            ref = gen.cycle_limits(q, v, target, base, row_reserve=held)
            np.testing.assert_allclose(a[0], ref.max_velocity, rtol=1e-9)
            np.testing.assert_allclose(-a[1], ref.min_velocity, rtol=1e-9)
            np.testing.assert_allclose(a[2], ref.max_acceleration, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(a[3], ref.torque_margin, rtol=1e-9, atol=1e-6)
            compared += 1
    assert compared > 200


def test_runs_with_compilation_disabled(crane, monkeypatch):
    """LIFTPLAN_NO_COMPILE=1: the generator runs on the uncompiled function and drives the same motion."""
    q0 = np.array([0.0, 0.0, D(45), 1.8, 1.8])
    target = np.array([0.3, D(40), D(80), 0.0, 0.0])
    compiled = OnlineGenerator(crane, cycle=0.01)
    fast = compiled.run(q0, target, t_max=2.0)
    assert compiled._compiled_limits().compiled
    monkeypatch.setenv("LIFTPLAN_NO_COMPILE", "1")
    gen = OnlineGenerator(crane, cycle=0.01)
    slow = gen.run(q0, target, t_max=2.0)
    assert not gen._compiled_limits().compiled
    np.testing.assert_allclose(np.array(slow.q), np.array(fast.q), rtol=0, atol=1e-9)


def test_ten_thousand_cycles_at_sea(crane):
    """10 000 cycles in the default lift's realised sea with its envelope, the target switched between the
    lift's poses: the limits change every cycle, no cycle fails, and ruckig holds each cycle's limits."""
    from liftplan.planner.lift import sea_motion

    gen, lift = _sea_generator(crane)
    t = np.arange(10_000) * gen.cycle
    base = sea_motion(lift, t)
    q, v, a = lift.pickup.copy(), np.zeros(crane.nq), np.zeros(crane.nq)
    targets = [lift.transport, lift.pickup]
    goal, switches, previous = 0, 0, None
    changed = 0
    for k in range(len(t)):
        v_before, a_before = v.copy(), a.copy()
        q, v, a, lim, done = gen.step(q, v, a, targets[goal], base=base.at(t[k]))
        # within the cycle's speed limit of each direction, or, where the limit fell below the speed the
        # cycle starts with (the pump's share moves with the target), braking from it: no faster than that
        # speed carried on by the acceleration the cycle starts with
        carried = np.abs(v_before) + np.abs(a_before) * gen.cycle
        up, down = np.maximum(lim.max_velocity, carried), np.minimum(lim.min_velocity, -carried)
        assert np.all(v <= up + 1e-6 * np.abs(up) + 1e-9), (k, v, lim.max_velocity)
        assert np.all(v >= down - 1e-6 * np.abs(down) - 1e-9), (k, v, lim.min_velocity)
        if previous is not None and not np.array_equal(previous, lim.max_acceleration):
            changed += 1
        previous = lim.max_acceleration
        if done:
            goal, switches = 1 - goal, switches + 1
    assert changed > 9000 and switches >= 2


def test_flow_limited_speeds_by_hand(crane):
    """The pump's share of each oil consumer and the speed it allows, each direction on its own area, worked
    out here from the crane file's bores, rods and slew drive and from the distance between each cylinder's
    eye frames (Pinocchio forward kinematics, a central difference for dl/dq): q'_j <= Q w_k / oil_k(+1) and
    -q'_j <= Q w_k / oil_k(-1), w_k = oil_k(target - q) / sum of them (A1 extending, A2 retracting)."""
    import pinocchio as pin

    gen = OnlineGenerator(crane, cycle=0.01)
    q = np.array([0.1, D(20), D(60), 0.9, 0.9])
    target = np.array([0.3, D(40), D(80), 0.0, 0.0])
    data = crane.model.createData()

    def length(cyl, x):
        pin.framesForwardKinematics(crane.model, data, x)
        return np.linalg.norm(data.oMf[cyl.rod_frame].translation - data.oMf[cyl.base_frame].translation)

    consumers = []          # (joint, transmission, area out, area in)
    for cyl in crane.cylinders:
        h = np.zeros(crane.nq)
        h[cyl.joint_index] = 1e-6
        J = (length(cyl, q + h) - length(cyl, q - h)) / 2e-6
        A1, A2 = math.pi * cyl.bore ** 2 / 4, math.pi * (cyl.bore ** 2 - cyl.rod ** 2) / 4
        consumers.append((cyl.joint_index, J, A1, A2))
    slew = crane.slew
    D_slew = slew.racks * math.pi * slew.bore ** 2 / 4 * slew.pinion_radius
    consumers.append((slew.joint_index, 1.0, D_slew, D_slew))

    def oil(J, a_out, a_in, joint_speed):
        rate = J * joint_speed
        return a_out * rate if rate > 0 else -a_in * rate

    need = [oil(J, a1, a2, target[j] - q[j]) for j, J, a1, a2 in consumers]
    Q = 150e-3 / 60                                    # pump_flow_lpm = 150 in the crane file
    up, down = np.full(crane.nq, np.inf), np.full(crane.nq, np.inf)
    for (j, J, a1, a2), n in zip(consumers, need):
        share = n / sum(need)
        up[j], down[j] = Q * share / oil(J, a1, a2, 1.0), Q * share / oil(J, a1, a2, -1.0)
    vlim = crane.velocity_limit
    for lim in (gen.cycle_limits(q, np.zeros(crane.nq), target), gen.step_limits(q, np.zeros(crane.nq), target)):
        np.testing.assert_allclose(lim.max_velocity, np.minimum(vlim, up), rtol=1e-6)
        np.testing.assert_allclose(lim.min_velocity, -np.minimum(vlim, down), rtol=1e-6)
    # the oil binds somewhere in each direction, on a cylinder whose two areas differ: the test sees the area
    cylinder_joints = [j for j, *_ in consumers[:-1]]
    assert np.any(up[cylinder_joints] < vlim[cylinder_joints])
    assert np.any(down[cylinder_joints] < vlim[cylinder_joints])


def _raise_lift(tmp_path):
    """The boom raise at full reach of tests/test_probabilistic_rows.py (1125 kg, Hs 4 m): its loads, not its
    speeds, bind."""
    from test_probabilistic_rows import LIFT

    from liftplan.planner.lift import read_lift

    path = tmp_path / "raise.toml"
    path.write_text(LIFT.format(method="rows"))
    return read_lift(path)


def test_row_reserve_is_the_planners_rows(tmp_path):
    """The reserve online motion keeps for the sea's probabilistic rows (the compiled symbolic path: weights
    and moment matrices in one function) equals the planners' (`SeaRows.statistics`: the batched numeric
    path terms, the spectrum's own statistics) at 200 random states with random joint velocities: max over
    a joint's rows of kappa_r sigma_j."""
    from liftplan.planner.lift import sea_rows
    from liftplan.planner.timing import path_terms

    lift = _raise_lift(tmp_path)
    crane = lift.planning_crane
    rows = crane.default_data().limits.rows
    sea = sea_rows(lift, 3.0)
    gen = OnlineGenerator(crane, cycle=0.01, sea_rows=sea)
    rng = np.random.default_rng(3)
    Q, V, _ = _random_states(crane, rng, 200)
    V = V * 0.3
    sigma, rate = sea.statistics(crane, rows, Q, path_terms(crane).sensitivities(Q), V)
    held = sea.factor(rate) * sigma
    for q, v, h in zip(Q, V, held):
        expected = np.zeros(crane.nq)
        for r, row in enumerate(rows):
            expected[row.joint] = max(expected[row.joint], h[r])
        np.testing.assert_allclose(gen.row_reserve(q, v), expected, rtol=1e-9, atol=1e-9)
    assert np.all(held > 0)


def test_online_against_rows_between_calm_and_box(tmp_path):
    """On a lift its loads bind: online motion keeping the rows' reserve is slower than in calm water (the
    reserve is held) and faster than with the box's (the channels add with their phases, not each at its
    worst corner, as toppra's rows: tests/test_probabilistic_rows.py), and holds every load in a realised window
    of its sea; both reserves at once are refused."""
    from liftplan.planner.lift import sea_envelope, sea_rows

    lift = _raise_lift(tmp_path)
    crane = lift.planning_crane

    def duration(**options):
        rec = OnlineGenerator(crane, cycle=0.01, capacity_factor=1.0, **options).run(lift.pickup, lift.transport)
        assert rec.finished
        return rec

    calm = duration()
    exposure = float(calm.t[-1])
    rows = duration(sea_rows=sea_rows(lift, exposure))
    box = duration(envelope=sea_envelope(lift, exposure))
    assert calm.t[-1] < rows.t[-1] < box.t[-1]
    r = rows.arrays()
    t = np.r_[0.0, r["t"]]
    stack = lambda x0, x: np.vstack([x0, x])      # noqa: E731
    zero = np.zeros(crane.nq)
    report = check_trajectory(crane, t, stack(lift.pickup, r["q"]), stack(zero, r["v"]), stack(zero, r["a"]),
                              base=lift.sea.window(t), load_kg=lift.load)
    assert report.ok, report.worst
    with pytest.raises(LiftplanError, match="not both"):
        OnlineGenerator(crane, cycle=0.01, sea_rows=sea_rows(lift, exposure), envelope=sea_envelope(lift, exposure))
