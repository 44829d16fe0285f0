"""`liftplan check PLAN.json --monte-carlo N [--seed S]`: the plan replayed in N other seas.

Each window is the plan's own sea state (`sea_state` of plan.json: the same JONSWAP, wave direction,
vessel and pedestal) in another seeded record (`models.seakeeping.record.sea_record`) at a random start
time in it; the plan's trajectory is checked there with the exact dynamics (`planner.check.check_trajectory`,
every limit). Reported: the fraction of windows in which any limit is exceeded with its Clopper-Pearson
interval (scipy.stats.binomtest), the binding limit of each exceeded window and where along the lift, the
distribution of every cylinder's peak utilisation, and whether the fraction is within the plan's stated
non-exceedance probability.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from liftplan.models.errors import LiftplanError
from liftplan.models.files import json_text
from liftplan.models.seakeeping.record import record_period, sea_record

from .check import check_trajectory
from .planfile import read_plan
from .progress import progress

MAX_WINDOWS = 10_000
WINDOWS_PER_RECORD = 25        # windows share a record (each record costs as much as ~20 checks)
QUANTILES = (0.0, 0.05, 0.5, 0.95, 0.99, 1.0)


@dataclass(frozen=True)
class MonteCarloReport:
    """The plan in `windows` seas: per window its seed, start time, whether every limit held, the most
    utilised limit (name, utilisation, time) and each cylinder's peak utilisation."""

    source: str
    probability: float | None
    seeds: np.ndarray
    start_times: np.ndarray
    ok: np.ndarray
    worst_name: list
    worst_utilisation: np.ndarray
    worst_t: np.ndarray
    worst_s: np.ndarray
    cylinder_peaks: dict

    @property
    def windows(self) -> int:
        return int(self.ok.size)

    @property
    def exceeded(self) -> int:
        return int(np.count_nonzero(~self.ok))

    @property
    def exceeded_fraction(self) -> float:
        return self.exceeded / self.windows

    def interval(self, confidence: float = 0.95) -> tuple[float, float]:
        from scipy.stats import binomtest

        ci = binomtest(self.exceeded, self.windows).proportion_ci(confidence, method="exact")
        return float(ci.low), float(ci.high)

    @property
    def within_probability(self) -> bool | None:
        """The exceeded fraction is consistent with the plan's 1 - probability (its 95 % interval reaches
        below it); None when the plan states none."""
        if self.probability is None:
            return None
        return self.interval()[0] <= 1.0 - self.probability

    def binding(self) -> dict:
        """Per limit, how many windows it was the most utilised limit in, and in how many it was exceeded."""
        out: dict = {}
        for name, ok in zip(self.worst_name, self.ok):
            entry = out.setdefault(name, {"windows": 0, "exceeded": 0})
            entry["windows"] += 1
            entry["exceeded"] += int(not ok)
        return dict(sorted(out.items(), key=lambda kv: -kv[1]["windows"]))

    def to_dict(self) -> dict:
        lo, hi = self.interval()
        failed = [{"seed": int(self.seeds[i]), "start_time_s": float(self.start_times[i]), "limit": self.worst_name[i],
                   "utilisation": float(self.worst_utilisation[i]), "t_s": float(self.worst_t[i]),
                   "fraction_of_lift": float(self.worst_s[i])} for i in np.flatnonzero(~self.ok)]
        return {"format": "liftplan.montecarlo/1", "plan": self.source, "windows": self.windows,
                "exceeded": self.exceeded, "exceeded_fraction": self.exceeded_fraction,
                "exceeded_fraction_95ci": [lo, hi], "probability": self.probability,
                "within_probability": self.within_probability, "binding": self.binding(), "exceeded_windows": failed,
                "peak_utilisation": {name: {"quantiles": {f"{q:g}": float(np.quantile(v, q)) for q in QUANTILES},
                                            "values": v.tolist()} for name, v in self.cylinder_peaks.items()}}

    def format_table(self) -> str:
        lo, hi = self.interval()
        p = self.probability
        lines = [f"Monte Carlo check of {self.source}: {self.windows} windows (other seeds, random start times)",
                 f"  any limit exceeded in {self.exceeded} ({100 * self.exceeded_fraction:.2f} %, 95 % interval "
                 f"{100 * lo:.2f} .. {100 * hi:.2f} %)"
                 + ("" if p is None else f"; the plan states non-exceedance {p:g} ({100 * (1 - p):.2f} % allowed)"),
                 "  most utilised limit (windows, of them exceeded):"]
        lines += [f"    {name}: {e['windows']}, {e['exceeded']}" for name, e in self.binding().items()]
        lines.append(f"  peak utilisation per cylinder  {'min':>7} {'5%':>7} {'50%':>7} {'95%':>7} {'99%':>7} {'max':>7}")
        for name, v in self.cylinder_peaks.items():
            lines.append(f"    {name:<26} " + " ".join(f"{100 * np.quantile(v, q):6.1f}%" for q in QUANTILES))
        for i in np.flatnonzero(~self.ok)[:10]:
            lines.append(f"  exceeded: {self.worst_name[i]} at {100 * self.worst_utilisation[i]:.1f} % at t = "
                         f"{self.worst_t[i]:.2f} s ({100 * self.worst_s[i]:.0f} % into the lift), seed "
                         f"{self.seeds[i]}, start {self.start_times[i]:.1f} s")
        if p is not None:
            lines.append(("PASS" if self.within_probability else "FAIL") + ": the exceeded fraction is "
                         + ("" if self.within_probability else "not ") + "within the plan's stated probability")
        return "\n".join(lines)


