"""Statistics of a power simulation: 1,000 replicates × 29 measures of a 20 × 5 study.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_batch_stats.py [--replicates 1000]
        [--measures 29] [--participants 20] [--conditions 5] [--sample 300] [--repeat 3]

The chair protocol's analysis has 29 measures (NASA-TLX and its subscales and weights, QUESI,
UEQ, model understanding, 3 objective outcomes); random data of that shape stand in for them.
Timed in the same run on the same arrays:
  * batch: `batch_rm_anova` per measure over all replicates (the vectorised ANOVA), and the
    whole per-replicate analysis (`batch_analysis`: ANOVA + Bonferroni post-hoc tests, then one
    "lowest" hypothesis per measure with `batch_confirmed`), median of `--repeat` runs;
  * pingouin: `pingouin.rm_anova(correction=True)` called per replicate analysis;
  * surfstudy per replicate: `analysis.rm_anova` (and `+ analysis.posthoc`) per analysis.
The per-replicate baselines are timed on `--sample` analyses (long tables built beforehand, not
timed) and scaled to the full count, since 29,000 pingouin calls take 15–30 min on this machine;
the scaled figure is labelled as such. Ratios are per analysis: baseline / batch (> 1: faster).
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Callable

import numpy as np
import pandas as pd
import pingouin as pg

from analysis.anova import rm_anova
from analysis.batch_anova import batch_rm_anova
from analysis.batch_hypotheses import batch_analysis, batch_confirmed
from analysis.hypotheses import Hypothesis
from analysis.posthoc import posthoc
from tests.stats_tables import long_table  # bench_power.py imports it from here


def simulated(seed: int, measures: int, r: int, n: int, k: int) -> np.ndarray:
    """(measures, R, n, k): condition effects, subject effects, unequal condition variances."""
    rng = np.random.default_rng(seed)
    effects = rng.normal(scale=0.5, size=(measures, 1, 1, k))
    scales = np.exp(0.4 * rng.normal(size=(measures, 1, 1, k)))
    return (
        effects
        + rng.normal(size=(measures, r, n, k)) * scales
        + rng.normal(size=(measures, r, n, 1))
    )


def median_seconds(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, default=1000)
    parser.add_argument("--measures", type=int, default=29)
    parser.add_argument("--participants", type=int, default=20)
    parser.add_argument("--conditions", type=int, default=5)
    parser.add_argument("--sample", type=int, default=300, help="per-replicate baseline calls")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    warnings.simplefilter("ignore")  # pingouin's pandas deprecation warnings
    m, r, n, k = args.measures, args.replicates, args.participants, args.conditions
    y = simulated(args.seed, m, r, n, k)
    total = m * r
    labels = [f"C{j}" for j in range(k)]
    hypothesis = Hypothesis("measure", labels[0], "lowest")

    def batch_anova_all() -> None:
        for measure in range(m):
            batch_rm_anova(y[measure])

    def batch_full_all() -> None:
        for measure in range(m):
            batch_confirmed(hypothesis, batch_analysis(y[measure], labels))

    t_batch_anova = median_seconds(batch_anova_all, args.repeat)
    t_batch_full = median_seconds(batch_full_all, args.repeat)

    sample = min(args.sample, total)
    picks = [(i // r, i % r) for i in np.linspace(0, total - 1, sample).astype(int)]
    tables = [long_table(y[a, b]) for a, b in picks]

    def per_replicate(fn: Callable[[pd.DataFrame], object]) -> float:
        t0 = time.perf_counter()
        for table in tables:
            fn(table)
        return (time.perf_counter() - t0) / sample

    t_pg = per_replicate(
        lambda d: pg.rm_anova(
            data=d, dv="value", within="condition", subject="participant", correction=True
        )
    )
    t_ours = per_replicate(lambda d: rm_anova(d, "value", "condition", "participant"))
    t_ours_full = per_replicate(
        lambda d: (
            rm_anova(d, "value", "condition", "participant"),
            posthoc(d, "value", "condition", "participant", padjust="bonf"),
        )
    )

    print(
        f"{m} measures x {r} replicates = {total} analyses of {n} x {k}; "
        f"per-replicate baselines timed on {sample} analyses and scaled to {total}"
    )
    print(f"{'path':<52}{'total s':>10}{'ms/analysis':>13}{'batch speed-up':>16}")
    scaled = " (scaled)" if sample < total else ""
    per_batch_anova = t_batch_anova / total
    per_batch_full = t_batch_full / total
    rows = [
        ("batch_rm_anova (vectorised ANOVA)", t_batch_anova, per_batch_anova, None),
        (f"pingouin.rm_anova per replicate{scaled}", t_pg * total, t_pg, t_pg / per_batch_anova),
        (
            f"analysis.rm_anova per replicate{scaled}",
            t_ours * total,
            t_ours,
            t_ours / per_batch_anova,
        ),
        ("batch ANOVA + post-hoc + verdict", t_batch_full, per_batch_full, None),
        (
            f"analysis.rm_anova + posthoc per replicate{scaled}",
            t_ours_full * total,
            t_ours_full,
            t_ours_full / per_batch_full,
        ),
    ]
    for label, seconds, per, ratio in rows:
        speed = f"{ratio:>15.1f}x" if ratio is not None else f"{'':>16}"
        print(f"{label:<52}{seconds:>10.2f}{per * 1e3:>13.4f}{speed}")


if __name__ == "__main__":
    main()
