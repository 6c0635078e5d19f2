"""Gravity compensation, the hand's wrench, and the F/T sensor read as a contact force."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import robot
from robot.controllers import PadState

DRIFT_BOUND_M = 0.001  # stated bound: < 1 mm pad drift over 10 s simulated


def _run(cell, seconds, ctrl):
    m, d = cell.model, cell.data
    for _ in range(round(seconds / m.opt.timestep / 2)):
        ctrl()
        mujoco.mj_step(m, d, 2)


def test_gravity_compensation_holds_a_pose_for_10_s(chair_cell):
    cell = chair_cell
    q = cell.q_home.copy()
    q[[0, 1, 3]] += [0.3, -0.3, 0.4]  # another pose, in free air above the chair
    cell.reset(q)
    p0 = cell.data.site_xpos[cell.ids.pad_site].copy()
    assert p0[2] > 0.35 and cell.data.ncon == 0
    _run(cell, 10.0, lambda: robot.gravity_compensation(cell))
    assert np.linalg.norm(cell.data.site_xpos[cell.ids.pad_site] - p0) < DRIFT_BOUND_M
    assert np.abs(cell.data.qvel).max() < 1e-3


def test_without_compensation_the_same_pose_falls(chair_cell):
    cell = chair_cell
    q = cell.q_home.copy()
    q[[0, 1, 3]] += [0.3, -0.3, 0.4]
    cell.reset(q)
    p0 = cell.data.site_xpos[cell.ids.pad_site].copy()

    def zero():
        cell.data.ctrl[:] = 0.0

    _run(cell, 0.5, zero)
    assert np.linalg.norm(cell.data.site_xpos[cell.ids.pad_site] - p0) > 0.02


def test_gravity_compensation_torque_is_bias_minus_damping(chair_cell):
    cell = chair_cell
    cell.reset()
    cell.data.qvel[:] = 0.1
    mujoco.mj_forward(cell.model, cell.data)
    tau = robot.gravity_compensation(cell, damping_nms=2.0)
    np.testing.assert_allclose(tau, cell.data.qfrc_bias - 0.2)


def test_hand_guiding_moves_the_pad_where_the_wrench_pulls(chair_cell):
    cell = chair_cell
    cell.reset()
    p0 = cell.data.site_xpos[cell.ids.pad_site].copy()
    pull = np.array([0.08, -0.05, 0.06])  # in free air above the seat
    traj = robot.guide_to(cell, p0 + pull, np.array([0.0, 0.0, 1.0]), duration_s=3.0)
    moved = traj[-1] - p0
    assert np.linalg.norm(moved - pull) < 0.01
    early = traj[len(traj) // 10] - p0  # already heading the right way early on
    assert early @ pull / (np.linalg.norm(early) * np.linalg.norm(pull)) > 0.9


def test_without_a_wrench_the_pad_stays(chair_cell):
    cell = chair_cell
    cell.reset()
    p0 = cell.data.site_xpos[cell.ids.pad_site].copy()
    _run(cell, 3.0, lambda: robot.gravity_compensation(cell))
    assert np.linalg.norm(cell.data.site_xpos[cell.ids.pad_site] - p0) < DRIFT_BOUND_M


@pytest.mark.parametrize("press_n", [5.0, 15.0])
def test_sensor_contact_force_equals_the_solver_contact_force(box_cell, press_n):
    cell = box_cell
    cell.reset()
    pad0 = cell.data.site_xpos[cell.ids.pad_site].copy()
    n = np.array([0.0, 0.0, 1.0])
    robot.guide_to(
        cell, np.array([pad0[0], pad0[1], 0.43]), n, duration_s=2.0, press_force_n=press_n
    )
    robot.hand_wrench(
        cell,
        np.array([pad0[0], pad0[1], 0.43]),
        n,
        press_n,
        robot.HandGains(),
        robot.pad_state(cell),
    )
    robot.gravity_compensation(cell)
    mujoco.mj_step(cell.model, cell.data)
    f_sensor = robot.sensor_contact_force(cell)
    scan = robot.scan_contacts(cell)
    np.testing.assert_allclose(f_sensor, scan.pad_force_world, atol=0.3)
    # at rest the contact carries the hand's press minus its spring's lift (K · penetration)
    pen = cell.data.site_xpos[cell.ids.pad_site][2] - 0.43
    assert f_sensor @ n == pytest.approx(press_n + robot.HandGains().stiffness_n_m * pen, abs=0.5)
    cell.data.xfrc_applied[:] = 0


def test_guide_to_rejects_bad_targets(chair_cell):
    with pytest.raises(robot.RobotError, match=r"target and normal must be finite \(3,\) vectors"):
        robot.guide_to(chair_cell, np.array([np.nan, 0, 0]), np.array([0, 0, 1.0]), duration_s=1.0)
    with pytest.raises(robot.RobotError, match="duration_s must be > 0"):
        robot.guide_to(chair_cell, np.zeros(3), np.array([0, 0, 1.0]), duration_s=0.0)


def test_contact_scan_equals_mujocos_contact_force_per_contact(chair_cell):
    cell = chair_cell
    cell.reset()
    p = cell.data.site_xpos[cell.ids.pad_site].copy()
    robot.guide_to(
        cell,
        p - np.array([0.0, 0.0, 0.1]),
        np.array([0.0, 0.0, 1.0]),
        duration_s=1.0,
        press_force_n=10.0,
    )
    m, d = cell.model, cell.data
    total, net = 0.0, np.zeros(3)
    cf = np.zeros(6)
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, cf)
        f = d.contact.frame[i].reshape(3, 3).T @ cf[:3]
        total += cf[0]
        net += f if d.contact.geom2[i] == cell.ids.pad_geom else -f
    scan = robot.scan_contacts(cell)
    assert d.ncon > 1 and scan.pad_force_n == pytest.approx(total, rel=1e-9)
    np.testing.assert_allclose(scan.pad_force_world, net, atol=1e-9)
    assert scan.collisions == ()


@pytest.mark.parametrize("k_spin", [0.0, 5.0])
def test_the_spin_about_the_tool_axis_is_pulled_back_to_the_reference(chair_cell, k_spin):
    """A7 turned 0.1 rad off the reference posture: the spin spring gives the restoring torque
    k·0.1 about the tool axis (before it the spin had no stiffness at all)."""
    from robot.controllers import CartesianForceController, ImpedanceGains

    cell = chair_cell
    cell.reset()
    q_ref = cell.q_home.copy()
    q = q_ref.copy()
    q[-1] += 0.1  # A7 turns the flange about the tool axis
    cell.data.qpos[cell.ids.qpos] = q
    cell.data.qvel[:] = 0.0
    mujoco.mj_forward(cell.model, cell.data)
    pad = cell.data.site_xpos[cell.ids.pad_site].copy()
    axis = cell.data.site_xmat[cell.ids.pad_site].reshape(3, 3)[:, 2].copy()
    ctl = CartesianForceController(cell, ImpedanceGains(axial_stiffness_nm_rad=k_spin))
    zero = CartesianForceController(cell, ImpedanceGains(axial_stiffness_nm_rad=0.0))
    tau = ctl(pad, -axis, q_ref, 0.0, False, 0.0, 0.018)
    tau0 = zero(pad, -axis, q_ref, 0.0, False, 0.0, 0.018)
    # the difference is Jᵀ of a pure spin torque k·(zᵀ J_rot Δq)·z; on A7 (its axis is the
    # tool axis) that is k · 0.1 rad, restoring
    assert tau[-1] - tau0[-1] == pytest.approx(-k_spin * 0.1, rel=0.05, abs=1e-9)
    cell.reset()


def _worst_damping_mode(cell):
    """The joint-velocity mode the pad's damping acts on most, relative to the arm's inertia:
    the top generalised eigenvector of D v = λ M v, D = Jᵀ C J the Cartesian damping of
    `ImpedanceGains` (translation, tilt, spin) in joint space."""
    import scipy.linalg

    m, d, ids = cell.model, cell.data, cell.ids
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jp, jr, ids.pad_site)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    dof = ids.dof
    jp, jr, M = jp[:, dof], jr[:, dof], M[np.ix_(dof, dof)]
    z = d.site_xmat[ids.pad_site].reshape(3, 3)[:, 2]
    g = robot.ImpedanceGains()
    C_rot = g.rot_damping_nms_rad * (np.eye(3) - np.outer(z, z))
    C_rot += g.axial_damping_nms_rad * np.outer(z, z)
    D = g.damping_ns_m * jp.T @ jp + jr.T @ C_rot @ jr
    lam, V = scipy.linalg.eigh(D, M)
    return lam[-1], V[:, -1], M


def _mode_amplitudes(cell, implicit, periods=8, dt=0.018):
    """Start at home in free air moving along the worst mode; hold the pose with the
    controller for ``periods`` control periods; the mode's amplitude after each, relative."""
    from robot.controllers import CartesianForceController, ImpedanceGains

    m, d, ids = cell.model, cell.data, cell.ids
    cell.reset()
    mujoco.mj_forward(m, d)
    lam, v, M = _worst_damping_mode(cell)
    pad = d.site_xpos[ids.pad_site].copy()
    axis = d.site_xmat[ids.pad_site].reshape(3, 3)[:, 2].copy()
    q = d.qpos[ids.qpos].copy()
    v0 = 0.05 * v / np.abs(v).max()
    d.qvel[ids.dof] = v0
    mujoco.mj_forward(m, d)
    ctl = CartesianForceController(cell, ImpedanceGains(implicit_damping=implicit))
    nstep = round(dt / m.opt.timestep)
    amp = []
    for _ in range(periods):
        ctl(pad, -axis, q, 0.0, False, 0.0, nstep * m.opt.timestep)
        mujoco.mj_step(m, d, nstep)
        amp.append(float(v @ M @ d.qvel[ids.dof]) / float(v @ M @ v0))
    cell.reset()
    return lam * nstep * m.opt.timestep, np.array(amp)


