"""plan.json (format `liftplan.plan/2`, docs/formats.md) and the human report beside it.

Every planner ends here: the trajectory, the crane it is for (named and embedded, so the plan can be
checked on any machine), the load, the sea state and the realised base motion it was checked against,
and the load blocks of `planner.check` (per-cylinder force, flow and utilisation, the pump), with the
planner's own record of which limit binds at each sample. Files are written atomically;
`read_plan` reads both format versions back.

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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from liftplan.models.basemotion import BaseMotion
from liftplan.models.crane import (Crane, crane_from_text, default_crane_path, is_prismatic, load_crane,
                                   write_atomic)
from liftplan.models.errors import LiftplanError
from liftplan.models.factors import checked_factor
from liftplan.models.files import number_array, read_json

PLAN_FORMAT = "liftplan.plan/2"     # written; read: PLAN_FORMATS
PLAN_FORMATS = ("liftplan.plan/1", PLAN_FORMAT)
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


def plan_document(report, method: str, v, a, *, sea_state: dict | None = None, base: BaseMotion | None = None,
                  limits_active: list | None = None, extra: dict | None = None) -> dict:
    """The plan.json object of a checked trajectory: `report` is its load check (`planner.check.CheckReport`
    of t, q, v, a with `base`), which gives the crane, the times, positions, the load and the load blocks.

    `base`, when given, is the base motion sampled at the plan's times (the same time axis) the loads were
    checked with. `limits_active` is the planner's own binding limit per sample (None: the check's).
    The document is a function of the inputs alone (the same inputs give the same file byte for byte):
    facts of one run (solve times) are not in it (`PlannedLift.solve_time_s`, the CLI's stderr and --json)."""
    crane, t, q = report.crane, report.t, report.q
    v, a = (np.asarray(x, dtype=float) for x in (v, a))
    load_kg = report.options["load_kg"]
    blocks = report.plan_blocks()
    if limits_active is not None:
        blocks["limits_active"] = list(limits_active)
    if report.swing is not None:          # a hanging load: the swing, drawn by the scene and the plots
        blocks["swing"] = swing_block(report.swing)
    joint_units = ["m" if is_prismatic(crane, j) else "rad" for j in range(crane.nq)]
    doc = {"format": PLAN_FORMAT, "method": method, "liftplan_version": _version(),
           **crane_reference(crane), "joint_names": list(crane.joint_names), "joint_units": joint_units,
           "interpolation": INTERPOLATION,
           "t": t.tolist(), "q": q.tolist(), "v": v.tolist(), "a": a.tolist(), "duration_s": float(t[-1] - t[0]),
           "load_kg": float(load_kg), "dynamic_factors": report.dynamic_factors, "sea_state": sea_state, "base_motion": None if base is None else base.to_dict(),
           **blocks}
    if extra:
        doc.update(extra)
    return doc


SWING_AFTER_PER_PERIOD = 32    # residual-swing samples plan.json keeps per shortest small-angle period, at least


def swing_block(swing) -> dict:
    """plan.json's `swing` block of a hanging load (docs/formats.md): the check's swing summary
    (`planner.swing.Swing.summary`) with the samples that draw it, SI: the pins hanging still at the end pose
    (`equilibrium_end_rad`), at the plan's own samples the pins' angles `q_rad` (N, p) and rates `v_rad_s`
    (N, p) and the swing angle from the vertical `angle_rad` (N,), and `after`, the residual swing from the
    set-down instant on (`t`, `q_rad`, `v_rad_s`, `angle_rad`): the integrator's steps thinned to
    every k-th, k the largest that keeps SWING_AFTER_PER_PERIOD samples per shortest small-angle period, the
    last one always kept. The scene and the plots draw the swing from this block alone."""
    t = np.asarray(swing.t_after, dtype=float)
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    shortest = float(np.min(swing.periods))
    stride = max(1, int(math.floor(shortest / SWING_AFTER_PER_PERIOD / dt + 1e-9))) if dt > 0 else 1
    keep = np.unique(np.r_[np.arange(0, t.size, stride), t.size - 1])
    return {**swing.summary(), "equilibrium_end_rad": np.asarray(swing.equilibrium_end, float).tolist(),
            "q_rad": np.asarray(swing.q, float).tolist(), "v_rad_s": np.asarray(swing.v, float).tolist(),
            "angle_rad": np.asarray(swing.angle, float).tolist(),
            "after": {"t": t[keep].tolist(), "q_rad": np.asarray(swing.q_after, float)[keep].tolist(),
                      "v_rad_s": np.asarray(swing.v_after, float)[keep].tolist(),
                      "angle_rad": np.asarray(swing.angle_after, float)[keep].tolist()}}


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


def validate_trajectory(crane: Crane, t, q, v, a, source: str | None = None):
    """t (N,), q, v, a (N, n) as float arrays, or a LiftplanError naming the key: shapes against the crane's
    joints, finite values, times that never decrease (a time repeated once where the acceleration jumps)."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 1:
        raise LiftplanError(f"t has shape {t.shape}", file=source, key="t", valid="a list of N >= 1 times (s)")
    arrays = []
    for key, x in (("q", q), ("v", v), ("a", a)):
        x = np.asarray(x, dtype=float)
        if x.ndim == 1 and t.size == 1:
            x = x[None, :]
        if x.shape != (t.size, crane.nq):
            raise LiftplanError(f"{key} has shape {list(x.shape)}, expected [{t.size}, {crane.nq}] (one row per time, "
                                f"joints {', '.join(crane.joint_names)})", file=source, key=key)
        arrays.append(x)
    for key, x in (("t", t), ("q", arrays[0]), ("v", arrays[1]), ("a", arrays[2])):
        bad = ~np.isfinite(x)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise LiftplanError(f"contains NaN or infinite values (first in row {row})", file=source, key=key,
                                valid="finite numbers")
    dt = np.diff(t)
    if t.size > 1 and np.any(dt < 0):
        i = int(np.argmax(dt < 0))
        raise LiftplanError(f"times must not decrease; t[{i + 1}] = {t[i + 1]:g} s after t[{i}] = {t[i]:g} s",
                            file=source, key="t", valid="increasing times (one repeat where the acceleration jumps)")
    repeated = dt == 0
    if repeated.any():
        # a repeated time stores an acceleration jump: the position and speed are one there
        q, v = arrays[0], arrays[1]
        jumps = np.flatnonzero(repeated)
        moved = ~(np.isclose(q[jumps], q[jumps + 1], rtol=0, atol=1e-12).all(axis=1)
                  & np.isclose(v[jumps], v[jumps + 1], rtol=0, atol=1e-12).all(axis=1))
        if np.any(repeated[1:] & repeated[:-1]) or moved.any():
            i = int(jumps[np.argmax(moved)] if moved.any() else np.flatnonzero(repeated[1:] & repeated[:-1])[0])
            raise LiftplanError(f"t[{i + 1}] = t[{i}] = {t[i]:g} s with a different q or v (or a third time)",
                                file=source, key="t", valid="a time repeated once, at an acceleration jump, "
                                                            "with the same q and v")
    return t, arrays[0], arrays[1], arrays[2]


@dataclass(frozen=True)
class Plan:
    """A validated plan.json: the crane it names, the trajectory, the payload, the base motion."""

    path: str
    crane: Crane
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    load_kg: float | None
    base: BaseMotion | None
    raw: dict
    notes: tuple[str, ...] = ()     # what the reader noticed (a crane file changed since planning, ...)
    # the DAF and load factor the plan was designed with (`dynamic_factors`; 1 and 1 when it states none)
    design_factors: dict = field(default_factory=lambda: {"daf": 1.0, "load_factor": 1.0})

    @property
    def interpolation(self) -> str | None:
        """How the samples are to be interpolated (`INTERPOLATION`); None: not stated."""
        value = self.raw.get("interpolation")
        return value if isinstance(value, str) else None


MAX_PLAN_SAMPLES = 1_000_000     # samples of a plan.json (a lift of hours at 100 Hz)


def read_plan(path, crane: Crane | None = None) -> Plan:
    """Read and validate a plan.json: format, joint names against the crane it names (or `crane`), shapes,
    NaN, strictly increasing times, payload, base motion. Every problem is a LiftplanError."""
    path = Path(path)
    src = str(path)
    raw = read_json(path, "plan")
    if not isinstance(raw, dict):
        raise LiftplanError("the plan must be a JSON object", file=src, valid=f'{{"format": "{PLAN_FORMAT}", ...}}')
    if raw.get("format") not in PLAN_FORMATS:
        raise LiftplanError(f"format {raw.get('format')!r}", file=src, key="format",
                            valid=" or ".join(f'"{f}"' for f in PLAN_FORMATS))
    for key in ("joint_names", "t", "q", "v", "a"):
        if key not in raw:
            raise LiftplanError("missing key", file=src, key=key, valid="joint_names, t, q, v, a (docs/formats.md)")
    notes: list[str] = []
    if crane is None:
        crane, notes = crane_of_plan(raw, path)
    names = raw["joint_names"]
    if not isinstance(names, list) or list(names) != list(crane.joint_names):
        theirs = names if isinstance(names, list) else [names]
        missing = [n for n in crane.joint_names if n not in theirs]
        extra = [n for n in theirs if n not in crane.joint_names]
        detail = (f"; not in the crane: {', '.join(map(str, extra))}" if extra else "") + \
                 (f"; missing: {', '.join(missing)}" if missing else "") + ("" if extra or missing else "; order differs")
        raise LiftplanError(f"joint names {theirs} are not those of crane '{crane.name}'{detail} (a trajectory from "
                            f"another crane?)", file=src, key="joint_names", valid=", ".join(crane.joint_names))
    arrays = [number_array(raw[k], src, k) for k in ("t", "q", "v", "a")]
    if arrays[0].size > MAX_PLAN_SAMPLES:
        raise LiftplanError(f"{arrays[0].size} samples", file=src, key="t", valid=f"at most {MAX_PLAN_SAMPLES}")
    t, q, v, a = validate_trajectory(crane, *arrays, source=src)
    load = raw.get("load_kg")
    if load is not None and (isinstance(load, bool) or not isinstance(load, (int, float)) or not math.isfinite(load)
                             or load < 0):
        raise LiftplanError(f"load_kg = {load!r}", file=src, key="load_kg", valid="a finite mass >= 0 (kg) or null")
    base = None
    if raw.get("base_motion") is not None:
        if not isinstance(raw["base_motion"], dict):
            raise LiftplanError("must be an object or null", file=src, key="base_motion")
        base = BaseMotion.from_dict(raw["base_motion"], source=f"{src}: base_motion")
    return Plan(src, crane, t, q, v, a, None if load is None else float(load), base, raw, tuple(notes),
                _design_factors(raw, src))


def plan_of_document(doc: dict, crane: Crane, source: str, load_kg: float) -> Plan:
    """A planner's plan.json document as `read_plan` would give it back (the trajectory, the payload, the
    design factors; the base motion is replayed from `sea_state`, not read): what the Monte Carlo replays
    without a file in between."""
    t, q, v, a = (np.asarray(doc[k], dtype=float) for k in ("t", "q", "v", "a"))
    return Plan(source, crane, t, q, v, a, float(load_kg), None, doc, (), _design_factors(doc, source))


def _design_factors(raw: dict, src: str) -> dict:
    """`dynamic_factors.daf` and `.load_factor` of a plan (`models.factors`), 1 and 1 for a plan without them."""
    block = raw.get("dynamic_factors")
    if block is None:
        return {"daf": 1.0, "load_factor": 1.0}
    if not isinstance(block, dict):
        raise LiftplanError("must be an object or null", file=src, key="dynamic_factors",
                            valid='{"daf": 1 .. 10, "load_factor": 1 .. 10, ...}')
    out = {}
    for key in ("daf", "load_factor"):
        out[key] = checked_factor(key, block.get(key, 1.0), src, f"dynamic_factors.{key}")
    return out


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


DEFAULT_VESSEL_TEXT = ("the analytic default box barge 80 x 18 x 5 m (strip theory, models.seakeeping.vessel."
                       "default_barge), the default: `vessel` in the lift's [sea] names an RAO table instead")


def vessel_rao_text(vessel: str | None) -> str:
    """The RAO source of a plan's sea, as the report states it: the default analytic barge, or the table."""
    return DEFAULT_VESSEL_TEXT if vessel in (None, "default") else f"the RAO table {vessel}"


