"""Keep-out points: what stands proud of the surface next to the region the pad must not touch.

A flat sanding pad cannot pass over something standing proud of the surface (the box's corner
protectors stand 2 cm above its top): such points are keep-out points for `raster_path`.

Under sensor noise a single point's height says little (a HoloLens-class map has 1 cm noise,
half the protectors' height), so "proud" is judged on a local robust average: the median
height of the points around each point against a smoothed reference of the surface, with a
hysteresis rule for the obstacle's edge (see `find_obstacles`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from planning.errors import PlanningError
from planning.frame import fit_plane_frame
from workpieces import as_points

__all__ = [
    "OBSTACLE_MAX_HEIGHT_M",
    "OBSTACLE_NEIGHBOURS",
    "OBSTACLE_NOISE_SCALES",
    "OBSTACLE_RADIUS_M",
    "find_obstacle_parts",
    "find_obstacles",
    "own_surface",
]

#: Points higher than this above the surface are out of the pad's way (metres).
OBSTACLE_MAX_HEIGHT_M = 0.3
#: An obstacle point's neighbourhood holds at least this many points (itself included) ...
OBSTACLE_NEIGHBOURS = 4
#: ... within this distance (metres), or more (see `find_obstacles`).
OBSTACLE_RADIUS_M = 0.02
#: The neighbourhood radius is at least this many noise sigmas.
OBSTACLE_NOISE_SCALES = 3.0
#: The neighbourhood radius is at least this many median point spacings of the cloud.
OBSTACLE_SPACINGS = 2.5
#: The points checked lie within tool radius plus this margin of the surface (metres).
OBSTACLE_MARGIN_M = 0.02
#: The reference planes are fitted to at most this many surface vertices.
_PLANE_VERTICES = 3000
#: The mesh itself is a reference too when the noise is at most this fraction of the lowest
#: height that counts.
MESH_TRUST_FRACTION = 0.25
#: The median height is taken over this many nearest points: its noise is then about a
#: quarter of a single point's (1.25 sigma / sqrt(24)).
OBSTACLE_VOTES = 32
#: ... within this many neighbourhood radii (a sparse cloud spreads the votes wider).
OBSTACLE_VOTE_RADII = 3.0


def _median_heights(
    tree: cKDTree, pts: NDArray[np.float64], h: NDArray[np.float64], at: NDArray[np.intp], r: float
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """Median of `h` over the OBSTACLE_VOTES points of `tree` nearest to each ``pts[at]``
    (itself included) that lie within `r` of it, how many those are, and the distance of the
    farthest of them."""
    k = min(OBSTACLE_VOTES, tree.n)
    d, nb = tree.query(pts[at], k=k, distance_upper_bound=r)
    d, nb = d.reshape(len(at), k), nb.reshape(len(at), k)
    found = np.isfinite(d)
    votes = np.where(found, h[np.minimum(nb, len(h) - 1)], np.nan)
    spread = np.max(np.where(found, d, 0.0), axis=1)
    return np.nanmedian(votes, axis=1), found.sum(axis=1), spread


def _boundary_vertices(triangles: NDArray[np.int64], n_vertices: int) -> NDArray[np.bool_]:
    """(V,) which vertices lie on a boundary edge (an edge of one triangle only)."""
    edges = np.sort(triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    uniq, counts = np.unique(edges, axis=0, return_counts=True)
    rim = np.zeros(n_vertices, dtype=bool)
    rim[uniq[counts == 1].ravel()] = True
    return rim


def _features(uv: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 3) rows (1, u, v): a plane w = c . (1, u, v)."""
    return np.c_[np.ones(len(uv)), uv]


