"""Reading users' point clouds and label files, with errors that name the file and the reason.

The one point-cloud file reader of the project: `read_cloud` parses .ply / .pcd (open3d) and
.xyz / .csv / .npy (numpy) and checks the file against itself (empty, truncated, header only,
not PLY); `segmentation.load_point_cloud` delegates to it. The workpieces package sits below
`segmentation` (imports go one way), so this reader lives here.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import open3d as o3d

from workpieces._cloud_headers import point_counts
from workpieces._cloud_text import load_text
from workpieces._geometry import FloatArray
from workpieces.arrays import PointArrayError, as_points
from workpieces.cloud_error import CloudFileError
from workpieces.errors import WorkpieceError

CLOUD_FORMATS: tuple[str, ...] = (".ply", ".pcd", ".xyz", ".csv", ".npy")
LABEL_FORMATS = (".txt", ".csv", ".npy")


def read_cloud(path: str | os.PathLike[str]) -> tuple[FloatArray, FloatArray | None]:
    """Points (N, 3) and, when the file has them, normals (N, 3) as parsed from a cloud file.

    Normals come from PLY / PCD normals, from .npy tables of shape (N, 6) and from text tables
    with columns named nx, ny, nz or exactly six unnamed columns. The points are not checked for
    being finite or non-empty (callers word that themselves); every failure to read is a
    `CloudFileError`.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in CLOUD_FORMATS:
        raise CloudFileError(
            p,
            f"unsupported format {p.suffix!r}; accepted: {', '.join(CLOUD_FORMATS)}",
        )
    if not p.exists():
        raise CloudFileError(p, "file not found")
    if not p.is_file():
        raise CloudFileError(p, "not a regular file")
    try:
        with open(p, "rb") as fh:
            head = fh.read(1)
    except OSError as exc:
        raise CloudFileError(p, str(exc.strerror or exc)) from None
    if not head:
        raise CloudFileError(p, "file is empty")
    if suffix in (".ply", ".pcd"):
        return _load_open3d(p, suffix)
    if suffix == ".npy":
        return _load_npy(p)
    return load_text(p, csv=suffix == ".csv")


def load_cloud(path: str | os.PathLike[str]) -> tuple[FloatArray, FloatArray | None]:
    """Points (N, 3) and, when the file has them, normals (N, 3) from a point-cloud file.

    `read_cloud`, then a check that the file holds at least one point and every point is finite.
    """
    points, normals = read_cloud(path)
    p = Path(path)
    if len(points) == 0:
        raise CloudFileError(p, "the file holds no points")
    try:
        as_points(points)
    except PointArrayError as exc:
        raise CloudFileError(p, str(exc)) from None
    return points, normals


def _load_open3d(p: Path, suffix: str) -> tuple[FloatArray, FloatArray | None]:
    declared, present = point_counts(p, suffix)
    if present is not None and present < declared:
        # open3d pads a truncated PLY / ASCII PCD with zeros instead of failing.
        raise CloudFileError(
            p,
            f"truncated; the header declares {declared} points, the file holds data for {present}",
        )
    if declared == 0:
        raise CloudFileError(p, "the header declares 0 points")
    # open3d reports read failures on stderr and returns an empty cloud; the counts tell.
    level = o3d.utility.get_verbosity_level()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    try:
        cloud = o3d.io.read_point_cloud(
            p, format=suffix[1:], remove_nan_points=False, remove_infinite_points=False
        )
    finally:
        o3d.utility.set_verbosity_level(level)
    points = np.asarray(cloud.points, dtype=float)
    if points.shape[0] == 0:
        raise CloudFileError(
            p, f"truncated or corrupt; the header declares {declared} points, open3d read none"
        )
    if points.shape[0] != declared:
        raise CloudFileError(
            p, f"truncated; the header declares {declared} points, read {points.shape[0]}"
        )
    normals = np.asarray(cloud.normals, dtype=float) if cloud.has_normals() else None
    return np.ascontiguousarray(points), normals


def _load_npy(p: Path) -> tuple[FloatArray, FloatArray | None]:
    try:
        table = np.load(p, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise CloudFileError(
            p, f"not a readable .npy array (truncated or corrupt: {exc})"
        ) from None
    if not isinstance(table, np.ndarray):
        raise CloudFileError(p, "expected one array, got an archive")
    numeric = np.issubdtype(table.dtype, np.number)
    if table.ndim != 2 or table.shape[1] not in (3, 6) or not numeric:
        raise CloudFileError(
            p,
            "expected a numeric table of shape (N, 3) or (N, 6) (x y z [nx ny nz]); "
            f"got {table.shape} of {table.dtype}",
        )
    table = table.astype(float)
    normals = np.ascontiguousarray(table[:, 3:]) if table.shape[1] == 6 else None
    return np.ascontiguousarray(table[:, :3]), normals


def load_labels(path: str | os.PathLike[str]) -> np.ndarray:
    """(N,) label strings from a .txt / .csv (one per line, optional header 'label') or .npy."""
    p = Path(path)
    if p.suffix.lower() not in LABEL_FORMATS:
        raise WorkpieceError(
            f"labels {p}: unsupported format {p.suffix!r}; accepted: {', '.join(LABEL_FORMATS)}"
        )
    if not p.is_file():
        raise WorkpieceError(f"labels {p}: file not found")
    if p.suffix.lower() == ".npy":
        try:
            arr = np.load(p, allow_pickle=False)
        except (ValueError, OSError, EOFError) as exc:
            raise WorkpieceError(f"labels {p}: unreadable or truncated .npy ({exc})") from None
        if arr.ndim != 1:
            raise WorkpieceError(
                f"labels {p}: expected one label per point, shape (N,); got {arr.shape}"
            )
        return arr
    try:
        rows = [row.strip() for row in p.read_text(encoding="utf-8").splitlines()]
    except UnicodeDecodeError as exc:
        raise WorkpieceError(f"labels {p}: not a UTF-8 text file ({exc.reason})") from None
    rows = [r.split(",")[0].strip() for r in rows if r]
    if rows and rows[0].lower() == "label":
        rows = rows[1:]
    return np.asarray(rows, dtype=object)
