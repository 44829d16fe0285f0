"""Every limit has one definition, in `models.limits` (issue 19): perturb that definition and the result of
every consumer that holds the limit moves -- toppra's constraints, the OCP's rows, online motion's limits,
the check, sizing and the Monte Carlo. A consumer that does not move computes the limit from a copy of the
formula of its own.

The perturbation replaces the function at every place that refers to it (the module that defines it and
each module that imported it by name), so a consumer that calls the one definition sees it and a consumer
that wrote the formula again does not. Each consumer is built from scratch for each perturbation (a new
crane, hence new limits and symbolic functions), uncompiled (the compiled code is keyed by its source, so a
perturbed source would compile anew)."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from liftplan.models import limits as limits_module
from liftplan.models.errors import LiftplanError
from liftplan.planner.check import check_trajectory
from liftplan.planner.lift import read_lift, sea_envelope
from liftplan.planner.montecarlo import monte_carlo
from liftplan.planner.ocp import ExecutableOCP, LiftOCP
from liftplan.planner.online import OnlineGenerator
from liftplan.planner.path import pose_to_pose
from liftplan.planner.planfile import plan_document, write_plan
from liftplan.planner.sizing import read_cases, size_cylinders
from liftplan.planner.timing import (PLANNING_SHARE, ActuatorForceConstraint, JointSpeedConstraint, PumpFlowConstraint,
                                     plan_time_optimal, default_constraints)

ROOT = Path(__file__).resolve().parent.parent
KINDS = ("force", "buckling", "stroke", "valve", "pump", "torque", "speed", "position")


def kind_of(name: str) -> str:
    """The kind of a limit name of docs/design.md's vocabulary (`<cylinder>.force` -> force, ...)."""
    tail = name.split(".")[-1].split(" ")[0]
    return {"flow": "pump"}.get(tail, tail)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The default crane with a valve rating on each telescope cylinder (below the pump's flow, so that the
    valve rows exist), the default lift on it, and the example sizing cases."""
    folder = tmp_path_factory.mktemp("single_source")
    text = (ROOT / "urdf" / "default_crane.toml").read_text()
    for name in ("telescope_middle", "telescope_inner"):
        head = f"[cylinders.{name}]"
        assert head in text
        text = text.replace(head, f"{head}\nvalve_flow_lpm = 60.0", 1)
    (folder / "crane.toml").write_text(text)
    lift = (ROOT / "planner" / "data" / "default_lift.toml").read_text().replace('crane = "default"',
                                                                                 'crane = "crane.toml"')
    (folder / "lift.toml").write_text(lift)
    (folder / "cases.toml").write_text((ROOT / "examples" / "size_cases.toml").read_text())
    return folder


# ----------------------------------------------------------------------------------------------------
# the consumers: each gives, per kind of limit, the numbers it plans or judges with
# ----------------------------------------------------------------------------------------------------

def _grouped(names, values) -> dict[str, np.ndarray]:
    out: dict[str, list] = {}
    for name, v in zip(names, values):
        out.setdefault(kind_of(name), []).append(np.ravel(v))
    return {k: np.concatenate(v) for k, v in out.items()}


def consume_check(folder) -> dict:
    lift = read_lift(folder / "lift.toml")
    t, q, v, a = pose_to_pose(lift.pickup, lift.transport, 6.0, 61)
    report = check_trajectory(lift.crane, t, q, v, a, lift.sea.window(t), load_kg=lift.load)
    U = report.loads.limit_utilisation
    return _grouped(report.loads.limit_names, U.T)


def consume_toppra(folder) -> dict:
    lift = read_lift(folder / "lift.toml")
    crane, path = lift.crane, lift.path().segments[0]
    grid = np.linspace(0.0, 1.0, 41)
    force = ActuatorForceConstraint(crane, sea_envelope(lift, 10.0), PLANNING_SHARE)
    rows, b_rows, c_rows, *_ = force.compute_constraint_params(path, grid)
    k = len(force.names)
    out = _grouped(force.names, np.vstack([rows[:, :k], b_rows[:, :k], c_rows[:, :k]]).T)
    flow = PumpFlowConstraint(crane)
    q, qs = path(grid), path(grid, 1)
    for kind, values in _grouped(flow.names, flow.path_speed_limits(q, qs).T).items():
        out[kind] = values
    out["speed"] = np.ravel(JointSpeedConstraint(crane).vlim)
    return out


def consume_ocp(folder) -> dict:
    lift = read_lift(folder / "lift.toml")
    crane = lift.crane
    warm = plan_time_optimal(crane, lift.path(), default_constraints(crane), 20)
    horizon = 1.5 * warm.duration
    ocp = LiftOCP(crane, lift.pickup, lift.transport, N=8, horizon=horizon,
                  base=lift.sea.window(np.linspace(0.0, horizon, int(horizon / 0.05) + 1)))
    ocp.warm_start(warm.t, warm.q, warm.v, warm.a)
    rows = ocp.warm_start_rows()
    out: dict[str, list] = {}
    for group, values in rows.items():
        kind = {"cylinder force": "force", "cylinder push": "force", "cylinder pull": "force",
                "rod buckling": "buckling", "drive torque": "torque", "pump flow": "pump",
                "joint speeds": "speed", "joint limits": "position"}
        for stem, name in kind.items():
            if group.startswith(stem):
                out.setdefault(name, []).append(values)
        if " valve " in group:
            out.setdefault("valve", []).append(values)
    return {k: np.concatenate(v) for k, v in out.items()}


def consume_online(folder) -> dict:
    lift = read_lift(folder / "lift.toml")
    crane = lift.crane
    gen = OnlineGenerator(crane, cycle=0.01)     # calm: the sea's reserve would leave the fast states no margin
    rng = np.random.default_rng(5)
    speeds, margins = [], []
    states = [(lift.pickup + rng.uniform(0, 1) * (lift.transport - lift.pickup), rng.normal(scale=0.05, size=crane.nq))
              for _ in range(3)]
    states.append((lift.pickup, np.eye(crane.nq)[0]))   # sections out, slewing at 1 rad/s: the telescopes pull
    for k, (q, v) in enumerate(states):
        # towards the lift's end, and one joint alone (it then takes the whole pump: its speed limit binds)
        for target in (lift.transport, q + 0.1 * np.eye(crane.nq)[3 - k % 2]):
            for limits_at in (gen.cycle_limits, gen.step_limits):      # the numeric and the symbolic path
                try:
                    lim = limits_at(q, v, target)
                except LiftplanError:       # a state the actuators cannot hold: that is a result too
                    speeds += [np.full(crane.nq, np.nan)] * 2
                    margins += [np.full(crane.nq, np.nan)] * 2
                    continue
                speeds += [lim.max_velocity, lim.min_velocity]
                margins += [lim.torque_margin, lim.max_acceleration]
    speeds, margins = np.concatenate(speeds), np.concatenate(margins)
    return {"speed": speeds, "pump": speeds, "valve": speeds, "force": margins, "buckling": margins,
            "torque": margins}


def consume_sizing(folder) -> dict:
    lift = read_lift(folder / "lift.toml")
    report = size_cylinders(lift.crane, read_cases(folder / "cases.toml", lift.crane))
    sizes = [c.chosen or c.next_smaller for c in report.choices]
    return {"force": np.array([[s.push, s.pull] for s in sizes]), "buckling": np.array([s.buckling for s in sizes]),
            "stroke": np.array([s.stroke for s in sizes]), "pump": np.array([report.pump_flow_needed]),
            "torque": np.array([report.slew.chosen.torque_capacity if report.slew.chosen else np.nan])}


def consume_monte_carlo(folder) -> dict:
    lift = read_lift(folder / "lift.toml")
    t, q, v, a = pose_to_pose(lift.pickup, lift.transport, 6.0, 61)
    base = lift.sea.window(t)
    report = check_trajectory(lift.crane, t, q, v, a, base, load_kg=lift.load)
    path = write_plan(folder / "plan.json", plan_document(report, "test", v, a, sea_state=lift.sea.to_dict(),
                                                          base=base))
    mc = monte_carlo(str(path), 2, seed=3)
    return {"force": np.concatenate([np.ravel(x) for x in mc.cylinder_peaks.values()]),
            "any": np.r_[mc.worst_utilisation]}


def consume_compliance(folder) -> dict:
    """The check's oil column (issue 22): stiffness, moved mass, natural frequency, the compliant peaks and the
    force-rate row's bound along a lift."""
    lift = read_lift(folder / "lift.toml")
    t, q, v, a = pose_to_pose(lift.pickup, lift.transport, 6.0, 61)
    report = check_trajectory(lift.crane, t, q, v, a, lift.sea.window(t), load_kg=lift.load, compliance=True)
    oc = report.oil_column
    return {"stiffness": oc.stiffness, "mass": oc.mass, "frequency": oc.frequency,
            "peak": np.concatenate([oc.response.force_max, oc.response.force_min, np.ravel(oc.response.force)]),
            "force_rate": oc.bound}


