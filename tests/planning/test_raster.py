"""Raster coverage paths: direction, spacing, edges, holes, curved surfaces, determinism."""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely
from sphere_model import SphereModel

import planning
from planning import MOVE_KINDS, PlanningError, ToolPath, coverage, raster_path

R_TOOL = 0.0625


def _pass_offsets(path: ToolPath) -> np.ndarray:
    """Mean offset of each pass across the raster direction (plane z = const)."""
    across = np.cross([0.0, 0.0, 1.0], path.direction)
    return np.array(
        [(path.positions[path.pass_index == i] @ across).mean() for i in range(path.n_passes)]
    )


def test_plane_region_from_points_is_covered_at_least_99_percent(rng, geom):
    theta = np.deg2rad(30.0)
    local = rng.uniform([-0.3, -0.2], [0.3, 0.2], size=(4000, 2))
    pts = np.column_stack([local, np.full(len(local), 0.3)]) @ geom.rotation_z(theta).T
    path = raster_path(pts)
    samples, area = geom.grid_samples((-0.45, -0.4), (0.45, 0.4), 0.004, z=0.3)
    in_local = samples @ geom.rotation_z(theta)  # back to the rectangle's frame
    target = (np.abs(in_local[:, 0]) <= 0.3) & (np.abs(in_local[:, 1]) <= 0.2)
    cov = coverage(path, samples, target, tool_radius=R_TOOL, area_per_point_m2=area)
    assert cov.target_fraction >= 0.99
    # The overrun beyond the edges is bounded by the edge policy: at most R·overlap all round.
    assert cov.off_target_area_m2 <= 2 * (0.6 + 0.4) * R_TOOL * 0.2 + 0.01
    assert path.direction == pytest.approx([np.cos(theta), np.sin(theta), 0.0], abs=0.01)


@pytest.mark.parametrize("overlap", [0.2, 0.5])
def test_spacing_matches_the_formula_and_edge_passes_sit_e_edge_inside(overlap, geom):
    length, width = 0.9, 0.47
    pts, _ = geom.grid_samples((-length / 2, -width / 2), (length / 2, width / 2), 0.01)
    path = raster_path(pts, boundary=[geom.rectangle_loop(length, width)], overlap=overlap)
    spacing = 2 * R_TOOL * (1 - overlap)
    edge = R_TOOL * (1 - overlap) + 0.5 * R_TOOL * overlap
    assert path.spacing_m == pytest.approx(spacing)
    assert path.direction == pytest.approx([1.0, 0.0, 0.0], abs=1e-9)
    offsets = _pass_offsets(path)
    assert offsets[0] == pytest.approx(-width / 2 + edge, abs=1e-9)
    # The fewest lines whose equal gaps are at most the spacing, first and last e_edge inside.
    n = int(np.ceil((width - 2 * edge) / spacing)) + 1
    assert len(offsets) == n
    np.testing.assert_allclose(np.diff(offsets), (width - 2 * edge) / (n - 1), atol=1e-9)
    assert offsets[-1] == pytest.approx(width / 2 - edge, abs=1e-9)
    m = path.metrics
    assert (m.n_passes, m.ideal_passes, m.n_fill_passes, m.repeated_lines) == (n, n, 0, 0)
    assert m.gap_min_m == pytest.approx((width - 2 * edge) / (n - 1))
    assert m.gap_max_m == pytest.approx(m.gap_min_m)
    assert m.target_area_m2 == pytest.approx(length * width)
    # Along the passes, the tool centre stops e = R(1 - overlap) before the ends, or nearer,
    # where neighbouring end footprints meet at the outline (sqrt(R² - (gap/2)²)), but no
    # nearer than the soft room's R - 1.5 R overlap (planning.passes.extend_row_ends).
    contact = path.positions[path.move == MOVE_KINDS.index("pass")]
    e = R_TOOL * (1 - overlap)
    meet = np.sqrt(R_TOOL**2 - (0.5 * m.gap_max_m) ** 2)
    d = min(e, max(meet, R_TOOL * (1 - 1.5 * overlap)))
    assert contact[:, 0].min() == pytest.approx(-length / 2 + d, abs=1e-9)
    assert contact[:, 0].max() == pytest.approx(length / 2 - d, abs=1e-9)


def test_passes_run_parallel_to_the_long_side_in_boustrophedon_order(geom):
    theta = np.deg2rad(-65.0)
    loop = geom.rectangle_loop(1.0, 0.5, z=0.2) @ geom.rotation_z(theta).T
    pts = np.concatenate([loop, loop.mean(axis=0, keepdims=True) + np.array([0.01, 0.0, 0.0])])
    path = raster_path(pts, boundary=[loop])
    expected = np.array([np.cos(theta), np.sin(theta), 0.0])
    assert abs(path.direction @ expected) == pytest.approx(1.0, abs=1e-9)
    assert path.direction[np.argmax(np.abs(path.direction))] > 0  # canonical sign
    on_pass = path.move == MOVE_KINDS.index("pass")
    signs = []
    for i in range(path.n_passes):
        t = path.tangents[on_pass & (path.pass_index == i)]
        assert np.abs(t @ path.direction) == pytest.approx(np.ones(len(t)), abs=1e-9)
        signs.append(np.sign((t @ path.direction).mean()))
    assert signs[0] == 1
    assert signs == [(-1) ** i for i in range(len(signs))]
    # Pass indices never go back along the path.
    idx = path.pass_index[path.pass_index >= 0]
    assert np.all(np.diff(idx) >= 0)
    # Between adjacent passes the tool stays on the rectangle: no lift.
    assert not np.any(path.move == MOVE_KINDS.index("lift"))


