"""The lift description file (TOML) a crane engineer writes: crane, pick-up and transport pose, load,
sea state, limits. Read once, checked key by key, converted to SI.

    crane = "default"                   # or a parameter file / URDF, relative to this file
    load_kg = 1000.0
    [pickup]                            # joint values: <joint>_deg (revolute) or <joint>_mm (prismatic);
    alpha_deg = 0.0                     #   joints not given are 0 (or their nearest limit)
    phi_deg = 45.0
    tele_middle_mm = 1800.0
    [transport]                         # or: load_position_mm = [x, y, z] (inverse kinematics)
    alpha_deg = 40.0
    [sea]                               # optional; without it the sea is calm
    hs_m = 2.0
    tp_s = 8.0
    probability = 0.99                  # the envelope holds over the exposure with this probability
    exposure_s = 60.0                   # optional; default: the lift's own duration
    method = "rows"                     # the planners plan against the probabilistic load rows (issue 20,
                                        #   the default), or "box": the envelope's box (toppra), or
                                        #   "realisation": the realised window itself (the OCP; no probability)
    daf = 1.3                           # optional (default 1): dynamic amplification factor on the payload
    load_factor = 1.0                   # optional (default 1): factor on every actuator load (models.factors)
    executable = true                   # optional: plan a motion a valve-controlled crane can run (issue 22)
    shaping = "zvd"                     # optional (default "none"): toppra's plan input-shaped at the hanging
                                        #   load's pendulum frequency, "zv", "zvd" or "ei" (planner.shaping)
    shaping_frequency_error = 0.2       # optional: the +- frequency error the shaper's sensitivity is stated at
    shaping_tolerance = 0.05            # optional: the EI shaper's residual vibration tolerance V
    swing_length_error = 0.2            # optional (default 0): the OCP sets the load down still also for a
                                        #   pendulum this fraction shorter and longer (planner.ocp.SwingOCP)
    [limits]                            # optional
    gridpoints = 200
    pressure_rate_bar_s = 200.0         # optional: the fastest chamber pressure change (the executable plan)
    [[keep_out]]                        # optional boxes the load and boom tip must stay out of
    name = "rail"
    lower_mm = [...]
    upper_mm = [...]
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from liftplan.models.crane import Crane, load_crane
from liftplan.models.errors import LiftplanError
from liftplan.models.factors import checked_factor
from liftplan.models.files import read_toml
from liftplan.models.limits import RING_SHARE
from liftplan.models.params import UNITS, split_unit

from .check import check_trajectory
from .infeasibility import ExceededLimit, Infeasibility, from_check, keep_out_violations, suggestion
from .ocp import ExecutableOCP, LiftOCP, SwingOCP
from .path import KeepOutBox, LiftPath, pose_to_pose, solve_ik, synchronous_lift, telescope_joints
from .montecarlo import monte_carlo_auto, residual_swing
from .shaping import DEFAULT_EI_TOLERANCE, DEFAULT_FREQUENCY_ERROR, SHAPERS, shape, shaping_block
from .planfile import motion_rows, plan_document, plan_of_document
from .sea import SeaState, number, read_sea, unknown_key, vector
from .timing import (PLANNING_SHARE, BaseEnvelope, SeaRows, TimedLift, default_constraints, load_channels_of_sea,
                     plan_time_optimal, respend, row_exceedance)

TOPPRA_ROWS_PER_INTERVAL = 2     # plan rows per toppra gridpoint interval (both ends and the midpoint)
OCP_ROWS_PER_INTERVAL = 4        # plan rows per OCP interval

TOP_KEYS = {"crane", "load_kg", "daf", "load_factor", "description", "pickup", "transport", "sea", "limits",
            "keep_out", "method", "executable", "shaping", "shaping_frequency_error", "shaping_tolerance",
            "swing_length_error"}
LIMIT_KEYS = {"gridpoints": 200, "capacity_factor": 1.0, "pressure_rate_bar_s": None}
MAX_PRESSURE_RATE_BAR_S = 1e6   # bar/s: beyond this a pressure-rate limit is a typo (no valve is that fast)
MAX_GRIDPOINTS = 5000
MAX_LOAD_KG = 1e6
MAX_KEEP_OUT = 100
MAX_LOAD_OVER_RATED = 1.5    # a load_kg above this times the crane's rated load is taken as a typo (exit 2)


@dataclass(frozen=True)
class Lift:
    source: str
    crane_source: str
    crane: Crane
    load: float
    pickup: np.ndarray
    transport: np.ndarray
    sea: SeaState | None
    gridpoints: int = 200
    capacity_factor: float = 1.0
    keep_out: tuple[KeepOutBox, ...] = field(default_factory=tuple)
    daf: float = 1.0             # the lift's design factors (`models.factors`)
    load_factor: float = 1.0
    executable: bool = False              # plan the executable motion (issue 22, `plan_lift_executable`)
    pressure_rate: float | None = None    # Pa/s, `[limits] pressure_rate_bar_s`: the executable plan's (None: none)
    shaping: str = "none"                 # toppra's plan input-shaped (`plan_lift_shaped`): none, zv, zvd, ei
    shaping_frequency_error: float = DEFAULT_FREQUENCY_ERROR   # the shaper's sensitivity is stated at +- this
    shaping_tolerance: float = DEFAULT_EI_TOLERANCE            # the EI shaper's V_tol
    swing_length_error: float = 0.0       # the swing OCP's pendulum lengths (1 -+ this) beside the nominal

    def path(self) -> LiftPath:
        return synchronous_lift(self.crane, self.pickup, self.transport)

    @cached_property
    def planning_crane(self) -> Crane:
        """The crane as every planner sees this lift: the payload times its DAF, its load factor on every
        actuator load (`Crane.with_design_factors`); `crane` itself carries the payload as it is."""
        return self.crane.with_design_factors(self.daf, self.load_factor)

    def check(self, t, q, v, a, base=None, **options):
        """The load check of a motion of this lift (`planner.check.check_trajectory`, other options passed on):
        its payload, with its design factors."""
        return check_trajectory(self.crane, t, q, v, a, base, load_kg=self.load, daf=self.daf,
                                load_factor=self.load_factor, **options)


def _unknown(table: dict, allowed, file: str, prefix: str = "") -> None:
    """A key not in `allowed` is an error naming the key it most likely means: the same quantity with its
    unit (`alpha_mm` -> `alpha_deg`), else the closest spelling (`tp` -> `tp_s`, `laod_kg` -> `load_kg`)."""
    for key in table:
        if key not in allowed:
            stem, _ = split_unit(key)
            near = [a for a in allowed if split_unit(a)[0] == stem]
            if near:
                raise LiftplanError(f"unknown key (wrong or missing unit: write '{near[0]}')", file=file,
                                    key=prefix + key, valid=", ".join(sorted(allowed)))
            raise unknown_key(key, allowed, file, prefix)


def _pose(crane: Crane, table, file: str, name: str) -> np.ndarray | None:
    if not isinstance(table, dict):
        raise LiftplanError("must be a table of joint values", file=file, key=name)
    prismatic = set(telescope_joints(crane))
    keys = {f"{j}_{'mm' if i in prismatic else 'deg'}": i for i, j in enumerate(crane.joint_names)}
    if "load_position_mm" in table:
        if len(table) != 1:
            raise LiftplanError("give either joint values or load_position_mm, not both", file=file, key=name)
        return None
    _unknown(table, set(keys) | {"load_position_mm"}, file, name + ".")
    q = crane.neutral()
    for key, i in keys.items():
        if key in table:
            unit = split_unit(key)[1]
            q[i] = number(table[key], file, f"{name}.{key}", lo_inclusive=-1e6, hi=1e6) * UNITS[unit]
    for i, joint in enumerate(crane.joint_names):
        if not crane.lower[i] - 1e-9 <= q[i] <= crane.upper[i] + 1e-9:
            scale = 1e3 if i in prismatic else 180 / math.pi
            raise LiftplanError(f"{q[i] * scale:.6g} lies outside the joint's limits", file=file,
                                key=f"{name}.{joint}_{'mm' if i in prismatic else 'deg'}",
                                valid=f"{crane.lower[i] * scale:.6g} .. {crane.upper[i] * scale:.6g}")
    return q


def rated_load(crane: Crane) -> float | None:
    """The crane's rated load (kg; `[load] rated_kg` of its parameter file), None when it states none (a URDF)."""
    load = (crane.parameters or {}).get("load") or {}
    rated = load.get("rated")
    return float(rated) if rated else None


