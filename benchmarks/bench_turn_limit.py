"""The tool turn limit's factor (robot/validation.py TURN_JOINT_FACTOR), measured over seeds.

Run on demand (not part of the test suite):

    MUJOCO_GL=egl PYTHONPATH=. .venv/bin/python benchmarks/bench_turn_limit.py [--seeds 12]
        [--factors 1.5,1.75,2.0,2.25,2.5] [--only sphere_cap]

`planning.curvature_feed` slows each in-contact segment to turn limit / curvature, with the turn
limit `robot.tool_turn_limit_rad_s()` = JOINT_SPEED_FRACTION x A4's datasheet speed /
TURN_JOINT_FACTOR. A smaller factor plans a faster feed on curved regions (the sphere_cap dome,
R 6 cm), which the joints may no longer hold. For each case and seed this runs the pipeline
(`interfaces.run_pipeline`, as bench_pipeline.py does), takes its path at the requested feed
(the curvature feed removed), re-plans the feed with each candidate factor and validates each on
a fresh cell (`robot.validate`, as the pipeline's validator). Printed per seed and factor: the
planned in-contact feed, the holdable / planned feed ratio (the feed the joints allowed in
contact over the planned one; the joint_speed check needs >= FEED_KEPT_FRACTION = 0.8), the
peak joint speed over its datasheet limit (must be <= 1), the simulated run time and the
verdict; "flat" is the path at the requested feed without curvature feed. The pipeline's own
validation (at the current factor) is printed too, as a check that the re-validation
reproduces it.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace
from typing import Any

import numpy as np

import interfaces
import planning
import robot
import workpieces
from interfaces.task import TaskConfig
from robot.arm import IIWA14
from robot.report import FEED_KEPT_FRACTION
from robot.validation import JOINT_SPEED_FRACTION, TURN_JOINT_FACTOR

#: (workpiece, region, demonstrate) of each case: the dome and the other curved regions.
CASES: tuple[tuple[str, str, bool], ...] = (
    ("test_object", "sphere_cap", False),
    ("test_object", "sphere_cap", True),
    ("test_object", "freeform", False),
    ("test_object", "freeform", True),
    ("chair", "seat_area", False),
)


def turn_limit(factor: float) -> float:
    """The turn limit (rad/s) `robot.tool_turn_limit_rad_s` gives with TURN_JOINT_FACTOR = factor."""
    return float(JOINT_SPEED_FRACTION * min(IIWA14.joint_velocity_rad_s) / factor)


def _row(rep: robot.ValidationReport, path: planning.ToolPath) -> dict[str, Any]:
    planned = path.planned_contact_feed_m_s
    return {
        "planned": planned,
        "kept": rep.feed_achieved_m_s / planned,
        "speed": rep.joint_speed_max_fraction,
        "joint": rep.joint_speed_worst_joint,
        "sim_s": rep.sim_time_s,
        "failed": rep.failed_checks,
        "slowed": rep.slowed_segments,
    }


def run_seed(
    workpiece: str,
    region: str,
    demonstrate: bool,
    seed: int,
    factors: list[float],
    flat_column: bool = True,
) -> dict[str, Any]:
    """The pipeline's run, then its path validated at each factor's planned feed and flat."""
    wp = workpieces.get(workpiece)
    config = TaskConfig(
        seed=seed, tau=workpieces.SENSORS["rgbd"].suggested_tau_m, tool=wp.default_tool
    )
    try:
        result = interfaces.run_pipeline(
            workpiece=workpiece,
            region=region,
            sensor="rgbd",
            demonstrate=demonstrate,
            config=config,
            render=False,
        )
    except ValueError as err:  # the run failed before validation: keep it, with the reason
        return {"seed": seed, "error": f"{type(err).__name__}: {err}"}
    task = result.task
    v = result.summary.validation
    out: dict[str, Any] = {
        "seed": seed,
        "pipeline": {
            "kept": v["feed_achieved_m_s"] / task.path.planned_contact_feed_m_s,
            "failed": tuple(v.get("failed_checks") or ()),
        },
    }
    flat = replace(task.path, segment_feed_m_s=None, feed_note="")
    plans: list[tuple[str, planning.ToolPath]] = [("flat", flat)] if flat_column else []
    plans += [
        (f"{f:g}", planning.curvature_feed(flat, max_turn_rad_s=turn_limit(f))) for f in factors
    ]
    for name, path in plans:
        cell = robot.build_cell(wp, seed=seed, tool=config.tool, target=region)
        rep = robot.validate(cell, path, force_n=config.force_n, target=region)
        out[name] = _row(rep, path)
    return out


def _cell(r: dict[str, Any]) -> str:
    verdict = "ok" if not r["failed"] else "FAIL " + "+".join(r["failed"])
    return (
        f"{r['planned']:.4f} m/s kept {r['kept']:.2f} A{r['joint']} {r['speed']:.2f}x "
        f"{r['sim_s']:.1f} s {verdict}"
    )


def print_seed(r: dict[str, Any], columns: list[str]) -> None:
    """One seed's lines (printed as soon as the seed is done)."""
    if "error" in r:
        print(f"   seed {r['seed']}: pipeline failed: {r['error']}", flush=True)
        return
    p = r["pipeline"]
    pv = "ok" if not p["failed"] else "FAIL " + "+".join(p["failed"])
    lines = [
        f"   seed {r['seed']}: pipeline (factor {TURN_JOINT_FACTOR:g}) kept {p['kept']:.2f} {pv}"
    ]
    lines += [f"      {c:>5}: {_cell(r[c])}" for c in columns]
    print("\n".join(lines), flush=True)


