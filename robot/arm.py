"""MJCF of the KUKA LBR iiwa 14 R820 with a flange F/T sensor and a sanding tool (`workpieces.Tool`).

Every number below carries its source. "Datasheet" is KUKA Roboter GmbH, *LBR iiwa 7 R800,
LBR iiwa 14 R820 — Specification* (Spez LBR iiwa V8, section "Technical data, LBR iiwa 14
R820": axis data table and the dimension drawing "Principal dimensions"). Numbers that KUKA
does not publish (per-link masses and inertias, reflected rotor inertia, joint friction) are
estimates and say so. The XML is written here from those facts (no public model was copied);
the geometry is capsules and cylinders, enough for contact and collision checking.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot.errors import RobotError
from workpieces.tools import DEFAULT_TOOL, Tool, ToolError, get_tool

__all__ = [
    "ARM_DOF",
    "IIWA14",
    "TOOL",
    "ArmSpec",
    "ToolSpec",
    "arm_xml",
    "link_masses_kg",
]

ARM_DOF = 7


def _deg(values: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(math.radians(v) for v in values)


@dataclass(frozen=True)
class ArmSpec:
    """Kinematic and dynamic limits of a 7-DOF arm (radians, N·m, metres, kg)."""

    name: str
    joint_range_rad: tuple[float, ...]
    joint_velocity_rad_s: tuple[float, ...]
    joint_torque_nm: tuple[float, ...]
    d_base_shoulder_m: float
    d_shoulder_elbow_m: float
    d_elbow_wrist_m: float
    d_wrist_flange_m: float
    total_mass_kg: float
    link_radius_m: tuple[float, ...]
    armature_kgm2: tuple[float, ...]
    damping_nms: tuple[float, ...]


IIWA14 = ArmSpec(
    name="KUKA LBR iiwa 14 R820",
    # Datasheet, axis data "Range of motion": A1 ±170°, A2 ±120°, A3 ±170°, A4 ±120°,
    # A5 ±170°, A6 ±120°, A7 ±175°.
    joint_range_rad=_deg((170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0)),
    # Datasheet, axis data "Speed with rated payload": A1 85°/s, A2 85°/s, A3 100°/s,
    # A4 75°/s, A5 130°/s, A6 135°/s, A7 135°/s.
    joint_velocity_rad_s=_deg((85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0)),
    # Datasheet, axis data "Max. torque": A1 320 N·m, A2 320 N·m, A3 176 N·m, A4 176 N·m,
    # A5 110 N·m, A6 40 N·m, A7 40 N·m.
    joint_torque_nm=(320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0),
    # Datasheet, principal dimensions: mounting flange to A2 360 mm, A2 to A4 420 mm,
    # A4 to A6 400 mm, A6 to the media flange face 126 mm (reach 820 mm = 420 + 400).
    d_base_shoulder_m=0.360,
    d_shoulder_elbow_m=0.420,
    d_elbow_wrist_m=0.400,
    d_wrist_flange_m=0.126,
    # Datasheet, "Weight: approx. 29.9 kg" (robot arm including the base link).
    total_mass_kg=29.9,
    # Estimate from the dimension drawing: housing radii of base, A1..A7 links (the drawing
    # shows Ø ~ 220 mm at the base narrowing to ~ 100 mm at the flange).
    link_radius_m=(0.110, 0.090, 0.090, 0.080, 0.080, 0.070, 0.065, 0.050),
    # Estimate (not published): reflected rotor inertia n² J_rotor of harmonic-drive joints,
    # order 0.1 kg·m² for the large drives and 0.03 kg·m² for the wrist.
    armature_kgm2=(0.15, 0.15, 0.10, 0.10, 0.05, 0.03, 0.03),
    # Estimate (not published): viscous joint friction. The wrist joints get 1 N·m·s/rad: MuJoCo
    # integrates this passive damping implicitly, which keeps the light wrist (≈ 0.03 kg·m²
    # about A7) stable under 62.5 Hz torque control, where the same damping in the controller
    # (D·dt/I ≈ 2) would not be; the controllers add the damping that gravity-compensation
    # mode feels like.
    damping_nms=(0.5, 0.5, 0.4, 0.4, 1.0, 1.0, 1.0),
)


@dataclass(frozen=True)
class ToolSpec:
    """What hangs on the flange: the F/T sensor (the robot's) and a sander (a `workpieces.Tool`).

    The sander's geometry, masses, pad compliance and force limit come from the `Tool` (one
    definition shared with the planner); only the sensor's figures live here. The flat names
    (``pad_radius_m``, ``body_mass_kg``, ...) read through to the tool.
    """

    tool: Tool
    # Estimate of a compact 6-axis flange F/T sensor (about Ø 80 mm × 35 mm, 0.3 kg).
    sensor_height_m: float = 0.035
    sensor_radius_m: float = 0.040
    sensor_mass_kg: float = 0.3

    @classmethod
    def of(cls, tool: str | Tool | ToolSpec | None = None) -> ToolSpec:
        """The spec of a tool name, a `workpieces.Tool` or a spec; None is `workpieces.DEFAULT_TOOL`."""
        if isinstance(tool, ToolSpec):
            return tool
        try:
            return cls(get_tool(DEFAULT_TOOL if tool is None else tool))
        except ToolError as exc:
            raise RobotError(str(exc)) from None

    @property
    def name(self) -> str:
        return self.tool.name

    @property
    def label(self) -> str:
        return self.tool.label

    @property
    def max_force_n(self) -> float:
        return self.tool.max_force_n

    @property
    def body_height_m(self) -> float:
        return self.tool.body_height_m

    @property
    def body_radius_m(self) -> float:
        return self.tool.body_radius_m

    @property
    def body_mass_kg(self) -> float:
        return self.tool.body_mass_kg

    @property
    def pad_radius_m(self) -> float:
        return self.tool.pad_radius_m

    @property
    def pad_half_height_m(self) -> float:
        return self.tool.pad_thickness_m / 2.0

    @property
    def pad_mass_kg(self) -> float:
        return self.tool.pad_mass_kg

    @property
    def pad_solref(self) -> tuple[float, float]:
        """Compliant pad contact: MuJoCo solref = (timeconst, dampratio)."""
        return self.tool.pad_solref

    @property
    def pad_solimp(self) -> tuple[float, float, float, float, float]:
        return self.tool.pad_solimp

    @property
    def pad_friction(self) -> float:
        return self.tool.pad_friction

    @property
    def length_m(self) -> float:
        """Distance from the flange face to the pad face along the tool axis."""
        return self.sensor_height_m + self.body_height_m + 2.0 * self.pad_half_height_m

    @property
    def mass_kg(self) -> float:
        """Mass below the F/T sensor's measuring plane (what the sensor carries)."""
        return self.body_mass_kg + self.pad_mass_kg

    def body_cylinders(self, arm: ArmSpec | None = None) -> tuple[tuple[float, float, float], ...]:
        """The stack above the pad as (radius, start, end) cylinders along the tool axis from
        the pad face, metres: sander body, F/T sensor and the arm's last link (flange to A6),
        for the planner's clearance check (`planning.raster_path(tool_body=...)`)."""
        spec = IIWA14 if arm is None else arm
        pad = 2.0 * self.pad_half_height_m
        body = pad + self.body_height_m
        flange = body + self.sensor_height_m
        return (
            (self.body_radius_m, pad, body),
            (self.sensor_radius_m, body, flange),
            (spec.link_radius_m[-1], flange, flange + spec.d_wrist_flange_m),
        )


