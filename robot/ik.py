"""Inverse kinematics of the pad pose for reachability checks (mink, joint limits as QP bounds).

The pad pose is a position on the surface and the tool axis along the inward normal; the
rotation about the tool axis is free (a round pad is symmetric), so the orientation task
weights only the two tilt components. mink (differential IK as a QP, daqp solver) keeps every
iterate inside the joint limits, so a converged solution is within limits by construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mink
import numpy as np

from robot.arm import ARM_DOF, IIWA14
from robot.errors import RobotError
from robot.placement import D_MAX_M, target_samples, wrist_offset_m
from robot.workcell import WorkCell
from workpieces import as_points

__all__ = [
    "IKResult",
    "home_configuration",
    "pad_rotation",
    "reach_poses",
    "solve_pose",
    "steadiest_choice",
    "wrist_posture",
]

POS_TOL_M = 1e-3
POSTURE_COST = 1e-2
ANG_TOL_RAD = np.deg2rad(1.0)
#: A posture whose wrist is bent less than this (|A6|, rad) is near the wrist singularity
#: (at A6 = 0 the axes of A5 and A7 align): a tool axis passing near the forearm's turns A5
#: arbitrarily fast. On the test object's dome the arm, folded on a pedestal, homes with
#: A6 = -0.23 rad; its path IK crossed A6 = 0, A5 flipped 1.6 rad within one 5 mm segment
#: and the executed A6 ran at 2.3x its datasheet speed.
WRIST_BEND_MIN_RAD = 0.5
#: ... so `wrist_posture` pulls such a wrist to this bend (the way it already leans), with
#: WRIST_POSTURE_COST on A6 instead of POSTURE_COST.
WRIST_BEND_RAD = 1.0
WRIST_POSTURE_COST = 1e-1
#: A joint step between consecutive poses larger than STEP_MIN_RAD and than STEP_PER_M x the
#: segment's length is re-solved pulled toward the previous solution: at the dome's planned
#: 0.027 m/s, 40 rad/m turns A4 at 1.1 rad/s (its datasheet: 1.31 rad/s); the pull toward
#: home jumped 1.2-1.4 rad within 5 mm segments (240-300 rad/m).
STEP_MIN_RAD = 0.2
STEP_PER_M = 40.0


@dataclass(frozen=True)
class IKResult:
    """Joint solutions of a pose sequence and how well each reached its pose."""

    q: np.ndarray  # (K, nq) robot joint values (track first if present)
    position_error_m: np.ndarray  # (K,)
    angle_error_rad: np.ndarray  # (K,) between the tool axis and the inward normal
    reachable: np.ndarray  # (K,) bool: within POS_TOL_M and ANG_TOL_RAD, inside joint limits


def pad_rotation(normal: np.ndarray, x_hint: np.ndarray | None = None) -> np.ndarray:
    """Rotation whose z axis is −normal (pad facing the surface); x from ``x_hint``."""
    # Plain floats: this runs once per pose of every path, and numpy.cross / norm on single
    # 3-vectors cost several times the arithmetic.
    zx, zy, zz = (-np.asarray(normal, dtype=float)).tolist()
    ln = math.sqrt(zx * zx + zy * zy + zz * zz)
    zx, zy, zz = zx / ln, zy / ln, zz / ln
    hx, hy, hz = (1.0, 0.0, 0.0) if x_hint is None else np.asarray(x_hint, dtype=float).tolist()
    dot = hx * zx + hy * zy + hz * zz
    xx, xy, xz = hx - zx * dot, hy - zy * dot, hz - zz * dot
    if math.sqrt(xx * xx + xy * xy + xz * xz) < 1e-6:
        xx, xy, xz = -zx * zy, 1.0 - zy * zy, -zz * zy
    lx = math.sqrt(xx * xx + xy * xy + xz * xz)
    xx, xy, xz = xx / lx, xy / lx, xz / lx
    yx, yy, yz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx  # z × x
    return np.array([[xx, yx, zx], [xy, yy, zy], [xz, yz, zz]])


class _Solver:
    """A mink configuration + tasks bound to one cell (separate MjData: the sim is untouched)."""

    def __init__(self, cell: WorkCell, hold_wrist: bool = False) -> None:
        self.cell = cell
        self.model = cell.model
        self.config = mink.Configuration(cell.model)
        self.task = mink.FrameTask(
            "pad_site", "site", position_cost=1.0, orientation_cost=(0.3, 0.3, 0.0)
        )
        # Weak pull toward the home posture (elbow up, away from the table and the part's
        # edge); none on the linear track, whose position the pad pose decides.
        cost = np.full(cell.model.nv, POSTURE_COST)
        if cell.has_track:
            cost[cell.ids.dof[0]] = 0.0
        q_ref = self.config.q.copy()
        q_ref[cell.ids.qpos] = cell.q_home
        if hold_wrist:
            posture, bent = wrist_posture(cell.q_home)
            q_ref[cell.ids.qpos] = posture
            if bent:
                cost[cell.ids.dof[-2]] = WRIST_POSTURE_COST  # A6: the arm's last but one
        self.posture = mink.PostureTask(cell.model, cost=cost)
        self.q_ref = q_ref
        self.limits = [mink.ConfigurationLimit(cell.model, gain=0.95)]
        self.qadr = cell.ids.qpos
        self.site = cell.ids.pad_site

    def errors(self, position: np.ndarray, normal: np.ndarray) -> tuple[float, float]:
        d = self.config.data
        px, py, pz = (d.site_xpos[self.site] - position).tolist()
        _, _, zx, _, _, zy, _, _, zz = d.site_xmat[self.site].tolist()  # z: the tool axis
        nx, ny, nz = normal.tolist()
        c = -(zx * nx + zy * ny + zz * nz)
        return math.sqrt(px * px + py * py + pz * pz), math.acos(min(max(c, -1.0), 1.0))

    def solve(
        self,
        position: np.ndarray,
        normal: np.ndarray,
        q0: np.ndarray,
        iters: int,
        follow: bool = False,
    ) -> tuple[np.ndarray, float, float]:
        q = self.config.q.copy()
        q[self.qadr] = q0
        self.config.update(q)
        # follow: the pull is toward the warm start (the previous pose's solution), so the
        # null space (the elbow, A5 / A7 at a straight wrist) stays where it was
        self.posture.set_target(self.q_ref if self.cell.q_home.any() and not follow else q)
        z_now = self.config.data.site_xmat[self.site].reshape(3, 3)[:, 0]
        R = pad_rotation(normal, z_now)
        self.task.set_target(
            mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(R), position)
        )
        pe, ae = self.errors(position, normal)
        # With the posture pull first; if that leaves the pose short of tolerance (a far,
        # stretched pose where the pull competes with the task), finish on the pose alone.
        for tasks in ([self.task, self.posture], [self.task]):
            for _ in range(iters):
                if pe < 0.2 * POS_TOL_M and ae < 0.2 * ANG_TOL_RAD:
                    break
                v = mink.solve_ik(self.config, tasks, 1.0, "daqp", damping=1e-4, limits=self.limits)
                self.config.integrate_inplace(v, 1.0)
                pe, ae = self.errors(position, normal)
            if pe <= POS_TOL_M and ae <= ANG_TOL_RAD:
                break
        return self.config.q[self.qadr].copy(), pe, ae


def wrist_posture(q: np.ndarray) -> tuple[np.ndarray, bool]:
    """``q`` (robot joints, A6 second from last) with its wrist bent to WRIST_BEND_RAD when
    it is bent less than WRIST_BEND_MIN_RAD (the way it leans; + at 0), and whether it was."""
    out = np.array(q, dtype=float)
    a6 = float(out[-2])
    if abs(a6) >= WRIST_BEND_MIN_RAD:
        return out, False
    out[-2] = math.copysign(WRIST_BEND_RAD, a6)
    return out, True


def _check(positions: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    p = as_points(positions, "positions", error=RobotError)
    n = as_points(normals, "normals", error=RobotError)
    if n.shape != p.shape:
        raise RobotError(f"normals must have the shape of positions {p.shape}; got {n.shape}")
    ln = np.linalg.norm(n, axis=1)
    if (ln < 1e-9).any():
        raise RobotError(
            f"normals must be non-zero; zero at indices {np.flatnonzero(ln < 1e-9)[:10].tolist()}"
        )
    return p, n / ln[:, None]


def reach_poses(
    cell: WorkCell,
    positions: np.ndarray,
    normals: np.ndarray,
    *,
    q0: np.ndarray | None = None,
    iters: int = 30,
    hold_wrist: bool = False,
) -> IKResult:
    """IK for each pad pose in order, warm-started from the previous solution.

    A pose that fails is reported, and the next pose restarts from the last good solution.
    The posture pull is toward the home posture; where that makes a joint step larger than
    STEP_MIN_RAD and STEP_PER_M x the segment's length, the pose is re-solved pulled toward
    the previous solution instead (the pull toward home snaps the null space back where it
    changes: dome seed 12, A5 -1.41 -> 0.01 within 4.8 mm as A6 reached 0). With
    ``hold_wrist`` the path is also solved pulled toward the home's `wrist_posture` (a wrist
    near its singularity bent away from it, and held there), and each pose's solution is
    chosen between the two by `steadiest_choice` (every pose reached first, then the least
    squared joint step, in seconds at the datasheet speed, per length; STRAIGHT_WRIST_COST per
    pose of a nearly straight wrist): a held wrist may instead switch the arm to its mirror
    branch (A3 + pi, -A4, A5 + pi: dome seed 8, A4 +1.9 -> -1.95 between two poses).
    """
    p, n = _check(positions, normals)
    tracks = [_reach(cell, p, n, q0, iters, False)]
    if hold_wrist and wrist_posture(cell.q_home)[1]:
        tracks.append(_reach(cell, p, n, q0, iters, True))
    if len(tracks) == 1:
        return tracks[0]
    q = np.stack([t.q for t in tracks], axis=1)
    pick = steadiest_choice(
        q,
        np.stack([t.reachable for t in tracks], axis=1),
        np.linalg.norm(np.diff(p, axis=0), axis=1),
        pose_cost=np.where(np.abs(q[:, :, -2]) < WRIST_BEND_MIN_RAD, STRAIGHT_WRIST_COST, 0.0),
        joint_speed=np.r_[
            np.full(q.shape[2] - ARM_DOF, np.inf), np.asarray(IIWA14.joint_velocity_rad_s)
        ],
    )
    rows = np.arange(len(p))

    def take(name: str) -> np.ndarray:
        return np.stack([getattr(t, name) for t in tracks], axis=1)[rows, pick]

    return IKResult(
        q=take("q"),
        position_error_m=take("position_error_m"),
        angle_error_rad=take("angle_error_rad"),
        reachable=take("reachable"),
    )


#: A pose left unreached costs as much as this squared joint step per metre (rad^2 / m):
#: more than any step a path of poses within reach makes.
UNREACHED_COST = 1e6
#: ... and a pose whose wrist is bent less than WRIST_BEND_MIN_RAD this much (with
#: ``hold_wrist``; steps in seconds at the datasheet speed): as much as a 0.2 rad step of
#: A4 within a 5 mm segment, so the held wrist is kept unless the free one is steadier.
STRAIGHT_WRIST_COST = 2.0
#: Segments shorter than this (a touch-down turning the tool in place) count as this long.
MIN_SEGMENT_M = 1e-3


def steadiest_choice(
    q: np.ndarray,
    reachable: np.ndarray,
    seg_len_m: np.ndarray,
    pose_cost: np.ndarray | None = None,
    joint_speed: np.ndarray | None = None,
) -> np.ndarray:
    """Index of the candidate joint solution to take at each pose (dynamic programming).

    ``q`` (K, T, nq) holds T candidate solutions per pose, ``reachable`` (K, T) whether each
    reaches its pose, ``seg_len_m`` (K-1,) the length of each segment. The choice minimises
    the sum over segments of (largest joint step)^2 / length (the squared joint speed at a
    fixed feed, integrated over the path: a jump within a short segment costs most), plus
    UNREACHED_COST per pose left unreached, plus ``pose_cost`` (K, T) when given; ties go
    to the lower candidate index. With ``joint_speed`` (nq,), each joint's step counts in
    seconds at that speed (inf: not counted), so the joint slowest to follow decides.
    """
    q = np.asarray(q, dtype=float)
    reachable = np.asarray(reachable, dtype=bool)
    if q.ndim != 3:
        raise RobotError(f"q must be (K, T, nq) candidate joint solutions; got shape {q.shape}")
    K, T = q.shape[:2]
    if reachable.shape != (K, T):
        raise RobotError(
            f"reachable must have shape {(K, T)} (poses, candidates) of q; got {reachable.shape}"
        )
    if np.shape(seg_len_m) != (K - 1,):
        raise RobotError(
            f"seg_len_m must have shape {(K - 1,)} (one per segment); got {np.shape(seg_len_m)}"
        )
    extra = np.zeros((K, T)) if pose_cost is None else np.asarray(pose_cost, dtype=float)
    if extra.shape != (K, T):
        raise RobotError(f"pose_cost must have shape {(K, T)} of reachable; got {extra.shape}")
    own = np.where(reachable, 0.0, UNREACHED_COST) + extra
    if joint_speed is not None:
        speed = np.asarray(joint_speed, dtype=float)
        if speed.shape != q.shape[2:] or not (speed > 0).all():
            raise RobotError(
                f"joint_speed must be {q.shape[2]} positive speeds (one per joint of q); "
                f"got {speed.tolist()}"
            )
        q = q / speed
    length = np.maximum(np.asarray(seg_len_m, dtype=float), MIN_SEGMENT_M)
    cost = own[0]
    back = np.zeros((K, T), dtype=int)
    for k in range(1, K):
        step = np.abs(q[k][None, :, :] - q[k - 1][:, None, :]).max(axis=2)  # (from, to)
        total = cost[:, None] + step**2 / length[k - 1]
        back[k] = np.argmin(total, axis=0)
        cost = total[back[k], np.arange(T)] + own[k]
    pick = np.zeros(K, dtype=int)
    pick[-1] = int(np.argmin(cost))
    for k in range(K - 1, 0, -1):
        pick[k - 1] = back[k, pick[k]]
    return pick


def _reach(
    cell: WorkCell,
    p: np.ndarray,
    n: np.ndarray,
    q0: np.ndarray | None,
    iters: int,
    hold_wrist: bool,
    follow: bool = False,
) -> IKResult:
    s = _Solver(cell, hold_wrist)
    q_prev = cell.q_home.copy() if q0 is None else np.asarray(q0, dtype=float)
    K = len(p)
    Q = np.zeros((K, len(cell.ids.qpos)))
    pe = np.zeros(K)
    ae = np.zeros(K)
    for k in range(K):
        q, pe[k], ae[k] = s.solve(p[k], n[k], q_prev, iters, follow)
        if pe[k] > POS_TOL_M or ae[k] > ANG_TOL_RAD:
            # A far jump (new pass, far pose): retry once from home before giving up.
            starts = [cell.q_home] + ([s.q_ref[s.qadr]] if hold_wrist else [])
            for start in starts:  # with hold_wrist also from the bent wrist posture
                if pe[k] <= POS_TOL_M and ae[k] <= ANG_TOL_RAD:
                    break
                q2, pe2, ae2 = s.solve(p[k], n[k], start, 3 * iters)
                if pe2 + ae2 < pe[k] + ae[k]:
                    q, pe[k], ae[k] = q2, pe2, ae2
        elif k and not follow:
            # A jump within a short segment (the pull toward the posture snapping the null
            # space over): re-solve pulled toward the previous solution; keep the smaller step.
            step = float(np.abs(q - q_prev).max())
            if step > max(STEP_MIN_RAD, STEP_PER_M * float(np.linalg.norm(p[k] - p[k - 1]))):
                q2, pe2, ae2 = s.solve(p[k], n[k], q_prev, iters, True)
                if pe2 <= POS_TOL_M and ae2 <= ANG_TOL_RAD and np.abs(q2 - q_prev).max() < step:
                    q, pe[k], ae[k] = q2, pe2, ae2
        Q[k] = q
        if pe[k] <= POS_TOL_M and ae[k] <= ANG_TOL_RAD:
            q_prev = q
    lo, hi = cell.ids.q_low, cell.ids.q_high
    inside = ((Q >= lo - 1e-9) & (Q <= hi + 1e-9)).all(axis=1)
    ok = (pe <= POS_TOL_M) & (ae <= ANG_TOL_RAD) & inside
    return IKResult(q=Q, position_error_m=pe, angle_error_rad=ae, reachable=ok)


def solve_pose(
    cell: WorkCell,
    position: np.ndarray,
    normal: np.ndarray,
    *,
    q0: np.ndarray | None = None,
    iters: int = 100,
) -> IKResult:
    """IK of a single pad pose (see :func:`reach_poses`)."""
    return reach_poses(
        cell, np.reshape(position, (1, 3)), np.reshape(normal, (1, 3)), q0=q0, iters=iters
    )


def _seed(cell: WorkCell) -> np.ndarray:
    # Elbow up, reaching along the base's x axis, tool pointing down: the pitch joints
    # (A2, −A4, A6) sum to π.
    arm = np.array([0.0, 0.4, 0.0, -1.6, 0.0, 1.14, 0.0])
    if cell.has_track:
        return np.concatenate([[0.0], arm])
    return arm


def home_configuration(
    cell: WorkCell, *, target: str | None = None, height_m: float = 0.08
) -> np.ndarray:
    """Joints that put the pad ``height_m`` above the centre of ``target`` (default: the
    workpiece's default target), facing down.

    A RobotError when the robot's base cannot reach it says how far the pose is from the
    shoulder and what to change.
    """
    wp = cell.workpiece
    target = wp.default_target if target is None else target
    pts, nrm = target_samples(wp, targets=(target,))
    c = pts.mean(axis=0)
    i = int(np.argmin(np.linalg.norm(pts - c, axis=1)))
    p, n = pts[i], nrm[i]
    seed = _seed(cell)
    if cell.has_track:
        seed[0] = float(
            np.clip(p[0] - cell.base_pose.xyz[0], cell.ids.q_low[0], cell.ids.q_high[0])
        )
    res = solve_pose(cell, p + n * height_m, n, q0=seed, iters=200)
    if not res.reachable[0]:
        raise RobotError(_home_failure(cell, target, p, n, height_m, res))
    return res.q[0]


def _home_failure(
    cell: WorkCell, target: str, p: np.ndarray, n: np.ndarray, height_m: float, res: IKResult
) -> str:
    """The unreachable home pose in the user's terms: where, how far, and what to change."""
    wrist = p + n * (height_m + wrist_offset_m(cell.tool))
    bx, by, bz = cell.base_pose.xyz
    shoulder = np.array([bx, by, bz + IIWA14.d_base_shoulder_m])
    d = wrist - shoulder
    if cell.has_track:
        d[0] = 0.0  # the carriage follows x
    dist = float(np.linalg.norm(d))
    far = (
        f"{dist - D_MAX_M:.3f} m beyond the arm's {D_MAX_M:.2f} m reach"
        if dist > D_MAX_M
        else f"{dist:.3f} m from the shoulder (the arm reaches {D_MAX_M:.2f} m)"
    )
    track = (
        ""
        if cell.has_track
        else ", put the arm on a linear track (BasePose(..., track_m=(x_min, x_max)))"
    )
    return (
        f"the robot at {cell.base_pose} cannot reach the pad pose above the target centre "
        f"of {target!r} at {np.round(p, 3).tolist()} (position error "
        f"{res.position_error_m[0]:.4f} m): its wrist would be {far}. To change: move the "
        f"base_pose or the workpiece closer{track}, choose another target region "
        "(known targets: " + ", ".join(cell.workpiece.targets) + "), or pass base_pose=None to "
        "let the cell choose a placement"
    )
