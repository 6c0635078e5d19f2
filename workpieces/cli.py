"""``surfstudy tools``: the finishing tools, their pads and limits, and which workpieces use them."""

from __future__ import annotations

import argparse
import json
from typing import Any

from workpieces.registry import get, names
from workpieces.tools import DEFAULT_TOOL, TOOLS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Define the options of ``surfstudy tools``."""
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def tool_table() -> list[dict[str, Any]]:
    """One row per tool: name, label, pad diameter (mm), max force (N), workpieces defaulting to it."""
    defaults = {name: get(name).default_tool for name in names()}
    return [
        {
            "name": tool.name,
            "label": tool.label,
            "pad_diameter_mm": round(tool.pad_diameter_m * 1000, 3),
            "max_force_n": tool.max_force_n,
            "default": tool.name == DEFAULT_TOOL,
            "default_for": [wp for wp, t in defaults.items() if t == tool.name],
        }
        for tool in TOOLS.values()
    ]


def run(args: argparse.Namespace) -> int:
    """Run ``surfstudy tools``; returns the exit status."""
    rows = tool_table()
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    header = ("name", "tool", "pad", "max force", "default for")
    table = [
        (
            r["name"] + (" *" if r["default"] else ""),
            r["label"],
            f"Ø{r['pad_diameter_mm']:g} mm",
            f"{r['max_force_n']:g} N",
            ", ".join(r["default_for"]) or "-",
        )
        for r in rows
    ]
    widths = [max(len(row[i]) for row in (header, *table)) for i in range(len(header))]
    for row in (header, *table):
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip())
    print(f"* the default for a task that names no tool and for users' clouds ({DEFAULT_TOOL})")
    return 0
