"""Shared fixtures: the built-in crane and URDFs nobody here wrote (example-robot-data)."""
from __future__ import annotations

import importlib.metadata
from pathlib import Path

import pytest

from liftplan.models.crane import load_crane

ROBOTS = "cmeel.prefix/share/example-robot-data/robots"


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
