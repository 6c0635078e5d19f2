"""The pipeline says how much of the region the pad can reach and why coverage falls short."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import interfaces.pipeline as pipeline
import planning
import robot
import workpieces
from interfaces.pipeline import COVERAGE_GOAL, coverage_note, run_pipeline
from interfaces.task import TaskConfig, TaskError
from study.cli import main
from tests.interfaces.test_pipeline import _report

R = 0.025
L = 0.2


@pytest.fixture(scope="module")
def walled_square() -> tuple[planning.Reach, planning.PadRoom, float]:
    """A 20 cm square with a wall along one side, planned for the Ø50 mm pad without overrun:
    the corners (rim) and a 3 mm strip by the wall are out of reach."""
    g = np.mgrid[0:L:0.004, 0:L:0.004].reshape(2, -1).T
    pts = np.c_[g, np.zeros(len(g))]
    loop = np.array([[0, 0, 0], [L, 0, 0], [L, L, 0], [0, L, 0]], dtype=float)
    wall = np.array(
        [
            [x, y, z]
            for x in np.arange(L, L + 0.02, 0.001)
            for y in np.arange(-0.01, L + 0.01, 0.002)
            for z in (0.01, 0.02)
        ]
    )
    path = planning.raster_path(pts, tool_radius=R, boundary=[loop], edge_overrun_m=0.0, walls=wall)
    assert path.room is not None
    reach = planning.pad_reach(path.room)
    return reach, path.room, reach.path_share(path)


def test_the_note_names_what_is_out_of_reach_and_why(walled_square: Any) -> None:
    reach, room, planned = walled_square
    note = coverage_note(
        0.80, reach, planned, room, region="top", tool="detail50", planned_coverage=0.93
    )
    assert note is not None
    out = 1.0 - reach.reachable_fraction
    assert note.startswith(f"coverage 0.80 (the goal is {COVERAGE_GOAL:.2f})")
    assert f"{out * 100:.0f} % of top is out of the Ø50 mm detail sanding pad's reach" in note
    assert "beside a neighbouring part or wall, which the pad keeps 3 mm from" in note
    assert "at the rim, where the pad's centre keeps 25 mm in (the edge rule)" in note
    assert f"the planned path covers {planned:.2f} of it" in note
    # flat: the execution loss is named, the curved-pad clause is not
    assert "the run sanded 0.13 of the target less than planned" in note
    assert "curved" not in note


def test_no_note_when_the_goal_is_met_or_there_is_no_coverage(walled_square: Any) -> None:
    reach, room, planned = walled_square
    assert coverage_note(COVERAGE_GOAL, reach, planned, room, region="t", tool="detail50") is None
    assert coverage_note(None, reach, planned, room, region="t", tool="detail50") is None


def test_the_note_refuses_a_goal_that_is_no_share(walled_square: Any) -> None:
    reach, room, planned = walled_square
    with pytest.raises(TaskError, match=r"coverage goal must be a share in \(0, 1\]; got 1.5"):
        coverage_note(0.5, reach, planned, room, region="t", tool="detail50", goal=1.5)


def _fake_robot(monkeypatch: pytest.MonkeyPatch, coverage: float) -> None:
    monkeypatch.setattr(pipeline, "_build_cell", lambda *a, **k: object())
    monkeypatch.setattr(robot, "validate", lambda *a, **k: _report(coverage=coverage))


@pytest.fixture
def plane_cloud(tmp_path: Path) -> tuple[Path, np.ndarray]:
    rng = np.random.default_rng(0)
    top = np.column_stack(
        [rng.uniform(-0.2, 0.2, 3000), rng.uniform(-0.15, 0.15, 3000), np.full(3000, 0.05)]
    )
    np.save(tmp_path / "plane.npy", top + rng.normal(0, 0.0005, top.shape))
    cps = np.array([[-0.1, -0.1, 0.05], [0.1, -0.05, 0.05], [0.0, 0.1, 0.05], [0.15, 0.1, 0.05]])
    return tmp_path / "plane.npy", cps


@pytest.mark.parametrize("coverage", [0.5, 0.97])
def test_the_summary_carries_the_reach_and_a_note_only_below_the_goal(
    monkeypatch: pytest.MonkeyPatch, plane_cloud: Any, coverage: float
) -> None:
    _fake_robot(monkeypatch, coverage)
    cloud, cps = plane_cloud
    s = run_pipeline(cloud=cloud, contacts=cps, render=False).summary
    # an open 40 x 30 cm patch: the Ø125 mm pad's footprints reach all of it
    assert s.reachable_fraction == pytest.approx(1.0, abs=0.005)
    assert s.planned_fraction is not None and s.planned_fraction <= s.reachable_fraction
    assert s.planned_coverage is None  # no real cell to measure it on
    d = s.to_dict()
    assert d["reachable_fraction"] == s.reachable_fraction
    assert f"in reach {s.reachable_fraction:.3f}" in s.line()
    if coverage < COVERAGE_GOAL:
        assert s.coverage_note is not None
        assert "all of target is within the Ø125 mm random-orbit sander's reach" in s.coverage_note
        assert d["coverage_note"] == s.coverage_note
    else:
        assert s.coverage_note is None and "coverage_note" not in d


def test_the_dome_says_the_tool_body_keeps_the_pad_off_its_rim() -> None:
    # sphere_cap, seed 0: bench_sphere_cap_reach bounds the dome at 0.86 on the true geometry
    # (the sander body would hit the block and the freeform part beyond ~51 and ~60 deg)
    wp = workpieces.get("test_object")
    cfg = TaskConfig(seed=0, tau=workpieces.SENSORS["rgbd"].suggested_tau_m, tool=wp.default_tool)
    s = run_pipeline(workpiece="test_object", region="sphere_cap", config=cfg, render=False).summary
    assert s.coverage is not None and s.coverage < COVERAGE_GOAL
    assert s.reachable_fraction is not None and 0.78 <= s.reachable_fraction <= 0.88
    assert s.unreachable is not None and max(s.unreachable, key=s.unreachable.get) == "stack"
    assert s.planned_fraction is not None and s.planned_fraction <= s.reachable_fraction
    assert s.planned_coverage is not None and s.coverage <= s.planned_coverage
    assert s.coverage_note is not None
    assert "of sphere_cap is out of the Ø50 mm detail sanding pad's reach" in s.coverage_note
    assert "tool body above the pad" in s.coverage_note
    assert "the pressed pad touches less of a curved surface" in s.coverage_note


@pytest.mark.parametrize("coverage", [0.5, 0.97])
def test_the_command_prints_the_note_and_keeps_exit_0_for_a_valid_run(
    monkeypatch: pytest.MonkeyPatch,
    plane_cloud: Any,
    coverage: float,
    capsys: pytest.CaptureFixture[str],
) -> None:
    _fake_robot(monkeypatch, coverage)
    cloud, cps = plane_cloud
    np.savetxt(cloud.parent / "cp.csv", cps, delimiter=",")
    out = cloud.parent / "out"
    argv = ["pipeline", str(cloud), "--contacts", str(cloud.parent / "cp.csv"), "--no-render"]
    assert main([*argv, "--out", str(out)]) == 0  # the validation passed: exit 0 either way
    printed = capsys.readouterr().out
    result = json.loads((out / "result.json").read_text())
    assert result["reachable_fraction"] == pytest.approx(1.0, abs=0.005)
    if coverage < COVERAGE_GOAL:
        assert f"coverage below the goal: coverage {coverage:.2f}" in printed
        assert "all of target is within" in result["coverage_note"]
    else:
        assert "coverage below the goal" not in printed and "coverage_note" not in result
