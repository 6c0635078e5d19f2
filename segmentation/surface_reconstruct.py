"""Poisson surface reconstruction of the segmented object points, trimmed to the data.

Screened Poisson (open3d, Kazhdan & Hoppe 2013) fits a watertight implicit surface, so on an
open patch it closes a "balloon" around the data. The mesh is cut back to the data: (1) cut
smoothly where the distance to the nearest input point exceeds a threshold R, (2) eroded back
from that cut so the rim sits about one point spacing past the data (with (1) a morphological
closing: small gaps stay bridged), (3) vertices of low Poisson density (extrapolated) removed,
(4) duplicate, degenerate and non-manifold leftovers and small detached pieces dropped and
the pinholes that leaves filled.

Speed: the octree of depth d resolves cells of scale × extent / 2**d; points closer together
than that add time to normal estimation and orientation, not detail. So by default, when normals
are estimated, a dense cloud (voxels of `VOXEL_CELL_FACTOR` × that cell holding two or more
points on average) is thinned to one point per voxel (the centroid) before normals and Poisson;
the trimming distances (1, 2) are measured against every input point, so the rim follows the
full data. With given normals (the pipeline passes the model's) nothing is thinned: Poisson's own
solve, whose cost is set by the number of cells the surface crosses, not by the number of
points, is then most of the time, and thinning saved at most 1.2x. docs/perf/poisson.md
measures the speed-up and the deviation from the unthinned surface (``downsample=False``).

Resolution: Poisson's solve costs about area / cell², so the cell is the lever. `cell_m` asks
for the finest cell directly (`poisson_grid` picks the least depth reaching it and widens the
cube to hit it exactly); `task_cell_m` is the cell a finishing task needs, set by the sensor
noise and the tool's pad, which does not follow detail much smaller than itself.
docs/perf/poisson.md measures time, deviation from the depth-8 surface and path coverage.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from segmentation.errors import PointCloudError, SegmentationError
from segmentation.surface import SurfaceMesh
from segmentation.surface_boundary import boundary_contours
from segmentation.surface_clip import clip_by_field, rim_distance
from segmentation.surface_normals import oriented_cloud
from workpieces import as_points

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

__all__ = [
    "CELL_MAX_M",
    "CELL_MIN_M",
    "CELL_NOISE_FACTOR",
    "CELL_TOOL_FRACTION",
    "MIN_SURFACE_POINTS",
    "TASK_SUBDIVISIONS",
    "VOXEL_CELL_FACTOR",
    "default_trim_distance",
    "poisson_grid",
    "reconstruct_surface",
    "task_cell_m",
]

MIN_SURFACE_POINTS = 30
"""Fewest points `reconstruct_surface` accepts (normal estimation uses up to 20 neighbours)."""

_TRIM_SPACING_FACTOR = 5.0
_SPACING_QUERIES = 20_000
_THIN_MAX_KEPT = 0.5

VOXEL_CELL_FACTOR = 1.0
"""Thinning voxel edge as a fraction of the finest Poisson cell: one centroid per cell, the
finest detail the octree can hold (docs/perf/poisson.md: 0.24 mm mean deviation from the
unthinned surface on the box top, 2.8x less CPU time at 100k points with estimated normals)."""


def _validate_cloud(points: npt.ArrayLike) -> np.ndarray:
    arr = as_points(points, error=PointCloudError)
    if len(arr) < MIN_SURFACE_POINTS:
        raise PointCloudError(
            f"too few points for a surface: got {len(arr)}, need at least {MIN_SURFACE_POINTS}"
        )
    return arr


def _validate_normals(normals: npt.ArrayLike, n_points: int) -> np.ndarray:
    arr = as_points(normals, "normals", error=PointCloudError)
    if len(arr) != n_points:
        raise PointCloudError(
            f"normals must have the shape of points ({n_points}, 3); got {arr.shape}"
        )
    lengths = np.linalg.norm(arr, axis=1)
    if np.any(lengths < 1e-12):
        raise PointCloudError(
            f"normals must be non-zero; row {int(np.flatnonzero(lengths < 1e-12)[0])} is zero"
        )
    return arr / lengths[:, None]


CELL_NOISE_FACTOR = 2.0
"""The task's Poisson cell is at least this many sensor noise sigmas: finer cells fit noise."""
CELL_TOOL_FRACTION = 0.25
"""... and at least this fraction of the tool's pad radius: a pad does not follow detail much
smaller than itself. A quarter (15.6 mm for the Ø125 mm pad, 6.25 mm for the Ø50 mm pad) solves
in 0.3-0.6 s CPU on the chair seat and the box top at 100k-200k points (an eighth: 0.5-1.3 s,
the box top over 1 s at 200k). With `TASK_SUBDIVISIONS` the vertex crop stays as fine as an
eighth's, so coverage holds (box top 0.976 as at an eighth, chair seat 0.974 against 0.979,
5 seeds; docs/perf/poisson.md); without them a quarter cost the chair 3.6 points."""
TASK_SUBDIVISIONS = 1
"""Midpoint subdivisions of the surface at the task's cell (`TaskModel.surface` with the
automatic cell): a vertex crop removes whole vertices, so a 15.6 mm cell alone makes a crop
edge up to a cell inside the target. One subdivision gives the vertex spacing (and triangle
count) of an eighth-pad solve; two gave the chair +1 point of coverage but the box top twice
the planning time and a collision on one of 3 pipeline seeds (docs/perf/poisson.md)."""
CELL_MIN_M = 0.001
CELL_MAX_M = 0.02
"""Bounds of the task's Poisson cell (metres)."""

