"""``surfstudy session`` serves the HMD bridge for HMD conditions: the reference `HmdClient`
against a running session (the real runner and task core, chair scan) of H-H: it gets the same
view as the tablet page, its air taps (rays at known cloud points) become the contacts in the
store's events, its crop is the edit, its undo and next are the step's undo and Done; bad requests are
refused.
The protocol's projector block is the session's projector calibration."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest
import yaml

from interfaces.hmd import HmdClient
from study import Store
from study.cli_session import serve

pytestmark = [pytest.mark.slow]

ROOT = Path(__file__).parents[3]
PROJECTOR = {
    "K": [[500.0, 0.0, 320.0], [0.0, 500.0, 200.0], [0.0, 0.0, 1.0]],
    "T_world_projector": [[1, 0, 0, 0.02], [0, -1, 0, 0.01], [0, 0, -1, 0.9], [0, 0, 0, 1]],
    "width": 640,
    "height": 400,
}


def _study(tmp_path: Path, plan: list[str]) -> Path:
    proto = yaml.safe_load((ROOT / "protocols" / "chair_sanding.yaml").read_text())
    proto.update(
        conditions=["H-H", "T-T"],
        steps=["contacts", "edit"],
        questionnaires={"after_each": []},
        participants=1,
        hypotheses=[],
    )
    # the chair's surface at the shipped Poisson depth is a ~1.9 MB mesh message: the client
    # must take frames over websockets' default 1 MiB (HmdClient.MAX_FRAME_BYTES)
    proto["projector"] = PROJECTOR  # used by the session: no --projector given
    pfile = tmp_path / "one.yaml"
    pfile.write_text(yaml.safe_dump(proto))
    study = tmp_path / "study"
    store = Store.create(study, pfile)
    store.write_plan({"P01": plan})
    store.close()
    return study


def _wait_page(web, thread: threading.Thread, condition: str, step: str) -> None:
    """Until the tablet page shows ``step`` of the session of ``condition``."""
    for _ in range(1200):
        page = web._state["participant"]
        if page.get("condition") == condition and page.get("step") == step:
            return
        thread.join(0.1)
    raise AssertionError(f"no {condition} {step} page; the page is {web._state['participant']}")


def test_hmd_picks_in_a_running_hh_session_become_its_contacts(tmp_path: Path) -> None:
    study = _study(tmp_path, ["H-H", "T-T"])
    ready = threading.Event()
    holder: dict = {}
    result: dict = {}

    def on_ready(server) -> None:
        holder["web"] = server

    def on_hmd(hmd) -> None:
        holder["hmd"] = hmd
        ready.set()

    def target() -> None:
        try:
            result["rc"] = serve(
                study, "P01", port=0, hmd_port=0, autostart=True, on_ready=on_ready, on_hmd=on_hmd
            )
        except BaseException as exc:  # reported below
            result["error"] = exc
            ready.set()

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    assert ready.wait(120), "the session server did not start"
    assert "error" not in result, result.get("error")
    hmd, web = holder["hmd"], holder["web"]
    # the session took the protocol's projector block (no --projector file given)
    (browser,) = {
        v.__self__ for v in web._validators if hasattr(getattr(v, "__self__", None), "projector")
    }
    np.testing.assert_array_equal(browser.projector.K, PROJECTOR["K"])
    assert (browser.projector.width, browser.projector.height) == (640, 400)
    import workpieces

    wp = workpieces.get("chair")
    eye = np.asarray(wp.viewpoints[0].eye, dtype=float)
    picked = []
    _wait_page(web, thread, "H-H", "contacts")
    with HmdClient(hmd.url, web.tokens.participant, timeout_s=60) as client:
        assert client.hello is not None and client.hello["session"] == "P01/H-H"
        client.wait_for("stage", stage="contacts")
        if not len(client.cloud):
            client.wait_for("cloud")
        cloud = client.cloud.astype(float)
        seat = wp.sample_contacts("seat_area", 5, seed=3, outside_fraction=0.0, noise_m=0.0)
        aims = [cloud[np.argmin(np.linalg.norm(cloud - p, axis=1))] for p in seat]
        for k, p in enumerate(aims, start=1):
            ack = client.pick_ray(eye, p - eye)
            assert ack["type"] == "ack", ack
            assert ack["result"] == {"stage": "contacts", "input": "ContactInput"}
            picked.append(np.asarray(ack["point"]))
            # the runner added it and showed the new view: the device gets the contacts
            while len(client.contacts) != k:
                client.wait_for("contacts")
        np.testing.assert_allclose(client.contacts, np.array(picked), atol=1e-6)
        # a crop is not input in S1 (the condition's stage): refused by the bridge
        bad = client.crop_box([0, 0, 0.4], [0.1, 0.1, 0.1])
        assert bad["type"] == "error" and bad["code"] == "not_accepted"
        assert client.step("undo")["result"]["input"] == "UndoContacts"
        while len(client.contacts) != 4:
            client.wait_for("contacts")
        assert client.step("next")["result"]["input"] == "Done"
        client.wait_for("stage", stage="edit")
        assert client.mesh is not None or client.wait_for("mesh")["nv"] > 0
        assert client.step("clear")["code"] == "rejected"  # no clear in S2
        # a crop in the HMD is the step's edit; undo takes it back
        assert client.mesh is not None
        nv = len(client.mesh[0])
        ack = client.crop_box(aims[0], [0.08, 0.08, 0.08])
        assert ack["type"] == "ack" and ack["result"]["input"] == "CropEdit", ack
        while client.mesh is None or len(client.mesh[0]) == nv:
            client.wait_for("mesh")
        assert 0 < len(client.mesh[0]) < nv
        assert client.step("undo")["result"]["input"] == "UndoCrop"
        while client.mesh is None or len(client.mesh[0]) != nv:
            client.wait_for("mesh")
        assert client.step("next")["result"] == {"stage": "edit", "input": "Done"}
    # the next session, T-T, uses no HMD: the bridge refuses the device's input there
    _wait_page(web, thread, "T-T", "contacts")
    with HmdClient(hmd.url, web.tokens.participant, timeout_s=30) as client:
        assert client.hello is not None and client.hello["session"] == "P01/T-T"
        refused = client.step("next")
        assert refused["type"] == "error" and "uses no HMD" in refused["message"]
    # the T-T participant taps on the tablet (the page's input, as put_input delivers it)
    from interfaces.participant import ContactInput, Done

    for p in aims:
        web.participant_actions.put({"type": "source", "input": ContactInput("tablet", points=p)})
    web.participant_actions.put({"type": "source", "input": Done()})
    _wait_page(web, thread, "T-T", "edit")
    web.participant_actions.put({"type": "source", "input": Done()})
    thread.join(60)
    assert not thread.is_alive() and result.get("rc") == 0, result
    with Store.open(study, read_only=True) as store:
        sessions = store.sessions()
        events = store.events()
    assert sessions["state"].tolist() == ["done", "done"]
    hh = int(sessions[sessions["condition"] == "H-H"]["session_id"].iloc[0])
    ev = events[events["session_id"] == hh]
    taps = [p for p, t in zip(ev["payload"], ev["type"], strict=True) if t == "taps"]
    assert [t["source"] for t in taps] == ["hmd"] * 5
    np.testing.assert_allclose(np.vstack([t["points"] for t in taps]), np.array(picked), atol=1e-4)
    types = list(ev["type"])
    assert types.count("undo_contacts") == 1 and "error" not in types
    (undo,) = [p for p, t in zip(ev["payload"], ev["type"], strict=True) if t == "undo_contacts"]
    assert undo == {"removed": 1, "contacts": 4}
    (surface,) = [p for p, t in zip(ev["payload"], ev["type"], strict=True) if t == "surface"]
    (edit,) = [p for p, t in zip(ev["payload"], ev["type"], strict=True) if t == "edit"]
    (undo_crop,) = [p for p, t in zip(ev["payload"], ev["type"], strict=True) if t == "undo_crop"]
    assert edit["area_m2"] < surface["area_m2"] and edit["screen_rect"] is None  # a box crop
    assert undo_crop["edits"] == 0 and undo_crop["area_m2"] == surface["area_m2"]
