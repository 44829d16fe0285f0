"""`liftplan check PLAN.json --monte-carlo N [--seed S]`: the plan replayed in N other seas.

Each window is the plan's own sea state (`sea_state` of plan.json: the same JONSWAP, wave direction,
vessel and pedestal) in another seeded record (`models.seakeeping.record.sea_record`) at a random start
time in it; the plan's trajectory is checked there with the exact dynamics (`planner.check.check_trajectory`,
every limit). Reported: the fraction of windows in which any limit is exceeded with its Clopper-Pearson
interval (scipy.stats.binomtest), the binding limit of each exceeded window and where along the lift, the
distribution of every cylinder's peak utilisation, and the verdict against the plan's stated
non-exceedance probability p, judged on the interval, never on the point estimate: "demonstrated" when the
interval's upper bound is at most 1 - p, "exceeded" when its lower bound is above 1 - p, "not demonstrated"
when the interval still holds 1 - p. `monte_carlo_auto` adds windows until the verdict is decided or its cap
is reached (`--monte-carlo auto`).

The windows: each of `WINDOWS_PER_RECORD` consecutive windows comes from one independently seeded record of
the sea (the record seeds from one stream of the run's seed), at start times drawn uniformly over the
record's period (another stream): windows of one record share its waves but lie some 70 s apart on average,
about nine peak periods of an 8 s sea.

A crane with a hanging load: the check simulates the swing in every window (`planner.swing`), so the cylinder
peaks carry the swing's inertial loads, and the report adds the distribution of the residual swing after
set-down over the windows (`residual_swing`: the largest angle from plumb after the plan's end, crane and base
held still; its median, 90 %, 99 % quantiles and maximum, `SWING_QUANTILES`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import binomtest

from liftplan.models.errors import LiftplanError
from liftplan.models.files import json_text
from liftplan.models.seakeeping.record import record_period, sea_record

from .check import check_trajectory
from .planfile import read_plan
from .progress import progress

MAX_WINDOWS = 10_000
AUTO_CAP = 2000                # --monte-carlo auto: the most windows before it says "not demonstrated"
AUTO_FIRST = 50                # ... and its first batch; each batch doubles the windows
CONFIDENCE = 0.95              # the exceedance's two-sided Clopper-Pearson interval the verdict is judged on
WINDOWS_PER_RECORD = 25        # windows share a record (each record costs as much as ~20 checks)
QUANTILES = (0.0, 0.05, 0.5, 0.95, 0.99, 1.0)
SWING_QUANTILES = (0.5, 0.9, 0.99, 1.0)     # the residual swing's distribution over the windows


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
    residual_swing: np.ndarray | None = None    # rad, per window the residual swing after set-down (a hanging load)

    @property
    def windows(self) -> int:
        return int(self.ok.size)

    @property
    def exceeded(self) -> int:
        return int(np.count_nonzero(~self.ok))

    @property
    def exceeded_fraction(self) -> float:
        return self.exceeded / self.windows

    def interval(self, confidence: float = CONFIDENCE) -> tuple[float, float]:
        """The exceeded fraction's exact (Clopper-Pearson) interval (scipy.stats.binomtest)."""
        ci = binomtest(self.exceeded, self.windows).proportion_ci(confidence, method="exact")
        return float(ci.low), float(ci.high)

    @property
    def within_probability(self) -> bool | None:
        """The exceeded fraction is consistent with the plan's 1 - probability (its interval reaches below
        it); None when the plan states none. Consistent is not demonstrated: see `verdict`."""
        if self.probability is None:
            return None
        return self.interval()[0] <= 1.0 - self.probability

    @property
    def verdict(self) -> str:
        """"demonstrated" (the interval's upper bound at most 1 - p), "exceeded" (its lower bound above
        1 - p) or "not demonstrated" (the interval holds 1 - p); for a plan that states no probability (one
        planned against a known realisation, or calm water) "no probability stated"."""
        if self.probability is None:
            return "no probability stated"
        lo, hi = self.interval()
        allowed = 1.0 - self.probability
        return "demonstrated" if hi <= allowed else "exceeded" if lo > allowed else "not demonstrated"

    @property
    def passed(self) -> bool:
        """The CLI's exit 0: the stated probability demonstrated; without one, no window exceeded."""
        return self.verdict == "demonstrated" or (self.probability is None and self.exceeded == 0)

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
                "within_probability": self.within_probability, "verdict": self.verdict,
                "confidence": CONFIDENCE, "records": int(np.unique(self.seeds).size),
                "binding": self.binding(), "exceeded_windows": failed,
                "peak_utilisation": {name: {"quantiles": {f"{q:g}": float(np.quantile(v, q)) for q in QUANTILES},
                                            "values": v.tolist()} for name, v in self.cylinder_peaks.items()},
                **({"residual_swing_rad": {"quantiles": {f"{q:g}": float(np.quantile(self.residual_swing, q))
                                                         for q in SWING_QUANTILES},
                                           "values": self.residual_swing.tolist()}}
                   if self.residual_swing is not None else {})}

    def demonstration_text(self) -> str:
        """One sentence for a report: the verdict, the windows, how many exceeded and the interval's bound."""
        lo, hi = self.interval()
        if self.probability is None:
            return (f"replayed in {self.windows} windows of independently seeded records: {self.exceeded} exceeded "
                    f"(95 % interval {100 * lo:.2f} .. {100 * hi:.2f} %); the plan states no probability")
        return (f"{self.verdict} by {self.windows} windows of independently seeded records of the sea: "
                f"{self.exceeded} exceeded, the 95 % interval {100 * lo:.2f} .. {100 * hi:.2f} % against the stated "
                f"{100 * (1 - self.probability):.2f} %")

    def format_table(self) -> str:
        lo, hi = self.interval()
        p = self.probability
        lines = [f"Monte Carlo check of {self.source}: {self.windows} windows of {np.unique(self.seeds).size} "
                 f"independently seeded records of its sea, at random start times",
                 f"  any limit exceeded in {self.exceeded} ({100 * self.exceeded_fraction:.2f} %, 95 % interval "
                 f"{100 * lo:.2f} .. {100 * hi:.2f} %, {100 * CONFIDENCE:g} % confidence)"
                 + ("" if p is None else f"; the plan states non-exceedance {p:g} ({100 * (1 - p):.2f} % allowed)"),
                 "  most utilised limit (windows, of them exceeded):"]
        lines += [f"    {name}: {e['windows']}, {e['exceeded']}" for name, e in self.binding().items()]
        lines.append(f"  peak utilisation per cylinder  {'min':>7} {'5%':>7} {'50%':>7} {'95%':>7} {'99%':>7} {'max':>7}")
        for name, v in self.cylinder_peaks.items():
            lines.append(f"    {name:<26} " + " ".join(f"{100 * np.quantile(v, q):6.1f}%" for q in QUANTILES))
        if self.residual_swing is not None:
            lines.append("  (the hanging load's swing simulated in every window: the peaks carry its loads)")
            lines.append(f"  residual swing after set-down (deg) {'50%':>7} {'90%':>7} {'99%':>7} {'max':>7}")
            lines.append(f"    {'angle from plumb':<31} " + " ".join(
                f"{math.degrees(np.quantile(self.residual_swing, q)):7.2f}" for q in SWING_QUANTILES))
        for i in np.flatnonzero(~self.ok)[:10]:
            lines.append(f"  exceeded: {self.worst_name[i]} at {100 * self.worst_utilisation[i]:.1f} % at t = "
                         f"{self.worst_t[i]:.2f} s ({100 * self.worst_s[i]:.0f} % into the lift), seed "
                         f"{self.seeds[i]}, start {self.start_times[i]:.1f} s")
        if p is None:
            lines.append(("PASS" if self.passed else "FAIL") + ": the plan states no probability (planned against "
                         f"one known sea, or calm water); {self.exceeded} of {self.windows} windows exceeded a limit")
        elif self.verdict == "demonstrated":
            lines.append(f"PASS: non-exceedance {p:g} demonstrated (upper bound {100 * hi:.2f} % <= "
                         f"{100 * (1 - p):.2f} %)")
        elif self.verdict == "exceeded":
            lines.append(f"FAIL: the plan's stated probability {p:g} is exceeded (lower bound {100 * lo:.2f} % > "
                         f"{100 * (1 - p):.2f} %)")
        else:
            lines.append(f"NOT DEMONSTRATED: the interval {100 * lo:.2f} .. {100 * hi:.2f} % still holds the "
                         f"{100 * (1 - p):.2f} % the plan allows; more windows (--monte-carlo auto) decide")
        return "\n".join(lines)


