"""Input shaping of toppra plans (issue 21 item 3, planner.shaping): the shapers against their published closed
forms (Singer & Seering 1990; Singhose, Seering & Singer 1994), a linear oscillator driven by the shaped step
solved in closed form, the shaped plan of the default lift with the hanging crane judged by the check's swing
simulation, the lift file's keys and the CLI, plan.json's block, the Monte Carlo's residual swing."""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from liftplan.models.constants import STANDARD_GRAVITY
from liftplan.models.errors import LiftplanError
from liftplan.models.hanging import small_angle_modes, small_angle_periods
from liftplan.models.params import read_parameters
from liftplan.models.seakeeping.record import record_period, sea_record
from liftplan.planner.check import check_trajectory
from liftplan.planner import shaping
from liftplan.planner.cli import main
from liftplan.planner.lift import default_lift_file, plan_lift, plan_lift_shaped, plan_lift_toppra, read_lift
from liftplan.planner.montecarlo import monte_carlo
from liftplan.planner.planfile import read_plan

REPO = Path(__file__).resolve().parent.parent
HANGING = REPO / "urdf" / "hanging_crane.toml"
DEFAULT_LIFT = default_lift_file().read_text()


def _lift_text(sea: bool = False, top: str = "") -> str:
    text = DEFAULT_LIFT.replace('crane = "default"', f'crane = "{HANGING.as_posix()}"\n{top}')
    if not sea:
        text = text.split("[sea]")[0] + "[limits]\ngridpoints = 200\n"
    return text


@pytest.fixture(scope="module")
def calm_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("shaping") / "calm.toml"
    path.write_text(_lift_text())
    return path


@pytest.fixture(scope="module")
def calm(calm_file):
    lift = read_lift(calm_file)
    return lift, plan_lift_toppra(lift)


def _residual(planned) -> float:
    return planned.check.swing.summary()["residual"]["angle_max_rad"]


# ---------------------------------------------------------------------------------------------------------------
# the shapers against their closed forms
# ---------------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.2])
def test_zv_and_zvd_impulses_are_the_published_closed_forms(zeta):
    omega = 2.9
    K = math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2))      # Singer & Seering 1990
    Td = 2 * math.pi / (omega * math.sqrt(1 - zeta ** 2))
    z = shaping.zv(omega, zeta)
    np.testing.assert_allclose(z.times, [0.0, Td / 2], rtol=1e-14, atol=0)
    np.testing.assert_allclose(z.amplitudes, [1 / (1 + K), K / (1 + K)], rtol=1e-14)
    d = shaping.zvd(omega, zeta)
    np.testing.assert_allclose(d.times, [0.0, Td / 2, Td], rtol=1e-14, atol=0)
    np.testing.assert_allclose(d.amplitudes, [1 / (1 + K) ** 2, 2 * K / (1 + K) ** 2, K ** 2 / (1 + K) ** 2], rtol=1e-14)
    for s in (z, d, shaping.ei(omega, zeta, 0.05)):
        assert math.isclose(float(np.sum(s.amplitudes)), 1.0, rel_tol=1e-14)
        assert np.all(s.amplitudes > 0) and s.times[0] == 0.0 and np.all(np.diff(s.times) > 0)
    if zeta == 0.0:
        assert z.amplitudes.tolist() == [0.5, 0.5]


def test_undamped_ei_is_its_closed_form():
    """Singhose, Seering & Singer 1994: A = ((1 + V) / 4, (1 - V) / 2, (1 + V) / 4) at (0, T / 2, T)."""
    V, omega = 0.05, 2.0
    s = shaping.ei(omega, 0.0, V)
    T = 2 * math.pi / omega
    np.testing.assert_allclose(s.amplitudes, [(1 + V) / 4, (1 - V) / 2, (1 + V) / 4], rtol=1e-14)
    np.testing.assert_allclose(s.times, [0.0, T / 2, T], rtol=1e-14)


