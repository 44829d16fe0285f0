"""planner.check: the trajectory check against independent computations, plan.json blocks, bad input, the CLI."""
from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import brentq

from liftplan.models.basemotion import STANDARD_GRAVITY, BaseMotion, BaseState
from liftplan.models.crane import default_crane_path, load_crane
from liftplan.models.errors import LiftplanError
from liftplan.models.cylinder import Buckling
from liftplan.models.hydraulics import (ISO_3320_BORES_MM, SingularTransmission, SizeRequirement, check_size,
                                        lengths_and_transmissions, select_size)
from liftplan.planner.cli import main
from liftplan.planner.check import check_plan, check_trajectory
from liftplan.planner.path import pose_to_pose
from liftplan.planner.planfile import read_plan
from liftplan.planner.sizing import read_cases, size_cylinders

Q0 = np.array([0.0, math.radians(5), math.radians(20), 0.0, 0.0])
Q1 = np.array([math.radians(60), math.radians(20), math.radians(45), 0.3, 0.3])


def lift(duration, samples=101):
    return pose_to_pose(Q0, Q1, duration, samples)


def write_plan(path, crane_path, t, q, v, a, **extra):
    plan = {"format": "liftplan.plan/1", "method": "test", "crane": str(crane_path),
            "joint_names": ["slew", "alpha", "phi", "tele_middle", "tele_inner"], "t": np.asarray(t).tolist(),
            "q": np.asarray(q).tolist(), "v": np.asarray(v).tolist(), "a": np.asarray(a).tolist(),
            "duration_s": float(t[-1] - t[0]), "load_kg": 1000.0, "sea_state": None, "base_motion": None}
    plan.update(extra)
    path.write_text(json.dumps(plan))
    return path


@pytest.fixture(scope="module")
def crane_path():
    return default_crane_path()


# --- hand-worked references: Pinocchio called here, the crane file's numbers, no liftplan formula -------

CRANE_FILE = tomllib.loads(default_crane_path().read_text())
PUMP_FLOW = 150e-3 / 60          # 150 l/min (the crane file's pump_flow_lpm) in m^3/s


def hand_cylinders(names):
    """Per cylinder (in `names` order) from urdf/default_crane.toml: push eta p pi D^2 / 4, pull
    eta p pi (D^2 - d^2) / 4 (N), piston and annulus areas (m^2)."""
    system = CRANE_FILE["system"]
    p, eta = system["pressure_bar"] * 1e5, system["cylinder_efficiency"]
    D = np.array([CRANE_FILE["cylinders"][n]["bore_mm"] * 1e-3 for n in names])
    d = np.array([CRANE_FILE["cylinders"][n]["rod_mm"] * 1e-3 for n in names])
    A1, A2 = math.pi * D ** 2 / 4, math.pi * (D ** 2 - d ** 2) / 4
    return eta * p * A1, eta * p * A2, A1, A2


def eye_distance(model, data, q, name):
    """Length of cylinder `name`: the distance of its two eye frames, Pinocchio's forward kinematics."""
    pin.framesForwardKinematics(model, data, q)
    return float(np.linalg.norm(data.oMf[model.getFrameId(f"{name}_rod")].translation
                                - data.oMf[model.getFrameId(f"{name}_base")].translation))


def hand_forces(crane, q, v, a):
    """Rod forces F = tau_j / (dl/dq_j) (N, per cylinder) and extension speeds l' = (dl/dq_j) v_j: tau from
    Pinocchio's RNEA on the fixed base, dl/dq_j a central difference (1e-6) of the eye distance."""
    model = crane.model
    data = model.createData()
    tau = np.array([pin.rnea(model, data, *x) for x in zip(q, v, a)])
    F, rate = np.zeros((len(q), len(crane.cylinders))), np.zeros((len(q), len(crane.cylinders)))
    for k, cyl in enumerate(crane.cylinders):
        j, h = crane.joint_names.index(cyl.joint), 1e-6
        for i, qi in enumerate(q):
            up, down = qi.copy(), qi.copy()
            up[j] += h
            down[j] -= h
            dl_dq = (eye_distance(model, data, up, cyl.name) - eye_distance(model, data, down, cyl.name)) / (2 * h)
            F[i, k], rate[i, k] = tau[i, j] / dl_dq, dl_dq * v[i, j]
    return F, rate


