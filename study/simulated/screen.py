"""Screen-space geometry of a simulated participant: picking a tapped point, aiming the head,
drawing crop rectangles around what lies outside the intended area."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

import segmentation
from interfaces.participant import HMD_FOV_DEG, look_at_camera

__all__ = ["aim_hmd", "crop_rectangles", "in_view", "pick", "px_per_deg"]


def px_per_deg(camera: segmentation.PinholeCamera, deg: float) -> float:
    """Pixels an angle of ``deg`` degrees spans at the image centre."""
    return float(camera.intrinsics[0, 0] * math.tan(math.radians(deg)))


def in_view(
    camera: segmentation.PinholeCamera, points: NDArray[np.float64], margin: float = 0.0
) -> NDArray[np.bool_]:
    """(N,) whether each point projects inside the image, ``margin`` (fraction) from its rim."""
    uv, depth = camera.project(points)
    mu, mv = margin * camera.width, margin * camera.height
    with np.errstate(invalid="ignore"):
        return (
            (depth > 0)
            & (uv[:, 0] >= mu)
            & (uv[:, 0] <= camera.width - mu)
            & (uv[:, 1] >= mv)
            & (uv[:, 1] <= camera.height - mv)
        )


def aim_hmd(eye: NDArray[np.float64], at: NDArray[np.float64]) -> segmentation.PinholeCamera:
    """The HMD's camera when the wearer at ``eye`` looks at ``at`` (HoloLens 2 field of view)."""
    return look_at_camera(eye, at, fov_deg=HMD_FOV_DEG, width=860)


def pick(
    camera: segmentation.PinholeCamera,
    cloud: NDArray[np.float64],
    uv: NDArray[np.float64],
    radius_px: float,
    *,
    layer_m: float = 0.03,
) -> int | None:
    """Index of the cloud point a tap at pixel ``uv`` selects, or None (a miss).

    Like a point-cloud GUI: among the points projecting within ``radius_px`` of the tap, the
    visible layer (within ``layer_m`` of the nearest depth) is kept and the one closest to the
    tap in the image is chosen.
    """
    proj, depth = camera.project(cloud)
    with np.errstate(invalid="ignore"):
        d2 = ((proj - uv) ** 2).sum(axis=1)
        near = np.flatnonzero((depth > 0) & (d2 <= radius_px**2))
    if len(near) == 0:
        return None
    front = near[depth[near] <= depth[near].min() + layer_m]
    return int(front[np.argmin(d2[front])])


def _clip_rect(rect: NDArray[np.float64], camera: segmentation.PinholeCamera) -> tuple | None:
    u0 = float(np.clip(rect[0], 0, camera.width))
    v0 = float(np.clip(rect[1], 0, camera.height))
    u1 = float(np.clip(rect[2], 0, camera.width))
    v1 = float(np.clip(rect[3], 0, camera.height))
    if u1 - u0 < 2 or v1 - v0 < 2:
        return None
    return (u0, v0, u1, v1)


def crop_rectangles(
    camera: segmentation.PinholeCamera,
    vertices: NDArray[np.float64],
    off: NDArray[np.bool_],
    *,
    margin_px: float,
    sd_px: float,
    rng: np.random.Generator,
    min_vertices: int = 20,
    max_cover: float = 0.03,
) -> list[tuple[float, float, float, float]]:
    """Rectangles a person would draw to remove the off-intent vertices, largest first.

    The intended area's bounding rectangle in the image (kept ``margin_px`` clear) splits the
    image into four strips (left, right, above, below); a strip holding at least
    ``min_vertices`` off-intent vertices becomes one rectangle around them. Off-intent vertices
    inside the intended rectangle (the box's corner protectors) are boxed group by group
    (`_patch_rectangles`): each rectangle covers at most ``max_cover`` of the intended
    vertices. Every edge is drawn with Gaussian imprecision ``sd_px``.
    """
    uv, depth = camera.project(vertices)
    ok = (depth > 0) & np.isfinite(uv).all(axis=1)
    on_px = uv[ok & ~off]
    off_px = uv[ok & off]
    if len(off_px) < min_vertices:
        return []
    rects: list[tuple[NDArray[np.float64], int]] = []
    if len(on_px) == 0:
        lo, hi = off_px.min(axis=0), off_px.max(axis=0)
        return [r for r in [_clip_rect(np.r_[lo - 5, hi + 5], camera)] if r]
    lo = np.quantile(on_px, 0.01, axis=0) - margin_px
    hi = np.quantile(on_px, 0.99, axis=0) + margin_px
    W, H = camera.width, camera.height
    strips = {
        "left": off_px[:, 0] < lo[0],
        "right": off_px[:, 0] > hi[0],
        "top": (off_px[:, 1] < lo[1]) & (off_px[:, 0] >= lo[0]) & (off_px[:, 0] <= hi[0]),
        "bottom": (off_px[:, 1] > hi[1]) & (off_px[:, 0] >= lo[0]) & (off_px[:, 0] <= hi[0]),
    }
    for name, sel in strips.items():
        n = int(sel.sum())
        if n < min_vertices:
            continue
        pts = off_px[sel]
        a, b = pts.min(axis=0) - 5, pts.max(axis=0) + 5
        if name == "left":
            rect = np.array([0.0, a[1], lo[0], b[1]])
        elif name == "right":
            rect = np.array([hi[0], a[1], W, b[1]])
        elif name == "top":
            rect = np.array([lo[0], 0.0, hi[0], lo[1]])
        else:
            rect = np.array([lo[0], hi[1], hi[0], H])
        rects.append((rect, n))
    inside = ~np.any(list(strips.values()), axis=0)
    rects += _patch_rectangles(
        off_px[inside], on_px, min_vertices=min_vertices, max_cover=max_cover
    )
    rects.sort(key=lambda rn: -rn[1])
    out = []
    for rect, _ in rects:
        noisy = rect + rng.normal(0.0, sd_px, 4)
        clipped = _clip_rect(noisy, camera)
        if clipped is not None:
            out.append(clipped)
    return out


