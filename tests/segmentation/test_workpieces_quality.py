"""Segmentation on the built-in test object: the paper's qualitative result that different
contact-point sets on the same cloud select different regions, for every region, as medians
over ten seeds (each seed: its own scan, contact points and RANSAC stream; figures over 20
seeds: benchmarks/bench_segmentation.py)."""

from __future__ import annotations

import warnings
from collections import Counter

import numpy as np
import pytest

import workpieces
from segmentation.errors import ContactPointsFarWarning
from segmentation.segmenter import ContactPointSegmenter

SEEDS = range(10)
CONTACTS, ITERATIONS, TAU = 12, 20, 0.005

# Median IoU of the inliers with the contacted region over SEEDS, as measured (2026-12-15) on
# the merged two-view scan (front + overhead, workpieces/test_object.py): flat_top 0.710,
# slope 0.748, sphere_cap 0.644, freeform 0.620; asserted a little below. (On the earlier
# front-only scan, which missed a strip of the slope: 0.734, 0.702, 0.623, 0.632. The overhead
# view also sees the ramp's high end beside the block, within tau of the flat top's plane,
# which the flat top's inliers then take in.)
# All four fall short of what a single right primitive reaches (a plane alone gets 0.75-0.93 on
# slope and 0.85-0.96 on flat_top for most seeds). The cause is eq. 1, not a defect: at equal
# D_M = 2 a poly3 or sphere that runs through the region and also through a band of the
# neighbouring slab or part scores a larger |OI| / |OP| than the region's own plane, so the
# published score prefers it; more iterations find such models more often. The slope's
# precision is further capped by geometry: the ramp meets the slab 5 mm above it, within tau,
# so even the exact plane takes in a strip of slab (precision 0.77 with a plane only).
MEDIAN_IOU = {"flat_top": 0.68, "slope": 0.72, "sphere_cap": 0.61, "freeform": 0.59}
REGIONS = tuple(MEDIAN_IOU)


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / (a | b).sum())


@pytest.fixture(scope="module")
def outcomes() -> dict[str, list[dict[str, float]]]:
    """Per contacted region, per seed: the IoU of the inliers with every target region."""
    wp = workpieces.get("test_object")
    out: dict[str, list[dict[str, float]]] = {r: [] for r in wp.targets}
    for seed in SEEDS:
        scan = wp.scan("rgbd", seed=seed)
        masks = {r: scan.mask(r) for r in wp.targets}
        for region in wp.targets:
            seg = ContactPointSegmenter(scan.points, tau=TAU, seed=seed)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ContactPointsFarWarning)
                seg.add_contact_points(wp.sample_contacts(region, CONTACTS, seed=seed))
            inliers = seg.step(ITERATIONS).object_inliers
            out[region].append({r: _iou(inliers, m) for r, m in masks.items()})
    return out


def test_every_target_region_is_tested() -> None:
    assert set(REGIONS) == set(workpieces.get("test_object").targets)


@pytest.mark.parametrize("region", REGIONS)
def test_contacts_on_a_region_select_that_region(outcomes, region) -> None:
    runs = outcomes[region]
    picked = Counter(max(overlap, key=overlap.__getitem__) for overlap in runs)
    assert picked[region] >= 9, f"{region}: the best-overlapping region per seed was {picked}"
    median = float(np.median([overlap[region] for overlap in runs]))
    assert median >= MEDIAN_IOU[region], f"{region}: median IoU {median:.3f}"
