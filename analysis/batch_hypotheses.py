"""Hypothesis verdicts over many replicates at once, and the power they give.

`batch_analysis` runs `batch_rm_anova` and `batch_posthoc` on the (R, n, k) values of one
measure; `batch_confirmed` then decides a `Hypothesis` for every replicate exactly as
`evaluate_hypothesis` decides it for one dataset in the analysis pipeline (the omnibus
corrected p — unavailable when the ANOVA is undefined — and the adjusted post-hoc p of each
comparison below alpha, in the claimed direction of the means); `power_estimate` turns the
(R,) verdicts into a power with a 95% confidence interval.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
import pandas as pd
from scipy import stats

from analysis.batch_anova import BatchAnova, batch_rm_anova, replicate_array
from analysis.batch_posthoc import BatchPosthoc, batch_posthoc
from analysis.errors import AnalysisError
from analysis.hypotheses import Hypothesis, HypothesisError

__all__ = [
    "BatchMeasure",
    "PowerEstimate",
    "batch_analysis",
    "batch_confirmed",
    "batch_verdicts",
    "power_estimate",
    "power_table",
]


@dataclass(frozen=True)
class BatchMeasure:
    """The batch ANOVA and post-hoc tests of one measure; `conditions` names the k columns."""

    conditions: tuple[str, ...]
    anova: BatchAnova
    posthoc: BatchPosthoc

    def __post_init__(self) -> None:
        k = self.posthoc.means.shape[1]
        if len(self.conditions) != k or len(set(self.conditions)) != k:
            raise AnalysisError(
                f"conditions must be {k} distinct labels, one per column of the values; "
                f"got {list(self.conditions)!r}"
            )
        if self.anova.n_replicates != self.posthoc.means.shape[0]:
            raise AnalysisError(
                f"anova and posthoc hold different numbers of replicates "
                f"({self.anova.n_replicates} and {self.posthoc.means.shape[0]})"
            )

    @property
    def n_replicates(self) -> int:
        return self.anova.n_replicates


def batch_analysis(
    y: object,
    conditions: Sequence[str],
    *,
    alpha: float = 0.05,
    hf_threshold: float = 0.75,
    padjust: str = "bonf",
) -> BatchMeasure:
    """`batch_rm_anova` and `batch_posthoc` of one measure's values `y` (R, n, k).

    `conditions` labels the k columns (any order; the verdicts look conditions up by label).
    """
    arr = replicate_array(y)
    labels = tuple(str(c) for c in conditions)
    return BatchMeasure(
        conditions=labels,
        anova=batch_rm_anova(arr, alpha=alpha, hf_threshold=hf_threshold),
        posthoc=batch_posthoc(arr, padjust=padjust),
    )


def batch_confirmed(h: Hypothesis, measure: BatchMeasure, *, alpha: float = 0.05) -> np.ndarray:
    """(R,) bool: `evaluate_hypothesis(h, ...).confirmed` for each replicate of `measure`.

    As in the analysis pipeline, the omnibus p is the ANOVA's corrected p (a replicate whose
    ANOVA is undefined has none, so a significance claim fails there), the comparisons use
    the post-hoc p_adj, and directions compare the condition means.
    """
    if not (isinstance(alpha, int | float) and 0.0 < float(alpha) < 1.0):
        raise AnalysisError(f"alpha must be a number in (0, 1); got {alpha!r}")
    known = list(measure.conditions)
    column = {c: idx for idx, c in enumerate(known)}
    for c in (h.condition, *(h.vs or ())):
        if c not in column:
            raise HypothesisError(
                f"hypothesis {h.id!r}: unknown condition {c!r} for measure {h.measure!r}; "
                f"known: {', '.join(map(str, known))}"
            )
    others = list(h.vs) if h.vs is not None else [c for c in known if c != h.condition]
    post = measure.posthoc
    pair_column = {(int(a), int(b)): m for m, (a, b) in enumerate(zip(post.i, post.j))}
    means = post.means
    m0 = means[:, column[h.condition]]
    ok = np.ones(measure.n_replicates, dtype=bool)
    if h.significant:
        ok &= measure.anova.defined & (measure.anova.p_corr < alpha)
    for other in others:
        m1 = means[:, column[other]]
        if h.claim in ("lowest", "lower_than"):
            direction = m0 < m1
        elif h.claim in ("highest", "higher_than"):
            direction = m0 > m1
        else:
            direction = m0 != m1
        ok &= direction
        if h.significant:
            a, b = sorted((column[h.condition], column[other]))
            ok &= post.p_adj[:, pair_column[(a, b)]] < alpha
    return ok


def batch_verdicts(
    hypotheses: Sequence[Hypothesis],
    measures: Mapping[str, BatchMeasure],
    *,
    alpha: float = 0.05,
) -> np.ndarray:
    """(H, R) bool: row h is `batch_confirmed(hypotheses[h], measures[its measure])`.

    Every measure must hold the same number of replicates R.
    """
    counts = {name: m.n_replicates for name, m in measures.items()}
    if len(set(counts.values())) > 1:
        raise AnalysisError(f"measures hold different numbers of replicates: {counts}")
    rows = []
    for h in hypotheses:
        if h.measure not in measures:
            raise HypothesisError(
                f"hypothesis {h.id!r}: unknown measure {h.measure!r}; known: {', '.join(measures)}"
            )
        rows.append(batch_confirmed(h, measures[h.measure], alpha=alpha))
    r = next(iter(counts.values()), 0)
    return np.array(rows, dtype=bool).reshape(len(rows), r)


class PowerEstimate(NamedTuple):
    """The share of replicates that confirmed a hypothesis, with its confidence interval."""

    power: float
    ci_low: float
    ci_high: float


def power_estimate(
    confirmed: object,
    *,
    confidence: float = 0.95,
    method: Literal["wilson", "exact"] = "wilson",
) -> PowerEstimate:
    """Power = share of True in the (R,) verdicts, with a binomial CI at `confidence`.

    `method` "wilson" is the Wilson score interval (good coverage already at moderate R),
    "exact" Clopper–Pearson; both from `scipy.stats.binomtest(...).proportion_ci`.
    """
    arr = np.asarray(confirmed)
    if arr.ndim != 1 or arr.size == 0 or arr.dtype != bool:
        raise AnalysisError(
            "confirmed must be a non-empty 1-D boolean array (one verdict per replicate); "
            f"got dtype {arr.dtype} and shape {arr.shape}"
        )
    if not (isinstance(confidence, int | float) and 0.0 < float(confidence) < 1.0):
        raise AnalysisError(f"confidence must be a number in (0, 1); got {confidence!r}")
    if method not in ("wilson", "exact"):
        raise AnalysisError(f"method must be 'wilson' or 'exact'; got {method!r}")
    k, n = int(arr.sum()), int(arr.size)
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=float(confidence), method=method)
    return PowerEstimate(k / n, float(ci.low), float(ci.high))


def power_table(
    hypotheses: Sequence[Hypothesis],
    verdicts: object,
    *,
    confidence: float = 0.95,
    method: Literal["wilson", "exact"] = "wilson",
) -> pd.DataFrame:
    """One row per hypothesis: id, measure, condition, claim, replicates, confirmed, power,
    ci_low, ci_high, from the (H, R) `verdicts` of `batch_verdicts`."""
    table = np.asarray(verdicts)
    if table.ndim != 2 or table.shape[0] != len(hypotheses):
        raise AnalysisError(
            f"verdicts must have shape ({len(hypotheses)}, replicates), one row per "
            f"hypothesis; got shape {table.shape}"
        )
    rows = []
    for h, row in zip(hypotheses, table):
        est = power_estimate(row, confidence=confidence, method=method)
        rows.append(
            {
                "id": h.id,
                "measure": h.measure,
                "condition": h.condition,
                "claim": h.claim,
                "replicates": int(row.size),
                "confirmed": int(row.sum()),
                **est._asdict(),
            }
        )
    columns = ["id", "measure", "condition", "claim", "replicates", "confirmed"]
    return pd.DataFrame(rows, columns=[*columns, *PowerEstimate._fields])
