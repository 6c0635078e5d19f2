"""Users' own workpieces: a point cloud file plus per-point labels or a polygon on the object."""

from __future__ import annotations

import os
from collections.abc import Sequence
from functools import cached_property
from pathlib import Path

import numpy as np
import open3d as o3d
import shapely
from scipy.interpolate import RegularGridInterpolator
from scipy.ndimage import distance_transform_edt
from scipy.spatial import cKDTree

from workpieces._geometry import FloatArray
from workpieces.arrays import as_points
from workpieces.errors import WorkpieceError, unknown_name
from workpieces.io import load_cloud, load_labels
from workpieces.parts import HeightFieldPart
from workpieces.regions import LABELS, Region, SurfaceSample
from workpieces.seeding import Seed, as_rng
from workpieces.sensors import (
    Scan,
    SensorProfile,
    Viewpoint,
    check_outlier_fraction,
    resolve_sensor,
)
from workpieces.tools import DEFAULT_TOOL
from workpieces.workpiece import contacts_from_pool

# What a loaded cloud is said to come from: an unknown sensor, no added noise.
FILE_SENSOR = SensorProfile("file", 2, 2, 60.0, 0.0)


class UserWorkpiece:
    """A labelled point cloud offering the Workpiece queries that make sense without geometry.

    points (N, 3), normals (N, 3) (from the file, else estimated with open3d and oriented
    towards +z), point_labels (N,) "target" | "excluded" | "other". Regions: "target" and, when
    any point is so labelled, "excluded". Queries on arbitrary points use the label of the
    nearest loaded point within tol_m.

    For the robot cell and coverage measurement the cloud also stands as a solid: the
    height field it makes seen from above (`collision_part`, see there), so `parts`, `mesh`,
    `sample_surface` and `region_area_m2` work as for a built-in workpiece. Like every
    workpiece the cloud must be in the world frame: metres, +z up, table top at z = 0.
    """

    #: grid spacing of the height field made from the cloud (metres)
    HEIGHT_FIELD_RESOLUTION_M = 0.005

    def __init__(
        self,
        name: str,
        points: FloatArray,
        point_labels: np.ndarray,
        normals: FloatArray | None = None,
    ) -> None:
        self.name = name
        self.points = as_points(points, f"points of {name!r}", error=WorkpieceError)
        self.point_labels = np.asarray(point_labels).astype("<U8")
        if not np.any(self.point_labels == "target"):
            raise WorkpieceError(f"workpiece {name!r}: no point is labelled 'target'")
        self.normals = (
            _estimate_normals(self.points) if normals is None else np.asarray(normals, dtype=float)
        )
        lo, hi = self.bounds()
        self.size_m = tuple(float(s) for s in hi - lo)
        self.regions = {
            "target": Region("target", "target", f"points labelled target in {name}", "target")
        }
        if np.any(self.point_labels == "excluded"):
            self.regions["excluded"] = Region(
                "excluded", "excluded", f"points labelled excluded in {name}", "excluded"
            )
        self.targets = ("target",)
        self.excluded = tuple(n for n in self.regions if n == "excluded")
        self.default_target = "target"
        self.default_tool = DEFAULT_TOOL
        self._tree = cKDTree(self.points)

    def __repr__(self) -> str:
        counts = {lab: int(np.sum(self.point_labels == lab)) for lab in LABELS}
        return f"UserWorkpiece({self.name!r}, points={len(self.points)}, labels={counts})"

    def bounds(self) -> tuple[FloatArray, FloatArray]:
        return self.points.min(axis=0), self.points.max(axis=0)

    @cached_property
    def collision_part(self) -> HeightFieldPart:
        """The cloud seen from above as a solid height field over its x/y bounding box.

        Each grid cell's top is the mean z of the points that fall in it; empty cells take
        the height of the nearest filled cell (scipy's Euclidean distance transform); the
        top is bilinear between cell centres. The solid reaches down to the table (z = 0) or
        1 cm below the lowest point, whichever is lower. Undercuts cannot be represented: a
        height field is what a sensor looking down sees, which is all MuJoCo needs to press
        a sanding pad onto the top.
        """
        res = self.HEIGHT_FIELD_RESOLUTION_M
        lo, hi = self.bounds()
        nx = max(2, int(np.ceil((hi[0] - lo[0]) / res)) + 1)
        ny = max(2, int(np.ceil((hi[1] - lo[1]) / res)) + 1)
        ix = np.clip(np.round((self.points[:, 0] - lo[0]) / res).astype(int), 0, nx - 1)
        iy = np.clip(np.round((self.points[:, 1] - lo[1]) / res).astype(int), 0, ny - 1)
        flat = iy * nx + ix
        total = np.bincount(flat, weights=self.points[:, 2], minlength=nx * ny)
        count = np.bincount(flat, minlength=nx * ny)
        filled = (count > 0).reshape(ny, nx)
        z = np.divide(total, np.maximum(count, 1)).reshape(ny, nx)
        _, (jy, jx) = distance_transform_edt(~filled, return_indices=True)
        z = z[jy, jx]
        xs = lo[0] + res * np.arange(nx)
        ys = lo[1] + res * np.arange(ny)
        interp = RegularGridInterpolator((ys, xs), z, bounds_error=False, fill_value=None)

        def height(x: FloatArray, y: FloatArray) -> FloatArray:
            x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
            q = np.column_stack([y.ravel(), x.ravel()])
            return np.asarray(interp(q), dtype=float).reshape(x.shape)

        size = (res * (nx - 1), res * (ny - 1))
        return HeightFieldPart(
            name=f"{self.name}_height_field",
            center_xy=(lo[0] + 0.5 * size[0], lo[1] + 0.5 * size[1]),
            size_xy=size,
            base_z=min(0.0, float(z.min()) - 0.01),
            height=height,
            resolution_m=res,
        )

    @property
    def parts(self) -> tuple[HeightFieldPart]:
        return (self.collision_part,)

    def mesh(self) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """Triangle surface of `collision_part`: vertices, triangles, part index (all 0)."""
        v, t = self.collision_part.mesh()
        return v, t, np.zeros(len(t), dtype=np.int64)

    def sample_surface(
        self, spacing_m: float, *, seed: Seed, surfaces_only: bool = True
    ) -> SurfaceSample:
        """Area-uniform samples of the top of `collision_part`, about one per spacing_m².

        Regions per sample: the label of the nearest loaded point within 2 x the height-field
        resolution (else none). The sides of the solid are not part of a recorded cloud and are
        not sampled (so `surfaces_only` changes nothing here).
        """
        if not (np.isfinite(spacing_m) and spacing_m > 0):
            raise WorkpieceError(f"spacing_m must be a positive number; got {spacing_m}")
        part = self.collision_part
        area = part.face_area("top")
        n = round(area / spacing_m**2)
        if n == 0:
            raise WorkpieceError(
                f"spacing_m = {spacing_m} is too coarse for workpiece {self.name!r}"
            )
        pts = part.sample_face("top", n, as_rng(seed, error=WorkpieceError))
        nrm = part.face_normals("top", pts)
        lab = self._nearest_labels(pts, 2 * self.HEIGHT_FIELD_RESOLUTION_M)
        masks = {name: lab == name for name in self.regions}
        region = np.where(lab == "other", "", lab).astype(object)
        return SurfaceSample(pts, nrm, region, area / n, masks, self._kinds())

    def region_area_m2(self, region: str) -> float:
        """Area of `region` on `collision_part`'s top, from 2 mm samples (a few % accurate)."""
        self.region(region)
        sample = self.sample_surface(0.002, seed=0)
        return float(sample.mask(region).sum() * sample.area_per_point_m2)

    def region(self, name: str) -> Region:
        if name not in self.regions:
            raise unknown_name("region", name, self.regions, where=f"workpiece {self.name!r}")
        return self.regions[name]

    def smooth_surface(self, region: str) -> str:
        return self.region(region).surface

    def _masks(self) -> dict[str, np.ndarray]:
        return {n: self.point_labels == n for n in self.regions}

    def _kinds(self) -> dict[str, str]:
        return {n: r.kind for n, r in self.regions.items()}

    def _nearest_labels(self, points: object, tol_m: float) -> np.ndarray:
        pts = as_points(points, error=WorkpieceError)
        if not tol_m > 0.0:
            raise WorkpieceError(f"tol_m must be a positive number; got {tol_m}")
        d, idx = self._tree.query(pts)
        return np.where(d <= tol_m, self.point_labels[idx], "other")

    def region_mask(self, points: object, region: str, *, tol_m: float = 0.004) -> np.ndarray:
        """(N,) bool: the nearest loaded point lies within tol_m and is labelled `region`."""
        self.region(region)
        return self._nearest_labels(points, tol_m) == region

    def labels(
        self, points: object, target: str | None = None, *, tol_m: float = 0.004
    ) -> np.ndarray:
        """(N,) label of the nearest loaded point within tol_m, else "other"."""
        if target not in (None, "target"):
            raise unknown_name(
                "target region", target, self.targets, where=f"workpiece {self.name!r}"
            )
        return self._nearest_labels(points, tol_m).astype("<U8")

    def scan(
        self,
        sensor: str | SensorProfile | None = None,
        *,
        viewpoints: Viewpoint | Sequence[Viewpoint] | None = None,
        seed: Seed = 0,
        outlier_fraction: float | None = None,
    ) -> Scan:
        """The loaded cloud as a Scan (a recorded cloud cannot be re-taken from another pose).

        `sensor` only names the profile recorded in the result; with outlier_fraction > 0,
        seeded uniform outliers in the bounding box are added.
        """
        if viewpoints is not None:
            raise WorkpieceError(
                f"workpiece {self.name!r} is a recorded point cloud; it cannot be scanned from other viewpoints"
            )
        profile = FILE_SENSOR if sensor is None else resolve_sensor(sensor)
        frac = check_outlier_fraction(outlier_fraction or 0.0, "scan")
        rng = as_rng(seed, error=WorkpieceError)
        n = len(self.points)
        n_out = round(frac * n / (1.0 - frac))
        lo, hi = self.bounds()
        out_nrm = rng.normal(size=(n_out, 3))
        out_nrm /= np.linalg.norm(out_nrm, axis=1, keepdims=True)
        region = np.where(self.point_labels == "other", "", self.point_labels).astype(object)
        pad = np.zeros(n_out, dtype=bool)
        return Scan(
            points=np.concatenate([self.points, rng.uniform(lo, hi, (n_out, 3))]),
            normals=np.concatenate([self.normals, out_nrm]),
            region=np.concatenate([region, np.full(n_out, "", dtype=object)]),
            sensor=profile,
            masks={k: np.concatenate([m, pad]) for k, m in self._masks().items()},
            kinds=self._kinds(),
            is_outlier=np.concatenate([np.zeros(n, dtype=bool), ~pad]),
            view=np.concatenate([np.zeros(n, dtype=np.int64), np.full(n_out, -1, dtype=np.int64)]),
            default_target="target",
        )

    def sample_contacts(
        self,
        region: str,
        k: int,
        *,
        seed: Seed,
        outside_fraction: float = 0.1,
        noise_m: float = 0.002,
    ) -> FloatArray:
        """k person-like contact points on `region` (see Workpiece.sample_contacts)."""
        mask = self._masks()[self.region(region).name]
        return contacts_from_pool(
            self.points,
            mask,
            region,
            k,
            seed=seed,
            outside_fraction=outside_fraction,
            noise_m=noise_m,
        )


