"""`BrowserParticipant`: a person at the tablet, behind the `interfaces.Participant` interface.

The session runner calls ``contacts(view)``, ``edit(view)``, ``approve(view)``,
``answer(questionnaire, items)`` exactly as it calls a simulated participant; each call draws
the view in the browser and blocks until the page sends the input:

- contacts (S1): the environment cloud (downsampled, in a centred frame, float32, points a few
  millimetres big), contact points red, the current inliers blue when the view carries them
  (the runner's `build_view` leaves them out as the condition's feedback timing says), the
  fitted primitive drawn (purple: the cloud near the inliers projected onto it) only with a
  model overlay. Tablet input: the scene page's own listener (static/scene_taps.js) sends a
  tap's canvas position before viser's client sees it (so no render starts on the tap: the
  highlight it causes is drawn in the next frame, not the one after), the server picks along
  that pixel's ray of the client's camera (`scene.pixel_ray`, `scene.pick_point`; viser's
  click, picked the same way, is the fallback) and returns one `ContactInput`; robot input:
  the contacts come from ``live_robot`` (a
  `LiveRobot`: the simulated arm hand-guided through the scene's handle, started for the
  contact step and ended with it), from ``contact_source`` (a queue or a poll function giving
  `ContactInput` / `Done`), or from ``demonstrate`` (the "Demonstrate (simulated stroke)"
  fallback button); a tap is not accepted.
- edit (S2): the yellow Poisson surface; a rectangle drag returns ``CropEdit(screen_rect=...,
  camera=...)`` with the client's camera at that moment.
- plan_validate (S3): the path on the surface and the validation replayed: the arm and tool
  drawn from the report's recorded MuJoCo states (`robot.ExecutionRecord`; forward kinematics
  of the recorded joints, `scene.arm_animation`) with the pad's executed trace, at most
  ``replay_s`` long (a marker on the path when the report has no record); approve or edit
  again, on the page or, when the condition's display is the HMD, in the headset
  (``put_input(True | False)``).
- answer: the questionnaire page; only a complete, on-scale submit returns.

What the condition does not allow is neither drawn (the view does not carry it) nor accepted
(buttons are not offered, their messages are refused by the server, taps outside the tablet
contact step are ignored). Undo / clear of contacts (once there is one) and undo of a crop
return ``UndoContacts`` / ``ClearContacts`` / ``UndoCrop``, which the runner applies. Another
front-end (the HMD bridge of `surfstudy session`) sees every view through
`add_view_listener` and gives input through `put_input`.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

import interfaces.participant as participant_api
from interfaces.participant import ContactInput, Done, View
from interfaces.task import CropEdit
from interfaces.web import scene as sc
from interfaces.web.projector import ProjectorConfig
from interfaces.web.questionnaires import AnswerError, check_answers, page_spec
from interfaces.web.robot_input import LiveRobot
from interfaces.web.server import WebServer

__all__ = ["BrowserParticipant", "SessionAborted"]

ContactSource = Callable[[], "ContactInput | Done | None"] | queue.Queue

STEP_LABELS = {
    "contacts": "S1: give contact points",
    "edit": "S2: remove what should not be processed (drag a rectangle)",
    "plan_validate": "S3: check the planned path",
    "deploy": "The robot runs the program",
}


class SessionAborted(BaseException):
    """The experimenter aborted the session (BaseException: the runner's task-core error
    handling, which catches Exception, must not swallow it)."""


def _runner_action(name: str) -> Any:
    return getattr(participant_api, name, None)


class BrowserParticipant:
    """The participant at the browser; implements `interfaces.Participant` (see module doc)."""

    def __init__(
        self,
        server: WebServer,
        *,
        contact_source: ContactSource | None = None,
        demonstrate: Callable[[int], ContactInput] | None = None,
        live_robot: LiveRobot | None = None,
        projector: ProjectorConfig | None = None,
        max_points: int = 60_000,
        point_size_m: float = 0.003,
        pick_radius_px: float = 12.0,
        seed: int = 0,
        poll_s: float = 0.05,
        replay_s: float = 20.0,
    ) -> None:
        self.server = server
        self.contact_source = contact_source
        self.demonstrate = demonstrate
        self.live_robot = live_robot
        self._demos = 0
        self.projector = projector
        self.max_points = max_points
        self.point_size_m = point_size_m
        self.pick_radius_px = pick_radius_px
        self.seed = seed
        self.poll_s = poll_s
        self._seq = 0
        self._page: dict[str, Any] = {"page": "wait", "seq": 0, "buttons": []}
        self._spec: dict[str, Any] | None = None
        self._condition: Any = None
        self._lock = threading.Lock()
        self._abort: str | None = None
        self._last = time.monotonic()
        self._points: NDArray[np.float64] | None = None  # full object cloud (world)
        self._idx: NDArray[np.int64] | None = None  # displayed subset
        self._centre = np.zeros(3)
        self._shown: NDArray[np.float64] | None = None  # displayed points, centred frame
        self._proj_mask: NDArray[np.bool_] | None = None  # inliers on the projector now
        self._handles: dict[str, Any] = {}
        self._proj_handles: dict[str, Any] = {}
        self._animate: threading.Event | None = None
        self._arm: sc.ArmAnimation | None = None  # the S3 replay being shown
        self._arm_frame = 0  # the replay's frame last sent to the page
        self.replay_s = replay_s
        self.last_camera: Any = None
        self._tap_since = 0  # first page seq of the current run of tap-taking contact pages
        self._camera_client: int | None = None  # the tablet client whose camera moved last
        self._view_listeners: list[Callable[[View], None]] = []
        self._done_after_stroke = False  # Done came with the live robot's last stroke
        server.add_action_check(self._check)
        server.tablet.scene.on_click()(self._on_click)
        server.tablet.on_client_connect(self._watch_camera)
        server.projector.on_client_connect(self._fix_projector_camera)
        server.projector.scene.set_background_image(
            np.zeros((16, 16, 3), dtype=np.uint8), format="png"
        )
        self._init_projector_camera()
        self._publish("wait", message="Please wait for the experimenter.")

    # ---------------------------------------------------------------- other front-ends
    def add_view_listener(self, callback: Callable[[View], None]) -> None:
        """Call ``callback(view)`` with every view this participant is shown (e.g. an HMD
        bridge's ``show``), so another front-end shows the same thing."""
        self._view_listeners.append(callback)

    def put_input(self, act: Any) -> None:
        """Input from another front-end (e.g. the HMD bridge): a `ContactInput`, `Done` or an
        undo/clear action, answered to the runner's pending ``contacts`` / ``edit`` call (or
        the next one) exactly as if the page had sent it; ``True`` / ``False`` approves /
        rejects the path in S3 (``approve``) when the condition's display is the HMD."""
        self.server.participant_actions.put({"type": "source", "input": act})

    def _mirror(self, view: View) -> None:
        for cb in self._view_listeners:
            cb(view)

    # ---------------------------------------------------------------- Participant interface
    def contacts(self, view: View) -> ContactInput | Done:
        self._condition = view.condition
        self._mirror(view)
        self._draw(view)
        device = view.condition.input_device
        tablet = self._taps_accepted(device)
        live = self.live_robot if device == "robot" else None
        if self._done_after_stroke:  # the last stroke was handed over first: now Done
            self._done_after_stroke = False
            return Done()
        if live is not None:  # hand-guiding the simulated arm through the page's handle
            live.begin(self._centre, show_world=view.object_points is None)
        buttons = []
        if device == "robot" and self.demonstrate is not None:
            buttons.append("demonstrate")  # the labelled fallback for piloting
        if len(view.contact_points):
            if _runner_action("UndoContacts") is not None:
                buttons += ["undo", "clear"]
            buttons.append("done")
        hint = {
            "tablet": "Tap the surface to add contact points.",
            "robot": "Drag the handle: guide the robot's pad onto the surface and press."
            if live is not None
            else "Guide the robot onto the surface.",
            "hmd": "HMD emulation: tap where you would air-tap."
            if tablet
            else "Select points in the headset.",
        }[device]
        self._publish(
            "scene", step="contacts", buttons=buttons, message=view.message or hint, taps=tablet
        )
        try:
            act = self._contact_input(tablet, device, live)
        except BaseException:  # SessionAborted, shutdown: no driver thread left behind
            if live is not None:
                live.end()
            raise
        if live is not None and isinstance(act, Done):  # the step ends
            rest = live.end()  # the robot stopped: contacts it recorded but not handed over
            if rest is not None:
                self._done_after_stroke = True  # the runner adds them, asks again: Done
                return rest
        return act

    def _contact_input(
        self, tablet: bool, device: Any, live: LiveRobot | None
    ) -> ContactInput | Done:
        """Wait for the contact step's next input (tap, live robot stroke, source, button)."""
        while True:
            msg = self._next(poll_source=not tablet, live=live)
            kind = msg.get("type")
            if kind == "source":
                return msg["input"]  # type: ignore[no-any-return]
            if kind == "tap" and tablet:
                if "point" in msg:  # picked in viser's click callback (`_on_click`)
                    return ContactInput(device, points=msg["point"][None, :], meta=msg["meta"])
                u, v = float(msg["u"]), float(msg["v"])
                size = (msg["w"], msg["h"]) if "w" in msg and "h" in msg else None
                picked = self._pick_screen(u, v, size)
                if picked is not None:
                    meta = {"screen_u": u, "screen_v": v}
                    return ContactInput(device, points=picked[None, :], meta=meta)
            if kind == "action":
                if msg["name"] == "done":
                    return Done()
                if msg["name"] == "demonstrate" and self.demonstrate is not None:
                    self._demos += 1
                    return self.demonstrate(self._demos)
                if msg["name"] == "undo":
                    return _runner_action("UndoContacts")()  # type: ignore[no-any-return]
                if msg["name"] == "clear":
                    return _runner_action("ClearContacts")()  # type: ignore[no-any-return]

    def edit(self, view: View) -> CropEdit | Done:
        self._condition = view.condition
        self._mirror(view)
        self._draw(view)
        buttons = ["done"]
        if view.surface is not None and _runner_action("UndoCrop") is not None:
            buttons.insert(0, "undo_crop")
        self._publish("scene", step="edit", buttons=buttons, message=view.message)
        # A plain left drag selects a rectangle only in this step (it would block orbiting
        # the camera in the others).
        scene = self.server.tablet.scene
        scene.on_rect_select()(self._on_rect)
        try:
            while True:
                msg = self._next()
                if msg.get("type") == "source":  # put_input: e.g. a crop in the HMD
                    act = msg["input"]
                    undo = _runner_action("UndoCrop")
                    if isinstance(act, CropEdit | Done) or (undo and isinstance(act, undo)):
                        return act  # type: ignore[no-any-return]
                    continue  # a late contact input from S1: not an edit
                if msg.get("type") == "rect":
                    return CropEdit(screen_rect=msg["screen_rect"], camera=msg["camera"])
                if msg.get("type") == "action":
                    if msg["name"] == "done":
                        return Done()
                    if msg["name"] == "undo_crop":
                        return _runner_action("UndoCrop")()  # type: ignore[no-any-return]
        finally:
            scene.remove_rect_select_callback(self._on_rect)

    def approve(self, view: View) -> bool:
        self._condition = view.condition
        self._mirror(view)
        self._draw(view)
        report = "validation: no report"
        if view.validation is not None:
            d = view.validation.to_dict()
            report = (
                "validation ok"
                if d.get("ok")
                else ("validation failed: " + " ".join(d.get("failure_reasons", [])))
            )
        self._publish("scene", step="plan_validate", buttons=["reject", "approve"], message=report)
        in_headset = view.condition.feedback_display == "hmd"
        while True:
            msg = self._next()
            if msg.get("type") == "action" and msg["name"] in ("approve", "reject"):
                self._stop_animation()
                return bool(msg["name"] == "approve")
            # the headset's approve / reject (put_input(True | False)), only when the
            # condition's display is the HMD; anything else from another front-end is stale
            if msg.get("type") == "source" and isinstance(msg["input"], bool) and in_headset:
                self._stop_animation()
                return bool(msg["input"])

    def observe(self, view: View) -> None:
        self._condition = view.condition
        self._mirror(view)
        d = view.deployed
        text = "The session's robot program is done."
        if d and d.get("ran"):
            text = (
                f"The robot processed {100 * d.get('coverage', 0.0):.0f} % of the target "
                f"({1e4 * d.get('off_target_area_m2', 0.0):.0f} cm^2 outside it)."
            )
        self._publish("wait", step="deploy", message=text)

    def answer(self, questionnaire: str, items: Sequence[str]) -> dict[str, float]:
        spec = page_spec(questionnaire, items)
        with self._lock:
            self._spec = spec
        self._publish("questionnaire", step="questionnaire", questionnaire=spec)
        try:
            while True:
                msg = self._next()
                if msg.get("type") == "submit" and msg.get("questionnaire") == questionnaire:
                    try:
                        return check_answers(spec, msg.get("answers"))
                    except AnswerError:
                        continue  # the server already told the page; keep waiting
        finally:
            with self._lock:
                self._spec = None
            self._publish("wait", message="Saved. Please wait.")

    def think_time_s(self) -> float:
        now = time.monotonic()
        dt, self._last = now - self._last, now
        return dt

    # ---------------------------------------------------------------- experimenter controls
    def abort(self, reason: str) -> None:
        """Make the blocked call raise `SessionAborted` (the console's abort)."""
        self._abort = reason or "aborted by the experimenter"
        self._done_after_stroke = False
        self.server.participant_actions.put({"type": "wake"})

    def skip(self) -> None:
        """The console's 'next': press the step's forward button for the participant."""
        buttons = self._page.get("buttons", [])
        for name in ("done", "approve"):
            if name in buttons:
                self.server.participant_actions.put(
                    {"type": "action", "name": name, "seq": self._seq}
                )
                return

    def finish(self, message: str = "Thank you! The session is over.") -> None:
        self._publish("end", message=message)

    def wait_page(self, message: str) -> None:
        self._publish("wait", message=message)

    @property
    def page(self) -> dict[str, Any]:
        return dict(self._page)

    # ---------------------------------------------------------------- events
    def _publish(self, page: str, **fields: Any) -> None:
        if fields.get("step") != "contacts" and self.live_robot is not None:
            self.live_robot.end()  # any other page ends the live robot's contact step
        with self._lock:
            self._seq += 1
            state = {
                "page": page,
                "seq": self._seq,
                "buttons": [],
                "condition": getattr(self._condition, "name", ""),
                **fields,
            }
            state["step_label"] = STEP_LABELS.get(str(state.get("step", "")), "")
            if state.get("taps") and not self._page.get("taps"):
                self._tap_since = self._seq  # a tap sent from this page on stays valid
            self._page = state
        self.server.publish(state)

    def _check(self, msg: dict[str, Any]) -> str | None:
        """Server-side gate of a page message: stale pages and hidden buttons are refused."""
        with self._lock:
            page = self._page
            spec = self._spec
            tap_since = self._tap_since
        if msg.get("type") == "tap":
            return self._check_tap(msg, page, tap_since)
        if msg.get("seq") != page.get("seq"):
            return "this page is out of date; it has been refreshed"
        if msg.get("type") == "action" and msg.get("name") not in page.get("buttons", []):
            return f"{msg.get('name')!r} is not available now"
        if msg.get("type") == "submit":
            if spec is None or msg.get("questionnaire") != spec["name"]:
                return "no questionnaire is open"
            try:
                check_answers(spec, msg.get("answers"))
            except AnswerError as exc:
                return str(exc)
        if msg.get("type") not in ("action", "submit"):
            return "unknown message"
        return None

    @staticmethod
    def _check_tap(msg: dict[str, Any], page: dict[str, Any], tap_since: int) -> str | None:
        """A tap from the scene page's own listener (static/scene_taps.js): only while taps
        are input, from a page of the current contact step (a second tap may be sent before
        the page has the state the first one caused), at a normalised canvas position."""
        if page.get("step") != "contacts" or not page.get("taps"):
            return "taps are not input now"
        seq = msg.get("seq")
        if isinstance(seq, bool) or not isinstance(seq, int) or not tap_since <= seq <= page["seq"]:
            return "this page is out of date; it has been refreshed"
        for key in ("u", "v"):
            x = msg.get(key)
            if isinstance(x, bool) or not isinstance(x, int | float) or not 0.0 <= x <= 1.0:
                return f"a tap needs {key} in [0, 1] (the position on the scene canvas); got {x!r}"
        for key in ("w", "h"):  # the canvas size (CSS pixels) when tapped; optional
            x = msg.get(key)
            if x is not None and (
                isinstance(x, bool) or not isinstance(x, int | float) or not 1.0 <= x <= 1e5
            ):
                return f"a tap's canvas {key} must be a size in pixels (1 to 1e5); got {x!r}"
        return None

    def _next(self, *, poll_source: bool = False, live: LiveRobot | None = None) -> dict[str, Any]:
        while True:
            if self._abort is not None:
                reason, self._abort = self._abort, None
                raise SessionAborted(reason)
            if live is not None:
                stroke = live.poll()
                if stroke is not None:
                    return {"type": "source", "input": stroke}
            if poll_source and self.contact_source is not None:
                got = self._poll_source()
                if got is not None:
                    return {"type": "source", "input": got}
            try:
                return self.server.participant_actions.get(timeout=self.poll_s)
            except queue.Empty:
                continue

    def _poll_source(self) -> ContactInput | Done | None:
        src = self.contact_source
        if isinstance(src, queue.Queue):
            try:
                return src.get_nowait()  # type: ignore[no-any-return]
            except queue.Empty:
                return None
        assert src is not None
        return src()

    def _taps_accepted(self, device: str | None) -> bool:
        """Taps on the page are input with tablet input, and stand in for air taps with HMD
        input while no HMD client (``contact_source``) is connected; never with robot input."""
        return device == "tablet" or (device == "hmd" and self.contact_source is None)

    def _on_click(self, event: Any) -> None:
        page = self._page
        if page.get("step") != "contacts" or self._points is None or self._idx is None:
            return
        if not self._taps_accepted(getattr(self._condition, "input_device", None)):
            return
        cam = event.client.camera
        shown = self._shown
        if shown is None or len(shown) != len(self._idx):
            return
        k = sc.pick_point(
            shown,
            event.ray_origin,
            event.ray_direction,
            fov_rad=float(cam.fov),
            image_height=int(cam.image_height),
            radius_px=self.pick_radius_px,
        )
        if k is None:
            self._publish_message("No point there: tap on the surface.")
            return
        point = self._points[self._idx[k]].copy()
        self.server.participant_actions.put(
            {
                "type": "tap",
                "point": point,
                "meta": {
                    "screen_u": float(event.screen_pos[0]),
                    "screen_v": float(event.screen_pos[1]),
                },
                "seq": page.get("seq"),
            }
        )

    def _watch_camera(self, client: Any) -> None:
        async def moved(camera: Any) -> None:
            self._camera_client = camera.client.client_id

        client.camera.on_update(moved)

    def _tablet_camera(self) -> Any:
        """The camera of the tablet client the participant uses: the one that moved last
        (one page normally; a reloaded page's old client is gone), None before any arrived."""
        clients = self.server.tablet.get_clients()
        order = sorted(clients, key=lambda cid: cid != self._camera_client)
        for cid in order:
            camera = clients[cid].camera
            try:
                if camera.image_height > 0:
                    return camera
            except AssertionError:  # no camera message from this client yet
                continue
        return None

    def _pick_screen(
        self, u: float, v: float, size: tuple[float, float] | None = None
    ) -> NDArray[np.float64] | None:
        """The cloud point a page tap at normalised canvas position (u, v) means: the ray
        through that pixel of the client's camera, picked as viser's click ray is. ``size``:
        the canvas (width, height) the page had at the tap, in CSS pixels (the camera's own
        image size lags a resize until the client's next camera message; a resize changes
        neither its pose nor its vertical field of view)."""
        if self._points is None or self._idx is None or self._shown is None:
            return None
        cam = self._tablet_camera()
        if cam is None:
            self._publish_message("The scene is not ready yet: tap again.")
            return None
        w, h = int(cam.image_width), int(cam.image_height)
        if size is not None:
            w, h = max(1, round(size[0])), max(1, round(size[1]))
        camera = sc.client_camera(cam.position, cam.wxyz, float(cam.fov), w, h)  # scene frame
        origin, direction = sc.pixel_ray(camera, u * w, v * h)
        k = sc.pick_point(
            self._shown,
            origin,
            direction,
            fov_rad=float(cam.fov),
            image_height=h,
            radius_px=self.pick_radius_px,
        )
        if k is None:
            self._publish_message("No point there: tap on the surface.")
            return None
        return self._points[self._idx[k]].copy()  # type: ignore[no-any-return]

    def _on_rect(self, event: Any) -> None:
        page = self._page
        if page.get("step") != "edit":
            return
        cam = event.client.camera
        width, height = int(cam.image_width), int(cam.image_height)
        camera = sc.client_camera(
            np.asarray(cam.position) + self._centre, cam.wxyz, float(cam.fov), width, height
        )
        self.last_camera = camera
        rect = sc.screen_rect_pixels(event.screen_min, event.screen_max, width, height)
        if rect[2] - rect[0] < 1 or rect[3] - rect[1] < 1:
            return
        self.server.participant_actions.put(
            {"type": "rect", "screen_rect": rect, "camera": camera, "seq": page.get("seq")}
        )

    def _publish_message(self, text: str) -> None:
        state = dict(self._page)
        state["message"] = text
        self._page = state
        self.server.publish(state)

    # ---------------------------------------------------------------- drawing
    def _draw(self, view: View) -> None:
        scene = self.server.tablet.scene
        if view.object_points is None:
            for name in list(self._handles):
                self._remove(name)
            self._draw_projector(view)
            return
        if self._points is None or len(self._points) != len(view.object_points):
            self._points = np.asarray(view.object_points, dtype=float)
            self._idx = sc.downsample_indices(len(self._points), self.max_points, seed=self.seed)
            self._centre = self._points.mean(axis=0)
            self._shown = self._points[self._idx] - self._centre  # what a tap picks from
            self._proj_mask = None
            self._remove("cloud")
        assert self._idx is not None
        mask = None if view.inlier_mask is None else np.asarray(view.inlier_mask)[self._idx]
        colours = sc.point_colours(len(self._idx), mask)
        if "cloud" not in self._handles:
            self._handles["cloud"] = scene.add_point_cloud(
                "/cloud",
                (self._points[self._idx] - self._centre).astype(np.float32),
                colours,
                point_size=self.point_size_m,
                precision="float32",
                point_shape="circle",
                point_shading="flat",
            )
            if view.camera is not None:
                self._set_initial_camera(view.camera)
        else:
            self._handles["cloud"].colors = colours
        contacts = np.asarray(view.contact_points, dtype=float).reshape(-1, 3)
        if not len(contacts):
            self._remove("contacts")
        elif "contacts" in self._handles:  # update in place: a new node costs the browser more
            handle = self._handles["contacts"]
            with self.server.tablet.atomic():
                handle.points = (contacts - self._centre).astype(np.float32)
                handle.colors = np.tile(np.array(sc.CONTACT, dtype=np.uint8), (len(contacts), 1))
        else:
            self._handles["contacts"] = scene.add_point_cloud(
                "/contacts",
                (contacts - self._centre).astype(np.float32),
                np.tile(np.array(sc.CONTACT, dtype=np.uint8), (len(contacts), 1)),
                point_size=3 * self.point_size_m,
                precision="float32",
                point_shape="circle",
                point_shading="flat",
            )
        self._remove("model")
        if view.model_params is not None and mask is not None and mask.any():
            shown = self._points[self._idx][mask]
            projected, _ = view.model_params.project(shown)
            self._handles["model"] = scene.add_point_cloud(
                "/model",
                (projected - self._centre).astype(np.float32),
                (170, 60, 220),
                point_size=0.5 * self.point_size_m,
                precision="float32",
                point_shading="flat",
            )
        self._remove("surface")
        if view.surface is not None:
            self._handles["surface"] = scene.add_mesh_simple(
                "/surface",
                (view.surface.vertices - self._centre).astype(np.float32),
                view.surface.triangles.astype(np.uint32),
                color=sc.SURFACE,
                side="double",
                flat_shading=False,
            )
        self._remove("path")
        self._stop_animation()
        if view.path is not None:
            pos = np.asarray(view.path.positions, dtype=float) - self._centre
            segments = np.stack([pos[:-1], pos[1:]], axis=1).astype(np.float32)
            self._handles["path"] = scene.add_line_segments(
                "/path", segments, sc.PATH, thickness=0.003
            )
            self._start_animation(pos, getattr(view.validation, "execution", None))
        # Send the tablet's update now (not at the end of viser's message window), before
        # the projector's is built: the tap -> highlight latency is the tablet's.
        self.server.tablet.flush()
        self._draw_projector(view)
        self.server.projector.flush()

    def _remove(self, name: str) -> None:
        handle = self._handles.pop(name, None)
        if handle is not None:
            handle.remove()

    def _set_initial_camera(self, camera: Any) -> None:
        T = camera.T_world_camera
        position = T[:3, 3] - self._centre
        # the orbit pivot: on the view axis at the depth of the cloud's centre (the scene's
        # origin), not an arbitrary metre ahead (a drag would swing the part out of view)
        depth = max(float(-position @ T[:3, 2]), 0.05)
        look = position + depth * T[:3, 2]
        up = -T[:3, 1]
        iv = self.server.tablet.initial_camera
        iv.position = tuple(position)
        iv.look_at = tuple(look)
        iv.up = tuple(up)
        for client in self.server.tablet.get_clients().values():
            client.camera.position = position
            client.camera.look_at = look
            client.camera.up_direction = up

    def _start_animation(self, positions: NDArray[np.float64], record: Any = None) -> None:
        """S3: replay the validation. With the report's `robot.ExecutionRecord`, the robot's
        geoms (links, sensor, sander, pad) drawn at each recorded state (poses from MuJoCo
        forward kinematics of the recorded joints, computed once here: `scene.arm_animation`)
        and the pad's executed trace; in real time, a run longer than ``replay_s`` sped up to
        fit, looping. Without a record (no validation): a marker running along the path."""
        stop = threading.Event()
        self._animate = stop
        scene = self.server.tablet.scene
        if record is None or len(getattr(record, "time_s", ())) == 0:
            self._arm = None
            marker = scene.add_icosphere(
                "/tool", radius=0.02, color=(40, 40, 40), position=tuple(positions[0])
            )
            self._handles["tool"] = marker

            def run_marker() -> None:
                i = 0
                while not stop.wait(0.05):
                    i = (i + 1) % len(positions)
                    try:
                        marker.position = tuple(positions[i])
                    except Exception:  # the marker was removed
                        return

            threading.Thread(target=run_marker, daemon=True).start()
            return
        anim = sc.arm_animation(record, self._centre)
        self._arm = anim
        self._arm_frame = 0
        trace = anim.pad_trace
        if len(trace) > 1:
            self._handles["trace"] = scene.add_line_segments(
                "/trace", np.stack([trace[:-1], trace[1:]], axis=1), sc.TRACE, thickness=0.004
            )
        links = []
        with self.server.tablet.atomic():
            for j, name in enumerate(anim.names):
                verts, tris = anim.meshes[j]
                handle = scene.add_mesh_simple(
                    f"/arm/{name}",
                    verts,
                    tris,
                    color=anim.colours[j],
                    flat_shading=False,
                    position=anim.position[0, j],
                    wxyz=anim.wxyz[0, j],
                )
                self._handles[f"arm/{name}"] = handle
                links.append(handle)
        self.server.tablet.flush()
        t0, t1 = float(anim.time_s[0]), float(anim.time_s[-1])
        speed = max(1.0, (t1 - t0) / self.replay_s)
        period = max(0.02, float(np.median(np.diff(anim.time_s))) if len(anim) > 1 else 0.05)
        wall0 = time.monotonic()

        def run_arm() -> None:
            last = -1
            while not stop.wait(period):
                t = t0 + ((time.monotonic() - wall0) * speed) % max(t1 - t0, 1e-9)
                k = anim.frame_at(t)
                if k == last:
                    continue
                try:
                    with self.server.tablet.atomic():
                        for j, handle in enumerate(links):
                            handle.position = anim.position[k, j]
                            handle.wxyz = anim.wxyz[k, j]
                    self.server.tablet.flush()
                except Exception:  # the arm was removed (the step ended)
                    return
                last = self._arm_frame = k

        threading.Thread(target=run_arm, daemon=True).start()

    def _stop_animation(self) -> None:
        if self._animate is not None:
            self._animate.set()
            self._animate = None
        self._remove("tool")
        self._remove("trace")
        for name in [n for n in self._handles if n.startswith("arm/")]:
            self._remove(name)

    def _draw_projector(self, view: View) -> None:
        """Projector scene: contact points and inliers only, in the world frame (float32).
        The inlier cloud is rebuilt only when the inliers changed (a new contact that leaves
        the model as it was sends nothing)."""
        scene = self.server.projector.scene
        if view.object_points is None and len(view.contact_points) == 0:
            for name in list(self._proj_handles):
                self._proj_handles.pop(name).remove()
            self._proj_mask = None
            return
        contacts = np.asarray(view.contact_points, dtype=float).reshape(-1, 3)
        old = self._proj_handles.pop("contacts", None)
        if old is not None:
            old.remove()
        if len(contacts):
            self._proj_handles["contacts"] = scene.add_point_cloud(
                "/contacts",
                contacts.astype(np.float32),
                sc.CONTACT,
                point_size=4 * self.point_size_m,
                precision="float32",
                point_shading="flat",
            )
        mask = None
        if view.inlier_mask is not None and self._points is not None and self._idx is not None:
            mask = np.asarray(view.inlier_mask, dtype=bool)[self._idx]
            if not mask.any():
                mask = None
        same = (mask is None and self._proj_mask is None) or (
            mask is not None
            and self._proj_mask is not None
            and np.array_equal(mask, self._proj_mask)
        )
        if same and (mask is None or "inliers" in self._proj_handles):
            return
        old = self._proj_handles.pop("inliers", None)
        if old is not None:
            old.remove()
        self._proj_mask = mask
        if mask is not None and self._points is not None and self._idx is not None:
            self._proj_handles["inliers"] = scene.add_point_cloud(
                "/inliers",
                self._points[self._idx][mask].astype(np.float32),
                sc.INLIER,
                point_size=self.point_size_m,
                precision="float32",
                point_shading="flat",
            )

    def _fix_projector_camera(self, client: Any) -> None:
        """Pin a projector client's camera to the calibration (viser's camera state arrives
        after the connect callback, so the initial camera carries it and this re-applies it)."""
        if self.projector is None:
            return

        def apply() -> None:
            for _ in range(100):  # wait for the client's first camera message (<= 10 s)
                try:
                    client.camera.position  # noqa: B018 - raises until the state arrived
                    break
                except AssertionError:
                    time.sleep(0.1)
            else:
                return
            p = self.projector
            assert p is not None
            R = p.T_world_projector[:3, :3]
            client.camera.fov = p.fov_rad
            client.camera.position = p.position
            client.camera.look_at = p.position + R[:, 2]
            client.camera.up_direction = -R[:, 1]

        threading.Thread(target=apply, daemon=True).start()

    def _init_projector_camera(self) -> None:
        if self.projector is None:
            return
        p = self.projector
        R = p.T_world_projector[:3, :3]
        iv = self.server.projector.initial_camera
        iv.fov = p.fov_rad
        iv.position = tuple(p.position)
        iv.look_at = tuple(p.position + R[:, 2])
        iv.up = tuple(-R[:, 1])
