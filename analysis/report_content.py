"""What the report says, independent of its format: the sections in order (the simulated-data
notice, the participants paragraph, input and method, participants left out, one section per questionnaire or outcome group with its figure, mean (SD)
table and APA sentences, the UEQ benchmark, consistency and flags, the hypotheses) as
renderer-neutral blocks, and the figures as PNG bytes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import cast

import numpy as np
import pandas as pd

from analysis.apa import (
    friedman_sentence,
    mixed_sentence,
    no_leading_zero,
    posthoc_sentence,
    results_sentence,
)
from analysis.figures import measure_figure, to_png, ueq_benchmark_figure
from analysis.participants import participants_paragraph, simulated_note
from analysis.render import Block
from analysis.result import AnalysisResult
from analysis.ueq import BenchmarkTable, get_benchmark

__all__ = ["report_blocks"]

_METHOD = (
    "Method: one-way repeated-measures ANOVA per measure (within factor: condition). "
    "Mauchly's test of sphericity at α = {alpha}; when "
    "significant, Huynh–Feldt correction if ε_GG > {hf}, else Greenhouse–Geisser (Girden "
    "1992). Pairwise paired t-tests {adjust}. Error bars: 95 % confidence "
    "intervals; \\* p < .05, \\*\\* p < .001. Participants without a value in every condition "
    "are left out of that measure's ANOVA (listwise) and listed below."
)
_ADJUST_TEXT = {
    "bonf": "with Bonferroni adjustment",
    "bonferroni": "with Bonferroni adjustment",
    "holm": "with Holm adjustment",
    "none": "without adjustment for multiple comparisons",
}
_FLAG_COLUMNS = ["participant", "condition", "critical_scales", "critical", "identical_answers"]


def report_blocks(
    result: AnalysisResult, *, source: str = "", dpi: int = 80
) -> tuple[list[Block], dict[str, bytes]]:
    """The report as renderer-neutral blocks, and the figures as PNG bytes by name."""
    figures: dict[str, bytes] = {}
    table = get_benchmark(result.benchmark)
    blocks = _introduction(result, source) + _left_out(result)
    anova = result.anova.set_index("measure") if len(result.anova) else result.anova
    for group, title in result.group_titles.items():
        blocks += _group_section(result, anova, group, title, figures, dpi=dpi)
    blocks += _ueq_sections(result, table, figures, dpi=dpi)
    blocks += _final_section(result)
    blocks += _hypotheses_section(result)
    return blocks, figures


def _introduction(result: AnalysisResult, source: str) -> list[Block]:
    """Title, the simulated-data notice, the participants, what was analysed, the method
    (with what was done where Mauchly's test is undefined), and the analysis' notes."""
    analysed = result.scores["participant"].tolist()
    n_part = len(set(analysed))
    blocks: list[Block] = [("h1", "surfstudy analysis report")]
    simulated = simulated_note(result.participants, analysed)
    if simulated:
        blocks.append(("p", f"Note: {simulated}"))
    blocks.append(("h2", "Participants"))
    blocks.append(("p", participants_paragraph(result.participants, analysed)))
    blocks.append(("h2", "Data and method"))
    blocks.append(
        (
            "p",
            (f"Input: {source}. " if source else "")
            + (
                f"{n_part} participants, {len(result.conditions)} conditions "
                f"({', '.join(result.conditions)}), {len(result.catalog)} measures."
            ),
        )
    )
    method = _METHOD.format(
        alpha=no_leading_zero(f"{result.alpha:g}"),
        hf=no_leading_zero(f"{result.hf_threshold:g}"),
        adjust=_ADJUST_TEXT[result.padjust],
    )
    blocks.append(("p", method + _undefined_mauchly(result)))
    for note in result.notes:
        blocks.append(("p", f"Note: {note}"))
    if result.anova.empty and not result.skipped.empty:
        blocks.append(
            (
                "p",
                f"Note: no measure could be tested ({n_part} participant"
                f"{'s' if n_part != 1 else ''}, {len(result.conditions)} condition"
                f"{'s' if len(result.conditions) != 1 else ''}); the reasons are listed under "
                "'Participants left out', and each section gives the observed means only.",
            )
        )
    return blocks


def _undefined_mauchly(result: AnalysisResult) -> str:
    """What was done for the measures whose Mauchly test is undefined (fewer complete
    participants than conditions, or a singular covariance of the differences); "" if none."""
    a = result.anova
    if a.empty:
        return ""
    undefined = a.loc[(a["df1"] > 1) & a["mauchly_p"].isna()]
    if undefined.empty:
        return ""
    parts = []
    for _, row in undefined.iterrows():
        corr = str(row["correction"])
        eps = float(row["eps_gg"]) if corr == "GG" else min(float(row["eps_hf"]), 1.0)
        parts.append(
            f"{row['measure']} (n = {int(row['n_subjects'])}, {int(row['df1']) + 1} "
            f"conditions: {corr}, ε = {no_leading_zero(f'{eps:.2f}')})"
        )
    hf = no_leading_zero(f"{result.hf_threshold:g}")
    return (
        f" Mauchly's test is undefined for {len(parts)} measure"
        f"{'s' if len(parts) != 1 else ''} (fewer participants with complete data than "
        "conditions, or a singular covariance of the differences), so sphericity could not be "
        "tested and was not assumed: the correction was chosen from ε_GG alone, Huynh–Feldt if "
        f"ε_GG > {hf}, else Greenhouse–Geisser (also where ε_HF is undefined): "
        + "; ".join(parts)
        + "."
    )


def _left_out(result: AnalysisResult) -> list[Block]:
    """Participants dropped listwise, and measures without an ANOVA."""
    blocks: list[Block] = [("h2", "Participants left out")]
    if result.dropped.empty:
        blocks.append(
            (
                "p",
                "None: every analysed participant has a value in every condition "
                "for every measure.",
            )
        )
    else:
        blocks.append(("table", result.dropped))
    if not result.skipped.empty:
        blocks.append(("p", "Measures without an ANOVA (and why):"))
        blocks.append(("table", result.skipped))
    return blocks


def _group_section(
    result: AnalysisResult,
    anova: pd.DataFrame,
    group: str,
    title: str,
    figures: dict[str, bytes],
    *,
    dpi: int,
) -> list[Block]:
    """One questionnaire's (or the outcomes') figure, mean (SD) table and sentences; the
    figure is also added to `figures` under the group's name."""
    measures = list(result.catalog.loc[result.catalog["group"] == group, "measure"])
    analysed = [m for m in measures if m in anova.index]
    blocks: list[Block] = [("h2", title)]
    if not analysed:
        return blocks + _unanalysed_group(result, measures)
    labels = dict(zip(result.catalog["measure"], result.catalog["label"]))
    panels = [
        (
            labels.get(m, m),
            result.descriptives.loc[result.descriptives["measure"] == m],
            result.posthoc.loc[result.posthoc["measure"] == m],
        )
        for m in analysed
    ]
    fig = measure_figure(panels, result.conditions, suptitle=title, alpha=result.alpha)
    figures[group] = to_png(fig, dpi=dpi)
    blocks.append(("img", group, figures[group], f"{title}: means per condition"))
    blocks.append(("p", "Mean (SD) per condition:"))
    blocks.append(("table", _mean_sd_table(result, analysed)))
    blocks.append(("ul", [_measure_sentence(result, anova, m) for m in analysed]))
    return blocks


