"""Quality figures of a raster path, measured on the planned passes in the region's plane.

`PathMetrics` answers the questions a reviewer of a coverage path asks: are there as many
passes as the width needs, are neighbouring passes evenly spaced and never further apart than
the nominal spacing, is any pass line run twice, how much of the target is sanded more than
once, and how long the tool is in contact against the ideal area / spacing.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

__all__ = ["DroppedRegion", "PathMetrics", "line_metrics"]

#: Two pass segments lie on the same line when their offsets differ by less than this (m).
SAME_LINE_M = 1e-6


@dataclass(frozen=True)
class DroppedRegion:
    """A piece of the region the planner left out, and why."""

    area_m2: float
    """Area of the piece in the region's plane, m²."""
    centroid: tuple[float, float, float]
    """Its centroid, world frame, metres."""
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return {"area_m2": self.area_m2, "centroid": list(self.centroid), "reason": self.reason}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> DroppedRegion:
        c = data["centroid"]
        return cls(float(data["area_m2"]), (float(c[0]), float(c[1]), float(c[2])), data["reason"])


@dataclass(frozen=True)
class PathMetrics:
    """Figures of the passes (all lengths metres, areas m²)."""

    n_pieces: int
    """Pieces of region planned (separate areas, joined by lifts)."""
    n_passes: int
    """Pass lines planned, regular and fill."""
    ideal_passes: int
    """Lines of the even raster over each piece's width, summed over the pieces."""
    n_fill_passes: int
    """Extra lines over strips the regular raster leaves uncovered (notches, holes)."""
    spacing_m: float
    """Nominal spacing 2 r (1 - overlap)."""
    gap_min_m: float
    """Smallest gap between neighbouring regular raster lines (NaN with a single line)."""
    gap_max_m: float
    """Largest gap between neighbouring regular raster lines (NaN with a single line)."""
    repeated_lines: int
    """Pass segments that run over part of a line another segment already ran."""
    multiple_coverage_fraction: float
    """Share of the target under the footprints of two or more pass segments."""
    target_area_m2: float
    """Area of the planned pieces in the region's plane."""
    contact_length_m: float
    """Length of the tool centre path in contact (passes and moves between them)."""
    ideal_contact_length_m: float
    """target_area_m2 / spacing_m: what a raster with no ends and no turns would need."""
    n_lifts: int
    """Moves between passes that lift off the surface."""

    @property
    def contact_length_ratio(self) -> float:
        """contact_length_m / ideal_contact_length_m."""
        return self.contact_length_m / self.ideal_contact_length_m

    def to_dict(self) -> dict[str, Any]:
        out = {
            k: (None if isinstance(v, float) and np.isnan(v) else v)
            for k, v in asdict(self).items()
        }
        out["contact_length_ratio"] = self.contact_length_ratio
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PathMetrics:
        def num(key: str) -> float:
            value = data.get(key)
            return float("nan") if value is None else float(value)

        ints = (
            "n_pieces",
            "n_passes",
            "ideal_passes",
            "n_fill_passes",
            "repeated_lines",
            "n_lifts",
        )
        return cls(
            **{k: int(data[k]) for k in ints},
            spacing_m=num("spacing_m"),
            gap_min_m=num("gap_min_m"),
            gap_max_m=num("gap_max_m"),
            multiple_coverage_fraction=num("multiple_coverage_fraction"),
            target_area_m2=num("target_area_m2"),
            contact_length_m=num("contact_length_m"),
            ideal_contact_length_m=num("ideal_contact_length_m"),
        )


def line_metrics(
    segments: list[tuple[tuple[float, float], tuple[float, float]]],
    regular: tuple[float, ...],
    target: BaseGeometry,
    tool_radius: float,
) -> tuple[float, float, int, float]:
    """(gap_min, gap_max, repeated_lines, multiple_coverage_fraction) of one piece's passes.

    `segments`: ((x0, y), (x1, y)) pass segments in the piece's rectangle frame in visiting
    order; `regular`: the y of its regular raster lines; `target`: the piece, same frame.
    """
    ys = np.sort(np.asarray(regular, dtype=float))
    gaps = np.diff(ys)
    gap_min = float(gaps.min()) if len(gaps) else float("nan")
    gap_max = float(gaps.max()) if len(gaps) else float("nan")
    repeated = 0
    seen: list[tuple[float, float, float]] = []
    for (xa, y), (xb, _) in segments:
        lo, hi = min(xa, xb), max(xa, xb)
        if any(
            abs(y - y2) < SAME_LINE_M and lo < h2 - 1e-9 and hi > l2 + 1e-9 for y2, l2, h2 in seen
        ):
            repeated += 1
        seen.append((y, lo, hi))
    prints = [
        (LineString([a, b]) if abs(a[0] - b[0]) > 1e-12 else Point(a)).buffer(
            tool_radius, quad_segs=16
        )
        for a, b in segments
    ]
    twice = [
        prints[i].intersection(prints[j])
        for i in range(len(prints))
        for j in range(i + 1, len(prints))
        if prints[i].intersects(prints[j])
    ]
    area = float(target.area)
    multiple = (
        float(shapely.union_all(twice).intersection(target).area) / area if twice and area else 0.0
    )
    return gap_min, gap_max, repeated, multiple
