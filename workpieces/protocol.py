"""What every workpiece offers: the typed seam the robot cell and the task code program against.

Both the built-in analytic `Workpiece` and a user's labelled cloud (`UserWorkpiece`) satisfy
`WorkpieceLike`; code downstream takes a `WorkpieceLike` instead of probing for attributes.
The protocol is `runtime_checkable`, so `isinstance(x, WorkpieceLike)` tells whether ``x``
has every member (not their signatures: mypy checks those, see `_conforming` below), and
`missing_members` names the ones an object lacks, for error messages.

Named `WorkpieceLike` because `Workpiece` is the built-in class.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from workpieces._geometry import FloatArray
from workpieces.parts import Part
from workpieces.regions import Region, SurfaceSample
from workpieces.sensors import Scan, SensorProfile, Viewpoint

__all__ = ["WORKPIECE_MEMBERS", "WorkpieceLike", "missing_members"]

Seed = int | np.random.Generator


@runtime_checkable
class WorkpieceLike(Protocol):
    """A workpiece in the world frame (metres, table top z = 0): parts, named regions, queries."""

    @property
    def name(self) -> str: ...

    @property
    def size_m(self) -> tuple[float, ...]: ...

    @property
    def parts(self) -> tuple[Part, ...]:
        """The solids the MuJoCo cell is built from (BoxPart, HeightFieldPart, SphereCapPart)."""
        ...

    @property
    def regions(self) -> Mapping[str, Region]: ...

    @property
    def targets(self) -> tuple[str, ...]: ...

    @property
    def excluded(self) -> tuple[str, ...]: ...

    @property
    def default_target(self) -> str: ...

    @property
    def default_tool(self) -> str:
        """Name of the `workpieces.TOOLS` entry a task on this workpiece uses by default."""
        ...

    def region(self, name: str) -> Region: ...

    def smooth_surface(self, region: str) -> str: ...

    def region_area_m2(self, region: str) -> float: ...

    def bounds(self) -> tuple[FloatArray, FloatArray]: ...

    def mesh(self) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """Triangle surface: vertices (V, 3), triangles (T, 3), part index (T,)."""
        ...

    def sample_surface(
        self, spacing_m: float, *, seed: Seed, surfaces_only: bool = True
    ) -> SurfaceSample: ...

    def region_mask(self, points: object, region: str, *, tol_m: float = 0.004) -> np.ndarray: ...

    def labels(
        self, points: object, target: str | None = None, *, tol_m: float = 0.004
    ) -> np.ndarray: ...

    def scan(
        self,
        sensor: str | SensorProfile = ...,
        *,
        viewpoints: Viewpoint | Sequence[Viewpoint] | None = None,
        seed: Seed = 0,
        outlier_fraction: float | None = None,
    ) -> Scan: ...

    def sample_contacts(
        self,
        region: str,
        k: int,
        *,
        seed: Seed,
        outside_fraction: float = 0.1,
        noise_m: float = 0.002,
    ) -> FloatArray: ...


#: the members of `WorkpieceLike`, in declaration order
WORKPIECE_MEMBERS: tuple[str, ...] = (
    "name",
    "size_m",
    "parts",
    "regions",
    "targets",
    "excluded",
    "default_target",
    "default_tool",
    "region",
    "smooth_surface",
    "region_area_m2",
    "bounds",
    "mesh",
    "sample_surface",
    "region_mask",
    "labels",
    "scan",
    "sample_contacts",
)


def missing_members(obj: object) -> tuple[str, ...]:
    """The `WorkpieceLike` members ``obj`` lacks (empty for a conforming object)."""
    return tuple(m for m in WORKPIECE_MEMBERS if not hasattr(obj, m))


if TYPE_CHECKING:
    from workpieces.user import UserWorkpiece
    from workpieces.workpiece import Workpiece

    def _conforming(a: Workpiece, b: UserWorkpiece) -> tuple[WorkpieceLike, WorkpieceLike]:
        """Never called: mypy checks here that both classes satisfy the protocol."""
        return a, b
