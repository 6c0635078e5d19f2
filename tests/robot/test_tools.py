"""The cell carries a workpieces.Tool: geometry, masses, force limit; detail50 validates and demonstrates."""

from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pytest
from toolpaths import line_path

import planning
import robot
import workpieces


@pytest.fixture(scope="module")
def detail_cell() -> robot.WorkCell:
    # the test object's default tool is the detail pad; placed for its flat top
    return robot.build_cell(workpieces.get("test_object"), target="flat_top")


def _pad(cell: robot.WorkCell) -> tuple[float, float]:
    radius, half_height = cell.model.geom_size[cell.ids.pad_geom][:2]
    return float(radius), float(half_height)


def test_the_cell_takes_the_workpiece_s_default_tool(detail_cell, chair_cell):
    d50 = workpieces.TOOLS["detail50"]
    assert detail_cell.tool.name == "detail50" and detail_cell.tool.tool == d50
    assert _pad(detail_cell) == pytest.approx((0.025, 0.004))  # Ø50 mm, 8 mm thick
    assert chair_cell.tool.name == workpieces.DEFAULT_TOOL == "orbital125"
    assert _pad(chair_cell) == pytest.approx((0.0625, 0.005))


def test_tool_body_mass_and_length_come_from_the_tool(detail_cell):
    m, ids, t = detail_cell.model, detail_cell.ids, workpieces.TOOLS["detail50"]
    # everything below the sensor's measuring plane: sander body + pad
    assert m.body_mass[ids.tool_body] == pytest.approx(t.body_mass_kg + t.pad_mass_kg)
    sander = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "sander_geom")
    assert m.geom_size[sander][:2] == pytest.approx([t.body_radius_m, t.body_height_m / 2])
    # flange face (handle body origin) to pad face: sensor + sander body + pad, along the axis
    detail_cell.reset()
    d = detail_cell.data
    flange_to_pad = np.linalg.norm(d.site_xpos[ids.pad_site] - d.xpos[ids.handle_body])
    sensor = robot.TOOL.sensor_height_m
    assert flange_to_pad == pytest.approx(sensor + t.body_height_m + t.pad_thickness_m)
    assert detail_cell.tool.length_m == pytest.approx(flange_to_pad)


def test_naming_the_default_tool_builds_the_same_model():
    wp = workpieces.get("chair")
    by_name = robot.build_cell(wp, tool="orbital125")
    by_tool = robot.build_cell(wp, tool=workpieces.TOOLS["orbital125"])
    default = robot.build_cell(wp)
    for cell in (by_name, by_tool):
        assert cell.base_pose == default.base_pose
        np.testing.assert_array_equal(cell.model.geom_size, default.model.geom_size)
        np.testing.assert_array_equal(cell.model.body_mass, default.model.body_mass)
        np.testing.assert_array_equal(cell.q_home, default.q_home)


def test_a_custom_tool_record_is_used_as_given():
    big = dataclasses.replace(
        workpieces.TOOLS["orbital125"], name="orbital150", pad_diameter_m=0.15
    )
    cell = robot.build_cell(workpieces.get("chair"), tool=big)
    assert cell.tool.name == "orbital150" and _pad(cell)[0] == pytest.approx(0.075)


def test_an_unknown_tool_is_an_error_listing_the_known_ones():
    with pytest.raises(
        robot.RobotError, match=r"unknown tool 'sponge'; known tools: orbital125, detail50"
    ):
        robot.build_cell(workpieces.get("chair"), tool="sponge")


def test_the_sensor_removes_the_detail_tool_s_own_weight(detail_cell):
    # In free air under gravity compensation the external force on the tool is zero: the
    # sensor's load compensation uses the cell's tool mass (0.53 kg), not the default's (1 kg,
    # which would leave 4.6 N).
    cell = detail_cell
    cell.reset()
    for _ in range(50):
        robot.gravity_compensation(cell)
        mujoco.mj_step(cell.model, cell.data)
    assert cell.data.ncon == 0
    assert np.linalg.norm(robot.sensor_contact_force(cell)) < 0.05


