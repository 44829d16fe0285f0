"""Cylinder, slew drive and pump sizing for lift cases in sea states (`liftplan size`).

A cases file (examples/size_cases.toml, docs/formats.md) gives lift cases (pick-up and transport poses with a
load and a lift time, moved rest to rest by `planner.path.pose_to_pose`, or a plan.json), sea states (the one
`planner.sea.SeaState`, read by `planner.sea.read_sea`), the system pressure and the dynamic factors. For
every cylinder the smallest ISO 3320 bore and rod that carry the cases (`models.hydraulics.select_size`), the
slew drive, and the pump flow the lift times need with them (`models.limits`).

Sizing a lift to a duration (`size_to_duration`, `liftplan size --lift LIFT --duration T`): the fixed point of
planning the lift's motion at that duration on a crane and sizing that motion. The sized crane file
(`SizingReport.crane_file_text`, `liftplan size -o`) is the crane file sizing started from with the chosen
values written in place (`models.crane.edit_parameter_text`).
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from liftplan.models.crane import SIZED_HEADER_MARK, Crane, crane_from_text, edit_parameter_text
from liftplan.models.dynamics import inverse_dynamics
from liftplan.models.errors import LiftplanError
from liftplan.models.factors import checked_factor
from liftplan.models.files import number_array, parse_toml, read_toml
from liftplan.models.cylinder import Buckling, CylinderSizes, buckling_options
from liftplan.models.hydraulics import ISO_3320_BORES_MM, SingularTransmission, SizeRequirement, select_size
from liftplan.models.limits import SINGULAR_TRANSMISSION, Limits, factored_load, total_flow
from liftplan.models.params import UNITS, split_unit

from .lift import EXPOSURE_MARGIN, Lift, plan_lift_ocp
from .path import pose_to_pose
from .planfile import read_plan, validate_trajectory
from .progress import progress, step
from .sea import SeaState, read_sea
from .timing import PLANNING_SHARE, BaseEnvelope, SeaRows, envelope_torque_reserve, path_terms


_CASE_KEYS = {"name", "load_kg", "lift_time_s", "pickup", "transport", "plan"}
MAX_SIZING_SAMPLES = 10_000          # samples per lift case
MAX_SIZING_TABLES = 1000             # [[cases]] and [[sea_states]] each
LIFT_TIME_RANGE_S = (0.1, 3600.0)    # a lift case's duration
MAX_SIZING_EVALUATIONS = 2_000_000   # cases x sea states x samples: about a minute of inverse dynamics
_TOP_KEYS = {"pressure_bar", "daf", "load_factor", "samples", "dead_length_mm", "dead_length_per_bore",
             "buckling_safety_factor", "buckling_end_factor", "cases", "sea_states", "envelope"}


def _pose(crane: Crane, table, file: str, key: str) -> np.ndarray:
    if not isinstance(table, dict):
        raise LiftplanError("must be a table of joint values", file=file, key=key,
                            valid="{ slew_deg = 0, alpha_deg = 10, ..., tele_inner_mm = 0 }")
    q = np.full(crane.nq, np.nan)
    for k, value in table.items():
        stem, unit = split_unit(k)
        if stem not in crane.joint_names or unit not in ("deg", "mm", "m", None) or unit is None:
            raise LiftplanError(f"unknown joint key '{k}'", file=file, key=f"{key}.{k}",
                                valid=", ".join(f"{n}_deg or {n}_mm" for n in crane.joint_names))
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or abs(value) > 1e6:
            raise LiftplanError(f"must be a finite number, got {value!r}", file=file, key=f"{key}.{k}",
                                valid="|value| <= 1e6 in the key's unit")
        q[crane.joint_names.index(stem)] = value * UNITS[unit]
    missing = [n for n, x in zip(crane.joint_names, q) if np.isnan(x)]
    if missing:
        raise LiftplanError(f"missing joints {', '.join(missing)}", file=file, key=key,
                            valid="every joint: " + ", ".join(crane.joint_names))
    return q


@dataclass(frozen=True)
class SizingCase:
    name: str
    load_kg: float
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    # (exposure s, group budgets) of the probabilistic rows the motion was planned against (a plan at sea that
    # states them, `rows_of_plan`): in each sea state it is sized with each row's reserve along it, as the
    # planner held it (`_row_reserve`)
    rows_spent: tuple | None = None


@dataclass(frozen=True)
class NamedSea:
    """A sizing sea state: its name and the sea (None: calm water)."""

    name: str
    sea: SeaState | None = None
    exposure: float | None = None      # s the envelope holds over; None: the sea's own (else 3 hours)

    def base_motion(self, t: np.ndarray):
        """None in calm water, else the window at t of this sea's one seeded record (the same record, and the
        same window for the same times, as a lift planned in this sea from its start)."""
        return None if self.sea is None else self.sea.window(t)


@dataclass(frozen=True)
class SizingInput:
    path: str
    pressure: float
    daf: float
    load_factor: float
    dead_length: float
    dead_length_per_bore: float
    safety_factor: float
    end_factor: float | None
    cases: tuple[SizingCase, ...]
    sea_states: tuple[NamedSea, ...]
    # each case in every sea state (False), or case i in sea state i alone (True: a motion planned in that sea)
    paired: bool = False
    inputs: tuple[str, ...] = ()       # what the sizing read, for the sized crane file's header
    # True: the realised sea's forces and the envelope's on either side of the level-base forces over the
    # planners' share (toppra's view, at the sea's probability); False: the realised sea's at the full
    # capacities, as the check holds them, and for a motion planned against the probabilistic rows
    # (`SizingCase.rows_spent`) the level-base forces with each row's reserve over the planners' share
    # (cases file key `envelope`)
    envelope: bool = True

    def seas_of(self, i: int) -> tuple[NamedSea, ...]:
        """The sea states case i is sized in."""
        return (self.sea_states[i],) if self.paired else self.sea_states


def _number(table, key, default, where, src, check=lambda x: x > 0, valid="> 0", hi=1e9):
    x = table.get(key, default)
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or not check(x) \
            or not abs(x) <= hi:
        raise LiftplanError(f"{key} = {x!r}", file=src, key=f"{where}{key}",
                            valid=valid + (f", <= {hi:g}" if hi < 1e9 else ""))
    return float(x)


def _tables(raw, key, src):
    value = raw.get(key)
    if value is None:
        return None
    if not isinstance(value, list) or not all(isinstance(x, dict) for x in value):
        raise LiftplanError("must be a list of tables", file=src, key=key, valid=f"[[{key}]] tables")
    if len(value) > MAX_SIZING_TABLES:
        raise LiftplanError(f"{len(value)} tables", file=src, key=key, valid=f"at most {MAX_SIZING_TABLES}")
    return value


def _name_of(table, default, where, src):
    name = table.get("name", default)
    if not isinstance(name, str) or not name:
        raise LiftplanError(f"must be a non-empty string, got {name!r}", file=src, key=where + "name")
    return name


@dataclass(frozen=True)
class SizingOptions:
    """The sizing's settings of a cases (or seas) file: system pressure (Pa), the dead length of a cylinder
    (closed length - stroke = dead_length + dead_length_per_bore x bore) and the rod buckling factors."""

    pressure: float
    dead_length: float
    dead_length_per_bore: float
    safety_factor: float
    end_factor: float | None       # None: each cylinder's own (its crane file's buckling_end_factor)


def _read_options(raw: dict, src: str, crane: Crane) -> SizingOptions:
    pressure = _number(raw, "pressure_bar", crane.system.pressure / 1e5 if crane.system else 0.0, "", src,
                       hi=2000) * 1e5
    dead = _number(raw, "dead_length_mm", 150.0, "", src, lambda x: x >= 0, ">= 0", hi=1e5) * 1e-3
    dead_b = _number(raw, "dead_length_per_bore", 1.5, "", src, lambda x: x >= 0, ">= 0", hi=100)
    sf = _number(raw, "buckling_safety_factor", 3.5, "", src, lambda x: x >= 1, ">= 1", hi=100)
    ef = _number(raw, "buckling_end_factor", 1.0, "", src, hi=10) if "buckling_end_factor" in raw else None
    return SizingOptions(pressure, dead, dead_b, sf, ef)


def _read_sea_states(raw: dict, src: str, folder: Path) -> tuple[NamedSea, ...]:
    seas = []
    for i, s in enumerate(_tables(raw, "sea_states", src) or [{"name": "calm"}]):
        where = f"sea_states[{i}]."
        if "method" in s:      # a planner's key: read_sea takes it, sizing would ignore it
            raise LiftplanError("sizing takes each sea state's envelope on either side of the level-base forces; "
                                "method chooses what a planner plans against", file=src, key=where + "method",
                                valid="no method key in [[sea_states]]")
        if "hs_m" in s:
            sea = read_sea({k: x for k, x in s.items() if k != "name"}, src, where, folder)
            seas.append(NamedSea(_name_of(s, f"Hs {sea.hs:g} m", where, src), sea))
        else:
            for k in s:
                if k != "name":
                    raise LiftplanError("a sea state without hs_m is calm water and takes only a name", file=src,
                                        key=where + k, valid="name, or hs_m and tp_s with the sea keys")
            seas.append(NamedSea(_name_of(s, "calm", where, src)))
    return tuple(seas)


def file_sha256(path) -> str:
    """sha256 of a file's bytes (what a sized crane file's header names its inputs by)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def read_cases(path, crane: Crane) -> SizingInput:
    """Read a sizing cases file (see examples/size_cases.toml): lift cases (pick-up and transport poses with a
    load and a lift time, or a plan.json), sea states, pressure and factors."""
    path = Path(path)
    src = str(path)
    raw = read_toml(path, "cases file")
    for k in raw:
        if k not in _TOP_KEYS:
            raise LiftplanError("unknown key", file=src, key=k, valid=", ".join(sorted(_TOP_KEYS)))
    options = _read_options(raw, src, crane)
    daf = checked_factor("daf", raw.get("daf", 1.0), src)
    lf = checked_factor("load_factor", raw.get("load_factor", 1.0), src)
    samples = int(_number(raw, "samples", 101, "", src, lambda x: x >= 3 and x == int(x), "an integer >= 3",
                          hi=MAX_SIZING_SAMPLES))
    cases = []
    case_tables = _tables(raw, "cases", src)
    if not case_tables:
        raise LiftplanError("no lift cases", file=src, key="cases", valid="one or more [[cases]] tables")
    for i, c in enumerate(case_tables):
        where = f"cases[{i}]."
        for k in c:
            if k not in _CASE_KEYS:
                raise LiftplanError("unknown key", file=src, key=where + k, valid=", ".join(sorted(_CASE_KEYS)))
        name = _name_of(c, f"case {i + 1}", where, src)
        if "plan" in c:
            if not isinstance(c["plan"], str) or not c["plan"] or "\x00" in c["plan"]:
                raise LiftplanError(f"must be a file name, got {c['plan']!r}", file=src, key=where + "plan",
                                    valid="a plan.json relative to the cases file")
            plan = read_plan(path.parent / c["plan"], crane)
            for key, ours in (("daf", daf), ("load_factor", lf)):
                # sizing a planned motion with smaller factors than it was planned with undersizes the crane
                if ours < plan.design_factors[key]:
                    raise LiftplanError(f"the plan {c['plan']} was designed with {key} {plan.design_factors[key]:g}, "
                                        f"this file sizes with {ours:g}", file=src, key=key,
                                        valid=f">= {plan.design_factors[key]:g} (the plan's)")
            load = _number(c, "load_kg", plan.load_kg if plan.load_kg is not None else crane.load_mass, where, src,
                           lambda x: x >= 0, ">= 0", hi=1e6)
            cases.append(SizingCase(name, load, plan.t, plan.q, plan.v, plan.a, rows_of_plan(plan.raw, plan.path)))
            continue
        for k in ("pickup", "transport", "lift_time_s", "load_kg"):
            if k not in c:
                raise LiftplanError("missing key", file=src, key=where + k,
                                    valid="pickup, transport, lift_time_s, load_kg (or plan)")
        q0, q1 = _pose(crane, c["pickup"], src, where + "pickup"), _pose(crane, c["transport"], src, where + "transport")
        load = _number(c, "load_kg", None, where, src, lambda x: x >= 0, ">= 0", hi=1e6)
        lo, hi = LIFT_TIME_RANGE_S
        lift_time = _number(c, "lift_time_s", None, where, src, lambda x: x >= lo, f">= {lo:g} s", hi=hi)
        t, q, v, a = pose_to_pose(q0, q1, lift_time, samples)
        cases.append(SizingCase(name, load, t, q, v, a))
    seas = _read_sea_states(raw, src, path.parent)
    envelope = raw.get("envelope", True)
    if not isinstance(envelope, bool):
        raise LiftplanError(f"envelope = {envelope!r}", file=src, key="envelope",
                            valid="true (the sea's envelope as toppra plans, the default) or false (the realised "
                                  "sea alone, as the OCP plans)")
    evaluations = sum(c.t.size for c in cases) * len(seas)
    if evaluations > MAX_SIZING_EVALUATIONS:
        raise LiftplanError(f"{len(cases)} lift cases x {len(seas)} sea states x their samples = {evaluations} "
                            f"dynamics evaluations", file=src, key="samples",
                            valid=f"at most {MAX_SIZING_EVALUATIONS} (fewer samples, cases or sea states)")
    return SizingInput(src, options.pressure, daf, lf, options.dead_length, options.dead_length_per_bore,
                       options.safety_factor, options.end_factor, tuple(cases), seas,
                       inputs=(f"cases file {src} (sha256 {file_sha256(path)})",), envelope=envelope)


