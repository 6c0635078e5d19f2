"""The whole programming task of the paper on one workpiece, without a person in the loop.

segmentation (Algorithm 1) -> Poisson surface -> crop -> raster path -> MuJoCo validation,
all through `TaskModel`. With a built-in workpiece the participant is simulated from the ground
truth: contact points are placed in the target region as a person would (or demonstrated by
hand-guiding the simulated robot), and the crop removes what lies outside the target, as a
participant marking the area not to process would. With a user's point cloud the contact
points come from a file and the crop from an optional box.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

import planning
import robot
import segmentation
import workpieces
from interfaces.task import CropEdit, TaskConfig, TaskError, TaskModel

__all__ = [
    "COVERAGE_GOAL",
    "PipelineResult",
    "PipelineSummary",
    "check_out_dir",
    "coverage_note",
    "demonstration_strokes",
    "failed_checks",
    "iou",
    "missed_target_contact",
    "pad_fits",
    "run_pipeline",
    "simulated_corrections",
    "simulated_crop",
]

#: a Poisson vertex counts as "on the target" within this distance of the true surface (m);
#: the reconstruction deviates from the data by about the sensor noise.
CROP_TOLERANCE_M = 0.01
#: Spacing of the target samples the simulated crop measures against (metres).
CROP_SAMPLE_M = 0.004

#: the simulated participant taps the target again while the highlighted inliers leave out more
#: than this share of the target's scan points (a good model leaves out ~1-3 %: the noise)
MISSED_TARGET_FRACTION = 0.05
#: ... at most this many times (slope seed 8 needed 5: a poly3 bent through the stray contact
#: and the first taps left 11-26 % out until the fifth tap)
MAX_CONTACT_CORRECTIONS = 6
#: the tap goes to the middle of the largest left-out patch: the left-out target point with
#: the most left-out neighbours within this radius (metres)
MISSED_PATCH_RADIUS_M = 0.015

#: The coverage the task aims at (issue 7): below it the summary says why (`coverage_note`).
COVERAGE_GOAL = 0.95
#: A share of the region smaller than this is not worth a clause of the note.
NOTE_MIN_SHARE = 0.005

#: what the pipeline works on: a built-in workpiece or a user's labelled cloud
AnyWorkpiece = workpieces.Workpiece | workpieces.UserWorkpiece


def failed_checks(report: robot.ValidationReport) -> tuple[str, ...]:
    """Names of the validation checks that failed (`robot.CHECKS` keys, in that order)."""
    return tuple(report.failed_checks)


def _measure(value: float | None) -> float | None:
    """A figure as a float, or None when it does not apply (NaN, inf, missing)."""
    if value is None or not math.isfinite(float(value)):
        return None
    return float(value)


@dataclass(frozen=True)
class PipelineSummary:
    """The figures of one pipeline run; `to_dict` is what result.json holds.

    A measure that does not apply to the run is None and left out of `to_dict` and `line`
    (no IoU without ground truth, no demonstration time for sampled contacts).
    """

    points: int
    """Object points segmented (N)."""
    tool: str
    """Name of the finishing tool (`workpieces.TOOLS`)."""
    contact_source: str
    """Where the contact points came from: "sampled", "demonstration" or "file"."""
    contact_points: int
    model: str | None
    """Name of the fitted primitive (None when none fits)."""
    score: float
    """Score of eq. (1) of the accepted model."""
    surface_area_m2: float
    """Area of the edited (cropped) surface."""
    path_length_m: float
    coverage: float | None
    """Share of the target the pad covered in simulation."""
    off_target_area_m2: float | None
    force_mean_n: float | None
    reachable: bool
    collision: bool
    excluded_contact: bool
    ok: bool
    """The validation passed (`robot.ValidationReport.ok`)."""
    failed_checks: tuple[str, ...]
    """Names of the failed validation checks (`failed_checks`); empty when ok."""
    sim_time_s: float
    wall_time_s: float
    validation: dict[str, Any] = field(repr=False)
    """The full validation report (`robot.ValidationReport.to_dict()`)."""
    workpiece: str | None = None
    region: str | None = None
    sensor: str | None = None
    cloud: str | None = None
    units: str | None = None
    """Unit the cloud file was read in ("m", "cm", "mm"); None for a built-in workpiece."""
    iou: float | None = None
    """IoU of the object inliers with the true target (needs ground truth or labels)."""
    iou_smooth_surface: float | None = None
    """IoU with the whole smooth surface the target lies on (when that is larger)."""
    iou_after_crop: float | None = None
    contact_corrections: int | None = None
    """Contacts the simulated participant added where the inliers left the target out
    (`missed_target_contact`); None for contacts from a file."""
    demonstration_sim_time_s: float | None = None
    image: str | None = None
    """Path of cell.png when rendered."""
    planned_feed_m_s: float | None = None
    """In-contact feed the path plans where it is below the requested one (tight curvature,
    `planning.curvature_feed`); None when the path runs at the requested feed."""
    feed_note: str | None = None
    """Where and why the planned feed is lower (`ToolPath.feed_note`)."""
    reachable_fraction: float | None = None
    """Share of the planned region (the edited surface) that footprints of all pad centres
    the planner allows would touch (`planning.pad_reach`): what any path could cover."""
    planned_fraction: float | None = None
    """Share of the planned region the planned path's footprint touches (same samples)."""
    planned_coverage: float | None = None
    """Share of the target the planned path's footprint touches, measured as the validator
    measures `coverage` (`robot.validation.executed_coverage` of the planned contact poses on
    the cell's samples); None without a cell. `coverage` below it was lost in execution."""
    unreachable: dict[str, float] | None = None
    """The rest of the planned region by cause (`planning.CAUSES`: share of its area)."""
    coverage_note: str | None = None
    """Why the coverage is below `COVERAGE_GOAL`, in the user's terms (`coverage_note`);
    None when the goal is met."""

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict for result.json; measures that do not apply are left out."""
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if value is None:
                continue
            out[name] = list(value) if isinstance(value, tuple) else value
        return out

    def line(self) -> str:
        """The one-line summary the commands print; measures that do not apply are left out."""
        parts = [f"model {self.model or 'none'}"]
        if self.iou is not None:
            more = [
                f"{what} {value:.3f}"
                for what, value in (
                    ("smooth surface", self.iou_smooth_surface),
                    ("after the crop", self.iou_after_crop),
                )
                if value is not None
            ]
            parts.append(f"IoU {self.iou:.3f}" + (f" ({', '.join(more)})" if more else ""))
        parts.append(f"path {self.path_length_m:.2f} m")
        if self.planned_feed_m_s is not None:
            parts.append(f"planned feed {self.planned_feed_m_s:.3f} m/s (curvature)")
        if self.coverage is not None:
            parts.append(f"coverage {self.coverage:.3f}")
        if self.off_target_area_m2 is not None:
            parts.append(f"off-target {self.off_target_area_m2:.4f} m²")
        if self.force_mean_n is not None:
            parts.append(f"force {self.force_mean_n:.1f} N")
        if self.reachable_fraction is not None:
            parts.append(f"in reach {self.reachable_fraction:.3f}")
        if self.planned_fraction is not None:
            parts.append(f"planned {self.planned_fraction:.3f}")
        parts.append(f"reachable {self.reachable}")
        parts.append(
            "validation ok" if self.ok else "validation FAILED: " + ", ".join(self.failed_checks)
        )
        parts.append(f"sim {self.sim_time_s:.1f} s in {self.wall_time_s:.1f} s wall")
        return "  ".join(parts)


def _cause_text(cause: str, share: float, room: planning.PadRoom) -> str:
    """One clause of the note: a cause of unreachable area in the user's terms."""
    mm = 1000.0
    pct = f"{share * 100:.0f} %" if share >= 0.01 else f"{share * 100:.1f} %"
    inset = max(0.0, room.tool_radius_m - 1.5 * room.overrun_m) * mm
    texts = {
        "narrow": "in pieces too small or too narrow for the pad",
        "rim": f"at the rim, where the pad's centre keeps {inset:.0f} mm in (the edge rule)",
        "holes": "around excluded areas inside it, which the pad keeps out of",
        "keep_out": (
            f"beside an excluded area or something standing proud, which the pad keeps "
            f"{room.keep_out_margin_m * mm:.0f} mm from"
        ),
        "wall": (
            f"beside a neighbouring part or wall, which the pad keeps "
            f"{room.wall_clearance_m * mm:.0f} mm from"
        ),
        "stack": (
            f"where the tool body above the pad (sander, force sensor, flange) would come "
            f"within {room.stack_clearance_m * mm:.0f} mm of the neighbouring part beside it"
        ),
    }
    return f"{pct} {texts[cause]}"