def test_curved_height_field_is_covered_at_least_97_percent_with_surface_normals(rng, geom):
    field = geom.HeightField()
    lo, hi = np.array([-0.2, -0.15]), np.array([0.2, 0.15])
    region_pts, _ = field.sample(lo, hi, 3000, rng)
    path = raster_path(region_pts)
    big_lo, big_hi = lo - 0.1, hi + 0.1
    n = 40_000
    samples, normals = field.sample(big_lo, big_hi, n, rng)
    area = field.area(big_lo, big_hi) / n
    target = np.all((samples[:, :2] >= lo) & (samples[:, :2] <= hi), axis=1)
    cov = coverage(
        path, samples, target, tool_radius=R_TOOL, area_per_point_m2=area, normals=normals
    )
    assert cov.target_fraction >= 0.97
    # Contact poses lie on the surface and carry its outward normal.
    c = path.in_contact
    assert np.abs(path.positions[c, 2] - field.z(path.positions[c, :2])).max() < 1e-3
    cosines = np.einsum("ij,ij->i", path.normals[c], field.normal(path.positions[c, :2]))
    assert cosines.min() > np.cos(np.deg2rad(2.0))


def test_poses_are_uniform_along_each_pass_on_the_curved_surface(rng, geom):
    field = geom.HeightField(a=2.0, b=0.5)
    region_pts, _ = field.sample(np.array([-0.2, -0.15]), np.array([0.2, 0.15]), 3000, rng)
    model = _HeightFieldModel(field)
    path = raster_path(region_pts, model=model, point_spacing_m=0.01)
    on_pass = path.move == MOVE_KINDS.index("pass")
    for i in range(path.n_passes):
        p = path.positions[on_pass & (path.pass_index == i)]
        steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
        assert steps.max() <= 0.01 + 1e-9
        assert steps.max() / steps.min() < 1.01


def _box_top_loops(geom):
    loops = [geom.rectangle_loop(1.6, 0.45, z=0.43)]
    for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        loops.append(geom.rectangle_loop(0.1, 0.1, z=0.43, center=(sx * 0.75, sy * 0.175)))
    return loops


def _min_distance_to(polys, xy: np.ndarray) -> float:
    union = shapely.union_all(polys)
    return float(shapely.distance(union, shapely.points(xy)).min())


def test_box_top_with_corner_holes_is_covered_and_footprint_stays_out_of_them(geom):
    loops = _box_top_loops(geom)
    pts, _area = geom.grid_samples((-0.8, -0.225), (0.8, 0.225), 0.01, z=0.43)
    holes = [shapely.Polygon(h[:, :2]) for h in loops[1:]]
    in_hole = shapely.contains_xy(shapely.union_all(holes), pts[:, 0], pts[:, 1])
    path = raster_path(pts[~in_hole], boundary=loops)
    assert path.direction == pytest.approx([1.0, 0.0, 0.0], abs=1e-9)
    # Rule: the footprint may not enter a hole, so every contact pose and every contact
    # segment keeps at least tool_radius from each hole.
    contact = path.positions[path.in_contact]
    assert _min_distance_to(holes, contact[:, :2]) >= R_TOOL * (1 - 1e-6)
    segs = path.contact_segments()
    lines = shapely.linestrings(segs[:, :, :2])
    assert float(shapely.distance(shapely.union_all(holes), lines).min()) >= R_TOOL * (1 - 1e-6)
    samples, sample_area = geom.grid_samples((-0.85, -0.275), (0.85, 0.275), 0.005, z=0.43)
    xy = samples[:, :2]
    target = (np.abs(xy[:, 0]) <= 0.8) & (np.abs(xy[:, 1]) <= 0.225)
    target &= ~shapely.contains_xy(shapely.union_all(holes), xy[:, 0], xy[:, 1])
    cov = coverage(path, samples, target, tool_radius=R_TOOL, area_per_point_m2=sample_area)
    assert cov.target_fraction >= 0.98


def test_a_pass_cut_by_an_interior_hole_lifts_over_it(geom):
    outer = geom.rectangle_loop(1.0, 0.4)
    hole = geom.rectangle_loop(0.2, 0.2)
    pts, _ = geom.grid_samples((-0.5, -0.2), (0.5, 0.2), 0.01)
    path = raster_path(pts, boundary=[outer, hole], approach_height_m=0.04)
    hole_poly = shapely.Polygon(hole[:, :2])
    assert _min_distance_to([hole_poly], path.positions[path.in_contact][:, :2]) >= R_TOOL * (
        1 - 1e-6
    )
    lifted = path.move == MOVE_KINDS.index("lift")
    assert lifted.any() and not path.in_contact[lifted].any()
    assert path.positions[lifted, 2] == pytest.approx(np.full(lifted.sum(), 0.04), abs=1e-9)
    # Some pass is split: one pass index, two segments on either side of the hole.
    on_pass = path.move == MOVE_KINDS.index("pass")
    split = [
        i
        for i in range(path.n_passes)
        if np.any(path.positions[on_pass & (path.pass_index == i), 0] < -0.1)
        and np.any(path.positions[on_pass & (path.pass_index == i), 0] > 0.1)
        and not np.any(np.abs(path.positions[on_pass & (path.pass_index == i), 0]) < 0.1)
    ]
    assert split


