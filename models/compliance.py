"""The oil column's compliance along a trajectory (issue 22): each cylinder a single-DOF spring and mass along
its transmission, driven by the rigid rod force the dynamics give.

The model. The valve feeds the oil the planned rod motion x_c(t) = l(q(t)) asks for; the oil column, a spring of
stiffness k (`models.limits.oil_stiffness`), passes it to the mass m the cylinder moves (`moved_mass`, m =
M_jj / J_l^2); the rest of the crane's load along the rod, F_ext, is as the rigid dynamics have it, so the rigid
rod force is F_r = m x_c'' + F_ext. With y the length the load sees and u = x_c' - y' the oil's rate of
compression, the rod force F obeys

    F' = k u,    m u' = F_r - F,    hence F'' + w^2 F = w^2 F_r,   w = 2 pi f (`natural_frequency`):

an undamped oscillator driven by the rigid force. A step of F_r overshoots by the step (peak twice the step); a
ramp of length Tr leaves an oscillation of amplitude |sin(pi f Tr) / (pi f Tr)| times its change. Undamped:
the valve's and the seals' damping only lower the peaks, so these are upper bounds.

The solution (`column_response`) is exact for what a plan gives: the rigid force linear between samples (a
plan's steps, both sides of an acceleration jump at one time, are steps) with k and m held at the mean of each
interval's two samples (they follow the slow stroke and pose). On each interval the particular solution is F_r
itself and the rest a rotation, H = F - F_r, G = sqrt(k m) (u - F_r' / k):
    (H, G)(t + h) = [[cos w h, sin w h], [-sin w h, cos w h]] (H, G)(t);
F and u are continuous from one interval to the next. The extremes between samples are found in closed form
(the stationary points of F_r + R cos(w tau - phi) on each interval), so a peak between samples is not missed.
Before the trajectory the column holds `initial_force` at rest; after it, the rigid force stays at
`final_force` and the column rings on (its extremes F_final +- R are part of the peaks).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .limits import natural_frequency

TWO_PI = 2 * math.pi


def joint_inertias(crane, q, data=None) -> np.ndarray:
    """The mass matrix's diagonal M_jj (N, n) at configurations q (N, n): the diagonal of
    `models.dynamics.mass_matrix`, Pinocchio's crba, which fills the upper triangle and the diagonal (read here
    without the symmetrised copy of each state's matrix; the tests hold the two equal)."""
    Q = np.atleast_2d(np.asarray(q, float))
    work = (data if data is not None else crane.default_data()).pin
    model, out = crane.model, np.empty_like(Q)
    for i in range(Q.shape[0]):
        out[i] = np.diagonal(pin.crba(model, work, Q[i]))
    return out


@dataclass(frozen=True)
class ColumnResponse:
    """The compliant rod force of m cylinders along N samples: `force` (N, m) at the samples; per cylinder its
    largest and smallest value (`force_max`, `force_min`, (m,)) and when (`t_max`, `t_min`), between samples
    and in the ring-out after the trajectory too; the oscillation's amplitude left at the end (`residual`, (m,))."""

    force: np.ndarray
    force_max: np.ndarray
    force_min: np.ndarray
    t_max: np.ndarray
    t_min: np.ndarray
    residual: np.ndarray


def _interval_extremes(t0, h, w, F0, slope, H0, G0):
    """Largest and smallest F0 + s tau + H0 (cos w tau - 1) + G0 sin w tau ... on tau in [0, h] (arrays of one
    shape): the ends and the stationary points, sin(w tau - phi) = s / (R w) (module docstring)."""
    R = np.hypot(H0, G0)
    phi = np.arctan2(G0, H0)
    base = F0 - H0                       # F_r at the interval's start
    wh = w * h
    end = base + slope * h + H0 * np.cos(wh) + G0 * np.sin(wh)
    hi, lo = np.maximum(F0, end), np.minimum(F0, end)
    t_hi, t_lo = np.where(F0 >= end, t0, t0 + h), np.where(F0 <= end, t0, t0 + h)
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = slope / (R * w)
        ok = (np.abs(rho) <= 1) & (R > 0) & (h > 0)
        arc = np.arcsin(np.clip(rho, -1, 1))
        top = R * np.sqrt(np.maximum(1 - rho * rho, 0))
        for family, sign in ((phi + arc, 1.0), (phi + np.pi - arc, -1.0)):
            first = np.mod(family, TWO_PI)
            last = first + TWO_PI * np.floor(np.maximum(wh - first, 0) / TWO_PI)
            # a maximum: the latest one where F_r rises, the earliest where it falls; a minimum the other way
            theta = np.where((slope >= 0) == (sign > 0), last, first)
            valid = ok & (first <= wh)
            value = base + slope * theta / w + sign * top
            tau = t0 + theta / w
            if sign > 0:
                better = valid & (value > hi)
                hi, t_hi = np.where(better, value, hi), np.where(better, tau, t_hi)
            else:
                better = valid & (value < lo)
                lo, t_lo = np.where(better, value, lo), np.where(better, tau, t_lo)
    return hi, lo, t_hi, t_lo


