"""Protocol version 2: the ``execution`` replay message and the headset's approve / reject in S3,
through the reference client (`HmdClient`)."""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import planning
import robot
import workpieces
from interfaces import get_condition
from interfaces.hmd import HmdClient, HmdServer, StepAction
from interfaces.participant import View

HH, TT = get_condition("H-H"), get_condition("T-T")


@pytest.fixture(scope="module")
def chair():
    wp = workpieces.get("chair")
    s = wp.sample_surface(0.01, seed=0)
    path = planning.raster_path(s.points[s.masks["seat_area"]])
    report = robot.validate(robot.build_cell(wp), path, force_n=10.0)
    return s.points, path, report


@pytest.fixture()
def server(token):
    with HmdServer(token, max_points=500, seed=0, session="P01/H-H") as srv:
        yield srv


def _s3(fake_view, chair, condition):
    pts, path, report = chair
    return fake_view(
        "plan_validate",
        condition,
        np.zeros((0, 3)),
        object_points=pts,
        path=path,
        validation=report,
    )


def test_a_v2_client_gets_the_replay_of_the_validation(server, token, fake_view, chair):
    report = chair[2]
    rec = report.execution
    server.show(_s3(fake_view, chair, HH))
    with HmdClient(server.url, token) as c:
        assert c.hello["version"] == 3  # the latest (v2 added the replay)
        c.wait_for("execution")
        ex = c.execution
        assert ex is not None and len(ex["time_s"]) == len(rec)  # under 600 frames: all
        assert np.allclose(ex["pad_position"][-1], rec.pad_position[-1])
        assert np.array_equal(ex["qpos"], rec.qpos)
        # the geom poses are MuJoCo FK of the recorded joints
        poses = robot.geom_poses(rec)
        assert [g["name"] for g in ex["geoms"]] == [g.name for g in poses.geoms]
        assert np.allclose(ex["geom_position"], poses.position)
        assert np.allclose(ex["geom_wxyz"], poses.wxyz)
        assert c.commands == ("next", "undo", "clear", "approve", "reject")


def test_a_long_record_is_thinned_to_the_message_bound(chair):
    from interfaces.hmd.server import execution_message

    rec = chair[2].execution
    msg = execution_message(rec, max_frames=50)
    assert msg["n"] == 50
    assert msg["rate_hz"] == pytest.approx(rec.rate_hz * 49 / (len(rec) - 1))


def test_the_headset_approves_in_s3_only_when_the_display_is_the_hmd(
    server, token, fake_view, chair
):
    with HmdClient(server.url, token) as c:
        server.show(_s3(fake_view, chair, TT))  # tablet display: the tablet approves
        c.wait_for("stage", stage="plan_validate")
        err = c.approve()
        assert err["type"] == "error" and err["code"] == "not_accepted"
        assert "display is the HMD" in err["message"]
        server.show(fake_view("contacts", HH, np.zeros((0, 3)), object_points=chair[0]))
        c.wait_for("stage", stage="contacts")
        assert c.reject()["code"] == "not_accepted"
        assert server.actions.empty()
        server.show(_s3(fake_view, chair, HH))
        c.wait_for("stage", stage="plan_validate")
        ack = c.approve()
        assert ack["type"] == "ack" and ack["command"] == "approve"
        assert server.actions.get_nowait() == StepAction("approve")
        assert c.reject()["type"] == "ack"
        assert server.actions.get_nowait() == StepAction("reject")


def test_a_v1_client_gets_no_replay_and_cannot_approve(server, token, fake_view, chair):
    server.show(_s3(fake_view, chair, HH))
    with HmdClient(server.url, token, version=1) as c:
        assert c.hello["version"] == 1
        c.wait_for("path")
        err = c.approve()
        assert err["code"] == "bad_message" and "needs protocol version 2" in err["message"]
        assert not any(m["type"] == "execution" for m in c.log)
        assert c.execution is None


def test_the_sessions_bridge_turns_the_headsets_approve_into_the_participants(token, chair):
    from interfaces.web import BrowserParticipant, Tokens, WebServer
    from study.cli_session import HmdBridge

    pts, path, report = chair
    web = WebServer(Tokens("P01"))
    bp = BrowserParticipant(web, poll_s=0.02)
    bridge = HmdBridge(bp, token, "P01", host="127.0.0.1", port=0, viewpoint=None).start()
    pool = ThreadPoolExecutor(1)
    try:
        for decision in ("approve", "reject"):
            bridge.begin(HH)
            view = View(
                "plan_validate",
                HH,
                np.zeros((0, 3)),
                object_points=pts,
                path=path,
                validation=report,
            )
            with HmdClient(bridge.server.url, token) as c:
                fut = pool.submit(bp.approve, view)
                c.wait_for("stage", stage="plan_validate", timeout_s=20)
                ack = getattr(c, decision)()
                assert ack["type"] == "ack", ack
                assert fut.result(timeout=20) is (decision == "approve")
        time.sleep(0.05)
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
        bridge.stop()
        web.stop()
