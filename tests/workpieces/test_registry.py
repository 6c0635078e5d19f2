"""The registry, and one test over every registered workpiece for determinism and the contract."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import workpieces
from workpieces import Region, Scan, SensorProfile, SurfaceSample, Workpiece, WorkpieceError


def test_names_are_the_three_workpieces_of_the_paper():
    assert workpieces.names() == ("box", "chair", "test_object")


def test_unknown_workpiece_lists_the_known_ones():
    with pytest.raises(
        WorkpieceError, match=r"unknown workpiece 'table'; known: box, chair, test_object"
    ):
        workpieces.get("table")


def test_workpiece_error_is_a_value_error():
    with pytest.raises(ValueError):
        workpieces.get("table")


def test_register_refuses_a_taken_name():
    with pytest.raises(
        WorkpieceError, match=r"workpiece 'box' is already registered; known: box, chair"
    ):
        workpieces.register("box", lambda: workpieces.get("box"))


def test_every_public_name_is_exported():
    for name in workpieces.__all__:
        assert hasattr(workpieces, name), name


@pytest.mark.parametrize("name", workpieces.names())
def test_workpiece_conforms_to_the_contract(name):
    wp = workpieces.get(name)
    assert isinstance(wp, Workpiece) and wp.name == name
    assert len(wp.size_m) == 3 and all(isinstance(s, float) and s > 0 for s in wp.size_m)
    assert wp.parts and all(isinstance(p, workpieces.Part) for p in wp.parts)
    assert all(isinstance(r, Region) and r.name == k for k, r in wp.regions.items())
    assert wp.targets and wp.default_target in wp.targets
    assert set(wp.targets) | set(wp.excluded) == set(wp.regions)
    for region in wp.regions:
        assert wp.smooth_surface(region) in wp.regions
        assert wp.region_area_m2(region) > 0.0
    v, t, part = wp.mesh()
    assert v.shape[1] == 3 and v.dtype == np.float64
    assert t.shape[1] == 3 and np.issubdtype(t.dtype, np.integer) and t.max() < len(v)
    assert part.shape == (len(t),) and set(np.unique(part)) == set(range(len(wp.parts)))
    # Each part's mesh is closed and outward: its signed volume is positive.
    p = v[t]
    vol = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])) / 6.0
    assert all(vol[part == i].sum() > 0 for i in range(len(wp.parts)))

    sample = wp.sample_surface(0.01, seed=0)
    assert isinstance(sample, SurfaceSample)
    n = len(sample.points)
    assert sample.points.shape == (n, 3) and sample.normals.shape == (n, 3)
    assert sample.region.shape == (n,) and sample.region.dtype == object
    assert set(sample.region) <= set(wp.regions) | {""}
    np.testing.assert_allclose(np.linalg.norm(sample.normals, axis=1), 1.0, atol=1e-9)
    assert sample.area_per_point_m2 == pytest.approx(1e-4, rel=0.02)

    labels = wp.labels(sample.points)
    assert labels.shape == (n,) and set(labels) <= {"target", "excluded", "other"}
    assert wp.region_mask(sample.points, wp.default_target).dtype == bool

    scan = wp.scan("hmd", seed=0)
    assert isinstance(scan, Scan) and isinstance(scan.sensor, SensorProfile)
    m = len(scan.points)
    assert (
        scan.points.shape == (m, 3) and scan.normals.shape == (m, 3) and scan.region.shape == (m,)
    )
    assert np.all(np.isfinite(scan.points))
    assert scan.labels().shape == (m,)

    contacts = wp.sample_contacts(wp.default_target, 5, seed=0)
    assert contacts.shape == (5, 3) and contacts.dtype == np.float64


@pytest.mark.parametrize("name", workpieces.names())
def test_workpiece_is_deterministic_for_a_seed(name):
    wp = workpieces.get(name)
    a, b = wp.sample_surface(0.01, seed=3), wp.sample_surface(0.01, seed=3)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.region, b.region)
    assert not np.array_equal(a.points, wp.sample_surface(0.01, seed=4).points)
    s1, s2 = wp.scan("hmd", seed=5), wp.scan("hmd", seed=5)
    np.testing.assert_array_equal(s1.points, s2.points)
    np.testing.assert_array_equal(s1.normals, s2.normals)
    np.testing.assert_array_equal(s1.region, s2.region)
    for region in wp.targets:
        np.testing.assert_array_equal(
            wp.sample_contacts(region, 6, seed=9), wp.sample_contacts(region, 6, seed=9)
        )


@pytest.mark.parametrize("name", workpieces.names())
def test_a_fresh_build_gives_the_same_ground_truth(name):
    # The registry shares one instance; building anew must not change anything seeded.
    fresh = workpieces.registry._FACTORIES[name]()
    shared = workpieces.get(name)
    np.testing.assert_array_equal(
        fresh.scan("hmd", seed=1).points, shared.scan("hmd", seed=1).points
    )
    np.testing.assert_array_equal(
        fresh.sample_contacts(fresh.default_target, 4, seed=2),
        shared.sample_contacts(shared.default_target, 4, seed=2),
    )


def test_region_rejects_an_unknown_kind():
    with pytest.raises(
        WorkpieceError, match=r"region 'r': kind must be 'target' or 'excluded'; got 'other'"
    ):
        Region("r", "other", "", "r")  # type: ignore[arg-type]


def test_workpiece_rejects_a_region_on_a_missing_part():
    box = workpieces.get("box")
    bad = dataclasses.replace(box.regions["top"], faces=(("lid", "top"),))
    with pytest.raises(
        WorkpieceError, match=r"unknown part 'lid' of region 'top'; known: body, protector_0"
    ):
        Workpiece("x", box.size_m, box.parts, [bad], "top", box.viewpoints)


def test_workpiece_rejects_a_default_target_that_is_excluded():
    box = workpieces.get("box")
    with pytest.raises(
        WorkpieceError, match=r"unknown default target 'protectors' of workpiece 'x'; known: top"
    ):
        Workpiece(
            "x", box.size_m, box.parts, list(box.regions.values()), "protectors", box.viewpoints
        )


def test_tools_share_one_definition_and_name_their_default():
    import pytest

    import workpieces

    assert workpieces.tool_names() == ("orbital125", "detail50")
    big, small = workpieces.get_tool("orbital125"), workpieces.get_tool("detail50")
    assert big.pad_radius_m == pytest.approx(0.0625) and small.pad_radius_m == pytest.approx(0.025)
    assert big.label == "Ø125 mm random-orbit sander"
    assert workpieces.get("test_object").default_tool == "detail50"
    assert workpieces.get("box").default_tool == workpieces.DEFAULT_TOOL == "orbital125"
    with pytest.raises(workpieces.ToolError, match="unknown tool 'x'; known tools: orbital125"):
        workpieces.get_tool("x")
    with pytest.raises(workpieces.ToolError, match="pad_diameter_m must be > 0"):
        workpieces.Tool("bad", "pad", 0.0, 0.01, 0.1, 0.1, 0.05, 1.0, 10.0)
