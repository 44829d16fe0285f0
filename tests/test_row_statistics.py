"""The statistics of a load row's sea part (issue 20): the spectral formula (`models.seakeeping.row_statistics`,
`models.limits`' probabilistic rows) against brute force, realisations of the same sea run through the same
linear row.

* sigma and the zero up-crossing rate against one record of the sea through the exact 6-DOF kinematics of the
  pedestal (`SeaRecord.window`): within 2 %;
* the probability of exceeding a level within a fixed exposure (held, and moving with the state) against
  windows of independent seeds, the channels from the record's motions by the first-order pedestal
  kinematics written out here in the time domain (Journee & Massie eq. 6.14): within the binomial sampling
  error; 1200 windows by default, 10 200 with LIFTPLAN_SLOW=1 (which also compares the exact kinematics);
* the joint statistic (channels with their true phases) below the per-channel box the planners use today.
"""
from __future__ import annotations

import math
import os

import casadi as ca
import numpy as np
import pytest

from liftplan.models import limits as L
from liftplan.models.constants import STANDARD_GRAVITY as G
from liftplan.models.dynamics import inverse_dynamics
from liftplan.models.seakeeping.record import sea_record
from liftplan.models.seakeeping.report import design_envelope
from liftplan.models.seakeeping.row_statistics import (LOAD_CHANNELS, load_channel_spectrum, moment_matrices,
                                                      realised_channels)
from liftplan.planner.timing import BaseEnvelope, path_terms, rotation_terms, sea_reserve

SEA = dict(hs=4.0, tp=8.0, gamma=3.3, heading_deg=150.0, speed=0.0, pedestal=(20.0, 5.0, 8.0))
SLOW = os.environ.get("LIFTPLAN_SLOW") == "1"
DT = 0.05


def _record(seed):
    return sea_record(SEA["hs"], SEA["tp"], SEA["gamma"], SEA["heading_deg"], SEA["speed"], SEA["pedestal"], seed)


@pytest.fixture(scope="module")
def spectrum():
    return load_channel_spectrum(**SEA)


def _weights(crane, q, v, row_index):
    """(9,) a force row's weights gain dtau_j / dX_k at (q, v) (`limits.sea_row_weights`): the planners'
    sensitivities (path_terms) and the Coriolis terms of the base's angular velocity (rotation_terms at the
    joint velocities v)."""
    q, v = np.atleast_2d(q), np.atleast_2d(v)
    limits = crane.default_data().limits
    row = limits.rows[row_index]
    gain = limits.force_rows(q)[row_index][0]
    S = path_terms(crane)(q, np.zeros_like(q), np.zeros_like(q), tuple(range(6)))[3:]
    C = rotation_terms(crane)(q, v)[6:9]
    return L.sea_row_weights([row], [gain], S, C)[0][0], row


def _state(crane):
    q = np.array([0.4, 0.45, 1.1, 0.9, 0.7])
    v = np.array([0.05, 0.08, -0.1, 0.2, 0.1])
    return q, v


def _boom_push(crane):
    return [r.name for r in crane.default_data().limits.rows].index("boom_cylinder.force")


def linear_channels(record):
    """(M, 9) the load channels of a record to first order, in the time domain: P's acceleration from the
    motions' second derivatives by eq. 6.14, the specific force's dynamic part a_P + (-g theta, g phi, 0),
    the angular accelerations and velocities (independent of the frequency-domain transfer functions)."""
    r = record.realisation()
    xb, yb, zb = record.pedestal
    ddx, ddy, ddz, ddphi, ddth, ddpsi = r.accelerations.T
    a = np.stack([ddx - yb * ddpsi + zb * ddth, ddy + xb * ddpsi - zb * ddphi, ddz - xb * ddth + yb * ddphi], axis=1)
    phi, theta = r.motions[:, 3], r.motions[:, 4]
    f = a + np.stack([-G * theta, G * phi, 0 * phi], axis=1)
    return np.hstack([-f, r.accelerations[:, 3:], r.velocities[:, 3:]])


def test_channels_are_the_planners_sensitivities_order():
    assert LOAD_CHANNELS[:6] == ("gx", "gy", "gz", "alpha_x", "alpha_y", "alpha_z")


