"""Sensor profiles and viewpoints for imitating point clouds (RGB-D camera, HMD spatial map)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from workpieces._geometry import FloatArray
from workpieces.errors import WorkpieceError, unknown_name
from workpieces.regions import labels_from_masks


@dataclass(frozen=True)
class SensorProfile:
    """A pinhole depth sensor: what it sees is ray-cast, then thinned and made noisy.

    width_px, height_px, fov_deg: image size and horizontal field of view of the rays.
    noise_sigma_m: standard deviation of isotropic Gaussian noise added to each returned point.
    outlier_fraction: default fraction (0 <= f < 1) of returned points that are uniform outliers
    in the workpiece's bounding box. max_range_m: returns farther than this are dropped.
    voxel_m: if set, one return is kept per voxel of this edge length, imitating a spatial map's
    roughly fixed density in space (an HMD) rather than a camera's angular density.
    """

    name: str
    width_px: int
    height_px: int
    fov_deg: float
    noise_sigma_m: float
    outlier_fraction: float = 0.0
    max_range_m: float = 4.0
    voxel_m: float | None = None
    suggested_tau_m: float = 0.005
    """RANSAC inlier threshold suited to the noise (about 3 sigma; docs/perf/pipeline.md):
    what a protocol or the CLI uses when no tau is given."""

    def __post_init__(self) -> None:
        for what in ("width_px", "height_px"):
            v = getattr(self, what)
            if int(v) != v or v < 2:
                raise WorkpieceError(
                    f"sensor {self.name!r}: {what} must be an integer >= 2; got {v}"
                )
        if not 0.0 < self.fov_deg < 180.0:
            raise WorkpieceError(
                f"sensor {self.name!r}: fov_deg must be in (0, 180); got {self.fov_deg}"
            )
        if not (math.isfinite(self.noise_sigma_m) and self.noise_sigma_m >= 0.0):
            raise WorkpieceError(
                f"sensor {self.name!r}: noise_sigma_m must be >= 0; got {self.noise_sigma_m}"
            )
        check_outlier_fraction(self.outlier_fraction, f"sensor {self.name!r}")
        if not self.max_range_m > 0.0:
            raise WorkpieceError(
                f"sensor {self.name!r}: max_range_m must be > 0; got {self.max_range_m}"
            )
        if self.voxel_m is not None and not self.voxel_m > 0.0:
            raise WorkpieceError(
                f"sensor {self.name!r}: voxel_m must be > 0 or None; got {self.voxel_m}"
            )

    def spacing_at(self, distance_m: float) -> float:
        """Nominal point spacing (metres) on a surface facing the sensor at `distance_m`."""
        angular = 2.0 * distance_m * math.tan(math.radians(self.fov_deg) / 2.0) / self.width_px
        return max(angular, self.voxel_m or 0.0)


def check_outlier_fraction(value: float, where: str) -> float:
    value = float(value)
    if not (0.0 <= value < 1.0):
        raise WorkpieceError(f"{where}: outlier_fraction must be in [0, 1); got {value}")
    return value


SENSORS: dict[str, SensorProfile] = {
    # An RGB-D camera of the RealSense class: 640 x 480 depth, 69 deg horizontal field of view,
    # ~2-3 mm spacing at 0.9-1.3 m, 1.5 mm noise.
    "rgbd": SensorProfile("rgbd", 640, 480, 69.0, 0.0015, 0.0, 3.0, None),
    # A head-mounted display's spatial map (HoloLens class): sparse, one point per 1.75 cm voxel
    # (~1.75 cm spacing on a surface), 1 cm noise.
    "hmd": SensorProfile("hmd", 320, 240, 70.0, 0.01, 0.0, 5.0, 0.0175, suggested_tau_m=0.025),
}


def resolve_sensor(sensor: str | SensorProfile) -> SensorProfile:
    """A profile from its name in SENSORS or the profile itself."""
    if isinstance(sensor, SensorProfile):
        return sensor
    if isinstance(sensor, str) and sensor in SENSORS:
        return SENSORS[sensor]
    raise unknown_name("sensor", sensor, SENSORS)


@dataclass(frozen=True)
class Viewpoint:
    """Where a sensor stands: `eye` (3,) looking at `target` (3,), image up along `up` (3,)."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        for what in ("eye", "target", "up"):
            v = np.asarray(getattr(self, what), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise WorkpieceError(
                    f"viewpoint {what} must be 3 finite numbers; got {getattr(self, what)!r}"
                )
            object.__setattr__(self, what, tuple(float(x) for x in v))
        d = np.subtract(self.target, self.eye)
        if np.linalg.norm(d) < 1e-9:
            raise WorkpieceError(f"viewpoint eye and target coincide at {self.eye}")
        if np.linalg.norm(np.cross(d, self.up)) < 1e-9 * np.linalg.norm(d) * np.linalg.norm(
            self.up
        ):
            raise WorkpieceError(
                f"viewpoint up {self.up} must not be parallel to the viewing direction {tuple(d)}"
            )

    @property
    def distance_m(self) -> float:
        return float(np.linalg.norm(np.subtract(self.target, self.eye)))


def resolve_viewpoints(viewpoints: Viewpoint | Sequence[Viewpoint]) -> tuple[Viewpoint, ...]:
    out = (viewpoints,) if isinstance(viewpoints, Viewpoint) else tuple(viewpoints)
    if not out or not all(isinstance(v, Viewpoint) for v in out):
        raise WorkpieceError(
            f"viewpoints must be a Viewpoint or a non-empty sequence of Viewpoint; got {viewpoints!r}"
        )
    return out


@dataclass(frozen=True, eq=False)
class Scan:
    """An imitated sensor point cloud.

    points, normals: (N, 3) world frame, metres; normals are the true outward surface normals
    at the hit (random unit vectors for outliers). region: (N,) object array, the most specific
    region at the true hit, or "" (also for outliers). masks: exact membership per region name.
    is_outlier: (N,) bool. view: (N,) index of the viewpoint that produced the point (-1 for
    outliers).
    """

    points: FloatArray
    normals: FloatArray
    region: np.ndarray
    sensor: SensorProfile
    masks: Mapping[str, np.ndarray] = field(default_factory=dict)
    kinds: Mapping[str, str] = field(default_factory=dict)
    is_outlier: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    view: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    default_target: str = ""

    def mask(self, region: str) -> np.ndarray:
        """(N,) bool membership of the scan points in `region` (at their true hit)."""
        if region not in self.masks:
            raise unknown_name("region", region, sorted(self.masks))
        return self.masks[region]

    def labels(self, target: str | None = None) -> np.ndarray:
        """(N,) "target" | "excluded" | "other" per point; `target` defaults to the workpiece's."""
        return labels_from_masks(
            self.masks, self.kinds, target or self.default_target, len(self.points)
        )
