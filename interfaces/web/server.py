"""The session's web front: one authenticated HTTP/websocket port in front of two viser servers.

Design (docs/WEB.md): viser accepts every websocket and has no authentication, so it is never
exposed. Two `viser.ViserServer` instances (the tablet scene and the projector scene) listen on
127.0.0.1 on ephemeral ports; this front (the ``websockets`` server viser itself uses) listens on
the requested host and port and checks the role's token on every HTTP request and every
websocket upgrade before it serves a page or relays a single websocket message. Without a valid
token a request gets 403 and an empty body: no page, no scene, no state. The participant pages
(``/``, ``/scene/``, ``/projector/``) take the participant token; ``/console`` takes the console
token. Routes:

    GET  /            participant shell page (step toolbar, questionnaires; the scene in an iframe)
    GET  /scene/      viser client for the tablet scene      WS /scene      -> tablet viser
                      (plus static/scene_taps.js: taps go to WS /api, not through viser)
    GET  /projector/  viser client for the projector scene   WS /projector  -> projector viser
    WS   /api         participant state (JSON) and actions (buttons, questionnaire submits)
    GET  /console     experimenter console                  WS /console/api console state and commands
    GET  /console/scene/  viser client for the console's robot scene  WS /console/scene -> console viser

One server serves one participant (one ``surfstudy session``), so a page can never show another
participant's data; another session's token is just a wrong token here.
"""

from __future__ import annotations

import asyncio
import contextlib
import http
import json
import queue
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import viser
import websockets
import websockets.asyncio.client
import websockets.asyncio.server
from websockets.datastructures import Headers
from websockets.http11 import Request, Response

from interfaces.web.auth import Role, Tokens, cookie_header, request_token

__all__ = ["WebServer"]

STATIC = Path(__file__).parent / "static"
VISER_INDEX = Path(viser.__file__).parent / "client" / "build" / "index.html"

#: path -> (role, file) of the pages; websocket path -> role
PAGES: dict[str, tuple[Role, Path]] = {
    "/": ("participant", STATIC / "participant.html"),
    "/scene/": ("participant", VISER_INDEX),
    "/projector/": ("participant", VISER_INDEX),
    "/console": ("console", STATIC / "console.html"),
    "/console/scene/": ("console", VISER_INDEX),
}
SOCKETS: dict[str, Role] = {
    "/scene": "participant",
    "/projector": "participant",
    "/api": "participant",
    "/console/api": "console",
    "/console/scene": "console",
}


#: the scene pages show the scene only: viser's control panel (server address, developer
#: settings) and notifications are hidden from the participant; the projector's page is black
SCENE_CSS = (
    b"<style>.mantine-Paper-root, .mantine-Notifications-root, .mantine-Notification-root,"
    b" .mantine-ActionIcon-root { display: none !important; }</style>"
)
PROJECTOR_CSS = SCENE_CSS + b"<style>body { background: #000; }</style>"
#: the tablet scene's own tap listener (taps reach the server without a viser frame first)
SCENE_TAPS = b"<script>" + (STATIC / "scene_taps.js").read_bytes() + b"</script>"
#: the tablet scene's render settings (no multisampling: software WebGL frames cost half)
SCENE_RENDER = b"<script>" + (STATIC / "scene_render.js").read_bytes() + b"</script>"


def _response(status: http.HTTPStatus, body: bytes, headers: dict[str, str]) -> Response:
    h = Headers(**{"Content-Length": str(len(body)), "Cache-Control": "no-store", **headers})
    return Response(status.value, status.phrase, h, body)


def _forbidden() -> Response:
    return _response(http.HTTPStatus.FORBIDDEN, b"forbidden", {"Content-Type": "text/plain"})


