"""The `liftplan` command.

Every sub-command turns a user mistake (`LiftplanError`) into one line on
stderr and exit status 2, without a traceback.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import textwrap

from liftplan.models.errors import LiftplanError


def _print_json(obj) -> None:
    """Strict JSON on stdout: non-finite numbers are null (models.files.json_text)."""
    from liftplan.models.files import json_text

    print(json_text(obj))


def _format_info(s: dict) -> str:
    deg = 180 / math.pi
    lines = [f"crane {s['name']}  ({s['source']})",
             f"  total mass {s['total_mass']:.0f} kg"
             + (f", rated load {s['rated_load']:.0f} kg" if "rated_load" in s else "")
             + f", reach {s['reach']:.2f} m, highest point C {s['max_height_of_C']:.2f} m"]
    if "system" in s:
        sy = s["system"]
        lines.append(f"  system {sy['pressure'] / 1e5:.0f} bar, pump {sy['pump_flow'] * 6e4:.0f} l/min, "
                     f"cylinder efficiency {sy['cylinder_efficiency']:.2f}, slew torque {sy['slew_torque'] / 1e3:.1f} kNm")
    lines.append("  joints:")
    for j in s["joints"]:
        if j["type"] == "prismatic":
            lim = f"{j['lower'] * 1e3:8.0f} .. {j['upper'] * 1e3:6.0f} mm   speed {j['velocity_limit']:.2f} m/s"
        else:
            lim = (f"{j['lower'] * deg:8.1f} .. {j['upper'] * deg:6.1f} deg  speed {j['velocity_limit'] * deg:.1f} deg/s"
                   if math.isfinite(j["lower"]) else "  unbounded")
        lines.append(f"    {j['name']:<14} {j['type']:<9} {lim}")
    lines.append("  cylinders:")
    for c in s["cylinders"]:
        if "bore" not in c:
            lines.append(f"    {c['name']:<18} drives {c['joint']} (geometry only: no hydraulic data)")
            continue
        line = (f"    {c['name']:<18} drives {c['joint']:<11} {c['bore'] * 1e3:.0f}/{c['rod'] * 1e3:.0f} mm, "
                f"stroke {c['stroke'] * 1e3:.0f} mm, push {c['push_capacity'] / 1e3:.1f} kN, "
                f"pull {c['pull_capacity'] / 1e3:.1f} kN")
        if "extend_speed_at_pump_flow" in c:
            line += (f", at full pump flow {c['extend_speed_at_pump_flow']:.3f} m/s out, "
                     f"{c['retract_speed_at_pump_flow']:.3f} m/s in")
        lines.append(line)
    return "\n".join(lines)


def cmd_info(args) -> int:
    from liftplan.models.crane import crane_summary, load_crane

    summary = crane_summary(load_crane(args.crane))
    if args.json:
        _print_json(info_json(summary))
    else:
        print(_format_info(summary))
    return 0


# `info --json`: the unit in every key's name (as plan.json has it); a joint's limits are in its own `unit`
INFO_KEYS = {"reach": "reach_m", "max_height_of_C": "max_height_of_C_m", "total_mass": "total_mass_kg",
             "rated_load": "rated_load_kg", "pressure": "pressure_Pa", "pump_flow": "pump_flow_m3s",
             "slew_torque": "slew_torque_Nm", "bore": "bore_m", "rod": "rod_m", "retracted_length": "retracted_length_m",
             "stroke": "stroke_m", "push_capacity": "push_capacity_N", "pull_capacity": "pull_capacity_N",
             "extend_speed_at_pump_flow": "extend_speed_at_pump_flow_m_s",
             "retract_speed_at_pump_flow": "retract_speed_at_pump_flow_m_s"}
INFO_UNITS = {"joints.lower, joints.upper": "joints.unit: rad (revolute) or m (prismatic)",
              "joints.velocity_limit": "joints.unit per s", "joints.effort_limit": "N m (revolute) or N (prismatic)",
              "keys without a unit": "the older names of the keys with one, in the same SI unit (kept for readers)"}


def info_json(summary: dict) -> dict:
    """`crane_summary` with the unit in each key (`bore_m`, `push_capacity_N`, `pressure_Pa`) and each joint's
    `unit`; the joints' limits, whose unit depends on the joint, explained in a `units` block. The older keys
    without a unit (`bore`, `reach`, ...) stay beside them (tests/test_crane.py and scripts read them)."""
    def renamed(d: dict) -> dict:
        return {**d, **{INFO_KEYS[k]: v for k, v in d.items() if k in INFO_KEYS}}

    out = renamed(summary)
    out["joints"] = [{**j, "unit": "m" if j["type"] == "prismatic" else "rad"} for j in summary["joints"]]
    out["cylinders"] = [renamed(c) for c in summary["cylinders"]]
    if "system" in summary:
        out["system"] = renamed(summary["system"])
    return {**out, "units": INFO_UNITS}


def cmd_urdf(args) -> int:
    from liftplan.models.crane import generate_urdf

    out = generate_urdf(args.crane, args.output)
    print(f"wrote {out}")
    return 0


MAX_BENCH_REPEATS = 1000
MAX_DURATION_S = 3600.0      # --duration of an OCP lift (its sea record is three times as long)
OCP_NODES, OCP_NODES_MIN, OCP_NODES_MAX = 100, 10, 2000     # --nodes: the OCP's intervals


def cmd_bench(args) -> int:
    from liftplan.planner.bench import run

    if not 1 <= args.repeats <= MAX_BENCH_REPEATS:
        raise LiftplanError(f"--repeats {args.repeats}", key="--repeats", valid=f"1 .. {MAX_BENCH_REPEATS}")
    figures = run(args.area, repeats=args.repeats, quick=args.quick)
    if args.json:
        from liftplan.models.files import json_text

        print(json_text(figures, indent=None))
    else:
        width = max(map(len, figures))
        for key, value in figures.items():
            print(f"{key:<{width}}  {value:.6g}")
    return 0


def _writable_folder(folder):
    """The output folder, created if needed; checked before any work starts."""
    import os
    from pathlib import Path

    out = Path(folder)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise LiftplanError(f"cannot create the output folder: {err.strerror}", file=str(out)) from None
    if not os.access(out, os.W_OK):
        raise LiftplanError("the output folder is not writable", file=str(out))
    return out


def _writable_file(path) -> None:
    import os
    from pathlib import Path

    parent = Path(path).resolve().parent
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise LiftplanError("cannot write here: the folder does not exist or is not writable", file=str(path))


def _plan_summary(planned) -> str:
    from liftplan.planner.planfile import limit_shares

    doc, check = planned.doc, planned.check
    shares = limit_shares(doc["limits_active"])
    shown = [(name, share) for name, share in shares.items() if share >= 0.01][:3]
    limiting = ", ".join(f"{name} {100 * share:.0f} % of the time" for name, share in shown) or "none"
    lines = [f"lift time {doc['duration_s']:.2f} s ({doc['method']}); limited by: {limiting}"]
    executable = doc.get("executable")
    if executable:
        first = executable["first_stage"]
        lines.append(f"the executable plan (jerk-limited, every force rate within the oil column's bounds), made from "
                     f"the {first['method']} plan of {first['duration_s']:.2f} s: the check and the verdict are this "
                     "plan's")
    shaping = doc.get("shaping")
    if shaping:
        shaper = shaping["segments"][0]["shaper"]
        lines.append(f"input-shaped ({shaping['type'].upper()} at the load's pendulum period {shaper['period_s']:.3f} s, "
                     f"damping ratio {shaper['damping_ratio']:.3f}): {shaping['added_s']:.2f} s longer than the toppra "
                     f"plan it shapes ({shaping['toppra_duration_s']:.2f} s)")
    for seg in doc.get("segments", []):
        lines.append(f"  {seg['name']}: {seg['t_start_s']:.2f} .. {seg['t_end_s']:.2f} s")
    if check.swing is not None:
        residual = check.swing.summary()["residual"]["angle_max_rad"]
        lines.append(f"residual swing after set-down: {math.degrees(residual):.2f} deg"
                     + (f" (the unshaped plan's: {math.degrees(shaping['unshaped_plan']['residual_swing_rad']):.2f} deg)"
                        if shaping and "residual_swing_rad" in shaping["unshaped_plan"] else ""))
    worst = check.worst
    lines.append(f"check with the exact dynamics{' and the realised sea' if doc['base_motion'] else ''}: "
                 f"{'PASS' if check.ok else 'FAIL'}; most utilised {worst.name} at {100 * worst.utilisation_max:.1f} %"
                 f" (t = {worst.t:.2f} s)")
    return "\n".join(lines)


def _plan_and_write(lift, method: str, out_plan, out_report=None, objective: str = "time",
                    duration: float | None = None, nodes: int = OCP_NODES,
                    verify_seed: int | None = None, executable: bool = False,
                    shaping: str = "none") -> tuple[int, object, object]:
    """Plan, write plan.json (and report.md); with `verify_seed` the plan's Monte Carlo demonstration too
    (`planner.lift.verify_plan`), in the report and in the exit status; `executable`: the executable plan made from it
    (`planner.lift.plan_lift_executable`); `shaping`: toppra's plan input-shaped (`planner.lift.plan_lift_shaped`):
    (status, planned, Monte Carlo report or None)."""
    from liftplan.planner.lift import (check_shaping, check_shaping_method, plan_lift_executable, plan_lift_ocp,
                                       plan_lift_shaped, plan_lift_toppra, verify_plan)
    from liftplan.planner.planfile import report_markdown, write_plan

    check_shaping(lift.crane, shaping, lift.source, "--shaping")
    check_shaping_method(lift, method, executable, shaping, "--shaping")

    if executable and objective != "time":
        raise LiftplanError(f"the executable plan is of minimum time, not '{objective}'", key="--objective",
                            valid="time with --executable (or the lift file's executable = true)")

    if method == "toppra":
        if objective != "time":
            raise LiftplanError(f"toppra plans for minimum time only, not '{objective}'", key="--objective",
                                valid="time (or --method ocp)")
        planned = plan_lift_toppra(lift) if shaping == "none" else plan_lift_shaped(lift, shaping)
    elif method == "ocp":
        planned = plan_lift_ocp(lift, objective, duration, N=nodes)
    else:
        raise LiftplanError(f"unknown planning method '{method}'", key="--method", valid="toppra, ocp")
    if executable:
        _raise_if_interrupted()
        planned = plan_lift_executable(lift, planned)
    _raise_if_interrupted()
    _note_solve_time(planned)
    if not planned.feasible:
        return 1, planned, None
    verified = verify_plan(lift, planned, verify_seed) if verify_seed is not None else None
    _raise_if_interrupted()
    write_plan(out_plan, planned.doc)
    if out_report is not None:
        from liftplan.models.crane import write_atomic

        write_atomic(out_report, report_markdown(planned.doc, planned.check, demonstration=(
            verified.demonstration_text() if verified is not None else None)))
    ok = planned.ok and (verified is None or verified.passed)
    return (0 if ok else 1), planned, verified


def _note_solve_time(planned) -> None:
    """The planner's wall time: a fact of this run, so on stderr (and in --json), never in plan.json."""
    from liftplan.planner.progress import enabled

    if planned.solve_time_s is not None and enabled():
        print(f"liftplan: {planned.doc['method']} solved in {planned.solve_time_s:.2f} s", file=sys.stderr)


