"""Shared by tests/test_fuzz_readers.py and tests/test_bad_input.py: the valid seed files of every reader,
hypothesis strategies that mutate them (structured: a value replaced, a key deleted or misspelt; and
byte-level: flips, truncation, insertion, non-UTF-8), and `run_reader`, which calls a reader in-process
and returns the exit status the CLI would give (0 read, 2 LiftplanError, 3 anything else)."""
from __future__ import annotations

import copy
import json
import math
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


def lift_text() -> str:
    return """crane = "default"
load_kg = 1000.0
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


def seeds(crane) -> dict[str, tuple[str, str]]:
    """reader -> (file name, valid text)."""
    return {"crane": ("crane.toml", default_crane_path().read_text()),
            "urdf": ("crane.urdf", default_crane_path().with_suffix(".urdf").read_text()),
            "lift": ("lift.toml", lift_text()),
            "cases": ("cases.toml", CASES_FILE.read_text()),
            "rao": ("rao.csv", small_rao_text()),
            "plan": ("plan.json", small_plan_text(crane))}


# ----------------------------------------------------------------------------------------------
# Calling a reader
# ----------------------------------------------------------------------------------------------

def reader(kind: str, crane):
    """The in-process reader of one file kind (what the CLI runs first on such a file)."""
    from liftplan.models.seakeeping.io import read_rao_csv
    from liftplan.planner.lift import read_lift
    from liftplan.planner.planfile import read_plan
    from liftplan.planner.sizing import read_cases
    return {"crane": load_crane, "urdf": load_crane, "lift": read_lift,
            "cases": lambda p: read_cases(p, crane), "rao": read_rao_csv,
            "plan": read_plan}[kind]      # the plan's own (embedded) crane: that reader too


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
              ["a", "b", "c"], [math.nan, 0.0, 0.0], {}, {"a": 1}, [[1]], 1.5, 3]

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
def structured_mutation(draw, doc, odd):
    """A copy of a parsed document with 1 to 3 of: a value replaced by an odd one, a key deleted, a key
    misspelt, a list truncated."""
    doc = json.loads(json.dumps(doc))
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)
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


def mutations(kind: str, text: str, structured_only: bool = False):
    """A strategy of file contents (bytes) for one reader: arbitrary bytes, byte mutations of the valid
    file, and (TOML, JSON) structured mutations of its parsed content re-serialised (or line mutations of
    the CSV and URDF); `structured_only`: only the last kind, which mostly parses and so reaches deepest."""
    data = text.encode()
    options = [] if structured_only else [st.binary(max_size=200), byte_mutation(data)]
    if kind in ("crane", "lift", "cases"):
        options.append(structured_mutation(tomllib.loads(text), ODD_VALUES).map(lambda d: toml_text(d).encode()))
    if kind == "plan":
        options.append(structured_mutation(json.loads(text), JSON_ODD).map(
            lambda d: json.dumps(d, allow_nan=True).encode()))
    if kind in ("rao", "urdf"):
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


def kind_of(text: str) -> str:
    return ".csv" if text.lstrip().startswith("# liftplan RAO") else ".urdf"
