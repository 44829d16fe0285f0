"""Crane parameter file -> URDF -> Pinocchio: the checked-in URDF, frames, cylinders, and bad input."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from liftplan.models.crane import default_crane_path, load_crane, urdf_from_parameters
from liftplan.models.errors import LiftplanError
from liftplan.models.params import read_parameters

REPO = Path(__file__).resolve().parent.parent
DEFAULT_TOML = default_crane_path().read_text()


def test_checked_in_urdf_matches_its_parameter_file():
    toml = REPO / "urdf" / "default_crane.toml"
    urdf = REPO / "urdf" / "default_crane.urdf"
    assert urdf.read_text() == urdf_from_parameters(read_parameters(toml)), (
        "urdf/default_crane.urdf is stale: run `liftplan urdf urdf/default_crane.toml -o urdf/default_crane.urdf`")


def test_default_crane_structure(crane):
    assert crane.joint_names == ("slew", "alpha", "phi", "tele_middle", "tele_inner")
    for cyl in crane.cylinders:
        assert crane.model.frames[cyl.base_frame].name == f"{cyl.name}_base"
        assert crane.model.frames[cyl.rod_frame].name == f"{cyl.name}_rod"
    assert [c.joint for c in crane.cylinders] == ["alpha", "phi", "tele_middle", "tele_inner"]
    # the loaded URDF gives the same model as the parameter file
    from_urdf = load_crane(REPO / "urdf" / "default_crane.urdf")
    assert from_urdf.joint_names == crane.joint_names
    assert math.isclose(from_urdf.total_mass(), crane.total_mass())


def test_mass_is_the_sum_of_the_parameter_file(crane):
    p = read_parameters(default_crane_path())
    boom = p["boom"]
    expected = (p["rotary_support"]["mass"] + p["column"]["mass"] + boom["outer"]["mass"] + boom["middle"]["mass"]
                + boom["inner"]["mass"] + p["rotator"]["mass"] + p["gripper"]["mass"] + p["load"]["rated"]
                + sum(c["mass"] for c in p["cylinders"].values()))
    assert math.isclose(crane.total_mass(), expected, rel_tol=1e-12)


def test_cylinder_masses_are_split_half_to_each_body(crane):
    """The paper's eq. 6 assumption: half of each cylinder's weight on each body it connects."""
    p = read_parameters(default_crane_path())
    bodies = {"slew": p["rotary_support"]["mass"], "alpha": p["column"]["mass"], "phi": p["boom"]["outer"]["mass"],
              "tele_middle": p["boom"]["middle"]["mass"], "tele_inner": p["boom"]["inner"]["mass"]
              + p["rotator"]["mass"] + p["gripper"]["mass"] + p["load"]["rated"]}
    link_of_joint = {"slew": "slew_housing", "alpha": "column", "phi": "boom_outer", "tele_middle": "boom_middle",
                     "tele_inner": "boom_inner"}
    for joint, mass in bodies.items():
        for cyl in p["cylinders"].values():
            mass += cyl["mass"] / 2 * [cyl["base"]["body"], cyl["rod_end"]["body"]].count(link_of_joint[joint])
        assert math.isclose(crane.model.inertias[crane.model.getJointId(joint)].mass, mass, rel_tol=1e-12)


def test_geometry_closed_form(crane):
    """Point C from the paper's geometry: K = O + L_K (sin psi, cos psi), C = K + L (sin theta, -cos theta)."""
    p = read_parameters(default_crane_path())
    data = crane.make_data()
    rng = np.random.default_rng(0)
    outer, middle, inner = p["boom"]["outer"], p["boom"]["middle"], p["boom"]["inner"]
    for _ in range(20):
        q = rng.uniform(crane.lower, crane.upper)
        slew, alpha, phi, s1, s2 = q
        psi = p["column"]["tilt_at_alpha_zero"] - alpha
        theta = p["boom"]["angle_at_phi_zero"] + phi - psi
        L = outer["length"] + middle["overhang"] + inner["overhang"] + p["tip"]["C"][0] + s1 + s2
        O = np.array(p["column"]["pivot"]) + [0, 0, p["rotary_support"]["pedestal_height"]]
        x = O[0] + p["column"]["length_OK"] * math.sin(psi) + L * math.sin(theta)
        z = O[2] + p["column"]["length_OK"] * math.cos(psi) - L * math.cos(theta)
        expected = np.array([x * math.cos(slew), x * math.sin(slew), z])
        assert np.allclose(crane.frame_position(data, q, "C"), expected, atol=1e-12)


