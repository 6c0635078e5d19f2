"""The robot's one check of what it is given as a path: a `planning.ToolPath`, typed.

A ToolPath has already checked its poses ((K, 3) finite positions, unit normals, K >= 1,
per-pose flags of length K), so the robot reads its fields and checks nothing else.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - annotations only
    from planning import ToolPath


def check_path(path: object, what: str = "path") -> ToolPath:
    """``path`` itself when it is a `planning.ToolPath`, else a TypeError naming what was given."""
    from planning import ToolPath  # robot → planning is allowed; lazy keeps `import robot` light

    if not isinstance(path, ToolPath):
        kind = type(path)
        raise TypeError(
            f"{what} must be a planning.ToolPath (planning.raster_path makes one); "
            f"got {kind.__module__}.{kind.__qualname__}"
        )
    return path