_SEAS_KEYS = {"pressure_bar", "dead_length_mm", "dead_length_per_bore", "buckling_safety_factor",
              "buckling_end_factor", "sea_states"}


def read_seas(path, crane: Crane) -> tuple[tuple[NamedSea, ...], SizingOptions]:
    """The sea states and sizing settings of a cases file for `liftplan size --lift ... --seas FILE`: its
    [[sea_states]] and pressure_bar, dead_length_mm, dead_length_per_bore, buckling_*; the lift file states
    the motion and its factors, so [[cases]], daf, load_factor and samples are refused."""
    path = Path(path)
    src = str(path)
    raw = read_toml(path, "seas file")
    for k in raw:
        if k not in _SEAS_KEYS:
            why = ("the lift file gives the motion and its factors (its daf, load_factor)"
                   if k in _TOP_KEYS else "unknown key")
            raise LiftplanError(why, file=src, key=k, valid=", ".join(sorted(_SEAS_KEYS)))
    if not _tables(raw, "sea_states", src):
        raise LiftplanError("no sea states", file=src, key="sea_states", valid="one or more [[sea_states]] tables")
    return _read_sea_states(raw, src, path.parent), _read_options(raw, src, crane)


PUMP_ROUNDING_TOLERANCE_LPM = 1e-3   # a flow this close above a whole l/min is that l/min (a planner's tolerance)