def test_sigma_and_upcrossing_rate_against_a_long_realisation(crane, spectrum):
    """One 30-minute record (exact kinematics, second-order terms included) through the same linear row:
    sigma and nu0 (from the realisation's own derivative, sqrt(var y' / var y) / 2 pi, and from counting
    its zero up-crossings over four records) within 2 %."""
    q, v = _state(crane)
    k = _boom_push(crane)
    w, _ = _weights(crane, q, v, k)
    assert np.all(np.abs(w[6:]) > 0)     # the Coriolis channels take part
    st = spectrum.row_statistics(w)
    counts, duration, ratios = 0, 0.0, []
    for seed in range(4):
        rec = _record(seed)
        y = realised_channels(rec.window(0.0, rec.grid[:-1])) @ w
        y = y - y.mean()
        if seed == 0:
            assert y.std() == pytest.approx(st["sigma"], rel=0.02)
            dy = np.gradient(y, DT)
            assert np.sqrt(np.var(dy) / np.var(y)) / (2 * math.pi) == pytest.approx(st["rate"], rel=0.02)
        counts += np.count_nonzero((y[:-1] < 0) & (y[1:] >= 0))
        duration += rec.period
    assert counts / duration == pytest.approx(st["rate"], rel=0.02)
    # the textbook's names: significant amplitude 2 sigma (eq. 6.82), T2 = 1 / nu0 (eq. 6.84)
    assert st["significant"] == pytest.approx(2 * st["sigma"])
    assert st["t2"] * st["rate"] == pytest.approx(1.0)


def test_weights_against_the_free_flyer_dynamics(crane, spectrum):
    """The row's sea part as Pinocchio's free-flyer RNEA gives it (the record's exact base motion, the crane held
    at (q, v) with a = 0; minus the same state on a level base at rest, gain times the joint's torque), over
    the record's 30-minute period: its sigma and zero up-crossing rate (sqrt(var y' / var y) / 2 pi) within 2 %
    of the spectral formula with the planners' weights. The mean it leaves (second-order terms) is below 2 % of sigma."""
    q, v = _state(crane)
    k = _boom_push(crane)
    w, row = _weights(crane, q, v, k)
    limits = crane.default_data().limits
    gain = float(np.ravel(limits.force_rows(q[None])[k][0])[0])
    rec = _record(1)
    times = rec.grid[:-1]
    base = rec.window(0.0, times)
    Q, V = np.tile(q, (times.size, 1)), np.tile(v, (times.size, 1))
    tau = inverse_dynamics(crane, Q, V, 0 * Q, base)[:, row.joint]
    level = inverse_dynamics(crane, q, v, 0 * q)[row.joint]
    y = gain * (tau - level)
    st = spectrum.row_statistics(w)
    assert abs(y.mean()) < 0.02 * st["sigma"]
    y = y - y.mean()
    assert y.std() == pytest.approx(st["sigma"], rel=0.02)
    assert np.sqrt(np.var(np.gradient(y, DT)) / np.var(y)) / (2 * math.pi) == pytest.approx(st["rate"], rel=0.02)


def test_response_spectrum_is_the_combined_transfer_function(crane, spectrum):
    """m0 of |sum_k w_k H_k|^2 S (eq. 6.80-6.81) is the quadratic form w^T M0 w of the moment matrices."""
    q, v = _state(crane)
    w, _ = _weights(crane, q, v, _boom_push(crane))
    m0 = np.trapezoid(spectrum.response_spectrum(w), spectrum.omega)
    m2 = np.trapezoid(spectrum.response_spectrum(w) * spectrum.omega_e ** 2, spectrum.omega)
    st = spectrum.row_statistics(w)
    assert st["variance"] == pytest.approx(m0, rel=1e-10)
    assert st["rate"] == pytest.approx(math.sqrt(m2 / m0) / (2 * math.pi), rel=1e-10)


