"""``surfstudy session DIR --participant P07``: one real participant's sessions in the browser.

The study runner (`study.runner.run_participant`) takes the participant through the unfinished
sessions of the plan, in plan order, with `interfaces.web.BrowserParticipant` as the
participant: the tablet page (scene, steps, questionnaires), the projector page and the
experimenter console are served by one authenticated front (`interfaces.web.WebServer`, viser
behind it on 127.0.0.1). The participant's and the console's URLs, each with its own random
token, are printed, the participant's also as a QR code for the tablet. Each session starts
when the experimenter presses Start (or at once with ``--autostart``); an abort marks the
session aborted (its events stay) and Resume restarts it.

Robot-input conditions (R-X, R-H, R-T, R-H/D, R-H/M) hand-guide the simulated robot live
(`interfaces.web.LiveRobot`): in their contact step a `robot.MujocoDriver` on the session's own
work cell runs in hand-guiding mode in real time, the page's handle moves the hand, and the
contacts above 3 N on the flange sensor go to the runner as robot `ContactInput`s. The
"Demonstrate (simulated stroke)" button stays as the fallback for piloting: it runs a simulated
hand-guided stroke over the target on the MuJoCo cell (`demonstration_stroke`). ``--no-robot``
leaves the live robot out (the button only).

When the participant's plan has a condition with an HMD display or HMD input, the HMD bridge
(`interfaces.hmd.HmdServer`, docs/HMD.md) is served too, with the participant's token
(`HmdBridge`): in those sessions it is shown every view the tablet page is shown, and the
device's picks, crops and step commands (next / undo / clear) are that step's input, as if
given on the page. Its URL and the emulator page's are printed.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from study.cli import CommandError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Define the options of ``surfstudy session``."""
    parser.add_argument("study_dir", metavar="DIR", help="the study directory (surfstudy init)")
    parser.add_argument(
        "--participant", required=True, metavar="ID", help="participant id, e.g. P07"
    )
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default 127.0.0.1; 0.0.0.0 for a tablet on the lab network)",
    )
    parser.add_argument("--port", type=int, default=8080, help="port (default 8080; 0 = any free)")
    parser.add_argument(
        "--projector",
        metavar="FILE",
        help="projector calibration (YAML/JSON: K, T_world_projector, width, height); "
        "default: the protocol's projector block, if any",
    )
    parser.add_argument(
        "--hmd-port",
        type=int,
        default=8081,
        help="port of the HMD bridge, served for plans with HMD conditions (default 8081; 0 = any)",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="master seed of the task core (default 0)"
    )
    parser.add_argument(
        "--autostart", action="store_true", help="start each session without the console"
    )
    parser.add_argument("--no-qr", action="store_true", help="do not print the QR code")
    parser.add_argument(
        "--no-robot",
        action="store_true",
        help="no live simulated robot in robot-input conditions (the Demonstrate button only)",
    )


def demonstration_stroke(workpiece: Any, target: str, index: int, *, seed: int) -> Any:
    """A simulated hand-guided stroke across the target (the stand-in for live hand-guiding):
    contact points sampled in the target as a person would place them, ordered along the
    target's long axis, pressed at 10 N."""
    import robot

    pts = workpiece.sample_contacts(target, 8, seed=seed + 1000 * index, outside_fraction=0.0)
    centred = pts - pts.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    order = np.argsort(centred @ axis)
    return robot.Stroke(pts[order], speed_m_s=0.05, press_force_n=10.0)


def _projector(path: str | None) -> Any:
    if path is None:
        return None
    import yaml

    from interfaces.web import ProjectorConfig

    file = Path(path)
    if not file.is_file():
        raise CommandError(f"--projector {path}: no such file")
    try:
        data = yaml.safe_load(file.read_text())
        return ProjectorConfig.from_mapping(data, where=f"{path}")
    except (yaml.YAMLError, ValueError) as exc:
        raise CommandError(f"--projector {path}: {exc}") from None


def _lan_address() -> str:
    import socket

    try:  # the address of the interface that routes outwards (no packet is sent)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            probe.connect(("10.255.255.255", 1))
            return str(probe.getsockname()[0])
    except OSError:
        return "127.0.0.1"


