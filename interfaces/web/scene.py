"""Pure geometry of the browser scene: downsampling, server-side picking, the client's camera.

viser point clouds cannot be clicked, and a click arrives as a ray (origin, direction) with its
screen position; the point a tap means is found here, on the server: among the displayed cloud
points whose angular distance from the ray is within the pick radius (pixels, turned into an
angle with the client's vertical field of view and canvas height), the ones on the front-most
surface (within ``depth_band_m`` of the nearest candidate) compete, and the one closest to the
ray wins; a tap the page reports as a canvas position becomes that ray with the client's
camera (`pixel_ray`). A rectangle select arrives as normalised screen corners; with the client's camera
(position, orientation, vertical field of view, canvas size) it becomes the pixel rectangle and
the `segmentation.PinholeCamera` that `segmentation.crop` needs. The S3 replay of a validation
(`arm_animation`) turns the report's `robot.ExecutionRecord` into per-frame poses of the robot's
geoms (MuJoCo forward kinematics of the recorded joints, `robot.geom_poses`) and small meshes
of their shapes, in the scene's centred frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

import segmentation
from workpieces import as_rng

__all__ = [
    "ArmAnimation",
    "Colours",
    "arm_animation",
    "client_camera",
    "downsample_indices",
    "pick_point",
    "pixel_ray",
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
TRACE = (255, 120, 0)  # the pad's executed trace in S3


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
    # Squared distances, no (n, 3) temporaries beyond ``rel``: off^2 = |rel|^2 - depth^2, and
    # off / depth <= a  <=>  off^2 <= (a depth)^2 for depth > 0 (a third of the time of
    # norm(rel - depth d) at 100k points; the pick is on the tap's critical path).
    rel = pts - o
    depth = rel @ d
    off2 = np.einsum("ij,ij->i", rel, rel) - depth * depth
    per_px = 2.0 * math.tan(fov_rad / 2.0) / image_height
    limit = radius_px * per_px * depth
    candidates = np.flatnonzero((depth > 1e-6) & (off2 <= limit * limit))
    if len(candidates) == 0:
        return None
    angle = np.sqrt(np.maximum(off2[candidates], 0.0)) / depth[candidates]
    cand_depth = depth[candidates]
    front = cand_depth <= cand_depth.min() + depth_band_m
    return int(candidates[front][np.argmin(angle[front])])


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


def pixel_ray(
    camera: segmentation.PinholeCamera, u: float, v: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The viewing ray (origin, unit direction, world frame) through pixel ``(u, v)``.

    What viser's client raycasts for a click, computed on the server from the client's camera:
    the page's own tap listener sends only where the tap was.
    """
    if not (np.isfinite(u) and np.isfinite(v)):
        raise ValueError(f"pixel coordinates must be finite; got ({u!r}, {v!r})")
    T = camera.T_world_camera
    d_cam = np.linalg.solve(camera.intrinsics, np.array([float(u), float(v), 1.0]))
    d = T[:3, :3] @ d_cam
    return T[:3, 3].astype(float).copy(), d / np.linalg.norm(d)


def screen_rect_pixels(
    screen_min: ArrayLike, screen_max: ArrayLike, width: int, height: int
) -> tuple[float, float, float, float]:
    """viser's normalised rectangle corners (0..1, OpenCV image axes) as pixels, clipped."""
    lo = np.clip(np.asarray(screen_min, dtype=float).reshape(2), 0.0, 1.0)
    hi = np.clip(np.asarray(screen_max, dtype=float).reshape(2), 0.0, 1.0)
    u0, u1 = sorted((lo[0] * width, hi[0] * width))
    v0, v1 = sorted((lo[1] * height, hi[1] * height))
    return (float(u0), float(v0), float(u1), float(v1))