def residual_swing(check) -> float | None:
    """The residual swing (rad) of a checked plan (`planner.check.CheckReport`): the largest angle from plumb
    after set-down (its `swing` block's residual, `planner.swing`); None for a rigid load or no check."""
    return None if check is None or check.swing is None else check.swing.summary()["residual"]["angle_max_rad"]


def _check_count(windows, seed) -> tuple[int, int]:
    if isinstance(windows, bool) or not isinstance(windows, (int, np.integer)) or not 1 <= windows <= MAX_WINDOWS:
        raise LiftplanError(f"--monte-carlo {windows!r}", key="--monte-carlo", valid=f"1 .. {MAX_WINDOWS} windows")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2 ** 63:
        raise LiftplanError(f"--seed {seed!r}", key="--seed", valid="0 .. 2^63 - 1")
    return int(windows), int(seed)


class _Replay:
    """A plan's replay in its sea: the sea read from plan.json, the windows' record seeds and start times
    drawn once for `MAX_WINDOWS` (so the first windows of a larger run are those of a smaller one), and the
    windows checked in order, any number at a time."""

    def __init__(self, plan, seed: int, options: dict):
        self.plan = plan if hasattr(plan, "raw") else read_plan(plan)
        plan = self.plan
        sea = plan.raw.get("sea_state")
        if not isinstance(sea, dict):
            raise LiftplanError("a Monte Carlo check needs the plan's sea state; this plan is for calm water",
                                file=plan.path, key="sea_state")
        try:
            self.sea = (float(sea["hs_m"]), float(sea["tp_s"]), float(sea.get("gamma", 3.3)),
                        float(sea.get("heading_deg", 180.0)), float(sea.get("speed_m_s", 0.0)),
                        tuple(float(x) for x in sea.get("pedestal_m", (0.0, 0.0, 0.0))))
            self.vessel = sea.get("vessel")
            self.period = record_period(float(sea["record_period_s"]) if sea.get("record_period_s") is not None
                                        else None)
            probability = sea.get("probability")
            self.probability = None if probability is None or sea.get("envelope") is None else float(probability)
        except (KeyError, TypeError, ValueError) as err:
            raise LiftplanError(f"cannot read the sea state ({err})", file=plan.path, key="sea_state",
                                valid="hs_m, tp_s, gamma, heading_deg, speed_m_s, pedestal_m, record_period_s") from None
        if self.vessel is not None and not isinstance(self.vessel, str):
            raise LiftplanError(f"vessel {self.vessel!r}", file=plan.path, key="sea_state.vessel",
                                valid="null or a path")
        self.duration = float(plan.t[-1] - plan.t[0])
        if self.duration > self.period:
            raise LiftplanError(f"the plan lasts {self.duration:.0f} s, longer than its sea's record", file=plan.path,
                                key="sea_state.record_period_s")
        # two streams: the record seeds, and the start times
        n_records = math.ceil(MAX_WINDOWS / WINDOWS_PER_RECORD)
        record_seeds = np.random.default_rng([seed, 0]).integers(0, 2 ** 63 - 1, size=n_records, dtype=np.int64)
        self.seeds = np.repeat(record_seeds, WINDOWS_PER_RECORD)[:MAX_WINDOWS]
        self.starts = np.random.default_rng([seed, 1]).uniform(0.0, self.period, size=MAX_WINDOWS)
        # the factors the plan was designed with (plan.json `dynamic_factors`), unless the caller gives others
        self.options = {"load_kg": plan.load_kg, **plan.design_factors,
                        **{k: x for k, x in options.items() if x is not None}}
        self.ok, self.names, self.util, self.wt, self.ws, self.peaks = [], [], [], [], [], {}
        self.swing = [] if plan.crane.hanging is not None else None

    def run(self, windows: int) -> None:
        """Check the windows up to `windows` (those not checked yet)."""
        plan, t = self.plan, self.plan.t - self.plan.t[0]
        for i in progress(range(len(self.ok), windows), "Monte Carlo windows"):
            base = sea_record(*self.sea, seed=int(self.seeds[i]), vessel=self.vessel,
                              period=self.period).window(float(self.starts[i]), t)
            report = check_trajectory(plan.crane, plan.t, plan.q, plan.v, plan.a, base, source=plan.path,
                                      **self.options)
            worst = report.worst if report.ok else max(report.failed, key=lambda r: r.utilisation_max)
            self.ok.append(report.ok)
            self.names.append(worst.name)
            self.util.append(worst.utilisation_max)
            self.wt.append(worst.t)
            self.ws.append((worst.t - plan.t[0]) / self.duration if self.duration > 0 else 0.0)
            for k, name in enumerate(report.loads.names):
                self.peaks.setdefault(name, []).append(float(report.loads.utilisation[:, k].max()))
            if self.swing is not None:
                self.swing.append(residual_swing(report))

    def report(self) -> MonteCarloReport:
        n = len(self.ok)
        return MonteCarloReport(self.plan.path, self.probability, self.seeds[:n].copy(), self.starts[:n].copy(),
                                np.array(self.ok, dtype=bool), list(self.names), np.array(self.util), np.array(self.wt),
                                np.array(self.ws), {k: np.array(v) for k, v in self.peaks.items()},
                                None if self.swing is None else np.array(self.swing))