def _oscillator_residual(shaper, omega: float, zeta: float) -> float:
    """The residual vibration of x'' + 2 zeta omega x' + omega^2 x = omega^2 u, u the shaped unit step
    sum_i A_i H(t - t_i), as a fraction of the unshaped step's: the closed-form step response
    x_s(t) = 1 - exp(-zeta omega t) (cos omega_d t + zeta / sqrt(1 - zeta^2) sin omega_d t) superposed, the
    residual after the last impulse fitted to exp(-zeta omega t) (a cos omega_d t + b sin omega_d t), over the
    residual the unshaped step given at the last impulse's time t_n leaves at the same instant (Singer &
    Seering's normalisation): sqrt(1 + r^2) exp(-zeta omega (t - t_n)), r = zeta / sqrt(1 - zeta^2)."""
    wd = omega * math.sqrt(1 - zeta ** 2)
    r = zeta / math.sqrt(1 - zeta ** 2)

    def step(t):
        t = np.maximum(t, 0.0)
        return np.where(t > 0, 1 - np.exp(-zeta * omega * t) * (np.cos(wd * t) + r * np.sin(wd * t)), 0.0)

    t = shaper.times[-1] + np.linspace(0.0, 3 * 2 * math.pi / wd, 600)
    x = sum(A * step(t - ti) for A, ti in zip(shaper.amplitudes, shaper.times)) - 1.0
    basis = np.exp(-zeta * omega * t)[:, None] * np.stack([np.cos(wd * t), np.sin(wd * t)], axis=1)
    (a, b), *_ = np.linalg.lstsq(basis, x, rcond=None)
    unshaped = math.sqrt(1 + r * r) * math.exp(zeta * omega * shaper.times[-1])
    return math.hypot(a, b) / unshaped


@pytest.mark.parametrize("zeta", [0.0, 0.044])
def test_the_shaped_step_leaves_no_vibration_at_the_design_frequency(zeta):
    omega = 2.9
    for s in (shaping.zv(omega, zeta), shaping.zvd(omega, zeta)):
        assert _oscillator_residual(s, omega, zeta) < 1e-10
    e = shaping.ei(omega, zeta, 0.05)
    assert _oscillator_residual(e, omega, zeta) == pytest.approx(0.05, abs=1e-9)      # EI: V_tol there, by design


@pytest.mark.parametrize("zeta", [0.0, 0.044])
@pytest.mark.parametrize("error", [-0.2, 0.2])
def test_the_sensitivity_curve_at_20_percent_error(zeta, error):
    """The closed-form sensitivity V(omega) against the oscillator's residual, and undamped against the hand
    values: ZV |cos(pi / 2 x)| = 0.309, ZVD cos^2(pi / 2 x) = 0.0955 at x = omega / omega_m = 0.8 or 1.2, EI
    (V = 5 %) |(1 - V) / 2 + (1 + V) / 2 cos(pi x)| = 0.0503."""
    omega = 2.9
    actual = omega * (1 + error)
    hand = {"zv": abs(math.cos(math.pi / 2 * (1 + error))), "zvd": math.cos(math.pi / 2 * (1 + error)) ** 2,
            "ei": abs(0.95 / 2 + 1.05 / 2 * math.cos(math.pi * (1 + error)))}
    for kind in ("zv", "zvd", "ei"):
        s = shaping.design(kind, omega, zeta)
        measured = _oscillator_residual(s, actual, zeta)
        assert float(s.residual(actual)) == pytest.approx(measured, rel=1e-8)
        if zeta == 0.0:
            assert measured == pytest.approx(hand[kind], rel=1e-9)
    assert hand["zv"] == pytest.approx(0.309017, rel=1e-5) and hand["zvd"] == pytest.approx(0.0954915, rel=1e-5)


def test_damped_ei_has_its_hump_and_two_zeros():
    """The damped EI (solved, not a curve fit): V = V_tol at the design frequency, a local maximum there, and
    zero at one frequency on either side, measured on the closed-form oscillator."""
    omega, zeta, V = 2.9, 0.044, 0.05
    s = shaping.ei(omega, zeta, V)
    grid = omega * np.linspace(0.7, 1.3, 601)
    measured = np.array([_oscillator_residual(s, w, zeta) for w in grid])
    centre = 300
    assert measured[centre] == pytest.approx(V, abs=1e-9)
    assert measured[centre] >= measured[centre - 1] and measured[centre] >= measured[centre + 1]
    assert measured[:centre].min() < 2e-3 and measured[centre:].min() < 2e-3
    assert measured[(grid >= 0.8 * omega) & (grid <= 1.2 * omega)].max() < 0.06