def test_symbolic_rows_are_the_numeric_ones(crane, spectrum):
    """The CasADi path of every probabilistic row runs the same expressions as numpy."""
    q, v = _state(crane)
    w, _ = _weights(crane, q, v, _boom_push(crane))
    wd = 0.3 * w[::-1]
    x, xd = ca.SX.sym("w", 9), ca.SX.sym("wd", 9)
    var, cov, rv = L.sea_row_moments(x, xd, spectrum.m0, spectrum.m2, spectrum.cross, L.SYMBOLIC)
    f = ca.Function("f", [x, xd], [var, cov, rv, L.upcrossing_rate(var, rv, L.SYMBOLIC)])
    num = L.sea_row_moments(w, wd, spectrum.m0, spectrum.m2, spectrum.cross)
    out = [float(o) for o in f(w, wd)]
    assert out[:3] == pytest.approx(list(num), rel=1e-12)
    assert out[3] == pytest.approx(float(L.upcrossing_rate(num[0], num[2])), rel=1e-12)
    # the weights of a row from symbolic sensitivities
    limits = crane.default_data().limits
    k = _boom_push(crane)
    row = limits.rows[k]
    sens = [ca.SX.sym(f"s{i}", crane.nq) for i in range(9)]
    g = ca.SX.sym("g")
    wsym = ca.Function("w", [g] + sens, [L.sea_row_weights([row], [g], sens[:6], sens[6:], L.SYMBOLIC)[0]])
    values = np.random.default_rng(2).normal(size=(9, crane.nq))
    expect = L.sea_row_weights([row], [np.array([1.7])], [x[None] for x in values[:6]], [x[None] for x in values[6:]])
    assert wsym(1.7, *values).full().ravel() == pytest.approx(expect[0][0], rel=1e-14)
    assert np.ravel(expect[0][0]) == pytest.approx(1.7 * values[:, row.joint], rel=1e-14)
    n = 7
    t, b, bd, s2, c, r2 = (ca.SX.sym(name, n) for name in ("t", "b", "bd", "s2", "c", "r2"))
    P = ca.Function("P", [t, b, bd, s2, c, r2], [L.exceedance_probability(t, b, bd, s2, c, r2, L.SYMBOLIC)])
    rng = np.random.default_rng(1)
    args = [np.linspace(0, 3, n), 2.0 + rng.random(n), rng.normal(size=n), 1 + rng.random(n),
            0.1 * rng.normal(size=n), 0.5 + rng.random(n)]
    assert float(P(*args)) == pytest.approx(float(L.exceedance_probability(*args)), rel=1e-9)


def test_rice_formula_by_hand():
    """A level held kappa sigma above the mean in a stationary sea, written out: Phi_c(kappa) + T nu0
    exp(-kappa^2 / 2) (Journee & Massie 6.3.7's crossing rate, the start term of a Gaussian); and the moving
    level: lambda for b' != 0 integrated numerically against the closed form of E[(Y' - b')^+]."""
    from scipy.special import erfc
    from scipy.integrate import quad
    kappa, nu, T = 2.3, 0.14, 4.0
    expect = 0.5 * erfc(kappa / math.sqrt(2)) + T * nu * math.exp(-kappa ** 2 / 2)
    assert float(L.held_exceedance_probability(kappa, nu, T)) == pytest.approx(expect, rel=1e-12)
    times = np.linspace(0, T, 9)
    ones = np.ones(9)
    sigma, m2 = 3.0, (2 * math.pi * nu * 3.0) ** 2
    assert float(L.exceedance_probability(times, kappa * sigma * ones, 0 * ones, sigma ** 2 * ones, 0 * ones,
                                          m2 * ones)) == pytest.approx(expect, rel=1e-12)
    # moving level: p_Y(b) int_{b'}^inf (y' - b') p(y' | b) dy', with Cov(Y, Y') = c
    b, bd, s2, c, r2 = 2.0, -0.7, 1.3, 0.2, 0.9
    mu, var = c * b / s2, r2 - c ** 2 / s2
    pb = math.exp(-b ** 2 / (2 * s2)) / math.sqrt(2 * math.pi * s2)
    integral = quad(lambda y: (y - bd) * math.exp(-(y - mu) ** 2 / (2 * var)) / math.sqrt(2 * math.pi * var),
                    bd, np.inf)[0]
    assert float(L.crossing_intensity(b, bd, s2, c, r2)) == pytest.approx(pb * integral, rel=1e-9)
    assert L.reserve_factor(expect, nu, T) == pytest.approx(kappa, abs=1e-9)


def _windows(n_seeds, exposure, channels=linear_channels, spacing=30.0):
    """(W, n, 9) windows of `exposure` s every `spacing` s of records of seeds 0..n_seeds-1."""
    n = int(round(exposure / DT)) + 1
    out = []
    for seed in range(n_seeds):
        rec = _record(seed)
        X = channels(rec) if channels is linear_channels else realised_channels(rec.window(0.0, rec.grid[:-1]))
        starts = np.arange(0, X.shape[0] - n, int(round(spacing / DT)))
        out.append(X[starts[:, None] + np.arange(n)[None, :]])
    return np.concatenate(out), np.arange(n) * DT


