"""Torque controllers of the cell: gravity compensation, the person's hand, Cartesian impedance
with normal-force regulation, and the flange F/T sensor read as a contact force.

All work on a :class:`~robot.workcell.WorkCell` in place (``data.ctrl`` / ``data.xfrc_applied``)
with buffers allocated once, because they run inside the simulation loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:
    from robot.workcell import WorkCell

__all__ = [
    "CartesianForceController",
    "FTSensor",
    "ForceGains",
    "HandGains",
    "ImpedanceGains",
    "PadState",
    "gravity_compensation",
    "hand_wrench",
    "pad_state",
    "sensor_contact_force",
]

GRAVITY = np.array([0.0, 0.0, -9.81])
NULLSPACE_EVERY = 4
NULLSPACE_DAMPING = 1e-4  # λ of the damped null-space inverse (JJᵀ + λI)⁻¹


@dataclass(frozen=True)
class PadState:
    """Pad face centre (world), its rotation, and its linear / angular velocity (world)."""

    position: np.ndarray
    rotation: np.ndarray
    velocity: np.ndarray
    omega: np.ndarray

    @property
    def axis(self) -> np.ndarray:
        """Tool axis: out of the pad face (points into the surface when pressing)."""
        return self.rotation[:, 2]


def pad_state(cell: WorkCell, buf: np.ndarray | None = None) -> PadState:
    """Current pad pose and velocity (from the data's latest kinematics)."""
    m, d, site = cell.model, cell.data, cell.ids.pad_site
    vel = np.zeros(6) if buf is None else buf
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, site, vel, 0)
    return PadState(
        position=d.site_xpos[site].copy(),
        rotation=d.site_xmat[site].reshape(3, 3).copy(),
        velocity=vel[3:].copy(),
        omega=vel[:3].copy(),
    )


def gravity_compensation(cell: WorkCell, *, damping_nms: float = 2.0) -> np.ndarray:
    """τ = bias forces (gravity + Coriolis, ``qfrc_bias``) − D·q̇, clipped to the torque limits.

    This is the paper's gravity-compensation mode: the arm floats and a person can move it,
    with joint damping so it comes to rest. Writes ``data.ctrl`` and returns τ.
    """
    ids, d = cell.ids, cell.data
    tau = d.qfrc_bias[ids.dof] - damping_nms * d.qvel[ids.dof]
    np.clip(tau, ids.ctrl_low, ids.ctrl_high, out=tau)
    d.ctrl[ids.actuators] = tau
    return tau


@dataclass(frozen=True)
class HandGains:
    """The person's hand as a spring–damper on the pad (N/m, N·s/m, N·m/rad, N·m·s/rad)."""

    stiffness_n_m: float = 400.0
    damping_ns_m: float = 60.0
    rot_stiffness_nm_rad: float = 8.0
    rot_damping_nms_rad: float = 1.0