def test_keep_out_points_hold_the_footprint_off_the_box_protectors():
    workpieces = pytest.importorskip("workpieces")
    box = workpieces.get("box")
    s = box.sample_surface(0.006, seed=0)
    target = s.region == "top"
    protectors = s.region == "protectors"
    path = raster_path(s.points[target], keep_out=s.points[protectors])
    from scipy.spatial import cKDTree

    d, _ = cKDTree(s.points[protectors][:, :2]).query(path.positions[path.in_contact][:, :2])
    assert d.min() >= R_TOOL
    cov = coverage(
        path,
        s.points,
        target,
        tool_radius=R_TOOL,
        area_per_point_m2=s.area_per_point_m2,
        normals=s.normals,
    )
    assert cov.target_fraction >= 0.97
    assert path.direction == pytest.approx([1.0, 0.0, 0.0], abs=5e-3)


def test_a_bulge_of_the_outline_does_not_cut_the_edge_pass_into_scraps(geom):
    # A 1.6 x 0.45 m top whose crop bulges 1 cm out over 10 cm near one end (wider than the
    # smoothing removes): the bulge sets the region's bounds, and the edge pass placed from
    # them lay outside the tool centre's room along the straight rim, so it met the room only
    # near the bulge and fill passes sanded the rest of its length.
    top = shapely.box(-0.8, -0.225, 0.8, 0.225).union(shapely.box(0.5, -0.235, 0.6, -0.2))
    xy = np.asarray(top.exterior.coords)[:-1]
    ring = shapely.LinearRing(xy).segmentize(0.005)
    loop = np.c_[np.asarray(ring.coords)[:-1], np.zeros(len(ring.coords) - 1)]
    pts, _ = geom.grid_samples((-0.8, -0.225), (0.8, 0.225), 0.01)
    path = raster_path(pts, boundary=[loop])
    m = path.metrics
    assert m.n_fill_passes == 0 and m.n_passes == m.ideal_passes
    on_pass = path.move == MOVE_KINDS.index("pass")
    for i in range(path.n_passes):
        x = path.positions[on_pass & (path.pass_index == i), 0]
        assert x.max() - x.min() >= 1.6 - 2 * R_TOOL - 1e-6, i
    samples, area = geom.grid_samples((-0.85, -0.275), (0.85, 0.275), 0.005)
    target = shapely.contains_xy(top, samples[:, 0], samples[:, 1])
    cov = coverage(path, samples, target, tool_radius=R_TOOL, area_per_point_m2=area)
    assert cov.target_fraction >= 0.98


def test_on_a_wavy_mesh_the_pad_axis_follows_the_surface_under_its_footprint(rng):
    # A flat 0.6 x 0.4 m top reconstructed with 1 cm noise (as from an HMD map): the mesh's own
    # normals tilt by several degrees from vertex to vertex; a flat pad rests on the surface
    # under its whole disc, so its axis stays near the plane's normal.
    from scipy.spatial import Delaunay

    from segmentation import SurfaceMesh

    xy = np.c_[rng.uniform(-0.3, 0.3, 3000), rng.uniform(-0.2, 0.2, 3000)]
    mesh = SurfaceMesh.from_arrays(np.c_[xy, rng.normal(0, 0.01, 3000)], Delaunay(xy).simplices)
    if mesh.triangle_normals[:, 2].mean() < 0:
        mesh = SurfaceMesh.from_arrays(mesh.vertices, mesh.triangles[:, ::-1])
    path = raster_path(mesh.vertices, model=mesh)
    c = path.in_contact
    tilt = np.degrees(np.arccos(np.abs(path.normals[c][:, 2])))
    _, own = mesh.project(path.positions[c])
    own_tilt = np.degrees(np.arccos(np.abs(own[:, 2])))
    assert np.median(own_tilt) > 10.0  # the waves the pad does not follow
    assert np.median(tilt) < 2.0 and tilt.max() < 6.0


def test_chair_seat_area_is_covered_at_least_97_percent():
    workpieces = pytest.importorskip("workpieces")
    chair = workpieces.get("chair")
    s = chair.sample_surface(0.005, seed=1)
    target = s.region == chair.default_target
    path = raster_path(s.points[target])
    cov = coverage(
        path,
        s.points,
        target,
        tool_radius=R_TOOL,
        area_per_point_m2=s.area_per_point_m2,
        normals=s.normals,
    )
    assert cov.target_fraction >= 0.97
    assert np.all(path.normals[:, 2] > 0)  # the seat faces up


