"""APA-style numbers and sentences for the report: degrees of freedom, the ANOVA's
``F(df1, df2) = F, p, η²p``, the significant post-hoc pairs, the Friedman check and the mixed
model, each from one row of the tidy tables the analysis produces."""

from __future__ import annotations

import pandas as pd

from analysis.errors import AnalysisError
from analysis.hypotheses import ADJUST_NAMES, format_p

__all__ = [
    "apa_anova",
    "format_df",
    "format_p",
    "friedman_sentence",
    "mixed_sentence",
    "no_leading_zero",
    "posthoc_sentence",
    "results_sentence",
]

_CORRECTION_NAMES = {"GG": "Greenhouse–Geisser", "HF": "Huynh–Feldt"}


def no_leading_zero(text: str) -> str:
    """``0.40`` → ``.40``, ``-0.40`` → ``-.40`` (APA: no leading zero for values bounded by 1)."""
    return (
        text.replace("-0.", "-.", 1)
        if text.startswith("-0.")
        else (text[1:] if text.startswith("0.") else text)
    )


def format_df(df: float) -> str:
    """Degrees of freedom: an integer as is (``4``), a corrected one to two decimals."""
    return str(round(df)) if abs(df - round(df)) < 1e-9 else f"{df:.2f}"


def apa_anova(row: pd.Series | dict, *, alpha: float | None = None) -> str:
    """``F(df1, df2) = F, p, η²p`` of one `rm_anova` row, with the sphericity correction
    applied: e.g. ``F(2.35, 44.65) = 12.75, p < .001, η²p = .40, Greenhouse–Geisser
    corrected (ε = .59)``. The ε of a Huynh–Feldt correction is the applied (capped) one.
    With `alpha`, p gets the digits that keep it on its side of alpha (`format_p`)."""
    r = dict(row)
    text = (
        f"F({format_df(float(r['df1_corr']))}, {format_df(float(r['df2_corr']))}) = "
        f"{float(r['F']):.2f}, {format_p(float(r['p_corr']), alpha=alpha)}, "
        f"η²p = {no_leading_zero(format(float(r['np2']), '.2f'))}"
    )
    corr = r["correction"]
    if corr in _CORRECTION_NAMES:
        eps = float(r["eps_gg"]) if corr == "GG" else min(float(r["eps_hf"]), 1.0)
        text += f", {_CORRECTION_NAMES[corr]} corrected (ε = {no_leading_zero(format(eps, '.2f'))})"
    elif corr != "none":
        raise AnalysisError(f"unknown correction {corr!r}; accepted: none, GG, HF")
    return text


def results_sentence(label: str, row: pd.Series | dict, *, alpha: float = 0.05) -> str:
    """One APA results sentence for a measure's ANOVA row."""
    sig = float(row["p_corr"]) < alpha
    effect = "a significant" if sig else "no significant"
    return f"{label}: {effect} main effect of condition, {apa_anova(row, alpha=alpha)}."


def posthoc_sentence(pairs: pd.DataFrame, *, alpha: float = 0.05, padjust: str = "bonf") -> str:
    """The significant adjusted comparisons in words, e.g. ``T-T < R-X (p < .001)``;
    `padjust` names the adjustment of ``p_adj`` (``bonf``, ``holm``, ``none``)."""
    if padjust not in ADJUST_NAMES:
        raise AnalysisError(
            f"padjust must be one of {', '.join(map(repr, ADJUST_NAMES))}; got {padjust!r}"
        )
    name = ADJUST_NAMES[padjust]
    sig = pairs.loc[pairs["p_adj"] < alpha]
    if sig.empty:
        if padjust == "none":
            return "No pairwise difference is significant (paired t-tests, unadjusted)."
        return f"No pairwise difference is significant after {name} correction."
    parts = []
    for a, b, ma, mb, p in zip(sig["A"], sig["B"], sig["mean_A"], sig["mean_B"], sig["p_adj"]):
        lo, hi = (a, b) if ma < mb else (b, a)
        parts.append(f"{lo} < {hi} ({format_p(float(p), alpha=alpha)})")
    label = (
        "Post-hoc paired t-tests (unadjusted)" if padjust == "none" else f"{name} post-hoc tests"
    )
    return f"{label}: " + "; ".join(parts) + "."


def friedman_sentence(row: pd.Series | dict, *, alpha: float | None = None) -> str:
    """The Friedman check in words: ``Friedman χ²(4) = 20.10, p < .001, W = .25``."""
    r = dict(row)
    w = no_leading_zero(format(float(r["kendall_w"]), ".2f"))
    return (
        f"Non-parametric check (single ordinal item): Friedman χ²({format_df(float(r['df']))}) "
        f"= {float(r['chi2']):.2f}, {format_p(float(r['p']), alpha=alpha)}, Kendall's W = {w}."
    )


def mixed_sentence(row: pd.Series | dict, *, alpha: float | None = None) -> str:
    """The mixed model in words: likelihood-ratio χ² and the participants it keeps."""
    r = dict(row)
    if r.get("error"):
        return f"The linear mixed model could not be fitted: {r['error']}"
    return (
        f"Linear mixed model (random intercept per participant) keeping all "
        f"{int(r['n_subjects'])} participants ({int(r['n_incomplete'])} incomplete): "
        f"likelihood-ratio χ²({int(r['lr_df'])}) = {float(r['lr_chi2']):.2f}, "
        f"{format_p(float(r['lr_p']), alpha=alpha)}."
    )
