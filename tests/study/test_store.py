"""The study store: schema, session states, append-only events, overwrite protection, and
that nothing committed is lost (kill -9, full disk, read-only)."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from analysis import validate_outcomes, validate_responses
from study import SCHEMA_VERSION, Store, StoreError, assign_orders

ROOT = Path(__file__).resolve().parents[2]
CHAIR = ROOT / "protocols" / "chair_sanding.yaml"
TLX = {k: 50 for k in ("mental", "physical", "temporal", "performance", "effort", "frustration")}


@pytest.fixture
def store(tmp_path: Path) -> Store:
    s = Store.create(tmp_path / "study", CHAIR)
    s.write_plan(assign_orders(s.protocol.condition_names, 10, seed=0))
    s.add_participant("P01", simulated=True, demographics={"age": 24, "gender": "female"})
    s.add_participant("P02", simulated=True)
    return s


def _run(store: Store, pid: str, condition: str, *, finish: bool = True) -> int:
    sid = store.start_session(pid, condition)
    store.log_event(sid, "contacts", {"k": 3}, 1.0)
    store.add_responses(sid, "tlx", TLX)
    store.add_outcomes(sid, {"iou": 0.5, "time_on_task_s": 60.0})
    if finish:
        store.finish_session(sid)
    return sid


def _first(store: Store, pid: str) -> str:
    return str(store.plan().query("participant == @pid")["condition"].iloc[0])


def test_create_writes_the_database_and_the_protocol_snapshot(tmp_path: Path) -> None:
    d = tmp_path / "study"
    s = Store.create(d, CHAIR)
    assert (d / "study.sqlite").is_file()
    assert (d / "protocol.yaml").read_bytes() == CHAIR.read_bytes()
    assert (d / "protocol.sha256").read_text().split()[0] == s.protocol.sha256
    conn = sqlite3.connect(d / "study.sqlite")
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    s.close()
    assert Store.open(d).protocol.condition_names == s.protocol.condition_names


def test_create_refuses_a_non_empty_directory(tmp_path: Path) -> None:
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "notes.txt").write_text("mine")
    with pytest.raises(StoreError, match="not an empty directory"):
        Store.create(tmp_path / "x", CHAIR)
    assert sorted(p.name for p in (tmp_path / "x").iterdir()) == ["notes.txt"]


def test_create_refuses_a_segmentation_evaluation(tmp_path: Path) -> None:
    with pytest.raises(StoreError, match="segmentation_evaluation protocol"):
        Store.create(tmp_path / "s", ROOT / "protocols" / "test_object.yaml")


def test_open_refuses_what_is_not_a_study(tmp_path: Path) -> None:
    with pytest.raises(StoreError, match="not a study directory"):
        Store.open(tmp_path)
    (tmp_path / "study.sqlite").write_bytes(b"this is no database" * 100)
    with pytest.raises(StoreError, match="not a readable study store"):
        Store.open(tmp_path)


def test_open_refuses_another_schema_version(store: Store) -> None:
    store._conn.execute("PRAGMA user_version = 99")
    store.close()
    with pytest.raises(
        StoreError, match="schema version 99; this surfstudy reads versions 1 and 2"
    ):
        Store.open(store.directory)


def test_open_refuses_a_changed_protocol_snapshot(store: Store) -> None:
    snap = store.directory / "protocol.yaml"
    snap.write_text(snap.read_text().replace("participants: 20", "participants: 21"))
    with pytest.raises(StoreError, match="does not match the protocol"):
        Store.open(store.directory)


@pytest.mark.parametrize("pid", ["", "1A", "P/01", "../P01", "P 01", "x" * 33, 7])
def test_a_participant_id_must_match_the_pattern(store: Store, pid: object) -> None:
    with pytest.raises(StoreError, match="does not match"):
        store.add_participant(pid, simulated=False)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("demographics", "fragment"),
    [
        ({"height": 180}, "unknown demographics ['height']"),
        ({"age": -3}, "age must be in (0, 130)"),
        ({"age": "old"}, "age must be a number"),
        ({"gender": ""}, "gender must be a text"),
        ({"robotics_experience": "expert"}, "none, some, proficient, professional"),
    ],
)
def test_bad_demographics_are_refused(store: Store, demographics: dict, fragment: str) -> None:
    with pytest.raises(StoreError) as info:
        store.add_participant("P03", simulated=False, demographics=demographics)
    assert fragment in str(info.value)


def test_participants_keep_their_demographics_and_flag(store: Store) -> None:
    df = store.participants()
    assert list(df.columns) == [
        "participant",
        "simulated",
        "age",
        "gender",
        "robotics_experience",
        "sanding_experience",
    ]
    assert df["participant"].tolist() == ["P01", "P02"]
    assert df["simulated"].tolist() == [True, True]
    assert df.loc[0, "age"] == 24 and df.loc[0, "gender"] == "female"
    assert pd.isna(df.loc[1, "age"])


def test_a_participant_with_data_is_not_overwritten_without_the_flag(store: Store) -> None:
    _run(store, "P01", _first(store, "P01"))
    store.add_participant("P01", simulated=True, demographics={"age": 24, "gender": "female"})
    with pytest.raises(StoreError, match="already has data"):
        store.add_participant("P01", simulated=False)
    assert len(store.responses_table()) == 6
    store.add_participant("P01", simulated=False, overwrite=True)
    assert store.responses_table().empty and store.outcomes_table().empty and store.events().empty
    assert not store.participants().set_index("participant").loc["P01", "simulated"]
    states = store.sessions().query("participant == 'P01'")["state"]
    assert states.tolist() == ["planned"] * 5


def test_the_plan_must_order_the_protocols_conditions(store: Store) -> None:
    with pytest.raises(StoreError, match="not an order of the protocol's conditions"):
        store.write_plan({"P01": ["R-X", "R-H", "H-H", "R-T"]})
    with pytest.raises(StoreError, match="not an order"):
        store.write_plan({"P01": ["R-X", "R-H", "H-H", "R-T", "R-T"]})
    plan = store.plan()
    assert list(plan.columns) == ["participant", "position", "condition"]
    assert len(plan) == 50 and plan["position"].tolist()[:5] == [1, 2, 3, 4, 5]


def test_the_order_of_a_participant_with_sessions_cannot_change(store: Store) -> None:
    _run(store, "P01", _first(store, "P01"))
    order = store.plan().query("participant == 'P01'")["condition"].tolist()
    with pytest.raises(StoreError, match="cannot change"):
        store.write_plan({"P01": order[::-1]})
    store.write_plan({"P01": order})  # the same order is fine


def test_a_session_runs_planned_then_running_then_done(store: Store) -> None:
    cond = _first(store, "P01")
    sid = store.start_session("P01", cond)
    row = store.sessions().set_index("session_id").loc[sid]
    assert (row["participant"], row["condition"], row["position"], row["state"]) == (
        "P01",
        cond,
        1,
        "running",
    )
    store.finish_session(sid)
    assert store.sessions().set_index("session_id").loc[sid, "state"] == "done"
    with pytest.raises(StoreError, match="is done, not running"):
        store.log_event(sid, "late", {}, 2.0)
    with pytest.raises(StoreError, match="done already"):
        store.start_session("P01", cond)


def test_restarting_an_interrupted_session_aborts_it_and_keeps_its_events(store: Store) -> None:
    cond = _first(store, "P01")
    first = store.start_session("P01", cond)
    store.log_event(first, "contacts", {"k": 1}, 0.5)
    second = store.start_session("P01", cond)
    assert second != first
    sessions = store.sessions().set_index("session_id")
    assert sessions.loc[first, "state"] == "aborted"
    assert "interrupted" in sessions.loc[first, "reason"]
    ev = store.events(first)
    assert ev["state"].tolist() == ["aborted"] and ev["payload"].tolist() == [{"k": 1}]


def test_abort_records_the_reason(store: Store) -> None:
    sid = store.start_session("P01", _first(store, "P01"))
    with pytest.raises(StoreError, match="needs a reason"):
        store.abort_session(sid, " ")
    store.abort_session(sid, "segmentation failed: no model")
    assert store.sessions().set_index("session_id").loc[sid, "reason"] == (
        "segmentation failed: no model"
    )


def test_sessions_need_a_known_participant_and_a_planned_condition(store: Store) -> None:
    with pytest.raises(StoreError, match="unknown participant 'P09'"):
        store.start_session("P09", "R-X")
    store.add_participant("P11", simulated=False)
    with pytest.raises(StoreError, match="not in the plan"):
        store.start_session("P11", "R-X")
    with pytest.raises(StoreError, match="no session 999"):
        store.finish_session(999)


def test_events_are_appended_in_order_and_cannot_be_changed(store: Store) -> None:
    sid = store.start_session("P01", _first(store, "P01"))
    import numpy as np

    store.log_event(sid, "a", {"x": np.float64(1.5), "pts": np.zeros((2, 3))}, 0.1)
    store.log_event(sid, "b", {"n": np.int64(2)}, 0.2)
    ev = store.events(sid)
    assert ev["seq"].tolist() == [1, 2] and ev["type"].tolist() == ["a", "b"]
    assert ev["payload"].iloc[0] == {"x": 1.5, "pts": [[0.0] * 3] * 2}
    with pytest.raises(sqlite3.IntegrityError, match="append-only"):
        store._conn.execute("UPDATE events SET type = 'c'")
    with pytest.raises(sqlite3.IntegrityError, match="append-only"):
        store._conn.execute("DELETE FROM events")


@pytest.mark.parametrize(
    ("payload", "t", "fragment"),
    [
        ({"x": float("nan")}, 1.0, "not JSON"),
        ({"x": object()}, 1.0, "not JSON"),
        ({}, float("inf"), "finite"),
    ],
)
def test_bad_events_are_refused(store: Store, payload: dict, t: float, fragment: str) -> None:
    sid = store.start_session("P01", _first(store, "P01"))
    with pytest.raises(StoreError, match=fragment):
        store.log_event(sid, "x", payload, t)
    assert store.events(sid).empty


def test_answers_are_stored_once_and_must_be_finite(store: Store) -> None:
    sid = store.start_session("P01", _first(store, "P01"))
    with pytest.raises(StoreError, match="finite"):
        store.add_responses(sid, "tlx", {"mental": float("nan")})
    store.add_responses(sid, "tlx", TLX)
    with pytest.raises(StoreError, match="has 'tlx' answers already"):
        store.add_responses(sid, "tlx", {"mental": 5})
    with pytest.raises(StoreError, match="must be a number"):
        store.add_outcomes(sid, {"iou": "high"})


def test_the_tidy_tables_hold_done_sessions_only_in_the_analysis_format(store: Store) -> None:
    c1 = _first(store, "P01")
    _run(store, "P01", c1)
    _run(store, "P02", _first(store, "P02"), finish=False)  # running: not in the tables
    sid = store.start_session("P01", store.plan()["condition"].iloc[1])
    store.add_responses(sid, "quesi", {str(i): 3 for i in range(1, 15)})
    store.finish_session(sid)
    resp = store.responses_table()
    assert list(resp.columns) == [
        "participant",
        "condition",
        "questionnaire",
        "item",
        "value",
        "order_position",
    ]
    assert set(resp["participant"]) == {"P01"}
    assert resp.query("questionnaire == 'quesi'")["item"].tolist() == [str(i) for i in range(1, 15)]
    assert resp.query("questionnaire == 'quesi'")["order_position"].unique().tolist() == [2]
    validate_responses(resp)  # the analysis accepts it
    out = store.outcomes_table()
    assert out.to_dict("records") == [
        {"participant": "P01", "condition": c1, "measure": "iou", "value": 0.5},
        {"participant": "P01", "condition": c1, "measure": "time_on_task_s", "value": 60.0},
    ]
    validate_outcomes(out)


def test_next_unfinished_follows_the_plan(store: Store) -> None:
    plan = store.plan()
    assert store.next_unfinished() == ("P01", plan["condition"].iloc[0])
    _run(store, "P01", plan["condition"].iloc[0])
    assert store.next_unfinished() == ("P01", plan["condition"].iloc[1])
    sid = store.start_session("P01", plan["condition"].iloc[1])
    store.abort_session(sid, "test")
    assert store.next_unfinished() == ("P01", plan["condition"].iloc[1])


def test_a_full_disk_gives_a_clear_error_and_keeps_the_store_consistent(store: Store) -> None:
    sid = store.start_session("P01", _first(store, "P01"))
    pages = store._conn.execute("PRAGMA page_count").fetchone()[0]
    store._conn.execute(f"PRAGMA max_page_count = {pages + 2}")
    stored = 0
    with pytest.raises(StoreError, match="full") as info:
        for i in range(10_000):
            store.log_event(sid, "big", {"blob": "x" * 2000, "i": i}, float(i))
            stored += 1
    assert "nothing of this write was stored" in str(info.value)
    assert 0 < stored < 10_000
    store.close()
    again = Store.open(store.directory)
    ev = again.events(sid)
    assert ev["seq"].tolist() == list(range(1, stored + 1))
    assert again._conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


def test_a_read_only_store_gives_a_clear_error(store: Store) -> None:
    store.close()
    ro = Store.open(store.directory, read_only=True)
    assert ro.plan().shape[0] == 50
    with pytest.raises(StoreError, match="read-only"):
        ro.add_participant("P05", simulated=False)
    assert "P05" not in ro.participants()["participant"].tolist()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes to read-only directories")
def test_a_read_only_directory_gives_a_clear_error(store: Store) -> None:
    store.close()
    d = store.directory
    for f in d.iterdir():
        f.chmod(0o444)
    d.chmod(0o555)
    try:
        s = Store.open(d)
        with pytest.raises(StoreError, match="read-only"):
            s.add_participant("P05", simulated=False)
    finally:
        d.chmod(0o755)
        for f in d.iterdir():
            f.chmod(0o644)


_WRITER = """
import sys
from study import Store
s = Store.open(sys.argv[1])
sid = s.start_session("P01", sys.argv[2])
i = 0
while True:
    i += 1
    s.log_event(sid, "tick", {"i": i}, float(i))
    print(i, flush=True)
