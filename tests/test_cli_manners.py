"""The command behaves like a Unix tool: --version, a closed pipe, Ctrl-C and SIGTERM (exit status, no
traceback, no partial file, no child process left), defaults in every --help, JSON with units."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from liftplan.planner.cli import COMMANDS, build_parser

CLI = [sys.executable, "-m", "liftplan"]


def _children(pid: int) -> set[int]:
    """Every process whose parent is pid (from /proc)."""
    out = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.add(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_version():
    from liftplan import __version__

    run = subprocess.run([*CLI, "--version"], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and run.stdout.strip() == f"liftplan {__version__}"


def test_a_closed_pipe_ends_quietly():
    """`liftplan info | head -0`: the reader is gone before anything is written."""
    with subprocess.Popen([*CLI, "info"], stdout=subprocess.PIPE, stderr=subprocess.PIPE) as proc:
        proc.stdout.close()
        err = proc.stderr.read().decode()
        assert proc.wait(timeout=60) == 141
    assert err == ""


def _wait_for(proc, text: str, timeout: float) -> str:
    """Read proc's stderr until `text` appears (or fail after timeout s)."""
    seen, end = "", time.monotonic() + timeout
    os.set_blocking(proc.stderr.fileno(), False)
    while time.monotonic() < end:
        chunk = proc.stderr.read()
        if chunk:
            seen += chunk.decode()
            if text in seen:
                return seen
        elif proc.poll() is not None:
            break
        time.sleep(0.1)
    pytest.fail(f"no {text!r} within {timeout} s; stderr: {seen}")


def _rest(proc) -> str:
    os.set_blocking(proc.stderr.fileno(), True)
    return proc.stderr.read().decode()


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143)])
def test_ocp_plan_interrupted(tmp_path, sig, status):
    """A signal while IPOPT works: "interrupted", the signal's status, no plan file, no temporary file. At
    2000 intervals IPOPT takes many seconds: the signal comes at its first iteration (which ends the build's
    announcement, "... done"), long before its last."""
    out = tmp_path / "plan.json"
    with subprocess.Popen([*CLI, "plan", "--method", "ocp", "--nodes", "2000", "-o", str(out)],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          env={**os.environ, "LIFTPLAN_PROGRESS": "1"}) as proc:
        try:
            _wait_for(proc, "OCP: building the problem and its derivatives done", timeout=300)
            proc.send_signal(sig)
            assert proc.wait(timeout=120) == status
        finally:
            proc.kill()
        err = _rest(proc)
    assert "liftplan: interrupted" in err and "Traceback" not in err and "infeasible" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_view_server_interrupted_leaves_no_server(tmp_path, sig, status):
    """`liftplan view` on a live meshcat server (127.0.0.1): a signal ends it and its server process."""
    from liftplan.planner.lift import plan_lift_toppra, read_lift
    from liftplan.planner.planfile import write_plan

    plan = write_plan(tmp_path / "plan.json", plan_lift_toppra(read_lift()).doc)
    with subprocess.Popen([*CLI, "view", str(plan)], stdout=subprocess.PIPE, stderr=subprocess.PIPE) as proc:
        try:
            deadline = time.monotonic() + 120
            line = b""
            while b"meshcat:" not in line and time.monotonic() < deadline:
                line = proc.stdout.readline()
                assert line or proc.poll() is None, _rest(proc)
            url = line.decode().split()[1]
            assert url.startswith("http://127.0.0.1:")
            servers = _children(proc.pid)
            assert servers, "no meshcat server process"
            proc.send_signal(sig)
            assert proc.wait(timeout=60) == status
        finally:
            proc.kill()
        err = _rest(proc)
    assert "liftplan: interrupted" in err and "Traceback" not in err
    time.sleep(0.5)
    assert not [pid for pid in servers if _alive(pid)]


