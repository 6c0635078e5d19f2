"""MJCF of the whole cell: floor, table, workpiece parts, pedestal or linear track, arm, cameras."""

from __future__ import annotations

import numpy as np

from robot.arm import TOOL, ToolSpec, actuator_xml, arm_xml, sensor_xml
from robot.placement import TABLE_MARGIN_M, BasePose, footprint
from robot.workpiece_mjcf import ENV_GEOM, fmt, part_xml
from workpieces import WorkpieceLike

__all__ = [
    "FLOOR_Z_M",
    "TABLE_THICKNESS_M",
    "TIMESTEP_S",
    "TRACK_FORCE_N",
    "TRACK_MASS_KG",
    "cell_xml",
]

# Physics step. The pad contact's time constant (Tool.pad_solref, 20 ms) must span >= 2 steps;
# 6 ms runs the chair and box validations and the demonstrations with the same forces and
# tracking as 4 ms (docs/perf/robot.md); 8 ms gave force spikes.
TIMESTEP_S = 0.006
TABLE_THICKNESS_M = 0.04
FLOOR_Z_M = -0.75
# Linear track (design choice, not a KUKA product figure): carriage mass and motor force.
TRACK_MASS_KG = 15.0
TRACK_FORCE_N = 600.0


def cell_xml(
    workpiece: WorkpieceLike, base: BasePose, tool: ToolSpec = TOOL
) -> tuple[str, dict[str, np.ndarray]]:
    """(MJCF document, hfield data by name to fill after compiling) of the whole cell."""
    assets, geoms, hdata = [], [], {}
    for i, part in enumerate(workpiece.parts):
        a, g, h = part_xml(part, i)
        assets.append(a)
        geoms.append(g)
        hdata.update(h)
    lo, hi = footprint(workpiece)
    tlo, thi = lo[:2] - TABLE_MARGIN_M, hi[:2] + TABLE_MARGIN_M
    tc, ts = (tlo + thi) / 2, (thi - tlo) / 2
    bx, by, bz = base.xyz
    ped_h = (bz - FLOOR_Z_M) / 2
    track = ""
    track_end = ""
    track_act = ""
    if base.track_m is not None:
        t0, t1 = base.track_m
        track = (
            f'<body name="carriage" pos="0 0 0"><joint name="track" type="slide" axis="1 0 0" '
            f'range="{fmt(t0 - bx)} {fmt(t1 - bx)}" damping="20" armature="5"/>'
            f'<geom name="carriage_geom" type="box" size="0.2 0.2 0.02" pos="0 0 -0.02" mass="{fmt(TRACK_MASS_KG)}" '
            'rgba="0.3 0.3 0.3 1" contype="0" conaffinity="0"/>'
        )
        track_end = "</body>"
        track_act = (
            f'<motor name="track_motor" joint="track" gear="1" ctrllimited="true" '
            f'ctrlrange="{fmt(-TRACK_FORCE_N)} {fmt(TRACK_FORCE_N)}"/>'
        )
        rail_len = (t1 - t0) / 2 + 0.25
        rail = (
            f'<geom name="rail" type="box" pos="{fmt((t0 + t1) / 2)} {fmt(by)} {fmt((bz + FLOOR_Z_M) / 2 - 0.02)}" '
            f'size="{fmt(rail_len)} 0.15 {fmt(ped_h - 0.02)}" rgba="0.4 0.4 0.45 1" contype="0" conaffinity="0"/>'
        )
    else:
        rail = (
            f'<geom name="pedestal" type="box" pos="{fmt(bx)} {fmt(by)} {fmt((bz + FLOOR_Z_M) / 2)}" '
            f'size="0.15 0.15 {fmt(ped_h)}" rgba="0.4 0.4 0.45 1" contype="0" conaffinity="0"/>'
        )
    cx, cy = float(tc[0]), float(tc[1])
    xml = f"""<mujoco model="surfstudy_cell_{workpiece.name}">
<compiler angle="radian" autolimits="true"/>
<option timestep="{TIMESTEP_S}" integrator="implicitfast" gravity="0 0 -9.81" ccd_tolerance="1e-4" cone="elliptic"/>
<visual><global offwidth="1920" offheight="1440"/><quality shadowsize="2048"/>
<headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/></visual>
<asset>
<texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.57 0.6" rgb2="0.45 0.47 0.5" width="256" height="256"/>
<material name="floor_mat" texture="grid" texrepeat="8 8"/>
{"".join(assets)}
</asset>
<worldbody>
<light pos="{fmt(cx)} {fmt(cy - 1.0)} 2.5" dir="0 0.4 -1" diffuse="0.7 0.7 0.7"/>
<geom name="floor" type="plane" pos="0 0 {fmt(FLOOR_Z_M)}" size="4 4 0.1" material="floor_mat" contype="0" conaffinity="0"/>
<geom name="table" type="box" pos="{fmt(cx)} {fmt(cy)} {fmt(-TABLE_THICKNESS_M / 2)}" size="{fmt(ts[0])} {fmt(ts[1])} {fmt(TABLE_THICKNESS_M / 2)}" rgba="0.35 0.3 0.25 1" {ENV_GEOM}/>
{"".join(geoms)}
{rail}
<body name="mount" pos="{fmt(bx)} {fmt(by)} {fmt(bz)}">
{track}
<body name="base" euler="0 0 {fmt(base.yaw_rad)}">
{arm_xml(tool=tool)}
</body>
{track_end}
</body>
<camera name="overview" pos="{fmt(cx + 1.6)} {fmt(cy - 2.2)} 1.7" xyaxes="0.81 0.59 0 -0.3 0.41 0.86"/>
<camera name="top" pos="{fmt(cx)} {fmt(cy)} 2.6" xyaxes="1 0 0 0 1 0"/>
</worldbody>
<actuator>
{track_act}
{actuator_xml()}
</actuator>
<sensor>
{sensor_xml()}
</sensor>
</mujoco>"""
    return xml, hdata
