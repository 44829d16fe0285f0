"""Weather windows: a hindcast judged step by step against the operational limit of an operability sweep.

A hindcast is a time series (time, hs_m, tp_s, dir_deg); its direction is where the waves come FROM, in
nautical degrees (0 = from north, clockwise). With the vessel's heading (where the bow points, nautical
degrees) it becomes the wave direction mu of Journee & Massie ch. 6 (Fig. 6.1; 0 following waves,
90 waves travelling to port, 180 head seas) in `wave_direction_mu`, the one conversion. A step is
operable when Hs <= alpha * Hs_limit(Tp, mu) (the forecast-uncertainty factor of DNV-ST-N001, OP_WF =
alpha OP_LIM; alpha = 1: no allowance). A weather window is a run of operable steps of at least D hours;
the waiting time from a start is the time to the first moment from which D hours are operable.
"""
from __future__ import annotations

import csv
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from liftplan.models.errors import LiftplanError
from liftplan.models.files import json_text, read_text

MAX_ROWS = 2_000_000
MAX_DURATION_H = 24 * 366.0


def wave_direction_mu(dir_from_deg, vessel_heading_deg):
    """mu (deg, [0, 360)) of waves coming from `dir_from_deg` (nautical: 0 from north, clockwise) seen
    from a vessel heading `vessel_heading_deg` (nautical). The waves travel to dir_from + 180; mu is the
    angle from the bow (x) to that direction counter-clockwise seen from above (x forward, y to port, z up,
    Journee & Massie 6.2.1 and Fig. 6.1), nautical angles being clockwise: mu = H - (dir_from + 180)."""
    mu = np.mod(np.asarray(vessel_heading_deg, dtype=float) - np.asarray(dir_from_deg, dtype=float) - 180.0, 360.0)
    return np.where(mu >= 360.0, 0.0, mu)     # np.mod of a tiny negative gives 360.0


# ---------------------------------------------------------------------------------------------------
# The hindcast

@dataclass
class Hindcast:
    """Hourly (or any regular step) sea states; `warnings` say what was found wrong and how it was handled."""

    source: str
    time: np.ndarray           # datetime64[s], strictly increasing
    hs: np.ndarray             # m; NaN where the record has no value
    tp: np.ndarray             # s
    dir_from: np.ndarray       # deg, nautical, coming from
    step_s: float              # the regular step (the median of the differences)
    warnings: list[str] = field(default_factory=list)

    @property
    def valid(self) -> np.ndarray:
        return np.isfinite(self.hs) & np.isfinite(self.tp) & np.isfinite(self.dir_from)


def _float(text: str) -> float:
    text = text.strip()
    if text == "" or text.lower() in ("nan", "na", "null"):
        return math.nan
    return float(text)