@pytest.fixture(scope="module")
def test_object_cell() -> robot.WorkCell:
    import workpieces

    return robot.build_cell(workpieces.get("test_object"))  # its default tool: detail50


@pytest.mark.parametrize("which", ["chair_cell", "test_object_cell"])
def test_the_pad_damping_does_not_overshoot_over_a_control_period(which, request):
    """The damping wrench held over the 18 ms period: where dt·eig(M⁻¹D) > 2 (the wrist's
    small inertia, lighter still with the detail pad) the explicit rule reverses and grows
    the worst mode every period (1 − dt·λ < −1: A6 chattered at 2-2.9 x its speed limit on
    the test object's freeform). Applied implicitly, the mode decays at most like backward
    Euler's 1 / (1 + dt·λ) (the joints' own damping takes a little more) and has died out
    after 8 periods."""
    cell = request.getfixturevalue(which)
    dt_lam, amp = _mode_amplitudes(cell, implicit=True)
    assert dt_lam > 2.0  # the regime where the explicit rule overshoots
    assert 0.0 <= amp[0] <= 1.0 / (1.0 + dt_lam) + 0.05, amp
    assert np.abs(amp[-1]) < 0.1, amp
    _, old = _mode_amplitudes(cell, implicit=False)
    assert old[0] < -1.0 and np.abs(old[-1]) > 0.5, old  # the former rule: reversed, alive


