"""Speed and deviation of `reconstruct_surface` at the task's cell (`segmentation.task_cell_m`,
`segmentation.TASK_SUBDIVISIONS`) against the previous rule (an eighth of the pad radius, no
subdivision), in the same run.

Run on demand: ``.venv/bin/python benchmarks/bench_poisson.py [--repeats R] [--case NAME]
[--coverage SEEDS] [--points]``.

Inputs, each with the normals the pipeline passes (those of the fitted or true surface):
the box top (the plane z = 0.43 m) from stacked ``rgbd`` scans (seeds 0, 1, 2) cut to 100k
and 200k points, one ``hmd`` scan of it; the chair `seat_area` from stacked rgbd scans (true
normals) cut to 100k and 200k points, and the inliers of one segmentation (rgbd, 10
contacts, seed 0) with the model's normals; the ``test_object`` regions (rgbd, true
normals). Variants: "pad r/8" (the previous default), "auto" (`task_cell_m` and
`TASK_SUBDIVISIONS`: a quarter of the pad radius, one subdivision), "pad r/4 + 2 subdiv.".
Per case and variant: wall and CPU (process) time, median over the repeats, interleaved; the
deviation from the "pad r/8" surface (symmetric point-to-mesh distances of area-uniform
samples: mean, 99th percentile, maximum) and the area ratio; the distance of the surface to
the true workpiece surface (mean, p99; the rim past the data counts).
``--points`` times open3d's Poisson call alone on the box top at the r/8 cell with all
points and with the points voxel-thinned to a half and to one cell (normals averaged): does
the number of points cost time? ``--coverage S`` plans the box top and the chair seat as
``tests/interfaces/test_task.py`` does (rgbd, 8 sampled contacts, simulated crop, no robot)
for seeds 0..S-1 per variant: coverage, path length spread, surface and planning CPU time.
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
from segmentation import (  # noqa: E402
    TASK_SUBDIVISIONS,
    SurfaceMesh,
    poisson_grid,
    reconstruct_surface,
    task_cell_m,
)
from segmentation.surface_reconstruct import CELL_MAX_M, CELL_MIN_M  # noqa: E402

ONLY = ""


def samples(mesh: SurfaceMesh, n: int = 200_000) -> np.ndarray:
    """Area-uniform points on the mesh (fixed seed)."""
    o3d.utility.random.seed(0)
    m = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(mesh.vertices.copy()),
        o3d.utility.Vector3iVector(mesh.triangles.astype(np.int32)),
    )
    return np.asarray(m.sample_points_uniformly(n).points)


def scene_of(vertices: np.ndarray, triangles: np.ndarray) -> o3d.t.geometry.RaycastingScene:
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(vertices.astype(np.float32)),
        o3d.core.Tensor(triangles.astype(np.uint32)),
    )
    return scene


def distance_to(scene: o3d.t.geometry.RaycastingScene, points: np.ndarray) -> np.ndarray:
    return scene.compute_distance(o3d.core.Tensor(points.astype(np.float32))).numpy()


def deviation(a: SurfaceMesh, b: SurfaceMesh) -> dict[str, float]:
    ab = distance_to(scene_of(b.vertices, b.triangles), samples(a))
    ba = distance_to(scene_of(a.vertices, a.triangles), samples(b))
    both = np.concatenate([ab, ba])
    return {
        "mean_mm": 1e3 * float(both.mean()),
        "p99_mm": 1e3 * float(np.quantile(both, 0.99)),
        "max_mm": 1e3 * float(both.max()),
        "area_ratio": b.area_m2 / a.area_m2,
    }


def to_truth(mesh: SurfaceMesh, truth: o3d.t.geometry.RaycastingScene) -> str:
    d = distance_to(truth, samples(mesh, 50_000))
    return f"{1e3 * d.mean():.2f} / {1e3 * np.quantile(d, 0.99):.1f}"


def timed(points: np.ndarray, normals: np.ndarray, grid: dict[str, float]):
    wall, cpu = time.perf_counter(), time.process_time()
    mesh = reconstruct_surface(points, normals=normals, **grid)  # type: ignore[arg-type]
    return mesh, time.perf_counter() - wall, time.process_time() - cpu


def case(
    name: str,
    points: np.ndarray,
    normals: np.ndarray,
    wp: workpieces.Workpiece,
    noise_m: float,
    repeats: int,
    region: str,
) -> None:
    if ONLY not in name:
        return
    radius = workpieces.get_tool(wp.default_tool).pad_radius_m
    variants = _variants(noise_m, radius)
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in variants}
    meshes: dict[str, SurfaceMesh] = {}
    for _ in range(repeats):
        for key, grid in variants.items():
            mesh, wall, cpu = timed(points, normals, grid)
            meshes[key] = mesh
            times[key].append((wall, cpu))
    v, t, _ = wp.mesh()
    truth = scene_of(v, t)
    old = np.median(np.array(times[REFERENCE]), axis=0)
    for key, grid in variants.items():
        med = np.median(np.array(times[key]), axis=0)
        dev = deviation(meshes[REFERENCE], meshes[key])
        print(
            f"| {name} | {len(points)} | {key} | {1e3 * grid['cell_m']:.1f} | "
            f"{len(meshes[key].triangles)} | {med[0]:.2f} / {med[1]:.2f} "
            f"| {old[1] / med[1]:.1f} | {dev['mean_mm']:.2f} | {dev['p99_mm']:.2f} | "
            f"{dev['max_mm']:.1f} | {dev['area_ratio']:.4f} | "
            f"{meshes[key].area_m2 / wp.region_area_m2(region):.3f} | {to_truth(meshes[key], truth)} |",
            flush=True,
        )


REFERENCE = "pad r/8"


def _variants(noise_m: float, radius: float) -> dict[str, dict[str, float]]:
    """reconstruct_surface keywords per variant; the first is the reference."""
    eighth = float(np.clip(max(2 * noise_m, radius / 8), CELL_MIN_M, CELL_MAX_M))
    quarter = float(np.clip(max(2 * noise_m, radius / 4), CELL_MIN_M, CELL_MAX_M))
    return {
        REFERENCE: {"cell_m": eighth, "subdivisions": 0},
        "auto": {"cell_m": task_cell_m(noise_m, radius), "subdivisions": TASK_SUBDIVISIONS},
        "pad r/4 + 2 subdiv.": {"cell_m": quarter, "subdivisions": 2},
    }


def points_sweep(repeats: int) -> None:
    """open3d's Poisson call alone on the box top at the r/8 cell: all points against the points
    voxel-thinned to half a cell and to one cell (open3d's voxel_down_sample, normals averaged)."""
    box = workpieces.get("box")
    top, top_n = region_points(box, "top", "rgbd", (0, 1, 2))
    cell = workpieces.get_tool(box.default_tool).pad_radius_m / 8
    print("\n| points in | voxel | points solved | thin cpu s | Poisson wall / cpu s |")
    print("|---|---|---|---|---|")
    for n in (100_000, 200_000):
        pts, nrm = top[:n], top_n[:n]
        depth, scale = poisson_grid(pts, cell)
        for fraction in (None, 0.5, 1.0):
            cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
            cloud.normals = o3d.utility.Vector3dVector(nrm)
            cpu = time.process_time()
            if fraction is not None:
                cloud = cloud.voxel_down_sample(fraction * cell)
            thin = time.process_time() - cpu
            runs = []
            for _ in range(repeats):
                wall, cpu = time.perf_counter(), time.process_time()
                o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(
                    cloud, depth=depth, scale=scale, linear_fit=False, n_threads=1
                )
                runs.append((time.perf_counter() - wall, time.process_time() - cpu))
            med = np.median(np.array(runs), axis=0)
            label = "none" if fraction is None else f"{fraction:g} cell"
            print(
                f"| {n} | {label} | {len(cloud.points)} | {thin:.3f} | "
                f"{med[0]:.2f} / {med[1]:.2f} |",
                flush=True,
            )


def region_points(
    wp: workpieces.Workpiece, region: str, sensor: str, seeds: tuple[int, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """Scan points of a ground-truth region and the true surface normals at them."""
    parts = []
    for s in seeds:
        scan = wp.scan(sensor, seed=s)
        parts.append(scan.points[scan.mask(region)])
    pts = np.vstack(parts)
    sample = wp.sample_surface(0.002, seed=0)
    from scipy.spatial import cKDTree

    _, idx = cKDTree(sample.points).query(pts)
    return pts, sample.normals[idx]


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


def _planned(name: str, region: str, seed: int, grid: dict[str, float | int]) -> list[float]:
    """[inlier count, triangles, surface cpu s, planning cpu s, path length m, coverage] of the
    task model's path, as tests/interfaces/test_task.py::_planned runs it (no robot)."""
    import planning
    from interfaces import TaskConfig, TaskModel
    from interfaces.pipeline import simulated_crop

    wp = workpieces.get(name)
    scan = wp.scan("rgbd", seed=seed)
    config = TaskConfig(seed=seed, iterations_per_update=200, tool=wp.default_tool, **grid)  # type: ignore[arg-type]
    task = TaskModel(scan.points, config)
    task.add_contact_points(wp.sample_contacts(region, 8, seed=seed))
    _ = task.segmentation
    cpu = time.process_time()
    surface = task.surface
    surface_cpu = time.process_time() - cpu
    edit = simulated_crop(task, wp, region)
    if edit is not None:
        task.crop(edit)
    cpu = time.process_time()
    path = task.path
    plan_cpu = time.process_time() - cpu
    gt = wp.sample_surface(0.005, seed=99)
    cov = planning.coverage(
        path,
        gt.points,
        gt.mask(region),
        tool_radius=task.config.tool_radius_m,
        area_per_point_m2=gt.area_per_point_m2,
        normals=gt.normals,
    )
    n_in = len(task.inlier_points)
    return [n_in, len(surface.triangles), surface_cpu, plan_cpu, path.length_m, cov.target_fraction]


def coverage(seeds: int, names: tuple[str, ...] = ("box", "chair")) -> None:
    """Per workpiece and variant over seeds 0..S-1: coverage median (min), path length spread
    (max - min) / median, median surface and planning CPU s, median triangles. A run that
    raises is counted and named, not dropped."""
    print(
        "\n| workpiece | variant | planned | coverage median (min) | length spread | "
        "surface cpu s | planning cpu s | triangles |"
    )
    print("|---|---|---|---|---|---|---|---|")
    regions = {"box": "top", "chair": "seat_area"}
    for name in names:
        radius = workpieces.get_tool(workpieces.get(name).default_tool).pad_radius_m
        grids = {
            REFERENCE: {"poisson_cell_m": radius / 8, "poisson_subdivisions": 0},
            "auto": {},
            "pad r/4 + 2 subdiv.": {"poisson_cell_m": radius / 4, "poisson_subdivisions": 2},
        }
        for key, grid in grids.items():
            rows, failed = [], []
            for seed in range(seeds):
                try:
                    rows.append(_planned(name, regions[name], seed, grid))
                except Exception as err:  # counted, not dropped
                    failed.append(f"seed {seed}: {type(err).__name__}: {str(err)[:60]}")
            if not rows:
                print(f"| {name} | {key} | 0/{seeds} | {'; '.join(failed)} |||||")
                continue
            r = np.array(rows)
            lengths, covs = r[:, 4], r[:, 5]
            print(
                f"| {name} | {key} | {len(rows)}/{seeds} | {np.median(covs):.3f} "
                f"({covs.min():.3f}) | {(lengths.max() - lengths.min()) / np.median(lengths):.3f} "
                f"| {np.median(r[:, 2]):.2f} | {np.median(r[:, 3]):.2f} | {int(np.median(r[:, 1]))} |"
                + (f" failed: {'; '.join(failed)}" if failed else ""),
                flush=True,
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--case", default="", help="run only the cases whose name contains this")
    parser.add_argument("--coverage", type=int, default=0, help="pipeline seeds (0: skip)")
    parser.add_argument("--coverage-on", default="box,chair", help="workpieces, comma-separated")
    parser.add_argument("--no-surfaces", action="store_true", help="skip the surfaces table")
    parser.add_argument("--points", action="store_true", help="Poisson time against point count")
    args = parser.parse_args()
    global ONLY
    ONLY = args.case
    print(f"# bench_poisson (open3d {o3d.__version__}, n_threads=1, median of {args.repeats})\n")
    rgbd = workpieces.SENSORS["rgbd"].noise_sigma_m
    if not args.no_surfaces:
        print(
            f"| case | points | variant | cell mm | triangles | wall / cpu s | cpu ratio vs "
            f"{REFERENCE} | mean mm | p99 mm | max mm | area / {REFERENCE} | area / region | "
            "to truth mean / p99 mm |"
        )
        print("|---" * 13 + "|")
        box = workpieces.get("box")
        top, top_n = region_points(box, "top", "rgbd", (0, 1, 2))
        for n in (100_000, 200_000):
            case("box top rgbd x3", top[:n], top_n[:n], box, rgbd, args.repeats, "top")
        hmd, hmd_n = region_points(box, "top", "hmd", (0,))
        hmd_noise = workpieces.SENSORS["hmd"].noise_sigma_m
        case("box top hmd", hmd, hmd_n, box, hmd_noise, args.repeats, "top")
        chair = workpieces.get("chair")
        if ONLY in "chair seat rgbd x4":
            seat, seat_n = region_points(chair, "seat", "rgbd", (0, 1, 2, 3))
            for n in (100_000, 200_000):
                case("chair seat rgbd x4", seat[:n], seat_n[:n], chair, rgbd, args.repeats, "seat")
        if ONLY in "chair seat_area inliers":
            inliers, normals = chair_inliers()
            case("chair seat_area inliers", inliers, normals, chair, rgbd, 2, "seat_area")
        test = workpieces.get("test_object")
        for region in ("flat_top", "slope", "sphere_cap", "freeform"):
            pts, nrm = region_points(test, region, "rgbd", (0,))
            case(f"test_object {region} rgbd", pts, nrm, test, rgbd, args.repeats, region)
    if args.points:
        points_sweep(args.repeats)
    if args.coverage:
        coverage(args.coverage, tuple(args.coverage_on.split(",")))


if __name__ == "__main__":
    main()