def _unanalysed_group(result: AnalysisResult, measures: Sequence[str]) -> list[Block]:
    """A group none of whose measures has an ANOVA: why (the distinct reasons), and the
    observed means per condition, so the data are still reported."""
    sk = result.skipped.loc[result.skipped["measure"].isin(measures)]
    reasons = list(dict.fromkeys(sk["reason"].astype(str)))
    why = f": {'; '.join(reasons)}" if reasons else ""
    blocks: list[Block] = [
        (
            "p",
            "No measure of this group could be tested (no ANOVA, post-hoc tests or figure)"
            f"{why}. Observed mean (SD) per condition (SD needs at least 2 values):",
        )
    ]
    blocks.append(("table", _observed_table(result, measures)))
    return blocks


def _observed_table(result: AnalysisResult, measures: Sequence[str]) -> pd.DataFrame:
    """measure, label, observed ``mean (SD)`` per condition (the mean alone with one value),
    n (participants with a value) — from the scores, without the listwise completeness."""
    labels = dict(zip(result.catalog["measure"], result.catalog["label"]))
    s = result.scores
    rows = []
    for m in measures:
        sub = s.loc[s["measure"] == m]
        stats = sub.groupby(sub["condition"].astype(str))["value"].agg(["mean", "std", "count"])
        row: dict[str, object] = {"measure": m, "label": labels.get(m, m)}
        for c in result.conditions:
            if c not in stats.index:
                row[c] = ""
                continue
            mean, sd = stats.loc[c, ["mean", "std"]].to_numpy(dtype=float)
            row[c] = f"{mean:.2f}" + ("" if np.isnan(sd) else f" ({sd:.2f})")
        row["n"] = int(sub["participant"].nunique())
        rows.append(row)
    return pd.DataFrame(rows)


