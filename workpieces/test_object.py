"""The test object of the paper's evaluation: 28 x 26 x 10 cm, built of shape primitives.

Geometry: a base slab 0.28 x 0.26 x 0.04 m; on it, one primitive per quadrant:
- `block` (x < 0, y < 0): a box 0.14 x 0.13 x 0.06 m, its top at z = 0.10 is `flat_top`;
- `ramp` (x < 0, y > 0): a height field z = 0.045 + (0.05 / 0.14)(x + 0.14), a plane rising
  towards +x at ~19.7 degrees; its top is `slope`;
- `dome` (x > 0, y < 0): a spherical cap, radius 0.06 m, height 0.04 m, on the slab (centre of
  the sphere at (0.07, -0.065, 0.02)); its curved face is `sphere_cap` (area 2πRh);
- `freeform` (x > 0, y > 0): a height field with saddle and cubic terms,
  z = 0.075 + 3 (a² - b²) + 20 a³ with a = x - 0.07, b = y - 0.065; its top is `freeform`.
All four regions are targets; the uncovered slab top and the sides are "other".
"""

from __future__ import annotations

from workpieces._geometry import FloatArray
from workpieces.parts import BoxPart, HeightFieldPart, SphereCapPart
from workpieces.regions import Region
from workpieces.sensors import Viewpoint
from workpieces.workpiece import Workpiece

LENGTH_M, WIDTH_M, HEIGHT_M = 0.28, 0.26, 0.10
BASE_M = 0.04
QX, QY = LENGTH_M / 2, WIDTH_M / 2
DOME_RADIUS_M, DOME_HEIGHT_M = 0.06, 0.04


def ramp_height(x: FloatArray, y: FloatArray) -> FloatArray:
    """Top of the ramp: a plane rising 0.05 m over its 0.14 m length."""
    return 0.045 + (0.05 / QX) * (x + QX) + 0.0 * y


def freeform_height(x: FloatArray, y: FloatArray) -> FloatArray:
    """Top of the freeform part: saddle plus cubic, centred in its quadrant."""
    a = x - QX / 2
    b = y - QY / 2
    return 0.075 + 3.0 * (a**2 - b**2) + 20.0 * a**3


def make_test_object() -> Workpiece:
    """Build the test object workpiece."""
    base = BoxPart("base", (0.0, 0.0, BASE_M / 2), (LENGTH_M, WIDTH_M, BASE_M))
    block = BoxPart(
        "block", (-QX / 2, -QY / 2, (BASE_M + HEIGHT_M) / 2), (QX, QY, HEIGHT_M - BASE_M)
    )
    ramp = HeightFieldPart(
        "ramp", (-QX / 2, QY / 2), (QX, QY), BASE_M, ramp_height, resolution_m=0.004
    )
    dome_center = (QX / 2, -QY / 2, BASE_M + DOME_HEIGHT_M - DOME_RADIUS_M)
    dome = SphereCapPart("dome", dome_center, DOME_RADIUS_M, DOME_HEIGHT_M, resolution_m=0.002)
    freeform = HeightFieldPart(
        "freeform", (QX / 2, QY / 2), (QX, QY), BASE_M, freeform_height, resolution_m=0.002
    )
    regions = [
        Region(
            "flat_top",
            "target",
            "flat top facet of the block (z = 0.10 m)",
            "flat_top",
            (("block", "top"),),
        ),
        Region(
            "slope",
            "target",
            "inclined planar facet of the ramp (~19.7 degrees)",
            "slope",
            (("ramp", "top"),),
        ),
        Region(
            "sphere_cap",
            "target",
            "spherical cap, R = 0.06 m, h = 0.04 m",
            "sphere_cap",
            (("dome", "cap"),),
        ),
        Region(
            "freeform",
            "target",
            "freeform saddle/cubic height field",
            "freeform",
            (("freeform", "top"),),
        ),
    ]
    return Workpiece(
        "test_object",
        (LENGTH_M, WIDTH_M, HEIGHT_M),
        (base, block, ramp, dome, freeform),
        regions,
        default_target="freeform",
        # its regions are 8-15 cm across: narrower than the Ø125 mm pad needs room for
        default_tool="detail50",
        # A camera moved to two stands: ~0.8 m in front of and above the object, looking down
        # at ~58 degrees (the view of the study's participant), then nearly overhead. From the
        # front alone the block shades a strip of the slope (~10 % of it unseen); the overhead
        # view sees it, so every target region is scanned whole (tests/workpieces/test_scan.py).
        # (A second view from behind sees it too, but also the block's back wall, and Poisson
        # then rounds the flat top's back edge: flat_top's planned coverage fell 0.97 -> 0.94.)
        viewpoints=(
            Viewpoint((0.0, -0.4, 0.75), (0.0, 0.0, 0.07)),
            Viewpoint((0.0, -0.1, 0.8), (0.0, 0.0, 0.07)),
        ),
        description="test object 28 x 26 x 10 cm of shape primitives (segmentation evaluation)",
    )