def report(rows: list[dict[str, Any]], columns: list[str]) -> None:
    """The summary per factor over the seeds whose pipeline ran."""
    good = [r for r in rows if "error" not in r]
    if not good:
        return
    print(
        f"   summary over {len(good)} seeds (kept = holdable / planned feed, needs >= {FEED_KEPT_FRACTION}):"
    )
    for c in columns:
        planned = np.array([r[c]["planned"] for r in good])
        kept = np.array([r[c]["kept"] for r in good])
        speed = np.array([r[c]["speed"] for r in good])
        sim = np.array([r[c]["sim_s"] for r in good])
        js = sum("joint_speed" not in r[c]["failed"] for r in good)
        ok = sum(not r[c]["failed"] for r in good)
        worst = good[int(np.argmin(kept))]["seed"]
        print(
            f"      {c:>5}: planned feed median {np.median(planned):.4f} m/s "
            f"({planned.min():.4f}-{planned.max():.4f}); kept median {np.median(kept):.2f} "
            f"min {kept.min():.2f} (seed {worst}); peak joint speed max {speed.max():.2f}x; "
            f"joint_speed passes {js}/{len(good)}, all checks {ok}/{len(good)}; "
            f"sim time median {np.median(sim):.1f} s"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=12, help="seeds 0..N-1 per case")
    parser.add_argument(
        "--factors", default="1.5,1.75,2.0,2.25,2.5", help="comma-separated candidate factors"
    )
    parser.add_argument("--only", default=None, help="run only cases whose name contains this")
    parser.add_argument("--no-flat", action="store_true", help="skip the flat-feed column")
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    factors = [float(x) for x in args.factors.split(",")]
    columns = ([] if args.no_flat else ["flat"]) + [f"{f:g}" for f in factors]
    print(
        "turn limits: "
        + ", ".join(f"factor {f:g}: {turn_limit(f):.3f} rad/s" for f in factors)
        + f" (current TURN_JOINT_FACTOR {TURN_JOINT_FACTOR:g})"
    )
    for workpiece, region, demonstrate in CASES:
        name = f"{workpiece}/{region} rgbd {'demonstrated' if demonstrate else 'sampled'}"
        if args.only and args.only not in name:
            continue
        t0 = time.perf_counter()
        print(f"\n== {name}", flush=True)
        rows = []
        for s in range(args.seeds):
            rows.append(run_seed(workpiece, region, demonstrate, s, factors, not args.no_flat))
            print_seed(rows[-1], columns)
        report(rows, columns)
        print(f"   ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