def check_load_against_rating(crane: Crane, load: float, file: str | None = None, key: str = "load_kg") -> None:
    """A load above MAX_LOAD_OVER_RATED times the crane's rated load is a LiftplanError: a typo (a digit too
    many, another unit) far likelier than a lift the crane is meant for."""
    rated = rated_load(crane)
    if rated is not None and load > MAX_LOAD_OVER_RATED * rated:
        raise LiftplanError(f"{load:g} kg is {load / rated:.3g} x the crane's rated load of {rated:g} kg (rated_kg of "
                            f"{crane.source}): a digit too many, or another unit?", file=file, key=key,
                            valid=f"0 .. {MAX_LOAD_OVER_RATED:g} x the rated load = {MAX_LOAD_OVER_RATED * rated:g} kg "
                                  "(a heavier load: raise rated_kg in the crane file, or size the crane for it: "
                                  "liftplan size)")


def default_lift_file() -> Path:
    """The built-in lift: the paper's synchronous lift of the rated load on the default crane and vessel."""
    return Path(__file__).resolve().parent / "data" / "default_lift.toml"


def read_lift(path: str | Path | None = None) -> Lift:
    """Read and check a lift description; resolve the crane, the poses (IK for a load position) and the sea."""
    path = Path(path) if path is not None else default_lift_file()
    file = str(path)
    raw = read_toml(path, "lift file")
    _unknown(raw, TOP_KEYS, file)
    for key in ("pickup", "transport"):
        if key not in raw:
            raise LiftplanError("missing table", file=file, key=key)
    for key in ("sea", "limits"):
        if key in raw and not isinstance(raw[key], dict):
            raise LiftplanError("must be a table", file=file, key=key, valid=f"[{key}] with its keys")
    if not isinstance(raw.get("keep_out", []), list) or not all(isinstance(b, dict) for b in raw.get("keep_out", [])):
        raise LiftplanError("must be a list of tables", file=file, key="keep_out",
                            valid="[[keep_out]] tables with name, lower_mm, upper_mm")
    if len(raw.get("keep_out", [])) > MAX_KEEP_OUT:
        raise LiftplanError(f"{len(raw['keep_out'])} boxes", file=file, key="keep_out",
                            valid=f"at most {MAX_KEEP_OUT} [[keep_out]] boxes")
    crane_key = raw.get("crane", "default")
    if not isinstance(crane_key, str):
        raise LiftplanError("must be a file name or \"default\"", file=file, key="crane")
    crane_path = None if crane_key == "default" else (path.parent / crane_key)
    crane = load_crane(crane_path)
    load = number(raw.get("load_kg", crane.load_mass), file, "load_kg", lo_inclusive=0.0, hi=MAX_LOAD_KG)
    check_load_against_rating(crane, load, file)
    crane = crane.with_load(load)
    pickup = _pose(crane, raw["pickup"], file, "pickup")
    if pickup is None:
        raise LiftplanError("the pick-up pose must be given as joint values", file=file, key="pickup")
    transport = _pose(crane, raw["transport"], file, "transport")
    if transport is None:
        target = vector(raw["transport"]["load_position_mm"], file, "transport.load_position_mm", 1e-3, bound=1e6)
        tele = telescope_joints(crane)
        # the paper's transport position: sections retracted, found by IK on the other joints
        locked = {i: float(crane.lower[i]) for i in tele}
        seed = pickup.copy()
        seed[tele] = crane.lower[tele]
        transport = solve_ik(crane, target, seed, locked=locked)
    sea = read_sea(raw["sea"], file, "sea.", path.parent) if "sea" in raw else None
    limits = raw.get("limits", {})
    _unknown(limits, set(LIMIT_KEYS), file, "limits.")
    gridpoints = number(limits.get("gridpoints", LIMIT_KEYS["gridpoints"]), file, "limits.gridpoints", lo=9,
                         integer=True, hi=MAX_GRIDPOINTS)
    capacity_factor = number(limits.get("capacity_factor", 1.0), file, "limits.capacity_factor", lo=0.0)
    if capacity_factor > 1.0:
        raise LiftplanError("must lie in (0, 1]", file=file, key="limits.capacity_factor")
    pressure_rate = limits.get("pressure_rate_bar_s")
    if pressure_rate is not None:
        pressure_rate = number(pressure_rate, file, "limits.pressure_rate_bar_s", lo=0.0,
                               hi=MAX_PRESSURE_RATE_BAR_S) * UNITS["bar_s"]
    executable = raw.get("executable", False)
    if not isinstance(executable, bool):
        raise LiftplanError(f"must be true or false, got {executable!r}", file=file, key="executable",
                            valid="true (plan the executable motion) or false")
    boxes = []
    for k, box in enumerate(raw.get("keep_out", [])):
        _unknown(box, {"name", "lower_mm", "upper_mm"}, file, f"keep_out[{k}].")
        lower = vector(box.get("lower_mm"), file, f"keep_out[{k}].lower_mm", 1e-3)
        upper = vector(box.get("upper_mm"), file, f"keep_out[{k}].upper_mm", 1e-3)
        if np.any(upper <= lower):
            raise LiftplanError("upper corner must lie above the lower in x, y and z", file=file,
                                key=f"keep_out[{k}].upper_mm")
        name = box.get("name", f"box {k + 1}")
        if not isinstance(name, str) or not name:
            raise LiftplanError(f"must be a non-empty string, got {name!r}", file=file, key=f"keep_out[{k}].name")
        boxes.append(KeepOutBox(name, tuple(lower), tuple(upper)))
    daf = checked_factor("daf", raw.get("daf", 1.0), file)
    load_factor = checked_factor("load_factor", raw.get("load_factor", 1.0), file)
    shaping = raw.get("shaping", "none")
    check_shaping(crane, shaping, file, "shaping")
    frequency_error = number(raw.get("shaping_frequency_error", DEFAULT_FREQUENCY_ERROR), file,
                             "shaping_frequency_error", lo_inclusive=0.0, hi=MAX_FREQUENCY_ERROR)
    tolerance = number(raw.get("shaping_tolerance", DEFAULT_EI_TOLERANCE), file, "shaping_tolerance", lo=0.0,
                       hi=MAX_EI_TOLERANCE)
    length_error = number(raw.get("swing_length_error", 0.0), file, "swing_length_error", lo_inclusive=0.0,
                          hi=MAX_SWING_LENGTH_ERROR)
    if length_error > 0 and crane.hanging is None:
        raise LiftplanError(f"swing_length_error = {length_error:g} on the crane '{crane.name}', which holds its load "
                            "rigidly: there is no pendulum", file=file, key="swing_length_error",
                            valid="0 on this crane; a fraction on a crane with [tip] hanging = true")
    return Lift(file, crane.source, crane, load, pickup, transport, sea, gridpoints, capacity_factor, tuple(boxes),
                daf, load_factor, executable, pressure_rate, shaping, frequency_error, tolerance, length_error)


