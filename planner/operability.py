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
from liftplan.models.files import json_text

FORMAT = "liftplan.operability/1"
DIMS = ("hs_m", "tp_s", "wave_direction_deg", "load_kg")
MAX_AXIS = 1000            # values per axis
MAX_CELLS = 1_000_000      # cells per sweep
MAX_MONTE_CARLO = 1000     # sea realisations per cell
AXIS_BOUNDS = {"hs_m": (0.0, 30.0, False), "tp_s": (0.0, 40.0, False), "wave_direction_deg": (-360.0, 720.0, True),
               "load_kg": (0.0, 1e6, True)}    # (lo, hi, lo allowed)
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
    if dim == "wave_direction_deg" and len({round(x % 360.0, 9) for x in values}) != len(values):
        raise LiftplanError(f"'{text}' names one direction twice (e.g. 0 and 360)", key=key,
                            valid="directions different modulo 360, e.g. 0:330:30")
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


@dataclass(frozen=True)
class SweepSpec:
    """What every cell shares: the lift file (absolute path, content hash), the crane's hash, the method,
    the number of extra sea realisations each plan is checked against, the package version."""

    lift_path: str
    lift_sha256: str
    crane_sha256: str
    crane_source: str
    vessel_sha256: str
    method: str = "toppra"
    monte_carlo: int = 0
    version: str = ""
    probability: float | None = None     # the lift's stated non-exceedance probability of its sea envelope

    def key(self, cell) -> str:
        """The store key of one cell: every input its result depends on."""
        text = json.dumps([FORMAT, self.lift_sha256, self.crane_sha256, self.vessel_sha256, self.method,
                           self.monte_carlo, self.version, [float(x) for x in cell]])
        return hashlib.sha256(text.encode()).hexdigest()[:32]


def sweep_spec(lift_path, method: str = "toppra", monte_carlo: int = 0) -> SweepSpec:
    """Read the lift once here (bad input shows before any worker starts) and fingerprint its inputs."""
    from .lift import default_lift_file, read_lift

    if method not in ("toppra", "ocp"):
        raise LiftplanError(f"unknown planning method '{method}'", key="--method", valid="toppra, ocp")
    if isinstance(monte_carlo, bool) or not isinstance(monte_carlo, int) or not 0 <= monte_carlo <= MAX_MONTE_CARLO:
        raise LiftplanError(f"--monte-carlo {monte_carlo!r}", key="--monte-carlo", valid=f"0 .. {MAX_MONTE_CARLO}")
    path = Path(lift_path if lift_path is not None else default_lift_file()).resolve()
    lift = read_lift(path)
    vessel = lift.sea.vessel if lift.sea is not None else None
    vessel_hash = _file_hash(vessel) if vessel and Path(vessel).is_file() else str(vessel)
    return SweepSpec(str(path), _file_hash(path), crane_hash(lift.crane), lift.crane.source, vessel_hash, method,
                     monte_carlo, package_version(), None if lift.sea is None else lift.sea.probability)


_LIFTS: dict = {}      # per worker process: (lift path, lift hash, crane hash) -> Lift, built once


