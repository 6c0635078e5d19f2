"""The compiled work cell (MuJoCo model and data, ids, workpiece, placement, tool) and its queries.

Built by :func:`robot.cell.build_cell`; kept apart from it so the modules that work on a cell
(ik, controllers, contacts, validation) import the type without importing the builder.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
from scipy.spatial import cKDTree

from robot.arm import ToolSpec
from robot.cell_ids import CellIds
from robot.placement import BasePose
from workpieces import SurfaceSample, WorkpieceLike

__all__ = ["WorkCell"]


@dataclass(frozen=True)
class WorkCell:
    """The compiled cell: MuJoCo model and data, ids, the workpiece, the robot placement and the tool."""

    model: mujoco.MjModel
    data: mujoco.MjData
    ids: CellIds
    workpiece: WorkpieceLike
    base_pose: BasePose
    tool: ToolSpec
    q_home: np.ndarray
    seed: int = 0
    cache: dict[Any, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def has_track(self) -> bool:
        return self.base_pose.track_m is not None

    @property
    def names(self) -> dict[str, Any]:
        """Names of the model elements other code addresses (joints, actuators, sites, …)."""
        m = self.model

        def nm(kind: mujoco.mjtObj, i: int) -> str:
            return mujoco.mj_id2name(m, kind, int(i)) or ""

        return {
            "joints": [nm(mujoco.mjtObj.mjOBJ_JOINT, int(m.dof_jntid[d])) for d in self.ids.dof],
            "actuators": [nm(mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in self.ids.actuators],
            "pad_site": nm(mujoco.mjtObj.mjOBJ_SITE, self.ids.pad_site),
            "ft_site": nm(mujoco.mjtObj.mjOBJ_SITE, self.ids.ft_site),
            "pad_geom": nm(mujoco.mjtObj.mjOBJ_GEOM, self.ids.pad_geom),
            "hand_body": nm(mujoco.mjtObj.mjOBJ_BODY, self.ids.handle_body),
            "sensors": ["ft_force", "ft_torque"],
            "cameras": [nm(mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(m.ncam)],
            "workpiece_geoms": {
                nm(mujoco.mjtObj.mjOBJ_GEOM, g): p for g, p in self.ids.workpiece_geoms.items()
            },
        }

    def reset(self, q: np.ndarray | None = None) -> None:
        """Put the robot at ``q`` (default: home), at rest, time 0."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.ids.qpos] = self.q_home if q is None else q
        mujoco.mj_forward(self.model, self.data)

    def dense_samples(self, spacing_m: float = 0.005) -> SurfaceSample:
        """The workpiece's ``sample_surface(spacing_m, seed=self.seed)``, computed once."""
        key = ("samples", float(spacing_m))
        if key not in self.cache:
            self.cache[key] = self.workpiece.sample_surface(float(spacing_m), seed=self.seed)
        return self.cache[key]

    def surface_normals(self, points: np.ndarray) -> np.ndarray:
        """Outward normals at ``points`` (N, 3): those of the nearest dense surface sample."""
        if "kdtree" not in self.cache:
            s = self.dense_samples()
            self.cache["kdtree"] = (
                cKDTree(np.asarray(s.points, dtype=float)),
                np.asarray(s.normals, dtype=float),
            )
        tree, normals = self.cache["kdtree"]
        _, j = tree.query(np.atleast_2d(np.asarray(points, dtype=float)))
        return normals[j]

    def region_at(self, points: np.ndarray, *, tol_m: float = 0.004) -> np.ndarray:
        """Ground-truth region name of each point (``""`` where none), via ``region_mask``."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        out = np.full(len(pts), "", dtype=object)
        if len(pts) == 0:
            return out
        for name in self.workpiece.regions:
            m = np.asarray(self.workpiece.region_mask(pts, name, tol_m=tol_m), dtype=bool)
            out[m & (out == "")] = name
        return out
