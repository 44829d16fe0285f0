"""Analytic box barge against the book's limits and hand calculations."""
import numpy as np
import pytest

from liftplan.models.errors import LiftplanError
from liftplan.models.seakeeping.vessel import BoxBarge, default_barge, equivalent_linear_damping
from liftplan.models.constants import STANDARD_GRAVITY

G = STANDARD_GRAVITY


def test_hydrostatics_by_hand():
    b = default_barge()
    vol = 80 * 18 * 5
    gm = 5 / 2 + 18 ** 2 / (12 * 5) - 6.0
    gml = 5 / 2 + 80 ** 2 / (12 * 5) - 6.0
    c = b.restoring
    assert c[2] == pytest.approx(1025 * G * 80 * 18)
    assert c[3] == pytest.approx(1025 * G * vol * gm)
    assert c[4] == pytest.approx(1025 * G * vol * gml)
    t = b.natural_periods()
    m, a = b.inertia, b.added_mass
    assert t["heave"] == pytest.approx(2 * np.pi * np.sqrt((m[2] + a[2]) / c[2]))
    assert 5.0 < t["heave"] < 9.0 and 8.0 < t["roll"] < 16.0


def test_heave_limits():
    b = default_barge()
    H = b.rao([0.02, 0.05, 4.0], [0.0, 90.0, 180.0])
    assert np.abs(H[0, :, 2]) == pytest.approx(1.0, abs=2e-3)
    assert np.angle(H[0, :, 2]) == pytest.approx(0.0, abs=1e-2)
    assert np.all(np.abs(H[2, :, 2]) < 0.01)


def test_long_wave_roll_and_pitch_follow_wave_slope():
    b = default_barge()
    w = np.array([0.06, 0.1])
    k = w ** 2 / G
    H = b.rao(w, [0.0, 90.0, 180.0])
    assert np.abs(H[:, 1, 3]) / k == pytest.approx([1, 1], rel=0.05)   # beam-sea roll
    assert np.abs(H[:, 2, 4]) / k == pytest.approx([1, 1], rel=0.05)   # head-sea pitch
    # signs from the wave surface itself: zeta = cos(wt - k y) for mu = 90, roll = d zeta / dy -> lead -90
    assert np.degrees(np.angle(H[0, 1, 3])) == pytest.approx(-90.0, abs=2.0)
    # head waves zeta = cos(wt + k x); bow-down pitch theta = -d zeta/dx -> lead -90; following +90
    assert np.degrees(np.angle(H[0, 2, 4])) == pytest.approx(-90.0, abs=2.0)
    assert np.degrees(np.angle(H[0, 0, 4])) == pytest.approx(90.0, abs=2.0)
    # surge follows the particle orbit: x = zeta_a e^{kz} sin(.) -> -i cos(mu)
    assert H[0, 2, 0] == pytest.approx(1j, abs=0.01)


def test_froude_krylov_long_wave_roll_moment_is_restoring_times_slope():
    b = default_barge()
    k = 1e-4
    F = b.froude_krylov([np.sqrt(k * G)], [90.0])[0, 0]
    assert F[3] == pytest.approx(-1j * k * b.restoring[3], rel=1e-3)
    assert F[2] == pytest.approx(b.restoring[2], rel=1e-3)


def test_equivalent_linear_damping_dissipates_the_same_energy():
    b1, b2, b3, w, amp = 1e6, 3e7, 2e6, 0.6, 0.1
    beq = equivalent_linear_damping(b1, b2, b3, w, amp)
    t = np.linspace(0, 2 * np.pi / w, 20001)
    v = -amp * w * np.sin(w * t)
    work_nonlin = np.trapezoid((b1 * v + b2 * np.abs(v) * v + b3 * v ** 3) * v, t)
    work_lin = np.trapezoid(beq * v * v, t)
    assert work_lin == pytest.approx(work_nonlin, rel=1e-6)


def test_bad_barge():
    with pytest.raises(LiftplanError, match="unstable"):
        BoxBarge(kg=12.0)
    with pytest.raises(LiftplanError, match="length"):
        BoxBarge(length=-1.0)


def test_natural_periods_against_the_bem_table():
    """Heave, roll and pitch periods of the analytic barge within 3 % of those Capytaine's BEM gives the same
    hull (the shipped table's metadata, models/data/default_barge_bem_rao.csv)."""
    from liftplan.models.seakeeping.bem import load_default_bem_table

    bem = load_default_bem_table().meta
    ours = default_barge().natural_periods()
    for dof in ("heave", "roll", "pitch"):
        assert ours[dof] == pytest.approx(float(bem[f"natural_period_{dof}_s"]), rel=0.03), dof


def test_pitch_end_correction_limits():
    """A circular plate: (16/45 rho a^5) / (4 pi/15 rho a^5) over (8/3 rho a^3) / (4 pi/3 rho a^3) = 2/3
    (Lamb); a long plate tends to strip theory (1)."""
    from liftplan.models.seakeeping.vessel import pitch_end_correction

    assert pitch_end_correction(1.0) == pytest.approx((16 / 45) / (4 * np.pi / 15) / (2 / np.pi), rel=1e-5)
    assert 0.9 < pitch_end_correction(4.44) < pitch_end_correction(10.0) < pitch_end_correction(100.0) < 1.0