def cmd_plan(args) -> int:
    from liftplan.planner.lift import read_lift, residual_swing
    from liftplan.planner.planfile import limit_shares

    if args.print_lift:
        from liftplan.planner.lift import default_lift_file

        print(default_lift_file().read_text(encoding="utf-8"), end="")
        return 0
    _writable_file(args.output)
    lift = read_lift(args.lift)
    if args.start_time is not None:
        if lift.sea is None:
            raise LiftplanError("--start-time needs a sea state in the lift file", key="--start-time")
        from liftplan.planner.sea import check_start_time

        start = check_start_time(args.start_time, key="--start-time")
        lift = dataclasses.replace(lift, sea=dataclasses.replace(lift.sea, start_time=start))
    if args.duration is not None and not (math.isfinite(args.duration) and 0 < args.duration <= MAX_DURATION_S):
        raise LiftplanError(f"--duration {args.duration:g}", key="--duration", valid=f"0 < s <= {MAX_DURATION_S:g}")
    if not OCP_NODES_MIN <= args.nodes <= OCP_NODES_MAX:
        raise LiftplanError(f"--nodes {args.nodes}", key="--nodes", valid=f"{OCP_NODES_MIN} to {OCP_NODES_MAX} intervals")
    status, planned, verified = _plan_and_write(lift, args.method, args.output, args.report, args.objective,
                                                args.duration, args.nodes, args.seed if args.verify else None,
                                                executable=args.executable or lift.executable,
                                                shaping=lift.shaping if args.shaping is None else args.shaping)
    if not planned.feasible:
        # every exceeded limit (planner.infeasibility): JSON on stdout with --json, else text on stderr
        report = getattr(planned.result, "infeasibility", None)
        if args.json:
            _print_json(report.to_dict() if report is not None else
                        {"feasible": False, "method": args.method, "summary": planned.result.message, "exceeded": []})
        else:
            print(report.text() if report is not None else f"infeasible lift: {planned.result.message}",
                  file=sys.stderr)
    else:
        if args.json:
            executable = planned.doc.get("executable")
            _print_json({"plan": str(args.output), "duration_s": planned.doc["duration_s"], "ok": planned.ok,
                         "solve_time_s": planned.solve_time_s, "executable": bool(executable),
                         "first_stage_duration_s": executable["first_stage"]["duration_s"] if executable else None,
                         "limits_active_share": limit_shares(planned.doc["limits_active"]),
                         "shaping": planned.doc.get("shaping", {}).get("type", "none"),
                         "residual_swing_rad": residual_swing(planned.check),
                         "worst": planned.check.worst.to_dict(),
                         "monte_carlo": None if verified is None else _verification(verified)})
        else:
            print(_plan_summary(planned))
            if verified is not None:
                print(f"Monte Carlo: {verified.demonstration_text()}")
            print(f"wrote {args.output}" + (f" and {args.report}" if args.report else ""))
    return status


