"""A plan as a controller takes it (`liftplan export`): a ROS 2 `trajectory_msgs/JointTrajectory` (joint
names; points with positions, velocities, accelerations and time_from_start) or each cylinder's stroke
position, speed and valve flow reference, at the controller's rate.

Between the plan's samples the motion is the quintic polynomial through both ends' position, velocity and
acceleration (`quintic_sample`): what a joint trajectory controller does with points that carry all three
(ROS 2 joint_trajectory_controller's quintic spline), so that the exported points, interpolated again by
the controller, follow the plan. Where the plan stores an acceleration jump (a time given twice, plan.json
format 2), the interval before it ends on the acceleration before the jump and the one after starts on the
acceleration after it.

A cylinder's valve flow reference is the oil it takes at its rate l' = J_l q'_j (`models.limits.oil_flow`:
the piston area extending, the annulus retracting), signed by the direction: positive into the piston side
(extending), negative into the rod side (retracting); written in l/min, the unit a valve controller is
specified in, and named so (`_lpm`).
"""
from __future__ import annotations

import math

import numpy as np

from liftplan.models.errors import LiftplanError
from liftplan.models.limits import oil_flow, stroke_position

RATE_RANGE_HZ = (1.0, 10_000.0)
MAX_POINTS = 10_000_000          # points of one export (a lift of hours at 1 kHz)
FORMATS = ("joint-trajectory", "cylinders")


def export_times(plan, rate: float) -> np.ndarray:
    """The controller's sample times from the plan's start: every 1 / rate seconds and the plan's end."""
    lo, hi = RATE_RANGE_HZ
    if isinstance(rate, bool) or not (isinstance(rate, (int, float)) and math.isfinite(rate) and lo <= rate <= hi):
        raise LiftplanError(f"--rate {rate!r}", key="--rate", valid=f"{lo:g} .. {hi:g} Hz")
    duration = float(plan.t[-1] - plan.t[0])
    count = int(math.floor(duration * rate + 1e-9)) + 1
    if count + 1 > MAX_POINTS:
        raise LiftplanError(f"{count} points at {rate:g} Hz over {duration:.0f} s", key="--rate",
                            valid=f"at most {MAX_POINTS} points")
    times = np.arange(count) / float(rate)
    return times if times[-1] >= duration - 1e-12 else np.append(times, duration)


