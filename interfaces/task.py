"""The task model: contact points -> segmentation -> surface -> crop -> coverage path -> validation.

One object holds the whole programming task of the paper (steps S1-S3) and keeps every stage
current as contact points and edits arrive. `surfstudy pipeline`, the session runner and every
front-end (simulated participant, tablet, projector, HMD) drive this object; none of them
re-implements a step. Stages are computed lazily and cached; a change upstream (a new contact
point, a crop) invalidates everything downstream of it, so a front-end can ask for
``task.path`` at any time and get the path for the current state.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

import planning
import robot
import segmentation
import workpieces

if TYPE_CHECKING:  # pragma: no cover - imported for annotations only
    from planning import ToolPath
    from segmentation import CleanedSurface, SegmentationResult, SurfaceMesh

__all__ = ["CropEdit", "TaskConfig", "TaskError", "TaskModel", "too_small_message"]

#: the stages in the order they depend on each other
STAGES = (
    "segmentation",
    "surface",
    "cropped",
    "cleaned",
    "boundary",
    "obstacles",
    "path",
    "validation",
)
#: The pad keeps at least this far from keep-out points (metres; `planning.raster_path`'s
#: default) ...
KEEP_OUT_MARGIN_M = 0.006
#: ... or this many noise sigmas, when larger (the edge of a noisy obstacle is blurred).
KEEP_OUT_NOISE_SCALES = 0.75
#: A wall (a keep-out point farther than EXCLUDED_NEAR_M from every point of a region to
#: spare) keeps the pad this far from its robust edge (metres, `planning.walls`).
WALL_CLEARANCE_M = planning.WALL_CLEARANCE_M
#: Keep-out points within this distance of a point of an excluded region belong to it.
EXCLUDED_NEAR_M = 0.03


class TaskError(ValueError):
    """A task step was asked for before what it needs exists (e.g. a path without contacts)."""


@dataclass(frozen=True)
class TaskConfig:
    """Parameters of every stage, in one place so a protocol can set them."""

    tau: float = 0.005
    """RANSAC inlier threshold (metres), the paper's tau."""
    primitives: tuple[str, ...] = ("line", "plane", "sphere", "poly2", "poly3")
    iterations_per_update: int = 20
    """Algorithm 1 iterations run after each change of the contact points."""
    refit_rounds: int = 1
    """Least-squares refits of an accepted model to its growing inlier set: 1 is Algorithm 1
    as published; 3 (LO-RANSAC-style local optimisation) lets a surface fitted on a small
    target area extend over the whole smooth surface (docs/perf/segmentation.md)."""
    seed: int = 0
    poisson_depth: int | None = None
    """Poisson octree depth, an explicit choice (open3d's cube of 1.1 × the inliers' extent);
    None (with `poisson_cell_m` None) picks the cell the task needs, see `TaskModel.surface`."""
    poisson_cell_m: float | None = None
    """The finest Poisson cell (metres), an explicit choice; at most one of the two is set."""
    poisson_subdivisions: int | None = None
    """Midpoint subdivisions of the surface (0..4), so a vertex crop stays fine on a coarse
    cell; None: `segmentation.TASK_SUBDIVISIONS` with the automatic cell, 0 with an explicit
    `poisson_depth` or `poisson_cell_m` (docs/perf/poisson.md)."""
    density_quantile: float = 0.05
    tool: str = workpieces.DEFAULT_TOOL
    """Name of the finishing tool (`workpieces.TOOLS`): its pad radius sets the raster and
    the keep-out distances, its geometry and compliance the robot cell, its maximum force
    bounds `force_n`."""
    overlap: float = 0.2
    feed_m_s: float = 0.05
    force_n: float = 10.0
    obstacle_height_m: float | None = None
    """Object points this far above the surface next to the region are obstacles the pad must
    not touch (default 3 tau, at most 1 cm); see `TaskModel.obstacles`."""

    def __post_init__(self) -> None:
        if not self.tau > 0:
            raise TaskError(f"tau must be > 0 metres; got {self.tau!r}")
        if self.iterations_per_update < 0:
            raise TaskError(
                f"iterations_per_update must be >= 0; got {self.iterations_per_update!r}"
            )
        if not 0 <= self.overlap < 1:
            raise TaskError(f"overlap must be in [0, 1); got {self.overlap!r}")
        if self.refit_rounds < 1:
            raise TaskError(f"refit_rounds must be >= 1; got {self.refit_rounds!r}")
        if self.poisson_depth is not None and self.poisson_cell_m is not None:
            raise TaskError(
                "set at most one of poisson_depth and poisson_cell_m (both None: automatic); "
                f"got poisson_depth={self.poisson_depth!r}, poisson_cell_m={self.poisson_cell_m!r}"
            )
        if self.poisson_depth is not None and not 1 <= self.poisson_depth <= 14:
            raise TaskError(f"poisson_depth must be in 1..14 or None; got {self.poisson_depth!r}")
        if self.poisson_subdivisions is not None and not 0 <= self.poisson_subdivisions <= 4:
            raise TaskError(
                f"poisson_subdivisions must be in 0..4; got {self.poisson_subdivisions!r}"
            )
        if self.poisson_cell_m is not None and not 0 < self.poisson_cell_m <= 1.0:
            raise TaskError(
                f"poisson_cell_m must be in (0, 1] metres or None; got {self.poisson_cell_m!r}"
            )
        try:
            tool = workpieces.get_tool(self.tool)
        except workpieces.ToolError as err:
            raise TaskError(str(err)) from None
        if not self.feed_m_s > 0:
            raise TaskError(f"feed_m_s must be > 0 m/s; got {self.feed_m_s!r}")
        if not 0 < self.force_n <= tool.max_force_n:
            raise TaskError(
                f"force_n must be > 0 newtons and at most {tool.max_force_n:g} N, the most the "
                f"{tool.label} ({tool.name}) takes; got {self.force_n!r}"
            )

    @property
    def tool_spec(self) -> workpieces.Tool:
        """The `workpieces.Tool` named by `tool`."""
        return workpieces.get_tool(self.tool)

    @property
    def tool_radius_m(self) -> float:
        """Pad radius of the tool (metres)."""
        return self.tool_spec.pad_radius_m