class _PlaneModel:
    def __init__(self, point, normal):
        self.point = np.asarray(point, float)
        self.normal = np.asarray(normal, float) / np.linalg.norm(normal)

    def project(self, points):
        d = (points - self.point) @ self.normal
        return points - d[:, None] * self.normal, np.tile(-self.normal, (len(points), 1))


class _HeightFieldModel:
    """A polynomial surface z = f(x, y), projected vertically (enough for the planner)."""

    def __init__(self, field):
        self.field = field

    def project(self, points):
        xy = points[:, :2]
        return np.column_stack([xy, self.field.z(xy)]), self.field.normal(xy)


def test_projection_onto_a_tilted_plane_model_puts_poses_on_it(rng):
    normal = np.array([0.2, -0.1, 1.0]) / np.linalg.norm([0.2, -0.1, 1.0])
    model = _PlaneModel([0.0, 0.0, 0.3], normal)  # its normal points down: must be flipped
    noisy = rng.uniform([-0.3, -0.2, 0.0], [0.3, 0.2, 0.0], size=(2000, 3))
    noisy, _ = model.project(noisy)
    noisy = noisy + rng.normal(0, 0.002, size=noisy.shape)
    path = raster_path(noisy, model=model)
    c = path.in_contact
    assert np.abs((path.positions[c] - model.point) @ normal).max() < 1e-12
    assert path.normals[c] == pytest.approx(np.tile(normal, (c.sum(), 1)), abs=1e-12)