def coverage_note(
    coverage: float | None,
    reach: planning.Reach | None,
    planned: float | None,
    room: planning.PadRoom | None,
    *,
    region: str,
    tool: str,
    planned_coverage: float | None = None,
    goal: float = COVERAGE_GOAL,
) -> str | None:
    """Why ``coverage`` (the validator's, on the target) is below ``goal``, from what the
    run measured: the share of the planned region (the edited scan) out of the pad's reach
    in this cell, by cause (``reach``, `planning.pad_reach` over ``room``), the share of it
    the planned path covers (``planned``), the share of the target it covers
    (``planned_coverage``, measured as ``coverage`` is) and so what was lost in execution.
    None when the goal is met or there is no coverage."""
    if not 0.0 < goal <= 1.0:
        raise TaskError(f"the coverage goal must be a share in (0, 1]; got {goal!r}")
    if coverage is None or coverage >= goal:
        return None
    spec = workpieces.get_tool(tool)
    pad = f"Ø{spec.pad_diameter_m * 1000:.0f} mm {spec.description}"
    parts = [f"coverage {coverage:.2f} (the goal is {goal:.2f})"]
    if reach is not None and room is not None:
        out = 1.0 - reach.reachable_fraction
        if out >= NOTE_MIN_SHARE:
            why = [_cause_text(c, s, room) for c, s in reach.lost if s >= NOTE_MIN_SHARE]
            parts.append(
                f"{out * 100:.0f} % of {region} is out of the {pad}'s reach in this cell"
                + (f" ({'; '.join(why)})" if why else "")
            )
        else:
            parts.append(f"all of {region} is within the {pad}'s reach")
    if planned is not None:
        text = f"the planned path covers {planned:.2f} of it"
        if reach is not None and planned < reach.reachable_fraction - 0.01:
            text += f" (of {reach.reachable_fraction:.2f} in reach)"
        if planned_coverage is not None:
            text += f" and {planned_coverage:.2f} of the target"
        parts.append(text)
    if planned_coverage is not None and coverage < planned_coverage - 0.01:
        text = f"the run sanded {planned_coverage - coverage:.2f} of the target less than planned"
        if reach is not None and reach.tilt_p95_deg > FLAT_TILT_DEG:
            text += " (the pressed pad touches less of a curved surface than its disc)"
        parts.append(text)
    return "; ".join(parts)


