"""Response amplitude operators over frequency and heading, and the frequency of encounter.

Convention (Journee & Massie eqs. 6.9-6.11): for a regular wave whose elevation at G is
zeta = zeta_a cos(omega_e t) (eq. 6.10), degree of freedom j moves as
x_j = |H_j| zeta_a cos(omega_e t + eps_j): the complex RAO H_j = |H_j| exp(i eps_j) holds the
amplitude per metre of wave amplitude (m/m for surge, sway, heave; rad/m for roll, pitch, yaw) and
the phase LEAD eps_j. Headings are mu in degrees, mu = 0 following waves, 90 waves travelling to
port (from starboard), 180 head waves (Fig. 6.1). The frequency axis is the wave frequency omega in
the earth-bound frame; the responses oscillate at the frequency of encounter omega_e (eq. 6.6).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from ..constants import STANDARD_GRAVITY
from ..errors import LiftplanError
from .spectra import WaveSpectrum, _trapezoid

DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
ROTATIONAL = (False, False, False, True, True, True)


def wave_number(omega, depth: float = np.inf, g: float = STANDARD_GRAVITY) -> np.ndarray:
    """Wave number k from the dispersion relation omega^2 = g k tanh(k h) (deep water: k = omega^2/g)."""
    omega = np.asarray(omega, dtype=float)
    k = omega ** 2 / g
    if np.isfinite(depth):
        for _ in range(50):  # Newton on f(k) = g k tanh(kh) - omega^2, started from the deep-water value
            th = np.tanh(k * depth)
            f = g * k * th - omega ** 2
            df = g * th + g * k * depth * (1.0 - th ** 2)
            k = np.where(df > 0, k - f / np.where(df > 0, df, 1.0), k)
    return k


def encounter_frequency(omega, heading_deg, speed: float = 0.0, depth: float = np.inf,
                        g: float = STANDARD_GRAVITY) -> np.ndarray:
    """Frequency of encounter omega_e = omega - k V cos(mu) (Journee & Massie eq. 6.6; deep water
    omega - omega^2 V cos(mu) / g, eq. 6.7). mu = 0 following waves. Signed: a negative value means
    the vessel overtakes the waves; the response then runs as cos(omega_e t + eps) all the same."""
    omega = np.asarray(omega, dtype=float)
    mu = np.deg2rad(np.asarray(heading_deg, dtype=float))
    return omega - wave_number(omega, depth, g) * speed * np.cos(mu)


@dataclass(frozen=True)
class RAOTable:
    """Complex RAOs ``values`` (n_omega, n_heading, 6) beside their axes.

    ``omega`` wave frequency (rad/s, strictly increasing), ``heading_deg`` mu (deg, strictly
    increasing, any range; interpolation is periodic over 360 deg), ``dofs`` the six DOF names;
    ``speed`` the forward speed (m/s) the RAOs hold for; ``source`` a file name or description;
    ``meta`` free text fields (natural periods, how it was computed) written into file headers.
    """

    omega: np.ndarray
    heading_deg: np.ndarray
    values: np.ndarray
    dofs: tuple = DOFS
    speed: float = 0.0
    source: str = "RAO table"
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        omega = np.asarray(self.omega, dtype=float)
        heading = np.atleast_1d(np.asarray(self.heading_deg, dtype=float))
        values = np.asarray(self.values, dtype=complex)
        if tuple(self.dofs) != DOFS:
            raise LiftplanError(f"dofs {tuple(self.dofs)} must be the six rigid-body DOFs in order",
                                file=self.source, key="dof", valid=", ".join(DOFS))
        if omega.ndim != 1 or omega.size < 2:
            raise LiftplanError("at least two frequencies are needed", file=self.source, key="omega")
        if values.shape != (omega.size, heading.size, 6):
            raise LiftplanError(f"values shape {values.shape}, expected {(omega.size, heading.size, 6)}",
                                file=self.source)
        if not (np.all(np.isfinite(omega)) and np.all(np.isfinite(heading)) and np.all(np.isfinite(values))):
            raise LiftplanError("contains NaN or infinite values", file=self.source)
        if np.any(omega <= 0) or np.any(np.diff(omega) <= 0):
            raise LiftplanError("frequencies must be positive and increase strictly", file=self.source,
                                key="omega")
        if np.any(np.diff(heading) <= 0):
            raise LiftplanError("headings must increase strictly", file=self.source, key="heading_deg")
        if heading.size > 1 and heading[-1] - heading[0] >= 360.0 - 1e-9 and \
                not np.allclose(values[:, 0], values[:, -1], rtol=1e-6, atol=1e-9):
            raise LiftplanError("headings span 360 deg but the first and last differ", file=self.source,
                                key="heading_deg")
        object.__setattr__(self, "omega", omega)
        object.__setattr__(self, "heading_deg", heading)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "dofs", DOFS)

    @property
    def amplitude(self) -> np.ndarray:
        return np.abs(self.values)

    def interpolate(self, omega, heading_deg) -> np.ndarray:
        """Complex RAOs (len(omega), len(heading_deg), 6), linear in omega and (periodically) in heading,
        interpolating the complex values themselves (not amplitude and phase separately: near a
        phase jump those would produce spurious amplitudes). Zero outside the frequency range:
        check coverage with `frequency_coverage`."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        heading = np.atleast_1d(np.asarray(heading_deg, dtype=float))
        # frequency: linear weights between neighbours, zero outside
        i = np.clip(np.searchsorted(self.omega, omega) - 1, 0, self.omega.size - 2)
        w1 = (omega - self.omega[i]) / (self.omega[i + 1] - self.omega[i])
        inside = (omega >= self.omega[0]) & (omega <= self.omega[-1])
        w1 = np.where(inside, w1, 0.0)
        w0 = np.where(inside, 1.0 - w1, 0.0)
        by_omega = w0[:, None, None] * self.values[i] + w1[:, None, None] * self.values[i + 1]
        return self._interpolate_heading(by_omega, heading)

    def _interpolate_heading(self, arr: np.ndarray, heading: np.ndarray) -> np.ndarray:
        h = self.heading_deg
        if h.size == 1:
            if not np.allclose(np.mod(heading - h[0] + 180.0, 360.0) - 180.0, 0.0, atol=1e-9):
                raise LiftplanError(f"the table holds heading {h[0]:g} deg only; asked for {heading.tolist()}",
                                    file=self.source, key="heading_deg")
            return np.repeat(arr, heading.size, axis=1)
        # periodic extension: append the first heading + 360 unless the table already closes the circle
        if h[-1] - h[0] < 360.0 - 1e-9:
            hp = np.concatenate([h, [h[0] + 360.0]])
            ap = np.concatenate([arr, arr[:, :1]], axis=1)
        else:
            hp, ap = h, arr
        x = h[0] + np.mod(heading - h[0], 360.0)
        j = np.clip(np.searchsorted(hp, x, side="right") - 1, 0, hp.size - 2)
        w = (x - hp[j]) / (hp[j + 1] - hp[j])
        return (1.0 - w)[None, :, None] * ap[:, j] + w[None, :, None] * ap[:, j + 1]

    def at_heading(self, heading_deg: float) -> "RAOTable":
        """The table reduced to one heading (interpolated)."""
        vals = self.interpolate(self.omega, [heading_deg])
        return RAOTable(self.omega, [float(heading_deg)], vals, speed=self.speed,
                        source=f"{self.source} @ {heading_deg:g} deg", meta=dict(self.meta))

    def frequency_coverage(self, spectrum: WaveSpectrum, *, warn: bool = True, tolerance: float = 0.02) -> dict:
        """Fractions of the spectrum's m0 below and above this table's frequency range.

        Warns (naming the table) when more than ``tolerance`` of the wave energy falls outside:
        responses there are taken as zero."""
        below = spectrum.omega < self.omega[0]
        above = spectrum.omega > self.omega[-1]
        total = spectrum.m0
        frac = {}
        for name, mask in (("below", below), ("above", above)):
            s = np.where(mask, spectrum.density, 0.0)
            frac[name] = float(_trapezoid(s, spectrum.omega) / total) if total > 0 else 0.0
        if warn and frac["below"] + frac["above"] > tolerance:
            parts = []
            if frac["below"] > 0:
                parts.append(f"{100 * frac['below']:.1f}% below omega = {self.omega[0]:.3g} rad/s "
                             f"(T > {2 * np.pi / self.omega[0]:.3g} s)")
            if frac["above"] > 0:
                parts.append(f"{100 * frac['above']:.1f}% above omega = {self.omega[-1]:.3g} rad/s "
                             f"(T < {2 * np.pi / self.omega[-1]:.3g} s)")
            warnings.warn(f"{self.source}: {' and '.join(parts)} of the energy of {spectrum.name} lies outside "
                          "the RAO table's frequency range; responses there are taken as zero", stacklevel=2)
        return frac


