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
MuJoCo state ``rate_hz`` times a second: every robot geom (links, F/T sensor, sander, pad) as a
mesh of its shape, posed by MuJoCo forward kinematics of the driver's joints
(`robot.geom_poses`, as the S3 replay); a polyline through the joints for a driver without a
MuJoCo model (a real arm).

The experimenter console gets the same handle and arm in its own scene
(`WebServer.console_scene`, console token), with the workpiece in grey: a drag there guides
the robot exactly as the participant's does, and each handle follows the other's drags.

`end` (on every step change, abort and shutdown) stops the drawing and the driver's threads and
removes the handles, and returns the contacts recorded but not handed over yet (the last
stroke when Done is pressed while the pad is down): no thread outlives the contact step.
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
from interfaces.web.scene import geom_mesh
from interfaces.web.server import WebServer

if TYPE_CHECKING:  # pragma: no cover - annotations only (robot imports MuJoCo)
    from robot import DriverContact, RobotDriver

__all__ = ["LiveRobot"]

ARM = (90, 90, 100)
PAD = (230, 140, 30)
WORLD = (200, 200, 200)
UP = np.array([0.0, 0.0, 1.0])
#: the arm is redrawn when a joint moved more than this (0.1 mm at 1 m)
MOVED_RAD = 1e-4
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
        self.frames = 0  # arm states read and published (the rate is checked in the tests)
        self._drawn_q: NDArray[np.float64] | None = None  # the joints the scenes show
        self._tree: tuple[Any, NDArray[np.float64]] | None = None  # the cell's surface samples
        self._tree_cell: Any = None
        self._state_listeners: list[Callable[[Any], None]] = []
        self._geoms: tuple[Any, ...] = ()  # the robot geoms drawn as meshes (none: polyline)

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
        tcp = driver.state().tcp_position - self.centre
        self._geoms = _robot_geoms(driver)
        for prefix, scene in self._scenes():
            world = prefix == "console/" or show_world  # the experimenter sees the workpiece
            if world and self.world_mesh is not None:
                v, t = self.world_mesh
                self._handles[prefix + "world"] = scene.add_mesh_simple(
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
            self._handles[prefix + "handle"] = handle
        self._aim_console_camera(tcp, driver.state().link_positions[0] - self.centre)
        self.driver = driver  # live: drags, polls and drawing act on it from now on
        self._draw_arm(create=True)
        self._stop.clear()
        self._draw_thread = threading.Thread(target=self._draw_loop, name=DRAW_THREAD, daemon=True)
        self._draw_thread.start()

    def _scenes(self) -> list[tuple[str, Any]]:
        """(handle-name prefix, viser scene) of every page the robot is drawn in."""
        out: list[tuple[str, Any]] = [("", self.server.tablet.scene)]
        console = getattr(self.server, "console_scene", None)
        if console is not None:
            out.append(("console/", console.scene))
        return out

    def _aim_console_camera(self, tcp: NDArray[np.float64], base: NDArray[np.float64]) -> None:
        """The console's camera looks at the workpiece (or the pad) from the side, above: at a
        right angle to the line from the robot's base, so the arm does not hide the part."""
        console = getattr(self.server, "console_scene", None)
        if console is None:
            return
        if self.world_mesh is not None:
            v = np.asarray(self.world_mesh[0], dtype=float) - self.centre
            lo, hi = v.min(axis=0), v.max(axis=0)
            look, size = (lo + hi) / 2, float(max(np.max(hi - lo), 0.3))
        else:
            look, size = np.asarray(tcp, dtype=float), 0.6
        reach = look - base
        reach[2] = 0.0
        norm = float(np.linalg.norm(reach))
        side = (
            np.array([1.0, 0.0, 0.0])
            if norm < 1e-6
            else np.array([-reach[1], reach[0], 0.0]) / norm
        )
        eye = look + size * (1.3 * side + 0.9 * UP - 0.4 * reach / max(norm, 1e-6))
        iv = console.initial_camera
        iv.position, iv.look_at, iv.up = tuple(eye), tuple(look), tuple(UP)
        for client in console.get_clients().values():
            client.camera.position = eye
            client.camera.look_at = look
            client.camera.up_direction = UP

    def end(self) -> ContactInput | None:
        """Stop drawing and the driver (its thread joined), remove the handles and the arm.
        Returns the contacts recorded but not handed over yet as one last robot
        `ContactInput` (as `poll` would have), or None. Safe to call at any time, repeatedly."""
        thread, self._draw_thread = self._draw_thread, None
        if thread is not None:
            self._stop.set()
            thread.join()
        driver, self.driver = self.driver, None
        if driver is not None:
            stop = getattr(driver, "stop", None)
            if stop is not None:
                stop()  # no contact comes after this
            driver.set_mode("hold")
        for name in list(self._handles):
            try:
                self._handles.pop(name).remove()
            except Exception:  # the server is already shutting down
                pass
        with self._lock:
            batch, self._inbox = self._inbox, []
        return _stroke(batch) if batch else None

    def close(self) -> None:
        """`end`, dropping what it returns (shutdown)."""
        self.end()

    # ------------------------------------------------------------------ input
    def on_handle(self, event: Any) -> None:
        """The handle's callback (viser's ``TransformControlsEvent``: ``event.target.position``
        in the scene frame): the hand moves to that point, the tool axis onto the inward
        normal of the nearest surface point that faces the pad. The other page's handle is
        put there too (the tablet's and the console's handle are one hand)."""
        position = np.asarray(event.target.position, dtype=float)
        for name in ("handle", "console/handle"):
            other = self._handles.get(name)
            if other is not None and other is not event.target:
                try:
                    other.position = tuple(position)
                except Exception:  # removed at the end of the step
                    pass
        self.guide_to(position + self.centre)

    def move_handle(self, scene_position: ArrayLike, *, page: str = "tablet") -> None:
        """Put the handle of ``page`` ("tablet" or "console") at ``scene_position`` and fire
        the callback a drag in that page fires (scripted hands and tests)."""
        if page not in ("tablet", "console"):
            raise ValueError(f"page must be 'tablet' or 'console'; got {page!r}")
        handle = self._handles.get("handle" if page == "tablet" else "console/handle")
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
        return _stroke(batch)

    # ------------------------------------------------------------------ drawing
    def _draw_arm(self, *, create: bool = False) -> None:
        driver = self.driver
        if driver is None:
            return
        state = driver.state()
        q = np.asarray(state.q, dtype=float)
        if create or self._drawn_q is None or np.abs(q - self._drawn_q).max() > MOVED_RAD:
            self._drawn_q = q.copy()
            self._update_scenes(driver, state, create=create)
        self.frames += 1
        for cb in self._state_listeners:
            cb(state)

    def _update_scenes(self, driver: Any, state: Any, *, create: bool) -> None:
        """Create or move the arm in every scene (only when it moved: an update makes each
        page render a frame, and a software-rendered frame costs a tablet's browser)."""
        pts = np.asarray(state.link_positions, dtype=float) - self.centre
        tcp = pts[-1]
        poses = _poses(driver, state, self._geoms) if self._geoms else None
        for prefix, scene in self._scenes():
            server = self.server.tablet if prefix == "" else self.server.console_scene
            if poses is not None:
                position = poses.position[0] - self.centre.astype(np.float32)
                wxyz = poses.wxyz[0]
                if create:
                    for j, g in enumerate(self._geoms):
                        verts, tris = geom_mesh(g.shape, g.size)
                        self._handles[f"{prefix}arm/{g.name}"] = scene.add_mesh_simple(
                            f"/robot/arm/{g.name}",
                            verts,
                            tris,
                            color=tuple(int(255 * c) for c in g.rgba[:3]),
                            flat_shading=False,
                            position=tuple(position[j]),
                            wxyz=tuple(wxyz[j]),
                        )
                else:
                    with server.atomic():
                        for j, g in enumerate(self._geoms):
                            handle = self._handles[f"{prefix}arm/{g.name}"]
                            handle.position = position[j]
                            handle.wxyz = wxyz[j]
            else:  # no MuJoCo model (a real arm): line segments through the joints
                segments = np.stack([pts[:-1], pts[1:]], axis=1).astype(np.float32)
                if create:
                    self._handles[prefix + "arm"] = scene.add_line_segments(
                        "/robot/arm", segments, ARM, thickness=0.03
                    )
                    self._handles[prefix + "pad"] = scene.add_icosphere(
                        "/robot/pad", radius=0.025, color=PAD, position=tuple(tcp)
                    )
                else:
                    with server.atomic():
                        self._handles[prefix + "arm"].points = segments
                        self._handles[prefix + "pad"].position = tuple(tcp)
            server.flush()

    def _draw_loop(self) -> None:
        period = 1.0 / self.rate_hz
        while not self._stop.wait(period):
            try:
                self._draw_arm()
            except Exception:  # a handle removed under us at the end of the step
                if self._stop.is_set():
                    return
                raise


def _stroke(batch: list[DriverContact]) -> ContactInput:
    """A stroke's contacts as one robot `ContactInput` (``meta`` with the minimum force)."""
    act = ContactInput.from_robot(batch)
    act.meta["force_min_n"] = round(min(float(c.force_n) for c in batch), 3)
    return act


def _robot_geoms(driver: Any) -> tuple[Any, ...]:
    """The robot geoms of a MuJoCo driver's cell (`robot.robot_geoms`); () without a model."""
    model = getattr(getattr(driver, "cell", None), "model", None)
    if model is None:
        return ()
    from robot.replay import robot_geoms

    return robot_geoms(model)


def _poses(driver: Any, state: Any, geoms: tuple[Any, ...]) -> Any:
    """The geoms' world poses now: MuJoCo forward kinematics of the driver's joints, by
    `robot.geom_poses` on a one-frame record (the S3 replay's code; the cell is untouched),
    as the HMD bridge sends them (`interfaces.hmd.server.live_geom_poses`)."""
    from interfaces.hmd.server import live_geom_poses

    return live_geom_poses(driver.cell, state)