def consume_executable_ocp(folder) -> dict:
    """The executable OCP's rows (issue 22, item 2) at the warm start: each cylinder's force-rate row and the row
    of its rate's jumps at the nodes, from the symbolic oil column."""
    lift = read_lift(folder / "lift.toml")
    crane = lift.crane
    warm = plan_time_optimal(crane, lift.path(), default_constraints(crane), 20)
    horizon = 1.5 * warm.duration
    ocp = ExecutableOCP(crane, lift.pickup, lift.transport, N=8, horizon=horizon,
                        base=lift.sea.window(np.linspace(0.0, horizon, int(horizon / 0.05) + 1)))
    ocp.warm_start(warm.t, warm.q, warm.v, warm.a)
    rows = ocp.warm_start_rows()
    pick = lambda stem: np.concatenate([v for k, v in rows.items() if k.startswith(stem)])
    return {"force_rate": pick("cylinder force rate ("), "force_rate_jump": pick("cylinder force rate jumps")}


CONSUMERS = {"check": consume_check, "toppra": consume_toppra, "ocp": consume_ocp, "online": consume_online,
             "sizing": consume_sizing, "monte carlo": consume_monte_carlo, "compliance": consume_compliance,
             "executable ocp": consume_executable_ocp}


# ----------------------------------------------------------------------------------------------------
# the perturbations: one definition each, and what must move where
# ----------------------------------------------------------------------------------------------------

