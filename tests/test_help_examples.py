"""Every example of every sub-command's `--help` runs as written (issue 24): each example line, in COMMANDS'
order, in one temporary folder that holds the files of the repository they name (urdf/default_crane.toml,
examples/...); later examples read what earlier ones wrote (demo/plan.json, lift.toml, plan.json, op.nc), as the
examples' own comments say. A line runs in this process through `liftplan.planner.cli.main`, what the
`liftplan` console script calls (the script itself is run in tests/test_install.py and tests/test_cli_manners.py):
its words as the shell splits them (`shlex`), its `# comment` dropped and a `> FILE` redirection of standard
output written to FILE, as the shell would. In process, the sixteen lines skip sixteen interpreter starts and
imports (some 40 s)."""
from __future__ import annotations

import argparse
import contextlib
import io
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from liftplan.planner.cli import COMMANDS, build_parser, main

REPO = Path(__file__).resolve().parent.parent
NAMED_FILES = ("urdf/default_crane.toml", "examples/size_cases.toml", "examples/data/nora3_north_sea_2022q4.csv",
               "examples/data/forecast_nora3_48h.csv")


def example_lines(name: str) -> list[str]:
    return COMMANDS[name][2].splitlines()


def run_line(line: str, folder: Path) -> subprocess.CompletedProcess:
    """One example line run as the shell would run it, through `main` in this process (module docstring)."""
    command = line.split("#", 1)[0].strip()
    redirect = None
    if " > " in command:
        command, redirect = (part.strip() for part in command.split(" > ", 1))
    argv = shlex.split(command)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv[1:])
        except SystemExit as stop:          # argparse's own exit (a usage error)
            status = stop.code if isinstance(stop.code, int) else 2
    if redirect is not None:
        (folder / redirect).write_text(out.getvalue())
    return subprocess.CompletedProcess(argv, status, out.getvalue(), err.getvalue())


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    """Every example line run once, in order: {command: [(line, CompletedProcess)]}."""
    folder = tmp_path_factory.mktemp("help-examples")
    for rel in NAMED_FILES:
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(REPO / rel, folder / rel)
    out = {}
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(folder)
        mp.setenv("LIFTPLAN_PROGRESS", "0")
        for name in COMMANDS:
            out[name] = []
            for line in example_lines(name):
                assert line.startswith("liftplan "), line
                out[name].append((line, run_line(line, folder)))
    return out


@pytest.mark.parametrize("name", list(COMMANDS))
def test_help_example_runs_as_written(ran, name):
    assert ran[name], f"{name} has no example"
    for line, result in ran[name]:
        assert line.startswith("liftplan ")
        assert result.returncode == 0, f"{line}: exit {result.returncode}\n{result.stderr[-2000:]}"


@pytest.fixture(scope="module")
def help_texts():
    """Every sub-command's --help text, 200 columns wide, formatted in this process (`build_parser`, what
    `liftplan NAME --help` prints; one process instead of one per sub-command); `liftplan demo --help` once
    as the command itself prints it."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("COLUMNS", "200")
        parser = build_parser()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        texts = {name: sub.choices[name].format_help() for name in COMMANDS}
    printed = subprocess.run([sys.executable, "-m", "liftplan", "demo", "--help"], capture_output=True, text=True,
                             env={**os.environ, "COLUMNS": "200"}, timeout=120).stdout
    assert printed == texts["demo"]
    return texts


@pytest.mark.parametrize("name", list(COMMANDS))
def test_help_shows_the_examples(help_texts, name):
    for line in example_lines(name):
        assert f"  {line}\n" in help_texts[name]


# the targets of docs/bench.md: what `bench --quick` is for
HEADLINE = ("dynamics.casadi_map1000_ms", "dynamics.map_over_loop", "limits.eval_10k_us", "timing.toppra_cylinders_ms",
            "timing.cylinders_over_box", "loads.check_10k_sea_s", "loads.check_over_dynamics",
            "online.ruckig_cycle_us", "online.ruckig_cycle_sea_us", "ocp.solve_calm_s", "ocp.solve_sea_s",
            "io.read_plan_ms", "io.read_plan_over_json_load")


def test_bench_quick_gives_the_headline_figures(ran):
    """`bench --quick --json`: every headline key, each a positive figure (its wall time is a figure of the
    bench itself, not asserted here: a timed unit test fails on a busy machine)."""
    import json

    (line, result), = ran["bench"]
    assert "--quick" in line and "--json" in line
    figures = json.loads(result.stdout)
    assert set(HEADLINE) <= set(figures) and all(figures[k] > 0 for k in HEADLINE)
