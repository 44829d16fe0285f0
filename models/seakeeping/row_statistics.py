"""The sea's joint statistics at the crane base, for the probabilistic load rows (issue 20).

A load row's sea part is a linear response of the sea: at a crane state, gain(q) tau_j moves with the base's
effective gravity g_eff = R^T g - a (tilt and linear acceleration), its angular acceleration alpha and, through
the Coriolis torques at the crane's own joint velocities, its angular velocity w, with sensitivities
w_k = gain dtau_j / dX_k (what `planner.timing.path_terms` and `rotation_terms` give). The nine channels
X = (g_eff - (0, 0, -g), alpha, w) in base axes (`LOAD_CHANNELS`, the order of the planners' sensitivities
k = 0..5 followed by the angular velocity) have first-order complex transfer functions per wave frequency
from the vessel's RAOs (`response.pedestal_channels`: the pedestal kinematics of Journee & Massie
eqs. 6.11-6.18; g_eff's deviation is minus the specific force's dynamic part). A row's sea part then has
the transfer function W(omega) = sum_k w_k H_k(omega) and the response spectrum |W|^2 S_zeta (eq. 6.80), so
heave, pitch and roll add with their true phases; its moments m_n = int |W|^2 S omega_e^n d omega (eq. 6.81)
are quadratic forms w^T M_n w of the sea's spectral moment matrices M_n (`LoadChannelSpectrum`), built once
per sea, so a row's sigma and up-crossing rate at any state cost a 9 x 9 product. The row form itself
(variance, up-crossing rate, Rice's exceedance probability, the probability's spending over rows) is
defined once in `models.limits`, numeric and symbolic; this module holds the spectra.

Neglected, second order in the sea: the products of angular velocities (centrifugal and gyroscopic torques,
w x v in the specific force) and the drop g (1 - cos tilt) of the vertical gravity; the record's exact 6-DOF
kinematics keeps them, and the tests compare against it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import STANDARD_GRAVITY
from ..errors import LiftplanError
from ..limits import bilinear_form, reserve_factor, sea_row_moments, upcrossing_rate
from .report import vessel_transfer
from .response import _check_point, pedestal_channels
from .spectra import WaveSpectrum, _trapezoid, jonswap

LOAD_CHANNELS = ("gx", "gy", "gz", "alpha_x", "alpha_y", "alpha_z", "wx", "wy", "wz")


@dataclass(frozen=True)
class LoadChannelSpectrum:
    """The base's load channels in one sea state: wave frequencies ``omega`` (n,), encounter frequencies
    ``omega_e`` (n,, signed), the wave spectrum ``density`` (n,), the channels' complex transfer functions
    ``transfer`` (n, 9) in `LOAD_CHANNELS` order (SI per metre of wave amplitude), and their spectral moment
    matrices: ``m0`` = E[X X^T], ``m2`` = E[X' X'^T] (real symmetric, int Re(H^H H) S |omega_e|^n d omega) and
    ``cross`` = E[X X'^T] (antisymmetric, int Re(i omega_e conj(H_k) H_l) S d omega)."""

    omega: np.ndarray
    omega_e: np.ndarray
    density: np.ndarray
    transfer: np.ndarray
    m0: np.ndarray
    m2: np.ndarray
    cross: np.ndarray
    source: str = "sea"
    channels: tuple = LOAD_CHANNELS

    def row_transfer(self, weights) -> np.ndarray:
        """W(omega) = sum_k w_k H_k(omega) of rows with weights (..., 9): (..., n) complex."""
        return np.asarray(weights, float) @ self.transfer.T

    def response_spectrum(self, weights) -> np.ndarray:
        """|W(omega)|^2 S_zeta(omega) (Journee & Massie eq. 6.80) of rows with weights (..., 9): (..., n) on
        ``omega``, the row's units squared per rad/s."""
        return np.abs(self.row_transfer(weights)) ** 2 * self.density

    def row_statistics(self, weights, weight_rates=None) -> dict:
        """A row's sea part at states with weights (..., 9) (and their time derivatives, None for a state
        held): ``sigma`` sqrt(m0), ``rate`` the zero up-crossing rate nu0 = sqrt(m2 / m0) / 2 pi,
        ``variance``, ``covariance`` Cov(Y, Y') and ``rate_variance`` Var Y' (`models.limits.sea_row_moments`;
        the input of `models.limits.exceedance_probability`); ``significant`` 2 sigma (eq. 6.82) and ``t2``
        1 / nu0 (eq. 6.84). Arrays of the leading shape."""
        w = np.asarray(weights, float)
        wd = None if weight_rates is None else np.asarray(weight_rates, float)
        variance, covariance, rate_variance = sea_row_moments(w, wd, self.m0, self.m2, self.cross)
        m2 = bilinear_form(self.m2, w, w) if wd is not None else rate_variance
        rate = upcrossing_rate(variance, m2)
        sigma = np.sqrt(variance)
        t2 = np.divide(1.0, rate, out=np.full(np.shape(rate), np.inf), where=rate > 0)
        return {"sigma": sigma, "rate": rate, "variance": variance, "covariance": covariance,
                "rate_variance": rate_variance, "significant": 2.0 * sigma, "t2": t2}

    def row_reserve(self, weights, budget, exposure: float) -> np.ndarray:
        """The load a row keeps for the sea so that, held at every instant of an exposure T (s), it exceeds its
        capacity with at most ``budget`` (`models.limits.spend_probability`): kappa sigma, kappa from
        `models.limits.reserve_factor` at the row's sigma and up-crossing rate. Weights (..., R, 9), budget
        broadcast over the rows (R,): (..., R) in the rows' units."""
        st = self.row_statistics(weights)
        return reserve_factor(budget, st["rate"], exposure) * st["sigma"]


def channel_transfer(motions: np.ndarray, omega_e, pedestal, g: float = STANDARD_GRAVITY) -> np.ndarray:
    """(n, 9) the load channels' transfer functions from the six motions' (n, 6): minus the specific force's
    dynamic part (the effective gravity's deviation from level), the angular acceleration and velocity."""
    c = pedestal_channels(motions, omega_e, pedestal, g)
    return np.stack([-c["fx"], -c["fy"], -c["fz"], c["alpha_x"], c["alpha_y"], c["alpha_z"],
                     c["wx"], c["wy"], c["wz"]], axis=1)


def moment_matrices(transfer: np.ndarray, density, omega, omega_e) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(m0, m2, cross) 9 x 9 of channels with transfer functions (n, k) in a wave spectrum (class doc), the
    integrals by the trapezoid rule on the wave-frequency axis (as `response.response_statistics`)."""
    H = np.asarray(transfer, complex)
    we = np.asarray(omega_e, float)
    outer = np.conj(H)[:, :, None] * H[:, None, :]          # conj(H_k) H_l per frequency
    S = np.asarray(density, float)[:, None, None]
    m0 = _trapezoid(outer.real * S, omega, axis=0)
    m2 = _trapezoid(outer.real * S * (we ** 2)[:, None, None], omega, axis=0)
    cross = _trapezoid((1j * we[:, None, None] * outer).real * S, omega, axis=0)
    return 0.5 * (m0 + m0.T), 0.5 * (m2 + m2.T), 0.5 * (cross - cross.T)


def load_channel_spectrum(hs: float, tp: float, gamma: float = 3.3, heading_deg: float = 180.0,
                          speed: float = 0.0, pedestal=(0.0, 0.0, 0.0), vessel=None,
                          g: float = STANDARD_GRAVITY, spectrum: WaveSpectrum | None = None) -> LoadChannelSpectrum:
    """The load channels of a long-crested JONSWAP sea (or another ``spectrum``) at the pedestal P (m, relative
    to G, body axes) of a vessel (`report.resolve_vessel`: None, "default", "default-bem", a table or a path),
    headings mu in degrees (0 following, 180 head seas)."""
    pedestal = _check_point(pedestal)
    spectrum = jonswap(hs, tp, gamma) if spectrum is None else spectrum
    v, H, we = vessel_transfer(spectrum, heading_deg, speed, vessel)
    omega = spectrum.omega
    transfer = channel_transfer(H, we, pedestal, g)
    if not np.all(np.isfinite(transfer)):
        raise LiftplanError("the RAOs give non-finite load channels", file=v.name, key="vessel")
    m0, m2, cross = moment_matrices(transfer, spectrum.density, omega, we)
    return LoadChannelSpectrum(omega, we, spectrum.density, transfer, m0, m2, cross,
                               source=f"{spectrum.name} mu {heading_deg:g} deg, {v.name}, pedestal {pedestal.tolist()}")


def of_sea(sea, g: float = STANDARD_GRAVITY) -> LoadChannelSpectrum:
    """The load channels of a `planner.sea.SeaState` (its Hs, Tp, gamma, direction, speed, pedestal, vessel)."""
    return load_channel_spectrum(sea.hs, sea.tp, sea.gamma, sea.heading_deg, sea.speed, sea.pedestal, sea.vessel, g)


def realised_channels(motion, g: float = STANDARD_GRAVITY) -> np.ndarray:
    """(M, 9) the load channels of a `BaseMotion` (a record's window, exact kinematics): the effective
    gravity's deviation (0, 0, g) - specific force, the angular acceleration and the angular velocity."""
    d_gravity = np.array([0.0, 0.0, g]) - motion.specific_force(g)
    return np.hstack([d_gravity, motion.acceleration[:, 3:], motion.velocity[:, 3:]])