_MAX_DEPTH = 14


def task_cell_m(noise_sigma_m: float, tool_radius_m: float) -> float:
    """The finest Poisson cell a finishing task needs (metres).

    ``clip(max(CELL_NOISE_FACTOR × noise, CELL_TOOL_FRACTION × pad radius), CELL_MIN_M,
    CELL_MAX_M)``: detail below the sensor noise is not in the data, detail far below the pad
    is not followed by it; finer cells only cost time (the solve grows with area / cell²).
    """
    for name, value in (("noise_sigma_m", noise_sigma_m), ("tool_radius_m", tool_radius_m)):
        if not (np.isfinite(value) and value >= 0.0):
            raise SegmentationError(f"{name} must be a finite length >= 0 metres; got {value!r}")
    wanted = max(CELL_NOISE_FACTOR * noise_sigma_m, CELL_TOOL_FRACTION * tool_radius_m)
    return float(np.clip(wanted, CELL_MIN_M, CELL_MAX_M))


def poisson_grid(points: npt.ArrayLike, cell_m: float, *, scale: float = 1.1) -> tuple[int, float]:
    """(depth, scale) whose finest Poisson cell is exactly `cell_m` for these points.

    depth = ceil(log2(scale × extent / cell_m)), the least octree depth reaching the cell;
    the cube is then widened (scale >= the given one) so that cube / 2**depth = cell_m. A
    wider cube only adds empty cells, which the adaptive octree does not refine, so the time
    follows the cell size continuously instead of in factors of 4 from one depth to the next.
    """
    pts = _validate_cloud(points)
    if not (np.isfinite(cell_m) and cell_m > 0.0):
        raise SegmentationError(f"cell_m must be a finite length > 0 metres; got {cell_m!r}")
    if not scale >= 1.0:
        raise SegmentationError(f"scale must be >= 1 (cube / data extent); got {scale}")
    extent = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
    if extent <= 0.0:
        raise PointCloudError(f"all {len(pts)} points coincide; a surface needs spread points")
    depth = max(1, int(np.ceil(np.log2(scale * extent / cell_m) - 1e-9)))
    if depth > _MAX_DEPTH:
        raise SegmentationError(
            f"cell_m = {cell_m:.4g} m is too fine for an extent of {extent:.4g} m: it needs "
            f"octree depth {depth}, at most {_MAX_DEPTH} is accepted; use a larger cell"
        )
    return depth, cell_m * 2.0**depth / extent


def _poisson_cell_m(points: np.ndarray, depth: int, scale: float) -> float:
    """Edge length of the finest Poisson octree cell: scale × bounding-cube edge / 2**depth."""
    extent = float(np.max(points.max(axis=0) - points.min(axis=0)))
    return scale * extent / 2.0**depth


def default_trim_distance(points: npt.ArrayLike, *, depth: int = 8, scale: float = 1.1) -> float:
    """The default distance (m) beyond which mesh vertices count as extrapolated.

    ``max(5 × median nearest-neighbour spacing, one finest Poisson cell)``. Five spacings keep
    interior vertices: for area-uniform random samples the chance that a disc of that radius
    around a surface point holds no sample is exp(-25 ln 2) ≈ 3e-8, so trimming does not
    punch holes into the interior; the erosion then pulls the rim back to the data.
    """
    pts = _validate_cloud(points)
    return max(_TRIM_SPACING_FACTOR * _median_spacing(pts), _poisson_cell_m(pts, depth, scale))


