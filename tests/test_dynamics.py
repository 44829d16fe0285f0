"""Dynamics with a moving base: Pinocchio (numeric) against the CasADi Newton-Euler (symbolic), and the
numeric result against Pinocchio's own free-flyer model driven along a base trajectory."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from liftplan.models.basemotion import BaseMotion, BaseState
from liftplan.models.crane import load_crane
from liftplan.models.dynamics import (forward_dynamics, inverse_dynamics, inverse_dynamics_derivatives, mass_matrix,
                             symbolic_forward_dynamics, symbolic_inverse_dynamics,
                             symbolic_payload_inverse_dynamics)

from conftest import example_robot_urdf
from liftplan.models.constants import STANDARD_GRAVITY


def random_states(crane, rng, count):
    lo = np.where(np.isfinite(crane.lower), crane.lower, -np.pi)
    hi = np.where(np.isfinite(crane.upper), crane.upper, np.pi)
    for _ in range(count):
        q = rng.uniform(lo, hi)
        v, a = rng.normal(size=crane.nq), rng.normal(size=crane.nq)
        base = BaseState(rotation=pin.exp3(rng.normal(scale=0.3, size=3)), velocity=rng.normal(size=6),
                         acceleration=rng.normal(size=6), position=rng.normal(size=3))
        yield q, v, a, base


def relative_error(x, y):
    return float(np.max(np.abs(x - y)) / max(1.0, float(np.max(np.abs(y)))))


@pytest.fixture(scope="module", params=["default_crane", "ur5", "double_pendulum_continuous"])
def any_crane(request, crane, ur5):
    if request.param == "default_crane":
        return crane
    if request.param == "ur5":
        return ur5
    return load_crane(example_robot_urdf("double_pendulum_description/urdf/double_pendulum_continuous.urdf"))


def test_symbolic_equals_numeric_with_moving_base(any_crane):
    f = symbolic_inverse_dynamics(any_crane)
    assert f.name_in() == ["q", "v", "a", "base_velocity", "base_acceleration", "base_gravity"]
    rng = np.random.default_rng(42)
    worst = 0.0
    for q, v, a, base in random_states(any_crane, rng, 200):
        tau = inverse_dynamics(any_crane, q, v, a, base)
        tau_sym = np.array(f(q, v, a, base.velocity, base.acceleration, base.gravity_in_base())).ravel()
        worst = max(worst, relative_error(tau_sym, tau))
    assert worst < 1e-9


@pytest.mark.parametrize("mass", [0.0, 400.0, 1125.0, 2500.0])
def test_payload_as_an_input_equals_pinocchio_with_that_load(crane, mass):
    """The payload an input of the symbolic dynamics (one function for every load, what the OCP's blocks
    compile once): Pinocchio's RNEA of the crane carrying that load (`Crane.with_load`, Pinocchio merging
    the link's inertia), with the base moving, at 100 random states."""
    f = symbolic_payload_inverse_dynamics(crane)
    loaded = crane.with_load(mass)
    rng = np.random.default_rng(int(mass))
    worst = 0.0
    for q, v, a, base in random_states(crane, rng, 100):
        tau = inverse_dynamics(loaded, q, v, a, base)
        tau_sym = np.array(f(q, v, a, base.velocity, base.acceleration, base.gravity_in_base(), mass)).ravel()
        worst = max(worst, relative_error(tau_sym, tau))
    assert worst < 1e-9


def test_symbolic_forward_dynamics_equals_numeric(any_crane):
    fd = symbolic_forward_dynamics(any_crane)
    rng = np.random.default_rng(7)
    for q, v, _, base in random_states(any_crane, rng, 50):
        tau = rng.normal(size=any_crane.nq) * 100
        a_num = forward_dynamics(any_crane, q, v, tau, base)
        a_sym = np.array(fd(q, v, tau, base.velocity, base.acceleration, base.gravity_in_base())).ravel()
        assert relative_error(a_sym, a_num) < 1e-9
        # and the accelerations reproduce the torques through the inverse dynamics
        assert relative_error(inverse_dynamics(any_crane, q, v, a_num, base), tau) < 1e-9


def test_symbolic_jacobians_equal_pinocchio_analytic_derivatives(crane):
    f = symbolic_inverse_dynamics(crane)
    q, v, a = (ca.SX.sym(s, crane.nq) for s in "qva")
    bv, ba, bg = ca.SX.sym("bv", 6), ca.SX.sym("ba", 6), ca.SX.sym("bg", 3)
    tau = f(q, v, a, bv, ba, bg)
    jac = ca.Function("id_jacobians", [q, v, a, bv, ba, bg], [ca.jacobian(tau, q), ca.jacobian(tau, v), ca.jacobian(tau, a)])
    rng = np.random.default_rng(3)
    for qn, vn, an, base in random_states(crane, rng, 20):
        dq, dv, M = inverse_dynamics_derivatives(crane, qn, vn, an, base)
        sq, sv, sa = (np.array(x) for x in jac(qn, vn, an, base.velocity, base.acceleration, base.gravity_in_base()))
        assert relative_error(sq, dq) < 1e-9
        assert relative_error(sv, dv) < 1e-9
        assert relative_error(sa, M) < 1e-9
        assert relative_error(M, mass_matrix(crane, qn)) < 1e-9