MAX_SWING_LENGTH_ERROR = 0.5    # swing_length_error: a fraction of the pendulum's length, below 1


MAX_FREQUENCY_ERROR = 0.9    # shaping_frequency_error: a fraction of the design frequency, below 1
MAX_EI_TOLERANCE = 0.5       # shaping_tolerance: the EI shaper's V, a fraction


def check_shaping(crane: Crane, shaping: str, file: str | None, key: str) -> None:
    """Input shaping needs a hanging load (`Crane.hanging`): on a rigid-load crane a LiftplanError naming the key
    (the crane has no pendulum to shape for; what would be valid)."""
    if not isinstance(shaping, str) or shaping not in SHAPERS:
        raise LiftplanError(f"unknown shaper {shaping!r}", file=file, key=key, valid=", ".join(SHAPERS))
    if shaping != "none" and crane.hanging is None:
        raise LiftplanError(f"shaping = {shaping!r} on the crane '{crane.name}', which holds its load rigidly: there "
                            "is no pendulum to shape for", file=file, key=key,
                            valid=f'"none" on this crane; {", ".join(SHAPERS[1:])} on a crane with [tip] hanging = '
                                  "true (urdf/hanging_crane.toml)")


@dataclass
class PlannedLift:
    """A planned lift: plan.json's content, the load check behind it, and the planner's own result.

    An infeasible lift is a result too: `feasible` False, `message` says why, `doc` holds only the method,
    `feasible` and `message`, and `check` is None. `solve_time_s` is a fact of this run, not of the inputs:
    it is kept out of `doc` (plan.json is the same file for the same inputs)."""

    doc: dict
    check: object            # planner.check.CheckReport, None when the lift is infeasible
    result: object           # the planner's result (planner.timing.TimedLift, planner.ocp.OCPResult)
    solve_time_s: float | None = None     # the planner's wall time (s)
    first_stage: "PlannedLift | None" = None   # an executable plan's first stage (`plan_lift_executable`)

    @classmethod
    def infeasible(cls, method: str, result) -> "PlannedLift":
        return cls({"method": method, "feasible": False, "message": result.message}, None, result)

    @property
    def feasible(self) -> bool:
        return self.check is not None

    @property
    def message(self) -> str:
        return "" if self.feasible else self.result.message

    @property
    def ok(self) -> bool:
        """Planned, and the plan holds every limit in the check."""
        return self.feasible and self.check.ok


def sea_motion(lift: Lift, times: np.ndarray):
    """The realised base motion of the lift's sea state at the plan's times (`SeaState.window`)."""
    return lift.sea.window(times)


def sea_envelope(lift: Lift, exposure: float | None = None):
    """The toppra envelope of the lift's sea state (`timing.BaseEnvelope.of_sea`): the extremes over
    ``exposure`` (s; default the lift file's exposure_s) at the lift's non-exceedance probability. With
    `[sea] method = "rows"` the plan keeps the probabilistic rows' reserves instead (`sea_rows`); plan.json
    still states this envelope, the box the sea's channels stay in."""
    return BaseEnvelope.of_sea(lift.sea, exposure)


def sea_rows(lift: Lift, exposure: float, group_budgets=None, spectrum=None) -> SeaRows:
    """The probabilistic load rows of the lift's sea (`timing.SeaRows`) over ``exposure`` at the lift's
    probability; ``group_budgets`` None: spent evenly over the groups of rows; ``spectrum`` the sea's
    load-channel spectrum when the caller has it."""
    rows = lift.planning_crane.default_data().limits.rows
    spectrum = spectrum if spectrum is not None else load_channels_of_sea(lift.sea)
    return SeaRows.of(spectrum, rows, exposure, lift.sea.probability, group_budgets)


