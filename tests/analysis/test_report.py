"""APA formatting, the per-measure analysis, and the written report (on constructed data)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.anova import rm_anova
from analysis.apa import apa_anova, format_df, posthoc_sentence, results_sentence
from analysis.conditions import order_conditions
from analysis.errors import AnalysisError, DataError
from analysis.hypotheses import format_p
from analysis.outcomes import validate_outcomes
from analysis.pipeline import analyze
from analysis.posthoc import posthoc
from analysis.report import write_report

ROW = {
    "F": 12.7512,
    "df1_corr": 2.3502,
    "df2_corr": 44.6538,
    "p_corr": 2.1e-6,
    "np2": 0.4012,
    "correction": "GG",
    "eps_gg": 0.5876,
    "eps_hf": 0.61,
}


@pytest.mark.parametrize(
    ("p", "text"),
    [
        (0.0, "p < .001"),
        (0.000999, "p < .001"),
        (0.001, "p = .001"),
        (0.0123, "p = .012"),
        (0.05, "p = .050"),
        (0.4567, "p = .457"),
        (0.9994, "p = .999"),
        (0.9996, "p > .999"),
        (1.0, "p > .999"),
    ],
)
def test_p_values_are_formatted_apa_style_without_leading_zero(p: float, text: str):
    assert format_p(p) == text


def test_p_outside_0_1_is_rejected():
    with pytest.raises(AnalysisError, match=r"p must be a probability in \[0, 1\]; got 1.5"):
        format_p(1.5)
    with pytest.raises(AnalysisError, match="got nan"):
        format_p(float("nan"))


def test_degrees_of_freedom_are_integers_or_two_decimals():
    assert (format_df(4.0), format_df(76.0), format_df(2.3502), format_df(51.5)) == (
        "4",
        "76",
        "2.35",
        "51.50",
    )


def test_apa_sentence_of_the_paper_for_a_greenhouse_geisser_correction():
    assert apa_anova(ROW) == (
        "F(2.35, 44.65) = 12.75, p < .001, η²p = .40, Greenhouse–Geisser corrected (ε = .59)"
    )


def test_huynh_feldt_epsilon_is_reported_capped_at_one():
    row = dict(
        ROW, correction="HF", eps_gg=0.81, eps_hf=1.07, df1_corr=4.0, df2_corr=76.0, p_corr=0.0312
    )
    assert apa_anova(row) == (
        "F(4, 76) = 12.75, p = .031, η²p = .40, Huynh–Feldt corrected (ε = 1.00)"
    )
    row["eps_hf"] = 0.873
    assert apa_anova(row).endswith("Huynh–Feldt corrected (ε = .87)")


def test_uncorrected_sentence_has_no_correction_and_states_significance():
    row = dict(ROW, correction="none", df1_corr=4.0, df2_corr=76.0, p_corr=0.2)
    assert apa_anova(row) == "F(4, 76) = 12.75, p = .200, η²p = .40"
    assert results_sentence("TLX", row) == (
        "TLX: no significant main effect of condition, F(4, 76) = 12.75, p = .200, η²p = .40."
    )
    assert results_sentence("TLX", ROW).startswith("TLX: a significant main effect")
    with pytest.raises(AnalysisError, match="unknown correction 'X'"):
        apa_anova(dict(ROW, correction="X"))


def test_posthoc_sentence_orders_each_pair_lower_first():
    pairs = pd.DataFrame(
        {
            "A": ["R-X", "R-X"],
            "B": ["T-T", "H-H"],
            "mean_A": [40.0, 40.0],
            "mean_B": [20.0, 45.0],
            "p_adj": [0.0004, 0.3],
        }
    )
    assert posthoc_sentence(pairs) == "Bonferroni post-hoc tests: T-T < R-X (p < .001)."
    assert posthoc_sentence(pairs.iloc[1:]).startswith("No pairwise difference")


def understanding_data(n: int = 10, seed: int = 1, shift: dict | None = None) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    shift = shift or {"A": -1.5, "B": 0.0, "C": 0.5}
    rows = []
    for p in range(n):
        base = rng.normal(3, 0.4)
        for c, s in shift.items():
            for q in range(1, 6):
                v = int(np.clip(np.round(base + s + rng.normal(0, 0.7)), 1, 5))
                rows.append((f"P{p:02d}", c, "understanding", f"q{q}", v))
    return pd.DataFrame(
        rows, columns=["participant", "condition", "questionnaire", "item", "value"]
    )


def test_analyze_runs_the_contract_statistics_per_measure():
    data = understanding_data()
    res = analyze(data)
    assert list(res.catalog["measure"]) == ["understanding_overall"] + [
        f"understanding_q{i}" for i in range(1, 6)
    ]
    scores = res.scores.loc[res.scores["measure"] == "understanding_q3"]
    ref = rm_anova(scores, "value", "condition", "participant")
    got = res.anova.loc[res.anova["measure"] == "understanding_q3"]
    assert got["F"].item() == pytest.approx(ref["F"].item())
    assert got["p_corr"].item() == pytest.approx(ref["p_corr"].item())
    ref_pairs = posthoc(scores, "value", "condition", "participant")
    got_pairs = res.posthoc.loc[res.posthoc["measure"] == "understanding_q3"]
    np.testing.assert_allclose(got_pairs["p_adj"], ref_pairs["p_adj"])
    d = res.descriptives.loc[res.descriptives["measure"] == "understanding_overall"]
    assert len(d) == 3
    overall = res.scores.loc[res.scores["measure"] == "understanding_overall"]
    np.testing.assert_allclose(
        d.set_index("condition")["mean"].sort_index(),
        overall.groupby("condition")["value"].mean().sort_index(),
    )


def test_incomplete_participant_is_dropped_listwise_and_named_in_the_report(tmp_path: Path):
    data = understanding_data()
    data = data.loc[~((data["participant"] == "P03") & (data["condition"] == "B"))]
    res = analyze(data)
    assert set(res.dropped["participant"]) == {"P03"}
    assert set(res.dropped["measure"]) == set(res.catalog["measure"])
    assert (res.anova["n_subjects"] == 9).all()
    assert res.mixed is None  # the mixed model is opt-in
    paths = write_report(res, tmp_path)
    md = paths["report_md"].read_text()
    assert "## Participants left out" in md and "| P03 |" in md


def test_a_measure_without_enough_data_is_skipped_with_its_reason():
    data = understanding_data(n=6)
    out = pd.DataFrame(
        {
            "participant": ["P00", "P01"],
            "condition": ["A", "A"],
            "measure": ["iou", "iou"],
            "value": [0.5, 0.6],
        }
    )
    res = analyze(data, outcomes=out)
    assert res.skipped["measure"].tolist() == ["iou"]
    assert res.skipped["reason"].item() != ""


def test_outcomes_are_analysed_like_a_measure():
    data = understanding_data()
    rng = np.random.default_rng(5)
    keys = data[["participant", "condition"]].drop_duplicates()
    out = keys.assign(
        measure="time_on_task_s",
        value=rng.normal(100, 10, len(keys)) + (keys["condition"] == "A") * 40,
    )
    res = analyze(data, outcomes=out)
    assert "time_on_task_s" in set(res.anova["measure"])
    assert res.catalog.set_index("measure").loc["time_on_task_s", "group"] == "outcomes"
    res_only = analyze(None, outcomes=out)
    assert list(res_only.catalog["measure"]) == ["time_on_task_s"]


def test_bad_outcomes_are_rejected():
    good = pd.DataFrame(
        {"participant": ["P1"], "condition": ["A"], "measure": ["iou"], "value": [0.5]}
    )
    with pytest.raises(DataError, match=r"outcomes lack the columns \['value'\]"):
        validate_outcomes(good.drop(columns="value"))
    with pytest.raises(
        DataError,
        match="outcome value 'fast' for participant 'P1', condition "
        "'A', measure 'iou' is not a finite number",
    ):
        validate_outcomes(good.assign(value="fast"))
    with pytest.raises(DataError, match="duplicated outcome for participant 'P1'"):
        validate_outcomes(pd.concat([good, good]))
    clash = good.assign(measure="understanding_overall")
    with pytest.raises(DataError, match="clash with questionnaire measures"):
        analyze(understanding_data(), outcomes=clash)
    with pytest.raises(DataError, match="nothing to analyse"):
        analyze(None)


def test_conditions_follow_the_paper_order_or_a_given_one():
    assert order_conditions(["T-T", "Z", "R-X", "A", "H-H"]) == ("R-X", "H-H", "T-T", "A", "Z")
    assert order_conditions(["A", "B"], ["B", "A"]) == ("B", "A")
    with pytest.raises(DataError, match=r"unknown: \['C'\], missing: \['B'\]"):
        order_conditions(["A", "B"], ["A", "C"])


def test_bad_alpha_and_benchmark_are_rejected():
    with pytest.raises(AnalysisError, match="alpha must be a number in"):
        analyze(understanding_data(), alpha=1.5)
    with pytest.raises(AnalysisError, match="unknown UEQ benchmark 'x'"):
        analyze(understanding_data(), benchmark="x")


def test_input_tables_are_not_mutated():
    data = understanding_data()
    before = data.copy(deep=True)
    analyze(data)
    pd.testing.assert_frame_equal(data, before)


def test_report_html_is_self_contained_and_names_the_sections(tmp_path: Path):
    res = analyze(understanding_data())
    assert res.mixed is None  # nobody dropped: no mixed model needed
    paths = write_report(res, tmp_path)
    for name in ("scores", "descriptives", "anova", "posthoc", "report_md", "report_html"):
        assert paths[name].is_file()
    page = paths["report_html"].read_text()
    assert page.count('src="data:image/png;base64,') == 1
    assert "http://" not in page and "https://" not in page and 'src="figures' not in page
    assert "* p &lt; .05, ** p &lt; .001" in page and "\\*" not in page
    assert "<strong>Model understanding: overall</strong> (understanding_overall)" in page
    md = paths["report_md"].read_text()
    assert "![Model understanding: means per condition](figures/understanding.png)" in md
    assert "Model understanding: overall** (understanding_overall): a significant main" in md
    anova = pd.read_csv(paths["anova"])
    assert list(anova.columns[:4]) == ["measure", "source", "F", "df1"]


def test_significance_marks_follow_the_paper():
    from analysis.figures import stars

    assert (stars(0.0009), stars(0.001), stars(0.049), stars(0.05)) == ("**", "*", "*", "")


def test_bar_panel_draws_one_bracket_per_significant_pair_with_its_mark():
    from matplotlib.figure import Figure

    from analysis.figures import draw_bars

    desc = pd.DataFrame(
        {
            "condition": ["A", "B", "C"],
            "mean": [1.0, 2.0, 3.0],
            "ci_low": [0.5, 1.5, 2.5],
            "ci_high": [1.5, 2.5, 3.5],
        }
    )
    pairs = pd.DataFrame({"A": ["A", "A", "B"], "B": ["B", "C", "C"], "p_adj": [0.2, 0.0002, 0.03]})
    ax = Figure().subplots()
    draw_bars(ax, desc, pairs, ["A", "B", "C"], title="t")
    marks = sorted(t.get_text() for t in ax.texts)
    assert marks == ["*", "**"]
    brackets = [ln for ln in ax.lines if len(ln.get_xdata()) == 4]
    assert sorted(tuple(ln.get_xdata()) for ln in brackets) == [(0, 0, 2, 2), (1, 1, 2, 2)]
    # error bars span the CI: the caps sit at ci_low / ci_high
    from matplotlib.container import ErrorbarContainer

    err = next(c for c in ax.containers if isinstance(c, ErrorbarContainer))
    caps = err.lines[1]
    cap_y = sorted(round(float(y), 6) for c in caps for y in c.get_ydata())
    assert cap_y == [0.5, 1.5, 1.5, 2.5, 2.5, 3.5]
    top = max(desc["ci_high"])
    assert ax.get_ylim()[1] > top  # room for the brackets above the highest CI


def test_figure_without_panels_and_unknown_hypothesis_measure_are_rejected():
    from analysis.figures import measure_figure
    from analysis.hypotheses import Hypothesis, HypothesisError

    with pytest.raises(AnalysisError, match="needs at least one panel"):
        measure_figure([], ["A"])
    h = Hypothesis("ueq_fun", "A", "lowest", id="H7")
    with pytest.raises(
        HypothesisError,
        match="hypothesis 'H7': unknown measure 'ueq_fun'; known: understanding_overall",
    ):
        analyze(understanding_data(), hypotheses=[h])


def test_hypotheses_are_decided_inside_analyze():
    from analysis.hypotheses import Hypothesis

    res = analyze(
        understanding_data(n=16),
        hypotheses=[
            Hypothesis("understanding_overall", "A", "lowest", id="low"),
            Hypothesis("understanding_overall", "A", "highest", id="high"),
        ],
    )
    low, high = res.verdicts
    assert low.confirmed and not high.confirmed
    assert low.tests[0].startswith("omnibus ANOVA: p < .001")


def test_a_measure_without_error_variance_is_skipped_not_fatal():
    data = understanding_data(n=6)
    constant = data.assign(questionnaire="understanding")
    constant.loc[constant["item"] == "q2", "value"] = 3  # everyone answers q2 with 3
    res = analyze(constant)
    assert "understanding_q2" in set(res.skipped["measure"])
    assert "understanding_q2" not in set(res.anova["measure"])
    assert "understanding_q1" in set(res.anova["measure"])


def test_opt_in_mixed_model_keeps_the_incomplete_participant(tmp_path: Path):
    from analysis.mixed import mixed_model

    rng = np.random.default_rng(11)
    rows = [
        (f"P{p}", c, "iou", rng.normal(0.7, 0.05) + 0.1 * (c == "C"))
        for p in range(10)
        for c in ("A", "B", "C")
        if not (p == 3 and c == "B")
    ]
    out = pd.DataFrame(rows, columns=["participant", "condition", "measure", "value"])
    res = analyze(None, outcomes=out, mixed=True)
    assert set(res.dropped["participant"]) == {"P3"}
    ref = mixed_model(out, "value", "condition", "participant")
    row = res.mixed.set_index("measure").loc["iou"]
    assert (row["n_subjects"], row["n_incomplete"]) == (10, 1)
    assert row["lr_chi2"] == pytest.approx(ref.lr_chi2) and row["lr_p"] == pytest.approx(ref.lr_p)
    paths = write_report(res, tmp_path)
    assert (
        "Linear mixed model (random intercept per participant) keeping all 10 participants "
        "(1 incomplete): likelihood-ratio χ²(2) = "
    ) in paths["report_md"].read_text()
    assert paths["mixed"].is_file()


def test_friedman_check_is_reported_for_single_item_measures(tmp_path: Path):
    from analysis.nonparametric import friedman

    res = analyze(understanding_data())
    q2 = res.scores.loc[res.scores["measure"] == "understanding_q2"]
    ref = friedman(q2, "value", "condition", "participant")
    got = res.friedman.set_index("measure").loc["understanding_q2"]
    assert got["chi2"] == pytest.approx(ref["chi2"].item())
    md = write_report(res, tmp_path)["report_md"].read_text()
    q2_line = next(line for line in md.splitlines() if "(understanding_q2)" in line)
    assert "Non-parametric check (single ordinal item): Friedman χ²(2) = " in q2_line
    overall = next(line for line in md.splitlines() if "(understanding_overall)" in line)
    assert "Friedman" not in overall  # a mean of five items is not a single ordinal item
    assert (tmp_path / "friedman.csv").is_file()
