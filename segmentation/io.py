"""Point clouds in: file loading, array validation, voxel downsampling, outlier removal.

Every loader returns ``(N, 3)`` float64 metres; every failure is a `PointCloudError` that names
the source (file or argument) and the reason (for an unreadable file, the reader's own error).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import numpy.typing as npt

from segmentation.errors import PointCloudError, PointCloudFileError
from workpieces import as_points
from workpieces.cloud_error import CloudFileError
from workpieces.io import CLOUD_FORMATS, read_cloud

#: file suffixes `load_point_cloud` accepts
FORMATS: tuple[str, ...] = CLOUD_FORMATS

#: open3d's voxel grid indexes voxels by int32 along each axis
_MAX_VOXELS_PER_SIDE = 2**31 - 1
#: statistical outlier removal uses tens of neighbours; the bound keeps its memory linear in N
_MAX_NEIGHBOURS = 1000


def validate_points(
    points: npt.ArrayLike, *, what: str = "points", min_count: int = 1
) -> np.ndarray:
    """Return ``points`` as a C-contiguous ``(N, 3)`` float64 array or raise `PointCloudError`.

    ``what`` names the argument or file in the message; ``min_count`` is the fewest rows
    accepted. The check and its wording are `workpieces.as_points`.
    """
    return as_points(points, what, min_rows=min_count, error=PointCloudError)


def load_point_cloud(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a point cloud file (.ply, .pcd via open3d; .xyz, .csv, .npy via numpy) as (N, 3) metres.

    CSV files may have a header (columns named x, y, z are used; otherwise the first three) and
    may be comma- or whitespace-separated; .xyz files use the first three whitespace columns.
    The file is parsed by `workpieces.io.read_cloud` (normals, if any, are dropped); a file it
    cannot read raises `PointCloudFileError` with the reader's message (a `CloudFileError` and
    a `PointCloudError`), rows that are not finite a `PointCloudError` naming the file.
    """
    try:
        points, _ = read_cloud(path)
    except CloudFileError as exc:
        raise PointCloudFileError(exc.path, exc.reason) from None
    return validate_points(points, what=f"point cloud {Path(path)}", min_count=1)


def downsample(points: npt.ArrayLike, voxel_m: float) -> np.ndarray:
    """Voxel-grid downsampling (open3d): one point, the centroid, per occupied cube of ``voxel_m``."""
    import open3d as o3d

    pts = validate_points(points, what="points")
    if not (np.isfinite(voxel_m) and voxel_m > 0):
        raise PointCloudError(f"voxel_m must be a positive length in metres; got {voxel_m}")
    extent = float(np.ptp(pts, axis=0).max())
    if extent / voxel_m >= _MAX_VOXELS_PER_SIDE:
        raise PointCloudError(
            f"voxel_m = {voxel_m!r} m is too small for a cloud of extent {extent:.4g} m "
            f"(more than {_MAX_VOXELS_PER_SIDE} voxels along its longest side); "
            "voxel_m is a length in metres: check the units of voxel_m and of the cloud"
        )
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    return np.asarray(cloud.voxel_down_sample(float(voxel_m)).points, dtype=float)


def remove_outliers(
    points: npt.ArrayLike, nb_neighbors: int = 20, std_ratio: float = 2.0
) -> tuple[np.ndarray, np.ndarray]:
    """Statistical outlier removal (open3d): drop points whose mean distance to their
    ``nb_neighbors`` nearest neighbours exceeds the global mean by ``std_ratio`` deviations.

    Returns ``(kept points (M, 3), mask (N,) bool)`` with ``kept == points[mask]``.
    """
    import open3d as o3d

    pts = validate_points(points, what="points")
    if int(nb_neighbors) != nb_neighbors or nb_neighbors < 1:
        raise PointCloudError(f"nb_neighbors must be a positive integer; got {nb_neighbors}")
    if nb_neighbors > _MAX_NEIGHBOURS:  # the query holds N x nb_neighbors distances
        raise PointCloudError(
            f"nb_neighbors must be at most {_MAX_NEIGHBOURS} (the neighbour query holds "
            f"points x nb_neighbors distances); got {nb_neighbors}"
        )
    if not (np.isfinite(std_ratio) and std_ratio > 0):
        raise PointCloudError(f"std_ratio must be a positive number; got {std_ratio}")
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    _, index = cloud.remove_statistical_outlier(int(nb_neighbors), float(std_ratio))
    mask = np.zeros(pts.shape[0], dtype=bool)
    mask[np.asarray(index, dtype=np.intp)] = True
    return pts[mask], mask
