"""The `surfstudy` entry point: one command, subcommands, clean errors."""

from __future__ import annotations

import subprocess
import sys

import pytest

from study.cli import COMMANDS, main


def test_help_lists_every_subcommand() -> None:
    res = subprocess.run(
        [sys.executable, "-m", "study.cli", "--help"], capture_output=True, text=True, check=True
    )
    for name in COMMANDS:
        assert name in res.stdout


def test_an_unknown_subcommand_is_refused_with_the_choices(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["sand"])
    assert exc.value.code == 2
    assert "invalid choice: 'sand'" in capsys.readouterr().err


def test_a_library_error_is_printed_without_a_traceback(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["segment", "no_such_cloud.ply", "--contacts", "cp.csv"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("surfstudy segment: error:") and "no_such_cloud.ply" in err
    assert "Traceback" not in err


def test_ctrl_c_exits_130_without_a_traceback(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import segmentation.cli

    def interrupted(args: object) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(segmentation.cli, "run", interrupted)
    assert main(["segment", "cloud.ply", "--contacts", "cp.csv"]) == 130
    err = capsys.readouterr().err
    assert err == "surfstudy segment: interrupted\n"


def test_tools_lists_every_tool_with_its_pad_force_and_workpieces(
    capsys: pytest.CaptureFixture[str],
) -> None:
    import workpieces

    assert main(["tools"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["name", "tool", "pad", "max", "force", "default", "for"]
    for name, tool in workpieces.TOOLS.items():
        row = next(line for line in lines if line.startswith(name))
        assert tool.label in row and f"{tool.max_force_n:g} N" in row
        users = [wp for wp in workpieces.names() if workpieces.get(wp).default_tool == name]
        assert row.rstrip().endswith(", ".join(users) or "-")
    assert lines[1].startswith(f"{workpieces.DEFAULT_TOOL} *")


def test_tools_json(capsys: pytest.CaptureFixture[str]) -> None:
    import json

    assert main(["tools", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["detail50"]["pad_diameter_mm"] == 50 and rows["detail50"]["max_force_n"] == 25
    assert rows["detail50"]["default_for"] == ["test_object"]
    assert rows["orbital125"]["default"] is True and "box" in rows["orbital125"]["default_for"]
