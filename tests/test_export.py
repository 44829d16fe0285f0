"""`liftplan export`: a plan as a controller takes it. The joint trajectory, read back and interpolated as a
controller does (a quintic between points from their position, velocity and acceleration), reproduces the
plan's motion: exactly a minimum-jerk quintic (closed form), and a toppra plan at its own samples; the
cylinders' valve flow references by hand from the crane file's areas; byte-identical exports; bad input."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from liftplan.planner.cli import main
from liftplan.planner.check import check_trajectory
from liftplan.planner.export import quintic_sample
from liftplan.planner.planfile import plan_document, read_plan, write_plan

DURATION = 4.0


def minimum_jerk(q0, q1, t):
    """q0 + (q1 - q0) (10 s^3 - 15 s^4 + 6 s^5), s = t / DURATION, and its two derivatives (closed form)."""
    s = (np.asarray(t, float) / DURATION)[:, None]
    d = np.asarray(q1) - np.asarray(q0)
    return (q0 + d * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5), d * (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / DURATION,
            d * (60 * s - 180 * s ** 2 + 120 * s ** 3) / DURATION ** 2)


@pytest.fixture(scope="module")
def quintic_plan(tmp_path_factory, crane):
    """A plan of a minimum-jerk motion sampled at 9 points only (its samples are the closed form's)."""
    q0 = crane.neutral()
    q1 = q0 + np.array([0.3, 0.2, 0.3, 0.5, 0.4])
    t = np.linspace(0.0, DURATION, 9)
    q, v, a = minimum_jerk(q0, q1, t)
    doc = plan_document(check_trajectory(crane, t, q, v, a, load_kg=500.0), "test", v, a)
    return write_plan(tmp_path_factory.mktemp("export") / "quintic.json", doc), (q0, q1)


def read_back(path):
    """The exported JointTrajectory's times and states, as a controller reads them."""
    text = path.read_text()
    msg = yaml.safe_load(text) if path.suffix == ".yaml" else json.loads(text)
    t = np.array([p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in msg["points"]])
    q, v, a = (np.array([p[k] for p in msg["points"]]) for k in ("positions", "velocities", "accelerations"))
    return msg, t, q, v, a


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_a_quintic_plan_comes_back_exactly(quintic_plan, tmp_path, suffix):
    path, (q0, q1) = quintic_plan
    out = tmp_path / f"trajectory{suffix}"
    assert main(["export", str(path), "--format", "joint-trajectory", "--rate", "50", "-o", str(out)]) == 0
    msg, t, q, v, a = read_back(out)
    assert msg["joint_names"] == ["slew", "alpha", "phi", "tele_middle", "tele_inner"]
    np.testing.assert_allclose(t, np.arange(201) / 50.0, atol=1e-9)
    dense = np.linspace(0.0, DURATION, 1601)
    for got, want in zip(quintic_sample(t, q, v, a, dense), minimum_jerk(q0, q1, dense)):
        np.testing.assert_allclose(got, want, atol=1e-9)


def test_a_toppra_plan_at_its_own_samples(plan_path, tmp_path):
    """The demo's toppra plan exported at 100 Hz, interpolated again between the exported points: its own
    samples within 1e-6 rad or m, but where the plan's acceleration jumps (a point carries one acceleration;
    a plan with jumps is not yet executable, issue 22)."""
    out = tmp_path / "t.json"
    assert main(["export", str(plan_path), "--format", "joint-trajectory", "--rate", "100", "-o", str(out)]) == 0
    _, t, q, v, a = read_back(out)
    plan = read_plan(plan_path)
    again = quintic_sample(t, q, v, a, plan.t - plan.t[0])[0]
    err = np.abs(again - plan.q).max(axis=1)
    assert np.median(err) < 1e-6 and err.max() < 1e-4


def test_valve_flow_references_by_hand(quintic_plan, tmp_path, crane):
    """tele_middle alone, out and back: its valve flow reference is A1 l' extending and -A2 |l'| retracting
    (80/56 mm from the crane file: A1 = pi 0.08^2 / 4 = 5.0265e-3, A2 = pi (0.08^2 - 0.056^2) / 4 = 2.5635e-3 m^2), l' = q' (the cylinder lies along its
    section), in l/min."""
    q0 = crane.neutral()
    q1 = q0.copy()
    j = crane.joint_names.index("tele_middle")
    q1[j] += 1.0
    t = np.linspace(0.0, DURATION, 41)
    q, v, a = minimum_jerk(q0, q1, t)
    doc = plan_document(check_trajectory(crane, t, q, v, a), "test", v, a)
    path = write_plan(tmp_path / "tele.json", doc)
    out = tmp_path / "c.csv"
    assert main(["export", str(path), "--format", "cylinders", "--rate", "20", "-o", str(out)]) == 0
    rows = np.genfromtxt(out, delimiter=",", names=True)
    cyl = crane.cylinder("telescope_middle")
    A1, A2 = math.pi * cyl.bore ** 2 / 4, math.pi * (cyl.bore ** 2 - cyl.rod ** 2) / 4
    assert A1 == pytest.approx(5.0265e-3, rel=1e-4) and A2 == pytest.approx(2.5635e-3, rel=1e-4)
    speed = minimum_jerk(q0, q1, rows["t_s"])[1][:, j]
    np.testing.assert_allclose(rows["telescope_middlespeed_m_s"], speed, atol=1e-12)
    np.testing.assert_allclose(rows["telescope_middlevalve_flow_lpm"], A1 * speed * 6e4, rtol=1e-9, atol=1e-9)
    back = plan_document(check_trajectory(crane, t, q[::-1], -v[::-1], a[::-1]), "test", -v[::-1], a[::-1])
    path = write_plan(tmp_path / "back.json", back)
    assert main(["export", str(path), "--format", "cylinders", "--rate", "20", "-o", str(out)]) == 0
    rows = np.genfromtxt(out, delimiter=",", names=True)
    np.testing.assert_allclose(rows["telescope_middlevalve_flow_lpm"], A2 * rows["telescope_middlespeed_m_s"] * 6e4,
                               rtol=1e-9, atol=1e-9)
    assert rows["telescope_middlevalve_flow_lpm"].min() < -1.0
    # the other cylinders hold still: no flow
    assert np.all(rows["column_cylindervalve_flow_lpm"] == 0)


def test_exports_are_byte_identical_and_bad_input_exits_2(quintic_plan, tmp_path, capsys):
    path, _ = quintic_plan
    for fmt, name in (("joint-trajectory", "a.yaml"), ("cylinders", "a.csv")):
        first, second = tmp_path / name, tmp_path / ("b" + name[1:])
        assert main(["export", str(path), "--format", fmt, "--rate", "30", "-o", str(first)]) == 0
        assert main(["export", str(path), "--format", fmt, "--rate", "30", "-o", str(second)]) == 0
        assert first.read_bytes() == second.read_bytes()
    capsys.readouterr()
    for rate in ("0", "nan", "1e9"):
        assert main(["export", str(path), "--format", "cylinders", "--rate", rate]) == 2
        err = capsys.readouterr().err
        assert "--rate" in err and len(err.strip().splitlines()) == 1
