"""The hanging load (issue 21 items 1-2): the crane file's [hanging] table, the passive pins' hybrid dynamics
(models.hanging) and the swing along a plan in the check (planner.swing), against closed forms, Journee &
Massie's decay method and independent implementations (CasADi, a free-flyer RNEA of the URDF itself)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from liftplan.models.basemotion import BaseMotion, BaseState
from liftplan.models.constants import STANDARD_GRAVITY
from liftplan.models.crane import crane_from_text, load_crane, urdf_from_parameters
from liftplan.models.dynamics import inverse_dynamics
from liftplan.models.limits import RESIDUAL_SWING_ANGLE, RESIDUAL_SWING_RATE, residual_swing_use
from liftplan.models.errors import LiftplanError
from liftplan.models.hanging import (hanging_still, passive_accelerations, small_angle_periods,
                                     symbolic_hybrid_dynamics, symbolic_passive_accelerations, swing_angle,
                                     work_buffers)
from liftplan.models.hydraulics import loads_from_torques
from liftplan.models.params import parameters_from_text, read_parameters
from liftplan.planner.check import check_trajectory
from liftplan.planner.swing import _hermite, _hermite_at, simulate_swing

REPO = Path(__file__).resolve().parents[1]
HANGING = REPO / "urdf" / "hanging_crane.toml"
G = STANDARD_GRAVITY


def _text(**replace) -> str:
    text = HANGING.read_text()
    for key, value in replace.items():
        lines = [ln for ln in text.splitlines() if ln.startswith(key + " ")]
        assert len(lines) == 1, key
        text = text.replace(lines[0], f"{key} = {value}")
    return text


def _crane(**replace):
    return crane_from_text(_text(**replace), "toml", "hanging_test.toml")


@pytest.fixture(scope="module")
def undamped():
    return _crane(pin1_damping_Nms_rad="0.0", pin2_damping_Nms_rad="0.0")


def _pose(crane):
    q = crane.neutral()
    q[1], q[2], q[3] = 0.3, 0.9, 0.8      # column back, boom up, middle section out
    return q


def _pendulum(pin_number: int):
    """By hand from urdf/hanging_crane.toml: the bodies below the pin (mass, distance below it, moment of
    inertia about the pin's axis through the body's centre of mass); pin 1 swings them all about y, pin 2 all
    but the link about x; pin 2 lies 150 mm below pin 1."""
    p = read_parameters(HANGING)
    h = p["hanging"]
    z2 = -h["pin2_at"][2]
    grip = z2 - h["gripper_com"][2]
    bodies = [(p["rotator"]["mass"], z2 - h["rotator_com"][2], p["rotator"]["inertia"]),
              (p["gripper"]["mass"], grip, p["gripper"]["inertia"]),
              (p["load"]["rated"], grip + h["load_below_gripper"], h["load_inertia"])]
    if pin_number == 1:
        bodies.insert(0, (h["link_mass"], -h["link_com"][2], h["link_inertia"]))
        axis, below = 1, 0.0
    else:
        axis, below = 0, z2
    m = sum(b[0] for b in bodies)
    d = sum(b[0] * (b[1] - below) for b in bodies) / m
    inertia = sum(b[2][axis] + b[0] * (b[1] - below) ** 2 for b in bodies)
    return m, d, inertia


def _at_rest(q, t):
    n = len(t)
    return np.tile(q, (n, 1)), np.zeros((n, len(q))), np.zeros((n, len(q)))


# ------------------------------------------------------------------------------------------------
# the file and the rigid load
# ------------------------------------------------------------------------------------------------

def test_rigid_file_unchanged_bit_for_bit():
    """hanging = false (the default) keeps today's crane: a [hanging] table beside it changes no byte of the
    URDF, and the check's forces are the rigid inverse dynamics' exactly, with no swing block."""
    default = (REPO / "urdf" / "default_crane.toml").read_text()
    table = HANGING.read_text().split("\n[hanging]\n", 1)[1].split("\n[rotator]", 1)[0]
    with_table = default + "\n[hanging]\n" + table
    assert "hanging = true" not in with_table
    assert urdf_from_parameters(parameters_from_text(with_table, "x.toml")) == \
        (REPO / "urdf" / "default_crane.urdf").read_text()
    crane = load_crane()
    assert crane.hanging is None and crane.passive_joint_names == ()
    t = np.linspace(0.0, 2.0, 41)
    q = crane.neutral() + 0.2 * np.sin(t)[:, None] * np.r_[1, 1, 1, 0, 0]
    v = 0.2 * np.cos(t)[:, None] * np.r_[1, 1, 1, 0, 0]
    a = -0.2 * np.sin(t)[:, None] * np.r_[1, 1, 1, 0, 0]
    report = check_trajectory(crane, t, q, v, a)
    expected = loads_from_torques(crane, q, v, inverse_dynamics(crane, q, v, a), limits=crane.default_data().limits)
    assert np.array_equal(report.loads.force, expected.force)
    assert report.swing is None and "swing" not in report.to_dict()


def test_hanging_file_errors():
    with pytest.raises(LiftplanError, match="not perpendicular"):
        _crane(pin2_axis="[1.0, 1.0, 0.0]")
    text = _text()
    text = text.split("\n[hanging]\n", 1)[0] + "\n[rotator]" + text.split("\n[rotator]", 1)[1]
    with pytest.raises(LiftplanError, match="no \\[hanging\\] table"):
        parameters_from_text(text, "x.toml")


def test_actuated_model_keeps_q_and_carries_the_hanging_mass_at_the_pivot():
    crane = load_crane(HANGING)
    rigid = load_crane()
    assert crane.joint_names == rigid.joint_names and crane.nq == 5
    assert crane.passive_joint_names == ("swing_1", "swing_2")
    p = read_parameters(HANGING)
    below = p["rotator"]["mass"] + p["gripper"]["mass"] + p["load"]["rated"] + p["hanging"]["link_mass"]
    assert math.isclose(crane.hanging.hanging_mass, below)
    # hanging still, the actuators hold what the rigid equivalent says (a pendulum passes its weight to the pivot)
    q = _pose(crane)
    swing = simulate_swing(crane, [0.0, 0.5], *_at_rest(q, [0.0, 0.5]), settle_periods=0.1)
    np.testing.assert_allclose(swing.tau[0], inverse_dynamics(crane, q, 0 * q, 0 * q), rtol=1e-9, atol=1e-6)
    from_urdf = crane_from_text(crane.urdf, "urdf", "hanging.urdf")     # any URDF: swing_* joints are passive
    assert from_urdf.passive_joint_names == crane.passive_joint_names
    np.testing.assert_array_equal(from_urdf.hanging.damping, [400.0, 400.0])
    np.testing.assert_allclose(inverse_dynamics(from_urdf, q, 0 * q, 0 * q), inverse_dynamics(crane, q, 0 * q, 0 * q))
    heavier = crane.with_load(1500.0)
    assert math.isclose(heavier.hanging.hanging_mass, below + 500.0)
    np.testing.assert_allclose(simulate_swing(heavier, [0.0, 0.5], *_at_rest(q, [0.0, 0.5]), settle_periods=0.1).tau[0],
                               inverse_dynamics(heavier, q, 0 * q, 0 * q), rtol=1e-9, atol=1e-6)


# ------------------------------------------------------------------------------------------------
# closed forms
# ------------------------------------------------------------------------------------------------

def test_the_actuated_motion_between_samples_is_exact_for_constant_acceleration():
    """A toppra / OCP interval (constant acceleration): the quintic through both ends' (q, v, a) is the
    quadratic q0 + v0 tau + a tau^2 / 2 itself, with its velocity and acceleration."""
    q0, v0, acc, h = np.array([[0.3, -1.0]]), np.array([[-0.2, 0.5]]), np.array([[1.7, -0.4]]), 0.4
    c = _hermite(q0, v0, acc, q0 + v0 * h + acc * h * h / 2, v0 + acc * h, acc, np.array([[h]]))
    s = np.array([0.0, 0.3, 0.5, 1.0])
    q, v, a = _hermite_at(np.repeat(c, 4, axis=0), np.full(4, h), s)
    tau = s[:, None] * h
    np.testing.assert_allclose(q, q0 + v0 * tau + acc * tau ** 2 / 2, rtol=0, atol=1e-14)
    np.testing.assert_allclose(v, v0 + acc * tau, rtol=0, atol=1e-13)
    np.testing.assert_allclose(a, np.repeat(acc, 4, axis=0), rtol=0, atol=1e-12)


def test_small_angle_period_is_the_compound_pendulums(undamped):
    """2 pi sqrt(I_pivot / (m g d)) per pin, from the file by hand, against the linearised hybrid dynamics and
    against the zero crossings of a simulated small swing."""
    q = _pose(undamped)
    expected = []
    for k in (1, 2):
        m, d, inertia = _pendulum(k)
        expected.append(2 * math.pi * math.sqrt(inertia / (m * G * d)))
    np.testing.assert_allclose(np.sort(small_angle_periods(undamped, q)), np.sort(expected), rtol=1e-9)
    swing = simulate_swing(undamped, [0.0, 0.1], *_at_rest(q, [0.0, 0.1]), settle_periods=4.0,
                           initial=(hanging_still(undamped, q) + np.r_[0.01, 0.0], np.zeros(2)))
    x = swing.q_after[:, 0] - swing.equilibrium_end[0]
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    crossings = swing.t_after[up] - x[up] * (swing.t_after[up + 1] - swing.t_after[up]) / (x[up + 1] - x[up])
    assert len(crossings) >= 3
    assert math.isclose(np.mean(np.diff(crossings)), expected[0], rel_tol=2e-3)


def test_no_energy_drift_without_damping_over_100_periods(undamped):
    """Kinetic plus potential energy of the full tree (Pinocchio's own energy functions) stays constant."""
    q = _pose(undamped)
    swing = simulate_swing(undamped, [0.0, 0.1], *_at_rest(q, [0.0, 0.1]), settle_periods=100.0,
                           initial=(hanging_still(undamped, q) + np.r_[0.25, -0.2], np.zeros(2)))
    s = undamped.hanging
    model = pin.buildModelFromXML(undamped.urdf)
    model.gravity = pin.Motion(np.r_[0, 0, -G, 0, 0, 0])
    data = model.createData()
    energy = []
    for qp, vp in zip(swing.q_after[::50], swing.v_after[::50]):
        x, v = s.full(q, qp), s.full(0 * q, vp)
        energy.append(pin.computeKineticEnergy(model, data, x, v) + pin.computePotentialEnergy(model, data, x))
    energy = np.array(energy)
    swing_energy = energy.max() - energy.min() + (energy[0] - pin.computePotentialEnergy(
        model, data, s.full(q, swing.equilibrium_end)))
    assert (energy.max() - energy.min()) < 1e-4 * swing_energy, (energy.max() - energy.min(), swing_energy)
    assert swing.t_after[-1] - swing.t_after[0] >= 100 * max(swing.periods) - 1e-9


def _base_shaking(t, amplitude, omega):
    """The deck translating along x, x = X sin(omega t), level (LOCAL velocity and acceleration)."""
    n = len(t)
    position = np.zeros((n, 3))
    position[:, 0] = amplitude * np.sin(omega * t)
    velocity = np.zeros((n, 6))
    velocity[:, 0] = amplitude * omega * np.cos(omega * t)
    acceleration = np.zeros((n, 6))
    acceleration[:, 0] = -amplitude * omega ** 2 * np.sin(omega * t)
    return BaseMotion(t, position, np.tile(np.eye(3), (n, 1, 1)), velocity, acceleration)


def test_steady_swing_under_harmonic_base_motion_is_the_forced_oscillators():
    """I theta'' + c theta' + m g d theta = m d X omega^2 sin(omega t): steady amplitude
    m d X omega^2 / sqrt((m g d - I omega^2)^2 + (c omega)^2)."""
    c = 800.0
    crane = _crane(pin1_damping_Nms_rad=str(c), pin2_damping_Nms_rad=str(c))
    q = crane.neutral()
    m, d, inertia = _pendulum(1)
    k = m * G * d
    omega = 0.8 * math.sqrt(k / inertia)
    X = 0.01
    t = np.linspace(0.0, 40.0, 2001)
    swing = simulate_swing(crane, t, *_at_rest(q, t), _base_shaking(t, X, omega), settle_periods=0.1)
    late = t > t[-1] - 2 * 2 * math.pi / omega
    amplitude = 0.5 * (swing.q[late, 0].max() - swing.q[late, 0].min())
    expected = m * d * X * omega ** 2 / math.sqrt((k - inertia * omega ** 2) ** 2 + (c * omega) ** 2)
    assert math.isclose(amplitude, expected, rel_tol=5e-3), (amplitude, expected)
    assert np.max(np.abs(swing.q[:, 1])) < 1e-9 * amplitude     # the sideways pin is not excited


def test_damped_decay_gives_the_pins_damping_by_the_logarithmic_decrement():
    """Journee & Massie 6.45: kappa = ln(z_ai / z_ai+2) / (2 pi) from successive positive maxima of the decay;
    6.48: b = 2 kappa c / omega_0, c the restoring coefficient m g d, omega_0 from the measured period; b is the
    file's damping of pin 1. 6.47 (with no added mass): c / omega_0^2 is the moment of inertia about the pin."""
    damping = 300.0
    crane = _crane(pin1_damping_Nms_rad=str(damping), pin2_damping_Nms_rad="0.0")
    q = crane.neutral()
    swing = simulate_swing(crane, [0.0, 0.1], *_at_rest(q, [0.0, 0.1]), settle_periods=6.0,
                           initial=(hanging_still(crane, q) + np.r_[0.02, 0.0], np.zeros(2)))
    z = swing.q_after[:, 0] - swing.equilibrium_end[0]
    peaks = np.flatnonzero((z[1:-1] > z[:-2]) & (z[1:-1] >= z[2:]) & (z[1:-1] > 0)) + 1
    assert len(peaks) >= 4
    # each peak refined by the parabola through it and its neighbours
    tt, zz = swing.t_after, z
    refined = []
    for i in peaks:
        a, b, c = np.polyfit(tt[i - 1:i + 2] - tt[i], zz[i - 1:i + 2], 2)
        refined.append((tt[i] - b / (2 * a), c - b * b / (4 * a)))
    times, values = np.array(refined).T
    kappa = np.mean(np.log(values[:-1] / values[1:])) / (2 * math.pi)
    omega_0 = 2 * math.pi / np.mean(np.diff(times))
    m, d, inertia = _pendulum(1)
    restoring = m * G * d
    assert math.isclose(2 * kappa * restoring / omega_0, damping, rel_tol=0.02)
    assert math.isclose(restoring / omega_0 ** 2, inertia, rel_tol=0.02)


# ------------------------------------------------------------------------------------------------
# independent implementations
# ------------------------------------------------------------------------------------------------

def _lopsided():
    """The hanging crane with its centres of mass off the link's axis and pin 2 off pin 1's line: the pins'
    mass matrix couples them."""
    return _crane(rotator_com_mm="[30.0, 20.0, -150.0]", gripper_com_mm="[40.0, -25.0, -550.0]",
                  pin2_at_mm="[10.0, 5.0, -150.0]", link_com_mm="[5.0, -5.0, -75.0]")


def _random_rotation(rng):
    return pin.Quaternion(rng.normal(size=4) / np.linalg.norm(rng.normal(size=4))).normalized().matrix()


def test_pinocchio_hybrid_dynamics_match_casadi_at_1000_random_states():
    crane = _lopsided()
    f = symbolic_passive_accelerations(crane)
    rng = np.random.default_rng(21)
    worst = 0.0
    for _ in range(1000):
        qa, va, aa = rng.normal(size=5), rng.normal(size=5), rng.normal(size=5)
        qp, vp = rng.normal(size=2), rng.normal(size=2)
        state = BaseState(_random_rotation(rng), rng.normal(size=6), rng.normal(size=6))
        numeric = passive_accelerations(crane, qa, va, aa, qp, vp, state)
        symbolic = np.asarray(f(qa, va, aa, qp, vp, state.velocity, state.acceleration,
                                state.gravity_in_base())).ravel()
        worst = max(worst, float(np.max(np.abs(numeric - symbolic)) / (1.0 + np.max(np.abs(symbolic)))))
    assert worst < 1e-9
    # the pendulum line of the symbolic dynamics against Pinocchio's subtree centre of mass (`swing_angle`)
    line = np.asarray(symbolic_hybrid_dynamics(crane)(qa, va, aa, qp, vp, state.velocity, state.acceleration,
                                                      state.gravity_in_base())[2]).ravel()
    g = state.gravity_in_base()
    assert math.isclose(math.acos(line @ g / np.linalg.norm(line) / np.linalg.norm(g)),
                        swing_angle(crane, crane.hanging.full(qa, qp), g, work_buffers(crane, None)), rel_tol=1e-9)
    M = pin.crba(crane.hanging.model, crane.hanging.model.createData(), crane.hanging.full(qa, qp))
    assert abs(M[5, 6]) > 1.0          # the pins are coupled: the test sees M_pp's off-diagonal


def test_check_forces_with_swing_match_a_free_flyer_rnea_of_the_urdf():
    """Along a random motion on a moving deck from a random initial swing: the check's cylinder forces are the
    rod forces of Pinocchio's RNEA on the crane's own URDF with a free flyer at the base and the swing states
    the check simulated; and its pins carry no torque but their damping."""
    crane = _lopsided()
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 10.0, 1000)
    w = rng.uniform(0.3, 1.5, size=5)
    ph = rng.uniform(0, 2 * math.pi, size=5)
    amp = np.r_[0.3, 0.1, 0.1, 0.3, 0.3]
    mid = np.r_[0.0, 0.25, 0.6, 0.9, 0.9]
    q = mid + amp * np.sin(w * t[:, None] + ph)
    v = amp * w * np.cos(w * t[:, None] + ph)
    a = -amp * w ** 2 * np.sin(w * t[:, None] + ph)
    n = len(t)
    roll = 0.05 * np.sin(0.9 * t)
    rot = np.array([pin.utils.rotate("x", r) for r in roll])
    vel = np.zeros((n, 6)); acc = np.zeros((n, 6))
    vel[:, 3], acc[:, 3] = 0.045 * np.cos(0.9 * t), -0.0405 * np.sin(0.9 * t)
    vel[:, 2], acc[:, 2] = 0.5 * np.cos(0.7 * t), -0.35 * np.sin(0.7 * t)
    base = BaseMotion(t, np.zeros((n, 3)), rot, vel, acc)
    report = check_trajectory(crane, t, q, v, a, base, initial_swing=(np.r_[-0.5, 0.1], np.r_[0.2, -0.1]))
    sw = report.swing
    full = pin.buildModelFromXML(crane.urdf)
    ff = pin.Model()
    j = ff.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "deck")
    ff.addFrame(pin.Frame("deck_body", j, pin.SE3.Identity(), pin.FrameType.BODY))
    model = pin.appendModel(ff, full, ff.getFrameId("deck_body"), pin.SE3.Identity())
    model.gravity = pin.Motion(np.r_[0, 0, -G, 0, 0, 0])
    data = model.createData()
    names = list(model.names[2:])
    ia = [names.index(x) for x in crane.joint_names]
    ip = [names.index(x) for x in crane.passive_joint_names]
    damping = np.r_[400.0, 400.0]
    tau = np.empty((n, 5))
    for i in range(n):
        x, dx, ddx = np.zeros(7), np.zeros(7), np.zeros(7)
        x[ia], x[ip] = q[i], sw.q[i]
        dx[ia], dx[ip] = v[i], sw.v[i]
        ddx[ia], ddx[ip] = a[i], sw.a[i]
        quat = pin.Quaternion(rot[i]).coeffs()
        out = pin.rnea(model, data, np.r_[0, 0, 0, quat, x], np.r_[vel[i], dx], np.r_[acc[i], ddx])[6:]
        tau[i] = out[ia]
        np.testing.assert_allclose(out[ip], -damping * sw.v[i], atol=1e-7 * (1 + np.abs(out).max()))
    lim = crane.default_data().limits
    forces = lim.rod_forces(q, tau, transmissions=report.loads.transmission)
    np.testing.assert_allclose(report.loads.force, forces, rtol=1e-9, atol=1e-6)
    assert np.max(np.abs(sw.q[:, 0] - sw.q[0, 0])) > 0.05      # it did swing


def test_residual_swing_limit_by_hand():
    """`load.swing`: the residual's largest share of its bounds (0.5 deg and 1.5 deg/s per pin), by hand."""
    assert RESIDUAL_SWING_ANGLE == pytest.approx(math.radians(0.5))
    assert RESIDUAL_SWING_RATE == pytest.approx(math.radians(1.5))
    angle, rate = np.radians([0.2, -0.4]), np.radians([0.3, 0.9])
    assert residual_swing_use(angle, rate) == pytest.approx(0.8)          # the second pin's 0.4 of 0.5 deg
    assert residual_swing_use(angle, np.radians([0.3, -3.0])) == pytest.approx(2.0)   # 3 of 1.5 deg/s
