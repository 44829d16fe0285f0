"""The OCP with the hanging load's pins as states (issue 21 item 3, `planner.ocp.SwingOCP`): its plan judged by the
independent swing simulation of the check (`planner.swing.simulate_swing`, RK4 of its own on the quintic
Hermite of the plan's samples, finer steps), against the rigid-equivalent OCP plan of the same lift (the
hanging mass as a point at the pivot: today's plan, which leaves the swing to chance)."""
from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path

import numpy as np
import pytest

from liftplan.models.crane import crane_from_text, load_crane
from liftplan.models.errors import LiftplanError
from liftplan.models.hanging import hanging_still
from liftplan.planner.lift import default_lift_file, plan_lift_ocp, plan_lift_toppra, read_lift
from liftplan.models.limits import RESIDUAL_SWING_ANGLE, RESIDUAL_SWING_RATE
from liftplan.planner.ocp import LiftOCP, SwingOCP
from liftplan.planner.planfile import motion_rows
from liftplan.planner.swing import simulate_swing
from liftplan.planner.timing import PLANNING_SHARE

REPO = Path(__file__).resolve().parents[1]
HANGING = REPO / "urdf" / "hanging_crane.toml"
ROWS = 4          # plan rows per interval, as plan_lift_ocp writes them (OCP_ROWS_PER_INTERVAL)


def _hanging_lift(tmp: Path, sea: bool = False):
    """The default lift with the crane replaced by urdf/hanging_crane.toml (calm unless `sea`)."""
    text = default_lift_file().read_text()
    assert 'crane = "default"' in text
    path = tmp / "hanging_lift.toml"
    path.write_text(text.replace('crane = "default"', f'crane = "{HANGING}"'))
    lift = read_lift(path)
    return lift if sea else dataclasses.replace(lift, sea=None)


@pytest.fixture(scope="module")
def lift(tmp_path_factory):
    return _hanging_lift(tmp_path_factory.mktemp("swing_ocp"))


@pytest.fixture(scope="module")
def planned(lift):
    """plan_lift_ocp of the hanging lift: the swing OCP, its plan rows and the check (with its own swing)."""
    return plan_lift_ocp(lift)


@pytest.fixture(scope="module")
def rigid(lift):
    """The rigid-equivalent OCP plan of the same lift, from the same toppra warm start, and its swing."""
    top = plan_lift_toppra(lift).result
    ocp = LiftOCP(lift.planning_crane, lift.pickup, lift.transport, N=100,
                  capacity_factor=lift.capacity_factor * PLANNING_SHARE)
    ocp.warm_start(top.t, top.q, top.v, top.a)
    result = ocp.solve("time")
    assert result.success
    t, q, v, a, _ = motion_rows(result.sample, result.t, ROWS)
    return result, simulate_swing(lift.crane, t, q, v, a)


def test_plan_sets_the_load_down_still(planned, rigid):
    """The check's independent swing of the plan: every pin within the end conditions' bounds after set-down
    (the plan's free swing, held still at its end pose), at least 90 % below the rigid-equivalent plan's residual
    swing, for at most 5 % more lift time."""
    result, swing = planned.result, planned.check.swing
    assert result.success and isinstance(result.passive, tuple)
    rigid_result, rigid_swing = rigid
    angle, rate = swing.residual_angle, swing.residual_rate
    # the bounds (load.swing's) hold for the linearised free swing; the nonlinear swing of fractions of a degree
    # within 2 %
    assert np.all(angle <= 1.02 * RESIDUAL_SWING_ANGLE), np.degrees(angle)
    assert np.all(rate <= 1.02 * RESIDUAL_SWING_RATE), np.degrees(rate)
    assert swing.residual_use <= 1.02
    rigid_angle, rigid_rate = rigid_swing.residual_angle.max(), rigid_swing.residual_rate.max()
    assert np.degrees(rigid_angle) > 5.0    # today's plan leaves a swing of many degrees (20 at the time of writing)
    assert angle.max() <= 0.1 * rigid_angle and rate.max() <= 0.1 * rigid_rate
    increase = result.duration / rigid_result.duration - 1.0
    assert increase <= 0.05, f"the still set-down costs {100 * increase:.2f} % lift time"
    assert planned.check.ok, [x.name for x in planned.check.failed]     # and every limit holds in the check