def pump_flow_rounded(needed: float, share: float = PLANNING_SHARE) -> int:
    """The pump flow (whole l/min) for a flow `needed` (m^3/s): needed / share (the planners keep
    PLANNING_SHARE of the pump; 1: the check's full pump), rounded up; within PUMP_ROUNDING_TOLERANCE_LPM above
    a whole l/min it stays there, so a motion planned on a pump of Q l/min that uses it to a solver's tolerance
    is sized to Q again."""
    return int(math.ceil(needed / share * 6e4 - PUMP_ROUNDING_TOLERANCE_LPM))


def _sea_text(sea: NamedSea) -> str:
    if sea.sea is None:
        return f"{sea.name} (calm)"
    s = sea.sea
    exposure = sea.exposure if sea.exposure is not None else s.exposure
    pedestal = ", ".join(f"{1e3 * x:g}" for x in s.pedestal)
    return (f"{sea.name} (Hs {s.hs:g} m, Tp {s.tp:g} s, gamma {s.gamma:g}, heading {s.heading_deg:g} deg, pedestal "
            f"[{pedestal}] mm, vessel {s.vessel or 'default'}, seed {s.seed}, start {s.start_time:g} s, probability "
            f"{s.probability:g}" + (f" over {exposure:g} s" if exposure is not None else " over 3 h") + ")")


def _raw_value(text: str, table: str, key: str, source: str):
    """The value of `key` in `[table]` of a parameter file's text, as written (None when absent)."""
    doc = parse_toml(text, source)
    for part in table.split("."):
        doc = doc.get(part, {}) if isinstance(doc, dict) else {}
    return doc.get(key) if isinstance(doc, dict) else None