def test_check_maxima_equal_hand_worked_forces(crane):
    """Along a lift, each cylinder's force utilisation, where it peaks, its flows, and the pump's, against the
    hand-worked references above and the slew drive's oil per radian worked from the crane file."""
    t, q, v, a = lift(8.0)
    report = check_trajectory(crane, t, q, v, a)
    names = [c.name for c in crane.cylinders]
    F, rate = hand_forces(crane, q, v, a)
    push, pull, A1, A2 = hand_cylinders(names)
    for k, name in enumerate(names):
        util = np.where(F[:, k] >= 0, F[:, k] / push[k], -F[:, k] / pull[k])
        r = report.limit(f"{name}.force")
        i = int(np.argmax(util))
        assert r.utilisation_max == pytest.approx(util[i], rel=1e-7)
        assert r.t == t[i] and np.allclose(r.q, q[i]) and r.value == pytest.approx(F[i, k], rel=1e-7)
        assert r.limit == pytest.approx(push[k] if F[i, k] >= 0 else -pull[k], rel=1e-12)
        np.testing.assert_allclose(report.loads.force[:, k], F[:, k], rtol=1e-7, atol=1e-3)
        # flow from the extension speed: A1 l' out, A2 |l'| in
        flow = np.where(rate[:, k] > 0, A1[k] * rate[:, k], -A2[k] * rate[:, k])
        np.testing.assert_allclose(report.loads.flow[:, k], flow, rtol=1e-6, atol=1e-12)
    # the slew drive's oil too: two rack cylinders of bore 100 mm on a 73 mm pinion (urdf/default_crane.toml)
    # take D = 2 * pi 0.1^2 / 4 * 0.073 = 1.14668e-3 m^3 per radian
    slew_oil = 1.14668e-3 * np.abs(v[:, crane.joint_names.index("slew")])
    assert report.limit("pump.flow").value == pytest.approx((report.loads.flow.sum(axis=1) + slew_oil).max(), rel=1e-5)


def test_static_telescope_forces_are_the_weight_they_carry_along_the_boom(crane):
    """At rest the telescope cylinders (collinear with the boom, dl/dq = 1) hold the weight of everything
    beyond them along the boom: F = m g sin(theta), theta the boom's elevation alpha + phi - 70 deg
    (tilt 20 deg forward at alpha = 0, boom 40 deg from K->O at phi = 0: urdf/default_crane.toml). The inner
    one carries the inner section 130, rotator 60, gripper 240, load 1000 kg and its own rod eye's half of
    35 kg: 1447.5 kg; the middle one that, the middle section 190 kg and the halves of 35 kg and 45 kg at its
    ends: 1677.5 kg."""
    rng = np.random.default_rng(7)
    q = np.column_stack([rng.uniform(-1, 1, 12), rng.uniform(0, crane.upper[1], 12), rng.uniform(0, crane.upper[2], 12),
                         rng.uniform(0, 1.8, 12), rng.uniform(0, 1.8, 12)])
    t, z = np.arange(12.0), np.zeros_like(q)
    report = check_trajectory(crane, t, q, z, z)
    elevation = q[:, 1] + q[:, 2] - math.radians(70)
    names = [c.name for c in crane.cylinders]
    for name, mass in (("telescope_inner", 1447.5), ("telescope_middle", 1677.5)):
        np.testing.assert_allclose(report.loads.force[:, names.index(name)],
                                   mass * STANDARD_GRAVITY * np.sin(elevation), rtol=1e-9, atol=1e-6)