def _verification(report) -> dict:
    """--json's `monte_carlo` of a verified plan: the verdict and its numbers (`MonteCarloReport.to_dict`)."""
    full = report.to_dict()
    return {k: full[k] for k in ("verdict", "windows", "exceeded", "exceeded_fraction", "exceeded_fraction_95ci",
                                 "probability", "records")}


def cmd_compare(args) -> int:
    from liftplan.planner.lift import compare_methods, read_lift

    lift = read_lift(args.lift)
    executable = args.executable or lift.executable
    shaping = lift.shaping if args.shaping is None else args.shaping
    if shaping != "none":
        from liftplan.planner.lift import check_shaping, check_shaping_method

        check_shaping(lift.crane, shaping, lift.source, "--shaping")
        check_shaping_method(lift, "toppra", executable, shaping, "--shaping")
    result = compare_methods(lift, verify_seed=args.seed if args.verify else None, executable=executable,
                             shaping=shaping)
    _raise_if_interrupted()
    if args.json:
        _print_json({k: ({n: x for n, x in v.items() if n != "monte_carlo_text"} if isinstance(v, dict) else v)
                     for k, v in result.items()})
    else:
        names = [n for n in ("toppra", "toppra_shaped", "ocp") if n in result]
        hanging = lift.crane.hanging is not None
        labels = {n: f"{n} ({result[n]['shaping']})" if result[n].get("shaping") else n for n in names}
        width = max(len(x) for x in labels.values())
        print(f"{'method':<{width}} {'duration (s)':>12} {'pump energy (kJ)':>17} {'peak force use':>15}"
              + (f" {'residual swing (deg)':>21}" if hanging else "") + "  check")
        for name in names:
            r = result[name]
            label = labels[name]
            if not r["feasible"]:
                print(f"{name:<{width}} infeasible: {r['message']}")
                continue
            swing = r.get("residual_swing_rad")
            print(f"{label:<{width}} {r['duration_s']:>12.2f} {r['pump_energy_J'] / 1e3:>17.1f} "
                  f"{100 * r['peak_force_utilisation']:>14.1f}%"
                  + (f" {math.degrees(swing):>21.2f}" if hanging and swing is not None else "")
                  + f"  {'PASS' if r['check_ok'] else 'FAIL'}"
                  + (f"  (executable; its first stage {r['first_stage_duration_s']:.2f} s)" if executable else "")
                  + (f"  Monte Carlo: {r['monte_carlo_text']}" if "monte_carlo_text" in r else ""))
        if "ocp_saves_s" in result:
            print(f"the OCP saves {result['ocp_saves_s']:.2f} s over toppra's plan")
    compared = [k for k in ("toppra", "toppra_shaped", "ocp") if k in result]
    ok = all(result[k]["feasible"] for k in compared)
    if args.verify:
        ok = ok and all(result[k].get("monte_carlo", {}).get("passed", True) for k in compared)
    return 0 if ok else 1


def cmd_sea(args) -> int:
    from liftplan.models.seakeeping.report import format_sea_report, sea_report
    from liftplan.planner.sea import MAX_PEDESTAL_MM, SEA_RANGES, check_pedestal_mm

    if args.pedestal_mm is not None:
        if not all(math.isfinite(x) and abs(x) <= MAX_PEDESTAL_MM for x in args.pedestal_mm):
            raise LiftplanError(f"--pedestal-mm {args.pedestal_mm}", key="--pedestal-mm",
                                valid=f"|x|, |y|, |z| <= {MAX_PEDESTAL_MM:g} mm")
        check_pedestal_mm(args.pedestal_mm, None, "--pedestal-mm")
        args.pedestal = [1e-3 * x for x in args.pedestal_mm]
    elif args.pedestal is not None:
        print("liftplan: note: --pedestal (metres) is deprecated: use --pedestal-mm X Y Z (millimetres, as "
              "pedestal_mm in lift files)", file=sys.stderr)
    _sea_defaults(args)
    if not (args.hs > 0 and args.tp > 0):
        raise LiftplanError(f"Hs = {args.hs} m, Tp = {args.tp} s", key="--hs/--tp", valid="both > 0")
    for option, value, key in (("--hs", args.hs, "hs_m"), ("--tp", args.tp, "tp_s"), ("--gamma", args.gamma, "gamma"),
                               ("--heading", args.heading, "heading_deg"), ("--speed", args.speed, "speed_m_s")):
        lo, hi = SEA_RANGES[key]
        if not (math.isfinite(value) and lo <= value <= hi):
            raise LiftplanError(f"{option} {value:g}", key=option, valid=f"{lo:g} .. {hi:g}")
    if not all(math.isfinite(x) and abs(x) <= 1000.0 for x in args.pedestal):
        raise LiftplanError(f"--pedestal {args.pedestal}", key="--pedestal", valid="|x|, |y|, |z| <= 1000 m")
    if args.plot:
        _writable_file(args.plot)
    report = sea_report(args.hs, args.tp, args.gamma, args.heading, args.speed, tuple(args.pedestal),
                        vessel=args.vessel)
    if args.plot:
        from liftplan.planner.plots import write_sea_plot

        write_sea_plot(args.plot, args.hs, args.tp, args.gamma, args.heading, args.speed, tuple(args.pedestal),
                       vessel=args.vessel)
        print(f"wrote {args.plot}", file=sys.stderr if args.json else sys.stdout)
    _print_json(report) if args.json else print(format_sea_report(report))
    return 0