# ---------------------------------------------------------------------------------------------
# Conventions of other programs, converted once, here.

def heading_to_mu(heading_deg, origin: str, source: str = "RAO table") -> np.ndarray:
    """Convert headings of another convention to mu (deg, 0 = following, 90 = travelling to port).

    origin:
      * ``"following"`` / ``"mu"``: already mu (Journee & Massie, OrcaFlex "wave direction", Capytaine
        ``wave_direction`` in degrees: the direction the waves travel to, measured from +x towards +y);
      * ``"head"``: the direction the waves come FROM, measured from the bow towards port
        (0 = head seas, 90 = waves from port): mu = 180 + heading;
      * ``"head_clockwise"``: direction waves come FROM, measured from the bow towards starboard
        (0 = head seas, 90 = waves from starboard): mu = 180 - heading.
    """
    h = np.asarray(heading_deg, dtype=float)
    if origin in ("following", "mu"):
        return h
    if origin == "head":
        return h + 180.0
    if origin == "head_clockwise":
        return 180.0 - h
    raise LiftplanError(f"unknown heading convention '{origin}'", file=source, key="heading_origin",
                        valid="following (= mu), head, head_clockwise")


def phase_to_lead(phase, convention: str, units: str, source: str = "RAO table") -> np.ndarray:
    """Convert phases to leads in rad. convention ``"lead"`` (x = a cos(wt + eps), Journee & Massie)
    or ``"lag"`` (x = a cos(wt - eps), e.g. OrcaFlex and codes with time factor exp(-i w t));
    units ``"deg"`` or ``"rad"``."""
    phase = np.asarray(phase, dtype=float)
    if units == "deg":
        phase = np.deg2rad(phase)
    elif units != "rad":
        raise LiftplanError(f"unknown phase unit '{units}'", file=source, key="phase_units", valid="deg, rad")
    if convention == "lead":
        return phase
    if convention == "lag":
        return -phase
    raise LiftplanError(f"unknown phase convention '{convention}'", file=source, key="phase_convention",
                        valid="lead, lag")


def capytaine_to_lead(rao_capytaine: np.ndarray) -> np.ndarray:
    """Capytaine's complex RAO X (time factor exp(-i omega t): x = Re(X exp(-i omega t)) for the
    incident elevation Re(exp(-i omega t)) at the origin) as a Journee & Massie lead RAO:
    x = |X| cos(omega t - arg X), so eps = -arg X and H = conj(X). Capytaine's wave_direction beta
    (the direction of travel from +x towards +y) equals mu, so headings need no change."""
    return np.conj(np.asarray(rao_capytaine, dtype=complex))
