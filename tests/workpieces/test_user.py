"""Users' own workpieces: every cloud and label format round-trips; every bad file is named."""

from __future__ import annotations

import dataclasses

import numpy as np
import open3d as o3d
import pytest

import workpieces
from workpieces import UserWorkpiece, WorkpieceError, from_files


def _noiseless_hmd_scan(name):
    sensor = dataclasses.replace(workpieces.SENSORS["hmd"], noise_sigma_m=0.0)
    scan = workpieces.get(name).scan(sensor, seed=0)
    return scan.points, scan.normals, scan.labels()


@pytest.fixture(scope="module")
def cloud():
    """A labelled noiseless box scan (target, excluded and other points): points, normals, labels."""
    return _noiseless_hmd_scan("box")


@pytest.fixture(scope="module")
def chair_cloud():
    return _noiseless_hmd_scan("chair")


def _write_cloud(path, points, normals=None):
    ext = path.suffix
    if ext in (".ply", ".pcd"):
        pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
        if normals is not None:
            pc.normals = o3d.utility.Vector3dVector(normals)
        assert o3d.io.write_point_cloud(str(path), pc, write_ascii=False)
    elif ext == ".npy":
        np.save(path, points if normals is None else np.hstack([points, normals]))
    else:
        table = points if normals is None else np.hstack([points, normals])
        np.savetxt(
            path,
            table,
            delimiter="," if ext == ".csv" else " ",
            header="x,y,z" if ext == ".csv" else "",
            comments="",
        )


def _write_labels(path, labels):
    if path.suffix == ".npy":
        np.save(path, np.asarray(labels, dtype=str))
    else:
        path.write_text(("label\n" if path.suffix == ".csv" else "") + "\n".join(labels) + "\n")


@pytest.mark.parametrize("cloud_ext", [".ply", ".pcd", ".xyz", ".csv", ".npy"])
@pytest.mark.parametrize("label_ext", [".txt", ".csv", ".npy"])
def test_every_cloud_and_label_format_round_trips(tmp_path, cloud, cloud_ext, label_ext):
    points, normals, labels = cloud
    _write_cloud(tmp_path / f"c{cloud_ext}", points, normals)
    _write_labels(tmp_path / f"l{label_ext}", labels)
    wp = from_files(tmp_path / f"c{cloud_ext}", labels=tmp_path / f"l{label_ext}")
    assert isinstance(wp, UserWorkpiece)
    np.testing.assert_allclose(wp.points, points, atol=1e-12)
    np.testing.assert_allclose(wp.normals, normals, atol=1e-12)
    np.testing.assert_array_equal(wp.point_labels, labels)
    assert wp.excluded == ("excluded",)
    scan = wp.scan()
    np.testing.assert_array_equal(scan.labels(), labels)
    np.testing.assert_array_equal(wp.labels(points), labels)


def test_a_cloud_without_normals_gets_estimated_unit_normals(tmp_path, chair_cloud):
    points, normals, labels = chair_cloud
    _write_cloud(tmp_path / "c.xyz", points)
    wp = from_files(tmp_path / "c.xyz", labels=labels)
    np.testing.assert_allclose(np.linalg.norm(wp.normals, axis=1), 1.0, atol=1e-9)
    seat = labels == "target"
    # On the gently curved seat the PCA normal is close to the true one.
    assert np.median(np.abs(np.einsum("ij,ij->i", wp.normals[seat], normals[seat]))) > 0.99


def test_labels_may_be_given_as_an_array_or_booleans(tmp_path, cloud):
    points, _, labels = cloud
    _write_cloud(tmp_path / "c.npy", points)
    from_list = from_files(tmp_path / "c.npy", labels=list(labels))
    from_bool = from_files(tmp_path / "c.npy", labels=labels == "target")
    np.testing.assert_array_equal(from_list.point_labels, labels)
    np.testing.assert_array_equal(
        from_bool.point_labels, np.where(labels == "target", "target", "other")
    )
    assert from_list.targets == ("target",) and from_list.default_target == "target"


