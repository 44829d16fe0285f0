"""The modules of `models.seakeeping` import one way (the order stated in its package docstring), at module
level only: an import inside a function is allowed for the optional heavy third-party packages alone."""
from __future__ import annotations

import ast
from pathlib import Path

import liftplan.models.seakeeping as seakeeping

PACKAGE = Path(seakeeping.__file__).resolve().parent
# each module may import only modules of an earlier layer (the package docstring's order)
LAYERS = [("spectra",), ("rao",), ("vessel", "io", "response"), ("bem",), ("report",), ("record", "row_statistics")]
LAZY_ALLOWED = ("capytaine", "xarray", "scipy.", "json")


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    top, nested = set(), []
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            top.add(node.module)
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for inner in ast.walk(node):
                if isinstance(inner, ast.ImportFrom):
                    nested.append(("." * inner.level) + (inner.module or ""))
                elif isinstance(inner, ast.Import):
                    nested.extend(alias.name for alias in inner.names)
    return top, nested


def test_every_module_is_in_a_layer():
    modules = {p.stem for p in PACKAGE.glob("*.py")} - {"__init__"}
    assert modules == {m for layer in LAYERS for m in layer}


def test_imports_run_one_way():
    rank = {m: i for i, layer in enumerate(LAYERS) for m in layer}
    for module, i in rank.items():
        top, _ = _imports(PACKAGE / f"{module}.py")
        for dep in top:
            assert rank[dep] < i, f"{module} imports {dep}, which is not below it"


def test_no_package_import_inside_a_function():
    for path in PACKAGE.glob("*.py"):
        _, nested = _imports(path)
        for name in nested:
            assert not name.startswith(".") and name.startswith(LAZY_ALLOWED), \
                f"{path.name}: '{name}' imported inside a function"