"""


@pytest.mark.slow
def test_a_writer_killed_with_sigkill_loses_nothing_committed(store: Store) -> None:
    condition = _first(store, "P01")
    store.close()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(store.directory), condition],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    assert proc.stdout is not None
    last = 0
    deadline = time.monotonic() + 60
    while last < 200 and time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        last = int(line)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert last >= 200, "the writer did not get going"
    again = Store.open(store.directory)
    ev = again.events()
    seqs = ev["seq"].tolist()
    # every event whose call returned is there, in order, none twice
    assert len(seqs) >= last and seqs == list(range(1, len(seqs) + 1))
    assert [p["i"] for p in ev["payload"]] == seqs
    assert again._conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


_PARALLEL = """
import sys
from study import Store
s = Store.open(sys.argv[1])
for cond in sys.argv[3:]:
    sid = s.start_session(sys.argv[2], cond)
    for i in range(40):
        s.log_event(sid, "tick", {"i": i}, float(i))
    s.add_outcomes(sid, {"iou": 0.5})
    s.finish_session(sid)
"""


@pytest.mark.slow
def test_two_processes_write_one_store_at_once(store: Store) -> None:
    """Parallel workers (one per participant) share the store without losing or mixing data."""
    plan = store.plan()
    orders = {p: g["condition"].tolist() for p, g in plan.groupby("participant", sort=False)}
    store.close()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _PARALLEL, str(store.directory), pid, *orders[pid]],
            env=env,
            stderr=subprocess.PIPE,
            text=True,
        )
        for pid in ("P01", "P02")
    ]
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    again = Store.open(store.directory)
    ev = again.events()
    assert len(ev) == 2 * 5 * 40
    for _, g in ev.groupby("session_id"):
        assert g["seq"].tolist() == list(range(1, 41))
    assert len(again.outcomes_table()) == 10
    assert set(again.sessions().query("participant in ['P01', 'P02']")["state"]) == {"done"}
