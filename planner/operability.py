"""Operability: the lift planned and checked over a grid of sea states, wave directions and loads, on Dask.

One cell is the lift of the lift file with the cell's sea state (Hs, Tp, wave direction mu of Journee &
Massie ch. 6, Fig. 6.1: 0 following, 180 head seas) and load, planned and checked exactly as
`liftplan plan` does (`planner.lift.plan_lift_toppra` / `plan_lift_ocp`). The sweep runs on Dask
distributed: a `LocalCluster` of worker processes on 127.0.0.1 by default, or an existing cluster
(`scheduler="tcp://HOST:8786"`). Cells go out in chunks; every finished cell is appended to a store beside
the output (`<output>.cells.jsonl`, one JSON line per cell keyed by a hash of the lift, the crane, the cell,
the method and the package version), so a rerun computes only the missing cells. The result is an xarray
Dataset (docs/formats.md, "Operability result"), written atomically to NetCDF (version 3, scipy's writer: no
extra install, byte-identical for the same inputs).

On a remote cluster every worker needs liftplan installed at the same version and the lift file (and the
crane and vessel files it names) at the same absolute path; a worker whose lift file differs says so.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import os
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from liftplan.models.errors import LiftplanError
from liftplan.models.files import atomic_path, json_text

from .lift import default_lift_file, plan_lift_ocp, plan_lift_toppra, pump_energy, read_lift
from .planfile import Plan, plan_of_document
from .montecarlo import AUTO_CAP, monte_carlo, monte_carlo_auto
from .operability_plots import operability_diagram, polar_limit
from .operability_result import (AXIS_BOUNDS, DIMS, FORMAT, DirectionArc, grid_sha256, limit_reached,  # noqa: F401
                                 not_monotone, operational_limit, read_dataset, summary)
from .progress import Progress
from .sea import SeaState

STORE_FORMAT = "liftplan.operability.cell/3"     # the cell store's records (part of every key); /3: governing
#                                                  load and motion, --verify
MAX_AXIS = 1000            # values per axis
MAX_CELLS = 1_000_000      # cells per sweep
MAX_MONTE_CARLO = 1000     # sea realisations per cell
VERIFY_CAP = 400           # --verify: the most windows per cell (0 of 400 exceeded: the 95 % interval's upper
#                            bound 0.9 % demonstrates p = 0.99); at most montecarlo.AUTO_CAP
OPTION = {"hs_m": "--hs", "tp_s": "--tp", "wave_direction_deg": "--wave-direction", "load_kg": "--load-kg"}


# ---------------------------------------------------------------------------------------------------
# The grid

def parse_axis(text: str, dim: str) -> tuple[float, ...]:
    """A grid axis from `start:stop:step` (stop included when the steps reach it) or a comma list.

    Bad input (empty, reversed, non-finite, out of range, too many values) is a `LiftplanError`."""
    key = OPTION.get(dim, dim)
    lo, hi, lo_ok = AXIS_BOUNDS[dim]
    valid = (f"start:stop:step with start <= stop and step > 0, or a comma list, values in "
             f"{'[' if lo_ok else '('}{lo:g}, {hi:g}]")
    text = str(text).strip()
    try:
        if ":" in text:
            parts = [float(x) for x in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
            if not all(math.isfinite(x) for x in parts) or not step > 0 or stop < start:
                raise LiftplanError(f"'{text}' is an empty or reversed range", key=key, valid=valid)
            ratio = (stop - start) / step
            if not ratio < MAX_AXIS:            # also inf (a step of 1e-320): no count to convert
                raise LiftplanError(f"'{text}' has more than {MAX_AXIS} values", key=key, valid=f"at most {MAX_AXIS}")
            count = math.floor(ratio + 1e-9) + 1
            if count > MAX_AXIS:
                raise LiftplanError(f"'{text}' has {count} values", key=key, valid=f"at most {MAX_AXIS}")
            # start + k step, rounded so that 0.1-steps give 0.3, not 0.30000000000000004
            values = [round(start + k * step, 10) for k in range(count)]
        else:
            values = [float(x) for x in text.split(",") if x.strip() != ""]
            if len(text.split(",")) != len(values):
                raise ValueError
    except ValueError:
        raise LiftplanError(f"cannot read '{text}'", key=key, valid=valid) from None
    if not values:
        raise LiftplanError("no values", key=key, valid=valid)
    if len(values) > MAX_AXIS:
        raise LiftplanError(f"{len(values)} values", key=key, valid=f"at most {MAX_AXIS}")
    for x in values:
        if not math.isfinite(x) or x > hi or x < lo or (x == lo and not lo_ok):
            raise LiftplanError(f"value {x:g} in '{text}'", key=key, valid=valid)
    if len(set(values)) != len(values) or sorted(values) != values:
        raise LiftplanError(f"'{text}' is not strictly increasing", key=key, valid=valid)
    if dim == "wave_direction_deg" and (len({round(x % 360.0, 9) for x in values}) != len(values)
                                        or values[-1] - values[0] >= 360.0):
        raise LiftplanError(f"'{text}' names one direction twice (e.g. 0 and 360) or spans a turn or more", key=key,
                            valid="directions within one turn, e.g. 0:330:30 (the circle) or -30:30:30 (an arc "
                                  "across 0)")
    return tuple(values)


@dataclass(frozen=True)
class Grid:
    """The sweep's axes: significant wave height (m), peak period (s), wave direction mu (deg), load (kg)."""

    hs_m: tuple[float, ...]
    tp_s: tuple[float, ...]
    wave_direction_deg: tuple[float, ...]
    load_kg: tuple[float, ...]

    def __post_init__(self):
        if self.size > MAX_CELLS:
            raise LiftplanError(f"the grid has {self.size} cells", key="--hs/--tp/--wave-direction/--load-kg",
                                valid=f"at most {MAX_CELLS}")

    @property
    def shape(self) -> tuple[int, int, int, int]:
        return tuple(len(getattr(self, d)) for d in DIMS)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def cells(self) -> list[tuple[float, float, float, float]]:
        """Every cell (hs, tp, mu_deg, load) in C order of the dims."""
        return [(h, t, d, m) for h in self.hs_m for t in self.tp_s for d in self.wave_direction_deg
                for m in self.load_kg]


