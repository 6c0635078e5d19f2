"""``surfstudy analyze INPUT --out DIR``: score, test, and write the report.

INPUT is a tidy responses CSV, or a directory holding ``responses.csv`` (and optionally
``outcomes.csv`` and ``participants.csv``, used unless ``--outcomes`` / ``--participants`` is
given, and ``final_responses.csv``: the questionnaires asked once after all conditions). Id columns are read as text, so ``NA`` or ``None`` is an id, not a missing value.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from analysis.errors import DataError
from analysis.hypotheses import load_hypotheses
from analysis.participants import simulated_note
from analysis.pipeline import analyze
from analysis.posthoc import PADJUST_METHODS
from analysis.questionnaires import builtin_registry, load_questionnaire
from analysis.report import write_report
from analysis.tables import read_table
from analysis.ueq import BENCHMARKS, DEFAULT_BENCHMARK


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``surfstudy analyze``."""
    parser.add_argument(
        "input", metavar="INPUT", help="tidy responses CSV, or a study directory with responses.csv"
    )
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument(
        "--outcomes",
        metavar="FILE",
        help="tidy outcomes CSV (participant, condition, measure, value)",
    )
    parser.add_argument(
        "--participants",
        metavar="FILE",
        help="participants CSV (participant, simulated, age, gender, robotics_experience, "
        "sanding_experience; all but participant optional) for the participants paragraph",
    )
    parser.add_argument("--hypotheses", metavar="FILE", help="hypotheses YAML")
    parser.add_argument(
        "--benchmark",
        choices=sorted(BENCHMARKS),
        default=DEFAULT_BENCHMARK,
        help=f"UEQ benchmark table (default {DEFAULT_BENCHMARK})",
    )
    parser.add_argument(
        "--alpha",
        type=float,
        default=0.05,
        help="significance level for Mauchly, ANOVA and post-hoc (default .05)",
    )
    parser.add_argument(
        "--hf-threshold",
        type=float,
        default=0.75,
        metavar="EPS",
        help="when sphericity is violated: Huynh-Feldt if epsilon_GG > EPS, else "
        "Greenhouse-Geisser (default .75)",
    )
    parser.add_argument(
        "--padjust",
        choices=sorted(PADJUST_METHODS),
        default="bonf",
        help="post-hoc p adjustment (default bonf)",
    )
    parser.add_argument(
        "--questionnaire",
        action="append",
        default=[],
        metavar="FILE",
        help="a questionnaire definition (JSON/YAML) to add or to replace a "
        "shipped one of the same name (e.g. the official QUESI key); repeatable",
    )
    parser.add_argument(
        "--conditions",
        metavar="A,B,...",
        help="condition order for tables and figures (default: the paper's)",
    )
    parser.add_argument(
        "--ueq-threshold",
        type=int,
        default=3,
        metavar="N",
        help="critical UEQ scales that flag a respondent (default 3; 2 = strict)",
    )
    parser.add_argument(
        "--mixed",
        action="store_true",
        help="for measures with participants dropped from the ANOVA, also fit the "
        "random-intercept mixed model that keeps them (slower)",
    )


def resolve_input(
    path: str | Path, outcomes: str | Path | None, participants: str | Path | None = None
) -> tuple[Path, Path | None, Path | None]:
    """(responses CSV, outcomes CSV or None, participants CSV or None) for a file or a
    directory; a directory's ``outcomes.csv`` / ``participants.csv`` are used when present and
    not given explicitly."""
    p = Path(path)
    given = (
        None if outcomes is None else Path(outcomes),
        None if participants is None else Path(participants),
    )
    if p.is_dir():
        responses = p / "responses.csv"
        if not responses.is_file():
            raise DataError(f"study directory {p} holds no responses.csv")
        found = [
            g if g is not None or not (p / name).is_file() else p / name
            for g, name in zip(given, ("outcomes.csv", "participants.csv"))
        ]
        return responses, found[0], found[1]
    if not p.is_file():
        raise DataError(f"INPUT not found: {p} (a responses CSV or a study directory)")
    return p, given[0], given[1]


def run(args: argparse.Namespace) -> int:
    """Run the analysis and write the report; returns the exit code."""
    responses_path, outcomes_path, participants_path = resolve_input(
        args.input, args.outcomes, args.participants
    )
    registry = builtin_registry()
    for qfile in args.questionnaire:
        registry.register(load_questionnaire(qfile), replace=True)
    responses = read_table(responses_path, "responses")
    if "order_position" in responses:
        responses["order_position"] = pd.to_numeric(responses["order_position"], errors="coerce")
    outcomes = None if outcomes_path is None else read_table(outcomes_path, "outcomes")
    people = None if participants_path is None else read_table(participants_path, "participants")
    final_path = Path(args.input) / "final_responses.csv"
    final = read_table(final_path, "final_responses") if final_path.is_file() else None
    if final is not None and final.empty:
        final = None  # the study asked no final questionnaires
    hypotheses = () if args.hypotheses is None else load_hypotheses(args.hypotheses)
    conditions = None if not args.conditions else [c.strip() for c in args.conditions.split(",")]
    result = analyze(
        responses,
        outcomes=outcomes,
        registry=registry,
        hypotheses=hypotheses,
        benchmark=args.benchmark,
        alpha=args.alpha,
        hf_threshold=args.hf_threshold,
        padjust=args.padjust,
        conditions=conditions,
        ueq_threshold=args.ueq_threshold,
        mixed=args.mixed,
        participants=people,
        final_responses=final,
    )
    extra = (outcomes_path, participants_path, final_path if final is not None else None)
    sources = [str(responses_path)] + [str(q) for q in extra if q]
    paths = write_report(result, args.out, source=" + ".join(sources))
    print(
        f"analysed {len(result.catalog)} measures of "
        f"{result.scores['participant'].nunique()} participants; wrote {len(paths)} files to "
        f"{args.out}"
    )
    note = simulated_note(result.participants, result.scores["participant"])
    if note:
        print(f"  {note}")
    for v in result.verdicts:
        print(f"  {v.hypothesis.id}: {v.label}")
    return 0