def test_slow_lift_passes_fast_lift_fails_on_the_pump(crane):
    slow = check_trajectory(crane, *lift(30.0))
    assert slow.ok
    fast = check_trajectory(crane, *lift(3.0))
    assert not fast.ok
    # the pump, and the slew faster than its 25 deg/s
    assert [r.name for r in fast.failed] == ["pump.flow", "slew.speed"]
    # the same motion at 1/10 of the time needs 10 times the flow (l' scales with 1/T)
    assert fast.limit("pump.flow").value == pytest.approx(slow.limit("pump.flow").value * 10, rel=1e-9)
    assert "FAIL: pump.flow" in fast.format_table()


def test_vertical_deck_acceleration_scales_static_forces(crane):
    """A base accelerating upward at a_z is gravity g + a_z: static rod forces scale by (g + a_z) / g."""
    q = np.tile(Q1, (3, 1))
    t = np.array([0.0, 1.0, 2.0])
    z = np.zeros_like(q)
    still = check_trajectory(crane, t, q, z, z)
    a_z = 2.0
    heave = BaseState(acceleration=np.array([0, 0, a_z, 0, 0, 0.0]))
    moving = check_trajectory(crane, t, q, z, z, heave)
    assert np.allclose(moving.loads.force, still.loads.force * (STANDARD_GRAVITY + a_z) / STANDARD_GRAVITY)
    # a sampled BaseMotion of the same state gives the same loads
    motion = BaseMotion.constant(heave)
    assert np.allclose(check_trajectory(crane, t, q, z, z, motion).loads.force, moving.loads.force)


def test_daf_and_load_factor(crane):
    t, q, v, a = lift(10.0, 21)
    base = check_trajectory(crane, t, q, v, a, load_kg=1000.0)
    daf = check_trajectory(crane, t, q, v, a, load_kg=1000.0, daf=1.5)
    heavier = check_trajectory(crane, t, q, v, a, load_kg=1500.0)
    assert np.allclose(daf.loads.force, heavier.loads.force)
    assert np.all(daf.loads.force[:, 1] > base.loads.force[:, 1])
    lf = check_trajectory(crane, t, q, v, a, load_factor=1.25)
    assert np.allclose(lf.loads.force, 1.25 * base.loads.force)
    assert lf.limit("slew.torque").utilisation_max == pytest.approx(1.25 * base.limit("slew.torque").utilisation_max)
    with pytest.raises(LiftplanError, match="daf"):
        check_trajectory(crane, t, q, v, a, daf=0.5)


def test_buckling_option_per_cylinder(crane):
    t, q, v, a = pose_to_pose(Q0, np.array([0, 0.6, 1.4, 1.8, 1.8]), 20.0, 41)
    r = check_trajectory(crane, t, q, v, a, buckling=Buckling(end_factor=1.0))
    assert r.limit("telescope_inner.buckling").utilisation_max > 0
    guided = {"telescope_middle": Buckling(end_factor=0.5), "telescope_inner": Buckling(end_factor=0.5)}
    g = check_trajectory(crane, t, q, v, a, buckling=guided)
    # Euler: F_K ~ 1 / L_K^2; halving the buckling length quarters the utilisation where Euler still holds
    k = [c.name for c in crane.cylinders].index("telescope_inner")
    lam = 4 * 0.5 * r.loads.length[:, k] / crane.cylinders[k].rod
    euler = lam >= 89
    assert np.allclose(g.loads.buckling_utilisation[euler, k], r.loads.buckling_utilisation[euler, k] / 4)
    assert np.allclose(g.loads.force, r.loads.force)


