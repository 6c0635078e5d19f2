"""Robot placement: the base pose and the grid search that puts every target within reach."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from robot.arm import IIWA14, TOOL, ToolSpec
from robot.errors import RobotError
from workpieces import SurfaceSample, WorkpieceLike

__all__ = [
    "BASE_CLEARANCE_M",
    "D_MAX_M",
    "D_MIN_M",
    "PAD_CENTRE_INSET",
    "PEDESTAL_Z_MAX_M",
    "TABLE_MARGIN_M",
    "BasePose",
    "arm_clearance",
    "as_base_pose",
    "candidate_layouts",
    "choose_base_pose",
    "footprint",
    "pad_centre_samples",
    "target_samples",
    "wrist_offset_m",
]

# The table reaches this far beyond the workpiece's footprint; the robot stands in front of it.
TABLE_MARGIN_M = 0.05
BASE_CLEARANCE_M = 0.16  # base axis to the table edge: base radius 0.11 m + 5 cm
#: Base heights searched (metres, world z of the mounting flange; the table top is z = 0):
#: a base at or below table height first; the IK-checked `candidate_layouts` also a pedestal
#: up to PEDESTAL_Z_MAX_M (a small part whose region faces every way, e.g. the test object's
#: dome, may be reached best from above).
BASE_Z_RANGE_M = (-0.45, 0.2)
PEDESTAL_Z_MAX_M = 0.45
#: The pad centre keeps this fraction of the pad radius from the region's rim: the raster's
#: tool-centre inset r (1 - overlap) at the default overlap 0.2 (`planning.raster`). Poses
#: nearer the rim are never planned, so the placement need not reach them (on the test
#: object's dome the rim normals tilt 70°, the pad centres at most ~50°).
PAD_CENTRE_INSET = 0.8
# Shoulder–wrist distance limits of the iiwa: stretched (420 + 400 mm) and folded at the
# A4 limit of 120° (law of cosines with the 60° interior angle).
D_MAX_M = IIWA14.d_shoulder_elbow_m + IIWA14.d_elbow_wrist_m
D_MIN_M = math.sqrt(
    IIWA14.d_shoulder_elbow_m**2
    + IIWA14.d_elbow_wrist_m**2
    - 2
    * IIWA14.d_shoulder_elbow_m
    * IIWA14.d_elbow_wrist_m
    * math.cos(math.pi - IIWA14.joint_range_rad[3])
)


def wrist_offset_m(tool: ToolSpec = TOOL) -> float:
    """Distance from the pad face centre back along the tool axis to the wrist centre (A6)."""
    return tool.length_m + IIWA14.d_wrist_flange_m


@dataclass(frozen=True)
class BasePose:
    """Robot mounting pose in the world frame; optional linear track along world x.

    ``xyz`` is the base mounting flange (metres); ``yaw_rad`` turns the base about z;
    ``track_m`` = (x_min, x_max) of the carriage's travel, or None for a fixed base.
    """

    xyz: tuple[float, float, float]
    yaw_rad: float = 0.0
    track_m: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if len(self.xyz) != 3 or not all(math.isfinite(v) for v in self.xyz):
            raise RobotError(f"base_pose.xyz must be 3 finite numbers in metres; got {self.xyz!r}")
        if not math.isfinite(self.yaw_rad):
            raise RobotError(f"base_pose.yaw_rad must be finite; got {self.yaw_rad!r}")
        if self.track_m is not None:
            lo, hi = self.track_m
            if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
                raise RobotError(
                    f"base_pose.track_m must be (x_min, x_max) with x_max > x_min; got {self.track_m!r}"
                )


def _target_sample(
    workpiece: WorkpieceLike, targets: Sequence[str] | None, spacing_m: float, seed: int
) -> tuple[SurfaceSample, np.ndarray, tuple[str, ...]]:
    """The workpiece's surface sample, which of its samples lie on the targets (default: all)
    and the targets' names; a clear error when none does."""
    names = tuple(workpiece.targets if targets is None else targets)
    s = workpiece.sample_surface(spacing_m, seed=seed)
    mask = np.zeros(len(s.points), dtype=bool)
    for t in names:
        mask |= s.mask(t)
    if not mask.any():
        raise RobotError(
            f"workpiece {workpiece.name!r} has no surface samples in its targets {names}"
        )
    return s, mask, names