def _measure_sentence(result: AnalysisResult, anova: pd.DataFrame, m: str) -> str:
    """The ANOVA sentence of measure `m`, then its post-hoc pairs when significant, the
    Friedman check for a single item and the mixed model when one was fitted."""
    labels = dict(zip(result.catalog["measure"], result.catalog["label"]))
    single = dict(zip(result.catalog["measure"], result.catalog["n_items"]))
    row = cast(pd.Series, anova.loc[m])  # one ANOVA row per measure
    label = labels.get(m, m)
    name = f"**{label}**" + ("" if label == m else f" ({m})")
    sentence = results_sentence(name, row, alpha=result.alpha)
    if float(row["p_corr"]) < result.alpha:
        sentence += " " + posthoc_sentence(
            result.posthoc.loc[result.posthoc["measure"] == m],
            alpha=result.alpha,
            padjust=result.padjust,
        )
    if single.get(m) == 1 and result.friedman is not None:
        frow = result.friedman.loc[result.friedman["measure"] == m]
        if len(frow):
            sentence += " " + friedman_sentence(frow.iloc[0], alpha=result.alpha)
    if result.mixed is not None and m in set(result.mixed["measure"]):
        mrow = result.mixed.loc[result.mixed["measure"] == m].iloc[0]
        sentence += " " + mixed_sentence(mrow, alpha=result.alpha)
    return sentence


def _mean_sd_table(result: AnalysisResult, measures: Sequence[str]) -> pd.DataFrame:
    """measure, label, ``mean (SD)`` per condition, n — one row per measure."""
    d = result.descriptives
    rows = []
    labels = dict(zip(result.catalog["measure"], result.catalog["label"]))
    for m in measures:
        sub = d.loc[d["measure"] == m].set_index("condition")
        row: dict[str, object] = {"measure": m, "label": labels.get(m, m)}
        for c in result.conditions:
            if c in sub.index:
                mean, sd = sub.loc[c, ["mean", "sd"]].to_numpy(dtype=float)
                row[c] = f"{mean:.2f} ({sd:.2f})"
            else:
                row[c] = ""
        row["n"] = int(sub["n"].iloc[0]) if len(sub) else 0
        rows.append(row)
    return pd.DataFrame(rows)


