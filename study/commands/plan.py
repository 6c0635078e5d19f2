"""``surfstudy plan DIR``: the order table (participant x position -> condition) with the
state of each session."""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

#: how the table marks a session's state
MARKS = {"planned": "", "running": "*", "done": "+", "aborted": "!"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``surfstudy plan``."""
    parser.add_argument("dir", metavar="DIR", help="study directory")
    parser.add_argument(
        "--csv",
        metavar="FILE",
        help="also write the order table (participant, position, condition)",
    )


def order_table(plan: pd.DataFrame, sessions: pd.DataFrame) -> pd.DataFrame:
    """participant x position -> condition, marked + done, * running, ! last attempt aborted."""
    latest = sessions.sort_values("session_id").drop_duplicates(
        ["participant", "condition"], keep="last"
    )
    state = {
        (p, c): s for p, c, s in zip(latest["participant"], latest["condition"], latest["state"])
    }
    cells = plan.assign(
        cell=[
            f"{c}{MARKS.get(state.get((p, c), 'planned'), '')}"
            for p, c in zip(plan["participant"], plan["condition"])
        ]
    )
    table = cells.pivot(index="participant", columns="position", values="cell")
    table = table.reindex(list(dict.fromkeys(plan["participant"])))
    table.columns = [str(c) for c in table.columns]
    table.index.name = "participant"
    return table


def run(args: argparse.Namespace) -> int:
    """Print the order table; returns the exit code."""
    from study.store import Store

    store = Store.open(args.dir, read_only=True)
    plan, sessions = store.plan(), store.sessions()
    if plan.empty:
        print(f"{args.dir} has no plan yet")
        return 0
    table = order_table(plan, sessions)
    print(f"{store.protocol.title}: order of the conditions per participant (position 1 first)")
    print(table.to_string())
    print("(+ done, * running, ! last attempt aborted)")
    if args.csv:
        from study.export import write_csv

        write_csv(plan, Path(args.csv))
        print(f"wrote {args.csv}")
    return 0