# -- the S3 replay ------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class ArmAnimation:
    """What the S3 step draws: per robot geom its name, mesh (vertices float32 in the geom's
    frame, triangles uint32) and colour; per frame its time and every geom's pose (``position``
    (f, g, 3) in the scene's centred frame, ``wxyz`` (f, g, 4)); the pad's executed trace
    (``pad_trace`` (f, 3), centred) at the same frames. From one `robot.ExecutionRecord`."""

    names: tuple[str, ...]
    meshes: tuple[tuple[NDArray[np.float32], NDArray[np.uint32]], ...]
    colours: tuple[tuple[int, int, int], ...]
    time_s: NDArray[np.float32]
    position: NDArray[np.float32]
    wxyz: NDArray[np.float32]
    pad_trace: NDArray[np.float32]

    def __len__(self) -> int:
        return len(self.time_s)

    def frame_at(self, t_s: float) -> int:
        """The last frame at or before ``t_s`` (the first before it starts, the last after)."""
        return int(np.clip(np.searchsorted(self.time_s, t_s, side="right") - 1, 0, len(self) - 1))


def _revolved(profile: list[tuple[float, float]], n: int = 16) -> tuple[NDArray, NDArray]:
    """Surface of revolution about z of a (radius, z) profile whose ends lie on the axis."""
    ang = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    rings = profile[1:-1]
    verts = [np.array([0.0, 0.0, profile[0][1]])]
    for r, z in rings:
        verts += list(np.c_[r * np.cos(ang), r * np.sin(ang), np.full(n, z)])
    verts.append(np.array([0.0, 0.0, profile[-1][1]]))
    tris = []
    last = 1 + n * len(rings)
    for i in range(n):
        j = (i + 1) % n
        tris.append((0, 1 + i, 1 + j))  # counter-clockwise seen from outside
        for k in range(len(rings) - 1):
            a, b = 1 + k * n, 1 + (k + 1) * n
            tris += [(a + i, b + j, a + j), (a + i, b + i, b + j)]
        c = 1 + (len(rings) - 1) * n
        tris.append((last, c + j, c + i))
    return np.asarray(verts, dtype=np.float32), np.asarray(tris, dtype=np.uint32)


def geom_mesh(shape: str, size: tuple[float, float, float]) -> tuple[NDArray, NDArray]:
    """A small triangle mesh of a MuJoCo geom shape (its ``size`` convention), in its frame."""
    r, h = float(size[0]), float(size[1])
    if shape == "box":
        c = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")).reshape(3, -1).T
        v = (c * np.asarray(size, dtype=float)).astype(np.float32)
        f = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1)]
        f += [(2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
        return v, np.asarray(f, dtype=np.uint32)
    if shape == "cylinder":
        return _revolved([(0.0, h), (r, h), (r, -h), (0.0, -h)])
    if shape in ("capsule", "sphere"):
        half = 0.0 if shape == "sphere" else h
        lat = np.linspace(0.0, np.pi / 2, 7)
        top = [(r * math.sin(a), half + r * math.cos(a)) for a in lat]
        bottom = [(r * math.cos(a), -half - r * math.sin(a)) for a in lat]
        return _revolved(top + (bottom if half > 0 else bottom[1:]))
    raise ValueError(
        f"cannot draw a geom of shape {shape!r}; drawable: box, cylinder, capsule, sphere"
    )


def arm_animation(record: Any, centre: ArrayLike, *, max_frames: int = 1500) -> ArmAnimation:
    """The S3 replay of ``record`` (a `robot.ExecutionRecord` carrying its model): at most
    ``max_frames`` evenly spaced frames (the first and the last kept), poses by forward
    kinematics of the recorded ``qpos``, in the frame centred on ``centre``."""
    import robot  # interfaces -> robot is allowed; imported here to keep this module light

    if max_frames < 2:
        raise ValueError(f"max_frames must be >= 2; got {max_frames!r}")
    n = len(record.time_s)
    if n == 0:
        raise ValueError("the execution record has no frames")
    sub = record.decimated(max_frames)
    poses = robot.geom_poses(sub)
    c = np.asarray(centre, dtype=np.float32).reshape(3)
    meshes = tuple(geom_mesh(g.shape, g.size) for g in poses.geoms)
    return ArmAnimation(
        names=tuple(g.name for g in poses.geoms),
        meshes=meshes,  # type: ignore[arg-type]
        colours=tuple(
            (int(255 * g.rgba[0]), int(255 * g.rgba[1]), int(255 * g.rgba[2])) for g in poses.geoms
        ),
        time_s=poses.time_s,
        position=(poses.position - c).astype(np.float32),
        wxyz=poses.wxyz,
        pad_trace=(np.asarray(sub.pad_position, dtype=np.float32) - c).astype(np.float32),
    )
