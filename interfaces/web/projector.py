"""The projector view: a camera fixed to the projector's calibrated intrinsics and pose.

A projector is an inverse camera: the pixel (u, v) it lights up for a world point p is the
pinhole projection of p with the projector's intrinsics K and pose T_world_projector (OpenCV
axes: x right, y down, z along the optical axis). Full-screen on the projector, a page that
renders the scene through exactly that camera paints each contact point and inlier onto the
workpiece where it is. The protocol names the calibration in an optional ``projector:`` block
(`ProjectorConfig.from_mapping`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

import segmentation

__all__ = ["ProjectorConfig", "world_to_projector_pixels"]


def world_to_projector_pixels(
    points: ArrayLike, K: ArrayLike, T_world_projector: ArrayLike
) -> NDArray[np.float64]:
    """Pixels (N, 2) the projector lights for world points (N, 3); NaN behind the projector.

    p_proj = R^T (p - t) with T_world_projector = [R t; 0 1]; (u, v) = (K p_proj)[:2] / z.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    K = np.asarray(K, dtype=float)
    T = np.asarray(T_world_projector, dtype=float)
    if K.shape != (3, 3) or T.shape != (4, 4):
        raise ValueError(f"K must be 3x3 and T_world_projector 4x4; got {K.shape}, {T.shape}")
    local = (pts - T[:3, 3]) @ T[:3, :3]
    uv = np.full((len(pts), 2), np.nan)
    front = local[:, 2] > 0
    h = local[front] @ K.T
    uv[front] = h[:, :2] / h[:, 2:3]
    return uv


@dataclass(frozen=True, eq=False)
class ProjectorConfig:
    """The projector's calibration: intrinsics (pixels), pose in the world frame, resolution."""

    K: NDArray[np.float64]
    T_world_projector: NDArray[np.float64]
    width: int
    height: int

    def __post_init__(self) -> None:
        # PinholeCamera checks K, the rigid pose and the size, with errors naming the field.
        segmentation.PinholeCamera(self.K, self.T_world_projector, self.width, self.height)
        K = np.asarray(self.K, dtype=float)
        if abs(K[0, 0] - K[1, 1]) > 1e-6 * K[0, 0] or abs(K[0, 1]) > 1e-9:
            raise ValueError(
                "projector: the browser renders with square pixels and no skew, so K needs "
                f"fx == fy and s == 0; got fx={K[0, 0]}, fy={K[1, 1]}, s={K[0, 1]}"
            )
        if abs(K[0, 2] - self.width / 2) > 1.0 or abs(K[1, 2] - self.height / 2) > 1.0:
            raise ValueError(
                "projector: the browser camera has its principal point at the image centre; "
                f"K has cx={K[0, 2]}, cy={K[1, 2]} for a {self.width}x{self.height} image "
                f"(accepted: within 1 px of {self.width / 2}, {self.height / 2})"
            )
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "T_world_projector", np.asarray(self.T_world_projector, float))

    @property
    def fov_rad(self) -> float:
        """Vertical field of view (what viser's camera takes)."""
        return 2.0 * math.atan(self.height / (2.0 * self.K[1, 1]))

    @property
    def position(self) -> NDArray[np.float64]:
        return self.T_world_projector[:3, 3].copy()

    @property
    def wxyz(self) -> NDArray[np.float64]:
        from interfaces.web.scene import quaternion_from_matrix

        return quaternion_from_matrix(self.T_world_projector[:3, :3])

    def pixels(self, points: ArrayLike) -> NDArray[np.float64]:
        return world_to_projector_pixels(points, self.K, self.T_world_projector)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, where: str = "projector") -> ProjectorConfig:
        """From the protocol's block: ``K`` (3x3), ``T_world_projector`` (4x4), ``width``, ``height``."""
        if not isinstance(data, Mapping):
            raise ValueError(f"{where} must be a mapping; got {type(data).__name__}")
        known = {"K", "T_world_projector", "width", "height"}
        unknown = sorted(set(data) - known)
        missing = sorted(known - set(data))
        if unknown or missing:
            raise ValueError(
                f"{where}: unknown keys {unknown}, missing keys {missing}; accepted: "
                "K (3x3 pixels), T_world_projector (4x4 metres), width, height (pixels)"
            )
        try:
            return cls(
                np.asarray(data["K"], dtype=float),
                np.asarray(data["T_world_projector"], dtype=float),
                data["width"],
                data["height"],
            )
        except (ValueError, TypeError) as exc:
            raise ValueError(f"{where}: {exc}") from None
