"""TaskModel keeps every stage current: a change upstream invalidates what depends on it."""

from __future__ import annotations

import re

import numpy as np
import pytest

import planning
import segmentation
from interfaces.task import CropEdit, TaskConfig, TaskError, TaskModel


def _table_with_wall(seed: int = 0) -> np.ndarray:
    """A 0.4 x 0.3 m horizontal patch at z = 0.1 and a vertical wall beside it (noisy)."""
    rng = np.random.default_rng(seed)
    u, v = np.meshgrid(np.linspace(-0.2, 0.2, 81), np.linspace(-0.15, 0.15, 61))
    top = np.column_stack([u.ravel(), v.ravel(), np.full(u.size, 0.1)])
    a, b = np.meshgrid(np.linspace(-0.2, 0.2, 41), np.linspace(0.0, 0.09, 19))
    wall = np.column_stack([a.ravel(), np.full(a.size, 0.2), b.ravel()])
    pts = np.vstack([top, wall])
    return pts + rng.normal(0, 0.0005, pts.shape)


CONTACTS = np.array(
    [[-0.1, -0.1, 0.1], [0.1, -0.05, 0.1], [0.0, 0.1, 0.1], [0.15, 0.1, 0.1], [-0.15, 0.05, 0.1]]
)


@pytest.fixture(scope="module")
def task() -> TaskModel:
    t = TaskModel(_table_with_wall(), TaskConfig(iterations_per_update=30, seed=1))
    t.add_contact_points(CONTACTS)
    return t


def test_contacts_on_the_patch_select_the_plane_and_its_points(task: TaskModel) -> None:
    seg = task.segmentation
    assert seg.model == "plane"
    on_top = np.abs(task.object_points[:, 2] - 0.1) < 0.002
    assert np.array_equal(seg.object_inliers, on_top)


def test_stages_are_computed_lazily_and_cached(task: TaskModel) -> None:
    surface = task.surface
    assert task.surface is surface  # cached
    assert abs(surface.area_m2 - 0.4 * 0.3) / 0.12 < 0.1
    path = task.path
    assert task.stage_ready("path")
    assert task.path is path
    assert np.allclose(path.positions[path.in_contact][:, 2], 0.1, atol=0.003)


def test_a_crop_invalidates_boundary_and_path_but_not_the_surface() -> None:
    t = TaskModel(_table_with_wall(), TaskConfig(iterations_per_update=30, seed=1))
    t.add_contact_points(CONTACTS)
    surface, path_before = t.surface, t.path
    seen: list[str] = []
    t.on_change(seen.append)
    box = segmentation.Box3D(center=(0.15, 0.0, 0.1), half_extents=(0.06, 0.2, 0.05))
    cropped = t.crop(CropEdit(box=box))
    assert seen == ["cropped"]
    assert t.surface is surface
    assert not t.stage_ready("path")
    assert cropped.vertices[:, 0].max() < 0.09 + 0.01
    assert t.path.length_m < path_before.length_m
    t.undo_crop()
    assert t.cropped.area_m2 == pytest.approx(surface.area_m2)


