"""Point response, realisations and the BaseMotion they produce."""
import numpy as np
import pytest

from liftplan.models.basemotion import BaseMotion
from liftplan.models.errors import LiftplanError
from liftplan.models.seakeeping import response
from liftplan.models.seakeeping.rao import RAOTable
from liftplan.models.seakeeping.spectra import jonswap
from liftplan.models.seakeeping.vessel import default_barge
from liftplan.models.constants import STANDARD_GRAVITY


@pytest.fixture(scope="module")
def table():
    return default_barge().rao_table()


def test_fft_synthesis_equals_plain_sum_of_cosines(table):
    s = jonswap(3.0, 9.0)
    fast = response.realise(s, table, 135.0, duration=300.0, dt=0.1, seed=11, n_components=250)
    slow = response.realise(s, table, 135.0, duration=300.0, dt=0.1, seed=11, n_components=250, naive=True)
    scale = np.abs(slow.motions).max(axis=0)
    assert np.all(np.abs(fast.motions - slow.motions).max(axis=0) <= 1e-9 * scale + 1e-15)
    assert np.allclose(fast.accelerations, slow.accelerations, atol=1e-9 * np.abs(slow.accelerations).max())
    # an independent sum of the components straight from their definition
    c = fast.components
    t = fast.t[::37]
    zeta = (c.amplitude[None] * np.cos(c.omega_e[None] * t[:, None] + c.phase[None])).sum(axis=1)
    assert np.allclose(fast.elevation[::37], zeta, atol=1e-9)


def test_forward_speed_components_satisfy_encounter_relation(table):
    b = default_barge(speed=5.0)
    for mu in (0.0, 30.0, 180.0):
        r = response.realise(jonswap(2.0, 8.0), b.rao_table(heading_deg=[mu]), mu, 600.0, 0.1, seed=2)
        c = r.components
        assert np.allclose(c.omega_e, c.omega - c.omega ** 2 * 5.0 * np.cos(np.radians(mu)) / STANDARD_GRAVITY, atol=1e-12)
        assert np.allclose(c.omega_e * c.record_period / (2 * np.pi), c.bins, atol=1e-6)


def test_reproducible_bit_for_bit(table):
    s = jonswap(3.0, 10.0)
    a = response.realise(s, table, 150.0, 600.0, 0.1, seed=5)
    b = response.realise(s, table, 150.0, 600.0, 0.1, seed=5)
    c = response.realise(s, table, 150.0, 600.0, 0.1, seed=6)
    assert np.array_equal(a.motions, b.motions) and np.array_equal(a.elevation, b.elevation)
    assert not np.allclose(a.motions, c.motions)
    # no repetition within the record: the record period covers the duration
    assert a.components.record_period >= 600.0


def test_base_motion_derivatives_are_consistent_with_pose(table):
    """velocity = [R^T dp/dt, w] and acceleration = d(velocity)/dt, by central differences of the pose;
    a steep sea so the rotations are not tiny."""
    s = jonswap(8.0, 11.0)
    dt = 0.005
    r = response.realise(s, table, 120.0, 40.0, dt, seed=3)
    bm = response.base_motion(r, (25.0, -6.0, 9.0), zg=1.0)
    assert isinstance(bm, BaseMotion)
    assert np.abs(r.motions[:, 3:5]).max() > 0.05
    R, p = bm.rotation, bm.position
    dp = (p[2:] - p[:-2]) / (2 * dt)
    v_fd = np.einsum("mji,mj->mi", R[1:-1], dp)
    dR = (R[2:] - R[:-2]) / (2 * dt)
    W = np.einsum("mji,mjk->mik", R[1:-1], dR)          # R^T dR/dt = [w]x (local)
    w_fd = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1)
    dvel = (bm.velocity[2:] - bm.velocity[:-2]) / (2 * dt)
    sv = np.abs(bm.velocity).max()
    sa = np.abs(bm.acceleration).max()
    assert np.abs(v_fd - bm.velocity[1:-1, :3]).max() < 1e-3 * sv
    assert np.abs(w_fd - bm.velocity[1:-1, 3:]).max() < 1e-3 * np.abs(bm.velocity[:, 3:]).max()
    assert np.abs(dvel - bm.acceleration[1:-1]).max() < 1e-3 * sa


def test_point_motion_superposition_and_time_domain_agree(table):
    """Frequency domain (eq. 6.14-6.18, 6.82) against the statistics of a long time record of the pose."""
    s = jonswap(2.5, 9.0)
    P = (20.0, 6.0, 8.0)
    st = response.response_statistics(s, table, 150.0, point=P)
    r = response.realise(s, table, 150.0, 3 * 3600.0, 0.2, seed=21, n_components=400)
    bm = response.base_motion(r, P, zg=1.0)
    z = bm.position[:, 2] - bm.position[:, 2].mean()
    assert 2 * z.std() == pytest.approx(st.point_displacement[2], rel=0.05)
    assert 2 * r.motions.std(axis=0)[2:5] == pytest.approx(st.significant[2:5], rel=0.05)
    a_z = bm.acceleration[:, 2] + np.cross(bm.velocity[:, 3:], bm.velocity[:, :3])[:, 2]
    assert 2 * a_z.std() == pytest.approx(st.point_acceleration[2], rel=0.06)


