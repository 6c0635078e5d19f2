"""Where a target region loses coverage: the cell's reach bound, the plan, the execution.

Run on demand (not part of the test suite):

    MUJOCO_GL=egl PYTHONPATH=. .venv/bin/python benchmarks/bench_region_reach.py
        [--workpiece test_object] [--region freeform] [--seeds 5] [--demonstrate]

1. The reach bound, on the true geometry (no scan, no planner): every sample of the region
   (2 mm apart) is a candidate pad centre, the tool axis on its normal. A centre is usable when
   the pad (a disc of the pad's radius and thickness) and the tool stack above it
   (`robot.ToolSpec.body_cylinders()`) clear every other surface point of the workpiece by the
   walls' clearance (`planning.WALL_CLEARANCE_M`), on every axis within the executed axis's
   lag (the normal's turn over `planning.clearance.STACK_AXIS_LAG_M`, at most
   `STACK_MAX_TILT_RAD`). The bound is the share of the region's samples that a usable
   centre's footprint touches (the `planning.coverage` footprint: tangential distance <= r,
   normal offset <= r / 4). Centres off the region touch no more of it than centres on its
   rim, and the arm below the last link is not checked: the true limit is lower still.
2. Per seed, the pipeline (`interfaces.run_pipeline`, the workpiece's default tool, rgbd): the
   planned coverage (the path's footprint on the validator's samples) and the executed one
   (the validator's in-contact pad positions, captured by wrapping
   `robot.validation.executed_coverage`, a measurement shim in this process only).
3. Where the uncovered samples lie: out of reach (by a wall: within r + 2 x clearance of a
   surface point standing proud of the region; elsewhere), and for reachable samples that the
   plan or the execution misses: by a wall, at a corner of the rim (rim directions within r
   differing by > 60 deg), at a pass end (rim across the raster direction), along a side (rim
   along it), or between passes (farther than r from the rim). Also the executed pad's
   sideways offset from the planned pass line (median, 95th percentile).

Measured (session 7, at 8b8b372, freeform, sampled contacts, seeds 0-4): reach bound median
0.977 (0.968-0.982; the lag allowance costs 0.001); with the planner's edge policy (centres
>= r - v = 20 mm from the rim) 0.966 (0.957-0.970). Planned 0.940 (0.937-0.949), executed
0.940 (the validator's figure; 0.000-0.006 lost in execution, sideways offset median
0.36-0.49 mm, p95 1.8-3.0 mm). Out of reach: only the strip by the ramp's wall, 0.018-0.032
(the pad and the sander body, both r = 25 mm, keep r + 3 mm from its face). Within the
edge policy but not planned: by the wall 0.017-0.025 (pass ends held 0-4 mm short of the
r + 3 mm line by the wall's estimated edge, which the scan's wall points put 2-5 mm in
front of the true face, and the scallops between pass ends there, which no pass sands: a
contour pass along the wall took +0.4 % median but runs where the wall points are missing,
y 0.04-0.09 on seeds 0 and 19, and the sander touched the ramp on seed 19), corners and
pass ends 0-0.006.

Session 8 (freeform, sampled, seeds 0-4; the split of the wall's loss and the planned pad's true
clearance are new here). The ramp's face is not in the scan (both cameras stand at x = 0, in
its plane): its wall points are the ramp's top edge, 12-25 mm above the freeform surface,
spread by the noise (sigma 1.7 mm; seeds 0, 1, 4: 3-4 % of them lie in front of the true
face, by at most 2.3-2.9 mm). The planner takes the face below its edge to stand along the region's mean
normal, which leans 5 degrees towards the ramp, so the keep-out line lay 1.3-2 mm further out
than the edge's x, plus 0-3 mm where a noisy edge point stood out: pass ends and turns at
x = 28-32 mm for a bound of 27.8 mm. The pad there leans 12-13 degrees from that normal, away
from the ramp, and reaches 0.6 mm less far than its radius: `planning.walls.PadTilt` keeps the
wall clearance from its shadow (commit 3a9be06): planned 0.944 -> 0.949 median (0.942-0.955
-> 0.946-0.960), validator 0.947 -> 0.951, the planned pad's least true clearance from the
proud surface 3.17-4.78 mm (3.41-5.33 before), the sander body's 4.00-5.43 mm. Still within
the edge policy but not planned by the wall: along it 0.005-0.009, where it meets the open
rims (the corners) 0.003-0.009 (seeds 7, 12, 15, 17: 0.006-0.014 each). A centroid fit of the
wall's edge against the noise (tried, reverted: bc1d9c7) gained nothing and took seed 3's true
pad clearance to 2.4 mm, since the edge's points are no even half-plane (gaps along it); 0.25 mm
sampling in `Room.span` (tried, reverted) raised sampled runs to 0.950 but lowered demonstrated
ones 0.951 -> 0.949 and added fill passes (slope: 5 -> 7 passes).
"""