def sea_state_block(lift: Lift, exposure: float, envelope, rows: SeaRows | None = None,
                    exceedance=None) -> dict | None:
    """plan.json's `sea_state`: the lift file's sea, the exposure and probability the envelope holds for and
    the envelope's half-widths (base axes, SI); planned with the probabilistic rows, also `method` "rows" and
    `rows` (`SeaRows.to_dict`: each group's budget, and ``exceedance`` (G,) its probability along the plan
    with their sum, the union bound of the plan's exceedance)."""
    if lift.sea is None:
        return None
    block = lift.sea.to_dict()
    block.update({"exposure_s": float(exposure),
                  "exposure_from": "lift file" if lift.sea.exposure is not None else "lift duration",
                  "envelope": envelope.to_dict(), "planned_against": "the envelope"})
    if rows is not None:
        limits = lift.planning_crane.default_data().limits
        entry = rows.to_dict(limits.rows)
        if exceedance is not None:
            for group, p in zip(entry["groups"], exceedance):
                group["exceedance_along_plan"] = float(p)
            entry["exceedance_union_bound"] = float(min(1.0, np.sum(exceedance)))
        block.update({"method": "rows", "planned_against": "probabilistic rows", "rows": entry})
    return block


def _ocp_sea_state(lift: Lift) -> dict | None:
    """The OCP planned in the realised window itself (`[sea] method = "realisation"`): no envelope, no
    probability of its own."""
    if lift.sea is None:
        return None
    return {**lift.sea.to_dict(), "probability": None, "envelope": None, "method": "realisation",
            "planned_against": "the realised window at start_time_s (liftplan check --monte-carlo for other seas)"}


EXPOSURE_MARGIN = 1.05   # the envelope is for 5 % more than the lift's duration, so one re-plan usually settles
# The probabilistic rows' budgets: 1 - p spent evenly over the groups of rows for the first plan, then spent
# again from each group's exceedance probability along the plan before, ROW_RESPENDS times. Spending only
# tells the rows that can bind from those that cannot (`spend_probability`): the first re-spend gives the
# binding rows of the even split nearly all of 1 - p; the faster plan may bring another row to bind, which the
# second re-spend lets share; on the lifts tried, a third changes the duration by less than 0.1 %. A fixed
# number keeps the plan the same for the same inputs and its cost bounded (3 plans).
ROW_RESPENDS = 2


def _settle_exposure(lift: Lift, path, exposure: float | None, spectrum=None, group_budgets=None):
    """Plan, widen the exposure to the duration (x EXPOSURE_MARGIN) and re-plan until the plan is no longer
    than the exposure it was planned for; (result, envelope, exposure, rows or None)."""
    sea = lift.sea
    for _ in range(8):
        envelope = sea_envelope(lift, exposure)
        rows = sea_rows(lift, exposure, group_budgets, spectrum) if spectrum is not None else None
        crane = lift.planning_crane
        constraints = default_constraints(crane, envelope, lift.capacity_factor * PLANNING_SHARE, sea_rows=rows)
        result = plan_time_optimal(crane, path, constraints, lift.gridpoints, envelope)
        if sea is None or not result.feasible or result.duration <= exposure or sea.exposure is not None:
            return result, envelope, exposure, rows
        exposure = EXPOSURE_MARGIN * result.duration
    raise LiftplanError("the lift's duration and its sea envelope did not settle in 8 re-plans")


def _plan_in_envelope(lift: Lift, path):
    """toppra in the lift's sea: with the exposure the lift's own duration, the duration depends on the
    envelope and the envelope on the duration, so plan, widen the exposure to the duration (x
    EXPOSURE_MARGIN) and re-plan until the plan is no longer than the exposure it was planned for (the
    envelope grows with the exposure, the duration with the envelope: a monotone iteration). With
    `[sea] method = "rows"` the same against the probabilistic rows (`timing.SeaRows`), their budgets spent
    again ROW_RESPENDS times from the plan before (each group's exceedance along it, `timing.row_exceedance`).
    (result, envelope, exposure, rows or None)."""
    sea = lift.sea
    exposure = None if sea is None else sea.exposure
    if sea is not None and exposure is None:
        crane = lift.planning_crane
        calm = plan_time_optimal(crane, path, default_constraints(crane, capacity_factor=lift.capacity_factor
                                                                  * PLANNING_SHARE), lift.gridpoints)
        exposure = EXPOSURE_MARGIN * calm.duration if calm.feasible else sea.record_period
    if sea is None or sea.method != "rows":
        return _settle_exposure(lift, path, exposure)
    spectrum = load_channels_of_sea(sea)
    budgets = None
    for k in range(ROW_RESPENDS + 1):
        result, envelope, exposure, rows = _settle_exposure(lift, path, exposure, spectrum, budgets)
        if not result.feasible or k == ROW_RESPENDS:
            return result, envelope, exposure, rows
        budgets = respend(rows, row_exceedance(lift.planning_crane, rows, result,
                                               lift.capacity_factor * PLANNING_SHARE)).group_budgets


def plan_lift_toppra(lift: Lift) -> PlannedLift:
    """The time-optimal lift along the paper's path with toppra, the sea as its envelope; the plan checked
    against the realised sea. An infeasible lift raises nothing: `result.feasible` is False."""
    if lift.sea is not None and lift.sea.method == "realisation":
        raise LiftplanError("toppra cannot plan against one realisation of the sea (its limits cannot depend on "
                            "time); that is the OCP's", file=lift.source, key="sea.method",
                            valid='"rows" or "box" for toppra; "realisation" with --method ocp')
    path = lift.path()
    entered = keep_out_violations(lift.crane, path, list(lift.keep_out))
    if entered is not None:     # an infeasible lift, reported like every other limit
        empty = np.zeros((0, lift.crane.nq))
        return PlannedLift.infeasible("toppra", TimedLift(lift.crane, path, np.array([]), empty, empty, empty, [], [],
                                                          feasible=False, message=entered.text(),
                                                          infeasibility=entered))
    started = time.perf_counter()
    result, envelope, exposure, rows = _plan_in_envelope(lift, path)
    solve_time = time.perf_counter() - started
    if not result.feasible:
        return PlannedLift.infeasible("toppra", result)
    if lift.sea is not None and result.duration > lift.sea.record_period:
        raise LiftplanError(f"the lift takes {result.duration:.0f} s, longer than its sea's record",
                            file=lift.source, key="sea.exposure_s", valid=f">= {result.duration:.0f} s")
    # toppra's acceleration is constant in s'' between gridpoints and jumps at them: both sides of every
    # gridpoint and the midpoint of every interval go into the plan (planfile.motion_rows)
    t, q, v, a, interval = motion_rows(result.sample, result.t, TOPPRA_ROWS_PER_INTERVAL)
    base = lift.sea.window(t) if lift.sea is not None else None
    check = lift.check(t, q, v, a, base)
    exceedance = None if rows is None else row_exceedance(lift.planning_crane, rows, result,
                                                          lift.capacity_factor * PLANNING_SHARE)
    doc = plan_document(check, "toppra", v, a, sea_state=sea_state_block(lift, exposure, envelope, rows, exceedance),
                        base=base,
                        limits_active=[result.limits_active[k] for k in interval],
                        extra={"lift": lift.source, "segments": [
                            {"name": name, "t_start_s": float(t0), "t_end_s": float(t1)}
                            for t0, t1, name in result.segment_times]})
    return PlannedLift(doc, check, result, solve_time)


