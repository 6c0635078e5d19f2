"""`analyze`: the whole analysis of a study. Scores the questionnaire responses, adds the
objective outcomes as further measures, and runs per measure the descriptives, the
repeated-measures ANOVA, the Bonferroni post-hoc tests, the Friedman check and (on request) the
mixed model; then the UEQ extras, the hypothesis verdicts and the report's notes."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from analysis.anova import rm_anova
from analysis.conditions import order_conditions
from analysis.descriptives import descriptives
from analysis.errors import AnalysisError, DataError
from analysis.final import final_summary, with_final_weights
from analysis.hypotheses import Hypothesis, HypothesisError, Verdict, evaluate_hypothesis
from analysis.nonparametric import friedman
from analysis.outcomes import validate_outcomes
from analysis.participants import validate_participants
from analysis.posthoc import padjust_method, posthoc
from analysis.questionnaires import QuestionnaireRegistry, builtin_registry
from analysis.result import AnalysisResult
from analysis.scoring import KEYS, measure_catalog, score_responses, validate_responses
from analysis.ueq import (
    DEFAULT_BENCHMARK,
    get_benchmark,
    ueq_alpha,
    ueq_benchmark,
    ueq_inconsistency,
)

__all__ = ["MIXED_COLUMNS", "analyze"]

#: The columns of `MixedModelResult` copied into the ``mixed`` table.
MIXED_COLUMNS = (
    "n_subjects",
    "n_incomplete",
    "n_obs",
    "lr_chi2",
    "lr_df",
    "lr_p",
    "wald_chi2",
    "wald_df",
    "wald_p",
    "converged",
)


def analyze(
    responses: pd.DataFrame | None,
    *,
    outcomes: pd.DataFrame | None = None,
    registry: QuestionnaireRegistry | None = None,
    hypotheses: Sequence[Hypothesis] = (),
    benchmark: str = DEFAULT_BENCHMARK,
    alpha: float = 0.05,
    hf_threshold: float = 0.75,
    padjust: str = "bonf",
    conditions: Sequence[str] | None = None,
    ueq_threshold: int = 3,
    mixed: bool = False,
    participants: pd.DataFrame | None = None,
    final_responses: pd.DataFrame | None = None,
) -> AnalysisResult:
    """Score `responses`, add `outcomes` as further measures, and run per measure the
    descriptives (95 % CI), `rm_anova` (the paper's Mauchly → HF/GG rule at `alpha`) and the
    paired `posthoc` tests adjusted by `padjust` (``bonf``, ``holm``, ``none``); UEQ flags, α
    and benchmark categories when UEQ was answered; verdicts for `hypotheses`. With
    ``mixed=True``, for each measure whose ANOVA had to drop participants listwise, also the
    random-intercept linear mixed model that keeps them (off by default: statsmodels' fit takes
    about a second per measure). `participants` (columns of
    `analysis.participants.PARTICIPANT_COLUMNS`, all but ``participant`` optional) feeds the
    report's participants paragraph and its simulated-data notice. `final_responses`
    (participant, questionnaire, item, value: asked once after all conditions) are summarised
    per measure in ``result.final`` (`analysis.final.final_summary`), without tests; weights
    among them (``tlx_weights``) weight each condition's ratings (`with_final_weights`), so
    ``tlx_weighted`` is tested per condition like any measure.

    Participants without a value of a measure in every condition are listed in
    ``result.dropped`` with the reason, also those with no value of it at all (e.g. no
    NASA-TLX weights, so no ``tlx_weighted``). Outcome participant ids or conditions that match
    no questionnaire respondent raise `DataError`. No input is modified."""
    if not (isinstance(alpha, int | float) and 0 < float(alpha) < 1):
        raise AnalysisError(f"alpha must be a number in (0, 1); got {alpha!r}")
    if not (isinstance(hf_threshold, int | float) and 0 < float(hf_threshold) <= 1):
        raise AnalysisError(f"hf_threshold must be a number in (0, 1]; got {hf_threshold!r}")
    padjust_method(padjust)
    get_benchmark(benchmark)
    people = None if participants is None else validate_participants(participants)
    reg = builtin_registry() if registry is None else registry
    if final_responses is not None and responses is not None:
        responses = with_final_weights(responses, final_responses, registry=reg)
    clean, all_scores, catalog = _measures(responses, outcomes, reg)
    causes = _absence_causes(clean, all_scores, reg)
    everyone = list(dict.fromkeys(all_scores["participant"]))
    conds = order_conditions(all_scores["condition"].astype(str).tolist(), conditions)
    all_scores["condition"] = all_scores["condition"].astype(str)

    rows = _Rows()
    for measure in catalog["measure"]:
        data = all_scores.loc[all_scores["measure"] == measure].copy()
        data["condition"] = pd.Categorical(
            data["condition"], categories=[c for c in conds if c in set(data["condition"])]
        )
        _test_measure(
            rows,
            measure,
            data,
            everyone=everyone,
            causes=causes.get(measure, {}),
            order=conds,
            plan=_Plan(float(alpha), float(hf_threshold), padjust, mixed),
        )

    desc, anova, post = _stack(rows.desc), _stack(rows.anova), _stack(rows.post)
    result_kwargs: dict = {}
    if rows.friedman:
        result_kwargs["friedman"] = _stack(rows.friedman)
    if rows.mixed:
        result_kwargs["mixed"] = pd.DataFrame(rows.mixed)
    if final_responses is not None:
        result_kwargs["final"], result_kwargs["final_notes"] = final_summary(
            final_responses, registry=reg
        )
    if clean is not None and (clean["questionnaire"] == "ueq").any() and "ueq" in reg:
        result_kwargs["ueq_flags"] = ueq_inconsistency(clean, threshold=ueq_threshold, registry=reg)
        result_kwargs["ueq_alpha"] = ueq_alpha(clean, registry=reg)
        result_kwargs["ueq_benchmark"] = ueq_benchmark(all_scores, benchmark=benchmark)
    verdicts = [
        _verdict(
            h, catalog, all_scores, desc, anova, post, rows.skipped, alpha=alpha, padjust=padjust
        )
        for h in hypotheses
    ]
    titles = {d.name: d.title for d in reg}
    titles["outcomes"] = "Objective outcomes"
    return AnalysisResult(
        scores=all_scores,
        catalog=catalog,
        conditions=conds,
        descriptives=desc,
        anova=anova,
        posthoc=post,
        dropped=pd.DataFrame(rows.dropped, columns=["measure", "participant", "reason"]),
        skipped=pd.DataFrame(rows.skipped, columns=["measure", "reason"]),
        alpha=float(alpha),
        hf_threshold=float(hf_threshold),
        padjust=padjust,
        benchmark=benchmark,
        participants=people,
        verdicts=tuple(verdicts),
        notes=_notes(reg, catalog),
        group_titles={g: titles.get(g, g) for g in dict.fromkeys(catalog["group"])},
        **result_kwargs,
    )


def _measures(
    responses: pd.DataFrame | None, outcomes: pd.DataFrame | None, reg: QuestionnaireRegistry
) -> tuple[pd.DataFrame | None, pd.DataFrame, pd.DataFrame]:
    """(validated responses or None, tidy scores of every measure, catalog in report order)."""
    parts: list[pd.DataFrame] = []
    catalog_parts: list[pd.DataFrame] = []
    clean = None
    if responses is not None:
        clean = validate_responses(responses, registry=reg)
        scores = score_responses(clean, registry=reg)
        parts.append(scores[["participant", "condition", "measure", "value"]])
        q_cat = measure_catalog(reg, measures=scores["measure"])
        catalog_parts.append(q_cat.rename(columns={"questionnaire": "group"}))
    if outcomes is not None:
        out = validate_outcomes(outcomes)
        clash = sorted(set(out["measure"]) & set(parts[0]["measure"])) if parts else []
        if clash:
            raise DataError(f"outcome measures {clash} clash with questionnaire measures")
        if parts:
            _check_outcome_ids(out, parts[0])
        parts.append(out)
        names = list(dict.fromkeys(out["measure"]))
        catalog_parts.append(
            pd.DataFrame(
                {
                    "measure": names,
                    "group": "outcomes",
                    "role": "outcome",
                    "label": names,
                    "n_items": 0,
                }
            )
        )
    if not parts:
        raise DataError("nothing to analyse: give responses, outcomes or both")
    return clean, pd.concat(parts, ignore_index=True), pd.concat(catalog_parts, ignore_index=True)


def _check_outcome_ids(out: pd.DataFrame, scores: pd.DataFrame) -> None:
    """Outcomes must belong to respondents: an outcome participant id or condition that no
    questionnaire answer has is a typo or a mismatch, never a new participant."""
    for col, what in (("participant", "participant ids"), ("condition", "conditions")):
        known = list(dict.fromkeys(scores[col]))
        known_set = set(known)
        stray = [v for v in dict.fromkeys(out[col]) if v not in known_set]
        if stray:
            shown = ", ".join(map(repr, known[:10])) + (" …" if len(known) > 10 else "")
            raise DataError(
                f"outcome {what} {stray} match no questionnaire respondent (known: {shown}); "
                "fix the ids (the same spelling and type in both tables), or analyse the "
                "outcomes alone"
            )


def _absence_causes(
    clean: pd.DataFrame | None, scores: pd.DataFrame, reg: QuestionnaireRegistry
) -> dict[str, dict[tuple[object, object], str]]:
    """Per weighted measure, the (participant, condition) cells whose ratings were answered but
    have no score because the weights were not: the reason a participant is left out of it."""
    causes: dict[str, dict[tuple[object, object], str]] = {}
    if clean is None:
        return causes
    for d in reg:
        if d.weights is None or not (clean["questionnaire"] == d.name).any():
            continue
        measure = f"{d.prefix}_weighted"
        rated = clean.loc[clean["questionnaire"] == d.name, KEYS].drop_duplicates()
        scored = scores.loc[scores["measure"] == measure, KEYS]
        have = set(map(tuple, scored.to_numpy().tolist()))
        cause = f"{d.name} answered without {d.weights}"
        causes[measure] = {
            (p, c): cause for p, c in rated.to_numpy().tolist() if (p, c) not in have
        }
    return causes


def _with_cause(
    reason: str,
    participant: object,
    causes: dict[tuple[object, object], str],
    order: Sequence[str],
) -> str:
    """`reason` plus, where known, why the participant's cells are missing (conditions in
    report `order`)."""
    by_cause: dict[str, set[str]] = {}
    for (p, c), why in causes.items():
        if p == participant:
            by_cause.setdefault(why, set()).add(str(c))
    if not by_cause:
        return reason
    parts = []
    for why, conds in by_cause.items():
        where = (
            "every condition" if conds >= set(order) else ", ".join(c for c in order if c in conds)
        )
        parts.append(f"{why} in {where}")
    return f"{reason} ({'; '.join(parts)})"


@dataclass(frozen=True)
class _Plan:
    """The analysis plan every measure is tested with."""

    alpha: float
    hf_threshold: float
    padjust: str
    mixed: bool


@dataclass
class _Rows:
    """The per-measure results as they accumulate, one list per output table."""

    desc: list[pd.DataFrame] = field(default_factory=list)
    anova: list[pd.DataFrame] = field(default_factory=list)
    post: list[pd.DataFrame] = field(default_factory=list)
    friedman: list[pd.DataFrame] = field(default_factory=list)
    dropped: list[dict[str, object]] = field(default_factory=list)
    skipped: list[dict[str, object]] = field(default_factory=list)
    mixed: list[dict[str, object]] = field(default_factory=list)


def _test_measure(
    rows: _Rows,
    measure: str,
    data: pd.DataFrame,
    *,
    everyone: Sequence[object],
    causes: dict[tuple[object, object], str],
    order: Sequence[str],
    plan: _Plan,
) -> None:
    """Add one measure's tests to `rows`, or the reason there is no ANOVA to `rows.skipped`.
    Participants of the study (`everyone`) without a complete set of values are added to
    `rows.dropped`, with the cause from `causes` where one is known."""
    try:
        a = rm_anova(
            data,
            "value",
            "condition",
            "participant",
            alpha=plan.alpha,
            hf_threshold=plan.hf_threshold,
        )
        p = posthoc(data, "value", "condition", "participant", padjust=plan.padjust)
        d = descriptives(data, "value", "condition", "participant", ci=0.95)
    except AnalysisError as exc:
        rows.skipped.append({"measure": measure, "reason": str(exc)})
        return
    if not np.all(np.isfinite(a["p_corr"].to_numpy(dtype=float))):
        rows.skipped.append(
            {
                "measure": measure,
                "reason": "the ANOVA is undefined "
                f"(F = {float(a['F'].iloc[0]):g}): no error variance",
            }
        )
        return
    a = a.assign(n_subjects=a.attrs.get("n_subjects"))
    for frame, target in ((a, rows.anova), (p, rows.post), (d, rows.desc)):
        f = frame.copy()
        f.insert(0, "measure", measure)
        target.append(f)
    try:
        fr = friedman(data, "value", "condition", "participant")
        fr.insert(0, "measure", measure)
        rows.friedman.append(fr)
    except (AnalysisError, ValueError):
        pass  # fewer than three conditions: no Friedman test (scipy needs k >= 3)
    dropped = a.attrs.get("dropped", [])
    reasons = {participant: reason for participant, reason in dropped}
    present = set(data["participant"])
    for participant in everyone:
        if participant in reasons:
            reason = reasons[participant]
        elif participant not in present:
            reason = "no value in any condition"
        else:
            continue
        rows.dropped.append(
            {
                "measure": measure,
                "participant": participant,
                "reason": _with_cause(reason, participant, causes, order),
            }
        )
    if dropped and plan.mixed:
        rows.mixed.append(_mixed_row(measure, data))


def _mixed_row(measure: str, data: pd.DataFrame) -> dict[str, object]:
    """The mixed model of one measure, or the reason it could not be fitted."""
    from analysis.mixed import mixed_model  # statsmodels' formula stack: import only when needed

    try:
        res = mixed_model(data, "value", "condition", "participant")
    except AnalysisError as exc:
        return {"measure": measure, "error": str(exc)}
    return {"measure": measure, **{c: getattr(res, c) for c in MIXED_COLUMNS}, "error": ""}


def _stack(frames: list[pd.DataFrame]) -> pd.DataFrame:
    """One tidy table from the per-measure ones; condition labels as text."""
    out = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame({"measure": []})
    for col in ("condition", "A", "B"):
        if col in out:
            out[col] = out[col].astype(str)
    return out


def _verdict(
    h: Hypothesis,
    catalog: pd.DataFrame,
    all_scores: pd.DataFrame,
    desc: pd.DataFrame,
    anova: pd.DataFrame,
    post: pd.DataFrame,
    skipped: Sequence[dict[str, object]],
    *,
    alpha: float,
    padjust: str,
) -> Verdict:
    """The verdict on `h`; from the raw means when its measure has no ANOVA (the reason from
    `skipped` then goes into the verdict's tests)."""
    if h.measure not in set(catalog["measure"]):
        raise HypothesisError(
            f"hypothesis {h.id!r}: unknown measure {h.measure!r}; known: "
            f"{', '.join(catalog['measure'])}"
        )
    m_desc = desc.loc[desc["measure"] == h.measure]
    if m_desc.empty:
        grouped = all_scores.loc[all_scores["measure"] == h.measure].groupby("condition")
        means = {str(k): float(v) for k, v in grouped["value"].mean().items()}
        a_p = None
        why = [str(r["reason"]) for r in skipped if r["measure"] == h.measure]
    else:
        why = []
        means = {str(k): float(v) for k, v in zip(m_desc["condition"], m_desc["mean"])}
        a_p = float(anova.loc[anova["measure"] == h.measure, "p_corr"].iloc[0])
    return evaluate_hypothesis(
        h,
        means=means,
        posthoc=post.loc[post["measure"] == h.measure],
        anova_p=a_p,
        alpha=alpha,
        padjust=padjust,
        unavailable="; ".join(why),
    )


def _notes(reg: QuestionnaireRegistry, catalog: pd.DataFrame) -> tuple[str, ...]:
    """Warnings the report shows at the top (an unverified QUESI key in use)."""
    notes = []
    quesi = reg.get("quesi") if "quesi" in reg else None
    if quesi is not None and not quesi.verified and (catalog["group"] == "quesi").any():
        notes.append(
            "QUESI subscales use the shipped item key, which is UNVERIFIED (the official key "
            "could not be checked); the QUESI total does not depend on it. Replace the key "
            "with `--questionnaire FILE` before reporting QUESI subscales."
        )
    return tuple(notes)