def _exceedance_case(crane, spectrum, windows, times, kappa):
    """Formula and Monte Carlo for (a) the boom push row held at kappa sigma over the exposure and (b) a row
    whose weights and level move with the state (weights w(t) = w0 (1 + 0.4 t / T) + 0.5 (t / T) w1, w1 the
    column row's, the level falling from (kappa + 0.4) sigma0 to kappa sigma0)."""
    q, v = _state(crane)
    w0, _ = _weights(crane, q, v, _boom_push(crane))
    w1, _ = _weights(crane, q, v, 0)
    T = times[-1]
    st = spectrum.row_statistics(w0)
    sigma0 = float(st["sigma"])
    ones = np.ones_like(times)
    # (a) held
    level = kappa * sigma0
    p_held = float(L.exceedance_probability(times, level * ones, 0 * ones, st["variance"] * ones, 0 * ones,
                                            st["rate_variance"] * ones))
    y = windows @ w0
    mc_held = np.mean(np.any(y > level, axis=1))
    # (b) moving with the state
    s = times / T
    W = w0[None, :] * (1 + 0.4 * s)[:, None] + 0.5 * s[:, None] * w1[None, :]
    Wd = (0.4 * w0 + 0.5 * w1)[None, :] / T * ones[:, None]
    b = sigma0 * (kappa + 0.4 - 0.4 * s)
    bd = -0.4 * sigma0 / T * ones
    mv = spectrum.row_statistics(W, Wd)
    p_moving = float(L.exceedance_probability(times, b, bd, mv["variance"], mv["covariance"], mv["rate_variance"]))
    y = np.einsum("wni,ni->wn", windows, W)
    mc_moving = np.mean(np.any(y > b[None, :], axis=1))
    return (p_held, mc_held), (p_moving, mc_moving)


def _within_sampling_error(p, estimate, n, z=3.5):
    return abs(estimate - p) <= z * math.sqrt(p * (1 - p) / n)


def test_exceedance_probability_against_windows(crane, spectrum):
    """1200 windows of 1.5 s (20 seeds, a window every 30 s; the lift shorter than a quarter of a wave period),
    the level 1.5 sigma: the formula's probability within 3.5 binomial standard errors, held and moving; the
    up-crossings alone (no start term, half of the probability here) miss by more."""
    windows, times = _windows(20, 1.5)
    n = windows.shape[0]
    (p, mc), (pm, mcm) = _exceedance_case(crane, spectrum, windows, times, 1.5)
    assert _within_sampling_error(p, mc, n), (p, mc, n)
    assert _within_sampling_error(pm, mcm, n), (pm, mcm, n)
    assert not _within_sampling_error(p - float(L.normal_tail(1.5)), mc, n)


@pytest.mark.skipif(not SLOW, reason="10 200 windows take about a minute: LIFTPLAN_SLOW=1")
def test_exceedance_probability_against_10000_windows(crane, spectrum, capsys):
    """As above over 10 200 windows (170 seeds); the up-crossings alone (no start term) miss by many standard
    errors (5 or more); the record's exact 6-DOF kinematics within 25 % (its second-order mean and skew, which the linear
    row leaves out)."""
    windows, times = _windows(170, 3.0)
    n = windows.shape[0]
    assert n >= 10000
    (p, mc), (pm, mcm) = _exceedance_case(crane, spectrum, windows, times, 2.0)
    exact, _ = _windows(170, 3.0, channels=realised_channels)
    (pe, mce), (pme, mcme) = _exceedance_case(crane, spectrum, exact, times, 2.0)
    with capsys.disabled():
        print(f"\n{n} windows of 3 s: held formula {p:.4f} MC {mc:.4f} (se {math.sqrt(p * (1 - p) / n):.4f}); "
              f"moving formula {pm:.4f} MC {mcm:.4f} (se {math.sqrt(pm * (1 - pm) / n):.4f}); exact kinematics: "
              f"held MC {mce:.4f}, moving MC {mcme:.4f}")
    assert _within_sampling_error(p, mc, n), (p, mc, n)
    assert _within_sampling_error(pm, mcm, n), (pm, mcm, n)
    assert not _within_sampling_error(p - float(L.normal_tail(2.0)), mc, n, z=5.0)
    # the exact 6-DOF kinematics adds a second-order mean and skew the linear row leaves out: within 25 %
    assert mce == pytest.approx(p, rel=0.25) and mcme == pytest.approx(pm, rel=0.25)