def test_the_implicit_damping_equals_the_explicit_one_for_a_short_period(chair_cell):
    """As dt → 0 backward Euler's −D·(M + dt·D)⁻¹·M·q̇ is −D·q̇, the explicit damping wrench
    mapped by Jᵀ: in free air and in contact (where the normal damping is ForceGains')."""
    from robot.controllers import CartesianForceController, ImpedanceGains

    cell = chair_cell
    rng = np.random.default_rng(3)
    for in_contact in (False, True):
        cell.reset()
        cell.data.qvel[cell.ids.dof] = rng.normal(0.0, 0.3, len(cell.ids.dof))
        mujoco.mj_forward(cell.model, cell.data)
        pad = cell.data.site_xpos[cell.ids.pad_site].copy()
        axis = cell.data.site_xmat[cell.ids.pad_site].reshape(3, 3)[:, 2].copy()
        args = (pad, -axis, cell.q_home.copy(), 10.0, in_contact, 9.0, 1e-9)
        new = CartesianForceController(cell, ImpedanceGains(implicit_damping=True))(*args)
        old = CartesianForceController(cell, ImpedanceGains(implicit_damping=False))(*args)
        np.testing.assert_allclose(new, old, atol=1e-5)
    cell.reset()


def test_the_hands_damper_acts_on_the_pads_velocity_relative_to_the_hand(chair_cell):
    # A hand moving with the pad adds no damping force; one at rest brakes the same pad by
    # D · v. (A damper on the pad's absolute velocity dragged a demonstration's pad back by
    # 60 N·s/m x 5 cm/s = 3 N: the pad lagged the hand by another 7.5 mm.)
    cell = chair_cell
    cell.reset()
    gains = robot.HandGains()
    st = robot.pad_state(cell)
    v = np.array([0.05, -0.02, 0.0])
    moving = PadState(st.position, st.rotation, v, np.zeros(3))
    n = np.array([0.0, 0.0, 1.0])
    with_hand = robot.hand_wrench(cell, st.position, n, 0.0, gains, moving, target_velocity=v)
    at_rest = robot.hand_wrench(cell, st.position, n, 0.0, gains, moving)
    np.testing.assert_allclose(with_hand[:3], 0.0, atol=1e-12)
    np.testing.assert_allclose(at_rest[:3], -gains.damping_ns_m * v, atol=1e-12)
    cell.data.xfrc_applied[:] = 0
