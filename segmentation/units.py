"""Units and plausibility of a user's cloud: is this a table-top workpiece, in metres?

A cloud written in millimetres but read as metres is a "workpiece" 500 m across; every
neighbour query on it then grows with N² (a 46 GiB allocation in the Poisson crop). These
checks run right after loading, before any work, and say what was measured and which
``--units`` would make the cloud plausible.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from segmentation.errors import PointCloudError
from segmentation.io import validate_points

__all__ = [
    "TABLE_TOP_EXTENT_M",
    "UNITS",
    "check_contacts_near_cloud",
    "check_table_top",
    "check_tau",
    "extent_m",
    "unit_scale",
]

#: unit name -> metres per unit (the accepted values of ``--units``)
UNITS: dict[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001}

#: the largest bounding-box side a table-top workpiece can have (metres): 1 cm to 5 m
TABLE_TOP_EXTENT_M = (0.01, 5.0)

_UNIT_WORDS = {"m": "metres", "cm": "centimetres", "mm": "millimetres"}


def unit_scale(units: str) -> float:
    """Metres per unit of ``units`` ("m", "cm", "mm"); PointCloudError for another name."""
    try:
        return UNITS[units]
    except (KeyError, TypeError):
        raise PointCloudError(f"unknown unit {units!r}; accepted: {', '.join(UNITS)}") from None


def extent_m(points: ArrayLike) -> float:
    """Largest side of the axis-aligned bounding box of (N, 3) points."""
    pts = validate_points(points)
    return float(np.max(pts.max(axis=0) - pts.min(axis=0)))


def _fmt_length(metres: float) -> str:
    if metres >= 1.0:
        return f"{metres:.4g} m"
    if metres >= 0.01:
        return f"{metres * 100:.3g} cm"
    return f"{metres * 1000:.3g} mm"


def check_table_top(points: ArrayLike, *, units: str = "m", what: str = "the cloud") -> float:
    """Refuse points (already scaled to metres from ``units``) that cannot be a table-top workpiece.

    Returns the extent (largest bounding-box side, metres). The message names the measured
    extent and, when another unit would make it plausible, the ``--units`` to give.
    """
    scale = unit_scale(units)
    extent = extent_m(points)
    lo, hi = TABLE_TOP_EXTENT_M
    if lo <= extent <= hi:
        return extent
    raw = extent / scale  # the extent in the file's own numbers
    fits = [u for u, s in UNITS.items() if u != units and lo <= raw * s <= hi]
    hint = (
        " If the file is in "
        + " or ".join(_UNIT_WORDS[u] for u in fits)
        + ", give "
        + " or ".join(f"--units {u}" for u in fits)
        + "."
        if fits
        else ""
    )
    shown = f"{raw:.4g} {units}"
    if units != "m" and _fmt_length(extent) != shown:
        shown += f" = {_fmt_length(extent)}"
    raise PointCloudError(
        f"{what} spans {shown} (the largest side of its bounding box, read in "
        f"{_UNIT_WORDS[units]}); a table-top workpiece spans {_fmt_length(lo)} to "
        f"{_fmt_length(hi)}.{hint}"
    )


def check_contacts_near_cloud(
    contacts: ArrayLike, cloud: ArrayLike, *, what: str = "contact point"
) -> NDArray[np.float64]:
    """Refuse contact points far from every cloud point; returns the contacts (k, 3).

    Contacts are pressed on the object, so they lie within the sensor noise of its cloud; one
    farther than a tenth of the cloud's extent (at least 2 cm) from its nearest cloud point is
    in another frame or unit.
    """
    pts = validate_points(cloud)
    cps = validate_points(contacts, what=f"{what}s")
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    margin = max(0.02, 0.1 * float(np.max(hi - lo)))
    dist, _ = cKDTree(pts).query(cps, k=1)
    far = np.flatnonzero(dist > margin)
    if far.size:
        i = int(far[np.argmax(dist[far])])
        where = ", ".join(f"{c:.4g}" for c in cps[i])
        box = " to ".join("(" + ", ".join(f"{c:.4g}" for c in b) + ")" for b in (lo, hi))
        raise PointCloudError(
            f"{far.size} of {len(cps)} {what}s lie far from the cloud: {what} {i} at ({where}) "
            f"is {_fmt_length(float(dist[i]))} from the nearest cloud point (accepted: within "
            f"{_fmt_length(margin)}; the cloud spans {box}); give the contacts in the cloud's "
            "frame and units"
        )
    return cps


def check_tau(tau: float, extent: float, *, what: str = "tau") -> None:
    """Refuse an inlier threshold of a tenth of the cloud's extent or more (every point an inlier)."""
    if not tau > 0:
        raise PointCloudError(f"{what} must be > 0 metres; got {tau!r}")
    if tau >= extent / 10.0:
        raise PointCloudError(
            f"{what} {tau:g} m is too large for a cloud {_fmt_length(extent)} across: it must "
            f"be below a tenth of the cloud's largest side ({extent / 10.0:.4g} m); the sensor "
            "noise sets it (0.005 m for a depth camera)"
        )