@dataclass(frozen=True)
class SizingReport:
    crane: Crane
    inputs: SizingInput
    choices: tuple                     # models.hydraulics.SizeChoice per cylinder
    requirements: tuple                # models.hydraulics.SizeRequirement per cylinder
    pump_flow_needed: float            # m^3/s, the largest over cases and sea states with the chosen sizes
    pump_flow_by_case: dict            # "case / sea state" -> m^3/s
    slew: SlewChoice | None = None     # the slew drive (None: the crane has none)

    @property
    def ok(self) -> bool:
        return all(c.chosen is not None for c in self.choices) and (self.slew is None or self.slew.passed)

    @property
    def pump_share(self) -> float:
        """The share of the pump the flow needed may take: the planners' (`timing.PLANNING_SHARE`) with the
        sea's envelope, the check's full pump with the realised sea alone (`SizingInput.envelope`)."""
        return PLANNING_SHARE if self.inputs.envelope else 1.0

    @property
    def pump_flow_chosen(self) -> float:
        """The pump flow to write into the crane file (m^3/s): the flow needed over `pump_share`, rounded up to
        whole l/min (`pump_flow_lpm`)."""
        return pump_flow_rounded(self.pump_flow_needed, self.pump_share) * 1e-3 / 60

    @property
    def sizes(self) -> tuple:
        """What the sizing chose, comparable between sizings: (cylinder, bore_mm, rod_mm) each, the slew
        drive's bore (mm; None: no rack drive chosen), the pump flow (l/min) and the pressure (bar)."""
        cylinders = tuple((c.name, None if c.chosen is None else round(c.chosen.bore * 1e3, 3),
                           None if c.chosen is None else round(c.chosen.rod * 1e3, 3)) for c in self.choices)
        slew = None if self.slew is None or self.slew.chosen is None or self.slew.chosen.bore is None else \
            round(self.slew.chosen.bore * 1e3, 3)
        return cylinders, slew, pump_flow_rounded(self.pump_flow_needed, self.pump_share), round(self.inputs.pressure / 1e5, 6)

    def crane_values(self) -> dict[str, dict[str, float]]:
        """The crane file's keys this sizing sets, {table: {key: value in the key's unit}}: every cylinder's
        bore_mm and rod_mm, the rack slew drive's slew_bore_mm, the system's pressure_bar and pump_flow_lpm."""
        if not self.ok:
            raise LiftplanError("no crane file is written when a size is missing: " + "; ".join(
                [f"{c.name}: no standard size passes" for c in self.choices if c.chosen is None]
                + ([self.slew.text()] if self.slew is not None and not self.slew.passed else [])),
                file=self.inputs.path)
        values = {f"cylinders.{c.name}": {"bore_mm": c.chosen.bore * 1e3, "rod_mm": c.chosen.rod * 1e3}
                  for c in self.choices}
        if self.slew is not None and self.slew.chosen.bore is not None:
            values["rotary_support"] = {"slew_bore_mm": self.slew.chosen.bore * 1e3}
        values["system"] = {"pressure_bar": self.inputs.pressure / 1e5,
                            "pump_flow_lpm": float(pump_flow_rounded(self.pump_flow_needed, self.pump_share))}
        return values

    def header(self) -> list[str]:
        """The sized crane file's header comments: what was read (each input file with its sha256), the
        pressure, the factors, the sea states, and each value that changed."""
        i = self.inputs
        lines = ["sized by `liftplan size` (ISO 3320 bores and rods); its inputs:", *i.inputs,
                 f"pressure {i.pressure / 1e5:g} bar, DAF {i.daf:g}, load factor {i.load_factor:g}, "
                 + ("the sea's envelope at its probability and the realised sea" if i.envelope else
                    "the realised sea, and the probabilistic rows a motion was planned against (as the OCP plans)"),
                 "sea states: " + "; ".join(_sea_text(s) for s in i.sea_states)]
        changed = []
        for table, keys in self.crane_values().items():
            for key, value in keys.items():
                old = _raw_value(self.crane.source_text, table, key, self.crane.source)
                if old != value:
                    changed.append(f"{table}.{key} {'(none)' if old is None else f'{old:g}'} -> {value:g}")
        lines.append("changed: " + (", ".join(changed) if changed else "nothing"))
        return [f"{SIZED_HEADER_MARK} {line}" for line in lines]

    def crane_file_text(self) -> str:
        """The whole crane parameter file the sizing started from with the chosen sizes written in place
        (`models.crane.edit_parameter_text`: the user's comments and layout kept) and the header."""
        if self.crane.file_type != "toml":
            raise LiftplanError("a sized crane file is written from a crane parameter file", file=self.crane.source,
                                valid="a .toml crane parameter file")
        return edit_parameter_text(self.crane.source_text, self.crane_values(), self.crane.source, self.header())

    def to_dict(self) -> dict:
        def size(s):
            return None if s is None else {"bore_m": s.bore, "rod_m": s.rod, "push": s.push, "pull": s.pull,
                                           "buckling": s.buckling, "stroke": s.stroke, "margin": s.margin,
                                           "passed": s.passed, "reasons": list(s.reasons)}
        slew = None if self.slew is None else {
            "needed_Nm": self.slew.needed, "passed": self.slew.passed, "reasons": list(self.slew.reasons),
            "chosen_bore_m": None if self.slew.chosen is None else self.slew.chosen.bore,
            "chosen_torque_Nm": None if self.slew.chosen is None else self.slew.chosen.torque_capacity,
            "current_torque_Nm": self.slew.current.torque_capacity}
        return {"ok": self.ok, "pressure_Pa": self.inputs.pressure, "pump_flow_needed_m3s": self.pump_flow_needed,
                "pump_flow_chosen_m3s": self.pump_flow_chosen, "slew": slew,
                "pump_flow_by_case_m3s": self.pump_flow_by_case,
                "cylinders": {c.name: {"chosen": size(c.chosen), "next_smaller": size(c.next_smaller)}
                              for c in self.choices}}

    def format_table(self) -> str:
        lines = [f"sizing for {len(self.inputs.cases)} lift case(s) x {len(self.inputs.sea_states)} sea state(s) at "
                 f"{self.inputs.pressure / 1e5:.0f} bar, DAF {self.inputs.daf:g}, load factor {self.inputs.load_factor:g}",
                 f"  {'cylinder':<18} {'now':>8} {'chosen':>8} {'push':>6} {'pull':>6} {'buckl.':>6} {'stroke':>6} "
                 f"{'margin':>7}  next smaller fails because"]
        for c, cyl in zip(self.choices, self.crane.cylinders):
            now = f"{cyl.bore * 1e3:.0f}/{cyl.rod * 1e3:.0f}"
            nxt = ("none smaller in the series" if c.next_smaller is None else
                   f"{c.next_smaller.bore * 1e3:.0f}/{c.next_smaller.rod * 1e3:.0f}: " + "; ".join(c.next_smaller.reasons))
            if c.chosen is None:
                lines.append(f"  {c.name:<18} {now:>8} {'none':>8}  no standard size passes; largest tried {nxt}")
                continue
            s = c.chosen
            lines.append(f"  {c.name:<18} {now:>8} {s.bore * 1e3:.0f}/{s.rod * 1e3:.0f}".ljust(39) +
                         f"{100 * s.push:5.0f}% {100 * s.pull:5.0f}% {100 * s.buckling:5.0f}% {100 * s.stroke:5.0f}% "
                         f"{100 * s.margin:6.0f}%  {nxt}")
        if self.slew is not None:
            lines.append(f"  {self.slew.text()}")
        have = self.crane.system.pump_flow if self.crane.system else float("nan")
        lines.append(f"  pump flow needed for the lift times: {self.pump_flow_needed * 6e4:.1f} l/min, chosen "
                     f"{self.pump_flow_chosen * 6e4:.0f} l/min (the crane has {have * 6e4:.1f} l/min)")
        for k, x in self.pump_flow_by_case.items():
            lines.append(f"    {k}: {x * 6e4:.1f} l/min")
        return "\n".join(lines)