SHAPING_REPLANS = 3     # toppra re-plans of a shaped lift (a lower capacity share, a longer exposure), at most
CAPACITY_LIMITED = (".force", ".buckling", ".valve", "pump.flow", ".torque")   # the limits toppra's capacity share scales


def plan_lift_shaped(lift: Lift, shaping: str | None = None, first: PlannedLift | None = None,
                     frequency_scale: float = 1.0) -> PlannedLift:
    """toppra's plan of the lift input-shaped at the hanging load's pendulum frequency (`planner.shaping`:
    `shaping` "zv", "zvd", "ei"; None: the lift file's), checked with the swing in the realised sea: the check is
    its verdict. `first` is toppra's plan of the lift when the caller has it; `frequency_scale` designs the shaper
    at that times the model's frequency (a robustness test; 1: the model's).

    The shaped plan is longer than toppra's by the shapers' durations, and its forces and flows are not those
    toppra limited (`planner.shaping`, "Limits"). So, at most SHAPING_REPLANS times: where its check exceeds a
    limit toppra's capacity share scales (force, buckling, valve and pump flow, drive torque), toppra plans again
    with that share times 1 / the utilisation found; in a sea whose exposure is the lift's own duration, toppra
    plans again for the shaped duration (x EXPOSURE_MARGIN) while the shaped plan is longer than the exposure
    planned for. What remains exceeded after that is the check's FAIL, reported, not hidden."""
    shaping = lift.shaping if shaping is None else shaping
    check_shaping(lift.crane, shaping, lift.source, "shaping")
    if shaping == "none":
        return first if first is not None else plan_lift_toppra(lift)
    given = 0.0 if first is None else (first.solve_time_s or 0.0)
    started = time.perf_counter()
    planning = lift
    first = first if first is not None else plan_lift_toppra(lift)
    unshaped = first
    replans, exposure_from = 0, None
    while True:
        if not first.feasible:
            return first
        shaped = shape(lift.crane, first.result, shaping, lift.shaping_tolerance, frequency_scale)
        t, q, v, a, _ = motion_rows(shaped.sample, shaped.t, TOPPRA_ROWS_PER_INTERVAL)
        q = np.clip(q, lift.crane.lower, lift.crane.upper)
        if lift.sea is not None and shaped.duration > lift.sea.record_period:
            raise LiftplanError(f"the shaped lift takes {shaped.duration:.0f} s, longer than its sea's record",
                                file=lift.source, key="sea.exposure_s", valid=f">= {shaped.duration:.0f} s")
        base = lift.sea.window(t) if lift.sea is not None else None
        check = lift.check(t, q, v, a, base)
        block = first.doc.get("sea_state")
        short = (lift.sea is not None and lift.sea.exposure is None and block is not None
                 and shaped.duration > block["exposure_s"])
        over = [x for x in check.failed if x.name.endswith(CAPACITY_LIMITED)]
        if replans == SHAPING_REPLANS or not (short or over):
            break
        replans += 1
        if over:
            worst = max(x.utilisation_max for x in over)
            planning = dataclasses.replace(planning, capacity_factor=planning.capacity_factor * PLANNING_SHARE / worst)
        if short:
            planning = dataclasses.replace(planning, sea=dataclasses.replace(
                planning.sea, exposure=EXPOSURE_MARGIN * shaped.duration))
            exposure_from = "the shaped lift's duration"
        first = plan_lift_toppra(planning)
    sea_block = None
    if block is not None:
        exposure = block["exposure_s"]
        rows = (sea_rows(planning, exposure, [g["budget"] for g in block["rows"]["groups"]])
                if block.get("method") == "rows" else None)
        exceedance = (None if rows is None else
                      row_exceedance(planning.planning_crane, rows, shaped, planning.capacity_factor * PLANNING_SHARE))
        sea_block = sea_state_block(planning, exposure, sea_envelope(planning, exposure), rows, exceedance)
        if exposure_from is not None:
            sea_block["exposure_from"] = exposure_from
    info = shaping_block(shaped, lift.shaping_frequency_error, first.result.duration)
    info.update({"capacity_factor": float(planning.capacity_factor), "replans": replans,
                 "unshaped_plan": {"duration_s": unshaped.doc["duration_s"],
                                   **({"residual_swing_rad": residual_swing(unshaped.check)}
                                      if residual_swing(unshaped.check) is not None else {})}})
    doc = plan_document(check, "toppra", v, a, sea_state=sea_block, base=base,
                        extra={"lift": lift.source, "segments": [
                            {"name": name, "t_start_s": float(t0), "t_end_s": float(t1)}
                            for t0, t1, name in shaped.segment_times], "shaping": info})
    return PlannedLift(doc, check, shaped, given + (time.perf_counter() - started))


def _sea_record(lift: Lift, horizon: float):
    """The lift's realised sea from its start time over `horizon` seconds (None in a calm sea)."""
    if lift.sea is None:
        return None
    # every 0.05 s or a little less, ending on the horizon itself: the OCP's free final time may reach it
    # (an arange would stop short of a horizon that is no multiple of 0.05 s)
    return lift.sea.window(np.linspace(0.0, horizon, int(math.ceil(horizon / 0.05)) + 1))


def _toppra_warm_start(lift: Lift) -> "PlannedLift":
    """toppra's plan of the lift, the OCP's warm start; for a lift planned in one realisation (toppra cannot
    plan against a time-varying sea) toppra's plan against the probabilistic rows of the same sea."""
    if lift.sea is not None and lift.sea.method == "realisation":
        lift = dataclasses.replace(lift, sea=dataclasses.replace(lift.sea, method="rows"))
    return plan_lift_toppra(lift)


# The OCP against the probabilistic rows: planned with the budgets (and exposure) of toppra's plan of the same
# lift, then its budgets spent again from the exceedance along its own plan, and the exposure set to its own
# duration: OCP_ROW_RESPENDS times, and more (up to OCP_MAX_RESPENDS) while the rows' union bound along the
# plan exceeds 1 - p (a free path binds other rows at other instants than toppra's).
OCP_ROW_RESPENDS = 1
OCP_MAX_RESPENDS = 3
UNION_TOLERANCE = 0.01      # the union bound may exceed 1 - p by this share of it (the re-spends approach it from above)


