"""``surfstudy segment`` on small cloud files and a built-in workpiece."""

from __future__ import annotations

import json

import numpy as np
import pytest

from study.cli import main


@pytest.fixture
def floor_files(tmp_path):
    rng = np.random.default_rng(0)
    floor = np.column_stack([rng.uniform(-0.5, 0.5, (1500, 2)), np.zeros(1500)])
    wall = np.column_stack(
        [np.full(500, 0.6), rng.uniform(-0.5, 0.5, 500), rng.uniform(0.1, 0.6, 500)]
    )
    np.save(tmp_path / "cloud.npy", np.vstack([floor, wall]))
    contacts = np.column_stack([rng.uniform(-0.3, 0.3, (8, 2)), np.zeros(8)])
    np.savetxt(tmp_path / "contacts.csv", contacts, delimiter=",", header="x,y,z", comments="")
    return tmp_path


def test_cloud_file_with_json_and_mask(floor_files, capsys):
    d = floor_files
    code = main(["segment", str(d / "cloud.npy"), "--contacts", str(d / "contacts.csv"), "--tau", "0.005",
                 "--iterations", "20", "--seed", "3", "--json", "--primitives", "line,plane",
                 "--mask", str(d / "mask.npy")])  # fmt: skip
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "plane"
    assert out["points"] == 2000 and out["contact_points"] == 8
    assert out["object_inliers"] == 1500 and out["contact_inliers"] == 8
    assert out["score"] == pytest.approx((1500 / 2000 + 1) / 2)
    assert abs(out["params"]["normal"][2]) == pytest.approx(1.0)
    mask = np.load(d / "mask.npy")
    np.testing.assert_array_equal(mask, np.r_[np.ones(1500, bool), np.zeros(500, bool)])


