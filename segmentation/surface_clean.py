"""Cleaning an edited surface so its boundary can always be traced and planned on.

A crop (by a person or the simulated participant) can leave artefacts the boundary tracer and
the planner cannot use: triangles with no area, triangles repeated, edges shared by three or
more triangles (fins), vertices where two fans of triangles touch only at a point (pinches),
and small islands of surface cut off from the rest. `clean_surface` removes or resolves each:

1. **degenerate triangles** (a repeated vertex index, or an area below `degenerate_area_m2`)
   and duplicated triangles (the same three vertices) are dropped;
2. **non-manifold edges**: of the triangles on an edge shared by more than two, the two
   largest stay and the others are dropped;
3. **pinched vertices** are split: the corners of the triangles around a vertex are grouped
   into fans joined through shared edges (scipy connected components), and each fan after the
   first gets its own copy of the vertex, so pieces that touched at a point separate;
4. **small pieces**: the edge-connected pieces whose area is below `min_piece_area_m2` are
   dropped, each reported with its area and centroid (`DroppedPiece`), so a result can say
   what was left out and why.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from segmentation.errors import SegmentationError
from segmentation.surface import SurfaceMesh

__all__ = ["DEFAULT_MIN_PIECE_AREA_M2", "CleanedSurface", "DroppedPiece", "clean_surface"]

#: Pieces smaller than this (1 cm²) are dropped by default.
DEFAULT_MIN_PIECE_AREA_M2 = 1e-4
#: Triangles with less area than this (1 µm² ... a needle of zero width) are degenerate.
DEFAULT_DEGENERATE_AREA_M2 = 1e-12


@dataclass(frozen=True)
class DroppedPiece:
    """A piece of surface left out: its area, size and where it was."""

    area_m2: float
    n_triangles: int
    centroid: tuple[float, float, float]
    reason: str

    def to_dict(self) -> dict[str, object]:
        return {
            "area_m2": self.area_m2,
            "n_triangles": self.n_triangles,
            "centroid": list(self.centroid),
            "reason": self.reason,
        }


@dataclass(frozen=True, eq=False)
class CleanedSurface:
    """The cleaned mesh and a record of every change made to it."""

    mesh: SurfaceMesh
    dropped_pieces: tuple[DroppedPiece, ...]
    degenerate_triangles: int
    """Triangles dropped for having no area or a repeated vertex, plus duplicates."""
    non_manifold_triangles: int
    """Triangles dropped so that no edge has more than two triangles."""
    split_vertices: int
    """Pinched vertices that were split (each extra fan adds one vertex copy)."""
    n_pieces: int
    """Edge-connected pieces kept."""

    def to_dict(self) -> dict[str, object]:
        return {
            "dropped_pieces": [p.to_dict() for p in self.dropped_pieces],
            "degenerate_triangles": self.degenerate_triangles,
            "non_manifold_triangles": self.non_manifold_triangles,
            "split_vertices": self.split_vertices,
            "n_pieces": self.n_pieces,
        }


def _edge_keys(tri: np.ndarray, n_vertices: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Undirected edge key, start and end of the 3 T half-edges (half-edge 3 t + k)."""
    start = tri.reshape(-1)
    end = np.roll(tri, -1, axis=1).reshape(-1)
    key = np.minimum(start, end) * n_vertices + np.maximum(start, end)
    return key, start, end


