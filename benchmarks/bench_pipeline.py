"""The whole task over seeds: success, coverage, off-target area, path metrics, time per stage.

Run on demand (not part of the test suite):

    MUJOCO_GL=egl PYTHONPATH=. .venv/bin/python benchmarks/bench_pipeline.py [--seeds 20] [--quick]
        [--only NAME] [--losses]

Cases: the box top, the chair `seat_area` and every test-object target region, each with
sampled contacts and with `--demonstrate` (hand-guided strokes on the simulated robot), with
the default sensor (rgbd); the box top also with the `hmd` sensor (the paper's first study
captured the box with a HoloLens 2). Each run goes through `interfaces.run_pipeline` with the
workpiece's default tool and the sensor's suggested tau (`workpieces.SENSORS[...]
.suggested_tau_m`). `--quick` runs 3 seeds of the sampled-contact cases only.

Stage times are measured by wrapping the `TaskModel` stages the pipeline calls (a measurement
shim in this process only): scan, segmentation, Poisson, crop, clean + boundary, planning
(obstacles + path), reach (`planning.pad_reach`), validation. Per case the share of the
planned region in the pad's reach (`PipelineSummary.reachable_fraction`, median and min) is
printed beside the planned and executed coverage. Goals (issue 7): every run succeeds with
coverage >= 0.95 and no off-target contact on the box's protectors; on the box top (rgbd):
neighbouring gaps equal within 5 mm and none wider than nominal, no pass line run twice,
contact length within 15 % of area / spacing, coverage >= 0.97, path length varying <= 5 %
between seeds.
"""

from __future__ import annotations

import argparse
import functools
import os
import time
from collections import defaultdict
from typing import Any

import numpy as np

import interfaces
import planning
import workpieces
from interfaces.task import TaskConfig, TaskModel

STAGE_TIMES: dict[str, float] = defaultdict(float)

#: a target sample counts as "on" a stage's surface within this distance of it (m), or within
#: tau when larger (a sensor's suggested tau is ~3 sigma of its noise: 5 mm RGB-D, 25 mm HMD)
ON_SURFACE_M = 0.005


def _timed_property(cls: type, name: str, stage: str) -> None:
    prop = getattr(cls, name)

    def getter(self: Any) -> Any:
        cached = name in self._cache.values
        t0 = time.perf_counter()
        value = prop.fget(self)
        if not cached:
            STAGE_TIMES[stage] += time.perf_counter() - t0
        return value

    setattr(cls, name, property(getter, doc=prop.__doc__))


def _timed_method(owner: Any, name: str, stage: str) -> None:
    fn = getattr(owner, name)

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            STAGE_TIMES[stage] += time.perf_counter() - t0

    setattr(owner, name, wrapper)


def install_timers() -> None:
    """Wrap the stages (cached values count once, when computed)."""
    _timed_method(workpieces.Workpiece, "scan", "scan")
    _timed_method(TaskModel, "add_contact_points", "segmentation")
    _timed_property(TaskModel, "surface", "poisson")
    _timed_method(TaskModel, "crop", "crop")
    _timed_property(TaskModel, "cleaned", "boundary")
    _timed_property(TaskModel, "boundary", "boundary")
    _timed_property(TaskModel, "obstacles", "planning")
    _timed_property(TaskModel, "path", "planning")
    _timed_property(TaskModel, "validation", "validation")
    _timed_method(planning, "pad_reach", "reach")


def _summary(result: Any) -> dict[str, Any]:
    """The summary as a dict, whether run_pipeline returns a dict or a PipelineSummary."""
    s = result.summary
    return s.to_dict() if hasattr(s, "to_dict") else dict(s)


def stage_losses(
    wp: workpieces.Workpiece, region: str, task: TaskModel, seed: int, coverage: float
) -> dict[str, float]:
    """Share of the target lost at each stage, from the ground truth's dense samples.

    segmentation: not within `ON_SURFACE_M` (or tau) of the Poisson surface of the inliers (the
    inliers miss it or the density trim cut it); crop: on that surface but not on the edited
    one; clean: dropped by `clean_surface`; planning: on the cleaned surface but not under the
    planned path's footprint (`planning.coverage`); execution: planned but not executed
    (the validator's coverage). The five add up to 1 - coverage.
    """
    import planning

    samples = wp.sample_surface(0.005, seed=seed)
    mask = np.asarray(samples.mask(region), dtype=bool)
    pts = np.asarray(samples.points)[mask]
    near = max(ON_SURFACE_M, task.config.tau)
    on = [
        float(np.mean(mesh.distance(pts) <= near))
        for mesh in (task.surface, task.cropped, task.cleaned.mesh)
    ]
    planned = planning.coverage(
        task.path,
        samples.points,
        mask,
        tool_radius=task.config.tool_radius_m,
        area_per_point_m2=float(samples.area_per_point_m2),
        normals=samples.normals,
    ).target_fraction
    return {
        "segmentation": 1.0 - on[0],
        "crop": on[0] - on[1],
        "clean": on[1] - on[2],
        "planning": on[2] - float(planned),
        "execution": float(planned) - coverage,
    }


