"""RAO tables, frequency of encounter and conventions."""
import warnings

import numpy as np
import pytest

from liftplan.models.errors import LiftplanError
from liftplan.models.seakeeping.rao import RAOTable, encounter_frequency, heading_to_mu, phase_to_lead
from liftplan.models.seakeeping.response import response_statistics
from liftplan.models.seakeeping.spectra import WaveSpectrum, jonswap
from liftplan.models.constants import STANDARD_GRAVITY


def _unit_heave_table(omega=np.linspace(0.05, 6.0, 50)):
    v = np.zeros((omega.size, 2, 6), complex)
    v[:, :, 2] = 1.0
    return RAOTable(omega, [0.0, 180.0], v, source="unit heave")


def test_encounter_frequency_book_cases():
    w = np.linspace(0.2, 2.0, 10)
    assert np.allclose(encounter_frequency(w, 90.0, 8.0), w)      # beam waves (Journee & Massie p. 6-4)
    assert np.allclose(encounter_frequency(w, 270.0, 8.0), w)
    assert np.allclose(encounter_frequency(w, 180.0, 0.0), w)     # zero speed
    assert np.allclose(encounter_frequency(w, 180.0, 5.0), w + w ** 2 * 5.0 / STANDARD_GRAVITY)  # head waves, eq. 6.7
    assert np.allclose(encounter_frequency(w, 0.0, 5.0), w - w ** 2 * 5.0 / STANDARD_GRAVITY)
    # finite depth: k from omega^2 = g k tanh(k h), eq. 6.6
    k = (encounter_frequency(w, 0.0, 1.0, depth=10.0) - w) / -1.0
    assert np.allclose(w ** 2, STANDARD_GRAVITY * k * np.tanh(k * 10.0))


def test_unit_rao_gives_wave_significant_amplitude():
    full = jonswap(3.0, 10.0, 3.3)
    st = response_statistics(full, _unit_heave_table(), 0.0, point=(0.0, 0.0, 0.0))
    # a response is integrated over the spectrum's axis (the RAO is zero beyond any table): the wave's
    # own figures without the omega^-5 tail
    s = WaveSpectrum(full.omega, full.density)
    assert st.significant[2] == pytest.approx(2 * np.sqrt(s.m0), rel=1e-9)
    assert st.significant[2] == pytest.approx(s.significant_amplitude, rel=1e-9)
    assert st.point_displacement[2] == pytest.approx(s.significant_amplitude, rel=1e-9)
    assert st.t2[2] == pytest.approx(s.t2, rel=1e-9)


def test_interpolation_is_complex_and_periodic_in_heading():
    w = np.array([0.5, 1.0])
    v = np.zeros((2, 2, 6), complex)
    v[:, 0, 3] = 1.0            # mu = 0: amplitude 1, lead 0
    v[:, 1, 3] = -1.0           # mu = 180: amplitude 1, lead 180 deg
    t = RAOTable(w, [0.0, 180.0], v)
    # halfway the complex values cancel; amplitude/phase interpolation would give amplitude 1
    assert abs(t.interpolate([0.75], [90.0])[0, 0, 3]) < 1e-12
    assert t.interpolate([0.75], [270.0])[0, 0, 3] == pytest.approx(0.0, abs=1e-12)
    assert t.interpolate([0.75], [360.0 + 45.0])[0, 0, 3] == pytest.approx(0.5)
    assert t.interpolate([0.75], [-45.0])[0, 0, 3] == pytest.approx(0.5)
    assert t.interpolate([0.1, 2.0], [0.0])[:, 0, 3] == pytest.approx([0.0, 0.0])  # zero outside


def test_coverage_warning_names_table_and_part():
    s = jonswap(3.0, 10.0, 3.3)
    table = _unit_heave_table(np.linspace(0.8, 3.0, 20))
    with pytest.warns(UserWarning, match=r"unit heave: .*below omega = 0\.8"):
        frac = table.frequency_coverage(s)
    assert frac["below"] > 0.5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _unit_heave_table().frequency_coverage(s)


def test_conventions():
    assert heading_to_mu(0.0, "head") % 360 == 180.0
    assert heading_to_mu(90.0, "head") % 360 == 270.0          # from port -> travelling to starboard
    assert heading_to_mu(90.0, "head_clockwise") == 90.0        # from starboard -> travelling to port
    assert phase_to_lead(90.0, "lag", "deg") == pytest.approx(-np.pi / 2)
    with pytest.raises(LiftplanError, match="heading convention"):
        heading_to_mu(0.0, "towards")
    with pytest.raises(LiftplanError, match="phase convention"):
        phase_to_lead(0.0, "advance", "deg")
    with pytest.raises(LiftplanError, match="phase unit"):
        phase_to_lead(0.0, "lead", "grad")


def test_bad_tables():
    w = np.array([0.5, 0.4, 0.6])
    with pytest.raises(LiftplanError, match="increase"):
        RAOTable(w, [0.0], np.zeros((3, 1, 6)))
    with pytest.raises(LiftplanError, match="NaN"):
        RAOTable(np.array([0.4, 0.5]), [0.0], np.full((2, 1, 6), np.nan))
