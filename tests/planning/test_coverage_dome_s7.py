"""Coverage on curved surfaces (session 7): the footprint rule against sphere geometry in
closed form, and a nearer pass that is too deep along the normal must not hide a farther pass
that touches (the tangential test searched only the 24 nearest path points)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planning import coverage


def test_a_deep_nearer_pass_does_not_hide_a_farther_pass_that_touches():
    r = 0.025
    sample = np.zeros((1, 3))
    normal = np.array([[0.0, 0.0, 1.0]])
    # pass A right above the sample, 8 mm along its normal (deeper than r / 4 = 6.25 mm): its
    # points within 22.8 mm of the sample (about 34 of them, 1.25 mm apart) are all nearer
    # than pass B; pass B 22 mm to the side, 6 mm along the normal, touches (22 <= r, 6 <= r/4)
    a = [[-0.1, 0.0, 0.008], [0.1, 0.0, 0.008]]
    b = [[-0.1, 0.022, 0.006], [0.1, 0.022, 0.006]]
    # one contact polyline: A, then across at x = 0.1 (far from the sample), then B back
    path = np.array(a + b[::-1])
    flags = np.ones(4, bool)
    cov = coverage(
        path,
        sample,
        np.ones(1, bool),
        tool_radius=r,
        area_per_point_m2=1e-6,
        normals=normal,
        in_contact=flags,
    )
    assert cov.target_fraction == 1.0
    # pass A alone does not touch it (the depth rule), pass B alone does
    for part, expected in ((np.array(a), 0.0), (np.array(b), 1.0)):
        alone = coverage(
            part, sample, np.ones(1, bool), tool_radius=r, area_per_point_m2=1e-6, normals=normal
        )
        assert alone.target_fraction == expected


def _sphere_samples(radius: float, step_deg: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Samples along one meridian of a sphere about the origin, 0..60 deg from the top."""
    th = np.radians(np.arange(0.0, 60.0, step_deg))
    n = np.column_stack([np.sin(th), np.zeros_like(th), np.cos(th)])
    return radius * n, n


@pytest.mark.parametrize("sink", [0.0, 0.002, 0.0031])
def test_a_pad_centre_below_a_sphere_reaches_the_closed_form_polar_angle(sink):
    """A pad centre on the top of a sphere of radius R, its face `sink` below the surface:
    a sample at polar angle a is touched when its tangential distance (R - s) sin a <= r and
    its normal offset R - (R - s) cos a <= r / 4. On the test object's dome (R 6 cm,
    Ø50 mm pad) the depth rule decides: 26.4 deg on the surface, 19.2 deg 3.1 mm deep (the
    simulated 10 N press), so the pressed footprint reaches 20 mm instead of 25 mm."""
    big_r, r = 0.06, 0.025
    pts, nrm = _sphere_samples(big_r)
    centre = np.array([[0.0, 0.0, big_r - sink]])
    cov = coverage(
        np.repeat(centre, 2, axis=0),
        pts,
        np.ones(len(pts), bool),
        tool_radius=r,
        area_per_point_m2=1e-6,
        normals=nrm,
    )
    th = np.degrees(np.arccos(pts[:, 2] / big_r))
    depth_limit = math.degrees(math.acos((big_r - r / 4) / (big_r - sink)))
    tang_limit = math.degrees(math.asin(min(1.0, r / (big_r - sink))))
    expected = th <= min(depth_limit, tang_limit) + 1e-9
    assert np.array_equal(cov.covered_mask, expected)
    if sink == 0.0031:
        assert depth_limit == pytest.approx(19.2, abs=0.1)
        assert depth_limit < tang_limit  # the depth rule decides on the dome
