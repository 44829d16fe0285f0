"""Every example of every sub-command's `--help` runs as written (issue 24): each example line is run by
the shell, in COMMANDS' order, in one temporary folder that holds the files of the repository they name
(urdf/default_crane.toml, examples/...); later examples read what earlier ones wrote (demo/plan.json,
lift.toml, plan.json, op.nc), as the examples' own comments say."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from liftplan.planner.cli import COMMANDS

REPO = Path(__file__).resolve().parent.parent
NAMED_FILES = ("urdf/default_crane.toml", "examples/size_cases.toml", "examples/data/nora3_north_sea_2022q4.csv")


def example_lines(name: str) -> list[str]:
    return COMMANDS[name][2].splitlines()


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    """Every example line run once, in order: {command: [(line, CompletedProcess)]}."""
    folder = tmp_path_factory.mktemp("help-examples")
    for rel in NAMED_FILES:
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(REPO / rel, folder / rel)
    # `liftplan` as a user's shell finds it: the entry point installed beside this Python
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
           "LIFTPLAN_PROGRESS": "0"}
    out = {}
    for name in COMMANDS:
        out[name] = [(line, subprocess.run(["bash", "-c", line], cwd=folder, env=env, capture_output=True,
                                           text=True, timeout=600)) for line in example_lines(name)]
    return out


@pytest.mark.parametrize("name", list(COMMANDS))
def test_help_example_runs_as_written(ran, name):
    assert ran[name], f"{name} has no example"
    for line, result in ran[name]:
        assert line.startswith("liftplan ")
        assert result.returncode == 0, f"{line}: exit {result.returncode}\n{result.stderr[-2000:]}"


@pytest.mark.parametrize("name", list(COMMANDS))
def test_help_shows_the_examples(name):
    help_text = subprocess.run([sys.executable, "-m", "liftplan", name, "--help"], capture_output=True, text=True,
                               env={**os.environ, "COLUMNS": "200"}).stdout
    for line in example_lines(name):
        assert f"  {line}\n" in help_text
