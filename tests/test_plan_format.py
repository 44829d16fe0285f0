"""plan.json format 2: the check sees the true peak of the motion, plans travel between machines with their
crane, format 1 is still read, files follow the umask and repeat byte for byte."""
from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

from liftplan.models.crane import load_crane
from liftplan.planner.lift import plan_lift_ocp, plan_lift_toppra, read_lift, sea_motion
from liftplan.planner.check import check_plan, check_trajectory
from liftplan.planner.planfile import read_plan
from liftplan.planner.planfile import motion_rows, write_plan


@pytest.fixture(scope="module")
def lift():
    return read_lift()


@pytest.fixture(scope="module")
def planned(lift):
    """The default lift planned by both planners, calm and in the lift file's sea."""
    calm = dataclasses.replace(lift, sea=None)
    out = {}
    for sea_name, the_lift in (("calm", calm), ("sea", lift)):
        toppra = plan_lift_toppra(the_lift)
        out["toppra", sea_name] = (the_lift, toppra)
        out["ocp", sea_name] = (the_lift, plan_lift_ocp(the_lift, warm=toppra))
    return out


@pytest.mark.parametrize("method", ["toppra", "ocp"])
@pytest.mark.parametrize("sea", ["calm", "sea"])
def test_check_of_the_plan_file_finds_the_true_peak(planned, method, sea, tmp_path):
    """The check of plan.json, as read back from the file, against a replay of the planner's exact motion
    (toppra's parameterisation, the OCP's piecewise-constant accelerations) 20 x finer than the file, both
    sides of every acceleration jump: every limit's peak within 0.5 % (issue 14, item 4)."""
    lift, p = planned[method, sea]
    assert p.feasible, p.message
    path = write_plan(tmp_path / "plan.json", p.doc)
    from_file = check_plan(path)
    r = p.result
    t, q, v, a, _ = motion_rows(r.sample, r.t, 20 * (2 if method == "toppra" else 4))
    base = sea_motion(lift, t) if lift.sea is not None else None
    exact = check_trajectory(lift.crane, t, q, v, a, base, load_kg=lift.load)
    compared = 0
    for limit in exact.limits:
        if limit.utilisation_max < 0.05 or limit.name.endswith(".stroke"):
            continue
        seen = from_file.limit(limit.name).utilisation_max
        assert seen == pytest.approx(limit.utilisation_max, rel=5e-3), limit.name
        compared += 1
    assert compared >= 5


def test_a_check_at_one_side_of_each_jump_would_miss_the_peak(planned):
    """Why plans store both sides: the default toppra plan sampled once per gridpoint (format 1's way)
    understates some limit's peak by more than 10 % against the exact motion."""
    lift, p = planned["toppra", "calm"]
    r = p.result
    one_sided = check_trajectory(lift.crane, r.t, r.q, r.v, r.a, None, load_kg=lift.load)
    t, q, v, a, _ = motion_rows(r.sample, r.t, 20)
    exact = check_trajectory(lift.crane, t, q, v, a, None, load_kg=lift.load)
    under = max((x.utilisation_max - one_sided.limit(x.name).utilisation_max) / x.utilisation_max
                for x in exact.limits if x.utilisation_max > 0.05)
    assert under > 0.10


def test_motion_rows_of_a_known_piecewise_motion():
    """Rows of a motion with a known acceleration jump at t = 1 (a = 1 before, -1 after): the jump is
    stored twice, before then after; q and v are those of the closed form."""
    def sample(t):
        t = np.asarray(t)
        a = np.where(t < 1.0, 1.0, -1.0)
        v = np.where(t < 1.0, t, 1.0 - (t - 1.0))
        q = np.where(t < 1.0, t ** 2 / 2, 0.5 + (t - 1.0) - (t - 1.0) ** 2 / 2)
        return q[:, None], v[:, None], a[:, None]

    t, q, v, a, interval = motion_rows(sample, [0.0, 1.0, 2.0], 2)
    assert t.tolist() == [0.0, 0.5, 1.0, 1.0, 1.5, 2.0]
    assert a[:, 0].tolist() == [1.0, 1.0, 1.0, -1.0, -1.0, -1.0]
    assert q[:, 0] == pytest.approx([0.0, 0.125, 0.5, 0.5, 0.875, 1.0])
    assert interval.tolist() == [0, 0, 0, 1, 1, 1]