def read_hindcast(path) -> Hindcast:
    """Read a hindcast CSV: '#' comment lines (source, licence), a header naming time, hs_m, tp_s and
    dir_deg (other columns ignored), one row per time step, times in ISO 8601 (UTC). Missing or NaN
    values, unsorted or repeated times and gaps are reported in `warnings` with their counts: NaN steps are
    not operable, times are sorted, repeats dropped, and a gap ends a window."""
    path = Path(path)
    file = str(path)
    lines = read_text(path, "hindcast").splitlines()
    body = [(n + 1, line) for n, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if not body:
        raise LiftplanError("no header and no rows", file=file, valid="a CSV with columns time,hs_m,tp_s,dir_deg")
    (hline, header), rows = body[0], body[1:]
    names = [h.strip() for h in next(csv.reader([header]))]
    need = ("time", "hs_m", "tp_s", "dir_deg")
    missing = [n for n in need if n not in names]
    if missing:
        raise LiftplanError(f"the header lacks {', '.join(missing)}", file=file, line=hline,
                            valid="columns time, hs_m, tp_s, dir_deg")
    if not rows:
        raise LiftplanError("no data rows", file=file)
    if len(rows) > MAX_ROWS:
        raise LiftplanError(f"{len(rows)} rows", file=file, valid=f"at most {MAX_ROWS}")
    col = {n: names.index(n) for n in need}
    times, values = [], []
    for (lineno, _), row in zip(rows, csv.reader([line for _, line in rows])):
        if len(row) < len(names):
            raise LiftplanError(f"{len(row)} fields, the header has {len(names)}", file=file, line=lineno)
        stamp = row[col["time"]].strip().rstrip("Z")
        try:
            t = np.datetime64(stamp, "s")
        except ValueError:
            raise LiftplanError(f"time '{row[col['time']]}' is not ISO 8601", file=file, line=lineno, key="time",
                                valid="e.g. 2022-10-01T00:00:00Z") from None
        if np.isnat(t):
            raise LiftplanError("time is missing", file=file, line=lineno, key="time")
        try:
            vals = [_float(row[col[k]]) for k in ("hs_m", "tp_s", "dir_deg")]
        except ValueError:
            raise LiftplanError("a value is not a number", file=file, line=lineno, key="hs_m/tp_s/dir_deg") from None
        times.append(t)
        values.append(vals)
    time_ = np.array(times, dtype="datetime64[s]")
    hs, tp, dirs = np.array(values, dtype=float).T
    notes: list[str] = []
    # out-of-range values are treated like missing ones, never as operable
    bad = np.isfinite(hs) & ((hs < 0) | (hs > 50)) | np.isfinite(tp) & ((tp <= 0) | (tp > 60)) \
        | np.isfinite(dirs) & ((dirs < -360) | (dirs > 720))
    if bad.any():
        notes.append(f"{int(bad.sum())} steps with values out of range (hs_m 0..50, tp_s 0..60, dir_deg "
                        f"-360..720) treated as missing")
        hs, tp, dirs = (np.where(bad, np.nan, x) for x in (hs, tp, dirs))
    nan = ~(np.isfinite(hs) & np.isfinite(tp) & np.isfinite(dirs))
    if nan.any():
        notes.append(f"{int(nan.sum())} steps with a missing or NaN value, judged not operable")
    backwards = int(np.sum(np.diff(time_.astype(np.int64)) < 0))
    if backwards:
        notes.append(f"times not sorted ({backwards} steps go back in time); sorted")
    order = np.argsort(time_, kind="stable")
    time_, hs, tp, dirs = time_[order], hs[order], tp[order], dirs[order]
    keep = np.concatenate([[True], np.diff(time_.astype(np.int64)) != 0])
    if not keep.all():
        notes.append(f"{int((~keep).sum())} repeated times; the first of each kept")
        time_, hs, tp, dirs = time_[keep], hs[keep], tp[keep], dirs[keep]
    if len(time_) < 2:
        raise LiftplanError("fewer than two distinct times", file=file, valid="a time series")
    dt = np.diff(time_.astype(np.int64)).astype(float)
    step = float(np.median(dt))
    gaps = dt > step * 1.5
    if gaps.any():
        lost = int(np.sum(np.round(dt[gaps] / step) - 1))
        notes.append(f"{int(gaps.sum())} gaps in time ({lost} missing steps of {step / 3600:g} h); a gap ends a "
                        f"window and is not counted as operable")
    irregular = ~gaps & (np.abs(dt - step) > 1e-6 * step)
    if irregular.any():
        notes.append(f"{int(irregular.sum())} steps differ from the regular step {step / 3600:g} h")
    return Hindcast(file, time_, hs, tp, dirs, step, notes)


# ---------------------------------------------------------------------------------------------------
# The limit at any (Tp, mu)

def limit_table(ds, load_kg: float | None = None):
    """(tp (n,), mu (m,), Hs limit (n, m)) of an operability result at one load."""
    from .operability import operational_limit

    lim = operational_limit(ds)
    loads = lim.load_kg.values
    if load_kg is None:
        if len(loads) != 1:
            raise LiftplanError(f"the operability result has {len(loads)} loads", key="--load-kg",
                                valid=", ".join(f"{x:g}" for x in loads))
        load_kg = float(loads[0])
    match = np.nonzero(np.isclose(loads, load_kg))[0]
    if not match.size:
        raise LiftplanError(f"no load {load_kg:g} kg in the operability result", key="--load-kg",
                            valid=", ".join(f"{x:g}" for x in loads))
    lim = lim.isel(load_kg=int(match[0])).transpose("tp_s", "wave_direction_deg")
    return lim.tp_s.values.astype(float), lim.wave_direction_deg.values.astype(float), lim.values.astype(float)


def interpolate_limit(tp_grid, mu_grid, table, tp, mu):
    """Hs limit at (tp, mu): bilinear, periodic in mu when the swept directions go round the circle (the
    gap from the last to the first plus 360 no wider than the widest step), NaN outside the swept Tp (or
    the swept arc): no extrapolation, so an unswept sea is never operable."""
    tp, mu = np.broadcast_arrays(np.asarray(tp, dtype=float), np.asarray(mu, dtype=float))
    mu_grid = np.mod(np.asarray(mu_grid, dtype=float), 360.0)
    order = np.argsort(mu_grid)
    mu_grid, table = mu_grid[order], np.asarray(table, dtype=float)[:, order]
    mu = np.mod(mu, 360.0)
    if len(mu_grid) > 1:
        steps = np.diff(mu_grid)
        if mu_grid[0] + 360.0 - mu_grid[-1] <= steps.max() + 1e-9:
            mu_grid = np.concatenate([mu_grid, [mu_grid[0] + 360.0]])
            table = np.concatenate([table, table[:, :1]], axis=1)
            mu = np.where(mu < mu_grid[0], mu + 360.0, mu)
    # per direction column, linear in Tp; then linear in mu
    def along(grid, x):
        if len(grid) == 1:
            i = np.zeros(x.shape, int)
            return i, i, np.zeros(x.shape), np.isclose(x, grid[0])
        i = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, len(grid) - 2)
        w = (x - grid[i]) / (grid[i + 1] - grid[i])
        inside = (x >= grid[0] - 1e-9) & (x <= grid[-1] + 1e-9)
        return i, i + 1, np.clip(w, 0.0, 1.0), inside

    i0, i1, wt, in_t = along(np.asarray(tp_grid, dtype=float), tp)
    j0, j1, wm, in_m = along(mu_grid, mu)
    v = ((1 - wt) * (1 - wm) * table[i0, j0] + wt * (1 - wm) * table[i1, j0]
         + (1 - wt) * wm * table[i0, j1] + wt * wm * table[i1, j1])
    return np.where(in_t & in_m, v, np.nan)