from __future__ import annotations

import argparse
import math
import os
from typing import Any

import numpy as np
from bench_sphere_cap_reach import touched  # the planning.coverage footprint rule
from scipy.spatial import cKDTree

import planning
import robot
import robot.validation as validation
import workpieces
from planning import WALL_CLEARANCE_M
from planning.clearance import STACK_AXIS_LAG_M, STACK_MAX_TILT_RAD, body_blocked
from planning.coverage import densify

#: spacing of the candidate pad centres and of the neighbouring surface points (m)
CENTRE_SPACING_M = 0.002
#: a surface point of another face stands proud of the region (a wall) when it lies this far
#: above the tangent plane of the region's nearest sample, within `WALL_NEAR_M` of it
WALL_HEIGHT_M = 0.002
WALL_NEAR_M = 0.01
#: a region sample is on the rim within this of a sample of another face (m)
RIM_NEAR_M = 0.003
#: rim directions within the pad radius that differ by more than this make a corner
CORNER_ANGLE_RAD = math.radians(60.0)

CATEGORIES = ("by a wall", "corner", "pass end", "side", "between passes")
#: a rim sample farther than this from every wall point is on an open rim (m; the rim
#: beside a wall lies within it of the wall's proud points)
OPEN_RIM_M = WALL_NEAR_M


def stack_clearance(
    centre: np.ndarray,
    normal: np.ndarray,
    points: np.ndarray,
    cylinders: tuple[tuple[float, float, float], ...],
) -> np.ndarray:
    """(C,) per cylinder (radius, start, end along ``normal`` from ``centre``) the least
    distance of ``points`` (P, 3) from it, metres, negative when a point lies inside (by its
    depth); inf without points."""
    q = points - centre
    t = q @ normal
    rho = np.linalg.norm(q - t[:, None] * normal, axis=1)
    out = np.full(len(cylinders), np.inf)
    for c, (radius, start, end) in enumerate(cylinders):
        if not len(points):
            continue
        axial = np.maximum(np.maximum(start - t, t - end), 0.0)
        radial = np.maximum(rho - radius, 0.0)
        d = np.hypot(axial, radial)
        inside = (t >= start) & (t <= end) & (rho <= radius)
        depth = np.minimum(np.minimum(t - start, end - t), radius - rho)
        d[inside] = -depth[inside]
        out[c] = float(d.min())
    return out


def _lag_tilt(pts: np.ndarray, nrm: np.ndarray) -> np.ndarray:
    """Per sample: min(STACK_MAX_TILT_RAD, the normal's turn rate x STACK_AXIS_LAG_M)."""
    tree = cKDTree(pts)
    out = np.zeros(len(pts))
    for k, idx in enumerate(tree.query_ball_point(pts, r=0.005)):
        idx = [i for i in idx if i != k]
        if not idx:
            continue
        gap = np.linalg.norm(pts[idx] - pts[k], axis=1)
        turn = np.arccos(np.clip(nrm[idx] @ nrm[k], -1.0, 1.0))
        ok = gap > 5e-4
        if ok.any():
            out[k] = float((turn[ok] / gap[ok]).max())
    return np.minimum(STACK_MAX_TILT_RAD, STACK_AXIS_LAG_M * out)