#: the default tool (`workpieces.DEFAULT_TOOL`, the Ø125 mm random-orbit sander) on the sensor
TOOL = ToolSpec.of(DEFAULT_TOOL)


def _link_segments(spec: ArmSpec) -> list[tuple[float, float]]:
    """(z_start, z_end) of each link's capsule in the zero pose, base link first."""
    z2 = spec.d_base_shoulder_m
    z4 = z2 + spec.d_shoulder_elbow_m
    z6 = z4 + spec.d_elbow_wrist_m
    zf = z6 + spec.d_wrist_flange_m
    z3 = z2 + 0.5 * spec.d_shoulder_elbow_m
    z5 = z4 + 0.5 * spec.d_elbow_wrist_m
    z7 = z6 + 0.6 * spec.d_wrist_flange_m
    z1 = 0.4375 * spec.d_base_shoulder_m  # A1 housing starts above the base (drawing: 157.5 mm)
    return [(0.0, z1), (z1, z2), (z2, z3), (z3, z4), (z4, z5), (z5, z6), (z6, z7), (z7, zf)]


def link_masses_kg(spec: ArmSpec = IIWA14) -> np.ndarray:
    """Per-link masses (base, link 1..7): the datasheet's total split by capsule volume.

    KUKA publishes only the total mass; assuming one uniform density over the capsule hulls
    is the estimate used here (it makes the proximal links heavier, as the drives are).
    """
    vol = []
    for (z0, z1), r in zip(_link_segments(spec), spec.link_radius_m):
        vol.append(math.pi * r * r * (z1 - z0) + 4.0 / 3.0 * math.pi * r**3)
    v = np.asarray(vol)
    return spec.total_mass_kg * v / v.sum()


