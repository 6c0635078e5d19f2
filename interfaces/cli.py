"""``surfstudy pipeline``: segmentation -> Poisson surface -> crop -> path -> MuJoCo validation."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - annotations only; the pipeline loads MuJoCo
    from interfaces.pipeline import PipelineSummary

#: exit status when the path was planned but failed its validation (result.json is written)
EXIT_VALIDATION_FAILED = 3
#: upper bound of --iterations: Algorithm 1 converges in hundreds; more is a typo
MAX_ITERATIONS = 100_000

DEFAULTS: dict[str, Any] = {
    "k": 8,
    "sensor": "rgbd",
    "iterations": 200,
    "force": 10.0,
    "units": "m",
}

EPILOG = f"""\
exit status:
  0    the path was planned and passed its validation
  2    bad input, or a step that cannot run (the message says which and why)
  {EXIT_VALIDATION_FAILED}    the path was planned but failed validation (unreachable poses, a collision,
       contact with an excluded region, or joint speeds over the limit); result.json is
       still written and the failed checks are named on stderr
  130  interrupted (Ctrl-C)"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Define the options of ``surfstudy pipeline``."""
    parser.epilog = EPILOG
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    d = DEFAULTS
    # fmt: off
    parser.add_argument("cloud", nargs="?", metavar="CLOUD", help="your point cloud (.ply .pcd .xyz .csv .npy) instead of --workpiece")
    parser.add_argument("--workpiece", metavar="NAME", help="a built-in workpiece: box, chair, test_object")
    parser.add_argument("--region", metavar="NAME", help="for --workpiece: target region (default: the workpiece's default target)")
    src = parser.add_mutually_exclusive_group()
    src.add_argument("--contacts", metavar="FILE", help="contact points (k, 3) in the formats of CLOUD")
    src.add_argument("--demonstrate", action="store_true", help="for --workpiece: record the contact points by simulated hand-guiding of the robot")
    parser.add_argument("--k", type=int, help=f"for --workpiece: contact points placed as a person would (default {d['k']})")
    parser.add_argument("--sensor", help=f"for --workpiece: sensor imitated, rgbd or hmd (default {d['sensor']})")
    parser.add_argument("--tool", metavar="NAME", help="finishing tool (default: the workpiece's default tool, else orbital125; `surfstudy tools` lists them)")
    parser.add_argument("--units", choices=("m", "cm", "mm"), help=f"for CLOUD: unit of the cloud, contact, polygon and --crop-box coordinates (default {d['units']})")
    parser.add_argument("--tau", type=float, default=0.005, help="inlier threshold in metres (default 0.005; below a tenth of the cloud's size)")
    parser.add_argument("--iterations", type=int, help=f"Algorithm 1 iterations, 1 to {MAX_ITERATIONS} (default {d['iterations']})")
    parser.add_argument("--refit-rounds", type=int, default=1, help="refits of an accepted model to its inliers (default 1 = Algorithm 1; 3 = LO-RANSAC-style)")
    parser.add_argument("--feed", type=float, default=0.05, help="feed rate along the path in m/s (default 0.05)")
    parser.add_argument("--force", type=float, help=f"commanded tool force in N, up to the tool's maximum (default {d['force']:g})")
    parser.add_argument("--labels", metavar="FILE", help="for CLOUD: per-point target/excluded/other labels (.txt .csv .npy), for the crop and the IoU")
    parser.add_argument("--polygon", metavar="FILE", help="for CLOUD: vertices (P, 3) on the object outlining the target, instead of --labels")
    parser.add_argument("--crop-box", nargs=6, type=float, metavar=("XMIN", "YMIN", "ZMIN", "XMAX", "YMAX", "ZMAX"),
                        help="for CLOUD: keep only the surface inside this axis-aligned box")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder for result.json and cell.png")
    parser.add_argument("--no-render", action="store_true", help="skip cell.png")
    # fmt: on


def _given(args: argparse.Namespace, flags: dict[str, str]) -> list[str]:
    """The flags (of ``{flag: attribute}``) the user gave: options default to None/False."""
    return [flag for flag, attr in flags.items() if getattr(args, attr) not in (None, False)]


