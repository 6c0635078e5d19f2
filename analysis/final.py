"""The questionnaires asked once after all conditions (a study's ``questionnaires.final``,
exported as ``final_responses.csv``): rating questionnaires are scored as one pseudo-condition
and summarised per measure (n, mean, SD; there is no condition to compare, so no test); weights
questionnaires (the NASA-TLX's 15 pairwise comparisons, ``tlx_weights``) weight every
condition's ratings (`with_final_weights`)."""

from __future__ import annotations

import pandas as pd

from analysis.errors import DataError
from analysis.questionnaires import QuestionnaireRegistry, builtin_registry
from analysis.scoring import measure_catalog, score_responses, validate_responses

__all__ = ["FINAL_COLUMNS", "FINAL_CONDITION", "final_summary", "with_final_weights"]

#: the columns of a final responses table
FINAL_COLUMNS = ("participant", "questionnaire", "item", "value")
#: the condition label the final answers are validated and scored under
FINAL_CONDITION = "final"


def _check_final(final: pd.DataFrame) -> None:
    if not isinstance(final, pd.DataFrame):
        raise DataError(f"final responses must be a DataFrame; got {type(final).__name__}")
    missing = [c for c in FINAL_COLUMNS if c not in final.columns]
    if missing:
        raise DataError(
            f"final responses lack the columns {missing}; got {list(final.columns)}; required: "
            f"{', '.join(FINAL_COLUMNS)}"
        )


def with_final_weights(
    responses: pd.DataFrame,
    final: pd.DataFrame,
    *,
    registry: QuestionnaireRegistry | None = None,
) -> pd.DataFrame:
    """`responses` plus each participant's weights answered once at the end, copied into every
    condition in which that participant rated the questionnaire they weight.

    NASA-TLX protocols often ask the 15 pairwise comparisons once, after all conditions
    (``questionnaires.final: [tlx_weights]``): the weights are a property of the person, not
    of a condition. So the weighted score of each condition is Σ final weight × that
    condition's rating / 15 (`score_responses` then computes ``tlx_weighted`` per condition).
    Participants with ratings but no final weights get no weighted score; `analyze` lists
    them as left out. The final weights are checked like any answers (condition ``final`` in
    the errors); a participant who gave weights both per condition and at the end raises
    `DataError` (which to use is ambiguous). Neither input is modified; the added rows carry
    the ``order_position`` of their condition when `responses` has that column.
    """
    reg = builtin_registry() if registry is None else registry
    _check_final(final)
    clean = validate_responses(responses, registry=reg)
    fin = final.loc[:, list(FINAL_COLUMNS)].copy()
    fin["questionnaire"] = fin["questionnaire"].astype(str)
    added: list[pd.DataFrame] = []
    for w in dict.fromkeys(fin["questionnaire"]):
        if w not in reg or reg.get(w).kind != "weights":
            continue
        rated = [d.name for d in reg if d.weights == w]
        weights = fin.loc[fin["questionnaire"] == w]
        both = sorted(
            set(weights["participant"]) & set(clean.loc[clean["questionnaire"] == w, "participant"])
        )
        if both:
            raise DataError(
                f"participants {both} gave {w} both after the conditions and at the end; "
                "accepted: one or the other (remove one set)"
            )
        ratings = clean.loc[clean["questionnaire"].isin(rated)]
        if ratings.empty:
            continue  # weights without the ratings they weight (no tlx asked): nothing to weight
        cells = ratings.drop_duplicates(["participant", "condition"])
        # Check the final weights as answers of their own (condition "final"), each with one
        # set of the ratings they weight, which `validate_responses` asks for.
        first = cells.drop_duplicates("participant")[["participant", "condition"]]
        sample = ratings.merge(first, on=["participant", "condition"])
        used = weights.loc[weights["participant"].isin(set(first["participant"]))]
        check = pd.concat([used, sample[list(FINAL_COLUMNS)]], ignore_index=True)
        validate_responses(check.assign(condition=FINAL_CONDITION), registry=reg)
        keep = ["participant", "condition"] + (
            ["order_position"] if "order_position" in clean else []
        )
        copies = cells[keep].merge(weights, on="participant", how="inner")
        added.append(copies)
    if not added:
        return clean
    out = pd.concat([clean, *added], ignore_index=True)
    return validate_responses(out[clean.columns], registry=reg)


def final_summary(
    final: pd.DataFrame, *, registry: QuestionnaireRegistry | None = None
) -> tuple[pd.DataFrame, tuple[str, ...]]:
    """(measure, questionnaire, label, n, mean, sd — one row per scored measure; notes) of the
    final answers. Weights questionnaires (tlx_weights) are not scored on their own: a note
    says so. Bad answers raise the errors of `validate_responses` (condition ``final``)."""
    reg = builtin_registry() if registry is None else registry
    _check_final(final)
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
            f"{', '.join(weights)} answered once at the end: not scored on their own; they "
            "weight each condition's ratings (the weighted score per condition, e.g. "
            "tlx_weighted, uses them)",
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