def verdict_text(doc: dict, report, demonstration: str | None = None) -> str:
    """The report's first lines: the check's verdict in the realised window, the probability the plan was made
    to hold with (and how, or that it states none) and, when it was verified, its Monte Carlo demonstration
    (`demonstration`, `planner.montecarlo.MonteCarloReport.demonstration_text`), and the governing load limit
    with its margin apart from the joint speed that sets the pace."""
    sea = doc.get("sea_state")
    check = "PASS" if report.ok else "FAIL"
    ask = ("" if demonstration is not None else
           " Demonstrate it by independent seas: `liftplan check PLAN.json --monte-carlo auto`.")
    text = f"**Verdict: {check}** in the realised sea window the plan was checked in"
    if not sea:
        text += " (calm water)."
    elif sea.get("planned_against") == "probabilistic rows":
        rows = sea.get("rows", {})
        bound = rows.get("exceedance_union_bound")
        text += (f"; planned to hold every load limit with probability {sea['probability']:g} over its exposure "
                 f"of {sea['exposure_s']:.1f} s (the probabilistic load rows"
                 + (f"; along the plan the rows' union bound is {100 * bound:.2f} %" if bound is not None else "")
                 + ")." + ask)
    elif sea.get("planned_against") == "the envelope":
        text += (f"; planned to hold with probability {sea['probability']:g} over its exposure of "
                 f"{sea['exposure_s']:.1f} s (the envelope's box: a conservative bound)." + ask)
    else:
        text += "; planned against that one realisation: it states no probability for other seas."
    if demonstration is not None:
        text += f"\n\n**Monte Carlo:** {demonstration}."
    governing, pace = report.governing_load, report.governing_motion
    if governing is not None:
        text += (f"\n\n**Governing load limit:** {governing.name} at {100 * governing.utilisation_max:.1f} % "
                 f"(margin {100 * (1 - governing.utilisation_max):.1f} %); the pace is set by {pace.name} at "
                 f"{100 * pace.utilisation_max:.0f} %.")
    return text


