"""The analytic barge against Capytaine's BEM for the same barge, and the shipped BEM table.

The Capytaine tests need the optional extra ``liftplan[hydro]``; without it they are skipped."""
import numpy as np
import pytest

from liftplan.models.seakeeping.bem import capytaine_available, load_default_bem_table
from liftplan.models.seakeeping.vessel import default_barge
from liftplan.models.constants import STANDARD_GRAVITY

needs_capytaine = pytest.mark.skipif(not capytaine_available(),
                                     reason="capytaine not installed (pip install 'liftplan[hydro]')")
G = STANDARD_GRAVITY
OMEGA = np.array([0.08, 0.1, 0.3, 0.45, 0.55, 0.7, 0.85, 1.0, 1.2])


@pytest.fixture(scope="module")
def coarse_bem():
    from liftplan.models.seakeeping import bem
    barge = default_barge()
    body = bem.box_barge_body(barge, resolution=(20, 8, 3))        # coarse, for speed
    ds = bem.solve(body, barge, OMEGA, [0.0, 90.0, 180.0])
    return barge, ds, bem.rao_table_from_capytaine_dataset(ds)


@needs_capytaine
def test_natural_periods_agree(coarse_bem):
    from liftplan.models.seakeeping.bem import natural_periods
    barge, ds, _ = coarse_bem
    bem_t, ana_t = natural_periods(ds), barge.natural_periods()
    assert ana_t["heave"] == pytest.approx(bem_t["heave"], rel=0.05)
    assert ana_t["roll"] == pytest.approx(bem_t["roll"], rel=0.05)


@needs_capytaine
def test_long_wave_limits_and_converted_phases(coarse_bem):
    """Long waves: heave -> 1 with lead 0; beam-sea roll and head-sea pitch -> the wave slope k.
    The signs after the lag -> lead conversion are those of the wave surface itself: for
    zeta = cos(wt - k y) (mu = 90) the roll angle d zeta/dy leads by -90 deg; for head waves
    zeta = cos(wt + k x) the bow-down pitch -d zeta/dx leads by -90 deg, for following waves +90."""
    barge, _, t = coarse_bem
    k = t.omega[:2] ** 2 / G
    H = t.values[:2]
    assert np.abs(H[:, :, 2]) == pytest.approx(np.ones((2, 3)), rel=0.05)
    assert np.degrees(np.angle(H[:, :, 2])) == pytest.approx(np.zeros((2, 3)), abs=2.0)
    assert np.abs(H[:, 1, 3]) / k == pytest.approx([1.0, 1.0], rel=0.05)
    assert np.abs(H[:, 2, 4]) / k == pytest.approx([1.0, 1.0], rel=0.05)
    assert np.degrees(np.angle(H[0, 1, 3])) == pytest.approx(-90.0, abs=2.0)
    assert np.degrees(np.angle(H[0, 2, 4])) == pytest.approx(-90.0, abs=2.0)
    assert np.degrees(np.angle(H[0, 0, 4])) == pytest.approx(90.0, abs=2.0)
    # the analytic barge has the same signs over the whole low-frequency range
    A = barge.rao(t.omega[:5], [0.0, 90.0, 180.0])
    assert np.allclose(np.angle(A[:, :, 2]), np.angle(t.values[:5, :, 2]), atol=0.1)


@needs_capytaine
def test_capytaine_froude_krylov_conjugate_is_analytic_lead(coarse_bem):
    """Capytaine's own Froude-Krylov force (a lag, exp(-i w t)) conjugated equals the closed-form
    Froude-Krylov force of the box (a lead) - one check of the convention conversion independent of
    any motion solution."""
    from liftplan.models.seakeeping.rao import capytaine_to_lead
    barge, ds, _ = coarse_bem
    fk = ds.Froude_Krylov_force.transpose("omega", "wave_direction", "influenced_dof")
    fk = fk.sel(influenced_dof=["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]).values
    ana = barge.froude_krylov(OMEGA, [0.0, 90.0, 180.0])
    for j in (0, 2, 4):
        assert np.allclose(capytaine_to_lead(fk[..., j]), ana[..., j], rtol=0.03, atol=0.01 * np.abs(ana[..., j]).max())


def test_shipped_bem_table_reads_and_matches_the_barge():
    t = load_default_bem_table()
    assert "Capytaine" in t.meta["method"]
    barge = default_barge()
    ana = barge.natural_periods()
    assert float(t.meta["natural_period_heave_s"]) == pytest.approx(ana["heave"], rel=0.05)
    assert float(t.meta["natural_period_roll_s"]) == pytest.approx(ana["roll"], rel=0.05)
    low = t.interpolate([0.1], [0.0, 90.0, 180.0])[0]
    assert np.abs(low[:, 2]) == pytest.approx([1.0, 1.0, 1.0], rel=0.05)
    assert np.abs(low[1, 3]) == pytest.approx(0.1 ** 2 / G, rel=0.05)


@needs_capytaine
def test_capytaine_netcdf_import(coarse_bem, tmp_path):
    import capytaine as cpt

    from liftplan.models.seakeeping.bem import read_capytaine_netcdf
    _, ds, table = coarse_bem
    path = tmp_path / "barge.nc"
    cpt.export_dataset(str(path), ds, format="netcdf")
    back = read_capytaine_netcdf(path)
    assert np.allclose(back.values, table.values) and np.allclose(back.heading_deg, [0.0, 90.0, 180.0])
