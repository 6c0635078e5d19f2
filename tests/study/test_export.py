"""Exports and the study subcommands: tidy CSVs that `surfstudy analyze` reads, the wide
table, events, the Psych-DS layout, byte-identical output, and init/plan/status/analyze."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import builtin_questionnaire, validate_outcomes, validate_responses
from study import Store, assign_orders
from study.cli import main
from study.export import EXPORT_FILES, export_study
from study.psychds import DATA_FILE_PATTERN

ROOT = Path(__file__).resolve().parents[2]
BOX = ROOT / "protocols" / "box_sanding.yaml"
N = 10


def _answers(name: str, rng: np.random.Generator) -> dict[str, float]:
    q = builtin_questionnaire(name)
    ticks = np.arange(q.min_value, q.max_value + q.step / 2, q.step)
    return {item: float(rng.choice(ticks)) for item in q.items}


def _fill(store: Store, seed: int, *, order: list[tuple[str, str]] | None = None) -> None:
    """Run every planned session with seeded answers and outcomes (in `order` if given)."""
    pairs = order or list(zip(store.plan()["participant"], store.plan()["condition"]))
    for pid in dict.fromkeys(p for p, _ in pairs):
        store.add_participant(
            pid,
            simulated=True,
            demographics={
                "age": 20 + int(pid[1:]),
                "gender": "female" if int(pid[1:]) % 3 else "male",
            },
        )
    for pid, cond in pairs:
        rng = np.random.default_rng(
            [seed, int(pid[1:]), store.protocol.condition_names.index(cond)]
        )
        sid = store.start_session(pid, cond)
        store.log_event(sid, "contacts", {"points": rng.normal(size=(2, 3)).round(3)}, 1.5)
        for q in store.protocol.questionnaires.after_each:
            store.add_responses(sid, q, _answers(q, rng))
        store.add_outcomes(
            sid, {"iou": float(rng.uniform()), "time_on_task_s": 100 * rng.uniform()}
        )
        store.finish_session(sid)


@pytest.fixture
def study_dir(tmp_path: Path) -> Path:
    d = tmp_path / "box"
    assert main(["init", str(d), "--protocol", str(BOX), "--participants", str(N)]) == 0
    store = Store.open(d)
    _fill(store, seed=1)
    store.close()
    return d


def _files(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def test_init_writes_the_protocols_counterbalanced_plan(tmp_path: Path, capsys) -> None:
    d = tmp_path / "s"
    assert main(["init", str(d), "--protocol", str(BOX), "--participants", "7"]) == 0
    out = capsys.readouterr().out
    assert "plan for 7 participants (williams, seed 0)" in out
    assert "warning: 7 participants do not complete" in out
    store = Store.open(d)
    plan = store.plan()
    orders = {p: g["condition"].tolist() for p, g in plan.groupby("participant", sort=False)}
    proto = store.protocol
    with pytest.warns(UserWarning):
        expected = assign_orders(proto.condition_names, 7, "williams", seed=0)
    assert orders == expected


def test_init_refuses_a_bad_protocol_without_a_traceback(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(BOX.read_text().replace("design: williams", "design: greco"))
    assert main(["init", str(tmp_path / "s"), "--protocol", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("surfstudy init: error:") and "counterbalancing.design" in err
    assert not (tmp_path / "s").exists()


def test_plan_and_status_show_the_state(study_dir: Path, capsys) -> None:
    assert main(["plan", str(study_dir)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert any(line.startswith("P01") and line.count("+") == 5 for line in lines)
    assert main(["status", str(study_dir)]) == 0
    out = capsys.readouterr().out
    assert f"sessions: {5 * N} of {5 * N} done" in out
    assert "next: none, the study is complete" in out
    assert f"{N} added ({N} simulated)" in out


def test_status_lists_aborted_attempts_and_the_next_session(tmp_path: Path, capsys) -> None:
    d = tmp_path / "s"
    main(["init", str(d), "--protocol", str(BOX), "--participants", "10"])
    store = Store.open(d)
    store.add_participant("P01", simulated=False)
    first = store.plan()["condition"].iloc[0]
    sid = store.start_session("P01", first)
    store.abort_session(sid, "robot stopped")
    store.close()
    capsys.readouterr()
    assert main(["status", str(d)]) == 0
    out = capsys.readouterr().out
    assert f"aborted: P01 {first} (session {sid}): robot stopped" in out
    assert f"next: P01 in {first}" in out


def test_the_exports_are_the_tables_the_analysis_reads(study_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(["export", str(study_dir), "--out", str(out)]) == 0
    for name in EXPORT_FILES:
        assert (out / name).is_file(), name
    resp = pd.read_csv(out / "responses.csv")
    validate_responses(resp)
    assert resp["simulated"].all()
    assert len(resp) == N * 5 * (5 + 6 + 14)  # understanding, tlx, quesi items
    store = Store.open(study_dir)
    pd.testing.assert_frame_equal(
        resp.drop(columns="simulated").astype({"item": str}),
        store.responses_table().astype({"value": "int64"}),
        check_dtype=False,
    )
    outc = pd.read_csv(out / "outcomes.csv")
    validate_outcomes(outc)
    expected = store.outcomes_table()
    assert np.allclose(outc["value"], expected["value"], rtol=1e-9)
    wide = pd.read_csv(out / "wide.csv")
    assert wide["participant"].tolist() == [f"P{i:02d}" for i in range(1, N + 1)]
    row = resp.query("participant == 'P03' and condition == 'R-H/M' and item == 'mental'")
    assert wide.set_index("participant").loc["P03", "R-H/M.tlx.mental"] == row["value"].item()
    assert set(wide.filter(like=".position").iloc[0]) == {1, 2, 3, 4, 5}
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert len(events) == N * 5 and {e["type"] for e in events} == {"contacts"}
    assert all(
        set(e) == {"participant", "condition", "position", "seq", "t", "type", "payload"}
        for e in events
    )


def test_the_psych_ds_dataset_names_every_column_and_flags_simulated_data(
    study_dir: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    export_study(Store.open(study_dir), out)
    ds = out / "psychds"
    desc = json.loads((ds / "dataset_description.json").read_text())
    assert desc["@context"] == "https://schema.org/" and desc["@type"] == "Dataset"
    assert desc["name"] and desc["description"].startswith("SIMULATED DATA")
    assert desc["schemaVersion"].startswith("Psych-DS 1.5")
    assert "simulated data" in desc["keywords"]
    named = {v["name"] for v in desc["variableMeasured"]}
    files = sorted((ds / "data").iterdir())
    assert {f.name for f in files} == {
        "study-box_description-participants_data.csv",
        "study-box_description-responses_data.csv",
        "study-box_description-outcomes_data.csv",
    }
    for f in files:
        assert re.fullmatch(DATA_FILE_PATTERN, f.name)
        columns = pd.read_csv(f, nrows=0).columns
        assert "simulated" in columns and set(columns) <= named
    assert all(v["description"] != v["name"] for v in desc["variableMeasured"])


def test_the_same_store_content_gives_byte_identical_exports(
    study_dir: Path, tmp_path: Path
) -> None:
    """Another directory filled with the same data in another session order (as two workers
    would) exports the same bytes."""
    a, b = tmp_path / "a", tmp_path / "b"
    export_study(Store.open(study_dir), a)
    other = tmp_path / "box2"
    main(["init", str(other), "--protocol", str(BOX), "--participants", str(N)])
    store = Store.open(other)
    pairs = list(zip(store.plan()["participant"], store.plan()["condition"]))
    _fill(store, seed=1, order=pairs[::-1])
    export_study(store, b)
    assert _files(a) == _files(b)
    export_study(Store.open(study_dir), a)  # again into the same directory
    assert _files(a) == _files(b)
    # and a different content changes the bytes (the comparison can fail)
    store.close()
    shutil.copytree(other, tmp_path / "box3")
    changed = Store.open(tmp_path / "box3")
    changed.add_participant("P11", simulated=True)
    c = tmp_path / "c"
    export_study(changed, c)
    assert _files(c)["participants.csv"] != _files(a)["participants.csv"]


def test_an_aborted_attempt_stays_out_of_the_exports(study_dir: Path, tmp_path: Path) -> None:
    a = tmp_path / "a"
    export_study(Store.open(study_dir), a)
    store = Store.open(study_dir)
    store.add_participant("P11", simulated=True)
    store.write_plan({"P11": list(store.protocol.condition_names)})
    sid = store.start_session("P11", "R-H/D")
    store.log_event(sid, "contacts", {"k": 1}, 0.1)
    store.abort_session(sid, "test")
    b = tmp_path / "b"
    export_study(store, b)
    assert _files(a)["events.jsonl"] == _files(b)["events.jsonl"]
    assert _files(a)["responses.csv"] == _files(b)["responses.csv"]


def test_analyze_a_study_directory_uses_the_protocols_plan(study_dir: Path, capsys) -> None:
    assert main(["analyze", str(study_dir)]) == 0
    out = capsys.readouterr().out
    assert "analysing with the protocol's plan" in out
    for hid in ("H1.1", "H1.2", "H2.1", "H2.2", "H3"):
        assert f"{hid}:" in out
    report = study_dir / "report"
    assert any(report.iterdir())
    text = "".join(p.read_text(errors="ignore") for p in report.glob("*.md"))
    assert "simulated" in text.lower()


def test_analyze_refuses_to_change_the_plan_of_a_study(study_dir: Path, capsys) -> None:
    assert main(["analyze", str(study_dir), "--alpha", "0.1"]) == 2
    err = capsys.readouterr().err
    assert "--alpha 0.1 differs from the protocol's analysis plan (alpha: 0.05)" in err
    assert main(["analyze", str(study_dir), "--hypotheses", str(BOX)]) == 2
    assert "--hypotheses is taken from the study directory" in capsys.readouterr().err


def test_analyze_of_csv_still_needs_out(tmp_path: Path, capsys) -> None:
    csv = tmp_path / "r.csv"
    csv.write_text("participant,condition,questionnaire,item,value\n")
    assert main(["analyze", str(csv)]) == 2
    assert "--out is required" in capsys.readouterr().err


def test_commands_on_what_is_no_study_fail_cleanly(tmp_path: Path, capsys) -> None:
    for cmd in (
        ["plan", str(tmp_path)],
        ["status", str(tmp_path)],
        ["export", str(tmp_path), "--out", str(tmp_path / "o")],
    ):
        assert main(cmd) == 2
        err = capsys.readouterr().err
        assert "not a study directory" in err and "Traceback" not in err


@pytest.mark.slow
def test_the_entry_point_and_analyze_of_csv_do_not_load_the_task_core() -> None:
    """`study` loads its names lazily: `surfstudy analyze data.csv` needs neither open3d nor
    MuJoCo."""
    import subprocess
    import sys

    code = (
        "import sys, study.cli, study.commands.analyze, study; "
        "print('open3d' in sys.modules, 'mujoco' in sys.modules, 'interfaces' in sys.modules)"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert res.stdout.split() == ["False", "False", "False"]


def test_ids_that_look_missing_stay_ids_through_the_export(tmp_path: Path) -> None:
    from analysis.tables import read_table

    d = tmp_path / "s"
    main(["init", str(d), "--protocol", str(BOX), "--participants", "10"])
    store = Store.open(d)
    conds = list(store.protocol.condition_names)
    store.write_plan({"NA": conds, "None": conds[::-1]})
    for pid in ("NA", "None"):
        store.add_participant(pid, simulated=False)
        for c in conds:
            sid = store.start_session(pid, c)
            store.add_outcomes(sid, {"iou": 0.5})
            store.finish_session(sid)
    out = tmp_path / "out"
    export_study(store, out)
    assert set(read_table(out / "outcomes.csv", "outcomes")["participant"]) == {"NA", "None"}
    people = read_table(out / "participants.csv", "participants")
    assert people["participant"].tolist() == ["NA", "None"]
    assert people["age"].isna().all()  # a missing age is an empty cell, not the text NA


def test_plan_writes_the_order_table_as_csv(study_dir: Path, tmp_path: Path) -> None:
    target = tmp_path / "plan.csv"
    assert main(["plan", str(study_dir), "--csv", str(target)]) == 0
    table = pd.read_csv(target)
    pd.testing.assert_frame_equal(table, Store.open(study_dir).plan())