def test_fixed_base_is_level_gravity(crane):
    rng = np.random.default_rng(5)
    for q, v, a, _ in random_states(crane, rng, 10):
        level = BaseState()
        assert relative_error(inverse_dynamics(crane, q, v, a), inverse_dynamics(crane, q, v, a, level)) < 1e-12
        # a level base accelerating upwards at g doubles the weight: tau(2g) - tau(g) = gravity torque
        lift = BaseState(acceleration=np.array([0, 0, STANDARD_GRAVITY, 0, 0, 0]))
        static = inverse_dynamics(crane, q, 0 * q, 0 * q)
        assert relative_error(inverse_dynamics(crane, q, 0 * q, 0 * q, lift), 2 * static) < 1e-12


def _pose_trajectory(t):
    """A smooth base trajectory (position, rotation) written in closed form: heave, roll, pitch, yaw, surge."""
    position = np.array([0.3 * np.sin(0.7 * t), 0.2 * np.cos(0.5 * t), 1.5 * np.sin(0.9 * t + 0.3)])
    rpy = np.array([0.08 * np.sin(0.6 * t), 0.05 * np.sin(0.8 * t + 1.0), 0.02 * np.cos(0.3 * t)])
    return position, pin.rpy.rpyToMatrix(*rpy)


def _base_state_by_differences(t, h=1e-4):
    """Velocity and acceleration of the base by central differences of the pose: independent of the
    library's convention code. v = (log6(M(t)^-1 M(t+h)) - log6(M(t)^-1 M(t-h))) / 2h in LOCAL."""
    def se3(s):
        p, R = _pose_trajectory(s)
        return pin.SE3(R, p)

    def local_velocity(s):
        M0 = se3(s)
        return (pin.log6(M0.inverse() * se3(s + h)).vector - pin.log6(M0.inverse() * se3(s - h)).vector) / (2 * h)

    v = local_velocity(t)
    a = (local_velocity(t + h) - local_velocity(t - h)) / (2 * h)
    p, R = _pose_trajectory(t)
    return p, R, v, a


@pytest.mark.parametrize("which", ["default_crane", "ur5"])
def test_numeric_equals_pinocchio_free_flyer_model(which, crane, ur5, ur5_path):
    """The URDF loaded by Pinocchio with a free-flyer root, its root driven along a base trajectory whose
    velocity and acceleration come from finite differences of the pose, gives the same joint torques."""
    from liftplan.models.crane import default_crane_path, urdf_from_parameters
    from liftplan.models.params import read_parameters

    target = crane if which == "default_crane" else ur5
    if which == "default_crane":
        xml = urdf_from_parameters(read_parameters(default_crane_path()))
        ff = pin.buildModelFromXML(xml, pin.JointModelFreeFlyer())
    else:
        ff = pin.buildModelFromUrdf(str(ur5_path), pin.JointModelFreeFlyer())
    ff.gravity = pin.Motion(np.array([0, 0, -STANDARD_GRAVITY, 0, 0, 0]))
    data = ff.createData()
    rng = np.random.default_rng(11)
    times = np.linspace(0.0, 20.0, 30)
    for t, (q, v, a, _) in zip(times, random_states(target, rng, len(times))):
        p, R, vb, ab = _base_state_by_differences(t)
        quat = pin.Quaternion(R)
        q_ff = np.concatenate([p, quat.coeffs(), q])
        tau_ff = pin.rnea(ff, data, q_ff, np.concatenate([vb, v]), np.concatenate([ab, a]))[6:]
        tau = inverse_dynamics(target, q, v, a, BaseState(R, vb, ab, p))
        assert relative_error(tau, tau_ff) < 1e-6   # finite differences of the base pose: ~1e-8 accurate


def test_batched_calls_follow_a_base_motion(crane):
    rng = np.random.default_rng(2)
    states = list(random_states(crane, rng, 5))
    Q, V, A = (np.array([s[i] for s in states]) for i in range(3))
    bases = [s[3] for s in states]
    motion = BaseMotion(np.arange(5.0), [b.position for b in bases], [b.rotation for b in bases],
                        [b.velocity for b in bases], [b.acceleration for b in bases])
    batched = inverse_dynamics(crane, Q, V, A, motion)
    one_by_one = np.array([inverse_dynamics(crane, Q[i], V[i], A[i], bases[i]) for i in range(5)])
    assert np.allclose(batched, one_by_one, rtol=1e-12, atol=1e-9)


