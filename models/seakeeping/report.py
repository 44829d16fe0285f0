"""The ``liftplan sea`` report, the base motion of a sea state at the pedestal, and the design envelope.

Entry points (SI in, SI out):

* `sea_report(hs, tp, gamma, heading_deg, speed, pedestal, vessel)` -> dict, `format_sea_report(d)` -> str;
* `base_motion_for_sea_state(hs, tp, gamma, heading_deg, speed, pedestal, duration, dt, seed, vessel)`
  -> `models.basemotion.BaseMotion` of the crane base frame;
* `design_envelope(hs, tp, gamma, heading_deg, speed, pedestal, duration, vessel, probability)` ->
  `MotionEnvelope`, the extremes over an exposure at a stated non-exceedance probability, for planners.

``vessel``: None or "default" (the analytic default barge, `vessel.default_barge`), "default-bem" (the
shipped Capytaine table of the same barge), a `BoxBarge`, a `RAOTable`, or the path of a RAO table
(liftplan CSV, or ``.nc`` Capytaine NetCDF). ``pedestal`` is P = (x, y, z) in m relative to G in body
axes (x forward, y port, z up). Headings mu in degrees, 0 following waves, 180 head waves.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..basemotion import BaseMotion
from ..constants import STANDARD_GRAVITY
from ..errors import LiftplanError
from .bem import load_default_bem_table, read_capytaine_netcdf
from .io import read_rao_csv
from .rao import RAOTable, encounter_frequency
from .response import _check_point, base_motion, pedestal_channels, realise, response_statistics
from .spectra import _trapezoid, jonswap
from .vessel import BoxBarge, default_barge


@dataclass(frozen=True)
class ResolvedVessel:
    name: str
    rao: RAOTable
    natural_periods: dict
    zg: float


def resolve_vessel(vessel, speed: float, heading_deg: float, omega_max: float = 4.0) -> ResolvedVessel:
    """The RAO table, natural periods and height of G above the waterline for a ``vessel`` argument."""
    if vessel is None or (isinstance(vessel, str) and vessel == "default"):
        vessel = default_barge()
    if isinstance(vessel, BoxBarge):
        barge = dataclasses.replace(vessel, speed=float(speed)) if vessel.speed != speed else vessel
        omega = np.linspace(0.02, max(omega_max, 3.0), 600)
        return ResolvedVessel(barge.name, barge.rao_table(omega, [heading_deg]), barge.natural_periods(), barge.zg)
    if isinstance(vessel, str) and vessel == "default-bem":
        vessel = load_default_bem_table()
    elif isinstance(vessel, (str, Path)):
        path = Path(vessel)
        if not path.exists():
            raise LiftplanError("no such file", file=str(path), key="vessel",
                                valid="default, default-bem, or a RAO table (.csv, .nc)")
        if path.suffix.lower() == ".nc":
            vessel = read_capytaine_netcdf(path)
        else:
            vessel = read_rao_csv(path)
    if not isinstance(vessel, RAOTable):
        raise LiftplanError(f"cannot use {type(vessel).__name__} as a vessel", key="vessel",
                            valid="None, 'default', 'default-bem', BoxBarge, RAOTable or a path")
    periods = {}
    for dof in ("heave", "roll", "pitch"):
        v = vessel.meta.get(f"natural_period_{dof}_s")
        periods[dof] = float(v) if v is not None else None
    zg = float(vessel.meta.get("zg_m", 0.0))
    return ResolvedVessel(vessel.meta.get("vessel", vessel.source), vessel, periods, zg)


def _sea(hs, tp, gamma):
    return jonswap(hs, tp, gamma)


def rao_coverage(hs: float, tp: float, gamma: float = 3.3, heading_deg: float = 180.0, speed: float = 0.0,
                 vessel=None) -> dict:
    """How much of a JONSWAP sea's wave energy the vessel's RAO table covers, for the table a sea's record
    uses (`resolve_vessel` at its default frequency range, as `record.sea_record` resolves it): the shares
    `below` and `above` the table from `RAOTable.frequency_coverage` (the one computation, no warning here),
    `inside` = 1 - below - above, the table's `omega_min_rad_s`, `omega_max_rad_s` and the `vessel` named."""
    v = resolve_vessel(vessel, speed, heading_deg)
    share = v.rao.frequency_coverage(_sea(hs, tp, gamma), warn=False)
    return {**share, "inside": 1.0 - share["below"] - share["above"], "omega_min_rad_s": float(v.rao.omega[0]),
            "omega_max_rad_s": float(v.rao.omega[-1]), "vessel": v.name}


