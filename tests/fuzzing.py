"""Shared by tests/test_fuzz_readers.py and tests/test_bad_input.py: the valid seed files of every reader,
hypothesis strategies that mutate them (structured: a value replaced, a key deleted or misspelt; and
byte-level: flips, truncation, insertion, non-UTF-8), and `run_reader`, which calls a reader in-process
and returns the exit status the CLI would give (0 read, 2 LiftplanError, 3 anything else)."""
from __future__ import annotations

import copy
import json
import math
import tempfile
import tomllib
import warnings
from pathlib import Path

import numpy as np
from hypothesis import strategies as st

from liftplan.models.crane import default_crane_path, load_crane
from liftplan.models.errors import LiftplanError

ROOT = Path(__file__).resolve().parents[1]
RAO_TABLE = ROOT / "models" / "data" / "default_barge_bem_rao.csv"
CASES_FILE = ROOT / "examples" / "size_cases.toml"


# ----------------------------------------------------------------------------------------------
# Seed files
# ----------------------------------------------------------------------------------------------

def small_rao_text() -> str:
    """The shipped RAO table cut to 3 frequencies x 2 headings (a full grid, quick to read)."""
    lines = RAO_TABLE.read_text().splitlines()
    header = [x for x in lines if x.startswith("#")]
    rows = [x for x in lines if x and not x.startswith("#")]
    keep = [r for r in rows[1:] if r.split(",")[0] in ("0.5", "0.75", "1") and r.split(",")[1] in ("0", "90")]
    return "\n".join(header + [rows[0]] + keep) + "\n"


def small_plan_text(crane) -> str:
    """A valid plan.json of a short rest-to-rest motion of the built-in crane, with a base motion (format 2:
    the crane's parameter file embedded)."""
    from liftplan.models.basemotion import BaseMotion
    from liftplan.planner.check import check_trajectory
    from liftplan.planner.path import pose_to_pose
    from liftplan.planner.planfile import plan_document

    q0 = crane.neutral()
    q1 = q0.copy()
    q1[1] += 0.2
    t, q, v, a = pose_to_pose(q0, q1, 6.0, 7)
    m = t.size
    rot = np.repeat(np.eye(3)[None], m, axis=0)
    base = BaseMotion(t, np.zeros((m, 3)), rot, np.zeros((m, 6)), np.zeros((m, 6)))
    doc = plan_document(check_trajectory(crane, t, q, v, a, base, load_kg=500.0), "test", v, a, base=base)
    return json.dumps(doc)


def hanging_crane():
    return load_crane(default_crane_path().with_name("hanging_crane.toml"))


def read_swing(path):
    """plan.json with the swing samples of a hanging load, read as `liftplan view` reads it."""
    from liftplan.planner.plan_series import swing_series
    from liftplan.planner.planfile import read_plan

    return swing_series(read_plan(path))


def lift_text() -> str:
    return """crane = "default"
load_kg = 1000.0
daf = 1.3
load_factor = 1.1
shaping = "none"
shaping_frequency_error = 0.2
shaping_tolerance = 0.05
swing_length_error = 0.0
[pickup]
alpha_deg = 0.0
phi_deg = 45.0
[transport]
alpha_deg = 40.0
phi_deg = 110.0
[sea]
hs_m = 2.0
tp_s = 8.0
gamma = 3.3
heading_deg = 150.0
pedestal_mm = [20000.0, 0.0, 3000.0]
exposure_s = 3600.0
seed = 1
start_time_s = 10.0
[limits]
gridpoints = 50
capacity_factor = 0.9
[[keep_out]]
name = "rail"
lower_mm = [-1000.0, -1000.0, -3000.0]
upper_mm = [1000.0, 1000.0, -2000.0]
"""


