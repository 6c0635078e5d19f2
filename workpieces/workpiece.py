"""The Workpiece: parts + named regions + the ground-truth and sensor queries over them."""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cached_property

import numpy as np
import open3d as o3d
from scipy.cluster.vq import kmeans2
from scipy.spatial import cKDTree

from workpieces._geometry import FloatArray, IntArray
from workpieces.arrays import as_points
from workpieces.errors import WorkpieceError, unknown_name
from workpieces.parts import Part, part_mesh
from workpieces.regions import Region, SurfaceSample, labels_from_masks
from workpieces.seeding import Seed, as_rng
from workpieces.sensors import (
    Scan,
    SensorProfile,
    Viewpoint,
    check_outlier_fraction,
    resolve_sensor,
    resolve_viewpoints,
)
from workpieces.tools import DEFAULT_TOOL, get_tool

# A face point is covered (inside the solid) when the point moved this far along its outward
# normal lies inside another part; it rests on the table when that point is below z = 0.
_COVER_OFFSET_M = 1e-6
# Dense pool from which contact points are drawn (spacing and fixed seed).
_CONTACT_POOL_SPACING_M = 0.004


def _tensor(array: np.ndarray) -> o3d.core.Tensor:
    """An open3d tensor holding a copy of `array` (the stubs do not accept numpy arrays)."""
    return o3d.core.Tensor(np.ascontiguousarray(array))  # type: ignore[call-overload]


