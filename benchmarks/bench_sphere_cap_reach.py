"""How much of the test object's dome the tool can reach at all in its cell: an upper bound.

Run on demand (not part of the test suite):

    PYTHONPATH=. .venv/bin/python benchmarks/bench_sphere_cap_reach.py [--lean 5,15]

On the true geometry (no scan, no planner): pad centres on the dome every 1 deg of polar
angle and 4 deg of azimuth; a centre is usable when the tool stack (`robot.ToolSpec
.body_cylinders()` of the workpiece's default tool: sander body, F/T sensor, link 6) clears
the true block and freeform part by the walls' clearance (`planning.WALL_CLEARANCE_M`) on
every axis within the executed axis's lag (`planning.clearance.STACK_AXIS_LAG_M`), and the
pad's lowest edge stays above the slab. The bound is the share of the dense `sphere_cap`
samples a usable centre's footprint touches (the `planning.coverage` footprint: tangential
distance <= r, normal offset <= r / 4). The arm below link 6 is not checked, so the true
limit is lower still. ``--lean`` also lets the axis lean up to that many degrees off the
normal (12 directions), keeping the pad centre: on a rigid sphere a flat pad then touches
where the normal is the axis, so this is what a compliant pad would have to give.

Measured (2026-12-15, this script): axis on the normal 0.863 (the band beyond ~51 deg polar
angle toward the block and ~60 deg toward the freeform part is out of reach: pad centres at
most 25 deg from the top toward the block, 36 deg toward the freeform part); the sander
body alone decides (the same 0.863 with the body alone); without the lag allowance 0.885;
with a lean of up to 5 deg 0.888, 10 deg 0.909, 15 deg 0.927. Session 7, with the lag as
the planner's tilt (4 deg on the dome; before, the 4.2 mm lag went in as 0.24 deg): axis on
the normal 0.859 (the body alone the same), without the lag allowance 0.879, lean up to
5 deg 0.884, 15 deg 0.916.

``--sink`` measures the footprint of the pressed pad: in the simulated cell the 10 N press
puts the pad face 3.1 mm (median; 2.0-4.0 mm p5-p95) below the dome's surface (2.2 mm on the
flat top), and the footprint rule (normal offset <= r / 4) then reaches 19.2 deg of arc from
the pad centre instead of 24.6 deg (tests/planning/test_coverage_dome_s7.py). On main after
the session-7 merges (2026-12-15, this script, `--lean 5,15 --sink 2.2,3.1`): axis on the
normal 0.859; pad face 2.2 mm deep 0.822, 3.1 mm deep 0.763 (the executed runs' bound).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np
from scipy.spatial import cKDTree

import robot
import workpieces
from planning import WALL_CLEARANCE_M
from planning.clearance import STACK_AXIS_LAG_M, STACK_MAX_TILT_RAD, body_blocked
from workpieces.test_object import BASE_M, DOME_RADIUS_M, HEIGHT_M, QX, QY, freeform_height

CENTRE = np.array([0.07, -0.065, 0.02])  # the dome's sphere (workpieces.test_object)
SECTORS = {
    "open +x": (-45, 45),
    "freeform +y": (45, 135),
    "block -x": (135, 225),
    "front -y": (225, 315),
}


def neighbours(step: float = 0.002) -> np.ndarray:
    """Points on the block's top and its faces toward the dome, and the freeform part's top
    and its face toward the dome."""
    xs, ys = np.arange(-QX, 1e-9, step), np.arange(-QY, 1e-9, step)
    zs = np.arange(BASE_M, HEIGHT_M + 1e-9, step)
    out = []
    gx, gy = np.meshgrid(xs, ys)
    out.append(np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, HEIGHT_M)]))
    gy, gz = np.meshgrid(ys, zs)
    out.append(np.column_stack([np.zeros(gy.size), gy.ravel(), gz.ravel()]))
    gx, gz = np.meshgrid(xs, zs)
    out.append(np.column_stack([gx.ravel(), np.zeros(gx.size), gz.ravel()]))
    fx, fy = np.meshgrid(np.arange(0.0, QX + 1e-9, step), np.arange(0.0, QY + 1e-9, step))
    out.append(np.column_stack([fx.ravel(), fy.ravel(), freeform_height(fx, fy).ravel()]))
    for x in np.arange(0.0, QX + 1e-9, step):
        top = float(freeform_height(np.array(x), np.array(0.0)))
        z = np.arange(BASE_M, top, step)
        out.append(np.column_stack([np.full(len(z), x), np.zeros(len(z)), z]))
    return np.vstack(out)


def lift(ab: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(polar angle, azimuth) -> dome point, outward normal."""
    a, b = ab[:, 0], ab[:, 1]
    n = np.column_stack([np.sin(a) * np.cos(b), np.sin(a) * np.sin(b), np.cos(a)])
    return CENTRE + DOME_RADIUS_M * n, n