def test_a_failed_crop_leaves_the_stored_edits_untouched(task: TaskModel) -> None:
    n = len(task.edits)
    everything = segmentation.Box3D(center=(0.0, 0.0, 0.1), half_extents=(1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="remove"):
        task.crop(CropEdit(box=everything))
    assert len(task.edits) == n


def test_new_contacts_that_change_the_model_drop_the_surface_and_edits() -> None:
    t = TaskModel(_table_with_wall(), TaskConfig(iterations_per_update=30, seed=1))
    t.add_contact_points(CONTACTS[:3])
    _ = t.surface
    wall_contacts = np.array(
        [[x, 0.2, z] for x in (-0.15, -0.05, 0.05, 0.15) for z in (0.02, 0.07)]
    )
    t.remove_contact_points(list(range(3)))
    t.add_contact_points(wall_contacts)
    assert t.segmentation.model == "plane"
    assert np.allclose(t.inlier_points[:, 1], 0.2, atol=0.005)  # within tau
    assert not t.stage_ready("surface")


def test_asking_for_stages_before_contacts_says_what_is_missing() -> None:
    t = TaskModel(_table_with_wall())
    with pytest.raises(TaskError, match="add contact points first"):
        _ = t.path
    with pytest.raises(TaskError, match="no validator"):
        _ = t.validation
    with pytest.raises(TaskError, match="unknown stage 'mesh'; known: segmentation"):
        t.stage_ready("mesh")


def test_validator_gets_the_current_path_once(task: TaskModel) -> None:
    calls: list[object] = []
    t = TaskModel(
        task.object_points,
        TaskConfig(iterations_per_update=30, seed=1),
        validator=lambda p: calls.append(p) or {"n": len(p.positions)},
    )
    t.add_contact_points(CONTACTS)
    report = t.validation
    assert t.validation is report and calls == [t.path]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"tau": 0.0}, "tau must be > 0"),
        ({"overlap": 1.0}, r"overlap must be in \[0, 1\)"),
        ({"force_n": -1.0}, "force_n must be > 0 newtons"),
        ({"tool": "belt900"}, "unknown tool .belt900.; known tools: orbital125, detail50"),
        ({"refit_rounds": 0}, "refit_rounds must be >= 1"),
        ({"feed_m_s": 0.0}, "feed_m_s must be > 0 m/s"),
    ],
)
def test_bad_task_configuration_is_refused(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(TaskError, match=message):
        TaskConfig(**kwargs)  # type: ignore[arg-type]


def test_something_standing_proud_next_to_the_region_is_kept_out_of_the_pad_footprint() -> None:
    pts = _table_with_wall()
    corner = (pts[:, 0] > 0.12) & (pts[:, 1] > 0.07) & (pts[:, 2] > 0.09)
    gx, gy = np.meshgrid(np.linspace(0.12, 0.2, 17), np.linspace(0.07, 0.15, 17))
    block = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, 0.12)])  # 2 cm proud
    t = TaskModel(np.vstack([pts[~corner], block]), TaskConfig(iterations_per_update=30, seed=1))
    t.add_contact_points(CONTACTS)
    obstacles = t.obstacles
    assert len(obstacles) > 0.9 * len(block)
    assert np.allclose(obstacles[:, 2], 0.12, atol=0.003)
    p = t.path
    contact_xy = p.positions[p.in_contact][:, :2]
    gap = np.linalg.norm(contact_xy[:, None, :] - block[None, :, :2], axis=2).min()
    assert gap >= t.config.tool_radius_m - 1e-6


def test_noise_alone_makes_no_obstacle(task: TaskModel) -> None:
    assert len(task.obstacles) == 0


# --- issue 7: edited surface -> plannable region, in the user's terms -------------------------


def _cropped_task(box: segmentation.Box3D, *, keep_inside: bool, tool: str = "orbital125"):
    t = TaskModel(_table_with_wall(), TaskConfig(iterations_per_update=30, seed=1, tool=tool))
    t.add_contact_points(CONTACTS)
    t.crop(CropEdit(box=box, keep_inside=keep_inside))
    return t


def test_two_kept_patches_are_both_planned_and_joined_by_a_lift() -> None:
    # Remove a 10 cm strip across the middle of the 0.4 x 0.3 m patch: two 15 x 30 cm patches.
    strip = segmentation.Box3D(center=(0.0, 0.0, 0.1), half_extents=(0.05, 0.2, 0.05))
    t = _cropped_task(strip, keep_inside=False)
    path = t.path
    assert path.metrics is not None and path.metrics.n_pieces == 2
    contact = path.positions[path.in_contact]
    assert (contact[:, 0] < -0.05).any() and (contact[:, 0] > 0.05).any()
    # No pose in contact inside the removed strip: the move between the patches is lifted.
    assert not (np.abs(contact[:, 0]) < 0.05 - 1e-3).any()
    assert path.metrics.n_lifts >= 1
    assert path.to_dict()["metrics"]["n_pieces"] == 2


