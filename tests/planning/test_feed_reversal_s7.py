"""The planned feed where a path doubles back (session 7): on the dome a pass ran back along the
room's boundary over the ground it had just sanded; the curvature window spanned the reversal,
read axes side by side as flat, and planned the full feed there (0.05 m/s, the tool turning
at 1 rad/s where the cell allows 0.64): the executed pad fell 13 mm behind and the sander
touched the freeform part (sphere_cap sampled seed 16 with the stack's fine grid)."""

from __future__ import annotations

import numpy as np

import planning
from planning import ToolPath
from planning.toolpath import PASS, TRANSITION


def _back_and_forth(radius: float, polar_deg: float, span_deg: float, n: int) -> ToolPath:
    """In contact along a circle of latitude (polar angle ``polar_deg``) of a sphere about the
    origin over ``span_deg`` of azimuth, back again 1 deg further down, and out again: two
    reversals (each leg's first step already runs back), every leg n poses. Normals radial."""
    legs = []
    step = span_deg / (n - 1)
    for k, (lo, hi) in enumerate(((0.0, span_deg), (span_deg - step, -step), (step, span_deg))):
        th = np.radians(polar_deg + k)
        phi = np.radians(np.linspace(lo, hi, n))
        legs.append(
            np.c_[np.sin(th) * np.cos(phi), np.sin(th) * np.sin(phi), np.full(n, np.cos(th))]
        )
    nrm = np.vstack(legs)
    m = len(nrm)
    tan = np.zeros_like(nrm)
    tan[:-1] = np.diff(nrm, axis=0)
    tan[-1] = tan[-2]
    tan /= np.maximum(np.linalg.norm(tan, axis=1, keepdims=True), 1e-12)
    return ToolPath(
        positions=radius * nrm,
        normals=nrm,
        tangents=tan,
        pass_index=np.zeros(m, dtype=int),
        in_contact=np.ones(m, dtype=bool),
        move=np.r_[np.full(n, PASS), np.full(m - n, TRANSITION)],
        direction=np.array([1.0, 0.0, 0.0]),
        feed_m_s=0.05,
        tool_radius_m=0.025,
    )


def test_where_the_path_doubles_back_the_feed_keeps_to_the_turn_limit():
    """On a sphere the tool turns at v kappa with kappa >= 1 / R along a circle of latitude
    (1 / (R sin polar) on the surface, its normal part 1 / R): at every segment the planned
    feed may not exceed omega R (the turn limit), reversals or not."""
    R, omega = 0.06, 0.5
    p = planning.curvature_feed(_back_and_forth(R, 30.0, 30.0, 8), max_turn_rad_s=omega)
    k = planning.segment_curvatures(p.positions, p.normals, p.in_contact, 0.025)
    # along a latitude circle the axis turns by sin(polar) per radian of azimuth over
    # R sin(polar) of travel: kappa = 1 / R on every leg (over a leg's 30 deg: 0.99 / R)
    np.testing.assert_allclose(
        k[np.linalg.norm(np.diff(p.positions, axis=0), axis=1) > 1e-3], 1.0 / R, rtol=0.05
    )
    assert p.planned_feeds.max() <= omega * R * 1.05
