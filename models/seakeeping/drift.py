"""Mean second-order wave drift forces (Journee & Massie section 6.4.1-6.4.2, eqs. 6.106-6.115)."""
from __future__ import annotations

import numpy as np

from ..constants import SEA_WATER_DENSITY, STANDARD_GRAVITY
from ..errors import LiftplanError
from .spectra import WaveSpectrum, _trapezoid


def _positive(value, key):
    if not np.isfinite(value) or value < 0:
        raise LiftplanError(f"{key} = {value} must be finite and not negative", file="drift", key=key)


def wall_drift_force_regular(zeta_a: float, rho: float = SEA_WATER_DENSITY, g: float = STANDARD_GRAVITY) -> float:
    """Mean force per metre of a fully reflecting wall in regular waves of amplitude zeta_a:
    F = -1/2 rho g zeta_a^2, directed towards the wall (Journee & Massie eq. 6.106), N/m."""
    _positive(zeta_a, "zeta_a")
    return -0.5 * rho * g * zeta_a ** 2


def wall_drift_force_irregular(hs: float, rho: float = SEA_WATER_DENSITY, g: float = STANDARD_GRAVITY) -> float:
    """Mean force per metre of a fully reflecting wall in irregular waves: F = -rho g m0 = -1/16 rho g Hs^2
    (Journee & Massie eqs. 6.109-6.111), N/m."""
    _positive(hs, "hs")
    return -rho * g * hs ** 2 / 16.0


def beam_sea_drift_force(hs: float, length: float, rho: float = SEA_WATER_DENSITY, g: float = STANDARD_GRAVITY) -> float:
    """First estimate of the mean drift force on a ship of length L in beam waves, all waves reflected:
    F = 1/16 rho g Hs^2 L (Journee & Massie eq. 6.112), N (magnitude, pushing the ship down-wave)."""
    _positive(length, "length")
    return -wall_drift_force_irregular(hs, rho, g) * length


def drift_force_spectrum(spectrum: WaveSpectrum, reflection=None, length: float = 1.0, rho: float = SEA_WATER_DENSITY,
                         g: float = STANDARD_GRAVITY) -> float:
    """Mean drift force in irregular waves by superposition of eq. 6.115 over the components
    (zeta_a^2/2 = S d omega, eq. 6.108): F = rho g L int R(omega)^2 S(omega) d omega, N.
    ``reflection`` a callable R(omega) or None for full reflection (then F = rho g m0 L, eq. 6.109)."""
    if reflection is None:     # the whole spectrum, its tail included (WaveSpectrum.m0)
        return float(rho * g * length * spectrum.m0)
    r = np.asarray(reflection(spectrum.omega), dtype=float)
    return float(rho * g * length * _trapezoid(r ** 2 * spectrum.density, spectrum.omega))
