"""The PNG plots of a plan and of a sea state (matplotlib Figures rendered by Agg).

Each `*_figure` returns the Figure, `write_plots` and `write_sea_plot` write PNGs atomically: joint
angles (deg) and telescope extensions (mm) in separate rows, positions and speeds, every line its own
colour, dash and marker, each joint's speed limit drawn; rod forces (+ push) against the push and pull
capacity and the buckling limit at the rod's length; flows against the pump capacity and the valve
ratings; the vessel's heave and the crane base's vertical motion about their means, roll and pitch,
beside the crane base's specific force and angular acceleration (what loads the crane) and the sea's
envelope the plan was planned against; for a hanging load (plan.json's `swing` samples) the swing angle from
the vertical, each pin's angle and rate over the lift and on through the residual swing after set-down (marked).
Every limit line lies inside its axes (a buckling allowance far
above the force scale is stated in a label instead). Segment names sit on the segment boundaries, every
axis states its unit, and a legend goes in a corner no line crosses or else outside the axes.
`write_sea_plot` draws the wave spectrum with its peak omega_p = 2 pi / Tp, the RAOs (translations in
m/m and rotations in deg/m on separate axes) and the response spectra for `liftplan sea --plot`.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from scipy.spatial.transform import Rotation

from liftplan.models.basemotion import STANDARD_GRAVITY
from liftplan.models.crane import is_prismatic
from liftplan.models.errors import LiftplanError
from liftplan.models.files import atomic_path
from liftplan.models.limits import Limits
from liftplan.models.seakeeping.report import resolve_vessel
from liftplan.models.seakeeping.response import point_translation_rao
from liftplan.models.seakeeping.spectra import jonswap

from .plan_series import (as_plan, buckling_allowance, cylinder_series, plan_segments, pump_series, sea_envelope,
                          sea_state_of, swing_series, vessel_poses)


def _save(fig, path: Path) -> Path:
    """Save a figure as PNG, atomically (`models.files.atomic_path`)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    return path


KN = 1e-3      # N -> kN
LPM = 6e4      # m^3/s -> l/min
BUCKLING_IN_SCALE = 2.5   # a buckling line up to this many times the force scale is drawn inside the axes
# one style per line of a panel: colour, dash pattern and marker all differ, and the markers of
# neighbouring lines sit at different samples, so lines that coincide (the two telescopes retracting
# together) stay distinguishable
LINE_STYLES = (("-", "o"), ("--", "s"), ("-.", "^"), (":", "D"), ((0, (6, 2, 1, 2, 1, 2)), "v"), ((0, (2, 1)), "P"))
LEGEND_OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0, "fontsize": 8}
LEGEND_CORNERS = ("upper right", "upper left", "lower right", "lower left")


def _figure(rows: int, cols: int, height: float, width: float = 10.0, **subplots):
    """A matplotlib Figure (not registered with pyplot, so none is left open) and its axes (rows, cols)."""
    fig = Figure(figsize=(width, height), layout="constrained")
    return fig, fig.subplots(rows, cols, squeeze=False, **subplots)


def legend_overlaps_data(ax, legend=None) -> bool:
    """Whether the legend's box, as laid out, meets any line drawn in the axes (display coordinates; a
    segment between two samples counts, not only the samples)."""
    legend = legend if legend is not None else ax.get_legend()
    box = legend.get_window_extent()
    return any(line.get_transform().transform_path(line.get_path()).intersects_bbox(box, filled=False)
               for line in ax.get_lines())


def _place_legends(fig, axes) -> None:
    """Each axes' legend in the first corner that no line crosses, else outside the axes on the right. One
    layout for all: a legend inside the axes does not change it, and its box is known without redrawing."""
    fig.draw_without_rendering()
    for ax in axes:
        for loc in LEGEND_CORNERS:
            if not legend_overlaps_data(ax, ax.legend(loc=loc, fontsize=8)):
                break
        else:
            _legend_outside(ax)


