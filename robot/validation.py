"""Virtual validation: execute a ToolPath on the simulated arm and report what happened.

Sections, each its own function: the options (`_options`), the path (a `planning.ToolPath`,
`robot._path.check_path`), reachability (IK of every pose within the joint limits,
`robot.ik`), the reference at the control rate (`robot.reference`), the run with the
Cartesian force controller logging pad pose, F/T normal force, joint speeds and contacts
(`robot.execution`), then the findings: collisions and excluded-region contacts
(`_collision_events`, `_excluded_events`), tracking and force figures (`_tracking_and_force`)
and the coverage achieved by the executed in-contact pad positions (`executed_coverage`:
``planning.coverage`` on a dense ``sample_surface``). The report type and its checks are in
`robot.report`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from robot._path import check_path
from robot.arm import ARM_DOF, IIWA14
from robot.controllers import ForceGains, ImpedanceGains
from robot.errors import RobotError
from robot.execution import ExecutionLog, execute
from robot.ik import reach_poses
from robot.reference import Reference, reference
from robot.report import CHECKS, Collision, ValidationReport
from robot.workcell import WorkCell
from workpieces import SurfaceSample

if TYPE_CHECKING:  # pragma: no cover - annotations only
    from planning import ToolPath

__all__ = [
    "CHECKS",
    "Collision",
    "ValidationReport",
    "executed_coverage",
    "tool_turn_limit_rad_s",
    "validate",
]

MAX_EVENTS = 50
#: The reference keeps every joint below this share of its datasheet speed ...
JOINT_SPEED_FRACTION = 0.8
#: ... and changes a joint's speed by at most that speed per this time.
JOINT_ACCEL_TIME_S = 0.3
#: The reference's joint speeds are those of the IK solutions, but the arm is driven by a
#: Cartesian impedance with a weak null-space pull toward them: where the IK's null-space
#: motion is large (on the test object's dome the wrist swings ~30 cm for 5 cm of pass and A1
#: turns 1.5 rad), the executed joints lag it and then catch up, at up to 1.4x the
#: reference's speed. When the executed speed of a joint passes its datasheet limit, the run
#: is repeated (at most this many times) with the segments around each over-speed tick
#: slowed by how far the joints ran over the reference's share (`retimed_durations`).
RETIME_RUNS = 3
#: The slowing reaches this far before an over-speed tick (the overshoot comes from the
#: speed commanded while the arm lagged) and this far after it.
RETIME_BEFORE_S = 0.5
RETIME_AFTER_S = 0.1
#: ... and by at most this factor per re-run: an overshoot far beyond the lag's (a joint
#: spinning at many times its limit) is no lag, and stretching by it ran a dome path for
#: 340 s without curing it.
RETIME_MAX_STRETCH = 2.0
#: The reference holds the last pose of each run in contact this long, pressing, before the
#: tool lifts (`robot.reference`): moving, the pad trails the reference by ~1 mm (median) to
#: 5 mm (95th percentile) on the test object's freeform part, and lifted at once it left the
#: last millimetres of every pass end unsanded (0.3-0.7 % of the target per seed).
END_HOLD_S = 0.2
#: How much faster than the tool turns the arm's joints turn on a curved surface, at most:
#: measured on the test object's dome (R 6 cm, feed 0.05 m/s, the tool turning 0.83 rad/s),
#: the IK's median A5 speed is 1.5x and A1's 0.8x the tool's turn rate, with peaks past 2x.
#: Chosen so the worst seed keeps >= 0.85 of the planned feed (the joint_speed check needs 0.8)
#: and every seed validates. With the path IK's steadier choice (`robot.ik.steadiest_choice`),
#: benchmarks/bench_turn_limit.py over 10 dome seeds, sampled / demonstrated: 2.0 (0.52 rad/s,
#: median planned 0.032 / 0.033 m/s) keeps median 0.94 / 0.94, worst 0.87 / 0.85, 20/20
#: validate; 1.75 worst 0.83 / 0.81 and sampled seed 9 fails the collision check; 1.5 worst
#: 0.79 / 0.77 (3 of 20 fail joint_speed); 2.5 (0.026 / 0.027 m/s) worst 0.93 / 0.92. The
#: freeform and chair paths (5 sampled seeds each) plan >= 0.049 m/s of the requested 0.05
#: at 1.5 and 2.5 alike.
TURN_JOINT_FACTOR = 2.0


def tool_turn_limit_rad_s(fraction: float = JOINT_SPEED_FRACTION) -> float:
    """The fastest the planner should turn the tool (rad/s) so the joints stay within
    ``fraction`` of their datasheet speeds: ``fraction`` x the slowest joint's datasheet speed
    (A4, 75 deg/s) / TURN_JOINT_FACTOR; 0.52 rad/s at 0.8, 0.031 m/s on a 6 cm dome
    (`planning.curvature_feed` plans the feed from it)."""
    if not (math.isfinite(fraction) and 0.0 < fraction <= 1.0):
        raise RobotError(f"fraction must be in (0, 1] of the datasheet speeds; got {fraction}")
    return float(fraction * min(IIWA14.joint_velocity_rad_s) / TURN_JOINT_FACTOR)


def _move_kind(path: ToolPath, seg: int) -> str:
    """The move kind (planning.MOVE_KINDS) of the segment's end pose, "" when unknown."""
    from planning import MOVE_KINDS  # robot → planning is allowed

    mv = path.move
    i = min(seg + 1, len(mv) - 1)
    return str(MOVE_KINDS[int(mv[i])]) if 0 <= int(mv[i]) < len(MOVE_KINDS) else ""


