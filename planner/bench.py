"""`liftplan bench`: speed figures of one run, medians of repeats, each beside its baseline.

Keys are flat, `area.figure` (docs/bench.md). Timings are medians of `repeats`
runs after one warm-up; every timing stands beside the baseline it is
compared with, measured in the same run on the same inputs.
"""
from __future__ import annotations

import contextlib
import os
import statistics
import sys
import tempfile
import time
from contextlib import contextmanager
from importlib import resources
from pathlib import Path
from typing import Callable

import numpy as np


@contextmanager
def empty_compile_cache():
    """LIFTPLAN_CACHE set to a new empty folder for the block (compilation timed from scratch), then back."""
    previous = os.environ.get("LIFTPLAN_CACHE")
    with tempfile.TemporaryDirectory() as folder:
        os.environ["LIFTPLAN_CACHE"] = folder
        try:
            yield folder
        finally:
            if previous is None:
                os.environ.pop("LIFTPLAN_CACHE", None)
            else:
                os.environ["LIFTPLAN_CACHE"] = previous


SEA_PEDESTAL = (20.0, 5.0, 8.0)      # the seakeeping figures' crane pedestal relative to G (m)


def median_time(fn: Callable[[], object], repeats: int, inner: int = 1) -> float:
    """Median wall time of one call of fn (s): `repeats` samples of `inner` calls each, after a warm-up."""
    fn()
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        samples.append((time.perf_counter() - t0) / inner)
    return statistics.median(samples)


def bench_dynamics(repeats: int = 7) -> dict:
    """Numeric (Pinocchio) against symbolic (CasADi) inverse dynamics with a moving base."""
    import pinocchio as pin

    from liftplan.models.basemotion import BaseState
    from liftplan.models.crane import load_crane
    from liftplan.models.dynamics import inverse_dynamics, symbolic_inverse_dynamics

    crane = load_crane()
    n, count = crane.nq, 1000
    rng = np.random.default_rng(1)
    Q = rng.uniform(crane.lower, crane.upper, (count, n))
    V, A = rng.normal(size=(count, n)), rng.normal(size=(count, n))
    states = [BaseState(pin.exp3(rng.normal(size=3) * 0.1), rng.normal(size=6), rng.normal(size=6))
              for _ in range(count)]
    BV = np.array([s.velocity for s in states])
    BA = np.array([s.acceleration for s in states])
    BG = np.array([s.gravity_in_base() for s in states])
    f = symbolic_inverse_dynamics(crane)
    fmap = f.map(count)
    # one call of the same state for the per-call figures
    q, v, a, s = Q[0], V[0], A[0], states[0]
    out = {
        "dynamics.pinocchio_us": 1e6 * median_time(lambda: inverse_dynamics(crane, q, v, a, s), repeats, 200),
        "dynamics.casadi_us": 1e6 * median_time(lambda: f(q, v, a, BV[0], BA[0], BG[0]), repeats, 200),
        "dynamics.casadi_map1000_ms": 1e3 * median_time(lambda: fmap(Q.T, V.T, A.T, BV.T, BA.T, BG.T), repeats),
        "dynamics.pinocchio_loop1000_ms": 1e3 * median_time(
            lambda: [inverse_dynamics(crane, Q[i], V[i], A[i], states[i]) for i in range(count)], repeats),
    }
    out["dynamics.map_over_loop"] = out["dynamics.casadi_map1000_ms"] / out["dynamics.pinocchio_loop1000_ms"]
    # the two must agree, or the timings compare different work
    tau_map = np.array(fmap(Q.T, V.T, A.T, BV.T, BA.T, BG.T)).T
    tau_loop = np.array([inverse_dynamics(crane, Q[i], V[i], A[i], states[i]) for i in range(count)])
    out["dynamics.max_rel_diff"] = float(np.max(np.abs(tau_map - tau_loop) / (1 + np.abs(tau_loop))))
    return out


def bench_limits(repeats: int = 7) -> dict:
    """Every limit of `models.limits` (forces, buckling, strokes, pump and valve flows, the slew's torque,
    joint speeds and positions) at 10 000 states on the numeric path, beside the numeric inverse dynamics
    of 1000 states (`dynamics.pinocchio_loop1000_ms`'s work) scaled to the same count."""
    from liftplan.models.crane import load_crane
    from liftplan.models.dynamics import inverse_dynamics

    crane = load_crane()
    count, n = 10_000, crane.nq
    rng = np.random.default_rng(3)
    Q = rng.uniform(crane.lower, crane.upper, (count, n))
    V, A = rng.normal(scale=0.2, size=(count, n)), rng.normal(scale=0.5, size=(count, n))
    limits = crane.make_data().limits
    tau = inverse_dynamics(crane, Q, V, A)
    out = {"limits.eval_10k_us": 1e6 * median_time(lambda: limits.evaluate(Q, V, tau), repeats),
           "limits.pinocchio_loop10k_us": 10 * 1e6 * median_time(
               lambda: [inverse_dynamics(crane, Q[i], V[i], A[i]) for i in range(1000)], repeats),
           "limits.count": len(limits.names())}
    out["limits.eval_over_dynamics"] = out["limits.eval_10k_us"] / out["limits.pinocchio_loop10k_us"]
    return out


