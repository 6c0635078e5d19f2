"""The objects of the paper (box, chair, test object) and users' own workpieces: analytic geometry, ground-truth regions and sensor-like point clouds.

    wp = workpieces.get("chair")                  # names(): box, chair, test_object
    scan = wp.scan("rgbd", seed=0)                # visible surface, noisy, labelled
    contacts = wp.sample_contacts(wp.default_target, 8, seed=1)
    truth = wp.region_mask(scan.points, wp.default_target)

World frame = workpiece frame, metres: the table top is z = 0, x/y centred on the workpiece.
"""

from workpieces.arrays import PointArrayError, as_points
from workpieces.errors import WorkpieceError
from workpieces.parts import BoxPart, HeightFieldPart, Part, SphereCapPart
from workpieces.protocol import WorkpieceLike, missing_members
from workpieces.regions import LABELS, Region, SurfaceSample
from workpieces.registry import get, names, register
from workpieces.seeding import Seed, SeedError, as_rng
from workpieces.sensors import SENSORS, Scan, SensorProfile, Viewpoint
from workpieces.tools import DEFAULT_TOOL, TOOLS, Tool, ToolError, get_tool, tool_names
from workpieces.user import UserWorkpiece, from_files, polygon_labels
from workpieces.workpiece import Workpiece

__all__ = [
    "DEFAULT_TOOL",
    "LABELS",
    "SENSORS",
    "TOOLS",
    "BoxPart",
    "HeightFieldPart",
    "Part",
    "PointArrayError",
    "Region",
    "Scan",
    "Seed",
    "SeedError",
    "SensorProfile",
    "SphereCapPart",
    "SurfaceSample",
    "Tool",
    "ToolError",
    "UserWorkpiece",
    "Viewpoint",
    "Workpiece",
    "WorkpieceError",
    "WorkpieceLike",
    "as_points",
    "as_rng",
    "from_files",
    "get",
    "get_tool",
    "missing_members",
    "names",
    "polygon_labels",
    "register",
    "tool_names",
]
