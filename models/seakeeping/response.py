"""Response of the vessel and of any point on it: frequency domain (RAOs of a point, response spectra,
significant amplitudes) and time domain (seeded irregular-sea realisations -> `BaseMotion`).

Journee & Massie sections 6.2.5 (motions superposition, eqs. 6.12-6.18) and 6.3.6-6.3.7 (response in
irregular waves, eqs. 6.78-6.85). Conventions as in `models.seakeeping.rao`.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.fft

from ..basemotion import BaseMotion
from ..constants import STANDARD_GRAVITY
from ..errors import LiftplanError
from .rao import DOFS, RAOTable, encounter_frequency
from .spectra import WaveSpectrum, _trapezoid

AXES = ("x", "y", "z")


def point_translation_rao(motions: np.ndarray, point) -> np.ndarray:
    """Complex translations (..., 3) of a point P = (xb, yb, zb) (relative to G, body axes) from the six
    complex motions (..., 6) of G, by superposition of the small-angle transformation
    (Journee & Massie eqs. 6.13-6.14): x_P = x - yb psi + zb theta, y_P = y + xb psi - zb phi,
    z_P = z - xb theta + yb phi. Amplitude |.| and phase angle(.) are eqs. 6.17-6.18."""
    xb, yb, zb = (float(c) for c in point)
    m = np.asarray(motions)
    x, y, z, phi, theta, psi = (m[..., j] for j in range(6))
    return np.stack([x - yb * psi + zb * theta, y + xb * psi - zb * phi, z - xb * theta + yb * phi], axis=-1)


def pedestal_channels(motions: np.ndarray, omega_e, point, g: float = STANDARD_GRAVITY) -> dict:
    """First-order complex transfer functions (per metre of wave amplitude, on the axis of ``motions``
    (n_omega, 6), frequencies of encounter ``omega_e``) of the crane base's channels at the pedestal P, in
    base axes: the translations of P (eq. 6.14) and their derivatives (eq. 6.11: x i omega_e per time
    derivative), the specific force's dynamic part f - (0, 0, g) = a + R^T (0, 0, g) - (0, 0, g)
    (x: a_x - g theta, y: a_y + g phi, z: a_z), the angular velocity and acceleration (roll, pitch, yaw rates)
    and roll and pitch themselves. Keys ax, ay, az, fx, fy, fz, alpha_x, alpha_y, alpha_z, wx, wy, wz, roll,
    pitch, z, vz."""
    jw = 1j * np.asarray(omega_e, dtype=float)
    disp = point_translation_rao(motions, point)
    acc = jw[:, None] ** 2 * disp
    rot = np.asarray(motions)[:, 3:6]
    f = acc + np.stack([-g * rot[:, 1], g * rot[:, 0], 0.0 * rot[:, 0]], axis=1)
    return {"ax": acc[:, 0], "ay": acc[:, 1], "az": acc[:, 2], "fx": f[:, 0], "fy": f[:, 1], "fz": f[:, 2],
            "alpha_x": jw ** 2 * rot[:, 0], "alpha_y": jw ** 2 * rot[:, 1], "alpha_z": jw ** 2 * rot[:, 2],
            "wx": jw * rot[:, 0], "wy": jw * rot[:, 1], "wz": jw * rot[:, 2], "roll": rot[:, 0],
            "pitch": rot[:, 1], "z": disp[:, 2], "vz": jw * disp[:, 2]}


def _check_point(point, source="pedestal"):
    p = np.asarray(point, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise LiftplanError(f"point {point!r} must be three finite coordinates (x, y, z) in m relative to G",
                            file=source, key="pedestal")
    return p


@dataclass(frozen=True)
class ResponseStatistics:
    """Short-term statistics of the responses in one sea state (Journee & Massie eqs. 6.79-6.84).

    ``dofs`` the six motions of G; ``significant`` (6,) their significant amplitudes 2 sqrt(m0)
    (m, rad), ``significant_velocity`` and ``significant_acceleration`` (6,) of their derivatives,
    ``t2`` (6,) their mean zero-crossing periods (s, in encounter frequency). ``point`` (3,) P relative
    to G; ``point_axes`` ("x", "y", "z"); ``point_displacement``, ``point_velocity``,
    ``point_acceleration`` (3,) significant amplitudes of P's translations and their derivatives
    (m, m/s, m/s^2); ``point_t2`` (3,) of the displacements. ``wave`` the significant amplitude, Hs
    from m0, T1 and T2 of the wave spectrum.
    """

    dofs: tuple
    significant: np.ndarray
    significant_velocity: np.ndarray
    significant_acceleration: np.ndarray
    t2: np.ndarray
    point: np.ndarray
    point_axes: tuple
    point_displacement: np.ndarray
    point_velocity: np.ndarray
    point_acceleration: np.ndarray
    point_t2: np.ndarray
    wave: dict


def _moments(power: np.ndarray, weight_density: np.ndarray, omega: np.ndarray, we_abs: np.ndarray, orders):
    """m_n = int |H|^2 S omega_e^n d omega over the wave-frequency axis (the energy is the same on either
    axis, S(omega_e) d omega_e = S(omega) d omega)."""
    return [_trapezoid(power * (weight_density * we_abs ** n)[..., None], omega, axis=-2) for n in orders]


def response_statistics(spectrum: WaveSpectrum, rao: RAOTable, heading_deg: float, point=(0.0, 0.0, 0.0),
                        speed: float | None = None, depth: float = np.inf,
                        coverage_warning: bool = True) -> ResponseStatistics:
    """Significant amplitudes of the motions of G and of a point P in a long-crested sea
    (response spectrum S_r = |H|^2 S_zeta, eq. 6.80; moments eq. 6.81; 2 sqrt(m0), eq. 6.82;
    T2, eq. 6.84), velocities and accelerations from the moments m2 and m4 in encounter frequency."""
    point = _check_point(point)
    speed = _speed(rao, speed)
    if coverage_warning:
        rao.frequency_coverage(spectrum)
    omega = spectrum.omega
    H = rao.interpolate(omega, [heading_deg])[:, 0, :]
    we = np.abs(encounter_frequency(omega, heading_deg, speed, depth))
    HP = point_translation_rao(H, point)
    out = {}
    for name, T in (("g", H), ("p", HP)):
        m0, m2, m4 = _moments(np.abs(T) ** 2, spectrum.density, omega, we, (0, 2, 4))
        with np.errstate(divide="ignore", invalid="ignore"):
            t2 = np.where(m2 > 0, 2.0 * np.pi * np.sqrt(m0 / np.where(m2 > 0, m2, 1.0)), np.nan)
        out[name] = (2.0 * np.sqrt(m0), 2.0 * np.sqrt(m2), 2.0 * np.sqrt(m4), t2)
    wave = {"significant_amplitude_m": spectrum.significant_amplitude, "hs_m0_m": spectrum.hs,
            "t1_s": spectrum.t1, "t2_s": spectrum.t2}
    return ResponseStatistics(DOFS, *out["g"], point, AXES, *out["p"], wave)


def response_statistics_batch(densities: np.ndarray, omega: np.ndarray, rao: RAOTable, heading_deg: float,
                              point=(0.0, 0.0, 0.0), speed: float | None = None) -> dict:
    """Significant vertical displacement, velocity and acceleration of P and significant heave, roll,
    pitch for K sea states at once: ``densities`` (K, N) on ``omega`` (N,). Returns arrays (K,)."""
    point = _check_point(point)
    speed = _speed(rao, speed)
    H = rao.interpolate(omega, [heading_deg])[:, 0, :]
    we = np.abs(encounter_frequency(omega, heading_deg, speed))
    zP = point_translation_rao(H, point)[:, 2]
    wts = np.empty_like(omega)  # trapezoid weights
    wts[1:-1] = (omega[2:] - omega[:-2]) / 2.0
    wts[0], wts[-1] = (omega[1] - omega[0]) / 2.0, (omega[-1] - omega[-2]) / 2.0
    cols = np.stack([np.abs(zP) ** 2, np.abs(zP) ** 2 * we ** 2, np.abs(zP) ** 2 * we ** 4,
                     np.abs(H[:, 2]) ** 2, np.abs(H[:, 3]) ** 2, np.abs(H[:, 4]) ** 2], axis=1) * wts[:, None]
    m = np.asarray(densities) @ cols
    sig = 2.0 * np.sqrt(m)
    return {"point_z_m": sig[:, 0], "point_z_velocity_m_s": sig[:, 1], "point_z_acceleration_m_s2": sig[:, 2],
            "heave_m": sig[:, 3], "roll_rad": sig[:, 4], "pitch_rad": sig[:, 5]}


def _speed(rao: RAOTable, speed):
    if speed is None:
        return rao.speed
    if not np.isfinite(speed) or speed < 0:
        raise LiftplanError(f"speed = {speed} must be finite and not negative", file=rao.source, key="speed")
    if abs(speed - rao.speed) > 1e-9:
        warnings.warn(f"{rao.source}: RAOs hold for speed {rao.speed:g} m/s, used at {speed:g} m/s "
                      "(only the frequency of encounter accounts for the difference)", stacklevel=3)
    return float(speed)


# ---------------------------------------------------------------------------------------------
# Time domain

@dataclass(frozen=True)
class WaveComponents:
    """Regular wave components of a realisation: wave frequency ``omega`` (K,) rad/s, frequency of
    encounter ``omega_e`` (K,) (signed), amplitude (K,) m, random phase (K,) rad of the elevation at G,
    so zeta_G(t) = sum a cos(omega_e t + phase) (eq. 6.10). Every omega_e is an integer multiple
    ``bins`` of 2 pi / ``record_period``: the record repeats only after record_period >= its duration,
    and an FFT of that length synthesises it exactly."""

    omega: np.ndarray
    omega_e: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    bins: np.ndarray
    heading_deg: float
    speed: float
    record_period: float
    n_fft: int
    dt: float
    seed: int


def _energy_band(spectrum: WaveSpectrum, tail: float = 1e-4) -> tuple[float, float]:
    cum = np.concatenate([[0.0], np.cumsum(np.diff(spectrum.omega) * 0.5 * (spectrum.density[1:] +
                                                                              spectrum.density[:-1]))])
    if cum[-1] <= 0:
        raise LiftplanError("the spectrum holds no energy", file=spectrum.name)
    cum /= cum[-1]
    lo = float(np.interp(tail / 2, cum, spectrum.omega))
    hi = float(np.interp(1 - tail / 2, cum, spectrum.omega))
    return lo, hi


def wave_components(spectrum: WaveSpectrum, heading_deg: float, duration: float, dt: float, seed: int,
                    n_components: int = 300, speed: float = 0.0, g: float = STANDARD_GRAVITY) -> WaveComponents:
    """Random-phase components of a long-crested irregular sea (Journee & Massie 6.3.6, Fig. 6.17).

    The band holding all but 1e-4 of m0 is split into ``n_components`` equal sub-bands; in each one
    frequency is drawn at random (so the components are not harmonics of one another) with the
    amplitude sqrt(2 int S d omega) of its sub-band (eq. 6.78), and a phase uniform in [0, 2 pi).
    The frequency of encounter (deep water, eq. 6.7) is then moved to the nearest multiple of
    2 pi / (n_fft dt) and the wave frequency solved back on the same branch of eq. 6.7, so the pair
    stays exact. Seeded with numpy's PCG64: the same seed gives the same record bit for bit."""
    for key, v in (("duration", duration), ("dt", dt)):
        if not np.isfinite(v) or v <= 0:
            raise LiftplanError(f"{key} = {v} must be positive", file="realisation", key=key)
    if int(n_components) < 1:
        raise LiftplanError("n_components must be at least 1", file="realisation", key="n_components")
    n_samples = int(round(duration / dt)) + 1
    n_fft = scipy.fft.next_fast_len(max(n_samples, 16), real=True)
    lo, hi = _energy_band(spectrum)
    edges = np.linspace(lo, hi, int(n_components) + 1)
    rng = np.random.default_rng(seed)
    omega = edges[:-1] + rng.random(edges.size - 1) * np.diff(edges)
    phase = rng.random(edges.size - 1) * 2.0 * np.pi
    fine = np.linspace(lo, hi, 20 * (edges.size - 1) + 1)
    cum = np.concatenate([[0.0], np.cumsum(np.diff(fine) * 0.5 * (spectrum(fine)[1:] + spectrum(fine)[:-1]))])
    energy = np.diff(np.interp(edges, fine, cum))
    amplitude = np.sqrt(2.0 * np.maximum(energy, 0.0))

    return snap_to_bins(omega, amplitude, phase, heading_deg, speed, n_fft, dt, seed, g)


