"""Weather windows: the nautical -> mu conversion, a hand-made series with known windows and waiting times,
the limit's interpolation, bad hindcasts warned with counts, the NORA3 hindcast end to end, bad input."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from liftplan.models.errors import LiftplanError
from liftplan.models.seakeeping.rao import heading_to_mu
from liftplan.planner import operability as op
from liftplan.planner import windows as w
from liftplan.planner.cli import main

NORA3 = Path(__file__).resolve().parent.parent / "examples" / "data" / "nora3_north_sea_2022q4.csv"


# ---------------------------------------------------------------------------------------------------
# direction

@pytest.mark.parametrize("heading,dir_from,mu", [
    (0.0, 0.0, 180.0),      # bow north, waves from north: head seas
    (0.0, 180.0, 0.0),      # waves from astern: following
    (0.0, 90.0, 90.0),      # from the east = from starboard: travelling to port (Journee & Massie Fig. 6.1)
    (0.0, 270.0, 270.0),    # from port
    (90.0, 0.0, 270.0),     # bow east, waves from north = from port
    (45.0, 225.0, 0.0),     # from astern
    (350.0, 10.0, 160.0),   # bow-quartering from starboard
])
def test_nautical_coming_from_to_mu(heading, dir_from, mu):
    assert float(w.wave_direction_mu(dir_from, heading)) == pytest.approx(mu, abs=1e-12)


@given(st.floats(-360, 720), st.floats(-360, 720))
def test_mu_agrees_with_the_rao_reader_convention(dir_from, heading):
    """The RAO reader's 'head_clockwise' convention (coming from, clockwise from the bow) is the same
    relative angle: an independent statement of the one conversion."""
    mu = float(w.wave_direction_mu(dir_from, heading))
    ref = float(np.mod(heading_to_mu(dir_from - heading, "head_clockwise"), 360.0))
    assert 0.0 <= mu < 360.0
    assert min(abs(mu - ref), 360 - abs(mu - ref)) < 1e-9


# ---------------------------------------------------------------------------------------------------
# a hand-made series

# 24 hourly steps from 2022-01-31T10:00: operable at hours 2-5 (4 h), 7-8 (2 h), 15-20 (6 h)
OPERABLE_HOURS = {2, 3, 4, 5, 7, 8, 15, 16, 17, 18, 19, 20}
TP_GRID, MU_GRID = np.array([4.0, 12.0]), np.array([0.0, 90.0, 180.0, 270.0])
TABLE = np.full((2, 4), 2.0)             # Hs limit 2 m everywhere


def hand_series(tmp_path, rows=None, name="hand.csv"):
    t0 = np.datetime64("2022-01-31T10:00:00")
    if rows is None:
        rows = [(str(t0 + np.timedelta64(h, "h")) + "Z", 1.0 if h in OPERABLE_HOURS else 3.0, 8.0, 0.0)
                for h in range(24)]
    path = tmp_path / name
    with open(path, "w", newline="") as fh:
        fh.write("# hand-made\n")
        csv.writer(fh).writerows([("time", "hs_m", "tp_s", "dir_deg")] + list(rows))
    return path


def test_hand_made_windows_waits_and_months(tmp_path):
    hc = w.read_hindcast(hand_series(tmp_path))
    assert hc.warnings == [] and hc.step_s == 3600.0
    report, ok, _ = w.window_report(hc, TP_GRID, MU_GRID, TABLE, heading_deg=0.0, duration_h=3.0)
    assert [h for h in range(24) if ok[h]] == sorted(OPERABLE_HOURS)
    assert [(a, b, h) for a, b, h in report.windows] == [
        ("2022-01-31T12:00:00Z", "2022-01-31T16:00:00Z", 4.0), ("2022-02-01T01:00:00Z", "2022-02-01T07:00:00Z", 6.0)]
    # by hand: a 3 h lift may start at hours 2-3 or 15-18; from hour 0 wait 2 h, 1: 1, 2-3: 0, 4..14: 15 - h,
    # 15-18: 0, 19-23: no window before the record ends (5 starts)
    waits = [2, 1, 0, 0] + [15 - h for h in range(4, 15)] + [0, 0, 0, 0]
    assert report.censored_starts == 5
    assert report.mean_wait_h == pytest.approx(sum(waits) / len(waits))
    assert report.p90_wait_h == pytest.approx(np.quantile(waits, 0.9))
    # January: hours 0-13 (6 of 14 operable), February: hours 14-23 (6 of 10)
    assert report.monthly == {"2022-01": pytest.approx(6 / 14), "2022-02": pytest.approx(6 / 10)}
    assert report.operable_fraction == pytest.approx(12 / 24)


def test_alpha_scales_the_limit(tmp_path):
    hc = w.read_hindcast(hand_series(tmp_path))
    at_half = w.window_report(hc, TP_GRID, MU_GRID, TABLE, heading_deg=0.0, alpha=0.5)[0]
    assert at_half.operable_fraction == pytest.approx(12 / 24)          # 1.0 <= 0.5 * 2.0: on the limit holds
    below = w.window_report(hc, TP_GRID, MU_GRID, TABLE, heading_deg=0.0, alpha=0.49)[0]
    assert below.operable_fraction == 0.0 and below.windows == [] and below.censored_starts == 24
    assert json.loads(json.dumps(below.to_dict(), allow_nan=False))["mean_wait_h"] is None


def test_limit_interpolation_is_bilinear_periodic_and_never_extrapolates():
    tp, mu = np.array([6.0, 10.0]), np.array([0.0, 120.0, 240.0])
    table = np.array([[1.0, 2.0, 3.0], [3.0, 4.0, 5.0]])
    f = lambda t, m: float(w.interpolate_limit(tp, mu, table, t, m))   # noqa: E731
    assert f(8.0, 0.0) == pytest.approx(2.0)
    assert f(6.0, 60.0) == pytest.approx(1.5)
    assert f(8.0, 60.0) == pytest.approx(2.5)
    assert f(6.0, 300.0) == pytest.approx(2.0)          # between 240 (3) and 360 = 0 (1)
    assert f(6.0, -60.0) == pytest.approx(2.0)
    assert np.isnan(f(5.9, 0.0)) and np.isnan(f(10.1, 0.0))
    # an arc that does not go round: nothing beyond it
    assert np.isnan(float(w.interpolate_limit(tp, [0.0, 90.0], table[:, :2], 8.0, 180.0)))


# ---------------------------------------------------------------------------------------------------
# bad hindcasts: warned with counts, never silently

def test_gap_nan_unsorted_and_repeats_are_warned_with_counts(tmp_path):
    t0 = np.datetime64("2022-01-31T10:00:00")
    rows = [(str(t0 + np.timedelta64(h, "h")) + "Z", 1.0 if h in OPERABLE_HOURS else 3.0, 8.0, 0.0)
            for h in range(24)]
    del rows[16]                                   # a gap inside the 6 h window 15-20
    rows[3] = (rows[3][0], "nan", 8.0, 0.0)        # NaN inside the 4 h window 2-5
    rows[10] = (rows[10][0], "", 8.0, 0.0)
    rows[5], rows[6] = rows[6], rows[5]            # one pair out of order
    rows.append(rows[0])                           # a repeated time
    hc = w.read_hindcast(hand_series(tmp_path, rows))
    text = " | ".join(hc.warnings)
    assert "2 steps with a missing or NaN value" in text
    assert "times not sorted (2 steps go back in time)" in text
    assert "1 repeated times" in text
    assert "1 gaps in time (1 missing steps of 1 h)" in text
    report, ok, _ = w.window_report(hc, TP_GRID, MU_GRID, TABLE, heading_deg=0.0, duration_h=3.0)
    # the NaN splits 2-5 into 2 and 4-5, the gap splits 15-20 into 15 and 17-20: one window of 4 h is left
    assert [h for _, _, h in report.windows] == [4.0]
    assert report.windows[0][0] == "2022-02-01T03:00:00Z"


def test_cli_warns_on_stderr(tmp_path, capsys, operability_nc):
    rows = [("2022-01-01T00:00:00Z", 1.0, 8.0, 0.0), ("2022-01-01T02:00:00Z", 1.0, 8.0, 0.0),
            ("2022-01-01T01:00:00Z", "nan", 8.0, 0.0), ("2022-01-01T03:00:00Z", 1.0, 8.0, 0.0),
            ("2022-01-01T06:00:00Z", 1.0, 8.0, 0.0)]
    path = hand_series(tmp_path, rows)
    assert main(["windows", str(operability_nc), "--hindcast", str(path), "--best-heading", "--duration-h", "1"]) == 0
    err = capsys.readouterr().err
    assert "1 steps with a missing or NaN value" in err and "not sorted" in err and "1 gaps in time" in err


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from(list("0123456789,.:-TZ#\n ") + ["time", "hs_m", "tp_s", "dir_deg", "nan",
                                                                  "2022-10-01T0", "\n2022-10-0"]),
                max_size=120).map("".join))
def test_any_hindcast_text_reads_or_is_a_liftplan_error(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("h") / "h.csv"
    path.write_text("time,hs_m,tp_s,dir_deg\n" + text)
    try:
        hc = w.read_hindcast(path)
    except LiftplanError:
        return
    assert np.all(np.diff(hc.time.astype(np.int64)) > 0)
    assert np.all(~np.isfinite(hc.hs) | (hc.hs >= 0))


@pytest.mark.parametrize("text,what", [("", "no header"), ("time,hs_m,tp_s\n2022-01-01,1,2\n", "lacks dir_deg"),
                                      ("time,hs_m,tp_s,dir_deg\n", "no data rows"),
                                      ("time,hs_m,tp_s,dir_deg\nyesterday,1,8,0\n", "not ISO 8601"),
                                      ("time,hs_m,tp_s,dir_deg\n2022-01-01T00:00,one,8,0\n", "not a number"),
                                      ("time,hs_m,tp_s,dir_deg\n2022-01-01T00:00,1,8\n", "fields")])
def test_bad_hindcasts_exit_2_naming_the_file(tmp_path, capsys, operability_nc, text, what):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    assert main(["windows", str(operability_nc), "--hindcast", str(path), "--best-heading"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and what in err[0]


# ---------------------------------------------------------------------------------------------------
# operability results: real and not

@pytest.fixture(scope="module")
def operability_nc(tmp_path_factory):
    """A small real sweep (6 toppra cells) of the built-in lift, Tp 4-16 s so the NORA3 periods fall inside."""
    path = tmp_path_factory.mktemp("op") / "op.nc"
    op.sweep(None, op.Grid((1.0, 2.0), (4.0, 16.0), (0.0, 120.0, 240.0), (1000.0,)), path, workers=0)
    return path


def test_not_an_operability_result_exits_2(tmp_path, capsys):
    other = tmp_path / "other.nc"
    xr.Dataset({"x": ("t", [1.0, 2.0])}).to_netcdf(other, engine="scipy")
    text = tmp_path / "text.nc"
    text.write_text("hello")
    for path, what in ((other, "not an operability result"), (text, "not a NetCDF file"),
                       (tmp_path / "missing.nc", "no such file")):
        assert main(["windows", str(path), "--hindcast", str(NORA3), "--best-heading"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and what in err[0] and str(path) in err[0]


@pytest.mark.parametrize("args,key", [(["--alpha", "0"], "--alpha"), (["--alpha", "1.5"], "--alpha"),
                                      (["--duration-h", "-1"], "--duration-h"),
                                      (["--duration-h", "nan"], "--duration-h"),
                                      ([], "--vessel-heading-deg"), (["--load-kg", "5"], "--load-kg")])
def test_bad_window_options_exit_2(operability_nc, capsys, args, key):
    argv = ["windows", str(operability_nc), "--hindcast", str(NORA3)] + args + (["--best-heading"] if args else [])
    assert main(argv) == 2
    assert key in capsys.readouterr().err


def test_nora3_end_to_end(operability_nc, tmp_path, capsys):
    """The shipped NORA3 hindcast against the sweep: with the best heading every step whose Tp lies in the
    swept 4-16 s and whose Hs is at most the worst-case limit must be operable (an independent count from
    the CSV read here), and the share per month averages to the whole."""
    ds = op.read_dataset(operability_nc)
    lim = op.operational_limit(ds).isel(load_kg=0)
    floor = float(lim.min())                   # a lower bound of the limit at every (Tp, mu) of the sweep
    rows = [r for r in csv.reader(line for line in NORA3.read_text().splitlines() if not line.startswith("#"))][1:]
    hs = np.array([float(r[1]) for r in rows])
    tp = np.array([float(r[2]) for r in rows])
    at_least = int(np.sum((hs <= floor) & (tp >= 4.0) & (tp <= 16.0)))
    plot = tmp_path / "windows.png"
    assert main(["windows", str(operability_nc), "--hindcast", str(NORA3), "--best-heading", "--duration-h", "6",
                 "--plot", str(plot), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)["hindcast"]
    assert r["steps"] == 2208 and at_least > 0
    assert r["operable_fraction"] * 2208 >= at_least
    assert r["operable_fraction"] <= float(np.mean(hs <= float(lim.max())))
    days = {"2022-10": 31, "2022-11": 30, "2022-12": 31}
    assert sum(days[m] * s for m, s in r["operable_fraction_per_month"].items()) / 92 == pytest.approx(
        r["operable_fraction"])
    assert all(x["hours"] >= 6 for x in r["windows"]) and r["mean_wait_h"] <= r["p90_wait_h"] * 2
    assert plot.stat().st_size > 0
    # a fixed heading is never better than the best one
    assert main(["windows", str(operability_nc), "--hindcast", str(NORA3), "--vessel-heading-deg", "270",
                 "--json"]) == 0
    fixed = json.loads(capsys.readouterr().out)["hindcast"]
    assert fixed["operable_fraction"] <= r["operable_fraction"]


def test_scatter_long_term_operability(tmp_path):
    """Occurrences 10 at (Hs 1, Tp 6), 30 at (1, 10), 20 at (3, 6), 40 at (3, 10); a limit of 2 m at Tp 6
    and 4 m at Tp 10 in one direction, 0.5 m in the other: best 80 %, worst 0 %."""
    path = tmp_path / "scatter.csv"
    path.write_text("# made by hand\nhs_m,6,10\n1,10,30\n3,20,40\n")
    hs, tp, occ = w.read_scatter(path)
    table = np.array([[2.0, 0.5], [4.0, 0.5]])
    grid = (np.array([6.0, 10.0]), np.array([0.0, 180.0]), table)
    assert w.scatter_operability(hs, tp, occ, *grid, best_heading=True) == pytest.approx(0.8)
    assert w.scatter_operability(hs, tp, occ, *grid, best_heading=False) == 0.0
    assert w.scatter_operability(hs, tp, occ, *grid, best_heading=True, alpha=0.5) == pytest.approx(0.4)
    for bad in ("hs_m,6\n1,-1\n", "hs_m,6,10\n1,2\n", "hs_m\n", "hs_m,6\n1,x\n"):
        path.write_text(bad)
        with pytest.raises(LiftplanError):
            w.read_scatter(path)


@settings(max_examples=40, deadline=None)
@given(st.binary(max_size=400))
def test_any_file_as_operability_result_reads_or_is_a_liftplan_error(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("nc") / "x.nc"
    path.write_bytes(b"CDF\x02" + data if data[:1] == b"C" else data)
    with pytest.raises(LiftplanError):
        op.read_dataset(path)