def _ocp_rows(lift: Lift, warm: "PlannedLift", guess_duration: float) -> SeaRows:
    """The rows the OCP first plans against: those of toppra's plan when it planned against rows, else an
    even spend over the exposure of the lift file (or the warm start's duration x EXPOSURE_MARGIN)."""
    sea = lift.sea
    block = warm.doc.get("sea_state") if warm.feasible else None
    if block and block.get("method") == "rows":
        return sea_rows(lift, block["exposure_s"], [g["budget"] for g in block["rows"]["groups"]])
    return sea_rows(lift, sea.exposure if sea.exposure is not None else EXPOSURE_MARGIN * guess_duration)


def _solve_respending(lift: Lift, ocp: LiftOCP, rows, objective: str = "time", duration: float | None = None):
    """Solve the OCP from its warm start; against the probabilistic rows, spend their budgets again from each
    group's exceedance along the plan (`timing.respend`) and solve again, warm, at least OCP_ROW_RESPENDS times
    and until the union bound is within 1 - p (UNION_TOLERANCE), at most OCP_MAX_RESPENDS: (result with the
    iterations and solve time of every solve, rows, exceedance per group or None)."""
    sea, cf = lift.sea, ocp.capacity_factor
    result = ocp.solve(objective, duration=duration)
    iterations, solve_time = result.iterations, result.solve_time
    exceedance = None
    for k in range(OCP_MAX_RESPENDS + 1 if rows is not None else 0):
        if not result.success:
            break
        exceedance = row_exceedance(lift.planning_crane, rows, result, cf)
        if k == OCP_MAX_RESPENDS or (k >= OCP_ROW_RESPENDS and
                                     np.sum(exceedance) <= (1.0 - sea.probability) * (1.0 + UNION_TOLERANCE)):
            break
        rows = respend(rows, exceedance)
        if sea.exposure is None:
            rows = dataclasses.replace(rows, exposure=EXPOSURE_MARGIN * result.duration)
        ocp.sea_rows = rows
        ocp.warm_start(result.t, result.q, result.v, result.a)
        result = ocp.solve(objective, duration=duration)
        iterations, solve_time = iterations + result.iterations, solve_time + result.solve_time
    result.iterations, result.solve_time = iterations, solve_time
    return result, rows, exceedance


def _warm_samples(result, N: int):
    """A plan's exact motion at 8 points per interval of an OCP of N intervals: (t, q, v, a), its warm start."""
    samples = np.linspace(0.0, result.duration, 8 * N + 1)
    return (samples, *result.sample(samples))


def _ocp_in_realisation(lift: Lift, planner: str, option: str) -> bool:
    """Whether an OCP plans the lift in its sea's realised window (`[sea] method = "realisation"`) rather than
    against the probabilistic rows; the envelope's box (toppra's) is a LiftplanError naming the key."""
    sea = lift.sea
    if sea is not None and sea.method == "box":
        raise LiftplanError(f"{planner} plans against the probabilistic rows or one realisation of the sea, not "
                            "the envelope's box (toppra's)", file=lift.source, key="sea.method",
                            valid=f'"rows" or "realisation" with {option}')
    return sea is not None and sea.method == "realisation"


def plan_lift_ocp(lift: Lift, objective: str = "time", duration: float | None = None, N: int = 100,
                  warm: "PlannedLift | None" = None) -> PlannedLift:
    """The lift as an optimal control problem over the free path, warm-started from the toppra plan of the
    same lift. In a sea it plans against the probabilistic load rows (`[sea] method = "rows"`, the default:
    every row keeps the reserve toppra's rows keep, at the OCP's own states), or in one realised window of the
    sea (`method = "realisation"`: a wave-predicted sea; its plan states no probability). A failed solve is a
    result (`result.success` False, its status and violated constraints), not an exception. A hanging load
    (`crane.hanging`) is planned with its pins as states (`planner.ocp.SwingOCP`: set down still; against the
    rows, not in a realised sea; with `swing_length_error` e also for pendulums 1 - e and 1 + e as long); the
    plan holds the actuated joints, the check simulates the swing on its own."""
    sea = lift.sea
    realised = _ocp_in_realisation(lift, "the OCP", "--method ocp")
    hanging = lift.crane.hanging is not None
    if hanging and realised:
        raise LiftplanError("the OCP plans a hanging load against the sea's probabilistic rows, not in one realised "
                            "window (its pins would have to see the base's motion)", file=lift.source,
                            key="sea.method", valid='"rows" for a crane with a hanging load')
    warm = warm or _toppra_warm_start(lift)
    if warm.result.feasible:
        r = warm.result
        guess, guess_duration = (r.t, r.q, r.v, r.a), r.duration
    else:
        # toppra's envelope plan is infeasible (the envelope is not the realised sea the OCP sees): start from
        # a slow rest-to-rest interpolation of the two poses instead
        guess_duration = duration or _slow_duration(lift)
        guess = pose_to_pose(lift.pickup, lift.transport, guess_duration, 4 * N + 1)
    horizon = 3.0 * max(guess_duration, duration or 0.0)
    record = _sea_record(lift, horizon) if realised else None
    rows = _ocp_rows(lift, warm, guess_duration) if sea is not None and not realised else None
    cf = lift.capacity_factor * PLANNING_SHARE
    options = dict(N=N, base=record, start_time=0.0, horizon=horizon, keep_out=lift.keep_out, capacity_factor=cf,
                   sea_rows=rows)
    if hanging:         # robust to the pendulum's length where the lift file states its error
        e = lift.swing_length_error
        ocp = SwingOCP(lift.planning_crane, lift.pickup, lift.transport,
                       pendulum_factors=(1.0 - e, 1.0 + e) if e > 0 else (), **options)
    else:
        ocp = LiftOCP(lift.planning_crane, lift.pickup, lift.transport, **options)
    ocp.warm_start(*guess)
    result, rows, exceedance = _solve_respending(lift, ocp, rows, objective, duration)
    result.message = "" if result.success else (f"IPOPT: {result.status}; violated: " + ", ".join(
        f"{name} by {excess:.3g}" for name, excess in result.violations[:5]))
    if not result.success:
        result.infeasibility = _ocp_infeasibility(lift, result)
        result.message = result.infeasibility.text()
        return PlannedLift.infeasible("ocp", result)
    # the exact motion of the transcription: 4 rows per interval, both sides of each node's jump
    t, q, v, a, _ = motion_rows(result.sample, result.t, OCP_ROWS_PER_INTERVAL)
    # IPOPT holds the joint ranges to its tolerance (1e-8): a pose on a joint limit may lie that far beyond
    q = np.clip(q, lift.crane.lower, lift.crane.upper)
    base = None if sea is None else sea.window(t)   # the record's own window, as toppra's plan has it
    check = lift.check(t, q, v, a, base)
    sea_block = (_ocp_sea_state(lift) if realised else
                 sea_state_block(lift, rows.exposure, sea_envelope(lift, rows.exposure), rows, exceedance)
                 if rows is not None else None)
    doc = plan_document(check, "ocp", v, a, sea_state=sea_block, base=base,
                        extra={"lift": lift.source, "objective": objective,
                               "ocp": {"intervals": N, "iterations": result.iterations,
                                       "status": result.status, "cylinder_work_J": result.energy}})
    return PlannedLift(doc, check, result, result.solve_time)


