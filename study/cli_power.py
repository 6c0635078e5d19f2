"""``surfstudy power``: how many participants the protocol's hypotheses need (simulated)."""

from __future__ import annotations

import argparse
from pathlib import Path

from study.cli import CommandError


def _ints(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated integers such as 10,20,30; got {text!r}"
        ) from None


def _floats(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers such as 0.5,1.0; got {text!r}"
        ) from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Define the options of ``surfstudy power``."""
    parser.add_argument("protocol", metavar="PROTOCOL", help="a study protocol (YAML)")
    parser.add_argument(
        "--participants",
        type=_ints,
        default=(10, 15, 20, 30, 40),
        metavar="N,N,...",
        help="study sizes to simulate (default 10,15,20,30,40)",
    )
    parser.add_argument(
        "--replicates",
        type=int,
        default=500,
        metavar="R",
        help="simulated studies per N and effect scale (default 500)",
    )
    parser.add_argument("--seed", type=int, default=0, help="master seed (default 0)")
    parser.add_argument(
        "--effect-scale",
        type=_floats,
        default=(1.0,),
        metavar="S,S,...",
        help="multipliers of the condition effects of the response model (default 1.0)",
    )
    parser.add_argument(
        "--profiles",
        type=int,
        default=None,
        metavar="P",
        help="simulated participant profiles run on the task core (default: the largest N)",
    )
    parser.add_argument(
        "--executor",
        choices=("local", "dask"),
        default="local",
        help="local process pool or a Dask distributed cluster",
    )
    parser.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        default=None,
        help="Dask scheduler address (default: a LocalCluster)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=1,
        metavar="W",
        help="processes (local) or LocalCluster workers (dask); default 1",
    )
    parser.add_argument(
        "--chunk",
        type=int,
        default=50,
        metavar="C",
        help="replicates per task and file (default 50)",
    )
    parser.add_argument(
        "--all-measures",
        action="store_true",
        help="analyse every measure, not only those of the hypotheses",
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="output directory (default power-<protocol name>); re-run to resume",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress messages")


def run(args: argparse.Namespace) -> int:
    """Run or resume the sweep, write its outputs, print the power table."""
    from study.power import PowerSettings, run_power, write_outputs
    from study.power.executors import ExecutorError
    from study.power.report import format_table, n_text, recommend
    from study.power.sweep import stderr_progress

    if args.workers < 1:
        raise CommandError(f"--workers must be >= 1; got {args.workers}")
    out = Path(args.out) if args.out else Path(f"power-{Path(args.protocol).stem}")
    settings = PowerSettings(
        protocol=Path(args.protocol),
        participants=tuple(args.participants),
        replicates=args.replicates,
        out=out,
        seed=args.seed,
        effect_scales=tuple(args.effect_scale),
        profiles=args.profiles,
        chunk=args.chunk,
        all_measures=args.all_measures,
    )
    try:
        result = run_power(
            settings,
            executor=args.executor,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=None if args.quiet else stderr_progress,
        )
    except ExecutorError as exc:
        raise CommandError(str(exc)) from None
    paths = write_outputs(result, args.executor)
    print(format_table(result.table))
    rec = recommend(result.table)
    largest = max(settings.participants)
    print("\nrecommended N (smallest N of the sweep reaching 80% / 90% power):")
    for r in rec.to_dict("records"):
        print(
            f"  {r['hypothesis']} (scale {float(r['effect_scale']):g}): "
            f"80% {n_text(r['N_80'], largest)}, 90% {n_text(r['N_90'], largest)}"
        )
    t, c = result.timings, result.counts
    print(
        f"\nsetup + profiles {t.get('profiles_s', 0):.1f} s ({c.get('profiles_simulated', 0)} of "
        f"{c.get('profiles', 0)} profiles simulated on the task core, the rest reused); replicates "
        f"{t.get('replicates_s', 0):.1f} s ({c.get('chunks_reused', 0)} of {c.get('chunks', 0)} "
        f"chunks reused); wrote {', '.join(str(p) for p in paths.values())}"
    )
    print("SIMULATED participants: power under the simulation's model, a planning aid.")
    return 0