def cases(quick: bool) -> list[tuple[str, str, str, bool]]:
    """(workpiece, region, sensor, demonstrate) of every case."""
    test_object = workpieces.get("test_object")
    base = [("box", "top", "rgbd"), ("chair", "seat_area", "rgbd")]
    base += [("test_object", r, "rgbd") for r in test_object.targets]
    out = [(w, r, s, False) for w, r, s in base]
    out.append(("box", "top", "hmd", False))
    if not quick:
        out += [(w, r, s, True) for w, r, s in base]
    return out


def run_case(
    workpiece: str, region: str, sensor: str, demonstrate: bool, seed: int, losses: bool = False
) -> dict[str, Any]:
    wp = workpieces.get(workpiece)
    tau = workpieces.SENSORS[sensor].suggested_tau_m
    config = TaskConfig(seed=seed, tau=tau, tool=wp.default_tool)
    STAGE_TIMES.clear()
    t0 = time.perf_counter()
    row: dict[str, Any] = {"seed": seed}
    try:
        result = interfaces.run_pipeline(
            workpiece=workpiece,
            region=region,
            sensor=sensor,
            demonstrate=demonstrate,
            config=config,
            render=False,
        )
    except ValueError as err:  # the run failed: keep it, with the reason
        row.update(ok=False, error=f"{type(err).__name__}: {err}")
    else:
        s = _summary(result)
        path = result.task.path
        rep = s["validation"]
        ok = bool(rep.get("ok", rep["reachable"] and not rep["collision"]))
        # the robot's own verdict and wording (robot.CHECKS, ValidationReport.failure_reasons)
        failed = list(rep.get("failure_reasons") or rep.get("failed_checks") or [])
        row.update(
            error="validation not ok: " + ", ".join(failed or ["(no check named)"]),
            ok=ok and not s["excluded_contact"],
            coverage=s["coverage"],
            off_target_m2=s["off_target_area_m2"],
            excluded_contact=s["excluded_contact"],
            length_m=path.length_m,
            metrics=path.metrics.to_dict() if path.metrics else {},
            dropped=len(path.dropped_pieces),
            iou=s.get("iou"),
            iou_after_crop=s.get("iou_after_crop"),
            corrections=s.get("contact_corrections"),
            reachable=s.get("reachable_fraction"),
            planned=s.get("planned_fraction"),
            planned_coverage=s.get("planned_coverage"),
            unreachable=s.get("unreachable") or {},
        )
        if losses and s["coverage"] is not None:
            row["losses"] = stage_losses(wp, region, result.task, seed, s["coverage"])
    row["wall_s"] = time.perf_counter() - t0
    row["stages"] = dict(STAGE_TIMES)
    return row