def test_cylinder_capacity_by_hand(crane):
    column = crane.cylinder("column_cylinder")    # 125/70 at 230 bar, efficiency 0.95
    a1 = math.pi * 0.125 ** 2 / 4            # 12 271.8 mm^2
    a2 = a1 - math.pi * 0.070 ** 2 / 4        # 8 423.3 mm^2
    assert math.isclose(column.push_capacity, 0.95 * 230e5 * a1, rel_tol=1e-12)
    assert math.isclose(column.pull_capacity, 0.95 * 230e5 * a2, rel_tol=1e-12)
    assert math.isclose(column.push_capacity, 268.14e3, rel_tol=1e-4)
    assert math.isclose(column.pull_capacity, 184.05e3, rel_tol=1e-4)


def test_transmission_equals_finite_difference(crane):
    data = crane.make_data()
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = rng.uniform(crane.lower, crane.upper)
        for cyl in crane.cylinders:
            J = cyl.transmission(crane, data, q)
            h = 1e-6
            fd = np.array([(cyl.length(crane, data, q + h * e) - cyl.length(crane, data, q - h * e)) / (2 * h)
                           for e in np.eye(crane.nq)])
            assert np.allclose(J, fd, atol=1e-8)


def test_any_urdf_loads(ur5):
    assert ur5.nq == 6 and ur5.cylinders == ()
    assert np.all(np.isfinite(ur5.lower))


def test_continuous_joint_becomes_unbounded_revolute():
    from conftest import example_robot_urdf

    c = load_crane(example_robot_urdf("double_pendulum_description/urdf/double_pendulum_continuous.urdf"))
    assert c.model.nq == c.model.nv == 2
    assert np.all(np.isinf(c.lower)) and np.all(np.isinf(c.upper))


# ------------------------------------------------------------------------------------------------
# bad input: each a LiftplanError naming file and key; the CLI prints one line and exits 2
# ------------------------------------------------------------------------------------------------

