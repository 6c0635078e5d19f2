"""The HMD emulator page speaks the protocol's latest version (3; version 2 added what this
tests, docs/HMD.md): its names and version come from protocol.py (``/hmd/protocol.js``), the
S3 ``execution`` message replays the arm the validation ran, and Approve / Edit again answer
in the headset only where the server allows."""

from __future__ import annotations

import io
import json
import shutil
import urllib.request
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest
from chromium import ARGS, CHROMIUM

from interfaces import get_condition
from interfaces.hmd import HmdServer, StepAction
from interfaces.hmd import protocol as proto

HH, TT = get_condition("H-H"), get_condition("T-T")


def test_protocol_js_is_the_protocol_modules_definition(token):
    with HmdServer(token) as server:
        url = f"http://127.0.0.1:{server.port}/hmd/protocol.js"
        with urllib.request.urlopen(url, timeout=10) as resp:
            text = resp.read().decode()
    body = text[text.index("Object.freeze(") + len("Object.freeze(") : text.rindex(");")]
    got = json.loads(body)
    assert got["version"] == proto.VERSION == 3 and got["protocol"] == proto.PROTOCOL
    assert got["client_types"] == list(proto.CLIENT_TYPES)
    assert got["step_commands"] == list(proto.STEP_COMMANDS)
    assert got["v2_step_commands"] == list(proto.V2_STEP_COMMANDS)
    assert got["server_types"] == list(proto.SERVER_TYPES)


@pytest.fixture(scope="module")
def record():
    """A 2 s record of the chair cell's arm swinging A1 by 0.6 rad and A2 by 0.3 rad (the
    pad's position by MuJoCo forward kinematics): a replay whose picture must move."""
    import robot
    import workpieces

    cell = robot.build_cell(workpieces.get("chair"))
    m = cell.model
    d = mujoco.MjData(m)
    q0 = np.array(cell.q_home, dtype=float)
    n = 41
    t = np.linspace(0.0, 2.0, n)
    qpos = np.tile(m.qpos0, (n, 1))
    s = np.sin(np.pi * t / 4.0)  # swinging out over the 2 s (the replay loops)
    qpos[:, cell.ids.qpos] = q0
    qpos[:, cell.ids.qpos[0]] += 0.6 * s
    qpos[:, cell.ids.qpos[1]] += 0.3 * s
    pad = np.zeros((n, 3))
    wxyz = np.zeros((n, 4))
    for i in range(n):
        d.qpos[:] = qpos[i]
        mujoco.mj_kinematics(m, d)
        pad[i] = d.site_xpos[cell.ids.pad_site]
        mujoco.mju_mat2Quat(wxyz[i], d.site_xmat[cell.ids.pad_site])
    return robot.ExecutionRecord(
        time_s=t.astype(np.float32),
        qpos=qpos.astype(np.float32),
        pad_position=pad.astype(np.float32),
        pad_wxyz=wxyz.astype(np.float32),
        rate_hz=20.0,
        model=m,
    )


def _pixels(page) -> np.ndarray:
    from PIL import Image

    png = page.locator("#view").screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


@pytest.mark.browser
def test_the_emulator_replays_the_arm_and_approves_in_the_headset(
    token, fake_view, cloud, record, tmp_path
):
    sync_api = pytest.importorskip("playwright.sync_api")
    pytest.importorskip("PIL")
    if shutil.which(CHROMIUM) is None:
        pytest.fail(f"{CHROMIUM} missing: run SURFSTUDY_BROWSER=1 bash scripts/setup.sh")
    import robot

    got: list[object] = []
    viewpoint = ([1.6, -1.6, 1.3], [0.0, 0.0, 0.5], [0.0, 0.0, 1.0])
    validation = SimpleNamespace(execution=record)

    def s3(condition):
        return fake_view(
            "plan_validate",
            condition,
            np.zeros((0, 3)),
            object_points=cloud,
            validation=validation,
        )

    with HmdServer(token, max_points=500, viewpoint=viewpoint, session="P01/H-H") as server:
        server.on_action = lambda a: got.append(a) or {"stage": "plan_validate"}
        server.show(fake_view("contacts", HH, np.zeros((0, 3)), object_points=cloud))
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            try:
                page = browser.new_page(viewport={"width": 1280, "height": 800})
                page.goto(server.page_url())
                page.wait_for_function("window.hmd && window.hmd.state.n === 500")
                # the page speaks the version of protocol.py
                assert page.evaluate("window.hmd.state.hello.version") == proto.VERSION
                # S1: no approve, no replay
                assert page.is_disabled("#approve") and page.is_disabled("#reject")
                assert page.evaluate("window.hmd.state.execution") is None
                page.wait_for_timeout(200)
                s1 = _pixels(page)
                # S3 of an HMD-display condition: the replay and the headset's decision
                server.show(s3(HH))
                page.wait_for_function(f"window.hmd.state.execution?.n === {len(record)}")
                assert not page.is_disabled("#approve") and not page.is_disabled("#reject")
                # the replay's frames are the record's geom poses (MuJoCo FK of its joints)
                pos = np.array(page.evaluate("Array.from(window.hmd.state.execution.pos)"))
                poses = robot.geom_poses(record)
                np.testing.assert_allclose(pos.reshape(poses.position.shape), poses.position)
                page.wait_for_function("window.hmd.state.replayFrame >= 0")
                page.wait_for_timeout(300)
                a = _pixels(page)
                ka = page.evaluate("window.hmd.state.replayFrame")
                page.locator("#view").screenshot(path=str(tmp_path / "hmd_replay_a.png"))
                page.wait_for_timeout(700)
                b = _pixels(page)
                kb = page.evaluate("window.hmd.state.replayFrame")
                page.locator("#view").screenshot(path=str(tmp_path / "hmd_replay_b.png"))
                # the arm is drawn (S1 had the cloud only) and moves with the replay
                arm = np.abs(a - s1).sum(axis=2) > 60
                assert arm.sum() > 3000, arm.sum()
                assert ka != kb and (np.abs(b - a).sum(axis=2) > 60).sum() > 500
                page.click("#approve")
                page.wait_for_function("window.hmd.state.acks === 1")
                assert got == [StepAction("approve")]
                page.click("#reject")
                page.wait_for_function("window.hmd.state.acks === 2")
                assert got[-1] == StepAction("reject")
                # S3 of a tablet-display condition: the tablet approves, the buttons are off
                server.show(s3(TT))
                page.wait_for_function("window.hmd.state.condition === 'T-T'")
                assert page.is_disabled("#approve") and page.is_disabled("#reject")
                # a v2 command the server did not offer is not even sent
                page.evaluate("window.hmd.send({type: 'step', command: 'approve'})")
                assert len(got) == 2 and page.evaluate("window.hmd.state.errors") == 0
                assert page.evaluate("window.hmd.state.sent") == ["step:approve", "step:reject"]
            finally:
                browser.close()