def operable_steps(hc: Hindcast, tp_grid, mu_grid, table, heading_deg: float | None = None, alpha: float = 1.0):
    """(operable (N,) bool, Hs limit used (N,)): heading None = the best heading the vessel can take at
    each step (the largest limit over the swept directions at that Tp)."""
    if heading_deg is None:
        with warnings.catch_warnings():     # all-NaN steps (outside the swept Tp) stay NaN: not operable
            warnings.simplefilter("ignore", RuntimeWarning)
            limit = np.nanmax(np.stack([interpolate_limit(tp_grid, mu_grid, table, hc.tp, np.full_like(hc.tp, m))
                                        for m in mu_grid]), axis=0)
    else:
        limit = interpolate_limit(tp_grid, mu_grid, table, hc.tp, wave_direction_mu(hc.dir_from, heading_deg))
    with np.errstate(invalid="ignore"):
        ok = hc.valid & np.isfinite(limit) & (hc.hs <= alpha * limit)
    return ok, limit


# ---------------------------------------------------------------------------------------------------
# Windows and waiting times

def runs(time_s, operable, step_s):
    """Runs of operable steps, each [start, end) in s: step i covers [t_i, t_i + step); a gap in time
    (a difference above 1.5 steps) ends a run."""
    t = np.asarray(time_s, dtype=float)
    ok = np.asarray(operable, dtype=bool)
    out, start = [], None
    for i in range(len(t)):
        joined = i > 0 and t[i] - t[i - 1] <= 1.5 * step_s
        if ok[i] and (start is None or not joined):
            if start is not None:
                out.append((start, t[i - 1] + step_s))
            start = t[i]
        elif not ok[i] and start is not None:
            out.append((start, t[i - 1] + step_s))
            start = None
    if start is not None:
        out.append((start, t[-1] + step_s))
    return out


