"""Every reproducer of issue 14 ("no input crashes it, no input hangs it, no wrong answer passes") as a
regression test: the command's exit status (2 bad input, never 1 or 3) and its one error line, which
names the file and key. Run through `planner.cli.main` in-process (stderr captured at the file
descriptor, so urdfdom's own console output would show too)."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from liftplan.models.crane import default_crane_path
from liftplan.models.files import write_atomic
from liftplan.planner.cli import main

from fuzzing import lift_text, small_plan_text, small_rao_text

CRANE_TOML = default_crane_path().read_text()
CRANE_URDF = default_crane_path().with_suffix(".urdf").read_text()
CASES = (Path(__file__).resolve().parent.parent / "examples" / "size_cases.toml").read_text()


def cli(capfd, *args) -> tuple[int, list[str], str]:
    status = main([str(a) for a in args])
    out, err = capfd.readouterr()
    return status, [x for x in err.splitlines() if x.strip()], out


def bad(capfd, pattern: str, *args) -> str:
    """The command must exit 2 with exactly one stderr line matching pattern."""
    status, err, _ = cli(capfd, *args)
    assert status == 2, (status, err)
    assert len(err) == 1, err
    assert re.search(pattern, err[0]), err[0]
    return err[0]


def write(tmp_path, name: str, text: str | bytes):
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


def lift_file(tmp_path, top: str = "", replace: tuple[str, str] | None = None, name="lift.toml"):
    """The fuzz seed lift file with top-level lines put before its first table, or one text replaced."""
    text = top + "\n" + lift_text()
    if replace:
        assert replace[0] in text
        text = text.replace(*replace)
    return write(tmp_path, name, text)


# ----------------------------------------------------------------------------------------------
# Text that is not UTF-8, in every reader
# ----------------------------------------------------------------------------------------------

def test_non_utf8_crane_file(tmp_path, capfd):
    path = write(tmp_path, "c.toml", b'name = "Kran\xe9"\n')
    bad(capfd, r"c\.toml:1: the crane parameter file is not UTF-8 text", "info", path)


def test_non_utf8_urdf_lift_plan_rao(tmp_path, capfd, crane):
    urdf = write(tmp_path, "c.urdf", CRANE_URDF.replace("default_crane", "Kran\xe9").encode("latin-1"))
    bad(capfd, r"c\.urdf:\d+: the URDF is not UTF-8", "info", urdf)
    lift = write(tmp_path, "l.toml", lift_text().replace('"rail"', '"Gel\xe4nder"').encode("latin-1"))
    bad(capfd, r"l\.toml:\d+: the lift file is not UTF-8", "plan", lift)
    plan = write(tmp_path, "p.json", small_plan_text(crane).replace('"test"', '"t\xe9st"').encode("latin-1"))
    bad(capfd, r"p\.json:1: the plan is not UTF-8", "check", plan)
    rao = write(tmp_path, "r.csv", small_rao_text().replace("box barge", "P\xe9niche").encode("latin-1"))
    bad(capfd, r"r\.csv:\d+: the table is not UTF-8", "sea", "--hs", 2, "--tp", 8, "--vessel", rao)


# ----------------------------------------------------------------------------------------------
# Wrong types where tables are expected
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("top, pattern", [
    ("limits = [1]", r"key 'limits': must be a table"),
    ("sea = 2.0", r"key 'sea': must be a table"),
    ("keep_out = [1, 2]", r"key 'keep_out': must be a list of tables"),
])
def test_lift_wrong_types(tmp_path, capfd, top, pattern):
    text = top + "\n" + lift_text().split(f"[{top.split()[0]}]")[0].split("[[keep_out]]")[0]
    if top.startswith("keep_out"):
        text = top + "\n" + lift_text().split("[[keep_out]]")[0]
    bad(capfd, r"lift\.toml: " + pattern, "plan", write(tmp_path, "lift.toml", text))


@pytest.mark.parametrize("old, new, pattern", [
    ("seed = 1", "seed = -1", r"key 'sea\.seed': out of range, got -1 \(valid: >= 0"),
    ("seed = 1", 'vessel = 5', r"key 'sea\.vessel': must be a file name, got 5"),
    ("tp_s = 8.0", "tp_s = 1e-300", r"key 'sea\.tp_s': out of range.*\(valid: >= 1 and <= 50\)"),
    ("hs_m = 2.0", "hs_m = 1e300", r"key 'sea\.hs_m': out of range.*<= 30"),
    ("start_time_s = 10.0", "start_time_s = 1e9", r"key 'sea\.start_time_s': out of range.*<= 10800"),
    ("gridpoints = 50", "gridpoints = 9223372036854775807", r"key 'limits\.gridpoints': out of range.*<= 5000"),
    ("gridpoints = 50", "gridpoints = 10000000", r"key 'limits\.gridpoints': out of range.*<= 5000"),
    ('name = "rail"', "name = 3", r"key 'keep_out\[0\]\.name': must be a non-empty string"),
    ("phi_deg = 45.0", "phi_deg = 1e300", r"key 'pickup\.phi_deg': out of range"),
])
def test_lift_values_out_of_range(tmp_path, capfd, old, new, pattern):
    bad(capfd, r"lift\.toml: " + pattern, "plan", lift_file(tmp_path, replace=(old, new)))


@pytest.mark.parametrize("old, new, pattern", [
    ("load_kg = 1000.0", "laod_kg = 1000.0", r"key 'laod_kg': unknown key \(did you mean 'load_kg'\?\)"),
    ("tp_s = 8.0", "tp_ss = 8.0", r"key 'sea\.tp_ss': unknown key \(did you mean 'tp_s'\?\)"),
    ("seed = 1", "sede = 1", r"key 'sea\.sede': unknown key \(did you mean 'seed'\?\)"),
    ("gridpoints = 50", "gridpionts = 50", r"key 'limits\.gridpionts': unknown key \(did you mean 'gridpoints'"),
    ("alpha_deg = 40.0", "alpah_deg = 40.0", r"key 'transport\.alpah_deg': unknown key \(did you mean 'alpha_deg'"),
    ("alpha_deg = 40.0", "alpha_rad = 0.7", r"key 'transport\.alpha_rad': unknown key \(did you mean 'alpha_deg'"),
    ("alpha_deg = 40.0", "alpha_mm = 0.7", r"key 'transport\.alpha_mm': unknown key \(wrong or missing unit: "
                                           r"write 'alpha_deg'\)"),
    ("gamma = 3.3", "colour = 3", r"key 'sea\.colour': unknown key \(valid: "),
])
def test_misspelt_lift_keys_named_with_the_likely_key(tmp_path, capfd, old, new, pattern):
    """A misspelt key of a lift file: exit 2 with the key it most likely means (difflib), none when none is near."""
    line = bad(capfd, r"lift\.toml: " + pattern, "plan", lift_file(tmp_path, replace=(old, new)), "-o", tmp_path / "p.json")
    if new.startswith("colour"):
        assert "did you mean" not in line


# ----------------------------------------------------------------------------------------------
# Values in range that make no sense (issue 24): exit 2 naming the key and the likely mistake
# ----------------------------------------------------------------------------------------------

def test_pedestal_in_metres_in_an_mm_key(tmp_path, capfd):
    bad(capfd, r"lift\.toml: key 'sea\.pedestal_mm': \[20\.0, 5\.0, 5\.0\] lies less than 100 mm from G in every "
               r"axis: metres typed into an mm key\? \(in mm that would be \[20000\.0, 5000\.0, 5000\.0\]\)",
        "plan", lift_file(tmp_path, replace=("pedestal_mm = [20000.0, 0.0, 3000.0]", "pedestal_mm = [20.0, 5.0, 5.0]")),
        "-o", tmp_path / "p.json")
    # at G itself, and one axis 100 mm or more away, are plausible
    for pedestal in ("[0.0, 0.0, 0.0]", "[0.0, 0.0, 100.0]", "[-150.0, 20.0, 5.0]"):
        from liftplan.planner.lift import read_lift

        path = lift_file(tmp_path, replace=("pedestal_mm = [20000.0, 0.0, 3000.0]", f"pedestal_mm = {pedestal}"))
        assert read_lift(path).sea is not None


def _jonswap_share(tp: float, gamma: float, lo: float, hi: float) -> float:
    """The share of a JONSWAP spectrum's m0 in lo <= omega <= hi, by quadrature of its closed-form shape
    (Journee & Massie eq. 5.69: the Pierson-Moskowitz shape omega^-5 exp(-5/4 (wp/omega)^4) times
    gamma^exp(-(omega - wp)^2 / (2 sigma^2 wp^2)), sigma 0.07 below and 0.09 above the peak)."""
    import math

    from scipy.integrate import quad

    wp = 2 * math.pi / tp

    def s(w):
        sigma = 0.07 if w <= wp else 0.09
        return w ** -5 * math.exp(-1.25 * (wp / w) ** 4) * gamma ** math.exp(-(w - wp) ** 2 / (2 * sigma ** 2 * wp ** 2))

    pieces = (1e-3 * wp, 0.9 * wp, wp, 1.1 * wp, 3 * wp, 100 * wp)
    total = sum(quad(s, a, b, limit=200)[0] for a, b in zip(pieces[:-1], pieces[1:])) + 0.25 * (100 * wp) ** -4
    cuts = sorted({lo, hi, *(p for p in pieces if lo < p < hi)})
    inside = sum(quad(s, a, b, limit=200)[0] for a, b in zip(cuts[:-1], cuts[1:]))
    return inside / total


@pytest.mark.parametrize("tp, gamma", [(1.5, 3.3), (2.2, 1.5)])
def test_sea_mostly_outside_the_rao_table(tmp_path, capfd, tp, gamma):
    """Tp 1.5 s at Hs 2 m on the default barge: about a fifth of the energy inside its RAO table. Exit 2
    naming tp_s and hs_m and the covered share, which a quadrature of the JONSWAP shape confirms."""
    line = bad(capfd, rf"lift\.toml: key 'sea\.tp_s': tp_s = {tp:g} s \(hs_m = 2 m\): only [0-9.]+ % of the sea's "
                      r"wave energy lies inside the RAO table of .* rad/s.* taken as zero \(valid: a sea with at "
                      r"least 90 % of its energy inside",
               "plan", lift_file(tmp_path, replace=("tp_s = 8.0\ngamma = 3.3", f"tp_s = {tp}\ngamma = {gamma}")),
               "-o", tmp_path / "p.json")
    share = float(re.search(r"only ([0-9.]+) %", line).group(1)) / 100
    lo, hi = (float(x) for x in re.search(r"\(([0-9.e-]+) \.\. ([0-9.e-]+) rad/s", line).groups())
    # the reader's shares are trapezoid sums on the spectrum's own 400-point axis (`RAOTable.frequency_coverage`),
    # the table's edge falling between two samples: within 1 % of the quadrature near the peak
    assert share == pytest.approx(_jonswap_share(tp, gamma, lo, hi), abs=1e-2)
    assert share < 0.9


def test_a_sea_well_inside_the_table_passes(tmp_path):
    from liftplan.planner.lift import read_lift

    assert read_lift(lift_file(tmp_path, replace=("tp_s = 8.0", "tp_s = 4.0"))).sea.tp == 4.0


def test_load_far_above_the_rated_load(tmp_path, capfd):
    bad(capfd, r"lift\.toml: key 'load_kg': 1600 kg is 1\.6 x the crane's rated load of 1000 kg .*a digit too many, "
               r"or another unit\? \(valid: 0 \.\. 1\.5 x the rated load = 1500 kg",
        "plan", lift_file(tmp_path, replace=("load_kg = 1000.0", "load_kg = 1600.0")), "-o", tmp_path / "p.json")
    from liftplan.planner.lift import read_lift

    assert read_lift(lift_file(tmp_path, replace=("load_kg = 1000.0", "load_kg = 1500.0"))).load == 1500.0


def test_start_time_option_bounded(tmp_path, capfd):
    bad(capfd, r"key '--start-time': out of range.*<= 10800", "plan", lift_file(tmp_path), "--start-time", "1e9",
        "-o", tmp_path / "p.json")
    assert not (tmp_path / "p.json").exists()


@pytest.mark.parametrize("old, new, pattern", [
    ("[[cases]]", "cases = [1, 2]", r"key 'cases': must be a list of tables"),
    ("pedestal_mm = [20000.0, 0.0, 3000.0]", 'pedestal_mm = ["a", "b", "c"]', r"key 'sea_states\[1\]\.pedestal_mm'"),
    ("pedestal_mm = [20000.0, 0.0, 3000.0]", 'pedestal_m = ["a", "b", "c"]', r"key 'sea_states\[1\]\.pedestal_m'"),
    ("pedestal_mm = [20000.0, 0.0, 3000.0]", "pedestal_mm = [20.0, 0.0, 3.0]",
     r"key 'sea_states\[1\]\.pedestal_mm': \[20\.0, 0\.0, 3\.0\] lies less than 100 mm from G in every axis: "
     r"metres typed into an mm key\?"),
    ("lift_time_s = 12.0", "lift_time_s = 1e-300", r"key 'cases\[0\]\.lift_time_s': lift_time_s = 1e-300 "
                                                    r"\(valid: >= 0\.1 s, <= 3600\)"),
    ("samples = 101", "samples = 9223372036854775807", r"key 'samples'.*<= 10000"),
    ("samples = 101", "samples = 10000000", r"key 'samples'.*<= 10000"),
    ("tp_s = 6.5", "tp_s = 1e-300", r"key 'sea_states\[1\]\.tp_s'"),
    ("hs_m = 1.5", "hs_m = 1e300", r"key 'sea_states\[1\]\.hs_m'"),
    ("hs_m = 1.5", 'hs_m = 1.5\nmethod = "rows"', r"key 'sea_states\[1\]\.method': sizing takes"),
])
def test_sizing_cases_bad(tmp_path, capfd, old, new, pattern):
    assert old in CASES
    text = CASES.replace(old, new, 1)
    if old == "[[cases]]":   # a top-level `cases = [...]`: before the first table, without the [[cases]]
        text = new + "\n" + CASES.split("[[cases]]")[0]
    cases = write(tmp_path, "cases.toml", text)
    bad(capfd, r"cases\.toml: " + pattern, "size", "--cases", cases)


def test_rao_header_value_checked(tmp_path, capfd):
    rao = write(tmp_path, "r.csv", small_rao_text().replace("# zg_m: 1", "# zg_m: abc"))
    bad(capfd, r"r\.csv: key 'zg_m': 'abc' is not a number", "sea", "--hs", 2, "--tp", 8, "--vessel", rao)


# ----------------------------------------------------------------------------------------------
# plan.json: base motion, shapes, nulls, NaN, nesting
# ----------------------------------------------------------------------------------------------

def _plan(tmp_path, crane, change) -> str:
    doc = json.loads(small_plan_text(crane))
    change(doc)
    return write(tmp_path, "p.json", json.dumps(doc))


@pytest.mark.parametrize("change, pattern", [
    (lambda d: d["base_motion"]["quaternion_xyzw"].__setitem__(0, [0, 0, 0, 0]),
     r"key 'quaternion_xyzw': quaternion 0 has norm 0"),
    (lambda d: d["base_motion"].__setitem__("position", [[0.0, 0.0]] * 7), r"key 'position': shape \[7, 2\]"),
    (lambda d: d["base_motion"].__setitem__("velocity", None), r"key 'velocity': must be an array of numbers"),
    (lambda d: d["base_motion"]["t"].__setitem__(2, None), r"key 't': must be an array of numbers"),
    (lambda d: d["base_motion"]["acceleration"][1].__setitem__(0, float("nan")),
     r"key 'acceleration': contains NaN or infinite values"),
    (lambda d: d.__setitem__("base_motion", 5), r"key 'base_motion': must be an object or null"),
    (lambda d: d["q"].__setitem__(1, [0.0] * 4), r"key 'q': must be an array of numbers.*rows of one length"),
    (lambda d: d["v"][3].__setitem__(1, "fast"), r"key 'v': must be an array of numbers"),
    (lambda d: d["a"][3].__setitem__(1, float("inf")), r"key 'a': contains NaN or infinite values"),
])
def test_plan_json_bad(tmp_path, capfd, crane, change, pattern):
    bad(capfd, r"p\.json.*" + pattern, "check", _plan(tmp_path, crane, change))


def test_plan_json_deeply_nested(tmp_path, capfd, crane):
    doc = small_plan_text(crane)
    path = write(tmp_path, "p.json", doc.replace('"lift"', '"deep": ' + "[" * 100000 + "]" * 100000 + ', "lift"')
                 if '"lift"' in doc else doc[:-1] + ', "deep": ' + "[" * 100000 + "]" * 100000 + "}")
    bad(capfd, r"p\.json: not JSON that a plan can be: nested deeper than 64", "check", path)


def test_check_end_factor_bounded(tmp_path, capfd, crane):
    path = write(tmp_path, "p.json", small_plan_text(crane))
    bad(capfd, r"key '--end-factor': --end-factor 1e\+300 \(valid: 0\.1 \.\. 10\)", "check", path,
        "--end-factor", "1e300")


# ----------------------------------------------------------------------------------------------
# URDF values Pinocchio coerces silently
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("old, new, pattern", [
    ('<limit lower="-3.31612557879" upper="3.31612557879"', '<limit lower="1" upper="-1"',
     r"joint 'slew': limit lower 1 is not below upper -1"),
    ('<mass value="420"/>', '<mass value="-420"/>', r"link 'slew_housing': mass -420 kg is negative"),
    ('<mass value="420"/>', '<mass value="heavy"/>', r"link 'slew_housing' mass: value=\"heavy\""),
    ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', r"joint 'slew': the axis is zero"),
    ('ixy="0"', 'ixy="1e4"', r"link 'slew_housing': the inertia matrix is not positive semi-definite"),
    ('<parent link="base_link"/>', '<parent link="nowhere"/>', r"Pinocchio cannot read this URDF"),
])
def test_urdf_values_checked(tmp_path, capfd, old, new, pattern):
    assert old in CRANE_URDF, old
    path = write(tmp_path, "c.urdf", CRANE_URDF.replace(old, new, 1))
    bad(capfd, r"c\.urdf: " + pattern, "info", path)


def test_urdfdom_message_is_one_line(tmp_path, capfd):
    """urdfdom writes several lines to the process's stderr for a joint without limits; the CLI says one."""
    path = write(tmp_path, "c.urdf", '<robot name="x"><link name="a"/><link name="b"/><joint name="j" '
                                     'type="revolute"><parent link="a"/><child link="c"/></joint></robot>')
    line = bad(capfd, r"c\.urdf: ", "info", path)
    assert "revolute joint needs a <limit>" in line


