"""Kinesthetic demonstration: a simulated person guides the arm in gravity compensation along
strokes over the workpiece, and contact points are recorded whenever the normal force on the
workpiece exceeds a threshold (paper: 3 N), read from the flange F/T sensor.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from robot.contacts import ContactRecorder
from robot.controllers import (
    FTSensor,
    HandGains,
    gravity_compensation,
    hand_wrench,
    pad_state,
)
from robot.errors import RobotError
from robot.ik import solve_pose
from robot.workcell import WorkCell
from workpieces import as_points, as_rng

__all__ = ["Demonstration", "Stroke", "guide_to", "record_demonstration"]


@dataclass(frozen=True)
class Stroke:
    """One hand-guided stroke: surface waypoints (world, m) passed at ``speed_m_s`` while
    pressing with ``press_force_n``; the press rises linearly from 0 over ``ramp_s`` at the
    first waypoint. The hand comes down from ``hover_m`` to ``gap_m`` above the first
    waypoint, then presses (the press, not a spring, brings the pad onto the surface).
    ``normals`` (outward, per waypoint) default to the workpiece's surface normals at the
    nearest dense surface sample."""

    waypoints: np.ndarray
    speed_m_s: float = 0.05
    press_force_n: float = 10.0
    ramp_s: float = 0.3
    normals: np.ndarray | None = None
    hover_m: float = 0.03
    gap_m: float = 0.005

    def __post_init__(self) -> None:
        w = as_points(self.waypoints, "stroke waypoints", min_rows=1, error=RobotError)
        object.__setattr__(self, "waypoints", w)
        for name, lo in (("speed_m_s", 0.0), ("hover_m", 0.0), ("gap_m", -1.0)):
            v = float(getattr(self, name))
            if not math.isfinite(v) or v <= lo:
                raise RobotError(f"stroke {name} must be > {lo}; got {v}")
        for name in ("press_force_n", "ramp_s"):
            v = float(getattr(self, name))
            if not math.isfinite(v) or v < 0:
                raise RobotError(f"stroke {name} must be >= 0; got {v}")
        if not 0.0 <= self.gap_m < self.hover_m:
            raise RobotError(
                f"stroke gap_m must be in [0, hover_m = {self.hover_m}); got {self.gap_m}"
            )
        if self.normals is not None:
            n = as_points(self.normals, "stroke normals", error=RobotError)
            if n.shape != w.shape or (np.linalg.norm(n, axis=1) < 1e-9).any():
                raise RobotError(
                    f"stroke normals must be non-zero vectors of shape {w.shape}; got {n.shape}"
                )
            object.__setattr__(self, "normals", n / np.linalg.norm(n, axis=1, keepdims=True))


@dataclass(frozen=True)
class Demonstration:
    """Recorded contacts (force on the workpiece above the threshold) and the full sensor log."""

    points: np.ndarray  # (k, 3) the touching point: pad centre projected along the tool axis
    pad_centers: np.ndarray  # (k, 3) the pad centre (TCP) at each recorded contact
    contact_centers: np.ndarray  # (k, 3) MuJoCo's contact positions weighted by normal force
    times: np.ndarray  # (k,) s
    forces: np.ndarray  # (k,) F/T sensor force along the surface normal, N
    solver_forces: np.ndarray  # (k,) MuJoCo's contact force (mj_contactForce) along the normal, N
    stroke_index: np.ndarray  # (k,)
    sample_times: np.ndarray  # (S,) every sample, recorded or not
    sample_forces: np.ndarray  # (S,) sensor normal force at every sample
    sample_hz: float
    force_threshold_n: float
    sim_time_s: float
    wall_time_s: float
    seed: int = 0
    extras: dict[str, float] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.points)


def _smooth_noise(rng: np.random.Generator, t: np.ndarray, amp: float, n: int = 3) -> np.ndarray:
    """Band-limited wobble (sum of sinusoids 0.3–1.5 Hz with random phases), zero mean."""
    out = np.zeros_like(t)
    for _ in range(n):
        f = rng.uniform(0.3, 1.5)
        out += rng.normal(0.0, amp / math.sqrt(n)) * np.sin(
            2 * math.pi * f * t + rng.uniform(0, 2 * math.pi)
        )
    return out


def _plan_hand(
    cell: WorkCell,
    strokes: Sequence[Stroke],
    dt: float,
    rng: np.random.Generator,
    noise_m: float,
    force_noise: float,
) -> tuple[np.ndarray, ...]:
    """Hand target, normal, press force, pressing flag and stroke index at every control tick."""
    tgt: list[np.ndarray] = []
    nrm: list[np.ndarray] = []
    prs: list[np.ndarray] = []
    idx: list[np.ndarray] = []
    on: list[np.ndarray] = []
    for si, s in enumerate(strokes):
        w = s.waypoints
        n = cell.surface_normals(w) if s.normals is None else s.normals
        hover0 = w[0] + n[0] * s.hover_m
        if tgt:  # travel in the air from the previous stroke's lift point
            prev = tgt[-1][-1]
            L = float(np.linalg.norm(hover0 - prev))
            m = max(2, math.ceil(L / s.speed_m_s / dt))
            a = np.linspace(0, 1, m)[:, None]
            tgt.append((1 - a) * prev + a * hover0)
            nrm.append(np.repeat(n[:1], m, 0))
            prs.append(np.zeros(m))
            idx.append(np.full(m, -1))
            on.append(np.zeros(m, bool))
        # Come down to just above the first waypoint, then ramp the press up there.
        m = max(2, math.ceil((s.hover_m - s.gap_m) / s.speed_m_s / dt))
        a = np.linspace(0, 1, m)[:, None]
        tgt.append((1 - a) * hover0 + a * (w[0] + n[0] * s.gap_m))
        nrm.append(np.repeat(n[:1], m, 0))
        prs.append(np.zeros(m))
        idx.append(np.full(m, si))
        on.append(np.zeros(m, bool))
        m = max(1, math.ceil(s.ramp_s / dt))
        tgt.append(np.repeat(w[:1], m, 0))
        nrm.append(np.repeat(n[:1], m, 0))
        prs.append(s.press_force_n * np.arange(1, m + 1) / m)
        idx.append(np.full(m, si))
        on.append(np.ones(m, bool))
        if len(w) > 1:
            seg = np.linalg.norm(np.diff(w, axis=0), axis=1)
            sc = np.r_[0.0, np.cumsum(seg)]
            m = max(2, math.ceil(sc[-1] / s.speed_m_s / dt))
            arc = np.linspace(0, sc[-1], m)
            p = np.column_stack([np.interp(arc, sc, w[:, k]) for k in range(3)])
            nn = np.column_stack([np.interp(arc, sc, n[:, k]) for k in range(3)])
            nn /= np.linalg.norm(nn, axis=1, keepdims=True)
            # The person's hand wanders sideways and presses unevenly (seeded).
            t = np.arange(m) * dt
            side = np.cross(nn, np.gradient(p, axis=0))
            side /= np.maximum(np.linalg.norm(side, axis=1, keepdims=True), 1e-12)
            p = p + side * _smooth_noise(rng, t, noise_m)[:, None]
            tgt.append(p)
            nrm.append(nn)
            prs.append(s.press_force_n * (1.0 + _smooth_noise(rng, t, force_noise)))
            idx.append(np.full(m, si))
            on.append(np.ones(m, bool))
        last_n = nrm[-1][-1]
        m = max(2, math.ceil(s.hover_m / s.speed_m_s / dt))
        a = np.linspace(0, 1, m)[:, None]
        tgt.append((1 - a) * w[-1] + a * (w[-1] + last_n * s.hover_m))
        nrm.append(np.repeat(last_n[None], m, 0))
        prs.append(np.zeros(m))
        idx.append(np.full(m, si))
        on.append(np.zeros(m, bool))
    return (
        np.vstack(tgt),
        np.vstack(nrm),
        np.clip(np.concatenate(prs), 0.0, None),
        np.concatenate(on),
        np.concatenate(idx),
    )


def record_demonstration(
    cell: WorkCell,
    strokes: Sequence[Stroke],
    *,
    force_threshold_n: float = 3.0,
    sample_hz: float = 62.5,
    control_hz: float = 62.5,
    noise_m: float = 0.003,
    force_noise: float = 0.1,
    hand: HandGains | None = None,
    seed: int | None = None,
) -> Demonstration:
    """Simulate hand-guiding in gravity compensation along ``strokes`` and record contacts.

    At each sample the F/T sensor's force (tool load removed) is projected on the surface
    normal; above ``force_threshold_n``, while the pad touches the workpiece, the contact
    point is recorded: the pad centre (the robot's TCP) projected along the tool axis onto the
    workpiece (a ray, `mujoco.mj_ray`). On a convex dome a flat pad touches at one point and,
    tilted a little off the normal, its centre rides up to centimetres above the surface; on a
    concave seat it bears on its rim and the pressure centre lies in the air between; the point
    under the pad centre is on the surface in both. Samples where the force comes from anything
    but the pad on the workpiece (the tool body against a neighbouring part) are not contacts.
    Kept with each: the pad centre, the sensor force and, as a cross-check, the solver's contact
    force (``mj_contactForce``) and pressure centre. ``seed`` (default: the
    cell's) drives the hand's wobble and uneven pressing: same seed, same demonstration.
    """
    wall0 = time.perf_counter()
    strokes = list(strokes)
    if not strokes:
        raise RobotError("strokes must contain at least one Stroke; got none")
    for i, s in enumerate(strokes):
        if not isinstance(s, Stroke):
            raise RobotError(f"strokes[{i}] must be a robot.Stroke; got {type(s).__name__}")
    for name, v in (
        ("force_threshold_n", force_threshold_n),
        ("sample_hz", sample_hz),
        ("control_hz", control_hz),
    ):
        if not math.isfinite(float(v)) or float(v) <= 0:
            raise RobotError(f"{name} must be > 0; got {v}")
    if not (
        math.isfinite(noise_m) and noise_m >= 0 and math.isfinite(force_noise) and force_noise >= 0
    ):
        raise RobotError(f"noise_m and force_noise must be >= 0; got {noise_m}, {force_noise}")
    seed = cell.seed if seed is None else seed
    rng = as_rng(seed, error=RobotError)
    m, d, ids = cell.model, cell.data, cell.ids
    nstep = max(1, round(1.0 / (control_hz * m.opt.timestep)))
    dt = nstep * float(m.opt.timestep)
    every = max(1, round(1.0 / (sample_hz * dt)))
    tgt, nrm, prs, pressing, sidx = _plan_hand(cell, strokes, dt, rng, noise_m, force_noise)
    start = solve_pose(cell, tgt[0], nrm[0], q0=cell.q_home, iters=200)
    cell.reset(start.q[0])
    gains = hand or HandGains()
    thr = float(force_threshold_n)
    pts: list[np.ndarray] = []
    tms: list[float] = []
    frc: list[float] = []
    sti: list[int] = []
    at: list[int] = []
    s_t, s_f = [], []
    n_tick = len(tgt)
    vbuf = np.zeros(6)
    sensor = FTSensor(cell)
    rec = ContactRecorder(cell)  # contacts of the recorded samples, classified after the run
    pad = d.site_xpos[ids.pad_site]
    axis = d.site_xmat[ids.pad_site].reshape(3, 3)[:, 2]  # the tool axis, into the workpiece
    on_surface: list[np.ndarray] = []
    for k in range(n_tick):
        st = pad_state(cell, vbuf)
        hand_wrench(cell, tgt[k], nrm[k], float(prs[k]), gains, st, pressing=bool(pressing[k]))
        gravity_compensation(cell)
        mujoco.mj_step(m, d, nstep)
        if k % every:
            continue
        t = float(d.time)
        fn = sensor.normal_force(tuple(nrm[k].tolist()))
        s_t.append(t)
        s_f.append(fn)
        if fn > thr:
            rec.record(len(pts))
            pts.append(pad.copy())
            on_surface.append(_under_pad(cell, pad, axis))
            tms.append(t)
            frc.append(fn)
            sti.append(int(sidx[k]))
            at.append(k)
    d.xfrc_applied[:] = 0.0
    log = rec.log()
    P = np.array(pts).reshape(-1, 3)
    S = np.array(on_surface).reshape(-1, 3)
    # A contact: the pad presses on the workpiece (solver) and a surface lies under its centre.
    keep = (log.pad_force_n > 0) & np.isfinite(S).all(axis=1)
    fsv = np.einsum("ij,ij->i", log.pad_force_world, nrm[np.asarray(at, dtype=int)])
    return Demonstration(
        points=S[keep],
        pad_centers=P[keep],
        contact_centers=log.pad_center[keep].reshape(-1, 3),
        times=np.array(tms)[keep],
        forces=np.array(frc)[keep],
        solver_forces=fsv[keep],
        stroke_index=np.array(sti, dtype=np.int64)[keep],
        sample_times=np.array(s_t),
        sample_forces=np.array(s_f),
        sample_hz=1.0 / (every * dt),
        force_threshold_n=thr,
        sim_time_s=float(d.time),
        wall_time_s=float(time.perf_counter() - wall0),
        seed=seed,
    )


UNDER_PAD_REACH_M = 0.05
"""How far along the tool axis (from 1 cm behind the pad face) the workpiece is looked for:
beyond it nothing is under the pad centre (a flat pad tilted on a Ø12 cm dome rides at most
~2 cm above it)."""


def _under_pad(cell: WorkCell, pad: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The workpiece point under the pad centre along the tool axis (NaN when none).

    The ray starts 1 cm behind the face (inside the pad, which is not in geom group 0) in case
    the pad sinks into the surface under the press."""
    back = 0.01
    start = pad - axis * back
    geomid = np.full(1, -1, dtype=np.int32)
    group = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)  # group 0: table and workpiece
    dist = mujoco.mj_ray(cell.model, cell.data, start, axis, group, 1, -1, geomid)
    if dist < 0 or dist > UNDER_PAD_REACH_M or int(geomid[0]) not in cell.ids.workpiece_geoms:
        return np.full(3, np.nan)
    return start + axis * dist


def guide_to(
    cell: WorkCell,
    target: np.ndarray,
    normal: np.ndarray,
    *,
    duration_s: float,
    press_force_n: float = 0.0,
    hand: HandGains | None = None,
    control_hz: float = 62.5,
) -> np.ndarray:
    """Pull the pad toward ``target`` with the hand's spring–damper for ``duration_s`` (gravity
    compensation on) from the current state; returns the pad positions (ticks, 3)."""
    p = np.asarray(target, dtype=float)
    n = np.asarray(normal, dtype=float)
    if p.shape != (3,) or n.shape != (3,) or not (np.isfinite(p).all() and np.isfinite(n).all()):
        raise RobotError(f"target and normal must be finite (3,) vectors; got {p.shape}, {n.shape}")
    if not math.isfinite(duration_s) or duration_s <= 0:
        raise RobotError(f"duration_s must be > 0; got {duration_s}")
    n = n / np.linalg.norm(n)
    m, d = cell.model, cell.data
    nstep = max(1, round(1.0 / (control_hz * m.opt.timestep)))
    ticks = math.ceil(duration_s / (nstep * m.opt.timestep))
    gains = hand or HandGains()
    out = np.zeros((ticks, 3))
    vbuf = np.zeros(6)
    for k in range(ticks):
        hand_wrench(cell, p, n, press_force_n, gains, pad_state(cell, vbuf))
        gravity_compensation(cell)
        mujoco.mj_step(m, d, nstep)
        out[k] = d.site_xpos[cell.ids.pad_site]
    d.xfrc_applied[:] = 0.0
    return out