def _slow_duration(lift: Lift) -> float:
    """A duration the poses can surely be joined in: three times the slowest joint's travel at its speed
    limit, at least 10 s."""
    speed = lift.crane.default_data().limits.speed_limit
    return max(10.0, 3.0 * float(np.max(np.abs(np.asarray(lift.transport) - np.asarray(lift.pickup)) / speed)))


def _ocp_infeasibility(lift: Lift, result):
    """The failed OCP's last iterate checked with the exact dynamics in the realised sea: every limit it
    exceeds (`planner.infeasibility.from_check`), IPOPT's status as the summary."""

    summary = f"IPOPT: {result.status}"
    try:
        t = np.linspace(0.0, result.duration, 4 * (len(result.t) - 1) + 1)
        q, v, a = result.sample(t)
        base = None if lift.sea is None else lift.sea.window(t)
        report = lift.check(t, q, v, a, base)
    except (LiftplanError, ValueError, FloatingPointError) as err:
        return Infeasibility("ocp", f"{summary}; its last iterate cannot be checked ({err})")
    out = from_check(lift.crane, report, "ocp", summary)
    for name, excess in result.violations:      # what the check does not see: the keep-out boxes
        if name.startswith("keep-out box "):
            box = name[len("keep-out box "):].rsplit(" (", 1)[0]
            if any(x.name == f"keep_out.{box}" for x in out.limits):
                continue
            out.limits.append(ExceededLimit(f"keep_out.{box}", "the OCP's last iterate", {}, None, "m", excess, 0.0,
                                            0.0, 0.0, -excess, math.inf, suggestion(lift.crane, f"keep_out.{box}",
                                                                                     excess, 0.0, 0.0)))
    return out


EXECUTABLE_NODES = 50      # intervals of the executable OCP (its speeds and flows held exactly on each)
EXECUTABLE_ROWS_PER_INTERVAL = 4   # plan rows per interval of the executable OCP


def executable_ocp(lift: Lift, first: PlannedLift, N: int = EXECUTABLE_NODES) -> tuple[ExecutableOCP, object]:
    """The executable OCP of a lift (`planner.ocp.ExecutableOCP`: the lift's planning crane, keep-out boxes,
    capacity share and pressure-rate limit; the sea as the OCP has it, the probabilistic rows of the first plan
    (`_ocp_rows`) or with `[sea] method = "realisation"` the realised window) warm-started from the first plan's
    exact motion (toppra's or the OCP's); (ocp, the rows it plans against or None)."""
    sea = lift.sea
    realised = _ocp_in_realisation(lift, "the executable plan (an OCP)", "--executable")
    r = first.result
    horizon = 3.0 * r.duration
    rows = _ocp_rows(lift, first, r.duration) if sea is not None and not realised else None
    ocp = ExecutableOCP(lift.planning_crane, lift.pickup, lift.transport, N=N,
                        base=_sea_record(lift, horizon) if realised else None, start_time=0.0, horizon=horizon,
                        keep_out=lift.keep_out, capacity_factor=lift.capacity_factor * PLANNING_SHARE,
                        sea_rows=rows, pressure_rate=lift.pressure_rate)
    ocp.warm_start(*_warm_samples(r, N))
    return ocp, rows


def plan_lift_executable(lift: Lift, first: PlannedLift, N: int = EXECUTABLE_NODES) -> PlannedLift:
    """The executable plan of a lift (issue 22): the second stage of a first plan (toppra's or the OCP's), the
    minimum-time `planner.ocp.ExecutableOCP` (jerk as the control; every cylinder's force rate and the jumps of
    that rate within the oil column's bounds, `models.limits`) warm-started from the first plan, the vessel's
    realised motion known as for the OCP. Why not a re-timing of toppra's path under a jerk bound: toppra has
    none (a third-order parameterisation is no longer its convex problem), the path's corner between the
    sections' retraction and the synchronous lift would have to be passed at rest, and the OCP holds every other
    limit with the same rows already. The plan's check (with the oil column simulated) and its verdict are the
    executable plan's; plan.json's `executable` block names the first stage. A failed solve is an infeasible
    result (`PlannedLift.infeasible`), as for the OCP."""
    if not first.feasible:
        return first
    ocp, rows = executable_ocp(lift, first, N)
    result, rows, exceedance = _solve_respending(lift, ocp, rows)
    solve_time = (first.solve_time_s or 0.0) + result.solve_time
    if not result.success:
        result.infeasibility = _ocp_infeasibility(lift, result)
        result.message = "the executable plan: " + result.infeasibility.text()
        out = PlannedLift.infeasible("ocp", result)
        out.first_stage, out.solve_time_s = first, solve_time
        return out
    # the acceleration is continuous: rows evenly spaced, none repeated
    t = np.linspace(0.0, result.duration, EXECUTABLE_ROWS_PER_INTERVAL * N + 1)
    q, v, a = result.sample(t)
    q = np.clip(q, lift.crane.lower, lift.crane.upper)   # IPOPT holds the joint ranges to its tolerance
    base = None if lift.sea is None else lift.sea.window(t)
    limits = ocp.limits      # the crane's, with the lift file's pressure-rate limit
    check = lift.check(t, q, v, a, base, compliance=True, sizes=limits.sizes if lift.pressure_rate is not None else None)
    block = {"plan": "executable", "planner": "ocp", "control": "jerk", "intervals": N,
             "first_stage": {"method": first.doc["method"], "duration_s": first.doc["duration_s"]},
             "force_rate_bound": "min(capacity x natural frequency, efficiency x area x pressure rate), the weaker "
                                 "direction (models.limits.force_rate_limit)",
             "ring_share": RING_SHARE,
             "pressure_rate_limit_Pa_s": (None if lift.pressure_rate is None else float(lift.pressure_rate)),
             "pressure_rate_Pa_s": [float(x) if math.isfinite(x) else None
                                    for x in np.asarray(limits.sizes.pressure_rate if limits.sizes.pressure_rate
                                                        is not None else np.full(len(limits.cylinder_names), np.inf))]}
    sea_block = (sea_state_block(lift, rows.exposure, sea_envelope(lift, rows.exposure), rows, exceedance)
                 if rows is not None else _ocp_sea_state(lift))
    doc = plan_document(check, "ocp", v, a, sea_state=sea_block, base=base,
                        extra={"lift": lift.source, "objective": "time",
                               "ocp": {"intervals": N, "iterations": result.iterations, "status": result.status,
                                       "cylinder_work_J": result.energy},
                               "executable": block})
    return PlannedLift(doc, check, result, solve_time, first)