# ----------------------------------------------------------------------------------------------
# Wrong answers that passed; strict JSON
# ----------------------------------------------------------------------------------------------

def test_nan_never_passes_a_limit():
    from liftplan.planner.check import LimitResult
    r = LimitResult("boom.buckling", float("nan"), 0, 0.0, (0.0,), float("nan"), 1.0, "N")
    assert not r.passed
    assert json.loads(json.dumps(r.to_dict(), allow_nan=True))["passed"] is False


def test_json_output_is_strict(tmp_path, capfd):
    """info --json of a URDF with a continuous joint (unbounded limits) printed -Infinity; now null."""
    urdf = CRANE_URDF.replace('<joint name="slew" type="revolute">', '<joint name="slew" type="continuous">')
    status, err, out = cli(capfd, "info", "--json", write(tmp_path, "c.urdf", urdf))
    assert status == 0, err
    assert "Infinity" not in out and "NaN" not in out
    doc = json.loads(out, parse_constant=lambda c: pytest.fail(f"{c} in --json output"))
    assert doc["joints"][0]["lower"] is None and doc["joints"][0]["upper"] is None


# ----------------------------------------------------------------------------------------------
# Exit status 3 for an internal error; atomic writes; reproducible HTML
# ----------------------------------------------------------------------------------------------