def _positive(what: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise WorkpieceError(f"{what} must be a positive finite number; got {value}")
    return value


class Workpiece:
    """A built-in workpiece: analytic parts standing on the table z = 0, and named regions.

    Ground truth is exact: surface samples lie on the analytic faces, regions are decided per
    (part, face) and xy footprint. Queries on arbitrary points (region_mask, labels) use the
    closest point on the triangle mesh (open3d RaycastingScene), whose triangles carry their
    part and face.
    """

    def __init__(
        self,
        name: str,
        size_m: tuple[float, float, float],
        parts: Sequence[Part],
        regions: Sequence[Region],
        default_target: str,
        viewpoints: Sequence[Viewpoint],
        description: str = "",
        default_tool: str = DEFAULT_TOOL,
    ) -> None:
        self.name = name
        self.default_tool = get_tool(default_tool).name
        """The tool a task on this workpiece uses unless told otherwise (workpieces.TOOLS)."""
        self.size_m = tuple(float(s) for s in size_m)
        self.parts: tuple[Part, ...] = tuple(parts)
        self.description = description
        part_names = [p.name for p in self.parts]
        if len(set(part_names)) != len(part_names):
            raise WorkpieceError(f"workpiece {name!r}: part names must be unique; got {part_names}")
        self._part_index = {p.name: i for i, p in enumerate(self.parts)}
        self.regions: dict[str, Region] = {}
        for r in regions:
            if not r.faces:
                raise WorkpieceError(f"workpiece {name!r}: region {r.name!r} lists no faces")
            for part, face in r.faces:
                if part not in self._part_index:
                    raise unknown_name("part", part, part_names, where=f"region {r.name!r}")
                if face not in self.parts[self._part_index[part]].faces:
                    raise unknown_name(
                        "face",
                        face,
                        self.parts[self._part_index[part]].faces,
                        where=f"part {part!r}",
                    )
            self.regions[r.name] = r
        for r in self.regions.values():
            if r.surface not in self.regions:
                raise unknown_name(
                    "surface region", r.surface, self.regions, where=f"region {r.name!r}"
                )
        self.targets = tuple(n for n, r in self.regions.items() if r.kind == "target")
        self.excluded = tuple(n for n, r in self.regions.items() if r.kind == "excluded")
        if default_target not in self.targets:
            raise unknown_name(
                "default target", default_target, self.targets, where=f"workpiece {name!r}"
            )
        self.default_target = default_target
        self.viewpoints = resolve_viewpoints(viewpoints)
        self._bands: dict[str, IntArray] = {}

    def __repr__(self) -> str:
        return f"Workpiece({self.name!r}, size_m={self.size_m}, regions={list(self.regions)})"

    # ----------------------------------------------------------------- regions
    def region(self, name: str) -> Region:
        """The Region called `name`; unknown names list the known ones."""
        if name not in self.regions:
            raise unknown_name("region", name, self.regions, where=f"workpiece {self.name!r}")
        return self.regions[name]

    def smooth_surface(self, region: str) -> str:
        """Name of the region that is the whole smooth surface `region` lies on."""
        return self.region(region).surface

    def region_area_m2(self, region: str) -> float:
        """Exact area of a region (closed forms and Gauss quadrature over its faces)."""
        return self._areas[self.region(region).name]

    @cached_property
    def _areas(self) -> dict[str, float]:
        out = {}
        for r in self.regions.values():
            out[r.name] = sum(
                self.parts[self._part_index[p]].face_area(f, r.footprint) for p, f in r.faces
            )
        return out

    @cached_property
    def _regions_by_size(self) -> tuple[str, ...]:
        return tuple(sorted(self.regions, key=lambda n: -self._areas[n]))

    def _kinds(self) -> dict[str, str]:
        return {n: r.kind for n, r in self.regions.items()}

    def _classify(
        self, points: FloatArray, part_idx: IntArray, face_idx: IntArray
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Region name (most specific) and exact per-region masks for points on known faces."""
        n = len(points)
        masks = {name: np.zeros(n, dtype=bool) for name in self.regions}
        for pi, part in enumerate(self.parts):
            for fi, face in enumerate(part.faces):
                sel = np.flatnonzero((part_idx == pi) & (face_idx == fi))
                if len(sel) == 0:
                    continue
                for name, r in self.regions.items():
                    masks[name][sel] = r.contains(part.name, face, points[sel])
        region = np.full(n, "", dtype=object)
        for name in self._regions_by_size:
            region[masks[name]] = name
        return region, masks

    # ----------------------------------------------------------------- geometry
    def mesh(self) -> tuple[FloatArray, IntArray, IntArray]:
        """Triangle surface of all parts: vertices (V, 3), triangles (T, 3), part index (T,)."""
        v, t, p, _ = self._mesh
        return v.copy(), t.copy(), p.copy()

    @cached_property
    def _mesh(self) -> tuple[FloatArray, IntArray, IntArray, IntArray]:
        verts, tris, pids, fids = [], [], [], []
        offset = 0
        for i, part in enumerate(self.parts):
            v, t, f = part_mesh(part)
            verts.append(v)
            tris.append(t + offset)
            pids.append(np.full(len(t), i, dtype=np.int64))
            fids.append(f)
            offset += len(v)
        return (
            np.concatenate(verts),
            np.concatenate(tris),
            np.concatenate(pids),
            np.concatenate(fids),
        )

    @cached_property
    def _scene(self) -> o3d.t.geometry.RaycastingScene:
        v, t, _, _ = self._mesh
        scene = o3d.t.geometry.RaycastingScene()
        mesh = o3d.t.geometry.TriangleMesh()
        mesh.vertex.positions = _tensor(v.astype(np.float32))
        mesh.triangle.indices = _tensor(t.astype(np.int32))
        scene.add_triangles(mesh)
        return scene

    def bounds(self) -> tuple[FloatArray, FloatArray]:
        """Axis-aligned bounds (lo (3,), hi (3,)) of all parts."""
        b = [p.bounds() for p in self.parts]
        return np.min([lo for lo, _ in b], axis=0), np.max([hi for _, hi in b], axis=0)

    def _inside_other_parts(self, part_idx: int, points: FloatArray) -> np.ndarray:
        """(N,) bool: the points lie inside (or on) a part other than part_idx."""
        inside = np.zeros(len(points), dtype=bool)
        for j, other in enumerate(self.parts):
            if j != part_idx:
                inside |= other.contains(points)
        return inside

    # ----------------------------------------------------------------- ground truth
    def sample_surface(
        self, spacing_m: float, *, seed: Seed, surfaces_only: bool = True
    ) -> SurfaceSample:
        """Dense area-uniform samples exactly on the exterior surface, about one per spacing_m².

        Each face gets round(area / spacing²) uniform samples; points covered by another part
        are dropped. With surfaces_only (default) faces resting on the table are dropped too;
        otherwise they are kept (still no covered internal faces).
        """
        spacing_m = _positive("spacing_m", spacing_m)
        rng = as_rng(seed, error=WorkpieceError)
        pts, nrm, pid, fid = [], [], [], []
        drawn, area = 0, 0.0
        for pi, part in enumerate(self.parts):
            for fi, face in enumerate(part.faces):
                a = part.face_area(face)
                n = round(a / spacing_m**2)
                p = part.sample_face(face, n, rng)
                nn = part.face_normals(face, p)
                probe = p + _COVER_OFFSET_M * nn
                keep = ~self._inside_other_parts(pi, probe)
                if surfaces_only:
                    keep &= probe[:, 2] >= 0.0  # not resting on the table
                drawn += n
                area += a
                pts.append(p[keep])
                nrm.append(nn[keep])
                pid.append(np.full(int(keep.sum()), pi, dtype=np.int64))
                fid.append(np.full(int(keep.sum()), fi, dtype=np.int64))
        if drawn == 0:
            raise WorkpieceError(
                f"spacing_m = {spacing_m} is too coarse for workpiece {self.name!r}"
            )
        points = np.concatenate(pts)
        region, masks = self._classify(points, np.concatenate(pid), np.concatenate(fid))
        return SurfaceSample(
            points, np.concatenate(nrm), region, area / drawn, masks, self._kinds()
        )

    def _closest(self, points: FloatArray) -> tuple[FloatArray, FloatArray, IntArray, IntArray]:
        """Closest mesh point, its distance, and the part and face of its triangle."""
        ans = self._scene.compute_closest_points(_tensor(points.astype(np.float32)))
        closest = ans["points"].numpy().astype(float)
        tri = ans["primitive_ids"].numpy().astype(np.int64)
        _, _, pids, fids = self._mesh
        dist = np.linalg.norm(points - closest, axis=1)
        return closest, dist, pids[tri], fids[tri]

    def _query_masks(self, points: FloatArray, tol_m: float) -> dict[str, np.ndarray]:
        closest, dist, pid, fid = self._closest(points)
        _, masks = self._classify(closest, pid, fid)
        near = dist <= tol_m
        return {name: m & near for name, m in masks.items()}

    def region_mask(self, points: object, region: str, *, tol_m: float = 0.004) -> np.ndarray:
        """Ground-truth membership (N,) bool of arbitrary points (N, 3) in `region`.

        A point belongs when it lies within tol_m of the surface and its closest surface point
        (on the mesh, open3d RaycastingScene) is in the region.
        """
        self.region(region)
        pts = as_points(points, error=WorkpieceError)
        tol_m = _positive("tol_m", tol_m)
        return self._query_masks(pts, tol_m)[region]

    def labels(
        self, points: object, target: str | None = None, *, tol_m: float = 0.004
    ) -> np.ndarray:
        """(N,) "target" | "excluded" | "other" for arbitrary points (N, 3).

        `target` (default: default_target) must be a target region; points of the excluded
        regions are "excluded"; everything else, including points farther than tol_m from
        the surface, is "other".
        """
        target = self.default_target if target is None else target
        if target not in self.targets:
            raise unknown_name(
                "target region", target, self.targets, where=f"workpiece {self.name!r}"
            )
        pts = as_points(points, error=WorkpieceError)
        masks = self._query_masks(pts, _positive("tol_m", tol_m))
        return labels_from_masks(masks, self._kinds(), target, len(pts))

    # ----------------------------------------------------------------- sensors
    def scan(
        self,
        sensor: str | SensorProfile = "rgbd",
        *,
        viewpoints: Viewpoint | Sequence[Viewpoint] | None = None,
        seed: Seed = 0,
        outlier_fraction: float | None = None,
    ) -> Scan:
        """Imitate a sensor: ray-cast a pinhole camera from each viewpoint, keep the hits.

        Only surfaces visible from a viewpoint get points (the mesh occludes itself). Hits
        beyond the profile's max range are dropped; with a voxel size, one hit per voxel is
        kept (the one nearest the voxel centre). Then isotropic Gaussian noise of the
        profile's sigma is added, and uniform outliers in the bounding box make up
        `outlier_fraction` of the result. Points are returned in random order. Same seed,
        same scan. Viewpoints default to the workpiece's own (in front, looking down at the
        target from a working distance; the test object's are three, as a camera moved around
        it).

        Several viewpoints give one merged cloud, as a registered multi-view scan: a later
        view adds only the hits farther than its nominal point spacing at that range
        (`SensorProfile.spacing_at`) from every hit already kept, so a surface seen twice keeps
        about the density of one view instead of doubling, and what an earlier view could not
        see is filled in. Noise is added once, per point, after the merge.
        """
        profile = resolve_sensor(sensor)
        views = self.viewpoints if viewpoints is None else resolve_viewpoints(viewpoints)
        frac = check_outlier_fraction(
            profile.outlier_fraction if outlier_fraction is None else outlier_fraction, "scan"
        )
        rng = as_rng(seed, error=WorkpieceError)
        _, _, pids, fids = self._mesh
        hits: list[FloatArray] = []
        pid: list[IntArray] = []
        fid: list[IntArray] = []
        view: list[IntArray] = []
        for k, vp in enumerate(views):
            rays = o3d.t.geometry.RaycastingScene.create_rays_pinhole(
                fov_deg=profile.fov_deg,
                center=_tensor(np.asarray(vp.target, dtype=np.float32)),
                eye=_tensor(np.asarray(vp.eye, dtype=np.float32)),
                up=_tensor(np.asarray(vp.up, dtype=np.float32)),
                width_px=profile.width_px,
                height_px=profile.height_px,
            )
            ans = self._scene.cast_rays(rays)
            r = rays.numpy().reshape(-1, 6).astype(float)
            t = ans["t_hit"].numpy().reshape(-1).astype(float)
            tri = ans["primitive_ids"].numpy().reshape(-1).astype(np.int64)
            ok = np.isfinite(t)
            p = r[ok, :3] + t[ok, None] * r[ok, 3:]
            dist = np.linalg.norm(p - np.asarray(vp.eye), axis=1)
            near = dist <= profile.max_range_m
            if hits and near.any():
                near[near] = _adds_to(hits, p[near], profile, dist[near])
            hits.append(p[near])
            pid.append(pids[tri[ok]][near])
            fid.append(fids[tri[ok]][near])
            view.append(np.full(int(near.sum()), k, dtype=np.int64))
        points = np.concatenate(hits)
        if len(points) == 0:
            raise WorkpieceError(
                f"scan of workpiece {self.name!r}: no ray hit it within {profile.max_range_m} m; "
                f"the viewpoints {[vp.eye for vp in views]} look away from it or are too far"
            )
        part_idx, face_idx, view_idx = (
            np.concatenate(pid),
            np.concatenate(fid),
            np.concatenate(view),
        )
        if profile.voxel_m is not None and len(points):
            keep = _one_per_voxel(points, profile.voxel_m)
            points, part_idx, face_idx = points[keep], part_idx[keep], face_idx[keep]
            view_idx = view_idx[keep]
        normals = np.zeros_like(points)
        for pi, part in enumerate(self.parts):
            for fi, face in enumerate(part.faces):
                sel = (part_idx == pi) & (face_idx == fi)
                if sel.any():
                    normals[sel] = part.face_normals(face, points[sel])
        region, masks = self._classify(points, part_idx, face_idx)
        noisy = points + rng.normal(0.0, profile.noise_sigma_m, points.shape)
        n_out = round(frac * len(points) / (1.0 - frac))
        lo, hi = self.bounds()
        out_pts = rng.uniform(lo, hi, (n_out, 3))
        out_nrm = rng.normal(size=(n_out, 3))
        out_nrm /= np.linalg.norm(out_nrm, axis=1, keepdims=True)
        order = rng.permutation(len(points) + n_out)
        is_out = np.concatenate([np.zeros(len(points), dtype=bool), np.ones(n_out, dtype=bool)])
        region = np.concatenate([region, np.full(n_out, "", dtype=object)])
        return Scan(
            points=np.concatenate([noisy, out_pts])[order],
            normals=np.concatenate([normals, out_nrm])[order],
            region=region[order],
            sensor=profile,
            masks={
                n: np.concatenate([m, np.zeros(n_out, dtype=bool)])[order] for n, m in masks.items()
            },
            kinds=self._kinds(),
            is_outlier=is_out[order],
            view=np.concatenate([view_idx, np.full(n_out, -1, dtype=np.int64)])[order],
            default_target=self.default_target,
        )

    # ----------------------------------------------------------------- people
    @cached_property
    def _contact_pool(self) -> SurfaceSample:
        return self.sample_surface(_CONTACT_POOL_SPACING_M, seed=0)

    def sample_contacts(
        self,
        region: str,
        k: int,
        *,
        seed: Seed,
        outside_fraction: float = 0.1,
        noise_m: float = 0.002,
    ) -> FloatArray:
        """k contact points (k, 3) placed as a person would on `region`.

        round(outside_fraction * k) points lie just beyond the region's boundary (on the
        surrounding surface 5-30 mm from the region); the others are spread over the region:
        the region is split into k_in clusters (k-means) and one point is picked at random
        from the inner half of each cluster, so the points cover the region without crowding
        one spot or sitting on its rim. Isotropic Gaussian noise of noise_m is added and the
        order is random.
        """
        name = self.region(region).name
        pool = self._contact_pool
        if name not in self._bands:
            self._bands[name] = outside_band(pool.points, pool.mask(name), name)
        return contacts_from_pool(
            pool.points,
            pool.mask(name),
            name,
            k,
            seed=seed,
            outside_fraction=outside_fraction,
            noise_m=noise_m,
            band=self._bands[name],
        )


def _adds_to(
    kept: Sequence[FloatArray], hits: FloatArray, profile: SensorProfile, dist: FloatArray
) -> np.ndarray:
    """(M,) bool: which of a later view's `hits` (at ranges `dist`) lie farther than that
    view's nominal spacing from every hit of the views before it (the multi-view merge)."""
    radius = np.fromiter((profile.spacing_at(x) for x in dist.tolist()), float, len(dist))
    d, _ = cKDTree(np.concatenate(kept)).query(hits, distance_upper_bound=float(radius.max()))
    return np.asarray(d > radius)