def _xyz(p: np.ndarray) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


def executed_coverage(
    samples: SurfaceSample,
    target_mask: np.ndarray,
    positions: np.ndarray,
    in_contact: np.ndarray,
    *,
    pad_radius_m: float,
) -> tuple[float, float]:
    """``planning.coverage`` (target fraction, off-target m²) of the in-contact polyline.

    Only the samples the footprint can reach are searched: every point of the in-contact
    polyline lies in the bounding box of its in-contact positions, and a touched sample is
    within hypot(pad radius, max depth) of the polyline, so a sample farther than that from
    the box is never touched. The target samples all stay (they are the fraction's
    denominator), so the result is the same as over all samples, with a fraction of the work
    on a part larger than the path (the chair: 30 k samples, 6 k near the seat path).
    """
    from planning import coverage  # robot → planning is allowed; lazy keeps the import light

    r = pad_radius_m
    depth = r / 4.0
    pts = np.asarray(samples.points, dtype=float)
    on = positions[in_contact]
    margin = math.hypot(r, depth) + 1e-3
    lo, hi = on.min(axis=0) - margin, on.max(axis=0) + margin
    keep = target_mask | ((pts >= lo) & (pts <= hi)).all(axis=1)
    cov = coverage(
        positions,
        pts[keep],
        target_mask[keep],
        tool_radius=r,
        area_per_point_m2=float(samples.area_per_point_m2),
        normals=np.asarray(samples.normals, dtype=float)[keep],
        in_contact=in_contact,
        max_depth_m=depth,
    )
    return float(cov.target_fraction), float(cov.off_target_area_m2)


@dataclass(frozen=True)
class _Options:
    force_n: float
    feed: float
    target: str