def test_plan_travels_with_its_crane(planned, tmp_path):
    """A plan copied alone to another folder is checked against the crane it embeds; an edited crane file
    beside it is reported, and --crane checks against the file as it is now."""
    lift, p = planned["toppra", "calm"]
    crane_file = tmp_path / "mine" / "crane.toml"
    crane_file.parent.mkdir()
    shutil.copy(lift.crane.source, crane_file)
    mine = load_crane(crane_file).with_load(lift.load)
    doc = dict(p.doc, crane=str(crane_file), crane_file={"type": "toml", "sha256": mine.content_hash,
                                                         "text": mine.source_text})
    plan_path = write_plan(tmp_path / "mine" / "plan.json", doc)
    assert json.loads(plan_path.read_text())["crane"] == "crane.toml"     # relative to the plan
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    copied = shutil.copy(plan_path, elsewhere / "plan.json")
    plan = read_plan(copied)
    assert "not found" in plan.notes[0]
    assert check_plan(copied).ok
    crane_file.write_text(crane_file.read_text().replace("pressure_bar = 230", "pressure_bar = 120"))
    plan = read_plan(plan_path)
    assert any("has changed since planning" in n for n in plan.notes)
    assert check_plan(plan_path).ok            # the embedded crane, as planned
    result = subprocess.run([sys.executable, "-m", "liftplan", "check", str(plan_path), "--crane", str(crane_file)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 1, result.stdout + result.stderr      # 120 bar does not hold the lift


def test_builtin_crane_is_named_default_and_a_hand_edited_embedding_is_refused(planned, tmp_path):
    _, p = planned["toppra", "calm"]
    assert p.doc["crane"] == "default" and p.doc["format"] == "liftplan.plan/2"
    doc = json.loads(json.dumps(p.doc))
    doc["crane_file"]["text"] += "\n# edited\n"
    path = write_plan(tmp_path / "p.json", doc)
    result = subprocess.run([sys.executable, "-m", "liftplan", "check", str(path)], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 2
    assert "does not match its sha256" in result.stderr and len(result.stderr.strip().splitlines()) == 1


# A motion that is one cubic polynomial per joint, q = c0 + c1 u + c2 u^2 + c3 u^3 with u = t - 2.5 s, sampled
# once a second: a cubic Hermite interpolation of (q, v) is exact for it, and so is a linear a (a' is
# constant), so a check between the samples sees the motion itself there. The boom angle phi peaks at
# t = 2.5 s, halfway between two samples, at 1.9 rad; the slew speed peaks there too, at 0.3 rad/s.
CUBIC = np.array([[0.0, 0.3, 0.0, -0.02 / 3],      # slew: v = 0.3 - 0.02 u^2
                  [0.25, 0.075, 0.0, -0.004],      # alpha: rising 0.0625 .. 0.3715 rad
                  [1.9, 0.0, -0.05, 0.004],        # phi: 1.9 - 0.05 u^2 + 0.004 u^3
                  [0.6, 0.1, 0.01, 0.002],         # tele_middle
                  [0.5, -0.05, 0.02, 0.001]])      # tele_inner


def cubic_motion(t):
    u = np.asarray(t, dtype=float)[:, None] - 2.5
    c0, c1, c2, c3 = CUBIC.T
    return (c0 + c1 * u + c2 * u ** 2 + c3 * u ** 3, c1 + 2 * c2 * u + 3 * c3 * u ** 2, 2 * c2 + 6 * c3 * u)


def test_format_1_plans_are_checked_between_their_samples_on_the_cubic_through_them(crane, tmp_path):
    """A format-1 plan (no interpolation stated) of the cubic motion above, five samples: the check adds the
    midpoints, and there its configurations are the cubic's own (computed here), its joint torques Pinocchio's
    RNEA of the cubic's exact state, and the peaks it reports the true ones, between the samples: phi's
    position 1.9 rad and the slew's speed 0.3 rad/s at t = 2.5 s (the samples alone see 1.888 rad)."""
    t = np.arange(5.0)
    q, v, a = cubic_motion(t)
    assert q[:, 2].max() == pytest.approx(1.888)    # at t = 3 s: the samples miss the peak by 12 mrad
    doc = {"format": "liftplan.plan/1", "method": "other-tool", "crane": crane.source,
           "joint_names": list(crane.joint_names), "t": t.tolist(), "q": q.tolist(), "v": v.tolist(),
           "a": a.tolist(), "load_kg": crane.load_mass, "base_motion": None}
    path = tmp_path / "v1.json"
    path.write_text(json.dumps(doc))
    report = check_plan(path)
    assert report.t.tolist() == [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0]
    exact_q, exact_v, exact_a = cubic_motion(report.t)
    np.testing.assert_allclose(report.q, exact_q, rtol=0, atol=1e-12)
    data = crane.model.createData()
    rnea = np.array([pin.rnea(crane.model, data, *x) for x in zip(exact_q, exact_v, exact_a)])
    np.testing.assert_allclose(report.loads.tau, rnea, rtol=1e-10, atol=1e-6)
    dense = np.linspace(0.0, 4.0, 4001)
    dq, dv, _ = cubic_motion(dense)
    phi, slew = report.limit("phi.position"), report.limit("slew.speed")
    assert phi.value == pytest.approx(dq[:, 2].max(), abs=1e-12) and phi.t == 2.5
    assert slew.value == pytest.approx(np.abs(dv[:, 0]).max(), abs=1e-12) and slew.t == 2.5


def test_output_files_follow_the_umask(planned, tmp_path):
    _, p = planned["toppra", "calm"]
    for mask, mode in ((0o027, 0o640), (0o022, 0o644)):
        old = os.umask(mask)
        try:
            path = write_plan(tmp_path / f"plan-{mask:o}.json", p.doc)
        finally:
            os.umask(old)
        assert path.stat().st_mode & 0o777 == mode


def _run_twice(tmp_path, *args):
    """Run `liftplan ARGS` twice, each in a fresh working folder (the output folder `out` inside it, the
    same relative path both times: the page names the plan by the path it was given); both output folders."""
    folders = []
    for k in range(2):
        cwd = tmp_path / f"run-{k}"
        (cwd / "out").mkdir(parents=True)
        run = subprocess.run([sys.executable, "-m", "liftplan", *args], capture_output=True, text=True, cwd=cwd)
        assert run.returncode == 0, run.stderr
        assert "solved in" in run.stderr          # the solve time goes to stderr, not into the files
        folders.append(cwd / "out")
    return folders


@pytest.mark.parametrize("name, args", [
    ("demo", ("demo", "--out", "out")),
    ("ocp", ("plan", "--method", "ocp", "-o", "out/plan.json", "--report", "out/report.md")),
])
def test_same_inputs_same_files(tmp_path, name, args):
    """The demo twice, the OCP twice: every file in the output folder identical byte for byte (no solve
    time in plan.json or plan.html)."""
    first, second = _run_twice(tmp_path, *args)
    files = sorted(p.name for p in first.iterdir())
    assert files == sorted(p.name for p in second.iterdir()) and "plan.json" in files
    if name == "demo":
        assert {"plan.html", "report.md", "joints.png"} <= set(files)
    for f in files:
        assert (first / f).read_bytes() == (second / f).read_bytes(), f
    assert "run" not in json.loads((first / "plan.json").read_text())


def test_a_plan_with_the_older_run_block_is_read(planned, tmp_path):
    """Plans written before solve times left plan.json hold a `run` block: still read and checked."""
    _, p = planned["toppra", "calm"]
    path = write_plan(tmp_path / "plan.json", {**p.doc, "run": {"solve_time_s": 0.42}})
    assert check_plan(read_plan(path)).ok

def test_report_opens_with_the_verdict_the_probability_and_the_governing_load(plan_path):
    """report.md's first lines: the check's verdict, the probability the plan was made for (or that a plan
    against one realisation states none), and the governing load limit apart from the pace."""
    from liftplan.planner.check import check_plan
    from liftplan.planner.planfile import report_markdown

    doc = json.loads(plan_path.read_text())
    report = check_plan(plan_path)
    text = report_markdown(doc, report)
    first = text.split("- crane:")[0]
    assert "**Verdict: PASS**" in first and f"probability {doc['sea_state']['probability']:g}" in first
    g = report.governing_load
    assert f"**Governing load limit:** {g.name} at {100 * g.utilisation_max:.1f} %" in first
    assert report.governing_motion.name in first
    one = dict(doc, sea_state={**doc["sea_state"], "planned_against": "the realised window at start_time_s"})
    assert "states no probability" in report_markdown(one, report).split("- crane:")[0]