def _print_access(server: Any, *, qr: bool) -> None:
    url = server.url("participant")
    if server.host in ("0.0.0.0", ""):
        url = url.replace("127.0.0.1", _lan_address(), 1)
    print(f"participant (tablet):  {url}")
    print(f"projector (full screen): {url.replace('/?', '/projector/?', 1)}")
    print(f"console (experimenter): {server.url('console')}")
    if qr:
        import segno

        segno.make(url, error="m").terminal(out=sys.stdout, compact=True)
    sys.stdout.flush()


def _print_hmd(hmd: Any) -> None:
    ws, page = hmd.url, hmd.page_url()
    if hmd.host in ("0.0.0.0", ""):
        lan = _lan_address()
        ws, page = (u.replace(f"//{hmd.host}:", f"//{lan}:", 1) for u in (ws, page))
    print(f"HMD bridge (device, token = the participant's):  {ws}")
    print(f"HMD emulator page: {page}")
    sys.stdout.flush()


def _uses_hmd(condition: Any) -> bool:
    return bool(condition.feedback_display == "hmd" or condition.input_device == "hmd")


class HmdBridge:
    """The HMD bridge of a browser session: an `interfaces.hmd.HmdServer` shown what the
    `BrowserParticipant` is shown, whose requests become the participant's input.

    Only in sessions whose condition uses the HMD (`begin`); in the others it shows nothing
    new and refuses every request. Picks -> ``ContactInput("hmd", points)``; crops -> the
    `CropEdit`; step ``next`` -> ``Done`` (in S1 only once there is a contact, as on the page),
    ``undo`` -> ``UndoContacts`` (S1) / ``UndoCrop`` (S2), ``clear`` -> ``ClearContacts`` (S1),
    ``approve`` / ``reject`` -> the S3 decision (HMD-display conditions only).
    ``guide`` hand-guides the live robot (``live``, `interfaces.web.LiveRobot`) in the contact
    step of a robot-input HMD condition (R-H, R-H/D, R-H/M), whose arm state goes to the
    device as ``robot`` messages; refused elsewhere and without a live robot.
    """

    def __init__(
        self,
        browser: Any,
        token: str,
        pid: str,
        *,
        host: str,
        port: int,
        viewpoint: Any,
        live: Any = None,
    ) -> None:
        from interfaces.hmd import HmdServer

        self.browser, self.pid, self.live = browser, pid, live
        self.condition: Any = None
        self._stage: str | None = None
        self._contacts = 0
        self.server = HmdServer(
            token, host=host, port=port, viewpoint=viewpoint, session=pid, on_action=self._act
        )
        browser.add_view_listener(self._show)
        if live is not None:
            live.add_state_listener(self._robot_state)

    def start(self) -> HmdBridge:
        self.server.start()
        return self

    def stop(self) -> None:
        self.server.stop()

    def begin(self, condition: Any) -> None:
        """A new session of ``condition`` starts (the bridge serves it only if it uses the HMD)."""
        self.condition = condition if _uses_hmd(condition) else None
        self._stage = None
        self.server.reset()
        self.server.session = f"{self.pid}/{condition.name}"

    def _show(self, view: Any) -> None:
        if self.condition is None or view.condition.name != self.condition.name:
            return
        self._stage, self._contacts = view.stage, len(view.contact_points)
        self.server.show(view)

    def _robot_state(self, state: Any) -> None:
        if self.condition is not None and self.condition.input_device == "robot":
            rtf = getattr(self.live.driver, "real_time_factor", float("nan"))
            extra = {"real_time_factor": float(rtf)} if np.isfinite(rtf) else {}
            self.server.show_robot(state, cell=getattr(self.live.driver, "cell", None), **extra)

    def _act(self, action: Any) -> dict[str, Any]:
        from interfaces.hmd import CropAction, GuideAction, PickAction, StepAction
        from interfaces.participant import (
            ClearContacts,
            ContactInput,
            Done,
            UndoContacts,
            UndoCrop,
        )

        stage = self._stage
        if self.condition is None:
            raise ValueError("the current session's condition uses no HMD; nothing is accepted")
        act: Any
        if isinstance(action, PickAction) and stage == "contacts":
            act = ContactInput("hmd", points=action.points)
        elif isinstance(action, CropAction) and stage == "edit":
            act = action.edit
        elif isinstance(action, GuideAction):
            live = self.live
            if self.condition.input_device != "robot" or stage != "contacts":
                raise ValueError(
                    "guide is hand-guiding input: only in the contact step of a robot-input "
                    f"condition; this is {self.condition.name}, stage {stage!r}"
                )
            if live is None or not live.active:
                raise ValueError(
                    "this session has no live robot (surfstudy session --no-robot); use the "
                    "tablet's Demonstrate button"
                )
            ack: dict[str, Any] = live.guide_request(
                action.target, press_force_n=action.press_force_n, release=action.release
            )
            return ack
        elif isinstance(action, StepAction) and action.command in ("approve", "reject"):
            # the server takes these only in S3 of a condition whose display is the HMD
            if stage != "plan_validate" or self.condition.feedback_display != "hmd":
                raise ValueError("approve / reject are S3 commands of HMD-display conditions")
            act = action.command == "approve"
        elif isinstance(action, StepAction) and stage in ("contacts", "edit"):
            cmd = action.command
            if cmd == "next" and stage == "contacts" and not self._contacts:
                raise ValueError("give at least one contact point before ending the step")
            if cmd == "next":
                act = Done()
            elif cmd == "undo":
                act = UndoContacts() if stage == "contacts" else UndoCrop()
            elif cmd == "clear" and stage == "contacts":
                act = ClearContacts()
            else:
                raise ValueError(f"step {cmd!r} is not available in S2; use undo or next")
        else:
            raise ValueError(
                f"{type(action).__name__} is not input in stage {stage!r} of this session; "
                "the HMD gives contacts in S1 and crops in S2 (the tablet does the rest)"
            )
        self.browser.put_input(act)
        return {"stage": stage, "input": type(act).__name__}


