"""The HMD bridge through the reference client: scene out, picks / crops / steps in, errors
that keep the connection, the token check, the condition's gating."""

from __future__ import annotations

import math
import socket
import urllib.error
import urllib.request

import numpy as np
import pytest
from websockets.exceptions import InvalidStatus

import segmentation
from interfaces import get_condition
from interfaces.hmd import HmdClient, HmdServer, StepAction


def _client(session, token, **kw) -> HmdClient:
    c = HmdClient(session.server.url, token, **kw)
    c.wait_for("path")  # the last message of the scene snapshot
    return c


def _ray_to(p, *, off_deg=0.0):
    """A ray from 60 cm above and beside ``p`` toward it, tilted ``off_deg`` about x."""
    origin = np.asarray(p, dtype=float) + np.array([0.1, -0.2, 0.55])
    d = np.asarray(p) - origin
    d /= np.linalg.norm(d)
    a = math.radians(off_deg)
    rot = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    return origin, rot @ d


def test_the_client_gets_hello_and_the_downsampled_cloud_as_exact_float32(hh_session, token, cloud):
    with _client(hh_session, token) as c:
        assert c.hello["protocol"] == "surfstudy-hmd" and c.hello["version"] == 3
        assert c.hello["fov_deg"] == [43.0, 29.0] and c.hello["session"] == "P01/H-H"
        idx = hh_session.server.cloud_indices
        assert len(idx) == 1000 and len(np.unique(idx)) == 1000  # 2581 points -> max_points
        np.testing.assert_array_equal(c.cloud, cloud[idx].astype(np.float32))
        assert c.stage == "contacts" and set(c.accepts) == {"step", "pick_ray", "pick_points"}
        assert c.inliers is None and len(c.contacts) == 0 and c.mesh is None and c.path is None


def test_rays_at_known_points_add_them_as_contacts_and_the_plane_inliers_light_up(
    hh_session, token
):
    with _client(hh_session, token) as c:
        cl = c.cloud.astype(float)
        on_table = np.flatnonzero(cl[:, 2] == 0.0)
        targets = cl[on_table[[5, 300, 600]]]
        for k, p in enumerate(targets):
            origin, d = _ray_to(p, off_deg=0.3)  # a little off: the nearest point within 2 deg
            ack = c.pick_ray(origin, d)
            assert ack["type"] == "ack", ack
            assert ack["point"] == pytest.approx(p.tolist(), abs=1e-6)
            assert ack["angle_deg"] < 2.0 and ack["result"]["contacts"] == k + 1
        np.testing.assert_allclose(c.contacts, targets, atol=1e-6)
        np.testing.assert_allclose(hh_session.task.contact_points, targets, atol=1e-6)
        # three contacts on the table: the plane z = 0 wins, its inliers are the table points
        # (the wall's lowest row is 2 cm up, far outside tau = 5 mm)
        np.testing.assert_array_equal(c.inliers, cl[:, 2] == 0.0)
        assert c.model is None  # H-H has no model overlay
        assert hh_session.server.actions.qsize() == 3


def test_a_ray_that_passes_every_point_gets_no_hit_and_the_connection_stays(hh_session, token):
    with _client(hh_session, token) as c:
        err = c.pick_ray([0.0, 0.0, 0.5], [0.0, 0.0, 1.0])  # straight up, away from the cloud
        assert err["type"] == "error" and err["code"] == "no_hit"
        assert err["message"] == (
            "no cloud point within 2 deg of the ray (no cloud point lies in front of the origin)"
        )
        cl = c.cloud.astype(float)
        origin = np.array([-0.3, -0.3, 0.5])  # outside the table's corner, looking past it
        d = np.array([-0.2, -0.2, -1.0])
        err = c.pick_ray(origin, d)
        assert err["code"] == "no_hit"
        rel = cl - origin
        cos = rel @ (d / np.linalg.norm(d)) / np.linalg.norm(rel, axis=1)
        near = float(np.degrees(np.arccos(cos.max())))
        assert near > 2.0
        assert f"the nearest point in front is {near:.1f} deg off" in err["message"]
        origin, d = _ray_to(c.cloud[0].astype(float))
        assert c.pick_ray(origin, d, radius_deg=0.5)["type"] == "ack"