class Geometry:
    """The region's samples as pad centres, its neighbours, walls and rim (true geometry)."""

    def __init__(self, wp: workpieces.Workpiece, region: str) -> None:
        s = wp.sample_surface(CENTRE_SPACING_M, seed=0)
        mask = np.asarray(s.mask(region), dtype=bool)
        pts, nrm = np.asarray(s.points), np.asarray(s.normals)
        self.centres, self.centre_normals = pts[mask], nrm[mask]
        others = pts[~mask]
        tree = cKDTree(self.centres)
        d, j = tree.query(others)
        # the seam where another face meets the region is no obstacle
        self.neighbours = others[d > 0.001]
        height = ((others - self.centres[j]) * self.centre_normals[j]).sum(axis=1)
        # what the pad may not touch: points above the region's nearest tangent plane (the
        # region's own side faces fall away below its rim)
        proud = height > WALL_HEIGHT_M
        self.proud = others[proud]
        self.walls = others[proud & (d <= WALL_NEAR_M)]
        self.rim = self.centres[cKDTree(others).query(self.centres)[0] <= RIM_NEAR_M]
        self.open_rim = self.rim
        if len(self.walls):
            self.open_rim = self.rim[cKDTree(self.walls).query(self.rim)[0] > OPEN_RIM_M]
        self._others = others
        tool = robot.ToolSpec.of(wp.default_tool)
        self.r = tool.pad_radius_m
        self.pad = ((self.r, 0.0, 2.0 * tool.pad_half_height_m),)
        self.cylinders = tool.body_cylinders()
        tilt = _lag_tilt(self.centres, self.centre_normals)
        idx = np.column_stack([np.arange(len(self.centres), dtype=float), np.zeros(len(tilt))])

        def lift(uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            i = uv[:, 0].astype(int)
            return self.centres[i], self.centre_normals[i]

        pad_free = ~body_blocked(idx, lift, self.proud, self.pad, WALL_CLEARANCE_M, tilt)
        self.usable = pad_free & ~body_blocked(
            idx, lift, self.neighbours, self.cylinders, WALL_CLEARANCE_M, tilt
        )
        self.usable_no_lag = ~body_blocked(
            idx, lift, self.proud, self.pad, WALL_CLEARANCE_M
        ) & ~body_blocked(idx, lift, self.neighbours, self.cylinders, WALL_CLEARANCE_M)

        # the planner's edge policy: the pad overruns the rim by at most v = overlap x r, so
        # its centre keeps e = r - v from the rim (measured on the surface)
        # (the nearest sample of another face: the region's own sides and walls start at its rim)
        self.rim_distance = cKDTree(self._others).query(self.centres)[0]

    def bound(
        self, pts: np.ndarray, nrm: np.ndarray, lag: bool = True, inset_m: float = 0.0
    ) -> np.ndarray:
        usable = (self.usable if lag else self.usable_no_lag) & (self.rim_distance >= inset_m)
        return touched(self.centres[usable], pts, nrm, self.r)

    def classify(self, pts: np.ndarray, nrm: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """(N,) index into CATEGORIES of where each sample lies."""
        r = self.r
        out = np.full(len(pts), CATEGORIES.index("between passes"))
        d_rim, j_rim = cKDTree(self.rim).query(pts)
        near_rim = d_rim <= r
        rim_dir = self._rim_directions()
        rim_tree = cKDTree(self.rim)
        for k in np.flatnonzero(near_rim):
            dirs = rim_dir[rim_tree.query_ball_point(pts[k], r=r)]
            t = rim_dir[j_rim[k]]
            d = direction - (direction @ nrm[k]) * nrm[k]
            d /= max(float(np.linalg.norm(d)), 1e-12)
            if (np.abs(dirs @ t) < math.cos(CORNER_ANGLE_RAD)).any():
                out[k] = CATEGORIES.index("corner")
            elif abs(float(t @ d)) < math.cos(math.radians(45.0)):
                out[k] = CATEGORIES.index("pass end")
            else:
                out[k] = CATEGORIES.index("side")
        if len(self.walls):
            d_wall, _ = cKDTree(self.walls).query(pts)
            out[d_wall <= r + 2 * WALL_CLEARANCE_M] = CATEGORIES.index("by a wall")
        return out

    def wall_at_rim(self, pts: np.ndarray) -> np.ndarray:
        """(N,) whether a sample lies within the pad's radius of an open rim (a wall sample
        there is in the corner where the wall meets the region's open side)."""
        if not len(self.open_rim):
            return np.zeros(len(pts), dtype=bool)
        return cKDTree(self.open_rim).query(pts)[0] <= self.r

    def clearances(self, path: planning.ToolPath) -> np.ndarray:
        """(2,) the least true clearance (m) over the path's in-contact poses of the pad and
        of the sander body (the first stack cylinder) from the proud surface points."""
        stack = (self.pad[0], self.cylinders[0])
        reach = self.r + 0.05
        tree = cKDTree(self.proud)
        best = np.full(2, np.inf)
        for k in np.flatnonzero(path.in_contact):
            idx = tree.query_ball_point(path.positions[k], r=reach)
            if idx:
                c = stack_clearance(path.positions[k], path.normals[k], self.proud[idx], stack)
                best = np.minimum(best, c)
        return best

    def _rim_directions(self) -> np.ndarray:
        if not hasattr(self, "_rim_dir"):
            tree = cKDTree(self.rim)
            dirs = np.zeros_like(self.rim)
            for k, idx in enumerate(tree.query_ball_point(self.rim, r=0.008)):
                q = self.rim[idx] - self.rim[idx].mean(axis=0)
                dirs[k] = np.linalg.svd(q, full_matrices=False)[2][0]
            self._rim_dir = dirs
        return self._rim_dir


CAPTURED: list[tuple[np.ndarray, np.ndarray]] = []


def _install_capture() -> None:
    fn = validation.executed_coverage

    def wrapper(samples: Any, target_mask: Any, positions: Any, in_contact: Any, **kw: Any) -> Any:
        CAPTURED.append((np.array(positions), np.array(in_contact, dtype=bool)))
        return fn(samples, target_mask, positions, in_contact, **kw)

    validation.executed_coverage = wrapper  # type: ignore[assignment]


def _sideways(path: planning.ToolPath, pos: np.ndarray, flags: np.ndarray) -> np.ndarray:
    """|offset| of executed contact positions from the planned in-contact polyline, across the
    planned feed direction (in the tangent plane)."""
    segs = path.contact_segments()
    dense = densify(segs, 0.0005)
    tree = cKDTree(dense)
    on = pos[flags]
    _, j = tree.query(on)
    off = on - dense[j]
    # the in-contact planned pose nearest each densified point gives the frame
    k = cKDTree(path.positions).query(dense[j])[1]
    side = np.cross(path.normals[k], path.tangents[k])
    return np.abs((off * side).sum(axis=1))


def _shares(miss: np.ndarray, cat: np.ndarray, n: int) -> str:
    return ", ".join(
        f"{c} {np.count_nonzero(miss & (cat == i)) / n:.3f}" for i, c in enumerate(CATEGORIES)
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workpiece", default="test_object")
    parser.add_argument("--region", default="freeform")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--seed-list", default=None, help="comma-separated seeds (not 0..N-1)")
    parser.add_argument("--demonstrate", action="store_true")
    parser.add_argument("--bound-only", action="store_true", help="skip the pipeline runs")
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    wp = workpieces.get(args.workpiece)
    if args.region not in wp.targets:
        parser.error(f"--region must be one of {sorted(wp.targets)}; got {args.region!r}")
    geo = Geometry(wp, args.region)
    s0 = wp.sample_surface(0.005, seed=0)
    m0 = np.asarray(s0.mask(args.region), dtype=bool)
    p0, n0 = np.asarray(s0.points)[m0], np.asarray(s0.normals)[m0]
    b0 = geo.bound(p0, n0)
    from interfaces.task import TaskConfig

    inset = geo.r * (1.0 - TaskConfig().overlap)
    policy = geo.bound(p0, n0, inset_m=inset)
    print(
        f"{args.workpiece}/{args.region}: reach bound {b0.mean():.3f} "
        f"(no lag allowance {geo.bound(p0, n0, lag=False).mean():.3f}; with the planner's "
        f"edge policy, centres >= {inset * 1000:.0f} mm from the rim: {policy.mean():.3f}); "
        f"usable pad centres {geo.usable.mean():.3f} of {len(geo.centres)}; "
        f"wall points {len(geo.walls)}"
    )
    if args.bound_only:
        return
    _install_capture()
    import interfaces

    seeds = list(range(args.seeds))
    if args.seed_list:
        seeds = [int(x) for x in args.seed_list.split(",")]
    rows = []
    for seed in seeds:
        CAPTURED.clear()
        config = TaskConfig(
            seed=seed, tau=workpieces.SENSORS["rgbd"].suggested_tau_m, tool=wp.default_tool
        )
        res = interfaces.run_pipeline(
            workpiece=args.workpiece,
            region=args.region,
            sensor="rgbd",
            demonstrate=args.demonstrate,
            config=config,
            render=False,
        )
        path = res.task.path
        s = wp.sample_surface(0.005, seed=seed)
        mask = np.asarray(s.mask(args.region), dtype=bool)
        pts, nrm = np.asarray(s.points), np.asarray(s.normals)
        area = float(s.area_per_point_m2)
        planned = planning.coverage(
            path, pts, mask, tool_radius=geo.r, area_per_point_m2=area, normals=nrm
        ).covered_mask[mask]
        pos, flags = CAPTURED[-1]
        executed = planning.coverage(
            pos,
            pts,
            mask,
            tool_radius=geo.r,
            area_per_point_m2=area,
            normals=nrm,
            in_contact=flags,
            max_depth_m=geo.r / 4,
        ).covered_mask[mask]
        tp, tn = pts[mask], nrm[mask]
        bound = geo.bound(tp, tn)
        policy = geo.bound(tp, tn, inset_m=inset)
        cat = geo.classify(tp, tn, path.direction)
        n = len(tp)
        side = _sideways(path, pos, flags)
        rep = res.summary
        cov = rep.coverage if hasattr(rep, "coverage") else rep["coverage"]
        rows.append((bound.mean(), planned.mean(), executed.mean(), cov, policy.mean()))
        clear = geo.clearances(path)
        print(
            f"seed {seed}: bound {bound.mean():.3f} (edge policy {policy.mean():.3f}), planned "
            f"{planned.mean():.3f}, executed "
            f"{executed.mean():.3f} (validator {cov:.3f}); sideways offset median "
            f"{np.median(side) * 1000:.2f} mm, p95 {np.percentile(side, 95) * 1000:.2f} mm"
        )
        print(f"   out of reach: {_shares(~bound, cat, n)}")
        print(f"   reachable, beyond the edge policy: {_shares(bound & ~policy, cat, n)}")
        print(f"   within the edge policy, not planned: {_shares(policy & ~planned, cat, n)}")
        wall_lost = policy & ~planned & (cat == CATEGORIES.index("by a wall"))
        at_rim = geo.wall_at_rim(tp)
        print(
            f"      of it by a wall: along the wall {np.count_nonzero(wall_lost & ~at_rim) / n:.3f}"
            f", where it meets an open rim {np.count_nonzero(wall_lost & at_rim) / n:.3f}; "
            f"planned pad's least true clearance from the proud surface "
            f"{clear[0] * 1000:.2f} mm, the sander body's {clear[1] * 1000:.2f} mm"
        )
        print(f"   planned, not executed: {_shares(planned & ~executed, cat, n)}")
        print(f"   executed beyond the plan: {np.count_nonzero(executed & ~planned) / n:.3f}")
    a = np.array(rows)
    print(
        f"median over {len(rows)} seeds: bound {np.median(a[:, 0]):.3f} (edge policy "
        f"{np.median(a[:, 4]):.3f}), planned "
        f"{np.median(a[:, 1]):.3f}, executed {np.median(a[:, 2]):.3f}, validator "
        f"{np.median(a[:, 3]):.3f}"
    )


if __name__ == "__main__":
    main()