#: A region is curved for the note when its surface tilts more than this from its plane
#: (degrees, 95th percentile; `planning.Reach.tilt_p95_deg`): the flat top 0-2, the dome 60.
FLAT_TILT_DEG = 5.0


@dataclass(frozen=True)
class PipelineResult:
    """What `run_pipeline` produced: the summary, the task model and the contacts used."""

    summary: PipelineSummary
    task: TaskModel = field(repr=False)
    contacts: NDArray[np.float64] = field(repr=False)


def check_out_dir(out_dir: str | os.PathLike[str]) -> Path:
    """Make sure ``out_dir`` is (or can be made) a writable folder; returns it as a Path.

    Called before any work, so a wrong ``--out`` fails in a second, not after the simulation.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise TaskError(f"output folder {str(out)!r} is an existing file; give a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as err:
        raise TaskError(
            f"output folder {str(out)!r} cannot be written: {err.strerror or err}"
        ) from None
    return out


def iou(mask: NDArray[np.bool_], truth: NDArray[np.bool_]) -> float:
    """Intersection over union of two boolean masks (0 when both are empty)."""
    union = int(np.count_nonzero(mask | truth))
    return float(np.count_nonzero(mask & truth) / union) if union else 0.0


def missed_target_contact(
    points: NDArray[np.float64],
    truth: NDArray[np.bool_],
    inliers: NDArray[np.bool_],
    *,
    max_missed: float = MISSED_TARGET_FRACTION,
    radius_m: float = MISSED_PATCH_RADIUS_M,
) -> NDArray[np.float64] | None:
    """Where a participant taps when the highlighted inliers leave part of the target out.

    ``points`` (N, 3) the scan, ``truth`` (N,) which of them are on the target (what the
    participant means to sand, the area they see), ``inliers`` (N,) the segmentation's object
    inliers. Returns the scan point in the middle of the largest left-out patch (the left-out
    target point with the most left-out target points within ``radius_m``), or None while at
    most ``max_missed`` of the target's points are left out. With 8 contacts one placed just
    beyond the region (as a person does) is worth 1/8 in eq. 1: a sphere or a bent polynomial
    through all 8 outscores the true plane through 7 and leaves 4-20 % of the target out
    (test object, rgbd, seeds over 20); the participant sees the gap and taps it.
    """
    if not 0.0 <= max_missed < 1.0:
        raise TaskError(f"max_missed must be a share in [0, 1); got {max_missed!r}")
    if not (math.isfinite(radius_m) and radius_m > 0.0):
        raise TaskError(f"radius_m must be a finite length > 0 metres; got {radius_m!r}")
    pts = np.asarray(points, dtype=float)
    truth, inliers = np.asarray(truth, dtype=bool), np.asarray(inliers, dtype=bool)
    if truth.shape != (len(pts),) or inliers.shape != (len(pts),):
        raise TaskError(
            f"truth and inliers must be bool masks of the {len(pts)} points; got shapes "
            f"{truth.shape} and {inliers.shape}"
        )
    n_target = int(truth.sum())
    missed = pts[truth & ~inliers]
    if n_target == 0 or len(missed) <= max_missed * n_target:
        return None
    counts = cKDTree(missed).query_ball_point(missed, radius_m, return_length=True)
    return missed[int(np.argmax(counts))]


def simulated_corrections(
    task: TaskModel, truth: NDArray[np.bool_], *, max_taps: int = MAX_CONTACT_CORRECTIONS
) -> NDArray[np.float64]:
    """The participant's corrections after the first segmentation: while the inliers leave
    part of the target out (`missed_target_contact` on the task's object points, ``truth``
    marking the target's), tap the middle of the gap (one more contact point, the configured
    iterations run again), at most ``max_taps`` times; then undo the taps after the state that
    left the least of the target out (a tap can make a worse model win: freeform seed 5 went
    from 7 % to 30 % of the target's points left out). Returns the taps kept (M, 3), M >= 0."""

    def left_out() -> float:
        inliers = task.segmentation.object_inliers
        return float(np.count_nonzero(truth & ~inliers)) / max(int(truth.sum()), 1)

    taps: list[NDArray[np.float64]] = []
    shares = [left_out()]
    while len(taps) < max_taps:
        tap = missed_target_contact(task.object_points, truth, task.segmentation.object_inliers)
        if tap is None:
            break
        task.add_contact_points(tap[None, :])
        taps.append(tap)
        shares.append(left_out())
    best = int(np.argmin(shares))
    while len(taps) > best:
        task.undo_contact_points()  # the iterations run again on the contacts before the tap
        taps.pop()
    return np.asarray(taps, dtype=float).reshape(-1, 3)


def simulated_crop(task: TaskModel, wp: AnyWorkpiece, target: str) -> CropEdit | None:
    """The edit a participant makes: remove every surface vertex that is not on the target.

    "On" is within CROP_TOLERANCE_M of the true surface, or within tau when larger, with its
    closest surface point on the target; and at most CROP_TOLERANCE_M beside the target
    (across the normal of its nearest dense target sample, one every CROP_SAMPLE_M). A
    vertex right over the target (at most CROP_SAMPLE_M beside it, up to tau below its
    tangent plane, not above it) counts too, unless it is that close to an excluded region. The surface of a
    noisy scan (an HMD map, 1 cm noise) waves and curls by about tau: a participant keeps it
    where it lies over the target, also where it rounds down at the rim (its closest surface
    point there is the side face), and cuts what balloons out beyond the rim (within tau of
    the rim's edge, but beside the top, not over it)."""
    vertices = np.asarray(task.surface.vertices, dtype=float)
    tol = max(CROP_TOLERANCE_M, task.config.tau)
    samples = wp.sample_surface(CROP_SAMPLE_M, seed=0)
    on = np.asarray(samples.mask(target), dtype=bool)
    pts, nrm = np.asarray(samples.points)[on], np.asarray(samples.normals)[on]
    _, j = cKDTree(pts).query(vertices)
    offset = vertices - pts[j]
    along = np.einsum("ij,ij->i", offset, nrm[j])
    beside = np.linalg.norm(offset - along[:, None] * nrm[j], axis=1)
    labels = np.asarray(wp.labels(vertices, target, tol_m=tol))
    # "right over" the target means at most on its tangent plane: the rim rounding down is
    # kept, a neighbouring part's wall rising beside the target is not (keeping the foot of the
    # test object's ramp wall brought the sander into the ramp: the wall then counted as the
    # region's own surface, neither an obstacle nor a part to clear).
    over = (beside <= CROP_SAMPLE_M) & (along >= -tol) & (along <= 0.0) & (labels != "excluded")
    smooth = wp.smooth_surface(target)
    if smooth != target:
        # A target drawn on a larger smooth surface (the chair's seat_area on the seat) ends at
        # a line, not a rim: beyond it the surface goes on, plainly not the target, and a user
        # crops there. The allowance is for the surface rounding down where the target's own
        # surface ends; kept beyond the line it was 4 mm of off-target sanding all round.
        over &= ~np.asarray(wp.region_mask(vertices, smooth, tol_m=tol), dtype=bool)
    keep = ((labels == "target") & (beside <= CROP_TOLERANCE_M)) | over
    remove = np.flatnonzero(~keep)
    if len(remove) == 0:
        return None
    return CropEdit(vertices=remove)


PAD_FIT_MARGIN_M = 0.005
"""Beyond the pad's rim, how far the rest of the workpiece must stay out of a stroke's pad."""
PAD_FIT_CLEARANCE_M = 0.003
"""How far below the pad's face (the tangent plane at a waypoint) the rest must stay."""
STROKE_SAMPLE_M = 0.005
"""Spacing of the surface samples strokes are laid through and pads are checked against."""
STROKE_EDGE_FRACTION = 0.1
"""How far in from either side of the fitting area (a fraction of its width) the outer sweeps
run."""
_PAD_FIT_HEIGHT_M = 0.05  # above the face, parts within this height still meet the tool


def pad_fits(
    wp: AnyWorkpiece,
    target: str,
    points: NDArray[np.float64],
    normals: NDArray[np.float64],
    pad_radius_m: float,
    *,
    seed: int = 0,
) -> NDArray[np.bool_]:
    """Whether a flat pad laid on the surface at each point (tangent there) touches only the
    target: no surface of another region lies in its footprint (pad radius +
    `PAD_FIT_MARGIN_M`) higher than `PAD_FIT_CLEARANCE_M` below its face.

    A person sweeping a Ø50 mm pad over a Ø11 cm dome keeps off its steep rim, where the
    tilted pad would meet the slab or the neighbouring part instead of the dome.
    """
    from scipy.spatial import cKDTree

    if not (math.isfinite(pad_radius_m) and pad_radius_m >= 0.0):
        raise TaskError(f"pad_radius_m must be a finite length >= 0 metres; got {pad_radius_m!r}")
    sample = wp.sample_surface(STROKE_SAMPLE_M, seed=seed)
    others = sample.points[~sample.mask(target)]
    fits = np.ones(len(points), dtype=bool)
    if len(others) == 0 or len(points) == 0:
        return fits
    reach = pad_radius_m + PAD_FIT_MARGIN_M
    near = cKDTree(others).query_ball_point(points, math.hypot(reach, _PAD_FIT_HEIGHT_M))
    for i, idx in enumerate(near):
        if not idx:
            continue
        d = others[idx] - points[i]
        h = d @ normals[i]
        radial = np.linalg.norm(d - h[:, None] * normals[i], axis=1)
        fits[i] = not bool(np.any((radial < reach) & (h > -PAD_FIT_CLEARANCE_M)))
    return fits


def demonstration_strokes(
    wp: AnyWorkpiece,
    target: str,
    *,
    n_strokes: int = 3,
    seed: int = 0,
    press_force_n: float = 10.0,
    pad_radius_m: float = 0.0,
) -> list[robot.Stroke]:
    """Hand-guided strokes a person would make: parallel sweeps across the target region.

    The target's surface samples (5 mm apart) where the pad fits (`pad_fits`, for a pad of
    ``pad_radius_m``) are put in their PCA frame; ``n_strokes`` sweeps along the long axis at
    offsets spread evenly over the short axis (from `STROKE_EDGE_FRACTION` of the fitting
    area's width in from either side, with a little seeded jitter). Each sweep runs the whole
    chord of the fitting area at its offset (a person sanding an area goes from one side of it
    to the other, not over its middle alone), through the nearest samples of that band.
    (Sweeps between the 10 % and 90 % quantiles, 15-85 % across, kept the contacts of the
    Ø11 cm dome in its middle third, where a flat poly3 through them extends over the slab.)
    """
    rng = workpieces.as_rng(seed)
    sample = wp.sample_surface(STROKE_SAMPLE_M, seed=seed)
    mask = sample.mask(target)
    pts, normals = sample.points[mask], sample.normals[mask]
    if len(pts) < 10:
        raise TaskError(f"target region {target!r} has too few surface samples to demonstrate on")
    fits = pad_fits(wp, target, pts, normals, pad_radius_m, seed=seed)
    if int(fits.sum()) < 10:
        raise TaskError(
            f"a pad of radius {pad_radius_m * 1000:.0f} mm fits on only {int(fits.sum())} of "
            f"{len(pts)} surface samples of target region {target!r} (the rest of the "
            "workpiece is in its way): demonstrate with a smaller pad"
        )
    pts = pts[fits]
    center = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - center, full_matrices=False)
    uv = _rectangle_frame((pts - center) @ vt[:2].T)
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    edge = STROKE_EDGE_FRACTION
    strokes = []
    for i, frac in enumerate(np.linspace(edge, 1.0 - edge, n_strokes)):
        v = lo[1] + (hi[1] - lo[1]) * (frac + rng.normal(0, 0.02))
        band = np.abs(uv[:, 1] - v) <= STROKE_SAMPLE_M
        if band.sum() < 2:  # a gap in the fitting area: the samples nearest the offset
            band = np.abs(uv[:, 1] - v) <= np.sort(np.abs(uv[:, 1] - v))[1] + 1e-12
        u = np.linspace(uv[band, 0].min(), uv[band, 0].max(), 8)
        if i % 2:
            u = u[::-1]
        cand = np.flatnonzero(band)
        waypoints = []
        for uu in u:
            nearest = cand[np.argmin((uv[cand, 0] - uu) ** 2 + (uv[cand, 1] - v) ** 2)]
            waypoints.append(pts[nearest])
        strokes.append(robot.Stroke(np.asarray(waypoints), press_force_n=press_force_n))
    return strokes


