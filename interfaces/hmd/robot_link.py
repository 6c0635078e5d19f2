"""Hand-guiding through the HMD bridge for the robot-input conditions (R-H, R-H/D, R-H/M).

A `RobotLink` joins a `robot.RobotDriver` to an `HmdServer`: a client's ``guide`` request (a
target, or a ray the server turns into the picked cloud point) moves the driver's hand; the arm's
state goes out as ``robot`` messages for the device to draw; the driver's contacts (F/T force
over 3 N) are collected for the session to feed to ``TaskModel.add_contact_points``. The
session keeps stepping the driver (``driver.start()`` or ``advance``) and owns the task.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from interfaces.hmd.actions import GuideAction
from interfaces.hmd.server import HmdServer

if TYPE_CHECKING:  # pragma: no cover - annotations only (robot imports MuJoCo)
    from robot import DriverContact, RobotDriver

__all__ = ["RobotLink"]

UP = np.array([0.0, 0.0, 1.0])


class RobotLink:
    """Guide requests -> ``driver.guide``; driver state -> ``robot`` messages; contacts -> inbox.

    ``normal_at(points (k, 3)) -> (k, 3)`` outward surface normals (default: the simulated cell's
    ``surface_normals`` when the driver has a cell, else straight up). A target without a press
    is held ``hover_m`` above the surface along the normal; with ``press_force_n`` > 0 the hand
    presses there. ``release`` lifts the pad ``lift_m`` along the normal.
    """

    def __init__(
        self,
        server: HmdServer,
        driver: RobotDriver,
        *,
        normal_at: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
        hover_m: float = 0.02,
        lift_m: float = 0.05,
        rate_hz: float = 20.0,
    ) -> None:
        if not rate_hz > 0 or hover_m < 0 or lift_m < 0:
            raise ValueError(
                f"rate_hz must be > 0 and hover_m, lift_m >= 0; got {rate_hz}, {hover_m}, {lift_m}"
            )
        self.server, self.driver = server, driver
        cell = getattr(driver, "cell", None)
        self.normal_at = normal_at or getattr(cell, "surface_normals", None)
        self.hover_m, self.lift_m, self.rate_hz = float(hover_m), float(lift_m), float(rate_hz)
        self._lock = threading.Lock()
        self._inbox: list[NDArray[np.float64]] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        driver.on_contact(self._contact)

    def _contact(self, contact: DriverContact) -> None:
        with self._lock:
            self._inbox.append(np.asarray(contact.point, dtype=float))

    def take_contacts(self) -> NDArray[np.float64]:
        """The contact points (k, 3) recorded since the last call (for add_contact_points)."""
        with self._lock:
            out, self._inbox = self._inbox, []
        return np.array(out).reshape(-1, 3)

    def _normal(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        if self.normal_at is None:
            return UP.copy()
        n = np.asarray(self.normal_at(p[None]), dtype=float).reshape(3)
        return n / np.linalg.norm(n)

    def handle(self, action: GuideAction) -> dict[str, Any]:
        """Apply a guide request to the driver (switching it to hand-guiding); the ack's result."""
        if self.driver.state().mode != "hand_guiding":
            self.driver.set_mode("hand_guiding")
        if action.release or action.target is None:
            tcp = self.driver.state().tcp_position
            n = self._normal(tcp)
            target, press = tcp + self.lift_m * n, 0.0
        else:
            n = self._normal(action.target)
            press = action.press_force_n
            target = action.target + (0.0 if press > 0 else self.hover_m) * n
        self.driver.guide(target, normal=n, press_force_n=press)
        return {"mode": "hand_guiding", "target": target.tolist(), "press_force_n": press}

    def publish(self) -> None:
        """Send the arm's current state as a ``robot`` message."""
        rtf = getattr(self.driver, "real_time_factor", None)
        extra = {} if rtf is None or not np.isfinite(rtf) else {"real_time_factor": float(rtf)}
        cell = getattr(self.driver, "cell", None)  # a MuJoCo driver: the arm's geoms go too
        self.server.show_robot(self.driver.state(), cell=cell, **extra)

    def start(self) -> None:
        """Publish the arm's state ``rate_hz`` times a second from a background thread."""
        if self._thread is not None:
            raise RuntimeError("the robot link is already publishing")
        self._stop.clear()
        self._thread = threading.Thread(target=self._loop, name="RobotLink", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._thread = None

    def _loop(self) -> None:
        while not self._stop.wait(1.0 / self.rate_hz):
            self.publish()
