"""How much of the region the pad can reach at all, and why the rest is lost.

The planner keeps the pad centre in a room (`planning.raster`): a distance in from the rim
(the edge rule), out of holes, off keep-out points, clear of walls, and where the tilted tool
stack clears what stands beside the region. A target sample is *reachable* when the footprint
of some pad centre anywhere in that room touches it, by the `planning.coverage` rule
(tangential distance <= r, normal offset <= r / 4). The reachable share is an upper bound on
what any path in the room can cover; a path's coverage below it is the planner's, a coverage
beyond it would be a bug.

The room is the soft room of `planning.passes.plan_rows` (inset ``max(0, r - 1.5 v)``: pass
ends reach out that far), built from the same parts the planner used, which `raster_path`
hands out as `PadRoom` (`ToolPath.room`). The unreachable part is attributed cause by cause,
each charged with what it removes beyond the causes before it, in the order of `CAUSES`:

- ``narrow``: pieces of the region the planner dropped (smaller than the smallest piece it
  plans, or too narrow for the pad);
- ``rim``: the edge rule at the region's rim (the pad centre stays in from the outline);
- ``holes``: the footprint keeps out of the region's holes (excluded regions inside it);
- ``keep_out``: the footprint keeps off the keep-out points (an excluded region or something
  standing proud beside the region);
- ``wall``: the footprint keeps the wall clearance from a wall (a neighbouring part rising
  beside the region);
- ``stack``: the tool stack above the pad (sander body, sensor, last link), tilted with the
  surface, would come too close to what stands beside the region.

All is computed in the region's plane frame on a grid of pitch r / `SAMPLES_PER_RADIUS`; the
target samples are lifted onto the planner's surface and weighted by their area on it
(1 / cos of the surface's tilt from the plane), so a steep rim counts as much as it has area.

Measured (2026-12-15, `benchmarks/bench_pipeline.py --seeds 3 --only "rgbd sampled"`, medians):
the test object's dome (sphere_cap) 0.841 in reach (0.823-0.854; the tool stack 0.154, the pad
by the walls 0.007), against 0.859 on the true geometry (`bench_sphere_cap_reach`); the same
allowed centres touch 0.822 of the TRUE cap: the planner's stack check runs on the scan's
noisy neighbour points, in whole cells with their corners, so its room is a little tighter
than the true bound, and the edited scan misses part of the unreachable band at the rim.
Freeform 0.978 (walls 0.021), slope 0.994, flat top and the chair's seat 1.000, box top 0.987
(the corner protectors 0.011). 0.1-0.35 s a region.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry.base import BaseGeometry

from planning.coverage import DENSIFY_STEP_RADII, densify, footprint_touched
from planning.errors import PlanningError
from planning.frame import PlaneFrame
from planning.passes import SMOOTH_OVERRUNS
from planning.region import Region2D, forbidden_region
from planning.room import SurfaceInset
from planning.toolpath import ToolPath

__all__ = ["CAUSES", "SAMPLES_PER_RADIUS", "PadRoom", "Reach", "pad_reach", "touched"]

#: The causes of unreachable area, in the order they are charged (module docstring).
CAUSES: tuple[str, ...] = ("narrow", "rim", "holes", "keep_out", "wall", "stack")
#: Grid pitch of the target samples and the candidate pad centres, in pad radii (2.5 mm for
#: the Ø50 mm pad); the room's boundary is sampled at half that.
SAMPLES_PER_RADIUS = 10.0
#: Largest area weight of a sample (1 / cos 84 deg): a sample where the surface stands almost
#: upright to the plane does not outweigh ten flat ones.
MAX_AREA_WEIGHT = 10.0
#: Candidate centres per sample in the footprint test (more are tested where all fail but the
#: last is within reach).
CANDIDATES = 16
#: Soft room inset: the pad centre keeps max(0, r - SOFT_OVERRUNS * v) from the rim.
SOFT_OVERRUNS = 1.5

#: plane points (Q, 2) -> (surface points (Q, 3), outward unit normals (Q, 3))
Lift = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]


@dataclass(frozen=True, eq=False)
class PadRoom:
    """What the planner planned one region in: the parts of the pad-centre room, plane frame.

    Built by `planning.raster_path` (its `ToolPath.room`); `pad_reach` measures it.
    """

    frame: PlaneFrame
    """The region's plane frame."""
    pieces: tuple[Region2D, ...]
    """The region's pieces (outline with holes, small holes filled), before smoothing."""
    surface_rooms: tuple[SurfaceInset | None, ...]
    """Per piece, the rim inset measured on the surface (`planning.room.surface_inset`), or
    None where the plane's inset is the surface's."""
    planned: tuple[bool, ...]
    """Per piece, whether the planner planned it (False: dropped, too small or too narrow)."""
    lift: Lift
    """Plane points -> surface points and normals (the planner's surface)."""
    tool_radius_m: float
    overrun_m: float
    """How far the footprint may overrun the outline (v)."""
    keep_out: BaseGeometry | None = None
    """Where the centre may not go for the keep-out points (grown by r + margin)."""
    wall: BaseGeometry | None = None
    """... for the walls (grown by r + wall clearance from their robust edge)."""
    stack: BaseGeometry | None = None
    """... because the tool stack would come too close to what stands beside the region."""
    keep_out_margin_m: float = 0.0
    """The footprint's clearance from the keep-out points."""
    wall_clearance_m: float = 0.0
    """The footprint's clearance from the walls' robust edge."""
    stack_clearance_m: float = 0.0
    """The smallest clearance the tool stack keeps in `stack` (the walls' or the keep-out
    margin)."""