@pytest.mark.parametrize(
    ("frame", "code", "text"),
    [
        ("{not json", "bad_json", "the frame is not valid JSON"),
        ("[1, 2]", "bad_json", "a message must be a JSON object; got list"),
        (
            '{"type": "teleport"}',
            "unknown_type",
            "unknown message type 'teleport'; accepted: hello",
        ),
        (
            '{"type": "pick_ray", "origin": [0, 0], "direction": [0, 0, -1]}',
            "bad_message",
            "pick_ray.origin must be finite numbers of shape [3]; got shape [2]",
        ),
        (
            '{"type": "pick_ray", "origin": [0, 0, 1], "direction": [0, 0, 0]}',
            "bad_message",
            "pick_ray.direction must be non-zero",
        ),
        (
            '{"type": "pick_ray", "origin": [0, 0, 1], "direction": [0, 0, -1], "radius_deg": 45}',
            "bad_message",
            "pick_ray.radius_deg must be in (0, 10]; got 45",
        ),
        ('{"type": "step", "command": "jump"}', "bad_message", "step.command must be one of next"),
        ('{"type": "pick_points", "points": []}', "bad_message", "list of 1..100 [x, y, z]"),
        ('{"type": "hello", "protocol": "surfstudy-hmd", "version": 1}', "bad_message", "only"),
        (
            '{"type": "crop_box", "center": [0,0,0], "half_extents": [1,1,1]}',
            "not_accepted",
            "crop_box is not accepted in stage 'contacts' of this condition; accepted now: step",
        ),
    ],
)
def test_a_bad_message_gets_a_clear_error_and_the_connection_stays(
    hh_session, token, frame, code, text
):
    with _client(hh_session, token) as c:
        c.send_raw(frame)
        err = c.wait_for("error")
        assert err["code"] == code and text in err["message"], err
        assert c.pick_points([[0.0, 0.0, 0.0]])["type"] == "ack"  # still connected and served
        assert c.close_code is None


def test_a_wrong_or_missing_token_is_refused_before_any_data(hh_session, token):
    for given in ("x" * len(token), None):
        c = HmdClient(hh_session.server.url, given)
        assert c.hello is None
        assert c.log[0]["type"] == "error" and c.log[0]["code"] == "unauthorized"
        assert "token" in c.log[0]["message"]
        with pytest.raises(Exception):  # noqa: B017 - closed by the server
            c.recv(timeout_s=2.0)
        assert c.close_code == 4001 and len(c.log) == 1  # no cloud, nothing else
    with pytest.raises(InvalidStatus) as info:
        HmdClient(hh_session.server.url, "wrong-token-in-url", token_in_url=True)
    assert info.value.response.status_code == 403
    with _client(hh_session, token, token_in_url=True) as c:  # the right one in the URL
        assert c.hello is not None and len(c.cloud) == 1000


def test_another_protocol_version_is_refused_with_the_version_spoken(hh_session, token):
    c = HmdClient(hh_session.server.url, token, version=4)
    assert c.log[0]["code"] == "unsupported_version"
    assert c.log[0]["message"] == "this server speaks surfstudy-hmd versions 1, 2 and 3; got 4"
    with pytest.raises(Exception):  # noqa: B017
        c.recv(timeout_s=2.0)
    assert c.close_code == 4002


def test_the_server_binds_to_localhost_by_default(token):
    with HmdServer(token) as s:
        assert s.host == "127.0.0.1" and s.port > 0
        assert s.url == f"ws://127.0.0.1:{s.port}/ws"
        with socket.create_connection(("127.0.0.1", s.port), timeout=2):
            pass


def test_the_steps_walk_to_the_surface_a_screen_rect_crops_it_and_the_path_follows(
    hh_session, token
):
    with _client(hh_session, token) as c:
        for p in ([-0.15, -0.15, 0.0], [0.15, -0.1, 0.0], [0.0, 0.15, 0.0]):
            assert c.pick_points([p])["type"] == "ack"
        # the session shows the new view before it returns: the update precedes the ack
        assert c.step("next")["result"]["stage"] == "edit"
        assert c.stage == "edit" and {"crop_box", "crop_rect"} <= set(c.accepts)
        v0, _ = c.mesh
        assert len(v0) > 100
        # a camera 1 m above the table looking down (OpenCV: x right, y down, z forward)
        T = np.eye(4)
        T[:3, :3] = np.diag([1.0, -1.0, -1.0])
        T[:3, 3] = [0.0, 0.0, 1.0]
        K = np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]])
        cam = segmentation.PinholeCamera(K, T, 640, 480)
        ack = c.crop_rect([0, 0, 320, 480], cam)  # the half with u < 320, i.e. x < 0
        assert ack["type"] == "ack", ack
        v1, t1 = c.mesh
        uv, _ = cam.project(v1.astype(float))
        assert len(v1) < 0.7 * len(v0)
        # a triangle goes when any vertex is marked: every kept triangle's vertices lie outside
        assert (uv[np.unique(t1), 0] > 320).all()
        assert np.asarray(hh_session.task.edits[0].screen_rect) == pytest.approx([0, 0, 320, 480])
        bad = c.crop_rect([0, 0, 700, 480], cam)
        assert bad["code"] == "bad_message" and "0 <= u_min < u_max <= 640" in bad["message"]
        assert c.step("next")["result"]["stage"] == "plan_validate"
        path = hh_session.task.path
        np.testing.assert_array_equal(c.path["positions"], path.positions.astype(np.float32))
        np.testing.assert_array_equal(c.path["in_contact"], path.in_contact)
        assert (c.path["positions"][c.path["in_contact"], 0] > -0.01).all()  # on the kept half