@dataclass(frozen=True)
class SlewChoice:
    """The slew drive against the largest torque the cases ask of it (N m, the sea's envelope included):
    for rack-and-pinion cylinders the smallest ISO 3320 bore that gives it (`chosen`), else whether the
    drive described (a motor, a torque rating) suffices."""

    needed: float
    current: object            # models.crane.SlewDrive
    chosen: object | None      # SlewDrive that passes (None: none)
    reasons: tuple = ()

    @property
    def passed(self) -> bool:
        return self.chosen is not None

    def text(self) -> str:
        need = f"needs {self.needed / 1e3:.1f} kN m"
        if self.chosen is None:
            return f"slew drive: {need}; " + "; ".join(self.reasons)
        return (f"slew drive: {need}; {self.chosen.describe()} gives {self.chosen.torque_capacity / 1e3:.1f} kN m "
                f"(now {self.current.describe()}, {self.current.torque_capacity / 1e3:.1f} kN m)")


def select_slew(slew, needed: float, pressure: float) -> SlewChoice:
    """The slew drive for a torque `needed` at `pressure` (`SlewChoice`)."""
    current = slew.at_pressure(pressure)
    if current.bore is not None:
        for bore_mm in ISO_3320_BORES_MM:
            drive = current.with_bore(bore_mm * 1e-3)
            if drive.torque_capacity >= needed:
                return SlewChoice(needed, current, drive)
        return SlewChoice(needed, current, None, (f"no ISO 3320 bore up to {ISO_3320_BORES_MM[-1]} mm on a pinion of "
                                                  f"{current.pinion_radius * 1e3:.0f} mm gives it",))
    if current.torque_capacity >= needed:
        return SlewChoice(needed, current, current)
    D = needed / (current.efficiency * pressure)
    if current.motor_displacement is not None:
        why = (f"{current.describe()} gives {current.torque_capacity / 1e3:.1f} kN m: it needs "
               f"{D * 2 * math.pi / current.gear_ratio * 1e6:.0f} cm3/rev (slew_motor_cm3)")
    else:
        why = f"it is rated {current.torque_capacity / 1e3:.1f} kN m (slew_torque_Nm)"
    return SlewChoice(needed, current, None, (why,))


