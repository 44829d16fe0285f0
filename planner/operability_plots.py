"""Pictures of an operability result and its weather windows (PNG, matplotlib's Agg backend).

Reads the result through `planner.operability_result` only (imports run one way: the sweep and the windows
call these, never the other way round). Each picture is built by a `*_figure` function (tests read its
artists) and saved by the function of the picture's name.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from liftplan.models.files import atomic_path

from .operability_result import DirectionArc, limit_reached, operational_limit

# the four states of a hindcast step (planner.windows.STATES), in the order of the monthly bars
STATE_COLOURS = {"operable": "tab:green", "above_limit": "tab:red", "not_judged": "0.6", "missing": "black"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path) -> Path:
    """Through a temporary file and a rename; no timestamp in the PNG, so the bytes repeat."""
    plt = _pyplot()
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=110, metadata={"Software": None})
    finally:
        plt.close(fig)
    return path


def _load_index(ds, load_kg) -> int:
    return 0 if load_kg is None else int(np.argmin(np.abs(ds.load_kg.values - load_kg)))


# ---------------------------------------------------------------------------------------------------
# The operational limit against Tp: one panel per direction

def operability_figure(ds, load_kg: float | None = None):
    """One panel per swept direction (so none hides another): every cell a marker at its swept (Tp, Hs),
    coloured by its binding limit (a cross where it is not feasible); the operational limit a line through
    the swept Tp only, a triangle where it is not reached within the swept Hs (the limit is at least that)."""
    plt = _pyplot()
    k = _load_index(ds, load_kg)
    sub = ds.isel(load_kg=k)
    lim = operational_limit(ds).isel(load_kg=k)
    reached = limit_reached(ds).isel(load_kg=k)
    mus = sub.wave_direction_deg.values
    ncol = min(4, len(mus))
    nrow = math.ceil(len(mus) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.2 * ncol + 2.6, 2.6 * nrow + 0.8), sharex=True, sharey=True,
                             squeeze=False)
    names = sorted({str(x) for x in sub.binding_limit.values.ravel()} - {""})
    cmap = plt.get_cmap("tab10")
    colour = {n: cmap(i % 10) for i, n in enumerate(names)}
    hs, tp = sub.hs_m.values, sub.tp_s.values
    for j, mu in enumerate(mus):
        ax = axes.flat[j]
        cell = sub[["binding_limit", "feasible"]].sel(wave_direction_deg=mu).transpose("hs_m", "tp_s")
        binding, feasible = cell.binding_limit.values.astype(str), cell.feasible.values.astype(bool)
        for name in names + [""]:
            for ok, marker in ((True, "o"), (False, "x")):
                sel = (binding == name) & (feasible == ok)
                if sel.any():
                    ii, tt = np.nonzero(sel)
                    ax.plot(tp[tt], hs[ii], marker, ls="none", ms=4, color=colour.get(name, "0.5"))
        line = lim.sel(wave_direction_deg=mu).values
        ax.plot(tp, line, "-", lw=1.4, color="k")
        top = ~reached.sel(wave_direction_deg=mu).values
        if top.any():
            ax.plot(tp[top], line[top], "^", ls="none", ms=7, mfc="none", color="k")
        ax.set_title(f"mu {mu:g} deg", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.set_xticks(tp)
        ax.tick_params(labelsize=7)
    for ax in axes.flat[len(mus):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("peak period Tp (s)", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("Hs (m)", fontsize=8)
    handles = [plt.Line2D([], [], marker="o", ls="none", color=colour[n], label=f"binding: {n}") for n in names]
    handles += [plt.Line2D([], [], marker="x", ls="none", color="0.3", label="not feasible"),
                plt.Line2D([], [], ls="-", color="k", label="operational limit"),
                plt.Line2D([], [], marker="^", ls="none", mfc="none", color="k",
                           label=f"not reached: at least {float(hs.max()):g} m")]
    fig.legend(handles=handles, fontsize=7, loc="upper right")
    fig.suptitle(f"operational limit, {ds.attrs.get('method')}, load {float(sub.load_kg):g} kg "
                 f"({DirectionArc(tuple(float(m) for m in mus)).describe()})", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1 - 2.4 / (3.2 * ncol + 2.6), 0.95))
    return fig


def operability_diagram(ds, path, load_kg: float | None = None) -> Path:
    return _save(operability_figure(ds, load_kg), path)


# ---------------------------------------------------------------------------------------------------
# The operational limit against direction

LINESTYLES = ("-", "--", ":", "-.")
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")


def polar_figure(ds, load_kg: float | None = None):
    """Left: the operational limit Hs against mu (0 following at the top, 180 head seas), one line per Tp,
    each with its own line style and marker, drawn widest first so that equal limits show as nested lines;
    the line closed round only when the swept directions close the circle. Right: the same numbers as a
    table (rows Tp, columns mu, '+' where not reached), so that no value hides behind another."""
    plt = _pyplot()
    k = _load_index(ds, load_kg)
    lim = operational_limit(ds).isel(load_kg=k).transpose("tp_s", "wave_direction_deg")
    reached = limit_reached(ds).isel(load_kg=k).transpose("tp_s", "wave_direction_deg")
    mu = lim.wave_direction_deg.values.astype(float)
    arc = DirectionArc(tuple(mu))
    tps = lim.tp_s.values
    fig = plt.figure(figsize=(12, 6))
    ax = fig.add_subplot(1, 2, 1, projection="polar")
    th = np.deg2rad(mu)
    if arc.closed:
        th = np.append(th, th[0] + 2 * np.pi)
    n = len(tps)
    for i, tp in enumerate(tps):
        r = lim.sel(tp_s=tp).values
        if arc.closed:
            r = np.append(r, r[0])
        ax.plot(th, r, LINESTYLES[i % 4], marker=MARKERS[i % len(MARKERS)], ms=3 + 5 * (n - i) / n,
                lw=1 + 2.5 * (n - i) / n, mfc="none", zorder=2 + i, label=f"Tp {tp:g} s")
    ax.set_theta_zero_location("N")       # bow up: mu = 0 (waves travelling forward) at the top
    ax.set_title(f"operational limit Hs (m) against mu, load {float(lim.load_kg):g} kg\n{arc.describe()}",
                 fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(-0.15, 1.12))
    tab = fig.add_subplot(1, 2, 2)
    values = lim.values
    tab.imshow(values, cmap="viridis", aspect="auto", origin="lower", vmin=0.0,
               vmax=max(float(np.max(values)), 1e-9))
    for i in range(values.shape[0]):
        for j in range(values.shape[1]):
            tab.text(j, i, f"{values[i, j]:.2g}{'' if reached.values[i, j] else '+'}", ha="center", va="center",
                     fontsize=7, color="w" if values[i, j] < 0.6 * np.max(values) else "k")
    tab.set_xticks(range(len(mu)), [f"{m:g}" for m in mu], fontsize=7)
    tab.set_yticks(range(len(tps)), [f"{t:g}" for t in tps], fontsize=7)
    tab.set_xlabel("wave direction mu (deg)")
    tab.set_ylabel("Tp (s)")
    tab.set_title(f"Hs limit (m); +: not reached, at least {float(ds.hs_m.max()):g} m", fontsize=9)
    fig.tight_layout()
    return fig


def polar_limit(ds, path, load_kg: float | None = None) -> Path:
    return _save(polar_figure(ds, load_kg), path)


# ---------------------------------------------------------------------------------------------------
# A hindcast and its weather windows

def windows_title(report) -> str:
    """What a windows picture was judged with: the heading, alpha, D, the swept Tp and arc, --extend."""
    tp = report.swept_tp_s
    return (f"{Path(report.source).name}: vessel heading {report.heading}, alpha {report.alpha_text}, "
            f"D {report.duration_h:g} h, swept Tp {tp[0]:g}-{tp[1]:g} s"
            + (" (edge limits held beyond it: --extend)" if report.extend else "")
            + f", {report.directions}")


def windows_figure(hc, operable, limit, windows_s, alpha=1.0, report=None, state=None):
    """Top: the hindcast's Hs and alpha x the limit it was judged against (alpha one number or one per step,
    as `--alpha dnv` gives), the weather windows shaded (each
    from its start to its end exactly), the steps not judged in grey. With a report (planner.windows'
    `WindowReport`): the hindcast's Tp against the swept range, and per month the shares operable, above
    the limit, not judged and missing; the title states heading, alpha, D and the swept Tp."""
    plt = _pyplot()
    rows = 3 if report is not None else 1
    fig, axes = plt.subplots(rows, 1, figsize=(11, 3.2 * rows), squeeze=False,
                             gridspec_kw={"height_ratios": [2, 1, 1.2][:rows]})
    ax = axes[0, 0]
    t = hc.time.astype("datetime64[s]")
    step = np.timedelta64(int(round(hc.step_s)), "s")
    ax.plot(t, hc.hs, lw=0.8, color="C0", label="Hs (hindcast)")
    one = np.ndim(alpha) == 0
    ax.plot(t, np.asarray(alpha, dtype=float) * np.asarray(limit, dtype=float), lw=0.8, color="C3",
            label=f"{float(alpha):g} x operational limit" if one else "DNV alpha x operational limit")
    t0 = hc.time[0]
    for a, b in windows_s:
        ax.axvspan(t0 + np.timedelta64(int(round(a)), "s"), t0 + np.timedelta64(int(round(b)), "s"),
                   color="tab:green", alpha=0.25, lw=0, gid="weather window")
    if state is not None:       # the runs of steps not judged, each step [t, t + step), a gap ending a run
        grey = np.asarray(state) == list(STATE_COLOURS).index("not_judged")
        joined = np.concatenate([[False], np.diff(t.astype(np.int64)) <= 1.5 * hc.step_s])
        first = np.nonzero(grey & ~(np.concatenate([[False], grey[:-1]]) & joined))[0]
        for i in first:
            j = i
            while j + 1 < len(t) and grey[j + 1] and joined[j + 1]:
                j += 1
            ax.axvspan(t[i], t[j] + step, color="0.85", lw=0, zorder=0, gid="not judged")
    handles, _ = ax.get_legend_handles_labels()
    from matplotlib.patches import Patch

    handles.append(Patch(color="tab:green", alpha=0.25, label="weather window"))
    if state is not None:
        handles.append(Patch(color="0.85", label="not judged (outside the sweep)"))
    ax.legend(handles=handles, fontsize=8, loc="upper right")
    ax.set_ylabel("Hs (m)")
    ax.grid(True, alpha=0.3)
    if report is None:
        ax.set_title(f"{Path(hc.source).name}: operable {100 * float(np.mean(operable)):.1f} % of the steps")
    else:
        s = report.shares
        ax.set_title(windows_title(report) + "\n" + ", ".join(
            f"{k.replace('_', ' ')} {100 * v:.1f} %" for k, v in s.items()), fontsize=9)
        tax = axes[1, 0]
        tax.plot(t, hc.tp, lw=0.8, color="C1", label="Tp (hindcast)")
        tax.axhspan(report.swept_tp_s[0], report.swept_tp_s[1], color="C1", alpha=0.15, lw=0, label="swept Tp")
        tax.set_ylabel("Tp (s)")
        tax.grid(True, alpha=0.3)
        tax.legend(fontsize=8, loc="upper right")
        tax.sharex(ax)
        bax = axes[2, 0]
        months = list(report.monthly_shares)
        bottom = np.zeros(len(months))
        for key, colour in STATE_COLOURS.items():
            v = np.array([report.monthly_shares[m][key] for m in months])
            bax.bar(range(len(months)), 100 * v, bottom=100 * bottom, color=colour, label=key.replace("_", " "),
                    gid=key)
            bottom += v
        bax.set_xticks(range(len(months)), months, fontsize=7)
        bax.set_ylabel("share of the month (%)")
        bax.set_ylim(0, 100)
        bax.legend(fontsize=7, ncol=4, loc="lower right")
    for a in axes[:2, 0]:
        for label in a.get_xticklabels():
            label.set_rotation(20)
            label.set_horizontalalignment("right")
    fig.tight_layout()
    return fig


def hindcast_windows(hc, operable, limit, windows_s, path, alpha=1.0, report=None, state=None) -> Path:
    """The picture of `windows_figure`, saved."""
    return _save(windows_figure(hc, operable, limit, windows_s, alpha, report, state), path)
