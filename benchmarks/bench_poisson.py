"""Speed and deviation of `reconstruct_surface` at the task's cell (`segmentation.task_cell_m`)
against the fixed depth 8 it used before, in the same run.

Run on demand: ``.venv/bin/python benchmarks/bench_poisson.py [--repeats R] [--case NAME]
[--coverage SEEDS]``.

Inputs, each with the normals the pipeline passes (those of the fitted or true surface):
the box top (the plane z = 0.43 m) from stacked ``rgbd`` scans (seeds 0, 1, 2) cut to 100k
and 200k points, one ``hmd`` scan of it; the chair `seat_area` inliers of one segmentation
(rgbd, 10 contacts, seed 0) with the model's normals; the ``test_object`` regions (rgbd,
true normals). The cell is `task_cell_m(sensor noise, pad radius of the workpiece's default
tool)`; "pad r/8" is the same rule with an eighth of the pad radius, for comparison.
Per case and cell: wall and CPU (process) time, median over the repeats, interleaved with
depth 8; the deviation from the depth-8 surface (symmetric point-to-mesh distances of
area-uniform samples: mean, 99th percentile, maximum) and the area ratio; the distance of
the surface to the true workpiece surface (mean, p99; the rim past the data counts).
``--coverage S`` then runs `interfaces.run_pipeline` (render=False) on the chair seat and the
box top for seeds 0..S-1 at depth 8 and at the automatic cell and prints the coverage of the
planned path and the Poisson time.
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
from segmentation import SurfaceMesh, reconstruct_surface, task_cell_m  # noqa: E402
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
    variants: dict[str, dict[str, float]] = {
        "depth 8": {"depth": 8},
        "auto": {"cell_m": task_cell_m(noise_m, radius)},
        "pad r/8": {"cell_m": float(np.clip(max(2 * noise_m, radius / 8), CELL_MIN_M, CELL_MAX_M))},
    }
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in variants}
    meshes: dict[str, SurfaceMesh] = {}
    for _ in range(repeats):
        for key, grid in variants.items():
            mesh, wall, cpu = timed(points, normals, grid)
            meshes[key] = mesh
            times[key].append((wall, cpu))
    v, t, _ = wp.mesh()
    truth = scene_of(v, t)
    extent = float(np.ptp(points, axis=0).max())
    old = np.median(np.array(times["depth 8"]), axis=0)
    for key, grid in variants.items():
        med = np.median(np.array(times[key]), axis=0)
        cell = grid.get("cell_m", 1.1 * extent / 2**8)
        dev = deviation(meshes["depth 8"], meshes[key])
        print(
            f"| {name} | {len(points)} | {key} | {1e3 * cell:.1f} | {med[0]:.2f} / {med[1]:.2f} "
            f"| {old[1] / med[1]:.1f} | {dev['mean_mm']:.2f} | {dev['p99_mm']:.2f} | "
            f"{dev['max_mm']:.1f} | {dev['area_ratio']:.4f} | "
            f"{meshes[key].area_m2 / wp.region_area_m2(region):.3f} | {to_truth(meshes[key], truth)} |",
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


def coverage(seeds: int, names: tuple[str, ...] = ("chair", "box")) -> None:
    """Coverage of the planned path and the Poisson time at depth 8, at the automatic cell
    (a quarter of the pad radius, no subdivision), at that cell with 1 and 2 subdivisions,
    and at an eighth of the pad radius without subdivision."""
    from interfaces import TaskConfig, run_pipeline
    from planning import PlanningError

    print(
        "\n| workpiece | seed | depth 8 | auto (r/4, 0 subdiv.) | r/4, 1 subdiv. | r/4, 2 subdiv. "
        "| r/8, 0 subdiv. |  (coverage / Poisson cpu s)"
    )
    print("|---|---|---|---|---|---|---|")
    for name in names:
        wp = workpieces.get(name)
        radius = workpieces.get_tool(wp.default_tool).pad_radius_m
        grids: list[dict[str, float | None]] = [
            {"poisson_depth": 8},
            {},
            {"poisson_cell_m": radius / 4, "poisson_subdivisions": 1},
            {"poisson_cell_m": radius / 4, "poisson_subdivisions": 2},
            {"poisson_cell_m": radius / 8, "poisson_subdivisions": 0},
        ]
        for seed in range(seeds):
            cells = []
            for grid in grids:
                config = TaskConfig(tool=wp.default_tool, seed=seed, **grid)  # type: ignore[arg-type]
                try:
                    result = run_pipeline(workpiece=name, config=config, render=False)
                except PlanningError as err:  # counted, not dropped: the table says which failed
                    cells.append(f"PlanningError: {str(err)[:40]}")
                    continue
                task = result.task
                task._cache.values.pop("surface", None)  # time the surface alone, again
                cpu = time.process_time()
                _ = task.surface
                cpu = time.process_time() - cpu
                cov = result.summary.coverage
                cells.append(f"{'n/a' if cov is None else f'{cov:.3f}'} / {cpu:.2f}")
            print(f"| {name} | {seed} | {' | '.join(cells)} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--case", default="", help="run only the cases whose name contains this")
    parser.add_argument("--coverage", type=int, default=0, help="pipeline seeds (0: skip)")
    parser.add_argument("--coverage-on", default="chair,box", help="workpieces, comma-separated")
    parser.add_argument("--no-surfaces", action="store_true", help="only the coverage table")
    args = parser.parse_args()
    global ONLY
    ONLY = args.case
    print(f"# bench_poisson (open3d {o3d.__version__}, n_threads=1, median of {args.repeats})\n")
    rgbd = workpieces.SENSORS["rgbd"].noise_sigma_m
    if not args.no_surfaces:
        print(
            "| case | points | cell rule | cell mm | wall / cpu s | cpu ratio vs depth 8 | "
            "mean mm | p99 mm | max mm | area / depth 8 | area / region | to truth mean / p99 mm |"
        )
        print("|---" * 12 + "|")
        box = workpieces.get("box")
        top, top_n = region_points(box, "top", "rgbd", (0, 1, 2))
        for n in (100_000, 200_000):
            case("box top rgbd x3", top[:n], top_n[:n], box, rgbd, args.repeats, "top")
        hmd, hmd_n = region_points(box, "top", "hmd", (0,))
        hmd_noise = workpieces.SENSORS["hmd"].noise_sigma_m
        case("box top hmd", hmd, hmd_n, box, hmd_noise, args.repeats, "top")
        if ONLY in "chair seat_area inliers":
            inliers, normals = chair_inliers()
            chair = workpieces.get("chair")
            case("chair seat_area inliers", inliers, normals, chair, rgbd, 2, "seat_area")
        test = workpieces.get("test_object")
        for region in ("flat_top", "slope", "sphere_cap", "freeform"):
            pts, nrm = region_points(test, region, "rgbd", (0,))
            case(f"test_object {region} rgbd", pts, nrm, test, rgbd, args.repeats, region)
    if args.coverage:
        coverage(args.coverage, tuple(args.coverage_on.split(",")))


if __name__ == "__main__":
    main()
