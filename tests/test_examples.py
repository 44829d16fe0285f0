"""Every script in examples/ runs with --quick (in a subprocess, as a user would run it), so none rots."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("*.py"))
EXPECT = {  # a line each script must print: it did its job, not merely exit 0
    "crane_dynamics_at_sea.py": "largest change of joint torque/force by the sea",
    "plan_synchronous_lift.py": "PASS",
    "size_three_seas.py": "pump_flow_lpm",
    "bem_raos.py": "",   # prints a table, or says Capytaine is missing
    "online_deck_compensation.py": "compensated by alpha and phi",
    "operability_and_windows.py": "weather windows of at least 6 h",
}


def test_every_example_is_listed():
    assert {p.name for p in EXAMPLES} == set(EXPECT)


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script, tmp_path):
    args = [sys.executable, str(script), "--quick"]
    if script.name in ("plan_synchronous_lift.py", "operability_and_windows.py"):
        args += ["--out", str(tmp_path)]
    r = subprocess.run(args, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    assert EXPECT[script.name] in r.stdout
    if script.name == "plan_synchronous_lift.py":
        for name in ("plan.json", "report.md", "joints.png", "plan.html"):
            assert (tmp_path / name).stat().st_size > 0
    if script.name == "bem_raos.py":
        assert "heave BEM" in r.stdout or "Capytaine is not installed" in r.stdout