def _legend_outside(ax):
    legend = ax.legend(**LEGEND_OUTSIDE)
    legend.set_gid("outside")
    return legend


def _settle_legends(fig):
    """After the layout has settled (legends moved outside shrink the axes), move any legend inside the
    axes that now meets a line outside; returns the figure."""
    for _ in range(3):
        fig.draw_without_rendering()
        moved = False
        for ax in fig.axes:
            legend = ax.get_legend()
            if legend is not None and legend.get_gid() != "outside" and legend_overlaps_data(ax, legend):
                _legend_outside(ax)
                moved = True
        if not moved:
            break
    return fig


def _line_style(i: int, n_samples: int, n_lines: int) -> dict:
    ls, marker = LINE_STYLES[i % len(LINE_STYLES)]
    step = max(2, n_samples // 10)
    return {"color": f"C{i % 10}", "ls": ls, "lw": 1.5, "marker": marker, "ms": 5,
            "markevery": (int(i * step / max(n_lines, 1)) % step, step)}


def _segments(ax, plan, names: bool = False) -> None:
    """Segment boundaries as dotted lines; with `names`, each segment's name on its starting boundary
    (a tick of a secondary x axis along the top, so no name covers the data)."""
    segs = plan_segments(plan)
    for b in sorted({s[1] for s in segs} | {s[2] for s in segs}):
        ax.axvline(b, color="0.45", lw=0.8, ls=":", gid="segment-boundary")
    if names and segs:
        top = ax.secondary_xaxis("top")
        top.set_xticks([s[1] for s in segs], labels=[s[0] for s in segs])
        top.tick_params(axis="x", labelsize=8, direction="in", length=6)
        for label in top.get_xticklabels():
            label.set_horizontalalignment("left")
        top.set_gid("segment-names")


def _x_label(ax, label: str) -> None:
    """The x label on the bottom row only (the axes above share its x axis and hide their tick labels)."""
    spec = ax.get_subplotspec()
    if spec is None or spec.is_last_row():
        ax.set_xlabel(label)
    ax.grid(alpha=0.3)


def _time_axis(ax) -> None:
    _x_label(ax, "time (s)")


def joints_figure(plan):
    """Joint angles (deg) and telescope extensions (mm) in separate rows, positions left, speeds right, with
    each joint's speed limit (`models.limits.Limits.speed_limit`, the `<joint>.speed` limit) drawn at +- its
    value; joints of one limit share its lines."""
    crane = plan.crane
    speed_limit = Limits.of(crane).speed_limit
    groups = [([i for i in range(crane.nq) if not is_prismatic(crane, i)], 180.0 / math.pi,
               "joint angle (deg)", "angular speed (deg/s)", "deg/s"),
              ([i for i in range(crane.nq) if is_prismatic(crane, i)], 1e3,
               "extension (mm)", "extension speed (mm/s)", "mm/s")]
    groups = [g for g in groups if g[0]]
    fig, axes = _figure(len(groups), 2, 2.9 * len(groups) + 1.0, width=12.0, sharex=True)
    for row, (idx, scale, q_label, v_label, v_unit) in zip(axes, groups):
        aq, av = row
        for n, i in enumerate(idx):
            style = _line_style(n, plan.t.size, len(idx))
            aq.plot(plan.t, plan.q[:, i] * scale, label=crane.joint_names[i], **style)
            av.plot(plan.t, plan.v[:, i] * scale, label=crane.joint_names[i], **style)
        _speed_limits(av, [(n, crane.joint_names[i], speed_limit[i] * scale) for n, i in enumerate(idx)], v_unit)
        aq.set_ylabel(q_label)
        av.set_ylabel(v_label)
        _legend_outside(av)
    for k, ax in enumerate(axes.ravel()):
        _time_axis(ax)
        _segments(ax, plan, names=k < 2)
    fig.suptitle(f"joint motions: {plan.raw.get('method', 'plan')}, {plan.t[-1] - plan.t[0]:.2f} s")
    return fig


def _speed_limits(ax, joints, unit: str) -> None:
    """Horizontal lines at +- each finite speed limit (gid "speed-limit"), in the joint's colour, or grey for a
    limit several joints share; `joints`: (line number in the panel, name, limit in the panel's unit)."""
    shared: list[tuple[float, list]] = []
    for n, name, limit in joints:
        if not math.isfinite(limit):
            continue
        for value, members in shared:
            if math.isclose(value, limit, rel_tol=1e-9):
                members.append((n, name))
                break
        else:
            shared.append((limit, [(n, name)]))
    for limit, members in shared:
        colour = f"C{members[0][0] % 10}" if len(members) == 1 else "0.35"
        names = ", ".join(name for _, name in members)
        for sign, label in ((1.0, f"{names} speed limit +-{limit:.4g} {unit}"), (-1.0, "_nolegend_")):
            ax.axhline(sign * limit, color=colour, ls=(0, (7, 3)), lw=1.1, alpha=0.85, label=label,
                       gid="speed-limit")


def cylinder_forces_figure(plan):
    """Each cylinder's rod force (kN, + push, - pull) against its push and pull capacity and against the
    buckling allowance at the rod's actual length (`buckling_allowance`). The axes hold every limit line; only a
    buckling allowance above BUCKLING_IN_SCALE times the larger of the push capacity and the force (a short
    rod, far from binding) leaves the axes, and a label in the panel states its highest value."""
    series = cylinder_series(plan)
    allowance = buckling_allowance(plan) if series else {}
    n = max(1, len(series))
    fig, axes = _figure(n, 1, 2.3 * n + 1.0, sharex=True)
    for k, (ax, (name, c)) in enumerate(zip(axes[:, 0], series.items())):
        force, push, pull = c.force * KN, c.push * KN, c.pull * KN
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.plot(plan.t, force, color="C0", lw=1.8, label="rod force", gid="force")
        ax.axhline(push, color="C3", ls="--", lw=1.2, label="push capacity (+)", gid="push")
        ax.axhline(-pull, color="C1", ls="--", lw=1.2, label="pull capacity (-)", gid="pull")
        top = max(push, float(np.max(force)))
        if name in allowance:
            buckling = allowance[name] * KN
            ax.plot(plan.t, buckling, color="C4", ls="-.", lw=1.4, label="buckling limit at the rod's length (+)",
                    gid="buckling")
            highest = float(np.max(buckling))
            if highest <= BUCKLING_IN_SCALE * top:
                top = max(top, highest)       # the whole limit line inside the axes
            else:                             # a short rod's allowance far above the capacity: say where it runs
                ax.annotate(f"buckling limit above the axes, up to {highest:.4g} kN", xy=(0.99, 0.97),
                            xycoords="axes fraction", ha="right", va="top", fontsize=8, color="C4",
                            gid="buckling-off-scale")
        ax.set_ylim(-1.15 * max(pull, float(np.max(-force))), 1.15 * top)
        ax.set_ylabel(f"{name}\nforce (kN), + push")
        title = f"{name}: max {100 * c.utilisation_max:.0f} % of capacity" if c.utilisation_max is not None else name
        if c.buckling_utilisation_max is not None:
            title += f", {100 * c.buckling_utilisation_max:.0f} % of buckling limit"
        ax.set_title(title, loc="left", fontsize=9)
        _time_axis(ax)
        _segments(ax, plan, names=k == 0)
        _legend_outside(ax)
    fig.suptitle("rod forces: + push (extends the rod), - pull")
    return fig


def flows_figure(plan):
    """Each cylinder's flow and their sum (the pump's) against the pump capacity (l/min), and each cylinder's
    valve rating where its crane gives one (the `<cylinder>.valve` limit of `models.limits`); the legend
    outside the axes, so it never covers a plateau where the pump limit binds."""
    fig, axes = _figure(1, 1, 4.8)
    ax = axes[0, 0]
    series = cylinder_series(plan)
    valves = {a.name: a.valve_flow for a in Limits.of(plan.crane).actuators
              if a.cylinder is not None and math.isfinite(a.valve_flow)}
    for i, (name, c) in enumerate(series.items()):
        if c.flow is not None:
            style = _line_style(i, plan.t.size, len(series))
            style["lw"] = 1.0
            ax.plot(plan.t, c.flow * LPM, label=name, **style)
        if name in valves:
            ax.axhline(valves[name] * LPM, color=f"C{i % 10}", ls=(0, (7, 3)), lw=1.0, alpha=0.85,
                       label=f"{name} valve rating {valves[name] * LPM:.4g} l/min", gid="valve-rating")
    pump_flow, pump_capacity = pump_series(plan)
    if pump_flow is not None:
        ax.plot(plan.t, pump_flow * LPM, color="k", lw=2.2, label="pump flow (sum)", gid="pump-flow")
    if pump_capacity is not None:
        ax.axhline(pump_capacity * LPM, color="C3", ls="--", lw=1.2, label="pump capacity", gid="pump-capacity")
    ax.set_ylabel("oil flow into the cylinders (l/min)")
    ax.set_title("hydraulic flows", loc="left", fontsize=10)
    _time_axis(ax)
    _segments(ax, plan, names=True)
    _place_legends(fig, [ax])
    return _settle_legends(fig)


def base_heave_roll_pitch(base, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Height (m, the base origin's z in the earth frame O), roll and pitch (rad, Z-Y-X Euler angles of
    the base axes)."""
    s = base.sample(np.clip(times, base.t[0], base.t[-1])) if len(base.t) > 1 else base.sample(times)
    zyx = Rotation.from_matrix(s.rotation).as_euler("ZYX")
    return s.position[:, 2], zyx[:, 2], zyx[:, 1]


def base_accelerations(base, times) -> tuple[np.ndarray, np.ndarray]:
    """The crane base's specific force (`models.basemotion.BaseMotion.specific_force`, m/s^2) and angular
    acceleration (rad/s^2), (N, 3) each in base axes: what the sea adds to the crane's loads."""
    s = base.sample(np.clip(times, base.t[0], base.t[-1])) if len(base.t) > 1 else base.sample(times)
    return s.specific_force(), s.acceleration[:, 3:]


def base_motion_figure(plan):
    """Left, the displacements: the vessel's heave (G's vertical motion) and the crane base's vertical motion,
    each about its mean over the plan (m), and roll and pitch (deg). Right, the accelerations that load the
    crane, in base axes: the specific force less its still value (0, 0, g) (m/s^2) and the angular acceleration
    (rad/s^2), with the +- half-widths of the sea's envelope the plan was planned against, when it states one."""
    height, roll, pitch = base_heave_roll_pitch(plan.base, plan.t)
    force, angular = base_accelerations(plan.base, plan.t)
    heave_g = vessel_poses(plan, plan.t)[:, 2, 3]
    envelope = sea_envelope(plan)
    fig, axes = _figure(2, 2, 5.8, width=14.0, sharex=True)
    (a1, f1), (a2, f2) = axes
    a1.plot(plan.t, heave_g - heave_g.mean(), color="C0", lw=1.6, label="heave of G")
    a1.plot(plan.t, height - height.mean(), color="C2", ls="--", lw=1.4, label="crane base (pedestal)")
    a1.set_ylabel("vertical motion about\nthe mean (m)")
    a2.plot(plan.t, np.degrees(roll), color="C1", lw=1.4, label="roll")
    a2.plot(plan.t, np.degrees(pitch), color="C4", ls="--", lw=1.4, label="pitch")
    a2.set_ylabel("angle (deg)")
    still = np.array([0.0, 0.0, STANDARD_GRAVITY])
    for ax, values, key, label, unit in (
            (f1, force - still, "specific_force_m_s2", ("f_x", "f_y", "f_z - g"), "m/s^2"),
            (f2, angular, "angular_acceleration_rad_s2", ("about x", "about y", "about z"), "rad/s^2")):
        for i in range(3):
            ax.plot(plan.t, values[:, i], color=f"C{i}", ls=("-", "--", "-.")[i], lw=1.4, label=label[i],
                    gid=f"{key}.{'xyz'[i]}")
            if envelope is not None:
                h = float(envelope[key][i])
                for sign, text in ((1.0, f"{label[i]} envelope +-{h:.3g} {unit}"), (-1.0, "_nolegend_")):
                    ax.axhline(sign * h, color=f"C{i}", ls=(0, (7, 3)), lw=1.0, alpha=0.8, label=text,
                               gid=f"envelope.{key}.{'xyz'[i]}")
    a1.set_title("displacements", loc="left", fontsize=9)
    f1.set_title("accelerations at the crane base: what loads the crane" +
                 (" (envelope: the sea's, planned against)" if envelope is not None else ""), loc="left", fontsize=9)
    f1.set_ylabel("specific force less g e_z,\nbase axes (m/s^2)")
    f2.set_ylabel("angular acceleration,\nbase axes (rad/s^2)")
    sea = sea_state_of(plan)
    title = "vessel and crane base motion" + (
        f": Hs {sea['hs_m']:g} m, Tp {sea['tp_s']:g} s, wave direction {sea['heading_deg']:g} deg, "
        f"seed {sea['seed']}" if sea else "")
    fig.suptitle(title)
    for k, ax in enumerate((a1, f1, a2, f2)):
        _time_axis(ax)
        _segments(ax, plan, names=k < 2)
    _place_legends(fig, [a1, f1, a2, f2])
    return _settle_legends(fig)


def swing_figure(plan):
    """A hanging load's swing (plan.json's `swing`, `planner.plan_series.swing_series`) over the lift and
    after it: the swing angle from the vertical (deg; the line from pin 1 to the hanging parts' centre of mass
    against gravity), each pin's angle (deg) with its hanging-still angle at the end pose, and each pin's rate
    (deg/s); set-down (the plan's end) marked in every panel, the residual swing after it drawn on its own
    line. None for a plan without swing samples (a rigid load)."""
    swing = swing_series(plan)
    if swing is None:
        return None
    deg = 180.0 / math.pi
    t_end = float(plan.t[-1])
    fig, axes = _figure(3, 1, 8.2, width=11.0, sharex=True)
    ang, pins, rates = axes[:, 0]
    n_lift, n_after = plan.t.size, swing.t_after.size
    ang.plot(plan.t, swing.angle * deg, color="C0", lw=1.6, label="during the lift", gid="angle-lift")
    ang.plot(swing.t_after, swing.angle_after * deg, color="C3", ls="--", lw=1.6, label="residual after set-down",
             gid="angle-after")
    ang.set_ylabel("swing angle from\nthe vertical (deg)")
    for i, name in enumerate(swing.passive_joints):
        style = _line_style(i, n_lift + n_after, len(swing.passive_joints))
        style.pop("markevery")
        style["marker"] = None
        pins.plot(np.r_[plan.t, swing.t_after], np.r_[swing.q[:, i], swing.q_after[:, i]] * deg, label=name,
                  gid=f"pin.{name}", **style)
        pins.axhline(swing.equilibrium_end[i] * deg, color=style["color"], ls=(0, (7, 3)), lw=0.9, alpha=0.8,
                     label=f"{name} hanging still at the end pose", gid=f"still.{name}")
        rates.plot(np.r_[plan.t, swing.t_after], np.r_[swing.v[:, i], swing.v_after[:, i]] * deg, label=name,
                   gid=f"rate.{name}", **style)
    pins.set_ylabel("pin angle (deg)")
    rates.set_ylabel("pin rate (deg/s)")
    ang.set_title(f"largest swing during the lift {float(np.max(swing.angle)) * deg:.1f} deg; residual after set-down "
                  f"{float(np.max(swing.angle_after)) * deg:.1f} deg over {swing.end_time - t_end:.1f} s (the crane at "
                  f"rest, the deck held still)", loc="left", fontsize=9)
    for k, ax in enumerate(axes[:, 0]):
        ax.axvline(t_end, color="k", lw=1.2, ls="-", alpha=0.7, label="set-down" if k == 0 else "_nolegend_",
                   gid="set-down")
        _time_axis(ax)
        _segments(ax, plan, names=k == 0)
    fig.suptitle(f"hanging load: swing over the lift and after set-down at t = {t_end:.2f} s")
    _place_legends(fig, list(axes[:, 0]))
    return _settle_legends(fig)


def plot_joints(plan, path) -> Path:
    """joints.png: `joints_figure`."""
    return _save(joints_figure(plan), Path(path))


def plot_cylinder_forces(plan, path) -> Path:
    """cylinder_forces.png: `cylinder_forces_figure`."""
    return _save(cylinder_forces_figure(plan), Path(path))


def plot_flows(plan, path) -> Path:
    """flows.png: `flows_figure`."""
    return _save(flows_figure(plan), Path(path))


def plot_base_motion(plan, path) -> Path:
    """base_motion.png: `base_motion_figure`."""
    return _save(base_motion_figure(plan), Path(path))


def plot_swing(plan, path) -> Path:
    """swing.png: `swing_figure` (a plan with swing samples)."""
    fig = swing_figure(plan)
    if fig is None:
        raise LiftplanError("the plan has no swing samples (a rigid load, or a plan written before them)",
                            file=plan.path, key="swing", valid="a plan of a crane with a hanging load")
    return _save(fig, Path(path))


PLOT_FILES = {"joints": "joints.png", "forces": "cylinder_forces.png", "flows": "flows.png",
              "base": "base_motion.png", "swing": "swing.png"}


def write_plots(plan, out_dir) -> list[Path]:
    """The PNG plots of a plan in `out_dir`: joints.png, cylinder_forces.png, flows.png, (with base
    motion) base_motion.png and (a hanging load's swing samples) swing.png. Returns the paths written."""
    plan = as_plan(plan)
    out = Path(out_dir)
    if not out.is_dir() or not os.access(out, os.W_OK):
        raise LiftplanError("the output folder does not exist or is not writable", file=str(out))
    written = [plot_joints(plan, out / PLOT_FILES["joints"])]
    if plan.raw.get("cylinders"):
        written.append(plot_cylinder_forces(plan, out / PLOT_FILES["forces"]))
        written.append(plot_flows(plan, out / PLOT_FILES["flows"]))
    if plan.base is not None:
        written.append(plot_base_motion(plan, out / PLOT_FILES["base"]))
    if swing_series(plan) is not None:
        written.append(plot_swing(plan, out / PLOT_FILES["swing"]))
    return written


def sea_figure(hs: float, tp: float, gamma: float = 3.3, heading_deg: float = 180.0, speed: float = 0.0,
               pedestal=(0.0, 0.0, 0.0), vessel=None):
    """The wave spectrum, the RAO amplitudes (translations in m/m and rotations in deg/m on separate axes)
    and the response spectra S_r = |H|^2 S_zeta (Journee & Massie eq. 6.80) of heave, roll, pitch and the
    pedestal's vertical motion, over the wave frequency."""
    spectrum = jonswap(hs, tp, gamma)
    v = resolve_vessel(vessel, speed, heading_deg, spectrum.omega[-1])
    omega = spectrum.omega
    H = v.rao.interpolate(omega, [heading_deg])[:, 0, :]
    zp = point_translation_rao(H, np.asarray(pedestal, dtype=float))[:, 2]
    S = spectrum.density
    fig = Figure(figsize=(11, 9), layout="constrained")
    ax = fig.subplot_mosaic([["wave", "wave"], ["rao_m", "rao_deg"], ["sr_m", "sr_deg"]], sharex=True)
    where = f"pedestal z at {list(map(float, pedestal))} m"
    peak = 2.0 * math.pi / tp          # the spectrum peaks at omega_p, Tp = 2 pi / omega_p
    ax["wave"].plot(omega, S, color="k", label="S_zeta", gid="spectrum")
    ax["wave"].axvline(peak, color="C3", ls=":", lw=1.2, label=f"peak omega_p = 2 pi / Tp = {peak:.3f} rad/s",
                       gid="peak")
    ax["wave"].set_ylabel("S_zeta (m^2 s/rad)")
    ax["wave"].set_title(f"wave spectrum: JONSWAP Hs {hs:g} m, Tp {tp:g} s, gamma {gamma:g}", fontsize=10)
    ax["rao_m"].plot(omega, np.abs(H[:, 2]), color="C0", label="heave")
    ax["rao_m"].plot(omega, np.abs(zp), color="C2", ls="--", label=where)
    ax["rao_m"].set_ylabel("|RAO| of translations (m/m)")
    ax["rao_deg"].plot(omega, np.degrees(np.abs(H[:, 3])), color="C1", label="roll")
    ax["rao_deg"].plot(omega, np.degrees(np.abs(H[:, 4])), color="C4", ls="--", label="pitch")
    ax["rao_deg"].set_ylabel("|RAO| of rotations (deg/m)")
    for key in ("rao_m", "rao_deg"):
        ax[key].set_title(f"RAOs: {v.name}, wave direction {heading_deg:g} deg", fontsize=10)
    ax["sr_m"].plot(omega, np.abs(H[:, 2]) ** 2 * S, color="C0", label="heave")
    ax["sr_m"].plot(omega, np.abs(zp) ** 2 * S, color="C2", ls="--", label=where)
    ax["sr_m"].set_ylabel("S_r of translations (m^2 s/rad)")
    ax["sr_deg"].plot(omega, np.degrees(np.abs(H[:, 3])) ** 2 * S, color="C1", label="roll")
    ax["sr_deg"].plot(omega, np.degrees(np.abs(H[:, 4])) ** 2 * S, color="C4", ls="--", label="pitch")
    ax["sr_deg"].set_ylabel("S_r of rotations (deg^2 s/rad)")
    ax["wave"].set_xlim(0.0, min(float(omega[-1]), 4.0 * 2.0 * math.pi / tp))   # the band that holds the energy
    fig.suptitle("response spectra S_r = |H|^2 S_zeta (Journee & Massie eq. 6.80)")
    for a in ax.values():
        _x_label(a, "wave frequency omega (rad/s)")
    # the spectrum spans both columns: it reads against its own frequency ticks, not those of the half-width
    # panels below (whose scale is twice as fine)
    ax["wave"].tick_params(axis="x", labelbottom=True)
    ax["wave"].set_xlabel("wave frequency omega (rad/s)")
    _place_legends(fig, list(ax.values()))
    return _settle_legends(fig)


def write_sea_plot(path, hs: float, tp: float, gamma: float = 3.3, heading_deg: float = 180.0,
                   speed: float = 0.0, pedestal=(0.0, 0.0, 0.0), vessel=None) -> Path:
    """`liftplan sea --plot FILE`: `sea_figure` as a PNG."""
    path = Path(path)
    folder = path.resolve().parent
    if not folder.is_dir() or not os.access(folder, os.W_OK):
        raise LiftplanError("cannot write here: the folder does not exist or is not writable", file=str(path))
    return _save(sea_figure(hs, tp, gamma, heading_deg, speed, pedestal, vessel), path)
