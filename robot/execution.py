"""Running a reference on the simulated arm: the control loop and what it logs.

The loop only steps, controls and copies: contacts are recorded raw and classified after the
run in one vectorised pass (ContactRecorder / ContactLog), so a validation costs little more
than the physics. Every ``record_every``-th tick it also copies the joint positions and the
pad's orientation into preallocated buffers: the `ExecutionRecord` a replay draws the arm from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from robot.arm import ARM_DOF
from robot.contacts import ContactLog, ContactRecorder
from robot.controllers import (
    CartesianForceController,
    ForceGains,
    FTSensor,
    ImpedanceGains,
    index_of,
)
from robot.reference import Reference
from robot.report import ExecutionRecord
from robot.workcell import WorkCell

__all__ = ["RECORD_HZ", "ExecutionLog", "execute", "record_stride"]

#: the executed states are recorded at the control rate divided by the whole number that
#: brings it to at most this many frames per simulated second (62.5 Hz control: every 3rd
#: tick, 20.8 Hz)
RECORD_HZ = 30.0


def record_stride(
    n_tick: int, control_hz: float, max_frames: int = ExecutionRecord.MAX_FRAMES
) -> int:
    """Ticks per recorded frame: at most RECORD_HZ frames a second and ``max_frames`` in all."""
    return max(1, math.ceil(control_hz / RECORD_HZ), math.ceil(n_tick / max_frames))


@dataclass(frozen=True)
class ExecutionLog:
    """Per control tick: pad position after the tick's steps, F/T normal force, arm joint speeds;
    the contacts of every ``scan_every``-th tick."""

    pad_position: np.ndarray  # (n, 3)
    normal_force_n: np.ndarray  # (n,) F/T normal force, aligned with pad_position
    joint_velocity: np.ndarray  # (n, 7) arm joints A1..A7, rad/s
    contacts: ContactLog  # labels = the recorded ticks
    solver_normal_force_n: np.ndarray  # (n,) pad contact force along the normal; NaN unrecorded
    sim_time_s: float
    record: ExecutionRecord | None = None  # the decimated executed states


def _pad_poses(m: mujoco.MjModel, site: int, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pad site's world position and wxyz at each recorded ``qpos`` (forward kinematics on
    a scratch MjData, so the pose is the joints' own: after ``mj_step`` the site pose in MjData
    is the one before the step's integration, one physics step behind ``qpos``)."""
    d = mujoco.MjData(m)
    pos = np.zeros((len(qpos), 3))
    quat = np.zeros((len(qpos), 4))
    for j in range(len(qpos)):
        d.qpos[:] = qpos[j]
        mujoco.mj_kinematics(m, d)
        pos[j] = d.site_xpos[site]
        mujoco.mju_mat2Quat(quat[j], d.site_xmat[site])
    return pos.astype(np.float32), quat.astype(np.float32)


def execute(
    cell: WorkCell,
    ref: Reference,
    q0: np.ndarray,
    *,
    force_n: float,
    scan_every: int,
    impedance: ImpedanceGains | None = None,
    force_gains: ForceGains | None = None,
) -> ExecutionLog:
    """Run ``ref`` from joints ``q0`` with the Cartesian force controller pressing ``force_n``."""
    m, d, ids = cell.model, cell.data, cell.ids
    n_tick, nstep, dt_c = ref.n_tick, ref.nstep, ref.dt_c
    cell.reset(q0)
    ctrl = CartesianForceController(cell, impedance, force_gains)
    sensor = FTSensor(cell)
    rec = ContactRecorder(cell)
    pad_log = np.zeros((n_tick, 3))
    fn_log = np.zeros(n_tick)
    arm_dof = ids.dof[-ARM_DOF:]
    qv_log = np.zeros((n_tick, len(arm_dof)))
    stride = record_stride(n_tick, 1.0 / dt_c)
    rec_ticks = np.arange(0, n_tick, stride)
    q_rec = np.zeros((len(rec_ticks), m.nq))
    # Views into MjData and plain-float references (no per-period indexing or allocation).
    xpos = d.site_xpos[ids.pad_site]
    qpos = d.qpos
    arm_v = index_of(arm_dof)  # a slice when contiguous (the generated model's case)
    mode_l = ref.force_mode.tolist()
    push_l = (force_n * ref.ramp).tolist()
    refp_l = [tuple(r) for r in ref.position.tolist()]
    refn_l = [tuple(r) for r in ref.normal.tolist()]
    ref_q = ref.q
    mj_step, record, sense = mujoco.mj_step, rec.record, sensor.normal_force
    for k in range(n_tick):
        n_k = refn_l[k]
        fn = sense(n_k)
        ctrl(refp_l[k], n_k, ref_q[k], push_l[k], mode_l[k], fn, dt_c)
        mj_step(m, d, nstep)
        pad_log[k] = xpos
        fn_log[k] = fn
        qv_log[k] = d.qvel[arm_v]
        if not k % scan_every:
            record(k)
        if not k % stride:
            j = k // stride
            q_rec[j] = qpos
    log = rec.log()
    scanned = log.labels
    fmj_log = np.full(n_tick, np.nan)
    fmj_log[scanned] = np.einsum("ij,ij->i", log.pad_force_world, ref.normal[scanned])
    # The sensor reading for tick k is taken before its step; shift to align with pad_log.
    fn_meas = np.r_[fn_log[1:], fn_log[-1]]
    q32 = q_rec.astype(np.float32)
    pad_p, pad_q = _pad_poses(m, ids.pad_site, q32)
    record_ = ExecutionRecord(
        time_s=((rec_ticks + 1) * dt_c).astype(np.float32),
        qpos=q32,
        pad_position=pad_p,
        pad_wxyz=pad_q,
        rate_hz=float(1.0 / (stride * dt_c)),
        model=m,
    )
    return ExecutionLog(
        pad_position=pad_log,
        normal_force_n=fn_meas,
        joint_velocity=qv_log,
        contacts=log,
        solver_normal_force_n=fmj_log,
        sim_time_s=float(n_tick * dt_c),
        record=record_,
    )