def _estimate_normals(points: FloatArray) -> FloatArray:
    """Unit normals by local PCA (open3d, 30 neighbours), oriented towards +z."""
    # open3d needs a writeable array; callers may pass read-only views (e.g. a segmenter's OP)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.array(points, dtype=float)))
    pc.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(30))
    pc.orient_normals_to_align_with_direction(np.array([0.0, 0.0, 1.0]))
    return np.asarray(pc.normals, dtype=float)


def _check_labels(raw: object, n: int, source: str) -> np.ndarray:
    arr = np.asarray(raw)
    if arr.ndim != 1:
        raise WorkpieceError(
            f"labels from {source}: expected one label per point, shape (N,); got {arr.shape}"
        )
    if arr.dtype == bool:
        arr = np.where(arr, "target", "other")
    if len(arr) != n:
        raise WorkpieceError(
            f"labels from {source}: {len(arr)} labels for {n} points; need one per point"
        )
    text = np.char.strip(arr.astype(str)) if len(arr) else arr.astype(str)
    bad = ~np.isin(text, LABELS)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise WorkpieceError(
            f"labels from {source}: unknown label {str(text[i])!r} at point {i}; accepted: {', '.join(LABELS)}"
        )
    return text.astype("<U8")


def polygon_labels(
    points: FloatArray, polygon: object, *, height_tol_m: float = 0.05
) -> np.ndarray:
    """(N,) labels: "target" where a point projects into the polygon, else "other".

    polygon: vertices (P, 3), P >= 3, in order around a region on the object. Points are
    projected onto the polygon's best-fit plane (least squares, SVD); a point is target when
    its projection falls inside the polygon (shapely) and it lies within height_tol_m of the
    plane.
    """
    v = as_points(polygon, "polygon", min_rows=3, error=WorkpieceError)
    if not height_tol_m > 0.0:
        raise WorkpieceError(f"height_tol_m must be > 0; got {height_tol_m}")
    centroid = v.mean(axis=0)
    _, s, vt = np.linalg.svd(v - centroid)
    if s[1] <= 1e-9 * max(s[0], 1e-12):
        raise WorkpieceError("polygon vertices are collinear or coincident; they span no area")
    axes, normal = vt[:2], vt[2]
    poly = shapely.Polygon((v - centroid) @ axes.T)
    if not poly.is_valid or poly.area <= 0.0:
        raise WorkpieceError(f"polygon is not a simple polygon ({shapely.is_valid_reason(poly)})")
    rel = points - centroid
    uv = rel @ axes.T
    inside = shapely.contains_xy(poly, uv[:, 0], uv[:, 1]) & (np.abs(rel @ normal) <= height_tol_m)
    return np.where(inside, "target", "other").astype("<U8")


