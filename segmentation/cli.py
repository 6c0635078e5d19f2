"""``surfstudy segment``: fit a surface model to a point cloud guided by contact points.

Either a point-cloud file (``CLOUD``, with ``--contacts``) or a built-in workpiece
(``--workpiece``/``--region``): the workpiece is scanned with the chosen sensor, ``--k``
contact points are placed in the region as a person would (unless ``--contacts`` is given) and
the IoU of the object inliers with the ground-truth region is reported.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from segmentation.errors import SegmentationError
from segmentation.io import load_point_cloud
from segmentation.primitives import PRIMITIVES
from segmentation.result import SegmentationResult
from segmentation.segmenter import DEFAULT_PRIMITIVES, ContactPointSegmenter
from segmentation.units import (
    UNITS,
    check_contacts_near_cloud,
    check_table_top,
    check_tau,
    extent_m,
    unit_scale,
)

#: upper bound of --iterations: Algorithm 1 converges in hundreds; more is a typo
MAX_ITERATIONS = 100_000

DEFAULTS: dict[str, Any] = {"sensor": "rgbd", "k": 10, "units": "m"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Define the options of ``surfstudy segment``."""
    d = DEFAULTS
    # fmt: off
    parser.add_argument("cloud", nargs="?", metavar="CLOUD", help="point cloud (.ply .pcd .xyz .csv .npy)")
    parser.add_argument("--workpiece", metavar="NAME", help="a built-in workpiece instead of CLOUD")
    parser.add_argument("--region", metavar="NAME", help="for --workpiece: target region (default: its default target)")
    parser.add_argument("--contacts", metavar="FILE", help="contact points (k, 3), same formats as CLOUD")
    parser.add_argument("--units", choices=tuple(UNITS), help=f"for CLOUD: unit of the cloud and contact coordinates (default {d['units']})")
    parser.add_argument("--tau", type=float, default=0.005, metavar="T", help="inlier threshold in metres (default 0.005; below a tenth of the cloud's size)")
    parser.add_argument("--iterations", type=int, default=100, metavar="N", help=f"iterations of Algorithm 1, 1 to {MAX_ITERATIONS} (default 100)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    parser.add_argument("--refit-rounds", type=int, default=1, metavar="R",
                        help="refits of an accepted model to its inliers (default 1 = Algorithm 1; 3 = LO-RANSAC-style)")
    parser.add_argument("--primitives", default=",".join(DEFAULT_PRIMITIVES), metavar="LIST",
                        help=f"comma-separated shape primitives (default {','.join(DEFAULT_PRIMITIVES)})")
    parser.add_argument("--sensor", metavar="rgbd|hmd", help=f"for --workpiece: sensor imitated (default {d['sensor']})")
    parser.add_argument("--k", type=int, metavar="K", help=f"for --workpiece: contact points sampled (default {d['k']})")
    parser.add_argument("--tool", metavar="NAME", help="finishing tool the surface is for, reported with the result (default: the workpiece's, else orbital125; `surfstudy tools`)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")
    parser.add_argument("--mask", metavar="OUT.npy", help="write the object-inlier mask (N,) bool (.npy is appended if missing)")
    # fmt: on


def _check_options(args: argparse.Namespace) -> None:
    """Refuse options that do not apply to the chosen input, and values out of bounds."""
    if args.cloud and args.workpiece:
        raise SegmentationError("give either CLOUD or --workpiece, not both")
    if not args.cloud and not args.workpiece:
        raise SegmentationError("give a point cloud file CLOUD or --workpiece NAME")
    if args.cloud:
        if not args.contacts:
            raise SegmentationError("CLOUD needs --contacts FILE with the contact points (k, 3)")
        flags = {"--region": args.region, "--sensor": args.sensor, "--k": args.k}
        wrong = [flag for flag, value in flags.items() if value is not None]
        if wrong:
            raise SegmentationError(
                f"{', '.join(wrong)} appl{'ies' if len(wrong) == 1 else 'y'} to a built-in "
                "--workpiece, not to a point cloud file CLOUD"
            )
    else:
        if args.units is not None:
            raise SegmentationError(
                "--units applies to a point cloud file CLOUD, not to --workpiece"
            )
        if args.k is not None and args.contacts:
            raise SegmentationError(
                "--k sets how many contact points are sampled; it does not apply with --contacts"
            )
        if args.k is not None and args.k < 1:
            raise SegmentationError(
                f"--k must be a positive number of contact points; got {args.k}"
            )
    if not 1 <= args.iterations <= MAX_ITERATIONS:
        raise SegmentationError(
            f"--iterations must be between 1 and {MAX_ITERATIONS}; got {args.iterations}"
        )


