"""The exceptions of the planning package: one base, subclassing ValueError."""

from __future__ import annotations


class PlanningError(ValueError):
    """Base of every error raised by `planning`; catch it or ValueError.

    The message says what was wrong, where (argument name, index) and what is accepted.
    """


class RegionTooSmallError(PlanningError):
    """The region leaves the tool centre no room for one pass.

    Carries the figures a front-end needs to word the problem for a user (with the tool's
    name, see `interfaces.TaskModel.path`): how wide the region is at its widest (the diameter
    of the largest circle inside it), how wide it would have to be, and the tool radius.
    """

    def __init__(
        self,
        message: str,
        *,
        width_m: float,
        needed_width_m: float,
        tool_radius_m: float,
        area_m2: float,
        has_obstacles: bool = False,
    ) -> None:
        super().__init__(message)
        self.width_m = width_m
        self.needed_width_m = needed_width_m
        self.tool_radius_m = tool_radius_m
        self.area_m2 = area_m2
        self.has_obstacles = has_obstacles