@dataclass(frozen=True)
class CropEdit:
    """One user edit of the surface: the arguments of `segmentation.crop`."""

    vertices: NDArray[np.int64] | None = None
    box: Any = None
    screen_rect: tuple[float, float, float, float] | None = None
    camera: Any = None
    keep_inside: bool = False


@dataclass
class _Cache:
    values: dict[str, Any] = field(default_factory=dict)

    def drop_from(self, stage: str) -> None:
        for name in STAGES[STAGES.index(stage) :]:
            self.values.pop(name, None)


def too_small_message(err: planning.RegionTooSmallError, config: TaskConfig) -> str:
    """The planner's 'no room' in the user's terms: the area's width, the tool's need, and
    the tools that would fit (by `--tool NAME`)."""
    tool = config.tool_spec
    inset = err.needed_width_m / 2.0
    what = "the selected area"
    if np.isfinite(err.width_m):
        size = f"{what} is {err.width_m * 100:.1f} cm wide at its widest"
    else:
        size = f"{what} is only {err.area_m2 * 1e4:.1f} cm²"
    clear = " and clear of holes and obstacles by the pad's radius" if err.has_obstacles else ""
    need = (
        f"the {tool.label} needs at least {err.needed_width_m * 100:.1f} cm of room: its centre "
        f"keeps {inset * 100:.1f} cm from the rim{clear}"
    )
    fits = [
        t
        for t in workpieces.TOOLS.values()
        if t.name != tool.name
        and np.isfinite(err.width_m)
        and 2.0 * t.pad_radius_m * (1.0 - config.overlap) <= err.width_m
    ]
    if fits:
        best = max(fits, key=lambda t: t.pad_radius_m)
        advice = f"choose the {best.label} (`--tool {best.name}`) or enlarge the area"
    else:
        advice = "enlarge the area"
    return f"{size}; {need}; {advice}"