def _sea_defaults(args) -> None:
    """Options of `liftplan sea` not given take the built-in lift's sea state (the demo's)."""
    from liftplan.planner.lift import read_lift

    sea = read_lift().sea
    given = {"hs": sea.hs, "tp": sea.tp, "gamma": sea.gamma, "heading": math.degrees(sea.heading),
             "speed": sea.speed, "pedestal": list(sea.pedestal), "vessel": sea.vessel}
    for key, value in given.items():
        if getattr(args, key) is None:
            setattr(args, key, value)


def cmd_demo(args) -> int:
    """The default job: the paper's synchronous lift of the rated load on the default crane and vessel in a
    moderate sea, planned with toppra; plan.json and report.md in the output folder."""
    from liftplan.models.crane import crane_summary
    from liftplan.planner.lift import read_lift

    out = _writable_folder(args.out)
    lift = read_lift()
    print(_format_info(crane_summary(lift.crane)))
    sea = lift.sea
    print(f"default lift: {lift.load:.0f} kg, sections in, then boom and column together; sea Hs {sea.hs:g} m, "
          f"Tp {sea.tp:g} s, wave direction {math.degrees(sea.heading):.0f} deg (180 = head seas)")
    status, planned, _ = _plan_and_write(lift, "toppra", out / "plan.json", out / "report.md")
    if planned.feasible:
        print(_plan_summary(planned))
        print(f"wrote {out / 'plan.json'} and {out / 'report.md'}")
        from liftplan.planner.progress import step
        from liftplan.planner.html import export_html
        from liftplan.planner.plots import write_plots

        with step("demo: drawing the plots and plan.html"):
            plots = write_plots(out / "plan.json", out)
            export_html(out / "plan.json", out / "plan.html")
        print(f"wrote {', '.join(p.name for p in plots)} and plan.html (open it in a browser) in {out}")
    return status


def cmd_view(args) -> int:
    """`liftplan view PLAN.json [--html FILE | --open]`: the animated meshcat scene of a plan, as a
    self-contained HTML file or on a live meshcat server."""
    from liftplan.planner.planfile import read_plan
    from liftplan.planner.html import export_html, serve

    if args.html:
        _writable_file(args.html)
    plan = read_plan(args.plan)
    if args.html:
        export_html(plan, args.html)
        print(f"wrote {args.html}")
        return 0
    serve(plan, open_browser=args.open)
    return 0


def cmd_export(args) -> int:
    """`liftplan export PLAN.json --format joint-trajectory|cylinders --rate HZ [-o FILE]`: the plan as a
    controller takes it (planner.export); a joint trajectory is YAML when FILE ends in .yaml or .yml, else
    JSON; the cylinders' references are CSV. Without -o, on standard output."""
    from liftplan.models.crane import write_atomic
    from liftplan.models.files import json_text
    from liftplan.planner import export
    from liftplan.planner.planfile import read_plan

    if args.output:
        _writable_file(args.output)
    plan = read_plan(args.plan)
    if args.format == "joint-trajectory":
        message = export.joint_trajectory(plan, args.rate)
        yaml = args.output is not None and args.output.endswith((".yaml", ".yml"))
        text = export.joint_trajectory_yaml(message) if yaml else json_text(message) + "\n"
    else:
        text = export.cylinders_csv(*export.cylinder_references(plan, args.rate))
    if args.output is None:
        sys.stdout.write(text)
    else:
        write_atomic(args.output, text)
        print(f"wrote {args.output}", file=sys.stderr)
    return 0


def cmd_check(args) -> int:
    """`liftplan check PLAN.json [--crane FILE] [--json] [--daf X] [--load-factor X] [--end-factor X]
    [--safety-factor X] [--monte-carlo N|auto [--seed S]]`: 0 when every limit holds (with --monte-carlo: when
    the plan's stated probability is demonstrated, `planner.montecarlo`), 1 when not
    (LiftplanError -> 2 in the CLI)."""
    from liftplan.models.crane import load_crane
    from liftplan.models.cylinder import Buckling, buckling_options
    from liftplan.planner.check import CHECK_OPTION_RANGES, check_plan
    from liftplan.planner.planfile import read_plan

    for option, value, (lo, hi) in (("--daf", args.daf, CHECK_OPTION_RANGES["daf"]),
                                    ("--load-factor", args.load_factor, CHECK_OPTION_RANGES["load_factor"]),
                                    ("--end-factor", args.end_factor, CHECK_OPTION_RANGES["end_factor"]),
                                    ("--safety-factor", args.safety_factor, CHECK_OPTION_RANGES["safety_factor"])):
        if value is not None and not (math.isfinite(value) and lo <= value <= hi):
            raise LiftplanError(f"{option} {value:g}", key=option, valid=f"{lo:g} .. {hi:g}")
    plan = read_plan(args.plan, load_crane(args.crane) if getattr(args, "crane", None) else None)
    notes = list(plan.notes)
    if getattr(args, "crane", None):
        note = other_crane_note(plan.raw, plan.crane, args.plan)
        if note:
            notes.append(note)
    for note in notes:
        print(f"liftplan: note: {note}", file=sys.stderr)
    buckling = None
    if args.end_factor is not None or args.safety_factor is not None:
        own = buckling_options(plan.crane)
        buckling = {n: Buckling(end_factor=args.end_factor if args.end_factor is not None else b.end_factor,
                                safety_factor=args.safety_factor if args.safety_factor is not None else b.safety_factor)
                    for n, b in own.items()}
    if getattr(args, "monte_carlo", None) is not None:
        from liftplan.planner.montecarlo import run_monte_carlo, window_count

        args.monte_carlo = window_count(args.monte_carlo)
        return run_monte_carlo(args, plan, daf=args.daf, load_factor=args.load_factor, buckling=buckling)
    report = check_plan(plan, daf=args.daf, load_factor=args.load_factor, buckling=buckling)
    if args.json:
        _print_json(report.to_dict())
    else:
        print(report.format_table())
    return 0 if report.ok else 1


