"""Property-based fuzz of every reader of a user file (issue 14, item 6): any byte string, byte-level
mutations and structured mutations of the valid files (crane parameter TOML, URDF, lift TOML, sizing
cases TOML, RAO CSV, plan.json, hindcast CSV, operability NetCDF) end as read (0) or as one LiftplanError (2): never another exception
(3, an internal error), never a warning reaching the user, never longer than EXAMPLE_BOUND_S, never a
partial output file.

CI runs the "ci" profile: 200 examples per reader, derandomized (a fixed seed), so every run tries the
same inputs. A longer, random run (5000 examples per reader):

    LIFTPLAN_FUZZ=long python -m pytest tests/test_fuzz_readers.py
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings

from fuzzing import IMPLAUSIBLE, implausible_mutation, mutations, run_reader, seeds

settings.register_profile("ci", max_examples=200, derandomize=True, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                                 HealthCheck.function_scoped_fixture])
settings.register_profile("long", max_examples=5000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                                 HealthCheck.function_scoped_fixture])
PROFILE = os.environ.get("LIFTPLAN_FUZZ", "ci")
KINDS = ("crane", "hanging", "urdf", "lift", "cases", "rao", "plan", "swing", "hindcast", "operability")
CRANE_FILES = ("crane", "hanging")    # crane parameter files: the rigid load and the hanging load ([hanging])
EXAMPLE_BOUND_S = 20        # one reader call on one input; the valid files take 0.001 .. 0.1 s


class Hang(Exception):
    pass


@contextmanager
def time_bound(seconds: float):
    """Raise Hang in the main thread if the block runs longer than `seconds` (a hang is a failure)."""
    def alarm(signum, frame):
        raise Hang(f"longer than {seconds} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture(scope="module")
def seed_files(crane):
    return seeds(crane)


@pytest.mark.parametrize("kind", KINDS)
def test_seed_file_is_read(kind, seed_files, crane, tmp_path):
    """The unmutated seed of each reader is valid: the mutations start from a file that reads."""
    name, text = seed_files[kind]
    (tmp_path / name).write_bytes(text if isinstance(text, bytes) else text.encode())
    assert run_reader(kind, tmp_path / name, crane) == (0, "")


@pytest.mark.parametrize("kind", KINDS)
def test_reader_never_crashes(kind, seed_files, crane):
    name, text = seed_files[kind]
    folder = Path(tempfile.mkdtemp(prefix=f"fuzz-{kind}-"))
    path = folder / name

    @settings(settings.get_profile(PROFILE))
    @given(data=mutations(kind, text))
    def check(data):
        path.write_bytes(data)
        with time_bound(EXAMPLE_BOUND_S):
            status, message = run_reader(kind, path, crane)
        event(f"status {status}: {message.split(': ')[-1][:40] if status else 'read'}")
        assert status in (0, 2), f"internal error on {data[:300]!r}: {message}"
        if status == 2:
            assert message and "\n" not in message.strip(), message
        if kind in CRANE_FILES and status == 0:   # the one reader here that writes: the URDF, atomically
            from liftplan.models.crane import generate_urdf

            out = generate_urdf(path, folder / "out.urdf")
            assert out.read_text().endswith("</robot>\n")
        assert not [p for p in os.listdir(folder) if p.endswith(".tmp")]

    check()


@pytest.mark.parametrize("kind", sorted(IMPLAUSIBLE))
def test_implausible_values_exit_2(kind, seed_files, crane):
    """Values inside every range that make no sense (metres in an mm key, a sea mostly outside the vessel's
    RAO table, a load far above the crane's rating): exit 2 naming the key, never read (issue 24)."""
    name, text = seed_files[kind]
    folder = Path(tempfile.mkdtemp(prefix=f"fuzz-implausible-{kind}-"))
    path = folder / name

    @settings(settings.get_profile(PROFILE), max_examples=30 if PROFILE == "ci" else 500)
    @given(case=implausible_mutation(kind, text))
    def check(case):
        data, key = case
        path.write_bytes(data)
        status, message = run_reader(kind, path, crane)
        assert status == 2 and f"key '{key}'" in message, (status, message)

    check()


# One CLI run per reader in a subprocess (50 in the long profile): the real exit status and stderr, strict
# JSON on stdout, and the files the command writes complete or absent.
COMMANDS = {"crane": ["urdf", "{path}", "-o", "{out}"], "hanging": ["urdf", "{path}", "-o", "{out}"],
            "urdf": ["info", "{path}", "--json"],
            "lift": ["plan", "{path}", "-o", "{out}", "--json"], "cases": ["size", "--cases", "{path}", "--json"],
            "rao": ["sea", "--hs", "2", "--tp", "8", "--vessel", "{path}", "--json"],
            "plan": ["check", "{path}", "--json"], "swing": ["view", "{path}", "--html", "{out}"],
            "hindcast": ["windows", "{op}", "--hindcast", "{path}", "--best-heading", "--json"],
            "operability": ["windows", "{path}", "--hindcast", "{hindcast}", "--best-heading", "--json"]}


@pytest.mark.parametrize("kind", KINDS)
def test_cli_exit_status(kind, seed_files, tmp_path):
    name, text = seed_files[kind]
    # the other file of `liftplan windows`, valid
    (tmp_path / "seed_op.nc").write_bytes(seed_files["operability"][1])
    (tmp_path / "seed_hindcast.csv").write_text(seed_files["hindcast"][1])

    @settings(settings.get_profile(PROFILE), max_examples=1 if PROFILE == "ci" else 50)
    @given(data=mutations(kind, text, structured_only=True))
    def check(data):
        suffix = ".urdf" if kind in CRANE_FILES else ".html" if kind == "swing" else ".json"
        path, out = tmp_path / name, tmp_path / f"out{suffix}"
        path.write_bytes(data)
        if out.exists():
            out.unlink()
        args = [a.format(path=path, out=out, op=tmp_path / "seed_op.nc", hindcast=tmp_path / "seed_hindcast.csv")
                for a in COMMANDS[kind]]
        r = subprocess.run([sys.executable, "-m", "liftplan", *args], capture_output=True, text=True,
                           timeout=300, cwd=tmp_path)
        assert r.returncode in (0, 1, 2), (r.returncode, r.stderr)
        if r.returncode == 2:
            assert len(r.stderr.strip().splitlines()) == 1, r.stderr
            assert r.stderr.startswith("liftplan: error: ")
        if r.returncode == 0 and "--json" in args:     # strict JSON: no NaN or Infinity
            json.loads(r.stdout, parse_constant=lambda c: pytest.fail(f"{c} in --json output"))
        if out.exists():          # written: complete
            assert out.read_text().rstrip().endswith(("</robot>", "}", "</html>"))
        assert not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]

    check()