def test_projection_onto_a_sphere_model_puts_poses_on_the_cap(rng):
    center, radius = np.array([0.0, 0.0, 0.0]), 0.3
    dirs = rng.normal(size=(20_000, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    cap = center + radius * dirs[dirs[:, 2] > np.cos(np.deg2rad(35))]
    path = raster_path(cap, model=SphereModel(center, radius))
    c = path.in_contact
    r = np.linalg.norm(path.positions[c] - center, axis=1)
    assert r == pytest.approx(np.full(c.sum(), radius), abs=1e-12)
    radial = (path.positions[c] - center) / radius
    assert np.einsum("ij,ij->i", path.normals[c], radial) == pytest.approx(np.ones(c.sum()))


def test_projection_onto_a_polynomial_model_puts_poses_on_it(rng, geom):
    field = geom.HeightField(a=-1.0, b=0.7)  # a saddle
    pts, _ = field.sample(np.array([-0.2, -0.2]), np.array([0.2, 0.2]), 3000, rng)
    path = raster_path(pts, model=_HeightFieldModel(field))
    c = path.in_contact
    assert path.positions[c, 2] == pytest.approx(field.z(path.positions[c, :2]), abs=1e-12)
    normals = field.normal(path.positions[c, :2])
    assert np.einsum("ij,ij->i", path.normals[c], normals) == pytest.approx(np.ones(c.sum()))


@pytest.mark.parametrize("name", ["plane", "sphere", "poly2"])
def test_segmentation_models_are_projected_onto(name, rng, geom):
    segmentation = pytest.importorskip("segmentation")
    if name == "sphere":
        dirs = rng.normal(size=(8000, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        pts = 0.25 * dirs[dirs[:, 2] > 0.85]
    elif name == "plane":
        pts = np.column_stack([rng.uniform(-0.3, 0.3, (2000, 2)), np.full(2000, 0.1)])
    else:
        pts, _ = geom.HeightField(a=0.8, b=0.4).sample(
            np.array([-0.2, -0.15]), np.array([0.2, 0.15]), 2000, rng
        )
    model = segmentation.get_primitive(name).fit(pts)
    assert model is not None
    path = raster_path(pts, model=model)
    assert model.distance(path.positions[path.in_contact]).max() < 1e-6


def test_same_input_gives_the_same_path_whatever_the_point_order(rng, geom):
    pts, _ = geom.HeightField().sample(np.array([-0.2, -0.15]), np.array([0.2, 0.15]), 2500, rng)
    a = raster_path(pts)
    b = raster_path(pts[rng.permutation(len(pts))])
    assert len(a) == len(b)
    assert np.allclose(a.positions, b.positions, atol=1e-9)
    assert np.array_equal(a.pass_index, b.pass_index)
    assert np.allclose(a.direction, b.direction, atol=1e-12)


def test_tool_path_round_trips_through_json_and_adds_up(geom):
    pts, _ = geom.grid_samples((-0.3, -0.2), (0.3, 0.2), 0.01, z=0.1)
    path = raster_path(pts, feed_m_s=0.08, approach_height_m=0.05)
    again = ToolPath.from_dict(json.loads(json.dumps(path.to_dict())))
    for name in ("positions", "normals", "tangents", "pass_index", "in_contact", "move"):
        assert np.array_equal(getattr(path, name), getattr(again, name))
    assert again.feed_m_s == 0.08 and again.length_m == pytest.approx(path.length_m)
    steps = np.linalg.norm(np.diff(path.positions, axis=0), axis=1)
    assert path.length_m == pytest.approx(steps.sum())
    assert path.duration_s == pytest.approx(steps.sum() / 0.08)
    top, first = path.approach
    assert first == pytest.approx(path.positions[path.in_contact][0])
    assert top == pytest.approx(first + 0.05 * path.normals[0])
    last, up = path.retract
    assert up - last == pytest.approx(0.05 * path.normals[-1])
    assert not path.in_contact[0] and not path.in_contact[-1]
    assert np.allclose(np.linalg.norm(path.tangents, axis=1), 1.0)
    with pytest.raises(ValueError, match="read-only"):
        path.positions[0, 0] = 1.0


# --- bad input (issue 3, section 4) ---------------------------------------------------------


def test_region_too_small_for_one_pass_raises(geom):
    pts, _ = geom.grid_samples((-0.3, -0.04), (0.3, 0.04), 0.005)
    with pytest.raises(PlanningError, match=r"region too small for one pass: .*0\.08\d* m wide"):
        raster_path(pts, boundary=[geom.rectangle_loop(0.6, 0.08)])


def test_an_open_boundary_chain_is_closed_and_noted(geom):
    # A U-shaped polyline: three sides of a rectangle, densely sampled, the fourth missing.
    # It is closed by a straight line, so the region is the whole rectangle.
    t = np.linspace(0, 1, 50)[:, None]
    a, b, c, d = geom.rectangle_loop(0.6, 0.4)
    loop = np.concatenate([a + t * (b - a), b + t * (c - b), c + t * (d - c)])
    pts, _ = geom.grid_samples((-0.3, -0.2), (0.3, 0.2), 0.01)
    path = raster_path(pts, boundary=[loop])
    closed = raster_path(pts, boundary=[geom.rectangle_loop(0.6, 0.4)])
    assert any("open chain" in n for n in path.notes) and not closed.notes
    np.testing.assert_allclose(path.positions, closed.positions, atol=1e-9)
    assert path.metrics.target_area_m2 == pytest.approx(0.6 * 0.4)


def test_boundary_artefacts_give_a_valid_region_not_an_error(geom):
    pts, _ = geom.grid_samples((-0.3, -0.2), (0.3, 0.2), 0.01)
    outer = geom.rectangle_loop(0.6, 0.4)
    # A self-intersecting (bow-tie) loop: made valid, its two triangular lobes (each 0.06 m²).
    bowtie = outer[[0, 2, 1, 3]]
    path = raster_path(pts, boundary=[bowtie])
    assert any("not a simple polygon" in n for n in path.notes)
    assert path.metrics.target_area_m2 == pytest.approx(2 * 0.5 * 0.6 * 0.2, rel=1e-6)
    # A "hole" outside the outer loop is a separate piece (even-odd rule); 1 cm² is dropped.
    far_hole = geom.rectangle_loop(0.01, 0.01, center=(2.0, 2.0))
    path = raster_path(pts, boundary=[outer, far_hole])
    assert [d.area_m2 for d in path.dropped_pieces] == pytest.approx([1e-4])
    assert path.dropped_pieces[0].centroid == pytest.approx((2.0, 2.0, 0.0), abs=1e-9)
    assert path.metrics.n_pieces == 1 and path.metrics.target_area_m2 == pytest.approx(0.24)
    # A loop with fewer than 3 distinct points is left out, with a note.
    path = raster_path(pts, boundary=[outer, outer[:2]])
    assert any("boundary[1] has 2 distinct points" in n for n in path.notes)
    # Wrong arrays are the caller's mistake and still raise, naming the loop.
    with pytest.raises(
        PlanningError, match=r"boundary\[1\] must have shape \(N, 3\); got \(4, 2\)"
    ):
        raster_path(pts, boundary=[outer, np.zeros((4, 2))])
    with pytest.raises(PlanningError, match="enclose no area"):
        raster_path(pts, boundary=[outer[:2]])
    with pytest.raises(PlanningError, match="at least the outer loop"):
        raster_path(pts, boundary=[])


def test_tool_path_with_nan_poses_names_the_first_bad_index(geom):
    pts, _ = geom.grid_samples((-0.3, -0.2), (0.3, 0.2), 0.01)
    data = raster_path(pts).to_dict()
    data["positions"][7][1] = float("nan")
    data["positions"][9][0] = float("nan")
    with pytest.raises(
        PlanningError,
        match=r"ToolPath positions must be finite; got 2 non-finite values \(first at row 7\)",
    ):
        ToolPath.from_dict(data)


def test_tool_path_refuses_no_poses_and_normals_of_another_length(geom):
    pts, _ = geom.grid_samples((-0.3, -0.2), (0.3, 0.2), 0.01)
    data = raster_path(pts).to_dict()
    empty = {k: [] if isinstance(v, list) and k != "direction" else v for k, v in data.items()}
    with pytest.raises(
        PlanningError, match=r"^ToolPath positions must contain at least 1 point; got 0$"
    ):
        ToolPath.from_dict(empty)
    k = len(data["positions"])
    short = dict(data, normals=data["normals"][:-1])
    with pytest.raises(
        PlanningError, match=rf"^ToolPath normals must have shape \({k}, 3\); got \({k - 1}, 3\)$"
    ):
        ToolPath.from_dict(short)


def test_tool_path_checks_shapes_units_and_feed(geom):
    pts, _ = geom.grid_samples((-0.3, -0.2), (0.3, 0.2), 0.01)
    data = raster_path(pts).to_dict()
    bad = dict(data, normals=[[0.0, 0.0, 2.0]] * len(data["normals"]))
    with pytest.raises(PlanningError, match="normals must be unit vectors; pose 0"):
        ToolPath.from_dict(bad)
    with pytest.raises(PlanningError, match="feed_m_s must be > 0"):
        ToolPath.from_dict(dict(data, feed_m_s=0.0))
    with pytest.raises(PlanningError, match=r"move\[0\] is 'hover'"):
        ToolPath.from_dict(dict(data, move=["hover", *data["move"][1:]]))
    with pytest.raises(PlanningError, match="missing keys"):
        ToolPath.from_dict({"positions": data["positions"]})


class _NoProject:
    pass


class _NanModel:
    def project(self, points):
        out = points.copy()
        out[3] = np.nan
        return out, np.tile([0.0, 0.0, 1.0], (len(points), 1))


class _WrongShapeModel:
    def project(self, points):
        return points[:, :2], np.tile([0.0, 0.0, 1.0], (len(points), 1))


class _FailingModel:
    def project(self, points):
        raise ValueError("outside the fitted patch")


@pytest.mark.parametrize(
    ("model", "message"),
    [
        (_NoProject(), r"model must have a method project\(points .*got _NoProject"),
        (_NanModel(), r"_NanModel.project returned non-finite points at index 3"),
        (_WrongShapeModel(), r"_WrongShapeModel.project returned points of shape \(\d+, 2\)"),
        (_FailingModel(), r"_FailingModel.project failed .*outside the fitted patch"),
    ],
)
def test_model_the_planner_cannot_project_onto_raises(model, message, geom):
    pts, _ = geom.grid_samples((-0.3, -0.2), (0.3, 0.2), 0.01)
    with pytest.raises(PlanningError, match=message):
        raster_path(pts, model=model)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"tool_radius": 0.0}, "tool_radius must be a finite number > 0; got 0.0"),
        ({"overlap": 1.0}, r"overlap must be in \[0, 1\); got 1.0"),
        ({"feed_m_s": -1.0}, "feed_m_s must be a finite number > 0; got -1.0"),
        ({"point_spacing_m": float("nan")}, "point_spacing_m must be a finite number > 0"),
        ({"approach_height_m": 0.0}, "approach_height_m must be a finite number > 0"),
        ({"keep_out": np.zeros((3, 2))}, r"keep_out must have shape \(N, 3\)"),
        ({"surface_normals": np.zeros((2, 3))}, "surface_normals must have the shape of surface_p"),
    ],
)
def test_bad_parameters_raise(kwargs, message, geom):
    pts, _ = geom.grid_samples((-0.3, -0.2), (0.3, 0.2), 0.01)
    with pytest.raises(PlanningError, match=message):
        raster_path(pts, **kwargs)


