"""The questionnaires asked once after all conditions (a study's ``questionnaires.final``,
exported as ``final_responses.csv``): scored as one pseudo-condition and summarised per
measure (n, mean, SD); there is no condition to compare, so no test."""

from __future__ import annotations

import pandas as pd

from analysis.errors import DataError
from analysis.questionnaires import QuestionnaireRegistry, builtin_registry
from analysis.scoring import measure_catalog, score_responses, validate_responses

__all__ = ["FINAL_COLUMNS", "FINAL_CONDITION", "final_summary"]

#: the columns of a final responses table
FINAL_COLUMNS = ("participant", "questionnaire", "item", "value")
#: the condition label the final answers are validated and scored under
FINAL_CONDITION = "final"


def final_summary(
    final: pd.DataFrame, *, registry: QuestionnaireRegistry | None = None
) -> tuple[pd.DataFrame, tuple[str, ...]]:
    """(measure, questionnaire, label, n, mean, sd — one row per scored measure; notes) of the
    final answers. Weights questionnaires (tlx_weights) are not scored on their own: a note
    says so. Bad answers raise the errors of `validate_responses` (condition ``final``)."""
    reg = builtin_registry() if registry is None else registry
    if not isinstance(final, pd.DataFrame):
        raise DataError(f"final responses must be a DataFrame; got {type(final).__name__}")
    missing = [c for c in FINAL_COLUMNS if c not in final.columns]
    if missing:
        raise DataError(
            f"final responses lack the columns {missing}; got {list(final.columns)}; required: "
            f"{', '.join(FINAL_COLUMNS)}"
        )
    columns = ["measure", "questionnaire", "label", "n", "mean", "sd"]
    empty = pd.DataFrame({c: [] for c in columns})
    if final.empty:
        return empty, ()
    df = final.loc[:, list(FINAL_COLUMNS)].assign(condition=FINAL_CONDITION)
    names = list(dict.fromkeys(df["questionnaire"].astype(str)))
    weights = [q for q in names if q in reg and reg.get(q).kind == "weights"]
    notes: tuple[str, ...] = ()
    if weights:
        notes = (
            f"{', '.join(weights)} answered once at the end: not scored on their own (they "
            "weight per-condition ratings; weighted scores need them in every condition)",
        )
    rated = df.loc[~df["questionnaire"].isin(weights)]
    if rated.empty:
        return empty, notes
    scores = score_responses(validate_responses(rated, registry=reg), registry=reg)
    stats = scores.groupby("measure", sort=False)["value"].agg(["count", "mean", "std"])
    cat = measure_catalog(reg, measures=scores["measure"]).set_index("measure")
    out = pd.DataFrame(
        {
            "measure": stats.index,
            "questionnaire": [cat.loc[m, "questionnaire"] for m in stats.index],
            "label": [cat.loc[m, "label"] for m in stats.index],
            "n": stats["count"].astype(int).to_numpy(),
            "mean": stats["mean"].to_numpy(),
            "sd": stats["std"].to_numpy(),  # NaN with one respondent
        }
    )
    return out.reset_index(drop=True), notes