class TaskModel:
    """The current task of one participant on one workpiece.

    ``object_points``: (N, 3) metres, world frame (the environment point cloud OP); the model
    keeps a read-only copy, so the caller may reuse its array. ``config.tau`` must be below a
    tenth of the cloud's largest side (a larger threshold makes every point an inlier).
    ``validator``: optional callable ``path -> report`` (e.g. ``functools.partial(robot.validate,
    cell)``); kept as a callable so this module needs no MuJoCo import.
    ``excluded``: optional (N,) bool mask of the object points on regions the task spares
    (the box's protectors). When given, keep-out points farther than 3 cm from all of them are
    walls of the workpiece, which the pad only must not touch (`walls`); None (not known):
    every keep-out point is kept out with the excluded-region margin.
    """

    def __init__(
        self,
        object_points: ArrayLike,
        config: TaskConfig | None = None,
        *,
        validator: Callable[[ToolPath], Any] | None = None,
        excluded: ArrayLike | None = None,
    ) -> None:
        self.config = config or TaskConfig()
        points = np.array(
            segmentation.validate_points(object_points, what="object points", min_count=3)
        )
        points.setflags(write=False)  # owned: a copy nobody else holds, and read-only
        try:
            segmentation.check_tau(self.config.tau, segmentation.extent_m(points))
        except segmentation.PointCloudError as err:
            raise TaskError(str(err)) from None
        self.segmenter = segmentation.ContactPointSegmenter(
            points,
            tau=self.config.tau,
            primitives=self.config.primitives,
            seed=self.config.seed,
            refit_rounds=self.config.refit_rounds,
        )
        self.object_points: NDArray[np.float64] = self.segmenter.object_points
        self._excluded: NDArray[np.bool_] | None = None
        if excluded is not None:
            mask = np.asarray(excluded)
            if mask.dtype != bool or mask.shape != (len(points),):
                raise TaskError(
                    f"excluded must be a bool mask of the {len(points)} object points; got "
                    f"dtype {mask.dtype}, shape {mask.shape}"
                )
            self._excluded = mask.copy()
        self._validator = validator
        self._edits: list[CropEdit] = []
        self._cache = _Cache()
        self._listeners: list[Callable[[str], None]] = []

    # -- observers ---------------------------------------------------------------------------
    def on_change(self, callback: Callable[[str], None]) -> None:
        """Register ``callback(stage)``, called with the first stage that became stale."""
        self._listeners.append(callback)

    def _invalidate(self, stage: str) -> None:
        self._cache.drop_from(stage)
        for cb in self._listeners:
            cb(stage)

    # -- S1: contact points and segmentation ---------------------------------------------------
    @property
    def contact_points(self) -> NDArray[np.float64]:
        return self.segmenter.contact_points

    def add_contact_points(self, points: ArrayLike) -> SegmentationResult | None:
        """Add contact points and run the configured iterations; returns the new result."""
        self.segmenter.add_contact_points(points)
        return self._resegment()

    def remove_contact_points(self, indices: Sequence[int]) -> SegmentationResult | None:
        self.segmenter.remove_contact_points(indices)
        return self._resegment()

    def undo_contact_points(self) -> SegmentationResult | None:
        self.segmenter.undo()
        return self._resegment()

    def step(self, iterations: int = 1) -> SegmentationResult:
        """Run more Algorithm-1 iterations on the current contact points."""
        result = self.segmenter.step(iterations=iterations)
        self._set_segmentation(result)
        return result

    def _resegment(self) -> SegmentationResult | None:
        if len(self.contact_points) == 0:
            self._invalidate("segmentation")
            return None
        return self.step(max(1, self.config.iterations_per_update))

    def _set_segmentation(self, result: SegmentationResult) -> None:
        previous = self._cache.values.get("segmentation")
        same = (
            previous is not None
            and previous.model == result.model
            and np.array_equal(previous.object_inliers, result.object_inliers)
        )
        if not same:
            self._edits.clear()  # edits refer to a surface that no longer exists
            self._invalidate("segmentation")
        self._cache.values["segmentation"] = result

    @property
    def segmentation(self) -> SegmentationResult:
        result = self._cache.values.get("segmentation")
        if result is None:
            raise TaskError("no segmentation yet: add contact points first")
        return result

    @property
    def model(self) -> Any:
        """The fitted primitive θ* (with ``project``); TaskError when none could be fitted."""
        result = self.segmentation
        if result.params is None:
            why = "; ".join(f"{k}: {v}" for k, v in result.unfittable.items()) or "no reason given"
            raise TaskError(f"no shape primitive fits the contact points yet ({why})")
        return result.params

    @property
    def inlier_points(self) -> NDArray[np.float64]:
        return self.object_points[self.segmentation.object_inliers]

    # -- S2: surface, crop, boundary -----------------------------------------------------------
    @property
    def surface(self) -> SurfaceMesh:
        """Poisson surface of the current object inliers (before the user's edits).

        Its finest cell is the configured `poisson_depth` or `poisson_cell_m`, else the one
        the task needs (`segmentation.task_cell_m`): from the tool's pad radius and the noise,
        estimated as 1.4826 × the median distance of the inliers from the fitted primitive
        (the sigma of Gaussian noise along the normal), then subdivided `poisson_subdivisions`
        times (None: `segmentation.TASK_SUBDIVISIONS` at the automatic cell, else 0).
        docs/perf/poisson.md measures it.
        """
        if "surface" not in self._cache.values:
            inliers = self.inlier_points
            if len(inliers) < segmentation.MIN_SURFACE_POINTS:
                # Else the noise estimate below is the median of nothing (NaN) or of a few.
                raise TaskError(
                    f"the fitted {type(self.model).__name__} keeps only {len(inliers)} object "
                    f"points of the scan (a surface needs {segmentation.MIN_SURFACE_POINTS}): "
                    "the contact points do not lie on the scanned surface; place them on "
                    "the target (or raise tau)"
                )
            on_model, normals = self.model.project(inliers)
            config = self.config
            grid: dict[str, Any] = {}
            subdivisions = config.poisson_subdivisions
            if config.poisson_depth is not None:
                grid["depth"] = config.poisson_depth
            elif config.poisson_cell_m is not None:
                grid["cell_m"] = config.poisson_cell_m
            else:
                noise = 1.4826 * float(np.median(np.linalg.norm(inliers - on_model, axis=1)))
                grid["cell_m"] = segmentation.task_cell_m(noise, config.tool_radius_m)
                if subdivisions is None:
                    subdivisions = segmentation.TASK_SUBDIVISIONS
            self._cache.values["surface"] = segmentation.reconstruct_surface(
                inliers,
                normals=normals,
                density_quantile=config.density_quantile,
                subdivisions=0 if subdivisions is None else subdivisions,
                **grid,
            )
        return self._cache.values["surface"]

    def crop(self, edit: CropEdit) -> SurfaceMesh:
        """Apply one user edit to the current surface; returns the edited surface."""
        cropped = self._apply(self.cropped, edit)  # raises before anything is stored
        self._edits.append(edit)
        self._invalidate("cropped")
        self._cache.values["cropped"] = cropped
        return cropped

    def undo_crop(self) -> SurfaceMesh:
        if not self._edits:
            raise TaskError("no crop to undo")
        self._edits.pop()
        self._invalidate("cropped")
        return self.cropped

    @property
    def edits(self) -> tuple[CropEdit, ...]:
        return tuple(self._edits)

    @staticmethod
    def _apply(mesh: SurfaceMesh, edit: CropEdit) -> SurfaceMesh:
        return segmentation.crop(
            mesh,
            vertices=edit.vertices,
            box=edit.box,
            screen_rect=edit.screen_rect,
            camera=edit.camera,
            keep_inside=edit.keep_inside,
        )

    @property
    def cropped(self) -> SurfaceMesh:
        """The surface after all edits, in order."""
        if "cropped" not in self._cache.values:
            mesh = self.surface
            for edit in self._edits:
                mesh = self._apply(mesh, edit)
            self._cache.values["cropped"] = mesh
        return self._cache.values["cropped"]

    @property
    def cleaned(self) -> CleanedSurface:
        """The edited surface cleaned for planning (`segmentation.clean_surface`): degenerate
        triangles, fins and pinches resolved, pieces smaller than 5 % of the pad's footprint
        dropped (each listed with its area in `.dropped_pieces`)."""
        if "cleaned" not in self._cache.values:
            footprint = np.pi * self.config.tool_radius_m**2
            self._cache.values["cleaned"] = segmentation.clean_surface(
                self.cropped, min_piece_area_m2=planning.MIN_PIECE_FOOTPRINT_FRACTION * footprint
            )
        return self._cache.values["cleaned"]

    @property
    def boundary(self) -> list[NDArray[np.float64]]:
        """Ordered boundary loops of the cleaned edited surface: per piece (largest first) its
        outer loop, then its holes (see `segmentation.boundary_contours`)."""
        if "boundary" not in self._cache.values:
            self._cache.values["boundary"] = segmentation.boundary_loops(self.cleaned.mesh)
        return self._cache.values["boundary"]

    # -- S3: path and validation ---------------------------------------------------------------
    @property
    def noise_m(self) -> float:
        """The sensor noise the obstacle rule assumes: tau / 3 (a sensor's suggested tau is
        about 3 sigma of its noise, `workpieces.SensorProfile.suggested_tau_m`)."""
        return self.config.tau / 3.0

    @property
    def keep_out_margin_m(self) -> float:
        """Clearance of the pad from the keep-out points: 6 mm (the planner's default), or
        0.75 noise sigmas when larger (the obstacles' edge is blurred by the noise; the rim
        next to them, kept out too, is not)."""
        return max(KEEP_OUT_MARGIN_M, KEEP_OUT_NOISE_SCALES * self.noise_m)

    @property
    def obstacles(self) -> NDArray[np.float64]:
        """Object points that stand proud of the surface next to the region and the rim next
        to them, (P, 3): keep-out points for the planner (`planning.find_obstacles`, with
        `obstacle_height_m` as the lowest median height that counts: default 3 tau, at most
        1 cm, so a coarse tau for a noisy sensor does not hide the box's 2 cm protectors (a
        median of 32 heights is steady enough for that, where a single point's height was
        not); the noise is taken as tau / 3, the sensors' suggested tau being about 3 sigma).
        The segmentation's inliers are not left out: with a coarse tau the protectors' tops
        are inliers of the plane. With `excluded` known, these are the walls and the keep-out
        points of the excluded regions together (`keep_out`, `walls`)."""
        proud, rim = self._obstacle_parts
        return np.vstack([proud, rim])

    @property
    def _obstacle_parts(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        if "obstacles" not in self._cache.values:
            self._cache.values["obstacles"] = planning.find_obstacle_parts(
                self.object_points,
                self.cleaned.mesh,
                tool_radius=self.config.tool_radius_m,
                min_height_m=self.config.obstacle_height_m or min(3.0 * self.config.tau, 0.01),
                noise_m=self.noise_m,
            )
        return self._cache.values["obstacles"]

    @property
    def keep_out(self) -> NDArray[np.float64]:
        """The keep-out points kept `keep_out_margin_m` away (P, 3): all `obstacles` unless
        `excluded` is known, else those of the excluded regions (the proud points within 3 cm
        of an excluded point, and the rim whose nearest proud point is one of them)."""
        return self._split_obstacles()[0]

    @property
    def walls(self) -> NDArray[np.float64]:
        """The proud points that are no excluded region (W, 3), kept WALL_CLEARANCE_M from
        their robust edge (`planning.raster_path(walls=...)`); empty unless `excluded` is
        known. The rim beside a wall is not kept out: it lies a few millimetres inside the
        wall's edge (the Poisson surface ends short of it)."""
        return self._split_obstacles()[1]

    def _split_obstacles(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        proud, rim = self._obstacle_parts
        if self._excluded is None or len(proud) == 0:
            return np.vstack([proud, rim]), np.empty((0, 3))
        spared = self._near_excluded(proud)
        rim_spared = np.zeros(len(rim), dtype=bool)
        if len(rim):
            _, j = cKDTree(proud).query(rim)
            rim_spared = spared[j]
        return np.vstack([proud[spared], rim[rim_spared]]), proud[~spared]

    @property
    def path(self) -> ToolPath:
        """Raster coverage path over the edited surface, projected onto it, avoiding obstacles.

        A region the tool cannot work in raises TaskError worded for the user: how wide the
        area is, how much room the tool needs, and which other tool would fit.
        """
        if "path" not in self._cache.values:
            mesh = self.cleaned.mesh
            obstacles = self.keep_out
            walls = self.walls
            try:
                path = planning.raster_path(
                    mesh.vertices,
                    tool_radius=self.config.tool_radius_m,
                    overlap=self.config.overlap,
                    boundary=self.boundary,
                    model=mesh,
                    feed_m_s=self.config.feed_m_s,
                    keep_out=obstacles if len(obstacles) else None,
                    tool_body=robot.ToolSpec.of(self.config.tool).body_cylinders(),
                    body_clear_of=self._body_clear_of(mesh),
                    keep_out_margin_m=self.keep_out_margin_m,
                    walls=walls if len(walls) else None,
                    wall_clearance_m=WALL_CLEARANCE_M,
                    body_clear_of_walls=self._body_clear_of_walls(mesh),
                )
            except planning.RegionTooSmallError as err:
                raise TaskError(too_small_message(err, self.config)) from err
            # slower where the surface turns the tool faster than the arm allows (a process
            # decision the path reports in feed_note; the validator holds the run to it)
            path = planning.curvature_feed(path, max_turn_rad_s=robot.tool_turn_limit_rad_s())
            self._cache.values["path"] = path
        return self._cache.values["path"]

    def _body_clear_of(self, mesh: Any) -> NDArray[np.float64]:
        """The scanned points the tool stack above the pad must clear: all but the region's
        own surface (within 3 tau, at least 1 cm, of the edited mesh, but not more than tau
        beyond its rim and tau above it: a neighbour's ridge by the rim,
        `planning.own_surface`)."""
        pts = self._off_surface(mesh)
        if self._excluded is None:
            return pts
        return pts[self._near_excluded(pts)]

    def _off_surface(self, mesh: Any) -> NDArray[np.float64]:
        pts = self.object_points
        tau = self.config.tau
        up = np.mean(mesh.vertex_normals, axis=0)
        own = planning.own_surface(
            pts, mesh, up=up, within_m=max(3.0 * tau, 0.01), beside_m=tau, rise_m=tau
        )
        return pts[~own]

    def _near_excluded(self, pts: NDArray[np.float64]) -> NDArray[np.bool_]:
        assert self._excluded is not None
        ex_pts = self.object_points[self._excluded]
        if len(ex_pts) == 0 or len(pts) == 0:
            return np.zeros(len(pts), dtype=bool)
        d, _ = cKDTree(ex_pts).query(pts, distance_upper_bound=EXCLUDED_NEAR_M)
        return np.isfinite(d)

    def _body_clear_of_walls(self, mesh: Any) -> NDArray[np.float64] | None:
        """The scanned points off the region's surface that are no excluded region and no
        wall point (the walls go at their robust edge): the tool stack clears them by the wall
        clearance. None unless `excluded` is known."""
        if self._excluded is None:
            return None
        pts = self._off_surface(mesh)
        pts = pts[~self._near_excluded(pts)]
        walls = self.walls
        if len(walls) and len(pts):
            d, _ = cKDTree(walls).query(pts)
            pts = pts[d > 1e-9]
        return pts

    @property
    def validation(self) -> Any:
        """The validator's report for the current path (virtual execution before deployment)."""
        if self._validator is None:
            raise TaskError("no validator: construct TaskModel(..., validator=...) to validate")
        if "validation" not in self._cache.values:
            self._cache.values["validation"] = self._validator(self.path)
        return self._cache.values["validation"]

    def stage_ready(self, stage: str) -> bool:
        """Whether ``stage`` is computed for the current state (front-ends show it if so)."""
        if stage not in STAGES:
            raise TaskError(f"unknown stage {stage!r}; known: {', '.join(STAGES)}")
        return stage in self._cache.values