def cached_lift(spec: SweepSpec):
    """The spec's lift, read once per process and kept while the files' contents stay the same."""
    from .lift import read_lift

    key = (spec.lift_path, spec.lift_sha256, spec.crane_sha256)
    lift = _LIFTS.get(key)
    if lift is None:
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
    from .lift import SeaState

    hs, tp, mu_deg, load = cell
    template = lift.sea if lift.sea is not None else SeaState(hs, tp)
    sea = dataclasses.replace(template, hs=float(hs), tp=float(tp), heading=math.radians(mu_deg))
    crane = lift.crane if load == lift.load else lift.crane.with_load(float(load))
    return dataclasses.replace(lift, crane=crane, load=float(load), sea=sea)


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def exceeded_fraction(lift, planned, windows: int) -> tuple[float, float]:
    """The plan replayed in `windows` other seas of the cell's sea state (`planner.montecarlo.monte_carlo`,
    as `liftplan check --monte-carlo`, seeded by the lift file's seed so every cell meets the same
    windows): the exceeded fraction and the upper end of its 95 % Clopper-Pearson interval."""
    from .planfile import Plan
    from .montecarlo import monte_carlo

    doc = planned.doc
    t, q, v, a = (np.asarray(doc[k], dtype=float) for k in ("t", "q", "v", "a"))
    plan = Plan(lift.source, lift.crane, t, q, v, a, lift.load, None, doc)
    report = monte_carlo(plan, windows, seed=lift.sea.seed)
    return report.exceeded_fraction, report.interval()[1]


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
    from .lift import plan_lift_ocp, plan_lift_toppra, pump_energy

    record = {"key": spec.key(cell), "cell": [float(x) for x in cell], "feasible": False, "duration_s": None,
              "energy_J": None, "utilisation": {}, "binding_limit": "", "exceeded_fraction": None,
              "exceeded_upper": None, "error": ""}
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
        record.update(feasible=bool(check.ok), duration_s=_finite(planned.doc["duration_s"]),
                      energy_J=_finite(pump_energy(check)),
                      utilisation={r.name: _finite(r.utilisation_max) for r in check.limits},
                      binding_limit=(max(check.failed, key=lambda r: r.utilisation_max) if check.failed
                                     else check.worst).name)
        if spec.monte_carlo:
            with _quiet():
                record["exceeded_fraction"], record["exceeded_upper"] = exceeded_fraction(lift, planned,
                                                                                          spec.monte_carlo)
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
    from .progress import Progress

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

def to_dataset(spec: SweepSpec, grid: Grid, records: dict[str, dict]):
    """The operability Dataset (docs/formats.md): dims hs_m, tp_s, wave_direction_deg, load_kg (and limit for
    utilisation); variables feasible, duration_s, energy_J, utilisation, binding_limit, error (and
    exceeded_fraction with Monte Carlo)."""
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
    coords = {d: (d, np.asarray(getattr(grid, d), dtype=float), {"units": u, "long_name": ln}) for d, u, ln in (
        ("hs_m", "m", "significant wave height"), ("tp_s", "s", "peak period"),
        ("wave_direction_deg", "degree", "wave direction mu (Journee & Massie Fig. 6.1: 0 following, 180 head seas)"),
        ("load_kg", "kg", "payload"))}
    coords["limit"] = ("limit", np.array(limits, dtype=str), {"long_name": "limit name (docs/design.md vocabulary)"})
    dims = DIMS
    data = {
        "feasible": (dims, np.array([bool(r["feasible"]) for r in recs]).reshape(shape),
                     {"long_name": "planned and every limit holds in the check"}),
        "duration_s": (dims, field_("duration_s"), {"units": "s", "long_name": "lift duration"}),
        "energy_J": (dims, field_("energy_J"), {"units": "J", "long_name": "pump energy over the lift"}),
        "utilisation": (dims + ("limit",), util, {"units": "1", "long_name": "peak utilisation of each limit"}),
        "binding_limit": (dims, np.array([r["binding_limit"] for r in recs], dtype=str).reshape(shape),
                          {"long_name": "the most utilised limit (the failed one when the check fails)"}),
        "error": (dims, np.array([r["error"] for r in recs], dtype=str).reshape(shape),
                  {"long_name": "why the cell has no plan (empty: it has one)"}),
    }
    if spec.monte_carlo:
        data["exceeded_fraction"] = (dims, field_("exceeded_fraction"), {
            "units": "1", "long_name": f"share of {spec.monte_carlo} other sea windows in which the plan fails "
                                       "the check (liftplan check --monte-carlo)"})
        data["exceeded_upper"] = (dims, field_("exceeded_upper"), {
            "units": "1", "long_name": "upper end of the exceeded fraction's 95 % Clopper-Pearson interval"})
    attrs = {"format": FORMAT, "lift": spec.lift_path, "lift_sha256": spec.lift_sha256, "crane": spec.crane_source,
             "crane_sha256": spec.crane_sha256, "vessel_sha256": spec.vessel_sha256, "method": spec.method,
             "monte_carlo": int(spec.monte_carlo), "liftplan_version": spec.version,
             "sea_probability": "none" if spec.probability is None else float(spec.probability)}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_dataset(ds, path) -> Path:
    """NetCDF-3 (scipy's writer) through a temporary file and a rename."""
    from liftplan.models.files import atomic_path

    path = Path(path)
    data = bytes(ds.to_netcdf(None, engine="scipy", format="NETCDF3_64BIT"))
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
    return path