def size_cylinders(crane: Crane, inputs: SizingInput, candidates=None) -> SizingReport:
    """For every cylinder, the smallest ISO 3320 bore with a matching rod that carries the rod forces of every
    lift case in every sea state both ways, does not buckle at the lengths where it pushes, and has the stroke
    the joint range needs (models.hydraulics.select_size); the slew drive for its torque (`select_slew`);
    then the pump flow the lift times need with them (every cylinder's and the slew's oil, `models.limits`).

    The forces are those of the realised sea and, as the planners see it, the level-base forces with the
    sea's envelope reserve on either side (`timing.envelope_torque_reserve`), over the planners' share of
    each capacity: a crane this passes can be planned by toppra in the same sea state."""
    names = [c.name for c in crane.cylinders]
    lim = crane.default_data().limits
    slew = crane.slew
    forces, lengths, labels, slew_torque, sized_cases = [], [], [], [], []
    for i, case in enumerate(progress(inputs.cases, "sizing: lift cases")):
        loaded = crane.with_load(case.load_kg * inputs.daf)
        L, J = lim.kinematics(case.q)
        singular = np.abs(J) < SINGULAR_TRANSMISSION
        if singular.any():
            i, k = (int(x) for x in np.argwhere(singular)[0])
            raise SingularTransmission(names[k], crane.cylinders[k].joint, float(J[i, k]), case.q[i], i,
                                       float(case.t[i]), crane.joint_names, file=inputs.path)
        level = factored_load(np.atleast_2d(inverse_dynamics(loaded, case.q, case.v, case.a)), inputs.load_factor)
        for sea in inputs.seas_of(i):
            tau = np.atleast_2d(inverse_dynamics(loaded, case.q, case.v, case.a, sea.base_motion(case.t)))
            tau = factored_load(tau, inputs.load_factor)
            reserve = factored_load(envelope_torque_reserve(loaded, case.q, BaseEnvelope.of_sea(sea.sea, sea.exposure),
                                                            v=case.v), inputs.load_factor)
            # the rod forces (models.limits); the envelope's reserve both ways, as toppra takes it
            F_level = lim.rod_forces(case.q, level, transmissions=J)
            R = np.abs(lim.rod_forces(case.q, reserve, transmissions=J))
            F_real = lim.rod_forces(case.q, tau, transmissions=J)
            if inputs.envelope:
                forces += [F_real, (F_level + R) / PLANNING_SHARE, (F_level - R) / PLANNING_SHARE]
                lengths += [L, L, L]
            elif case.rows_spent is not None and sea.sea is not None:
                # the level-base forces with each row's reserve both ways, as the OCP held them: over the
                # planners' share of each capacity, so that the motion is one the OCP may plan on these sizes
                row_torque = factored_load(_row_reserve(loaded, case, sea.sea), inputs.load_factor)
                held = np.abs(lim.rod_forces(case.q, row_torque, transmissions=J))
                forces += [F_real, (F_level + held) / PLANNING_SHARE, (F_level - held) / PLANNING_SHARE]
                lengths += [L, L, L]
            else:
                forces.append(F_real)
                lengths.append(L)
            sized_cases.append(case)
            labels.append(f"{case.name} / {sea.name}")
            if slew is not None:
                j = slew.joint_index
                slew_torque.append(np.abs(tau[:, j]))
                if inputs.envelope:
                    slew_torque.append((np.abs(level[:, j]) + reserve[:, j]) / PLANNING_SHARE)
                elif case.rows_spent is not None and sea.sea is not None:
                    slew_torque.append((np.abs(level[:, j]) + row_torque[:, j]) / PLANNING_SHARE)
    F, L = np.concatenate(forces), np.concatenate(lengths)
    own = buckling_options(crane)
    reqs, choices = [], []
    for k, cyl in enumerate(crane.cylinders):
        lo_hi = cyl.sweep(crane)[0]
        end = inputs.end_factor if inputs.end_factor is not None else own[cyl.name].end_factor
        req = SizeRequirement(cyl.name, F[:, k], L[:, k], (float(lo_hi.min()), float(lo_hi.max())),
                              cyl.retracted_length, cyl.stroke, inputs.pressure,
                              crane.system.cylinder_efficiency if crane.system else cyl.efficiency,
                              Buckling(end_factor=end, safety_factor=inputs.safety_factor),
                              inputs.dead_length, inputs.dead_length_per_bore)
        reqs.append(req)
        choices.append(select_size(req, candidates))
    slew_choice = None
    if slew is not None:
        slew_choice = select_slew(slew, float(np.max(np.concatenate(slew_torque), initial=0.0)), inputs.pressure)
    # the pump flow with the chosen sizes: every cylinder's and the slew drive's oil (models.limits)
    sized = {c.name: ((c.chosen or c.next_smaller).bore, (c.chosen or c.next_smaller).rod) for c in choices}
    chosen_limits = Limits.of(crane, sizes=CylinderSizes.from_crane(crane, inputs.pressure, sized),
                              slew=(slew_choice.chosen or slew_choice.current) if slew_choice else None)
    by_case = {}
    for label, case in zip(labels, sized_cases):
        by_case[label] = float(np.max(total_flow(chosen_limits.flows(case.q, case.v))))
    return SizingReport(crane, inputs, tuple(choices), tuple(reqs), max(by_case.values()), by_case, slew_choice)


# ----------------------------------------------------------------------------------------------
# Sizing to a duration: `liftplan size --lift LIFT.toml --duration T`
# ----------------------------------------------------------------------------------------------
FIRST_MOTION_SAMPLES = 201     # samples of the first motion sized (`size_to_duration`)
MAX_SIZINGS = 6                # sizings of the motion on the crane sized before, at most, before "did not settle"
DURATION_OBJECTIVE = "energy"  # the motion at the duration: the OCP's minimum cylinder work (planner.ocp)


