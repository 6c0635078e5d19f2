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
from robot.ik import home_configuration, solve_pose
from robot.placement import (
    PAD_CENTRE_INSET,
    BasePose,
    as_base_pose,
    candidate_layouts,
    choose_base_pose,
    pad_centre_samples,
)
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
        try:
            base = choose_base_pose(workpiece, tool=spec, target=target)
        except RobotError as err:
            return _ik_placed_cell(workpiece, spec, target, int(seed), err)
    else:
        base = as_base_pose(base_pose)
    return _cell(workpiece, base, spec, int(seed), target)


def _cell(
    workpiece: WorkpieceLike, base: BasePose, spec: ToolSpec, seed: int, target: str
) -> WorkCell:
    """The compiled cell at ``base``, homed over ``target`` (RobotError if it cannot be)."""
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
        seed=seed,
    )
    cell.q_home[:] = home_configuration(cell, target=target)
    cell.reset()
    return cell


#: Most candidate layouts the IK check of `_ik_placed_cell` tries, and most pad poses per layout.
IK_CANDIDATES = 40
IK_POSES = 32


def _ik_placed_cell(
    workpiece: WorkpieceLike, spec: ToolSpec, target: str, seed: int, err: RobotError
) -> WorkCell:
    """The first of the `candidate_layouts` from which the arm's IK reaches every pad-centre
    sample of ``target`` (`pad_centre_samples`, up to `IK_POSES` of them, each solved from
    the home posture); ``err`` (the shell-model failure, extended by what the IK found) when
    none does.

    The shell model of `choose_base_pose` ignores the joint limits; this check does not. It
    runs only where the shell model found no layout, at 0.1-0.4 s per layout tried.
    """
    pts, nrm = pad_centre_samples(
        workpiece, targets=(target,), inset_m=PAD_CENTRE_INSET * spec.pad_radius_m
    )
    pick = np.unique(np.linspace(0, len(pts) - 1, min(IK_POSES, len(pts))).astype(int))
    order = np.argsort(nrm[pick, 2])
    pts, nrm = pts[pick][order], nrm[pick][order]
    best: tuple[int, BasePose | None] = (-1, None)
    layouts = candidate_layouts(workpiece, target, spec)[:IK_CANDIDATES]
    for base in layouts:
        try:
            cell = _cell(workpiece, base, spec, seed, target)
        except RobotError:  # the home posture is out of reach from there
            continue
        n_ok = 0  # most tilted poses first: a layout that misses one is left at once
        for p, n in zip(pts, nrm, strict=True):
            if not solve_pose(cell, p, n, q0=cell.q_home).reachable[0]:
                break
            n_ok += 1
        if n_ok == len(pts):
            return cell
        if n_ok > best[0]:
            best = (n_ok, base)
    found = (
        f" ({len(layouts)} layouts within the shell checked with the arm's inverse kinematics: "
        f"the best, {best[1]}, reaches {best[0]} of {len(pts)} pad poses)"
        if best[1] is not None
        else ""
    )
    raise RobotError(f"{err}{found}") from err