def snap_to_bins(omega, amplitude, phase, heading_deg: float, speed: float, n_fft: int, dt: float, seed: int,
                 g: float = STANDARD_GRAVITY) -> WaveComponents:
    """Components at wave frequencies ``omega`` with their frequency of encounter (deep water, eq. 6.7)
    moved to the nearest multiple of 2 pi / (n_fft dt) and the wave frequency solved back on the same
    branch of eq. 6.7, so the pair stays exact (no move at zero speed when omega lies on a bin)."""
    delta = 2.0 * np.pi / (n_fft * dt)
    c = speed * np.cos(np.deg2rad(heading_deg)) / g  # omega_e = omega - c omega^2
    we = omega - c * omega ** 2
    n = np.rint(we / delta)
    if c > 0:
        n = np.minimum(n, np.floor(1.0 / (4.0 * c) / delta))  # cannot exceed the turning point of eq. 6.7
    we_snap = n * delta
    if abs(c) < 1e-15:
        omega_snap = we_snap
    else:
        disc = np.sqrt(np.maximum(1.0 - 4.0 * c * we_snap, 0.0))
        upper = (c > 0) & (omega > 1.0 / (2.0 * c))
        omega_snap = np.where(upper, (1.0 + disc) / (2.0 * c) if c > 0 else 0.0, 2.0 * we_snap / (1.0 + disc))
    keep = omega_snap > 0
    if np.any(np.abs(n) >= n_fft // 2):
        raise LiftplanError(f"dt = {dt} s cannot resolve encounter frequencies up to {np.abs(we).max():.3g} rad/s",
                            file="realisation", key="dt", valid=f"dt < {np.pi / np.abs(we).max():.3g} s")
    return WaveComponents(omega_snap[keep], we_snap[keep], amplitude[keep], phase[keep], n[keep].astype(np.int64),
                          float(heading_deg), float(speed), n_fft * dt, int(n_fft), float(dt), int(seed))


def synthesise(components: WaveComponents, coefficients: np.ndarray, n_samples: int) -> np.ndarray:
    """y_j(t_k) = Re sum_i C_ij exp(i omega_e,i t_k), t_k = k dt, for complex coefficients (K, ch), by one
    real inverse FFT of length n_fft (exact: every omega_e is a bin of that FFT). Returns (n_samples, ch)."""
    coefficients = np.asarray(coefficients, dtype=complex)
    n_fft = components.n_fft
    if n_samples > n_fft:
        raise LiftplanError(f"{n_samples} samples exceed the record period of the components", file="realisation")
    spec = np.zeros((n_fft // 2 + 1, coefficients.shape[1]), dtype=complex)
    b = components.bins
    neg = b < 0
    c = np.where(neg[:, None], np.conj(coefficients), coefficients)
    np.add.at(spec, np.abs(b), c)
    # irfft(X)[k] = (1/N)(X_0 + 2 Re sum_{n>=1} X_n e^{2 pi i n k/N}) for n < N/2
    spec[1:] *= n_fft / 2.0
    spec[0] = n_fft * spec[0].real
    return scipy.fft.irfft(spec, n=n_fft, axis=0)[:n_samples]


def synthesise_naive(components: WaveComponents, coefficients: np.ndarray, n_samples: int) -> np.ndarray:
    """The same sum as `synthesise`, one cosine per component in a plain Python loop (the baseline)."""
    t = np.arange(n_samples) * components.dt
    coefficients = np.asarray(coefficients, dtype=complex)
    out = np.zeros((n_samples, coefficients.shape[1]))
    for i in range(components.omega.size):
        arg = components.omega_e[i] * t
        for j in range(coefficients.shape[1]):
            cj = coefficients[i, j]
            out[:, j] += np.abs(cj) * np.cos(arg + np.angle(cj))
    return out


@dataclass(frozen=True)
class SeaRealisation:
    """A realisation in time: ``t`` (M,) s, the wave elevation at G (M,) m, and the six motions of G
    (M, 6) with their first and second time derivatives (m, rad, per s, per s^2), columns ``dofs``."""

    t: np.ndarray
    elevation: np.ndarray
    motions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    components: WaveComponents
    dofs: tuple = DOFS


def _component_coefficients(components: WaveComponents, rao: RAOTable | None) -> np.ndarray:
    wave = components.amplitude * np.exp(1j * components.phase)
    if rao is None:
        return wave[:, None]
    H = rao.interpolate(components.omega, [components.heading_deg])[:, 0, :]
    motion = wave[:, None] * H
    jw = 1j * components.omega_e[:, None]
    return np.concatenate([wave[:, None], motion, jw * motion, jw ** 2 * motion], axis=1)


def realise(spectrum: WaveSpectrum, rao: RAOTable | None, heading_deg: float, duration: float, dt: float,
            seed: int, n_components: int = 300, speed: float | None = None, naive: bool = False,
            coverage_warning: bool = True) -> SeaRealisation:
    """A seeded irregular-sea realisation of the wave at G and (with a RAO table) the vessel's motions,
    velocities and accelerations: every regular component transferred by its RAO (Fig. 6.17,
    velocities and accelerations by eq. 6.11) and summed. ``naive=True`` sums the cosines in a plain
    loop instead of the FFT (same components, same result; for the benchmark and the tests)."""
    spd = 0.0 if rao is None and speed is None else (_speed(rao, speed) if rao is not None else float(speed))
    if rao is not None and coverage_warning:
        rao.frequency_coverage(spectrum)
    comps = wave_components(spectrum, heading_deg, duration, dt, seed, n_components, spd)
    n_samples = int(round(duration / dt)) + 1
    coef = _component_coefficients(comps, rao)
    y = (synthesise_naive if naive else synthesise)(comps, coef, n_samples)
    t = np.arange(n_samples) * dt
    if rao is None:
        z = np.zeros((n_samples, 6))
        return SeaRealisation(t, y[:, 0], z, z, z, comps)
    return SeaRealisation(t, y[:, 0], y[:, 1:7], y[:, 7:13], y[:, 13:19], comps)


def euler_zyx_matrices(phi, theta, psi) -> np.ndarray:
    """R = Rz(psi) Ry(theta) Rx(phi) (M, 3, 3): roll, pitch, yaw as exact rotations whose first-order form
    is the small-angle matrix of Journee & Massie eq. 6.13."""
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    R = np.empty(np.shape(phi) + (3, 3))
    R[..., 0, 0] = cp * ct
    R[..., 0, 1] = cp * st * sf - sp * cf
    R[..., 0, 2] = cp * st * cf + sp * sf
    R[..., 1, 0] = sp * ct
    R[..., 1, 1] = sp * st * sf + cp * cf
    R[..., 1, 2] = sp * st * cf - cp * sf
    R[..., 2, 0] = -st
    R[..., 2, 1] = ct * sf
    R[..., 2, 2] = ct * cf
    return R


def base_motion(realisation: SeaRealisation, pedestal, zg: float = 0.0, source: str = "sea realisation") -> BaseMotion:
    """The crane base frame B (the body frame translated to the pedestal point P, relative to G in body
    axes) as a `BaseMotion` in the steadily translating frame O(x, y, z) (origin in the still water
    plane at the mean position of G, which lies ``zg`` above it).

    Roll, pitch and yaw are applied as exact Z-Y-X rotations (first order: eq. 6.13); the position of
    P is G's translation plus R r_P (first order: eq. 6.14); the LOCAL velocity [R^T dp/dt, w_B] and its
    time derivative follow exactly from the motions and their derivatives, so the record is
    kinematically consistent."""
    r = _check_point(pedestal)
    q, dq, ddq = realisation.motions, realisation.velocities, realisation.accelerations
    phi, theta, psi = q[:, 3], q[:, 4], q[:, 5]
    dphi, dth, dpsi = dq[:, 3], dq[:, 4], dq[:, 5]
    ddphi, ddth, ddpsi = ddq[:, 3], ddq[:, 4], ddq[:, 5]
    sf, cf, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    R = euler_zyx_matrices(phi, theta, psi)
    w = np.stack([dphi - dpsi * st, dth * cf + dpsi * sf * ct, -dth * sf + dpsi * cf * ct], axis=1)
    dw = np.stack([ddphi - ddpsi * st - dpsi * dth * ct,
                   ddth * cf - dth * dphi * sf + ddpsi * sf * ct + dpsi * dphi * cf * ct - dpsi * dth * sf * st,
                   -ddth * sf - dth * dphi * cf + ddpsi * cf * ct - dpsi * dphi * sf * ct - dpsi * dth * cf * st],
                  axis=1)
    position = q[:, :3] + np.einsum("mij,j->mi", R, r)
    position[:, 2] += zg
    rT = lambda vec: np.einsum("mji,mj->mi", R, vec)  # noqa: E731  R^T vec
    w_x_r = np.cross(w, r)
    v = rT(dq[:, :3]) + w_x_r
    a = rT(ddq[:, :3]) + np.cross(dw, r) + np.cross(w, w_x_r) - np.cross(w, v)
    return BaseMotion(realisation.t, position, R, np.hstack([v, w]), np.hstack([a, dw]), source=source)
