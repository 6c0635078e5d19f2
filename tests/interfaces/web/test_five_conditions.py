"""Issue 9 "done when": one participant of the chair study through all five conditions in one
browser session, then ``surfstudy analyze DIR`` reports on their answers.

`surfstudy session` (`study.cli_session.serve`) on the real runner and task core with
protocols/chair_sanding.yaml as it is (its plan order, all four questionnaires after each
condition). In Chromium: T-T and H-H by taps on the tablet page (H-H: the tablet stands in for the
headset's air taps while no HMD client is connected, docs/WEB.md); the robot conditions hand-guide
the live simulated robot (R-T: mouse drags of the handle's gizmo in the page; R-H: the handle's
callback, as a drag fires it; the arm in real time on the MuJoCo cell) or, R-X, the labelled
"Demonstrate (simulated stroke)" fallback button; every S2 ends without a crop, every S3 is approved; every questionnaire is
answered in the page. The store then holds five done sessions with exactly these answers, and
the analysis report names the five conditions with this participant's scores.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from chromium import ARGS, CHROMIUM, drag_until, page_xy, sync_playwright_api, viser_camera

from study import CounterbalanceWarning, Store, assign_orders
from study.cli import main as surfstudy
from study.cli_session import serve
from workpieces.chair import seat_height

pytestmark = [pytest.mark.browser, pytest.mark.slow]

ROOT = Path(__file__).parents[3]
PROTOCOL = ROOT / "protocols" / "chair_sanding.yaml"
UP = np.array([0.0, 0.0, 1.0])


def _seat(x: float, y: float) -> np.ndarray:
    return np.array([x, y, float(seat_height(np.array([x]), np.array([y]))[0])])


def _answer(condition: str, q: dict, k: int) -> float:
    """This participant's (made-up, distinct) answer to item ``k`` of questionnaire ``q``."""
    salt = sum(map(ord, condition)) + 3 * k + sum(map(ord, q["name"]))
    if q["kind"] == "slider":
        return float(5 * (salt % 21))  # 0..100 in steps of 5
    lo, hi = int(q["min"]), int(q["max"])
    return float(lo + salt % (hi - lo + 1))


