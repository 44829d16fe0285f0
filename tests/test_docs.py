"""The documentation runs: every Python block of docs/python.md and the README, in a fresh folder, and every
command the README's table lists is a real sub-command."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def _blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(encoding="utf-8"), re.S)


@pytest.mark.parametrize("doc", ["docs/python.md", "README.md"])
def test_python_blocks_run(doc, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    blocks = _blocks(REPO / doc)
    assert blocks, f"{doc} shows no Python"
    namespace: dict = {}
    for k, block in enumerate(blocks):
        exec(compile(block, f"{doc} block {k + 1}", "exec"), namespace)
    if doc == "docs/python.md":
        assert (tmp_path / "plan.json").is_file() and (tmp_path / "plan.html").is_file()


def test_readme_lists_the_commands_there_are():
    from liftplan.planner.cli import COMMANDS

    listed = set(re.findall(r"^\| `liftplan (\w+)", (REPO / "README.md").read_text(encoding="utf-8"), re.M))
    assert listed == set(COMMANDS)