def _write(tmp_path, text, name="crane.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _replace(old, new, count=1):
    assert old in DEFAULT_TOML, old
    return DEFAULT_TOML.replace(old, new, count)


BAD = {
    "missing key": (_replace("length_OK_mm = 2400.0\n", ""), "column.length_OK_mm", "missing"),
    "unknown key": (_replace("[load]\n", "[load]\ncolour = 1\n"), "load.colour", "unknown key"),
    "unit-less key": (_replace("pressure_bar = 230.0", "pressure = 230.0"), "system.pressure", "no unit"),
    "wrong-unit key": (_replace("length_OK_mm = 2400.0", "length_OK_m = 2.4"), "column.length_OK_m", "wrong unit"),
    "negative length": (_replace("length_OK_mm = 2400.0", "length_OK_mm = -2400.0"), "column.length_OK_mm",
                        "positive"),
    "negative bore": (_replace("bore_mm = 80.0", "bore_mm = -80.0"), "cylinders.telescope_middle.bore_mm",
                      "positive"),
    "rod not smaller than bore": (_replace("bore_mm = 63.0", "bore_mm = 36.0"), "cylinders.telescope_inner.rod_mm",
                                  "not smaller"),
    "attachment on a missing body": (_replace('body = "boom_outer", at_mm = [600.0', 'body = "boom_tip", at_mm = [600.0'),
                                     "cylinders.boom_cylinder.rod_end.body", "no body"),
    "stroke too short": (_replace("stroke_mm = 1170.0", "stroke_mm = 900.0"), "cylinders.boom_cylinder.stroke_mm",
                         "must run from"),
    "not TOML": ("name = \n", None, "not valid TOML"),
    "string for a number": (_replace("mass_kg = 380.0", 'mass_kg = "heavy"'), "column.mass_kg", "number"),
    "slew drive described twice": (_replace("slew_racks = 2", "slew_racks = 2\nslew_torque_Nm = 25000.0"),
                                   "rotary_support.slew_bore_mm", "described 2 ways"),
    "slew drive not described": (_replace("slew_bore_mm = 100.0\nslew_pinion_radius_mm = 73.0\n", ""),
                                 "rotary_support.slew_bore_mm", "described 0 ways"),
    "slew rack without pinion": (_replace("slew_pinion_radius_mm = 73.0\n", ""),
                                 "rotary_support.slew_pinion_radius_mm", "needs both"),
    "slew bore beyond bounds": (_replace("slew_bore_mm = 100.0", "slew_bore_mm = 1e9"), "rotary_support.slew_bore_mm",
                                "beyond"),
    "fractional racks": (_replace("slew_racks = 2", "slew_racks = 1.5"), "rotary_support.slew_racks", "whole number"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_parameter_file(tmp_path, case):
    text, key, words = BAD[case]
    path = _write(tmp_path, text)
    with pytest.raises(LiftplanError) as err:
        load_crane(path)
    message = str(err.value)
    assert str(path) in message and words in message
    if key:
        assert f"key '{key}'" in message


def test_malformed_urdf_names_file_and_line(tmp_path):
    path = _write(tmp_path, '<?xml version="1.0"?>\n<robot name="x">\n  <link name="a">\n</robot>\n', "bad.urdf")
    with pytest.raises(LiftplanError, match=r"bad\.urdf:4.*malformed URDF"):
        load_crane(path)


def test_urdf_with_unsupported_joint(tmp_path):
    text = ('<robot name="x"><link name="a"/><link name="b"/><joint name="j" type="planar">'
            '<parent link="a"/><child link="b"/></joint></robot>')
    with pytest.raises(LiftplanError, match="joint 'j' has type 'planar'"):
        load_crane(_write(tmp_path, text, "planar.urdf"))


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "liftplan", *args], capture_output=True, text=True, cwd=REPO)


def test_cli_bad_input_exits_2_without_traceback(tmp_path):
    path = _write(tmp_path, BAD["unit-less key"][0])
    result = run_cli("info", str(path))
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert result.stderr.count("\n") == 1 and "system.pressure" in result.stderr


def test_cli_info_json(tmp_path):
    result = run_cli("info", "--json")
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    assert [j["name"] for j in info["joints"]] == ["slew", "alpha", "phi", "tele_middle", "tele_inner"]
    boom = next(c for c in info["cylinders"] if c["name"] == "boom_cylinder")
    # 150 l/min into a 125 mm bore: 0.0025 / 0.012272 = 0.2037 m/s
    assert math.isclose(boom["extend_speed_at_pump_flow"], 150e-3 / 60 / (math.pi * 0.125 ** 2 / 4), rel_tol=1e-9)
    assert 8.0 <= info["reach"] <= 10.0


def test_cli_urdf_writes_atomically(tmp_path):
    out = tmp_path / "crane.urdf"
    result = run_cli("urdf", str(REPO / "urdf" / "default_crane.toml"), "-o", str(out))
    assert result.returncode == 0, result.stderr
    assert out.read_text() == (REPO / "urdf" / "default_crane.urdf").read_text()
    assert not [p for p in tmp_path.iterdir() if p.suffix == ".tmp"]
    result = run_cli("urdf", str(REPO / "urdf" / "default_crane.toml"), "-o", str(tmp_path / "no" / "x.urdf"))
    assert result.returncode == 2 and "output folder" in result.stderr


def test_slew_drive_oil_and_torque_by_hand(crane, tmp_path):
    """Two racks of bore 100 mm on a 73 mm pinion: D = 2 pi 0.1^2 / 4 * 0.073 = 1.146681e-3 m^3/rad, torque
    0.95 * 230 bar * D = 25.055 kN m (the URDF's slew effort). A motor of 500 cm3/rev through a 3.2:1 gear:
    D = 500e-6 * 3.2 / (2 pi) = 2.546479e-4 m^3/rad, 5.564 kN m; a torque rating of 20 kN m: D = 20e3 / (0.95 *
    230e5) = 9.153318e-4 m^3/rad."""
    assert crane.slew.displacement == pytest.approx(1.146681e-3, rel=1e-6)
    assert crane.slew.torque_capacity == pytest.approx(25.055e3, rel=1e-4)
    assert crane.effort_limit[0] == pytest.approx(25.055e3, rel=1e-4)
    rack = "slew_bore_mm = 100.0\nslew_pinion_radius_mm = 73.0\nslew_racks = 2"
    motor = load_crane(_write(tmp_path, _replace(rack, "slew_motor_cm3 = 500.0\nslew_gear_ratio = 3.2")))
    assert motor.slew.displacement == pytest.approx(2.546479e-4, rel=1e-6)
    assert motor.slew.torque_capacity == pytest.approx(5.564e3, rel=1e-3)
    rated = load_crane(_write(tmp_path, _replace(rack, "slew_torque_Nm = 20000.0")))
    assert rated.slew.displacement == pytest.approx(9.153318e-4, rel=1e-6)
    assert rated.slew.torque_capacity == pytest.approx(20e3, rel=1e-12)


def test_with_load_equals_a_regenerated_crane(crane, tmp_path):
    """Changing the payload on the model equals writing another rated load into the parameter file."""
    from liftplan.models.dynamics import gravity_torque

    heavier = crane.with_load(1500.0)
    path = _write(tmp_path, _replace("rated_kg = 1000.0", "rated_kg = 1500.0"))
    regenerated = load_crane(path)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(crane.lower, crane.upper)
        assert np.allclose(gravity_torque(heavier, q), gravity_torque(regenerated, q), rtol=1e-12, atol=1e-6)
    assert math.isclose(heavier.total_mass(), crane.total_mass() + 500.0)
    assert crane.load_mass == 1000.0 and heavier.load_mass == 1500.0
    with pytest.raises(LiftplanError, match="load_kg"):
        crane.with_load(-1.0)