def other_crane_note(raw: dict, crane, plan_path) -> str | None:
    """`check --crane FILE` with a crane other than the one the plan was made for: a note naming both
    files' sha256 (None when they are the same file content)."""
    own = raw.get("crane_file") if isinstance(raw.get("crane_file"), dict) else {}
    digest = own.get("sha256")
    if digest == crane.content_hash:
        return None
    made_for = raw.get("crane", "?")
    return (f"checking {plan_path} against crane file {crane.source} (sha256 {crane.content_hash}), not the crane "
            f"it was planned for, '{made_for}' (sha256 {digest or 'not stated: a format 1 plan'})")


def cmd_size(args) -> int:
    """`liftplan size --crane CRANE.toml --cases CASES.toml [-o SIZED.toml] [--json]`, or
    `liftplan size --lift LIFT.toml --duration T [--seas SEAS.toml] [--nodes N] [-o SIZED.toml] [--json]`
    (planner.sizing.size_to_duration): 0 when every cylinder has a size (and, to a duration, the sizes
    settled), else 1. With -o the whole crane file, sized, and its URDF beside it."""
    from liftplan.models.crane import crane_from_text, generate_urdf, load_crane, write_atomic
    from liftplan.planner import sizing

    if (args.cases is None) == (args.lift is None):
        raise LiftplanError("give either --cases (size lift cases) or --lift with --duration (size a lift to a "
                            "duration)", key="--cases/--lift", valid="one of them")
    if args.output:
        _writable_file(args.output)
    result = None
    if args.lift is not None:
        from liftplan.planner.lift import read_lift

        if args.crane is not None:
            raise LiftplanError("the lift file names its crane", key="--crane",
                                valid="no --crane with --lift (set crane = \"FILE\" in the lift file)")
        if args.duration is None or not (math.isfinite(args.duration) and 0 < args.duration <= MAX_DURATION_S):
            raise LiftplanError(f"--duration {args.duration}", key="--duration",
                                valid=f"0 < s <= {MAX_DURATION_S:g} (required with --lift)")
        nodes = OCP_NODES if args.nodes is None else args.nodes
        if not OCP_NODES_MIN <= nodes <= OCP_NODES_MAX:
            raise LiftplanError(f"--nodes {nodes}", key="--nodes", valid=f"{OCP_NODES_MIN} to {OCP_NODES_MAX} intervals")
        lift = read_lift(args.lift)
        seas, options = (None, None) if args.seas is None else sizing.read_seas(args.seas, lift.crane)
        result = sizing.size_to_duration(lift, args.duration, seas, options, nodes=nodes, seas_source=args.seas)
        _raise_if_interrupted()
        report = result.report
    else:
        for option in ("duration", "seas", "nodes"):
            if getattr(args, option) is not None:
                raise LiftplanError(f"--{option} sizes a lift to a duration", key=f"--{option}",
                                    valid="--lift LIFT.toml --duration T (not with --cases)")
        crane = load_crane(args.crane)
        if crane.system is None:
            raise LiftplanError("sizing needs a crane parameter file with hydraulic data", file=crane.source,
                                valid="a .toml crane parameter file")
        report = sizing.size_cylinders(crane, sizing.read_cases(args.cases, crane))
    ok = report is not None and report.ok and (result is None or result.ok)
    text = report.crane_file_text() if ok else None
    if ok and args.output:
        crane_from_text(text, "toml", args.output)          # what load_crane will read: checked before writing
        write_atomic(args.output, text)
        urdf = generate_urdf(args.output)
    if args.json:
        out = result.to_dict() if result is not None else report.to_dict()
        _print_json({**out, "toml": text, "crane_file": args.output if ok else None})
    else:
        if report is not None:
            print(report.format_table())
        if result is not None:
            print(f"sized to {result.duration:g} s ({result.nodes} intervals) in {len(result.history)} sizing(s): "
                  + ("settled" if result.settled else "not settled"))
        if result is not None and result.envelope_text():
            print(result.envelope_text())
        if result is not None and not result.ok:
            print(f"liftplan: {result.message}", file=sys.stderr)
        if ok and args.output:
            print(f"wrote {args.output} and {urdf}")
            if result is not None:
                print(f"plan it: crane = \"{args.output}\" in the lift file, then liftplan plan LIFT --method ocp "
                      f"--objective energy --duration {result.duration:g} --nodes {result.nodes}")
        elif ok:
            print("the crane file with these sizes: -o SIZED.toml")
    return 0 if ok else 1


