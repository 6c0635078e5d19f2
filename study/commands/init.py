"""``surfstudy init DIR --protocol FILE``: a new study directory with its counterbalanced plan."""

from __future__ import annotations

import argparse
import warnings


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``surfstudy init``."""
    parser.add_argument("dir", metavar="DIR", help="the new study directory (absent or empty)")
    parser.add_argument("--protocol", required=True, metavar="FILE", help="protocol YAML")
    parser.add_argument(
        "--participants",
        type=int,
        metavar="N",
        help="number of participants to plan (default: the protocol's participants)",
    )


def run(args: argparse.Namespace) -> int:
    """Create the study directory and write the plan; returns the exit code."""
    from study.counterbalance import CounterbalanceWarning, assign_orders
    from study.store import Store

    store = Store.create(args.dir, args.protocol)
    proto = store.protocol
    n = proto.participants if args.participants is None else args.participants
    cb = proto.counterbalancing
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", CounterbalanceWarning)
        orders = assign_orders(proto.condition_names, n, cb.design, seed=cb.seed)
    store.write_plan(orders)
    store.close()
    print(
        f"created {args.dir}: {proto.title}; {len(proto.condition_names)} conditions "
        f"({', '.join(proto.condition_names)}), plan for {n} participants ({cb.design}, "
        f"seed {cb.seed})"
    )
    for w in caught:
        print(f"  warning: {w.message}")
    print(f"  see the order table with `surfstudy plan {args.dir}`")
    return 0
