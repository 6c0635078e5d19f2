"""The real profile stage of the power fast path: one simulated participant through two
conditions on the task core (segmentation, crop, path, MuJoCo validation), written once and
read back by the sweep."""

from __future__ import annotations

from pathlib import Path

import pytest

from study import Store, load_protocol
from study.power.fastpath import (
    PROFILE_DIR,
    ProfileTable,
    load_profiles,
    missing_profiles,
    profile_orders,
    simulate_profile,
)
from study.simulated import SimulationParams

TWO = """\
kind: study
title: two tablet conditions
workpiece: chair
target: seat_area
sensor: rgbd
conditions: [T-T, H-H]
counterbalancing:
  design: williams
  seed: 0
steps: [intro, contacts, edit, plan_validate, deploy]
questionnaires:
  after_each: [tlx]
hypotheses:
  - id: H1
    measure: tlx_overall
    condition: T-T
    claim: lowest
participants: 2
simulation: {}
"""


@pytest.mark.slow
def test_a_profile_runs_every_condition_on_the_task_core_once(tmp_path: Path) -> None:
    path = tmp_path / "two.yaml"
    path.write_text(TWO)
    protocol = load_protocol(path)
    orders = profile_orders(protocol, 1)
    ((pid, order),) = orders.items()
    out = tmp_path / "sweep"
    assert missing_profiles(out, orders) == [pid]
    file = Path(simulate_profile(str(path), str(out), pid, order, 3))
    assert file == out / PROFILE_DIR / f"{pid}.json" and missing_profiles(out, orders) == []
    (profile,) = load_profiles(out, orders)
    assert list(profile.order) == order
    # the sessions are in the profile's store, with the same objective outcomes
    store = Store.open(out / PROFILE_DIR / pid, read_only=True)
    try:
        sessions = store.sessions()
        outcomes = store.outcomes_table()
    finally:
        store.close()
    assert list(sessions["state"]) == ["done", "done"]
    for cond in order:
        stored = outcomes[outcomes["condition"] == cond].set_index("measure")["value"]
        assert stored.to_dict() == pytest.approx(profile.outcomes[cond], abs=0, rel=0)
        exp = profile.experiences[cond]
        # tablet/HMD taps: every contact point was a tap (missed ones retried)
        assert exp["taps"] >= profile.outcomes[cond]["contact_points"] >= 1
        assert exp["strokes"] == 0
        # the stored time on task is rounded to the millisecond
        assert exp["time_s"] >= profile.outcomes[cond]["time_on_task_s"] - 5e-4
        assert profile.outcomes[cond]["time_on_task_s"] > 0
    # a second call reuses the file
    before = file.stat().st_mtime_ns
    simulate_profile(str(path), str(out), pid, order, 3)
    assert file.stat().st_mtime_ns == before
    table = ProfileTable.build([profile], protocol.conditions, SimulationParams())
    assert table.latent.shape == (1, 2, len(table.constructs))
    # H-H shows feedback in the HMD: the response model's mental demand is higher there
    mental = table.constructs.index("mental")
    assert table.latent[0, 1, mental] > table.latent[0, 0, mental]