def test_internal_error_is_status_3_one_line(monkeypatch, capfd):
    import liftplan.planner.cli as cli_module

    def boom(args):
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setitem(cli_module.COMMANDS, "info", (boom, "", ""))
    status, err, _ = cli(capfd, "info")
    assert status == 3 and len(err) == 1
    assert err[0].startswith("liftplan: internal error (a bug, not your input): ZeroDivisionError")
    log = re.search(r"traceback in (\S+)", err[0]).group(1)
    assert "Traceback" in Path(log).read_text()
    os.unlink(log)
    status, err, _ = cli(capfd, "info", "--verbose")
    assert status == 3 and err[0] == "Traceback (most recent call last):" and err[-1].startswith("liftplan: internal")


def test_stale_temporary_files_cleaned(tmp_path):
    """A writer killed between mkstemp and rename leaves .NAME.<pid>.<random>.tmp; the next write removes it
    (its process is gone), but not the temporary file of a live writer."""
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    stale = tmp_path / f".plan.json.{dead}.abc123.tmp"
    stale.write_text("")
    live = tmp_path / f".plan.json.{os.getpid()}.def456.tmp"
    live.write_text("")
    old = tmp_path / ".plan.json.xyz.tmp"           # an older pattern without a pid, two hours old
    old.write_text("")
    os.utime(old, (time.time() - 7200, time.time() - 7200))
    other = tmp_path / ".report.md.1.x.tmp"         # another file's temporary: not ours to touch
    other.write_text("")
    write_atomic(tmp_path / "plan.json", "{}\n")
    assert (tmp_path / "plan.json").read_text() == "{}\n"
    assert not stale.exists() and not old.exists()
    assert live.exists() and other.exists()