def scaled(factor):
    return lambda f: (lambda *args, **kwargs: factor * f(*args, **kwargs))


def shifted(offset):
    return lambda f: (lambda *args, **kwargs: f(*args, **kwargs) + offset)


def scaled_each(factor):
    return lambda f: (lambda *args, **kwargs: tuple(factor * x for x in f(*args, **kwargs)))


EVERY_PLANNER = ("check", "toppra", "ocp", "online")
PERTURBATIONS = {
    # definition in models.limits: (how, {consumer: kinds whose numbers must move})
    "push_capacity": (scaled(0.8), {**{c: ("force",) for c in EVERY_PLANNER}, "sizing": ("force",),
                                    "monte carlo": ("force",)}),
    "pull_capacity": (scaled(0.8), {**{c: ("force",) for c in EVERY_PLANNER}, "sizing": ("force",),
                                    "executable ocp": ("force_rate", "force_rate_jump")}),
    "rod_force": (scaled(1.2), {**{c: ("force", "buckling") for c in EVERY_PLANNER},
                                "sizing": ("force", "buckling"), "monte carlo": ("force",),
                                "executable ocp": ("force_rate", "force_rate_jump")}),
    "critical_force": (scaled(0.8), {**{c: ("buckling",) for c in EVERY_PLANNER}, "sizing": ("buckling",)}),
    "stroke_position": (shifted(0.01), {"check": ("stroke",), "sizing": ("stroke",)}),
    "range_utilisation": (scaled(1.1), {"check": ("stroke", "position"), "sizing": ("stroke",)}),
    "oil_flow": (scaled(1.2), {**{c: ("pump", "valve") for c in EVERY_PLANNER}, "sizing": ("pump",)}),
    "total_flow": (scaled(1.2), {**{c: ("pump",) for c in EVERY_PLANNER}, "sizing": ("pump",)}),
    "drive_torque_capacity": (scaled(0.8), {**{c: ("torque",) for c in EVERY_PLANNER}, "sizing": ("torque",)}),
    "joint_speed_limit": (scaled(0.8), {c: ("speed",) for c in EVERY_PLANNER}),
    # the load factor on every actuator load (models.factors): 1.0 in these files, so scaled by hand here (the
    # slew drive sizing picks the same catalogue drive at 1.2 x its torque: its "torque" is not asked to move)
    "factored_load": (scaled(1.2), {**{c: ("force", "buckling", "torque") for c in EVERY_PLANNER},
                                    "sizing": ("force", "buckling"), "monte carlo": ("force",),
                                    "executable ocp": ("force_rate", "force_rate_jump")}),
    # the oil column (issue 22): the check simulates it and reports the force-rate row; the executable OCP plans
    # with the force-rate row and the row of its jumps (both from the symbolic oil column)
    "chamber_volumes": (scaled_each(1.2), {"compliance": ("stiffness", "frequency", "peak", "force_rate"),
                                           "executable ocp": ("force_rate", "force_rate_jump")}),
    "oil_stiffness": (scaled(1.2), {"compliance": ("stiffness", "frequency", "peak", "force_rate"),
                                    "executable ocp": ("force_rate", "force_rate_jump")}),
    "moved_mass": (scaled(1.2), {"compliance": ("mass", "frequency", "peak", "force_rate"),
                                 "executable ocp": ("force_rate", "force_rate_jump")}),
    "natural_frequency": (scaled(1.1), {"compliance": ("frequency", "peak", "force_rate"),
                                        "executable ocp": ("force_rate", "force_rate_jump")}),
    "force_rate_limit": (scaled(0.8), {"compliance": ("force_rate",), "executable ocp": ("force_rate",)}),
    "force_rate_row": (scaled(1.2), {"executable ocp": ("force_rate",)}),
    "force_rate_jump_row": (scaled(1.2), {"executable ocp": ("force_rate_jump",)}),
}