def _median_spacing(points: np.ndarray, tree: cKDTree | None = None) -> float:
    """Median distance from a point to its nearest other point (scipy kd-tree).

    Queried for at most `_SPACING_QUERIES` evenly strided points against all of them: the
    median of that sample is within about 1 % of the full median, at a fraction of the cost.
    """
    from scipy.spatial import cKDTree

    tree = cKDTree(points) if tree is None else tree
    stride = max(1, -(-len(points) // _SPACING_QUERIES))
    distance, _ = tree.query(points[::stride], k=2)
    return float(np.median(distance[:, 1]))


def _thin(points: np.ndarray, voxel_m: float) -> np.ndarray:
    """One point per occupied voxel of edge `voxel_m`: the centroid (open3d's voxel grid)."""
    import open3d as o3d

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    return np.asarray(cloud.voxel_down_sample(float(voxel_m)).points)


def _edge_triangle_pairs(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(edge key per half-edge (3T,), owning triangle (3T,)), undirected edge keys."""
    n = int(triangles.max()) + 1
    half = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    key = half.min(axis=1) * n + half.max(axis=1)
    return key, np.tile(np.arange(len(triangles)), 3)


def _small_pieces(triangles: np.ndarray, areas: np.ndarray, fraction: float) -> np.ndarray:
    """(T,) bool: triangles of edge-connected pieces holding less than `fraction` of the area.

    Triangles sharing an edge are connected (as in open3d's `cluster_connected_triangles`),
    found with scipy's connected components over the triangle adjacency.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    key, owner = _edge_triangle_pairs(triangles)
    order = np.argsort(key, kind="stable")
    key, owner = key[order], owner[order]
    same = np.flatnonzero(key[1:] == key[:-1])  # consecutive owners of one edge
    t = len(triangles)
    graph = coo_matrix((np.ones(len(same)), (owner[same], owner[same + 1])), shape=(t, t))
    _, piece = connected_components(graph, directed=False)
    piece_area = np.bincount(piece, weights=areas)
    return np.asarray((piece_area < fraction * piece_area.sum())[piece], dtype=bool)


def _clean(
    vertices: np.ndarray, triangles: np.ndarray, min_component_fraction: float
) -> tuple[np.ndarray, np.ndarray]:
    """Merge coincident vertices, drop degenerate/duplicate triangles, non-manifold edges and
    pieces with less than `min_component_fraction` of the area (open3d's mesh filters; its
    non-manifold filter only when an edge has more than two triangles, the pieces by scipy)."""
    import open3d as o3d

    mesh = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(vertices), o3d.utility.Vector3iVector(triangles.astype(np.int32))
    )
    mesh.remove_duplicated_vertices()
    mesh.remove_degenerate_triangles()
    mesh.remove_duplicated_triangles()
    if len(mesh.triangles):
        key, _ = _edge_triangle_pairs(np.asarray(mesh.triangles, dtype=np.int64))
        if np.unique(key, return_counts=True)[1].max() > 2:
            mesh.remove_non_manifold_edges()
    if len(mesh.triangles) > 0 and min_component_fraction > 0.0:
        tri = np.asarray(mesh.triangles, dtype=np.int64)
        v = np.asarray(mesh.vertices)
        areas = 0.5 * np.linalg.norm(
            np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]]), axis=1
        )
        small: Any = _small_pieces(tri, areas, min_component_fraction)
        mesh.remove_triangles_by_mask(small)
    mesh.remove_unreferenced_vertices()
    return np.asarray(mesh.vertices), np.asarray(mesh.triangles, dtype=np.int64)


