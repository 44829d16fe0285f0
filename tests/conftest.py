"""Shared fixtures: the built-in crane and URDFs nobody here wrote (example-robot-data)."""
from __future__ import annotations

import importlib.metadata
import os
from pathlib import Path

import pytest

from liftplan.models.crane import load_crane
from liftplan.planner.lift import plan_lift_toppra, read_lift
from liftplan.planner.planfile import read_plan, write_plan

ROBOTS = "cmeel.prefix/share/example-robot-data/robots"

# The suite builds some sixty compiled variants once each (cranes, sea methods, objectives) and solves each a
# few times: unoptimised C compiles 3 x faster and solves 1.4 x slower (models/compiled.py), half the suite's
# time on an empty cache. The same expressions: the results are the same to rounding. Set it to -O1 to test
# the libraries a plan uses.
os.environ.setdefault("LIFTPLAN_COMPILE_OPT", "-O0")


def example_robot_urdf(relative: str) -> Path:
    """Path of a URDF shipped by the example-robot-data package (a test dependency)."""
    path = Path(importlib.metadata.distribution("example-robot-data").locate_file(f"{ROBOTS}/{relative}"))
    assert path.is_file(), f"example-robot-data has no {relative}"
    return path


@pytest.fixture(scope="session")
def crane():
    return load_crane()


@pytest.fixture(scope="session")
def ur5_path():
    return example_robot_urdf("ur_description/urdf/ur5_robot.urdf")


@pytest.fixture(scope="session")
def ur5(ur5_path):
    return load_crane(ur5_path)


@pytest.fixture(scope="session")
def plan_path(tmp_path_factory):
    """The default lift (moderate sea) planned with toppra and written as plan.json (read, never written, by
    the tests that take it)."""
    planned = plan_lift_toppra(read_lift())
    assert planned.result.feasible
    path = tmp_path_factory.mktemp("plan") / "plan.json"
    write_plan(path, planned.doc)
    return path


@pytest.fixture(scope="session")
def plan(plan_path):
    return read_plan(plan_path)