@dataclass(frozen=True)
class DurationSizing:
    """The result of `size_to_duration`: the last sizing (of the motions planned on the crane it returns to
    when settled), the sizes of every sizing in order, and whether they settled (else `message` says why)."""

    report: SizingReport | None
    duration: float
    nodes: int
    history: tuple = ()
    settled: bool = False
    message: str = ""
    envelope: SizingReport | None = None   # the settled motions sized with the seas' envelopes (toppra's view)

    def envelope_text(self) -> str:
        """Whether the sized crane also carries the settled motions with each sea's envelope at its stated
        probability (as toppra plans), else what that would take."""
        if self.envelope is None or self.report is None:
            return ""
        if not self.envelope.ok:
            return "with each sea's envelope at its probability no standard size carries these motions"
        if _fits(self.envelope.sizes, self.report.sizes):
            return "the sized crane also carries these motions with each sea's envelope at its probability"
        return ("the sized crane holds these motions in the seas' realised windows and against the probabilistic rows "
                "they were planned with (their union bound along each plan: its plan.json); with each sea's envelope "
                f"at its probability they would take {_sizes_text(self.envelope.sizes)}")

    @property
    def ok(self) -> bool:
        return self.settled and self.report is not None and self.report.ok

    def to_dict(self) -> dict:
        return {**(self.report.to_dict() if self.report is not None else {"ok": False}), "ok": self.ok,
                "duration_s": self.duration, "intervals": self.nodes, "objective": DURATION_OBJECTIVE,
                "settled": self.settled, "sizings": len(self.history), "message": self.message,
                "envelope": self.envelope_text(),
                "envelope_sizes": None if self.envelope is None else _sizes_dict(self.envelope.sizes),
                "history": [_sizes_dict(x) for x in self.history]}


def _fits(needed: tuple, sized: tuple) -> bool:
    """Every bore, rod, the slew bore and the pump of `needed` no larger than those of `sized`."""
    (cn, sn, pn, _), (cs, ss, ps, _) = needed, sized
    return (all(b1 <= b2 and r1 <= r2 for (_, b1, r1), (_, b2, r2) in zip(cn, cs))
            and (sn is None or (ss is not None and sn <= ss)) and pn <= ps)


def _sizes_dict(sizes: tuple) -> dict:
    cylinders, slew, pump_lpm, pressure_bar = sizes
    return {"cylinders": {name: {"bore_m": None if b is None else b * 1e-3, "rod_m": None if r is None else r * 1e-3}
                          for name, b, r in cylinders},
            "slew_bore_m": None if slew is None else slew * 1e-3, "pump_flow_m3s": pump_lpm * 1e-3 / 60,
            "pressure_Pa": pressure_bar * 1e5}


def _sizes_text(sizes: tuple) -> str:
    cylinders, slew, pump_lpm, _ = sizes
    parts = [f"{name} {b:g}/{r:g}" if b is not None else f"{name} none" for name, b, r in cylinders]
    return ", ".join(parts + ([f"slew bore {slew:g}"] if slew is not None else []) + [f"pump {pump_lpm} l/min"])


def rows_of_plan(doc: dict, source: str | None = None) -> tuple | None:
    """(exposure s, group budgets) of the probabilistic rows a plan document states it was planned against
    (plan.json `sea_state.rows`), None for a plan made otherwise; a LiftplanError naming the key when the block
    is not what liftplan writes."""
    block = doc.get("sea_state")
    if not isinstance(block, dict) or block.get("method") != "rows":
        return None
    rows = block.get("rows")
    valid = "exposure_s > 0 and groups of positive budgets, as liftplan writes them"
    try:
        exposure = float(rows["exposure_s"])
        budgets = tuple(float(g["budget"]) for g in rows["groups"])
    except (KeyError, TypeError, ValueError):
        raise LiftplanError("cannot read the rows the plan was planned against", file=source,
                            key="sea_state.rows", valid=valid) from None
    if not (math.isfinite(exposure) and exposure > 0 and budgets and all(0 < b <= 1 for b in budgets)):
        raise LiftplanError(f"exposure {exposure:g} s, budgets {budgets}", file=source, key="sea_state.rows",
                            valid=valid)
    return exposure, budgets


def _row_reserve(loaded: Crane, case: SizingCase, sea: SeaState) -> np.ndarray:
    """(N, n) the joint torque the motion's probabilistic rows keep for the sea at its states: per joint the
    largest kappa_r sigma_r of its rows (`planner.timing.SeaRows.statistics` and `factor` in `sea`, the
    Coriolis part at the motion's joint velocities), as the OCP holds them (`planner.ocp.LiftOCP`)."""
    rows = loaded.default_data().limits.rows
    exposure, budgets = case.rows_spent
    spent = SeaRows.of_sea(sea, rows, exposure, budgets)
    sigma, rate = spent.statistics(loaded, rows, case.q, path_terms(loaded).sensitivities(case.q), case.v)
    held = spent.factor(rate) * sigma
    out = np.zeros_like(case.q)
    for r, row in enumerate(rows):
        out[:, row.joint] = np.maximum(out[:, row.joint], held[:, r])
    return out


def motion_at_duration(lift: Lift, crane: Crane, sea: SeaState | None, duration: float,
                       nodes: int) -> tuple[SizingCase | None, str]:
    """The lift's motion in `duration` s on `crane` in `sea` as `liftplan plan LIFT --method ocp --objective
    energy --duration T --nodes N` plans it (`planner.lift.plan_lift_ocp`: warm-started from toppra, the
    minimum cylinder work at that duration), as a sizing case read from its plan document as `read_plan`
    reads plan.json; (None, why) when it cannot be planned."""
    planned_lift = replace(lift, crane=crane, crane_source=crane.source, sea=sea)
    planned = plan_lift_ocp(planned_lift, DURATION_OBJECTIVE, duration, N=nodes)
    if not planned.feasible:
        return None, planned.message
    doc = planned.doc
    t, q, v, a = validate_trajectory(crane, *(number_array(doc[k], lift.source, k) for k in ("t", "q", "v", "a")),
                                     source=lift.source)
    return SizingCase(f"the lift in {duration:g} s", lift.load, t, q, v, a, rows_of_plan(doc)), ""