def test_joint_statistic_below_the_box(crane, spectrum):
    """The channels add with their true phases: for the column, boom, middle telescope and slew rows, the row's
    sigma from the combined spectrum equals the record's and lies below sum_k |w_k| sigma_k (every channel at
    its own worst phase; the telescope's heave and pitch parts cancel to less than half); the level the row
    keeps for p = 0.99 over a 3 s lift, the whole 1 % on the row, lies below 0.7 x the planners' box reserve
    (`timing.sea_reserve` of the design envelope, the 1 % split over 11 channels) at the same probability."""
    q, v = _state(crane)
    rec = _record(0)
    X = realised_channels(rec.window(0.0, rec.grid[:-1]))
    exposure, p = 3.0, 0.99
    env = BaseEnvelope.from_design(design_envelope(**SEA, duration=exposure, probability=p))
    names = [r.name for r in crane.default_data().limits.rows]
    ratios = {}
    for name in ("column_cylinder.force", "boom_cylinder.force", "telescope_middle.force", "slew.torque"):
        w, _ = _weights(crane, q, v, names.index(name))
        st = spectrum.row_statistics(w)
        sigma = float(st["sigma"])
        per_channel = float(np.sum(np.abs(w) * X.std(axis=0)))
        assert sigma == pytest.approx((X @ w).std(), rel=0.02), name
        assert sigma < 0.95 * per_channel, name
        kappa = L.reserve_factor(1 - p, st["rate"], exposure)
        box = sea_reserve(env, {k: w[k] for k in range(6)}) + sum(abs(w[6 + i]) * env.angular_velocity_halfwidth[i]
                                                                  for i in range(3))
        assert kappa * sigma < 0.7 * box, name
        ratios[name] = sigma / per_channel
    assert ratios["telescope_middle.force"] < 0.5


def test_moment_matrices_by_a_sum_of_components():
    """Two channels of one harmonic each, H = (1, i) and (2, -1) at two frequencies: m0, m2 and cross by hand."""
    omega = np.array([1.0, 2.0])
    H = np.array([[1.0, 1j], [2.0, -1.0]])
    dens = np.array([1.0, 1.0])
    m0, m2, cross = moment_matrices(H, dens, omega, omega)   # trapezoid: weights 0.5 each
    # E[X0 X1] = sum 0.5 S Re(conj(H0) H1): 0.5 Re(1 * 1j) + 0.5 Re(2 * -1) = -1
    assert m0 == pytest.approx(np.array([[0.5 * 1 + 0.5 * 4, -1.0], [-1.0, 0.5 + 0.5]]))
    assert m2 == pytest.approx(np.array([[0.5 * 1 + 0.5 * 4 * 4, 0.5 * 0 - 0.5 * 2 * 4], [-4.0, 0.5 + 0.5 * 4]]))
    # E[X0 X1'] = sum 0.5 Re(i w conj(H0) H1): 0.5 Re(i * 1j) + 0.5 Re(2i * -2) = -0.5
    assert cross == pytest.approx(np.array([[0.0, -0.5], [0.5, 0.0]]))


def test_spending_over_the_rows_that_bind():
    """1 - p over rows: the negligible rows keep a hundredth of an even split, the binding ones share the rest;
    the budgets sum to 1 - p (the union bound then holds the stated probability)."""
    P = np.array([0.004, 1e-9, 0.002, 0.0, 1e-7])
    eps = L.spend_probability(0.99, P)
    delta = 0.01 * 0.01 / 5
    assert eps.sum() == pytest.approx(0.01)
    assert eps[[1, 3, 4]] == pytest.approx([delta] * 3)
    assert eps[[0, 2]] == pytest.approx([(0.01 - 3 * delta) / 2] * 2)
    assert float(L.union_bound(P)) == pytest.approx(P.sum())
    assert L.spend_probability(0.99, np.zeros(4)) == pytest.approx([0.0025] * 4)


def test_rows_with_one_load_are_one_group(crane):
    """The default crane: per cylinder {push, buckling} and {pull}, the slew's two directions apart."""
    limits = crane.default_data().limits
    names = [(r.name, r.kind) for r in limits.rows]
    groups = [[names[i] for i in g] for g in L.sea_row_groups(limits.rows)]
    assert [("boom_cylinder.force", "push"), ("boom_cylinder.buckling", "buckling")] in groups
    assert [("boom_cylinder.force", "pull")] in groups
    assert sum(len(g) for g in groups) == len(names) and len(groups) == 2 * len(crane.cylinders) + 2


def test_row_reserve_holds_its_budget(crane, spectrum):
    """kappa sigma per row for budgets spent over the rows: the held probability at that level is the budget."""
    q, v = _state(crane)
    W = np.stack([_weights(crane, q, v, k)[0] for k in (0, 3, 12)])
    budget = np.array([0.004, 0.005, 0.001])
    reserve = spectrum.row_reserve(W, budget, 3.0)
    st = spectrum.row_statistics(W)
    assert L.held_exceedance_probability(reserve / st["sigma"], st["rate"], 3.0) == pytest.approx(budget, rel=1e-9)