def _rectangle_frame(uv: NDArray[np.float64]) -> NDArray[np.float64]:
    """``uv`` rotated in its plane so that its axes run along the sides of the points'
    minimum-area rectangle (`planning.min_area_rectangle`), its long axis first: a person
    sweeps parallel to the sides of the area. (The principal axes of a nearly square area turn
    with any stray sample: on the test object's 8 x 7 cm flat top a 2 cm tongue of fitting
    samples at one edge, seed 4, turned them 30 degrees; the diagonal sweeps then ran 3.6,
    11.2 and 0.8 cm, the long one held 63 % of the contacts and a line won Algorithm 1.)
    Sides within 2 % of each other: the one nearest the points' principal axis, i.e. nearest
    ``uv``'s first axis, comes first."""
    try:
        rect = planning.min_area_rectangle(uv)
    except planning.PlanningError:  # collinear points: the principal axes
        return uv
    u = rect.axes[0]
    if u[0] < 0:  # keep the sweeps' order and direction close to the principal frame's
        u = -u
    return uv @ np.array([[u[0], -u[1]], [u[1], u[0]]])


@dataclass(frozen=True)
class _Scene:
    """What the pipeline works on: the cloud, its workpiece (if known) and the ground truth."""

    points: NDArray[np.float64]
    target: str
    workpiece: AnyWorkpiece | None = None
    truth: NDArray[np.bool_] | None = None
    smooth_truth: NDArray[np.bool_] | None = None
    info: dict[str, str] = field(default_factory=dict)
    excluded: NDArray[np.bool_] | None = None
    """Which points lie on regions to spare (the participant knows the protectors): the
    planner keeps the excluded-region margin from those, a smaller one from walls."""


