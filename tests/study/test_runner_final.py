"""The protocol's final questionnaires (asked once after all conditions): the runner asks them,
the store keeps them (schema version 2, ``final_responses``), the export writes them.

Sessions run on the small study of tests/study/test_runner.py (chair, HMD map, Poisson depth 6;
about a second each)."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pandas as pd
import pytest

from analysis.questionnaires import builtin_registry
from analysis.scoring import validate_responses
from study import SCHEMA_VERSION, Store, StoreError, export_study
from study.commands.simulate import prepare
from study.runner import (
    SimulatedFactory,
    _final_todo,
    _protocol_environment,
    derive_seed,
    run_session,
    run_study,
)

PROTOCOL = """\
kind: study
title: Final questionnaires (tests)
workpiece: chair
target: seat_area
sensor: hmd
task:
  tau: 0.02
  iterations_per_update: 10
  poisson_depth: 6
conditions: [T-T, H-H]
counterbalancing:
  design: latin
  seed: 0
steps: [intro, contacts, edit, plan_validate, deploy]
questionnaires:
  after_each: [understanding]
  final: [{final}]
participants: 1
simulation:
  behaviour:
    max_taps: 10
    max_strokes: 5
"""
SEED = 7


def make_study(tmp: Path, name: str, final: str = "ueq, tlx_weights") -> Path:
    proto = tmp / f"{name}.yaml"
    proto.write_text(PROTOCOL.format(final=final))
    return prepare(None, str(proto), str(tmp / name), 1, SEED)


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    study_dir = make_study(tmp_path_factory.mktemp("final"), "s")
    assert run_study(study_dir, progress=False) == {"P01": 2}
    return study_dir


def test_the_final_questionnaires_are_asked_once_after_all_conditions(finished: Path):
    reg = builtin_registry()
    with Store.open(finished, read_only=True) as store:
        final = store.final_responses_table()
        assert list(final.columns) == ["participant", "questionnaire", "item", "value"]
        assert list(dict.fromkeys(final["questionnaire"])) == ["ueq", "tlx_weights"]
        for q in ("ueq", "tlx_weights"):
            d = reg.get(q)
            sub = final.loc[final["questionnaire"] == q]
            assert sorted(sub["item"]) == sorted(d.items)  # every item once
            assert sub["value"].between(d.min_value, d.max_value).all()
        weights = final.loc[final["questionnaire"] == "tlx_weights", "value"]
        assert weights.sum() == reg.get("tlx_weights").weights_sum  # the 15 pairwise choices
        # not mixed into the per-condition answers
        assert set(store.responses_table()["questionnaire"]) == {"understanding"}
        assert _final_todo(store) == []
    # a second run has nothing left to do and asks nothing again
    assert run_study(finished, progress=False) == {}


def test_the_export_writes_the_final_answers_in_the_tidy_and_the_wide_table(
    finished: Path, tmp_path: Path
):
    with Store.open(finished, read_only=True) as store:
        export_study(store, tmp_path)
        expected = store.final_responses_table()
    got = pd.read_csv(tmp_path / "final_responses.csv", dtype={"item": str})
    assert got["simulated"].all()
    pd.testing.assert_frame_equal(got.drop(columns="simulated"), expected, check_dtype=False)
    # the tidy responses format but for the condition: analysis reads the UEQ as one "final"
    # condition (tlx_weights alone are refused: they weight tlx ratings, none asked at the end)
    ueq = got.loc[got["questionnaire"] == "ueq"].drop(columns="simulated")
    assert len(validate_responses(ueq.assign(condition="final"))) == 26
    wide = pd.read_csv(tmp_path / "wide.csv")
    ueq1 = expected.loc[(expected["questionnaire"] == "ueq") & (expected["item"] == "1"), "value"]
    assert wide.loc[0, "final.ueq.1"] == float(ueq1.iloc[0])


def test_the_psych_ds_dataset_holds_the_final_answers_as_their_own_data_file(
    finished: Path, tmp_path: Path
):
    import json
    import re

    from study.psychds import DATA_FILE_PATTERN

    with Store.open(finished, read_only=True) as store:
        export_study(store, tmp_path)
    ds = tmp_path / "psychds"
    name = "study-chair_description-finalresponses_data.csv"
    assert re.fullmatch(DATA_FILE_PATTERN, name)
    assert (ds / "data" / name).read_bytes() == (tmp_path / "final_responses.csv").read_bytes()
    desc = json.loads((ds / "dataset_description.json").read_text())
    described = {v["name"]: v["description"] for v in desc["variableMeasured"]}
    for column in pd.read_csv(ds / "data" / name, nrows=0).columns:
        assert column in described and described[column] != column
    assert "once after all conditions" in described["questionnaire"]
    assert "finalresponses" in (ds / "README.md").read_text()


def test_without_final_questionnaires_the_psych_ds_dataset_has_no_final_file(tmp_path: Path):
    study_dir = make_study(tmp_path, "none", final="")
    with Store.open(study_dir, read_only=True) as store:
        export_study(store, tmp_path / "out")
    names = {p.name for p in (tmp_path / "out" / "psychds" / "data").iterdir()}
    assert not any("finalresponses" in n for n in names) and len(names) == 3


def test_a_resumed_study_answers_the_final_questionnaires_as_an_uninterrupted_one(
    finished: Path, tmp_path: Path
):
    study_dir = make_study(tmp_path, "s")
    factory = SimulatedFactory(SEED)
    with Store.open(study_dir) as store:  # the sessions ran, the run stopped before the end
        proto = store.protocol
        conditions = {c.name: c for c in proto.conditions}
        env = _protocol_environment(proto, SEED)
        for row in store.plan().itertuples():
            cond = conditions[row.condition]
            seed = derive_seed(SEED, row.participant, row.condition)
            who = factory(row.participant, cond, row.position, seed, proto)
            run_session(store, row.participant, cond, who, seed=seed, env=env)
        assert store.final_responses_table().empty
        assert _final_todo(store) == ["P01"]
    assert run_study(study_dir, progress=False) == {"P01": 0}
    with (
        Store.open(study_dir, read_only=True) as a,
        Store.open(finished, read_only=True) as b,
    ):
        pd.testing.assert_frame_equal(a.final_responses_table(), b.final_responses_table())


def test_the_store_refuses_bad_final_answers(finished: Path, tmp_path: Path):
    with Store.open(finished) as store:
        with pytest.raises(StoreError, match="has final 'ueq' answers already"):
            store.add_final_responses("P01", "ueq", {"1": 4})
        with pytest.raises(StoreError, match=r"'tlx' is not a final questionnaire.*ueq, tlx"):
            store.add_final_responses("P01", "tlx", {"mental": 50})
        with pytest.raises(StoreError, match="no answers given"):
            store.add_final_responses("P01", "ueq", {})
    fresh = make_study(tmp_path, "fresh")
    with Store.open(fresh) as store:
        with pytest.raises(StoreError, match=r"'P01' has not finished every condition \(T-T, H-H"):
            store.add_final_responses("P01", "ueq", {"1": 4})


def test_a_version_1_store_is_migrated_for_writing_and_read_as_having_none(tmp_path: Path):
    study_dir = make_study(tmp_path, "old", final="ueq")
    db = study_dir / "study.sqlite"
    conn = sqlite3.connect(db)
    conn.executescript("DROP TABLE final_responses; PRAGMA user_version = 1;")
    conn.close()
    with Store.open(study_dir, read_only=True) as store:
        assert store.final_responses_table().empty
    with Store.open(study_dir) as store:
        assert store.final_responses_table().empty
    conn = sqlite3.connect(db)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION == 2
    assert conn.execute("SELECT COUNT(*) FROM final_responses").fetchone()[0] == 0
    conn.close()


def test_without_final_questionnaires_the_export_has_only_the_header(tmp_path: Path):
    study_dir = make_study(tmp_path, "none", final="")
    with Store.open(study_dir, read_only=True) as store:
        assert _final_todo(store) == []
        export_study(store, tmp_path / "out")
    text = (tmp_path / "out" / "final_responses.csv").read_text()
    assert text == "participant,questionnaire,item,value,simulated\n"


def test_surfstudy_analyze_reports_the_final_questionnaires(finished: Path, tmp_path: Path):
    from study.cli import main

    out = tmp_path / "report"
    assert main(["analyze", str(finished), "--out", str(out)]) == 0
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "## Final questionnaires (asked once after all conditions)" in md
    assert "| ueq_efficiency |" in md  # one respondent: mean, no SD
    assert "tlx_weights answered once at the end: not scored" in md
    final = pd.read_csv(out / "final.csv")
    assert (final["n"] == 1).all() and final["sd"].isna().all()