def test_an_area_too_narrow_for_the_pad_is_refused_naming_the_tool_that_fits() -> None:
    # Keep an 8 cm wide strip: the Ø125 mm pad (centre 5 cm from the rim) needs 10 cm.
    strip = segmentation.Box3D(center=(0.0, 0.0, 0.1), half_extents=(0.04, 0.2, 0.05))
    t = _cropped_task(strip, keep_inside=True)
    with pytest.raises(TaskError) as info:
        _ = t.path
    message = str(info.value)
    width = float(re.search(r"the selected area is ([\d.]+) cm wide", message).group(1))
    assert 7.0 <= width <= 8.0  # the crop keeps the vertices inside the box: a little less
    assert "Ø125 mm random-orbit sander needs at least 10.0 cm of room" in message
    assert "`--tool detail50`" in message
    assert isinstance(info.value.__cause__, planning.RegionTooSmallError)
    assert info.value.__cause__.width_m == pytest.approx(width / 100, abs=1e-3)
    # The detail pad fits: the same area is planned.
    small = _cropped_task(strip, keep_inside=True, tool="detail50")
    assert small.path.metrics is not None and small.path.metrics.n_passes >= 2


def test_cleaning_reports_what_it_dropped_and_obstacles_come_from_planning(task: TaskModel) -> None:
    assert task.stage_ready("cleaned") or task.cleaned is not None
    assert task.cleaned.n_pieces == 1
    direct = planning.find_obstacles(
        task.object_points,
        task.cleaned.mesh,
        tool_radius=task.config.tool_radius_m,
        min_height_m=min(3 * task.config.tau, 0.01),
        noise_m=task.config.tau / 3,
    )
    np.testing.assert_array_equal(task.obstacles, direct)


def _planned(name: str, region: str, seed: int):
    """The task model's path for a built-in workpiece, as the pipeline runs it (no robot)."""
    import workpieces
    from interfaces.pipeline import simulated_crop

    wp = workpieces.get(name)
    scan = wp.scan("rgbd", seed=seed)
    t = TaskModel(
        scan.points, TaskConfig(seed=seed, iterations_per_update=200, tool=wp.default_tool)
    )
    t.add_contact_points(wp.sample_contacts(region, 8, seed=seed))
    edit = simulated_crop(t, wp, region)
    if edit is not None:
        t.crop(edit)
    gt = wp.sample_surface(0.005, seed=99)
    cov = planning.coverage(
        t.path,
        gt.points,
        gt.mask(region),
        tool_radius=t.config.tool_radius_m,
        area_per_point_m2=gt.area_per_point_m2,
        normals=gt.normals,
    )
    return t.path, cov


@pytest.fixture(scope="module")
def hmd_box_crops() -> list[TaskModel]:
    """The box top from an HMD scan (tau 0.025, 8 sampled contacts) after the simulated crop,
    seeds 0-2 (the two crop tests look at the same three)."""
    import workpieces
    from interfaces.pipeline import simulated_crop

    wp = workpieces.get("box")
    out = []
    for seed in range(3):
        scan = wp.scan("hmd", seed=seed)
        t = TaskModel(scan.points, TaskConfig(seed=seed, tau=0.025, tool=wp.default_tool))
        t.add_contact_points(wp.sample_contacts("top", 8, seed=seed))
        edit = simulated_crop(t, wp, "top")
        assert edit is not None
        t.crop(edit)
        out.append(t)
    return out


def test_the_simulated_crop_of_a_noisy_hmd_surface_keeps_the_top_whole(hmd_box_crops) -> None:
    # The HMD surface (1 cm noise) waves and curls by about tau; a crop that kept only vertices
    # within 1 cm of the true top cut dents into its rim and holes into it (4 to 8 loops, 0.63
    # of the 0.68 m²), which cut the raster lines.
    for seed, t in enumerate(hmd_box_crops):
        assert t.cropped.area_m2 >= 0.64, seed
        assert len(t.boundary) <= 2, seed