def _builtin_scene(wp: workpieces.Workpiece, region: str | None, sensor: str, seed: int) -> _Scene:
    target = region or wp.default_target
    if target not in wp.targets:
        raise TaskError(
            f"unknown target region {target!r} of workpiece {wp.name!r}; "
            f"known targets: {', '.join(wp.targets)}"
        )
    if sensor not in workpieces.SENSORS:
        raise TaskError(f"unknown sensor {sensor!r}; known: {', '.join(workpieces.SENSORS)}")
    scan = wp.scan(sensor, seed=seed)
    smooth = wp.smooth_surface(target)
    return _Scene(
        points=scan.points,
        target=target,
        workpiece=wp,
        truth=scan.mask(target),
        smooth_truth=scan.mask(smooth) if smooth != target else None,
        info={"workpiece": wp.name, "region": target, "sensor": sensor},
        excluded=scan.labels(target) == "excluded",
    )


def _cloud_scene(
    cloud: str | Path, labels: str | Path | None, polygon: str | Path | None, units: str
) -> _Scene:
    """A user's cloud read in ``units``, refused unless it can be a table-top workpiece."""
    if labels is not None and polygon is not None:
        raise TaskError("give one of labels (--labels) or a polygon (--polygon), not both")
    scale = segmentation.unit_scale(units)
    points = segmentation.load_point_cloud(cloud) * scale
    segmentation.check_table_top(points, units=units, what=f"the cloud {str(cloud)!r}")
    info = {"cloud": str(cloud), "units": units}
    if labels is None and polygon is None:
        return _Scene(points, "target", info=info)
    if polygon is not None:
        vertices = segmentation.load_point_cloud(polygon) * scale
        wp = workpieces.from_files(cloud, labels=workpieces.polygon_labels(points, vertices))
    else:
        wp = workpieces.from_files(cloud, labels=labels)
    if scale != 1.0:
        wp = workpieces.UserWorkpiece(wp.name, wp.points * scale, wp.point_labels, wp.normals)
    truth = wp.point_labels == "target"
    excluded = wp.point_labels == "excluded"
    return _Scene(
        wp.points, wp.default_target, workpiece=wp, truth=truth, info=info, excluded=excluded
    )