def bench_timing(repeats: int = 7) -> dict:
    """The default lift (the paper's synchronous lift, two segments of 200 gridpoints each, calm sea) with
    every cylinder, buckling, drive, pump and speed limit, beside plain toppra with joint velocity/acceleration boxes on the same
    path and grid."""
    from toppra.constraint import JointAccelerationConstraint, JointVelocityConstraint

    from liftplan.planner.lift import read_lift, sea_envelope, sea_rows
    from liftplan.planner.timing import default_constraints, plan_time_optimal

    lift = read_lift()
    crane, path = lift.crane, lift.path()
    full = default_constraints(crane)
    vlim = np.stack([-crane.velocity_limit, crane.velocity_limit], axis=1)
    box = [JointVelocityConstraint(vlim), JointAccelerationConstraint(np.tile([-0.5, 0.5], (crane.nq, 1)))]
    out = {"timing.toppra_cylinders_ms": 1e3 * median_time(lambda: plan_time_optimal(crane, path, full, 200), repeats),
           "timing.toppra_box_ms": 1e3 * median_time(lambda: plan_time_optimal(crane, path, box, 200), repeats)}
    out["timing.cylinders_over_box"] = out["timing.toppra_cylinders_ms"] / out["timing.toppra_box_ms"]
    out["timing.default_lift_duration_s"] = plan_time_optimal(crane, path, full, 200).duration
    # at sea: the probabilistic load rows (issue 20) and the envelope's box, one plan each
    rows = sea_rows(lift, 10.0)
    envelope = sea_envelope(lift, 10.0)
    with_rows = default_constraints(crane, envelope, sea_rows=rows)
    with_box = default_constraints(crane, envelope)
    out["timing.toppra_rows_ms"] = 1e3 * median_time(lambda: plan_time_optimal(crane, path, with_rows, 200), repeats)
    out["timing.toppra_sea_box_ms"] = 1e3 * median_time(lambda: plan_time_optimal(crane, path, with_box, 200), repeats)
    out["timing.rows_over_box"] = out["timing.toppra_rows_ms"] / out["timing.toppra_box_ms"]
    return out


def bench_loads(repeats: int = 7) -> dict:
    """The load check of 10 000 states (every cylinder, the pump, the slew drive) on a moving deck, beside the
    numeric inverse dynamics alone on the same states; and the same on a fixed base; the check at sea with each
    cylinder's oil column simulated (`compliance=True`) beside the plain one; the check of a hanging load (the
    swing simulated, `planner.swing`) on the same states."""
    import pinocchio as pin

    from liftplan.models.basemotion import BaseMotion
    from liftplan.models.crane import load_crane
    from liftplan.models.dynamics import inverse_dynamics
    from liftplan.planner.check import check_trajectory
    crane = load_crane()
    count, n = 10_000, crane.nq
    rng = np.random.default_rng(2)
    t = np.arange(count) * 0.01
    Q = rng.uniform(crane.lower, crane.upper, (count, n))
    V, A = rng.normal(scale=0.1, size=(count, n)), rng.normal(scale=0.1, size=(count, n))
    base = BaseMotion(t, rng.normal(scale=0.5, size=(count, 3)),
                      np.array([pin.exp3(rng.normal(scale=0.05, size=3)) for _ in range(count)]),
                      rng.normal(scale=0.3, size=(count, 6)), rng.normal(scale=0.3, size=(count, 6)))
    out = {
        "loads.check_10k_sea_s": median_time(lambda: check_trajectory(crane, t, Q, V, A, base), repeats),
        "loads.check_compliant_10k_s": median_time(lambda: check_trajectory(crane, t, Q, V, A, base, compliance=True),
                                                   repeats),
        "loads.dynamics_10k_s": median_time(lambda: inverse_dynamics(crane, Q, V, A, base), repeats),
        "loads.check_10k_fixed_base_s": median_time(lambda: check_trajectory(crane, t, Q, V, A), repeats),
        "loads.dynamics_10k_fixed_base_s": median_time(lambda: inverse_dynamics(crane, Q, V, A), repeats),
    }
    # the same states with the rotator, grapple and load hanging (urdf/hanging_crane.toml): the pins' swing
    # simulated along them (planner.swing) inside the check (issue 21: at most 2 x loads.check_10k_sea_s)
    hanging = load_crane(Path(str(resources.files("liftplan.urdf").joinpath("hanging_crane.toml"))))
    out["loads.check_swing_10k_s"] = median_time(lambda: check_trajectory(hanging, t, Q, V, A, base), repeats)
    out["loads.swing_over_check"] = out["loads.check_swing_10k_s"] / out["loads.check_10k_sea_s"]
    out["loads.check_over_dynamics"] = out["loads.check_10k_sea_s"] / out["loads.dynamics_10k_s"]
    out["loads.compliant_over_check"] = out["loads.check_compliant_10k_s"] / out["loads.check_10k_sea_s"]
    out["loads.check_over_dynamics_fixed_base"] = (out["loads.check_10k_fixed_base_s"]
                                                   / out["loads.dynamics_10k_fixed_base_s"])
    return out


