"""The error of an unreadable point-cloud file (`workpieces.io.read_cloud`).

`segmentation.load_point_cloud` raises it as `segmentation.PointCloudFileError`, a subclass that
is also a `segmentation.PointCloudError`, with the same message.
"""

from __future__ import annotations

from pathlib import Path

from workpieces.errors import WorkpieceError


class CloudFileError(WorkpieceError):
    """A point-cloud file cannot be read: ``str()`` is ``"point cloud {path}: {reason}"``."""

    def __init__(self, path: Path, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"point cloud {path}: {reason}")
