"""Wave spectra: checked against formulas computed independently here and against a long realisation."""
import numpy as np
import pytest
from scipy.integrate import quad

from liftplan.models.errors import LiftplanError
from liftplan.models.seakeeping import response
from liftplan.models.seakeeping.spectra import WaveSpectrum, jonswap, jonswap_batch, pierson_moskowitz


def _jonswap_reference(hs, tp, gamma):
    """JONSWAP written out from its definition and normalised by adaptive quadrature."""
    wp = 2 * np.pi / tp

    def shape(w):
        sigma = 0.07 if w <= wp else 0.09
        return w ** -5 * np.exp(-1.25 * (wp / w) ** 4) * gamma ** np.exp(-(w - wp) ** 2 / (2 * sigma ** 2 * wp ** 2))

    area = sum(quad(shape, a, b, limit=200)[0] for a, b in ((0.05 * wp, wp), (wp, 3 * wp), (3 * wp, np.inf)))
    return lambda w: hs ** 2 / 16 * shape(w) / area


def test_jonswap_matches_independent_formula_and_m0():
    hs, tp, gamma = 3.0, 10.0, 3.3
    s = jonswap(hs, tp, gamma)
    ref = _jonswap_reference(hs, tp, gamma)
    ws = np.array([0.4, 0.55, 0.6283, 0.7, 1.0, 1.5])
    exact = jonswap(hs, tp, gamma, omega=ws).density
    assert exact == pytest.approx([ref(w) for w in ws], rel=1e-4)
    assert s.m0 == pytest.approx(hs ** 2 / 16, rel=1e-3)
    assert s.hs == pytest.approx(hs, rel=5e-4)
    assert 2 * np.pi / s.omega[np.argmax(s.density)] == pytest.approx(tp, rel=0.01)   # the peak at Tp


def test_pierson_moskowitz_area_and_period_relations():
    s = pierson_moskowitz(2.0, 8.0, omega=np.linspace(0.05, 15.0, 40000))
    assert s.m0 == pytest.approx(4.0 / 16, rel=1e-4)
    # Bretschneider: T1 = 0.772 Tp, T2 = 0.710 Tp (moments of w^-5 exp(-5/4 (wp/w)^4) in closed form)
    from math import gamma as G
    wp = 2 * np.pi / 8.0
    m1_over_m0 = wp * (5 / 4) ** 0.25 * G(0.75)
    m2_over_m0 = wp ** 2 * (5 / 4) ** 0.5 * G(0.5)
    assert s.t1 == pytest.approx(2 * np.pi / m1_over_m0, rel=1e-3)
    assert s.t2 == pytest.approx(2 * np.pi / np.sqrt(m2_over_m0), rel=2e-3)


def test_long_realisation_statistics():
    hs, tp, gamma = 3.0, 10.0, 3.3
    s = jonswap(hs, tp, gamma)
    r = response.realise(s, None, 0.0, duration=6 * 3600.0, dt=0.25, seed=7, n_components=400)
    assert 4 * np.std(r.elevation) == pytest.approx(hs, rel=0.03)
    z = r.elevation - r.elevation.mean()
    up = np.count_nonzero((z[:-1] < 0) & (z[1:] >= 0))
    assert r.t[-1] / up == pytest.approx(s.t2, rel=0.03)


def test_batch_equals_single():
    w = np.linspace(0.2, 3.0, 300)
    batch = jonswap_batch([1.0, 3.0], [6.0, 11.0], [1.0, 3.3], w)
    assert np.allclose(batch[1], jonswap(3.0, 11.0, 3.3, omega=w).density)
    assert np.allclose(batch[0], jonswap(1.0, 6.0, 1.0, omega=w).density)


@pytest.mark.parametrize("hs,tp,gamma", [(-1.0, 10.0, 3.3), (3.0, -2.0, 3.3), (np.nan, 10.0, 3.3),
                                         (3.0, 0.0, 3.3), (3.0, 10.0, 0.5)])
def test_bad_sea_state(hs, tp, gamma):
    with pytest.raises(LiftplanError):
        jonswap(hs, tp, gamma)


def test_bad_spectrum_arrays():
    with pytest.raises(LiftplanError, match="increase"):
        WaveSpectrum([0.5, 0.4, 0.6], [1.0, 1.0, 1.0])
    with pytest.raises(LiftplanError, match="NaN"):
        WaveSpectrum([0.4, 0.5, 0.6], [1.0, np.nan, 1.0])


@pytest.mark.parametrize("tp", [6.0, 8.0, 12.0])
def test_mean_periods_to_infinity_on_the_default_axis(tp):
    """T1 and T2 (eqs. 6.83-6.84) on the default axis (0.2 .. 8 wp) with the omega^-5 tail, against their
    closed forms: PM m_n = Hs^2/16 wp^n (5/4)^(n/4) Gamma(1 - n/4); JONSWAP by adaptive quadrature to
    infinity of its definition, within 0.1 %."""
    from math import gamma as G

    wp = 2 * np.pi / tp
    pm = pierson_moskowitz(2.0, tp)
    assert pm.t1 == pytest.approx(2 * np.pi / (wp * (5 / 4) ** 0.25 * G(0.75)), rel=1e-3)
    assert pm.t2 == pytest.approx(2 * np.pi / (wp * (5 / 4) ** 0.25 * np.sqrt(G(0.5))), rel=1e-3)
    ref = _jonswap_reference(2.0, tp, 3.3)
    m = [sum(quad(lambda w: ref(w) * w ** n, a, b, limit=200)[0] for a, b in ((0.05 * wp, wp), (wp, 3 * wp),
                                                                             (3 * wp, np.inf))) for n in (0, 1, 2)]
    js = jonswap(2.0, tp, 3.3)
    assert js.t1 == pytest.approx(2 * np.pi * m[0] / m[1], rel=1e-3)
    assert js.t2 == pytest.approx(2 * np.pi * np.sqrt(m[0] / m[2]), rel=1e-3)
    # without the tail the sampled axis alone gives T2 about 1 % long (the old figure)
    bare = WaveSpectrum(js.omega, js.density)
    assert bare.t2 > 1.005 * js.t2