def _f(x: float) -> str:
    return f"{x:.12g}"


def arm_xml(spec: ArmSpec = IIWA14, tool: ToolSpec = TOOL) -> str:
    """MJCF <body> tree of the arm + tool, to be placed inside a mounting body.

    Names: joints ``joint1..7``, bodies ``link0..7``, ``handle`` (hand-guiding handle on the
    media flange, arm side of the sensor), ``tool``; sites ``ft_site`` (sensor measuring
    plane, on the tool), ``pad_site`` (pad face centre, z out of the pad); geom ``pad``.
    Joint axes alternate z, y, z, -y, z, y, z as on the iiwa.
    """
    seg = _link_segments(spec)
    masses = link_masses_kg(spec)
    axes = ["0 0 1", "0 1 0", "0 0 1", "0 -1 0", "0 0 1", "0 1 0", "0 0 1"]
    joint_z = [
        0.0,
        spec.d_base_shoulder_m,
        seg[3][0],
        spec.d_base_shoulder_m + spec.d_shoulder_elbow_m,
        seg[5][0],
        seg[5][1],
        seg[7][0],
    ]
    arm_geom = 'contype="2" conaffinity="1" group="1"'
    lines: list[str] = []
    _, z1 = seg[0]
    r0 = spec.link_radius_m[0]
    lines.append(
        f'<body name="link0"><geom name="link0_geom" type="cylinder" size="{_f(r0)} {_f(z1 / 2)}" '
        f'pos="0 0 {_f(z1 / 2)}" mass="{_f(masses[0])}" rgba="0.9 0.5 0.1 1" {arm_geom}/>'
    )
    zf = seg[-1][1]
    depth = 1
    parent_z = 0.0
    for i in range(ARM_DOF):
        bz = joint_z[i]
        a, b = seg[i + 1]
        r = spec.link_radius_m[i + 1]
        lo, hi = -spec.joint_range_rad[i], spec.joint_range_rad[i]
        # Capsule between the link's ends, shortened by its radius so neighbours touch.
        ca, cb = a - bz + min(r, 0.3 * (b - a)), b - bz - min(r, 0.3 * (b - a))
        if i == ARM_DOF - 1:
            geom = (
                f'<geom name="link{i + 1}_geom" type="cylinder" size="{_f(r)} {_f((b - a) / 2)}" '
                f'pos="0 0 {_f((a + b) / 2 - bz)}" mass="{_f(masses[i + 1])}" '
                f'rgba="0.8 0.8 0.8 1" {arm_geom}/>'
            )
        else:
            geom = (
                f'<geom name="link{i + 1}_geom" type="capsule" size="{_f(r)}" '
                f'fromto="0 0 {_f(ca)} 0 0 {_f(cb)}" mass="{_f(masses[i + 1])}" '
                f'rgba="{"0.9 0.5 0.1 1" if i % 2 else "0.85 0.85 0.85 1"}" {arm_geom}/>'
            )
        lines.append(
            f'<body name="link{i + 1}" pos="0 0 {_f(bz - parent_z)}">'
            f'<joint name="joint{i + 1}" type="hinge" axis="{axes[i]}" range="{_f(lo)} {_f(hi)}" '
            f'armature="{_f(spec.armature_kgm2[i])}" damping="{_f(spec.damping_nms[i])}" limited="true"/>'
            f"{geom}"
        )
        parent_z = bz
        depth += 1
    # Handle on the media flange (arm side of the sensor): where the person's hand acts.
    lines.append(
        f'<body name="handle" pos="0 0 {_f(zf - parent_z)}">'
        f'<geom name="handle_geom" type="capsule" fromto="-0.07 0 -0.03 0.07 0 -0.03" size="0.015" '
        f'mass="0.2" rgba="0.1 0.1 0.1 1" contype="0" conaffinity="0" group="1"/>'
        f'<geom name="sensor_geom" type="cylinder" size="{_f(tool.sensor_radius_m)} {_f(tool.sensor_height_m / 2)}" '
        f'pos="0 0 {_f(tool.sensor_height_m / 2)}" mass="{_f(tool.sensor_mass_kg)}" '
        f'rgba="0.3 0.3 0.35 1" {arm_geom}/>'
        "</body>"
    )
    # Tool below the sensor's measuring plane: sander body and pad.
    hz = tool.body_height_m
    pz = hz + tool.pad_half_height_m
    sr = " ".join(_f(v) for v in tool.pad_solref)
    si = " ".join(_f(v) for v in tool.pad_solimp)
    lines.append(
        f'<body name="tool" pos="0 0 {_f(zf - parent_z + tool.sensor_height_m)}">'
        '<site name="ft_site" pos="0 0 0" size="0.01" rgba="1 0 0 1"/>'
        f'<geom name="sander_geom" type="cylinder" size="{_f(tool.body_radius_m)} {_f(hz / 2)}" '
        f'pos="0 0 {_f(hz / 2)}" mass="{_f(tool.body_mass_kg)}" rgba="0.1 0.3 0.7 1" {arm_geom}/>'
        f'<geom name="pad" type="cylinder" size="{_f(tool.pad_radius_m)} {_f(tool.pad_half_height_m)}" '
        f'pos="0 0 {_f(pz)}" mass="{_f(tool.pad_mass_kg)}" rgba="0.9 0.8 0.2 1" '
        f'contype="4" conaffinity="1" condim="3" priority="1" friction="{_f(tool.pad_friction)} 0.005 0.0001" '
        f'solref="{sr}" solimp="{si}" group="1"/>'
        f'<site name="pad_site" pos="0 0 {_f(tool.length_m - tool.sensor_height_m)}" size="0.005" rgba="0 1 0 1"/>'
        "</body>"
    )
    lines.append("</body>" * (ARM_DOF + 1))
    return "\n".join(lines)


def actuator_xml(spec: ArmSpec = IIWA14) -> str:
    """``motor`` actuators with ctrlrange = the datasheet's max torques (gear 1)."""
    out = []
    for i, t in enumerate(spec.joint_torque_nm):
        out.append(
            f'<motor name="motor{i + 1}" joint="joint{i + 1}" gear="1" ctrllimited="true" '
            f'ctrlrange="{_f(-t)} {_f(t)}"/>'
        )
    return "\n".join(out)


def sensor_xml() -> str:
    """Force/torque sensor on the tool side of the flange (site ``ft_site``)."""
    return '<force name="ft_force" site="ft_site"/>\n<torque name="ft_torque" site="ft_site"/>'