def leaned(lam: float, psi: float) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """The lift with the axis leaned by lam toward tangent direction psi."""

    def f(ab: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p, n = lift(ab)
        a, b = ab[:, 0], ab[:, 1]
        ea = np.column_stack([np.cos(a) * np.cos(b), np.cos(a) * np.sin(b), -np.sin(a)])
        eb = np.column_stack([-np.sin(b), np.cos(b), np.zeros(len(b))])
        return p, np.cos(lam) * n + np.sin(lam) * (np.cos(psi) * ea + np.sin(psi) * eb)

    return f


def touched(centres: np.ndarray, pts: np.ndarray, nrm: np.ndarray, r: float) -> np.ndarray:
    """(N,) which samples a footprint centred at one of ``centres`` touches (the
    planning.coverage rule: tangential distance <= r, normal offset <= r / 4)."""
    out = np.zeros(len(pts), dtype=bool)
    if not len(centres):
        return out
    d, idx = cKDTree(centres).query(
        pts, k=min(40, len(centres)), distance_upper_bound=np.hypot(r, r / 4)
    )
    for j in range(idx.shape[1]):
        ok = np.isfinite(d[:, j])
        off = centres[np.where(ok, idx[:, j], 0)] - pts
        along = (off * nrm).sum(axis=1)
        tang = np.sqrt(np.maximum((off**2).sum(axis=1) - along**2, 0.0))
        out |= ok & (tang <= r) & (np.abs(along) <= r / 4)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lean", default="", help="comma-separated lean bounds, degrees")
    parser.add_argument(
        "--sink",
        default="",
        help="comma-separated pad sinks, mm: the footprint from the pad face that far below "
        "the surface along the normal (the simulated 10 N press: ~3 mm on the dome)",
    )
    args = parser.parse_args()
    wp = workpieces.get("test_object")
    tool = robot.ToolSpec.of(wp.default_tool)
    cyl, r = tool.body_cylinders(), tool.pad_radius_m
    theta_rim = np.degrees(np.arccos((BASE_M - CENTRE[2]) / DOME_RADIUS_M))
    a, b = np.meshgrid(
        np.radians(np.arange(0.0, theta_rim, 1.0)),
        np.radians(np.arange(0.0, 360.0, 4.0)),
        indexing="ij",
    )
    ab = np.column_stack([a.ravel(), b.ravel()])
    p, _ = lift(ab)
    above_slab = p[:, 2] - r * np.sin(ab[:, 0]) >= BASE_M - 1e-4
    nb = neighbours()
    s = wp.sample_surface(0.003, seed=0)
    mask = np.asarray(s.mask("sphere_cap"), dtype=bool)
    pts, nrm = np.asarray(s.points)[mask], np.asarray(s.normals)[mask]
    d = pts - CENTRE
    theta = np.degrees(np.arccos(np.clip(d[:, 2] / DOME_RADIUS_M, -1, 1)))
    phi = np.mod(np.degrees(np.arctan2(d[:, 1], d[:, 0])) + 45.0, 360.0) - 45.0

    def report(name: str, usable: np.ndarray, sink_m: float = 0.0) -> None:
        cov = touched(p[usable] - sink_m * (p[usable] - CENTRE) / DOME_RADIUS_M, pts, nrm, r)
        parts = []
        for k, (lo, hi) in SECTORS.items():
            m = (phi >= lo) & (phi < hi)
            miss = m & ~cov
            where = f", beyond {np.percentile(theta[miss], 2):.0f} deg" if miss.any() else ""
            parts.append(f"{k} {1 - cov[m].mean():.3f}{where}")
        print(
            f"{name}: bound {cov.mean():.3f}; target share missed per sector: " + "; ".join(parts)
        )

    # the planner's lag tilt (planning.clearance.lag_tilt): the normal turns at 1 / R per metre
    # (the tilt is an angle: this script passed the 4.2 mm lag as 0.24 deg before session 7)
    lag = min(STACK_MAX_TILT_RAD, STACK_AXIS_LAG_M / DOME_RADIUS_M)
    free = ~body_blocked(ab, lift, nb, cyl, WALL_CLEARANCE_M, lag)
    report("axis on the normal", free & above_slab)
    report(
        "axis on the normal, no lag allowance",
        ~body_blocked(ab, lift, nb, cyl, WALL_CLEARANCE_M) & above_slab,
    )
    report(
        "sander body alone",
        ~body_blocked(ab, lift, nb, cyl[:1], WALL_CLEARANCE_M, lag) & above_slab,
    )
    for lean in [float(x) for x in args.lean.split(",") if x]:
        ok = free.copy()
        for psi in np.radians(np.arange(0.0, 360.0, 30.0)):
            ok |= ~body_blocked(ab, leaned(np.radians(lean), psi), nb, cyl, WALL_CLEARANCE_M, lag)
        report(f"lean up to {lean:g} deg", ok & above_slab)
    for sink in [float(x) for x in args.sink.split(",") if x]:
        report(f"axis on the normal, pad face {sink:g} mm deep", free & above_slab, sink * 1e-3)


if __name__ == "__main__":
    main()
