"""``surfstudy analyze INPUT``: the analysis of tidy CSVs (`analysis.cli`) or of a study
directory.

For a study directory (one holding ``study.sqlite``) the data are first exported to
``DIR/exports`` and analysed with the protocol's hypotheses and analysis plan (alpha,
hf_threshold, padjust, the condition order) and the participants table; the report goes to
``--out`` (default ``DIR/report``). The plan is the protocol's: options that would change it
are refused for a study directory (analyse ``DIR/exports`` to deviate, and say so).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from analysis import cli as analysis_cli
from study.cli import CommandError

#: analysis options whose value a study's protocol fixes (option dest -> protocol field)
PLAN_OPTIONS = {"alpha": "alpha", "hf_threshold": "hf_threshold", "padjust": "padjust"}
_FIXED = ("hypotheses", "conditions", "outcomes", "participants")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``surfstudy analyze`` (those of `analysis.cli`; ``--out`` optional for
    a study directory)."""
    analysis_cli.add_arguments(parser)
    for action in parser._actions:
        if action.dest == "out":
            action.required = False
            action.help = "output directory (default for a study directory: DIR/report)"
    # None = not given: a study directory then takes the protocol's value
    parser.set_defaults(**dict.fromkeys(PLAN_OPTIONS))


def is_study_dir(path: str | Path) -> bool:
    return (Path(path) / "study.sqlite").is_file()


def run(args: argparse.Namespace) -> int:
    """Analyse a study directory or tidy CSVs; returns the exit code."""
    if is_study_dir(args.input):
        return _run_study(args)
    if args.out is None:
        raise CommandError("--out is required unless INPUT is a study directory")
    defaults = argparse.ArgumentParser()
    analysis_cli.add_arguments(defaults)
    for dest in PLAN_OPTIONS:
        if getattr(args, dest) is None:
            setattr(args, dest, defaults.get_default(dest))
    return int(analysis_cli.run(args) or 0)


def _run_study(args: argparse.Namespace) -> int:
    from study.export import export_study
    from study.store import Store

    directory = Path(args.input)
    store = Store.open(directory, read_only=True)
    proto = store.protocol
    for dest, field in PLAN_OPTIONS.items():
        given, planned = getattr(args, dest), getattr(proto.analysis, field)
        if given is not None and given != planned:
            raise CommandError(
                f"--{dest.replace('_', '-')} {given} differs from the protocol's analysis plan "
                f"({field}: {planned}); the study is analysed as planned. To deviate, analyse "
                f"{directory / 'exports'} directly and report the deviation"
            )
        setattr(args, dest, planned)
    for dest in _FIXED:
        if getattr(args, dest, None):
            raise CommandError(
                f"--{dest} is taken from the study directory; analyse {directory / 'exports'} "
                "directly to use other files"
            )
    if store.responses_table().empty:
        raise CommandError(f"{directory} has no finished sessions yet; nothing to analyse")
    exports = directory / "exports"
    export_study(store, exports)
    args.input = str(exports)
    args.out = str(directory / "report") if args.out is None else args.out
    hypotheses = exports / "hypotheses.yaml"
    args.hypotheses = str(hypotheses) if hypotheses.is_file() else None
    args.conditions = ",".join(proto.condition_names)
    print(f"exported {directory} to {exports}; analysing with the protocol's plan")
    return int(analysis_cli.run(args) or 0)
