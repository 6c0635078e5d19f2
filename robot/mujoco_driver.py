"""`MujocoDriver`: the `robot.RobotDriver` of the simulated MuJoCo cell, stepped in real time.

Either the session loop calls :meth:`MujocoDriver.advance` with the wall time that passed, or
the driver's own background thread does (:meth:`MujocoDriver.start`). It runs the cell's own
controllers (``gravity_compensation``, ``hand_wrench``, ``CartesianForceController``, the
``FTSensor``); nothing here re-implements them. Contacts follow ``robot.record_demonstration``'s
rule: the pad centre is recorded whenever the F/T sensor's force along the surface normal
exceeds the threshold (3 N).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from robot.controllers import (
    GRAVITY,
    CartesianForceController,
    FTSensor,
    HandGains,
    gravity_compensation,
    hand_wrench,
    pad_state,
)
from robot.driver import MODES, DriverContact, RobotState, Wrench
from robot.errors import RobotError
from robot.report import ValidationReport
from robot.validation import validate
from robot.workcell import WorkCell

if TYPE_CHECKING:  # pragma: no cover - annotations only
    from planning import ToolPath

__all__ = ["MujocoDriver"]


def _vec3(x: ArrayLike, what: str) -> NDArray[np.float64]:
    v = np.asarray(x, dtype=float)
    if v.shape != (3,) or not np.isfinite(v).all():
        raise RobotError(f"{what} must be a finite (3,) vector; got shape {v.shape}: {v!r}")
    return v


class MujocoDriver:
    """`RobotDriver` on a MuJoCo `WorkCell`, stepped in real time.

    ``control_hz``: control rate (the physics steps per period are rounded as in
    ``record_demonstration``). ``force_threshold_n``: contact rule (paper: 3 N).
    ``hand_speed_m_s``: the hand moves toward a new :meth:`guide` target at most this fast (a
    dragged handle jumps; a hand does not, and a jump would shake the tool hard enough for the
    sensor to read its inertia as a contact). ``max_lag_s``: at most this much simulated time is caught up per :meth:`advance` (a slow
    machine then runs slower than real time, and :attr:`real_time_factor` says so).
    The driver starts in ``hold`` at the cell's current state. Thread-safe: every public method
    takes one lock, so a session's event handlers may call it while the background thread steps.
    """

    def __init__(
        self,
        cell: WorkCell,
        *,
        control_hz: float = 62.5,
        force_threshold_n: float = 3.0,
        hand: HandGains | None = None,
        max_lag_s: float = 0.25,
        hand_speed_m_s: float = 0.1,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        for name, v in (
            ("control_hz", control_hz),
            ("force_threshold_n", force_threshold_n),
            ("max_lag_s", max_lag_s),
            ("hand_speed_m_s", hand_speed_m_s),
        ):
            if not math.isfinite(float(v)) or float(v) <= 0:
                raise RobotError(f"{name} must be > 0; got {v}")
        self.cell = cell
        m = cell.model
        self.nstep = max(1, round(1.0 / (control_hz * m.opt.timestep)))
        self.dt = self.nstep * float(m.opt.timestep)
        self.force_threshold_n = float(force_threshold_n)
        self.hand = hand or HandGains()
        self.max_lag_s = float(max_lag_s)
        self.hand_speed_m_s = float(hand_speed_m_s)
        self._clock = clock
        self._lock = threading.RLock()
        self._sensor = FTSensor(cell)
        self._links = [
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
            for name in [*(f"link{i}" for i in range(8)), "tool"]
        ]
        self._ctrl = CartesianForceController(cell)
        self._vbuf = np.zeros(6)
        self._mode: str = "hold"
        self._hold_ref: tuple[np.ndarray, np.ndarray, np.ndarray] = self._current_ref()
        self._target: np.ndarray | None = None
        self._hand_at: np.ndarray | None = None  # where the hand is on its way to the target
        self._normal: np.ndarray | None = None
        self._press = 0.0
        self._force: np.ndarray | None = None
        self._time = 0.0
        self._pending = 0.0  # wall time not yet stepped (less than one period)
        self._contacts: list[DriverContact] = []
        self._callbacks: list[Callable[[DriverContact], None]] = []
        self._wall_total = 0.0
        self._sim_total = 0.0
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    # -- state ------------------------------------------------------------------------------
    def state(self) -> RobotState:
        c, d, ids = self.cell, self.cell.data, self.cell.ids
        with self._lock:
            return RobotState(
                q=d.qpos[ids.qpos].copy(),
                qd=d.qvel[ids.dof].copy(),
                flange_position=d.site_xpos[ids.ft_site].copy(),
                flange_rotation=d.site_xmat[ids.ft_site].reshape(3, 3).copy(),
                tcp_position=d.site_xpos[c.ids.pad_site].copy(),
                tcp_rotation=d.site_xmat[c.ids.pad_site].reshape(3, 3).copy(),
                time_s=self._time,
                mode=self._mode,
                link_positions=np.vstack([d.xpos[self._links], d.site_xpos[ids.pad_site]]),
            )

    def wrench(self) -> Wrench:
        """The flange F/T sensor with the tool's weight removed (tool-load compensation)."""
        m, d, ids = self.cell.model, self.cell.data, self.cell.ids
        with self._lock:
            R = d.site_xmat[ids.ft_site].reshape(3, 3)
            p = d.site_xpos[ids.ft_site]
            f_s = d.sensordata[ids.ft_force_adr : ids.ft_force_adr + 3]
            t_s = d.sensordata[ids.ft_torque_adr : ids.ft_torque_adr + 3]
            mass = float(m.body_subtreemass[ids.tool_body])
            com = d.subtree_com[ids.tool_body]
            # Statics of the tool: flange wrench (R f_s, R t_s) + weight + external = 0.
            f_w = -mass * GRAVITY - R @ f_s
            t_w = -np.cross(com - p, mass * GRAVITY) - R @ t_s
            return Wrench(R.T @ f_w, R.T @ t_w, f_w, t_w)

    @property
    def mode(self) -> str:
        return self._mode

    @property
    def time_s(self) -> float:
        return self._time

    @property
    def real_time_factor(self) -> float:
        """Simulated time / wall time over every :meth:`advance` so far (NaN before the first)."""
        with self._lock:
            return self._sim_total / self._wall_total if self._wall_total > 0 else math.nan

    # -- commands ---------------------------------------------------------------------------
    def set_mode(self, mode: str) -> None:
        """``gravity_compensation`` (the arm floats), ``hand_guiding`` (the arm floats and the
        hand of :meth:`guide` acts on the handle) or ``hold`` (Cartesian impedance holds the
        current pose). Every mode change releases the hand."""
        if mode not in MODES:
            raise RobotError(f"unknown driver mode {mode!r}; accepted: {', '.join(MODES)}")
        with self._lock:
            self._mode = mode
            self._target = self._normal = self._force = None
            self._press = 0.0
            self.cell.data.xfrc_applied[:] = 0.0
            self._hand_at = None
            if mode == "hold":
                self._hold_ref = self._current_ref()
                self._ctrl.reset()

    def guide(
        self,
        target: ArrayLike | None = None,
        *,
        normal: ArrayLike | None = None,
        press_force_n: float = 0.0,
        force: ArrayLike | None = None,
    ) -> None:
        """Move the hand (``hand_guiding`` mode only): either a pad ``target`` (world, m) the
        hand's spring–damper pulls to, tilting the tool axis onto −``normal`` (default: the
        tool axis as it is now) and pushing with ``press_force_n`` along −normal; or a raw
        handle ``force`` (world, N). ``guide()`` with neither lets go."""
        with self._lock:
            if self._mode != "hand_guiding":
                raise RobotError(
                    f"guide() needs mode 'hand_guiding'; the driver is in {self._mode!r} "
                    "(call set_mode('hand_guiding') first)"
                )
            if target is not None and force is not None:
                raise RobotError("guide() takes a target or a handle force, not both")
            press = float(press_force_n)
            if not math.isfinite(press) or press < 0:
                raise RobotError(f"press_force_n must be >= 0 N; got {press_force_n}")
            self.cell.data.xfrc_applied[:] = 0.0
            self._target = self._normal = self._force = None
            self._press = 0.0
            if target is None:
                self._hand_at = None
            if force is not None:
                self._force = _vec3(force, "guide force")
            elif target is not None:
                self._target = _vec3(target, "guide target")
                if self._hand_at is None:
                    self._hand_at = self.cell.data.site_xpos[self.cell.ids.pad_site].copy()
                if normal is None:
                    axis = self.cell.data.site_xmat[self.cell.ids.pad_site].reshape(3, 3)[:, 2]
                    n = -axis
                else:
                    n = _vec3(normal, "guide normal")
                    if np.linalg.norm(n) < 1e-9:
                        raise RobotError("guide normal must be non-zero")
                self._normal = n / np.linalg.norm(n)
                self._press = press

    def on_contact(self, callback: Callable[[DriverContact], None]) -> None:
        """Call ``callback(contact)`` (from the stepping thread) for every contact sample."""
        with self._lock:
            self._callbacks.append(callback)

    def contacts(self) -> list[DriverContact]:
        """Every contact sample since the driver was made or :meth:`clear_contacts`."""
        with self._lock:
            return list(self._contacts)

    def contact_points(self) -> NDArray[np.float64]:
        """The contact samples' pad centres, (k, 3) world frame (for ``add_contact_points``)."""
        with self._lock:
            return np.array([c.point for c in self._contacts]).reshape(-1, 3)

    def clear_contacts(self) -> None:
        with self._lock:
            self._contacts.clear()

    # -- time -------------------------------------------------------------------------------
    def advance(self, wall_dt: float) -> int:
        """Step the simulation by ``wall_dt`` seconds of wall time (whole control periods; the
        remainder carries over; at most ``max_lag_s`` per call). Returns the periods run."""
        wall_dt = float(wall_dt)
        if not math.isfinite(wall_dt) or wall_dt < 0:
            raise RobotError(f"wall_dt must be a time >= 0 s; got {wall_dt}")
        with self._lock:
            self._pending = min(self._pending + wall_dt, self.max_lag_s)
            ticks = int(self._pending / self.dt + 1e-9)
            self._pending -= ticks * self.dt
            for _ in range(ticks):
                self._tick()
            self._wall_total += wall_dt
            self._sim_total += ticks * self.dt
            return ticks

    def run_for(self, sim_s: float) -> int:
        """Step ``sim_s`` of simulated time at once (tests, scripted demos)."""
        with self._lock:
            ticks = max(0, math.ceil(float(sim_s) / self.dt - 1e-9))
            for _ in range(ticks):
                self._tick()
            return ticks

    def start(self) -> None:
        """Step in real time from a background thread until :meth:`stop`."""
        if self._thread is not None:
            raise RobotError("the driver's real-time thread is already running")
        self._stop.clear()
        self._thread = threading.Thread(target=self._loop, name="MujocoDriver", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._thread = None

    def _loop(self) -> None:
        last = self._clock()
        while not self._stop.is_set():
            now = self._clock()
            self.advance(now - last)
            last = now
            self._stop.wait(max(0.0, self.dt - (self._clock() - now)))

    # -- execution --------------------------------------------------------------------------
    def execute(
        self, path: ToolPath, *, validation: ValidationReport | None = None, force_n: float = 10.0
    ) -> ValidationReport:
        """Run ``path`` on the arm with the cell's force controller and report what happened
        (the simulated run is ``robot.validate``'s). A ``validation`` that failed is refused;
        afterwards the driver holds the path's last pose."""
        if validation is not None and not validation.ok:
            raise RobotError(
                "refusing to execute a path whose validation failed: "
                + " ".join(validation.failure_reasons)
            )
        with self._lock:
            report = validate(self.cell, path, force_n=force_n)
            self._time += report.sim_time_s
            self._mode = "hold"
            self.cell.data.xfrc_applied[:] = 0.0
            self._hold_ref = self._current_ref()
            self._ctrl.reset()
            return report

    # -- one control period -----------------------------------------------------------------
    def _current_ref(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        d, ids = self.cell.data, self.cell.ids
        axis = d.site_xmat[ids.pad_site].reshape(3, 3)[:, 2]
        return d.site_xpos[ids.pad_site].copy(), -axis.copy(), d.qpos[ids.qpos].copy()

    def _tick(self) -> None:
        c, m, d = self.cell, self.cell.model, self.cell.data
        if self._mode == "hold":
            p, n, q = self._hold_ref
            self._ctrl(p, n, q, 0.0, False, 0.0, self.dt)
        else:
            if (
                self._mode == "hand_guiding"
                and self._target is not None
                and self._normal is not None
                and self._hand_at is not None
            ):
                step = self._target - self._hand_at
                dist = float(np.linalg.norm(step))
                reach = self.hand_speed_m_s * self.dt
                self._hand_at += step if dist <= reach else step * (reach / dist)
                st = pad_state(c, self._vbuf)
                hand_wrench(
                    c,
                    self._hand_at,
                    self._normal,
                    self._press,
                    self.hand,
                    st,
                    pressing=self._press > 0,
                )
            elif self._mode == "hand_guiding" and self._force is not None:
                d.xfrc_applied[c.ids.handle_body, :3] = self._force
                d.xfrc_applied[c.ids.handle_body, 3:] = 0.0
            gravity_compensation(c)
        mujoco.mj_step(m, d, self.nstep)
        self._time += self.dt
        pad = d.site_xpos[c.ids.pad_site]
        normal = c.surface_normals(pad)[0]
        fn = self._sensor.normal_force((float(normal[0]), float(normal[1]), float(normal[2])))
        if fn > self.force_threshold_n:
            contact = DriverContact(pad.copy(), float(fn), normal.copy(), self._time)
            self._contacts.append(contact)
            for cb in self._callbacks:
                cb(contact)
