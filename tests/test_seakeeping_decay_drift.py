"""Free-decay analysis against a simulated decay; drift forces against the book's example."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from liftplan.models.errors import LiftplanError
from liftplan.models.seakeeping.decay import added_mass_from_decay, damping_from_decay, decay_analysis
from liftplan.models.seakeeping.drift import (beam_sea_drift_force, drift_force_spectrum, wall_drift_force_irregular,
                                     wall_drift_force_regular)
from liftplan.models.seakeeping.spectra import jonswap
from liftplan.models.constants import STANDARD_GRAVITY


@pytest.mark.parametrize("kappa", [0.03, 0.1, 0.2])
def test_decay_recovers_damping(kappa):
    m, a, c = 7.4e6, 9.0e6, 1.45e7
    w0 = np.sqrt(c / (m + a))
    b = 2 * kappa * np.sqrt((m + a) * c)                      # eq. 6.39

    def rhs(t, y):
        return [y[1], -(b * y[1] + c * y[0]) / (m + a)]       # eq. 6.27

    t = np.arange(0.0, 60.0, 0.05)
    sol = solve_ivp(rhs, (0, t[-1]), [1.5, 0.0], t_eval=t, rtol=1e-10, atol=1e-12)
    z = sol.y[0] + 0.02                                       # a zero shift of the gauge (eq. 6.46 is immune)
    res = decay_analysis(t, z)
    assert res.kappa_mean == pytest.approx(kappa, rel=0.02)
    assert res.omega0 == pytest.approx(w0, rel=0.01)
    assert added_mass_from_decay(res.omega0, m, c) == pytest.approx(a, rel=0.02)   # eq. 6.47
    assert damping_from_decay(res.kappa_mean, res.omega0, c) == pytest.approx(b, rel=0.03)  # eq. 6.48


def test_decay_bad_input():
    t = np.linspace(0, 10, 100)
    z = np.cos(t)
    z[40] = np.nan
    with pytest.raises(LiftplanError, match=":41: NaN"):
        decay_analysis(t, z)
    with pytest.raises(LiftplanError, match="extrema"):
        decay_analysis(t, t)


def test_book_drift_example():
    # Journee & Massie eq. 6.112: L = 300 m, H1/3 = 4 m, rho = 1.025 t/m3, g = 9.806: about 3000 kN
    assert beam_sea_drift_force(4.0, 300.0, rho=1025.0, g=9.806) == pytest.approx(3000e3, rel=0.01)
    assert wall_drift_force_regular(1.0) == pytest.approx(-0.5 * 1025 * STANDARD_GRAVITY)          # eq. 6.106


def test_irregular_wall_force_is_rho_g_m0():
    s = jonswap(4.0, 9.0, omega=np.linspace(0.05, 8.0, 20000))
    assert drift_force_spectrum(s) == pytest.approx(1025 * STANDARD_GRAVITY * s.m0, rel=1e-9)    # eq. 6.109
    assert -wall_drift_force_irregular(4.0) == pytest.approx(drift_force_spectrum(s), rel=1e-3)  # 6.111