@pytest.mark.parametrize(
    ("points", "message"),
    [
        (np.zeros((10, 2)), r"surface_points must have shape \(N, 3\); got \(10, 2\)"),
        (
            np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, np.inf]]),
            r"1 non-finite value \(first at row 2\)",
        ),
        (np.zeros((2, 3)), "^surface_points must contain at least 3 points; got 2$"),
        (np.column_stack([np.linspace(0, 1, 20)] * 3), "collinear"),
    ],
)
def test_bad_surface_points_raise(points, message):
    with pytest.raises(PlanningError, match=message):
        raster_path(points)


def test_planning_error_is_a_value_error():
    assert issubclass(PlanningError, ValueError)


def test_box_outline_without_holes_and_no_overrun_keeps_the_footprint_off_the_protectors():
    # The crop gives the top's outline as one loop (notches, not holes): with
    # edge_overrun_m=0 the footprint stays inside it, so it never reaches the protectors.
    workpieces = pytest.importorskip("workpieces")
    box = workpieces.get("box")
    footprint = box.regions["top"].footprint
    outline = np.asarray(footprint.exterior.coords)[:-1]
    loop = np.column_stack([outline, np.full(len(outline), 0.43)])
    s = box.sample_surface(0.006, seed=2)
    target = s.region == "top"
    path = raster_path(s.points[target], boundary=[loop], edge_overrun_m=0.0)
    protectors = []
    for part in box.parts:
        if part.name.startswith("protector"):
            c, half = np.asarray(part.center[:2]), np.asarray(part.size[:2]) / 2
            protectors.append(shapely.box(*(c - half), *(c + half)))
    assert len(protectors) == 4
    contact = path.positions[path.in_contact]
    # The inset outline's arcs around reflex corners are polygons inscribed in the true arcs
    # (16 segments a quarter circle), so a pass end may come up to R (1 - cos(pi / 64)) closer.
    assert _min_distance_to(protectors, contact[:, :2]) >= R_TOOL * np.cos(np.pi / 64) - 1e-9
    cov = coverage(
        path,
        s.points,
        target,
        tool_radius=R_TOOL,
        area_per_point_m2=s.area_per_point_m2,
        normals=s.normals,
    )
    assert cov.target_fraction >= 0.97
    # Nothing outside the top is touched but the protectors' faces at the notch edges.
    assert cov.off_target_area_m2 < 0.002