def test_polygon_marks_the_points_over_it_as_target(tmp_path, chair_cloud):
    points, normals, _ = chair_cloud
    _write_cloud(tmp_path / "c.npy", points, normals)
    # The chair's seat_area rectangle, lifted onto the seat.
    poly = np.array(
        [[-0.05, -0.13, 0.21], [0.25, -0.13, 0.23], [0.25, 0.13, 0.23], [-0.05, 0.13, 0.21]]
    )
    wp = from_files(tmp_path / "c.npy", polygon=poly)
    truth = workpieces.get("chair").region_mask(points, "seat_area")
    assert np.mean((wp.point_labels == "target") == truth) > 0.99
    np.save(tmp_path / "poly.npy", poly)
    again = from_files(tmp_path / "c.npy", polygon=tmp_path / "poly.npy")
    np.testing.assert_array_equal(again.point_labels, wp.point_labels)


def test_user_workpiece_offers_contacts_and_masks(cloud):
    points, normals, labels = cloud
    wp = UserWorkpiece("c", points, labels, normals)
    c = wp.sample_contacts("target", 10, seed=0, noise_m=0.0)
    assert wp.region_mask(c, "target").sum() == 9
    np.testing.assert_array_equal(c, wp.sample_contacts("target", 10, seed=0, noise_m=0.0))
    assert wp.smooth_surface("target") == "target"
    scan = wp.scan(outlier_fraction=0.2, seed=1)
    assert scan.is_outlier.mean() == pytest.approx(0.2, abs=1 / len(scan.points))


# ---------------------------------------------------------------- bad input
def test_missing_cloud_file_is_named(tmp_path):
    with pytest.raises(WorkpieceError, match=r"point cloud .*nope.ply: file not found"):
        from_files(tmp_path / "nope.ply", labels=["target"])


def test_unsupported_cloud_format_lists_the_accepted(tmp_path):
    (tmp_path / "c.obj").write_text("v 0 0 0\n")
    with pytest.raises(
        WorkpieceError,
        match=r"c.obj: unsupported format '.obj'; accepted: .ply, .pcd, .xyz, .csv, .npy",
    ):
        from_files(tmp_path / "c.obj", labels=["target"])


@pytest.mark.parametrize("ext", [".ply", ".pcd", ".npy"])
def test_truncated_binary_cloud_is_reported(tmp_path, cloud, ext):
    points, _, labels = cloud
    path = tmp_path / f"c{ext}"
    _write_cloud(path, points)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(WorkpieceError, match=rf"point cloud .*c\{ext}: .*(truncated|no points)"):
        from_files(path, labels=labels)


