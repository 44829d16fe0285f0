"""Analytic box barge: hydrostatics, added mass and damping estimates, Froude-Krylov excitation and
RAOs of uncoupled single mass-spring systems (Journee & Massie sections 6.3.2-6.3.5).

The barge is a rectangular box of length L, beam B and draft T, with its centre of gravity G on the
centre line, midships, KG above the keel. Body axes at G: x forward, y to port, z up (6.2.1).

What is modelled and how (each estimate is a documented approximation, not a fit):

* restoring: c_zz = rho g A_wl, c_phiphi = rho g nabla GM, c_thetatheta = rho g nabla GM_L
  (Journee & Massie 6.3.2, "Restoring Spring Terms"), GM = KB + BM - KG, BM = B^2/(12 T),
  BM_L = L^2/(12 T);
* excitation: the Froude-Krylov force and moments of the undisturbed incident wave pressure
  p = rho g zeta_a e^{kz} e^{-ik(x cos mu + y sin mu)} integrated in closed form over the bottom,
  sides and ends of the box (the "without diffraction" case of Fig. 6.14/6.15). Their long-wave
  limits are exact: heave -> c_zz, roll -> c_phiphi k sin(mu), pitch -> c_thetatheta k cos(mu),
  so heave -> 1 and roll/pitch -> the wave slope at low frequency;
* added mass (frequency independent): heave, half the added mass of a flat rectangular plate L x B
  in infinite fluid (the free surface as a plane of antisymmetry, high-frequency limit), with the
  plate coefficient C_A(L/B) of DNV-RP-C205 table A-2; pitch, strip theory over the same plate,
  a55 = int x^2 a33'(x) dx = a33 L^2 / 12, times the ratio of the 3-D reduction factors of rotation and
  translation (Lewis's J factors; `pitch_end_correction`: the flow escapes round the ends of a pitching
  plate more than of a heaving one); roll about G, the bottom as a 2-D plate rotating about its centre,
  rho pi B^4 / 256 per metre, plus the two sides moving sideways as the halves of a vertical plate
  of span 2T (rho pi T^2 / 2 per metre, low-frequency rigid-lid limit) at the lever T/2 + zG;
* diffraction: for heave and pitch the long-wave approximation of the heaving cylinder,
  F = (c - a omega^2 + i b omega) zeta* with zeta* = F_FK / c (Journee & Massie eqs. 6.66-6.68);
* potential damping from the wave excitation by the Haskind relation (deep water, 3-D):
  b_jj = omega k / (4 pi rho g^2) int_0^{2 pi} |F_j(mu)|^2 d mu;
* viscous roll damping: a fraction of critical (sharp bilges shed eddies) and optionally a
  quadratic term linearised by equal energy dissipation (Journee & Massie eqs. 6.34-6.36);
* heave, roll and pitch: single mass-spring systems (eqs. 6.25-6.28), responding at the frequency
  of encounter, z_a/zeta_a = F_a / (c - (m + a) omega_e^2 + i b omega_e) with the phase of
  eqs. 6.68, 6.75-6.77 (leads, Journee & Massie convention);
* surge, sway and yaw: no restoring; the Froude-Krylov load on the free-floating body's own
  mass/inertia (the long-wave limit in which the added-mass force and the diffraction force
  cancel), so surge -> -i cos(mu) (the horizontal orbit of the water particles) at low frequency.

Coupling between the modes (chapter 8) is ignored.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import SEA_WATER_DENSITY, STANDARD_GRAVITY
from ..errors import LiftplanError
from .rao import RAOTable, encounter_frequency, wave_number


def plate_added_mass_coefficient(aspect: float) -> float:
    """C_A of a flat rectangular plate moving normal to itself in infinite fluid,
    added mass = C_A rho pi/4 a^2 b (a the short side, b the long one, aspect = b/a >= 1);
    DNV-RP-C205 (2010) table A-2, interpolated linearly; infinite aspect -> 1 (the 2-D strip)."""
    ratios = np.array([1.0, 1.25, 1.5, 1.59, 2.0, 2.5, 3.0, 4.0, 5.0, 6.25, 8.0, 10.0, 1e9])
    ca = np.array([0.579, 0.642, 0.690, 0.704, 0.757, 0.801, 0.830, 0.871, 0.897, 0.917, 0.934, 0.947, 1.0])
    return float(np.interp(max(aspect, 1.0), ratios, ca))


def _ellipsoid_coefficients(a: float, b: float, c: float) -> tuple[float, float, float]:
    """Lamb's alpha0, beta0, gamma0 of an ellipsoid with semi-axes a, b, c (Hydrodynamics section 114):
    abc int_0^inf d lambda / ((a^2 + lambda) Delta) etc., as Carlson's R_D (scipy.special.elliprd)."""
    from scipy.special import elliprd

    abc = a * b * c
    return (2.0 / 3.0 * abc * float(elliprd(b * b, c * c, a * a)), 2.0 / 3.0 * abc * float(elliprd(a * a, c * c, b * b)),
            2.0 / 3.0 * abc * float(elliprd(a * a, b * b, c * c)))