def size_to_duration(lift: Lift, duration: float, seas: tuple[NamedSea, ...] | None = None,
                     options: SizingOptions | None = None, nodes: int = 100, seas_source: str | None = None,
                     max_sizings: int = MAX_SIZINGS) -> DurationSizing:
    """The smallest ISO 3320 bores and rods, slew drive and pump flow with which the lift is done in
    `duration` s in each sea state of `seas` (None: the lift's own sea, or calm water), with the lift's DAF and
    load factor, as a fixed point of planning and sizing:

    1. the first motion: every joint together from pick-up to transport in `duration`, rest to rest
       (`planner.path.pose_to_pose`), sized in each sea with its realised forces and the level-base forces
       with the sea's envelope at its probability over its exposure (else EXPOSURE_MARGIN x the duration);
    2. the lift planned on that crane at the duration in each sea (`motion_at_duration`: the OCP's minimum
       cylinder work, against the sea's probabilistic rows as the lift's `[sea] method` says, or in its realised
       window) and sized again, each motion in its own sea with its realised forces at the full capacities
       (`SizingInput.envelope` False: what the check holds) and the level-base forces with the reserves of the
       rows it was planned against over the planners' share (what the OCP held);
    3. until a sizing returns the sizes of the crane its motions were planned on (at most `max_sizings`; else
       `settled` False and `message` names the last sizes).

    A motion planned on a crane passes its check there, so from step 2 on the sizes can only shrink, and they
    settle. The motion at the duration is sized, not the time-optimal one: toppra spends any new capacity on
    speed, so sizing its plan asks for more again (issue 24); and the OCP's motion is sized for what it was
    planned against, not for the envelope it does not see (sized for the envelope too, the
    minimum-energy motion spends what the envelope added and the sizes grow). `envelope` of the result: the
    settled motions sized with the envelopes too, which the result compares (`DurationSizing.envelope_text`).
    At the fixed point `liftplan plan LIFT --method ocp --objective energy --duration T --nodes N` on the sized
    crane plans the motion sized last, and sizing it (a `plan = "plan.json"` case, `envelope = false`) gives
    the same sizes."""
    crane = lift.crane
    if crane.file_type != "toml" or crane.system is None:
        raise LiftplanError("sizing needs a crane parameter file with hydraulic data", file=lift.source,
                            key="crane", valid="a .toml crane parameter file")
    if seas is None:
        seas = (NamedSea("the lift's sea", lift.sea) if lift.sea is not None else NamedSea("calm"),)
    options = options or _read_options({}, lift.source, crane)
    sized_in = tuple(replace(s, exposure=None if s.sea is None else
                             (s.sea.exposure if s.sea.exposure is not None else EXPOSURE_MARGIN * duration))
                     for s in seas)
    read = (f"lift file {lift.source} (sha256 {file_sha256(lift.source)}), {lift.load:g} kg in {duration:g} s: the "
            f"OCP's minimum-energy motion, {nodes} intervals",
            f"seas file {seas_source} (sha256 {file_sha256(seas_source)})" if seas_source else "the lift file's own sea")

    def motions(on: Crane):
        cases = []
        for s in seas:
            case, why = motion_at_duration(lift, on, s.sea, duration, nodes)
            if case is None:
                return None, f"{s.name}: {why}"
            cases.append(case)
        return tuple(cases), ""

    history: list = []
    # the first motion: every joint together from pick-up to transport in the duration, rest to rest
    # (`planner.path.pose_to_pose`, a [[cases]] lift_time_s case): it depends on the poses and the duration alone
    t, q, v, a = pose_to_pose(lift.pickup, lift.transport, duration, FIRST_MOTION_SAMPLES)
    cases = tuple(SizingCase(f"the lift in {duration:g} s", lift.load, t, q, v, a) for _ in seas)
    report = None
    for k in range(max_sizings):
        inputs = SizingInput(lift.source, options.pressure, lift.daf, lift.load_factor, options.dead_length,
                             options.dead_length_per_bore, options.safety_factor, options.end_factor, cases,
                             sized_in, paired=True, inputs=read, envelope=k == 0)
        report = size_cylinders(crane, inputs)
        history.append(report.sizes)
        if not report.ok:
            return DurationSizing(report, duration, nodes, tuple(history), False,
                                  f"sizing {k + 1}: no standard size carries the motion in {duration:g} s")
        if k and history[-1] == history[-2]:
            envelope = size_cylinders(crane, replace(inputs, envelope=True))
            return DurationSizing(report, duration, nodes, tuple(history), True, envelope=envelope)
        text = edit_parameter_text(crane.source_text, report.crane_values(), crane.source)
        sized = crane_from_text(text, "toml", crane.source).with_load(lift.load)
        with step(f"sizing to {duration:g} s: the motion on sizing {k + 1} ({_sizes_text(history[-1])})"):
            cases, why = motions(sized)
        if cases is None:
            return DurationSizing(report, duration, nodes, tuple(history), False,
                                  f"the lift cannot be planned in {duration:g} s on sizing {k + 1} "
                                  f"({_sizes_text(history[-1])}): {why}")
    last = " and ".join(_sizes_text(x) for x in history[-2:])
    return DurationSizing(report, duration, nodes, tuple(history), False,
                          f"the sizes did not settle in {max_sizings} sizing(s): the last "
                          f"{'two were' if len(history) > 1 else 'was'} {last}")
