"""``surfstudy export DIR --out OUT``: the study's data as tidy CSVs, a wide CSV, events as
JSON lines and a Psych-DS dataset (study.export)."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``surfstudy export``."""
    parser.add_argument("dir", metavar="DIR", help="study directory")
    parser.add_argument("--out", required=True, metavar="OUT", help="output directory")


def run(args: argparse.Namespace) -> int:
    """Write the exports; returns the exit code."""
    from study.export import export_study
    from study.store import Store

    store = Store.open(args.dir, read_only=True)
    paths = export_study(store, args.out)
    people = store.participants()
    n_sim = int(people["simulated"].sum())
    print(
        f"exported {len(store.responses_table())} answers and {len(store.outcomes_table())} "
        f"outcomes of {len(people)} participants to {args.out} ({len(paths)} files, Psych-DS "
        f"in {args.out}/psychds)"
    )
    if n_sim:
        print(
            f"  {n_sim} of {len(people)} participants are simulated: for piloting and power "
            "planning, not evidence"
        )
    return 0
