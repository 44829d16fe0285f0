"""One record per sea: windows against the response spectrum (Journee & Massie eqs. 6.80-6.84), the
same motion for every consumer, one wave field for two vessels, and the envelope's stated probability
against simulated windows."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.signal import periodogram
from scipy.stats import binom

from liftplan.models.seakeeping.record import record_period, sea_record, wave_field
from liftplan.models.seakeeping.report import design_envelope, resolve_vessel
from liftplan.models.seakeeping.response import response_statistics
from liftplan.models.seakeeping.spectra import jonswap
from liftplan.models.constants import STANDARD_GRAVITY

SEA = dict(hs=2.0, tp=8.0, gamma=3.3, heading_deg=150.0, speed=0.0)
PEDESTAL = (20.0, 5.0, 5.0)


@pytest.fixture(scope="module")
def record():
    return sea_record(**SEA, pedestal=PEDESTAL, seed=1)


def test_record_does_not_depend_on_the_lift(record):
    """The old bug: the record's length followed the lift, so one seed and start time gave different seas.
    Now any two requests (a short and a long window, other sample times) agree bit for bit where they meet."""
    times_a = np.arange(0.0, 8.0, 0.05)
    times_b = np.concatenate([np.arange(0.0, 40.0, 0.05), [41.3333]])
    a, b = record.window(12.5, times_a), record.window(12.5, times_b)
    n = times_a.size
    for key in ("position", "rotation", "velocity", "acceleration"):
        assert np.array_equal(getattr(a, key), getattr(b, key)[:n]), key
    c = record.window(12.5, [41.3333])
    assert np.array_equal(c.position[0], b.position[-1])
    # the cache hands out the same record; a fresh build gives the same numbers
    assert sea_record(**SEA, pedestal=PEDESTAL, seed=1) is record
    assert record.period == record_period() >= 1800.0
    # periodic: the record repeats after its period, exactly on its samples
    assert np.allclose(record.window(0.0, [0.0, 1.0]).position, record.window(record.period, [0.0, 1.0]).position,
                       atol=1e-9)


def test_components_on_fine_bins(record):
    """Every encounter frequency on a bin 2 pi / P with P >= 30 min; the spacing is a few per cent of the
    peak's width sigma wp (eq. 6.78 components)."""
    c = record.field.components
    delta = 2 * np.pi / record.period
    assert np.allclose(c.omega_e / delta, np.rint(c.omega_e / delta), atol=1e-6)
    assert delta < 0.07 * (2 * np.pi / SEA["tp"]) / 10
    assert np.sum(c.amplitude ** 2 / 2) == pytest.approx(SEA["hs"] ** 2 / 16, rel=2e-3)


def test_short_windows_have_the_spectrums_variance(record):
    """500 windows of 12 s at random start times: the spread of pedestal heave across them (per instant of
    the window, then averaged) is within 3 % of sqrt(m0) of the response spectrum (eqs. 6.80-6.81)."""
    rng = np.random.default_rng(5)
    starts = rng.uniform(0.0, record.period, 500)
    t = np.arange(0.0, 12.0, 0.05)
    z = np.array([record.window(s, t).position[:, 2] for s in starts])
    spectrum = jonswap(SEA["hs"], SEA["tp"], SEA["gamma"])
    v = resolve_vessel(None, 0.0, SEA["heading_deg"])
    st = response_statistics(spectrum, v.rao, SEA["heading_deg"], PEDESTAL, coverage_warning=False)
    sigma = st.point_displacement[2] / 2
    assert np.mean(np.std(z, axis=0)) == pytest.approx(sigma, rel=0.03)


def test_periodogram_follows_the_response_spectrum(record):
    """The periodogram of one whole record period of heave at G, summed over bands of 0.05 rad/s, against
    int |H|^2 S d omega over the same bands (the RAO table and JONSWAP, eq. 6.80)."""
    r = record.realisation()
    f, p = periodogram(r.motions[:, 2], fs=1 / 0.05, window="boxcar", detrend=False, scaling="density")
    omega, s_omega = 2 * np.pi * f, p / (2 * np.pi)          # S(omega) = S(f) / 2 pi (eq. 6.85)
    v = resolve_vessel(None, 0.0, SEA["heading_deg"])
    fine = np.linspace(0.2, 3.0, 20001)
    target = np.abs(v.rao.interpolate(fine, [SEA["heading_deg"]])[:, 0, 2]) ** 2 * \
        jonswap(SEA["hs"], SEA["tp"], SEA["gamma"], omega=fine).density
    total = np.trapezoid(target, fine)
    edges = np.arange(0.4, 1.6, 0.05)
    checked = 0
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = (fine >= lo) & (fine < hi)
        want = np.trapezoid(target[inside], fine[inside])
        if want < 0.02 * total:
            continue
        got = np.sum(s_omega[(omega >= lo) & (omega < hi)]) * (omega[1] - omega[0])
        assert got == pytest.approx(want, rel=0.05), (lo, hi)
        checked += 1
    assert checked >= 6