def executable_text(doc: dict) -> str:
    """Which plan this is: the executable one (its first stage named), or one of piecewise-constant
    accelerations (a force step at every jump, which a valve-controlled crane cannot follow)."""
    block = doc.get("executable")
    if not block:
        return ("executable: no (piecewise-constant accelerations: the rod forces step where they jump; "
                "`liftplan plan --executable` plans the executable motion)")
    first = block["first_stage"]
    return (f"executable: **yes**, this is the executable plan (jerk-limited, every cylinder's force rate and its "
            f"jumps within the oil column's bounds), made from the {first['method']} plan of "
            f"{first['duration_s']:.2f} s; the verdict and the check are this plan's")


def shaping_text(doc: dict) -> str | None:
    """report.md's input shaping (plan.json `shaping`, `planner.shaping`): the shaper, where it was designed, what
    it costs and its sensitivity at the stated frequency error; None for an unshaped plan."""
    block = doc.get("shaping")
    if not block:
        return None
    seg = block["segments"][0]
    shaper, error = seg["shaper"], block["frequency_error"]
    at_error = ", ".join(f"{100 * x:.1f} % at {100 * float(k):+.0f} %" for k, x in seg["residual_fraction_at_error"].items())
    text = (f"input shaping: **{block['type'].upper()}** on the path parameter of each segment, designed at the load's "
            f"pendulum period {shaper['period_s']:.3f} s with damping ratio {shaper['damping_ratio']:.3f} (impulses at "
            + ", ".join(f"{x:.3f}" for x in shaper["impulse_times_s"]) + " s); the lift is "
            f"{block['added_s']:.2f} s longer than the toppra plan it shapes; the shaper's residual vibration at the "
            f"stated frequency error +- {100 * error:g} %: {at_error} of the unshaped")
    unshaped = block.get("unshaped_plan", {})
    if "residual_swing_rad" in unshaped:
        text += (f"; the unshaped toppra plan ({unshaped['duration_s']:.2f} s) leaves a residual swing of "
                 f"{math.degrees(unshaped['residual_swing_rad']):.2f} deg")
    return text


