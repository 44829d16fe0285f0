"""One realisation per sea: a seeded record of the vessel's motion, and the windows every consumer takes
from it.

A record is defined by the sea state (JONSWAP Hs, Tp, gamma, wave direction mu, speed), the vessel,
the pedestal and the seed alone; never by the lift that uses it. Its wave components (Journee & Massie
6.3.6, eq. 6.78: random phases, amplitudes sqrt(2 S d omega)) lie on the frequency bins 2 pi / P of a
record period P of at least `MIN_RECORD_PERIOD` (30 min, or the exposure when that is longer), one
per bin: at zero speed no component is moved at all (with speed, by at most half a bin, 1.7e-3 rad/s
at 30 min, a few per cent of the spectral peak's width), and the record repeats exactly after P. It is synthesised once by FFT (`response.synthesise`) at
`RECORD_DT` and cached; `SeaRecord.window(t0, times)` is the base motion at t0 + times, by linear
interpolation of the cached samples (periodic in P): every consumer (toppra's check, the OCP, `check`,
`compare`, sizing, online motion, plan.html) calls it, so the same (sea, seed, start time) gives the
same motion bit for bit whatever the times asked for.

`WaveField`: the components alone; every vessel in it (`SeaRecord` at a horizontal position X, Y of the
translating frame O and a yaw relative to it) sees them with the phase shifted by k (X cos mu + Y sin mu)
(eq. 6.8), through its own RAOs.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.fft

from ..basemotion import BaseMotion
from ..errors import LiftplanError
from .rao import wave_number
from .report import resolve_vessel
from .response import (SeaRealisation, WaveComponents, _check_point, _component_coefficients, _energy_band,
                       base_motion, snap_to_bins, synthesise)
from .spectra import jonswap

RECORD_DT = 0.05              # s: 20 Hz, every consumer's sample rate
MIN_RECORD_PERIOD = 1800.0    # s
MAX_RECORD_PERIOD = 6 * 3600.0


def record_period(exposure: float | None = None, dt: float = RECORD_DT) -> float:
    """The record period P >= max(exposure, 30 min), a fast FFT length times dt (s)."""
    need = MIN_RECORD_PERIOD if exposure is None else max(MIN_RECORD_PERIOD, float(exposure))
    if not math.isfinite(need) or need > MAX_RECORD_PERIOD:
        raise LiftplanError(f"exposure {exposure} s", key="exposure_s", valid=f"<= {MAX_RECORD_PERIOD:g} s")
    return scipy.fft.next_fast_len(int(math.ceil(need / dt - 1e-9)), real=True) * dt


@dataclass(frozen=True)
class WaveField:
    """The wave components of one sea (at the origin of O) over a record period: `components`, the
    JONSWAP parameters and the seed they came from."""

    components: WaveComponents
    hs: float
    tp: float
    gamma: float
    heading_deg: float
    speed: float
    seed: int
    period: float

    def elevation(self, times, x: float = 0.0, y: float = 0.0) -> np.ndarray:
        """zeta(x, y, t) = sum a cos(omega_e t - k (x cos mu + y sin mu) + eps) in O (eq. 6.8), by direct sum."""
        c = self.components
        mu = math.radians(c.heading_deg)
        k = wave_number(c.omega)
        phase = c.phase - k * (x * math.cos(mu) + y * math.sin(mu))
        t = np.atleast_1d(np.asarray(times, dtype=float))
        return np.cos(np.outer(t, c.omega_e) + phase) @ c.amplitude


def _read_only(*arrays: np.ndarray) -> None:
    """Mark arrays that a cache shares between callers read-only: a caller writing into one raises instead of
    changing every later caller's sea."""
    for a in arrays:
        a.setflags(write=False)


