"""The OCP's assembled derivatives (`planner.structured_nlp`) against CasADi's own derivatives of the same
NLP as one expanded expression, calm and at sea, with every kind of block (keep-out boxes, the energy and
peak slacks), compiled and not; and the compiled blocks against the uncompiled ones to 1e-12."""
from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from liftplan.models.compiled import compilation_disabled
from liftplan.planner.lift import _sea_record, read_lift
from liftplan.planner.ocp import LiftOCP
from liftplan.planner.path import KeepOutBox
from liftplan.planner.timing import PLANNING_SHARE


@pytest.fixture(scope="module")
def lift():
    return read_lift()


def _ocp(lift, sea: bool, compile: bool, N: int = 6):
    case = lift if sea else dataclasses.replace(lift, sea=None)
    box = KeepOutBox("deckhouse", np.array([-9.0, -9.0, -5.0]), np.array([-6.0, -6.0, -2.0]))
    ocp = LiftOCP(case.crane, case.pickup, case.transport, N=N, base=_sea_record(case, 60.0) if sea else None,
                  horizon=60.0 if sea else None, keep_out=(box,), capacity_factor=PLANNING_SHARE, compile=compile)
    duration = 8.0
    t = np.linspace(0, duration, 50)
    s = (1 - np.cos(np.pi * t / duration)) / 2
    q = case.pickup + s[:, None] * (case.transport - case.pickup)
    v = np.gradient(q, t, axis=0)
    ocp.warm_start(t, q, v, np.gradient(v, t, axis=0))
    return ocp


def _point(problem, rng):
    """A random x near the warm start's scale, p from the base samples, random multipliers."""
    nlp = problem.nlp
    x = rng.uniform(-0.5, 0.5, nlp.nx)
    x[problem.layout.blocks["T"][0]] = 7.5
    return x, nlp.parameters(), rng.uniform(0.1, 1.0), rng.normal(size=nlp.ng)


@pytest.mark.parametrize("sea", [False, True])
@pytest.mark.parametrize("objective", ["time", "weighted"])
def test_assembled_derivatives_equal_casadis_own(lift, sea, objective):
    """jac_g and hess_lag built from the blocks equal CasADi's Jacobian and Hessian of the whole NLP (the
    objective's curvature included), entry by entry and in their sparsity, at random points."""
    ocp = _ocp(lift, sea, compile=False)
    weights = {"time": 1.0, "energy": 0.3, "peak": 0.2} if objective == "weighted" else None
    problem = ocp._problem(objective, weights, 10, 0)
    ocp._set_base(problem, 7.0)
    nlp = problem.nlp.nlp
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", problem.nlp.ng)
    whole = ca.Function("whole", [nlp["x"], nlp["p"], lam_f, lam_g],
                        [ca.jacobian(nlp["g"], nlp["x"]),
                         ca.triu(ca.hessian(lam_f * nlp["f"] + ca.dot(lam_g, nlp["g"]), nlp["x"])[0])]).expand()
    rng = np.random.default_rng(4)
    for _ in range(3):
        x, p, lf, lg = _point(problem, rng)
        J_ref, H_ref = (np.asarray(ca.densify(m)) for m in whole(x, p, lf, lg))
        _, J = problem.nlp.jac_g(x, p)
        H = problem.nlp.hess_lag(x, p, lf, lg)
        np.testing.assert_allclose(np.asarray(ca.densify(J)), J_ref, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(np.asarray(ca.densify(H)), H_ref, rtol=1e-10, atol=1e-10)


@pytest.mark.skipif(compilation_disabled(), reason="needs a C compiler and compilation enabled")
@pytest.mark.parametrize("sea", [False, True])
def test_compiled_blocks_equal_uncompiled(lift, sea):
    """The compiled path gives the same rows, Jacobian and Hessian as the uncompiled one to 1e-12."""
    problems = []
    for compile in (False, True):
        ocp = _ocp(lift, sea, compile=compile)
        problems.append(ocp._problem("time", None, 10, 0))
        ocp._set_base(problems[-1], 7.0)
    plain, fast = problems
    assert fast.nlp.compiled and not plain.nlp.compiled
    rng = np.random.default_rng(7)
    for _ in range(5):
        x, p, lf, lg = _point(plain, rng)
        for a, b in zip(plain.nlp.jac_g(x, p), fast.nlp.jac_g(x, p)):
            np.testing.assert_allclose(np.asarray(ca.densify(b)), np.asarray(ca.densify(a)), rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(np.asarray(ca.densify(fast.nlp.hess_lag(x, p, lf, lg))),
                                   np.asarray(ca.densify(plain.nlp.hess_lag(x, p, lf, lg))), rtol=1e-12, atol=1e-13)


@pytest.mark.skipif(compilation_disabled(), reason="needs a C compiler and compilation enabled")
@pytest.mark.parametrize("sea", [False, True])
def test_every_compiled_block_equals_its_casadi_function_at_1000_states(lift, sea, tmp_path, monkeypatch):
    """Each block's rows, Jacobian and Hessian, compiled (into an empty cache) and as CasADi evaluates it,
    at 1000 random local states, parameters and multipliers: equal to 1e-12 relative."""
    from liftplan.models.compiled import external_functions
    from liftplan.planner.structured_nlp import block_derivatives

    monkeypatch.setenv("LIFTPLAN_CACHE", str(tmp_path))
    problem = _ocp(lift, sea, compile=False)._problem("weighted", {"energy": 0.1, "peak": 0.1}, 10, 0)
    rng = np.random.default_rng(11)
    count = 1000
    for family in problem.families:
        triple, _, _ = block_derivatives(family.function)
        compiled = external_functions(triple, f"test_{family.name}", force=True)
        assert all(f.class_name() == "External" for f in compiled)
        nw, n_p = family.function.size1_in(0), family.function.size1_in(1)
        W = rng.uniform(-0.5, 0.5, (nw, count))
        W[np.where(family.index[:, 0] == problem.layout.blocks["T"][0])[0], :] = rng.uniform(5, 10, count)
        P = rng.normal(size=(n_p, count))
        P[-1] = family.params[-1, 0]             # 1/N, the last parameter of every block
        L = rng.normal(size=(family.rows, count))
        for plain, fast, args in zip(triple, compiled, ((W, P), (W, P), (W, P, L))):
            a = np.asarray(plain.map(count)(*args))
            b = np.asarray(fast.map(count)(*args))
            assert np.all(np.isfinite(a)), family.name
            np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12 * max(1.0, float(np.max(np.abs(a)))))


@pytest.mark.skipif(compilation_disabled(), reason="needs a C compiler and compilation enabled")
def test_one_library_serves_every_interval_count(lift, tmp_path, monkeypatch):
    """1/N is a parameter of the blocks, not a constant of their code: another N compiles nothing new."""
    monkeypatch.setenv("LIFTPLAN_CACHE", str(tmp_path))
    libraries = []
    for N in (6, 9):
        _ocp(lift, True, compile=True, N=N)._problem("time", None, 10, 0)
        libraries.append(sorted(p.name for p in (tmp_path / "compiled").glob("*.so")))
    assert libraries[0] == libraries[1] and len(libraries[0]) >= 4, libraries