def read_dataset(path):
    """An operability result from NetCDF; anything else is a `LiftplanError` naming the file."""
    import xarray as xr

    try:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
    except FileNotFoundError:
        raise LiftplanError("no such file", file=str(path)) from None
    except Exception as err:    # noqa: BLE001 - xarray raises many types for a file that is not NetCDF
        raise LiftplanError(f"not a NetCDF file xarray can read ({type(err).__name__})", file=str(path),
                            valid="an operability result of `liftplan operability`") from None
    missing = [v for v in ("feasible", "binding_limit") if v not in ds] + [d for d in DIMS if d not in ds.dims]
    if ds.attrs.get("format") != FORMAT or missing:
        raise LiftplanError("not an operability result" + (f" (missing {', '.join(missing)})" if missing else ""),
                            file=str(path), valid=f"a NetCDF file with attribute format = {FORMAT}")
    ds["feasible"] = ds["feasible"].astype(bool)
    return ds


# ---------------------------------------------------------------------------------------------------
# The operational limit

def operational_limit(ds):
    """The operational limit Hs (m) per (tp_s, wave_direction_deg, load_kg): the largest swept Hs up to
    which every cell is feasible (0 when even the smallest fails). Conservative where the limit is not
    monotone: a feasible cell above an infeasible one does not count."""
    import xarray as xr

    feasible = ds["feasible"].transpose("hs_m", ...).values.astype(bool)
    ok_prefix = np.cumprod(feasible, axis=0).astype(bool)
    hs = ds["hs_m"].values
    count = ok_prefix.sum(axis=0)
    limit = np.where(count > 0, hs[np.maximum(count - 1, 0)], 0.0)
    dims = ("tp_s", "wave_direction_deg", "load_kg")
    return xr.DataArray(limit, dims=dims, coords={d: ds[d].values for d in dims}, name="hs_limit_m",
                        attrs={"units": "m", "long_name": "operational limit Hs"})


def not_monotone(ds) -> list[dict]:
    """Cells feasible at some Hs but not at a smaller one of the same (Tp, direction, load)."""
    f = ds["feasible"].transpose("hs_m", "tp_s", "wave_direction_deg", "load_kg").values.astype(bool)
    out = []
    for i in range(1, f.shape[0]):
        bad = f[i] & ~np.all(f[:i], axis=0)
        for j, k, m in zip(*np.nonzero(bad)):
            out.append({"hs_m": float(ds.hs_m[i]), "tp_s": float(ds.tp_s[j]),
                        "wave_direction_deg": float(ds.wave_direction_deg[k]), "load_kg": float(ds.load_kg[m])})
    return out


def summary(ds) -> dict:
    """The `--json` summary: the operational limit Hs per (Tp, direction, load), the counts of cells."""
    lim = operational_limit(ds)
    rows = [{"tp_s": float(t), "wave_direction_deg": float(d), "load_kg": float(m),
             "hs_limit_m": float(lim.sel(tp_s=t, wave_direction_deg=d, load_kg=m))}
            for t in lim.tp_s.values for d in lim.wave_direction_deg.values for m in lim.load_kg.values]
    errors = ds["error"].values.astype(str)
    return {"format": FORMAT, "method": ds.attrs.get("method"), "cells": int(ds["feasible"].size),
            "feasible": int(ds["feasible"].values.sum()),
            "failed": int(sum(1 for e in errors.ravel() if e and not e.startswith("infeasible"))),
            "operational_limit": rows}