def sea_report(hs: float, tp: float, gamma: float = 3.3, heading_deg: float = 180.0, speed: float = 0.0,
               pedestal=(0.0, 0.0, 0.0), vessel=None) -> dict:
    """Wave statistics, natural periods and significant responses for one sea state (SI values):
    Hs from m0, T1, T2 (eqs. 6.82-6.84); natural periods of heave, roll, pitch (eq. 6.38b);
    significant heave, roll, pitch and the crane base's significant vertical displacement, velocity
    and acceleration at the pedestal (eqs. 6.14, 6.80-6.82)."""
    pedestal = _check_point(pedestal)
    spectrum = _sea(hs, tp, gamma)
    v = resolve_vessel(vessel, speed, heading_deg, spectrum.omega[-1])
    coverage = v.rao.frequency_coverage(spectrum)
    st = response_statistics(spectrum, v.rao, heading_deg, pedestal, speed=speed, coverage_warning=False)
    return {
        "sea_state": {"spectrum": "JONSWAP", "hs_m": float(hs), "tp_s": float(tp), "gamma": float(gamma),
                      "heading_deg": float(heading_deg), "speed_m_s": float(speed)},
        "vessel": v.name,
        "rao_source": rao_source(v),
        "pedestal_m": [float(c) for c in pedestal],
        "wave": {"hs_from_m0_m": float(spectrum.hs), "significant_amplitude_m": float(spectrum.significant_amplitude),
                 "t1_s": float(spectrum.t1), "t2_s": float(spectrum.t2)},
        "natural_periods_s": dict(v.natural_periods),
        "significant": {"heave_m": float(st.significant[2]), "roll_rad": float(st.significant[3]),
                        "pitch_rad": float(st.significant[4])},
        "crane_base": {"vertical_displacement_m": float(st.point_displacement[2]),
                       "vertical_velocity_m_s": float(st.point_velocity[2]),
                       "vertical_acceleration_m_s2": float(st.point_acceleration[2])},
        "rao_coverage": {"energy_below_table": coverage["below"], "energy_above_table": coverage["above"]},
        "note": "significant values are single amplitudes 2 sqrt(m0) (Journee & Massie eq. 6.82)",
    }


def rao_source(v: ResolvedVessel) -> str:
    """Where a vessel's RAOs come from: the method that made them and, for a table, its file."""
    method = v.rao.meta.get("method", "RAO table")
    return method if v.rao.source == v.name else f"{method}, table {v.rao.source}"


def format_sea_report(d: dict) -> str:
    """A readable table of `sea_report` output, units in the labels."""
    s, w, n, sig, cb = d["sea_state"], d["wave"], d["natural_periods_s"], d["significant"], d["crane_base"]
    p = d["pedestal_m"]

    def per(x):
        return "n/a" if x is None else f"{x:8.2f}"

    rows = [
        f"Sea state        JONSWAP Hs {s['hs_m']:.2f} m, Tp {s['tp_s']:.2f} s, gamma {s['gamma']:.2f}, "
        f"heading {s['heading_deg']:.0f} deg (0 following, 180 head), speed {s['speed_m_s']:.2f} m/s",
        f"Vessel           {d['vessel']}" + (f"; RAOs: {d['rao_source']}" if "rao_source" in d else ""),
        f"Pedestal         x {p[0]:.2f} m, y {p[1]:.2f} m, z {p[2]:.2f} m from G",
        "",
        "Wave statistics",
        f"  Hs from m0 (4 sqrt m0)        [m]     {w['hs_from_m0_m']:8.3f}",
        f"  T1 mean period                [s]     {w['t1_s']:8.2f}",
        f"  T2 zero-crossing period       [s]     {w['t2_s']:8.2f}",
        "Natural periods",
        f"  heave                         [s]     {per(n.get('heave'))}",
        f"  roll                          [s]     {per(n.get('roll'))}",
        f"  pitch                         [s]     {per(n.get('pitch'))}",
        "Significant amplitudes (2 sqrt m0)",
        f"  heave                         [m]     {sig['heave_m']:8.3f}",
        f"  roll                          [deg]   {np.degrees(sig['roll_rad']):8.3f}",
        f"  pitch                         [deg]   {np.degrees(sig['pitch_rad']):8.3f}",
        "Crane base, vertical (significant)",
        f"  displacement                  [m]     {cb['vertical_displacement_m']:8.3f}",
        f"  velocity                      [m/s]   {cb['vertical_velocity_m_s']:8.3f}",
        f"  acceleration                  [m/s^2] {cb['vertical_acceleration_m_s2']:8.3f}",
    ]
    cov = d.get("rao_coverage", {})
    out_frac = cov.get("energy_below_table", 0.0) + cov.get("energy_above_table", 0.0)
    if out_frac > 0.02:
        rows.append(f"WARNING: {100 * out_frac:.1f}% of the wave energy lies outside the RAO table")
    return "\n".join(rows)