def _options(
    cell: WorkCell,
    path: ToolPath,
    force_n: float,
    feed_m_s: float | None,
    target: str | None,
    control_hz: float,
    contact_threshold_n: float,
    dwell_s: float,
    sample_spacing_m: float,
    scan_every: int,
    joint_speed_fraction: float | None,
    joint_accel_time_s: float,
) -> _Options:
    """The checked options; a RobotError naming the first bad one and what is accepted."""
    force_n = float(force_n)
    if not math.isfinite(force_n) or force_n <= 0.0:
        raise RobotError(f"force_n must be a tool force > 0 N; got {force_n}")
    tool = cell.tool
    if force_n > tool.max_force_n:
        raise RobotError(
            f"force_n {force_n:g} N is more than the {tool.label} ({tool.name}) takes: its "
            f"maximum is {tool.max_force_n:g} N (accepted: 0 < force_n <= {tool.max_force_n:g} N)"
        )
    feed = float(path.feed_m_s if feed_m_s is None else feed_m_s)
    if not math.isfinite(feed) or feed <= 0.0:
        raise RobotError(f"feed_m_s must be > 0 m/s; got {feed}")
    if not (math.isfinite(control_hz) and control_hz > 0):
        raise RobotError(f"control_hz must be > 0; got {control_hz}")
    for name, value, lo in (
        ("contact_threshold_n", contact_threshold_n, 0.0),
        ("sample_spacing_m", sample_spacing_m, 0.0),
    ):
        if not (math.isfinite(value) and value > lo):
            raise RobotError(f"{name} must be > {lo}; got {value}")
    if not (math.isfinite(dwell_s) and dwell_s >= 0.0):
        raise RobotError(f"dwell_s must be >= 0 s; got {dwell_s}")
    if joint_speed_fraction is not None and not (
        math.isfinite(joint_speed_fraction) and 0.0 < joint_speed_fraction <= 1.0
    ):
        raise RobotError(
            f"joint_speed_fraction must be in (0, 1] (a share of the datasheet speeds) or None; "
            f"got {joint_speed_fraction}"
        )
    if not (math.isfinite(joint_accel_time_s) and joint_accel_time_s > 0.0):
        raise RobotError(f"joint_accel_time_s must be > 0 s; got {joint_accel_time_s}")
    if not (isinstance(scan_every, int) and scan_every >= 1):
        raise RobotError(f"scan_every must be an integer >= 1; got {scan_every!r}")
    wp = cell.workpiece
    target = wp.default_target if target is None else target
    if target not in wp.targets:
        raise RobotError(
            f"unknown target region {target!r} of workpiece {wp.name!r}; known targets: {', '.join(wp.targets)} "
            f"(all regions: {', '.join(wp.regions)})"
        )
    return _Options(force_n=force_n, feed=feed, target=target)


def _collision_events(log: ExecutionLog, ref: Reference) -> tuple[list[Collision], int]:
    """Per scanned tick with any collision, its first contact (MuJoCo's contact order); the count."""
    c = log.contacts
    scanned = c.labels
    col_rows, first = np.unique(c.collision_row, return_index=True)
    events: list[Collision] = []
    for j in first[:MAX_EVENTS].tolist():
        k = int(scanned[c.collision_row[j]])
        r, o = c.collision_geoms[j]
        events.append(
            Collision(
                "robot_environment",
                float(ref.tt[k] + ref.dt_c),
                int(ref.seg[k]),
                _xyz(c.collision_positions[j]),
                f"{r}–{o}",
            )
        )
    return events, len(col_rows)


def _excluded_events(cell: WorkCell, log: ExecutionLog, ref: Reference) -> list[Collision]:
    """Pad contacts on an excluded region (region lookup of every recorded pad contact point)."""
    wp, c = cell.workpiece, log.contacts
    events: list[Collision] = []
    if not (len(c.pad_points) and wp.excluded):
        return events
    allk = c.labels[c.pad_row]
    for name in wp.excluded:
        hit = np.asarray(wp.region_mask(c.pad_points, name, tol_m=0.006), dtype=bool)
        for j in np.flatnonzero(hit)[: MAX_EVENTS - len(events)]:
            k = int(allk[j])
            events.append(
                Collision(
                    "excluded_region",
                    float(ref.tt[k] + ref.dt_c),
                    int(ref.seg[k]),
                    _xyz(c.pad_points[j]),
                    f"{name} (part {c.pad_parts[j]})",
                )
            )
    return events


def _mean_min_max(x: np.ndarray) -> tuple[float, float, float]:
    if not len(x):
        return (float("nan"),) * 3
    return float(x.mean()), float(x.min()), float(x.max())


@dataclass(frozen=True)
class _Figures:
    tracking_mean_m: float
    tracking_max_m: float
    force: tuple[float, float, float]  # mean, min, max of the F/T normal force while moving
    force_solver_mean_n: float
    contact_fraction: float
    in_touch: np.ndarray  # (n,) bool: F/T normal force >= the contact threshold


