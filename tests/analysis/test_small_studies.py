"""Tiny studies (1 or 2 participants, fewer participants than conditions): every part of the
report says what could not be computed and why, and everything else is still written."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import cli as analysis_cli
from analysis.figures import measure_figure, to_png, ueq_benchmark_figure
from analysis.hypotheses import Hypothesis, evaluate_hypothesis
from analysis.pipeline import analyze
from analysis.questionnaires import builtin_registry
from analysis.report import write_report
from analysis.ueq import alpha_undefined_reason, get_benchmark, standardized_alpha

CONDS = ("R-X", "R-H", "H-H", "R-T", "T-T")
QUESTIONNAIRES = ("understanding", "tlx", "quesi", "ueq")
HYPOTHESES = (
    Hypothesis("tlx_overall", "T-T", "lowest", id="H1"),
    Hypothesis("understanding_overall", "T-T", "higher_than", vs=("R-X",), id="H2"),
    Hypothesis("tlx_mental", "T-T", "lower_than", vs=("R-X",), significant=False, id="H2b"),
)
PERSPICUITY = ("2", "4", "13", "21")  # UEQ items of the perspicuity scale, none reversed but 4
UEQ_REVERSED = {"3", "4", "5", "9", "10", "12", "17", "18", "19", "21", "23", "24", "25"}


def responses(
    n: int, conds: tuple[str, ...] = CONDS, names: tuple[str, ...] = QUESTIONNAIRES, seed: int = 0
) -> pd.DataFrame:
    """Tidy answers of `n` participants, each item drawn uniformly from its answer scale."""
    reg = builtin_registry()
    rng = np.random.default_rng(seed)
    rows = []
    for p in range(n):
        for c in conds:
            for q in names:
                d = reg.get(q)
                scale = np.arange(d.min_value, d.max_value + d.step / 2, d.step)
                for item in d.items:
                    rows.append((f"P{p + 1}", c, q, item, str(float(rng.choice(scale)))))
    return pd.DataFrame(
        rows, columns=["participant", "condition", "questionnaire", "item", "value"]
    )


def value(df: pd.DataFrame, participant: str, condition: str, item: str) -> float:
    sel = (df["participant"] == participant) & (df["condition"] == condition) & (df["item"] == item)
    return float(df.loc[sel, "value"].iloc[0])


@pytest.fixture(scope="module")
def one(tmp_path_factory: pytest.TempPathFactory):
    df = responses(1)
    result = analyze(df, hypotheses=HYPOTHESES, conditions=CONDS)
    out = tmp_path_factory.mktemp("one")
    paths = write_report(result, out)
    return df, result, out, paths


def test_one_participant_skips_every_test_with_the_reason(one):
    _df, result, _out, _paths = one
    assert result.anova.empty and result.posthoc.empty and result.descriptives.empty
    assert set(result.skipped["measure"]) == set(result.catalog["measure"])
    assert result.skipped["reason"].str.contains("need at least 2 participants").all()
    assert result.friedman is None and result.mixed is None


def test_one_participant_hypotheses_say_why_no_test_and_direction_only_ones_use_the_means(one):
    df, result, _out, _paths = one
    v = {x.hypothesis.id: x for x in result.verdicts}
    assert v["H1"].tests[0].startswith("omnibus ANOVA: not available (need at least 2 participants")
    assert not v["H1"].confirmed and not v["H2"].confirmed
    assert any("no post-hoc test" in t for t in v["H2"].tests)
    # H2b needs only the direction: the single participant's mental-demand answers decide it
    expected = value(df, "P1", "T-T", "mental") < value(df, "P1", "R-X", "mental")
    assert v["H2b"].confirmed == expected


def test_one_participant_ueq_alpha_is_nan_with_the_reason(one):
    _df, result, _out, _paths = one
    a = result.ueq_alpha
    assert len(a) == 6 * len(CONDS) and a["alpha"].isna().all()
    assert (a["note"] == "1 respondent: correlations need at least 2").all()
    assert len(result.ueq_benchmark) == 6 * len(CONDS)  # the categories need only a mean
    assert len(result.ueq_flags) == len(CONDS)


def test_one_participant_report_is_written_with_observed_means_and_plain_reasons(one):
    df, _result, out, paths = one
    for name in ("scores", "anova", "posthoc", "descriptives", "ueq_alpha", "hypotheses"):
        assert paths[name].is_file()
    assert (out / "report.html").is_file()
    assert sorted(p.name for p in (out / "figures").iterdir()) == ["ueq_benchmark.png"]
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "Note: no measure could be tested (1 participant, 5 conditions)" in md
    assert md.count("No measure of this group could be tested") == len(QUESTIONNAIRES)
    assert "α not computed for 30 scale(s) (1 respondent" in md
    assert "every scale in every condition" in md
    # the observed-means table holds the single answers (no SD with one value)
    row = next(
        line for line in md.splitlines() if line.startswith("| tlx_mental | Mental demand |")
    )
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[2:7] == [f"{value(df, 'P1', c, 'mental'):.2f}" for c in CONDS]
    assert cells[7] == "1"


def ueq_two_respondents() -> pd.DataFrame:
    """Two UEQ respondents; in R-X their recoded perspicuity answers move together on two items
    and oppositely on the other two, so the mean inter-item r is exactly −1/3 = −1/(k − 1)."""
    rng = np.random.default_rng(1)
    rows = []
    pattern = {"P1": (1, 1, -1, -1), "P2": (-1, -1, 1, 1)}
    for p in ("P1", "P2"):
        for c in CONDS:
            rec = {str(i): int(rng.integers(-3, 4)) for i in range(1, 27)}
            if c == "R-X":
                rec.update(zip(PERSPICUITY, pattern[p]))
            for item, r in rec.items():
                raw = 4 - r if item in UEQ_REVERSED else r + 4
                rows.append((p, c, "ueq", item, str(raw)))
    return pd.DataFrame(
        rows, columns=["participant", "condition", "questionnaire", "item", "value"]
    )


def test_alpha_with_a_zero_denominator_is_nan_and_says_so():
    items = np.array([[1.0, 1.0, -1.0, -1.0], [-1.0, -1.0, 1.0, 1.0]])
    rbar, alpha = standardized_alpha(items)
    assert rbar == pytest.approx(-1 / 3) and np.isnan(alpha)
    assert "division by zero" in alpha_undefined_reason(items)
    assert alpha_undefined_reason(np.array([[1.0, 2.0], [2.0, 1.0], [3.0, 3.0]])) == ""
    assert "no variance" in alpha_undefined_reason(np.array([[1.0, 2.0], [1.0, 3.0]]))


def test_two_participants_are_tested_and_alpha_division_by_zero_is_reported(tmp_path: Path):
    df = pd.concat([responses(2, names=("understanding", "tlx")), ueq_two_respondents()])
    result = analyze(df, hypotheses=HYPOTHESES, conditions=CONDS)
    assert set(result.anova["measure"]) | set(result.skipped["measure"]) == set(
        result.catalog["measure"]
    )
    assert len(result.anova) > 0 and (result.anova["n_subjects"] == 2).all()
    assert (result.posthoc["df"] == 1).all()  # paired t with two participants
    assert len(result.posthoc) == 10 * len(result.anova)
    a = result.ueq_alpha.set_index(["condition", "scale"])
    assert np.isnan(a.loc[("R-X", "perspicuity"), "alpha"])
    assert "division by zero" in a.loc[("R-X", "perspicuity"), "note"]
    write_report(result, tmp_path)
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "R-X/perspicuity" in md and "Only 2 respondents in" in md
    assert {"tlx.png", "understanding.png", "ueq.png", "ueq_benchmark.png"} <= {
        p.name for p in (tmp_path / "figures").iterdir()
    }


def test_fewer_participants_than_conditions_leaves_mauchly_undefined_and_says_so(
    tmp_path: Path,
):
    result = analyze(responses(3, names=("tlx",)), conditions=CONDS)
    assert len(result.anova) == len(result.catalog)
    assert result.anova["mauchly_p"].isna().all()  # n = 3 < k = 5
    assert result.friedman is not None and len(result.friedman) == len(result.catalog)
    write_report(result, tmp_path)
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert f"Mauchly's test is undefined for {len(result.catalog)} measures" in md


def test_one_complete_of_two_participants_gives_no_anova_and_no_mixed_model(tmp_path: Path):
    df = responses(2, names=("understanding",))
    df = df.loc[~((df["participant"] == "P1") & (df["condition"] == "T-T"))]
    result = analyze(df, conditions=CONDS, mixed=True)
    assert result.anova.empty
    assert result.skipped["reason"].str.contains("got 1 of 2 (1 incomplete", regex=False).all()
    assert result.mixed is None
    write_report(result, tmp_path)
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    row = next(line for line in md.splitlines() if line.startswith("| understanding_q1 | Q1"))
    assert row.strip("|").split("|")[-1].strip() == "2"  # observed: both participants


def test_a_single_condition_is_reported_not_tested(tmp_path: Path):
    result = analyze(responses(3, conds=("R-X",), names=("tlx",)))
    assert result.anova.empty
    assert result.skipped["reason"].str.contains("needs at least 2 levels").all()
    write_report(result, tmp_path)
    assert "1 condition)" in (tmp_path / "report.md").read_text(encoding="utf-8")


def test_outcomes_of_one_participant_alone(tmp_path: Path):
    out = pd.DataFrame(
        {"participant": "P1", "condition": list(CONDS), "measure": "coverage", "value": 0.9}
    )
    result = analyze(None, outcomes=out)
    assert result.anova.empty and list(result.skipped["measure"]) == ["coverage"]
    write_report(result, tmp_path)
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "## Objective outcomes" in md and "| coverage | coverage | 0.90 |" in md


def test_hypothesis_with_an_empty_posthoc_table_without_columns():
    h = Hypothesis("tlx_overall", "T-T", "lowest")
    v = evaluate_hypothesis(
        h,
        means={"R-X": 50.0, "T-T": 40.0},
        posthoc=pd.DataFrame({"measure": []}),
        anova_p=None,
        unavailable="too few participants",
    )
    assert not v.confirmed
    assert v.tests == (
        "omnibus ANOVA: not available (too few participants)",
        "T-T (M = 40.00) vs R-X (M = 50.00): no post-hoc test",
    )


def test_figures_with_one_point_and_one_condition():
    desc = pd.DataFrame(
        {"condition": ["R-X"], "mean": [2.0], "ci_low": [np.nan], "ci_high": [np.nan]}
    )
    pairs = pd.DataFrame({"A": [], "B": [], "p_adj": []})
    png = to_png(measure_figure([("one", desc, pairs)], ["R-X"]))
    assert png.startswith(b"\x89PNG")
    means = pd.DataFrame({"condition": ["R-X"], "scale": ["efficiency"], "mean": [1.0]})
    assert to_png(ueq_benchmark_figure(means, get_benchmark("hb11"), ["R-X"])).startswith(
        b"\x89PNG"
    )


def test_cli_on_one_participant_exits_0_and_writes_the_report(tmp_path: Path, capsys):
    src = tmp_path / "responses.csv"
    responses(1, names=("tlx", "ueq")).to_csv(src, index=False)
    parser = argparse.ArgumentParser()
    analysis_cli.add_arguments(parser)
    args = parser.parse_args([str(src), "--out", str(tmp_path / "report")])
    assert analysis_cli.run(args) == 0
    assert "of 1 participants" in capsys.readouterr().out
    assert (tmp_path / "report" / "report.html").is_file()


def test_final_answers_are_summarised_per_measure_and_weights_are_noted(tmp_path: Path):
    final = responses(2, conds=("final",), names=("tlx",)).drop(columns="condition")
    weights = pd.DataFrame(
        {
            "participant": "P1",
            "questionnaire": "tlx_weights",
            "item": ["mental", "physical", "temporal", "performance", "effort", "frustration"],
            "value": ["5", "4", "3", "2", "1", "0"],
        }
    )
    result = analyze(responses(1, names=("tlx",)), final_responses=pd.concat([final, weights]))
    row = result.final.set_index("measure").loc["tlx_mental"]
    mental = final.loc[final["item"] == "mental", "value"].astype(float)
    assert (row["n"], row["mean"], row["sd"]) == (2, mental.mean(), pytest.approx(mental.std()))
    assert "tlx_weighted" not in set(result.final["measure"])
    assert "tlx_weights answered once at the end: not scored" in result.final_notes[0]
    write_report(result, tmp_path)
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "## Final questionnaires (asked once after all conditions)" in md
    assert (tmp_path / "final.csv").is_file()
    one = analyze(
        responses(1, names=("tlx",)), final_responses=final.loc[final["participant"] == "P1"]
    )
    assert one.final["sd"].isna().all() and (one.final["n"] == 1).all()