def target_samples(
    workpiece: WorkpieceLike,
    *,
    targets: Sequence[str] | None = None,
    spacing_m: float = 0.02,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Surface samples (points, normals) of the target regions (default: all) of ``workpiece``."""
    s, mask, _ = _target_sample(workpiece, targets, spacing_m, seed)
    return np.asarray(s.points, dtype=float)[mask], np.asarray(s.normals, dtype=float)[mask]


def pad_centre_samples(
    workpiece: WorkpieceLike,
    *,
    targets: Sequence[str] | None = None,
    inset_m: float,
    spacing_m: float = 0.02,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Surface samples (points, normals) of the targets where the pad centre can be: at
    least ``inset_m`` from every sample outside the targets (the region's rim, measured in
    3D). A region with nothing outside it, or too narrow to keep any sample, keeps all."""
    s, mask, names = _target_sample(workpiece, targets, spacing_m, seed)
    pts = np.asarray(s.points, dtype=float)
    nrm = np.asarray(s.normals, dtype=float)
    keep = mask.copy()
    # The rim from samples outside the targets at half the inset apart (the placement
    # samples themselves may be sparser than the inset).
    fine = workpiece.sample_surface(min(spacing_m, 0.5 * inset_m), seed=seed) if inset_m > 0 else s
    outside = np.ones(len(fine.points), dtype=bool)
    for t in names:
        outside &= ~np.asarray(fine.mask(t), dtype=bool)
    if outside.any() and inset_m > 0:
        ref = np.asarray(fine.points, dtype=float)[outside]
        dist, _ = cKDTree(ref).query(pts[mask], distance_upper_bound=inset_m)
        inner = np.zeros(len(pts), dtype=bool)
        inner[np.flatnonzero(mask)] = ~np.isfinite(dist)  # no outside sample within inset_m
        if inner.any():
            keep = inner
    return pts[keep], nrm[keep]


def footprint(workpiece: WorkpieceLike) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) corners (3,) of the workpiece mesh's bounding box, metres, world frame."""
    v = np.asarray(workpiece.mesh()[0], dtype=float)
    return v.min(axis=0), v.max(axis=0)


def _distances(wrist: np.ndarray, shoulder: np.ndarray, track: bool) -> np.ndarray:
    """Shoulder-wrist distance of each wrist point (on a track along x: in the y-z plane)."""
    d = wrist - shoulder
    if track:
        d = d[:, 1:]
    return np.linalg.norm(d, axis=1)


def _reach_margin(wrist: np.ndarray, shoulder: np.ndarray, track: bool) -> float:
    dist = _distances(wrist, shoulder, track)
    return float(np.min(np.minimum(dist - D_MIN_M, D_MAX_M - dist)))


def choose_base_pose(
    workpiece: WorkpieceLike,
    *,
    tool: ToolSpec = TOOL,
    target: str | None = None,
    min_margin_m: float = 0.04,
) -> BasePose:
    """Place the robot in front of the workpiece (−y side) so every target is reachable.

    The wrist centre for a pad pose on a target point p with normal n is p + n·(tool length +
    126 mm) (``tool``: the tool on the flange); it must lie in the shell D_MIN..D_MAX around the
    shoulder (every sample of the targets, the rim included: a conservative test). The base
    height and distance are searched on a grid for the largest worst-case margin. When a fixed base cannot keep ``min_margin_m`` (the 1.6 m box), the arm goes on a
    linear track along x: a standard sanding-cell layout, where the carriage follows the part
    and only (y, z) must be in reach (when neither does, `robot.cell.build_cell` checks the
    `candidate_layouts` with the arm's inverse kinematics, on only the points the pad centre
    can be on). When no layout reaches all targets (the test object's
    dome: its rim normals are nearly horizontal and point every way), ``target`` (default:
    the workpiece's default target) decides the placement. A placement that cannot reach it
    either is a RobotError saying how far each target is out of reach and what to change.
    """
    target = workpiece.default_target if target is None else target
    if target not in workpiece.targets:
        raise RobotError(
            f"unknown target region {target!r} of workpiece {workpiece.name!r}; "
            f"known targets: {', '.join(workpiece.targets)}"
        )
    try:
        return _place(workpiece, tuple(workpiece.targets), tool, min_margin_m)
    except RobotError:
        if len(workpiece.targets) == 1:
            raise
        return _place(workpiece, (target,), tool, min_margin_m)


def _elbow_up(
    wrist: np.ndarray, shoulder: np.ndarray, track: bool
) -> tuple[np.ndarray, np.ndarray]:
    """(shoulders, elbows) (K, 3) of the arm reaching each wrist point with its elbow up: the
    elbow in the vertical plane through shoulder and wrist, above their line (the posture the
    IK's pull toward the home posture keeps; on a track the carriage follows the wrist's x)."""
    s = np.repeat(shoulder[None, :], len(wrist), axis=0)
    if track:
        s[:, 0] = wrist[:, 0]
    d = wrist - s
    dist = np.linalg.norm(d, axis=1)
    u = d / dist[:, None]
    v = np.array([0.0, 0.0, 1.0]) - u[:, 2:3] * u
    vn = np.linalg.norm(v, axis=1)
    v = np.where(vn[:, None] > 1e-9, v / np.maximum(vn, 1e-9)[:, None], np.array([1.0, 0.0, 0.0]))
    a, b = IIWA14.d_shoulder_elbow_m, IIWA14.d_elbow_wrist_m
    cos_a = np.clip((a * a + dist * dist - b * b) / (2.0 * a * dist), -1.0, 1.0)
    elbow = s + a * (cos_a[:, None] * u + np.sqrt(1.0 - cos_a * cos_a)[:, None] * v)
    return s, elbow


