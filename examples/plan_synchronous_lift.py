"""Plan the paper's synchronous lift with toppra on the default crane and vessel, check it, compare the OCP.

    python examples/plan_synchronous_lift.py --out lift-out          # plan.json, report.md, plots, plan.html
    python examples/plan_synchronous_lift.py --quick --out /tmp/x    # a coarser path grid (for the tests)

The lift (planner/data/default_lift.toml): pick the rated load up with the sections out and the boom low,
retract the sections, then move boom and column together to the transport pose (Poletaykin & Kolesnikov
2016), in a moderate sea. toppra finds the fastest timing along that path under the cylinder force,
buckling, pump flow and joint speed limits with the sea's envelope; the plan is then checked with the exact
dynamics against the realised sea. Last, the same lift as an optimal control problem (free path, the
realised sea known in time), warm-started from the toppra plan: duration, pump energy, peak use side by side.
"""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from liftplan.planner.lift import compare_methods, plan_lift_toppra, read_lift
from liftplan.planner.check import check_plan, format_report
from liftplan.planner.planfile import report_markdown, write_plan
from liftplan.planner.html import export_html
from liftplan.planner.plots import write_plots
from liftplan.models.crane import write_atomic


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="coarser path grid (for the tests)")
    parser.add_argument("--out", default="lift-out", help="output folder")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    lift = read_lift()                                     # or read_lift("my_lift.toml")
    if args.quick:
        lift = dataclasses.replace(lift, gridpoints=60)
    planned = plan_lift_toppra(lift)
    if not planned.feasible:
        raise SystemExit(f"infeasible: {planned.message}")
    write_plan(out / "plan.json", planned.doc)
    write_atomic(out / "report.md", report_markdown(planned.doc, planned.check))
    print(f"lift time {planned.doc['duration_s']:.2f} s with toppra")

    # read the plan back, as any other tool would, and check it again (same numbers as planned.check)
    report = check_plan(out / "plan.json")
    print(format_report(report))
    print("PASS" if report.ok else "FAIL: " + ", ".join(r.name for r in report.failed))

    written = write_plots(out / "plan.json", out)
    export_html(out / "plan.json", out / "plan.html")
    print("wrote", ", ".join(str(p) for p in [out / "plan.json", out / "report.md", *written, out / "plan.html"]))

    # toppra against the OCP on the same lift (N intervals; fewer with --quick)
    both = compare_methods(lift, N=30 if args.quick else 100)
    for name in ("toppra", "ocp"):
        r = both[name]
        if r["feasible"]:
            print(f"{name:>6}: {r['duration_s']:.2f} s, pump energy {r['pump_energy_J'] / 1e3:.1f} kJ, "
                  f"peak cylinder force use {100 * r['peak_force_utilisation']:.1f} %")
        else:
            print(f"{name:>6}: {r['message']}")


if __name__ == "__main__":
    main()
