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


def test_compensation_lowers_the_relative_motion(crane):
    from liftplan.models.seakeeping.report import base_motion_for_sea_state

    # Hs 1.5 m: the relative heave of two vessels already needs most of this crane's 150 l/min
    own = base_motion_for_sea_state(1.5, 8.0, heading_deg=150.0, pedestal=(20.0, 5.0, 5.0), duration=70.0, dt=0.05,
                                    seed=1)
    # the supply vessel: another hull point with its own realisation
    deck = base_motion_for_sea_state(1.5, 8.0, heading_deg=120.0, pedestal=(-15.0, -4.0, 3.0), duration=70.0,
                                     dt=0.05, seed=7)
    q0 = np.array([0.0, D(20), D(40), 1.0, 1.0])   # boom just below level, sections half out
    result = compensate_deck_motion(crane, q0, own, deck, duration=60.0, cycle=0.02)
    assert result.significant_uncompensated > 0.5           # a real sea: metres of relative heave
    assert result.significant_compensated < 0.3 * result.significant_uncompensated
    # the uncompensated figure is the two records' relative heave at C, computed independently here
    t = result.t
    c = crane.frame_position(crane.make_data(), q0, "C")
    own_s, deck_s = own.sample(t), deck.sample(t)
    z_c = np.einsum("nij,j->ni", own_s.rotation, c)[:, 2] + own_s.position[:, 2]
    relative = z_c - deck_s.position[:, 2]
    assert math.isclose(4 * np.std(relative), result.significant_uncompensated, rel_tol=1e-9)


def test_bad_cycle():
    from liftplan.models.crane import load_crane

    with pytest.raises(LiftplanError, match="cycle"):
        OnlineGenerator(load_crane(), cycle=0.0)
