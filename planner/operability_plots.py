"""Pictures of an operability result and its weather windows (PNG, matplotlib's Agg backend)."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def _figure(*args, **kwargs):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt, plt.figure(*args, **kwargs)


def _save(plt, fig, path) -> Path:
    """Through a temporary file and a rename; no timestamp in the PNG, so the bytes repeat."""
    from liftplan.models.files import atomic_path

    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=110, metadata={"Software": None})
    finally:
        plt.close(fig)
    return path


def operability_diagram(ds, path, load_kg: float | None = None) -> Path:
    """The operational limit Hs against Tp, one line per wave direction; every cell a dot coloured by its
    binding limit (a cross where the cell is not feasible)."""
    from .operability import operational_limit

    plt, fig = _figure(figsize=(9, 5.5))
    ax = fig.add_subplot(1, 1, 1)
    k = 0 if load_kg is None else int(np.argmin(np.abs(ds.load_kg.values - load_kg)))
    sub = ds.isel(load_kg=k)
    lim = operational_limit(ds).isel(load_kg=k)
    names = sorted({str(x) for x in sub.binding_limit.values.ravel()} - {""})
    cmap = plt.get_cmap("tab10")
    colour = {n: cmap(i % 10) for i, n in enumerate(names)}
    hs, tp = sub.hs_m.values, sub.tp_s.values
    offsets = np.linspace(-0.25, 0.25, len(sub.wave_direction_deg)) * (np.min(np.diff(tp)) if len(tp) > 1 else 1.0)
    for j, mu in enumerate(sub.wave_direction_deg.values):
        ax.plot(tp, lim.sel(wave_direction_deg=mu).values, "-", lw=1.2, label=f"mu {mu:g} deg")
        cell = sub.sel(wave_direction_deg=mu)
        for i, h in enumerate(hs):
            for t_i, t in enumerate(tp):
                name = str(cell.binding_limit.values[i, t_i])
                ok = bool(cell.feasible.values[i, t_i])
                ax.plot(t + offsets[j], h, "o" if ok else "x", ms=3, color=colour.get(name, "0.5"))
    for n in names:
        ax.plot([], [], "o", color=colour[n], label=f"binding: {n}")
    ax.plot([], [], "x", color="0.3", label="not feasible")
    ax.set_xlabel("peak period Tp (s)")
    ax.set_ylabel("Hs (m)")
    ax.set_title(f"operational limit, {ds.attrs.get('method')}, load {float(sub.load_kg):g} kg")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return _save(plt, fig, path)


def polar_limit(ds, path, load_kg: float | None = None) -> Path:
    """The operational limit Hs against wave direction mu (0 following, 180 head seas), one line per Tp."""
    from .operability import operational_limit

    plt, fig = _figure(figsize=(6.5, 6.5))
    ax = fig.add_subplot(1, 1, 1, projection="polar")
    k = 0 if load_kg is None else int(np.argmin(np.abs(ds.load_kg.values - load_kg)))
    lim = operational_limit(ds).isel(load_kg=k)
    mu = lim.wave_direction_deg.values
    order = np.argsort(np.mod(mu, 360))
    for tp in lim.tp_s.values:
        r = lim.sel(tp_s=tp).values[order]
        th = np.deg2rad(np.mod(mu, 360))[order]
        ax.plot(np.append(th, th[:1]), np.append(r, r[:1]), "-o", ms=3, label=f"Tp {tp:g} s")
    ax.set_theta_zero_location("N")       # bow up: mu = 0 (waves travelling forward) at the top
    ax.set_title(f"operational limit Hs (m) against mu, load {float(lim.load_kg):g} kg", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.05, 1.05))
    fig.tight_layout()
    return _save(plt, fig, path)


def hindcast_windows(hc, operable, limit, windows_s, path, alpha: float = 1.0) -> Path:
    """The hindcast's Hs and the limit it was judged against, the weather windows shaded."""
    plt, fig = _figure(figsize=(11, 4))
    ax = fig.add_subplot(1, 1, 1)
    t = hc.time.astype("datetime64[s]").astype("O")
    ax.plot(t, hc.hs, lw=0.8, color="C0", label="Hs (hindcast)")
    ax.plot(t, alpha * np.asarray(limit), lw=0.8, color="C3", label=f"{alpha:g} x operational limit")
    t0 = hc.time[0]
    for a, b in windows_s:
        ax.axvspan((t0 + np.timedelta64(int(a), "s")).astype("O"), (t0 + np.timedelta64(int(b), "s")).astype("O"),
                   color="C2", alpha=0.25, lw=0)
    ax.axvspan(t[0], t[0], color="C2", alpha=0.25, label="weather window")
    ax.set_ylabel("Hs (m)")
    ax.set_title(f"{Path(hc.source).name}: operable {100 * float(np.mean(operable)):.1f} % of the time")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    fig.autofmt_xdate()
    fig.tight_layout()
    return _save(plt, fig, path)