def test_vertical_point_motion_formula():
    w = np.array([0.5, 1.0])
    v = np.zeros((2, 1, 6), complex)
    v[:, 0, 2] = 1.0
    v[:, 0, 3] = 0.02j
    v[:, 0, 4] = -0.01
    zP = response.point_translation_rao(v[:, 0], (10.0, 4.0, 3.0))[:, 2]
    assert zP == pytest.approx(1.0 - 10.0 * -0.01 + 4.0 * 0.02j)       # eq. 6.14/6.15
    t = RAOTable(w, [0.0], v)
    assert t.values.shape == (2, 1, 6)


def test_bad_inputs(table):
    s = jonswap(3.0, 10.0)
    with pytest.raises(LiftplanError, match="pedestal"):
        response.response_statistics(s, table, 0.0, point=(1.0, 2.0))
    with pytest.raises(LiftplanError, match="dt"):
        response.realise(s, table, 0.0, 100.0, 3.0, seed=1)
    with pytest.raises(LiftplanError, match="duration"):
        response.realise(s, table, 0.0, -1.0, 0.1, seed=1)


def test_forward_speed_statistics_in_encounter_frequency():
    """Head seas at 5 m/s: the heave record's zero up-crossing period is the T2 of the heave response
    spectrum on the encounter-frequency axis (eqs. 6.7, 6.84), shorter than at zero speed."""
    s = jonswap(2.0, 9.0)
    fast = default_barge(speed=5.0).rao_table(np.linspace(0.05, 3.0, 300), [180.0])
    st = response.response_statistics(s, fast, 180.0)
    r = response.realise(s, fast, 180.0, 4 * 3600.0, 0.1, seed=8, n_components=400)
    z = r.motions[:, 2] - r.motions[:, 2].mean()
    up = np.count_nonzero((z[:-1] < 0) & (z[1:] >= 0))
    assert r.t[-1] / up == pytest.approx(st.t2[2], rel=0.05)
    assert 2 * z.std() == pytest.approx(st.significant[2], rel=0.05)
    still = response.response_statistics(s, default_barge().rao_table(np.linspace(0.05, 3.0, 300), [180.0]), 180.0)
    assert st.t2[2] < 0.9 * still.t2[2]


@pytest.mark.parametrize("speed", [0.0, 3.0])
def test_regular_wave_motions_lead_the_elevation_by_the_rao_phase(speed):
    """One regular wave through a RAO table of known complex values: every motion of G is
    x_j(t) = |H_j| zeta_a cos(omega_e t + eps + eps_Hj), leading the elevation at G,
    zeta(t) = zeta_a cos(omega_e t + eps), by the RAO's phase eps_Hj (Journee & Massie eqs. 6.9-6.11, phase leads,
    docs/design.md); its velocity and acceleration are the closed-form derivatives. omega_e from eq. 6.7 (head seas)."""
    from liftplan.models.seakeeping.record import SeaRecord, WaveField

    heading, zeta_a, eps = 160.0, 1.3, 0.9
    H = np.array([0.30 * np.exp(0.4j), 0.20 * np.exp(-1.1j), 0.90 * np.exp(0.7j), 0.020 * np.exp(-1.3j),
                  0.015 * np.exp(2.0j), 0.005 * np.exp(0.2j)])
    rao = RAOTable([0.05, 4.0], [heading], np.tile(H, (2, 1, 1)), speed=speed, source="constant RAOs")
    n_fft, dt = 4000, 0.05
    delta = 2 * np.pi / (n_fft * dt)
    comps = response.snap_to_bins(np.array([40 * delta]), np.array([zeta_a]), np.array([eps]), heading, speed, n_fft,
                                  dt, 0)
    w, we = comps.omega[0], comps.omega_e[0]
    assert we == pytest.approx(w - w ** 2 * speed * np.cos(np.radians(heading)) / STANDARD_GRAVITY, rel=1e-12)
    field = WaveField(comps, 1.0, 10.0, 1.0, heading, speed, 0, n_fft * dt)
    r = SeaRecord(field, rao, 0.0, (0.0, 0.0, 0.0)).realisation()
    t = r.t
    np.testing.assert_allclose(r.elevation, zeta_a * np.cos(we * t + eps), atol=1e-12)
    for j in range(6):
        arg = we * t + eps + np.angle(H[j])
        amp = np.abs(H[j]) * zeta_a
        np.testing.assert_allclose(r.motions[:, j], amp * np.cos(arg), atol=1e-12 * amp + 1e-15)
        np.testing.assert_allclose(r.velocities[:, j], -we * amp * np.sin(arg), atol=1e-12 * amp + 1e-15)
        np.testing.assert_allclose(r.accelerations[:, j], -we ** 2 * amp * np.cos(arg), atol=1e-12 * amp + 1e-15)
    # a lead: heave (eps_H = 0.7 rad) peaks 0.7 / omega_e before the elevation does
    first_wave_peak = (2 * np.pi - eps) / we
    one_period = t < 2 * np.pi / we
    heave_peak = t[one_period][np.argmax(r.motions[one_period, 2])]
    assert heave_peak == pytest.approx(first_wave_peak - 0.7 / we, abs=dt)
