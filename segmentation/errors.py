"""The exceptions and warnings of the segmentation package: one base, subclassing ValueError."""

from __future__ import annotations

from workpieces.cloud_error import CloudFileError


class SegmentationError(ValueError):
    """Base of every error raised by `segmentation`; catch it or ValueError."""


class PointCloudError(SegmentationError):
    """A point cloud (file or array) is unusable: the message names the source and the reason."""


class PointCloudFileError(PointCloudError, CloudFileError):
    """An unreadable point-cloud file: the reader's `CloudFileError` (same message, ``path`` and
    ``reason``), catchable as this package's `PointCloudError` too."""


class UnknownPrimitiveError(SegmentationError):
    """A shape primitive name is not in the registry; the message lists the known names."""

    def __init__(self, name: object, known: tuple[str, ...]) -> None:
        self.name = name
        self.known = known
        super().__init__(f"unknown primitive {name!r}; known: {', '.join(known)}")


class ContactPointsFarWarning(UserWarning):
    """Contact points lie farther from the object points than expected (wrong frame or units?)."""