def _reference_fits(
    uvw: NDArray[np.float64],
    triangles: NDArray[np.int64],
    rim_m: float,
    radius: float,
) -> tuple[NDArray[np.float64], float, NDArray[np.float64]]:
    """What heights are measured against, in the region's plane frame (u, v, w): reference
    vertices (R, 2) divided by the returned scale and, per reference vertex, the coefficients
    (R, 3) of the plane w(u, v) fitted to the reference vertices within `radius` of it.

    Reference vertices lie at least `rim_m` from the surface's rim (all vertices when none
    does): a Poisson surface of a noisy scan curls down at a crop's rim and at the workpiece's
    edge, and is wavy; a height measured against the mesh there would make the level top
    beyond the rim look proud. The fits smooth the waves out."""
    rim = _boundary_vertices(triangles, len(uvw))
    ref = uvw
    if rim.any():
        d, _ = cKDTree(uvw[rim]).query(uvw, distance_upper_bound=rim_m)
        if np.any(~np.isfinite(d)):
            ref = uvw[~np.isfinite(d)]
    # Fitted at a subsample (each fit spans many vertices, and the neighbour lists would grow
    # with V times that).
    ref = ref[:: int(np.ceil(len(ref) / _PLANE_VERTICES))]
    tree = cKDTree(ref[:, :2])
    adj = tree.sparse_distance_matrix(tree, radius, output_type="coo_matrix").tocsr()
    adj.data[:] = 1.0
    adj.setdiag(1.0)
    scale = max(float(np.ptp(ref[:, :2], axis=0).max()), 1e-9)
    phi = _features(ref[:, :2] / scale)
    gram = (adj @ (phi[:, :, None] * phi[:, None, :]).reshape(-1, 9)).reshape(-1, 3, 3)
    rhs = adj @ (phi * ref[:, 2:3])
    coef = np.linalg.solve(gram + 1e-9 * np.eye(3)[None], rhs[:, :, None])[:, :, 0]
    return ref[:, :2] / scale, scale, coef


