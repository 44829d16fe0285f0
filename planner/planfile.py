"""Writing plan.json (format `liftplan.plan/1`, DESIGN.md) and the human report beside it.

Every planner ends here: the trajectory, the crane and load it is for, the sea
state and the realised base motion it was checked against, and the load blocks
of `planner.loads` (per-cylinder force, flow and utilisation, the pump), with
the planner's own record of which limit binds at each sample. Files are
written atomically. `planner.loads.read_plan` reads them back.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from liftplan.models.basemotion import BaseMotion
from liftplan.models.crane import Crane, write_atomic

from .loads import PLAN_FORMAT, check_trajectory, plan_blocks_from_report


def plan_document(crane: Crane, method: str, t, q, v, a, *, load_kg: float, sea_state: dict | None = None,
                  base: BaseMotion | None = None, limits_active: list | None = None, extra: dict | None = None):
    """The plan.json object and the load check behind it (`planner.loads.CheckReport`).

    `base`, when given, is the base motion sampled at the plan's times (the same time axis); the loads are
    checked with it. `limits_active` is the planner's own binding limit per sample (None: the check's)."""
    t, q, v, a = (np.asarray(x, dtype=float) for x in (t, q, v, a))
    report = check_trajectory(crane, t, q, v, a, base, load_kg=load_kg)
    blocks = plan_blocks_from_report(report)
    if limits_active is not None:
        blocks["limits_active"] = list(limits_active)
    doc = {"format": PLAN_FORMAT, "method": method, "crane": crane.source, "joint_names": list(crane.joint_names),
           "t": t.tolist(), "q": q.tolist(), "v": v.tolist(), "a": a.tolist(), "duration_s": float(t[-1] - t[0]),
           "load_kg": float(load_kg), "sea_state": sea_state, "base_motion": None if base is None else base.to_dict(),
           **blocks}
    if extra:
        doc.update(extra)
    return doc, report


def write_plan(path: str | Path, doc: dict) -> Path:
    """Write plan.json atomically (temporary file, then rename)."""
    path = Path(path)
    write_atomic(path, json.dumps(doc, allow_nan=False) + "\n")
    return path


def limit_shares(limits_active: list) -> dict[str, float]:
    """Fraction of the samples at which each limit binds, largest first."""
    names = [x for x in limits_active if x]
    shares = {name: names.count(name) / len(limits_active) for name in set(names)}
    return dict(sorted(shares.items(), key=lambda kv: -kv[1]))


def report_markdown(doc: dict, report, title: str = "Lift plan") -> str:
    """report.md: what was planned, how long it takes, what limits it, every cylinder's worst instant."""
    lines = [f"# {title}", "", f"- crane: `{doc['crane']}`", f"- method: {doc['method']}",
             f"- payload: {doc['load_kg']:.0f} kg", f"- lift time: **{doc['duration_s']:.2f} s**"]
    sea = doc.get("sea_state")
    if sea:
        lines.append(f"- sea: Hs {sea['hs_m']:g} m, Tp {sea['tp_s']:g} s, gamma {sea['gamma']:g}, "
                     f"wave direction {sea['heading_deg']:g} deg, pedestal {sea['pedestal_m']} m from G, "
                     f"realisation seed {sea['seed']} from t = {sea['start_time_s']:g} s")
        env = sea.get("envelope")
        if env:
            fmt = lambda v: ", ".join(f"{x:.4g}" for x in v)   # noqa: E731
            lines.append(f"- planned against the sea's envelope: it holds over an exposure of "
                         f"{sea['exposure_s']:.1f} s ({sea.get('exposure_from', 'lift file')}) with probability "
                         f"{sea['probability']:g}; specific force +- [{fmt(env['specific_force_m_s2'])}] m/s^2, "
                         f"angular acceleration +- [{fmt(env['angular_acceleration_rad_s2'])}] rad/s^2, "
                         f"angular velocity +- [{fmt(env['angular_velocity_rad_s'])}] rad/s (base axes x, y, z)")
        elif "planned_against" in sea:
            lines.append(f"- planned against {sea['planned_against']}")
    else:
        lines.append("- sea: calm (fixed level base)")
    shares = limit_shares(doc["limits_active"])
    if shares:
        lines += ["", "What limits the lift (share of the samples where it binds):", ""]
        lines += [f"- {name}: {100 * share:.1f} %" for name, share in shares.items()]
    lines += ["", "| cylinder | max force (kN) | capacity push / pull (kN) | max utilisation | max buckling use |",
              "| --- | --- | --- | --- | --- |"]
    for name, c in doc["cylinders"].items():
        force = np.asarray(c["force_N"])
        k = int(np.argmax(np.abs(force)))
        lines.append(f"| {name} | {force[k] / 1e3:.1f} | {c['capacity_push_N'] / 1e3:.1f} / "
                     f"{c['capacity_pull_N'] / 1e3:.1f} | {100 * c['utilisation_max']:.1f} % | "
                     f"{100 * c.get('buckling_utilisation_max', math.nan):.1f} % |")
    pump = doc["pump"]
    lines += ["", f"Pump: peak {max(pump['flow_m3s']) * 6e4:.1f} l/min of {pump['capacity_m3s'] * 6e4:.1f} l/min.",
              "", f"Check against every limit with the exact dynamics: {'PASS' if report.ok else 'FAIL'}."]
    return "\n".join(lines) + "\n"
