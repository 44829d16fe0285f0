"""ruckig online motion: limits at every cycle checked with the exact dynamics, the target reached from a
moving state, deck-motion compensation against seakeeping time series."""
from __future__ import annotations

import math

import numpy as np
import pytest

from liftplan.models.errors import LiftplanError
from liftplan.planner.loads import check_trajectory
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