def test_every_option_states_its_default():
    """Each option with a default says it in --help; each without one says what happens instead."""
    parser = build_parser()
    for name in COMMANDS:
        sub = parser._subparsers._group_actions[0].choices[name]
        text = " ".join(sub.format_help().split())
        for action in sub._actions:
            if not action.option_strings or action.nargs == 0:      # positionals, flags, --help
                continue
            if action.default is None:
                assert action.required or "none:" in action.help, (name, action.dest)
            else:
                assert f"(default: {action.default})" in text, (name, action.dest)


def test_info_json_has_units_and_check_json_no_class_names(tmp_path):
    run = subprocess.run([*CLI, "info", "--json"], capture_output=True, text=True, timeout=60)
    info = json.loads(run.stdout)
    # the unit in every key (issue 24): the default crane's 125 mm column cylinder at 230 bar, 150 l/min
    assert info["system"]["pressure_Pa"] == 230e5 and info["system"]["pump_flow_m3s"] == pytest.approx(150 / 6e4)
    column = next(c for c in info["cylinders"] if c["name"] == "column_cylinder")
    assert column["bore_m"] == 0.125 and column["push_capacity_N"] == pytest.approx(0.95 * 230e5 * math.pi * 0.125 ** 2 / 4)
    assert info["rated_load_kg"] == 1000.0 and "reach_m" in info and "total_mass_kg" in info
    assert {j["unit"] for j in info["joints"]} == {"rad", "m"} and "joints.lower, joints.upper" in info["units"]
    # the older keys stay beside them, the same numbers (tests/test_crane.py reads them)
    assert column["bore"] == column["bore_m"] and info["reach"] == info["reach_m"]
    from liftplan.planner.lift import plan_lift_toppra, read_lift
    from liftplan.planner.planfile import write_plan

    plan = write_plan(tmp_path / "plan.json", plan_lift_toppra(read_lift()).doc)
    run = subprocess.run([*CLI, "check", str(plan), "--json"], capture_output=True, text=True, timeout=120)
    report = json.loads(run.stdout)
    assert report["options"]["base"] == "moving" and "BaseMotion" not in run.stdout


def test_quiet_and_verbose_anywhere_on_the_line(tmp_path):
    """-q and -v work before and after the sub-command (issue 24): no progress line, no solve-time note."""
    for args in (["-q", "plan"], ["plan", "-q"], ["-v", "plan", "-q"], ["plan", "-q", "-v"]):
        run = subprocess.run([*CLI, *args, "-o", str(tmp_path / "plan.json")], capture_output=True, text=True,
                             timeout=120)
        assert run.returncode == 0, run.stderr
        assert "solved in" not in run.stderr and run.stderr == "", (args, run.stderr)
    loud = subprocess.run([*CLI, "plan", "-o", str(tmp_path / "plan.json")], capture_output=True, text=True,
                          timeout=120)
    assert "liftplan: toppra solved in" in loud.stderr


@pytest.mark.parametrize("args, meant", [
    (["plan", "--methd", "ocp"], "--method"),
    (["check", "plan.json", "--monte-karlo", "5"], "--monte-carlo"),
    (["sea", "--hs", "2", "--tpp", "8"], "--tp"),
])
def test_a_misspelt_option_gets_a_suggestion(args, meant):
    run = subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and f"did you mean {meant}?" in run.stderr, run.stderr


def test_windows_json_heading_is_a_number(tmp_path):
    """windows --json: the vessel's heading a number (null with --best-heading), not text (issue 24)."""
    from fuzzing import NORA3, hand_result_bytes, hand_result_seed

    op = tmp_path / "op.nc"
    op.write_bytes(hand_result_bytes(hand_result_seed()))
    for option, heading in ((["--vessel-heading-deg", "90"], 90.0), (["--best-heading"], None)):
        run = subprocess.run([*CLI, "-q", "windows", str(op), "--hindcast", str(NORA3), *option, "--json"],
                             capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, run.stderr
        out = json.loads(run.stdout)["hindcast"]
        assert out["vessel_heading_deg"] == heading and out["best_heading"] is (heading is None)
        if heading is not None:
            assert isinstance(out["vessel_heading_deg"], float)