def base_motion_for_sea_state(hs: float, tp: float, gamma: float = 3.3, heading_deg: float = 180.0,
                              speed: float = 0.0, pedestal=(0.0, 0.0, 0.0), duration: float = 600.0,
                              dt: float = 0.1, seed: int = 0, vessel=None, n_components: int = 300) -> BaseMotion:
    """A seeded irregular-sea realisation (JONSWAP) of the crane base frame at the pedestal, as a
    `BaseMotion` over [0, duration] sampled every dt (the base frame: body axes translated to P;
    earth frame: the steadily translating O(x, y, z) with its origin in the still water plane at the
    mean position of G). Same seed, same record, bit for bit."""
    pedestal = _check_point(pedestal)
    spectrum = _sea(hs, tp, gamma)
    v = resolve_vessel(vessel, speed, heading_deg, spectrum.omega[-1])
    r = realise(spectrum, v.rao, heading_deg, duration, dt, seed, n_components=n_components, speed=speed)
    return base_motion(r, pedestal, zg=v.zg,
                       source=f"sea Hs {hs:g} m Tp {tp:g} s gamma {gamma:g} mu {heading_deg:g} deg seed {seed}")


@dataclass(frozen=True)
class MotionEnvelope:
    """Extremes of the crane base motion over an exposure, in base axes (x fwd, y port, z up), each at a
    stated non-exceedance probability (`extreme_value`): together, the envelope's `box` channels stay
    within their extremes over the whole exposure with probability at least ``probability`` (each at
    ``channel_probability`` = 1 - (1 - probability) / len(box), the union bound).

    ``linear_acceleration`` (3,) m/s^2 of the pedestal point (kinematic), ``specific_force`` (3,)
    m/s^2 the dynamic part of what a body fixed to the base feels (acceleration minus gravity, the
    tilt's gravity component included: x: a_x - g theta, y: a_y + g phi, z: a_z), ``angular_acceleration``
    (3,) rad/s^2, ``angular_velocity`` (3,) rad/s; ``roll``, ``pitch`` rad; ``tilt`` rad the bound
    sqrt(roll^2 + pitch^2); ``vertical_displacement`` m, ``vertical_velocity`` m/s; ``cycles`` the
    exposure over the vertical acceleration's T2; ``significant`` the 2 sqrt(m0) values and ``t2`` the
    zero-up-crossing periods (eq. 6.84) behind each figure."""

    duration_s: float
    linear_acceleration: np.ndarray
    specific_force: np.ndarray
    angular_acceleration: np.ndarray
    angular_velocity: np.ndarray
    roll: float
    pitch: float
    tilt: float
    vertical_displacement: float
    vertical_velocity: float
    cycles: float
    significant: dict
    probability: float = 0.99
    channel_probability: float = 0.99
    t2: dict = dataclasses.field(default_factory=dict)
    box: tuple = ()

    def to_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else (list(v) if isinstance(v, tuple) else v))
                for k, v in dataclasses.asdict(self).items()}


# the channels the planners' box is made of (toppra: specific force, angular acceleration and velocity;
# roll and pitch for the second-order drop of the vertical gravity component)
BOX_CHANNELS = ("fx", "fy", "fz", "alpha_x", "alpha_y", "alpha_z", "wx", "wy", "wz", "roll", "pitch")


def exceedance_probability(x, sigma, t2, exposure: float):
    """Upper bound on P(max over [0, T] of |x(t)| > X) for a zero-mean Gaussian response of standard deviation
    sigma = sqrt(m0): 2 Phi_c(X / sigma) + 2 (T / T2) exp(-X^2 / (2 m0)), the start of the window (Gaussian)
    and the expected number of crossings of +-X, T / T2 of each sign with a zero-up-crossing period T2
    (eq. 6.84) and the Rayleigh tail exp(-X^2 / 2 m0) of the peaks (Journee & Massie 6.3.7); the Rayleigh
    distribution of N = T / T2 peaks, 1 - (1 - exp(-X^2/2 m0))^N, has the same leading term."""
    from scipy.special import erfc

    u = np.asarray(x, dtype=float) / np.asarray(sigma, dtype=float)
    return erfc(u / np.sqrt(2.0)) + 2.0 * (exposure / np.asarray(t2, dtype=float)) * np.exp(-0.5 * u ** 2)