def report(name: str, rows: list[dict[str, Any]]) -> None:
    good = [r for r in rows if r["ok"]]
    print(f"\n== {name}: {len(good)}/{len(rows)} succeeded")
    for r in rows:
        if not r["ok"]:
            print(f"   seed {r['seed']}: {r['error']}")
        elif "losses" in r:
            lost = ", ".join(f"{k} {v:.3f}" for k, v in r["losses"].items())
            ious = " ".join(
                f"{what} {r[key]:.3f}"
                for what, key in (("IoU", "iou"), ("after crop", "iou_after_crop"))
                if r.get(key) is not None
            )
            taps = f"; {r['corrections']} contacts added" if r.get("corrections") else ""
            print(
                f"   seed {r['seed']}: coverage {r['coverage']:.3f} off-target "
                f"{r['off_target_m2'] * 1e4:.1f} cm² {ious}{taps}; lost: {lost}"
            )
    done = [r for r in rows if "coverage" in r]
    if not done:
        return
    cov = np.array([r["coverage"] for r in done])
    length = np.array([r["length_m"] for r in done])
    off = np.array([r["off_target_m2"] for r in done])
    print(
        f"   coverage median {np.median(cov):.3f} min {cov.min():.3f} (>= 0.95: "
        f"{int((cov >= 0.95).sum())}/{len(cov)}); off-target median {np.median(off) * 1e4:.1f} "
        f"cm², max {off.max() * 1e4:.1f} cm²; excluded contact in "
        f"{sum(bool(r['excluded_contact']) for r in done)} runs; contacts added where the "
        f"inliers left the target out in {sum(bool(r.get('corrections')) for r in done)} runs"
    )
    reach = [r for r in done if r.get("reachable") is not None]
    if reach:

        def med_min(key: str) -> str:
            v = np.array([r[key] for r in reach if r.get(key) is not None], dtype=float)
            return f"{np.median(v):.3f} (min {v.min():.3f})" if len(v) else "-"

        causes: dict[str, list[float]] = defaultdict(list)
        for r in reach:
            for c in planning.CAUSES:
                causes[c].append(r["unreachable"].get(c, 0.0))
        lost = ", ".join(f"{c} {np.median(v):.3f}" for c, v in causes.items() if max(v) >= 0.001)
        print(
            f"   in reach (planned region) median {med_min('reachable')}; planned path "
            f"{med_min('planned')} of the region, {med_min('planned_coverage')} of the target; "
            f"executed coverage {np.median(cov):.3f} (min {cov.min():.3f}); out of reach by "
            f"cause (median): {lost or 'none'}"
        )
    print(
        f"   path length median {np.median(length):.2f} m, range {length.min():.2f}-"
        f"{length.max():.2f} m (spread {(length.max() - length.min()) / np.median(length):.1%})"
    )
    m = [r["metrics"] for r in done if r["metrics"]]
    if m:

        def col(key: str) -> np.ndarray:
            return np.array([np.nan if x[key] is None else x[key] for x in m], dtype=float)

        gmin, gmax = col("gap_min_m"), col("gap_max_m")
        print(
            f"   passes {np.median(col('n_passes')):.0f} (ideal {np.median(col('ideal_passes')):.0f}, "
            f"fill {np.median(col('n_fill_passes')):.0f}); gaps {np.nanmin(gmin) * 1000:.1f}-"
            f"{np.nanmax(gmax) * 1000:.1f} mm (largest within-run spread "
            f"{np.nanmax(gmax - gmin) * 1000:.1f} mm; nominal {m[0]['spacing_m'] * 1000:.0f} mm); "
            f"repeated lines {int(np.nansum(col('repeated_lines')))}; multiple coverage median "
            f"{np.median(col('multiple_coverage_fraction')):.2f}; contact / (area/spacing) "
            f"{np.nanmin(col('contact_length_ratio')):.3f}-{np.nanmax(col('contact_length_ratio')):.3f}"
        )
    stages: dict[str, list[float]] = defaultdict(list)
    for r in rows:
        for k, v in r["stages"].items():
            stages[k].append(v)
    print(
        "   median wall time per stage: "
        + ", ".join(f"{k} {np.median(v):.2f} s" for k, v in stages.items())
        + f"; run {np.median([r['wall_s'] for r in rows]):.1f} s"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20, help="seeds 0..N-1 per case")
    parser.add_argument("--quick", action="store_true", help="3 seeds, sampled contacts only")
    parser.add_argument("--only", default=None, help="run only cases whose name contains this")
    parser.add_argument("--seed-list", default=None, help="comma-separated seeds (not 0..N-1)")
    parser.add_argument(
        "--losses",
        action="store_true",
        help="per seed: IoU and the target share lost in segmentation, crop, clean, planning, "
        "execution",
    )
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    install_timers()
    seeds: list[int] = list(range(3 if args.quick else args.seeds))
    if args.seed_list:
        seeds = [int(x) for x in args.seed_list.split(",")]
    total = ok = 0
    for workpiece, region, sensor, demonstrate in cases(args.quick):
        name = f"{workpiece}/{region} {sensor} {'demonstrated' if demonstrate else 'sampled'}"
        if args.only and args.only not in name:
            continue
        rows = [run_case(workpiece, region, sensor, demonstrate, s, args.losses) for s in seeds]
        report(name, rows)
        total += len(rows)
        ok += sum(r["ok"] for r in rows)
    print(f"\nall cases: {ok}/{total} runs succeeded ({ok / max(total, 1):.1%})")


if __name__ == "__main__":
    main()