def test_a_force_above_the_tool_s_maximum_is_refused_naming_both(detail_cell):
    path = line_path([[-0.07, -0.065, 0.10]])
    with pytest.raises(
        robot.RobotError,
        match=r"force_n 30 N is more than the Ø50 mm detail sanding pad \(detail50\) takes: "
        r"its maximum is 25 N",
    ):
        robot.validate(detail_cell, path, force_n=30.0, target="flat_top")
    # the same force is fine for the big sander (max 60 N) -- checked without running: the
    # limit is the tool's, not a constant
    assert robot.ToolSpec.of("orbital125").max_force_n == 60.0 > 30.0


@pytest.fixture(scope="module")
def flat_top_path():
    wp = workpieces.get("test_object")
    s = wp.sample_surface(0.005, seed=0)
    return planning.raster_path(s.points[s.mask("flat_top")], tool_radius=0.025)


def test_a_detail_pad_path_on_the_flat_top_validates_ok(detail_cell, flat_top_path):
    r = robot.validate(detail_cell, flat_top_path, force_n=10.0, target="flat_top")
    assert r.ok and r.failed_checks == () and r.tool == "detail50"
    assert r.force_mean_n == pytest.approx(10.0, abs=0.3)
    assert 8.0 < r.force_min_n <= r.force_max_n < 12.5
    assert r.contact_fraction > 0.98
    assert r.tracking_error_mean_m < 0.004 and r.tracking_error_max_m < 0.01
    # Independent expectation: the planned path's own coverage with the 25 mm pad radius.
    s = detail_cell.dense_samples(0.005)
    planned = planning.coverage(
        flat_top_path,
        s.points,
        s.mask("flat_top"),
        tool_radius=0.025,
        area_per_point_m2=s.area_per_point_m2,
        normals=s.normals,
    )
    assert r.coverage >= 0.95 and r.coverage == pytest.approx(planned.target_fraction, abs=0.02)
    assert json.loads(json.dumps(r.to_dict()))["tool"] == "detail50"


def test_the_detail_pad_s_compliance_tracks_force_and_sinks_a_few_millimetres(detail_cell):
    # A press held on the flat top (z = 0.10): the F/T force follows the command within 1.5 N
    # and the compliant pad sinks a few millimetres, more for a harder press.
    x = np.linspace(-0.09, -0.05, 9)
    path = line_path(np.column_stack([x, np.full(9, -0.065), np.full(9, 0.10)]))
    sink = []
    for force in (5.0, 10.0, 20.0):
        r = robot.validate(detail_cell, path, force_n=force, target="flat_top")
        assert r.ok
        assert r.force_mean_n == pytest.approx(force, abs=0.2)
        assert force - 1.5 < r.force_min_n <= r.force_max_n < force + 1.5
        sink.append(0.10 - float(detail_cell.data.site_xpos[detail_cell.ids.pad_site][2]))
    assert 0.0005 < sink[0] < sink[1] < sink[2] < 0.006


def test_a_detail_pad_demonstration_records_contacts_on_the_flat_top(detail_cell):
    x = np.linspace(-0.11, -0.03, 5)
    stroke = robot.Stroke(
        np.column_stack([x, np.full(5, -0.065), np.full(5, 0.10)]), press_force_n=8.0
    )
    demo = robot.record_demonstration(detail_cell, [stroke], seed=0)
    assert len(demo) > 20
    assert set(detail_cell.region_at(demo.points)) == {"flat_top"}
    assert np.median(demo.forces) == pytest.approx(8.0, abs=0.6)
    np.testing.assert_allclose(np.median(demo.solver_forces), np.median(demo.forces), atol=0.3)
    np.testing.assert_allclose(demo.points[:, 1], -0.065, atol=0.005)