def dynamic_factor_lines(factors: dict) -> list[str]:
    """report.md's dynamic factors (plan.json `dynamic_factors`, `models.factors`): those the plan was designed
    and checked with, the standard's table DAF for the static hook load, and with the vessel moving each
    cylinder's time-domain factor."""
    lines = [f"- dynamic factors designed and checked with: DAF {factors['daf']:g} on the payload, load factor "
             f"{factors['load_factor']:g} on every actuator load"]
    table = factors.get("table_daf")
    if table:
        lines.append(f"- the in-air DAF table (DNV-ST-N001 / 0027/ND Table 5-1) for the static hook load of "
                     f"{factors['static_hook_load_kg']:.0f} kg: onshore {table['onshore']:.2f}, inshore "
                     f"{table['inshore']:.2f}, offshore {table['offshore']:.2f}")
    measured = factors.get("time_domain_daf")
    if measured:
        lines.append("- time-domain dynamic factor in the realised sea (peak rod force over the same poses held "
                     "still): " + ", ".join(f"{name} {x:.2f}" if x is not None else f"{name} -"
                                             for name, x in measured.items()))
    return lines


def report_markdown(doc: dict, report, title: str = "Lift plan", demonstration: str | None = None) -> str:
    """report.md: what was planned, how long it takes, what limits it, every cylinder's worst instant (and the
    Monte Carlo demonstration of a verified plan, `verdict_text`)."""
    lines = [f"# {title}", "", verdict_text(doc, report, demonstration), "", f"- crane: `{doc['crane']}`",
             f"- method: {doc['method']}", f"- payload: {doc['load_kg']:.0f} kg",
             f"- lift time: **{doc['duration_s']:.2f} s**"]
    lines.append(f"- {executable_text(doc)}")
    shaping = shaping_text(doc)
    if shaping is not None:
        lines.append(f"- {shaping}")
    if getattr(report, "swing", None) is not None:
        lines.append(f"- residual swing after set-down (the check's simulation of the hanging load): "
                     f"{math.degrees(report.swing.summary()['residual']['angle_max_rad']):.2f} deg from plumb")
    factors = doc.get("dynamic_factors")
    if factors:
        lines += dynamic_factor_lines(factors)
    sea = doc.get("sea_state")
    if sea:
        lines.append(f"- sea: Hs {sea['hs_m']:g} m, Tp {sea['tp_s']:g} s, gamma {sea['gamma']:g}, "
                     f"wave direction {sea['heading_deg']:g} deg, pedestal {sea['pedestal_m']} m from G, "
                     f"realisation seed {sea['seed']} from t = {sea['start_time_s']:g} s")
        lines.append(f"- vessel RAOs: {vessel_rao_text(sea.get('vessel'))}")
        env = sea.get("envelope")
        if env and sea.get("planned_against") == "the envelope":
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
    if getattr(report, "oil_column", None) is not None:
        lines += ["", "The oil column (undamped, `models.compliance`; reported beside the rigid loads the verdict is on):",
                  "", "| cylinder | natural frequency (Hz) | compliant / rigid peak force | force rate, of its bound | "
                  "force steps |", "| --- | --- | --- | --- | --- |"]
        for c in report.compliance_summary():
            f, fr = c["natural_frequency_range_Hz"], c["force_rate"]
            ratio = f"{100 * c['peak_ratio']:.1f} %" if c["peak_ratio"] is not None else "-"
            lines.append(f"| {c['name']} | {f[0]:.1f} .. {f[1]:.1f} | {ratio} | {100 * fr['utilisation_max']:.1f} % | "
                         f"{fr['steps']} |")
    pump = doc["pump"]
    lines += ["", f"Pump: peak {max(pump['flow_m3s']) * 6e4:.1f} l/min of {pump['capacity_m3s'] * 6e4:.1f} l/min.",
              "", f"Check against every limit with the exact dynamics: {'PASS' if report.ok else 'FAIL'}."]
    return "\n".join(lines) + "\n"