def column_response(t, rigid_force, stiffness, mass, initial_force=None, final_force=None) -> ColumnResponse:
    """The compliant rod force along a trajectory (module docstring): t (N,), rigid force, stiffness and moved
    mass (N, m) at the samples; initial_force (m,) the force the column holds at rest before t[0] (None: the
    first rigid force), final_force (m,) the rigid force held after t[-1] (None: the last one)."""
    t = np.asarray(t, float)
    Fr = np.atleast_2d(np.asarray(rigid_force, float))
    k, m = np.atleast_2d(np.asarray(stiffness, float)), np.atleast_2d(np.asarray(mass, float))
    N, n_cyl = Fr.shape
    F_start = Fr[0] if initial_force is None else np.asarray(initial_force, float)
    F_end = Fr[-1] if final_force is None else np.asarray(final_force, float)
    h = np.diff(t)[:, None] * np.ones((1, n_cyl))
    k_i, m_i = 0.5 * (k[:-1] + k[1:]), 0.5 * (m[:-1] + m[1:])
    w = TWO_PI * natural_frequency(k_i, m_i)
    Z = np.sqrt(k_i * m_i)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where(h > 0, np.diff(Fr, axis=0) / h, 0.0)
    Fa, Fb = Fr[:-1], Fr[:-1] + slope * h          # the linear force's ends (a step's interval: no change)
    c, s = np.cos(w * h), np.sin(w * h)
    creep = slope / k_i                              # the particular solution's compression rate F_r' / k
    F = np.empty((N, n_cyl))
    H0, G0 = np.empty((max(N - 1, 0), n_cyl)), np.empty((max(N - 1, 0), n_cyl))
    u_end = np.zeros(n_cyl)
    for j in range(n_cyl):                           # the one sequential part: a rotation per interval
        f, u = float(F_start[j]), 0.0
        Fj, Hj, Gj = [f], [], []
        for fa, fb, cc, ss, z, cr in zip(Fa[:, j].tolist(), Fb[:, j].tolist(), c[:, j].tolist(), s[:, j].tolist(),
                                         Z[:, j].tolist(), creep[:, j].tolist()):
            hh, gg = f - fa, z * (u - cr)
            Hj.append(hh)
            Gj.append(gg)
            f = fb + hh * cc + gg * ss
            u = cr + (gg * cc - hh * ss) / z
            Fj.append(f)
        F[:, j] = Fj
        if N > 1:
            H0[:, j], G0[:, j] = Hj, Gj
        u_end[j] = u
    if N > 1:
        hi, lo, t_hi, t_lo = _interval_extremes(t[:-1, None] + 0 * h, h, w, F[:-1], slope, H0, G0)
        k_max, k_min = np.argmax(hi, axis=0), np.argmin(lo, axis=0)
        cols = np.arange(n_cyl)
        force_max, force_min = hi[k_max, cols], lo[k_min, cols]
        t_max, t_min = t_hi[k_max, cols], t_lo[k_min, cols]
    else:
        force_max = force_min = F[0].copy()
        t_max = t_min = np.full(n_cyl, t[0])
    # the ring-out after the end: F_end + R cos(w tau - phi), undamped
    w_end = TWO_PI * natural_frequency(k[-1], m[-1])
    H_end, G_end = F[-1] - F_end, np.sqrt(k[-1] * m[-1]) * u_end
    R = np.hypot(H_end, G_end)
    phi = np.arctan2(G_end, H_end)
    ring_hi, ring_lo = F_end + R, F_end - R
    t_ring_hi = t[-1] + np.mod(phi, TWO_PI) / w_end
    t_ring_lo = t[-1] + np.mod(phi + np.pi, TWO_PI) / w_end
    force_max, t_max = np.where(ring_hi > force_max, ring_hi, force_max), np.where(ring_hi > force_max, t_ring_hi, t_max)
    force_min, t_min = np.where(ring_lo < force_min, ring_lo, force_min), np.where(ring_lo < force_min, t_ring_lo, t_min)
    return ColumnResponse(F, force_max, force_min, t_max, t_min, R)
