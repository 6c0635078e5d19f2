"""The path IK keeps its joints steady between close poses (robot.ik: re-solve, steadiest_choice)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import robot
import workpieces
from robot.errors import RobotError
from robot.ik import UNREACHED_COST, reach_poses, steadiest_choice


@pytest.fixture(scope="module")
def cap_cell() -> robot.WorkCell:
    return robot.build_cell(workpieces.get("test_object"), target="sphere_cap")


# Six poses (4.8 mm apart) of the planned pass over the dome of bench_pipeline's
# sphere_cap seed 12, and the joints the path IK had reached at the first: the tool axis
# passes the wrist's singular direction (A6 -> 0) at the fourth, where the pull toward home
# snapped A5 from -1.41 to 0.01 (and A1, A3 by 0.5 rad) within one segment.
RIM_P = np.array(
    [
        [0.08206, -0.05321, 0.07724],
        [0.0791, -0.05679, 0.07835],
        [0.07603, -0.06044, 0.07895],
        [0.07296, -0.06408, 0.07958],
        [0.06986, -0.06773, 0.0797],
        [0.06673, -0.07136, 0.07955],
    ]
)
RIM_N = np.array(
    [
        [2.2174e-01, 2.2730e-01, 9.4824e-01],
        [1.5570e-01, 1.4371e-01, 9.7730e-01],
        [1.1015e-01, 8.5200e-02, 9.9026e-01],
        [4.9480e-02, 1.6050e-02, 9.9865e-01],
        [8.2000e-04, -3.6170e-02, 9.9935e-01],
        [-5.4040e-02, -1.0662e-01, 9.9283e-01],
    ]
)
RIM_Q0 = np.array([0.3818, 1.7301, -0.8027, -1.4578, -1.5985, -1.0959, 0.0])


def test_no_joint_jumps_where_the_tool_axis_passes_the_wrist_singularity(cap_cell) -> None:
    res = reach_poses(cap_cell, RIM_P, RIM_N, q0=RIM_Q0)
    assert res.reachable.all()
    step = np.abs(np.diff(res.q, axis=0)).max(axis=1)
    # before: 0.16 0.13 0.19 1.42 0.13 rad; the segments are 4.8 mm, at the dome's planned
    # 0.027 m/s a 0.3 rad step turns a joint at 1.7 rad/s
    assert step.max() < 0.3, step


def _brute_force(q: np.ndarray, ok: np.ndarray, seg: np.ndarray, extra: np.ndarray) -> float:
    best = np.inf
    K, T = ok.shape
    for pick in itertools.product(range(T), repeat=K):
        c = sum(UNREACHED_COST * (not ok[k, t]) + extra[k, t] for k, t in enumerate(pick))
        for k in range(1, K):
            dq = np.abs(q[k, pick[k]] - q[k - 1, pick[k - 1]]).max()
            c += dq**2 / max(seg[k - 1], 1e-3)
        best = min(best, c)
    return float(best)


def test_steadiest_choice_is_the_cheapest_of_all_choices() -> None:
    rng = np.random.default_rng(3)
    for _ in range(5):
        K, T = 6, 3
        q = rng.normal(size=(K, T, 4))
        speed = rng.uniform(0.5, 2.0, 4)
        ok = rng.random((K, T)) > 0.2
        seg = rng.uniform(0.0, 0.01, K - 1)
        extra = rng.uniform(0.0, 50.0, (K, T))
        pick = steadiest_choice(q * speed, ok, seg, pose_cost=extra, joint_speed=speed)
        assert pick.shape == (K,)
        c = sum(UNREACHED_COST for k, t in enumerate(pick) if not ok[k, t])
        c += sum(extra[k, t] for k, t in enumerate(pick))
        c += sum(
            np.abs(q[k, pick[k]] - q[k - 1, pick[k - 1]]).max() ** 2 / max(seg[k - 1], 1e-3)
            for k in range(1, K)
        )
        assert c == pytest.approx(_brute_force(q, ok, seg, extra), rel=1e-12)


def test_steadiest_choice_switches_track_only_where_the_tracks_meet() -> None:
    # track 0 jumps by 1 at pose 3, track 1 is steady but unreached at pose 0
    q = np.zeros((6, 2, 1))
    q[3:, 0, 0] = 1.0
    q[:, 1, 0] = np.linspace(0.0, 0.9, 6)
    ok = np.ones((6, 2), dtype=bool)
    ok[0, 1] = False
    seg = np.full(5, 0.005)
    np.testing.assert_array_equal(steadiest_choice(q, ok, seg), [0, 1, 1, 1, 1, 1])
    ok[:, 1] = False
    np.testing.assert_array_equal(steadiest_choice(q, ok, seg), [0] * 6)


def test_steadiest_choice_rejects_mismatched_shapes() -> None:
    with pytest.raises(RobotError, match=r"reachable must have shape \(4, 2\)"):
        steadiest_choice(np.zeros((4, 2, 7)), np.ones((4, 3), dtype=bool), np.ones(3))
    with pytest.raises(RobotError, match=r"seg_len_m must have shape \(3,\)"):
        steadiest_choice(np.zeros((4, 2, 7)), np.ones((4, 2), dtype=bool), np.ones(4))
    with pytest.raises(RobotError, match=r"pose_cost must have shape \(4, 2\)"):
        steadiest_choice(
            np.zeros((4, 2, 7)), np.ones((4, 2), dtype=bool), np.ones(3), pose_cost=np.ones(4)
        )
    with pytest.raises(RobotError, match=r"joint_speed must be 7 positive speeds"):
        steadiest_choice(
            np.zeros((4, 2, 7)), np.ones((4, 2), dtype=bool), np.ones(3), joint_speed=np.ones(6)
        )
    with pytest.raises(RobotError, match=r"q must be \(K, T, nq\)"):
        steadiest_choice(np.zeros((4, 7)), np.ones((4, 2), dtype=bool), np.ones(3))