def _tracking_and_force(
    log: ExecutionLog, ref: Reference, dwell_s: float, contact_threshold_n: float
) -> _Figures:
    """Tracking error (lateral in force mode, full otherwise) and force while moving in contact."""
    mode = ref.force_mode
    moving = mode & ~ref.dwell
    e = ref.position - log.pad_position
    en = np.einsum("ij,ij->i", e, ref.normal)
    lateral = np.linalg.norm(e - en[:, None] * ref.normal, axis=1)
    full = np.linalg.norm(e, axis=1)
    err = np.where(mode, lateral, full)
    err = err[ref.tt > dwell_s]  # after the initial settle
    fn = log.normal_force_n
    in_touch = fn >= contact_threshold_n
    return _Figures(
        tracking_mean_m=float(err.mean()) if len(err) else float("nan"),
        tracking_max_m=float(err.max()) if len(err) else float("nan"),
        force=_mean_min_max(fn[moving]),
        force_solver_mean_n=float(np.nanmean(log.solver_normal_force_n[moving]))
        if moving.any()
        else float("nan"),
        contact_fraction=float(in_touch[moving].mean()) if moving.any() else float("nan"),
        in_touch=in_touch,
    )


def _joint_speed(log: ExecutionLog) -> tuple[float, int, int]:
    """Max over time and joints of |q̇| / the datasheet limit, its joint (1..7) and tick."""
    frac = np.abs(log.joint_velocity) / np.asarray(IIWA14.joint_velocity_rad_s)
    k, j = np.unravel_index(int(np.argmax(frac)), frac.shape)
    return float(frac[k, j]), int(j) + 1, int(k)