@dataclass(frozen=True, eq=False)
class Reach:
    """Result of `pad_reach`: the reachable share and the unreachable part by cause."""

    reachable_fraction: float
    """Share of the region's surface area that some allowed pad centre's footprint touches."""
    lost: tuple[tuple[str, float], ...]
    """(cause, share of the region's area) for each cause in `CAUSES` that removes any; the
    shares add up to 1 - reachable_fraction."""
    target_area_m2: float
    """The region's surface area (the samples' weights)."""
    n_samples: int
    points: NDArray[np.float64] = field(repr=False)
    """(N, 3) the target samples on the planner's surface."""
    normals: NDArray[np.float64] = field(repr=False)
    weights: NDArray[np.float64] = field(repr=False)
    """(N,) surface area of each sample, m²."""
    reachable: NDArray[np.bool_] = field(repr=False)
    """(N,) which samples some allowed centre's footprint touches."""
    tool_radius_m: float = float("nan")
    tilt_p95_deg: float = 0.0
    """95th percentile of the surface's tilt from the region's plane over the samples
    (degrees): near 0 on a flat region, tens of degrees on a dome."""

    def share(self, cause: str) -> float:
        """The share of the region lost to ``cause`` (0 when none)."""
        if cause not in CAUSES:
            raise PlanningError(f"unknown cause {cause!r}; known: {', '.join(CAUSES)}")
        return dict(self.lost).get(cause, 0.0)

    def covered_share(self, centres: NDArray[np.float64]) -> float:
        """Share of the region that footprints at ``centres`` (K, 3) touch (e.g. a path's
        in-contact poses, densified), by the same rule and weights."""
        c = np.asarray(centres, dtype=float).reshape(-1, 3)
        hit = touched(c, self.points, self.normals, self.tool_radius_m)
        return float(self.weights[hit].sum() / self.weights.sum())

    def path_share(self, path: ToolPath) -> float:
        """Share of the region the in-contact polyline of ``path`` touches (densified like
        `planning.coverage`), by the same rule and weights: at most `reachable_fraction` for
        a path planned in the room."""
        step = DENSIFY_STEP_RADII * self.tool_radius_m
        return self.covered_share(densify(path.contact_segments(), step))

    def to_dict(self) -> dict[str, object]:
        """The figures, for JSON reports."""
        return {
            "reachable_fraction": self.reachable_fraction,
            "lost": dict(self.lost),
            "target_area_m2": self.target_area_m2,
            "tilt_p95_deg": self.tilt_p95_deg,
        }


def touched(
    centres: NDArray[np.float64],
    points: NDArray[np.float64],
    normals: NDArray[np.float64],
    radius: float,
) -> NDArray[np.bool_]:
    """(N,) which of ``points`` (with unit ``normals``) a footprint centred at one of
    ``centres`` touches: tangential distance <= radius, normal offset <= radius / 4 (the
    `planning.coverage` rule)."""
    return footprint_touched(centres, points, normals, radius, radius / 4.0, CANDIDATES)


def _grid_in(shape: BaseGeometry, step: float) -> NDArray[np.float64]:
    """(Q, 2) grid points (pitch ``step``, cell centres) inside ``shape``."""
    if shape.is_empty:
        return np.zeros((0, 2))
    x0, y0, x1, y1 = shape.bounds
    xs = np.arange(x0 + 0.5 * step, x1, step)
    ys = np.arange(y0 + 0.5 * step, y1, step)
    if len(xs) == 0 or len(ys) == 0:
        return np.zeros((0, 2))
    g = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    return g[shapely.contains_xy(shape, g[:, 0], g[:, 1])]


def _boundary_points(room: BaseGeometry, step: float) -> NDArray[np.float64]:
    """(Q, 2) points along the boundary of ``room``, at most ``step`` apart."""
    if room.is_empty:
        return np.zeros((0, 2))
    return shapely.get_coordinates(shapely.segmentize(room.boundary, step))


def _smoothed(outer: BaseGeometry, overrun: float) -> BaseGeometry:
    """The outline the planner insets the tool centre from: closed by 2 v, opened by v
    (`planning.passes.plan_rows`, SMOOTH_OVERRUNS), unless that loses half its area."""
    if overrun <= 0.0:
        return outer
    d = SMOOTH_OVERRUNS * overrun
    smooth = outer.buffer(d, quad_segs=16).buffer(-d - overrun, quad_segs=16)
    smooth = smooth.buffer(overrun, quad_segs=16)
    return smooth if smooth.area > 0.5 * outer.area else outer


