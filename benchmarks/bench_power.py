"""Power sweep with the fast path: 1,000 replicate analyses of a 20 x 5 chair study.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_power.py [--profiles-dir DIR]
        [--replicates 1000] [--participants 20] [--sample 100] [--workers 1]

Issue 10, section 3: 1,000 replicates of the chair protocol (5 conditions, N = 20), every
measure its questionnaires and outcomes give analysed (``all_measures``), in <= 60 s on this
2-core machine with the fast path; and the vectorised ANOVA >= 20x faster than
`pingouin.rm_anova` per replicate, side by side on the same simulated data.

The profiles (each simulated participant run once through every condition on the task core)
are the reused part and are not timed: ``--profiles-dir`` names a sweep directory holding them
(e.g. the output of ``surfstudy power protocols/chair_sanding.yaml --participants 10,20``);
without it, synthetic profiles (made-up experiences, tests/power_fakes.py) stand in, and the
output says so. Timed: `run_power` over the replicates (questionnaire sampling, scoring, batch
ANOVA + post-hoc + verdicts of every measure), in one process unless --workers. Then, on the
(R, 20, 5) values of one measure (tlx_overall) of those replicates: `batch_rm_anova` over all
replicates against `pingouin.rm_anova(correction=True)` on --sample of them (scaled per analysis).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pingouin as pg
from bench_batch_stats import long_table, median_seconds

from analysis.batch_anova import batch_rm_anova
from study import load_protocol
from study.power import PowerSettings, run_power
from study.power.fastpath import PROFILE_DIR, ProfileTable, load_profiles, profile_orders
from study.power.replicates import ReplicateSampler, measure_names, replicate_seed
from study.simulated import SimulationParams

ROOT = Path(__file__).resolve().parents[1]
PROTOCOL = ROOT / "protocols" / "chair_sanding.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profiles-dir", type=Path, default=None)
    parser.add_argument("--replicates", type=int, default=1000)
    parser.add_argument("--participants", type=int, default=20)
    parser.add_argument("--sample", type=int, default=100, help="pingouin calls (scaled)")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    warnings.simplefilter("ignore")  # pingouin's pandas deprecation warnings
    protocol = load_protocol(PROTOCOL)
    n, r = args.participants, args.replicates
    orders = profile_orders(protocol, n)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sweep"
        (out / PROFILE_DIR).mkdir(parents=True)
        if args.profiles_dir is not None:
            for pid in orders:
                src = args.profiles_dir / PROFILE_DIR / f"{pid}.json"
                shutil.copyfile(src, out / PROFILE_DIR / src.name)
            source = f"profiles of {args.profiles_dir} (real task core)"
        else:
            sys.path.insert(0, str(ROOT / "tests"))
            from power_fakes import write_fake_profiles

            write_fake_profiles(out, PROTOCOL, n)
            source = "SYNTHETIC profiles (tests/power_fakes.py), not the task core"
        settings = PowerSettings(
            PROTOCOL, (n,), r, out, seed=args.seed, profiles=n, chunk=100, all_measures=True
        )
        t0 = time.perf_counter()
        result = run_power(settings, workers=args.workers)
        t_sweep = time.perf_counter() - t0
        params = SimulationParams.from_mapping(protocol.simulation)
        table = ProfileTable.build(load_profiles(out, orders), protocol.conditions, params)
    qs = tuple(protocol.questionnaires.after_each)
    measures = measure_names(qs, table.outcome_names)
    print(
        f"{r} replicates x {len(measures)} measures of a {n} x {len(table.conditions)} study; {source}"
    )
    print(
        f"fast-path sweep (sampling + scoring + statistics + verdicts), workers {args.workers}: "
        f"{t_sweep:.2f} s total ({t_sweep / r * 1e3:.2f} ms per replicate); budget 60 s"
    )
    print(result.table[["hypothesis", "power", "ci_low", "ci_high"]].to_string(index=False))

    sampler = ReplicateSampler(table, qs, params, list(orders.values()), 1.0, ["tlx_overall"])
    y = sampler.draw_many([replicate_seed(args.seed, n, 1.0, i) for i in range(r)])["tlx_overall"]
    t_batch = median_seconds(lambda: batch_rm_anova(y), 3)
    sample = min(args.sample, r)
    tables = [long_table(y[i]) for i in np.linspace(0, r - 1, sample).astype(int)]
    t0 = time.perf_counter()
    for d in tables:
        pg.rm_anova(data=d, dv="value", within="condition", subject="participant", correction=True)
    t_pg = (time.perf_counter() - t0) / sample
    print(
        f"tlx_overall, {r} replicates: batch_rm_anova {t_batch:.3f} s "
        f"({t_batch / r * 1e3:.4f} ms/replicate); pingouin.rm_anova {t_pg * 1e3:.2f} ms/replicate "
        f"(timed on {sample}, scaled {t_pg * r:.1f} s); speed-up {t_pg / (t_batch / r):.0f}x (goal >= 20x)"
    )


if __name__ == "__main__":
    main()