def test_what_the_condition_forbids_is_neither_shown_nor_accepted(
    token, cloud, make_session, fake_view
):
    with HmdServer(token) as server:
        session = make_session(server, get_condition("R-H/M"), cloud)  # robot input, HMD feedback
        session.task.add_contact_points([[-0.1, -0.1, 0.0], [0.1, -0.1, 0.0], [0.0, 0.1, 0.0]])
        server.show(session.view())
        with _client(session, token) as c:
            assert c.inliers is not None and c.model["primitive"] == "plane"
            assert c.model["params"]["normal"] == pytest.approx([0, 0, 1], abs=1e-6) or c.model[
                "params"
            ]["normal"] == pytest.approx([0, 0, -1], abs=1e-6)
            err = c.pick_ray([0, 0, 1], [0, 0, -1])
            assert err["code"] == "not_accepted" and "pick_ray is not accepted" in err["message"]
            # R-X: no feedback and no editing; its view carries no inliers, edit stage: no crop
            server.show(fake_view("edit", get_condition("R-X"), session.task.contact_points, None))
            c.wait_for("stage", stage="edit")
            c.wait_for("model")  # the last of the messages that changed
            assert c.inliers is None and c.model is None and len(c.cloud) == 0
            err = c.crop_box([0, 0, 0], [0.1, 0.1, 0.1])
            assert err["code"] == "not_accepted"
            assert server.actions.qsize() == 0


def test_a_session_that_rejects_an_input_sends_its_reason(hh_session, token):
    def refuse(action):
        raise ValueError("the robot is moving: wait")

    hh_session.server.on_action = refuse
    with _client(hh_session, token) as c:
        err = c.step("next")
        assert err["code"] == "rejected" and err["message"] == "the robot is moving: wait"
        assert isinstance(hh_session.server.actions.get_nowait(), StepAction)


def test_the_emulator_page_needs_the_token(hh_session):
    s = hh_session.server
    with pytest.raises(urllib.error.HTTPError) as info:
        urllib.request.urlopen(f"http://127.0.0.1:{s.port}/hmd?token=nope", timeout=5)
    assert info.value.code == 403
    with urllib.request.urlopen(s.page_url(), timeout=5) as r:
        assert r.status == 200 and r.headers["Content-Type"].startswith("text/html")


def test_a_first_message_other_than_hello_or_none_at_all_is_refused(token):
    import json

    from websockets.sync.client import connect

    with HmdServer(token, auth_timeout_s=0.3) as s:
        with connect(s.url) as ws:
            ws.send(json.dumps({"type": "pick_ray", "origin": [0, 0, 1], "direction": [0, 0, -1]}))
            err = json.loads(ws.recv(timeout=2))
            assert err["code"] == "unauthorized"
            assert err["message"] == "the first message must be hello; got pick_ray"
            with pytest.raises(Exception):  # noqa: B017 - closed by the server
                ws.recv(timeout=2)
            assert ws.close_code == 4001
        with connect(s.url) as ws:  # says nothing
            err = json.loads(ws.recv(timeout=2))
            assert err["message"] == "no hello within the time allowed"
            with pytest.raises(Exception):  # noqa: B017
                ws.recv(timeout=2)
            assert ws.close_code == 4001
        assert s.n_clients == 0


def test_stopping_the_server_closes_the_devices_connections(token):
    s = HmdServer(token).start()
    c = HmdClient(s.url, token)
    assert c.hello is not None
    s.stop()
    with pytest.raises(Exception):  # noqa: B017 - closed by the server
        c.recv(timeout_s=2.0)
    assert c.close_code == 1001
