"""The paper's (alpha, phi) Lagrange model against Pinocchio.

1. For the crane reduced to the paper's assumptions (slew and telescope locked, boom mass brought to C,
   column mass to K, plus their own inertias), Pinocchio's mass matrix, Coriolis/centrifugal and gravity
   terms equal the closed forms of `models.lagrange` (eqs. 11, 12, 17, 18).
2. The reduction of the real crane (eqs. 3-8, weights by Varignon) keeps gravity and the boom's
   own-rotation inertia M22 exact, and the cylinder transmissions by virtual work (eq. 13) equal the
   Pinocchio frame-Jacobian ones.
"""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from liftplan.models.lagrange import LagrangeModel


def paper_pinocchio_model(lm: LagrangeModel) -> pin.Model:
    """A Pinocchio model built directly from the paper's assumptions: point mass m_K at K with the column's
    own inertia J_O, point mass m_C at C with the boom's own inertia J_B, both joints turning about -y."""
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0, 0, -lm.g, 0, 0, 0]))
    axis = np.array([0.0, -1.0, 0.0])
    column = model.addJoint(0, pin.JointModelRevoluteUnaligned(axis),
                            pin.SE3(pin.rpy.rpyToMatrix(0, lm.alpha_0, 0), np.array([lm.O[0], 0, lm.O[1]])), "alpha")
    model.appendBodyToJoint(column, pin.Inertia(lm.m_K, np.array([0, 0, lm.L_K]), np.diag([0, lm.J_O, 0])),
                            pin.SE3.Identity())
    # boom frame: x along K->C, at the angle phi_0 from K->O at phi = 0
    boom = model.addJoint(column, pin.JointModelRevoluteUnaligned(axis),
                          pin.SE3(pin.rpy.rpyToMatrix(0, math.pi / 2 - lm.phi_0, 0), np.array([0, 0, lm.L_K])), "phi")
    model.appendBodyToJoint(boom, pin.Inertia(lm.m_C, np.array([lm.L, 0, 0]), np.diag([0, lm.J_B, 0])),
                            pin.SE3.Identity())
    return model


def pinocchio_terms(model, q, qd):
    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(model, data, q)
    c = pin.rnea(model, data, q, qd, np.zeros(2)) - g
    return M, c, g


def close(a, b, tol=1e-9):
    return float(np.max(np.abs(a - b))) <= tol * max(1.0, float(np.max(np.abs(b))))


def random_paper_models(rng, count):
    for _ in range(count):
        yield LagrangeModel.point_masses(O=rng.uniform(-1, 1, 2), L_K=rng.uniform(1, 4), alpha_0=rng.uniform(-0.5, 0.5),
                                         L=rng.uniform(2, 10), phi_0=rng.uniform(0.2, 1.5), m_K=rng.uniform(50, 800),
                                         J_O=rng.uniform(0, 300), m_C=rng.uniform(200, 3000), J_B=rng.uniform(0, 2000))


def test_paper_model_equals_pinocchio_for_point_masses(crane):
    rng = np.random.default_rng(0)
    reduced = LagrangeModel.from_crane(crane, telescopes=(1.2, 0.4))
    models = [LagrangeModel.point_masses(O=reduced.O, L_K=reduced.L_K, alpha_0=reduced.alpha_0, L=reduced.L,
                                         phi_0=reduced.phi_0, m_K=reduced.m_K, J_O=reduced.J_O, m_C=reduced.m_C,
                                         J_B=reduced.J_B)]
    models += list(random_paper_models(rng, 4))
    checked = 0
    for lm in models:
        model = paper_pinocchio_model(lm)
        for _ in range(25):
            q, qd = rng.uniform(-1.5, 2.5, 2), rng.normal(scale=0.5, size=2)
            M, c, g = pinocchio_terms(model, q, qd)
            assert close(lm.mass_matrix(q), M)
            assert close(lm.coriolis(q, qd), c)
            assert close(lm.gravity(q), g)
            qdd = rng.normal(size=2)
            assert close(lm.inverse_dynamics(q, qd, qdd), pin.rnea(model, model.createData(), q, qd, qdd))
            checked += 1
    assert checked >= 100


def test_coriolis_moment_is_the_papers_eq_17():
    """Only the column turning and the boom turning together: the alpha equation carries 2 h alpha' phi'."""
    lm = LagrangeModel.point_masses(O=(0, 0), L_K=2.0, alpha_0=0.0, L=5.0, phi_0=math.pi / 2, m_K=100, J_O=0,
                                    m_C=1000, J_B=0)
    q = np.array([0.0, 0.0])          # beta = 90 deg: h = m_C L_K L
    c = lm.coriolis(q, np.array([0.2, 0.3])) - lm.coriolis(q, np.array([0.0, 0.3]))
    assert math.isclose(c[0], 2 * 1000 * 2.0 * 5.0 * 0.2 * 0.3)


@pytest.mark.parametrize("telescopes", [(0.0, 0.0), (0.9, 0.3), (1.8, 1.8)])
def test_reduction_of_the_real_crane(crane, telescopes):
    """Slew and sections locked: gravity (weights by Varignon) and M22 are exact, M11 and M12 are the paper's
    approximation (masses brought by kinetic energy in the boom's own rotation only)."""
    lm = LagrangeModel.from_crane(crane, telescopes=telescopes)
    q_lock = crane.neutral()
    q_lock[3:] = telescopes
    locked = [crane.model.getJointId(n) for n in ("slew", "tele_middle", "tele_inner")]
    reduced = pin.buildReducedModel(crane.model, locked, q_lock)
    rng = np.random.default_rng(4)
    data = crane.make_data()
    for _ in range(20):
        q = rng.uniform(crane.lower[1:3], crane.upper[1:3])
        M, _, g = pinocchio_terms(reduced, q, np.zeros(2))
        assert close(lm.gravity(q), g)
        assert math.isclose(lm.mass_matrix(q)[1, 1], M[1, 1], rel_tol=1e-9)
        # the approximation stays within 15 % on the column's inertia for this crane
        assert abs(lm.mass_matrix(q)[0, 0] / M[0, 0] - 1) < 0.15
        q_full = q_lock.copy()
        q_full[1:3] = q
        pin_transmission = [cyl.transmission(crane, data, q_full)[cyl.joint_index] for cyl in crane.cylinders[:2]]
        assert np.allclose(lm.transmissions(q), pin_transmission, rtol=1e-9)