def _pin1_by_hand():
    """By hand from urdf/hanging_crane.toml: the compound pendulum about pin 1 (axis y), every body below it
    (link, rotator, grapple, rated load): its mass m, centre of mass d below the pin, inertia I about the pin."""
    p = read_parameters(HANGING)
    h = p["hanging"]
    z2 = -h["pin2_at"][2]
    grip = z2 - h["gripper_com"][2]
    bodies = [(h["link_mass"], -h["link_com"][2], h["link_inertia"]),
              (p["rotator"]["mass"], z2 - h["rotator_com"][2], p["rotator"]["inertia"]),
              (p["gripper"]["mass"], grip, p["gripper"]["inertia"]),
              (p["load"]["rated"], grip + h["load_below_gripper"], h["load_inertia"])]
    m = sum(b[0] for b in bodies)
    d = sum(b[0] * b[1] for b in bodies) / m
    inertia = sum(b[2][1] + b[0] * b[1] ** 2 for b in bodies)
    return m, d, inertia, h["pin1_damping"]


def test_small_angle_modes_against_the_compound_pendulum(calm):
    """The first mode of the linearised hybrid dynamics (the swing about pin 1) against the damped compound
    pendulum I th'' + c th' + m g d th = 0 by hand: omega = sqrt(m g d / I), zeta = c / (2 sqrt(m g d I)); the
    undamped frequencies against `small_angle_periods` (the same pendulum from M_pp and K_pp)."""
    lift, _ = calm
    q = lift.pickup
    omega, zeta = small_angle_modes(lift.crane, q)
    m, d, inertia, c = _pin1_by_hand()
    k = m * STANDARD_GRAVITY * d
    assert omega[0] == pytest.approx(math.sqrt(k / inertia), rel=1e-6)
    assert zeta[0] == pytest.approx(c / (2 * math.sqrt(k * inertia)), rel=1e-6)
    np.testing.assert_allclose(omega, 2 * math.pi / small_angle_periods(lift.crane, q), rtol=1e-6)


# ---------------------------------------------------------------------------------------------------------------
# the shaped plan
# ---------------------------------------------------------------------------------------------------------------

def test_shaped_path_parameter_is_the_convolution_and_stays_on_the_path(calm):
    """On the default lift's straight joint-space segments q is affine in s, so the shaped q(t) is the shaper's
    weighted sum of toppra's own q(t) shifted (toppra's TimedLift.sample): the convolution of s(t)."""
    lift, planned = calm
    timed = planned.result
    shaped = shaping.shape(lift.crane, timed, "zvd")
    s = shaped.designs[0].shaper
    (t0, t1, _), (u0, u1, _) = shaped.segment_times[1], timed.segment_times[1]
    t = np.linspace(t0, t1, 301)
    q, v, a = shaped.sample(t)
    expected = [sum(A * timed.sample(np.clip(t - t0 - ti + u0, u0, u1))[k] for A, ti in zip(s.amplitudes, s.times))
                for k in range(3)]
    inside = [(t - t0 - ti >= 0) & (t - t0 - ti <= u1 - u0) for ti in s.times]
    np.testing.assert_allclose(q, expected[0], atol=1e-9)
    np.testing.assert_allclose(v, expected[1], atol=1e-9)
    # the accelerations where no copy starts or ends (toppra's sample is 0 outside its interval there)
    np.testing.assert_allclose(a[np.all(inside, axis=0)], expected[2][np.all(inside, axis=0)], atol=1e-8)
    assert shaped.duration == pytest.approx(timed.duration + len(timed.path.segments) * s.duration, rel=1e-12)


