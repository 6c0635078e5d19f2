"""Finishing tools: one definition of each pad, shared by the planner and the MuJoCo cell.

A tool is what the robot carries below its flange force/torque sensor: a sander body and a
round compliant pad. The planner needs the pad radius (pass spacing, edge insets, keep-out
distances); the robot cell needs the geometry, masses and the pad's contact compliance; the
validation and the command line need the largest force the tool takes. Keeping all of it in
one frozen record means a study that switches tools switches every stage at once.

Figures are estimates of typical tools, stated per field; none is a measured datasheet value
unless the comment says so.
"""

from __future__ import annotations

from dataclasses import dataclass

from workpieces.errors import WorkpieceError

__all__ = ["DEFAULT_TOOL", "TOOLS", "Tool", "ToolError", "get_tool", "tool_names"]


class ToolError(WorkpieceError):
    """An unknown tool name or a tool whose parameters cannot describe a real pad."""


@dataclass(frozen=True)
class Tool:
    """A sander (body + round pad) on the flange F/T sensor."""

    name: str
    description: str
    pad_diameter_m: float
    """Pad diameter: the footprint the planner covers with."""
    pad_thickness_m: float
    pad_mass_kg: float
    body_height_m: float
    body_radius_m: float
    body_mass_kg: float
    max_force_n: float
    """Largest normal force the pad and its backing take (the validation's and the CLI's bound)."""
    pad_solref: tuple[float, float] = (0.02, 1.0)
    """MuJoCo contact (timeconst, dampratio) of the compliant pad: a 10-20 N press gives a few
    millimetres of penetration (tuned in tests/robot)."""
    pad_solimp: tuple[float, float, float, float, float] = (0.1, 0.95, 0.01, 0.5, 2.0)
    pad_friction: float = 0.3

    def __post_init__(self) -> None:
        positive = {
            "pad_diameter_m": self.pad_diameter_m,
            "pad_thickness_m": self.pad_thickness_m,
            "pad_mass_kg": self.pad_mass_kg,
            "body_height_m": self.body_height_m,
            "body_radius_m": self.body_radius_m,
            "body_mass_kg": self.body_mass_kg,
            "max_force_n": self.max_force_n,
        }
        for field_name, value in positive.items():
            if not value > 0:
                raise ToolError(f"tool {self.name!r}: {field_name} must be > 0; got {value!r}")
        if not 0.01 <= self.pad_diameter_m <= 0.5:
            raise ToolError(
                f"tool {self.name!r}: pad_diameter_m {self.pad_diameter_m!r} is not a sanding "
                "pad (accepted: 0.01 to 0.5 m)"
            )

    @property
    def pad_radius_m(self) -> float:
        return self.pad_diameter_m / 2.0

    @property
    def label(self) -> str:
        """How the tool is named to a user: 'Ø125 mm random-orbit sander'."""
        return f"Ø{self.pad_diameter_m * 1000:.0f} mm {self.description}"


TOOLS: dict[str, Tool] = {
    "orbital125": Tool(
        name="orbital125",
        description="random-orbit sander",
        # Ø125 mm is the common random-orbit pad (the task's tool); 10 mm thick hook-and-loop
        # pad about 0.1 kg; a compact electric sander body without handle about 0.9 kg,
        # Ø120 x 90 mm (manufacturers state ~1 kg for the whole tool).
        pad_diameter_m=0.125,
        pad_thickness_m=0.010,
        pad_mass_kg=0.1,
        body_height_m=0.090,
        body_radius_m=0.060,
        body_mass_kg=0.9,
        # Robotic sanding of wood uses 10-40 N; beyond ~60 N a soft pad bottoms out.
        max_force_n=60.0,
    ),
    "detail50": Tool(
        name="detail50",
        description="detail sanding pad",
        # A Ø50 mm detail pad on a small pneumatic or electric sander: pad 8 mm, ~0.03 kg;
        # body Ø50 x 80 mm, ~0.5 kg.
        pad_diameter_m=0.050,
        pad_thickness_m=0.008,
        pad_mass_kg=0.03,
        body_height_m=0.080,
        body_radius_m=0.025,
        body_mass_kg=0.5,
        # The small pad carries less: ~25 N keeps the pressure (~13 kPa) near that of the
        # Ø125 mm pad at 60 N (~5 kPa) times the usual factor for detail work.
        max_force_n=25.0,
        pad_solref=(0.02, 1.0),
    ),
}

#: the tool of a task that names none (the paper's random-orbit sander)
DEFAULT_TOOL = "orbital125"


def tool_names() -> tuple[str, ...]:
    return tuple(TOOLS)


def get_tool(tool: str | Tool) -> Tool:
    """The tool of that name (a `Tool` passes through); ToolError listing the known names."""
    if isinstance(tool, Tool):
        return tool
    try:
        return TOOLS[tool]
    except (KeyError, TypeError):
        raise ToolError(
            f"unknown tool {tool!r}; known tools: {', '.join(TOOLS)} (`surfstudy tools` lists them)"
        ) from None