def test_one_wave_field_two_vessels(record):
    """Two identical vessels at the same spot move identically; the relative heave of two spots grows with
    their separation along the wave direction (the phase k x of eq. 6.8)."""
    t = np.arange(0.0, 600.0, 0.05)
    here = record.window(100.0, t)
    twin = sea_record(**SEA, pedestal=PEDESTAL, seed=1, position=(0.0, 0.0), yaw_deg=0.0).window(100.0, t)
    assert np.array_equal(here.position, twin.position)
    mu = math.radians(SEA["heading_deg"])
    spread = []
    for d in (0.0, 5.0, 20.0, 60.0):
        other = sea_record(**SEA, pedestal=PEDESTAL, seed=1, position=(d * math.cos(mu), d * math.sin(mu)))
        w = other.window(100.0, t)
        spread.append(np.std(w.position[:, 2] - here.position[:, 2]))
    assert spread[0] == 0.0 and spread[1] > 0.01 and spread[1] < spread[2] < spread[3]
    # across the wave direction the sea is the same (long-crested): no relative motion at all
    across = sea_record(**SEA, pedestal=PEDESTAL, seed=1, position=(30.0 * math.sin(mu), -30.0 * math.cos(mu)))
    w = across.window(100.0, t)
    assert np.max(np.abs(w.position[:, 2] - here.position[:, 2])) < 1e-6


def test_elevation_of_the_field_is_the_records(record):
    t = np.arange(0, 200) * 0.05
    np.testing.assert_allclose(record.field.elevation(t + 0.0), record.samples[:200, 0], atol=1e-9)


