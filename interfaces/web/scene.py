"""Pure geometry of the browser scene: downsampling, server-side picking, the client's camera.

viser point clouds cannot be clicked, and a click arrives as a ray (origin, direction) with its
screen position; the point a tap means is found here, on the server: among the displayed cloud
points whose angular distance from the ray is within the pick radius (pixels, turned into an
angle with the client's vertical field of view and canvas height), the ones on the front-most
surface (within ``depth_band_m`` of the nearest candidate) compete, and the one closest to the
ray wins. A rectangle select arrives as normalised screen corners; with the client's camera
(position, orientation, vertical field of view, canvas size) it becomes the pixel rectangle and
the `segmentation.PinholeCamera` that `segmentation.crop` needs.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

import segmentation
from workpieces import as_rng

__all__ = [
    "Colours",
    "client_camera",
    "downsample_indices",
    "pick_point",
    "point_colours",
    "quaternion_from_matrix",
    "screen_rect_pixels",
]

#: RGB colours of the tablet scene (uint8)
CLOUD = (150, 150, 150)
INLIER = (0, 225, 255)
CONTACT = (255, 40, 40)
SURFACE = (255, 220, 0)
PATH = (20, 200, 60)


class Colours:
    cloud = CLOUD
    inlier = INLIER
    contact = CONTACT
    surface = SURFACE
    path = PATH


def downsample_indices(n_points: int, max_points: int, *, seed: int) -> NDArray[np.int64]:
    """Sorted indices of at most ``max_points`` of ``n_points`` (all when fewer), seeded."""
    if max_points < 1:
        raise ValueError(f"max_points must be >= 1; got {max_points!r}")
    if n_points <= max_points:
        return np.arange(n_points, dtype=np.int64)
    rng = as_rng(seed)
    return np.sort(rng.choice(n_points, size=max_points, replace=False)).astype(np.int64)


def point_colours(
    n: int, inlier_mask: NDArray[np.bool_] | None, *, cloud: tuple[int, int, int] = CLOUD
) -> NDArray[np.uint8]:
    """(n, 3) colours: inliers highlighted, the rest grey (no mask: all grey)."""
    colours = np.empty((n, 3), dtype=np.uint8)
    colours[:] = cloud
    if inlier_mask is not None:
        colours[np.asarray(inlier_mask, dtype=bool)] = INLIER
    return colours


def pick_point(
    points: ArrayLike,
    ray_origin: ArrayLike,
    ray_direction: ArrayLike,
    *,
    fov_rad: float,
    image_height: int,
    radius_px: float = 12.0,
    depth_band_m: float = 0.02,
) -> int | None:
    """Index of the point a click ray means, or None when no point is within ``radius_px``.

    ``fov_rad``: the client's vertical field of view; ``image_height``: canvas height (pixels).
    A point at depth d along the ray and distance r from it appears r / d radians off the
    click; one pixel is 2 tan(fov / 2) / image_height radians (at the image centre).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    o = np.asarray(ray_origin, dtype=float).reshape(3)
    d = np.asarray(ray_direction, dtype=float).reshape(3)
    norm = float(np.linalg.norm(d))
    if not norm > 0 or not np.isfinite(norm):
        raise ValueError(f"ray_direction must be a finite non-zero vector; got {d.tolist()}")
    if not 0 < fov_rad < math.pi or image_height < 1:
        raise ValueError(
            f"fov_rad must be in (0, pi) and image_height >= 1; got {fov_rad!r}, {image_height!r}"
        )
    if len(pts) == 0:
        return None
    d = d / norm
    rel = pts - o
    depth = rel @ d
    front = depth > 1e-6
    if not front.any():
        return None
    off = np.linalg.norm(rel - depth[:, None] * d, axis=1)
    angle = np.full(len(pts), np.inf)
    angle[front] = off[front] / depth[front]
    per_px = 2.0 * math.tan(fov_rad / 2.0) / image_height
    candidates = np.flatnonzero(angle <= radius_px * per_px)
    if len(candidates) == 0:
        return None
    nearest = depth[candidates].min()
    front_most = candidates[depth[candidates] <= nearest + depth_band_m]
    return int(front_most[np.argmin(angle[front_most])])


def quaternion_from_matrix(R: ArrayLike) -> NDArray[np.float64]:
    """(w, x, y, z) unit quaternion of a rotation matrix (viser's ``wxyz``)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(np.asarray(R, dtype=float)).as_quat()
    return np.array([w, x, y, z])


def client_camera(
    position: ArrayLike, wxyz: ArrayLike, fov_rad: float, width: int, height: int
) -> segmentation.PinholeCamera:
    """The `segmentation.PinholeCamera` of a viser client's view.

    viser's camera: ``wxyz`` is R_world_camera in the OpenCV convention (x right, y down,
    z forward), ``fov`` the vertical field of view; square pixels, principal point at the
    canvas centre.
    """
    from scipy.spatial.transform import Rotation

    w, x, y, z = np.asarray(wxyz, dtype=float).reshape(4)
    R = Rotation.from_quat([x, y, z, w]).as_matrix()
    f = (height / 2.0) / math.tan(fov_rad / 2.0)
    K = np.array([[f, 0.0, width / 2.0], [0.0, f, height / 2.0], [0.0, 0.0, 1.0]])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(position, dtype=float).reshape(3)
    return segmentation.PinholeCamera(K, T, int(width), int(height))


def screen_rect_pixels(
    screen_min: ArrayLike, screen_max: ArrayLike, width: int, height: int
) -> tuple[float, float, float, float]:
    """viser's normalised rectangle corners (0..1, OpenCV image axes) as pixels, clipped."""
    lo = np.clip(np.asarray(screen_min, dtype=float).reshape(2), 0.0, 1.0)
    hi = np.clip(np.asarray(screen_max, dtype=float).reshape(2), 0.0, 1.0)
    u0, u1 = sorted((lo[0] * width, hi[0] * width))
    v0, v1 = sorted((lo[1] * height, hi[1] * height))
    return (float(u0), float(v0), float(u1), float(v1))