def arm_clearance(
    wrist: np.ndarray, shoulder: np.ndarray, track: bool, surface: cKDTree, n_steps: int = 24
) -> float:
    """Smallest gap (metres, negative: overlap) between the workpiece's surface samples
    (``surface``, a tree of points) and the elbow-up upper arm and forearm (`_elbow_up`)
    reaching the ``wrist`` points: segments of the link radius (links 3 and 4), each ending
    one radius short of the elbow, the forearm also one short of the wrist (as the cell's
    capsules do)."""
    s, e = _elbow_up(wrist, shoulder, track)
    gaps = []
    for start, end, r, skip in (
        (s, e, IIWA14.link_radius_m[3], 0.0),
        (wrist, e, IIWA14.link_radius_m[4], IIWA14.link_radius_m[4]),
    ):
        length = np.linalg.norm(end - start, axis=1)[:, None]
        t = skip + np.linspace(0.0, 1.0, n_steps)[None, :] * np.maximum(length - r - skip, 0.0)
        pts = start[:, None, :] + (t / length)[:, :, None] * (end - start)[:, None, :]
        dist, _ = surface.query(pts.reshape(-1, 3))
        gaps.append(float(dist.min()) - r)
    return min(gaps)


def _best_layout(
    wrist: np.ndarray,
    edge_y: float,
    track: bool,
    z_range: tuple[float, float] = BASE_Z_RANGE_M,
    *,
    surface: cKDTree | None = None,
    min_margin_m: float = 0.0,
) -> tuple[float, np.ndarray, float]:
    """(worst-case reach margin, shoulder position, base z) of the best base on the search grid.

    Without ``surface``: the largest reach margin. With it (the workpiece's surface samples):
    of the bases keeping ``min_margin_m``, the one whose smaller margin, the reach's or the
    elbow-up arm's clearance from the surface (`arm_clearance`), is largest: both are how
    far the arm may stray before it fails (stretched out, or touching the part; the box's
    front-top edge under the upper arm on the far row).
    """
    grid: list[tuple[float, np.ndarray, float]] = []
    x = float(0.5 * (wrist[:, 0].min() + wrist[:, 0].max()))
    for dy in np.arange(BASE_CLEARANCE_M, 0.9, 0.025):
        for z in np.arange(z_range[0], z_range[1] + 1e-4, 0.025):
            s = np.array([x, edge_y - dy, z + IIWA14.d_base_shoulder_m])
            grid.append((_reach_margin(wrist, s, track), s, float(z)))
    best = max(grid, key=lambda g: g[0])
    if surface is None or best[0] < min_margin_m:
        return best
    thin = wrist[:: max(1, len(wrist) // 400)]  # the clearance on at most ~800 wrist points
    # Largest reach first; a base whose reach margin is below the best smaller margin so far
    # cannot beat it (its score is at most its reach margin), so the search stops there.
    chosen, score = best, -math.inf
    for g in sorted((g for g in grid if g[0] >= min_margin_m), key=lambda g: -g[0]):
        if g[0] <= score:
            break
        m = min(g[0], arm_clearance(thin, g[1], track, surface))
        if m > score:
            chosen, score = g, m
    return chosen


def _place(
    workpiece: WorkpieceLike, targets: tuple[str, ...], tool: ToolSpec, min_margin_m: float
) -> BasePose:
    # The reach on the points the pad centre can be on (the raster keeps it `PAD_CENTRE_INSET`
    # pad radii inside the region): the rim beyond them is never planned.
    pts, nrm = pad_centre_samples(
        workpiece, targets=targets, inset_m=PAD_CENTRE_INSET * tool.pad_radius_m
    )
    wrist = pts + nrm * wrist_offset_m(tool)
    surface = cKDTree(np.asarray(workpiece.sample_surface(0.01, seed=0).points, dtype=float))
    lo, _ = footprint(workpiece)
    edge_y = lo[1] - TABLE_MARGIN_M
    for track in (False, True):
        margin, s, z = _best_layout(
            wrist, edge_y, track, surface=surface, min_margin_m=min_margin_m
        )
        if margin >= min_margin_m:
            track_m = None
            if track:
                all_pts, all_nrm = target_samples(workpiece, targets=targets)
                wx = (all_pts + all_nrm * wrist_offset_m(tool))[:, 0]
                track_m = (float(wx.min() - 0.1), float(wx.max() + 0.1))
            return BasePose(xyz=(float(s[0]), float(s[1]), z), yaw_rad=math.pi / 2, track_m=track_m)
    raise RobotError(_placement_failure(workpiece, targets, tool, s, min_margin_m))


def candidate_layouts(
    workpiece: WorkpieceLike, target: str, tool: ToolSpec, *, step_m: float = 0.05
) -> list[BasePose]:
    """Fixed-base layouts (a base at table height or on a pedestal up to `PEDESTAL_Z_MAX_M`)
    whose shoulder has every pad centre of ``target`` within the D_MIN..D_MAX shell, on a
    grid of ``step_m``, best shell margin first.

    The shell is necessary, not sufficient, for reach: a pose whose tool axis points away
    from the robot with the wrist close below the shoulder needs A2 beyond its limit. The
    cell checks these candidates with the arm's inverse kinematics (`robot.cell.build_cell`)
    when `choose_base_pose` finds none by the shell alone (the test object's dome).
    """
    pts, nrm = pad_centre_samples(
        workpiece, targets=(target,), inset_m=PAD_CENTRE_INSET * tool.pad_radius_m
    )
    wrist = pts + nrm * wrist_offset_m(tool)
    lo, _ = footprint(workpiece)
    edge_y = lo[1] - TABLE_MARGIN_M
    x = float(0.5 * (wrist[:, 0].min() + wrist[:, 0].max()))
    found: list[tuple[float, BasePose]] = []
    for dy in np.arange(BASE_CLEARANCE_M, 0.9, step_m):
        for z in np.arange(BASE_Z_RANGE_M[0], PEDESTAL_Z_MAX_M + 1e-4, step_m):
            s = np.array([x, edge_y - dy, z + IIWA14.d_base_shoulder_m])
            m = _reach_margin(wrist, s, False)
            if m >= 0.0:
                found.append(
                    (m, BasePose(xyz=(x, float(edge_y - dy), float(z)), yaw_rad=math.pi / 2))
                )
    found.sort(key=lambda c: -c[0])
    return [b for _, b in found]


def _placement_failure(
    workpiece: WorkpieceLike,
    targets: tuple[str, ...],
    tool: ToolSpec,
    shoulder: np.ndarray,
    min_margin_m: float,
) -> str:
    """What is out of reach (per target, how far) at the best track layout, and what to change."""
    parts = []
    for t in targets:
        pts, nrm = target_samples(workpiece, targets=(t,))
        dist = _distances(pts + nrm * wrist_offset_m(tool), shoulder, True)
        far, near = float(dist.max() - D_MAX_M), float(D_MIN_M - dist.min())
        if far > -min_margin_m and far >= near:
            parts.append(
                f"{t!r} reaches {far + min_margin_m:.3f} m beyond the arm's "
                f"{D_MAX_M - min_margin_m:.2f} m working reach"
            )
        elif near > -min_margin_m:
            parts.append(
                f"{t!r} comes {near + min_margin_m:.3f} m too close to the shoulder "
                f"(the folded arm needs {D_MIN_M + min_margin_m:.2f} m)"
            )
        else:
            parts.append(f"{t!r} is in reach on its own")
    others = [t for t in workpiece.targets if t not in targets]
    region_hint = (
        f"choose another target region ({', '.join(others)})"
        if others
        else "choose a smaller region"
    )
    return (
        f"no robot placement reaches every point of {', '.join(map(repr, targets))} on "
        f"{workpiece.name!r} with the {tool.name} tool and {min_margin_m} m margin, on a fixed "
        f"base or on a linear track along x: at the best layout (shoulder at "
        f"{np.round(shoulder, 3).tolist()}) {'; '.join(parts)}. To change: {region_hint}, "
        "move or turn the workpiece so the region lies nearer its front edge (−y, where the "
        "robot stands) and faces the robot, or pass base_pose explicitly (a BasePose with "
        "track_m for a linear track)"
    )


def as_base_pose(base_pose: BasePose | Sequence[float]) -> BasePose:
    """``base_pose`` as a :class:`BasePose`; a bare (x, y, z) faces the table (yaw π/2)."""
    if isinstance(base_pose, BasePose):
        return base_pose
    try:
        v = [float(x) for x in base_pose]
    except (TypeError, ValueError) as exc:
        raise RobotError(
            f"base_pose must be a BasePose or (x, y, z[, yaw_rad]); got {base_pose!r}"
        ) from exc
    if len(v) not in (3, 4):
        raise RobotError(
            f"base_pose must be a BasePose or (x, y, z[, yaw_rad]); got {len(v)} numbers"
        )
    return BasePose(xyz=(v[0], v[1], v[2]), yaw_rad=v[3] if len(v) == 4 else math.pi / 2)
