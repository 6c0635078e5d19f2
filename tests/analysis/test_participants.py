"""The participants table, the report's participants paragraph and the simulated-data notice."""

from __future__ import annotations

import statistics
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.errors import DataError
from analysis.participants import participants_paragraph, simulated_note, validate_participants
from analysis.pipeline import analyze
from analysis.report import write_report


def understanding(ids: list[str], seed: int = 3) -> pd.DataFrame:
    """Five-item understanding answers of `ids` in three conditions, condition A lower."""
    rng = np.random.default_rng(seed)
    rows = [
        (p, c, "understanding", f"q{q}", int(np.clip(round(3 + s + rng.normal(0, 0.8)), 1, 5)))
        for p in ids
        for c, s in (("A", -1.0), ("B", 0.0), ("C", 0.5))
        for q in range(1, 6)
    ]
    return pd.DataFrame(
        rows, columns=["participant", "condition", "questionnaire", "item", "value"]
    )


IDS = [f"P{i:02d}" for i in range(1, 21)]
AGES = [19, 22, 23, 24, 24, 25, 25, 25, 26, 26, 27, 27, 28, 29, 30, 31, 33, 35, 21, 22]


def paper_like_table(simulated: bool = False) -> pd.DataFrame:
    """20 participants like the box study: 16 male, 4 female, 8 with robotics experience,
    none with sanding experience."""
    return pd.DataFrame(
        {
            "participant": IDS,
            "simulated": [simulated] * 20,
            "age": AGES,
            "gender": ["male"] * 16 + ["female"] * 4,
            "robotics_experience": [True] * 8 + [False] * 12,
            "sanding_experience": [False] * 20,
        }
    )


def test_the_paragraph_states_n_gender_age_and_experience_as_the_paper_does():
    table = validate_participants(paper_like_table())
    mean, sd = statistics.mean(AGES), statistics.stdev(AGES)
    assert participants_paragraph(table, IDS) == (
        f"The study involved 20 participants (16 male, 4 female) with a mean age of "
        f"{mean:.2f} ± {sd:.2f} years (SD; ranging from {min(AGES)} to {max(AGES)}). "
        "Eight participants had robotics experience. None had sanding experience."
    )


def test_missing_columns_and_values_are_left_out_or_counted():
    only_ids = pd.DataFrame({"participant": IDS[:3]})
    assert participants_paragraph(validate_participants(only_ids), IDS[:3]) == (
        "The study involved 3 participants."
    )
    partial = pd.DataFrame(
        {
            "participant": ["A", "B", "C", "D"],
            "age": ["30", "", 40, np.nan],
            "gender": ["female", None, "male", "female"],
            "sanding_experience": ["none", "some", "none", None],
        }
    )
    text = participants_paragraph(validate_participants(partial), ["A", "B", "C", "D"])
    assert text == (
        "The study involved 4 participants (2 female, 1 male; gender not given by 1) with a "
        f"mean age of 35.00 ± {statistics.stdev([30, 40]):.2f} years (SD; ranging from 30 to "
        "40), age not given by 2. Sanding experience: none 2, some 1 (sanding experience not "
        "given by 1)."
    )


def test_ids_without_a_row_and_rows_without_data_are_named():
    table = validate_participants(paper_like_table().iloc[:18])  # P19, P20 have no row
    analysed = IDS[2:]  # P01, P02 have no data
    text = participants_paragraph(table, analysed)
    kept = AGES[2:18]
    assert text.startswith(
        f"The study involved 18 participants. Demographics are given for 16 of them (14 male, 2 female) "
        f"with a mean age of {statistics.mean(kept):.2f} ± {statistics.stdev(kept):.2f} years"
    )
    assert "No row in the participants table for P19, P20." in text
    assert "In the participants table but without data (not analysed): P01, P02." in text
    assert participants_paragraph(None, IDS) == (
        "The analysis includes 20 participants (no participants table was given)."
    )


def test_bool_like_flags_are_parsed_and_bad_values_are_rejected():
    table = validate_participants(
        pd.DataFrame({"participant": ["a", "b", "c", "d"], "simulated": ["true", "No", 1, "0"]})
    )
    assert table["simulated"].tolist() == [True, False, True, False]
    with pytest.raises(DataError, match=r"participant 'b': simulated = 'maybe' is not a yes/no"):
        validate_participants(pd.DataFrame({"participant": ["a", "b"], "simulated": [1, "maybe"]}))
    with pytest.raises(DataError, match=r"participant 'a': age 'old' is not a number of years"):
        validate_participants(pd.DataFrame({"participant": ["a"], "age": ["old"]}))
    with pytest.raises(DataError, match=r"age -3 is not a number of years in \(0, 150\)"):
        validate_participants(pd.DataFrame({"participant": ["a"], "age": [-3]}))
    with pytest.raises(DataError, match=r"ids \['a'\] appear more than once"):
        validate_participants(pd.DataFrame({"participant": ["a", "b", "a"]}))
    with pytest.raises(DataError, match="empty participant id in row 1"):
        validate_participants(pd.DataFrame({"participant": ["a", " "]}))
    with pytest.raises(DataError, match="has no 'participant' column; got \\['id'\\]"):
        validate_participants(pd.DataFrame({"id": ["a"]}))
    with pytest.raises(DataError, match="participants must be a pandas DataFrame; got list"):
        validate_participants(["a"])  # type: ignore[arg-type]


def test_simulated_data_are_announced_at_the_top_of_the_report(tmp_path: Path):
    data = understanding(IDS)
    res = analyze(data, participants=paper_like_table(simulated=True))
    md = write_report(res, tmp_path)["report_md"].read_text()
    head = md.split("\n\n")
    assert head[0] == "# surfstudy analysis report"
    assert head[1].startswith("Note: SIMULATED DATA: All 20 analysed participants are simulated")
    assert "for piloting and power planning only; they are not evidence" in head[1]
    assert head[2] == "## Participants" and head[3].startswith("The study involved 20 participants")
    html = (tmp_path / "report.html").read_text()
    assert '<p class="note">Note: SIMULATED DATA' in html

    some = paper_like_table().assign(simulated=[True, True] + [False] * 18)
    assert simulated_note(validate_participants(some), IDS).startswith(
        "SIMULATED DATA: 2 of the 20 analysed participants are simulated"
    )
    real = write_report(analyze(data, participants=paper_like_table()), tmp_path / "real")
    assert "SIMULATED" not in real["report_md"].read_text()
    assert (
        "SIMULATED" not in write_report(analyze(data), tmp_path / "none")["report_md"].read_text()
    )