def sweep(lift_path, grid: Grid, output, *, method: str = "toppra", monte_carlo: int = 0, workers: int = 2,
          scheduler: str | None = None, client=None, on_records: Callable | None = None,
          stats: SweepStats | None = None, timeout_s: float | None = None):
    """The whole sweep: spec, store, cells (resumed), Dataset written atomically to `output`. Returns the
    Dataset."""
    output = Path(output)
    if not output.parent.is_dir() or not os.access(output.parent, os.W_OK):
        raise LiftplanError("cannot write here: the folder does not exist or is not writable", file=str(output))
    spec = sweep_spec(lift_path, method, monte_carlo)
    records = run_cells(spec, grid.cells(), CellStore(store_path(output)), workers=workers, scheduler=scheduler,
                        client=client, on_records=on_records, stats=stats, timeout_s=timeout_s)
    ds = to_dataset(spec, grid, records)
    write_dataset(ds, output)
    return ds


# ---------------------------------------------------------------------------------------------------
# `liftplan operability`

def add_arguments(p) -> None:
    p.add_argument("lift", nargs="?", default=None, help="lift description (TOML); default: the built-in lift")
    p.add_argument("--hs", default="0.5:4:0.25", help="significant wave heights (m): start:stop:step or a,b,c")
    p.add_argument("--tp", default="4:14:1", help="peak periods (s)")
    p.add_argument("--wave-direction", default="0:330:30",
                   help="wave directions mu (deg; 0 following, 90 waves travelling to port, 180 head seas)")
    p.add_argument("--load-kg", default=None, help="payloads (kg); none: the lift file's")
    p.add_argument("--method", default="toppra", choices=["toppra", "ocp"], help="planner of every cell")
    p.add_argument("--monte-carlo", type=int, default=0, metavar="N",
                   help="also check each plan against N further sea realisations: the exceeded fraction "
                        "(default: %(default)s)")
    p.add_argument("--workers", type=int, default=2,
                   help="worker processes of the local Dask cluster (0: serial in this process)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="an existing Dask scheduler; none: a LocalCluster of --workers processes on 127.0.0.1")
    p.add_argument("-o", "--output", default="operability.nc", help="NetCDF result; finished cells are kept "
                   "beside it in <output>.cells.jsonl")
    p.add_argument("--plots", default=None, metavar="FOLDER",
                   help="also draw operability.png and polar.png in this folder; none: no pictures")
    p.add_argument("--json", action="store_true", help="summary: the operational limit Hs per (Tp, direction, load)")


def run_cli(args) -> int:
    from .lift import read_lift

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
    ds = sweep(args.lift, grid, args.output, method=args.method, monte_carlo=args.monte_carlo, workers=args.workers,
               scheduler=args.scheduler, stats=stats)
    out = sys.stderr if args.json else sys.stdout
    if args.plots is not None:
        from .operability_plots import operability_diagram, polar_limit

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
        lim = operational_limit(ds)
        for load in lim.load_kg.values:
            print(f"operational limit Hs (m), load {load:g} kg; rows Tp (s), columns mu (deg):")
            mus = lim.wave_direction_deg.values
            print("  Tp \\ mu " + "".join(f"{m:>6g}" for m in mus))
            for tp in lim.tp_s.values:
                row = lim.sel(tp_s=tp, load_kg=load).values
                print(f"  {tp:>7g} " + "".join(f"{x:>6.2f}" for x in row))
        print(f"wrote {args.output}")
    return 0
