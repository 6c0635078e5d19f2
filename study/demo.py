"""``surfstudy demo``: the chair study of the paper, simulated end to end and analysed.

20 simulated participants (the paper's N) program the chair-sanding task under the five
interfaces R-X, R-H, H-H, R-T and T-T in a Williams-balanced order: every session runs the real
task core (scan, Algorithm 1, Poisson surface, crop, raster path, MuJoCo validation) driven by
the simulated participant's strokes, taps and edits, and the questionnaires are answered from
the latent response model (docs/SIMULATION.md). Written to ``--out``: the study directory
(``study/``, with its exports in ``study/exports``) and the statistical report (``report/``,
`surfstudy analyze` of the study directory). The data are SIMULATED: for piloting the protocol
and planning power, not evidence — the participants are flagged simulated and the report says
so.
"""

from __future__ import annotations

import argparse
import shutil
import time
from pathlib import Path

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


def _clear_earlier_demo(study_dir: Path) -> None:
    """Remove an earlier demo's study directory (only one that holds simulated participants
    alone), so that running the demo again works; anything else is refused."""
    from study import Store, StoreError
    from study.runner import SIMULATION_FILE

    if not study_dir.exists():
        return
    if not (study_dir / SIMULATION_FILE).is_file():
        raise StoreError(
            f"{study_dir} exists and is not a simulated study; give the demo another --out"
        )
    with Store.open(study_dir, read_only=True) as store:
        people = store.participants()
    if len(people) and not people["simulated"].astype(bool).all():
        raise StoreError(f"{study_dir} holds participants who are not simulated; not replaced")
    shutil.rmtree(study_dir)


def run(args: argparse.Namespace) -> int:
    """Run the demo; returns the exit status."""
    from study import load_protocol
    from study.commands import analyze
    from study.commands.simulate import prepare
    from study.runner import run_study, summarize

    out = Path(args.out)
    study_dir = out / "study"
    t0 = time.perf_counter()
    protocol = load_protocol(PROTOCOL)
    print(
        f"[1/2] {protocol.title}: {args.participants} simulated participants x "
        f"{len(protocol.condition_names)} interfaces ({args.workers} worker processes) "
        f"-> {study_dir}"
    )
    _clear_earlier_demo(study_dir)
    prepare(None, str(PROTOCOL), str(study_dir), args.participants, args.seed)
    run_study(study_dir, workers=args.workers, progress=not args.quiet, seed=args.seed)
    t1 = time.perf_counter()
    print(summarize(study_dir))
    print(f"      {t1 - t0:.0f} s")

    print(f"[2/2] exports -> {study_dir / 'exports'}, statistical report -> {out / 'report'}")
    parser = argparse.ArgumentParser(prog="surfstudy analyze")
    analyze.add_arguments(parser)
    code = analyze.run(parser.parse_args([str(study_dir), "--out", str(out / "report")]))
    print(f"      open {out / 'report' / 'report.html'}  ({time.perf_counter() - t0:.0f} s)")
    print(BANNER)
    return code
