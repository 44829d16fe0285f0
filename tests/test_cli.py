"""The planning commands end to end: plan.json written and readable by `check`, bad lift files exit 2."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from liftplan.planner.lift import default_lift_file

REPO = Path(__file__).resolve().parent.parent


def run(*args, cwd=REPO):
    return subprocess.run([sys.executable, "-m", "liftplan", *args], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan")
    result = run("plan", "--method", "toppra", "-o", str(out / "plan.json"), "--report", str(out / "report.md"))
    assert result.returncode == 0, result.stderr
    return out, result


def test_plan_writes_a_plan_that_check_passes(planned):
    out, result = planned
    doc = json.loads((out / "plan.json").read_text())
    assert doc["format"] == "liftplan.plan/2" and doc["method"] == "toppra"
    n = len(doc["t"])
    assert len(doc["q"]) == n and len(doc["limits_active"]) == n and len(doc["base_motion"]["t"]) == n
    assert set(doc["cylinders"]) == {"column_cylinder", "boom_cylinder", "telescope_middle", "telescope_inner"}
    assert "lift time" in result.stdout
    check = run("check", str(out / "plan.json"), "--json")
    assert check.returncode == 0, check.stdout + check.stderr
    assert json.loads(check.stdout)["ok"] is True
    assert "Lift plan" in (out / "report.md").read_text()


@pytest.mark.parametrize("edit, key", [
    (("[limits]", "[limits]\ncolour = 1"), "limits.colour"),
    (("phi_deg = 80.0", "phi_deg = 170.0"), "transport.phi_deg"),
    (("hs_m = 2.0", "hs_m = -2.0"), "sea.hs_m"),
    (("alpha_deg = 40.0", "alpha_rad = 0.7"), "transport.alpha_rad"),
])
def test_bad_lift_file_exits_2(tmp_path, edit, key):
    text = default_lift_file().read_text()
    assert edit[0] in text
    path = tmp_path / "lift.toml"
    path.write_text(text.replace(edit[0], edit[1], 1))
    result = run("plan", str(path), "-o", str(tmp_path / "plan.json"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert key in result.stderr and str(path) in result.stderr
    assert not (tmp_path / "plan.json").exists()


def test_infeasible_lift_exits_1_and_names_the_limit(tmp_path):
    path = tmp_path / "lift.toml"
    # 1.5 x the rated load (the most a lift file may ask) with half of every capacity: the cylinders cannot
    # hold the load still, in any sea
    path.write_text(default_lift_file().read_text().replace("load_kg = 1000.0", "load_kg = 1500.0")
                    .replace("gridpoints = 200", "gridpoints = 200\ncapacity_factor = 0.5"))
    result = run("plan", str(path), "-o", str(tmp_path / "plan.json"))
    assert result.returncode == 1
    # the report is human text on stderr (JSON on stdout with --json: tests/test_infeasibility.py)
    assert "infeasible" in result.stderr and "cylinder" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "plan.json").exists()


def test_sea_json():
    result = run("sea", "--hs", "3", "--tp", "10", "--heading", "150", "--pedestal-mm", "20000", "5000", "5000", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert abs(report["wave"]["hs_from_m0_m"] - 3.0) < 0.03
    assert report["crane_base"]["vertical_acceleration_m_s2"] > 0
    bad = run("sea", "--hs", "-1", "--tp", "10")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def test_sea_pedestal_in_mm_and_the_rao_source():
    """`sea --pedestal-mm` (mm, as in lift files) gives the report `--pedestal` (metres, deprecated) gave;
    metres in the mm option exit 2; `--json` names the RAO source in use (the analytic barge by default)."""
    mm = run("sea", "--hs", "3", "--tp", "10", "--pedestal-mm", "20000", "5000", "5000", "--json")
    m = run("sea", "--hs", "3", "--tp", "10", "--pedestal", "20", "5", "5", "--json")
    assert mm.returncode == 0 and m.returncode == 0 and mm.stdout == m.stdout
    assert "deprecated" in m.stderr and "--pedestal-mm" in m.stderr and "deprecated" not in mm.stderr
    report = json.loads(mm.stdout)
    assert report["pedestal_m"] == [20.0, 5.0, 5.0]
    assert report["rao_source"].startswith("analytic box barge")
    bem = json.loads(run("sea", "--hs", "3", "--tp", "10", "--vessel", "default-bem", "--json").stdout)
    assert bem["rao_source"].startswith("Capytaine BEM") and "default_barge_bem_rao.csv" in bem["rao_source"]
    wrong = run("sea", "--pedestal-mm", "20", "5", "5")
    assert wrong.returncode == 2 and "key '--pedestal-mm'" in wrong.stderr and "metres typed into an mm key" in wrong.stderr


def test_report_names_the_vessel_rao_source(planned):
    out, _ = planned
    assert "- vessel RAOs: the analytic default box barge" in (out / "report.md").read_text()


def test_check_against_another_crane_notes_both_hashes(planned, tmp_path):
    """`check --crane OTHER`: a note on stderr naming both files' sha256; the plan's own crane file: none."""
    import hashlib

    from liftplan.models.crane import default_crane_path

    out, _ = planned
    own_text = default_crane_path().read_text()
    other = tmp_path / "bigger.toml"
    other.write_text(own_text.replace("pump_flow_lpm = 150.0", "pump_flow_lpm = 180.0", 1))
    result = run("check", str(out / "plan.json"), "--crane", str(other))
    assert result.returncode in (0, 1)
    notes = [line for line in result.stderr.splitlines() if line.startswith("liftplan: note: ")]
    assert len(notes) == 1, result.stderr
    for text in (other.read_text(), own_text):
        assert hashlib.sha256(text.encode()).hexdigest() in notes[0]
    same = run("check", str(out / "plan.json"), "--crane", str(default_crane_path()))
    assert same.returncode == 0 and "note" not in same.stderr, same.stderr