def test_shaped_plan_on_a_linear_oscillator(calm):
    """A linear oscillator at the design frequency driven by one joint of the shaped plan (scipy's solve_ivp,
    not the project's simulator) comes to rest: its residual is below 0.1 % of the unshaped plan's."""
    lift, planned = calm
    timed = planned.result
    shaped = shaping.shape(lift.crane, timed, "zv")
    s = shaped.designs[0].shaper
    omega, zeta = s.omega, s.zeta
    j = lift.crane.joint_names.index("phi")

    def residual(sample, end):
        def f(t, y):
            u = sample(np.array([t]))[0][0, j]
            return [y[1], omega ** 2 * (u - y[0]) - 2 * zeta * omega * y[1]]
        q0 = sample(np.array([0.0]))[0][0, j]
        sol = solve_ivp(f, (0.0, end), [q0, 0.0], rtol=1e-10, atol=1e-12, max_step=0.01)
        x, xd = sol.y[:, -1]
        return math.hypot(x - sample(np.array([end]))[0][0, j], xd / omega)

    unshaped = residual(timed.sample, timed.duration)
    assert unshaped > 1e-3
    assert residual(shaped.sample, shaped.duration) < 1e-3 * unshaped


@pytest.mark.parametrize("kind, bound", [("zv", 0.10), ("zvd", 0.05), ("ei", 0.02)])
def test_shaped_plan_cuts_the_residual_swing(calm, kind, bound):
    """The default lift with the hanging crane, calm: the shaped toppra plan's residual swing (the check's
    simulation of the pins, planner.swing) against the unshaped plan's. Measured: unshaped 37.3 deg (7.82 s);
    ZV 3.14 deg (ratio 0.084, 10.01 s: +28 %), ZVD 1.25 deg (0.034, 12.19 s: +56 %), EI 0.40 deg (0.011,
    12.18 s). The issue's goal of -90 % is met by each; its "at most 5 % longer" is not: each of the two
    segments is longer by the shaper's duration (T_d / 2 = 1.08 s for ZV, T_d = 2.16 s for ZVD and EI). The
    unshaped plan fails its check (the swing's loads: column cylinder 107 %); the shaped one passes (toppra
    re-planned once at a 0.99 capacity share for the pump flow the shaping moves)."""
    lift, unshaped = calm
    planned = plan_lift_shaped(lift, kind, first=unshaped)
    ratio = _residual(planned) / _residual(unshaped)
    assert ratio < bound, ratio
    block = planned.doc["shaping"]
    assert block["type"] == kind
    added = sum(seg["shaper"]["duration_s"] for seg in block["segments"])
    assert planned.doc["duration_s"] == pytest.approx(block["toppra_duration_s"] + added, rel=1e-12)
    assert planned.ok, [x.name for x in planned.check.failed]
    assert not unshaped.ok


@pytest.mark.parametrize("kind", ["zvd", "ei"])
@pytest.mark.parametrize("length", [1.2, 0.8])
def test_shaping_robust_to_a_20_percent_pendulum_length_error(calm, kind, length):
    """The designer's pendulum 20 % longer or shorter: the design frequency times 1 / sqrt(1.2) or 1 / sqrt(0.8).
    Measured ratios to the unshaped residual: ZVD 0.037 (1.2) and 0.067 (0.8), EI 0.012 and 0.028; ZV gives 0.051
    and 0.133, above the goal's 10 %, so it is not asserted here."""
    lift, unshaped = calm
    planned = plan_lift_shaped(lift, kind, first=unshaped, frequency_scale=1 / math.sqrt(length))
    assert _residual(planned) <= 0.10 * _residual(unshaped)


def test_rigid_crane_refuses_shaping(tmp_path):
    rigid = tmp_path / "rigid.toml"
    rigid.write_text(DEFAULT_LIFT.split("[sea]")[0])
    lift = read_lift(rigid)
    with pytest.raises(LiftplanError, match="no pendulum") as err:
        plan_lift(lift, shaping="zv")
    assert err.value.key == "shaping"
    with pytest.raises(LiftplanError, match="no pendulum"):
        shaping.shape(lift.crane, plan_lift_toppra(lift).result, "zv")


# ---------------------------------------------------------------------------------------------------------------
# the lift file, the CLI, plan.json
# ---------------------------------------------------------------------------------------------------------------