def hand_wrench(
    cell: WorkCell,
    target: np.ndarray,
    normal: np.ndarray,
    press_force_n: float,
    gains: HandGains,
    state: PadState,
    *,
    pressing: bool = False,
    target_velocity: np.ndarray | None = None,
) -> np.ndarray:
    """Apply the hand's wrench on the handle (``xfrc_applied``) and return it (6,).

    A spring–damper pulls the pad centre to ``target`` and tilts the tool axis onto
    −``normal``; on top the hand pushes with ``press_force_n`` along −normal. While
    ``pressing`` the spring acts only in the tangent plane, so along the normal the hand
    applies just its press (a person regulates how hard they push, not a depth). The damper
    acts on the pad's velocity relative to the hand's, ``target_velocity`` (default: a hand at
    rest). The handle is on the arm side of the F/T sensor (as on a sanding cell's media
    flange), so the sensor sees the tool's contact, not the hand.
    """
    e = target - state.position
    if pressing:
        e = e - (e @ normal) * normal
    v = state.velocity if target_velocity is None else state.velocity - target_velocity
    f = gains.stiffness_n_m * e - gains.damping_ns_m * v
    f -= press_force_n * normal
    tau = (
        gains.rot_stiffness_nm_rad * _cross(state.axis, -normal)
        - gains.rot_damping_nms_rad * state.omega
    )
    # Move the wrench from the pad point to the handle body's centre of mass, where
    # MuJoCo applies xfrc_applied.
    com = cell.data.xipos[cell.ids.handle_body]
    tau += _cross(state.position - com, f)
    w = cell.data.xfrc_applied[cell.ids.handle_body]
    w[:3] = f
    w[3:] = tau
    return w.copy()


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # numpy.cross is general (broadcasting, axis moves) and ~10x slower for one 3-vector pair.
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def sensor_contact_force(cell: WorkCell) -> np.ndarray:
    """Contact force on the tool (world frame, N) from the flange F/T sensor.

    MuJoCo's force sensor gives the force the flange exerts on the tool, in the sensor frame.
    Rotating it to the world and removing the tool's known weight (the usual tool-load
    compensation of an F/T sensor) leaves the external force on the tool; the tool's own
    acceleration term m·a is neglected (under 0.1 N at sanding accelerations).
    """
    ids, d = cell.ids, cell.data
    f_site = d.sensordata[ids.ft_force_adr : ids.ft_force_adr + 3]
    R = d.site_xmat[ids.ft_site].reshape(3, 3)
    return -cell.tool.mass_kg * GRAVITY - R @ f_site


@dataclass(frozen=True)
class ImpedanceGains:
    """Cartesian impedance of the pad (translation / rotation) and the null-space posture."""

    stiffness_n_m: float = 2500.0
    damping_ns_m: float = 120.0
    rot_stiffness_nm_rad: float = 60.0
    # 4 N·m·s/rad: at 1.5 the pad's tilt rang in contact wherever the path's normal turned
    # (a reconstructed seat: 10-25 deg between poses 12 mm apart), and the arm joints
    # overshot the reference's speeds by 1.6x and more (A4/A5 past their datasheet limits;
    # `surfstudy pipeline` chair paths, seeds 0-3, slowed reference: max |q̇|/limit
    # 0.88-1.02 -> 0.62-0.71). The explicit damping is held over a control period: 9 chatters.
    rot_damping_nms_rad: float = 4.0
    # About the tool axis (no stiffness there: a round pad is symmetric), the former 1.5: 4
    # made A7 chatter at 4x its speed limit when the sander body caught a protector's edge.
    axial_damping_nms_rad: float = 1.5
    # About the tool axis a weak spring toward the reference's spin (the IK solution's): with
    # none, the spin had no stiffness at all (the posture spring is projected out of every
    # task direction, the spin included), so a contact's friction torque turned A7 freely
    # (1.95 x its speed limit on the test object's dome). The error is linearised through
    # the Jacobian, zᵀ·J_rot·(q_ref − q).
    axial_stiffness_nm_rad: float = 5.0
    posture_stiffness_nm_rad: float = 30.0
    posture_damping_nms_rad: float = 4.0
    # The pad's damping (translation, tilt, spin, the contact's normal damping) applied
    # implicitly over the control period (see CartesianForceController._add_implicit_damping);
    # False: the explicit damping wrench of the period's first instant, held (the former rule,
    # which made A6 chatter at 1.2-2.9 x its speed limit on the test object's detail pad).
    implicit_damping: bool = True


@dataclass(frozen=True)
class ForceGains:
    """PI on the normal force error, and the normal damping while pressing."""

    kp: float = 0.6
    ki: float = 8.0
    damping_ns_m: float = 80.0
    integral_limit_n: float = 15.0


def index_of(idx: np.ndarray) -> slice | np.ndarray:
    """A slice for a contiguous ascending index array (so indexing gives a view), else the array."""
    i = np.asarray(idx, dtype=np.intp)
    if len(i) and np.array_equal(i, np.arange(i[0], i[0] + len(i))):
        return slice(int(i[0]), int(i[0]) + len(i))
    return i