def _mask_path(mask: str) -> Path:
    """The file ``np.save`` writes for ``--mask`` (it appends .npy), checked writable now."""
    path = Path(mask)
    if path.suffix != ".npy":
        path = path.with_name(path.name + ".npy")
    if path.is_dir():
        raise SegmentationError(f"--mask: {str(path)!r} is a folder; give a file name")
    parent = path.parent
    if not parent.is_dir():
        raise SegmentationError(f"--mask: folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise SegmentationError(f"--mask: {str(path)!r} cannot be written (permission denied)")
    return path


def _tool(args: argparse.Namespace, default: str | None) -> str:
    """--tool, else ``default`` (the workpiece's), else the default tool."""
    import workpieces

    try:
        return workpieces.get_tool(args.tool or default or workpieces.DEFAULT_TOOL).name
    except workpieces.ToolError as err:
        raise SegmentationError(f"--tool: {err}") from None


def _params(result: SegmentationResult) -> dict[str, Any]:
    if result.params is None:
        return {}
    out: dict[str, Any] = {}
    for f in dataclasses.fields(result.params):  # type: ignore[arg-type]
        value = getattr(result.params, f.name)
        out[f.name] = value.tolist() if isinstance(value, np.ndarray) else value
    return out


def _iou(mask: np.ndarray, truth: np.ndarray) -> float:
    union = int(np.count_nonzero(mask | truth))
    return float(np.count_nonzero(mask & truth) / union) if union else 0.0


def run(args: argparse.Namespace) -> int:
    """Run ``surfstudy segment``; returns the exit status."""
    _check_options(args)
    primitives = tuple(p.strip() for p in str(args.primitives).split(",") if p.strip())
    for name in primitives:
        if name not in PRIMITIVES:
            raise SegmentationError(
                f"--primitives: unknown primitive {name!r}; known: {', '.join(PRIMITIVES)}"
            )
    mask_path = _mask_path(args.mask) if args.mask else None
    report: dict[str, Any] = {}
    truth: dict[str, np.ndarray] = {}
    if args.cloud:
        units = args.units or DEFAULTS["units"]
        scale = unit_scale(units)
        points = load_point_cloud(args.cloud) * scale
        check_table_top(points, units=units, what=f"CLOUD {str(args.cloud)!r}")
        contacts = load_point_cloud(args.contacts) * scale
        report.update(cloud=str(args.cloud), units=units, tool=_tool(args, None))
    else:
        import workpieces

        wp = workpieces.get(args.workpiece)
        region = args.region or wp.default_target
        if region not in wp.targets:
            raise SegmentationError(
                f"--region: {region!r} is not a target region of workpiece {wp.name!r}; "
                f"targets: {', '.join(wp.targets)}"
            )
        sensor = args.sensor or DEFAULTS["sensor"]
        if sensor not in workpieces.SENSORS:
            raise SegmentationError(
                f"--sensor: unknown sensor {sensor!r}; known: {', '.join(workpieces.SENSORS)}"
            )
        tool = _tool(args, wp.default_tool)
        scan = wp.scan(sensor, seed=args.seed)
        points = scan.points
        if args.contacts:
            contacts = load_point_cloud(args.contacts)
        else:
            contacts = wp.sample_contacts(region, args.k or DEFAULTS["k"], seed=args.seed)
        truth[region] = scan.mask(region)
        surface = wp.smooth_surface(region)
        if surface != region:
            truth[surface] = scan.mask(surface)
        report.update(workpiece=wp.name, region=region, sensor=sensor, tool=tool)
    check_tau(args.tau, extent_m(points), what="--tau")
    contacts = check_contacts_near_cloud(contacts, points)

    seg = ContactPointSegmenter(
        points, tau=args.tau, primitives=primitives, seed=args.seed, refit_rounds=args.refit_rounds
    )
    seg.add_contact_points(contacts)
    result = seg.step(iterations=args.iterations)
    report.update(
        points=int(points.shape[0]),
        contact_points=int(contacts.shape[0]),
        model=result.model,
        params=_params(result),
        score=result.score,
        object_inliers=int(result.object_inliers.sum()),
        contact_inliers=int(result.contact_inliers.sum()),
        iterations=result.iteration,
        unfittable=dict(result.unfittable),
    )
    if truth:
        report["iou"] = {name: _iou(result.object_inliers, m) for name, m in truth.items()}
    if mask_path is not None:
        np.save(mask_path, result.object_inliers)
        report["mask"] = str(mask_path)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(_text(report))
    return 0


def _text(report: dict[str, Any]) -> str:
    source = report.get("cloud") or (
        f"workpiece {report['workpiece']} ({report['sensor']} scan), region {report['region']}"
    )
    lines = [
        f"source:          {source}",
        f"points:          {report['points']} object, {report['contact_points']} contact",
        f"tool:            {report['tool']}",
        f"model:           {report['model'] or 'none (no primitive could be fitted)'}",
    ]
    for key, value in report["params"].items():
        shown = (
            json.dumps(np.round(np.asarray(value, dtype=float), 6).tolist())
            if isinstance(value, list)
            else f"{value:.6g}"
        )
        lines.append(f"  {key + ':':<15}{shown}")
    lines += [
        f"score (eq. 1):   {report['score']:.4f}",
        f"inliers:         {report['object_inliers']} object, {report['contact_inliers']} contact",
        f"iterations:      {report['iterations']}",
    ]
    for name, why in report["unfittable"].items():
        lines.append(f"unfittable:      {name}: {why}")
    for name, iou in report.get("iou", {}).items():
        lines.append(f"IoU with {name + ':':<7} {iou:.3f}")
    if "mask" in report:
        lines.append(f"mask written:    {report['mask']}")
    return "\n".join(lines)