def _speed_limits(
    nq: int, fraction: float | None, accel_time_s: float
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Per joint column of the IK solutions (a linear track first: unlimited): the reference's
    speed limit (``fraction`` of the datasheet's) and acceleration limit (that speed in
    ``accel_time_s``); (None, None) for timing from the feed alone."""
    if fraction is None:
        return None, None
    v = np.r_[np.full(nq - ARM_DOF, np.inf), fraction * np.asarray(IIWA14.joint_velocity_rad_s)]
    return v, v / accel_time_s


def retimed_durations(
    ref: Reference,
    joint_velocity: np.ndarray,
    fraction: float,
    *,
    before_s: float = RETIME_BEFORE_S,
    after_s: float = RETIME_AFTER_S,
) -> np.ndarray | None:
    """Segment times for a re-run of ``ref`` whose execution had arm joint speeds
    ``joint_velocity`` (n_tick, 7); None when no joint passed its datasheet speed.

    Each tick's ratio of its fastest joint's share of the datasheet speed to ``fraction``
    (the reference's target share; from 1 to RETIME_MAX_STRETCH) applies from ``before_s`` before the tick
    to ``after_s`` after it; each segment is stretched by the largest ratio over its ticks.
    """
    frac = (np.abs(joint_velocity) / np.asarray(IIWA14.joint_velocity_rad_s)).max(axis=1)
    if not len(frac) or float(frac.max()) <= 1.0:
        return None
    r = np.clip(frac / fraction, 1.0, RETIME_MAX_STRETCH)
    nb = math.ceil(before_s / ref.dt_c)
    na = math.ceil(after_s / ref.dt_c)
    padded = np.pad(r, (na, nb), constant_values=1.0)
    spread = np.lib.stride_tricks.sliding_window_view(padded, na + nb + 1).max(axis=1)
    f = np.ones(len(ref.durations))
    np.maximum.at(f, ref.seg, spread)
    return ref.durations * f


def _feed_achieved(P: np.ndarray, IC: np.ndarray, ref: Reference) -> tuple[float, float, int]:
    """In-contact length over in-contact moving time, the same at the planned feeds (before
    any slow-down for the joints), and the number of slowed segments."""
    if len(P) < 2:
        return float("nan"), float("nan"), 0
    length = np.linalg.norm(np.diff(P, axis=0), axis=1)
    on = IC[:-1] & IC[1:] & (length > 0)
    slowed = int((ref.durations > ref.feed_durations * (1 + 1e-6) + 1e-9).sum())
    t = float(ref.durations[on].sum())
    t0 = float(ref.feed_durations[on].sum())
    L = float(length[on].sum())
    return (L / t if t > 0 else float("nan")), (L / t0 if t0 > 0 else float("nan")), slowed


def contact_ticks(executed: np.ndarray, step: int) -> np.ndarray:
    """Every ``step``-th tick, and the first and last tick of each run of ``executed`` ticks.

    The coverage polyline joins consecutive kept ticks that are both in contact; with every
    ``step``-th tick alone, a run that starts or ends between two kept ticks loses up to
    ``step`` - 1 ticks of travel at each end (on the freeform part, 2 mm at each pass end)."""
    flags = np.asarray(executed, dtype=bool)
    starts = np.flatnonzero(flags & ~np.r_[False, flags[:-1]])
    ends = np.flatnonzero(flags & ~np.r_[flags[1:], False])
    return np.union1d(np.arange(0, len(flags), max(1, int(step))), np.r_[starts, ends])


def _coverage(
    cell: WorkCell,
    log: ExecutionLog,
    ref: Reference,
    executed: np.ndarray,
    target: str,
    feed: float,
    sample_spacing_m: float,
) -> tuple[float, float]:
    # ``feed``: the slowest planned feed (the samples stay <= 2 mm apart)
    """Coverage of ``target`` by the executed in-contact pad positions, one every ~2 mm."""
    samples = cell.dense_samples(sample_spacing_m)
    tmask = np.asarray(samples.mask(target), dtype=bool)
    if not executed.any():
        return 0.0, 0.0
    idx = contact_ticks(executed, max(1, round(0.002 / max(feed * ref.dt_c, 1e-9))))
    return executed_coverage(
        samples, tmask, log.pad_position[idx], executed[idx], pad_radius_m=cell.tool.pad_radius_m
    )


def validate(
    cell: WorkCell,
    path: ToolPath,
    *,
    force_n: float = 10.0,
    feed_m_s: float | None = None,
    target: str | None = None,
    control_hz: float = 62.5,
    contact_threshold_n: float = 1.0,
    dwell_s: float = 0.3,
    end_hold_s: float = END_HOLD_S,
    sample_spacing_m: float = 0.005,
    scan_every: int = 2,
    impedance: ImpedanceGains | None = None,
    force_gains: ForceGains | None = None,
    joint_speed_fraction: float | None = JOINT_SPEED_FRACTION,
    joint_accel_time_s: float = JOINT_ACCEL_TIME_S,
) -> ValidationReport:
    """Execute ``path`` (a planning.ToolPath) with ``force_n`` along the normal and report.

    ``force_n`` must lie in (0, the cell tool's ``max_force_n``]. ``feed_m_s`` defaults to the
    path's ``feed_m_s``. ``target`` (default: the workpiece's default target)
    is the region coverage is measured against. The control period is the whole number of
    physics steps nearest to 1 / ``control_hz`` (62.5 Hz with the 6 ms step: 3 steps, 18 ms).
    Contacts are recorded every ``scan_every`` control periods (2: every 36 ms, 1.8 mm of
    travel at 50 mm/s) and classified after the run. Unreachable poses, collisions and joint
    speeds over the datasheet's are reported (``report.failed_checks``), never raised.
    The reference dwells ``dwell_s`` on each touch-down pose (the force ramps up) and holds
    each lift-off pose ``end_hold_s``, pressing, so the trailing pad reaches the pass end.

    The reference is slowed, segment by segment, where a joint would turn faster than
    ``joint_speed_fraction`` of its datasheet speed or change its speed faster than that speed
    per ``joint_accel_time_s`` (a wrist rocking over a bumpy surface); the report gives the
    feed achieved in contact and the slowed segments. Each segment's feed is the path's
    planned one (`ToolPath.planned_feeds`: slower on tight curvature, `planning.curvature_feed`),
    scaled by ``feed_m_s`` / the path's feed when ``feed_m_s`` is given; the joint_speed check
    holds the achieved in-contact feed to `FEED_KEPT_FRACTION` of the planned one. ``joint_speed_fraction=None`` times the
    path from the feed alone. The joint_speed check is on the simulated joint speeds.
    """
    wall0 = time.perf_counter()
    path = check_path(path)
    opt = _options(
        cell,
        path,
        force_n,
        feed_m_s,
        target,
        control_hz,
        contact_threshold_n,
        dwell_s,
        sample_spacing_m,
        scan_every,
        joint_speed_fraction,
        joint_accel_time_s,
    )
    if not (math.isfinite(end_hold_s) and end_hold_s >= 0.0):
        raise RobotError(f"end_hold_s must be >= 0 s; got {end_hold_s}")
    P, IC = path.positions, path.in_contact
    # unit to the last bit (a ToolPath's are unit to 1e-6): the simulated run is that sensitive,
    # the chair path's lowest contact force moves from 5.1 N to 4.7 N without this
    N = path.normals / np.linalg.norm(path.normals, axis=1, keepdims=True)
    K = len(P)
    # the planned feed of each segment (ToolPath.segment_feed_m_s), scaled to the feed asked
    seg_feed = path.planned_feeds * (opt.feed / path.feed_m_s)
    ik = reach_poses(cell, P, N, q0=cell.q_home, hold_wrist=True)
    bad = np.flatnonzero(~ik.reachable)
    vmax, amax = _speed_limits(ik.q.shape[1], joint_speed_fraction, joint_accel_time_s)
    min_dur: np.ndarray | None = None
    for _ in range(1 + RETIME_RUNS):
        ref = reference(
            P,
            N,
            IC,
            ik.q,
            feed=seg_feed,
            dwell_s=dwell_s,
            control_hz=control_hz,
            dt_sim=float(cell.model.opt.timestep),
            joint_speed_max=vmax,
            joint_accel_max=amax,
            min_durations=min_dur,
            end_hold_s=end_hold_s,
        )
        log = execute(
            cell,
            ref,
            ik.q[0],
            force_n=opt.force_n,
            scan_every=scan_every,
            impedance=impedance,
            force_gains=force_gains,
        )
        if joint_speed_fraction is None or len(P) < 2:
            break
        min_dur = retimed_durations(ref, log.joint_velocity, joint_speed_fraction)
        if min_dur is None:
            break
    col_events, n_col = _collision_events(log, ref)
    excl_events = _excluded_events(cell, log, ref)
    fig = _tracking_and_force(log, ref, dwell_s, contact_threshold_n)
    speed_frac, speed_joint, speed_tick = _joint_speed(log)
    worst_seg = int(ref.seg[speed_tick])
    feed_done, feed_planned, n_slowed = _feed_achieved(P, IC, ref)
    v_min = float(seg_feed.min()) if len(seg_feed) else opt.feed
    cov_f, off = _coverage(
        cell, log, ref, fig.in_touch & ref.force_mode, opt.target, v_min, sample_spacing_m
    )
    seglen = float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum()) if K > 1 else 0.0
    return ValidationReport(
        workpiece=str(cell.workpiece.name),
        target=opt.target,
        tool=cell.tool.name,
        n_poses=K,
        reachable=bool(len(bad) == 0),
        unreachable_indices=tuple(int(i) for i in bad),
        unreachable_positions=tuple(_xyz(P[i]) for i in bad),
        ik_position_error_max_m=float(ik.position_error_m.max()),
        tracking_error_mean_m=fig.tracking_mean_m,
        tracking_error_max_m=fig.tracking_max_m,
        force_commanded_n=opt.force_n,
        force_mean_n=fig.force[0],
        force_min_n=fig.force[1],
        force_max_n=fig.force[2],
        force_mean_contact_solver_n=fig.force_solver_mean_n,
        contact_fraction=fig.contact_fraction,
        excluded_contact=bool(excl_events),
        collision=bool(n_col > 0),
        collisions=tuple(excl_events + col_events),
        n_collision_steps=int(n_col),
        joint_speed_max_fraction=speed_frac,
        joint_speed_worst_joint=speed_joint,
        coverage=cov_f,
        off_target_area_m2=off,
        feed_m_s=opt.feed,
        path_length_m=seglen,
        sim_time_s=log.sim_time_s,
        wall_time_s=float(time.perf_counter() - wall0),
        joint_speed_worst_time_s=float(ref.tt[speed_tick] + ref.dt_c),
        joint_speed_worst_pose=worst_seg,
        joint_speed_worst_move=_move_kind(path, worst_seg),
        joint_speed_limit_fraction=float("nan")
        if joint_speed_fraction is None
        else float(joint_speed_fraction),
        feed_achieved_m_s=feed_done,
        feed_planned_m_s=feed_planned,
        feed_note=path.feed_note,
        slowed_segments=n_slowed,
        execution=log.record,
    )
