"""Speed figures of the seakeeping package for ``liftplan bench`` (flat keys, seconds, medians).

* ``sea.realisation_3h_s``: a 3-hour, 10 Hz, 6-DOF base-motion record at the pedestal (`BaseMotion`)
  from 300 wave components: FFT synthesis of the motions and their derivatives, exact rotations;
* ``sea.naive_3h_s``: the same record from the same components, the sum of cosines taken in a plain
  Python loop over components and channels (the baseline);
* ``sea.realisation_speedup``: their ratio;
* ``sea.stats_1000_s``: significant pedestal and vessel responses for 1000 JONSWAP sea states;
* ``sea.window_ms``: one 60 s window at 20 Hz of a cached record (`record.SeaRecord.window`, what every
  consumer asks for), beside ``sea.window_synthesis_ms``: the same 60 s synthesised on its own as a
  300-component realisation (what each consumer did before one record per sea), and
  ``sea.record_build_s``: building the 30-minute record once (the cache's first call).
"""
from __future__ import annotations

import time

import numpy as np

from .record import record_period, sea_record
from .report import base_motion_for_sea_state, resolve_vessel
from .response import base_motion, realise, response_statistics_batch
from .spectra import jonswap, jonswap_batch

PEDESTAL = (20.0, 5.0, 8.0)


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(max(1, int(repeats))):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def run(repeats: int = 5) -> dict:
    """Run the seakeeping benchmarks; returns flat keys (medians over ``repeats``)."""
    spectrum = jonswap(3.0, 10.0, 3.3)
    vessel = resolve_vessel(None, 0.0, 150.0, spectrum.omega[-1])
    duration, dt, n = 3 * 3600.0, 0.1, 300

    def record(naive):
        r = realise(spectrum, vessel.rao, 150.0, duration, dt, seed=1, n_components=n, naive=naive,
                    coverage_warning=False)
        return base_motion(r, PEDESTAL, zg=vessel.zg)

    fast = _median_time(lambda: record(False), repeats)
    naive = _median_time(lambda: record(True), repeats)

    rng = np.random.default_rng(0)
    hs = rng.uniform(0.5, 5.0, 1000)
    tp = rng.uniform(5.0, 15.0, 1000)
    gamma = rng.uniform(1.0, 5.0, 1000)
    omega = np.linspace(0.1, 3.0, 400)

    def stats():
        dens = jonswap_batch(hs, tp, gamma, omega)
        return response_statistics_batch(dens, omega, vessel.rao, 150.0, PEDESTAL)

    stats_t = _median_time(stats, repeats)

    times = np.arange(0.0, 60.0 + 1e-9, 0.05)
    seeds = iter(range(1000, 10 ** 6))
    build = _median_time(lambda: sea_record(3.0, 10.0, 3.3, 150.0, 0.0, PEDESTAL, next(seeds),
                                            period=record_period()), repeats)
    rec = sea_record(3.0, 10.0, 3.3, 150.0, 0.0, PEDESTAL, 1)
    starts = iter(np.linspace(0.0, rec.period, 101))
    window = _median_time(lambda: rec.window(float(next(starts)), times), max(repeats, 20))
    synthesis = _median_time(lambda: base_motion_for_sea_state(3.0, 10.0, 3.3, 150.0, 0.0, PEDESTAL, 60.0, 0.05, 1),
                             max(repeats, 5))
    return {"sea.window_ms": 1e3 * window, "sea.window_synthesis_ms": 1e3 * synthesis,
            "sea.record_build_s": build, "sea.realisation_3h_s": fast, "sea.naive_3h_s": naive, "sea.realisation_speedup": naive / fast,
            "sea.stats_1000_s": stats_t, "sea.components": n, "sea.samples_3h": int(round(duration / dt)) + 1}


if __name__ == "__main__":
    import json
    print(json.dumps(run(), indent=1))
