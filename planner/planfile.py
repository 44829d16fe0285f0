"""plan.json (format `liftplan.plan/2`, docs/formats.md) and the human report beside it.

Every planner ends here: the trajectory, the crane it is for (named and embedded, so the plan can be
checked on any machine), the load, the sea state and the realised base motion it was checked against,
and the load blocks of `planner.loads` (per-cylinder force, flow and utilisation, the pump), with the
planner's own record of which limit binds at each sample. Files are written atomically;
`planner.loads.read_plan` reads both format versions back.

Samples and interpolation (`INTERPOLATION`): the motion is smooth between consecutive samples; where
its acceleration jumps (toppra's gridpoints, the OCP's nodes) the sample is stored twice at the same
time, first with the acceleration just before the jump, then just after, so a check of the samples
sees both sides of every jump.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path

import numpy as np

from liftplan.models.basemotion import BaseMotion
from liftplan.models.crane import (Crane, crane_from_text, default_crane_path, is_prismatic, load_crane,
                                   write_atomic)
from liftplan.models.errors import LiftplanError

from .loads import PLAN_FORMAT, check_trajectory, plan_blocks_from_report

INTERPOLATION = "smooth-between-samples; a repeated time stores an acceleration jump (before, then after)"
BUILTIN_CRANE = "default"
MAX_CRANE_TEXT = 10_000_000     # characters of an embedded crane file


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("liftplan")
    except PackageNotFoundError:
        return "0+unknown"


def motion_rows(sample, breakpoints, per_interval: int):
    """The rows of a plan for a motion known exactly through `sample(times) -> (q, v, a)`, smooth between
    consecutive `breakpoints` where its acceleration may jump: `per_interval` rows per interval, and each
    inner breakpoint twice (the acceleration just before, then just after; `INTERPOLATION`).

    Returns t, q, v, a and, per row, the index of the interval it lies in."""
    b = np.asarray(breakpoints, dtype=float)
    if b.ndim != 1 or b.size < 2 or np.any(np.diff(b) <= 0) or per_interval < 1:
        raise ValueError("breakpoints must increase strictly (at least two) and per_interval >= 1")
    K, m = b.size - 1, int(per_interval)
    frac = np.arange(m + 1) / m                                    # 0 .. 1, both ends of each interval
    t = (b[:-1, None] + np.diff(b)[:, None] * frac[None, :]).ravel()
    # the acceleration of each row is taken inside its own interval, a hair away from its ends
    nudge = 1e-7 * np.repeat(np.diff(b), m + 1) * np.tile(np.r_[1.0, np.zeros(m - 1), -1.0], K)
    interval = np.repeat(np.arange(K), m + 1)
    q, v, _ = sample(t)
    _, _, a = sample(t + nudge)
    return t, q, v, a, interval


def plan_document(crane: Crane, method: str, t, q, v, a, *, load_kg: float, sea_state: dict | None = None,
                  base: BaseMotion | None = None, limits_active: list | None = None, extra: dict | None = None,
                  run: dict | None = None):
    """The plan.json object and the load check behind it (`planner.loads.CheckReport`).

    `base`, when given, is the base motion sampled at the plan's times (the same time axis); the loads are
    checked with it. `limits_active` is the planner's own binding limit per sample (None: the check's).
    `run` holds facts of this run that differ between runs of the same inputs (solve times); everything
    else in the document is a function of the inputs alone."""
    t, q, v, a = (np.asarray(x, dtype=float) for x in (t, q, v, a))
    report = check_trajectory(crane, t, q, v, a, base, load_kg=load_kg)
    blocks = plan_blocks_from_report(report)
    if limits_active is not None:
        blocks["limits_active"] = list(limits_active)
    joint_units = ["m" if is_prismatic(crane, j) else "rad" for j in range(crane.nq)]
    doc = {"format": PLAN_FORMAT, "method": method, "liftplan_version": _version(),
           **crane_reference(crane), "joint_names": list(crane.joint_names), "joint_units": joint_units,
           "interpolation": INTERPOLATION,
           "t": t.tolist(), "q": q.tolist(), "v": v.tolist(), "a": a.tolist(), "duration_s": float(t[-1] - t[0]),
           "load_kg": float(load_kg), "sea_state": sea_state, "base_motion": None if base is None else base.to_dict(),
           **blocks}
    if extra:
        doc.update(extra)
    doc["run"] = dict(run or {})
    return doc, report


def crane_reference(crane: Crane) -> dict:
    """plan.json's `crane` (the built-in crane as "default", else its file) and `crane_file` (its text and
    sha256), so that the plan carries the crane it was made for."""
    return {"crane": BUILTIN_CRANE if crane.is_builtin else crane.source,
            "crane_file": {"type": crane.file_type, "sha256": crane.content_hash, "text": crane.source_text}}


def write_plan(path: str | Path, doc: dict) -> Path:
    """Write plan.json atomically; a user's crane is named by its path relative to the plan file."""
    path = Path(path)
    name = doc.get("crane")
    if name not in (None, BUILTIN_CRANE) and Path(name).is_absolute():
        try:
            name = os.path.relpath(name, path.resolve().parent)
        except ValueError:          # another drive (Windows): keep the absolute path
            pass
        doc = {**doc, "crane": Path(name).as_posix()}
    write_atomic(path, json.dumps(doc, allow_nan=False) + "\n")
    return path


