"""The wheel in a fresh virtual environment: one package `liftplan` (not three top-level ones), importable
and runnable beside a user's own `models/` package; a plan made there is checked here, from a copy."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def fresh_env(tmp_path_factory):
    """A new virtual environment with the wheel of this checkout installed, its dependencies those of the
    environment running the tests (a site directory after its own, .pth files and all): the wheel's own
    content is what is tested here; resolving the dependencies from the registry is what CI's fresh
    environment (`.ci/run`) and the README's install command do. The new environment's own site-packages
    comes first, so `liftplan` (and every file of it) is the wheel's, never the running one's."""
    root = tmp_path_factory.mktemp("install")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(root / "dist"), str(REPO)],
                   check=True, timeout=600)
    wheel = next((root / "dist").glob("liftplan-*.whl"))
    venv.EnvBuilder(with_pip=True).create(root / "venv")
    python = root / "venv" / "bin" / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    # the wheel first, then the dependencies' site dir: pip, seeing the running environment's liftplan there,
    # would call the wheel installed and skip it
    subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", str(wheel)], check=True, timeout=900)
    ours = sysconfig.get_paths()["purelib"]
    (site / "zz_test_dependencies.pth").write_text(f"import site; site.addsitedir({ours!r})\n")
    return root, python


def test_wheel_installs_one_package_that_a_users_models_folder_does_not_shadow(fresh_env):
    root, python = fresh_env
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    top_level = {p.name for p in site.iterdir() if p.is_dir() and not p.name.endswith((".dist-info", "__pycache__"))}
    assert "liftplan" in top_level and not {"models", "planner", "liftplan_urdf"} & top_level
    where = subprocess.run([str(python), "-c", "import liftplan, liftplan.planner.cli as c; print(c.__file__)"],
                           capture_output=True, text=True, check=True, cwd=root).stdout.strip()
    assert Path(where).is_relative_to(site), where          # the wheel's liftplan, not the running one's
    project = root / "user-project"
    (project / "models").mkdir(parents=True)
    (project / "models" / "__init__.py").write_text("raise ImportError('the user models package was imported')\n")
    env = {**os.environ, "LIFTPLAN_PROGRESS": "0"}
    run = subprocess.run([str(python), "-c", "import liftplan, models; print(liftplan.__version__)"], cwd=project,
                         capture_output=True, text=True, timeout=120, env=env)
    assert "the user models package was imported" in run.stderr     # theirs is theirs ...
    run = subprocess.run([str(python), "-c", "from liftplan import load_crane, read_lift, plan_lift, check_plan; "
                          "print(load_crane().name)"], cwd=project, capture_output=True, text=True, timeout=120,
                         env=env)
    assert run.returncode == 0 and run.stdout.strip() == "default_crane", run.stderr   # ... and ours is ours
    liftplan = root / "venv" / "bin" / "liftplan"
    run = subprocess.run([str(liftplan), "demo", "--out", "demo"], cwd=project, capture_output=True, text=True,
                         timeout=300, env=env)
    assert run.returncode == 0, run.stdout + run.stderr
    assert (project / "demo" / "plan.json").is_file() and (project / "demo" / "plan.html").is_file()


def test_a_plan_made_in_another_environment_is_checked_here(fresh_env, tmp_path):
    root, _ = fresh_env
    made = root / "user-project" / "demo" / "plan.json"
    if not made.is_file():
        pytest.fail("the demo of the fresh environment wrote no plan (see the test above)")
    copy = shutil.copy(made, tmp_path / "plan.json")
    run = subprocess.run([sys.executable, "-m", "liftplan", "check", str(copy)], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "PASS" in run.stdout and "note" not in run.stderr      # same built-in crane: nothing to say
