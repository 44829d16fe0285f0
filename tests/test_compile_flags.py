"""The C compiler's optimisation level (LIFTPLAN_COMPILE_OPT): checked, and part of a library's identity."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from liftplan.models import compiled
from liftplan.models.errors import LiftplanError


def _function() -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function("flags_probe", [x], [ca.sin(x) * ca.cos(x[0]) + x ** 3])


def test_each_level_its_own_library_and_the_same_values(monkeypatch, tmp_path):
    """-O0 and -O1 build two libraries (the flags are hashed: a cache never hands one out for the other) that
    compute the same values as CasADi's own evaluation."""
    monkeypatch.setenv("LIFTPLAN_CACHE", str(tmp_path))
    monkeypatch.delenv("LIFTPLAN_NO_COMPILE", raising=False)
    f = _function()
    x = np.array([0.3, -1.2, 2.0])
    expected = np.asarray(f(x), float).ravel()
    libraries = []
    for level in ("-O0", "-O1"):
        monkeypatch.setenv("LIFTPLAN_COMPILE_OPT", level)
        assert compiled.compile_flags()[0] == level
        made = compiled.compile_function(f)
        assert made.compiled
        libraries.append(made.library)
        np.testing.assert_allclose(made(x)[0], expected, rtol=1e-14, atol=1e-14)
    assert libraries[0] != libraries[1]
    assert sorted(p.name for p in (tmp_path / "compiled").glob("*.so")) == sorted(p.name for p in libraries)


@pytest.mark.parametrize("level", ["-O3", "O1", "-Ofast", "-O1 -ffast-math"])
def test_an_unknown_level_is_refused_by_name(monkeypatch, level):
    monkeypatch.setenv("LIFTPLAN_COMPILE_OPT", level)
    with pytest.raises(LiftplanError, match="LIFTPLAN_COMPILE_OPT") as info:
        compiled.compile_flags()
    assert "-O0, -O1, -O2" in str(info.value)


def test_unset_is_the_plans_level(monkeypatch):
    monkeypatch.delenv("LIFTPLAN_COMPILE_OPT", raising=False)
    assert compiled.compile_flags() == (compiled.OPTIMISATION, "-fPIC", "-shared")
