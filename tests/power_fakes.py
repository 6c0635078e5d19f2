"""Test helpers: synthetic profiles, a FAKE fast path for the power tests.

The power sweep reads each profile from DIR/profiles/<id>.json when it exists and only then
skips the task core. These helpers write such files with made-up experiences (seeded, varying
by condition so that the response model gives condition effects) so the sweep tests run in
seconds; the real profile stage (`simulate_profile` on the task core) is tested on its own (tests/study/test_power_profiles.py).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from study import load_protocol
from study.power.fastpath import PROFILE_DIR, Profile, profile_orders
from study.runner import OUTCOMES

TINY = """\
kind: study
title: tiny power protocol
workpiece: chair
target: seat_area
sensor: rgbd
conditions: [R-X, R-T, T-T]
counterbalancing:
  design: latin
  seed: 0
steps: [intro, contacts, edit, plan_validate, deploy]
questionnaires:
  after_each: [understanding, tlx]
hypotheses:
  - id: H1
    measure: tlx_overall
    condition: T-T
    claim: lowest
  - id: H2
    measure: understanding_overall
    condition: T-T
    claim: higher_than
    vs: [R-X]
  - id: H3
    measure: tlx_mental
    condition: T-T
    claim: lower_than
    vs: [R-X]
    significant: false
analysis:
  alpha: 0.05
  hf_threshold: 0.75
  padjust: bonf
participants: 6
simulation: {}
"""


def tiny_protocol(directory: Path) -> Path:
    path = Path(directory) / "tiny.yaml"
    path.write_text(TINY)
    return path


def fake_profile(pid: str, order: list[str], seed: int) -> Profile:
    """Made-up experiences: robot input strokes, tablet taps, time and coverage by condition."""
    rng = np.random.default_rng(seed)
    experiences, outcomes = {}, {}
    for position, c in enumerate(order):
        robot = c.startswith("R")
        exp = {
            "strokes": int(3 + rng.integers(3)) if robot else 0,
            "stroke_length_m": float(rng.uniform(0.5, 1.5)) if robot else 0.0,
            "work_nm": float(rng.uniform(10, 40)) if robot else 0.0,
            "taps": 0 if robot else int(6 + rng.integers(5)),
            "missed_taps": 0 if robot else int(rng.integers(3)),
            "head_turns": 0,
            "updates_seen": int(rng.integers(0, 8)) if c != "R-X" else 0,
            "perceived_match": None if c == "R-X" else float(rng.uniform(0.7, 0.95)),
            "edits": int(rng.integers(0, 3)),
            "validation_failures": int(rng.random() < 0.3),
            "errors_seen": 0,
            "approved": True,
            "deployed": True,
            "coverage": float(rng.uniform(0.8, 1.0)),
            "off_target_m2": float(rng.uniform(0.0, 0.02)),
            "time_s": float(rng.uniform(120, 300) * (1 - 0.05 * position)),
        }
        experiences[c] = exp
        outcomes[c] = {m: float(rng.uniform(0, 1)) for m in OUTCOMES}
    return Profile(pid, tuple(order), experiences, outcomes)


def write_fake_profiles(out: Path, protocol_path: Path, n_profiles: int, seed: int = 0) -> None:
    protocol = load_protocol(protocol_path)
    folder = Path(out) / PROFILE_DIR
    folder.mkdir(parents=True, exist_ok=True)
    for k, (pid, order) in enumerate(profile_orders(protocol, n_profiles).items()):
        (folder / f"{pid}.json").write_text(fake_profile(pid, order, seed + k).to_json())
