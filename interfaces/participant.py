"""The one interface between the session runner and a participant, simulated or real.

The runner owns the task (`TaskModel`), the robot cell and the clock; a participant only sees a
`View` and answers with actions: contact input (`ContactInput`: hand-guided strokes for the
robot, or points tapped on a tablet or in an HMD), surface edits (`CropEdit`), approval of the
validated path, questionnaire answers; ``UndoContacts()`` / ``ClearContacts()`` (S1) and
``UndoCrop()`` (S2) take input back. ``Done()`` ends a step. A `View` carries only what the
condition lets the participant see at that moment: nothing (no feedback), the segmentation
after the demonstration (discrete) or after every input (continuous), the fitted primitive
only with a model overlay, the surface, path and validation only where editing and validation
are part of the condition.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

import segmentation
from interfaces.conditions import Condition
from interfaces.task import CropEdit, TaskError, TaskModel
from workpieces import as_points

if TYPE_CHECKING:  # pragma: no cover - annotations only (robot imports MuJoCo)
    import robot

__all__ = [
    "HMD_FOV_DEG",
    "STEPS",
    "ClearContacts",
    "ContactInput",
    "Done",
    "Participant",
    "UndoContacts",
    "UndoCrop",
    "View",
    "build_view",
    "display_camera",
    "look_at_camera",
]

#: the protocol steps of one session, in order (S1 = contacts, S2 = edit, S3 = plan_validate)
STEPS = ("intro", "contacts", "edit", "plan_validate", "deploy")
Step = Literal["intro", "contacts", "edit", "plan_validate", "deploy"]
Source = Literal["robot", "tablet", "hmd"]

#: HoloLens 2 field of view for holograms, horizontal x vertical (degrees)
HMD_FOV_DEG = (43.0, 29.0)


@dataclass(frozen=True)
class Done:
    """The participant ends the current step."""


@dataclass(frozen=True)
class UndoContacts:
    """Take back the last contact input (the runner restores the contacts before it)."""


@dataclass(frozen=True)
class ClearContacts:
    """Remove every contact point given so far (the segmentation is dropped with them)."""


@dataclass(frozen=True)
class UndoCrop:
    """Take back the last crop of the surface (S2)."""


@dataclass(frozen=True, eq=False)
class ContactInput:
    """One contact input: hand-guided robot strokes, or points picked on a screen / in the air.

    ``points`` (k, 3) world-frame picks (tablet, hmd); ``strokes`` the strokes the hand guides
    the robot along (robot), which the runner executes on the simulated cell, recording contacts
    above the force threshold. A robot input carries either strokes (replayed) or ``points``
    a live robot already recorded (`robot.RobotDriver` / `interfaces.hmd.RobotLink` contacts
    above 3 N; see `from_robot`), which the runner adds as they are. ``meta`` holds front-end facts the runner logs (e.g. taps that
    picked nothing). The participant's own time for the action is reported by
    `Participant.think_time_s`; the demonstration's duration comes from the simulation.
    """

    source: Source
    points: NDArray[np.float64] | None = None
    strokes: tuple[robot.Stroke, ...] = ()
    meta: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.source not in ("robot", "tablet", "hmd"):
            raise TaskError(
                f"ContactInput source must be 'robot', 'tablet' or 'hmd'; got {self.source!r}"
            )
        if self.source == "robot":
            if bool(self.strokes) == (self.points is not None):
                raise TaskError(
                    "robot ContactInput needs either strokes (replayed on the simulated cell) "
                    "or the points a live robot recorded, not both and not neither"
                )
            object.__setattr__(self, "strokes", tuple(self.strokes))
        elif self.points is None or self.strokes:
            raise TaskError(f"{self.source} ContactInput needs points (and no strokes)")
        if self.points is not None:
            pts = np.asarray(self.points, dtype=float)
            if pts.size % 3 or (pts.ndim > 1 and pts.shape[-1] != 3):
                raise TaskError(
                    f"ContactInput points must be (k, 3) world coordinates; got shape {pts.shape}"
                )
            pts = as_points(pts.reshape(-1, 3), "ContactInput points", error=TaskError)
            object.__setattr__(self, "points", pts)

    @classmethod
    def from_robot(cls, contacts: Sequence[Any] | ArrayLike) -> ContactInput:
        """A robot input from what a live robot recorded: `robot.DriverContact` samples
        (``meta`` gets their count, mean force and time span) or (k, 3) points (e.g.
        `interfaces.hmd.RobotLink.take_contacts`). May be empty (nothing pressed hard enough)."""
        items = list(contacts) if isinstance(contacts, list | tuple) else []
        if items and all(hasattr(c, "point") and hasattr(c, "force_n") for c in items):
            pts = np.array([np.asarray(c.point, dtype=float) for c in items]).reshape(-1, 3)
            forces = np.array([float(c.force_n) for c in items])
            times = np.array([float(getattr(c, "time_s", 0.0)) for c in items])
            meta = {
                "recorded": float(len(items)),
                "force_mean_n": round(float(forces.mean()), 3),
                "duration_s": round(float(times.max() - times.min()), 3),
            }
            return cls("robot", points=pts, meta=meta)
        pts = np.asarray(items if items else contacts, dtype=float).reshape(-1, 3)
        return cls("robot", points=pts, meta={"recorded": float(len(pts))})


@dataclass(frozen=True, eq=False)
class View:
    """What the participant can see now; every field the condition hides is None.

    ``object_points``: the environment cloud shown on the display (None without a display).
    ``inlier_mask``: (N,) highlighted object inliers; ``model``/``model_params``: the fitted
    primitive (only with a model overlay); ``surface``: the (edited) surface in S2; ``path`` and
    ``validation`` in S3. ``camera``: the display's `segmentation.PinholeCamera` (tablet screen or
    HMD eye) for screen-space input and edits. ``deployed``: what the robot did when the
    program ran (coverage of the target, area processed outside it), which everyone sees.
    ``updates``: feedback updates shown so far.
    """

    stage: str
    condition: Condition
    contact_points: NDArray[np.float64]
    object_points: NDArray[np.float64] | None = None
    inlier_mask: NDArray[np.bool_] | None = None
    model: str | None = None
    model_params: Any = None
    surface: segmentation.SurfaceMesh | None = None
    path: Any = None
    validation: Any = None
    camera: segmentation.PinholeCamera | None = None
    deployed: dict[str, float] | None = None
    updates: int = 0
    message: str = ""

    @property
    def shows_feedback(self) -> bool:
        return self.inlier_mask is not None


@runtime_checkable
class Participant(Protocol):
    """A participant as the runner talks to it (simulated here, a person behind a UI later)."""

    def contacts(self, view: View) -> ContactInput | UndoContacts | ClearContacts | Done: ...

    def edit(self, view: View) -> CropEdit | UndoCrop | Done: ...

    def approve(self, view: View) -> bool: ...

    def answer(self, questionnaire: str, items: Sequence[str]) -> dict[str, float]: ...

    def observe(self, view: View) -> None:
        """What the participant sees after deployment (``view.deployed``: the robot's result)."""

    def think_time_s(self) -> float:
        """Seconds the participant spent since the last call (simulated: the time model; a real
        front-end: the wall time it measured); the runner adds it to the session clock."""
        ...


def look_at_camera(
    eye: ArrayLike,
    target: ArrayLike,
    *,
    fov_deg: tuple[float, float],
    width: int,
    up: ArrayLike = (0.0, 0.0, 1.0),
) -> segmentation.PinholeCamera:
    """A pinhole camera at ``eye`` looking at ``target`` with the given (h, v) field of view."""
    e, t, u = (np.asarray(v, dtype=float) for v in (eye, target, up))
    z = t - e
    if np.linalg.norm(z) < 1e-9:
        raise TaskError(f"camera eye and target coincide at {e.tolist()}")
    z /= np.linalg.norm(z)
    x = np.cross(z, u)
    if np.linalg.norm(x) < 1e-9:
        raise TaskError(f"camera up {u.tolist()} is parallel to the viewing direction")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    fh, fv = (math.radians(a) for a in fov_deg)
    fx = width / 2 / math.tan(fh / 2)
    height = max(2, round(2 * fx * math.tan(fv / 2)))
    K = np.array([[fx, 0.0, width / 2], [0.0, fx, height / 2], [0.0, 0.0, 1.0]])
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = e
    return segmentation.PinholeCamera(K, T, int(width), int(height))


def display_camera(condition: Condition, workpiece: Any) -> segmentation.PinholeCamera | None:
    """The camera the condition's display shows the scene through (None without a display).

    tablet+projector: the GUI renders the cloud from the RGB-D camera's viewpoint (640 px,
    69 deg); hmd: the wearer stands at the workpiece's viewpoint looking at its target, with the
    HoloLens 2 hologram field of view (`HMD_FOV_DEG`).
    """
    if condition.feedback_display == "none":
        return None
    vp = workpiece.viewpoints[0]
    if condition.feedback_display == "hmd" or condition.input_device == "hmd":
        return look_at_camera(vp.eye, vp.target, fov_deg=HMD_FOV_DEG, width=860, up=vp.up)
    return look_at_camera(vp.eye, vp.target, fov_deg=(69.0, 54.0), width=640, up=vp.up)


def build_view(
    task: TaskModel,
    condition: Condition,
    stage: str,
    *,
    camera: segmentation.PinholeCamera | None = None,
    show_result: bool = True,
    deployed: dict[str, float] | None = None,
    updates: int = 0,
    message: str = "",
) -> View:
    """The view of ``task`` the condition allows at ``stage``.

    ``show_result``: whether the segmentation may be shown now — always with continuous
    feedback, with discrete feedback only once the demonstration is over (the runner says
    when), never without feedback. Only stages already computed are shown (`stage_ready`), so
    building a view never triggers a computation.
    """
    if stage not in STEPS:
        raise TaskError(f"unknown stage {stage!r}; known: {', '.join(STEPS)}")
    contacts = task.contact_points.copy()
    has_display = condition.feedback_display != "none"
    fields: dict[str, Any] = {}
    if has_display:
        fields["object_points"] = task.object_points
        fields["camera"] = camera
    seg_shown = condition.gives_feedback and show_result and task.stage_ready("segmentation")
    if seg_shown:
        result = task.segmentation
        fields["inlier_mask"] = result.object_inliers.copy()
        if condition.model_overlay and result.params is not None:
            fields["model"] = result.model
            fields["model_params"] = result.params
    if condition.edit_and_validate and stage in ("edit", "plan_validate", "deploy"):
        if task.stage_ready("cropped") or task.stage_ready("surface"):
            fields["surface"] = task.cropped
        if stage in ("plan_validate", "deploy"):
            if task.stage_ready("path"):
                fields["path"] = task.path
            if task.stage_ready("validation"):
                fields["validation"] = task.validation
    return View(
        stage=stage,
        condition=condition,
        contact_points=contacts,
        deployed=deployed,
        updates=updates,
        message=message,
        **fields,
    )