class FTSensor:
    """The flange F/T sensor read as the contact force on the tool (see
    :func:`sensor_contact_force`), bound once to the cell's data for use in control loops.

    Same quantity as :func:`sensor_contact_force`, in plain floats: at one call per control
    period, numpy's per-call overhead on 3-vectors costs more than the arithmetic.
    """

    def __init__(self, cell: WorkCell) -> None:
        ids, d = cell.ids, cell.data
        # Views into MjData (its buffers are allocated once; mj_resetData does not move them).
        self._f = d.sensordata[ids.ft_force_adr : ids.ft_force_adr + 3]
        self._R = d.site_xmat[ids.ft_site]
        self._load = (-cell.tool.mass_kg * GRAVITY).tolist()

    def force_world(self) -> tuple[float, float, float]:
        """External force on the tool, world frame (N): −m·g − R·f_sensor."""
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._R.tolist()
        fx, fy, fz = self._f.tolist()
        lx, ly, lz = self._load
        return (
            lx - (r00 * fx + r01 * fy + r02 * fz),
            ly - (r10 * fx + r11 * fy + r12 * fz),
            lz - (r20 * fx + r21 * fy + r22 * fz),
        )

    def normal_force(self, normal: tuple[float, float, float]) -> float:
        """The contact force along ``normal`` (a unit 3-vector), N."""
        gx, gy, gz = self.force_world()
        nx, ny, nz = normal
        return gx * nx + gy * ny + gz * nz