def test_plan_blocks(crane):
    t, q, v, a = lift(5.85)
    blocks = check_trajectory(crane, t, q, v, a).plan_blocks()
    assert set(blocks) == {"cylinders", "pump", "limits_active"}
    names = [c.name for c in crane.cylinders]
    assert list(blocks["cylinders"]) == names
    F, _ = hand_forces(crane, q, v, a)
    push, pull, _, _ = hand_cylinders(names)
    for k, name in enumerate(names):
        b = blocks["cylinders"][name]
        assert len(b["force_N"]) == len(t) and len(b["flow_m3s"]) == len(t)
        assert b["capacity_push_N"] == pytest.approx(push[k], rel=1e-12)
        assert b["capacity_pull_N"] == pytest.approx(pull[k], rel=1e-12)
        np.testing.assert_allclose(b["force_N"], F[:, k], rtol=1e-7, atol=1e-3)
        assert b["utilisation_max"] == pytest.approx(np.max(np.where(F[:, k] >= 0, F[:, k] / push[k],
                                                                       -F[:, k] / pull[k])), rel=1e-7)
    assert blocks["pump"]["capacity_m3s"] == pytest.approx(PUMP_FLOW, rel=1e-12)
    flows = np.sum([blocks["cylinders"][c.name]["flow_m3s"] for c in crane.cylinders], axis=0)
    slew_oil = 1.14668e-3 * np.abs(v[:, crane.joint_names.index("slew")])   # m^3/rad, see above
    assert np.allclose(blocks["pump"]["flow_m3s"], flows + slew_oil, rtol=1e-5)
    active = blocks["limits_active"]
    assert len(active) == len(t)
    # at 5.85 s the pump runs at over 98 % of its flow mid-lift and nothing else is near its limit
    util = np.array(blocks["pump"]["flow_m3s"]) / PUMP_FLOW
    assert [x for x in active if x] and all(x == "pump.flow" for x in active if x)
    assert all((x == "pump.flow") == (u >= 0.98) for x, u in zip(active, util))
    json.dumps(blocks)


def test_check_plan_and_cli(tmp_path, crane_path, capsys):
    ok = write_plan(tmp_path / "ok.json", crane_path, *lift(30.0))
    assert check_plan(ok).ok
    assert main(["check", str(ok)]) == 0
    out = capsys.readouterr().out
    assert "PASS" in out and "boom_cylinder" in out
    bad = write_plan(tmp_path / "fast.json", crane_path, *lift(3.0))
    assert main(["check", str(bad), "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] is False and report["failed"] == ["pump.flow", "slew.speed"]
    # the payload of the plan is used
    light = write_plan(tmp_path / "light.json", crane_path, *lift(30.0), load_kg=0.0)
    assert check_plan(light).loads.force[-1, 1] < check_plan(ok).loads.force[-1, 1]
    # relative crane path, beside the plan
    (tmp_path / "crane.toml").write_text(crane_path.read_text())
    rel = write_plan(tmp_path / "rel.json", "crane.toml", *lift(30.0))
    assert check_plan(rel).ok


def test_plan_with_base_motion(tmp_path, crane_path):
    t, q, v, a = lift(10.0, 11)
    state = BaseState(acceleration=np.array([0, 0, 1.0, 0, 0, 0.0]))
    motion = BaseMotion(t, np.zeros((11, 3)), np.tile(np.eye(3), (11, 1, 1)), np.zeros((11, 6)),
                        np.tile(state.acceleration, (11, 1)))
    path = write_plan(tmp_path / "sea.json", crane_path, t, q, v, a, base_motion=motion.to_dict())
    # a format-1 plan is also checked halfway between its samples: its own samples are every other row
    checked = check_plan(path)
    assert np.array_equal(checked.t[::2], t)
    assert np.allclose(checked.loads.force[::2], check_trajectory(load_crane_default(), t, q, v, a, state).loads.force)


def load_crane_default():
    return load_crane()


# --- bad input ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("change, match", [
    (dict(joint_names=["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint"]),
     "another crane"),
    (dict(format="something/2"), "format"),
])
def test_bad_plans(tmp_path, crane_path, change, match, capsys):
    path = write_plan(tmp_path / "p.json", crane_path, *lift(10.0, 11), **change)
    with pytest.raises(LiftplanError, match=match):
        read_plan(path)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("liftplan: error:") and "Traceback" not in err


