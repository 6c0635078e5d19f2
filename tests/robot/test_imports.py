"""The robot package's modules import one another without a circle (also not lazily)."""

from __future__ import annotations

import ast
from pathlib import Path

import robot

ROBOT = Path(robot.__file__).parent


def _robot_imports(path: Path) -> set[str]:
    """robot.* modules a file imports anywhere: top level, under TYPE_CHECKING, in functions."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("robot."):
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("robot.")}
    return out


def _graph() -> dict[str, set[str]]:
    return {
        f"robot.{p.stem}": _robot_imports(p) for p in ROBOT.glob("*.py") if p.stem != "__init__"
    }


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return [*stack[stack.index(m) :], m]
            if m not in state and (found := visit(m)):
                return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state and (found := visit(n)):
            return found
    return None


def test_the_cycle_finder_finds_a_circle():
    # the check itself can fail: a made-up circle a -> b -> c -> a is found
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_no_module_of_robot_imports_in_a_circle():
    graph = _graph()
    assert {"robot.cell", "robot.ik", "robot.workcell"} <= set(graph)
    assert _cycle(graph) is None, " -> ".join(_cycle(graph) or [])


def test_cell_holds_only_the_builder():
    # the names it used to re-export live in their own modules and come from there
    import robot.cell

    assert robot.cell.__all__ == ["build_cell"]
    assert robot.BasePose.__module__ == "robot.placement"
    assert robot.WorkCell.__module__ == "robot.workcell"
    assert robot.ValidationReport.__module__ == "robot.report"