def weather_windows(time_s, operable, step_s, duration_s):
    """The runs of at least `duration_s`."""
    return [(a, b) for a, b in runs(time_s, operable, step_s) if b - a >= duration_s - 1e-9]


def waiting_times(time_s, operable, step_s, duration_s):
    """From every step of the record as a random start: the time until the lift can start with
    `duration_s` operable ahead (0 inside a window with that much left). Returns (waits (M,), censored:
    the starts with no window before the record ends, left out of `waits`)."""
    t = np.asarray(time_s, dtype=float)
    wins = weather_windows(t, operable, step_s, duration_s)
    # a lift may start at any step time t0 in [a, b - D]; the next admissible start from t
    starts = np.array([a for a, _ in wins]) if wins else np.zeros(0)
    lasts = np.array([b - duration_s for _, b in wins]) if wins else np.zeros(0)
    waits, censored = [], 0
    for x in t:
        k = np.searchsorted(lasts, x - 1e-9)       # first window whose last start is not before x
        if k == len(wins):
            censored += 1
            continue
        waits.append(max(0.0, starts[k] - x))
    return np.array(waits), censored


def monthly_fraction(time_, operable) -> dict[str, float]:
    """Fraction of the record's steps operable per calendar month ("YYYY-MM"); missing steps count."""
    months = np.asarray(time_).astype("datetime64[M]").astype(str)
    out = {}
    for m in sorted(set(months)):
        sel = months == m
        out[str(m)] = float(np.mean(np.asarray(operable)[sel]))
    return out


@dataclass
class WindowReport:
    source: str
    heading: str
    alpha: float
    duration_h: float
    steps: int
    operable_fraction: float
    monthly: dict
    windows: list            # (start ISO, end ISO, hours)
    mean_wait_h: float
    p90_wait_h: float
    censored_starts: int
    outside_sweep: int
    warnings: list

    def to_dict(self) -> dict:
        return {"format": "liftplan.windows/1", "hindcast": self.source, "vessel_heading": self.heading,
                "alpha": self.alpha, "duration_h": self.duration_h, "steps": self.steps,
                "operable_fraction": self.operable_fraction, "operable_fraction_per_month": self.monthly,
                "windows": [{"start": a, "end": b, "hours": h} for a, b, h in self.windows],
                "mean_wait_h": _json_number(self.mean_wait_h), "p90_wait_h": _json_number(self.p90_wait_h),
                "starts_without_window": self.censored_starts, "steps_outside_sweep": self.outside_sweep,
                "warnings": self.warnings}


def _json_number(x: float) -> float | None:
    """None where there is no number (no window at all): JSON has no NaN."""
    return float(x) if math.isfinite(x) else None


def check_options(alpha: float, duration_h: float, heading_deg: float | None) -> None:
    if not (math.isfinite(alpha) and 0 < alpha <= 1.0):
        raise LiftplanError(f"--alpha {alpha}", key="--alpha", valid="0 < alpha <= 1 (DNV-ST-N001 alpha factor)")
    if not (math.isfinite(duration_h) and 0 < duration_h <= MAX_DURATION_H):
        raise LiftplanError(f"--duration-h {duration_h}", key="--duration-h", valid=f"0 < D <= {MAX_DURATION_H:g} h")
    if heading_deg is not None and not (math.isfinite(heading_deg) and -360 <= heading_deg <= 720):
        raise LiftplanError(f"--vessel-heading-deg {heading_deg}", key="--vessel-heading-deg", valid="-360 .. 720")


