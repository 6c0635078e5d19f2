"""``surfstudy demo``: the main job on the built-in default.

For now (until the study runner with simulated participants lands) the demo is the chair of
the paper's second study: the whole programming task through `TaskModel` — a scan, contact
points a person would give on the target area, Algorithm 1, the Poisson surface cropped to
the target, the raster path, its validation on the MuJoCo robot — and then the statistical
report of the shipped example responses (20 participants x 5 conditions, seeded synthetic data
shaped like the chair study: `tests/data/make_example_responses.py`). Everything is written to
``--out``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE_RESPONSES = ROOT / "tests" / "data" / "example_responses.csv"
EXAMPLE_OUTCOMES = ROOT / "tests" / "data" / "example_outcomes.csv"
EXAMPLE_HYPOTHESES = ROOT / "tests" / "data" / "example_hypotheses.yaml"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Define the options of ``surfstudy demo``."""
    parser.add_argument("--out", default="out/demo", metavar="DIR", help="output folder")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--workpiece", default="chair", help="built-in workpiece (default chair)")


def run(args: argparse.Namespace) -> int:
    """Run the demo; returns the exit status."""
    from analysis import cli as analysis_cli
    from interfaces.pipeline import run_pipeline
    from interfaces.task import TaskConfig

    out = Path(args.out)
    pipe_dir = out / "pipeline"
    print(
        f"[1/2] programming task on the {args.workpiece} (segment, surface, crop, plan, validate)"
    )
    result = run_pipeline(
        workpiece=args.workpiece, config=TaskConfig(seed=args.seed), out_dir=pipe_dir
    )
    s = result.summary
    (pipe_dir / "result.json").write_text(json.dumps(s.to_dict(), indent=2) + "\n")
    print("      " + s.line())
    print(f"      wrote {pipe_dir / 'result.json'} and {pipe_dir / 'cell.png'}")

    if not EXAMPLE_RESPONSES.exists():
        raise FileNotFoundError(
            f"the example responses {EXAMPLE_RESPONSES} are missing; run the demo from a "
            "checkout of the repository"
        )
    print("[2/2] statistical report of the example study responses")
    parser = argparse.ArgumentParser(prog="surfstudy analyze")
    analysis_cli.add_arguments(parser)
    argv = [str(EXAMPLE_RESPONSES), "--out", str(out / "report")]
    if EXAMPLE_OUTCOMES.exists():
        argv += ["--outcomes", str(EXAMPLE_OUTCOMES)]
    if EXAMPLE_HYPOTHESES.exists():
        argv += ["--hypotheses", str(EXAMPLE_HYPOTHESES)]
    code = int(analysis_cli.run(parser.parse_args(argv)) or 0)
    print(f"      open {out / 'report' / 'report.html'}")
    return code