def test_plan_html_ids_from_content(tmp_path, crane):
    """plan.html embedded meshcat's time-based uuid1s: two exports of one plan differed; now byte-identical."""
    from liftplan.planner.html import export_html

    plan = write(tmp_path, "p.json", small_plan_text(crane))
    a, b = export_html(plan, tmp_path / "a.html"), export_html(plan, tmp_path / "b.html")
    assert a.read_bytes() == b.read_bytes()


def test_nan_never_passes_a_size():
    """A sizing case with lift_time_s = 1e-300 gave NaN rod forces and "buckling": NaN, "passed": true."""
    import numpy as np

    from liftplan.models.hydraulics import SizeRequirement, check_size

    force = np.array([1e4, np.nan, 2e4])
    req = SizeRequirement("boom", force, np.array([1.0, 1.1, 1.2]), (1.0, 1.2), 1.0, 0.5, 2.3e7, 0.95)
    c = check_size(0.1, 0.05, req)
    assert not c.passed
    assert any("buckling utilisation is not a number" in r for r in c.reasons)


def test_lone_surrogates_in_plan_json(tmp_path, capfd, crane):
    """JSON may escape a lone surrogate, which no UTF-8 encoder takes: in a key the error line names, and in
    the embedded crane text whose hash is checked."""
    doc = small_plan_text(crane)
    bad(capfd, r"p\.json: key 'format': format '\\ud800'", "check",
        write(tmp_path, "p.json", doc.replace('"liftplan.plan/2"', '"\\ud800"', 1)))
    plan = json.loads(doc)
    plan["crane_file"]["text"] = "\ud800" + plan["crane_file"]["text"]
    bad(capfd, r"key 'crane_file': the crane's text does not match its sha256", "check",
        write(tmp_path, "p.json", json.dumps(plan)))


