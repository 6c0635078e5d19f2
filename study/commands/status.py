"""``surfstudy status DIR``: how far the study is: sessions per state, participants, the next
session to run, and every aborted attempt with its reason."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``surfstudy status``."""
    parser.add_argument("dir", metavar="DIR", help="study directory")


def run(args: argparse.Namespace) -> int:
    """Print the study's state; returns the exit code."""
    from study.store import SESSION_STATES, Store

    store = Store.open(args.dir, read_only=True)
    proto = store.protocol
    plan, sessions, people = store.plan(), store.sessions(), store.participants()
    planned = plan["participant"].nunique()
    latest = sessions.sort_values("session_id").drop_duplicates(
        ["participant", "condition"], keep="last"
    )
    counts = latest["state"].value_counts()
    print(f"{proto.title} ({args.dir})")
    print(f"  protocol sha256 {proto.sha256[:12]}, {len(proto.condition_names)} conditions")
    n_sim = int(people["simulated"].sum())
    print(
        f"  participants: {len(people)} added ({n_sim} simulated) of {planned} planned "
        f"(protocol: {proto.participants})"
    )
    done = int(counts.get("done", 0))
    print(
        f"  sessions: {done} of {len(plan)} done; "
        + ", ".join(f"{s} {int(counts.get(s, 0))}" for s in SESSION_STATES if s != "done")
    )
    aborted = sessions.loc[sessions["state"] == "aborted"]
    for row in aborted.itertuples(index=False):
        print(
            f"  aborted: {row.participant} {row.condition} (session {row.session_id}): {row.reason}"
        )
    nxt = store.next_unfinished()
    print("  next: " + ("none, the study is complete" if nxt is None else f"{nxt[0]} in {nxt[1]}"))
    return 0