def monte_carlo(plan, windows: int, seed: int = 0, **options) -> MonteCarloReport:
    """Replay a plan (`planner.planfile.Plan` or the path of a plan.json) in ``windows`` other seas; options
    as `planner.check.check_trajectory` (daf, load_factor, buckling). The same (plan, windows, seed) gives
    the same report bit for bit."""
    windows, seed = _check_count(windows, seed)
    replay = _Replay(plan, seed, options)
    replay.run(windows)
    return replay.report()


def monte_carlo_auto(plan, seed: int = 0, cap: int = AUTO_CAP, **options) -> MonteCarloReport:
    """Replay a plan in batches of windows (`AUTO_FIRST`, then doubling) until its `verdict` is decided
    ("demonstrated" or "exceeded") or `cap` windows are checked ("not demonstrated" then); a plan stating no
    probability is replayed in `cap` windows. The windows are those of `monte_carlo` with the same seed."""
    cap, seed = _check_count(cap, seed)
    replay = _Replay(plan, seed, options)
    windows = min(AUTO_FIRST, cap)
    while True:
        replay.run(windows)
        report = replay.report()
        if report.verdict in ("demonstrated", "exceeded") or windows >= cap:
            return report
        windows = min(2 * windows, cap)


def window_count(text: str):
    """`--monte-carlo N` or `--monte-carlo auto` (argparse's type): an int of 1 .. MAX_WINDOWS, or "auto"."""
    if text == "auto":
        return text
    try:
        return int(text)
    except ValueError:
        raise LiftplanError(f"--monte-carlo {text!r}", key="--monte-carlo",
                            valid=f"a number of windows 1 .. {MAX_WINDOWS}, or auto") from None


def run_monte_carlo(args, plan=None, **options) -> int:
    """The CLI: 0 when the plan's stated probability is demonstrated (`MonteCarloReport.passed`), else 1."""
    plan = plan if plan is not None else args.plan
    if args.monte_carlo == "auto":
        report = monte_carlo_auto(plan, args.seed, **options)
    else:
        report = monte_carlo(plan, args.monte_carlo, args.seed, **options)
    if args.json:
        print(json_text(report.to_dict()))
    else:
        print(report.format_table())
    return 0 if report.passed else 1
