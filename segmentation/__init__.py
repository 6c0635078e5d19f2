"""Point clouds in, surface models out: IO and validation, shape primitives, the contact-point-guided RANSAC (Algorithm 1), Poisson surface, cropping, boundaries."""

from segmentation.errors import (
    ContactPointsFarWarning,
    PointCloudError,
    PointCloudFileError,
    SegmentationError,
    UnknownPrimitiveError,
)
from segmentation.io import FORMATS, downsample, load_point_cloud, remove_outliers, validate_points
from segmentation.primitives import (
    PRIMITIVES,
    LineModel,
    LinePrimitive,
    Model,
    PlaneModel,
    PlanePrimitive,
    Poly2Primitive,
    Poly3Primitive,
    PolyModel,
    Primitive,
    SphereModel,
    SpherePrimitive,
    get_primitive,
)
from segmentation.result import SegmentationResult
from segmentation.segmenter import DEFAULT_PRIMITIVES, ContactPointSegmenter
from segmentation.surface import SurfaceMesh
from segmentation.surface_boundary import BoundaryLoop, boundary_contours, boundary_loops
from segmentation.surface_clean import (
    DEFAULT_MIN_PIECE_AREA_M2,
    CleanedSurface,
    DroppedPiece,
    clean_surface,
)
from segmentation.surface_crop import Box3D, PinholeCamera, crop, submesh
from segmentation.surface_reconstruct import (
    MIN_SURFACE_POINTS,
    TASK_SUBDIVISIONS,
    default_trim_distance,
    poisson_grid,
    reconstruct_surface,
    task_cell_m,
)
from segmentation.units import (
    TABLE_TOP_EXTENT_M,
    UNITS,
    check_contacts_near_cloud,
    check_table_top,
    check_tau,
    extent_m,
    unit_scale,
)

__all__ = [
    "DEFAULT_MIN_PIECE_AREA_M2",
    "DEFAULT_PRIMITIVES",
    "FORMATS",
    "MIN_SURFACE_POINTS",
    "PRIMITIVES",
    "TABLE_TOP_EXTENT_M",
    "TASK_SUBDIVISIONS",
    "UNITS",
    "BoundaryLoop",
    "Box3D",
    "CleanedSurface",
    "ContactPointSegmenter",
    "ContactPointsFarWarning",
    "DroppedPiece",
    "LineModel",
    "LinePrimitive",
    "Model",
    "PinholeCamera",
    "PlaneModel",
    "PlanePrimitive",
    "PointCloudError",
    "PointCloudFileError",
    "Poly2Primitive",
    "Poly3Primitive",
    "PolyModel",
    "Primitive",
    "SegmentationError",
    "SegmentationResult",
    "SphereModel",
    "SpherePrimitive",
    "SurfaceMesh",
    "UnknownPrimitiveError",
    "boundary_contours",
    "boundary_loops",
    "check_contacts_near_cloud",
    "check_table_top",
    "check_tau",
    "clean_surface",
    "crop",
    "default_trim_distance",
    "downsample",
    "extent_m",
    "get_primitive",
    "load_point_cloud",
    "poisson_grid",
    "reconstruct_surface",
    "remove_outliers",
    "submesh",
    "task_cell_m",
    "unit_scale",
    "validate_points",
]
