"""``surfstudy resume``: continue a simulated study at its first unfinished session.

A session that was running when the process died restarts from its beginning; its partial
events stay in the store, the session marked aborted. Seeds come from the master seed recorded
in ``simulation.json`` and the names of participant and condition, so the finished study equals
an uninterrupted run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from study.cli import CommandError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Define the options of ``surfstudy resume``."""
    parser.add_argument("study_dir", metavar="DIR", help="the study directory")
    parser.add_argument("--workers", type=int, default=1, metavar="W", help="parallel processes")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Resume the study; returns the exit status."""
    from study import Store
    from study.runner import SIMULATION_FILE, read_simulation, run_study, summarize

    directory = Path(args.study_dir)
    store = Store.open(directory, read_only=True)
    try:
        people = store.participants()
        real = people.loc[~people["simulated"].astype(bool), "participant"].tolist()
    finally:
        store.close()
    recorded = read_simulation(directory)
    if not recorded:
        raise CommandError(
            f"{directory} has no {SIMULATION_FILE}: it was not simulated; resume continues "
            "simulated studies (run sessions with people through their front-end)"
        )
    if real:
        raise CommandError(
            f"{directory} has participants who are not simulated ({', '.join(real[:5])}); "
            "resume only runs simulated participants"
        )
    ran = run_study(directory, workers=args.workers, progress=not args.quiet)
    if not ran:
        print(f"{directory}: every planned session is done; nothing to resume")
    print(summarize(directory))
    return 0
