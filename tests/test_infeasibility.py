"""A lift made infeasible by each limit in turn is a report naming that limit (with the pose, the load's
position, the capacity left and a suggestion), never a traceback; `plan --json` prints it."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from liftplan.models.cylinder import CylinderSizes
from liftplan.models.limits import Limits
from liftplan.planner.infeasibility import from_check
from liftplan.planner.lift import plan_lift_toppra, read_lift
from liftplan.planner.check import check_trajectory
from liftplan.planner.path import pose_to_pose
from liftplan.planner.path import KeepOutBox
from liftplan.planner.timing import (ActuatorForceConstraint, BaseEnvelope, JointSpeedConstraint, PumpFlowConstraint,
                                     plan_time_optimal)


@pytest.fixture(scope="module")
def lift():
    return dataclasses.replace(read_lift(), sea=None)


def toppra_report(crane, path, envelope=BaseEnvelope(), limits=None):
    constraints = [JointSpeedConstraint(crane), ActuatorForceConstraint(crane, envelope, limits=limits),
                   PumpFlowConstraint(crane, limits=limits)]
    result = plan_time_optimal(crane, path, constraints, 100, envelope)
    assert not result.feasible and result.infeasibility is not None
    return result.infeasibility


def names(report):
    return [x.name for x in report.limits]


def test_force(lift):
    heavy = lift.crane.with_load(4000.0)
    report = toppra_report(heavy, lift.path())
    assert any(n.endswith(".force") for n in names(report))
    entry = next(x for x in report.limits if x.name.endswith(".force"))
    assert entry.unit == "kN" and entry.remaining < 0 and entry.needed > entry.capacity
    assert "larger bore" in entry.suggestion
    assert set(entry.pose) == {"slew_deg", "alpha_deg", "phi_deg", "tele_middle_mm", "tele_inner_mm"}
    assert len(entry.load_position_m) == 3
    json.dumps(report.to_dict())


def test_buckling(lift):
    crane = lift.crane
    own = CylinderSizes.from_crane(crane)
    k = own.names.index("telescope_middle")
    rod = own.rod.copy()
    rod[k] = 0.020                      # a 20 mm rod on the 80 mm telescope: F_K / 3.5 about 1 kN at 3 m
    thin = dataclasses.replace(own, rod=rod)
    report = toppra_report(crane, lift.path(), limits=Limits.of(crane, sizes=thin))
    assert "telescope_middle.buckling" in names(report)
    entry = report.limits[names(report).index("telescope_middle.buckling")]
    assert "thicker rod" in entry.suggestion and entry.unit == "kN"


def test_slew_torque_under_the_sea_envelope(lift):
    """The slew does not move on this path (a = b = 0 in its rows): the sea's reserve alone breaks it, which
    once made toppra's seidel solver divide by zero."""
    envelope = BaseEnvelope((0.5, 0.5, 0.5), (0.0, 0.0, 3.0))
    report = toppra_report(lift.crane, lift.path(), envelope)
    assert "slew.torque" in names(report)
    entry = report.limits[names(report).index("slew.torque")]
    assert entry.unit == "kN m" and entry.sea_reserve > entry.capacity
    assert "slew drive" in entry.suggestion and "smaller sea state" in entry.suggestion


def test_pump_valve_and_joint_speed(lift):
    """The OCP reports from the check of its last iterate (`from_check`): a lift far too fast breaks the
    pump, a valve and a joint speed."""
    crane = lift.crane
    t, q, v, a = pose_to_pose(lift.pickup, lift.transport, 1.5, 101)
    q0 = np.array(lift.pickup)
    q1 = q0.copy()
    q1[0] = 1.0                         # and a slew of 1 rad in the same 1.5 s: faster than 25 deg/s
    t, q, v, a = pose_to_pose(q0, q1 + (np.array(lift.transport) - q0) * [0, 1, 1, 1, 1], 1.5, 101)
    own = CylinderSizes.from_crane(crane)
    valves = dataclasses.replace(own, valve_flow=np.full(len(own.names), 40e-3 / 60))   # 40 l/min sections
    report = check_trajectory(crane, t, q, v, a, sizes=valves)
    out = from_check(crane, report, "ocp", "test")
    got = names(out)
    assert "pump.flow" in got and "slew.speed" in got
    assert any(n.endswith(".valve") for n in got)
    pump = out.limits[got.index("pump.flow")]
    assert pump.unit == "l/min" and "pump" in pump.suggestion
    assert "longer duration" in out.limits[got.index("slew.speed")].suggestion


def test_keep_out(lift):
    crane = lift.crane
    path = lift.path()
    from liftplan.planner.infeasibility import load_position

    c = np.array(load_position(crane, path.segments[0](0.5)))
    box = KeepOutBox("container", tuple(c - 0.5), tuple(c + 0.5))
    planned = plan_lift_toppra(dataclasses.replace(lift, keep_out=(box,)))
    assert not planned.result.feasible
    assert names(planned.result.infeasibility) == ["keep_out.container"]


def test_plan_json_prints_the_report(tmp_path, capsys):
    from liftplan.planner.cli import main

    lift_file = tmp_path / "lift.toml"
    # a third of every capacity (a load far above the rating is refused as a typo, exit 2: issue 24)
    lift_file.write_text('crane = "default"\nload_kg = 1000.0\n[pickup]\nalpha_deg = 0.0\nphi_deg = 45.0\n'
                         'tele_middle_mm = 1800.0\ntele_inner_mm = 1800.0\n[transport]\nalpha_deg = 40.0\n'
                         'phi_deg = 80.0\ntele_middle_mm = 0.0\ntele_inner_mm = 0.0\n[limits]\ncapacity_factor = 0.3\n')
    assert main(["plan", str(lift_file), "-o", str(tmp_path / "plan.json"), "--json"]) == 1
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert doc["feasible"] is False and doc["exceeded"] and "Traceback" not in captured.err
    assert not (tmp_path / "plan.json").exists()
    assert main(["plan", str(lift_file), "-o", str(tmp_path / "plan.json")]) == 1
    captured = capsys.readouterr()
    assert "infeasible lift" in captured.err and ".force" in captured.err


def test_the_sea_record_covers_any_ocp_horizon():
    """The OCP reads the sea up to its largest final time, the horizon; the record must reach it for any
    horizon, not only multiples of its 0.05 s step (`liftplan compare` once stopped on 32.4 s)."""
    from liftplan.planner.lift import _sea_record

    import math

    lift = read_lift()
    # multiples of the step computed the way the OCP gets them (3 x a duration), where rounding bites
    for horizon in [3.0 * x for x in (10.8, 2.35, 7.15, 10.0 / 3.0)] + [32.41, 7.123456]:
        record = _sea_record(lift, horizon)
        assert record.t[0] == 0.0 and record.t[-1] >= horizon, horizon
        assert np.max(np.diff(record.t)) <= 0.05 + 1e-12 and math.isclose(record.t[-1], horizon, abs_tol=0.05)