# ---------------------------------------------------------------------------------------------------
# One cell

def _file_hash(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def crane_hash(crane) -> str:
    """sha256 of the crane's parameter file or URDF (its generated URDF text when it has no file)."""
    src = Path(crane.source)
    return _file_hash(src) if src.is_file() else hashlib.sha256(crane.urdf.encode()).hexdigest()


def package_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("liftplan")
    except PackageNotFoundError:
        return "unknown"


# The modules of the package that do not compute a cell: a change to them keeps the cell store's records.
NOT_CELL_CODE = ("planner/cli.py", "planner/bench.py", "planner/plan_series.py", "planner/scene.py",
                 "planner/html.py", "planner/plots.py", "planner/meshcat_server.py",
                 "planner/windows.py", "planner/operability_plots.py", "planner/operability_result.py",
                 "planner/progress.py", "planner/alpha.py", "planner/forecast.py")
# the libraries whose numbers a cell's result depends on
CELL_LIBRARIES = ("numpy", "scipy", "pin", "casadi", "toppra")


def source_sha256(models: Path, planner: Path) -> str:
    """sha256 of the code that computes a cell, in the folders of liftplan.models and liftplan.planner: the
    source of every module of models (and models/seakeeping) and planner except `NOT_CELL_CODE`, the data
    files of models/data (the built-in vessels' tables), and the versions of `CELL_LIBRARIES`."""
    from importlib.metadata import PackageNotFoundError, version

    files = [(f"models/{f.name}", f) for f in models.glob("*.py")]
    files += [(f"models/seakeeping/{f.name}", f) for f in models.glob("seakeeping/*.py")]
    files += [(f"models/data/{f.name}", f) for f in models.glob("data/*") if f.is_file()]
    files += [(f"planner/{f.name}", f) for f in planner.glob("*.py")]
    h = hashlib.sha256()
    for name, f in sorted(files):
        if name not in NOT_CELL_CODE:
            h.update(name.encode() + b"\0" + hashlib.sha256(f.read_bytes()).digest())
    for lib in CELL_LIBRARIES:
        try:
            h.update(f"{lib}=={version(lib)}".encode())
        except PackageNotFoundError:
            h.update(f"{lib} absent".encode())
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def code_sha256() -> str:
    """`source_sha256` of this installation, once per process. The cell store is keyed by it, so an
    editable install whose code changed never reuses a stale cell."""
    models = Path(sys.modules[LiftplanError.__module__].__file__).resolve().parent
    return source_sha256(models, Path(__file__).resolve().parent)


def sea_definition(lift) -> dict:
    """Everything of a cell's sea other than the cell's Hs, Tp and direction: the lift file's sea as the
    template of every cell (`cell_lift`), or the calm lift's defaults."""
    sea = lift.sea if lift.sea is not None else SeaState(1.0, 1.0)
    return {"spectrum": "JONSWAP", "spreading": "none (long-crested)", "gamma": float(sea.gamma),
            "speed_m_s": float(sea.speed), "pedestal_m": [float(x) for x in sea.pedestal], "seed": int(sea.seed),
            "start_time_s": float(sea.start_time),
            "exposure_s": "the lift's duration" if sea.exposure is None else float(sea.exposure),
            "vessel": "built-in barge" if sea.vessel is None else str(sea.vessel),
            "probability": float(sea.probability), "from_lift_file": lift.sea is not None}


@dataclass(frozen=True)
class SweepSpec:
    """What every cell shares: the lift file (absolute path, content hash), the crane's and the vessel's
    hashes, the method, the number of extra sea realisations each plan is checked against, the package
    version, the hash of the code that computes a cell and the sea's definition (JSON text)."""

    lift_path: str
    lift_sha256: str
    crane_sha256: str
    crane_source: str
    vessel_sha256: str            # "" without a vessel file (the built-in barge: part of code_sha256)
    method: str = "toppra"
    monte_carlo: int = 0
    version: str = ""
    probability: float | None = None     # the lift's stated non-exceedance probability of its sea envelope
    code_sha256: str = ""
    sea: str = "{}"
    verify: int = 0               # --verify: the Monte Carlo's cap of windows per feasible cell (0: none)

    def key(self, cell) -> str:
        """The store key of one cell: every input its result depends on."""
        text = json.dumps([STORE_FORMAT, self.lift_sha256, self.crane_sha256, self.vessel_sha256, self.method,
                           self.monte_carlo, self.version, self.code_sha256, self.verify, [float(x) for x in cell]])
        return hashlib.sha256(text.encode()).hexdigest()[:32]


def sweep_spec(lift_path, method: str = "toppra", monte_carlo: int = 0, verify: int = 0) -> SweepSpec:
    """Read the lift once here (bad input shows before any worker starts) and fingerprint its inputs.
    `verify`: the cap of windows of the Monte Carlo each feasible cell's plan is verified with (0: none)."""
    if method not in ("toppra", "ocp"):
        raise LiftplanError(f"unknown planning method '{method}'", key="--method", valid="toppra, ocp")
    if isinstance(monte_carlo, bool) or not isinstance(monte_carlo, int) or not 0 <= monte_carlo <= MAX_MONTE_CARLO:
        raise LiftplanError(f"--monte-carlo {monte_carlo!r}", key="--monte-carlo", valid=f"0 .. {MAX_MONTE_CARLO}")
    if isinstance(verify, bool) or not isinstance(verify, int) or not 0 <= verify <= AUTO_CAP:
        raise LiftplanError(f"--verify-cap {verify!r}", key="--verify-cap", valid=f"1 .. {AUTO_CAP} windows")
    path = Path(lift_path if lift_path is not None else default_lift_file()).resolve()
    lift = read_lift(path)
    vessel = lift.sea.vessel if lift.sea is not None else None
    # the built-in barge has no file (its tables are part of code_sha256); a missing file fails every cell
    vessel_hash = _file_hash(vessel) if vessel is not None and Path(vessel).is_file() else ""
    return SweepSpec(str(path), _file_hash(path), crane_hash(lift.crane), lift.crane.source, vessel_hash, method,
                     monte_carlo, package_version(), None if lift.sea is None else lift.sea.probability,
                     code_sha256(), json.dumps(sea_definition(lift), sort_keys=True), verify)


_LIFTS: dict = {}      # per worker process: (lift path, lift hash, crane hash) -> Lift, built once


def cached_lift(spec: SweepSpec):
    """The spec's lift, read once per process and kept while the files' contents (and the code) stay the
    same."""
    key = (spec.lift_path, spec.lift_sha256, spec.crane_sha256)
    lift = _LIFTS.get(key)
    if lift is None:
        if spec.code_sha256 and spec.code_sha256 != code_sha256():
            raise LiftplanError("the liftplan code on this worker differs from the code the sweep was started "
                                "with (code_sha256)", file=__file__)
        path = Path(spec.lift_path)
        if not path.is_file() or _file_hash(path) != spec.lift_sha256:
            raise LiftplanError("the lift file on this worker is missing or differs from the one the sweep was "
                                "started with", file=spec.lift_path)
        lift = read_lift(path)
        if crane_hash(lift.crane) != spec.crane_sha256:
            raise LiftplanError("the crane file on this worker differs from the one the sweep was started with",
                                file=lift.crane.source)
        _LIFTS.clear()          # one sweep at a time per process: keep memory bounded
        _LIFTS[key] = lift
    return lift


def cell_lift(lift, cell):
    """A copy of the lift in the cell's sea (the lift file's sea as template: gamma, pedestal, seed, vessel,
    exposure) carrying the cell's load."""
    hs, tp, mu_deg, load = cell
    template = lift.sea if lift.sea is not None else SeaState(hs, tp)
    sea = dataclasses.replace(template, hs=float(hs), tp=float(tp), heading=math.radians(mu_deg))
    crane = lift.crane if load == lift.load else lift.crane.with_load(float(load))
    return dataclasses.replace(lift, crane=crane, load=float(load), sea=sea)


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _plan(lift, planned) -> Plan:
    """The cell's plan as `planner.montecarlo` replays it (as from its plan.json)."""
    return plan_of_document(planned.doc, lift.crane, lift.source, lift.load)


def exceeded_fraction(lift, planned, windows: int) -> tuple[float, float]:
    """The plan replayed in `windows` other seas of the cell's sea state (`planner.montecarlo.monte_carlo`,
    as `liftplan check --monte-carlo`, seeded by the lift file's seed so every cell meets the same
    windows): the exceeded fraction and the upper end of its 95 % Clopper-Pearson interval."""
    report = monte_carlo(_plan(lift, planned), windows, seed=lift.sea.seed)
    return report.exceeded_fraction, report.interval()[1]


def verified(lift, planned, cap: int) -> dict:
    """`liftplan check --monte-carlo auto` of the cell's plan (`planner.montecarlo.monte_carlo_auto`, the lift
    file's seed), at most `cap` windows: its verdict against the plan's stated probability, the windows it
    took, the exceeded fraction and the upper end of its 95 % Clopper-Pearson interval."""
    report = monte_carlo_auto(_plan(lift, planned), seed=lift.sea.seed, cap=cap)
    return {"verify_verdict": report.verdict, "verify_windows": report.windows,
            "verify_exceeded_fraction": report.exceeded_fraction, "verify_exceeded_upper": report.interval()[1]}


class _quiet:
    """No progress bars from inside a cell (the sweep has its own); restored afterwards."""

    def __enter__(self):
        self.before = os.environ.get("LIFTPLAN_PROGRESS")
        os.environ["LIFTPLAN_PROGRESS"] = "0"

    def __exit__(self, *exc):
        if self.before is None:
            os.environ.pop("LIFTPLAN_PROGRESS", None)
        else:
            os.environ["LIFTPLAN_PROGRESS"] = self.before


def compute_cell(spec: SweepSpec, cell) -> dict:
    """Plan and check the lift in one cell. Never raises: a failure is a record with its error message."""
    record = {"key": spec.key(cell), "cell": [float(x) for x in cell], "feasible": False, "duration_s": None,
              "energy_J": None, "utilisation": {}, "binding_limit": "", "governing_load": "",
              "governing_load_utilisation": None, "governing_motion": "", "governing_motion_utilisation": None,
              "exceeded_fraction": None, "exceeded_upper": None, "verify_verdict": "", "verify_windows": 0,
              "verify_exceeded_fraction": None, "verify_exceeded_upper": None, "error": ""}
    try:
        lift = cell_lift(cached_lift(spec), cell)
        with _quiet():
            planned = plan_lift_toppra(lift) if spec.method == "toppra" else plan_lift_ocp(lift)
        if not planned.feasible:
            # the planner's own account (planner.infeasibility): its most exceeded limit binds
            why = getattr(planned.result, "infeasibility", None)
            limits = getattr(why, "limits", None) or []
            record["binding_limit"] = max(limits, key=lambda x: x.utilisation).name if limits else ""
            record["error"] = f"infeasible: {planned.message}"[:2000]
            return record
        check = planned.check
        load, motion = check.governing_load, check.governing_motion
        record.update(feasible=bool(check.ok), duration_s=_finite(planned.doc["duration_s"]),
                      energy_J=_finite(pump_energy(check)),
                      utilisation={r.name: _finite(r.utilisation_max) for r in check.limits},
                      binding_limit=(max(check.failed, key=lambda r: r.utilisation_max) if check.failed
                                     else check.worst).name,
                      governing_load="" if load is None else load.name,
                      governing_load_utilisation=None if load is None else _finite(load.utilisation_max),
                      governing_motion=motion.name, governing_motion_utilisation=_finite(motion.utilisation_max))
        if spec.monte_carlo:
            with _quiet():
                record["exceeded_fraction"], record["exceeded_upper"] = exceeded_fraction(lift, planned,
                                                                                          spec.monte_carlo)
        if spec.verify and check.ok:
            with _quiet():
                record.update(verified(lift, planned, spec.verify))
    except Exception as err:     # noqa: BLE001 - a failed cell is a result; the sweep goes on
        record["error"] = f"{type(err).__name__}: {err}"[:2000]
    return record


def compute_chunk(spec: SweepSpec, cells: list) -> list[dict]:
    """A task: a few cells, so that the scheduler's per-task overhead stays small beside the work."""
    return [compute_cell(spec, cell) for cell in cells]


def empty_task(x=None):
    """The task-overhead probe of the bench: nothing to compute."""
    return x


# ---------------------------------------------------------------------------------------------------
# The store beside the output

class CellStore:
    """Finished cells, one JSON line each, appended and flushed as they arrive. A line cut short by a kill
    is ignored on reading (its cell is computed again)."""

    def __init__(self, path):
        self.path = Path(path)

    def load(self) -> dict[str, dict]:
        records = {}
        if not self.path.is_file():
            return records
        with open(self.path, encoding="utf-8") as fh:
            for line in fh:
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if isinstance(rec, dict) and isinstance(rec.get("key"), str):
                    records[rec["key"]] = rec
        return records

    def __enter__(self):
        try:
            self._fh = open(self.path, "a+b")
            if self._fh.tell() > 0:          # end a line cut short by a kill, or the next record joins it
                self._fh.seek(-1, os.SEEK_END)
                if self._fh.read(1) != b"\n":
                    self._fh.write(b"\n")
        except OSError as err:
            raise LiftplanError(f"cannot write the cell store: {err.strerror}", file=str(self.path)) from None
        return self

    def append(self, records: Iterable[dict]) -> None:
        for rec in records:
            self._fh.write((json.dumps(rec, allow_nan=False) + "\n").encode())
        self._fh.flush()        # key order kept: the limit axis follows the check's order
        os.fsync(self._fh.fileno())

    def __exit__(self, *exc):
        self._fh.close()


def store_path(output) -> Path:
    return Path(str(output) + ".cells.jsonl")


# ---------------------------------------------------------------------------------------------------
# The engine

CONNECT_TIMEOUT_S = 5.0


def connect(scheduler: str | None = None, workers: int = 2):
    """A Dask client: on an existing scheduler (tcp://HOST:PORT), or on a new LocalCluster of `workers`
    single-threaded worker processes listening on 127.0.0.1 only. Returns (client, cluster or None)."""
    from distributed import Client

    if scheduler is not None:
        if not re.fullmatch(r"(tcp|tls)://[^\s:/]+:\d{1,5}", scheduler):
            raise LiftplanError(f"'{scheduler}'", key="--scheduler", valid="tcp://HOST:PORT")
        try:
            return Client(scheduler, timeout=CONNECT_TIMEOUT_S), None
        except (OSError, TimeoutError) as err:
            raise LiftplanError(f"cannot reach the Dask scheduler {scheduler} within {CONNECT_TIMEOUT_S:g} s "
                                f"({type(err).__name__})", key="--scheduler",
                                valid="the address printed by `dask scheduler`") from None
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256:
        raise LiftplanError(f"--workers {workers!r}", key="--workers", valid="0 (serial) .. 256")
    cluster = local_cluster(workers)
    return Client(cluster), cluster


def local_cluster(workers: int):
    """A LocalCluster of `workers` single-threaded worker processes, every server on 127.0.0.1: the
    scheduler, the workers and the scheduler's HTTP endpoint (no dashboard; a free port, not 8787, so two
    clusters on one machine do not collide). The workers start without Dask's MALLOC_TRIM_THRESHOLD_=65536:
    set, it fixes glibc's mmap threshold, and every numpy temporary above 128 KiB (the RAO tables, the sea
    records of a cell) is mapped and unmapped afresh, which made a cell 1.7 x slower in a worker than in
    this process (docs/operability.md)."""
    import dask
    from distributed import LocalCluster

    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                            dashboard_address=None, silence_logs=40,
                            scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"})


def chunk_size(cells: int, workers: int) -> int:
    """Cells per task: about eight tasks per worker (load balance, little lost when a worker dies), at
    most 16 cells a task (results stream back often), at least one."""
    return max(1, min(16, math.ceil(cells / max(1, 8 * workers))))


@dataclass
class SweepStats:
    cells: int = 0
    reused: int = 0
    computed: int = 0
    failed: int = 0
    seconds: float = 0.0


def _progress_bar(total: int, initial: int):
    """The cells done, their rate and the time left (planner.progress: tqdm on stderr)."""
    bar = Progress(total, "operability cells")
    bar.update(initial)
    return bar


def run_cells(spec: SweepSpec, cells: list, store: CellStore | None = None, *, workers: int = 2,
              scheduler: str | None = None, client=None, on_records: Callable | None = None,
              stats: SweepStats | None = None, timeout_s: float | None = None) -> dict[str, dict]:
    """Every cell's record by key: the store's, then the missing ones computed (serially in this process
    when `workers` is 0 and no scheduler or client is given, else on Dask), each appended to the store
    as it arrives. `on_records(records)` is called after each arriving batch (tests and progress);
    `timeout_s` bounds the wait for the cluster's results (None: no bound)."""
    stats = stats if stats is not None else SweepStats()
    t0 = time.perf_counter()
    wanted = {spec.key(c): c for c in cells}
    done = {k: r for k, r in (store.load() if store else {}).items() if k in wanted}
    todo = [c for k, c in wanted.items() if k not in done]
    stats.cells, stats.reused = len(wanted), len(done)

    def arrived(records, bar):
        if store is not None:
            store.append(records)
        for r in records:
            done[r["key"]] = r
            stats.computed += 1
            stats.failed += bool(r["error"]) and not r["error"].startswith("infeasible")
        bar.update(len(records))
        if on_records is not None:
            on_records(records)

    with (store if store is not None else _NullStore()), _progress_bar(len(wanted), len(done)) as bar:
        if not todo:
            pass
        elif client is None and scheduler is None and workers == 0:
            for cell in todo:
                arrived([compute_cell(spec, cell)], bar)
        else:
            own = client is None
            if own:
                client, cluster = connect(scheduler, workers)
            try:
                n = max(1, len(client.nthreads()))
                size = chunk_size(len(todo), n)
                from distributed import as_completed

                chunks = [todo[i:i + size] for i in range(0, len(todo), size)]
                futures = [client.submit(compute_chunk, spec, chunk, pure=False, retries=2) for chunk in chunks]
                try:
                    for _, records in as_completed(futures, with_results=True, timeout=timeout_s):
                        arrived(records, bar)
                finally:
                    client.cancel(futures)
            finally:
                if own:
                    client.close()
                    if cluster is not None:
                        cluster.close()
    stats.seconds = time.perf_counter() - t0
    return done


class _NullStore:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        pass


# ---------------------------------------------------------------------------------------------------
# The Dataset

def history(spec: SweepSpec, grid: Grid) -> str:
    """The command that makes this result, from the inputs alone (no path, no clock: the bytes repeat)."""
    axes = " ".join(f"{OPTION[d]} {','.join(f'{x:g}' for x in getattr(grid, d))}" for d in DIMS)
    return (f"liftplan {spec.version}: liftplan operability LIFT {axes} --method {spec.method}"
            + (f" --monte-carlo {spec.monte_carlo}" if spec.monte_carlo else "")
            + (f" --verify --verify-cap {spec.verify}" if spec.verify else ""))


def to_dataset(spec: SweepSpec, grid: Grid, records: dict[str, dict]):
    """The operability Dataset (docs/formats.md), CF 1.8: dims hs_m, tp_s, wave_direction_deg, load_kg (and
    limit for utilisation); variables feasible, duration_s, energy_J, utilisation, binding_limit, error (and
    exceeded_fraction with Monte Carlo); the sweep's inputs, their hashes and the sea's definition in the
    attributes."""
    import xarray as xr

    cells = grid.cells()
    recs = [records[spec.key(c)] for c in cells]
    limits: list[str] = []
    for r in recs:
        for name in r["utilisation"]:
            if name not in limits:
                limits.append(name)
    shape = grid.shape
    nan = float("nan")

    def field_(name, default=nan):
        return np.array([default if r.get(name) is None else r[name] for r in recs], dtype=float).reshape(shape)

    util = np.array([[nan if r["utilisation"].get(n) is None else r["utilisation"][n] for n in limits]
                     for r in recs], dtype=float).reshape(shape + (len(limits),))
    coords = {d: (d, np.asarray(getattr(grid, d), dtype=float), attrs) for d, attrs in (
        ("hs_m", {"units": "m", "long_name": "significant wave height",
                  "standard_name": "sea_surface_wave_significant_height"}),
        ("tp_s", {"units": "s", "long_name": "peak period",
                  "standard_name": "sea_surface_wave_period_at_variance_spectral_density_maximum"}),
        ("wave_direction_deg", {"units": "degree", "long_name": "wave direction mu relative to the vessel "
                                "(Journee & Massie Fig. 6.1: 0 following, 90 travelling to port, 180 head seas)"}),
        ("load_kg", {"units": "kg", "long_name": "payload"}))}
    coords["limit"] = ("limit", np.array(limits, dtype=str), {"long_name": "limit name (docs/design.md vocabulary)"})
    dims = DIMS
    data = {
        "feasible": (dims, np.array([bool(r["feasible"]) for r in recs]).reshape(shape),
                     {"long_name": "planned and every limit holds in the check", "flag_values": np.array([0, 1], "i1"),
                      "flag_meanings": "infeasible feasible"}),
        "duration_s": (dims, field_("duration_s"), {"units": "s", "long_name": "lift duration"}),
        "energy_J": (dims, field_("energy_J"), {"units": "J", "long_name": "pump energy over the lift"}),
        "utilisation": (dims + ("limit",), util, {"units": "1", "long_name": "peak utilisation of each limit"}),
        "binding_limit": (dims, np.array([r["binding_limit"] for r in recs], dtype=str).reshape(shape),
                          {"long_name": "the most utilised limit (the failed one when the check fails)"}),
        "governing_load": (dims, np.array([r.get("governing_load", "") for r in recs], dtype=str).reshape(shape),
                           {"long_name": "the most utilised load limit (a cylinder's force, buckling or valve, the "
                                         "pump's flow, a drive's torque; empty: no plan)"}),
        "governing_load_utilisation": (dims, field_("governing_load_utilisation"), {
            "units": "1", "long_name": "peak utilisation of the governing load limit (1 - the margin the sea "
                                       "leaves the actuators)"}),
        "governing_motion": (dims, np.array([r.get("governing_motion", "") for r in recs], dtype=str).reshape(shape),
                             {"long_name": "the binding kinematic limit: the most utilised joint speed (empty: no "
                                           "plan)"}),
        "governing_motion_utilisation": (dims, field_("governing_motion_utilisation"), {
            "units": "1", "long_name": "peak utilisation of the binding kinematic limit"}),
        "error": (dims, np.array([r["error"] for r in recs], dtype=str).reshape(shape),
                  {"long_name": "why the cell has no plan (empty: it has one)"}),
    }
    if spec.monte_carlo:
        data["exceeded_fraction"] = (dims, field_("exceeded_fraction"), {
            "units": "1", "long_name": f"share of {spec.monte_carlo} other sea windows in which the plan fails "
                                       "the check (liftplan check --monte-carlo)"})
        data["exceeded_upper"] = (dims, field_("exceeded_upper"), {
            "units": "1", "long_name": "upper end of the exceeded fraction's 95 % Clopper-Pearson interval"})
    if spec.verify:
        data["verify_verdict"] = (dims, np.array([r.get("verify_verdict", "") for r in recs], dtype=str).reshape(shape),
                                  {"long_name": "liftplan check --monte-carlo auto of the cell's plan: demonstrated, "
                                                "exceeded, not demonstrated or no probability stated (empty: not "
                                                "feasible, not verified)"})
        data["verify_windows"] = (dims, np.array([int(r.get("verify_windows") or 0) for r in recs],
                                                 dtype="i4").reshape(shape),
                                  {"units": "1", "long_name": f"sea windows the verification took (at most "
                                                              f"{spec.verify})"})
        data["verify_exceeded_fraction"] = (dims, field_("verify_exceeded_fraction"), {
            "units": "1", "long_name": "share of the verification's windows in which the plan fails the check"})
        data["verify_exceeded_upper"] = (dims, field_("verify_exceeded_upper"), {
            "units": "1", "long_name": "upper end of the verification's 95 % Clopper-Pearson interval"})
    sea = json.loads(spec.sea)
    attrs = {"Conventions": "CF-1.8",
             "title": f"Operability of the lift {Path(spec.lift_path).name} ({spec.method}) over sea states, wave "
                      "directions and loads",
             "source": f"liftplan {spec.version} (planner.operability, {spec.method})",
             "history": history(spec, grid),
             "references": "wave direction mu: Journee & Massie, Offshore Hydromechanics (2001), ch. 6, Fig. 6.1",
             "format": FORMAT, "grid_sha256": grid_sha256({d: getattr(grid, d) for d in DIMS}),
             "code_sha256": spec.code_sha256, "lift": spec.lift_path, "lift_sha256": spec.lift_sha256,
             "crane": spec.crane_source, "crane_sha256": spec.crane_sha256, "vessel": sea.get("vessel", ""),
             "method": spec.method, "monte_carlo": int(spec.monte_carlo), "verify_cap": int(spec.verify),
             "liftplan_version": spec.version,
             "sea_probability": "none" if spec.probability is None else float(spec.probability)}
    if spec.vessel_sha256:       # the built-in barge has no file: its tables are part of code_sha256
        attrs["vessel_sha256"] = spec.vessel_sha256
    for k, v in sea.items():
        if k == "vessel":
            continue
        # NetCDF 3 has no booleans and no 64-bit integers: a flag as text, the seed (up to 2^63) as text
        attrs[f"sea_{k}"] = (("yes" if v else "no") if isinstance(v, bool) else str(v) if k == "seed"
                             else np.asarray(v, dtype=float) if isinstance(v, list) else v)
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_dataset(ds, path) -> Path:
    """NetCDF-3 (scipy's writer) through a temporary file and a rename; no fill value on the coordinates
    (CF 2.5.1: a coordinate variable has no missing values)."""
    path = Path(path)
    encoding = {d: {"_FillValue": None} for d in DIMS}
    data = bytes(ds.to_netcdf(None, engine="scipy", format="NETCDF3_64BIT", encoding=encoding))
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
    return path


def sweep(lift_path, grid: Grid, output, *, method: str = "toppra", monte_carlo: int = 0, workers: int = 2,
          scheduler: str | None = None, client=None, on_records: Callable | None = None,
          stats: SweepStats | None = None, timeout_s: float | None = None, verify: int = 0):
    """The whole sweep: spec, store, cells (resumed), Dataset written atomically to `output`. Returns the
    Dataset."""
    output = Path(output)
    if not output.parent.is_dir() or not os.access(output.parent, os.W_OK):
        raise LiftplanError("cannot write here: the folder does not exist or is not writable", file=str(output))
    spec = sweep_spec(lift_path, method, monte_carlo, verify)
    records = run_cells(spec, grid.cells(), CellStore(store_path(output)), workers=workers, scheduler=scheduler,
                        client=client, on_records=on_records, stats=stats, timeout_s=timeout_s)
    ds = to_dataset(spec, grid, records)
    write_dataset(ds, output)
    return ds


# ---------------------------------------------------------------------------------------------------
# `liftplan operability`

# a value of an option that starts with '-' and a digit (`--wave-direction -30:30:30`) is a value, not an
# option: argparse's own test takes only plain negative numbers (-30), and no option here looks like one
NEGATIVE_VALUE = re.compile(r"^-\.?\d")


def add_arguments(p) -> None:
    p._negative_number_matcher = NEGATIVE_VALUE     # argparse's hook (3.11 .. 3.14); tests/test_operability.py
    p.add_argument("lift", nargs="?", default=None, help="lift description (TOML); default: the built-in lift")
    p.add_argument("--hs", default="0.5:4:0.25", help="significant wave heights (m): start:stop:step or a,b,c")
    p.add_argument("--tp", default="4:14:1", help="peak periods (s)")
    p.add_argument("--wave-direction", default="0:330:30",
                   help="wave directions mu (deg; 0 following, 90 waves travelling to port, 180 head seas); the "
                        "swept arc runs from the first to the last (across 0: -30:30:30) and is the full circle "
                        "only when its spacing closes it (0:330:30)")
    p.add_argument("--load-kg", default=None, help="payloads (kg); none: the lift file's")
    p.add_argument("--method", default="toppra", choices=["toppra", "ocp"], help="planner of every cell")
    p.add_argument("--monte-carlo", type=int, default=0, metavar="N",
                   help="also check each plan against N further sea realisations: the exceeded fraction "
                        "(default: %(default)s)")
    p.add_argument("--verify", action="store_true",
                   help="verify each feasible cell's plan as `liftplan check --monte-carlo auto` does (windows until "
                        "the stated probability is demonstrated or exceeded, at most --verify-cap): its verdict and "
                        "upper bound in the result; some seconds per cell")
    p.add_argument("--verify-cap", type=int, default=VERIFY_CAP, metavar="N",
                   help=f"--verify: the most sea windows per cell (1 .. {AUTO_CAP})")
    p.add_argument("--workers", type=int, default=2,
                   help="worker processes of the local Dask cluster (0: serial in this process)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="an existing Dask scheduler; none: a LocalCluster of --workers processes on 127.0.0.1")
    p.add_argument("-o", "--output", default="operability.nc", help="NetCDF result; finished cells are kept "
                   "beside it in <output>.cells.jsonl")
    p.add_argument("--plots", default=None, metavar="FOLDER",
                   help="also draw operability.png and polar.png in this folder; none: no pictures")
    p.add_argument("--json", action="store_true", help="summary: the operational limit Hs per (Tp, direction, load)")


def limit_text(ds) -> list[str]:
    """The terminal's table of the operational limit per load: rows Tp, columns mu; '+' marks a limit not
    reached within the swept Hs (at least that)."""
    lim, reached = operational_limit(ds), limit_reached(ds)
    lines = []
    for load in lim.load_kg.values:
        lines.append(f"operational limit Hs (m), load {load:g} kg; rows Tp (s), columns mu (deg), "
                     f"{DirectionArc(tuple(float(x) for x in lim.wave_direction_deg.values)).describe()}:")
        lines.append("  Tp \\ mu " + "".join(f"{m:>7g}" for m in lim.wave_direction_deg.values))
        for tp in lim.tp_s.values:
            row = lim.sel(tp_s=tp, load_kg=load).values
            ok = reached.sel(tp_s=tp, load_kg=load).values
            lines.append(f"  {tp:>7g} " + "".join(f"{x:>6.2f}{' ' if r else '+'}" for x, r in zip(row, ok)))
    if not bool(reached.all()):
        lines.append(f"  +: no failure up to the largest swept Hs ({float(ds.hs_m.max()):g} m): the limit is at "
                     "least that (not reached)")
    return lines


def run_cli(args) -> int:
    lift_load = None if args.load_kg is not None else read_lift(args.lift).load
    grid = Grid(parse_axis(args.hs, "hs_m"), parse_axis(args.tp, "tp_s"),
                parse_axis(args.wave_direction, "wave_direction_deg"),
                parse_axis(args.load_kg, "load_kg") if args.load_kg is not None else (float(lift_load),))
    if not 0 <= args.workers <= 256:
        raise LiftplanError(f"--workers {args.workers}", key="--workers", valid="0 (serial) .. 256")
    if args.plots is not None:
        try:
            Path(args.plots).mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise LiftplanError(f"cannot create the folder: {err.strerror}", file=str(args.plots), key="--plots") \
                from None
        if not os.access(args.plots, os.W_OK):
            raise LiftplanError("the folder is not writable", file=str(args.plots), key="--plots")
    stats = SweepStats()
    if args.verify and not 1 <= args.verify_cap <= AUTO_CAP:
        raise LiftplanError(f"--verify-cap {args.verify_cap}", key="--verify-cap", valid=f"1 .. {AUTO_CAP} windows")
    ds = sweep(args.lift, grid, args.output, method=args.method, monte_carlo=args.monte_carlo, workers=args.workers,
               scheduler=args.scheduler, stats=stats, verify=args.verify_cap if args.verify else 0)
    out = sys.stderr if args.json else sys.stdout
    if args.plots is not None:
        for load in ds.load_kg.values:
            tag = "" if ds.load_kg.size == 1 else f"_{load:g}kg"
            a = operability_diagram(ds, Path(args.plots) / f"operability{tag}.png", float(load))
            b = polar_limit(ds, Path(args.plots) / f"polar{tag}.png", float(load))
            print(f"wrote {a} and {b}", file=out)
    s = summary(ds)
    s.update(output=str(args.output), computed=stats.computed, reused=stats.reused)
    if args.json:
        print(json_text(s))
    else:
        print(f"{s['cells']} cells ({stats.computed} computed, {stats.reused} from {store_path(args.output).name}) "
              f"in {stats.seconds:.1f} s: {s['feasible']} feasible, {s['failed']} failed with an error")
        print("\n".join(limit_text(ds)))
        at = [r for r in s["operational_limit"] if r.get("governing_load_utilisation") is not None]
        if at:
            u = [r["governing_load_utilisation"] for r in at]
            names = ", ".join(sorted({r["governing_load"] for r in at}))
            print(f"  at the operational limits the governing load limit is {names} at {100 * min(u):.1f} .. "
                  f"{100 * max(u):.1f} % (the margin the sea leaves the actuators)")
        if "verify_verdict" in ds:
            verdicts = [str(v) for v in ds["verify_verdict"].values.ravel() if str(v)]
            print(f"  --verify (at most {args.verify_cap} windows a cell): " + ", ".join(
                f"{verdicts.count(v)} {v}" for v in sorted(set(verdicts))) if verdicts else
                "  --verify: no feasible cell to verify")
        print(f"wrote {args.output}")
    return 0
