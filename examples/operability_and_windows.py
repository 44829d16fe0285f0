"""Operability of the default lift and its weather windows in the southern North Sea.

1. The lift (the paper's synchronous lift of 1000 kg, toppra, checked against the realised sea) is planned
   over a grid of sea states and wave directions on a Dask LocalCluster of 2 worker processes: the
   operational limit Hs per (Tp, wave direction).
2. The NORA3 hindcast of October-December 2022 (examples/data, MET Norway, CC BY 4.0) is judged hour by
   hour against that limit, the vessel taking the best heading: the operable share per month, the weather
   windows of 6 h and the waiting time for one.

    python examples/operability_and_windows.py [--quick] [--out FOLDER] [--workers N]

The sweep's cells are kept beside the result (operability.nc.cells.jsonl): run it again and only missing
cells are computed. The same from the command line:

    liftplan operability --hs 0.5:3:0.5 --tp 4:16:2 --wave-direction 0:330:30 -o operability.nc --plots .
    liftplan windows operability.nc --hindcast examples/data/nora3_north_sea_2022q4.csv --best-heading
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from liftplan.planner import operability as op
from liftplan.planner import windows as w
from liftplan.planner.operability_plots import hindcast_windows, operability_diagram, polar_limit

HINDCAST = Path(__file__).resolve().parent / "data" / "nora3_north_sea_2022q4.csv"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a small grid (24 cells)")
    parser.add_argument("--out", default="operability-example", help="output folder")
    parser.add_argument("--workers", type=int, default=2, help="Dask worker processes (0: serial)")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.quick:
        grid = op.Grid((1.0, 2.0), (4.0, 9.0, 16.0), (0.0, 90.0, 180.0, 270.0), (1000.0,))
    else:
        grid = op.Grid(op.parse_axis("0.5:3:0.5", "hs_m"), op.parse_axis("4:16:2", "tp_s"),
                       op.parse_axis("0:330:30", "wave_direction_deg"), (1000.0,))
    stats = op.SweepStats()
    ds = op.sweep(None, grid, out / "operability.nc", workers=args.workers, stats=stats)
    print(f"{stats.cells} cells, {stats.computed} computed, {stats.reused} reused, in {stats.seconds:.1f} s")
    lim = op.operational_limit(ds).isel(load_kg=0)
    print("operational limit Hs (m); rows Tp (s), columns wave direction mu (deg, 180 = head seas):")
    print("  Tp \\ mu " + "".join(f"{m:>6g}" for m in lim.wave_direction_deg.values))
    for tp in lim.tp_s.values:
        print(f"  {tp:>7g} " + "".join(f"{x:>6.2f}" for x in lim.sel(tp_s=tp).values))
    operability_diagram(ds, out / "operability.png")
    polar_limit(ds, out / "polar.png")

    hc = w.read_hindcast(HINDCAST)
    report, ok, judged = w.window_report(hc, w.limit_table(ds), heading_deg=None, alpha=1.0, duration_h=6.0)
    for note in report.warnings:
        print(f"note: {note}")
    print(f"NORA3 2022 Q4, best heading: operable {100 * report.operable_fraction:.1f} % of the time; "
          + ", ".join(f"{m} {100 * s:.0f} %" for m, s in report.monthly.items()))
    print(f"{len(report.windows)} weather windows of at least 6 h; waiting time for one from a random start: "
          f"mean {report.mean_wait_h:.0f} h, 90 % {report.p90_wait_h:.0f} h")
    t = (hc.time - hc.time[0]).astype(np.int64).astype(float)
    hindcast_windows(hc, ok, judged.limit, w.weather_windows(t, ok, hc.step_s, 6 * 3600.0), out / "windows.png",
                     report=report, state=judged.state)
    print(f"wrote operability.nc, operability.png, polar.png and windows.png in {out}")


if __name__ == "__main__":      # Dask's worker processes import this file: the guard keeps them from running it
    main()