def window_report(hc: Hindcast, tp_grid, mu_grid, table, *, heading_deg: float | None = None, alpha: float = 1.0,
                  duration_h: float = 6.0):
    """Everything `liftplan windows` reports for one hindcast; also returns (operable, limit) per step."""
    check_options(alpha, duration_h, heading_deg)
    ok, limit = operable_steps(hc, tp_grid, mu_grid, table, heading_deg, alpha)
    t = (hc.time - hc.time[0]).astype(np.int64).astype(float)
    D = duration_h * 3600.0
    wins = weather_windows(t, ok, hc.step_s, D)
    waits, censored = waiting_times(t, ok, hc.step_s, D)
    outside = int(np.sum(hc.valid & ~np.isfinite(limit)))
    notes = list(hc.warnings)
    if outside:
        notes.append(f"{outside} steps lie outside the swept Tp (or directions) and are judged not operable")
    if censored:
        notes.append(f"{censored} starts have no window of {duration_h:g} h before the record ends; left out "
                        f"of the waiting times")
    iso = lambda s: str(hc.time[0] + np.timedelta64(int(round(s)), "s")) + "Z"   # noqa: E731
    return WindowReport(hc.source, "best" if heading_deg is None else f"{heading_deg:g}", alpha, duration_h, len(t),
                        float(np.mean(ok)), monthly_fraction(hc.time, ok),
                        [(iso(a), iso(b), (b - a) / 3600.0) for a, b in wins],
                        float(np.mean(waits) / 3600.0) if waits.size else math.nan,
                        float(np.quantile(waits, 0.9) / 3600.0) if waits.size else math.nan,
                        censored, outside, notes), ok, limit


# ---------------------------------------------------------------------------------------------------
# Scatter diagram

def read_scatter(path):
    """A scatter diagram CSV: '#' comments, a header `hs_m,<Tp 1>,<Tp 2>,...` (the first cell any label),
    then one row per Hs class: `<Hs>,<occurrences at Tp 1>,...` (counts or probabilities, >= 0)."""
    path = Path(path)
    file = str(path)
    lines = [line for line in read_text(path, "scatter diagram").splitlines()
             if line.strip() and not line.lstrip().startswith("#")]
    valid = "header hs_m,<Tp values (s)>, rows <Hs (m)>,<occurrences>"
    if len(lines) < 2 or len(lines) > 1000:
        raise LiftplanError(f"{max(len(lines) - 1, 0)} Hs rows", file=file, valid=valid + "; 1 .. 999 rows")
    rows = list(csv.reader(lines))
    try:
        tp = np.array([float(x) for x in rows[0][1:]])
        body = np.array([[float(x) for x in r] for r in rows[1:]])
    except ValueError:
        raise LiftplanError("a value is not a number", file=file, valid=valid) from None
    if body.ndim != 2 or body.shape[1] != len(tp) + 1 or not len(tp):
        raise LiftplanError("rows and header differ in length", file=file, valid=valid)
    hs, occ = body[:, 0], body[:, 1:]
    if not (np.all(np.isfinite(body)) and np.all(np.isfinite(tp)) and np.all(occ >= 0) and occ.sum() > 0
            and np.all(hs >= 0) and np.all(tp > 0)):
        raise LiftplanError("values must be finite, Hs >= 0, Tp > 0, occurrences >= 0 and not all 0", file=file,
                            valid=valid)
    return hs, tp, occ


def scatter_operability(hs, tp, occ, tp_grid, mu_grid, table, *, best_heading: bool, alpha: float = 1.0) -> float:
    """Long-term operability: the share of the occurrences with Hs <= alpha Hs_limit(Tp). A scatter
    diagram has no direction: the best swept direction with `best_heading`, else the worst."""
    per_mu = np.stack([interpolate_limit(tp_grid, mu_grid, table, tp, np.full(len(tp), m)) for m in mu_grid])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        lim = np.nanmax(per_mu, axis=0) if best_heading else np.min(per_mu, axis=0)   # min: NaN stays NaN
    lim = np.where(np.isfinite(lim), lim, -np.inf)
    ok = np.asarray(hs)[:, None] <= alpha * lim[None, :]
    return float(np.sum(occ * ok) / np.sum(occ))


# ---------------------------------------------------------------------------------------------------
# `liftplan windows`