@functools.lru_cache(maxsize=8)
def wave_field(hs: float, tp: float, gamma: float = 3.3, heading_deg: float = 180.0, speed: float = 0.0,
               seed: int = 0, period: float | None = None) -> WaveField:
    """The seeded components of a JONSWAP sea over a record period P (default `record_period()`): one
    component on every frequency bin k 2 pi / P of the band holding all but 1e-4 of m0, amplitude
    sqrt(2 S(omega_k) d omega) and a phase uniform in [0, 2 pi) (eq. 6.78; numpy's PCG64, so the same seed
    gives the same record bit for bit); with forward speed its encounter frequency (eq. 6.7) moved to the
    nearest bin (`response.snap_to_bins`, by at most half a bin)."""
    period = record_period() if period is None else float(period)
    n_fft = int(round(period / RECORD_DT))
    delta = 2.0 * np.pi / (n_fft * RECORD_DT)
    lo, hi = _energy_band(jonswap(hs, tp, gamma))
    k = np.arange(max(1, int(math.floor(lo / delta))), int(math.ceil(hi / delta)) + 1)
    omega = k * delta
    density = jonswap(hs, tp, gamma, omega=omega).density
    rng = np.random.default_rng(seed)
    phase = rng.random(omega.size) * 2.0 * np.pi
    comps = snap_to_bins(omega, np.sqrt(2.0 * density * delta), phase, heading_deg, speed, n_fft, RECORD_DT, seed)
    _read_only(comps.omega, comps.omega_e, comps.amplitude, comps.phase, comps.bins)   # cached: shared by every caller
    return WaveField(comps, float(hs), float(tp), float(gamma), float(heading_deg), float(speed), int(seed),
                     float(period))