def test_pins_agree_with_the_independent_simulation(planned):
    """The OCP's pin states at every node (RK4, one step per interval under the interval's exact motion) against
    the check's simulation of the plan's rows (RK4 on the quintic Hermite of the samples, 80 steps per period):
    two integrators of the same equations, within 3e-4 rad and 2e-3 rad/s over a swing of degrees; the start
    hanging still."""
    result, swing = planned.result, planned.check.swing
    qp, vp = result.passive
    nodes = np.r_[np.arange(len(result.t) - 1) * (ROWS + 1), len(swing.t) - 1]    # each interval's first row, the last
    np.testing.assert_allclose(swing.t[nodes], result.t, atol=1e-12)
    assert np.degrees(np.max(np.abs(swing.q - swing.q[0]))) > 2.0     # the load does swing during the lift
    np.testing.assert_allclose(qp, swing.q[nodes], rtol=0, atol=3e-4)
    np.testing.assert_allclose(vp, swing.v[nodes], rtol=0, atol=2e-3)
    np.testing.assert_allclose(qp[0], hanging_still(planned.check.crane, result.q[0]), atol=1e-9)


def test_forces_the_ocp_holds_are_the_checks(planned, lift):
    """At every node (the start of each interval) the OCP's own rows, push use u = F / (c push capacity), times
    c and the capacity, equal the check's cylinder forces with the swing (its own pin states) to 1e-3 of the
    capacity; and the swing's load is there (the rigid equivalent's forces differ by more)."""
    result, check = planned.result, planned.check
    ocp = SwingOCP(lift.planning_crane, lift.pickup, lift.transport, N=len(result.t) - 1,
                   capacity_factor=lift.capacity_factor * PLANNING_SHARE)
    N = ocp.N
    qp, vp = result.passive
    zero = np.zeros((6, N))
    gravity = np.tile([[0.0], [0.0], [-9.80665]], (1, N))
    payload = np.full((1, N), lift.planning_crane.load_mass)
    args = (result.q[:-1].T, result.v[:-1].T, result.a[:-1].T, zero, zero, gravity, payload, qp[:-1].T, vp[:-1].T)
    push = np.asarray(ocp.node.map(N)(*args)[0], float)          # (cylinders, N)
    forces = push * ocp.capacity_factor * check.push_capacity[:, None]
    rows = np.arange(N) * (ROWS + 1)
    expected = check.loads.force[rows].T
    scale = check.push_capacity[:, None]
    np.testing.assert_allclose(forces / scale, expected / scale, rtol=0, atol=1e-3)
    # the rigid equivalent at the same motion: its forces are not the swing's
    rigid = LiftOCP(lift.planning_crane, lift.pickup, lift.transport, N=N, capacity_factor=ocp.capacity_factor)
    rigid_push = np.asarray(rigid.node.map(N)(*args[:7])[0], float) * ocp.capacity_factor * scale
    assert np.max(np.abs(rigid_push - expected) / scale) > 1e-2


def test_refusals(lift, tmp_path):
    """A rigid crane has no swing OCP; a realised base motion is refused (the pins would have to see it); and
    plan_lift_ocp of a hanging load in a realised sea names the key."""
    rigid = load_crane(None)
    with pytest.raises(LiftplanError, match="no hanging load"):
        SwingOCP(rigid, rigid.neutral(), rigid.neutral())
    with pytest.raises(LiftplanError, match="realised"):
        SwingOCP(lift.planning_crane, lift.pickup, lift.transport, base=object())
    with pytest.raises(LiftplanError, match="residual_angle"):
        SwingOCP(lift.planning_crane, lift.pickup, lift.transport, residual_angle=0.0)
    sea = _hanging_lift(tmp_path, sea=True)
    realised = dataclasses.replace(sea, sea=dataclasses.replace(sea.sea, method="realisation"))
    with pytest.raises(LiftplanError) as err:
        plan_lift_ocp(realised)
    assert err.value.key == "sea.method"