def _embedded(raw: dict, src: str) -> tuple[str, str, str]:
    block = raw.get("crane_file")
    valid = '{"type": "toml" | "urdf", "sha256": "<hex>", "text": "<the file>"}'
    if not isinstance(block, dict):
        raise LiftplanError("missing or not an object", file=src, key="crane_file", valid=valid)
    kind, digest, text = block.get("type"), block.get("sha256"), block.get("text")
    if kind not in ("toml", "urdf") or not isinstance(digest, str) or not isinstance(text, str):
        raise LiftplanError("type, sha256 or text missing or of the wrong type", file=src, key="crane_file",
                            valid=valid)
    if len(text) > MAX_CRANE_TEXT:
        raise LiftplanError(f"text of {len(text)} characters", file=src, key="crane_file.text",
                            valid=f"at most {MAX_CRANE_TEXT}")
    if hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest() != digest:   # JSON may hold lone surrogates
        raise LiftplanError("the crane's text does not match its sha256 (edited by hand?)", file=src,
                            key="crane_file", valid="the text and hash liftplan wrote")
    return kind, digest, text


def crane_of_plan(raw: dict, plan_path: Path) -> tuple[Crane, list[str]]:
    """The crane a plan was made for, and notes for the user.

    Version 2: the crane embedded in the plan; a note when the file it names (the built-in crane, or a
    path relative to the plan) is missing or has changed since planning. Version 1: the file it names
    ("default", a path relative to the plan or the working folder)."""
    src = str(plan_path)
    name = raw.get("crane")
    if name is not None and not isinstance(name, str):
        raise LiftplanError(f"crane must be a path or \"{BUILTIN_CRANE}\", got {name!r}", file=src, key="crane",
                            valid=f'"{BUILTIN_CRANE}" or the path of a crane parameter file (.toml) or URDF')
    named = _named_crane_file(name, plan_path)
    if raw.get("format") == "liftplan.plan/1":
        if named is None:
            raise LiftplanError(f"no crane file '{name}' (looked beside the plan and in the working folder)",
                                file=src, key="crane", valid="the path of a crane parameter file (.toml) or URDF")
        return load_crane(named), []
    kind, digest, text = _embedded(raw, src)
    label = name if name not in (None, "") else BUILTIN_CRANE
    notes = []
    if named is None:
        notes.append(f"crane file '{label}' not found beside the plan; checked against the crane embedded in it")
        source = f"{label} (embedded in {plan_path.name})"
    else:
        try:
            current = named.read_bytes()
        except OSError:
            current = b""
        if hashlib.sha256(current).hexdigest() != digest:
            what = "the built-in crane of this liftplan" if label == BUILTIN_CRANE else f"crane file '{named}'"
            notes.append(f"{what} has changed since planning; checked against the crane embedded in the plan "
                         f"(--crane {named} checks against the file as it is now)")
            source = f"{label} (embedded in {plan_path.name})"
        else:
            source = str(named)
    return crane_from_text(text, kind, source), notes


def _named_crane_file(name: str | None, plan_path: Path) -> Path | None:
    """The file a plan's `crane` names, where it exists: the built-in crane for "default" (or nothing),
    else the path as given, relative to the plan's folder first, then to the working folder."""
    if name in (None, "", BUILTIN_CRANE):
        return default_crane_path()
    p = Path(name)
    for candidate in ([p] if p.is_absolute() else [plan_path.parent / p, Path.cwd() / p]):
        if candidate.is_file():
            return candidate
    return None


def limit_shares(limits_active: list) -> dict[str, float]:
    """Fraction of the samples at which each limit binds, largest first."""
    names = [x for x in limits_active if x]
    shares = {name: names.count(name) / len(limits_active) for name in set(names)}
    return dict(sorted(shares.items(), key=lambda kv: (-kv[1], kv[0])))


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