def add_arguments(p) -> None:
    p.add_argument("operability", help="an operability result (NetCDF of `liftplan operability`)")
    p.add_argument("--hindcast", default=None, help="time series CSV: time, hs_m, tp_s, dir_deg (coming from, "
                   "nautical); none: only --scatter")
    p.add_argument("--scatter", default=None, help="scatter diagram CSV (Hs x Tp occurrences): long-term operability; "
                   "none: only --hindcast")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--vessel-heading-deg", type=float, default=None, help="the vessel's heading (nautical deg); none: --best-heading")
    g.add_argument("--best-heading", action="store_true", help="the best heading the vessel can take at each step")
    p.add_argument("--duration-h", type=float, default=6.0, help="the lift's window length D (h)")
    p.add_argument("--alpha", type=float, default=1.0, help="forecast-uncertainty factor: OP_WF = alpha OP_LIM")
    p.add_argument("--load-kg", type=float, default=None, help="the load (kg); none: the result's only load")
    p.add_argument("--plot", default=None, metavar="FILE", help="the hindcast with its windows shaded (PNG); none: no picture")
    p.add_argument("--json", action="store_true", help="machine-readable result")


def run_cli(args) -> int:
    import sys

    from .operability import read_dataset

    if args.hindcast is None and args.scatter is None:
        raise LiftplanError("nothing to judge", key="--hindcast/--scatter", valid="a hindcast CSV or a scatter CSV")
    if args.hindcast is not None and args.vessel_heading_deg is None and not args.best_heading:
        raise LiftplanError("a hindcast needs the vessel's heading", key="--vessel-heading-deg",
                            valid="--vessel-heading-deg H or --best-heading")
    check_options(args.alpha, args.duration_h, args.vessel_heading_deg)
    if args.plot is not None:
        import os

        parent = Path(args.plot).resolve().parent
        if not parent.is_dir() or not os.access(parent, os.W_OK):
            raise LiftplanError("cannot write here: the folder does not exist or is not writable",
                                file=str(args.plot), key="--plot")
    ds = read_dataset(args.operability)
    grid = limit_table(ds, args.load_kg)
    out: dict = {}
    if args.hindcast is not None:
        hc = read_hindcast(args.hindcast)
        report, ok, limit = window_report(hc, *grid, heading_deg=args.vessel_heading_deg, alpha=args.alpha,
                                          duration_h=args.duration_h)
        for note in report.warnings:
            print(f"liftplan: warning: {args.hindcast}: {note}", file=sys.stderr)
        out["hindcast"] = report.to_dict()
        if args.plot is not None:
            from .operability_plots import hindcast_windows

            t = (hc.time - hc.time[0]).astype(np.int64).astype(float)
            hindcast_windows(hc, ok, limit, weather_windows(t, ok, hc.step_s, args.duration_h * 3600.0), args.plot,
                             args.alpha)
    if args.scatter is not None:
        hs, tp, occ = read_scatter(args.scatter)
        out["scatter"] = {"file": str(args.scatter), "best_heading": bool(args.best_heading), "alpha": args.alpha,
                          "long_term_operability": scatter_operability(hs, tp, occ, *grid,
                                                                       best_heading=bool(args.best_heading),
                                                                       alpha=args.alpha)}
    if args.json:
        print(json_text(out))
        return 0
    if "hindcast" in out:
        r = out["hindcast"]
        print(f"{r['hindcast']}: {r['steps']} steps, heading {r['vessel_heading']}, alpha {r['alpha']:g}: operable "
              f"{100 * r['operable_fraction']:.1f} % of the time")
        for month, share in r["operable_fraction_per_month"].items():
            print(f"  {month}: {100 * share:5.1f} %")
        waits = (f"mean {r['mean_wait_h']:.1f} h, 90 % {r['p90_wait_h']:.1f} h" if r["mean_wait_h"] is not None
                 else "none (no window in the record)")
        print(f"  {len(r['windows'])} windows of at least {r['duration_h']:g} h; waiting time for the next from a "
              f"random start: {waits}")
        for w in r["windows"][:10]:
            print(f"    {w['start']} .. {w['end']}  ({w['hours']:g} h)")
        if len(r["windows"]) > 10:
            print(f"    ... {len(r['windows']) - 10} more (--json lists all)")
    if "scatter" in out:
        s = out["scatter"]
        print(f"{s['file']}: long-term operability {100 * s['long_term_operability']:.1f} % "
              f"({'best' if s['best_heading'] else 'worst'} swept direction, alpha {s['alpha']:g})")
    if args.plot is not None:
        print(f"wrote {args.plot}")
    return 0