def seeds(crane) -> dict[str, tuple[str, str | bytes]]:
    """reader -> (file name, valid text; bytes for the NetCDF operability result)."""
    return {"crane": ("crane.toml", default_crane_path().read_text()),
            "hanging": ("hanging_crane.toml", default_crane_path().with_name("hanging_crane.toml").read_text()),
            "urdf": ("crane.urdf", default_crane_path().with_suffix(".urdf").read_text()),
            "lift": ("lift.toml", lift_text()),
            "cases": ("cases.toml", CASES_FILE.read_text()),
            "rao": ("rao.csv", small_rao_text()),
            "plan": ("plan.json", small_plan_text(crane)),
            "swing": ("plan.json", small_plan_text(hanging_crane())),
            "hindcast": ("hindcast.csv", hindcast_text()),
            "operability": ("op.nc", hand_result_bytes(hand_result_seed()))}


# ----------------------------------------------------------------------------------------------
# Calling a reader
# ----------------------------------------------------------------------------------------------

def reader(kind: str, crane):
    """The in-process reader of one file kind (what the CLI runs first on such a file)."""
    from liftplan.models.seakeeping.io import read_rao_csv
    from liftplan.planner.lift import read_lift
    from liftplan.planner.operability_result import read_dataset
    from liftplan.planner.planfile import read_plan
    from liftplan.planner.sizing import read_cases
    from liftplan.planner.windows import read_hindcast

    return {"crane": load_crane, "hanging": load_crane, "urdf": load_crane, "lift": read_lift,
            "cases": lambda p: read_cases(p, crane), "rao": read_rao_csv,
            "plan": read_plan,      # the plan's own (embedded) crane: that reader too
            "swing": read_swing,
            "hindcast": read_hindcast, "operability": read_dataset}[kind]