def test_cloud_file_text_output(floor_files, capsys):
    d = floor_files
    assert (
        main(
            [
                "segment",
                str(d / "cloud.npy"),
                "--contacts",
                str(d / "contacts.csv"),
                "--iterations",
                "5",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "model:" in out and "score (eq. 1):" in out


def test_cloud_without_contacts_is_an_error(floor_files, capsys):
    assert main(["segment", str(floor_files / "cloud.npy")]) == 2
    assert "CLOUD needs --contacts FILE" in capsys.readouterr().err


def test_unknown_primitive_in_cli(floor_files, capsys):
    d = floor_files
    assert (
        main(
            [
                "segment",
                str(d / "cloud.npy"),
                "--contacts",
                str(d / "contacts.csv"),
                "--primitives",
                "plane,cone",
            ]
        )
        == 2
    )
    assert (
        "unknown primitive 'cone'; known: line, plane, sphere, poly2, poly3"
        in capsys.readouterr().err
    )


def test_missing_file_in_cli(tmp_path, capsys):
    assert main(["segment", str(tmp_path / "none.ply"), "--contacts", str(tmp_path / "c.csv")]) == 2
    assert "none.ply: file not found" in capsys.readouterr().err


def test_builtin_workpiece_reports_iou(capsys):
    code = main(["segment", "--workpiece", "box", "--region", "top", "--k", "6", "--iterations", "10",
                 "--seed", "1", "--json", "--primitives", "line,plane"])  # fmt: skip
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["workpiece"] == "box" and out["model"] == "plane"
    assert out["iou"]["top"] > 0.9


# -- units, bounds, options that do not apply, the mask path (issue 7, section 5) -------------


def _cloud_args(d, cloud="cloud.npy", contacts="contacts.csv"):
    return ["segment", str(d / cloud), "--contacts", str(d / contacts), "--iterations", "20"]


def test_a_cloud_in_millimetres_with_units_mm_gives_the_result_in_metres(floor_files, capsys):
    d = floor_files
    np.save(d / "cloud_mm.npy", np.load(d / "cloud.npy") * 1000)
    contacts = np.loadtxt(d / "contacts.csv", delimiter=",", skiprows=1)
    np.savetxt(d / "contacts_mm.csv", contacts * 1000, delimiter=",")
    assert main([*_cloud_args(d), "--seed", "3", "--json"]) == 0
    metres = json.loads(capsys.readouterr().out)
    argv = _cloud_args(d, "cloud_mm.npy", "contacts_mm.csv")
    assert main([*argv, "--seed", "3", "--json", "--units", "mm"]) == 0
    mm = json.loads(capsys.readouterr().out)
    assert mm["units"] == "mm" and mm["model"] == metres["model"] == "plane"
    assert mm["object_inliers"] == metres["object_inliers"] == 1500
    assert mm["params"]["offset"] == pytest.approx(metres["params"]["offset"], abs=1e-9)


def test_a_cloud_in_millimetres_read_as_metres_is_refused_with_the_hint(floor_files, capsys):
    d = floor_files
    np.save(d / "cloud_mm.npy", np.load(d / "cloud.npy") * 1000)
    assert main(_cloud_args(d, "cloud_mm.npy")) == 2
    err = capsys.readouterr().err
    extent = np.ptp(np.load(d / "cloud_mm.npy"), axis=0).max()
    assert f"spans {extent:.4g} m (the largest side of its bounding box" in err
    assert "--units mm" in err


def test_a_tiny_cloud_read_in_millimetres_is_refused_with_the_hint_for_metres(floor_files, capsys):
    assert main([*_cloud_args(floor_files), "--units", "mm"]) == 2
    err = capsys.readouterr().err
    assert "spans 1.1 mm (the largest side of its bounding box, read in millimetres)" in err
    assert "give --units m or --units cm." in err


def test_contacts_far_from_the_cloud_are_refused(floor_files, capsys):
    d = floor_files
    contacts = np.loadtxt(d / "contacts.csv", delimiter=",", skiprows=1)
    np.savetxt(d / "far.csv", contacts + np.array([0, 0, 3.0]), delimiter=",")
    assert main(_cloud_args(d, contacts="far.csv")) == 2
    assert "8 of 8 contact points lie far from the cloud" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--region", "top"], "--region applies to a built-in --workpiece, not to a point cloud"),
        (["--sensor", "hmd", "--k", "3"], "--sensor, --k apply to a built-in --workpiece"),
        (["--iterations", "100001"], "--iterations must be between 1 and 100000; got 100001"),
        (["--tau", "0.2"], "--tau 0.2 m is too large for a cloud 1.1 m across"),
        (["--tool", "belt"], "--tool: unknown tool 'belt'; known tools: orbital125, detail50"),
    ],
)
def test_options_for_a_cloud_are_checked(floor_files, capsys, extra, message):
    assert main([*_cloud_args(floor_files), *extra]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--units", "mm"], "--units applies to a point cloud file CLOUD, not to --workpiece"),
        (["--contacts", "c.csv", "--k", "3"], "it does not apply with --contacts"),
        (["--k", "0"], "--k must be a positive number of contact points; got 0"),
    ],
)
def test_options_for_a_workpiece_are_checked(capsys, extra, message):
    assert main(["segment", "--workpiece", "box", *extra]) == 2
    assert message in capsys.readouterr().err


def test_the_mask_path_actually_written_is_reported(floor_files, capsys):
    d = floor_files
    assert main([*_cloud_args(d), "--mask", str(d / "inliers")]) == 0
    out = capsys.readouterr().out
    assert f"mask written:    {d / 'inliers.npy'}" in out  # np.save appends .npy
    assert np.load(d / "inliers.npy").sum() == 1500


def test_a_mask_in_a_missing_folder_is_refused_before_any_work(floor_files, capsys, monkeypatch):
    import segmentation.cli as cli

    def no_work(*a, **k):
        raise AssertionError("segmented although --mask cannot be written")

    monkeypatch.setattr(cli, "ContactPointSegmenter", no_work)
    d = floor_files
    assert main([*_cloud_args(d), "--mask", str(d / "none" / "m.npy")]) == 2
    assert f"--mask: folder '{d / 'none'}' does not exist" in capsys.readouterr().err
    (d / "dir.npy").mkdir()
    assert main([*_cloud_args(d), "--mask", str(d / "dir.npy")]) == 2
    assert "is a folder; give a file name" in capsys.readouterr().err


def test_the_tool_defaults_to_the_workpieces(capsys):
    code = main(["segment", "--workpiece", "test_object", "--k", "6", "--iterations", "5",
                 "--json", "--primitives", "plane"])  # fmt: skip
    assert code == 0
    assert json.loads(capsys.readouterr().out)["tool"] == "detail50"
