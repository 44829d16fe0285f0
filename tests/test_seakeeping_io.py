"""RAO and spectrum files: round trips, other programs' conventions, bad input named by file and line."""
import numpy as np
import pytest

from liftplan.models.errors import LiftplanError
from liftplan.models.seakeeping import io
from liftplan.models.seakeeping.rao import DOFS
from liftplan.models.seakeeping.vessel import default_barge


@pytest.fixture(scope="module")
def table():
    return default_barge().rao_table(np.linspace(0.1, 2.0, 12), np.arange(0.0, 360.0, 45.0))


def test_csv_round_trip_and_header(table, tmp_path):
    path = io.write_rao_csv(table, tmp_path / "rao.csv")
    text = path.read_text()
    assert "# phase_convention: lead" in text and "rad/m" in text and "# heading_convention: mu" in text
    back = io.read_rao_csv(path)
    assert np.allclose(back.values, table.values, rtol=1e-6, atol=1e-9)
    assert np.allclose(back.omega, table.omega) and np.allclose(back.heading_deg, table.heading_deg)
    assert back.meta["natural_period_roll_s"] == table.meta["natural_period_roll_s"]


def _write_lag_period_deg(table, path):
    """The same RAOs written by hand in another convention: periods, lags in degrees, headings as
    the direction waves come from (0 = head seas, towards port), rotations in deg/m."""
    lines = ["# phase_convention: lag", "# heading_convention: head", "# rotation_units: deg/m",
             "period_s,heading_deg,dof,amplitude,phase_deg"]
    for j, dof in enumerate(DOFS):
        for h, mu in enumerate(table.heading_deg):
            for i in range(table.omega.size - 1, -1, -1):        # decreasing frequency = increasing period
                v = table.values[i, h, j]
                amp = abs(v) * (180 / np.pi if j >= 3 else 1.0)
                lines.append(f"{2 * np.pi / table.omega[i]:.12g},{(mu - 180) % 360:.12g},{dof},{amp:.12g},"
                             f"{-np.degrees(np.angle(v)):.12g}")
    path.write_text("\n".join(lines) + "\n")
    return lines


def test_other_conventions_read_back_to_the_same_raos(table, tmp_path):
    p = tmp_path / "lag.csv"
    _write_lag_period_deg(table, p)
    back = io.read_rao_csv(p)
    assert np.allclose(back.omega, table.omega)
    assert np.allclose(back.values, table.values, rtol=1e-9, atol=1e-12)


def _bad(tmp_path, table, edit):
    p = tmp_path / "bad.csv"
    lines = _write_lag_period_deg(table, p)
    lines = edit(lines)
    p.write_text("\n".join(lines) + "\n")
    return p


def test_bad_files_name_file_and_line(table, tmp_path):
    def nan_row(lines):
        parts = lines[10].split(",")
        parts[3] = "nan"
        lines[10] = ",".join(parts)
        return lines
    p = _bad(tmp_path, table, nan_row)
    with pytest.raises(LiftplanError, match=r"bad.csv:11: key 'amplitude'"):
        io.read_rao_csv(p)

    p = _bad(tmp_path, table, lambda ls: [ls[0], ls[1], ls[2], ls[3].replace(",amplitude", ",amp")] + ls[4:])
    with pytest.raises(LiftplanError, match="missing column"):
        io.read_rao_csv(p)

    p = _bad(tmp_path, table, lambda ls: ["# phase_convention: backwards"] + ls[1:])
    with pytest.raises(LiftplanError, match="unknown phase convention"):
        io.read_rao_csv(p)

    p = _bad(tmp_path, table, lambda ls: ["# heading_convention: compass"] + [ls[0]] + ls[2:])
    with pytest.raises(LiftplanError, match="unknown heading convention"):
        io.read_rao_csv(p)

    p = _bad(tmp_path, table, lambda ls: ls[1:])
    with pytest.raises(LiftplanError, match="phase_convention"):
        io.read_rao_csv(p)

    def swap(ls):
        ls[5], ls[6] = ls[6], ls[5]
        return ls
    p = _bad(tmp_path, table, swap)
    with pytest.raises(LiftplanError, match=r"bad.csv:7: .*not monotonic"):
        io.read_rao_csv(p)

    p = _bad(tmp_path, table, lambda ls: ls[:-1])
    with pytest.raises(LiftplanError, match="full grid"):
        io.read_rao_csv(p)

    p = _bad(tmp_path, table, lambda ls: ls[:20] + [ls[20].replace(",heave,", ",bob,").replace(",surge,", ",bob,")]
             + ls[21:])
    with pytest.raises(LiftplanError, match=r"bad.csv:21: key 'dof'"):
        io.read_rao_csv(p)