def from_files(
    cloud_path: str | os.PathLike[str],
    *,
    labels: str | os.PathLike[str] | Sequence[str] | np.ndarray | None = None,
    polygon: str | os.PathLike[str] | FloatArray | None = None,
    height_tol_m: float = 0.05,
) -> UserWorkpiece:
    """A user's workpiece from a point cloud (.ply .pcd .xyz .csv .npy) and its target.

    The target is given either by `labels` (a .txt / .csv / .npy file or an array with one of
    "target" | "excluded" | "other" per point, or booleans meaning target) or by `polygon`
    (vertices (P, 3) on the object, or a .npy / .csv / .xyz file of them; see polygon_labels).
    """
    points, normals = load_cloud(cloud_path)
    if (labels is None) == (polygon is None):
        raise WorkpieceError(
            f"from_files({str(cloud_path)!r}): give exactly one of labels= (per-point labels) "
            "or polygon= (vertices on the object)"
        )
    if labels is not None:
        if isinstance(labels, str | os.PathLike):
            point_labels = _check_labels(load_labels(labels), len(points), str(labels))
        else:
            point_labels = _check_labels(labels, len(points), "the given array")
    else:
        if isinstance(polygon, str | os.PathLike):
            polygon = load_cloud(polygon)[0]
        point_labels = polygon_labels(points, polygon, height_tol_m=height_tol_m)
    return UserWorkpiece(Path(cloud_path).stem, points, point_labels, normals)