def test_one_participant_runs_all_five_chair_conditions_in_the_browser(tmp_path):
    sync_api = sync_playwright_api()
    study = tmp_path / "study"
    store = Store.create(study, PROTOCOL)
    proto = store.protocol
    with pytest.warns(CounterbalanceWarning, match="1 participants do not complete"):
        order = assign_orders(
            proto.condition_names, 1, proto.counterbalancing.design, proto.counterbalancing.seed
        )
    store.write_plan(order)
    store.close()
    (pid, plan) = next(iter(order.items()))
    assert sorted(plan) == sorted(["R-X", "R-H", "H-H", "R-T", "T-T"])

    ready = threading.Event()
    holder: dict = {}
    result: dict = {}

    def target():
        try:
            result["rc"] = serve(
                study,
                pid,
                port=0,
                hmd_port=0,
                autostart=True,
                on_ready=lambda server: (holder.update(server=server), ready.set()),
                on_robot=lambda live: holder.update(live=live),
            )
        except BaseException as exc:  # reported below
            result["error"] = exc
            ready.set()

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    assert ready.wait(120), "the session server did not start"
    assert "error" not in result, result.get("error")
    server, live = holder["server"], holder["live"]

    import workpieces

    wp = workpieces.get("chair")
    taps = wp.sample_contacts("seat_area", 5, seed=3, outside_fraction=0.0, noise_m=0.0)
    answers: dict[str, dict[str, dict[str, float]]] = {}
    seen: list[str] = []
    t0 = time.monotonic()
    try:
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page(viewport={"width": 900, "height": 700})
            page.goto(server.url())
            while True:
                page.wait_for_function(
                    "['scene', 'questionnaire', 'end'].includes(document.body.dataset.page)"
                    " && document.body.dataset.step !== 'deploy'",
                    timeout=240_000,
                )
                state = page.evaluate("state")
                if state["page"] == "end":
                    break
                cond = state["condition"]
                if not seen or seen[-1] != cond:
                    seen.append(cond)
                if state["page"] == "questionnaire":
                    q = state["questionnaire"]
                    answers.setdefault(cond, {})[q["name"]] = _fill(page, cond, q)
                    page.click("#submit")
                    _next_page(page, state["seq"])
                elif state["step"] == "contacts":
                    if cond in ("T-T", "H-H"):
                        _tap(page, server, taps)
                    elif cond == "R-X":  # the piloting fallback, in the page
                        page.click("#btn-demonstrate")
                        page.wait_for_selector("#btn-done", timeout=120_000)
                    elif cond == "R-T":  # the handle's gizmo dragged with the mouse
                        _drag_stroke(page, server, live)
                    else:  # R-H: the handle's callback, as the drag fires it
                        _guide_stroke(page, live)
                    page.screenshot(path=str(tmp_path / f"{cond.replace('/', '_')}_s1.png"))
                    _click_until(page, "#btn-done", "document.body.dataset.step !== 'contacts'")
                elif state["step"] == "edit":
                    _click_until(page, "#btn-done", "document.body.dataset.step !== 'edit'")
                elif state["step"] == "plan_validate":
                    _click_until(
                        page, "#btn-approve", "document.body.dataset.step !== 'plan_validate'"
                    )
            thread.join(60)
            browser.close()
    finally:
        if thread.is_alive():  # a failed step left the session waiting on its page: end the
            # live robot so that no robot thread outlives this test (the next tests count them)
            live.begin = lambda *args, **kwargs: None  # the waiting session cannot restart it
            live.end()
            server.stop()
    elapsed = time.monotonic() - t0
    assert result.get("rc") == 0, result
    assert seen == plan, f"conditions in the page {seen}, planned {plan}"
    assert not [t for t in threading.enumerate() if t.name in ("MujocoDriver", "LiveRobotDraw")]
    print(f"five conditions in the browser: {elapsed:.0f} s")

    store = Store.open(study, read_only=True)
    try:
        sessions = store.sessions()
        assert sessions["condition"].tolist() == plan
        assert sessions["state"].tolist() == ["done"] * 5
        got = store.responses_table()
        for cond in plan:
            assert sorted(answers[cond]) == sorted(["understanding", "tlx", "quesi", "ueq"])
            for qname, items in answers[cond].items():
                mine = got[(got["condition"] == cond) & (got["questionnaire"] == qname)]
                stored = dict(zip(mine["item"].astype(str), mine["value"], strict=True))
                assert stored == items, (cond, qname)
        out = store.outcomes_table().pivot_table(
            index="condition", columns="measure", values="value"
        )
        assert (out.loc[plan, "contact_points"] > 0).all()
        events = store.events()
        live_cond = set(events[events["type"] == "robot_contacts"]["condition"])
        assert live_cond == {"R-H", "R-T"}  # hand-guided live, contacts above 3 N
        forces = [e["force_min_n"] for e in events[events["type"] == "robot_contacts"]["payload"]]
        assert min(forces) > 3.0
        assert set(events[events["type"] == "demonstration"]["condition"]) == {"R-X"}
    finally:
        store.close()

    assert surfstudy(["analyze", str(study)]) == 0
    report = study / "report"
    text = (report / "report.md").read_text()
    for cond in plan:
        assert cond in text
    # this participant's scores per condition: TLX (raw), model understanding and QUESI
    # overall are the plain means of their items (no item reversed in these definitions)
    scores = pd.read_csv(report / "scores.csv")
    assert set(scores["participant"]) == {pid} and set(scores["condition"]) == set(plan)
    for cond in plan:
        for qname in ("tlx", "understanding", "quesi"):
            row = scores[(scores["condition"] == cond) & (scores["measure"] == f"{qname}_overall")]
            assert len(row) == 1, (cond, qname)
            expected = np.mean(list(answers[cond][qname].values()))
            assert float(row["value"].iloc[0]) == pytest.approx(expected), (cond, qname)
            assert f"M = {expected:.2f}" in text or qname != "tlx"  # H1 quotes the TLX means


def _fill(page, cond: str, q: dict) -> dict[str, float]:
    got = {}
    for k, item in enumerate(q["items"]):
        v = _answer(cond, q, k)
        name = item["name"]
        if q["kind"] == "slider":
            page.fill(f"input[name='{name}']", str(int(v)))
        else:
            page.check(f"input[name='{name}'][value='{int(v)}']")
        got[str(name)] = v
    assert page.is_enabled("#submit")
    return got


def _next_page(page, seq: int) -> None:
    page.wait_for_function(f"Number(document.body.dataset.seq) > {seq}", timeout=120_000)


def _click_until(page, selector: str, done_js: str, tries: int = 4) -> None:
    """Click a step button until the page moves on (a click on a page the server republished
    meanwhile is refused as stale, and the fresh page offers the button again)."""
    either = f"({done_js}) || document.querySelector({selector!r}) !== null"
    for _ in range(tries):
        # A slow step (validation under load) may move on after the 15 s below: then the
        # button is gone for good, and waiting for it again would only time out.
        page.wait_for_function(either, timeout=240_000)
        if page.evaluate(done_js):
            return
        try:
            page.click(selector, timeout=15_000)
            page.wait_for_function(done_js, timeout=15_000)
            return
        except Exception:  # playwright's TimeoutError: try again
            continue
    page.wait_for_function(done_js, timeout=240_000)


