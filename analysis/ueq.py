"""UEQ extras from the UEQ Handbook v11: inconsistency flags, standardised Cronbach's α per
scale, and the benchmark category of a scale mean (tables kept as data with their version)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources

import numpy as np
import pandas as pd

from analysis.errors import AnalysisError, DataError
from analysis.questionnaires import Questionnaire, QuestionnaireRegistry, builtin_registry
from analysis.scoring import item_matrix, recode, validate_responses

#: The benchmark categories, best first.
CATEGORIES: tuple[str, ...] = ("Excellent", "Good", "Above average", "Below average", "Bad")
#: Floating-point slack for "a mean must exceed the border": a mean that equals a border up to
#: rounding (e.g. 1.8400000000000003 from averaging) is NOT above it.
BORDER_TOL = 1e-9


@dataclass(frozen=True)
class BenchmarkTable:
    """One UEQ benchmark: per scale the four lower borders of Excellent, Good, Above average
    and Below average; a mean must exceed a border to reach its category."""

    version: str
    title: str
    borders: dict[str, tuple[float, ...]]

    def __post_init__(self) -> None:
        for scale, b in self.borders.items():
            if len(b) != 4 or any(b[i] <= b[i + 1] for i in range(3)):
                raise AnalysisError(
                    f"benchmark {self.version!r}, scale {scale!r}: need four strictly "
                    f"decreasing borders; got {list(b)}"
                )

    @property
    def scales(self) -> tuple[str, ...]:
        return tuple(self.borders)

    def category(self, scale: str, mean: float) -> str:
        """The category of a scale mean: the best one whose border the mean exceeds."""
        if scale not in self.borders:
            raise AnalysisError(
                f"unknown UEQ scale {scale!r} for benchmark {self.version!r}; "
                f"known: {', '.join(self.borders)}"
            )
        m = float(mean)
        if not np.isfinite(m):
            raise AnalysisError(f"UEQ scale {scale!r}: mean must be finite; got {mean!r}")
        for name, border in zip(CATEGORIES, self.borders[scale]):
            if m > border + BORDER_TOL:
                return name
        return CATEGORIES[-1]


def _load_benchmarks() -> dict[str, BenchmarkTable]:
    text = resources.files("analysis.questionnaires.data").joinpath("ueq_benchmarks.json")
    data = json.loads(text.read_text(encoding="utf-8"))
    if tuple(data["categories"]) != CATEGORIES:
        raise AnalysisError(f"ueq_benchmarks.json: categories must be {list(CATEGORIES)}")
    return {
        version: BenchmarkTable(
            version, t["title"], {s: tuple(float(x) for x in b) for s, b in t["borders"].items()}
        )
        for version, t in data["tables"].items()
    }


#: Named benchmark tables: ``"hb11"`` (UEQ Handbook v11, default) and ``"2017"``.
BENCHMARKS: dict[str, BenchmarkTable] = _load_benchmarks()
DEFAULT_BENCHMARK = "hb11"


def get_benchmark(version: str) -> BenchmarkTable:
    """The benchmark table `version`; unknown versions list the known ones."""
    try:
        return BENCHMARKS[version]
    except KeyError:
        raise AnalysisError(
            f"unknown UEQ benchmark {version!r}; known: {', '.join(BENCHMARKS)}"
        ) from None


def _ueq(
    responses: pd.DataFrame, registry: QuestionnaireRegistry | None, name: str
) -> tuple[Questionnaire, pd.DataFrame, np.ndarray, np.ndarray]:
    reg = builtin_registry() if registry is None else registry
    d = reg.get(name)
    clean = validate_responses(responses, registry=reg)
    if not (clean["questionnaire"] == name).any():
        raise DataError(f"the responses hold no {name!r} answers")
    keys, raw = item_matrix(clean, d)
    return d, keys, raw, recode(d, raw)


def ueq_inconsistency(
    responses: pd.DataFrame,
    *,
    threshold: int = 3,
    max_identical: int = 15,
    questionnaire: str = "ueq",
    registry: QuestionnaireRegistry | None = None,
) -> pd.DataFrame:
    """Per respondent (participant, condition) the handbook's inconsistency heuristics.

    A scale is critical when its best minus worst recoded item exceeds 3; a respondent is
    ``inconsistent`` with at least `threshold` critical scales (handbook: 3, or 2 as the
    stricter choice); ``identical`` when more than `max_identical` of the raw answers are the
    same value. Columns: participant, condition, critical_scales, critical, identical_answers,
    inconsistent, identical, flagged.
    """
    if isinstance(threshold, bool) or not isinstance(threshold, int | np.integer) or threshold < 1:
        raise AnalysisError(f"threshold must be an integer >= 1; got {threshold!r}")
    if isinstance(max_identical, bool) or not isinstance(max_identical, int | np.integer):
        raise AnalysisError(f"max_identical must be an integer; got {max_identical!r}")
    d, keys, raw, x = _ueq(responses, registry, questionnaire)
    crit_cols = []
    for s in d.subscales:
        idx = [d.items.index(i) for i in s.items]
        spread = x[:, idx].max(axis=1) - x[:, idx].min(axis=1)
        crit_cols.append(spread > 3)
    crit = np.column_stack(crit_cols)
    names = np.array([s.name for s in d.subscales])
    # most frequent raw answer per respondent
    ident = np.array([np.unique(r, return_counts=True)[1].max() for r in raw])
    out = keys.copy()
    out["critical_scales"] = crit.sum(axis=1)
    out["critical"] = [", ".join(names[row]) for row in crit]
    out["identical_answers"] = ident
    out["inconsistent"] = out["critical_scales"] >= threshold
    out["identical"] = out["identical_answers"] > max_identical
    out["flagged"] = out["inconsistent"] | out["identical"]
    return out


def standardized_alpha(items: np.ndarray) -> tuple[float, float]:
    """(mean inter-item correlation r̄, standardised α = k r̄ / (1 + (k − 1) r̄)) of an
    (n, k) matrix; NaN where α is undefined (`alpha_undefined_reason` says why)."""
    a = np.asarray(items, dtype=float)
    n, k = a.shape
    if k < 2:
        raise AnalysisError(f"Cronbach's alpha needs at least 2 items; got {k}")
    if n < 2 or np.any(a.std(axis=0) == 0):
        return float("nan"), float("nan")
    r = np.corrcoef(a, rowvar=False)
    rbar = float(r[np.triu_indices(k, 1)].mean())
    denom = 1 + (k - 1) * rbar
    if abs(denom) < 1e-12:  # r̄ = −1/(k − 1): α is a division by zero
        return rbar, float("nan")
    return rbar, k * rbar / denom


def alpha_undefined_reason(items: np.ndarray) -> str:
    """Why `standardized_alpha` of the (n, k) matrix is NaN, in words; "" when α is defined."""
    a = np.asarray(items, dtype=float)
    n = a.shape[0]
    if n < 2:
        return f"{n} respondent{'s' if n != 1 else ''}: correlations need at least 2"
    if np.any(a.std(axis=0) == 0):
        return "an item has no variance (all respondents gave the same answer)"
    rbar, alpha = standardized_alpha(a)
    if np.isnan(alpha):
        return f"mean inter-item r = {rbar:.2f} = −1/(k − 1): α is undefined (division by zero)"
    return ""


def ueq_alpha(
    responses: pd.DataFrame,
    *,
    by: str | None = "condition",
    questionnaire: str = "ueq",
    registry: QuestionnaireRegistry | None = None,
) -> pd.DataFrame:
    """Standardised Cronbach's α per scale (handbook: from the mean inter-item correlation of
    the recoded items), per `by` group (each condition is one product evaluation) or over all
    respondents (``by=None``). Columns: [condition,] scale, k, n, mean_r, alpha, note (why α
    is NaN, e.g. a single respondent; "" where it is defined)."""
    if by not in (None, "condition", "participant"):
        raise AnalysisError(f"by must be None, 'condition' or 'participant'; got {by!r}")
    d, keys, _raw, x = _ueq(responses, registry, questionnaire)
    groups = (
        [(None, np.ones(len(keys), bool))]
        if by is None
        else [(g, (keys[by] == g).to_numpy()) for g in keys[by].drop_duplicates()]
    )
    rows = []
    for g, mask in groups:
        for s in d.subscales:
            idx = [d.items.index(i) for i in s.items]
            sub = x[mask][:, idx]
            rbar, alpha = standardized_alpha(sub)
            row = {} if by is None else {by: g}
            row.update(scale=s.name, k=len(idx), n=int(mask.sum()), mean_r=rbar, alpha=alpha)
            row["note"] = alpha_undefined_reason(sub) if np.isnan(alpha) else ""
            rows.append(row)
    return pd.DataFrame(rows)


def ueq_benchmark(
    scores: pd.DataFrame, *, benchmark: str = DEFAULT_BENCHMARK, prefix: str = "ueq"
) -> pd.DataFrame:
    """Benchmark category per condition and scale from tidy scores (``ueq_<scale>`` measures):
    columns condition, scale, mean, n, category, benchmark."""
    table = get_benchmark(benchmark)
    need = {"condition", "measure", "value"}
    if not isinstance(scores, pd.DataFrame) or not need <= set(scores.columns):
        raise DataError(f"scores need the columns {sorted(need)}")
    rows = []
    for scale in table.scales:
        sub = scores.loc[scores["measure"] == f"{prefix}_{scale}"]
        for cond, g in sub.groupby("condition", sort=False):
            m = float(g["value"].mean())
            rows.append(
                {
                    "condition": cond,
                    "scale": scale,
                    "mean": m,
                    "n": len(g),
                    "category": table.category(scale, m),
                    "benchmark": table.version,
                }
            )
    if not rows:
        raise DataError(f"scores hold no {prefix}_<scale> measures to benchmark")
    return pd.DataFrame(rows)


__all__ = [
    "BENCHMARKS",
    "BORDER_TOL",
    "CATEGORIES",
    "DEFAULT_BENCHMARK",
    "BenchmarkTable",
    "alpha_undefined_reason",
    "get_benchmark",
    "standardized_alpha",
    "ueq_alpha",
    "ueq_benchmark",
    "ueq_inconsistency",
]
