"""`surfstudy demo` (the README's main job): a simulated study, its exports and the report.

The demo's own protocol is the chair study with 20 participants (`study.demo.PROTOCOL`); here
it is swapped for a two-condition study on the HMD's sparse scan so that the test takes
seconds, not minutes. benchmarks/bench_demo.py measures the real one.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

import study.demo as demo
from study import Store, StoreError
from study.cli import main

SMALL = """\
kind: study
title: Small demo (tests)
workpiece: chair
target: seat_area
sensor: hmd
task:
  tau: 0.02
  iterations_per_update: 10
  poisson_depth: 6
conditions: [R-X, T-T]
counterbalancing:
  design: williams
  seed: 0
steps: [intro, contacts, edit, plan_validate, deploy]
questionnaires:
  after_each: [understanding, tlx]
hypotheses:
  - id: H2
    text: T-T increases model understanding compared to R-X
    measure: understanding_overall
    condition: T-T
    claim: higher_than
    vs: [R-X]
participants: 4
"""


def test_the_demo_protocol_is_the_chair_study() -> None:
    from study import load_protocol

    p = load_protocol(demo.PROTOCOL)
    assert p.workpiece == "chair" and p.participants == 20
    assert set(p.condition_names) == {"R-X", "R-H", "H-H", "R-T", "T-T"}


@pytest.mark.slow
def test_demo_simulates_exports_and_reports(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    proto = tmp_path / "small.yaml"
    proto.write_text(SMALL)
    monkeypatch.setattr(demo, "PROTOCOL", proto)
    out = tmp_path / "demo"
    argv = ["demo", "--out", str(out), "--participants", "4", "--workers", "1", "--quiet"]
    assert main(argv) == 0
    with Store.open(out / "study", read_only=True) as store:
        assert (store.sessions()["state"] == "done").sum() == 8
        assert bool(store.participants()["simulated"].all())
        expected = store.responses_table()
    exports = out / "study" / "exports"
    responses = pd.read_csv(exports / "responses.csv", dtype={"item": str})
    assert len(responses) == len(expected) == 8 * (5 + 6)
    assert responses["simulated"].all()
    outcomes = pd.read_csv(exports / "outcomes.csv")
    assert set(outcomes["measure"]) >= {"time_on_task_s", "iou", "coverage", "validation_ok"}
    assert (exports / "psychds" / "dataset_description.json").is_file()
    html = (out / "report" / "report.html").read_text()
    assert "simulated" in html.lower() and "H2" in html
    printed = capsys.readouterr().out
    assert "SIMULATED" in printed and "report.html" in printed
    assert "tests/data" not in printed  # the demo reads no shipped example data any more


def test_the_demo_replaces_only_its_own_simulated_study(tmp_path: Path) -> None:
    study_dir = tmp_path / "study"
    study_dir.mkdir()
    (study_dir / "notes.txt").write_text("somebody's data")
    with pytest.raises(StoreError, match="is not a simulated study"):
        demo._clear_earlier_demo(study_dir)
    assert (study_dir / "notes.txt").exists()
    demo._clear_earlier_demo(tmp_path / "absent")  # nothing there: nothing to do
    from study.commands.simulate import prepare

    proto = tmp_path / "small.yaml"
    proto.write_text(SMALL)
    earlier = prepare(None, str(proto), str(tmp_path / "earlier"), 2, 0)
    demo._clear_earlier_demo(earlier)  # an earlier demo's simulated study goes
    assert not earlier.exists()