def _user_workpiece(task: TaskModel, name: str) -> workpieces.UserWorkpiece:
    """A user's unlabelled cloud with what the participant chose labelled as the target.

    The target is the object inliers that lie on the edited (cropped) surface, within tau.
    """
    on_surface = task.cropped.distance(task.object_points) <= task.config.tau
    labels = np.where(task.segmentation.object_inliers & on_surface, "target", "other")
    return workpieces.UserWorkpiece(name, task.object_points, labels)


def _planned_coverage(cell: robot.WorkCell, path: planning.ToolPath, target: str) -> float | None:
    """The planned path's coverage of ``target``, measured as the validator measures the
    executed one (its samples, `robot.validation.executed_coverage` of the contact poses)."""
    from robot.validation import executed_coverage

    samples = cell.dense_samples(VALIDATION_SAMPLE_M)
    mask = np.asarray(samples.mask(target), dtype=bool)
    if not mask.any() or not path.in_contact.any():
        return None
    cov, _ = executed_coverage(
        samples, mask, path.positions, path.in_contact, pad_radius_m=cell.tool.pad_radius_m
    )
    return float(cov)


#: The validator's sample spacing (`robot.validate`'s default), metres.
VALIDATION_SAMPLE_M = 0.005


def _build_cell(wp: AnyWorkpiece, config: TaskConfig, target: str | None = None) -> robot.WorkCell:
    """The robot cell carrying the task's tool, placed over ``target`` when not all reach."""
    return robot.build_cell(wp, seed=config.seed, tool=config.tool, target=target)