def _cli(capfd, *args):
    status = main([str(a) for a in args])
    out, err = capfd.readouterr()
    return status, out, [x for x in err.splitlines() if x.strip()]


@pytest.mark.parametrize("top, key, valid", [
    ('shaping = "zvdd"', "shaping", "none, zv, zvd, ei"),
    ("shaping = 3", "shaping", "none, zv, zvd, ei"),
    ("shaping = true", "shaping", "none, zv, zvd, ei"),
    ("shaping_frequency_error = -0.1", "shaping_frequency_error", ">= 0"),
    ("shaping_frequency_error = 1.5", "shaping_frequency_error", "<= 0.9"),
    ('shaping_frequency_error = "20 %"', "shaping_frequency_error", None),
    ("shaping_tolerance = 0.0", "shaping_tolerance", "> 0"),
    ("shaping_tolerance = 0.7", "shaping_tolerance", "<= 0.5"),
    ("shapping = \"zv\"", "shapping", "shaping"),
])
def test_bad_shaping_keys_exit_2(tmp_path, capfd, top, key, valid):
    path = tmp_path / "lift.toml"
    path.write_text(_lift_text(top=top))
    status, _, err = _cli(capfd, "plan", path, "-o", tmp_path / "plan.json")
    assert status == 2 and len(err) == 1, err
    assert str(path) in err[0] and f"key '{key}'" in err[0], err[0]
    if valid is not None:
        assert re.search(r"valid: .*" + re.escape(valid), err[0]), err[0]


def test_shaping_on_a_rigid_crane_exits_2(tmp_path, capfd):
    path = tmp_path / "rigid.toml"
    path.write_text('shaping = "zvd"\n' + DEFAULT_LIFT)
    status, _, err = _cli(capfd, "plan", path, "-o", tmp_path / "plan.json")
    assert status == 2 and len(err) == 1 and "key 'shaping'" in err[0] and "hanging = true" in err[0], err
    status, _, err = _cli(capfd, "plan", "--shaping", "zv", "-o", tmp_path / "plan.json")
    assert status == 2 and "key '--shaping'" in err[0] and "no pendulum" in err[0], err


def test_shaping_with_the_ocp_or_the_executable_plan_exits_2(tmp_path, capfd, calm_file):
    for extra in (["--method", "ocp"], ["--executable"]):
        status, _, err = _cli(capfd, "plan", calm_file, "--shaping", "zvd", *extra, "-o", tmp_path / "plan.json")
        assert status == 2 and len(err) == 1 and "key '--shaping'" in err[0] and "valid:" in err[0], err


def test_lift_file_key_and_plan_json_block(tmp_path, capfd):
    """`shaping = "zvd"` in the lift file plans the shaped plan; plan.json's `shaping` block (docs/formats.md)
    names the shaper with its impulses; two runs write the same bytes; `--shaping none` overrides the file."""
    path = tmp_path / "lift.toml"
    path.write_text(_lift_text(top='shaping = "zvd"\nshaping_frequency_error = 0.1'))
    for name in ("a.json", "b.json"):
        status, out, _ = _cli(capfd, "plan", path, "-o", tmp_path / name, "-q")
        assert status == 0, out
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    assert "input-shaped (ZVD" in out and "residual swing after set-down" in out
    doc = json.loads((tmp_path / "a.json").read_text())
    block = doc["shaping"]
    assert block["type"] == "zvd" and block["frequency_error"] == 0.1
    seg = block["segments"][0]
    s = seg["shaper"]
    K = math.exp(-s["damping_ratio"] * math.pi / math.sqrt(1 - s["damping_ratio"] ** 2))
    np.testing.assert_allclose(s["impulse_amplitudes"], np.array([1, 2 * K, K * K]) / (1 + K) ** 2, rtol=1e-12)
    periods = small_angle_periods(read_lift(path).crane, read_lift(path).pickup)
    assert s["period_s"] == pytest.approx(float(np.max(periods)), rel=1e-12)
    assert set(seg["residual_fraction_at_error"]) == {"-0.1", "+0.1"}
    assert [x["name"] for x in doc["segments"]] == [x["name"] for x in block["segments"]]
    assert read_plan(tmp_path / "a.json").t[-1] == pytest.approx(doc["duration_s"])
    status, out, _ = _cli(capfd, "plan", path, "--shaping", "none", "-o", tmp_path / "c.json", "-q")
    assert "shaping" not in json.loads((tmp_path / "c.json").read_text())