# Each example runs as written (a shell line; `#` starts a comment), in this order, in a folder holding urdf/, examples/ of the repository
# (tests/test_help_examples.py runs them): later examples read the files earlier ones write.
COMMANDS = {
    "demo": (cmd_demo, "plan the default lift on the built-in crane and vessel (plan.json, report.md, "
             "PNG plots, plan.html)",
             "liftplan demo --out demo"),
    "view": (cmd_view, "show a plan.json: crane, vessel and sea animated in meshcat (live server or static HTML)",
             "liftplan view demo/plan.json --html plan.html    # demo/plan.json: liftplan demo --out demo"),
    "plan": (cmd_plan, "plan a lift from a lift description file and write plan.json",
             "liftplan plan --print-lift > lift.toml    # the built-in lift, to edit\n"
             "liftplan plan lift.toml --method toppra -o plan.json --report report.md"),
    "compare": (cmd_compare, "plan a lift with toppra and with the OCP; duration, pump energy and peak use side by side",
                "liftplan compare lift.toml --json    # lift.toml: liftplan plan --print-lift > lift.toml"),
    "sea": (cmd_sea, "wave statistics, vessel natural periods and crane-base motion for a sea state",
            "liftplan sea --hs 3 --tp 10 --heading 180 --json"),
    "info": (cmd_info, "joints, limits, cylinders, reach and mass of a crane",
             "liftplan info urdf/default_crane.toml --json"),
    "urdf": (cmd_urdf, "generate the URDF of a crane parameter file",
             "liftplan urdf urdf/default_crane.toml -o urdf/default_crane.urdf"),
    "bench": (cmd_bench, "speed figures (medians of repeats, each beside its baseline)",
              "liftplan bench --quick --json    # the headline figures in seconds; every figure: liftplan bench"),
    "export": (cmd_export, "a plan.json as a controller takes it: a ROS 2 JointTrajectory (YAML or JSON) or each "
               "cylinder's stroke, speed and valve flow reference (CSV), at the controller's rate",
               "liftplan export demo/plan.json --format joint-trajectory --rate 100 -o trajectory.yaml"),
    "check": (cmd_check, "cylinder, pump and slew loads of a plan.json: exit 0 when every "
              "limit holds, 1 when one is exceeded",
              "liftplan check plan.json --json    # plan.json: liftplan plan -o plan.json"),
    "operability": (lambda args: _module("operability").run_cli(args), "plan the lift over a grid of sea states, "
                    "wave directions and loads on Dask: the operational limit Hs (NetCDF)",
                    "liftplan operability --hs 1:3:1 --tp 4:12:4 --wave-direction 0:270:90 -o op.nc    # a coarse "
                    "grid, some 15 s; the default grid is finer"),
    "windows": (lambda args: _module("windows").run_cli(args), "weather windows of a hindcast against an "
                "operability result: operable share per month, windows, waiting times",
                "liftplan windows op.nc --hindcast examples/data/nora3_north_sea_2022q4.csv --best-heading    "
                "# op.nc: the example of liftplan operability"),
    "forecast": (lambda args: _module("forecast").run_cli(args), "GO / NO-GO of the lift from each start of a "
                 "forecast against an operability result: the governing Hs, its limit, alpha and the margin",
                 "liftplan forecast op.nc --forecast examples/data/forecast_nora3_48h.csv --duration-h 6 "
                 "--best-heading --alpha dnv --contingency-h 6    # op.nc: the example of liftplan operability"),
    "size": (cmd_size, "choose ISO 3320 cylinder bores and rods, the slew drive and the pump flow for lift cases in "
             "sea states, or for a lift in a given duration; -o writes the sized crane file",
             "liftplan size --crane urdf/default_crane.toml --cases examples/size_cases.toml -o sized_crane.toml\n"
             "liftplan size --lift lift.toml --duration 7 --nodes 30 -o sized_crane.toml    # lift.toml: liftplan plan "
             "--print-lift > lift.toml"),
}


def _module(name: str):
    import importlib

    return importlib.import_module(f"liftplan.planner.{name}")


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Examples in the epilog kept as written; every option's default stated in its help (options without
    a default say in their help what happens when they are not given)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default is not None and action.default is not False and action.default != argparse.SUPPRESS \
                and "%(default)" not in text and action.option_strings:
            text += " (default: %(default)s)"
        return text