def run_pipeline(
    *,
    workpiece: str | None = None,
    region: str | None = None,
    cloud: str | Path | None = None,
    units: str = "m",
    labels: str | Path | None = None,
    polygon: str | Path | None = None,
    contacts: NDArray[np.float64] | None = None,
    demonstrate: bool = False,
    k: int = 8,
    sensor: str = "rgbd",
    iterations: int = 200,
    config: TaskConfig | None = None,
    crop_box: segmentation.Box3D | None = None,
    out_dir: str | Path | None = None,
    render: bool = True,
) -> PipelineResult:
    """Run S1-S3 end to end and (with ``out_dir``) write cell.png; returns the summary.

    Either a built-in ``workpiece`` (scanned with ``sensor``; contact points sampled as a
    person would, or ``demonstrate``-d on the robot, unless ``contacts`` are given; the crop
    keeps the ground-truth target) or a user's ``cloud`` with ``contacts`` (optionally with
    per-point ``labels`` or a ``polygon`` giving the target, which then drives the crop and the
    IoU; otherwise ``crop_box`` keeps what is inside it, and the robot cell is built from the
    cloud with the edited surface as the target).

    ``units`` ("m", "cm", "mm") is the unit of the files read (cloud, polygon); arrays passed
    in (``contacts``, ``crop_box``) are metres. A cloud that cannot be a table-top workpiece
    (1 cm to 5 m), contacts far outside the cloud, or an unwritable ``out_dir`` are refused
    before any work. Without ``config`` the workpiece's default tool is used. A failed
    validation is not an error: the summary says ``ok`` False and names the failed checks.
    """
    wall0 = time.perf_counter()
    if (workpiece is None) == (cloud is None):
        raise TaskError("give exactly one of a built-in workpiece name or a point-cloud file")
    if cloud is not None and contacts is None:
        raise TaskError("a point-cloud file needs contact points (--contacts FILE)")
    if cloud is not None and demonstrate:
        raise TaskError("--demonstrate needs a built-in workpiece; give --contacts FILE")
    if workpiece is not None and units != "m":
        raise TaskError(
            f"units apply to a point-cloud file, not to a built-in workpiece; got {units!r}"
        )
    if out_dir is not None:
        check_out_dir(out_dir)
    if workpiece is not None:
        builtin = workpieces.get(workpiece)
        config = config or TaskConfig(tool=builtin.default_tool)
        scene = _builtin_scene(builtin, region, sensor, config.seed)
    else:
        assert cloud is not None  # checked above; narrows the type for mypy
        config = config or TaskConfig()
        scene = _cloud_scene(cloud, labels, polygon, units)
    segmentation.check_tau(config.tau, segmentation.extent_m(scene.points))  # before any work
    info: dict[str, Any] = dict(scene.info)
    wp, target = scene.workpiece, scene.target
    if contacts is not None:
        contacts = segmentation.check_contacts_near_cloud(contacts, scene.points)
    cells: dict[str, robot.WorkCell] = {}
    if wp is not None:
        cells["cell"] = _build_cell(wp, config, target)

    if contacts is None and demonstrate:
        assert wp is not None  # a built-in workpiece: checked above
        strokes = demonstration_strokes(
            wp, target, seed=config.seed, pad_radius_m=config.tool_radius_m
        )
        demo = robot.record_demonstration(cells["cell"], strokes, seed=config.seed)
        if len(demo) == 0:
            raise TaskError("the demonstration recorded no contact above the force threshold")
        contacts = demo.points
        info.update(contact_source="demonstration", demonstration_sim_time_s=demo.sim_time_s)
        cells["cell"] = _build_cell(wp, config, target)  # a fresh cell to validate on
    elif contacts is None:
        assert wp is not None
        contacts = wp.sample_contacts(target, k, seed=config.seed)
        info["contact_source"] = "sampled"
    else:
        info["contact_source"] = "file"
    contacts = segmentation.validate_points(contacts, what="contact points")

    def validator(path: Any) -> robot.ValidationReport:
        if "cell" not in cells:
            cells["cell"] = _build_cell(_user_workpiece(task, "user_cloud"), config)
        return robot.validate(cells["cell"], path, force_n=config.force_n, target=target)

    task = TaskModel(
        scene.points,
        TaskConfig(**{**config.__dict__, "iterations_per_update": iterations}),
        validator=validator,
        excluded=scene.excluded,
    )
    seg = task.add_contact_points(contacts)
    if seg is None:  # unreachable: validate_points refuses an empty array
        raise TaskError("no contact points to segment with")
    if wp is not None and scene.truth is not None and info["contact_source"] != "file":
        taps = simulated_corrections(task, scene.truth)
        if len(taps):
            seg = task.segmentation
            contacts = np.vstack([contacts, taps])
        info["contact_corrections"] = len(taps)
    if scene.truth is not None:
        info["iou"] = iou(seg.object_inliers, scene.truth)
    if scene.smooth_truth is not None:
        info["iou_smooth_surface"] = iou(seg.object_inliers, scene.smooth_truth)

    if wp is not None:
        edit = simulated_crop(task, wp, target)
        if edit is not None:
            task.crop(edit)
    elif crop_box is not None:
        task.crop(CropEdit(box=crop_box, keep_inside=True))
    if scene.truth is not None and task.edits:
        on_edited = task.cropped.distance(scene.points) <= config.tau
        info["iou_after_crop"] = iou(seg.object_inliers & on_edited, scene.truth)
    path = task.path
    report: robot.ValidationReport = task.validation
    if out_dir is not None and render:
        out = Path(out_dir)
        robot.render(cells["cell"], out / "cell.png", path=path)
        info["image"] = str(out / "cell.png")
    coverage = _measure(report.coverage)
    reach = planning.pad_reach(path.room) if path.room is not None else None
    planned = reach.path_share(path) if reach is not None else None
    if reach is not None:
        info.update(
            reachable_fraction=reach.reachable_fraction,
            planned_fraction=planned,
            unreachable=dict(reach.lost),
        )
    cell = cells.get("cell")
    planned_cov = (
        _planned_coverage(cell, path, target)
        if isinstance(cell, robot.WorkCell) and coverage is not None
        else None
    )
    info["planned_coverage"] = planned_cov
    note = coverage_note(
        coverage,
        reach,
        planned,
        path.room,
        region=target,
        tool=config.tool,
        planned_coverage=planned_cov,
    )
    summary = PipelineSummary(
        points=len(scene.points),
        tool=config.tool,
        contact_source=info.pop("contact_source"),
        contact_points=len(contacts),
        model=seg.model,
        score=float(seg.score),
        surface_area_m2=float(task.cropped.area_m2),
        path_length_m=float(path.length_m),
        coverage=coverage,
        off_target_area_m2=_measure(report.off_target_area_m2),
        force_mean_n=_measure(report.force_mean_n),
        reachable=bool(report.reachable),
        collision=bool(report.collision),
        excluded_contact=bool(report.excluded_contact),
        ok=bool(report.ok),
        failed_checks=failed_checks(report),
        sim_time_s=float(report.sim_time_s),
        validation=report.to_dict(),
        wall_time_s=time.perf_counter() - wall0,
        planned_feed_m_s=path.planned_contact_feed_m_s if path.feed_note else None,
        feed_note=path.feed_note or None,
        coverage_note=note,
        **info,
    )
    return PipelineResult(summary=summary, task=task, contacts=contacts)