def run_reader(kind: str, path: Path, crane) -> tuple[int, str]:
    """(status, message) as the CLI would end: 0 read, 2 a LiftplanError (its one-line message), 3 any other
    exception or a warning (a warning reaching the user is a leak of something unchecked)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            reader(kind, crane)(path)
        except LiftplanError as err:
            return 2, str(err)
        except Exception as err:  # noqa: BLE001
            return 3, f"{type(err).__name__}: {err}"
    return 0, ""


# ----------------------------------------------------------------------------------------------
# Mutations
# ----------------------------------------------------------------------------------------------

ODD_VALUES = [math.nan, math.inf, -math.inf, 0, -1, 1, 0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 1e9, 2 ** 63,
              -2 ** 63, 10 ** 7, 2 ** 31, True, False, "", "abc", "default", [], [1], [1, 2], [1.0, 2.0, 3.0],
              ["a", "b", "c"], [math.nan, 0.0, 0.0], [0.0, 0.0, 0.0], {}, {"a": 1}, [[1]], 1.5, 3]

JSON_ODD = [None, 0, -1, 1e300, -1e300, 1e-300, 2 ** 63, "x", [], [[]], [None], [[None]], {}, True,
            [0.0, 0.0, 0.0, 0.0], [[0.0, 0.0, 0.0, 0.0]], [[1e300] * 4], [[0.0] * 3], [1, 2]]


def _toml_value(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x) if -2 ** 63 <= x < 2 ** 63 else repr(float(x))
    if isinstance(x, float):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf") if math.isinf(x) else repr(x)
    if isinstance(x, str):
        return json.dumps(x)
    if isinstance(x, list):
        return "[" + ", ".join(_toml_value(v) for v in x) + "]"
    if isinstance(x, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in x.items()) + "}"
    raise TypeError(type(x))


def toml_text(doc: dict) -> str:
    """A TOML document of a dict (inline tables: enough for the fuzz, parsed back exactly by tomllib)."""
    return "".join(f"{json.dumps(k)} = {_toml_value(v)}\n" for k, v in doc.items())


def _paths(doc, prefix=()):
    """Every path (tuple of keys / indices) into a nested dict/list."""
    out = []
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else []
    for k, v in items:
        out.append(prefix + (k,))
        if isinstance(v, (dict, list)) and len(out) < 4000:
            out.extend(_paths(v, prefix + (k,)))
    return out


def _parent(doc, path):
    for k in path[:-1]:
        doc = doc[k]
    return doc


@st.composite
def structured_mutation(draw, doc, odd, under: tuple = (), depth: int | None = None):
    """A copy of a parsed document with 1 to 3 of: a value replaced by an odd one, a key deleted, a key
    misspelt, a list truncated; `under`: only inside these top-level tables (where they are), at most `depth`
    keys deep (None: any)."""
    doc = json.loads(json.dumps(doc))
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if (not under or p[0] in under) and (depth is None or len(p) <= depth)]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _parent(doc, path), path[-1]
        action = draw(st.sampled_from(["replace", "replace", "replace", "delete", "rename", "truncate"]))
        if action == "replace":
            # a copy: a later mutation inside it must not change the shared list of odd values
            parent[key] = copy.deepcopy(draw(st.sampled_from(odd) | st.floats() | st.integers() | st.text(max_size=8)))
        elif action == "delete":
            del parent[key]
        elif action == "rename" and isinstance(parent, dict):
            parent[str(key) + draw(st.sampled_from(["x", "_mm", "_deg", "_m"]))] = parent.pop(key)
        elif action == "truncate" and isinstance(parent[key], list):
            parent[key] = parent[key][: draw(st.integers(0, max(0, len(parent[key]) - 1)))]
    return doc


@st.composite
def byte_mutation(draw, data: bytes):
    """The file's bytes with flips, truncation, deletions, insertions (non-UTF-8 bytes among them)."""
    data = bytearray(data)
    for _ in range(draw(st.integers(1, 4))):
        action = draw(st.sampled_from(["flip", "truncate", "insert", "delete", "latin1"]))
        i = draw(st.integers(0, max(0, len(data) - 1)))
        if action == "flip" and data:
            data[i] ^= 1 << draw(st.integers(0, 7))
        elif action == "truncate":
            del data[i:]
        elif action == "insert":
            data[i:i] = draw(st.binary(min_size=1, max_size=8) | st.sampled_from(
                [b"\xe9", b"\x00", b"[[[[[[[[", b"nan", b"1e999", b"-", b"\n[x]\n", b'"', b"\r\n"]))
        elif action == "delete":
            del data[i:i + draw(st.integers(1, 20))]
        elif action == "latin1":
            data[i:i] = "Kran\xe9".encode("latin-1")
    return bytes(data)


# the hanging load's crane file and plan.json: their structured mutations where they differ from the rigid
# crane's (the rest is the "crane" and "plan" seeds')
STRUCTURED_UNDER = {"hanging": ("tip", "hanging", "rotator", "gripper", "load"), "swing": ("swing",)}
STRUCTURED_DEPTH = {"swing": 3}     # the swing block's keys and their rows, not each of its thousand numbers


def mutations(kind: str, text: str | bytes, structured_only: bool = False):
    """A strategy of file contents (bytes) for one reader: arbitrary bytes, byte mutations of the valid
    file, and (TOML, JSON) structured mutations of its parsed content re-serialised (or line mutations of
    the CSV and URDF); `structured_only`: only the last kind, which mostly parses and so reaches deepest."""
    data = text if isinstance(text, bytes) else text.encode()
    # the hanging crane file's bytes are those of a crane file, fuzzed as the "crane" seed: its own are the
    # structured mutations of its tables
    options = [] if structured_only or kind in STRUCTURED_UNDER else [st.binary(max_size=200), byte_mutation(data)]
    if kind == "operability":
        options.append(dataset_mutation(hand_result_seed()))
    if kind in ("crane", "hanging", "lift", "cases"):
        options.append(structured_mutation(tomllib.loads(text), ODD_VALUES, STRUCTURED_UNDER.get(kind, ())).map(
            lambda d: toml_text(d).encode()))
    if kind in ("plan", "swing"):
        options.append(structured_mutation(json.loads(text), JSON_ODD, STRUCTURED_UNDER.get(kind, ()),
                                           STRUCTURED_DEPTH.get(kind)).map(
            lambda d: json.dumps(d, allow_nan=True).encode()))
    if kind in ("rao", "urdf", "hindcast"):
        options.append(line_mutation(text))
    return st.one_of(*options)