def _ueq_sections(
    result: AnalysisResult, table: BenchmarkTable, figures: dict[str, bytes], *, dpi: int
) -> list[Block]:
    """The UEQ benchmark chart and categories, scale consistency and flagged respondents —
    each when the analysis produced it; the chart is also added to `figures`."""
    blocks: list[Block] = []
    if result.ueq_benchmark is not None:
        blocks.append(("h2", f"UEQ benchmark ({table.version})"))
        blocks.append(
            (
                "p",
                f"Benchmark: {table.title} [{table.version}]. A scale mean must "
                "exceed a border to reach a category.",
            )
        )
        fig = ueq_benchmark_figure(result.ueq_benchmark, table, result.conditions)
        figures["ueq_benchmark"] = to_png(fig, dpi=dpi)
        blocks.append(
            (
                "img",
                "ueq_benchmark",
                figures["ueq_benchmark"],
                f"UEQ benchmark chart ({table.version})",
            )
        )
        cats = result.ueq_benchmark.pivot(index="scale", columns="condition", values="category")
        cats = cats.reindex(
            index=list(table.scales), columns=[c for c in result.conditions if c in cats.columns]
        )
        blocks.append(("table", cats.reset_index()))
    if result.ueq_alpha is not None:
        blocks.append(("h3", "UEQ scale consistency (standardised Cronbach's α)"))
        alpha_t = result.ueq_alpha.pivot(index="scale", columns="condition", values="alpha")
        alpha_t = alpha_t.reindex(
            index=[s for s in table.scales if s in alpha_t.index],
            columns=[c for c in result.conditions if c in alpha_t.columns],
        )
        blocks.append(("table", alpha_t.reset_index()))
        blocks += _alpha_notes(result.ueq_alpha)
    if result.ueq_flags is not None:
        flagged = result.ueq_flags.loc[result.ueq_flags["flagged"]]
        blocks.append(("h3", "UEQ inconsistent or careless answers"))
        if flagged.empty:
            blocks.append(("p", "No respondent is flagged."))
        else:
            blocks.append(
                ("p", "Flagged respondents (kept in the analysis; decide whether to exclude them):")
            )
            blocks.append(("table", flagged[_FLAG_COLUMNS]))
    return blocks


def _alpha_notes(alpha: pd.DataFrame) -> list[Block]:
    """Why some α are missing (one paragraph per reason, with the cells it applies to), and
    a caution when a condition has only two respondents (every correlation is then ±1)."""
    blocks: list[Block] = []
    if "note" not in alpha:
        return blocks
    missing = alpha.loc[alpha["note"].astype(str) != ""]
    for reason, g in missing.groupby("note", sort=False):
        if len(g) == len(alpha):
            where = "every scale" + (" in every condition" if "condition" in g else "")
        elif "condition" in g:
            where = ", ".join(f"{c}/{sc}" for c, sc in zip(g["condition"], g["scale"]))
        else:
            where = ", ".join(g["scale"])
        blocks.append(("p", f"α not computed for {len(g)} scale(s) ({reason}): {where}."))
    if "condition" in alpha and (alpha["n"] == 2).any():
        two = list(dict.fromkeys(alpha.loc[alpha["n"] == 2, "condition"].astype(str)))
        blocks.append(
            (
                "p",
                f"Only 2 respondents in {', '.join(two)}: every inter-item correlation is ±1 "
                "there, so α says little about consistency.",
            )
        )
    return blocks


def _final_section(result: AnalysisResult) -> list[Block]:
    """The questionnaires asked once after all conditions: mean (SD) and n per measure, no
    test (there is no condition to compare); none given: no section."""
    if result.final is None:
        return []
    blocks: list[Block] = [("h2", "Final questionnaires (asked once after all conditions)")]
    if result.final.empty:
        blocks.append(("p", "No final answers could be scored."))
    else:
        blocks.append(("table", result.final[["measure", "label", "n", "mean", "sd"]]))
    blocks += [("p", f"Note: {note}") for note in result.final_notes]
    return blocks


def _hypotheses_section(result: AnalysisResult) -> list[Block]:
    """The verdict on each hypothesis and the tests that decided it (none: no section)."""
    if not result.verdicts:
        return []
    rows = [
        {
            "id": v.hypothesis.id,
            "hypothesis": v.hypothesis.text or v.hypothesis.describe(),
            "verdict": v.label,
            "decided by": "; ".join(v.tests),
        }
        for v in result.verdicts
    ]
    return [("h2", "Hypotheses"), ("table", pd.DataFrame(rows))]
