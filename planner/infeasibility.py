"""Why a lift cannot be done: every exceeded limit, where, by how much, and what would help.

An infeasible lift is a result (docs/design.md), reported per limit in its own unit (kN for a cylinder, kN m
for a drive, l/min for flows): what holding the load still needs there, the capacity, the share the sea's
envelope holds back, what is left, the pose in joint units (deg, mm), the load's position, and a
suggestion where one exists (a larger bore, a thicker rod, a stronger slew drive, more pump flow, a
smaller sea state, a longer duration).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from liftplan.models.crane import Crane, is_prismatic


@dataclass(frozen=True)
class ExceededLimit:
    """One limit that the lift exceeds, at its worst point."""

    name: str
    where: str                       # "segment 1 'retract', s = 0.250" or "t = 3.20 s"
    pose: dict                       # "<joint>_deg" / "<joint>_mm" -> value
    load_position_m: list | None     # point C in the crane base frame
    unit: str                        # "kN", "kN m", "l/min", ...
    needed: float                    # what the motion (holding still, for toppra) asks, in `unit`
    capacity: float                  # the limit's capacity in `unit`
    sea_reserve: float               # the share of the capacity the sea's envelope takes, in `unit`
    available: float                 # capacity - sea_reserve
    remaining: float                 # available - needed (< 0: exceeded by that much)
    utilisation: float               # (needed + sea_reserve) / capacity
    suggestion: str = ""

    def text(self) -> str:
        sea = f", the sea's envelope takes {self.sea_reserve:.1f}" if self.sea_reserve > 0 else ""
        pose = ", ".join(f"{k} = {v:.1f}" for k, v in self.pose.items())
        load = (f"; load at ({', '.join(f'{x:.2f}' for x in self.load_position_m)}) m"
                if self.load_position_m is not None else "")
        return (f"{self.name} at {self.where}: needs {self.needed:.1f} {self.unit} of {self.capacity:.1f}{sea}, "
                f"{self.available:.1f} left, short by {-self.remaining:.1f} {self.unit} "
                f"({100 * self.utilisation:.0f} % used); pose {pose}{load}"
                + (f". Suggestion: {self.suggestion}" if self.suggestion else ""))


@dataclass
class Infeasibility:
    """Every exceeded limit of one planning attempt (the worst point of each)."""

    method: str
    summary: str
    limits: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"feasible": False, "method": self.method, "summary": self.summary,
                "exceeded": [asdict(x) for x in self.limits]}

    def text(self) -> str:
        return "\n".join([f"infeasible lift ({self.method}): {self.summary}"] + [f"  {x.text()}" for x in self.limits])


def pose_in_joint_units(crane: Crane, q) -> dict:
    """Joint values in the units a person writes, as the lift file's keys: `<joint>_deg` for turning joints,
    `<joint>_mm` for telescopes."""
    out = {}
    for i, name in enumerate(crane.joint_names):
        revolute = not is_prismatic(crane, i)
        out[f"{name}_deg" if revolute else f"{name}_mm"] = round(float(q[i]) * (180 / math.pi if revolute else 1e3), 6)
    return out


def load_position(crane: Crane, q) -> list | None:
    if "C" not in crane.frames:
        return None
    return [round(float(x), 6) for x in crane.frame_position(crane.default_data(), np.asarray(q, float), "C")]


def _unit(name: str) -> tuple[str, float]:
    """Display unit and factor from SI for a limit name."""
    if name.endswith((".force", ".buckling")):
        return "kN", 1e-3
    if name.endswith(".torque"):
        return "kN m", 1e-3
    if name.endswith((".valve", "pump.flow")):
        return "l/min", 6e4
    return "", 1.0


def suggestion(crane: Crane, name: str, needed: float, capacity: float, reserve: float, kind: str = "") -> str:
    """What would make this limit hold (numbers in SI in, text out)."""
    ratio = (needed + reserve) / capacity if capacity > 0 else math.inf
    tips = []
    cyl = name.split(".")[0]
    cylinder = next((c for c in crane.cylinders if c.name == cyl), None)
    if name.endswith(".force") and cylinder is not None and cylinder.bore is not None and math.isfinite(ratio):
        if kind == "pull":
            tips.append(f"a larger bore or a thinner rod (the annulus needs {100 * ratio:.0f} % of its area now)")
        else:
            tips.append(f"a larger bore, at least {1e3 * cylinder.bore * math.sqrt(ratio):.0f} mm "
                        f"(now {1e3 * cylinder.bore:.0f} mm), or a higher pressure")
    elif name.endswith(".buckling") and cylinder is not None and cylinder.rod is not None and math.isfinite(ratio):
        tips.append(f"a thicker rod, about {1e3 * cylinder.rod * ratio ** 0.25:.0f} mm (now {1e3 * cylinder.rod:.0f} mm)")
    elif name.endswith(".torque") and math.isfinite(ratio):
        slew = getattr(crane, "slew", None)
        if slew is not None and slew.bore is not None and name.startswith(crane.joint_names[slew.joint_index]):
            tips.append(f"a stronger slew drive: {(needed + reserve) / 1e3:.1f} kN m, e.g. rack bore "
                        f"{1e3 * slew.bore * math.sqrt(ratio):.0f} mm (now {slew.describe()})")
        else:
            tips.append(f"a drive of at least {(needed + reserve) / 1e3:.1f} kN m")
    elif name.endswith((".valve", "pump.flow")):
        tips.append("more pump (or valve) flow, or a longer duration")
    elif name.endswith(".speed"):
        tips.append("a longer duration")
    elif name.startswith("keep_out."):
        tips.append("other pick-up or transport poses, or a smaller keep-out box")
    if reserve > 0 and needed <= capacity:
        tips.append(f"a smaller sea state (holding still needs {100 * needed / capacity:.0f} % of the capacity; "
                    f"the sea's envelope adds {100 * reserve / capacity:.0f} %)")
    elif reserve > 0:
        tips.append("a smaller sea state")
    return "; or ".join(tips)


def from_toppra(crane: Crane, constraint, gridpoints, segment: str, path=None) -> Infeasibility | None:
    """The rows of an `ActuatorForceConstraint` that holding still breaks (after its last
    compute_constraint_params), each at its worst gridpoint; None when holding still breaks none."""
    if getattr(constraint, "last", None) is None:
        return None
    load, g = constraint.load(), constraint.last[-1]
    reserve = constraint.capacity - g
    excess = load - g
    if not np.any(excess > 0):      # the common case, a feasible segment: nothing to report
        return None
    out = []
    seen = {}
    for k, name in enumerate(constraint.names):
        i = int(np.argmax(excess[:, k]))
        if not excess[i, k] > 0:
            continue
        row = constraint.limits.rows[k]
        rank = excess[i, k] / max(abs(constraint.capacity[i, k]), 1e-9)
        if name in seen and seen[name][0] >= rank:
            continue
        seen[name] = (rank, i, k, row.kind)
    q = path(gridpoints) if path is not None else None
    for name, (_, i, k, kind) in sorted(seen.items(), key=lambda kv: -kv[1][0]):
        unit, f = _unit(name)
        cap, res, need = float(constraint.capacity[i, k]), float(reserve[i, k]), float(load[i, k])
        qi = q[i] if q is not None else None
        out.append(ExceededLimit(name, f"{segment}, s = {gridpoints[i]:.3f}",
                                 pose_in_joint_units(crane, qi) if qi is not None else {},
                                 load_position(crane, qi) if qi is not None else None, unit,
                                 need * f, cap * f, res * f, (cap - res) * f, (cap - res - need) * f,
                                 (need + res) / cap if cap > 0 else math.inf,
                                 suggestion(crane, name, need, cap, res, kind)))
    if not out:
        return None
    return Infeasibility("toppra", f"{segment}: holding the load still breaks {len(out)} limit(s): "
                                   + ", ".join(x.name for x in out), out)


def from_check(crane: Crane, report, method: str, summary: str) -> Infeasibility:
    """Every failed limit of a `planner.check.CheckReport` (the OCP's last iterate, say)."""
    out = []
    for r in sorted(report.failed, key=lambda r: -r.utilisation_max):
        unit, f = _unit(r.name)
        need, cap = abs(r.value), abs(r.limit)
        out.append(ExceededLimit(r.name, f"t = {r.t:.2f} s", pose_in_joint_units(crane, r.q), load_position(crane, r.q),
                                 unit or r.unit, need * f, cap * f, 0.0, cap * f, (cap - need) * f, r.utilisation_max,
                                 suggestion(crane, r.name, need, cap, 0.0, "pull" if r.value < 0 else "")))
    return Infeasibility(method, summary, out)


def keep_out_violations(crane: Crane, path, boxes, frames=("C", "boom_inner"), samples: int = 200) -> Infeasibility | None:
    """Where the path takes the load (C) or the boom tip into a keep-out box: one `keep_out.<box>` entry per
    box at its deepest point (depth inside in m), or None when it stays outside them all."""
    if not boxes:
        return None
    data = crane.make_data()
    present = [f for f in frames if f in crane.frames]
    worst: dict = {}
    for k, seg in enumerate(path.segments):
        for s in np.linspace(0, 1, samples):
            q = seg(s)
            for frame in present:
                p = crane.frame_position(data, q, frame)
                for box in boxes:
                    if box.contains(p):
                        depth = float(np.min(np.concatenate([p - np.asarray(box.lower), np.asarray(box.upper) - p])))
                        if depth > worst.get(box.name, (-1.0,))[0]:
                            worst[box.name] = (depth, f"segment {k + 1} '{seg.name}', s = {s:.3f} ({frame})", q)
    if not worst:
        return None
    out = [ExceededLimit(f"keep_out.{name}", where, pose_in_joint_units(crane, q), load_position(crane, q), "m",
                         depth, 0.0, 0.0, 0.0, -depth, math.inf, suggestion(crane, f"keep_out.{name}", depth, 0.0, 0.0))
           for name, (depth, where, q) in worst.items()]
    return Infeasibility("toppra", "the path enters " + ", ".join(x.name for x in out), out)