def test_truncated_text_cloud_is_reported(tmp_path, cloud):
    points, _, labels = cloud
    path = tmp_path / "c.xyz"
    _write_cloud(path, points)
    text = path.read_text()
    row_start = text.index("\n", len(text) // 2) + 1
    path.write_text(text[: text.index(" ", row_start)])  # the last row keeps only its x
    with pytest.raises(WorkpieceError, match=r"point cloud .*c.xyz: unreadable or truncated table"):
        from_files(path, labels=labels)


def test_unreadable_ply_is_reported(tmp_path):
    (tmp_path / "c.ply").write_text("this is not a ply file\n")
    with pytest.raises(WorkpieceError, match=r"c.ply: not a PLY file"):
        from_files(tmp_path / "c.ply", labels=["target"])


def test_cloud_with_a_non_finite_point_is_rejected(tmp_path):
    pts = np.zeros((4, 3))
    pts[2, 1] = np.inf
    np.save(tmp_path / "c.npy", pts)
    with pytest.raises(
        WorkpieceError,
        match=r"c\.npy: points must be finite; got 1 non-finite value \(first at row 2\)$",
    ):
        from_files(tmp_path / "c.npy", labels=["target"] * 4)


def test_cloud_with_two_columns_is_rejected(tmp_path):
    np.save(tmp_path / "c.npy", np.zeros((4, 2)))
    with pytest.raises(
        WorkpieceError,
        match=r"c.npy: expected a numeric table of shape \(N, 3\) or \(N, 6\).*got \(4, 2\)",
    ):
        from_files(tmp_path / "c.npy", labels=["target"] * 4)


def test_label_count_mismatch_is_reported(tmp_path, cloud):
    points, _, labels = cloud
    _write_cloud(tmp_path / "c.npy", points)
    _write_labels(tmp_path / "l.txt", labels[:-1])
    with pytest.raises(
        WorkpieceError,
        match=rf"labels from .*l.txt: {len(points) - 1} labels for {len(points)} points",
    ):
        from_files(tmp_path / "c.npy", labels=tmp_path / "l.txt")


def test_unknown_label_is_reported_with_the_accepted_ones(tmp_path, cloud):
    points, _, labels = cloud
    _write_cloud(tmp_path / "c.npy", points)
    bad = labels.astype(object).copy()
    bad[5] = "sand"
    _write_labels(tmp_path / "l.txt", bad)
    with pytest.raises(
        WorkpieceError, match=r"unknown label 'sand' at point 5; accepted: target, excluded, other"
    ):
        from_files(tmp_path / "c.npy", labels=tmp_path / "l.txt")


def test_missing_label_file_is_named(tmp_path, cloud):
    _write_cloud(tmp_path / "c.npy", cloud[0])
    with pytest.raises(WorkpieceError, match=r"labels .*l.txt: file not found"):
        from_files(tmp_path / "c.npy", labels=tmp_path / "l.txt")


def test_truncated_label_npy_is_reported(tmp_path, cloud):
    _write_cloud(tmp_path / "c.npy", cloud[0])
    np.save(tmp_path / "l.npy", cloud[2].astype(str))
    data = (tmp_path / "l.npy").read_bytes()
    (tmp_path / "l.npy").write_bytes(data[: len(data) // 2])
    with pytest.raises(WorkpieceError, match=r"labels .*l.npy: unreadable or truncated .npy"):
        from_files(tmp_path / "c.npy", labels=tmp_path / "l.npy")


def test_labels_and_polygon_are_exclusive(tmp_path, cloud):
    _write_cloud(tmp_path / "c.npy", cloud[0])
    with pytest.raises(WorkpieceError, match=r"give exactly one of labels= .* or polygon="):
        from_files(tmp_path / "c.npy")
    with pytest.raises(WorkpieceError, match=r"give exactly one of labels= .* or polygon="):
        from_files(tmp_path / "c.npy", labels=cloud[2], polygon=np.eye(3))


def test_collinear_polygon_is_rejected(tmp_path, cloud):
    _write_cloud(tmp_path / "c.npy", cloud[0])
    with pytest.raises(WorkpieceError, match=r"polygon vertices are collinear or coincident"):
        from_files(tmp_path / "c.npy", polygon=[[0, 0, 0], [1, 1, 1], [2, 2, 2]])


def test_self_intersecting_polygon_is_rejected(tmp_path, cloud):
    _write_cloud(tmp_path / "c.npy", cloud[0])
    bowtie = [[0, 0, 0.2], [0.1, 0.1, 0.2], [0.1, 0, 0.2], [0, 0.1, 0.2]]
    with pytest.raises(
        WorkpieceError, match=r"polygon is not a simple polygon \(Self-intersection"
    ):
        from_files(tmp_path / "c.npy", polygon=bowtie)


def test_polygon_missing_the_target_leaves_no_target(tmp_path, cloud):
    _write_cloud(tmp_path / "c.npy", cloud[0])
    far = [[5, 5, 5], [5.1, 5, 5], [5.1, 5.1, 5]]
    with pytest.raises(WorkpieceError, match=r"workpiece 'c': no point is labelled 'target'"):
        from_files(tmp_path / "c.npy", polygon=far)


def test_user_workpiece_cannot_be_rescanned_from_a_viewpoint(cloud):
    wp = UserWorkpiece("c", cloud[0], cloud[2])
    with pytest.raises(WorkpieceError, match=r"workpiece 'c' is a recorded point cloud"):
        wp.scan(viewpoints=workpieces.get("chair").viewpoints)
