"""Point-cloud IO and validation: round trips for every format, and each bad file or array."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from segmentation.errors import PointCloudError, PointCloudFileError, SegmentationError
from segmentation.io import downsample, load_point_cloud, remove_outliers, validate_points
from workpieces.cloud_error import CloudFileError
from workpieces.io import read_cloud


@pytest.fixture
def cloud() -> np.ndarray:
    return np.random.default_rng(7).uniform(-0.5, 0.5, (200, 3))


def _write_o3d(path: Path, pts: np.ndarray, *, ascii: bool) -> None:
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    assert o3d.io.write_point_cloud(str(path), pc, write_ascii=ascii)


@pytest.mark.parametrize("suffix", [".ply", ".pcd"])
@pytest.mark.parametrize("ascii", [True, False])
def test_open3d_formats_round_trip(tmp_path, cloud, suffix, ascii):
    path = tmp_path / f"c{suffix}"
    _write_o3d(path, cloud, ascii=ascii)
    # open3d writes ASCII PLY with 6-7 significant digits
    np.testing.assert_allclose(load_point_cloud(path), cloud, atol=1e-5)


def test_npy_round_trips_exactly(tmp_path, cloud):
    np.save(tmp_path / "c.npy", cloud)
    np.testing.assert_array_equal(load_point_cloud(tmp_path / "c.npy"), cloud)


def test_xyz_uses_first_three_whitespace_columns(tmp_path, cloud):
    extra = np.hstack([cloud, np.ones((len(cloud), 3))])  # e.g. normals after x y z
    np.savetxt(tmp_path / "c.xyz", extra, fmt="%.17g")
    np.testing.assert_array_equal(load_point_cloud(tmp_path / "c.xyz"), cloud)


@pytest.mark.parametrize(
    ("delimiter", "header"),
    [(",", ""), (",", "x,y,z"), (" ", ""), (" ", "x y z"), ("\t", "x\ty\tz")],
)
def test_csv_with_or_without_header_and_any_delimiter(tmp_path, cloud, delimiter, header):
    np.savetxt(
        tmp_path / "c.csv", cloud, fmt="%.17g", delimiter=delimiter, header=header, comments=""
    )
    np.testing.assert_array_equal(load_point_cloud(tmp_path / "c.csv"), cloud)


def test_csv_header_selects_named_columns(tmp_path, cloud):
    table = np.hstack([np.arange(len(cloud))[:, None], cloud[:, [2, 0, 1]]])
    np.savetxt(
        tmp_path / "c.csv", table, fmt="%.17g", delimiter=",", header="id,z,x,y", comments=""
    )
    np.testing.assert_array_equal(load_point_cloud(tmp_path / "c.csv"), cloud)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(PointCloudError, match=r"^point cloud .*nope\.ply: file not found$"):
        load_point_cloud(tmp_path / "nope.ply")


def test_unknown_suffix_lists_accepted(tmp_path):
    (tmp_path / "c.obj").write_text("v 0 0 0\n")
    with pytest.raises(
        PointCloudError,
        match=r"unsupported format '\.obj'; accepted: \.ply, \.pcd, \.xyz, \.csv, \.npy$",
    ):
        load_point_cloud(tmp_path / "c.obj")


@pytest.mark.parametrize(
    ("name", "content"),
    [("nope.ply", None), ("c.obj", b"v 0 0 0\n"), ("e.csv", b""), ("g.ply", b"not a ply\n"),
     ("w.npy", "wrong shape"), ("t.csv", b"x,y,z\n1,2,3\n4,5\n")],
)  # fmt: skip
def test_a_file_error_has_one_wording_and_both_types(tmp_path, name, content):
    """load_point_cloud raises the reader's error unchanged: same message, path and reason,
    catchable as workpieces' CloudFileError and as segmentation's PointCloudError."""
    path = tmp_path / name
    if content == "wrong shape":
        np.save(path, np.zeros((120, 2)))
    elif content is not None:
        path.write_bytes(content)
    with pytest.raises(CloudFileError) as reader:
        read_cloud(path)
    with pytest.raises(PointCloudFileError) as loader:
        load_point_cloud(path)
    assert str(loader.value) == str(reader.value)
    assert (loader.value.path, loader.value.reason) == (reader.value.path, reader.value.reason)
    assert isinstance(loader.value, PointCloudError) and isinstance(loader.value, CloudFileError)


@pytest.mark.parametrize("suffix", [".ply", ".pcd", ".xyz", ".csv", ".npy"])
def test_empty_file_is_reported(tmp_path, suffix):
    (tmp_path / f"e{suffix}").write_bytes(b"")
    with pytest.raises(PointCloudError, match="file is empty"):
        load_point_cloud(tmp_path / f"e{suffix}")


@pytest.mark.parametrize("suffix", [".ply", ".pcd"])
@pytest.mark.parametrize("ascii", [True, False])
def test_truncated_open3d_files_are_reported(tmp_path, cloud, suffix, ascii):
    path = tmp_path / f"c{suffix}"
    _write_o3d(path, cloud, ascii=ascii)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) * 2 // 3])
    with pytest.raises(PointCloudError, match=r"truncated") as err:
        load_point_cloud(path)
    assert "the header declares 200 points" in str(err.value)


def test_truncated_npy_is_reported(tmp_path, cloud):
    np.save(tmp_path / "c.npy", cloud)
    data = (tmp_path / "c.npy").read_bytes()
    (tmp_path / "c.npy").write_bytes(data[:-100])
    with pytest.raises(PointCloudError, match=r"c\.npy: not a readable \.npy array"):
        load_point_cloud(tmp_path / "c.npy")


def test_truncated_csv_names_the_line(tmp_path):
    (tmp_path / "c.csv").write_text("x,y,z\n1,2,3\n4,5,6\n7,8\n")
    with pytest.raises(PointCloudError, match=r"line 4 has 2 column\(s\), need at least 3"):
        load_point_cloud(tmp_path / "c.csv")


def test_non_numeric_text_names_the_line(tmp_path):
    (tmp_path / "c.xyz").write_text("1 2 3\n4 five 6\n")
    with pytest.raises(PointCloudError, match=r"line 2 is not numeric"):
        load_point_cloud(tmp_path / "c.xyz")


def test_garbage_ply_is_not_a_valid_file(tmp_path):
    (tmp_path / "g.ply").write_text("this is not a ply file\n")
    with pytest.raises(PointCloudError, match=r"g\.ply: not a PLY file \("):
        load_point_cloud(tmp_path / "g.ply")


def test_file_with_nan_rows_names_file_and_rows(tmp_path):
    (tmp_path / "n.xyz").write_text("1 2 3\nnan 0 0\n4 5 6\n")
    with pytest.raises(
        PointCloudError,
        match=r"point cloud .*n\.xyz must be finite; got 1 non-finite value \(first at row 1\)",
    ):
        load_point_cloud(tmp_path / "n.xyz")


def test_npy_of_wrong_shape(tmp_path):
    np.save(tmp_path / "w.npy", np.zeros((120, 2)))
    with pytest.raises(
        PointCloudError,
        match=r"w\.npy: expected a numeric table of shape \(N, 3\) or \(N, 6\) .*got \(120, 2\)",
    ):
        load_point_cloud(tmp_path / "w.npy")


def test_validate_points_messages():
    with pytest.raises(PointCloudError, match=r"^points must have shape \(N, 3\); got \(120, 2\)$"):
        validate_points(np.zeros((120, 2)))
    with pytest.raises(
        PointCloudError, match=r"^object_points must have shape \(N, 3\); got \(0,\)$"
    ):
        validate_points([], what="object_points")
    with pytest.raises(PointCloudError, match=r"^points must contain at least 5 points; got 4$"):
        validate_points(np.zeros((4, 3)), min_count=5)
    with pytest.raises(PointCloudError, match=r"got 2 non-finite values \(first at row 0\)$"):
        validate_points([[np.inf, 0, 0], [0, 0, 0], [0, np.nan, 0]])
    with pytest.raises(PointCloudError, match="must be an array of numbers"):
        validate_points([["a", "b", "c"]])


def test_validate_points_returns_float64_copy_semantics():
    out = validate_points(np.arange(9, dtype=np.int32).reshape(3, 3))
    assert out.dtype == np.float64 and out.flags.c_contiguous
    assert issubclass(PointCloudError, SegmentationError) and issubclass(
        SegmentationError, ValueError
    )


def test_downsample_keeps_one_centroid_per_voxel():
    # two tight clusters 1 m apart -> two voxel centroids equal to the cluster means
    rng = np.random.default_rng(0)
    a = rng.uniform(0.1, 0.2, (50, 3))
    b = rng.uniform(1.1, 1.2, (70, 3))
    out = downsample(np.vstack([a, b]), 0.5)
    out = out[np.argsort(out[:, 0])]
    np.testing.assert_allclose(out, [a.mean(0), b.mean(0)], atol=1e-12)


def test_remove_outliers_drops_far_points_and_returns_mask():
    rng = np.random.default_rng(1)
    dense = rng.normal(0, 0.01, (500, 3))
    far = np.array([[1.0, 1.0, 1.0], [-2.0, 0.5, 0.0]])
    pts = np.vstack([dense[:250], far[:1], dense[250:], far[1:]])
    kept, mask = remove_outliers(pts, nb_neighbors=20, std_ratio=2.0)
    assert not mask[250] and not mask[-1]
    np.testing.assert_array_equal(kept, pts[mask])
    assert mask.sum() >= 480


def test_downsample_and_outlier_parameter_errors():
    pts = np.zeros((10, 3))
    with pytest.raises(PointCloudError, match="voxel_m must be a positive length in metres; got 0"):
        downsample(pts, 0)
    with pytest.raises(PointCloudError, match="nb_neighbors must be a positive integer; got 0"):
        remove_outliers(pts, nb_neighbors=0)
    with pytest.raises(PointCloudError, match="std_ratio must be a positive number; got -1"):
        remove_outliers(pts, std_ratio=-1)


def test_neighbour_queries_stay_linear_in_the_cloud_size():
    """A cloud in millimetres or a neighbour count near N must not allocate N² or fail in
    open3d: each is refused with the figure that is wrong."""
    pts = np.random.default_rng(1).uniform(0, 1600.0, (2000, 3))  # a 1.6 m box, in mm
    with pytest.raises(
        PointCloudError,
        match=r"voxel_m = 1e-07 m is too small for a cloud of extent 1600 m .*units",
    ):
        downsample(pts, 1e-7)
    assert len(downsample(pts, 100.0)) <= 17**3  # a sane voxel still works
    with pytest.raises(PointCloudError, match=r"nb_neighbors must be at most 1000 .*got 2000"):
        remove_outliers(pts, nb_neighbors=2000)


def test_binary_garbage_in_a_text_format_is_reported(tmp_path):
    (tmp_path / "b.xyz").write_bytes(bytes(range(256)) * 4)
    with pytest.raises(PointCloudError, match=r"b\.xyz: not a text file"):
        load_point_cloud(tmp_path / "b.xyz")


def test_directory_is_not_a_point_cloud(tmp_path):
    (tmp_path / "d.ply").mkdir()
    with pytest.raises(PointCloudError, match=r"d\.ply: not a regular file"):
        load_point_cloud(tmp_path / "d.ply")


def test_header_only_csv_is_reported(tmp_path):
    (tmp_path / "h.csv").write_text("x,y,z\n")
    with pytest.raises(PointCloudError, match=r"h\.csv: header only, no data rows"):
        load_point_cloud(tmp_path / "h.csv")


def test_ply_declaring_zero_points_is_reported(tmp_path):
    (tmp_path / "z.ply").write_text(
        "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n"
    )
    with pytest.raises(PointCloudError, match=r"z\.ply: the header declares 0 points"):
        load_point_cloud(tmp_path / "z.ply")