def _one_per_voxel(points: FloatArray, voxel_m: float) -> IntArray:
    """Indices (sorted) of the point nearest each occupied voxel's centre.

    Hand-written instead of open3d's voxel_down_sample, which averages points and would move
    them off curved surfaces and mix regions; picking a real hit keeps ground truth exact.
    """
    cell = np.floor(points / voxel_m)
    off = np.linalg.norm(points - (cell + 0.5) * voxel_m, axis=1)
    keys = cell.astype(np.int64)
    order = np.lexsort((off, keys[:, 2], keys[:, 1], keys[:, 0]))
    k = keys[order]
    first = np.ones(len(k), dtype=bool)
    first[1:] = np.any(k[1:] != k[:-1], axis=1)
    return np.sort(order[first])


def outside_band(
    pool: FloatArray, inside: np.ndarray, region: str, band_m: tuple[float, float] = (0.005, 0.03)
) -> IntArray:
    """Indices of pool points outside the region, band_m[0]..band_m[1] from its nearest point.

    If no point falls in that band, the nearest outside points are used.
    """
    outside = np.flatnonzero(~inside)
    if len(outside) == 0 or not inside.any():
        raise WorkpieceError(f"region {region!r}: needs points both inside and outside it")
    d, _ = cKDTree(pool[inside]).query(pool[outside], distance_upper_bound=band_m[1])
    band = outside[(d > band_m[0]) & (d < band_m[1])]
    if len(band) == 0:
        band = outside[np.argsort(d)[:10]]
    return band