def _fill_small_holes(
    vertices: np.ndarray, triangles: np.ndarray, max_perimeter_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Close holes shorter than `max_perimeter_m` with a fan around their centroid.

    Such pinholes are left where open3d drops triangles of the few non-manifold edges Poisson
    produces. A centroid fan only adds new edges, so it cannot make an edge non-manifold;
    the hole loop runs clockwise about the normal, so the fan runs it backwards.
    """
    try:
        contours = boundary_contours(SurfaceMesh.from_arrays(vertices, triangles))
    except SegmentationError:  # closed: nothing to fill
        return vertices, triangles
    new_vertices, new_triangles = [vertices], [triangles]
    count = len(vertices)
    for loop in contours:
        if not loop.is_hole or loop.length_m >= max_perimeter_m:
            continue
        ring = loop.vertex_indices[::-1]  # counter-clockwise about the normal
        new_vertices.append(vertices[ring].mean(axis=0, keepdims=True))
        new_triangles.append(np.column_stack([np.full(len(ring), count), ring, np.roll(ring, -1)]))
        count += 1
    return np.vstack(new_vertices), np.vstack(new_triangles)


def reconstruct_surface(
    points: npt.ArrayLike,
    *,
    normals: npt.ArrayLike | None = None,
    depth: int = 8,
    cell_m: float | None = None,
    density_quantile: float = 0.05,
    orient_towards: npt.ArrayLike | None = None,
    scale: float = 1.1,
    max_distance_m: float | None = None,
    rim_offset_m: float | None = None,
    min_component_fraction: float = 0.02,
    downsample: bool = True,
    subdivisions: int = 0,
) -> SurfaceMesh:
    """Screened Poisson surface of object points, trimmed to where the data is.

    points: (N, 3) metres, world frame (the object inliers of a segmentation), N >= 30.
    normals: (N, 3) outward normals (e.g. from the sensor); estimated when None: PCA over a
        hybrid radius/30-NN neighbourhood, then oriented towards `orient_towards` (a (3,)
        camera position: the right choice for a single scan) or, without it, made consistent
        by minimum-spanning-tree propagation and given a global sign: mean normal up (+z),
        else away from the centroid (`segmentation.surface_normals`). A flipped patch would
        make Poisson bend the surface through the data.
    depth, scale: Poisson octree depth and bounding-cube ratio (open3d's meaning).
    cell_m: the finest Poisson cell (metres); when given it replaces `depth`, which is chosen
        with a widened cube to give exactly this cell (`poisson_grid`; e.g. `task_cell_m`).
    density_quantile: vertices whose Poisson density is below this quantile are removed.
    max_distance_m: the surface is cut where it gets farther than this from every input
        point (smoothly, along the interpolated distance, not vertex by vertex); None means
        `default_trim_distance(points, depth=depth, scale=scale)`. No vertex of the result
        is farther than this from the data.
    rim_offset_m: how far the rim may reach past the outermost points; the cut band is
        eroded back from max_distance_m to this (a morphological closing on the surface:
        gaps in the data narrower than 2 × max_distance_m stay bridged, the rim follows
        the data). None means the median nearest-neighbour spacing of the points.
    min_component_fraction: connected pieces with less than this fraction of the total
        area are removed.
    downsample: when normals are to be estimated, thin a dense cloud to one point per voxel of
        `VOXEL_CELL_FACTOR` × the finest Poisson cell first (only when that keeps at most half
        the points; see the module docstring). False estimates normals and solves on every
        point (the implementation before thinning). Given normals are always used as they are.
    subdivisions: midpoint subdivisions of the result (each halves the edges, 4x triangles; the
        surface stays the same, new vertices lie on its triangles). A vertex crop removes whole
        vertices, so a coarse cell makes a coarse crop edge: subdividing keeps the crop fine
        without a finer (slower) solve (docs/perf/poisson.md).
    """
    import open3d as o3d
    from scipy.spatial import cKDTree

    pts = _validate_cloud(points)
    nrm = None if normals is None else _validate_normals(normals, len(pts))
    if isinstance(depth, bool) or not isinstance(depth, int | np.integer) or not 1 <= depth <= 14:
        raise SegmentationError(f"depth must be an integer in 1..14; got {depth!r}")
    if not 0.0 <= density_quantile < 1.0:
        raise SegmentationError(f"density_quantile must be in [0, 1); got {density_quantile}")
    if not scale >= 1.0:
        raise SegmentationError(f"scale must be >= 1 (cube / data extent); got {scale}")
    if (
        isinstance(subdivisions, bool)
        or not isinstance(subdivisions, int)
        or not 0 <= subdivisions <= 4
    ):
        raise SegmentationError(f"subdivisions must be an integer in 0..4; got {subdivisions!r}")
    if not 0.0 <= min_component_fraction < 1.0:
        raise SegmentationError(
            f"min_component_fraction must be in [0, 1); got {min_component_fraction}"
        )
    camera = None
    if orient_towards is not None:
        camera = np.asarray(orient_towards, dtype=float)
        if camera.shape != (3,) or not np.all(np.isfinite(camera)):
            raise SegmentationError(
                f"orient_towards must be a finite (3,) camera position; got {camera.tolist()}"
            )
    if np.ptp(pts, axis=0).max() <= 0.0:
        raise PointCloudError(f"all {len(pts)} points coincide; a surface needs spread points")
    if cell_m is not None:
        depth, scale = poisson_grid(pts, cell_m, scale=scale)
    tree = cKDTree(pts)
    spacing = _median_spacing(pts, tree)
    cell = _poisson_cell_m(pts, depth, scale)
    if max_distance_m is None:
        max_distance_m = max(_TRIM_SPACING_FACTOR * spacing, cell)
    elif not max_distance_m > 0.0:
        raise SegmentationError(f"max_distance_m must be > 0 metres; got {max_distance_m}")
    if rim_offset_m is None:
        rim_offset_m = min(spacing, max_distance_m)
    elif not 0.0 <= rim_offset_m <= max_distance_m:
        raise SegmentationError(
            f"rim_offset_m must be in [0, max_distance_m = {max_distance_m:.4g}] metres; "
            f"got {rim_offset_m}"
        )

    fit_pts = pts
    if downsample and nrm is None and spacing < VOXEL_CELL_FACTOR * cell:
        thinned = _thin(pts, VOXEL_CELL_FACTOR * cell)
        # Worth it only where voxels hold two or more points on average; thinning a sparse
        # cloud saves little and moves its rim samples inwards.
        if MIN_SURFACE_POINTS <= len(thinned) <= _THIN_MAX_KEPT * len(pts):
            fit_pts = thinned
    cloud = oriented_cloud(fit_pts, nrm, camera)
    mesh, densities = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(
        cloud, depth=int(depth), scale=float(scale), linear_fit=False, n_threads=1
    )
    density = np.asarray(densities)
    if len(density) == 0:
        raise SegmentationError("Poisson reconstruction returned an empty mesh")

    vertices = np.asarray(mesh.vertices)
    triangles = np.asarray(mesh.triangles, dtype=np.int64)
    values = density[:, None]  # carried through the clips to judge density last
    # 1. The balloon past the data: cut where the distance to the nearest input point (all
    #    of them, not the thinned ones) exceeds R.
    #    Capped at 3 R (far beyond any edge crossing R) so the balloon's queries stay cheap.
    nearest, _ = tree.query(vertices, distance_upper_bound=3.0 * max_distance_m)
    nearest = np.minimum(nearest, 3.0 * max_distance_m)
    vertices, triangles, values = clip_by_field(
        vertices, triangles, values, nearest, max_distance_m
    )
    # 2. Erode the band back so the rim sits rim_offset_m past the data (closing).
    erosion = max_distance_m - rim_offset_m
    if len(triangles) and erosion > 0.0:
        # Sampling step of the rim: a quarter of the erosion, but not below 1/64 cell, which
        # bounds the samples by ~100 per rim edge however small the erosion is asked to be.
        step = max(min(erosion, cell) / 4.0, cell / 64.0)
        rim = rim_distance(vertices, triangles, step, 2.0 * (erosion + cell))
        vertices, triangles, values = clip_by_field(vertices, triangles, values, -rim, -erosion)
    # 3. Low density: extrapolated, sample-poor parts (after the erosion, which would
    #    otherwise widen every hole this opens).
    if len(triangles) and density_quantile > 0.0:
        low = values[:, 0] < np.quantile(density, density_quantile)
        triangles = triangles[~np.any(low[triangles], axis=1)]
    if len(triangles):
        vertices, triangles = _clean(vertices, triangles, min_component_fraction)
    if len(triangles):
        # A real gap in the data survives the closing only as a hole containing a disc of
        # radius `erosion`, so holes shorter than half that circle are pinholes: fill them.
        vertices, triangles = _fill_small_holes(
            vertices, triangles, max(np.pi * erosion, 3.0 * cell)
        )
    if len(triangles) == 0:
        raise SegmentationError(
            f"nothing of the Poisson surface is left after trimming at {max_distance_m:.4g} m "
            f"and density quantile {density_quantile}; increase max_distance_m or lower depth"
        )
    if subdivisions:
        fine = o3d.geometry.TriangleMesh(
            o3d.utility.Vector3dVector(vertices),
            o3d.utility.Vector3iVector(triangles.astype(np.int32)),
        ).subdivide_midpoint(subdivisions)
        vertices = np.asarray(fine.vertices)
        triangles = np.asarray(fine.triangles, dtype=np.int64)
    return SurfaceMesh.from_arrays(vertices, triangles)