def extreme_value(significant: float, t2: float, exposure: float, probability: float) -> float:
    """The level X that |x(t)| stays below over an exposure T with at least the given probability
    (`exceedance_probability` solved for X; scipy's brentq), from its significant amplitude 2 sqrt(m0)
    (eq. 6.82) and zero-up-crossing period T2."""
    from scipy.optimize import brentq

    sigma = float(significant) / 2.0
    if not sigma > 0:
        return 0.0
    q = 1.0 - float(probability)
    t2 = float(t2) if np.isfinite(t2) and t2 > 0 else float(exposure)
    return sigma * brentq(lambda u: float(exceedance_probability(u, 1.0, t2, exposure)) - q, 0.0, 40.0,
                          xtol=1e-12, rtol=1e-12)


def check_probability(probability: float, source: str | None = None, key: str = "probability") -> float:
    """A non-exceedance probability within 0.5 .. 0.999999."""
    if isinstance(probability, bool) or not isinstance(probability, (int, float)) or \
            not (0.5 <= float(probability) <= 0.999999):
        raise LiftplanError(f"probability {probability!r}", file=source, key=key, valid="0.5 .. 0.999999")
    return float(probability)


def vessel_transfer(spectrum, heading_deg: float, speed: float, vessel):
    """The vessel (`resolve_vessel`), its RAOs (n, 6) on the sea's frequencies at one wave direction (the
    table's coverage of the sea warned about once) and the frequencies of encounter (eq. 6.7)."""
    v = resolve_vessel(vessel, speed, heading_deg, spectrum.omega[-1])
    v.rao.frequency_coverage(spectrum)
    H = v.rao.interpolate(spectrum.omega, [heading_deg])[:, 0, :]
    return v, H, encounter_frequency(spectrum.omega, heading_deg, speed)


def envelope_channels(hs: float, tp: float, gamma: float = 3.3, heading_deg: float = 180.0, speed: float = 0.0,
                      pedestal=(0.0, 0.0, 0.0), vessel=None, g: float = STANDARD_GRAVITY) -> tuple[dict, dict]:
    """Significant amplitudes 2 sqrt(m0) and zero-up-crossing periods T2 (eqs. 6.80-6.84) of every channel
    of the crane base motion (to first order, eqs. 6.11, 6.14)."""
    pedestal = _check_point(pedestal)
    spectrum = _sea(hs, tp, gamma)
    _, H, we = vessel_transfer(spectrum, heading_deg, speed, vessel)
    omega = spectrum.omega
    channels = pedestal_channels(H, we, pedestal, g)
    sig, t2 = {}, {}
    wabs = np.abs(we)
    for name, h in channels.items():
        p = np.abs(h) ** 2 * spectrum.density
        m0 = _trapezoid(p, omega)
        m2 = _trapezoid(p * wabs ** 2, omega)
        sig[name] = float(2.0 * np.sqrt(m0))
        t2[name] = float(2.0 * np.pi * np.sqrt(m0 / m2)) if m2 > 0 else float("inf")
    return sig, t2


def design_envelope(hs: float, tp: float, gamma: float = 3.3, heading_deg: float = 180.0, speed: float = 0.0,
                    pedestal=(0.0, 0.0, 0.0), duration: float = 3 * 3600.0, vessel=None,
                    g: float = STANDARD_GRAVITY, probability: float = 0.99) -> MotionEnvelope:
    """Design envelope of the crane base motion for a sea state, an exposure ``duration`` (s) and a
    non-exceedance probability of the whole box (`MotionEnvelope`)."""
    if not np.isfinite(duration) or duration <= 0:
        raise LiftplanError(f"duration = {duration} must be positive", key="duration")
    probability = check_probability(probability)
    sig, t2 = envelope_channels(hs, tp, gamma, heading_deg, speed, pedestal, vessel, g)
    per_channel = 1.0 - (1.0 - probability) / len(BOX_CHANNELS)
    mx = {k: extreme_value(sig[k], t2[k], duration, per_channel) for k in sig}
    return MotionEnvelope(
        duration_s=float(duration),
        linear_acceleration=np.array([mx["ax"], mx["ay"], mx["az"]]),
        specific_force=np.array([mx["fx"], mx["fy"], mx["fz"]]),
        angular_acceleration=np.array([mx["alpha_x"], mx["alpha_y"], mx["alpha_z"]]),
        angular_velocity=np.array([mx["wx"], mx["wy"], mx["wz"]]),
        roll=mx["roll"], pitch=mx["pitch"], tilt=float(np.hypot(mx["roll"], mx["pitch"])),
        vertical_displacement=mx["z"], vertical_velocity=mx["vz"],
        cycles=float(duration / t2["az"]), significant=sig, probability=probability,
        channel_probability=per_channel, t2=t2, box=BOX_CHANNELS)