def test_sizing_work_bounded(tmp_path, capfd):
    """1000 cases x 1000 sea states x 10000 samples passed every per-key bound and would run for days."""
    cases = CASES.split("[[cases]]")[0].replace("samples = 101", "samples = 10000")
    seas = "".join(f'[[sea_states]]\nname = "s{i}"\n' for i in range(300))
    case = CASES[CASES.index("[[cases]]"):]
    bad(capfd, r"cases\.toml: key 'samples': .* dynamics evaluations \(valid: at most 2000000",
        "size", "--cases", write(tmp_path, "cases.toml", cases.split("[[sea_states]]")[0] + seas + case))


@pytest.mark.parametrize("args, pattern", [
    (["plan", "--method", "ocp", "--duration", "1e300"], r"key '--duration': --duration 1e\+300"),
    (["plan", "--method", "ocp", "--nodes", "100000"], r"key '--nodes': --nodes 100000 \(valid: 10 to 2000 intervals\)"),
    (["plan", "--method", "ocp", "--nodes", "1"], r"key '--nodes': --nodes 1 \(valid: 10 to 2000 intervals\)"),
    (["bench", "--repeats", "1000000000"], r"key '--repeats': --repeats 1000000000 \(valid: 1 \.\. 1000\)"),
    (["sea", "--hs", "2", "--tp", "1e-300"], r"key '--tp': --tp 1e-300 \(valid: 1 \.\. 50\)"),
])
def test_option_sizes_bounded(tmp_path, capfd, args, pattern):
    bad(capfd, pattern, *args)


