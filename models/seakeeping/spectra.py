"""Wave energy spectra and their moments (Journee & Massie, "Offshore Hydromechanics", ch. 5 and 6.3.6-6.3.7).

A spectrum is a `WaveSpectrum`: the circular frequency axis ``omega`` (rad/s) beside the
one-sided energy density ``density`` S_zeta(omega) (m^2 s/rad), so that
S(omega) d omega = zeta_a^2 / 2 (Journee & Massie eq. 6.78). Spectra are long-crested;
the wave direction is carried by the response calculation, not by the spectrum.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..errors import LiftplanError


def _trapezoid(y, x, axis=-1):
    return np.trapezoid(y, x, axis=axis) if hasattr(np, "trapezoid") else np.trapz(y, x, axis=axis)


@dataclass(frozen=True)
class WaveSpectrum:
    """A one-sided wave spectrum on a circular-frequency axis.

    ``omega`` (N,) rad/s, strictly increasing; ``density`` (N,) m^2 s/rad.
    ``name`` says where it came from ("JONSWAP Hs=3 Tp=10 gamma=3.3", a file name).
    ``tail``: the exponent p of a high-frequency tail S ~ omega^-p beyond the last sample (5 for
    Pierson-Moskowitz and JONSWAP), which the moments add in closed form; None for a spectrum known
    only where it is sampled (a measured one).
    """

    omega: np.ndarray
    density: np.ndarray
    name: str = "spectrum"
    tail: float | None = None

    def __post_init__(self):
        omega = np.asarray(self.omega, dtype=float)
        density = np.asarray(self.density, dtype=float)
        if omega.ndim != 1 or omega.shape != density.shape or omega.size < 2:
            raise LiftplanError(f"omega {omega.shape} and density {density.shape} must be equal 1-D arrays of "
                                "at least 2 values", file=self.name)
        if not (np.all(np.isfinite(omega)) and np.all(np.isfinite(density))):
            raise LiftplanError("spectrum contains NaN or infinite values", file=self.name)
        if np.any(np.diff(omega) <= 0):
            raise LiftplanError("frequencies must increase strictly", file=self.name, key="omega")
        if np.any(density < 0):
            raise LiftplanError("spectral density must not be negative", file=self.name, key="density")
        object.__setattr__(self, "omega", omega)
        object.__setattr__(self, "density", density)

    def moment(self, n: int) -> float:
        """Spectral moment m_n = int_0^inf S(omega) omega^n d omega (Journee & Massie eq. 6.81): the sampled
        axis by the trapezoid rule plus, with a ``tail`` S(w_N) (w / w_N)^-p beyond the last sample w_N,
        its closed form S(w_N) w_N^(n+1) / (p - n - 1); infinite when n >= p - 1 (m4 of an omega^-5 sea)."""
        sampled = float(_trapezoid(self.density * self.omega ** n, self.omega))
        if self.tail is None:
            return sampled
        if n >= self.tail - 1:
            return float("inf")
        w, s = float(self.omega[-1]), float(self.density[-1])
        return sampled + s * w ** (n + 1) / (self.tail - n - 1)

    @property
    def m0(self) -> float:
        return self.moment(0)

    @property
    def hs(self) -> float:
        """Significant wave height from the area: H_1/3 = 4 sqrt(m0) (eq. 6.110)."""
        return 4.0 * np.sqrt(self.m0)

    @property
    def significant_amplitude(self) -> float:
        """Significant amplitude 2 sqrt(m0) (Journee & Massie eq. 6.82)."""
        return 2.0 * np.sqrt(self.m0)

    @property
    def t1(self) -> float:
        """Mean (centroid) period T1 = 2 pi m0 / m1 (Journee & Massie eq. 6.83)."""
        return 2.0 * np.pi * self.m0 / self.moment(1)

    @property
    def t2(self) -> float:
        """Mean zero-crossing period T2 = 2 pi sqrt(m0 / m2) (Journee & Massie eq. 6.84)."""
        return 2.0 * np.pi * np.sqrt(self.m0 / self.moment(2))

    def resampled(self, omega) -> "WaveSpectrum":
        """The density interpolated linearly onto another axis (zero outside this one)."""
        omega = np.asarray(omega, dtype=float)
        return WaveSpectrum(omega, np.interp(omega, self.omega, self.density, left=0.0, right=0.0), name=self.name,
                            tail=self.tail if omega[-1] <= self.omega[-1] else None)

    def __call__(self, omega) -> np.ndarray:
        return np.interp(np.asarray(omega, dtype=float), self.omega, self.density, left=0.0, right=0.0)


def _check_sea_state(hs: float, tp: float, source: str) -> None:
    for key, value in (("hs", hs), ("tp", tp)):
        if not np.isfinite(value) or value <= 0:
            raise LiftplanError(f"{key} = {value} must be a positive finite number", file=source, key=key,
                                valid=f"{key} > 0" + (" m" if key == "hs" else " s"))


# PM and JONSWAP fall off as omega^-5 (exp(-5/4 (wp/w)^4) -> 1, gamma^r -> 1): beyond 8 wp the remaining
# factor differs from 1 by < 3e-4, so the closed-form tail carries m0..m2 to well within 1e-4
_TAIL = 5.0


def _tail(omega, tp: float):
    """The omega^-5 tail when the axis reaches 4 wp (there the shape is within 0.5 % of it), else None."""
    return _TAIL if float(np.asarray(omega)[-1]) >= 4.0 * 2.0 * np.pi / tp else None


def default_omega(tp: float, n: int = 400) -> np.ndarray:
    """A frequency axis covering a spectrum of peak period tp: 0.2 to 8 times the peak frequency."""
    wp = 2.0 * np.pi / tp
    return np.linspace(0.2 * wp, 8.0 * wp, n)


def pierson_moskowitz_shape(omega, tp: float) -> np.ndarray:
    """Unit-Hs Bretschneider (two-parameter Pierson-Moskowitz) density: 5/16 wp^4 w^-5 exp(-5/4 (wp/w)^4).

    Its area from 0 to infinity is exactly 1/16, so Hs^2 times this has m0 = Hs^2/16."""
    omega = np.asarray(omega, dtype=float)
    wp = 2.0 * np.pi / tp
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s = 5.0 / 16.0 * wp ** 4 * omega ** -5.0 * np.exp(-1.25 * (wp / omega) ** 4)
    return np.where(omega > 0, s, 0.0)


def pierson_moskowitz(hs: float, tp: float, omega=None) -> WaveSpectrum:
    """Bretschneider / Pierson-Moskowitz spectrum of significant height hs (m) and peak period tp (s)."""
    _check_sea_state(hs, tp, "pierson_moskowitz")
    omega = default_omega(tp) if omega is None else np.asarray(omega, dtype=float)
    return WaveSpectrum(omega, hs ** 2 * pierson_moskowitz_shape(omega, tp),
                        name=f"Pierson-Moskowitz Hs={hs:g} m Tp={tp:g} s", tail=_tail(omega, tp))


def _jonswap_shape(omega, tp: float, gamma: float) -> np.ndarray:
    omega = np.asarray(omega, dtype=float)
    wp = 2.0 * np.pi / tp
    sigma = np.where(omega <= wp, 0.07, 0.09)
    r = np.exp(-((omega - wp) ** 2) / (2.0 * sigma ** 2 * wp ** 2))
    return pierson_moskowitz_shape(omega, tp) * gamma ** r


@functools.lru_cache(maxsize=256)
def _jonswap_normalisation(gamma: float) -> float:
    """Area over (0, infinity) of the unnormalised unit-Hs shape. In u = omega/wp the shape times
    d omega does not depend on tp, so the area is a function of gamma alone. Quadrature on u in
    [0.3, 30] (below 0.3 the exponential makes the shape < 1e-30 of its peak); above 30 the
    u^-5 tail (gamma^r = 1 there) is added in closed form."""
    return float(_jonswap_normalisations(np.array([gamma]))[0])


def _jonswap_normalisations(gammas: np.ndarray) -> np.ndarray:
    u = np.concatenate([np.linspace(0.3, 0.7, 200, endpoint=False), np.linspace(0.7, 1.6, 3000, endpoint=False),
                        np.geomspace(1.6, 30.0, 1500)])
    pm = pierson_moskowitz_shape(u, 2.0 * np.pi)
    sigma = np.where(u <= 1.0, 0.07, 0.09)
    r = np.exp(-((u - 1.0) ** 2) / (2.0 * sigma ** 2))
    area = _trapezoid(pm[None, :] * np.asarray(gammas, dtype=float)[:, None] ** r[None, :], u, axis=-1)
    tail = 5.0 / 16.0 * 30.0 ** -4 / 4.0
    return area + tail


def jonswap(hs: float, tp: float, gamma: float = 3.3, omega=None) -> WaveSpectrum:
    """JONSWAP spectrum: Pierson-Moskowitz shape times gamma^exp(-(w - wp)^2 / (2 sigma^2 wp^2)),
    sigma = 0.07 below and 0.09 above the peak, scaled so that 4 sqrt(m0) = hs exactly over (0, infinity).

    hs in m, tp in s, gamma >= 1; ``omega`` the axis to sample it on (rad/s), default `default_omega(tp)`.
    """
    _check_sea_state(hs, tp, "jonswap")
    if not np.isfinite(gamma) or gamma < 1.0 or gamma > 20.0:
        raise LiftplanError(f"gamma = {gamma} outside 1..20", file="jonswap", key="gamma", valid="1 <= gamma <= 20")
    omega = default_omega(tp) if omega is None else np.asarray(omega, dtype=float)
    scale = (hs ** 2 / 16.0) / _jonswap_normalisation(float(gamma))
    return WaveSpectrum(omega, scale * _jonswap_shape(omega, tp, gamma),
                        name=f"JONSWAP Hs={hs:g} m Tp={tp:g} s gamma={gamma:g}", tail=_tail(omega, tp))


@functools.lru_cache(maxsize=1)
def _normalisation_spline():
    """The normalisation area as a cubic spline of gamma over 1..20 (relative error below 1e-7),
    for many sea states at once."""
    from scipy.interpolate import CubicSpline
    g = np.linspace(1.0, 20.0, 400)
    return CubicSpline(g, _jonswap_normalisations(g))


def jonswap_batch(hs, tp, gamma, omega) -> np.ndarray:
    """JONSWAP densities (K, N) for K sea states (arrays hs, tp, gamma of shape (K,)) on one axis omega (N,)."""
    hs, tp, gamma = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (hs, tp, gamma))
    hs, tp, gamma = np.broadcast_arrays(hs, tp, gamma)
    if np.any(~np.isfinite(hs) | (hs <= 0)) or np.any(~np.isfinite(tp) | (tp <= 0)):
        raise LiftplanError("hs and tp must be positive finite numbers", file="jonswap_batch")
    omega = np.asarray(omega, dtype=float)
    if np.any(~np.isfinite(gamma) | (gamma < 1.0) | (gamma > 20.0)):
        raise LiftplanError("gamma must lie in 1..20", file="jonswap_batch", key="gamma")
    norm = _normalisation_spline()(gamma)
    wp = 2.0 * np.pi / tp[:, None]
    w = omega[None, :]
    sigma = np.where(w <= wp, 0.07, 0.09)
    r = np.exp(-((w - wp) ** 2) / (2.0 * sigma ** 2 * wp ** 2))
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        pm = np.where(w > 0, 5.0 / 16.0 * wp ** 4 * w ** -5.0 * np.exp(-1.25 * (wp / w) ** 4), 0.0)
    return (hs ** 2 / 16.0 / norm)[:, None] * pm * gamma[:, None] ** r
