"""Speed of the simulated study: `surfstudy demo` (chair, 5 interfaces) for 5, 10, 20 participants.

Run on demand (not part of the test suite):

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_demo.py [--participants 5 10 20] [--workers 2]

Prints, per N, the wall time of simulating the study (issue 8: 20 participants = 100 sessions
in <= 3 min on the 2-core machine; time linear in N) and, from a single-process run of the
smallest N, where the time goes (scan, segmentation, Poisson, planning, MuJoCo demonstration
and validation, answers, analysis). Baseline, measured in the same run: one chair pipeline
(`interfaces.run_pipeline`, the old demo's task), so a session's cost reads as a multiple of it.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
PROTOCOL = ROOT / "protocols" / "chair_sanding.yaml"


@contextmanager
def timed_calls() -> Iterator[dict[str, float]]:
    """Accumulate the wall time of the task core's stages (in this process) while active."""
    import planning
    import robot
    import segmentation
    import study.simulated.behaviour as behaviour
    import workpieces.workpiece as wpmod

    totals: dict[str, float] = defaultdict(float)
    patches: list[tuple[Any, str, Any]] = []

    def wrap(owner: Any, name: str, label: str) -> None:
        original = getattr(owner, name)

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                totals[label] += time.perf_counter() - t0

        patches.append((owner, name, original))
        setattr(owner, name, timed)

    wrap(wpmod.Workpiece, "scan", "scan")
    wrap(segmentation.ContactPointSegmenter, "step", "segmentation")
    wrap(segmentation, "reconstruct_surface", "poisson")
    wrap(planning, "raster_path", "planning")
    wrap(robot, "record_demonstration", "mujoco demonstration")
    wrap(robot, "validate", "mujoco validation")
    wrap(behaviour, "answer_questionnaire", "answers")
    try:
        yield totals
    finally:
        for owner, name, original in reversed(patches):
            setattr(owner, name, original)


def simulate(n: int, workers: int, seed: int, quiet: bool = True) -> tuple[float, Path]:
    from study.commands.simulate import prepare
    from study.runner import run_study

    tmp = Path(tempfile.mkdtemp(prefix=f"bench_demo_{n}_"))
    study_dir = prepare(None, str(PROTOCOL), str(tmp / "study"), n, seed)
    t0 = time.perf_counter()
    run_study(study_dir, workers=workers, progress=not quiet, seed=seed)
    return time.perf_counter() - t0, study_dir


def analyse(study_dir: Path) -> float:
    """Export and analyse the study as `surfstudy analyze DIR` does; returns its wall time."""
    from study.commands import analyze

    t0 = time.perf_counter()
    parser = argparse.ArgumentParser()
    analyze.add_arguments(parser)
    try:
        analyze.run(parser.parse_args([str(study_dir), "--out", str(study_dir.parent / "report")]))
    except Exception as exc:  # reported, not hidden: the timing of the rest still stands
        print(f"analysis failed: {type(exc).__name__}: {exc}")
    return time.perf_counter() - t0


def _baseline() -> float:
    from interfaces import TaskConfig, run_pipeline

    t0 = time.perf_counter()
    run_pipeline(workpiece="chair", config=TaskConfig(seed=0), render=False)
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--participants", type=int, nargs="+", default=[5, 10, 20])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--keep", action="store_true", help="keep the study directories")
    args = parser.parse_args(argv)

    base = _baseline()
    print(f"baseline: one chair pipeline (run_pipeline) {base:.2f} s")

    n0 = min(args.participants)
    with timed_calls() as totals:
        wall, study_dir = simulate(n0, 1, args.seed)
        totals["analysis"] += analyse(study_dir)
    sessions = 5 * n0
    print(
        f"\nwhere the time goes: {n0} participants = {sessions} sessions, 1 process, {wall:.1f} s"
    )
    accounted = 0.0
    for label, seconds in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"  {label:22s} {seconds:7.1f} s  ({seconds / sessions:5.2f} s/session)")
        accounted += seconds if label != "analysis" else 0.0
    print(f"  {'other (runner, edits)':22s} {wall - accounted:7.1f} s")
    print(f"  per session {wall / sessions:.2f} s = {wall / sessions / base:.2f} x baseline")
    if not args.keep:
        shutil.rmtree(study_dir.parent, ignore_errors=True)

    print(f"\nscaling, {args.workers} workers:")
    rows: list[tuple[int, float]] = []
    for n in args.participants:
        wall, study_dir = simulate(n, args.workers, args.seed)
        rows.append((n, wall))
        print(f"  N = {n:3d}: {wall:7.1f} s  ({wall / (5 * n):.2f} s/session)")
        if not args.keep:
            shutil.rmtree(study_dir.parent, ignore_errors=True)
    if len(rows) > 1:
        (n1, w1), (n2, w2) = rows[0], rows[-1]
        print(f"  time ratio {w2 / w1:.2f} for participant ratio {n2 / n1:.2f} (linear = equal)")
    n20 = [w for n, w in rows if n == 20]
    if n20:
        verdict = "meets" if n20[0] <= 180 else "misses"
        print(f"  20 participants: {n20[0]:.0f} s, {verdict} the 180 s goal")


if __name__ == "__main__":
    main()