def check_shaping_method(lift: Lift, method: str, executable: bool, shaping: str, key: str = "shaping") -> None:
    """Input shaping is of toppra's plans alone: with the OCP or the executable plan (which re-times the motion)
    a LiftplanError naming the key."""
    if shaping == "none":
        return
    if method != "toppra":
        raise LiftplanError(f"shaping = {shaping!r} shapes toppra's plans; the OCP plans its own motion",
                            file=lift.source, key=key, valid='"none" with the OCP, or the toppra method')
    if executable:
        raise LiftplanError(f"shaping = {shaping!r}: the executable plan re-times the motion and would not keep the "
                            "shaper", file=lift.source, key=key, valid='"none" with the executable plan')


def plan_lift(lift: Lift, method: str = "toppra", *, executable: bool | None = None, shaping: str | None = None,
              **options) -> PlannedLift:
    """Plan a lift with one of the planners: "toppra" (time-optimal along the paper's path, the default)
    or "ocp" (optimal control of the free path; options: objective, duration, N, warm); `executable` (None:
    the lift file's `executable`) makes that plan the first stage of the executable one (`plan_lift_executable`);
    `shaping` (None: the lift file's) input-shapes toppra's plan (`plan_lift_shaped`)."""
    planners = {"toppra": plan_lift_toppra, "ocp": plan_lift_ocp}
    if method not in planners:
        raise LiftplanError(f"unknown planning method {method!r}; valid: {', '.join(planners)}")
    shaping = lift.shaping if shaping is None else shaping
    check_shaping(lift.crane, shaping, lift.source, "shaping")
    check_shaping_method(lift, method, lift.executable if executable is None else executable, shaping)
    if shaping != "none":
        return plan_lift_shaped(lift, shaping, **options)
    first = planners[method](lift, **options)
    if not (lift.executable if executable is None else executable):
        return first
    return plan_lift_executable(lift, first)


def pump_energy(check) -> float:
    """The pump's work over the lift, int p_pump Q dt (J), from a load check (load-sensing pump)."""
    loads = check.loads
    return float(np.trapezoid(loads.pump_power, check.t))


def verify_plan(lift: Lift, planned: PlannedLift, seed: int):
    """`--verify`: the plan replayed until decided (`planner.montecarlo.monte_carlo_auto`, the windows of
    `check --monte-carlo auto --seed S`); None in calm water or for an infeasible lift (nothing to replay)."""
    if lift.sea is None or not planned.feasible:
        return None
    return monte_carlo_auto(plan_of_document(planned.doc, lift.crane, lift.source, lift.load), seed=seed)


def compare_methods(lift: Lift, N: int = 100, verify_seed: int | None = None, executable: bool | None = None,
                    shaping: str | None = None) -> dict:
    """toppra and the OCP on the same lift: duration, pump energy and peak rod-force utilisation, each from
    the load check with the exact dynamics (and the realised sea), and for a hanging load the residual swing
    (`residual_swing`); with `verify_seed`, each plan's Monte Carlo demonstration
    (`planner.montecarlo.monte_carlo_auto`: `monte_carlo` its verdict and numbers). `executable` (None: the lift
    file's): each method's executable plan (`plan_lift_executable`) instead, its first stage's duration beside
    it. `shaping` (None: the lift file's) other than "none": toppra's plan shaped too (`plan_lift_shaped`), as
    `toppra_shaped`."""
    executable = lift.executable if executable is None else executable
    shaping = lift.shaping if shaping is None else shaping
    check_shaping(lift.crane, shaping, lift.source, "shaping")
    check_shaping_method(lift, "toppra", executable, shaping)
    toppra = plan_lift_toppra(lift)
    ocp = plan_lift_ocp(lift, "time", N=N, warm=toppra)
    shaped = plan_lift_shaped(lift, shaping, first=toppra) if shaping != "none" else None
    if executable:
        toppra, ocp = plan_lift_executable(lift, toppra), plan_lift_executable(lift, ocp)
    out = {}
    methods = (("toppra", toppra),) + ((("toppra_shaped", shaped),) if shaped is not None else ()) + (("ocp", ocp),)
    for name, planned in methods:
        if not planned.feasible:
            out[name] = {"feasible": False, "message": planned.result.message}
            continue
        check = planned.check
        peak = max(x.utilisation_max for x in check.limits if x.name.endswith(".force"))
        out[name] = {"feasible": True, "duration_s": planned.doc["duration_s"], "pump_energy_J": pump_energy(check),
                     "peak_force_utilisation": peak, "check_ok": check.ok, "solve_time_s": planned.solve_time_s,
                     "residual_swing_rad": residual_swing(check)}
        if name == "toppra_shaped":
            out[name]["shaping"] = planned.doc["shaping"]["type"]
        if executable:
            out[name].update({"executable": True, "first_stage_duration_s": planned.first_stage.doc["duration_s"],
                              "compliant_peak_ratio_max": max(
                                  (c["peak_ratio"] for c in check.compliance_summary() if c["peak_ratio"] is not None),
                                  default=None)})
        if verify_seed is not None and lift.sea is not None:
            mc = verify_plan(lift, planned, verify_seed)
            lo, hi = mc.interval()
            out[name]["monte_carlo"] = {"verdict": mc.verdict, "passed": mc.passed, "windows": mc.windows,
                                        "exceeded": mc.exceeded, "exceeded_fraction_95ci": [lo, hi]}
            out[name]["monte_carlo_text"] = mc.demonstration_text()
    if out["toppra"].get("feasible") and out["ocp"].get("feasible"):
        out["ocp_saves_s"] = out["toppra"]["duration_s"] - out["ocp"]["duration_s"]
    return out