def _patch_rectangles(
    pts: NDArray[np.float64],
    on_px: NDArray[np.float64],
    *,
    min_vertices: int,
    max_cover: float,
    pad_px: float = 5.0,
    max_depth: int = 5,
) -> list[tuple[NDArray[np.float64], int]]:
    """Rectangles (with their vertex counts) around groups of off-intent pixels ``pts`` lying
    among the intended pixels ``on_px``, each covering at most ``max_cover`` of them.

    A group whose rectangle covers more is split in two along its longer side, at the widest
    gap when that is wider than the padding (separate patches), else at the median (an
    L-shaped patch becomes two bars), at most ``max_depth`` times; groups smaller than
    ``min_vertices`` are not worth a rectangle.
    """
    out: list[tuple[NDArray[np.float64], int]] = []
    stack = [(pts, 0)]
    while stack:
        group, depth = stack.pop()
        if len(group) < min_vertices:
            continue
        a, b = group.min(axis=0) - pad_px, group.max(axis=0) + pad_px
        cover = float(np.all((on_px >= a) & (on_px <= b), axis=1).mean()) if len(on_px) else 0.0
        if cover <= max_cover:
            out.append((np.r_[a, b], len(group)))
            continue
        if depth >= max_depth:
            continue
        axis = int(np.argmax(b - a))
        x = np.sort(group[:, axis])
        gaps = np.diff(x)
        i = int(np.argmax(gaps))
        cut = 0.5 * (x[i] + x[i + 1]) if gaps[i] > 2 * pad_px else float(np.median(x))
        below = group[:, axis] <= cut
        if below.all() or not below.any():
            continue
        stack += [(group[below], depth + 1), (group[~below], depth + 1)]
    return out


def fragments(triangles: NDArray[np.int64], n_vertices: int) -> NDArray[np.bool_]:
    """(V,) True for vertices of every connected piece of the mesh but the largest.

    A crop can leave small pieces apart from the main surface; a person removes them too.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    t = np.asarray(triangles, dtype=np.int64)
    rows = np.concatenate([t[:, 0], t[:, 1], t[:, 2]])
    cols = np.concatenate([t[:, 1], t[:, 2], t[:, 0]])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_vertices, n_vertices))
    _, label = connected_components(graph, directed=False)
    used = np.zeros(n_vertices, bool)
    used[t.ravel()] = True
    counts = np.bincount(label[used], minlength=label.max() + 1)
    return used & (label != int(np.argmax(counts)))


def fragment_rectangle(
    camera: segmentation.PinholeCamera,
    vertices: NDArray[np.float64],
    piece: NDArray[np.bool_],
    *,
    sd_px: float,
    rng: np.random.Generator,
) -> tuple[float, float, float, float] | None:
    """A rectangle around the largest fragment that covers little of the main surface."""
    uv, depth = camera.project(vertices)
    ok = (depth > 0) & np.isfinite(uv).all(axis=1)
    pts = uv[ok & piece]
    if len(pts) == 0:
        return None
    lo, hi = pts.min(axis=0) - 3, pts.max(axis=0) + 3
    main = uv[ok & ~piece]
    inside = np.all((main >= lo) & (main <= hi), axis=1)
    if len(main) and inside.mean() > 0.05:
        return None
    return _clip_rect(np.r_[lo, hi] + rng.normal(0.0, sd_px / 4, 4), camera)
