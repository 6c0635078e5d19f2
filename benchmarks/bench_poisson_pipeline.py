"""`benchmarks/bench_pipeline.py` with the Poisson cell rule of the task chosen, to compare the
whole task (coverage, validation, stage times) under the previous rule and the current one in
the same conditions.

Run on demand: ``MUJOCO_GL=egl PYTHONPATH=. .venv/bin/python benchmarks/bench_poisson_pipeline.py
--rule previous|current [bench_pipeline options, e.g. --only chair --seeds 3]``.

``previous`` = an eighth of the pad radius without subdivision (the default until
2026-12-15 06:30 UTC); ``quarter-1`` / ``quarter-2`` = a quarter with one / two
subdivisions; ``current`` = `segmentation.task_cell_m` and
`segmentation.TASK_SUBDIVISIONS` as they are. The rule is set for this process only, by the
two module constants `TaskModel.surface` reads (`CELL_TOOL_FRACTION`, `TASK_SUBDIVISIONS`).
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import segmentation  # noqa: E402
import segmentation.surface_reconstruct as surface_reconstruct  # noqa: E402

RULES = {"previous": (0.125, 0), "quarter-1": (0.25, 1), "quarter-2": (0.25, 2), "current": None}


def main() -> None:
    args = sys.argv[1:]
    if "--rule" not in args or args.index("--rule") + 1 >= len(args):
        raise SystemExit(f"usage: bench_poisson_pipeline.py --rule {{{'|'.join(RULES)}}} [...]")
    i = args.index("--rule")
    rule = args[i + 1]
    if rule not in RULES:
        raise SystemExit(f"--rule must be one of {', '.join(RULES)}; got {rule!r}")
    del args[i : i + 2]
    chosen = RULES[rule]
    if chosen is not None:
        surface_reconstruct.CELL_TOOL_FRACTION, segmentation.TASK_SUBDIVISIONS = chosen
    print(
        f"# Poisson cell rule {rule}: pad radius x {surface_reconstruct.CELL_TOOL_FRACTION}, "
        f"{segmentation.TASK_SUBDIVISIONS} subdivisions",
        flush=True,
    )
    import bench_pipeline

    sys.argv = ["bench_pipeline.py", *args]
    bench_pipeline.main()


if __name__ == "__main__":
    main()
