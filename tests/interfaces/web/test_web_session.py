"""``surfstudy session`` end to end: a person's T-T session of the chair study in Chromium.

The real runner on the real task core (chair scan, segmentation, Poisson surface, path, MuJoCo
validation): taps on the seat area, Done, no crop, approve, the questionnaire; then the store
holds the session done, the answers and the outcomes.
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest
import yaml
from chromium import ARGS, CHROMIUM, page_xy, sync_playwright_api, viser_camera

from study import Store
from study.cli_session import serve

pytestmark = [pytest.mark.browser, pytest.mark.slow]

ROOT = Path(__file__).parents[3]


def test_one_tt_session_in_the_browser_lands_in_the_store(tmp_path):
    sync_api = sync_playwright_api()
    proto = yaml.safe_load((ROOT / "protocols" / "chair_sanding.yaml").read_text())
    proto.update(
        conditions=["T-T", "R-T"],
        questionnaires={"after_each": ["understanding"]},
        participants=1,
        hypotheses=[],
    )
    pfile = tmp_path / "one.yaml"
    pfile.write_text(yaml.safe_dump(proto))
    study = tmp_path / "study"
    store = Store.create(study, pfile)
    store.write_plan({"P01": ["T-T", "R-T"]})
    store.close()

    ready = threading.Event()
    holder: dict = {}

    def on_ready(server):
        holder["server"] = server
        ready.set()

    result: dict = {}

    def target():
        try:
            result["rc"] = serve(study, "P01", port=0, autostart=True, on_ready=on_ready)
        except BaseException as exc:  # reported below
            result["error"] = exc
            ready.set()

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    assert ready.wait(120), "the session server did not start"
    assert "error" not in result, result.get("error")
    server = holder["server"]

    import workpieces

    wp = workpieces.get("chair")
    taps = wp.sample_contacts("seat_area", 5, seed=3, outside_fraction=0.0, noise_m=0.0)
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page(viewport={"width": 900, "height": 700})
        page.goto(server.url())
        page.wait_for_function("document.body.dataset.step === 'contacts'", timeout=120_000)
        viser_camera(server.tablet)
        page.wait_for_timeout(1000)  # first frames through SwiftShader
        bp_centre = _centre(server)
        for p in taps:
            seq = int(page.evaluate("Number(document.body.dataset.seq)"))
            page.mouse.click(*page_xy(page, viser_camera(server.tablet), bp_centre, p)[0])
            page.wait_for_function(f"Number(document.body.dataset.seq) > {seq}", timeout=60_000)
        _done_to_questionnaire(page, tmp_path / "s1.png", lambda i: i)
        # R-T: robot input; without a robot driver the Demonstrate button runs a simulated
        # hand-guided stroke on the MuJoCo cell; a tap is not accepted
        page.wait_for_selector("#btn-demonstrate", timeout=120_000)
        assert "R-T" in page.inner_text("#status")
        seq = int(page.evaluate("Number(document.body.dataset.seq)"))
        box = page.locator("#scene").bounding_box()
        page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
        page.wait_for_timeout(500)
        assert int(page.evaluate("Number(document.body.dataset.seq)")) == seq
        page.click("#btn-demonstrate")
        _done_to_questionnaire(page, tmp_path / "rt_s1.png", lambda i: 3)
        page.wait_for_function("document.body.dataset.page === 'end'", timeout=60_000)
        thread.join(60)
        browser.close()
    assert result.get("rc") == 0, result
    store = Store.open(study, read_only=True)
    try:
        sessions = store.sessions()
        assert sessions["condition"].tolist() == ["T-T", "R-T"]
        assert sessions["state"].tolist() == ["done", "done"]
        responses = store.responses_table()
        tt = responses[responses["condition"] == "T-T"]
        assert sorted(zip(tt["item"], tt["value"], strict=True)) == [
            (f"q{i}", float(i)) for i in range(1, 6)
        ]
        assert responses[responses["condition"] == "R-T"]["value"].tolist() == [3.0] * 5
        out = store.outcomes_table().pivot_table(
            index="condition", columns="measure", values="value"
        )
        assert out.loc["T-T", "contact_points"] == 5  # every tap picked a point
        assert out.loc["R-T", "contact_points"] > 0  # recorded above 3 N in the demonstration
        # five taps on the seat area: the fitted surface overlaps the intent (0.30 in a quiet
        # run, 0.299 in one under load: a sanity bound, the segmentation quality is tested elsewhere)
        assert out.loc["T-T", "iou"] > 0.2
        assert not bool(store.participants().set_index("participant").loc["P01", "simulated"])
    finally:
        store.close()


def _done_to_questionnaire(page, shot: Path, answer) -> None:
    """S1 done (a screenshot first), S2 without a crop, S3 approved, the questionnaire's five
    items answered ``answer(i)`` and submitted."""
    page.wait_for_selector("#btn-done", timeout=120_000)
    page.screenshot(path=str(shot))
    page.click("#btn-done")
    page.wait_for_function("document.body.dataset.step === 'edit'", timeout=120_000)
    page.click("#btn-done")
    page.wait_for_selector("#btn-approve", timeout=180_000)
    page.click("#btn-approve")
    page.wait_for_function("document.body.dataset.page === 'questionnaire'", timeout=120_000)
    for i in range(1, 6):
        page.check(f"input[name='q{i}'][value='{answer(i)}']")
    page.click("#submit")


def _centre(server) -> np.ndarray:
    # the participant frames the scene on the cloud's mean (BrowserParticipant._centre)
    for obj in server._validators:
        owner = getattr(obj, "__self__", None)
        if owner is not None and hasattr(owner, "_centre"):
            return np.asarray(owner._centre)
    raise AssertionError("no BrowserParticipant on the server")
