"""Geometric lift paths q(s), from the pick-up pose to the transport pose.

A `LiftPath` is a sequence of segments, each a C2 joint-space curve q(s),
s in [0, 1]; the crane stops (at rest) where one segment meets the next. The
paper's lift mode (Poletaykin & Kolesnikov 2016, "Foundation of the calculation
model") is the default: the telescopic sections retract first, then boom and
column (and the slew, if it has to turn) move synchronously, both angles at
once, to the transport position.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import toppra as ta
from scipy.optimize import least_squares

from liftplan.models.crane import Crane, is_prismatic
from liftplan.models.errors import LiftplanError


@dataclass(frozen=True)
class PathSegment:
    """One stretch of a lift: q(s) for s in [0, 1] (a toppra spline), from rest to rest."""

    name: str
    path: ta.SplineInterpolator

    def __call__(self, s, order: int = 0):
        return self.path(s, order)


@dataclass(frozen=True)
class LiftPath:
    segments: tuple[PathSegment, ...]
    joint_names: tuple[str, ...]

    @property
    def start(self) -> np.ndarray:
        return self.segments[0](0.0)

    @property
    def end(self) -> np.ndarray:
        return self.segments[-1](1.0)


@dataclass(frozen=True)
class KeepOutBox:
    """An axis-aligned box in base axes (deck cargo, the vessel's rail) that the load and the boom tip must
    stay out of."""

    name: str
    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    def contains(self, p: np.ndarray) -> bool:
        return bool(np.all(p >= np.asarray(self.lower)) and np.all(p <= np.asarray(self.upper)))


def _check_pose(crane: Crane, q: np.ndarray, what: str) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (crane.nq,) or not np.all(np.isfinite(q)):
        raise LiftplanError(f"the {what} pose must have {crane.nq} finite joint values "
                            f"({', '.join(crane.joint_names)}), got {q.tolist()}", key=what)
    tol = 1e-9
    for i, name in enumerate(crane.joint_names):
        if not crane.lower[i] - tol <= q[i] <= crane.upper[i] + tol:
            raise LiftplanError(f"joint {name} = {q[i]:.6g} in the {what} pose lies outside its limits",
                                key=f"{what}.{name}", valid=f"{crane.lower[i]:.6g} .. {crane.upper[i]:.6g} (SI)")
    return np.clip(q, crane.lower, crane.upper)


def _segment(name: str, waypoints: np.ndarray) -> PathSegment:
    """A C2 cubic spline through waypoints, s by chord length, at rest at both ends (clamped)."""
    waypoints = np.asarray(waypoints, dtype=float)
    steps = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    if np.any(steps < 1e-9):
        raise LiftplanError(f"path segment '{name}' has two equal consecutive waypoints (a degenerate path)")
    s = np.concatenate([[0.0], np.cumsum(steps)]) / np.sum(steps)
    bc = "clamped" if len(waypoints) > 2 else "natural"   # two points: a straight line, q'' = 0
    return PathSegment(name, ta.SplineInterpolator(s, waypoints, bc_type=bc))


def telescope_joints(crane: Crane) -> list[int]:
    """Indices of the prismatic joints (the telescopic sections)."""

    return [i for i in range(crane.nq) if is_prismatic(crane, i)]


def synchronous_lift(crane: Crane, pickup, transport) -> LiftPath:
    """The paper's lift: retract (or extend) the sections to the transport values, then move every
    other joint synchronously (linearly in joint space, all at once) to the transport pose.

    The sections move as the parameter file's `boom.telescope_mode` says: together ("independent",
    "synchronised": one segment) or one after the other ("sequence": a segment per section)."""
    q0, q1 = _check_pose(crane, pickup, "pickup"), _check_pose(crane, transport, "transport")
    if np.linalg.norm(q1 - q0) < 1e-9:
        raise LiftplanError("the pick-up and transport poses are the same: there is nothing to plan",
                            key="transport")
    tele = telescope_joints(crane)
    mode = (crane.parameters or {}).get("boom", {}).get("telescope_mode", "independent")
    if mode == "synchronised":
        for name, q in (("pickup", q0), ("transport", q1)):
            if len(tele) > 1 and np.ptp(q[tele]) > 1e-9:
                raise LiftplanError(f"the {name} pose has unequal telescope strokes "
                                    f"{np.round(q[tele] * 1e3, 1).tolist()} mm, but the crane's sections are "
                                    f"synchronised", key=name, valid="equal strokes (boom.telescope_mode)")
    middle = q0.copy()
    middle[tele] = q1[tele]
    segments = []
    if mode == "sequence" and len(tele) > 1:
        # one section at a time: the outermost (inner) section first when retracting, last when extending
        order = tele[::-1] if np.sum(q1[tele] - q0[tele]) < 0 else tele
        current = q0.copy()
        for j in order:
            step = current.copy()
            step[j] = q1[j]
            if abs(step[j] - current[j]) > 1e-9:
                verb = "retract" if step[j] < current[j] else "extend"
                segments.append(_segment(f"{verb} {crane.joint_names[j]}", np.stack([current, step])))
            current = step
    elif np.linalg.norm(middle - q0) > 1e-9:
        segments.append(_segment("retract sections", np.stack([q0, middle])))
    if np.linalg.norm(q1 - middle) > 1e-9:
        segments.append(_segment("synchronous boom and column", np.stack([middle, q1])))
    return LiftPath(tuple(segments), crane.joint_names)


def waypoint_path(crane: Crane, waypoints) -> LiftPath:
    """One smooth (C2) segment through joint-space waypoints, at rest at the first and the last."""
    pts = np.array([_check_pose(crane, w, f"waypoints[{i}]") for i, w in enumerate(waypoints)])
    if len(pts) < 2:
        raise LiftplanError("a waypoint path needs at least two waypoints", key="waypoints")
    return LiftPath((_segment("waypoints", pts),), crane.joint_names)


def solve_ik(crane: Crane, target, seed, frame: str = "C", tolerance: float = 1e-4,
             locked: dict[int, float] | None = None) -> np.ndarray:
    """Joint values putting `frame` at `target` (base axes), nearest the seed, within the joint limits.

    Damped least squares on the Pinocchio frame position with a small pull towards the seed (the
    crane is redundant for a point). `locked` joints keep the given values. Unreachable targets are a
    `LiftplanError` saying how far the closest reachable point is."""
    target = np.asarray(target, dtype=float)
    seed = np.clip(np.asarray(seed, dtype=float), crane.lower, crane.upper)
    locked = locked or {}
    free = [i for i in range(crane.nq) if i not in locked]
    data = crane.make_data()
    span = np.where(np.isfinite(crane.upper - crane.lower), crane.upper - crane.lower, 2 * np.pi)

    def full(x):
        q = seed.copy()
        q[free] = x
        for i, value in locked.items():
            q[i] = value
        return q

    def residual(x):
        q = full(x)
        return np.concatenate([crane.frame_position(data, q, frame) - target, 1e-3 * (x - seed[free]) / span[free]])

    lo, hi = crane.lower[free], crane.upper[free]
    x0 = np.clip(seed[free], lo + 1e-9 * span[free], hi - 1e-9 * span[free])
    result = least_squares(residual, x0, bounds=(lo, hi), xtol=1e-12, ftol=1e-12, gtol=1e-12)
    q = full(result.x)
    miss = float(np.linalg.norm(crane.frame_position(data, q, frame) - target))
    if miss > tolerance:
        raise LiftplanError(f"the load position {np.round(target, 3).tolist()} m is out of reach: the closest "
                            f"point of {frame} within the joint limits is {miss:.3f} m away (at q = "
                            f"{np.round(q, 4).tolist()})", key="load_position")
    return q


def pose_to_pose(q0, q1, duration: float, samples: int = 201):
    """A rest-to-rest motion of all joints together (quintic, minimum jerk): q = q0 + (q1 - q0) p(s),
    p = 10 s^3 - 15 s^4 + 6 s^5, s = t / duration. Returns t, q, v, a."""
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    if not (math.isfinite(duration) and duration > 0):
        raise LiftplanError(f"lift time {duration}", key="lift_time_s", valid="> 0 s")
    t = np.linspace(0.0, duration, samples)
    s = (t / duration)[:, None]
    p = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
    dp = (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / duration
    ddp = (60 * s - 180 * s ** 2 + 120 * s ** 3) / duration ** 2
    d = q1 - q0
    return t, q0 + d * p, d * dp, d * ddp
