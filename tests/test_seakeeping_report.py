"""The sea report, the base motion of a sea state and the design envelope."""
import numpy as np
import pytest

from liftplan.models.basemotion import BaseMotion
from liftplan.models.errors import LiftplanError
from liftplan.models.seakeeping import io
from liftplan.models.seakeeping.rao import RAOTable
from liftplan.models.seakeeping.report import base_motion_for_sea_state, design_envelope, format_sea_report, sea_report
from liftplan.models.seakeeping.spectra import jonswap


def _unit_heave_file(tmp_path, omega):
    v = np.zeros((omega.size, 1, 6), complex)
    v[:, 0, 2] = 1.0
    return io.write_rao_csv(RAOTable(omega, [180.0], v, source="unit heave"), tmp_path / "unit.csv")


def test_report_with_unit_heave_vessel(tmp_path):
    path = _unit_heave_file(tmp_path, np.linspace(0.05, 6.0, 120))
    d = sea_report(3.0, 10.0, 3.3, heading_deg=180.0, pedestal=(0.0, 0.0, 0.0), vessel=path)
    s = jonswap(3.0, 10.0, 3.3)
    assert d["wave"]["hs_from_m0_m"] == pytest.approx(3.0, rel=1e-3)
    assert d["crane_base"]["vertical_displacement_m"] == pytest.approx(1.5, rel=1e-3)
    # the response is integrated over the spectrum's axis (0.2 .. 8 wp, inside the table's 6 rad/s); m4 of
    # an omega^-5 sea is infinite
    m2, m4 = (np.trapezoid(s.density * s.omega ** n, s.omega) for n in (2, 4))
    assert d["crane_base"]["vertical_velocity_m_s"] == pytest.approx(2 * np.sqrt(m2), rel=1e-3)
    assert s.moment(4) == np.inf
    assert d["crane_base"]["vertical_acceleration_m_s2"] == pytest.approx(2 * np.sqrt(m4), rel=2e-2)
    assert d["natural_periods_s"]["heave"] is None


def test_default_report_and_format():
    d = sea_report(2.5, 9.0, 3.3, heading_deg=150.0, pedestal=(20.0, 5.0, 8.0))
    text = format_sea_report(d)
    for label in ("[m]", "[s]", "[deg]", "[m/s^2]", "Hs from m0", "roll"):
        assert label in text
    # a pedestal at G sees the heave of G only
    at_g = sea_report(2.5, 9.0, 3.3, heading_deg=150.0, pedestal=(0.0, 0.0, 0.0))
    assert at_g["crane_base"]["vertical_displacement_m"] == pytest.approx(at_g["significant"]["heave_m"])
    assert d["natural_periods_s"]["roll"] > d["natural_periods_s"]["heave"]
    bem = sea_report(2.5, 9.0, 3.3, heading_deg=150.0, pedestal=(20.0, 5.0, 8.0), vessel="default-bem")
    assert bem["significant"]["heave_m"] == pytest.approx(d["significant"]["heave_m"], rel=0.25)


def test_sea_outside_table_warns(tmp_path):
    path = _unit_heave_file(tmp_path, np.linspace(0.9, 3.0, 30))
    with pytest.warns(UserWarning, match=r"unit.csv: .*below omega"):
        sea_report(3.0, 12.0, vessel=path)


def test_base_motion_for_sea_state():
    kw = dict(hs=3.0, tp=10.0, gamma=3.3, heading_deg=150.0, speed=0.0, pedestal=(20.0, 5.0, 8.0),
              duration=300.0, dt=0.1, seed=4)
    a = base_motion_for_sea_state(**kw)
    b = base_motion_for_sea_state(**kw)
    assert isinstance(a, BaseMotion) and a.duration == pytest.approx(300.0)
    assert np.array_equal(a.position, b.position) and np.array_equal(a.acceleration, b.acceleration)
    assert a.position[:, 2].mean() == pytest.approx(1.0 + 8.0, abs=0.3)   # zg = KG - T = 1 m, P 8 m above G
    st = a.at(123.45)
    assert st.rotation.shape == (3, 3)
    with pytest.raises(LiftplanError, match="hs"):
        base_motion_for_sea_state(**{**kw, "hs": -1.0})
    with pytest.raises(LiftplanError, match="tp"):
        base_motion_for_sea_state(**{**kw, "tp": float("nan")})
    with pytest.raises(LiftplanError, match="no such file"):
        base_motion_for_sea_state(**kw, vessel="/nonexistent/rao.csv")


def test_envelope_against_simulated_maxima():
    """The most probable maximum (Rayleigh, N = duration / T2) against the largest values of 3-hour
    records: the median of several records' maxima lies near it; the envelope at 0.99 lies above every
    record's maximum."""
    P = (20.0, 5.0, 8.0)
    env = design_envelope(3.0, 10.0, 3.3, 150.0, 0.0, P, duration=3 * 3600.0, probability=0.99)
    zmax, rmax = [], []
    for seed in range(5):
        bm = base_motion_for_sea_state(3.0, 10.0, 3.3, 150.0, 0.0, P, 3 * 3600.0, 0.25, seed)
        z = bm.position[:, 2] - bm.position[:, 2].mean()
        zmax.append(np.abs(z).max())
        rmax.append(np.abs(np.arcsin(bm.rotation[:, 2, 1] / np.cos(np.arcsin(-bm.rotation[:, 2, 0])))).max())
    def most_probable_maximum(significant, t2, duration):
        # the most probable largest of N = duration / T2 Rayleigh amplitudes: sigma sqrt(2 ln N), sigma = x_1/3 / 2
        return significant / 2.0 * np.sqrt(2.0 * np.log(duration / t2))

    mpm_z = most_probable_maximum(env.significant["z"], env.t2["z"], 3 * 3600.0)
    mpm_roll = most_probable_maximum(env.significant["roll"], env.t2["roll"], 3 * 3600.0)
    assert np.median(zmax) == pytest.approx(mpm_z, rel=0.15)
    assert np.median(rmax) == pytest.approx(mpm_roll, rel=0.15)
    assert env.vertical_displacement > max(zmax) and env.roll > max(rmax)
    assert env.tilt >= max(env.roll, env.pitch)
    assert env.specific_force[2] == pytest.approx(env.linear_acceleration[2])
    with pytest.raises(LiftplanError, match="probability"):
        design_envelope(3.0, 10.0, probability=1.0)