def test_compare_shows_the_residual_swing(capfd, calm_file):
    """`compare --shaping zvd` on the hanging crane: a residual-swing column for toppra, toppra shaped and the
    OCP, each the check's residual swing (--json: residual_swing_rad)."""
    status, out, _ = _cli(capfd, "compare", calm_file, "--shaping", "zvd", "--json", "-q")
    result = json.loads(out)
    assert set(result) >= {"toppra", "toppra_shaped", "ocp"}
    assert result["toppra_shaped"]["shaping"] == "zvd"
    assert result["toppra_shaped"]["residual_swing_rad"] < 0.1 * result["toppra"]["residual_swing_rad"]
    assert result["ocp"]["residual_swing_rad"] > 0
    status, out, _ = _cli(capfd, "compare", calm_file, "--shaping", "zvd", "-q")
    header, *rows = [x for x in out.splitlines() if x.strip()]
    assert "residual swing (deg)" in header
    shaped = next(r for r in rows if r.startswith("toppra_shaped (zvd)"))
    assert f"{math.degrees(result['toppra_shaped']['residual_swing_rad']):.2f}" in shaped


# ---------------------------------------------------------------------------------------------------------------
# the Monte Carlo at Hs 2 m
# ---------------------------------------------------------------------------------------------------------------

def test_monte_carlo_reports_the_residual_swing(tmp_path, capfd):
    """The default lift's sea (Hs 2 m) with the hanging crane, shaped with ZVD: the Monte Carlo's residual swing
    per window equals the check's residual in that window (the swing simulated there); its quantiles in
    to_dict and the table, beside the cylinder peaks carrying the swing."""
    path = tmp_path / "sea.toml"
    path.write_text(_lift_text(sea=True, top='shaping = "zvd"'))
    status, out, _ = _cli(capfd, "plan", path, "-o", tmp_path / "plan.json", "-q")
    assert status == 0, out
    report = monte_carlo(tmp_path / "plan.json", 3, seed=4)
    d = report.to_dict()
    values = np.array(d["residual_swing_rad"]["values"])
    assert values.shape == (3,) and np.all(values > 0)
    assert d["residual_swing_rad"]["quantiles"]["0.9"] == pytest.approx(float(np.quantile(values, 0.9)))
    assert d["residual_swing_rad"]["quantiles"]["1"] == pytest.approx(values.max())
    table = report.format_table()
    assert "residual swing after set-down (deg)" in table
    assert f"{math.degrees(values.max()):.2f}" in table.split("residual swing after set-down")[1]
    # the same window checked on its own
    replay_plan = read_plan(tmp_path / "plan.json")
    sea = replay_plan.raw["sea_state"]
    base = sea_record(sea["hs_m"], sea["tp_s"], sea["gamma"], sea["heading_deg"], sea["speed_m_s"],
                      tuple(sea["pedestal_m"]), seed=int(report.seeds[1]), vessel=sea.get("vessel"),
                      period=record_period(sea.get("record_period_s"))).window(float(report.start_times[1]), replay_plan.t - replay_plan.t[0])
    check = check_trajectory(replay_plan.crane, replay_plan.t, replay_plan.q, replay_plan.v, replay_plan.a, base,
                             load_kg=replay_plan.load_kg, **replay_plan.design_factors)
    assert check.swing.summary()["residual"]["angle_max_rad"] == values[1]


def test_monte_carlo_of_a_rigid_crane_has_no_swing(tmp_path, capfd):
    status, _, _ = _cli(capfd, "plan", "-o", tmp_path / "plan.json", "-q")
    report = monte_carlo(tmp_path / "plan.json", 1, seed=0)
    assert report.residual_swing is None and "residual_swing_rad" not in report.to_dict()
    assert "residual swing" not in report.format_table()