def pitch_end_correction(aspect: float) -> float:
    """J_rotation / J_translation of a flat elliptic plate of axes ratio ``aspect`` = L / B >= 1: the exact
    (potential-flow) added inertia over its strip-theory value, rotating about its short axis, divided by
    the same ratio translating normal to itself. From Lamb's ellipsoid added masses (translation along z,
    k = gamma0 / (2 - gamma0); rotation about y, (4 pi/15) abc (a^2 - c^2)^2 (gamma0 - alpha0) /
    (2 (a^2 - c^2) + (a^2 + c^2)(alpha0 - gamma0))) in the thin limit c = 1e-6 a; strip values
    (4/3) pi a b^2 and (4/15) pi a^3 b^2. A circular plate gives (16/45) / (4 pi / 15) over 2/pi = 2/3."""
    r = max(float(aspect), 1.0)
    a, b, c = r, 1.0, 1e-6 * r
    alpha0, _, gamma0 = _ellipsoid_coefficients(a, b, c)
    volume = 4.0 / 3.0 * np.pi * a * b * c
    translation = gamma0 / (2.0 - gamma0) * volume / (4.0 / 3.0 * np.pi * a * b * b)
    rotation = (4.0 * np.pi / 15.0 * a * b * c * (a * a - c * c) ** 2 * (gamma0 - alpha0)
                / (2.0 * (a * a - c * c) + (a * a + c * c) * (alpha0 - gamma0))) / (4.0 / 15.0 * np.pi * a ** 3 * b * b)
    return rotation / translation


def equivalent_linear_damping(b1: float, b2: float, b3: float, omega: float, amplitude: float) -> float:
    """Equivalent linear damping of M = b1 v + b2 |v| v + b3 v^3 for a harmonic motion of amplitude
    ``amplitude`` and frequency ``omega``: b_eq = b1 + 8/(3 pi) omega a b2 + 3/4 omega^2 a^2 b3
    (Journee & Massie eqs. 6.35-6.36)."""
    return b1 + 8.0 / (3.0 * np.pi) * omega * amplitude * b2 + 0.75 * omega ** 2 * amplitude ** 2 * b3


def _sinc_integral(a, length):
    """I(a) = int_{-l/2}^{l/2} exp(-i a x) dx = l sinc(a l / 2) (real)."""
    return length * np.sinc(a * length / (2.0 * np.pi))


def _first_moment_integral(a, length):
    """J(a) = int_{-l/2}^{l/2} x exp(-i a x) dx = 2i [(l/2) cos(al/2)/a - sin(al/2)/a^2] (imaginary);
    series -i a l^3/12 (1 - (al)^2/40) for small a l."""
    a = np.asarray(a, dtype=float)
    u = a * length / 2.0
    small = np.abs(u) < 1e-3
    safe = np.where(small, 1.0, a)
    exact = 2j * ((length / 2.0) * np.cos(safe * length / 2.0) / safe - np.sin(safe * length / 2.0) / safe ** 2)
    series = -1j * a * length ** 3 / 12.0 * (1.0 - (a * length) ** 2 / 40.0)
    return np.where(small, series, exact)