def replace_everywhere(monkeypatch, name: str, how) -> int:
    """The function `name` of models.limits replaced by how(function) in every liftplan module that holds it;
    how many modules that is."""
    original = getattr(limits_module, name)
    perturbed = how(original)
    places = 0
    for module in list(sys.modules.values()):
        if getattr(module, "__name__", "").startswith("liftplan") and getattr(module, name, None) is original:
            monkeypatch.setattr(module, name, perturbed)
            places += 1
    return places


@pytest.fixture(scope="module")
def baseline(files):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("LIFTPLAN_NO_COMPILE", "1")
        mp.setenv("LIFTPLAN_PROGRESS", "0")
        return {name: consume(files) for name, consume in CONSUMERS.items()}


def test_every_kind_of_limit_is_perturbed():
    """Each limit of docs/design.md's vocabulary (but keep-out and swing, which are no actuator formula) has a
    definition above that moves it in the check."""
    covered = {kind for _, moves in PERTURBATIONS.values() for kind in moves.get("check", ())}
    assert covered == set(KINDS)


@pytest.mark.parametrize("definition", sorted(PERTURBATIONS))
def test_every_consumer_moves_with_the_one_definition(definition, files, baseline, monkeypatch):
    how, moves = PERTURBATIONS[definition]
    monkeypatch.setenv("LIFTPLAN_NO_COMPILE", "1")
    monkeypatch.setenv("LIFTPLAN_PROGRESS", "0")
    assert replace_everywhere(monkeypatch, definition, how) >= 1
    still = []
    for consumer, kinds in moves.items():
        after = CONSUMERS[consumer](files)
        for kind in kinds:
            before, now = baseline[consumer][kind], after[kind]
            assert before.shape == now.shape, (consumer, kind)
            finite = np.isfinite(before) & np.isfinite(now)
            if np.array_equal(np.isfinite(before), np.isfinite(now)) and np.allclose(now[finite], before[finite],
                                                                                      rtol=1e-9, atol=0):
                still.append(f"{consumer} ({kind})")
    assert not still, f"{definition} perturbed, but these did not move (a copy of the formula?): {', '.join(still)}"