def _drop_degenerate(vertices: np.ndarray, tri: np.ndarray, min_area: float) -> np.ndarray:
    """Mask of triangles to keep: a real area, distinct vertices, no duplicate."""
    a, b, c = (vertices[tri[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    distinct = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    keep = distinct & (area > min_area)
    _, first = np.unique(np.sort(tri, axis=1), axis=0, return_index=True)
    unique = np.zeros(len(tri), dtype=bool)
    unique[first] = True
    return keep & unique


def _drop_non_manifold(vertices: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Mask of triangles to keep so that every edge has at most two triangles (largest kept)."""
    a, b, c = (vertices[tri[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    key, _, _ = _edge_keys(tri, len(vertices))
    triangle = np.arange(len(key)) // 3
    # Sort half-edges by edge, then by decreasing triangle area: rank within an edge >= 2 drops.
    order = np.lexsort((-area[triangle], key))
    sorted_key = key[order]
    starts = np.r_[0, np.flatnonzero(np.diff(sorted_key)) + 1]
    rank = np.arange(len(order)) - np.repeat(starts, np.diff(np.r_[starts, len(order)]))
    keep = np.ones(len(tri), dtype=bool)
    keep[triangle[order[rank >= 2]]] = False
    return keep


def _split_pinches(tri: np.ndarray, n_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """Give every fan of triangles around a vertex its own vertex.

    Corners (t, k) are nodes; two corners at the same vertex are joined when their triangles
    share an edge through that vertex. Each connected group of corners becomes one vertex.
    Returns the new triangles and, per new vertex, the old vertex it copies.
    """
    key, start, _ = _edge_keys(tri, n_vertices)
    order = np.argsort(key, kind="stable")
    sk = key[order]
    pair = np.flatnonzero(sk[1:] == sk[:-1])
    # edges with exactly two half-edges (after non-manifold removal that is all shared edges)
    h1, h2 = order[pair], order[pair + 1]
    # Corner index of half-edge h's start: h itself (corner (t, k) = 3 t + k); its end: next.
    h = np.arange(len(key))
    nxt = 3 * (h // 3) + (h % 3 + 1) % 3
    c1s, c1e = h1, nxt[h1]
    c2s, c2e = h2, nxt[h2]
    # Join corners at the same vertex: start of h1 meets either start or end of h2.
    same_dir = start[h1] == start[h2]
    rows = np.r_[c1s, c1e]
    cols = np.r_[np.where(same_dir, c2s, c2e), np.where(same_dir, c2e, c2s)]
    n = 3 * len(tri)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    _, group = connected_components(graph, directed=False)
    corner_vertex = tri.reshape(-1)
    # One new vertex per group, numbered in the order of the vertex it copies (then of its
    # first corner), so a mesh without pinches keeps its vertex order.
    uniq, first = np.unique(group, return_index=True)
    src = corner_vertex[first]
    order = np.lexsort((first, src))
    rank = np.empty(len(uniq), dtype=np.int64)
    rank[uniq[order]] = np.arange(len(uniq))
    return rank[group].reshape(-1, 3), src[order].astype(np.int64)


def _pieces(tri: np.ndarray, n_vertices: int) -> np.ndarray:
    """Edge-connected piece index per triangle."""
    key, _, _ = _edge_keys(tri, n_vertices)
    order = np.argsort(key, kind="stable")
    sk = key[order]
    pair = np.flatnonzero(sk[1:] == sk[:-1])
    a, b = order[pair] // 3, order[pair + 1] // 3
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(len(tri), len(tri)))
    return connected_components(graph, directed=False)[1]


def clean_surface(
    mesh: SurfaceMesh,
    *,
    min_piece_area_m2: float = DEFAULT_MIN_PIECE_AREA_M2,
    degenerate_area_m2: float = DEFAULT_DEGENERATE_AREA_M2,
) -> CleanedSurface:
    """Clean an edited surface (see the module docstring for the steps and their order).

    Raises SegmentationError for a bad threshold or when nothing is left (every piece is
    smaller than `min_piece_area_m2`: the message names the largest piece's area).
    """
    if not isinstance(mesh, SurfaceMesh):
        raise SegmentationError(f"clean_surface needs a SurfaceMesh; got {type(mesh).__name__}")
    for name, value in (
        ("min_piece_area_m2", min_piece_area_m2),
        ("degenerate_area_m2", degenerate_area_m2),
    ):
        if not (np.isfinite(value) and value >= 0):
            raise SegmentationError(f"{name} must be a finite number >= 0 m²; got {value!r}")
    vertices = mesh.vertices
    tri = mesh.triangles
    keep = _drop_degenerate(vertices, tri, degenerate_area_m2)
    n_degenerate = int((~keep).sum())
    tri = tri[keep]
    if len(tri) == 0:
        raise SegmentationError(
            f"the surface has no usable triangle: all {len(mesh.triangles)} are degenerate "
            f"(area <= {degenerate_area_m2:g} m² or a repeated vertex)"
        )
    keep = _drop_non_manifold(vertices, tri)
    n_non_manifold = int((~keep).sum())
    tri = tri[keep]
    new_tri, source = _split_pinches(tri, len(vertices))
    used = np.unique(tri)
    split = len(source) - len(used)
    vertices2 = vertices[source]
    normals2 = mesh.vertex_normals[source]

    piece = _pieces(new_tri, len(vertices2))
    a, b, c = (vertices2[new_tri[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    n_pieces = int(piece.max()) + 1
    piece_area = np.bincount(piece, weights=area, minlength=n_pieces)
    piece_count = np.bincount(piece, minlength=n_pieces)
    small = piece_area < min_piece_area_m2
    if small.all():
        raise SegmentationError(
            f"nothing is left of the surface: its largest piece has {piece_area.max() * 1e4:.3g} "
            f"cm², below the smallest piece kept ({min_piece_area_m2 * 1e4:.3g} cm²)"
        )
    centroid_sum = np.zeros((n_pieces, 3))
    np.add.at(centroid_sum, piece, area[:, None] * (a + b + c) / 3.0)
    dropped = []
    for p in np.flatnonzero(small)[np.argsort(-piece_area[small])]:
        cen = centroid_sum[p] / max(piece_area[p], 1e-300)
        dropped.append(
            DroppedPiece(
                area_m2=float(piece_area[p]),
                n_triangles=int(piece_count[p]),
                centroid=(float(cen[0]), float(cen[1]), float(cen[2])),
                reason=f"smaller than {min_piece_area_m2 * 1e4:.3g} cm²",
            )
        )
    kept_tri = new_tri[~small[piece]]
    used2 = np.unique(kept_tri)
    index = np.full(len(vertices2), -1, dtype=np.int64)
    index[used2] = np.arange(len(used2))
    cleaned = SurfaceMesh(vertices2[used2], index[kept_tri], normals2[used2])
    return CleanedSurface(
        mesh=cleaned,
        dropped_pieces=tuple(dropped),
        degenerate_triangles=n_degenerate,
        non_manifold_triangles=n_non_manifold,
        split_vertices=int(split),
        n_pieces=int(n_pieces - small.sum()),
    )
