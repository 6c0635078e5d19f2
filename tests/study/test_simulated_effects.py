"""Changing what happens in the task moves the simulated answers (they are not per-condition
constants): a smaller RANSAC threshold tau, or a noisier sensor, with everything else and every
seed the same."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

import workpieces
from study import Store
from study import runner as study_runner
from study.commands.simulate import prepare
from study.runner import run_study

PROTOCOL = """\
kind: study
title: Effects of the task on the simulated answers (tests)
workpiece: chair
target: seat_area
sensor: hmd
task:
  tau: {tau}
  iterations_per_update: 10
  poisson_depth: 6
conditions: [T-T, H-H]
counterbalancing:
  design: latin
  seed: 0
steps: [intro, contacts, edit, plan_validate, deploy]
questionnaires:
  after_each: [understanding, tlx, quesi]
participants: 2
"""


def simulate(tmp: Path, name: str, tau: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    proto = tmp / f"{name}.yaml"
    proto.write_text(PROTOCOL.format(tau=tau))
    study_dir = prepare(None, str(proto), str(tmp / name), 2, 3)
    run_study(study_dir, progress=False)
    with Store.open(study_dir, read_only=True) as store:
        return store.responses_table(), store.outcomes_table()


def wide(outcomes: pd.DataFrame) -> pd.DataFrame:
    return outcomes.pivot_table(
        index=["participant", "condition"], columns="measure", values="value"
    )


@pytest.fixture(scope="module")
def baseline(tmp_path_factory: pytest.TempPathFactory) -> tuple[pd.DataFrame, pd.DataFrame]:
    return simulate(tmp_path_factory.mktemp("base"), "base", 0.02)


def _answers_moved(a: pd.DataFrame, b: pd.DataFrame) -> float:
    keys = ["participant", "condition", "questionnaire", "item"]
    m = a.merge(b, on=keys, suffixes=("_a", "_b"))
    assert len(m) == len(a) == len(b)
    return float((m["value_a"] != m["value_b"]).mean())


@pytest.mark.slow
def test_a_smaller_tau_changes_what_happens_and_the_answers(
    baseline: tuple[pd.DataFrame, pd.DataFrame], tmp_path: Path
) -> None:
    responses, outcomes = simulate(tmp_path, "small_tau", 0.006)
    base, small = wide(baseline[1]), wide(outcomes)
    # 6 mm against 1 cm sensor noise: fewer points count as inliers, the segmented area shrinks
    assert small["iou"].mean() < base["iou"].mean()
    assert not small.equals(base)
    assert _answers_moved(baseline[0], responses) > 0.2


@pytest.mark.slow
def test_a_noisier_sensor_changes_what_happens_and_the_answers(
    baseline: tuple[pd.DataFrame, pd.DataFrame], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    noisy = replace(workpieces.SENSORS["hmd"], noise_sigma_m=0.025)
    monkeypatch.setitem(workpieces.SENSORS, "hmd", noisy)
    monkeypatch.setattr(study_runner, "_ENVIRONMENTS", {})  # scan again with the noisy sensor
    responses, outcomes = simulate(tmp_path, "noisy", 0.02)
    base, worse = wide(baseline[1]), wide(outcomes)
    assert worse["iou"].mean() < base["iou"].mean()
    assert _answers_moved(baseline[0], responses) > 0.2