@st.composite
def line_mutation(draw, text: str):
    """Text files read line by line or as XML: one token of one line replaced by an odd one."""
    lines = text.splitlines()
    i = draw(st.integers(0, len(lines) - 1))
    odd = draw(st.sampled_from(["nan", "inf", "-1", "0", "1e300", "1e-300", "abc", "", "0 0 0", "-1e9",
                                "heavy", "1 2", "# zg_m: abc", "# phase_convention: sideways", ",,,,"]))
    if ".csv" in kind_of(text):
        cells = lines[i].split(",")
        j = draw(st.integers(0, len(cells) - 1))
        cells[j] = odd
        lines[i] = ",".join(cells)
    else:
        import re

        values = list(re.finditer(r'"([^"]*)"', lines[i]))
        if values:
            m = draw(st.sampled_from(values))
            lines[i] = lines[i][:m.start(1)] + odd + lines[i][m.end(1):]
    return ("\n".join(lines) + "\n").encode()


# Values that parse and lie inside every stated range, yet make no sense (issue 24): each must end as exit 2
# naming its key. kind -> [(path into the parsed file, strategy of the value, key named in the message)]
_MM_AS_METRES = st.lists(st.floats(-99.9, 99.9, allow_nan=False), min_size=3, max_size=3).filter(
    lambda p: any(x != 0 for x in p))
IMPLAUSIBLE = {
    "lift": [(("sea", "pedestal_mm"), _MM_AS_METRES, "sea.pedestal_mm"),           # metres in an mm key
             (("sea", "tp_s"), st.floats(1.0, 2.4), "sea.tp_s"),                   # a sea mostly outside the RAOs
             (("load_kg",), st.floats(1500.01, 1e6), "load_kg")],                 # over 1.5 x the rated 1000 kg
    "cases": [(("sea_states", 1, "pedestal_mm"), _MM_AS_METRES, "sea_states[1].pedestal_mm"),
              (("sea_states", 1, "tp_s"), st.floats(1.0, 2.4), "sea_states[1].tp_s")],
}


@st.composite
def implausible_mutation(draw, kind: str, text: str):
    """The seed file with one value made implausible (`IMPLAUSIBLE`): (TOML bytes, the key it must name)."""
    doc = tomllib.loads(text)
    path, values, key = draw(st.sampled_from(IMPLAUSIBLE[kind]))
    _parent(doc, path)[path[-1]] = draw(values)
    return toml_text(doc).encode(), key


def kind_of(text: str) -> str:
    return ".csv" if text.lstrip().startswith(("# liftplan RAO", "# hand-made hindcast")) else ".urdf"


# ----------------------------------------------------------------------------------------------
# Hindcasts and operability results (planner.windows, planner.operability_result)
# ----------------------------------------------------------------------------------------------

NORA3 = ROOT / "examples" / "data" / "nora3_north_sea_2022q4.csv"


def hand_result(hs, tp, mu, feasible, load_kg=(1000.0,), binding="pump.flow"):
    """A valid operability result made by hand (no sweep): `feasible` (hs, tp, mu) or (hs, tp, mu, load)
    booleans, every other variable as the sweep writes it, the attributes a reader checks."""
    import xarray as xr

    from liftplan.planner.operability_result import DIMS, FORMAT, grid_sha256

    f = np.asarray(feasible, dtype=bool)
    if f.ndim == 3:
        f = np.repeat(f[..., None], len(load_kg), axis=3)
    axes = {"hs_m": hs, "tp_s": tp, "wave_direction_deg": mu, "load_kg": load_kg}
    coords = {d: (d, np.asarray(v, dtype=float), {"units": u}) for (d, v), u in
              zip(axes.items(), ("m", "s", "degree", "kg"))}
    text = np.full(f.shape, binding, dtype=object).astype(str)
    ds = xr.Dataset({"feasible": (DIMS, f), "binding_limit": (DIMS, text),
                     "error": (DIMS, np.full(f.shape, "", dtype=object).astype(str))}, coords=coords,
                    attrs={"format": FORMAT, "grid_sha256": grid_sha256(axes), "method": "hand"})
    return ds


