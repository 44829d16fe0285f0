"""Every script in examples/ runs with --quick (in a subprocess, as a user would run it), so none rots."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from liftplan.models.seakeeping.bem import capytaine_available

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("*.py"))
EXPECT = {  # a line each script must print: it did its job, not merely exit 0
    "crane_dynamics_at_sea.py": "largest change of joint torque/force by the sea",
    "plan_synchronous_lift.py": "PASS",
    "size_three_seas.py": "pump_flow_lpm",
    # the BEM table where Capytaine is installed (as in this environment), else the reason it is skipped
    "bem_raos.py": "heave BEM" if capytaine_available() else "Capytaine is not installed",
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
    if script.name == "bem_raos.py" and capytaine_available():
        _check_bem_table(r.stdout)


def _check_bem_table(stdout: str) -> None:
    """The BEM RAOs beside the strip estimates: one row per frequency (4 with --quick). In the longest waves
    the barge follows the surface: heave RAO -> 1 as omega -> 0 (Journee & Massie 6.3), in both columns."""
    rows = [line.split("|") for line in stdout.splitlines() if line.count("|") == 3 and "BEM" not in line]
    table = [[float(x) for x in "".join(cells).split()] for cells in rows]
    assert len(table) == 4 and all(len(row) == 7 for row in table), stdout
    omega, heave_bem, heave_strip = (np.array([row[i] for row in table]) for i in (0, 1, 2))
    assert np.all(np.diff(omega) > 0) and omega[0] <= 0.35
    assert heave_bem[0] == pytest.approx(1.0, abs=0.05) and heave_strip[0] == pytest.approx(1.0, abs=0.05)
    assert heave_bem[-1] < 0.2 * heave_bem[0]                  # short waves average out over the 80 m hull