def check_options(args: argparse.Namespace) -> None:
    """Refuse options that do not apply to the chosen input, and values out of bounds.

    Raises TaskError naming the option, what was given and what is accepted.
    """
    from interfaces.task import TaskError

    if args.cloud is not None and args.workpiece is not None:
        raise TaskError("give either CLOUD or --workpiece, not both")
    if args.cloud is None and args.workpiece is None:
        raise TaskError("give a point-cloud file CLOUD or --workpiece NAME")
    if args.workpiece is not None:
        wrong = _given(
            args,
            {
                "--crop-box": "crop_box",
                "--labels": "labels",
                "--polygon": "polygon",
                "--units": "units",
            },
        )
        if wrong:
            raise TaskError(
                f"{', '.join(wrong)} appl{'ies' if len(wrong) == 1 else 'y'} to a point-cloud "
                "file CLOUD, not to --workpiece"
            )
        if args.k is not None and (args.contacts is not None or args.demonstrate):
            other = "--contacts" if args.contacts is not None else "--demonstrate"
            raise TaskError(
                f"--k sets how many contact points are sampled; it does not apply with {other}"
            )
    else:
        wrong = _given(
            args,
            {
                "--region": "region",
                "--sensor": "sensor",
                "--k": "k",
                "--demonstrate": "demonstrate",
            },
        )
        if wrong:
            raise TaskError(
                f"{', '.join(wrong)} appl{'ies' if len(wrong) == 1 else 'y'} to a built-in "
                "--workpiece, not to a point-cloud file CLOUD"
            )
    if args.k is not None and args.k < 1:
        raise TaskError(f"--k must be a positive number of contact points; got {args.k}")
    if args.iterations is not None and not 1 <= args.iterations <= MAX_ITERATIONS:
        raise TaskError(
            f"--iterations must be between 1 and {MAX_ITERATIONS}; got {args.iterations}"
        )
    if not args.tau > 0:
        raise TaskError(f"--tau must be > 0 metres; got {args.tau:g}")
    if not args.feed > 0:
        raise TaskError(f"--feed must be > 0 m/s; got {args.feed:g}")


def _tool_name(args: argparse.Namespace) -> str:
    """--tool, else the built-in workpiece's default tool, else the default tool."""
    import workpieces
    from interfaces.task import TaskError

    if args.tool is not None:
        try:
            return workpieces.get_tool(args.tool).name
        except workpieces.ToolError as err:
            raise TaskError(f"--tool: {err}") from None
    if args.workpiece is not None:
        return workpieces.get(args.workpiece).default_tool
    return workpieces.DEFAULT_TOOL


def _check_force(force: float, tool_name: str) -> None:
    import workpieces
    from interfaces.task import TaskError

    tool = workpieces.get_tool(tool_name)
    if not 0 < force <= tool.max_force_n:
        raise TaskError(
            f"--force must be > 0 and at most {tool.max_force_n:g} N, the most the {tool.label} "
            f"({tool.name}) takes; got {force:g} N"
        )


def explain_failures(summary: PipelineSummary) -> str:
    """What failed in the validation, in the user's terms (one clause per failed check)."""
    v = summary.validation
    why = {
        "reach": f"reach: {len(v['unreachable_indices'])} of {v['n_poses']} poses are out "
        "of the arm's reach",
        "collision": f"collision: the arm or tool touches the cell in {v['n_collision_steps']} "
        "simulation steps",
        "excluded_region": "excluded_region: the pad touches a region marked not to process",
        "joint_speed": f"joint_speed: joints reach {v['joint_speed_max_fraction']:.2f}x their "
        "speed limit (lower --feed)",
    }
    return "; ".join(why.get(name, name) for name in summary.failed_checks) or "see result.json"


def run(args: argparse.Namespace) -> int:
    """Run ``surfstudy pipeline``; returns the exit status (see EPILOG)."""
    import segmentation
    from interfaces.pipeline import check_out_dir, run_pipeline
    from interfaces.task import TaskConfig, TaskError

    check_options(args)
    tool = _tool_name(args)  # also checks the workpiece name
    force = DEFAULTS["force"] if args.force is None else args.force
    _check_force(force, tool)
    out = check_out_dir(args.out)
    units = args.units or DEFAULTS["units"]
    scale = segmentation.unit_scale(units)
    contacts = None
    if args.contacts is not None:
        contacts = segmentation.load_point_cloud(args.contacts) * scale
    crop_box = None
    if args.crop_box:
        lo, hi = np.asarray(args.crop_box[:3]) * scale, np.asarray(args.crop_box[3:]) * scale
        if not (hi > lo).all():
            raise TaskError(f"--crop-box needs XMAX > XMIN etc.; got min {lo}, max {hi}")
        crop_box = segmentation.Box3D(center=(lo + hi) / 2, half_extents=(hi - lo) / 2)
    result = run_pipeline(
        workpiece=args.workpiece,
        region=args.region,
        cloud=args.cloud,
        units=units,
        contacts=contacts,
        demonstrate=args.demonstrate,
        k=DEFAULTS["k"] if args.k is None else args.k,
        sensor=args.sensor or DEFAULTS["sensor"],
        iterations=args.iterations or DEFAULTS["iterations"],
        config=TaskConfig(
            tau=args.tau,
            seed=args.seed,
            tool=tool,
            force_n=force,
            feed_m_s=args.feed,
            refit_rounds=args.refit_rounds,
        ),
        crop_box=crop_box,
        labels=args.labels,
        polygon=args.polygon,
        out_dir=out,
        render=not args.no_render,
    )
    s = result.summary
    (out / "result.json").write_text(json.dumps(s.to_dict(), indent=2) + "\n")
    print(s.line())
    if s.coverage_note:
        print(f"coverage below the goal: {s.coverage_note}")
    print(f"wrote {out / 'result.json'}" + (f" and {s.image}" if s.image else ""))
    if not s.ok:
        print(
            f"surfstudy pipeline: validation failed ({explain_failures(s)}); "
            f"exit status {EXIT_VALIDATION_FAILED}",
            file=sys.stderr,
        )
        return EXIT_VALIDATION_FAILED
    return 0