def hand_result_bytes(ds) -> bytes:
    """NetCDF 3 bytes of a Dataset, as the sweep writes them."""
    from liftplan.planner.operability import write_dataset

    with tempfile.TemporaryDirectory() as d:
        path = write_dataset(ds, Path(d) / "op.nc")
        return path.read_bytes()


def hindcast_text() -> str:
    """Two days of hourly sea states (some in a UTC offset, one NaN), the swept Tp and directions of
    `hand_result_seed` and outside them."""
    lines = ["# hand-made hindcast", "time,hs_m,tp_s,dir_deg"]
    for h in range(48):
        stamp = f"2022-01-0{1 + h // 24}T{h % 24:02d}:00:00" + ("Z" if h % 3 else "+00:00")
        lines.append(f"{stamp},{0.5 + (h % 7) * 0.4:.1f},{5 + h % 6},{(h * 37) % 360}")
    lines[10] = lines[10].split(",")[0] + ",nan,7,10"
    return "\n".join(lines) + "\n"


def hand_result_seed() -> "xr.Dataset":
    hs, tp, mu = (1.0, 2.0, 3.0), (6.0, 8.0, 10.0), (0.0, 90.0, 180.0, 270.0)
    f = np.ones((3, 3, 4), bool)
    f[2, :, 1] = False
    f[1:, 0, 2] = False
    return hand_result(hs, tp, mu, f)


@st.composite
def dataset_mutation(draw, ds):
    """A valid result's Dataset with 1 or 2 of: dimensions transposed, an axis reversed or a value of it
    changed, NaN (or 0.5) in feasible, a variable or attribute dropped, the format changed; as NetCDF bytes."""
    ds = ds.copy(deep=True)
    for _ in range(draw(st.integers(1, 2))):
        action = draw(st.sampled_from(["transpose", "reverse", "axis_value", "nan", "half", "drop_var",
                                       "drop_attr", "format"]))
        dims = [d for d in ("hs_m", "tp_s", "wave_direction_deg", "load_kg")]
        if action in ("nan", "half") and "feasible" not in ds:
            continue
        if action == "transpose":
            ds = ds.transpose(*draw(st.permutations(dims)))
        elif action == "reverse":
            d = draw(st.sampled_from(dims))
            ds = ds.isel({d: slice(None, None, -1)})
        elif action == "axis_value":
            d = draw(st.sampled_from(dims))
            values = ds[d].values.copy()
            values[draw(st.integers(0, values.size - 1))] = draw(st.sampled_from([math.nan, -1.0, 0.0, 1e9, 360.0,
                                                                                   values[0]]))
            ds = ds.assign_coords({d: values})
        elif action in ("nan", "half"):
            f = ds.feasible.values.astype(float)
            f.flat[draw(st.integers(0, f.size - 1))] = math.nan if action == "nan" else 0.5
            ds["feasible"] = (ds.feasible.dims, f)
        elif action == "drop_var":
            ds = ds.drop_vars([v for v in [draw(st.sampled_from(["feasible", "binding_limit", "error"]))] if v in ds])
        elif action == "drop_attr":
            ds.attrs.pop(draw(st.sampled_from(["format", "grid_sha256"])), None)
        else:
            ds.attrs["format"] = draw(st.sampled_from(["liftplan.operability/9", "", "x"]))
    return hand_result_bytes(ds)
