"""models.compiled: one library per function source in the per-user cache, concurrent first uses safe, the
uncompiled fallback with the same interface."""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import casadi as ca
import numpy as np

from liftplan.models.compiled import compile_function


def _function():
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y", 2)
    return ca.Function("cache_probe", [x, y], [ca.sin(x) * y[0], ca.dot(x, x) + y[1]])


def test_concurrent_first_uses_share_one_library(tmp_path, monkeypatch):
    """Four first uses at once: one compilation (the others wait for it), one library, right values."""
    import subprocess

    from liftplan.models import compiled

    monkeypatch.setenv("LIFTPLAN_CACHE", str(tmp_path))
    monkeypatch.delenv("LIFTPLAN_NO_COMPILE", raising=False)
    calls = []
    real_run = subprocess.run

    def counting_run(command, *args, **kwargs):
        if "-o" in command:              # a compilation (not the compiler's --version)
            calls.append(command)
        return real_run(command, *args, **kwargs)

    monkeypatch.setattr(compiled.subprocess, "run", counting_run)
    f = _function()
    with ThreadPoolExecutor(4) as pool:
        made = list(pool.map(lambda _: compile_function(f), range(4)))
    assert all(m.compiled for m in made)
    assert len(calls) == 1, f"{len(calls)} compilations"
    files = sorted(p.name for p in (tmp_path / "compiled").iterdir() if not p.name.endswith(".lock"))
    assert len(files) == 1 and files[0].startswith("cache_probe_") and files[0].endswith(".so"), files
    x, y = np.array([0.3, -1.2, 2.0]), np.array([1.5, -0.25])
    for m in made:
        a, b = m(x, y)
        np.testing.assert_allclose(a, np.sin(x) * 1.5, rtol=1e-15)      # numpy, not CasADi, as the reference
        np.testing.assert_allclose(b, [x @ x - 0.25], rtol=1e-15)


def test_disabled_gives_the_same_function_uncompiled(tmp_path, monkeypatch):
    monkeypatch.setenv("LIFTPLAN_CACHE", str(tmp_path))
    monkeypatch.setenv("LIFTPLAN_NO_COMPILE", "1")
    m = compile_function(_function())
    assert not m.compiled and not (tmp_path / "compiled").exists()
    a, b = m(np.array([0.3, -1.2, 2.0]), np.array([1.5, -0.25]))
    np.testing.assert_allclose(a, np.sin([0.3, -1.2, 2.0]) * 1.5, rtol=1e-15)


def test_a_broken_compiler_warns_and_runs_uncompiled(tmp_path, monkeypatch):
    """A compiler that fails: one warning, and the same function evaluated by CasADi, with the same values."""
    import warnings

    monkeypatch.setenv("LIFTPLAN_CACHE", str(tmp_path))
    monkeypatch.delenv("LIFTPLAN_NO_COMPILE", raising=False)
    monkeypatch.setenv("CC", "false")              # /bin/false: exits 1 whatever it is given
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = compile_function(_function())
    assert not m.compiled
    assert [str(w.message) for w in caught if "compiling cache_probe failed" in str(w.message)], caught
    a, _ = m(np.array([0.3, -1.2, 2.0]), np.array([1.5, -0.25]))
    np.testing.assert_allclose(a, np.sin([0.3, -1.2, 2.0]) * 1.5, rtol=1e-15)
