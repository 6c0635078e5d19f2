"""``surfstudy demo``: the chair study of the paper, simulated end to end and analysed.

20 simulated participants (the paper's N) program the chair-sanding task under the five
interfaces R-X, R-H, H-H, R-T and T-T in a Williams-balanced order: every session runs the real
task core (scan, Algorithm 1, Poisson surface, crop, raster path, MuJoCo validation) driven by
the simulated participant's strokes, taps and edits, and the questionnaires are answered from
the latent response model (docs/SIMULATION.md). The study directory, the tidy exports and the
statistical report are written to ``--out``. The data are SIMULATED: for piloting the protocol
and planning power, not evidence — the report says so.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
PROTOCOL = ROOT / "protocols" / "chair_sanding.yaml"
BANNER = (
    "SIMULATED DATA: every participant of this study is simulated (surfstudy demo). The "
    "results are for piloting the protocol and planning power, not evidence."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Define the options of ``surfstudy demo``."""
    parser.add_argument("--out", default="out/demo", metavar="DIR", help="output folder")
    parser.add_argument("--seed", type=int, default=0, help="master seed (default 0)")
    parser.add_argument(
        "--participants", type=int, default=20, metavar="N", help="participants (default 20)"
    )
    parser.add_argument("--workers", type=int, default=2, metavar="W", help="processes (2)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def export_tables(study_dir: Path, out: Path) -> tuple[Path, Path, Path]:
    """responses.csv, outcomes.csv (the formats `surfstudy analyze` reads) and the protocol's
    hypotheses as YAML, from the study's store."""
    from study import Store

    out.mkdir(parents=True, exist_ok=True)
    store = Store.open(study_dir, read_only=True)
    try:
        responses = store.responses_table()
        outcomes = store.outcomes_table()
        hypotheses = list(store.protocol.hypotheses_raw)
    finally:
        store.close()
    paths = (out / "responses.csv", out / "outcomes.csv", out / "hypotheses.yaml")
    responses.to_csv(paths[0], index=False, lineterminator="\n")
    outcomes.to_csv(paths[1], index=False, lineterminator="\n")
    paths[2].write_text(yaml.safe_dump({"hypotheses": hypotheses}, sort_keys=False))
    return paths


def mark_simulated(report_dir: Path) -> None:
    """Put the SIMULATED banner at the top of the report (unless it already says so)."""
    md = report_dir / "report.md"
    if md.is_file() and "SIMULATED" not in md.read_text()[:2000]:
        md.write_text(f"> **{BANNER}**\n\n" + md.read_text())
    html = report_dir / "report.html"
    if html.is_file():
        text = html.read_text()
        if "SIMULATED" not in text[:5000] and "<body>" in text:
            banner = f'<p class="simulated"><strong>{BANNER}</strong></p>'
            html.write_text(text.replace("<body>", "<body>\n" + banner, 1))


def run(args: argparse.Namespace) -> int:
    """Run the demo; returns the exit status."""
    from analysis import cli as analysis_cli
    from study.cli_simulate import prepare
    from study.runner import run_study, summarize

    out = Path(args.out)
    study_dir = out / "study"
    t0 = time.perf_counter()
    print(
        f"[1/3] chair study: {args.participants} simulated participants x 5 interfaces "
        f"({args.workers} worker processes) -> {study_dir}"
    )
    prepare(None, str(PROTOCOL), str(study_dir), args.participants, args.seed)
    run_study(study_dir, workers=args.workers, progress=not args.quiet, seed=args.seed)
    t1 = time.perf_counter()
    print(summarize(study_dir))
    print(f"      {t1 - t0:.0f} s")

    print(f"[2/3] exports -> {out / 'export'}")
    responses, outcomes, hypotheses = export_tables(study_dir, out / "export")

    print(f"[3/3] statistical report -> {out / 'report'}")
    parser = argparse.ArgumentParser(prog="surfstudy analyze")
    analysis_cli.add_arguments(parser)
    argv = [
        str(responses),
        "--out",
        str(out / "report"),
        "--outcomes",
        str(outcomes),
        "--hypotheses",
        str(hypotheses),
        "--conditions",
        "R-X,R-H,H-H,R-T,T-T",
    ]
    code = int(analysis_cli.run(parser.parse_args(argv)) or 0)
    mark_simulated(out / "report")
    print(f"      open {out / 'report' / 'report.html'}  ({time.perf_counter() - t0:.0f} s)")
    print(BANNER)
    return code