@pytest.mark.parametrize("probability", [0.9])
def test_envelope_holds_with_the_stated_probability(probability):
    """2000 windows of a 15 s exposure over 10 seeds: the fraction in which any channel of toppra's box leaves
    it is within 1 - probability (binomial bound at 99.9 %), and each channel within its own share."""
    from liftplan.planner.timing import BaseEnvelope

    exposure, windows, seeds = 15.0, 2000, 10
    env = design_envelope(SEA["hs"], SEA["tp"], SEA["gamma"], SEA["heading_deg"], 0.0, PEDESTAL, duration=exposure,
                          probability=probability)
    box = BaseEnvelope.from_design(env)
    rng = np.random.default_rng(11)
    t = np.arange(0.0, exposure + 1e-9, 0.05)
    excess = []
    for seed in range(100, 100 + seeds):
        rec = sea_record(**SEA, pedestal=PEDESTAL, seed=seed)
        for start in rng.uniform(0.0, rec.period, windows // seeds):
            excess.append(box.excess(rec.window(start, t)))
    excess = np.array(excess)
    out = np.any(excess > 1.0, axis=1)
    bound = binom.ppf(0.999, windows, 1 - probability) / windows
    assert out.mean() <= bound, (out.mean(), bound)
    per_channel = binom.ppf(0.999, windows, 1 - env.channel_probability) / windows
    assert np.all((excess > 1.0).mean(axis=0) <= per_channel)
    # not a vacuous box: the motion reaches well into it
    assert np.all(np.quantile(excess, 0.99, axis=0) > 0.5)


def test_extreme_value_against_the_rayleigh_formula():
    """For many cycles the level is the Rayleigh one, P(max < X) = (1 - exp(-X^2/2 m0))^N, N = T/T2 maxima
    and as many minima (eq. 6.84); for a short exposure at least the Gaussian quantile of one value."""
    from scipy.stats import norm

    from liftplan.models.seakeeping.report import extreme_value

    sig, t2 = 2.0, 8.0                      # sigma = 1
    x = extreme_value(sig, t2, 3 * 3600.0, 0.99)
    n = 2 * 3 * 3600.0 / t2
    rayleigh = math.sqrt(-2 * math.log(1 - 0.99 ** (1 / n)))
    assert x == pytest.approx(rayleigh, rel=2e-3)
    assert extreme_value(sig, t2, 1e-6, 0.99) >= norm.ppf(1 - 0.01 / 2)
    assert extreme_value(sig, t2, 60.0, 0.999) > extreme_value(sig, t2, 60.0, 0.99) > extreme_value(sig, t2, 10.0, 0.99)


def test_wave_field_for_a_speed_keeps_omega_and_omega_e_paired():
    field = wave_field(2.0, 8.0, 3.3, 180.0, 3.0, 2)
    c = field.components
    assert np.allclose(c.omega_e, c.omega + 3.0 * c.omega ** 2 / STANDARD_GRAVITY, rtol=1e-9)   # head seas, eq. 6.7


def test_significant_motions_of_the_record_follow_the_response_spectrum(record):
    """Over one record period the significant heave of G from the time series, 4 std, equals 4 sqrt(m0) of the
    RAO-weighted spectrum m0 = int |H_heave|^2 S d omega (eqs. 6.80-6.82), integrated here on a fine grid of the
    vessel's RAO table and JONSWAP; roll and pitch likewise (2 sqrt(m0)). On one whole period the variance holds
    no sampling error (the components sit on the record's bins); what remains is the quadrature, well below 1 %."""
    r = record.realisation()
    v = resolve_vessel(None, 0.0, SEA["heading_deg"])
    fine = np.linspace(0.05, 4.0, 40001)
    s = jonswap(SEA["hs"], SEA["tp"], SEA["gamma"], omega=fine).density
    H = v.rao.interpolate(fine, [SEA["heading_deg"]])[:, 0, :]
    m0 = {j: np.trapezoid(np.abs(H[:, j]) ** 2 * s, fine) for j in (2, 3, 4)}
    assert 4 * np.std(r.motions[:, 2]) == pytest.approx(4 * np.sqrt(m0[2]), rel=0.005)
    assert 2 * np.std(r.motions[:, 3]) == pytest.approx(2 * np.sqrt(m0[3]), rel=0.005)
    assert 2 * np.std(r.motions[:, 4]) == pytest.approx(2 * np.sqrt(m0[4]), rel=0.005)
    assert 4 * np.std(r.elevation) == pytest.approx(SEA["hs"], rel=0.005)     # the wave itself, Hs = 4 sqrt(m0)


def _window_in_a_new_process(tmp_path, seed, start, times):
    """The same window computed by a fresh Python process (its own caches): an independent reference."""
    out = tmp_path / "window.npz"
    code = ("import numpy as np, sys\n"
            "from liftplan.models.seakeeping.record import sea_record\n"
            f"w = sea_record(**{SEA!r}, pedestal={PEDESTAL!r}, seed={seed}).window({start!r}, np.array({times.tolist()!r}))\n"
            f"np.savez({str(out)!r}, position=w.position, rotation=w.rotation, velocity=w.velocity, "
            "acceleration=w.acceleration)\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=300)
    return dict(np.load(out))


def test_writing_into_a_window_or_the_record_leaves_the_sea_unchanged(tmp_path):
    """The record is cached per sea. A window's arrays are the caller's own: writing into them leaves the next
    window of the same sea as a fresh process computes it. The whole-record views (`realisation`) and the cached
    wave components are read-only: writing into them raises."""
    seed, times = 23, np.arange(0.0, 5.0, 0.05)
    rec = sea_record(**SEA, pedestal=PEDESTAL, seed=seed)
    first = rec.window(40.0, times)
    for key in ("position", "rotation", "velocity", "acceleration"):
        getattr(first, key)[...] = 7.0
    r = rec.realisation()
    for arr in (r.motions, r.velocities, r.accelerations, r.elevation, r.t, rec.samples,
                r.components.phase, r.components.amplitude, rec.field.components.omega_e):
        with pytest.raises(ValueError):
            arr[0] = 7.0
    again = sea_record(**SEA, pedestal=PEDESTAL, seed=seed)
    assert again is rec                      # the cached record, written into above
    reference = _window_in_a_new_process(tmp_path, seed, 40.0, times)
    nxt = again.window(40.0, times)
    for key, want in reference.items():
        np.testing.assert_array_equal(getattr(nxt, key), want, err_msg=key)