def contacts_from_pool(
    pool: FloatArray,
    inside: np.ndarray,
    region: str,
    k: int,
    *,
    seed: Seed,
    outside_fraction: float,
    noise_m: float,
    band: IntArray | None = None,
) -> FloatArray:
    """Person-like contact points drawn from a dense point pool (see Workpiece.sample_contacts).

    `band`: indices into pool of the candidates just outside the region (outside_band).
    """
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 1:
        raise WorkpieceError(f"k (number of contact points) must be an integer >= 1; got {k!r}")
    if not (0.0 <= outside_fraction < 1.0):
        raise WorkpieceError(f"outside_fraction must be in [0, 1); got {outside_fraction}")
    if not (math.isfinite(noise_m) and noise_m >= 0.0):
        raise WorkpieceError(f"noise_m must be >= 0; got {noise_m}")
    rng = as_rng(seed, error=WorkpieceError)
    k_out = round(outside_fraction * k)
    k_in = k - k_out
    in_pts = pool[inside]
    if len(in_pts) < k_in:
        raise WorkpieceError(
            f"region {region!r} holds {len(in_pts)} candidate points; cannot place {k_in} contacts"
        )
    chosen = []
    if k_in > 0:
        # Cluster a random subset (k-means cost grows with points x clusters), then take a
        # random member from the inner half of each cluster: spread out, away from the rim.
        m = min(len(in_pts), max(2000, 40 * k_in))
        subset = in_pts[rng.choice(len(in_pts), size=m, replace=False)]
        centroids, label = kmeans2(subset, k_in, minit="++", seed=rng)
        for c in range(k_in):
            members = np.flatnonzero(label == c)
            if len(members) == 0:  # an empty cluster: its centroid's nearest point stands in
                members = np.argsort(np.linalg.norm(subset - centroids[c], axis=1))[:1]
            d = np.linalg.norm(subset[members] - centroids[c], axis=1)
            inner = members[d <= np.median(d)]
            chosen.append(subset[rng.choice(inner)])
    if k_out > 0:
        if band is None:
            band = outside_band(pool, inside, region)
        chosen.extend(pool[rng.choice(band, size=k_out, replace=len(band) < k_out)])
    pts = np.asarray(chosen, dtype=float) + rng.normal(0.0, noise_m, (k, 3))
    return pts[rng.permutation(k)]