def test_warnings_one_line_ours_shown_numpy_only_verbose(monkeypatch, capfd):
    import warnings

    import numpy as np

    import liftplan.planner.cli as cli_module

    def noisy(args):
        np.log(np.zeros(1))                      # numpy: RuntimeWarning: divide by zero
        from liftplan.models.seakeeping import rao
        warnings.warn_explicit("RAO table used\nbeyond its range", UserWarning, rao.__file__, 1)
        return 0

    monkeypatch.setitem(cli_module.COMMANDS, "info", (noisy, "", ""))
    status, err, _ = cli(capfd, "info")
    assert status == 0 and err == ["liftplan: warning: RAO table used beyond its range"]
    status, err, _ = cli(capfd, "info", "-v")
    assert len(err) == 2 and any("RuntimeWarning: divide by zero" in x for x in err)


def test_rao_values_bounded(tmp_path, capfd):
    """An amplitude of 1e300 read fine and overflowed the response spectra (a RuntimeWarning, then inf)."""
    text = small_rao_text()
    row = next(x for x in text.splitlines() if x.startswith("0.5,0,heave,"))
    cells = row.split(",")
    cells[3] = "1e300"
    rao = write(tmp_path, "r.csv", text.replace(row, ",".join(cells)))
    bad(capfd, r"r\.csv:\d+: key 'amplitude': amplitude 1e300 is out of range \(valid: 0 \.\. 100\)",
        "sea", "--hs", 2, "--tp", 8, "--vessel", rao)