def quintic_sample(t, q, v, a, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q, v, a (M, n) at `times` (within [t0, tN]) from samples t (N,), q, v, a (N, n): on each interval the
    quintic with the ends' position, velocity and acceleration; a repeated time (an acceleration jump) splits
    two intervals, the earlier row ending one, the later starting the next."""
    t, q, v, a = (np.asarray(x, dtype=float) for x in (t, q, v, a))
    times = np.asarray(times, dtype=float)
    starts = np.flatnonzero(np.diff(t) > 0)                    # interval k: rows starts[k] .. starts[k] + 1
    if starts.size == 0:
        return (np.broadcast_to(x[-1], (times.size, q.shape[1])).copy() for x in (q, v, a))
    k = np.clip(np.searchsorted(t[starts], times, side="right") - 1, 0, starts.size - 1)
    i0 = starts[k]
    i1 = i0 + 1
    h = (t[i1] - t[i0])[:, None]
    s = ((times - t[i0]) / (t[i1] - t[i0]))[:, None]
    # quintic Hermite in the unit interval: position, velocity and acceleration at both ends (scaled by h)
    p0, p1 = q[i0], q[i1]
    d0, d1 = v[i0] * h, v[i1] * h
    c0, c1 = a[i0] * h ** 2, a[i1] * h ** 2
    s2, s3, s4, s5 = s ** 2, s ** 3, s ** 4, s ** 5
    H = [1 - 10 * s3 + 15 * s4 - 6 * s5, s - 6 * s3 + 8 * s4 - 3 * s5, 0.5 * (s2 - 3 * s3 + 3 * s4 - s5),
         10 * s3 - 15 * s4 + 6 * s5, -4 * s3 + 7 * s4 - 3 * s5, 0.5 * (s3 - 2 * s4 + s5)]
    dH = [-30 * s2 + 60 * s3 - 30 * s4, 1 - 18 * s2 + 32 * s3 - 15 * s4, 0.5 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4),
          30 * s2 - 60 * s3 + 30 * s4, -12 * s2 + 28 * s3 - 15 * s4, 0.5 * (3 * s2 - 8 * s3 + 5 * s4)]
    ddH = [-60 * s + 180 * s2 - 120 * s3, -36 * s + 96 * s2 - 60 * s3, 0.5 * (2 - 18 * s + 36 * s2 - 20 * s3),
           60 * s - 180 * s2 + 120 * s3, -24 * s + 84 * s2 - 60 * s3, 0.5 * (6 * s - 24 * s2 + 20 * s3)]
    ends = (p0, d0, c0, p1, d1, c1)
    Q = sum(w * e for w, e in zip(H, ends))
    V = sum(w * e for w, e in zip(dH, ends)) / h
    A = sum(w * e for w, e in zip(ddH, ends)) / h ** 2
    return Q, V, A


def _number(x: float) -> str:
    """A float as the shortest text that reads back to it (the same plan, the same bytes)."""
    return repr(float(x))


def joint_trajectory(plan, rate: float) -> dict:
    """`trajectory_msgs/JointTrajectory` of the plan at `rate` Hz (SI: rad, m, s), as a dict of its fields."""
    times = export_times(plan, rate)
    q, v, a = quintic_sample(plan.t, plan.q, plan.v, plan.a, plan.t[0] + times)
    points = []
    for i, ti in enumerate(times):
        sec = int(math.floor(ti + 1e-12))
        nanosec = min(int(round((ti - sec) * 1e9)), 999_999_999)
        points.append({"positions": q[i].tolist(), "velocities": v[i].tolist(), "accelerations": a[i].tolist(),
                       "effort": [], "time_from_start": {"sec": sec, "nanosec": nanosec}})
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
            "joint_names": list(plan.crane.joint_names), "points": points}


def joint_trajectory_yaml(message: dict) -> str:
    """The message as YAML (the form `ros2 topic pub` and launch files take), written here field by field."""
    lines = ["header:", "  stamp:", "    sec: 0", "    nanosec: 0", "  frame_id: ''", "joint_names:"]
    lines += [f"- {name}" for name in message["joint_names"]]
    lines.append("points:")
    for p in message["points"]:
        lines.append("- positions: [" + ", ".join(_number(x) for x in p["positions"]) + "]")
        for key in ("velocities", "accelerations"):
            lines.append(f"  {key}: [" + ", ".join(_number(x) for x in p[key]) + "]")
        lines += ["  effort: []", "  time_from_start:", f"    sec: {p['time_from_start']['sec']}",
                  f"    nanosec: {p['time_from_start']['nanosec']}"]
    return "\n".join(lines) + "\n"


def cylinder_references(plan, rate: float) -> tuple[list[str], np.ndarray]:
    """Per controller sample: t_s, then per cylinder its stroke position (m out of its retracted length),
    speed (m/s) and valve flow reference (l/min, signed: module docstring); the column names and rows."""
    crane = plan.crane
    limits = crane.default_data().limits
    if limits.sizes is None:
        raise LiftplanError("the cylinder export needs a crane with hydraulic data", file=crane.source,
                            valid="a crane parameter file (.toml)")
    times = export_times(plan, rate)
    q, v, _ = quintic_sample(plan.t, plan.q, plan.v, plan.a, plan.t[0] + times)
    lengths, transmissions = limits.kinematics(q)
    rates = limits.rates(q, v, transmissions=transmissions)
    columns, values = ["t_s"], [times]
    sizes = limits.sizes
    for i, name in enumerate(limits.cylinder_names):
        actuator = limits.actuators[i]
        speed = rates[i]
        flow = np.sign(speed) * oil_flow(speed, actuator.area_out, actuator.area_in)
        columns += [f"{name}.stroke_m", f"{name}.speed_m_s", f"{name}.valve_flow_lpm"]
        values += [stroke_position(lengths[:, i], sizes.retracted[i], sizes.stroke[i]) * sizes.stroke[i], speed,
                   flow * 6e4]
    return columns, np.stack(values, axis=1)


def cylinders_csv(columns: list[str], rows: np.ndarray) -> str:
    lines = [",".join(columns)]
    lines += [",".join(_number(x) for x in row) for row in rows]
    return "\n".join(lines) + "\n"
