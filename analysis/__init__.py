"""Questionnaire scoring, repeated-measures ANOVA with sphericity corrections, post-hoc tests,
figures and the report. Reads tidy tables only; imports nothing of the other packages.

`mixed_model` / `MixedModelResult` are loaded on first use: statsmodels is the slowest import
and `surfstudy analyze` does not need it."""

from typing import TYPE_CHECKING, Any

from analysis.anova import ANOVA_COLUMNS, dropped_participants, rm_anova
from analysis.apa import apa_anova, format_df, format_p, results_sentence
from analysis.batch_anova import BatchAnova, batch_rm_anova
from analysis.batch_hypotheses import (
    BatchMeasure,
    PowerEstimate,
    batch_analysis,
    batch_confirmed,
    batch_verdicts,
    power_estimate,
    power_table,
)
from analysis.batch_posthoc import BatchPosthoc, batch_adjust_p, batch_posthoc
from analysis.descriptives import DESCRIPTIVE_COLUMNS, descriptives
from analysis.errors import AnalysisError, DataError, QuestionnaireError
from analysis.final import FINAL_COLUMNS, final_summary, with_final_weights
from analysis.hypotheses import (
    Hypothesis,
    HypothesisError,
    Verdict,
    evaluate_hypothesis,
    load_hypotheses,
    parse_hypotheses,
)
from analysis.nonparametric import FRIEDMAN_COLUMNS, WILCOXON_COLUMNS, friedman, wilcoxon_posthoc
from analysis.outcomes import validate_outcomes
from analysis.participants import PARTICIPANT_COLUMNS, validate_participants
from analysis.pipeline import analyze
from analysis.posthoc import POSTHOC_COLUMNS, posthoc
from analysis.questionnaires import (
    BUILTIN_NAMES,
    DefinitionError,
    DuplicateAnswerError,
    MissingItemError,
    NonNumericValueError,
    OutOfRangeError,
    Questionnaire,
    QuestionnaireRegistry,
    Subscale,
    UnknownItemError,
    UnknownQuestionnaireError,
    WeightsError,
    builtin_questionnaire,
    builtin_registry,
    load_questionnaire,
)
from analysis.report import write_report
from analysis.result import AnalysisResult
from analysis.scoring import (
    RESPONSE_COLUMNS,
    SCORE_COLUMNS,
    measure_catalog,
    recode,
    score_responses,
    tlx_weights_from_comparisons,
    validate_responses,
)
from analysis.tables import read_table
from analysis.ueq import (
    BENCHMARKS,
    CATEGORIES,
    DEFAULT_BENCHMARK,
    BenchmarkTable,
    alpha_undefined_reason,
    get_benchmark,
    standardized_alpha,
    ueq_alpha,
    ueq_benchmark,
    ueq_inconsistency,
)

if TYPE_CHECKING:
    from analysis.mixed import MixedModelResult, mixed_model


def __getattr__(name: str) -> Any:
    if name in ("mixed_model", "MixedModelResult"):
        from analysis import mixed

        return getattr(mixed, name)
    raise AttributeError(f"module 'analysis' has no attribute {name!r}")


__all__ = [
    "ANOVA_COLUMNS",
    "BENCHMARKS",
    "BUILTIN_NAMES",
    "CATEGORIES",
    "DEFAULT_BENCHMARK",
    "DESCRIPTIVE_COLUMNS",
    "FINAL_COLUMNS",
    "FRIEDMAN_COLUMNS",
    "PARTICIPANT_COLUMNS",
    "POSTHOC_COLUMNS",
    "RESPONSE_COLUMNS",
    "SCORE_COLUMNS",
    "WILCOXON_COLUMNS",
    "AnalysisError",
    "AnalysisResult",
    "BatchAnova",
    "BatchMeasure",
    "BatchPosthoc",
    "BenchmarkTable",
    "DataError",
    "DefinitionError",
    "DuplicateAnswerError",
    "Hypothesis",
    "HypothesisError",
    "MissingItemError",
    "MixedModelResult",
    "NonNumericValueError",
    "OutOfRangeError",
    "PowerEstimate",
    "Questionnaire",
    "QuestionnaireError",
    "QuestionnaireRegistry",
    "Subscale",
    "UnknownItemError",
    "UnknownQuestionnaireError",
    "Verdict",
    "WeightsError",
    "alpha_undefined_reason",
    "analyze",
    "apa_anova",
    "batch_adjust_p",
    "batch_analysis",
    "batch_confirmed",
    "batch_posthoc",
    "batch_rm_anova",
    "batch_verdicts",
    "builtin_questionnaire",
    "builtin_registry",
    "descriptives",
    "dropped_participants",
    "evaluate_hypothesis",
    "final_summary",
    "format_df",
    "format_p",
    "friedman",
    "get_benchmark",
    "load_hypotheses",
    "load_questionnaire",
    "measure_catalog",
    "mixed_model",
    "parse_hypotheses",
    "posthoc",
    "power_estimate",
    "power_table",
    "read_table",
    "recode",
    "results_sentence",
    "rm_anova",
    "score_responses",
    "standardized_alpha",
    "tlx_weights_from_comparisons",
    "ueq_alpha",
    "ueq_benchmark",
    "ueq_inconsistency",
    "validate_outcomes",
    "validate_participants",
    "validate_responses",
    "wilcoxon_posthoc",
    "with_final_weights",
    "write_report",
]