def test_plan_nan_and_times(tmp_path, crane_path):
    t, q, v, a = lift(10.0, 11)
    q = q.copy()
    q[4, 2] = float("nan")
    path = tmp_path / "nan.json"
    write_plan(path, crane_path, t, q, v, a)   # json writes NaN, Python reads it back
    with pytest.raises(LiftplanError, match="key 'q'.*NaN"):
        read_plan(path)
    t2 = t.copy()
    t2[5] = t2[4]
    with pytest.raises(LiftplanError, match=r"t\[5\] = t\[4\] = 4 s with a different q or v"):
        read_plan(write_plan(tmp_path / "t.json", crane_path, t2, *lift(10.0, 11)[1:]))
    with pytest.raises(LiftplanError, match="shape"):
        read_plan(write_plan(tmp_path / "s.json", crane_path, t[:5], *lift(10.0, 11)[1:]))
    with pytest.raises(LiftplanError, match="no crane file"):
        read_plan(write_plan(tmp_path / "c.json", "nowhere.toml", *lift(10.0, 11)))
    (tmp_path / "broken.json").write_text("{not json")
    with pytest.raises(LiftplanError, match="not JSON"):
        read_plan(tmp_path / "broken.json")


def test_singular_configuration_is_reported(crane):
    """Beyond its range the column cylinder's line passes through axis O: the check names the cylinder,
    the time and the configuration instead of dividing by zero."""
    f = lambda x: lengths_and_transmissions(crane, np.array([0, x, 0, 0, 0.0]))[1][0]  # noqa: E731
    xs = np.linspace(crane.upper[1], 3.0, 200)
    vals = np.array([f(x) for x in xs])
    k = int(np.nonzero(np.diff(np.sign(vals)))[0][0])
    alpha0 = brentq(f, xs[k], xs[k + 1], xtol=1e-14)
    t = np.array([0.0, 1.0, 2.0])
    q = np.tile(Q1, (3, 1))
    q[1, 1] = alpha0
    z = np.zeros_like(q)
    with pytest.raises(SingularTransmission, match="column_cylinder.*t = 1 s.*alpha = ") as err:
        check_trajectory(crane, t, q, z, z)
    assert err.value.index == 1 and np.allclose(err.value.q, q[1])
    assert isinstance(err.value, LiftplanError)


# --- sizing ------------------------------------------------------------------------------------------

def test_sizing_by_hand():
    """Push 200 kN, pull 120 kN, pushing at 1.5 m, 250 bar, efficiency 1, pinned eyes, safety 3.5.

    Push: A1 >= 200e3 / 250e5 = 8.0e-3 m^2, D >= 100.9 mm: bore 100 (196.3 kN) fails, bore 125 (306.8 kN) passes.
    Pull: A2 >= 4.8e-3 m^2: every rod of bore 125 passes (125/90: 8.35e-3 m^2).
    Buckling at 1.5 m: rod 56: lambda = 107.1 (Euler), I = pi 0.056^4 / 64 = 4.8274e-7 m^4,
    F_K = pi^2 2.1e11 I / 1.5^2 = 444.7 kN, allowed 127.05 kN < 200 kN: fails (157 %).
    rod 70: lambda = 85.7 (Tetmajer), (335 - 0.62 * 85.71) MPa * 3.8485e-3 m^2 = 1084.7 kN, allowed 309.9 kN: passes.
    So 125/70, margin 1 - 200 / 306.8 = 0.348 (push governs), and 125/56 is the next smaller, failing on buckling."""
    req = SizeRequirement("hand", np.array([200e3, -120e3, 50e3]), np.array([1.5, 1.2, 1.0]), (1.4, 1.9), 1.4, 0.8,
                          250e5, 1.0, Buckling(), 0.0, 0.0)
    choice = select_size(req)
    assert (round(choice.chosen.bore * 1e3), round(choice.chosen.rod * 1e3)) == (125, 70)
    assert choice.chosen.margin == pytest.approx(1 - 200 / 306.796, abs=1e-4)
    assert choice.chosen.buckling == pytest.approx(200 / 309.9, rel=1e-3)
    assert choice.chosen.pull == pytest.approx(120 / 210.585, rel=1e-4)
    nxt = choice.next_smaller
    assert (round(nxt.bore * 1e3), round(nxt.rod * 1e3)) == (125, 56)
    assert len(nxt.reasons) == 1 and nxt.reasons[0].startswith("buckling") and "157 %" in nxt.reasons[0]
    # bore 100 fails on push whatever its rod
    assert any(r.startswith("push 200.0 kN > capacity 196.3 kN") for r in check_size(0.1, 0.07, req).reasons)
    # a stroke the geometry cannot give fails on stroke
    short = SizeRequirement("hand", req.force, req.length, (1.4, 2.3), 1.4, 0.8, 250e5, 1.0)
    assert select_size(short).chosen is None


