"""``surfstudy simulate``: a study run end to end with simulated participants.

Either a new study directory from ``--protocol FILE --out DIR`` or an existing study directory
(``surfstudy init``) whose plan is written here when it has none. Simulated data are for
piloting a protocol and planning power, not evidence; the participants are flagged simulated.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

from study.cli import CommandError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Define the options of ``surfstudy simulate``."""
    parser.add_argument("study_dir", nargs="?", metavar="DIR", help="an existing study directory")
    parser.add_argument("--protocol", metavar="FILE", help="protocol for a new study (with --out)")
    parser.add_argument("--out", metavar="DIR", help="the new study directory (with --protocol)")
    parser.add_argument(
        "--participants", type=int, metavar="N", help="participants (default: the protocol's)"
    )
    parser.add_argument("--seed", type=int, default=0, help="master seed (default 0)")
    parser.add_argument("--workers", type=int, default=1, metavar="W", help="parallel processes")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def prepare(
    study_dir: Path | None,
    protocol: str | None,
    out: str | None,
    participants: int | None,
    seed: int,
) -> Path:
    """Create or complete the study directory: store, plan, simulated participants, seed."""
    from study import Store, assign_orders
    from study.runner import add_simulated_participants, read_simulation, write_simulation

    if (study_dir is None) == (protocol is None):
        raise CommandError("give either a study directory DIR or --protocol FILE --out DIR")
    if protocol is not None and out is None:
        raise CommandError("--protocol FILE needs --out DIR (the new study directory)")
    if study_dir is not None and out is not None:
        raise CommandError("--out is for a new study (with --protocol); DIR already names one")
    if participants is not None and participants < 1:
        raise CommandError(f"--participants must be >= 1; got {participants}")
    if protocol is not None:
        assert out is not None
        directory = Path(out)
        store = Store.create(directory, protocol)
    else:
        assert study_dir is not None
        directory = Path(study_dir)
        store = Store.open(directory)
        recorded = read_simulation(directory)
        if recorded and recorded["seed"] != seed:
            store.close()
            raise CommandError(
                f"{directory} was simulated with seed {recorded['seed']}; continue it with "
                f"`surfstudy resume {directory}` or give --seed {recorded['seed']}"
            )
    try:
        proto = store.protocol
        plan = store.plan()
        if plan.empty:
            n = participants or proto.participants
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                orders = assign_orders(
                    proto.condition_names,
                    n,
                    proto.counterbalancing.design,
                    seed=proto.counterbalancing.seed,
                )
            for w in caught:
                print(f"warning: {w.message}")
            store.write_plan(orders)
        else:
            orders = {}
            for row in plan.itertuples():
                orders.setdefault(str(row.participant), []).append(str(row.condition))
            if participants is not None and participants != len(orders):
                raise CommandError(
                    f"{directory} already has a plan for {len(orders)} participants; "
                    f"--participants {participants} does not match it"
                )
        known = set(store.participants()["participant"])
        add_simulated_participants(store, {p: o for p, o in orders.items() if p not in known}, seed)
        write_simulation(directory, seed=seed, participants=len(orders))
    finally:
        store.close()
    return directory


def run(args: argparse.Namespace) -> int:
    """Run the simulated study; returns the exit status."""
    from study.runner import run_study, summarize

    directory = prepare(
        Path(args.study_dir) if args.study_dir else None,
        args.protocol,
        args.out,
        args.participants,
        args.seed,
    )
    run_study(directory, workers=args.workers, progress=not args.quiet, seed=args.seed)
    print(summarize(directory))
    return 0
