"""``surfstudy analyze`` end to end on the shipped example study, and its HTML in Chromium."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from chromium import ARGS, CHROMIUM, sync_playwright_api

from study.cli import main

DATA = Path(__file__).resolve().parents[1] / "data"
EXPECTED = (
    "scores.csv",
    "descriptives.csv",
    "anova.csv",
    "posthoc.csv",
    "report.md",
    "report.html",
)


@pytest.fixture(scope="module")
def example_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report")
    code = main(
        [
            "analyze",
            str(DATA / "example_responses.csv"),
            "--out",
            str(out),
            "--outcomes",
            str(DATA / "example_outcomes.csv"),
            "--hypotheses",
            str(DATA / "example_hypotheses.yaml"),
        ]
    )
    assert code == 0
    return out


def test_analyze_writes_every_file(example_report: Path):
    for name in EXPECTED:
        assert (example_report / name).stat().st_size > 0, name
    for fig in ("tlx", "quesi", "ueq", "understanding", "outcomes", "ueq_benchmark"):
        assert (example_report / "figures" / f"{fig}.png").read_bytes()[:4] == b"\x89PNG"


def test_analyze_scores_every_measure_and_tests_it(example_report: Path):
    scores = pd.read_csv(example_report / "scores.csv")
    anova = pd.read_csv(example_report / "anova.csv")
    post = pd.read_csv(example_report / "posthoc.csv")
    measures = set(scores["measure"])
    assert {
        "tlx_overall",
        "tlx_weighted",
        "quesi_W",
        "ueq_novelty",
        "understanding_q5",
        "time_on_task_s",
        "iou",
        "coverage",
    } <= measures
    assert set(anova["measure"]) == measures and len(anova) == len(measures)
    assert (post.groupby("measure").size() == 10).all()  # 5 conditions: 10 pairs each


def test_report_states_effects_benchmark_flags_and_verdicts(example_report: Path, capsys):
    md = (example_report / "report.md").read_text()
    assert (
        "NASA-TLX: overall** (tlx_overall): a significant main effect of condition, F(4, 76)" in md
    )
    assert "UEQ Handbook v11 (2023) general benchmark" in md
    assert "| P07 | H-H | 0 |  | 26 |" in md  # the seeded careless respondent
    assert "UNVERIFIED" in md
    hyp = pd.read_csv(example_report / "hypotheses.csv").set_index("id")
    assert hyp.loc["H1", "verdict"] == "confirmed"
    assert hyp.loc["H2b", "verdict"] == "not confirmed"  # T-T mental demand is not below R-X


def test_participants_without_tlx_weights_are_listed_as_left_out(example_report: Path):
    responses = pd.read_csv(DATA / "example_responses.csv", dtype=str)
    weighted = set(responses.loc[responses["questionnaire"] == "tlx_weights", "participant"])
    without = sorted(set(responses["participant"]) - weighted)
    assert without  # the example has participants who gave no weights
    dropped = pd.read_csv(example_report / "dropped.csv")
    assert sorted(dropped.loc[dropped["measure"] == "tlx_weighted", "participant"]) == without
    anova = pd.read_csv(example_report / "anova.csv").set_index("measure")
    assert anova.loc["tlx_weighted", "n_subjects"] == 20 - len(without)
    md = (example_report / "report.md").read_text()
    assert "None: every analysed participant" not in md
    assert f"| tlx_weighted | {without[0]} | no value in any condition (tlx answered" in md


def test_study_directory_input_and_the_2017_benchmark(tmp_path: Path):
    study = tmp_path / "study"
    study.mkdir()
    shutil.copy(DATA / "example_responses.csv", study / "responses.csv")
    out = tmp_path / "out"
    responses = pd.read_csv(study / "responses.csv", dtype=str)
    few = responses["participant"].isin([f"P{i:02d}" for i in range(1, 7)])
    responses[(responses["questionnaire"] == "ueq") & few].to_csv(
        study / "responses.csv", index=False
    )
    assert main(["analyze", str(study), "--out", str(out), "--benchmark", "2017"]) == 0
    bench = pd.read_csv(out / "ueq_benchmark.csv")
    assert set(bench["benchmark"].astype(str)) == {"2017"}
    assert "[2017]" in (out / "report.md").read_text()


def test_bad_input_exits_with_code_2_and_the_reason(tmp_path: Path, capsys):
    assert main(["analyze", str(tmp_path / "none.csv"), "--out", str(tmp_path)]) == 2
    assert "INPUT not found" in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("participant,condition,questionnaire,item,value\nP1,A,quesi,1,9\n")
    assert main(["analyze", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "value 9 for participant 'P1', condition 'A', questionnaire 'quesi', item '1'" in err
    (tmp_path / "empty").mkdir()
    assert main(["analyze", str(tmp_path / "empty"), "--out", str(tmp_path / "o")]) == 2
    assert "holds no responses.csv" in capsys.readouterr().err


@pytest.mark.browser
def test_every_figure_of_the_html_report_loads_in_chromium(example_report: Path, tmp_path: Path):
    sync_api = sync_playwright_api()
    assert (
        main(
            [
                "analyze",
                str(DATA / "example_responses.csv"),
                "--out",
                str(tmp_path),
                "--outcomes",
                str(DATA / "example_outcomes.csv"),
            ]
        )
        == 0
    )
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=CHROMIUM,
            args=ARGS,
        )
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 900})
            requests: list[str] = []
            page.on("request", lambda r: requests.append(r.url))
            page.goto((example_report / "report.html").as_uri())
            page.wait_for_load_state("load")
            widths = page.eval_on_selector_all("img", "imgs => imgs.map(i => i.naturalWidth)")
            assert len(widths) == 6  # tlx, quesi, ueq, understanding, outcomes, UEQ benchmark
            assert all(w > 0 for w in widths), widths
            assert page.locator("h2", has_text="UEQ benchmark").count() == 1
            # self-contained: nothing but the page itself (and data: URLs) is requested
            assert [u for u in requests if not u.startswith(("file:", "data:"))] == []
            page.screenshot(path=str(tmp_path / "report.png"), full_page=False)
        finally:
            browser.close()


def test_questionnaire_file_replaces_the_quesi_key_and_bad_options_exit_2(tmp_path: Path, capsys):
    # W = items 1-3 under the study's key; values differ between participants and conditions
    answers = {
        ("P1", "A"): (5, 1),
        ("P1", "B"): (4, 2),
        ("P2", "A"): (4, 2),
        ("P2", "B"): (2, 3),
        ("P3", "A"): (3, 1),
        ("P3", "B"): (3, 3),
    }
    rows = [
        (p, c, "quesi", str(i), w if i <= 3 else rest)
        for (p, c), (w, rest) in answers.items()
        for i in range(1, 15)
    ]
    data = tmp_path / "r.csv"
    pd.DataFrame(
        rows, columns=["participant", "condition", "questionnaire", "item", "value"]
    ).to_csv(data, index=False)
    key = tmp_path / "quesi.yaml"
    items = ", ".join(f'"{i}"' for i in range(1, 15))
    key.write_text(
        f"name: quesi\nmin: 1\nmax: 5\nstep: 1\nitems: [{items}]\nsubscales:\n"
        '  - {name: W, items: ["1", "2", "3"]}\n'
    )
    out = tmp_path / "o"
    assert main(["analyze", str(data), "--out", str(out), "--questionnaire", str(key)]) == 0
    scores = pd.read_csv(out / "scores.csv")
    w = scores.loc[scores["measure"] == "quesi_W"].set_index(["participant", "condition"])
    assert w["value"].to_dict() == {k: v[0] for k, v in answers.items()}
    assert set(scores["measure"]) == {"quesi_overall", "quesi_W"}
    assert main(["analyze", str(data), "--out", str(out), "--alpha", "2"]) == 2
    assert "alpha must be a number in (0, 1); got 2.0" in capsys.readouterr().err
    assert main(["analyze", str(data), "--out", str(out), "--conditions", "A,C"]) == 2
    assert "unknown: ['C'], missing: ['B']" in capsys.readouterr().err


def test_mixed_flag_fits_the_mixed_model_for_a_dropped_participant(tmp_path: Path):
    key = tmp_path / "ease.yaml"
    key.write_text("name: ease\nmin: 1\nmax: 7\nstep: 1\nitems: [a]\n")  # one measure
    rng = np.random.default_rng(2)
    rows = [
        (f"P{p}", c, "ease", "a", int(rng.integers(1, 8)))
        for p in range(8)
        for c in ("A", "B", "C")
        if (p, c) != (2, "C")
    ]
    path = tmp_path / "r.csv"
    pd.DataFrame(
        rows, columns=["participant", "condition", "questionnaire", "item", "value"]
    ).to_csv(path, index=False)
    out = tmp_path / "o"
    assert (
        main(["analyze", str(path), "--out", str(out), "--questionnaire", str(key), "--mixed"]) == 0
    )
    mixed = pd.read_csv(out / "mixed.csv")
    assert mixed["measure"].tolist() == ["ease_overall"]
    assert (mixed["n_subjects"].item(), mixed["n_incomplete"].item()) == (8, 1)
    assert (
        main(["analyze", str(path), "--out", str(tmp_path / "o2"), "--questionnaire", str(key)])
        == 0
    )
    assert not (tmp_path / "o2" / "mixed.csv").exists()


def test_participants_file_plan_options_and_na_ids_on_the_command_line(tmp_path: Path, capsys):
    study = tmp_path / "study"
    study.mkdir()
    ids = ["NA", "None", "P3", "P4", "P5"]
    rng = np.random.default_rng(8)
    rows = [
        (p, c, "understanding", f"q{q}", int(np.clip(round(3 + s + rng.normal(0, 0.7)), 1, 5)))
        for p in ids
        for c, s in (("A", -1.2), ("B", 0.0), ("C", 0.6))
        for q in range(1, 6)
    ]
    pd.DataFrame(
        rows, columns=["participant", "condition", "questionnaire", "item", "value"]
    ).to_csv(study / "responses.csv", index=False)
    (study / "participants.csv").write_text(
        "participant,simulated,age,gender,robotics_experience,sanding_experience\n"
        "NA,true,24,female,yes,no\nNone,true,NA,male,no,no\nP3,true,30,male,yes,no\n"
        "P4,true,26,male,no,no\nP5,true,,female,no,no\n"
    )
    out = tmp_path / "o"
    args = ["analyze", str(study), "--out", str(out), "--padjust", "holm", "--hf-threshold", "0.6"]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "analysed 6 measures of 5 participants" in printed
    assert "SIMULATED DATA: All 5 analysed participants are simulated" in printed
    md = (out / "report.md").read_text()
    assert md.split("\n\n")[1].startswith("Note: SIMULATED DATA: All 5 analysed participants")
    assert (
        "The study involved 5 participants (3 male, 2 female) with a mean age of 26.67 ± 3.06 "
        "years (SD; ranging from 24 to 30), age not given by 2. Two participants had robotics "
        "experience. None had sanding experience."
    ) in md
    assert "Huynh–Feldt correction if ε_GG > .6, else" in md and "with Holm adjustment" in md
    assert set(pd.read_csv(out / "scores.csv", keep_default_na=False)["participant"]) == set(ids)
    bad = tmp_path / "people.csv"
    bad.write_text("participant,age\nNA,young\n")
    assert main(["analyze", str(study), "--out", str(out), "--participants", str(bad)]) == 2
    assert "participant 'NA': age 'young' is not a number of years" in capsys.readouterr().err
