"""The reference a validation run tracks: pad pose, joints and control mode at each control tick.

Computed before the run so the control loop only indexes arrays. Times come from the feed
along the path's polyline plus a dwell after each touch-down, where the pressing force ramps up,
and a hold on the last pose of each run in contact before the tool lifts: the pad trails the
reference by a few millimetres while it moves (the friction against the impedance), so without
the hold the lift starts before the pad has reached the pass end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Reference", "reference", "timeline"]


@dataclass(frozen=True)
class Reference:
    """Per control tick k (n_tick of them, period ``dt_c`` = ``nstep`` physics steps)."""

    dt_c: float
    nstep: int
    tt: np.ndarray  # (n,) tick start times
    seg: np.ndarray  # (n,) int, the path segment (pose seg -> seg + 1) being executed
    position: np.ndarray  # (n, 3) pad position
    normal: np.ndarray  # (n, 3) unit outward surface normal
    q: np.ndarray  # (n, nq) joints, interpolated between the poses' IK solutions
    force_mode: np.ndarray  # (n,) bool: press along the normal (else position mode)
    dwell: np.ndarray  # (n,) bool: dwelling on a touch-down pose or holding a lift-off pose
    ramp: np.ndarray  # (n,) fraction of the commanded force (ramps up while dwelling)
    durations: np.ndarray  # (K-1,) moving time of each path segment (dwells excluded)
    feed_durations: np.ndarray  # (K-1,) the same at the feed alone (before any slow-down)

    @property
    def n_tick(self) -> int:
        return len(self.tt)


def segment_durations(
    p: np.ndarray,
    feed: float | np.ndarray,
    q: np.ndarray | None = None,
    joint_speed_max: np.ndarray | None = None,
    joint_accel_max: np.ndarray | None = None,
    min_durations: np.ndarray | None = None,
) -> np.ndarray:
    """Time of each segment: its length at ``feed`` (one for all, or (K-1,) per segment), stretched where a joint would otherwise
    turn faster than ``joint_speed_max`` (per column of ``q``; inf: no limit), or change its
    speed between two segments faster than ``joint_accel_max`` allows over their mean time;
    never shorter than ``min_durations`` (K-1,) when given.

    The reference is linear in joint space per segment, so at a pose the joint speed steps
    from one segment's to the next's; a step the controller cannot follow (a wrist swinging
    back and forth over a bumpy surface) overshoots the reference's speed. Both segments of
    a too-large step are slowed by the same factor f: the step shrinks by f and the time to
    make it grows by f, so f = sqrt(step / allowed) meets the bound; repeated until none is left.
    """
    dur = np.linalg.norm(np.diff(p, axis=0), axis=1) / feed
    if min_durations is not None:
        lo = np.asarray(min_durations, dtype=float)
        if lo.shape != dur.shape:
            raise ValueError(
                f"min_durations must have one time per segment, shape {dur.shape}; got {lo.shape}"
            )
        dur = np.maximum(dur, lo)
    if q is None or joint_speed_max is None or len(p) < 2:
        return dur
    dq = np.diff(np.asarray(q, dtype=float), axis=0)
    vmax = np.asarray(joint_speed_max, dtype=float)
    dur = np.maximum(dur, (np.abs(dq) / vmax).max(axis=1))
    if joint_accel_max is None or len(dur) < 2:
        return dur
    amax = np.asarray(joint_accel_max, dtype=float)
    for _ in range(50):
        v = dq / np.maximum(dur, 1e-12)[:, None]
        step = np.abs(np.diff(v, axis=0))  # (S-1, nq) at the interior poses
        allowed = amax * 0.5 * (dur[:-1] + dur[1:])[:, None]
        ratio = (step / allowed).max(axis=1)
        if not (ratio > 1.0 + 1e-6).any():
            break
        f = np.ones(len(dur))
        r = np.sqrt(np.maximum(ratio, 1.0))
        np.maximum.at(f, np.arange(len(r)), r)
        np.maximum.at(f, np.arange(len(r)) + 1, r)
        dur = dur * f
    return dur


def timeline(
    p: np.ndarray,
    ic: np.ndarray,
    feed: float | np.ndarray,
    dwell_s: float,
    q: np.ndarray | None = None,
    joint_speed_max: np.ndarray | None = None,
    joint_accel_max: np.ndarray | None = None,
    min_durations: np.ndarray | None = None,
    end_hold_s: float = 0.0,
) -> np.ndarray:
    """Arrival time at each pose: feed along the polyline (slower where the joints need it,
    see `segment_durations`), plus a dwell after each touch-down and a hold of ``end_hold_s``
    on each lift-off pose (the last in contact before a move off the surface)."""
    dur = segment_durations(p, feed, q, joint_speed_max, joint_accel_max, min_durations)
    return _arrivals(dur, ic, dwell_s, end_hold_s)


def _holds(ic: np.ndarray, dwell_s: float, end_hold_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(touch-down flags, the hold at each pose before its segment starts moving, s)."""
    touch = ic & np.r_[True, ~ic[:-1]]
    leave = ic & np.r_[~ic[1:], True]  # the last pose in contact before a lift
    return touch, np.where(touch, dwell_s, 0.0) + np.where(leave, end_hold_s, 0.0)


