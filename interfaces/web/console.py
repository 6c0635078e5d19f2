"""The experimenter console: participant, plan, current condition and step, controls, notes, log.

`SessionConsole` runs beside the session runner of one participant. A background thread reads
the study store (its own read-only connection from ``open_store``, e.g.
``lambda: study.Store.open(dir, read_only=True)``, given by the caller so this package does not
import the study layer; the runner's connection belongs to the runner's thread, and SQLite in
WAL mode lets both work at once) twice a second and pushes the console page's
state; it handles the page's commands:

- ``start`` / ``resume``: let the next unfinished session of the plan begin (the runner's
  participant factory waits for it, `wait_start`);
- ``next``: press the current step's forward button for the participant;
- ``abort``: stop the running session (`BrowserParticipant.abort`); the caller marks it
  aborted in the store, its events stay, ``resume`` restarts it;
- ``note``: a timestamped note, appended to ``notes/<participant>.jsonl`` in the study
  directory (written at once) and shown on the page.

While the participant's robot-input contact step runs (the live simulated robot,
`interfaces.web.LiveRobot`), the page shows the console's own robot scene
(``/console/scene/``, `WebServer.console_scene`): the workpiece, the arm and the hand-guiding
handle, so the experimenter can guide the robot as the participant does (issue 9 §4); the state's
``robot`` says when it is live.

The console page and its scene have their own token (`Tokens.console`).
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from interfaces.web.participant import BrowserParticipant
from interfaces.web.server import WebServer

__all__ = ["SessionConsole"]

#: events shown in the live log (the latest)
LOG_LINES = 60


class SessionConsole:
    """Console state and commands for one participant's sessions (see the module doc)."""

    def __init__(
        self,
        server: WebServer,
        study_dir: str | Path,
        participant_id: str,
        participant: BrowserParticipant,
        *,
        open_store: Callable[[], Any],
        refresh_s: float = 0.5,
    ) -> None:
        self.server = server
        self.study_dir = Path(study_dir)
        self.participant_id = participant_id
        self.participant = participant
        self.refresh_s = refresh_s
        self.open_store = open_store
        self.condition = ""
        self.run_state = "waiting"
        self.notes: list[str] = []
        self._start = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self.notes_file = self.study_dir / "notes" / f"{participant_id}.jsonl"
        if self.notes_file.exists():
            for line in self.notes_file.read_text().splitlines():
                if line.strip():
                    self.notes.append(json.loads(line)["text"])

    # ------------------------------------------------------------------ runner side
    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5)

    def wait_start(self, condition: str, *, timeout: float | None = None) -> bool:
        """Block until the experimenter presses start/resume; ``condition`` is the next one."""
        self.condition = condition
        self.run_state = "waiting"
        self.participant.wait_page("Please wait: the experimenter starts the next part.")
        started = self._start.wait(timeout)
        self._start.clear()
        if started:
            self.run_state = "running"
        return started

    def set_state(self, state: str) -> None:
        self.run_state = state

    def press_start(self) -> None:
        """What the start button does (also for an unattended run: ``--autostart``)."""
        self._start.set()

    # ------------------------------------------------------------------ page side
    def _loop(self) -> None:
        store = None
        while not self._stop.is_set():
            while not self.server.console_actions.empty():
                self._command(self.server.console_actions.get())
            try:
                if store is None:
                    store = self.open_store()
                self.server.publish(self._state(store), role="console")
            except Exception as exc:  # a busy or changing store: show it, try again
                self.server.publish(
                    {"participant": self.participant_id, "state": f"store unreadable: {exc}"},
                    role="console",
                )
                store = None
            self._stop.wait(self.refresh_s)
        if store is not None:
            store.close()

    def _command(self, msg: dict[str, Any]) -> None:
        kind, name = msg.get("type"), msg.get("name")
        if kind == "note" and isinstance(msg.get("text"), str) and msg["text"].strip():
            self._note(msg["text"].strip())
        elif kind == "command" and name in ("start", "resume"):
            self._start.set()
        elif kind == "command" and name == "next":
            self.participant.skip()
        elif kind == "command" and name == "abort" and self.run_state == "running":
            self.participant.abort("aborted by the experimenter (console)")

    def _note(self, text: str) -> None:
        stamp = time.strftime("%H:%M:%S")
        line = f"{stamp} [{self.condition or '-'}] {text}"
        self.notes.append(line)
        self.notes_file.parent.mkdir(parents=True, exist_ok=True)
        with self.notes_file.open("a") as fh:
            fh.write(json.dumps({"time": time.time(), "condition": self.condition, "text": line}))
            fh.write("\n")
            fh.flush()

    def _state(self, store: Any) -> dict[str, Any]:
        plan = store.plan()
        plan = plan[plan["participant"] == self.participant_id].sort_values("position")
        sessions = store.sessions()
        sessions = sessions[sessions["participant"] == self.participant_id]
        latest = sessions.groupby("condition")["state"].last().to_dict() if len(sessions) else {}
        rows = [
            {
                "position": int(r.position),
                "condition": str(r.condition),
                "state": latest.get(str(r.condition), "planned"),
            }
            for r in plan.itertuples()
        ]
        events: list[dict[str, Any]] = []
        if len(sessions):
            ev = store.events()
            ev = ev[ev["participant"] == self.participant_id].tail(LOG_LINES)
            events = [
                {
                    "t": float(e.t),
                    "condition": str(e.condition),
                    "type": str(e.type),
                    "payload": json.dumps(e.payload)[:160],
                }
                for e in ev.itertuples()
            ]
        page = self.participant.page
        live = getattr(self.participant, "live_robot", None)
        return {
            "participant": self.participant_id,
            "plan": rows,
            "condition": self.condition,
            "step": page.get("step", "") if self.run_state == "running" else "",
            "page": page.get("page", ""),
            "state": self.run_state,
            "events": events,
            "notes": self.notes,
            "robot": bool(live is not None and live.active),  # the console scene is live
        }