def find_obstacles(
    object_points: ArrayLike,
    surface: Any,
    *,
    tool_radius: float,
    min_height_m: float,
    noise_m: float = 0.0,
    ignore: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Keep-out points: the object points that stand proud of `surface` next to it and the
    surface's rim next to them, (P, 3) (`find_obstacle_parts`, stacked)."""
    proud, rim = find_obstacle_parts(
        object_points,
        surface,
        tool_radius=tool_radius,
        min_height_m=min_height_m,
        noise_m=noise_m,
        ignore=ignore,
    )
    return np.vstack([proud, rim])


def find_obstacle_parts(
    object_points: ArrayLike,
    surface: Any,
    *,
    tool_radius: float,
    min_height_m: float,
    noise_m: float = 0.0,
    ignore: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Keep-out points, in two parts: the object points that stand proud of `surface` next to
    it (P, 3), and the surface's rim vertices next to them (R, 3) (apart, so a planner can
    drop the rim beside a wall, whose robust edge it knows: `planning.walls`).

    The rule, for the points within tool_radius + 2 cm of a surface vertex:

    - **Height** above a reference: the plane fitted to the surface vertices within 2
      tool_radius of the reference vertex nearest to the point, measured along the region's
      normal; reference vertices lie at least rho from the surface's rim (a Poisson surface
      of a noisy scan is wavy and curls at the rim). When the noise is at most a quarter of
      `min_height_m` the surface is precise enough to be a reference itself: then the height
      is also at most the distance above the closest surface point, along its normal and
      along the region's normal, so a surface that curves on beyond the crop (the chair's
      seat) does not count, nor the floor below the rim of a dome.
    - **Votes**: the median height of the 32 nearest points (within 3 rho; at least 4),
      rho being the largest of 2 cm, 3 `noise_m` and 2.5 median point spacings of the cloud.
      A 1 cm-noise plane's median stays within a few millimetres of zero, a block's near
      its height.
    - **Hysteresis**: a point whose median and own height reach `min_height_m` (at most
      0.3 m) is a core point; a point within rho of a core point whose median and own height
      reach half of it is an edge point (where about half of the votes are the block's).
    - **Rim**: the votes blur the block's edge by about their reach, so its corner next to
      the surface may go unfound; the surface's rim vertices within the median vote reach of
      the points found are kept out too (next to an obstacle the crop's rim is where it
      begins).

    Isolated noise points never count, however high, and a 2 cm block under 1 cm Gaussian
    noise is found without the plane around it. The planner keeps the pad a margin from these
    points (`raster_path(keep_out_margin_m=...)`), which should grow with the noise.

    Args:
        object_points: (N, 3) the environment cloud, metres.
        surface: the edited surface: ``.vertices`` (V, 3), ``.triangles`` (T, 3) and
            ``project(points) -> (points, normals)`` (a `segmentation.SurfaceMesh`).
        tool_radius: pad radius, metres.
        min_height_m: lowest median height above the surface that counts (the lowest obstacle
            the pad must avoid; above the noise of a median, not of a single point).
        noise_m: standard deviation of the sensor's noise on a point, metres (0: unknown,
            rho then follows the point spacing alone).
        ignore: optional (N,) bool mask of points never to count (the surface's own inliers).
    """
    pts_all = as_points(object_points, "object_points", error=PlanningError)
    if getattr(surface, "vertices", None) is None:
        raise PlanningError("surface must have vertices (V, 3) (a segmentation.SurfaceMesh)")
    vertices = as_points(surface.vertices, "surface.vertices", error=PlanningError)
    triangles = np.asarray(getattr(surface, "triangles", np.empty((0, 3))), dtype=np.int64)
    if triangles.ndim != 2 or triangles.shape[1] != 3 or len(triangles) == 0:
        raise PlanningError("surface must have triangles (T, 3) (a segmentation.SurfaceMesh)")
    if not callable(getattr(surface, "project", None)):
        raise PlanningError("surface must have project(points) -> (points, normals)")
    if not (np.isfinite(tool_radius) and tool_radius > 0):
        raise PlanningError(f"tool_radius must be > 0 m; got {tool_radius!r}")
    if not (np.isfinite(min_height_m) and 0 < min_height_m < OBSTACLE_MAX_HEIGHT_M):
        raise PlanningError(
            f"min_height_m must be in (0, {OBSTACLE_MAX_HEIGHT_M}) m; got {min_height_m!r}"
        )
    if not (np.isfinite(noise_m) and 0 <= noise_m < min_height_m * 10):
        raise PlanningError(
            f"noise_m must be >= 0 m and below 10 x min_height_m = {min_height_m * 10:.4g} m; "
            f"got {noise_m!r}"
        )
    skip = np.zeros(len(pts_all), dtype=bool)
    if ignore is not None:
        skip = np.asarray(ignore, dtype=bool)
        if skip.shape != (len(pts_all),):
            raise PlanningError(
                f"ignore must be a bool mask of shape ({len(pts_all)},); got {skip.shape}"
            )
    # The neighbourhood radius grows with the noise and the cloud's spacing (a sparse HMD map
    # has ~1.75 cm between points): at least 2 cm, 3 sigma, 2.5 median point spacings.
    sample = pts_all[:: max(1, len(pts_all) // 1000)]
    d, _ = cKDTree(pts_all).query(sample, k=2)
    rho = max(
        OBSTACLE_RADIUS_M,
        OBSTACLE_NOISE_SCALES * float(noise_m),
        OBSTACLE_SPACINGS * float(np.median(d[:, 1])),
    )
    # k = 1 queries with an upper bound: memory grows with N, never N². The heights are
    # measured a neighbourhood further out, so the medians at the edge of the band are whole.
    reach = tool_radius + OBSTACLE_MARGIN_M
    dist, _ = cKDTree(vertices).query(pts_all, distance_upper_bound=reach + rho)
    near = np.flatnonzero(np.isfinite(dist) & ~skip)
    none = (np.empty((0, 3)), np.empty((0, 3)))
    if len(near) == 0:
        return none
    pts = pts_all[near]
    frame = fit_plane_frame(vertices)
    uvw = frame.to_plane(vertices)
    ref_uv, scale, coef = _reference_fits(uvw, triangles, rim_m=rho, radius=2.0 * tool_radius)
    p_uvw = frame.to_plane(pts)
    q_uv = p_uvw[:, :2] / scale
    _, j = cKDTree(ref_uv).query(q_uv)
    h = p_uvw[:, 2] - np.einsum("ij,ij->i", _features(q_uv), coef[j])
    if noise_m <= MESH_TRUST_FRACTION * min_height_m:
        # A precise surface is a reference itself: against its closest point, along its normal
        # there and along the region's normal, a surface that curves on beyond the crop (the
        # chair's seat) does not count, nor does the floor below the rim of a dome.
        closest, normals = surface.project(pts)
        normals = normals * np.where(normals @ frame.normal < 0.0, -1.0, 1.0)[:, None]
        rel = pts - closest
        h = np.minimum.reduce([h, np.einsum("ij,ij->i", rel, normals), rel @ frame.normal])
    # Far above (out of the pad's way) is not an obstacle; such points do not vote either.
    h = np.where(h > OBSTACLE_MAX_HEIGHT_M, -np.inf, h)
    half = 0.5 * min_height_m
    # Only points at least half the height up are judged (the others cannot be obstacle
    # points); their medians are taken over every point around them.
    judged = np.flatnonzero((h >= half) & (dist[near] <= reach))
    if len(judged) == 0:
        return none
    tree = cKDTree(pts)
    med, count, spread = _median_heights(tree, pts, h, judged, OBSTACLE_VOTE_RADII * rho)
    enough = count >= OBSTACLE_NEIGHBOURS
    edge = judged[enough & (med >= half) & (med <= OBSTACLE_MAX_HEIGHT_M)]
    core = judged[enough & (med >= min_height_m) & (med <= OBSTACLE_MAX_HEIGHT_M)]
    if len(core) == 0:
        return none
    by_core, _ = cKDTree(pts[core]).query(pts[edge], distance_upper_bound=rho)
    keep = np.union1d(core, edge[np.isfinite(by_core)])
    found = pts[keep]
    # The crop's rim next to an obstacle is where the obstacle begins: the votes blur the
    # obstacle's edge by about their own radius (and the noise), so its corner next to the
    # surface may go unfound; the rim within that distance of what was found is kept out too.
    # Only the rim that faces what was found counts: the workpiece's own edge next to an
    # obstacle (the box's end beside a corner protector) is not where the obstacle begins.
    on_rim = _boundary_vertices(triangles, len(vertices))
    rim_found = np.empty((0, 3))
    if on_rim.any():
        blur = float(np.median(spread[np.isin(judged, core)]))
        facing = _rim_facing(
            uvw[on_rim],
            _rim_normals(uvw[:, :2], triangles)[on_rim],
            frame.to_plane(found),
            blur,
        )
        rim_found = vertices[on_rim][facing]
    return found, rim_found


def own_surface(
    points: ArrayLike,
    surface: Any,
    *,
    up: ArrayLike,
    within_m: float,
    beside_m: float,
    rise_m: float,
) -> NDArray[np.bool_]:
    """(N,) which of ``points`` (N, 3) count as the surface's own scan: within ``within_m``
    of their closest point on ``surface``, unless they lie beyond its rim (more than
    ``beside_m`` across the normal there) and rise above that rim point (more than ``rise_m``
    along ``up`` (3,), the region's outward normal). The tool stack above the pad clears every
    other point (`raster_path(body_clear_of=...)`).

    Over the surface a point's offset from its closest surface point runs along the normal;
    beyond the rim the closest point is on the rim and the offset leans out by how far the
    point lies beyond it. A distance alone cannot tell a neighbour's ridge from the surface's
    own noise: the test object's ramp ends in a ridge 12 mm above the freeform region's rim,
    9-13 mm from the mesh, within the 3 tau (15 mm) an rgbd scan's own surface was allowed,
    so the stack was not checked against it and the sander touched it (freeform sampled seed
    16, session 7). The ridge lies 6-13 mm beyond the rim and 5-14 mm above it; the freeform
    region's own points at most 4.2 mm beyond (99 % within 1.5 mm). What lies beyond the rim
    but not above it stays the surface's own, as before: the surface running on past a crop,
    or the floor a dome runs down into (on the dome's Poisson rim, tilted 60 deg, the floor
    lies up to 13 mm beside the rim and at most 1.8 mm above it).
    ``surface`` has ``project(points) -> (points, normals)`` (a `segmentation.SurfaceMesh`).
    """
    pts = as_points(points, "points", error=PlanningError)
    for name, value in (("within_m", within_m), ("beside_m", beside_m), ("rise_m", rise_m)):
        if not (np.isfinite(value) and value >= 0.0):
            raise PlanningError(f"{name} must be a finite length >= 0 m; got {value!r}")
    u = np.asarray(up, dtype=float)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) < 1e-12:
        raise PlanningError(f"up must be a non-zero finite (3,) vector; got {u.tolist()!r}")
    if not callable(getattr(surface, "project", None)):
        raise PlanningError("surface must have project(points) -> (points, normals)")
    if len(pts) == 0:
        return np.zeros(0, dtype=bool)
    closest, normals = surface.project(pts)
    rel = pts - np.asarray(closest, dtype=float)
    n = np.asarray(normals, dtype=float)
    along = np.einsum("ij,ij->i", rel, n)
    across = np.linalg.norm(rel - along[:, None] * n, axis=1)
    rising = (across > beside_m) & (rel @ (u / np.linalg.norm(u)) > rise_m)
    return (np.linalg.norm(rel, axis=1) <= within_m) & ~rising


def _rim_normals(uv: NDArray[np.float64], triangles: NDArray[np.int64]) -> NDArray[np.float64]:
    """(V, 2) outward unit normals of the surface's rim in the plane (zero off the rim): per
    boundary edge, the perpendicular pointing away from its triangle's third vertex, summed
    at both ends."""
    out = np.zeros((len(uv), 2))
    tri = np.asarray(triangles)
    edges = np.concatenate([tri[:, [0, 1, 2]], tri[:, [1, 2, 0]], tri[:, [2, 0, 1]]])
    key = np.sort(edges[:, :2], axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    rim = edges[counts[inverse.ravel()] == 1]
    a, b, c = uv[rim[:, 0]], uv[rim[:, 1]], uv[rim[:, 2]]
    d = b - a
    n = np.c_[d[:, 1], -d[:, 0]]
    n *= np.where(np.einsum("ij,ij->i", c - a, n) > 0.0, -1.0, 1.0)[:, None]
    np.add.at(out, rim[:, 0], n)
    np.add.at(out, rim[:, 1], n)
    length = np.linalg.norm(out, axis=1)
    return np.where(length[:, None] > 0, out / np.maximum(length, 1e-300)[:, None], 0.0)


#: A rim vertex faces an obstacle point when the point lies within this angle of its outward
#: normal (degrees), or within RIM_NEAR_FRACTION of the votes' reach of it.
RIM_FACING_DEG = 60.0
RIM_NEAR_FRACTION = 0.25
_RIM_NEIGHBOURS = 16


def _rim_facing(
    rim_uvw: NDArray[np.float64],
    rim_normals: NDArray[np.float64],
    found_uvw: NDArray[np.float64],
    blur: float,
) -> NDArray[np.bool_]:
    """(R,) which rim vertices have a found point within `blur` (in space) in front of them
    (in the plane, within RIM_FACING_DEG of the rim's outward normal) or right next to them
    (plane frame (u, v, w) points; (R, 2) in-plane rim normals)."""
    k = min(_RIM_NEIGHBOURS, len(found_uvw))
    d, j = cKDTree(found_uvw).query(rim_uvw, k=k, distance_upper_bound=blur)
    d, j = d.reshape(len(rim_uvw), k), j.reshape(len(rim_uvw), k)
    ok = np.isfinite(d)
    rel = found_uvw[np.where(ok, j, 0), :2] - rim_uvw[:, None, :2]
    flat = np.linalg.norm(rel, axis=2)
    ahead = np.einsum("nkj,nj->nk", rel, rim_normals) >= np.cos(np.deg2rad(RIM_FACING_DEG)) * flat
    near = d <= RIM_NEAR_FRACTION * blur
    return np.any(ok & (ahead | near), axis=1)
