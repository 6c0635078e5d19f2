"""Browser sessions for the web-interface tests: a `BrowserParticipant` on its own `WebServer`,
with or without the live simulated robot on the chair cell, and the waits the tests share
(the fixtures that build them are in tests/interfaces/web/conftest.py)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from concurrent.futures import wait as wait_futures
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from interfaces.web.robot_input import DRAW_THREAD

UP = np.array([0.0, 0.0, 1.0])
#: the threads a live robot runs (none may outlive its contact step)
LIVE_THREADS = ("MujocoDriver", DRAW_THREAD)


def wait_until(cond: Callable[[], Any], timeout: float, what: str) -> None:
    """Poll ``cond`` every 20 ms until it is true; fail naming ``what`` after ``timeout`` s."""
    t0 = time.monotonic()
    while not cond():
        assert time.monotonic() - t0 < timeout, f"{what}: not within {timeout} s"
        time.sleep(0.02)


def wait_step(bp: Any, step: str, timeout: float = 5.0) -> None:
    """Wait until the participant's page shows ``step``."""
    wait_until(lambda: bp.page.get("step") == step, timeout, f"the page's step {step!r}")


def seat(x: float, y: float) -> np.ndarray:
    """The chair seat's top surface point above (x, y)."""
    from workpieces.chair import seat_height

    return np.array([x, y, float(seat_height(np.array([x]), np.array([y]))[0])])


def live_threads() -> list[str]:
    """Names of the live robot's threads still running."""
    return [t.name for t in threading.enumerate() if t.name in LIVE_THREADS and t.is_alive()]


class Calls(ThreadPoolExecutor):
    """A one-thread pool for the participant's calls, as the runner makes them (each blocks
    until the page answers), that remembers them: `end` stops the ones a test left waiting (a
    failed test's page never answered; a call left waiting would hold the thread, and every
    later call of the same participant would queue behind it)."""

    def __init__(self) -> None:
        super().__init__(1)
        self.calls: list[Future[Any]] = []

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        fut = super().submit(fn, *args, **kwargs)
        self.calls.append(fut)
        return fut

    def end(self, bp: Any, timeout: float = 10.0) -> None:
        """Abort ``bp``'s call still waiting (`SessionAborted`), cancel those queued behind
        it, and leave ``bp`` with no abort pending (its next call runs)."""
        pending = [f for f in self.calls if not f.done()]
        for f in pending:
            f.cancel()  # the queued ones; the running one is aborted below
        if any(not f.done() for f in pending):
            bp.abort("the test ended")
            _, left = wait_futures(pending, timeout)
            assert not left, f"a participant call did not end within {timeout} s of its abort"
        bp._abort = None  # an abort that raced a call ending by itself must not hit the next
        self.calls.clear()


@dataclass
class WebSession:
    """A participant's web session for a test: its server, participant, a one-thread pool
    (the runner's calls block until the page answers), and the live robot when there is one."""

    server: Any
    bp: Any
    pool: Calls
    live: Any = None
    extras: list[Callable[[], None]] = field(default_factory=list)
    closed: bool = False

    def close(self) -> None:
        """Stop everything (again: a no-op)."""
        if self.closed:
            return
        self.closed = True
        try:
            for stop in self.extras:
                stop()
            self.pool.end(self.bp)  # no call left polling a stopped server
        finally:
            if self.live is not None:
                self.live.close()
            self.pool.shutdown(wait=False, cancel_futures=True)
            self.server.stop()


def web_session(participant: str = "P01", **bp_kwargs: Any) -> WebSession:
    """A tablet session without a robot; ``bp_kwargs`` go to `BrowserParticipant`."""
    from interfaces.web import BrowserParticipant, Tokens, WebServer

    server = WebServer(Tokens(participant))
    try:
        bp = BrowserParticipant(server, **bp_kwargs)
    except BaseException:
        server.stop()
        raise
    return WebSession(server, bp, Calls())


def live_session(wp: Any, cell: Any, **live_kwargs: Any) -> WebSession:
    """A session with the live simulated robot on ``cell`` (reset to home for every contact
    step), the workpiece's mesh drawn where the condition shows no cloud; ``live_kwargs`` go
    to `LiveRobot`."""
    import robot
    from interfaces.web import BrowserParticipant, LiveRobot, Tokens, WebServer

    def make() -> Any:
        cell.reset()
        return robot.MujocoDriver(cell)

    server = WebServer(Tokens("P01"))
    live = LiveRobot(server, make, world_mesh=wp.mesh()[:2], **live_kwargs)
    bp = BrowserParticipant(server, live_robot=live, poll_s=0.02)
    return WebSession(server, bp, Calls(), live=live)


def assert_pressed_on_seat(act: Any, xy: Any) -> None:
    """``act`` is a robot `ContactInput` of contacts above 3 N on the seat's top (the pad's
    centre within a few mm of it) under the pad at ``xy`` (within 2 cm)."""
    from interfaces.participant import ContactInput
    from workpieces.chair import seat_height

    assert isinstance(act, ContactInput) and act.source == "robot"
    assert act.meta["force_min_n"] > 3.0
    pts = act.points
    heights = pts[:, 2] - seat_height(pts[:, 0], pts[:, 1])
    assert heights.min() > -0.005 and heights.max() < 0.01
    assert np.linalg.norm(pts[:, :2] - np.asarray(xy)[:2], axis=1).max() < 0.02  # under the pad
