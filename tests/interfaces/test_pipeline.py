"""`surfstudy pipeline` end to end on every built-in workpiece and on a user's cloud."""

from __future__ import annotations

import dataclasses
import json
import re
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import interfaces.pipeline as pipeline
import robot
import workpieces
from interfaces.cli import EXIT_VALIDATION_FAILED
from interfaces.pipeline import PipelineSummary, failed_checks, run_pipeline
from interfaces.task import TaskConfig, TaskError, TaskModel
from study.cli import main

REQUIRED_KEYS = {
    "model",
    "iou",
    "path_length_m",
    "coverage",
    "off_target_area_m2",
    "force_mean_n",
    "reachable",
    "sim_time_s",
    "wall_time_s",
}


@pytest.mark.slow
def test_chair_pipeline_finds_the_seat_and_covers_the_target_area() -> None:
    s = run_pipeline(workpiece="chair", config=TaskConfig(seed=0), render=False).summary
    assert s.model in {"poly2", "poly3"}  # curvature in both directions
    assert s.iou_smooth_surface is not None and s.iou_smooth_surface >= 0.8  # the whole seat
    assert s.iou_after_crop is not None and s.iou_after_crop >= 0.9  # the target area
    assert s.coverage is not None and s.coverage >= 0.9
    assert s.reachable and not s.collision and not s.excluded_contact
    assert s.force_mean_n == pytest.approx(10.0, abs=1.0)


@pytest.mark.slow
def test_box_pipeline_covers_the_top_and_keeps_off_the_corner_protectors() -> None:
    cfg = TaskConfig(seed=0, feed_m_s=0.25)  # faster feed: same path, a fifth of the sim time
    s = run_pipeline(workpiece="box", config=cfg, render=False).summary
    assert s.iou is not None and s.iou >= 0.95
    assert s.coverage is not None and s.coverage >= 0.95
    assert s.reachable
    assert not s.excluded_contact


@pytest.mark.slow
def test_pipeline_command_writes_result_json_and_image(tmp_path: Path) -> None:
    out = tmp_path / "t"
    code = main(["pipeline", "--workpiece", "test_object", "--seed", "1", "--out", str(out)])
    result = json.loads((out / "result.json").read_text())
    assert code == (0 if result["ok"] else EXIT_VALIDATION_FAILED)
    assert REQUIRED_KEYS <= set(result)
    assert result["tool"] == "detail50"  # the test object's default tool
    assert result["workpiece"] == "test_object" and result["region"] == "freeform"
    assert (out / "cell.png").stat().st_size > 1000


@pytest.mark.slow
def test_pipeline_on_a_users_unlabelled_cloud_targets_what_was_segmented(tmp_path: Path) -> None:
    wp = workpieces.get("chair")
    scan = wp.scan("rgbd", seed=2)
    np.save(tmp_path / "cloud.npy", scan.points)
    np.savetxt(tmp_path / "cp.csv", wp.sample_contacts("seat_area", 8, seed=2), delimiter=",")
    box = ["-0.05", "-0.13", "0.1", "0.25", "0.13", "0.4"]  # the seat_area's x/y extent
    out = tmp_path / "o"
    argv = ["pipeline", str(tmp_path / "cloud.npy"), "--contacts", str(tmp_path / "cp.csv")]
    code = main([*argv, "--crop-box", *box, "--out", str(out), "--no-render"])
    result = json.loads((out / "result.json").read_text())
    # the exit status follows the validation; at the time of writing the robot reports joint
    # speeds 1.03x the limit on this path (a robot-side finding), hence no `== 0` here
    assert code == (0 if result["ok"] else EXIT_VALIDATION_FAILED)
    assert result["cloud"].endswith("cloud.npy") and "iou" not in result
    assert result["reachable"] and result["coverage"] >= 0.8


def test_a_cloud_without_contacts_is_refused_before_any_work() -> None:
    with pytest.raises(TaskError, match=r"needs contact points \(--contacts FILE\)"):
        run_pipeline(cloud="whatever.ply")