def build_parser() -> argparse.ArgumentParser:
    from liftplan import __version__

    parser = argparse.ArgumentParser(prog="liftplan", description="Lift planning for a hydraulic crane on a vessel.",
                                     epilog=EXIT_STATUS_TEXT)
    parser.add_argument("--version", action="version", version=f"liftplan {__version__}")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress lines on stderr")
    parser.add_argument("-v", "--verbose", action="store_true",
                        help="on an internal error print the traceback; print warnings (one line each)")
    # the same flags after the sub-command; SUPPRESS keeps them from resetting a -q / -v given before it
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                        help="no progress lines on stderr")
    common.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                        help="on an internal error print the traceback; print warnings (one line each)")
    sub = parser.add_subparsers(dest="command", required=True)
    parsers = {}
    for name, (fn, help_text, example) in COMMANDS.items():
        lines = example.splitlines()
        p = sub.add_parser(name, help=help_text, description=help_text, parents=[common],
                           epilog="example:\n" + "".join(f"  {line}\n" for line in lines) + "\n"
                           + "\n".join(textwrap.wrap(EXIT_STATUS_TEXT, 100)),
                           formatter_class=_HelpFormatter)
        p.set_defaults(func=fn)
        parsers[name] = p
    parser.set_defaults(sub_parsers=parsers)
    parsers["info"].add_argument("crane", nargs="?", default=None,
                                 help="crane parameter file (.toml) or URDF; default: the built-in crane")
    parsers["info"].add_argument("--json", action="store_true", help="machine-readable output (SI units)")
    parsers["urdf"].add_argument("crane", help="crane parameter file (.toml)")
    parsers["urdf"].add_argument("-o", "--output", default=None, help="URDF to write; none: beside the .toml")
    parsers["bench"].add_argument("--json", action="store_true", help="one JSON object of flat keys area.figure")
    parsers["bench"].add_argument("--area", action="append", help="only this area (repeatable); none: every area")
    parsers["bench"].add_argument("--repeats", type=int, default=7, help="repeats per figure (their median is reported)")
    from liftplan.planner.bench import QUICK_AREAS, QUICK_REPEATS, estimate_s

    parsers["bench"].add_argument("--quick", action="store_true",
                                  help=f"the headline figures of {', '.join(QUICK_AREAS)}, at most {QUICK_REPEATS} repeats each: "
                                       f"about {estimate_s(quick=True):.0f} s (the full bench: about "
                                       f"{estimate_s() / 60:.0f} min on 2 cores; each area states its time as it "
                                       "starts)")
    parsers["demo"].add_argument("--out", default="liftplan-demo", help="output folder")
    p = parsers["plan"]
    p.add_argument("lift", nargs="?", default=None, help="lift description (TOML); none: the built-in lift")
    p.add_argument("--method", default="toppra", choices=["toppra", "ocp"],
                   help="toppra: time-optimal along the paper's path; ocp: optimal control over the free path; both "
                        "against the sea's probabilistic load rows (the lift file's [sea] method: box for toppra's "
                        "envelope, realisation for the OCP in the realised window)")
    p.add_argument("--objective", default="time", choices=["time", "energy", "peak"],
                   help="ocp: minimum time, or minimum energy / peak cylinder use at --duration")
    p.add_argument("--duration", type=float, default=None,
                   help="ocp, energy and peak objectives: the lift's duration (s); none: 1.5 x toppra's")
    p.add_argument("--start-time", type=float, default=None,
                   help="where in the sea realisation the lift starts (s); none: the lift file's")
    p.add_argument("--nodes", type=int, default=OCP_NODES,
                   help=f"ocp: intervals of the transcription ({OCP_NODES_MIN} to {OCP_NODES_MAX}); more follow the "
                        "sea and the optimum more closely and take longer")
    p.add_argument("--executable", action="store_true",
                   help="plan the executable motion (jerk-limited, every cylinder's force rate within its oil column's "
                        "bounds) from the --method plan; the check and the verdict are its (also: the lift file's "
                        "executable = true)")
    p.add_argument("--shaping", default=None, choices=["none", "zv", "zvd", "ei"],
                   help="toppra: input-shape the plan at the hanging load's pendulum frequency (ZV, ZVD or EI; a "
                        "crane with a hanging load); none: the lift file's shaping")
    p.add_argument("-o", "--output", default="plan.json", help="plan file to write")
    p.add_argument("--report", default=None, help="also write a markdown report here; none: no report")
    p.add_argument("--json", action="store_true", help="machine-readable summary")
    p.add_argument("--print-lift", action="store_true",
                   help="print the built-in lift file (TOML, to copy and edit) and plan nothing")
    p.add_argument("--verify", action="store_true",
                   help="replay the plan in independently seeded records of its sea until its stated probability is "
                        "demonstrated or refuted (as check --monte-carlo auto); the report states the demonstration "
                        "and the exit status is 0 only when demonstrated")
    p.add_argument("--seed", type=int, default=0, help="--verify: seed of the windows' seeds and start times")
    p = parsers["view"]
    p.add_argument("plan", help="plan.json (format: docs/formats.md)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--html", default=None, metavar="FILE",
                   help="write a self-contained HTML file (opens with no server); none: serve the scene live")
    g.add_argument("--open", action="store_true", help="open the live meshcat server in the default browser")
    p = parsers["compare"]
    p.add_argument("lift", nargs="?", default=None, help="lift description (TOML); none: the built-in lift")
    p.add_argument("--executable", action="store_true",
                   help="compare the executable plans made from each (also: the lift file's executable = true)")
    p.add_argument("--shaping", default=None, choices=["none", "zv", "zvd", "ei"],
                   help="also toppra's plan input-shaped at the hanging load's pendulum frequency (a crane with a "
                        "hanging load); none: the lift file's shaping")
    p.add_argument("--json", action="store_true", help="machine-readable output (SI units)")
    p.add_argument("--verify", action="store_true",
                   help="replay both plans in independently seeded records of the sea until each stated probability "
                        "is demonstrated or refuted (as check --monte-carlo auto); exit 0 only when both are")
    p.add_argument("--seed", type=int, default=0, help="--verify: seed of the windows' seeds and start times")
    p = parsers["sea"]
    own = "; none: the built-in lift's sea state"
    p.add_argument("--hs", type=float, default=None, help="significant wave height (m)" + own)
    p.add_argument("--tp", type=float, default=None, help="peak period (s)" + own)
    p.add_argument("--gamma", type=float, default=None, help="JONSWAP peak enhancement" + own)
    p.add_argument("--heading", type=float, default=None,
                   help="wave direction mu (deg; 0 following, 180 head seas)" + own)
    p.add_argument("--speed", type=float, default=None, help="vessel speed (m/s)" + own)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--pedestal-mm", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="crane pedestal relative to the vessel's centre of gravity G (mm, as pedestal_mm in lift "
                        "files; x fwd, y port, z up)" + own)
    g.add_argument("--pedestal", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="deprecated: the pedestal in metres (use --pedestal-mm)" + own)
    p.add_argument("--vessel", default=None, help="vessel: default (analytic barge), default-bem, or an RAO table; none: the built-in lift's")
    p.add_argument("--plot", default=None, metavar="FILE", help="also draw the wave and response spectra (PNG); none: no plot")
    p.add_argument("--json", action="store_true", help="machine-readable output (SI units)")
    p = parsers["export"]
    p.add_argument("plan", help="plan.json (format: docs/formats.md)")
    p.add_argument("--format", required=True, choices=["joint-trajectory", "cylinders"],
                   help="joint-trajectory: trajectory_msgs/JointTrajectory (rad, m, s); cylinders: per cylinder "
                        "stroke (m), speed (m/s) and valve flow reference (l/min, + into the piston side)")
    p.add_argument("--rate", type=float, required=True, help="controller rate (Hz, 1 .. 10000)")
    p.add_argument("-o", "--output", default=None, help="file to write; none: standard output")
    # check: the logic is in planner/check.py and planner/montecarlo.py
    p = parsers["check"]
    p.add_argument("plan", help="plan.json (format: docs/formats.md)")
    p.add_argument("--crane", default=None, metavar="FILE",
                   help="check against this crane file; none: the crane embedded in the plan")
    p.add_argument("--json", action="store_true", help="machine-readable report (SI units)")
    p.add_argument("--daf", type=float, default=None,
                   help="dynamic amplification factor on the payload (1 .. 10); none: the plan's own (its lift "
                        "file's daf, 1 when it states none)")
    p.add_argument("--load-factor", type=float, default=None,
                   help="factor on every actuator load (1 .. 10); none: the plan's own (1 when it states none)")
    p.add_argument("--end-factor", type=float, default=None,
                   help="rod buckling length / pin-to-pin length for every cylinder (0.1 .. 10); none: the crane "
                        "file's")
    p.add_argument("--safety-factor", type=float, default=None,
                   help="rod buckling safety factor (1 .. 100); none: the crane file's (3.5 unless it says otherwise)")
    p.add_argument("--monte-carlo", default=None, metavar="N|auto",
                   help="replay the plan in N windows of independently seeded records of its sea state (1..10000), "
                        "or auto: in batches of 50, 100, 200, ... up to 2000 until decided; the verdict on the "
                        "exceeded fraction's 95 %% interval against the plan's stated probability (demonstrated, "
                        "exceeded, not demonstrated); none: the plan's own window only")
    p.add_argument("--seed", type=int, default=0, help="--monte-carlo: seed of the windows' seeds and start times")
    # size: the logic is in planner/sizing.py
    p = parsers["size"]
    p.add_argument("--crane", default=None, help="with --cases: crane parameter file (.toml); none: the built-in crane")
    p.add_argument("--cases", default=None,
                   help="lift cases and sea states (TOML, see examples/size_cases.toml); none: --lift and --duration")
    p.add_argument("--lift", default=None,
                   help="size this lift (TOML, its crane, daf and load_factor) to --duration instead of cases: the "
                        "smallest sizes on which its OCP motion at that duration (--method ocp --objective energy) "
                        "plans and sizes to the same sizes; none: --cases")
    p.add_argument("--duration", type=float, default=None, help="with --lift: the lift's duration (s); none: with --cases")
    p.add_argument("--seas", default=None,
                   help="with --lift: the sea states ([[sea_states]] of a cases file, with its pressure_bar and "
                        "buckling keys); none: the lift file's own sea")
    p.add_argument("--nodes", type=int, default=None,
                   help=f"with --lift: the OCP's intervals ({OCP_NODES_MIN} to {OCP_NODES_MAX}), the same as `plan "
                        f"--nodes` of the sized crane; none: {OCP_NODES}")
    p.add_argument("-o", "--output", default=None,
                   help="write the whole crane file with the chosen sizes (and its URDF beside it); none: print only")
    p.add_argument("--json", action="store_true", help="machine-readable result (SI units) with the sized crane file")
    # operability, windows and forecast: the logic and the options are in planner/operability.py,
    # planner/windows.py and planner/forecast.py
    _module("operability").add_arguments(parsers["operability"])
    _module("windows").add_arguments(parsers["windows"])
    _module("forecast").add_arguments(parsers["forecast"])
    return parser