def _centre(server) -> np.ndarray:
    for obj in server._validators:  # BrowserParticipant._check: the scene frame's centre
        owner = getattr(obj, "__self__", None)
        if owner is not None and hasattr(owner, "_centre"):
            return np.asarray(owner._centre)
    raise AssertionError("no BrowserParticipant on the server")


def _tap(page, server, taps) -> None:
    viser_camera(server.tablet)
    page.wait_for_timeout(1000)  # first frames through SwiftShader
    centre = _centre(server)
    for p in taps:
        seq = int(page.evaluate("Number(document.body.dataset.seq)"))
        page.mouse.click(*page_xy(page, viser_camera(server.tablet), centre, p)[0])
        page.wait_for_function(f"Number(document.body.dataset.seq) > {seq}", timeout=60_000)


def _guide_stroke(page, live) -> None:
    """A hand-guided stroke across the seat through the handle's callback: down onto the seat,
    along it, up again; the arm follows in real time."""
    _wait_live(live)
    a, b = _seat(0.06, -0.04), _seat(0.14, 0.04)

    def reach(p, tol=0.01, timeout=20.0):
        t = time.monotonic()
        while np.linalg.norm(live.driver.state().tcp_position - p) > tol:
            assert time.monotonic() - t < timeout, "the arm did not follow the handle"
            time.sleep(0.05)

    live.move_handle(a + 0.03 * UP - live.centre)
    reach(a + 0.03 * UP)
    live.move_handle(a - 0.02 * UP - live.centre)  # pressed on by the hand's spring
    time.sleep(1.0)
    live.move_handle(b - 0.02 * UP - live.centre)
    time.sleep(np.linalg.norm(b - a) / 0.1 + 0.5)  # the hand walks at 0.1 m/s
    live.move_handle(b + 0.05 * UP - live.centre)
    reach(b + 0.05 * UP, tol=0.015)
    n = len(live.driver.contacts())
    assert n > 0, "the stroke pressed nothing"
    page.wait_for_selector("#btn-done", timeout=120_000)
    time.sleep(1.0)  # the stroke's last contacts reach the runner


def _wait_live(live) -> None:
    t0 = time.monotonic()
    while not live.active:
        assert time.monotonic() - t0 < 60, "the live robot did not start"
        time.sleep(0.05)


def _drag_axis(page, server, live, axis: np.ndarray, dist: float) -> None:
    """Drag the gizmo's arrow along ``axis`` (a world unit axis) by ``dist`` metres: grab it
    9 cm out from the handle, pull it along the axis as projected on the screen."""
    h = np.asarray(live._handles["handle"].position) + live.centre
    start, end = page_xy(
        page, viser_camera(server.tablet), live.centre, [h + 0.09 * axis, h + (0.09 + dist) * axis]
    )
    drag_until(
        page,
        start,
        end,
        lambda: (
            np.linalg.norm(np.asarray(live._handles["handle"].position) + live.centre - h) > 0.01
        ),
    )
    # the drag's last updates reach the server over the socket: on a loaded machine well
    # after the 1 cm that ended drag_until, so wait (<= 15 s) until the handle is there
    deadline = time.monotonic() + 15.0
    while time.monotonic() < deadline:
        moved = np.asarray(live._handles["handle"].position) + live.centre - h
        if abs(moved @ axis - dist) < 0.03:
            break
        time.sleep(0.1)
    moved = np.asarray(live._handles["handle"].position) + live.centre - h
    assert (
        abs(moved @ axis - dist) < 0.03 and np.linalg.norm(moved - (moved @ axis) * axis) < 1e-6
    ), f"the gizmo drag moved the handle by {moved}, not {dist} m along {axis}"


def _drag_stroke(page, server, live) -> None:
    """A stroke with the mouse: the gizmo's z arrow pulled down to 2 cm below the seat (the
    hand's spring presses the pad on), its x arrow along the seat, z up again."""
    _wait_live(live)
    page.wait_for_timeout(2000)  # the gizmo is drawn
    h = np.asarray(live._handles["handle"].position) + live.centre
    _drag_axis(page, server, live, UP, float(_seat(h[0], h[1])[2] - 0.02 - h[2]))
    time.sleep(1.5)
    _drag_axis(page, server, live, np.array([1.0, 0.0, 0.0]), 0.06)
    time.sleep(1.5)
    _drag_axis(page, server, live, UP, 0.08)
    time.sleep(1.5)
    assert len(live.driver.contacts()) > 0, "the mouse stroke pressed nothing"
    page.wait_for_selector("#btn-done", timeout=120_000)
    time.sleep(1.0)
