"""Building the work cell: the compiled MuJoCo model of table, workpiece, placed robot and tool.

The pieces live next to this module: the robot placement in `robot.placement`, the MJCF text in
`robot.cell_mjcf` (and the workpiece parts' in `robot.workpiece_mjcf`), the model ids in
`robot.cell_ids`, the cell type in `robot.workcell`, the home posture in `robot.ik`.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from robot.arm import ToolSpec
from robot.cell_ids import cell_ids
from robot.cell_mjcf import cell_xml
from robot.errors import RobotError
from robot.ik import home_configuration
from robot.placement import BasePose, as_base_pose, choose_base_pose
from robot.workcell import WorkCell
from workpieces import Tool, WorkpieceLike, missing_members

__all__ = ["build_cell"]


def build_cell(
    workpiece: WorkpieceLike,
    *,
    tool: str | Tool | ToolSpec | None = None,
    target: str | None = None,
    base_pose: BasePose | Sequence[float] | None = None,
    seed: int = 0,
) -> WorkCell:
    """Compile the cell for ``workpiece`` with the robot placed and ``tool`` on its flange.

    ``tool`` is a `workpieces.TOOLS` name, a `workpieces.Tool` or a `robot.ToolSpec`; None
    takes the workpiece's ``default_tool``. ``target`` (default: the workpiece's default
    target) is the region the robot must reach when no placement reaches all targets, and
    the one the home posture hovers over. ``base_pose`` None chooses the placement with
    :func:`robot.placement.choose_base_pose`. ``seed`` is the cell's default seed for random
    processes run on it (demonstration noise).
    """
    if not isinstance(workpiece, WorkpieceLike):
        raise RobotError(
            "workpiece must be a workpieces.WorkpieceLike (a workpieces.Workpiece or "
            f"UserWorkpiece); got {type(workpiece).__name__}, which lacks "
            f"{', '.join(missing_members(workpiece))}"
        )
    spec = ToolSpec.of(workpiece.default_tool if tool is None else tool)
    target = workpiece.default_target if target is None else target
    if target not in workpiece.targets:
        raise RobotError(
            f"unknown target region {target!r} of workpiece {workpiece.name!r}; "
            f"known targets: {', '.join(workpiece.targets)}"
        )
    if base_pose is None:
        base = choose_base_pose(workpiece, tool=spec, target=target)
    else:
        base = as_base_pose(base_pose)
    xml, hdata = cell_xml(workpiece, base, spec)
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:  # pragma: no cover - only reached by a bug in the generator
        raise RobotError(f"the generated MJCF did not compile: {exc}") from exc
    for hname, data in hdata.items():
        hid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_HFIELD, hname)
        adr = model.hfield_adr[hid]
        model.hfield_data[adr : adr + data.size] = data
    data = mujoco.MjData(model)
    ids = cell_ids(model, has_track=base.track_m is not None)
    cell = WorkCell(
        model=model,
        data=data,
        ids=ids,
        workpiece=workpiece,
        base_pose=base,
        tool=spec,
        q_home=np.zeros(len(ids.qpos)),
        seed=int(seed),
    )
    cell.q_home[:] = home_configuration(cell, target=target)
    cell.reset()
    return cell