EXIT_STATUS_TEXT = ("exit status: 0 success, 1 infeasible lift or failed check, 2 bad input (one line on stderr "
                    "naming file, key and what is valid), 3 internal error (a bug: one line, the traceback in a "
                    "log file or with -v), 130 / 143 interrupted (Ctrl-C / SIGTERM), 141 stdout closed early. --json output is strict JSON: a non-finite number (NaN, an unbounded "
                    "capacity) is written null")


def _unrecognized(parser, args, extras: list[str]) -> None:
    """argparse's "unrecognized arguments" (exit 2), with the closest option of the sub-command for each
    misspelt one (`--methd`: did you mean --method?)."""
    import difflib

    sub = args.sub_parsers[args.command]
    options = sorted({o for p in (parser, sub) for a in p._actions for o in a.option_strings if o.startswith("--")})
    parts = []
    for extra in extras:
        near = (difflib.get_close_matches(extra.split("=", 1)[0], options, n=1, cutoff=0.6)
                if extra.startswith("--") else [])
        parts.append(f"{extra} (did you mean {near[0]}?)" if near else extra)
    sub.error(f"unrecognized arguments: {' '.join(parts)}")


def _internal_error(err: BaseException, verbose: bool) -> None:
    """Status 3: one line saying so; the traceback on stderr with --verbose, else in a log file named there."""
    import tempfile
    import traceback

    text = "".join(traceback.format_exception(err))
    summary = (str(err).splitlines() or [""])[0][:200]
    head = f"liftplan: internal error (a bug, not your input): {type(err).__name__}: {summary}"
    if verbose:
        print(text, end="", file=sys.stderr)
        print(head, file=sys.stderr)
        return
    try:
        fd, log = tempfile.mkstemp(prefix="liftplan-error-", suffix=".log")
        with open(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        print(f"{head}; traceback in {log} (or rerun with --verbose)", file=sys.stderr)
    except OSError:
        print(f"{head}; rerun with --verbose for the traceback", file=sys.stderr)


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Python runs next, so that the same clean-up as for Ctrl-C happens."""


_received: list[int] = []      # signals received; a library that swallows the exception (IPOPT does) can't hide them


def _on_signal(signum, frame):
    _received.append(signum)
    import signal

    raise _Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def _raise_if_interrupted() -> None:
    """Raise the interrupt again when a signal arrived while a library held the exception (CasADi turns
    Ctrl-C inside IPOPT into a failed solve): never report an interrupted run as an infeasible lift."""
    if _received:
        _on_signal(_received[-1], None)


def _close_stdout_quietly() -> None:
    """After a closed pipe (`liftplan info | head -1`): no second error when Python flushes stdout at exit."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def main(argv: list[str] | None = None) -> int:
    """Run one sub-command; the exit status is EXIT_STATUS_TEXT's: 0 success, 1 infeasible lift or failed check,
    2 bad input, 3 internal error, 130 / 143 interrupted (Ctrl-C / SIGTERM), 141 stdout closed early.
    Warnings are one line each on stderr: liftplan's own always, numpy's and other libraries' with --verbose."""
    import os
    import signal
    import warnings

    parser = build_parser()
    args, extras = parser.parse_known_args(argv)
    if extras:
        _unrecognized(parser, args, extras)
    verbose = bool(getattr(args, "verbose", False))
    progress_before = os.environ.get("LIFTPLAN_PROGRESS")
    if args.quiet:
        os.environ["LIFTPLAN_PROGRESS"] = "0"
    _received.clear()
    previous = {sig: signal.signal(sig, _on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            status = args.func(args)
            _raise_if_interrupted()
        except LiftplanError as err:
            message = " ".join(str(err).split()).encode("utf-8", "backslashreplace").decode("utf-8")
            print(f"liftplan: error: {message}", file=sys.stderr)   # one line, printable whatever a file held
            status = 2
        except KeyboardInterrupt as err:
            print("liftplan: interrupted", file=sys.stderr)
            status = 143 if isinstance(err, _Terminated) else 130
        except BrokenPipeError:
            _close_stdout_quietly()
            status = 141
        except Exception as err:  # noqa: BLE001: every other exception is our bug: status 3, never 1
            _internal_error(err, verbose)
            status = 3
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            # -q is this command's: a caller that runs main() again in the same process (a script, the
            # tests) gets its own environment back
            if progress_before is None:
                os.environ.pop("LIFTPLAN_PROGRESS", None)
            else:
                os.environ["LIFTPLAN_PROGRESS"] = progress_before
    for w in caught:
        if _is_ours(w):           # liftplan's own advice to the user (an RAO table used beyond its range, ...)
            print(f"liftplan: warning: {' '.join(str(w.message).split())}", file=sys.stderr)
        elif verbose:             # numpy's and other libraries' warnings: for whoever debugs
            print(f"liftplan: warning: {w.category.__name__}: {' '.join(str(w.message).split())} "
                  f"({w.filename}:{w.lineno})", file=sys.stderr)
    return status


def _is_ours(w) -> bool:
    """A UserWarning raised by liftplan's own code (not numpy's RuntimeWarnings, not a library's)."""
    from pathlib import Path

    import liftplan

    roots = [Path(p).resolve() for p in getattr(liftplan, "__path__", [])]
    roots += [Path(__file__).resolve().parents[1] / d for d in ("models", "planner", "urdf")]
    try:
        here = Path(w.filename).resolve()
    except (OSError, ValueError):
        return False
    return issubclass(w.category, UserWarning) and any(here.is_relative_to(r) for r in roots)


if __name__ == "__main__":
    sys.exit(main())