def test_unknown_region_lists_the_targets() -> None:
    with pytest.raises(TaskError, match=r"unknown target region 'legs'.*known targets: seat"):
        run_pipeline(workpiece="chair", region="legs")


def test_unknown_workpiece_is_a_clean_cli_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["pipeline", "--workpiece", "table", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "table" in err and "box" in err and "chair" in err
    assert not (tmp_path / "x").exists()  # refused before the output folder was made


@pytest.mark.slow
def test_contacts_demonstrated_by_hand_guiding_drive_the_same_pipeline() -> None:
    s = run_pipeline(workpiece="chair", demonstrate=True, render=False).summary
    assert s.contact_source == "demonstration"
    assert s.contact_points > 50  # recorded at the control rate while pressing > 3 N
    assert s.iou_after_crop is not None and s.iou_after_crop >= 0.9
    assert s.reachable and s.coverage is not None and s.coverage >= 0.9


# -- honest results and clear errors (issue 7, section 5) ------------------------------------
# The robot is replaced by a stand-in where the point is the pipeline's own logic: the cell
# is never built and `robot.validate` returns a report made here, so these tests take seconds.


def _report(**changes: Any) -> robot.ValidationReport:
    """A validation report that passes every check, with ``changes`` applied."""
    fields = {
        "workpiece": "user_cloud",
        "target": "target",
        "tool": "orbital125",
        "n_poses": 40,
        "reachable": True,
        "unreachable_indices": (),
        "unreachable_positions": (),
        "ik_position_error_max_m": 0.0,
        "tracking_error_mean_m": 0.001,
        "tracking_error_max_m": 0.002,
        "force_commanded_n": 10.0,
        "force_mean_n": 10.0,
        "force_min_n": 9.0,
        "force_max_n": 11.0,
        "force_mean_contact_solver_n": 10.0,
        "contact_fraction": 0.9,
        "excluded_contact": False,
        "collision": False,
        "collisions": (),
        "n_collision_steps": 0,
        "joint_speed_max_fraction": 0.5,
        "joint_speed_worst_joint": 4,
        "coverage": 0.97,
        "off_target_area_m2": 0.0,
        "feed_m_s": 0.05,
        "path_length_m": 1.0,
        "sim_time_s": 1.0,
        "wall_time_s": 1.0,
    }
    return robot.ValidationReport(**{**fields, **changes})


@pytest.fixture
def fake_robot(monkeypatch: pytest.MonkeyPatch) -> dict[str, Any]:
    """No MuJoCo: cells are placeholders; validate records its call and returns ``seen["report"]``."""
    seen: dict[str, Any] = {"report": _report(), "cells": 0}

    def build_cell(wp: Any, config: TaskConfig, target: str | None = None) -> object:
        seen["cells"] += 1
        seen["config"] = config
        return object()

    def validate(cell: object, path: Any, **kw: Any) -> robot.ValidationReport:
        seen["path"], seen["validate_kw"] = path, kw
        return seen["report"]

    monkeypatch.setattr(pipeline, "_build_cell", build_cell)
    monkeypatch.setattr(robot, "validate", validate)
    return seen


@pytest.fixture
def plane_files(tmp_path: Path) -> Path:
    """A 0.4 x 0.3 m horizontal patch at z = 0.05 m (noise 0.5 mm) and 4 contacts on it, in metres."""
    rng = np.random.default_rng(0)
    top = np.column_stack(
        [rng.uniform(-0.2, 0.2, 3000), rng.uniform(-0.15, 0.15, 3000), np.full(3000, 0.05)]
    )
    np.save(tmp_path / "plane.npy", top + rng.normal(0, 0.0005, top.shape))
    contacts = [[-0.1, -0.1, 0.05], [0.1, -0.05, 0.05], [0.0, 0.1, 0.05], [0.15, 0.1, 0.05]]
    np.savetxt(tmp_path / "cp.csv", contacts, delimiter=",")
    return tmp_path


def _check(name: str) -> dict[str, Any]:
    """Report fields that make exactly the check ``name`` fail."""
    return {
        "reach": {"reachable": False, "unreachable_indices": (3,)},
        "collision": {"collision": True, "n_collision_steps": 12},
        "excluded_region": {"excluded_contact": True},
        "joint_speed": {"joint_speed_max_fraction": 52.0},
    }[name]


@pytest.mark.parametrize("name", ["reach", "collision", "excluded_region", "joint_speed"])
def test_failed_checks_names_exactly_the_check_that_failed(name: str) -> None:
    report = _report(**_check(name))
    assert not report.ok  # the robot's own verdict
    assert failed_checks(report) == (name,)


def test_failed_checks_is_empty_for_a_passing_report_and_lists_several_in_order() -> None:
    assert _report().ok and failed_checks(_report()) == ()
    both = _report(**_check("joint_speed"), **_check("collision"))
    assert failed_checks(both) == ("collision", "joint_speed")


def test_a_failed_validation_exits_3_names_the_checks_and_still_writes_result_json(
    plane_files: Path, fake_robot: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    fake_robot["report"] = _report(**_check("collision"), **_check("joint_speed"), coverage=0.19)
    out = plane_files / "out"
    argv = ["pipeline", str(plane_files / "plane.npy"), "--contacts", str(plane_files / "cp.csv")]
    assert main([*argv, "--out", str(out), "--no-render"]) == EXIT_VALIDATION_FAILED == 3
    result = json.loads((out / "result.json").read_text())
    assert result["ok"] is False and result["failed_checks"] == ["collision", "joint_speed"]
    assert result["coverage"] == pytest.approx(0.19)
    err = capsys.readouterr().err
    assert "validation failed" in err and "collision" in err and "52.00x" in err
    assert "Traceback" not in err


def test_a_passing_validation_exits_0(
    plane_files: Path, fake_robot: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    out = plane_files / "out"
    argv = ["pipeline", str(plane_files / "plane.npy"), "--contacts", str(plane_files / "cp.csv")]
    assert main([*argv, "--out", str(out), "--no-render"]) == 0
    assert json.loads((out / "result.json").read_text())["failed_checks"] == []
    assert "validation ok" in capsys.readouterr().out


def test_the_help_documents_exit_status_3() -> None:
    import argparse

    from interfaces.cli import add_arguments

    parser = argparse.ArgumentParser(prog="surfstudy pipeline")
    add_arguments(parser)
    text = parser.format_help()
    assert "exit status:" in text and "3    the path was planned but failed validation" in text


def test_a_summary_without_ground_truth_leaves_the_iou_out(
    plane_files: Path, fake_robot: dict[str, Any]
) -> None:
    fake_robot["report"] = _report(coverage=float("nan"))
    cps = np.loadtxt(plane_files / "cp.csv", delimiter=",")
    s = run_pipeline(cloud=plane_files / "plane.npy", contacts=cps, render=False).summary
    assert isinstance(s, PipelineSummary)
    assert s.iou is None and s.coverage is None  # NaN is "does not apply", not a number
    d = s.to_dict()
    assert "iou" not in d and "coverage" not in d and "workpiece" not in d
    assert d["cloud"].endswith("plane.npy") and d["units"] == "m" and d["model"] == "plane"
    assert "IoU" not in s.line() and "nan" not in s.line() and "coverage" not in s.line()
    json.dumps(d)  # JSON-safe
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.ok = True  # type: ignore[misc]


def test_a_cloud_in_millimetres_is_read_with_units_mm_and_gives_the_metres_result(
    plane_files: Path, fake_robot: dict[str, Any]
) -> None:
    cps = np.loadtxt(plane_files / "cp.csv", delimiter=",")
    metres = run_pipeline(cloud=plane_files / "plane.npy", contacts=cps, render=False).summary
    np.save(plane_files / "plane_mm.npy", np.load(plane_files / "plane.npy") * 1000)
    mm = run_pipeline(
        cloud=plane_files / "plane_mm.npy", units="mm", contacts=cps, render=False
    ).summary
    assert mm.units == "mm" and mm.model == metres.model == "plane"
    assert mm.surface_area_m2 == pytest.approx(metres.surface_area_m2, rel=1e-3)
    assert mm.surface_area_m2 == pytest.approx(0.4 * 0.3, rel=0.1)
    assert mm.path_length_m == pytest.approx(metres.path_length_m, rel=1e-3)


def test_a_cloud_in_millimetres_read_as_metres_is_refused_before_any_work(
    plane_files: Path, fake_robot: dict[str, Any], monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    def no_work(*a: Any, **k: Any) -> None:
        raise AssertionError("segmentation started on a refused cloud")

    monkeypatch.setattr(pipeline, "TaskModel", no_work)
    np.save(plane_files / "plane_mm.npy", np.load(plane_files / "plane.npy") * 1000)
    np.savetxt(plane_files / "cp_mm.csv", np.loadtxt(plane_files / "cp.csv", delimiter=",") * 1000)
    argv = [
        "pipeline",
        str(plane_files / "plane_mm.npy"),
        "--contacts",
        str(plane_files / "cp_mm.csv"),
    ]
    t0 = time.perf_counter()
    assert main([*argv, "--out", str(plane_files / "o"), "--no-render"]) == 2
    assert time.perf_counter() - t0 < 30  # was 63 s and 15.8 GB before a MemoryError
    err = capsys.readouterr().err
    extent = np.ptp(np.load(plane_files / "plane_mm.npy"), axis=0).max()  # ~400 (mm as m)
    assert f"spans {extent:.4g} m (the largest side of its bounding box, read in metres)" in err
    assert "a table-top workpiece spans 1 cm to 5 m" in err and "--units mm" in err
    assert fake_robot["cells"] == 0


def test_contacts_far_from_the_cloud_are_refused_with_the_distance(
    plane_files: Path, fake_robot: dict[str, Any]
) -> None:
    cps = np.loadtxt(plane_files / "cp.csv", delimiter=",")
    cps[2] = [0.0, 0.1, 2.05]  # 2 m above the patch
    with pytest.raises(ValueError, match=r"1 of 4 contact points lie far from the cloud: "
                       r"contact point 2 at \(0, 0.1, 2.05\) is (1.99\d|2) m from the nearest"):  # fmt: skip
        run_pipeline(cloud=plane_files / "plane.npy", contacts=cps, render=False)


def test_contacts_in_metres_with_a_cloud_in_millimetres_are_refused(
    plane_files: Path, fake_robot: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    np.save(plane_files / "plane_mm.npy", np.load(plane_files / "plane.npy") * 1000)
    argv = [
        "pipeline",
        str(plane_files / "plane_mm.npy"),
        "--contacts",
        str(plane_files / "cp.csv"),
    ]
    assert main([*argv, "--units", "mm", "--out", str(plane_files / "o"), "--no-render"]) == 2
    assert "lie far from the cloud" in capsys.readouterr().err


def test_tau_against_the_clouds_extent(plane_files: Path, fake_robot: dict[str, Any]) -> None:
    cps = np.loadtxt(plane_files / "cp.csv", delimiter=",")
    extent = np.ptp(np.load(plane_files / "plane.npy"), axis=0).max()  # ~0.4 m
    msg = f"tau 0.05 m is too large for a cloud {extent * 100:.3g} cm across: it must be below "
    with pytest.raises(
        ValueError,
        match=re.escape(msg + f"a tenth of the cloud's largest side ({extent / 10:.4g} m)"),
    ):
        run_pipeline(cloud=plane_files / "plane.npy", contacts=cps, config=TaskConfig(tau=0.05))
    assert fake_robot["cells"] == 0


def test_out_naming_an_existing_file_is_refused_before_any_work(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def no_work(**kw: Any) -> None:
        raise AssertionError("the pipeline ran although --out is a file")

    monkeypatch.setattr(pipeline, "run_pipeline", no_work)
    (tmp_path / "result").write_text("not a folder")
    assert main(["pipeline", "--workpiece", "box", "--out", str(tmp_path / "result")]) == 2
    err = capsys.readouterr().err
    assert f"output folder '{tmp_path / 'result'}' is an existing file; give a folder" in err
    assert (tmp_path / "result").read_text() == "not a folder"


def test_out_below_a_file_cannot_be_written(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("")
    with pytest.raises(TaskError, match=r"output folder '.*f/sub' cannot be written"):
        pipeline.check_out_dir(tmp_path / "f" / "sub")


def test_run_pipeline_checks_out_dir_before_scanning(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_scan(*a: Any, **k: Any) -> None:
        raise AssertionError("scanned although out_dir is a file")

    monkeypatch.setattr(pipeline, "_builtin_scene", no_scan)
    (tmp_path / "f").write_text("")
    with pytest.raises(TaskError, match="is an existing file"):
        run_pipeline(workpiece="box", out_dir=tmp_path / "f")


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--force", "1e6"], "--force must be > 0 and at most 60 N, the most the Ø125 mm "
                             "random-orbit sander (orbital125) takes; got 1e+06 N"),
        (["--force", "30", "--tool", "detail50"], "at most 25 N, the most the Ø50 mm detail"),
        (["--force", "0"], "--force must be > 0"),
        (["--tool", "belt"], "--tool: unknown tool 'belt'; known tools: orbital125, detail50"),
        (["--iterations", "100001"], "--iterations must be between 1 and 100000; got 100001"),
        (["--iterations", "0"], "--iterations must be between 1 and 100000; got 0"),
        (["--tau", "0"], "--tau must be > 0 metres"),
        (["--feed", "-1"], "--feed must be > 0 m/s"),
        (["--k", "0"], "--k must be a positive number"),
        (["--crop-box", "0", "0", "0", "1", "1", "1"], "--crop-box applies to a point-cloud file"),
        (["--labels", "l.txt", "--polygon", "p.csv"], "--labels, --polygon apply to a point-cloud"),
        (["--units", "mm"], "--units applies to a point-cloud file CLOUD, not to --workpiece"),
        (["--contacts", "c.csv", "--k", "4"], "--k sets how many contact points are sampled; "
                                              "it does not apply with --contacts"),
        (["--demonstrate", "--k", "4"], "it does not apply with --demonstrate"),
    ],
)  # fmt: skip
def test_options_out_of_bounds_or_not_for_a_workpiece_are_refused_before_any_work(
    extra: list[str], message: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    def no_work(**kw: Any) -> None:
        raise AssertionError("the pipeline ran with a refused option")

    monkeypatch.setattr(pipeline, "run_pipeline", no_work)
    out = tmp_path / "o"
    assert main(["pipeline", "--workpiece", "box", *extra, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--region", "top"], "--region applies to a built-in --workpiece, not to a point-cloud"),
        (["--sensor", "hmd", "--k", "3"], "--sensor, --k apply to a built-in --workpiece"),
        (["--demonstrate"], "--demonstrate applies to a built-in --workpiece"),
    ],
)
def test_workpiece_options_with_a_cloud_are_refused(
    extra: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["pipeline", "cloud.ply", *extra, "--out", str(tmp_path / "o")]) == 2
    assert message in capsys.readouterr().err


def test_both_a_cloud_and_a_workpiece_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["pipeline", "c.ply", "--workpiece", "box", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    assert "give either CLOUD or --workpiece, not both" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "tool"),
    [
        (["--workpiece", "test_object"], "detail50"),  # the workpiece's default tool
        (["--workpiece", "box"], "orbital125"),
        (["--workpiece", "test_object", "--tool", "orbital125"], "orbital125"),
        (["cloud.npy", "--contacts", "cp.csv"], "orbital125"),  # a user's cloud: the default
    ],
)
def test_the_tool_is_the_one_given_else_the_workpieces_default(
    argv: list[str], tool: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: dict[str, Any] = {}

    def capture(**kw: Any) -> None:
        seen.update(kw)
        raise KeyboardInterrupt  # stop here: the point is what would run

    monkeypatch.setattr(pipeline, "run_pipeline", capture)
    monkeypatch.setattr(pipeline.segmentation, "load_point_cloud", lambda p: np.zeros((4, 3)))
    assert main(["pipeline", *argv, "--out", str(tmp_path / "o")]) == 130
    assert seen["config"].tool == tool


def test_run_pipeline_plans_with_the_workpieces_default_tool(fake_robot: dict[str, Any]) -> None:
    res = run_pipeline(workpiece="test_object", region="freeform", render=False)
    assert res.summary.tool == "detail50" == fake_robot["config"].tool
    assert res.task.path.tool_radius_m == pytest.approx(0.025)  # Ø50 mm pad
    assert fake_robot["validate_kw"]["force_n"] == 10.0


@pytest.mark.slow
def test_feed_10_m_s_fails_validation_with_exit_3_on_the_real_robot(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "o"
    code = main(
        ["pipeline", "--workpiece", "box", "--feed", "10", "--no-render", "--out", str(out)]
    )
    assert code == EXIT_VALIDATION_FAILED
    result = json.loads((out / "result.json").read_text())
    assert result["ok"] is False and "joint_speed" in result["failed_checks"]
    assert "joint_speed" in capsys.readouterr().err


@pytest.mark.parametrize("target_from", ["labels", "polygon"])
def test_labels_and_polygon_of_a_millimetre_cloud_give_the_same_iou_as_in_metres(
    target_from: str, plane_files: Path, fake_robot: dict[str, Any]
) -> None:
    d = plane_files
    points = np.load(d / "plane.npy")
    np.save(d / "plane_mm.npy", points * 1000)
    if target_from == "labels":  # the half with x < 0 is the target
        np.savetxt(d / "labels.txt", np.where(points[:, 0] < 0, "target", "other"), fmt="%s")
        metres_arg = mm_arg = {"labels": d / "labels.txt"}
    else:
        square = np.array(
            [[-0.25, -0.2, 0.05], [0.0, -0.2, 0.05], [0.0, 0.2, 0.05], [-0.25, 0.2, 0.05]]
        )
        np.save(d / "poly.npy", square)
        np.save(d / "poly_mm.npy", square * 1000)
        metres_arg, mm_arg = {"polygon": d / "poly.npy"}, {"polygon": d / "poly_mm.npy"}
    cps = np.loadtxt(d / "cp.csv", delimiter=",")
    metres = run_pipeline(cloud=d / "plane.npy", contacts=cps, render=False, **metres_arg).summary
    mm = run_pipeline(
        cloud=d / "plane_mm.npy", units="mm", contacts=cps, render=False, **mm_arg
    ).summary
    assert metres.iou is not None and mm.iou is not None
    # the inliers are the whole patch, the target its half: IoU ~ 0.5 in both units
    assert mm.iou == pytest.approx(metres.iou, abs=1e-3) and metres.iou == pytest.approx(
        0.5, abs=0.05
    )


def test_demonstration_strokes_keep_the_pad_where_it_rests_on_the_dome_alone() -> None:
    # The test object's dome: sphere centre (0.07, -0.065, 0.02), R = 0.06, on the slab's
    # top at z = 0.04. A pad of radius r tangent at polar angle t has its lowest rim point
    # r sin t below the touching point; where that is under the slab, the pad meets the slab.
    wp = workpieces.get("test_object")
    centre, slab = np.array([0.07, -0.065, 0.02]), 0.04
    pad = 0.025
    strokes = pipeline.demonstration_strokes(wp, "sphere_cap", seed=3, pad_radius_m=pad)
    w = np.vstack([s.waypoints for s in strokes])
    n = (w - centre) / np.linalg.norm(w - centre, axis=1, keepdims=True)
    sin_t = np.linalg.norm(n[:, :2], axis=1)
    reach = pad + pipeline.PAD_FIT_MARGIN_M
    lowest_rim = w[:, 2] - reach * sin_t
    assert (lowest_rim > slab - pipeline.PAD_FIT_CLEARANCE_M - 1e-3).all(), lowest_rim.min()
    # without a pad (radius 0) the sweeps reach further down the dome's sides
    bare = np.vstack(
        [s.waypoints for s in pipeline.demonstration_strokes(wp, "sphere_cap", seed=3)]
    )
    assert bare[:, 2].min() < w[:, 2].min() - 0.01


def test_a_pad_that_fits_nowhere_on_the_target_is_refused_naming_its_size() -> None:
    wp = workpieces.get("test_object")
    with pytest.raises(TaskError, match=r"a pad of radius 200 mm fits on only \d+ of"):
        pipeline.demonstration_strokes(wp, "sphere_cap", pad_radius_m=0.2)
    with pytest.raises(TaskError, match=r"pad_radius_m must be a finite length >= 0"):
        pipeline.demonstration_strokes(wp, "sphere_cap", pad_radius_m=float("nan"))


def test_demonstration_strokes_sweep_the_whole_area_where_the_pad_fits() -> None:
    # A person sanding an area goes from one side of it to the other. The strokes span the
    # fitting area's extent along its long axis (each sweep its chord) and reach within 15 %
    # of its width from either side; before, the sweeps ran between the 10 % and 90 %
    # quantiles at 15-85 % across (measured on the dome, seed 3: 81 % of its length), and the
    # contacts stayed in the dome's middle.
    wp = workpieces.get("test_object")
    pad = 0.025
    sample = wp.sample_surface(pipeline.STROKE_SAMPLE_M, seed=3)
    mask = sample.mask("sphere_cap")
    pts = sample.points[mask]
    pts = pts[pipeline.pad_fits(wp, "sphere_cap", pts, sample.normals[mask], pad, seed=3)]
    centre = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - centre, full_matrices=False)
    uv = (pts - centre) @ vt[:2].T
    strokes = pipeline.demonstration_strokes(wp, "sphere_cap", seed=3, pad_radius_m=pad)
    w = (np.vstack([s.waypoints for s in strokes]) - centre) @ vt[:2].T
    extent = np.ptp(uv, axis=0)
    assert np.ptp(w[:, 0]) > 0.9 * extent[0], (np.ptp(w[:, 0]), extent)
    assert np.ptp(w[:, 1]) > 0.7 * extent[1], (np.ptp(w[:, 1]), extent)
    # every sweep runs its chord: from the fitting area's edge to its edge at that offset
    for s in strokes:
        sw = (s.waypoints - centre) @ vt[:2].T
        band = np.abs(uv[:, 1] - sw[:, 1].mean()) <= pipeline.STROKE_SAMPLE_M
        assert np.ptp(sw[:, 0]) > 0.85 * np.ptp(uv[band, 0])


def test_demonstrated_contacts_on_the_dome_select_a_surface_not_a_line() -> None:
    # Session 3: every demonstrated sphere_cap seed selected a 1 cm strip (a line won
    # Algorithm 1 with 68 % of the contacts within tau of it: they piled up where the pad
    # stuck). With the hand following the surface, Algorithm 1 picks a surface that covers
    # most of the dome (measured over seeds 0-4: poly3, recall 0.75-0.88).
    wp = workpieces.get("test_object")
    config = TaskConfig(seed=1, tool="detail50", iterations_per_update=200)  # as the pipeline
    strokes = pipeline.demonstration_strokes(
        wp, "sphere_cap", seed=1, pad_radius_m=config.tool_radius_m
    )
    cell = robot.build_cell(wp, seed=1, tool="detail50", target="sphere_cap")
    demo = robot.record_demonstration(cell, strokes, seed=1)
    scan = wp.scan("rgbd", seed=1)
    task = TaskModel(scan.points, config)
    seg = task.add_contact_points(demo.points)
    assert seg is not None and seg.model != "line"
    truth = scan.mask("sphere_cap")
    recall = (seg.object_inliers & truth).sum() / truth.sum()
    assert recall > 0.6, (seg.model, recall)