def test_size_cli(tmp_path, crane_path, capsys):
    cases = tmp_path / "cases.toml"
    cases.write_text("""
pressure_bar = 230.0
samples = 21
[[cases]]
name = "lift"
load_kg = 1000.0
lift_time_s = 10.0
pickup = { slew_deg = 0, alpha_deg = 5, phi_deg = 20, tele_middle_mm = 0, tele_inner_mm = 0 }
transport = { slew_deg = 60, alpha_deg = 20, phi_deg = 45, tele_middle_mm = 300, tele_inner_mm = 300 }
""")
    assert main(["size", "--crane", str(crane_path), "--cases", str(cases), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["ok"] and "[cylinders.boom_cylinder]" in out["toml"]
    crane = load_crane(crane_path)
    report = size_cylinders(crane, read_cases(cases, crane))
    # each chosen size carries the check's own maximum forces of the same lift
    t, q, v, a = pose_to_pose(np.radians([0, 5, 20, 0, 0]), [math.radians(60), math.radians(20), math.radians(45),
                                                             0.3, 0.3], 10.0, 21)
    check = check_trajectory(crane, t, q, v, a, load_kg=1000.0)
    # (over the planners' share 0.999 of each capacity, which sizing leaves them as toppra does)
    for k, c in enumerate(report.choices):
        push_capacity = 0.95 * 230e5 * math.pi * c.chosen.bore ** 2 / 4
        assert c.chosen.push == pytest.approx(max(check.loads.force[:, k].max(), 0) / 0.999 / push_capacity,
                                              rel=1e-9)
    # the pump flow needed: the chosen areas times the extension speeds, and the chosen slew drive's oil
    # per radian (2 racks, pinion 73 mm) times the slew rate
    slew_bore = report.slew.chosen.bore
    flows = sum(np.where(check.loads.speed[:, k] > 0, math.pi * c.chosen.bore ** 2 / 4,
                         -math.pi * (c.chosen.bore ** 2 - c.chosen.rod ** 2) / 4) * check.loads.speed[:, k]
                for k, c in enumerate(report.choices)) + 2 * math.pi * slew_bore ** 2 / 4 * 0.073 * np.abs(v[:, 0])
    # the slew drive: the smallest ISO 3320 bore whose torque 2 * 0.95 * 230e5 * pi D^2 / 4 * 0.073 carries the
    # largest slew torque of the lift
    need = np.abs(check.loads.tau[:, 0]).max() / 0.999
    torque = lambda bore: 2 * 0.95 * 230e5 * math.pi * bore ** 2 / 4 * 0.073   # noqa: E731
    assert report.slew.needed == pytest.approx(need, rel=1e-9)
    assert torque(slew_bore) >= need
    smaller = [b for b in ISO_3320_BORES_MM if b * 1e-3 < slew_bore - 1e-9]
    assert not smaller or torque(smaller[-1] * 1e-3) < need
    assert report.pump_flow_needed == pytest.approx(flows.max(), rel=1e-9)
    bad = tmp_path / "bad.toml"
    bad.write_text('[[cases]]\nname = "x"\nload_kg = 1.0\nlift_time_s = 5\npickup = { slew_deg = 0 }\n'
                   'transport = { slew_deg = 1 }\n')
    assert main(["size", "--crane", str(crane_path), "--cases", str(bad)]) == 2
    assert "missing joints" in capsys.readouterr().err
    bad.write_text('pressure_bar = 0.0\n[[cases]]\nname = "x"\n')
    assert main(["size", "--crane", str(crane_path), "--cases", str(bad)]) == 2


def test_example_cases_file_reads(crane):
    inputs = read_cases(Path(__file__).parent.parent / "examples" / "size_cases.toml", crane)
    assert len(inputs.cases) == 2 and inputs.sea_states[1].sea.hs == 1.5


def test_size_fails_a_slew_drive_too_small_naming_it(tmp_path, crane_path, capsys):
    """A slew drive given only as a torque rating (no bore to choose): sizing fails when the lift needs more
    of it, and says which drive and what it needs; a rack-and-pinion slew gets its bore chosen instead."""
    text = crane_path.read_text()
    start = text.index("slew_bore_mm")
    end = text.index("slew_racks = 2") + len("slew_racks = 2")
    weak = tmp_path / "weak_slew.toml"
    weak.write_text(text[:start] + "slew_torque_Nm = 500.0" + text[end:])
    cases = tmp_path / "cases.toml"
    cases.write_text("""
pressure_bar = 230.0
samples = 21
[[cases]]
name = "slew out"
load_kg = 1000.0
lift_time_s = 6.0
pickup = { slew_deg = 0, alpha_deg = 10, phi_deg = 40, tele_middle_mm = 1800, tele_inner_mm = 1800 }
transport = { slew_deg = 90, alpha_deg = 10, phi_deg = 40, tele_middle_mm = 1800, tele_inner_mm = 1800 }
""")
    assert main(["size", "--crane", str(weak), "--cases", str(cases)]) == 1
    out = capsys.readouterr().out
    assert "slew drive: needs" in out and "rated 0.5 kN m" in out
    assert main(["size", "--crane", str(crane_path), "--cases", str(cases), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["slew"]["passed"] and doc["slew"]["chosen_torque_Nm"] >= doc["slew"]["needed_Nm"]
    assert "slew_bore_mm" in doc["toml"]


def test_governing_load_apart_from_the_pace(crane):
    """The report names the most utilised load limit (force, buckling, valve, pump, drive torque) apart from
    the joint speed that sets a time-optimal plan's pace: on toppra's calm default lift a speed limit is used
    to 100 %, the loads less; each is the largest of its kind in the limit table, found here from the table."""
    from liftplan.planner.lift import read_lift
    from liftplan.planner.timing import default_constraints, plan_time_optimal

    lift = read_lift()
    r = plan_time_optimal(crane, lift.path(), default_constraints(crane), 100)
    report = check_trajectory(crane, r.t, r.q, r.v, r.a)
    speeds = [x for x in report.limits if x.name.split(".")[-1] == "speed"]
    loads = [x for x in report.limits if x.name.split(".")[-1] in ("force", "buckling", "valve", "torque", "flow")]
    assert {x.name.split(".")[-1] for x in loads} >= {"force", "buckling", "torque", "flow"}
    assert report.governing_motion.utilisation_max == max(x.utilisation_max for x in speeds) > 0.99
    assert report.governing_load.utilisation_max == max(x.utilisation_max for x in loads)
    assert report.governing_load.name.split(".")[-1] != "speed"
    d = report.to_dict()
    assert d["governing_load"]["name"] == report.governing_load.name
    assert "governing load limit: " + report.governing_load.name in report.format_table()
    # a buckling safety factor ten times the crane's: buckling utilisations ten times larger, so a buckling
    # limit governs (every buckling utilisation scales, the forces do not)
    strict = check_trajectory(crane, r.t, r.q, r.v, r.a, buckling=Buckling(safety_factor=35.0))
    buckling = max((x for x in report.limits if x.name.endswith(".buckling")), key=lambda x: x.utilisation_max)
    assert strict.governing_load.name == buckling.name
    assert strict.governing_load.utilisation_max == pytest.approx(10 * buckling.utilisation_max, rel=1e-9)
