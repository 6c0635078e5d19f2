"""The coverage path: ordered tool poses on the surface, with their moves and contact flags."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from planning.errors import PlanningError
from planning.metrics import DroppedRegion, PathMetrics
from workpieces import as_points

if TYPE_CHECKING:
    from planning.reach import PadRoom

#: Codes of `ToolPath.move`, by index.
MOVE_KINDS: tuple[str, ...] = ("approach", "pass", "transition", "lift", "retract")
APPROACH, PASS, TRANSITION, LIFT, RETRACT = range(len(MOVE_KINDS))


def _readonly(arr: NDArray[Any]) -> NDArray[Any]:
    arr = np.array(arr, copy=True)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class ToolPath:
    """Ordered tool poses, world frame, metres.

    The tool axis of a pose is its surface normal: `normals` point away from the surface, the
    tool approaches along ``-normal``. Poses run: one approach pose `approach_height_m` above
    the first contact pose along its normal, the passes (boustrophedon), the moves between
    passes, and one retract pose above the last contact pose. Between adjacent passes the tool
    stays on the surface (`move` = transition, in contact) when the straight connection stays
    inside the allowed region; otherwise — across a hole or out of the region — it lifts to
    `approach_height_m` above the surface and comes down again (`move` = lift, not in contact).
    """

    positions: NDArray[np.float64]
    """(K, 3) tool centre on the surface (approach, retract, lift poses above it)."""
    normals: NDArray[np.float64]
    """(K, 3) unit tool axes (outward surface normals)."""
    tangents: NDArray[np.float64]
    """(K, 3) unit feed directions: direction of travel at the pose, in the tangent plane for
    contact poses."""
    pass_index: NDArray[np.int64]
    """(K,) index of the pass a pose lies on (0, 1, ... in visiting order); -1 off the passes."""
    in_contact: NDArray[np.bool_]
    """(K,) whether the tool touches the surface at the pose."""
    move: NDArray[np.int8]
    """(K,) kind of move of each pose, an index into `MOVE_KINDS`."""
    direction: NDArray[np.float64]
    """(3,) unit raster direction (long side of the minimum-area rectangle), canonically
    signed; passes run along ``+direction`` and ``-direction`` alternately."""
    feed_m_s: float = 0.05
    """Feed rate for `duration_s`, m/s."""
    spacing_m: float = field(default=float("nan"))
    """Nominal pass spacing 2 * tool_radius * (1 - overlap) (NaN if unknown)."""
    tool_radius_m: float = field(default=float("nan"))
    """Tool pad radius the path was planned for (NaN if unknown)."""
    metrics: PathMetrics | None = None
    """Quality figures of the passes (`planning.metrics`); None for a path built by hand."""
    dropped_pieces: tuple[DroppedRegion, ...] = ()
    """Pieces of the region left out (too small or too narrow for the pad), with their areas."""
    notes: tuple[str, ...] = ()
    """Repairs made to the boundary (an open chain closed, a self-intersection made valid)."""
    segment_feed_m_s: NDArray[np.float64] | None = None
    """(K-1,) planned feed of each segment, each in (0, `feed_m_s`]; None: `feed_m_s`
    throughout. `planning.curvature_feed` slows where the surface turns the tool faster than
    the cell allows (the validator holds the run to these feeds)."""
    feed_note: str = ""
    """Where and why the planned feed is below `feed_m_s` ("" when it is not)."""
    room: PadRoom | None = field(default=None, repr=False)
    """The pad-centre room the planner planned in (`planning.reach.PadRoom`, for
    `planning.pad_reach`); None for a path built by hand or read back (`from_dict`)."""

    def __post_init__(self) -> None:
        pos = as_points(self.positions, "ToolPath positions", min_rows=1, error=PlanningError)
        k = len(pos)
        arrays: dict[str, NDArray[Any]] = {"positions": pos}
        for name in ("normals", "tangents"):
            arr = as_points(getattr(self, name), f"ToolPath {name}", error=PlanningError)
            if len(arr) != k:
                raise PlanningError(f"ToolPath {name} must have shape ({k}, 3); got {arr.shape}")
            arrays[name] = arr
        for name in ("normals", "tangents"):
            norms = np.linalg.norm(arrays[name], axis=1)
            bad = np.abs(norms - 1.0) > 1e-6
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise PlanningError(
                    f"ToolPath {name} must be unit vectors; pose {i} has length {norms[i]:.6g}"
                )
        for name, dtype in (("pass_index", np.int64), ("in_contact", np.bool_), ("move", np.int8)):
            raw = np.asarray(getattr(self, name))
            if raw.shape != (k,):
                raise PlanningError(f"ToolPath {name} must have shape ({k},); got {raw.shape}")
            arrays[name] = raw.astype(dtype)
        if np.any((arrays["move"] < 0) | (arrays["move"] >= len(MOVE_KINDS))):
            raise PlanningError(
                f"ToolPath move codes must be in 0..{len(MOVE_KINDS) - 1} ({MOVE_KINDS})"
            )
        d = np.asarray(self.direction, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or abs(np.linalg.norm(d) - 1.0) > 1e-6:
            raise PlanningError(
                f"ToolPath direction must be a finite unit (3,) vector; got {d.tolist()}"
            )
        arrays["direction"] = d
        if not (np.isfinite(self.feed_m_s) and self.feed_m_s > 0):
            raise PlanningError(f"ToolPath feed_m_s must be > 0 m/s; got {self.feed_m_s}")
        if self.segment_feed_m_s is not None:
            sf = np.asarray(self.segment_feed_m_s, dtype=float)
            if sf.shape != (k - 1,):
                raise PlanningError(
                    f"ToolPath segment_feed_m_s must have one feed per segment, shape "
                    f"({k - 1},); got {sf.shape}"
                )
            bad_f = ~(np.isfinite(sf) & (sf > 0) & (sf <= self.feed_m_s * (1 + 1e-9)))
            if bad_f.any():
                i = int(np.flatnonzero(bad_f)[0])
                raise PlanningError(
                    f"ToolPath segment_feed_m_s must lie in (0, feed_m_s = {self.feed_m_s:g}] "
                    f"m/s; segment {i} has {sf[i]:g}"
                )
            arrays["segment_feed_m_s"] = sf
        for name, arr in arrays.items():
            object.__setattr__(self, name, _readonly(arr))

    def __len__(self) -> int:
        return len(self.positions)

    @property
    def length_m(self) -> float:
        """Total length of the tool centre's polyline, all moves included, metres."""
        return float(np.linalg.norm(np.diff(self.positions, axis=0), axis=1).sum())

    @property
    def contact_length_m(self) -> float:
        """Length of the polyline pieces whose both ends are in contact, metres."""
        seg = np.linalg.norm(np.diff(self.positions, axis=0), axis=1)
        both = self.in_contact[:-1] & self.in_contact[1:]
        return float(seg[both].sum())

    @property
    def planned_feeds(self) -> NDArray[np.float64]:
        """(K-1,) planned feed of each segment, m/s (`segment_feed_m_s`, else `feed_m_s`)."""
        if self.segment_feed_m_s is not None:
            return self.segment_feed_m_s
        return np.full(max(len(self) - 1, 0), self.feed_m_s)

    @property
    def planned_contact_feed_m_s(self) -> float:
        """In-contact length over its time at the planned feeds, m/s (`feed_m_s` if none)."""
        seg = np.linalg.norm(np.diff(self.positions, axis=0), axis=1)
        on = self.in_contact[:-1] & self.in_contact[1:] & (seg > 0)
        if not on.any():
            return self.feed_m_s
        return float(seg[on].sum() / (seg[on] / self.planned_feeds[on]).sum())

    @property
    def duration_s(self) -> float:
        """Time to travel `length_m` at the planned feeds, seconds."""
        if len(self) < 2:
            return 0.0
        seg = np.linalg.norm(np.diff(self.positions, axis=0), axis=1)
        return float((seg / self.planned_feeds).sum())

    @property
    def n_passes(self) -> int:
        """Number of passes (distinct pass indices >= 0)."""
        return len(np.unique(self.pass_index[self.pass_index >= 0]))

    @property
    def approach(self) -> NDArray[np.float64]:
        """(2, 3) approach move: from above the first contact pose down onto it."""
        first = int(np.flatnonzero(self.in_contact)[0]) if self.in_contact.any() else 0
        start = (
            int(np.flatnonzero(self.move == APPROACH)[0])
            if (self.move == APPROACH).any()
            else first
        )
        return self.positions[[start, first]]

    @property
    def retract(self) -> NDArray[np.float64]:
        """(2, 3) retract move: from the last contact pose up away from the surface."""
        last = int(np.flatnonzero(self.in_contact)[-1]) if self.in_contact.any() else len(self) - 1
        end = (
            int(np.flatnonzero(self.move == RETRACT)[-1]) if (self.move == RETRACT).any() else last
        )
        return self.positions[[last, end]]

    def contact_segments(self) -> NDArray[np.float64]:
        """(S, 2, 3) polyline pieces travelled in contact (both ends in contact)."""
        both = self.in_contact[:-1] & self.in_contact[1:]
        return np.stack([self.positions[:-1][both], self.positions[1:][both]], axis=1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (lists and numbers); `from_dict` inverts it."""
        return {
            "positions": self.positions.tolist(),
            "normals": self.normals.tolist(),
            "tangents": self.tangents.tolist(),
            "pass_index": self.pass_index.tolist(),
            "in_contact": self.in_contact.tolist(),
            "move": [MOVE_KINDS[m] for m in self.move],
            "direction": self.direction.tolist(),
            "feed_m_s": self.feed_m_s,
            "spacing_m": None if np.isnan(self.spacing_m) else self.spacing_m,
            "tool_radius_m": None if np.isnan(self.tool_radius_m) else self.tool_radius_m,
            "length_m": self.length_m,
            "duration_s": self.duration_s,
            "metrics": None if self.metrics is None else self.metrics.to_dict(),
            "dropped_pieces": [d.to_dict() for d in self.dropped_pieces],
            "notes": list(self.notes),
            "segment_feed_m_s": None
            if self.segment_feed_m_s is None
            else self.segment_feed_m_s.tolist(),
            "planned_contact_feed_m_s": self.planned_contact_feed_m_s,
            "feed_note": self.feed_note,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ToolPath:
        """Rebuild from `to_dict` output (derived keys length_m / duration_s are ignored)."""
        required = (
            "positions",
            "normals",
            "tangents",
            "pass_index",
            "in_contact",
            "move",
            "direction",
        )
        missing = [k for k in required if k not in data]
        if missing:
            raise PlanningError(
                f"ToolPath dict is missing keys {missing}; required: {list(required)}"
            )
        moves = []
        for i, m in enumerate(data["move"]):
            if m not in MOVE_KINDS:
                raise PlanningError(
                    f"ToolPath dict move[{i}] is {m!r}; known: {', '.join(MOVE_KINDS)}"
                )
            moves.append(MOVE_KINDS.index(m))

        def _num(key: str) -> float:
            value = data.get(key)
            return float("nan") if value is None else float(value)

        return cls(
            positions=np.asarray(data["positions"], dtype=float).reshape(-1, 3),
            normals=np.asarray(data["normals"], dtype=float).reshape(-1, 3),
            tangents=np.asarray(data["tangents"], dtype=float).reshape(-1, 3),
            pass_index=np.asarray(data["pass_index"], dtype=np.int64),
            in_contact=np.asarray(data["in_contact"], dtype=bool),
            move=np.asarray(moves, dtype=np.int8),
            direction=np.asarray(data["direction"], dtype=float),
            feed_m_s=float(data.get("feed_m_s", 0.05)),
            spacing_m=_num("spacing_m"),
            tool_radius_m=_num("tool_radius_m"),
            metrics=None if data.get("metrics") is None else PathMetrics.from_dict(data["metrics"]),
            dropped_pieces=tuple(
                DroppedRegion.from_dict(d) for d in data.get("dropped_pieces", [])
            ),
            notes=tuple(data.get("notes", ())),
            segment_feed_m_s=None
            if data.get("segment_feed_m_s") is None
            else np.asarray(data["segment_feed_m_s"], dtype=float),
            feed_note=str(data.get("feed_note", "")),
        )