def bench_online(repeats: int = 7, quick: bool = False) -> dict:
    """One ruckig control cycle on the default crane including the limit update (torque bounds from
    capacity and buckling, bias and mass matrix, flow shares; one compiled function, `models.compiled`),
    calm and at sea (the sea's envelope reserve, the base moving), beside ruckig's update alone with fixed
    limits from the same states (`ruckig_update_us`); the same cycle uncompiled (LIFTPLAN_NO_COMPILE) and on
    the numeric path (Pinocchio, `cycle_limits`); the compilation of the limit function into an empty cache
    (`compile_s`) beside its load from the cache (`compile_cached_s`). `quick`: the compiled cycles and
    ruckig alone only."""
    from ruckig import InputParameter, OutputParameter, Ruckig

    from liftplan.models.compiled import UncompiledFunction, compile_function
    from liftplan.planner.lift import read_lift, sea_envelope, sea_motion, sea_rows
    from liftplan.planner.online import OnlineGenerator

    lift = read_lift()
    crane = lift.crane
    gen = OnlineGenerator(crane, cycle=0.01)
    rec = gen.run(lift.pickup, lift.transport)
    states = list(zip(rec.q[:-1], rec.v[:-1], rec.a[:-1]))[::5]

    def cycles(g=gen, base=None):
        for k, (q, v, a) in enumerate(states):
            g.step(q, v, a, lift.transport, base=None if base is None else base[k])

    otg, inp, out = Ruckig(crane.nq, 0.01), InputParameter(crane.nq), OutputParameter(crane.nq)
    inp.target_position = list(lift.transport)
    inp.max_velocity, inp.max_acceleration = list(rec.max_velocity[0]), list(rec.max_acceleration[0])
    inp.min_velocity = list(rec.min_velocity[0])
    inp.max_jerk = list(gen.jerk)

    def ruckig_only():
        for q, v, a in states:
            inp.current_position, inp.current_velocity, inp.current_acceleration = list(q), list(v), list(a)
            otg.update(inp, out)

    # at sea: the probabilistic rows the planners plan against (the default), and the envelope's box
    sea = OnlineGenerator(crane, cycle=0.01, sea_rows=sea_rows(lift, exposure=60.0))
    sea_box = OnlineGenerator(crane, cycle=0.01, envelope=sea_envelope(lift, exposure=60.0))
    window = sea_motion(lift, np.arange(len(states)) * 0.05)
    bases = [window.at(t) for t in window.t]
    slow = OnlineGenerator(crane, cycle=0.01)
    slow._limit_fn = UncompiledFunction(slow.limit_function())
    numeric = OnlineGenerator(crane, cycle=0.01)
    numeric.step_limits = numeric.cycle_limits          # the Pinocchio path in the same cycle
    per = 1e6 / len(states)
    res = {"online.ruckig_cycle_us": per * median_time(cycles, repeats),
           "online.ruckig_cycle_sea_us": per * median_time(lambda: cycles(sea, bases), repeats),
           "online.ruckig_cycle_sea_box_us": per * median_time(lambda: cycles(sea_box, bases), repeats),
           "online.ruckig_update_us": per * median_time(ruckig_only, repeats),
           "online.compiled": bool(gen._compiled_limits().compiled),
           "online.default_lift_cycles": len(rec.t)}
    res["online.cycle_over_update"] = res["online.ruckig_cycle_us"] / res["online.ruckig_update_us"]
    res["online.cycle_sea_over_update"] = res["online.ruckig_cycle_sea_us"] / res["online.ruckig_update_us"]
    if quick:
        return res
    res["online.ruckig_cycle_nocompile_us"] = per * median_time(lambda: cycles(slow), max(1, repeats // 2))
    res["online.ruckig_cycle_numeric_us"] = per * median_time(lambda: cycles(numeric), max(1, repeats // 2))
    f = gen.limit_function()
    with empty_compile_cache():
        t0 = time.perf_counter()
        compile_function(f, force=True)
        res["online.compile_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        compile_function(f, force=True)
        res["online.compile_cached_s"] = time.perf_counter() - t0
    return res


def bench_ocp(repeats: int = 7, quick: bool = False) -> dict:
    """The default minimum-time lift as an OCP, N = 100, calm and in the default sea state (the realised
    motion known), each solved from the toppra plan of the same lift; solve times are medians of repeated
    solves with the NLP and its solver built once (`planner.ocp`):

    * `solve_{calm,sea}_s`: the blocks' derivatives compiled (`planner.structured_nlp`), beside
      `solve_{calm,sea}_nocompile_s` (the same blocks through CasADi's virtual machine, as without a C
      compiler) and the baseline `solve_calm_casadi_derivatives_s` (the same NLP, CasADi's own derivatives of
      the expanded whole: what `planner.ocp` did before);
    * `compile_s`: building the calm problem with its libraries compiled into an empty cache, beside
      `build_first_solve_s`: the first plan of the crane in a process with the libraries cached (building
      the NLP, loading them, the first solve);
    * the scaling table: calm solve time (IPOPT and function evaluations, no building) and iterations at
      N = 25, 50, 100, 200 (`scaling_N<N>_s`, `scaling_N<N>_iterations`);
    * `solve_executable_{calm,sea}_s` (issue 22): the executable OCP (jerk as the control, the force-rate
      rows, `planner.lift.executable_ocp`, N = `EXECUTABLE_NODES`) warm-started from the same toppra plan (at
      sea against the same rows),
      compiled, beside `solve_{calm,sea}_s` of the same run (`executable_over_rigid_{calm,sea}`), with its
      iterations and lift time (`duration_executable_{calm,sea}_s`);
    * `solve_swing_{calm,sea}_s` (issue 21): the hanging load's OCP (`planner.ocp.SwingOCP`, the pins as states)
      on the default lift with the crane urdf/hanging_crane.toml, N = 100, compiled, warm-started from that
      lift's toppra plan, calm and against the probabilistic rows at Hs 2 m (the budgets of toppra's plan, as
      `solve_sea_s`), beside the rigid-load `solve_{calm,sea}_s` of the same run (`swing_over_rigid_*`); the
      residual swing after set-down (the largest pin angle from hanging still, `planner.swing.simulate_swing`
      of the plan) of its calm plan, `swing_residual_deg`, and of the rigid-equivalent OCP's (`LiftOCP` on the
      same crane, the hanging mass at the pivot: the unshaped plan), `swing_rigid_residual_deg`, with both lift
      times (`swing_duration_s`, `swing_rigid_duration_s`; at sea `swing_duration_sea_s`).

    `quick`: the compiled solves, calm and at sea, alone (the libraries from the user's cache), one solve
    each after the first (the executable and swing ones only in the full bench: --quick stays within its 30 s)."""
    import dataclasses
    import time as _time

    import tempfile
    from pathlib import Path

    from liftplan.models.crane import default_crane_path
    from liftplan.planner.lift import (OCP_ROWS_PER_INTERVAL, _ocp_rows, _sea_record, default_lift_file, executable_ocp,
                                       plan_lift_toppra, read_lift)
    from liftplan.planner.ocp import LiftOCP, SwingOCP
    from liftplan.planner.planfile import motion_rows
    from liftplan.planner.swing import simulate_swing
    from liftplan.planner.timing import PLANNING_SHARE

    lift = read_lift()
    out = {}
    # "sea": against the probabilistic rows (the planners' default, the budgets of toppra's plan);
    # "sea_realisation": in the realised window (`[sea] method = "realisation"`)
    cases = {"calm": dataclasses.replace(lift, sea=None), "sea": lift, "sea_realisation": lift}
    planned_of = {label: plan_lift_toppra(case) for label, case in cases.items()}
    warm_of = {label: planned.result for label, planned in planned_of.items()}

    def build(label, N=100, **options):
        case, warm = cases[label], warm_of[label]
        horizon = 3.0 * warm.duration
        record = _sea_record(case, horizon) if label == "sea_realisation" else None
        rows = _ocp_rows(case, planned_of[label], warm.duration) if label == "sea" else None
        ocp = LiftOCP(case.crane, case.pickup, case.transport, N=N, base=record, sea_rows=rows,
                      horizon=horizon, capacity_factor=PLANNING_SHARE, **options)
        ocp.warm_start(warm.t, warm.q, warm.v, warm.a)
        return ocp

    def solves(ocp, count):
        return float(np.median([ocp.solve("time").solve_time for _ in range(max(1, count))]))

    def executable(count):
        for label in ("calm", "sea"):
            ocp = executable_ocp(cases[label], planned_of[label])[0]
            first = ocp.solve("time")
            out[f"ocp.solve_executable_{label}_s"] = solves(ocp, count)
            out[f"ocp.iterations_executable_{label}"] = first.iterations
            out[f"ocp.success_executable_{label}"] = bool(first.success)
            out[f"ocp.duration_executable_{label}_s"] = first.duration
            out[f"ocp.executable_over_rigid_{label}"] = out[f"ocp.solve_executable_{label}_s"] / out[f"ocp.solve_{label}_s"]

    def swing(count):
        hanging = default_crane_path().with_name("hanging_crane.toml")
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "hanging_lift.toml"
            path.write_text(default_lift_file().read_text().replace('crane = "default"', f'crane = "{hanging}"'))
            hanging_lift = read_lift(path)
        hanging_cases = {"calm": dataclasses.replace(hanging_lift, sea=None), "sea": hanging_lift}

        def residual(case, result):
            t, q, v, a, _ = motion_rows(result.sample, result.t, OCP_ROWS_PER_INTERVAL)
            return float(np.degrees(np.max(simulate_swing(case.crane, t, q, v, a).residual_angle)))

        for label, case in hanging_cases.items():
            planned = plan_lift_toppra(case)
            warm = planned.result
            rows = _ocp_rows(case, planned, warm.duration) if label == "sea" else None
            options = dict(N=100, sea_rows=rows, capacity_factor=PLANNING_SHARE, compile=True)
            ocp = SwingOCP(case.planning_crane, case.pickup, case.transport, **options)
            ocp.warm_start(warm.t, warm.q, warm.v, warm.a)
            first = ocp.solve("time")
            out[f"ocp.solve_swing_{label}_s"] = solves(ocp, count)
            out[f"ocp.iterations_swing_{label}"], out[f"ocp.success_swing_{label}"] = first.iterations, bool(first.success)
            out[f"ocp.swing_over_rigid_{label}"] = out[f"ocp.solve_swing_{label}_s"] / out[f"ocp.solve_{label}_s"]
            if label == "calm":
                plain = LiftOCP(case.planning_crane, case.pickup, case.transport, **options)
                plain.warm_start(warm.t, warm.q, warm.v, warm.a)
                unshaped = plain.solve("time")
                out["ocp.swing_residual_deg"] = residual(case, first)
                out["ocp.swing_rigid_residual_deg"] = residual(case, unshaped)
                out["ocp.swing_duration_s"], out["ocp.swing_rigid_duration_s"] = first.duration, unshaped.duration
            else:
                out["ocp.swing_duration_sea_s"] = first.duration

    if quick:
        for label in ("calm", "sea", "sea_realisation"):
            ocp = build(label, compile=True)
            first = ocp.solve("time")
            out[f"ocp.solve_{label}_s"] = solves(ocp, 1)       # seconds each: one solve after the first
            out[f"ocp.iterations_{label}"], out[f"ocp.success_{label}"] = first.iterations, bool(first.success)
        return out
    with empty_compile_cache():
        t0 = _time.perf_counter()
        build("calm", compile=True)._problem("time", None, 500, 0)
        out["ocp.compile_s"] = _time.perf_counter() - t0
        t0 = _time.perf_counter()
        first = build("calm", compile=True).solve("time")
        out["ocp.build_first_solve_s"] = _time.perf_counter() - t0
    out["ocp.build_first_solve_success"] = bool(first.success)
    for label in ("calm", "sea", "sea_realisation"):
        ocp = build(label, compile=True)
        first = ocp.solve("time")
        out[f"ocp.solve_{label}_s"] = solves(ocp, min(repeats, 5))
        out[f"ocp.iterations_{label}"] = first.iterations
        out[f"ocp.success_{label}"] = bool(first.success)
        suffix = {"sea": "", "calm": "_calm", "sea_realisation": "_sea_realisation"}[label]
        out[f"ocp.duration{suffix}_s"], out[f"ocp.toppra_duration{suffix}_s"] = first.duration, warm_of[label].duration
        plain = build(label, compile=False)
        plain.solve("time")
        out[f"ocp.solve_{label}_nocompile_s"] = solves(plain, min(repeats, 3))
    baseline = build("calm", derivatives="casadi")
    first = baseline.solve("time")
    out["ocp.solve_calm_casadi_derivatives_s"] = solves(baseline, min(repeats, 3))
    out["ocp.iterations_calm_casadi_derivatives"] = first.iterations
    out["ocp.solve_calm_over_casadi_derivatives"] = out["ocp.solve_calm_s"] / out["ocp.solve_calm_casadi_derivatives_s"]
    for N in (25, 50, 100, 200):
        r = build("calm", N=N, compile=True).solve("time")
        out[f"ocp.scaling_N{N}_s"], out[f"ocp.scaling_N{N}_iterations"] = r.nlp_time, r.iterations
        out[f"ocp.scaling_N{N}_duration_s"] = r.duration
    executable(min(repeats, 3))
    swing(min(repeats, 3))
    return out


def _seakeeping_figures(repeats: int) -> dict:
    """The seakeeping package's figures (flat keys, medians over ``repeats``):

    * ``sea.realisation_3h_s``: a 3-hour, 10 Hz, 6-DOF base-motion record at the pedestal (`BaseMotion`)
      from 300 wave components: FFT synthesis of the motions and their derivatives, exact rotations;
    * ``sea.naive_3h_s``: the same record from the same components, the sum of cosines taken in a plain
      Python loop over components and channels (the baseline); ``sea.realisation_speedup``: their ratio;
    * ``sea.stats_1000_s``: significant pedestal and vessel responses for 1000 JONSWAP sea states;
    * ``sea.window_ms``: one 60 s window at 20 Hz of a cached record (`record.SeaRecord.window`, what every
      consumer asks for), beside ``sea.window_synthesis_ms``: the same 60 s synthesised on its own as a
      300-component realisation, and ``sea.record_build_s``: building the 30-minute record once."""
    from liftplan.models.seakeeping.record import record_period, sea_record
    from liftplan.models.seakeeping.report import base_motion_for_sea_state, resolve_vessel
    from liftplan.models.seakeeping.response import base_motion, realise, response_statistics_batch
    from liftplan.models.seakeeping.spectra import jonswap, jonswap_batch

    spectrum = jonswap(3.0, 10.0, 3.3)
    vessel = resolve_vessel(None, 0.0, 150.0, spectrum.omega[-1])
    duration, dt, n = 3 * 3600.0, 0.1, 300

    def record(naive):
        r = realise(spectrum, vessel.rao, 150.0, duration, dt, seed=1, n_components=n, naive=naive,
                    coverage_warning=False)
        return base_motion(r, SEA_PEDESTAL, zg=vessel.zg)

    fast = median_time(lambda: record(False), repeats)
    naive = median_time(lambda: record(True), repeats)

    rng = np.random.default_rng(0)
    hs = rng.uniform(0.5, 5.0, 1000)
    tp = rng.uniform(5.0, 15.0, 1000)
    gamma = rng.uniform(1.0, 5.0, 1000)
    omega = np.linspace(0.1, 3.0, 400)

    def stats():
        dens = jonswap_batch(hs, tp, gamma, omega)
        return response_statistics_batch(dens, omega, vessel.rao, 150.0, SEA_PEDESTAL)

    stats_t = median_time(stats, repeats)

    times = np.arange(0.0, 60.0 + 1e-9, 0.05)
    seeds = iter(range(1000, 10 ** 6))
    build = median_time(lambda: sea_record(3.0, 10.0, 3.3, 150.0, 0.0, SEA_PEDESTAL, next(seeds),
                                            period=record_period()), repeats)
    rec = sea_record(3.0, 10.0, 3.3, 150.0, 0.0, SEA_PEDESTAL, 1)
    starts = iter(np.linspace(0.0, rec.period, 101))
    window = median_time(lambda: rec.window(float(next(starts)), times), max(repeats, 20))
    synthesis = median_time(lambda: base_motion_for_sea_state(3.0, 10.0, 3.3, 150.0, 0.0, SEA_PEDESTAL, 60.0, 0.05, 1),
                             max(repeats, 5))
    return {"sea.window_ms": 1e3 * window, "sea.window_synthesis_ms": 1e3 * synthesis,
            "sea.record_build_s": build, "sea.realisation_3h_s": fast, "sea.naive_3h_s": naive, "sea.realisation_speedup": naive / fast,
            "sea.stats_1000_s": stats_t, "sea.components": n, "sea.samples_3h": int(round(duration / dt)) + 1}


def bench_sea(repeats: int = 7) -> dict:
    """The seakeeping figures (`_seakeeping_figures`): a 3-hour 6-DOF base-motion record beside a
    plain sum of cosines over the same components, and response statistics for 1000 sea states. The naive
    baseline takes seconds per run, so it is repeated at most 3 times. `sea.row_statistics_us`: one load row's
    sigma and zero up-crossing rate at one state of the default crane (its weights from the planners' path
    terms, the sea's load-channel spectrum built once: `sea.row_channels_ms`), beside `sea.box_reserve_us`,
    the same row's box reserve (`timing.sea_reserve`) of today's planners."""
    from liftplan.models.crane import load_crane
    from liftplan.models.limits import sea_row_weights
    from liftplan.models.seakeeping.row_statistics import load_channel_spectrum
    from liftplan.planner.timing import BaseEnvelope, path_terms, sea_reserve

    out = _seakeeping_figures(min(repeats, 3))
    crane = load_crane()
    q = np.array([[0.4, 0.45, 1.1, 0.9, 0.7]])
    limits = crane.default_data().limits
    row = [r.name for r in limits.rows].index("boom_cylinder.force")
    w = sea_row_weights([limits.rows[row]], [limits.force_rows(q)[row][0]],
                        path_terms(crane)(q, 0 * q, 0 * q, tuple(range(6)))[3:])[0][0]
    sea = dict(hs=3.0, tp=10.0, gamma=3.3, heading_deg=150.0, speed=0.0, pedestal=SEA_PEDESTAL)
    out["sea.row_channels_ms"] = 1e3 * median_time(lambda: load_channel_spectrum(**sea), repeats)
    spectrum = load_channel_spectrum(**sea)
    out["sea.row_statistics_us"] = 1e6 * median_time(lambda: spectrum.row_statistics(w), repeats, inner=200)
    envelope = BaseEnvelope(tuple(np.sqrt(np.diag(spectrum.m0))[:3]), tuple(np.sqrt(np.diag(spectrum.m0))[3:6]))
    sensitivities = dict(enumerate(w[:6]))
    out["sea.box_reserve_us"] = 1e6 * median_time(lambda: sea_reserve(envelope, sensitivities), repeats, inner=200)
    return out


def bench_operability(repeats: int = 7) -> dict:
    """A toppra sweep of 200 cells of the default lift (Hs 1-3 m, Tp 5-9 s, 8 wave directions) serially in
    this process, beside the same cells on a LocalCluster of 2 worker processes (started and warmed before
    the clock runs: `cluster_start_s` apart); the scheduler's cost of one empty task (500 at once:
    `task_overhead_ms`; one at a time: `task_roundtrip_ms`) beside one cell (`cell_ms`); and one OCP cell.
    A sweep is one run (it is 200 plans), not a median."""
    import dataclasses
    import time as _time

    from distributed import Client

    from liftplan.planner import operability as op

    grid = op.Grid((1.0, 1.5, 2.0, 2.5, 3.0), (5.0, 6.0, 7.0, 8.0, 9.0), tuple(range(0, 360, 45)), (1000.0,))
    spec = op.sweep_spec(None)
    cells = grid.cells()
    op.compute_cell(spec, cells[0])            # the lift read and cached, as in a warm worker
    t0 = _time.perf_counter()
    serial = op.run_cells(spec, cells, workers=0)
    serial_s = _time.perf_counter() - t0
    # the speed-up needs two free cores: the load beside the figures says whether it had them
    out = {"operability.load_average_1min": os.getloadavg()[0], "operability.cpu_count": os.cpu_count(),
           "operability.cells": len(cells), "operability.cells_per_s_serial": len(cells) / serial_s,
           "operability.cell_ms": 1e3 * serial_s / len(cells)}
    t0 = _time.perf_counter()
    cluster = op.local_cluster(2)
    client = Client(cluster)
    try:
        client.run(op.compute_cell, spec, cells[0])      # every worker imports liftplan and caches the lift
        out["operability.cluster_start_s"] = _time.perf_counter() - t0
        t0 = _time.perf_counter()
        local = op.run_cells(spec, cells, client=client)
        local_s = _time.perf_counter() - t0
        out["operability.cells_per_s_local"] = len(cells) / local_s
        out["operability.local_over_serial"] = (out["operability.cells_per_s_local"]
                                                / out["operability.cells_per_s_serial"])
        out["operability.local_equals_serial"] = local == serial
        out["operability.chunk_cells"] = op.chunk_size(len(cells), 2)
        client.gather(client.map(op.empty_task, range(50), pure=False))
        t0 = _time.perf_counter()
        client.gather(client.map(op.empty_task, range(500), pure=False))
        out["operability.task_overhead_ms"] = 1e3 * (_time.perf_counter() - t0) / 500
        out["operability.task_roundtrip_ms"] = 1e3 * median_time(
            lambda: client.submit(op.empty_task, 0, pure=False).result(), max(3, repeats), 5)
        out["operability.overhead_share_of_task"] = (out["operability.task_overhead_ms"]
                                                     / (out["operability.chunk_cells"] * out["operability.cell_ms"]))
    finally:
        client.close()
        cluster.close()
    ocp = dataclasses.replace(spec, method="ocp")
    t0 = _time.perf_counter()
    rec = op.compute_cell(ocp, (2.0, 8.0, 180.0, 1000.0))
    out["operability.ocp_cell_s"] = _time.perf_counter() - t0
    out["operability.ocp_cell_feasible"] = bool(rec["feasible"])
    out.update(_load_sweep_compile(op, spec))
    out.update(_load_sweep_compile(op, ocp, "operability.ocp_"))
    return out


def _load_sweep_compile(op, spec, prefix: str = "operability.") -> dict:
    """`operability.load_sweep_compile_s`: what compiling adds to one cell of `spec` (toppra's; the OCP's with
    the prefix `operability.ocp_`) at each of three loads (the cells in an empty compile cache less the same
    cells with the libraries cached; the lift read afresh each time), beside `operability.one_load_compile_s`,
    the same for one cell at one load: the payload is a parameter of the compiled terms and blocks, so three
    loads compile what one does (ratio about 1, not 3)."""
    import time as _time

    def cells(loads, empty: bool) -> float:
        with empty_compile_cache() if empty else contextlib.nullcontext():
            op._LIFTS.clear()          # the lift read afresh: its cranes' work buffers (and terms) are new
            t0 = _time.perf_counter()
            for load in loads:
                op.compute_cell(spec, (2.0, 8.0, 180.0, load))
            return _time.perf_counter() - t0

    out = {}
    for key, loads in (("one_load", (1000.0,)), ("load_sweep", (500.0, 1000.0, 1400.0))):
        cells(loads, False)                                  # the user's cache holds the libraries
        out[f"{prefix}{key}_compile_s"] = max(cells(loads, True) - cells(loads, False), 0.0)
    out[f"{prefix}load_sweep_over_one"] = (out[f"{prefix}load_sweep_compile_s"]
                                           / max(out[f"{prefix}one_load_compile_s"], 1e-9))
    return out


def bench_io(repeats: int = 7) -> dict:
    """Reading and validating the demo files beside parsing them: `read_plan` of the demo's plan.json (the
    crane given, so the figure is the reading and the checks) beside a plain `json.load` of the same file
    (target: within 3 x); `load_crane` of the built-in parameter file (checks, URDF, Pinocchio model,
    stroke sweeps) beside a plain `tomllib.load` of it."""
    import json
    import tomllib
    from pathlib import Path

    from liftplan.models.crane import default_crane_path, load_crane
    from liftplan.planner.lift import plan_lift_toppra, read_lift
    from liftplan.planner.planfile import read_plan
    from liftplan.planner.planfile import write_plan

    lift = read_lift()
    with tempfile.TemporaryDirectory() as folder:
        plan = write_plan(Path(folder) / "plan.json", plan_lift_toppra(lift).doc)

        def plain_json():
            with open(plan, encoding="utf-8") as fh:
                return json.load(fh)

        def plain_toml():
            with open(default_crane_path(), "rb") as fh:
                return tomllib.load(fh)

        out = {"io.json_load_ms": 1e3 * median_time(plain_json, repeats, 5),
               "io.read_plan_ms": 1e3 * median_time(lambda: read_plan(plan, lift.crane), repeats, 5),
               "io.toml_load_ms": 1e3 * median_time(plain_toml, repeats, 20),
               "io.read_crane_ms": 1e3 * median_time(lambda: load_crane(default_crane_path()), repeats, 3)}
        out["io.plan_bytes"] = float(plan.stat().st_size)
    out["io.read_plan_over_json_load"] = out["io.read_plan_ms"] / out["io.json_load_ms"]
    return out



def bench_check(repeats: int = 7) -> dict:
    """`liftplan check --monte-carlo 100` of the default plan (100 windows of other seeds' records, each
    checked with the exact dynamics), beside 100 plain checks of the same plan in its own stored window."""
    from pathlib import Path

    from liftplan.planner.lift import plan_lift_toppra, read_lift
    from liftplan.planner.check import check_plan
    from liftplan.planner.planfile import read_plan
    from liftplan.planner.montecarlo import monte_carlo, monte_carlo_auto
    from liftplan.planner.planfile import write_plan

    with tempfile.TemporaryDirectory() as folder:
        path = write_plan(Path(folder) / "plan.json", plan_lift_toppra(read_lift()).doc)
        plan = read_plan(path)
        reps = max(1, min(repeats, 3))
        # seeds move with each repeat so every run builds its records afresh, as a user's run does
        counter = iter(range(10 ** 6))
        mc = median_time(lambda: monte_carlo(plan, 100, seed=next(counter)), reps)
        plain = median_time(lambda: [check_plan(plan) for _ in range(100)], reps)
        t0 = time.perf_counter()
        auto = monte_carlo_auto(plan, seed=0)      # the default plan until decided: one run (hundreds of windows)
        auto_s = time.perf_counter() - t0
    return {"check.monte_carlo_100_s": mc, "check.plain_100_s": plain, "check.monte_carlo_over_plain": mc / plain,
            "check.monte_carlo_auto_s": auto_s, "check.monte_carlo_auto_windows": float(auto.windows),
            "check.monte_carlo_auto_over_100": auto_s / mc}


def _limit_table():
    """A limit table as a sweep gives one (Tp 4-16 s, the full circle of directions every 30 deg; limits
    between 1 and 3 m, some not reached): the windows and forecast figures need no sweep."""
    from liftplan.planner.operability_result import LimitTable

    tp, mu = np.arange(4.0, 17.0), np.arange(0.0, 360.0, 30.0)
    table = 2.0 + np.cos(np.radians(mu))[None, :] * (1.0 - np.abs(tp[:, None] - 10.0) / 6.0)
    return LimitTable.from_arrays(tp, mu, table, reached=table < 2.8, hs_top=3.0)


def _year_hindcast(path) -> int:
    """One hourly hindcast year (8760 steps of 2022) written to `path`: the steps of the shipped NORA3
    quarter (examples/data/nora3_north_sea_2022q4.csv, real sea states) repeated in order over the year."""
    import csv
    from pathlib import Path

    src = Path(__file__).resolve().parent.parent / "examples" / "data" / "nora3_north_sea_2022q4.csv"
    rows = [r for r in csv.reader(line for line in src.read_text().splitlines() if not line.startswith("#"))]
    head, body = rows[0], rows[1:]
    col = [head.index(k) for k in ("hs_m", "tp_s", "dir_deg")]
    t0 = np.datetime64("2022-01-01T00:00:00", "s")
    with open(path, "w", newline="") as fh:
        fh.write("time,hs_m,tp_s,dir_deg\n")
        for h in range(8760):
            r = body[h % len(body)]
            fh.write(f"{t0 + np.timedelta64(h, 'h')}Z,{r[col[0]]},{r[col[1]]},{r[col[2]]}\n")
    return 8760


def bench_windows(repeats: int = 7) -> dict:
    """`windows.year_s`: one hindcast year (8760 hourly steps) read and judged as `liftplan windows` does
    (`read_hindcast`, `window_report` with a fixed heading and `--alpha dnv`: shares per month, windows,
    waiting times per month), beside `windows.csv_read_year_s`, a plain `csv.reader` pass over the same file
    (`windows.year_over_csv_read`)."""
    import csv
    from pathlib import Path

    from liftplan.planner.windows import read_hindcast, window_report

    limits = _limit_table()
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "year.csv"
        steps = _year_hindcast(path)
        reps = max(1, min(repeats, 5))

        def judged():
            return window_report(read_hindcast(path), limits, heading_deg=150.0, alpha="dnv", duration_h=6.0,
                                 contingency_h=6.0)

        def plain():
            with open(path, newline="") as fh:
                return sum(1 for _ in csv.reader(fh))

        year = median_time(judged, reps)
        read = median_time(plain, reps)
    return {"windows.year_steps": float(steps), "windows.year_s": year, "windows.csv_read_year_s": read,
            "windows.year_over_csv_read": year / read}


def bench_forecast(repeats: int = 7) -> dict:
    """`forecast.judge_ms`: GO / NO-GO from each of 48 hourly forecast starts (examples/data/
    forecast_nora3_48h.csv, read once), D 6 h, `--alpha dnv` (`planner.forecast.judge_forecast`), beside
    `forecast.steps_ms`: the 48 steps judged once as `liftplan windows` judges a hindcast's steps
    (`planner.windows.judge_steps`, `forecast.judge_over_steps`); `forecast.read_ms`: reading the file."""
    from pathlib import Path

    from liftplan.planner.forecast import judge_forecast, read_forecast
    from liftplan.planner.windows import judge_steps

    path = Path(__file__).resolve().parent.parent / "examples" / "data" / "forecast_nora3_48h.csv"
    limits = _limit_table()
    fc = read_forecast(path)
    out = {"forecast.rows": float(fc.series.time.size),
           "forecast.judge_ms": 1e3 * median_time(lambda: judge_forecast(
               fc, limits, heading_deg=150.0, duration_h=6.0, alpha="dnv", contingency_h=6.0), repeats, 5),
           "forecast.steps_ms": 1e3 * median_time(lambda: judge_steps(fc.series, limits, 150.0, 0.8), repeats, 5),
           "forecast.read_ms": 1e3 * median_time(lambda: read_forecast(path), repeats, 5)}
    out["forecast.judge_over_steps"] = out["forecast.judge_ms"] / out["forecast.steps_ms"]
    return out


SIZE_DURATION_S, SIZE_NODES = 6.0, 100     # the default lift sized to 6 s (its crane today: 7.1 s at best), N = 100


def bench_size(repeats: int = 7) -> dict:
    """`size.to_duration_s`: `liftplan size --lift` of the default lift to SIZE_DURATION_S s in 3 seas (calm,
    Hs 1.5 m Tp 6.5 s head sea, Hs 2.5 m Tp 8 s bow-quartering; `planner.sizing.size_to_duration`, the OCP
    compiled, N = SIZE_NODES), once after a warm-up run (which compiles each sized crane's OCP libraries into
    the user's cache: the timed run loads them); `size.sizings` its rounds. Beside it the baseline
    `size.plan_at_duration_s`: one plan of the lift at that duration on the sized crane in the Hs 2.5 m sea
    (what a round costs per sea), and `size.to_duration_over_plan`, their ratio (about 3 seas x the rounds)."""
    import math as _math

    from liftplan.models.crane import crane_from_text
    from liftplan.planner.lift import read_lift
    from liftplan.planner.sea import SeaState
    from liftplan.planner.sizing import NamedSea, motion_at_duration, size_to_duration

    lift = read_lift()
    pedestal = lift.sea.pedestal
    seas = (NamedSea("calm"),     # the three seas of examples/size_three_seas.py, at the lift's pedestal
            NamedSea("Hs 1.5 m Tp 6.5 s head sea", SeaState(hs=1.5, tp=6.5, heading=_math.pi, seed=1,
                                                            pedestal=pedestal)),
            NamedSea("Hs 2.5 m Tp 8 s bow-quartering", SeaState(hs=2.5, tp=8.0, heading=_math.radians(150.0),
                                                                seed=2, pedestal=pedestal)))

    def sizing():
        return size_to_duration(lift, SIZE_DURATION_S, seas, nodes=SIZE_NODES)

    result = sizing()
    t0 = time.perf_counter()
    result = sizing()
    elapsed = time.perf_counter() - t0
    out = {"size.to_duration_s": elapsed, "size.sizings": len(result.history), "size.settled": bool(result.ok)}
    if result.report is not None and result.report.ok:
        sized = crane_from_text(result.report.crane_file_text(), "toml", "sized").with_load(lift.load)
        plan = median_time(lambda: motion_at_duration(lift, sized, seas[2].sea, SIZE_DURATION_S, SIZE_NODES),
                           max(1, min(repeats, 3)))
        out.update({"size.plan_at_duration_s": plan, "size.to_duration_over_plan": elapsed / plan})
    return out


AREAS: dict[str, Callable[[int], dict]] = {"dynamics": bench_dynamics, "limits": bench_limits, "timing": bench_timing,
                                           "online": bench_online, "loads": bench_loads, "sea": bench_sea,
                                           "ocp": bench_ocp, "check": bench_check, "io": bench_io,
                                           "operability": bench_operability, "windows": bench_windows,
                                           "forecast": bench_forecast, "size": bench_size}


# `--quick`: the headline figures (docs/bench.md's targets) of the areas that take seconds, one repeat each;
# the sea (its naive baseline), the Monte Carlo check and the Dask sweep run only in the full bench.
QUICK_AREAS: dict[str, Callable[[int], dict]] = {
    "dynamics": bench_dynamics, "limits": bench_limits, "timing": bench_timing, "loads": bench_loads,
    "online": lambda repeats: bench_online(repeats, quick=True), "ocp": lambda repeats: bench_ocp(repeats, quick=True),
    "io": bench_io}
QUICK_REPEATS = 3
# Seconds each area took on the reference machine (2 shared cores, docs/bench.md): (full at 7 repeats, quick)
AREA_SECONDS = {"dynamics": (2, 1), "limits": (1, 1), "timing": (1, 1), "loads": (7, 3), "online": (3, 1),
                "sea": (90, None), "ocp": (115, 8), "check": (40, None), "io": (5, 4), "operability": (170, None),
                "windows": (10, None), "forecast": (1, None), "size": (120, None)}


def estimate_s(areas: list[str] | None = None, quick: bool = False) -> float:
    """The run's expected seconds on the reference machine (`AREA_SECONDS`): what `--help` and the
    progress lines state."""
    table = QUICK_AREAS if quick else AREAS
    return float(sum(AREA_SECONDS[name][1 if quick else 0] for name in table if not areas or name in areas))


def run(areas: list[str] | None = None, repeats: int = 7, quick: bool = False) -> dict:
    """All figures of one run, as one flat dict; `quick`: `QUICK_AREAS` only, at most `QUICK_REPEATS` each. Before each
    area a progress line states its expected time (`AREA_SECONDS`)."""
    table = QUICK_AREAS if quick else AREAS
    unknown = set(areas or []) - set(table)
    if unknown:
        from liftplan.models.errors import LiftplanError
        raise LiftplanError(f"unknown bench area(s) {', '.join(sorted(unknown))}" + (" with --quick" if quick else ""),
                            key="--area", valid=", ".join(table))
    from .progress import enabled, step

    out: dict = {}
    chosen = [name for name in table if not areas or name in areas]
    if enabled():
        print(f"bench: {len(chosen)} area(s), about {estimate_s(chosen, quick):.0f} s in all", file=sys.stderr,
              flush=True)
    for k, name in enumerate(chosen):
        with step(f"bench {k + 1}/{len(chosen)}: {name} (about {AREA_SECONDS[name][1 if quick else 0]} s)",
                  delay=0.0):
            out.update(table[name](min(repeats, QUICK_REPEATS) if quick else repeats))
    return out