@dataclass(frozen=True)
class BoxBarge:
    """A box barge (all SI). ``kg``: height of G above the keel; ``r_xx``, ``r_yy``, ``r_zz``: radii of
    gyration about G; ``roll_damping_ratio``: viscous roll damping as a fraction of critical, added to
    the potential damping; ``roll_quadratic_damping`` b2 (N m s^2/rad^2) with ``roll_amplitude``
    (rad), the amplitude it is linearised at (eq. 6.36); ``speed`` forward speed (m/s)."""

    length: float = 80.0
    beam: float = 18.0
    draft: float = 5.0
    kg: float = 6.0
    r_xx: float = 0.38 * 18.0
    r_yy: float = 0.26 * 80.0
    r_zz: float = 0.27 * 80.0
    roll_damping_ratio: float = 0.05
    roll_quadratic_damping: float = 0.0
    roll_amplitude: float = 0.05
    speed: float = 0.0
    rho: float = SEA_WATER_DENSITY
    g: float = STANDARD_GRAVITY
    name: str = "default box barge 80 x 18 x 5 m"

    def __post_init__(self):
        for key in ("length", "beam", "draft", "kg", "r_xx", "r_yy", "r_zz", "rho", "g"):
            v = getattr(self, key)
            if not np.isfinite(v) or v <= 0:
                raise LiftplanError(f"{key} = {v} must be a positive finite number", file=self.name, key=key)
        for key in ("roll_damping_ratio", "roll_quadratic_damping", "roll_amplitude", "speed"):
            v = getattr(self, key)
            if not np.isfinite(v) or v < 0:
                raise LiftplanError(f"{key} = {v} must be finite and not negative", file=self.name, key=key)
        if self.gm <= 0:
            raise LiftplanError(f"GM = {self.gm:.3f} m: the barge is unstable (KG too high)", file=self.name,
                                key="kg", valid=f"kg < {self.draft / 2 + self.beam ** 2 / (12 * self.draft):.3f} m")

    # --- hydrostatics ------------------------------------------------------------------------
    @property
    def volume(self) -> float:
        return self.length * self.beam * self.draft

    @property
    def mass(self) -> float:
        return self.rho * self.volume

    @property
    def waterplane_area(self) -> float:
        return self.length * self.beam

    @property
    def zg(self) -> float:
        """Height of G above the still waterline (m)."""
        return self.kg - self.draft

    @property
    def gm(self) -> float:
        return self.draft / 2.0 + self.beam ** 2 / (12.0 * self.draft) - self.kg

    @property
    def gm_l(self) -> float:
        return self.draft / 2.0 + self.length ** 2 / (12.0 * self.draft) - self.kg

    @property
    def inertia(self) -> np.ndarray:
        """Rigid-body mass and inertia (6,) : m, m, m, m r_xx^2, m r_yy^2, m r_zz^2."""
        m = self.mass
        return np.array([m, m, m, m * self.r_xx ** 2, m * self.r_yy ** 2, m * self.r_zz ** 2])

    @property
    def restoring(self) -> np.ndarray:
        """Diagonal restoring (6,): c_zz = rho g A_wl, c_phiphi = rho g nabla GM, c_thetatheta = rho g nabla GM_L
        (Journee & Massie 6.3.2)."""
        rg = self.rho * self.g
        return np.array([0.0, 0.0, rg * self.waterplane_area, rg * self.volume * self.gm,
                         rg * self.volume * self.gm_l, 0.0])

    @property
    def added_mass(self) -> np.ndarray:
        """Frequency-independent added mass estimates (6,) for heave, roll, pitch (see the module
        docstring); zero for surge, sway and yaw, where the model needs none."""
        L, B, T, rho = self.length, self.beam, self.draft, self.rho
        a, b = min(L, B), max(L, B)
        a33 = 0.5 * plate_added_mass_coefficient(b / a) * rho * np.pi / 4.0 * a ** 2 * b
        a55 = a33 * L ** 2 / 12.0 * pitch_end_correction(max(L, B) / min(L, B))
        lever = T / 2.0 + self.zg
        a44 = L * (rho * np.pi * B ** 4 / 256.0 + rho * np.pi * T ** 2 / 2.0 * lever ** 2)
        return np.array([0.0, 0.0, a33, a44, a55, 0.0])

    def natural_periods(self) -> dict:
        """Undamped natural periods T0 = 2 pi sqrt((m + a)/c) of heave, roll, pitch (eq. 6.38b), s."""
        m, a, c = self.inertia, self.added_mass, self.restoring
        return {dof: float(2.0 * np.pi * np.sqrt((m[j] + a[j]) / c[j])) for j, dof in ((2, "heave"), (3, "roll"),
                                                                                          (4, "pitch"))}

    # --- excitation --------------------------------------------------------------------------
    def froude_krylov(self, omega, heading_deg) -> np.ndarray:
        """Froude-Krylov forces and moments about G per metre wave amplitude, complex leads,
        shape (len(omega), len(heading), 6), deep water. The incident pressure
        rho g e^{kz} e^{-ik(x cos mu + y sin mu)} (the wave of eq. 6.8 at t = 0) is integrated in closed
        form over the bottom (z = -T), the ends (x = +-L/2) and the sides (y = +-B/2)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        mu = np.deg2rad(np.atleast_1d(np.asarray(heading_deg, dtype=float)))
        L, B, T, rg, zg = self.length, self.beam, self.draft, self.rho * self.g, self.zg
        k = wave_number(omega, g=self.g)[:, None]
        a = k * np.cos(mu)[None, :]
        b = k * np.sin(mu)[None, :]
        Ix, Iy = _sinc_integral(a, L), _sinc_integral(b, B)
        Jx, Jy = _first_moment_integral(a, L), _first_moment_integral(b, B)
        # depth integrals over -T..0 of e^{kz} and (z - zg) e^{kz}, 16-point Gauss-Legendre (smooth integrand)
        xg, wg = np.polynomial.legendre.leggauss(16)
        z = -T / 2.0 * (1.0 - xg)
        ez = np.exp(k[..., None] * z)          # (n_omega, 1, 16)
        Z0 = (T / 2.0) * np.sum(wg * ez, axis=-1)
        Zg = (T / 2.0) * np.sum(wg * (z - zg) * ez, axis=-1)
        eb = np.exp(-k * T)
        sa, sb = 2j * np.sin(a * L / 2.0), 2j * np.sin(b * B / 2.0)
        F = np.empty(a.shape + (6,), dtype=complex)
        F[..., 0] = rg * Iy * Z0 * sa
        F[..., 1] = rg * Ix * Z0 * sb
        F[..., 2] = rg * eb * Ix * Iy
        F[..., 3] = rg * eb * Ix * Jy - rg * Ix * Zg * sb
        F[..., 4] = -rg * eb * Jx * Iy + rg * Iy * Zg * sa
        F[..., 5] = 2j * rg * Z0 * (Jx * np.sin(b * B / 2.0) - Jy * np.sin(a * L / 2.0))
        return F

    def _haskind(self, omega, F) -> np.ndarray:
        """Haskind relation (deep water, 3-D): b_jj = omega k / (4 pi rho g^2) int_0^{2 pi} |F_j(mu)|^2 d mu,
        F (len(omega), n_mu, 6) sampled on a uniform closed heading grid."""
        k = wave_number(omega, g=self.g)
        integral = 2.0 * np.pi * np.mean(np.abs(F[:, :-1]) ** 2, axis=1)
        return (omega * k / (4.0 * np.pi * self.rho * self.g ** 2))[:, None] * integral

    def _diffraction_factor(self, omega, b) -> np.ndarray:
        """Factor (len(omega), 6) turning the Froude-Krylov load into the wave load in the long-wave
        approximation of the heaving cylinder, F = (c - a omega^2 + i b omega) zeta* with
        zeta* = F_FK / c (Journee & Massie eqs. 6.66-6.68: the diffraction part is the added mass times
        the fluid acceleration plus the damping times the fluid velocity). Applied to heave and pitch;
        1 for the other modes."""
        omega = np.asarray(omega, dtype=float)
        a, c = self.added_mass, self.restoring
        f = np.ones((omega.size, 6), dtype=complex)
        for j in (2, 4):
            f[:, j] = 1.0 - a[j] * omega ** 2 / c[j] + 1j * b[:, j] * omega / c[j]
        return f

    def potential_damping(self, omega) -> np.ndarray:
        """Potential (wave radiation) damping (len(omega), 6) from the wave excitation by the Haskind
        relation; for heave and pitch the excitation includes the diffraction factor, which itself
        holds the damping, so b = b_FK |1 - a w^2/c + i b w/c|^2 is solved by fixed-point iteration
        (a contraction: b w / c << 1)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        mu = np.linspace(0.0, 360.0, 73)
        b_fk = self._haskind(omega, self.froude_krylov(omega, mu))
        b = b_fk.copy()
        for _ in range(30):
            b = b_fk * np.abs(self._diffraction_factor(omega, b)) ** 2
        return b

    def excitation(self, omega, heading_deg, omega_e=None) -> np.ndarray:
        """Wave loads (len(omega), len(heading), 6) per metre wave amplitude about G: Froude-Krylov,
        with the diffraction factor of eqs. 6.66-6.68 for heave and pitch, evaluated at the
        frequency of encounter ``omega_e`` (len(omega), len(heading)) (default: omega)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        heading = np.atleast_1d(np.asarray(heading_deg, dtype=float))
        F = self.froude_krylov(omega, heading)
        we = np.broadcast_to(omega[:, None], F.shape[:2]) if omega_e is None else np.asarray(omega_e)
        wabs = np.maximum(np.abs(we).ravel(), 1e-3)
        b = self.potential_damping(wabs)
        f = self._diffraction_factor(wabs, b).reshape(F.shape)
        return F * f

    def damping(self, omega) -> np.ndarray:
        """Linear damping (len(omega), 6): potential damping plus, for roll, the viscous part as a
        fraction of critical 2 zeta sqrt((I + a) c) and the quadratic term linearised at
        ``roll_amplitude`` (eq. 6.36)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        b = self.potential_damping(omega)
        m, a, c = self.inertia, self.added_mass, self.restoring
        b[:, 3] += 2.0 * self.roll_damping_ratio * np.sqrt((m[3] + a[3]) * c[3])
        if self.roll_quadratic_damping > 0:
            b[:, 3] += equivalent_linear_damping(0.0, self.roll_quadratic_damping, 0.0, omega, self.roll_amplitude)
        return b

    # --- response ----------------------------------------------------------------------------
    def rao(self, omega, heading_deg) -> np.ndarray:
        """Complex RAOs (len(omega), len(heading), 6), leads relative to the wave elevation at G,
        per metre wave amplitude: heave, roll, pitch as single mass-spring systems at the frequency
        of encounter (Journee & Massie eqs. 6.25-6.28, 6.68, 6.75-6.77); surge, sway, yaw free."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        heading = np.atleast_1d(np.asarray(heading_deg, dtype=float))
        if np.any(~np.isfinite(omega)) or np.any(omega <= 0):
            raise LiftplanError("frequencies must be positive and finite", file=self.name, key="omega")
        we = encounter_frequency(omega[:, None], heading[None, :], self.speed, g=self.g)
        F = self.excitation(omega, heading, we)
        # hydrodynamic coefficients at the frequency of encounter (zero-speed values, as strip theory does)
        b = self.damping(np.maximum(np.abs(we).ravel(), 1e-3)).reshape(we.shape + (6,))
        m, a, c = self.inertia, self.added_mass, self.restoring
        w = we[..., None]
        denom = c - (m + a) * w ** 2 + 1j * b * w
        with np.errstate(divide="ignore", invalid="ignore"):
            H = F / denom
        return np.where(np.isfinite(H), H, 0.0)

    def rao_table(self, omega=None, heading_deg=None) -> RAOTable:
        """This barge's RAOs as a `RAOTable` (default: 0.05..3 rad/s, headings every 15 deg)."""
        omega = np.linspace(0.05, 3.0, 240) if omega is None else np.asarray(omega, dtype=float)
        heading = np.arange(0.0, 360.0, 15.0) if heading_deg is None else np.atleast_1d(heading_deg)
        periods = self.natural_periods()
        meta = {"vessel": self.name, "method": "analytic box barge (models.seakeeping.vessel.BoxBarge)",
                "zg_m": f"{self.zg:.6g}",
                **{f"natural_period_{k}_s": f"{v:.4f}" for k, v in periods.items()}}
        return RAOTable(omega, heading, self.rao(omega, heading), speed=self.speed, source=self.name, meta=meta)


def default_barge(speed: float = 0.0) -> BoxBarge:
    """The embedded default vessel: a box barge 80 x 18 x 5 m of supply-vessel size, displacement
    7380 t. KG = 6.0 m (deck cargo and the crane raise G above the deck-less box's centroid),
    GM = 1.90 m, GM_L = 103.2 m; radii of gyration r_xx = 0.38 B, r_yy = 0.26 L, r_zz = 0.27 L
    (usual values for barges); 5% of critical viscous roll damping."""
    return BoxBarge(speed=speed)
