"""`surfstudy segment --refit-rounds`: the LO-RANSAC-style option grows the fit over the seat.

The benefit is judged as medians over ten seeds (each seed: its own chair scan, contact points
and RANSAC stream), computed with the segmenter the command runs; one command run checks that
the option reaches it.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import workpieces
from segmentation.segmenter import ContactPointSegmenter
from study.cli import main

SEEDS = range(10)
K, ITERATIONS, TAU = 10, 40, 0.005


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / (a | b).sum())


@pytest.fixture(scope="module")
def seat_ious() -> dict[int, list[float]]:
    """IoU with the whole seat after 1 (Algorithm 1) and 3 refit rounds, per seed."""
    wp = workpieces.get("chair")
    region = wp.default_target
    out: dict[int, list[float]] = {1: [], 3: []}
    for seed in SEEDS:
        scan = wp.scan("rgbd", seed=seed)
        seat = scan.mask(wp.smooth_surface(region))
        contacts = wp.sample_contacts(region, K, seed=seed)
        for rounds in out:
            seg = ContactPointSegmenter(scan.points, tau=TAU, seed=seed, refit_rounds=rounds)
            seg.add_contact_points(contacts)
            out[rounds].append(_iou(seg.step(ITERATIONS).object_inliers, seat))
    return out


def test_more_refit_rounds_grow_the_fit_over_the_smooth_seat(seat_ious) -> None:
    # Measured (2026-12-15): median 0.867 with one round, 0.904 with three; three rounds are
    # better on 7 of 10 seeds and worse on 3 (by up to 0.10): a gain in the median, not on
    # every seed.
    published, refined = np.median(seat_ious[1]), np.median(seat_ious[3])
    assert refined >= 0.89
    assert refined >= published + 0.02
    better = np.sum(np.array(seat_ious[3]) > np.array(seat_ious[1]))
    assert better >= 6


def test_the_command_runs_the_refit(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["segment", "--workpiece", "chair", "--k", str(K), "--seed", "0", "--json"]
    argv += ["--iterations", str(ITERATIONS), "--tau", str(TAU)]

    def iou(rounds: int) -> float:
        assert main([*argv, "--refit-rounds", str(rounds)]) == 0
        return float(json.loads(capsys.readouterr().out)["iou"]["seat"])

    wp = workpieces.get("chair")
    scan = wp.scan("rgbd", seed=0)
    seg = ContactPointSegmenter(scan.points, tau=TAU, seed=0, refit_rounds=3)
    seg.add_contact_points(wp.sample_contacts(wp.default_target, K, seed=0))
    expected = _iou(seg.step(ITERATIONS).object_inliers, scan.mask("seat"))
    assert iou(3) == pytest.approx(expected)
