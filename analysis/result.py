"""The result of `analyze`: every table and verdict the report shows, in one frozen object."""

from __future__ import annotations

from dataclasses import dataclass, field

import pandas as pd

from analysis.hypotheses import Verdict

__all__ = ["AnalysisResult"]


@dataclass(frozen=True)
class AnalysisResult:
    """Everything the report shows; tables are tidy, with a ``measure`` column."""

    scores: pd.DataFrame
    catalog: pd.DataFrame
    """measure, group, role, label — in report order."""
    conditions: tuple[str, ...]
    descriptives: pd.DataFrame
    anova: pd.DataFrame
    posthoc: pd.DataFrame
    dropped: pd.DataFrame
    """measure, participant, reason: participants left out of a measure's ANOVA (listwise)."""
    skipped: pd.DataFrame
    """measure, reason: measures for which no ANOVA was possible."""
    alpha: float
    benchmark: str
    hf_threshold: float = 0.75
    """ε_GG above which a sphericity violation is Huynh–Feldt corrected (else Greenhouse–Geisser)."""
    padjust: str = "bonf"
    """The post-hoc p adjustment: bonf, holm or none."""
    participants: pd.DataFrame | None = None
    """The validated participants table (id, simulated, demographics) when one was given."""
    ueq_flags: pd.DataFrame | None = None
    ueq_alpha: pd.DataFrame | None = None
    ueq_benchmark: pd.DataFrame | None = None
    mixed: pd.DataFrame | None = None
    """measure + mixed-model tests, for measures with participants dropped from the ANOVA."""
    friedman: pd.DataFrame | None = None
    """measure + Friedman test (Kendall's W): the non-parametric check, reported in words for
    single-item (ordinal) measures."""
    final: pd.DataFrame | None = None
    """measure, questionnaire, label, n, mean, sd of the questionnaires asked once after all
    conditions (`analysis.final.final_summary`), when given."""
    final_notes: tuple[str, ...] = ()
    verdicts: tuple[Verdict, ...] = ()
    notes: tuple[str, ...] = ()
    group_titles: dict[str, str] = field(default_factory=dict)