def test_the_simulated_crop_of_a_noisy_hmd_surface_ends_at_the_top_s_rims(hmd_box_crops) -> None:
    # The HMD surface balloons 1.5-2.5 cm out beyond the back rim (which the sensor does not
    # see) and rounds down at the front rim. The crop keeps what lies over the top (beside it
    # at most 1 cm, along its normal within tau): the kept surface ends within 1.2 cm of both
    # long rims. The rule it replaces (within tau of the top, closest point on it) kept the
    # back overhang (to y = 0.24-0.25) and cut the rounded front (to y = -0.214), shifting
    # every raster line towards the back and leaving a strip along the front unsanded.
    for seed, t in enumerate(hmd_box_crops):
        v = np.asarray(t.cropped.vertices)
        mid = v[np.abs(v[:, 0]) < 0.5]
        assert 0.225 - 0.012 <= mid[:, 1].max() <= 0.225 + 0.012, seed
        assert -0.225 - 0.012 <= mid[:, 1].min() <= -0.225 + 0.012, seed


@pytest.mark.slow
def test_box_top_over_five_seeds_meets_the_raster_goals() -> None:
    # Issue 7 section 3 on the box top (rgbd scan, sampled contacts, simulated crop): every
    # seed plans; even lines, none further apart than nominal, none run twice, contact length
    # within 15 % of area / spacing; coverage (ground truth, geometric) median >= 0.97 and
    # every seed >= 0.95; the same region gives about the same path (length spread <= 5 %).
    results = [_planned("box", "top", seed) for seed in range(5)]
    lengths, covs = [], []
    for path, cov in results:
        m = path.metrics
        assert m is not None and m.ideal_passes == 5
        assert m.gap_max_m - m.gap_min_m <= 0.005 and m.gap_max_m <= path.spacing_m
        assert m.repeated_lines == 0
        assert abs(m.contact_length_ratio - 1.0) <= 0.15
        lengths.append(path.length_m)
        covs.append(cov.target_fraction)
    assert np.median(covs) >= 0.97 and min(covs) >= 0.95
    assert (max(lengths) - min(lengths)) / np.median(lengths) <= 0.05


@pytest.mark.slow
def test_test_object_regions_are_planned_with_the_detail_pad_over_five_seeds() -> None:
    # Each of the four target regions (the fifth seed repeats flat_top) is planned with the
    # test object's default tool, the Ø50 mm pad: no region is refused.
    regions = ("flat_top", "slope", "sphere_cap", "freeform", "flat_top")
    covs = {}
    for seed, region in enumerate(regions):
        path, cov = _planned("test_object", region, seed)
        assert path.tool_radius_m == pytest.approx(0.025)
        assert path.metrics is not None and path.metrics.n_passes >= 2
        covs[(region, seed)] = cov.target_fraction
    # flat_top, the region the segmentation and the planner both handle well, is covered.
    assert min(covs[("flat_top", 0)], covs[("flat_top", 4)]) >= 0.95