class WebServer:
    """The front and its two viser scenes; runs its event loop in a background thread.

    ``participant_actions`` / ``console_actions``: queues of the JSON messages the pages send
    (only from connections with the right token). `publish` / `publish_console` push a state to
    every open page of that role and keep it for pages that connect (or reload) later.
    """

    def __init__(self, tokens: Tokens, *, host: str = "127.0.0.1", port: int = 0) -> None:
        self.tokens = tokens
        self.host = host
        self.tablet = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
        self.projector = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
        # the console's scene: the live robot's handle and arm for the experimenter
        self.console_scene = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
        for srv in (self.tablet, self.projector, self.console_scene):
            srv.gui.configure_theme(show_logo=False, show_share_button=False)
        self.participant_actions: queue.Queue[dict[str, Any]] = queue.Queue()
        self.console_actions: queue.Queue[dict[str, Any]] = queue.Queue()
        self._state: dict[Role, dict[str, Any]] = {"participant": {}, "console": {}}
        self._clients: dict[Role, set[Any]] = {"participant": set(), "console": set()}
        self._validators: list[Callable[[dict[str, Any]], str | None]] = []
        self.rejected = 0  # requests refused for a missing or wrong token
        self._pages = {path: file.read_bytes() for path, (_, file) in PAGES.items()}
        for page, css in (
            ("/scene/", SCENE_CSS + SCENE_RENDER + SCENE_TAPS),  # render settings, own taps
            ("/projector/", PROJECTOR_CSS),
            ("/console/scene/", SCENE_CSS),
        ):
            self._pages[page] = self._pages[page].replace(b"</head>", css + b"</head>", 1)
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._stop: asyncio.Event | None = None
        self._error: BaseException | None = None
        self.port = 0
        self._thread = threading.Thread(target=self._run, args=(port,), daemon=True)
        self._thread.start()
        self._ready.wait(10)
        if self._error is not None:
            raise self._error
        if not self.port:
            raise RuntimeError("the web front did not start within 10 s")

    # ------------------------------------------------------------------ public
    def url(self, role: Role = "participant", *, path: str | None = None) -> str:
        host = "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host
        page = path or ("/" if role == "participant" else "/console")
        token = self.tokens.participant if role == "participant" else self.tokens.console
        return f"http://{host}:{self.port}{page}?token={token}"

    def publish(self, state: dict[str, Any], role: Role = "participant") -> None:
        """Replace the role's page state and push it to its open pages."""
        self._state[role] = dict(state)
        asyncio.run_coroutine_threadsafe(self._broadcast(role), self._loop)

    def state(self, role: Role = "participant") -> dict[str, Any]:
        return dict(self._state[role])

    def add_action_check(self, check: Callable[[dict[str, Any]], str | None]) -> None:
        """A check every participant action passes before it is queued: returns an error
        message (sent back to the page, the action dropped) or None."""
        self._validators.append(check)

    def stop(self) -> None:
        if self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(5)
        for srv in (self.tablet, self.projector, self.console_scene):
            srv.stop()

    # ------------------------------------------------------------------ internals
    def _run(self, port: int) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_until_complete(self._main(port))
        except BaseException as exc:  # reported to the constructor
            self._error = exc
            self._ready.set()

    async def _main(self, port: int) -> None:
        self._stop = asyncio.Event()
        async with websockets.asyncio.server.serve(
            self._handler,
            self.host,
            port,
            process_request=self._process_request,
            select_subprotocol=lambda _conn, offered: next(
                (p for p in offered if p.startswith("viser-v")), None
            ),
            max_size=None,
            compression=None,
        ) as server:
            self.port = server.sockets[0].getsockname()[1] if server.sockets else port
            self._ready.set()
            await self._stop.wait()

    def _authorised(self, request: Request, role: Role) -> bool:
        token = request_token(request.path, request.headers.get("Cookie"), role)
        ok = self.tokens.grants(token, role)
        if not ok:
            self.rejected += 1
        return ok

    def _process_request(self, connection: Any, request: Request) -> Response | None:
        path = urlsplit(request.path).path
        if request.headers.get("Upgrade", "").lower() == "websocket":
            role = SOCKETS.get(path)
            if role is None or not self._authorised(request, role):
                return _forbidden()
            origin = request.headers.get("Origin")
            if origin is not None and urlsplit(origin).netloc != request.headers.get("Host"):
                self.rejected += 1
                return _forbidden()
            return None
        if path in ("/scene", "/projector", "/console/scene"):
            path += "/"
        page = PAGES.get(path)
        if page is None or not self._authorised(request, page[0]):
            return _forbidden()
        role = page[0]
        token = request_token(request.path, request.headers.get("Cookie"), role)
        assert token is not None
        headers = {
            "Content-Type": "text/html; charset=utf-8",
            "Set-Cookie": cookie_header(role, token),
            "Referrer-Policy": "no-referrer",
            "X-Frame-Options": "SAMEORIGIN",
        }
        return _response(http.HTTPStatus.OK, self._pages[path], headers)

    async def _handler(self, connection: Any) -> None:
        path = urlsplit(connection.request.path).path
        if path == "/scene":
            await self._proxy(connection, self.tablet.get_port())
        elif path == "/projector":
            await self._proxy(connection, self.projector.get_port())
        elif path == "/console/scene":
            await self._proxy(connection, self.console_scene.get_port())
        elif path == "/api":
            await self._serve_json(connection, "participant", self.participant_actions)
        elif path == "/console/api":
            await self._serve_json(connection, "console", self.console_actions)

    async def _proxy(self, connection: Any, port: int) -> None:
        sub = connection.subprotocol
        async with websockets.asyncio.client.connect(
            f"ws://127.0.0.1:{port}",
            subprotocols=[sub] if sub else None,
            max_size=None,
            compression=None,
        ) as upstream:

            async def pipe(src: Any, dst: Any) -> None:
                with contextlib.suppress(websockets.exceptions.ConnectionClosed):
                    async for message in src:
                        await dst.send(message)

            tasks = [
                asyncio.create_task(pipe(connection, upstream)),
                asyncio.create_task(pipe(upstream, connection)),
            ]
            _done, pending = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
            for task in pending:
                task.cancel()

    async def _serve_json(self, connection: Any, role: Role, actions: queue.Queue[Any]) -> None:
        self._clients[role].add(connection)
        try:
            await connection.send(json.dumps({"type": "state", **self._state[role]}))
            async for raw in connection:
                try:
                    message = json.loads(raw)
                except (TypeError, ValueError):
                    continue
                if not isinstance(message, dict):
                    continue
                if role == "participant":
                    error = next((e for v in self._validators if (e := v(message))), None)
                    if error:
                        await connection.send(json.dumps({"type": "error", "message": error}))
                        continue
                actions.put(message)
                await connection.send(json.dumps({"type": "ack", "seq": message.get("seq")}))
        except websockets.exceptions.ConnectionClosed:
            pass
        finally:
            self._clients[role].discard(connection)

    async def _broadcast(self, role: Role) -> None:
        text = json.dumps({"type": "state", **self._state[role]}, default=str)
        for conn in list(self._clients[role]):
            with contextlib.suppress(websockets.exceptions.ConnectionClosed):
                await conn.send(text)
