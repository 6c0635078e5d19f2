"""`LiveRobot`: the simulated robot of a browser session's robot-input conditions (issue 9 §4).

For the contact step (S1) of a condition with robot input (R-X, R-H, R-T, R-H/D, R-H/M) the
session starts a `robot.RobotDriver` (`robot.MujocoDriver` on the work cell) in hand-guiding
mode, stepping in real time on its own thread. The tablet scene gets a handle (viser transform
controls): dragging it moves the hand, and the arm follows under hand-guiding (the hand is a
spring on the pad: a handle dragged below the surface presses the pad onto it, 400 N/m times the
depth). Every control period in which the flange F/T sensor reads more than the driver's
threshold (3 N) along the surface normal gives a contact; the session hands them to the study
runner as one `ContactInput.from_robot` per stroke (when the pad has lifted off, or every
``flush_s`` while it stays down), which adds them to the `TaskModel`. The arm is drawn from the
MuJoCo state ``rate_hz`` times a second (a polyline through the joints, the pad as a disc).

`end` (on every step change, abort and shutdown) stops the drawing and the driver's threads and
removes the handle: no thread outlives the contact step.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from interfaces.participant import ContactInput
from interfaces.web.server import WebServer

if TYPE_CHECKING:  # pragma: no cover - annotations only (robot imports MuJoCo)
    from robot import DriverContact, RobotDriver

__all__ = ["LiveRobot"]

ARM = (90, 90, 100)
PAD = (230, 140, 30)
WORLD = (200, 200, 200)
#: thread names (the test checks none is left behind)
DRAW_THREAD = "LiveRobotDraw"


class LiveRobot:
    """The live simulated robot of one browser session (see the module doc).

    ``make_driver()`` gives a driver at the cell's home posture (called once per contact step,
    so every condition starts from home); it should have ``start``/``stop`` (real-time thread)
    and ``cell.surface_normals`` (`robot.MujocoDriver` has both). ``world_mesh`` (vertices,
    triangles) is drawn in grey when the condition shows no cloud (R-X: the physical workpiece
    the person would see, not feedback). ``lift_off_s``: a stroke is handed over once no contact
    came for this long; ``flush_s``: at the latest this long after its first contact.
    """

    def __init__(
        self,
        server: WebServer,
        make_driver: Callable[[], RobotDriver],
        *,
        world_mesh: tuple[NDArray[np.float64], NDArray[np.int64]] | None = None,
        rate_hz: float = 25.0,
        lift_off_s: float = 0.3,
        flush_s: float = 1.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        for name, v in (("rate_hz", rate_hz), ("lift_off_s", lift_off_s), ("flush_s", flush_s)):
            if not float(v) > 0:
                raise ValueError(f"LiveRobot {name} must be > 0; got {v}")
        self.server = server
        self.make_driver = make_driver
        self.world_mesh = world_mesh
        self.rate_hz, self.lift_off_s, self.flush_s = (
            float(rate_hz),
            float(lift_off_s),
            float(flush_s),
        )
        self._clock = clock
        self.driver: RobotDriver | None = None
        self.centre = np.zeros(3)
        self._lock = threading.Lock()
        self._inbox: list[DriverContact] = []
        self._first = self._latest = 0.0
        self._handles: dict[str, Any] = {}
        self._stop = threading.Event()
        self._draw_thread: threading.Thread | None = None
        self.frames = 0  # arm frames drawn (the drawing rate is checked in the tests)
        self._tree: tuple[Any, NDArray[np.float64]] | None = None  # the cell's surface samples
        self._tree_cell: Any = None
        self._state_listeners: list[Callable[[Any], None]] = []

    @property
    def active(self) -> bool:
        return self.driver is not None

    # ------------------------------------------------------------------ step lifecycle
    def begin(self, centre: ArrayLike, *, show_world: bool = False) -> None:
        """Start the driver (hand-guiding, real time) and show the handle and the arm; the
        scene frame is the world minus ``centre`` (the participant page's frame). A no-op
        while already running (the runner asks for contacts again after every input)."""
        if self.driver is not None:
            return
        self.centre = np.asarray(centre, dtype=float).reshape(3).copy()
        driver = self.make_driver()
        driver.on_contact(self._contact)
        driver.set_mode("hand_guiding")
        with self._lock:
            self._inbox = []
        start = getattr(driver, "start", None)
        if start is not None:
            start()
        scene = self.server.tablet.scene
        tcp = driver.state().tcp_position - self.centre
        if show_world and self.world_mesh is not None:
            v, t = self.world_mesh
            self._handles["world"] = scene.add_mesh_simple(
                "/robot/world",
                (np.asarray(v, dtype=float) - self.centre).astype(np.float32),
                np.asarray(t).astype(np.uint32),
                color=WORLD,
                side="double",
            )
        handle = scene.add_transform_controls(
            "/robot/handle",
            scale=0.12,
            disable_rotations=True,
            position=tuple(tcp),
            depth_test=False,
        )
        handle.on_update(self.on_handle)
        self._handles["handle"] = handle
        self.driver = driver  # live: drags, polls and drawing act on it from now on
        self._draw_arm(create=True)
        self._stop.clear()
        self._draw_thread = threading.Thread(target=self._draw_loop, name=DRAW_THREAD, daemon=True)
        self._draw_thread.start()

    def end(self) -> None:
        """Stop drawing and the driver (its thread joined), remove the handle and the arm.
        Contacts not yet handed over are dropped. Safe to call at any time, repeatedly."""
        thread, self._draw_thread = self._draw_thread, None
        if thread is not None:
            self._stop.set()
            thread.join()
        driver, self.driver = self.driver, None
        if driver is not None:
            stop = getattr(driver, "stop", None)
            if stop is not None:
                stop()
            driver.set_mode("hold")
        for name in list(self._handles):
            try:
                self._handles.pop(name).remove()
            except Exception:  # the server is already shutting down
                pass
        with self._lock:
            self._inbox = []

    close = end

    # ------------------------------------------------------------------ input
    def on_handle(self, event: Any) -> None:
        """The handle's callback (viser's ``TransformControlsEvent``: ``event.target.position``
        in the scene frame): the hand moves to that point, the tool axis onto the inward
        normal of the nearest surface point that faces the pad."""
        self.guide_to(np.asarray(event.target.position, dtype=float) + self.centre)

    def move_handle(self, scene_position: ArrayLike) -> None:
        """Put the handle at ``scene_position`` and fire the callback a drag in the page fires
        (scripted hands and tests)."""
        handle = self._handles.get("handle")
        if handle is None:
            raise RuntimeError("no handle: the live robot runs only in a robot-input contact step")
        pos = np.asarray(scene_position, dtype=float).reshape(3)
        handle.position = tuple(pos)
        self.on_handle(SimpleNamespace(target=handle, phase="update", client=None))

    def guide_to(self, world_point: ArrayLike) -> None:
        """Move the hand to ``world_point`` (m), pressing only as far as the point lies below
        the surface (the hand's spring)."""
        driver = self.driver
        if driver is None:
            return  # a late drag after the step ended
        p = np.asarray(world_point, dtype=float).reshape(3)
        if not np.isfinite(p).all():
            raise ValueError(f"handle position must be finite; got {p}")
        driver.guide(p, normal=self._facing_normal(p, driver.state().tcp_position))

    def _facing_normal(
        self, target: NDArray[np.float64], tcp: NDArray[np.float64]
    ) -> NDArray[np.float64] | None:
        """The outward normal of the surface point nearest ``target`` among those facing the
        pad (normal towards the TCP): a handle pushed below a thin seat must not find the
        seat's underside and flip the tool. None (keep the tool axis) without surface samples
        or when none of the nearby ones faces the pad."""
        tree = self._surface()
        if tree is None:
            return None
        kd, normals = tree
        k = min(256, len(normals))
        _, idx = kd.query(target, k=k)
        idx = np.atleast_1d(idx)
        faces = ((tcp - kd.data[idx]) * normals[idx]).sum(axis=1) > 0
        if not faces.any():
            return None
        return np.asarray(normals[idx[np.argmax(faces)]], dtype=float)

    def _surface(self) -> tuple[Any, NDArray[np.float64]] | None:
        cell = getattr(self.driver, "cell", None)
        if self._tree is None or self._tree_cell is not cell:
            samples = getattr(cell, "dense_samples", None)
            if samples is None:
                return None
            from scipy.spatial import cKDTree

            s = samples()
            self._tree = (cKDTree(np.asarray(s.points, dtype=float)), np.asarray(s.normals))
            self._tree_cell = cell
        return self._tree

    def guide_request(
        self,
        target: ArrayLike | None,
        *,
        press_force_n: float = 0.0,
        release: bool = False,
        hover_m: float = 0.02,
        lift_m: float = 0.05,
    ) -> dict[str, Any]:
        """A hand-guiding request of another front-end (the HMD's ``guide``, docs/HMD.md, with
        `interfaces.hmd.RobotLink`'s meaning): without a press the hand holds the pad
        ``hover_m`` above ``target`` along the surface normal, with ``press_force_n`` > 0 it
        presses there; ``release`` (or no target) lifts the pad ``lift_m``. Returns the ack."""
        driver = self.driver
        if driver is None:
            raise ValueError(
                "the robot is live only in the contact step of a robot-input condition"
            )
        state = driver.state()
        tcp = state.tcp_position
        press = float(press_force_n)
        if release or target is None:  # back along the tool axis
            n = -np.asarray(state.tcp_rotation, dtype=float)[:, 2]
            p, press = tcp + lift_m * n, 0.0
        else:
            t = np.asarray(target, dtype=float).reshape(3)
            if not np.isfinite(t).all():
                raise ValueError(f"guide target must be finite; got {t}")
            facing = self._facing_normal(t, tcp)
            n = np.array([0.0, 0.0, 1.0]) if facing is None else facing
            p = t + (0.0 if press > 0 else hover_m) * n
        driver.guide(p, normal=n, press_force_n=press)
        return {"mode": "hand_guiding", "target": p.tolist(), "press_force_n": press}

    def add_state_listener(self, callback: Callable[[Any], None]) -> None:
        """Call ``callback(robot_state)`` with every drawn frame (e.g. the HMD bridge's
        ``show_robot``), from the drawing thread."""
        self._state_listeners.append(callback)

    def _contact(self, contact: DriverContact) -> None:  # on the driver's stepping thread
        now = self._clock()
        with self._lock:
            if not self._inbox:
                self._first = now
            self._inbox.append(contact)
            self._latest = now

    def poll(self) -> ContactInput | None:
        """The contact source of `BrowserParticipant`: a stroke's contacts as one robot
        `ContactInput` (``meta``: count, mean and minimum force, time span), or None."""
        now = self._clock()
        with self._lock:
            if not self._inbox:
                return None
            if now - self._latest < self.lift_off_s and now - self._first < self.flush_s:
                return None
            batch, self._inbox = self._inbox, []
        act = ContactInput.from_robot(batch)
        act.meta["force_min_n"] = round(min(float(c.force_n) for c in batch), 3)
        return act

    # ------------------------------------------------------------------ drawing
    def _draw_arm(self, *, create: bool = False) -> None:
        driver = self.driver
        if driver is None:
            return
        state = driver.state()
        pts = np.asarray(state.link_positions, dtype=float) - self.centre
        segments, tcp = np.stack([pts[:-1], pts[1:]], axis=1).astype(np.float32), pts[-1]
        scene = self.server.tablet.scene
        if create:
            self._handles["arm"] = scene.add_line_segments(
                "/robot/arm", segments, ARM, thickness=0.03
            )
            self._handles["pad"] = scene.add_icosphere(
                "/robot/pad", radius=0.025, color=PAD, position=tuple(tcp)
            )
        else:
            with self.server.tablet.atomic():
                self._handles["arm"].points = segments
                self._handles["pad"].position = tuple(tcp)
        self.server.tablet.flush()
        self.frames += 1
        for cb in self._state_listeners:
            cb(state)

    def _draw_loop(self) -> None:
        period = 1.0 / self.rate_hz
        while not self._stop.wait(period):
            try:
                self._draw_arm()
            except Exception:  # a handle removed under us at the end of the step
                if self._stop.is_set():
                    return
                raise