def _room_steps(room: PadRoom, i: int) -> list[BaseGeometry]:
    """The pad-centre rooms of piece ``i`` as the causes from "rim" on are added, in order."""
    r, v = room.tool_radius_m, room.overrun_m
    inset = max(0.0, r - SOFT_OVERRUNS * v)
    piece = room.pieces[i]
    outer = _smoothed(piece.outer, v)
    surface_room = room.surface_rooms[i]
    rim_room = outer.buffer(-inset, quad_segs=16) if surface_room is None else surface_room(inset)
    rim_region = Region2D(outer=outer, holes=piece.holes)
    holes = forbidden_region(rim_region, hole_clearance_m=r)
    steps = [rim_room]
    for part in (holes, room.keep_out, room.wall, room.stack):
        last = steps[-1]
        steps.append(last if part is None or part.is_empty else last.difference(part))
    return steps


def pad_reach(room: PadRoom, *, samples_per_radius: float = SAMPLES_PER_RADIUS) -> Reach:
    """The share of the region that footprints of all allowed pad centres touch, and the
    rest by cause (module docstring), sampled every r / ``samples_per_radius`` (a strip's
    share is resolved to half that across it). Raises PlanningError on a room with no
    pieces or a bad pitch."""
    if not isinstance(room, PadRoom):
        raise PlanningError(f"pad_reach needs a PadRoom (ToolPath.room); got {type(room)!r}")
    n = len(room.pieces)
    if n == 0 or not (len(room.surface_rooms) == len(room.planned) == n):
        raise PlanningError(
            f"PadRoom needs at least one piece and one surface room and planned flag per "
            f"piece; got {n} pieces, {len(room.surface_rooms)} surface rooms, "
            f"{len(room.planned)} flags"
        )
    r = float(room.tool_radius_m)
    if not (np.isfinite(r) and r > 0):
        raise PlanningError(f"PadRoom tool_radius_m must be a finite number > 0; got {r}")
    spr = float(samples_per_radius)
    if not (np.isfinite(spr) and 2.0 <= spr <= 100.0):
        raise PlanningError(f"samples_per_radius must be in [2, 100]; got {samples_per_radius}")
    step = r / spr
    plane_n = room.frame.normal / np.linalg.norm(room.frame.normal)
    pts_all, nrm_all, w_all, hit_all = [], [], [], []
    lost = dict.fromkeys(CAUSES, 0.0)
    for i, piece in enumerate(room.pieces):
        uv = _grid_in(piece.area_shape, step)
        if len(uv) == 0:
            continue
        p, nrm = room.lift(uv)
        nrm = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
        cos = np.abs(nrm @ plane_n)
        w = step**2 / np.maximum(cos, 1.0 / MAX_AREA_WEIGHT)
        pts_all.append(p)
        nrm_all.append(nrm)
        w_all.append(w)
        if not room.planned[i]:
            lost["narrow"] += float(w.sum())
            hit_all.append(np.zeros(len(uv), dtype=bool))
            continue
        # Candidate centres: a grid in the rim's room (lifted once; each later room is part
        # of it) and each room's boundary every step / 2 (the outermost centres decide).
        steps = _room_steps(room, i)
        grid_uv = _grid_in(steps[0], step)
        grid_xyz = room.lift(grid_uv)[0] if len(grid_uv) else np.zeros((0, 3))
        hit = np.ones(len(uv), dtype=bool)
        previous = None
        for cause, allowed in zip(CAUSES[1:], steps, strict=True):
            if allowed is previous:  # the cause takes nothing away here
                continue
            previous = allowed
            now = np.zeros(len(uv), dtype=bool)
            if not allowed.is_empty and hit.any():
                inside = shapely.contains_xy(allowed, grid_uv[:, 0], grid_uv[:, 1])
                rim_uv = _boundary_points(allowed, 0.5 * step)
                c = grid_xyz[inside]
                if len(rim_uv):
                    c = np.vstack([c, room.lift(rim_uv)[0]])
                now[hit] = touched(c, p[hit], nrm[hit], r)
            lost[cause] += float(w[hit & ~now].sum())
            hit = now
        hit_all.append(hit)
    if not pts_all:
        raise PlanningError("the region has no area at the reach grid's pitch")
    weights = np.concatenate(w_all)
    total = float(weights.sum())
    reachable = np.concatenate(hit_all)
    normals = np.concatenate(nrm_all)
    tilt = np.degrees(np.arccos(np.clip(np.abs(normals @ plane_n), 0.0, 1.0)))
    return Reach(
        reachable_fraction=float(weights[reachable].sum() / total),
        lost=tuple((c, lost[c] / total) for c in CAUSES if lost[c] > 0.0),
        target_area_m2=total,
        n_samples=len(weights),
        points=np.concatenate(pts_all),
        normals=normals,
        weights=weights,
        reachable=reachable,
        tool_radius_m=r,
        tilt_p95_deg=float(np.quantile(tilt, 0.95)),
    )