def run(args: argparse.Namespace) -> int:
    """Serve the participant's sessions until they are all done."""
    return serve(
        Path(args.study_dir),
        args.participant,
        host=args.host,
        port=args.port,
        hmd_port=args.hmd_port,
        projector=_projector(args.projector),
        seed=args.seed,
        autostart=args.autostart,
        on_ready=lambda server: _print_access(server, qr=not args.no_qr),
        on_hmd=_print_hmd,
        live_robot=not args.no_robot,
    )


def serve(
    directory: Path,
    pid: str,
    *,
    host: str = "127.0.0.1",
    port: int = 8080,
    hmd_port: int = 8081,
    projector: Any = None,
    seed: int = 0,
    autostart: bool = False,
    on_ready: Callable[[Any], None] | None = None,
    on_hmd: Callable[[Any], None] | None = None,
    live_robot: bool = True,
    on_robot: Callable[[Any], None] | None = None,
) -> int:
    """Run participant ``pid``'s unfinished sessions of the study in ``directory`` in the
    browser; ``on_ready(server)`` is called once the pages are served, ``on_hmd(hmd_server)``
    once the HMD bridge is (only when the plan has a condition using the HMD). ``live_robot``:
    robot-input conditions hand-guide a live simulated robot (`interfaces.web.LiveRobot`,
    given to ``on_robot`` when it is made), else only the Demonstrate button. Returns 0 when
    every planned session is done."""
    from interfaces.participant import ContactInput
    from interfaces.web import BrowserParticipant, LiveRobot, SessionAborted, Tokens, WebServer
    from interfaces.web.console import SessionConsole
    from study import Store
    from study.runner import run_participant

    store = Store.open(directory)
    try:
        plan = store.plan()
        if pid not in set(plan["participant"]):
            known = ", ".join(dict.fromkeys(plan["participant"])) or "none (write a plan first)"
            raise CommandError(
                f"participant {pid!r} is not in the plan of {directory}; planned: {known}"
            )
        if pid not in set(store.participants()["participant"]):
            store.add_participant(pid, simulated=False)
        protocol = store.protocol
    finally:
        store.close()
    if projector is None and protocol.projector is not None:  # the protocol's calibration
        from interfaces.web import ProjectorConfig

        projector = ProjectorConfig.from_mapping(
            protocol.projector.mapping(), where=f"{protocol.path}: projector"
        )
    import workpieces

    wp = workpieces.get(protocol.workpiece)
    target = protocol.target or wp.default_target

    def demonstrate(index: int) -> ContactInput:
        stroke = demonstration_stroke(wp, target, index, seed=seed)
        return ContactInput("robot", strokes=(stroke,))

    tokens = Tokens(pid)
    try:
        server = WebServer(tokens, host=host, port=port)
    except OSError as exc:
        raise CommandError(f"cannot listen on {host}:{port}: {exc}") from None
    planned = {c.name: c for c in protocol.conditions}
    mine = set(plan[plan["participant"] == pid]["condition"])
    live: LiveRobot | None = None
    if live_robot and any(
        planned[name].input_device == "robot" for name in mine if name in planned
    ):
        live = LiveRobot(
            server,
            _driver_factory(wp, target, protocol.task.get("tool")),
            world_mesh=wp.mesh()[:2],
        )
        if on_robot is not None:
            on_robot(live)
    browser = BrowserParticipant(
        server, demonstrate=demonstrate, live_robot=live, projector=projector, seed=seed
    )
    hmd: HmdBridge | None = None
    if any(_uses_hmd(planned[name]) for name in mine if name in planned):
        vp = wp.viewpoints[0]
        hmd = HmdBridge(
            browser,
            tokens.participant,
            pid,
            host=host,
            port=hmd_port,
            viewpoint=_viewpoint(vp),
            live=live,
        )
        try:
            hmd.start()
        except OSError as exc:
            server.stop()
            raise CommandError(f"cannot serve the HMD bridge on {host}:{hmd_port}: {exc}") from None
    console = SessionConsole(
        server, directory, pid, browser, open_store=lambda: Store.open(directory, read_only=True)
    )
    console.start()
    if on_ready is not None:
        on_ready(server)
    if hmd is not None and on_hmd is not None:
        on_hmd(hmd.server)

    def factory(participant_id: str, condition: Any, position: int, s: int, proto: Any) -> Any:
        if hmd is not None:
            hmd.begin(condition)
        if autostart:
            console.condition = condition.name
            console.set_state("running")
        else:
            console.wait_start(condition.name)
        return browser

    try:
        while True:
            try:
                run_participant(directory, pid, factory, seed)
                break
            except SessionAborted as exc:
                _abort_running(directory, pid, str(exc))
                console.set_state("aborted")
                browser.wait_page("The session was stopped. Please wait for the experimenter.")
        console.set_state("done")
        browser.finish()
        time.sleep(1.0)  # let the pages show the end
    except KeyboardInterrupt:
        _abort_running(directory, pid, "the session server was stopped (Ctrl-C)")
        print("stopped; the running session is marked aborted (surfstudy session resumes it)")
        return 130
    finally:
        if live is not None:
            live.close()  # the driver's and the drawing's threads
        console.stop()
        if hmd is not None:
            hmd.stop()
        server.stop()
    print(f"{pid}: every planned session is done")
    return 0


def _driver_factory(workpiece: Any, target: str, tool: str | None) -> Callable[[], Any]:
    """Make a `robot.MujocoDriver` at home on the session's own work cell (built on first use,
    a few seconds; apart from the runner's cell, which validation resets)."""
    cells: dict[str, Any] = {}

    def make() -> Any:
        import robot

        if "cell" not in cells:
            cells["cell"] = robot.build_cell(workpiece, tool=tool, target=target, seed=0)
        cell = cells["cell"]
        cell.reset()
        return robot.MujocoDriver(cell)

    return make


def _viewpoint(vp: Any) -> tuple[Any, Any, Any]:
    """A workpiece viewpoint as the (eye, target, up) the HMD's head starts at."""
    return (vp.eye, vp.target, vp.up)


def _abort_running(directory: Path, pid: str, reason: str) -> None:
    from study import Store

    store = Store.open(directory)
    try:
        s = store.sessions()
        for sid in s[(s["participant"] == pid) & (s["state"] == "running")]["session_id"]:
            store.abort_session(int(sid), reason)
    finally:
        store.close()