def test_symbolic_cylinder_kinematics_equals_pinocchio_jacobians(crane):
    """The OCP's cylinder kinematics (`models.limits`, CasADi path): lengths and dl/dq against Pinocchio's
    frame placements and Jacobians, and dl/dq against CasADi's own derivative of the length."""
    import casadi as ca

    from liftplan.models.limits import SYMBOLIC

    limits = crane.make_data().limits
    qs = ca.SX.sym("q", crane.nq)
    L, J = limits.kinematics(qs, SYMBOLIC)
    f = ca.Function("kin", [qs], [L, J, ca.jacobian(L, qs)])
    data = crane.make_data()
    rng = np.random.default_rng(9)
    for _ in range(20):
        q = rng.uniform(crane.lower, crane.upper)
        lengths, trans, exact = (np.array(x) for x in f(q))
        for i, cyl in enumerate(crane.cylinders):
            assert abs(lengths[i, 0] - cyl.length(crane, data, q)) < 1e-12
            row = cyl.transmission(crane, data, q)
            assert abs(trans[i, 0] - row[cyl.joint_index]) < 1e-12
            assert np.allclose(exact[i], row, atol=1e-12)


@pytest.mark.parametrize("roll, pitch, yaw", [(0.2, 0.0, 0.0), (0.0, -0.15, 0.0), (0.12, 0.09, 0.7)])
def test_gravity_in_the_axes_of_a_tilted_base(crane, roll, pitch, yaw):
    """A base rolled by phi about x, pitched by theta about y and turned by psi about z (R = Rz Ry Rx, x_E = R x_B)
    feels gravity g_B = R^T (0, 0, -g). Worked by hand: Rz^T leaves e_z alone (yaw does not tilt), Ry^T e_z is
    Ry's third row (-sin theta, 0, cos theta), and Rx^T turns that into (-sin theta, sin phi cos theta,
    cos phi cos theta): g_B = -g (-sin theta, sin phi cos theta, cos phi cos theta). Roll alone: the base's
    y axis R e_y = (0, cos phi, sin phi) rises, so gravity along it is -g sin phi; a bow-down pitch (theta > 0)
    pulls forward, +g sin theta along x. The static joint torques on that base (numeric and symbolic dynamics,
    each fed by `BaseMotion.gravity_in_base` / `BaseState`) equal Pinocchio's own RNEA of the fixed-base model
    whose gravity vector was set to g_B by hand."""
    g = STANDARD_GRAVITY
    cf, sf, ct, st, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    Rx = np.array([[1, 0, 0], [0, cf, -sf], [0, sf, cf]])
    Ry = np.array([[ct, 0, st], [0, 1, 0], [-st, 0, ct]])
    Rz = np.array([[cp, -sp, 0], [sp, cp, 0], [0, 0, 1]])
    R = Rz @ Ry @ Rx
    by_hand = -g * np.array([-st, sf * ct, cf * ct])
    state = BaseState(rotation=R)
    level = BaseState()
    motion = BaseMotion([0.0, 1.0], np.zeros((2, 3)), [np.eye(3), R], np.zeros((2, 6)), np.zeros((2, 6)))
    np.testing.assert_allclose(state.gravity_in_base(), by_hand, atol=1e-12)
    np.testing.assert_allclose(motion.gravity_in_base()[1], by_hand, atol=1e-12)
    np.testing.assert_allclose(motion.gravity_in_base()[0], level.gravity_in_base(), atol=1e-12)
    np.testing.assert_allclose(level.gravity_in_base(), [0.0, 0.0, -g], atol=0)

    rotated = pin.Model(crane.model)
    rotated.gravity = pin.Motion(np.concatenate([by_hand, np.zeros(3)]))
    data = rotated.createData()
    f = symbolic_inverse_dynamics(crane)
    rng = np.random.default_rng(4)
    for q, _, _, _ in random_states(crane, rng, 5):
        zero = np.zeros(crane.nq)
        reference = pin.rnea(rotated, data, q, zero, zero)
        assert relative_error(inverse_dynamics(crane, q, zero, zero, state), reference) < 1e-10
        tau_sym = np.array(f(q, zero, zero, np.zeros(6), np.zeros(6), motion.gravity_in_base()[1])).ravel()
        assert relative_error(tau_sym, reference) < 1e-10
        tau_state = np.array(f(q, zero, zero, np.zeros(6), np.zeros(6), state.gravity_in_base())).ravel()
        assert relative_error(tau_state, reference) < 1e-10