def test_edge_overrun_must_be_between_zero_and_the_tool_radius(geom):
    pts, _ = geom.grid_samples((-0.3, -0.2), (0.3, 0.2), 0.01)
    with pytest.raises(PlanningError, match=r"edge_overrun_m must be in \[0, tool_radius"):
        raster_path(pts, edge_overrun_m=0.1)


def test_a_surface_mesh_and_its_boundary_loops_plan_like_the_pipeline(geom, rng):
    # segmentation's SurfaceMesh as the model and its boundary loops as the boundary, as
    # `surfstudy pipeline` chains them (mesh -> crop -> boundary_loops -> raster_path).
    segmentation = pytest.importorskip("segmentation")
    field = geom.HeightField()
    xs, ys = np.linspace(-0.2, 0.2, 41), np.linspace(-0.15, 0.15, 31)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    vertices = np.column_stack([xy, field.z(xy)])
    idx = np.arange(len(xy)).reshape(len(xs), len(ys))
    a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    triangles = np.concatenate(
        [np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]
    )
    mesh = segmentation.SurfaceMesh.from_arrays(vertices, triangles)
    loops = segmentation.boundary_loops(mesh)
    assert len(loops) == 1
    path = raster_path(mesh.vertices, boundary=loops, model=mesh)
    assert mesh.distance(path.positions[path.in_contact]).max() < 1e-6
    samples, normals = field.sample(np.array([-0.3, -0.25]), np.array([0.3, 0.25]), 30_000, rng)
    target = np.all(np.abs(samples[:, :2]) <= [0.2, 0.15], axis=1)
    area = field.area(np.array([-0.3, -0.25]), np.array([0.3, 0.25])) / len(samples)
    cov = coverage(
        path, samples, target, tool_radius=R_TOOL, area_per_point_m2=area, normals=normals
    )
    assert cov.target_fraction >= 0.97


def test_square_region_direction_follows_the_documented_rule(geom, rng):
    # An exact square: the spread is isotropic, so the near-square rule falls back to the
    # world x axis projected on the plane; the result does not depend on the point order.
    theta = np.deg2rad(25.0)
    local = rng.uniform(-0.2, 0.2, size=(3000, 2))
    pts = np.column_stack([local, np.zeros(len(local))]) @ geom.rotation_z(theta).T
    loop = geom.rectangle_loop(0.4, 0.4) @ geom.rotation_z(theta).T
    a = raster_path(pts, boundary=[loop])
    b = raster_path(pts[rng.permutation(len(pts))], boundary=[loop])
    assert a.direction == pytest.approx([np.cos(theta), np.sin(theta), 0.0], abs=1e-9)
    assert np.allclose(a.positions, b.positions, atol=1e-9)


def test_narrow_strip_of_points_is_too_small_for_one_pass(geom):
    pts, _ = geom.grid_samples((-0.4, -0.04), (0.4, 0.04), 0.005)
    with pytest.raises(PlanningError, match="region too small for one pass"):
        raster_path(pts)


def test_sparse_noisy_hmd_scan_of_the_chair_seat_is_still_covered():
    workpieces = pytest.importorskip("workpieces")
    chair = workpieces.get("chair")
    scan = chair.scan("hmd", seed=0)
    seat = scan.points[scan.region == chair.default_target]
    path = raster_path(seat)
    truth = chair.sample_surface(0.005, seed=3)
    target = truth.region == chair.default_target
    cov = coverage(
        path,
        truth.points,
        target,
        tool_radius=R_TOOL,
        area_per_point_m2=truth.area_per_point_m2,
        normals=truth.normals,
    )
    assert cov.target_fraction >= 0.97


# --- issue 7: raster quality, pieces, size guard ---------------------------------------------


def _lines(path):
    """Per pass segment: (offset across the raster, start, end along it), plane z = const."""
    d = path.direction[:2]
    w = np.array([-d[1], d[0]])
    out = []
    for k in np.unique(path.pass_index[path.pass_index >= 0]):
        p = path.positions[path.pass_index == k][:, :2]
        out.append((float(np.median(p @ w)), float((p @ d).min()), float((p @ d).max())))
    return out