# -- the Poisson cell: explicit depth or cell, else the one the task needs ---------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"poisson_depth": 8, "poisson_cell_m": 0.005}, "set at most one of poisson_depth and"),
        ({"poisson_depth": 0}, r"poisson_depth must be in 1..14 or None; got 0"),
        ({"poisson_depth": 15}, r"poisson_depth must be in 1..14 or None; got 15"),
        ({"poisson_cell_m": 0.0}, r"poisson_cell_m must be in \(0, 1\] metres or None; got 0.0"),
        ({"poisson_cell_m": float("nan")}, r"poisson_cell_m must be in \(0, 1\] metres"),
        ({"poisson_subdivisions": 5}, r"poisson_subdivisions must be in 0..4; got 5"),
    ],
)
def test_bad_poisson_resolution_is_refused(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(TaskError, match=message):
        TaskConfig(**kwargs)  # type: ignore[arg-type]


def _grid_asked(config: TaskConfig, noise_m: float, monkeypatch: pytest.MonkeyPatch) -> dict:
    """The depth / cell `TaskModel.surface` asks `reconstruct_surface` for, on a plane patch
    (0.4 x 0.3 m) with Gaussian noise of `noise_m` along z."""
    rng = np.random.default_rng(3)
    pts = np.c_[rng.uniform(-0.2, 0.2, 6000), rng.uniform(-0.15, 0.15, 6000), np.full(6000, 0.1)]
    pts[:, 2] += rng.normal(0.0, noise_m, len(pts))
    asked: dict = {}
    real = segmentation.reconstruct_surface

    def spy(points, **kwargs):  # type: ignore[no-untyped-def]
        asked.update({k: kwargs[k] for k in ("depth", "cell_m", "subdivisions") if k in kwargs})
        return real(points, **kwargs)

    monkeypatch.setattr(segmentation, "reconstruct_surface", spy)
    t = TaskModel(pts, config)
    t.add_contact_points(CONTACTS)
    assert t.surface.area_m2 == pytest.approx(0.12, rel=0.1)
    return asked


def test_automatic_cell_follows_the_noise_and_the_pad(monkeypatch: pytest.MonkeyPatch) -> None:
    # Noise 6 mm (tau 25 mm keeps all of it): 2 sigma = 12 mm beats the Ø50 mm pad's detail.
    noisy = TaskConfig(tau=0.025, tool="detail50", iterations_per_update=30, seed=1)
    cell = _grid_asked(noisy, 0.006, monkeypatch)["cell_m"]
    assert cell == pytest.approx(0.012, rel=0.1)
    # Quiet scan: the pad decides, exactly.
    quiet = TaskConfig(tool="detail50", iterations_per_update=30, seed=1)
    asked = _grid_asked(quiet, 0.0005, monkeypatch)
    assert asked["cell_m"] == segmentation.task_cell_m(0.0, 0.025)
    # ... and subdivided so the crop stays fine (an explicit cell is not: next test)
    assert asked["subdivisions"] == segmentation.TASK_SUBDIVISIONS == 1


def test_explicit_depth_or_cell_is_passed_on(monkeypatch: pytest.MonkeyPatch) -> None:
    config = TaskConfig(iterations_per_update=30, seed=1, poisson_depth=6)
    assert _grid_asked(config, 0.0005, monkeypatch) == {"depth": 6, "subdivisions": 0}
    config = TaskConfig(iterations_per_update=30, seed=1, poisson_cell_m=0.01)
    assert _grid_asked(config, 0.0005, monkeypatch) == {"cell_m": 0.01, "subdivisions": 0}
    config = TaskConfig(iterations_per_update=30, seed=1, poisson_subdivisions=1)
    assert _grid_asked(config, 0.0005, monkeypatch)["subdivisions"] == 1


def test_a_model_keeping_too_few_scan_points_is_refused_in_the_users_terms() -> None:
    # Contacts 5 cm above the patch fit a plane no scan point is near: the surface's noise
    # estimate had been the median of nothing (NaN) and failed inside segmentation.
    t = TaskModel(_table_with_wall(), TaskConfig(iterations_per_update=30, seed=1))
    with pytest.warns(segmentation.ContactPointsFarWarning):
        t.add_contact_points(CONTACTS + np.array([0.0, 0.0, 0.05]))
    assert int(t.segmentation.object_inliers.sum()) < segmentation.MIN_SURFACE_POINTS
    with pytest.raises(TaskError, match=r"keeps only 0 object points .* needs 30"):
        _ = t.surface


def test_the_simulated_crop_keeps_no_wall_rising_beside_the_target() -> None:
    # The test object's freeform region meets the ramp's wall. A rule that kept every vertex
    # within 4 mm beside the target and within tau along its normal, above or below, kept the
    # foot of that wall; the wall then counted as the region's own surface (neither an obstacle
    # nor a part the tool stack must clear) and the sander touched the ramp in the MuJoCo run
    # (seeds 1 and 13: sander_geom-wp_2_ramp). Only the rim rounding DOWN counts as the target.
    from interfaces.pipeline import run_pipeline

    for seed in (1, 13):
        s = run_pipeline(
            workpiece="test_object",
            region="freeform",
            config=TaskConfig(seed=seed, tool="detail50"),
            render=False,
        ).summary
        rep = s.validation
        assert not rep["collision"], (seed, rep.get("failure_reasons"))
