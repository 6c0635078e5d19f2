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
    ``normals`` (outward, per waypoint): without them the hand comes down along the
    workpiece's surface normal at the first waypoint and, while pressing, presses along the
    normal of the surface it feels under the pad (`record_demonstration`); given, the hand
    holds the pad on exactly those directions (a scripted hand)."""

    waypoints: np.ndarray
    speed_m_s: float = 0.05
    press_force_n: float = 10.0
    ramp_s: float = 0.3
    normals: np.ndarray | None = None
    hover_m: float = 0.03
    gap_m: float = 0.005
    max_turn_rad_s: float | None = 0.3

    def __post_init__(self) -> None:
        w = as_points(self.waypoints, "stroke waypoints", min_rows=1, error=RobotError)
        object.__setattr__(self, "waypoints", w)
        for name, lo in (("speed_m_s", 0.0), ("hover_m", 0.0), ("gap_m", -1.0)):
            v = float(getattr(self, name))
            if not math.isfinite(v) or v <= lo:
                raise RobotError(f"stroke {name} must be > {lo}; got {v}")
        if self.max_turn_rad_s is not None:
            v = float(self.max_turn_rad_s)
            if not math.isfinite(v) or v <= 0:
                raise RobotError(f"stroke max_turn_rad_s must be > 0 or None; got {v}")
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
    forces: np.ndarray  # (k,) F/T sensor force along the pressed (surface) normal, N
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


def _segment_speeds(stroke: Stroke, normals: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """The hand's speed on each waypoint segment: ``speed_m_s``, slower where the surface's
    normal turns faster than ``max_turn_rad_s`` at that speed (a person slows on a dome)."""
    v = np.full(len(seg), stroke.speed_m_s)
    if stroke.max_turn_rad_s is None:
        return v
    turn = np.arccos(np.clip(np.einsum("ij,ij->i", normals[:-1], normals[1:]), -1.0, 1.0))
    rate = turn / np.maximum(seg, 1e-9)  # rad per metre of stroke
    slow = rate * stroke.speed_m_s > stroke.max_turn_rad_s
    v[slow] = stroke.max_turn_rad_s / rate[slow]
    return v


@dataclass(frozen=True)
class _HandPlan:
    """The hand's plan at every control tick: target, normal, press, pressing flag, stroke
    index, whether the hand follows the surface it feels, and the ticks that end a stroke."""

    target: np.ndarray
    normal: np.ndarray
    press: np.ndarray
    pressing: np.ndarray
    stroke: np.ndarray
    feel: np.ndarray
    end: np.ndarray

    def __len__(self) -> int:
        return len(self.target)


def _plan_hand(
    cell: WorkCell,
    strokes: Sequence[Stroke],
    dt: float,
    rng: np.random.Generator,
    noise_m: float,
    force_noise: float,
) -> _HandPlan:
    """The hand's plan over all strokes (`_HandPlan`), tick by tick."""
    surface = cell.surface_normals
    parts: dict[str, list[np.ndarray]] = {k: [] for k in _HandPlan.__dataclass_fields__}

    def phase(tgt: np.ndarray, nrm: np.ndarray, prs: np.ndarray, si: int, on: bool) -> None:
        m = len(tgt)
        parts["target"].append(tgt)
        parts["normal"].append(nrm)
        parts["press"].append(prs)
        parts["stroke"].append(np.full(m, si))
        parts["pressing"].append(np.full(m, on))
        parts["feel"].append(np.full(m, on and feels))
        parts["end"].append(np.zeros(m, bool))

    for si, s in enumerate(strokes):
        w = s.waypoints
        feels = s.normals is None
        n = surface(w) if s.normals is None else s.normals
        hover0 = w[0] + n[0] * s.hover_m
        if parts["target"]:  # travel in the air from the previous stroke's lift point
            prev = parts["target"][-1][-1]
            L = float(np.linalg.norm(hover0 - prev))
            m = max(2, math.ceil(L / s.speed_m_s / dt))
            a = np.linspace(0, 1, m)[:, None]
            phase((1 - a) * prev + a * hover0, np.repeat(n[:1], m, 0), np.zeros(m), -1, False)
        # Come down to just above the first waypoint, then ramp the press up there.
        m = max(2, math.ceil((s.hover_m - s.gap_m) / s.speed_m_s / dt))
        a = np.linspace(0, 1, m)[:, None]
        down = (1 - a) * hover0 + a * (w[0] + n[0] * s.gap_m)
        phase(down, np.repeat(n[:1], m, 0), np.zeros(m), si, False)
        m = max(1, math.ceil(s.ramp_s / dt))
        ramp = s.press_force_n * np.arange(1, m + 1) / m
        phase(np.repeat(w[:1], m, 0), np.repeat(n[:1], m, 0), ramp, si, True)
        if len(w) > 1:
            seg = np.linalg.norm(np.diff(w, axis=0), axis=1)
            sc = np.r_[0.0, np.cumsum(seg)]
            tc = np.r_[0.0, np.cumsum(seg / _segment_speeds(s, surface(w), seg))]
            m = max(2, math.ceil(tc[-1] / dt))
            arc = np.interp(np.linspace(0, tc[-1], m), tc, sc)
            p = np.column_stack([np.interp(arc, sc, w[:, k]) for k in range(3)])
            nn = np.column_stack([np.interp(arc, sc, n[:, k]) for k in range(3)])
            nn /= np.linalg.norm(nn, axis=1, keepdims=True)
            # The person's hand wanders sideways and presses unevenly (seeded).
            t = np.arange(m) * dt
            side = np.cross(nn, np.gradient(p, axis=0))
            side /= np.maximum(np.linalg.norm(side, axis=1, keepdims=True), 1e-12)
            p = p + side * _smooth_noise(rng, t, noise_m)[:, None]
            phase(p, nn, s.press_force_n * (1.0 + _smooth_noise(rng, t, force_noise)), si, True)
        parts["end"][-1][-1] = True  # the person finishes the stroke here, then lifts
        last_n = parts["normal"][-1][-1]
        m = max(2, math.ceil(s.hover_m / s.speed_m_s / dt))
        a = np.linspace(0, 1, m)[:, None]
        lift = (1 - a) * w[-1] + a * (w[-1] + last_n * s.hover_m)
        phase(lift, np.repeat(last_n[None], m, 0), np.zeros(m), si, False)
    out = {k: np.concatenate(v) for k, v in parts.items()}
    out["press"] = np.clip(out["press"], 0.0, None)
    return _HandPlan(**out)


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

    The hand (``hand``, a spring-damper on the pad) follows each stroke's plan; on strokes
    without scripted normals it presses along the normal of the surface it feels under the
    pad (`FEEL_TIME_S`), its damper acts relative to its own motion, it leads a pad that lags
    (`LEAD_TIME_S`) and it finishes a stroke before lifting (`FINISH_M`): a hand that pressed
    along the waypoint's normal wedged the pad on the dome's flanks, where it stuck.

    At each sample the F/T sensor's force (tool load removed) is projected on the normal the
    hand presses along (the surface's); above ``force_threshold_n``, while the pad touches the workpiece, the contact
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
    plan = _plan_hand(cell, strokes, dt, rng, noise_m, force_noise)
    felt_gain = dt / (FEEL_TIME_S + dt)  # the hand's first-order lag on what it feels
    finish_ticks = math.ceil(FINISH_MAX_S / dt)
    start = solve_pose(cell, plan.target[0], plan.normal[0], q0=cell.q_home, iters=200)
    cell.reset(start.q[0])
    gains = hand or HandGains()
    thr = float(force_threshold_n)
    pts: list[np.ndarray] = []
    tms: list[float] = []
    frc: list[float] = []
    sti: list[int] = []
    pressed: list[np.ndarray] = []  # the normal the hand pressed along at each recorded sample
    s_t, s_f = [], []
    vbuf = np.zeros(6)
    sensor = FTSensor(cell)
    rec = ContactRecorder(cell)  # contacts of the recorded samples, classified after the run
    pad = d.site_xpos[ids.pad_site]
    axis = d.site_xmat[ids.pad_site].reshape(3, 3)[:, 2]  # the tool axis, into the workpiece
    on_surface: list[np.ndarray] = []
    hand_v = np.gradient(plan.target, dt, axis=0)  # the hand's velocity (its damper is relative)
    felt = plan.normal[0]
    lead = np.zeros(3)  # how far the hand leads the planned target (in the tangent plane)
    j = tick = waited = 0  # plan tick, control tick, ticks waited at a stroke's end
    while j < len(plan):
        st = pad_state(cell, vbuf)
        if plan.feel[j]:
            felt = felt + felt_gain * (cell.surface_normals(st.position)[0] - felt)
            felt = felt / np.linalg.norm(felt)
        else:
            felt = plan.normal[j]
        on = bool(plan.pressing[j])
        vk = hand_v[j] if waited == 0 else np.zeros(3)
        if on:
            vk = vk - (vk @ felt) * felt
            # The person sees the pad lag and leads with the hand (integral action).
            lag = plan.target[j] - st.position
            lead += (lag - (lag @ felt) * felt) * (dt / LEAD_TIME_S)
            lead -= (lead @ felt) * felt
            size = float(np.linalg.norm(lead))
            if size > LEAD_MAX_M:
                lead *= LEAD_MAX_M / size
        else:
            lead[:] = 0.0
        hand_wrench(
            cell, plan.target[j] + lead, felt, float(plan.press[j]), gains, st,
            pressing=on, target_velocity=vk,
        )  # fmt: skip
        gravity_compensation(cell)
        mujoco.mj_step(m, d, nstep)
        tick += 1
        if (tick - 1) % every == 0:
            t = float(d.time)
            fn = sensor.normal_force(tuple(felt.tolist()))
            s_t.append(t)
            s_f.append(fn)
            if fn > thr:
                rec.record(len(pts))
                pts.append(pad.copy())
                on_surface.append(_under_pad(cell, pad, axis))
                tms.append(t)
                frc.append(fn)
                sti.append(int(plan.stroke[j]))
                pressed.append(felt.copy())
        # At a stroke's end the person keeps the pad pressed and pulls it on until it is there.
        if plan.end[j] and waited < finish_ticks:
            lag = plan.target[j] - pad
            if np.linalg.norm(lag - (lag @ felt) * felt) > FINISH_M:
                waited += 1
                continue
        waited = 0
        j += 1
    d.xfrc_applied[:] = 0.0
    log = rec.log()
    P = np.array(pts).reshape(-1, 3)
    S = np.array(on_surface).reshape(-1, 3)
    # A contact: the pad presses on the workpiece (solver) and a surface lies under its centre.
    keep = (log.pad_force_n > 0) & np.isfinite(S).all(axis=1)
    fsv = np.einsum("ij,ij->i", log.pad_force_world, np.array(pressed).reshape(-1, 3))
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


FINISH_M = 0.005
"""A stroke is finished when the pad is this close (in the surface's tangent plane) to its
last waypoint: until then the person keeps pressing and pulling there, at most
`FINISH_MAX_S`."""
FINISH_MAX_S = 1.5

LEAD_TIME_S = 0.5
"""Integral time of the person's visual correction: a pad lagging its planned place by 1 cm
makes the hand lead by a further 1 cm every `LEAD_TIME_S` (at most `LEAD_MAX_M`)."""
LEAD_MAX_M = 0.03

FEEL_TIME_S = 0.1
"""Time constant of the hand's response to the surface it feels under the pad (a first-order
lag on the felt normal; a person's haptic correction takes about a tenth of a second)."""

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