class SeaRecord:
    """A vessel's motion in a `WaveField`: the six motions of G, their first and second derivatives and the
    wave elevation at G, sampled every `RECORD_DT` over one record period, and the crane base frame at
    `pedestal` (relative to G, body axes) derived from them window by window.

    ``position`` (X, Y) m of the vessel's G in O and ``yaw_deg`` its heading relative to O's x axis: the
    vessel meets the waves at mu - yaw through its own RAOs, with the phase of eq. 6.8 at (X, Y)."""

    def __init__(self, field: WaveField, rao, zg: float, pedestal, *, position=(0.0, 0.0), yaw_deg: float = 0.0,
                 name: str = "vessel"):
        self.field, self.rao, self.zg, self.name = field, rao, float(zg), name
        self.pedestal = np.array(_check_point(pedestal))
        self.position = tuple(float(x) for x in position)
        self.yaw_deg = float(yaw_deg)
        c = field.components
        mu = math.radians(c.heading_deg)
        shift = wave_number(c.omega) * (self.position[0] * math.cos(mu) + self.position[1] * math.sin(mu))
        local = WaveComponents(c.omega, c.omega_e, c.amplitude, c.phase - shift, c.bins,
                               c.heading_deg - self.yaw_deg, c.speed, c.record_period, c.n_fft, c.dt, c.seed)
        coef = _component_coefficients(local, rao)
        y = synthesise(local, coef, c.n_fft)
        # one sample past the period (= the first) so interpolation wraps without a branch
        self.samples = np.vstack([y, y[:1]])
        self.period = c.n_fft * c.dt
        self.grid = np.arange(c.n_fft + 1) * c.dt
        self.source = (f"sea Hs {field.hs:g} m Tp {field.tp:g} s gamma {field.gamma:g} mu {field.heading_deg:g} deg "
                       f"seed {field.seed}, record {self.period:g} s, {name}")
        cy, sy = math.cos(math.radians(self.yaw_deg)), math.sin(math.radians(self.yaw_deg))
        self._yaw = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        _read_only(self.samples, self.grid, self._yaw, self.pedestal)   # a record is cached (`sea_record`)

    def channels(self, t0: float, times) -> np.ndarray:
        """(M, 19) elevation at G, motions, velocities, accelerations at t0 + times (periodic in the record)."""
        t = np.mod(float(t0) + np.asarray(times, dtype=float), self.period)
        dt = self.grid[1]
        # linear interpolation on the uniform grid, element by element (the same value for a time
        # whatever else is asked with it)
        i = np.clip(np.floor(t / dt).astype(np.int64), 0, self.grid.size - 2)
        w = ((t - self.grid[i]) / dt)[:, None]
        lo, hi = self.samples[i], self.samples[i + 1]
        return lo + w * (hi - lo)

    def window(self, t0: float, times) -> BaseMotion:
        """The crane base frame at t0 + times (`response.base_motion` of the interpolated motions), its time
        axis ``times``; in O, shifted to the vessel's (X, Y) and turned by its yaw. Its arrays are new, the
        caller's own: writing into them leaves the record unchanged."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        if not (math.isfinite(float(t0)) and np.all(np.isfinite(times))):
            raise LiftplanError("window times must be finite", file=self.source, key="start_time_s")
        if times.size > 1 and times[-1] - times[0] > self.period:
            raise LiftplanError(f"a window of {times[-1] - times[0]:.0f} s exceeds the record period "
                                f"{self.period:.0f} s", file=self.source, key="exposure_s",
                                valid="exposure_s at least the lift's duration")
        y = self.channels(t0, times)
        r = SeaRealisation(times, y[:, 0], y[:, 1:7], y[:, 7:13], y[:, 13:19], self.field.components)
        bm = base_motion(r, self.pedestal, zg=self.zg, source=self.source)
        if self.position == (0.0, 0.0) and self.yaw_deg == 0.0:
            return bm
        p = bm.position @ self._yaw.T + np.array([*self.position, 0.0])
        R = np.einsum("ij,mjk->mik", self._yaw, bm.rotation)
        return BaseMotion(times, p, R, bm.velocity, bm.acceleration, source=self.source)

    def realisation(self) -> SeaRealisation:
        """The whole record (one period) as a `SeaRealisation` on its own grid: read-only views of the cached
        samples (copy them to change them)."""
        y = self.samples[:-1]
        return SeaRealisation(self.grid[:-1], y[:, 0], y[:, 1:7], y[:, 7:13], y[:, 13:19], self.field.components)


@functools.lru_cache(maxsize=6)
def _cached_record(hs, tp, gamma, heading_deg, speed, pedestal, seed, vessel, period, position, yaw_deg):
    field = wave_field(hs, tp, gamma, heading_deg, speed, seed, period)
    v = resolve_vessel(vessel, speed, heading_deg - yaw_deg)
    spectrum = jonswap(hs, tp, gamma)
    v.rao.frequency_coverage(spectrum)
    return SeaRecord(field, v.rao.at_heading(heading_deg - yaw_deg) if v.rao.heading_deg.size > 1 else v.rao,
                     v.zg, pedestal, position=position, yaw_deg=yaw_deg, name=v.name)


def sea_record(hs: float, tp: float, gamma: float = 3.3, heading_deg: float = 180.0, speed: float = 0.0,
               pedestal=(0.0, 0.0, 0.0), seed: int = 0, vessel=None, period: float | None = None,
               position=(0.0, 0.0), yaw_deg: float = 0.0) -> SeaRecord:
    """The cached record of a sea (the one function every consumer calls). ``vessel`` as
    `report.resolve_vessel` (None, "default", "default-bem", a path; a `BoxBarge` or `RAOTable` is used
    uncached); ``period`` default `record_period()`."""
    period = record_period() if period is None else float(period)
    pedestal = tuple(float(x) for x in _check_point(pedestal))
    position = tuple(float(x) for x in position)
    if len(position) != 2 or not all(math.isfinite(x) for x in position):
        raise LiftplanError(f"position {position}", key="position", valid="(X, Y) finite, m")
    key = (float(hs), float(tp), float(gamma), float(heading_deg), float(speed), pedestal, int(seed))
    if vessel is None or isinstance(vessel, str):
        return _cached_record(*key, vessel, period, position, float(yaw_deg))
    return _cached_record.__wrapped__(*key, vessel, period, position, float(yaw_deg))