def _arrivals(seg: np.ndarray, ic: np.ndarray, dwell_s: float, end_hold_s: float) -> np.ndarray:
    _, hold = _holds(ic, dwell_s, end_hold_s)
    t = np.zeros(len(ic))
    if len(ic) > 1:
        t[1:] = np.cumsum(seg + hold[:-1])
    return t


def reference(
    P: np.ndarray,
    N: np.ndarray,
    IC: np.ndarray,
    Q: np.ndarray,
    *,
    feed: float | np.ndarray,
    dwell_s: float,
    control_hz: float,
    dt_sim: float,
    joint_speed_max: np.ndarray | None = None,
    joint_accel_max: np.ndarray | None = None,
    min_durations: np.ndarray | None = None,
    end_hold_s: float = 0.0,
) -> Reference:
    """The reference of poses ``P``/``N`` (K, 3), contact flags ``IC`` and IK joints ``Q``.

    Each segment takes its length at ``feed``, or longer where the joints need it (see
    `segment_durations`: ``joint_speed_max`` / ``joint_accel_max`` per column of ``Q``),
    and at least ``min_durations`` (K-1,) when given (a run retimed after a first execution).

    Force mode on a segment whose both ends touch the surface (and while dwelling on a
    touch-down pose, and while holding a lift-off pose for ``end_hold_s``: the pad catches up
    with the pass end before the lift); position mode on approach, lifts and retract. The
    control period is the
    whole number of physics steps nearest to 1 / ``control_hz``; the run lasts to 0.2 s after
    the last pose.
    """
    K = len(P)
    dur = segment_durations(P, feed, Q, joint_speed_max, joint_accel_max, min_durations)
    T = _arrivals(dur, IC, dwell_s, end_hold_s)
    nstep = max(1, round(1.0 / (control_hz * dt_sim)))
    dt_c = nstep * dt_sim
    t_end = float(T[-1]) + 0.2
    n_tick = math.ceil(t_end / dt_c)
    tt = np.arange(n_tick) * dt_c
    seg = np.clip(np.searchsorted(T, tt, side="right") - 1, 0, max(K - 2, 0))
    # touch-down poses: the reference dwells there first; lift-off poses: it holds them
    touch, hold = _holds(IC, dwell_s, end_hold_s)
    if K > 1:
        span = np.maximum(T[seg + 1] - T[seg] - hold[seg], 1e-12)
        a = np.clip((tt - T[seg] - hold[seg]) / span, 0.0, 1.0)[:, None]
        nxt = seg + 1
    else:
        a = np.zeros((n_tick, 1))
        nxt = seg
    ref_p = (1 - a) * P[seg] + a * P[nxt]
    ref_n = (1 - a) * N[seg] + a * N[nxt]
    ref_n /= np.linalg.norm(ref_n, axis=1, keepdims=True)
    ref_q = (1 - a) * Q[seg] + a * Q[nxt]
    mode = IC[seg] & IC[nxt]
    dwell = IC[seg] & (tt < T[seg] + hold[seg])
    mode |= dwell
    ramp = np.ones(n_tick)
    down = dwell & touch[seg]
    ramp[down] = np.clip((tt[down] - T[seg][down]) / max(0.5 * dwell_s, 1e-12), 0.0, 1.0)
    return Reference(
        dt_c=dt_c,
        nstep=nstep,
        tt=tt,
        seg=seg,
        position=ref_p,
        normal=ref_n,
        q=ref_q,
        force_mode=mode,
        dwell=dwell,
        ramp=ramp,
        durations=dur,
        feed_durations=segment_durations(P, feed),
    )
