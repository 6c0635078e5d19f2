"""Speed and deviation of `reconstruct_surface` with voxel thinning (the default) against the
unthinned path (``downsample=False``, the implementation before thinning), in the same run.
Thinning applies only where normals are estimated; the "normals given" cases show that both
paths are then the same (and what Poisson's solve alone costs).

Run on demand: ``.venv/bin/python benchmarks/bench_poisson.py [--repeats R]``.

Inputs: the box top (analytic: the plane z = 0.43 m, 0.68 m²) from stacked ``rgbd`` scans
(seeds 0, 1, 2), cut to 100k and 200k points; normals either given (+z, as the pipeline passes
the model's normals) or estimated and oriented; and one ``hmd`` scan of the box top (10 mm
noise) and a synthetic 0.4 x 0.4 m plane z = 0.43 m of 100k points with 1 mm noise (a dense
scan whose noise is comparable to the octree cell); and the pipeline's case: the chair
`seat_area` inliers of one segmentation (rgbd scan, 10 contacts, seed 0) with the model's
normals, as `interfaces.TaskModel.surface` passes them. Per case: wall and CPU (process) time, median over the repeats, old and new
interleaved; the deviation between the two surfaces (symmetric point-to-mesh distances of
area-uniform samples: mean, 99th percentile, Hausdorff), the area ratio, and each surface's
distance to the analytic plane.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import open3d as o3d

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import workpieces  # noqa: E402
from segmentation import SurfaceMesh, reconstruct_surface  # noqa: E402

TOP_Z = 0.43  # box.HEIGHT_M - protector height
TOP_AREA = 0.68


def box_top(sensor: str, seeds: tuple[int, ...]) -> np.ndarray:
    wp = workpieces.get("box")
    parts = []
    for s in seeds:
        scan = wp.scan(sensor, seed=s)
        parts.append(scan.points[scan.mask("top")])
    return np.vstack(parts)


def samples(mesh: SurfaceMesh, n: int = 200_000) -> np.ndarray:
    """Area-uniform points on the mesh (fixed seed)."""
    o3d.utility.random.seed(0)
    m = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(mesh.vertices.copy()),
        o3d.utility.Vector3iVector(mesh.triangles.astype(np.int32)),
    )
    return np.asarray(m.sample_points_uniformly(n).points)


def distance_to(mesh: SurfaceMesh, points: np.ndarray) -> np.ndarray:
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(mesh.vertices.astype(np.float32)),
        o3d.core.Tensor(mesh.triangles.astype(np.uint32)),
    )
    return scene.compute_distance(o3d.core.Tensor(points.astype(np.float32))).numpy()


def deviation(a: SurfaceMesh, b: SurfaceMesh) -> dict[str, float]:
    ab = distance_to(b, samples(a))
    ba = distance_to(a, samples(b))
    both = np.concatenate([ab, ba])
    return {
        "mean_mm": 1e3 * float(both.mean()),
        "p99_mm": 1e3 * float(np.quantile(both, 0.99)),
        "hausdorff_mm": 1e3 * float(both.max()),
        "area_ratio": b.area_m2 / a.area_m2,
    }


def timed(points: np.ndarray, normals: np.ndarray | None, downsample: bool):
    wall, cpu = time.perf_counter(), time.process_time()
    mesh = reconstruct_surface(points, normals=normals, downsample=downsample)
    return mesh, time.perf_counter() - wall, time.process_time() - cpu


ONLY = ""


def case(
    name: str,
    points: np.ndarray,
    normals: np.ndarray | None,
    repeats: int,
    area: float | None = TOP_AREA,
    plane_z: float | None = TOP_Z,
) -> None:
    if ONLY not in name:
        return
    times: dict[bool, list[tuple[float, float]]] = {False: [], True: []}
    meshes: dict[bool, SurfaceMesh] = {}
    for _ in range(repeats):
        for ds in (False, True):
            mesh, wall, cpu = timed(points, normals, ds)
            meshes[ds] = mesh
            times[ds].append((wall, cpu))
    med = {ds: np.median(np.array(t), axis=0) for ds, t in times.items()}
    dev = deviation(meshes[False], meshes[True])
    if plane_z is None:
        to_plane = "n/a"
    else:
        off = [
            float(np.mean(np.abs(samples(meshes[ds], 50_000)[:, 2] - plane_z)))
            for ds in (False, True)
        ]
        to_plane = f"{1e3 * off[0]:.2f} / {1e3 * off[1]:.2f}"
    to_area = (
        "n/a"
        if area is None
        else f"{meshes[False].area_m2 / area:.3f} / {meshes[True].area_m2 / area:.3f}"
    )
    print(
        f"| {name} | {len(points)} | {med[False][0]:.2f} / {med[False][1]:.2f} | "
        f"{med[True][0]:.2f} / {med[True][1]:.2f} | {med[False][1] / med[True][1]:.1f} | "
        f"{dev['mean_mm']:.2f} | {dev['p99_mm']:.2f} | {dev['hausdorff_mm']:.1f} | "
        f"{dev['area_ratio']:.4f} | {to_plane} | {to_area} |",
        flush=True,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--case", default="", help="run only the cases whose name contains this")
    args = parser.parse_args()
    global ONLY
    ONLY = args.case
    print(f"# bench_poisson (open3d {o3d.__version__}, depth 8, median of {args.repeats})\n")
    print(
        "| case | points | old s wall / cpu | new s wall / cpu | cpu ratio | mean mm | "
        "p99 mm | Hausdorff mm | area new/old | mean abs(z - top) mm old / new | "
        "area / analytic old / new |"
    )
    print("|---" * 11 + "|")
    rgbd = box_top("rgbd", (0, 1, 2))
    hmd = box_top("hmd", (0,))
    for n in (100_000, 200_000):
        pts = rgbd[:n]
        up = np.tile([0.0, 0.0, 1.0], (n, 1))
        case("box top rgbd x3, normals given", pts, up, args.repeats)
        case("box top rgbd x3, normals estimated", pts, None, args.repeats)
    case("box top hmd, normals estimated", hmd, None, args.repeats)
    rng = np.random.default_rng(0)
    n = 100_000
    plane = np.c_[rng.uniform(0, 0.4, (n, 2)), TOP_Z + rng.normal(0, 0.001, n)]
    case(
        "synthetic plane 0.4 m, 1 mm noise, normals given",
        plane,
        np.tile([0.0, 0, 1], (n, 1)),
        args.repeats,
        area=0.16,
    )
    if ONLY in "chair seat_area inliers, model normals":
        inliers, normals = chair_inliers()
        case(
            "chair seat_area inliers, model normals",
            inliers,
            normals,
            args.repeats,
            area=None,
            plane_z=None,
        )


def chair_inliers() -> tuple[np.ndarray, np.ndarray]:
    """The object inliers of one chair segmentation and the model's normals at them."""
    from segmentation import ContactPointSegmenter

    wp = workpieces.get("chair")
    scan = wp.scan("rgbd", seed=0)
    seg = ContactPointSegmenter(scan.points, seed=0)
    seg.add_contact_points(wp.sample_contacts(wp.default_target, 10, seed=0))
    result = seg.step(100)
    inliers = scan.points[result.object_inliers]
    _, normals = result.params.project(inliers)
    return inliers, normals


if __name__ == "__main__":
    main()