def _check_count(windows, seed) -> tuple[int, int]:
    if isinstance(windows, bool) or not isinstance(windows, (int, np.integer)) or not 1 <= windows <= MAX_WINDOWS:
        raise LiftplanError(f"--monte-carlo {windows!r}", key="--monte-carlo", valid=f"1 .. {MAX_WINDOWS} windows")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2 ** 63:
        raise LiftplanError(f"--seed {seed!r}", key="--seed", valid="0 .. 2^63 - 1")
    return int(windows), int(seed)


def monte_carlo(plan, windows: int, seed: int = 0, **options) -> MonteCarloReport:
    """Replay a plan (`planner.planfile.Plan` or the path of a plan.json) in ``windows`` other seas; options
    as `planner.check.check_trajectory` (daf, load_factor, buckling). The same (plan, windows, seed) gives
    the same report bit for bit."""
    windows, seed = _check_count(windows, seed)
    if not hasattr(plan, "raw"):
        plan = read_plan(plan)
    sea = plan.raw.get("sea_state")
    if not isinstance(sea, dict):
        raise LiftplanError("a Monte Carlo check needs the plan's sea state; this plan is for calm water",
                            file=plan.path, key="sea_state")
    try:
        args = (float(sea["hs_m"]), float(sea["tp_s"]), float(sea.get("gamma", 3.3)), float(sea.get("heading_deg", 180.0)),
                float(sea.get("speed_m_s", 0.0)), tuple(float(x) for x in sea.get("pedestal_m", (0.0, 0.0, 0.0))))
        vessel = sea.get("vessel")
        period = record_period(float(sea["record_period_s"]) if sea.get("record_period_s") is not None else None)
        probability = sea.get("probability")
        probability = None if probability is None or sea.get("envelope") is None else float(probability)
    except (KeyError, TypeError, ValueError) as err:
        raise LiftplanError(f"cannot read the sea state ({err})", file=plan.path, key="sea_state",
                            valid="hs_m, tp_s, gamma, heading_deg, speed_m_s, pedestal_m, record_period_s") from None
    if vessel is not None and not isinstance(vessel, str):
        raise LiftplanError(f"vessel {vessel!r}", file=plan.path, key="sea_state.vessel", valid="null or a path")
    duration = float(plan.t[-1] - plan.t[0])
    if duration > period:
        raise LiftplanError(f"the plan lasts {duration:.0f} s, longer than its sea's record", file=plan.path,
                            key="sea_state.record_period_s")
    # two streams, so the first windows of a larger run are those of a smaller one
    n_records = math.ceil(windows / WINDOWS_PER_RECORD)
    record_seeds = np.random.default_rng([seed, 0]).integers(0, 2 ** 63 - 1, size=n_records, dtype=np.int64)
    seeds = np.repeat(record_seeds, WINDOWS_PER_RECORD)[:windows]
    starts = np.random.default_rng([seed, 1]).uniform(0.0, period, size=windows)
    options.setdefault("load_kg", plan.load_kg)
    t = plan.t - plan.t[0]
    ok = np.zeros(windows, dtype=bool)
    names, util, wt, ws = [], np.zeros(windows), np.zeros(windows), np.zeros(windows)
    peaks: dict = {}
    for i in progress(range(windows), "Monte Carlo windows"):
        base = sea_record(*args, seed=int(seeds[i]), vessel=vessel, period=period).window(float(starts[i]), t)
        report = check_trajectory(plan.crane, plan.t, plan.q, plan.v, plan.a, base, source=plan.path, **options)
        ok[i] = report.ok
        worst = report.worst if report.ok else max(report.failed, key=lambda r: r.utilisation_max)
        names.append(worst.name)
        util[i], wt[i] = worst.utilisation_max, worst.t
        ws[i] = (worst.t - plan.t[0]) / duration if duration > 0 else 0.0
        for k, name in enumerate(report.loads.names):
            peaks.setdefault(name, np.zeros(windows))[i] = float(report.loads.utilisation[:, k].max())
    return MonteCarloReport(plan.path, probability, seeds, starts, ok, names, util, wt, ws, peaks)


def run_monte_carlo(args, plan=None, **options) -> int:
    """The CLI: 0 when the exceeded fraction is within the plan's stated probability (or the plan states
    none and no window exceeds a limit), else 1."""
    report = monte_carlo(plan if plan is not None else args.plan, args.monte_carlo, args.seed, **options)
    if args.json:
        print(json_text(report.to_dict()))
    else:
        print(report.format_table())
    passed = report.within_probability if report.probability is not None else report.exceeded == 0
    return 0 if passed else 1