def _longer(factor: float):
    """urdf/hanging_crane.toml with every offset below pin 1 (pin 2's, the link's, rotator's and grapple's
    centres of mass, the load's below the grapple) times `factor`, by hand on the file's text: the true crane
    when the planner's pendulum is 1 / factor of its length; loaded as the default lift loads it."""
    text = HANGING.read_text()
    for key in ("pin2_at_mm", "link_com_mm", "rotator_com_mm", "gripper_com_mm"):
        line = re.search(rf"^{key} = \[([^\]]*)\]", text, re.M)
        values = ", ".join(str(float(x) * factor) for x in line.group(1).split(","))
        text = text.replace(line.group(0), f"{key} = [{values}]")
    line = re.search(r"^load_below_gripper_mm = ([0-9.]+)", text, re.M)
    text = text.replace(line.group(0), f"load_below_gripper_mm = {float(line.group(1)) * factor}")
    return crane_from_text(text, "toml", f"hanging_x{factor:g}.toml")


@pytest.mark.skipif(not os.environ.get("LIFTPLAN_SLOW"), reason="LIFTPLAN_SLOW=1: the robust swing OCP (its own blocks)")
def test_robust_to_the_pendulum_length(lift, rigid):
    """The issue's robustness goal: the planner's pendulum 20 % shorter or longer than the true one, the plan's
    residual swing judged on the true crane (its crane file, offsets scaled by hand) at most 10 % of the
    rigid-equivalent plan's there. The plan robust over pendulum lengths x 0.8 and x 1.2 (`pendulum_factors`, as
    the lift file's `swing_length_error = 0.2` asks) meets it both ways."""
    top = plan_lift_toppra(lift).result
    ocp = SwingOCP(lift.planning_crane, lift.pickup, lift.transport, N=100, pendulum_factors=(0.8, 1.2),
                   capacity_factor=lift.capacity_factor * PLANNING_SHARE)
    ocp.warm_start(top.t, top.q, top.v, top.a)
    result = ocp.solve("time")
    assert result.success
    rigid_result = rigid[0]
    assert result.duration <= 1.05 * rigid_result.duration
    for factor in (1.25, 1 / 1.2):      # the planner's pendulum 20 % shorter, 20 % longer than the true one
        true = _longer(factor).with_load(lift.load)
        residual = []
        for plan in (result, rigid_result):
            t, q, v, a, _ = motion_rows(plan.sample, plan.t, ROWS)
            residual.append(np.max(simulate_swing(true, t, q, v, a).residual_angle))
        assert residual[0] <= 0.1 * residual[1], (factor, np.degrees(residual))


def test_swing_length_error_key(tmp_path, monkeypatch):
    """The lift file's `swing_length_error` e: the OCP plans the pendulums 1 - e and 1 + e as long beside the
    nominal (`pendulum_factors`); out of range or on a rigid-load crane, a LiftplanError naming the key."""
    text = default_lift_file().read_text()
    hanging = text.replace('crane = "default"', f'crane = "{HANGING}"')
    path = tmp_path / "lift.toml"
    for value, valid in (("-0.1", ">= 0"), ("0.7", "<= 0.5"), ('"20 %"', None)):
        path.write_text(f"swing_length_error = {value}\n" + hanging)
        with pytest.raises(LiftplanError, match="swing_length_error") as info:
            read_lift(path)
        assert valid is None or valid in str(info.value)
    path.write_text("swing_length_error = 0.2\n" + text)
    with pytest.raises(LiftplanError, match="rigidly"):
        read_lift(path)
    path.write_text("swing_length_error = 0.2\n" + hanging)
    lift = read_lift(path)
    assert lift.swing_length_error == 0.2
    seen = []

    class Built(Exception):
        pass

    def built(self, *args, pendulum_factors=(), **options):
        seen.append(pendulum_factors)
        raise Built

    monkeypatch.setattr(SwingOCP, "__init__", built)
    with pytest.raises(Built):
        plan_lift_ocp(dataclasses.replace(lift, sea=None))
    assert seen == [(0.8, 1.2)]