class CartesianForceController:
    """Cartesian impedance on the pad with force regulation along the surface normal.

    Tangentially (and in all directions off contact) a spring–damper pulls the pad to the
    reference; along the normal, in contact mode, the pad is pushed with the commanded force
    plus a PI correction on the measured normal force (F/T sensor). The tool axis is held on
    −normal by a rotational spring. A joint-space posture spring toward the IK solution acts in
    the null space of the pad Jacobian. τ = Jᵀ·w + N·τ_posture + bias forces.
    """

    def __init__(
        self, cell: WorkCell, imp: ImpedanceGains | None = None, force: ForceGains | None = None
    ) -> None:
        self.cell = cell
        self.imp = imp or ImpedanceGains()
        self.fg = force or ForceGains()
        m, d, ids = cell.model, cell.data, cell.ids
        nv = m.nv
        self._J = np.zeros((6, nv))
        self._jp = self._J[:3]
        self._jr = self._J[3:]
        self._vel = np.zeros(6)
        self._wrench = np.zeros(6)
        # Cholesky factor of JJᵀ + λI (MuJoCo's mju_cholFactor / mju_cholSolve: a 6×6 factor
        # and solve cost a few µs, numpy.linalg.inv's checks and dispatch ~20 µs).
        self._L = np.eye(6)
        self._lam = NULLSPACE_DAMPING * np.eye(6)
        self._z = np.zeros(6)
        self._tick = 0
        self.integral = 0.0
        # Buffers and views bound once: the loop then does no fancy indexing or allocation
        # beyond the small matrix products.
        n = len(ids.dof)
        self._t0 = np.zeros(n)
        self._tmp = np.zeros(n)
        self._tau = np.zeros(n)
        self._y = np.zeros(6)
        self._dof = index_of(ids.dof)
        self._qadr = index_of(ids.qpos)
        self._act = index_of(ids.actuators)
        self._jdof = self._J[:, self._dof]  # a view when the robot's dofs are contiguous
        # Views when the robot's qpos / dof addresses are contiguous (the generated model's case).
        self._jview = isinstance(self._dof, slice) and isinstance(self._qadr, slice)
        self._qpos = d.qpos[self._qadr]
        self._qvel = d.qvel[self._dof]
        self._bias = d.qfrc_bias[self._dof]
        self._xpos = d.site_xpos[ids.pad_site]
        self._xmat = d.site_xmat[ids.pad_site]
        self._site = int(ids.pad_site)
        self._objtype = int(mujoco.mjtObj.mjOBJ_SITE)
        self._lo, self._hi = ids.ctrl_low, ids.ctrl_high
        self._ctrl = d.ctrl[self._act] if isinstance(self._act, slice) else None
        self._M = np.zeros((nv, nv))
        self._A = np.zeros((n, n))
        self._D = np.zeros((n, n))
        self._x = np.zeros(n)
        self._taud = np.zeros(n)

    def _add_implicit_damping(
        self,
        J: np.ndarray,
        qd: np.ndarray,
        normal: tuple[float, float, float] | None,
        dt: float,
    ) -> None:
        """The pad's damping as joint torques that stay stable over the held control period.

        The Cartesian damping C (tangential / normal translation, tilt / spin rotation) is
        D = Jᵀ·C·J in joint space. Applied explicitly, τ = −D·q̇ of the period's first instant
        is held for the whole period dt; where dt·eig(M⁻¹D) > 2 (the wrist's small inertia
        under the 120 N·s/m pad damping: 2.3-2.9 at the 18 ms period) each period overshoots
        the last, and the joints chatter. Backward Euler, τ = −D·(M + dt·D)⁻¹·M·q̇ (the damping
        of the velocity at the period's end, as MuJoCo integrates joint damping), damps every
        mode without overshoot and equals −D·q̇ as dt → 0.
        """
        imp, m, d = self.imp, self.cell.model, self.cell.data
        jp, jr = J[:3], J[3:]
        z = self._xmat[2::3]  # the tool axis (third column of the site's rotation)
        c, cr, ca = imp.damping_ns_m, imp.rot_damping_nms_rad, imp.axial_damping_nms_rad
        D = self._D
        np.dot(jp.T, jp, out=D)
        D *= c
        D += cr * (jr.T @ jr)
        jz = z @ jr
        D += (ca - cr) * np.outer(jz, jz)
        if normal is not None:
            jn = np.asarray(normal) @ jp
            D += (self.fg.damping_ns_m - c) * np.outer(jn, jn)
        mujoco.mj_fullM(m, d, self._M)
        Ma = (
            self._M[self._dof, self._dof]
            if isinstance(self._dof, slice)
            else (self._M[np.ix_(self._dof, self._dof)])
        )
        A = self._A
        np.multiply(D, dt, out=A)
        A += Ma
        mujoco.mju_cholFactor(A, 0.0)
        y = Ma @ qd
        mujoco.mju_cholSolve(self._x, A, y)
        np.dot(D, self._x, out=self._taud)
        self._taud *= -1.0

    def reset(self) -> None:
        self.integral = 0.0
        self._tick = 0

    def __call__(
        self,
        p_ref: np.ndarray | tuple[float, float, float],
        n_ref: np.ndarray | tuple[float, float, float],
        q_ref: np.ndarray,
        force_n: float,
        in_contact: bool,
        measured_normal_n: float,
        dt: float,
    ) -> np.ndarray:
        """Compute and write the joint torques for one control period; returns τ."""
        # Hand-unrolled small-vector algebra: this runs once per control period, and numpy's
        # generic cross/pinv cost more than the physics step at these sizes.
        imp, fg, d, m = self.imp, self.fg, self.cell.data, self.cell.model
        mujoco.mj_jacSite(m, d, self._jp, self._jr, self._site)
        mujoco.mj_objectVelocity(m, d, self._objtype, self._site, self._vel, 0)
        # Plain floats for the 3-vector algebra (numpy's per-call overhead on 3-element arrays
        # is larger than the arithmetic).
        wx, wy, wz, vx, vy, vz = self._vel.tolist()
        px, py, pz = self._xpos.tolist()
        rx, ry, rz = p_ref.tolist() if isinstance(p_ref, np.ndarray) else p_ref
        nx, ny, nz = n_ref.tolist() if isinstance(n_ref, np.ndarray) else n_ref
        ex, ey, ez = rx - px, ry - py, rz - pz
        k, c = imp.stiffness_n_m, imp.damping_ns_m
        if in_contact:
            en = ex * nx + ey * ny + ez * nz
            err = force_n - measured_normal_n
            self.integral = min(
                max(self.integral + fg.ki * err * dt, -fg.integral_limit_n), fg.integral_limit_n
            )
            # tangential spring–damper, and along the normal the commanded push + PI + damping
            # (the velocity damping, tangential c and normal fg.damping_ns_m, comes below)
            push = force_n + fg.kp * err + self.integral
            fx = k * (ex - en * nx) - push * nx
            fy = k * (ey - en * ny) - push * ny
            fz = k * (ez - en * nz) - push * nz
        else:
            self.integral = 0.0
            fx, fy, fz = k * ex, k * ey, k * ez
        _, _, zx, _, _, zy, _, _, zz = self._xmat.tolist()
        # tilt = z × (−n): rotation that brings the tool axis onto the inward normal.
        # Damping: the tilt rate (ω off the tool axis) with rot_damping, the spin about the
        # axis (ω·z) with the smaller axial damping (little inertia turns there: A7 and the tool).
        kr, cr = imp.rot_stiffness_nm_rad, imp.rot_damping_nms_rad
        if self._jview:
            J, q, qd, bias = self._jdof, self._qpos, self._qvel, self._bias
        else:
            J, q = self._J[:, self._dof], d.qpos[self._qadr]
            qd, bias = d.qvel[self._dof], d.qfrc_bias[self._dof]
        t0, tmp = self._t0, self._tmp
        np.subtract(q_ref, q, out=t0)
        spin = 0.0
        if imp.axial_stiffness_nm_rad:
            gx, gy, gz = (J[3:] @ t0).tolist()  # rotation toward the reference posture
            spin = imp.axial_stiffness_nm_rad * (gx * zx + gy * zy + gz * zz)
        wr = self._wrench
        wr[:] = (
            fx,
            fy,
            fz,
            kr * (zz * ny - zy * nz) + spin * zx,
            kr * (zx * nz - zz * nx) + spin * zy,
            kr * (zy * nx - zx * ny) + spin * zz,
        )
        if imp.implicit_damping:
            self._add_implicit_damping(J, qd, (nx, ny, nz) if in_contact else None, dt)
        else:
            # explicit: the damping wrench of the velocity at the period's start, held
            ca, cn = imp.axial_damping_nms_rad, fg.damping_ns_m
            sz = (cr - ca) * (wx * zx + wy * zy + wz * zz)
            if in_contact:
                vn = (cn - c) * (vx * nx + vy * ny + vz * nz)
                wr[:3] -= (c * vx + vn * nx, c * vy + vn * ny, c * vz + vn * nz)
            else:
                wr[:3] -= (c * vx, c * vy, c * vz)
            wr[3:] -= (cr * wx - sz * zx, cr * wy - sz * zy, cr * wz - sz * zz)
        # τ₀ = Kq·(q_ref − q) − Dq·q̇, in place (t0 holds q_ref − q).
        t0 *= imp.posture_stiffness_nm_rad
        np.multiply(qd, imp.posture_damping_nms_rad, out=tmp)
        t0 -= tmp
        # Null-space projection of the posture torque, (I − Jᵀ(JJᵀ + λI)⁻¹J)·τ₀ (damped,
        # dynamically inconsistent: enough to keep the elbow near the IK posture).
        # The Jacobian changes little between control periods: the 6×6 inverse is refreshed
        # every NULLSPACE_EVERY periods (the posture torque is a weak secondary task).
        L = self._L
        if self._tick % NULLSPACE_EVERY == 0:
            np.dot(J, J.T, out=L)
            L += self._lam
            mujoco.mju_cholFactor(L, 0.0)
        self._tick += 1
        y, z = self._y, self._z
        np.dot(J, t0, out=y)
        mujoco.mju_cholSolve(z, L, y)  # (JJᵀ + λI)⁻¹·J·τ₀
        wr -= z
        tau = self._tau
        np.dot(wr, J, out=tau)  # Jᵀ·(w − (JJᵀ+λI)⁻¹J·τ₀)
        tau += t0
        if imp.implicit_damping:
            tau += self._taud
        tau += bias
        np.maximum(tau, self._lo, out=tau)
        if self._ctrl is not None:
            np.minimum(tau, self._hi, out=self._ctrl)
            return self._ctrl.copy()
        np.minimum(tau, self._hi, out=tau)
        d.ctrl[self._act] = tau
        return tau.copy()