def test_box_top_raster_meets_the_quality_goals_with_keep_out_protectors(geom):
    # The box top (1.6 x 0.45 m) with its four protectors as keep-out points, as the task
    # model plans it: 5 evenly spaced lines (closed form), each run once, the links between
    # passes either short steps on the surface or lifts, contact length near area / spacing.
    workpieces = pytest.importorskip("workpieces")
    box = workpieces.get("box")
    s = box.sample_surface(0.006, seed=0)
    path = raster_path(s.points[s.region == "top"], keep_out=s.points[s.region == "protectors"])
    m = path.metrics
    edge = R_TOOL * (1 - 0.5 * 0.2)
    n = int(np.ceil((0.45 - 2 * edge) / path.spacing_m)) + 1
    assert m.ideal_passes == n == 5
    assert m.gap_max_m - m.gap_min_m <= 0.005 and m.gap_max_m <= path.spacing_m
    assert m.gap_min_m == pytest.approx((0.45 - 2 * edge) / (n - 1), abs=0.006)
    assert m.repeated_lines == 0
    assert abs(m.contact_length_ratio - 1.0) <= 0.15
    # No pass line is run twice, measured on the poses (independently of the metrics).
    lines = _lines(path)
    for i, (y, a0, a1) in enumerate(lines):
        for y2, b0, b1 in lines[i + 1 :]:
            assert abs(y - y2) > 1e-6 or a1 <= b0 + 1e-6 or b1 <= a0 + 1e-6
    # Every move in contact between passes is a step to a neighbouring line, never a diagonal.
    transition = MOVE_KINDS.index("transition")
    starts = np.flatnonzero(np.diff((path.move == transition).astype(int)) == 1) + 1
    for st in starts:
        end = st
        while path.move[end] == transition:
            end += 1
        step = np.linalg.norm(path.positions[end, :2] - path.positions[st - 1, :2])
        assert step <= 1.5 * path.spacing_m + 1e-9
    cov = coverage(
        path,
        s.points,
        s.region == "top",
        tool_radius=R_TOOL,
        area_per_point_m2=s.area_per_point_m2,
        normals=s.normals,
    )
    assert cov.target_fraction >= 0.97


def test_two_separate_patches_are_planned_each_and_a_sliver_piece_is_dropped(geom):
    left = geom.rectangle_loop(0.4, 0.3, center=(-0.4, 0.0))
    right = geom.rectangle_loop(0.4, 0.3, center=(0.4, 0.0))
    crumb = geom.rectangle_loop(0.02, 0.02, center=(0.0, 0.5))  # 4 cm² < 5 % of 123 cm²
    pts = np.vstack(
        [geom.grid_samples((cx - 0.2, -0.15), (cx + 0.2, 0.15), 0.01)[0] for cx in (-0.4, 0.4)]
    )
    path = raster_path(pts, boundary=[left, right, crumb])
    assert path.metrics.n_pieces == 2
    assert path.metrics.target_area_m2 == pytest.approx(2 * 0.12)
    (dropped,) = path.dropped_pieces
    assert dropped.area_m2 == pytest.approx(4e-4) and "smaller than" in dropped.reason
    assert dropped.centroid == pytest.approx((0.0, 0.5, 0.0), abs=1e-9)
    contact = path.positions[path.in_contact]
    assert not (np.abs(contact[:, 0]) < 0.2 - 1e-9).any()  # nothing between the patches
    lifts = path.positions[path.move == MOVE_KINDS.index("lift")]
    assert (np.abs(lifts[:, 0]) < 0.2).any()  # the move across the gap is lifted
    # Each patch alone gives the same passes as part of the pair.
    alone = raster_path(pts[pts[:, 0] < 0], boundary=[left])
    assert alone.metrics.n_passes * 2 == path.metrics.n_passes
    data = path.to_dict()
    again = type(path).from_dict(data)
    assert again.metrics == path.metrics and again.dropped_pieces == path.dropped_pieces


def test_a_narrow_region_raises_the_structured_error(geom):
    pts, _ = geom.grid_samples((-0.3, -0.04), (0.3, 0.04), 0.005)
    with pytest.raises(planning.RegionTooSmallError) as info:
        raster_path(pts, boundary=[geom.rectangle_loop(0.6, 0.08)])
    err = info.value
    assert err.width_m == pytest.approx(0.08, abs=1e-3)  # the largest inscribed circle
    assert err.needed_width_m == pytest.approx(2 * R_TOOL * (1 - 0.2))
    assert err.tool_radius_m == R_TOOL and err.area_m2 == pytest.approx(0.048)


def test_a_cloud_in_millimetres_is_refused_quickly_naming_its_extent(geom):
    pts, _ = geom.grid_samples((-300, -200), (300, 200), 10.0)
    with pytest.raises(PlanningError, match=r"spans 600 x 400 m .*is the cloud in metres"):
        raster_path(pts, boundary=[geom.rectangle_loop(600, 400)])
    with pytest.raises(PlanningError, match=r"surface_points span .* cells .*in metres"):
        raster_path(np.vstack([pts[:, :] / 1000, [[500.0, 500.0, 0.0]]]))


def test_the_local_fit_in_chunks_equals_the_fit_in_one_go(monkeypatch):
    from planning import surface
    from planning.frame import fit_plane_frame

    rng = np.random.default_rng(0)
    xy = rng.uniform(-1, 1, (3000, 2))
    pts = np.c_[xy, 0.1 * xy[:, 0] ** 2]
    projector = surface.SurfaceProjector(fit_plane_frame(pts), pts)
    q = rng.uniform(-0.5, 0.5, (2507, 2))
    monkeypatch.setattr(surface, "FIT_CHUNK", 1000)
    h_chunked, n_chunked = projector.local_fit(q)
    monkeypatch.setattr(surface, "FIT_CHUNK", 10**9)
    h_whole, n_whole = projector.local_fit(q)
    np.testing.assert_array_equal(h_chunked, h_whole)
    np.testing.assert_array_equal(n_chunked, n_whole)
