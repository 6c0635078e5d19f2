"""Imports follow the layer order of docs/CONTRACTS.md: no package imports one above it."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def allowed_imports(contracts: Path) -> dict[str, set[str]]:
    """``package -> packages it may import``, from the ```text block under "## Layers"."""
    text = contracts.read_text()
    match = re.search(r"^## Layers\n.*?```text\n(.*?)```", text, re.S | re.M)
    if match is None:
        raise AssertionError(f"{contracts}: no '## Layers' section with a ```text block")
    layers: dict[str, set[str]] = {}
    for line in match.group(1).strip().splitlines():
        name, _, deps = line.partition(":")
        layers[name.strip()] = {d.strip() for d in deps.split(",") if d.strip()}
    return layers


def imported_packages(source: str, filename: str = "<string>") -> list[tuple[str, int]]:
    """Top-level names of every absolute import in ``source`` (module and function level)."""
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        if isinstance(node, ast.Import):
            found += [(alias.name.split(".")[0], node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.module.split(".")[0], node.lineno))
    return found


def violations(root: Path, layers: dict[str, set[str]]) -> list[str]:
    """``file:line: package imports other`` for each import against ``layers``."""
    out = []
    for package, allowed in layers.items():
        for path in sorted((root / package).rglob("*.py")):
            for name, line in imported_packages(path.read_text(), str(path)):
                if name in layers and name != package and name not in allowed:
                    out.append(f"{path.relative_to(root)}:{line}: {package} imports {name}")
    return out


LAYERS = allowed_imports(ROOT / "docs" / "CONTRACTS.md")


def test_every_package_is_placed_in_the_layer_order() -> None:
    packages = {p.parent.name for p in ROOT.glob("*/__init__.py")}
    assert packages == set(LAYERS), "docs/CONTRACTS.md '## Layers' must list every package"


def test_the_layer_order_has_no_cycle() -> None:
    done: set[str] = set()

    def visit(name: str, stack: tuple[str, ...]) -> None:
        assert name not in stack, f"import cycle in the layer order: {' -> '.join((*stack, name))}"
        for dep in LAYERS[name]:
            visit(dep, (*stack, name))
        done.add(name)

    for name in LAYERS:
        visit(name, ())
    assert done == set(LAYERS)


def test_no_package_imports_against_the_layer_order() -> None:
    assert violations(ROOT, LAYERS) == []


def test_analysis_imports_none_of_the_other_packages() -> None:
    assert LAYERS["analysis"] == set()


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("import robot\n", ["planning/x.py:1: planning imports robot"]),
        ("def f():\n    from interfaces.task import TaskModel\n",
         ["planning/x.py:2: planning imports interfaces"]),  # a function-level import
        ("from . import rectangle\nimport numpy\nfrom planning import raster\n", []),
        ("import workpieces.tools as t\n", []),
    ],
)  # fmt: skip
def test_the_check_catches_an_upward_import(
    tmp_path: Path, source: str, expected: list[str]
) -> None:
    (tmp_path / "planning").mkdir()
    (tmp_path / "planning" / "x.py").write_text(source)
    layers = {"workpieces": set(), "planning": {"workpieces"}, "robot": {"planning"},
              "interfaces": {"robot"}}  # fmt: skip
    found = violations(tmp_path, layers)
    assert found == expected
